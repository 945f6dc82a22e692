//! The `smc sweep` and `smc merge` commands (called from `main`).

use std::path::{Path, PathBuf};

use crate::commands;

use smc_scenario::sweep::lanes::Engine;

use super::{merge, run_sweep_with, Summary, SweepOptions};

fn pct(x: Option<f64>) -> String {
    x.map_or_else(|| "—".to_string(), |v| format!("{v:.4}"))
}

/// One paragraph of results for stderr.
pub fn describe(s: &Summary) -> String {
    let mut t = format!(
        "{}: {}/{} runs succeeded, rate {:.4} (Wilson 95 % CI [{:.4}, {:.4}])",
        s.scenario,
        s.success.successes,
        s.success.runs,
        s.success.rate,
        s.success.ci95[0],
        s.success.ci95[1]
    );
    if s.missing > 0 {
        t.push_str(&format!(
            ", {} of {} runs missing",
            s.missing, s.runs_requested
        ));
    }
    for (k, v) in &s.failures {
        t.push_str(&format!("\n  failed ({k}): {v}"));
    }
    for (name, d) in [
        ("convergence time (s)", &s.convergence_time),
        ("max |u|", &s.max_abs_u),
        ("total variation of u", &s.total_variation_u),
        ("final κ̂", &s.final_kappa_hat),
    ] {
        if d.n > 0 {
            t.push_str(&format!(
                "\n  {name}: p5 {} p50 {} p95 {} (n = {})",
                pct(d.p5),
                pct(d.p50),
                pct(d.p95),
                d.n
            ));
        }
    }
    t
}

/// `smc sweep`. Exit code 0 when every run of the shard has a row (failed runs are results).
///
/// The nominal scenario (no draw applied) is built once before any run: a scenario that
/// cannot be built is bad input (a `ScenarioError`, exit code 2), not N failed rows.
pub fn sweep(
    path: &Path,
    out: &Path,
    opts: &SweepOptions,
    t_final: Option<f64>,
) -> anyhow::Result<u8> {
    sweep_with(path, out, opts, t_final, Engine::Scalar)
}

/// [`sweep`] with the engine of `--engine` (`lanes`: refused, exit code 2, for a scenario
/// the lane engine does not cover).
pub fn sweep_with(
    path: &Path,
    out: &Path,
    opts: &SweepOptions,
    t_final: Option<f64>,
    engine: Engine,
) -> anyhow::Result<u8> {
    let sc = commands::load(path, t_final)?;
    smc_scenario::build::build(&sc)?;
    let rep = run_sweep_with(&sc, opts, out, engine)?;
    for n in &rep.notes {
        eprintln!("note: {n}");
    }
    if !opts.quiet {
        eprintln!(
            "{}\n  {} runs simulated, {} already done → {}",
            describe(&rep.summary),
            rep.ran,
            rep.skipped,
            rep.dir.display()
        );
    }
    Ok(0)
}

/// `smc merge`.
pub fn merge_dirs(dirs: &[PathBuf], out: &Path, quiet: bool, figures: bool) -> anyhow::Result<u8> {
    let s = merge(dirs, out, figures)?;
    if !quiet {
        eprintln!(
            "{}\n  merged {} directories → {}",
            describe(&s),
            dirs.len(),
            out.display()
        );
    }
    Ok(0)
}
