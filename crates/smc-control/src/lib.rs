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
//! Theorem 2 as code ([`lyapunov`]): [`Theorem2Lyapunov`] evaluates `V2` (eq. 33–37), the
//! terms of `V̇2` and the bound (38) on a state; with `std`, [`sliding_rate`] evaluates `u`, `s`,
//! `ṡ` and `QB* d` (eq. 32) of a plant under the controller at one state, and
//! [`estimate_kappa`] samples the uncertainty bound κ of eq. (25) over a box of states.
//!
//! ## Example: the paper's Lorenz loop (eq. 41–42), by hand
//!
//! Surface (eq. 9), nominal model (eq. 5) and law (26)–(28) make the controller; its
//! dimension types (`Const<3>`, `Const<2>`) come from the model. A plain explicit-Euler loop
//! integrates the truth plant with the memory `w = [σ; κ̂]` (`smc-sim` does this properly), and
//! [`Theorem2Lyapunov`] watches `V2` on the way.
//!
//! ```
//! use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController, Theorem2Lyapunov};
//! use smc_core::{ControlOutput, Controller, Plant, PlantInput};
//! use smc_plant::systems::lorenz;
//! use smc_surface::NonlinearSurface;
//!
//! let z0 = lorenz::paper_initial_state::<f64>();
//! let surface = NonlinearSurface::paper_lorenz(z0)?;
//! let law = PaperAsta::new(2, PaperAstaGains::LORENZ)?;
//! let mut ctl = SlidingModeController::new(surface, lorenz::paper_model(), law)?;
//! let mut plant = lorenz::paper_plant();
//!
//! let (h, mut t) = (1e-4, 0.0);
//! let (mut z, mut w) = (z0, [0.0; 3]);
//! ctl.start(t, &z, &mut w); // fixes ‖z1(0)‖ of eq. (9) from z and writes the memory
//! let (mut u, mut s, mut dw, mut dz) = ([0.0; 2], [0.0; 2], [0.0; 3], [0.0; 3]);
//! let lyap = Theorem2Lyapunov::new(&PaperAstaGains::LORENZ, 1.0)?;
//! let mut v2_first = None;
//! while t < 1.0 {
//!     ctl.compute(t, &z, &w, ControlOutput { u: &mut u, s: &mut s, dw: &mut dw });
//!     v2_first.get_or_insert(lyap.value_of_memory(&s, &w));
//!     plant.rhs(t, &z, PlantInput { u: &u, s: &s }, &mut dz);
//!     for i in 0..3 {
//!         z[i] += h * dz[i];
//!         w[i] += h * dw[i];
//!     }
//!     ctl.project(&mut w);
//!     t += h;
//! }
//! // on the surface after 1 s; V2 has dropped to the adaptation term
//! assert!(smc_core::norm(&s) < 1e-3, "‖s‖ = {}", smc_core::norm(&s));
//! assert!(lyap.value_of_memory(&s, &w) < v2_first.unwrap());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! `no_std` without the default `std` feature (fixed nalgebra sizes only then; `Dyn` sizes
//! need an allocator).
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub mod classical;
pub mod controller;
pub mod error;
pub mod implicit;
pub mod law;
pub mod lyapunov;
pub mod paper;

pub use classical::{
    adaptive_sta_lyapunov, super_twisting_lyapunov, AdaptiveStaParams, AdaptiveStaReport,
    AdaptiveSuperTwisting, FirstOrderSmc, FirstOrderSmcParams, SuperTwisting, SuperTwistingGains,
    SuperTwistingReport, Switching,
};
pub use controller::{AntiWindup, ControllerOptions, Saturation, SlidingModeController};
pub use error::ControlError;
pub use implicit::Discretisation;
pub use law::{LawContext, ReachingLaw};
#[cfg(feature = "std")]
pub use lyapunov::{estimate_kappa, sliding_rate, KappaEstimate, LoopRate, Sampling, StateBox};
pub use lyapunov::{theorem2_xi1, Theorem2Lyapunov, Theorem2Rate};
pub use paper::{
    AdaptationSafeguards, PaperAsta, PaperAstaGains, UnitVectorSta, UnitVectorStaGains,
};
