//! Errors of controller construction and parameter validation.

/// Everything that can go wrong when a control law is built or validated.
///
/// Every variant carries the numbers that explain it: which parameter, which value, which
/// dimension. Evaluation never fails: all checks happen once, at construction.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A scalar parameter is out of its admissible range (or not finite).
    #[error("parameter `{name}` = {value} is invalid: it must be {requirement}")]
    InvalidParameter {
        /// The parameter's name as in the docs (`k1`, `delta`, `kappa_max`, …).
        name: &'static str,
        /// The offending value (as `f64`).
        value: f64,
        /// The condition it violates, in words (`"finite and > 0"`).
        requirement: &'static str,
    },
    /// Two parts disagree about a dimension.
    #[error("dimension mismatch: {what} is {found}, expected {expected}")]
    DimensionMismatch {
        /// What was measured (`"surface state_dim"`, `"law dim"`, …).
        what: &'static str,
        /// The dimension the controller expects.
        expected: usize,
        /// The dimension found.
        found: usize,
    },
    /// A matrix handed over at construction contains a NaN or an infinity.
    #[error("{what} has the non-finite entry {value} at (row {row}, column {col})")]
    NonFinite {
        /// Which matrix (`"B*"`, `"Q"`).
        what: &'static str,
        /// 0-based row.
        row: usize,
        /// 0-based column.
        col: usize,
        /// The entry.
        value: f64,
    },
    /// `B*` is not of the regular form `[0; B2]` of eq. (7): an unactuated (z1) row is non-zero,
    /// so `(∂s/∂z) B* = Q B*` (which eq. (26) relies on) fails for a nonlinear surface.
    #[error(
        "B* is not of the regular form [0; B2] (eq. 7): entry ({row}, {col}) of an unactuated z1 row \
         is {value:e}, above the tolerance {tolerance:e} (= relative tolerance x max|B*| = {scale:e})"
    )]
    NotRegularForm {
        /// 0-based row (< n − m).
        row: usize,
        /// 0-based column.
        col: usize,
        /// The entry.
        value: f64,
        /// The absolute tolerance applied.
        tolerance: f64,
        /// The largest absolute entry of `B*`.
        scale: f64,
    },
    /// The reaching law does not offer a requested feature (e.g. the implicit discretisation).
    #[error("reaching law `{law}` does not support {what}")]
    Unsupported {
        /// The law's [`crate::ReachingLaw::name`].
        law: &'static str,
        /// What was asked for.
        what: &'static str,
    },
    /// `Q B*` is singular or too ill-conditioned to be inverted in eq. (26).
    #[error(
        "Q B* is singular or ill-conditioned: 2-norm condition number {condition:e} (singular values \
         {sigma_max:e} .. {sigma_min:e}) exceeds the threshold {threshold:e}"
    )]
    IllConditioned {
        /// `σ_max / σ_min` (infinite when `σ_min = 0`).
        condition: f64,
        /// The admissible maximum.
        threshold: f64,
        /// Largest singular value (= ‖QB*‖₂).
        sigma_max: f64,
        /// Smallest singular value.
        sigma_min: f64,
    },
}

impl ControlError {
    /// The reaching law has no implicit discretisation
    /// ([`crate::ReachingLaw::supports_implicit`]) but one was asked for.
    pub fn implicit_unsupported(law: &'static str) -> Self {
        ControlError::Unsupported {
            law,
            what: "discretisation = implicit",
        }
    }

    /// The name of the offending scalar parameter (the field name of the parameter struct, e.g.
    /// `"k1"`, `"kappa_hat0"`, `"phi"`, `"u_max"`), so a caller can map the error to its own input
    /// key; `None` for errors about dimensions or matrices.
    pub fn param(&self) -> Option<&'static str> {
        match self {
            ControlError::InvalidParameter { name, .. } => Some(name),
            _ => None,
        }
    }
}

impl From<smc_core::InvalidSwitching> for ControlError {
    fn from(e: smc_core::InvalidSwitching) -> Self {
        ControlError::InvalidParameter {
            name: e.param,
            value: e.value,
            requirement: e.requirement,
        }
    }
}

/// Checks `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, ControlError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ControlError::InvalidParameter {
            name,
            value,
            requirement: "finite and > 0",
        })
    }
}

/// Checks `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, ControlError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(ControlError::InvalidParameter {
            name,
            value,
            requirement: "finite and >= 0",
        })
    }
}

/// Converts a validated `f64` into `T`, failing if it overflows (e.g. 1e300 into `f32`).
pub(crate) fn to_real<T: smc_core::Real>(
    name: &'static str,
    value: f64,
) -> Result<T, ControlError> {
    let v = T::lit(value);
    if value.is_finite() && !v.is_finite() {
        return Err(ControlError::InvalidParameter {
            name,
            value,
            requirement: "representable in the scalar type (it overflows)",
        });
    }
    Ok(v)
}

/// Checks `m ≥ 1`.
pub(crate) fn check_dim(m: usize) -> Result<(), ControlError> {
    if m == 0 {
        Err(ControlError::DimensionMismatch {
            what: "input dimension m",
            expected: 1,
            found: 0,
        })
    } else {
        Ok(())
    }
}
