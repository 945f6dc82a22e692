//! `system = "custom"`: the nominal model and the truth plant from the file's expressions
//! (`crate::expr`), `ż = f(t, z) + [0; B2(t, z)] (u + d(t, z, u, s))`.

use std::cell::RefCell;

use nalgebra::{DMatrix, Dyn};
use smc_core::{Disturbance, ModelDims, NominalModel, PlantInput};

use crate::expr::{self, Evaluator, Scope};
use crate::spec::{num, CustomSpec, PlantSpec, Scenario, ScenarioError, UncertaintySpec};
use crate::validate::custom::ExprPlant;
use crate::validate::custom::{compile_at, expr_error, plant_scope, uncertainty_scope};

/// The nominal (or truth) model of a custom plant: drift `f(t, z)` and `B*(t, z) = [0; B2]`
/// compiled from expressions for one parameter set. `B*` is constant
/// ([`NominalModel::constant_input`]) when no `B2` entry reads t or z; otherwise
/// [`NominalModel::input_matrix`] is its value at the reference point t = 0, z = 0.
/// Evaluation allocates nothing.
#[derive(Clone, Debug)]
pub struct ExprModel {
    n: usize,
    m: usize,
    drift: Evaluator,
    /// `Some` when B2 depends on (t, z).
    b2: Option<Evaluator>,
    /// B* at t = 0, z = 0, column-major n×m.
    b_ref: Vec<f64>,
    scratch: RefCell<Vec<f64>>,
}

impl ExprModel {
    /// Compiles the model of `c` with the parameters `params` (`c.params` for the design
    /// model, `c.truth_params` for the truth plant); `sc` locates errors.
    pub fn new(
        sc: &Scenario,
        c: &CustomSpec,
        params: &[(String, f64)],
    ) -> Result<Self, ScenarioError> {
        let drift: Vec<&str> = c.drift.iter().map(String::as_str).collect();
        let drift = compile_at(
            &sc.source,
            &drift,
            plant_scope(c, params, "the drift f(t, z)"),
            &|i| format!("plant.drift[{i}]"),
        )?;
        let b2: Vec<&str> = c.b2.iter().map(String::as_str).collect();
        let m = c.m;
        let b2 = compile_at(
            &sc.source,
            &b2,
            plant_scope(c, params, "the input gain B2(t, z)"),
            &|k| format!("plant.b2[{}][{}]", k / m, k % m),
        )?;
        let varying = (0..b2.len()).any(|i| b2.output_depends(i));
        let mut model = Self {
            n: c.n,
            m: c.m,
            drift: Evaluator::new(drift),
            b2: Some(Evaluator::new(b2)),
            b_ref: vec![0.0; c.n * c.m],
            scratch: RefCell::new(vec![0.0; c.m * c.m]),
        };
        let mut b = vec![0.0; c.n * c.m];
        model.input_matrix_at(0.0, &vec![0.0; c.n], &mut b);
        model.b_ref = b;
        if !varying {
            model.b2 = None;
        }
        Ok(model)
    }
}

impl NominalModel<f64> for ExprModel {
    fn state_dim(&self) -> usize {
        self.n
    }
    fn input_dim(&self) -> usize {
        self.m
    }
    #[inline]
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        self.drift.eval(t, z, &[], &[], out);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out[..self.b_ref.len()].copy_from_slice(&self.b_ref);
    }
    fn input_matrix_at(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let Some(b2) = &self.b2 else {
            return self.input_matrix(out);
        };
        let (n, m) = (self.n, self.m);
        let k = n - m;
        let mut v = self.scratch.borrow_mut();
        b2.eval(t, z, &[], &[], &mut v);
        for j in 0..m {
            let col = &mut out[j * n..(j + 1) * n];
            col[..k].fill(0.0);
            for i in 0..m {
                col[k + i] = v[i * m + j]; // the file's rows are row-major
            }
        }
    }
    fn constant_input(&self) -> bool {
        self.b2.is_none()
    }
}

impl ModelDims for ExprModel {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        (Dyn(self.n), Dyn(self.m))
    }
}

/// The uncertainty `scale · d(t, z, u, s)` of `[uncertainty] kind = "expression"`, compiled
/// with the truth parameters. Evaluation allocates nothing.
#[derive(Clone, Debug)]
pub struct ExprDisturbance {
    m: usize,
    d: Evaluator,
    scale: f64,
}

impl ExprDisturbance {
    /// Compiles `d` (m expressions) for the custom plant `c`.
    pub fn new(
        sc: &Scenario,
        c: &CustomSpec,
        d: &[String],
        scale: f64,
    ) -> Result<Self, ScenarioError> {
        let p = ExprPlant {
            layout: expr::Layout { n: c.n, m: c.m },
            truth_params: &c.truth_params,
            state: 'z',
        };
        Self::compile(sc, &p, d, scale)
    }

    /// Compiles `d` in the expression context `p` (custom: over z; linear: over x, to be
    /// evaluated at x = T⁻¹ z by the caller).
    pub(crate) fn compile(
        sc: &Scenario,
        p: &ExprPlant<'_>,
        d: &[String],
        scale: f64,
    ) -> Result<Self, ScenarioError> {
        let texts: Vec<&str> = d.iter().map(String::as_str).collect();
        let prog = compile_at(&sc.source, &texts, uncertainty_scope(p), &|i| {
            format!("uncertainty.d[{i}]")
        })?;
        Ok(Self {
            m: p.layout.m,
            d: Evaluator::new(prog),
            scale,
        })
    }
}

impl Disturbance<f64> for ExprDisturbance {
    fn dim(&self) -> usize {
        self.m
    }
    #[inline]
    fn eval(&self, t: f64, z: &[f64], input: PlantInput<'_, f64>, d: &mut [f64]) {
        self.d.eval(t, z, input.u, input.s, d);
        if self.scale != 1.0 {
            for x in d.iter_mut() {
                *x *= self.scale;
            }
        }
    }
}

/// The custom plant of a scenario, if it is one.
pub fn custom_spec(sc: &Scenario) -> Option<&CustomSpec> {
    match &sc.plant {
        PlantSpec::Custom(c) => Some(c),
        _ => None,
    }
}

/// `(A*, B*)` of a custom plant for the design checks (Assumptions 1–2, Theorem 1, the
/// comparison laws' linear models): `A*` is the Jacobian `∂f/∂z` of the design model's drift
/// at t = 0, z = 0, exact by forward-mode dual numbers through the compiled drift
/// ([`expr::Program::jacobian`]; kinks take the symmetric derivative), `B*` is `[0; B2]` at
/// t = 0, z = 0.
pub fn linearize(model: &ExprModel) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (model.n, model.m);
    let j = model.drift.jacobian(0.0, &vec![0.0; n], &[], &[]);
    let a = DMatrix::from_row_slice(n, n, &j);
    let b = DMatrix::from_column_slice(n, m, &model.b_ref);
    (a, b)
}

/// Checks that each of `texts` (keys `key_of(i)`) is finite at the variables `vars` (see
/// [`expr::Layout`]), described as `at` in the message; `truth` adds "with the truth
/// parameters" to it.
pub(crate) fn check_finite(
    sc: &Scenario,
    texts: &[String],
    scope: Scope<'_>,
    key_of: &dyn Fn(usize) -> String,
    vars: &[f64],
    at: &str,
    truth: bool,
) -> Result<(), ScenarioError> {
    for (i, text) in texts.iter().enumerate() {
        let ast = expr::parse(text).map_err(|e| expr_error(&sc.source, &key_of(i), text, &e))?;
        if let Err(e) = expr::eval_located(&ast, &scope, vars) {
            let params = if truth {
                " with the truth parameters"
            } else {
                ""
            };
            let e =
                expr::ExprError::new(e.col, format!("not finite at {at}{params}: {}", e.message));
            return Err(expr_error(&sc.source, &key_of(i), text, &e));
        }
    }
    Ok(())
}

/// The variables `(t = 0, state, u = 0, s = s(z(0)))` of the finiteness checks (s = 0 when
/// the surface cannot be built or is not finite there).
pub(crate) fn check_vars(sc: &Scenario, state: &[f64]) -> Vec<f64> {
    let (n, m) = (sc.n, sc.m);
    let z0 = &sc.simulation.initial_state;
    let mut vars = vec![0.0; 1 + n + 2 * m];
    vars[1..=n].copy_from_slice(state);
    if let Ok(surface) = super::build_surface(sc) {
        let mut s = vec![0.0; m];
        surface.value(z0, &mut s);
        if s.iter().all(|x| x.is_finite()) {
            vars[1 + n + m..].copy_from_slice(&s);
        }
    }
    vars
}

/// `[a, b, …]` for messages.
pub(crate) fn vector_text(x: &[f64]) -> String {
    format!(
        "[{}]",
        x.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
    )
}

/// Checks that every expression of a custom plant is finite at t = 0, z = z(0), u = 0 and
/// s = s(z(0)) (the scenario's surface at z(0); 0 for `tsmc-lmi`, whose s starts at 0): the
/// drift and B2 with both parameter sets, d with the truth parameters; and that the
/// linearization of [`linearize`] is finite. The error names the key, the column of the
/// innermost sub-expression that is not finite and its value (`expr::eval_located`).
pub fn check_custom(sc: &Scenario) -> Result<(), ScenarioError> {
    let Some(c) = custom_spec(sc) else {
        return Ok(());
    };
    let (n, m) = (c.n, c.m);
    let z0 = &sc.simulation.initial_state;
    let vars = check_vars(sc, z0);
    let at = format!("t = 0, z = z(0) = {}, u = 0, s = s(z(0))", vector_text(z0));
    let differ = c.truth_params != c.params;
    let mm = m;
    for (params, truth) in [(&c.params, false), (&c.truth_params, true)] {
        check_finite(
            sc,
            &c.drift,
            plant_scope(c, params, "the drift"),
            &|i| format!("plant.drift[{i}]"),
            &vars,
            &at,
            truth && differ,
        )?;
        check_finite(
            sc,
            &c.b2,
            plant_scope(c, params, "B2"),
            &|k| format!("plant.b2[{}][{}]", k / mm, k % mm),
            &vars,
            &at,
            truth && differ,
        )?;
    }
    if let UncertaintySpec::Expression { d, .. } = &sc.uncertainty {
        let p = ExprPlant::of(&sc.plant).expect("a custom plant");
        check_finite(
            sc,
            d,
            uncertainty_scope(&p),
            &|i| format!("uncertainty.d[{i}]"),
            &vars,
            &at,
            differ,
        )?;
    }
    let model = ExprModel::new(sc, c, &c.params)?;
    let (a, b) = linearize(&model);
    if let Some(k) = a.iter().position(|x| !x.is_finite()) {
        let (i, j) = (k % n, k / n);
        return Err(sc.source.invalid(
            format!("plant.drift[{i}]"),
            format!(
                "∂f{}/∂z{} at z = 0 (the linearization (A*, B*) the design checks use) is not finite: {}",
                i + 1,
                j + 1,
                a[(i, j)]
            ),
        ));
    }
    if let Some(k) = b.iter().position(|x| !x.is_finite()) {
        let (i, j) = (k % n - (n - m), k / n);
        return Err(sc.source.invalid(
            format!("plant.b2[{i}][{j}]"),
            "B2 at t = 0, z = 0 (the reference point of the design checks) is not finite",
        ));
    }
    Ok(())
}
