//! `[controller]`.

use super::V;
use crate::raw::RawController;
use crate::spec::{default_rate, ControllerSpec, Mat, ScenarioError, SwitchingSpec};

/// comparison laws' default rates follow it).
pub(super) fn controller(
    v: &V<'_>,
    raw: RawController,
    n: usize,
    m: usize,
    t_file: f64,
) -> Result<ControllerSpec, ScenarioError> {
    let c = "controller";
    let key = |k: &str| format!("{c}.{k}");
    let controller = match raw {
        RawController::PaperAsta {
            k1,
            k2,
            k3,
            delta,
            kappa0,
            dead_zone,
            leakage,
            leakage_target,
            kappa_max,
        } => {
            let kappa0 = v.opt_nonneg(&key("kappa0"), kappa0, 1.0)?;
            let kappa_max = match kappa_max {
                Some(x) => {
                    let x = v.positive(&key("kappa_max"), x)?;
                    if x < kappa0 {
                        return Err(v.src.invalid(
                            key("kappa_max"),
                            format!("must be >= kappa0 = {kappa0}, got {x}"),
                        ));
                    }
                    x
                }
                None => f64::INFINITY,
            };
            let leakage_target = match leakage_target {
                Some(x) => {
                    let x = v.nonneg(&key("leakage_target"), x)?;
                    if x > kappa_max {
                        return Err(v.src.invalid(
                            key("leakage_target"),
                            format!("must be <= kappa_max = {kappa_max}, got {x}"),
                        ));
                    }
                    Some(x)
                }
                None => None,
            };
            ControllerSpec::PaperAsta {
                k1: v.positive(&key("k1"), k1)?,
                k2: v.positive(&key("k2"), k2)?,
                k3: v.positive(&key("k3"), k3)?,
                delta: v.positive(&key("delta"), delta)?,
                kappa0,
                dead_zone: v.opt_nonneg(&key("dead_zone"), dead_zone, 0.0)?,
                leakage: v.opt_nonneg(&key("leakage"), leakage, 0.0)?,
                leakage_target,
                kappa_max,
            }
        }
        RawController::SmcSign { k, k_lin } => ControllerSpec::FirstOrder {
            law: "smc-sign",
            k: v.positive(&key("k"), k)?,
            phi: 1.0,
            k_lin: v.opt_nonneg(&key("k_lin"), k_lin, 0.0)?,
        },
        RawController::SmcSat { k, phi, k_lin } => ControllerSpec::FirstOrder {
            law: "smc-sat",
            k: v.positive(&key("k"), k)?,
            phi: v.positive(&key("phi"), phi)?,
            k_lin: v.opt_nonneg(&key("k_lin"), k_lin, 0.0)?,
        },
        RawController::SmcTanh { k, phi, k_lin } => ControllerSpec::FirstOrder {
            law: "smc-tanh",
            k: v.positive(&key("k"), k)?,
            phi: v.positive(&key("phi"), phi)?,
            k_lin: v.opt_nonneg(&key("k_lin"), k_lin, 0.0)?,
        },
        RawController::Sta { k1, k2, lipschitz } => ControllerSpec::Sta {
            k1: v.positive(&key("k1"), k1)?,
            k2: v.positive(&key("k2"), k2)?,
            lipschitz: match lipschitz {
                Some(l) => Some(v.nonneg(&key("lipschitz"), l)?),
                None => None,
            },
        },
        RawController::Msta { k1, k2, k3 } => ControllerSpec::Msta {
            k1: v.positive(&key("k1"), k1)?,
            k2: v.positive(&key("k2"), k2)?,
            k3: v.positive(&key("k3"), k3)?,
        },
        RawController::TsmcLmi {
            decay,
            riccati_q,
            riccati_r,
            cnf_beta,
            cnf_gamma,
            output,
            g,
            k1,
            k2,
            power,
            d_bar,
            eta,
            switching,
            phi,
        } => {
            let decay = v.opt_nonneg(&key("decay"), decay, default_rate(t_file))?;
            let riccati = match (riccati_q, riccati_r) {
                (None, None) => None,
                (q, r) => {
                    let q = match q {
                        Some(q) => v.matrix(&key("riccati_q"), &q, Some(n), Some(n))?,
                        None => identity(n),
                    };
                    let r = match r {
                        Some(r) => v.matrix(&key("riccati_r"), &r, Some(m), Some(m))?,
                        None => identity(m),
                    };
                    Some((q, r))
                }
            };
            let power = v.opt_finite(&key("power"), power, 0.5)?;
            if !(power > 0.0 && power < 1.0) {
                return Err(v.src.invalid(
                    key("power"),
                    format!("must lie in the open interval (0, 1), got {power}"),
                ));
            }
            ControllerSpec::TsmcLmi {
                decay,
                riccati,
                cnf_beta: v.opt_nonneg(&key("cnf_beta"), cnf_beta, 1.0)?,
                cnf_gamma: v.opt_positive(&key("cnf_gamma"), cnf_gamma, 1.0)?,
                output: match output {
                    Some(c) => Some(v.matrix(&key("output"), &c, None, Some(n))?),
                    None => None,
                },
                g: match g {
                    Some(g) => Some(v.matrix(&key("g"), &g, Some(m), Some(n))?),
                    None => None,
                },
                k1: v.opt_nonneg(&key("k1"), k1, decay)?,
                k2: v.opt_nonneg(&key("k2"), k2, 1.0)?,
                power,
                d_bar: v.nonneg(&key("d_bar"), d_bar)?,
                eta: v.opt_positive(&key("eta"), eta, 0.1)?,
                switching: switching_spec(v, &key("switching"), switching.as_deref(), phi)?,
            }
        }
        RawController::SmcNdo {
            k,
            epsilon,
            switching,
            phi,
            observer_rate,
            observer_gain,
            d_hat0,
        } => {
            let k = v.opt_nonneg(&key("k"), k, default_rate(t_file))?;
            let observer = match (observer_rate, observer_gain) {
                (Some(_), Some(_)) => {
                    return Err(v.src.invalid(
                        key("observer_gain"),
                        "give either observer_rate or observer_gain, not both",
                    ))
                }
                (None, Some(l)) => Err(v.matrix(&key("observer_gain"), &l, Some(m), Some(n))?),
                (Some(r), None) => Ok(v.positive(&key("observer_rate"), r)?),
                (None, None) => {
                    if k > 0.0 {
                        Ok(10.0 * k)
                    } else {
                        Ok(1.0)
                    }
                }
            };
            let d_hat0 = match d_hat0 {
                Some(d) => {
                    if d.len() != m {
                        return Err(v.src.invalid(
                            key("d_hat0"),
                            format!("expected {m} entries (m = {m} inputs), got {}", d.len()),
                        ));
                    }
                    for (i, &x) in d.iter().enumerate() {
                        v.finite(&format!("{c}.d_hat0[{i}]"), x)?;
                    }
                    d
                }
                None => vec![0.0; m],
            };
            ControllerSpec::SmcNdo {
                k,
                epsilon: v.opt_nonneg(&key("epsilon"), epsilon, 1.0)?,
                switching: switching_spec(v, &key("switching"), switching.as_deref(), phi)?,
                observer,
                d_hat0,
            }
        }
        RawController::ShtesselAsta {
            alpha0,
            omega1,
            gamma1,
            mu,
            alpha_min,
            eta,
            epsilon,
            lambda,
        } => {
            let alpha0 = v.positive(&key("alpha0"), alpha0)?;
            let alpha_min = v.positive(&key("alpha_min"), alpha_min)?;
            if alpha_min > alpha0 {
                return Err(v.src.invalid(
                    key("alpha0"),
                    format!("must be >= alpha_min = {alpha_min}, got {alpha0}"),
                ));
            }
            ControllerSpec::ShtesselAsta {
                alpha0,
                omega1: v.positive(&key("omega1"), omega1)?,
                gamma1: v.positive(&key("gamma1"), gamma1)?,
                mu: v.positive(&key("mu"), mu)?,
                alpha_min,
                eta: v.positive(&key("eta"), eta)?,
                epsilon: v.positive(&key("epsilon"), epsilon)?,
                lambda: v.positive(&key("lambda"), lambda)?,
            }
        }
    };
    Ok(controller)
}

/// `switching` + `phi` of the comparison laws.
fn switching_spec(
    v: &V<'_>,
    key: &str,
    switching: Option<&str>,
    phi: Option<f64>,
) -> Result<SwitchingSpec, ScenarioError> {
    let phi_key = key.replace("switching", "phi");
    match v.choice(key, switching.unwrap_or("sign"), &["sign", "sat"])? {
        "sat" => match phi {
            Some(phi) => Ok(SwitchingSpec::Sat {
                phi: v.positive(&phi_key, phi)?,
            }),
            None => Err(v.src.invalid(
                key,
                "switching = \"sat\" needs the boundary-layer width `phi` > 0",
            )),
        },
        _ => {
            if phi.is_some() {
                return Err(v
                    .src
                    .invalid(&phi_key, "only used with switching = \"sat\""));
            }
            Ok(SwitchingSpec::Sign)
        }
    }
}

fn identity(n: usize) -> Mat {
    let mut data = vec![0.0; n * n];
    for i in 0..n {
        data[i * n + i] = 1.0;
    }
    Mat {
        rows: n,
        cols: n,
        data,
    }
}
