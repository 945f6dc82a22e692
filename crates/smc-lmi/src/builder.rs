//! The LMI feasibility builder.

use crate::{check_finite, check_shape, sym_max_eig, LmiError};
use nalgebra::DMatrix;

/// The shape of a matrix variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarKind {
    /// A symmetric `n×n` matrix (`n(n+1)/2` scalar unknowns).
    Symmetric(usize),
    /// A full `rows×cols` matrix (`rows·cols` scalar unknowns).
    Full(usize, usize),
}

impl VarKind {
    /// `(rows, cols)`.
    pub fn shape(self) -> (usize, usize) {
        match self {
            VarKind::Symmetric(n) => (n, n),
            VarKind::Full(r, c) => (r, c),
        }
    }

    /// Number of scalar unknowns.
    pub fn scalar_count(self) -> usize {
        match self {
            VarKind::Symmetric(n) => n * (n + 1) / 2,
            VarKind::Full(r, c) => r * c,
        }
    }

    /// The matrix of basis direction `k` (0-based, `k < scalar_count()`).
    ///
    /// Symmetric: the upper triangle column by column, `(0,0), (0,1), (1,1), (0,2), …`; an
    /// off-diagonal direction sets both `(i,j)` and `(j,i)` to 1. Full: column-major.
    pub fn basis(self, k: usize) -> DMatrix<f64> {
        let (r, c) = self.shape();
        let mut m = DMatrix::zeros(r, c);
        match self {
            VarKind::Symmetric(_) => {
                let (i, j) = tri_index(k);
                m[(i, j)] = 1.0;
                m[(j, i)] = 1.0;
            }
            VarKind::Full(rows, _) => {
                m[(k % rows, k / rows)] = 1.0;
            }
        }
        m
    }

    /// Assembles the matrix from its scalar unknowns (the ordering of [`VarKind::basis`]).
    pub fn assemble(self, x: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.shape().0, self.shape().1);
        for (k, &v) in x.iter().enumerate().take(self.scalar_count()) {
            m += self.basis(k) * v;
        }
        m
    }
}

/// Upper-triangle column-major index `k ↦ (i, j)`, `i ≤ j`.
pub(crate) fn tri_index(k: usize) -> (usize, usize) {
    let mut j = 0;
    while (j + 1) * (j + 2) / 2 <= k {
        j += 1;
    }
    (k - j * (j + 1) / 2, j)
}

/// Handle of a declared matrix variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VarId(pub(crate) usize);

impl VarId {
    /// The declaration index (0-based).
    pub fn index(self) -> usize {
        self.0
    }
}

/// Which definiteness a constraint demands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sense {
    /// `F(x) ≺ 0` (with margin: `F(x) ⪯ −ε I`).
    NegativeDefinite,
    /// `F(x) ≻ 0` (with margin: `F(x) ⪰ ε I`).
    PositiveDefinite,
}

/// One linear term `L · V · R` or `L · Vᵀ · R`.
#[derive(Clone, Debug)]
struct Term {
    left: DMatrix<f64>,
    var: VarId,
    transposed: bool,
    right: DMatrix<f64>,
}

/// Collects the terms of one constraint; finish with [`LmiProblem::add`].
#[derive(Clone, Debug)]
pub struct ConstraintBuilder {
    size: usize,
    sense: Sense,
    terms: Vec<Term>,
    constant: DMatrix<f64>,
    label: &'static str,
}

impl ConstraintBuilder {
    /// General term `L · V · R` (`transposed = false`) or `L · Vᵀ · R`.
    pub fn term(
        mut self,
        left: &DMatrix<f64>,
        var: VarId,
        transposed: bool,
        right: &DMatrix<f64>,
    ) -> Self {
        self.terms.push(Term {
            left: left.clone(),
            var,
            transposed,
            right: right.clone(),
        });
        self
    }

    fn eye(n: usize) -> DMatrix<f64> {
        DMatrix::identity(n, n)
    }

    /// `A X` (X of size k×q ⇒ A is size×k, the right factor is I_q).
    pub fn left_mul(self, a: &DMatrix<f64>, x: VarId, x_cols: usize) -> Self {
        self.term(a, x, false, &Self::eye(x_cols))
    }

    /// `X Aᵀ` for an `n×n` variable X and `A` with n columns.
    pub fn right_mul_t(self, x: VarId, a: &DMatrix<f64>) -> Self {
        let at = a.transpose();
        self.term(&Self::eye(a.ncols()), x, false, &at)
    }

    /// `A X + X Aᵀ` for a symmetric `n×n` X.
    pub fn a_x_plus_x_at(self, a: &DMatrix<f64>, x: VarId) -> Self {
        let n = a.ncols();
        self.left_mul(a, x, n).right_mul_t(x, a)
    }

    /// `B Y` for `Y` of size `m×q`.
    pub fn b_y(self, b: &DMatrix<f64>, y: VarId, y_cols: usize) -> Self {
        self.left_mul(b, y, y_cols)
    }

    /// `Yᵀ Bᵀ` for `Y` of size `m×q` (q = size).
    pub fn yt_bt(self, y: VarId, b: &DMatrix<f64>) -> Self {
        let bt = b.transpose();
        let l = Self::eye(self.size);
        self.term(&l, y, true, &bt)
    }

    /// `c · X` for a square `size×size` X.
    pub fn scaled(self, c: f64, x: VarId) -> Self {
        let l = Self::eye(self.size) * c;
        let r = Self::eye(self.size);
        self.term(&l, x, false, &r)
    }

    /// Adds a constant symmetric matrix `C`.
    pub fn constant(mut self, c: &DMatrix<f64>) -> Self {
        if c.shape() == self.constant.shape() {
            self.constant += c;
        } else {
            // Remember the wrong shape; `add` reports it.
            self.constant = c.clone();
        }
        self
    }

    /// A label for reports.
    pub fn label(mut self, label: &'static str) -> Self {
        self.label = label;
        self
    }
}

/// A validated constraint: `F(x) = C + Σ_k x_k F_k` with the basis images precomputed.
#[derive(Clone, Debug)]
pub(crate) struct AffineConstraint {
    pub(crate) size: usize,
    pub(crate) sense: Sense,
    pub(crate) label: &'static str,
    pub(crate) terms: Vec<(VarId, bool, DMatrix<f64>, DMatrix<f64>)>,
    pub(crate) constant: DMatrix<f64>,
}

/// Values of all variables of a problem (in declaration order).
#[derive(Clone, Debug, PartialEq)]
pub struct LmiPoint {
    /// One matrix per declared variable.
    pub values: Vec<DMatrix<f64>>,
}

/// The margin of one constraint at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstraintMargin {
    /// The constraint's label.
    pub label: &'static str,
    /// `λ_max(F)` for `≺ 0`, `λ_max(−F)` for `≻ 0`: negative means satisfied, and `−value` is
    /// the eigenvalue margin.
    pub worst_eigenvalue: f64,
}

/// The result of [`LmiProblem::check`].
#[derive(Clone, Debug, PartialEq)]
pub struct LmiCheck {
    /// Per-constraint margins.
    pub constraints: Vec<ConstraintMargin>,
}

impl LmiCheck {
    /// The largest `worst_eigenvalue` over all constraints (negative ⇔ strictly feasible).
    pub fn worst(&self) -> f64 {
        self.constraints
            .iter()
            .map(|c| c.worst_eigenvalue)
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// `true` when every constraint holds with eigenvalue margin `margin ≥ 0`.
    pub fn satisfied_with(&self, margin: f64) -> bool {
        self.worst() < -margin
    }
}

/// An LMI feasibility problem: variables and constraints `F_i(X_1, …) ≺ 0` / `≻ 0`.
///
/// ```
/// use nalgebra::dmatrix;
/// use smc_lmi::{LmiPoint, LmiProblem, Sense};
/// // Lyapunov: A X + X Aᵀ ≺ 0, X ≻ 0 for a stable A.
/// let a = dmatrix![-1.0, 2.0; 0.0, -3.0];
/// let mut p = LmiProblem::new();
/// let x = p.symmetric(2);
/// let c = p.constraint(2, Sense::NegativeDefinite).a_x_plus_x_at(&a, x);
/// p.add(c).unwrap();
/// p.positive_definite(x).unwrap();
/// // Check a candidate point (X solving A X + X Aᵀ = −I would do; try a guess):
/// let pt = LmiPoint { values: vec![dmatrix![1.0, 0.3; 0.3, 0.5]] };
/// assert!(p.check(&pt).unwrap().worst() < 0.0);
/// ```
#[derive(Clone, Debug, Default)]
pub struct LmiProblem {
    pub(crate) vars: Vec<VarKind>,
    pub(crate) constraints: Vec<AffineConstraint>,
}

impl LmiProblem {
    /// An empty problem.
    pub fn new() -> Self {
        Self::default()
    }

    /// Declares a symmetric `n×n` variable.
    pub fn symmetric(&mut self, n: usize) -> VarId {
        self.vars.push(VarKind::Symmetric(n));
        VarId(self.vars.len() - 1)
    }

    /// Declares a full `rows×cols` variable.
    pub fn full(&mut self, rows: usize, cols: usize) -> VarId {
        self.vars.push(VarKind::Full(rows, cols));
        VarId(self.vars.len() - 1)
    }

    /// The declared variables.
    pub fn variables(&self) -> &[VarKind] {
        &self.vars
    }

    /// Total number of scalar unknowns.
    pub fn scalar_count(&self) -> usize {
        self.vars.iter().map(|v| v.scalar_count()).sum()
    }

    /// Number of constraints.
    pub fn constraint_count(&self) -> usize {
        self.constraints.len()
    }

    /// Starts a `size×size` constraint.
    pub fn constraint(&self, size: usize, sense: Sense) -> ConstraintBuilder {
        ConstraintBuilder {
            size,
            sense,
            terms: Vec::new(),
            constant: DMatrix::zeros(size, size),
            label: "lmi",
        }
    }

    /// Shorthand: `X ≻ 0` for a symmetric variable.
    pub fn positive_definite(&mut self, x: VarId) -> Result<(), LmiError> {
        let n = self.kind(x)?.shape().0;
        let c = self
            .constraint(n, Sense::PositiveDefinite)
            .scaled(1.0, x)
            .label("X > 0");
        self.add(c)
    }

    fn kind(&self, v: VarId) -> Result<VarKind, LmiError> {
        self.vars
            .get(v.0)
            .copied()
            .ok_or(LmiError::UnknownVariable {
                id: v.0,
                count: self.vars.len(),
            })
    }

    /// Validates the constraint (shapes, finiteness, symmetry of the affine map) and adds it.
    pub fn add(&mut self, c: ConstraintBuilder) -> Result<(), LmiError> {
        let n = c.size;
        check_shape("constraint constant", &c.constant, n, n)?;
        let mut terms = Vec::with_capacity(c.terms.len());
        for t in &c.terms {
            let (r, q) = self.kind(t.var)?.shape();
            let (vr, vc) = if t.transposed { (q, r) } else { (r, q) };
            check_shape("term left factor", &t.left, n, vr)?;
            check_shape("term right factor", &t.right, vc, n)?;
            check_finite("term left factor", &t.left)?;
            terms.push((t.var, t.transposed, t.left.clone(), t.right.clone()));
        }
        let ac = AffineConstraint {
            size: n,
            sense: c.sense,
            label: c.label,
            terms,
            constant: c.constant,
        };
        let index = self.constraints.len();
        let tol = |m: &DMatrix<f64>| 1e-12 * (1.0 + m.norm());
        let asym = (&ac.constant - ac.constant.transpose()).norm();
        if asym > tol(&ac.constant) {
            return Err(LmiError::NotSymmetric {
                index,
                term: usize::MAX,
                asymmetry: asym,
            });
        }
        let mut k = 0;
        for (vi, kind) in self.vars.iter().enumerate() {
            for j in 0..kind.scalar_count() {
                let fk = ac.basis_image(VarId(vi), &kind.basis(j));
                let asym = (&fk - fk.transpose()).norm();
                if asym > tol(&fk) {
                    return Err(LmiError::NotSymmetric {
                        index,
                        term: k,
                        asymmetry: asym,
                    });
                }
                k += 1;
            }
        }
        self.constraints.push(ac);
        Ok(())
    }

    /// `F_i` at a point (the raw matrix, before the sense is applied).
    pub fn evaluate(&self, i: usize, point: &LmiPoint) -> Result<DMatrix<f64>, LmiError> {
        self.check_point(point)?;
        let c = self.constraints.get(i).ok_or(LmiError::UnknownVariable {
            id: i,
            count: self.constraints.len(),
        })?;
        Ok(c.value(point))
    }

    fn check_point(&self, point: &LmiPoint) -> Result<(), LmiError> {
        if point.values.len() != self.vars.len() {
            return Err(LmiError::DimensionMismatch {
                what: "point (number of variables)",
                expected_rows: self.vars.len(),
                expected_cols: 1,
                rows: point.values.len(),
                cols: 1,
            });
        }
        for (v, k) in point.values.iter().zip(&self.vars) {
            let (r, c) = k.shape();
            check_shape("point variable", v, r, c)?;
        }
        Ok(())
    }

    /// Eigenvalue margins of every constraint at `point` (an independent check of any solver).
    pub fn check(&self, point: &LmiPoint) -> Result<LmiCheck, LmiError> {
        self.check_point(point)?;
        let constraints = self
            .constraints
            .iter()
            .map(|c| {
                let f = c.value(point);
                let worst = match c.sense {
                    Sense::NegativeDefinite => sym_max_eig(&f),
                    Sense::PositiveDefinite => sym_max_eig(&(-f)),
                };
                ConstraintMargin {
                    label: c.label,
                    worst_eigenvalue: worst,
                }
            })
            .collect();
        Ok(LmiCheck { constraints })
    }
}

impl AffineConstraint {
    /// The image of variable `v` set to `m` (all other variables 0), without the constant.
    pub(crate) fn basis_image(&self, v: VarId, m: &DMatrix<f64>) -> DMatrix<f64> {
        let mut out = DMatrix::zeros(self.size, self.size);
        for (var, tr, l, r) in &self.terms {
            if *var == v {
                if *tr {
                    out += l * m.transpose() * r;
                } else {
                    out += l * m * r;
                }
            }
        }
        out
    }

    pub(crate) fn value(&self, point: &LmiPoint) -> DMatrix<f64> {
        let mut out = self.constant.clone();
        for (var, tr, l, r) in &self.terms {
            let m = &point.values[var.0];
            if *tr {
                out += l * m.transpose() * r;
            } else {
                out += l * m * r;
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn tri_index_order() {
        let got: Vec<_> = (0..6).map(tri_index).collect();
        assert_eq!(got, vec![(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]);
    }

    #[test]
    fn assemble_inverts_basis() {
        let k = VarKind::Symmetric(3);
        let x = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let m = k.assemble(&x);
        assert_eq!(m, dmatrix![1.0, 2.0, 4.0; 2.0, 3.0, 5.0; 4.0, 5.0, 6.0]);
        let f = VarKind::Full(2, 3).assemble(&x);
        assert_eq!(f, dmatrix![1.0, 3.0, 5.0; 2.0, 4.0, 6.0]);
    }

    #[test]
    fn hand_evaluated_constraint() {
        // A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2 X, evaluated by hand.
        let a = dmatrix![0.0, 1.0; 1.0, -0.5];
        let b = dmatrix![0.0; 1.0];
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        let y = p.full(1, 2);
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .a_x_plus_x_at(&a, x)
            .b_y(&b, y, 2)
            .yt_bt(y, &b)
            .scaled(2.0, x);
        p.add(c).unwrap();
        let xv = dmatrix![2.0, -1.0; -1.0, 3.0];
        let yv = dmatrix![-4.0, -6.0];
        let pt = LmiPoint {
            values: vec![xv.clone(), yv.clone()],
        };
        let f = p.evaluate(0, &pt).unwrap();
        let expect =
            &a * &xv + &xv * a.transpose() + &b * &yv + yv.transpose() * b.transpose() + &xv * 2.0;
        assert!((f - expect).norm() < 1e-14);
    }

    #[test]
    fn asymmetric_constraint_rejected() {
        let a = dmatrix![0.0, 1.0; 0.0, 0.0];
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        let c = p.constraint(2, Sense::NegativeDefinite).left_mul(&a, x, 2);
        assert!(matches!(p.add(c), Err(LmiError::NotSymmetric { .. })));
    }

    #[test]
    fn wrong_shapes_rejected() {
        let a = dmatrix![0.0, 1.0, 2.0];
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .a_x_plus_x_at(&a, x);
        assert!(matches!(p.add(c), Err(LmiError::DimensionMismatch { .. })));
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .constant(&dmatrix![1.0]);
        assert!(matches!(p.add(c), Err(LmiError::DimensionMismatch { .. })));
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .constant(&dmatrix![1.0, 0.0; f64::INFINITY, 1.0]);
        let e = p.add(c).unwrap_err();
        assert!(
            matches!(e, LmiError::NonFinite { row: 1, col: 0, value, .. } if value == f64::INFINITY),
            "{e}"
        );
        assert!(e.to_string().contains("[(1, 0)] = inf"), "{e}");
    }

    #[test]
    fn check_reports_eigen_margins() {
        // X ≻ 0 and X − 2I ≺ 0 at X = diag(1, 3): margins λ_max(−X) = −1, λ_max(X − 2I) = 1.
        let mut p = LmiProblem::new();
        let x = p.symmetric(2);
        p.positive_definite(x).unwrap();
        let c = p
            .constraint(2, Sense::NegativeDefinite)
            .scaled(1.0, x)
            .constant(&(DMatrix::identity(2, 2) * -2.0));
        p.add(c).unwrap();
        let pt = LmiPoint {
            values: vec![dmatrix![1.0, 0.0; 0.0, 3.0]],
        };
        let chk = p.check(&pt).unwrap();
        assert!((chk.constraints[0].worst_eigenvalue + 1.0).abs() < 1e-14);
        assert!((chk.constraints[1].worst_eigenvalue - 1.0).abs() < 1e-14);
        assert!(!chk.satisfied_with(0.0));
    }
}
