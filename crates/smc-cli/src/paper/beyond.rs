//! The part of `smc paper` beyond the paper's figures (issue 16): the sampled-data law in its
//! explicit and implicit discretisation over the sample period Ts
//! ([`smc_scenario::discretisation`]), and the paper's law integrated by adaptive
//! Dormand–Prince through the sliding mode (`integrator.sliding = "filippov"`) next to the
//! fixed-step RK4 run of the figures.

use std::fmt::Write as _;
use std::path::Path;

use indicatif::ProgressBar;
use rayon::prelude::*;
use smc_scenario::discretisation::{self as disc, Comparison, SAMPLE_PERIODS};
use smc_scenario::spec::{Discretisation, IntegratorSpec, Mode, Scenario};

use super::{write_run, Done, Example};
use crate::discretisation::{trace_figure, ts_sweep_figure, write_tables};
use crate::plot::{self, Figure, Panel, Series};

/// Legend and `summary.json` method of the Dormand–Prince run.
pub(super) const FILIPPOV_LABEL: &str =
    "proposed (eq. 26–28), Dormand–Prince through the sliding mode";
/// Legend of the fixed-step run it is compared with.
const RK4_LABEL: &str = "proposed (eq. 26–28), RK4 h = 1e-4 (Figures)";
/// Tolerances of the adaptive run (those of `examples/scenarios/lorenz-filippov.toml`).
pub const FILIPPOV_RTOL: f64 = 1e-8;
/// Absolute tolerance of the adaptive run.
pub const FILIPPOV_ATOL: f64 = 1e-12;
/// File stem of the Ts sweep figure and its tables.
pub const TS_SWEEP: &str = "discretisation_ts_sweep";

/// The discretisation comparison: its rows, or why it could not run.
pub(super) type Discretised = Result<Vec<Comparison>, String>;

/// `sc` (a paper example) integrated by Dormand–Prince (rtol [`FILIPPOV_RTOL`], atol
/// [`FILIPPOV_ATOL`], the scenario defaults otherwise: h_max = dt_out) in continuous mode
/// through the sliding mode with the default entry options. For `lorenz.toml` this is
/// `lorenz-filippov.toml`.
pub fn filippov_variant(sc: &Scenario) -> Scenario {
    let mut sc = sc.clone();
    sc.name = format!("{}-filippov", sc.name);
    sc.simulation.mode = Mode::Continuous;
    sc.simulation.discretisation = Discretisation::Explicit;
    sc.integrator = IntegratorSpec::Dopri5(smc_integrate::DpOptions {
        rtol: FILIPPOV_RTOL,
        atol: FILIPPOV_ATOL,
        h_init: 0.0,
        h_min: 1e-12,
        h_max: sc.simulation.dt_out,
        max_steps: 10_000_000,
    });
    sc.sliding = Some(smc_sim::FilippovOptions::default());
    sc
}

/// The comparison's runs: (example, Ts, discretisation), examples in order, then the periods,
/// explicit before implicit (the row order of [`disc::compare`]).
pub(super) fn discretisation_jobs(examples: usize) -> Vec<(usize, f64, Discretisation)> {
    (0..examples)
        .flat_map(|e| {
            SAMPLE_PERIODS
                .iter()
                .flat_map(move |&ts| disc::DISCRETISATIONS.map(|(d, _)| (e, ts, d)))
        })
        .collect()
}

/// Runs `jobs` in parallel on each example's paper scenario (its horizon as overridden).
pub(super) fn discretise(
    examples: &[Example],
    jobs: &[(usize, f64, Discretisation)],
    bar: &ProgressBar,
) -> Discretised {
    let rows: Vec<Result<Comparison, String>> = jobs
        .par_iter()
        .map(|&(e, ts, d)| {
            let ex = &examples[e];
            let r = disc::run_variant(&disc::variant(&ex.scenarios[0].0, ts, d), ex.key)
                .map_err(|err| smc_scenario::error_chain(&err));
            bar.inc(1);
            r
        })
        .collect();
    rows.into_iter().collect()
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn log_norms(d: &Done, get: impl Fn(usize) -> f64) -> Vec<f64> {
    (0..d.data.record.len())
        .map(|k| get(k).max(1e-16).log10())
        .collect()
}

/// ‖s‖, ‖z‖ and κ̂ over t of the fixed-step and the event-located run, events marked.
fn filippov_figure(title: &str, rk4: &Done, fil: &Done) -> Figure {
    let markers = crate::run::event_markers(&fil.data);
    let runs = [(fil, FILIPPOV_LABEL, 0usize, 3u32), (rk4, RK4_LABEL, 1, 2)];
    let panel = |caption: &str, y_label: &str, y: &dyn Fn(&Done) -> Vec<f64>| Panel {
        caption: caption.to_string(),
        x_label: "time t (s)".into(),
        y_label: y_label.to_string(),
        series: runs
            .iter()
            .map(|(d, label, color, width)| Series {
                name: (*label).to_string(),
                x: d.data.t().to_vec(),
                y: y(d),
                color: *color,
                width: *width,
            })
            .collect(),
        x_is_time: true,
        y_range: None,
        markers: markers.clone(),
    };
    let mut s_panel = panel(
        "log10 ‖s‖ (−16: s = 0 exactly, on the sliding motion)",
        "log10 ‖s‖",
        &|d| log_norms(d, |k| norm(d.data.record.s(k))),
    );
    s_panel.y_range = Some((-16.5, 1.5));
    let z_panel = panel("log10 ‖z‖", "log10 ‖z‖", &|d| {
        log_norms(d, |k| norm(d.data.record.z(k)))
    });
    let mut k_panel = panel("adaptive gain κ-hat (eq. 28)", "κ-hat", &|d| {
        d.data.w_col("kappa_hat").unwrap_or_default()
    });
    // head room above the curves for the legend
    let (lo, hi) = k_panel
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo < hi {
        k_panel.y_range = Some((lo - 0.05 * (hi - lo), hi + 0.6 * (hi - lo)));
    }
    let mut f = Figure::new(
        format!(
            "{title}: Dormand–Prince (rtol {FILIPPOV_RTOL:e}) through the sliding mode vs RK4 h = 1e-4"
        ),
        vec![s_panel, z_panel, k_panel],
    );
    f.size = (1000, 1040);
    f
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or_else(|| "—".to_string(), |v| format!("{v:.digits$}"))
}

/// One row of the integration table.
fn integration_row(t: &mut String, example: &str, integrator: &str, d: &Done) {
    let m = &d.metrics.metrics;
    let sl = m.sliding.as_ref();
    let _ = writeln!(
        t,
        "| {example} | {integrator} | {} | {} / {} | {} | {} | {} | {} | {} | {:.3e} | {} |",
        m.rhs_evals,
        m.accepted_steps,
        m.rejected_steps,
        opt(sl.and_then(|s| s.reaching_time), 4),
        opt(sl.and_then(|s| s.sliding_onset), 4),
        sl.map_or("—".to_string(), |s| s.crossings.to_string()),
        sl.map_or("—".to_string(), |s| format!(
            "{} / {}",
            s.entries, s.exits
        )),
        opt(sl.map(|s| s.time_sliding), 4),
        m.final_norm_z,
        opt(m.final_kappa_hat, 7),
    );
}

/// Writes the figures and tables of this part into `dir` (runs under `runs_dir`) and appends
/// its section to `report`; returns the number of figures. `rk4[e]` / `fil[e]` are example
/// `e`'s fixed-step and event-located runs (`Err`: why the latter could not run).
pub(super) fn write_section(
    dir: &Path,
    runs_dir: &Path,
    examples: &[Example],
    rk4: &[&Done],
    fil: &[Result<Done, String>],
    disc: &Discretised,
    report: &mut String,
) -> anyhow::Result<usize> {
    let mut figs = 0;
    let _ = writeln!(
        report,
        "## Beyond the paper: the sampled-data law, explicit vs implicit discretisation\n"
    );
    match disc {
        Ok(rows) => {
            let _ = writeln!(
                report,
                "The paper's law sampled at Ts ∈ {{1e-4, 1e-3, 5e-3, 1e-2}} s (`simulation.mode = \"sampled\"`), \
                 `discretisation = \"explicit\"` (the continuous law advanced by explicit Euler) and `\"implicit\"` \
                 (backward Euler, docs/theory.md), the plant by RK4 with {} sub-steps per sample, output at the samples. \
                 After reaching = from the first sample with ‖s‖ ≤ {:e}. The table is also in `{TS_SWEEP}.csv` and `{TS_SWEEP}.md`.\n",
                disc::SUBSTEPS,
                disc::REACH_EPS
            );
            report.push_str(&disc::markdown_table(rows));
            write_tables(&dir.join(TS_SWEEP), rows)?;
            plot::render(&dir.join(TS_SWEEP), &ts_sweep_figure(rows))?;
            figs += 1;
            let _ = writeln!(
                report,
                "\n**Ts sweep.** sup ‖s‖, sup ‖z‖ and the total variation of u per second after reaching, and the final κ̂, \
                 against the sample period, both examples, explicit and implicit law.\n\n![Ts sweep]({TS_SWEEP}.png)\n"
            );
            for ex in examples {
                let at: Vec<&Comparison> = rows
                    .iter()
                    .filter(|r| r.loop_name == ex.key && r.ts == 1e-3)
                    .collect();
                if at.is_empty() {
                    continue;
                }
                let stem = format!("discretisation_{}", ex.key);
                plot::render(&dir.join(&stem), &trace_figure(ex.key, 1e-3, &at))?;
                figs += 1;
                let _ = writeln!(
                    report,
                    "**{}, Ts = 1 ms.** ‖s‖ and κ̂ at the samples, explicit and implicit law.\n\n![{}]({stem}.png)\n",
                    ex.title, ex.title
                );
            }
        }
        Err(why) => {
            let _ = writeln!(report, "Not run: {why}\n");
        }
    }
    let _ = writeln!(
        report,
        "## Beyond the paper: adaptive integration through the sliding mode\n\n\
         The paper's law of each example integrated by Dormand–Prince (rtol {FILIPPOV_RTOL:e}, atol {FILIPPOV_ATOL:e}) with \
         `integrator.sliding = \"filippov\"`: crossings of s = 0 located on the dense output, the sliding motion \
         integrated as its equivalent-control (Filippov) dynamics (docs/theory.md, \"Integration through the sliding mode\"), \
         next to the fixed-step RK4 run of the figures above (recorded at every step). \
         Without the event location Dormand–Prince stops with its step budget on the Lorenz loop at t ≈ 0.85 s. \
         Where the loop slides exactly (Lorenz), RK4's fixed step leaves a residual ‖s‖ (≈ 5e-8 at h = 1e-4) on which κ̂ keeps creeping \
         (eq. 28: κ̂̇ ∝ ‖s‖^(1/2)), so κ̂(T) and ‖z(T)‖ of the two runs differ by that residual's effect, not by integration error \
         (docs/theory.md compares with RK4 h = 1e-5 and its h → 0 extrapolation). \
         rhs evaluations count every plant evaluation (stepper stages, event location, the equivalent-σ solves). \
         Runs in `runs/<example>-filippov/` (events in `metrics.json`, key `sliding`).\n"
    );
    let mut t = String::from(
        "| example | integrator | rhs evaluations | steps accepted / rejected | s = 0 first reached (s) | sliding onset (s) | crossings | entries / exits | time sliding (s) | ‖z(T)‖ | κ̂(T) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut failed = String::new();
    for (e, ex) in examples.iter().enumerate() {
        integration_row(&mut t, ex.title, "RK4 h = 1e-4", rk4[e]);
        match &fil[e] {
            Ok(f) => integration_row(
                &mut t,
                ex.title,
                &format!("Dormand–Prince + Filippov, rtol {FILIPPOV_RTOL:e}"),
                f,
            ),
            Err(why) => {
                let _ = writeln!(
                    failed,
                    "- {}: Dormand–Prince + Filippov not run: {why}",
                    ex.title
                );
            }
        }
    }
    report.push_str(&t);
    let _ = writeln!(report);
    if !failed.is_empty() {
        let _ = writeln!(report, "{failed}");
    }
    for (e, ex) in examples.iter().enumerate() {
        let Ok(f) = &fil[e] else { continue };
        write_run(runs_dir, &format!("{}-filippov", ex.key), f, None)?;
        let stem = format!("filippov_{}", ex.key);
        plot::render(&dir.join(&stem), &filippov_figure(ex.title, rk4[e], f))?;
        figs += 1;
        let _ = writeln!(
            report,
            "**{}, through the sliding mode.** ‖s‖, ‖z‖ and κ̂ over t, Dormand–Prince + Filippov and RK4; \
             vertical lines: s = 0 first reached, sliding entered and left.\n\n![{}]({stem}.png)\n",
            ex.title, ex.title
        );
    }
    Ok(figs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// For the paper's Lorenz scenario the variant is the shipped `lorenz-filippov.toml`.
    #[test]
    fn filippov_variant_of_lorenz_is_the_shipped_file() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
        let base = smc_scenario::load(&root.join("lorenz.toml")).unwrap();
        let shipped = smc_scenario::load(&root.join("lorenz-filippov.toml")).unwrap();
        let v = filippov_variant(&base);
        assert_eq!(v.name, shipped.name);
        assert_eq!(v.integrator, shipped.integrator);
        assert_eq!(v.sliding, shipped.sliding);
        assert_eq!(v.simulation.mode, shipped.simulation.mode);
        assert_eq!(v.simulation.dt_out, shipped.simulation.dt_out);
        assert_eq!(v.simulation.t_final, shipped.simulation.t_final);
        assert_eq!(v.controller.law(), shipped.controller.law());
        // and the Duffing variant builds and validates the same way
        let d = filippov_variant(&smc_scenario::load(&root.join("duffing.toml")).unwrap());
        assert!(d.sliding.is_some());
        assert!(matches!(d.integrator, IntegratorSpec::Dopri5(o) if o.h_max == 1e-3));
    }
}
