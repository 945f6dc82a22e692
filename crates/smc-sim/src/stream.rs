//! Metrics computed on the fly, grid point by grid point, without storing the trajectory.
//!
//! [`MetricsAccumulator`] takes the rows a [`Record`](crate::Record) would hold, one at a time,
//! and gives the same [`Metrics`] as [`Metrics::from_record_with_eps`] on the full record, bit
//! for bit: every figure is the same floating-point operations in the same order (the
//! trapezoid sums add their terms left to right from the same initial value as `Iterator::sum`;
//! a "stays below ε" time only needs the start of the current below-ε tail). A sweep needs
//! metrics, not trajectories: [`crate::Simulation::run_metrics_only`] runs with this instead of a
//! record, so a run's memory no longer grows with its horizon.

use smc_core::norm;

use crate::error::ConfigError;
use crate::metrics::{Metrics, RunCounters, SettleTime};

/// The start of the current below-ε tail of one norm (the streaming [`SettleTime::compute`]).
#[derive(Clone, Copy, Debug)]
struct Tail {
    eps: f64,
    /// Index and time of the first sample of the current run of values `< eps`.
    start: Option<(usize, f64)>,
}

impl Tail {
    fn new(eps: f64) -> Self {
        Self { eps, start: None }
    }
    #[inline]
    fn push(&mut self, k: usize, t: f64, v: f64) {
        if v < self.eps {
            if self.start.is_none() {
                self.start = Some((k, t));
            }
        } else {
            self.start = None;
        }
    }
    fn settle(&self, len: usize, t_last: f64) -> SettleTime {
        match self.start {
            None => SettleTime {
                eps: self.eps,
                time: None,
                dwell: 0.0,
                samples: 0,
            },
            Some((k, tk)) => SettleTime {
                eps: self.eps,
                time: Some(tk),
                dwell: t_last - tk,
                samples: len - k,
            },
        }
    }
}

/// The initial value of `Iterator::sum` for `f64` (the trapezoid sums start from it, so that the
/// streaming sums equal the ones over a stored record bit for bit).
fn sum_zero() -> f64 {
    core::iter::empty::<f64>().sum()
}

/// Everything a [`MetricsAccumulator`] has accumulated, field by field
/// ([`MetricsAccumulator::state`], [`MetricsAccumulator::set_state`]): for an engine that
/// accumulates many runs at once in a layout of its own (`smc-batch` keeps them in SIMD lanes,
/// with the operations of [`MetricsAccumulator::push_norms`] per lane) and hands each run back
/// to an accumulator for [`MetricsAccumulator::finish`], so that the figures are still made by
/// one implementation. A "tail" is the (row index, time) of the first row of the current run of
/// rows whose norm is below that tail's ε, `None` when the last row is not below it.
#[derive(Clone, Debug, PartialEq)]
pub struct AccumulatorState {
    /// Rows seen.
    pub len: usize,
    /// Time of the first row (0 before it).
    pub t0: f64,
    /// Time of the last row.
    pub t_prev: f64,
    /// ‖z‖ of the last row.
    pub z_prev: f64,
    /// ‖z‖² of the last row.
    pub zsq_prev: f64,
    /// (t − t0)‖z‖ of the last row.
    pub tz_prev: f64,
    /// ‖u‖² of the last row (the sum of squares from `Iterator::sum`'s initial value).
    pub usq_prev: f64,
    /// u of the last row (m entries).
    pub u_prev: Vec<f64>,
    /// The trapezoid sum of ‖z‖ (IAE).
    pub iae: f64,
    /// The trapezoid sum of ‖z‖² (ISE).
    pub ise: f64,
    /// The trapezoid sum of (t − t0)‖z‖ (ITAE).
    pub itae: f64,
    /// The trapezoid sum of ‖u‖² (control energy).
    pub energy: f64,
    /// max |u_i| so far (m entries).
    pub max_abs_u: Vec<f64>,
    /// Σ |Δu_i| so far (m entries).
    pub total_variation_u: Vec<f64>,
    /// κ̂ of the last row, if the memory has it.
    pub final_kappa_hat: Option<f64>,
    /// Tail of ‖s‖ at `reach_eps`.
    pub reaching: Option<(usize, f64)>,
    /// Tail of ‖z‖ at 1e-2.
    pub conv_1e2: Option<(usize, f64)>,
    /// Tail of ‖z‖ at 1e-3.
    pub conv_1e3: Option<(usize, f64)>,
    /// Tails of ‖s‖ at each ε of the accumulator's `eps_list`.
    pub reaching_list: Vec<Option<(usize, f64)>>,
    /// Tails of ‖z‖ at each ε of the accumulator's `eps_list`.
    pub convergence_list: Vec<Option<(usize, f64)>>,
    /// Tails of ‖z‖ at each ε of the accumulator's `extra_z_eps`.
    pub extra: Vec<Option<(usize, f64)>>,
}

/// The figures of [`Metrics`] accumulated one grid point at a time (module docs).
#[derive(Clone, Debug)]
pub struct MetricsAccumulator {
    m: usize,
    kappa_index: Option<usize>,
    reach_eps: f64,
    len: usize,
    t0: f64,
    t_prev: f64,
    z_prev: f64,
    zsq_prev: f64,
    tz_prev: f64,
    usq_prev: f64,
    u_prev: Vec<f64>,
    iae: f64,
    ise: f64,
    itae: f64,
    energy: f64,
    max_abs_u: Vec<f64>,
    total_variation_u: Vec<f64>,
    final_kappa_hat: Option<f64>,
    reaching: Tail,
    conv_1e2: Tail,
    conv_1e3: Tail,
    reaching_list: Vec<Tail>,
    convergence_list: Vec<Tail>,
    extra: Vec<Tail>,
}

impl MetricsAccumulator {
    /// An accumulator for rows with `m` inputs; `kappa_index` is the memory component labelled
    /// `kappa_hat` (eq. 28) if there is one ([`crate::Record::memory_index`]). `reach_eps` and
    /// `eps_list` as for [`Metrics::from_record_with_eps`]; `extra_z_eps` are further thresholds
    /// of ‖z‖ whose "stays below" times [`MetricsAccumulator::finish`] returns too (a sweep's
    /// success norm).
    pub fn new(
        m: usize,
        kappa_index: Option<usize>,
        reach_eps: f64,
        eps_list: &[f64],
        extra_z_eps: &[f64],
    ) -> Self {
        Self {
            m,
            kappa_index,
            reach_eps,
            len: 0,
            t0: 0.0,
            t_prev: 0.0,
            z_prev: 0.0,
            zsq_prev: 0.0,
            tz_prev: 0.0,
            usq_prev: 0.0,
            u_prev: vec![0.0; m],
            iae: sum_zero(),
            ise: sum_zero(),
            itae: sum_zero(),
            energy: sum_zero(),
            max_abs_u: vec![0.0; m],
            total_variation_u: vec![0.0; m],
            final_kappa_hat: None,
            reaching: Tail::new(reach_eps),
            conv_1e2: Tail::new(1e-2),
            conv_1e3: Tail::new(1e-3),
            reaching_list: eps_list.iter().map(|&e| Tail::new(e)).collect(),
            convergence_list: eps_list.iter().map(|&e| Tail::new(e)).collect(),
            extra: extra_z_eps.iter().map(|&e| Tail::new(e)).collect(),
        }
    }

    /// Number of rows seen.
    pub fn len(&self) -> usize {
        self.len
    }
    /// `true` before the first row.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The time of the last row seen (None before the first).
    pub fn last_time(&self) -> Option<f64> {
        (self.len > 0).then_some(self.t_prev)
    }

    /// Takes one grid row `(t, z, u, s, w)` (u of length m).
    pub fn push(&mut self, t: f64, z: &[f64], u: &[f64], s: &[f64], w: &[f64]) {
        self.push_norms(t, norm(z), norm(s), u, w);
    }

    /// [`MetricsAccumulator::push`] of a row whose norms are already known: `zn = ‖z‖` and
    /// `sn = ‖s‖` as [`smc_core::norm`] computes them (a caller that evaluates them for many
    /// rows at once, e.g. in SIMD lanes with the same operations per lane, passes them here;
    /// other norms give other metrics).
    pub fn push_norms(&mut self, t: f64, zn: f64, sn: f64, u: &[f64], w: &[f64]) {
        debug_assert_eq!(u.len(), self.m);
        let k = self.len;
        if k == 0 {
            self.t0 = t;
        }
        let zsq = zn * zn;
        let tz = (t - self.t0) * zn;
        let usq: f64 = u.iter().map(|x| x * x).sum();
        if k > 0 {
            let dt = t - self.t_prev;
            self.iae += dt * 0.5 * (self.z_prev + zn);
            self.ise += dt * 0.5 * (self.zsq_prev + zsq);
            self.itae += dt * 0.5 * (self.tz_prev + tz);
            self.energy += dt * 0.5 * (self.usq_prev + usq);
        }
        for (i, &ui) in u.iter().enumerate() {
            self.max_abs_u[i] = self.max_abs_u[i].max(ui.abs());
            if k > 0 {
                self.total_variation_u[i] += (ui - self.u_prev[i]).abs();
            }
            self.u_prev[i] = ui;
        }
        self.final_kappa_hat = self.kappa_index.map(|i| w[i]);
        self.reaching.push(k, t, sn);
        self.conv_1e2.push(k, t, zn);
        self.conv_1e3.push(k, t, zn);
        for tail in &mut self.reaching_list {
            tail.push(k, t, sn);
        }
        for tail in self
            .convergence_list
            .iter_mut()
            .chain(self.extra.iter_mut())
        {
            tail.push(k, t, zn);
        }
        self.t_prev = t;
        self.z_prev = zn;
        self.zsq_prev = zsq;
        self.tz_prev = tz;
        self.usq_prev = usq;
        self.len = k + 1;
    }

    /// What has been accumulated so far ([`AccumulatorState`]).
    pub fn state(&self) -> AccumulatorState {
        let starts = |v: &[Tail]| v.iter().map(|x| x.start).collect();
        AccumulatorState {
            len: self.len,
            t0: self.t0,
            t_prev: self.t_prev,
            z_prev: self.z_prev,
            zsq_prev: self.zsq_prev,
            tz_prev: self.tz_prev,
            usq_prev: self.usq_prev,
            u_prev: self.u_prev.clone(),
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            energy: self.energy,
            max_abs_u: self.max_abs_u.clone(),
            total_variation_u: self.total_variation_u.clone(),
            final_kappa_hat: self.final_kappa_hat,
            reaching: self.reaching.start,
            conv_1e2: self.conv_1e2.start,
            conv_1e3: self.conv_1e3.start,
            reaching_list: starts(&self.reaching_list),
            convergence_list: starts(&self.convergence_list),
            extra: starts(&self.extra),
        }
    }

    /// Replaces what has been accumulated by `s` (the thresholds, m and the κ̂ index stay those
    /// of [`MetricsAccumulator::new`]): the accumulator then continues, or finishes, as if it had
    /// seen the rows that produced `s`.
    ///
    /// # Errors
    /// [`ConfigError::DimensionMismatch`] when a vector of `s` does not have this accumulator's
    /// length (m inputs, one tail per threshold), or a tail starts at or beyond `s.len`.
    pub fn set_state(&mut self, s: &AccumulatorState) -> Result<(), ConfigError> {
        let check = |what: &'static str, expected: usize, got: usize| {
            if expected == got {
                Ok(())
            } else {
                Err(ConfigError::DimensionMismatch {
                    what,
                    expected,
                    got,
                })
            }
        };
        check("accumulator state u_prev", self.m, s.u_prev.len())?;
        check("accumulator state max_abs_u", self.m, s.max_abs_u.len())?;
        check(
            "accumulator state total_variation_u",
            self.m,
            s.total_variation_u.len(),
        )?;
        check(
            "accumulator state reaching_list",
            self.reaching_list.len(),
            s.reaching_list.len(),
        )?;
        check(
            "accumulator state convergence_list",
            self.convergence_list.len(),
            s.convergence_list.len(),
        )?;
        check("accumulator state extra", self.extra.len(), s.extra.len())?;
        let tails = [s.reaching, s.conv_1e2, s.conv_1e3]
            .into_iter()
            .chain(s.reaching_list.iter().copied())
            .chain(s.convergence_list.iter().copied())
            .chain(s.extra.iter().copied());
        for (k, _) in tails.flatten() {
            if k >= s.len {
                return Err(ConfigError::DimensionMismatch {
                    what: "accumulator state tail start (a row index below len)",
                    expected: s.len,
                    got: k,
                });
            }
        }
        self.len = s.len;
        self.t0 = s.t0;
        self.t_prev = s.t_prev;
        self.z_prev = s.z_prev;
        self.zsq_prev = s.zsq_prev;
        self.tz_prev = s.tz_prev;
        self.usq_prev = s.usq_prev;
        self.u_prev.clone_from(&s.u_prev);
        self.iae = s.iae;
        self.ise = s.ise;
        self.itae = s.itae;
        self.energy = s.energy;
        self.max_abs_u.clone_from(&s.max_abs_u);
        self.total_variation_u.clone_from(&s.total_variation_u);
        self.final_kappa_hat = s.final_kappa_hat;
        self.reaching.start = s.reaching;
        self.conv_1e2.start = s.conv_1e2;
        self.conv_1e3.start = s.conv_1e3;
        let set = |v: &mut [Tail], from: &[Option<(usize, f64)>]| {
            for (t, f) in v.iter_mut().zip(from) {
                t.start = *f;
            }
        };
        set(&mut self.reaching_list, &s.reaching_list);
        set(&mut self.convergence_list, &s.convergence_list);
        set(&mut self.extra, &s.extra);
        Ok(())
    }

    /// The metrics of the rows seen (equal to [`Metrics::from_record_with_eps`] on a record of
    /// them) and the settle times of ‖z‖ at the `extra_z_eps` of [`MetricsAccumulator::new`].
    pub fn finish(&self, counters: RunCounters) -> (Metrics, Vec<SettleTime>) {
        let (len, t) = (self.len, self.t_prev);
        let metrics = Metrics {
            reach_eps: self.reach_eps,
            reaching_time: self.reaching.settle(len, t).time,
            convergence_time_1e2: self.conv_1e2.settle(len, t).time,
            convergence_time_1e3: self.conv_1e3.settle(len, t).time,
            reaching: self.reaching.settle(len, t),
            reaching_times: self
                .reaching_list
                .iter()
                .map(|x| x.settle(len, t))
                .collect(),
            convergence: self
                .convergence_list
                .iter()
                .map(|x| x.settle(len, t))
                .collect(),
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            max_abs_u: self.max_abs_u.clone(),
            total_variation_u: self.total_variation_u.clone(),
            control_energy: self.energy,
            final_norm_z: if len > 0 { self.z_prev } else { f64::NAN },
            final_kappa_hat: if len > 0 { self.final_kappa_hat } else { None },
            rhs_evals: counters.rhs_evals,
            controller_evals: counters.controller_evals,
            accepted_steps: counters.accepted_steps,
            rejected_steps: counters.rejected_steps,
            wall_seconds: counters.wall_seconds,
            // metrics-only runs locate no events
            sliding: None,
        };
        let extra = self.extra.iter().map(|x| x.settle(len, t)).collect();
        (metrics, extra)
    }
}
