//! `[actuator]`, `[simulation]` and `[integrator]`.

use super::V;
use smc_integrate::DpOptions;

use crate::raw::{RawActuator, RawIntegrator, RawSimulation};
use crate::spec::{
    num, ActuatorSpec, Discretisation, IntegratorSpec, Mode, Scenario, ScenarioError,
    SimulationSpec, DEFAULT_DIVERGENCE_BOUND, DEFAULT_H, DEFAULT_OUTPUT_POINTS, MAX_FIXED_STEPS,
    MAX_RECORD_BYTES,
};

/// `[actuator]` (absent: no saturation, as in the paper).
pub(super) fn actuator(
    v: &V<'_>,
    raw: Option<RawActuator>,
) -> Result<Option<ActuatorSpec>, ScenarioError> {
    let actuator = match raw {
        None => None,
        Some(a) => Some(ActuatorSpec {
            u_max: v.positive("actuator.u_max", a.u_max)?,
            conditional_anti_windup: v.choice(
                "actuator.anti_windup",
                a.anti_windup.as_deref().unwrap_or("conditional"),
                &["conditional", "none"],
            )? == "conditional",
            freeze_adaptation: a.freeze_adaptation.unwrap_or(true),
        }),
    };
    Ok(actuator)
}

/// `[simulation]`: horizon, output grid, mode and z(0) of length n.
pub(super) fn simulation(
    v: &V<'_>,
    sim: RawSimulation,
    n: usize,
) -> Result<SimulationSpec, ScenarioError> {
    let t_final = v.positive("simulation.t_final", sim.t_final)?;
    let dt_out = v.opt_positive(
        "simulation.dt_out",
        sim.dt_out,
        t_final / DEFAULT_OUTPUT_POINTS,
    )?;
    if dt_out > t_final {
        return Err(v.src.invalid(
            "simulation.dt_out",
            format!("must be <= t_final = {t_final}, got {dt_out}"),
        ));
    }
    let mode_s = v.choice(
        "simulation.mode",
        sim.mode.as_deref().unwrap_or("continuous"),
        &["continuous", "sampled"],
    )?;
    let mode = match (mode_s, sim.ts) {
        ("sampled", Some(ts)) => {
            let ts = v.positive("simulation.ts", ts)?;
            if ts > t_final {
                return Err(v.src.invalid(
                    "simulation.ts",
                    format!("must be <= t_final = {t_final}, got {ts}"),
                ));
            }
            Mode::Sampled { ts }
        }
        ("sampled", None) => {
            return Err(v.src.invalid(
                "simulation",
                "missing key `ts` (sample period) for mode = \"sampled\"",
            ))
        }
        (_, Some(_)) => {
            return Err(v
                .src
                .invalid("simulation.ts", "only used with mode = \"sampled\""))
        }
        (_, None) => Mode::Continuous,
    };
    if sim.initial_state.len() != n {
        return Err(v.src.invalid(
            "simulation.initial_state",
            format!(
                "expected {n} entries (the plant has n = {n} states), got {}",
                sim.initial_state.len()
            ),
        ));
    }
    for (i, &x) in sim.initial_state.iter().enumerate() {
        v.finite(&format!("simulation.initial_state[{i}]"), x)?;
    }
    let divergence_bound = v.opt_positive(
        "simulation.divergence_bound",
        sim.divergence_bound,
        DEFAULT_DIVERGENCE_BOUND,
    )?;
    let discretisation = match v.choice(
        "simulation.discretisation",
        sim.discretisation.as_deref().unwrap_or("explicit"),
        &["explicit", "implicit"],
    )? {
        "implicit" => {
            if mode == Mode::Continuous {
                return Err(v.src.invalid(
                    "simulation.discretisation",
                    "\"implicit\" needs mode = \"sampled\" (it discretises the law over the \
                     sample period ts)",
                ));
            }
            Discretisation::Implicit
        }
        _ => Discretisation::Explicit,
    };
    let simulation = SimulationSpec {
        mode,
        t_final,
        dt_out,
        initial_state: sim.initial_state,
        divergence_bound,
        discretisation,
    };
    Ok(simulation)
}

/// and sample period.
pub(super) fn integrator(
    v: &V<'_>,
    raw: Option<RawIntegrator>,
    simulation: &SimulationSpec,
) -> Result<IntegratorSpec, ScenarioError> {
    let integrator = match raw {
        None => IntegratorSpec::Rk4 { h: DEFAULT_H },
        Some(RawIntegrator::Euler { h }) => IntegratorSpec::Euler {
            h: fixed_step(v, h, simulation)?,
        },
        Some(RawIntegrator::Rk4 { h }) => IntegratorSpec::Rk4 {
            h: fixed_step(v, h, simulation)?,
        },
        Some(RawIntegrator::Dopri5 {
            rtol,
            atol,
            h0,
            h_min,
            h_max,
            max_steps,
        }) => {
            let h_min = v.opt_positive("integrator.h_min", h_min, 1e-12)?;
            let h_max = v.opt_positive("integrator.h_max", h_max, simulation.dt_out)?;
            if h_min > h_max {
                return Err(v.src.invalid(
                    "integrator.h_min",
                    format!("must be <= h_max = {h_max}, got {h_min}"),
                ));
            }
            let h0 = match h0 {
                Some(h) => {
                    let h = v.positive("integrator.h0", h)?;
                    if h < h_min || h > h_max {
                        return Err(v.src.invalid(
                            "integrator.h0",
                            format!(
                                "must lie in [h_min, h_max] = [{}, {}], got {}",
                                num(h_min),
                                num(h_max),
                                num(h)
                            ),
                        ));
                    }
                    Some(h)
                }
                None => None,
            };
            let max_steps = max_steps.unwrap_or(10_000_000);
            if max_steps == 0 {
                return Err(v.src.invalid("integrator.max_steps", "must be >= 1, got 0"));
            }
            IntegratorSpec::Dopri5(DpOptions {
                rtol: v.opt_positive("integrator.rtol", rtol, 1e-6)?,
                atol: v.opt_positive("integrator.atol", atol, 1e-9)?,
                h_init: h0.unwrap_or(0.0),
                h_min,
                h_max,
                max_steps,
            })
        }
    };
    Ok(integrator)
}

fn fixed_step(v: &V<'_>, h: f64, sim: &SimulationSpec) -> Result<f64, ScenarioError> {
    let h = v.positive("integrator.h", h)?;
    if h > sim.dt_out {
        return Err(v.src.invalid(
            "integrator.h",
            format!("must be <= simulation.dt_out = {}, got {h}", sim.dt_out),
        ));
    }
    Ok(h)
}

/// The key of the integrator's step in messages, and how to name it: `integrator.h` when the
/// file has an `[integrator]` table, else the default the scenario runs with.
fn step_key(sc: &Scenario) -> (&'static str, String) {
    let given = crate::locate::locate(&sc.source.text, "integrator").is_some();
    if given {
        ("integrator.h", String::new())
    } else {
        (
            "integrator",
            format!(" (the default integrator: rk4, h = {DEFAULT_H}; add an [integrator] table)"),
        )
    }
}

/// Accepted input must be able to finish: the output grid, the record's memory, the number of
/// fixed steps and of samples are bounded, for the values given and for the defaults alike,
/// and again after a `--t-final` override (`t_key` is where a horizon problem is reported).
pub(crate) fn check_budget(sc: &Scenario, t_key: &str) -> Result<(), ScenarioError> {
    let sim = &sc.simulation;
    let (t_final, dt_out) = (sim.t_final, sim.dt_out);
    let grid_key = if t_key == "simulation.t_final" {
        t_key
    } else {
        "simulation.dt_out"
    };
    // The simulator's own limit on the output grid (smc_sim::SimOptions::max_grid_points).
    if let Err(smc_sim::ConfigError::GridTooLarge { points, max }) =
        smc_sim::SimOptions::new(0.0, t_final, dt_out).validate()
    {
        return Err(sc.source.invalid(
            grid_key,
            format!(
                "t_final/dt_out = {}/{} needs {points} output points, more than the maximum {max}: use a larger dt_out",
                num(t_final),
                num(dt_out)
            ),
        ));
    }
    // The record holds every grid point: t, z (n), u (m), s (m) and at most m + 1 controller
    // memory components, 8 bytes each.
    let points = (t_final / dt_out).ceil() + 1.0;
    let width = (1 + sc.n + 3 * sc.m + 1) as f64;
    let bytes = points * width * 8.0;
    if bytes > MAX_RECORD_BYTES as f64 {
        return Err(sc.source.invalid(
            grid_key,
            format!(
                "the record of {points:e} output points × {width} columns needs {bytes:.3e} bytes, more than the maximum {MAX_RECORD_BYTES:e}: use a larger dt_out"
            ),
        ));
    }
    let (h_key, default_note) = step_key(sc);
    if let Some(h) = sc.integrator.fixed_step() {
        let steps = t_final / h;
        if steps > MAX_FIXED_STEPS {
            let key = if t_key == "simulation.t_final" {
                t_key
            } else {
                h_key
            };
            return Err(sc.source.invalid(
                key,
                format!(
                    "t_final/h = {}/{} = {steps:e} steps, more than the maximum {MAX_FIXED_STEPS:e}: use a larger h{default_note}",
                    num(t_final),
                    num(h)
                ),
            ));
        }
        if let Mode::Sampled { ts } = sim.mode {
            let ratio = ts / h;
            if ratio.round() < 1.0 || (ratio - ratio.round()).abs() > 1e-6 * ratio.max(1.0) {
                return Err(sc.source.invalid(
                    h_key,
                    format!(
                        "sampled mode needs ts/h to be an integer >= 1, got ts = {}, h = {} (ratio {}){default_note}",
                        num(ts),
                        num(h),
                        num(ratio)
                    ),
                ));
            }
        }
    }
    if let Mode::Sampled { ts } = sim.mode {
        let samples = t_final / ts;
        if samples > MAX_FIXED_STEPS {
            let key = if t_key == "simulation.t_final" {
                t_key
            } else {
                "simulation.ts"
            };
            return Err(sc.source.invalid(
                key,
                format!(
                    "t_final/ts = {}/{} = {samples:e} samples, more than the maximum {MAX_FIXED_STEPS:e}: use a larger ts",
                    num(t_final),
                    num(ts)
                ),
            ));
        }
    }
    Ok(())
}
