//! The scalar parameter type through JSON (feature `serde`).
#![cfg(feature = "serde")]

use smc_compare::Switching;

#[test]
fn switching_roundtrip_and_alias() {
    let s = Switching::Saturation { phi: 0.05 };
    let text = serde_json::to_string(&s).unwrap();
    assert_eq!(text, r#"{"saturation":{"phi":0.05}}"#);
    assert_eq!(serde_json::from_str::<Switching>(&text).unwrap(), s);
    let old: Switching = serde_json::from_str(r#"{"boundary-layer":{"phi":0.05}}"#).unwrap();
    assert_eq!(old, s);
}
