//! Running a scenario: simulation with the chosen integrator, progress bar, metrics, and the
//! `run` command's outputs (CSV, JSON, figures).

use std::path::Path;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use smc_core::{Controller, Plant};
use smc_scenario::run::{RunError, RunSummary};
use smc_scenario::Scenario;
use smc_sim::{SimOptions, SimOutcome};

use crate::output::{self, StagedDir, Trajectory};
use crate::plot::{self, Figure, Panel, Series};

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

/// [`smc_scenario::run::simulate_built`] (typed parts for the common shapes, else the boxed
/// parts of `built`) behind a progress bar.
pub fn simulate_built(
    sc: &Scenario,
    built: smc_scenario::build::Built,
    opts: &SimOptions,
    progress: &mut Progress,
) -> Result<SimOutcome, RunError> {
    let out = smc_scenario::run::simulate_built(sc, built, opts, &mut |t| progress.update(t));
    progress.finish();
    out
}

/// Time-series figure of several runs: one panel per component.
pub fn time_figure(
    title: &str,
    runs: &[&Trajectory],
    comps: usize,
    sym: &str,
    unit: &str,
    get: impl Fn(&Trajectory, usize) -> Option<Vec<f64>>,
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
                        x: r.t().to_vec(),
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
pub fn phase_figure(title: &str, runs: &[&Trajectory]) -> Option<Figure> {
    let n = runs.first()?.n();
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
    runs: &[&Trajectory],
) -> Result<Vec<String>, plot::PlotError> {
    let Some(first) = runs.first() else {
        return Ok(Vec::new());
    };
    let (n, m) = (first.n(), first.m());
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
    data: &Trajectory,
    metrics: &RunSummary,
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
