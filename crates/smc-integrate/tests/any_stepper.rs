//! `AnyStepper` forwards to the concrete steppers: same states (bit for bit), same statistics.

use smc_integrate::{
    AnyStepper, DormandPrince, DpOptions, Euler, FnSystem, IntegrateError, OdeSystem, Rk4, Stepper,
    StepperConfig,
};

/// A forced, damped oscillator: time-dependent and nonlinear enough for Dormand–Prince to
/// reject some steps.
fn system() -> impl OdeSystem {
    FnSystem::new(2, |t: f64, y: &[f64], dy: &mut [f64]| {
        dy[0] = y[1];
        dy[1] = -0.3 * y[1] - 4.0 * y[0] - y[0] * y[0] * y[0] + (3.0 * t).sin();
    })
}

/// A trajectory and the stepper's statistics.
type Run = (Vec<(u64, [u64; 2])>, smc_integrate::Stats);

/// States (as bits) and times after every step from t = 0 to t = 5.
fn trajectory<St: Stepper>(st: &mut St) -> Vec<(u64, [u64; 2])> {
    let mut sys = system();
    let mut y = [1.0, -0.5];
    let mut t = 0.0;
    let mut out = Vec::new();
    while t < 5.0 {
        t = st.step(&mut sys, t, &mut y, 5.0).unwrap();
        out.push((t.to_bits(), [y[0].to_bits(), y[1].to_bits()]));
    }
    out
}

fn dp_options() -> DpOptions {
    DpOptions {
        rtol: 1e-5,
        atol: 1e-8,
        ..DpOptions::default()
    }
}

#[test]
fn bit_identical_to_the_concrete_steppers() {
    let cases: Vec<(StepperConfig, Box<dyn Fn() -> Run>)> = vec![
        (
            StepperConfig::Euler { h: 1e-3 },
            Box::new(|| {
                let mut s = Euler::new(1e-3, 2).unwrap();
                (trajectory(&mut s), *s.stats())
            }),
        ),
        (
            StepperConfig::Rk4 { h: 7e-3 },
            Box::new(|| {
                let mut s = Rk4::new(7e-3, 2).unwrap();
                (trajectory(&mut s), *s.stats())
            }),
        ),
        (
            StepperConfig::Dopri5(dp_options()),
            Box::new(|| {
                let mut s = DormandPrince::new(dp_options(), 2).unwrap();
                (trajectory(&mut s), *s.stats())
            }),
        ),
    ];
    for (cfg, concrete) in cases {
        let mut any = cfg.build(2).unwrap();
        let got = trajectory(&mut any);
        let (want, stats) = concrete();
        assert_eq!(got, want, "{}", cfg.name());
        assert_eq!(*any.stats(), stats, "{}", cfg.name());
        assert!(stats.accepted > 0 && stats.rhs_evals > 0);
        assert_eq!(any.name(), cfg.name());
        assert_eq!(any.config(), cfg);
        assert_eq!(any.dim(), 2);
    }
}

#[test]
fn stats_pass_through_and_reset() {
    let mut any = StepperConfig::Dopri5(dp_options()).build(2).unwrap();
    trajectory(&mut any);
    let s = *any.stats();
    assert!(
        s.rejected > 0,
        "the test system should make dopri5 reject a step: {s:?}"
    );
    let AnyStepper::Dopri5(inner) = &any else {
        panic!("not dopri5")
    };
    assert_eq!(*inner.stats(), s);
    any.reset();
    assert_eq!(*any.stats(), smc_integrate::Stats::default());
    // After a reset the run repeats exactly.
    let again = trajectory(&mut any);
    let mut fresh = DormandPrince::new(dp_options(), 2).unwrap();
    assert_eq!(again, trajectory(&mut fresh));
}

#[test]
fn names_fixed_steps_and_substeps() {
    let e = StepperConfig::Euler { h: 0.01 };
    let r = StepperConfig::Rk4 { h: 0.004 };
    let d = StepperConfig::Dopri5(DpOptions::default());
    assert_eq!([e.name(), r.name(), d.name()], ["euler", "rk4", "dopri5"]);
    assert_eq!(e.fixed_step(), Some(0.01));
    assert_eq!(r.fixed_step(), Some(0.004));
    assert_eq!(d.fixed_step(), None);
    assert_eq!(r.build(3).unwrap().fixed_step(), Some(0.004));
    assert_eq!(d.build(3).unwrap().fixed_step(), None);
    assert_eq!(e.substeps_per_sample(0.05), 5);
    assert_eq!(r.substeps_per_sample(0.001), 1);
    assert_eq!(d.substeps_per_sample(0.05), 1);
    assert_eq!(
        AnyStepper::from(Rk4::new(0.1, 1).unwrap()).config(),
        StepperConfig::Rk4 { h: 0.1 }
    );
}

#[test]
fn invalid_parameters_are_rejected_at_build() {
    let err = StepperConfig::Rk4 { h: -1.0 }.build(1).unwrap_err();
    assert!(matches!(
        err,
        IntegrateError::InvalidParameter { name: "h", .. }
    ));
    let bad = DpOptions {
        atol: 0.0,
        ..DpOptions::default()
    };
    let err = StepperConfig::Dopri5(bad).build(1).unwrap_err();
    assert!(matches!(
        err,
        IntegrateError::InvalidParameter { name: "atol", .. }
    ));
}

#[test]
fn config_serde_round_trip() {
    let r = StepperConfig::Rk4 { h: 1e-4 };
    let js = serde_json::to_string(&r).unwrap();
    assert_eq!(js, r#"{"method":"rk4","h":0.0001}"#);
    assert_eq!(serde_json::from_str::<StepperConfig>(&js).unwrap(), r);
    let d: StepperConfig = serde_json::from_str(r#"{"method":"dopri5","rtol":1e-3}"#).unwrap();
    assert_eq!(
        d,
        StepperConfig::Dopri5(DpOptions {
            rtol: 1e-3,
            ..DpOptions::default()
        })
    );
    let e: StepperConfig = serde_json::from_str(r#"{"method":"euler","h":0.5}"#).unwrap();
    assert_eq!(e, StepperConfig::Euler { h: 0.5 });
}
