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
//! and, for a batch (group `composed_lorenz_batch32`, 32 × 10 000 trajectory-steps):
//!
//! * `hand_written_32`: the hand-written loop (`common::rk4_baseline_step_c0`) from the 32
//!   initial states that `examples/scenarios/lorenz-sweep.toml` draws with seed 2026 (its
//!   parameter mismatch switched off, so that every run is the paper's Lorenz);
//! * `sweep_32`: the same 32 draws as `smc sweep` runs them (`sweep::run_one` each: draw,
//!   build, simulate with metrics on the fly, metrics row).
//!
//! Throughput is set to the trajectory-steps, so criterion prints steps per second. Before
//! timing, the hand-written runs are checked against the library's IAE (at most 1e-6
//! relative; the largest difference is printed).
//!
//! With `COMPOSED_ROUNDS=R` set, the kernels also run interleaved, one iteration each per
//! round, for R rounds, and the minimum per kernel is printed with its ratio to the
//! hand-written loop (ns per trajectory-step): on a loaded shared machine the minimum over
//! interleaved rounds is far steadier than a median (the `benches/quicktime.py` method).
//!
//! `COMPOSED_ONLY=NAME` runs only that kernel: under `valgrind --tool=callgrind`, the
//! instruction count of R = 2 minus R = 1 is one iteration, deterministic under any load.
//!
//! `cargo bench --bench composed -- --warm-up-time 1 --measurement-time 5`
//! `COMPOSED_ROUNDS=15 cargo bench --bench composed -- interleaved`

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
    if std::env::var_os("COMPOSED_ONLY").is_some() {
        return;
    }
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

const RUNS: u64 = 32;

fn batch(c: &mut Criterion) {
    if std::env::var_os("COMPOSED_ONLY").is_some() {
        return;
    }
    let mut sw = scenario("lorenz-sweep.toml");
    let mut spec = sw.sweep.clone().unwrap();
    spec.parameter_mismatch = 0.0;
    sw.sweep = Some(spec.clone());
    let cols = sweep::Columns::new(&sw, &spec);
    let z0s: Vec<[f64; 3]> = (0..RUNS)
        .map(|i| {
            let d = sweep::draw::draw(&sw, &spec, 2026, i);
            [d.z0[0], d.z0[1], d.z0[2]]
        })
        .collect();
    let hand = |z0: &[f64; 3]| {
        let mut y = [z0[0], z0[1], z0[2], 0.0, 0.0, 1.0];
        let mut t = 0.0;
        for k in 0..STEPS {
            rk4_baseline_step_c0(black_box(t), &mut y, 1e-4, z0[0].abs());
            t = (k + 1) as f64 * 1e-4;
            // (the library snaps t onto the output grid every dt_out; k·h differs from it
            // by rounding only)
        }
        y
    };
    // the hand-written loop computes what the sweep computes: its IAE = ∫‖z‖dt on the 1 ms
    // output grid (trapezoid) against the sweep's `iae` column (the final ‖z‖ is at the
    // chattering floor, 1e-8, where the two loops' rounding differences dominate)
    let iae_col = cols.metrics.iter().position(|c| c == "iae").unwrap();
    let mut worst = 0.0f64;
    for (i, z0) in z0s.iter().enumerate() {
        let mut y = [z0[0], z0[1], z0[2], 0.0, 0.0, 1.0];
        let nz = |y: &[f64; 6]| (y[0] * y[0] + y[1] * y[1] + y[2] * y[2]).sqrt();
        let (mut iae, mut prev) = (0.0, nz(&y));
        for k in 0..STEPS {
            rk4_baseline_step_c0(k as f64 * 1e-4, &mut y, 1e-4, z0[0].abs());
            if (k + 1) % 10 == 0 {
                let now = nz(&y);
                iae += 1e-3 * 0.5 * (prev + now);
                prev = now;
            }
        }
        let row = sweep::run_one(&sw, &spec, &cols, 2026, i as u64);
        let lib = row.metrics[iae_col].unwrap();
        let rel = (iae - lib).abs() / lib.abs();
        assert!(
            rel <= 1e-6,
            "run {i}: hand-written IAE = {iae:e}, library {lib:e}"
        );
        worst = worst.max(rel);
    }
    eprintln!("hand-written vs library IAE over {RUNS} draws: max relative difference {worst:e}");
    let mut g = c.benchmark_group("composed_lorenz_batch32");
    g.throughput(Throughput::Elements(RUNS * STEPS));
    g.bench_function("hand_written_32", |b| {
        b.iter(|| {
            let mut acc = 0.0;
            for z0 in &z0s {
                acc += hand(z0)[0];
            }
            black_box(acc)
        })
    });
    g.bench_function("sweep_32", |b| {
        b.iter(|| {
            for i in 0..RUNS {
                black_box(sweep::run_one(&sw, &spec, &cols, 2026, i));
            }
        })
    });
    g.finish();
}

/// The interleaved min-of-rounds comparison (module docs); runs only with `COMPOSED_ROUNDS`.
fn interleaved(_c: &mut Criterion) {
    let Some(rounds) = std::env::var("COMPOSED_ROUNDS")
        .ok()
        .and_then(|r| r.parse::<usize>().ok())
    else {
        return;
    };
    let sc = scenario("lorenz.toml");
    let sw = scenario("lorenz-sweep.toml");
    let spec1 = sw.sweep.clone().unwrap();
    let cols1 = sweep::Columns::new(&sw, &spec1);
    let mut sb = scenario("lorenz-sweep.toml");
    let mut spec = sb.sweep.clone().unwrap();
    spec.parameter_mismatch = 0.0;
    sb.sweep = Some(spec.clone());
    let cols = sweep::Columns::new(&sb, &spec);
    let z0s: Vec<[f64; 3]> = (0..RUNS)
        .map(|i| {
            let d = sweep::draw::draw(&sb, &spec, 2026, i);
            [d.z0[0], d.z0[1], d.z0[2]]
        })
        .collect();
    let hand = |z0: &[f64; 3]| {
        let mut y = [z0[0], z0[1], z0[2], 0.0, 0.0, 1.0];
        for k in 0..STEPS {
            rk4_baseline_step_c0(black_box(k as f64 * 1e-4), &mut y, 1e-4, z0[0].abs());
        }
        y
    };
    type Kernel<'a> = (&'static str, u64, Box<dyn Fn() + 'a>);
    let kernels: Vec<Kernel> = vec![
        (
            "hand_written",
            STEPS,
            Box::new(|| {
                black_box(hand(&LORENZ_Z0));
            }),
        ),
        (
            "library_fixed",
            STEPS,
            Box::new(|| {
                let opts = SimOptions::new(0.0, 1.0, 1e-3);
                let mut rk = Rk4::new(1e-4, 6).unwrap();
                let o = simulate(
                    lorenz::paper_plant(),
                    lorenz_paper(),
                    &mut rk,
                    &LORENZ_Z0,
                    &opts,
                );
                black_box(o.unwrap().metrics.final_norm_z);
            }),
        ),
        (
            "scenario_typed",
            STEPS,
            Box::new(|| {
                let built = build::build(&sc).unwrap();
                let opts = run::sim_options(&sc);
                let o = run::simulate_built(&sc, built, &opts, &mut |_| {}).unwrap();
                black_box(o.metrics.final_norm_z);
            }),
        ),
        (
            "scenario_boxed",
            STEPS,
            Box::new(|| {
                let built = build::build(&sc).unwrap();
                let opts = run::sim_options(&sc);
                let o = run::simulate(&sc, built.plant, built.controller, &opts, &mut |_| {});
                black_box(o.unwrap().metrics.final_norm_z);
            }),
        ),
        (
            "sweep_one",
            STEPS,
            Box::new(|| {
                black_box(sweep::run_one(&sw, &spec1, &cols1, 1, 0));
            }),
        ),
        (
            "hand_written_32",
            RUNS * STEPS,
            Box::new(|| {
                for z0 in &z0s {
                    black_box(hand(z0));
                }
            }),
        ),
        (
            "sweep_32",
            RUNS * STEPS,
            Box::new(|| {
                for i in 0..RUNS {
                    black_box(sweep::run_one(&sb, &spec, &cols, 2026, i));
                }
            }),
        ),
    ];
    // COMPOSED_ONLY=name runs that kernel alone (for instruction counts under callgrind:
    // the difference between R = 2 and R = 1 is one iteration)
    let only = std::env::var("COMPOSED_ONLY").ok();
    let mut best = vec![f64::INFINITY; kernels.len()];
    for _ in 0..rounds {
        for (k, (name, steps, f)) in kernels.iter().enumerate() {
            if only.as_deref().is_some_and(|o| o != *name) {
                continue;
            }
            let t = std::time::Instant::now();
            f();
            let ns = t.elapsed().as_secs_f64() * 1e9 / *steps as f64;
            best[k] = best[k].min(ns);
        }
    }
    eprintln!("interleaved, min of {rounds} rounds (ns per trajectory-step; ratio to its hand-written loop):");
    for (k, (name, _, _)) in kernels.iter().enumerate() {
        let base = if name.ends_with("_32") {
            best[5]
        } else {
            best[0]
        };
        eprintln!("  {name:<16} {:8.1} ns  {:5.3}x", best[k], best[k] / base);
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = interleaved, composed, batch
}
criterion_main!(benches);
