//! Event-located Dormand–Prince through the sliding mode (`Simulation::run_filippov`) on the
//! paper's Section IV loops, checked against fixed-step RK4 h = 1e-5 (issue 16).

mod paper;

use nalgebra::{Const, U1, U2, U3};
use paper::{HandDuffing, HandLorenz};
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_integrate::{DormandPrince, DpOptions, Rk4};
use smc_sim::{simulate, EventKind, FilippovOptions, SimOptions, SimOutcome, Simulation};
use smc_surface::NonlinearSurface;

type DuffingCtl = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<2>, Const<1>>,
    HandDuffing,
    PaperAsta<f64>,
    U2,
    U1,
>;
type LorenzCtl = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<3>, Const<2>>,
    HandLorenz,
    PaperAsta<f64>,
    U3,
    U2,
>;

const DUFFING_Z0: [f64; 2] = [1.0, -5.0];
const LORENZ_Z0: [f64; 3] = [2.0, 4.0, -5.0];

fn duffing_controller() -> DuffingCtl {
    SlidingModeController::new(
        NonlinearSurface::paper_duffing(DUFFING_Z0).unwrap(),
        HandDuffing,
        PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap(),
    )
    .unwrap()
}

fn lorenz_controller() -> LorenzCtl {
    SlidingModeController::new(
        NonlinearSurface::paper_lorenz(LORENZ_Z0).unwrap(),
        HandLorenz,
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap()
}

fn dp_opts(rtol: f64) -> DpOptions {
    DpOptions {
        rtol,
        atol: 1e-12,
        max_steps: 200_000,
        ..DpOptions::default()
    }
}

fn filippov(lorenz: bool, rtol: f64, fo: &FilippovOptions) -> SimOutcome {
    if lorenz {
        let opts = SimOptions::new(0.0, 3.0, 1e-2);
        let mut sim = Simulation::new(HandLorenz, lorenz_controller(), &opts).unwrap();
        let mut dp = DormandPrince::new(dp_opts(rtol), 6).unwrap();
        sim.run_filippov(&mut dp, &LORENZ_Z0, fo, None).unwrap()
    } else {
        let opts = SimOptions::new(0.0, 7.0, 1e-2);
        let mut sim = Simulation::new(HandDuffing, duffing_controller(), &opts).unwrap();
        let mut dp = DormandPrince::new(dp_opts(rtol), 4).unwrap();
        sim.run_filippov(&mut dp, &DUFFING_Z0, fo, None).unwrap()
    }
}

fn rk4(lorenz: bool, h: f64) -> SimOutcome {
    if lorenz {
        let mut rk = Rk4::new(h, 6).unwrap();
        let opts = SimOptions::new(0.0, 3.0, 1e-2);
        simulate(HandLorenz, lorenz_controller(), &mut rk, &LORENZ_Z0, &opts).unwrap()
    } else {
        let mut rk = Rk4::new(h, 4).unwrap();
        let opts = SimOptions::new(0.0, 7.0, 1e-2);
        simulate(
            HandDuffing,
            duffing_controller(),
            &mut rk,
            &DUFFING_Z0,
            &opts,
        )
        .unwrap()
    }
}

/// Largest relative difference `‖Δz‖/‖z_ref‖` of z on grid rows with t < t_end, and its time.
fn rel_diff_before(a: &SimOutcome, b: &SimOutcome, t_end: f64) -> (f64, f64) {
    let mut d = (0.0f64, 0.0f64);
    for k in 0..a.record.len().min(b.record.len()) {
        let t = a.record.t(k);
        if t >= t_end {
            break;
        }
        assert!((t - b.record.t(k)).abs() < 1e-12);
        let za = a.record.z(k);
        let zb = b.record.z(k);
        let num: f64 = za
            .iter()
            .zip(zb)
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt();
        let r = num / smc_core::norm(zb).max(1e-300);
        if r > d.0 {
            d = (r, t);
        }
    }
    d
}

fn kappa(o: &SimOutcome) -> f64 {
    o.final_w[o.record.memory_index("kappa_hat").unwrap()]
}

#[test]
#[ignore = "prints the numbers of docs/theory.md; run with --ignored --nocapture"]
fn print_through_sliding() {
    for lorenz in [true, false] {
        let r = rk4(lorenz, 1e-5);
        let r4 = rk4(lorenz, 1e-4);
        for (rtol, tau) in [(1e-8, 1e-3), (1e-8, 3e-4), (1e-6, 1e-3)] {
            let fo = FilippovOptions {
                entry_time: tau,
                ..FilippovOptions::default()
            };
            let o = filippov(lorenz, rtol, &fo);
            let m = &o.metrics;
            let sl = m.sliding.as_ref().unwrap();
            let first = sl.reaching_time.unwrap_or(f64::INFINITY);
            println!(
                "lorenz {lorenz} rtol {rtol:e} tau {tau:e}: stop {:?} t {:.4} rhs {} acc {} rej {} \
                 ctl {} reach {:?} onset {:?} cross {} ent {} ex {} tsl {:.4}",
                o.stop,
                o.t_reached,
                m.rhs_evals,
                m.accepted_steps,
                m.rejected_steps,
                m.controller_evals,
                sl.reaching_time,
                sl.sliding_onset,
                sl.crossings,
                sl.entries,
                sl.exits,
                sl.time_sliding
            );
            for e in sl.events.iter().take(6) {
                println!("   {e:?}");
            }
            println!(
                "   rel before {:?}; |z(T)| {:.6e} rk4 1e-5 {:.6e} rk4 1e-4 {:.6e}; \
                 kappa {:.9} rk4 1e-5 {:.9} rk4 1e-4 {:.9} extrapolated {:.9}",
                rel_diff_before(&o, &r, first),
                smc_core::norm(&o.final_z),
                smc_core::norm(&r.final_z),
                smc_core::norm(&r4.final_z),
                kappa(&o),
                kappa(&r),
                kappa(&r4),
                kappa(&r) - (kappa(&r4) - kappa(&r)) / 9.0
            );
        }
        println!(
            "rk4 1e-4 rhs {}, 1e-5 rhs {}",
            r4.metrics.rhs_evals, r.metrics.rhs_evals
        );
    }
}

#[test]
#[ignore = "prints"]
fn print_reference_quality() {
    for lorenz in [true, false] {
        let r = rk4(lorenz, 1e-5);
        let r2 = rk4(lorenz, 5e-6);
        let o10 = filippov(lorenz, 1e-10, &FilippovOptions::default());
        let o8 = filippov(lorenz, 1e-8, &FilippovOptions::default());
        let first = o10.metrics.sliding.as_ref().unwrap().reaching_time.unwrap();
        for t_end in [0.3, 0.5, 0.7, first] {
            println!(
                "lorenz {lorenz} t<{t_end:.3}: rk4 5e-6 vs 1e-5 {:?}; dp 1e-10 vs rk4 1e-5 {:?}; dp 1e-10 vs rk4 5e-6 {:?}; dp 1e-8 vs 1e-10 {:?}; dp1e-8 vs rk 1e-5 {:?}",
                rel_diff_before(&r2, &r, t_end),
                rel_diff_before(&o10, &r, t_end),
                rel_diff_before(&o10, &r2, t_end),
                rel_diff_before(&o8, &o10, t_end),
                rel_diff_before(&o8, &r, t_end)
            );
        }
        println!("dp 1e-10 rhs {} stop {:?}", o10.metrics.rhs_evals, o10.stop);
    }
}

/// Lorenz (Section IV-B, 3 s): Dormand–Prince rtol 1e-8 completes the loop (without event
/// location it exhausts any step budget at t ≈ 0.84 s), enters the sliding motion once at the
/// end of the reaching phase and stays on it; agrees with RK4 h = 1e-5 before; after it, ‖z(T)‖
/// is at the numerical-zero level of both and κ̂(T) equals RK4's h → 0 limit; it costs fewer
/// plant evaluations than RK4 h = 1e-4.
#[test]
fn lorenz_dormand_prince_through_sliding_matches_rk4() {
    let o = filippov(true, 1e-8, &FilippovOptions::default());
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let sl = o.metrics.sliding.as_ref().expect("event-located run");
    assert_eq!(o.record.events().map(<[_]>::len), Some(sl.events.len()));
    assert_eq!(
        (sl.entries, sl.exits, sl.crossings),
        (1, 0, 0),
        "{:?}",
        sl.events
    );
    assert!(sl.sliding_at_end);
    let onset = sl.sliding_onset.unwrap();
    assert_eq!(sl.reaching_time, Some(onset));
    assert_eq!(sl.events[0].kind, EventKind::EnterSliding);
    assert!((0.83..0.85).contains(&onset), "onset {onset}");
    // the entry threshold ρ ≤ k2 τ_entry = 0.2 · 1e-3, located on the dense output
    assert!(sl.events[0].value <= 2e-4 * (1.0 + 1e-9));
    assert!((sl.time_sliding - (3.0 - onset)).abs() < 1e-12);
    let r = rk4(true, 1e-5);
    let r4 = rk4(true, 1e-4);
    // before sliding: 1e-8 relative through the reaching phase (t < 0.7 s, ‖s‖ > 1e-5); in its
    // last 0.14 s, where the field's derivatives grow like k2/‖s‖, DP's own error is larger
    let (early, _) = rel_diff_before(&o, &r, 0.7);
    assert!(early <= 1e-7, "t < 0.7: {early:e}");
    let (late, _) = rel_diff_before(&o, &r, onset);
    assert!(late <= 2e-6, "t < onset: {late:e}");
    // on the sliding motion z → 0 in finite time (Theorem 1): ‖z(T)‖ is numerical zero for
    // every method (RK4 h = 1e-4: 2.6e-8, h = 1e-5: 1.4e-9)
    assert!(smc_core::norm(&o.final_z) <= 1e-7);
    assert!(smc_core::norm(&r.final_z) <= 1e-7);
    // κ̂ on the exact sliding motion is constant; RK4 keeps adding O(h) per second (its
    // chattering ‖s‖ = O(h²)); its h → 0 limit (Richardson, first order) is the reference
    let k_ref = kappa(&r) - (kappa(&r4) - kappa(&r)) / 9.0;
    assert!(
        (kappa(&o) - k_ref).abs() <= 2e-5,
        "κ̂(T) {} vs RK4 limit {k_ref}",
        kappa(&o)
    );
    assert!(kappa(&r) - kappa(&o) > 0.0 && kappa(&r4) - kappa(&r) > 0.0);
    assert!(
        o.metrics.rhs_evals < r4.metrics.rhs_evals,
        "{} vs {}",
        o.metrics.rhs_evals,
        r4.metrics.rhs_evals
    );
    // on the sliding motion the recorded s is zero to rounding
    for k in 0..o.record.len() {
        if o.record.t(k) > onset + 1e-9 {
            assert!(
                smc_core::norm(o.record.s(k)) <= 1e-12,
                "t {}",
                o.record.t(k)
            );
        }
    }
}

/// Duffing (Section IV-A, 7 s): there is no exact sliding motion (the perturbation's rate
/// |d/dt ½cos 5πt| reaches 7.85 > k2 = 0.1), only located crossings of s = 0; Dormand–Prince
/// rtol 1e-8 completes, agrees with RK4 h = 1e-5 to 1e-7 before the first crossing and at T,
/// with fewer plant evaluations than RK4 h = 1e-4.
#[test]
fn duffing_dormand_prince_through_crossings_matches_rk4() {
    let o = filippov(false, 1e-8, &FilippovOptions::default());
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let sl = o.metrics.sliding.as_ref().expect("event-located run");
    assert_eq!(sl.entries, 0);
    assert!(sl.crossings > 10);
    assert!(sl.events.iter().all(|e| e.kind == EventKind::Crossing));
    assert!(sl.events.windows(2).all(|w| w[0].t < w[1].t));
    let first = sl.reaching_time.unwrap();
    assert!((0.46..0.47).contains(&first), "{first}");
    let r = rk4(false, 1e-5);
    let r4 = rk4(false, 1e-4);
    // RK4 h = 1e-5 changes the sign of s within one of its steps of the located time
    let k = (0..r.record.len()).find(|&k| r.record.s(k)[0] * r.record.s(0)[0] < 0.0);
    assert!(k.is_some_and(|k| r.record.t(k) >= first - 1e-5));
    let (before, _) = rel_diff_before(&o, &r, first);
    assert!(before <= 1e-7, "{before:e}");
    let zr = smc_core::norm(&r.final_z);
    assert!((smc_core::norm(&o.final_z) - zr).abs() <= 1e-4 * zr);
    assert!((kappa(&o) - kappa(&r)).abs() <= 1e-6 * kappa(&r));
    assert!(o.metrics.rhs_evals < r4.metrics.rhs_evals);
}

/// A double integrator z̈ = u + d(t), d = c t², under Levant's STA on s = z1 + z2: on the sliding
/// motion v_eq = −d, so the sliding condition |v̇_eq| = 2ct ≤ k2 fails at t* = k2/(2c) exactly.
/// The run enters the sliding motion, keeps s = 0 and v = −d on it, and leaves it at t*.
#[test]
fn leaves_sliding_when_the_condition_fails() {
    use smc_control::{SuperTwisting, SuperTwistingGains};
    use smc_core::{NominalModel, Plant, PlantInput};
    use smc_surface::LinearSurface;

    const C: f64 = 0.25;
    const K2: f64 = 2.0;
    #[derive(Clone, Copy)]
    struct Di;
    impl Plant<f64> for Di {
        fn state_dim(&self) -> usize {
            2
        }
        fn input_dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
            dz[0] = z[1];
            dz[1] = input.u[0] + C * t * t;
        }
    }
    impl smc_core::ModelDims for Di {
        type N = U2;
        type M = U1;
        fn dims(&self) -> (U2, U1) {
            (U2, U1)
        }
    }
    impl NominalModel<f64> for Di {
        fn state_dim(&self) -> usize {
            2
        }
        fn input_dim(&self) -> usize {
            1
        }
        fn drift(&self, _t: f64, z: &[f64], out: &mut [f64]) {
            out[0] = z[1];
            out[1] = 0.0;
        }
        fn input_matrix(&self, out: &mut [f64]) {
            out.copy_from_slice(&[0.0, 1.0]);
        }
    }
    let surface: LinearSurface<f64, U2, U1> =
        LinearSurface::new(&nalgebra::Matrix1::new(1.0)).unwrap();
    let law = SuperTwisting::new(1, SuperTwistingGains { k1: 3.0, k2: K2 }).unwrap();
    let ctl: SlidingModeController<f64, _, _, _, U2, U1> =
        SlidingModeController::new(surface, Di, law).unwrap();
    let opts = SimOptions::new(0.0, 6.0, 1e-2);
    let mut sim = Simulation::new(Di, ctl, &opts).unwrap();
    let mut dp = DormandPrince::new(dp_opts(1e-8), 3).unwrap();
    let o = sim
        .run_filippov(&mut dp, &[1.0, 0.0], &FilippovOptions::default(), None)
        .unwrap();
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let sl = o.metrics.sliding.as_ref().unwrap();
    let kinds: Vec<_> = sl
        .events
        .iter()
        .filter(|e| e.kind != EventKind::Crossing)
        .map(|e| e.kind)
        .collect();
    assert_eq!(
        kinds,
        [EventKind::EnterSliding, EventKind::LeaveSliding],
        "{:?}",
        sl.events
    );
    let onset = sl.sliding_onset.unwrap();
    let leave = sl
        .events
        .iter()
        .find(|e| e.kind == EventKind::LeaveSliding)
        .unwrap();
    let t_star = K2 / (2.0 * C);
    assert!(onset < 3.0, "onset {onset}");
    assert!(
        (leave.t - t_star).abs() <= 1e-6,
        "left at {} vs {t_star}",
        leave.t
    );
    assert!((leave.value - 1.0).abs() <= 1e-6, "{}", leave.value);
    assert!(!sl.sliding_at_end);
    for k in 0..o.record.len() {
        let t = o.record.t(k);
        if t > onset + 1e-9 && t < t_star - 1e-9 {
            assert!(o.record.s(k)[0].abs() <= 1e-12, "t {t}");
            assert!((o.record.w(k)[0] + C * t * t).abs() <= 1e-9, "t {t}");
        }
    }
    // after leaving, |v̇| ≤ k2 < ḋ: s leaves 0 and stays off it
    let s_end = o.record.s(o.record.len() - 1)[0];
    assert!(s_end.abs() > 1e-3, "{s_end}");
}
