//! `system = "linear"` with expressions (`plant.f`, `[uncertainty] kind = "expression"`),
//! written in the file's coordinates x:
//!
//! `ẋ = A x + f(t, x) + B (u + d(t, x, u, s))`,
//!
//! run in the regular-form coordinates z = T x of eq. (4)–(8) (T = I when the file's B is
//! already `[0; B2]`):
//!
//! `ż = A* z + T f(t, T⁻¹ z) + B* (u + d(t, T⁻¹ z, u, s))`, `A* = T A T⁻¹`, `B* = T B`.
//!
//! The design model's drift is `A* z + T f(t, T⁻¹ z)` with `[plant.params]`; the truth
//! plant's with `[plant.truth_params]`. docs/theory.md says what the method then requires of
//! f (its part `T1 f` outside the range of B enters the z1 dynamics).

use std::cell::RefCell;

use nalgebra::{DMatrix, Dyn};
use smc_core::{Disturbance, ModelDims, NominalModel, PlantInput};

use super::custom::{check_finite, check_vars, vector_text, ExprDisturbance};
use crate::expr::{Evaluator, Layout};
use crate::spec::{
    LinearExprSpec, Mat, Nonlinearity, PlantSpec, Scenario, ScenarioError, UncertaintySpec,
};
use crate::validate::custom::{compile_at, linear_f_scope, uncertainty_scope, ExprPlant};

/// `y = M v` for a row-major n×n `M`.
#[inline]
fn mat_vec(mat: &[f64], v: &[f64], y: &mut [f64]) {
    let n = v.len();
    for (i, yi) in y.iter_mut().enumerate() {
        let row = &mat[i * n..(i + 1) * n];
        let mut acc = 0.0;
        for (a, x) in row.iter().zip(v) {
            acc += a * x;
        }
        *yi = acc;
    }
}

/// A linear plant's (A*, B*, (T, T⁻¹) or `None` for T = I, expressions).
type Parts<'a> = (
    &'a Mat,
    &'a Mat,
    Option<(&'a Mat, &'a Mat)>,
    &'a LinearExprSpec,
);

/// The linear plant's parts from the scenario: (A*, B*, T, T⁻¹) with T = None for the
/// identity, and the expressions.
fn parts(sc: &Scenario) -> Option<Parts<'_>> {
    let PlantSpec::Linear {
        a,
        b,
        nonlinearity: Nonlinearity::Expression(e),
        transform,
    } = &sc.plant
    else {
        return None;
    };
    Some((a, b, transform.as_ref().map(|t| (&t.t, &t.t_inv)), e))
}

/// The nominal (or truth) model `ż = A* z + T f(t, T⁻¹ z) + B* u` of a linear plant with an
/// expression nonlinearity, for one parameter set. `B*` is constant. Evaluation allocates
/// nothing.
#[derive(Clone, Debug)]
pub struct LinearExprModel {
    n: usize,
    m: usize,
    /// A*, row-major.
    a: Vec<f64>,
    /// B*, column-major n×m.
    b: Vec<f64>,
    /// (T, T⁻¹), row-major; `None`: T = I.
    t: Option<(Vec<f64>, Vec<f64>)>,
    /// f(t, x) (`None`: f = 0).
    f: Option<Evaluator>,
    /// (x, f(t, x)).
    scratch: RefCell<(Vec<f64>, Vec<f64>)>,
}

impl LinearExprModel {
    /// The model of the scenario's linear plant with the parameters `params` (`None` when the
    /// plant is not `system = "linear"` with expressions).
    pub fn new(sc: &Scenario, params: &[(String, f64)]) -> Result<Option<Self>, ScenarioError> {
        let Some((a, b, t, e)) = parts(sc) else {
            return Ok(None);
        };
        let (n, m) = (a.rows, b.cols);
        let f = match &e.f {
            None => None,
            Some(f) => {
                let texts: Vec<&str> = f.iter().map(String::as_str).collect();
                let prog = compile_at(
                    &sc.source,
                    &texts,
                    linear_f_scope(Layout { n, m }, params),
                    &|i| format!("plant.f[{i}]"),
                )?;
                Some(Evaluator::new(prog))
            }
        };
        let mut bc = vec![0.0; n * m];
        for j in 0..m {
            for i in 0..n {
                bc[j * n + i] = b.get(i, j);
            }
        }
        Ok(Some(Self {
            n,
            m,
            a: a.data.clone(),
            b: bc,
            t: t.map(|(t, ti)| (t.data.clone(), ti.data.clone())),
            f,
            scratch: RefCell::new((vec![0.0; n], vec![0.0; n])),
        }))
    }

    /// The Jacobian of the drift at (t, z), exact ([`crate::expr::Program::jacobian`] for f):
    /// `A* + T (∂f/∂x)(t, T⁻¹ z) T⁻¹`, and `∂f/∂x` itself (row-major; zero without f).
    pub fn jacobian(&self, t: f64, z: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
        let n = self.n;
        let a = DMatrix::from_row_slice(n, n, &self.a);
        let Some(f) = &self.f else {
            return (a, DMatrix::zeros(n, n));
        };
        let mut x = vec![0.0; n];
        match &self.t {
            Some((_, ti)) => mat_vec(ti, z, &mut x),
            None => x.copy_from_slice(z),
        }
        let jx = DMatrix::from_row_slice(n, n, &f.jacobian(t, &x, &[], &[]));
        let jz = match &self.t {
            Some((tm, ti)) => {
                DMatrix::from_row_slice(n, n, tm) * &jx * DMatrix::from_row_slice(n, n, ti)
            }
            None => jx.clone(),
        };
        (a + jz, jx)
    }

    /// B*, n×m.
    pub fn b_star(&self) -> DMatrix<f64> {
        DMatrix::from_column_slice(self.n, self.m, &self.b)
    }
}

impl NominalModel<f64> for LinearExprModel {
    fn state_dim(&self) -> usize {
        self.n
    }
    fn input_dim(&self) -> usize {
        self.m
    }
    #[inline]
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        mat_vec(&self.a, z, out);
        let Some(f) = &self.f else {
            return;
        };
        let mut guard = self.scratch.borrow_mut();
        let (x, fx) = &mut *guard;
        match &self.t {
            Some((tm, ti)) => {
                mat_vec(ti, z, x);
                f.eval(t, x, &[], &[], fx);
                let n = self.n;
                for (i, o) in out.iter_mut().enumerate() {
                    let row = &tm[i * n..(i + 1) * n];
                    let mut acc = 0.0;
                    for (a, v) in row.iter().zip(fx.iter()) {
                        acc += a * v;
                    }
                    *o += acc;
                }
            }
            None => {
                f.eval(t, z, &[], &[], fx);
                for (o, v) in out.iter_mut().zip(fx.iter()) {
                    *o += v;
                }
            }
        }
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out[..self.b.len()].copy_from_slice(&self.b);
    }
}

impl ModelDims for LinearExprModel {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        (Dyn(self.n), Dyn(self.m))
    }
}

/// `scale · d(t, T⁻¹ z, u, s)`: the uncertainty of a linear plant, written over x.
#[derive(Clone, Debug)]
pub struct LinearExprDisturbance {
    inner: ExprDisturbance,
    /// T⁻¹, row-major (`None`: T = I).
    t_inv: Option<Vec<f64>>,
    x: RefCell<Vec<f64>>,
}

impl LinearExprDisturbance {
    /// Compiles `d` with the truth parameters of the scenario's linear plant.
    pub fn new(sc: &Scenario, d: &[String], scale: f64) -> Result<Self, ScenarioError> {
        let p = ExprPlant::of(&sc.plant).ok_or_else(|| {
            sc.source
                .invalid("uncertainty.kind", "needs a linear plant")
        })?;
        let n = p.layout.n;
        Ok(Self {
            inner: ExprDisturbance::compile(sc, &p, d, scale)?,
            t_inv: sc.plant.transform().map(|t| t.t_inv.data.clone()),
            x: RefCell::new(vec![0.0; n]),
        })
    }
}

impl Disturbance<f64> for LinearExprDisturbance {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    #[inline]
    fn eval(&self, t: f64, z: &[f64], input: PlantInput<'_, f64>, d: &mut [f64]) {
        match &self.t_inv {
            Some(ti) => {
                let mut x = self.x.borrow_mut();
                mat_vec(ti, z, &mut x);
                self.inner.eval(t, &x, input, d);
            }
            None => self.inner.eval(t, z, input, d),
        }
    }
}

/// The part of `T f` outside the range of B* (its first n − m components, `T1 f`) counts as
/// zero below this multiple of the size of the terms summed, `Σⱼ |T1ᵢⱼ fⱼ|` (a matched f,
/// `f = B g`, gives `T1 B g`: rounding of order ε·cond(B), far below this).
pub const UNMATCHED_TOL: f64 = 1.4901161193847656e-8; // 2^-26 = √ε

/// Number of times in [0, t_final] at which [`check_linear_expressions`] evaluates the
/// unmatched part of f at x = 0.
pub const UNMATCHED_SAMPLES: usize = 9;

/// The checks of a linear plant with expressions, before the design checks: f (both
/// parameter sets) and d finite at t = 0, x(0) = T⁻¹ z(0); the Jacobian of the drift at
/// z = 0 finite (at `plant.f[i]`); and the part `T1 f(t, 0)` of f outside the range of B zero
/// at x = 0 for t = k t_final/8, k = 0…8 (else the origin is not an equilibrium of the
/// sliding dynamics ż1 = A11 z1 + A12 z2 + T1 f and z cannot reach 0: refused at `plant.f`).
pub fn check_linear_expressions(sc: &Scenario) -> Result<(), ScenarioError> {
    let Some((_, _, t, e)) = parts(sc) else {
        if let (PlantSpec::Linear { .. }, UncertaintySpec::Expression { d, .. }) =
            (&sc.plant, &sc.uncertainty)
        {
            return check_d(sc, d, false);
        }
        return Ok(());
    };
    let n = sc.n;
    let x0 = x_of(sc, &sc.simulation.initial_state);
    let vars = check_vars(sc, &x0);
    let at = format!("t = 0, x = x(0) = {}, u = 0, s = s(z(0))", vector_text(&x0));
    let differ = e.truth_params != e.params;
    if let Some(f) = &e.f {
        for (params, truth) in [(&e.params, false), (&e.truth_params, true)] {
            check_finite(
                sc,
                f,
                linear_f_scope(Layout { n, m: sc.m }, params),
                &|i| format!("plant.f[{i}]"),
                &vars,
                &at,
                truth && differ,
            )?;
        }
    }
    if let UncertaintySpec::Expression { d, .. } = &sc.uncertainty {
        check_d(sc, d, differ)?;
    }
    let Some(model) = LinearExprModel::new(sc, &e.params)? else {
        return Ok(());
    };
    let (_, jx) = model.jacobian(0.0, &vec![0.0; n]);
    if let Some(k) = jx.iter().position(|x| !x.is_finite()) {
        let (i, j) = (k % n, k / n);
        return Err(sc.source.invalid(
            format!("plant.f[{i}]"),
            format!(
                "∂f{}/∂x{} at t = 0, x = 0 (the linearization the design checks use) is {}: f must be differentiable at the origin",
                i + 1,
                j + 1,
                jx[(i, j)]
            ),
        ));
    }
    let (Some(f), Some((tm, _))) = (&model.f, t) else {
        return unmatched_identity(sc, &model);
    };
    let k = n - sc.m;
    let zero = vec![0.0; n];
    let mut fx = vec![0.0; n];
    let t_final = sc.simulation.t_final;
    for s in 0..UNMATCHED_SAMPLES {
        let time = t_final * s as f64 / (UNMATCHED_SAMPLES - 1) as f64;
        f.eval(time, &zero, &[], &[], &mut fx);
        for i in 0..k {
            let (mut acc, mut size) = (0.0, 0.0);
            for (j, v) in fx.iter().enumerate() {
                acc += tm.get(i, j) * v;
                size += (tm.get(i, j) * v).abs();
            }
            if acc.abs() > UNMATCHED_TOL * size {
                return Err(unmatched_error(sc, i, time, acc, &fx));
            }
        }
    }
    Ok(())
}

/// [`check_linear_expressions`]' unmatched test when T = I: the first n − m components of f
/// at x = 0 (B = [0; B2], so they are the unmatched part exactly).
fn unmatched_identity(sc: &Scenario, model: &LinearExprModel) -> Result<(), ScenarioError> {
    let Some(f) = &model.f else {
        return Ok(());
    };
    let n = sc.n;
    let zero = vec![0.0; n];
    let mut fx = vec![0.0; n];
    let t_final = sc.simulation.t_final;
    for s in 0..UNMATCHED_SAMPLES {
        let time = t_final * s as f64 / (UNMATCHED_SAMPLES - 1) as f64;
        f.eval(time, &zero, &[], &[], &mut fx);
        if let Some(i) = (0..n - sc.m).find(|&i| fx[i] != 0.0) {
            return Err(unmatched_error(sc, i, time, fx[i], &fx));
        }
    }
    Ok(())
}

fn unmatched_error(sc: &Scenario, i: usize, time: f64, v: f64, fx: &[f64]) -> ScenarioError {
    sc.source.invalid(
        "plant.f",
        format!(
            "f(t, 0) = {} at t = {} has a part outside the range of B: (T1 f)[{i}] = {} ≠ 0 \
             (z{} of the regular form). It drives the sliding dynamics ż1 = A11 z1 + A12 z2 + T1 f \
             away from z = 0, which no input through B can cancel (the method needs x = 0 to be \
             an equilibrium of the unforced plant, docs/theory.md); move the forcing into the \
             matched uncertainty d or make f vanish at x = 0",
            vector_text(fx),
            crate::spec::num(time),
            crate::spec::num(v),
            i + 1
        ),
    )
}

fn check_d(sc: &Scenario, d: &[String], differ: bool) -> Result<(), ScenarioError> {
    let Some(p) = ExprPlant::of(&sc.plant) else {
        return Ok(());
    };
    let x0 = x_of(sc, &sc.simulation.initial_state);
    let vars = check_vars(sc, &x0);
    let at = format!("t = 0, x = x(0) = {}, u = 0, s = s(z(0))", vector_text(&x0));
    check_finite(
        sc,
        d,
        uncertainty_scope(&p),
        &|i| format!("uncertainty.d[{i}]"),
        &vars,
        &at,
        differ,
    )
}

/// x = T⁻¹ z (z itself without a transform).
pub fn x_of(sc: &Scenario, z: &[f64]) -> Vec<f64> {
    match sc.plant.transform() {
        Some(t) => {
            let mut x = vec![0.0; z.len()];
            mat_vec(&t.t_inv.data, z, &mut x);
            x
        }
        None => z.to_vec(),
    }
}
