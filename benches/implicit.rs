//! The implicit (backward-Euler) controller step against the explicit one (issue 16): one
//! evaluation of eq. (26) on the paper's Lorenz (fixed size, n = 3, m = 2), for the paper's law
//! (eq. 26–28) and the classical laws with an implicit form (first-order sign SMC, Levant's
//! super-twisting, Shtessel's adaptive super-twisting), at two points: mid-transient
//! (`‖s‖ ≈ 3`, the implicit sign's projection saturates) and next to the surface
//! (`‖s‖ ≈ 1.4e-6`, inside the band where the implicit law lands on s = 0). Explicit and
//! implicit of one law and point are neighbours in one group, so their ratio is same-run.
//!
//! `cargo bench --bench implicit -- --warm-up-time 1 --measurement-time 4`

mod common;

use common::*;
use criterion::{criterion_group, criterion_main, Criterion};
use smc::control::{
    AdaptiveStaParams, AdaptiveSuperTwisting, ControllerOptions, Discretisation, FirstOrderSmc,
    FirstOrderSmcParams, PaperAsta, PaperAstaGains, ReachingLaw, SlidingModeController,
    SuperTwisting, SuperTwistingGains, Switching,
};
use smc::core::{Controller, SlidingSurface};
use smc::plant::systems::lorenz;
use std::hint::black_box;

/// The sample period of the implicit law (the middle of the Ts range).
const TS: f64 = 1e-3;

fn with<R: ReachingLaw<f64>>(law: R, d: Discretisation) -> LorenzCtl<R> {
    let options = ControllerOptions {
        discretisation: d,
        ..ControllerOptions::default()
    };
    SlidingModeController::with_options(lorenz_surface(), lorenz::paper_model(), law, options)
        .unwrap()
}

/// A point next to the surface: `LORENZ_POINT`'s z1 with z2, z3 shifted so that
/// `s = [1e-6, 1e-6]` (s is z2-affine with the identity: `s = z2 + g(z1)`).
fn near_surface() -> [f64; 3] {
    let (_, z, _) = LORENZ_POINT;
    let mut s = [0.0; 2];
    lorenz_surface().value(&z, &mut s);
    let zn = [z[0], z[1] - s[0] + 1e-6, z[2] - s[1] + 1e-6];
    lorenz_surface().value(&zn, &mut s);
    assert!(
        (s[0] - 1e-6).abs() < 1e-12 && (s[1] - 1e-6).abs() < 1e-12,
        "{s:?}"
    );
    zn
}

/// Benches the explicit and the implicit step of `law` at both points; checks first that
/// both give finite, different results (the implicit law is not the explicit one).
fn pair<R: ReachingLaw<f64> + Clone>(c: &mut Criterion, name: &str, law: R) {
    let (t, z_mid, _) = LORENZ_POINT;
    let z_near = near_surface();
    for (point, z) in [("mid_transient", z_mid), ("near_surface", z_near)] {
        let mut g = c.benchmark_group(format!("implicit_vs_explicit/{name}/{point}"));
        let ex = with(law.clone(), Discretisation::Explicit);
        let im = with(law.clone(), Discretisation::Implicit { sample_period: TS });
        let mut w = vec![0.0; ex.memory_dim()];
        ex.init_memory(0.0, &z_mid, &mut w);
        for (i, x) in w.iter_mut().enumerate() {
            *x += 0.01 * (i as f64 + 1.0); // off the initial memory, same for all laws
        }
        let run = |d: Discretisation| {
            let mut ctl = with(law.clone(), d);
            let (mut u, mut s, mut dw) = ([0.0; 2], [0.0; 2], vec![0.0; w.len()]);
            step(&mut ctl, t, &z, &w, &mut u, &mut s, &mut dw);
            u
        };
        let ue = run(Discretisation::Explicit);
        let ui = run(Discretisation::Implicit { sample_period: TS });
        assert!(ue.iter().chain(&ui).all(|x| x.is_finite()), "{name}");
        assert!(ue != ui, "{name} at {point}: implicit u equals explicit u");
        for (label, mut ctl) in [("explicit", ex), ("implicit", im)] {
            let (mut u, mut s, mut dw) = ([0.0; 2], [0.0; 2], vec![0.0; w.len()]);
            g.bench_function(label, |b| {
                b.iter(|| {
                    step(
                        &mut ctl,
                        black_box(t),
                        black_box(&z),
                        black_box(&w),
                        &mut u,
                        &mut s,
                        &mut dw,
                    );
                    black_box((&u, &s, &dw));
                })
            });
        }
        g.finish();
    }
}

fn laws(c: &mut Criterion) {
    pair(
        c,
        "paper_asta",
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    );
    pair(
        c,
        "smc_sign",
        FirstOrderSmc::new(
            2,
            FirstOrderSmcParams {
                k: 5.0,
                proportional: 1.0,
                switching: Switching::Sign,
            },
        )
        .unwrap(),
    );
    pair(
        c,
        "sta_levant",
        SuperTwisting::new(2, SuperTwistingGains { k1: 3.0, k2: 2.0 }).unwrap(),
    );
    pair(
        c,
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
}

criterion_group!(benches, laws);
criterion_main!(benches);
