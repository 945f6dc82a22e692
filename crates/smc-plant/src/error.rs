//! The error type of model construction.

/// Errors of constructing or validating a model, disturbance or parameter set. Hot-path
/// evaluation never fails; it assumes the sizes validated here.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PlantError {
    /// Two sizes that must agree do not.
    #[error("dimension mismatch in {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// What was checked.
        what: &'static str,
        /// The required size.
        expected: usize,
        /// The size found.
        got: usize,
    },
    /// The numbers of states n and inputs m are inadmissible (need 1 ≤ m ≤ n).
    #[error("invalid dimensions: n = {n} states, m = {m} inputs (need 1 <= m <= n)")]
    InvalidDimensions {
        /// States.
        n: usize,
        /// Inputs.
        m: usize,
    },
    /// A matrix entry or parameter is NaN or infinite.
    #[error("non-finite value {value} in {what} at index {index}")]
    NonFinite {
        /// Which matrix or parameter set.
        what: &'static str,
        /// Column-major index of the entry (0 for scalars).
        index: usize,
        /// The value (as f64).
        value: f64,
    },
    /// B2 of eq. (7) is singular (Assumption 2, rank B = m, fails), so eq. (26) cannot be
    /// formed.
    #[error("input block B2 ({m}x{m}) is singular: |det B2| = {det:e}")]
    SingularInputMatrix {
        /// Its size.
        m: usize,
        /// |det B2| found.
        det: f64,
    },
    /// A given B* is not of the form [0; B2] of eq. (7): entry (row, col) of its first n − m
    /// rows is nonzero.
    #[error("B* is not in regular form [0; B2]: entry ({row}, {col}) = {value} of the first n - m rows is nonzero")]
    NotRegularForm {
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A parameter is out of its admissible range.
    #[error("invalid parameter {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was required.
        reason: &'static str,
    },
    /// The regular-form transform failed (feature `linalg`): the error of `smc-linalg`.
    #[cfg(feature = "linalg")]
    #[error("regular-form transform failed: {0}")]
    Transform(#[from] smc_linalg::LinalgError),
}

/// Checks that all values are finite.
pub(crate) fn check_finite<T: smc_core::Real>(
    what: &'static str,
    vals: &[T],
) -> Result<(), PlantError> {
    match vals.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(PlantError::NonFinite {
            what,
            index,
            value: vals[index].to_f64(),
        }),
        None => Ok(()),
    }
}

/// Checks that named f64 parameters are finite.
pub(crate) fn check_params(what: &'static str, vals: &[f64]) -> Result<(), PlantError> {
    check_finite(what, vals)
}
