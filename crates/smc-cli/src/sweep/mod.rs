//! Monte Carlo sweeps over what a scenario's `[sweep]` table marks as random: the initial
//! state (a box), the uncertainty amplitude, the disturbance frequency, measurement noise, the
//! sample period and a parameter mismatch between the nominal model the controller is designed
//! on and the truth plant.
//!
//! * Run `i` uses its own generator seeded by [`draw::run_seed`]`(S, i)`: results depend on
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
//! Files of `DIR`: `sweep.json` (manifest: scenario, hash of its text, seed, runs, shard,
//! header), `runs.csv`, `summary.json`, `histograms.{svg,png}`, `scatter.{svg,png}`,
//! `scenario.toml` (a copy).

pub mod cli;
pub mod figures;

use std::collections::BTreeMap;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use smc_scenario::Scenario;

use smc_scenario::spec::SweepSpec;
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
    /// The shard or run count is out of range.
    #[error("{0}")]
    Options(String),
    /// Figure rendering failed.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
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
    /// The `runs.csv` header.
    pub header: String,
    /// ‖z‖ threshold of success.
    pub success_norm: f64,
}

/// FNV-1a 64-bit hash of a text, as 16 hex digits.
pub fn fnv1a(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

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
}

const JOURNAL: &str = "runs.partial.csv";

/// Reads the rows of a CSV file with layout `cols` (missing file: none). Lines that do not
/// parse (a torn last line after a kill) are skipped.
fn read_rows(path: &Path, cols: &Columns) -> Result<Vec<RunRow>, SweepError> {
    let f = match File::open(path) {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(io_err(path)(e)),
    };
    let mut rows = Vec::new();
    for (k, line) in BufReader::new(f).lines().enumerate() {
        let line = line.map_err(io_err(path))?;
        if k == 0 {
            if line != cols.header() {
                return Err(SweepError::Mismatch {
                    dir: path.to_path_buf(),
                    what: "runs.csv header",
                    expected: cols.header(),
                    found: line,
                });
            }
            continue;
        }
        if let Some(r) = RunRow::parse(&line, cols) {
            rows.push(r);
        }
    }
    Ok(rows)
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

/// Sorts rows by index, keeps the first of duplicates, writes `runs.csv`, `summary.json` and
/// (optionally) the figures; returns the summary.
fn finish(
    dir: &Path,
    man: &Manifest,
    cols: &Columns,
    mut rows: Vec<RunRow>,
    figures: bool,
) -> Result<Summary, SweepError> {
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
pub fn run_sweep(sc: &Scenario, o: &SweepOptions, out: &Path) -> Result<SweepReport, SweepError> {
    if o.runs == 0 {
        return Err(SweepError::Options("--runs must be >= 1".into()));
    }
    if let Some((k, n)) = o.shard {
        if n == 0 || k >= n {
            return Err(SweepError::Options(format!(
                "--shard needs 0 <= K < N, got {k}/{n}"
            )));
        }
    }
    let spec = spec_of(sc);
    let cols = Columns::new(sc, &spec);
    let man = Manifest {
        scenario: sc.name.clone(),
        scenario_hash: fnv1a(&sc.source.text),
        seed: o.seed,
        runs: o.runs,
        shard: o.shard.map(|(k, n)| format!("{k}/{n}")),
        header: cols.header(),
        success_norm: spec.success_norm,
    };
    let existing = if out.exists() {
        read_manifest(out)?
    } else {
        None
    };
    let mut done: Vec<RunRow> = Vec::new();
    match existing {
        Some(old) => {
            if !o.resume {
                return Err(SweepError::Exists {
                    dir: out.to_path_buf(),
                });
            }
            check_same(
                out,
                "scenario text (hash)",
                &man.scenario_hash,
                &old.scenario_hash,
            )?;
            check_same(out, "seed", man.seed, old.seed)?;
            check_same(
                out,
                "shard",
                man.shard.as_deref().unwrap_or("none"),
                old.shard.as_deref().unwrap_or("none"),
            )?;
            check_same(out, "runs.csv header", &man.header, &old.header)?;
            done.extend(read_rows(&out.join("runs.csv"), &cols)?);
            done.extend(read_rows(&out.join(JOURNAL), &cols)?);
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

    let finished: std::collections::BTreeSet<u64> = done.iter().map(|r| r.index).collect();
    let todo: Vec<u64> = (0..o.runs)
        .filter(|i| o.shard.is_none_or(|(k, n)| i % n == k))
        .filter(|i| !finished.contains(i))
        .collect();
    let skipped = (0..o.runs)
        .filter(|i| o.shard.is_none_or(|(k, n)| i % n == k))
        .count() as u64
        - todo.len() as u64;

    // The journal: header once, then one flushed line per finished run.
    let jpath = out.join(JOURNAL);
    let fresh = !jpath.exists();
    let mut jfile = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&jpath)
        .map_err(io_err(&jpath))?;
    if fresh {
        writeln!(jfile, "{}", cols.header()).map_err(io_err(&jpath))?;
        jfile.flush().map_err(io_err(&jpath))?;
    }
    let journal = Mutex::new((jfile, None::<io::Error>));

    let bar = if o.quiet {
        ProgressBar::hidden()
    } else {
        let b =
            ProgressBar::with_draw_target(Some(todo.len() as u64), ProgressDrawTarget::stderr());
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
    let new_rows: Vec<RunRow> = todo
        .par_iter()
        .map(|&i| {
            let row = guarded_run(sc, &spec, &cols, o.seed, i);
            if !row.success {
                let f = failed.fetch_add(1, Ordering::Relaxed) + 1;
                bar.set_message(format!("{f} failed"));
            }
            if let Ok(mut j) = journal.lock() {
                let line = row.to_line();
                let r = writeln!(j.0, "{line}").and_then(|()| j.0.flush());
                if let Err(e) = r {
                    j.1.get_or_insert(e);
                }
            }
            bar.inc(1);
            row
        })
        .collect();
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
    })
}

/// Merges sweep directories (shards of one sweep, or partial runs of it) into `out`: checks
/// that they are the same sweep (scenario text, seed, runs, header), unions their rows
/// (`runs.csv` and any unfinished journal), rejects conflicting duplicates and writes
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
    let m0 = load(first)?;
    let cols = columns_from_header(&m0.header).ok_or_else(|| SweepError::Manifest {
        path: first.join("sweep.json"),
        message: format!("unreadable header `{}`", m0.header),
    })?;
    let mut by_index: BTreeMap<u64, (RunRow, PathBuf)> = BTreeMap::new();
    let mut scenario_text = None;
    for d in dirs {
        let m = load(d)?;
        check_same(
            d,
            "scenario text (hash)",
            &m0.scenario_hash,
            &m.scenario_hash,
        )?;
        check_same(d, "seed", m0.seed, m.seed)?;
        check_same(d, "runs", m0.runs, m.runs)?;
        check_same(d, "runs.csv header", &m0.header, &m.header)?;
        if scenario_text.is_none() {
            scenario_text = fs::read_to_string(d.join("scenario.toml")).ok();
        }
        let mut rows = read_rows(&d.join("runs.csv"), &cols)?;
        rows.extend(read_rows(&d.join(JOURNAL), &cols)?);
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
