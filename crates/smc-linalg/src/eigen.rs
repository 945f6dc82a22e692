//! Eigenvalues of general (non-symmetric) real matrices by a Schur iteration with a sweep
//! limit, and the spectral abscissa built on it.
//!
//! nalgebra's `complex_eigenvalues` runs the same QR iteration without a limit, and it can
//! loop forever: a matrix that is a multiple of the identity plus rounding (such as
//! `−ℓ (BᵀB)⁻¹BᵀB`, which an SMC-NDO observer design produces) never meets its convergence
//! test. Every eigenvalue computation of the workspace on a non-symmetric matrix goes through
//! [`eigenvalues_bounded`] instead, so that a hard input is reported, never a hang.

use nalgebra::{Complex, DMatrix, DVector};

use crate::LinalgError;

/// Sweep limit of [`eigenvalues_bounded`]: far above what a converging QR iteration needs on
/// the matrix sizes of control design, low enough to fail in well under a second.
pub const EIGEN_MAX_SWEEPS: usize = 10_000;

/// Eigenvalues of a real square matrix by a Schur iteration bounded by [`EIGEN_MAX_SWEEPS`];
/// `None` when it does not converge (callers turn that into an error or a NaN margin, never a
/// hang). See [`spectral_abscissa`] for a checked variant with a typed error.
///
/// A 0×0 matrix has no eigenvalues (an empty vector).
///
/// # Panics
///
/// If `m` is not square (as nalgebra's Schur decomposition).
pub fn eigenvalues_bounded(m: &DMatrix<f64>) -> Option<DVector<Complex<f64>>> {
    if m.is_empty() && m.is_square() {
        // nalgebra's Schur decomposition indexes out of bounds on 0×0.
        return Some(DVector::zeros(0));
    }
    m.clone()
        .try_schur(f64::EPSILON, EIGEN_MAX_SWEEPS)
        .map(|s| s.complex_eigenvalues())
}

/// The spectral abscissa `max_i Re λ_i(m)`: negative exactly when `m` is Hurwitz.
/// `−∞` for a 0×0 matrix.
///
/// # Errors
///
/// [`LinalgError::NotSquare`], [`LinalgError::NonFinite`] (naming the first bad entry), and
/// [`LinalgError::EigenvaluesNoConvergence`] when the bounded iteration of
/// [`eigenvalues_bounded`] does not converge.
pub fn spectral_abscissa(m: &DMatrix<f64>) -> Result<f64, LinalgError> {
    if m.nrows() != m.ncols() {
        return Err(LinalgError::NotSquare {
            what: "matrix",
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    if let Some(((row, col), &value)) = m
        .iter()
        .enumerate()
        .map(|(k, v)| ((k % m.nrows(), k / m.nrows()), v))
        .find(|(_, v)| !v.is_finite())
    {
        return Err(LinalgError::NonFinite {
            what: "matrix",
            row,
            col,
            value,
        });
    }
    let ev = eigenvalues_bounded(m).ok_or(LinalgError::EigenvaluesNoConvergence {
        n: m.nrows(),
        sweeps: EIGEN_MAX_SWEEPS,
    })?;
    Ok(ev.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max))
}
