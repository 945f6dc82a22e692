//! The error type of the crate.

use crate::fmt::{cplx, sci};

/// Every failure of `smc-linalg`. Messages carry the numbers that decide the failure
/// (which matrix, which dimension, which eigenvalue, which tolerance).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LinalgError {
    /// A matrix does not have the shape the operation needs.
    #[error("{what} must be {expected_rows}×{expected_cols}, got {rows}×{cols}")]
    DimensionMismatch {
        /// Which argument (e.g. `"B"`).
        what: &'static str,
        /// Required number of rows.
        expected_rows: usize,
        /// Required number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix that must be square is not.
    #[error("{what} must be square, got {rows}×{cols}")]
    NotSquare {
        /// Which argument.
        what: &'static str,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix has no rows or no columns where at least one is needed.
    #[error("{what} is empty ({rows}×{cols})")]
    Empty {
        /// Which argument.
        what: &'static str,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("{what}[({row}, {col})] = {value} is not finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// The offending value.
        value: f64,
    },
    /// A tolerance is negative or not finite.
    #[error("tolerance {value} is invalid: it must be finite and ≥ 0")]
    InvalidTolerance {
        /// The offending value.
        value: f64,
    },
    /// The regular form (eq. 4–8) needs 1 ≤ m < n.
    #[error("the regular form needs 1 ≤ m < n, got n = {n} states and m = {m} inputs")]
    InputCount {
        /// Number of states.
        n: usize,
        /// Number of inputs.
        m: usize,
    },
    /// Assumption 2 fails: rank B < m.
    #[error(
        "Assumption 2 fails: rank B = {rank} < m = {m} (σ_min = {}, tol = {})",
        sci(*sigma_min),
        sci(*tol)
    )]
    RankDeficientInput {
        /// Numerical rank of B.
        rank: usize,
        /// Number of columns of B.
        m: usize,
        /// Smallest singular value of B.
        sigma_min: f64,
        /// Rank tolerance used.
        tol: f64,
    },
    /// Assumption 1 fails: a mode fails the PBH test.
    #[error(
        "pair (A, B) is not controllable: mode λ = {} has PBH rank {rank} < {n} (σ_min = {}, tol = {}){}",
        cplx(*re, *im),
        sci(*sigma_min),
        sci(*tol),
        if *count > 1 { format!("; {count} modes fail in total") } else { String::new() }
    )]
    Uncontrollable {
        /// Real part of the (first) uncontrollable eigenvalue.
        re: f64,
        /// Imaginary part of the (first) uncontrollable eigenvalue.
        im: f64,
        /// Numerical rank of `[λI − A, B]`.
        rank: usize,
        /// Number of states.
        n: usize,
        /// Smallest singular value of `[λI − A, B]`.
        sigma_min: f64,
        /// Rank tolerance used.
        tol: f64,
        /// How many modes fail the test.
        count: usize,
    },
    /// The pair is not stabilizable: a mode with Re λ ≥ 0 fails the PBH test.
    #[error(
        "pair (A, B) is not stabilizable: mode λ = {} (Re λ ≥ 0) has PBH rank {rank} < {n} (σ_min = {}, tol = {})",
        cplx(*re, *im),
        sci(*sigma_min),
        sci(*tol)
    )]
    NotStabilizable {
        /// Real part of the offending eigenvalue.
        re: f64,
        /// Imaginary part of the offending eigenvalue.
        im: f64,
        /// Numerical rank of `[λI − A, B]`.
        rank: usize,
        /// Number of states.
        n: usize,
        /// Smallest singular value of `[λI − A, B]`.
        sigma_min: f64,
        /// Rank tolerance used.
        tol: f64,
    },
    /// A matrix that must be Hurwitz has an eigenvalue with Re λ ≥ −margin.
    #[error(
        "{what} is not Hurwitz: eigenvalue λ = {} has Re λ = {} ≥ −{}",
        cplx(*re, *im),
        sci(*re),
        sci(*margin)
    )]
    NotHurwitz {
        /// Which matrix.
        what: &'static str,
        /// Real part of the rightmost eigenvalue.
        re: f64,
        /// Imaginary part of the rightmost eigenvalue.
        im: f64,
        /// The stability margin demanded (numerical zero).
        margin: f64,
    },
    /// A matrix that must be symmetric is not.
    #[error(
        "{what} is not symmetric: ‖X − Xᵀ‖_F / ‖X‖_F = {} > {}",
        sci(*asymmetry),
        sci(*tol)
    )]
    NotSymmetric {
        /// Which argument.
        what: &'static str,
        /// Relative asymmetry.
        asymmetry: f64,
        /// Allowed relative asymmetry.
        tol: f64,
    },
    /// A matrix that must be symmetric positive definite is not.
    #[error("{what} is not positive definite: smallest eigenvalue {}", sci(*min_eigenvalue))]
    NotPositiveDefinite {
        /// Which argument.
        what: &'static str,
        /// Its smallest eigenvalue.
        min_eigenvalue: f64,
    },
    /// A matrix is singular to working precision.
    #[error("{what} is singular to working precision (σ_min / σ_max = {})", sci(*rcond))]
    Singular {
        /// Which matrix.
        what: &'static str,
        /// Reciprocal 2-norm condition number.
        rcond: f64,
    },
    /// The Hamiltonian matrix of a Riccati equation has eigenvalues on (or numerically on)
    /// the imaginary axis, so no stabilizing solution exists.
    #[error(
        "no stabilizing solution: the Hamiltonian has eigenvalue λ = {} with |Re λ| = {} ≤ {} (on the imaginary axis)",
        cplx(*re, *im),
        sci(re.abs()),
        sci(*tol)
    )]
    HamiltonianImaginaryAxis {
        /// Real part of the eigenvalue closest to the axis.
        re: f64,
        /// Imaginary part of that eigenvalue.
        im: f64,
        /// Threshold used for "on the axis".
        tol: f64,
    },
    /// A computed Riccati solution does not stabilize the closed loop.
    #[error(
        "no stabilizing solution: closed loop A − BK has eigenvalue λ = {} with Re λ = {} ≥ 0",
        cplx(*re, *im),
        sci(*re)
    )]
    NotStabilizing {
        /// Real part of the rightmost closed-loop eigenvalue.
        re: f64,
        /// Imaginary part of that eigenvalue.
        im: f64,
    },
    /// An iteration did not converge.
    #[error(
        "{method} did not converge in {iterations} iterations (last relative change {})",
        sci(*last_change)
    )]
    NoConvergence {
        /// Which iteration.
        method: &'static str,
        /// Iterations performed.
        iterations: usize,
        /// Relative change in the last iteration.
        last_change: f64,
    },
    /// The bounded Schur iteration of [`crate::eigenvalues_bounded`] did not converge.
    #[error(
        "the eigenvalues of a {n}×{n} matrix did not converge in {sweeps} QR sweeps (the matrix \
         is numerically too close to a degenerate case, e.g. a multiple of I plus rounding)"
    )]
    EigenvaluesNoConvergence {
        /// Size of the matrix.
        n: usize,
        /// The sweep limit ([`crate::EIGEN_MAX_SWEEPS`]).
        sweeps: usize,
    },
    /// A faer decomposition reported failure.
    #[error("the {what} decomposition failed to converge")]
    Decomposition {
        /// Which decomposition.
        what: &'static str,
    },
}
