//! Parameter types through JSON (feature `serde`), with today's scenario-file aliases.
#![cfg(feature = "serde")]

use smc_control::{
    AdaptationSafeguards, ControllerOptions, FirstOrderSmcParams, PaperAstaGains, Saturation,
    SuperTwistingGains, Switching,
};

#[test]
fn gains_roundtrip_and_aliases() {
    let g = PaperAstaGains::LORENZ;
    let text = serde_json::to_string(&g).unwrap();
    assert_eq!(serde_json::from_str::<PaperAstaGains>(&text).unwrap(), g);
    let aliased: PaperAstaGains =
        serde_json::from_str(r#"{"k1": 2.1, "k2": 0.2, "k3": 10, "delta": 0.15, "kappa0": 1}"#)
            .unwrap();
    assert_eq!(aliased, g);
    assert!(serde_json::from_str::<PaperAstaGains>(
        r#"{"k1": 2.1, "k2": 0.2, "k3": 10, "delta": 0.15, "kappa0": 1, "k4": 0}"#
    )
    .is_err());

    let p: FirstOrderSmcParams =
        serde_json::from_str(r#"{"k": 3, "k_lin": 0.5, "switching": {"tanh": {"phi": 0.1}}}"#)
            .unwrap();
    assert_eq!(p.proportional, 0.5);
    assert_eq!(p.switching, Switching::Tanh { phi: 0.1 });
    let p: FirstOrderSmcParams = serde_json::from_str(r#"{"k": 3, "switching": "sign"}"#).unwrap();
    assert_eq!(p.proportional, 0.0);

    let st = SuperTwistingGains { k1: 1.5, k2: 1.1 };
    let text = serde_json::to_string(&st).unwrap();
    assert_eq!(
        serde_json::from_str::<SuperTwistingGains>(&text).unwrap(),
        st
    );
}

#[test]
fn options_defaults() {
    let o: ControllerOptions = serde_json::from_str("{}").unwrap();
    assert_eq!(o, ControllerOptions::default());
    let o: ControllerOptions = serde_json::from_str(r#"{"saturation": {"u_max": 5}}"#).unwrap();
    assert_eq!(o.saturation, Some(Saturation::new(5.0)));
    let a: AdaptationSafeguards = serde_json::from_str(r#"{"leakage": 0.1}"#).unwrap();
    assert_eq!(a.kappa_max, f64::INFINITY);
    assert_eq!(a.leakage, 0.1);
}
