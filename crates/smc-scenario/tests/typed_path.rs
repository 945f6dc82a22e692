//! The statically typed path (`build::typed`, what `smc run` and `smc sweep` execute for the
//! common shapes) against the boxed parts (`build::build`, `sweep::one::build_parts`): the
//! same outcome bit for bit — every recorded number, the metrics, the stop — on the shipped
//! Lorenz and Duffing scenarios (each law of eq. 26), on sweep draws with parameter mismatch,
//! time-scaled disturbance and measurement noise, and a shape outside the typed path is
//! still run (by the boxed parts).

use std::path::Path;

use smc_scenario::build::typed::{with_typed_parts, PartsVisitor};
use smc_scenario::{build, run, sweep, Scenario};
use smc_sim::SimOutcome;

fn scenario(name: &str, t_final: f64) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut sc = smc_scenario::parse(&path, &text).unwrap();
    smc_scenario::override_t_final(&mut sc, t_final).unwrap();
    sc
}

/// Everything in an outcome, wall time removed, as text (NaN-safe, exact: `{:?}` of an f64
/// round-trips).
fn fingerprint(o: &SimOutcome) -> String {
    let mut o = o.clone();
    o.metrics.wall_seconds = 0.0;
    format!("{o:?}")
}

/// A visitor that only reports that it was called.
struct Probe;
impl PartsVisitor for Probe {
    type Output = usize;
    fn visit<const D: usize, P: smc_core::Plant<f64>, C: smc_core::Controller<f64>>(
        self,
        _p: P,
        _c: C,
    ) -> usize {
        D
    }
}

#[test]
fn shipped_runs_are_bit_identical_to_the_boxed_parts() {
    for (name, d) in [
        ("lorenz.toml", 6),
        ("lorenz-sta.toml", 0),
        ("lorenz-paper-asta-safeguards.toml", 6),
        ("duffing.toml", 4),
        ("duffing-smc-sat.toml", 0),
        ("lorenz-msta.toml", 0),
        ("duffing-sampled.toml", 4),
        ("duffing-saturated.toml", 4),
    ] {
        let sc = scenario(name, 0.3);
        // the shape is typed (and the paper's law has the fixed closed-loop dimension)
        let probe = with_typed_parts(&sc, &sc, Default::default(), None, Probe);
        assert_eq!(probe.ok(), Some(d), "{name}");
        let opts = run::sim_options(&sc);
        let typed = run::simulate_built(&sc, build::build(&sc).unwrap(), &opts, &mut |_| {});
        let b = build::build(&sc).unwrap();
        let boxed = run::simulate(&sc, b.plant, b.controller, &opts, &mut |_| {});
        let (typed, boxed) = (typed.unwrap(), boxed.unwrap());
        assert!(typed.record.len() > 100, "{name}");
        assert_eq!(fingerprint(&typed), fingerprint(&boxed), "{name}");
    }
}

/// A visitor that reports the controller's type name.
#[derive(Debug)]
struct TypeName;
impl PartsVisitor for TypeName {
    type Output = &'static str;
    fn visit<const D: usize, P: smc_core::Plant<f64>, C: smc_core::Controller<f64>>(
        self,
        _p: P,
        _c: C,
    ) -> &'static str {
        std::any::type_name::<C>()
    }
}

/// The typed path's controllers are over this crate's own model wrapper, never over the plain
/// `LorenzModel`/`DuffingModel`: otherwise rustc would share this crate's copy of the
/// controller's out-of-line step with every downstream crate that builds the same controller
/// (a user's loop, the controller benchmarks), which would then call it indirectly through the
/// global offset table instead of calling a copy of its own (docs/performance.md).
#[test]
fn typed_controllers_are_over_a_model_type_of_the_scenario_crate() {
    for (name, model) in [
        ("lorenz.toml", "LorenzNonlinearity"),
        ("lorenz-sta.toml", "LorenzNonlinearity"),
        ("duffing.toml", "DuffingNonlinearity"),
    ] {
        let sc = scenario(name, 0.1);
        let ty = with_typed_parts(&sc, &sc, Default::default(), None, TypeName).unwrap();
        assert!(ty.contains("SlidingModeController<"), "{name}: {ty}");
        assert!(
            ty.contains("smc_scenario::build::typed::TypedModel<smc_plant::"),
            "{name}: {ty}"
        );
        assert!(ty.contains(model), "{name}: {ty}");
    }
}

#[test]
fn other_shapes_take_the_boxed_path() {
    for name in [
        "linear-paper-asta.toml",
        "lorenz-smc-ndo.toml",
        "lorenz-tsmc-lmi.toml",
        "duffing-smc-tanh.toml",
    ] {
        let sc = scenario(name, 0.1);
        assert!(
            with_typed_parts(&sc, &sc, Default::default(), None, Probe).is_err(),
            "{name}"
        );
        let opts = run::sim_options(&sc);
        let out = run::simulate_built(&sc, build::build(&sc).unwrap(), &opts, &mut |_| {});
        assert!(out.unwrap().stop.is_completed(), "{name}");
    }
}

#[test]
fn sweep_draws_are_bit_identical_to_the_boxed_parts() {
    for name in ["lorenz-sweep.toml", "duffing-sweep.toml"] {
        let mut sc = scenario(name, 0.3);
        let mut spec = sc.sweep.clone().unwrap();
        spec.measurement_noise_std = 1e-3;
        spec.disturbance_frequency_scale = Some((0.5, 2.0));
        spec.uncertainty_scale = Some((0.5, 1.5));
        sc.sweep = Some(spec.clone());
        let cols = sweep::Columns::new(&sc, &spec);
        for i in 0..4 {
            let row = sweep::run_one(&sc, &spec, &cols, 7, i);
            // the same draw through the boxed parts, with a full record
            let d = sweep::draw::draw(&sc, &spec, 7, i);
            assert!(d.noise_std > 0.0 && d.frequency_scale.is_some());
            let (nominal, truth) = sweep::draw::apply(&sc, &d);
            let (p, c) = sweep::one::build_parts(&nominal, &truth, &d).unwrap();
            let opts = run::sim_options(&truth);
            let out = run::simulate(&truth, p, c, &opts, &mut |_| {}).unwrap();
            let m = &out.metrics;
            let col = |k: &str| row.metrics[cols.metrics.iter().position(|c| c == k).unwrap()];
            let bits = |x: Option<f64>| x.map(f64::to_bits);
            assert_eq!(bits(col("iae")), bits(Some(m.iae)), "{name} {i}");
            assert_eq!(bits(col("ise")), bits(Some(m.ise)), "{name} {i}");
            assert_eq!(
                bits(col("final_norm_z")),
                bits(Some(m.final_norm_z)),
                "{name} {i}"
            );
            assert_eq!(bits(col("control_energy")), bits(Some(m.control_energy)));
            assert_eq!(
                bits(col("convergence_time")),
                bits(smc_sim::metrics::convergence_time(
                    &out.record,
                    spec.success_norm
                ))
            );
            assert_eq!(
                row.success,
                out.stop.is_completed() && col("convergence_time").is_some()
            );
        }
    }
}
