//! A state-dependent input gain `B2(z)` that becomes singular on a known set (issue 14): the
//! run stops with [`Fault::Controller`] naming the time, the state and σ_min (or the condition
//! number), and the record up to there is kept.
//!
//! The unactuated coordinate moves at unit speed (`ż1 = 1`, so `z1(t) = t` exactly under RK4),
//! and `B2` degenerates as z1 → 1:
//! * m = 1: `B2(z) = 1 − z1`, caught by the σ_min floor `min_singular_value = 0.1` (the
//!   condition number of a scalar is always 1): the fault is the first evaluation with
//!   z1 > 0.9;
//! * m = 2: `B2(z) = [[1, z1], [1, 1]]` (det = 1 − z1), caught by `max_condition = 50`.

use nalgebra::{DMatrix, Dyn};
use smc_control::{ControllerOptions, PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::ControllerFault;
use smc_integrate::Rk4;
use smc_plant::{ControlAffineModel, NoDisturbance, UncertainPlant};
use smc_sim::{simulate, Fault, Mode, SimOptions, SimOutcome};
use smc_surface::{InitialState, NonlinearSurface};

fn drift(_t: f64, _z: &[f64], a: &mut [f64]) {
    a.fill(0.0);
    a[0] = 1.0;
}

fn b2_scalar(_t: f64, z: &[f64], b: &mut [f64]) {
    b[0] = 1.0 - z[0];
}

fn b2_matrix(_t: f64, z: &[f64], b: &mut [f64]) {
    b.copy_from_slice(&[1.0, 1.0, z[0], 1.0]);
}

type B2Fn = fn(f64, &[f64], &mut [f64]);

fn run(m: usize, b2: B2Fn, options: ControllerOptions, mode: Mode) -> SimOutcome {
    let n = m + 1;
    let model = || ControlAffineModel::new(Dyn(n), Dyn(m), drift as B2Fn, b2).unwrap();
    let surface = NonlinearSurface::<f64, Dyn, Dyn>::new(
        &DMatrix::from_element(m, 1, 1.0),
        &DMatrix::from_element(m, 1, 0.5),
        &DMatrix::from_element(m, 1, 0.1),
        0.7,
        InitialState::Z1Norm(1.0),
    )
    .unwrap();
    let law = PaperAsta::new(m, PaperAstaGains::DUFFING).unwrap();
    let ctl = SlidingModeController::with_options(surface, model(), law, options).unwrap();
    assert!(!ctl.input_gain_is_constant());
    let plant = UncertainPlant::new(model(), NoDisturbance { m }).unwrap();
    let mut z0 = vec![0.0; n];
    z0[1] = 0.5;
    let h = 1e-3;
    let dim = match mode {
        Mode::Continuous => n + m + 1,
        _ => n,
    };
    let mut rk = Rk4::new(h, dim).unwrap();
    let opts = SimOptions::new(0.0, 2.0, 1e-2).with_mode(mode);
    simulate(plant, ctl, &mut rk, &z0, &opts).unwrap()
}

/// The fault's (t, z, w, reason), after checking the record stops before it.
fn controller_fault(o: &SimOutcome) -> (f64, Vec<f64>, Vec<f64>, ControllerFault) {
    let Some(Fault::Controller { t, z, w, reason }) = o.stop.fault().cloned() else {
        panic!("expected a controller fault, got {:?}", o.stop);
    };
    let last = *o
        .record
        .times()
        .last()
        .expect("the record before the fault is kept");
    assert!(
        last <= t && last >= 0.88,
        "last recorded t = {last}, fault at {t}"
    );
    assert!(o.record.len() >= 89);
    assert!(o.t_reached <= t);
    assert!(o.final_z.iter().chain(&o.final_w).all(|x| x.is_finite()));
    assert!((0..o.record.len()).all(|k| o.record.u(k).iter().all(|x| x.is_finite())));
    assert!(w.iter().all(|x| x.is_finite()));
    (t, z, w, reason)
}

#[test]
fn fading_scalar_gain_stops_at_the_sigma_floor() {
    let floor = ControllerOptions {
        min_singular_value: 0.1,
        ..ControllerOptions::default()
    };
    for mode in [
        Mode::Continuous,
        Mode::Sampled {
            ts: 1e-3,
            substeps: 1,
        },
    ] {
        let o = run(1, b2_scalar, floor, mode);
        let (t, z, _, reason) = controller_fault(&o);
        // z1 = t: the first evaluation with 1 − z1 < 0.1 (an RK4 stage, a grid point or a
        // sample instant; 1 − 0.9 rounds below 0.1)
        assert!(
            z[0] >= 0.9 - 1e-12 && z[0] <= 0.9 + 1e-3 + 1e-12,
            "z = {z:?}"
        );
        assert!(1.0 - z[0] < 0.1);
        assert!((z[0] - t).abs() < 1e-9, "t = {t}, z = {z:?}");
        let ControllerFault::IllConditioned {
            sigma_min,
            sigma_floor,
            ..
        } = reason
        else {
            panic!("expected IllConditioned, got {reason:?}");
        };
        assert!((sigma_min - (1.0 - z[0])).abs() < 1e-15);
        assert_eq!(sigma_floor, 0.1);
        let msg = o.stop.fault().unwrap().to_string();
        assert!(
            msg.contains("σ_min") && msg.contains(&format!("t = {t}")),
            "{msg}"
        );
    }
}

#[test]
fn ill_conditioned_matrix_gain_stops_at_max_condition() {
    let opts = ControllerOptions {
        max_condition: 50.0,
        ..ControllerOptions::default()
    };
    let cond = |z1: f64| {
        let sv = DMatrix::from_column_slice(2, 2, &[1.0, 1.0, z1, 1.0]).singular_values();
        sv.max() / sv.min()
    };
    // where cond₂ crosses 50 (bisection on the independent SVD)
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if cond(mid) > 50.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let o = run(2, b2_matrix, opts, Mode::Continuous);
    let (t, z, _, reason) = controller_fault(&o);
    assert!(
        z[0] > hi - 1e-12 && z[0] <= hi + 1e-3,
        "z = {z:?}, crossing at {hi}"
    );
    assert!((z[0] - t).abs() < 1e-9);
    let ControllerFault::IllConditioned {
        condition,
        threshold,
        sigma_min,
        ..
    } = reason
    else {
        panic!("expected IllConditioned, got {reason:?}");
    };
    assert_eq!(threshold, 50.0);
    assert!(condition > 50.0 && (condition - cond(z[0])).abs() <= 1e-9 * condition);
    let sv = DMatrix::from_column_slice(2, 2, &[1.0, 1.0, z[0], 1.0]).singular_values();
    assert!((sigma_min - sv.min()).abs() <= 1e-12);
}
