//! `system = "custom"`: the expressions of `[plant]` and `kind = "expression"` of
//! `[uncertainty]`. Each expression is compiled here once, so every syntax error, unknown
//! name, forbidden `u`/`s` is reported at its dotted key with the column inside the
//! expression (finiteness at z(0) is checked after validation, `crate::build::check_custom`).

use std::collections::BTreeMap;

use super::V;
use crate::expr::{self, ExprError, Layout, Scope};
use crate::raw::RawExpr;
use crate::spec::{
    num, CustomSpec, LinearExprSpec, Nonlinearity, PlantSpec, ScenarioError, Source,
};

/// Largest n of a custom plant (every expression is compiled and evaluated per RHS).
pub const MAX_CUSTOM_STATES: usize = 1000;

/// An expression error at `key`: `"column C of `text`: message"`. When the expression is
/// written in the file as a one-line string without escapes (`"…"` or `'…'`), the reported
/// file position is that of column C inside it (so `FILE:LINE:COL` points at the offending
/// character); otherwise it is the position of the value.
pub(crate) fn expr_error(src: &Source, key: &str, text: &str, e: &ExprError) -> ScenarioError {
    let mut err = src.invalid(
        key,
        format!("column {} of \"{text}\": {}", e.col, e.message),
    );
    if let ScenarioError::Invalid(d) = &mut err {
        if let Some(p) = d.pos {
            if let Some(line) = src.text.lines().nth(p.line - 1) {
                let rest: String = line.chars().skip(p.col - 1).collect();
                let plain = ['"', '\''].into_iter().any(|q| {
                    rest.strip_prefix(q)
                        .and_then(|r| r.strip_prefix(text))
                        .is_some_and(|r| r.starts_with(q))
                        && (q == '\'' || !text.contains('\\'))
                });
                if plain {
                    d.pos = Some(crate::locate::LineCol {
                        line: p.line,
                        col: p.col + e.col,
                    });
                }
            }
        }
    }
    err
}

fn param_table(
    v: &V<'_>,
    key: &str,
    t: Option<BTreeMap<String, f64>>,
    x_states: bool,
) -> Result<Vec<(String, f64)>, ScenarioError> {
    let mut out = Vec::new();
    for (name, x) in t.unwrap_or_default() {
        let k = format!("{key}.{name}");
        let ident = name
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ident {
            return Err(v.src.invalid(
                k,
                "a parameter name must be letters, digits and `_`, starting with a letter or `_`",
            ));
        }
        if expr::is_reserved(&name) {
            return Err(v.src.invalid(
                k,
                format!("`{name}` is reserved (a variable t, z1…, u1…, s1…, the constants pi, e, or a function)"),
            ));
        }
        if x_states && expr::is_x_variable(&name) {
            return Err(v.src.invalid(
                k,
                format!("`{name}` is reserved (a state x1…xn of the file's coordinates)"),
            ));
        }
        out.push((name, v.finite(&k, x)?));
    }
    Ok(out)
}

/// Named parameter values, sorted by name.
type Params = Vec<(String, f64)>;

/// `[plant.params]` and the truth plant's values (`[plant.truth_params]` applied).
fn model_and_truth_params(
    v: &V<'_>,
    params: Option<BTreeMap<String, f64>>,
    truth_params: Option<BTreeMap<String, f64>>,
    x_states: bool,
) -> Result<(Params, Params), ScenarioError> {
    let params = param_table(v, "plant.params", params, x_states)?;
    let overrides = param_table(v, "plant.truth_params", truth_params, x_states)?;
    let mut truth = params.clone();
    for (name, x) in overrides {
        match truth.iter_mut().find(|(p, _)| *p == name) {
            Some(slot) => slot.1 = x,
            None => {
                return Err(v.src.invalid(
                    format!("plant.truth_params.{name}"),
                    format!(
                        "`{name}` is not in [plant.params] (truth_params changes the value of a parameter the model has; got {} for it)",
                        num(x)
                    ),
                ))
            }
        }
    }
    Ok((params, truth))
}

/// The variables and parameters that a plant's expressions see: `z1…zn` for a custom plant,
/// the file's coordinates `x1…xn` for a `system = "linear"` plant.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ExprPlant<'a> {
    /// n, m.
    pub layout: Layout,
    /// The truth plant's values.
    pub truth_params: &'a [(String, f64)],
    /// `'z'` or `'x'`.
    pub state: char,
}

impl<'a> ExprPlant<'a> {
    /// The expression context of a custom or linear plant (`None` for the named systems).
    pub fn of(plant: &'a PlantSpec) -> Option<Self> {
        match plant {
            PlantSpec::Custom(c) => Some(Self {
                layout: Layout { n: c.n, m: c.m },
                truth_params: &c.truth_params,
                state: 'z',
            }),
            PlantSpec::Linear {
                a, b, nonlinearity, ..
            } => {
                let truth_params: &[_] = match nonlinearity {
                    Nonlinearity::Expression(e) => &e.truth_params,
                    _ => &[],
                };
                Some(Self {
                    layout: Layout {
                        n: a.rows,
                        m: b.cols,
                    },
                    truth_params,
                    state: 'x',
                })
            }
            _ => None,
        }
    }
}

/// The scope of the nonlinearity `f(t, x)` of a linear plant: neither u nor s, states x.
pub(crate) fn linear_f_scope<'a>(layout: Layout, params: &'a [(String, f64)]) -> Scope<'a> {
    Scope {
        layout,
        allow_u: false,
        allow_s: false,
        params,
        what: "the nonlinearity f(t, x)",
        state: 'x',
    }
}

/// `plant.f`, `[plant.params]` and `[plant.truth_params]` of `system = "linear"` (n states,
/// m inputs); `named` is the `nonlinearity` key's choice other than "none", which `f` may not
/// join. `None` when the file has none of the three keys.
pub(super) fn linear_expressions(
    v: &V<'_>,
    (n, m): (usize, usize),
    f: Option<Vec<String>>,
    params: Option<BTreeMap<String, f64>>,
    truth_params: Option<BTreeMap<String, f64>>,
    named: Option<&str>,
) -> Result<Option<LinearExprSpec>, ScenarioError> {
    if f.is_none() && params.is_none() && truth_params.is_none() {
        return Ok(None);
    }
    if let (Some(_), Some(name)) = (&f, named) {
        return Err(v.src.invalid(
            "plant.f",
            format!("give either plant.f or nonlinearity = \"{name}\", not both (write the named nonlinearity out in plant.f if both are meant)"),
        ));
    }
    let (params, truth) = model_and_truth_params(v, params, truth_params, true)?;
    if let Some(f) = &f {
        if f.len() != n {
            return Err(v.src.invalid(
                "plant.f",
                format!("needs n = {n} expressions (one per state, in the file's coordinates x1…x{n}), got {}", f.len()),
            ));
        }
        let texts: Vec<&str> = f.iter().map(String::as_str).collect();
        compile_at(
            v.src,
            &texts,
            linear_f_scope(Layout { n, m }, &params),
            &|i| format!("plant.f[{i}]"),
        )?;
    }
    Ok(Some(LinearExprSpec {
        f,
        params,
        truth_params: truth,
    }))
}

/// Compiles `texts` (keys `key_of(i)`) in `scope`, reporting the first error at its key.
pub(crate) fn compile_at(
    src: &Source,
    texts: &[&str],
    scope: Scope<'_>,
    key_of: &dyn Fn(usize) -> String,
) -> Result<expr::Program, ScenarioError> {
    expr::compile_texts(texts, scope).map_err(|(i, e)| expr_error(src, &key_of(i), texts[i], &e))
}

/// `[plant] system = "custom"`.
pub(super) fn custom(
    v: &V<'_>,
    drift: Vec<String>,
    b2: Option<Vec<Vec<RawExpr>>>,
    inputs: Option<usize>,
    params: Option<BTreeMap<String, f64>>,
    truth_params: Option<BTreeMap<String, f64>>,
) -> Result<PlantSpec, ScenarioError> {
    let n = drift.len();
    if n < 2 {
        return Err(v.src.invalid(
            "plant.drift",
            format!("needs one expression per state, n >= 2 of them; got {n}"),
        ));
    }
    if n > MAX_CUSTOM_STATES {
        return Err(v.src.invalid(
            "plant.drift",
            format!("at most {MAX_CUSTOM_STATES} states, got {n}"),
        ));
    }
    let m = match (&b2, inputs) {
        (Some(rows), Some(k)) if rows.len() != k => {
            return Err(v.src.invalid(
                "plant.inputs",
                format!("is {k} but plant.b2 has {} rows (B2 is m×m)", rows.len()),
            ))
        }
        (Some(rows), _) => rows.len(),
        (None, Some(k)) => k,
        (None, None) => {
            return Err(v.src.invalid(
                "plant",
                "system = \"custom\" needs `b2` (the m×m input gain) or `inputs = m` (B2 = I)",
            ))
        }
    };
    let m_key = if b2.is_some() {
        "plant.b2"
    } else {
        "plant.inputs"
    };
    if m == 0 || m >= n {
        return Err(v.src.invalid(
            m_key,
            format!("need 1 <= m < n = {n} inputs (n = number of drift expressions), got m = {m}"),
        ));
    }
    let b2_texts: Vec<String> = match b2 {
        None => (0..m * m)
            .map(|k| if k / m == k % m { "1" } else { "0" }.to_string())
            .collect(),
        Some(rows) => {
            let mut out = Vec::with_capacity(m * m);
            for (i, row) in rows.into_iter().enumerate() {
                if row.len() != m {
                    return Err(v.src.invalid(
                        format!("plant.b2[{i}]"),
                        format!("row {i} has {} entries; B2 is m×m = {m}×{m}", row.len()),
                    ));
                }
                for (j, x) in row.into_iter().enumerate() {
                    out.push(match x {
                        RawExpr::Num(x) => {
                            let x = v.finite(&format!("plant.b2[{i}][{j}]"), x)?;
                            // shortest round-trip text: the same number when parsed back
                            format!("{x:?}")
                        }
                        RawExpr::Text(s) => s,
                    });
                }
            }
            out
        }
    };
    let (params, truth) = model_and_truth_params(v, params, truth_params, false)?;
    let spec = CustomSpec {
        n,
        m,
        drift,
        b2: b2_texts,
        params,
        truth_params: truth,
    };
    check_plant_expressions(v.src, &spec)?;
    Ok(PlantSpec::Custom(Box::new(spec)))
}

/// The scopes of the drift and of B2: neither may read u or s.
pub(crate) fn plant_scope<'a>(
    c: &CustomSpec,
    params: &'a [(String, f64)],
    what: &'a str,
) -> Scope<'a> {
    Scope {
        layout: Layout { n: c.n, m: c.m },
        allow_u: false,
        allow_s: false,
        params,
        what,
        state: 'z',
    }
}

/// The scope of d(t, z, u, s) (of a linear plant: d(t, x, u, s)): u and s allowed, the
/// truth parameters.
pub(crate) fn uncertainty_scope<'a>(p: &ExprPlant<'a>) -> Scope<'a> {
    Scope {
        layout: p.layout,
        allow_u: true,
        allow_s: true,
        params: p.truth_params,
        what: if p.state == 'x' {
            "the uncertainty d(t, x, u, s)"
        } else {
            "the uncertainty d(t, z, u, s)"
        },
        state: p.state,
    }
}

/// Compiles the drift and B2 expressions once, for the error positions.
fn check_plant_expressions(src: &Source, c: &CustomSpec) -> Result<(), ScenarioError> {
    let drift: Vec<&str> = c.drift.iter().map(String::as_str).collect();
    compile_at(
        src,
        &drift,
        plant_scope(c, &c.params, "the drift f(t, z)"),
        &|i| format!("plant.drift[{i}]"),
    )?;
    let b2: Vec<&str> = c.b2.iter().map(String::as_str).collect();
    let m = c.m;
    compile_at(
        src,
        &b2,
        plant_scope(c, &c.params, "the input gain B2(t, z)"),
        &|k| format!("plant.b2[{}][{}]", k / m, k % m),
    )?;
    Ok(())
}

/// `[uncertainty] kind = "expression"`: `d`, m expressions, compiled once.
pub(super) fn uncertainty_expressions(
    v: &V<'_>,
    d: Option<Vec<String>>,
    plant: &PlantSpec,
) -> Result<Vec<String>, ScenarioError> {
    let Some(c) = ExprPlant::of(plant) else {
        return Err(v.src.invalid(
            "uncertainty.kind",
            format!(
                "\"expression\" needs system = \"custom\" (variables z1…, u1…, s1… and params) or system = \"linear\" (x1…, u1…, s1…), got system = \"{}\"",
                plant.name()
            ),
        ));
    };
    let (m, st) = (c.layout.m, c.state);
    let Some(d) = d else {
        return Err(v.src.invalid(
            "uncertainty",
            format!("kind = \"expression\" needs `d`, {m} expressions d(t, {st}, u, s)"),
        ));
    };
    if d.len() != m {
        return Err(v.src.invalid(
            "uncertainty.d",
            format!("needs m = {m} expressions (one per input), got {}", d.len()),
        ));
    }
    let texts: Vec<&str> = d.iter().map(String::as_str).collect();
    compile_at(v.src, &texts, uncertainty_scope(&c), &|i| {
        format!("uncertainty.d[{i}]")
    })?;
    Ok(d)
}
