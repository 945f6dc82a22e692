//! # smc-control
//!
//! Sliding-mode control laws for the `smc` workspace, built as an **equivalent control** from a
//! sliding surface ([`smc_core::SlidingSurface`]) and a nominal model
//! ([`smc_core::NominalModel`]) plus a swappable **reaching law** ([`ReachingLaw`]) with its own
//! memory — the decomposition of the paper's eq. (26):
//!
//! ```text
//! u = −(QB*)⁻¹ [ ṡ_drift + r(s, w) ],    ṡ_drift = (∂s/∂z)(A* z + B* f(z, t))
//! ```
//!
//! [`SlidingModeController`] composes the three and implements [`smc_core::Controller`]: the
//! memory `w` (σ, κ̂, …) is passed in, its derivative returned, never mutated; evaluation
//! allocates nothing.
//!
//! Reaching laws:
//! * [`PaperAsta`] — the paper's adaptive unit-vector super-twisting law, eq. (26)–(28), with
//!   optional [`AdaptationSafeguards`]; gains of the paper's examples in
//!   [`PaperAstaGains::DUFFING`] and [`PaperAstaGains::LORENZ`];
//! * [`UnitVectorSta`] — the multivariable super-twisting structure of Nagesh & Edwards (2014);
//! * [`FirstOrderSmc`] — `K sgn(s)`, boundary layer `K sat(s/φ)`, `K tanh(s/φ)`;
//! * [`SuperTwisting`] — Levant's (1993) algorithm with the Moreno–Osorio gain check
//!   ([`SuperTwistingGains::check`]);
//! * [`AdaptiveSuperTwisting`] — Shtessel, Taleb & Plestan (2012).
//!
//! Actuator saturation with anti-windup: [`Saturation`] in [`ControllerOptions`].
//!
//! A state-dependent input gain `B*(t, z) = [0; B2(t, z)]`
//! ([`smc_core::NominalModel::constant_input`] `= false`) is handled by every law: `QB*(t, z)`,
//! its inverse and `‖QB*(t, z)‖` (eq. 26, 28) are formed per evaluation, and a singular or
//! ill-conditioned `QB*(t, z)` is reported as a [`smc_core::ControllerFault`] through
//! [`smc_core::Controller::fault`]. A constant `B*` keeps the construction-time values.
//!
//! `no_std` without the default `std` feature (fixed nalgebra sizes only then; `Dyn` sizes
//! need an allocator).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod classical;
pub mod controller;
pub mod error;
pub mod law;
pub mod paper;

pub use classical::{
    adaptive_sta_lyapunov, super_twisting_lyapunov, AdaptiveStaParams, AdaptiveStaReport,
    AdaptiveSuperTwisting, FirstOrderSmc, FirstOrderSmcParams, SuperTwisting, SuperTwistingGains,
    SuperTwistingReport, Switching,
};
pub use controller::{AntiWindup, ControllerOptions, Saturation, SlidingModeController};
pub use error::ControlError;
pub use law::{LawContext, ReachingLaw};
pub use paper::{
    AdaptationSafeguards, PaperAsta, PaperAstaGains, UnitVectorSta, UnitVectorStaGains,
};
