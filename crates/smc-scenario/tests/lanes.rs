//! The lane engine (`smc sweep --engine lanes`) against the scalar sweep path: every row of a
//! batch — metrics, success, reason — byte-identical to `guarded_run`'s, for the shipped Lorenz
//! and Duffing sweeps and with every draw the engine covers (initial state, parameter
//! mismatch, uncertainty scale, disturbance frequency scale); a batch mixing good and
//! diverging draws keeps the good rows; ineligible scenarios are refused naming the key.

use std::path::Path;

use smc_scenario::spec::SweepSpec;
use smc_scenario::sweep::lanes::{ineligible, run_batch};
use smc_scenario::sweep::{guarded_run, Columns};
use smc_scenario::Scenario;

fn shipped(name: &str, t_final: f64, extra: &str) -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    let path = root.join(name);
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str(extra);
    let mut sc = smc_scenario::parse(&path, &text).unwrap();
    smc_scenario::override_t_final(&mut sc, t_final).unwrap();
    sc
}

/// Rows of `indices` by both engines, compared line by line; returns the lane rows.
fn same_rows(sc: &Scenario, seed: u64, indices: &[u64]) -> Vec<smc_scenario::sweep::RunRow> {
    let spec: SweepSpec = sc.sweep.clone().unwrap_or_default();
    let cols = Columns::new(sc, &spec);
    assert_eq!(ineligible(sc, &spec), None);
    let lanes = run_batch(sc, &spec, &cols, seed, indices).unwrap();
    assert_eq!(lanes.len(), indices.len());
    for (row, &i) in lanes.iter().zip(indices) {
        let scalar = guarded_run(sc, &spec, &cols, seed, i);
        assert_eq!(row.to_line(), scalar.to_line(), "run {i}");
        // and the numbers themselves to 1e-12 relative (implied by the equal text above,
        // stated for the reader)
        for (a, b) in row.metrics.iter().zip(&scalar.metrics) {
            if let (Some(a), Some(b)) = (a, b) {
                assert!(
                    (a - b).abs() <= 1e-12 * b.abs().max(f64::MIN_POSITIVE),
                    "run {i}"
                );
            }
        }
    }
    lanes
}

#[test]
fn lorenz_sweep_rows_match_the_scalar_path() {
    // state box and ±20 % parameter mismatch, as shipped; 13 runs = one full group of 8 + a
    // partial group
    let sc = shipped("lorenz-sweep.toml", 0.4, "");
    let idx: Vec<u64> = (0..13).collect();
    let rows = same_rows(&sc, 2026, &idx);
    assert!(rows.iter().any(|r| r.success));
}

#[test]
fn duffing_sweep_rows_match_the_scalar_path() {
    let sc = shipped("duffing-sweep.toml", 0.6, "");
    let idx: Vec<u64> = (5..16).collect();
    same_rows(&sc, 7, &idx);
}

#[test]
fn every_covered_draw_matches() {
    let more = "uncertainty_scale = [0.5, 1.5]\ndisturbance_frequency_scale = [0.5, 2.0]\n";
    let sc = shipped("lorenz-sweep.toml", 0.3, more);
    same_rows(&sc, 11, &(0..9).collect::<Vec<_>>());
    let sc = shipped("duffing-sweep.toml", 0.3, more);
    same_rows(&sc, 12, &(0..9).collect::<Vec<_>>());
}

#[test]
fn paper_settings_without_draws_match() {
    // no [sweep] table: every run is the paper's run (the truth equals the nominal model)
    let sc = shipped("lorenz.toml", 0.3, "");
    same_rows(&sc, 0, &[0, 1, 2]);
    let sc = shipped("duffing.toml", 0.3, "");
    same_rows(&sc, 0, &[0, 1]);
}

#[test]
fn diverging_draws_fail_alone() {
    // a large state box and a low divergence bound: some draws leave ‖z‖ ≤ 30 (failed rows,
    // run again by the scalar path for their exact reason), the others converge
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    let path = root.join("lorenz-sweep.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace(
            "initial_state = [2.0, 4.0, -5.0]",
            "initial_state = [2.0, 4.0, -5.0]\ndivergence_bound = 30.0",
        )
        .replace(
            "initial_state_min = [-5.0, -5.0, -5.0]",
            "initial_state_min = [-17.0, -17.0, -17.0]",
        )
        .replace(
            "initial_state_max = [5.0, 5.0, 5.0]",
            "initial_state_max = [17.0, 17.0, 17.0]",
        );
    let mut sc = smc_scenario::parse(&path, &text).unwrap();
    smc_scenario::override_t_final(&mut sc, 0.3).unwrap();
    let rows = same_rows(&sc, 3, &(0..24).collect::<Vec<_>>());
    let failed = rows
        .iter()
        .filter(|r| r.reason_class() == "diverged" || r.reason_class() == "setup")
        .count();
    let good = rows
        .iter()
        .filter(|r| r.reason_class() != "diverged" && r.reason_class() != "setup")
        .count();
    assert!(failed > 0 && good > 0, "failed {failed}, good {good}");
}

#[test]
fn ineligible_scenarios_are_refused_by_key() {
    let cases = [
        ("lorenz-sta.toml", "controller.law"),
        ("duffing-sampled.toml", "simulation.mode"),
        ("duffing-saturated.toml", "actuator"),
        ("linear-paper-asta.toml", "plant.system"),
    ];
    for (file, key) in cases {
        let sc = shipped(file, 0.1, "");
        let spec = sc.sweep.clone().unwrap_or_default();
        let why = ineligible(&sc, &spec).unwrap_or_default();
        assert!(why.contains(&format!("`{key}`")), "{file}: {why}");
        let cols = Columns::new(&sc, &spec);
        assert!(run_batch(&sc, &spec, &cols, 0, &[0]).is_err());
    }
    let sc = shipped("lorenz-sweep.toml", 0.1, "measurement_noise_std = 0.01\n");
    let spec = sc.sweep.clone().unwrap();
    assert!(ineligible(&sc, &spec)
        .unwrap()
        .contains("`sweep.measurement_noise_std`"));
}
