//! The cost of a certified candidate over a fixed set of draws (common random numbers: draw
//! `i` of master seed `S` is the same for every candidate, [`crate::sweep::draw`]).
//!
//! Draws are simulated in parallel on the caller's rayon pool and collected in index order;
//! every sum is then taken sequentially in that order, so the cost is bit-identical for any
//! thread count.

use rayon::prelude::*;

use crate::spec::Scenario;
use crate::sweep::summary::quantile;
use crate::sweep::{guarded_run, Columns, RunRow};

use super::spec::{CostSpec, Statistic, Term, TuneSpec};

/// The outcome of a candidate over a set of draws.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// Σ weight · statistic(term) + w_fail · failure rate (+∞ when no draw completed and a
    /// metric term is weighted).
    pub cost: f64,
    /// The statistic of each weighted metric term, in [`CostSpec::terms`] order (over the
    /// completed draws).
    pub terms: Vec<f64>,
    /// Draws that succeeded (completed and settled below `sweep.success_norm`, as `smc sweep`).
    pub successes: u64,
    /// Draws run.
    pub runs: u64,
    /// Draws that completed (the metric statistics are taken over these).
    pub completed: u64,
    /// Largest max |u| over every draw that recorded it.
    pub max_abs_u: f64,
    /// Index of the draw with that max |u|.
    pub max_abs_u_draw: u64,
}

impl Evaluation {
    /// 1 − successes / runs.
    pub fn failure_rate(&self) -> f64 {
        if self.runs == 0 {
            1.0
        } else {
            1.0 - self.successes as f64 / self.runs as f64
        }
    }
}

fn aggregate(stat: Statistic, mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::INFINITY;
    }
    match stat {
        Statistic::Mean => {
            let mut s = 0.0;
            for x in &v {
                s += x;
            }
            s / v.len() as f64
        }
        Statistic::Quantile(q) => {
            v.sort_by(f64::total_cmp);
            quantile(&v, q).unwrap_or(f64::INFINITY)
        }
    }
}

/// The value of a term on one completed draw.
fn term_value(t: Term, row: &RunRow, cols: &Columns, t_final: f64, u_limit: f64) -> f64 {
    let get = |name: &str| cols.metric(name).and_then(|c| row.metrics[c]);
    let v = match t {
        Term::Itae => get("itae"),
        Term::Iae => get("iae"),
        Term::Ise => get("ise"),
        Term::ConvergenceTime => Some(get("convergence_time_1e-3").unwrap_or(t_final)),
        Term::TotalVariationU => get("total_variation_u"),
        Term::ControlEnergy => get("control_energy"),
        Term::MaxAbsU => get("max_abs_u"),
        Term::UOverLimit => get("max_abs_u").map(|u| (u - u_limit).max(0.0)),
    };
    v.filter(|x| !x.is_nan()).unwrap_or(f64::INFINITY)
}

/// The cost of `rows` (in index order).
pub fn cost_of(
    cost: &CostSpec,
    rows: &[RunRow],
    cols: &Columns,
    t_final: f64,
    u_limit: Option<f64>,
) -> Evaluation {
    let completed_col = cols.metric("completed");
    let completed: Vec<&RunRow> = rows
        .iter()
        .filter(|r| completed_col.and_then(|c| r.metrics[c]) == Some(1.0))
        .collect();
    let terms: Vec<f64> = cost
        .terms
        .iter()
        .map(|(t, _)| {
            aggregate(
                cost.statistic,
                completed
                    .iter()
                    .map(|r| term_value(*t, r, cols, t_final, u_limit.unwrap_or(f64::INFINITY)))
                    .collect(),
            )
        })
        .collect();
    let runs = rows.len() as u64;
    let successes = rows.iter().filter(|r| r.success).count() as u64;
    let mut eval = Evaluation {
        cost: 0.0,
        terms,
        successes,
        runs,
        completed: completed.len() as u64,
        max_abs_u: 0.0,
        max_abs_u_draw: 0,
    };
    let ucol = cols.metric("max_abs_u");
    for r in rows {
        if let Some(u) = ucol.and_then(|c| r.metrics[c]) {
            if u > eval.max_abs_u || u.is_nan() {
                eval.max_abs_u = if u.is_nan() { f64::INFINITY } else { u };
                eval.max_abs_u_draw = r.index;
            }
        }
    }
    let mut c = 0.0;
    for ((_, w), v) in cost.terms.iter().zip(&eval.terms) {
        c += w * v;
    }
    if cost.failure_rate > 0.0 {
        c += cost.failure_rate * eval.failure_rate();
    }
    eval.cost = c;
    eval
}

/// Simulates draws `0..n` of master seed `seed` for a certified scenario on `pool` and returns
/// the rows in index order.
pub fn run_draws(
    sc: &Scenario,
    spec: &TuneSpec,
    seed: u64,
    n: u64,
    pool: &rayon::ThreadPool,
) -> Vec<RunRow> {
    let cols = Columns::new(sc, &spec.sweep);
    pool.install(|| {
        (0..n)
            .into_par_iter()
            .map(|i| guarded_run(sc, &spec.sweep, &cols, seed, i))
            .collect()
    })
}

/// [`run_draws`] then [`cost_of`].
pub fn evaluate(
    sc: &Scenario,
    spec: &TuneSpec,
    seed: u64,
    n: u64,
    pool: &rayon::ThreadPool,
) -> Evaluation {
    let rows = run_draws(sc, spec, seed, n, pool);
    let cols = Columns::new(sc, &spec.sweep);
    cost_of(
        &spec.cost,
        &rows,
        &cols,
        sc.simulation.t_final,
        spec.u_limit,
    )
}
