//! The run-time composed path against the hand-written loop (issue 18), per trajectory-step,
//! side by side in one run: one 1 s trajectory of the paper's Lorenz closed loop (RK4,
//! h = 1e-4: 10 000 steps) through
//!
//! * `hand_written`: the hand-written scalar loop (`common::rk4_baseline_step`), nothing else;
//! * `library_fixed`: `smc_sim::simulate` over the hand-composed fixed-size parts (the kernel
//!   of `closed_loop.rs`, with the simulator's recording and checks);
//! * `scenario_typed`: `examples/scenarios/lorenz.toml` (t_final = 1 s) parsed, built and run as
//!   `smc run` does ([`smc::scenario::run::simulate_built`], the typed path);
//! * `scenario_boxed`: the same scenario through the boxed parts (`build::build` +
//!   `run::simulate`), the path `smc run` took before;
//! * `sweep_one`: one draw of `examples/scenarios/lorenz-sweep.toml` (t_final = 1 s) as
//!   `smc sweep` runs it (`sweep::run_one`: draw, build, simulate, metrics row);
//! * `sweep_one_boxed`: the same draw through the boxed parts (`sweep::one::build_parts`).
//!
//! Throughput is set to the 10 000 steps, so criterion prints steps per second.
//!
//! `cargo bench --bench composed -- --warm-up-time 1 --measurement-time 5`

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use smc::integrate::Rk4;
use smc::plant::systems::lorenz;
use smc::scenario::{build, run, sweep, Scenario};
use smc::sim::{simulate, SimOptions};
use std::hint::black_box;
use std::path::Path;

const STEPS: u64 = 10_000;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/scenarios")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    let mut sc = smc::scenario::parse(&path, &text).unwrap();
    smc::scenario::override_t_final(&mut sc, 1.0).unwrap();
    sc
}

fn composed(c: &mut Criterion) {
    let mut g = c.benchmark_group("composed_lorenz_1s");
    g.throughput(Throughput::Elements(STEPS));
    g.bench_function("hand_written", |b| {
        b.iter(|| {
            let mut y = [LORENZ_Z0[0], LORENZ_Z0[1], LORENZ_Z0[2], 0.0, 0.0, 1.0];
            let mut t = 0.0;
            for _ in 0..STEPS {
                rk4_baseline_step(black_box(t), &mut y, 1e-4);
                t += 1e-4;
            }
            black_box(y)
        })
    });
    g.bench_function("library_fixed", |b| {
        b.iter(|| {
            let opts = SimOptions::new(0.0, 1.0, 1e-3);
            let mut rk = Rk4::new(1e-4, 6).unwrap();
            let o = simulate(
                lorenz::paper_plant(),
                lorenz_paper(),
                &mut rk,
                &LORENZ_Z0,
                &opts,
            )
            .unwrap();
            black_box(o.metrics.final_norm_z)
        })
    });
    let sc = scenario("lorenz.toml");
    g.bench_function("scenario_typed", |b| {
        b.iter(|| {
            let built = build::build(&sc).unwrap();
            let opts = run::sim_options(&sc);
            let o = run::simulate_built(&sc, built, &opts, &mut |_| {}).unwrap();
            black_box(o.metrics.final_norm_z)
        })
    });
    g.bench_function("scenario_boxed", |b| {
        b.iter(|| {
            let built = build::build(&sc).unwrap();
            let opts = run::sim_options(&sc);
            let o = run::simulate(&sc, built.plant, built.controller, &opts, &mut |_| {}).unwrap();
            black_box(o.metrics.final_norm_z)
        })
    });
    let sw = scenario("lorenz-sweep.toml");
    let spec = sw.sweep.clone().unwrap();
    let cols = sweep::Columns::new(&sw, &spec);
    g.bench_function("sweep_one", |b| {
        b.iter(|| black_box(sweep::run_one(&sw, &spec, &cols, 1, 0)))
    });
    g.bench_function("sweep_one_boxed", |b| {
        b.iter(|| {
            let d = sweep::draw::draw(&sw, &spec, 1, 0);
            let (nominal, truth) = sweep::draw::apply(&sw, &d);
            let (p, c) = sweep::one::build_parts(&nominal, &truth, &d).unwrap();
            let opts = run::sim_options(&truth);
            let o = run::simulate(&truth, p, c, &opts, &mut |_| {}).unwrap();
            black_box(o.metrics.final_norm_z)
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = composed
}
criterion_main!(benches);
