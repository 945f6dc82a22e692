//! The seam for parts written in Rust: `build::build_with_plant` around a caller's model and
//! plant gives the same run as the built-in system, and refuses what it cannot serve.

use std::path::Path;

use smc_plant::systems::duffing;
use smc_scenario::{build, parse, run, ScenarioError};

fn scenario(plant: &str, law: &str) -> String {
    format!(
        r#"
name = "seam"
[plant]
{plant}
[surface]
upsilon = [[0.52]]
lambda = [[5.2]]
gamma = [[8.0]]
alpha = 0.85
[controller]
{law}
[integrator]
kind = "rk4"
h = 1e-4
[simulation]
t_final = 1.0
dt_out = 1e-2
initial_state = [1.0, -5.0]
"#
    )
}

const ASTA: &str = "law = \"paper-asta\"\nk1 = 15.0\nk2 = 0.1\nk3 = 0.1\ndelta = 0.85";

fn key_of(e: &ScenarioError) -> String {
    e.diagnostic().expect("diagnostic").key.clone()
}

#[test]
fn caller_plant_gives_the_built_in_run_bit_for_bit() {
    let file = Path::new("seam.toml");
    let builtin = parse(
        file,
        &(scenario("system = \"duffing\"", ASTA) + "[uncertainty]\nkind = \"paper\"\n"),
    )
    .unwrap();
    let external = parse(file, &scenario("system = \"external\"\nn = 2\nm = 1", ASTA)).unwrap();

    let a = build::build(&builtin).unwrap();
    let b = build::build_with_plant(
        &external,
        Box::new(duffing::paper_model::<f64>()),
        Box::new(duffing::paper_plant::<f64>()),
    )
    .unwrap();
    assert_eq!(a.qb_norm, b.qb_norm);
    let ra = run::simulate(
        &builtin,
        a.plant,
        a.controller,
        &run::sim_options(&builtin),
        &mut |_| {},
    )
    .unwrap();
    let rb = run::simulate(
        &external,
        b.plant,
        b.controller,
        &run::sim_options(&external),
        &mut |_| {},
    )
    .unwrap();
    assert!(ra.stop.is_completed() && rb.stop.is_completed());
    assert_eq!(ra.record.len(), rb.record.len());
    for k in 0..ra.record.len() {
        assert_eq!(ra.record.z(k), rb.record.z(k), "sample {k}");
        assert_eq!(ra.record.u(k), rb.record.u(k), "sample {k}");
    }
    assert_eq!(ra.metrics.final_kappa_hat, rb.metrics.final_kappa_hat);
}

#[test]
fn external_plant_cannot_be_built_from_the_file() {
    let sc = parse(
        Path::new("seam.toml"),
        &scenario("system = \"external\"\nn = 2\nm = 1", ASTA),
    )
    .unwrap();
    let e = build::build(&sc).err().expect("no plant to build");
    assert_eq!(key_of(&e), "plant.system");
    assert!(e.to_string().contains("build_with_plant"), "{e}");
}

#[test]
fn wrong_dimensions_and_comparison_laws_are_refused() {
    let file = Path::new("seam.toml");
    let sc = parse(file, &scenario("system = \"external\"\nn = 2\nm = 1", ASTA)).unwrap();
    let lorenz = smc_plant::systems::lorenz::paper_model::<f64>();
    let e = build::build_with_plant(
        &sc,
        Box::new(lorenz),
        Box::new(duffing::paper_plant::<f64>()),
    )
    .err()
    .expect("n = 3 model for an n = 2 scenario");
    assert_eq!(key_of(&e), "plant");
    assert!(e.to_string().contains("n = 3"), "{e}");

    let ndo = "law = \"smc-ndo\"";
    let text = scenario("system = \"external\"\nn = 2\nm = 1", ndo)
        .replace("[surface]\n", "[surface]\nkind = \"linear\"\n")
        .replace("lambda = [[5.2]]\ngamma = [[8.0]]\nalpha = 0.85\n", "");
    let sc = parse(file, &text).unwrap();
    let e = build::build_with_plant(
        &sc,
        Box::new(duffing::paper_model::<f64>()),
        Box::new(duffing::paper_plant::<f64>()),
    )
    .err()
    .expect("smc-ndo needs (A*, B*)");
    assert_eq!(key_of(&e), "controller.law");
}

#[test]
fn external_dimensions_are_checked() {
    for (dims, key) in [("n = 2\nm = 0", "plant.m"), ("n = 2\nm = 2", "plant.m")] {
        let e = parse(
            Path::new("seam.toml"),
            &scenario(&format!("system = \"external\"\n{dims}"), ASTA),
        )
        .expect_err("bad dimensions");
        assert_eq!(key_of(&e), key, "{e}");
    }
}
