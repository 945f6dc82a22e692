//! Building blocks for lumped matched uncertainties `d(t, z, u, s)` (eq. 3) that compose with
//! any plant.

use nalgebra::{allocator::Allocator, DefaultAllocator, Dim, OMatrix};
use smc_core::{norm, Disturbance, PlantInput, Real};

use crate::error::{check_finite, PlantError};

/// `‖s‖^p` for `p ≥ 0` (1 for `p = 0`, also at `s = 0`; 0 at `s = 0` otherwise), the factor
/// of the surface-dependent uncertainties.
///
/// Hot path (once per plant RHS): `‖s‖` is the plain sum of squares when it can neither
/// overflow nor lose small entries to underflow (else the max-scaled [`norm`]), and `p = ½`
/// (the paper's Lorenz uncertainty) and `p = 1` avoid `powf`: `sqrt` is correctly rounded, so
/// the value agrees with `powf` to rounding, and `powf` is a noticeable part of an RK4 step.
#[inline]
pub(crate) fn surface_norm_pow<T: Real>(s: &[T], p: T) -> T {
    if p == T::zero() {
        return T::one();
    }
    let ss = sum_sq(s);
    let big = T::max_value().unwrap_or_else(|| T::lit(f64::MAX)) * T::default_epsilon();
    let r = if ss.is_finite() && ss * big >= T::one() {
        ss.sqrt()
    } else {
        norm(s)
    };
    if r == T::zero() {
        T::zero()
    } else if p == T::lit(0.5) {
        r.sqrt()
    } else if p == T::one() {
        r
    } else {
        r.powf(p)
    }
}

/// `Σ sᵢ²`, added left to right from 0 as in a plain loop; a sliding variable has m ≤ 3 entries
/// in most systems, which get straight-line code (an unrolled loop's set-up costs more than the
/// few multiplications themselves). Same value bit for bit (`0 + x² = x²`).
#[inline]
fn sum_sq<T: Real>(s: &[T]) -> T {
    match *s {
        [] => T::zero(),
        [a] => a * a,
        [a, b] => a * a + b * b,
        [a, b, c] => a * a + b * b + c * c,
        _ => {
            let mut ss = T::zero();
            for &x in s {
                ss += x * x;
            }
            ss
        }
    }
}

/// `d ≡ 0`: the nominal plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoDisturbance {
    /// m, its length.
    pub m: usize,
}

impl<T: Real> Disturbance<T> for NoDisturbance {
    fn dim(&self) -> usize {
        self.m
    }
    fn eval(&self, _t: T, _z: &[T], _input: PlantInput<'_, T>, d: &mut [T]) {
        d.fill(T::zero());
    }
}

/// A disturbance given by a closure `f(t, z, input, d)`; it may use `input.u` and `input.s`.
#[derive(Clone, Copy, Debug)]
pub struct FnDisturbance<F> {
    m: usize,
    f: F,
}

impl<F> FnDisturbance<F> {
    /// Wraps a closure producing m values.
    pub fn new(m: usize, f: F) -> Self {
        Self { m, f }
    }
}

impl<T: Real, F: Fn(T, &[T], PlantInput<'_, T>, &mut [T])> Disturbance<T> for FnDisturbance<F> {
    fn dim(&self) -> usize {
        self.m
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        (self.f)(t, z, input, d)
    }
}

/// `d = ‖s‖^p · d_inner(t, z, u, s)`: an uncertainty that shrinks with the sliding variable, as
/// in the paper's Lorenz example (p = 1/2).
///
/// If the controller provides no sliding variable (`input.s` empty) then ‖s‖ = 0 and, for
/// p > 0, the whole term vanishes.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceScaled<T, D> {
    inner: D,
    p: T,
}

impl<T: Real, D: Disturbance<T>> SurfaceScaled<T, D> {
    /// Scales `inner` by `‖s‖^p`; requires finite `p ≥ 0`.
    pub fn new(inner: D, p: T) -> Result<Self, PlantError> {
        if !(p.is_finite() && p >= T::zero()) {
            return Err(PlantError::InvalidParameter {
                name: "p",
                value: p.to_f64(),
                reason: "the power of ||s|| must be finite and >= 0",
            });
        }
        Ok(Self { inner, p })
    }

    /// The inner disturbance.
    pub fn inner(&self) -> &D {
        &self.inner
    }
}

impl<T: Real, D: Disturbance<T>> Disturbance<T> for SurfaceScaled<T, D> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        self.inner.eval(t, z, input, d);
        let k = surface_norm_pow(input.s, self.p);
        for di in d.iter_mut() {
            *di *= k;
        }
    }
}

/// `d = d_inner(t, z, u, s) + G u`: an input-gain (multiplicative) uncertainty, `ΔB = B P_B`
/// of Assumption 3 / eq. (3). With `B2 = I` the effective input gain is `I + G`.
#[derive(Clone, Debug)]
pub struct PlusInputGain<T: Real, M: Dim, D>
where
    DefaultAllocator: Allocator<M, M>,
{
    inner: D,
    g: OMatrix<T, M, M>,
}

impl<T: Real, M: Dim, D: Disturbance<T>> PlusInputGain<T, M, D>
where
    DefaultAllocator: Allocator<M, M>,
{
    /// Adds `G u` to `inner`; G must be m×m with m = `inner.dim()` and finite.
    pub fn new(inner: D, g: OMatrix<T, M, M>) -> Result<Self, PlantError> {
        if g.nrows() != inner.dim() {
            return Err(PlantError::DimensionMismatch {
                what: "input-gain matrix G vs disturbance length",
                expected: inner.dim(),
                got: g.nrows(),
            });
        }
        check_finite("G", g.as_slice())?;
        Ok(Self { inner, g })
    }

    /// The gain G.
    pub fn gain(&self) -> &OMatrix<T, M, M> {
        &self.g
    }
}

impl<T: Real, M: Dim, D: Disturbance<T>> Disturbance<T> for PlusInputGain<T, M, D>
where
    DefaultAllocator: Allocator<M, M>,
{
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        self.inner.eval(t, z, input, d);
        let m = d.len();
        for i in 0..m {
            let mut acc = T::zero();
            for j in 0..m {
                acc += self.g[(i, j)] * input.u[j];
            }
            d[i] += acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::surface_norm_pow;

    #[test]
    fn surface_norm_pow_special_cases_agree_with_powf() {
        let s = [0.3f64, -1.7, 2.2];
        let r = (0.09f64 + 2.89 + 4.84).sqrt();
        // p = 1/2 by sqrt: within one rounding of powf (both ≤ 0.5 ulp from the true value)
        let h = surface_norm_pow(&s, 0.5);
        assert!((h - r.powf(0.5)).abs() <= 2.0 * f64::EPSILON * h, "{h}");
        assert_eq!(surface_norm_pow(&s, 1.0), r);
        assert_eq!(surface_norm_pow(&s, 0.75), r.powf(0.75));
        assert_eq!(surface_norm_pow(&s, 0.0), 1.0);
        assert_eq!(surface_norm_pow(&[0.0, 0.0], 0.5), 0.0);
        assert_eq!(surface_norm_pow(&[0.0, 0.0], 0.0), 1.0);
        assert_eq!(surface_norm_pow::<f64>(&[], 0.5), 0.0);
    }

    #[test]
    fn sum_sq_straight_line_cases_equal_the_loop_bit_for_bit() {
        let v = [0.3f64, -1.7, 2.2, 1e-170, -3.3e150];
        for len in 0..=v.len() {
            let s = &v[..len];
            let mut want = 0.0f64;
            for &x in s {
                want += x * x;
            }
            assert_eq!(super::sum_sq(s).to_bits(), want.to_bits(), "len {len}");
        }
    }

    #[test]
    fn surface_norm_pow_does_not_overflow_or_underflow() {
        // sum of squares overflows: falls back to the max-scaled norm, ‖s‖ = 5e200
        let big = surface_norm_pow(&[3e200f64, 4e200], 1.0);
        assert!((big - 5e200).abs() <= 4.0 * f64::EPSILON * 5e200, "{big}");
        // squares underflow to 0: still ‖s‖ = 5e-300, ‖s‖^½ = sqrt(5e-300)
        let tiny = surface_norm_pow(&[3e-300f64, 4e-300], 0.5);
        let want = 5e-300f64.sqrt();
        assert!((tiny - want).abs() <= 4.0 * f64::EPSILON * want, "{tiny}");
        // f32 as well
        let t32 = surface_norm_pow(&[3e-30f32, 4e-30], 1.0);
        assert!((t32 - 5e-30).abs() <= 4.0 * f32::EPSILON * 5e-30, "{t32}");
    }
}

/// `d = d_inner(k·t, z, u, s)`: the inner disturbance with its time axis scaled by `k`, e.g. to
/// change the frequency of every periodic term of an uncertainty by the factor `k` without
/// touching the nominal model (which keeps seeing `t`).
///
/// Compose it late, `UncertainPlant::new(model, TimeScaled::new(d, k))`: one evaluation of the
/// model and one of `d` per right-hand side. With `k = 1` the result is bit-identical to `d`
/// itself (`1·t = t` exactly). `k` is used as given: a non-finite `k` yields a non-finite `d`,
/// which the integrator reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeScaled<T, D> {
    inner: D,
    k: T,
}

impl<T: Real, D: Disturbance<T>> TimeScaled<T, D> {
    /// Evaluates `inner` at time `k·t`.
    pub fn new(inner: D, k: T) -> Self {
        Self { inner, k }
    }

    /// The inner disturbance.
    pub fn inner(&self) -> &D {
        &self.inner
    }

    /// The factor `k` on time.
    pub fn factor(&self) -> T {
        self.k
    }
}

impl<T: Real, D: Disturbance<T>> Disturbance<T> for TimeScaled<T, D> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    #[inline(always)]
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
        self.inner.eval(self.k * t, z, input, d)
    }
}
