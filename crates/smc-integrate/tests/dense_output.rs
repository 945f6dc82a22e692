//! Dense output of `DormandPrince` (the DOPRI5 continuous extension): exact at the step ends,
//! fourth order inside a step, and no effect on the steps themselves.

use smc_integrate::{integrate, DormandPrince, DpOptions, FnSystem, Stepper};

fn harmonic() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    // ẋ = v, v̇ = −x: x = cos t, v = −sin t from (1, 0)
    FnSystem::new(2, |_t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -y[0];
    })
}

/// One fixed step of size h from t = 0: the largest interpolation error over θ ∈ [0, 1]
/// against the exact solution, minus nothing (the step's own error is O(h⁶), far below).
fn max_dense_error(h: f64) -> f64 {
    let mut sys = harmonic();
    let mut dp = DormandPrince::new(DpOptions::default(), 2)
        .unwrap()
        .with_dense_output(true);
    let mut y = [1.0, 0.0];
    dp.step_fixed(&mut sys, 0.0, &mut y, h).unwrap();
    assert_eq!(dp.dense_step(), Some((0.0, h)));
    let mut out = [0.0; 2];
    let mut worst = 0.0f64;
    for k in 0..=50 {
        let th = k as f64 / 50.0;
        assert!(dp.dense(th, &mut out));
        let t = th * h;
        worst = worst.max((out[0] - t.cos()).abs().max((out[1] + t.sin()).abs()));
    }
    worst
}

#[test]
fn dense_output_is_fourth_order_and_exact_at_the_ends() {
    // local interpolation error O(h⁵): halving h divides it by ≈ 32
    let e1 = max_dense_error(0.2);
    let e2 = max_dense_error(0.1);
    let ratio = e1 / e2;
    assert!(e1 < 1e-5 && e1 > 0.0, "{e1:e}");
    assert!(
        (24.0..40.0).contains(&ratio),
        "ratio {ratio} (e1 {e1:e}, e2 {e2:e})"
    );

    let mut sys = harmonic();
    let mut dp = DormandPrince::new(DpOptions::default(), 2)
        .unwrap()
        .with_dense_output(true);
    let y0 = [1.0, 0.0];
    let mut y = y0;
    let t1 = dp.step(&mut sys, 0.0, &mut y, 1.0).unwrap();
    let (t0, h) = dp.dense_step().unwrap();
    assert_eq!(t0, 0.0);
    assert_eq!(t1, h);
    let mut out = [0.0; 2];
    dp.dense(0.0, &mut out);
    assert_eq!(out, y0);
    dp.dense(1.0, &mut out);
    for i in 0..2 {
        assert!((out[i] - y[i]).abs() <= 1e-15, "{out:?} vs {y:?}");
    }
}

#[test]
fn dense_output_leaves_the_steps_bit_identical_and_is_off_by_default() {
    let run = |dense: bool| {
        let mut sys = harmonic();
        let mut dp = DormandPrince::new(DpOptions::default(), 2)
            .unwrap()
            .with_dense_output(dense);
        let mut y = [1.0, 0.0];
        integrate(&mut dp, &mut sys, 0.0, 10.0, &mut y).unwrap();
        (y, *dp.stats(), dp.dense_step().is_some())
    };
    let (y0, s0, d0) = run(false);
    let (y1, s1, d1) = run(true);
    assert_eq!(y0.map(f64::to_bits), y1.map(f64::to_bits));
    assert_eq!(s0, s1);
    assert!(!d0 && d1);
    let dp = DormandPrince::new(DpOptions::default(), 2).unwrap();
    assert!(!dp.dense(0.5, &mut [0.0; 2]));
}
