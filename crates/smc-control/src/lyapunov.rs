//! Theorem 2's Lyapunov function and rate bound as code, and the helpers to test the decrease on
//! a plant of one's own.
//!
//! The proof of Theorem 2 (eq. 29–38) takes, with `ξ1 = s/‖s‖^(1/2)` (eq. 29, so
//! `‖ξ1‖ = ‖s‖^(1/2)`), `ξ2 = σ` (eq. 30) and the bound κ of Assumption 4 / eq. (25),
//!
//! ```text
//! V2  = ½‖s‖ + ‖σ‖²/(4k2) + ½δ(κ − κ̂)²                               (eq. 33–37)
//! V̇2  = ½ŝᵀṡ + σᵀσ̇/(2k2) − δ(κ − κ̂)κ̂̇,   ŝ = s/‖s‖
//! V̇2 ≤ −½(k1‖ξ1‖ + k3‖ξ1‖²) = −½(k1‖s‖^(1/2) + k3‖s‖)                (eq. 38)
//! ```
//!
//! along the closed loop of eq. (32), provided `‖QB* d‖ ≤ ‖QB*‖κ‖s‖^(1/2)` (implied by
//! `‖d‖ ≤ κ‖s‖^(1/2)`, eq. 25) and `s ≠ 0`. For vector `s` the proof goes through with
//! `d/dt ½‖s‖ = ½ŝᵀṡ` (see `docs/theory.md`, "Vector-s note").
//!
//! * [`Theorem2Lyapunov`] evaluates V2, the three terms of V̇2 ([`Theorem2Rate`]) and the bound
//!   (38) on given `(s, ṡ, σ, σ̇, κ̂, κ̂̇)` or on the controller memory `w = [σ; κ̂]`, `ẇ`;
//! * (feature `std`) [`sliding_rate`] evaluates one closed-loop state: the controller's `u`,
//!   `s`, `ẇ`, the plant's `ż`, the surface's `ṡ` along it and the uncertainty as `s` sees it,
//!   `QB* d` of eq. (32) ([`LoopRate`]);
//! * (feature `std`) [`estimate_kappa`] samples `‖QB* d‖/‖s‖^(1/2)` over a box of times and
//!   states ([`StateBox`], [`Sampling`]) and reports the largest value with its point
//!   ([`KappaEstimate`]) — an estimate of the κ the theorem needs.

use smc_core::Real;

use crate::error::ControlError;
use crate::paper::PaperAstaGains;

/// `‖ξ1‖ = ‖s‖^(1/2)` with `ξ1 = s/‖s‖^(1/2)` of eq. (29) (0 at `s = 0`), into `xi1`; returns
/// `‖ξ1‖`. The proof's bound (38) is written in `‖ξ1‖` and `‖ξ1‖² = ‖s‖`.
pub fn theorem2_xi1<T: Real>(s: &[T], xi1: &mut [T]) -> T {
    let ns = smc_core::norm(s);
    if ns == T::zero() {
        xi1.iter_mut().for_each(|x| *x = T::zero());
        return ns;
    }
    let rs = ns.sqrt();
    for (x, &si) in xi1.iter_mut().zip(s) {
        *x = si / rs;
    }
    rs
}

/// Theorem 2's Lyapunov function `V2(s, σ, κ̂; κ, k2, δ)` (eq. 33–37) and its rate bound
/// (eq. 38) for the gains of the paper's law (26)–(28) and an uncertainty bound κ (eq. 25).
///
/// ```
/// use smc_control::{PaperAstaGains, Theorem2Lyapunov};
/// let ly = Theorem2Lyapunov::<f64>::new(&PaperAstaGains::DUFFING, 2.0).unwrap();
/// // V2 = ½·4 + 0²/(4k2) + ½·0.85·(2 − 1)²
/// assert!((ly.value(&[4.0], &[0.0], 1.0) - (2.0 + 0.425)).abs() < 1e-15);
/// // (38) at ‖s‖ = 4: −½(15·2 + 0.1·4)
/// assert!((ly.rate_bound(&[4.0]) + 15.2).abs() < 1e-14);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem2Lyapunov<T> {
    k1: T,
    k2: T,
    k3: T,
    delta: T,
    kappa: T,
}

/// The three terms of `V̇2` along the closed loop and the bound of eq. (38), as produced by
/// [`Theorem2Lyapunov::rate`]: `V̇2 = surface_term + integral_term + adaptation_term`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Theorem2Rate<T> {
    /// `½ŝᵀṡ = d/dt ½‖s‖` (0 at `s = 0`, where `‖s‖` is not differentiable).
    pub surface_term: T,
    /// `σᵀσ̇/(2k2) = d/dt ‖σ‖²/(4k2)`.
    pub integral_term: T,
    /// `−δ(κ − κ̂)κ̂̇ = d/dt ½δ(κ − κ̂)²`.
    pub adaptation_term: T,
    /// The right side of eq. (38): `−½(k1‖s‖^(1/2) + k3‖s‖)`.
    pub bound: T,
}

impl<T: Real> Theorem2Rate<T> {
    /// `V̇2`, the sum of the three terms (the left side of eq. 38).
    pub fn v_dot(&self) -> T {
        self.surface_term + self.integral_term + self.adaptation_term
    }
    /// `bound − V̇2`: non-negative exactly when (38) holds.
    pub fn margin(&self) -> T {
        self.bound - self.v_dot()
    }
    /// The size of the terms that are added, `|terms| + |bound|`: the scale of the rounding
    /// error of [`Theorem2Rate::margin`].
    pub fn scale(&self) -> T {
        self.surface_term.abs()
            + self.integral_term.abs()
            + self.adaptation_term.abs()
            + self.bound.abs()
    }
    /// Whether (38) holds up to a relative tolerance: `V̇2 ≤ bound + rel_tol · scale`.
    pub fn holds(&self, rel_tol: T) -> bool {
        self.v_dot() <= self.bound + rel_tol * self.scale()
    }
}

impl<T: Real> Theorem2Lyapunov<T> {
    /// `V2` for the law's gains `k1, k2, k3, δ` (eq. 26–28; `κ̂(0)` is not used) and the
    /// uncertainty bound `κ ≥ 0` of eq. (25).
    ///
    /// # Errors
    /// [`ControlError::InvalidParameter`] naming `k1`, `k2`, `k3`, `delta` (finite and > 0) or
    /// `kappa` (finite and ≥ 0).
    pub fn new(gains: &PaperAstaGains, kappa: f64) -> Result<Self, ControlError> {
        use crate::error::{non_negative, positive, to_real};
        Ok(Self {
            k1: to_real("k1", positive("k1", gains.k1)?)?,
            k2: to_real("k2", positive("k2", gains.k2)?)?,
            k3: to_real("k3", positive("k3", gains.k3)?)?,
            delta: to_real("delta", positive("delta", gains.delta)?)?,
            kappa: to_real("kappa", non_negative("kappa", kappa)?)?,
        })
    }

    /// The same function for another bound κ (eq. 25), e.g. one from [`estimate_kappa`].
    ///
    /// # Errors
    /// As [`Theorem2Lyapunov::new`] for `kappa`.
    pub fn with_kappa(self, kappa: f64) -> Result<Self, ControlError> {
        use crate::error::{non_negative, to_real};
        Ok(Self {
            kappa: to_real("kappa", non_negative("kappa", kappa)?)?,
            ..self
        })
    }

    /// κ of eq. (25).
    pub fn kappa(&self) -> T {
        self.kappa
    }

    /// `V2 = ½‖s‖ + ‖σ‖²/(4k2) + ½δ(κ − κ̂)²` (eq. 33–37).
    pub fn value(&self, s: &[T], sigma: &[T], kappa_hat: T) -> T {
        let half = T::lit(0.5);
        let e = self.kappa - kappa_hat;
        half * smc_core::norm(s)
            + dot(sigma, sigma) / (T::lit(4.0) * self.k2)
            + half * self.delta * e * e
    }

    /// [`Theorem2Lyapunov::value`] with the controller memory `w = [σ (m); κ̂]` of
    /// [`PaperAsta`](crate::PaperAsta) (eq. 27–28).
    ///
    /// # Panics
    /// If `w.len() != s.len() + 1`.
    pub fn value_of_memory(&self, s: &[T], w: &[T]) -> T {
        let m = s.len();
        assert_eq!(w.len(), m + 1, "w must be [sigma (m); kappa_hat]");
        self.value(s, &w[..m], w[m])
    }

    /// The right side of eq. (38): `−½(k1‖ξ1‖ + k3‖ξ1‖²) = −½(k1‖s‖^(1/2) + k3‖s‖)`.
    pub fn rate_bound(&self, s: &[T]) -> T {
        let ns = smc_core::norm(s);
        -(self.k1 * ns.sqrt() + self.k3 * ns) / T::lit(2.0)
    }

    /// `V̇2` along given rates (the three terms of the derivative of eq. 33–37) and the bound
    /// (38): `½ŝᵀṡ + σᵀσ̇/(2k2) − δ(κ − κ̂)κ̂̇` with `ṡ` along the closed loop (eq. 32, e.g. from
    /// [`sliding_rate`]) and `σ̇`, `κ̂̇` from the law (eq. 27–28, the controller's `ẇ`).
    pub fn rate(
        &self,
        s: &[T],
        s_dot: &[T],
        sigma: &[T],
        sigma_dot: &[T],
        kappa_hat: T,
        kappa_hat_dot: T,
    ) -> Theorem2Rate<T> {
        let ns = smc_core::norm(s);
        let surface_term = if ns == T::zero() {
            T::zero()
        } else {
            T::lit(0.5) * dot(s, s_dot) / ns
        };
        Theorem2Rate {
            surface_term,
            integral_term: dot(sigma, sigma_dot) / (T::lit(2.0) * self.k2),
            adaptation_term: -self.delta * (self.kappa - kappa_hat) * kappa_hat_dot,
            bound: self.rate_bound(s),
        }
    }

    /// [`Theorem2Lyapunov::rate`] with the memory `w = [σ; κ̂]` and its rate `ẇ = [σ̇; κ̂̇]`
    /// (eq. 27–28) of [`PaperAsta`](crate::PaperAsta).
    ///
    /// # Panics
    /// If `w` or `w_dot` does not have length `s.len() + 1`.
    pub fn rate_of_memory(&self, s: &[T], s_dot: &[T], w: &[T], w_dot: &[T]) -> Theorem2Rate<T> {
        let m = s.len();
        assert_eq!(w.len(), m + 1, "w must be [sigma (m); kappa_hat]");
        assert_eq!(
            w_dot.len(),
            m + 1,
            "w_dot must be [sigma_dot (m); kappa_hat_dot]"
        );
        self.rate(s, s_dot, &w[..m], &w_dot[..m], w[m], w_dot[m])
    }
}

fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = T::zero();
    for (&x, &y) in a.iter().zip(b) {
        acc += x * y;
    }
    acc
}

#[cfg(feature = "std")]
pub use self::loop_rate::{
    estimate_kappa, sliding_rate, KappaEstimate, LoopRate, Sampling, StateBox,
};

#[cfg(feature = "std")]
mod loop_rate {
    use nalgebra::allocator::Allocator;
    use nalgebra::{DefaultAllocator, Dim};
    use smc_core::{
        ControlOutput, Controller, NominalModel, Plant, PlantInput, Real, SlidingSurface,
    };
    use std::vec;
    use std::vec::Vec;

    use crate::error::ControlError;
    use crate::law::ReachingLaw;
    use crate::SlidingModeController;

    /// One closed-loop state evaluated: what [`sliding_rate`] returns.
    #[derive(Clone, Debug, PartialEq)]
    pub struct LoopRate<T> {
        /// The controller's input `u` (eq. 26), length m.
        pub u: Vec<T>,
        /// The sliding variable `s(z)` (eq. 9), length m.
        pub s: Vec<T>,
        /// `ṡ = (∂s/∂z) ż` along the plant (eq. 31–32), length m.
        pub s_dot: Vec<T>,
        /// The controller's memory rate `ẇ` (for the paper's law `[σ̇; κ̂̇]`, eq. 27–28).
        pub w_dot: Vec<T>,
        /// The plant's `ż = F(t, z, u, s)`, length n.
        pub z_dot: Vec<T>,
        /// The uncertainty as the surface sees it: `(∂s/∂z)(ż − a(t, z) − B* u)` with the
        /// nominal model's drift `a` and input matrix `B*`. For a truth plant
        /// `ż = a + B*(u + d)` this is `QB* d`, the disturbance term of eq. (32); for any other
        /// plant it is the whole model mismatch projected on `s`.
        pub qb_d: Vec<T>,
    }

    /// Evaluates a closed-loop state `(t, z, w)` of `plant` under the paper's controller
    /// (eq. 26): the controller's `u`, `s` and `ẇ`, the plant's `ż` with `PlantInput { u, s }`,
    /// `ṡ` from the controller's surface along that `ż` (eq. 31–32), and the uncertainty term
    /// `QB* d` of eq. (32) (see [`LoopRate::qb_d`]).
    ///
    /// With [`Theorem2Lyapunov::rate_of_memory`](crate::Theorem2Lyapunov::rate_of_memory)`(s,
    /// s_dot, w, w_dot)` this is everything a property test of eq. (38) on a plant needs.
    /// Allocates the result (a test helper, not for the hot loop).
    ///
    /// # Panics
    /// If `z` does not have the controller's n, `w` its memory length, or the plant's
    /// dimensions differ from the controller's.
    pub fn sliding_rate<T, P, S, Nm, R, N, M>(
        plant: &mut P,
        controller: &mut SlidingModeController<T, S, Nm, R, N, M>,
        t: T,
        z: &[T],
        w: &[T],
    ) -> LoopRate<T>
    where
        T: Real,
        P: Plant<T> + ?Sized,
        S: SlidingSurface<T>,
        Nm: NominalModel<T>,
        R: ReachingLaw<T>,
        N: Dim,
        M: Dim,
        DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
    {
        let n = controller.state_dim();
        let m = controller.input_dim();
        let q = controller.memory_dim();
        assert_eq!(z.len(), n, "z must have the controller's state dimension");
        assert_eq!(w.len(), q, "w must have the controller's memory dimension");
        assert_eq!(
            plant.state_dim(),
            n,
            "plant and controller state dimensions"
        );
        assert_eq!(
            plant.input_dim(),
            m,
            "plant and controller input dimensions"
        );
        let zero = T::zero();
        let (mut u, mut s, mut w_dot) = (vec![zero; m], vec![zero; m], vec![zero; q]);
        controller.compute(
            t,
            z,
            w,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut w_dot,
            },
        );
        let mut z_dot = vec![zero; n];
        plant.rhs(t, z, PlantInput { u: &u, s: &s }, &mut z_dot);
        let surface = controller.surface();
        let (mut s2, mut s_dot) = (vec![zero; m], vec![zero; m]);
        surface.value_and_rate(z, &z_dot, &mut s2, &mut s_dot);
        // ż − a − B*u; (∂s/∂z) is linear in the rate argument.
        let model = controller.model();
        let mut mismatch = vec![zero; n];
        model.drift(t, z, &mut mismatch);
        let mut b = vec![zero; n * m];
        model.input_matrix_at(t, z, &mut b);
        for i in 0..n {
            let mut bu = zero;
            for j in 0..m {
                bu += b[i + n * j] * u[j];
            }
            mismatch[i] = z_dot[i] - mismatch[i] - bu;
        }
        let mut qb_d = vec![zero; m];
        surface.value_and_rate(z, &mismatch, &mut s2, &mut qb_d);
        LoopRate {
            u,
            s,
            s_dot,
            w_dot,
            z_dot,
            qb_d,
        }
    }

    /// A box of times and states `[t_lo, t_hi] × Π[lo_i, hi_i]` for [`estimate_kappa`].
    #[derive(Clone, Debug, PartialEq)]
    pub struct StateBox {
        /// Time interval `(t_lo, t_hi)`, `t_lo ≤ t_hi` (equal for a time-invariant plant).
        pub t: (f64, f64),
        /// Lower corner (length n).
        pub lo: Vec<f64>,
        /// Upper corner (length n), `lo_i ≤ hi_i`.
        pub hi: Vec<f64>,
    }

    /// How [`estimate_kappa`] samples the [`StateBox`].
    #[derive(Clone, Copy, Debug, PartialEq, Eq)]
    pub enum Sampling {
        /// A tensor grid with `per_axis ≥ 1` points on every state axis and on the time axis
        /// (ends included; 1 point is the midpoint; a degenerate time interval is one time):
        /// `per_axis^n` (× `per_axis`) evaluations.
        Grid {
            /// Points per axis.
            per_axis: usize,
        },
        /// `points` uniformly distributed points from a fixed-seed generator (SplitMix64):
        /// the same seed gives the same points on every machine.
        Random {
            /// Number of points.
            points: usize,
            /// Seed.
            seed: u64,
        },
    }

    /// The result of [`estimate_kappa`].
    #[derive(Clone, Debug, PartialEq)]
    pub struct KappaEstimate {
        /// `max ‖QB* d‖ / (‖QB*‖ ‖s‖^(1/2))` over the evaluated points: the smallest κ for
        /// which the disturbance step of the proof, `‖QB* d‖ ≤ ‖QB*‖κ‖s‖^(1/2)`, holds at
        /// every sampled point — the κ of [`Theorem2Lyapunov`](crate::Theorem2Lyapunov) and
        /// of eq. (25) as the proof of (38) uses it.
        pub kappa: f64,
        /// `max ‖QB* d‖ / ‖s‖^(1/2)` (= `kappa · ‖QB*‖`).
        pub qbd_ratio: f64,
        /// `‖QB*‖₂` of the controller.
        pub qb_norm: f64,
        /// Time of the worst point.
        pub worst_t: f64,
        /// State of the worst point (empty if no point was evaluated).
        pub worst_z: Vec<f64>,
        /// `‖s‖` at the worst point.
        pub worst_s_norm: f64,
        /// Points at which the ratio was evaluated.
        pub evaluated: usize,
        /// Points skipped because `‖s‖ ≤ s_min` (the ratio is singular on `s = 0`).
        pub skipped: usize,
        /// The largest `‖QB* d‖` seen at a skipped point: if it is not ≈ 0, the uncertainty does
        /// not vanish on the manifold and Assumption 4 (eq. 25) fails for every κ.
        pub skipped_max_qbd: f64,
    }

    /// Estimates the uncertainty bound κ of eq. (25) that Theorem 2 needs for `plant` under
    /// `controller`: samples `‖QB* d(t, z, u, s)‖ / ‖s‖^(1/2)` (with `QB* d` from
    /// [`sliding_rate`], so the uncertainty may depend on `u` and `s`) over `region`, and
    /// reports the largest value with its point.
    ///
    /// `w` is the controller memory at which `u` is evaluated (`None`: the controller's
    /// initial memory at each point); it matters only when the uncertainty depends on `u`.
    /// Points with `‖s‖ ≤ s_min` are skipped and counted.
    ///
    /// This is a sampled lower estimate of the supremum, not a bound: use a margin (and a
    /// finer grid where [`KappaEstimate::worst_z`] lies).
    ///
    /// # Errors
    /// [`ControlError::DimensionMismatch`] for corners of the wrong length or a `w` of the
    /// wrong length; [`ControlError::InvalidParameter`] for a non-finite or inverted box, a
    /// negative `s_min`, or zero points.
    pub fn estimate_kappa<P, S, Nm, R, N, M>(
        plant: &mut P,
        controller: &mut SlidingModeController<f64, S, Nm, R, N, M>,
        w: Option<&[f64]>,
        region: &StateBox,
        sampling: Sampling,
        s_min: f64,
    ) -> Result<KappaEstimate, ControlError>
    where
        P: Plant<f64> + ?Sized,
        S: SlidingSurface<f64>,
        Nm: NominalModel<f64>,
        R: ReachingLaw<f64>,
        N: Dim,
        M: Dim,
        DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
    {
        let n = controller.state_dim();
        for (what, v) in [("StateBox::lo", &region.lo), ("StateBox::hi", &region.hi)] {
            if v.len() != n {
                return Err(ControlError::DimensionMismatch {
                    what,
                    expected: n,
                    found: v.len(),
                });
            }
        }
        if let Some(w) = w {
            if w.len() != controller.memory_dim() {
                return Err(ControlError::DimensionMismatch {
                    what: "memory w",
                    expected: controller.memory_dim(),
                    found: w.len(),
                });
            }
        }
        let invalid = |name, value| ControlError::InvalidParameter {
            name,
            value,
            requirement: "finite, with lo <= hi",
        };
        let (t_lo, t_hi) = region.t;
        if !(t_lo.is_finite() && t_hi.is_finite() && t_lo <= t_hi) {
            return Err(invalid("StateBox::t", t_hi - t_lo));
        }
        for (&a, &b) in region.lo.iter().zip(&region.hi) {
            if !(a.is_finite() && b.is_finite() && a <= b) {
                return Err(invalid("StateBox::lo/hi", b - a));
            }
        }
        crate::error::non_negative("s_min", s_min)?;
        let count = match sampling {
            Sampling::Grid { per_axis }
            | Sampling::Random {
                points: per_axis, ..
            } if per_axis == 0 => {
                return Err(ControlError::InvalidParameter {
                    name: "points",
                    value: 0.0,
                    requirement: ">= 1",
                })
            }
            Sampling::Grid { per_axis } => {
                let t_axis = if t_lo == t_hi { 1 } else { per_axis };
                (0..n).fold(t_axis, |acc: usize, _| acc.saturating_mul(per_axis))
            }
            Sampling::Random { points, .. } => points,
        };
        let qb_norm = controller.qb_norm();
        let mut est = KappaEstimate {
            kappa: 0.0,
            qbd_ratio: 0.0,
            qb_norm,
            worst_t: t_lo,
            worst_z: Vec::new(),
            worst_s_norm: 0.0,
            evaluated: 0,
            skipped: 0,
            skipped_max_qbd: 0.0,
        };
        let mut rng = SplitMix64(match sampling {
            Sampling::Random { seed, .. } => seed,
            Sampling::Grid { .. } => 0,
        });
        let mut z = vec![0.0; n];
        let mut w0 = vec![0.0; controller.memory_dim()];
        // coordinate k of point `idx` in [lo, hi]
        let grid = |lo: f64, hi: f64, i: usize, p: usize| {
            if p == 1 {
                0.5 * (lo + hi)
            } else {
                lo + (hi - lo) * (i as f64) / ((p - 1) as f64)
            }
        };
        for idx in 0..count {
            let t = match sampling {
                Sampling::Grid { per_axis } => {
                    let mut rest = idx;
                    for (k, zk) in z.iter_mut().enumerate() {
                        *zk = grid(region.lo[k], region.hi[k], rest % per_axis, per_axis);
                        rest /= per_axis;
                    }
                    if t_lo == t_hi {
                        t_lo
                    } else {
                        grid(t_lo, t_hi, rest % per_axis, per_axis)
                    }
                }
                Sampling::Random { .. } => {
                    for (k, zk) in z.iter_mut().enumerate() {
                        *zk = region.lo[k] + (region.hi[k] - region.lo[k]) * rng.unit();
                    }
                    t_lo + (t_hi - t_lo) * rng.unit()
                }
            };
            let wk: &[f64] = match w {
                Some(w) => w,
                None => {
                    controller.init_memory(t, &z, &mut w0);
                    &w0
                }
            };
            let lr = sliding_rate(plant, controller, t, &z, wk);
            let ns = smc_core::norm(&lr.s);
            let nd = smc_core::norm(&lr.qb_d);
            if !(ns > s_min) {
                est.skipped += 1;
                if nd > est.skipped_max_qbd || nd.is_nan() {
                    est.skipped_max_qbd = nd;
                }
                continue;
            }
            est.evaluated += 1;
            let ratio = nd / ns.sqrt();
            if ratio > est.qbd_ratio || ratio.is_nan() || est.worst_z.is_empty() {
                est.qbd_ratio = ratio;
                est.worst_t = t;
                est.worst_z.clone_from(&z);
                est.worst_s_norm = ns;
            }
        }
        est.kappa = if qb_norm > 0.0 {
            est.qbd_ratio / qb_norm
        } else {
            f64::INFINITY
        };
        Ok(est)
    }

    /// SplitMix64 (Steele, Lea & Flood 2014): a tiny, fixed, portable generator for the sample
    /// points.
    struct SplitMix64(u64);

    impl SplitMix64 {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = self.0;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        }
        /// Uniform in [0, 1) with 53 random bits.
        fn unit(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
        }
    }
}
