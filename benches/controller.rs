//! Controller-step benchmarks: the paper's law (eq. 26–28) for Duffing (n = 2, m = 1), Lorenz
//! (n = 3, m = 2) and a generic n = 12, m = 4 system, fixed-size and runtime-sized; a
//! hand-written straight-line Lorenz baseline in the same group; every classical law; the
//! surface alone.
//!
//! `cargo bench --bench controller -- --warm-up-time 1 --measurement-time 3`

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use smc::control::{
    AdaptiveStaParams, AdaptiveSuperTwisting, FirstOrderSmc, FirstOrderSmcParams, PaperAsta,
    PaperAstaGains, ReachingLaw, SuperTwisting, SuperTwistingGains, Switching, UnitVectorSta,
    UnitVectorStaGains,
};
use smc::core::{Controller, SlidingSurface};
use std::hint::black_box;

fn bench_ctl<C: Controller<f64>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut c: C,
    t: f64,
    z: &[f64],
    w: &[f64],
) {
    let m = c.input_dim();
    let mut u = vec![0.0; m];
    let mut s = vec![0.0; m];
    let mut dw = vec![0.0; c.memory_dim()];
    g.bench_function(name, |b| {
        b.iter(|| {
            step(
                &mut c,
                black_box(t),
                black_box(z),
                black_box(w),
                &mut u,
                &mut s,
                &mut dw,
            );
            black_box((&u, &s, &dw));
        })
    });
}

/// The baseline agrees with the library (so the ratio compares equal work).
fn check_baseline() {
    let (t, z, w) = LORENZ_POINT;
    let mut c = lorenz_paper();
    let (mut u, mut s, mut dw) = ([0.0; 2], [0.0; 2], [0.0; 3]);
    step(&mut c, t, &z, &w, &mut u, &mut s, &mut dw);
    let flat =
        |(u, s, dw): ([f64; 2], [f64; 2], [f64; 3])| [u[0], u[1], s[0], s[1], dw[0], dw[1], dw[2]];
    let base = flat(lorenz_baseline(t, &z, &w));
    let pairs = [
        ("sqrt baseline", flat(lorenz_baseline_sqrt(t, &z, &w))),
        ("library", flat((u, s, dw))),
    ];
    for (what, v) in pairs {
        for (a, b) in v.iter().zip(&base) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{what} {a} vs baseline {b}"
            );
        }
    }
}

fn lorenz(c: &mut Criterion) {
    check_baseline();
    let (t, z, w) = LORENZ_POINT;
    let mut g = c.benchmark_group("lorenz_step");
    g.bench_function("baseline_hand_written", |b| {
        b.iter(|| black_box(lorenz_baseline(black_box(t), black_box(&z), black_box(&w))))
    });
    // the same with `1/√√|z1|` for the power, as the library evaluates α = 3/4
    g.bench_function("baseline_hand_written_sqrt", |b| {
        b.iter(|| {
            black_box(lorenz_baseline_sqrt(
                black_box(t),
                black_box(&z),
                black_box(&w),
            ))
        })
    });
    bench_ctl(&mut g, "paper_fixed", lorenz_paper(), t, &z, &w);
    // the library forced to `powf`, as the first baseline
    bench_ctl(
        &mut g,
        "paper_fixed_libm_pow",
        lorenz_paper_libm(),
        t,
        &z,
        &w,
    );
    bench_ctl(
        &mut g,
        "paper_fixed_handmodel",
        lorenz_paper_handmodel(),
        t,
        &z,
        &w,
    );
    bench_ctl(&mut g, "paper_dyn", lorenz_paper_dyn(), t, &z, &w);
    g.finish();
}

fn duffing(c: &mut Criterion) {
    let (t, z, w) = DUFFING_POINT;
    let mut g = c.benchmark_group("duffing_step");
    bench_ctl(&mut g, "paper_fixed", duffing_paper(), t, &z, &w);
    bench_ctl(&mut g, "paper_dyn", duffing_paper_dyn(), t, &z, &w);
    g.finish();
}

fn n12(c: &mut Criterion) {
    let (t, z, w) = n12_point();
    let mut g = c.benchmark_group("n12_m4_step");
    bench_ctl(&mut g, "paper_fixed", n12_paper(), t, &z, &w);
    bench_ctl(&mut g, "paper_dyn", n12_paper_dyn(), t, &z, &w);
    g.finish();
}

fn law_pair<R: ReachingLaw<f64> + Clone>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    law: R,
) {
    let (t, z, _) = LORENZ_POINT;
    let c = lorenz_with(law.clone());
    let mut w = vec![0.0; c.memory_dim()];
    c.init_memory(0.0, &z, &mut w);
    for (i, x) in w.iter_mut().enumerate() {
        *x += 0.01 * (i as f64 + 1.0); // off the initial memory, same for all laws
    }
    bench_ctl(g, &format!("{name}_fixed"), c, t, &z, &w);
    bench_ctl(g, &format!("{name}_dyn"), lorenz_dyn_with(law), t, &z, &w);
}

fn classical(c: &mut Criterion) {
    let mut g = c.benchmark_group("lorenz_laws");
    let fo = |switching| FirstOrderSmcParams {
        k: 5.0,
        proportional: 1.0,
        switching,
    };
    law_pair(
        &mut g,
        "paper_asta",
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    );
    law_pair(
        &mut g,
        "smc_sign",
        FirstOrderSmc::new(2, fo(Switching::Sign)).unwrap(),
    );
    law_pair(
        &mut g,
        "smc_sat",
        FirstOrderSmc::new(2, fo(Switching::Saturation { phi: 0.05 })).unwrap(),
    );
    law_pair(
        &mut g,
        "smc_tanh",
        FirstOrderSmc::new(2, fo(Switching::Tanh { phi: 0.05 })).unwrap(),
    );
    law_pair(
        &mut g,
        "sta_levant",
        SuperTwisting::new(2, SuperTwistingGains { k1: 3.0, k2: 2.0 }).unwrap(),
    );
    law_pair(
        &mut g,
        "unit_vector_sta",
        UnitVectorSta::new(
            2,
            UnitVectorStaGains {
                k1: 2.1,
                k2: 0.2,
                k3: 10.0,
            },
        )
        .unwrap(),
    );
    law_pair(
        &mut g,
        "adaptive_sta_shtessel",
        AdaptiveSuperTwisting::new(
            2,
            AdaptiveStaParams {
                omega1: 2.0,
                gamma1: 1.0,
                mu: 0.01,
                alpha_min: 0.1,
                eta: 1.0,
                epsilon: 0.5,
                lambda: 1.0,
                alpha0: 1.0,
            },
        )
        .unwrap(),
    );
    g.finish();
}

fn surface(c: &mut Criterion) {
    let (_, z, _) = LORENZ_POINT;
    let zdot = [5.0, -3.0, 2.0];
    let mut g = c.benchmark_group("surface");
    let sf = lorenz_surface();
    let sd = sf.to_dyn();
    let mut s = [0.0; 2];
    let mut sdot = [0.0; 2];
    g.bench_function("lorenz_value_fixed", |b| {
        b.iter(|| {
            sf.value(black_box(&z), &mut s);
            black_box(&s);
        })
    });
    g.bench_function("lorenz_value_and_rate_fixed", |b| {
        b.iter(|| {
            sf.value_and_rate(black_box(&z), black_box(&zdot), &mut s, &mut sdot);
            black_box((&s, &sdot));
        })
    });
    g.bench_function("lorenz_value_and_rate_dyn", |b| {
        b.iter(|| {
            sd.value_and_rate(black_box(&z), black_box(&zdot), &mut s, &mut sdot);
            black_box((&s, &sdot));
        })
    });
    let (_, z12, _) = n12_point();
    let zd12: [f64; 12] = core::array::from_fn(|i| (i as f64) - 5.5);
    let sf12 = n12_surface();
    let sd12 = sf12.to_dyn();
    let mut s4 = [0.0; 4];
    let mut sd4 = [0.0; 4];
    g.bench_function("n12_value_and_rate_fixed", |b| {
        b.iter(|| {
            sf12.value_and_rate(black_box(&z12), black_box(&zd12), &mut s4, &mut sd4);
            black_box((&s4, &sd4));
        })
    });
    g.bench_function("n12_value_and_rate_dyn", |b| {
        b.iter(|| {
            sd12.value_and_rate(black_box(&z12), black_box(&zd12), &mut s4, &mut sd4);
            black_box((&s4, &sd4));
        })
    });
    g.finish();
}

/// Steps chained so that each waits for the previous u (`z0 += 1e-300·u0`, which leaves the
/// value of z0 unchanged): criterion's time divided by [`CHAIN`] is the latency z → u of one
/// step, what one sample of a real-time loop waits for (the throughput benches above let the
/// out-of-order core overlap independent steps).
const CHAIN: usize = 64;

fn latency_ctl<C: Controller<f64>>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    mut c: C,
    t: f64,
    z: &[f64],
    w: &[f64],
) {
    let m = c.input_dim();
    let (mut u, mut s) = (vec![0.0; m], vec![0.0; m]);
    let mut dw = vec![0.0; c.memory_dim()];
    let mut zz = z.to_vec();
    g.bench_function(name, |b| {
        b.iter(|| {
            zz.copy_from_slice(black_box(z));
            for _ in 0..CHAIN {
                step(&mut c, t, &zz, w, &mut u, &mut s, &mut dw);
                zz[0] += 1e-300 * u[0];
            }
            black_box(&zz);
        })
    });
}

fn latency_baseline(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    law: BaselineLaw,
    t: f64,
    z: &[f64; 3],
    w: &[f64; 3],
) {
    g.bench_function(name, |b| {
        b.iter(|| {
            let mut zz = *black_box(z);
            for _ in 0..CHAIN {
                let (u, _, _) = law(t, &zz, w);
                zz[0] += 1e-300 * u[0];
            }
            black_box(zz);
        })
    });
}

fn lorenz_latency(c: &mut Criterion) {
    let (t, z, w) = LORENZ_POINT;
    let mut g = c.benchmark_group("lorenz_step_latency_x64");
    latency_baseline(&mut g, "baseline_hand_written", lorenz_baseline, t, &z, &w);
    latency_baseline(
        &mut g,
        "baseline_hand_written_sqrt",
        lorenz_baseline_sqrt,
        t,
        &z,
        &w,
    );
    latency_ctl(&mut g, "paper_fixed", lorenz_paper(), t, &z, &w);
    latency_ctl(
        &mut g,
        "paper_fixed_libm_pow",
        lorenz_paper_libm(),
        t,
        &z,
        &w,
    );
    g.finish();
}

criterion_group!(
    benches,
    lorenz,
    lorenz_latency,
    duffing,
    n12,
    classical,
    surface
);
criterion_main!(benches);
