//! `Rk4Fixed<D>` against `Rk4`: the same bits step for step (a nonlinear system, a clipped
//! last step), the same counters, and the same errors (non-finite derivative, non-finite new
//! state, a dimension mismatch).

use smc_integrate::{FnSystem, IntegrateError, NonFiniteSource, Rk4, Rk4Fixed, Stepper};

fn lorenz(_t: f64, y: &[f64], dy: &mut [f64]) {
    dy[0] = 10.0 * (y[1] - y[0]);
    dy[1] = y[0] * (28.0 - y[2]) - y[1] + (3.0 * _t).sin();
    dy[2] = y[0] * y[1] - 8.0 / 3.0 * y[2];
    dy[3] = -y[3] * y[0].abs().sqrt();
}

#[test]
fn same_bits_and_counters_as_rk4() {
    let mut a = Rk4::new(1e-3, 4).unwrap();
    let mut b = Rk4Fixed::<4>::new(1e-3).unwrap();
    let mut sa = FnSystem::new(4, lorenz);
    let mut sb = FnSystem::new(4, lorenz);
    let (mut ya, mut yb) = ([1.0, 2.0, 3.0, 0.5], [1.0, 2.0, 3.0, 0.5]);
    let (mut ta, mut tb) = (0.0, 0.0);
    // 0.4005 is not a multiple of h: the last step is clipped
    while ta < 0.4005 {
        ta = a.step(&mut sa, ta, &mut ya, 0.4005).unwrap();
        tb = b.step(&mut sb, tb, &mut yb, 0.4005).unwrap();
        assert_eq!(ta.to_bits(), tb.to_bits());
        assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits));
    }
    assert_eq!(ta, 0.4005);
    assert_eq!(a.stats(), b.stats());
    assert_eq!(b.stats().accepted, 401);
    assert_eq!(b.name(), "rk4");
}

#[test]
fn same_errors_as_rk4() {
    // derivative non-finite at the start: an error, y untouched
    let bad = |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = 1.0;
        dy[1] = if y[1] > 1.0 { f64::NAN } else { 1.0 };
    };
    let mut a = Rk4::new(0.1, 2).unwrap();
    let mut b = Rk4Fixed::<2>::new(0.1).unwrap();
    let (mut ya, mut yb) = ([0.0, 2.0], [0.0, 2.0]);
    let ea = a.step(&mut FnSystem::new(2, bad), 0.0, &mut ya, 1.0);
    let eb = b.step(&mut FnSystem::new(2, bad), 0.0, &mut yb, 1.0);
    assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
    assert!(matches!(
        eb,
        Err(IntegrateError::NonFinite {
            component: 1,
            source_kind: NonFiniteSource::Derivative,
            ..
        })
    ));
    assert_eq!(yb, [0.0, 2.0]);
    // a trial stage crosses into the NaN region: the new state is non-finite
    let (mut ya, mut yb) = ([0.0, 0.99], [0.0, 0.99]);
    let ea = a.step(&mut FnSystem::new(2, bad), 0.0, &mut ya, 1.0);
    let eb = b.step(&mut FnSystem::new(2, bad), 0.0, &mut yb, 1.0);
    assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
    assert!(matches!(
        eb,
        Err(IntegrateError::NonFinite {
            source_kind: NonFiniteSource::State,
            ..
        })
    ));
    assert_eq!(ya, yb);
    // wrong length
    let mut y3 = [0.0; 3];
    let e = b.step(&mut FnSystem::new(2, bad), 0.0, &mut y3, 1.0);
    assert!(matches!(e, Err(IntegrateError::DimensionMismatch { .. })));
    assert!(Rk4Fixed::<2>::new(-1.0).is_err());
}

#[test]
fn first_non_finite_entry_is_reported_like_rk4() {
    // several non-finite entries in k1 (∞ at 1, NaN at 3) and, from a trial stage, in the new
    // state: the first one is reported, with its value, as `Rk4` reports it
    let bad = |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = 1.0;
        dy[1] = if y[0] > 0.5 { f64::INFINITY } else { 1.0 };
        dy[2] = if y[0] > 0.01 { f64::NEG_INFINITY } else { 2.0 };
        dy[3] = if y[0] > 0.5 { f64::NAN } else { 3.0 };
    };
    for y0 in [[1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]] {
        let mut a = Rk4::new(0.1, 4).unwrap();
        let mut b = Rk4Fixed::<4>::new(0.1).unwrap();
        let (mut ya, mut yb) = (y0, y0);
        let ea = a.step(&mut FnSystem::new(4, bad), 0.0, &mut ya, 1.0);
        let eb = b.step(&mut FnSystem::new(4, bad), 0.0, &mut yb, 1.0);
        assert!(eb.is_err(), "{eb:?}");
        assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
        assert_eq!(ya.map(f64::to_bits), yb.map(f64::to_bits));
        assert_eq!(yb, y0, "y is left at the state of time t");
    }
}

#[test]
fn steppers_that_check_their_new_state_say_so() {
    // `Simulation` skips its own finiteness check of the state after such steppers
    assert!(Rk4::new(0.1, 2).unwrap().keeps_state_finite());
    assert!(Rk4Fixed::<2>::new(0.1).unwrap().keeps_state_finite());
    assert!(smc_integrate::Euler::new(0.1, 2)
        .unwrap()
        .keeps_state_finite());
    let any: smc_integrate::AnyStepper = Rk4::new(0.1, 2).unwrap().into();
    assert!(any.keeps_state_finite());
    // Dormand–Prince promises nothing (the default)
    let dp = smc_integrate::DormandPrince::new(smc_integrate::DpOptions::default(), 2).unwrap();
    assert!(!dp.keeps_state_finite());
}
