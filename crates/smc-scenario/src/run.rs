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
    let mut stepper = sc.integrator.build(dim)?;
    let out = sim.run_with_observer(&mut stepper, &z0, &mut obs)?;
    Ok(out)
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
