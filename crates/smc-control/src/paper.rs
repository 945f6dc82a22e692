//! The paper's adaptive unit-vector super-twisting law, eq. (26)–(28), and its non-adaptive
//! parent, the multivariable super-twisting structure of Nagesh & Edwards (2014).

use core::ops::Range;

use smc_core::{norm, Real, StateLabel};

use crate::implicit::sta_radius;

use crate::error::{check_dim, non_negative, positive, to_real, ControlError};
use crate::law::{indexed, scalar, LawContext, ReachingLaw};

/// Gains of the paper's law, eq. (26)–(28): `k1, k2, k3, δ > 0` and the initial adaptive gain
/// `κ̂(0) ≥ 0`. Plain data; validated by [`PaperAsta::new`].
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperAstaGains {
    /// `k1` of eq. (26): gain of the `‖s‖^(-1/2) s` term.
    pub k1: f64,
    /// `k2` of eq. (27): rate of the integral `σ̇ = −k2 s/‖s‖`.
    pub k2: f64,
    /// `k3` of eq. (26): linear gain on `s`.
    pub k3: f64,
    /// `δ` of eq. (28): `κ̂̇ = ‖QB*‖ ‖s‖^(1/2) / (2δ)`.
    pub delta: f64,
    /// `κ̂(0)`, the initial adaptive gain (the paper uses 1.0 in both examples). Serde alias
    /// `kappa0`.
    #[cfg_attr(feature = "serde", serde(alias = "kappa0"))]
    pub kappa_hat0: f64,
}

impl PaperAstaGains {
    /// Example 1 of the paper (Duffing–Holmes, Section IV.A): `k1 = 15, k2 = 0.1, k3 = 0.1,
    /// δ = 0.85, κ̂(0) = 1.0`.
    pub const DUFFING: Self = Self {
        k1: 15.0,
        k2: 0.1,
        k3: 0.1,
        delta: 0.85,
        kappa_hat0: 1.0,
    };
    /// Example 2 of the paper (Lorenz, Section IV.B): `k1 = 2.1, k2 = 0.2, k3 = 10, δ = 0.15,
    /// κ̂(0) = 1.0`.
    pub const LORENZ: Self = Self {
        k1: 2.1,
        k2: 0.2,
        k3: 10.0,
        delta: 0.15,
        kappa_hat0: 1.0,
    };
}

/// Safeguards on the adaptation law (28), none of which is in the paper.
///
/// Eq. (28) has `κ̂̇ ≥ 0` always: under sampling, measurement noise or a bias, `‖s‖` never
/// becomes exactly zero and `κ̂` grows without bound. The [`Default`] is *no safeguard*, which
/// reproduces eq. (28) exactly. When enabled, the rate is modified in this order:
///
/// 1. dead zone: `‖s‖ < ε ⇒ κ̂̇ = 0` (Slotine–Li style; `ε = 0` disables it);
/// 2. leakage (σ-modification, Ioannou–Kokotović): `κ̂̇ −= ℓ (κ̂ − κ̂_0)` (`ℓ = 0` disables it);
/// 3. upper bound: `κ̂ ≥ κ̂_max` and `κ̂̇ > 0 ⇒ κ̂̇ = 0`, and [`ReachingLaw::project`] clips
///    `κ̂` to `κ̂_max` after each accepted step (`κ̂_max = ∞` disables it).
///
/// Theorem 2's bound (38) holds only outside the dead zone, without leakage and below the bound;
/// with the safeguards the guarantee is ultimate boundedness, not convergence of `s` to 0.
///
/// Serde: every field is optional and defaults to the [`Default`] (no safeguard).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationSafeguards {
    /// Dead-zone radius `ε ≥ 0` on `‖s‖`.
    pub dead_zone: f64,
    /// Leakage rate `ℓ ≥ 0`.
    pub leakage: f64,
    /// Leakage target `κ̂_0 ≥ 0`; `None` means `κ̂(0)`.
    pub leakage_target: Option<f64>,
    /// Upper bound `κ̂_max ≥ κ̂(0)` (may be `f64::INFINITY`).
    pub kappa_max: f64,
}

impl Default for AdaptationSafeguards {
    fn default() -> Self {
        Self {
            dead_zone: 0.0,
            leakage: 0.0,
            leakage_target: None,
            kappa_max: f64::INFINITY,
        }
    }
}

/// `‖v‖`: the plain sum of squares when it can neither overflow nor lose the small entries to
/// underflow (one `sqrt`, no division), else the max-scaled [`smc_core::norm`].
#[inline(always)]
fn fast_norm<T: Real>(v: &[T]) -> T {
    let mut ss = T::zero();
    for &x in v {
        ss += x * x;
    }
    if ss.is_finite()
        && ss * (T::max_value().unwrap_or_else(|| T::lit(f64::MAX)) * T::default_epsilon())
            >= T::one()
    {
        ss.sqrt()
    } else {
        smc_core::norm(v)
    }
}

/// Writes the unit-vector super-twisting terms shared by [`PaperAsta`] and [`UnitVectorSta`]:
/// `r = g ‖s‖^(-1/2) s + k3 s − σ` and `σ̇ = −k2 s/‖s‖`, both with the unit-vector terms 0 at
/// `s = 0` (as [`smc_core::unit_pow`] defines them). Returns `(‖s‖, ‖s‖^(1/2))`.
///
/// Hot path: one norm, one `sqrt` and divisions (`‖s‖^(-1/2) s_i = s_i · (1/‖s‖^(1/2))`,
/// `s_i/‖s‖`) — no `powf` (in profiles the two `powf` of `unit_pow` were a large share of a
/// Lorenz step).
///
/// Small m (1–4, which covers the paper's examples) is dispatched to copies of the kernel with
/// a compile-time length, so the loops unroll and the bounds checks fold even when the law is
/// not inlined into the controller or the sizes are runtime (`Dyn`); every copy performs the
/// same operations in the same order.
#[inline]
fn unit_vector_sta<T: Real>(
    g: T,
    k2: T,
    k3: T,
    s: &[T],
    sigma: &[T],
    r: &mut [T],
    dsigma: &mut [T],
) -> (T, T) {
    macro_rules! fixed {
        ($k:literal) => {
            unit_vector_sta_kernel(
                g,
                k2,
                k3,
                &s[..$k],
                &sigma[..$k],
                &mut r[..$k],
                &mut dsigma[..$k],
            )
        };
    }
    match s.len() {
        1 => fixed!(1),
        2 => fixed!(2),
        3 => fixed!(3),
        4 => fixed!(4),
        _ => unit_vector_sta_kernel(g, k2, k3, s, sigma, r, dsigma),
    }
}

/// The body of [`unit_vector_sta`] (inlined into each of its size-specialised call sites).
#[inline(always)]
fn unit_vector_sta_kernel<T: Real>(
    g: T,
    k2: T,
    k3: T,
    s: &[T],
    sigma: &[T],
    r: &mut [T],
    dsigma: &mut [T],
) -> (T, T) {
    let ns = fast_norm(s);
    let m = s.len();
    let (r, dsigma, sigma) = (&mut r[..m], &mut dsigma[..m], &sigma[..m]);
    if ns == T::zero() {
        for i in 0..m {
            r[i] = k3 * s[i] - sigma[i];
            dsigma[i] = T::zero();
        }
        return (ns, ns);
    }
    let rs = ns.sqrt();
    // 1/‖s‖^(1/2) stays finite for every normal or subnormal ‖s‖ > 0.
    let inv_rs = T::one() / rs;
    for i in 0..m {
        let si = s[i];
        let hi = si * inv_rs; // ‖s‖^(-1/2) s_i
        r[i] = g * hi + k3 * si - sigma[i];
        // s_i/‖s‖ as one correctly rounded division: exactly ±1 when m = 1 (sqrt(x²) = |x|)
        dsigma[i] = -k2 * (si / ns);
    }
    (ns, rs)
}

/// The paper's adaptive unit-vector super-twisting reaching law, eq. (26)–(28), for any `m ≥ 1`:
///
/// ```text
/// r   = (k1 + ‖QB*‖ κ̂) ‖s‖^(-1/2) s + k3 s − σ      (eq. 26)
/// σ̇   = −k2 s/‖s‖                                     (eq. 27)
/// κ̂̇   = ‖QB*‖ ‖s‖^(1/2) / (2δ)                        (eq. 28)
/// ```
///
/// The unit-vector terms are taken as 0 at `s = 0`. Memory `w = [σ (m); κ̂]`, labels
/// `sigma1..sigmam, kappa_hat`; `σ(0) = 0`, `κ̂(0)` from the gains. Optional
/// [`AdaptationSafeguards`] (default: none, i.e. exactly the paper).
#[derive(Clone, Debug)]
pub struct PaperAsta<T> {
    m: usize,
    k1: T,
    k2: T,
    k3: T,
    two_delta: T,
    kappa0: T,
    dead_zone: T,
    leakage: T,
    leak_target: T,
    kappa_max: T,
    /// No dead zone and no leakage (in `T`): those two checks are skipped (they could not
    /// change the rate); the upper bound is still applied.
    plain: bool,
    gains: PaperAstaGains,
    safeguards: AdaptationSafeguards,
}

impl<T: Real> PaperAsta<T> {
    /// The paper's law for `m` inputs, without safeguards.
    pub fn new(m: usize, gains: PaperAstaGains) -> Result<Self, ControlError> {
        Self::with_safeguards(m, gains, AdaptationSafeguards::default())
    }

    /// The law with adaptation safeguards. Errors name the parameter and its value: `k1, k2, k3,
    /// delta > 0`, `kappa_hat0 ≥ 0`, all finite; `dead_zone, leakage ≥ 0`; `0 ≤ leakage_target ≤
    /// kappa_max`; `kappa_max ≥ kappa_hat0` (may be infinite); `m ≥ 1`.
    pub fn with_safeguards(
        m: usize,
        gains: PaperAstaGains,
        safeguards: AdaptationSafeguards,
    ) -> Result<Self, ControlError> {
        check_dim(m)?;
        positive("k1", gains.k1)?;
        positive("k2", gains.k2)?;
        positive("k3", gains.k3)?;
        positive("delta", gains.delta)?;
        non_negative("kappa_hat0", gains.kappa_hat0)?;
        non_negative("dead_zone", safeguards.dead_zone)?;
        non_negative("leakage", safeguards.leakage)?;
        let kmax = safeguards.kappa_max;
        if kmax.is_nan() || kmax < gains.kappa_hat0 {
            return Err(ControlError::InvalidParameter {
                name: "kappa_max",
                value: kmax,
                requirement: ">= kappa_hat0 (may be +inf)",
            });
        }
        let target = safeguards.leakage_target.unwrap_or(gains.kappa_hat0);
        non_negative("leakage_target", target)?;
        if target > kmax {
            return Err(ControlError::InvalidParameter {
                name: "leakage_target",
                value: target,
                requirement: "<= kappa_max",
            });
        }
        Ok(Self {
            m,
            k1: to_real("k1", gains.k1)?,
            k2: to_real("k2", gains.k2)?,
            k3: to_real("k3", gains.k3)?,
            two_delta: to_real("delta", 2.0 * gains.delta)?,
            kappa0: to_real("kappa_hat0", gains.kappa_hat0)?,
            dead_zone: to_real("dead_zone", safeguards.dead_zone)?,
            leakage: to_real("leakage", safeguards.leakage)?,
            leak_target: to_real("leakage_target", target)?,
            kappa_max: T::lit(kmax),
            plain: T::lit(safeguards.dead_zone) == T::zero()
                && T::lit(safeguards.leakage) == T::zero(),
            gains,
            safeguards,
        })
    }

    /// The gains it was built from.
    pub fn gains(&self) -> &PaperAstaGains {
        &self.gains
    }

    /// The safeguards it was built with.
    pub fn safeguards(&self) -> &AdaptationSafeguards {
        &self.safeguards
    }

    /// `κ̂⁺`, the backward-Euler update of eq. (28) over one sample `ts` with the safeguards,
    /// given `x = ‖s⁺‖^(1/2)` at the end of the sample: `(κ̂ + ts ℓ κ̂_0 + on · ts ‖QB*‖ x/(2δ))
    /// /(1 + ts ℓ)` clipped to `κ̂_max`, where `on` is `adapt` and not in the dead zone
    /// (`x² < ε`).
    fn kappa_next(&self, qb: T, ts: T, kappa: T, x: T, adapt: bool) -> T {
        if !adapt {
            return kappa;
        }
        let on = !(x * x < self.dead_zone);
        let grow = if on {
            ts * qb * x / self.two_delta
        } else {
            T::zero()
        };
        let k = if self.leakage > T::zero() {
            (kappa + ts * self.leakage * self.leak_target + grow) / (T::one() + ts * self.leakage)
        } else {
            kappa + grow
        };
        if k > self.kappa_max {
            self.kappa_max
        } else {
            k
        }
    }

    /// `x = ‖ŝ⁺‖^(1/2)` and `κ̂⁺` of one implicit sample from `‖p‖` (see
    /// [`crate::implicit`]): the gain `g⁺ = k1 + ‖QB*‖ κ̂⁺(x)` is affine in x on each branch of
    /// the safeguards, so each branch is one [`crate::implicit::sta_radius`]; the branch
    /// consistent with its own assumption is taken (dead zone: the non-adapting branch when
    /// the adapting one ends inside `‖s⁺‖ < ε`; bound: the capped branch when the adapting one
    /// ends above `κ̂_max`).
    fn implicit_radius(&self, qb: T, ts: T, kappa: T, np: T) -> (T, T) {
        let one = T::one();
        let a = one + ts * self.k3;
        let c = ts * ts * self.k2;
        let leak = one + ts * self.leakage;
        // κ̂⁺ = base + slope x on the adapting branch
        let base = if self.leakage > T::zero() {
            (kappa + ts * self.leakage * self.leak_target) / leak
        } else {
            kappa
        };
        let slope = ts * qb / (self.two_delta * leak);
        let b0 = ts * (self.k1 + qb * base);
        let x = sta_radius(np, a, b0, ts * qb * slope, c);
        if self.dead_zone > T::zero() && x * x < self.dead_zone {
            let x0 = sta_radius(np, a, b0, T::zero(), c);
            return (x0, base.min(self.kappa_max));
        }
        let k = base + slope * x;
        if k > self.kappa_max {
            let b_cap = ts * (self.k1 + qb * self.kappa_max);
            return (sta_radius(np, a, b_cap, T::zero(), c), self.kappa_max);
        }
        (x, k)
    }
}

impl<T: Real> ReachingLaw<T> for PaperAsta<T> {
    fn name(&self) -> &'static str {
        "paper-asta"
    }
    fn dim(&self) -> usize {
        self.m
    }
    fn memory_dim(&self) -> usize {
        self.m + 1
    }
    fn init(&self, w0: &mut [T]) {
        for x in w0[..self.m].iter_mut() {
            *x = T::zero();
        }
        w0[self.m] = self.kappa0;
    }
    /// Hot path: sized by `s.len()` (`= m` by the trait contract), so that when the controller
    /// inlines this with a `Const` m the loops unroll.
    #[inline(always)]
    fn eval(&mut self, ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]) {
        debug_assert_eq!(s.len(), self.m);
        let m = s.len();
        // one length check each for w and dw (m is a constant once inlined with a `Const` m)
        let (w, dw) = (&w[..m + 1], &mut dw[..m + 1]);
        let kappa = w[m];
        let g = self.k1 + ctx.qb_norm * kappa;
        let (dsigma, dk) = dw.split_at_mut(m);
        let (ns, rs) = unit_vector_sta(g, self.k2, self.k3, s, &w[..m], r, dsigma);
        // eq. (28)
        let mut rate = ctx.qb_norm * rs / self.two_delta;
        if !self.plain {
            if ns < self.dead_zone {
                rate = T::zero();
            }
            if self.leakage > T::zero() {
                rate -= self.leakage * (kappa - self.leak_target);
            }
        }
        if kappa >= self.kappa_max && rate > T::zero() {
            rate = T::zero();
        }
        dk[0] = rate;
    }
    fn project(&self, w: &mut [T]) {
        if w[self.m] > self.kappa_max {
            w[self.m] = self.kappa_max;
        }
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        if i < self.m {
            indexed("sigma", i)
        } else {
            scalar("kappa_hat")
        }
    }
    fn integral_offset(&self) -> Option<usize> {
        Some(0)
    }
    fn adaptation_range(&self) -> Range<usize> {
        self.m..self.m + 1
    }
    fn supports_implicit(&self) -> bool {
        true
    }
    /// Backward Euler of eq. (26)–(28) over one sample: `p = s + ts σ`, `x` and `κ̂⁺` from
    /// `‖p‖` ([`crate::implicit::unit_ball_sta`] with the implicit gain
    /// `g⁺ = k1 + ‖QB*‖κ̂⁺`), `ζ = Proj_ball(p/(ts² k2))`, `σ⁺ = σ − ts k2 ζ`,
    /// `r = g⁺‖ŝ⁺‖^(-1/2) ŝ⁺ + k3 ŝ⁺ − σ⁺ = (g⁺x + k3x² + ts k2) ζ − σ`.
    fn implicit_step(
        &mut self,
        ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        w: &[T],
        r: &mut [T],
        dw: &mut [T],
    ) {
        let m = s.len();
        let (w, dw) = (&w[..m + 1], &mut dw[..m + 1]);
        let kappa = w[m];
        // p into r (scratch)
        for i in 0..m {
            r[i] = s[i] + ts * w[i];
        }
        let np = norm(&r[..m]);
        let (x, kappa_next) = self.implicit_radius(ctx.qb_norm, ts, kappa, np);
        let c = ts * ts * self.k2;
        let g = self.k1 + ctx.qb_norm * kappa_next;
        let coef = g * x + self.k3 * x * x + ts * self.k2;
        for i in 0..m {
            let zeta = if np <= c {
                if c > T::zero() {
                    r[i] / c
                } else {
                    T::zero()
                }
            } else {
                r[i] / np
            };
            dw[i] = -self.k2 * zeta;
            r[i] = coef * zeta - w[i];
        }
        dw[m] = if self.plain && kappa_next < self.kappa_max {
            ctx.qb_norm * x / self.two_delta
        } else {
            (kappa_next - kappa) / ts
        };
    }
    /// Conditioning under saturation: `x̄ = ‖s̄⁺‖^(1/2)`, `κ̂⁺` from `x̄` (or frozen),
    /// `σ⁺ = g⁺‖s̄⁺‖^(-1/2) s̄⁺ + k3 s̄⁺ − r̄`.
    fn implicit_condition(
        &mut self,
        ctx: &LawContext<T>,
        ts: T,
        _s: &[T],
        s_next: &[T],
        r_bar: &[T],
        adapt: bool,
        w: &[T],
        dw: &mut [T],
    ) {
        let m = s_next.len();
        let kappa = w[m];
        let x = norm(s_next).sqrt();
        let kappa_next = self.kappa_next(ctx.qb_norm, ts, kappa, x, adapt);
        let g = self.k1 + ctx.qb_norm * kappa_next;
        for i in 0..m {
            let phi = if x > T::zero() {
                s_next[i] / x
            } else {
                T::zero()
            };
            let sigma_next = g * phi + self.k3 * s_next[i] - r_bar[i];
            dw[i] = (sigma_next - w[i]) / ts;
        }
        dw[m] = (kappa_next - kappa) / ts;
    }
}

/// Gains of the multivariable (unit-vector) super-twisting law: `k1, k2, k3 > 0`.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitVectorStaGains {
    /// Gain of `‖s‖^(-1/2) s`.
    pub k1: f64,
    /// Rate of `σ̇ = −k2 s/‖s‖`.
    pub k2: f64,
    /// Linear gain on `s`.
    pub k3: f64,
}

/// The multivariable super-twisting structure of Nagesh & Edwards (2014, "A multivariable
/// super-twisting sliding mode approach", Automatica 50(3)):
///
/// ```text
/// r = k1 ‖s‖^(-1/2) s + k3 s − σ,    σ̇ = −k2 s/‖s‖
/// ```
///
/// i.e. the paper's law (26)–(27) with a fixed gain instead of `k1 + ‖QB*‖κ̂`. Memory `σ (m)`,
/// labels `sigma1..sigmam`. With `‖QB* d‖ ≤ c ‖s‖^(1/2)`, `c < k1`, the paper's
/// `V = ½‖s‖ + ‖σ‖²/(4k2)` decreases as `V̇ ≤ −½(k1 − c)‖s‖^(1/2) − ½k3‖s‖` (tested).
#[derive(Clone, Debug)]
pub struct UnitVectorSta<T> {
    m: usize,
    k1: T,
    k2: T,
    k3: T,
}

impl<T: Real> UnitVectorSta<T> {
    /// Validates `k1, k2, k3 > 0` (finite) and `m ≥ 1`.
    pub fn new(m: usize, gains: UnitVectorStaGains) -> Result<Self, ControlError> {
        check_dim(m)?;
        Ok(Self {
            m,
            k1: to_real("k1", positive("k1", gains.k1)?)?,
            k2: to_real("k2", positive("k2", gains.k2)?)?,
            k3: to_real("k3", positive("k3", gains.k3)?)?,
        })
    }
}

impl<T: Real> ReachingLaw<T> for UnitVectorSta<T> {
    fn name(&self) -> &'static str {
        "unit-vector-sta"
    }
    fn dim(&self) -> usize {
        self.m
    }
    fn memory_dim(&self) -> usize {
        self.m
    }
    fn init(&self, w0: &mut [T]) {
        for x in w0.iter_mut() {
            *x = T::zero();
        }
    }
    #[inline]
    fn eval(&mut self, _ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]) {
        unit_vector_sta(self.k1, self.k2, self.k3, s, w, r, dw);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        indexed("sigma", i)
    }
    fn integral_offset(&self) -> Option<usize> {
        Some(0)
    }
    fn supports_implicit(&self) -> bool {
        true
    }
    /// As [`PaperAsta`]'s implicit step with the constant gain `k1`.
    fn implicit_step(
        &mut self,
        _ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        w: &[T],
        r: &mut [T],
        dw: &mut [T],
    ) {
        let m = s.len();
        for i in 0..m {
            r[i] = s[i] + ts * w[i];
        }
        let np = norm(&r[..m]);
        let c = ts * ts * self.k2;
        let x = sta_radius(np, T::one() + ts * self.k3, ts * self.k1, T::zero(), c);
        let coef = self.k1 * x + self.k3 * x * x + ts * self.k2;
        for i in 0..m {
            let zeta = if np <= c {
                if c > T::zero() {
                    r[i] / c
                } else {
                    T::zero()
                }
            } else {
                r[i] / np
            };
            dw[i] = -self.k2 * zeta;
            r[i] = coef * zeta - w[i];
        }
    }
    fn implicit_condition(
        &mut self,
        _ctx: &LawContext<T>,
        ts: T,
        _s: &[T],
        s_next: &[T],
        r_bar: &[T],
        _adapt: bool,
        w: &[T],
        dw: &mut [T],
    ) {
        let x = norm(s_next).sqrt();
        for i in 0..s_next.len() {
            let phi = if x > T::zero() {
                s_next[i] / x
            } else {
                T::zero()
            };
            dw[i] = (self.k1 * phi + self.k3 * s_next[i] - r_bar[i] - w[i]) / ts;
        }
    }
}
