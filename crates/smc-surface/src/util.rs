//! Validation helpers shared by the surfaces (construction time only) and the radial
//! decomposition of z1 used in the hot path.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, Matrix, OMatrix, RawStorage};
use smc_core::{FractionalPower, Real};

use crate::SurfaceError;

/// Resolves the type-level dimensions `(N, M)` for state size `n` and surface size `m`,
/// failing when a fixed (`Const`) dimension disagrees.
pub(crate) fn resolve_dims<N: Dim, M: Dim>(n: usize, m: usize) -> Result<(N, M), SurfaceError> {
    if let Some(t) = N::try_to_usize() {
        if t != n {
            return Err(SurfaceError::TypeDimension {
                what: "N (state dimension n)",
                type_level: t,
                implied: n,
            });
        }
    }
    if let Some(t) = M::try_to_usize() {
        if t != m {
            return Err(SurfaceError::TypeDimension {
                what: "M (surface dimension m)",
                type_level: t,
                implied: m,
            });
        }
    }
    Ok((N::from_usize(n), M::from_usize(m)))
}

/// Checks the shape `rows × cols` and the finiteness of every entry.
pub(crate) fn check_matrix<T: Real, R: Dim, C: Dim, S: RawStorage<T, R, C>>(
    param: &'static str,
    x: &Matrix<T, R, C, S>,
    rows: usize,
    cols: usize,
) -> Result<(), SurfaceError> {
    if x.nrows() != rows || x.ncols() != cols {
        return Err(SurfaceError::Shape {
            param,
            rows: x.nrows(),
            cols: x.ncols(),
            expected_rows: rows,
            expected_cols: cols,
        });
    }
    for j in 0..cols {
        for i in 0..rows {
            let v = x[(i, j)];
            if !v.is_finite() {
                return Err(SurfaceError::NonFinite {
                    param,
                    row: i,
                    col: j,
                    value: v.to_f64(),
                });
            }
        }
    }
    Ok(())
}

/// Checks that a scalar is finite (`NonFinite` otherwise).
pub(crate) fn check_scalar<T: Real>(param: &'static str, v: T) -> Result<(), SurfaceError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SurfaceError::NonFinite {
            param,
            row: 0,
            col: 0,
            value: v.to_f64(),
        })
    }
}

/// Checks `0 < α < 1` (eq. 9).
pub(crate) fn check_alpha<T: Real>(alpha: T) -> Result<(), SurfaceError> {
    if alpha.is_finite() && alpha > T::zero() && alpha < T::one() {
        Ok(())
    } else {
        Err(SurfaceError::AlphaOutOfRange {
            value: alpha.to_f64(),
        })
    }
}

/// Copies the `m × k` matrix `x` into the first `k` columns of a zero `m × n` matrix.
pub(crate) fn pad<T: Real, N: Dim, M: Dim, R: Dim, C: Dim, S: RawStorage<T, R, C>>(
    x: &Matrix<T, R, C, S>,
    n: N,
    m: M,
) -> OMatrix<T, M, N>
where
    DefaultAllocator: Allocator<M, N>,
{
    let mut out = OMatrix::<T, M, N>::zeros_generic(m, n);
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            out[(i, j)] = x[(i, j)];
        }
    }
    out
}

/// Checks a vector slice for finiteness.
pub(crate) fn check_slice<T: Real>(param: &'static str, v: &[T]) -> Result<(), SurfaceError> {
    for (i, &x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(SurfaceError::NonFinite {
                param,
                row: i,
                col: 0,
                value: x.to_f64(),
            });
        }
    }
    Ok(())
}

/// `z1 = scale · rho · ẑ` with `scale = max |z1_i|` and `rho = ‖z1/scale‖ ∈ [1, √k]`, or, on
/// the fast path of [`Radial::of`] (no overflow or underflow possible), `scale = ‖z1‖`, `rho = 1`
/// and the reciprocal `1/‖z1‖` kept, so that `ẑ_i` is a multiplication.
///
/// Splitting the norm this way means neither the unit vector `ẑ_i = (z1_i/scale)/rho` nor
/// `‖z1‖^α = scale^α rho^α` can overflow or underflow for finite (also subnormal) entries.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Radial<T> {
    pub scale: T,
    pub rho: T,
    /// `1/‖z1‖`, on the fast path only (then finite and normal).
    inv: Option<T>,
}

impl<T: Real> Radial<T> {
    /// `None` when `z1 = 0` (or empty).
    ///
    /// Fast path (profiled: it removes a `sqrt` and the divisions from the critical path of a
    /// controller step): when `‖z1‖` lies well inside the normal range — `|z1_0|` itself for
    /// `n − m = 1`, else the square root of the plain sum of squares when that neither overflows
    /// nor comes near the subnormal range — the split is `scale = ‖z1‖`, `rho = 1` with
    /// `1/‖z1‖` precomputed, and [`Radial::norm_pow`] needs a single power evaluation. Otherwise the
    /// max-scaled split below.
    #[inline]
    pub fn of(z1: &[T]) -> Option<Self> {
        let big = T::max_value().unwrap_or_else(|| T::lit(f64::MAX)) * T::default_epsilon();
        let fast = |r: T| Radial {
            scale: r,
            rho: T::one(),
            inv: Some(T::one() / r),
        };
        if z1.len() == 1 {
            let a = z1[0].abs();
            if a * big >= T::one() && a <= big {
                return Some(fast(a));
            }
        } else {
            let mut ss = T::zero();
            for &x in z1 {
                ss += x * x;
            }
            if ss.is_finite() && ss * big >= T::one() {
                return Some(fast(ss.sqrt()));
            }
        }
        let mut scale = T::zero();
        for &x in z1 {
            let a = x.abs();
            if a > scale {
                scale = a;
            }
        }
        if scale == T::zero() {
            return None;
        }
        let mut acc = T::zero();
        for &x in z1 {
            let y = x / scale;
            acc += y * y;
        }
        Some(Radial {
            scale,
            rho: acc.sqrt(),
            inv: None,
        })
    }

    /// `1/‖z1‖` when it was precomputed (fast path).
    #[inline(always)]
    pub fn inv_norm(&self) -> Option<T> {
        self.inv
    }

    /// The unit-vector component `ẑ_i` of the coordinate `x = z1_i`.
    #[inline(always)]
    pub fn unit(&self, x: T) -> T {
        match self.inv {
            Some(i) => x * i,
            None => (x / self.scale) / self.rho,
        }
    }

    /// `‖z1‖^p` for `p > 0`, without overflow.
    #[inline(always)]
    pub fn norm_pow(&self, p: &FractionalPower<T>) -> T {
        if self.rho == T::one() {
            p.eval(self.scale)
        } else {
            p.eval(self.scale) * p.eval(self.rho)
        }
    }

    /// `‖z1‖` (may round to `∞` only for entries within a factor √k of the largest float).
    #[inline(always)]
    pub fn norm(&self) -> T {
        self.scale * self.rho
    }
}
