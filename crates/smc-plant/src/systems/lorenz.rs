//! The Lorenz system, paper eq. (41)–(42):
//!
//! ```text
//! ż1 = −a z1 + a z2
//! ż2 =  b z1 − z2 − z1 z3   (+ u1 + d1)
//! ż3 = −c z3 + z1 z2        (+ u2 + d2)
//! ```
//!
//! Regular form (n = 3, m = 2): `A* = [[−a, a, 0], [b, −1, 0], [0, 0, −c]]`,
//! `B* = [[0, 0], [1, 0], [0, 1]]`, `f(z) = [−z1 z3, z1 z2]`. Paper values: a = 8, b = 60,
//! c = 10/3, z(0) = [2, 4, −5]; uncertainty
//!
//! ```text
//! d = ‖s‖^(1/2) [ ½z1² + sin(2t) z1 + 0.2 z2 + z3 + t/6 + sin²(2t) ;
//!                 ½z1² + 0.3 cos z1 + ½ z2 z3 ]  +  [[0.1, 0.5], [0, 0.7]] u
//! ```
//!
//! It depends on the controller's sliding variable s (through [`smc_core::PlantInput`]).

use nalgebra::{Matrix2, Matrix3, U2, U3};
use smc_core::{Disturbance, PlantInput, Real};

use super::finite;
use crate::{Nonlinearity, PlantError, RegularFormModel, UncertainPlant, Uncontrolled};

/// Parameters of eq. (41); `Default` gives the paper's values.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LorenzParams {
    /// Prandtl number a (paper: 8).
    pub a: f64,
    /// Rayleigh number b (paper: 60).
    pub b: f64,
    /// Geometric factor c (paper: 10/3).
    pub c: f64,
    /// Initial state z(0) (paper: [2, 4, −5]).
    pub z0: [f64; 3],
}

impl Default for LorenzParams {
    fn default() -> Self {
        Self {
            a: 8.0,
            b: 60.0,
            c: 10.0 / 3.0,
            z0: [2.0, 4.0, -5.0],
        }
    }
}

/// `f(z) = [−z1 z3, z1 z2]` of eq. (42).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LorenzNonlinearity;

impl<T: Real> Nonlinearity<T> for LorenzNonlinearity {
    fn dim(&self) -> usize {
        2
    }
    fn state_dim(&self) -> Option<usize> {
        Some(3)
    }
    fn eval(&self, _t: T, z: &[T], f: &mut [T]) {
        f[0] = -z[0] * z[2];
        f[1] = z[0] * z[1];
    }
}

/// The nominal Lorenz model (eq. 42) with fixed sizes.
pub type LorenzModel<T> = RegularFormModel<T, U3, U2, LorenzNonlinearity>;

/// The Lorenz truth plant with the paper's uncertainty.
pub type LorenzPlant<T> = UncertainPlant<T, LorenzModel<T>, LorenzUncertainty<T>>;

impl LorenzParams {
    /// Checks that every parameter is finite.
    pub fn validate(&self) -> Result<(), PlantError> {
        finite(
            "LorenzParams [a, b, c, z0]",
            &[self.a, self.b, self.c, self.z0[0], self.z0[1], self.z0[2]],
        )
    }

    /// The nominal model of eq. (42).
    pub fn model<T: Real>(&self) -> Result<LorenzModel<T>, PlantError> {
        self.validate()?;
        Ok(self.model_unchecked())
    }

    fn model_unchecked<T: Real>(&self) -> LorenzModel<T> {
        let l = T::lit;
        #[rustfmt::skip]
        let a = Matrix3::new(
            l(-self.a), l(self.a), l(0.0),
            l(self.b), l(-1.0), l(0.0),
            l(0.0), l(0.0), l(-self.c),
        );
        RegularFormModel::assemble(a, Matrix2::identity(), LorenzNonlinearity)
    }

    /// The initial state z(0).
    pub fn initial_state<T: Real>(&self) -> [T; 3] {
        self.z0.map(T::lit)
    }

    /// The uncontrolled system (u = 0, d = 0): the paper's Figures 8–9.
    pub fn uncontrolled<T: Real>(&self) -> Result<Uncontrolled<LorenzModel<T>>, PlantError> {
        Ok(Uncontrolled::new(self.model()?))
    }

    /// The truth plant with uncertainty `unc`.
    pub fn truth<T: Real>(
        &self,
        unc: &LorenzUncertaintyParams,
    ) -> Result<LorenzPlant<T>, PlantError> {
        UncertainPlant::new(self.model()?, unc.disturbance()?)
    }
}

/// Coefficients of the paper's Lorenz uncertainty `d = ‖s‖^p φ(t, z) + G u`; `Default` gives
/// the paper's p = 1/2 and `G = [[0.1, 0.5], [0, 0.7]]`. The state/time part φ is fixed to
/// the paper's expression (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct LorenzUncertaintyParams {
    /// The power p of ‖s‖ (paper: 1/2).
    pub s_power: f64,
    /// Scale of φ (paper: 1).
    pub scale: f64,
    /// G, row-major (paper: [[0.1, 0.5], [0, 0.7]]).
    pub input_gain: [[f64; 2]; 2],
}

impl Default for LorenzUncertaintyParams {
    fn default() -> Self {
        Self {
            s_power: 0.5,
            scale: 1.0,
            input_gain: [[0.1, 0.5], [0.0, 0.7]],
        }
    }
}

impl LorenzUncertaintyParams {
    /// The disturbance; errors on non-finite coefficients or a negative power.
    pub fn disturbance<T: Real>(&self) -> Result<LorenzUncertainty<T>, PlantError> {
        let g = self.input_gain;
        finite(
            "LorenzUncertaintyParams",
            &[self.s_power, self.scale, g[0][0], g[0][1], g[1][0], g[1][1]],
        )?;
        if self.s_power < 0.0 {
            return Err(PlantError::InvalidParameter {
                name: "s_power",
                value: self.s_power,
                reason: "must be >= 0",
            });
        }
        Ok(self.disturbance_unchecked())
    }

    fn disturbance_unchecked<T: Real>(&self) -> LorenzUncertainty<T> {
        let g = self.input_gain;
        LorenzUncertainty {
            s_power: T::lit(self.s_power),
            scale: T::lit(self.scale),
            input_gain: Matrix2::new(g[0][0], g[0][1], g[1][0], g[1][1]).map(T::lit),
        }
    }
}

/// The paper's Lorenz uncertainty (module docs): `d = scale · ‖s‖^p φ(t, z) + G u`.
/// With an empty s (a controller without a sliding variable) ‖s‖ = 0 and only `G u` remains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LorenzUncertainty<T: Real> {
    /// p.
    pub s_power: T,
    /// Scale of φ.
    pub scale: T,
    /// G.
    pub input_gain: Matrix2<T>,
}

impl<T: Real> LorenzUncertainty<T> {
    /// The state/time part `φ(t, z)` (before the ‖s‖^p factor).
    pub fn phi(&self, t: T, z: &[T]) -> [T; 2] {
        let l = T::lit;
        let (z1, z2, z3) = (z[0], z[1], z[2]);
        let s2t = (l(2.0) * t).sin();
        let half_z1sq = l(0.5) * z1 * z1;
        [
            half_z1sq + s2t * z1 + l(0.2) * z2 + z3 + t / l(6.0) + s2t * s2t,
            half_z1sq + l(0.3) * z1.cos() + l(0.5) * z2 * z3,
        ]
    }
}

impl<T: Real> Disturbance<T> for LorenzUncertainty<T> {
    fn dim(&self) -> usize {
        2
    }
    #[inline(always)]
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        // ‖s‖^p (p = ½ in the paper: a square root, not `powf`)
        let k = crate::disturbance::surface_norm_pow(input.s, self.s_power);
        let phi = self.phi(t, z);
        let u = input.u;
        let g = &self.input_gain;
        d[0] = self.scale * k * phi[0] + g[(0, 0)] * u[0] + g[(0, 1)] * u[1];
        d[1] = self.scale * k * phi[1] + g[(1, 0)] * u[0] + g[(1, 1)] * u[1];
    }
}

/// The paper's nominal model (eq. 42).
pub fn paper_model<T: Real>() -> LorenzModel<T> {
    LorenzParams::default().model_unchecked()
}

/// The paper's uncertainty.
pub fn paper_uncertainty<T: Real>() -> LorenzUncertainty<T> {
    LorenzUncertaintyParams::default().disturbance_unchecked()
}

/// The paper's truth plant: eq. (42) with its uncertainty.
pub fn paper_plant<T: Real>() -> LorenzPlant<T> {
    UncertainPlant::from_checked(paper_model(), paper_uncertainty())
}

/// The paper's initial state z(0) = [2, 4, −5].
pub fn paper_initial_state<T: Real>() -> [T; 3] {
    LorenzParams::default().initial_state()
}

/// The paper's uncontrolled system (Figures 8–9).
pub fn paper_uncontrolled<T: Real>() -> Uncontrolled<LorenzModel<T>> {
    Uncontrolled::new(paper_model())
}
