//! `[plant]` and `[uncertainty]`.

use super::V;
use crate::raw::{RawPlant, RawUncertainty};
use smc_plant::systems::{chen, duffing, hyper_rossler, lorenz, manipulator, quadrotor};
use smc_plant::PlantError;

use crate::spec::{Mat, Nonlinearity, PlantSpec, RegularTransform, ScenarioError, UncertaintySpec};
use nalgebra::DMatrix;
use smc_linalg::{RegularForm, REGULAR_FORM_CONDITION_LIMIT};

/// Largest state dimension of `system = "external"` (beyond it the controller's design-time
/// matrices would not fit in memory anyway).
pub const MAX_EXTERNAL_STATES: usize = 10_000;

/// `[plant]`: the named system's parameters (defaults: the published values) or (A, B).
pub(super) fn plant(v: &V<'_>, raw: RawPlant) -> Result<PlantSpec, ScenarioError> {
    let plant = match raw {
        RawPlant::Duffing { c1, c2, l, omega } => {
            let d = duffing::DuffingParams::default();
            PlantSpec::Duffing(duffing::DuffingParams {
                c1: v.opt_finite("plant.c1", c1, d.c1)?,
                c2: v.opt_finite("plant.c2", c2, d.c2)?,
                l: v.opt_finite("plant.l", l, d.l)?,
                omega: v.opt_finite("plant.omega", omega, d.omega)?,
                ..d
            })
        }
        RawPlant::Lorenz { a, b, c } => {
            let d = lorenz::LorenzParams::default();
            PlantSpec::Lorenz(lorenz::LorenzParams {
                a: v.opt_finite("plant.a", a, d.a)?,
                b: v.opt_finite("plant.b", b, d.b)?,
                c: v.opt_finite("plant.c", c, d.c)?,
                ..d
            })
        }
        RawPlant::Chen { a, b, c } => {
            let d = chen::ChenParams::default();
            PlantSpec::Chen(chen::ChenParams {
                a: v.opt_finite("plant.a", a, d.a)?,
                b: v.opt_finite("plant.b", b, d.b)?,
                c: v.opt_finite("plant.c", c, d.c)?,
                ..d
            })
        }
        RawPlant::HyperRossler { a, b, c, d } => {
            let p = hyper_rossler::HyperRosslerParams::default();
            PlantSpec::HyperRossler(hyper_rossler::HyperRosslerParams {
                a: v.opt_finite("plant.a", a, p.a)?,
                b: v.opt_finite("plant.b", b, p.b)?,
                c: v.opt_finite("plant.c", c, p.c)?,
                d: v.opt_finite("plant.d", d, p.d)?,
                ..p
            })
        }
        RawPlant::Manipulator {
            m1,
            m2,
            l1,
            l2,
            lc1,
            lc2,
            i1,
            i2,
            gravity,
            payload,
        } => {
            let d = manipulator::ManipulatorParams::default();
            let p = manipulator::ManipulatorParams {
                mass: [
                    v.opt_finite("plant.m1", m1, d.mass[0])?,
                    v.opt_finite("plant.m2", m2, d.mass[1])?,
                ],
                length: [
                    v.opt_finite("plant.l1", l1, d.length[0])?,
                    v.opt_finite("plant.l2", l2, d.length[1])?,
                ],
                com: [
                    v.opt_finite("plant.lc1", lc1, d.com[0])?,
                    v.opt_finite("plant.lc2", lc2, d.com[1])?,
                ],
                inertia: [
                    v.opt_finite("plant.i1", i1, d.inertia[0])?,
                    v.opt_finite("plant.i2", i2, d.inertia[1])?,
                ],
                gravity: v.opt_finite("plant.gravity", gravity, d.gravity)?,
                payload: v.opt_finite("plant.payload", payload, d.payload)?,
                ..d
            };
            p.validate().map_err(|e| {
                let key = match &e {
                    PlantError::InvalidParameter { name, .. } => match *name {
                        "mass[0]" => "plant.m1",
                        "mass[1]" => "plant.m2",
                        "length[0]" => "plant.l1",
                        "length[1]" => "plant.l2",
                        "com[0]" => "plant.lc1",
                        "com[1]" => "plant.lc2",
                        "inertia[0]" => "plant.i1",
                        "inertia[1]" => "plant.i2",
                        "payload" => "plant.payload",
                        _ => "plant",
                    },
                    _ => "plant",
                };
                v.src.rejected(key, e)
            })?;
            PlantSpec::Manipulator(p)
        }
        RawPlant::Quadrotor {
            jx,
            jy,
            jz,
            min_cos_pitch,
        } => {
            let d = quadrotor::QuadrotorParams::default();
            let p = quadrotor::QuadrotorParams {
                inertia: [
                    v.opt_finite("plant.jx", jx, d.inertia[0])?,
                    v.opt_finite("plant.jy", jy, d.inertia[1])?,
                    v.opt_finite("plant.jz", jz, d.inertia[2])?,
                ],
                min_cos_pitch: v.opt_finite(
                    "plant.min_cos_pitch",
                    min_cos_pitch,
                    d.min_cos_pitch,
                )?,
                ..d
            };
            p.validate().map_err(|e| {
                let key = match &e {
                    PlantError::InvalidParameter { name, .. } => match *name {
                        "inertia[0]" => "plant.jx",
                        "inertia[1]" => "plant.jy",
                        "inertia[2]" => "plant.jz",
                        "min_cos_pitch" => "plant.min_cos_pitch",
                        _ => "plant",
                    },
                    _ => "plant",
                };
                v.src.rejected(key, e)
            })?;
            PlantSpec::Quadrotor(p)
        }
        RawPlant::External { n, m } => {
            if n > MAX_EXTERNAL_STATES {
                return Err(v.src.invalid(
                    "plant.n",
                    format!("must be <= {MAX_EXTERNAL_STATES}, got {n}"),
                ));
            }
            if m == 0 || m >= n {
                return Err(v
                    .src
                    .invalid("plant.m", format!("need 1 <= m < n = {n} inputs, got {m}")));
            }
            PlantSpec::External { n, m }
        }
        RawPlant::Linear {
            a,
            b,
            nonlinearity,
            f,
            params,
            truth_params,
        } => {
            let am = v.matrix("plant.a", &a, None, None)?;
            if am.rows != am.cols {
                return Err(v.src.invalid(
                    "plant.a",
                    format!("A must be square, got {}×{}", am.rows, am.cols),
                ));
            }
            let n = am.rows;
            let bm = v.matrix("plant.b", &b, Some(n), None)?;
            if bm.cols >= n {
                return Err(v.src.invalid(
                    "plant.b",
                    format!(
                        "B is {}×{}: need fewer inputs than states (m < n)",
                        bm.rows, bm.cols
                    ),
                ));
            }
            let nl = match v.choice(
                "plant.nonlinearity",
                nonlinearity.as_deref().unwrap_or("none"),
                &["none", "lorenz"],
            )? {
                "lorenz" => {
                    if n != 3 || bm.cols != 2 {
                        return Err(v.src.invalid(
                            "plant.nonlinearity",
                            format!(
                                "\"lorenz\" (f = [−z1 z3, z1 z2]) needs n = 3 and m = 2, got n = {n}, m = {}",
                                bm.cols
                            ),
                        ));
                    }
                    Nonlinearity::Lorenz
                }
                _ => Nonlinearity::None,
            };
            let named = (nl == Nonlinearity::Lorenz).then_some("lorenz");
            let nl = match super::custom::linear_expressions(
                v,
                (n, bm.cols),
                f,
                params,
                truth_params,
                named,
            )? {
                Some(e) => Nonlinearity::Expression(Box::new(e)),
                None => nl,
            };
            let k = n - bm.cols;
            if bm.data[..k * bm.cols].iter().all(|&x| x == 0.0) {
                // Already [0; B2]: the matrices are used as given (z = x), as before.
                PlantSpec::Linear {
                    a: am,
                    b: bm,
                    nonlinearity: nl,
                    transform: None,
                }
            } else {
                let (a_star, b_star, t) = regular_form(v, am, bm)?;
                PlantSpec::Linear {
                    a: a_star,
                    b: b_star,
                    nonlinearity: nl,
                    transform: Some(Box::new(t)),
                }
            }
        }
        RawPlant::Custom {
            drift,
            b2,
            inputs,
            params,
            truth_params,
        } => super::custom::custom(v, drift, b2, inputs, params, truth_params)?,
    };
    Ok(plant)
}

fn to_mat(m: &DMatrix<f64>) -> Mat {
    let mut data = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        data.extend(m.row(i).iter().copied());
    }
    Mat {
        rows: m.nrows(),
        cols: m.ncols(),
        data,
    }
}

/// The regular form (eq. 4–8) of a file's (A, B) whose B is not `[0; B2]`: (A*, B*, the
/// transform). B must have full column rank (Assumption 2, reported at `plant.b`) and a
/// condition number at most [`REGULAR_FORM_CONDITION_LIMIT`] (past it T and A* lose more than
/// half the digits; also `plant.b`).
fn regular_form(v: &V<'_>, a: Mat, b: Mat) -> Result<(Mat, Mat, RegularTransform), ScenarioError> {
    let (ad, bd) = (
        DMatrix::from_row_slice(a.rows, a.cols, &a.data),
        DMatrix::from_row_slice(b.rows, b.cols, &b.data),
    );
    let rf = RegularForm::new(&ad, &bd).map_err(|e| {
        v.src.rejected_in(
            "plant.b",
            "B is not of the form [0; B2] and cannot be brought to regular form (eq. 4–8)",
            e,
        )
    })?;
    let cond = rf.input_condition();
    if !rf.is_well_conditioned() {
        return Err(v.src.invalid(
            "plant.b",
            format!(
                "cond₂(B) = {cond:.3e} exceeds {REGULAR_FORM_CONDITION_LIMIT:.3e}: the regular-form \
                 transform T (eq. 4) would carry relative errors up to ε·cond(B) ≈ {:.1e}; rescale \
                 the inputs or merge nearly dependent columns of B",
                f64::EPSILON * cond
            ),
        ));
    }
    let t = RegularTransform {
        t: to_mat(rf.t()),
        t_inv: to_mat(rf.t_inv()),
        input_condition: cond,
        structure_residual: rf.structure_residual(),
        inverse_residual: rf.inverse_residual(),
        a_x: a,
        b_x: b,
    };
    Ok((to_mat(rf.a_star()), to_mat(rf.b_star()), t))
}

/// `[uncertainty]` (absent: d = 0).
pub(super) fn uncertainty(
    v: &V<'_>,
    raw: Option<RawUncertainty>,
    plant: &PlantSpec,
) -> Result<UncertaintySpec, ScenarioError> {
    let uncertainty = match raw {
        None => UncertaintySpec::None,
        Some(u) => {
            let kind = v.choice(
                "uncertainty.kind",
                &u.kind,
                &["paper", "builtin", "expression", "none"],
            )?;
            let scale = v.opt_finite("uncertainty.scale", u.scale, 1.0)?;
            if kind != "expression" && u.d.is_some() {
                return Err(v.src.invalid(
                    "uncertainty.d",
                    "expressions for d are read only with kind = \"expression\"",
                ));
            }
            if kind != "expression" && kind != "none" && matches!(plant, PlantSpec::Custom(_)) {
                return Err(v.src.invalid(
                    "uncertainty.kind",
                    "a custom plant has no built-in uncertainty: use \"expression\" (with `d`) or \"none\"",
                ));
            }
            match kind {
                "expression" => {
                    let d = super::custom::uncertainty_expressions(v, u.d, plant)?;
                    return Ok(UncertaintySpec::Expression { d, scale });
                }
                "paper" | "builtin" => {
                    let paper_system =
                        matches!(plant, PlantSpec::Duffing { .. } | PlantSpec::Lorenz { .. });
                    if kind == "paper" && !paper_system {
                        return Err(v.src.invalid(
                            "uncertainty.kind",
                            "\"paper\" uncertainty exists only for the paper's systems (duffing, lorenz); use \"builtin\" for chen, hyper-rossler, manipulator and quadrotor",
                        ));
                    }
                    if matches!(plant, PlantSpec::Linear { .. } | PlantSpec::External { .. }) {
                        return Err(v.src.invalid(
                            "uncertainty.kind",
                            "a plant given by matrices or supplied by the caller has no built-in uncertainty (use \"expression\" with `d` for a linear plant, or \"none\")",
                        ));
                    }
                    if matches!(plant, PlantSpec::Manipulator(_)) && scale < 0.0 {
                        return Err(v.src.invalid(
                            "uncertainty.scale",
                            format!("must be >= 0 for the manipulator (it scales a payload mass and friction coefficients), got {scale}"),
                        ));
                    }
                    if let PlantSpec::Quadrotor(_) = plant {
                        let eps = quadrotor::QuadrotorUncertaintyParams::default().inertia_error;
                        if eps.iter().any(|e| !(1.0 + scale * e > 0.0)) {
                            return Err(v.src.invalid(
                                "uncertainty.scale",
                                format!("the truth inertia J (1 + scale·{eps:?}) must stay positive, got scale = {scale}"),
                            ));
                        }
                    }
                    UncertaintySpec::Paper { scale }
                }
                _ => {
                    if u.scale.is_some() {
                        return Err(v
                            .src
                            .invalid("uncertainty.scale", "not used when kind = \"none\""));
                    }
                    UncertaintySpec::None
                }
            }
        }
    };
    Ok(uncertainty)
}
