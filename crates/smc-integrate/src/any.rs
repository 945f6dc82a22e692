//! A stepper chosen at run time: [`StepperConfig`] names the method and its parameters,
//! [`AnyStepper`] dispatches to the concrete stepper by one `match` per step.

use crate::{DormandPrince, DpOptions, Euler, IntegrateError, OdeSystem, Rk4, Stats, Stepper};

/// Which stepper to build, with its parameters: the serialisable description of a
/// [`AnyStepper`].
///
/// With the `serde` feature it is internally tagged by `method` (`"euler"`, `"rk4"`,
/// `"dopri5"`), the other keys being the variant's fields, e.g. `{ method = "rk4", h = 1e-4 }`
/// or `{ method = "dopri5", rtol = 1e-6, atol = 1e-9 }` (missing [`DpOptions`] fields take
/// their [`DpOptions::default`] values).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "method", rename_all = "lowercase"))]
pub enum StepperConfig {
    /// Forward [`Euler`] with step `h`.
    Euler {
        /// Step size, `> 0`.
        h: f64,
    },
    /// Classical [`Rk4`] with step `h`.
    Rk4 {
        /// Step size, `> 0`.
        h: f64,
    },
    /// Adaptive [`DormandPrince`] 5(4) with the given options.
    Dopri5(DpOptions),
}

impl StepperConfig {
    /// The method's short name, as [`Stepper::name`] of the stepper it builds (`"euler"`,
    /// `"rk4"`, `"dopri5"`).
    pub fn name(&self) -> &'static str {
        match self {
            Self::Euler { .. } => "euler",
            Self::Rk4 { .. } => "rk4",
            Self::Dopri5(_) => "dopri5",
        }
    }

    /// The fixed step size `h` of Euler and RK4; `None` for the adaptive Dormand–Prince.
    pub fn fixed_step(&self) -> Option<f64> {
        match self {
            Self::Euler { h } | Self::Rk4 { h } => Some(*h),
            Self::Dopri5(_) => None,
        }
    }

    /// Integrator steps per sample period `ts` of a sampled-data loop: `round(ts / h)` (at
    /// least 1) for a fixed step `h`, and 1 for the adaptive method (one call per sample, which
    /// chooses its own steps).
    pub fn substeps_per_sample(&self, ts: f64) -> usize {
        match self.fixed_step() {
            Some(h) => ((ts / h).round() as usize).max(1),
            None => 1,
        }
    }

    /// Builds the stepper for systems of dimension `dim` (the parameters are validated here,
    /// as by the concrete constructors).
    pub fn build(&self, dim: usize) -> Result<AnyStepper, IntegrateError> {
        AnyStepper::new(self, dim)
    }
}

/// One of the crate's steppers, selected at run time (e.g. from a configuration file).
///
/// Each [`Stepper`] method is a `match` forwarding to the inner stepper, so results and
/// statistics are bit-identical to using that stepper directly. Code that knows its method
/// at compile time should still use the concrete type.
// One stepper is built per run and stepped millions of times: boxing the large Dormand–Prince
// variant would save a few hundred bytes once and add an indirection to every step.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyStepper {
    /// Forward Euler.
    Euler(Euler),
    /// Classical Runge–Kutta 4.
    Rk4(Rk4),
    /// Adaptive Dormand–Prince 5(4).
    Dopri5(DormandPrince),
}

impl AnyStepper {
    /// The stepper described by `config`, for systems of dimension `dim`.
    pub fn new(config: &StepperConfig, dim: usize) -> Result<Self, IntegrateError> {
        Ok(match *config {
            StepperConfig::Euler { h } => Self::Euler(Euler::new(h, dim)?),
            StepperConfig::Rk4 { h } => Self::Rk4(Rk4::new(h, dim)?),
            StepperConfig::Dopri5(o) => Self::Dopri5(DormandPrince::new(o, dim)?),
        })
    }

    /// The configuration this stepper was built from (Dormand–Prince: its options, not its
    /// `with_*` refinements).
    pub fn config(&self) -> StepperConfig {
        match self {
            Self::Euler(s) => StepperConfig::Euler { h: s.h() },
            Self::Rk4(s) => StepperConfig::Rk4 { h: s.h() },
            Self::Dopri5(s) => StepperConfig::Dopri5(*s.options()),
        }
    }

    /// The fixed step size of Euler and RK4; `None` for Dormand–Prince.
    pub fn fixed_step(&self) -> Option<f64> {
        match self {
            Self::Euler(s) => Some(s.h()),
            Self::Rk4(s) => Some(s.h()),
            Self::Dopri5(_) => None,
        }
    }

    /// The dimension given at construction.
    pub fn dim(&self) -> usize {
        match self {
            Self::Euler(s) => s.dim(),
            Self::Rk4(s) => s.dim(),
            Self::Dopri5(s) => s.dim(),
        }
    }

    /// Resets the inner stepper (work counters; Dormand–Prince also its step-size state).
    pub fn reset(&mut self) {
        match self {
            Self::Euler(s) => s.reset(),
            Self::Rk4(s) => s.reset(),
            Self::Dopri5(s) => s.reset(),
        }
    }
}

impl From<Euler> for AnyStepper {
    fn from(s: Euler) -> Self {
        Self::Euler(s)
    }
}

impl From<Rk4> for AnyStepper {
    fn from(s: Rk4) -> Self {
        Self::Rk4(s)
    }
}

impl From<DormandPrince> for AnyStepper {
    fn from(s: DormandPrince) -> Self {
        Self::Dopri5(s)
    }
}

impl Stepper for AnyStepper {
    fn name(&self) -> &'static str {
        match self {
            Self::Euler(s) => s.name(),
            Self::Rk4(s) => s.name(),
            Self::Dopri5(s) => s.name(),
        }
    }

    #[inline]
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError> {
        match self {
            Self::Euler(s) => s.step(sys, t, y, t_end),
            Self::Rk4(s) => s.step(sys, t, y, t_end),
            Self::Dopri5(s) => s.step(sys, t, y, t_end),
        }
    }

    fn stats(&self) -> &Stats {
        match self {
            Self::Euler(s) => s.stats(),
            Self::Rk4(s) => s.stats(),
            Self::Dopri5(s) => s.stats(),
        }
    }

    fn keeps_state_finite(&self) -> bool {
        match self {
            Self::Euler(s) => s.keeps_state_finite(),
            Self::Rk4(s) => s.keeps_state_finite(),
            Self::Dopri5(s) => s.keeps_state_finite(),
        }
    }
}
