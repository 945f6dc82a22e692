//! # smc-compare
//!
//! The two comparison methods that the paper overlays in Figures 3–6 and 10–16, as
//! **RECONSTRUCTIONS**. The paper (Section IV) names them but gives neither their equations nor
//! their gains; the structures below follow the cited originals' published structure as far as
//! it is known here (see `docs/notes/smc-compare.md` for what is reconstructed and why):
//!
//! * [`TsmcLmi`] — "TSMC-LMI", ref. \[22\]: S. Mobayen, V. J. Majd, M. Sojoodi, *An LMI-based
//!   composite nonlinear feedback terminal sliding-mode controller design for disturbed MIMO
//!   systems*, Math. Comput. Simul. 85 (2012) 1–10. Linear gain from a decay-rate LMI
//!   ([`smc_lmi::DecayRateLmi`]), a composite-nonlinear-feedback (CNF) term, an integral-type
//!   sliding variable with `s(0) = 0` and a finite-time reaching law that needs the disturbance
//!   bound `d̄`.
//! * [`SmcNdo`] — "SMC-NDO", ref. \[28\]: M. Chen, R. Mei, B. Jiang, *Sliding mode control for a
//!   class of uncertain MIMO nonlinear systems with application to near-space vehicles*, Math.
//!   Probl. Eng. 2013, 180589. A nonlinear disturbance observer of W.-H. Chen's structure (IEEE
//!   TMech 9(4), 2004) for the lumped matched disturbance, a linear surface `s = Q z`,
//!   equivalent control with `d̂` compensation and a switching term. The original also has an
//!   RBF network for the continuous uncertainty and a backlash-like hysteresis model; both are
//!   left out (the paper's plants have neither a hysteresis nor a separate "continuous
//!   uncertainty" channel — the observer estimates the whole lumped `d`).
//!
//! Both implement [`smc_core::Controller<f64>`] on top of an [`smc_core::NominalModel<f64>`] in
//! the regular form of the paper's eq. (5): `ż = a(t, z) + B* (u + d)`, `a = A* z + B* f`.
//! Controller memory lives in the caller's `w` (the integral part of the TSMC surface, the
//! observer state `p` of the NDO); `compute` never mutates it and allocates nothing.
#![forbid(unsafe_code)]

mod ndo;
mod tsmc;

pub use ndo::{SmcNdo, SmcNdoParams};
pub use tsmc::{TsmcLmi, TsmcLmiParams};

use nalgebra::DMatrix;
use smc_core::NominalModel;

/// The switching function of a reaching law; one definition for the workspace, in `smc-core`
/// (what used to be `Switching::BoundaryLayer(phi)` is `Switching::Saturation { phi }`).
pub use smc_core::Switching;

/// [`Switching::validate`] as a [`CompareError::InvalidParameter`].
pub(crate) fn validate_switching(s: &Switching) -> Result<(), CompareError> {
    s.validate().map_err(|e| CompareError::InvalidParameter {
        name: "boundary-layer width φ",
        param: e.param,
        value: e.value,
        requirement: e.requirement,
    })
}

/// The matrix a [`CompareError::BadMatrix`] is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum MatrixKey {
    /// `B*` of the nominal model.
    BStar,
    /// `BᵀB` (inverted for `B⁺` and the scalar observer gain).
    Btb,
    /// `Q B*` of the NDO surface.
    QB,
    /// `G B*` of the TSMC surface.
    GB,
    /// `−L B*`, the observer error dynamics.
    LB,
}

impl MatrixKey {
    /// A stable ASCII key: `"b_star"`, `"btb"`, `"q_b"`, `"g_b"`, `"l_b"`.
    pub fn as_str(self) -> &'static str {
        match self {
            MatrixKey::BStar => "b_star",
            MatrixKey::Btb => "btb",
            MatrixKey::QB => "q_b",
            MatrixKey::GB => "g_b",
            MatrixKey::LB => "l_b",
        }
    }
}

/// Errors of controller construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// A matrix had the wrong shape.
    #[error(
        "dimension mismatch in {what}: expected {expected_rows}×{expected_cols}, got {rows}×{cols}"
    )]
    DimensionMismatch {
        /// Which argument.
        what: &'static str,
        /// Expected rows.
        expected_rows: usize,
        /// Expected columns.
        expected_cols: usize,
        /// Actual rows.
        rows: usize,
        /// Actual columns.
        cols: usize,
    },
    /// A NaN or infinite entry.
    #[error("non-finite value {value} in {what} at (row {row}, column {col})")]
    NonFinite {
        /// Which argument.
        what: &'static str,
        /// 0-based row of the entry (the index for vectors).
        row: usize,
        /// 0-based column of the entry (0 for vectors).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A scalar parameter out of range.
    #[error("invalid parameter {name} = {value}: {requirement}")]
    InvalidParameter {
        /// Human-readable parameter name for the message (`"power γ_t"`).
        name: &'static str,
        /// The parameter's field name in the parameter struct (`"power"`, `"phi"`,
        /// `"observer_rate"`, `"sample_period"`, …), for mapping the error to an input key.
        param: &'static str,
        /// Its value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// A matrix that must be invertible (or have a stable spectrum) is not.
    #[error("{what}: {detail} (value {value:.3e})")]
    BadMatrix {
        /// Which matrix, for the message.
        what: &'static str,
        /// Which matrix, structured.
        which: MatrixKey,
        /// What is wrong.
        detail: &'static str,
        /// The offending number (smallest singular value, eigenvalue real part, …).
        value: f64,
    },
    /// The LMI design failed.
    #[error("LMI design failed: {0}")]
    Lmi(#[from] smc_lmi::LmiError),
    /// The nominal model's input matrix depends on `(t, z)`
    /// ([`NominalModel::constant_input`] is `false`), but the method is designed for a constant
    /// `B*` (its LMI/observer gains and `(QB)⁻¹` are computed once from one `B*`).
    #[error(
        "{method} needs a constant input matrix B*, but the nominal model's B*(t, z) is \
         state-dependent; use the equivalent-control laws of smc-control, which handle a \
         state-dependent B2(t, z)"
    )]
    StateDependentInput {
        /// The method refusing the model (`"TSMC-LMI"`, `"SMC-NDO"`).
        method: &'static str,
    },
}

impl CompareError {
    /// The field name of the offending scalar parameter (`"power"`, `"phi"`, …); `None` for
    /// errors about matrices, shapes or the LMI.
    pub fn param(&self) -> Option<&'static str> {
        match self {
            CompareError::InvalidParameter { param, .. } => Some(param),
            _ => None,
        }
    }
}

pub(crate) fn check_shape(
    what: &'static str,
    m: &DMatrix<f64>,
    rows: usize,
    cols: usize,
) -> Result<(), CompareError> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(CompareError::DimensionMismatch {
            what,
            expected_rows: rows,
            expected_cols: cols,
            rows: m.nrows(),
            cols: m.ncols(),
        });
    }
    check_finite(what, m.as_slice(), rows)
}

/// Checks a column-major slice with `rows` rows is finite.
pub(crate) fn check_finite(
    what: &'static str,
    data: &[f64],
    rows: usize,
) -> Result<(), CompareError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) => Err(CompareError::NonFinite {
            what,
            row: k % rows.max(1),
            col: k / rows.max(1),
            value: data[k],
        }),
    }
}

/// Checks a scalar parameter: finite and `ok`; `name` is for the message, `param` the field
/// name.
pub(crate) fn check_scalar(
    name: &'static str,
    param: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), CompareError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(CompareError::InvalidParameter {
            name,
            param,
            value,
            requirement,
        })
    }
}

/// Reads `B*` (n×m) from the model and checks it is constant
/// ([`CompareError::StateDependentInput`] for `method` otherwise), finite and of full column
/// rank.
pub(crate) fn input_matrix<M: NominalModel<f64>>(
    model: &M,
    method: &'static str,
) -> Result<DMatrix<f64>, CompareError> {
    if !model.constant_input() {
        return Err(CompareError::StateDependentInput { method });
    }
    let n = model.state_dim();
    let m = model.input_dim();
    if n == 0 || m == 0 || m > n {
        return Err(CompareError::DimensionMismatch {
            what: "nominal model (needs 1 ≤ m ≤ n)",
            expected_rows: n.max(1),
            expected_cols: m.max(1),
            rows: n,
            cols: m,
        });
    }
    let mut buf = vec![0.0; n * m];
    model.input_matrix(&mut buf);
    let b = DMatrix::from_column_slice(n, m, &buf);
    check_shape("B* (from the nominal model)", &b, n, m)?;
    let smin = b.singular_values().min();
    if smin <= 1e-12 * b.norm().max(1.0) {
        return Err(CompareError::BadMatrix {
            what: "B*",
            which: MatrixKey::BStar,
            detail: "not of full column rank",
            value: smin,
        });
    }
    Ok(b)
}

/// Inverse of a square matrix, or [`CompareError::BadMatrix`].
pub(crate) fn inverse(
    what: &'static str,
    which: MatrixKey,
    m: &DMatrix<f64>,
) -> Result<DMatrix<f64>, CompareError> {
    let smin = m.singular_values().min();
    let smax = m.singular_values().max();
    let invertible = smin > 1e-12 * smax.max(1e-300);
    if !invertible {
        return Err(CompareError::BadMatrix {
            what,
            which,
            detail: "singular (must be invertible)",
            value: smin,
        });
    }
    m.clone().try_inverse().ok_or(CompareError::BadMatrix {
        what,
        which,
        detail: "singular (must be invertible)",
        value: smin,
    })
}

/// `out = M x` for a column-major matrix, without allocating.
#[inline]
pub(crate) fn matvec(m: &DMatrix<f64>, x: &[f64], out: &mut [f64]) {
    let (r, c) = m.shape();
    let data = m.as_slice();
    for o in out.iter_mut().take(r) {
        *o = 0.0;
    }
    for j in 0..c {
        let xj = x[j];
        if xj != 0.0 {
            let col = &data[j * r..(j + 1) * r];
            for i in 0..r {
                out[i] += col[i] * xj;
            }
        }
    }
}

/// The paper's Duffing–Holmes pair in regular form (Section IV-A): `A* = [0 1; 1 −0.073]`,
/// `B* = [0; 1]` (with `c1 = −1`, `c2 = 0.073`).
pub fn paper_duffing_pair() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, -0.073]),
        DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
    )
}

/// The paper's Lorenz pair (Section IV-B, eq. 42 with a = 8, b = 60, c = 10/3).
pub fn paper_lorenz_pair() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        DMatrix::from_row_slice(
            3,
            3,
            &[-8.0, 8.0, 0.0, 60.0, -1.0, 0.0, 0.0, 0.0, -10.0 / 3.0],
        ),
        DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]),
    )
}

/// The common rate target of the reconstructions' documented gains: the `‖x‖` decay rate
/// `a = ln(100) / (T/2)` that brings a state to 1 % within half of the paper's figure window
/// `T` (Duffing: T = 7 s, Fig. 3–6; Lorenz: T = 3 s, Fig. 10–16).
pub fn rate_target(window: f64) -> f64 {
    100f64.ln() / (0.5 * window)
}
