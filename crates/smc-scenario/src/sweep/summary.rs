//! `summary.json`: success rate with a Wilson 95 % interval and percentiles of the main
//! metrics, computed from the rows of `runs.csv` alone (so one sweep and merged shards give the
//! same summary).

use std::collections::BTreeMap;

use serde::Serialize;

use super::table::{Columns, RunRow};

/// z of the two-sided 95 % normal quantile.
pub const Z95: f64 = 1.959_963_984_540_054;

/// Wilson score interval for `k` successes out of `n` at normal quantile `z`
/// (Wilson 1927). `(0, 1)` for n = 0.
pub fn wilson(k: u64, n: u64, z: f64) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The q-quantile (0 ≤ q ≤ 1) of sorted data, linear interpolation between order statistics
/// (Hyndman–Fan type 7, numpy's default). None for empty data.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    let n = sorted.len();
    if n == 0 {
        return None;
    }
    let h = (n - 1) as f64 * q.clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(n - 1);
    Some(sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo]))
}

/// Distribution of one metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Dist {
    /// Which runs are counted.
    pub over: &'static str,
    /// Number of values.
    pub n: usize,
    /// Minimum.
    pub min: Option<f64>,
    /// 5th percentile.
    pub p5: Option<f64>,
    /// Median.
    pub p50: Option<f64>,
    /// 95th percentile.
    pub p95: Option<f64>,
    /// Maximum.
    pub max: Option<f64>,
}

impl Dist {
    /// From values (non-finite ones are dropped).
    pub fn new(over: &'static str, mut v: Vec<f64>) -> Self {
        v.retain(|x| x.is_finite());
        v.sort_by(f64::total_cmp);
        Self {
            over,
            n: v.len(),
            min: v.first().copied(),
            p5: quantile(&v, 0.05),
            p50: quantile(&v, 0.5),
            p95: quantile(&v, 0.95),
            max: v.last().copied(),
        }
    }
}

/// Success count, rate and its Wilson 95 % interval.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Success {
    /// Successful runs.
    pub successes: u64,
    /// Runs counted.
    pub runs: u64,
    /// successes / runs.
    pub rate: f64,
    /// Wilson score 95 % interval of the rate.
    pub ci95: [f64; 2],
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// Master seed S.
    pub seed: u64,
    /// Runs requested (indices 0..runs).
    pub runs_requested: u64,
    /// Rows present.
    pub runs_recorded: u64,
    /// Indices in 0..runs without a row (an unfinished sweep or a missing shard).
    pub missing: u64,
    /// The ‖z‖ threshold of success.
    pub success_norm: f64,
    /// Success rate.
    pub success: Success,
    /// Failure classes and their counts.
    pub failures: BTreeMap<String, u64>,
    /// Time after which ‖z‖ < success_norm for good (s), successful runs.
    pub convergence_time: Dist,
    /// max_i max_t |u_i| on completed runs.
    pub max_abs_u: Dist,
    /// Σ_i total variation of u_i on the output grid (chattering), completed runs.
    pub total_variation_u: Dist,
    /// κ̂ at t_final, completed runs (n = 0 for laws without κ̂).
    pub final_kappa_hat: Dist,
    /// Range of each drawn parameter over the recorded runs.
    pub drawn: BTreeMap<String, [f64; 2]>,
}

/// Computes the summary of `rows` (any order).
pub fn summarize(
    scenario: &str,
    seed: u64,
    runs_requested: u64,
    success_norm: f64,
    cols: &Columns,
    rows: &[RunRow],
) -> Summary {
    let n = rows.len() as u64;
    let k = rows.iter().filter(|r| r.success).count() as u64;
    let (lo, hi) = wilson(k, n, Z95);
    let mut failures = BTreeMap::new();
    for r in rows.iter().filter(|r| !r.success) {
        *failures.entry(r.reason_class().to_string()).or_insert(0) += 1;
    }
    let col = |name: &str| cols.metric(name);
    let completed = |r: &&RunRow| col("completed").and_then(|c| r.metrics[c]) == Some(1.0);
    let values = |name: &str, pick: &dyn Fn(&&RunRow) -> bool| -> Vec<f64> {
        let Some(c) = col(name) else {
            return Vec::new();
        };
        rows.iter()
            .filter(pick)
            .filter_map(|r| r.metrics[c])
            .collect()
    };
    let mut drawn = BTreeMap::new();
    for (j, name) in cols.drawn.iter().enumerate() {
        let lo = rows
            .iter()
            .map(|r| r.drawn[j])
            .fold(f64::INFINITY, f64::min);
        let hi = rows
            .iter()
            .map(|r| r.drawn[j])
            .fold(f64::NEG_INFINITY, f64::max);
        if lo <= hi {
            drawn.insert(name.clone(), [lo, hi]);
        }
    }
    Summary {
        scenario: scenario.to_string(),
        seed,
        runs_requested,
        runs_recorded: n,
        missing: runs_requested
            - rows
                .iter()
                .map(|r| r.index)
                .filter(|&i| i < runs_requested)
                .collect::<std::collections::BTreeSet<_>>()
                .len() as u64,
        success_norm,
        success: Success {
            successes: k,
            runs: n,
            rate: if n == 0 { 0.0 } else { k as f64 / n as f64 },
            ci95: [lo, hi],
        },
        failures,
        convergence_time: Dist::new(
            "successful runs",
            values("convergence_time", &|r| r.success),
        ),
        max_abs_u: Dist::new("completed runs", values("max_abs_u", &completed)),
        total_variation_u: Dist::new("completed runs", values("total_variation_u", &completed)),
        final_kappa_hat: Dist::new("completed runs", values("final_kappa_hat", &completed)),
        drawn,
    }
}
