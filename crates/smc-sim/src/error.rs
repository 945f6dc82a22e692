//! Errors: [`ConfigError`] (nothing was simulated) and [`Fault`] (a run stopped early; the
//! partial record is kept in the [`crate::SimOutcome`]).

use core::fmt;

/// A problem found before the first step: bad options, mismatched dimensions, a non-finite
/// initial condition. Nothing was simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The record of the output grid cannot be allocated (never reserved beyond what the
    /// machine provides: the run is refused instead of aborting the process).
    #[error("the record of {points} output points needs {bytes} bytes, which cannot be allocated: use a larger dt_out")]
    RecordTooLarge {
        /// Grid points.
        points: usize,
        /// Bytes asked for.
        bytes: u128,
    },
    /// Two parts disagree on a dimension.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was being checked.
        what: &'static str,
        /// The required length.
        expected: usize,
        /// The length found.
        got: usize,
    },
    /// An option is out of its admissible range.
    #[error("invalid option {name} = {value}: {requirement}")]
    InvalidOption {
        /// The option: the name of the [`crate::SimOptions`] field (`"t0"`, `"t_final"`,
        /// `"dt_out"`, `"divergence_bound"`, `"max_steps"`, `"max_wall_seconds"`,
        /// `"reach_eps"`) or of the [`crate::Mode::Sampled`] field (`"ts"`, `"substeps"`).
        /// [`ConfigError::option`] gives it for every variant that concerns an option.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The initial plant state or the controller's initial memory is NaN or infinite.
    #[error("non-finite initial value {what}[{index}] = {value}")]
    NonFiniteInitial {
        /// `"z0"` or the controller memory.
        what: &'static str,
        /// Component index (0-based).
        index: usize,
        /// The value.
        value: f64,
    },
    /// The initial state already violates the divergence bound.
    #[error("initial state has ‖z0‖ = {norm:e} beyond the divergence bound {bound:e}")]
    InitialBeyondBound {
        /// ‖z0‖.
        norm: f64,
        /// The bound.
        bound: f64,
    },
    /// The output grid would need more points than the configured maximum.
    #[error("output grid needs {points} points, more than the maximum {max}")]
    GridTooLarge {
        /// Points required by `(t_final − t0)/dt_out`.
        points: u64,
        /// The limit.
        max: u64,
    },
}

impl ConfigError {
    /// The option this error is about, named as the [`crate::SimOptions`] (or
    /// [`crate::Mode::Sampled`]) field, so that callers can map it to their own keys without
    /// reading the message: the `name` of [`ConfigError::InvalidOption`], `"dt_out"` for
    /// [`ConfigError::GridTooLarge`] (the spacing that makes the grid too fine) and
    /// `"divergence_bound"` for [`ConfigError::InitialBeyondBound`]. `None` for the errors about
    /// the plant, the controller or the initial values themselves.
    pub fn option(&self) -> Option<&'static str> {
        match self {
            ConfigError::InvalidOption { name, .. } => Some(name),
            ConfigError::GridTooLarge { .. } | ConfigError::RecordTooLarge { .. } => Some("dt_out"),
            ConfigError::InitialBeyondBound { .. } => Some("divergence_bound"),
            ConfigError::DimensionMismatch { .. } | ConfigError::NonFiniteInitial { .. } => None,
        }
    }
}

/// Which signal turned non-finite.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Component {
    /// Plant state `z[i]` (0-based).
    State(usize),
    /// Control input `u[i]` (0-based).
    Control(usize),
    /// Controller memory `w[i]` (0-based), with its label.
    Memory(usize, smc_core::StateLabel),
}

impl fmt::Display for Component {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Component::State(i) => write!(f, "state z[{i}]"),
            Component::Control(i) => write!(f, "control u[{i}]"),
            Component::Memory(i, label) => match label.index {
                Some(k) => write!(f, "memory w[{i}] ({}{k})", label.name),
                None => write!(f, "memory w[{i}] ({})", label.name),
            },
        }
    }
}

/// Why a run stopped before `t_final`. Every variant names the time; the trajectory recorded up
/// to there is kept in [`crate::SimOutcome::record`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Fault {
    /// A state, control or memory value became NaN or infinite.
    #[error(
        "non-finite {component} = {value} at t = {t}; last finite state at t = {last_t}: z = {last_z:?}, w = {last_w:?}"
    )]
    NonFinite {
        /// Time at which the value appeared (end of the step that produced it, or the time of
        /// the evaluation that produced it).
        t: f64,
        /// Which component.
        component: Component,
        /// The value (NaN or ±∞).
        value: f64,
        /// Time of the last finite state.
        last_t: f64,
        /// Last finite plant state.
        last_z: Vec<f64>,
        /// Last finite controller memory.
        last_w: Vec<f64>,
    },
    /// ‖z‖ exceeded the divergence bound.
    #[error("divergence at t = {t}: ‖z‖ = {norm:e} exceeds the bound {bound:e}")]
    Diverged {
        /// Time of the first accepted state beyond the bound.
        t: f64,
        /// ‖z(t)‖.
        norm: f64,
        /// The bound.
        bound: f64,
    },
    /// The adaptive integrator's step collapsed.
    #[error("step size underflow at t = {t} (h = {h:e})")]
    StepUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// A step budget was exhausted: the simulation's (`max_steps` of the options) or the
    /// integrator's own (`budget = "integrator"`).
    #[error("step budget of {steps} steps ({budget}) exhausted at t = {t}")]
    StepBudgetExhausted {
        /// Time reached.
        t: f64,
        /// Steps taken.
        steps: u64,
        /// `"simulation"` or `"integrator"`.
        budget: &'static str,
    },
    /// The wall-clock budget was exhausted.
    #[error("wall-clock budget of {budget} s exhausted at t = {t} after {elapsed} s")]
    WallBudgetExhausted {
        /// Time reached.
        t: f64,
        /// Seconds elapsed.
        elapsed: f64,
        /// The budget in seconds.
        budget: f64,
    },
    /// The controller reported that it could not produce an admissible input
    /// ([`smc_core::Controller::fault`]), e.g. `QB*(t, z) = B2(t, z)` singular or ill-conditioned
    /// along the trajectory (eq. 26 needs `(QB*)⁻¹`). The first faulted evaluation is named:
    /// it may be an integrator stage (trial point) inside the step that was rejected.
    #[error("controller fault at t = {t}: {reason}; z = {z:?}, w = {w:?}")]
    Controller {
        /// Time of the faulted evaluation.
        t: f64,
        /// Plant state of that evaluation.
        z: Vec<f64>,
        /// Controller memory of that evaluation.
        w: Vec<f64>,
        /// The controller's reason (σ_min and the condition number for an ill-conditioned
        /// `QB*`).
        reason: smc_core::ControllerFault,
    },
    /// Any other integrator error (dimension mismatch between the stepper and the system,
    /// invalid stepper parameter), reported at time `t`.
    #[error("integrator error at t = {t}: {source}")]
    Integrator {
        /// Time reached.
        t: f64,
        /// The integrator's error.
        #[source]
        source: smc_integrate::IntegrateError,
    },
}

impl Fault {
    /// The time the fault names.
    pub fn time(&self) -> f64 {
        match self {
            Fault::NonFinite { t, .. }
            | Fault::Diverged { t, .. }
            | Fault::StepUnderflow { t, .. }
            | Fault::StepBudgetExhausted { t, .. }
            | Fault::WallBudgetExhausted { t, .. }
            | Fault::Controller { t, .. }
            | Fault::Integrator { t, .. } => *t,
        }
    }
}
