//! # smc-plant
//!
//! Truth models ([`smc_core::Plant`]), nominal models ([`smc_core::NominalModel`]) and lumped
//! matched uncertainties ([`smc_core::Disturbance`]) in the regular form of the paper, eq. (5):
//!
//! ```text
//! ż = A* z + B* f(t, z) + B* (u + d(t, z, u, s)),      B* = [0; B2]   (eq. 5–8)
//! ```
//!
//! * [`RegularFormModel`] is the nominal part `A* z + B* f(t, z)` with a [`Nonlinearity`] f.
//! * [`ControlAffineModel`] is a model `ż = a(t, z) + [0; B2(t, z)] u` given by two functions,
//!   with a **state-dependent input gain** `B2(t, z)` (e.g. a manipulator's inverse inertia);
//!   as a truth model in [`UncertainPlant`] it makes a wrong input gain (payload) part of the
//!   uncertainty.
//! * [`UncertainPlant`] composes **any** nominal model with **any** disturbance into the truth
//!   model; disturbances see `(t, z, u, s)` through [`smc_core::PlantInput`], so the paper's
//!   Lorenz uncertainty, scaled by ‖s‖^(1/2), is expressible. Adapters change a disturbance
//!   before it is composed: [`SurfaceScaled`] (by ‖s‖^p), [`PlusInputGain`] (+ G u),
//!   [`TimeScaled`] (time axis scaled by k). `Box<dyn Disturbance<T>>` is a disturbance too,
//!   so a builder can choose one at run time.
//! * Systems: [`systems::duffing`] (eq. 39–40), [`systems::lorenz`] (eq. 41–42), and two that
//!   the paper does not use, so the library is not tied to its examples:
//!   [`systems::chen`] (3 states, 2 inputs) and [`systems::hyper_rossler`] (4 states,
//!   2 inputs, a vector z1 with n − m = 2); and two plants with a state-dependent input gain:
//!   [`systems::manipulator`] (planar two-link arm, `B2(z) = M(q)⁻¹`, payload and friction
//!   uncertainty) and [`systems::quadrotor`] (attitude in Euler angles, `B2(η) = W(η) J⁻¹`,
//!   inertia uncertainty and a gust, refusing states near the Euler singularity).
//! * Feature `linalg` (std, `f64`): `GeneralModel` / `GeneralPlant`, a plant given in
//!   general coordinates `ẋ = A x + B f(t, x) + B (u + d)`, brought to regular form by
//!   `smc_linalg::RegularForm` (eq. 4–8) and acting in `z = T x`, with states reported in both
//!   coordinates.
//!
//! Everything is generic over the scalar `T: smc_core::Real` (`f32`, `f64`) and over nalgebra
//! dimensions (`Const<N>` or `Dyn`); `no_std` without the default `std` feature (runtime sizes
//! `Dyn` then are unavailable). Evaluation allocates nothing: scratch lives in the structs.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

mod affine;
mod disturbance;
mod error;
#[cfg(feature = "linalg")]
mod general;
mod model;
pub mod systems;
mod truth;

pub use affine::ControlAffineModel;
pub use disturbance::{FnDisturbance, NoDisturbance, PlusInputGain, SurfaceScaled, TimeScaled};
pub use error::PlantError;
#[cfg(feature = "linalg")]
pub use general::{GeneralModel, GeneralPlant};
pub use model::{FnNonlinearity, ModelDims, Nonlinearity, RegularFormModel, ZeroNonlinearity};
pub use truth::{UncertainPlant, Uncontrolled};

pub use smc_core::{Disturbance, NominalModel, Plant, PlantInput, Real};
