//! The simulator against closed loops with analytic solutions, convergence orders, the
//! Euler continuous/sampled identity, faults and metrics on hand-computable signals.

mod support;

use proptest::prelude::*;
use smc_integrate::{DormandPrince, DpOptions, Euler, Rk4};
use smc_sim::{
    simulate, Component, ConfigError, Fault, Flow, Metrics, Mode, Record, RunCounters, SimOptions,
    Simulation, StopReason,
};
use support::{Adaptive, Gain, Pi, Relay, Scalar};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// ż = a z + b u, u = -k z  ⇒  z(t) = z0 exp((a - b k) t).
#[test]
fn scalar_linear_feedback_matches_exponential_rk4() {
    let (a, b, k, z0) = (0.5, 2.0, 1.5, 3.0);
    let opts = SimOptions::new(0.0, 4.0, 0.05);
    let mut rk = Rk4::new(1e-3, 1).unwrap();
    let out = simulate(Scalar::new(a, b), Gain::new(k), &mut rk, &[z0], &opts).unwrap();
    assert!(out.stop.is_completed(), "{:?}", out.stop);
    assert_eq!(out.record.len(), 81);
    assert_eq!(out.record.capacity(), 81, "record reallocated");
    for j in 0..out.record.len() {
        let t = out.record.t(j);
        let exact = z0 * ((a - b * k) * t).exp();
        assert!(
            rel(out.record.z(j)[0], exact) < 1e-11,
            "t = {t}: {} vs {exact}",
            out.record.z(j)[0]
        );
        // u and s recorded at the same point
        assert!((out.record.u(j)[0] + k * out.record.z(j)[0]).abs() < 1e-15);
        assert_eq!(out.record.s(j)[0], out.record.z(j)[0]);
    }
    assert!((out.record.t(80) - 4.0).abs() == 0.0);
    // 4000 RK4 steps, 4 evaluations each
    assert_eq!(out.metrics.rhs_evals, 16_000);
    assert_eq!(out.metrics.accepted_steps, 4000);
}

fn final_error_scalar<St: smc_integrate::Stepper>(mut st: St) -> f64 {
    let (a, b, k, z0) = (0.3, 1.0, 2.3, 1.0);
    let opts = SimOptions::new(0.0, 2.0, 0.5);
    let out = simulate(Scalar::new(a, b), Gain::new(k), &mut st, &[z0], &opts).unwrap();
    assert!(out.stop.is_completed());
    (out.final_z[0] - z0 * ((a - b * k) * 2.0).exp()).abs()
}

#[test]
fn convergence_orders_euler_1_rk4_4() {
    let e1 = final_error_scalar(Euler::new(1e-2, 1).unwrap());
    let e2 = final_error_scalar(Euler::new(5e-3, 1).unwrap());
    let r = e1 / e2;
    assert!((1.9..2.1).contains(&r), "Euler ratio {r}");
    let e1 = final_error_scalar(Rk4::new(4e-2, 1).unwrap());
    let e2 = final_error_scalar(Rk4::new(2e-2, 1).unwrap());
    let r = e1 / e2;
    assert!((14.0..18.0).contains(&r), "RK4 ratio {r}");
}

/// PI with a constant disturbance d: ż = (a - kp) z - ki w + d, ẇ = z. With a - kp = -3,
/// ki = 2 the eigenvalues are -1, -2.
fn pi_exact(t: f64, z0: f64, w0: f64, d: f64) -> (f64, f64) {
    let zd0 = -3.0 * z0 - 2.0 * w0 + d;
    let c2 = -(z0 + zd0);
    let c1 = z0 - c2;
    let z = c1 * (-t).exp() + c2 * (-2.0 * t).exp();
    let zd = -c1 * (-t).exp() - 2.0 * c2 * (-2.0 * t).exp();
    (z, (-3.0 * z - zd + d) / 2.0)
}

fn pi_setup() -> (Scalar, Pi) {
    let mut p = Scalar::new(1.0, 1.0);
    p.d = 0.7;
    (
        p,
        Pi {
            kp: 4.0,
            ki: 2.0,
            w0: -0.4,
            t_bad: f64::INFINITY,
        },
    )
}

#[test]
fn pi_with_memory_matches_analytic_solution() {
    let (p, c) = pi_setup();
    let opts = SimOptions::new(0.0, 6.0, 0.1);
    let mut sim = Simulation::new(p, c, &opts).unwrap();
    assert_eq!(sim.ode_dim(), 2);
    let mut rk = Rk4::new(1e-3, 2).unwrap();
    let out = sim.run(&mut rk, &[1.2]).unwrap();
    assert!(out.stop.is_completed());
    assert_eq!(out.record.memory_name(0), "integral");
    for j in 0..out.record.len() {
        let (z, w) = pi_exact(out.record.t(j), 1.2, -0.4, 0.7);
        assert!(
            (out.record.z(j)[0] - z).abs() < 1e-11,
            "z at {}",
            out.record.t(j)
        );
        assert!(
            (out.record.w(j)[0] - w).abs() < 1e-11,
            "w at {}",
            out.record.t(j)
        );
    }
    // integral action: the memory settles at d / ki
    assert!((out.final_w[0] - 0.35).abs() < 1e-2);
}

/// Sampled data, ZOH: u_k = -k z_k held, so z(t_k + τ) = e^{aτ} z_k + (e^{aτ} - 1)/a · b u_k.
#[test]
fn sampled_mode_matches_exact_zoh_recurrence_including_off_sample_grid_points() {
    let (a, b, k, z0, ts) = (0.8, 1.0, 3.0, 2.0, 0.05);
    // dt_out = 0.0725 is not a multiple of Ts: grid points fall inside sample intervals
    let opts = SimOptions::new(0.0, 2.0, 0.0725).with_mode(Mode::Sampled { ts, substeps: 10 });
    let mut sim = Simulation::new(Scalar::new(a, b), Gain::new(k), &opts).unwrap();
    assert_eq!(sim.ode_dim(), 1);
    let mut rk = Rk4::new(ts / 10.0, 1).unwrap();
    let out = sim.run(&mut rk, &[z0]).unwrap();
    assert!(out.stop.is_completed());
    let phi = |tau: f64, zk: f64| {
        let e = (a * tau).exp();
        e * zk + (e - 1.0) / a * b * (-k * zk)
    };
    for j in 0..out.record.len() {
        let t = out.record.t(j);
        let kk = (t / ts + 1e-9).floor();
        let mut zk = z0;
        for _ in 0..kk as usize {
            zk = phi(ts, zk);
        }
        let exact = phi(t - kk * ts, zk);
        assert!(
            (out.record.z(j)[0] - exact).abs() < 1e-9 * (1.0 + exact.abs()),
            "t = {t}"
        );
        // the recorded u is the held one, -k z_k
        assert!(
            (out.record.u(j)[0] + k * zk).abs() < 1e-9,
            "held u at t = {t}"
        );
    }
    // 40 sample instants in (0, 2], plus the one at t0
    assert_eq!(out.metrics.controller_evals, 41);
    // 10 sub-steps per sample; the 14 grid times k·0.0725 with k odd fall inside a sub-step
    // and split it (no slivers from rounding)
    assert_eq!(out.metrics.accepted_steps, 414);
}

/// The plant sees the controller's s; in sampled mode the *held* s.
#[test]
fn plant_sees_s_continuous_and_held_s_sampled() {
    let mut p = Scalar::new(0.0, 0.0);
    p.cs = -1.0; // ż = -s = -z
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    let mut rk = Rk4::new(1e-3, 1).unwrap();
    let out = simulate(p.clone(), Gain::new(0.0), &mut rk, &[1.0], &opts).unwrap();
    assert!((out.final_z[0] - (-1.0f64).exp()).abs() < 1e-12);
    let ts = 0.1;
    let opts = opts.with_mode(Mode::Sampled { ts, substeps: 4 });
    let mut rk = Rk4::new(ts / 4.0, 1).unwrap();
    let out = simulate(p, Gain::new(0.0), &mut rk, &[1.0], &opts).unwrap();
    // held s: z_{k+1} = z_k - Ts z_k exactly (constant rhs on each interval)
    for j in 0..out.record.len() {
        let exact = (1.0 - ts).powi(j as i32);
        assert!((out.record.z(j)[0] - exact).abs() < 1e-13, "k = {j}");
    }
}

/// Sampled with the ZOH converges to the continuous loop at first order in Ts.
#[test]
fn sampled_converges_to_continuous_first_order_in_ts() {
    let err = |ts: f64| {
        let (p, c) = pi_setup();
        let opts = SimOptions::new(0.0, 3.0, 0.5).with_mode(Mode::Sampled { ts, substeps: 4 });
        let mut rk = Rk4::new(ts / 4.0, 1).unwrap();
        let out = simulate(p, c, &mut rk, &[1.2], &opts).unwrap();
        let (z, _) = pi_exact(3.0, 1.2, -0.4, 0.7);
        (out.final_z[0] - z).abs()
    };
    let (e1, e2, e3) = (err(0.01), err(0.005), err(0.0025));
    let (r1, r2) = (e1 / e2, e2 / e3);
    // first order: ratios tend to 2 (from above here, the O(Ts²) term has the same sign)
    assert!(
        (1.9..2.2).contains(&r1) && (1.9..2.1).contains(&r2),
        "ratios {r1} {r2}"
    );
    assert!(
        (r2 - 2.0).abs() < (r1 - 2.0).abs(),
        "ratios {r1} {r2} do not approach 2"
    );
}

fn parity(
    k: f64,
    g: f64,
    w_max: f64,
    a: f64,
    z0: f64,
    ts: f64,
    steps_out: usize,
) -> (Record, Record) {
    let c = Adaptive { k, g, w_max };
    let t_final = ts * (steps_out * 10) as f64;
    let base = SimOptions::new(0.0, t_final, ts * steps_out as f64);
    let mut eu = Euler::new(ts, 2).unwrap();
    let cont = simulate(Scalar::new(a, 1.0), c.clone(), &mut eu, &[z0], &base).unwrap();
    assert!(cont.stop.is_completed(), "{:?}", cont.stop);
    let mut eu = Euler::new(ts, 1).unwrap();
    let samp = simulate(
        Scalar::new(a, 1.0),
        c,
        &mut eu,
        &[z0],
        &base.with_mode(Mode::Sampled { ts, substeps: 1 }),
    )
    .unwrap();
    assert!(samp.stop.is_completed(), "{:?}", samp.stop);
    (cont.record, samp.record)
}

fn assert_records_equal(a: &Record, b: &Record, tol: f64) {
    assert_eq!(a.len(), b.len());
    for j in 0..a.len() {
        assert!((a.t(j) - b.t(j)).abs() <= 1e-12);
        for (x, y) in a
            .z(j)
            .iter()
            .zip(b.z(j))
            .chain(a.u(j).iter().zip(b.u(j)))
            .chain(a.w(j).iter().zip(b.w(j)))
        {
            assert!(
                (x - y).abs() <= tol * (1.0 + x.abs()),
                "row {j}: {x} vs {y}"
            );
        }
    }
}

/// Continuous mode with Euler at h = Ts is the sampled-data loop with one Euler sub-step:
/// both compute u_k, ẇ_k at (t_k, z_k, w_k) and advance z, w by Ts times the derivatives.
#[test]
fn euler_continuous_equals_sampled_one_substep_with_projection() {
    // w_max = 1.3 makes the projection active during the run
    let (c, s) = parity(0.5, 4.0, 1.3, 1.0, 1.5, 1e-2, 10);
    assert_records_equal(&c, &s, 1e-12);
    let w_last = c.w(c.len() - 1)[0];
    assert_eq!(w_last, 1.3, "projection was not exercised");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn euler_parity_property(k in 0.1f64..3.0, g in 0.0f64..5.0, w_max in 1.0f64..4.0,
                             a in -1.0f64..1.0, z0 in -2.0f64..2.0, ts in 1e-3f64..2e-2) {
        let (c, s) = parity(k, g, w_max, a, z0, ts, 5);
        assert_records_equal(&c, &s, 1e-11);
    }

    #[test]
    fn rk4_matches_exponential_property(a in -2.0f64..1.0, b in -2.0f64..2.0, k in -1.0f64..3.0,
                                        z0 in -5.0f64..5.0) {
        let opts = SimOptions::new(0.0, 1.0, 0.25);
        let mut rk = Rk4::new(1e-3, 1).unwrap();
        let out = simulate(Scalar::new(a, b), Gain::new(k), &mut rk, &[z0], &opts).unwrap();
        let exact = z0 * (a - b * k).exp();
        prop_assert!((out.final_z[0] - exact).abs() <= 1e-10 * (1.0 + exact.abs()));
        // metric invariants
        let m = &out.metrics;
        let umax = m.max_abs_u[0];
        let first = out.record.u(0)[0];
        let last = out.record.u(out.record.len() - 1)[0];
        prop_assert!(m.total_variation_u[0] >= (last - first).abs() - 1e-12);
        prop_assert!(umax >= first.abs() && umax >= last.abs());
        let zmax = (0..out.record.len()).map(|j| out.record.z(j)[0].abs()).fold(0.0, f64::max);
        prop_assert!(m.iae <= zmax * 1.0 + 1e-12);
        prop_assert!(m.ise <= zmax * zmax + 1e-12);
        prop_assert!(m.itae <= m.iae + 1e-12); // t - t0 <= 1 on [0, 1]
    }
}

#[test]
fn nan_plant_stops_with_time_component_and_partial_record() {
    let mut p = Scalar::new(-1.0, 0.0);
    p.t_nan = 0.505;
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    let mut eu = Euler::new(1e-2, 1).unwrap();
    let out = simulate(p.clone(), Gain::new(0.0), &mut eu, &[1.0], &opts).unwrap();
    match &out.stop {
        StopReason::Fault(Fault::NonFinite {
            t,
            component,
            last_t,
            last_z,
            ..
        }) => {
            assert_eq!(*component, Component::State(0));
            assert!((0.505..=0.52).contains(t), "t = {t}");
            assert!((last_t - 0.51).abs() < 1e-9, "last_t = {last_t}");
            // Euler: z = (1 - h)^51
            assert!((last_z[0] - 0.99f64.powi(51)).abs() < 1e-12);
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
    // grid points 0, 0.1, …, 0.5 were recorded, nothing after
    assert_eq!(out.record.len(), 6);
    assert!((out.record.t(5) - 0.5).abs() < 1e-12);
    assert!((out.t_reached - 0.51).abs() < 1e-9);
    assert!(out.final_z[0].is_finite());
    let msg = out.stop.fault().unwrap().to_string();
    assert!(msg.contains("state z[0]") && msg.contains("0.51"), "{msg}");

    // sampled mode: same plant, same verdict
    let opts = opts.with_mode(Mode::Sampled {
        ts: 0.02,
        substeps: 2,
    });
    let mut eu = Euler::new(1e-2, 1).unwrap();
    let out = simulate(p, Gain::new(0.0), &mut eu, &[1.0], &opts).unwrap();
    let f = out.stop.fault().expect("fault");
    assert!(
        matches!(
            f,
            Fault::NonFinite {
                component: Component::State(0),
                ..
            }
        ),
        "{f}"
    );
    assert!((0.505..=0.52).contains(&f.time()));
    assert_eq!(out.record.len(), 6);
}

#[test]
fn nan_control_is_named_as_control() {
    let mut c = Gain::new(1.0);
    c.t_bad = 0.3025;
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    // RK4 h = 0.01: the second stage of the step from 0.30 evaluates at 0.305
    let mut rk = Rk4::new(1e-2, 1).unwrap();
    let out = simulate(Scalar::new(0.0, 1.0), c.clone(), &mut rk, &[1.0], &opts).unwrap();
    match &out.stop {
        StopReason::Fault(Fault::NonFinite {
            t,
            component,
            last_t,
            last_z,
            ..
        }) => {
            assert_eq!(*component, Component::Control(0));
            assert!((t - 0.305).abs() < 1e-9, "t = {t}");
            assert!((last_t - 0.30).abs() < 1e-9);
            assert!((last_z[0] - (-0.3f64).exp()).abs() < 1e-9);
        }
        other => panic!("expected NonFinite control, got {other:?}"),
    }
    assert_eq!(out.record.len(), 4);

    // sampled: the first sample instant at or after 0.3025 is 0.31
    let opts = opts.with_mode(Mode::Sampled {
        ts: 0.01,
        substeps: 1,
    });
    let mut rk = Rk4::new(1e-2, 1).unwrap();
    let out = simulate(Scalar::new(0.0, 1.0), c, &mut rk, &[1.0], &opts).unwrap();
    match &out.stop {
        StopReason::Fault(Fault::NonFinite {
            t,
            component,
            last_t,
            ..
        }) => {
            assert_eq!(*component, Component::Control(0));
            assert!(
                (t - 0.31).abs() < 1e-9 && (last_t - 0.31).abs() < 1e-9,
                "t = {t}"
            );
        }
        other => panic!("expected NonFinite control, got {other:?}"),
    }
    assert_eq!(out.record.len(), 4);
}

#[test]
fn nan_memory_is_named_with_its_label() {
    let (p, mut c) = pi_setup();
    c.t_bad = 0.25;
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    let mut eu = Euler::new(1e-2, 2).unwrap();
    let out = simulate(p.clone(), c.clone(), &mut eu, &[1.0], &opts).unwrap();
    let f = out.stop.fault().expect("fault");
    match f {
        Fault::NonFinite {
            component: Component::Memory(0, label),
            t,
            ..
        } => {
            assert_eq!(label.name, "integral");
            assert!((0.25..=0.27).contains(t), "t = {t}");
        }
        other => panic!("{other:?}"),
    }
    assert!(f.to_string().contains("memory w[0] (integral)"));
    assert_eq!(out.record.len(), 3);
    // sampled: ẇ at the sample instant 0.25 is NaN
    let opts = opts.with_mode(Mode::Sampled {
        ts: 0.05,
        substeps: 1,
    });
    let mut eu = Euler::new(0.05, 1).unwrap();
    let out = simulate(p, c, &mut eu, &[1.0], &opts).unwrap();
    match out.stop.fault().expect("fault") {
        Fault::NonFinite {
            component: Component::Memory(0, _),
            t,
            ..
        } => {
            assert!((t - 0.25).abs() < 1e-9, "t = {t}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn divergence_bound_stops_near_ln_bound() {
    // ż = z, no control: ‖z‖ = e^t crosses 10 at ln 10
    let mut opts = SimOptions::new(0.0, 5.0, 0.5);
    opts.divergence_bound = 10.0;
    let mut rk = Rk4::new(1e-3, 1).unwrap();
    let out = simulate(
        Scalar::new(1.0, 0.0),
        Gain::new(0.0),
        &mut rk,
        &[1.0],
        &opts,
    )
    .unwrap();
    match out.stop.fault() {
        Some(Fault::Diverged { t, norm, bound }) => {
            assert!(*t >= 10f64.ln() && *t <= 10f64.ln() + 1.001e-3, "t = {t}");
            assert!(*norm > 10.0 && *bound == 10.0);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(out.record.len(), 5); // 0, 0.5, …, 2.0
}

#[test]
fn step_budget_and_observer_stop() {
    let mut opts = SimOptions::new(0.0, 1.0, 0.1);
    opts.max_steps = 50;
    let mut eu = Euler::new(1e-2, 1).unwrap();
    let out = simulate(
        Scalar::new(-1.0, 1.0),
        Gain::new(1.0),
        &mut eu,
        &[1.0],
        &opts,
    )
    .unwrap();
    match out.stop.fault() {
        Some(Fault::StepBudgetExhausted { t, steps, budget }) => {
            assert_eq!(*steps, 50);
            assert_eq!(*budget, "simulation");
            assert!((t - 0.5).abs() < 1e-9);
        }
        other => panic!("{other:?}"),
    }
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    let mut sim = Simulation::new(Scalar::new(-1.0, 1.0), Gain::new(1.0), &opts).unwrap();
    let mut eu = Euler::new(1e-2, 1).unwrap();
    let mut seen = 0;
    let mut obs = |s: &smc_sim::Sample<'_>| {
        seen += 1;
        if s.t >= 0.35 {
            Flow::Stop
        } else {
            Flow::Continue
        }
    };
    let out = sim.run_with_observer(&mut eu, &[1.0], &mut obs).unwrap();
    assert_eq!(seen, 5);
    match out.stop {
        StopReason::Observer { t } => assert!((t - 0.4).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
}

#[test]
fn dormand_prince_completes_on_smooth_loop_and_stops_promptly_on_relay() {
    let (p, c) = pi_setup();
    let opts = SimOptions::new(0.0, 6.0, 0.1);
    let dpo = DpOptions {
        rtol: 1e-10,
        atol: 1e-12,
        ..DpOptions::default()
    };
    let mut dp = DormandPrince::new(dpo, 2).unwrap();
    let out = simulate(p, c, &mut dp, &[1.2], &opts).unwrap();
    assert!(out.stop.is_completed());
    for j in 0..out.record.len() {
        let (z, _) = pi_exact(out.record.t(j), 1.2, -0.4, 0.7);
        assert!((out.record.z(j)[0] - z).abs() < 1e-8);
    }
    // a relay law: the step collapses at z = 0 (t = 0.5); it must stop with an error naming
    // the time, within a bounded amount of work
    let dpo = DpOptions {
        rtol: 1e-8,
        atol: 1e-10,
        h_min: 1e-10,
        max_steps: 20_000,
        ..DpOptions::default()
    };
    let mut dp = DormandPrince::new(dpo, 1).unwrap();
    let opts = SimOptions::new(0.0, 2.0, 0.1);
    let out = simulate(Scalar::new(0.0, 1.0), Relay, &mut dp, &[0.5], &opts).unwrap();
    let f = out
        .stop
        .fault()
        .expect("the relay must defeat error control");
    assert!(
        matches!(
            f,
            Fault::StepUnderflow { .. }
                | Fault::StepBudgetExhausted {
                    budget: "integrator",
                    ..
                }
        ),
        "{f}"
    );
    assert!((f.time() - 0.5).abs() < 1e-3, "{f}");
    assert!(out.metrics.rhs_evals <= 7 * 20_000 + 1);
    assert_eq!(out.record.len(), 6);
}

#[test]
fn config_errors_carry_numbers() {
    let e = Simulation::new(
        Scalar::new(0.0, 1.0),
        Gain::new(1.0),
        &SimOptions::new(1.0, 0.5, 0.1),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            ConfigError::InvalidOption {
                name: "t_final",
                ..
            }
        ),
        "{e}"
    );
    let e = SimOptions::new(0.0, 1.0, -0.1).validate().unwrap_err();
    assert!(e.to_string().contains("dt_out = -0.1"), "{e}");
    let e = SimOptions::new(0.0, 1.0, 0.1)
        .with_mode(Mode::Sampled {
            ts: 0.01,
            substeps: 0,
        })
        .validate()
        .unwrap_err();
    assert!(matches!(
        e,
        ConfigError::InvalidOption {
            name: "substeps",
            ..
        }
    ));
    let mut sim = Simulation::new(
        Scalar::new(0.0, 1.0),
        Gain::new(1.0),
        &SimOptions::new(0.0, 1.0, 0.1),
    )
    .unwrap();
    let mut eu = Euler::new(0.1, 1).unwrap();
    let e = sim.run(&mut eu, &[1.0, 2.0]).unwrap_err();
    assert_eq!(
        e,
        ConfigError::DimensionMismatch {
            what: "initial state z0",
            expected: 1,
            got: 2
        }
    );
    let e = sim.run(&mut eu, &[f64::NAN]).unwrap_err();
    assert!(matches!(e, ConfigError::NonFiniteInitial { index: 0, .. }));
    // a stepper of the wrong dimension is reported as an integrator fault at t0
    let mut eu = Euler::new(0.1, 3).unwrap();
    let out = sim.run(&mut eu, &[1.0]).unwrap();
    assert!(matches!(out.stop.fault(), Some(Fault::Integrator { t, .. }) if *t == 0.0));
    // ... keeping the integrator's error itself as the source
    let fault = out.stop.fault().unwrap();
    assert!(matches!(
        fault,
        Fault::Integrator {
            source: smc_integrate::IntegrateError::DimensionMismatch {
                expected: 3,
                got: 1,
                ..
            },
            ..
        }
    ));
    let src = std::error::Error::source(fault).expect("a source");
    assert!(fault.to_string().ends_with(&src.to_string()), "{fault}");
}

#[test]
fn config_errors_name_their_option() {
    let opt = |o: SimOptions| o.validate().unwrap_err().option();
    assert_eq!(opt(SimOptions::new(0.0, -1.0, 0.1)), Some("t_final"));
    assert_eq!(opt(SimOptions::new(0.0, 1.0, 0.0)), Some("dt_out"));
    let mut o = SimOptions::new(0.0, 1.0, 0.1);
    o.divergence_bound = -1.0;
    assert_eq!(opt(o), Some("divergence_bound"));
    let mut o = SimOptions::new(0.0, 1.0, 0.1);
    o.reach_eps = f64::NAN;
    assert_eq!(opt(o), Some("reach_eps"));
    let o = SimOptions::new(0.0, 1.0, 0.1).with_mode(Mode::Sampled {
        ts: -1.0,
        substeps: 1,
    });
    assert_eq!(opt(o), Some("ts"));
    let mut o = SimOptions::new(0.0, 1.0, 1e-9);
    o.max_grid_points = 100;
    let e = o.validate().unwrap_err();
    assert!(matches!(e, ConfigError::GridTooLarge { .. }));
    assert_eq!(e.option(), Some("dt_out"));
    let e = ConfigError::NonFiniteInitial {
        what: "z0",
        index: 0,
        value: f64::NAN,
    };
    assert_eq!(e.option(), None);
}

/// Metrics on a hand-made record: ‖z‖ = [1, 0.5, 0.005, 0.02, 0.005, 0.0005] at t = 0..5,
/// u = [0, 1, -1, 2, 2, 0].
#[test]
fn metrics_on_hand_computable_signals() {
    let mut r = Record::with_capacity(6, 2, 1, 0, vec![]);
    let zn = [1.0, 0.5, 0.005, 0.02, 0.005, 0.0005];
    let u = [0.0, 1.0, -1.0, 2.0, 2.0, 0.0];
    for k in 0..6 {
        // z = ‖z‖ (0.6, 0.8): norm is ‖z‖
        let z = [0.6 * zn[k], 0.8 * zn[k]];
        r.push(k as f64, &z, &[u[k]], &[zn[k] * 0.1], &[]);
    }
    let m = Metrics::from_record(&r, 1e-3, RunCounters::default());
    assert_eq!(m.convergence_time_1e2, Some(4.0));
    assert_eq!(m.convergence_time_1e3, Some(5.0));
    // s = 0.1 ‖z‖ = [0.1, 0.05, 5e-4, 2e-3, 5e-4, 5e-5] → below 1e-3 from t = 4
    assert_eq!(m.reaching_time, Some(4.0));
    let iae: f64 = (0..5).map(|k| 0.5 * (zn[k] + zn[k + 1])).sum();
    assert!((m.iae - iae).abs() < 1e-15);
    let ise: f64 = (0..5)
        .map(|k| 0.5 * (zn[k] * zn[k] + zn[k + 1] * zn[k + 1]))
        .sum();
    assert!((m.ise - ise).abs() < 1e-15);
    let itae: f64 = (0..5)
        .map(|k| 0.5 * (k as f64 * zn[k] + (k + 1) as f64 * zn[k + 1]))
        .sum();
    assert!((m.itae - itae).abs() < 1e-15);
    assert_eq!(m.max_abs_u, vec![2.0]);
    assert_eq!(m.total_variation_u, vec![1.0 + 2.0 + 3.0 + 0.0 + 2.0]);
    // ∫u² trapezoid: (0+1)/2 + (1+1)/2 + (1+4)/2 + (4+4)/2 + (4+0)/2 = 10
    assert!((m.control_energy - 10.0).abs() < 1e-15);
    assert_eq!(m.final_kappa_hat, None);
    assert!((m.final_norm_z - 0.0005).abs() < 1e-15);
    // never below: None
    let mut r = Record::with_capacity(2, 1, 1, 0, vec![]);
    r.push(0.0, &[0.0], &[0.0], &[0.0], &[]);
    r.push(1.0, &[1.0], &[0.0], &[0.0], &[]);
    let m = Metrics::from_record(&r, 1e-2, RunCounters::default());
    assert_eq!(m.convergence_time_1e2, None);
    assert_eq!(m.reaching_time, Some(0.0));
}

#[test]
fn final_kappa_hat_is_taken_from_the_labelled_memory() {
    let c = Adaptive {
        k: 1.0,
        g: 2.0,
        w_max: 10.0,
    };
    let opts = SimOptions::new(0.0, 1.0, 0.1);
    let mut rk = Rk4::new(1e-3, 2).unwrap();
    let out = simulate(Scalar::new(0.5, 1.0), c, &mut rk, &[1.0], &opts).unwrap();
    assert_eq!(out.metrics.final_kappa_hat, Some(out.final_w[0]));
    assert!(out.final_w[0] > 1.0);
}

/// A record the machine cannot hold is refused (`ConfigError::RecordTooLarge`), never an abort:
/// the reservation is fallible.
#[test]
fn record_beyond_memory_is_a_config_error() {
    let labels = Vec::new();
    let r = smc_sim::Record::try_with_capacity(usize::MAX / 4, 1000, 1000, 0, labels);
    assert!(r.is_err());
    let ok = smc_sim::Record::try_with_capacity(10, 2, 1, 2, Vec::new());
    assert!(ok.is_ok());
}
