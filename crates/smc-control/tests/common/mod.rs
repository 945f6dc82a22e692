//! Test-only helpers: a regular-form nominal model, a private paper-type surface and random
//! plant data. (A public regular-form model comes from smc-plant; none is exported here.)
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector, Dyn};
use proptest::prelude::*;
use smc_core::{NominalModel, SlidingSurface};
use smc_surface::{InitialState, NonlinearSurface};

/// The paper's surface from smc-surface, runtime-sized.
pub type PaperSurface = NonlinearSurface<f64, Dyn, Dyn>;

/// `ż = A* z + B* f(z, t)` with a smooth `f_i = sin(c_iᵀz + t) + 0.3 (c_iᵀz)²/(1 + (c_iᵀz)²)`.
#[derive(Clone, Debug)]
pub struct RegularModel {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>, // m×n coefficients of f
}

impl RegularModel {
    pub fn f(&self, t: f64, z: &[f64]) -> DVector<f64> {
        let zv = DVector::from_column_slice(z);
        let y = &self.c * zv;
        y.map(|yi| (yi + t).sin() + 0.3 * yi * yi / (1.0 + yi * yi))
    }
    /// The true plant: `ż = A* z + B* (f + u + d)`.
    pub fn true_rhs(&self, t: f64, z: &[f64], u: &[f64], d: &[f64]) -> DVector<f64> {
        let zv = DVector::from_column_slice(z);
        let v = self.f(t, z) + DVector::from_column_slice(u) + DVector::from_column_slice(d);
        &self.a * zv + &self.b * v
    }
}

impl smc_core::ModelDims for RegularModel {
    type N = nalgebra::Dyn;
    type M = nalgebra::Dyn;
    fn dims(&self) -> (nalgebra::Dyn, nalgebra::Dyn) {
        (nalgebra::Dyn(self.a.nrows()), nalgebra::Dyn(self.b.ncols()))
    }
}

impl NominalModel<f64> for RegularModel {
    fn state_dim(&self) -> usize {
        self.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.b.ncols()
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let zv = DVector::from_column_slice(z);
        let r = &self.a * zv + &self.b * self.f(t, z);
        out.copy_from_slice(r.as_slice());
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(self.b.as_slice());
    }
}

/// f32 version of the same model (for the f32 runs).
#[derive(Clone, Debug)]
pub struct RegularModelF32(pub RegularModel);

impl NominalModel<f32> for RegularModelF32 {
    fn state_dim(&self) -> usize {
        self.0.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.0.b.ncols()
    }
    fn drift(&self, t: f32, z: &[f32], out: &mut [f32]) {
        let z64: Vec<f64> = z.iter().map(|&x| x as f64).collect();
        let mut o = vec![0.0; out.len()];
        self.0.drift(t as f64, &z64, &mut o);
        for (a, b) in out.iter_mut().zip(o) {
            *a = b as f32;
        }
    }
    fn input_matrix(&self, out: &mut [f32]) {
        for (a, b) in out.iter_mut().zip(self.0.b.as_slice()) {
            *a = *b as f32;
        }
    }
}

/// A private paper-type surface `s = Q z + (Λ‖z1‖^(α−1) + Γ c0) z1` (eq. 9) with the exact
/// Jacobian `∂φ/∂z1 = Λ‖z1‖^(α−1)(I + (α−1) ẑẑᵀ) + Γ c0`.
#[derive(Clone, Debug)]
pub struct TestSurface {
    pub q: DMatrix<f64>,      // m×n
    pub lambda: DMatrix<f64>, // m×(n−m)
    pub gamma: DMatrix<f64>,  // m×(n−m)
    pub alpha: f64,
    pub c0: f64, // ‖z1(0)‖
}

impl TestSurface {
    fn parts(&self) -> (usize, usize) {
        (self.q.ncols(), self.q.nrows())
    }
    fn phi_jac(&self, z1: &DVector<f64>) -> DMatrix<f64> {
        let p = z1.len();
        let r = z1.norm();
        let mut j = &self.gamma * self.c0;
        if r > 0.0 {
            let zh = z1 / r;
            let inner = DMatrix::<f64>::identity(p, p) + (self.alpha - 1.0) * &zh * zh.transpose();
            j += &self.lambda * inner * r.powf(self.alpha - 1.0);
        }
        j
    }
}

impl SlidingSurface<f64> for TestSurface {
    fn state_dim(&self) -> usize {
        self.parts().0
    }
    fn surface_dim(&self) -> usize {
        self.parts().1
    }
    fn value(&self, z: &[f64], s: &mut [f64]) {
        let (n, m) = self.parts();
        let zv = DVector::from_column_slice(z);
        let z1 = zv.rows(0, n - m).into_owned();
        let r = z1.norm();
        let scale = if r > 0.0 {
            r.powf(self.alpha - 1.0)
        } else {
            0.0
        };
        let v = &self.q * &zv + (&self.lambda * scale + &self.gamma * self.c0) * z1;
        s.copy_from_slice(v.as_slice());
    }
    fn value_and_rate(&self, z: &[f64], zdot: &[f64], s: &mut [f64], sdot: &mut [f64]) {
        let (n, m) = self.parts();
        self.value(z, s);
        let zv = DVector::from_column_slice(z);
        let zd = DVector::from_column_slice(zdot);
        let z1 = zv.rows(0, n - m).into_owned();
        let v = &self.q * &zd + self.phi_jac(&z1) * zd.rows(0, n - m);
        sdot.copy_from_slice(v.as_slice());
    }
    fn jacobian(&self, z: &[f64], jac: &mut [f64]) {
        let (n, m) = self.parts();
        let zv = DVector::from_column_slice(z);
        let z1 = zv.rows(0, n - m).into_owned();
        let mut j = self.q.clone();
        let pj = self.phi_jac(&z1);
        for c in 0..n - m {
            for r in 0..m {
                j[(r, c)] += pj[(r, c)];
            }
        }
        jac.copy_from_slice(j.as_slice());
    }
    fn linear_part(&self, q: &mut [f64]) {
        q.copy_from_slice(self.q.as_slice());
    }
}

/// Random plant and surface data for given (m, p = n − m).
#[derive(Clone, Debug)]
pub struct Case {
    pub model: RegularModel,
    /// smc-surface's `NonlinearSurface` (exact Jacobian), used by the property tests.
    pub surface: PaperSurface,
    /// The same surface re-implemented privately, as an independent cross-check.
    pub test_surface: TestSurface,
    pub m: usize,
    pub z: Vec<f64>,
}

pub fn mat(r: usize, c: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(r, c, &v[..r * c])
}

/// A strategy for `Case` with `m ∈ ms`, `p ∈ ps`, ‖z1‖ ≥ 0.05.
pub fn case(m: usize, p: usize) -> impl Strategy<Value = Case> {
    let n = m + p;
    (
        prop::collection::vec(-2.0f64..2.0, n * n),
        prop::collection::vec(-0.3f64..0.3, m * m),
        prop::collection::vec(1.0f64..2.0, m),
        prop::collection::vec(-1.0f64..1.0, m * n),
        prop::collection::vec(-1.5f64..1.5, m * p * 3),
        (0.55f64..0.95, 0.1f64..2.0),
        prop::collection::vec(-3.0f64..3.0, n),
    )
        .prop_filter_map(
            "z1 too small",
            move |(a, b2o, b2d, c, qlg, (alpha, c0), z)| {
                let nz1: f64 = z[..p].iter().map(|x| x * x).sum::<f64>().sqrt();
                if nz1 < 0.05 {
                    return None;
                }
                let mut b2 = mat(m, m, &b2o);
                for i in 0..m {
                    b2[(i, i)] += b2d[i];
                }
                let mut b = DMatrix::zeros(n, m);
                b.view_mut((p, 0), (m, m)).copy_from(&b2);
                let mut q = DMatrix::zeros(m, n);
                q.view_mut((0, 0), (m, p))
                    .copy_from(&mat(m, p, &qlg[..m * p]));
                for i in 0..m {
                    q[(i, p + i)] = 1.0;
                }
                let lambda = mat(m, p, &qlg[m * p..2 * m * p]);
                let gamma = mat(m, p, &qlg[2 * m * p..]);
                let upsilon = mat(m, p, &qlg[..m * p]);
                let surface =
                    PaperSurface::new(&upsilon, &lambda, &gamma, alpha, InitialState::Z1Norm(c0))
                        .expect("valid surface data");
                Some(Case {
                    surface,
                    m,
                    model: RegularModel {
                        a: mat(n, n, &a),
                        b,
                        c: mat(m, n, &c),
                    },
                    test_surface: TestSurface {
                        q,
                        lambda,
                        gamma,
                        alpha,
                        c0,
                    },
                    z,
                })
            },
        )
}

pub fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
