//! The lane engine (`smc_batch`) as a sweep engine: many runs of one scenario advanced together
//! in SIMD lane groups, each row byte-identical to the scalar [`super::run_one`]'s.
//!
//! [`ineligible`] says why a scenario cannot use it (naming the key); [`run_batch`] runs a
//! batch of run indices and returns their rows. A run whose lane fails (non-finite, divergence,
//! a setup problem) is run again by the scalar [`super::guarded_run`], so that its row — the
//! fault's reason text included — is the scalar path's; successful lanes are not re-run.
//! Tuning code that needs many runs of one design calls [`run_batch`] directly.

use smc_batch::{
    Design, Horizon, LaneStatus, LawParams, PlantParams, SurfaceParams, Trajectory, Uncertainty,
};
use smc_plant::systems::{duffing, lorenz};

use crate::build;
use crate::run;
use crate::spec::{
    ControllerSpec, IntegratorSpec, JacobianKind, Mode, PlantSpec, Scenario, SurfaceSpec,
    SweepSpec, UncertaintySpec,
};

use super::draw::{apply, draw};
use super::one::guarded_run;
use super::table::{drawn_values, Columns, RunRow};

/// Which engine runs a sweep's runs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Engine {
    /// One run at a time through the run-time composed scalar path ([`super::run_one`]).
    #[default]
    Scalar,
    /// Lane groups of the `smc_batch` engine (where [`ineligible`] is `None`).
    Lanes,
}

impl std::str::FromStr for Engine {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "scalar" => Ok(Self::Scalar),
            "lanes" => Ok(Self::Lanes),
            _ => Err(format!(
                "unknown engine `{s}` (expected `scalar` or `lanes`)"
            )),
        }
    }
}

/// Runs per batch handed to the lane engine by a sweep (a multiple of every group width).
pub const BATCH: usize = 64;

/// Why the lane engine cannot run this scenario's sweep (`None`: it can): the dotted key and
/// what the engine covers.
pub fn ineligible(sc: &Scenario, spec: &SweepSpec) -> Option<String> {
    let no = |key: &str, what: String| Some(format!("key `{key}`: {what}"));
    if !matches!(sc.plant, PlantSpec::Lorenz(_) | PlantSpec::Duffing(_)) {
        return no(
            "plant.system",
            format!(
                "system = \"{}\"; the lane engine covers \"lorenz\" and \"duffing\"",
                sc.plant.name()
            ),
        );
    }
    if !matches!(sc.surface, SurfaceSpec::Nonlinear { .. }) {
        return no(
            "surface.kind",
            "the lane engine covers the nonlinear surface of eq. (9)".into(),
        );
    }
    if !matches!(sc.controller, ControllerSpec::PaperAsta { .. }) {
        return no(
            "controller.law",
            format!(
                "law = \"{}\"; the lane engine covers \"paper-asta\" (eq. 26–28)",
                sc.controller.law()
            ),
        );
    }
    if sc.actuator.is_some() {
        return no(
            "actuator",
            "the lane engine has no actuator saturation".into(),
        );
    }
    if !matches!(sc.integrator, IntegratorSpec::Rk4 { .. }) {
        return no(
            "integrator.kind",
            format!(
                "kind = \"{}\"; the lane engine integrates with \"rk4\"",
                sc.integrator.name()
            ),
        );
    }
    if !matches!(sc.simulation.mode, Mode::Continuous) || spec.ts.is_some() {
        return no(
            if spec.ts.is_some() {
                "sweep.ts"
            } else {
                "simulation.mode"
            },
            "the lane engine runs continuous-time control (no sample-and-hold)".into(),
        );
    }
    if spec.measurement_noise_std > 0.0 {
        return no(
            "sweep.measurement_noise_std",
            "the lane engine has no measurement noise".into(),
        );
    }
    None
}

fn column(m: &crate::spec::Mat) -> Vec<f64> {
    (0..m.rows).map(|i| m.get(i, 0)).collect()
}

/// The lane engine's design of a scenario (nominal model, surface, law, and ‖QB*‖, (QB*)⁻¹
/// as the scalar controller computes them).
pub fn design(sc: &Scenario) -> Result<Design, String> {
    let nominal = match &sc.plant {
        PlantSpec::Lorenz(p) => PlantParams::lorenz(p),
        PlantSpec::Duffing(p) => PlantParams::duffing(p),
        _ => return Err("not a lorenz or duffing plant".into()),
    };
    let SurfaceSpec::Nonlinear {
        upsilon,
        lambda,
        gamma,
        alpha,
        jacobian,
    } = &sc.surface
    else {
        return Err("not a nonlinear surface".into());
    };
    if upsilon.cols != 1 {
        return Err("n − m must be 1".into());
    }
    let ControllerSpec::PaperAsta { gains, safeguards } = &sc.controller else {
        return Err("not paper-asta".into());
    };
    let smc = build::build_smc(sc).map_err(|e| format!("build: {e}"))?;
    let qi = smc.qb_inverse();
    let m = qi.nrows();
    let identity = (0..m).all(|i| (0..m).all(|j| qi[(i, j)] == if i == j { 1.0 } else { 0.0 }));
    let qb_inverse = (!identity).then(|| {
        let mut v = Vec::with_capacity(m * m);
        for i in 0..m {
            for j in 0..m {
                v.push(qi[(i, j)]);
            }
        }
        v
    });
    Ok(Design {
        nominal,
        surface: SurfaceParams {
            upsilon: column(upsilon),
            lambda: column(lambda),
            gamma: column(gamma),
            alpha: *alpha,
            epsilon: smc_surface::DEFAULT_EPSILON,
            jacobian: match jacobian {
                JacobianKind::Exact => smc_surface::JacobianForm::Exact,
                JacobianKind::Paper => smc_surface::JacobianForm::Paper,
            },
        },
        law: LawParams {
            gains: *gains,
            safeguards: *safeguards,
            qb_norm: smc.qb_norm(),
            qb_inverse,
        },
    })
}

/// The truth plant's uncertainty as `build::build_plant_with` composes it (every term times
/// the scenario's scale).
fn uncertainty(truth: &Scenario) -> Uncertainty {
    let UncertaintySpec::Paper { scale: k } = truth.uncertainty else {
        return Uncertainty::None;
    };
    match truth.plant {
        PlantSpec::Lorenz(_) => {
            let d = lorenz::LorenzUncertaintyParams::default();
            let g = d.input_gain;
            Uncertainty::Lorenz(lorenz::LorenzUncertaintyParams {
                scale: k * d.scale,
                input_gain: [[k * g[0][0], k * g[0][1]], [k * g[1][0], k * g[1][1]]],
                ..d
            })
        }
        _ => {
            let d = duffing::DuffingUncertaintyParams::default();
            Uncertainty::Duffing(duffing::DuffingUncertaintyParams {
                amplitude: k * d.amplitude,
                sin_gain: k * d.sin_gain,
                product_gain: k * d.product_gain,
                input_gain: k * d.input_gain,
                ..d
            })
        }
    }
}

/// Runs the sweep indices `indices` (master seed `master`) with the lane engine; rows in the
/// order of `indices`, each equal to [`super::guarded_run`]'s row for that index.
///
/// # Errors
/// The reason of [`ineligible`], or the design that cannot be built.
pub fn run_batch(
    sc: &Scenario,
    spec: &SweepSpec,
    cols: &Columns,
    master: u64,
    indices: &[u64],
) -> Result<Vec<RunRow>, String> {
    if let Some(why) = ineligible(sc, spec) {
        return Err(why);
    }
    let design = design(sc)?;
    let IntegratorSpec::Rk4 { h } = sc.integrator else {
        return Err("not rk4".into());
    };
    let opts = run::sim_options(sc);
    let horizon = Horizon {
        t0: opts.t0,
        t_final: opts.t_final,
        dt_out: opts.dt_out,
        h,
        divergence_bound: opts.divergence_bound,
        reach_eps: opts.reach_eps,
        extra_eps: vec![spec.success_norm],
    };
    let draws: Vec<_> = indices.iter().map(|&i| draw(sc, spec, master, i)).collect();
    let trajs: Vec<Trajectory> = draws
        .iter()
        .map(|d| {
            let (nominal, truth) = apply(sc, d);
            let truth_params = match &truth.plant {
                PlantSpec::Lorenz(p) => PlantParams::lorenz(p),
                PlantSpec::Duffing(p) => PlantParams::duffing(p),
                _ => design.nominal,
            };
            let z = &nominal.simulation.initial_state;
            Trajectory {
                z0: d.z0.clone(),
                z1_initial_norm: smc_core::norm(&z[..z.len().min(1)]),
                truth: truth_params,
                uncertainty: uncertainty(&truth),
                time_scale: d.frequency_scale,
            }
        })
        .collect();
    let results = smc_batch::run(&design, &trajs, &horizon).map_err(|e| e.to_string())?;
    Ok(indices
        .iter()
        .zip(draws.iter().zip(results))
        .map(|(&i, (d, r))| match r.status {
            LaneStatus::Completed => {
                let m = &r.metrics;
                let conv = r.extra_convergence[0];
                let max_u = m.max_abs_u.iter().copied().fold(0.0, f64::max);
                let tv: f64 = m.total_variation_u.iter().sum();
                let mut vals: Vec<Option<f64>> = vec![
                    Some(1.0),
                    Some(r.t_reached),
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
                let (success, reason) = if conv.is_some() {
                    (true, String::new())
                } else {
                    (
                        false,
                        format!(
                            "not-converged: ‖z‖ did not settle below {} by t = {} (‖z(T)‖ = {:e})",
                            spec.success_norm, r.t_reached, m.final_norm_z
                        ),
                    )
                };
                RunRow {
                    index: i,
                    seed: d.seed,
                    drawn: drawn_values(d),
                    success,
                    metrics: vals,
                    reason,
                }
            }
            LaneStatus::Failed(_) => guarded_run(sc, spec, cols, master, i),
        })
        .collect())
}
