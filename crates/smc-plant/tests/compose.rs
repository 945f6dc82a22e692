//! Plants as model + disturbance composed late: `TimeScaled` and boxed disturbances, and the
//! serde form of the named systems' parameters.

use smc_core::{Disturbance, Plant, PlantInput};
use smc_plant::systems::{chen, duffing, hyper_rossler, lorenz};
use smc_plant::{FnDisturbance, TimeScaled, UncertainPlant, Uncontrolled};

fn rhs<P: Plant<f64>>(p: &mut P, t: f64, z: &[f64], u: &[f64], s: &[f64]) -> Vec<u64> {
    let mut dz = vec![0.0; p.state_dim()];
    p.rhs(t, z, PlantInput { u, s }, &mut dz);
    dz.iter().map(|v| v.to_bits()).collect()
}

/// A point (t, z, u, s) of the Lorenz loop (n = 3, m = 2).
type Point = (f64, [f64; 3], [f64; 2], [f64; 2]);

/// Points of the Lorenz loop.
fn lorenz_points() -> Vec<Point> {
    (0..25)
        .map(|i| {
            let x = i as f64;
            (
                0.37 * x,
                [(0.3 * x).sin() * 5.0, (0.7 * x).cos() * 3.0 - 1.0, 0.2 * x],
                [(1.1 * x).sin(), -(0.5 * x).cos()],
                [0.1 * x - 1.0, (0.9 * x).sin() * 0.3],
            )
        })
        .collect()
}

#[test]
fn time_scaled_equals_the_plant_with_d_at_k_t() {
    let params = lorenz::LorenzParams::default();
    let unc = lorenz::LorenzUncertaintyParams::default();
    for k in [2.5, 0.3, -1.0] {
        let mut scaled = UncertainPlant::new(
            params.model::<f64>().unwrap(),
            TimeScaled::new(unc.disturbance::<f64>().unwrap(), k),
        )
        .unwrap();
        // The same composition with d(k t) written out by hand.
        let d = unc.disturbance::<f64>().unwrap();
        let by_hand = FnDisturbance::new(
            2,
            move |t: f64, z: &[f64], input: PlantInput<'_, f64>, out: &mut [f64]| {
                d.eval(k * t, z, input, out)
            },
        );
        let mut reference = UncertainPlant::new(params.model::<f64>().unwrap(), by_hand).unwrap();
        // And the difference of three whole-plant evaluations that the CLI's
        // FrequencyScaledPlant used: plant(kt) − uncontrolled(kt) + uncontrolled(t), with u = 0
        // in the uncontrolled terms (their input is ignored).
        let mut plain = params.truth::<f64>(&unc).unwrap();
        let mut unc_model = Uncontrolled::new(params.model::<f64>().unwrap());
        for (t, z, u, s) in lorenz_points() {
            let got = rhs(&mut scaled, t, &z, &u, &s);
            assert_eq!(got, rhs(&mut reference, t, &z, &u, &s), "k = {k}, t = {t}");
            let f = |v: Vec<u64>| v.into_iter().map(f64::from_bits).collect::<Vec<_>>();
            let a = f(rhs(&mut plain, k * t, &z, &u, &s));
            let b = f(rhs(&mut unc_model, k * t, &z, &u, &s));
            let c = f(rhs(&mut unc_model, t, &z, &u, &s));
            for (i, g) in f(got).iter().enumerate() {
                let want = a[i] - b[i] + c[i];
                assert!(
                    (g - want).abs() <= 1e-12 * (1.0 + want.abs() + a[i].abs() + b[i].abs()),
                    "k = {k}, t = {t}, component {i}: {g} vs {want}"
                );
            }
        }
    }
}

#[test]
fn time_scaled_by_one_is_bit_identical_to_the_plain_plant() {
    let params = duffing::DuffingParams::default();
    let unc = duffing::DuffingUncertaintyParams::default();
    let mut plain = params.truth::<f64>(&unc).unwrap();
    let mut scaled = UncertainPlant::new(
        params.model::<f64>().unwrap(),
        TimeScaled::new(unc.disturbance::<f64>().unwrap(), 1.0),
    )
    .unwrap();
    for i in 0..50 {
        let x = i as f64;
        let t = 0.123 * x;
        let z = [(0.4 * x).sin() * 2.0, (0.3 * x).cos() * 4.0];
        let u = [(0.8 * x).sin()];
        assert_eq!(
            rhs(&mut scaled, t, &z, &u, &[0.2]),
            rhs(&mut plain, t, &z, &u, &[0.2])
        );
    }
    let ts = TimeScaled::new(unc.disturbance::<f64>().unwrap(), 1.0);
    assert_eq!(ts.factor(), 1.0);
    assert_eq!(Disturbance::<f64>::dim(&ts), 1);
}

#[test]
fn boxed_disturbances_compose_with_any_model() {
    let params = lorenz::LorenzParams::default();
    let unc = lorenz::LorenzUncertaintyParams::default();
    let choose = |scaled: bool| -> Box<dyn Disturbance<f64>> {
        let d = unc.disturbance::<f64>().unwrap();
        if scaled {
            Box::new(TimeScaled::new(d, 2.0))
        } else {
            Box::new(d)
        }
    };
    let mut boxed: UncertainPlant<f64, _, Box<dyn Disturbance<f64>>> =
        UncertainPlant::new(params.model::<f64>().unwrap(), choose(false)).unwrap();
    let mut plain = params.truth::<f64>(&unc).unwrap();
    let mut boxed_scaled: UncertainPlant<f64, _, Box<dyn Disturbance<f64>>> =
        UncertainPlant::new(params.model::<f64>().unwrap(), choose(true)).unwrap();
    let mut scaled = UncertainPlant::new(
        params.model::<f64>().unwrap(),
        TimeScaled::new(unc.disturbance::<f64>().unwrap(), 2.0),
    )
    .unwrap();
    for (t, z, u, s) in lorenz_points() {
        assert_eq!(
            rhs(&mut boxed, t, &z, &u, &s),
            rhs(&mut plain, t, &z, &u, &s)
        );
        assert_eq!(
            rhs(&mut boxed_scaled, t, &z, &u, &s),
            rhs(&mut scaled, t, &z, &u, &s)
        );
    }
}

#[test]
fn parameters_round_trip_through_serde() {
    fn round_trip<P>(p: P)
    where
        P: serde::Serialize + serde::de::DeserializeOwned + PartialEq + core::fmt::Debug,
    {
        let js = serde_json::to_string(&p).unwrap();
        assert_eq!(serde_json::from_str::<P>(&js).unwrap(), p, "{js}");
    }
    round_trip(duffing::DuffingParams::default());
    round_trip(duffing::DuffingUncertaintyParams::default());
    round_trip(lorenz::LorenzParams::default());
    round_trip(lorenz::LorenzUncertaintyParams::default());
    round_trip(chen::ChenParams::default());
    round_trip(chen::ChenUncertaintyParams::default());
    round_trip(hyper_rossler::HyperRosslerParams::default());
    round_trip(hyper_rossler::HyperRosslerUncertaintyParams::default());
    // Field names are the Rust names.
    let v = serde_json::to_value(duffing::DuffingParams::default()).unwrap();
    assert_eq!(v["omega"], 0.68);
    assert_eq!(v["z0"], serde_json::json!([1.0, -5.0]));
}
