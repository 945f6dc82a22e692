//! Numeric helpers of sliding-mode control, correct at the origin.
//!
//! `f64::signum(0.0) == 1.0`, which is wrong for a switching function: [`sgn`] returns 0 at 0.
//! The unit-vector terms `s/‖s‖` and `s/‖s‖^(1/2)` of eq. (26)–(27) are taken as 0 at `s = 0`
//! ([`unit_pow`]).

use crate::Real;

/// Sign function with `sgn(0) = 0` (and NaN passed through, so faults stay visible).
#[inline]
pub fn sgn<T: Real>(x: T) -> T {
    if x > T::zero() {
        T::one()
    } else if x < T::zero() {
        -T::one()
    } else {
        x // 0, -0 or NaN
    }
}

/// `sig^p(x) = |x|^p sgn(x)`, with `sig^p(0) = 0` for every `p ≥ 0`.
#[inline]
pub fn sig<T: Real>(x: T, p: T) -> T {
    if x == T::zero() {
        T::zero()
    } else {
        x.abs().powf(p) * sgn(x)
    }
}

/// `sig^(1/2)(x) = |x|^(1/2) sgn(x)` (the super-twisting term), by one correctly rounded `sqrt`
/// instead of `powf(·, 0.5)`; `0` at `0`, NaN passed through.
#[inline]
pub fn sig_half<T: Real>(x: T) -> T {
    if x == T::zero() {
        T::zero()
    } else {
        x.abs().sqrt() * sgn(x)
    }
}

/// Saturation `sat(x/φ)`: `x/φ` clipped to `[-1, 1]` (the boundary-layer switching function).
/// `phi` must be positive; this is checked where the parameter is validated, not here.
#[inline]
pub fn sat<T: Real>(x: T, phi: T) -> T {
    let y = x / phi;
    if y > T::one() {
        T::one()
    } else if y < -T::one() {
        -T::one()
    } else {
        y
    }
}

/// Euclidean norm of a slice, scaled so that it neither overflows nor underflows for finite
/// entries.
#[inline]
pub fn norm<T: Real>(v: &[T]) -> T {
    let mut scale = T::zero();
    for &x in v {
        let a = x.abs();
        if a > scale {
            scale = a;
        }
    }
    if scale == T::zero() || !scale.is_finite() {
        return scale;
    }
    let mut acc = T::zero();
    for &x in v {
        let y = x / scale;
        acc += y * y;
    }
    scale * acc.sqrt()
}

/// Writes `‖v‖^(p−1) v` into `out` and returns `‖v‖`; `out = 0` when `v = 0`.
///
/// `p = 0` gives the unit vector `v/‖v‖` (eq. 27), `p = 1/2` gives `‖v‖^(-1/2) v` (eq. 26).
#[inline]
pub fn unit_pow<T: Real>(v: &[T], p: T, out: &mut [T]) -> T {
    let r = norm(v);
    if r == T::zero() {
        for o in out.iter_mut() {
            *o = T::zero();
        }
    } else {
        let f = r.powf(p - T::one());
        for (o, &x) in out.iter_mut().zip(v) {
            *o = f * x;
        }
    }
    r
}

/// How [`FractionalPower`] evaluates `x^p`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum PowerPlan {
    /// `p = 1`: `x` itself.
    One,
    /// `p = Σ_b 2^(−b)` over the set bits `b ∈ 1..=depth` of `mask` (bit `b − 1` ↔ `2^(−b)`),
    /// i.e. a multiple of 1/8 in (0, 1): a product of the chained square roots
    /// `x^(1/2), x^(1/4), x^(1/8)`. `sqrt` is correctly rounded (IEEE 754) and, with `std` on
    /// x86-64, one instruction (`sqrtsd`/`sqrtss`); `powf` is a libm routine.
    Dyadic {
        /// Which of `x^(1/2), x^(1/4), x^(1/8)` enter the product (bits 0, 1, 2).
        mask: u8,
        /// How many square roots are taken (1, 2 or 3).
        depth: u8,
    },
    /// Any other exponent: the platform's `powf`.
    Libm,
}

/// `x ↦ x^p` for `x ≥ 0` and an exponent `p` fixed at construction (the `‖z1‖^α` of eq. 9,
/// evaluated on every controller step).
///
/// When `p` is a multiple of 1/8 in (0, 1) — the paper's Lorenz α = 3/4, the common α = 1/2 —
/// the power is a product of chained square roots instead of `powf` ([`PowerPlan::Dyadic`]).
/// Error: the b-th square root `x^(2^(−b))` carries a relative error below
/// `u (2 − 2^(1−b))` (`u = ε/2`: each `sqrt` rounds once and halves the error it is given), and
/// each of the `j − 1` products one more `u`; so `x^(3/4)` is within `2.5u + u = 1.75 ε` of the
/// exact value and every dyadic plan within `6.25u ≈ 3.1 ε` (`powf` of glibc: below 1 ulp).
/// On x86-64 the square roots are much cheaper than glibc's `pow` (`benches/icount.rs` keeps
/// the current numbers). (Without `std`, nalgebra takes `sqrt` from the `libm` crate, which uses the
/// hardware instruction on x86 and aarch64 and a software routine elsewhere, e.g. on
/// `thumbv7em-none-eabihf`; not measured there.) [`FractionalPower::libm`] forces `powf` (for
/// comparisons with other tools).
///
/// Special values agree with `powf` for `p ∈ (0, 1)`: `0 ↦ 0`, `+∞ ↦ +∞`, NaN and negative
/// `x ↦ NaN`; subnormal `x` are exact inputs to `sqrt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FractionalPower<T> {
    p: T,
    plan: PowerPlan,
    kernel: Kernel,
}

/// The evaluation [`FractionalPower::eval`] dispatches on: one tag per common exponent, so the
/// hot path is a single compare and the straight-line roots (testing the mask bits of
/// [`PowerPlan::Dyadic`] on every call was a visible part of a controller step in profiles).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kernel {
    ThreeQuarters,
    Half,
    Quarter,
    Eighths(u8),
    One,
    Libm,
}

impl<T: Real> FractionalPower<T> {
    /// Plans `x^p`: [`PowerPlan::One`] for `p = 1`, [`PowerPlan::Dyadic`] for `p = k/8`,
    /// `k = 1…7` (exactly: `8p` is an integer, which is exact in binary floating point), and
    /// [`PowerPlan::Libm`] otherwise.
    pub fn new(p: T) -> Self {
        let plan = if p == T::one() {
            PowerPlan::One
        } else {
            let q = p * T::lit(8.0);
            let k = q.to_f64();
            if p > T::zero() && p < T::one() && q == q.floor() && (1.0..=7.0).contains(&k) {
                // k = 4·b1 + 2·b2 + b3 with b_i the bits of p = b1/2 + b2/4 + b3/8
                let k = k as u8;
                let mask = ((k >> 2) & 1) | (((k >> 1) & 1) << 1) | ((k & 1) << 2);
                let depth = 8 - mask.leading_zeros() as u8;
                PowerPlan::Dyadic { mask, depth }
            } else {
                PowerPlan::Libm
            }
        };
        let kernel = match plan {
            PowerPlan::One => Kernel::One,
            PowerPlan::Libm => Kernel::Libm,
            PowerPlan::Dyadic { mask: 1, .. } => Kernel::Half,
            PowerPlan::Dyadic { mask: 2, .. } => Kernel::Quarter,
            PowerPlan::Dyadic { mask: 3, .. } => Kernel::ThreeQuarters,
            PowerPlan::Dyadic { mask, .. } => Kernel::Eighths(mask),
        };
        Self { p, plan, kernel }
    }

    /// `x^p` always by the platform's `powf` (bit-compatible with code that calls `powf`).
    pub fn libm(p: T) -> Self {
        Self {
            p,
            plan: PowerPlan::Libm,
            kernel: Kernel::Libm,
        }
    }

    /// The exponent p.
    pub fn exponent(&self) -> T {
        self.p
    }

    /// The evaluation plan chosen.
    pub fn plan(&self) -> PowerPlan {
        self.plan
    }

    /// `x^p` (`x ≥ 0`; see the type's documentation for special values).
    ///
    /// The two most common exponents of sliding-mode surfaces and laws (3/4, 1/2) are tested
    /// first and evaluated inline; every other plan is one out-of-line call (a jump table here
    /// cost more per controller step than two compares).
    #[inline(always)]
    pub fn eval(&self, x: T) -> T {
        if self.kernel == Kernel::ThreeQuarters {
            let r1 = x.sqrt();
            r1 * r1.sqrt()
        } else if self.kernel == Kernel::Half {
            x.sqrt()
        } else {
            self.eval_other(x)
        }
    }

    /// [`Self::eval`] for the plans other than 3/4 and 1/2.
    #[inline(never)]
    fn eval_other(&self, x: T) -> T {
        match self.kernel {
            // handled inline by `eval` (which never calls here for them)
            Kernel::ThreeQuarters | Kernel::Half => self.eval(x),
            Kernel::Quarter => x.sqrt().sqrt(),
            Kernel::Eighths(mask) => {
                // depth 3 (mask ≥ 4): x^(1/2), x^(1/4), x^(1/8); 1·r is exact
                let r1 = x.sqrt();
                let r2 = r1.sqrt();
                let r3 = r2.sqrt();
                let mut acc = r3;
                if mask & 1 != 0 {
                    acc *= r1;
                }
                if mask & 2 != 0 {
                    acc *= r2;
                }
                acc
            }
            Kernel::One => x,
            Kernel::Libm => x.powf(self.p),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn sgn_at_zero_is_zero() {
        assert_eq!(sgn(0.0f64), 0.0);
        assert_eq!(sgn(-0.0f64), 0.0);
        assert_eq!(sgn(2.0f32), 1.0);
        assert_eq!(sgn(-1e-300f64), -1.0);
        assert!(sgn(f64::NAN).is_nan());
    }

    #[test]
    fn unit_pow_zero_vector() {
        let mut out = [7.0; 3];
        let r = unit_pow(&[0.0f64; 3], 0.5, &mut out);
        assert_eq!(r, 0.0);
        assert_eq!(out, [0.0; 3]);
    }

    #[test]
    fn norm_no_overflow() {
        let v = [1e300f64, 1e300];
        assert!((norm(&v) / (1e300 * 2f64.sqrt()) - 1.0).abs() < 1e-15);
        let w = [1e-300f64, 1e-300];
        assert!((norm(&w) / (1e-300 * 2f64.sqrt()) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn sig_half_is_sig_of_one_half() {
        assert_eq!(sig_half(0.0f64), 0.0);
        assert_eq!(sig_half(-0.0f64), 0.0);
        assert!(sig_half(f64::NAN).is_nan());
        assert_eq!(sig_half(4.0f64), 2.0);
        assert_eq!(sig_half(-2.25f32), -1.5);
        for x in [1e-300f64, 3.7e-5, 0.5, 2.0, 1e10, 1.7e308] {
            for x in [x, -x] {
                let (a, b) = (sig_half(x), sig(x, 0.5));
                // both within half an ulp of the exact value (sqrt is correctly rounded, glibc's
                // pow is below 1 ulp), so at most one ulp apart
                assert!((a - b).abs() <= f64::EPSILON * a.abs(), "{x}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn fractional_power_plans() {
        let plan = |p: f64| FractionalPower::new(p).plan();
        assert_eq!(plan(0.5), PowerPlan::Dyadic { mask: 1, depth: 1 });
        assert_eq!(plan(0.25), PowerPlan::Dyadic { mask: 2, depth: 2 });
        assert_eq!(plan(0.75), PowerPlan::Dyadic { mask: 3, depth: 2 });
        assert_eq!(plan(0.125), PowerPlan::Dyadic { mask: 4, depth: 3 });
        assert_eq!(plan(0.625), PowerPlan::Dyadic { mask: 5, depth: 3 });
        assert_eq!(plan(0.875), PowerPlan::Dyadic { mask: 7, depth: 3 });
        assert_eq!(plan(1.0), PowerPlan::One);
        for p in [0.85, 0.7, 0.0, -0.5, 1.5, 0.0625, f64::NAN, f64::INFINITY] {
            assert_eq!(plan(p), PowerPlan::Libm, "p = {p}");
        }
        assert_eq!(
            FractionalPower::new(0.75f32).plan(),
            PowerPlan::Dyadic { mask: 3, depth: 2 }
        );
        assert_eq!(FractionalPower::libm(0.75).plan(), PowerPlan::Libm);
        assert_eq!(FractionalPower::new(0.75).exponent(), 0.75);
    }

    #[test]
    fn fractional_power_special_values_match_powf() {
        for k in 1..8 {
            let p = k as f64 / 8.0;
            let f = FractionalPower::new(p);
            assert_eq!(f.eval(0.0), 0.0);
            assert_eq!(f.eval(f64::INFINITY), f64::INFINITY);
            assert!(f.eval(f64::NAN).is_nan());
            assert!(f.eval(-1.0).is_nan() && (-1.0f64).powf(p).is_nan());
            assert_eq!(f.eval(1.0), 1.0);
            // x = 2^(8j) is a perfect power: every square root and product is exact
            assert_eq!(
                f.eval(2f64.powi(-1064)),
                2f64.powi(-133 * k),
                "subnormal, p = {p}"
            );
            assert_eq!(f.eval(2f64.powi(1016)), 2f64.powi(127 * k), "p = {p}");
        }
        assert_eq!(FractionalPower::new(1.0).eval(3.7), 3.7);
        assert_eq!(FractionalPower::new(0.85).eval(3.7), 3.7f64.powf(0.85));
    }

    /// Relative error bound of a dyadic plan in units of the unit roundoff u: the b-th square
    /// root carries `2 − 2^(1−b)`, each of the `j − 1` products one more.
    fn dyadic_bound_u(k: u32) -> f64 {
        let bits = [(k >> 2) & 1, (k >> 1) & 1, k & 1];
        let mut e = 0.0;
        let mut j = 0;
        for (i, &b) in bits.iter().enumerate() {
            if b == 1 {
                e += 2.0 - 2f64.powi(-(i as i32));
                j += 1;
            }
        }
        e + (j - 1) as f64
    }

    proptest! {
        #[test]
        fn fractional_power_f32_within_the_derived_bound(x in 1e-37f32..3e38, k in 1u32..8) {
            // reference: f64 powf of the same (exact) f32 input, error ~1e-16, negligible
            let p = k as f32 / 8.0;
            let got = FractionalPower::new(p).eval(x) as f64;
            let exact = (x as f64).powf(k as f64 / 8.0);
            let u = f32::EPSILON as f64 / 2.0;
            prop_assert!((got - exact).abs() <= dyadic_bound_u(k) * u * exact * (1.0 + 1e-6),
                "x = {x}, p = {p}: {got} vs {exact} ({} u)", (got - exact).abs() / (u * exact));
        }

        #[test]
        fn fractional_power_f64_agrees_with_powf(e in -300.0f64..300.0, k in 1u32..8) {
            let x = 10f64.powf(e);
            let p = k as f64 / 8.0;
            let got = FractionalPower::new(p).eval(x);
            let libm = x.powf(p);
            // plan error + powf's own (< 1 ulp = 2u)
            let u = f64::EPSILON / 2.0;
            prop_assert!((got - libm).abs() <= (dyadic_bound_u(k) + 2.0) * u * libm,
                "x = {x}, p = {p}: {got} vs {libm}");
        }

        #[test]
        fn sig_is_odd_and_has_modulus_power(x in -1e3f64..1e3, p in 0.0f64..2.0) {
            prop_assert!((sig(-x, p) + sig(x, p)).abs() <= 1e-12 * (1.0 + x.abs().powf(p)));
            prop_assert!((sig(x, p).abs() - x.abs().powf(p)).abs() <= 1e-12 * (1.0 + x.abs().powf(p)));
        }

        #[test]
        fn sat_is_bounded_and_linear_inside(x in -10.0f64..10.0, phi in 0.01f64..5.0) {
            let y = sat(x, phi);
            prop_assert!(y.abs() <= 1.0);
            if x.abs() <= phi { prop_assert!((y - x / phi).abs() < 1e-12); }
        }

        #[test]
        fn unit_pow_has_norm_power(v in proptest::collection::vec(-100.0f64..100.0, 1..6), p in 0.0f64..1.0) {
            let mut out = vec![0.0; v.len()];
            let r = unit_pow(&v, p, &mut out);
            if r > 1e-6 {
                // ‖ ‖v‖^(p-1) v ‖ = ‖v‖^p
                prop_assert!((norm(&out) - r.powf(p)).abs() <= 1e-10 * (1.0 + r.powf(p)));
            }
        }
    }
}
