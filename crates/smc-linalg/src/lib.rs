//! # smc-linalg
//!
//! Design-time linear algebra for sliding-mode control, `f64` only. [faer](https://docs.rs/faer)
//! does the decompositions inside; nalgebra matrices are the API boundary: every function
//! accepts any `nalgebra::Matrix<f64, R, C, S>` (fixed-size `Matrix3`, `DMatrix`, views) and
//! returns `DMatrix<f64>`.
//!
//! * The paper's assumptions on (A, B), Section II: [`controllability`] (Assumption 1, a PBH
//!   test per eigenvalue that names the failing mode), [`input_rank`] (Assumption 2),
//!   [`matching`] (Assumption 3, eq. 2–3).
//! * [`RegularForm`]: the transform z = T x of eq. (4)–(8).
//! * Matrix equations: [`lyapunov`] (A X + X Aᵀ + Q = 0), [`lyapunov_observability`]
//!   (Aᵀ X + X A + Q = 0), [`care`] and [`lqr`] (stabilizing Riccati solution, K = R⁻¹BᵀX).
//! * Design helpers: [`norm2`], [`cond2`], [`symmetric_eigenvalue_bounds`],
//!   [`symmetric_part_eigenvalue_bounds`], [`pseudo_inverse`], [`numerical_rank`].
//! * General eigenvalues that cannot hang: [`eigenvalues_bounded`] (Schur iteration with the
//!   sweep limit [`EIGEN_MAX_SWEEPS`]) and [`spectral_abscissa`] (max Re λ, with a typed error
//!   for non-convergence).
//! * [`examples`]: the paper's Duffing–Holmes and Lorenz pairs.
//!
//! Not for hot loops: everything here allocates; run it once at design time.
//!
//! ```
//! use smc_linalg::{examples::lorenz_pair, controllability, RegularForm, Tolerance};
//! let (a, b) = lorenz_pair();
//! assert!(controllability(&a, &b, Tolerance::Auto)?.is_controllable());
//! let rf = RegularForm::new(&a, &b)?;
//! assert_eq!(rf.a_star(), &a); // already in regular form: T = I
//! assert_eq!(rf.a11()[(0, 0)], -8.0);
//! # Ok::<(), smc_linalg::LinalgError>(())
//! ```
#![forbid(unsafe_code)]

mod assumptions;
mod dense;
mod eigen;
mod equations;
mod error;
pub mod examples;
mod fmt;
mod regular;
mod util;

pub use assumptions::{
    check_controllable, controllability, input_rank, matching, matching_direction,
    ControllabilityReport, DirectionReport, InputRankReport, MatchingReport, ModeReport,
    PairScaling, Uncertainty, MATCHING_DEFAULT_RELATIVE_TOL, PBH_DEFAULT_RELATIVE_TOL,
};
pub use dense::{
    cond2, norm2, numerical_rank, pseudo_inverse, symmetric_eigenvalue_bounds,
    symmetric_part_eigenvalue_bounds, EigenBounds, PseudoInverse, RankReport, Tolerance,
};
pub use eigen::{eigenvalues_bounded, spectral_abscissa, EIGEN_MAX_SWEEPS};
pub use equations::{
    care, lqr, lyapunov, lyapunov_observability, CareSolution, LqrSolution, LyapunovSolution,
    CARE_REFINEMENT_STEPS, LYAPUNOV_REFINEMENT_STEPS, MAX_SIGN_ITERATIONS, SYMMETRY_TOL,
};
pub use error::LinalgError;
pub use regular::{RegularForm, REGULAR_FORM_CONDITION_LIMIT};

/// Re-export so callers can name the matrix types of the API without a direct dependency.
pub use nalgebra;
