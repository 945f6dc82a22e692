//! A plant written as expressions in the scenario file against the built-in one: one
//! fixed-step RK4 step of the closed loop (plant, the paper's adaptive super-twisting
//! controller and its memory, eq. 26–28 in every stage) built by `smc_scenario::build` from
//! `examples/scenarios/lorenz.toml` (the built-in Lorenz system with the paper's uncertainty)
//! and `lorenz-expr.toml` (the same plant and uncertainty as `system = "custom"` expressions).
//! Both loops are `Box<dyn Plant>` / `Box<dyn Controller>`, as `smc run` uses them, so the
//! ratio is the cost of the expressions alone. Issue 15's target: expressions ≤ 2× built-in.
//!
//! `cargo bench --bench expr_plant -- --warm-up-time 1 --measurement-time 3`

use criterion::{criterion_group, criterion_main, Criterion};
use smc::integrate::{Rk4, Stepper};
use smc::scenario::{build, load};
use smc::sim::ClosedLoop;
use std::hint::black_box;
use std::path::Path;

fn rk4_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("expr_plant_rk4_step");
    for (name, file) in [
        ("lorenz_builtin", "lorenz.toml"),
        ("lorenz_expressions", "lorenz-expr.toml"),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/scenarios")
            .join(file);
        let sc = load(&path).expect("shipped scenario");
        let b = build::build(&sc).expect("builds");
        let mut cl = ClosedLoop::new(b.plant, b.controller).unwrap();
        let mut y = vec![0.0; cl.ode_dim()];
        cl.initial_state(0.0, &sc.simulation.initial_state, &mut y)
            .unwrap();
        let y0 = y.clone();
        let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
        g.bench_function(name, |bch| {
            bch.iter(|| {
                y.copy_from_slice(&y0);
                let t = rk.step(&mut cl, black_box(0.0), &mut y, 1.0).unwrap();
                cl.project(&mut y);
                black_box((t, &y));
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rk4_step);
criterion_main!(benches);
