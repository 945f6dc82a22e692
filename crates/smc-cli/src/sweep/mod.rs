//! Monte Carlo sweeps over what a scenario's `[sweep]` table marks as random: the initial
//! state (a box), the uncertainty amplitude, the disturbance frequency, measurement noise, the
//! sample period and a parameter mismatch between the nominal model the controller is designed
//! on and the truth plant.
//!
//! * Run `i` uses its own generator seeded by [`smc_scenario::sweep::draw::run_seed`]`(S, i)`: results depend on
//!   `(scenario, S, i)` only, not on the thread count (rayon's global pool, so
//!   `RAYON_NUM_THREADS` applies) or on the shard layout.
//! * `--shard K/N` runs the indices `i ≡ K (mod N)`, K = 0..N−1 (a job array's index);
//!   [`merge`] unions shard directories into one.
//! * Every finished run is appended to `DIR/runs.partial.csv` and flushed at once; an
//!   interrupted sweep keeps them, and [`SweepOptions::resume`] skips their indices. When all
//!   indices are done the rows are sorted into `DIR/runs.csv` (written to a temporary file and
//!   renamed), then `summary.json` and the figures are written and the journal is removed.
//! * A run that faults or cannot be built is a failed row with its reason; the sweep goes on.
//!
//! * A sweep is identified by its *effective* scenario ([`mod@smc_scenario::sweep::identity`]:
//!   every override such as `--t-final` applied, the file's text and comments left out), its
//!   seed, its shard and its `runs.csv` header. `--resume` and [`merge`] refuse directories that
//!   differ in any of these and name what differs (the horizon `t_final` in clear). A manifest
//!   written before the effective identity was recorded cannot be checked and is refused.
//! * Runs rule of `--resume`: a larger `--runs` *extends* the sweep (indices `old..new` are
//!   added; run `i` does not depend on N, so the first `old` rows stay valid), a smaller one is
//!   refused ([`SweepError::FewerRuns`]). The summary always counts the runs of the manifest's
//!   `runs` only, so `runs_recorded <= runs_requested`.
//! * The journal is written one whole line (row and newline) per `write_all`. A last line
//!   without its newline is torn (a full disk, a kill mid-write): `--resume` truncates the
//!   journal to its last complete line (and says so), [`merge`] refuses it naming file and
//!   line. A complete line that is not a row written by this sweep (it does not parse back to
//!   itself) is refused by both, naming file and line.
//! * At most [`MAX_RUNS`] runs; the shard's indices are iterated arithmetically (only the set of
//!   finished indices read from the journal is held in memory).
//!
//! Files of `DIR`: `sweep.json` (manifest: scenario, hash of its text, effective identity,
//! seed, runs, shard, header), `runs.csv`, `summary.json`, `histograms.{svg,png}`,
//! `scatter.{svg,png}`, `scenario.toml` (a copy).

pub mod cli;
pub mod figures;

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{self, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use smc_scenario::Scenario;

use smc_scenario::spec::SweepSpec;
use smc_scenario::sweep::identity::{differing_sections, identity};
use smc_scenario::sweep::lanes::{self, Engine};
use smc_scenario::sweep::{guarded_run, summarize, Columns, RunRow, Summary};

/// Errors of a sweep or a merge (not bad scenario input, which is a `ScenarioError`).
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: io::Error,
    },
    /// The output directory already holds a sweep and `--resume` was not given.
    #[error("{}: already holds a sweep (sweep.json); pass --resume to continue it or choose another --out", dir.display())]
    Exists {
        /// The directory.
        dir: PathBuf,
    },
    /// The output directory exists, is not empty and is not a sweep.
    #[error("{}: exists and is not a sweep directory (no sweep.json); choose another --out", dir.display())]
    NotASweep {
        /// The directory.
        dir: PathBuf,
    },
    /// Resuming or merging directories of different sweeps.
    #[error("{}: {what} differs: expected {expected}, found {found}", dir.display())]
    Mismatch {
        /// The directory.
        dir: PathBuf,
        /// Which manifest field.
        what: &'static str,
        /// The value of the sweep being continued or of the first merged directory.
        expected: String,
        /// The value in `dir`.
        found: String,
    },
    /// Two merged directories have different rows for the same run index.
    #[error("run {index}: {} and {} disagree", a.display(), b.display())]
    Conflict {
        /// The run index.
        index: u64,
        /// First directory.
        a: PathBuf,
        /// Second directory.
        b: PathBuf,
    },
    /// A malformed `sweep.json`.
    #[error("{}: {message}", path.display())]
    Manifest {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The shard or run count is out of range (bad command line: exit code 2).
    #[error("{0}")]
    Options(String),
    /// Another `smc` holds the output directory's lock (a concurrent sweep or merge into the
    /// same `--out`).
    #[error(transparent)]
    InUse(#[from] crate::output::OutputError),
    /// A manifest written before sweeps recorded their effective scenario: what it ran (its
    /// horizon after `--t-final`, …) is unknown, so it is neither resumed nor merged.
    #[error("{}: written by an older smc that did not record the effective scenario (horizon t_final and other overrides), so it cannot be checked against this sweep; rerun the sweep into a new --out", path.display())]
    Legacy {
        /// The `sweep.json`.
        path: PathBuf,
    },
    /// The effective scenarios differ (same horizon, other fields).
    #[error("{}: the effective scenario (every override applied) differs from the sweep's in: {sections}; only runs of one scenario can be resumed or merged", dir.display())]
    ScenarioDiffers {
        /// The directory.
        dir: PathBuf,
        /// The differing fields of the scenario, comma-separated.
        sections: String,
    },
    /// `--resume` with fewer runs than the sweep has (a larger `--runs` extends it).
    #[error("{}: holds a sweep of {recorded} runs; --resume may extend it (--runs >= {recorded}) but not shrink it (--runs {requested}); choose another --out for a smaller sweep", dir.display())]
    FewerRuns {
        /// The directory.
        dir: PathBuf,
        /// Runs of the existing manifest.
        recorded: u64,
        /// The `--runs` given.
        requested: u64,
    },
    /// The last line of a journal lacks its newline: a write was interrupted.
    #[error("{}:{line}: torn last line (no newline: a write was interrupted); run `smc sweep ... --resume` on that directory to drop it, or delete the line", path.display())]
    Torn {
        /// The file.
        path: PathBuf,
        /// Its 1-based line number.
        line: usize,
    },
    /// A complete line of a journal or `runs.csv` that is not a row of this sweep.
    #[error("{}:{line}: not a complete row of this sweep (garbled by an interrupted write?); delete that line (the run is then recomputed by --resume)", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// Its 1-based line number.
        line: usize,
    },
    /// Figure rendering failed.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
}

impl SweepError {
    /// True for errors of the command line itself (exit code 2): a bad `--runs`/`--shard`.
    pub fn is_usage(&self) -> bool {
        matches!(self, Self::Options(_) | Self::FewerRuns { .. })
    }
}

/// Most runs a sweep may have. Every row is held in memory when `runs.csv` is sorted and
/// summarised (about half a kilobyte each: 5 GB at this bound), and at a millisecond or more
/// per simulated run a sweep this large is already hours of CPU time; a larger count is a typo.
pub const MAX_RUNS: u64 = 10_000_000;

/// Number of indices `i < runs` with `i ≡ k (mod n)` (n ≥ 1).
pub fn shard_len(runs: u64, k: u64, n: u64) -> u64 {
    if k >= runs {
        0
    } else {
        (runs - k - 1) / n + 1
    }
}

fn io_err(path: &Path) -> impl Fn(io::Error) -> SweepError + '_ {
    move |source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Parses `K/N` (0 ≤ K < N).
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("expected K/N (e.g. 0/4), got `{s}`"))?;
    let k: u64 = k
        .trim()
        .parse()
        .map_err(|_| format!("shard index K in `{s}` is not a non-negative integer"))?;
    let n: u64 = n
        .trim()
        .parse()
        .map_err(|_| format!("shard count N in `{s}` is not a positive integer"))?;
    if n == 0 || k >= n {
        return Err(format!("need 0 <= K < N, got K = {k}, N = {n}"));
    }
    Ok((k, n))
}

/// Options of [`run_sweep`].
#[derive(Clone, Debug, PartialEq)]
pub struct SweepOptions {
    /// Number of runs N (indices 0..N).
    pub runs: u64,
    /// Master seed S.
    pub seed: u64,
    /// Only the indices ≡ K (mod N) of shard `(K, N)`.
    pub shard: Option<(u64, u64)>,
    /// Continue a sweep already in the output directory, skipping its finished runs.
    pub resume: bool,
    /// No progress bar.
    pub quiet: bool,
    /// Write the figures.
    pub figures: bool,
}

/// `sweep.json`: what identifies a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Scenario name.
    pub scenario: String,
    /// FNV-1a 64 of the scenario text, hex.
    pub scenario_hash: String,
    /// Master seed.
    pub seed: u64,
    /// Runs requested.
    pub runs: u64,
    /// `K/N` or null.
    pub shard: Option<String>,
    /// [`smc_scenario::sweep::Identity::hash`] of the effective scenario (null in manifests
    /// of older versions, which are refused).
    #[serde(default)]
    pub effective_hash: Option<String>,
    /// The effective horizon `simulation.t_final` (s), after `--t-final`.
    #[serde(default)]
    pub t_final: Option<f64>,
    /// Hash of each field of the effective scenario, to name what differs.
    #[serde(default)]
    pub sections: BTreeMap<String, String>,
    /// The `runs.csv` header.
    pub header: String,
    /// ‖z‖ threshold of success.
    pub success_norm: f64,
}

pub use smc_scenario::sweep::identity::fnv1a;

/// The sweep spec of a scenario (its `[sweep]` table or the default: nothing random).
pub fn spec_of(sc: &Scenario) -> SweepSpec {
    sc.sweep.clone().unwrap_or_default()
}

/// What [`run_sweep`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepReport {
    /// The output directory.
    pub dir: PathBuf,
    /// Runs simulated now.
    pub ran: u64,
    /// Runs found finished and skipped.
    pub skipped: u64,
    /// The summary written.
    pub summary: Summary,
    /// Repairs made on the way (a torn journal line dropped), one sentence each.
    pub notes: Vec<String>,
}

const JOURNAL: &str = "runs.partial.csv";

/// What [`read_rows`] does with a torn last line (no newline).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum TornLine {
    /// Truncate the file to its last complete line (resume).
    Repair,
    /// Fail with [`SweepError::Torn`] (merge, and `runs.csv`, which is written atomically).
    Refuse,
}

/// Reads the rows of a CSV file with layout `cols` (missing file: none). A torn last line is
/// repaired (the file truncated after its last newline; its line number returned) or refused
/// as `torn` says; every complete line after the header must be a row that prints back to
/// itself, otherwise [`SweepError::Corrupt`] names it.
fn read_rows(
    path: &Path,
    cols: &Columns,
    torn: TornLine,
) -> Result<(Vec<RunRow>, Option<usize>), SweepError> {
    let bytes = match fs::read(path) {
        Ok(b) => b,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok((Vec::new(), None)),
        Err(e) => return Err(io_err(path)(e)),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    let mut dropped = None;
    if complete < bytes.len() {
        let line = bytes[..complete].iter().filter(|&&b| b == b'\n').count() + 1;
        if torn == TornLine::Refuse {
            return Err(SweepError::Torn {
                path: path.to_path_buf(),
                line,
            });
        }
        OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|f| f.set_len(complete as u64))
            .map_err(io_err(path))?;
        dropped = Some(line);
    }
    let text = String::from_utf8_lossy(&bytes[..complete]);
    let mut rows = Vec::new();
    for (k, line) in text.split_terminator('\n').enumerate() {
        if k == 0 {
            if line != cols.header() {
                return Err(SweepError::Mismatch {
                    dir: path.to_path_buf(),
                    what: "runs.csv header",
                    expected: cols.header(),
                    found: line.to_string(),
                });
            }
            continue;
        }
        match RunRow::parse(line, cols) {
            Some(r) if r.to_line() == line => rows.push(r),
            _ => {
                return Err(SweepError::Corrupt {
                    path: path.to_path_buf(),
                    line: k + 1,
                })
            }
        }
    }
    Ok((rows, dropped))
}

fn write_atomic(path: &Path, text: &str) -> Result<(), SweepError> {
    let tmp = path.with_extension("tmp");
    fs::write(&tmp, text).map_err(io_err(&tmp))?;
    fs::rename(&tmp, path).map_err(io_err(path))
}

fn read_manifest(dir: &Path) -> Result<Option<Manifest>, SweepError> {
    let p = dir.join("sweep.json");
    match fs::read_to_string(&p) {
        Ok(t) => serde_json::from_str(&t)
            .map(Some)
            .map_err(|e| SweepError::Manifest {
                path: p,
                message: e.to_string(),
            }),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(io_err(&p)(e)),
    }
}

fn check_same(
    dir: &Path,
    what: &'static str,
    expected: impl ToString,
    found: impl ToString,
) -> Result<(), SweepError> {
    let (e, f) = (expected.to_string(), found.to_string());
    if e == f {
        Ok(())
    } else {
        Err(SweepError::Mismatch {
            dir: dir.to_path_buf(),
            what,
            expected: e,
            found: f,
        })
    }
}

/// Checks that the manifest `found` (in `dir`) is of the same effective scenario as `want`:
/// the horizon first (named in clear), then the rest of the scenario (the differing fields
/// named), then the seed and the header. Old manifests without an identity are refused.
fn check_identity(dir: &Path, want: &Manifest, found: &Manifest) -> Result<(), SweepError> {
    let (Some(w), Some(f), Some(wt), Some(ft)) = (
        &want.effective_hash,
        &found.effective_hash,
        want.t_final,
        found.t_final,
    ) else {
        return Err(SweepError::Legacy {
            path: dir.join("sweep.json"),
        });
    };
    if wt.to_bits() != ft.to_bits() {
        return Err(SweepError::Mismatch {
            dir: dir.to_path_buf(),
            what: "horizon t_final (s, after --t-final)",
            expected: format!("{wt}"),
            found: format!("{ft}"),
        });
    }
    if w != f {
        let d = differing_sections(&want.sections, &found.sections);
        return Err(SweepError::ScenarioDiffers {
            dir: dir.to_path_buf(),
            sections: if d.is_empty() {
                "(unknown fields)".to_string()
            } else {
                d.join(", ")
            },
        });
    }
    check_same(dir, "seed", want.seed, found.seed)?;
    check_same(dir, "runs.csv header", &want.header, &found.header)
}

/// Sorts rows by index, keeps the first of duplicates, writes `runs.csv`, `summary.json` and
/// (optionally) the figures; returns the summary.
fn finish(
    dir: &Path,
    man: &Manifest,
    cols: &Columns,
    mut rows: Vec<RunRow>,
    figures: bool,
) -> Result<Summary, SweepError> {
    // Only runs of this sweep count: `runs_recorded` never exceeds `runs_requested`.
    rows.retain(|r| r.index < man.runs);
    rows.sort_by_key(|r| r.index);
    rows.dedup_by_key(|r| r.index);
    let mut text = cols.header();
    text.push('\n');
    for r in &rows {
        text.push_str(&r.to_line());
        text.push('\n');
    }
    write_atomic(&dir.join("runs.csv"), &text)?;
    let s = summarize(
        &man.scenario,
        man.seed,
        man.runs,
        man.success_norm,
        cols,
        &rows,
    );
    let json = serde_json::to_string_pretty(&s).map_err(|e| SweepError::Manifest {
        path: dir.join("summary.json"),
        message: e.to_string(),
    })?;
    write_atomic(&dir.join("summary.json"), &(json + "\n"))?;
    if figures {
        figures::write_figures(dir, &man.scenario, cols, &rows)?;
    }
    Ok(s)
}

/// Runs (or resumes) a sweep of `sc` into `out`.
///
/// Refused before any run (as [`SweepError::Options`]): `runs` of 0 or above [`MAX_RUNS`], a
/// shard with `K >= N`. With `resume`, the directory must hold the same sweep (see the module
/// docs) with at most `runs` runs: a larger `runs` extends it.
pub fn run_sweep(sc: &Scenario, o: &SweepOptions, out: &Path) -> Result<SweepReport, SweepError> {
    run_sweep_with(sc, o, out, Engine::Scalar)
}

/// [`run_sweep`] with a choice of engine. [`Engine::Lanes`] runs batches of
/// [`smc_scenario::sweep::lanes::BATCH`] indices through the lane engine (rows identical to the
/// scalar engine's, so the files are the same bytes); a scenario it does not cover is refused
/// before any file is written ([`SweepError::Options`], naming the key).
pub fn run_sweep_with(
    sc: &Scenario,
    o: &SweepOptions,
    out: &Path,
    engine: Engine,
) -> Result<SweepReport, SweepError> {
    if engine == Engine::Lanes {
        if let Some(why) = lanes::ineligible(sc, &spec_of(sc)) {
            return Err(SweepError::Options(format!(
                "--engine lanes: this scenario is not covered by the lane engine: {why}; run it with --engine scalar"
            )));
        }
    }
    if o.runs == 0 {
        return Err(SweepError::Options("--runs must be >= 1".into()));
    }
    if o.runs > MAX_RUNS {
        return Err(SweepError::Options(format!(
            "--runs {} is more than the {MAX_RUNS} runs a sweep may have (every row is held in memory to write runs.csv); split the study into several sweeps",
            o.runs
        )));
    }
    if let Some((k, n)) = o.shard {
        if n == 0 || k >= n {
            return Err(SweepError::Options(format!(
                "--shard needs 0 <= K < N, got {k}/{n}"
            )));
        }
    }
    // One writer per directory: a second sweep into the same --out would append its rows to
    // this one's journal.
    let _lock = crate::output::lock_in_place(out)?;
    let spec = spec_of(sc);
    let cols = Columns::new(sc, &spec);
    let id = identity(sc);
    let man = Manifest {
        scenario: sc.name.clone(),
        scenario_hash: fnv1a(&sc.source.text),
        seed: o.seed,
        runs: o.runs,
        shard: o.shard.map(|(k, n)| format!("{k}/{n}")),
        effective_hash: Some(id.hash),
        t_final: Some(id.t_final),
        sections: id.sections,
        header: cols.header(),
        success_norm: spec.success_norm,
    };
    let existing = if out.exists() {
        read_manifest(out)?
    } else {
        None
    };
    let jpath = out.join(JOURNAL);
    let mut done: Vec<RunRow> = Vec::new();
    let mut notes = Vec::new();
    match existing {
        Some(old) => {
            if !o.resume {
                return Err(SweepError::Exists {
                    dir: out.to_path_buf(),
                });
            }
            check_identity(out, &man, &old)?;
            check_same(
                out,
                "shard",
                man.shard.as_deref().unwrap_or("none"),
                old.shard.as_deref().unwrap_or("none"),
            )?;
            if o.runs < old.runs {
                return Err(SweepError::FewerRuns {
                    dir: out.to_path_buf(),
                    recorded: old.runs,
                    requested: o.runs,
                });
            }
            done.extend(read_rows(&out.join("runs.csv"), &cols, TornLine::Refuse)?.0);
            let (rows, dropped) = read_rows(&jpath, &cols, TornLine::Repair)?;
            if let Some(line) = dropped {
                notes.push(format!(
                    "{}:{line}: dropped a torn last line (an interrupted write); that run is recomputed",
                    jpath.display()
                ));
            }
            done.extend(rows);
        }
        None => {
            if out.exists() {
                let empty = fs::read_dir(out).map_err(io_err(out))?.next().is_none();
                if !empty {
                    return Err(SweepError::NotASweep {
                        dir: out.to_path_buf(),
                    });
                }
            }
            fs::create_dir_all(out).map_err(io_err(out))?;
        }
    }
    let man_text = serde_json::to_string_pretty(&man).map_err(|e| SweepError::Manifest {
        path: out.join("sweep.json"),
        message: e.to_string(),
    })?;
    write_atomic(&out.join("sweep.json"), &(man_text + "\n"))?;
    fs::write(out.join("scenario.toml"), &sc.source.text).map_err(io_err(out))?;

    // The shard's indices k, k + n, … < runs, iterated arithmetically: only the finished ones
    // are held in memory.
    let (k, n) = o.shard.unwrap_or((0, 1));
    let finished: BTreeSet<u64> = done.iter().map(|r| r.index).collect();
    let total = shard_len(o.runs, k, n);
    let skipped = finished
        .iter()
        .filter(|&&i| i < o.runs && i % n == k)
        .count() as u64;

    // The journal: header once, then one whole line (row and newline) per finished run.
    let fresh = !fs::metadata(&jpath).is_ok_and(|m| m.len() > 0);
    let mut jfile = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jpath)
        .map_err(io_err(&jpath))?;
    if fresh {
        jfile
            .write_all(format!("{}\n", cols.header()).as_bytes())
            .map_err(io_err(&jpath))?;
    }
    let journal = Mutex::new((jfile, None::<io::Error>));

    let bar = if o.quiet {
        ProgressBar::hidden()
    } else {
        let b = ProgressBar::with_draw_target(Some(total - skipped), ProgressDrawTarget::stderr());
        if let Ok(st) = ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} runs, {msg} ({elapsed}, ETA {eta})",
        ) {
            b.set_style(st.progress_chars("=> "));
        }
        b.set_prefix(sc.name.clone());
        b.set_message("0 failed");
        b
    };
    let failed = AtomicU64::new(0);
    let record = |row: RunRow| {
        if !row.success {
            let f = failed.fetch_add(1, Ordering::Relaxed) + 1;
            bar.set_message(format!("{f} failed"));
        }
        if let Ok(mut j) = journal.lock() {
            let mut line = row.to_line();
            line.push('\n');
            // One write of the whole line: a kill leaves at most one torn last line.
            if let Err(e) = j.0.write_all(line.as_bytes()) {
                j.1.get_or_insert(e);
            }
        }
        bar.inc(1);
        row
    };
    let new_rows: Vec<RunRow> = match engine {
        Engine::Scalar => (0..total)
            .into_par_iter()
            .map(|j| k + j * n)
            .filter(|i| !finished.contains(i))
            .map(|i| record(guarded_run(sc, &spec, &cols, o.seed, i)))
            .collect(),
        Engine::Lanes => {
            let todo: Vec<u64> = (0..total)
                .map(|j| k + j * n)
                .filter(|i| !finished.contains(i))
                .collect();
            todo.par_chunks(lanes::BATCH)
                .flat_map_iter(|batch| {
                    // eligibility was checked above; a batch the engine refuses anyway runs
                    // through the scalar path (the same rows)
                    let rows =
                        lanes::run_batch(sc, &spec, &cols, o.seed, batch).unwrap_or_else(|_| {
                            batch
                                .iter()
                                .map(|&i| guarded_run(sc, &spec, &cols, o.seed, i))
                                .collect()
                        });
                    rows.into_iter().map(record).collect::<Vec<_>>()
                })
                .collect()
        }
    };
    bar.finish_and_clear();
    let (_, werr) = journal.into_inner().unwrap_or_else(|p| p.into_inner());
    if let Some(e) = werr {
        return Err(io_err(&jpath)(e));
    }
    let ran = new_rows.len() as u64;
    done.extend(new_rows);
    let summary = finish(out, &man, &cols, done, o.figures)?;
    fs::remove_file(&jpath).map_err(io_err(&jpath))?;
    Ok(SweepReport {
        dir: out.to_path_buf(),
        ran,
        skipped,
        summary,
        notes,
    })
}

/// Merges sweep directories (shards of one sweep, or partial runs of it) into `out`: checks
/// that they are the same sweep (effective scenario, horizon, seed, runs, header), unions their rows
/// (`runs.csv` and any unfinished journal), rejects conflicting duplicates, refuses torn or
/// garbled journal lines (naming file and line) and writes
/// `runs.csv`, `summary.json`, `sweep.json` (shard null) and figures into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path, figures: bool) -> Result<Summary, SweepError> {
    let Some(first) = dirs.first() else {
        return Err(SweepError::Options(
            "merge needs at least one directory".into(),
        ));
    };
    let load = |d: &Path| -> Result<Manifest, SweepError> {
        read_manifest(d)?.ok_or_else(|| SweepError::NotASweep {
            dir: d.to_path_buf(),
        })
    };
    let _lock = crate::output::lock_in_place(out)?;
    let m0 = load(first)?;
    let cols = columns_from_header(&m0.header).ok_or_else(|| SweepError::Manifest {
        path: first.join("sweep.json"),
        message: format!("unreadable header `{}`", m0.header),
    })?;
    let mut by_index: BTreeMap<u64, (RunRow, PathBuf)> = BTreeMap::new();
    let mut scenario_text = None;
    for d in dirs {
        let m = load(d)?;
        check_identity(d, &m0, &m)?;
        check_same(d, "runs", m0.runs, m.runs)?;
        if scenario_text.is_none() {
            scenario_text = fs::read_to_string(d.join("scenario.toml")).ok();
        }
        let mut rows = read_rows(&d.join("runs.csv"), &cols, TornLine::Refuse)?.0;
        rows.extend(read_rows(&d.join(JOURNAL), &cols, TornLine::Refuse)?.0);
        for r in rows {
            match by_index.get(&r.index) {
                Some((old, from)) if old.to_line() != r.to_line() => {
                    return Err(SweepError::Conflict {
                        index: r.index,
                        a: from.clone(),
                        b: d.clone(),
                    })
                }
                Some(_) => {}
                None => {
                    by_index.insert(r.index, (r, d.clone()));
                }
            }
        }
    }
    if out.exists() && fs::read_dir(out).map_err(io_err(out))?.next().is_some() {
        return Err(SweepError::NotASweep {
            dir: out.to_path_buf(),
        });
    }
    fs::create_dir_all(out).map_err(io_err(out))?;
    let man = Manifest { shard: None, ..m0 };
    let man_text = serde_json::to_string_pretty(&man).map_err(|e| SweepError::Manifest {
        path: out.join("sweep.json"),
        message: e.to_string(),
    })?;
    write_atomic(&out.join("sweep.json"), &(man_text + "\n"))?;
    if let Some(t) = scenario_text {
        fs::write(out.join("scenario.toml"), t).map_err(io_err(out))?;
    }
    let rows = by_index.into_values().map(|(r, _)| r).collect();
    finish(out, &man, &cols, rows, figures)
}

/// The column layout from a `runs.csv` header.
pub fn columns_from_header(header: &str) -> Option<Columns> {
    let f: Vec<&str> = header.split(',').collect();
    let s = f.iter().position(|x| *x == "success")?;
    if f.len() < 4 || f[0] != "index" || f[1] != "seed" || f.last() != Some(&"reason") {
        return None;
    }
    Some(Columns {
        drawn: f[2..s].iter().map(|x| (*x).to_string()).collect(),
        metrics: f[s + 1..f.len() - 1]
            .iter()
            .map(|x| (*x).to_string())
            .collect(),
    })
}
