//! Independent, hand-written transcriptions of the paper's Section IV plants (truth models with
//! their uncertainties), used to cross-check smc-plant and to build the paper's loops.
#![allow(dead_code)]

use smc_core::{NominalModel, Plant, PlantInput};

/// Duffing–Holmes, eq. (39)–(40) with c1 = −1, c2 = 0.073, l = 3.97, ω = 0.68 and
/// d = ½cos(5πt) + ⅕ sin z1 + 2 z1 z2 + 0.1 u (Section IV.A).
#[derive(Clone, Copy, Debug, Default)]
pub struct HandDuffing;

impl HandDuffing {
    fn drift2(t: f64, z: &[f64]) -> f64 {
        z[0] - 0.073 * z[1] - z[0].powi(3) + 3.97 * (0.68 * t).cos()
    }
}

impl Plant<f64> for HandDuffing {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        let u = input.u[0];
        let d = 0.5 * (5.0 * std::f64::consts::PI * t).cos()
            + 0.2 * z[0].sin()
            + 2.0 * z[0] * z[1]
            + 0.1 * u;
        dz[0] = z[1];
        dz[1] = Self::drift2(t, z) + u + d;
    }
}

impl smc_core::ModelDims for HandDuffing {
    type N = nalgebra::U2;
    type M = nalgebra::U1;
    fn dims(&self) -> (nalgebra::U2, nalgebra::U1) {
        (nalgebra::U2, nalgebra::U1)
    }
}

impl NominalModel<f64> for HandDuffing {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        out[0] = z[1];
        out[1] = Self::drift2(t, z);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0]);
    }
}

/// Lorenz, eq. (41)–(42) with a = 8, b = 60, c = 10/3 and the Section IV.B uncertainty
/// d = ‖s‖^½ [½z1² + sin(2t) z1 + 0.2 z2 + z3 + t/6 + sin²(2t); ½z1² + 0.3 cos z1 + ½ z2 z3]
///   + [[0.1, 0.5], [0, 0.7]] u.
#[derive(Clone, Copy, Debug, Default)]
pub struct HandLorenz;

impl HandLorenz {
    fn drift(t: f64, z: &[f64], out: &mut [f64]) {
        let _ = t;
        out[0] = -8.0 * z[0] + 8.0 * z[1];
        out[1] = 60.0 * z[0] - z[1] - z[0] * z[2];
        out[2] = -10.0 / 3.0 * z[2] + z[0] * z[1];
    }
}

impl Plant<f64> for HandLorenz {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        let u = input.u;
        let s = input.s;
        let ns = (s[0] * s[0] + s[1] * s[1]).sqrt().sqrt();
        let st = (2.0 * t).sin();
        let d1 = ns * (0.5 * z[0] * z[0] + st * z[0] + 0.2 * z[1] + z[2] + t / 6.0 + st * st)
            + 0.1 * u[0]
            + 0.5 * u[1];
        let d2 = ns * (0.5 * z[0] * z[0] + 0.3 * z[0].cos() + 0.5 * z[1] * z[2]) + 0.7 * u[1];
        Self::drift(t, z, dz);
        dz[1] += u[0] + d1;
        dz[2] += u[1] + d2;
    }
}

impl smc_core::ModelDims for HandLorenz {
    type N = nalgebra::U3;
    type M = nalgebra::U2;
    fn dims(&self) -> (nalgebra::U3, nalgebra::U2) {
        (nalgebra::U3, nalgebra::U2)
    }
}

impl NominalModel<f64> for HandLorenz {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        Self::drift(t, z, out);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        // column-major 3×2: [0 0; 1 0; 0 1]
        out.copy_from_slice(&[0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    }
}
