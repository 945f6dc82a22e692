//! The three commands. Each returns the process exit code on success (0, or 1 for a failed
//! design condition) and an error otherwise; `main` maps a [`ScenarioError`] to exit code 2.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::Context as _;
use smc_scenario::build;
use smc_scenario::design::{design_report, DesignReport, Item};
use smc_scenario::{Scenario, ScenarioError};

use crate::output::StagedDir;
use smc_scenario::run::RunSummary;

use crate::run::{self, Progress};

/// Loads a scenario and applies the `--t-final` override.
pub fn load(path: &Path, t_final: Option<f64>) -> Result<Scenario, ScenarioError> {
    let mut sc = smc_scenario::load(path)?;
    if let Some(t) = t_final {
        smc_scenario::override_t_final(&mut sc, t)?;
    }
    Ok(sc)
}

/// `smc run`.
pub fn run(
    path: &Path,
    out: &Path,
    quiet: bool,
    t_final: Option<f64>,
    figures: bool,
) -> anyhow::Result<u8> {
    let sc = load(path, t_final)?;
    let built = build::build(&sc)?;
    // Create the staging directory before the (possibly long) run so that an unusable target
    // is reported at once.
    let stage = StagedDir::create(out)?;
    let law = sc.controller.law();
    let mut progress = Progress::new(&format!("{} {law}", sc.name), sc.simulation.t_final, quiet);
    let opts = smc_scenario::run::sim_options(&sc);
    let outcome = run::simulate_built(&sc, built, &opts, &mut progress)?;
    let metrics = RunSummary::new(&sc, law, &outcome);
    let data = crate::output::Trajectory::new(law, outcome.record);
    if !outcome.stop.is_completed() {
        // The staging directory is dropped (deleted): nothing that looks finished is left.
        anyhow::bail!(
            "{}: run stopped: {}",
            sc.source.file.display(),
            metrics.status
        );
    }
    run::write_run(&stage, &sc, &data, &metrics, figures)?;
    let dir = stage.commit()?;
    if !quiet {
        eprintln!(
            "{}: {law}, t = {} s, ‖z(T)‖ = {:.3e}, reaching time {}, {} RHS evaluations, {:.2} s wall → {}",
            sc.name,
            metrics.t_final,
            metrics.metrics.final_norm_z,
            metrics.metrics.reaching_time.map_or("—".to_string(), |t| format!("{t:.3} s")),
            metrics.metrics.rhs_evals,
            metrics.metrics.wall_seconds,
            dir.display()
        );
    }
    Ok(0)
}

/// `smc check`'s text: the [`DesignReport`] of the scenario rendered line by line, and the
/// number of failed conditions.
pub fn check_report(sc: &Scenario) -> Result<(String, usize), ScenarioError> {
    Ok(render(&design_report(sc)?))
}

/// Renders a design report: one `[ ok ]`/`[FAIL]` line per condition.
pub fn render(r: &DesignReport) -> (String, usize) {
    let mut text = format!("{}\n", r.header);
    for s in &r.sections {
        let _ = writeln!(text, "\n{}", s.title);
        for item in &s.items {
            match item {
                Item::Info(line) => {
                    let _ = writeln!(text, "{line}");
                }
                Item::Condition { pass, text: t } => {
                    let _ = writeln!(text, "  [{}] {t}", if *pass { " ok " } else { "FAIL" });
                }
            }
        }
    }
    let failed = r.failed();
    let _ = writeln!(
        text,
        "\n{}",
        if failed == 0 {
            "all conditions hold".to_string()
        } else {
            format!("{failed} condition(s) FAIL")
        }
    );
    (text, failed)
}

/// `smc check`.
pub fn check(path: &Path) -> anyhow::Result<u8> {
    let sc = load(path, None)?;
    let (text, failed) = check_report(&sc)?;
    print!("{text}");
    Ok(if failed == 0 { 0 } else { 1 })
}

/// `smc paper`.
pub fn paper(
    out: &Path,
    quiet: bool,
    scenarios: Option<&Path>,
    t_final: Option<f64>,
) -> anyhow::Result<u8> {
    crate::paper::run(out, quiet, scenarios, t_final).context("smc paper")
}
