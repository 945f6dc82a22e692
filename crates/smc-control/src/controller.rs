//! The equivalent-control controller of eq. (26): a surface, a nominal model and a reaching law.

use nalgebra::allocator::Allocator;
use nalgebra::{DefaultAllocator, Dim, DimDiff, DimMin, DimSub, OMatrix, OVector, U1};
use smc_core::{
    ControlOutput, Controller, ModelDims, NominalModel, Real, SlidingSurface, StateLabel,
};

use crate::error::{positive, ControlError};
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
    /// Largest admissible 2-norm condition number of `QB*` (default `1e8`).
    pub max_condition: f64,
    /// Relative tolerance for the zero z1 rows of `B*`: `|B*_ij| ≤ tol · max|B*|` for
    /// `i < n − m` (default `1e-9`; never below `16 ε` of the scalar type).
    pub regular_form_tol: f64,
    /// Actuator saturation; `None` (default) is the paper's unsaturated law.
    pub saturation: Option<Saturation>,
}

impl Default for ControllerOptions {
    fn default() -> Self {
        Self {
            max_condition: 1e8,
            regular_form_tol: 1e-9,
            saturation: None,
        }
    }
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
/// `N`, `M` are nalgebra dimensions (`Const<K>` or `Dyn`); one implementation serves both.
/// Evaluation allocates nothing.
pub struct SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M>,
{
    surface: S,
    model: Nm,
    law: R,
    qb: OMatrix<T, M, M>,
    qb_inv: OMatrix<T, M, M>,
    /// `(QB*)⁻¹ = I` exactly (both of the paper's examples): `u = −(ṡ_drift + r)`.
    qb_inv_identity: bool,
    ctx: LawContext<T>,
    condition: f64,
    saturation: Option<(T, Saturation)>,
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
    /// invertible with 2-norm condition number `≤ max_condition`; `u_max > 0`.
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
        let qb_inv_identity = (0..m)
            .all(|i| (0..m).all(|j| qb_inv[(i, j)] == if i == j { T::one() } else { T::zero() }));
        Ok(Self {
            surface,
            model,
            law,
            qb,
            qb_inv,
            qb_inv_identity,
            ctx: LawContext { qb_norm: smax },
            condition,
            saturation,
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

impl<T, S, Nm, R, N, M> SlidingModeController<T, S, Nm, R, N, M>
where
    T: Real,
    N: Dim,
    M: Dim,
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M>,
{
    /// `Q B*` (m×m), computed at construction.
    pub fn qb(&self) -> &OMatrix<T, M, M> {
        &self.qb
    }
    /// `(Q B*)⁻¹`, computed at construction.
    pub fn qb_inverse(&self) -> &OMatrix<T, M, M> {
        &self.qb_inv
    }
    /// `‖Q B*‖₂`, the spectral norm (largest singular value) used in eq. (26) and (28).
    pub fn qb_norm(&self) -> T {
        self.ctx.qb_norm
    }
    /// The 2-norm condition number `σ_max/σ_min` of `Q B*`.
    pub fn qb_condition(&self) -> f64 {
        self.condition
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
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M>,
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
    fn compute(&mut self, t: T, z: &[T], w: &[T], out: ControlOutput<'_, T>) {
        self.compute_into(t, z, w, out.u, out.s, out.dw);
    }
    fn project(&self, w: &mut [T]) {
        self.law.project(w);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        self.law.memory_label(i)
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
    DefaultAllocator: Allocator<N> + Allocator<M> + Allocator<M, M>,
{
    /// The body of [`Controller::compute`], with the outputs as separate `&mut` arguments of a
    /// real (not inlined) call: only then does the compiler know that they do not alias the
    /// controller's own buffers (fields of the `ControlOutput` struct carry no such guarantee,
    /// and the guarantee of arguments is lost when the call is inlined early), so `s` and the
    /// matrices are not stored and reloaded around every partial sum (fewer instructions even
    /// with the call counted; `benches/icount.rs` has the numbers).
    #[inline(never)]
    fn compute_into(&mut self, t: T, z: &[T], w: &[T], u: &mut [T], s: &mut [T], dw: &mut [T]) {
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
        if self.qb_inv_identity {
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
