//! `smc_scenario::tune`: the optimiser finds a brute-force optimum, never returns a candidate
//! that violates a constraint, is deterministic across thread counts and resumes from its
//! journal to the same result.

use std::path::Path;

use proptest::prelude::*;
use smc_scenario::tune::{Record, TuneOptions, TuneOutcome, Tuner};

const LORENZ_TUNE: &str = include_str!("../../../examples/scenarios/lorenz-tune.toml");

/// The shipped example with a short horizon and a tiny budget, and `edit` applied.
fn small_lorenz(edit: impl FnOnce(&mut toml::Table)) -> Tuner {
    let mut t: toml::Table = LORENZ_TUNE.parse().unwrap();
    let sim = t["simulation"].as_table_mut().unwrap();
    sim.insert("t_final".into(), toml::Value::Float(0.2));
    sim.insert("dt_out".into(), toml::Value::Float(1e-2));
    t["integrator"]
        .as_table_mut()
        .unwrap()
        .insert("h".into(), toml::Value::Float(1e-3));
    let tune = t["tune"].as_table_mut().unwrap();
    tune.insert("draws".into(), toml::Value::Integer(3));
    tune.insert("holdout_draws".into(), toml::Value::Integer(3));
    tune.insert("max_evaluations".into(), toml::Value::Integer(14));
    tune.insert("particles".into(), toml::Value::Integer(4));
    // ‖z‖ does not settle in 0.2 s: tune ITAE only.
    tune.insert(
        "cost".into(),
        toml::Value::Table(toml::toml! { itae = 1.0 }),
    );
    edit(&mut t);
    let text = toml::to_string(&t).unwrap();
    let sc = smc_scenario::parse(Path::new("lorenz-tune-small.toml"), &text).unwrap();
    Tuner::new(sc).unwrap()
}

fn run(t: &Tuner, threads: usize, replay: Vec<Record>) -> (TuneOutcome, Vec<Record>) {
    let mut fresh = Vec::new();
    let mut cb = |r: &Record, _: Option<f64>| fresh.push(r.clone());
    let o = t
        .run(TuneOptions {
            threads,
            replay,
            on_record: &mut cb,
        })
        .unwrap();
    (o, fresh)
}

/// A 1-D problem whose optimum is found by brute force: a double integrator ż1 = z2,
/// ż2 = u with the linear surface s = z1 + z2 and a boundary-layer law u = −ż-equivalent
/// − k sat(s/φ); cost ITAE + 0.02·∫u²: a larger k converges faster but spends more energy,
/// so the cost has an interior minimum in k.
#[test]
fn particle_swarm_finds_the_brute_force_optimum() {
    let text = r#"
name = "double-integrator"
[plant]
system = "linear"
a = [[0.0, 1.0], [0.0, 0.0]]
b = [[0.0], [1.0]]
[surface]
kind = "linear"
upsilon = [[1.0]]
[controller]
law = "smc-sat"
k = 2.0
phi = 0.05
[integrator]
kind = "rk4"
h = 1e-3
[simulation]
t_final = 4.0
dt_out = 1e-2
initial_state = [1.0, 0.0]
[tune]
draws = 1
holdout_draws = 1
max_evaluations = 60
particles = 6
seed = 3
[tune.controller]
k = [0.2, 10.0]
[tune.cost]
itae = 1.0
control_energy = 0.02
"#;
    let sc = smc_scenario::parse(Path::new("di.toml"), text).unwrap();
    let tuner = Tuner::new(sc).unwrap();
    let cost = |k: f64| tuner.assess(&[k], 0, 1, 1).map(|(_, _, e)| e.cost).unwrap();
    // Brute force on a grid of 0.01.
    let grid: Vec<f64> = (0..=980).map(|i| 0.2 + 0.01 * i as f64).collect();
    let (k_star, c_star) = grid
        .iter()
        .map(|&k| (k, cost(k)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    assert!(
        k_star > 0.5 && k_star < 9.5,
        "the brute-force optimum k* = {k_star} must be interior for the test to mean anything"
    );
    let (o, _) = run(&tuner, 1, Vec::new());
    let best = &o.history[o.best.unwrap()];
    let c = best.cost.unwrap();
    assert!(
        c <= c_star * (1.0 + 1e-3),
        "PSO best cost {c} (k = {}) vs brute force {c_star} (k* = {k_star})",
        best.x[0]
    );
    assert!(
        (best.x[0] - k_star).abs() < 0.1,
        "PSO k = {} vs brute force k* = {k_star}",
        best.x[0]
    );
    assert_eq!(o.history.len(), 60);
}

#[test]
fn history_is_identical_on_one_and_two_threads() {
    let t = small_lorenz(|_| {});
    let (a, _) = run(&t, 1, Vec::new());
    let (b, _) = run(&t, 2, Vec::new());
    assert_eq!(a.history, b.history);
    assert_eq!(a.best, b.best);
    assert_eq!(a.history.len(), 14);
    assert!(
        a.best.is_some(),
        "the paper's gains (candidate 0) are feasible"
    );
}

#[test]
fn resume_from_a_partial_journal_gives_the_same_result() {
    let full = small_lorenz(|_| {});
    let (whole, journal) = run(&full, 2, Vec::new());
    assert_eq!(
        journal, whole.history,
        "every record is handed to the journal"
    );
    // An interrupted run: its journal holds the first 6 records.
    let partial: Vec<Record> = whole.history[..6].to_vec();
    let (resumed, fresh) = run(&full, 1, partial);
    assert_eq!(resumed.history, whole.history);
    assert_eq!(resumed.best, whole.best);
    assert_eq!(resumed.replayed, 6);
    assert_eq!(
        fresh,
        whole.history[6..].to_vec(),
        "only new records are journaled"
    );
    // A journal of another run is refused.
    let other = small_lorenz(|t| {
        t["tune"]
            .as_table_mut()
            .unwrap()
            .insert("seed".into(), toml::Value::Integer(99));
    });
    let err = other
        .run(TuneOptions {
            threads: 1,
            replay: whole.history.clone(),
            on_record: &mut |_, _| {},
        })
        .unwrap_err();
    assert!(err.to_string().contains("does not match"), "{err}");
}

#[test]
fn a_bad_tune_table_names_its_key() {
    for (edit, key) in [
        ("[tune.controller]\nk9 = [0.0, 1.0]", "tune.controller.k9"),
        ("[tune.controller]\nk1 = [2.0, 1.0]", "tune.controller.k1"),
        (
            "[tune.surface]\n\"lambda[5][0]\" = [0.0, 1.0]",
            "tune.surface.lambda[5][0]",
        ),
        ("[tune.cost]\nitae = -1.0", "tune.cost.itae"),
        ("[tune.cost]\nstatistic = \"p101\"", "tune.cost.statistic"),
        ("[tune.cost]\nu_over_limit = 1.0", "tune.cost.u_over_limit"),
    ] {
        let mut t: toml::Table = LORENZ_TUNE.parse().unwrap();
        let extra: toml::Table = edit.parse().unwrap();
        let tune = t["tune"].as_table_mut().unwrap();
        if key == "tune.cost.u_over_limit" {
            // the shipped file sets the limit; this case is the term without it
            tune.remove("u_limit");
        }
        for (k, v) in extra["tune"].as_table().unwrap() {
            let sub = tune
                .entry(k.clone())
                .or_insert(toml::Value::Table(Default::default()));
            for (kk, vv) in v.as_table().unwrap() {
                sub.as_table_mut().unwrap().insert(kk.clone(), vv.clone());
            }
        }
        let text = toml::to_string(&t).unwrap();
        let sc = smc_scenario::parse(Path::new("x.toml"), &text).unwrap();
        match Tuner::new(sc) {
            Err(smc_scenario::tune::TuneError::Scenario(smc_scenario::ScenarioError::Invalid(
                d,
            ))) => {
                assert_eq!(d.key, key, "{edit}: {}", d.message)
            }
            other => panic!("{edit}: expected an error at {key}, got {other:?}"),
        }
    }
    // Equal draw and held-out seeds are refused.
    let text = LORENZ_TUNE.replace("holdout_seed = 9001", "holdout_seed = 2026");
    let sc = smc_scenario::parse(Path::new("x.toml"), &text).unwrap();
    assert!(Tuner::new(sc).is_err());
}

fn bounds(lo: f64, w: f64) -> toml::Value {
    toml::Value::Array(vec![toml::Value::Float(lo), toml::Value::Float(lo + w)])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// Over random bounds (reaching into k ≤ 0, α ∉ (0, 1), Λ with η ≤ 0, and an actuator
    /// limit that some candidates exceed), every candidate marked feasible and the returned
    /// one pass every constraint when checked again from scratch.
    #[test]
    fn the_returned_candidate_never_violates_a_constraint(
        k1 in (-2.0f64..5.0, 0.1f64..10.0),
        k3 in (-5.0f64..20.0, 0.1f64..40.0),
        alpha in (0.2f64..0.9, 0.05f64..0.6),
        l00 in (-3.0f64..1.0, 0.1f64..4.0),
        u_limit in prop::option::of(5.0f64..400.0),
        seed in 0u64..1000,
    ) {
        let t = small_lorenz(|t| {
            let tune = t["tune"].as_table_mut().unwrap();
            tune.insert("seed".into(), toml::Value::Integer(seed as i64));
            if let Some(u) = u_limit {
                tune.insert("u_limit".into(), toml::Value::Float(u));
            }
            let c = tune["controller"].as_table_mut().unwrap();
            c.insert("k1".into(), bounds(k1.0, k1.1));
            c.insert("k3".into(), bounds(k3.0, k3.1));
            let s = tune["surface"].as_table_mut().unwrap();
            s.insert("alpha".into(), bounds(alpha.0, alpha.1));
            s.insert("lambda[0][0]".into(), bounds(l00.0, l00.1));
        });
        let (o, _) = run(&t, 2, Vec::new());
        for r in &o.history {
            for (v, x) in t.spec.variables.iter().zip(&r.x) {
                prop_assert!(*x >= v.lo && *x <= v.hi, "{} = {x} outside [{}, {}]", v.key, v.lo, v.hi);
            }
            let again = t.assess(&r.x, t.spec.draw_seed, t.spec.draws, 2);
            prop_assert_eq!(r.feasible, again.is_ok(), "record {}: {}", r.index, r.reason);
            if !r.feasible {
                prop_assert!(!r.reason.is_empty());
            }
        }
        if let Some(b) = o.best {
            let r = &o.history[b];
            prop_assert!(r.feasible);
            let (sc, cert, ev) = t.assess(&r.x, t.spec.draw_seed, t.spec.draws, 2).unwrap();
            let [chi, eta, theta, bound] = cert.theorem1.unwrap();
            prop_assert!(chi > 0.0 && eta > 0.0 && theta > 0.0 && bound.is_finite());
            let rep = smc_scenario::design::design_report(&sc).unwrap();
            prop_assert_eq!(rep.failed(), 0);
            if let Some(u) = u_limit {
                prop_assert!(ev.max_abs_u <= u);
            }
            prop_assert!(o.history.iter().filter_map(|r| r.cost).all(|c| c >= r.cost.unwrap()));
        }
    }
}
