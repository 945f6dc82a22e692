//! `smc tune SCENARIO --out DIR`: gain design over Monte Carlo draws with the theorems as hard
//! constraints ([`smc_scenario::tune`], docs/tuning.md).
//!
//! Files of `DIR`:
//! * `tune.json`: manifest (scenario file, the hash of its effective scenario and of its
//!   `[tune]` table, the `history.csv` header): `--resume` refuses a directory of another run.
//! * `history.csv`: every candidate (gains, feasibility, cost, draws, reason), appended and
//!   flushed as each is evaluated: it is the journal that `--resume` replays. A torn last
//!   line (a kill mid-write) is dropped on resume.
//! * `tuned.toml`: the input scenario with the best certified gains, runnable by `smc run`.
//! * `report.md`: the starting and the tuned gains on held-out draws (`tune.holdout_seed`),
//!   cost terms, success rate with its Wilson 95 % interval, the certificate.
//! * `convergence.{svg,png}`: cost of every candidate and the best so far.

use std::fmt::Write as _;
use std::fs::{self, OpenOptions};
use std::io::{self, Write as _};
use std::path::{Path, PathBuf};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plotters::prelude::*;
use serde::{Deserialize, Serialize};

use smc_scenario::sweep::identity::{fnv1a, identity};
use smc_scenario::sweep::summary::{wilson, Z95};
use smc_scenario::tune::{self, Evaluation, Record, TuneError, TuneOptions, Tuner};
use smc_scenario::ScenarioError;

use crate::plot::{ensure_font, tick_label, PlotError, FAMILY};

/// Options of `smc tune`.
#[derive(Clone, Debug, Default)]
pub struct TuneCliOptions {
    /// Rayon threads for the draws (0: all cores).
    pub threads: usize,
    /// Continue the run journaled in DIR.
    pub resume: bool,
    /// No progress bar and no summary on stderr.
    pub quiet: bool,
    /// Skip the figure.
    pub figures: bool,
    /// Override `tune.max_evaluations`.
    pub max_evaluations: Option<u64>,
    /// Override `tune.max_wall_seconds`.
    pub max_wall_seconds: Option<f64>,
}

/// Errors of `smc tune` that are not bad scenario input.
#[derive(Debug, thiserror::Error)]
pub enum TuneCliError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: io::Error,
    },
    /// DIR holds a tuning run and `--resume` was not given.
    #[error("{}: already holds a tuning run (tune.json); pass --resume to continue it or choose another --out", dir.display())]
    Exists {
        /// The directory.
        dir: PathBuf,
    },
    /// DIR exists, is not empty and is not a tuning run.
    #[error("{}: exists and is not a tuning directory (no tune.json); choose another --out", dir.display())]
    NotATuneDir {
        /// The directory.
        dir: PathBuf,
    },
    /// `--resume` on a directory of another scenario or `[tune]` table.
    #[error("{}: {what} differs from this run's: it holds another tuning run; choose another --out", dir.display())]
    Mismatch {
        /// The directory.
        dir: PathBuf,
        /// Which manifest field.
        what: &'static str,
    },
    /// A complete line of `history.csv` that is not a record.
    #[error("{}:{line}: not a record of this tuning run (garbled?); delete that line and the ones after it to recompute them", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
    },
    /// No feasible candidate within the budget.
    #[error("no candidate satisfied every constraint within the budget ({evaluated} evaluated; reasons in {}): nothing to return", history.display())]
    NoFeasible {
        /// Candidates evaluated.
        evaluated: usize,
        /// The history file.
        history: PathBuf,
    },
    /// A bad command-line value (exit code 2).
    #[error("{0}")]
    Options(String),
    /// Figure rendering failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
}

impl TuneCliError {
    /// True for errors of the command line itself (exit code 2).
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::Options(_))
    }
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> TuneCliError + '_ {
    move |source| TuneCliError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// `tune.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The scenario file as given.
    pub scenario: String,
    /// Hash of the effective scenario (`smc_scenario::sweep::identity`).
    pub scenario_hash: String,
    /// Hash of the checked `[tune]` table after command-line overrides of the budget are
    /// taken out (a resumed run may extend the budget).
    pub tune_hash: String,
    /// `history.csv` header.
    pub header: String,
}

fn manifest(path: &Path, t: &Tuner) -> Manifest {
    let mut spec = t.spec.clone();
    spec.max_evaluations = 0;
    spec.max_wall_seconds = None;
    Manifest {
        scenario: path.display().to_string(),
        scenario_hash: identity(&t.scenario).hash,
        tune_hash: fnv1a(&format!("{spec:?}")),
        header: Record::header(&t.spec),
    }
}

/// Reads the journal: the records of complete lines; a torn last line is cut off the file.
fn read_journal(path: &Path, header: &str, nvars: usize) -> Result<Vec<Record>, TuneCliError> {
    let text = match fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path)(e)),
    };
    let complete = match text.rfind('\n') {
        Some(p) => &text[..=p],
        None => "",
    };
    if complete.len() < text.len() {
        // A kill mid-write: drop the torn line so that appends start on a fresh line.
        let f = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_err(path))?;
        f.set_len(complete.len() as u64).map_err(io_err(path))?;
    }
    let mut out = Vec::new();
    for (k, line) in complete.lines().enumerate() {
        if k == 0 {
            if line != header {
                return Err(TuneCliError::Mismatch {
                    dir: path.to_path_buf(),
                    what: "the history.csv header",
                });
            }
            continue;
        }
        let rec = Record::parse(line, nvars)
            .filter(|r| r.index as usize == out.len())
            .ok_or(TuneCliError::Corrupt {
                path: path.to_path_buf(),
                line: k + 1,
            })?;
        out.push(rec);
    }
    Ok(out)
}

fn write_atomic(path: &Path, text: &str) -> Result<(), TuneCliError> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, text).map_err(io_err(&tmp))?;
    fs::rename(&tmp, path).map_err(io_err(path))
}

/// `smc tune`.
pub fn tune(path: &Path, out: &Path, opts: &TuneCliOptions) -> anyhow::Result<u8> {
    let mut tuner = tune::load(path).map_err(|e| match e {
        TuneError::Scenario(s) => anyhow::Error::from(s),
        other => anyhow::Error::from(other),
    })?;
    if let Some(n) = opts.max_evaluations {
        if n == 0 {
            return Err(TuneCliError::Options("--max-evaluations must be >= 1".into()).into());
        }
        tuner.spec.max_evaluations = n;
    }
    if let Some(w) = opts.max_wall_seconds {
        if !(w.is_finite() && w > 0.0) {
            return Err(
                TuneCliError::Options(format!("--max-wall-seconds must be > 0, got {w}")).into(),
            );
        }
        tuner.spec.max_wall_seconds = Some(w);
    }
    let man = manifest(path, &tuner);
    let mpath = out.join("tune.json");
    let hpath = out.join("history.csv");
    let replay = if mpath.exists() {
        if !opts.resume {
            return Err(TuneCliError::Exists {
                dir: out.to_path_buf(),
            }
            .into());
        }
        let text = fs::read_to_string(&mpath).map_err(io_err(&mpath))?;
        let old: Manifest = serde_json::from_str(&text).map_err(|_| TuneCliError::Mismatch {
            dir: out.to_path_buf(),
            what: "tune.json",
        })?;
        for (what, a, b) in [
            (
                "the effective scenario",
                &old.scenario_hash,
                &man.scenario_hash,
            ),
            ("the [tune] table", &old.tune_hash, &man.tune_hash),
            ("the history.csv header", &old.header, &man.header),
        ] {
            if a != b {
                return Err(TuneCliError::Mismatch {
                    dir: out.to_path_buf(),
                    what,
                }
                .into());
            }
        }
        read_journal(&hpath, &man.header, tuner.spec.variables.len())?
    } else {
        if out.exists() && fs::read_dir(out).map_err(io_err(out))?.next().is_some() {
            return Err(TuneCliError::NotATuneDir {
                dir: out.to_path_buf(),
            }
            .into());
        }
        fs::create_dir_all(out).map_err(io_err(out))?;
        let text =
            serde_json::to_string_pretty(&man).map_err(|e| io_err(&mpath)(io::Error::other(e)))?;
        write_atomic(&mpath, &(text + "\n"))?;
        write_atomic(&hpath, &format!("{}\n", man.header))?;
        Vec::new()
    };
    let mut journal = OpenOptions::new()
        .append(true)
        .open(&hpath)
        .map_err(io_err(&hpath))?;
    let bar = ProgressBar::with_draw_target(
        Some(tuner.spec.max_evaluations),
        if opts.quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} candidates, {elapsed} (ETA {eta}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_prefix(format!("tune {}", tuner.scenario.name));
    bar.set_position(replay.len() as u64);
    let mut write_err: Option<TuneCliError> = None;
    let mut on_record = |r: &Record, best: Option<f64>| {
        if write_err.is_none() {
            if let Err(e) = journal
                .write_all(format!("{}\n", r.to_line()).as_bytes())
                .and_then(|_| journal.flush())
            {
                write_err = Some(io_err(&hpath)(e));
            }
        }
        bar.inc(1);
        bar.set_message(best.map_or_else(
            || "no feasible candidate yet".into(),
            |b| format!("best cost {b:.6}"),
        ));
    };
    let outcome = tuner.run(TuneOptions {
        threads: opts.threads,
        replay,
        on_record: &mut on_record,
    })?;
    bar.finish_and_clear();
    if let Some(e) = write_err {
        return Err(e.into());
    }
    let Some(best) = outcome.best else {
        return Err(TuneCliError::NoFeasible {
            evaluated: outcome.history.len(),
            history: hpath,
        }
        .into());
    };
    let best_rec = &outcome.history[best];
    let pool = tune::pool(opts.threads)?;
    let spec = &tuner.spec;
    // Held-out comparison: the file's own gains (unclamped) and the best candidate.
    let start = tuner.assess(&spec.start(), spec.holdout_seed, spec.holdout_draws, &pool);
    let tuned = tuner.assess(&best_rec.x, spec.holdout_seed, spec.holdout_draws, &pool);
    let (_, best_cert, best_text) = tuner
        .certify(&best_rec.x)
        .map_err(|r| anyhow::anyhow!("the best candidate no longer certifies: {r}"))?;
    let header = format!(
        "# Tuned by `smc tune {}`: candidate {} of {} ({} feasible), cost {} on {} draws (seed {}).\n# Certified: Assumptions 1–3, Theorem 1{}, the law's gain conditions. Report: report.md.\n",
        path.display(),
        best_rec.index,
        outcome.history.len(),
        outcome.history.iter().filter(|r| r.feasible).count(),
        best_rec.cost.unwrap_or(f64::NAN),
        spec.draws,
        spec.draw_seed,
        best_cert
            .theorem1
            .map_or_else(String::new, |t| format!(
                " (χ = {:.4}, η = {:.4}, θ = {:.4}, bound (24) {:.4} s)",
                t[0], t[1], t[2], t[3]
            )),
    );
    write_atomic(&out.join("tuned.toml"), &(header + &best_text))?;
    let report = report(path, &tuner, &outcome, best, &start, &tuned);
    write_atomic(&out.join("report.md"), &report)?;
    if opts.figures {
        convergence_figure(
            &out.join("convergence"),
            &tuner.scenario.name,
            &outcome.history,
        )?;
    }
    if !opts.quiet {
        let line = |name: &str, a: &AssessResult| match a {
            Ok((_, _, e)) => format!(
                "  {name}: held-out cost {:.6}, success {}/{}",
                e.cost, e.successes, e.runs
            ),
            Err((r, _)) => format!("  {name}: infeasible ({r})"),
        };
        eprintln!(
            "{}: {} candidates ({} replayed, {} infeasible), stopped by the {} budget; best #{} cost {:.6}\n{}\n{}\n  → {}",
            tuner.scenario.name,
            outcome.history.len(),
            outcome.replayed,
            outcome.history.iter().filter(|r| !r.feasible).count(),
            match outcome.stop {
                tune::Stop::Evaluations => "evaluation",
                tune::Stop::WallTime => "wall-time",
            },
            best_rec.index,
            best_rec.cost.unwrap_or(f64::NAN),
            line("start", &start),
            line("tuned", &tuned),
            out.display()
        );
    }
    Ok(0)
}

type AssessResult =
    Result<(smc_scenario::Scenario, tune::Certificate, Evaluation), (String, Option<Evaluation>)>;

fn g(x: f64) -> String {
    smc_scenario::spec::num(x)
}

/// `report.md`.
fn report(
    path: &Path,
    t: &Tuner,
    o: &tune::TuneOutcome,
    best: usize,
    start: &AssessResult,
    tuned: &AssessResult,
) -> String {
    let spec = &t.spec;
    let b = &o.history[best];
    let mut r = String::new();
    let _ = writeln!(r, "# smc tune: {}\n", t.scenario.name);
    let _ = writeln!(
        r,
        "Scenario `{}`, law `{}`. {} candidates evaluated ({} replayed from the journal, {} infeasible), stopped by the {} budget. Optimiser: argmin particle swarm, {} particles, seed {}. Every candidate saw the same {} draws (master seed {}).\n",
        path.display(),
        t.scenario.controller.law(),
        o.history.len(),
        o.replayed,
        o.history.iter().filter(|r| !r.feasible).count(),
        match o.stop {
            tune::Stop::Evaluations => "evaluation",
            tune::Stop::WallTime => "wall-time",
        },
        spec.particles,
        spec.seed,
        spec.draws,
        spec.draw_seed
    );
    let terms: Vec<String> = spec
        .cost
        .terms
        .iter()
        .map(|(term, w)| format!("{} · {:?}({})", g(*w), spec.cost.statistic, term.key()))
        .chain(
            (spec.cost.failure_rate > 0.0)
                .then(|| format!("{} · failure_rate", g(spec.cost.failure_rate))),
        )
        .collect();
    let _ = writeln!(r, "Cost: {}.\n", terms.join(" + "));
    let _ = writeln!(
        r,
        "## Gains\n\n| variable | bounds | start | tuned |\n|---|---|---|---|"
    );
    for (v, x) in spec.variables.iter().zip(&b.x) {
        let _ = writeln!(
            r,
            "| `{}` | [{}, {}] | {} | {} |",
            v.key,
            g(v.lo),
            g(v.hi),
            g(v.start),
            g(*x)
        );
    }
    let _ = writeln!(
        r,
        "\n## Held-out comparison\n\n{} fresh draws of the `[sweep]` table with master seed {} (the optimiser used seed {}).\n",
        spec.holdout_draws, spec.holdout_seed, spec.draw_seed
    );
    let mut h = "| | cost |".to_string();
    let mut sep = "|---|---|".to_string();
    for (term, _) in &spec.cost.terms {
        let _ = write!(h, " {:?} {} |", spec.cost.statistic, term.key());
        sep.push_str("---|");
    }
    h.push_str(" success | Wilson 95 % CI | max \\|u\\| | certified |");
    sep.push_str("---|---|---|---|");
    let _ = writeln!(r, "{h}\n{sep}");
    let mut costs = [None, None];
    for (k, (name, a)) in [("start", start), ("tuned", tuned)].into_iter().enumerate() {
        match a {
            Ok((_, cert, e)) => {
                costs[k] = Some(e.cost);
                let (lo, hi) = wilson(e.successes, e.runs, Z95);
                let mut line = format!("| {name} | {} |", g(e.cost));
                for v in &e.terms {
                    let _ = write!(line, " {} |", g(*v));
                }
                let _ = write!(
                    line,
                    " {}/{} = {:.4} | [{:.4}, {:.4}] | {} | yes{} |",
                    e.successes,
                    e.runs,
                    e.successes as f64 / e.runs.max(1) as f64,
                    lo,
                    hi,
                    g(e.max_abs_u),
                    cert.theorem1.map_or_else(String::new, |t| format!(
                        ": χ = {:.4}, η = {:.4}, θ = {:.4}, bound (24) {:.4} s",
                        t[0], t[1], t[2], t[3]
                    ))
                );
                let _ = writeln!(r, "{line}");
            }
            Err((reason, _)) => {
                let _ = writeln!(r, "| {name} | — | infeasible: {reason} |");
            }
        }
    }
    if let [Some(a), Some(b)] = costs {
        if a.is_finite() && a > 0.0 {
            let _ = writeln!(
                r,
                "\nHeld-out cost change: {:+.1} % ({} → {}).",
                100.0 * (b - a) / a,
                g(a),
                g(b)
            );
        }
    }
    let mut reasons: std::collections::BTreeMap<String, usize> = Default::default();
    for rec in o.history.iter().filter(|r| !r.feasible) {
        let class = rec.reason.split(':').next().unwrap_or("").to_string();
        *reasons.entry(class).or_default() += 1;
    }
    if !reasons.is_empty() {
        let _ = writeln!(
            r,
            "\n## Infeasible candidates\n\n| class | count |\n|---|---|"
        );
        for (k, v) in reasons {
            let _ = writeln!(r, "| {k} | {v} |");
        }
        let _ = writeln!(r, "\nEach one's reason is in `history.csv`.");
    }
    r
}

/// `convergence.{svg,png}`: every feasible candidate's cost (dots), the best so far (line) and
/// the infeasible candidates (red crosses on the top edge).
pub fn convergence_figure(stem: &Path, name: &str, history: &[Record]) -> Result<(), PlotError> {
    ensure_font();
    let feasible: Vec<(f64, f64)> = history
        .iter()
        .filter_map(|r| {
            r.cost
                .filter(|c| c.is_finite())
                .map(|c| (r.index as f64, c))
        })
        .collect();
    let mut best = Vec::new();
    let mut cur = f64::INFINITY;
    for r in history {
        if let Some(c) = r.cost.filter(|c| c.is_finite()) {
            cur = cur.min(c);
        }
        if cur.is_finite() {
            best.push((r.index as f64, cur));
        }
    }
    let infeasible: Vec<f64> = history
        .iter()
        .filter(|r| !r.feasible)
        .map(|r| r.index as f64)
        .collect();
    let mut ys: Vec<f64> = feasible.iter().map(|p| p.1).collect();
    ys.sort_by(f64::total_cmp);
    let ylo = ys.first().copied().unwrap_or(0.0);
    // Clip the view at the 90th percentile so that a few bad candidates do not flatten it.
    let yhi = smc_scenario::sweep::summary::quantile(&ys, 0.9).unwrap_or(1.0);
    let (ylo, yhi) = if yhi > ylo {
        (ylo - 0.05 * (yhi - ylo), yhi + 0.1 * (yhi - ylo))
    } else {
        (
            ylo - 0.5 * ylo.abs().max(1e-3),
            ylo + 0.5 * ylo.abs().max(1e-3),
        )
    };
    let xhi = history.len().max(2) as f64;
    let title = format!(
        "{name}: tuning convergence ({} candidates, {} infeasible)",
        history.len(),
        infeasible.len()
    );
    fn draw<DB: DrawingBackend>(
        root: &DrawingArea<DB, plotters::coord::Shift>,
        title: &str,
        (xhi, ylo, yhi): (f64, f64, f64),
        feasible: &[(f64, f64)],
        best: &[(f64, f64)],
        infeasible: &[f64],
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(s)?;
        let mut chart = ChartBuilder::on(root)
            .margin(16)
            .caption(title, (FAMILY, 22).into_font())
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..xhi, ylo..yhi)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc("candidate")
            .y_desc("cost (tuning draws)")
            .label_style((FAMILY, 14).into_font())
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .draw()
            .map_err(s)?;
        let blue = RGBColor(31, 119, 180);
        chart
            .draw_series(
                feasible
                    .iter()
                    .filter(|p| p.1 <= yhi)
                    .map(|&(x, y)| Circle::new((x, y), 3, blue.mix(0.6).filled())),
            )
            .map_err(s)?
            .label("feasible candidate")
            .legend(move |(x, y)| Circle::new((x, y), 3, blue.filled()));
        let red = RGBColor(200, 20, 20);
        chart
            .draw_series(LineSeries::new(best.iter().copied(), red.stroke_width(3)))
            .map_err(s)?
            .label("best so far")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(3)));
        chart
            .draw_series(
                infeasible
                    .iter()
                    .map(|&x| Cross::new((x, yhi), 4, RGBColor(90, 90, 90))),
            )
            .map_err(s)?
            .label("infeasible (top edge)")
            .legend(|(x, y)| Cross::new((x, y), 4, RGBColor(90, 90, 90)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FAMILY, 14).into_font())
            .draw()
            .map_err(s)?;
        Ok(())
    }
    let view = (xhi, ylo, yhi);
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let err = |p: &Path| {
        let file = p.display().to_string();
        move |message: String| PlotError {
            file: file.clone(),
            message,
        }
    };
    {
        let root = SVGBackend::new(&svg, (1000, 600)).into_drawing_area();
        draw(&root, &title, view, &feasible, &best, &infeasible).map_err(err(&svg))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(err(&svg))?;
    }
    {
        let root = BitMapBackend::new(&png, (1000, 600)).into_drawing_area();
        draw(&root, &title, view, &feasible, &best, &infeasible).map_err(err(&png))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(err(&png))?;
    }
    Ok(())
}

/// Bad input from the tuning layer as a [`ScenarioError`], when it is one.
pub fn scenario_error(e: &anyhow::Error) -> Option<&ScenarioError> {
    match e.downcast_ref::<TuneError>() {
        Some(TuneError::Scenario(s)) => Some(s),
        _ => e.downcast_ref::<ScenarioError>(),
    }
}
