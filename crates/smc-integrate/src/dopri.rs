//! The Dormand–Prince 5(4) embedded Runge–Kutta pair with adaptive step-size control.
//!
//! Tableau: J. R. Dormand and P. J. Prince, "A family of embedded Runge–Kutta formulae",
//! J. Comput. Appl. Math. 6 (1980); the fifth-order solution is propagated (local
//! extrapolation) and the embedded fourth-order one only estimates the error.

use crate::{
    check_dims, clip_step, first_non_finite, IntegrateError, NonFiniteSource, OdeSystem, Stats,
    Stepper,
};

// Nodes.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
// Coupling coefficients.
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (= the last row of A: first same as last).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights e = b(5) − b(4), b(4) = [5179/57600, 0, 7571/16695, 393/640,
// −92097/339200, 187/2100, 1/40].
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;

// Dense-output coefficients of DOPRI5's continuous extension (HNW I, II.6, `CONTD5`).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Step-size controller constants (Hairer–Nørsett–Wanner, DOPRI5).
const SAFETY: f64 = 0.9;
/// Largest shrink per attempt (h_new ≥ FAC_MIN · h).
const FAC_MIN: f64 = 0.2;
/// Largest growth per accepted step (h_new ≤ FAC_MAX · h).
const FAC_MAX: f64 = 10.0;
/// Default exponent β of the step-size controller
/// `h_new = h · SAFETY · err^(−(0.2 − 0.75β)) · err_old^β`: 0, the elementary controller (as
/// SciPy's RK45). HNW's DOPRI5 uses the PI value β = 0.04, available through
/// [`DormandPrince::with_pi_beta`]; see the type's docs for why it is not the default.
pub(crate) const BETA: f64 = 0.0;

/// Options of [`DormandPrince`].
///
/// The error of a trial step is measured in the mixed root-mean-square norm
///
/// ```text
/// err = sqrt( (1/n) Σ_i ( e_i / (atol + rtol · max(|y_i|, |y_new_i|)) )² )
/// ```
///
/// where `e = h Σ_j (b_j − b*_j) k_j` is the difference of the fifth- and fourth-order
/// solutions; the step is accepted iff `err ≤ 1`.
///
/// With the `serde` feature, missing fields deserialize to their [`DpOptions::default`] values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct DpOptions {
    /// Relative tolerance, `≥ 0`.
    pub rtol: f64,
    /// Absolute tolerance, `> 0` (it keeps the norm's weights positive at y = 0).
    pub atol: f64,
    /// First step size; `0` selects it automatically (Hairer's starting-step algorithm, one
    /// extra rhs evaluation).
    pub h_init: f64,
    /// Smallest step allowed, `≥ 0`; below it [`IntegrateError::StepUnderflow`] is returned.
    pub h_min: f64,
    /// Largest step allowed, `> 0` (may be `f64::INFINITY`).
    pub h_max: f64,
    /// Budget of step attempts (accepted + rejected) since construction or
    /// [`DormandPrince::reset`]; beyond it [`IntegrateError::StepBudgetExhausted`].
    pub max_steps: u64,
}

impl Default for DpOptions {
    /// `rtol = 1e-6`, `atol = 1e-9`, automatic first step, `h_min = 1e-12`, `h_max = ∞`,
    /// `max_steps = 10⁶`.
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            h_init: 0.0,
            h_min: 1e-12,
            h_max: f64::INFINITY,
            max_steps: 1_000_000,
        }
    }
}

impl DpOptions {
    /// Checks every field; the error names the offending one.
    pub fn validate(&self) -> Result<(), IntegrateError> {
        let bad = |name, value, reason| {
            Err(IntegrateError::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if !(self.rtol.is_finite() && self.rtol >= 0.0) {
            return bad("rtol", self.rtol, "must be finite and >= 0");
        }
        if !(self.atol.is_finite() && self.atol > 0.0) {
            return bad("atol", self.atol, "must be finite and > 0");
        }
        if !(self.h_min.is_finite() && self.h_min >= 0.0) {
            return bad("h_min", self.h_min, "must be finite and >= 0");
        }
        if !(self.h_max > 0.0 && self.h_max >= self.h_min) {
            return bad("h_max", self.h_max, "must be > 0 and >= h_min");
        }
        if !(self.h_init.is_finite() && self.h_init >= 0.0) {
            return bad(
                "h_init",
                self.h_init,
                "must be finite and >= 0 (0 = automatic)",
            );
        }
        if self.h_init > 0.0 && !(self.h_init >= self.h_min && self.h_init <= self.h_max) {
            return bad(
                "h_init",
                self.h_init,
                "must lie in [h_min, h_max] (or be 0)",
            );
        }
        if self.max_steps == 0 {
            return bad("max_steps", 0.0, "must be >= 1");
        }
        Ok(())
    }
}

/// Adaptive Dormand–Prince 5(4) with an elementary (optionally PI) step-size controller.
///
/// *Requirements*: the rhs should be smooth between calls for the error estimate to mean
/// anything; at a discontinuity the controller shrinks the step until it passes, fails with
/// [`IntegrateError::StepUnderflow`] at `h_min`, or runs out of `max_steps`: the work is
/// always bounded by `7 · max_steps + 1` rhs evaluations.
///
/// *Control*: accepted steps use `h_new = h · clamp(0.9 · err^(−(0.2 − 0.75β)) · err_prev^β,
/// 0.2, 10)` (no growth directly after a rejection), with `β = 0` by default — the elementary
/// controller `h · 0.9 · err^(−1/5)` of SciPy's RK45 — and Hairer's PI value `β = 0.04` through
/// [`DormandPrince::with_pi_beta`]. In steady state (`err = err_prev`) that controller settles
/// at `err = 0.9^(1/(0.2 − 1.75β))`: 0.59 for β = 0, 0.45 for β = 0.04, 0.17 for β = 0.08.
/// For a smooth problem (`err ∝ h⁵`) the difference is a few per cent of the step, but on a
/// sliding-mode loop the error estimate of a step across the switching scales like `h^(1/2)`,
/// so the lower target costs about `(0.59/0.45)^2` times the steps (β = 0 is also
/// SciPy's RK45 controller, which makes comparisons with it direct); rejected steps retry with
/// `h · max(0.2, 0.9 · err^(−1/5))`. A trial step with a non-finite error is rejected and
/// shrunk by 0.2; if that drives `h` below `h_min`, [`IntegrateError::NonFinite`] is returned
/// (the trial state is what went bad). A non-finite derivative at the accepted state is
/// reported at once. The proposed step size carries over between `step` calls.
///
/// *FSAL*: the seventh stage equals `F(t_new, y_new)`, the first stage of the next step.
/// Because the caller may change `y` between calls (projection of controller memory) or the
/// system itself (a held sampled-data input), this stepper by default evaluates `F(t, y)` afresh
/// at the start of every `step` call (7 rhs evaluations per first attempt, 6 per retry, which
/// reuse `k1`). [`DormandPrince::with_fsal_reuse`] opts in to reuse when `t` and `y` are
/// bit-identical to the previous step's end (6 evaluations per step).
#[derive(Clone, Debug)]
pub struct DormandPrince {
    opts: DpOptions,
    dim: usize,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    k6: Vec<f64>,
    k7: Vec<f64>,
    ytmp: Vec<f64>,
    ynew: Vec<f64>,
    y_last: Vec<f64>,
    t_last: f64,
    fsal_valid: bool,
    fsal_reuse: bool,
    /// PI exponent β (0 = the elementary controller).
    beta: f64,
    /// Proposed next step (0 = not yet chosen).
    h_next: f64,
    err_old: f64,
    stats: Stats,
    /// Dense output ([`DormandPrince::with_dense_output`]): the state at the start of the last
    /// accepted step (empty while disabled), that step's start time and size.
    dense_y0: Vec<f64>,
    dense_t0: f64,
    dense_h: f64,
}

impl DormandPrince {
    /// A stepper for systems of dimension `dim`; the options are validated here.
    pub fn new(opts: DpOptions, dim: usize) -> Result<Self, IntegrateError> {
        opts.validate()?;
        let z = || vec![0.0; dim];
        Ok(Self {
            opts,
            dim,
            k1: z(),
            k2: z(),
            k3: z(),
            k4: z(),
            k5: z(),
            k6: z(),
            k7: z(),
            ytmp: z(),
            ynew: z(),
            y_last: z(),
            t_last: f64::NAN,
            fsal_valid: false,
            fsal_reuse: false,
            beta: BETA,
            h_next: opts.h_init,
            err_old: 1e-4,
            stats: Stats::default(),
            dense_y0: Vec::new(),
            dense_t0: f64::NAN,
            dense_h: 0.0,
        })
    }

    /// Enables (or disables) dense output: each accepted step then keeps a copy of its start
    /// state, so that [`DormandPrince::dense`] can evaluate the solution anywhere inside the
    /// last accepted step (one copy of `y` per step; nothing else changes: the steps and the
    /// solution are bit-identical with and without it).
    pub fn with_dense_output(mut self, on: bool) -> Self {
        self.dense_y0 = if on { vec![0.0; self.dim] } else { Vec::new() };
        self.dense_t0 = f64::NAN;
        self.dense_h = 0.0;
        self
    }

    /// The last accepted step `(t0, h)` covered by [`DormandPrince::dense`], or `None` when dense
    /// output is off or no step was accepted since it was enabled (or since
    /// [`DormandPrince::reset`]).
    pub fn dense_step(&self) -> Option<(f64, f64)> {
        (!self.dense_y0.is_empty() && self.dense_h > 0.0).then_some((self.dense_t0, self.dense_h))
    }

    /// The continuous extension of the last accepted step at `t0 + θh`, `θ ∈ [0, 1]`, into `out`:
    /// the fourth-order interpolant of Dormand & Prince (Hairer–Nørsett–Wanner I, II.6, the
    /// `CONTD5` of DOPRI5; the same polynomial as SciPy's `RK45` dense output), exact at both
    /// ends (`θ = 0`: the start state; `θ = 1`: the accepted state). Uses the stages of that
    /// step, so it is valid only until the next `step` call. Returns `false` (and leaves `out`
    /// alone) when [`DormandPrince::dense_step`] is `None` or `out.len()` differs from the
    /// dimension.
    pub fn dense(&self, theta: f64, out: &mut [f64]) -> bool {
        if self.dense_step().is_none() || out.len() != self.dim {
            return false;
        }
        let h = self.dense_h;
        let th = theta;
        let th1 = 1.0 - th;
        for i in 0..self.dim {
            let y0 = self.dense_y0[i];
            let ydiff = self.ynew[i] - y0;
            let bspl = h * self.k1[i] - ydiff;
            let r4 = ydiff - h * self.k7[i] - bspl;
            let r5 = h
                * (D1 * self.k1[i]
                    + D3 * self.k3[i]
                    + D4 * self.k4[i]
                    + D5 * self.k5[i]
                    + D6 * self.k6[i]
                    + D7 * self.k7[i]);
            out[i] = y0 + th * (ydiff + th1 * (bspl + th * (r4 + th1 * r5)));
        }
        true
    }

    /// Enables (or disables) reuse of the FSAL stage across `step` calls. It is used only if the
    /// next call starts at the previous end time with a bit-identical `y`; the caller must also
    /// guarantee that the system's rhs did not change in between (no held input updated).
    pub fn with_fsal_reuse(mut self, on: bool) -> Self {
        self.fsal_reuse = on;
        self.fsal_valid = false;
        self
    }

    /// Sets the exponent β of the PI step-size controller
    /// `h_new = h · 0.9 · err^(−(0.2 − 0.75β)) · err_old^β` (default 0.04, Hairer's DOPRI5;
    /// `β = 0` is the elementary controller `h · 0.9 · err^(−1/5)` that SciPy's RK45 uses).
    /// Requires `0 ≤ β ≤ 0.1` (HNW II.4 recommend β ≤ 0.08).
    pub fn with_pi_beta(mut self, beta: f64) -> Result<Self, IntegrateError> {
        if !(beta.is_finite() && (0.0..=0.1).contains(&beta)) {
            return Err(IntegrateError::InvalidParameter {
                name: "beta",
                value: beta,
                reason: "PI exponent must lie in [0, 0.1]",
            });
        }
        self.beta = beta;
        Ok(self)
    }

    /// The PI exponent β of the step-size controller (see [`DormandPrince::with_pi_beta`]).
    pub fn pi_beta(&self) -> f64 {
        self.beta
    }

    /// The options.
    pub fn options(&self) -> &DpOptions {
        &self.opts
    }

    /// The dimension given at construction.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The step size the controller proposes for the next step (0 before the first step when
    /// `h_init` is automatic).
    pub fn proposed_step(&self) -> f64 {
        self.h_next
    }

    /// Resets the counters (and with them the `max_steps` budget), the step-size history and
    /// the FSAL cache, as if newly constructed.
    pub fn reset(&mut self) {
        self.stats = Stats::default();
        self.h_next = self.opts.h_init;
        self.err_old = 1e-4;
        self.fsal_valid = false;
        self.dense_h = 0.0;
    }

    /// The weight `1 / (atol + rtol · max(|a|, |b|))` of the error norm.
    #[inline]
    fn weight(&self, a: f64, b: f64) -> f64 {
        1.0 / (self.opts.atol + self.opts.rtol * a.abs().max(b.abs()))
    }

    /// Hairer's starting step (HNW I, II.4); uses `k1 = F(t, y)` and one more evaluation.
    fn initial_step<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &[f64]) -> f64 {
        let n = self.dim.max(1) as f64;
        let (mut d0, mut d1) = (0.0, 0.0);
        for i in 0..self.dim {
            let w = self.weight(y[i], y[i]);
            d0 += (y[i] * w).powi(2);
            d1 += (self.k1[i] * w).powi(2);
        }
        let (d0, d1) = ((d0 / n).sqrt(), (d1 / n).sqrt());
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.opts.h_max);
        for i in 0..self.dim {
            self.ytmp[i] = y[i] + h0 * self.k1[i];
        }
        sys.rhs(t + h0, &self.ytmp, &mut self.k2);
        self.stats.rhs_evals += 1;
        let mut d2 = 0.0;
        for i in 0..self.dim {
            let w = self.weight(y[i], y[i]);
            d2 += ((self.k2[i] - self.k1[i]) * w).powi(2);
        }
        let d2 = (d2 / n).sqrt() / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        // `f64::min` ignores a NaN h1 (non-finite trial derivative): fall back to 100·h0.
        (100.0 * h0)
            .min(h1)
            .min(self.opts.h_max)
            .max(self.opts.h_min)
    }

    /// Stages 2–7 of a trial step of size `h` from `(t, y)` with `k1` already set; writes the
    /// fifth-order solution into `ynew` and returns the error norm (possibly NaN/∞).
    fn attempt<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, y: &[f64], h: f64) -> f64 {
        let n = self.dim;
        for i in 0..n {
            self.ytmp[i] = y[i] + h * A21 * self.k1[i];
        }
        sys.rhs(t + C2 * h, &self.ytmp, &mut self.k2);
        for i in 0..n {
            self.ytmp[i] = y[i] + h * (A31 * self.k1[i] + A32 * self.k2[i]);
        }
        sys.rhs(t + C3 * h, &self.ytmp, &mut self.k3);
        for i in 0..n {
            self.ytmp[i] = y[i] + h * (A41 * self.k1[i] + A42 * self.k2[i] + A43 * self.k3[i]);
        }
        sys.rhs(t + C4 * h, &self.ytmp, &mut self.k4);
        for i in 0..n {
            self.ytmp[i] = y[i]
                + h * (A51 * self.k1[i] + A52 * self.k2[i] + A53 * self.k3[i] + A54 * self.k4[i]);
        }
        sys.rhs(t + C5 * h, &self.ytmp, &mut self.k5);
        for i in 0..n {
            self.ytmp[i] = y[i]
                + h * (A61 * self.k1[i]
                    + A62 * self.k2[i]
                    + A63 * self.k3[i]
                    + A64 * self.k4[i]
                    + A65 * self.k5[i]);
        }
        sys.rhs(t + h, &self.ytmp, &mut self.k6);
        for i in 0..n {
            self.ynew[i] = y[i]
                + h * (B1 * self.k1[i]
                    + B3 * self.k3[i]
                    + B4 * self.k4[i]
                    + B5 * self.k5[i]
                    + B6 * self.k6[i]);
        }
        sys.rhs(t + h, &self.ynew, &mut self.k7);
        self.stats.rhs_evals += 6;
        let mut acc = 0.0;
        for i in 0..n {
            let e = h
                * (E1 * self.k1[i]
                    + E3 * self.k3[i]
                    + E4 * self.k4[i]
                    + E5 * self.k5[i]
                    + E6 * self.k6[i]
                    + E7 * self.k7[i]);
            let r = e * self.weight(y[i], self.ynew[i]);
            acc += r * r;
        }
        (acc / n.max(1) as f64).sqrt()
    }

    /// Evaluates `k1 = F(t, y)` (or reuses the FSAL stage) and checks it.
    fn first_stage<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
    ) -> Result<(), IntegrateError> {
        let reuse = self.fsal_reuse && self.fsal_valid && t == self.t_last && {
            y.iter()
                .zip(&self.y_last)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        };
        if reuse {
            core::mem::swap(&mut self.k1, &mut self.k7);
        } else {
            sys.rhs(t, y, &mut self.k1);
            self.stats.rhs_evals += 1;
        }
        self.fsal_valid = false;
        if let Some((component, value)) = first_non_finite(&self.k1) {
            return Err(IntegrateError::NonFinite {
                t,
                component,
                value,
                source_kind: NonFiniteSource::Derivative,
            });
        }
        Ok(())
    }

    /// Commits `ynew` as the state at `t_new`.
    fn accept(&mut self, t0: f64, h: f64, t_new: f64, y: &mut [f64]) {
        if !self.dense_y0.is_empty() {
            self.dense_y0.copy_from_slice(y);
            self.dense_t0 = t0;
            self.dense_h = h;
        }
        y.copy_from_slice(&self.ynew);
        self.stats.accepted += 1;
        if self.fsal_reuse {
            self.y_last.copy_from_slice(y);
            self.t_last = t_new;
            self.fsal_valid = true;
        }
    }

    /// One Dormand–Prince step of the given size `h` with no error control (for convergence
    /// studies and fixed-step use). Updates `y` and returns the error-norm estimate of the step.
    /// Counts as an accepted step; the adaptive state (proposed `h`) is untouched.
    pub fn step_fixed<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<f64, IntegrateError> {
        check_dims(self.dim, sys, y)?;
        crate::check_h(h)?;
        self.first_stage(sys, t, y)?;
        let err = self.attempt(sys, t, y, h);
        if let Some((component, value)) = first_non_finite(&self.ynew) {
            return Err(IntegrateError::NonFinite {
                t: t + h,
                component,
                value,
                source_kind: NonFiniteSource::State,
            });
        }
        self.accept(t, h, t + h, y);
        Ok(err)
    }
}

impl Stepper for DormandPrince {
    fn name(&self) -> &'static str {
        "dopri5"
    }

    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError> {
        check_dims(self.dim, sys, y)?;
        crate::check_interval(t, t_end.max(t))?;
        if t >= t_end {
            return Ok(t);
        }
        self.first_stage(sys, t, y)?;
        let mut h = if self.h_next > 0.0 {
            self.h_next
        } else {
            self.initial_step(sys, t, y)
        };
        h = h.min(self.opts.h_max);
        let mut rejected_here = false;
        loop {
            let steps = self.stats.accepted + self.stats.rejected;
            if steps >= self.opts.max_steps {
                self.h_next = h;
                return Err(IntegrateError::StepBudgetExhausted { t, steps });
            }
            let (hh, t_new, clipped) = clip_step(t, h, t_end);
            // A clipped remainder may be shorter than h_min; only a controller-chosen h counts.
            if (!clipped && h < self.opts.h_min) || t_new <= t {
                self.h_next = h;
                return Err(IntegrateError::StepUnderflow {
                    t,
                    h,
                    h_min: self.opts.h_min,
                });
            }
            let err = self.attempt(sys, t, y, hh);
            if err <= 1.0 {
                if let Some((component, value)) = first_non_finite(&self.ynew) {
                    // Unreachable with a finite err unless ±∞ cancelled; report, don't commit.
                    return Err(IntegrateError::NonFinite {
                        t: t_new,
                        component,
                        value,
                        source_kind: NonFiniteSource::State,
                    });
                }
                let mut fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    let alpha = 0.2 - 0.75 * self.beta;
                    (SAFETY * err.powf(-alpha) * self.err_old.powf(self.beta))
                        .clamp(FAC_MIN, FAC_MAX)
                };
                if rejected_here {
                    fac = fac.min(1.0);
                }
                let mut h_new = hh * fac;
                if clipped && fac >= 1.0 {
                    // Do not let a short final sliver shrink the proposal for the next call.
                    h_new = h_new.max(h);
                }
                self.h_next = h_new.min(self.opts.h_max);
                self.err_old = err.max(1e-4);
                self.accept(t, hh, t_new, y);
                return Ok(t_new);
            }
            self.stats.rejected += 1;
            rejected_here = true;
            if err.is_finite() {
                h = hh * (SAFETY * err.powf(-0.2)).max(FAC_MIN);
            } else {
                h = hh * FAC_MIN;
                if h < self.opts.h_min || t + h <= t {
                    let (component, value) = first_non_finite(&self.ynew)
                        .or_else(|| first_non_finite(&self.k7))
                        .unwrap_or((0, err));
                    self.h_next = h;
                    return Err(IntegrateError::NonFinite {
                        t: t_new,
                        component,
                        value,
                        source_kind: NonFiniteSource::State,
                    });
                }
            }
        }
    }

    fn stats(&self) -> &Stats {
        &self.stats
    }
}
