//! Expressions of `system = "custom"` plants: parse once, compile to a flat instruction list
//! over a register slice, evaluate without allocating.
//!
//! Grammar (precedence from loosest to tightest; binary operators are left-associative
//! except `^`):
//!
//! ```text
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := atom ('^' unary)?            right-associative: 2^3^2 = 2^9, -x^2 = -(x^2)
//! atom    := number | name | function '(' sum (',' sum)* ')' | '(' sum ')'
//! ```
//!
//! Names are the variables `t`, `z1…zn`, `u1…um`, `s1…sm` (1-based, as in the paper), the
//! plant's `[plant.params]` and the constants `pi` and `e`. Functions: [`Func`].
//!
//! Compilation folds constant sub-expressions (parameters included: a program is compiled
//! for one set of parameter values), shares repeated sub-expressions within one program
//! (`sin(2*t)` written twice is computed once) and keeps the written order of every
//! operation otherwise, so that `a*b*c` is `(a*b)*c` exactly as the equivalent Rust is.
//! `x^2` and `x^3` are products (`x*x`, `x*x*x`), other integer powers `powi`, the rest `powf`.
//! A product read by exactly one sum or difference is then fused into it (one instruction, the
//! same two roundings).

mod jacobian;
mod parse;

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;

pub use parse::{parse, Ast, AstKind, BinOp, MAX_DEPTH};

/// An error inside one expression: a 1-based character column and what is wrong.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ExprError {
    /// 1-based column (in characters) in the expression text.
    pub col: usize,
    /// What is wrong.
    pub message: String,
}

impl ExprError {
    /// An error at `col`.
    pub fn new(col: usize, message: impl Into<String>) -> Self {
        Self {
            col,
            message: message.into(),
        }
    }
}

impl fmt::Display for ExprError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "column {}: {}", self.col, self.message)
    }
}

impl std::error::Error for ExprError {}

macro_rules! funcs {
    ($( $v:ident = $name:literal, $lo:expr, $hi:expr, $doc:literal; )*) => {
        /// The functions of the expression language.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        pub enum Func {
            $( #[doc = $doc] $v, )*
        }
        impl Func {
            /// The function of a name.
            pub fn from_name(s: &str) -> Option<Self> {
                match s { $( $name => Some(Self::$v), )* _ => None }
            }
            /// Its name in expressions.
            pub fn name(self) -> &'static str {
                match self { $( Self::$v => $name, )* }
            }
            /// Every function name, in table order.
            pub fn names() -> Vec<&'static str> {
                vec![$( $name, )*]
            }
            /// (fewest, most) arguments; `None` = any number.
            pub fn arity(self) -> (usize, Option<usize>) {
                match self { $( Self::$v => ($lo, $hi), )* }
            }
            /// One-line description.
            pub fn doc(self) -> &'static str {
                match self { $( Self::$v => $doc, )* }
            }
        }
    };
}

funcs! {
    Sin = "sin", 1, Some(1), "sine (radians)";
    Cos = "cos", 1, Some(1), "cosine";
    Tan = "tan", 1, Some(1), "tangent";
    Asin = "asin", 1, Some(1), "arc sine";
    Acos = "acos", 1, Some(1), "arc cosine";
    Atan = "atan", 1, Some(1), "arc tangent";
    Atan2 = "atan2", 2, Some(2), "atan2(y, x): angle of (x, y) in (−π, π]";
    Sinh = "sinh", 1, Some(1), "hyperbolic sine";
    Cosh = "cosh", 1, Some(1), "hyperbolic cosine";
    Tanh = "tanh", 1, Some(1), "hyperbolic tangent";
    Exp = "exp", 1, Some(1), "e^x";
    Ln = "ln", 1, Some(1), "natural logarithm";
    Log = "log", 1, Some(1), "natural logarithm (same as ln)";
    Log10 = "log10", 1, Some(1), "base-10 logarithm";
    Sqrt = "sqrt", 1, Some(1), "square root";
    Cbrt = "cbrt", 1, Some(1), "cube root";
    Abs = "abs", 1, Some(1), "absolute value";
    Sign = "sign", 1, Some(1), "sign: −1, 0 (at ±0) or 1";
    Sat = "sat", 1, Some(1), "saturation: clamp to [−1, 1]";
    Floor = "floor", 1, Some(1), "largest integer ≤ x";
    Ceil = "ceil", 1, Some(1), "smallest integer ≥ x";
    Min = "min", 2, Some(2), "smaller of two";
    Max = "max", 2, Some(2), "larger of two";
    Hypot = "hypot", 2, Some(2), "hypot(x, y) = √(x² + y²) without overflow";
    Norm = "norm", 1, None, "Euclidean norm of its arguments, as the built-in plants compute ‖s‖";
}

/// Where the variables live in the register slice of a [`Program`]: `t` at 0, `z1…zn` at
/// 1…n, `u1…um` at n+1…n+m, `s1…sm` at n+m+1…n+2m.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// n, number of states.
    pub n: usize,
    /// m, number of inputs.
    pub m: usize,
}

impl Layout {
    /// Registers taken by the variables: 1 + n + 2m.
    pub fn inputs(&self) -> usize {
        1 + self.n + 2 * self.m
    }
}

/// What an expression may refer to.
#[derive(Clone, Copy, Debug)]
pub struct Scope<'a> {
    /// The variable layout.
    pub layout: Layout,
    /// `u1…um` allowed (only in the uncertainty d).
    pub allow_u: bool,
    /// `s1…sm` allowed (only in the uncertainty d).
    pub allow_s: bool,
    /// Named constants (`[plant.params]`), folded into the program.
    pub params: &'a [(String, f64)],
    /// What the expression is, for messages ("the drift f(t, z)").
    pub what: &'a str,
    /// The letter of the state variables: `'z'` (`z1…zn`, regular-form coordinates, the
    /// custom plants) or `'x'` (`x1…xn`, the file's coordinates of a `system = "linear"`
    /// plant, whose expressions are evaluated at `x = T⁻¹ z`, eq. 4).
    pub state: char,
}

/// Names that the language reserves (variables aside): constants and functions.
pub fn is_reserved(name: &str) -> bool {
    matches!(name, "pi" | "e" | "t") || Func::from_name(name).is_some() || var_index(name).is_some()
}

/// `z3` → ('z', 3) (with `state = 'z'`; `x3` → ('z', 3) with `state = 'x'`: the state
/// letter is reported as `'z'`, the register block of the states).
fn var_index_in(name: &str, state: char) -> Option<(char, usize)> {
    let (c, i) = var_index_any(name)?;
    if c == state {
        Some(('z', i))
    } else if matches!(c, 'u' | 's') {
        Some((c, i))
    } else {
        None
    }
}

/// `z3` → ('z', 3) for the reserved letters z, u, s.
fn var_index(name: &str) -> Option<(char, usize)> {
    var_index_any(name).filter(|(c, _)| *c != 'x')
}

/// Whether `name` is a state variable `x1`, `x2`, … of the file's coordinates (reserved in
/// `[plant.params]` of a `system = "linear"` plant, whose expressions read them).
pub fn is_x_variable(name: &str) -> bool {
    var_index_any(name).is_some_and(|(c, _)| c == 'x')
}

/// `z3`/`x3`/`u3`/`s3` → (letter, 3).
fn var_index_any(name: &str) -> Option<(char, usize)> {
    let mut ch = name.chars();
    let c = ch.next()?;
    if !matches!(c, 'z' | 'x' | 'u' | 's') {
        return None;
    }
    let rest = ch.as_str();
    if rest.is_empty() || !rest.chars().all(|d| d.is_ascii_digit()) || rest.starts_with('0') {
        return None;
    }
    rest.parse().ok().map(|i| (c, i))
}

/// A compiled instruction `d = op(a, b)` over registers with indices of type `I` (`I` as
/// compiled; `u8` for the evaluator's fixed 256-register file, see [`Evaluator`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op<I> {
    Add(I, I, I),
    Sub(I, I, I),
    Mul(I, I, I),
    Div(I, I, I),
    Powf(I, I, I),
    Powi(I, I, i32),
    Neg(I, I),
    F1(I, I, Func),
    F2(I, I, I, Func),
    /// `norm` of `args[off..off+len]`.
    Norm(I, u32, u32),
    /// `norm` of two registers.
    Norm2(I, I, I),
    /// `d = a*b + c` (two roundings, as written: a product used once, fused by [`fuse`]).
    MulAdd(I, I, I, I),
    /// `d = a*b - c`.
    MulSub(I, I, I, I),
    /// `d = c - a*b` (fields: d, c, a, b).
    SubMul(I, I, I, I),
}

/// The instructions as compiled.
type Ins = Op<u32>;

/// A register index.
trait Reg: Copy {
    fn ix(self) -> usize;
}
impl Reg for u32 {
    #[inline(always)]
    fn ix(self) -> usize {
        self as usize
    }
}
impl Reg for u8 {
    #[inline(always)]
    fn ix(self) -> usize {
        usize::from(self)
    }
}

/// Registers in the evaluator's fixed-size file: a `u8` index into it needs no bounds check.
const SMALL_REGS: usize = 256;

/// `code` with `u8` register indices, when every index fits.
fn narrow(code: &[Ins], args: &[u32]) -> Option<(Vec<Op<u8>>, Vec<u8>)> {
    let n = |r: u32| u8::try_from(r).ok();
    let mut out = Vec::with_capacity(code.len());
    for ins in code {
        out.push(match *ins {
            Op::Add(d, a, b) => Op::Add(n(d)?, n(a)?, n(b)?),
            Op::Sub(d, a, b) => Op::Sub(n(d)?, n(a)?, n(b)?),
            Op::Mul(d, a, b) => Op::Mul(n(d)?, n(a)?, n(b)?),
            Op::Div(d, a, b) => Op::Div(n(d)?, n(a)?, n(b)?),
            Op::Powf(d, a, b) => Op::Powf(n(d)?, n(a)?, n(b)?),
            Op::Powi(d, a, i) => Op::Powi(n(d)?, n(a)?, i),
            Op::Neg(d, a) => Op::Neg(n(d)?, n(a)?),
            Op::F1(d, a, f) => Op::F1(n(d)?, n(a)?, f),
            Op::F2(d, a, b, f) => Op::F2(n(d)?, n(a)?, n(b)?, f),
            Op::Norm(d, off, len) => Op::Norm(n(d)?, off, len),
            Op::Norm2(d, a, b) => Op::Norm2(n(d)?, n(a)?, n(b)?),
            Op::MulAdd(d, a, b, c) => Op::MulAdd(n(d)?, n(a)?, n(b)?, n(c)?),
            Op::MulSub(d, a, b, c) => Op::MulSub(n(d)?, n(a)?, n(b)?, n(c)?),
            Op::SubMul(d, c, a, b) => Op::SubMul(n(d)?, n(c)?, n(a)?, n(b)?),
        });
    }
    let args = args.iter().map(|&a| n(a)).collect::<Option<Vec<_>>>()?;
    Some((out, args))
}

/// Executes `code` over the registers `r` (the one interpreter loop, for both index widths).
#[inline(always)]
fn exec<I: Reg, R: ?Sized + std::ops::IndexMut<usize, Output = f64>>(
    code: &[Op<I>],
    args: &[I],
    r: &mut R,
) {
    for ins in code {
        match *ins {
            Op::Add(d, a, b) => r[d.ix()] = r[a.ix()] + r[b.ix()],
            Op::Sub(d, a, b) => r[d.ix()] = r[a.ix()] - r[b.ix()],
            Op::Mul(d, a, b) => r[d.ix()] = r[a.ix()] * r[b.ix()],
            Op::Div(d, a, b) => r[d.ix()] = r[a.ix()] / r[b.ix()],
            Op::Powf(d, a, b) => r[d.ix()] = r[a.ix()].powf(r[b.ix()]),
            Op::Powi(d, a, i) => r[d.ix()] = r[a.ix()].powi(i),
            Op::Neg(d, a) => r[d.ix()] = -r[a.ix()],
            Op::F1(d, a, f) => r[d.ix()] = f1(f, r[a.ix()]),
            Op::F2(d, a, b, f) => r[d.ix()] = f2(f, r[a.ix()], r[b.ix()]),
            Op::MulAdd(d, a, b, c) => r[d.ix()] = r[a.ix()] * r[b.ix()] + r[c.ix()],
            Op::MulSub(d, a, b, c) => r[d.ix()] = r[a.ix()] * r[b.ix()] - r[c.ix()],
            Op::SubMul(d, c, a, b) => r[d.ix()] = r[c.ix()] - r[a.ix()] * r[b.ix()],
            Op::Norm2(d, a, b) => {
                let (x, y) = (r[a.ix()], r[b.ix()]);
                // the common case of `norm` inline (0 + x² + y² = x² + y², as `norm`)
                let ss = x * x + y * y;
                r[d.ix()] = if ss.is_finite() && ss * (f64::MAX * f64::EPSILON) >= 1.0 {
                    ss.sqrt()
                } else {
                    norm([x, y].into_iter())
                };
            }
            Op::Norm(d, off, len) => {
                let xs = &args[off as usize..(off + len) as usize];
                r[d.ix()] = norm(xs.iter().map(|&a| r[a.ix()]));
            }
        }
    }
}

/// Key of an instruction without its destination, for sharing repeated sub-expressions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Bin(u8, u32, u32),
    Powi(u32, i32),
    Neg(u32),
    F1(Func, u32),
    F2(Func, u32, u32),
}

/// Several expressions compiled together into one instruction list (shared registers, shared
/// sub-expressions); evaluated by [`Program::run`].
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    layout: Layout,
    code: Vec<Ins>,
    args: Vec<u32>,
    /// Initial register contents: variables (0), then constants, then temporaries (0).
    init: Vec<f64>,
    /// The register of each output.
    outputs: Vec<u32>,
    /// Whether any instruction or output reads a variable other than constants (per output).
    depends: Vec<bool>,
    uses_t: bool,
    uses_z: bool,
    /// Whether any program input `u…` or `s…` is allowed (the uncertainty's scope): only then
    /// does [`Evaluator::eval`] copy them into the registers.
    reads_us: bool,
}

struct Compiler<'a> {
    scope: Scope<'a>,
    code: Vec<Ins>,
    args: Vec<u32>,
    /// Register values known at compile time (constants and folded results).
    regs: Vec<Option<f64>>,
    consts: HashMap<u64, u32>,
    cse: HashMap<Key, u32>,
    uses_t: bool,
    uses_z: bool,
}

impl Compiler<'_> {
    fn constant(&mut self, x: f64) -> u32 {
        let bits = x.to_bits();
        if let Some(&r) = self.consts.get(&bits) {
            return r;
        }
        let r = self.regs.len() as u32;
        self.regs.push(Some(x));
        self.consts.insert(bits, r);
        r
    }
    fn known(&self, r: u32) -> Option<f64> {
        self.regs[r as usize]
    }
    fn emit(&mut self, key: Key, make: impl FnOnce(u32) -> Ins) -> u32 {
        if let Some(&r) = self.cse.get(&key) {
            return r;
        }
        let r = self.regs.len() as u32;
        self.regs.push(None);
        self.code.push(make(r));
        self.cse.insert(key, r);
        r
    }

    fn name(&mut self, name: &str, col: usize) -> Result<u32, ExprError> {
        let Layout { n, m } = self.scope.layout;
        if let Some((_, x)) = self.scope.params.iter().find(|(p, _)| p == name) {
            return Ok(self.constant(*x));
        }
        match name {
            "t" => {
                self.uses_t = true;
                return Ok(0);
            }
            "pi" => return Ok(self.constant(std::f64::consts::PI)),
            "e" => return Ok(self.constant(std::f64::consts::E)),
            _ => {}
        }
        let st = self.scope.state;
        if let Some((c, i)) = var_index_in(name, st) {
            let states = format!("states {st}1…{st}n");
            let (count, base, what) = match c {
                'z' => (n, 1, states.as_str()),
                'u' => (m, 1 + n, "inputs u1…um"),
                _ => (m, 1 + n + m, "sliding variables s1…sm"),
            };
            if i > count {
                return Err(ExprError::new(
                    col,
                    format!(
                        "unknown variable `{name}`: the plant has {what} with n = {n}, m = {m}"
                    ),
                ));
            }
            if c == 'u' && !self.scope.allow_u {
                return Err(ExprError::new(
                    col,
                    format!(
                        "`{name}`: {} may not depend on the input u (only the uncertainty d(t, z, u, s) may use u1…um)",
                        self.scope.what
                    ),
                ));
            }
            if c == 's' && !self.scope.allow_s {
                return Err(ExprError::new(
                    col,
                    format!(
                        "`{name}`: {} may not depend on the sliding variable s (only the uncertainty d(t, z, u, s) may use s1…sm)",
                        self.scope.what
                    ),
                ));
            }
            if c == 'z' {
                self.uses_z = true;
            }
            return Ok((base + i - 1) as u32);
        }
        let params: Vec<&str> = self.scope.params.iter().map(|(p, _)| p.as_str()).collect();
        let other = if st == 'x' { 'z' } else { 'x' };
        let hint = if Func::from_name(name).is_some() {
            format!(" (`{name}` is a function: write `{name}(…)`)")
        } else if var_index_any(name).is_some_and(|(c, _)| c == other) {
            if st == 'x' {
                format!(" (this plant's expressions are written in the file's coordinates x: `x{}`, not z)", &name[1..])
            } else {
                format!(" (the states of this plant are z1…z{n})")
            }
        } else if params.is_empty() {
            String::new()
        } else {
            format!(" (parameters: {})", params.join(", "))
        };
        Err(ExprError::new(
            col,
            format!("unknown variable `{name}`: not t, {st}1…{st}{n}, u1…u{m}, s1…s{m}, pi, e or a [plant.params] name{hint}"),
        ))
    }

    fn node(&mut self, ast: &Ast) -> Result<u32, ExprError> {
        Ok(match &ast.kind {
            AstKind::Num(x) => self.constant(*x),
            AstKind::Name(s) => self.name(s, ast.col)?,
            AstKind::Neg(x) => {
                let a = self.node(x)?;
                match self.known(a) {
                    Some(v) => self.constant(-v),
                    None => self.emit(Key::Neg(a), |d| Ins::Neg(d, a)),
                }
            }
            AstKind::Bin(op, l, r) => {
                let a = self.node(l)?;
                if *op == BinOp::Pow {
                    let b = self.node(r)?;
                    return Ok(self.pow(a, b));
                }
                let b = self.node(r)?;
                if let (Some(x), Some(y)) = (self.known(a), self.known(b)) {
                    return Ok(self.constant(bin(*op, x, y)));
                }
                let code = *op as u8;
                let key = Key::Bin(code, a, b);
                match op {
                    BinOp::Add => self.emit(key, |d| Ins::Add(d, a, b)),
                    BinOp::Sub => self.emit(key, |d| Ins::Sub(d, a, b)),
                    BinOp::Mul => self.emit(key, |d| Ins::Mul(d, a, b)),
                    BinOp::Div => self.emit(key, |d| Ins::Div(d, a, b)),
                    BinOp::Pow => unreachable!("handled above"),
                }
            }
            AstKind::Call(f, args) => {
                let regs = args
                    .iter()
                    .map(|x| self.node(x))
                    .collect::<Result<Vec<_>, _>>()?;
                let vals: Option<Vec<f64>> = regs.iter().map(|&r| self.known(r)).collect();
                if let Some(v) = vals {
                    return Ok(self.constant(call(*f, &v)));
                }
                match (f, regs.as_slice()) {
                    (Func::Norm, &[a, b]) => {
                        self.emit(Key::F2(Func::Norm, a, b), |d| Ins::Norm2(d, a, b))
                    }
                    (Func::Norm, _) => {
                        let off = self.args.len() as u32;
                        let len = regs.len() as u32;
                        self.args.extend_from_slice(&regs);
                        let r = self.regs.len() as u32;
                        self.regs.push(None);
                        self.code.push(Ins::Norm(r, off, len));
                        r
                    }
                    (_, &[a]) => self.emit(Key::F1(*f, a), |d| Ins::F1(d, a, *f)),
                    (_, &[a, b]) => self.emit(Key::F2(*f, a, b), |d| Ins::F2(d, a, b, *f)),
                    _ => unreachable!("arity checked by the parser"),
                }
            }
        })
    }

    fn pow(&mut self, a: u32, b: u32) -> u32 {
        match (self.known(a), self.known(b)) {
            (Some(x), Some(y)) => self.constant(pow(x, y)),
            (_, Some(2.0)) => self.emit(Key::Bin(BinOp::Mul as u8, a, a), |d| Ins::Mul(d, a, a)),
            (_, Some(3.0)) => {
                let sq = self.emit(Key::Bin(BinOp::Mul as u8, a, a), |d| Ins::Mul(d, a, a));
                self.emit(Key::Bin(BinOp::Mul as u8, sq, a), |d| Ins::Mul(d, sq, a))
            }
            (_, Some(1.0)) => a,
            (_, Some(y)) if y.fract() == 0.0 && y.abs() <= i32::MAX as f64 => {
                let i = y as i32;
                self.emit(Key::Powi(a, i), |d| Ins::Powi(d, a, i))
            }
            _ => self.emit(Key::Bin(BinOp::Pow as u8, a, b), |d| Ins::Powf(d, a, b)),
        }
    }
}

#[inline]
fn bin(op: BinOp, x: f64, y: f64) -> f64 {
    match op {
        BinOp::Add => x + y,
        BinOp::Sub => x - y,
        BinOp::Mul => x * y,
        BinOp::Div => x / y,
        BinOp::Pow => pow(x, y),
    }
}

#[inline]
fn pow(x: f64, y: f64) -> f64 {
    if y == 2.0 {
        x * x
    } else if y == 3.0 {
        x * x * x
    } else if y.fract() == 0.0 && y.abs() <= i32::MAX as f64 {
        x.powi(y as i32)
    } else {
        x.powf(y)
    }
}

/// `norm` as the built-in plants compute `‖s‖` (`Σ xᵢ²` from left to right, then `sqrt`; a
/// scaled sum when the plain sum would under- or overflow).
#[inline]
fn norm(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let ss = xs.clone().fold(0.0, |acc, x| acc + x * x);
    let big = f64::MAX * f64::EPSILON;
    if ss.is_finite() && ss * big >= 1.0 {
        return ss.sqrt();
    }
    let scale = xs.clone().fold(0.0f64, |acc, x| acc.max(x.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return if xs.clone().any(f64::is_nan) {
            f64::NAN
        } else {
            scale
        };
    }
    scale
        * xs.fold(0.0, |acc, x| acc + (x / scale) * (x / scale))
            .sqrt()
}

#[inline]
fn f1(f: Func, x: f64) -> f64 {
    match f {
        Func::Sin => x.sin(),
        Func::Cos => x.cos(),
        Func::Tan => x.tan(),
        Func::Asin => x.asin(),
        Func::Acos => x.acos(),
        Func::Atan => x.atan(),
        Func::Sinh => x.sinh(),
        Func::Cosh => x.cosh(),
        Func::Tanh => x.tanh(),
        Func::Exp => x.exp(),
        Func::Ln | Func::Log => x.ln(),
        Func::Log10 => x.log10(),
        Func::Sqrt => x.sqrt(),
        Func::Cbrt => x.cbrt(),
        Func::Abs => x.abs(),
        Func::Sign => {
            if x > 0.0 {
                1.0
            } else if x < 0.0 {
                -1.0
            } else {
                x * 0.0 // ±0, NaN stays NaN
            }
        }
        Func::Sat => {
            if x.is_nan() {
                x
            } else {
                x.clamp(-1.0, 1.0)
            }
        }
        Func::Floor => x.floor(),
        Func::Ceil => x.ceil(),
        Func::Norm => x.abs(),
        Func::Atan2 | Func::Min | Func::Max | Func::Hypot => f64::NAN,
    }
}

#[inline]
fn f2(f: Func, x: f64, y: f64) -> f64 {
    match f {
        Func::Atan2 => x.atan2(y),
        Func::Min => x.min(y),
        Func::Max => x.max(y),
        Func::Hypot => x.hypot(y),
        _ => f64::NAN,
    }
}

fn call(f: Func, v: &[f64]) -> f64 {
    match (f, v) {
        (Func::Norm, _) => norm(v.iter().copied()),
        (_, &[x]) => f1(f, x),
        (_, &[x, y]) => f2(f, x, y),
        _ => f64::NAN,
    }
}

/// Whether `ast` reads a variable (t, z, u or s) rather than only numbers and parameters.
fn reads_variable(ast: &Ast, params: &[(String, f64)]) -> bool {
    match &ast.kind {
        AstKind::Num(_) => false,
        AstKind::Name(s) => {
            !params.iter().any(|(p, _)| p == s) && !matches!(s.as_str(), "pi" | "e")
        }
        AstKind::Neg(x) => reads_variable(x, params),
        AstKind::Bin(_, a, b) => reads_variable(a, params) || reads_variable(b, params),
        AstKind::Call(_, a) => a.iter().any(|x| reads_variable(x, params)),
    }
}

/// Evaluates `ast` by walking the tree, with the variables `vars` (see [`Layout`]) and the
/// names of `scope` (which must have compiled it), and reports the innermost sub-expression
/// whose operands are finite but whose value is not (`ln(z1 - 2)` at z1 = 2: its column and
/// value): the check "finite at z(0)" of a scenario. Same arithmetic as [`Program::run`].
pub fn eval_located(ast: &Ast, scope: &Scope<'_>, vars: &[f64]) -> Result<f64, ExprError> {
    let bad = |what: String, v: f64| {
        Err(ExprError::new(
            ast.col,
            format!("{what} is {v} here (not finite)"),
        ))
    };
    let v = match &ast.kind {
        AstKind::Num(x) => *x,
        AstKind::Name(s) => {
            if let Some((_, x)) = scope.params.iter().find(|(p, _)| p == s) {
                *x
            } else {
                match s.as_str() {
                    "t" => vars[0],
                    "pi" => std::f64::consts::PI,
                    "e" => std::f64::consts::E,
                    _ => {
                        let Some((c, i)) = var_index_in(s, scope.state) else {
                            return Err(ExprError::new(ast.col, format!("unknown name `{s}`")));
                        };
                        let Layout { n, m } = scope.layout;
                        let base = match c {
                            'z' => 1,
                            'u' => 1 + n,
                            _ => 1 + n + m,
                        };
                        vars[base + i - 1]
                    }
                }
            }
        }
        AstKind::Neg(x) => -eval_located(x, scope, vars)?,
        AstKind::Bin(op, l, r) => {
            let (x, y) = (eval_located(l, scope, vars)?, eval_located(r, scope, vars)?);
            let v = bin(*op, x, y);
            if !v.is_finite() {
                let sym = match op {
                    BinOp::Add => "+",
                    BinOp::Sub => "-",
                    BinOp::Mul => "*",
                    BinOp::Div => "/",
                    BinOp::Pow => "^",
                };
                return bad(format!("`{x} {sym} {y}`"), v);
            }
            v
        }
        AstKind::Call(f, args) => {
            let v = args
                .iter()
                .map(|a| eval_located(a, scope, vars))
                .collect::<Result<Vec<_>, _>>()?;
            let r = call(*f, &v);
            if !r.is_finite() {
                let a: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                return bad(format!("`{}({})`", f.name(), a.join(", ")), r);
            }
            r
        }
    };
    if !v.is_finite() {
        return bad("the value".into(), v);
    }
    Ok(v)
}

/// Compiles the parsed expressions `asts` (one output each) in `scope`. The error carries the
/// index of the failing expression.
pub fn compile(asts: &[Ast], scope: Scope<'_>) -> Result<Program, (usize, ExprError)> {
    let mut c = Compiler {
        scope,
        code: Vec::new(),
        args: Vec::new(),
        regs: vec![None; scope.layout.inputs()],
        consts: HashMap::new(),
        cse: HashMap::new(),
        uses_t: false,
        uses_z: false,
    };
    let mut outputs = Vec::with_capacity(asts.len());
    let mut depends = Vec::with_capacity(asts.len());
    for (i, a) in asts.iter().enumerate() {
        outputs.push(c.node(a).map_err(|e| (i, e))?);
        depends.push(reads_variable(a, scope.params));
    }
    let init: Vec<f64> = c.regs.iter().map(|r| r.unwrap_or(0.0)).collect();
    let code = fuse(c.code, &c.args, &outputs, init.len());
    Ok(Program {
        layout: scope.layout,
        code,
        args: c.args,
        init,
        outputs,
        depends,
        uses_t: c.uses_t,
        uses_z: c.uses_z,
        reads_us: scope.allow_u || scope.allow_s,
    })
}

/// The registers an instruction reads.
fn operands(ins: &Ins, args: &[u32], mut f: impl FnMut(u32)) {
    match *ins {
        Ins::Add(_, a, b)
        | Ins::Sub(_, a, b)
        | Ins::Mul(_, a, b)
        | Ins::Div(_, a, b)
        | Ins::Powf(_, a, b)
        | Ins::F2(_, a, b, _)
        | Ins::Norm2(_, a, b) => {
            f(a);
            f(b);
        }
        Ins::Powi(_, a, _) | Ins::Neg(_, a) | Ins::F1(_, a, _) => f(a),
        Ins::Norm(_, off, len) => args[off as usize..(off + len) as usize]
            .iter()
            .for_each(|&a| f(a)),
        Ins::MulAdd(_, a, b, c) | Ins::MulSub(_, a, b, c) | Ins::SubMul(_, c, a, b) => {
            f(a);
            f(b);
            f(c);
        }
    }
}

/// Peephole pass: a product read only by one sum or difference moves into it (`MulAdd`,
/// `MulSub`, `SubMul`), so that one dispatch does both operations. The arithmetic is unchanged
/// (the product is rounded, then the sum: two roundings, not a fused multiply-add; `x + y` and
/// `y + x` are the same in IEEE arithmetic). Registers are written once (SSA), so the product's
/// operands still hold their values where the sum is.
fn fuse(code: Vec<Ins>, args: &[u32], outputs: &[u32], nregs: usize) -> Vec<Ins> {
    let mut uses = vec![0u32; nregs];
    for ins in &code {
        operands(ins, args, |r| uses[r as usize] += 1);
    }
    for &o in outputs {
        uses[o as usize] += 1;
    }
    // the instruction defining each register, when it is a product read exactly once
    let mut product: Vec<Option<(usize, u32, u32)>> = vec![None; nregs];
    for (i, ins) in code.iter().enumerate() {
        if let Ins::Mul(d, a, b) = *ins {
            if uses[d as usize] == 1 {
                product[d as usize] = Some((i, a, b));
            }
        }
    }
    let mut dead = vec![false; code.len()];
    let mut out = code.clone();
    for (i, ins) in code.iter().enumerate() {
        let mut take = |r: u32| {
            let p = product[r as usize].take();
            if let Some((j, _, _)) = p {
                dead[j] = true;
            }
            p
        };
        out[i] = match *ins {
            Ins::Add(d, x, y) => match take(x) {
                Some((_, a, b)) => Ins::MulAdd(d, a, b, y),
                None => match take(y) {
                    Some((_, a, b)) => Ins::MulAdd(d, a, b, x),
                    None => *ins,
                },
            },
            Ins::Sub(d, x, y) => match take(x) {
                Some((_, a, b)) => Ins::MulSub(d, a, b, y),
                None => match take(y) {
                    Some((_, a, b)) => Ins::SubMul(d, x, a, b),
                    None => *ins,
                },
            },
            other => other,
        };
    }
    out.into_iter()
        .zip(dead)
        .filter_map(|(ins, d)| (!d).then_some(ins))
        .collect()
}

/// Parses and compiles `texts` together; the error carries the index of the failing text.
pub fn compile_texts(texts: &[&str], scope: Scope<'_>) -> Result<Program, (usize, ExprError)> {
    let asts = texts
        .iter()
        .enumerate()
        .map(|(i, t)| parse(t).map_err(|e| (i, e)))
        .collect::<Result<Vec<_>, _>>()?;
    compile(&asts, scope)
}

impl Program {
    /// Number of outputs.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }
    /// `true` when there are no outputs.
    pub fn is_empty(&self) -> bool {
        self.outputs.is_empty()
    }
    /// Number of instructions executed per evaluation (after folding and sharing).
    pub fn instructions(&self) -> usize {
        self.code.len()
    }
    /// Number of registers ([`Program::registers`] has this length).
    pub fn register_count(&self) -> usize {
        self.init.len()
    }
    /// Whether output `i` depends on a variable (false: a constant after folding).
    pub fn output_depends(&self, i: usize) -> bool {
        self.depends[i]
    }
    /// Whether any output reads t / any z.
    pub fn uses(&self) -> (bool, bool) {
        (self.uses_t, self.uses_z)
    }
    /// A fresh register slice (constants in place) for [`Program::run`].
    pub fn registers(&self) -> Vec<f64> {
        self.init.clone()
    }
    /// The layout of the variables.
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Evaluates every output into `out` (length [`Program::len`]) from the registers `r`
    /// (from [`Program::registers`]) whose variable part the caller has filled (see
    /// [`Layout`]). Allocates nothing.
    #[inline]
    pub fn run(&self, r: &mut [f64], out: &mut [f64]) {
        exec(&self.code, &self.args, r);
        for (o, &reg) in out.iter_mut().zip(&self.outputs) {
            *o = r[reg as usize];
        }
    }
}

/// A [`Program`] with its own registers, evaluable through `&self` (the registers sit in a
/// `RefCell`; evaluation allocates nothing). A program with at most 256 registers (every
/// plant of the shipped files) runs over a fixed-size register file with `u8` indices, which
/// needs no bounds checks; a larger one over a slice.
#[derive(Clone, Debug)]
pub struct Evaluator {
    prog: Program,
    regs: Registers,
}

#[derive(Clone, Debug)]
enum Registers {
    /// `code` and `args` of the program with `u8` indices, and the fixed register file.
    Small(Vec<Op<u8>>, Vec<u8>, RefCell<Box<[f64; SMALL_REGS]>>),
    Large(RefCell<Vec<f64>>),
}

impl Evaluator {
    /// Wraps a program.
    pub fn new(prog: Program) -> Self {
        let init = prog.registers();
        let small = if init.len() <= SMALL_REGS {
            narrow(&prog.code, &prog.args)
        } else {
            None
        };
        let regs = match small {
            Some((code, args)) => {
                let mut r = Box::new([0.0; SMALL_REGS]);
                r[..init.len()].copy_from_slice(&init);
                Registers::Small(code, args, RefCell::new(r))
            }
            None => Registers::Large(RefCell::new(init)),
        };
        Self { prog, regs }
    }
    /// The program.
    pub fn program(&self) -> &Program {
        &self.prog
    }
    /// [`Program::jacobian`]: `∂outᵢ/∂zⱼ` at `(t, z, u, s)`, row-major, exact (dual numbers).
    pub fn jacobian(&self, t: f64, z: &[f64], u: &[f64], s: &[f64]) -> Vec<f64> {
        self.prog.jacobian(t, z, u, s)
    }
    /// Evaluates at `(t, z, u, s)`; `u`, `s` may be empty (then they read as 0; a program
    /// that may not use them never reads them).
    #[inline]
    pub fn eval(&self, t: f64, z: &[f64], u: &[f64], s: &[f64], out: &mut [f64]) {
        match &self.regs {
            Registers::Small(code, args, r) => {
                let mut r = r.borrow_mut();
                self.load(&mut r[..], t, z, u, s);
                exec(code, args, &mut **r);
                for (o, &reg) in out.iter_mut().zip(&self.prog.outputs) {
                    *o = r[reg as usize];
                }
            }
            Registers::Large(r) => {
                let mut r = r.borrow_mut();
                self.load(&mut r, t, z, u, s);
                self.prog.run(&mut r, out);
            }
        }
    }

    /// Writes the variables into their registers ([`Layout`]).
    #[inline(always)]
    fn load(&self, r: &mut [f64], t: f64, z: &[f64], u: &[f64], s: &[f64]) {
        let Layout { n, m } = self.prog.layout;
        // element by element: a library `memcpy` call costs more than these few moves
        r[0] = t;
        for (x, &v) in r[1..=n].iter_mut().zip(z) {
            *x = v;
        }
        if self.prog.reads_us {
            let (ru, rs) = r[1 + n..1 + n + 2 * m].split_at_mut(m);
            for (i, x) in ru.iter_mut().enumerate() {
                *x = if u.len() == m { u[i] } else { 0.0 };
            }
            for (i, x) in rs.iter_mut().enumerate() {
                *x = if s.len() == m { s[i] } else { 0.0 };
            }
        }
    }
}

#[cfg(test)]
mod tests;
