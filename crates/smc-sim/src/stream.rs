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
