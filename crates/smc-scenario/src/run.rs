//! Running a built scenario: the simulator options it implies and one simulation with the
//! scenario's integrator. Progress is reported through a caller-supplied callback, so a
//! command-line bar, a GUI or nothing at all can watch the run.

use smc_core::{Controller, Plant};
use smc_sim::metrics::SettleTime;
use smc_sim::{Flow, Metrics, SimOptions, SimOutcome, Simulation, StopReason};

use crate::spec::{Mode, Scenario};

/// Human-readable stop reason (the `status` of `metrics.json`).
pub fn status_text(stop: &StopReason) -> String {
    match stop {
        StopReason::Completed => "completed".into(),
        StopReason::Fault(f) => format!("fault: {f}"),
        StopReason::Observer { t } => format!("stopped by observer at t = {t}"),
    }
}

/// Simulator options of a scenario (with `t_final` as given). In sampled mode a fixed-step
/// integrator takes `round(ts/h)` sub-steps per sample, Dormand–Prince one adaptive segment.
pub fn sim_options(sc: &Scenario) -> SimOptions {
    let s = &sc.simulation;
    let mut o = SimOptions::new(0.0, s.t_final, s.dt_out);
    o.divergence_bound = s.divergence_bound;
    o.mode = match s.mode {
        Mode::Continuous => smc_sim::Mode::Continuous,
        Mode::Sampled { ts } => smc_sim::Mode::Sampled {
            ts,
            substeps: sc.integrator.substeps_per_sample(ts),
        },
    };
    o
}

/// Errors of a run that are not bad input.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The simulator rejected the configuration.
    #[error("simulation setup")]
    Config(#[from] smc_sim::ConfigError),
    /// The integrator rejected its parameters.
    #[error("integrator")]
    Integrator(#[from] smc_integrate::IntegrateError),
}

/// The scenario's stepper for a loop of ODE dimension `dim`, bound to `$st` in `$body`: for
/// RK4 and `dim == $d` (a dimension known at compile time, 0 for none) the fixed-size
/// [`smc_integrate::Rk4Fixed`] (the same bits as [`smc_integrate::Rk4`], straight-line stage
/// code), else the run-time [`smc_integrate::AnyStepper`].
macro_rules! with_stepper {
    ($d:expr, $sc:expr, $dim:expr, |$st:ident| $body:expr) => {{
        match $sc.integrator {
            smc_integrate::StepperConfig::Rk4 { h } if $d > 0 && $dim == $d => {
                let mut $st = smc_integrate::Rk4Fixed::<{ $d }>::new(h)?;
                $body
            }
            _ => {
                let mut $st = $sc.integrator.build($dim)?;
                $body
            }
        }
    }};
}

/// Runs any plant/controller pair from `sc.simulation.initial_state` with the scenario's
/// integrator and `opts`; `progress` is called with the simulated time at every output-grid
/// sample.
pub fn simulate<P: Plant<f64>, C: Controller<f64>>(
    sc: &Scenario,
    plant: P,
    controller: C,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimOutcome, RunError> {
    simulate_dim::<0, P, C>(sc, plant, controller, opts, progress)
}

/// [`simulate`] for a loop whose ODE dimension is `D` when known at compile time (0: not
/// known): RK4 then runs on [`smc_integrate::Rk4Fixed`].
fn simulate_dim<const D: usize, P: Plant<f64>, C: Controller<f64>>(
    sc: &Scenario,
    plant: P,
    controller: C,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimOutcome, RunError> {
    let mut sim = Simulation::new(plant, controller, opts)?;
    let dim = sim.ode_dim();
    let z0 = sc.simulation.initial_state.clone();
    let mut obs = |s: &smc_sim::Sample<'_>| {
        progress(s.t);
        Flow::Continue
    };
    if let (Some(fo), smc_integrate::StepperConfig::Dopri5(dpo)) = (&sc.sliding, &sc.integrator) {
        // integrator.sliding = "filippov": event-located Dormand–Prince through the sliding mode
        let mut dp = smc_integrate::DormandPrince::new(*dpo, dim)?.with_dense_output(true);
        return Ok(sim.run_filippov(&mut dp, &z0, fo, Some(&mut obs))?);
    }
    with_stepper!(D, sc, dim, |stepper| Ok(sim.run_with_observer(
        &mut stepper,
        &z0,
        &mut obs
    )?))
}

/// As [`simulate`] without progress, but recording only the metrics
/// ([`Simulation::run_metrics_only`]: the outcome's record is empty, its metrics are the same
/// bit for bit); also returns the "stays below" times of ‖z‖ at `extra_z_eps`. What a sweep
/// runs.
pub fn simulate_metrics<P: Plant<f64>, C: Controller<f64>>(
    sc: &Scenario,
    plant: P,
    controller: C,
    opts: &SimOptions,
    extra_z_eps: &[f64],
) -> Result<(SimOutcome, Vec<SettleTime>), RunError> {
    simulate_metrics_dim::<0, P, C>(sc, plant, controller, opts, extra_z_eps)
}

/// [`simulate_metrics`] with the compile-time ODE dimension `D` of [`simulate_dim`].
fn simulate_metrics_dim<const D: usize, P: Plant<f64>, C: Controller<f64>>(
    sc: &Scenario,
    plant: P,
    controller: C,
    opts: &SimOptions,
    extra_z_eps: &[f64],
) -> Result<(SimOutcome, Vec<SettleTime>), RunError> {
    let mut sim = Simulation::new(plant, controller, opts)?;
    let dim = sim.ode_dim();
    let z0 = sc.simulation.initial_state.clone();
    if let (Some(fo), smc_integrate::StepperConfig::Dopri5(dpo)) = (&sc.sliding, &sc.integrator) {
        // the event-located loop of `simulate`, with the metrics computed on the fly
        // (Simulation::run_filippov_metrics_only: the same metrics, events included)
        let mut dp = smc_integrate::DormandPrince::new(*dpo, dim)?.with_dense_output(true);
        return Ok(sim.run_filippov_metrics_only(&mut dp, &z0, fo, None, extra_z_eps)?);
    }
    with_stepper!(D, sc, dim, |stepper| Ok(sim.run_metrics_only(
        &mut stepper,
        &z0,
        None,
        extra_z_eps
    )?))
}

/// The visitor of [`simulate_built`]: runs the typed parts with [`simulate`].
pub(crate) struct SimulateVisitor<'a, 'p> {
    pub(crate) sc: &'a Scenario,
    pub(crate) opts: &'a SimOptions,
    pub(crate) progress: &'p mut dyn FnMut(f64),
}

impl crate::build::typed::PartsVisitor for SimulateVisitor<'_, '_> {
    type Output = Result<SimOutcome, RunError>;
    fn visit<const D: usize, P: Plant<f64>, C: Controller<f64>>(
        self,
        plant: P,
        controller: C,
    ) -> Self::Output {
        simulate_dim::<D, P, C>(self.sc, plant, controller, self.opts, self.progress)
    }
}

/// The visitor of the sweep: runs the typed parts with [`simulate_metrics`].
pub(crate) struct MetricsVisitor<'a> {
    pub(crate) sc: &'a Scenario,
    pub(crate) opts: &'a SimOptions,
    pub(crate) extra_z_eps: &'a [f64],
}

impl crate::build::typed::PartsVisitor for MetricsVisitor<'_> {
    type Output = Result<(SimOutcome, Vec<SettleTime>), RunError>;
    fn visit<const D: usize, P: Plant<f64>, C: Controller<f64>>(
        self,
        plant: P,
        controller: C,
    ) -> Self::Output {
        simulate_metrics_dim::<D, P, C>(self.sc, plant, controller, self.opts, self.extra_z_eps)
    }
}

/// Runs the scenario `sc` whose parts `built` were built from it ([`crate::build::build`]):
/// through the statically typed parts of [`crate::build::typed`] when the scenario has one of
/// their shapes (the same results, bit for bit, at the speed of a hand-composed loop), else
/// with the boxed parts of `built`. `progress` as for [`simulate`].
pub fn simulate_built(
    sc: &Scenario,
    built: crate::build::Built,
    opts: &SimOptions,
    progress: &mut dyn FnMut(f64),
) -> Result<SimOutcome, RunError> {
    let v = SimulateVisitor { sc, opts, progress };
    match crate::build::typed::with_typed_parts(sc, sc, Default::default(), None, v) {
        Ok(out) => out,
        Err(v) => simulate(sc, built.plant, built.controller, opts, v.progress),
    }
}

/// One run's `metrics.json`: which scenario, law and integrator, how the run ended, and
/// [`smc_sim::Metrics`] (serialised with its own keys, flattened into the same object).
#[derive(Clone, Debug, serde::Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Control law (the file's `controller.law`).
    pub controller: String,
    /// Integrator (`euler`, `rk4`, `dopri5`).
    pub integrator: String,
    /// "completed" or a description of the fault that stopped the run ([`status_text`]).
    pub status: String,
    /// Time reached (s).
    pub t_final: f64,
    /// The simulator's metrics.
    #[serde(flatten)]
    pub metrics: Metrics,
}

impl RunSummary {
    /// The summary of an outcome of `sc` run with law `law`.
    pub fn new(sc: &Scenario, law: &str, out: &SimOutcome) -> Self {
        Self {
            scenario: sc.name.clone(),
            controller: law.to_string(),
            integrator: sc.integrator.name().to_string(),
            status: status_text(&out.stop),
            t_final: out.t_reached,
            metrics: out.metrics.clone(),
        }
    }

    /// The convergence entry of ‖z‖ at ε (None if the simulator did not compute that ε).
    pub fn convergence_at(&self, eps: f64) -> Option<&SettleTime> {
        self.metrics.convergence.iter().find(|c| c.eps == eps)
    }
}
