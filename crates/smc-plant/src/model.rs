//! The nominal regular-form model of eq. (5)–(8): `ż = A* z + B* f(t, z)` with `B* = [0; B2]`.

use core::cell::RefCell;

use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix, OVector, U1};
use smc_core::{NominalModel, Real};

use crate::error::{check_finite, PlantError};

/// The known nonlinearity `f(t, z) ∈ R^m` of eq. (2)/(5), entering through B*.
pub trait Nonlinearity<T: Real> {
    /// m, the length of f.
    fn dim(&self) -> usize;
    /// The state dimension n this nonlinearity is written for, if it is fixed (checked when a
    /// model is built); `None` if it works for any n.
    fn state_dim(&self) -> Option<usize> {
        None
    }
    /// Writes `f(t, z)` into `f` (length m).
    fn eval(&self, t: T, z: &[T], f: &mut [T]);
}

/// `f ≡ 0`: a linear plant `ż = A* z + B* u`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ZeroNonlinearity {
    /// m, the length of f.
    pub m: usize,
}

impl<T: Real> Nonlinearity<T> for ZeroNonlinearity {
    fn dim(&self) -> usize {
        self.m
    }
    fn eval(&self, _t: T, _z: &[T], f: &mut [T]) {
        f.fill(T::zero());
    }
}

/// A nonlinearity given by a closure `f(t, z, out)`.
#[derive(Clone, Copy, Debug)]
pub struct FnNonlinearity<F> {
    m: usize,
    f: F,
}

impl<F> FnNonlinearity<F> {
    /// Wraps a closure producing m values.
    pub fn new(m: usize, f: F) -> Self {
        Self { m, f }
    }
}

impl<T: Real, F: Fn(T, &[T], &mut [T])> Nonlinearity<T> for FnNonlinearity<F> {
    fn dim(&self) -> usize {
        self.m
    }
    fn eval(&self, t: T, z: &[T], f: &mut [T]) {
        (self.f)(t, z, f)
    }
}

/// The nalgebra dimension types of a model; defined in `smc-core` (so that controllers can infer
/// their sizes from it) and re-exported here.
pub use smc_core::ModelDims;

/// The nominal model `ż = A* z + B* f(t, z) + B* u` of eq. (5) in regular form (eq. 6–8):
///
/// ```text
/// ż1 = A11 z1 + A12 z2                         (8a)
/// ż2 = A21 z1 + A22 z2 + B2 f(t, z) + B2 u     (8b)
/// ```
///
/// Stores `A*` (n×n), `B2` (m×m, nonsingular by Assumption 2) and the nonlinearity f.
/// Implements [`NominalModel`] with drift `a(t, z) = A* z + B* f(t, z)`.
///
/// Evaluation allocates nothing. When `B2 = I` (both of the paper's examples) f is written
/// straight into the z2 rows; otherwise `B2 f` uses a scratch vector behind a `RefCell`
/// (`NominalModel::drift` takes `&self`), so the model is `Send` but not `Sync`.
#[derive(Clone, Debug)]
pub struct RegularFormModel<T: Real, N: Dim, M: Dim, F>
where
    DefaultAllocator: Allocator<N, N> + Allocator<M, M> + Allocator<M>,
{
    a: OMatrix<T, N, N>,
    b2: OMatrix<T, M, M>,
    b2_identity: bool,
    f: F,
    scratch: RefCell<OVector<T, M>>,
    n: usize,
    m: usize,
}

/// |det| of a square matrix and whether it is numerically singular (partial-pivot
/// elimination on a copy; pivot tolerance `m · ε · max|entry|`). Construction time only.
fn singularity<T: Real, M: Dim>(b: &OMatrix<T, M, M>) -> (f64, bool)
where
    DefaultAllocator: Allocator<M, M>,
{
    let mut w = b.clone();
    let m = w.nrows();
    let scale = w.iter().fold(0.0f64, |acc, v| acc.max(v.to_f64().abs()));
    let eps = T::default_epsilon().to_f64();
    let tol = (m as f64) * eps * scale;
    let mut det = 1.0f64;
    for k in 0..m {
        let (mut p, mut best) = (k, w[(k, k)].to_f64().abs());
        for r in (k + 1)..m {
            let v = w[(r, k)].to_f64().abs();
            if v > best {
                p = r;
                best = v;
            }
        }
        if !(best > tol) {
            return (0.0, true);
        }
        if p != k {
            w.swap_rows(p, k);
        }
        det *= best;
        let piv = w[(k, k)];
        for r in (k + 1)..m {
            let l = w[(r, k)] / piv;
            for c in k..m {
                let x = w[(k, c)];
                w[(r, c)] -= l * x;
            }
        }
    }
    (det, false)
}

impl<T: Real, N: Dim, M: Dim, F: Nonlinearity<T>> RegularFormModel<T, N, M, F>
where
    DefaultAllocator: Allocator<N, N> + Allocator<M, M> + Allocator<M>,
{
    /// Builds the model from `A*` (eq. 6), `B2` (eq. 7) and f.
    ///
    /// Errors: m = 0 or m > n, `f.dim() ≠ m` (or f written for another n), non-finite
    /// entries, singular B2.
    pub fn new(a_star: OMatrix<T, N, N>, b2: OMatrix<T, M, M>, f: F) -> Result<Self, PlantError> {
        let (n, m) = (a_star.nrows(), b2.nrows());
        if m == 0 || m > n {
            return Err(PlantError::InvalidDimensions { n, m });
        }
        if f.dim() != m {
            return Err(PlantError::DimensionMismatch {
                what: "nonlinearity f (length m)",
                expected: m,
                got: f.dim(),
            });
        }
        if let Some(nf) = f.state_dim() {
            if nf != n {
                return Err(PlantError::DimensionMismatch {
                    what: "state dimension the nonlinearity is written for",
                    expected: n,
                    got: nf,
                });
            }
        }
        check_finite("A*", a_star.as_slice())?;
        check_finite("B2", b2.as_slice())?;
        let (det, singular) = singularity(&b2);
        if singular {
            return Err(PlantError::SingularInputMatrix { m, det });
        }
        Ok(Self::assemble(a_star, b2, f))
    }

    /// Builds the model from `A*` and the full `B*` (n×m), which must be `[0; B2]` exactly.
    pub fn from_b_star<S>(
        a_star: OMatrix<T, N, N>,
        b_star: &nalgebra::Matrix<T, N, M, S>,
        f: F,
    ) -> Result<Self, PlantError>
    where
        S: nalgebra::RawStorage<T, N, M>,
    {
        let (n, m) = b_star.shape();
        if m == 0 || m > n {
            return Err(PlantError::InvalidDimensions { n, m });
        }
        if a_star.nrows() != n {
            return Err(PlantError::DimensionMismatch {
                what: "rows of A* vs rows of B*",
                expected: n,
                got: a_star.nrows(),
            });
        }
        for c in 0..m {
            for r in 0..(n - m) {
                let v = b_star[(r, c)];
                if v != T::zero() {
                    return Err(PlantError::NotRegularForm {
                        row: r,
                        col: c,
                        value: v.to_f64(),
                    });
                }
            }
        }
        let mdim = b_star.shape_generic().1;
        let b2 = OMatrix::<T, M, M>::from_fn_generic(mdim, mdim, |i, j| b_star[(n - m + i, j)]);
        Self::new(a_star, b2, f)
    }

    /// Assembles without checks (callers have validated).
    pub(crate) fn assemble(a_star: OMatrix<T, N, N>, b2: OMatrix<T, M, M>, f: F) -> Self {
        let (n, m) = (a_star.nrows(), b2.nrows());
        let b2_identity =
            (0..m).all(|i| (0..m).all(|j| b2[(i, j)] == if i == j { T::one() } else { T::zero() }));
        let mdim = b2.shape_generic().0;
        Self {
            a: a_star,
            b2,
            b2_identity,
            f,
            scratch: RefCell::new(OVector::<T, M>::zeros_generic(mdim, U1)),
            n,
            m,
        }
    }

    /// `A*` of eq. (6).
    pub fn a_star(&self) -> &OMatrix<T, N, N> {
        &self.a
    }

    /// `B2` of eq. (7).
    pub fn b2(&self) -> &OMatrix<T, M, M> {
        &self.b2
    }

    /// The nonlinearity f.
    pub fn nonlinearity(&self) -> &F {
        &self.f
    }

    /// The nonlinearity f, mutably (e.g. to change a parameter between runs).
    pub fn nonlinearity_mut(&mut self) -> &mut F {
        &mut self.f
    }

    /// Evaluates `f(t, z)` into `out` (length m).
    pub fn eval_nonlinearity(&self, t: T, z: &[T], out: &mut [T]) {
        self.f.eval(t, z, out)
    }

    /// The same model with runtime sizes (`Dyn`), for parity tests and scenario files.
    #[cfg(feature = "std")]
    pub fn to_dyn(&self) -> RegularFormModel<T, nalgebra::Dyn, nalgebra::Dyn, F>
    where
        F: Clone,
    {
        let a = nalgebra::DMatrix::from_fn(self.n, self.n, |i, j| self.a[(i, j)]);
        let b2 = nalgebra::DMatrix::from_fn(self.m, self.m, |i, j| self.b2[(i, j)]);
        RegularFormModel::<T, nalgebra::Dyn, nalgebra::Dyn, F>::assemble(a, b2, self.f.clone())
    }
}

impl<T: Real, N: Dim, M: Dim, F> RegularFormModel<T, N, M, F>
where
    DefaultAllocator: Allocator<N, N> + Allocator<M, M> + Allocator<M>,
{
    /// `out_i ← (i < k ? 0 : out_i) + Σ_j A*_ij z_j`, j = 0…n−1 in order, row by row in
    /// registers (`n` the state dimension, a compile-time constant in the callers' copies).
    #[inline(always)]
    fn add_a_z(&self, n: usize, k: usize, z: &[T], out: &mut [T]) {
        let a = &self.a.as_slice()[..n * n];
        let (z, out) = (&z[..n], &mut out[..n]);
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = if i < k { T::zero() } else { *o };
            for (j, &zj) in z.iter().enumerate() {
                acc += a[j * n + i] * zj;
            }
            *o = acc;
        }
    }
}

impl<T: Real, N: Dim, M: Dim, F: Nonlinearity<T>> NominalModel<T> for RegularFormModel<T, N, M, F>
where
    DefaultAllocator: Allocator<N, N> + Allocator<M, M> + Allocator<M>,
{
    fn state_dim(&self) -> usize {
        self.n
    }

    fn input_dim(&self) -> usize {
        self.m
    }

    /// `a(t, z) = A* z + B* f(t, z)` (eq. 5).
    ///
    /// Hot path (called once per controller step and once per plant RHS): the sizes are taken
    /// from `N`, `M` when they are `Const`, so the loops unroll and the bounds checks fold; f
    /// is written into the z2 rows and `A* z` is accumulated onto them row by row (from zero on
    /// the z1 rows) without a separate zero fill — the same additions in the same order as
    /// `fill(0)` + `out += A* z`, so the result is unchanged bit for bit. Always inlined: a
    /// call (argument moves, saved registers) cost as much as the 3×3 product of the paper's
    /// Lorenz model.
    #[inline(always)]
    fn drift(&self, t: T, z: &[T], out: &mut [T]) {
        let n = N::try_to_usize().unwrap_or(self.n);
        let m = M::try_to_usize().unwrap_or(self.m);
        let k = n - m;
        if self.b2_identity {
            self.f.eval(t, z, &mut out[k..n]);
        } else {
            let mut fb = self.scratch.borrow_mut();
            self.f.eval(t, z, fb.as_mut_slice());
            let fb = &fb.as_slice()[..m];
            for i in 0..m {
                let mut acc = T::zero();
                for (j, &fj) in fb.iter().enumerate() {
                    acc += self.b2[(i, j)] * fj;
                }
                out[k + i] = acc;
            }
        }
        // Fixed sizes, and runtime sizes n ≤ 4 through copies with a compile-time n: row by row
        // in registers (unrolled, no bounds checks; the column-wise loop below dominated a `Dyn`
        // Lorenz controller step in profiles). Larger runtime sizes: column by column over the
        // contiguous column-major storage, which vectorises (row by row is slower there). Both:
        // `out_i += a_ij z_j` for j = 0, 1, … in order, so every path gives the same bits.
        match (N::try_to_usize(), n) {
            (Some(_), _) => self.add_a_z(n, k, z, out),
            (None, 2) => self.add_a_z(2, k, z, out),
            (None, 3) => self.add_a_z(3, k, z, out),
            (None, 4) => self.add_a_z(4, k, z, out),
            (None, _) => {
                let (z, out) = (&z[..n], &mut out[..n]);
                out[..k].fill(T::zero());
                let a = self.a.as_slice();
                for (j, &zj) in z.iter().enumerate() {
                    let col = &a[j * n..(j + 1) * n];
                    for (o, &aij) in out.iter_mut().zip(col) {
                        *o += aij * zj;
                    }
                }
            }
        }
    }

    /// `B* = [0; B2]` (eq. 7), column-major n×m.
    fn input_matrix(&self, out: &mut [T]) {
        let (n, m) = (self.n, self.m);
        for j in 0..m {
            for i in 0..n {
                out[j * n + i] = if i < n - m {
                    T::zero()
                } else {
                    self.b2[(i - (n - m), j)]
                };
            }
        }
    }
}

impl<T: Real, N: Dim, M: Dim, F> ModelDims for RegularFormModel<T, N, M, F>
where
    DefaultAllocator: Allocator<N, N> + Allocator<M, M> + Allocator<M>,
{
    type N = N;
    type M = M;
    fn dims(&self) -> (N, M) {
        (self.a.shape_generic().0, self.b2.shape_generic().0)
    }
}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, U2, U3};

    /// `f(t, z) = [z0 z2 + t, sin z1]`.
    #[derive(Clone)]
    struct F;
    impl Nonlinearity<f64> for F {
        fn dim(&self) -> usize {
            2
        }
        fn eval(&self, t: f64, z: &[f64], f: &mut [f64]) {
            f[0] = z[0] * z[2] + t;
            f[1] = z[1].sin();
        }
    }

    /// The drift written out by hand, `A* z + [0; B2 f]`, in the order of eq. (8):
    /// `(B2 f)_i + Σ_j a_ij z_j` with j ascending (so bit-identical is expected).
    fn by_hand(a: &Matrix3<f64>, b2: &Matrix2<f64>, t: f64, z: &[f64; 3]) -> [f64; 3] {
        let f = [z[0] * z[2] + t, z[1].sin()];
        let bf = [
            0.0 + b2[(0, 0)] * f[0] + b2[(0, 1)] * f[1],
            0.0 + b2[(1, 0)] * f[0] + b2[(1, 1)] * f[1],
        ];
        let row = |i: usize, init: f64| {
            let mut acc = init;
            for (j, zj) in z.iter().enumerate() {
                acc += a[(i, j)] * zj;
            }
            acc
        };
        [row(0, 0.0), row(1, bf[0]), row(2, bf[1])]
    }

    #[test]
    fn drift_fixed_and_dyn_match_the_hand_written_formula() {
        let a = Matrix3::new(-1.5, 0.25, 3.0, 2.0, -0.7, 0.1, 0.3, -4.0, 1.1);
        let z = [0.7, -1.3, 2.9];
        let t = 0.4;
        for b2 in [Matrix2::identity(), Matrix2::new(1.5, -0.2, 0.3, 0.9)] {
            let want = by_hand(&a, &b2, t, &z);
            let fixed = RegularFormModel::<f64, U3, U2, F>::new(a, b2, F).unwrap();
            let dynm = fixed.to_dyn();
            // out prefilled with garbage: drift must overwrite every entry
            let (mut o1, mut o2) = ([f64::NAN; 3], [7.0; 3]);
            fixed.drift(t, &z, &mut o1);
            dynm.drift(t, &z, &mut o2);
            assert_eq!(o1, want, "fixed, B2 = {b2}");
            assert_eq!(o2, want, "Dyn, B2 = {b2}");
        }
    }

    /// `f_i(t, z) = t + i·z_0` (length m), for the size sweep below.
    #[derive(Clone)]
    struct G(usize);
    impl Nonlinearity<f64> for G {
        fn dim(&self) -> usize {
            self.0
        }
        fn eval(&self, t: f64, z: &[f64], f: &mut [f64]) {
            for (i, fi) in f.iter_mut().enumerate() {
                *fi = t + i as f64 * z[0];
            }
        }
    }

    #[cfg(feature = "std")]
    #[test]
    fn dyn_drift_of_every_size_matches_the_hand_written_sum() {
        use nalgebra::{DMatrix, Dyn};
        // n = 2…4 run the size-specialised row-wise copies, n = 5…7 the column-wise loop
        for n in 2..=7usize {
            for m in 1..n {
                let a = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                    ((i * 7 + j * 3) % 11) as f64 * 0.37 - 1.9
                });
                let z: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.8).collect();
                let t = 0.25;
                let model = RegularFormModel::<f64, Dyn, Dyn, G>::new(
                    a.clone(),
                    DMatrix::identity(m, m),
                    G(m),
                )
                .unwrap();
                let mut out = vec![f64::NAN; n];
                model.drift(t, &z, &mut out);
                let k = n - m;
                for i in 0..n {
                    let mut acc = if i < k {
                        0.0
                    } else {
                        t + (i - k) as f64 * z[0]
                    };
                    for j in 0..n {
                        acc += a[(i, j)] * z[j];
                    }
                    assert_eq!(out[i], acc, "n = {n}, m = {m}, row {i}");
                }
            }
        }
    }
}
