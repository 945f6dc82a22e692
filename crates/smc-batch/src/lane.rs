//! `L<W>`: W f64 values, one per trajectory, with lane-wise IEEE operations.
//!
//! Every operation is the scalar operation applied per lane (`+ − × ÷ √` are correctly rounded
//! in IEEE 754, so a vector instruction gives the bits the scalar one gives); the compiler maps
//! the fixed-size loops onto the vector registers of the instruction set the enclosing function
//! is compiled for (chosen at run time by `pulp`, see `crate::engine`). Functions with no
//! vector instruction (`sin`, `cos`, `powf`) are called per lane: the same libm routine as the
//! scalar path, so the same bits. Branches of the scalar code become [`Mask`] selects that pick
//! per lane the value the branch would have computed.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// W values, one per lane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L<const W: usize>(pub [f64; W]);

/// The constants of [`L::sin_cos_poly_with`], one copy per lane.
#[derive(Clone, Copy, Debug)]
pub struct PolyK<const W: usize> {
    range: L<W>,
    two_over_pi: L<W>,
    shift: L<W>,
    p: [L<W>; 4],
    s: [L<W>; 6],
    c: [L<W>; 6],
    half: L<W>,
    one: L<W>,
    /// 1/π (the fused evaluation's reduction by π).
    inv_pi: L<W>,
    /// The fused evaluation's single sine polynomial on [−π/2, π/2]: sin r ≈ r + r³ P(r²),
    /// P's coefficients from z⁰ up (Remez, minimax relative error 2.8e-19:
    /// `tests/reference/sin_minimax.py`).
    t: [L<W>; 8],
}

impl<const W: usize> Default for PolyK<W> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const W: usize> PolyK<W> {
    /// The constants (see [`L::sin_cos_poly_with`]).
    #[inline(always)]
    pub fn new() -> Self {
        let sp = L::splat;
        Self {
            range: sp(1e5),
            two_over_pi: sp(core::f64::consts::FRAC_2_PI),
            shift: sp(6_755_399_441_055_744.0), // 1.5 · 2^52
            p: [
                sp(1.5707963267341256),
                sp(6.077100506303966e-11),
                sp(2.0222662487111665e-21),
                sp(8.4784276603689e-32), // π/2 − P1 − P2 − P3
            ],
            s: [
                sp(-0.16666666666666632),
                sp(0.00833333333332249),
                sp(-0.0001984126982985795),
                sp(2.7557313707070068e-06),
                sp(-2.5050760253406863e-08),
                sp(1.58969099521155e-10),
            ],
            c: [
                sp(0.0416666666666666),
                sp(-0.001388888888887411),
                sp(2.480158728947673e-05),
                sp(-2.7557314351390663e-07),
                sp(2.087572321298175e-09),
                sp(-1.1359647557788195e-11),
            ],
            half: sp(0.5),
            one: sp(1.0),
            inv_pi: sp(core::f64::consts::FRAC_1_PI),
            t: [
                sp(-0.16666666666666666),
                sp(0.008333333333333194),
                sp(-0.00019841269841209218),
                sp(2.755731921113729e-06),
                sp(-2.5052106872803646e-08),
                sp(1.605893970596475e-10),
                sp(-7.642991491042833e-13),
                sp(2.7211749805385572e-15),
            ],
        }
    }
}

/// A per-lane condition: all bits set (true) or clear (false).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Mask<const W: usize>(pub [u64; W]);

macro_rules! binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const W: usize> $tr for L<W> {
            type Output = L<W>;
            #[inline(always)]
            fn $f(self, o: L<W>) -> L<W> {
                let mut r = [0.0; W];
                for i in 0..W {
                    r[i] = self.0[i] $op o.0[i];
                }
                L(r)
            }
        }
    };
}
binop!(Add, add, +);
binop!(Sub, sub, -);
binop!(Mul, mul, *);
binop!(Div, div, /);

impl<const W: usize> Neg for L<W> {
    type Output = L<W>;
    #[inline(always)]
    fn neg(self) -> L<W> {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = -self.0[i];
        }
        L(r)
    }
}

macro_rules! cmp {
    ($name:ident, $op:tt) => {
        /// Lane-wise comparison (false where either side is NaN, as in scalar code).
        #[inline(always)]
        pub fn $name(self, o: L<W>) -> Mask<W> {
            let mut r = [0u64; W];
            for i in 0..W {
                r[i] = if self.0[i] $op o.0[i] { !0 } else { 0 };
            }
            Mask(r)
        }
    };
}

impl<const W: usize> L<W> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: f64) -> Self {
        L([x; W])
    }
    /// Lane-wise correctly rounded square root.
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = self.0[i].sqrt();
        }
        L(r)
    }
    /// `c + self · b` per lane: with `F` one fused multiply–add (`f64::mul_add`, rounded
    /// once; callers instantiate `F = true` only where the instruction set has it, see
    /// `crate::LaneMath::Fast`), else the product rounded, then the sum.
    #[inline(always)]
    pub fn mad<const F: bool>(self, b: L<W>, c: L<W>) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = if F {
                self.0[i].mul_add(b.0[i], c.0[i])
            } else {
                c.0[i] + self.0[i] * b.0[i]
            };
        }
        L(r)
    }
    /// Lane-wise `|x|`.
    #[inline(always)]
    pub fn abs(self) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = self.0[i].abs();
        }
        L(r)
    }
    /// `f` applied per lane (libm routines: one call per lane).
    #[inline(always)]
    pub fn map(self, f: impl Fn(f64) -> f64) -> Self {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = f(self.0[i]);
        }
        L(r)
    }
    /// Lanes that are finite.
    #[inline(always)]
    pub fn finite(self) -> Mask<W> {
        let mut r = [0u64; W];
        for i in 0..W {
            r[i] = if self.0[i].is_finite() { !0 } else { 0 };
        }
        Mask(r)
    }
    /// Lane-wise `sin x` by the polynomial of [`L::sin_cos_poly_with`] (the tests' entry).
    #[cfg(test)]
    pub fn sin_poly(self) -> Self {
        self.sin_cos_poly_with::<false>(false, &PolyK::new())
    }
    /// [`L::sin_poly`] with fused multiply–adds (the tests' entry).
    #[cfg(test)]
    pub fn sin_poly_fused(self) -> Self {
        self.sin_cos_poly_with::<true>(false, &PolyK::new())
    }
    /// [`L::cos_poly`] with fused multiply–adds (the tests' entry).
    #[cfg(test)]
    pub fn cos_poly_fused(self) -> Self {
        self.sin_cos_poly_with::<true>(true, &PolyK::new())
    }
    /// Lane-wise `cos x` by the polynomial of [`L::sin_cos_poly_with`] (the tests' entry).
    #[cfg(test)]
    pub fn cos_poly(self) -> Self {
        self.sin_cos_poly_with::<false>(true, &PolyK::new())
    }
    /// `sin x` (or `cos x` with `cos`) per lane without a libm call: the argument is reduced
    /// to `r ∈ [−π/4, π/4]` with `x = jπ/2 + r` by a Cody–Waite split of π/2 into three parts
    /// of 33 significant bits (so `j·Pᵢ` is exact for `|j| < 2^20` and the first two
    /// subtractions are exact) and a fourth for the rest, then the minimax
    /// polynomials of sin and cos on `[−π/4, π/4]` (the coefficients of Sun's fdlibm
    /// `__kernel_sin` / `__kernel_cos`, degree 13 and 14) are both evaluated and the quadrant
    /// `j mod 4` picks one and its sign by bit masks. `j` is rounded with the 1.5·2^52 shift,
    /// whose low mantissa bits are `j mod 4`, so nothing leaves the vector registers. Lanes with
    /// `|x| > 1e5` or non-finite `x` are recomputed by libm afterwards (a rare per-lane branch).
    /// Accuracy against libm, measured in this crate's tests: ≤ 2 ulp on random arguments up to
    /// 1e5 and next to multiples of π/2 (the reduced argument is rounded to one double, where
    /// fdlibm carries a second one). `sin(−0)` is +0 here (libm: −0).
    /// Without `F` no operation is fused, so the bits are the same on every instruction set.
    /// With `F` (fused multiply–adds, `LaneMath::Fast`) one polynomial instead of two: the
    /// argument is reduced by π to `r ∈ [−π/2, π/2]`, `x = qπ/2 + r` with q even for sin and
    /// odd for cos (q = 2j or 2j + 1, `j = rint(x/π)` or `rint(x/π − ½)`), the same parts of
    /// π/2 subtracted by fused multiply–adds, so that `sin x = ±sin r` (the sign from j's
    /// parity) with one minimax polynomial of degree 17 for sin on [−π/2, π/2] (`PolyK::t`),
    /// evaluated by fused multiply–adds (one rounding per step and at the end: within 2 ulp
    /// of libm in the same tests); also the same bits on every instruction set, other ones.
    /// The constants are read from `k` (the engine keeps one per block in memory, so that each
    /// is an operand loaded by the arithmetic instruction itself rather than broadcast into a
    /// register first; the same numbers, so the same bits).
    #[inline(always)]
    pub fn sin_cos_poly_with<const F: bool>(self, cos: bool, k: &PolyK<W>) -> Self {
        let mut out = [0.0; W];
        let mut wide = 0u64;
        for i in 0..W {
            let x = self.0[i];
            // lanes outside the reduction's range get a finite stand-in, fixed below
            let big = !(x.abs() <= k.range.0[i]);
            wide |= big as u64;
            let x = if big { 0.0 } else { x };
            if F {
                let t0 = if cos {
                    x.mul_add(k.inv_pi.0[i], -k.half.0[i])
                } else {
                    x * k.inv_pi.0[i]
                };
                let shifted = t0 + k.shift.0[i];
                let qb = shifted.to_bits();
                let j = shifted - k.shift.0[i];
                // q = 2j (sin) or 2j + 1 (cos), exact
                let q = if cos { (j + j) + k.one.0[i] } else { j + j };
                let r = (-q).mul_add(k.p[0].0[i], x);
                let r = (-q).mul_add(k.p[1].0[i], r);
                let r = (-q).mul_add(k.p[2].0[i], r);
                let r = (-q).mul_add(k.p[3].0[i], r);
                let z = r * r;
                let t = &k.t;
                let mut p = t[7].0[i];
                for c in t[..7].iter().rev() {
                    p = z.mul_add(p, c.0[i]);
                }
                let sin_r = (z * r).mul_add(p, r);
                // sin x = (−1)^j sin r; cos x = (−1)^(j+1) sin r (j's parity: shifted's last bit)
                let flip = (qb.wrapping_add(cos as u64) & 1) << 63;
                out[i] = f64::from_bits(sin_r.to_bits() ^ flip);
                continue;
            }
            // c + a·b, fused with F
            let mad = |a: f64, b: f64, c: f64| if F { a.mul_add(b, c) } else { c + a * b };
            let shifted = mad(x, k.two_over_pi.0[i], k.shift.0[i]);
            let q = shifted.to_bits();
            let j = shifted - k.shift.0[i];
            let r = if F {
                let r = (-j).mul_add(k.p[0].0[i], x);
                let r = (-j).mul_add(k.p[1].0[i], r);
                let r = (-j).mul_add(k.p[2].0[i], r);
                (-j).mul_add(k.p[3].0[i], r)
            } else {
                (((x - j * k.p[0].0[i]) - j * k.p[1].0[i]) - j * k.p[2].0[i]) - j * k.p[3].0[i]
            };
            let z = r * r;
            let s = &k.s;
            let ps = mad(z, s[5].0[i], s[4].0[i]);
            let ps = mad(z, ps, s[3].0[i]);
            let ps = mad(z, ps, s[2].0[i]);
            let ps = mad(z, ps, s[1].0[i]);
            let ps = mad(z, ps, s[0].0[i]);
            let sin = mad(z * r, ps, r);
            let w4 = z * z;
            let c = &k.c;
            let lo = mad(z, mad(z, c[2].0[i], c[1].0[i]), c[0].0[i]);
            let hi = mad(z, mad(z, c[5].0[i], c[4].0[i]), c[3].0[i]);
            let rc = mad(w4 * w4, hi, z * lo);
            let hz = k.half.0[i] * z;
            let one_hz = k.one.0[i] - hz;
            let cosr = one_hz + mad(z, rc, (k.one.0[i] - one_hz) - hz);
            // sin x = sin r, cos r, −sin r, −cos r for k = j mod 4 = 0..3, and
            // cos x = sin(x + π/2): the same table one quadrant on
            let kq = if cos { q.wrapping_add(1) } else { q };
            let odd = 0u64.wrapping_sub(kq & 1);
            let v = (cosr.to_bits() & odd) | (sin.to_bits() & !odd);
            out[i] = f64::from_bits(v ^ ((kq & 2) << 62));
        }
        if wide != 0 {
            for i in 0..W {
                let x = self.0[i];
                if !(x.abs() <= 1e5) {
                    out[i] = if cos { x.cos() } else { x.sin() };
                }
            }
        }
        L(out)
    }
    cmp!(lt, <);
    cmp!(le, <=);
    cmp!(gt, >);
    cmp!(ge, >=);
    cmp!(eq, ==);
    cmp!(ne, !=);
}

impl<const W: usize> Mask<W> {
    /// Per lane: `a` where the mask is set, else `b`.
    #[inline(always)]
    pub fn select(self, a: L<W>, b: L<W>) -> L<W> {
        let mut r = [0.0; W];
        for i in 0..W {
            r[i] = f64::from_bits((a.0[i].to_bits() & self.0[i]) | (b.0[i].to_bits() & !self.0[i]));
        }
        L(r)
    }
    /// Lane-wise and.
    #[inline(always)]
    pub fn and(self, o: Mask<W>) -> Mask<W> {
        let mut r = [0u64; W];
        for i in 0..W {
            r[i] = self.0[i] & o.0[i];
        }
        Mask(r)
    }
    /// Every lane set.
    #[inline(always)]
    pub fn all(self) -> bool {
        let mut a = !0u64;
        for i in 0..W {
            a &= self.0[i];
        }
        a != 0
    }
    /// Some lane set.
    #[inline(always)]
    pub fn any(self) -> bool {
        let mut a = 0u64;
        for i in 0..W {
            a |= self.0[i];
        }
        a != 0
    }
    /// Lane `i` set.
    #[inline(always)]
    pub fn get(self, i: usize) -> bool {
        self.0[i] != 0
    }
}

/// `smc_core::norm` of the vectors `v[0][l], v[1][l], ...` in every lane `l` at once, with its
/// operations per lane: the max-scaled sum of squares (the scale the largest `|x|`, skipping
/// NaN as its `a > scale` test does), and the scale itself where it is 0 or not finite.
#[inline(always)]
pub(crate) fn norm_lanes<const W: usize>(v: &[L<W>]) -> L<W> {
    let zero = L::splat(0.0);
    let mut scale = zero;
    for x in v {
        let a = x.abs();
        scale = a.gt(scale).select(a, scale);
    }
    let mut acc = zero;
    for &x in v {
        let y = x / scale;
        acc = acc + y * y;
    }
    let r = scale * acc.sqrt();
    // r where the scale is nonzero and finite; the scale itself where `scale == 0 ||
    // !scale.is_finite()` (NaN never becomes the scale: `a > scale` is false for it)
    scale.ne(zero).and(scale.finite()).select(r, scale)
}

#[cfg(test)]
mod tests {
    use super::{norm_lanes, L};

    /// Distance in units in the last place between two finite doubles of the same sign region.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let b = x.to_bits() as i64;
            if b < 0 {
                i64::MIN - b
            } else {
                b
            }
        };
        key(a).abs_diff(key(b))
    }

    /// Largest ulp distance of the polynomial sin and cos (with fused multiply–adds if
    /// `fused`) from libm over `xs`, four lanes at a time.
    fn worst(xs: &[f64], fused: bool) -> (u64, u64) {
        let (mut ws, mut wc) = (0, 0);
        for c in xs.chunks_exact(4) {
            let l = L([c[0], c[1], c[2], c[3]]);
            let (s, co) = if fused {
                (l.sin_poly_fused(), l.cos_poly_fused())
            } else {
                (l.sin_poly(), l.cos_poly())
            };
            for i in 0..4 {
                ws = ws.max(ulps(s.0[i], c[i].sin()));
                wc = wc.max(ulps(co.0[i], c[i].cos()));
            }
        }
        (ws, wc)
    }

    fn uniform(n: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
        let mut x = seed;
        (0..n)
            .map(|_| {
                x = x
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
            })
            .collect()
    }

    #[test]
    fn polynomial_sin_cos_are_within_two_ulp_of_libm_on_random_arguments() {
        for (lo, hi, seed) in [
            (
                -core::f64::consts::FRAC_PI_4,
                core::f64::consts::FRAC_PI_4,
                1,
            ),
            (-10.0, 10.0, 2),
            (-1e3, 1e3, 3),
            (-1e5, 1e5, 4),
        ] {
            let xs = uniform(200_000, lo, hi, seed);
            for fused in [false, true] {
                let (ws, wc) = worst(&xs, fused);
                assert!(
                    ws <= 2 && wc <= 2,
                    "[{lo}, {hi}], fused {fused}: sin {ws} ulp, cos {wc} ulp"
                );
            }
        }
    }

    #[test]
    fn polynomial_sin_cos_next_to_multiples_of_half_pi_and_at_special_values() {
        // the doubles nearest to j·π/2 and their neighbours: the reduced argument is tiny there
        let mut xs = Vec::new();
        for j in 1..4000i64 {
            let x = j as f64 * core::f64::consts::FRAC_PI_2;
            for d in -2i64..=2 {
                xs.push(f64::from_bits((x.to_bits() as i64 + d) as u64));
                xs.push(-f64::from_bits((x.to_bits() as i64 + d) as u64));
            }
        }
        xs.truncate(xs.len() / 4 * 4);
        for fused in [false, true] {
            let (ws, wc) = worst(&xs, fused);
            println!("next to j·π/2, j < 4000, fused {fused}: sin {ws} ulp, cos {wc} ulp");
            assert!(
                ws <= 2 && wc <= 2,
                "fused {fused}: sin {ws} ulp, cos {wc} ulp"
            );
        }
        // the fused evaluation is a different one (else the fused tests would test nothing)
        let some = uniform(4000, -10.0, 10.0, 9);
        assert!(some.chunks_exact(4).any(|c| {
            let l = L([c[0], c[1], c[2], c[3]]);
            l.sin_poly().0 != l.sin_poly_fused().0 || l.cos_poly().0 != l.cos_poly_fused().0
        }));
        // exact values, subnormals, and the libm fallback for huge or non-finite lanes
        let l = L([0.0, 1e-300, 5e-324, 2e5]);
        assert_eq!(l.cos_poly().0[..3], [1.0, 1.0, 1.0]);
        assert_eq!(l.sin_poly().0[1..3], [1e-300, 5e-324]);
        assert_eq!(l.sin_poly().0[3], 2e5f64.sin());
        assert_eq!(l.cos_poly_fused().0[..3], [1.0, 1.0, 1.0]);
        assert_eq!(l.sin_poly_fused().0[1..3], [1e-300, 5e-324]);
        let l = L([1e300, f64::INFINITY, f64::NAN, -7e5]);
        let (s, c) = (l.sin_poly(), l.cos_poly());
        assert_eq!(s.0[0], 1e300f64.sin());
        assert_eq!(c.0[3], (-7e5f64).cos());
        assert!(s.0[1].is_nan() && c.0[1].is_nan() && s.0[2].is_nan() && c.0[2].is_nan());
    }

    #[test]
    fn lane_norms_equal_smc_core_norm_bit_for_bit() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -3.5,
            1e-310,
            5e-324,
            1e300,
            -1.7e308,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.1,
        ];
        let n = specials.len();
        // every triple of special values (lanes 0..3 hold consecutive triples), and pairs
        let mut cases3 = Vec::new();
        for a in 0..n {
            for b in 0..n {
                for c in 0..n {
                    cases3.push([specials[a], specials[b], specials[c]]);
                }
            }
        }
        for chunk in cases3.chunks(4) {
            let mut v = [L([0.0; 4]); 3];
            for (l, case) in chunk.iter().enumerate() {
                for i in 0..3 {
                    v[i].0[l] = case[i];
                }
            }
            let got = norm_lanes(&v);
            for (l, case) in chunk.iter().enumerate() {
                let want = smc_core::norm(case);
                assert_eq!(
                    got.0[l].to_bits(),
                    want.to_bits(),
                    "{case:?}: {} vs {want}",
                    got.0[l]
                );
            }
        }
        for a in 0..n {
            let mut v = [L([0.0; 4]); 2];
            for l in 0..4 {
                v[0].0[l] = specials[a];
                v[1].0[l] = specials[(a + 3 * l + 1) % n];
            }
            let got = norm_lanes(&v);
            for l in 0..4 {
                let want = smc_core::norm(&[v[0].0[l], v[1].0[l]]);
                assert_eq!(got.0[l].to_bits(), want.to_bits(), "lane {l}");
            }
        }
    }
}
