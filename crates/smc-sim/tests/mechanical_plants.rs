//! The paper's controller (eq. 26–28) on the two shipped plants with a state-dependent input
//! gain (issue 14): the two-link manipulator with an unknown payload and friction, the
//! quadrotor attitude with an inertia error and a gust; and the quadrotor model's refusal of
//! states near the Euler-angle singularity as a controller fault that names the time and the
//! state, with the record up to there kept.

use nalgebra::{Matrix2, Matrix3, U2, U3, U4, U6};
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::ControllerFault;
use smc_integrate::Rk4;
use smc_plant::systems::manipulator::{ManipulatorParams, ManipulatorUncertaintyParams};
use smc_plant::systems::quadrotor::{QuadrotorParams, QuadrotorUncertaintyParams};
use smc_plant::{ControlAffineModel, NoDisturbance, UncertainPlant};
use smc_sim::{simulate, Fault, SimOptions, SimOutcome};
use smc_surface::{InitialState, NonlinearSurface};

/// Gains of the manipulator runs (also in examples/scenarios/manipulator.toml).
const ARM_GAINS: PaperAstaGains = PaperAstaGains {
    k1: 3.0,
    k2: 50.0,
    k3: 5.0,
    delta: 2.0,
    kappa_hat0: 1.0,
};

/// Gains of the quadrotor runs (also in examples/scenarios/quadrotor.toml).
const QUAD_GAINS: PaperAstaGains = PaperAstaGains {
    k1: 3.0,
    k2: 1.0,
    k3: 5.0,
    delta: 200.0,
    kappa_hat0: 1.0,
};

fn arm_run(z0: [f64; 4], t_final: f64) -> SimOutcome {
    let p = ManipulatorParams::default();
    let surface = NonlinearSurface::<f64, U4, U2>::new(
        &Matrix2::from_diagonal_element(2.0),
        &Matrix2::from_diagonal_element(0.5),
        &Matrix2::from_diagonal_element(0.1),
        0.75,
        InitialState::Z(&z0),
    )
    .unwrap();
    let ctl = SlidingModeController::new(
        surface,
        p.model::<f64>().unwrap(),
        PaperAsta::new(2, ARM_GAINS).unwrap(),
    )
    .unwrap();
    assert!(!ctl.input_gain_is_constant());
    let plant = p
        .truth::<f64>(&ManipulatorUncertaintyParams::default())
        .unwrap();
    let mut rk = Rk4::new(1e-4, 4 + 3).unwrap();
    simulate(
        plant,
        ctl,
        &mut rk,
        &z0,
        &SimOptions::new(0.0, t_final, 1e-3),
    )
    .unwrap()
}

fn quad_run(z0: [f64; 6], t_final: f64) -> SimOutcome {
    let p = QuadrotorParams::default();
    let surface = NonlinearSurface::<f64, U6, U3>::new(
        &Matrix3::from_diagonal_element(2.0),
        &Matrix3::from_diagonal_element(0.5),
        &Matrix3::from_diagonal_element(0.1),
        0.75,
        InitialState::Z(&z0),
    )
    .unwrap();
    let ctl = SlidingModeController::new(
        surface,
        p.model::<f64>().unwrap(),
        PaperAsta::new(3, QUAD_GAINS).unwrap(),
    )
    .unwrap();
    let plant = p
        .truth::<f64>(&QuadrotorUncertaintyParams::default())
        .unwrap();
    let mut rk = Rk4::new(1e-4, 6 + 4).unwrap();
    simulate(
        plant,
        ctl,
        &mut rk,
        &z0,
        &SimOptions::new(0.0, t_final, 1e-3),
    )
    .unwrap()
}

fn report(what: &str, o: &SimOutcome) {
    let m = &o.metrics;
    println!(
        "{what}: reaching {:?}, conv 1e-2 {:?}, conv 1e-3 {:?}, final ‖z‖ {:e}, κ̂ {:?}, max|u| {:?}",
        m.reaching_time,
        m.convergence_time_1e2,
        m.convergence_time_1e3,
        m.final_norm_z,
        m.final_kappa_hat,
        m.max_abs_u
    );
}

#[test]
fn paper_controller_regulates_the_manipulator_with_an_unknown_payload_and_friction() {
    let o = arm_run(ManipulatorParams::default().z0, 5.0);
    report("manipulator", &o);
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let m = &o.metrics;
    assert!(m.final_norm_z < 1e-3, "{}", m.final_norm_z);
    assert!(m.convergence_time_1e3.is_some_and(|t| t < 5.0));
    assert!(m.reaching_time.is_some());
}

#[test]
fn paper_controller_regulates_the_quadrotor_attitude_through_the_gust() {
    let o = quad_run(QuadrotorParams::default().z0, 5.0);
    report("quadrotor", &o);
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let m = &o.metrics;
    assert!(m.final_norm_z < 1e-3, "{}", m.final_norm_z);
    assert!(m.reaching_time.is_some());
}

/// A truth plant whose pitch moves at unit speed whatever the input (`θ̇ = 1`, so
/// `θ(t) = θ0 + t` exactly under RK4), under a controller built on the quadrotor model: the
/// first evaluation with `|cos θ| < 0.1` faults.
#[test]
fn quadrotor_model_stops_the_run_near_the_euler_singularity() {
    let b2_zero = |_t: f64, _z: &[f64], b: &mut [f64]| b.fill(0.0);
    let drift = |_t: f64, _z: &[f64], a: &mut [f64]| {
        a.fill(0.0);
        a[1] = 1.0;
    };
    let plant = UncertainPlant::new(
        ControlAffineModel::new(U6, U3, drift, b2_zero).unwrap(),
        NoDisturbance { m: 3 },
    )
    .unwrap();
    let theta0 = 1.2;
    let z0 = [0.1, theta0, 0.0, 0.0, 0.0, 0.0];
    let surface = NonlinearSurface::<f64, U6, U3>::new(
        &Matrix3::from_diagonal_element(2.0),
        &Matrix3::from_diagonal_element(0.5),
        &Matrix3::from_diagonal_element(0.1),
        0.75,
        InitialState::Z(&z0),
    )
    .unwrap();
    let ctl = SlidingModeController::new(
        surface,
        QuadrotorParams::default().model::<f64>().unwrap(),
        PaperAsta::new(3, QUAD_GAINS).unwrap(),
    )
    .unwrap();
    let mut rk = Rk4::new(1e-3, 10).unwrap();
    let o = simulate(plant, ctl, &mut rk, &z0, &SimOptions::new(0.0, 1.0, 1e-2)).unwrap();
    let Some(Fault::Controller { t, z, reason, .. }) = o.stop.fault().cloned() else {
        panic!("expected a controller fault, got {:?}", o.stop);
    };
    let crossing = 0.1f64.acos() - theta0; // 0.2706 s
    assert!(
        t >= crossing && t <= crossing + 1e-3 + 1e-12,
        "fault at {t}, crossing {crossing}"
    );
    assert!((z[1] - (theta0 + t)).abs() < 1e-9, "z = {z:?}");
    let ControllerFault::OutsideModelDomain { value, limit, .. } = reason else {
        panic!("expected OutsideModelDomain, got {reason:?}");
    };
    assert!((value - z[1].cos().abs()).abs() < 1e-15 && value < 0.1);
    assert_eq!(limit, 0.1);
    let msg = o.stop.fault().unwrap().to_string();
    assert!(
        msg.contains("Euler-angle singularity") && msg.contains(&format!("t = {t}")),
        "{msg}"
    );
    // the record before the fault is kept, with finite inputs
    let last = *o.record.times().last().unwrap();
    assert!(last <= t && last >= crossing - 1e-2, "last = {last}");
    assert!(o.record.len() >= 27);
    assert!((0..o.record.len()).all(|k| o.record.u(k).iter().all(|x| x.is_finite())));
}
