//! # smc-surface
//!
//! Sliding surfaces of the regular-form family `s = Q z + φ(z1)` (trait
//! [`smc_core::SlidingSurface`]):
//!
//! * [`LinearSurface`]: `s = Q z`, `Q = [Υ I]`;
//! * [`NonlinearSurface`]: the paper's finite-time surface, eq. (9)/(10),
//!   `s = Υ z1 + z2 + (Λ‖z1‖^(α−1) + Γ‖z1(0)‖) z1`, with the exact Jacobian (or the paper's
//!   factor, [`JacobianForm`]) and a documented regularisation at `z1 = 0`;
//! * [`theorem1`] (feature `std`): Theorem 1 of the paper made executable — checking the
//!   conditions (12)–(13), the finite-time bound (24) and a designer of (Υ, Λ, Γ);
//! * [`lyapunov`]: Theorem 1's Lyapunov function `V = z1ᵀz1` (eq. 15), its rate and the rate
//!   bound (20) evaluated on a state ([`theorem1_v`], [`theorem1_v_dot`],
//!   `Theorem1Report::lyapunov_decrease`).
//!
//! Everything is generic over the scalar `T: smc_core::Real` (`f32`, `f64`) and over nalgebra
//! dimensions `N` (state n) and `M` (surface m): `Const<_>` for fixed sizes (`no_std`, no
//! allocation at all) or `Dyn` for runtime sizes. Evaluation never allocates.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

mod error;
mod linear;
pub mod lyapunov;
mod nonlinear;
#[cfg(feature = "std")]
pub mod theorem1;
mod util;

pub use error::SurfaceError;
pub use linear::LinearSurface;
#[cfg(feature = "std")]
pub use lyapunov::Theorem1Decrease;
pub use lyapunov::{theorem1_v, theorem1_v_dot};
pub use nonlinear::{
    DuffingSurface, InitialState, JacobianForm, LorenzSurface, NonlinearSurface, DEFAULT_EPSILON,
};
