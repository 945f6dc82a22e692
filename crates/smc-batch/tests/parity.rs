//! The lane engine against the scalar library path (`smc_sim::simulate` over
//! `SlidingModeController`, `NonlinearSurface`, `PaperAsta`, `UncertainPlant`, `Rk4`), lane by
//! lane: metrics, final state and time bit-identical (and so within 1e-12 relative); every group
//! width gives the same bits; failing lanes (non-finite, divergence) are reported one by one
//! and leave the other lanes' results unchanged.

use smc_batch::{
    Design, Horizon, LaneFault, LaneResult, LaneStatus, LawParams, PlantParams, SurfaceParams,
    Trajectory, Uncertainty,
};
use smc_control::{AdaptationSafeguards, PaperAsta, PaperAstaGains, SlidingModeController};
use smc_integrate::Rk4;
use smc_plant::systems::{duffing, lorenz};
use smc_plant::{TimeScaled, UncertainPlant};
use smc_sim::{simulate, Metrics, SimOptions, SimOutcome, StopReason};
use smc_surface::{JacobianForm, NonlinearSurface};

const H: f64 = 1e-4;

/// Deterministic numbers in [-1, 1).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn horizon(t_final: f64, bound: f64) -> Horizon {
    Horizon {
        t0: 0.0,
        t_final,
        dt_out: 1e-3,
        h: H,
        divergence_bound: bound,
        reach_eps: 1e-2,
        extra_eps: vec![1e-2, 0.5],
    }
}

fn lorenz_design(safeguards: AdaptationSafeguards) -> Design {
    Design {
        nominal: PlantParams::lorenz(&lorenz::LorenzParams::default()),
        surface: SurfaceParams {
            upsilon: vec![1.05, -0.25],
            lambda: vec![0.1, 1.0],
            gamma: vec![0.02, 0.2],
            alpha: 0.75,
            epsilon: smc_surface::DEFAULT_EPSILON,
            jacobian: JacobianForm::Exact,
        },
        law: LawParams {
            gains: PaperAstaGains::LORENZ,
            safeguards,
            qb_norm: 1.0,
            qb_inverse: None,
        },
    }
}

fn duffing_design() -> Design {
    Design {
        nominal: PlantParams::duffing(&duffing::DuffingParams::default()),
        surface: SurfaceParams {
            upsilon: vec![0.52],
            lambda: vec![5.2],
            gamma: vec![8.0],
            alpha: 0.85,
            epsilon: smc_surface::DEFAULT_EPSILON,
            jacobian: JacobianForm::Exact,
        },
        law: LawParams {
            gains: PaperAstaGains::DUFFING,
            safeguards: AdaptationSafeguards::default(),
            qb_norm: 1.0,
            qb_inverse: None,
        },
    }
}

/// A Lorenz draw: z(0) in a box, truth parameters ±20 %, uncertainty scale, time scale.
fn lorenz_traj(g: &mut Lcg, time_scaled: bool) -> Trajectory {
    let z0: Vec<f64> = (0..3).map(|_| 5.0 * g.next()).collect();
    let p = lorenz::LorenzParams::default();
    let truth = [
        p.a * (1.0 + 0.2 * g.next()),
        p.b * (1.0 + 0.2 * g.next()),
        p.c * (1.0 + 0.2 * g.next()),
    ];
    let k = 1.0 + 0.5 * g.next();
    let d = lorenz::LorenzUncertaintyParams::default();
    let gi = d.input_gain;
    Trajectory {
        z1_initial_norm: z0[0].abs(),
        z0,
        truth: PlantParams::Lorenz(truth),
        uncertainty: Uncertainty::Lorenz(lorenz::LorenzUncertaintyParams {
            scale: k * d.scale,
            input_gain: [[k * gi[0][0], k * gi[0][1]], [k * gi[1][0], k * gi[1][1]]],
            ..d
        }),
        time_scale: time_scaled.then(|| 1.0 + 0.5 * g.next()),
    }
}

fn duffing_traj(g: &mut Lcg, time_scaled: bool) -> Trajectory {
    let z0 = vec![2.0 * g.next(), 6.0 * g.next()];
    let p = duffing::DuffingParams::default();
    let truth = [
        p.c1 * (1.0 + 0.2 * g.next()),
        p.c2 * (1.0 + 0.2 * g.next()),
        p.l * (1.0 + 0.2 * g.next()),
        p.omega * (1.0 + 0.2 * g.next()),
    ];
    let k = 1.0 + 0.5 * g.next();
    let d = duffing::DuffingUncertaintyParams::default();
    Trajectory {
        z1_initial_norm: z0[0].abs(),
        z0,
        truth: PlantParams::Duffing(truth),
        uncertainty: Uncertainty::Duffing(duffing::DuffingUncertaintyParams {
            amplitude: k * d.amplitude,
            sin_gain: k * d.sin_gain,
            product_gain: k * d.product_gain,
            input_gain: k * d.input_gain,
            ..d
        }),
        time_scale: time_scaled.then(|| 1.0 + 0.5 * g.next()),
    }
}

/// The same trajectory through the scalar library path.
fn scalar(design: &Design, tr: &Trajectory, hz: &Horizon) -> SimOutcome {
    let mut opts = SimOptions::new(hz.t0, hz.t_final, hz.dt_out);
    opts.divergence_bound = hz.divergence_bound;
    match (tr.truth, tr.uncertainty) {
        (PlantParams::Lorenz([a, b, c]), Uncertainty::Lorenz(u)) => {
            let z0 = [tr.z0[0], tr.z0[1], tr.z0[2]];
            let law =
                PaperAsta::with_safeguards(2, design.law.gains, design.law.safeguards).unwrap();
            let ctl = SlidingModeController::new(
                NonlinearSurface::paper_lorenz(z0).unwrap(),
                lorenz::paper_model(),
                law,
            )
            .unwrap();
            let p = lorenz::LorenzParams { a, b, c, z0 };
            let model = p.model().unwrap();
            let dist = u.disturbance().unwrap();
            let mut rk = Rk4::new(H, 6).unwrap();
            match tr.time_scale {
                Some(k) => simulate(
                    UncertainPlant::new(model, TimeScaled::new(dist, k)).unwrap(),
                    ctl,
                    &mut rk,
                    &z0,
                    &opts,
                ),
                None => simulate(
                    UncertainPlant::new(model, dist).unwrap(),
                    ctl,
                    &mut rk,
                    &z0,
                    &opts,
                ),
            }
            .unwrap()
        }
        (PlantParams::Duffing([c1, c2, l, omega]), Uncertainty::Duffing(u)) => {
            let z0 = [tr.z0[0], tr.z0[1]];
            let ctl = SlidingModeController::new(
                NonlinearSurface::paper_duffing(z0).unwrap(),
                duffing::paper_model(),
                PaperAsta::new(1, design.law.gains).unwrap(),
            )
            .unwrap();
            let p = duffing::DuffingParams {
                c1,
                c2,
                l,
                omega,
                z0,
            };
            let model = p.model().unwrap();
            let dist = u.disturbance().unwrap();
            let mut rk = Rk4::new(H, 4).unwrap();
            match tr.time_scale {
                Some(k) => simulate(
                    UncertainPlant::new(model, TimeScaled::new(dist, k)).unwrap(),
                    ctl,
                    &mut rk,
                    &z0,
                    &opts,
                ),
                None => simulate(
                    UncertainPlant::new(model, dist).unwrap(),
                    ctl,
                    &mut rk,
                    &z0,
                    &opts,
                ),
            }
            .unwrap()
        }
        _ => unreachable!("test trajectories carry their system's uncertainty"),
    }
}

fn no_wall(m: &Metrics) -> Metrics {
    Metrics {
        wall_seconds: 0.0,
        ..m.clone()
    }
}

/// Every figure of a lane equals the scalar run's, bit for bit (NaN = NaN).
fn assert_same(lane: &LaneResult, o: &SimOutcome, what: &str) {
    assert_eq!(lane.status, LaneStatus::Completed, "{what}");
    assert!(o.stop.is_completed(), "{what}: scalar {:?}", o.stop);
    assert_eq!(no_wall(&lane.metrics), no_wall(&o.metrics), "{what}");
    assert_eq!(lane.t_reached.to_bits(), o.t_reached.to_bits(), "{what}");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&lane.final_z), bits(&o.final_z), "{what}");
    assert_eq!(bits(&lane.final_w), bits(&o.final_w), "{what}");
    let conv = smc_sim::metrics::convergence_time(&o.record, 0.5);
    assert_eq!(lane.extra_convergence[1], conv, "{what}");
    // the figures within 1e-12 relative (implied by the equality above)
    let m = &lane.metrics;
    for (a, b) in [
        (m.iae, o.metrics.iae),
        (m.itae, o.metrics.itae),
        (m.control_energy, o.metrics.control_energy),
    ] {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{what}: {a} vs {b}");
    }
}

#[test]
fn lorenz_lanes_equal_scalar_runs() {
    let mut g = Lcg(11);
    let trajs: Vec<Trajectory> = (0..11).map(|i| lorenz_traj(&mut g, i % 3 == 0)).collect();
    let d = lorenz_design(AdaptationSafeguards::default());
    let hz = horizon(0.6, 1e6);
    let lanes = smc_batch::run(&d, &trajs, &hz).unwrap();
    for (i, (l, tr)) in lanes.iter().zip(&trajs).enumerate() {
        assert_same(l, &scalar(&d, tr, &hz), &format!("lorenz {i}"));
    }
    assert!(lanes.iter().any(|l| l.metrics.reaching_time.is_some()));
    // every group width: the same bits
    for w in [2, 4, 16] {
        assert_eq!(
            smc_batch::run_with_width(&d, &trajs, &hz, Some(w))
                .unwrap()
                .iter()
                .map(|r| no_wall(&r.metrics))
                .collect::<Vec<_>>(),
            lanes
                .iter()
                .map(|r| no_wall(&r.metrics))
                .collect::<Vec<_>>(),
            "width {w}"
        );
    }
}

/// A grid sample's u and s come from the next step's first stage (the same controller
/// evaluation at the same (t, y)) unless no step follows; output grids that are every step, not
/// a multiple of h (the step clipped to each grid point), finer than h, and a final grid point
/// off the step grid: each lane equals its scalar run bit for bit.
#[test]
fn grid_samples_equal_scalar_runs_on_every_output_grid() {
    let mut g = Lcg(5);
    let trajs: Vec<Trajectory> = (0..5).map(|i| lorenz_traj(&mut g, i % 2 == 0)).collect();
    let d = lorenz_design(AdaptationSafeguards::default());
    for (dt_out, t_final) in [(H, 0.05), (2.5 * H, 0.05), (0.7 * H, 0.01), (1e-3, 0.0123)] {
        let hz = Horizon {
            dt_out,
            t_final,
            ..horizon(t_final, 1e6)
        };
        let lanes = smc_batch::run(&d, &trajs, &hz).unwrap();
        for (i, (l, tr)) in lanes.iter().zip(&trajs).enumerate() {
            assert_same(
                l,
                &scalar(&d, tr, &hz),
                &format!("dt_out {dt_out}, lorenz {i}"),
            );
        }
    }
}

#[test]
fn lorenz_with_safeguards_equals_scalar() {
    let sg = AdaptationSafeguards {
        dead_zone: 0.05,
        leakage: 0.5,
        leakage_target: None,
        kappa_max: 1.3,
    };
    let mut g = Lcg(5);
    let trajs: Vec<Trajectory> = (0..5).map(|_| lorenz_traj(&mut g, false)).collect();
    let d = lorenz_design(sg);
    let hz = horizon(0.5, 1e6);
    let lanes = smc_batch::run(&d, &trajs, &hz).unwrap();
    for (i, (l, tr)) in lanes.iter().zip(&trajs).enumerate() {
        assert_same(l, &scalar(&d, tr, &hz), &format!("safeguarded lorenz {i}"));
    }
}

#[test]
fn duffing_lanes_equal_scalar_runs() {
    let mut g = Lcg(3);
    let trajs: Vec<Trajectory> = (0..9).map(|i| duffing_traj(&mut g, i % 2 == 0)).collect();
    let d = duffing_design();
    let hz = horizon(0.8, 1e6);
    let lanes = smc_batch::run(&d, &trajs, &hz).unwrap();
    for (i, (l, tr)) in lanes.iter().zip(&trajs).enumerate() {
        assert_same(l, &scalar(&d, tr, &hz), &format!("duffing {i}"));
    }
}

#[test]
fn failing_lanes_are_masked_and_reported_alone() {
    let mut g = Lcg(17);
    let good: Vec<Trajectory> = (0..6).map(|_| lorenz_traj(&mut g, false)).collect();
    // non-finite: a Prandtl number so large that the state overflows in the first step
    let mut overflow = good[0].clone();
    overflow.truth = PlantParams::Lorenz([1e300, 60.0, 10.0 / 3.0]);
    // divergence: a start close to the bound and an uncertainty a hundred times the paper's
    let mut diverge = good[1].clone();
    diverge.z0 = vec![4.0, 25.0, -25.0];
    diverge.z1_initial_norm = 4.0;
    if let Uncertainty::Lorenz(u) = &mut diverge.uncertainty {
        u.scale *= 100.0;
    }
    // setup: ‖z(0)‖ beyond the bound
    let mut setup = good[2].clone();
    setup.z0 = vec![1.0, 100.0, 0.0];
    let mixed = vec![
        good[0].clone(),
        overflow.clone(),
        good[1].clone(),
        diverge.clone(),
        good[2].clone(),
        good[3].clone(),
        setup,
        good[4].clone(),
        good[5].clone(),
    ];
    let d = lorenz_design(AdaptationSafeguards::default());
    let hz = horizon(0.4, 40.0);
    let res = smc_batch::run(&d, &mixed, &hz).unwrap();
    let alone = smc_batch::run(&d, &good, &hz).unwrap();
    let good_at = [0, 2, 4, 5, 7, 8];
    for (k, &j) in good_at.iter().enumerate() {
        assert_eq!(
            no_wall(&res[j].metrics),
            no_wall(&alone[k].metrics),
            "good lane {j}"
        );
        assert_same(
            &res[j],
            &scalar(&d, &good[k], &hz),
            &format!("good lane {j}"),
        );
    }
    // the failures, each with its own cause, agreeing with the scalar path's fault class
    match &res[1].status {
        LaneStatus::Failed(LaneFault::NonFinite { .. }) => {}
        s => panic!("overflow lane: {s:?}"),
    }
    let o = scalar(&d, &overflow, &hz);
    match &o.stop {
        StopReason::Fault(smc_sim::Fault::NonFinite {
            last_t,
            last_z,
            last_w,
            ..
        }) => {
            // the lane stops where the scalar run's last finite state is, with that state
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                res[1].t_reached.to_bits(),
                last_t.to_bits(),
                "overflow lane t"
            );
            assert_eq!(bits(&res[1].final_z), bits(last_z), "overflow lane z");
            assert_eq!(bits(&res[1].final_w), bits(last_w), "overflow lane w");
        }
        s => panic!("scalar overflowing run: {s:?}"),
    }
    match &res[3].status {
        LaneStatus::Failed(LaneFault::Diverged { t, norm }) => {
            assert!(*norm > 40.0);
            let o = scalar(&d, &diverge, &hz);
            match o.stop {
                StopReason::Fault(smc_sim::Fault::Diverged { t: ts, .. }) => assert_eq!(*t, ts),
                s => panic!("scalar diverging run: {s:?}"),
            }
        }
        s => panic!("diverging lane: {s:?}"),
    }
    assert!(
        matches!(res[6].status, LaneStatus::Failed(LaneFault::Setup(_))),
        "{:?}",
        res[6].status
    );
}

#[test]
fn unsupported_inputs_are_refused() {
    let d = lorenz_design(AdaptationSafeguards::default());
    let mut g = Lcg(1);
    let mut t = lorenz_traj(&mut g, false);
    t.z0.pop();
    assert!(smc_batch::run(&d, &[t], &horizon(0.1, 1e6)).is_err());
    let t = duffing_traj(&mut g, false);
    assert!(smc_batch::run(&d, &[t], &horizon(0.1, 1e6)).is_err());
    let t = lorenz_traj(&mut g, false);
    assert!(smc_batch::run(&d, std::slice::from_ref(&t), &horizon(-1.0, 1e6)).is_err());
    assert!(
        smc_batch::run_with_width(&d, std::slice::from_ref(&t), &horizon(0.1, 1e6), Some(3))
            .is_err()
    );
    assert!([4, 8].contains(&smc_batch::lane_width()));
    // LaneMath::Fast: groups of 4 or 8 only, and only with a hardware multiply-add
    for w in [Some(2), Some(16)] {
        let r = smc_batch::run_with(
            &d,
            std::slice::from_ref(&t),
            &horizon(0.1, 1e6),
            w,
            smc_batch::LaneMath::Fast,
        );
        assert!(r.is_err(), "width {w:?}");
    }
    let r = smc_batch::run_with(
        &d,
        &[t],
        &horizon(0.1, 1e6),
        None,
        smc_batch::LaneMath::Fast,
    );
    assert_eq!(r.is_ok(), smc_batch::hardware_fma(), "{r:?}");
}

/// Relative difference, 0 for equal values (NaN-free inputs).
fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }
}

/// The relative differences of the metrics that integrate over or sample the run: IAE, ITAE,
/// control energy, final κ̂, max |u|.
fn metric_differences(a: &Metrics, b: &Metrics) -> [f64; 5] {
    [
        rel(a.iae, b.iae),
        rel(a.itae, b.itae),
        rel(a.control_energy, b.control_energy),
        rel(a.final_kappa_hat.unwrap(), b.final_kappa_hat.unwrap()),
        a.max_abs_u
            .iter()
            .zip(&b.max_abs_u)
            .map(|(x, y)| rel(*x, *y))
            .fold(0.0, f64::max),
    ]
}

/// `LaneMath::Polynomial` changes the per-lane `sin`/`cos` by at most 2 ulp, and
/// `LaneMath::Fast` fuses the multiply–adds on top of that: the runs are no
/// longer the scalar bits, and this states how far they move. The yardstick is the closed
/// loop's own sensitivity: the same trajectories through the scalar-exact (libm) lanes with
/// z(0) moved by one ulp. Each mode must move every metric by no more than 10× what
/// that one-ulp change of the initial state moves it (and the grid times not at all); Fast
/// gives the same bits in groups of 4 and of 8. (Fast is skipped, with a message, on a host
/// without a hardware multiply–add.)
#[test]
fn polynomial_sin_cos_move_the_metrics_no_more_than_an_ulp_of_z0() {
    let mut modes = vec![smc_batch::LaneMath::Polynomial];
    if smc_batch::hardware_fma() {
        modes.push(smc_batch::LaneMath::Fast);
    } else {
        println!("LaneMath::Fast skipped: this host has no hardware fused multiply-add");
    }
    for mode in modes {
        mode_moves_the_metrics_no_more_than_an_ulp_of_z0(mode);
    }
}

fn mode_moves_the_metrics_no_more_than_an_ulp_of_z0(mode: smc_batch::LaneMath) {
    let cases: Vec<(&str, Design, Vec<Trajectory>, Horizon)> = vec![
        {
            let mut g = Lcg(11);
            let t = (0..11).map(|i| lorenz_traj(&mut g, i % 3 == 0)).collect();
            (
                "lorenz",
                lorenz_design(AdaptationSafeguards::default()),
                t,
                horizon(2.0, 1e6),
            )
        },
        {
            let mut g = Lcg(3);
            let t = (0..9).map(|i| duffing_traj(&mut g, i % 2 == 0)).collect();
            ("duffing", duffing_design(), t, horizon(2.0, 1e6))
        },
    ];
    let mut changed = false;
    for (name, d, trajs, hz) in &cases {
        let poly = smc_batch::run_with(d, trajs, hz, None, mode).unwrap();
        if mode == smc_batch::LaneMath::Fast {
            let w4 = smc_batch::run_with(d, trajs, hz, Some(4), mode).unwrap();
            let w8 = smc_batch::run_with(d, trajs, hz, Some(8), mode).unwrap();
            // every figure but the wall time, as bits (Debug of f64 tells every double apart)
            let key = |r: &LaneResult| {
                format!(
                    "{:?} {:?} {:?} {:?} {:?} {:?}",
                    r.status,
                    no_wall(&r.metrics),
                    r.extra_convergence,
                    r.t_reached,
                    r.final_z,
                    r.final_w
                )
            };
            for ((a, b), c) in poly.iter().zip(&w4).zip(&w8) {
                assert_eq!(key(a), key(b), "{name}: auto width vs 4");
                assert_eq!(key(b), key(c), "{name}: 4 vs 8");
            }
        }
        let libm = smc_batch::run(d, trajs, hz).unwrap();
        let nudged: Vec<Trajectory> = trajs
            .iter()
            .map(|t| Trajectory {
                z0: t
                    .z0
                    .iter()
                    .map(|x| f64::from_bits(x.to_bits() + 1))
                    .collect(),
                ..t.clone()
            })
            .collect();
        let nudged = smc_batch::run(d, &nudged, hz).unwrap();
        let (mut worst_poly, mut worst_ulp) = ([0.0f64; 5], [0.0f64; 5]);
        for (i, ((p, l), u)) in poly.iter().zip(&libm).zip(&nudged).enumerate() {
            assert_eq!(p.status, LaneStatus::Completed, "{name} {i}");
            assert_eq!(
                p.metrics.reaching_time, l.metrics.reaching_time,
                "{name} {i}"
            );
            assert_eq!(
                p.metrics.convergence_time_1e2, l.metrics.convergence_time_1e2,
                "{name} {i}"
            );
            let dp = metric_differences(&p.metrics, &l.metrics);
            let du = metric_differences(&u.metrics, &l.metrics);
            changed |= dp.iter().any(|x| *x > 0.0);
            for k in 0..5 {
                worst_poly[k] = worst_poly[k].max(dp[k]);
                worst_ulp[k] = worst_ulp[k].max(du[k]);
            }
        }
        println!(
            "{name}: worst relative change of [IAE, ITAE, energy, κ̂, max|u|]: {mode:?} {worst_poly:?}, one ulp of z(0) {worst_ulp:?}"
        );
        for k in 0..5 {
            assert!(
                worst_poly[k] <= 10.0 * worst_ulp[k].max(1e-15),
                "{name}: metric {k}: {mode:?} {:e} vs one ulp of z(0) {:e}",
                worst_poly[k],
                worst_ulp[k]
            );
        }
    }
    // the polynomial does change bits somewhere (else this test would test nothing)
    assert!(changed);
}

/// Chunks of one block share their time terms (`sin 2t`, `cos ωt`, `cos νkt`) only where they
/// agree: time scales and truth frequencies uniform within each chunk of the default width but
/// different between chunks (A, B, A, none) — every lane still equals its scalar run, and a
/// run in groups of 2 (other chunks, other sharing) gives the same bits.
#[test]
fn chunks_share_time_terms_only_where_they_agree() {
    let w = smc_batch::lane_width();
    let mut g = Lcg(29);
    let ks = [Some(1.25), Some(0.75), Some(1.25), None];
    let mut lz = Vec::new();
    let mut du = Vec::new();
    for (c, k) in ks.iter().enumerate() {
        let omega = duffing::DuffingParams::default().omega * [1.0, 1.1, 1.0, 1.1][c];
        for _ in 0..w {
            let mut t = lorenz_traj(&mut g, false);
            t.time_scale = *k;
            lz.push(t);
            let mut t = duffing_traj(&mut g, false);
            t.time_scale = *k;
            if let PlantParams::Duffing(ref mut p) = t.truth {
                p[3] = omega;
            }
            du.push(t);
        }
    }
    for (d, trajs, tf) in [
        (lorenz_design(AdaptationSafeguards::default()), &lz, 0.3),
        (duffing_design(), &du, 0.4),
    ] {
        let hz = horizon(tf, 1e6);
        let lanes = smc_batch::run(&d, trajs, &hz).unwrap();
        for (i, (l, tr)) in lanes.iter().zip(trajs.iter()).enumerate() {
            assert_same(l, &scalar(&d, tr, &hz), &format!("trajectory {i}"));
        }
        let two = smc_batch::run_with_width(&d, trajs, &hz, Some(2)).unwrap();
        assert_eq!(
            two.iter().map(|r| no_wall(&r.metrics)).collect::<Vec<_>>(),
            lanes
                .iter()
                .map(|r| no_wall(&r.metrics))
                .collect::<Vec<_>>()
        );
    }
}

/// A step too small to move time (t0 = 1e13, where h = 1e-4 is below half an ulp of t, and the
/// output interval 1 is far above the grid tolerance): every lane of every group stops with
/// `StepUnderflow` at t0, as the scalar path stops, with the state before the step.
#[test]
fn a_step_that_does_not_advance_time_stops_every_lane() {
    let mut g = Lcg(41);
    let trajs: Vec<Trajectory> = (0..19).map(|_| lorenz_traj(&mut g, false)).collect();
    let d = lorenz_design(AdaptationSafeguards::default());
    let t0 = 1e13;
    let hz = Horizon {
        t0,
        t_final: t0 + 4.0,
        dt_out: 1.0,
        ..horizon(1.0, 1e6)
    };
    let res = smc_batch::run(&d, &trajs, &hz).unwrap();
    for (i, (r, tr)) in res.iter().zip(&trajs).enumerate() {
        assert_eq!(
            r.status,
            LaneStatus::Failed(LaneFault::StepUnderflow { t: t0 }),
            "lane {i}"
        );
        assert_eq!(r.t_reached, t0, "lane {i}");
        let o = scalar(&d, tr, &hz);
        assert!(
            matches!(
                o.stop,
                StopReason::Fault(smc_sim::Fault::StepUnderflow { .. })
            ),
            "lane {i}: scalar {:?}",
            o.stop
        );
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&r.final_z), bits(&o.final_z), "lane {i}");
        assert_eq!(bits(&r.final_z), bits(&tr.z0), "lane {i}");
    }
}

/// The kernel's fast paths (every lane on `Radial::of`'s fast split, no lane with s = 0, the
/// ‖s‖-power special cases decided once per group) and the general code they stand in for: a
/// group of eight with z(0) = 0 (s = 0 and z1 = 0: the masked radial split and the s = 0
/// selects), z1(0) = 0 alone, a z1(0) below the fast split's range (1e-300) and five ordinary
/// lanes, under each special power p of the Lorenz uncertainty and a general one — every lane
/// bit for bit the scalar run.
#[test]
fn fast_paths_and_their_general_code_equal_scalar_runs() {
    let d = lorenz_design(AdaptationSafeguards::default());
    let hz = horizon(0.05, 1e6);
    for p in [0.5, 0.0, 1.0, 0.7] {
        let mut g = Lcg(29);
        let mut trajs: Vec<Trajectory> = (0..8).map(|_| lorenz_traj(&mut g, false)).collect();
        for (i, z0) in [[0.0, 0.0, 0.0], [0.0, 2.0, -1.0], [1e-300, 1.0, 0.5]]
            .into_iter()
            .enumerate()
        {
            trajs[i].z0 = z0.to_vec();
            trajs[i].z1_initial_norm = z0[0].abs();
        }
        for t in &mut trajs {
            let Uncertainty::Lorenz(u) = &mut t.uncertainty else {
                unreachable!()
            };
            u.s_power = p;
        }
        let lanes = smc_batch::run_with_width(&d, &trajs, &hz, Some(8)).unwrap();
        for (i, (l, tr)) in lanes.iter().zip(&trajs).enumerate() {
            assert_same(l, &scalar(&d, tr, &hz), &format!("p = {p}, lane {i}"));
        }
    }
}
