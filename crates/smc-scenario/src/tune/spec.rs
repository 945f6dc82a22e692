//! The `[tune]` table of a scenario file, checked into a [`TuneSpec`].
//!
//! ```toml
//! [tune]
//! seed = 1                 # optimiser seed (particle swarm)
//! draws = 50               # [sweep] draws per candidate (common random numbers)
//! draw_seed = 2026         # master seed of those draws
//! holdout_draws = 200      # fresh draws of the final comparison
//! holdout_seed = 9001      # their master seed (must differ from draw_seed)
//! max_evaluations = 200    # candidate budget (the starting gains are candidate 0)
//! max_wall_seconds = 600   # optional wall-time budget of this process
//! particles = 10           # swarm size
//! u_limit = 60.0           # optional actuator limit: max |u| > u_limit on any draw = infeasible
//!
//! [tune.controller]        # bounds [lo, hi] of the law's gains (names as in [controller])
//! k1 = [0.5, 10.0]
//!
//! [tune.surface]           # bounds of surface parameters: alpha, and matrix entries "lambda[i][j]"
//! alpha = [0.55, 0.95]
//! "lambda[1][0]" = [0.2, 5.0]
//!
//! [tune.cost]              # cost = Σ weight · statistic(term over completed draws) + w · failure_rate
//! statistic = "mean"       # "mean", "median", "max" or a quantile "p90"
//! itae = 1.0
//! failure_rate = 10.0
//! ```

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::spec::{num, ControllerSpec, Scenario, ScenarioError, SurfaceSpec, SweepSpec};

/// The raw `[tune]` table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTune {
    optimizer: Option<String>,
    seed: Option<u64>,
    draws: Option<u64>,
    draw_seed: Option<u64>,
    holdout_draws: Option<u64>,
    holdout_seed: Option<u64>,
    max_evaluations: Option<u64>,
    max_wall_seconds: Option<f64>,
    particles: Option<u64>,
    u_limit: Option<f64>,
    controller: Option<BTreeMap<String, toml::Value>>,
    surface: Option<BTreeMap<String, toml::Value>>,
    cost: Option<BTreeMap<String, toml::Value>>,
}

/// Which surface matrix of eq. (9).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum SurfaceMatrix {
    /// Υ (Q = [Υ I], eq. 10).
    Upsilon,
    /// Λ (eq. 9).
    Lambda,
    /// Γ (eq. 9).
    Gamma,
}

impl SurfaceMatrix {
    /// The `[surface]` key.
    pub fn key(self) -> &'static str {
        match self {
            Self::Upsilon => "upsilon",
            Self::Lambda => "lambda",
            Self::Gamma => "gamma",
        }
    }
}

/// One decision variable: where its value lives in the scenario file.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// `controller.<key>` (a scalar gain of the law).
    Controller(String),
    /// `surface.alpha` (eq. 9).
    Alpha,
    /// Entry `[i][j]` of a surface matrix (eq. 9–10).
    Matrix(SurfaceMatrix, usize, usize),
}

/// A decision variable with its bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Dotted scenario key, e.g. `controller.k1`, `surface.lambda[1][0]` (the column name of
    /// `history.csv`).
    pub key: String,
    /// Where it is written.
    pub target: Target,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
    /// Its value in the scenario as written (the starting candidate).
    pub start: f64,
}

/// A metric term of the cost (the fixed vocabulary of `[tune.cost]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Term {
    /// ∫ t‖z‖ dt (ITAE).
    Itae,
    /// ∫ ‖z‖ dt (IAE).
    Iae,
    /// ∫ ‖z‖² dt (ISE).
    Ise,
    /// Time after which ‖z‖ < 1e-3 for good (t_final when it never settles).
    ConvergenceTime,
    /// Σ_i total variation of u_i on the output grid (chattering).
    TotalVariationU,
    /// ∫ ‖u‖² dt.
    ControlEnergy,
    /// max_i max_t |u_i|.
    MaxAbsU,
    /// max(0, max|u| − u_limit) (needs `tune.u_limit`).
    UOverLimit,
    /// ‖z(T)‖ at the end of the horizon (the residual of a practically sliding loop).
    FinalNormZ,
}

impl Term {
    /// Every term with its `[tune.cost]` key.
    pub const ALL: [(&'static str, Term); 9] = [
        ("itae", Term::Itae),
        ("iae", Term::Iae),
        ("ise", Term::Ise),
        ("convergence_time", Term::ConvergenceTime),
        ("total_variation_u", Term::TotalVariationU),
        ("control_energy", Term::ControlEnergy),
        ("max_abs_u", Term::MaxAbsU),
        ("u_over_limit", Term::UOverLimit),
        ("final_norm_z", Term::FinalNormZ),
    ];
    /// The `[tune.cost]` key.
    pub fn key(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, t)| *t == self)
            .map_or("", |(k, _)| k)
    }
}

/// How a term is aggregated over the completed draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Statistic {
    /// Arithmetic mean.
    Mean,
    /// The q-quantile (type 7), q ∈ [0, 1]; 0.5 is the median, 1 the maximum.
    Quantile(f64),
}

/// The checked `[tune.cost]`.
#[derive(Clone, Debug, PartialEq)]
pub struct CostSpec {
    /// The aggregation of every metric term.
    pub statistic: Statistic,
    /// Metric terms with their weights (> 0), in the order of [`Term::ALL`].
    pub terms: Vec<(Term, f64)>,
    /// Weight of the failure rate (1 − success rate over all draws).
    pub failure_rate: f64,
}

/// The optimiser.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Optimizer {
    /// argmin's particle swarm (`argmin::solver::particleswarm::ParticleSwarm`).
    ParticleSwarm,
}

/// The checked `[tune]` table.
#[derive(Clone, Debug, PartialEq)]
pub struct TuneSpec {
    /// The optimiser.
    pub optimizer: Optimizer,
    /// Seed of the optimiser's generator.
    pub seed: u64,
    /// Draws per candidate.
    pub draws: u64,
    /// Master seed of the draws every candidate sees.
    pub draw_seed: u64,
    /// Draws of the held-out comparison.
    pub holdout_draws: u64,
    /// Master seed of the held-out draws (≠ draw_seed).
    pub holdout_seed: u64,
    /// Candidate budget (the starting gains included).
    pub max_evaluations: u64,
    /// Wall-time budget in seconds (None: none).
    pub max_wall_seconds: Option<f64>,
    /// Swarm size.
    pub particles: usize,
    /// Actuator limit on max |u| (hard constraint), if given.
    pub u_limit: Option<f64>,
    /// The decision variables: controller gains first, then surface parameters.
    pub variables: Vec<Variable>,
    /// The cost.
    pub cost: CostSpec,
    /// The `[sweep]` spec the draws come from (its default, no randomness, without `[sweep]`).
    pub sweep: SweepSpec,
}

/// Most candidates a tuning run may ask for.
pub const MAX_EVALUATIONS: u64 = 1_000_000;
/// Most draws per candidate.
pub const MAX_DRAWS: u64 = 1_000_000;

/// The scalar gains of a law that `[tune.controller]` may name, with their `[controller]`
/// key, in the law's order. Empty for the laws whose gains are designed by an LMI or an
/// observer (`tsmc-lmi`, `smc-ndo`): they are not tuned.
pub fn law_gains(c: &ControllerSpec) -> Vec<(&'static str, f64)> {
    use smc_core::Switching;
    match c {
        ControllerSpec::PaperAsta { gains: g, .. } => vec![
            ("k1", g.k1),
            ("k2", g.k2),
            ("k3", g.k3),
            ("delta", g.delta),
            ("kappa0", g.kappa_hat0),
        ],
        ControllerSpec::FirstOrder(p) => {
            let mut v = vec![("k", p.k)];
            match p.switching {
                Switching::Saturation { phi } | Switching::Tanh { phi } => v.push(("phi", phi)),
                Switching::Sign => {}
            }
            v.push(("k_lin", p.proportional));
            v
        }
        ControllerSpec::Sta { gains, .. } => vec![("k1", gains.k1), ("k2", gains.k2)],
        ControllerSpec::Msta(g) => vec![("k1", g.k1), ("k2", g.k2), ("k3", g.k3)],
        ControllerSpec::ShtesselAsta(p) => vec![
            ("alpha0", p.alpha0),
            ("omega1", p.omega1),
            ("gamma1", p.gamma1),
            ("mu", p.mu),
            ("alpha_min", p.alpha_min),
            ("eta", p.eta),
            ("epsilon", p.epsilon),
            ("lambda", p.lambda),
        ],
        ControllerSpec::TsmcLmi { .. } | ControllerSpec::SmcNdo { .. } => Vec::new(),
    }
}

fn bounds(sc: &Scenario, key: &str, v: &toml::Value) -> Result<(f64, f64), ScenarioError> {
    let bad = |m: String| sc.source.invalid(key, m);
    let arr = v
        .as_array()
        .ok_or_else(|| bad("expected bounds [lo, hi] (an array of 2 numbers)".into()))?;
    if arr.len() != 2 {
        return Err(bad(format!(
            "expected bounds [lo, hi] of 2 numbers, got {} entries",
            arr.len()
        )));
    }
    let x = |i: usize| -> Result<f64, ScenarioError> {
        match &arr[i] {
            toml::Value::Float(f) => Ok(*f),
            toml::Value::Integer(n) => Ok(*n as f64),
            other => Err(bad(format!(
                "bound {i} must be a number, got {}",
                other.type_str()
            ))),
        }
    };
    let (lo, hi) = (x(0)?, x(1)?);
    if !(lo.is_finite() && hi.is_finite()) {
        return Err(bad(format!(
            "bounds must be finite, got [{}, {}]",
            num(lo),
            num(hi)
        )));
    }
    if !(lo < hi) {
        return Err(bad(format!(
            "needs lo < hi, got [{}, {}]",
            num(lo),
            num(hi)
        )));
    }
    Ok((lo, hi))
}

fn int(
    sc: &Scenario,
    key: &str,
    v: Option<u64>,
    default: u64,
    max: u64,
) -> Result<u64, ScenarioError> {
    match v {
        None => Ok(default),
        Some(x) if (1..=max).contains(&x) => Ok(x),
        Some(x) => Err(sc
            .source
            .invalid(key, format!("must lie in 1..={max}, got {x}"))),
    }
}

/// Parses `name[i][j]`.
fn matrix_entry(s: &str) -> Option<(&str, usize, usize)> {
    let (name, rest) = s.split_once('[')?;
    let (i, rest) = rest.split_once("][")?;
    let j = rest.strip_suffix(']')?;
    Some((name, i.parse().ok()?, j.parse().ok()?))
}

fn surface_variables(
    sc: &Scenario,
    table: BTreeMap<String, toml::Value>,
) -> Result<Vec<Variable>, ScenarioError> {
    let SurfaceSpec::Nonlinear {
        upsilon,
        lambda,
        gamma,
        alpha,
        ..
    } = &sc.surface
    else {
        return Err(sc.source.invalid(
            "tune.surface",
            "only the nonlinear surface of eq. (9) ([surface] kind = \"nonlinear\") can be tuned",
        ));
    };
    let mut out = Vec::new();
    for (name, v) in table {
        let key = format!("tune.surface.{name}");
        let (lo, hi) = bounds(sc, &key, &v)?;
        if name == "alpha" {
            out.push(Variable {
                key: "surface.alpha".into(),
                target: Target::Alpha,
                lo,
                hi,
                start: *alpha,
            });
            continue;
        }
        let Some((m, i, j)) = matrix_entry(&name) else {
            return Err(sc.source.invalid(
                &key,
                format!("unknown surface parameter `{name}`, expected alpha or a matrix entry such as \"upsilon[0][0]\", \"lambda[1][0]\", \"gamma[0][0]\" (0-based)"),
            ));
        };
        let (which, mat) = match m {
            "upsilon" => (SurfaceMatrix::Upsilon, upsilon),
            "lambda" => (SurfaceMatrix::Lambda, lambda),
            "gamma" => (SurfaceMatrix::Gamma, gamma),
            other => {
                return Err(sc.source.invalid(
                    &key,
                    format!("unknown surface matrix `{other}`, expected upsilon, lambda or gamma"),
                ))
            }
        };
        if i >= mat.rows || j >= mat.cols {
            return Err(sc.source.invalid(
                &key,
                format!(
                    "entry [{i}][{j}] is outside the {}×{} matrix `surface.{m}` (0-based indices)",
                    mat.rows, mat.cols
                ),
            ));
        }
        out.push(Variable {
            key: format!("surface.{m}[{i}][{j}]"),
            target: Target::Matrix(which, i, j),
            lo,
            hi,
            start: mat.get(i, j),
        });
    }
    // Fixed order: Υ, Λ, Γ entries row-major, then α.
    out.sort_by_key(|a| order(&a.target));
    Ok(out)
}

fn order(t: &Target) -> (u8, usize, usize) {
    match t {
        Target::Controller(_) => (0, 0, 0),
        Target::Matrix(m, i, j) => (1 + *m as u8, *i, *j),
        Target::Alpha => (9, 0, 0),
    }
}

fn cost_spec(
    sc: &Scenario,
    table: Option<BTreeMap<String, toml::Value>>,
    u_limit: Option<f64>,
) -> Result<CostSpec, ScenarioError> {
    let Some(table) = table else {
        return Err(sc.source.invalid(
            "tune",
            "missing table [tune.cost]: give at least one weighted term (e.g. itae = 1.0); terms: itae, iae, ise, convergence_time, total_variation_u, control_energy, max_abs_u, u_over_limit, final_norm_z, failure_rate",
        ));
    };
    let mut statistic = Statistic::Mean;
    let mut weights: BTreeMap<&'static str, f64> = BTreeMap::new();
    let mut failure_rate = 0.0;
    for (name, v) in table {
        let key = format!("tune.cost.{name}");
        if name == "statistic" {
            let s = v.as_str().ok_or_else(|| {
                sc.source.invalid(
                    &key,
                    "must be a string: \"mean\", \"median\", \"max\" or a quantile such as \"p90\"",
                )
            })?;
            statistic = match s {
                "mean" => Statistic::Mean,
                "median" => Statistic::Quantile(0.5),
                "max" => Statistic::Quantile(1.0),
                q => match q.strip_prefix('p').and_then(|p| p.parse::<u32>().ok()) {
                    Some(p) if p <= 100 => Statistic::Quantile(f64::from(p) / 100.0),
                    _ => {
                        return Err(sc.source.invalid(
                            &key,
                            format!("unknown statistic \"{s}\", expected \"mean\", \"median\", \"max\" or \"pNN\" (0 ≤ NN ≤ 100)"),
                        ))
                    }
                },
            };
            continue;
        }
        let w = match v {
            toml::Value::Float(f) => f,
            toml::Value::Integer(n) => n as f64,
            other => {
                return Err(sc.source.invalid(
                    &key,
                    format!("a weight must be a number, got {}", other.type_str()),
                ))
            }
        };
        if !(w.is_finite() && w >= 0.0) {
            return Err(sc.source.invalid(
                &key,
                format!("a weight must be a finite number >= 0, got {}", num(w)),
            ));
        }
        if name == "failure_rate" {
            failure_rate = w;
            continue;
        }
        let Some((k, t)) = Term::ALL.iter().find(|(k, _)| *k == name) else {
            return Err(sc.source.invalid(
                &key,
                format!(
                    "unknown cost term `{name}`, expected one of: statistic, failure_rate, {}",
                    Term::ALL
                        .iter()
                        .map(|(k, _)| *k)
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ));
        };
        if *t == Term::UOverLimit && u_limit.is_none() {
            return Err(sc
                .source
                .invalid(&key, "u_over_limit needs the actuator limit `tune.u_limit`"));
        }
        weights.insert(k, w);
    }
    let terms: Vec<(Term, f64)> = Term::ALL
        .iter()
        .filter_map(|(k, t)| weights.get(k).filter(|w| **w > 0.0).map(|w| (*t, *w)))
        .collect();
    if terms.is_empty() && failure_rate == 0.0 {
        return Err(sc
            .source
            .invalid("tune.cost", "every weight is 0: the cost would be constant"));
    }
    Ok(CostSpec {
        statistic,
        terms,
        failure_rate,
    })
}

impl TuneSpec {
    /// The checked `[tune]` table of a scenario (`Ok(None)` when it has none). Every problem
    /// is bad input at its dotted key (`tune.controller.k9`, `tune.cost.statistic`, …).
    pub fn from_scenario(sc: &Scenario) -> Result<Option<TuneSpec>, ScenarioError> {
        #[derive(Deserialize)]
        struct File {
            tune: Option<toml::Value>,
        }
        let file: File = toml::from_str(&sc.source.text)
            .map_err(|e| crate::locate::syntax_error(&sc.source, &e))?;
        let Some(value) = file.tune else {
            return Ok(None);
        };
        let raw: RawTune = value
            .try_into()
            .map_err(|e: toml::de::Error| sc.source.invalid("tune", e.message().to_string()))?;
        Self::check(sc, raw).map(Some)
    }

    fn check(sc: &Scenario, raw: RawTune) -> Result<TuneSpec, ScenarioError> {
        let optimizer = match raw.optimizer.as_deref() {
            None | Some("particle-swarm") | Some("pso") => Optimizer::ParticleSwarm,
            Some(o) => {
                return Err(sc.source.invalid(
                    "tune.optimizer",
                    format!("unknown optimizer \"{o}\", expected \"particle-swarm\""),
                ))
            }
        };
        let draws = int(sc, "tune.draws", raw.draws, 50, MAX_DRAWS)?;
        let holdout_draws = int(sc, "tune.holdout_draws", raw.holdout_draws, 200, MAX_DRAWS)?;
        let max_evaluations = int(
            sc,
            "tune.max_evaluations",
            raw.max_evaluations,
            200,
            MAX_EVALUATIONS,
        )?;
        let particles = int(sc, "tune.particles", raw.particles, 10, 10_000)? as usize;
        if particles < 2 {
            return Err(sc
                .source
                .invalid("tune.particles", "a swarm needs at least 2 particles"));
        }
        let draw_seed = raw.draw_seed.unwrap_or(0);
        let holdout_seed = raw.holdout_seed.unwrap_or(draw_seed ^ 0x05EE_D0F4_E1D0_u64);
        if holdout_seed == draw_seed {
            return Err(sc.source.invalid(
                "tune.holdout_seed",
                format!("must differ from tune.draw_seed = {draw_seed}: the held-out comparison needs draws the optimiser never saw"),
            ));
        }
        let max_wall_seconds = match raw.max_wall_seconds {
            None => None,
            Some(x) if x.is_finite() && x > 0.0 => Some(x),
            Some(x) => {
                return Err(sc.source.invalid(
                    "tune.max_wall_seconds",
                    format!("must be a finite number > 0, got {}", num(x)),
                ))
            }
        };
        let u_limit = match raw.u_limit {
            None => None,
            Some(x) if x.is_finite() && x > 0.0 => Some(x),
            Some(x) => {
                return Err(sc.source.invalid(
                    "tune.u_limit",
                    format!("must be a finite number > 0, got {}", num(x)),
                ))
            }
        };
        let gains = law_gains(&sc.controller);
        let mut variables = Vec::new();
        if let Some(table) = raw.controller {
            if gains.is_empty() && !table.is_empty() {
                return Err(sc.source.invalid(
                    "tune.controller",
                    format!(
                        "the law `{}` is not tunable (its gains come from an LMI or observer design)",
                        sc.controller.law()
                    ),
                ));
            }
            // Law order, not file order.
            for (name, start) in &gains {
                let value = table.get(*name).or_else(|| match *name {
                    "kappa0" => table.get("kappa_hat0"),
                    "k_lin" => table.get("proportional"),
                    _ => None,
                });
                if let Some(v) = value {
                    let (lo, hi) = bounds(sc, &format!("tune.controller.{name}"), v)?;
                    variables.push(Variable {
                        key: format!("controller.{name}"),
                        target: Target::Controller((*name).to_string()),
                        lo,
                        hi,
                        start: *start,
                    });
                }
            }
            for name in table.keys() {
                let known = gains.iter().any(|(g, _)| g == name)
                    || (name == "kappa_hat0" && gains.iter().any(|(g, _)| *g == "kappa0"))
                    || (name == "proportional" && gains.iter().any(|(g, _)| *g == "k_lin"));
                if !known {
                    return Err(sc.source.invalid(
                        format!("tune.controller.{name}"),
                        format!(
                            "`{name}` is not a gain of the law `{}`, expected one of: {}",
                            sc.controller.law(),
                            gains.iter().map(|(g, _)| *g).collect::<Vec<_>>().join(", ")
                        ),
                    ));
                }
            }
        }
        if let Some(table) = raw.surface {
            variables.extend(surface_variables(sc, table)?);
        }
        if variables.is_empty() {
            return Err(sc.source.invalid(
                "tune",
                "no decision variable: give bounds in [tune.controller] and/or [tune.surface]",
            ));
        }
        if let ControllerSpec::Sta {
            lipschitz: None, ..
        } = sc.controller
        {
            return Err(sc.source.invalid(
                "controller.lipschitz",
                "tuning the `sta` law needs the bound L (controller.lipschitz), so that every candidate's Moreno–Osorio condition k2 > L + 2L²/k1² can be certified",
            ));
        }
        let cost = cost_spec(sc, raw.cost, u_limit)?;
        Ok(TuneSpec {
            optimizer,
            seed: raw.seed.unwrap_or(0),
            draws,
            draw_seed,
            holdout_draws,
            holdout_seed,
            max_evaluations,
            max_wall_seconds,
            particles,
            u_limit,
            variables,
            cost,
            sweep: sc.sweep.clone().unwrap_or_default(),
        })
    }

    /// The starting candidate (the values of the file), in variable order.
    pub fn start(&self) -> Vec<f64> {
        self.variables.iter().map(|v| v.start).collect()
    }
}
