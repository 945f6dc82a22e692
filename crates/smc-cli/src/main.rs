//! The `smc` command: `smc run`, `smc check`, `smc sweep`, `smc merge`, `smc tune`, `smc paper`.
//!
//! Exit codes: 0 success; 1 a design condition failed (`check`) or a run failed (fault,
//! I/O); 2 bad input (unreadable or invalid scenario, bad command line such as `smc sweep
//! --runs 0`).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use smc_cli::commands;

#[derive(Parser, Debug)]
#[command(
    name = "smc",
    version,
    about = "Robust adaptive sliding-mode control: scenarios, design checks, paper reproduction"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate a scenario; write trajectory.csv, metrics.json and figures into DIR.
    Run {
        /// The scenario file (TOML, see docs/scenarios.md).
        scenario: PathBuf,
        /// Output directory (written atomically: it appears only when complete).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Override simulation.t_final (seconds).
        #[arg(long, value_name = "SECONDS")]
        t_final: Option<f64>,
        /// Skip the figures (CSV and JSON only).
        #[arg(long)]
        no_figures: bool,
    },
    /// Print the design analysis (Assumptions 1–3, QB*, Theorem 1, gain conditions) without
    /// simulating. Exit code 1 when a condition fails.
    Check {
        /// The scenario file.
        scenario: PathBuf,
    },
    /// Monte Carlo sweep: N runs drawing what the scenario's [sweep] table marks as random;
    /// writes runs.csv, summary.json and figures into DIR.
    Sweep {
        /// The scenario file (with an optional [sweep] table).
        scenario: PathBuf,
        /// Number of runs (indices 0..N).
        #[arg(long, value_name = "N")]
        runs: u64,
        /// Master seed S: run i uses a generator seeded from (S, i).
        #[arg(long, value_name = "S", default_value_t = 0)]
        seed: u64,
        /// Output directory (finished runs are appended to runs.partial.csv as they finish).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Run only shard K of N: the indices i with i mod N = K (0 <= K < N).
        #[arg(long, value_name = "K/N", value_parser = smc_cli::sweep::parse_shard)]
        shard: Option<(u64, u64)>,
        /// Continue the sweep in DIR, skipping the runs it has finished.
        #[arg(long)]
        resume: bool,
        /// No progress bar and no summary on stderr.
        #[arg(long)]
        quiet: bool,
        /// Override simulation.t_final (seconds).
        #[arg(long, value_name = "SECONDS")]
        t_final: Option<f64>,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
        /// Sweep engine: `scalar` (default: one run at a time) or `lanes` (runs advanced
        /// together in SIMD lane groups; paper-asta on lorenz/duffing, rk4, continuous mode;
        /// the same rows; refused with the reason for other scenarios).
        #[arg(long, value_name = "ENGINE", default_value = "scalar")]
        engine: smc_scenario::sweep::lanes::Engine,
    },
    /// Merge sweep directories (shards, or partial sweeps) of one sweep into DIR.
    Merge {
        /// The sweep directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory (must not exist or be empty).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// No summary on stderr.
        #[arg(long)]
        quiet: bool,
        /// Skip the figures.
        #[arg(long)]
        no_figures: bool,
    },
    /// Tune the law's gains (and optionally the surface) over the [sweep] draws, with
    /// Assumptions 1–3, Theorem 1 and the law's gain conditions as hard constraints; writes
    /// tuned.toml, history.csv, report.md and convergence.{svg,png} into DIR (docs/tuning.md).
    Tune {
        /// The scenario file (with [tune] and optionally [sweep] tables).
        scenario: PathBuf,
        /// Output directory (history.csv is the journal that --resume replays).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Continue the tuning run journaled in DIR.
        #[arg(long)]
        resume: bool,
        /// Threads for the draws (default: all cores; the result does not depend on it).
        #[arg(long, value_name = "N", default_value_t = 0)]
        threads: usize,
        /// Override tune.max_evaluations.
        #[arg(long, value_name = "N")]
        max_evaluations: Option<u64>,
        /// Override tune.max_wall_seconds.
        #[arg(long, value_name = "SECONDS")]
        max_wall_seconds: Option<f64>,
        /// No progress bar and no summary on stderr.
        #[arg(long)]
        quiet: bool,
        /// Skip the figure.
        #[arg(long)]
        no_figures: bool,
    },
    /// Reproduce the paper's Section IV (figures 1–17, metrics table, report.md) into DIR.
    Paper {
        /// Output directory (written atomically).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Directory holding duffing.toml and lorenz.toml (default: the built-in copies of
        /// examples/scenarios).
        #[arg(long, value_name = "DIR")]
        scenarios: Option<PathBuf>,
        /// Shorten every horizon to this many seconds (for quick tests).
        #[arg(long, value_name = "SECONDS")]
        t_final: Option<f64>,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    // Best effort: without the handlers a signal leaves staging directories, which the next
    // run into the same parent removes.
    let _ = smc_cli::output::install_signal_cleanup();
    let result = match cli.command {
        Command::Run {
            scenario,
            out,
            quiet,
            t_final,
            no_figures,
        } => commands::run(&scenario, &out, quiet, t_final, !no_figures),
        Command::Check { scenario } => commands::check(&scenario),
        Command::Sweep {
            scenario,
            runs,
            seed,
            out,
            shard,
            resume,
            quiet,
            t_final,
            no_figures,
            engine,
        } => smc_cli::sweep::cli::sweep_with(
            &scenario,
            &out,
            &smc_cli::sweep::SweepOptions {
                runs,
                seed,
                shard,
                resume,
                quiet,
                figures: !no_figures,
            },
            t_final,
            engine,
        ),
        Command::Merge {
            dirs,
            out,
            quiet,
            no_figures,
        } => smc_cli::sweep::cli::merge_dirs(&dirs, &out, quiet, !no_figures),
        Command::Tune {
            scenario,
            out,
            resume,
            threads,
            max_evaluations,
            max_wall_seconds,
            quiet,
            no_figures,
        } => smc_cli::tune::tune(
            &scenario,
            &out,
            &smc_cli::tune::TuneCliOptions {
                threads,
                resume,
                quiet,
                figures: !no_figures,
                max_evaluations,
                max_wall_seconds,
            },
        ),
        Command::Paper {
            out,
            quiet,
            scenarios,
            t_final,
        } => commands::paper(&out, quiet, scenarios.as_deref(), t_final),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            if let Some(se) = smc_cli::tune::scenario_error(&e) {
                eprintln!("error: {se}");
                return ExitCode::from(2);
            }
            if let Some(te) = e.downcast_ref::<smc_cli::tune::TuneCliError>() {
                if te.is_usage() {
                    eprintln!("error: {te}");
                    return ExitCode::from(2);
                }
            }
            if let Some(se) = e.downcast_ref::<smc_cli::sweep::SweepError>() {
                if se.is_usage() {
                    eprintln!("error: {se}");
                    return ExitCode::from(2);
                }
            }
            eprintln!("error: {}", smc_scenario::error_chain(e.as_ref()));
            ExitCode::from(1)
        }
    }
}
