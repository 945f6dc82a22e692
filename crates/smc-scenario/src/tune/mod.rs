//! Gain design by optimisation over Monte Carlo draws, with the theorems as hard constraints
//! (`smc tune`, docs/tuning.md).
//!
//! * **Decision variables** ([`spec::Variable`]): the law's scalar gains (`[tune.controller]`,
//!   e.g. k1, k2, k3, δ, κ̂(0) of eq. 26–28) and optionally surface parameters of eq. (9)
//!   (`[tune.surface]`: α and entries of Υ, Λ, Γ), each with bounds `[lo, hi]`.
//! * **Constraints** ([`candidate::certify`]): every candidate is written into the scenario
//!   text, re-read by [`crate::parse`] (the law's range rules, Assumptions 1–2) and certified
//!   by [`crate::design::design_report`] (Assumptions 1–3, QB*, Theorem 1's χ, η, θ > 0 with the
//!   finite-time bound (24), the law's gain conditions: Theorem 2 for `paper-asta`,
//!   Moreno–Osorio for `sta`), then, after simulation, `tune.u_limit` on max |u|. A candidate
//!   that fails any of them is recorded as infeasible with its reason, is given the cost +∞
//!   by the optimiser and is never returned.
//! * **Cost** ([`cost`]): a weighted sum of statistics of run metrics over `tune.draws` draws
//!   of the `[sweep]` table with master seed `tune.draw_seed`: the same draws for every
//!   candidate (common random numbers).
//! * **Optimiser**: argmin's particle swarm, its generator seeded from `tune.seed`; the first
//!   particle is the starting gains (candidate 0). Candidates are evaluated one after another,
//!   the draws of one candidate in parallel on a rayon pool of the caller's size and reduced in
//!   index order: the history is identical for any thread count.
//! * **Budget and resume**: at most `tune.max_evaluations` candidates and (optionally)
//!   `tune.max_wall_seconds` of wall time. Every evaluated candidate is handed to a callback
//!   (the CLI appends it to `history.csv`, the journal); a run given the records of an
//!   interrupted one ([`TuneOptions::replay`]) replays them without simulating (the optimiser
//!   is deterministic, so it proposes the same candidates) and continues where it stopped.

pub mod candidate;
pub mod cost;
pub mod spec;

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use argmin::core::{CostFunction, PopulationState, Problem, Solver, State};
use argmin::solver::particleswarm::{Particle, ParticleSwarm};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::spec::{csv_num, Scenario, ScenarioError};
use crate::sweep::draw::splitmix64;

pub use candidate::{candidate_text, certify, Certificate};
pub use cost::{evaluate, Evaluation};
pub use spec::TuneSpec;

/// One evaluated candidate (a row of `history.csv`).
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Candidate number (0 = the starting gains).
    pub index: u64,
    /// The decision variables, in [`TuneSpec::variables`] order.
    pub x: Vec<f64>,
    /// Every constraint certified and checked.
    pub feasible: bool,
    /// Its cost (None when infeasible).
    pub cost: Option<f64>,
    /// Successful draws (0 when not simulated).
    pub successes: u64,
    /// Draws simulated (0 when rejected before simulation).
    pub runs: u64,
    /// Why it is infeasible, `class: details` (empty when feasible).
    pub reason: String,
}

impl Record {
    /// The `history.csv` header for these variables.
    pub fn header(spec: &TuneSpec) -> String {
        let mut h = vec!["candidate".to_string()];
        h.extend(spec.variables.iter().map(|v| v.key.clone()));
        h.extend(
            ["feasible", "cost", "successes", "runs", "reason"]
                .iter()
                .map(|s| (*s).to_string()),
        );
        h.join(",")
    }
    /// The CSV line (no newline); numbers in shortest round-trip form.
    pub fn to_line(&self) -> String {
        let mut f = vec![self.index.to_string()];
        f.extend(self.x.iter().map(|x| csv_num(*x)));
        f.push(self.feasible.to_string());
        f.push(self.cost.map_or_else(String::new, csv_num));
        f.push(self.successes.to_string());
        f.push(self.runs.to_string());
        let reason = self.reason.replace(['\n', '\r'], " ").replace('"', "\"\"");
        f.push(format!("\"{reason}\""));
        f.join(",")
    }
    /// Parses a line of [`Record::to_line`] with `nvars` variables (None when malformed).
    pub fn parse(line: &str, nvars: usize) -> Option<Record> {
        let mut it = line.splitn(nvars + 6, ',');
        let index = it.next()?.parse().ok()?;
        let mut x = Vec::with_capacity(nvars);
        for _ in 0..nvars {
            x.push(it.next()?.parse().ok()?);
        }
        let feasible = match it.next()? {
            "true" => true,
            "false" => false,
            _ => return None,
        };
        let cost = match it.next()? {
            "" => None,
            c => Some(c.parse().ok()?),
        };
        let successes = it.next()?.parse().ok()?;
        let runs = it.next()?.parse().ok()?;
        let r = it.next()?;
        let reason = r
            .strip_prefix('"')?
            .strip_suffix('"')?
            .replace("\"\"", "\"");
        let rec = Record {
            index,
            x,
            feasible,
            cost,
            successes,
            runs,
            reason,
        };
        (rec.feasible == rec.cost.is_some()).then_some(rec)
    }
}

/// Why a tuning run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stop {
    /// `tune.max_evaluations` candidates evaluated.
    Evaluations,
    /// `tune.max_wall_seconds` elapsed.
    WallTime,
}

/// Errors of a tuning run (bad input is a [`ScenarioError`]).
#[derive(Debug, thiserror::Error)]
pub enum TuneError {
    /// The scenario is bad input (exit code 2).
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A journal record does not match the candidate the optimiser proposes at its index.
    #[error("journal record {index} does not match this tuning run (another scenario, [tune] table or smc version): start a new --out")]
    Journal {
        /// The record.
        index: u64,
    },
    /// The optimiser failed.
    #[error("optimiser: {0}")]
    Optimizer(String),
}

/// How a tuning run is executed (not part of what it computes).
pub struct TuneOptions<'a> {
    /// Threads of the rayon pool the draws run on (0: rayon's default).
    pub threads: usize,
    /// Records of an interrupted run of the same scenario, in index order, replayed without
    /// simulating.
    pub replay: Vec<Record>,
    /// Called with every newly evaluated record (not the replayed ones) and the best cost so far.
    pub on_record: &'a mut dyn FnMut(&Record, Option<f64>),
}

/// The result of a tuning run.
#[derive(Clone, Debug)]
pub struct TuneOutcome {
    /// Every candidate in evaluation order.
    pub history: Vec<Record>,
    /// The position in `history` of the best feasible candidate (lowest cost; the earliest on
    /// ties), None when no candidate was feasible.
    pub best: Option<usize>,
    /// Why it stopped.
    pub stop: Stop,
    /// How many records were replayed from the journal.
    pub replayed: usize,
}

/// A scenario prepared for tuning: its checked `[tune]` table and its text as a TOML table.
#[derive(Clone, Debug)]
pub struct Tuner {
    /// The file (for messages).
    pub file: PathBuf,
    /// The scenario as given.
    pub scenario: Scenario,
    /// Its `[tune]` table.
    pub spec: TuneSpec,
    base: toml::Table,
}

impl Tuner {
    /// From a checked scenario with a `[tune]` table.
    pub fn new(sc: Scenario) -> Result<Self, TuneError> {
        let spec = TuneSpec::from_scenario(&sc)?.ok_or_else(|| {
            sc.source.invalid(
                "tune",
                "no [tune] table: `smc tune` needs the decision variables' bounds and the cost (docs/tuning.md)",
            )
        })?;
        let base: toml::Table = sc
            .source
            .text
            .parse()
            .map_err(|e| crate::locate::syntax_error(&sc.source, &e))?;
        Ok(Self {
            file: sc.source.file.clone(),
            scenario: sc,
            spec,
            base,
        })
    }

    /// The scenario text of candidate `x`.
    pub fn text(&self, x: &[f64]) -> Result<String, String> {
        candidate_text(&self.base, &self.spec.variables, x)
    }

    /// Writes, parses and certifies candidate `x`.
    pub fn certify(&self, x: &[f64]) -> Result<(Scenario, Certificate, String), String> {
        let text = self.text(x)?;
        let (sc, cert) = certify(&self.file, &text)?;
        Ok((sc, cert, text))
    }

    /// Certifies `x` and evaluates it on draws `0..n` of master seed `seed` (the tuning draws
    /// or the held-out ones). `Err(reason)` when infeasible (u_limit included).
    pub fn assess(
        &self,
        x: &[f64],
        seed: u64,
        n: u64,
        pool: &rayon::ThreadPool,
    ) -> Result<(Scenario, Certificate, Evaluation), (String, Option<Evaluation>)> {
        let (sc, cert, _) = self.certify(x).map_err(|r| (r, None))?;
        let ev = evaluate(&sc, &self.spec, seed, n, pool);
        if let Some(limit) = self.spec.u_limit {
            if ev.max_abs_u > limit {
                return Err((
                    format!(
                        "u-limit: max |u| = {} > u_limit = {limit} on draw {}",
                        ev.max_abs_u, ev.max_abs_u_draw
                    ),
                    Some(ev),
                ));
            }
        }
        Ok((sc, cert, ev))
    }

    /// Runs the optimiser (see the module documentation).
    pub fn run(&self, opts: TuneOptions<'_>) -> Result<TuneOutcome, TuneError> {
        let pool = pool(opts.threads)?;
        let spec = &self.spec;
        let inner = RefCell::new(Inner {
            tuner: self,
            pool: &pool,
            history: Vec::new(),
            replay: opts.replay,
            seen: HashMap::new(),
            on_record: opts.on_record,
            started: Instant::now(),
            stop: None,
            best: None,
            replayed: 0,
        });
        let lo: Vec<f64> = spec.variables.iter().map(|v| v.lo).collect();
        let hi: Vec<f64> = spec.variables.iter().map(|v| v.hi).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(spec.seed));
        // Particle 0 is the starting gains (clamped into the bounds); the others and all
        // velocities are drawn like argmin's own initialisation, from our seeded generator.
        let mut positions = vec![spec
            .variables
            .iter()
            .map(|v| v.start.clamp(v.lo, v.hi))
            .collect::<Vec<f64>>()];
        for _ in 1..spec.particles {
            positions.push(
                lo.iter()
                    .zip(&hi)
                    .map(|(&l, &h)| l + (h - l) * rng.random::<f64>())
                    .collect(),
            );
        }
        let velocities: Vec<Vec<f64>> = (0..spec.particles)
            .map(|_| {
                lo.iter()
                    .zip(&hi)
                    .map(|(&l, &h)| (h - l) * (2.0 * rng.random::<f64>() - 1.0))
                    .collect()
            })
            .collect();
        let mut problem = Problem::new(Objective { inner: &inner });
        let result = (|| -> Result<(), argmin::core::Error> {
            let mut particles = Vec::with_capacity(spec.particles);
            for (p, v) in positions.into_iter().zip(velocities) {
                let c = problem.cost(&p)?;
                particles.push(Particle::new(p, c, v));
            }
            let mut solver = ParticleSwarm::new((lo.clone(), hi.clone()), spec.particles)
                .with_rng_generator(ChaCha8Rng::seed_from_u64(splitmix64(spec.seed ^ 1)));
            let state = PopulationState::new().population(particles);
            let (mut state, _) = solver.init(&mut problem, state)?;
            loop {
                let (s, _) = solver.next_iter(&mut problem, state)?;
                state = s;
            }
        })();
        let inner = inner.into_inner();
        match (result, inner.stop) {
            (_, Some(Halt::Budget(stop))) => Ok(TuneOutcome {
                best: inner.best,
                history: inner.history,
                stop,
                replayed: inner.replayed,
            }),
            (_, Some(Halt::Journal(index))) => Err(TuneError::Journal { index }),
            (Err(e), None) => Err(TuneError::Optimizer(e.to_string())),
            (Ok(()), None) => Err(TuneError::Optimizer("stopped without a reason".into())),
        }
    }
}

/// A rayon pool of `threads` threads (0: rayon's default).
pub fn pool(threads: usize) -> Result<rayon::ThreadPool, TuneError> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| TuneError::Optimizer(format!("thread pool: {e}")))
}

enum Halt {
    Budget(Stop),
    Journal(u64),
}

struct Inner<'a, 'b> {
    tuner: &'a Tuner,
    pool: &'a rayon::ThreadPool,
    history: Vec<Record>,
    replay: Vec<Record>,
    /// Bit patterns of already evaluated candidates → their position in `history` (a swarm
    /// clamped at a bound proposes the same point again).
    seen: HashMap<Vec<u64>, usize>,
    on_record: &'b mut dyn FnMut(&Record, Option<f64>),
    started: Instant,
    stop: Option<Halt>,
    best: Option<usize>,
    replayed: usize,
}

#[derive(Debug, thiserror::Error)]
#[error("tuning stopped")]
struct Halted;

impl Inner<'_, '_> {
    fn push(&mut self, rec: Record, replayed: bool) -> f64 {
        let pos = self.history.len();
        if let Some(c) = rec.cost {
            let better = self
                .best
                .and_then(|b| self.history[b].cost)
                .is_none_or(|b| c < b);
            if better {
                self.best = Some(pos);
            }
        }
        self.seen
            .insert(rec.x.iter().map(|x| x.to_bits()).collect(), pos);
        let cost = rec.cost.unwrap_or(f64::INFINITY);
        if !replayed {
            let best = self
                .best
                .and_then(|b| self.history.get(b).and_then(|r| r.cost));
            let best = if self.best == Some(pos) {
                rec.cost
            } else {
                best
            };
            (self.on_record)(&rec, best);
        } else {
            self.replayed += 1;
        }
        self.history.push(rec);
        cost
    }

    fn evaluate(&mut self, x: &[f64]) -> Result<f64, Halted> {
        let index = self.history.len() as u64;
        let spec = &self.tuner.spec;
        if index >= spec.max_evaluations {
            self.stop = Some(Halt::Budget(Stop::Evaluations));
            return Err(Halted);
        }
        if let Some(r) = self.replay.get(index as usize) {
            let same = r.index == index
                && r.x.len() == x.len()
                && r.x.iter().zip(x).all(|(a, b)| a.to_bits() == b.to_bits());
            if !same {
                self.stop = Some(Halt::Journal(index));
                return Err(Halted);
            }
            let r = r.clone();
            return Ok(self.push(r, true));
        }
        if let Some(w) = spec.max_wall_seconds {
            if self.started.elapsed().as_secs_f64() > w {
                self.stop = Some(Halt::Budget(Stop::WallTime));
                return Err(Halted);
            }
        }
        let key: Vec<u64> = x.iter().map(|v| v.to_bits()).collect();
        let rec = if let Some(&j) = self.seen.get(&key) {
            let prev = &self.history[j];
            Record {
                index,
                x: x.to_vec(),
                ..prev.clone()
            }
        } else {
            match self.tuner.assess(x, spec.draw_seed, spec.draws, self.pool) {
                Ok((_, _, ev)) => Record {
                    index,
                    x: x.to_vec(),
                    feasible: true,
                    cost: Some(ev.cost),
                    successes: ev.successes,
                    runs: ev.runs,
                    reason: String::new(),
                },
                Err((reason, ev)) => Record {
                    index,
                    x: x.to_vec(),
                    feasible: false,
                    cost: None,
                    successes: ev.as_ref().map_or(0, |e| e.successes),
                    runs: ev.as_ref().map_or(0, |e| e.runs),
                    reason,
                },
            }
        };
        Ok(self.push(rec, false))
    }
}

struct Objective<'r, 'a, 'b> {
    inner: &'r RefCell<Inner<'a, 'b>>,
}

impl CostFunction for Objective<'_, '_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        Ok(self.inner.borrow_mut().evaluate(x)?)
    }
}

/// Loads a scenario file and prepares it for tuning.
pub fn load(path: &Path) -> Result<Tuner, TuneError> {
    Tuner::new(crate::load(path)?)
}
