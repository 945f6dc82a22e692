//! The Duffing–Holmes oscillator, paper eq. (39)–(40):
//!
//! ```text
//! ż1 = z2
//! ż2 = −c1 z1 − c2 z2 − z1³ + l cos(ω t)  (+ u + d)
//! ```
//!
//! Regular form (n = 2, m = 1): `A* = [[0, 1], [−c1, −c2]]`, `B* = [0; 1]`,
//! `f(t, z) = −z1³ + l cos(ω t)`. Paper values: c1 = −1, c2 = 0.073, l = 3.97, ω = 0.68,
//! z(0) = [1, −5]; uncertainty `d = ½ cos(5πt) + (1/5) sin z1 + 2 z1 z2 + 0.1 u`.

use nalgebra::{Matrix1, Matrix2, U1, U2};
use smc_core::{Disturbance, PlantInput, Real};

use super::finite;
use crate::{Nonlinearity, PlantError, RegularFormModel, UncertainPlant, Uncontrolled};

/// Parameters of eq. (39); `Default` gives the paper's values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DuffingParams {
    /// Linear stiffness c1 (paper: −1, i.e. a double-well potential).
    pub c1: f64,
    /// Damping c2 (paper: 0.073).
    pub c2: f64,
    /// Excitation magnitude l (paper: 3.97).
    pub l: f64,
    /// Excitation frequency ω in rad/s (paper: 0.68).
    pub omega: f64,
    /// Initial state z(0) (paper: [1, −5]).
    pub z0: [f64; 2],
}

impl Default for DuffingParams {
    fn default() -> Self {
        Self {
            c1: -1.0,
            c2: 0.073,
            l: 3.97,
            omega: 0.68,
            z0: [1.0, -5.0],
        }
    }
}

/// `f(t, z) = −z1³ + l cos(ω t)` of eq. (40).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DuffingNonlinearity<T> {
    /// Excitation magnitude l.
    pub l: T,
    /// Excitation frequency ω.
    pub omega: T,
}

impl<T: Real> Nonlinearity<T> for DuffingNonlinearity<T> {
    fn dim(&self) -> usize {
        1
    }
    fn state_dim(&self) -> Option<usize> {
        Some(2)
    }
    fn eval(&self, t: T, z: &[T], f: &mut [T]) {
        let z1 = z[0];
        f[0] = -(z1 * z1 * z1) + self.l * (self.omega * t).cos();
    }
}

/// The nominal Duffing–Holmes model (eq. 40) with fixed sizes.
pub type DuffingModel<T> = RegularFormModel<T, U2, U1, DuffingNonlinearity<T>>;

/// The Duffing–Holmes truth plant with the paper's uncertainty.
pub type DuffingPlant<T> = UncertainPlant<T, DuffingModel<T>, DuffingUncertainty<T>>;

impl DuffingParams {
    /// Checks that every parameter is finite.
    pub fn validate(&self) -> Result<(), PlantError> {
        finite(
            "DuffingParams [c1, c2, l, omega, z0]",
            &[self.c1, self.c2, self.l, self.omega, self.z0[0], self.z0[1]],
        )
    }

    /// The nominal model `A* z + B* f` of eq. (40).
    pub fn model<T: Real>(&self) -> Result<DuffingModel<T>, PlantError> {
        self.validate()?;
        Ok(self.model_unchecked())
    }

    fn model_unchecked<T: Real>(&self) -> DuffingModel<T> {
        let l = T::lit;
        let a = Matrix2::new(l(0.0), l(1.0), l(-self.c1), l(-self.c2));
        RegularFormModel::assemble(
            a,
            Matrix1::new(T::one()),
            DuffingNonlinearity {
                l: l(self.l),
                omega: l(self.omega),
            },
        )
    }

    /// The initial state z(0).
    pub fn initial_state<T: Real>(&self) -> [T; 2] {
        self.z0.map(T::lit)
    }

    /// The uncontrolled oscillator (u = 0, d = 0): the paper's Figures 1–2.
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<DuffingModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant `A* z + B* f + B* (u + d)` with uncertainty `unc`.
    pub fn truth<T: Real>(
        &self,
        unc: &DuffingUncertaintyParams,
    ) -> Result<DuffingPlant<T>, PlantError> {
        UncertainPlant::new(self.model()?, unc.disturbance()?)
    }
}

/// Coefficients of the paper's Duffing uncertainty
/// `d = A cos(ν t) + k_s sin z1 + k_p z1 z2 + g u`; `Default` gives the paper's values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct DuffingUncertaintyParams {
    /// A (paper: 1/2).
    pub amplitude: f64,
    /// ν in rad/s (paper: 5π).
    pub frequency: f64,
    /// k_s (paper: 1/5).
    pub sin_gain: f64,
    /// k_p (paper: 2).
    pub product_gain: f64,
    /// g, the input-gain uncertainty (paper: 0.1).
    pub input_gain: f64,
}

impl Default for DuffingUncertaintyParams {
    fn default() -> Self {
        Self {
            amplitude: 0.5,
            frequency: 5.0 * core::f64::consts::PI,
            sin_gain: 0.2,
            product_gain: 2.0,
            input_gain: 0.1,
        }
    }
}

impl DuffingUncertaintyParams {
    /// The disturbance; errors on non-finite coefficients.
    pub fn disturbance<T: Real>(&self) -> Result<DuffingUncertainty<T>, PlantError> {
        finite(
            "DuffingUncertaintyParams",
            &[
                self.amplitude,
                self.frequency,
                self.sin_gain,
                self.product_gain,
                self.input_gain,
            ],
        )?;
        Ok(self.disturbance_unchecked())
    }

    fn disturbance_unchecked<T: Real>(&self) -> DuffingUncertainty<T> {
        DuffingUncertainty {
            amplitude: T::lit(self.amplitude),
            frequency: T::lit(self.frequency),
            sin_gain: T::lit(self.sin_gain),
            product_gain: T::lit(self.product_gain),
            input_gain: T::lit(self.input_gain),
        }
    }
}

/// The paper's Duffing uncertainty `d = A cos(ν t) + k_s sin z1 + k_p z1 z2 + g u`
/// (Section IV.A; paper values ½, 5π, 1/5, 2, 0.1). It does not use s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DuffingUncertainty<T> {
    /// A.
    pub amplitude: T,
    /// ν.
    pub frequency: T,
    /// k_s.
    pub sin_gain: T,
    /// k_p.
    pub product_gain: T,
    /// g.
    pub input_gain: T,
}

impl<T: Real> Disturbance<T> for DuffingUncertainty<T> {
    fn dim(&self) -> usize {
        1
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        d[0] = self.amplitude * (self.frequency * t).cos()
            + self.sin_gain * z[0].sin()
            + self.product_gain * z[0] * z[1]
            + self.input_gain * input.u[0];
    }
}

/// The paper's nominal model (eq. 40).
pub fn paper_model<T: Real>() -> DuffingModel<T> {
    DuffingParams::default().model_unchecked()
}

/// The paper's truth plant: eq. (40) with its uncertainty.
pub fn paper_plant<T: Real>() -> DuffingPlant<T> {
    // Paper constants are finite and B* = [0; 1]: construction cannot fail.
    UncertainPlant::from_checked(
        paper_model(),
        DuffingUncertaintyParams::default().disturbance_unchecked(),
    )
}

/// The paper's uncertainty.
pub fn paper_uncertainty<T: Real>() -> DuffingUncertainty<T> {
    DuffingUncertaintyParams::default().disturbance_unchecked()
}

/// The paper's initial state z(0) = [1, −5].
pub fn paper_initial_state<T: Real>() -> [T; 2] {
    DuffingParams::default().initial_state()
}

/// The paper's uncontrolled system (Figures 1–2).
pub fn paper_uncontrolled<T: Real>() -> Uncontrolled<DuffingModel<T>> {
    Uncontrolled::new(paper_model())
}
