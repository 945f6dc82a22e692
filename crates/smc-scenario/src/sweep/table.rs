//! `runs.csv`: one row per run. Columns: `index, seed`, the drawn parameters, `success`, the
//! metrics, and last the quoted `reason` (empty on success). Numbers are written with Rust's
//! shortest round-trip formatting, so parsing a row and writing it again gives the same bytes;
//! an absent metric (e.g. a convergence time that never happened) is an empty field.

use crate::spec::{csv_num, Scenario};

use super::draw::{plant_params, Draw};
use crate::spec::SweepSpec;

/// The column layout of a sweep's `runs.csv` (fixed by the scenario and its `[sweep]` table).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Columns {
    /// Names of the drawn-parameter columns.
    pub drawn: Vec<String>,
    /// Names of the metric columns.
    pub metrics: Vec<String>,
}

impl Columns {
    /// The layout for a scenario and its sweep spec.
    pub fn new(sc: &Scenario, spec: &SweepSpec) -> Self {
        let mut drawn: Vec<String> = (1..=sc.n).map(|i| format!("z0_{i}")).collect();
        if spec.uncertainty_scale.is_some() {
            drawn.push("uncertainty_scale".into());
        }
        if spec.disturbance_frequency_scale.is_some() {
            drawn.push("disturbance_frequency_scale".into());
        }
        if spec.measurement_noise_std > 0.0 {
            drawn.push("noise_std".into());
        }
        if spec.ts.is_some() {
            drawn.push("ts".into());
        }
        if spec.parameter_mismatch > 0.0 {
            drawn.extend(
                plant_params(&sc.plant)
                    .into_iter()
                    .map(|(k, _)| format!("plant.{k}")),
            );
        }
        let mut metrics: Vec<String> = [
            "completed",
            "t_reached",
            "reaching_time",
            "convergence_time",
            "convergence_time_1e-2",
            "convergence_time_1e-3",
            "iae",
            "ise",
            "itae",
            "max_abs_u",
        ]
        .iter()
        .map(|s| (*s).to_string())
        .collect();
        metrics.extend((1..=sc.m).map(|i| format!("max_abs_u_{i}")));
        metrics.push("total_variation_u".into());
        metrics.extend((1..=sc.m).map(|i| format!("total_variation_u_{i}")));
        metrics.extend(
            [
                "control_energy",
                "final_norm_z",
                "final_kappa_hat",
                "rhs_evaluations",
                "accepted_steps",
            ]
            .iter()
            .map(|s| (*s).to_string()),
        );
        Self { drawn, metrics }
    }

    /// The header line (without newline).
    pub fn header(&self) -> String {
        let mut h = vec!["index".to_string(), "seed".to_string()];
        h.extend(self.drawn.iter().cloned());
        h.push("success".into());
        h.extend(self.metrics.iter().cloned());
        h.push("reason".into());
        h.join(",")
    }

    /// Total number of fields of a row.
    pub fn len(&self) -> usize {
        self.drawn.len() + self.metrics.len() + 4
    }

    /// Always false (a row has at least index, seed, success, reason).
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Position of a metric column.
    pub fn metric(&self, name: &str) -> Option<usize> {
        self.metrics.iter().position(|m| m == name)
    }
}

/// The drawn values of a [`Draw`] in the order of [`Columns::drawn`].
pub fn drawn_values(d: &Draw) -> Vec<f64> {
    let mut v = d.z0.clone();
    v.extend(d.uncertainty_scale);
    v.extend(d.frequency_scale);
    if d.noise_std > 0.0 {
        v.push(d.noise_std);
    }
    v.extend(d.ts);
    v.extend(d.params.iter().map(|(_, x)| *x));
    v
}

/// One row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// Run index.
    pub index: u64,
    /// Run seed.
    pub seed: u64,
    /// Drawn parameters (see [`Columns::drawn`]).
    pub drawn: Vec<f64>,
    /// Completed and converged.
    pub success: bool,
    /// Metrics (see [`Columns::metrics`]); None = absent.
    pub metrics: Vec<Option<f64>>,
    /// Why the run failed: `class: details` (empty on success).
    pub reason: String,
}

impl RunRow {
    /// The failure class: the reason up to its first `:` (empty on success).
    pub fn reason_class(&self) -> &str {
        self.reason.split(':').next().unwrap_or("").trim()
    }

    /// The CSV line (without newline).
    pub fn to_line(&self) -> String {
        let mut f = vec![self.index.to_string(), self.seed.to_string()];
        f.extend(self.drawn.iter().map(|x| csv_num(*x)));
        f.push(self.success.to_string());
        f.extend(
            self.metrics
                .iter()
                .map(|x| x.map_or_else(String::new, csv_num)),
        );
        let reason = self.reason.replace(['\n', '\r'], " ").replace('"', "\"\"");
        f.push(format!("\"{reason}\""));
        f.join(",")
    }

    /// Parses a line written by [`RunRow::to_line`] with layout `cols`; None when the line is
    /// malformed (e.g. torn by an interrupted write).
    pub fn parse(line: &str, cols: &Columns) -> Option<Self> {
        let nd = cols.drawn.len();
        let nm = cols.metrics.len();
        let mut it = line.splitn(nd + nm + 4, ',');
        let index = it.next()?.parse().ok()?;
        let seed = it.next()?.parse().ok()?;
        let mut drawn = Vec::with_capacity(nd);
        for _ in 0..nd {
            drawn.push(it.next()?.parse().ok()?);
        }
        let success = match it.next()? {
            "true" => true,
            "false" => false,
            _ => return None,
        };
        let mut metrics = Vec::with_capacity(nm);
        for _ in 0..nm {
            let f = it.next()?;
            metrics.push(if f.is_empty() {
                None
            } else {
                Some(f.parse().ok()?)
            });
        }
        let r = it.next()?;
        let inner = r.strip_prefix('"')?.strip_suffix('"')?;
        Some(Self {
            index,
            seed,
            drawn,
            success,
            metrics,
            reason: inner.replace("\"\"", "\""),
        })
    }
}
