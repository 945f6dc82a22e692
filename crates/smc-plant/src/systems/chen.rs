//! Chen's system (G. Chen and T. Ueta, "Yet another chaotic attractor", Int. J. Bifurcation
//! and Chaos 9(7):1465–1466, 1999), with inputs on the two nonlinear rows:
//!
//! ```text
//! ż1 = a (z2 − z1)
//! ż2 = (c − a) z1 − z1 z3 + c z2   (+ u1 + d1)
//! ż3 = z1 z2 − b z3                (+ u2 + d2)
//! ```
//!
//! Regular form (n = 3, m = 2; not used by the paper): `A* = [[−a, a, 0], [c − a, c, 0],
//! [0, 0, −b]]`, `B* = [[0, 0], [1, 0], [0, 1]]` (so z1 = the first state is unactuated and its
//! row is linear, as eq. (8a) requires), `f(z) = [−z1 z3, z1 z2]`. Classical chaotic values
//! a = 35, b = 3, c = 28; z(0) = [−10, 0, 37] (a common choice, near the attractor).
//!
//! Matched uncertainty (ours, for demonstrations):
//! `d1 = A1 sin(ν1 t) + k sin z2 + g u1`, `d2 = A2 cos(ν2 t) + k z1 cos z3 + g u2`.

use nalgebra::{Matrix2, Matrix3, U2, U3};
use smc_core::{Disturbance, PlantInput, Real};

use super::finite;
use super::lorenz::LorenzNonlinearity;
use crate::{PlantError, RegularFormModel, UncertainPlant, Uncontrolled};

/// Parameters of Chen's system; `Default` gives a = 35, b = 3, c = 28, z(0) = [−10, 0, 37].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChenParams {
    /// a.
    pub a: f64,
    /// b.
    pub b: f64,
    /// c.
    pub c: f64,
    /// Initial state.
    pub z0: [f64; 3],
}

impl Default for ChenParams {
    fn default() -> Self {
        Self {
            a: 35.0,
            b: 3.0,
            c: 28.0,
            z0: [-10.0, 0.0, 37.0],
        }
    }
}

/// The nominal Chen model. Its nonlinearity `[−z1 z3, z1 z2]` is the Lorenz one.
pub type ChenModel<T> = RegularFormModel<T, U3, U2, LorenzNonlinearity>;

/// The Chen truth plant with [`ChenUncertainty`].
pub type ChenPlant<T> = UncertainPlant<T, ChenModel<T>, ChenUncertainty<T>>;

impl ChenParams {
    /// Checks that every parameter is finite.
    pub fn validate(&self) -> Result<(), PlantError> {
        finite(
            "ChenParams [a, b, c, z0]",
            &[self.a, self.b, self.c, self.z0[0], self.z0[1], self.z0[2]],
        )
    }

    /// The nominal model.
    pub fn model<T: Real>(&self) -> Result<ChenModel<T>, PlantError> {
        self.validate()?;
        let l = T::lit;
        #[rustfmt::skip]
        let a = Matrix3::new(
            l(-self.a), l(self.a), l(0.0),
            l(self.c - self.a), l(self.c), l(0.0),
            l(0.0), l(0.0), l(-self.b),
        );
        Ok(RegularFormModel::assemble(
            a,
            Matrix2::identity(),
            LorenzNonlinearity,
        ))
    }

    /// The initial state.
    pub fn initial_state<T: Real>(&self) -> [T; 3] {
        self.z0.map(T::lit)
    }

    /// The uncontrolled system.
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<ChenModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant with uncertainty `unc`.
    pub fn truth<T: Real>(&self, unc: &ChenUncertaintyParams) -> Result<ChenPlant<T>, PlantError> {
        UncertainPlant::new(self.model()?, unc.disturbance()?)
    }
}

/// Coefficients of [`ChenUncertainty`]; `Default`: A = [0.5, 0.3], ν = [2, 3] rad/s,
/// k = 0.2, g = 0.05.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ChenUncertaintyParams {
    /// Amplitudes A1, A2.
    pub amplitude: [f64; 2],
    /// Frequencies ν1, ν2 (rad/s).
    pub frequency: [f64; 2],
    /// State gain k.
    pub state_gain: f64,
    /// Input-gain uncertainty g (effective input gain 1 + g).
    pub input_gain: f64,
}

impl Default for ChenUncertaintyParams {
    fn default() -> Self {
        Self {
            amplitude: [0.5, 0.3],
            frequency: [2.0, 3.0],
            state_gain: 0.2,
            input_gain: 0.05,
        }
    }
}

impl ChenUncertaintyParams {
    /// The disturbance; errors on non-finite coefficients.
    pub fn disturbance<T: Real>(&self) -> Result<ChenUncertainty<T>, PlantError> {
        finite(
            "ChenUncertaintyParams",
            &[
                self.amplitude[0],
                self.amplitude[1],
                self.frequency[0],
                self.frequency[1],
                self.state_gain,
                self.input_gain,
            ],
        )?;
        Ok(ChenUncertainty {
            amplitude: self.amplitude.map(T::lit),
            frequency: self.frequency.map(T::lit),
            state_gain: T::lit(self.state_gain),
            input_gain: T::lit(self.input_gain),
        })
    }
}

/// `d1 = A1 sin(ν1 t) + k sin z2 + g u1`, `d2 = A2 cos(ν2 t) + k z1 cos z3 + g u2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChenUncertainty<T> {
    /// A1, A2.
    pub amplitude: [T; 2],
    /// ν1, ν2.
    pub frequency: [T; 2],
    /// k.
    pub state_gain: T,
    /// g.
    pub input_gain: T,
}

impl<T: Real> Disturbance<T> for ChenUncertainty<T> {
    fn dim(&self) -> usize {
        2
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        let k = self.state_gain;
        d[0] = self.amplitude[0] * (self.frequency[0] * t).sin()
            + k * z[1].sin()
            + self.input_gain * input.u[0];
        d[1] = self.amplitude[1] * (self.frequency[1] * t).cos()
            + k * z[0] * z[2].cos()
            + self.input_gain * input.u[1];
    }
}

/// The default Chen truth plant.
pub fn default_plant<T: Real>() -> ChenPlant<T> {
    let p = ChenParams::default();
    UncertainPlant::from_checked(
        p.model().expect("default Chen parameters are finite"),
        ChenUncertaintyParams::default()
            .disturbance()
            .expect("default coefficients are finite"),
    )
}
