//! The paper's nonlinear finite-time surface, eq. (9)/(10).

use nalgebra::allocator::Allocator;
#[cfg(feature = "std")]
use nalgebra::Dyn;
use nalgebra::{Const, DefaultAllocator, Dim, Matrix, MatrixViewMut, OMatrix, RawStorage};
use smc_core::{FractionalPower, ModelDims, Real, SlidingSurface};

use crate::util::{
    check_alpha, check_matrix, check_scalar, check_slice, pad, resolve_dims, Radial,
};
use crate::SurfaceError;

/// The default regularisation radius ε of the Jacobian factor `max(‖z1‖, ε)^(α−1)`.
///
/// With it the factor is at most `ε^(α−1)`: 31.6 for α = 0.75 (Lorenz), 7.94 for α = 0.85
/// (Duffing), 1000 for α = 0.5. The surface *value* is never regularised.
pub const DEFAULT_EPSILON: f64 = 1e-6;

/// Which derivative of the nonlinear term `ψ(z1) = ‖z1‖^(α−1) z1` the rate and the Jacobian use
/// (serde: kebab-case, `"exact"`, `"paper"`).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum JacobianForm {
    /// The exact derivative `∂ψ/∂z1 = ‖z1‖^(α−1) (I + (α−1) ẑ ẑᵀ)`, `ẑ = z1/‖z1‖`.
    #[default]
    Exact,
    /// The paper's factor `α ‖z1‖^(α−1) I` of eq. (26) and (31). It equals [`JacobianForm::Exact`]
    /// when `n − m = 1` (both examples of the paper). For `n − m ≥ 2` it is exact along `ẑ` but
    /// a factor α too small in every direction orthogonal to `z1`: for `ż1 = a ẑ + b u`
    /// (`u ⊥ ẑ` unit) the relative error of `(∂ψ/∂z1) ż1` is
    /// `(1−α)|b| / √(α²a² + b²)` ∈ [0, 1−α] with respect to the exact value, i.e. up to
    /// `(1−α)/α` with respect to the paper's own value (25 % / 33 % for α = 0.75).
    Paper,
}

/// `(n, m, n − m)` of a surface evaluation (compile-time constants in the size-specialised
/// copies of the hot path).
#[derive(Clone, Copy, Debug)]
struct Sizes {
    n: usize,
    m: usize,
    k: usize,
}

/// How the fixed `‖z1(0)‖` of eq. (9) is supplied at construction.
#[derive(Clone, Copy, Debug)]
pub enum InitialState<'a, T> {
    /// The full initial state `z(0)` (length n); its first n − m entries are used.
    Z(&'a [T]),
    /// The unactuated part `z1(0)` (length n − m).
    Z1(&'a [T]),
    /// `‖z1(0)‖` itself (finite, ≥ 0).
    Z1Norm(T),
}

/// The paper's nonlinear sliding surface, eq. (9)/(10):
///
/// `s = Υ z1 + z2 + (Λ ‖z1‖^(α−1) + Γ ‖z1(0)‖) z1`, `0 < α < 1`,
///
/// with `Υ, Λ, Γ ∈ R^(m×(n−m))` and the constant `‖z1(0)‖` fixed at construction.
///
/// # Evaluation and the singularity at `z1 = 0`
/// * The value is computed as `‖z1‖^α ẑ` (with a max-scaled norm), so it is finite for every
///   finite z (zero, subnormal or huge z1) and continuous with `s = Q z` at `z1 = 0`.
/// * The Jacobian `∂ψ/∂z1 = ‖z1‖^(α−1)(I + (α−1)ẑẑᵀ)` is unbounded as `z1 → 0`. It is
///   regularised: the factor is evaluated as `max(‖z1‖, ε)^(α−1)` (ε = [`DEFAULT_EPSILON`]
///   unless set with [`NonlinearSurface::with_epsilon`]) and at exactly `z1 = 0`, where `ẑ`
///   is undefined, the `ẑẑᵀ` term is taken as 0. For `‖z1‖ ≥ ε` the rate and Jacobian are
///   exact; for `‖z1‖ < ε` they are bounded by `ε^(α−1)‖Λ‖` and never NaN or ∞.
///
/// # Layout
/// Λ and Γ are stored zero-padded as `m × n` matrices acting on the whole z (their z2 columns
/// are zero), so no `(n−m)` type-level dimension is needed. Evaluation wraps the slices as
/// nalgebra views and allocates nothing.
#[derive(Clone, Debug)]
pub struct NonlinearSurface<T: Real, N: Dim, M: Dim>
where
    DefaultAllocator: Allocator<M, N>,
{
    n: N,
    m: M,
    k: usize,
    /// `Q = [Υ I]`.
    q: OMatrix<T, M, N>,
    /// `[Υ + ‖z1(0)‖Γ  I]`: every linear term of eq. (10).
    lin: OMatrix<T, M, N>,
    /// `[Λ 0]`.
    lambda: OMatrix<T, M, N>,
    /// `[Γ 0]`.
    gamma: OMatrix<T, M, N>,
    alpha: T,
    /// How `‖z1‖^α` is evaluated (square roots for α = k/8, else `powf`).
    alpha_pow: FractionalPower<T>,
    z1_0_norm: T,
    eps: T,
    /// `ε^(α−1)`, the derivative factor below ε (cached: in the sliding phase ‖z1‖ < ε on
    /// every call, and this was a second `powf` per evaluation).
    eps_factor: T,
    form: JacobianForm,
}

impl<T: Real, N: Dim, M: Dim> NonlinearSurface<T, N, M>
where
    DefaultAllocator: Allocator<M, N>,
{
    /// Builds the surface of eq. (9) from `Υ`, `Λ`, `Γ` (each m × (n−m)), `α` and the initial
    /// state. m and n − m are read from `Υ`'s shape and checked against fixed `N`, `M`. The
    /// Jacobian form is [`JacobianForm::Exact`] and ε = [`DEFAULT_EPSILON`]; change them with
    /// [`Self::with_jacobian_form`] and [`Self::with_epsilon`].
    ///
    /// # Errors
    /// α ∉ (0, 1), n − m = 0, shapes that differ from Υ's, non-finite entries, an initial
    /// state of the wrong length, a negative norm, or sizes that contradict `Const` dimensions.
    pub fn new<R1, C1, S1, R2, C2, S2, R3, C3, S3>(
        upsilon: &Matrix<T, R1, C1, S1>,
        lambda: &Matrix<T, R2, C2, S2>,
        gamma: &Matrix<T, R3, C3, S3>,
        alpha: T,
        initial: InitialState<'_, T>,
    ) -> Result<Self, SurfaceError>
    where
        R1: Dim,
        C1: Dim,
        S1: RawStorage<T, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<T, R2, C2>,
        R3: Dim,
        C3: Dim,
        S3: RawStorage<T, R3, C3>,
    {
        let m = upsilon.nrows();
        let k = upsilon.ncols();
        let n = m + k;
        if k == 0 || m == 0 {
            return Err(SurfaceError::NoUnactuatedState { n, m });
        }
        let (n_dim, m_dim) = resolve_dims::<N, M>(n, m)?;
        check_alpha(alpha)?;
        check_matrix("upsilon", upsilon, m, k)?;
        check_matrix("lambda", lambda, m, k)?;
        check_matrix("gamma", gamma, m, k)?;
        let z1_0_norm = initial_norm(initial, n, k)?;
        let mut q = pad(upsilon, n_dim, m_dim);
        for i in 0..m {
            q[(i, k + i)] = T::one();
        }
        let lambda = pad(lambda, n_dim, m_dim);
        let gamma = pad(gamma, n_dim, m_dim);
        let mut s = Self {
            n: n_dim,
            m: m_dim,
            k,
            lin: q.clone(),
            q,
            lambda,
            gamma,
            alpha,
            alpha_pow: FractionalPower::new(alpha),
            z1_0_norm,
            eps: T::lit(DEFAULT_EPSILON),
            eps_factor: T::lit(DEFAULT_EPSILON).powf(alpha - T::one()),
            form: JacobianForm::Exact,
        };
        s.rebuild_lin();
        Ok(s)
    }

    /// [`Self::new`] for the model the surface will be used with: the dimension types `N`, `M`
    /// are the model's ([`ModelDims`]), so they are inferred and need no turbofish
    /// (`NonlinearSurface::for_model(&model, &Υ, &Λ, &Γ, α, InitialState::Z(&z0))`), and the
    /// model's (n, m) is checked against Υ's shape (m × (n − m)) first.
    ///
    /// # Errors
    /// Those of [`Self::new`], and [`SurfaceError::Shape`] for `upsilon` when its shape is
    /// not m × (n − m) for the model's (n, m).
    pub fn for_model<Mo, R1, C1, S1, R2, C2, S2, R3, C3, S3>(
        model: &Mo,
        upsilon: &Matrix<T, R1, C1, S1>,
        lambda: &Matrix<T, R2, C2, S2>,
        gamma: &Matrix<T, R3, C3, S3>,
        alpha: T,
        initial: InitialState<'_, T>,
    ) -> Result<Self, SurfaceError>
    where
        Mo: ModelDims<N = N, M = M>,
        R1: Dim,
        C1: Dim,
        S1: RawStorage<T, R1, C1>,
        R2: Dim,
        C2: Dim,
        S2: RawStorage<T, R2, C2>,
        R3: Dim,
        C3: Dim,
        S3: RawStorage<T, R3, C3>,
    {
        let (n, m) = model.dims();
        let (n, m) = (n.value(), m.value());
        let expected_cols = n.saturating_sub(m);
        if upsilon.nrows() != m || upsilon.ncols() != expected_cols {
            return Err(SurfaceError::Shape {
                param: "upsilon",
                rows: upsilon.nrows(),
                cols: upsilon.ncols(),
                expected_rows: m,
                expected_cols,
            });
        }
        Self::new(upsilon, lambda, gamma, alpha, initial)
    }

    fn rebuild_lin(&mut self) {
        let c = self.z1_0_norm;
        for (l, (&q, &g)) in self
            .lin
            .iter_mut()
            .zip(self.q.iter().zip(self.gamma.iter()))
        {
            *l = q + c * g;
        }
    }

    /// Sets the regularisation radius ε of the Jacobian factor `max(‖z1‖, ε)^(α−1)`.
    ///
    /// # Errors
    /// [`SurfaceError::NotPositive`] unless ε is finite and > 0.
    pub fn with_epsilon(mut self, eps: T) -> Result<Self, SurfaceError> {
        if !(eps.is_finite() && eps > T::zero()) {
            return Err(SurfaceError::NotPositive {
                param: "epsilon",
                value: eps.to_f64(),
            });
        }
        self.eps = eps;
        self.eps_factor = eps.powf(self.alpha - T::one());
        Ok(self)
    }

    /// Evaluates `‖z1‖^α` with the platform's `powf` even when α is a multiple of 1/8 (by
    /// default such α — the paper's Lorenz α = 3/4 — use chained square roots, see
    /// [`FractionalPower`]; the two agree to a few ulp). For bit-compatibility with code that
    /// calls `powf`, and to measure the difference.
    pub fn with_libm_pow(mut self) -> Self {
        self.alpha_pow = FractionalPower::libm(self.alpha);
        self
    }

    /// How `‖z1‖^α` is evaluated.
    pub fn alpha_power(&self) -> FractionalPower<T> {
        self.alpha_pow
    }

    /// Selects the exact Jacobian (default) or the paper's factor `α‖z1‖^(α−1) I`.
    pub fn with_jacobian_form(mut self, form: JacobianForm) -> Self {
        self.form = form;
        self
    }

    /// Replaces the fixed `‖z1(0)‖` (e.g. for a new run from another initial state).
    ///
    /// # Errors
    /// As for the initial state in [`Self::new`]; on error the surface is unchanged.
    pub fn set_initial_state(&mut self, initial: InitialState<'_, T>) -> Result<(), SurfaceError> {
        self.z1_0_norm = initial_norm(initial, self.n.value(), self.k)?;
        self.rebuild_lin();
        Ok(())
    }

    /// α of eq. (9).
    pub fn alpha(&self) -> T {
        self.alpha
    }

    /// The stored `‖z1(0)‖`.
    pub fn z1_initial_norm(&self) -> T {
        self.z1_0_norm
    }

    /// The regularisation radius ε.
    pub fn epsilon(&self) -> T {
        self.eps
    }

    /// The Jacobian form in use.
    pub fn jacobian_form(&self) -> JacobianForm {
        self.form
    }

    /// `Q = [Υ I]` (m × n), as in eq. (9).
    pub fn q(&self) -> &OMatrix<T, M, N> {
        &self.q
    }

    /// `[Λ 0]` (m × n; the last m columns are zero).
    pub fn lambda_padded(&self) -> &OMatrix<T, M, N> {
        &self.lambda
    }

    /// `[Γ 0]` (m × n; the last m columns are zero).
    pub fn gamma_padded(&self) -> &OMatrix<T, M, N> {
        &self.gamma
    }

    /// Puts `z` on the manifold `s = 0` by changing only z2, eq. (11):
    /// `z2 ← z2 − s(z)` (valid because s is affine in z2 with identity coefficient).
    pub fn project_to_manifold(&self, z: &mut [T]) {
        let k = self.k;
        // s(z) with z2 = 0 is exactly −z2 on the manifold; compute s(z) and subtract.
        let mut i = 0;
        while i < self.m.value() {
            // s_i = (lin z)_i + (Λ ψ)_i, computed row by row without scratch.
            let si = self.value_row(z, i);
            z[k + i] -= si;
            i += 1;
        }
    }

    /// Row `i` of s(z) (used where no output slice exists).
    fn value_row(&self, z: &[T], i: usize) -> T {
        let k = self.k;
        let mut acc = T::zero();
        for j in 0..self.n.value() {
            acc += self.lin[(i, j)] * z[j];
        }
        if let Some(rad) = Radial::of(&z[..k]) {
            let ra = rad.norm_pow(&self.alpha_pow);
            for j in 0..k {
                acc += self.lambda[(i, j)] * (ra * rad.unit(z[j]));
            }
        }
        acc
    }

    /// The out-of-line copy of [`Self::value_and_rate_body`] (runtime or large sizes). Runtime
    /// sizes with n ≤ 4 are dispatched to copies of the body with compile-time sizes (loops
    /// unrolled, bounds checks folded; the same operations in the same order), as the
    /// controller does for the reaching law.
    #[inline(never)]
    fn value_and_rate_outlined(&self, z: &[T], zdot: &[T], s: &mut [T], sdot: &mut [T]) {
        let sz = self.sizes();
        macro_rules! sized {
            ($n:literal, $m:literal) => {
                self.value_and_rate_body(
                    Sizes {
                        n: $n,
                        m: $m,
                        k: $n - $m,
                    },
                    z,
                    zdot,
                    s,
                    sdot,
                )
            };
        }
        match (sz.n, sz.m) {
            (2, 1) => sized!(2, 1),
            (3, 1) => sized!(3, 1),
            (3, 2) => sized!(3, 2),
            (4, 1) => sized!(4, 1),
            (4, 2) => sized!(4, 2),
            (4, 3) => sized!(4, 3),
            _ => self.value_and_rate_body(sz, z, zdot, s, sdot),
        }
    }

    /// `(n, m, n − m)`: compile-time constants when `N` and `M` are `Const`.
    #[inline(always)]
    fn sizes(&self) -> Sizes {
        Sizes {
            n: self.n.value(),
            m: self.m.value(),
            k: self.k_static(),
        }
    }

    /// [`SlidingSurface::value_and_rate`] (see there), for the sizes `sz` (equal to
    /// [`Self::sizes`]).
    #[inline(always)]
    fn value_and_rate_body(&self, sz: Sizes, z: &[T], zdot: &[T], s: &mut [T], sdot: &mut [T]) {
        let (k, m) = (sz.k, sz.m);
        let (s, sdot) = (&mut s[..m], &mut sdot[..m]);
        self.linear_terms(sz, z, Some(zdot), s, Some(&mut *sdot));
        let z1 = &z[..k];
        let dz1 = &zdot[..k];
        let rad = Radial::of(z1);
        // ‖z1‖^α once; the derivative factor f = ‖z1‖^α/‖z1‖ reuses it (one power per call).
        let ra = match &rad {
            Some(r) => r.norm_pow(&self.alpha_pow),
            None => T::zero(),
        };
        self.add_nonlinear_value(m, z1, rad.as_ref(), ra, s);
        let f = self.factor_from(rad.as_ref(), ra);
        match self.form {
            JacobianForm::Exact => {
                // ẑᵀ ż1 (0 when z1 = 0, where the ẑẑᵀ term is dropped).
                let mut proj = T::zero();
                if let Some(r) = &rad {
                    for j in 0..k {
                        proj += r.unit(z1[j]) * dz1[j];
                    }
                }
                let am1 = self.alpha - T::one();
                for j in 0..k {
                    let uj = match &rad {
                        Some(r) => r.unit(z1[j]),
                        None => T::zero(),
                    };
                    let w = f * (dz1[j] + am1 * uj * proj);
                    if w != T::zero() {
                        self.add_lambda_column(m, j, w, sdot);
                    }
                }
            }
            JacobianForm::Paper => {
                let af = self.alpha * f;
                for j in 0..k {
                    let w = af * dz1[j];
                    if w != T::zero() {
                        self.add_lambda_column(m, j, w, sdot);
                    }
                }
            }
        }
    }

    /// `s = [Υ + ‖z1(0)‖Γ  I] z` and, when asked, `ṡ = [Υ + ‖z1(0)‖Γ  I] ż` in one pass over the
    /// column-major storage: the same products and additions in the same order as nalgebra's
    /// `gemv` with β = 0 (bit-identical, tested), without its per-call set-up.
    #[inline(always)]
    fn linear_terms(
        &self,
        sz: Sizes,
        z: &[T],
        zdot: Option<&[T]>,
        s: &mut [T],
        sdot: Option<&mut [T]>,
    ) {
        let (n, m) = (sz.n, sz.m);
        let lin = &self.lin.as_slice()[..m * n];
        let (z, s) = (&z[..n], &mut s[..m]);
        // row by row, accumulating in registers (one store per output; a column-wise
        // read-modify-write of s measured slower for runtime sizes), over j = 0..n in order
        match (zdot, sdot) {
            (Some(zdot), Some(sdot)) => {
                let (zdot, sdot) = (&zdot[..n], &mut sdot[..m]);
                for i in 0..m {
                    let mut a = lin[i] * z[0];
                    let mut b = lin[i] * zdot[0];
                    for j in 1..n {
                        let c = lin[j * m + i];
                        a += c * z[j];
                        b += c * zdot[j];
                    }
                    s[i] = a;
                    sdot[i] = b;
                }
            }
            _ => {
                for i in 0..m {
                    let mut a = lin[i] * z[0];
                    for j in 1..n {
                        a += lin[j * m + i] * z[j];
                    }
                    s[i] = a;
                }
            }
        }
    }

    /// `y += w · Λ_{:,j}` (as nalgebra's `axpy`: `w·Λ_ij + y_i`).
    #[inline(always)]
    fn add_lambda_column(&self, m: usize, j: usize, w: T, y: &mut [T]) {
        let col = &self.lambda.as_slice()[j * m..(j + 1) * m];
        for (yi, &l) in y[..m].iter_mut().zip(col) {
            *yi += w * l;
        }
    }

    /// `n − m`, as a compile-time constant when `N` and `M` are both `Const` (so that the
    /// hot-path loops over z1 unroll), else the stored value.
    #[inline(always)]
    fn k_static(&self) -> usize {
        match (N::try_to_usize(), M::try_to_usize()) {
            (Some(n), Some(m)) => n - m,
            _ => self.k,
        }
    }

    /// The factor `f = max(‖z1‖, ε)^(α−1)` of the regularised derivative.
    #[inline(always)]
    fn factor(&self, rad: Option<&Radial<T>>) -> T {
        let r = match rad {
            Some(r) => r.norm(),
            None => T::zero(),
        };
        if r > self.eps {
            r.powf(self.alpha - T::one())
        } else {
            self.eps_factor
        }
    }

    /// The factor `f = max(‖z1‖, ε)^(α−1)` given `ra = ‖z1‖^α` (hot path: `ra/‖z1‖`, no second
    /// `powf`).
    #[inline(always)]
    fn factor_from(&self, rad: Option<&Radial<T>>, ra: T) -> T {
        match rad {
            Some(r) if r.norm() > self.eps => match r.inv_norm() {
                Some(inv) => ra * inv,
                None => ra / r.norm(),
            },
            _ => self.eps_factor,
        }
    }

    /// Adds `Λ ‖z1‖^α ẑ` to `s` (`ra = ‖z1‖^α`).
    #[inline(always)]
    fn add_nonlinear_value(&self, m: usize, z1: &[T], rad: Option<&Radial<T>>, ra: T, s: &mut [T]) {
        if let Some(rad) = rad {
            for (j, &x) in z1.iter().enumerate() {
                let c = ra * rad.unit(x);
                if c != T::zero() {
                    self.add_lambda_column(m, j, c, s);
                }
            }
        }
    }

    /// The (regularised) derivative coefficient `D_ij` of `∂ψ_i/∂z1_j`.
    #[inline(always)]
    fn dpsi(&self, f: T, zi: T, zj: T, diag: bool) -> T {
        match self.form {
            JacobianForm::Exact => {
                let d = if diag { T::one() } else { T::zero() };
                f * (d + (self.alpha - T::one()) * zi * zj)
            }
            JacobianForm::Paper => {
                if diag {
                    self.alpha * f
                } else {
                    T::zero()
                }
            }
        }
    }
}

fn initial_norm<T: Real>(
    initial: InitialState<'_, T>,
    n: usize,
    k: usize,
) -> Result<T, SurfaceError> {
    match initial {
        InitialState::Z(z) => {
            if z.len() != n {
                return Err(SurfaceError::InitialStateLength {
                    got: z.len(),
                    n,
                    n_minus_m: k,
                });
            }
            check_slice("z(0)", z)?;
            Ok(smc_core::norm(&z[..k]))
        }
        InitialState::Z1(z1) => {
            if z1.len() != k {
                return Err(SurfaceError::InitialStateLength {
                    got: z1.len(),
                    n,
                    n_minus_m: k,
                });
            }
            check_slice("z1(0)", z1)?;
            Ok(smc_core::norm(z1))
        }
        InitialState::Z1Norm(c) => {
            check_scalar("z1_initial_norm", c)?;
            if c < T::zero() {
                return Err(SurfaceError::Negative {
                    param: "z1_initial_norm",
                    value: c.to_f64(),
                });
            }
            Ok(c)
        }
    }
}

impl<T: Real, N: Dim, M: Dim> SlidingSurface<T> for NonlinearSurface<T, N, M>
where
    DefaultAllocator: Allocator<M, N>,
{
    fn state_dim(&self) -> usize {
        self.n.value()
    }

    fn surface_dim(&self) -> usize {
        self.m.value()
    }

    fn unactuated_dim(&self) -> usize {
        self.k
    }

    /// `s` of eq. (10). Panics if `z.len() != n` or `s.len() != m`.
    fn value(&self, z: &[T], s: &mut [T]) {
        let sz = self.sizes();
        let s = &mut s[..sz.m];
        self.linear_terms(sz, z, None, s, None);
        let z1 = &z[..sz.k];
        let rad = Radial::of(z1);
        let ra = match &rad {
            Some(r) => r.norm_pow(&self.alpha_pow),
            None => T::zero(),
        };
        self.add_nonlinear_value(sz.m, z1, rad.as_ref(), ra, s);
    }

    /// `s` and `ṡ = (∂s/∂z) ż = [Υ + ‖z1(0)‖Γ  I] ż + Λ (∂ψ/∂z1) ż1` with
    /// `(∂ψ/∂z1) ż1 = f (ż1 + (α−1) ẑ (ẑᵀ ż1))` (exact form) or `α f ż1` (paper form),
    /// `f = max(‖z1‖, ε)^(α−1)`; the Jacobian is never formed.
    ///
    /// For small fixed sizes (`Const`, n ≤ 8) the evaluation is inlined into the caller (the
    /// controller's hot path: no call, argument checks or register spills around it); larger
    /// or runtime sizes call one out-of-line copy (inlining those measured slower).
    #[inline(always)]
    fn value_and_rate(&self, z: &[T], zdot: &[T], s: &mut [T], sdot: &mut [T]) {
        let small_fixed = N::try_to_usize().is_some_and(|n| n <= 8) && M::try_to_usize().is_some();
        if small_fixed {
            self.value_and_rate_body(self.sizes(), z, zdot, s, sdot)
        } else {
            self.value_and_rate_outlined(z, zdot, s, sdot)
        }
    }

    /// `∂s/∂z = [Υ + ‖z1(0)‖Γ + Λ ∂ψ/∂z1   I]` (column-major m × n), regularised as in the type
    /// docs. Panics if `z.len() != n` or `jac.len() != m·n`.
    fn jacobian(&self, z: &[T], jac: &mut [T]) {
        let k = self.k;
        let mut jv = MatrixViewMut::<T, M, N>::from_slice_generic(jac, self.m, self.n);
        jv.copy_from(&self.lin);
        let z1 = &z[..k];
        let rad = Radial::of(z1);
        let f = self.factor(rad.as_ref());
        let unit = |x: T| match &rad {
            Some(r) => r.unit(x),
            None => T::zero(),
        };
        for j in 0..k {
            let uj = unit(z1[j]);
            for i in 0..k {
                let d = self.dpsi(f, unit(z1[i]), uj, i == j);
                if d != T::zero() {
                    jv.column_mut(j).axpy(d, &self.lambda.column(i), T::one());
                }
            }
        }
    }

    /// `Q = [Υ I]` of eq. (9) (the Γ‖z1(0)‖ term counts as part of φ(z1)).
    fn linear_part(&self, q: &mut [T]) {
        q.copy_from_slice(self.q.as_slice());
    }

    /// `‖z1(0)‖ = ‖z0[..n−m]‖`, exactly as [`NonlinearSurface::new`] computes it from
    /// [`InitialState::Z`] (so a surface reset to the z0 it was built from is bit-identical).
    /// A `z0` of the wrong length or with non-finite entries leaves the surface unchanged.
    fn reset_initial_state(&mut self, z0: &[T]) {
        let _ = self.set_initial_state(InitialState::Z(z0));
    }
}

#[cfg(feature = "std")]
impl<T: Real, N: Dim, M: Dim> NonlinearSurface<T, N, M>
where
    DefaultAllocator: Allocator<M, N>,
{
    /// The same surface with runtime (`Dyn`) dimensions.
    pub fn to_dyn(&self) -> NonlinearSurface<T, Dyn, Dyn> {
        let (m, n) = self.q.shape();
        let cp = |x: &OMatrix<T, M, N>| nalgebra::DMatrix::from_fn(m, n, |i, j| x[(i, j)]);
        NonlinearSurface::<T, Dyn, Dyn> {
            n: Dyn(n),
            m: Dyn(m),
            k: self.k,
            q: cp(&self.q),
            lin: cp(&self.lin),
            lambda: cp(&self.lambda),
            gamma: cp(&self.gamma),
            alpha: self.alpha,
            alpha_pow: self.alpha_pow,
            z1_0_norm: self.z1_0_norm,
            eps: self.eps,
            eps_factor: self.eps_factor,
            form: self.form,
        }
    }
}

/// The Duffing–Holmes surface of the paper's example 1 (n = 2, m = 1).
pub type DuffingSurface<T> = NonlinearSurface<T, Const<2>, Const<1>>;
/// The Lorenz surface of the paper's example 2 (n = 3, m = 2).
pub type LorenzSurface<T> = NonlinearSurface<T, Const<3>, Const<2>>;

impl<T: Real> NonlinearSurface<T, Const<2>, Const<1>> {
    /// The paper's Duffing–Holmes surface (Section IV, example 1): `Q = [0.52 1]`
    /// (Υ = 0.52), Λ = 5.2, Γ = 8.0, α = 0.85, with `‖z1(0)‖` from `z0` (the paper uses
    /// `z0 = [1, −5]`). Fixed-size (`Const<2>, Const<1>`), so it works without `std`; call
    /// [`NonlinearSurface::to_dyn`] for a runtime-sized copy. Exact Jacobian form (identical to
    /// the paper's for this n − m = 1).
    ///
    /// # Errors
    /// [`SurfaceError::NonFinite`] for a non-finite `z0`.
    pub fn paper_duffing(z0: [T; 2]) -> Result<Self, SurfaceError> {
        let u = nalgebra::SMatrix::<T, 1, 1>::new(T::lit(0.52));
        let l = nalgebra::SMatrix::<T, 1, 1>::new(T::lit(5.2));
        let g = nalgebra::SMatrix::<T, 1, 1>::new(T::lit(8.0));
        Self::new(&u, &l, &g, T::lit(0.85), InitialState::Z(&z0))
    }
}

impl<T: Real> NonlinearSurface<T, Const<3>, Const<2>> {
    /// The paper's Lorenz surface (Section IV, example 2):
    /// `Q = [[1.05, 1, 0], [−0.25, 0, 1]]` (Υ = [1.05; −0.25]), Λ = [0.1; 1],
    /// Γ = [0.02; 0.2], α = 0.75, with `‖z1(0)‖` from `z0` (the paper uses `z0 = [2, 4, −5]`).
    /// Fixed-size (`Const<3>, Const<2>`); exact Jacobian form (identical to the paper's for
    /// this n − m = 1).
    ///
    /// # Errors
    /// [`SurfaceError::NonFinite`] for a non-finite `z0`.
    pub fn paper_lorenz(z0: [T; 3]) -> Result<Self, SurfaceError> {
        let u = nalgebra::SMatrix::<T, 2, 1>::new(T::lit(1.05), T::lit(-0.25));
        let l = nalgebra::SMatrix::<T, 2, 1>::new(T::lit(0.1), T::lit(1.0));
        let g = nalgebra::SMatrix::<T, 2, 1>::new(T::lit(0.02), T::lit(0.2));
        Self::new(&u, &l, &g, T::lit(0.75), InitialState::Z(&z0))
    }
}
