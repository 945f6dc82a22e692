//! What identifies a sweep: the *effective* scenario, i.e. the checked [`Scenario`] with every
//! override applied (`--t-final`, …), not the text of the file it came from.
//!
//! Two sweeps whose runs may be pooled into one success rate must simulate the same thing, so
//! the identity is computed from the fields that drive a run: every field of the checked
//! scenario except its free-text `description` and its `source` (file name and text, which
//! still say `t_final = 3.0` after `--t-final 0.2`). Each field is rendered with `{:?}`, which
//! prints every `f64` in Rust's shortest round-trip form, so equal renderings mean equal values
//! and a change of the last bit of any number changes the rendering.
//!
//! The destructuring in [`sections`] is exhaustive on purpose: a field added to [`Scenario`]
//! does not compile here until it is decided whether it belongs to the identity.

use std::collections::BTreeMap;

use crate::spec::Scenario;

/// FNV-1a 64-bit hash of a text, as 16 lowercase hex digits.
pub fn fnv1a(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The canonical rendering of each field of the effective scenario that drives a run, as
/// `(field name, {:?} rendering)`, in declaration order.
pub fn sections(sc: &Scenario) -> Vec<(&'static str, String)> {
    let Scenario {
        name,
        description: _,
        n,
        m,
        plant,
        uncertainty,
        surface,
        controller,
        actuator,
        integrator,
        simulation,
        sweep,
        sliding,
        source: _,
    } = sc;
    let mut v = vec![
        ("name", format!("{name:?}")),
        ("n", format!("{n:?}")),
        ("m", format!("{m:?}")),
        ("plant", format!("{plant:?}")),
        ("uncertainty", format!("{uncertainty:?}")),
        ("surface", format!("{surface:?}")),
        ("controller", format!("{controller:?}")),
        ("actuator", format!("{actuator:?}")),
        ("integrator", format!("{integrator:?}")),
        ("simulation", format!("{simulation:?}")),
        ("sweep", format!("{sweep:?}")),
    ];
    // only when set, so that the identity of every other scenario is unchanged
    if let Some(f) = sliding {
        v.push(("sliding", format!("{f:?}")));
    }
    v
}

/// The canonical rendering of the effective scenario: one `field = rendering` line per
/// entry of [`sections`].
pub fn canonical(sc: &Scenario) -> String {
    sections(sc)
        .into_iter()
        .map(|(k, v)| format!("{k} = {v}\n"))
        .collect()
}

/// The identity of a sweep's scenario, as stored in its manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Identity {
    /// [`fnv1a`] of [`canonical`].
    pub hash: String,
    /// The effective horizon `simulation.t_final` (s), stored in clear so that a difference
    /// can be named.
    pub t_final: f64,
    /// [`fnv1a`] of each entry of [`sections`], so that a difference can be located.
    pub sections: BTreeMap<String, String>,
}

/// The [`Identity`] of the effective scenario `sc`.
pub fn identity(sc: &Scenario) -> Identity {
    Identity {
        hash: fnv1a(&canonical(sc)),
        t_final: sc.simulation.t_final,
        sections: sections(sc)
            .into_iter()
            .map(|(k, v)| (k.to_string(), fnv1a(&v)))
            .collect(),
    }
}

/// The names of the sections whose hashes differ between two section maps (a section present
/// in one map only counts as different).
pub fn differing_sections(
    a: &BTreeMap<String, String>,
    b: &BTreeMap<String, String>,
) -> Vec<String> {
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .cloned()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    const TEXT: &str = r#"
name = "duffing"
description = "one"
[plant]
system = "duffing"
[surface]
kind = "nonlinear"
upsilon = [[0.52]]
lambda = [[5.2]]
gamma = [[8.0]]
alpha = 0.85
[controller]
law = "paper-asta"
k1 = 15.0
k2 = 0.1
k3 = 0.1
delta = 0.85
[simulation]
t_final = 3.0
dt_out = 1e-2
initial_state = [1.0, -5.0]
"#;

    fn load(text: &str) -> Scenario {
        crate::parse(Path::new("x.toml"), text).expect("valid")
    }

    #[test]
    fn identity_sees_the_t_final_override_that_the_text_hash_missed() {
        let a = load(TEXT);
        let mut b = load(TEXT);
        crate::override_t_final(&mut b, 0.2).expect("override");
        // The text is the same; the effective scenario is not.
        assert_eq!(a.source.text, b.source.text);
        let (ia, ib) = (identity(&a), identity(&b));
        assert_ne!(ia.hash, ib.hash);
        assert_eq!((ia.t_final, ib.t_final), (3.0, 0.2));
        assert_eq!(
            differing_sections(&ia.sections, &ib.sections),
            vec!["simulation".to_string()]
        );
    }

    #[test]
    fn identity_ignores_comments_description_and_file_name() {
        let a = load(TEXT);
        let text = TEXT.replace("\"one\"", "\"two\"") + "# a comment\n";
        let b = crate::parse(Path::new("elsewhere.toml"), &text).expect("valid");
        assert_eq!(identity(&a), identity(&b));
        // A one-ulp change of a gain is seen.
        let c = load(&TEXT.replace("k1 = 15.0", "k1 = 15.000000000000002"));
        assert_eq!(
            differing_sections(&identity(&a).sections, &identity(&c).sections),
            vec!["controller".to_string()]
        );
    }
}
