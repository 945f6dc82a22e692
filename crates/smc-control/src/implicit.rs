//! Implicit (backward-Euler) discrete-time reaching laws for the sampled-data mode: the
//! per-sample generalised equations of the set-valued sign and their closed-form solutions.
//!
//! With a zero-order hold of period `Ts`, the controller computes at the sample instant `t_k`
//! the reaching term `r_k` such that the **predicted** sliding variable at `t_k + Ts`,
//!
//! ```text
//! ŝ⁺ = s_k − Ts r_k                   (nominal model, one Euler step over the sample)
//! ```
//!
//! satisfies the law *at the end of the sample* (backward Euler): for the super-twisting family
//! `r_k = g ‖ŝ⁺‖^(-1/2) ŝ⁺ + k3 ŝ⁺ − σ⁺`, `σ⁺ = σ_k − Ts k2 ζ`, `ζ ∈ Sgn(ŝ⁺)` (the unit-ball
//! valued sign). Eliminating `r_k` and `σ⁺` leaves the generalised equation
//!
//! ```text
//! a ŝ⁺ + b(x) ‖ŝ⁺‖^(-1/2) ŝ⁺ + c ζ ∋ p,    ζ ∈ Sgn(ŝ⁺),   x = ‖ŝ⁺‖^(1/2)
//! a = 1 + Ts k3,   b(x) = Ts (g0 + g1 x),   c = Ts² k2,   p = s_k + Ts σ_k
//! ```
//!
//! whose unique solution is [`unit_ball_sta`]: `ζ = Proj_ball(p/c)`; `ŝ⁺ = 0` when `‖p‖ ≤ c`,
//! else `ŝ⁺ = x² p/‖p‖` with `x` the positive root of a quadratic. The derivation, why the
//! prediction ignores the perturbation and the Lyapunov argument are in `docs/theory.md` ("Implicit discrete-time laws").
//!
//! Everything here is allocation-free and `no_std`, generic over [`Real`].

use smc_core::{norm, Real};

/// How a [`crate::SlidingModeController`] discretises its reaching law in the sampled-data mode
/// (serde: `"explicit"` or `{ "implicit": { "sample_period": … } }`).
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Discretisation {
    /// The law's continuous right-hand side, advanced by explicit Euler over a sample (the
    /// default; the only choice in continuous mode).
    #[default]
    Explicit,
    /// Backward Euler of the closed-loop sliding dynamics over one sample period: each
    /// evaluation solves the generalised equation of the set-valued sign for the sample
    /// starting at that instant and returns, as `ẇ`, the memory rate at the end of the sample
    /// (so that the sampled mode's Euler advance `w + Ts ẇ` is the backward-Euler update).
    /// Sampled-data mode only, with this sample period.
    Implicit {
        /// The sample period `Ts > 0` the controller runs at.
        sample_period: f64,
    },
}

/// Writes the projection of `v` onto the closed Euclidean unit ball into `out` (`v` itself when
/// `‖v‖ ≤ 1`, else `v/‖v‖`); returns `‖v‖`. The projection is the resolvent of the set-valued
/// sign: `ζ = Proj(v)` solves `v ∈ ζ + N_ball(ζ)`.
#[inline]
pub fn project_unit_ball<T: Real>(v: &[T], out: &mut [T]) -> T {
    let nv = norm(v);
    if nv > T::one() {
        for (o, &x) in out.iter_mut().zip(v) {
            *o = x / nv;
        }
    } else {
        out.copy_from_slice(v);
    }
    nv
}

/// The positive root `x` of `A x² + B x − C = 0` for `A > 0`, `B ≥ 0`, `C ≥ 0`, in the form
/// `2C/(B + sqrt(B² + 4AC))` (no cancellation); 0 when `C = 0`.
#[inline]
pub fn positive_root<T: Real>(a: T, b: T, c: T) -> T {
    if c <= T::zero() {
        return T::zero();
    }
    let two = T::lit(2.0);
    two * c / (b + (b * b + T::lit(4.0) * a * c).sqrt())
}

/// Solves the generalised equation of one implicit unit-vector super-twisting step,
///
/// ```text
/// a y + (b0 + b1 ‖y‖^(1/2)) ‖y‖^(-1/2) y + c ζ = p,    ζ ∈ Sgn(y)  (‖ζ‖ ≤ 1, ζ = y/‖y‖ if y ≠ 0)
/// ```
///
/// for `y` (= `ŝ⁺`), with `a > 0`, `b0, b1, c ≥ 0`. Writes `y` into `y_out` and `ζ` into
/// `zeta`; returns `x = ‖y‖^(1/2)`. Closed form: taking norms, `‖y‖ = x²` solves
/// `(a + b1) x² + b0 x + c = ‖p‖` when `y ≠ 0`, whose left side is increasing and equals `c`
/// at `x = 0`. Hence `y = 0`, `ζ = p/c` when `‖p‖ ≤ c` (the sample ends on the surface), and
/// otherwise `y = x² p/‖p‖`, `ζ = p/‖p‖`, `x` = [`positive_root`]`(a + b1, b0, ‖p‖ − c)`. In
/// both cases `ζ = Proj_ball(p/c)`. `b1` is the slope of an implicitly updated gain
/// (`g⁺ = g0 + g1 x` for the paper's κ̂, eq. 28).
pub fn unit_ball_sta<T: Real>(
    p: &[T],
    a: T,
    b0: T,
    b1: T,
    c: T,
    y_out: &mut [T],
    zeta: &mut [T],
) -> T {
    let np = norm(p);
    let x = sta_radius(np, a, b0, b1, c);
    if np <= c {
        // on the surface at the end of the sample
        for ((y, z), &pi) in y_out.iter_mut().zip(zeta.iter_mut()).zip(p) {
            *y = T::zero();
            *z = if c > T::zero() { pi / c } else { T::zero() };
        }
        return x;
    }
    let x2 = x * x;
    for ((y, z), &pi) in y_out.iter_mut().zip(zeta.iter_mut()).zip(p) {
        let e = pi / np;
        *z = e;
        *y = x2 * e;
    }
    x
}

/// `x = ‖ŝ⁺‖^(1/2)` of [`unit_ball_sta`] from `‖p‖` alone: 0 when `‖p‖ ≤ c`, else the positive
/// root of `(a + b1) x² + b0 x = ‖p‖ − c`.
#[inline]
pub fn sta_radius<T: Real>(np: T, a: T, b0: T, b1: T, c: T) -> T {
    if np <= c {
        T::zero()
    } else {
        positive_root(a + b1, b0, np - c)
    }
}

/// The scalar case of [`unit_ball_sta`] (one component of Levant's super-twisting algorithm):
/// `a y + b |y|^(1/2) sgn(y) + c ζ = p`, `ζ ∈ Sgn(y) ⊂ [−1, 1]`. Returns `(y, ζ)`.
#[inline]
pub fn scalar_sta<T: Real>(p: T, a: T, b: T, c: T) -> (T, T) {
    let ap = p.abs();
    if ap <= c {
        let z = if c > T::zero() { p / c } else { T::zero() };
        return (T::zero(), z);
    }
    let x = positive_root(a, b, ap - c);
    let sg = if p > T::zero() { T::one() } else { -T::one() };
    (sg * x * x, sg)
}

/// One implicit step of the first-order sign law, component-wise (Acary & Brogliato 2010):
/// `a y + c ζ = p`, `ζ ∈ Sgn(y)`, with `a = 1 + Ts q`, `c = Ts K`. Soft thresholding:
/// `y = 0`, `ζ = p/c` for `|p| ≤ c`, else `y = (p − c sgn p)/a`, `ζ = sgn p`. Returns `(y, ζ)`.
#[inline]
pub fn scalar_sign<T: Real>(p: T, a: T, c: T) -> (T, T) {
    if p.abs() <= c {
        let z = if c > T::zero() { p / c } else { T::zero() };
        return (T::zero(), z);
    }
    let sg = if p > T::zero() { T::one() } else { -T::one() };
    ((p - c * sg) / a, sg)
}

/// One implicit step of the boundary-layer law: `a y + c sat(y/φ) = p` (`c = Ts K`), a
/// piecewise-linear increasing equation: `y = p/(a + c/φ)` when that lies in `|y| ≤ φ`, else
/// `y = (p − c sgn p)/a`.
#[inline]
pub fn scalar_sat<T: Real>(p: T, a: T, c: T, phi: T) -> T {
    let inner = p / (a + c / phi);
    if inner.abs() <= phi {
        return inner;
    }
    let sg = if p > T::zero() { T::one() } else { -T::one() };
    (p - c * sg) / a
}

/// Most iterations of [`scalar_tanh`] (safeguarded Newton: quadratic convergence, bisection
/// as the fallback halves the bracket, so 100 steps reach the rounding level of any float).
pub const TANH_MAX_ITER: usize = 100;

/// One implicit step of the `tanh` law: `a y + c tanh(y/φ) = p` (`c = Ts K`), solved by a
/// bounded, bracketed Newton iteration ([`TANH_MAX_ITER`] at most): the left side is odd and
/// increasing, so `y` has the sign of `p` and `|y| ∈ [0, |p|/a]`. Returns `(y, iterations)`.
pub fn scalar_tanh<T: Real>(p: T, a: T, c: T, phi: T) -> (T, usize) {
    if p == T::zero() {
        return (T::zero(), 0);
    }
    let sg = if p > T::zero() { T::one() } else { -T::one() };
    let target = p.abs();
    let (mut lo, mut hi) = (T::zero(), target / a);
    let f = |y: T| a * y + c * (y / phi).tanh() - target;
    // start from the linearisation at 0: y = |p|/(a + c/φ), inside the bracket
    let mut y = target / (a + c / phi);
    let half = T::lit(0.5);
    for it in 0..TANH_MAX_ITER {
        let fy = f(y);
        if fy == T::zero() {
            return (sg * y, it + 1);
        }
        if fy > T::zero() {
            hi = y;
        } else {
            lo = y;
        }
        let th = (y / phi).tanh();
        let df = a + c * (T::one() - th * th) / phi;
        let mut next = y - fy / df;
        if !(next > lo && next < hi) {
            next = half * (lo + hi);
        }
        if next == y || hi - lo <= T::default_epsilon() * hi {
            return (sg * next, it + 1);
        }
        y = next;
    }
    (sg * y, TANH_MAX_ITER)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_hand_cases() {
        let mut o = [0.0f64; 2];
        assert_eq!(project_unit_ball(&[3.0, 4.0], &mut o), 5.0);
        assert_eq!(o, [0.6, 0.8]);
        project_unit_ball(&[0.3, -0.4], &mut o);
        assert_eq!(o, [0.3, -0.4]);
    }

    #[test]
    fn root_hand_case() {
        // x² + 2x − 3 = 0 → x = 1
        assert_eq!(positive_root(1.0f64, 2.0, 3.0), 1.0);
        assert_eq!(positive_root(1.0f64, 2.0, 0.0), 0.0);
    }
}
