//! The equivalent-control controller of eq. (26): a surface, a nominal model and a reaching law.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimDiff, DimMin, DimSub, OMatrix, OVector, U1};
use smc_core::{
    ControlOutput, Controller, ControllerFault, FilippovStructure, ModelDims, NominalModel, Real,
    SlidingSurface, StateLabel,
};

use crate::error::{positive, ControlError};
use crate::implicit::Discretisation;
use crate::law::{LawContext, ReachingLaw};

/// How the controller keeps the integral state σ (or `v`) from winding up under saturation
/// (serde: kebab-case, `"none"`, `"conditional-integration"`).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AntiWindup {
    /// Integrate σ regardless of saturation.
    None,
    /// Conditional integration (clamping): when at least one input saturates and the current
    /// `σ̇` would drive a saturated input further into saturation — `sgn(u_i) · [(QB*)⁻¹ σ̇]_i
    /// > 0` for some saturated `i`, since `∂u/∂σ = (QB*)⁻¹` — the whole `σ̇` is set to 0.
    #[default]
    ConditionalIntegration,
}

/// Actuator saturation `|u_i| ≤ u_max` (not in the paper).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saturation {
    /// The bound `u_max > 0` on every input.
    pub u_max: f64,
    /// The anti-windup rule for the law's integral state (serde: optional, default
    /// [`AntiWindup::ConditionalIntegration`]).
    #[cfg_attr(feature = "serde", serde(default))]
    pub anti_windup: AntiWindup,
    /// When `true`, the adaptive gains (κ̂, α) are frozen (`ẇ = 0`) while any input saturates:
    /// the gain cannot help while the actuator is at its limit (serde: optional, default
    /// `true`, as [`Saturation::new`]).
    #[cfg_attr(feature = "serde", serde(default = "default_true"))]
    pub freeze_adaptation: bool,
}

#[cfg(feature = "serde")]
fn default_true() -> bool {
    true
}

impl Saturation {
    /// `|u_i| ≤ u_max` with conditional integration of σ and frozen adaptation.
    pub fn new(u_max: f64) -> Self {
        Self {
            u_max,
            anti_windup: AntiWindup::ConditionalIntegration,
            freeze_adaptation: true,
        }
    }
}

/// Construction options of [`SlidingModeController`] (serde: every field optional, defaults as
/// [`ControllerOptions::default`]).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerOptions {
    /// Largest admissible 2-norm condition number of `QB*` (default `1e8`): checked at
    /// construction, and at every evaluation when the model's `B*(t, z)` is state-dependent
    /// ([`NominalModel::constant_input`] `= false`), where exceeding it is a
    /// [`ControllerFault::IllConditioned`].
    pub max_condition: f64,
    /// Relative tolerance for the zero z1 rows of `B*`: `|B*_ij| ≤ tol · max|B*|` for
    /// `i < n − m` (default `1e-9`; never below `16 ε` of the scalar type). Checked at
    /// construction, and at every evaluation for a state-dependent `B*(t, z)`.
    pub regular_form_tol: f64,
    /// Actuator saturation; `None` (default) is the paper's unsaturated law.
    pub saturation: Option<Saturation>,
    /// Floor on the smallest singular value of `QB*(t, z)` for a state-dependent `B*(t, z)`
    /// (default `0`: only the condition number is checked). The condition number is scale-free
    /// (always 1 for m = 1), so a gain that fades towards zero, making `(QB*)⁻¹` of eq. (26)
    /// blow up, is caught only by this floor: `σ_min < min_singular_value` is a
    /// [`ControllerFault::IllConditioned`]. Not used for a constant `B*`.
    pub min_singular_value: f64,
    /// How the reaching law is discretised in the sampled-data mode (default
    /// [`Discretisation::Explicit`], the continuous law advanced by explicit Euler). With
    /// [`Discretisation::Implicit`] every [`Controller::compute`] is one backward-Euler sample
    /// of the given period (sampled-data mode only; see [`SlidingModeController`]).
    pub discretisation: Discretisation,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            max_condition: 1e8,
            regular_form_tol: 1e-9,
            saturation: None,
            min_singular_value: 0.0,
            discretisation: Discretisation::Explicit,
        }
    }
}

/// State of the implicit discretisation ([`Discretisation::Implicit`]).
struct Implicit<T: Real, M: Dim>
where
    DefaultAllocator: Allocator<M>,
{
    /// The sample period.
    ts: T,
    /// `r̄`, the realised reaching term under saturation.
    rbar: OVector<T, M>,
    /// `s̄⁺`, the end-of-sample prediction under the realised input.
    snext: OVector<T, M>,
}

/// The equivalent-control sliding-mode controller of eq. (26), for any surface, nominal model
/// and reaching law:
///
/// ```text
/// u = −(QB*)⁻¹ [ ṡ_drift + r(s, w) ],     ṡ_drift = (∂s/∂z) a(t, z),   a = A* z + B* f(z, t)
/// ```
///
/// `ṡ_drift` comes from [`SlidingSurface::value_and_rate`] with `ż = a` (the exact Jacobian of
/// whatever surface is plugged in; for the paper's surface and `n − m = 1` this equals the
/// bracket `QA*z + QB*f + (Λα‖z1‖^(α−1) + Γ‖z1(0)‖)A1*z` of eq. (26)). Because the nonlinear
/// part of the surface acts on z1 only and the z1 rows of `B*` are zero (checked at
/// construction), `(∂s/∂z) B* = Q B*` is constant; `(QB*)⁻¹` and its spectral norm `‖QB*‖₂`
/// are computed once. On the true plant `ż = a + B*(u + d)` the loop is `ṡ = −r + QB* d`
/// (eq. 32 for the paper's law).
///
/// **State-dependent input gain.** When the model reports
/// [`NominalModel::constant_input`] `= false` (decided once, at construction), every evaluation
/// forms `B*(t, z)` ([`NominalModel::input_matrix_at`]), checks that its z1 rows vanish, forms
/// `QB*(t, z) = Q2 B2(t, z)` (`= B2(t, z)` for `Q = [Υ I]`: φ depends on z1 only and the z1
/// rows of `B*` are zero, so `(∂s/∂z) B* = Q B*` still holds pointwise), computes its singular
/// values (one-sided Jacobi) and inverse (Gauss–Jordan, partial pivoting) on preallocated
/// scratch, checks `cond₂ ≤ max_condition`, and gives the law the current `‖QB*(t, z)‖₂`
/// (eq. 26 and 28 with the current value). Then `ṡ = −r + QB*(t, z) d` on the true plant.
/// A failed check is a [`ControllerFault`] reported by [`Controller::fault`] (u is NaN for
/// that evaluation), not a panic. The constant case runs the same code as before: the
/// per-evaluation work sits in a separate function entered only for state-dependent models.
///
/// `N`, `M` are nalgebra dimensions (`Const<K>` or `Dyn`); one implementation serves both.
/// Evaluation allocates nothing.
pub struct SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
{
    surface: S,
    model: Nm,
    law: R,
    qb: OMatrix<T, M, M>,
    qb_inv: OMatrix<T, M, M>,
    /// Which body [`Controller::compute`] runs, decided at construction.
    path: Path,
    /// `path == Path::ConstantIdentity`, the first test of [`Controller::compute`].
    identity_path: bool,
    ctx: LawContext<T>,
    condition: f64,
    saturation: Option<(T, Saturation)>,
    /// Per-evaluation scratch of a state-dependent `B*(t, z)`; `None` for a constant `B*`.
    varying: Option<VaryingGain<T, N, M>>,
    /// The fault of the latest evaluation (state-dependent `B*` only).
    fault: Option<ControllerFault>,
    /// The implicit discretisation; `None` for the explicit (default) one.
    implicit: Option<Implicit<T, M>>,
    a: OVector<T, N>,
    sdot: OVector<T, M>,
    r: OVector<T, M>,
    p: OVector<T, M>,
}

impl<T, S, Nm, R, N, M> SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    S: SlidingSurface<T>,
    Nm: NominalModel<T> + ModelDims<N = N, M = M>,
    R: ReachingLaw<T>,
    N: Dim,
    M: Dim + DimMin<M, Output = M> + DimSub<U1>,
    DefaultAllocator: Allocator<N>
        + Allocator<M>
        + Allocator<M, M>
        + Allocator<M, N>
        + Allocator<N, M>
        + Allocator<DimDiff<M, U1>>,
{
    /// Builds the controller of eq. (26) with [`ControllerOptions::default`]; the dimension
    /// types `N`, `M` are the model's ([`ModelDims`]).
    pub fn new(surface: S, model: Nm, law: R) -> Result<Self, ControlError> {
        Self::with_options(surface, model, law, ControllerOptions::default())
    }

    /// Builds the controller of eq. (26) with the given options; `N`, `M` are the model's
    /// ([`ModelDims`]). The checks are those of [`SlidingModeController::with_dims`].
    pub fn with_options(
        surface: S,
        model: Nm,
        law: R,
        options: ControllerOptions,
    ) -> Result<Self, ControlError> {
        Self::with_dims(surface, model, law, options)
    }
}

impl<T, S, Nm, R, N, M> SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    S: SlidingSurface<T>,
    Nm: NominalModel<T>,
    R: ReachingLaw<T>,
    N: Dim,
    M: Dim + DimMin<M, Output = M> + DimSub<U1>,
    DefaultAllocator: Allocator<N>
        + Allocator<M>
        + Allocator<M, M>
        + Allocator<M, N>
        + Allocator<N, M>
        + Allocator<DimDiff<M, U1>>,
{
    /// Builds the controller of eq. (26) with explicitly chosen dimension types `N`, `M` (for a
    /// model that does not implement [`ModelDims`]). Checks, with errors carrying the numbers:
    /// the dimensions of the surface, the model, the law and `N`, `M` agree (`1 ≤ m ≤ n`); `Q`
    /// and `B*` are finite; the z1 rows of `B*` vanish (regular form, eq. 7); `QB*` is
    /// invertible with 2-norm condition number `≤ max_condition`; `u_max > 0`;
    /// `min_singular_value ≥ 0`. For a state-dependent model these checks apply to `B*` at its
    /// reference point ([`NominalModel::input_matrix`]) and are repeated at every evaluation.
    pub fn with_dims(
        surface: S,
        model: Nm,
        law: R,
        options: ControllerOptions,
    ) -> Result<Self, ControlError> {
        let (n, m) = check_dims::<T, N, M>(&surface, &model, &law)?;
        let nd = N::from_usize(n);
        let md = M::from_usize(m);

        // Q (m×n) and B* (n×m), column-major, design time only.
        let mut qbuf = OMatrix::<T, M, N>::zeros_generic(md, nd);
        surface.linear_part(qbuf.as_mut_slice());
        let mut bbuf = OMatrix::<T, N, M>::zeros_generic(nd, md);
        model.input_matrix(bbuf.as_mut_slice());
        check_finite("Q", qbuf.as_slice(), m)?;
        let scale = check_finite("B*", bbuf.as_slice(), n)?;
        check_regular_form(&bbuf, n, m, scale, options.regular_form_tol)?;
        let qb: OMatrix<T, M, M> = &qbuf * &bbuf;
        let Inverted {
            inv: qb_inv,
            norm: smax,
            condition,
        } = invert_conditioned(&qb, options.max_condition)?;

        let saturation = match options.saturation {
            Some(sat) => Some((
                crate::error::to_real("u_max", positive("u_max", sat.u_max)?)?,
                sat,
            )),
            None => None,
        };
        let min_sigma =
            crate::error::non_negative("min_singular_value", options.min_singular_value)?;
        let varying = if model.constant_input() {
            None
        } else {
            let q2 = OMatrix::<T, M, M>::from_fn_generic(md, md, |i, j| qbuf[(i, n - m + j)]);
            let q2_identity = is_identity(&q2);
            let eps = T::default_epsilon().to_f64();
            Some(VaryingGain {
                bstar: bbuf,
                q2,
                q2_identity,
                qb_new: OMatrix::<T, M, M>::zeros_generic(md, md),
                inv_new: OMatrix::<T, M, M>::zeros_generic(md, md),
                work: OMatrix::<T, M, M>::zeros_generic(md, md),
                max_condition: options.max_condition,
                min_sigma,
                regular_rel_tol: options.regular_form_tol.max(16.0 * eps),
            })
        };
        // never for a state-dependent B*: the u = −(ṡ_drift + r) shortcut reads no inverse
        let qb_inv_identity = varying.is_none() && is_identity(&qb_inv);
        let implicit = match options.discretisation {
            Discretisation::Explicit => None,
            Discretisation::Implicit { sample_period } => {
                let ts = positive("sample_period", sample_period)?;
                if !law.supports_implicit() {
                    return Err(ControlError::implicit_unsupported(law.name()));
                }
                Some(Implicit {
                    ts: crate::error::to_real("sample_period", ts)?,
                    rbar: OVector::<T, M>::zeros_generic(md, U1),
                    snext: OVector::<T, M>::zeros_generic(md, U1),
                })
            }
        };
        let path = Path::new(qb_inv_identity, varying.is_some(), implicit.is_some());
        Ok(Self {
            surface,
            model,
            law,
            qb,
            qb_inv,
            path,
            identity_path: path == Path::ConstantIdentity,
            ctx: LawContext { qb_norm: smax },
            condition,
            saturation,
            varying,
            fault: None,
            implicit,
            a: OVector::<T, N>::zeros_generic(nd, U1),
            sdot: OVector::<T, M>::zeros_generic(md, U1),
            r: OVector::<T, M>::zeros_generic(md, U1),
            p: OVector::<T, M>::zeros_generic(md, U1),
        })
    }
}

/// `(n, m)` after checking that surface, model, law and the dimension types agree and
/// `1 ≤ m ≤ n`.
fn check_dims<T: Real, N: Dim, M: Dim>(
    surface: &impl SlidingSurface<T>,
    model: &impl NominalModel<T>,
    law: &impl ReachingLaw<T>,
) -> Result<(usize, usize), ControlError> {
    let n = surface.state_dim();
    let m = surface.surface_dim();
    let mismatch = |what, expected, found| {
        if expected == found {
            Ok(())
        } else {
            Err(ControlError::DimensionMismatch {
                what,
                expected,
                found,
            })
        }
    };
    if m == 0 || m > n {
        return Err(ControlError::DimensionMismatch {
            what: "surface_dim m (need 1 <= m <= n = state_dim)",
            expected: n,
            found: m,
        });
    }
    mismatch("surface unactuated_dim", n - m, surface.unactuated_dim())?;
    mismatch("model state_dim", n, model.state_dim())?;
    mismatch("model input_dim", m, model.input_dim())?;
    mismatch("law dim", m, law.dim())?;
    if let Some(k) = N::try_to_usize() {
        mismatch("state dimension type N", k, n)?;
    }
    if let Some(k) = M::try_to_usize() {
        mismatch("input dimension type M", k, m)?;
    }
    Ok((n, m))
}

/// Checks a column-major matrix with `rows` rows is finite; returns its largest absolute entry.
fn check_finite<T: Real>(what: &'static str, data: &[T], rows: usize) -> Result<f64, ControlError> {
    let mut scale = 0.0f64;
    for (k, v) in data.iter().enumerate() {
        if !v.is_finite() {
            return Err(ControlError::NonFinite {
                what,
                row: k % rows,
                col: k / rows,
                value: v.to_f64(),
            });
        }
        scale = scale.max(v.to_f64().abs());
    }
    Ok(scale)
}

/// The regular form of eq. (7): the first n − m rows of `B*` vanish up to
/// `max(regular_form_tol, 16 ε) · max|B*|`.
fn check_regular_form<T: Real, N: Dim, M: Dim>(
    b: &OMatrix<T, N, M>,
    n: usize,
    m: usize,
    scale: f64,
    regular_form_tol: f64,
) -> Result<(), ControlError>
where
    DefaultAllocator: Allocator<N, M>,
{
    let eps = T::default_epsilon().to_f64();
    let rel = positive("regular_form_tol", regular_form_tol)?.max(16.0 * eps);
    let tol = rel * scale;
    for j in 0..m {
        for i in 0..n - m {
            let v = b[(i, j)].to_f64();
            if f64::abs(v) > tol {
                return Err(ControlError::NotRegularForm {
                    row: i,
                    col: j,
                    value: v,
                    tolerance: tol,
                    scale,
                });
            }
        }
    }
    Ok(())
}

/// `(QB*)⁻¹` with `‖QB*‖₂` and `cond₂(QB*)`.
struct Inverted<T: Real, M: Dim>
where
    DefaultAllocator: Allocator<M, M>,
{
    inv: OMatrix<T, M, M>,
    norm: T,
    condition: f64,
}

/// `((QB*)⁻¹, ‖QB*‖₂, cond₂(QB*))`, or [`ControlError::IllConditioned`] when the condition
/// number exceeds `max_condition` (or the inverse is not finite).
fn invert_conditioned<T: Real, M>(
    qb: &OMatrix<T, M, M>,
    max_condition: f64,
) -> Result<Inverted<T, M>, ControlError>
where
    M: Dim + DimMin<M, Output = M> + DimSub<U1>,
    DefaultAllocator: Allocator<M> + Allocator<M, M> + Allocator<DimDiff<M, U1>>,
{
    let threshold = positive("max_condition", max_condition)?;
    let sv = qb.clone().singular_values();
    let mut smax = T::zero();
    let mut smin = T::max_value().unwrap_or_else(|| T::lit(f64::MAX));
    for &x in sv.iter() {
        if x > smax {
            smax = x;
        }
        if x < smin {
            smin = x;
        }
    }
    let (smax_f, smin_f) = (smax.to_f64(), smin.to_f64());
    let condition = if smin_f > 0.0 {
        smax_f / smin_f
    } else {
        f64::INFINITY
    };
    let ill = ControlError::IllConditioned {
        condition,
        threshold,
        sigma_max: smax_f,
        sigma_min: smin_f,
    };
    if condition.is_nan() || condition > threshold {
        return Err(ill);
    }
    match qb.clone().try_inverse() {
        Some(inv) if inv.iter().all(|x| x.is_finite()) => Ok(Inverted {
            inv,
            norm: smax,
            condition,
        }),
        _ => Err(ill),
    }
}

/// The body [`Controller::compute`] runs, fixed at construction. The constant-`B*` explicit
/// cases are separate monomorphisations of [`SlidingModeController::compute_into`] (the
/// `(QB*)⁻¹ = I` shortcut a const parameter), so the hot path of a constant `B*` tests one
/// construction-time value, as it did before the state-dependent gain and the implicit
/// discretisation existed (then: `(QB*)⁻¹ = I` inside the body).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Path {
    /// Constant `B*`, explicit law, `(QB*)⁻¹ = I` exactly (both of the paper's examples):
    /// `u = −(ṡ_drift + r)`.
    ConstantIdentity,
    /// Constant `B*`, explicit law, `u = −(QB*)⁻¹(ṡ_drift + r)`.
    Constant,
    /// State-dependent `B*(t, z)`, explicit law: the per-evaluation update first.
    Varying,
    /// The implicit discretisation (constant or state-dependent `B*`).
    Implicit,
}

impl Path {
    fn new(qb_inv_identity: bool, varying: bool, implicit: bool) -> Self {
        if implicit {
            Path::Implicit
        } else if varying {
            Path::Varying
        } else if qb_inv_identity {
            Path::ConstantIdentity
        } else {
            Path::Constant
        }
    }
}

/// `true` when `a` is exactly the identity.
fn is_identity<T: Real, M: Dim>(a: &OMatrix<T, M, M>) -> bool
where
    DefaultAllocator: Allocator<M, M>,
{
    let m = a.nrows();
    (0..m).all(|i| (0..m).all(|j| a[(i, j)] == if i == j { T::one() } else { T::zero() }))
}

/// Scratch and settings for a state-dependent `B*(t, z)`, all allocated at construction.
struct VaryingGain<T: Real, N: Dim, M: Dim>
where
    DefaultAllocator: Allocator<N, M> + Allocator<M, M>,
{
    /// `B*(t, z)` of the current evaluation (n×m).
    bstar: OMatrix<T, N, M>,
    /// The z2 block `Q2` of `Q = [Q1 Q2]` (`I` for the paper's `Q = [Υ I]`).
    q2: OMatrix<T, M, M>,
    q2_identity: bool,
    /// `QB*(t, z)` and its inverse being formed (stored only when valid).
    qb_new: OMatrix<T, M, M>,
    inv_new: OMatrix<T, M, M>,
    /// Working copy for the singular values and the inversion.
    work: OMatrix<T, M, M>,
    max_condition: f64,
    /// `min_singular_value` of the options.
    min_sigma: f64,
    /// `max(regular_form_tol, 16 ε)`.
    regular_rel_tol: f64,
}

/// Sweeps of the one-sided Jacobi iteration before giving up (quadratic convergence: a handful
/// suffice for the small m of a controller).
const JACOBI_MAX_SWEEPS: usize = 40;

/// `(σ_max, σ_min)` of the square matrix `a` by one-sided (Hestenes) Jacobi rotations of its
/// columns, in place (`a` is overwritten by `U Σ`). No allocation; high relative accuracy.
fn extreme_singular_values<T: Real, M: Dim>(a: &mut OMatrix<T, M, M>) -> (T, T)
where
    DefaultAllocator: Allocator<M, M>,
{
    let m = a.nrows();
    let eps = T::default_epsilon();
    let (one, two) = (T::one(), T::lit(2.0));
    for _ in 0..JACOBI_MAX_SWEEPS {
        let mut rotated = false;
        for p in 0..m {
            for q in (p + 1)..m {
                let (mut alpha, mut beta, mut gamma) = (T::zero(), T::zero(), T::zero());
                for i in 0..m {
                    let (x, y) = (a[(i, p)], a[(i, q)]);
                    alpha += x * x;
                    beta += y * y;
                    gamma += x * y;
                }
                if !(gamma.abs() > eps * (alpha * beta).sqrt()) {
                    continue;
                }
                rotated = true;
                // tan θ, the smaller root of t² + 2ζt − 1 = 0: the rotated columns are orthogonal
                let zeta = (beta - alpha) / (two * gamma);
                let root = (one + zeta * zeta).sqrt();
                let tan = if !root.is_finite() {
                    one / (two * zeta)
                } else if zeta >= T::zero() {
                    one / (zeta + root)
                } else {
                    -one / (root - zeta)
                };
                let c = one / (one + tan * tan).sqrt();
                let sn = c * tan;
                for i in 0..m {
                    let (x, y) = (a[(i, p)], a[(i, q)]);
                    a[(i, p)] = c * x - sn * y;
                    a[(i, q)] = sn * x + c * y;
                }
            }
        }
        if !rotated {
            break;
        }
    }
    let mut smax = T::zero();
    let mut smin = T::max_value().unwrap_or_else(|| T::lit(f64::MAX));
    for j in 0..m {
        let mut acc = T::zero();
        for i in 0..m {
            acc += a[(i, j)] * a[(i, j)];
        }
        let sj = acc.sqrt();
        if sj > smax {
            smax = sj;
        }
        if sj < smin {
            smin = sj;
        }
    }
    (smax, smin)
}

/// `inv ← a⁻¹` by Gauss–Jordan elimination with partial pivoting; `a` is destroyed. `false`
/// when a pivot vanishes or the result is not finite. No allocation.
fn gauss_jordan_inverse<T: Real, M: Dim>(
    a: &mut OMatrix<T, M, M>,
    inv: &mut OMatrix<T, M, M>,
) -> bool
where
    DefaultAllocator: Allocator<M, M>,
{
    let m = a.nrows();
    inv.fill_with_identity();
    for k in 0..m {
        let (mut p, mut best) = (k, a[(k, k)].abs());
        for r in (k + 1)..m {
            let v = a[(r, k)].abs();
            if v > best {
                p = r;
                best = v;
            }
        }
        if !(best > T::zero()) {
            return false;
        }
        if p != k {
            a.swap_rows(p, k);
            inv.swap_rows(p, k);
        }
        let ip = T::one() / a[(k, k)];
        for j in 0..m {
            a[(k, j)] *= ip;
            inv[(k, j)] *= ip;
        }
        for r in 0..m {
            let f = a[(r, k)];
            if r == k || f == T::zero() {
                continue;
            }
            for j in 0..m {
                let (akj, ikj) = (a[(k, j)], inv[(k, j)]);
                a[(r, j)] -= f * akj;
                inv[(r, j)] -= f * ikj;
            }
        }
    }
    inv.iter().all(|x| x.is_finite())
}

impl<T, S, Nm, R, N, M> SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
{
    /// `Q B*` (m×m): computed at construction for a constant `B*`; for a state-dependent
    /// `B*(t, z)`, `QB*(t, z)` of the latest valid evaluation (at construction: of
    /// [`NominalModel::input_matrix`], the model's reference point).
    pub fn qb(&self) -> &OMatrix<T, M, M> {
        &self.qb
    }
    /// `(Q B*)⁻¹` (eq. 26), as [`SlidingModeController::qb`]: constant, or of the latest valid
    /// evaluation.
    pub fn qb_inverse(&self) -> &OMatrix<T, M, M> {
        &self.qb_inv
    }
    /// `‖Q B*‖₂`, the spectral norm (largest singular value) used in eq. (26) and (28):
    /// constant, or `‖QB*(t, z)‖₂` of the latest valid evaluation.
    pub fn qb_norm(&self) -> T {
        self.ctx.qb_norm
    }
    /// The 2-norm condition number `σ_max/σ_min` of `Q B*` (constant, or of the latest valid
    /// evaluation).
    pub fn qb_condition(&self) -> f64 {
        self.condition
    }
    /// `true` when the model's `B*` is constant ([`NominalModel::constant_input`], read at
    /// construction) and `(QB*)⁻¹`, `‖QB*‖` are construction-time values.
    pub fn input_gain_is_constant(&self) -> bool {
        self.varying.is_none()
    }
    /// The sample period of the implicit discretisation, `None` for the explicit one.
    pub fn implicit_sample_period(&self) -> Option<T> {
        self.implicit.as_ref().map(|i| i.ts)
    }
    /// The surface.
    pub fn surface(&self) -> &S {
        &self.surface
    }
    /// The nominal model.
    pub fn model(&self) -> &Nm {
        &self.model
    }
    /// The reaching law.
    pub fn law(&self) -> &R {
        &self.law
    }
}

impl<T, S, Nm, R, N, M> Controller<T> for SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    S: SlidingSurface<T>,
    Nm: NominalModel<T>,
    R: ReachingLaw<T>,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
{
    fn name(&self) -> &'static str {
        self.law.name()
    }
    fn state_dim(&self) -> usize {
        self.a.len()
    }
    fn input_dim(&self) -> usize {
        self.r.len()
    }
    fn memory_dim(&self) -> usize {
        self.law.memory_dim()
    }
    fn init_memory(&self, _t0: T, _z0: &[T], w0: &mut [T]) {
        self.law.init(w0);
    }
    /// Resets the surface's initial-state constant from `z0` (`‖z1(0)‖` of eq. 9, through
    /// [`SlidingSurface::reset_initial_state`]), clears the latest fault and writes the law's
    /// initial memory: the surface is the only owner of `‖z1(0)‖`, and this is the only place
    /// a run's z0 reaches it.
    fn start(&mut self, t0: T, z0: &[T], w0: &mut [T]) {
        self.surface.reset_initial_state(z0);
        self.fault = None;
        self.init_memory(t0, z0, w0);
    }
    // always inlined: this dispatcher of three calls is above the inliner's threshold, and a
    // call to it costs ~30 instructions per evaluation (benches/icount.sh)
    #[inline(always)]
    fn compute(&mut self, t: T, z: &[T], w: &[T], out: ControlOutput<'_, T>) {
        // decided at construction: a constant B* never enters the per-evaluation update. One
        // compare on the paper's path, two on the other constant one: the first test reads a
        // separate bool, because a `match` on `path` (or an `if` chain on it alone) becomes a
        // jump table or a range test, 2–5 instructions more per evaluation (benches/icount.sh)
        if self.identity_path {
            self.compute_into::<true>(t, z, w, out.u, out.s, out.dw);
        } else if self.path == Path::Constant {
            self.compute_into::<false>(t, z, w, out.u, out.s, out.dw);
        } else {
            self.compute_special(t, z, w, out.u, out.s, out.dw);
        }
    }
    fn fault(&self) -> Option<ControllerFault> {
        self.fault
    }
    fn project(&self, w: &mut [T]) {
        self.law.project(w);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        self.law.memory_label(i)
    }
    fn filippov(&self) -> Option<FilippovStructure> {
        self.law.filippov()
    }
    fn compute_on_surface(&mut self, t: T, z: &[T], w: &[T], out: ControlOutput<'_, T>) {
        self.compute_on_surface_into(t, z, w, out.u, out.s, out.dw);
    }
    fn surface_rate(&mut self, z: &[T], zdot: &[T], sdot: &mut [T]) -> bool {
        let m = self.r.len();
        // `r` is scratch here: it receives s(z), which the caller does not need
        self.surface
            .value_and_rate(z, zdot, &mut self.r.as_mut_slice()[..m], &mut sdot[..m]);
        true
    }
}

impl<T, S, Nm, R, N, M> SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    S: SlidingSurface<T>,
    Nm: NominalModel<T>,
    R: ReachingLaw<T>,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M> + Allocator<N, M>,
{
    /// [`Controller::compute`] for [`Path::Varying`] and [`Path::Implicit`].
    #[inline(never)]
    fn compute_special(&mut self, t: T, z: &[T], w: &[T], u: &mut [T], s: &mut [T], dw: &mut [T]) {
        match self.path {
            Path::Implicit => self.compute_implicit(t, z, w, u, s, dw),
            Path::Varying => self.compute_varying(t, z, w, u, s, dw),
            // not reached: `compute` takes these two itself
            Path::ConstantIdentity => self.compute_into::<true>(t, z, w, u, s, dw),
            Path::Constant => self.compute_into::<false>(t, z, w, u, s, dw),
        }
    }

    /// [`Controller::compute`] for a state-dependent `B*(t, z)`: the per-evaluation update of
    /// `QB*`, `(QB*)⁻¹` and `‖QB*‖` ([`SlidingModeController::update_input_gain`]), then the
    /// same body as the constant case. On a fault: s is the surface's value, u is NaN, ẇ = 0.
    #[inline(never)]
    fn compute_varying(&mut self, t: T, z: &[T], w: &[T], u: &mut [T], s: &mut [T], dw: &mut [T]) {
        match self.update_input_gain(t, z) {
            Ok(()) => {
                self.fault = None;
                // (QB*)⁻¹ of a state-dependent B* is never taken as exactly I
                self.compute_into::<false>(t, z, w, u, s, dw);
            }
            Err(f) => {
                self.fault = Some(f);
                self.surface.value(z, s);
                u.fill(T::lit(f64::NAN));
                dw.fill(T::zero());
            }
        }
    }

    /// [`Controller::compute`] under [`Discretisation::Implicit`]: one backward-Euler sample.
    ///
    /// 1. `s`, `ṡ_drift` as in the explicit law (with the per-evaluation `QB*(t, z)` update
    ///    for a state-dependent `B*`);
    /// 2. the law's implicit step ([`ReachingLaw::implicit_step`]) gives `r` and `ẇ`;
    ///    `u = −(QB*)⁻¹(ṡ_drift + r)`;
    /// 3. saturation: `u` is clipped; when any input saturates the realised
    ///    `r̄ = −(QB* u + ṡ_drift)` replaces `r`, and (unless [`AntiWindup::None`]) the law's
    ///    memory is *conditioned* on it ([`ReachingLaw::implicit_condition`], adaptation frozen
    ///    when [`Saturation::freeze_adaptation`]).
    ///
    /// The nominal prediction `ŝ⁺ = s − Ts r` ignores the perturbation: it is the integral
    /// state's job (σ, `v`) to learn it, as in the continuous law. A one-sample-delayed
    /// reconstruction of the perturbation would be unstable under the paper's input-gain
    /// uncertainty (`docs/theory.md`, "Implicit discrete-time laws").
    #[inline(never)]
    fn compute_implicit(&mut self, t: T, z: &[T], w: &[T], u: &mut [T], s: &mut [T], dw: &mut [T]) {
        if self.varying.is_some() {
            match self.update_input_gain(t, z) {
                Ok(()) => self.fault = None,
                Err(f) => {
                    self.fault = Some(f);
                    self.surface.value(z, s);
                    u.fill(T::lit(f64::NAN));
                    dw.fill(T::zero());
                    return;
                }
            }
        }
        let Some(imp) = self.implicit.as_mut() else {
            return;
        };
        let m = self.r.len();
        let ts = imp.ts;
        self.model.drift(t, z, self.a.as_mut_slice());
        let sdot = self.sdot.as_mut_slice();
        self.surface.value_and_rate(z, self.a.as_slice(), s, sdot);
        let r = self.r.as_mut_slice();
        self.law.implicit_step(&self.ctx, ts, s, w, r, dw);
        for i in 0..m {
            let mut acc = T::zero();
            for j in 0..m {
                acc += self.qb_inv[(i, j)] * (sdot[j] + r[j]);
            }
            u[i] = -acc;
        }
        let rbar = imp.rbar.as_mut_slice();
        rbar.copy_from_slice(r);
        if let Some((u_max, sat)) = self.saturation {
            let mut any = false;
            for ui in u.iter_mut() {
                if *ui > u_max {
                    *ui = u_max;
                    any = true;
                } else if *ui < -u_max {
                    *ui = -u_max;
                    any = true;
                }
            }
            if any {
                // r̄ = −(QB* u + ṡ_drift), s̄⁺ = s − Ts r̄
                let snext = imp.snext.as_mut_slice();
                for i in 0..m {
                    let mut acc = T::zero();
                    for j in 0..m {
                        acc += self.qb[(i, j)] * u[j];
                    }
                    rbar[i] = -(acc + sdot[i]);
                    snext[i] = s[i] - ts * rbar[i];
                }
                match sat.anti_windup {
                    AntiWindup::None => {
                        if sat.freeze_adaptation {
                            for k in self.law.adaptation_range() {
                                dw[k] = T::zero();
                            }
                        }
                    }
                    AntiWindup::ConditionalIntegration => self.law.implicit_condition(
                        &self.ctx,
                        ts,
                        s,
                        snext,
                        rbar,
                        !sat.freeze_adaptation,
                        w,
                        dw,
                    ),
                }
            }
        }
    }

    /// [`Controller::compute_on_surface`]: eq. (26) with the law evaluated at `s = 0` exactly
    /// (its continuous terms at their limits, the set-valued integral rate 0), `s` the surface's
    /// actual value. Saturation clips `u` and freezes the adaptive gains as in
    /// [`Controller::compute`]; the anti-windup rule is not applied (on the sliding motion the
    /// integral rate is the caller's equivalent value). Off the hot path (`#[cold]`): only the
    /// event-located sliding integration of `smc-sim` calls it.
    #[cold]
    #[inline(never)]
    fn compute_on_surface_into(
        &mut self,
        t: T,
        z: &[T],
        w: &[T],
        u: &mut [T],
        s: &mut [T],
        dw: &mut [T],
    ) {
        if self.varying.is_some() {
            if let Err(f) = self.update_input_gain(t, z) {
                self.fault = Some(f);
                self.surface.value(z, s);
                u.fill(T::lit(f64::NAN));
                dw.fill(T::zero());
                return;
            }
            self.fault = None;
        }
        let m = self.r.len();
        self.model.drift(t, z, self.a.as_mut_slice());
        let sdot = &mut self.sdot.as_mut_slice()[..m];
        self.surface
            .value_and_rate(z, self.a.as_slice(), &mut s[..m], sdot);
        // the law at s = 0 (`p` is scratch)
        let zero = &mut self.p.as_mut_slice()[..m];
        zero.fill(T::zero());
        let r = &mut self.r.as_mut_slice()[..m];
        self.law.eval(&self.ctx, zero, w, r, dw);
        for (i, ui) in u[..m].iter_mut().enumerate() {
            let mut acc = T::zero();
            for j in 0..m {
                acc += self.qb_inv[(i, j)] * (sdot[j] + r[j]);
            }
            *ui = -acc;
        }
        if let Some((u_max, sat)) = self.saturation {
            let mut any = false;
            for ui in u[..m].iter_mut() {
                if *ui > u_max {
                    *ui = u_max;
                    any = true;
                } else if *ui < -u_max {
                    *ui = -u_max;
                    any = true;
                }
            }
            if any && sat.freeze_adaptation {
                for k in self.law.adaptation_range() {
                    dw[k] = T::zero();
                }
            }
        }
    }

    /// Asks the model whether `(t, z)` is in its domain ([`NominalModel::domain_fault`]), forms
    /// `B*(t, z)`, checks it (finite, z1 rows zero: eq. 7), forms `QB*(t, z) = Q2 B2(t, z)`,
    /// its extreme singular values and the condition check against `max_condition`, then its
    /// inverse; stores `QB*`, `(QB*)⁻¹`, `‖QB*‖₂` (the law's context, eq. 26/28) and `cond₂`.
    /// On an error nothing is stored.
    fn update_input_gain(&mut self, t: T, z: &[T]) -> Result<(), ControllerFault> {
        let Some(vg) = self.varying.as_mut() else {
            return Ok(());
        };
        if let Some(f) = self.model.domain_fault(t, z) {
            return Err(f);
        }
        self.model.input_matrix_at(t, z, vg.bstar.as_mut_slice());
        let (n, m) = vg.bstar.shape();
        let k = n - m;
        let mut scale = T::zero();
        for (idx, &v) in vg.bstar.as_slice().iter().enumerate() {
            if !v.is_finite() {
                return Err(ControllerFault::NonFiniteInputMatrix {
                    row: idx % n,
                    col: idx / n,
                    value: v.to_f64(),
                });
            }
            let a = v.abs();
            if a > scale {
                scale = a;
            }
        }
        let tol = T::lit(vg.regular_rel_tol) * scale;
        for j in 0..m {
            for i in 0..k {
                let v = vg.bstar[(i, j)];
                if v.abs() > tol {
                    return Err(ControllerFault::NotRegularForm {
                        row: i,
                        col: j,
                        value: v.to_f64(),
                        tolerance: tol.to_f64(),
                    });
                }
            }
        }
        // QB* = Q2 B2 (the z1 rows of B* vanish)
        for j in 0..m {
            for i in 0..m {
                vg.qb_new[(i, j)] = if vg.q2_identity {
                    vg.bstar[(k + i, j)]
                } else {
                    let mut acc = T::zero();
                    for l in 0..m {
                        acc += vg.q2[(i, l)] * vg.bstar[(k + l, j)];
                    }
                    acc
                };
            }
        }
        vg.work.copy_from(&vg.qb_new);
        let (smax, smin) = extreme_singular_values(&mut vg.work);
        let (smax_f, smin_f) = (smax.to_f64(), smin.to_f64());
        let condition = if smin_f > 0.0 {
            smax_f / smin_f
        } else {
            f64::INFINITY
        };
        let ill = ControllerFault::IllConditioned {
            condition,
            threshold: vg.max_condition,
            sigma_floor: vg.min_sigma,
            sigma_max: smax_f,
            sigma_min: smin_f,
        };
        if !(condition <= vg.max_condition) || !(smin_f >= vg.min_sigma) {
            return Err(ill);
        }
        vg.work.copy_from(&vg.qb_new);
        if !gauss_jordan_inverse(&mut vg.work, &mut vg.inv_new) {
            return Err(ill);
        }
        self.qb.copy_from(&vg.qb_new);
        self.qb_inv.copy_from(&vg.inv_new);
        self.ctx.qb_norm = smax;
        self.condition = condition;
        Ok(())
    }

    /// The body of [`Controller::compute`], with the outputs as separate `&mut` arguments of a
    /// real (not inlined) call: only then does the compiler know that they do not alias the
    /// controller's own buffers (fields of the `ControlOutput` struct carry no such guarantee,
    /// and the guarantee of arguments is lost when the call is inlined early), so `s` and the
    /// matrices are not stored and reloaded around every partial sum (fewer instructions even
    /// with the call counted; `benches/icount.rs` has the numbers).
    ///
    /// `QB_INV_IDENTITY`: `(QB*)⁻¹ = I` exactly, so `u = −(ṡ_drift + r)` (a const parameter, so
    /// that the test is made once, in [`Controller::compute`]'s dispatch on [`Path`]).
    #[inline(never)]
    fn compute_into<const QB_INV_IDENTITY: bool>(
        &mut self,
        t: T,
        z: &[T],
        w: &[T],
        u: &mut [T],
        s: &mut [T],
        dw: &mut [T],
    ) {
        // m (and the slice lengths below) are compile-time constants when `M` is `Const`, so
        // that the law, inlined here, and the loops below unroll without bounds checks.
        let m = M::try_to_usize().unwrap_or(self.r.len());
        debug_assert_eq!(z.len(), self.a.len());
        debug_assert_eq!(u.len(), m);
        debug_assert_eq!(s.len(), m);
        debug_assert_eq!(w.len(), self.law.memory_dim());
        debug_assert_eq!(dw.len(), self.law.memory_dim());
        let (u, s) = (&mut u[..m], &mut s[..m]);

        // ṡ_drift = (∂s/∂z) a(t, z)
        self.model.drift(t, z, self.a.as_mut_slice());
        let sdot = &mut self.sdot.as_mut_slice()[..m];
        self.surface.value_and_rate(z, self.a.as_slice(), s, sdot);
        let r = &mut self.r.as_mut_slice()[..m];
        self.law.eval(&self.ctx, s, w, r, dw);

        // u = −(QB*)⁻¹ (ṡ_drift + r)
        if QB_INV_IDENTITY {
            // for finite values the same as the product below (0 + 1·x + 0·y = x), without the m²
            // products
            for ((ui, &d), &ri) in u.iter_mut().zip(sdot.iter()).zip(r.iter()) {
                *ui = -(d + ri);
            }
        } else {
            for (i, ui) in u.iter_mut().enumerate() {
                let mut acc = T::zero();
                for j in 0..m {
                    acc += self.qb_inv[(i, j)] * (sdot[j] + r[j]);
                }
                *ui = -acc;
            }
        }

        let Some((u_max, sat)) = self.saturation else {
            return;
        };
        // p_i = sgn(u_i) on saturated channels, 0 elsewhere (reuses the `sdot` buffer).
        let mut any = false;
        for i in 0..m {
            let ui = u[i];
            if ui > u_max {
                u[i] = u_max;
                self.sdot[i] = T::one();
                any = true;
            } else if ui < -u_max {
                u[i] = -u_max;
                self.sdot[i] = -T::one();
                any = true;
            } else {
                self.sdot[i] = T::zero();
            }
        }
        if !any {
            return;
        }
        if let (AntiWindup::ConditionalIntegration, Some(off)) =
            (sat.anti_windup, self.law.integral_offset())
        {
            let mut winds_up = false;
            for i in 0..m {
                if self.sdot[i] == T::zero() {
                    continue;
                }
                let mut acc = T::zero();
                for j in 0..m {
                    acc += self.qb_inv[(i, j)] * dw[off + j];
                }
                self.p[i] = acc;
                if self.sdot[i] * acc > T::zero() {
                    winds_up = true;
                }
            }
            if winds_up {
                for d in dw[off..off + m].iter_mut() {
                    *d = T::zero();
                }
            }
        }
        if sat.freeze_adaptation {
            for k in self.law.adaptation_range() {
                dw[k] = T::zero();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Path;

    /// The dispatch of `compute`: the implicit discretisation takes precedence (it does the
    /// per-evaluation `B*(t, z)` update itself), then a state-dependent `B*` (never the
    /// `(QB*)⁻¹ = I` shortcut), then the two constant bodies.
    #[test]
    fn path_is_chosen_by_discretisation_then_gain_then_identity() {
        for id in [false, true] {
            assert_eq!(Path::new(id, false, true), Path::Implicit);
            assert_eq!(Path::new(id, true, true), Path::Implicit);
            assert_eq!(Path::new(id, true, false), Path::Varying);
        }
        assert_eq!(Path::new(true, false, false), Path::ConstantIdentity);
        assert_eq!(Path::new(false, false, false), Path::Constant);
    }
}
