//! A plant given in general coordinates `ẋ = A x + B f(t, x) + B (u + d)` and brought to the
//! regular form of eq. (4)–(8) with [`smc_linalg::RegularForm`] (feature `linalg`, std, `f64`).
//!
//! With `z = T x` (eq. 4; `T = [T1; T2]`, `T2 = (BᵀB)⁻¹Bᵀ`, `T1 B = 0`):
//!
//! ```text
//! ż = T A T⁻¹ z + T B (f(t, T⁻¹z) + u + d) = A* z + B* (f + u + d),   B* = [0; I_m]   (eq. 5–8)
//! ```
//!
//! The known nonlinearity f and the uncertainty d are written by the user **in the original
//! coordinates x** (the physics); the model and the plant evaluate them at `x = T⁻¹ z`. The
//! controller, the surface and the simulator all work in z; [`GeneralModel::z_to_x_into`]
//! reports a state back in x. [`GeneralPlant::rhs_x`] evaluates the original equation
//! directly from `(A, B)` (an independent check of the transform).

use std::cell::RefCell;

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};
use smc_core::{Disturbance, NominalModel, Plant, PlantInput};
use smc_linalg::RegularForm;

use crate::error::{check_finite, PlantError};
use crate::model::{ModelDims, Nonlinearity};

/// The nominal model of a general pair `(A, B)`: `ẋ = A x + B f(t, x) + B u`, acting as a
/// [`NominalModel`] in the regular-form coordinates `z = T x` of eq. (4) with drift
/// `a(t, z) = A* z + B* f(t, T⁻¹ z)` and `B* = [0; I_m]` (eq. 6–7).
///
/// `f` is a [`Nonlinearity`] of the original state x (length m). Evaluation allocates nothing
/// (the scratch `x` lives behind a `RefCell`, so the model is `Send` but not `Sync`).
#[derive(Clone, Debug)]
pub struct GeneralModel<F> {
    rf: RegularForm,
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    f: F,
    x: RefCell<DVector<f64>>,
    n: usize,
    m: usize,
}

impl<F: Nonlinearity<f64>> GeneralModel<F> {
    /// Brings `(A, B)` (n×n, n×m, `1 ≤ m < n`, rank B = m by Assumption 2) to regular form.
    ///
    /// Errors: [`PlantError::Transform`] with smc-linalg's message (shapes, non-finite
    /// entries, rank-deficient B, m ≥ n), [`PlantError::DimensionMismatch`] when `f.dim() ≠ m`
    /// or f is written for another n.
    pub fn new<R1, C1, S1, R2, C2, S2>(
        a: &Matrix<f64, R1, C1, S1>,
        b: &Matrix<f64, R2, C2, S2>,
        f: F,
    ) -> Result<Self, PlantError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<f64, R2, C2>,
    {
        let rf = RegularForm::new(a, b)?;
        let (n, m) = (rf.n(), rf.m());
        if f.dim() != m {
            return Err(PlantError::DimensionMismatch {
                what: "nonlinearity f (length m)",
                expected: m,
                got: f.dim(),
            });
        }
        if let Some(nf) = f.state_dim() {
            if nf != n {
                return Err(PlantError::DimensionMismatch {
                    what: "state dimension the nonlinearity is written for",
                    expected: n,
                    got: nf,
                });
            }
        }
        let a = DMatrix::from_fn(n, n, |i, j| a[(i, j)]);
        let b = DMatrix::from_fn(n, m, |i, j| b[(i, j)]);
        check_finite("A*", rf.a_star().as_slice())?;
        Ok(Self {
            rf,
            a,
            b,
            f,
            x: RefCell::new(DVector::zeros(n)),
            n,
            m,
        })
    }

    /// The transform (T, T⁻¹, A*, B*, A11…A22, residuals) of eq. (4)–(8).
    pub fn regular_form(&self) -> &RegularForm {
        &self.rf
    }

    /// The original A (n×n).
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// The original B (n×m).
    pub fn b(&self) -> &DMatrix<f64> {
        &self.b
    }

    /// `A* = T A T⁻¹` of eq. (6).
    pub fn a_star(&self) -> &DMatrix<f64> {
        self.rf.a_star()
    }

    /// The nonlinearity f (of x).
    pub fn nonlinearity(&self) -> &F {
        &self.f
    }

    /// `z = T x` (eq. 4) into `z`; both of length n. No allocation.
    ///
    /// Errors: [`PlantError::DimensionMismatch`] on a wrong length.
    pub fn x_to_z_into(&self, x: &[f64], z: &mut [f64]) -> Result<(), PlantError> {
        self.check_len("x", x.len())?;
        self.check_len("z", z.len())?;
        mat_vec(self.rf.t(), x, z);
        Ok(())
    }

    /// `x = T⁻¹ z` into `x`; both of length n. No allocation. Use it to report a simulated
    /// state (or every row of a record) in the original coordinates.
    ///
    /// Errors: [`PlantError::DimensionMismatch`] on a wrong length.
    pub fn z_to_x_into(&self, z: &[f64], x: &mut [f64]) -> Result<(), PlantError> {
        self.check_len("z", z.len())?;
        self.check_len("x", x.len())?;
        mat_vec(self.rf.t_inv(), z, x);
        Ok(())
    }

    /// `z = T x` as a new vector (e.g. the initial state of a run given in x).
    ///
    /// Errors: [`PlantError::DimensionMismatch`] on a wrong length.
    pub fn to_z(&self, x: &[f64]) -> Result<Vec<f64>, PlantError> {
        let mut z = vec![0.0; self.n];
        self.x_to_z_into(x, &mut z)?;
        Ok(z)
    }

    /// `x = T⁻¹ z` as a new vector.
    ///
    /// Errors: [`PlantError::DimensionMismatch`] on a wrong length.
    pub fn to_x(&self, z: &[f64]) -> Result<Vec<f64>, PlantError> {
        let mut x = vec![0.0; self.n];
        self.z_to_x_into(z, &mut x)?;
        Ok(x)
    }

    fn check_len(&self, what: &'static str, len: usize) -> Result<(), PlantError> {
        if len == self.n {
            Ok(())
        } else {
            Err(PlantError::DimensionMismatch {
                what,
                expected: self.n,
                got: len,
            })
        }
    }
}

impl<F: Nonlinearity<f64>> NominalModel<f64> for GeneralModel<F> {
    fn state_dim(&self) -> usize {
        self.n
    }

    fn input_dim(&self) -> usize {
        self.m
    }

    /// `a(t, z) = A* z + B* f(t, T⁻¹ z)` (eq. 5 in the coordinates of eq. 4).
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let k = self.n - self.m;
        let mut x = self.x.borrow_mut();
        mat_vec(self.rf.t_inv(), z, x.as_mut_slice());
        out[..k].fill(0.0);
        self.f.eval(t, x.as_slice(), &mut out[k..]);
        let a = self.rf.a_star();
        for i in 0..self.n {
            let mut acc = out[i];
            for j in 0..self.n {
                acc += a[(i, j)] * z[j];
            }
            out[i] = acc;
        }
    }

    /// `B* = [0; I_m]` (eq. 7), column-major n×m.
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(self.rf.b_star().as_slice());
    }
}

impl<F> ModelDims for GeneralModel<F> {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        (Dyn(self.n), Dyn(self.m))
    }
}

/// The truth plant `ẋ = A x + B f(t, x) + B (u + d(t, x, u, s))` of a general pair, as a
/// [`Plant`] in the regular-form coordinates `z = T x`:
/// `ż = A* z + B* (f(t, x) + u + d(t, x, u, s))`, `x = T⁻¹ z` (eq. 4–5).
///
/// The disturbance `d` is a [`Disturbance`] **of the original state x**; it still sees the
/// controller's `(u, s)` through [`PlantInput`] (s lives in z-coordinates, as the controller
/// computes it). A disturbance written in z instead composes with
/// [`crate::UncertainPlant`]`::new(model, d)`, since [`GeneralModel`] is a nominal model.
#[derive(Clone, Debug)]
pub struct GeneralPlant<F, D> {
    model: GeneralModel<F>,
    dist: D,
    x: DVector<f64>,
    d: DVector<f64>,
    f: DVector<f64>,
}

impl<F: Nonlinearity<f64>, D: Disturbance<f64>> GeneralPlant<F, D> {
    /// Brings `(A, B)` to regular form (see [`GeneralModel::new`]) and attaches `dist`.
    ///
    /// Errors: those of [`GeneralModel::new`], and [`PlantError::DimensionMismatch`] when
    /// `dist.dim() ≠ m`.
    pub fn new<R1, C1, S1, R2, C2, S2>(
        a: &Matrix<f64, R1, C1, S1>,
        b: &Matrix<f64, R2, C2, S2>,
        f: F,
        dist: D,
    ) -> Result<Self, PlantError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<f64, R2, C2>,
    {
        Self::from_model(GeneralModel::new(a, b, f)?, dist)
    }

    /// Attaches `dist` to an existing model.
    ///
    /// Errors: [`PlantError::DimensionMismatch`] when `dist.dim() ≠ m`.
    pub fn from_model(model: GeneralModel<F>, dist: D) -> Result<Self, PlantError> {
        if dist.dim() != model.m {
            return Err(PlantError::DimensionMismatch {
                what: "disturbance length vs model inputs m",
                expected: model.m,
                got: dist.dim(),
            });
        }
        let (n, m) = (model.n, model.m);
        Ok(Self {
            model,
            dist,
            x: DVector::zeros(n),
            d: DVector::zeros(m),
            f: DVector::zeros(m),
        })
    }

    /// The nominal model (the controller's design model, in z).
    pub fn model(&self) -> &GeneralModel<F> {
        &self.model
    }

    /// The disturbance (of x).
    pub fn disturbance(&self) -> &D {
        &self.dist
    }

    /// The transform of eq. (4)–(8).
    pub fn regular_form(&self) -> &RegularForm {
        self.model.regular_form()
    }

    /// Splits into model and disturbance.
    pub fn into_parts(self) -> (GeneralModel<F>, D) {
        (self.model, self.dist)
    }

    /// The original equation `ẋ = A x + B (f(t, x) + u + d(t, x, u, s))` evaluated directly
    /// from `(A, B)` in x-coordinates, into `dx` (length n). Equals `T⁻¹ ż` at `z = T x`.
    pub fn rhs_x(&mut self, t: f64, x: &[f64], input: PlantInput<'_, f64>, dx: &mut [f64]) {
        let (n, m) = (self.model.n, self.model.m);
        self.model.f.eval(t, x, self.f.as_mut_slice());
        self.dist.eval(t, x, input, self.d.as_mut_slice());
        let (a, b) = (&self.model.a, &self.model.b);
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += a[(i, j)] * x[j];
            }
            for j in 0..m {
                acc += b[(i, j)] * (self.f[j] + input.u[j] + self.d[j]);
            }
            dx[i] = acc;
        }
    }
}

impl<F: Nonlinearity<f64>, D: Disturbance<f64>> Plant<f64> for GeneralPlant<F, D> {
    fn state_dim(&self) -> usize {
        self.model.n
    }

    fn input_dim(&self) -> usize {
        self.model.m
    }

    /// `ż = A* z + B* (f(t, x) + u + d(t, x, u, s))` with `x = T⁻¹ z` (eq. 5). Requires
    /// `input.u.len() = m`.
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        debug_assert_eq!(input.u.len(), self.model.m, "u must have length m");
        self.model.drift(t, z, dz);
        mat_vec(self.model.rf.t_inv(), z, self.x.as_mut_slice());
        self.dist
            .eval(t, self.x.as_slice(), input, self.d.as_mut_slice());
        let k = self.model.n - self.model.m;
        for j in 0..self.model.m {
            dz[k + j] += input.u[j] + self.d[j];
        }
    }
}

fn mat_vec(m: &DMatrix<f64>, x: &[f64], y: &mut [f64]) {
    for (i, yi) in y.iter_mut().enumerate() {
        let mut s = 0.0;
        for (j, xj) in x.iter().enumerate() {
            s += m[(i, j)] * xj;
        }
        *yi = s;
    }
}
