//! From a checked [`Scenario`] to library objects: plant, surface, nominal model, reaching law,
//! controller, integrator. Library construction errors are reported as [`ScenarioError`]s that
//! name the scenario key responsible (exit code 2).

mod assumptions;
mod custom;
mod linear_expr;
pub mod typed;

pub use assumptions::check_assumptions;
pub use custom::{check_custom, custom_spec, linearize, ExprDisturbance, ExprModel};
pub use linear_expr::{
    check_linear_expressions, x_of, LinearExprDisturbance, LinearExprModel, UNMATCHED_SAMPLES,
    UNMATCHED_TOL,
};

use nalgebra::{DMatrix, Dim, Dyn};
use smc_compare::{CompareError, MatrixKey, SmcNdo, SmcNdoParams, TsmcLmi, TsmcLmiParams};
use smc_control::{
    AdaptiveSuperTwisting, AntiWindup, ControlError, ControllerOptions, FirstOrderSmc, PaperAsta,
    ReachingLaw, Saturation, SlidingModeController, SuperTwisting, UnitVectorSta,
};
use smc_core::{Controller, Disturbance, NominalModel, Plant, PlantInput, SlidingSurface};
use smc_plant::systems::{chen, duffing, hyper_rossler, lorenz, manipulator, quadrotor};
use smc_plant::{
    ModelDims, NoDisturbance, PlantError, RegularFormModel, TimeScaled, UncertainPlant,
    ZeroNonlinearity,
};
use smc_surface::{InitialState, JacobianForm, LinearSurface, NonlinearSurface, SurfaceError};

use crate::spec::{
    ControllerSpec, JacobianKind, Mat, Mode, Nonlinearity, PlantSpec, Scenario, ScenarioError,
    SurfaceSpec, UncertaintySpec,
};
use crate::validate;

/// The runtime-chosen controller type: the equivalent-control controller of eq. (26) over boxed
/// parts.
pub type DynSmc = SlidingModeController<
    f64,
    Box<dyn SlidingSurface<f64>>,
    Box<dyn NominalModel<f64>>,
    Box<dyn ReachingLaw<f64>>,
    Dyn,
    Dyn,
>;

/// Everything a run needs, built and checked.
pub struct Built {
    /// The truth plant (uncertainty included).
    pub plant: Box<dyn Plant<f64>>,
    /// The controller.
    pub controller: Box<dyn Controller<f64>>,
    /// ‖QB*‖₂ (eq. 26, 28).
    pub qb_norm: f64,
    /// 2-norm condition number of QB*.
    pub qb_condition: f64,
}

/// `Mat` → nalgebra.
pub fn dmat(m: &Mat) -> DMatrix<f64> {
    DMatrix::from_row_slice(m.rows, m.cols, &m.data)
}

/// The key where a problem with the input block B2 of `B* = [0; B2]` is reported: `plant.b`
/// for a matrix-given plant (B2 is its lower m rows), `plant` for a named system (B* is fixed
/// by the system).
fn b2_key(sc: &Scenario) -> &'static str {
    match sc.plant {
        PlantSpec::Linear { .. } => "plant.b",
        _ => "plant",
    }
}

/// A plant construction error at the most precise key: for matrix plants a nonzero entry of the
/// first n − m rows of B at `plant.b[row][col]`, a singular B2 at `plant.b`.
fn plant_err(sc: &Scenario, e: PlantError) -> ScenarioError {
    let key = match (&sc.plant, &e) {
        (PlantSpec::Linear { .. }, PlantError::NotRegularForm { row, col, .. }) => {
            format!("plant.b[{row}][{col}]")
        }
        (_, PlantError::SingularInputMatrix { .. }) => b2_key(sc).to_string(),
        _ => "plant".to_string(),
    };
    sc.source.rejected(key, e)
}

/// The error for a part that needs the plant when the file says `system = "external"`.
fn external(sc: &Scenario) -> ScenarioError {
    sc.source.invalid(
        "plant.system",
        "system = \"external\": the plant and its model are supplied by the caller \
         (smc_scenario::build::build_with_plant); they cannot be built from the file",
    )
}

/// The plant's (A*, B*) in regular form (eq. 5–7), as nalgebra matrices, read from the model
/// that `smc_plant` builds (the named systems' matrices are owned there).
pub fn pair(sc: &Scenario) -> Result<(DMatrix<f64>, DMatrix<f64>), ScenarioError> {
    fn of<N: Dim, M: Dim, F>(model: &RegularFormModel<f64, N, M, F>) -> (DMatrix<f64>, DMatrix<f64>)
    where
        F: smc_plant::Nonlinearity<f64>,
        nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<N, N>
            + nalgebra::allocator::Allocator<M, M>
            + nalgebra::allocator::Allocator<M>,
    {
        let a = model.a_star();
        let a = DMatrix::from_iterator(a.nrows(), a.ncols(), a.iter().copied());
        let (n, m) = (model.state_dim(), model.input_dim());
        let mut b = vec![0.0; n * m];
        model.input_matrix(&mut b);
        (a, DMatrix::from_column_slice(n, m, &b))
    }
    /// A mechanical plant `ż1 = z2`, `ż2 = a2(z) + B2(z) u` (z1 positions, z2 velocities):
    /// `A*` has the exact z1 rows `[0 I]` and zero z2 rows (all of the z2 drift is the known
    /// nonlinearity), `B*` is the model's value at its reference point `z = 0`. Theorem 1 and
    /// Assumption 1 read only these: the z1 rows are what the sliding dynamics see.
    fn mechanical<Mo: NominalModel<f64>>(model: &Mo) -> (DMatrix<f64>, DMatrix<f64>) {
        let (n, m) = (model.state_dim(), model.input_dim());
        let k = n - m;
        let a = DMatrix::from_fn(n, n, |i, j| if i < k && j == k + i { 1.0 } else { 0.0 });
        let mut b = vec![0.0; n * m];
        model.input_matrix(&mut b);
        (a, DMatrix::from_column_slice(n, m, &b))
    }
    let r = match &sc.plant {
        PlantSpec::External { .. } => return Err(external(sc)),
        PlantSpec::Manipulator(p) => p.model().map(|x| mechanical(&x)),
        PlantSpec::Quadrotor(p) => p.model().map(|x| mechanical(&x)),
        PlantSpec::Custom(c) => return Ok(linearize(&ExprModel::new(sc, c, &c.params)?)),
        PlantSpec::Duffing(p) => p.model().map(|x| of(&x)),
        PlantSpec::Lorenz(p) => p.model().map(|x| of(&x)),
        PlantSpec::Chen(p) => p.model().map(|x| of(&x)),
        PlantSpec::HyperRossler(p) => p.model().map(|x| of(&x)),
        PlantSpec::Linear {
            a, b, nonlinearity, ..
        } => match nonlinearity {
            Nonlinearity::Expression(e) => {
                let model = LinearExprModel::new(sc, &e.params)?
                    .ok_or_else(|| sc.source.invalid("plant", "not a linear plant"))?;
                let (a, _) = model.jacobian(0.0, &vec![0.0; sc.n]);
                return Ok((a, model.b_star()));
            }
            Nonlinearity::None => matrix_model(a, b, ZeroNonlinearity { m: sc.m }).map(|x| of(&x)),
            Nonlinearity::Lorenz => match LorenzInX::of(sc) {
                Some(f) => matrix_model(a, b, f).map(|x| of(&x)),
                None => matrix_model(a, b, lorenz::LorenzNonlinearity).map(|x| of(&x)),
            },
        },
    };
    r.map_err(|e| plant_err(sc, e))
}

/// How the truth plant is composed beyond what the file says: the adapters a sweep draws.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlantOptions {
    /// Scale k of the disturbance's time argument, d(t, ·) → d(k t, ·) (None: k = 1).
    pub frequency_scale: Option<f64>,
}

/// Model + disturbance, composed last, each adapter acting on the disturbance only.
fn compose<Mo, D>(model: Mo, dist: D, o: PlantOptions) -> Result<Box<dyn Plant<f64>>, PlantError>
where
    Mo: NominalModel<f64> + ModelDims + 'static,
    D: Disturbance<f64> + 'static,
    nalgebra::DefaultAllocator:
        nalgebra::allocator::Allocator<Mo::N, Mo::M> + nalgebra::allocator::Allocator<Mo::M>,
{
    Ok(match o.frequency_scale {
        Some(k) => Box::new(UncertainPlant::new(model, TimeScaled::new(dist, k))?),
        None => Box::new(UncertainPlant::new(model, dist)?),
    })
}

/// A linear plant's model with its expression uncertainty (`None`: d = 0).
fn compose_linear<Mo>(
    model: Mo,
    dist: Option<LinearExprDisturbance>,
    o: PlantOptions,
) -> Result<Box<dyn Plant<f64>>, PlantError>
where
    Mo: NominalModel<f64> + ModelDims + 'static,
    nalgebra::DefaultAllocator:
        nalgebra::allocator::Allocator<Mo::N, Mo::M> + nalgebra::allocator::Allocator<Mo::M>,
{
    let m = model.input_dim();
    match dist {
        Some(d) => compose(model, d, o),
        None => compose(model, NoDisturbance { m }, o),
    }
}

/// The paper's Lorenz uncertainty (Section IV-B) with amplitude and input gain scaled by `k`
/// (`uncertainty.scale`).
pub(crate) fn lorenz_uncertainty(k: f64) -> lorenz::LorenzUncertaintyParams {
    let d = lorenz::LorenzUncertaintyParams::default();
    let g = d.input_gain;
    lorenz::LorenzUncertaintyParams {
        scale: k * d.scale,
        input_gain: [[k * g[0][0], k * g[0][1]], [k * g[1][0], k * g[1][1]]],
        ..d
    }
}

/// The paper's Duffing uncertainty (Section IV-A) with its gains scaled by `k`
/// (`uncertainty.scale`).
pub(crate) fn duffing_uncertainty(k: f64) -> duffing::DuffingUncertaintyParams {
    let d = duffing::DuffingUncertaintyParams::default();
    duffing::DuffingUncertaintyParams {
        amplitude: k * d.amplitude,
        sin_gain: k * d.sin_gain,
        product_gain: k * d.product_gain,
        input_gain: k * d.input_gain,
        ..d
    }
}

/// The truth plant of the scenario: `smc_plant`'s model of the named system (or
/// [`RegularFormModel`] for matrices) plus the chosen uncertainty (eq. 5).
pub fn build_plant(sc: &Scenario) -> Result<Box<dyn Plant<f64>>, ScenarioError> {
    build_plant_with(sc, PlantOptions::default())
}

/// [`build_plant`] with the adapters of `o`.
pub fn build_plant_with(
    sc: &Scenario,
    o: PlantOptions,
) -> Result<Box<dyn Plant<f64>>, ScenarioError> {
    let k = match sc.uncertainty {
        UncertaintySpec::Paper { scale } => Some(scale),
        // only with a custom plant (validation), which is built below
        UncertaintySpec::None | UncertaintySpec::Expression { .. } => None,
    };
    let none = NoDisturbance { m: sc.m };
    if let PlantSpec::Custom(c) = &sc.plant {
        let model = ExprModel::new(sc, c, &c.truth_params)?;
        let r = match &sc.uncertainty {
            UncertaintySpec::Expression { d, scale } => {
                compose(model, ExprDisturbance::new(sc, c, d, *scale)?, o)
            }
            _ => compose(model, none, o),
        };
        return r.map_err(|e| plant_err(sc, e));
    }
    let r = match (&sc.plant, k) {
        (PlantSpec::External { .. }, _) | (PlantSpec::Custom(_), _) => return Err(external(sc)),
        (PlantSpec::Duffing(p), Some(k)) => {
            let d = duffing_uncertainty(k);
            p.model().and_then(|m| compose(m, d.disturbance()?, o))
        }
        (PlantSpec::Lorenz(p), Some(k)) => {
            let d = lorenz_uncertainty(k);
            p.model().and_then(|m| compose(m, d.disturbance()?, o))
        }
        (PlantSpec::Chen(p), Some(k)) => {
            let d = chen::ChenUncertaintyParams::default();
            let d = chen::ChenUncertaintyParams {
                amplitude: d.amplitude.map(|x| k * x),
                state_gain: k * d.state_gain,
                input_gain: k * d.input_gain,
                ..d
            };
            p.model().and_then(|m| compose(m, d.disturbance()?, o))
        }
        (PlantSpec::HyperRossler(p), Some(k)) => {
            let u = hyper_rossler::HyperRosslerUncertaintyParams::default();
            let u = hyper_rossler::HyperRosslerUncertaintyParams {
                amplitude: u.amplitude.map(|x| k * x),
                state_gain: k * u.state_gain,
                input_gain: k * u.input_gain,
                ..u
            };
            p.model().and_then(|m| compose(m, u.disturbance()?, o))
        }
        (PlantSpec::Manipulator(p), k) => {
            let u = manipulator::ManipulatorUncertaintyParams::default().scaled(k.unwrap_or(0.0));
            p.with_extra_payload(u.extra_payload)
                .model()
                .and_then(|m| compose(m, u.disturbance()?, o))
        }
        (PlantSpec::Quadrotor(p), k) => {
            let u = quadrotor::QuadrotorUncertaintyParams::default().scaled(k.unwrap_or(0.0));
            p.with_inertia_error(u.inertia_error)
                .and_then(|p| p.model())
                .and_then(|m| compose(m, u.disturbance()?, o))
        }
        (PlantSpec::Duffing(p), None) => p.model().and_then(|m| compose(m, none, o)),
        (PlantSpec::Lorenz(p), None) => p.model().and_then(|m| compose(m, none, o)),
        (PlantSpec::Chen(p), None) => p.model().and_then(|m| compose(m, none, o)),
        (PlantSpec::HyperRossler(p), None) => p.model().and_then(|m| compose(m, none, o)),
        (
            PlantSpec::Linear {
                a, b, nonlinearity, ..
            },
            _,
        ) => {
            let dist = match &sc.uncertainty {
                UncertaintySpec::Expression { d, scale } => {
                    Some(LinearExprDisturbance::new(sc, d, *scale)?)
                }
                _ => None,
            };
            match nonlinearity {
                Nonlinearity::Expression(e) => {
                    let model = LinearExprModel::new(sc, &e.truth_params)?
                        .ok_or_else(|| sc.source.invalid("plant", "not a linear plant"))?;
                    compose_linear(model, dist, o)
                }
                Nonlinearity::None => matrix_model(a, b, ZeroNonlinearity { m: sc.m })
                    .and_then(|model| compose_linear(model, dist, o)),
                Nonlinearity::Lorenz => match LorenzInX::of(sc) {
                    Some(f) => {
                        matrix_model(a, b, f).and_then(|model| compose_linear(model, dist, o))
                    }
                    None => matrix_model(a, b, lorenz::LorenzNonlinearity)
                        .and_then(|model| compose_linear(model, dist, o)),
                },
            }
        }
    };
    r.map_err(|e| plant_err(sc, e))
}

/// The Lorenz nonlinearity `f = [−x1 x3, x1 x2]` of a `system = "linear"` plant given
/// outside regular form, written (like A and B) in the file's coordinates x and evaluated at
/// `x = T⁻¹ z`: `ż = A* z + B* (f(T⁻¹ z) + u + d)` (eq. 4–5). Without a transform the plain
/// [`lorenz::LorenzNonlinearity`] of z is used (z = x), so such files run as before.
#[derive(Clone, Copy, Debug)]
struct LorenzInX {
    /// T⁻¹, 3×3, row-major.
    t_inv: [[f64; 3]; 3],
}

impl LorenzInX {
    /// `Some` when the plant carries a regular-form transform (then n = 3 by validation).
    fn of(sc: &Scenario) -> Option<Self> {
        let t = sc.plant.transform()?;
        let mut t_inv = [[0.0; 3]; 3];
        for (i, row) in t_inv.iter_mut().enumerate() {
            for (j, x) in row.iter_mut().enumerate() {
                *x = t.t_inv.get(i, j);
            }
        }
        Some(Self { t_inv })
    }
}

impl smc_plant::Nonlinearity<f64> for LorenzInX {
    fn dim(&self) -> usize {
        2
    }
    fn state_dim(&self) -> Option<usize> {
        Some(3)
    }
    fn eval(&self, _t: f64, z: &[f64], f: &mut [f64]) {
        let x = self.t_inv.map(|r| r[0] * z[0] + r[1] * z[1] + r[2] * z[2]);
        f[0] = -x[0] * x[2];
        f[1] = x[0] * x[1];
    }
}

/// A plant given as matrices plus a named nonlinearity: [`RegularFormModel`] with runtime
/// sizes, `B*` checked to be `[0; B2]` (eq. 7).
fn matrix_model<F: smc_plant::Nonlinearity<f64>>(
    a: &Mat,
    b: &Mat,
    f: F,
) -> Result<RegularFormModel<f64, Dyn, Dyn, F>, PlantError> {
    RegularFormModel::<f64, Dyn, Dyn, F>::from_b_star(dmat(a), &dmat(b), f)
}

/// The nominal model the controller is designed on (no uncertainty): `A* z + B* f(t, z)`.
pub fn build_model(sc: &Scenario) -> Result<Box<dyn NominalModel<f64>>, ScenarioError> {
    let m = sc.m;
    let r: Result<Box<dyn NominalModel<f64>>, PlantError> = match &sc.plant {
        PlantSpec::External { .. } => return Err(external(sc)),
        PlantSpec::Custom(c) => return Ok(Box::new(ExprModel::new(sc, c, &c.params)?)),
        PlantSpec::Duffing(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::Lorenz(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::Chen(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::HyperRossler(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::Manipulator(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::Quadrotor(p) => p.model().map(|x| Box::new(x) as _),
        PlantSpec::Linear {
            a, b, nonlinearity, ..
        } => match nonlinearity {
            Nonlinearity::Expression(e) => {
                return LinearExprModel::new(sc, &e.params)?
                    .map(|x| Box::new(x) as _)
                    .ok_or_else(|| sc.source.invalid("plant", "not a linear plant"));
            }
            Nonlinearity::None => {
                matrix_model(a, b, ZeroNonlinearity { m }).map(|x| Box::new(x) as _)
            }
            Nonlinearity::Lorenz => match LorenzInX::of(sc) {
                Some(f) => matrix_model(a, b, f).map(|x| Box::new(x) as _),
                None => matrix_model(a, b, lorenz::LorenzNonlinearity).map(|x| Box::new(x) as _),
            },
        },
    };
    r.map_err(|e| plant_err(sc, e))
}

/// A truth plant whose uncertainty sees a *reference* sliding variable (a fixed surface
/// evaluated on the state) instead of the running controller's own `s`.
///
/// The paper's Lorenz uncertainty is scaled by `‖s‖^(1/2)` (Section IV-B). Comparing laws
/// whose sliding variables differ (TSMC-LMI's integral `s` starts at 0) would hand each law a
/// different disturbance; `smc paper` therefore evaluates the `‖s‖` factor with the paper's
/// surface (eq. 9) for every method, so all three face the same `d(t, z, u)`.
pub struct ReferenceSurfacePlant {
    inner: Box<dyn Plant<f64>>,
    surface: Box<dyn SlidingSurface<f64>>,
    s: Vec<f64>,
}

impl ReferenceSurfacePlant {
    /// Wraps `inner`; `surface` must have `m` components.
    pub fn new(inner: Box<dyn Plant<f64>>, surface: Box<dyn SlidingSurface<f64>>) -> Self {
        let m = surface.surface_dim();
        Self {
            inner,
            surface,
            s: vec![0.0; m],
        }
    }
}

impl Plant<f64> for ReferenceSurfacePlant {
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        self.surface.value(z, &mut self.s);
        self.inner.rhs(
            t,
            z,
            PlantInput {
                u: input.u,
                s: &self.s,
            },
            dz,
        );
    }
}

/// A surface construction error at `surface.<param>` when it names one of the file's keys
/// ([`SurfaceError::param`]), else at `surface`.
fn surface_err(sc: &Scenario, e: SurfaceError) -> ScenarioError {
    let key = match e.param() {
        Some(p @ ("upsilon" | "lambda" | "gamma" | "alpha")) => format!("surface.{p}"),
        _ => "surface".to_string(),
    };
    sc.source.rejected(key, e)
}

/// The sliding surface of the scenario (s(z) of eq. 9 or s = Qz).
pub fn build_surface(sc: &Scenario) -> Result<Box<dyn SlidingSurface<f64>>, ScenarioError> {
    match &sc.surface {
        SurfaceSpec::Linear { upsilon } => {
            let s = LinearSurface::<f64, Dyn, Dyn>::new(&dmat(upsilon))
                .map_err(|e| surface_err(sc, e))?;
            Ok(Box::new(s))
        }
        SurfaceSpec::Nonlinear {
            upsilon,
            lambda,
            gamma,
            alpha,
            jacobian,
        } => {
            let s = NonlinearSurface::<f64, Dyn, Dyn>::new(
                &dmat(upsilon),
                &dmat(lambda),
                &dmat(gamma),
                *alpha,
                InitialState::Z(&sc.simulation.initial_state),
            )
            .map_err(|e| surface_err(sc, e))?
            .with_jacobian_form(match jacobian {
                JacobianKind::Exact => JacobianForm::Exact,
                JacobianKind::Paper => JacobianForm::Paper,
            });
            Ok(Box::new(s))
        }
        SurfaceSpec::Integral => Err(sc.source.invalid(
            "controller.law",
            "the integral sliding variable of tsmc-lmi is part of that law, not a surface",
        )),
    }
}

/// A controller construction error: the conditioning and the regular form of QB* are B's (QB*
/// = [Υ I]·[0; B2] = B2 whatever Υ is); parameter errors go to their keys
/// ([`validate::control_error`]).
fn control_err(sc: &Scenario, e: ControlError) -> ScenarioError {
    match &e {
        ControlError::IllConditioned { .. } => sc.source.rejected_at(
            &[b2_key(sc)],
            e,
            " — QB* = B2 + Υ·0 must be invertible: check B (plant.b) and that Q = [Υ I] (eq. 26)",
        ),
        ControlError::NotRegularForm { .. } => sc.source.rejected(b2_key(sc), e),
        ControlError::NonFinite { what: "Q", .. } => sc.source.rejected("surface", e),
        _ => validate::control_error(&sc.source, e),
    }
}

/// The reaching law of the scenario.
pub fn build_law(sc: &Scenario) -> Result<Box<dyn ReachingLaw<f64>>, ScenarioError> {
    let m = sc.m;
    let e = |err| control_err(sc, err);
    Ok(match &sc.controller {
        ControllerSpec::PaperAsta { gains, safeguards } => {
            Box::new(PaperAsta::<f64>::with_safeguards(m, *gains, *safeguards).map_err(e)?)
        }
        ControllerSpec::FirstOrder(p) => Box::new(FirstOrderSmc::<f64>::new(m, *p).map_err(e)?),
        ControllerSpec::Sta { gains, .. } => {
            Box::new(SuperTwisting::<f64>::new(m, *gains).map_err(e)?)
        }
        ControllerSpec::Msta(gains) => Box::new(UnitVectorSta::<f64>::new(m, *gains).map_err(e)?),
        ControllerSpec::ShtesselAsta(p) => {
            Box::new(AdaptiveSuperTwisting::<f64>::new(m, *p).map_err(e)?)
        }
        ControllerSpec::TsmcLmi { .. } | ControllerSpec::SmcNdo { .. } => {
            return Err(sc.source.invalid(
                "controller.law",
                format!(
                    "`{}` is a complete controller, not a reaching law for eq. (26)",
                    sc.controller.law()
                ),
            ))
        }
    })
}

/// The equivalent-control controller (eq. 26) of the scenario.
pub fn build_smc(sc: &Scenario) -> Result<DynSmc, ScenarioError> {
    build_smc_on(sc, build_model(sc)?)
}

/// [`build_smc`] on a given nominal model (the scenario's surface, law and actuator).
pub fn build_smc_on(
    sc: &Scenario,
    model: Box<dyn NominalModel<f64>>,
) -> Result<DynSmc, ScenarioError> {
    let surface = build_surface(sc)?;
    let law = build_law(sc)?;
    let options = controller_options(sc);
    DynSmc::with_options(surface, model, law, options).map_err(|e| control_err(sc, e))
}

/// The controller options of the scenario: the actuator's saturation and anti-windup.
pub fn controller_options(sc: &Scenario) -> ControllerOptions {
    let mut options = ControllerOptions::default();
    if let (crate::spec::Discretisation::Implicit, Mode::Sampled { ts }) =
        (sc.simulation.discretisation, sc.simulation.mode)
    {
        options.discretisation = smc_control::Discretisation::Implicit { sample_period: ts };
    }
    if let Some(a) = &sc.actuator {
        options.saturation = Some(Saturation {
            u_max: a.u_max,
            anti_windup: if a.conditional_anti_windup {
                AntiWindup::ConditionalIntegration
            } else {
                AntiWindup::None
            },
            freeze_adaptation: a.freeze_adaptation,
        });
    }
    options
}

/// A comparison-law construction error at the most precise key, from the error's structured
/// fields ([`CompareError::param`], [`MatrixKey`]).
fn compare_err(sc: &Scenario, e: CompareError) -> ScenarioError {
    let key = match &e {
        CompareError::InvalidParameter {
            param: "sample_period",
            ..
        } => "simulation.ts".to_string(),
        CompareError::InvalidParameter { param, .. } => format!("controller.{param}"),
        CompareError::BadMatrix { which, .. } => match which {
            MatrixKey::GB => "controller.g".into(),
            // Q B* = B2 for Q = [Υ I] (eq. 10), and BᵀB is B's Gram matrix: both are B's.
            MatrixKey::QB | MatrixKey::Btb | MatrixKey::BStar => b2_key(sc).into(),
            MatrixKey::LB => observer_key(sc).into(),
            _ => "controller".into(),
        },
        CompareError::DimensionMismatch { what, .. } if what.starts_with("output") => {
            "controller.output".into()
        }
        CompareError::Lmi(l) => match l.param() {
            Some("q") => "controller.riccati_q".into(),
            Some("r") => "controller.riccati_r".into(),
            // Every other LMI failure (infeasible, margin) is about the decay rate asked for.
            _ => "controller.decay".into(),
        },
        _ => "controller".into(),
    };
    sc.source.rejected(key, e)
}

/// `Q = [Υ I]` (eq. 10) as an m×n matrix.
pub fn q_matrix(upsilon: &Mat) -> DMatrix<f64> {
    let (m, p) = (upsilon.rows, upsilon.cols);
    DMatrix::from_fn(m, p + m, |i, j| {
        if j < p {
            upsilon.get(i, j)
        } else if j - p == i {
            1.0
        } else {
            0.0
        }
    })
}

/// The TSMC-LMI parameters of a `law = "tsmc-lmi"` scenario (defaults resolved).
pub fn tsmc_params(sc: &Scenario, a_star: &DMatrix<f64>) -> Option<TsmcLmiParams> {
    let ControllerSpec::TsmcLmi {
        decay,
        riccati,
        cnf_beta,
        cnf_gamma,
        output,
        g,
        k1,
        k2,
        power,
        d_bar,
        eta,
        switching: sw,
    } = &sc.controller
    else {
        return None;
    };
    Some(TsmcLmiParams {
        a_lin: a_star.clone(),
        decay: *decay,
        riccati_weights: riccati.as_ref().map(|(q, r)| (dmat(q), dmat(r))),
        cnf_beta: *cnf_beta,
        cnf_gamma: *cnf_gamma,
        output: output
            .as_ref()
            .map_or_else(|| DMatrix::identity(sc.n, sc.n), dmat),
        g: g.as_ref().map(dmat),
        k1: *k1,
        k2: *k2,
        power: *power,
        d_bar: *d_bar,
        eta: *eta,
        switching: *sw,
    })
}

/// The SMC-NDO parameters of a `law = "smc-ndo"` scenario (defaults resolved).
pub fn ndo_params(sc: &Scenario, b_star: &DMatrix<f64>) -> Result<SmcNdoParams, ScenarioError> {
    let ControllerSpec::SmcNdo {
        k,
        epsilon,
        switching: sw,
        observer,
        d_hat0,
    } = &sc.controller
    else {
        return Err(sc.source.invalid("controller.law", "not smc-ndo"));
    };
    let Some(upsilon) = sc.surface.upsilon() else {
        return Err(sc
            .source
            .invalid("surface", "smc-ndo needs [surface] kind = \"linear\""));
    };
    let observer_gain = match observer {
        Ok(ell) => {
            SmcNdoParams::scalar_observer_gain(*ell, b_star).map_err(|e| compare_err(sc, e))?
        }
        Err(l) => dmat(l),
    };
    Ok(SmcNdoParams {
        surface: q_matrix(upsilon),
        k: *k,
        epsilon: *epsilon,
        switching: *sw,
        observer_gain,
        d_hat0: d_hat0.clone(),
        sample_period: match sc.simulation.mode {
            Mode::Sampled { ts } => Some(ts),
            Mode::Continuous => None,
        },
    })
}

/// The key of a problem with SMC-NDO's observer gain L: `controller.observer_gain` when the
/// file gives L, else B's key (L is derived from B).
fn observer_key(sc: &Scenario) -> &'static str {
    match &sc.controller {
        ControllerSpec::SmcNdo {
            observer: Err(_), ..
        } => "controller.observer_gain",
        _ => b2_key(sc),
    }
}

/// `max Re λ(−L B*)` of an SMC-NDO design ([`smc_linalg::spectral_abscissa`]), as a bad-input
/// error at the observer's key (`controller.observer_gain` when the file gives L, else B's) when the bounded eigenvalue iteration does not converge.
pub fn ndo_observer_abscissa(
    sc: &Scenario,
    params: &SmcNdoParams,
    b_star: &DMatrix<f64>,
) -> Result<f64, ScenarioError> {
    let neg_lb = -(&params.observer_gain * b_star);
    smc_linalg::spectral_abscissa(&neg_lb).map_err(|e| {
        sc.source.rejected_at(
            &[observer_key(sc)],
            e,
            " (−L B* is numerically too close to a degenerate case, e.g. L B* = ℓ I plus \
             rounding: perturb B or give observer_gain)",
        )
    })
}

fn norm_and_condition(m: &DMatrix<f64>) -> (f64, f64) {
    let sv = m.singular_values();
    let (hi, lo) = (sv.max(), sv.min());
    (hi, if lo > 0.0 { hi / lo } else { f64::INFINITY })
}

/// A controller with ‖QB*‖₂ and cond₂(QB*) (for TSMC-LMI: of GB).
pub type BuiltController = (Box<dyn Controller<f64>>, f64, f64);

/// The scenario's controller: eq. (26) with the chosen reaching law, or one of the comparison
/// laws (TSMC-LMI, SMC-NDO). Returns it with ‖QB*‖₂ and cond₂(QB*) (for TSMC-LMI: of GB).
pub fn build_controller(sc: &Scenario) -> Result<BuiltController, ScenarioError> {
    let is_compare = matches!(
        sc.controller,
        ControllerSpec::TsmcLmi { .. } | ControllerSpec::SmcNdo { .. }
    );
    if !is_compare {
        let smc = build_smc(sc)?;
        let (qn, qc) = (smc.qb_norm(), smc.qb_condition());
        return Ok((Box::new(smc), qn, qc));
    }
    if sc.actuator.is_some() {
        return Err(sc.source.invalid(
            "actuator",
            format!(
                "actuator saturation is not supported by law = \"{}\"",
                sc.controller.law()
            ),
        ));
    }
    let (a, b) = pair(sc)?;
    let model = build_model(sc)?;
    match &sc.controller {
        ControllerSpec::TsmcLmi { .. } => {
            let params = tsmc_params(sc, &a)
                .ok_or_else(|| sc.source.invalid("controller", "not tsmc-lmi"))?;
            let c = TsmcLmi::new(model, params).map_err(|e| compare_err(sc, e))?;
            let (qn, qc) = norm_and_condition(c.gb());
            Ok((Box::new(c), qn, qc))
        }
        _ => {
            let params = ndo_params(sc, &b)?;
            // A non-converging eigenvalue iteration is reported as such (SmcNdo::new would only
            // see a NaN abscissa and call −L B* not Hurwitz).
            ndo_observer_abscissa(sc, &params, &b)?;
            let (qn, qc) = norm_and_condition(&(&params.surface * &b));
            let c = SmcNdo::new(model, params).map_err(|e| compare_err(sc, e))?;
            Ok((Box::new(c), qn, qc))
        }
    }
}

/// Builds plant and controller.
pub fn build(sc: &Scenario) -> Result<Built, ScenarioError> {
    let plant = build_plant(sc)?;
    let (controller, qb_norm, qb_condition) = build_controller(sc)?;
    Ok(Built {
        plant,
        controller,
        qb_norm,
        qb_condition,
    })
}

/// The seam for parts written in Rust: the scenario's surface, reaching law and actuator
/// (and, through [`crate::run`], its integrator and horizon) around a nominal `model` and a
/// truth `plant` the caller supplies. Typically the file says `system = "external"` with the
/// dimensions `n`, `m`; with a named or matrix plant in the file, the caller's parts replace
/// it. Both must have the scenario's n and m. The controller checks the model as for a built
/// one (regular form of `B*`, conditioning of `QB*`). The comparison laws (`tsmc-lmi`,
/// `smc-ndo`) need the plant's matrices and are refused.
pub fn build_with_plant(
    sc: &Scenario,
    model: Box<dyn NominalModel<f64>>,
    plant: Box<dyn Plant<f64>>,
) -> Result<Built, ScenarioError> {
    for (what, n, m) in [
        ("model", model.state_dim(), model.input_dim()),
        ("plant", plant.state_dim(), plant.input_dim()),
    ] {
        if (n, m) != (sc.n, sc.m) {
            return Err(sc.source.invalid(
                "plant",
                format!(
                    "the caller's {what} has n = {n}, m = {m}; the scenario has n = {}, m = {}",
                    sc.n, sc.m
                ),
            ));
        }
    }
    if matches!(
        sc.controller,
        ControllerSpec::TsmcLmi { .. } | ControllerSpec::SmcNdo { .. }
    ) {
        return Err(sc.source.invalid(
            "controller.law",
            format!(
                "law = \"{}\" needs the plant's matrices (A*, B*): not available with a plant \
                 supplied by the caller",
                sc.controller.law()
            ),
        ));
    }
    let smc = build_smc_on(sc, model)?;
    let (qb_norm, qb_condition) = (smc.qb_norm(), smc.qb_condition());
    Ok(Built {
        plant,
        controller: Box::new(smc),
        qb_norm,
        qb_condition,
    })
}
