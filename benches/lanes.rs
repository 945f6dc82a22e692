//! Trajectories in lanes: ns per trajectory-step of the paper's Lorenz closed loop (eq. 9,
//! 26–28, 41–42, RK4 h = 1e-4) for a batch of N = 1024 trajectories from random initial states
//! (each with its own ‖z1(0)‖), side by side in one run:
//!
//! * `hand_written_scalar`: the hand-written scalar Rust loop of `common::rk4_baseline_step`
//!   (plain f64, libm `powf`), one trajectory after the other, one thread;
//! * `hand_written_scalar_sqrt`: the same with the powers by square roots
//!   (`common::rk4_baseline_sqrt_step`, the lane engine's evaluation of α = 3/4);
//! * `library_scalar`: `smc_sim::simulate` per trajectory with the fixed-size controller (the
//!   library's scalar path, metrics included);
//! * `lane_engine_w{4,8}` and `lane_engine_auto`: `smc_batch::run` over the batch (groups of
//!   4, 8 or the host's width; setup, output-grid metrics and fault checks included);
//! * `lane_engine_auto_poly`: the same with `LaneMath::Polynomial` (the uncertainty's per-lane
//!   `cos z1` in the vector registers instead of one libm call per lane; not the scalar bits);
//! * `lane_engine_auto_fast`: the same with `LaneMath::Fast` (the polynomial and fused
//!   multiply–adds; left out, with a message, on a host without them);
//! * `lane_engine_auto_2threads`, `lane_engine_auto_poly_2threads`,
//!   `lane_engine_auto_fast_2threads`: the batch in two halves on
//!   two threads (for the comparison with the Python tools given the same two cores).
//!
//! Criterion's "thrpt" is trajectory-steps per second; ns per trajectory-step = 1e9 / thrpt.
//!
//! `cargo bench --bench lanes -- --warm-up-time 1 --measurement-time 5`
//! (`SMC_LANES_STEPS=1000 cargo bench ...` for 1000 steps per trajectory instead of 300)

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use smc::batch::LaneMath;
use smc::control::PaperAstaGains;
use smc::integrate::Rk4;
use smc::plant::systems::lorenz;
use smc::sim::{simulate, SimOptions};
use std::hint::black_box;
use std::time::Duration;

const N: usize = LANES_N;
/// Steps per trajectory and iteration: `SMC_LANES_STEPS`, default 300 (the earlier rounds'
/// figure). The per-trajectory set-up and the metrics' finish are amortised over these steps;
/// `benches/python/lanes_lorenz.py` times its loop over the steps it is given (1000 in the
/// documented rounds), so a like-for-like round sets both to the same number.
fn steps_per_trajectory() -> usize {
    std::env::var("SMC_LANES_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .filter(|&k| k > 0)
        .unwrap_or(300)
}
const H: f64 = LANES_H;

fn initial_states() -> Vec<[f64; 3]> {
    lanes_initial_states()
}

fn lanes(c: &mut Criterion) {
    let z0 = initial_states();
    let trajs = lanes_trajectories(&z0);
    let steps = steps_per_trajectory();
    let (d, hz) = (lanes_design(), lanes_horizon(steps));
    eprintln!(
        "[lanes] host group width {} ({} trajectories x {} steps per iteration)",
        smc::batch::lane_width(),
        N,
        steps
    );
    let mut g = c.benchmark_group("lanes_lorenz_1024");
    g.throughput(Throughput::Elements((N * steps) as u64));
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(5));
    g.bench_function("hand_written_scalar", |b| {
        b.iter(|| {
            for z in &z0 {
                let mut y = [z[0], z[1], z[2], 0.0, 0.0, 1.0];
                let mut t = 0.0;
                for _ in 0..steps {
                    rk4_baseline_step(black_box(t), &mut y, H);
                    t += H;
                }
                black_box(y);
            }
        })
    });
    g.bench_function("hand_written_scalar_sqrt", |b| {
        b.iter(|| {
            for z in &z0 {
                let mut y = [z[0], z[1], z[2], 0.0, 0.0, 1.0];
                let mut t = 0.0;
                for _ in 0..steps {
                    rk4_baseline_sqrt_step(black_box(t), &mut y, H);
                    t += H;
                }
                black_box(y);
            }
        })
    });
    g.bench_function("library_scalar", |b| {
        let opts = SimOptions::new(0.0, hz.t_final, hz.dt_out);
        b.iter(|| {
            for z in &z0 {
                let ctl = smc::control::SlidingModeController::new(
                    smc::surface::NonlinearSurface::paper_lorenz(*z).unwrap(),
                    lorenz::paper_model(),
                    smc::control::PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
                )
                .unwrap();
                let mut rk = Rk4::new(H, 6).unwrap();
                black_box(simulate(lorenz::paper_plant(), ctl, &mut rk, z, &opts).unwrap());
            }
        })
    });
    let fast = smc::batch::hardware_fma();
    if !fast {
        println!("lane_engine_auto_fast*: left out, this host has no hardware fused multiply-add");
    }
    for (name, w, math) in [
        ("lane_engine_w4", Some(4), LaneMath::Libm),
        ("lane_engine_w8", Some(8), LaneMath::Libm),
        ("lane_engine_auto", None, LaneMath::Libm),
        ("lane_engine_auto_poly", None, LaneMath::Polynomial),
        ("lane_engine_w4_poly", Some(4), LaneMath::Polynomial),
        ("lane_engine_w8_poly", Some(8), LaneMath::Polynomial),
        ("lane_engine_w16_poly", Some(16), LaneMath::Polynomial),
        ("lane_engine_auto_fast", None, LaneMath::Fast),
    ] {
        if math == LaneMath::Fast && !fast {
            continue;
        }
        g.bench_function(name, |b| {
            b.iter(|| black_box(smc::batch::run_with(&d, &trajs, &hz, w, math).unwrap()))
        });
    }
    // the machine's two cores: the batch in two halves on two threads (whole blocks each, so
    // the same bits as one thread)
    for (name, math) in [
        ("lane_engine_auto_2threads", LaneMath::Libm),
        ("lane_engine_auto_poly_2threads", LaneMath::Polynomial),
        ("lane_engine_auto_fast_2threads", LaneMath::Fast),
    ] {
        if math == LaneMath::Fast && !fast {
            continue;
        }
        g.bench_function(name, |b| {
            b.iter(|| {
                let (lo, hi) = trajs.split_at(N / 2);
                std::thread::scope(|s| {
                    let a = s.spawn(|| smc::batch::run_with(&d, lo, &hz, None, math).unwrap());
                    let b = smc::batch::run_with(&d, hi, &hz, None, math).unwrap();
                    black_box((a.join().unwrap(), b))
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, lanes);
criterion_main!(benches);
