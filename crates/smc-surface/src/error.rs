//! The error type of the crate: every variant names the offending parameter and carries the
//! numbers (value, shape, rank) that made it invalid.

use thiserror::Error;

/// Why a surface, an analysis or a design could not be built.
///
/// Values are reported as `f64` whatever the scalar type of the surface (exact for `f32`).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// The exponent α of eq. (9) is not in the open interval (0, 1).
    #[error("alpha = {value} must lie in the open interval (0, 1) (eq. 9)")]
    AlphaOutOfRange {
        /// The rejected α.
        value: f64,
    },
    /// A matrix parameter has the wrong shape.
    #[error(
        "parameter `{param}` has shape {rows}x{cols}, expected {expected_rows}x{expected_cols}"
    )]
    Shape {
        /// Parameter name (`"upsilon"`, `"lambda"`, `"a12"`, …).
        param: &'static str,
        /// Rows received.
        rows: usize,
        /// Columns received.
        cols: usize,
        /// Rows expected.
        expected_rows: usize,
        /// Columns expected.
        expected_cols: usize,
    },
    /// A vector argument has the wrong length.
    #[error("`{param}` has length {got}, expected {expected}")]
    Length {
        /// Argument name.
        param: &'static str,
        /// Length received.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// An initial state whose length is neither n (z(0)) nor n − m (z1(0)).
    #[error(
        "initial state has length {got}; expected n = {n} (z(0)) or n - m = {n_minus_m} (z1(0))"
    )]
    InitialStateLength {
        /// Length received.
        got: usize,
        /// n.
        n: usize,
        /// n − m.
        n_minus_m: usize,
    },
    /// A parameter contains NaN or ±∞.
    #[error("parameter `{param}` has the non-finite entry {value} at ({row}, {col})")]
    NonFinite {
        /// Parameter name.
        param: &'static str,
        /// Row of the entry (0-based; 0 for scalars and vectors' single column).
        row: usize,
        /// Column of the entry (0-based).
        col: usize,
        /// The entry.
        value: f64,
    },
    /// A scalar parameter that must be finite and strictly positive is not.
    #[error("parameter `{param}` = {value} must be finite and > 0")]
    NotPositive {
        /// Parameter name (`"epsilon"`, `"chi"`, `"eta"`, `"theta"`, …).
        param: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A scalar parameter that must be finite and non-negative is not.
    #[error("parameter `{param}` = {value} must be finite and >= 0")]
    Negative {
        /// Parameter name (`"z1_initial_norm"`, …).
        param: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The surface needs at least one unactuated coordinate: n − m ≥ 1.
    #[error("the nonlinear surface needs n - m >= 1, got n = {n}, m = {m}")]
    NoUnactuatedState {
        /// n.
        n: usize,
        /// m.
        m: usize,
    },
    /// The sizes implied by the parameters disagree with a fixed type-level dimension.
    #[error("type-level {what} is {type_level}, but the parameters imply {implied}")]
    TypeDimension {
        /// `"N (state dimension n)"` or `"M (surface dimension m)"`.
        what: &'static str,
        /// The `Const<_>` size of the type.
        type_level: usize,
        /// The size the parameters imply.
        implied: usize,
    },
    /// The Theorem 1 designer needs A12 (of size (n−m)×m) to have full row rank n − m.
    #[error(
        "A12 is {rows}x{cols} with numerical rank {rank} (tolerance {tol}); the designer needs full \
         row rank n - m = {rows} (which requires n - m <= m)"
    )]
    RankDeficient {
        /// Rows of A12 (n − m).
        rows: usize,
        /// Columns of A12 (m).
        cols: usize,
        /// Numerical rank found.
        rank: usize,
        /// Singular-value threshold used.
        tol: f64,
    },
    /// The finite-time bound (24) is defined only when η > 0 and χ + 2θ‖z1(0)‖ > 0.
    #[error(
        "the finite-time bound (24) needs eta > 0 and chi + 2 theta ||z1(0)|| > 0; got eta = {eta}, \
         chi + 2 theta ||z1(0)|| = {rate}"
    )]
    BoundUndefined {
        /// η of eq. (13).
        eta: f64,
        /// χ + 2θ‖z1(0)‖ of eq. (21).
        rate: f64,
    },
    /// A numerical routine (eigen/singular value decomposition) failed to converge.
    #[error("numerical routine `{routine}` failed: {reason}")]
    Numerical {
        /// Routine name.
        routine: &'static str,
        /// Reason reported.
        reason: &'static str,
    },
}

impl SurfaceError {
    /// The name of the parameter the error is about, so that a caller can map it to its own
    /// input key without reading the message: the `param` field where the variant has one
    /// (`"upsilon"`, `"lambda"`, `"gamma"`, `"epsilon"`, …), `"alpha"` for
    /// [`SurfaceError::AlphaOutOfRange`], `"initial_state"` for
    /// [`SurfaceError::InitialStateLength`], `"a12"` for [`SurfaceError::RankDeficient`];
    /// `None` for errors that are not about one parameter.
    pub fn param(&self) -> Option<&'static str> {
        match self {
            SurfaceError::Shape { param, .. }
            | SurfaceError::Length { param, .. }
            | SurfaceError::NonFinite { param, .. }
            | SurfaceError::NotPositive { param, .. }
            | SurfaceError::Negative { param, .. } => Some(param),
            SurfaceError::AlphaOutOfRange { .. } => Some("alpha"),
            SurfaceError::InitialStateLength { .. } => Some("initial_state"),
            SurfaceError::RankDeficient { .. } => Some("a12"),
            SurfaceError::NoUnactuatedState { .. }
            | SurfaceError::TypeDimension { .. }
            | SurfaceError::BoundUndefined { .. }
            | SurfaceError::Numerical { .. } => None,
        }
    }
}
