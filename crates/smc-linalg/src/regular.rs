//! The regular-form transform of eq. (4)–(8): z = T x with T = [T1; T2], T2 = (BᵀB)⁻¹Bᵀ,
//! T1 B = 0, so that A* = T A T⁻¹ and B* = T B = [0; B2] with B2 = I_m.

use crate::assumptions::{check_pair, input_rank_dm, InputRankReport};
use crate::dense::{pinv_of, Tolerance};
use crate::fmt::sci;
use crate::util::{from_faer, inverse_logdet, to_dmatrix, to_faer};
use crate::LinalgError;
use core::fmt;
use nalgebra::{DMatrix, DVector, Dim, Matrix, RawStorage, U1};

/// Condition number of B above which [`RegularForm::warning`] warns: 1/√ε ≈ 6.7e7.
///
/// T2 = B⁺ and hence T, T⁻¹ and A* = T A T⁻¹ carry relative errors of order ε·cond(B); past
/// this limit that is above √ε ≈ 1.5e-8, the accuracy the crate's other √ε tests assume, and
/// a design built on the regular form should not be trusted without a check in the original
/// coordinates (or B rescaled / its nearly dependent columns merged).
pub const REGULAR_FORM_CONDITION_LIMIT: f64 = 67_108_864.0;

/// The regular form of a pair (A, B) (paper eq. 4–8), with the transform in both directions.
///
/// # Construction of T
///
/// * `T2 = (BᵀB)⁻¹Bᵀ = B⁺` (eq. 4), so `T2 B = I_m` and `B2 = I_m` in eq. (7).
/// * `T1` ((n−m)×n) has orthonormal rows spanning the left null space of B (`T1 B = 0`).
///   The choice is **deterministic and basis-free**: among all orthonormal bases of that
///   space, T1ᵀ is the one closest (Frobenius) to the first n−m unit vectors `[I; 0]`
///   (orthogonal Procrustes: with any orthonormal basis N of null(Bᵀ), take the SVD
///   `N1ᵀ = U Σ Vᵀ` of its leading (n−m)×(n−m) block and `T1ᵀ = N U Vᵀ`). So z1 stays as close
///   to the first n−m coordinates of x as the geometry allows. The result does not depend on
///   which N the SVD returns whenever N1 is nonsingular (the generic case); otherwise it is
///   still deterministic for a given input.
/// * **Already in regular form:** when the first n−m rows of B are exactly zero
///   (B = [0; B2]), T1 = [I_(n−m) 0] and T2 = [0 B2⁻¹] exactly, so for B2 = I (both of the
///   paper's examples) T = I and A* = A bit for bit.
/// * `T⁻¹ = [T1ᵀ  B]` (exact algebra: T1T1ᵀ = I, T1B = 0, T2T1ᵀ = 0, T2B = I), no inversion.
/// * `B*` is stored as the exact `[0; I_m]`; the computed `T B` differs from it by
///   [`RegularForm::structure_residual`].
///
/// Controllability (Assumption 1) is **not** required for T to exist; check it separately
/// with [`crate::controllability`].
#[derive(Debug, Clone, PartialEq)]
pub struct RegularForm {
    n: usize,
    m: usize,
    t: DMatrix<f64>,
    t_inv: DMatrix<f64>,
    a_star: DMatrix<f64>,
    b_star: DMatrix<f64>,
    already_regular: bool,
    structure_residual: f64,
    inverse_residual: f64,
    input_rank: InputRankReport,
}

impl RegularForm {
    /// Builds the regular form of (A, B): A n×n, B n×m with 1 ≤ m < n and rank B = m
    /// (Assumption 2, default rank tolerance `max(n, m)·ε·σ_max(B)`).
    ///
    /// Errors: [`LinalgError::NotSquare`], [`LinalgError::DimensionMismatch`],
    /// [`LinalgError::NonFinite`], [`LinalgError::InputCount`] (m = 0 or m ≥ n),
    /// [`LinalgError::RankDeficientInput`].
    pub fn new<R1, C1, S1, R2, C2, S2>(
        a: &Matrix<f64, R1, C1, S1>,
        b: &Matrix<f64, R2, C2, S2>,
    ) -> Result<Self, LinalgError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<f64, R2, C2>,
    {
        Self::with_tolerance(a, b, Tolerance::Auto)
    }

    /// [`RegularForm::new`] with an explicit rank tolerance for Assumption 2.
    pub fn with_tolerance<R1, C1, S1, R2, C2, S2>(
        a: &Matrix<f64, R1, C1, S1>,
        b: &Matrix<f64, R2, C2, S2>,
        tol: Tolerance,
    ) -> Result<Self, LinalgError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<f64, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<f64, R2, C2>,
    {
        let (a, b) = (to_dmatrix(a), to_dmatrix(b));
        Self::from_dmatrices(&a, &b, tol)
    }

    fn from_dmatrices(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        tol: Tolerance,
    ) -> Result<Self, LinalgError> {
        let (n, m) = check_pair(a, b)?;
        if m == 0 || m >= n {
            return Err(LinalgError::InputCount { n, m });
        }
        let input_rank = input_rank_dm(b, tol)?;
        input_rank.check()?;
        let k = n - m;
        let already_regular = b.rows(0, k).iter().all(|&v| v == 0.0);
        let mut t = DMatrix::zeros(n, n);
        if already_regular {
            let b2 = b.rows(k, m).into_owned();
            let (inv, _) = inverse_logdet(&to_faer(&b2)).ok_or(LinalgError::Singular {
                what: "B2",
                rcond: 0.0,
            })?;
            for i in 0..k {
                t[(i, i)] = 1.0;
            }
            t.view_mut((k, k), (m, m))
                .copy_from(&from_faer(inv.as_ref()));
        } else {
            let t2 = pinv_of(b, tol, Tolerance::plain_rank_factor(n, m))?.pinv;
            let t1 = procrustes_null_basis(b, k)?;
            t.rows_mut(0, k).copy_from(&t1);
            t.rows_mut(k, m).copy_from(&t2);
        }
        let mut t_inv = DMatrix::zeros(n, n);
        t_inv.columns_mut(0, k).copy_from(&t.rows(0, k).transpose());
        t_inv.columns_mut(k, m).copy_from(b);
        let a_star = &t * a * &t_inv;
        let mut b_star = DMatrix::zeros(n, m);
        for j in 0..m {
            b_star[(k + j, j)] = 1.0;
        }
        let structure_residual = (&t * b - &b_star).norm();
        let inverse_residual = (&t * &t_inv - DMatrix::<f64>::identity(n, n)).norm();
        Ok(Self {
            n,
            m,
            t,
            t_inv,
            a_star,
            b_star,
            already_regular,
            structure_residual,
            inverse_residual,
            input_rank,
        })
    }

    /// Number of states n.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of inputs m.
    pub fn m(&self) -> usize {
        self.m
    }
    /// T = [T1; T2] (n×n), eq. (4).
    pub fn t(&self) -> &DMatrix<f64> {
        &self.t
    }
    /// T1 ((n−m)×n), orthonormal rows, T1 B = 0.
    pub fn t1(&self) -> DMatrix<f64> {
        self.t.rows(0, self.n - self.m).into_owned()
    }
    /// T2 = (BᵀB)⁻¹Bᵀ (m×n), eq. (4).
    pub fn t2(&self) -> DMatrix<f64> {
        self.t.rows(self.n - self.m, self.m).into_owned()
    }
    /// T⁻¹ = [T1ᵀ B] (n×n).
    pub fn t_inv(&self) -> &DMatrix<f64> {
        &self.t_inv
    }
    /// A* = T A T⁻¹, eq. (6).
    pub fn a_star(&self) -> &DMatrix<f64> {
        &self.a_star
    }
    /// B* = T B = [0; B2] = [0; I_m], eq. (7) (stored exactly).
    pub fn b_star(&self) -> &DMatrix<f64> {
        &self.b_star
    }
    /// A11 ((n−m)×(n−m)), eq. (6)/(8a).
    pub fn a11(&self) -> DMatrix<f64> {
        let k = self.n - self.m;
        self.a_star.view((0, 0), (k, k)).into_owned()
    }
    /// A12 ((n−m)×m), eq. (6)/(8a).
    pub fn a12(&self) -> DMatrix<f64> {
        let k = self.n - self.m;
        self.a_star.view((0, k), (k, self.m)).into_owned()
    }
    /// A21 (m×(n−m)), eq. (6)/(8b).
    pub fn a21(&self) -> DMatrix<f64> {
        let k = self.n - self.m;
        self.a_star.view((k, 0), (self.m, k)).into_owned()
    }
    /// A22 (m×m), eq. (6)/(8b).
    pub fn a22(&self) -> DMatrix<f64> {
        let k = self.n - self.m;
        self.a_star.view((k, k), (self.m, self.m)).into_owned()
    }
    /// B2 = I_m (m×m), eq. (7)/(8b).
    pub fn b2(&self) -> DMatrix<f64> {
        DMatrix::identity(self.m, self.m)
    }
    /// Whether B already had the form [0; B2] (then T1 = [I 0], T2 = [0 B2⁻¹] exactly).
    pub fn was_already_regular(&self) -> bool {
        self.already_regular
    }
    /// ‖T B − [0; I_m]‖_F as computed (rounding only; ≈ ε·cond(B)).
    pub fn structure_residual(&self) -> f64 {
        self.structure_residual
    }
    /// ‖T T⁻¹ − I‖_F as computed.
    pub fn inverse_residual(&self) -> f64 {
        self.inverse_residual
    }
    /// The Assumption-2 data of B found on construction.
    pub fn input_rank(&self) -> &InputRankReport {
        &self.input_rank
    }
    /// The 2-norm condition number σ_max(B)/σ_min(B) (from the SVD of Assumption 2).
    pub fn input_condition(&self) -> f64 {
        let r = &self.input_rank.rank;
        r.sigma_max() / r.sigma_min()
    }
    /// Whether cond(B) ≤ [`REGULAR_FORM_CONDITION_LIMIT`], i.e. the transform is accurate to
    /// about √ε or better.
    pub fn is_well_conditioned(&self) -> bool {
        self.input_condition() <= REGULAR_FORM_CONDITION_LIMIT
    }
    /// A warning for the caller to print when B is ill-conditioned
    /// (cond(B) > [`REGULAR_FORM_CONDITION_LIMIT`]), `None` otherwise. Also part of `Display`.
    pub fn warning(&self) -> Option<String> {
        if self.is_well_conditioned() {
            return None;
        }
        let c = self.input_condition();
        Some(format!(
            "warning: cond(B) = {} > {}: the regular form (T, A*) is inaccurate, relative \
             errors up to ε·cond(B) ≈ {}",
            sci(c),
            sci(REGULAR_FORM_CONDITION_LIMIT),
            sci(f64::EPSILON * c)
        ))
    }

    /// z = T x, eq. (4).
    pub fn to_z<R: Dim, S: RawStorage<f64, R, U1>>(
        &self,
        x: &Matrix<f64, R, U1, S>,
    ) -> Result<DVector<f64>, LinalgError> {
        self.check_vec("x", x.nrows())?;
        Ok(&self.t * to_dmatrix(x).column(0))
    }

    /// x = T⁻¹ z.
    pub fn to_x<R: Dim, S: RawStorage<f64, R, U1>>(
        &self,
        z: &Matrix<f64, R, U1, S>,
    ) -> Result<DVector<f64>, LinalgError> {
        self.check_vec("z", z.nrows())?;
        Ok(&self.t_inv * to_dmatrix(z).column(0))
    }

    /// z = T x into a caller buffer, no allocation (slices of length n).
    pub fn x_to_z_into(&self, x: &[f64], z: &mut [f64]) -> Result<(), LinalgError> {
        self.check_vec("x", x.len())?;
        self.check_vec("z", z.len())?;
        mat_vec(&self.t, x, z);
        Ok(())
    }

    /// x = T⁻¹ z into a caller buffer, no allocation (slices of length n).
    pub fn z_to_x_into(&self, z: &[f64], x: &mut [f64]) -> Result<(), LinalgError> {
        self.check_vec("z", z.len())?;
        self.check_vec("x", x.len())?;
        mat_vec(&self.t_inv, z, x);
        Ok(())
    }

    /// A state-matrix quantity in z-coordinates: T M T⁻¹ (e.g. ΔA → T ΔA T⁻¹).
    pub fn transform_state_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &self,
        mat: &Matrix<f64, R, C, S>,
    ) -> Result<DMatrix<f64>, LinalgError> {
        let mat = to_dmatrix(mat);
        crate::util::check_shape("M", &mat, self.n, self.n)?;
        Ok(&self.t * mat * &self.t_inv)
    }

    /// An input-side quantity in z-coordinates: T M (e.g. ΔB → T ΔB, h → T h; n×k).
    pub fn transform_input_matrix<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &self,
        mat: &Matrix<f64, R, C, S>,
    ) -> Result<DMatrix<f64>, LinalgError> {
        let mat = to_dmatrix(mat);
        crate::util::check_shape("M", &mat, self.n, mat.ncols())?;
        Ok(&self.t * mat)
    }

    fn check_vec(&self, what: &'static str, len: usize) -> Result<(), LinalgError> {
        if len != self.n {
            return Err(LinalgError::DimensionMismatch {
                what,
                expected_rows: self.n,
                expected_cols: 1,
                rows: len,
                cols: 1,
            });
        }
        Ok(())
    }

    /// The transform as multi-line text (same as `Display`).
    pub fn summary(&self) -> String {
        self.to_string()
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

/// Orthonormal basis (rows) of the left null space of B closest to [I_k 0].
fn procrustes_null_basis(b: &DMatrix<f64>, k: usize) -> Result<DMatrix<f64>, LinalgError> {
    let n = b.nrows();
    let m = b.ncols();
    let svd = to_faer(b)
        .svd()
        .map_err(|_| LinalgError::Decomposition { what: "SVD" })?;
    let u = from_faer(svd.U());
    let nb = u.columns(m, k).into_owned(); // n×k, orthonormal, Bᵀ N = 0
    let mk = nb.rows(0, k).transpose(); // k×k = Nᵀ [I; 0]
    let s2 = to_faer(&mk)
        .svd()
        .map_err(|_| LinalgError::Decomposition { what: "SVD" })?;
    let omega = from_faer(s2.U()) * from_faer(s2.V()).transpose();
    let basis = nb * omega; // n×k
    debug_assert_eq!(basis.nrows(), n);
    Ok(basis.transpose())
}

impl fmt::Display for RegularForm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "Regular form (eq. 4-8), n = {}, m = {}{}",
            self.n,
            self.m,
            if self.already_regular {
                " (B was already [0; B2]: T1 = [I 0])"
            } else {
                ""
            }
        )?;
        writeln!(
            f,
            "  ‖TB − [0; I]‖_F = {}, ‖T T⁻¹ − I‖_F = {}",
            sci(self.structure_residual),
            sci(self.inverse_residual)
        )?;
        writeln!(f, "  cond(B) = {}", sci(self.input_condition()))?;
        if let Some(w) = self.warning() {
            writeln!(f, "  {w}")?;
        }
        write!(
            f,
            "  T ={}  A* = T A T⁻¹ ={}  B* ={}",
            self.t, self.a_star, self.b_star
        )
    }
}
