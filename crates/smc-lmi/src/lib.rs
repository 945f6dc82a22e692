//! # smc-lmi
//!
//! A small linear-matrix-inequality (LMI) toolkit for control design, `f64`, std:
//!
//! * [`LmiProblem`]: a feasibility builder over symmetric and full matrix variables. Each
//!   constraint is `Σ_i L_i V_(j_i) R_i + Σ_i L_i V_(j_i)ᵀ R_i + C ≺ 0` (or `≻ 0`) with the usual
//!   shorthands `A X`, `X Aᵀ`, `B Y`, `Yᵀ Bᵀ`, `c·X` and a constant; every constraint is checked
//!   to be a symmetric affine map when it is added, and [`LmiProblem::check`] reports each
//!   constraint's eigenvalue margin at a candidate point.
//! * [`DecayRateLmi`]: the state-feedback decay-rate LMI used by TSMC-LMI (Mobayen, Majd,
//!   Sojoodi 2012, the paper's ref. \[22\]):
//!
//!   find `X ≻ 0`, `Y` with `A X + X Aᵀ + B Y + Yᵀ Bᵀ + 2a X ≺ 0`, then `F = Y X⁻¹`, `P = X⁻¹`,
//!
//!   so that `u = F x` gives `V = xᵀ P x` the rate `V̇ ≤ −2a V`.
//!   It is solved two ways:
//!   1. [`DecayRateLmi::solve_riccati`] (default build, pure Rust): any stabilising solution of
//!      the Riccati equation of the *shifted* pair `(A + aI, B)` is a strictly feasible point
//!      (derivation in the method docs); infeasibility is certified by a PBH test of that pair,
//!      which is exactly the LMI's feasibility condition.
//!   2. `DecayRateLmi::solve_sdp` (Cargo feature `sdp`): the LMI handed as a semidefinite
//!      feasibility problem to the Clarabel interior-point solver (BLAS/LAPACK from the system
//!      OpenBLAS: `apt-get install libopenblas-dev gfortran`).
//!
//! Both return a [`StateFeedbackDesign`] whose [`DecayMargins`] come from one independent
//! eigenvalue check ([`DecayRateLmi::verify`]), whichever path produced the point.
//!
//! The Riccati equation of the default path is solved by [`smc_linalg::care`] (Hamiltonian
//! sign function with Newton–Kleinman refinement, faer inside). This crate's own
//! matrix-sign-function solver [`care_sign`] (nalgebra only, no refinement) stays available as
//! an independent cross-check: pick it with [`RiccatiBackend::MatrixSign`] in
//! [`DecayRateLmi::solve_riccati_with`]; the test `tests/riccati_paths.rs` checks that both give
//! the same `P` and the same LMI margins.
#![forbid(unsafe_code)]

mod builder;
mod decay;
mod riccati;
#[cfg(feature = "sdp")]
mod sdp;

pub use builder::{
    ConstraintBuilder, ConstraintMargin, LmiCheck, LmiPoint, LmiProblem, Sense, VarId, VarKind,
};
pub use decay::{DecayMargins, DecayRateLmi, RiccatiBackend, StateFeedbackDesign};
pub use riccati::{care_sign, pbh_uncontrollable_mode, CareSolution, UncontrollableMode};

/// The bounded general eigenvalue routine, owned by `smc-linalg` and re-exported here for
/// existing callers: every non-symmetric eigenvalue computation of this crate goes through it.
pub use smc_linalg::{eigenvalues_bounded, EIGEN_MAX_SWEEPS};

/// Largest real part of the eigenvalues, NaN when it cannot be computed (the bounded iteration
/// does not converge), so that a margin check `abscissa < 0` fails.
pub(crate) fn spectral_abscissa(m: &nalgebra::DMatrix<f64>) -> f64 {
    smc_linalg::spectral_abscissa(m).unwrap_or(f64::NAN)
}
#[cfg(feature = "sdp")]
pub use sdp::{SdpOptions, SdpOutcome};

use nalgebra::DMatrix;

/// Errors of LMI construction and solution. Messages carry the offending numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LmiError {
    /// A matrix had the wrong shape.
    #[error(
        "dimension mismatch in {what}: expected {expected_rows}×{expected_cols}, got {rows}×{cols}"
    )]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected number of rows.
        expected_rows: usize,
        /// Expected number of columns.
        expected_cols: usize,
        /// Actual number of rows.
        rows: usize,
        /// Actual number of columns.
        cols: usize,
    },
    /// A matrix or scalar argument had a NaN or infinite entry.
    #[error("non-finite value {what}[({row}, {col})] = {value}")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// Row of the first offending entry (0-based; 0 for a scalar).
        row: usize,
        /// Column of the first offending entry (0-based; 0 for a scalar).
        col: usize,
        /// The offending value (NaN or ±∞).
        value: f64,
    },
    /// A scalar parameter is outside its admissible range.
    #[error("invalid parameter {name} = {value}: {requirement}")]
    InvalidParameter {
        /// Parameter name, for the message.
        name: &'static str,
        /// The parameter, structured: `"a"` (decay rate), `"q"`, `"r"` (Riccati weights),
        /// `"margin"`, `"x_cap"` (SDP options).
        param: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A constraint's affine map is not symmetric (its value would not be a symmetric matrix).
    #[error("constraint {index} is not symmetric: ‖F − Fᵀ‖ = {asymmetry:.3e} in term {term}")]
    NotSymmetric {
        /// Constraint index.
        index: usize,
        /// The basis direction (scalar variable) or `usize::MAX` for the constant term.
        term: usize,
        /// Size of the antisymmetric part.
        asymmetry: f64,
    },
    /// A variable id that does not belong to this problem.
    #[error("unknown variable id {id} (problem has {count} variables)")]
    UnknownVariable {
        /// The id.
        id: usize,
        /// Number of declared variables.
        count: usize,
    },
    /// The LMI is infeasible: the shifted pair `(A + aI, B)` has an uncontrollable mode with
    /// `Re λ ≥ 0` (PBH test). No `X ≻ 0, Y` exists.
    #[error("LMI infeasible: (A + aI, B) has an uncontrollable mode λ = {re:.6} + {im:.6}i (Re λ ≥ 0), PBH σ_min = {sigma_min:.3e}")]
    NotStabilizable {
        /// Real part of the mode of `A + aI`.
        re: f64,
        /// Imaginary part.
        im: f64,
        /// Smallest singular value of `[λI − (A + aI), B]` (relative to `‖[A B]‖`).
        sigma_min: f64,
    },
    /// The SDP solver reported the problem (primal) infeasible.
    #[error("LMI infeasible according to the SDP solver (status {status})")]
    SdpInfeasible {
        /// The solver's status string.
        status: String,
    },
    /// The SDP solver stopped without a usable answer.
    #[error("SDP solver failed: status {status}")]
    SdpFailed {
        /// The solver's status string.
        status: String,
    },
    /// The Riccati iteration did not produce a stabilising solution although the pair passed
    /// the PBH test (numerically hard case).
    #[error("Riccati solution failed: {reason} (residual {residual:.3e}, closed-loop abscissa {abscissa:.3e})")]
    RiccatiFailed {
        /// What went wrong.
        reason: &'static str,
        /// Relative residual of the Riccati equation.
        residual: f64,
        /// Largest real part of the closed-loop eigenvalues (must be negative).
        abscissa: f64,
    },
    /// The Riccati solver of `smc-linalg` (the default path of
    /// [`DecayRateLmi::solve_riccati`]) failed; its message carries the numbers.
    #[error("Riccati solution (smc-linalg) failed: {0}")]
    Linalg(#[from] smc_linalg::LinalgError),
    /// A point returned by a solver does not satisfy the LMI (numerical failure).
    #[error("solver point does not satisfy the LMI: λ_max(LMI) = {lmi_max_eig:.3e}, λ_min(X) = {x_min_eig:.3e}")]
    PointNotFeasible {
        /// Largest eigenvalue of the LMI matrix (must be < 0).
        lmi_max_eig: f64,
        /// Smallest eigenvalue of X (must be > 0).
        x_min_eig: f64,
    },
}

impl LmiError {
    /// The parameter an error is about: the structured `param` of
    /// [`LmiError::InvalidParameter`], or `"q"`/`"r"` when the Riccati solver found the weight
    /// Q or R not positive definite.
    pub fn param(&self) -> Option<&'static str> {
        match self {
            LmiError::InvalidParameter { param, .. } => Some(param),
            LmiError::Linalg(smc_linalg::LinalgError::NotPositiveDefinite { what, .. }) => {
                match *what {
                    "Q" => Some("q"),
                    "R" => Some("r"),
                    _ => None,
                }
            }
            _ => None,
        }
    }

    /// `true` for the two verdicts "this LMI has no solution" (PBH certificate or SDP status),
    /// as opposed to argument errors and numerical failures.
    pub fn is_infeasible(&self) -> bool {
        matches!(
            self,
            LmiError::NotStabilizable { .. }
                | LmiError::SdpInfeasible { .. }
                | LmiError::Linalg(smc_linalg::LinalgError::NotStabilizable { .. })
        )
    }
}

pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), LmiError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(LmiError::DimensionMismatch {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    check_finite(what, m)
}

pub(crate) fn check_finite(what: &'static str, m: &DMatrix<f64>) -> Result<(), LmiError> {
    // Column-major order: the first bad entry of the first bad column.
    match m.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(LmiError::NonFinite {
            what,
            row: k % m.nrows(),
            col: k / m.nrows(),
            value: m[k],
        }),
    }
}

/// Largest eigenvalue of the symmetric part of `m` (m must be square).
pub(crate) fn sym_max_eig(m: &DMatrix<f64>) -> f64 {
    let s = (m + m.transpose()) * 0.5;
    s.symmetric_eigenvalues().max()
}

/// Smallest eigenvalue of the symmetric part of `m`.
pub(crate) fn sym_min_eig(m: &DMatrix<f64>) -> f64 {
    let s = (m + m.transpose()) * 0.5;
    s.symmetric_eigenvalues().min()
}
