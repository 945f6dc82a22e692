//! With the `serde` feature, `Metrics` and `SettleTime` serialize with the keys of the CLI's
//! `metrics.json` (`MetricsJson` / `SettleJson` in crates/smc-cli/src/run.rs), so that the CLI
//! can serialize the simulator's type directly.

use smc_sim::metrics::SettleTime;
use smc_sim::{Metrics, Mode, Record, RunCounters, SimOptions};

/// The keys of `metrics.json` that come from the metrics (the others — scenario, controller,
/// integrator, status, t_final — describe the run), in the order the file lists them.
const METRICS_JSON_KEYS: [&str; 20] = [
    "reach_eps",
    "reaching_time",
    "convergence_time_1e-2",
    "convergence_time_1e-3",
    "iae",
    "ise",
    "itae",
    "max_abs_u",
    "total_variation_u",
    "control_energy",
    "final_norm_z",
    "final_kappa_hat",
    "rhs_evaluations",
    "accepted_steps",
    "wall_seconds",
    "reaching",
    "reaching_times",
    "convergence",
    "controller_evaluations",
    "rejected_steps",
];

/// The keys of `SettleJson`.
const SETTLE_JSON_KEYS: [&str; 4] = ["eps", "time", "dwell", "samples"];

fn metrics() -> Metrics {
    let mut rec = Record::with_capacity(4, 1, 1, 0, Vec::new());
    for (k, z) in [1.0, 0.1, 0.005, 0.0005].into_iter().enumerate() {
        rec.push(k as f64 * 0.5, &[z], &[-z], &[z], &[]);
    }
    Metrics::from_record(
        &rec,
        1e-2,
        RunCounters {
            rhs_evals: 40,
            controller_evals: 4,
            accepted_steps: 10,
            rejected_steps: 0,
            wall_seconds: 0.25,
        },
    )
}

fn keys(v: &serde_json::Value) -> Vec<String> {
    v.as_object().expect("an object").keys().cloned().collect()
}

#[test]
fn metrics_keys_are_those_of_metrics_json() {
    let m = metrics();
    let v = serde_json::to_value(&m).unwrap();
    let mut got = keys(&v);
    let mut want: Vec<String> = METRICS_JSON_KEYS.iter().map(|s| s.to_string()).collect();
    got.sort();
    want.sort();
    assert_eq!(got, want);
    // Renamed in serde only: the values are the Rust fields'.
    assert_eq!(v["rhs_evaluations"], 40);
    assert_eq!(v["controller_evaluations"], 4);
    assert_eq!(
        v["convergence_time_1e-2"],
        serde_json::json!(m.convergence_time_1e2)
    );
    assert_eq!(
        v["convergence_time_1e-3"],
        serde_json::json!(m.convergence_time_1e3)
    );
    for settle in [
        &v["reaching"],
        &v["reaching_times"][0],
        &v["convergence"][1],
    ] {
        let mut k = keys(settle);
        k.sort();
        let mut w: Vec<String> = SETTLE_JSON_KEYS.iter().map(|s| s.to_string()).collect();
        w.sort();
        assert_eq!(k, w);
    }
    // Round trip.
    let back: Metrics = serde_json::from_value(v).unwrap();
    assert_eq!(back, m);
}

#[test]
fn metrics_keys_come_in_the_order_of_metrics_json() {
    // serde_json's map is sorted unless `preserve_order` is on, so read the order off the text.
    let text = serde_json::to_string(&metrics()).unwrap();
    let pos: Vec<usize> = METRICS_JSON_KEYS
        .iter()
        .map(|k| {
            text.find(&format!("\"{k}\":"))
                .unwrap_or_else(|| panic!("{k}"))
        })
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{text}");
}

#[test]
fn settle_time_serializes_like_settle_json() {
    let s = SettleTime::compute(&[0.0, 1.0, 2.0], &[1.0, 0.5, 0.1], 0.6);
    let v = serde_json::to_value(s).unwrap();
    assert_eq!(
        v,
        serde_json::json!({"eps": 0.6, "time": 1.0, "dwell": 1.0, "samples": 2})
    );
    let none = SettleTime::compute(&[0.0], &[1.0], 0.5);
    assert_eq!(
        serde_json::to_value(none).unwrap()["time"],
        serde_json::Value::Null
    );
}

#[test]
fn options_and_mode_round_trip() {
    let o = SimOptions::new(0.0, 2.0, 1e-2).with_mode(Mode::Sampled {
        ts: 1e-3,
        substeps: 4,
    });
    let v = serde_json::to_value(o).unwrap();
    assert_eq!(
        v["mode"],
        serde_json::json!({"kind": "sampled", "ts": 1e-3, "substeps": 4})
    );
    assert_eq!(serde_json::from_value::<SimOptions>(v).unwrap(), o);
    let c = serde_json::to_value(Mode::Continuous).unwrap();
    assert_eq!(c, serde_json::json!({"kind": "continuous"}));
    let r = RunCounters {
        rhs_evals: 1,
        ..RunCounters::default()
    };
    let back: RunCounters = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
    assert_eq!(back, r);
}

/// A diverged run's ISE is not written as `null` (which reads as "never reached"): non-finite
/// figures are the strings "inf", "-inf", "NaN", and they read back.
#[test]
fn non_finite_metrics_are_not_null() {
    let mut m = metrics();
    m.ise = f64::INFINITY;
    m.itae = f64::NAN;
    m.max_abs_u = vec![1.0, f64::NEG_INFINITY];
    m.final_kappa_hat = Some(f64::INFINITY);
    let v = serde_json::to_value(&m).unwrap();
    assert_eq!(v["ise"], serde_json::json!("inf"));
    assert_eq!(v["itae"], serde_json::json!("NaN"));
    assert_eq!(v["max_abs_u"], serde_json::json!([1.0, "-inf"]));
    assert_eq!(v["final_kappa_hat"], serde_json::json!("inf"));
    assert_eq!(
        v["convergence_time_1e-2"].is_null(),
        m.convergence_time_1e2.is_none()
    );
    let back: Metrics = serde_json::from_value(v).unwrap();
    assert_eq!(back.ise, f64::INFINITY);
    assert!(back.itae.is_nan());
    assert_eq!(back.max_abs_u[1], f64::NEG_INFINITY);
    assert_eq!(back.final_kappa_hat, Some(f64::INFINITY));
    assert_eq!(back.iae, m.iae);
}
