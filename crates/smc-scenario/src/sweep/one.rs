//! One run of a sweep: draw, build, simulate, summarize into a [`RunRow`].

use smc_core::{Controller, Plant};
use smc_sim::{Fault, StopReason};

use crate::build;
use crate::run;
use crate::spec::{IntegratorSpec, Mode, Scenario};

use super::draw::{apply, draw, Draw};
use super::table::{drawn_values, Columns, RunRow};
use super::wrap::NoisyController;
use crate::spec::SweepSpec;

/// The failure class of a fault (the part of `reason` before the colon).
pub fn fault_class(f: &Fault) -> &'static str {
    match f {
        Fault::NonFinite { .. } => "non-finite",
        Fault::Diverged { .. } => "diverged",
        Fault::StepUnderflow { .. } => "step-underflow",
        Fault::StepBudgetExhausted { .. } => "step-budget",
        Fault::WallBudgetExhausted { .. } => "wall-budget",
        Fault::Integrator { .. } => "integrator",
        Fault::Controller { .. } => "controller",
    }
}

fn noise_slot(sc: &Scenario) -> f64 {
    match (sc.simulation.mode, &sc.integrator) {
        (Mode::Sampled { ts }, _) => ts,
        (Mode::Continuous, IntegratorSpec::Euler { h } | IntegratorSpec::Rk4 { h }) => *h,
        (Mode::Continuous, IntegratorSpec::Dopri5(_)) => sc.simulation.dt_out,
    }
}

type Parts = (Box<dyn Plant<f64>>, Box<dyn Controller<f64>>);

/// Builds the truth plant (with mismatch, scaled d) and the controller (on the nominal model,
/// with measurement noise) of a draw.
pub fn build_parts(nominal: &Scenario, truth: &Scenario, d: &Draw) -> Result<Parts, String> {
    let controller = build::build(nominal)
        .map_err(|e| format!("build: {e}"))?
        .controller;
    let options = build::PlantOptions {
        frequency_scale: d.frequency_scale,
    };
    let plant = build::build_plant_with(truth, options).map_err(|e| format!("build: {e}"))?;
    let controller: Box<dyn Controller<f64>> = if d.noise_std > 0.0 {
        Box::new(NoisyController::new(
            controller,
            d.noise_std,
            d.noise_seed,
            noise_slot(nominal),
        ))
    } else {
        controller
    };
    Ok((plant, controller))
}

/// Simulates one draw: through the statically typed parts ([`build::typed`]) when the
/// scenario has one of their shapes and both the nominal and the truth scenario build, else
/// with the boxed parts of [`build_parts`]. `Err` is a build error (the row's reason).
/// Only the metrics are recorded ([`run::simulate_metrics`]), with the "stays below" time of
/// ‖z‖ at `success_norm`.
fn simulate_draw(
    nominal: &Scenario,
    truth: &Scenario,
    d: &Draw,
    opts: &smc_sim::SimOptions,
    success_norm: f64,
) -> Result<Result<(smc_sim::SimOutcome, Option<f64>), run::RunError>, String> {
    let options = build::PlantOptions {
        frequency_scale: d.frequency_scale,
    };
    let noise = (d.noise_std > 0.0).then(|| build::typed::Noise {
        std: d.noise_std,
        seed: d.noise_seed,
        slot: noise_slot(nominal),
    });
    // The boxed path also builds the nominal plant (and discards it): keep its check.
    if build::build_plant(nominal).is_ok() {
        let v = run::MetricsVisitor {
            sc: truth,
            opts,
            extra_z_eps: &[success_norm],
        };
        if let Ok(out) = build::typed::with_typed_parts(nominal, truth, options, noise, v) {
            return Ok(out.map(|(o, e)| (o, e[0].time)));
        }
    }
    let (plant, controller) = build_parts(nominal, truth, d)?;
    let out = run::simulate_metrics(truth, plant, controller, opts, &[success_norm]);
    Ok(out.map(|(o, e)| (o, e[0].time)))
}

/// Runs index `index` of the sweep with master seed `master`. Never fails: a run that cannot
/// be built or that stops on a fault is a row with `success = false` and its reason.
pub fn run_one(sc: &Scenario, spec: &SweepSpec, cols: &Columns, master: u64, index: u64) -> RunRow {
    let d = draw(sc, spec, master, index);
    let (nominal, truth) = apply(sc, &d);
    let mut row = RunRow {
        index,
        seed: d.seed,
        drawn: drawn_values(&d),
        success: false,
        metrics: vec![None; cols.metrics.len()],
        reason: String::new(),
    };
    let opts = run::sim_options(&truth);
    let (out, conv) = match simulate_draw(&nominal, &truth, &d, &opts, spec.success_norm) {
        Ok(Ok(o)) => o,
        Ok(Err(e)) => {
            row.reason = format!("setup: {}", crate::error_chain(&e));
            return row;
        }
        Err(e) => {
            row.reason = e;
            return row;
        }
    };
    let m = &out.metrics;
    let completed = out.stop.is_completed();
    let max_u = m.max_abs_u.iter().copied().fold(0.0, f64::max);
    let tv: f64 = m.total_variation_u.iter().sum();
    let mut vals: Vec<Option<f64>> = vec![
        Some(if completed { 1.0 } else { 0.0 }),
        Some(out.t_reached),
        m.reaching_time,
        conv,
        m.convergence_time_1e2,
        m.convergence_time_1e3,
        Some(m.iae),
        Some(m.ise),
        Some(m.itae),
        Some(max_u),
    ];
    vals.extend(m.max_abs_u.iter().map(|&x| Some(x)));
    vals.push(Some(tv));
    vals.extend(m.total_variation_u.iter().map(|&x| Some(x)));
    vals.extend([
        Some(m.control_energy),
        Some(m.final_norm_z),
        m.final_kappa_hat,
        Some(m.rhs_evals as f64),
        Some(m.accepted_steps as f64),
    ]);
    vals.resize(cols.metrics.len(), None);
    row.metrics = vals;
    match &out.stop {
        StopReason::Completed => {
            if conv.is_some() {
                row.success = true;
            } else {
                row.reason = format!(
                    "not-converged: ‖z‖ did not settle below {} by t = {} (‖z(T)‖ = {:e})",
                    spec.success_norm, out.t_reached, m.final_norm_z
                );
            }
        }
        StopReason::Fault(f) => row.reason = format!("{}: {f}", fault_class(f)),
        StopReason::Observer { t } => row.reason = format!("stopped: by observer at t = {t}"),
    }
    row
}

/// [`run_one`], with a panic inside a library part caught and turned into a failed row
/// (`panic: …`), so one bad draw cannot take the sweep down.
pub fn guarded_run(sc: &Scenario, spec: &SweepSpec, cols: &Columns, seed: u64, i: u64) -> RunRow {
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        run_one(sc, spec, cols, seed, i)
    }));
    r.unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| (*s).to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown payload".into());
        let d = draw(sc, spec, seed, i);
        RunRow {
            index: i,
            seed: d.seed,
            drawn: drawn_values(&d),
            success: false,
            metrics: vec![None; cols.metrics.len()],
            reason: format!("panic: {msg}"),
        }
    })
}
