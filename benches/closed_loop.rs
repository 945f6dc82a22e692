//! Closed-loop benchmarks: one fixed-step RK4 step of the paper's closed loop (plant state and
//! controller memory integrated together, eq. 26–28 evaluated in every stage) beside the same
//! loop written by hand, whole runs
//! (Lorenz 3 s and Duffing 7 s at h = 1e-4, continuous and sampled-data), and adaptive
//! Dormand–Prince on the same problems with their RHS-call counts (printed once).
//!
//! `cargo bench --bench closed_loop -- --warm-up-time 1 --measurement-time 3`

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use smc::integrate::{DormandPrince, DpOptions, Rk4, Stepper};
use smc::plant::systems::{duffing, lorenz};
use smc::sim::{simulate, ClosedLoop, Mode, SimOptions, SimOutcome};
use std::hint::black_box;
use std::time::Duration;

fn rk4_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop_rk4_step");
    {
        // the hand-written Lorenz loop (plain f64 arrays, `common::rk4_baseline_step`) from the
        // same initial state: the floor for the library's `lorenz_fixed` below
        let y0 = [LORENZ_Z0[0], LORENZ_Z0[1], LORENZ_Z0[2], 0.0, 0.0, 1.0];
        g.bench_function("lorenz_hand_written", |b| {
            b.iter(|| {
                let mut y = y0;
                rk4_baseline_step(black_box(0.0), &mut y, 1e-4);
                black_box(y);
            })
        });
        // the same with `1/√√|z1|` and `√|z1|·√√|z1|` for the powers
        g.bench_function("lorenz_hand_written_sqrt", |b| {
            b.iter(|| {
                let mut y = y0;
                rk4_baseline_sqrt_step(black_box(0.0), &mut y, 1e-4);
                black_box(y);
            })
        });
    }
    {
        let mut cl = ClosedLoop::new(lorenz::paper_plant(), lorenz_paper()).unwrap();
        let mut y = vec![0.0; cl.ode_dim()];
        cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
        let y0 = y.clone();
        let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
        g.bench_function("lorenz_fixed", |b| {
            b.iter(|| {
                y.copy_from_slice(&y0);
                let t = rk.step(&mut cl, black_box(0.0), &mut y, 1.0).unwrap();
                cl.project(&mut y);
                black_box((t, &y));
            })
        });
    }
    {
        let mut cl = ClosedLoop::new(lorenz::paper_plant(), lorenz_paper_dyn()).unwrap();
        let mut y = vec![0.0; cl.ode_dim()];
        cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
        let y0 = y.clone();
        let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
        g.bench_function("lorenz_dyn_controller", |b| {
            b.iter(|| {
                y.copy_from_slice(&y0);
                let t = rk.step(&mut cl, black_box(0.0), &mut y, 1.0).unwrap();
                cl.project(&mut y);
                black_box((t, &y));
            })
        });
    }
    {
        let mut cl = ClosedLoop::new(duffing::paper_plant(), duffing_paper()).unwrap();
        let mut y = vec![0.0; cl.ode_dim()];
        cl.initial_state(0.0, &DUFFING_Z0, &mut y).unwrap();
        let y0 = y.clone();
        let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
        g.bench_function("duffing_fixed", |b| {
            b.iter(|| {
                y.copy_from_slice(&y0);
                let t = rk.step(&mut cl, black_box(0.0), &mut y, 1.0).unwrap();
                cl.project(&mut y);
                black_box((t, &y));
            })
        });
    }
    g.finish();
}

fn lorenz_run(mode: Mode) -> SimOutcome {
    let opts = SimOptions::new(0.0, 3.0, 1e-3).with_mode(mode);
    let dim = if matches!(mode, Mode::Continuous) {
        6
    } else {
        3
    };
    let mut rk = Rk4::new(1e-4, dim).unwrap();
    simulate(
        lorenz::paper_plant(),
        lorenz_paper(),
        &mut rk,
        &LORENZ_Z0,
        &opts,
    )
    .unwrap()
}

fn duffing_run(mode: Mode) -> SimOutcome {
    let opts = SimOptions::new(0.0, 7.0, 1e-3).with_mode(mode);
    let dim = if matches!(mode, Mode::Continuous) {
        4
    } else {
        2
    };
    let mut rk = Rk4::new(1e-4, dim).unwrap();
    simulate(
        duffing::paper_plant(),
        duffing_paper(),
        &mut rk,
        &DUFFING_Z0,
        &opts,
    )
    .unwrap()
}

const SAMPLED: Mode = Mode::Sampled {
    ts: 1e-4,
    substeps: 1,
};

/// Dormand–Prince 5(4), `rtol`/`atol` as given, a step budget so that the Lorenz collapse
/// (s/‖s‖ of eq. 27 is discontinuous at s = 0) ends in bounded work.
fn dp_run(lorenz_case: bool, rtol: f64, atol: f64) -> SimOutcome {
    let dpo = DpOptions {
        rtol,
        atol,
        max_steps: 50_000,
        ..DpOptions::default()
    };
    if lorenz_case {
        let mut dp = DormandPrince::new(dpo, 6).unwrap();
        let opts = SimOptions::new(0.0, 3.0, 1e-3);
        simulate(
            lorenz::paper_plant(),
            lorenz_paper(),
            &mut dp,
            &LORENZ_Z0,
            &opts,
        )
        .unwrap()
    } else {
        let mut dp = DormandPrince::new(dpo, 4).unwrap();
        let opts = SimOptions::new(0.0, 7.0, 1e-3);
        simulate(
            duffing::paper_plant(),
            duffing_paper(),
            &mut dp,
            &DUFFING_Z0,
            &opts,
        )
        .unwrap()
    }
}

fn report(name: &str, o: &SimOutcome) {
    let m = &o.metrics;
    eprintln!(
        "[counts] {name}: stop = {:?}, t_reached = {:.4}, rhs_evals = {}, accepted = {}, rejected = {}, controller_evals = {}",
        o.stop, o.t_reached, m.rhs_evals, m.accepted_steps, m.rejected_steps, m.controller_evals
    );
}

fn whole_runs(c: &mut Criterion) {
    report("lorenz_rk4_continuous", &lorenz_run(Mode::Continuous));
    report("lorenz_rk4_sampled", &lorenz_run(SAMPLED));
    report("duffing_rk4_continuous", &duffing_run(Mode::Continuous));
    report("duffing_rk4_sampled", &duffing_run(SAMPLED));
    for (name, lz, rtol, atol) in [
        ("lorenz_dp_1e-6", true, 1e-6, 1e-9),
        ("lorenz_dp_1e-3", true, 1e-3, 1e-6),
        ("duffing_dp_1e-6", false, 1e-6, 1e-9),
        ("duffing_dp_1e-3", false, 1e-3, 1e-6),
    ] {
        report(name, &dp_run(lz, rtol, atol));
    }
    let mut g = c.benchmark_group("whole_run");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(3));
    g.bench_function("lorenz_3s_rk4_1e-4_continuous", |b| {
        b.iter(|| black_box(lorenz_run(Mode::Continuous)))
    });
    g.bench_function("lorenz_3s_rk4_1e-4_sampled", |b| {
        b.iter(|| black_box(lorenz_run(SAMPLED)))
    });
    g.bench_function("duffing_7s_rk4_1e-4_continuous", |b| {
        b.iter(|| black_box(duffing_run(Mode::Continuous)))
    });
    g.bench_function("duffing_7s_rk4_1e-4_sampled", |b| {
        b.iter(|| black_box(duffing_run(SAMPLED)))
    });
    g.bench_function("lorenz_dp_rtol1e-6_budget50k", |b| {
        b.iter(|| black_box(dp_run(true, 1e-6, 1e-9)))
    });
    g.bench_function("lorenz_dp_rtol1e-3", |b| {
        b.iter(|| black_box(dp_run(true, 1e-3, 1e-6)))
    });
    g.bench_function("duffing_dp_rtol1e-6", |b| {
        b.iter(|| black_box(dp_run(false, 1e-6, 1e-9)))
    });
    g.bench_function("duffing_dp_rtol1e-3", |b| {
        b.iter(|| black_box(dp_run(false, 1e-3, 1e-6)))
    });
    g.finish();
}

criterion_group!(benches, rk4_step, whole_runs);
criterion_main!(benches);
