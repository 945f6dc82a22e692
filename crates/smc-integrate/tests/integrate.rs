//! Known solutions, convergence orders, error handling and bookkeeping of the steppers.

use proptest::prelude::*;
use smc_integrate::{
    integrate, DormandPrince, DpOptions, Euler, FnSystem, IntegrateError, NonFiniteSource,
    OdeSystem, Rk4, Stepper,
};

/// ẏ = −λ y.
struct Decay {
    lambda: f64,
    evals: u64,
}
impl OdeSystem for Decay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        self.evals += 1;
        dy[0] = -self.lambda * y[0];
    }
}

/// ẍ = −ω² x as [x, v].
struct Oscillator {
    omega: f64,
}
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = y[1];
        dy[1] = -self.omega * self.omega * y[0];
    }
}

/// ẏ = −2 t y, y(0) = 1 ⇒ y = exp(−t²) (time-dependent linear).
fn gauss() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(1, |t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = -2.0 * t * y[0]
    })
}

fn dp(rtol: f64, atol: f64) -> DormandPrince {
    DormandPrince::new(
        DpOptions {
            rtol,
            atol,
            ..DpOptions::default()
        },
        1,
    )
    .unwrap()
}

fn osc_error<St: Stepper>(st: &mut St, t1: f64) -> f64 {
    let omega = 2.0;
    let mut sys = Oscillator { omega };
    let mut y = [1.0, 0.0];
    integrate(st, &mut sys, 0.0, t1, &mut y).unwrap();
    let (ex, ev) = ((omega * t1).cos(), -omega * (omega * t1).sin());
    ((y[0] - ex).powi(2) + (y[1] - ev).powi(2)).sqrt()
}

#[test]
fn exponential_decay_all_methods() {
    let exact = (-1.5f64).exp();
    let mut sys = Decay {
        lambda: 1.5,
        evals: 0,
    };
    let mut y = [1.0];
    integrate(
        &mut Euler::new(1e-4, 1).unwrap(),
        &mut sys,
        0.0,
        1.0,
        &mut y,
    )
    .unwrap();
    assert!((y[0] - exact).abs() < 1e-4, "euler {}", y[0]);
    let mut y = [1.0];
    integrate(&mut Rk4::new(1e-2, 1).unwrap(), &mut sys, 0.0, 1.0, &mut y).unwrap();
    assert!((y[0] - exact).abs() < 1e-9, "rk4 {}", y[0]);
    let mut y = [1.0];
    let mut d = dp(1e-10, 1e-12);
    integrate(&mut d, &mut sys, 0.0, 1.0, &mut y).unwrap();
    assert!((y[0] - exact).abs() < 1e-9, "dp {}", y[0]);
}

#[test]
fn harmonic_oscillator_and_time_dependent_linear() {
    assert!(osc_error(&mut Rk4::new(1e-3, 2).unwrap(), 3.0) < 1e-10);
    let mut d = DormandPrince::new(
        DpOptions {
            rtol: 1e-9,
            atol: 1e-12,
            ..DpOptions::default()
        },
        2,
    )
    .unwrap();
    assert!(osc_error(&mut d, 3.0) < 1e-7);

    for t1 in [0.5f64, 1.0, 2.0] {
        let exact = (-t1 * t1).exp();
        let mut y = [1.0];
        integrate(
            &mut Rk4::new(1e-3, 1).unwrap(),
            &mut gauss(),
            0.0,
            t1,
            &mut y,
        )
        .unwrap();
        assert!((y[0] - exact).abs() < 1e-11, "rk4 t1={t1}");
        let mut y = [1.0];
        integrate(&mut dp(1e-9, 1e-12), &mut gauss(), 0.0, t1, &mut y).unwrap();
        assert!((y[0] - exact).abs() < 1e-8, "dp t1={t1}: {}", y[0] - exact);
    }
}

/// Error ratio when h halves: 2^p for a method of order p.
#[test]
fn convergence_orders_from_error_ratios() {
    let t1 = 2.0;
    let e = |h: f64| osc_error(&mut Euler::new(h, 2).unwrap(), t1);
    let r = e(1e-4) / e(5e-5);
    assert!((1.9..2.1).contains(&r), "euler ratio {r}");

    let e = |h: f64| osc_error(&mut Rk4::new(h, 2).unwrap(), t1);
    let r = e(0.02) / e(0.01);
    assert!((15.0..17.0).contains(&r), "rk4 ratio {r}");

    // DP5 fixed-step via step_fixed.
    let e = |h: f64| {
        let n = (t1 / h).round() as usize;
        let mut d = DormandPrince::new(DpOptions::default(), 2).unwrap();
        let mut sys = Oscillator { omega: 2.0 };
        let mut y = [1.0, 0.0];
        let mut t = 0.0;
        for _ in 0..n {
            d.step_fixed(&mut sys, t, &mut y, h).unwrap();
            t += h;
        }
        let (ex, ev) = ((2.0 * t1).cos(), -2.0 * (2.0 * t1).sin());
        ((y[0] - ex).powi(2) + (y[1] - ev).powi(2)).sqrt()
    };
    let r = e(0.1) / e(0.05);
    assert!((28.0..36.0).contains(&r), "dp5 ratio {r}");
    let r2 = e(0.05) / e(0.025);
    assert!((28.0..36.0).contains(&r2), "dp5 ratio {r2}");
}

/// The embedded local error estimate is O(h⁵): ratio ≈ 32 when h halves. (Pure absolute
/// weights: with rtol > 0 the weight of a component starting at 0 scales with h itself.)
#[test]
fn dp_local_error_estimate_order() {
    let est = |h: f64| {
        let o = DpOptions {
            rtol: 0.0,
            atol: 1.0,
            ..DpOptions::default()
        };
        let mut d = DormandPrince::new(o, 2).unwrap();
        let mut y = [1.0, 0.0];
        d.step_fixed(&mut Oscillator { omega: 2.0 }, 0.0, &mut y, h)
            .unwrap()
    };
    let r = est(0.1) / est(0.05);
    assert!((28.0..36.0).contains(&r), "local estimate ratio {r}");
}

/// Adaptive DP: global error tracks the tolerance and shrinks with it.
#[test]
fn dp_tolerance_scaling_and_stats() {
    let mut errs = vec![];
    for tol in [1e-5, 1e-7, 1e-9] {
        let mut d = DormandPrince::new(
            DpOptions {
                rtol: tol,
                atol: tol,
                ..DpOptions::default()
            },
            2,
        )
        .unwrap();
        let err = osc_error(&mut d, 5.0);
        let s = *d.stats();
        assert!(err < 20.0 * tol, "tol {tol}: err {err}");
        // Exact bookkeeping: 1 (starting-step probe) + 7 per accepted-or-first attempt,
        // 6 per retry (k1 reused) — with no FSAL reuse, every accepted step starts anew.
        assert_eq!(s.rhs_evals, 1 + 7 * s.accepted + 6 * s.rejected, "{s:?}");
        assert!(s.accepted > 0);
        errs.push((err, s.accepted));
    }
    assert!(errs[0].0 > errs[2].0 * 10.0, "{errs:?}");
    assert!(errs[2].1 > errs[0].1, "{errs:?}");
}

#[test]
fn fixed_steps_end_exactly_at_t_end() {
    let mut e = Rk4::new(0.3, 1).unwrap();
    let mut sys = Decay {
        lambda: 1.0,
        evals: 0,
    };
    let mut y = [1.0];
    let mut t = 0.0;
    let mut n = 0;
    while t < 1.0 {
        t = e.step(&mut sys, t, &mut y, 1.0).unwrap();
        n += 1;
    }
    assert_eq!(t, 1.0);
    assert_eq!(n, 4); // 0.3, 0.6, 0.9, 1.0
    assert_eq!(e.stats().rhs_evals, 16);
    assert_eq!(sys.evals, 16);
    // t ≥ t_end does nothing.
    assert_eq!(e.step(&mut sys, 1.0, &mut y, 1.0).unwrap(), 1.0);
    assert_eq!(sys.evals, 16);
    // An interval that is a multiple of h takes exactly that many steps (no sliver step).
    let mut eu = Euler::new(0.1, 1).unwrap();
    integrate(&mut eu, &mut sys, 0.0, 1.0, &mut y).unwrap();
    assert_eq!(eu.stats().accepted, 10);
}

/// ẏ = −10 sgn(y): a discontinuous rhs. DP must finish or fail promptly with bounded work.
#[test]
fn discontinuous_rhs_is_bounded() {
    let mut calls = 0u64;
    let mut sys = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| {
        calls += 1;
        dy[0] = if y[0] > 0.0 {
            -10.0
        } else if y[0] < 0.0 {
            10.0
        } else {
            0.0
        };
    });
    let max_steps = 20_000;
    let mut d = DormandPrince::new(
        DpOptions {
            max_steps,
            ..DpOptions::default()
        },
        1,
    )
    .unwrap();
    let mut y = [1.0];
    let start = std::time::Instant::now();
    let res = integrate(&mut d, &mut sys, 0.0, 2.0, &mut y);
    let elapsed = start.elapsed();
    match res {
        Ok(()) => assert!(
            y[0].abs() < 1e-3,
            "finished away from the switching line: {}",
            y[0]
        ),
        Err(IntegrateError::StepUnderflow { .. })
        | Err(IntegrateError::StepBudgetExhausted { .. }) => {}
        Err(e) => panic!("unexpected error {e}"),
    }
    let s = *d.stats();
    eprintln!("sign rhs: {res:?} after {elapsed:?}, {s:?}, y = {}", y[0]);
    assert_eq!(calls, s.rhs_evals);
    assert!(calls <= 7 * max_steps + 1, "{calls} rhs calls");
    assert!(s.accepted + s.rejected <= max_steps);
    assert!(elapsed.as_secs_f64() < 2.0, "took {elapsed:?}");
    assert!(y[0].is_finite());
}

/// Stiff decay toward cos t: explicit DP needs h ≈ 3.3e-6 for stability; a small budget makes
/// it fail with StepBudgetExhausted instead of grinding.
#[test]
fn stiff_rhs_exhausts_budget() {
    let mut sys = FnSystem::new(1, |t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = -1e6 * (y[0] - t.cos())
    });
    let mut d = DormandPrince::new(
        DpOptions {
            max_steps: 2000,
            ..DpOptions::default()
        },
        1,
    )
    .unwrap();
    let mut y = [0.0];
    let err = integrate(&mut d, &mut sys, 0.0, 10.0, &mut y).unwrap_err();
    eprintln!("stiff: {err}");
    match err {
        IntegrateError::StepBudgetExhausted { t, steps } => {
            assert_eq!(steps, 2000);
            assert!(t > 0.0 && t < 1.0, "t = {t}");
            assert!(err.to_string().contains("2000"), "{err}");
        }
        e => panic!("unexpected {e}"),
    }
    assert!(d.stats().rhs_evals <= 7 * 2000 + 1);
    assert!(
        (y[0] - 1.0).abs() < 1e-2,
        "state stayed near the slow manifold: {}",
        y[0]
    );
}

#[test]
fn blow_up_fails_cleanly() {
    // ẏ = y², y(0) = 1 blows up at t = 1.
    let mut sys = FnSystem::new(1, |_t: f64, y: &[f64], dy: &mut [f64]| dy[0] = y[0] * y[0]);
    let mut d = dp(1e-6, 1e-9);
    let mut y = [1.0];
    let r = integrate(&mut d, &mut sys, 0.0, 2.0, &mut y);
    assert!(r.is_err(), "integrated through a singularity: y = {}", y[0]);
    assert!(y[0].is_finite());
    assert!(d.stats().accepted + d.stats().rejected < 100_000);
}

fn nan_after_half() -> FnSystem<impl FnMut(f64, &[f64], &mut [f64])> {
    FnSystem::new(2, |t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = -y[0];
        dy[1] = if t > 0.5 { f64::NAN } else { 1.0 };
    })
}

#[test]
fn nan_injection_is_reported() {
    let mut d = DormandPrince::new(DpOptions::default(), 2).unwrap();
    let mut y = [1.0, 0.0];
    let err = integrate(&mut d, &mut nan_after_half(), 0.0, 1.0, &mut y).unwrap_err();
    match err {
        IntegrateError::NonFinite { t, component, .. } => {
            assert_eq!(component, 1);
            assert!(t > 0.5 - 1e-9 && t <= 1.0, "t = {t}");
        }
        e => panic!("expected NonFinite, got {e}"),
    }
    assert!(y.iter().all(|v| v.is_finite()), "y was corrupted: {y:?}");
    assert!(err.to_string().contains("component 1"), "{err}");

    for name in ["euler", "rk4"] {
        let mut y = [1.0, 0.0];
        let err = match name {
            "euler" => integrate(
                &mut Euler::new(0.01, 2).unwrap(),
                &mut nan_after_half(),
                0.0,
                1.0,
                &mut y,
            ),
            _ => integrate(
                &mut Rk4::new(0.01, 2).unwrap(),
                &mut nan_after_half(),
                0.0,
                1.0,
                &mut y,
            ),
        }
        .unwrap_err();
        match err {
            IntegrateError::NonFinite {
                t, component: 1, ..
            } => assert!((0.49..0.52).contains(&t), "{name}: t = {t}"),
            e => panic!("{name}: {e}"),
        }
        assert!(y.iter().all(|v| v.is_finite()), "{name}: {y:?}");
    }

    // A NaN derivative at the initial state is reported at once as a derivative fault.
    let mut sys = FnSystem::new(1, |_t: f64, _y: &[f64], dy: &mut [f64]| dy[0] = f64::NAN);
    let mut d = DormandPrince::new(DpOptions::default(), 1).unwrap();
    let e = d.step(&mut sys, 0.0, &mut [1.0], 1.0).unwrap_err();
    assert!(matches!(
        e,
        IntegrateError::NonFinite {
            t: 0.0,
            component: 0,
            source_kind: NonFiniteSource::Derivative,
            ..
        }
    ));
    assert_eq!(d.stats().rhs_evals, 1);
}

#[test]
fn dimension_and_parameter_errors() {
    let mut sys = Oscillator { omega: 1.0 };
    let mut y3 = [0.0; 3];
    let mut rk = Rk4::new(0.1, 2).unwrap();
    assert!(matches!(
        rk.step(&mut sys, 0.0, &mut y3, 1.0),
        Err(IntegrateError::DimensionMismatch {
            expected: 2,
            got: 3,
            ..
        })
    ));
    let mut d = DormandPrince::new(DpOptions::default(), 3).unwrap();
    let e = d.step(&mut sys, 0.0, &mut [0.0; 2], 1.0).unwrap_err();
    assert!(
        e.to_string().contains('3') && e.to_string().contains('2'),
        "{e}"
    );
    assert!(Euler::new(0.0, 1).is_err());
    assert!(Rk4::new(f64::NAN, 1).is_err());
    for o in [
        DpOptions {
            atol: 0.0,
            ..Default::default()
        },
        DpOptions {
            rtol: -1.0,
            ..Default::default()
        },
        DpOptions {
            h_min: 1.0,
            h_max: 0.5,
            ..Default::default()
        },
        DpOptions {
            h_init: 1e-20,
            ..Default::default()
        },
        DpOptions {
            max_steps: 0,
            ..Default::default()
        },
    ] {
        let e = DormandPrince::new(o, 1).unwrap_err();
        assert!(matches!(e, IntegrateError::InvalidParameter { .. }), "{e}");
    }
    let mut rk = Rk4::new(0.1, 2).unwrap();
    assert!(integrate(&mut rk, &mut sys, 1.0, 0.0, &mut [0.0; 2]).is_err());
}

#[test]
fn step_underflow_names_t_and_h() {
    // h_min large relative to what the tolerance needs ⇒ underflow on a fast transient.
    let mut sys = FnSystem::new(1, |t: f64, _y: &[f64], dy: &mut [f64]| {
        dy[0] = if t < 0.3 { 0.0 } else { 1e6 * (1e3 * t).sin() }
    });
    let mut d = DormandPrince::new(
        DpOptions {
            rtol: 1e-10,
            atol: 1e-12,
            h_init: 0.1,
            h_min: 1e-3,
            h_max: 0.1,
            max_steps: 10_000,
        },
        1,
    )
    .unwrap();
    let e = integrate(&mut d, &mut sys, 0.0, 1.0, &mut [0.0]).unwrap_err();
    match e {
        IntegrateError::StepUnderflow { t, h, h_min } => {
            assert!(h < h_min && h_min == 1e-3);
            assert!((0.2..0.31).contains(&t), "t = {t}");
        }
        e => panic!("{e}"),
    }
}

/// The caller modifies y between steps (projection); DP must use the modified y. With FSAL
/// reuse enabled the change is detected, so both variants give identical results.
#[test]
fn projection_between_steps_and_fsal_reuse() {
    let run = |reuse: bool| {
        let mut d = DormandPrince::new(
            DpOptions {
                rtol: 1e-8,
                atol: 1e-10,
                ..DpOptions::default()
            },
            2,
        )
        .unwrap()
        .with_fsal_reuse(reuse);
        let mut sys = FnSystem::new(2, |_t: f64, y: &[f64], dy: &mut [f64]| {
            dy[0] = 1.0;
            dy[1] = -y[1];
        });
        let mut y = [0.0, 1.0];
        let mut t = 0.0;
        let mut projections = 0;
        while t < 3.0 {
            t = d.step(&mut sys, t, &mut y, 3.0).unwrap();
            if y[0] > 1.0 {
                y[0] = 1.0; // clamp, like κ̂ ≤ κ̂_max
                projections += 1;
            }
        }
        (y, *d.stats(), projections)
    };
    let (y0, s0, p0) = run(false);
    let (y1, s1, p1) = run(true);
    assert_eq!(y0, y1);
    assert_eq!(p0, p1);
    assert!(p0 > 0);
    assert_eq!(y0[0], 1.0);
    assert!((y0[1] - (-3.0f64).exp()).abs() < 1e-7);
    assert_eq!(s0.accepted, s1.accepted);
    assert!(
        s1.rhs_evals < s0.rhs_evals,
        "reuse saved nothing: {s0:?} {s1:?}"
    );
    // Reuse saves one evaluation per step except the first and those after a projection
    // (the final step is projected too but has no successor).
    assert_eq!(
        s0.rhs_evals - s1.rhs_evals,
        s0.accepted - 1 - (p0 as u64 - 1),
        "{s0:?} {s1:?}"
    );
}

#[test]
fn reset_restores_budget() {
    let mut d = DormandPrince::new(
        DpOptions {
            max_steps: 5,
            h_max: 0.01,
            ..DpOptions::default()
        },
        1,
    )
    .unwrap();
    let mut sys = Decay {
        lambda: 1.0,
        evals: 0,
    };
    let mut y = [1.0];
    assert!(integrate(&mut d, &mut sys, 0.0, 1.0, &mut y).is_err());
    d.reset();
    assert_eq!(*d.stats(), Default::default());
    let t = d.step(&mut sys, 0.05, &mut y, 1.0).unwrap();
    assert!((t - 0.06).abs() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// DP on ẏ = −λ y never steps past t_end, ends exactly there and meets the tolerance.
    #[test]
    fn dp_decay_matches_analytic(lambda in 0.1f64..5.0, y0 in -10.0f64..10.0, t1 in 0.01f64..4.0) {
        let mut d = dp(1e-8, 1e-10);
        let mut sys = Decay { lambda, evals: 0 };
        let mut y = [y0];
        let mut t = 0.0;
        while t < t1 {
            let tn = d.step(&mut sys, t, &mut y, t1).unwrap();
            prop_assert!(tn > t && tn <= t1);
            t = tn;
        }
        prop_assert_eq!(t, t1);
        let exact = y0 * (-lambda * t1).exp();
        prop_assert!((y[0] - exact).abs() <= 1e-6 * (1.0 + exact.abs()), "{} vs {}", y[0], exact);
    }

    /// RK4 reproduces a cubic polynomial exactly (its rhs is a quadratic in t).
    #[test]
    fn rk4_exact_for_cubics(a in -3.0f64..3.0, b in -3.0f64..3.0, h in 0.01f64..0.5) {
        // ẏ = 3a t² + 2b t ⇒ y = a t³ + b t²
        let mut sys = FnSystem::new(1, move |t: f64, _y: &[f64], dy: &mut [f64]| dy[0] = 3.0 * a * t * t + 2.0 * b * t);
        let mut y = [0.0];
        integrate(&mut Rk4::new(h, 1).unwrap(), &mut sys, 0.0, 2.0, &mut y).unwrap();
        let exact = 8.0 * a + 4.0 * b;
        prop_assert!((y[0] - exact).abs() < 1e-10 * (1.0 + exact.abs()));
    }
}

/// Which of RK4's four stage times `t` is, for a step of size `h` from `t0`.
fn rk4_stage(t: f64, t0: f64, h: f64) -> usize {
    if t == t0 {
        1
    } else if t == t0 + 0.5 * h {
        2 // (stages 2 and 3 share this time; the test systems tell them apart by y)
    } else {
        4
    }
}

#[test]
fn rk4_non_finite_stages_report_the_first_bad_component() {
    let (t0, h) = (0.25, 0.125);
    // k1 non-finite in component 2 only: a derivative fault at t0 naming component 2 (not 0).
    let mut sys = FnSystem::new(4, |_t: f64, _y: &[f64], dy: &mut [f64]| {
        dy.copy_from_slice(&[1.0, 2.0, f64::NEG_INFINITY, f64::NAN]);
    });
    let mut rk = Rk4::new(h, 4).unwrap();
    let mut y = [1.0, 2.0, 3.0, 4.0];
    let e = rk.step(&mut sys, t0, &mut y, 1.0).unwrap_err();
    assert_eq!(
        e,
        IntegrateError::NonFinite {
            t: t0,
            component: 2,
            value: f64::NEG_INFINITY,
            source_kind: NonFiniteSource::Derivative,
        }
    );
    assert_eq!(y, [1.0, 2.0, 3.0, 4.0]);

    // A trial stage (k2 or k3) non-finite is not itself an error: the step goes on, and the new
    // state is checked. Here k2 is +∞ in component 3 and k3 is NaN in component 1, so the first
    // non-finite component of y + h/6 (k1 + 2k2 + 2k3 + k4) is 1 (NaN) at t0 + h. Every stage
    // still gets a complete trial state: the last stage sees only finite entries in components
    // 0 and 2 (checked through dy[0], dy[2]).
    let mut seen = Vec::new();
    let mut sys = FnSystem::new(4, |t: f64, y: &[f64], dy: &mut [f64]| {
        let stage = rk4_stage(t, t0, h);
        seen.push((stage, y[0], y[2]));
        dy.copy_from_slice(&[1.0, 1.0, 1.0, 1.0]);
        // stage 2 is the first call at t0 + h/2 (y[3] still finite), stage 3 the second
        if stage == 2 && y[3].is_finite() {
            dy[3] = f64::INFINITY;
        } else if stage == 2 {
            dy[1] = f64::NAN;
        }
    });
    let mut rk = Rk4::new(h, 4).unwrap();
    let mut y = [1.0, 2.0, 3.0, 4.0];
    let e = rk.step(&mut sys, t0, &mut y, 1.0).unwrap_err();
    match e {
        IntegrateError::NonFinite {
            t,
            component,
            value,
            source_kind,
        } => {
            assert_eq!(
                (t, component, source_kind),
                (t0 + h, 1, NonFiniteSource::State)
            );
            assert!(value.is_nan(), "{value}");
        }
        e => panic!("{e}"),
    }
    assert_eq!(y, [1.0, 2.0, 3.0, 4.0], "y must keep the state of t0");
    assert_eq!(seen.len(), 4);
    // trial states of components 0 and 2 are y + c·h·1 for c = 0, ½, ½, 1 (all finite)
    for (&(_, y0, y2), c) in seen.iter().zip([0.0, 0.5, 0.5, 1.0]) {
        assert_eq!((y0, y2), (1.0 + c * h, 3.0 + c * h));
    }
    assert_eq!(rk.stats().rhs_evals, 4);
    assert_eq!(rk.stats().accepted, 0);
}
