//! `smc_sim::Metrics::from_record`, computed on the fly: the same sums in the same order over
//! the same grid samples, without storing the record.

use smc_sim::metrics::{SettleTime, SETTLE_EPS};
use smc_sim::{Metrics, RunCounters};

/// The empty sum of `Iterator::sum::<f64>` (the fold's start value; the trapezoid sums and
/// `Σ u_i²` of `from_record` start from it).
fn empty_sum() -> f64 {
    core::iter::empty::<f64>().sum()
}

/// A running "stays below ε from some sample on" (`SettleTime::compute` over the samples so
/// far: the current tail of samples `< ε`).
#[derive(Clone, Copy, Debug)]
struct Tail {
    eps: f64,
    start: Option<(f64, usize)>,
}

impl Tail {
    fn new(eps: f64) -> Self {
        Self { eps, start: None }
    }
    fn push(&mut self, t: f64, v: f64, k: usize) {
        if v < self.eps {
            if self.start.is_none() {
                self.start = Some((t, k));
            }
        } else {
            self.start = None;
        }
    }
    fn finish(&self, t_last: f64, len: usize) -> SettleTime {
        match self.start {
            None => SettleTime {
                eps: self.eps,
                time: None,
                dwell: 0.0,
                samples: 0,
            },
            Some((t, k)) => SettleTime {
                eps: self.eps,
                time: Some(t),
                dwell: t_last - t,
                samples: len - k,
            },
        }
    }
}

/// One lane's metrics accumulated at the output-grid samples.
#[derive(Clone, Debug)]
pub(crate) struct Acc<const M: usize> {
    len: usize,
    t0: f64,
    prev: Option<(f64, f64, f64, f64, f64, [f64; M])>,
    iae: f64,
    ise: f64,
    itae: f64,
    energy: f64,
    max_u: [f64; M],
    tv: [f64; M],
    reach: Tail,
    reach_list: [Tail; 2],
    conv_list: [Tail; 2],
    conv2: Tail,
    conv3: Tail,
    extra: Vec<Tail>,
    last_t: f64,
    last_zn: f64,
    last_kappa: f64,
}

impl<const M: usize> Acc<M> {
    pub(crate) fn new(reach_eps: f64, extra_eps: &[f64]) -> Self {
        Self {
            len: 0,
            t0: 0.0,
            prev: None,
            iae: empty_sum(),
            ise: empty_sum(),
            itae: empty_sum(),
            energy: empty_sum(),
            max_u: [0.0; M],
            tv: [0.0; M],
            reach: Tail::new(reach_eps),
            reach_list: SETTLE_EPS.map(Tail::new),
            conv_list: SETTLE_EPS.map(Tail::new),
            conv2: Tail::new(1e-2),
            conv3: Tail::new(1e-3),
            extra: extra_eps.iter().map(|&e| Tail::new(e)).collect(),
            last_t: 0.0,
            last_zn: f64::NAN,
            last_kappa: f64::NAN,
        }
    }

    /// One recorded sample (t, z, u, s, κ̂).
    pub(crate) fn push(&mut self, t: f64, z: &[f64], u: &[f64; M], s: &[f64; M], kappa: f64) {
        let zn = smc_core::norm(z);
        let sn = smc_core::norm(s);
        if self.len == 0 {
            self.t0 = t;
        }
        let zsq = zn * zn;
        let tz = (t - self.t0) * zn;
        let mut usq = empty_sum();
        for &x in u {
            usq += x * x;
        }
        for i in 0..M {
            self.max_u[i] = self.max_u[i].max(u[i].abs());
        }
        if let Some((tp, zp, zsqp, tzp, usqp, up)) = self.prev {
            let dt = t - tp;
            self.iae += dt * 0.5 * (zp + zn);
            self.ise += dt * 0.5 * (zsqp + zsq);
            self.itae += dt * 0.5 * (tzp + tz);
            self.energy += dt * 0.5 * (usqp + usq);
            for i in 0..M {
                self.tv[i] += (u[i] - up[i]).abs();
            }
        }
        let k = self.len;
        self.reach.push(t, sn, k);
        for x in self.reach_list.iter_mut() {
            x.push(t, sn, k);
        }
        for x in self.conv_list.iter_mut() {
            x.push(t, zn, k);
        }
        self.conv2.push(t, zn, k);
        self.conv3.push(t, zn, k);
        for x in self.extra.iter_mut() {
            x.push(t, zn, k);
        }
        self.prev = Some((t, zn, zsq, tz, usq, *u));
        self.len += 1;
        self.last_t = t;
        self.last_zn = zn;
        self.last_kappa = kappa;
    }

    /// The metrics and the extra convergence times (one per `extra_eps`).
    pub(crate) fn finish(&self, reach_eps: f64, c: RunCounters) -> (Metrics, Vec<Option<f64>>) {
        let (tl, len) = (self.last_t, self.len);
        let conv: Vec<SettleTime> = self.conv_list.iter().map(|x| x.finish(tl, len)).collect();
        let m = Metrics {
            reach_eps,
            reaching_time: self.reach.finish(tl, len).time,
            convergence_time_1e2: self.conv2.finish(tl, len).time,
            convergence_time_1e3: self.conv3.finish(tl, len).time,
            reaching: self.reach.finish(tl, len),
            reaching_times: self.reach_list.iter().map(|x| x.finish(tl, len)).collect(),
            convergence: conv,
            iae: self.iae,
            ise: self.ise,
            itae: self.itae,
            max_abs_u: self.max_u.to_vec(),
            total_variation_u: self.tv.to_vec(),
            control_energy: self.energy,
            final_norm_z: if len > 0 { self.last_zn } else { f64::NAN },
            final_kappa_hat: (len > 0).then_some(self.last_kappa),
            rhs_evals: c.rhs_evals,
            controller_evals: c.controller_evals,
            accepted_steps: c.accepted_steps,
            rejected_steps: c.rejected_steps,
            wall_seconds: c.wall_seconds,
            sliding: None,
        };
        let extra = self.extra.iter().map(|x| x.finish(tl, len).time).collect();
        (m, extra)
    }
}
