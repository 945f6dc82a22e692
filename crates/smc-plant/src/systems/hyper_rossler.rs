//! Rössler's hyperchaotic system (O. E. Rössler, "An equation for hyperchaos", Physics
//! Letters A 71(2–3):155–157, 1979), with inputs on the last two states:
//!
//! ```text
//! ż1 = −z2 − z3
//! ż2 = z1 + a z2 + z4
//! ż3 = b + z1 z3          (+ u1 + d1)
//! ż4 = −c z3 + d z4       (+ u2 + d2)
//! ```
//!
//! Regular form with a **vector** z1 (n = 4, m = 2, n − m = 2; not used by the paper):
//! the first two rows are linear (eq. 8a with `A11 = [[0, −1], [1, a]]`,
//! `A12 = [[−1, 0], [0, 1]]`, nonsingular, so (A11, A12) is controllable);
//! `A* = [[0, −1, −1, 0], [1, a, 0, 1], [0, 0, 0, 0], [0, 0, −c, d]]`,
//! `B* = [0; I2]`, `f(t, z) = [b + z1 z3, 0]`. Hyperchaotic values a = 0.25, b = 3, c = 0.5,
//! d = 0.05; z(0) = [−10, −6, 0, 10] (a common choice in the literature).
//!
//! This system exercises the n − m ≥ 2 case in which the paper's surface-derivative factor
//! α‖z1‖^(α−1) of eq. (26) is not the exact Jacobian of ψ(z1) = ‖z1‖^(α−1) z1: with two or
//! more components it is exact along z1 only and misses the transverse directions
//! (`smc_surface::JacobianForm` offers both).
//!
//! Matched uncertainty (ours, for demonstrations):
//! `d1 = A1 sin(ν1 t) + k sin z1 + g u1`, `d2 = A2 cos(ν2 t) + k sin z2 + g u2`.

use nalgebra::{Matrix2, Matrix4, U2, U4};
use smc_core::{Disturbance, PlantInput, Real};

use super::finite;
use crate::{Nonlinearity, PlantError, RegularFormModel, UncertainPlant, Uncontrolled};

/// Parameters; `Default` gives a = 0.25, b = 3, c = 0.5, d = 0.05, z(0) = [−10, −6, 0, 10].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HyperRosslerParams {
    /// a.
    pub a: f64,
    /// b (the constant drive of the third row; it enters f).
    pub b: f64,
    /// c.
    pub c: f64,
    /// d.
    pub d: f64,
    /// Initial state.
    pub z0: [f64; 4],
}

impl Default for HyperRosslerParams {
    fn default() -> Self {
        Self {
            a: 0.25,
            b: 3.0,
            c: 0.5,
            d: 0.05,
            z0: [-10.0, -6.0, 0.0, 10.0],
        }
    }
}

/// `f(t, z) = [b + z1 z3, 0]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HyperRosslerNonlinearity<T> {
    /// b.
    pub b: T,
}

impl<T: Real> Nonlinearity<T> for HyperRosslerNonlinearity<T> {
    fn dim(&self) -> usize {
        2
    }
    fn state_dim(&self) -> Option<usize> {
        Some(4)
    }
    fn eval(&self, _t: T, z: &[T], f: &mut [T]) {
        f[0] = self.b + z[0] * z[2];
        f[1] = T::zero();
    }
}

/// The nominal model.
pub type HyperRosslerModel<T> = RegularFormModel<T, U4, U2, HyperRosslerNonlinearity<T>>;

/// The truth plant with [`HyperRosslerUncertainty`].
pub type HyperRosslerPlant<T> = UncertainPlant<T, HyperRosslerModel<T>, HyperRosslerUncertainty<T>>;

impl HyperRosslerParams {
    /// Checks that every parameter is finite.
    pub fn validate(&self) -> Result<(), PlantError> {
        let z = self.z0;
        finite(
            "HyperRosslerParams [a, b, c, d, z0]",
            &[self.a, self.b, self.c, self.d, z[0], z[1], z[2], z[3]],
        )
    }

    /// The nominal model.
    pub fn model<T: Real>(&self) -> Result<HyperRosslerModel<T>, PlantError> {
        self.validate()?;
        let l = T::lit;
        #[rustfmt::skip]
        let a = Matrix4::new(
            l(0.0), l(-1.0), l(-1.0), l(0.0),
            l(1.0), l(self.a), l(0.0), l(1.0),
            l(0.0), l(0.0), l(0.0), l(0.0),
            l(0.0), l(0.0), l(-self.c), l(self.d),
        );
        Ok(RegularFormModel::assemble(
            a,
            Matrix2::identity(),
            HyperRosslerNonlinearity { b: l(self.b) },
        ))
    }

    /// The initial state.
    pub fn initial_state<T: Real>(&self) -> [T; 4] {
        self.z0.map(T::lit)
    }

    /// The uncontrolled system.
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<HyperRosslerModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant with uncertainty `unc`.
    pub fn truth<T: Real>(
        &self,
        unc: &HyperRosslerUncertaintyParams,
    ) -> Result<HyperRosslerPlant<T>, PlantError> {
        UncertainPlant::new(self.model()?, unc.disturbance()?)
    }
}

/// Coefficients of [`HyperRosslerUncertainty`]; `Default`: A = [0.2, 0.2], ν = [1, 2] rad/s,
/// k = 0.1, g = 0.05.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct HyperRosslerUncertaintyParams {
    /// Amplitudes A1, A2.
    pub amplitude: [f64; 2],
    /// Frequencies ν1, ν2 (rad/s).
    pub frequency: [f64; 2],
    /// State gain k.
    pub state_gain: f64,
    /// Input-gain uncertainty g.
    pub input_gain: f64,
}

impl Default for HyperRosslerUncertaintyParams {
    fn default() -> Self {
        Self {
            amplitude: [0.2, 0.2],
            frequency: [1.0, 2.0],
            state_gain: 0.1,
            input_gain: 0.05,
        }
    }
}

impl HyperRosslerUncertaintyParams {
    /// The disturbance; errors on non-finite coefficients.
    pub fn disturbance<T: Real>(&self) -> Result<HyperRosslerUncertainty<T>, PlantError> {
        finite(
            "HyperRosslerUncertaintyParams",
            &[
                self.amplitude[0],
                self.amplitude[1],
                self.frequency[0],
                self.frequency[1],
                self.state_gain,
                self.input_gain,
            ],
        )?;
        Ok(HyperRosslerUncertainty {
            amplitude: self.amplitude.map(T::lit),
            frequency: self.frequency.map(T::lit),
            state_gain: T::lit(self.state_gain),
            input_gain: T::lit(self.input_gain),
        })
    }
}

/// `d1 = A1 sin(ν1 t) + k sin z1 + g u1`, `d2 = A2 cos(ν2 t) + k sin z2 + g u2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HyperRosslerUncertainty<T> {
    /// A1, A2.
    pub amplitude: [T; 2],
    /// ν1, ν2.
    pub frequency: [T; 2],
    /// k.
    pub state_gain: T,
    /// g.
    pub input_gain: T,
}

impl<T: Real> Disturbance<T> for HyperRosslerUncertainty<T> {
    fn dim(&self) -> usize {
        2
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        let k = self.state_gain;
        d[0] = self.amplitude[0] * (self.frequency[0] * t).sin()
            + k * z[0].sin()
            + self.input_gain * input.u[0];
        d[1] = self.amplitude[1] * (self.frequency[1] * t).cos()
            + k * z[1].sin()
            + self.input_gain * input.u[1];
    }
}

/// The default hyperchaotic Rössler truth plant.
pub fn default_plant<T: Real>() -> HyperRosslerPlant<T> {
    UncertainPlant::from_checked(
        HyperRosslerParams::default()
            .model()
            .expect("default parameters are finite"),
        HyperRosslerUncertaintyParams::default()
            .disturbance()
            .expect("default coefficients are finite"),
    )
}
