//! Running a built scenario: the simulator options it implies and one simulation with the
//! scenario's integrator. Progress is reported through a caller-supplied callback, so a
//! command-line bar, a GUI or nothing at all can watch the run.

use smc_core::{Controller, Plant};
use smc_integrate::{DormandPrince, DpOptions, Euler, Rk4};
use smc_sim::{Flow, SimOptions, SimOutcome, Simulation, StopReason};

use crate::spec::{IntegratorSpec, Mode, Scenario};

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
        Mode::Sampled { ts } => {
            let substeps = match sc.integrator {
                IntegratorSpec::Euler { h } | IntegratorSpec::Rk4 { h } => {
                    ((ts / h).round() as usize).max(1)
                }
                IntegratorSpec::Dopri5 { .. } => 1,
            };
            smc_sim::Mode::Sampled { ts, substeps }
        }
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
    let out = match &sc.integrator {
        IntegratorSpec::Euler { h } => {
            sim.run_with_observer(&mut Euler::new(*h, dim)?, &z0, &mut obs)?
        }
        IntegratorSpec::Rk4 { h } => {
            sim.run_with_observer(&mut Rk4::new(*h, dim)?, &z0, &mut obs)?
        }
        IntegratorSpec::Dopri5 {
            rtol,
            atol,
            h0,
            h_min,
            h_max,
            max_steps,
        } => {
            let o = DpOptions {
                rtol: *rtol,
                atol: *atol,
                h_init: h0.unwrap_or(0.0),
                h_min: *h_min,
                h_max: *h_max,
                max_steps: *max_steps,
            };
            sim.run_with_observer(&mut DormandPrince::new(o, dim)?, &z0, &mut obs)?
        }
    };
    Ok(out)
}
