//! Fixed-step explicit methods: forward Euler (order 1) and classical Runge–Kutta (order 4).

use crate::{
    check_dims, check_h, clip_step, first_non_finite, IntegrateError, NonFiniteSource, OdeSystem,
    Stats, Stepper,
};

fn non_finite(t: f64, v: &[f64], source_kind: NonFiniteSource) -> Result<(), IntegrateError> {
    match first_non_finite(v) {
        Some((component, value)) => Err(IntegrateError::NonFinite {
            t,
            component,
            value,
            source_kind,
        }),
        None => Ok(()),
    }
}

/// `out ← y + a k` up to the first non-finite entry of `k`, whose index it returns (`out` is
/// written before that index only).
///
/// The early exit also keeps the loop scalar: vectorised, it would load `k` in pairs straight
/// after the right-hand side stored it one entry at a time, and such loads wait for the stores
/// to retire (no store-to-load forwarding across the width change), which made the vectorised
/// loop slower despite executing fewer instructions.
#[inline(always)]
fn axpy_finite(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) -> Option<usize> {
    for (i, ((o, &yi), &ki)) in out.iter_mut().zip(y).zip(k).enumerate() {
        if !ki.is_finite() {
            return Some(i);
        }
        *o = yi + a * ki;
    }
    None
}

/// `out ← y + a k` for all entries: the rest of an [`axpy_finite`] that stopped at a
/// non-finite `k` (a trial stage is not checked; the new state is).
#[cold]
#[inline(never)]
fn axpy_rest(out: &mut [f64], y: &[f64], a: f64, k: &[f64]) {
    for ((o, &yi), &ki) in out.iter_mut().zip(y).zip(k) {
        *o = yi + a * ki;
    }
}

/// Forward Euler, `y ← y + h F(t, y)`: global error O(h).
#[derive(Clone, Debug)]
pub struct Euler {
    h: f64,
    dim: usize,
    k: Vec<f64>,
    stats: Stats,
}

impl Euler {
    /// A stepper of step size `h > 0` for systems of dimension `dim`.
    pub fn new(h: f64, dim: usize) -> Result<Self, IntegrateError> {
        check_h(h)?;
        Ok(Self {
            h,
            dim,
            k: vec![0.0; dim],
            stats: Stats::default(),
        })
    }
    /// The step size.
    pub fn h(&self) -> f64 {
        self.h
    }
    /// The dimension given at construction.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Resets the work counters.
    pub fn reset(&mut self) {
        self.stats = Stats::default();
    }
}

impl Stepper for Euler {
    fn name(&self) -> &'static str {
        "euler"
    }
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError> {
        check_dims(self.dim, sys, y)?;
        if t >= t_end {
            return Ok(t);
        }
        let (h, t_new, _) = clip_step(t, self.h, t_end);
        sys.rhs(t, y, &mut self.k);
        self.stats.rhs_evals += 1;
        non_finite(t, &self.k, NonFiniteSource::Derivative)?;
        // Form the new state in k (k ← y + h k) so that y survives an error.
        for (ki, &yi) in self.k.iter_mut().zip(y.iter()) {
            *ki = yi + h * *ki;
        }
        non_finite(t_new, &self.k, NonFiniteSource::State)?;
        y.copy_from_slice(&self.k);
        self.stats.accepted += 1;
        Ok(t_new)
    }
    fn stats(&self) -> &Stats {
        &self.stats
    }
    /// The new state is checked before it is stored.
    fn keeps_state_finite(&self) -> bool {
        true
    }
}

/// The classical fourth-order Runge–Kutta method: global error O(h⁴).
#[derive(Clone, Debug)]
pub struct Rk4 {
    h: f64,
    dim: usize,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
    stats: Stats,
}

impl Rk4 {
    /// A stepper of step size `h > 0` for systems of dimension `dim`.
    pub fn new(h: f64, dim: usize) -> Result<Self, IntegrateError> {
        check_h(h)?;
        Ok(Self {
            h,
            dim,
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
            stats: Stats::default(),
        })
    }
    /// The step size.
    pub fn h(&self) -> f64 {
        self.h
    }
    /// The dimension given at construction.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Resets the work counters.
    pub fn reset(&mut self) {
        self.stats = Stats::default();
    }
}

impl Stepper for Rk4 {
    fn name(&self) -> &'static str {
        "rk4"
    }
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError> {
        check_dims(self.dim, sys, y)?;
        if t >= t_end {
            return Ok(t);
        }
        let (h, t_new, _) = clip_step(t, self.h, t_end);
        let half = 0.5 * h;
        // Slices of the checked length n and zipped loops: no bounds checks. Each loop leaves
        // at its first non-finite entry (an error for k1 and the new state, a jump to the plain
        // remainder loop for k2, k3), so the finiteness checks cost one compare per entry and
        // the loops stay scalar (see `axpy_finite`).
        let n = self.dim;
        let y = &mut y[..n];
        let k1 = &mut self.k1[..n];
        let k2 = &mut self.k2[..n];
        let k3 = &mut self.k3[..n];
        let k4 = &mut self.k4[..n];
        let tmp = &mut self.tmp[..n];
        sys.rhs(t, y, k1);
        if let Some(i) = axpy_finite(tmp, y, half, k1) {
            return Err(IntegrateError::NonFinite {
                t,
                component: i,
                value: k1[i],
                source_kind: NonFiniteSource::Derivative,
            });
        }
        sys.rhs(t + half, tmp, k2);
        if let Some(i) = axpy_finite(tmp, y, half, k2) {
            axpy_rest(&mut tmp[i..], &y[i..], half, &k2[i..]);
        }
        sys.rhs(t + half, tmp, k3);
        if let Some(i) = axpy_finite(tmp, y, h, k3) {
            axpy_rest(&mut tmp[i..], &y[i..], h, &k3[i..]);
        }
        sys.rhs(t_new, tmp, k4);
        self.stats.rhs_evals += 4;
        let w = h / 6.0;
        for (i, (((((ti, &yi), &a), &b), &c), &d)) in tmp
            .iter_mut()
            .zip(y.iter())
            .zip(k1.iter())
            .zip(k2.iter())
            .zip(k3.iter())
            .zip(k4.iter())
            .enumerate()
        {
            let v = yi + w * (a + 2.0 * b + 2.0 * c + d);
            if !v.is_finite() {
                return Err(IntegrateError::NonFinite {
                    t: t_new,
                    component: i,
                    value: v,
                    source_kind: NonFiniteSource::State,
                });
            }
            *ti = v;
        }
        y.copy_from_slice(tmp);
        self.stats.accepted += 1;
        Ok(t_new)
    }
    fn stats(&self) -> &Stats {
        &self.stats
    }
    /// The new state is checked before it is stored.
    fn keeps_state_finite(&self) -> bool {
        true
    }
}

/// `true` when every entry is finite: one pass without an early exit (an OR over the
/// entries' "exponent all ones" tests), which the compiler keeps branch-free.
#[inline(always)]
fn all_finite<const D: usize>(v: &[f64; D]) -> bool {
    let mut bad = false;
    for &x in v {
        bad |= !x.is_finite();
    }
    !bad
}

/// The index of the first non-finite entry (called only when there is one).
#[cold]
#[inline(never)]
fn first_non_finite_index(v: &[f64]) -> usize {
    v.iter().position(|x| !x.is_finite()).unwrap_or(0)
}

/// [`Rk4`] for systems whose dimension `D` is known at compile time: the stages live in
/// stack arrays of length `D` and every loop has a constant trip count, so a monomorphised
/// closed loop (`ClosedLoop<P, C>` of fixed-size parts) compiles to straight-line stage code.
///
/// The arithmetic is that of [`Rk4`] operation for operation (stages, the finiteness checks
/// and their errors, the clipped last step, the counters), so both give the same bits
/// (`tests/rk4_fixed.rs`); only the dimension check differs in what it compares against.
#[derive(Clone, Debug)]
pub struct Rk4Fixed<const D: usize> {
    h: f64,
    stats: Stats,
}

impl<const D: usize> Rk4Fixed<D> {
    /// A stepper of step size `h > 0` for systems of dimension `D`.
    pub fn new(h: f64) -> Result<Self, IntegrateError> {
        check_h(h)?;
        Ok(Self {
            h,
            stats: Stats::default(),
        })
    }
    /// The step size.
    pub fn h(&self) -> f64 {
        self.h
    }
    /// Resets the work counters.
    pub fn reset(&mut self) {
        self.stats = Stats::default();
    }
}

impl<const D: usize> Stepper for Rk4Fixed<D> {
    fn name(&self) -> &'static str {
        "rk4"
    }
    fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<f64, IntegrateError> {
        check_dims(D, sys, y)?;
        let len = y.len();
        let Ok(y) = <&mut [f64; D]>::try_from(y) else {
            return Err(IntegrateError::DimensionMismatch {
                what: "state y",
                expected: D,
                got: len,
            });
        };
        if t >= t_end {
            return Ok(t);
        }
        let (h, t_new, _) = clip_step(t, self.h, t_end);
        let half = 0.5 * h;
        let mut k1 = [0.0; D];
        let mut k2 = [0.0; D];
        let mut k3 = [0.0; D];
        let mut k4 = [0.0; D];
        let mut tmp = [0.0; D];
        // The same values and errors as `Rk4`, with the checks taken out of the arithmetic:
        // each loop below has a constant trip count and no early exit, and a non-finite entry
        // (of k1, or of the new state) is looked for only after the whole array is formed —
        // the first one is reported, as `Rk4` does. The trial stages k2, k3 are not checked
        // (`Rk4`'s check of them only switches to the same axpy without the check).
        sys.rhs(t, y, &mut k1);
        for i in 0..D {
            tmp[i] = y[i] + half * k1[i];
        }
        if !all_finite(&k1) {
            let i = first_non_finite_index(&k1);
            return Err(IntegrateError::NonFinite {
                t,
                component: i,
                value: k1[i],
                source_kind: NonFiniteSource::Derivative,
            });
        }
        sys.rhs(t + half, &tmp, &mut k2);
        for i in 0..D {
            tmp[i] = y[i] + half * k2[i];
        }
        sys.rhs(t + half, &tmp, &mut k3);
        for i in 0..D {
            tmp[i] = y[i] + h * k3[i];
        }
        sys.rhs(t_new, &tmp, &mut k4);
        self.stats.rhs_evals += 4;
        let w = h / 6.0;
        for i in 0..D {
            tmp[i] = y[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if !all_finite(&tmp) {
            let i = first_non_finite_index(&tmp);
            return Err(IntegrateError::NonFinite {
                t: t_new,
                component: i,
                value: tmp[i],
                source_kind: NonFiniteSource::State,
            });
        }
        *y = tmp;
        self.stats.accepted += 1;
        Ok(t_new)
    }
    fn stats(&self) -> &Stats {
        &self.stats
    }
    /// The new state is checked before it is stored.
    fn keeps_state_finite(&self) -> bool {
        true
    }
}
