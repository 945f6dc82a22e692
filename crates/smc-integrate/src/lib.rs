//! # smc-integrate
//!
//! Explicit ODE steppers for `ẏ = F(t, y)` that *borrow* the system on every step (the design of
//! diffsol / ode_solvers): [`Euler`], [`Rk4`] (fixed step) and [`DormandPrince`] 5(4)
//! (adaptive, error-controlled). The paper does not state its integrator; this crate supplies
//! the choice.
//!
//! * Every stepper owns its stage buffers, allocated once in `new`; [`Stepper::step`] allocates
//!   nothing and returns [`IntegrateError::DimensionMismatch`] if `y.len()` differs from the
//!   dimension given at construction.
//! * Steppers are generic over the system (`step<S>`): static dispatch in the loop.
//!   [`AnyStepper`] picks one of them at run time from a [`StepperConfig`] (serialisable with
//!   the `serde` feature).
//! * Failures are errors, never panics or silent NaN: [`IntegrateError::NonFinite`] (naming time
//!   and component), [`IntegrateError::StepUnderflow`], [`IntegrateError::StepBudgetExhausted`].
//!   On any error `y` still holds the last accepted state.
//! * The caller may modify `y` between two `step` calls (the simulator projects controller
//!   memory, e.g. clamps κ̂). [`DormandPrince`] therefore does **not** carry its FSAL derivative
//!   across `step` calls by default; see [`DormandPrince::with_fsal_reuse`].
//!
//! ```
//! use smc_integrate::{integrate, DormandPrince, DpOptions, FnSystem, Stepper};
//! // ẏ = -y, y(0) = 1  ⇒  y(1) = e^-1
//! let mut sys = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = -y[0]);
//! let mut dp = DormandPrince::new(DpOptions::default(), 1).unwrap();
//! let mut y = [1.0];
//! integrate(&mut dp, &mut sys, 0.0, 1.0, &mut y).unwrap();
//! assert!((y[0] - (-1.0f64).exp()).abs() < 1e-6);
//! assert!(dp.stats().accepted > 0);
//! ```
#![forbid(unsafe_code)]

mod any;
mod dopri;
mod fixed;

pub use any::{AnyStepper, StepperConfig};
pub use dopri::{DormandPrince, DpOptions};
pub use fixed::{Euler, Rk4, Rk4Fixed};

/// A first-order ODE system `ẏ = F(t, y)` written in place.
///
/// `&mut self` is for scratch buffers only: the result must depend on `(t, y)` alone, because
/// Runge–Kutta stages are trial points.
pub trait OdeSystem {
    /// The length of the state vector y.
    fn dim(&self) -> usize;
    /// Writes `F(t, y)` into `dy` (both of length [`OdeSystem::dim`]).
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]);
}

impl<S: OdeSystem + ?Sized> OdeSystem for &mut S {
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        (**self).rhs(t, y, dy)
    }
}

/// Adapts a closure `f(t, y, dy)` of a given dimension into an [`OdeSystem`].
#[derive(Clone, Debug)]
pub struct FnSystem<F> {
    dim: usize,
    f: F,
}

impl<F: FnMut(f64, &[f64], &mut [f64])> FnSystem<F> {
    /// Wraps `f`, a right-hand side of dimension `dim`.
    pub fn new(dim: usize, f: F) -> Self {
        Self { dim, f }
    }
}

impl<F: FnMut(f64, &[f64], &mut [f64])> OdeSystem for FnSystem<F> {
    fn dim(&self) -> usize {
        self.dim
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        (self.f)(t, y, dy)
    }
}

/// Work counters of a stepper since construction or its last `reset`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Number of right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Number of accepted steps.
    pub accepted: u64,
    /// Number of rejected step attempts (always 0 for fixed-step methods).
    pub rejected: u64,
}

/// Where a non-finite number was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NonFiniteSource {
    /// In the state after a step (or in a trial state that no smaller step could repair).
    State,
    /// In the derivative `F(t, y)` at an accepted state: no step size can repair it.
    Derivative,
}

impl core::fmt::Display for NonFiniteSource {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            NonFiniteSource::State => "state",
            NonFiniteSource::Derivative => "derivative",
        })
    }
}

/// Errors of the steppers. Numbers in the messages name the time, step and component.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// A state (or derivative) component became NaN or infinite.
    #[error("{source_kind} component {component} is non-finite ({value}) at t = {t}")]
    NonFinite {
        /// Time at which the non-finite value appeared (the end of the failed step for states).
        t: f64,
        /// 0-based index of the first non-finite component.
        component: usize,
        /// The offending value (NaN or ±∞).
        value: f64,
        /// Whether it was found in the state or in the derivative.
        source_kind: NonFiniteSource,
    },
    /// The adaptive step size fell below `h_min` (or below the resolution of `t`).
    #[error("step size underflow at t = {t}: h = {h:e} is below h_min = {h_min:e}")]
    StepUnderflow {
        /// Time of the last accepted state.
        t: f64,
        /// The step size that was required.
        h: f64,
        /// The configured minimum step.
        h_min: f64,
    },
    /// The budget of step attempts (`max_steps`, accepted + rejected) is used up.
    #[error("step budget exhausted at t = {t} after {steps} step attempts")]
    StepBudgetExhausted {
        /// Time of the last accepted state.
        t: f64,
        /// Step attempts made (accepted + rejected).
        steps: u64,
    },
    /// A slice had a length different from the dimension given at construction.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which slice or system was checked.
        what: &'static str,
        /// The stepper's dimension.
        expected: usize,
        /// The length found.
        got: usize,
    },
    /// A parameter was out of its admissible range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was required of it.
        reason: &'static str,
    },
}

/// A one-step method.
pub trait Stepper {
    /// A short name for reports (`"euler"`, `"rk4"`, `"dopri5"`).
    fn name(&self) -> &'static str;
    /// Take ONE accepted step from `t` toward `t_end` (never past it); returns the new time.
    ///
    /// Fixed-step methods take `h = min(h, t_end − t)`. Adaptive ones retry rejected steps
    /// internally. If `t ≥ t_end` nothing is done and `t` is returned. On error `y` is left
    /// at the state of time `t`.
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError>;
    /// Work counters.
    fn stats(&self) -> &Stats;
    /// `true` when every `Ok` of [`Stepper::step`] leaves a finite `y` (the step checks the
    /// new state and returns [`IntegrateError::NonFinite`] otherwise), so that a caller need
    /// not check it again. Default `false` (a foreign stepper promises nothing).
    fn keeps_state_finite(&self) -> bool {
        false
    }
}

/// Integrates `sys` from `t0` to `t1` (`t1 ≥ t0`) in place, calling [`Stepper::step`] until
/// `t1` is reached exactly.
pub fn integrate<St: Stepper, S: OdeSystem + ?Sized>(
    stepper: &mut St,
    sys: &mut S,
    t0: f64,
    t1: f64,
    y: &mut [f64],
) -> Result<(), IntegrateError> {
    check_interval(t0, t1)?;
    let mut t = t0;
    while t < t1 {
        let t_new = stepper.step(sys, t, y, t1)?;
        if t_new <= t {
            // Cannot happen for the steppers of this crate; guards a foreign Stepper.
            return Err(IntegrateError::StepUnderflow {
                t,
                h: t_new - t,
                h_min: 0.0,
            });
        }
        t = t_new;
    }
    Ok(())
}

pub(crate) fn check_interval(t0: f64, t1: f64) -> Result<(), IntegrateError> {
    if !t0.is_finite() {
        return Err(IntegrateError::InvalidParameter {
            name: "t0",
            value: t0,
            reason: "must be finite",
        });
    }
    if !t1.is_finite() || t1 < t0 {
        return Err(IntegrateError::InvalidParameter {
            name: "t1",
            value: t1,
            reason: "must be finite and not before t0 (forward integration only)",
        });
    }
    Ok(())
}

pub(crate) fn check_dims<S: OdeSystem + ?Sized>(
    dim: usize,
    sys: &S,
    y: &[f64],
) -> Result<(), IntegrateError> {
    if sys.dim() != dim {
        return Err(IntegrateError::DimensionMismatch {
            what: "system dimension",
            expected: dim,
            got: sys.dim(),
        });
    }
    if y.len() != dim {
        return Err(IntegrateError::DimensionMismatch {
            what: "state y",
            expected: dim,
            got: y.len(),
        });
    }
    Ok(())
}

/// Index and value of the first non-finite entry.
pub(crate) fn first_non_finite(v: &[f64]) -> Option<(usize, f64)> {
    v.iter().copied().enumerate().find(|(_, x)| !x.is_finite())
}

/// Validates a fixed step size.
pub(crate) fn check_h(h: f64) -> Result<(), IntegrateError> {
    if !(h.is_finite() && h > 0.0) {
        return Err(IntegrateError::InvalidParameter {
            name: "h",
            value: h,
            reason: "step size must be finite and positive",
        });
    }
    Ok(())
}

/// The step actually taken toward `t_end`: `h`, or the remainder if it is at most `h`
/// (within a relative 1e-9, so that an interval divisible by `h` is not ended by a sliver).
/// Returns `(h_taken, t_new, clipped)` with `t_new == t_end` exactly when clipped.
#[inline]
pub(crate) fn clip_step(t: f64, h: f64, t_end: f64) -> (f64, f64, bool) {
    let rem = t_end - t;
    if rem <= h * (1.0 + 1e-9) {
        (rem, t_end, true)
    } else {
        (h, t + h, false)
    }
}
