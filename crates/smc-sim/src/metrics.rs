//! Performance figures computed from a [`Record`] on its output grid.
//!
//! All integrals use the trapezoid rule on the recorded grid `t_0 < t_1 < … < t_K`:
//! `∫ g dt ≈ Σ_k (t_{k+1} − t_k) (g_k + g_{k+1}) / 2`. Every figure therefore depends on the
//! output spacing `dt_out`, not on the integrator's steps; in particular the total variation
//! (the chattering figure) only sees oscillations slower than the grid — a finer grid can only
//! increase it (for a fixed underlying signal, refining the grid never decreases a sum of
//! absolute increments).
//!
//! # "Stays below" times and their dwell
//!
//! A reaching or convergence time is the first grid time `t_k` from which a norm stays below ε
//! on every later grid sample *of the recorded horizon* `[t_0, t_K]`. Nothing after `t_K` is
//! seen, so a time met only by the last few samples is weak evidence: when only the last sample
//! is below ε the time is `t_K` itself and says nothing about staying. Every such time is
//! therefore also reported as a [`SettleTime`] with its **dwell** `t_K − t_k` (how long the norm
//! was actually observed to stay below ε) and the number of samples in that tail;
//! [`SettleTime::settled`] applies a minimum dwell. The plain `Option<f64>` fields keep their
//! meaning (time regardless of dwell) for existing readers.

use smc_core::norm;

use crate::record::Record;
use crate::sliding::SlidingSummary;

/// The thresholds ε of [`Metrics::reaching_times`] and [`Metrics::convergence`] (issue 5:
/// ε = 1e-2, 1e-3).
pub const SETTLE_EPS: [f64; 2] = [1e-2, 1e-3];

/// A "stays below ε" time with the evidence behind it (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SettleTime {
    /// The threshold ε (strict: `value < ε`).
    pub eps: f64,
    /// The first grid time `t_k` with `value(t_j) < ε` for every recorded `j ≥ k`; None if the
    /// last recorded value is not below ε (or the record is empty).
    pub time: Option<f64>,
    /// Dwell `t_K − t_k`: how long the value was observed below ε up to the end of the record
    /// `t_K`. 0 when only the last sample is below ε (and when `time` is None).
    pub dwell: f64,
    /// Number of grid samples `K − k + 1` in the below-ε tail (0 when `time` is None).
    pub samples: usize,
}

impl SettleTime {
    /// Computes the settle time of `values` on the grid `times` (equal lengths; the shorter
    /// length is used otherwise).
    pub fn compute(times: &[f64], values: &[f64], eps: f64) -> Self {
        let len = times.len().min(values.len());
        let tail = values[..len].iter().rev().take_while(|&&v| v < eps).count();
        if tail == 0 {
            return Self {
                eps,
                time: None,
                dwell: 0.0,
                samples: 0,
            };
        }
        let k = len - tail;
        Self {
            eps,
            time: Some(times[k]),
            dwell: times[len - 1] - times[k],
            samples: tail,
        }
    }

    /// The time if the value was observed below ε for at least `min_dwell` seconds (and on at
    /// least two samples when `min_dwell > 0`), else None. `settled(0.0)` equals `time`.
    pub fn settled(&self, min_dwell: f64) -> Option<f64> {
        match self.time {
            Some(t) if self.dwell >= min_dwell && (min_dwell <= 0.0 || self.samples >= 2) => {
                Some(t)
            }
            _ => None,
        }
    }
}

/// Figures of one run (see the module docs for the quadrature).
///
/// With the `serde` feature it serializes with the keys of `metrics.json`: the Rust field
/// names (non-finite figures as the strings `"inf"`, `"-inf"`, `"NaN"`, so that a diverged
/// ISE is not the `null` of a time never reached), except `convergence_time_1e-2` / `_1e-3` (for `convergence_time_1e2` / `_1e3`),
/// `rhs_evaluations` (`rhs_evals`) and `controller_evaluations` (`controller_evals`), in the
/// order of the fields.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Metrics {
    /// ε_s used for [`Metrics::reaching_time`].
    pub reach_eps: f64,
    /// Reaching time: the first grid time `t_k` with `‖s(t_j)‖ < ε_s` for every `j ≥ k`
    /// (None if the last recorded ‖s‖ is not below ε_s). Only the recorded horizon is seen.
    pub reaching_time: Option<f64>,
    /// Convergence time for ε = 1e-2: the first grid time `t_k` with `‖z(t_j)‖ < ε` for every
    /// `j ≥ k` (None if never).
    #[cfg_attr(feature = "serde", serde(rename = "convergence_time_1e-2"))]
    pub convergence_time_1e2: Option<f64>,
    /// The same for ε = 1e-3.
    #[cfg_attr(feature = "serde", serde(rename = "convergence_time_1e-3"))]
    pub convergence_time_1e3: Option<f64>,
    /// IAE = ∫ ‖z‖ dt.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub iae: f64,
    /// ISE = ∫ ‖z‖² dt.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub ise: f64,
    /// ITAE = ∫ (t − t_0) ‖z‖ dt.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub itae: f64,
    /// max_k |u_i(t_k)| per input i.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num::vec"))]
    pub max_abs_u: Vec<f64>,
    /// Total variation Σ_k |u_i(t_{k+1}) − u_i(t_k)| per input i (grid-dependent, see module
    /// docs).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num::vec"))]
    pub total_variation_u: Vec<f64>,
    /// Control energy ∫ ‖u‖² dt.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub control_energy: f64,
    /// ‖z‖ at the last recorded time.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub final_norm_z: f64,
    /// The last recorded value of the memory component labelled `kappa_hat` (eq. 28), if the
    /// controller has one.
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num::option"))]
    pub final_kappa_hat: Option<f64>,
    /// Right-hand side evaluations (from the stepper's statistics; in continuous mode each is one
    /// plant and one controller evaluation, in sampled-data mode one plant evaluation).
    #[cfg_attr(feature = "serde", serde(rename = "rhs_evaluations"))]
    pub rhs_evals: u64,
    /// Accepted integrator steps.
    pub accepted_steps: u64,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// [`Metrics::reaching_time`] with its dwell (at `reach_eps`).
    pub reaching: SettleTime,
    /// Reaching times of ‖s‖ at each ε of [`SETTLE_EPS`] (or the list given to
    /// [`Metrics::from_record_with_eps`]), with dwell.
    pub reaching_times: Vec<SettleTime>,
    /// Convergence times of ‖z‖ at each ε of [`SETTLE_EPS`] (or the given list), with dwell;
    /// for the default list the times equal `convergence_time_1e2` / `_1e3`.
    pub convergence: Vec<SettleTime>,
    /// Controller evaluations outside right-hand sides (grid recording, sample instants).
    #[cfg_attr(feature = "serde", serde(rename = "controller_evaluations"))]
    pub controller_evals: u64,
    /// Rejected integrator steps (adaptive steppers).
    pub rejected_steps: u64,
    /// The located events (crossings of s = 0, entering and leaving the sliding motion) and
    /// their summary: `Some` only for an event-located run
    /// ([`crate::Simulation::run_filippov`]); absent from `metrics.json` otherwise.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub sliding: Option<SlidingSummary>,
}

/// Counters of a run that do not come from the record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunCounters {
    /// Right-hand side evaluations.
    pub rhs_evals: u64,
    /// Controller evaluations outside right-hand sides.
    pub controller_evals: u64,
    /// Accepted steps.
    pub accepted_steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Wall seconds.
    pub wall_seconds: f64,
}

/// The first grid time after which `values[j] < eps` for every later j (the "stays below"
/// time), or None if the last value is not below `eps` (or there are no values). No dwell is
/// required: see [`SettleTime`] for the time with its dwell.
pub fn settle_time(times: &[f64], values: &[f64], eps: f64) -> Option<f64> {
    SettleTime::compute(times, values, eps).time
}

/// Trapezoid rule of `g` over the recorded grid.
pub fn trapezoid(times: &[f64], g: &[f64]) -> f64 {
    times
        .windows(2)
        .zip(g.windows(2))
        .map(|(t, v)| (t[1] - t[0]) * 0.5 * (v[0] + v[1]))
        .sum()
}

/// Convergence time of ‖z‖ below `eps` on the record (see [`Metrics::convergence_time_1e2`]).
pub fn convergence_time(record: &Record, eps: f64) -> Option<f64> {
    let norms: Vec<f64> = (0..record.len()).map(|k| norm(record.z(k))).collect();
    settle_time(record.times(), &norms, eps)
}

impl Metrics {
    /// Computes the figures from `record` (allocates a few vectors of the grid length; this is
    /// post-processing, not the hot loop).
    pub fn from_record(record: &Record, reach_eps: f64, counters: RunCounters) -> Self {
        Self::from_record_with_eps(record, reach_eps, &SETTLE_EPS, counters)
    }

    /// As [`Metrics::from_record`], with the list of ε for [`Metrics::reaching_times`] and
    /// [`Metrics::convergence`] given (`convergence_time_1e2` / `_1e3` stay at 1e-2 / 1e-3).
    pub fn from_record_with_eps(
        record: &Record,
        reach_eps: f64,
        eps_list: &[f64],
        counters: RunCounters,
    ) -> Self {
        let k = record.len();
        let m = record.input_dim();
        let times = record.times();
        let z_norm: Vec<f64> = (0..k).map(|j| norm(record.z(j))).collect();
        let s_norm: Vec<f64> = (0..k).map(|j| norm(record.s(j))).collect();
        let t0 = times.first().copied().unwrap_or(0.0);
        let z_sq: Vec<f64> = z_norm.iter().map(|x| x * x).collect();
        let tz: Vec<f64> = times
            .iter()
            .zip(&z_norm)
            .map(|(t, x)| (t - t0) * x)
            .collect();
        let u_sq: Vec<f64> = (0..k)
            .map(|j| record.u(j).iter().map(|x| x * x).sum())
            .collect();
        let mut max_abs_u = vec![0.0f64; m];
        let mut total_variation_u = vec![0.0f64; m];
        for j in 0..k {
            let u = record.u(j);
            for i in 0..m {
                max_abs_u[i] = max_abs_u[i].max(u[i].abs());
                if j > 0 {
                    total_variation_u[i] += (u[i] - record.u(j - 1)[i]).abs();
                }
            }
        }
        let final_kappa_hat = record
            .memory_index("kappa_hat")
            .and_then(|i| record.last().map(|r| r.w[i]));
        Self {
            reach_eps,
            reaching_time: settle_time(times, &s_norm, reach_eps),
            convergence_time_1e2: settle_time(times, &z_norm, 1e-2),
            convergence_time_1e3: settle_time(times, &z_norm, 1e-3),
            reaching: SettleTime::compute(times, &s_norm, reach_eps),
            reaching_times: eps_list
                .iter()
                .map(|&e| SettleTime::compute(times, &s_norm, e))
                .collect(),
            convergence: eps_list
                .iter()
                .map(|&e| SettleTime::compute(times, &z_norm, e))
                .collect(),
            iae: trapezoid(times, &z_norm),
            ise: trapezoid(times, &z_sq),
            itae: trapezoid(times, &tz),
            max_abs_u,
            total_variation_u,
            control_energy: trapezoid(times, &u_sq),
            final_norm_z: z_norm.last().copied().unwrap_or(f64::NAN),
            final_kappa_hat,
            rhs_evals: counters.rhs_evals,
            controller_evals: counters.controller_evals,
            accepted_steps: counters.accepted_steps,
            rejected_steps: counters.rejected_steps,
            wall_seconds: counters.wall_seconds,
            sliding: record
                .events()
                .map(|ev| SlidingSummary::new(ev, times.last().copied().unwrap_or(t0))),
        }
    }
}

/// `"0.6450 s (held 6.355 s)"`; a time met only by the last sample says so.
fn opt_dwell(st: &SettleTime) -> String {
    match st.time {
        None => "never".to_string(),
        Some(t) if st.samples <= 1 => format!("{t:.4} s (last sample only)"),
        Some(t) => format!("{t:.4} s (held {:.4} s)", st.dwell),
    }
}

fn list(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", items.join(", "))
}

impl core::fmt::Display for Metrics {
    /// A two-column table, one figure per line.
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut rows: Vec<(String, String)> = vec![(
            "reaching time (‖s‖ < ε_s)".to_string(),
            format!("{} (ε_s = {:e})", opt_dwell(&self.reaching), self.reach_eps),
        )];
        for st in &self.reaching_times {
            rows.push((format!("reaching time ‖s‖ < {:e}", st.eps), opt_dwell(st)));
        }
        for st in &self.convergence {
            rows.push((
                format!("convergence time ‖z‖ < {:e}", st.eps),
                opt_dwell(st),
            ));
        }
        let rest: [(&str, String); 12] = [
            ("final ‖z‖", format!("{:.3e}", self.final_norm_z)),
            ("IAE ∫‖z‖dt", format!("{:.5}", self.iae)),
            ("ISE ∫‖z‖²dt", format!("{:.5}", self.ise)),
            ("ITAE ∫t‖z‖dt", format!("{:.5}", self.itae)),
            ("max |u_i|", list(&self.max_abs_u)),
            ("total variation of u_i", list(&self.total_variation_u)),
            (
                "control energy ∫‖u‖²dt",
                format!("{:.4}", self.control_energy),
            ),
            (
                "final κ̂",
                self.final_kappa_hat
                    .map_or("-".to_string(), |k| format!("{k:.6}")),
            ),
            ("rhs evaluations", self.rhs_evals.to_string()),
            (
                "controller evaluations (extra)",
                self.controller_evals.to_string(),
            ),
            (
                "steps accepted / rejected",
                format!("{} / {}", self.accepted_steps, self.rejected_steps),
            ),
            ("wall time", format!("{:.3} s", self.wall_seconds)),
        ];
        rows.extend(rest.into_iter().map(|(k, v)| (k.to_string(), v)));
        for (k, v) in rows {
            writeln!(f, "  {k:<32} {v}")?;
        }
        Ok(())
    }
}
