//! The reaching-law interface: the swappable part of `u = −(QB*)⁻¹ [ṡ_drift + r(s, w)]`.

use core::ops::Range;
use smc_core::{Real, StateLabel};

/// What a reaching law may know about the controller it is bound into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawContext<T> {
    /// `‖QB*‖₂`, the spectral norm (largest singular value) of `Q B*`, computed once at
    /// construction. It scales the adaptive term of eq. (26) and the adaptation rate of eq. (28).
    pub qb_norm: T,
}

/// A reaching law `r(s, w)` with its own memory `w`, as it enters eq. (26):
/// `u = −(QB*)⁻¹ [ṡ_drift + r]`, so that on the nominal model `ṡ = −r` and on the true plant
/// `ṡ = −r + QB* d` (eq. 32).
///
/// Contract:
/// * [`ReachingLaw::eval`] depends only on its arguments (RK stages are trial points); it writes
///   `r` (length [`ReachingLaw::dim`]) and `ẇ` (length [`ReachingLaw::memory_dim`]) and never
///   mutates `w`. `&mut self` is for preallocated scratch only; it must not allocate.
/// * If [`ReachingLaw::integral_offset`] returns `Some(o)`, then `w[o..o + m]` is an integral
///   state entering `r` as `−w[o..o+m]` (the σ of eq. 26, the `v` of the super-twisting
///   algorithm). The controller's anti-windup rule relies on exactly this.
/// * [`ReachingLaw::adaptation_range`] names the adaptive gains (κ̂, α), which a saturated
///   controller may freeze.
pub trait ReachingLaw<T: Real> {
    /// A short name for reports (`"paper-asta"`, `"sta"`, …).
    fn name(&self) -> &'static str;
    /// m, the length of `s` and `r`.
    fn dim(&self) -> usize;
    /// Length of the law's memory `w` (0 for memoryless laws).
    fn memory_dim(&self) -> usize;
    /// Initial memory (`σ(0) = 0`, `κ̂(0)`, …) into `w0`.
    fn init(&self, w0: &mut [T]);
    /// Evaluates `r(s, w)` into `r` and `ẇ` into `dw`.
    fn eval(&mut self, ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]);
    /// Keeps `w` admissible after an accepted step (e.g. `κ̂ ≤ κ̂_max`). Default: nothing.
    fn project(&self, _w: &mut [T]) {}
    /// Label of memory component `i` (0-based).
    fn memory_label(&self, i: usize) -> StateLabel;
    /// Offset of the integral state that enters `r` as `−w[o..o+m]`, if any (see the trait docs).
    fn integral_offset(&self) -> Option<usize> {
        None
    }
    /// Index range of the adaptive gains in `w` (empty by default).
    fn adaptation_range(&self) -> Range<usize> {
        0..0
    }
    /// Whether the law has an implicit (backward-Euler) discretisation,
    /// [`ReachingLaw::implicit_step`] (default `false`).
    fn supports_implicit(&self) -> bool {
        false
    }
    /// One implicit sample of period `ts` (see [`crate::implicit`] and `docs/theory.md`): from
    /// the measured `s = s_k` and the memory `w = w_k`, solves the generalised equation of the
    /// set-valued sign for the nominal prediction `ŝ⁺ = s − ts r` and writes the reaching term
    /// `r` (for eq. 26's `u = −(QB*)⁻¹[ṡ_drift + r]`) and `ẇ` such that `w + ts ẇ` is the
    /// backward-Euler memory `w_{k+1}`. Allocation-free; the default writes nothing and is
    /// never called when [`ReachingLaw::supports_implicit`] is `false`.
    #[allow(clippy::too_many_arguments)]
    fn implicit_step(
        &mut self,
        _ctx: &LawContext<T>,
        _ts: T,
        _s: &[T],
        _w: &[T],
        _r: &mut [T],
        _dw: &mut [T],
    ) {
    }
    /// Conditioning of an implicit sample whose reaching term could not be applied (actuator
    /// saturation): given the realised reaching term `r_bar` and the predicted end-of-sample
    /// `s_next = s − ts r̄` it produces, writes the `ẇ` of the memory that is
    /// consistent with it — the integral state for which the law, evaluated at `s_next`, gives
    /// exactly `r_bar` (Hanus-style conditioning), the adaptive gains advanced with `s_next`
    /// when `adapt`, frozen otherwise. Default: nothing (memoryless laws).
    #[allow(clippy::too_many_arguments)]
    fn implicit_condition(
        &mut self,
        _ctx: &LawContext<T>,
        _ts: T,
        _s: &[T],
        _s_next: &[T],
        _r_bar: &[T],
        _adapt: bool,
        _w: &[T],
        _dw: &mut [T],
    ) {
    }
}

/// Forwarding impl so that a scenario file can pick a law at run time (`Box<dyn ReachingLaw>`).
#[cfg(feature = "std")]
impl<T: Real, L: ReachingLaw<T> + ?Sized> ReachingLaw<T> for std::boxed::Box<L> {
    fn name(&self) -> &'static str {
        (**self).name()
    }
    fn dim(&self) -> usize {
        (**self).dim()
    }
    fn memory_dim(&self) -> usize {
        (**self).memory_dim()
    }
    fn init(&self, w0: &mut [T]) {
        (**self).init(w0)
    }
    fn eval(&mut self, ctx: &LawContext<T>, s: &[T], w: &[T], r: &mut [T], dw: &mut [T]) {
        (**self).eval(ctx, s, w, r, dw)
    }
    fn project(&self, w: &mut [T]) {
        (**self).project(w)
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        (**self).memory_label(i)
    }
    fn integral_offset(&self) -> Option<usize> {
        (**self).integral_offset()
    }
    fn adaptation_range(&self) -> Range<usize> {
        (**self).adaptation_range()
    }
    fn supports_implicit(&self) -> bool {
        (**self).supports_implicit()
    }
    fn implicit_step(
        &mut self,
        ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        w: &[T],
        r: &mut [T],
        dw: &mut [T],
    ) {
        (**self).implicit_step(ctx, ts, s, w, r, dw)
    }
    fn implicit_condition(
        &mut self,
        ctx: &LawContext<T>,
        ts: T,
        s: &[T],
        s_next: &[T],
        r_bar: &[T],
        adapt: bool,
        w: &[T],
        dw: &mut [T],
    ) {
        (**self).implicit_condition(ctx, ts, s, s_next, r_bar, adapt, w, dw)
    }
}

/// Label helper: `name` with 1-based index `i + 1`.
pub(crate) fn indexed(name: &'static str, i: usize) -> StateLabel {
    StateLabel {
        name,
        index: Some(i + 1),
    }
}

/// Label helper for scalars.
pub(crate) fn scalar(name: &'static str) -> StateLabel {
    StateLabel { name, index: None }
}
