//! Concrete systems in regular form: the paper's two examples, two more chaotic systems, and
//! two mechanical plants whose input gain `B2(z)` depends on the state.
//!
//! Each module provides a parameter struct (paper or literature defaults, `Default`), the
//! nominal model ([`crate::RegularFormModel`] with fixed sizes), a matched uncertainty, the
//! truth plant ([`crate::UncertainPlant`]), the initial state and the uncontrolled system
//! ([`crate::Uncontrolled`]), plus `paper_*` / `default_*` shortcuts.
//!
//! | module | n | m | n − m | source |
//! |---|---|---|---|---|
//! | [`duffing`] | 2 | 1 | 1 | paper eq. (39)–(40) |
//! | [`lorenz`] | 3 | 2 | 1 | paper eq. (41)–(42) |
//! | [`chen`] | 3 | 2 | 1 | Chen & Ueta (1999) |
//! | [`hyper_rossler`] | 4 | 2 | 2 | Rössler (1979), hyperchaos |
//! | [`manipulator`] | 4 | 2 | 2 | Spong et al. (2006), planar two-link arm, `B2(z) = M(q)⁻¹` |
//! | [`quadrotor`] | 6 | 3 | 3 | Bouabdallah (2007), attitude, `B2(η) = W(η) J⁻¹` |
//!
//! The last two are not `RegularFormModel`s: their models ([`manipulator::ManipulatorModel`],
//! [`quadrotor::QuadrotorModel`]) implement `NominalModel` directly with
//! `constant_input() = false`, and their truth plants use their own (different) `B2(z)`.

pub mod chen;
pub mod duffing;
pub mod hyper_rossler;
pub mod lorenz;
pub mod manipulator;
pub mod quadrotor;

use crate::error::{check_params, PlantError};

/// Validates named f64 parameters (all finite).
pub(crate) fn finite(what: &'static str, vals: &[f64]) -> Result<(), PlantError> {
    check_params(what, vals)
}
