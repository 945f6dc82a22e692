//! # smc-sim
//!
//! Closed-loop simulation of a truth [`Plant`](smc_core::Plant) under a
//! [`Controller`](smc_core::Controller), `f64`, `std`.
//!
//! * [`ClosedLoop`] composes plant and controller into one ODE on `y = [z; w]` (plant state and
//!   controller memory — σ of eq. (27), κ̂ of eq. (28), …) implementing
//!   [`smc_integrate::OdeSystem`]. In **continuous mode** the controller is evaluated in every
//!   right-hand side (every RK stage) and never mutates its memory: it returns ẇ.
//!   [`Controller::project`](smc_core::Controller::project) is applied after every accepted step.
//! * In **sampled-data mode** ([`Mode::Sampled`]) the controller is evaluated once per sample
//!   period Ts at the sample instant; `u` and the sliding variable `s` are held (zero-order
//!   hold) until the next instant — *the plant's uncertainty sees the held `s`* — and the plant
//!   alone ([`HeldPlant`]) is integrated in between on `substeps` sub-intervals. The memory is
//!   advanced once per sample by
//!   [`Controller::advance_sampled`](smc_core::Controller::advance_sampled).
//! * [`Simulation`] / [`simulate`] drive a run over `[t0, t_final]` with any
//!   [`smc_integrate::Stepper`] (generic: static dispatch in the loop; the only `dyn` is the
//!   optional per-grid-point observer). The stepper is asked to land exactly on every output
//!   grid time, sample instant and sub-step boundary (its `t_end` argument).
//! * [`Record`] holds `(t, z, u, s, w)` on the output grid, preallocated for the whole grid.
//! * Faults (non-finite state/control/memory, divergence of ‖z‖, step underflow, step or wall
//!   budget) stop the run; the [`SimOutcome`] keeps the partial record, the [`Metrics`] of it
//!   and the [`StopReason`] (a [`Fault`] naming the time, the component and the last finite
//!   state).
//! * [`Metrics`]: reaching and convergence times, IAE/ISE/ITAE, max |u|, total variation,
//!   control energy, final κ̂, RHS evaluations, wall time — formulas in [`metrics`].
//!
//! ## Stepper dimension
//!
//! Steppers preallocate for a dimension: build them with [`Simulation::ode_dim`] (n + q in
//! continuous mode, n in sampled-data mode).
//!
//! ## Allocation
//!
//! A run allocates its buffers and its record once at the start; right-hand sides, steps and
//! recording allocate nothing (a fault allocates the copies of the last finite state it
//! carries).
#![forbid(unsafe_code)]

mod closed_loop;
mod error;
pub mod metrics;
mod options;
mod record;
#[cfg(feature = "serde")]
mod serde_num;
mod sim;
pub mod sliding;
pub mod stream;

pub use closed_loop::{ClosedLoop, ControlFaultMark, HeldPlant};
pub use error::{Component, ConfigError, Fault};
pub use metrics::{Metrics, RunCounters};
pub use options::{Mode, SimOptions, ValidOptions};
pub use record::{Record, Sample};
pub use sim::{simulate, Flow, SimOutcome, Simulation, StopReason};
pub use sliding::{EventKind, FilippovOptions, SlidingEvent, SlidingSummary};
pub use stream::{AccumulatorState, MetricsAccumulator};

/// Re-export of the integrator crate, so users of the simulator can name steppers without a
/// second dependency.
pub use smc_integrate;
