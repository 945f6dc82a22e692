//! The classical reaching laws behind the same [`ReachingLaw`] interface.
//!
//! | law | reference |
//! |---|---|
//! | [`FirstOrderSmc`] with [`Switching::Sign`] | Utkin, *Sliding Modes in Control and Optimization*, Springer 1992; reaching law with proportional term: Gao & Hung, IEEE TIE 40(1), 1993 |
//! | [`Switching::Saturation`] (boundary layer) | Slotine & Sastry, Int. J. Control 38(2), 1983; Slotine & Li, *Applied Nonlinear Control*, 1991, §7.3 |
//! | [`Switching::Tanh`] | smooth sigmoid approximation, e.g. Edwards & Spurgeon, *Sliding Mode Control: Theory and Applications*, 1998, §1.5 |
//! | [`SuperTwisting`] | Levant, Int. J. Control 58(6), 1993; gain conditions from the strict Lyapunov function of Moreno & Osorio, IEEE TAC 57(4), 2012 ([`SuperTwistingGains::check`]) |
//! | [`AdaptiveSuperTwisting`] | Shtessel, Taleb & Plestan, Automatica 48(5), 2012 |

use core::ops::Range;

use smc_core::{sgn, sig_half, Real, StateLabel};

use crate::error::{check_dim, non_negative, positive, to_real, ControlError};
use crate::implicit::{scalar_sat, scalar_sign, scalar_sta, scalar_tanh};
use crate::law::{indexed, LawContext, ReachingLaw};

/// The switching function `ψ` of a first-order law `r = K ψ(s) + q s`; one definition for
/// the workspace, in `smc-core`.
pub use smc_core::Switching;

/// Parameters of [`FirstOrderSmc`].
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FirstOrderSmcParams {
    /// Switching gain `K > 0`.
    pub k: f64,
    /// Proportional gain `q ≥ 0` of the constant-plus-proportional reaching law (Gao & Hung);
    /// 0 gives the classical `r = K ψ(s)`. Serde: optional (default 0), alias `k_lin`.
    #[cfg_attr(feature = "serde", serde(default, alias = "k_lin"))]
    pub proportional: f64,
    /// The switching function.
    pub switching: Switching,
}

/// First-order sliding-mode reaching law `r_i = K ψ(s_i) + q s_i`, memoryless.
///
/// With `ṡ = −r + ρ`, `ρ = QB* d`: for [`Switching::Sign`] and `K ≥ ‖ρ‖∞ + η`,
/// `d/dt ½ sᵀs ≤ −η ‖s‖₁ − q‖s‖²` (the classical reaching condition). For the boundary layer
/// the same holds component-wise outside the layer `|s_i| ≥ φ`; for `tanh` where
/// `tanh(|s_i|/φ) ≥ (‖ρ‖∞ + η)/K`.
#[derive(Clone, Debug)]
pub struct FirstOrderSmc<T> {
    m: usize,
    k: T,
    q: T,
    phi: T,
    kind: Switching,
}

impl<T: Real> FirstOrderSmc<T> {
    /// Validates `K > 0`, `q ≥ 0`, `φ > 0` (all finite), `m ≥ 1`.
    pub fn new(m: usize, p: FirstOrderSmcParams) -> Result<Self, ControlError> {
        check_dim(m)?;
        p.switching.validate()?;
        let phi = p.switching.width().unwrap_or(1.0);
        Ok(Self {
            m,
            k: to_real("k", positive("k", p.k)?)?,
            q: to_real(
                "proportional",
                non_negative("proportional", p.proportional)?,
            )?,
            phi: to_real("phi", phi)?,
            kind: p.switching,
        })
    }
}

impl<T: Real> ReachingLaw<T> for FirstOrderSmc<T> {
    fn name(&self) -> &'static str {
        match self.kind {
            Switching::Sign => "smc-sign",
            Switching::Saturation { .. } => "smc-sat",
            Switching::Tanh { .. } => "smc-tanh",
        }
    }
    fn dim(&self) -> usize {
        self.m
    }
    fn memory_dim(&self) -> usize {
        0
    }
    fn init(&self, _w0: &mut [T]) {}
    fn eval(&mut self, _ctx: &LawContext<T>, s: &[T], _w: &[T], r: &mut [T], _dw: &mut [T]) {
        for (ri, &si) in r.iter_mut().zip(s) {
            let psi = self.kind.eval_with_width(si, self.phi);
            *ri = self.k * psi + self.q * si;
        }
    }
    fn supports_implicit(&self) -> bool {
        true
    }
    /// Acary & Brogliato (2010): per component `(1 + ts q) ŝ⁺ + ts K ψ(ŝ⁺) = s` with the
    /// set-valued sign ([`crate::implicit::scalar_sign`], soft thresholding), the boundary
    /// layer ([`crate::implicit::scalar_sat`], closed form) or tanh
    /// ([`crate::implicit::scalar_tanh`], bounded Newton); `r = (s − ŝ⁺)/ts` written as
    /// `K ψ(ŝ⁺) + q ŝ⁺`. No memory.
    fn implicit_step(
        &mut self,
        _ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        _w: &[T],
        r: &mut [T],
        _dw: &mut [T],
    ) {
        let a = T::one() + ts * self.q;
        let c = ts * self.k;
        for (ri, &si) in r.iter_mut().zip(s) {
            *ri = match self.kind {
                Switching::Sign => {
                    let (y, z) = scalar_sign(si, a, c);
                    self.k * z + self.q * y
                }
                Switching::Saturation { .. } => {
                    let y = scalar_sat(si, a, c, self.phi);
                    self.k * smc_core::sat(y, self.phi) + self.q * y
                }
                Switching::Tanh { .. } => {
                    let (y, _) = scalar_tanh(si, a, c, self.phi);
                    self.k * (y / self.phi).tanh() + self.q * y
                }
            };
        }
    }
    fn memory_label(&self, _i: usize) -> StateLabel {
        // memory_dim() == 0: never called by a well-behaved caller.
        StateLabel {
            name: "none",
            index: None,
        }
    }
}

/// Gains of the classical super-twisting algorithm (Levant 1993), component-wise:
/// `r_i = k1 |s_i|^(1/2) sgn(s_i) − v_i`, `v̇_i = −k2 sgn(s_i)`.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwistingGains {
    /// Gain `k1 > 0` of `sig^(1/2)(s)`.
    pub k1: f64,
    /// Integral gain `k2 > 0`.
    pub k2: f64,
}

/// Result of [`SuperTwistingGains::check`]: the Moreno–Osorio sufficient condition with all
/// the numbers.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwistingReport {
    /// The gains checked.
    pub k1: f64,
    /// The gains checked.
    pub k2: f64,
    /// The bound `L` on `|ρ̇_i|` the check was made for.
    pub lipschitz: f64,
    /// `k2 > L`.
    pub k2_exceeds_l: bool,
    /// Smallest admissible `k2` for this `k1`: `L + 2L²/k1²`.
    pub k2_min: f64,
    /// Smallest admissible `k1` for this `k2`: `L·sqrt(2/(k2 − L))` (∞ when `k2 ≤ L`).
    pub k1_min: f64,
    /// Whether the sufficient condition `k2 > L + 2L²/k1²` holds.
    pub pass: bool,
    /// `λ_min` of the (worst-case) matrix `M` with `V̇ ≤ −ζᵀMζ/|ζ1|` (≤ 0 when failing).
    pub lambda_min_m: f64,
    /// `λ_max` of the Lyapunov matrix `P` (`V = ζᵀPζ`).
    pub lambda_max_p: f64,
    /// `λ_min` of `P`.
    pub lambda_min_p: f64,
    /// Decay constant `γ = λ_min(M)/sqrt(λ_max(P))` of `V̇ ≤ −γ V^(1/2)` (0 when failing).
    pub gamma: f64,
}

impl SuperTwistingReport {
    /// Upper bound on the time to reach `s = 0, v + ρ = 0` from `V(0)`:
    /// `T ≤ 2 V(0)^(1/2)/γ` (∞ when the check fails).
    pub fn reaching_time_bound(&self, s0: f64, x2_0: f64) -> f64 {
        if !self.pass || self.gamma <= 0.0 {
            return f64::INFINITY;
        }
        2.0 * libm::sqrt(lyapunov_v(self.k1, self.k2, s0, x2_0)) / self.gamma
    }
}

/// The Moreno–Osorio Lyapunov function `V = ζᵀPζ`, `ζ = [sig^(1/2)(s); x2]`,
/// `P = [[4k2 + k1², −k1], [−k1, 2]]`, for the super-twisting loop
/// `ṡ = −k1 sig^(1/2)(s) + x2`, `ẋ2 = −k2 sgn(s) + ρ̇` (`x2 = v + ρ`).
pub fn super_twisting_lyapunov(k1: f64, k2: f64, s: f64, x2: f64) -> f64 {
    lyapunov_v(k1, k2, s, x2)
}

fn lyapunov_v(k1: f64, k2: f64, s: f64, x2: f64) -> f64 {
    let z1 = libm::sqrt(s.abs())
        * if s > 0.0 {
            1.0
        } else if s < 0.0 {
            -1.0
        } else {
            0.0
        };
    (4.0 * k2 + k1 * k1) * z1 * z1 - 2.0 * k1 * z1 * x2 + 2.0 * x2 * x2
}

/// Eigenvalues (min, max) of the symmetric 2×2 matrix `[[a, b], [b, c]]`.
fn eig2(a: f64, b: f64, c: f64) -> (f64, f64) {
    let mean = 0.5 * (a + c);
    let rad = libm::sqrt(0.25 * (a - c) * (a - c) + b * b);
    (mean - rad, mean + rad)
}

impl SuperTwistingGains {
    /// Checks the super-twisting gains against a perturbation `ρ_i = [QB* d]_i` with
    /// `|ρ̇_i| ≤ L` (Lipschitz in time), using the strict Lyapunov function of Moreno & Osorio
    /// (2012), `V = ζᵀPζ`, `ζ = [|s|^(1/2) sgn(s); v + ρ]`, `P = [[4k2 + k1², −k1], [−k1, 2]]`.
    ///
    /// Along the loop `|ζ1| V̇ = −ζᵀ(k1 Q0 − θδ S)ζ` with `Q0 = [[k1² + 2k2, −k1], [−k1, 1]]`,
    /// `S = [[−2k1, 2], [2, 0]]` and some `θ ∈ [−1, 1]` (`δ = L`). Requiring the matrix
    /// `M(θ) = k1 Q0 − θ L S` to be positive definite for both `θ = ±1` gives exactly
    /// `det M(1) = 2k1²k2 − 2Lk1² − 4L² > 0`, i.e. **`k2 > L + 2L²/k1²`** (equivalently
    /// `k2 > L` and `k1² > 2L²/(k2 − L)`); then `V̇ ≤ −γ V^(1/2)` with
    /// `γ = λ_min(M)/sqrt(λ_max(P))` and finite-time convergence `T ≤ 2V(0)^(1/2)/γ`.
    /// This is the condition derived in this crate for that `P` (derivation in
    /// `docs/notes/smc-control.md`), not a transcription of the inequality printed in the
    /// paper; the property tests check `V̇ ≤ −γ V^(1/2)` on random states and perturbations.
    pub fn check(&self, lipschitz: f64) -> Result<SuperTwistingReport, ControlError> {
        let k1 = positive("k1", self.k1)?;
        let k2 = positive("k2", self.k2)?;
        let l = non_negative("lipschitz", lipschitz)?;
        let k2_min = l + 2.0 * l * l / (k1 * k1);
        let k1_min = if k2 > l {
            l * libm::sqrt(2.0 / (k2 - l))
        } else {
            f64::INFINITY
        };
        let pass = k2 > k2_min;
        // worst case over θ = ±1
        let mut lam = f64::INFINITY;
        for theta in [-1.0, 1.0] {
            let a = k1 * (k1 * k1 + 2.0 * k2) + 2.0 * theta * l * k1;
            let b = -k1 * k1 - 2.0 * theta * l;
            let c = k1;
            lam = lam.min(eig2(a, b, c).0);
        }
        let (pmin, pmax) = eig2(4.0 * k2 + k1 * k1, -k1, 2.0);
        let gamma = if pass && lam > 0.0 {
            lam / libm::sqrt(pmax)
        } else {
            0.0
        };
        Ok(SuperTwistingReport {
            k1,
            k2,
            lipschitz: l,
            k2_exceeds_l: k2 > l,
            k2_min,
            k1_min,
            pass,
            lambda_min_m: lam,
            lambda_max_p: pmax,
            lambda_min_p: pmin,
            gamma,
        })
    }
}

/// The classical super-twisting algorithm (Levant 1993) applied component-wise:
///
/// ```text
/// r_i = k1 |s_i|^(1/2) sgn(s_i) − v_i,    v̇_i = −k2 sgn(s_i)
/// ```
///
/// Memory `v (m)`, labels `v1..vm`, `v(0) = 0`. Gains are checked with
/// [`SuperTwistingGains::check`].
#[derive(Clone, Debug)]
pub struct SuperTwisting<T> {
    m: usize,
    k1: T,
    k2: T,
    gains: SuperTwistingGains,
}

impl<T: Real> SuperTwisting<T> {
    /// Validates `k1, k2 > 0` (finite) and `m ≥ 1`.
    pub fn new(m: usize, gains: SuperTwistingGains) -> Result<Self, ControlError> {
        check_dim(m)?;
        Ok(Self {
            m,
            k1: to_real("k1", positive("k1", gains.k1)?)?,
            k2: to_real("k2", positive("k2", gains.k2)?)?,
            gains,
        })
    }
    /// The gains it was built from.
    pub fn gains(&self) -> &SuperTwistingGains {
        &self.gains
    }
}

impl<T: Real> ReachingLaw<T> for SuperTwisting<T> {
    fn name(&self) -> &'static str {
        "sta"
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
    fn eval(&mut self, _ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]) {
        for i in 0..self.m {
            r[i] = self.k1 * sig_half(s[i]) - w[i];
            dw[i] = -self.k2 * sgn(s[i]);
        }
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        indexed("v", i)
    }
    fn integral_offset(&self) -> Option<usize> {
        Some(0)
    }
    fn supports_implicit(&self) -> bool {
        true
    }
    /// Backward Euler per component: `p = s + ts v`, `(ŝ⁺, ζ)` from
    /// [`crate::implicit::scalar_sta`]`(p, 1, ts k1, ts² k2)`, `v⁺ = v − ts k2 ζ`,
    /// `r = k1 sig^(1/2)(ŝ⁺) − v⁺`.
    fn implicit_step(
        &mut self,
        _ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        w: &[T],
        r: &mut [T],
        dw: &mut [T],
    ) {
        let c = ts * ts * self.k2;
        for i in 0..self.m {
            let p = s[i] + ts * w[i];
            let (y, zeta) = scalar_sta(p, T::one(), ts * self.k1, c);
            dw[i] = -self.k2 * zeta;
            r[i] = self.k1 * sig_half(y) - (w[i] + ts * dw[i]);
        }
    }
    /// Conditioning: `v⁺ = k1 sig^(1/2)(s̄⁺) − r̄`.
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
        for i in 0..self.m {
            dw[i] = (self.k1 * sig_half(s_next[i]) - r_bar[i] - w[i]) / ts;
        }
    }
}

/// Parameters of the adaptive-gain super-twisting law of Shtessel, Taleb & Plestan (2012).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveStaParams {
    /// `ω1 > 0`.
    pub omega1: f64,
    /// `γ1 > 0`; the adaptation rate is `ω1 sqrt(γ1/2)`.
    pub gamma1: f64,
    /// `μ > 0`: half-width of the band `|s| ≤ μ` in which `α` decreases.
    pub mu: f64,
    /// `α_m > 0`: the lower bound below which `α` grows at rate `η`.
    pub alpha_min: f64,
    /// `η > 0`: growth rate below `α_m`.
    pub eta: f64,
    /// `ε > 0` in `β = 2εα + λ + 4ε²`.
    pub epsilon: f64,
    /// `λ > 0` in `β = 2εα + λ + 4ε²`.
    pub lambda: f64,
    /// `α(0) ≥ α_m`.
    pub alpha0: f64,
}

/// Adaptive-gain super-twisting of Shtessel, Taleb & Plestan (2012, Automatica 48(5),
/// 759–769), per component `i`:
///
/// ```text
/// r_i = α_i |s_i|^(1/2) sgn(s_i) − v_i,         v̇_i = −(β_i/2) sgn(s_i),
/// β_i = 2 ε α_i + λ + 4ε²,
/// α̇_i = ω1 sqrt(γ1/2) sgn(|s_i| − μ)   if α_i > α_m,     η   otherwise.
/// ```
///
/// What we follow: the control `u = −α|s|^(1/2) sgn(s) + v`, `v̇ = −(β/2) sgn(s)` and the gain
/// law as stated in the paper's main theorem (the `β/2` in `v̇` is the paper's; we could not
/// retrieve the full text, only its abstract and a public implementation that uses the same
/// structure, so the form is from the literature as commonly restated). `sgn(0) = 0`.
/// Memory `w = [v (m); α (m)]`, labels `v1..vm, alpha1..alpham`; `v(0) = 0`, `α(0) = alpha0`.
#[derive(Clone, Debug)]
pub struct AdaptiveSuperTwisting<T> {
    m: usize,
    rate: T,
    mu: T,
    alpha_min: T,
    eta: T,
    epsilon: T,
    beta0: T,
    alpha0: T,
    params: AdaptiveStaParams,
}

impl<T: Real> AdaptiveSuperTwisting<T> {
    /// Validates every parameter `> 0` (finite), `alpha0 ≥ alpha_min`, `m ≥ 1`.
    pub fn new(m: usize, p: AdaptiveStaParams) -> Result<Self, ControlError> {
        check_dim(m)?;
        let omega1 = positive("omega1", p.omega1)?;
        let gamma1 = positive("gamma1", p.gamma1)?;
        positive("mu", p.mu)?;
        positive("alpha_min", p.alpha_min)?;
        positive("eta", p.eta)?;
        let eps = positive("epsilon", p.epsilon)?;
        let lambda = positive("lambda", p.lambda)?;
        if !(p.alpha0.is_finite() && p.alpha0 >= p.alpha_min) {
            return Err(ControlError::InvalidParameter {
                name: "alpha0",
                value: p.alpha0,
                requirement: "finite and >= alpha_min",
            });
        }
        Ok(Self {
            m,
            rate: to_real("omega1", omega1 * libm::sqrt(gamma1 / 2.0))?,
            mu: to_real("mu", p.mu)?,
            alpha_min: to_real("alpha_min", p.alpha_min)?,
            eta: to_real("eta", p.eta)?,
            epsilon: to_real("epsilon", eps)?,
            beta0: to_real("lambda", lambda + 4.0 * eps * eps)?,
            alpha0: to_real("alpha0", p.alpha0)?,
            params: p,
        })
    }
    /// The parameters it was built from.
    pub fn params(&self) -> &AdaptiveStaParams {
        &self.params
    }
    /// `β = 2εα + λ + 4ε²` for a given `α`.
    pub fn beta(&self, alpha: T) -> T {
        T::lit(2.0) * self.epsilon * alpha + self.beta0
    }
}

impl<T: Real> ReachingLaw<T> for AdaptiveSuperTwisting<T> {
    fn name(&self) -> &'static str {
        "adaptive-sta-stp"
    }
    fn dim(&self) -> usize {
        self.m
    }
    fn memory_dim(&self) -> usize {
        2 * self.m
    }
    fn init(&self, w0: &mut [T]) {
        for i in 0..self.m {
            w0[i] = T::zero();
            w0[self.m + i] = self.alpha0;
        }
    }
    fn eval(&mut self, _ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]) {
        let m = self.m;
        let half = T::lit(0.5);
        for i in 0..m {
            let alpha = w[m + i];
            let sg = sgn(s[i]);
            r[i] = alpha * sig_half(s[i]) - w[i];
            dw[i] = -half * self.beta(alpha) * sg;
            dw[m + i] = if alpha > self.alpha_min {
                self.rate * sgn(s[i].abs() - self.mu)
            } else {
                self.eta
            };
        }
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        if i < self.m {
            indexed("v", i)
        } else {
            indexed("alpha", i - self.m)
        }
    }
    fn integral_offset(&self) -> Option<usize> {
        Some(0)
    }
    fn adaptation_range(&self) -> Range<usize> {
        self.m..2 * self.m
    }
    fn supports_implicit(&self) -> bool {
        true
    }
    /// Semi-implicit: `α⁺ = α + ts α̇(s, α)` explicitly (the gain law is discontinuous in
    /// `|s| − μ`; its rate is bounded by `max(ω1 sqrt(γ1/2), η)`), then the super-twisting part
    /// implicitly with `k1 = α⁺`, `k2 = β(α⁺)/2` as [`SuperTwisting`]'s implicit step.
    fn implicit_step(
        &mut self,
        ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        w: &[T],
        r: &mut [T],
        dw: &mut [T],
    ) {
        let m = self.m;
        // the explicit rates of α (and v, overwritten below)
        self.eval(ctx, s, w, r, dw);
        let half = T::lit(0.5);
        for i in 0..m {
            let alpha = w[m + i] + ts * dw[m + i];
            let k2 = half * self.beta(alpha);
            let p = s[i] + ts * w[i];
            let (y, zeta) = scalar_sta(p, T::one(), ts * alpha, ts * ts * k2);
            dw[i] = -k2 * zeta;
            r[i] = alpha * sig_half(y) - (w[i] + ts * dw[i]);
        }
    }
    /// Conditioning: `α⁺` as in the implicit step (or frozen), `v⁺ = α⁺ sig^(1/2)(s̄⁺) − r̄`.
    fn implicit_condition(
        &mut self,
        _ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        s_next: &[T],
        r_bar: &[T],
        adapt: bool,
        w: &[T],
        dw: &mut [T],
    ) {
        let m = self.m;
        for i in 0..m {
            let alpha = w[m + i];
            let rate = if !adapt {
                T::zero()
            } else if alpha > self.alpha_min {
                self.rate * sgn(s[i].abs() - self.mu)
            } else {
                self.eta
            };
            dw[m + i] = rate;
            let alpha_next = alpha + ts * rate;
            dw[i] = (alpha_next * sig_half(s_next[i]) - r_bar[i] - w[i]) / ts;
        }
    }
}

/// Result of [`AdaptiveStaParams::check`]: the gain conditions of the Shtessel–Taleb–Plestan
/// law in the parameterisation of [`AdaptiveSuperTwisting`], with all the numbers.
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveStaReport {
    /// The bound `L` on `|ρ̇|` (per component) the check was made for.
    pub lipschitz: f64,
    /// `ε` of the parameters.
    pub epsilon: f64,
    /// `λ` of the parameters.
    pub lambda: f64,
    /// Smallest gain for which the Lyapunov function decreases:
    /// `α* = 2ε + (8ε³ + 4εL + L²/(2ε))/λ`.
    pub alpha_star: f64,
    /// `β* = 2εα* + λ + 4ε²` (the `β` tied to `α*` by the law's relation).
    pub beta_star: f64,
    /// Growth/decay rate of `α` outside/inside the band: `ω1 sqrt(γ1/2)`.
    pub alpha_rate: f64,
    /// The implied rate of `β`: `β̇ = 2ε α̇`, so `|β̇| = 2ε ω1 sqrt(γ1/2)` (STP's `ω2 sqrt(γ2/2)`).
    pub beta_rate: f64,
    /// `α(0) > α*`.
    pub alpha0_sufficient: bool,
    /// `α_m > α*`: since `α(t) ≥ α_m` for all t (below `α_m` it grows), the decrease then
    /// holds at every instant, adaptation included, and `s` reaches 0 in finite time.
    pub alpha_min_sufficient: bool,
    /// Upper bound on the time `α` needs to grow from `α(0)` to `α*` while `|s| > μ`:
    /// `max(0, α* − α(0))/(ω1 sqrt(γ1/2))`.
    pub growth_time: f64,
    /// `λ_min(P)`, `P = [[λ + 4ε², −2ε], [−2ε, 1]]`.
    pub lambda_min_p: f64,
    /// `λ_max(P)`.
    pub lambda_max_p: f64,
}

impl AdaptiveStaReport {
    /// `λ_min` of the worst-case matrix `M(α) = −(AᵀP + PA)` at gain `α` (`≤ 0` when
    /// `α ≤ α*`): `M = [[αλ − 2ελ − 8ε³ + 4εg, −g], [−g, 2ε]]`, worst over `g = ±L`.
    pub fn lambda_min_m(&self, alpha: f64) -> f64 {
        let (e, l, lam) = (self.epsilon, self.lipschitz, self.lambda);
        let c = alpha * lam - 2.0 * e * lam - 8.0 * e * e * e;
        [-l, l]
            .iter()
            .map(|&g| eig2(c + 4.0 * e * g, -g, 2.0 * e).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Decay constant `γ(α) = λ_min(M(α))/sqrt(λ_max(P))` of `V̇ ≤ −γ V^(1/2)` for
    /// `V = ζᵀPζ`, `ζ = [|s|^(1/2) sgn s; v + ρ]`, valid while the gain is at least `α`
    /// (0 when `α ≤ α*`).
    pub fn gamma(&self, alpha: f64) -> f64 {
        let lm = self.lambda_min_m(alpha);
        if alpha > self.alpha_star && lm > 0.0 {
            lm / libm::sqrt(self.lambda_max_p)
        } else {
            0.0
        }
    }
}

/// `V = ζᵀPζ` of [`AdaptiveStaParams::check`], `P = [[λ + 4ε², −2ε], [−2ε, 1]]`,
/// `ζ = [|s|^(1/2) sgn s; x2]`, `x2 = v + ρ`.
pub fn adaptive_sta_lyapunov(epsilon: f64, lambda: f64, s: f64, x2: f64) -> f64 {
    let z1 = libm::sqrt(s.abs()) * if s == 0.0 { 0.0 } else { s.signum() };
    (lambda + 4.0 * epsilon * epsilon) * z1 * z1 - 4.0 * epsilon * z1 * x2 + x2 * x2
}

impl AdaptiveStaParams {
    /// Checks the gains of [`AdaptiveSuperTwisting`] against a perturbation `ρ = [QB* d]_i`
    /// with `|ρ̇| ≤ L`, i.e. the loop `ṡ = −α|s|^(1/2) sgn s + v + ρ`, `v̇ = −(β/2) sgn s`.
    ///
    /// What is checked (Shtessel, Taleb & Plestan, Automatica 48(5), 2012, in this crate's
    /// parameterisation; derived here, not transcribed — the paper's full text was not
    /// available): their Lyapunov matrix `P = [[λ + 4ε², −2ε], [−2ε, 1]]` with
    /// `ζ = [|s|^(1/2) sgn s; v + ρ]` gives `|ζ1| V̇ = −ζᵀM ζ`,
    /// `M = [[αλ − 2ελ − 8ε³ + 4εg, −g], [−g, 2ε]]`, `g = ρ̇ sgn s ∈ [−L, L]` — the relation
    /// **`β = 2εα + λ + 4ε²`** is exactly what cancels the α-terms off the diagonal. `M > 0`
    /// for all such g iff **`α > α* = 2ε + (8ε³ + 4εL + L²/(2ε))/λ`** (the worst case is
    /// `g = −L`). Then `V̇ ≤ −γ(α) V^(1/2)` ([`AdaptiveStaReport::gamma`]). P does not depend
    /// on α, so the bound holds with a time-varying α(t) as long as `α(t) > α*`:
    ///
    /// * `α_m > α*` ([`AdaptiveStaReport::alpha_min_sufficient`]) is sufficient for
    ///   finite-time convergence of `s` to 0 with the adaptation running, because the law keeps
    ///   `α ≥ α_m`;
    /// * otherwise `α` grows at `ω1 sqrt(γ1/2)` while `|s| > μ` and reaches `α*` within
    ///   [`AdaptiveStaReport::growth_time`]; inside the band it decreases, so the result is the
    ///   paper's *real* sliding in a band around `|s| ≤ μ`, not `s = 0` (STP's gain-error terms
    ///   `(α − α*)²/(2γ1)` and the band width are not bounded here; the integration test
    ///   `tests/shtessel.rs` measures them).
    ///
    /// Not checked: STP's state-dependent term `|a1| ≤ δ1|s|^(1/2)` (δ1 = 0 here) and their
    /// bounds on the control coefficient `b` (here `QB*` is inverted exactly).
    pub fn check(&self, lipschitz: f64) -> Result<AdaptiveStaReport, ControlError> {
        let omega1 = positive("omega1", self.omega1)?;
        let gamma1 = positive("gamma1", self.gamma1)?;
        let e = positive("epsilon", self.epsilon)?;
        let lam = positive("lambda", self.lambda)?;
        let alpha_min = positive("alpha_min", self.alpha_min)?;
        let alpha0 = positive("alpha0", self.alpha0)?;
        let l = non_negative("lipschitz", lipschitz)?;
        let alpha_star = 2.0 * e + (8.0 * e * e * e + 4.0 * e * l + l * l / (2.0 * e)) / lam;
        let rate = omega1 * libm::sqrt(gamma1 / 2.0);
        let (pmin, pmax) = eig2(lam + 4.0 * e * e, -2.0 * e, 1.0);
        Ok(AdaptiveStaReport {
            lipschitz: l,
            epsilon: e,
            lambda: lam,
            alpha_star,
            beta_star: 2.0 * e * alpha_star + lam + 4.0 * e * e,
            alpha_rate: rate,
            beta_rate: 2.0 * e * rate,
            alpha0_sufficient: alpha0 > alpha_star,
            alpha_min_sufficient: alpha_min > alpha_star,
            growth_time: (alpha_star - alpha0).max(0.0) / rate,
            lambda_min_p: pmin,
            lambda_max_p: pmax,
        })
    }
}
