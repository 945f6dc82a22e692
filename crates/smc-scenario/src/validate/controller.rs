//! `[controller]`.

use smc_control::{
    AdaptationSafeguards, AdaptiveStaParams, AdaptiveSuperTwisting, ControlError, FirstOrderSmc,
    FirstOrderSmcParams, PaperAsta, PaperAstaGains, SuperTwisting, SuperTwistingGains,
    UnitVectorSta, UnitVectorStaGains,
};
use smc_core::Switching;

use super::V;
use crate::raw::RawController;
use crate::spec::{default_rate, ControllerSpec, Mat, ScenarioError, Source};

/// The file keys of a parameter of an `smc-control` law or of its options: the library's
/// field name and the older key the file format also accepts (`kappa0` for `kappa_hat0`,
/// `k_lin` for `proportional`); the saturation bound is `actuator.u_max`.
pub(crate) fn control_keys(param: &str) -> Vec<String> {
    match param {
        "u_max" => vec!["actuator.u_max".into()],
        "kappa_hat0" => vec!["controller.kappa0".into(), "controller.kappa_hat0".into()],
        "proportional" => vec!["controller.k_lin".into(), "controller.proportional".into()],
        other => vec![format!("controller.{other}")],
    }
}

/// An `smc-control` parameter error at its key, keeping the library error as the cause. The
/// parameter is found through the error's structured field ([`ControlError::param`]), never
/// from its message.
pub(crate) fn control_error(src: &Source, e: ControlError) -> ScenarioError {
    let keys = e
        .param()
        .map_or_else(|| vec!["controller".to_string()], control_keys);
    let keys: Vec<&str> = keys.iter().map(String::as_str).collect();
    src.rejected_at(&keys, e, "")
}

/// A first-order law: the gains' range rules are `FirstOrderSmc`'s.
fn first_order(
    v: &V<'_>,
    m: usize,
    k: f64,
    k_lin: Option<f64>,
    switching: Switching,
) -> Result<ControllerSpec, ScenarioError> {
    let p = FirstOrderSmcParams {
        k: v.finite("controller.k", k)?,
        proportional: v.opt_finite("controller.k_lin", k_lin, 0.0)?,
        switching,
    };
    FirstOrderSmc::<f64>::new(m, p).map_err(|e| control_error(v.src, e))?;
    Ok(ControllerSpec::FirstOrder(p))
}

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
            let d = AdaptationSafeguards::default();
            let gains = PaperAstaGains {
                k1: v.finite(&key("k1"), k1)?,
                k2: v.finite(&key("k2"), k2)?,
                k3: v.finite(&key("k3"), k3)?,
                delta: v.finite(&key("delta"), delta)?,
                kappa_hat0: v.opt_finite(&key("kappa0"), kappa0, 1.0)?,
            };
            let safeguards = AdaptationSafeguards {
                dead_zone: v.opt_finite(&key("dead_zone"), dead_zone, d.dead_zone)?,
                leakage: v.opt_finite(&key("leakage"), leakage, d.leakage)?,
                leakage_target: match leakage_target {
                    Some(x) => Some(v.finite(&key("leakage_target"), x)?),
                    None => None,
                },
                kappa_max: v.opt_finite(&key("kappa_max"), kappa_max, d.kappa_max)?,
            };
            PaperAsta::<f64>::with_safeguards(m, gains, safeguards)
                .map_err(|e| control_error(v.src, e))?;
            ControllerSpec::PaperAsta { gains, safeguards }
        }
        RawController::SmcSign { k, k_lin } => first_order(v, m, k, k_lin, Switching::Sign)?,
        RawController::SmcSat { k, phi, k_lin } => {
            let phi = v.finite(&key("phi"), phi)?;
            first_order(v, m, k, k_lin, Switching::Saturation { phi })?
        }
        RawController::SmcTanh { k, phi, k_lin } => {
            let phi = v.finite(&key("phi"), phi)?;
            first_order(v, m, k, k_lin, Switching::Tanh { phi })?
        }
        RawController::Sta { k1, k2, lipschitz } => {
            let gains = SuperTwistingGains {
                k1: v.finite(&key("k1"), k1)?,
                k2: v.finite(&key("k2"), k2)?,
            };
            SuperTwisting::<f64>::new(m, gains).map_err(|e| control_error(v.src, e))?;
            ControllerSpec::Sta {
                gains,
                lipschitz: match lipschitz {
                    Some(l) => Some(v.nonneg(&key("lipschitz"), l)?),
                    None => None,
                },
            }
        }
        RawController::Msta { k1, k2, k3 } => {
            let gains = UnitVectorStaGains {
                k1: v.finite(&key("k1"), k1)?,
                k2: v.finite(&key("k2"), k2)?,
                k3: v.finite(&key("k3"), k3)?,
            };
            UnitVectorSta::<f64>::new(m, gains).map_err(|e| control_error(v.src, e))?;
            ControllerSpec::Msta(gains)
        }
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
            let p = AdaptiveStaParams {
                omega1: v.finite(&key("omega1"), omega1)?,
                gamma1: v.finite(&key("gamma1"), gamma1)?,
                mu: v.finite(&key("mu"), mu)?,
                alpha_min: v.finite(&key("alpha_min"), alpha_min)?,
                eta: v.finite(&key("eta"), eta)?,
                epsilon: v.finite(&key("epsilon"), epsilon)?,
                lambda: v.finite(&key("lambda"), lambda)?,
                alpha0: v.finite(&key("alpha0"), alpha0)?,
            };
            AdaptiveSuperTwisting::<f64>::new(m, p).map_err(|e| control_error(v.src, e))?;
            ControllerSpec::ShtesselAsta(p)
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
) -> Result<Switching, ScenarioError> {
    let phi_key = key.replace("switching", "phi");
    match v.choice(key, switching.unwrap_or("sign"), &["sign", "sat"])? {
        "sat" => match phi {
            Some(phi) => Ok(Switching::Saturation {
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
            Ok(Switching::Sign)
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
