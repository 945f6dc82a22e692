//! Parameter and report types through JSON (feature `serde`).
#![cfg(all(feature = "serde", feature = "std"))]

use smc_surface::theorem1::DesignTargets;
use smc_surface::JacobianForm;

#[test]
fn jacobian_form_and_targets_roundtrip() {
    assert_eq!(
        serde_json::to_string(&JacobianForm::Paper).unwrap(),
        "\"paper\""
    );
    let j: JacobianForm = serde_json::from_str("\"exact\"").unwrap();
    assert_eq!(j, JacobianForm::Exact);
    let t = DesignTargets {
        chi: 2.0,
        eta: 1.5,
        theta: 0.05,
        alpha: 0.75,
    };
    let text = serde_json::to_string(&t).unwrap();
    assert_eq!(
        serde_json::from_str::<DesignTargets<f64>>(&text).unwrap(),
        t
    );
    assert!(serde_json::from_str::<DesignTargets<f64>>(
        r#"{"chi": 2, "eta": 1, "theta": 1, "alpha": 0.5, "beta": 1}"#
    )
    .is_err());
}

#[test]
fn theorem1_report_serializes() {
    let a11 = nalgebra::DMatrix::from_row_slice(1, 1, &[-8.0]);
    let a12 = nalgebra::DMatrix::from_row_slice(1, 2, &[8.0, 0.0]);
    let t = DesignTargets {
        chi: 2.0,
        eta: 1.5,
        theta: 0.05,
        alpha: 0.75,
    };
    let d = smc_surface::theorem1::design(&a11, &a12, t).unwrap();
    let report = d.analyze(&a11, &a12, 1e-9).unwrap();
    let text = serde_json::to_string(&report).unwrap();
    assert!(text.contains("\"chi\""), "{text}");
    assert!(serde_json::to_string(&d).unwrap().contains("\"upsilon\""));
}
