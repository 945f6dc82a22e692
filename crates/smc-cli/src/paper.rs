//! `smc paper`: the paper's Section IV in one command.
//!
//! For each of the two examples (Duffing–Holmes, Section IV-A; Lorenz, Section IV-B) it runs
//!
//! * the uncontrolled system (u = 0, d = 0) for the phase portraits and trajectories of
//!   Figures 1–2 and 8–9,
//! * the paper's controller, eq. (26)–(28), from `duffing.toml` / `lorenz.toml`,
//! * the two comparison methods the paper overlays, TSMC-LMI \[22\] and SMC-NDO \[28\]
//!   (both RECONSTRUCTIONS, `smc_compare`), from `*-tsmc-lmi.toml` / `*-smc-ndo.toml`,
//!
//! and writes the equivalents of Figures 1–17 (`figNN_<what>.svg/.png`, numbered as in the
//! paper), `report.md` with the figures, a comparison table and every method's gains,
//! `summary.json`, and each run's `trajectory.csv` / `metrics.json` under `runs/`. The whole
//! directory is written atomically ([`StagedDir`]).
//!
//! **Fairness of the Lorenz comparison.** The paper's Lorenz uncertainty is scaled by
//! `‖s‖^(1/2)`. Each method has its own sliding variable (TSMC-LMI's is integral and starts at
//! 0), so for the comparison runs the plant evaluates that factor with the *paper's* surface
//! (eq. 9) on the current state ([`ReferenceSurfacePlant`]): all three methods face the same
//! `d(t, z, u)`. Files given with `--scenarios` and run by `smc run` use the controller's own
//! `s` instead.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use smc_core::{ControlOutput, Controller, Plant, StateLabel};

use crate::output::{self, StagedDir, Trajectory};
use crate::plot::{self, Figure, Panel, Series};
use smc_scenario::run::RunSummary;
use smc_sim::metrics::SettleTime;

use crate::run::{self, Progress};
use smc_scenario::build::{self, ReferenceSurfacePlant};
use smc_scenario::override_t_final;
use smc_scenario::spec::{self as scenario, ControllerSpec, IntegratorSpec, Scenario, SurfaceSpec};

pub mod beyond;

/// The built-in scenario files (copies of `examples/scenarios/*.toml`).
const BUILTIN: [(&str, &str); 6] = [
    (
        "duffing.toml",
        include_str!("../../../examples/scenarios/duffing.toml"),
    ),
    (
        "duffing-tsmc-lmi.toml",
        include_str!("../../../examples/scenarios/duffing-tsmc-lmi.toml"),
    ),
    (
        "duffing-smc-ndo.toml",
        include_str!("../../../examples/scenarios/duffing-smc-ndo.toml"),
    ),
    (
        "lorenz.toml",
        include_str!("../../../examples/scenarios/lorenz.toml"),
    ),
    (
        "lorenz-tsmc-lmi.toml",
        include_str!("../../../examples/scenarios/lorenz-tsmc-lmi.toml"),
    ),
    (
        "lorenz-smc-ndo.toml",
        include_str!("../../../examples/scenarios/lorenz-smc-ndo.toml"),
    ),
];

/// The three methods in the order they are overlaid (the paper's law first, on top).
const METHODS: [(&str, &str); 3] = [
    ("", "proposed (eq. 26–28)"),
    ("-tsmc-lmi", "TSMC-LMI [22] (reconstruction)"),
    ("-smc-ndo", "SMC-NDO [28] (reconstruction)"),
];

/// Horizon of the uncontrolled runs (Figures 1–2 and 8–9; the paper gives none), seconds.
pub const UNCONTROLLED_HORIZON: [f64; 2] = [100.0, 20.0];

/// One example of Section IV.
struct Example {
    key: &'static str,
    title: &'static str,
    section: &'static str,
    /// First figure number (1 for Duffing, 8 for Lorenz).
    first_fig: usize,
    scenarios: Vec<(Scenario, String)>,
}

/// A finished run.
struct Done {
    data: Trajectory,
    metrics: RunSummary,
}

/// A controller that applies u = 0 and has no sliding variable (the uncontrolled system).
struct Zero {
    n: usize,
    m: usize,
}

impl Controller<f64> for Zero {
    fn name(&self) -> &'static str {
        "uncontrolled"
    }
    fn state_dim(&self) -> usize {
        self.n
    }
    fn input_dim(&self) -> usize {
        self.m
    }
    fn memory_dim(&self) -> usize {
        0
    }
    fn init_memory(&self, _t0: f64, _z0: &[f64], _w0: &mut [f64]) {}
    fn compute(&mut self, _t: f64, _z: &[f64], _w: &[f64], out: ControlOutput<'_, f64>) {
        out.u.fill(0.0);
        out.s.fill(0.0);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        StateLabel {
            name: "w",
            index: Some(i + 1),
        }
    }
}

fn load_scenario(dir: Option<&Path>, file: &str) -> anyhow::Result<(Scenario, String)> {
    if let Some(d) = dir {
        let p = d.join(file);
        if p.exists() {
            return Ok((smc_scenario::load(&p)?, p.display().to_string()));
        }
        if file == "duffing.toml" || file == "lorenz.toml" {
            // Bad input (exit code 2), like any unreadable scenario file.
            return Err(smc_scenario::ScenarioError::Io {
                file: p,
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "not found (--scenarios needs duffing.toml and lorenz.toml; the comparison \
                     files fall back to the built-in copies)",
                ),
            }
            .into());
        }
    }
    let (_, text) = BUILTIN
        .iter()
        .find(|(n, _)| *n == file)
        .with_context(|| format!("no built-in scenario {file}"))?;
    let name = format!("examples/scenarios/{file} (built in)");
    Ok((smc_scenario::parse(Path::new(&name), text)?, name))
}

/// Simulates one scenario; `reference` replaces the controller's s in the uncertainty.
fn simulate(sc: &Scenario, reference: Option<&Scenario>, label: &str) -> anyhow::Result<Done> {
    // Record on the integrator's grid: a sign-switching law flips u every step, and a coarser
    // output grid would alias that into a constant (and hide it from the total variation).
    let mut sc = sc.clone();
    let fine = match (sc.simulation.mode, &sc.integrator) {
        (scenario::Mode::Sampled { ts }, _) => ts,
        (_, IntegratorSpec::Euler { h } | IntegratorSpec::Rk4 { h }) => *h,
        (_, IntegratorSpec::Dopri5(_)) => sc.simulation.dt_out,
    };
    sc.simulation.dt_out = sc.simulation.dt_out.min(fine);
    let sc = &sc;
    let built = build::build(sc)?;
    let plant: Box<dyn Plant<f64>> = match reference.map(build::build_surface) {
        Some(Ok(surface)) => Box::new(ReferenceSurfacePlant::new(built.plant, surface)),
        _ => built.plant,
    };
    let opts = smc_scenario::run::sim_options(sc);
    let mut quiet = Progress::new(label, sc.simulation.t_final, true);
    let outcome = run::simulate(sc, plant, built.controller, &opts, &mut quiet)?;
    let metrics = RunSummary::new(sc, sc.controller.law(), &outcome);
    let data = Trajectory::new(label, outcome.record);
    if !outcome.stop.is_completed() {
        anyhow::bail!(
            "{} ({}): run stopped: {}",
            sc.name,
            sc.source.file.display(),
            metrics.status
        );
    }
    Ok(Done { data, metrics })
}

/// The uncontrolled run of an example: the paper scenario without uncertainty, u = 0.
fn simulate_uncontrolled(sc: &Scenario, horizon: f64) -> anyhow::Result<Done> {
    let mut sc = sc.clone();
    sc.uncertainty = scenario::UncertaintySpec::None;
    sc.name = format!("{}-uncontrolled", sc.name);
    sc.simulation.t_final = horizon;
    sc.simulation.dt_out = (horizon / 10_000.0).max(1e-4);
    sc.simulation.mode = scenario::Mode::Continuous;
    sc.integrator = IntegratorSpec::Rk4 {
        h: 1e-3_f64.min(sc.simulation.dt_out),
    };
    let plant = build::build_plant(&sc)?;
    let ctrl = Zero { n: sc.n, m: sc.m };
    let opts = smc_scenario::run::sim_options(&sc);
    let mut quiet = Progress::new("uncontrolled", horizon, true);
    let outcome = run::simulate(&sc, plant, ctrl, &opts, &mut quiet)?;
    let metrics = RunSummary::new(&sc, "uncontrolled", &outcome);
    let data = Trajectory::new("uncontrolled", outcome.record);
    if !outcome.stop.is_completed() {
        anyhow::bail!("{}: run stopped: {}", sc.name, metrics.status);
    }
    Ok(Done { data, metrics })
}

fn series(name: &str, x: &[f64], y: Vec<f64>, color: usize, width: u32) -> Series {
    Series {
        name: name.to_string(),
        x: x.to_vec(),
        y,
        color,
        width,
    }
}

fn time_panel(y_label: &str, runs: &[&Done], get: &dyn Fn(&Trajectory) -> Vec<f64>) -> Panel {
    Panel {
        caption: String::new(),
        x_label: "time t (s)".into(),
        y_label: y_label.into(),
        series: runs
            .iter()
            .enumerate()
            .map(|(j, r)| {
                series(
                    &r.data.label,
                    r.data.t(),
                    get(&r.data),
                    j,
                    if j == 0 { 3 } else { 2 },
                )
            })
            .collect(),
        x_is_time: true,
        y_range: None,
        markers: Vec::new(),
    }
}

/// A comparison figure: the full window, and a zoomed panel around zero (robust range of the
/// second half of the window) so the residual motion and chattering are visible.
fn comparison_figure(
    title: &str,
    y_label: &str,
    runs: &[&Done],
    get: &dyn Fn(&Trajectory) -> Vec<f64>,
) -> Figure {
    let full = time_panel(y_label, runs, get);
    let mut zoom = time_panel(y_label, runs, get);
    let mut hi = 0.0f64;
    for s in &zoom.series {
        let k0 = s.y.len() / 2;
        for v in &s.y[k0..] {
            if v.is_finite() {
                hi = hi.max(v.abs());
            }
        }
    }
    let hi = if hi > 0.0 { 1.15 * hi } else { 1e-3 };
    zoom.caption = "detail: vertical range of the second half of the window".into();
    zoom.y_range = Some((-hi, hi));
    let mut f = Figure::new(title, vec![full, zoom]);
    f.size = (1000, 760);
    f
}

fn fig_name(num: usize, example: &str, what: &str) -> String {
    format!("fig{num:02}_{example}_{what}")
}

/// Writes the figures of one example; returns (file stem, caption) per figure.
fn example_figures(
    dir: &Path,
    ex: &Example,
    unc: &Done,
    runs: &[&Done],
) -> anyhow::Result<Vec<(String, String)>> {
    let mut figs = uncontrolled_figures(ex, unc);
    figs.extend(comparison_figures(ex, runs, unc.data.n(), unc.data.m()));
    figs.push(kappa_figure(ex, runs));
    let mut out = Vec::with_capacity(figs.len());
    for (k, (what, caption, fig)) in figs.into_iter().enumerate() {
        let stem = fig_name(ex.first_fig + k, ex.key, &what);
        plot::render(&dir.join(&stem), &fig)?;
        out.push((stem, caption));
    }
    Ok(out)
}

/// One figure of an example before rendering: its name part, its caption, the figure.
type PendingFigure = (String, String, Figure);

/// Phase portrait and state trajectories of the uncontrolled system (Fig. 1–2, 8–9).
fn uncontrolled_figures(ex: &Example, unc: &Done) -> Vec<PendingFigure> {
    let n = unc.data.n();
    let mut figs = Vec::new();
    let mut push = |what: &str, caption: String, fig: Figure| {
        figs.push((what.to_string(), caption, fig));
    };
    // Phase portrait of the uncontrolled system.
    let pairs: Vec<(usize, usize)> = if n == 3 {
        vec![(0, 1), (0, 2), (1, 2)]
    } else {
        vec![(0, 1)]
    };
    let t_unc = unc.data.t().last().copied().unwrap_or(0.0);
    let panels = pairs
        .iter()
        .map(|&(a, b)| Panel {
            caption: String::new(),
            x_label: format!("z{}", a + 1),
            y_label: format!("z{}", b + 1),
            series: vec![series("", &unc.data.z_col(a), unc.data.z_col(b), 1, 1)],
            x_is_time: false,
            y_range: None,
            markers: Vec::new(),
        })
        .collect();
    let mut f = Figure::new(
        format!(
            "Phase portrait of the uncontrolled {} system, 0 ≤ t ≤ {t_unc} s",
            ex.title
        ),
        panels,
    );
    if n == 3 {
        f.size = (1000, 1020);
    } else {
        f.size = (1000, 700);
    }
    push(
        "phase",
        format!(
            "Phase portrait of the uncontrolled {} system (u = 0, d = 0, {t_unc} s){}.",
            ex.title,
            if n == 3 {
                ", projections z1–z2, z1–z3, z2–z3"
            } else {
                ""
            }
        ),
        f,
    );
    // Uncontrolled trajectories.
    let panels = (0..n)
        .map(|i| Panel {
            caption: String::new(),
            x_label: "time t (s)".into(),
            y_label: format!("z{}", i + 1),
            series: vec![series("", unc.data.t(), unc.data.z_col(i), 1, 1)],
            x_is_time: true,
            y_range: None,
            markers: Vec::new(),
        })
        .collect();
    let states = (1..=n)
        .map(|i| format!("z{i}(t)"))
        .collect::<Vec<_>>()
        .join(", ");
    push(
        "states_uncontrolled",
        format!(
            "State trajectories {states} of the uncontrolled {} system.",
            ex.title
        ),
        Figure::new(
            format!("State trajectories of the uncontrolled {} system", ex.title),
            panels,
        ),
    );
    figs
}

/// The controlled states, inputs and sliding variables of the three methods side by side.
fn comparison_figures(ex: &Example, runs: &[&Done], n: usize, m: usize) -> Vec<PendingFigure> {
    let mut figs = Vec::new();
    let mut push = |what: &str, caption: String, fig: Figure| {
        figs.push((what.to_string(), caption, fig));
    };
    let vs = "compared with TSMC-LMI and SMC-NDO";
    for i in 0..n {
        push(
            &format!("z{}", i + 1),
            format!(
                "Performance z{}(t) of the controlled {} system {vs}.",
                i + 1,
                ex.title
            ),
            comparison_figure(
                &format!("{}: state z{}(t), {vs}", ex.title, i + 1),
                &format!("z{}", i + 1),
                runs,
                &|r| r.z_col(i),
            ),
        );
    }
    for i in 0..m {
        let sym = if m == 1 {
            "u".to_string()
        } else {
            format!("u{}", i + 1)
        };
        push(
            &sym,
            format!("Controller {sym}(t) for the {} system ({vs}).", ex.title),
            comparison_figure(
                &format!("{}: control input {sym}(t)", ex.title),
                &sym,
                runs,
                &|r| r.u_col(i),
            ),
        );
    }
    for i in 0..m {
        let sym = if m == 1 {
            "s".to_string()
        } else {
            format!("s{}", i + 1)
        };
        push(
            &sym,
            format!(
                "Sliding variable {sym}(t) for the {} system, each method's own (TSMC-LMI: integral s = Gz − w, s(0) = 0).",
                ex.title
            ),
            comparison_figure(
                &format!("{}: sliding variable {sym}(t), each method's own", ex.title),
                &sym,
                runs,
                &|r| r.s_col(i),
            ),
        );
    }
    figs
}

/// The adaptive gain κ̂(t) of eq. (28) (the comparison methods have none).
fn kappa_figure(ex: &Example, runs: &[&Done]) -> PendingFigure {
    let with_k: Vec<&Done> = runs
        .iter()
        .copied()
        .filter(|r| r.data.w_col("kappa_hat").is_some())
        .collect();
    let panel = Panel {
        caption: String::new(),
        x_label: "time t (s)".into(),
        y_label: "adaptive gain κ-hat".into(),
        series: with_k
            .iter()
            .map(|r| {
                series(
                    &format!(
                        "{} (TSMC-LMI and SMC-NDO have no adaptive gain)",
                        r.data.label
                    ),
                    r.data.t(),
                    r.data.w_col("kappa_hat").unwrap_or_default(),
                    0,
                    3,
                )
            })
            .collect(),
        x_is_time: true,
        y_range: None,
        markers: Vec::new(),
    };
    // Head room above the curve for the legend.
    let mut panel = panel;
    let (lo, hi) = panel
        .series
        .iter()
        .flat_map(|s| s.y.iter().copied())
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo < hi {
        let span = hi - lo;
        panel.y_range = Some((lo - 0.05 * span, hi + 0.4 * span));
    }
    let mut f = Figure::new(
        format!("{}: adaptive gain κ-hat(t), eq. (28)", ex.title),
        vec![panel],
    );
    f.size = (1000, 420);
    (
        "kappa_hat".to_string(),
        format!(
            "Adaptive law κ̂(t), eq. (28), to control the {} system.",
            ex.title
        ),
        f,
    )
}

fn fmt_opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.3}"))
}

/// A settle time for the report table: "—" if never, a dagger when only the last grid sample
/// is below ε (no evidence that the norm stays there).
fn fmt_settle(st: Option<&SettleTime>, fallback: Option<f64>) -> String {
    match st {
        Some(SettleTime {
            time: Some(t),
            samples,
            ..
        }) if *samples <= 1 => format!("{t:.3}†"),
        Some(s) => fmt_opt(s.time),
        None => fmt_opt(fallback),
    }
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn fmt_mat(m: &nalgebra::DMatrix<f64>) -> String {
    let rows: Vec<String> = (0..m.nrows())
        .map(|i| {
            (0..m.ncols())
                .map(|j| format!("{:.4}", m[(i, j)]))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    format!("[{}]", rows.join("; "))
}

fn fmt_smat(m: &scenario::Mat) -> String {
    fmt_mat(&build::dmat(m))
}

/// The gains of one method, as a Markdown list item body.
fn gains_text(sc: &Scenario) -> anyhow::Result<String> {
    let mut g = String::new();
    match &sc.surface {
        SurfaceSpec::Nonlinear {
            upsilon,
            lambda,
            gamma,
            alpha,
            ..
        } => {
            let _ = write!(
                g,
                "surface (9): Q = {}, Λ = {}, Γ = {}, α = {alpha}; ",
                fmt_mat(&build::q_matrix(upsilon)),
                fmt_smat(lambda),
                fmt_smat(gamma)
            );
        }
        SurfaceSpec::Linear { upsilon } => {
            let _ = write!(g, "s = Qz, Q = {}; ", fmt_mat(&build::q_matrix(upsilon)));
        }
        SurfaceSpec::Integral => {}
    }
    match &sc.controller {
        ControllerSpec::PaperAsta { gains: p, .. } => {
            let _ = write!(
                g,
                "k1 = {}, k2 = {}, k3 = {}, δ = {}, κ̂(0) = {}",
                p.k1, p.k2, p.k3, p.delta, p.kappa_hat0
            );
        }
        ControllerSpec::TsmcLmi {
            decay,
            cnf_beta,
            cnf_gamma,
            k1,
            k2,
            power,
            d_bar,
            eta,
            switching,
            ..
        } => {
            let (a, _) = build::pair(sc)?;
            let p = build::tsmc_params(sc, &a).context("tsmc-lmi parameters")?;
            let model = build::build_model(sc)?;
            let c = smc_compare::TsmcLmi::new(model, p)?;
            let d = c.design();
            let _ = write!(
                g,
                "LMI decay a = {decay:.4} ⇒ F = {}, LMI λ_max = {:.3e}, abscissa(A + BF) = {:.4}; \
                 CNF ρ = −{cnf_beta}·exp(−{cnf_gamma}‖Cz‖), C = I; s = Gz − w, G = (BᵀB)⁻¹Bᵀ (GB = {}); \
                 k1 = {k1:.4}, k2 = {k2}, γ_t = {power}, d̄ = {d_bar}, η = {eta}, switching {switching:?}",
                fmt_mat(&d.f),
                d.margins.lmi_max_eig,
                d.margins.closed_loop_abscissa,
                fmt_mat(c.gb()),
            );
        }
        ControllerSpec::SmcNdo {
            k,
            epsilon,
            switching,
            observer,
            ..
        } => {
            let obs = match observer {
                Ok(ell) => format!("L = ℓ(BᵀB)⁻¹Bᵀ with ℓ = {ell:.4} (LB = ℓI)"),
                Err(l) => format!("L = {}", fmt_smat(l)),
            };
            let _ = write!(
                g,
                "k = {k:.4}, ε = {epsilon}, switching {switching:?}; observer {obs}"
            );
        }
        other => {
            let _ = write!(g, "law {}", other.law());
        }
    }
    Ok(g)
}

/// Writes one run's `trajectory.csv`, `metrics.json` and (if given) `scenario.toml` into
/// `runs_dir/name/`.
fn write_run(runs_dir: &Path, name: &str, d: &Done, text: Option<&str>) -> anyhow::Result<()> {
    let dir = runs_dir.join(name);
    std::fs::create_dir_all(&dir).with_context(|| dir.display().to_string())?;
    output::write_csv(&dir.join("trajectory.csv"), &d.data)?;
    output::write_json(&dir.join("metrics.json"), &d.metrics)?;
    if let Some(t) = text {
        output::write_text(&dir.join("scenario.toml"), t)?;
    }
    Ok(())
}

/// One row of `summary.json`.
#[derive(Serialize)]
struct SummaryRow<'a> {
    example: &'a str,
    method: &'a str,
    scenario_file: &'a str,
    metrics: &'a RunSummary,
}

fn metrics_table(rows: &[(&str, &RunSummary)]) -> String {
    let mut t = String::new();
    t.push_str("| method | reaching time (s) | convergence ‖z‖ < 1e-2 (s) | convergence ‖z‖ < 1e-3 (s) | max \\|u\\| | total variation of u | control energy ∫‖u‖²dt | IAE ∫‖z‖dt | ‖z(T)‖ |\n");
    t.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for (name, m) in rows {
        let _ = writeln!(
            t,
            "| {name} | {} | {} | {} | {} | {} | {:.4e} | {:.4} | {:.3e} |",
            fmt_settle(Some(&m.metrics.reaching), m.metrics.reaching_time),
            fmt_settle(m.convergence_at(1e-2), m.metrics.convergence_time_1e2),
            fmt_settle(m.convergence_at(1e-3), m.metrics.convergence_time_1e3),
            fmt_vec(&m.metrics.max_abs_u),
            fmt_vec(&m.metrics.total_variation_u),
            m.metrics.control_energy,
            m.metrics.iae,
            m.metrics.final_norm_z,
        );
    }
    let last_only = rows.iter().any(|(_, m)| {
        m.metrics.reaching.samples == 1 || m.metrics.convergence.iter().any(|c| c.samples == 1)
    });
    if last_only {
        t.push_str("\n† Only the last output sample is below ε: the time is t_final itself and says nothing about staying below (metrics.json: `samples` = 1, `dwell` = 0).\n");
    }
    t
}

/// The report's title and the notes that hold for every example.
fn report_header(t_final: Option<f64>) -> String {
    let mut report = String::new();
    let _ = writeln!(
        report,
        "# Reproduction of Section IV of “Finite-Time Stability of MIMO Nonlinear Systems Based on Robust Adaptive Sliding Control”\n\n\
         Generated by `smc paper`{}. Figures are numbered as in the paper (Fig. 1–17). \
         Each run's `trajectory.csv`, `metrics.json` and scenario are in `runs/<name>/`; all metrics are in `summary.json`.\n\n\
         **The comparison methods are reconstructions.** The paper names TSMC-LMI \\[22\\] (Mobayen, Majd, Sojoodi 2012) \
         and SMC-NDO \\[28\\] (Chen, Mei, Jiang 2013) but gives neither their equations nor their gains; \
         `smc_compare` rebuilds them from the published structure (see `docs/notes/smc-compare.md`), with gains from one \
         documented rule (‖z‖ to 1 % in half the figure window), not tuned against the paper's law.\n\n\
         **Same disturbance for every method.** The Lorenz uncertainty is scaled by ‖s‖^(1/2); in these comparison runs \
         that factor is evaluated with the paper's surface (9) on the current state for all three methods \
         (TSMC-LMI's own integral s starts at 0 and would otherwise switch most of the disturbance off).\n\n\
         Runs are recorded on the integrator's step (not the scenario's coarser `dt_out`) so that sign-switching \
         chattering is neither aliased in the figures nor missing from the total variation.\n\n\
         The comparison laws switch with sgn(s): under fixed-step RK4 the switch happens inside the stages, so the \
         value of u recorded at step points can sit on one side of the switch (TSMC-LMI's u1 on the Lorenz example after ≈ 1.1 s) \
         while the input actually applied over a step is the stage average.\n\n\
         Metrics: reaching time = first time after which ‖s‖ stays below ε_s (each method's own s; TSMC-LMI starts on s = 0); \
         convergence time = first time after which ‖z‖ stays below the threshold (— = not within the window); \
         max |u| and total variation per input (u1 / u2); control energy ∫‖u‖²dt; IAE ∫‖z‖dt.\n",
        t_final.map_or(String::new(), |t| format!(" with `--t-final {t}`"))
    );
    report
}

/// The two examples with their three scenarios each (the built-in copies, or `scenarios`),
/// horizons overridden by `t_final`, every one checked to build before anything is written.
fn load_examples(scenarios: Option<&Path>, t_final: Option<f64>) -> anyhow::Result<Vec<Example>> {
    let mut examples = vec![
        Example {
            key: "duffing",
            title: "Duffing–Holmes",
            section: "IV-A (Example 1, disturbed SISO system)",
            first_fig: 1,
            scenarios: Vec::new(),
        },
        Example {
            key: "lorenz",
            title: "Lorenz",
            section: "IV-B (Example 2, disturbed MIMO system)",
            first_fig: 8,
            scenarios: Vec::new(),
        },
    ];
    for ex in &mut examples {
        for (suffix, _) in METHODS {
            let (mut sc, src) = load_scenario(scenarios, &format!("{}{suffix}.toml", ex.key))?;
            if let Some(t) = t_final {
                override_t_final(&mut sc, t)?;
            }
            ex.scenarios.push((sc, src));
        }
    }
    // Check everything builds before writing anything.
    for ex in &examples {
        for (sc, _) in &ex.scenarios {
            build::build(sc)?;
        }
    }
    Ok(examples)
}

/// One run of the reproduction.
#[derive(Clone, Copy)]
enum Job {
    /// The uncontrolled system of example `e`.
    Uncontrolled(usize),
    /// Method `k` of [`METHODS`] on example `e`.
    Method(usize, usize),
    /// The paper's law of example `e` by Dormand–Prince through the sliding mode
    /// ([`beyond::filippov_variant`]).
    Filippov(usize),
}

/// Runs per example in [`simulate_all`]'s first output: uncontrolled, the methods.
const RUNS_PER_EXAMPLE: usize = METHODS.len() + 1;

/// What [`simulate_all`] returns: the runs of the paper's figures (per example: uncontrolled,
/// the methods), the Dormand–Prince run of each example (`Err`: why it could not run, e.g. a
/// law without a sliding-mode integration), the discretisation comparison.
type AllRuns = (Vec<Done>, Vec<Result<Done, String>>, beyond::Discretised);

/// Every run of the reproduction in parallel, in the order (example: uncontrolled, methods,
/// Filippov), and the discretisation comparison of [`beyond`] (its rows in the order of
/// [`beyond::discretisation_jobs`]; `Err` with the reason when it cannot run).
fn simulate_all(
    examples: &[Example],
    quiet: bool,
    t_final: Option<f64>,
) -> anyhow::Result<AllRuns> {
    let jobs: Vec<Job> = (0..examples.len())
        .flat_map(|e| {
            std::iter::once(Job::Uncontrolled(e))
                .chain((0..METHODS.len()).map(move |k| Job::Method(e, k)))
                .chain(std::iter::once(Job::Filippov(e)))
        })
        .collect();
    let disc_jobs = beyond::discretisation_jobs(examples.len());
    let bar = ProgressBar::with_draw_target(
        Some((jobs.len() + disc_jobs.len()) as u64),
        if quiet {
            ProgressDrawTarget::hidden()
        } else {
            ProgressDrawTarget::stderr()
        },
    );
    if let Ok(st) =
        ProgressStyle::with_template("smc paper [{bar:30}] {pos}/{len} runs {msg} ({elapsed})")
    {
        bar.set_style(st.progress_chars("=> "));
    }
    let (results, disc) = rayon::join(
        || {
            jobs.par_iter()
                .map(|&job| {
                    let r = match job {
                        Job::Uncontrolled(e) => {
                            let h = UNCONTROLLED_HORIZON[e.min(1)];
                            simulate_uncontrolled(
                                &examples[e].scenarios[0].0,
                                t_final.map_or(h, |t| t.min(h)),
                            )
                        }
                        Job::Method(e, 0) => {
                            simulate(&examples[e].scenarios[0].0, None, METHODS[0].1)
                        }
                        Job::Method(e, k) => {
                            let ex = &examples[e];
                            simulate(&ex.scenarios[k].0, Some(&ex.scenarios[0].0), METHODS[k].1)
                        }
                        Job::Filippov(e) => simulate(
                            &beyond::filippov_variant(&examples[e].scenarios[0].0),
                            None,
                            beyond::FILIPPOV_LABEL,
                        ),
                    };
                    bar.inc(1);
                    r
                })
                .collect::<Vec<anyhow::Result<Done>>>()
        },
        || beyond::discretise(examples, &disc_jobs, &bar),
    );
    bar.finish_and_clear();
    let mut done = Vec::with_capacity(jobs.len());
    let mut fil = Vec::with_capacity(examples.len());
    for (job, r) in jobs.iter().zip(results) {
        match job {
            Job::Filippov(_) => fil.push(r.map_err(|e| format!("{e:#}"))),
            _ => done.push(r?),
        }
    }
    Ok((done, fil, disc))
}

/// Runs the reproduction into `out`.
pub fn run(
    out: &Path,
    quiet: bool,
    scenarios: Option<&Path>,
    t_final: Option<f64>,
) -> anyhow::Result<u8> {
    let started = std::time::Instant::now();
    let examples = load_examples(scenarios, t_final)?;
    let stage = StagedDir::create(out)?;
    let (done, fil, disc) = simulate_all(&examples, quiet, t_final)?;
    let mut report = report_header(t_final);
    let mut summary = Vec::new();
    let runs_dir = stage.path().join("runs");
    std::fs::create_dir_all(&runs_dir).with_context(|| runs_dir.display().to_string())?;
    let mut fig_count = 0;
    for (e, ex) in examples.iter().enumerate() {
        let base = e * RUNS_PER_EXAMPLE;
        let unc = &done[base];
        let ctrl: Vec<&Done> = (0..METHODS.len()).map(|k| &done[base + 1 + k]).collect();
        write_run(&runs_dir, &format!("{}-uncontrolled", ex.key), unc, None)?;
        for (k, d) in ctrl.iter().enumerate() {
            let sc = &ex.scenarios[k].0;
            write_run(
                &runs_dir,
                &format!("{}-{}", ex.key, sc.controller.law()),
                d,
                Some(&sc.source.text),
            )?;
        }
        let figs = example_figures(stage.path(), ex, unc, &ctrl)?;
        fig_count += figs.len();
        let _ = writeln!(report, "## Section {}: {}\n", ex.section, ex.title);
        let _ = writeln!(
            report,
            "Window 0 ≤ t ≤ {} s, z(0) = {:?}. Scenario files: {}.\n",
            ex.scenarios[0].0.simulation.t_final,
            ex.scenarios[0].0.simulation.initial_state,
            ex.scenarios
                .iter()
                .map(|(_, s)| format!("`{s}`"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let _ = writeln!(report, "### Comparison\n");
        let rows: Vec<(&str, &RunSummary)> = ctrl
            .iter()
            .enumerate()
            .map(|(k, d)| (METHODS[k].1, &d.metrics))
            .collect();
        report.push_str(&metrics_table(&rows));
        let _ = writeln!(report, "\n### Gains\n");
        for (k, (sc, _)) in ex.scenarios.iter().enumerate() {
            let _ = writeln!(
                report,
                "- **{}** (`law = \"{}\"`): {}",
                METHODS[k].1,
                sc.controller.law(),
                gains_text(sc)?
            );
        }
        let _ = writeln!(report, "\n### Figures\n");
        for (k, (stem, caption)) in figs.iter().enumerate() {
            let _ = writeln!(
                report,
                "**Figure {}.** {caption}\n\n![Figure {}]({stem}.png)\n",
                ex.first_fig + k,
                ex.first_fig + k
            );
        }
        for (k, d) in ctrl.iter().enumerate() {
            summary.push(SummaryRow {
                example: ex.key,
                method: METHODS[k].1,
                scenario_file: &ex.scenarios[k].1,
                metrics: &d.metrics,
            });
        }
        summary.push(SummaryRow {
            example: ex.key,
            method: "uncontrolled",
            scenario_file: &ex.scenarios[0].1,
            metrics: &unc.metrics,
        });
    }
    // Beyond the paper: discretisation over Ts, Dormand–Prince through the sliding mode.
    let rk4: Vec<&Done> = (0..examples.len())
        .map(|e| &done[e * RUNS_PER_EXAMPLE + 1])
        .collect();
    fig_count += beyond::write_section(
        stage.path(),
        &runs_dir,
        &examples,
        &rk4,
        &fil,
        &disc,
        &mut report,
    )?;
    for (ex, f) in examples.iter().zip(&fil) {
        if let Ok(f) = f {
            summary.push(SummaryRow {
                example: ex.key,
                method: beyond::FILIPPOV_LABEL,
                scenario_file: &ex.scenarios[0].1,
                metrics: &f.metrics,
            });
        }
    }
    let n_runs =
        done.len() + fil.iter().filter(|f| f.is_ok()).count() + disc.as_ref().map_or(0, Vec::len);
    let wall = started.elapsed().as_secs_f64();
    let _ = writeln!(
        report,
        "---\n{fig_count} figures, {n_runs} runs, {wall:.2} s wall time (simulation and figures).",
    );
    output::write_text(&stage.file("report.md"), &report)?;
    output::write_json(&stage.file("summary.json"), &summary)?;
    let dir: PathBuf = stage.commit()?;
    if !quiet {
        eprintln!(
            "smc paper: {fig_count} figures, {n_runs} runs, report {} ({wall:.2} s)",
            dir.join("report.md").display()
        );
    }
    Ok(0)
}
