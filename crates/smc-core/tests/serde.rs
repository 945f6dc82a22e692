//! `Switching` through JSON (feature `serde`).
#![cfg(feature = "serde")]

use smc_core::Switching;

#[test]
fn switching_roundtrip_and_alias() {
    for s in [
        Switching::Sign,
        Switching::Saturation { phi: 0.25 },
        Switching::Tanh { phi: 0.5 },
    ] {
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(serde_json::from_str::<Switching>(&text).unwrap(), s);
    }
    assert_eq!(serde_json::to_string(&Switching::Sign).unwrap(), "\"sign\"");
    let aliased: Switching = serde_json::from_str(r#"{"sat": {"phi": 0.1}}"#).unwrap();
    assert_eq!(aliased, Switching::Saturation { phi: 0.1 });
    assert!(serde_json::from_str::<Switching>(r#"{"tanh": {"phi": 0.1, "k": 2}}"#).is_err());
}
