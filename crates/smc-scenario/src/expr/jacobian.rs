//! Exact first derivatives of a compiled [`Program`] with respect to the states: forward-mode
//! differentiation (dual numbers `v + v' ε`, ε² = 0) through the same instruction list that
//! [`Program::run`] executes, one pass per state direction.
//!
//! Where a function is not differentiable, the derivative is the *symmetric* one, the mean of
//! the two one-sided derivatives (what a central difference tends to as its step shrinks, when
//! that limit exists): `abs`, `norm` and `hypot` at 0 give 0, `sat` at ±1 gives 1/2, `min`/`max`
//! at a tie the mean of the two arguments' derivatives. At a jump (`sign` at 0, `floor`/`ceil`
//! at an integer) the derivative is taken as 0, the derivative everywhere else (the jump has no
//! finite symmetric derivative). Elsewhere the usual rules apply; a derivative that does not
//! exist as a number (`sqrt` at 0, `ln` at 0, `atan2(0, 0)`) comes out infinite or NaN, and
//! the caller reports it.
//!
//! A contribution whose tangent is zero is zero even when the partial derivative is infinite
//! (`sqrt(z2) + z1` differentiated along z1 at z2 = 0 is 1, not NaN): only the direction being
//! differentiated is seeded.

use super::{exec, Func, Ins, Layout, Program};

/// `x · dx`, 0 when the tangent `dx` is 0 (whatever `x` is, ∞ and NaN included).
#[inline]
fn m0(x: f64, dx: f64) -> f64 {
    if dx == 0.0 {
        0.0
    } else {
        x * dx
    }
}

/// The derivative of `f(x)` (value `v`) along the tangent `dx`.
fn d1(f: Func, x: f64, v: f64, dx: f64) -> f64 {
    if dx == 0.0 {
        return 0.0;
    }
    let slope = match f {
        Func::Sin => x.cos(),
        Func::Cos => -x.sin(),
        Func::Tan => 1.0 + v * v,
        Func::Asin => 1.0 / (1.0 - x * x).sqrt(),
        Func::Acos => -1.0 / (1.0 - x * x).sqrt(),
        Func::Atan => 1.0 / (1.0 + x * x),
        Func::Sinh => x.cosh(),
        Func::Cosh => x.sinh(),
        Func::Tanh => 1.0 - v * v,
        Func::Exp => v,
        Func::Ln | Func::Log => 1.0 / x,
        Func::Log10 => 1.0 / (x * std::f64::consts::LN_10),
        Func::Sqrt => 0.5 / v,
        Func::Cbrt => 1.0 / (3.0 * v * v),
        Func::Abs | Func::Norm => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else if x == 0.0 {
                0.0 // symmetric derivative at the kink
            } else {
                f64::NAN
            }
        }
        Func::Sign | Func::Floor | Func::Ceil => {
            if x.is_nan() {
                f64::NAN
            } else {
                0.0 // piecewise constant; 0 at the jumps too (module docs)
            }
        }
        Func::Sat => {
            let a = x.abs();
            if a < 1.0 {
                1.0
            } else if a > 1.0 {
                0.0
            } else if a == 1.0 {
                0.5
            } else {
                f64::NAN
            }
        }
        Func::Atan2 | Func::Min | Func::Max | Func::Hypot => f64::NAN,
    };
    slope * dx
}

/// The derivative of the two-argument `f(a, b)` (value `v`) along the tangents `(da, db)`.
fn d2(f: Func, a: f64, b: f64, v: f64, da: f64, db: f64) -> f64 {
    if da == 0.0 && db == 0.0 {
        return 0.0;
    }
    match f {
        // atan2(a, b) = angle of (b, a): (b da − a db)/(a² + b²)
        Func::Atan2 => (m0(b, da) - m0(a, db)) / (a * a + b * b),
        Func::Min | Func::Max => {
            let first = if f == Func::Min { a < b } else { a > b };
            if a == b {
                0.5 * (da + db)
            } else if first {
                da
            } else if a.is_nan() || b.is_nan() {
                f64::NAN
            } else {
                db
            }
        }
        Func::Hypot => {
            if v > 0.0 {
                (m0(a, da) + m0(b, db)) / v
            } else {
                0.0 // symmetric derivative of ‖·‖ at 0
            }
        }
        _ => f64::NAN,
    }
}

/// The derivative of `norm(xs)` (value `v`) with the tangents `dxs`.
fn dnorm(xs: impl Iterator<Item = (f64, f64)>, v: f64) -> f64 {
    let num: f64 = xs.map(|(x, dx)| m0(x, dx)).sum();
    if num == 0.0 {
        0.0
    } else if v > 0.0 {
        num / v
    } else {
        0.0
    }
}

impl Program {
    /// The Jacobian `∂outᵢ/∂zⱼ` of every output with respect to the states at `(t, z, u, s)`
    /// (`u`, `s` empty: 0), row-major, [`Program::len`] × n, by forward-mode dual numbers
    /// (module docs: exact up to the rounding of each derivative rule; kinks take the
    /// symmetric derivative). Allocates; meant for design time (`smc check`, the design
    /// checks' linearization), not the simulation loop.
    pub fn jacobian(&self, t: f64, z: &[f64], u: &[f64], s: &[f64]) -> Vec<f64> {
        let Layout { n, m } = self.layout;
        let mut r = self.registers();
        r[0] = t;
        r[1..=n].copy_from_slice(&z[..n]);
        if u.len() == m {
            r[1 + n..1 + n + m].copy_from_slice(u);
        }
        if s.len() == m {
            r[1 + n + m..1 + n + 2 * m].copy_from_slice(s);
        }
        exec(&self.code, &self.args, &mut r[..]);
        let rows = self.outputs.len();
        let mut jac = vec![0.0; rows * n];
        let mut dr = vec![0.0; r.len()];
        for j in 0..n {
            dr.fill(0.0);
            dr[1 + j] = 1.0;
            for ins in &self.code {
                let (dst, dv) = tangent(ins, &self.args, &r, &dr);
                dr[dst] = dv;
            }
            for (i, &o) in self.outputs.iter().enumerate() {
                jac[i * n + j] = dr[o as usize];
            }
        }
        jac
    }
}

/// The destination register of `ins` and its tangent, from the values `r` (after the value
/// pass; registers are written once) and the operands' tangents `dr`.
fn tangent(ins: &Ins, args: &[u32], r: &[f64], dr: &[f64]) -> (usize, f64) {
    let v = |i: u32| r[i as usize];
    let d = |i: u32| dr[i as usize];
    let prod = |a: u32, b: u32| m0(v(b), d(a)) + m0(v(a), d(b));
    match *ins {
        Ins::Add(o, a, b) => (o as usize, d(a) + d(b)),
        Ins::Sub(o, a, b) => (o as usize, d(a) - d(b)),
        Ins::Mul(o, a, b) => (o as usize, prod(a, b)),
        Ins::Div(o, a, b) => (o as usize, (d(a) - m0(v(o), d(b))) / v(b)),
        Ins::Powf(o, a, b) => {
            let (x, y, p) = (v(a), v(b), v(o));
            // d(x^y) = y x^(y−1) dx + x^y ln x dy
            let dx = if d(a) == 0.0 {
                0.0
            } else {
                y * x.powf(y - 1.0) * d(a)
            };
            let dy = m0(p * x.ln(), d(b));
            (o as usize, dx + dy)
        }
        Ins::Powi(o, a, i) => {
            let dv = if i == 0 {
                0.0
            } else {
                m0(f64::from(i) * v(a).powi(i - 1), d(a))
            };
            (o as usize, dv)
        }
        Ins::Neg(o, a) => (o as usize, -d(a)),
        Ins::F1(o, a, f) => (o as usize, d1(f, v(a), v(o), d(a))),
        Ins::F2(o, a, b, f) => (o as usize, d2(f, v(a), v(b), v(o), d(a), d(b))),
        Ins::Norm(o, off, len) => {
            let xs = &args[off as usize..(off + len) as usize];
            (o as usize, dnorm(xs.iter().map(|&x| (v(x), d(x))), v(o)))
        }
        Ins::Norm2(o, a, b) => (
            o as usize,
            dnorm([(v(a), d(a)), (v(b), d(b))].into_iter(), v(o)),
        ),
        Ins::MulAdd(o, a, b, c) => (o as usize, prod(a, b) + d(c)),
        Ins::MulSub(o, a, b, c) => (o as usize, prod(a, b) - d(c)),
        Ins::SubMul(o, c, a, b) => (o as usize, d(c) - prod(a, b)),
    }
}
