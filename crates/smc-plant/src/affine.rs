//! A control-affine model given by two functions: `ż = a(t, z) + [0; B2(t, z)] u`.

use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OVector, U1};
use smc_core::{ModelDims, NominalModel, Real};

use crate::error::{check_finite, PlantError};

/// A nominal or truth model in regular form with a **state-dependent input gain**,
/// `ż = a(t, z) + B*(t, z) u` with `B*(t, z) = [0; B2(t, z)]` (eq. 5/7 with `B2` depending on
/// time and state), given by two functions:
///
/// * `drift(t, z, a)` writes `a(t, z)` (length n);
/// * `b2(t, z, b)` writes `B2(t, z)` (m×m, column-major, length m²).
///
/// [`NominalModel::constant_input`] is `false`, so controllers such as `smc_control::SlidingModeController` recompute
/// `QB*(t, z)`, its inverse and norm per evaluation, and [`crate::UncertainPlant`] re-evaluates
/// `B*(t, z)` per right-hand side. [`NominalModel::input_matrix`] is `B*` at the reference point
/// (`t = 0, z = 0` unless set with [`ControlAffineModel::with_reference_point`]).
///
/// `N`, `M` are nalgebra dimensions (`Const<K>` or `Dyn`), as for
/// [`crate::RegularFormModel`]. Evaluation allocates nothing (`B2` is written into the caller's
/// `B*` buffer and moved to its z2 rows in place); the functions must not allocate either.
///
/// ```
/// use nalgebra::{U2, U4};
/// use smc_plant::{ControlAffineModel, NominalModel};
///
/// // A planar two-link arm, z = [q1, q2, q̇1, q̇2]: q̈ = M(q)⁻¹ (u − c(q, q̇)) with the inertia
/// // M(q) = [[a + 2b cos q2, d + b cos q2], [d + b cos q2, d]] (a, b, d from link masses,
/// // lengths and the payload), so B2(z) = M(q)⁻¹. Coriolis terms are left out for brevity.
/// let (a, b, d) = (3.0, 0.5, 1.0);
/// let inertia_inv = move |z: &[f64], out: &mut [f64]| {
///     let (m11, m12, m22) = (a + 2.0 * b * z[1].cos(), d + b * z[1].cos(), d);
///     let det = m11 * m22 - m12 * m12;
///     out.copy_from_slice(&[m22 / det, -m12 / det, -m12 / det, m11 / det]);
/// };
/// let arm = ControlAffineModel::new(
///     U4,
///     U2,
///     |_t, z: &[f64], dz: &mut [f64]| dz.copy_from_slice(&[z[2], z[3], 0.0, 0.0]),
///     move |_t, z: &[f64], b2: &mut [f64]| inertia_inv(z, b2),
/// )
/// .unwrap();
/// let mut bstar = [0.0; 8];
/// arm.input_matrix_at(0.0, &[0.0, 1.0, 0.0, 0.0], &mut bstar);
/// assert_eq!(&bstar[..2], &[0.0, 0.0]); // the z1 rows of B* vanish (regular form)
/// assert!(!arm.constant_input());
/// ```
#[derive(Clone, Debug)]
pub struct ControlAffineModel<T: Real, N: Dim, M: Dim, A, B>
where
    DefaultAllocator: Allocator<N>,
{
    nd: N,
    md: M,
    drift: A,
    b2: B,
    t_ref: T,
    z_ref: OVector<T, N>,
}

impl<T, N, M, A, B> ControlAffineModel<T, N, M, A, B>
where
    T: Real,
    N: Dim,
    M: Dim,
    A: Fn(T, &[T], &mut [T]),
    B: Fn(T, &[T], &mut [T]),
    DefaultAllocator: Allocator<N>,
{
    /// The model `ż = drift(t, z) + [0; b2(t, z)] u` with n states and m inputs (`n`, `m` are
    /// the dimension values: `U3`, `Dyn(3)`, …). Errors unless `1 ≤ m ≤ n` or when a fixed
    /// dimension type disagrees with the value. The reference point is `t = 0, z = 0`.
    pub fn new(n: N, m: M, drift: A, b2: B) -> Result<Self, PlantError> {
        let (nv, mv) = (n.value(), m.value());
        if mv == 0 || mv > nv {
            return Err(PlantError::InvalidDimensions { n: nv, m: mv });
        }
        Ok(Self {
            nd: n,
            md: m,
            drift,
            b2,
            t_ref: T::zero(),
            z_ref: OVector::<T, N>::zeros_generic(n, U1),
        })
    }
}

impl<T, N, M, A, B> ControlAffineModel<T, N, M, A, B>
where
    T: Real,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N>,
{
    /// Sets the reference (design) point `(t, z)` at which [`NominalModel::input_matrix`]
    /// evaluates `B*`: what construction-time checks (a controller's conditioning check, a
    /// plant's finiteness check) see. Errors on a wrong length or non-finite values.
    pub fn with_reference_point(mut self, t: T, z: &[T]) -> Result<Self, PlantError> {
        if z.len() != self.nd.value() {
            return Err(PlantError::DimensionMismatch {
                what: "reference point z",
                expected: self.nd.value(),
                got: z.len(),
            });
        }
        check_finite("reference point z", z)?;
        check_finite("reference time t", &[t])?;
        self.t_ref = t;
        self.z_ref.as_mut_slice().copy_from_slice(z);
        Ok(self)
    }

    /// The reference point `(t, z)` of [`NominalModel::input_matrix`].
    pub fn reference_point(&self) -> (T, &[T]) {
        (self.t_ref, self.z_ref.as_slice())
    }
}

impl<T, N, M, A, B> ControlAffineModel<T, N, M, A, B>
where
    T: Real,
    N: Dim,
    M: Dim,
    B: Fn(T, &[T], &mut [T]),
    DefaultAllocator: Allocator<N>,
{
    /// `B2(t, z)` alone (m×m column-major, length m²) into `out`.
    pub fn eval_b2(&self, t: T, z: &[T], out: &mut [T]) {
        (self.b2)(t, z, out)
    }
}

impl<T, N, M, A, B> NominalModel<T> for ControlAffineModel<T, N, M, A, B>
where
    T: Real,
    N: Dim,
    M: Dim,
    A: Fn(T, &[T], &mut [T]),
    B: Fn(T, &[T], &mut [T]),
    DefaultAllocator: Allocator<N>,
{
    fn state_dim(&self) -> usize {
        self.nd.value()
    }
    fn input_dim(&self) -> usize {
        self.md.value()
    }
    /// `a(t, z)` from the drift function.
    fn drift(&self, t: T, z: &[T], out: &mut [T]) {
        (self.drift)(t, z, out)
    }
    /// `B*` at the reference point (see [`ControlAffineModel::with_reference_point`]).
    fn input_matrix(&self, out: &mut [T]) {
        self.input_matrix_at(self.t_ref, self.z_ref.as_slice(), out)
    }
    /// `B*(t, z) = [0; B2(t, z)]` (eq. 7): `B2` is written into the first m² entries of `out`
    /// and moved to the z2 rows in place.
    fn input_matrix_at(&self, t: T, z: &[T], out: &mut [T]) {
        let n = N::try_to_usize().unwrap_or(self.nd.value());
        let m = M::try_to_usize().unwrap_or(self.md.value());
        let k = n - m;
        let out = &mut out[..n * m];
        (self.b2)(t, z, &mut out[..m * m]);
        if k == 0 {
            return;
        }
        // B2[i, j] from index j m + i to j n + k + i ≥ j m + i, from the last entry backwards:
        // a destination is never an entry still to be read
        for j in (0..m).rev() {
            for i in (0..m).rev() {
                out[j * n + k + i] = out[j * m + i];
            }
            out[j * n..j * n + k].fill(T::zero());
        }
    }
    fn constant_input(&self) -> bool {
        false
    }
}

impl<T: Real, N: Dim, M: Dim, A, B> ModelDims for ControlAffineModel<T, N, M, A, B>
where
    DefaultAllocator: Allocator<N>,
{
    type N = N;
    type M = M;
    fn dims(&self) -> (N, M) {
        (self.nd, self.md)
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use nalgebra::{Dyn, U2, U5};

    #[test]
    fn input_matrix_spreads_b2_into_the_z2_rows() {
        // n = 5, m = 2: B2(t, z) = [[1 + z0, 2], [3, 4 + t]] column-major [1+z0, 3, 2, 4+t]
        let b2 =
            |t: f64, z: &[f64], b: &mut [f64]| b.copy_from_slice(&[1.0 + z[0], 3.0, 2.0, 4.0 + t]);
        let drift = |_t: f64, z: &[f64], a: &mut [f64]| a.copy_from_slice(z);
        let fixed = ControlAffineModel::new(U5, U2, drift, b2).unwrap();
        let dynm = ControlAffineModel::new(Dyn(5), Dyn(2), drift, b2).unwrap();
        let z = [0.5, -1.0, 2.0, 0.0, 1.0];
        for model in [&fixed as &dyn NominalModel<f64>, &dynm] {
            let mut b = [f64::NAN; 10];
            model.input_matrix_at(0.25, &z, &mut b);
            assert_eq!(b, [0.0, 0.0, 0.0, 1.5, 3.0, 0.0, 0.0, 0.0, 2.0, 4.25]);
            assert!(!model.constant_input());
            model.input_matrix(&mut b);
            assert_eq!(b, [0.0, 0.0, 0.0, 1.0, 3.0, 0.0, 0.0, 0.0, 2.0, 4.0]);
        }
        let moved = fixed.with_reference_point(1.0, &[1.0; 5]).unwrap();
        let mut b = [0.0; 10];
        moved.input_matrix(&mut b);
        assert_eq!(b[3], 2.0);
        assert_eq!(b[9], 5.0);
    }

    #[test]
    fn dimensions_are_checked() {
        let f = |_t: f64, _z: &[f64], _a: &mut [f64]| {};
        assert!(ControlAffineModel::new(Dyn(2), Dyn(3), f, f).is_err());
        assert!(ControlAffineModel::new(Dyn(2), Dyn(0), f, f).is_err());
        let m = ControlAffineModel::new(Dyn(2), Dyn(2), f, f).unwrap();
        assert!(m.with_reference_point(0.0, &[0.0]).is_err());
    }
}
