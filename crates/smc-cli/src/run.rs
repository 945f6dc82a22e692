//! Running a scenario: simulation with the chosen integrator, progress bar, metrics, and the
//! `run` command's outputs (CSV, JSON, figures).

use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::Serialize;
use smc_core::{Controller, Plant};
use smc_scenario::run::{status_text, RunError};
use smc_scenario::Scenario;
use smc_sim::{Metrics, Record, SimOptions, SimOutcome, StopReason};

use crate::output::{self, RunData, StagedDir};
use crate::plot::{self, Figure, Panel, Series};

/// `metrics.json`, one run.
#[derive(Clone, Debug, Serialize)]
pub struct MetricsJson {
    /// Scenario name.
    pub scenario: String,
    /// Control law.
    pub controller: String,
    /// Integrator.
    pub integrator: String,
    /// "completed" or a description of the fault that stopped the run.
    pub status: String,
    /// Time reached.
    pub t_final: f64,
    /// ε_s of the reaching time.
    pub reach_eps: f64,
    /// First time after which ‖s‖ < ε_s for good (s).
    pub reaching_time: Option<f64>,
    /// First time after which ‖z‖ < 1e-2 for good (s).
    #[serde(rename = "convergence_time_1e-2")]
    pub convergence_time_1e2: Option<f64>,
    /// First time after which ‖z‖ < 1e-3 for good (s).
    #[serde(rename = "convergence_time_1e-3")]
    pub convergence_time_1e3: Option<f64>,
    /// ∫‖z‖dt.
    pub iae: f64,
    /// ∫‖z‖²dt.
    pub ise: f64,
    /// ∫t‖z‖dt.
    pub itae: f64,
    /// max |u_i| per input.
    pub max_abs_u: Vec<f64>,
    /// Total variation of u_i on the output grid.
    pub total_variation_u: Vec<f64>,
    /// ∫‖u‖²dt.
    pub control_energy: f64,
    /// ‖z(t_final)‖.
    pub final_norm_z: f64,
    /// κ̂ at the end (null where the law has none).
    pub final_kappa_hat: Option<f64>,
    /// Right-hand side evaluations.
    pub rhs_evaluations: u64,
    /// Accepted integrator steps.
    pub accepted_steps: u64,
    /// Wall time of the simulation (s).
    pub wall_seconds: f64,
    /// `reaching_time` with its evidence: how long ‖s‖ was observed below `reach_eps`.
    pub reaching: SettleJson,
    /// Reaching times of ‖s‖ at ε = 1e-2 and 1e-3 (`smc_sim::metrics::SETTLE_EPS`), with dwell.
    pub reaching_times: Vec<SettleJson>,
    /// Convergence times of ‖z‖ at ε = 1e-2 and 1e-3, with dwell (the times equal
    /// `convergence_time_1e-2` / `_1e-3`).
    pub convergence: Vec<SettleJson>,
    /// Controller evaluations outside right-hand sides (grid recording, sample instants).
    pub controller_evaluations: u64,
    /// Rejected integrator steps (dopri5; 0 for fixed steps).
    pub rejected_steps: u64,
}

/// A "stays below ε" time and the evidence behind it (`smc_sim::metrics::SettleTime`): the
/// first output-grid time from which the norm stays below ε up to the end of the run, how long
/// it was observed to stay there, and on how many grid samples. `samples = 1` (dwell 0) means
/// only the last sample is below ε, which says nothing about staying.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct SettleJson {
    /// The threshold ε (strict: norm < ε).
    pub eps: f64,
    /// The time (s), or null if the last sample is not below ε.
    pub time: Option<f64>,
    /// t_final − time (s); 0 when `time` is null or only the last sample is below ε.
    pub dwell: f64,
    /// Grid samples in the below-ε tail (0 when `time` is null).
    pub samples: usize,
}

impl From<&smc_sim::metrics::SettleTime> for SettleJson {
    fn from(s: &smc_sim::metrics::SettleTime) -> Self {
        Self {
            eps: s.eps,
            time: s.time,
            dwell: s.dwell,
            samples: s.samples,
        }
    }
}

impl MetricsJson {
    /// The convergence entry at ε (None if the simulator did not compute that ε).
    pub fn convergence_at(&self, eps: f64) -> Option<&SettleJson> {
        self.convergence.iter().find(|c| c.eps == eps)
    }

    /// From the simulator's metrics.
    pub fn new(sc: &Scenario, law: &str, m: &Metrics, stop: &StopReason, t_reached: f64) -> Self {
        Self {
            scenario: sc.name.clone(),
            controller: law.to_string(),
            integrator: sc.integrator.name().to_string(),
            status: status_text(stop),
            t_final: t_reached,
            reach_eps: m.reach_eps,
            reaching_time: m.reaching_time,
            convergence_time_1e2: m.convergence_time_1e2,
            convergence_time_1e3: m.convergence_time_1e3,
            iae: m.iae,
            ise: m.ise,
            itae: m.itae,
            max_abs_u: m.max_abs_u.clone(),
            total_variation_u: m.total_variation_u.clone(),
            control_energy: m.control_energy,
            final_norm_z: m.final_norm_z,
            final_kappa_hat: m.final_kappa_hat,
            rhs_evaluations: m.rhs_evals,
            accepted_steps: m.accepted_steps,
            wall_seconds: m.wall_seconds,
            reaching: (&m.reaching).into(),
            reaching_times: m.reaching_times.iter().map(SettleJson::from).collect(),
            convergence: m.convergence.iter().map(SettleJson::from).collect(),
            controller_evaluations: m.controller_evals,
            rejected_steps: m.rejected_steps,
        }
    }
}

/// Copies a record into [`RunData`].
pub fn run_data(label: &str, rec: &Record) -> RunData {
    let n = rec.state_dim();
    let m = rec.input_dim();
    let q = rec.memory_dim();
    let mut d = RunData {
        label: label.to_string(),
        n,
        m,
        memory_labels: (0..q).map(|i| rec.memory_name(i)).collect(),
        ..Default::default()
    };
    for k in 0..rec.len() {
        d.t.push(rec.t(k));
        d.z.extend_from_slice(rec.z(k));
        d.u.extend_from_slice(rec.u(k));
        d.s.extend_from_slice(rec.s(k));
        d.w.extend_from_slice(rec.w(k));
    }
    d
}

/// A progress bar on stderr that only appears once a run has taken about a second.
pub struct Progress {
    bar: Option<ProgressBar>,
    started: Instant,
    shown: bool,
    t_final: f64,
}

impl Progress {
    /// `quiet` disables it.
    pub fn new(label: &str, t_final: f64, quiet: bool) -> Self {
        let bar = (!quiet).then(|| {
            let b = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
            if let Ok(st) =
                ProgressStyle::with_template("{prefix:>22} [{bar:40}] {msg} ({elapsed})")
            {
                b.set_style(st.progress_chars("=> "));
            }
            b.set_prefix(label.to_string());
            b
        });
        Self {
            bar,
            started: Instant::now(),
            shown: false,
            t_final,
        }
    }
    /// Reports simulated time `t`.
    pub fn update(&mut self, t: f64) {
        let Some(b) = &self.bar else { return };
        if !self.shown && self.started.elapsed() > Duration::from_millis(800) {
            b.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        b.set_position(((t / self.t_final).clamp(0.0, 1.0) * 1000.0) as u64);
        if self.shown {
            b.set_message(format!("t = {t:.3} s"));
        }
    }
    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Runs any plant/controller pair with the scenario's integrator and options
/// ([`smc_scenario::run::simulate`]) behind a progress bar.
pub fn simulate<P: Plant<f64>, C: Controller<f64>>(
    sc: &Scenario,
    plant: P,
    controller: C,
    opts: &SimOptions,
    progress: &mut Progress,
) -> Result<SimOutcome, RunError> {
    let out = smc_scenario::run::simulate(sc, plant, controller, opts, &mut |t| progress.update(t));
    progress.finish();
    out
}

/// Time-series figure of several runs: one panel per component.
pub fn time_figure(
    title: &str,
    runs: &[&RunData],
    comps: usize,
    sym: &str,
    unit: &str,
    get: impl Fn(&RunData, usize) -> Option<Vec<f64>>,
) -> Figure {
    let panels = (0..comps)
        .map(|i| Panel {
            caption: String::new(),
            x_label: "time t (s)".into(),
            y_label: if comps == 1 && !sym.ends_with(char::is_numeric) {
                format!("{sym}{unit}")
            } else {
                format!("{sym}{}{unit}", i + 1)
            },
            series: runs
                .iter()
                .enumerate()
                .filter_map(|(j, r)| {
                    get(r, i).map(|y| Series {
                        name: r.label.clone(),
                        x: r.t.clone(),
                        y,
                        color: j,
                        width: if j == 0 { 3 } else { 2 },
                    })
                })
                .collect(),
            x_is_time: true,
            y_range: None,
        })
        .collect();
    Figure::new(title, panels)
}

/// Phase portrait(s): z1–z2 for n = 2; z1–z2, z1–z3, z2–z3 for n = 3; z1–z2 otherwise.
pub fn phase_figure(title: &str, runs: &[&RunData]) -> Option<Figure> {
    let n = runs.first()?.n;
    if n < 2 {
        return None;
    }
    let pairs: Vec<(usize, usize)> = if n == 3 {
        vec![(0, 1), (0, 2), (1, 2)]
    } else {
        vec![(0, 1)]
    };
    let panels = pairs
        .iter()
        .map(|&(a, b)| Panel {
            caption: String::new(),
            x_label: format!("z{}", a + 1),
            y_label: format!("z{}", b + 1),
            series: runs
                .iter()
                .enumerate()
                .map(|(j, r)| Series {
                    name: r.label.clone(),
                    x: r.z_col(a),
                    y: r.z_col(b),
                    color: j,
                    width: if j == 0 { 2 } else { 1 },
                })
                .collect(),
            x_is_time: false,
            y_range: None,
        })
        .collect();
    let mut f = Figure::new(title, panels);
    if n == 3 {
        f.size = (1000, 1020);
    }
    Some(f)
}

/// The standard figure set of a group of runs into `dir` with file prefix `prefix`.
/// Returns the file stems written.
pub fn standard_figures(
    dir: &Path,
    prefix: &str,
    title: &str,
    runs: &[&RunData],
) -> Result<Vec<String>, plot::PlotError> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    let (n, m) = (first.n, first.m);
    let mut figs: Vec<(String, Figure)> = vec![
        (
            format!("{prefix}states"),
            time_figure(
                &format!("{title}: states z(t)"),
                runs,
                n,
                "z",
                "",
                |r, i| Some(r.z_col(i)),
            ),
        ),
        (
            format!("{prefix}inputs"),
            time_figure(
                &format!("{title}: control inputs u(t)"),
                runs,
                m,
                "u",
                "",
                |r, i| Some(r.u_col(i)),
            ),
        ),
        (
            format!("{prefix}sliding"),
            time_figure(
                &format!("{title}: sliding variables s(t)"),
                runs,
                m,
                "s",
                "",
                |r, i| Some(r.s_col(i)),
            ),
        ),
    ];
    if runs.iter().any(|r| r.w_col("kappa_hat").is_some()) {
        figs.push((
            format!("{prefix}kappa_hat"),
            time_figure(
                &format!("{title}: adaptive gain κ̂(t), eq. (28)"),
                runs,
                1,
                "κ̂",
                "",
                |r, _| r.w_col("kappa_hat"),
            ),
        ));
    }
    if let Some(f) = phase_figure(&format!("{title}: phase portrait"), runs) {
        figs.push((format!("{prefix}phase"), f));
    }
    let mut stems = Vec::new();
    for (stem, fig) in figs {
        plot::render(&dir.join(&stem), &fig)?;
        stems.push(stem);
    }
    Ok(stems)
}

/// Writes trajectory.csv, metrics.json and the figures of one run into a staged directory.
pub fn write_run(
    dir: &StagedDir,
    sc: &Scenario,
    data: &RunData,
    metrics: &MetricsJson,
    figures: bool,
) -> anyhow::Result<()> {
    output::write_csv(&dir.file("trajectory.csv"), data)?;
    output::write_json(&dir.file("metrics.json"), metrics)?;
    output::write_text(&dir.file("scenario.toml"), &sc.source.text)?;
    if figures {
        standard_figures(
            dir.path(),
            "",
            &format!("{} ({})", sc.name, data.label),
            &[data],
        )?;
    }
    Ok(())
}
