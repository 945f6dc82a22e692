//! A candidate: the scenario file with the decision variables written in, re-read through the
//! whole validation ([`crate::parse`]: ranges, shapes, Assumptions 1–2) and certified by the
//! design analysis ([`crate::design::design_report`]: Assumptions 1–3, QB*, Theorem 1 with the
//! finite-time bound (24), the law's gain conditions). The text that is certified is the text
//! that `tuned.toml` holds, so what is returned is exactly what was checked.

use std::path::Path;

use crate::design::{design_report, Item};
use crate::spec::{Scenario, SurfaceSpec};

use super::spec::{Target, Variable};

/// What a feasible candidate was certified with.
#[derive(Clone, Debug, PartialEq)]
pub struct Certificate {
    /// χ, η, θ of Theorem 1 (eq. 12–13) and the finite-time bound (24) from the file's z1(0),
    /// for the nonlinear surface of eq. (9) (None for other surfaces).
    pub theorem1: Option<[f64; 4]>,
}

/// Sets `path` (a `.`-separated table path ending in a key) in a TOML table.
fn set(table: &mut toml::Table, section: &str, key: &str, x: f64) -> Result<(), String> {
    let t = table
        .get_mut(section)
        .and_then(toml::Value::as_table_mut)
        .ok_or_else(|| format!("the file has no table [{section}]"))?;
    t.insert(key.to_string(), toml::Value::Float(x));
    Ok(())
}

fn set_entry(table: &mut toml::Table, key: &str, i: usize, j: usize, x: f64) -> Result<(), String> {
    let entry = table
        .get_mut("surface")
        .and_then(toml::Value::as_table_mut)
        .and_then(|t| t.get_mut(key))
        .and_then(toml::Value::as_array_mut)
        .and_then(|rows| rows.get_mut(i))
        .and_then(toml::Value::as_array_mut)
        .and_then(|row| row.get_mut(j))
        .ok_or_else(|| format!("surface.{key}[{i}][{j}] is not in the file"))?;
    *entry = toml::Value::Float(x);
    Ok(())
}

/// The scenario text with the values `x` (in the order of `vars`) written in. The rest of the
/// file is kept (comments are not: the text is re-serialised).
pub fn candidate_text(base: &toml::Table, vars: &[Variable], x: &[f64]) -> Result<String, String> {
    let mut t = base.clone();
    for (v, &xi) in vars.iter().zip(x) {
        match &v.target {
            Target::Controller(name) => {
                // Write into the key the file uses when it uses an alias.
                let c = t.get("controller").and_then(toml::Value::as_table);
                let alias = match name.as_str() {
                    "kappa0" => Some("kappa_hat0"),
                    "k_lin" => Some("proportional"),
                    _ => None,
                };
                let key = match alias {
                    Some(a) if c.is_some_and(|c| c.contains_key(a)) => a,
                    _ => name.as_str(),
                };
                set(&mut t, "controller", key, xi)?;
            }
            Target::Alpha => set(&mut t, "surface", "alpha", xi)?,
            Target::Matrix(m, i, j) => set_entry(&mut t, m.key(), *i, *j, xi)?,
        }
    }
    toml::to_string(&t).map_err(|e| format!("cannot write the candidate: {e}"))
}

/// Parses and certifies a candidate text: `Ok` with the checked scenario and its certificate,
/// or `Err(reason)`, `class: details` with class `invalid` (the file's own validation, which
/// includes the law's range rules and Assumptions 1–2), `assumption`, `regular-form`,
/// `theorem1` or `law` (a failed condition of the design analysis).
pub fn certify(file: &Path, text: &str) -> Result<(Scenario, Certificate), String> {
    let sc = crate::parse(file, text).map_err(|e| {
        let msg = match &e {
            crate::ScenarioError::Invalid(d) | crate::ScenarioError::Syntax(d) => {
                format!("{}: {}", d.key, d.message)
            }
            other => crate::error_chain(other),
        };
        format!("invalid: {msg}")
    })?;
    let rep = design_report(&sc).map_err(|e| format!("invalid: {}", crate::error_chain(&e)))?;
    for s in &rep.sections {
        for item in &s.items {
            if let Item::Condition { pass: false, text } = item {
                let class = if s.title.starts_with("Assumption") {
                    "assumption"
                } else if s.title.starts_with("Regular form") {
                    "regular-form"
                } else if s.title.starts_with("Theorem 1") {
                    "theorem1"
                } else {
                    "law"
                };
                return Err(format!("{class}: {text}"));
            }
        }
    }
    let theorem1 = match (&sc.surface, &rep.theorem1) {
        (SurfaceSpec::Nonlinear { .. }, Some(r)) => {
            // Checked here again, independently of how the report words its conditions.
            if !(r.chi > 0.0 && r.eta > 0.0 && r.theta > 0.0) {
                return Err(format!(
                    "theorem1: χ = {}, η = {}, θ = {} must all be > 0 (eq. 12–13)",
                    r.chi, r.eta, r.theta
                ));
            }
            let Some(bound) = rep.finite_time_bound.filter(|b| b.is_finite() && *b >= 0.0) else {
                return Err("theorem1: the finite-time bound (24) is undefined".into());
            };
            Some([r.chi, r.eta, r.theta, bound])
        }
        (SurfaceSpec::Nonlinear { .. }, None) => {
            return Err("theorem1: no Theorem 1 analysis for the nonlinear surface".into())
        }
        _ => None,
    };
    Ok((sc, Certificate { theorem1 }))
}
