//! The statically typed path behind the scenario layer: for the common shapes (a named system
//! with compile-time sizes, the paper's uncertainty, the nonlinear surface of eq. 9) the truth
//! plant and the controller of eq. (26) are built as concrete types, so that one run is the
//! same monomorphised loop as a hand-composed one (`Simulation<UncertainPlant<…>,
//! SlidingModeController<…, Const<n>, Const<m>>>`) instead of boxed parts with runtime sizes.
//!
//! The choice is made once per run ([`with_typed_parts`]); a [`PartsVisitor`] receives the
//! typed parts. Every part is built by the same constructors, with the same arguments, as the
//! boxed path of [`super::build`], and the `Const` and `Dyn` kernels perform the same
//! operations in the same order (docs/architecture.md, "Size-specialised copies"), so both
//! paths give the same bits: the shipped scenarios' outputs are byte-identical
//! (`tests/typed_path.rs`). Anything outside the typed shapes, and any construction error,
//! hands the visitor back so that the caller takes the boxed path, which reports errors.
//!
//! Typed shapes: `system = "lorenz"` (n = 3, m = 2) and `system = "duffing"` (n = 2, m = 1) with
//! `uncertainty.kind = "paper"`, `surface.kind = "nonlinear"`; the reaching law is concrete for
//! `paper-asta` (eq. 27–28) and boxed (`Box<dyn ReachingLaw>`, still over compile-time sizes)
//! for the other laws of eq. (26). A sweep's time scale of d ([`PlantOptions`]) and its
//! measurement noise ([`Noise`]) are typed adapters too.

use smc_control::{PaperAsta, SlidingModeController};
use smc_core::{Controller, ControllerFault, ModelDims, NominalModel, Plant, Real};
use smc_plant::{TimeScaled, UncertainPlant};
use smc_surface::{InitialState, JacobianForm, NonlinearSurface};

use super::{controller_options, dmat, duffing_uncertainty, lorenz_uncertainty, PlantOptions};
use crate::spec::{
    ControllerSpec, JacobianKind, PlantSpec, Scenario, SurfaceSpec, UncertaintySpec,
};
use crate::sweep::wrap::NoisyController;

/// What to do with the typed parts: called once, with the concrete plant and controller types.
pub trait PartsVisitor {
    /// The visitor's result.
    type Output;
    /// Receives the truth plant and the controller; `D` is the dimension n + q of the
    /// continuous-mode closed-loop ODE when it is known at compile time (the paper's law:
    /// q = m + 1), else 0.
    fn visit<const D: usize, P: Plant<f64>, C: Controller<f64>>(
        self,
        plant: P,
        controller: C,
    ) -> Self::Output;
}

/// Measurement noise of a sweep draw, added by [`NoisyController`] (see there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Noise {
    /// Standard deviation of ν.
    pub std: f64,
    /// Seed of the noise sequence.
    pub seed: u64,
    /// Slot length (s).
    pub slot: f64,
}

/// The nominal model of a typed run, under a type of this crate's own.
///
/// Every method forwards to the wrapped model (inlined: the same operations, the same bits).
/// Why the wrapper: rustc shares a generic function's machine code with downstream crates
/// when an upstream crate has instantiated it with the same types, and a downstream call to
/// that shared copy goes through the global offset table (an indirect call) instead of a
/// direct call to a copy of its own. `SlidingModeController::compute_into` is a real
/// (`#[inline(never)]`) call, so if this crate instantiated the controller over the plain
/// `LorenzModel`/`DuffingModel`, every downstream crate that builds the same controller (a
/// user's loop, the controller benchmarks) would call this crate's copy indirectly
/// (docs/performance.md, "The constant case back to its pre-B*(t, z) cost").
#[derive(Clone, Debug)]
struct TypedModel<Nm>(Nm);

impl<T: Real, Nm: NominalModel<T>> NominalModel<T> for TypedModel<Nm> {
    #[inline(always)]
    fn state_dim(&self) -> usize {
        self.0.state_dim()
    }
    #[inline(always)]
    fn input_dim(&self) -> usize {
        self.0.input_dim()
    }
    #[inline(always)]
    fn drift(&self, t: T, z: &[T], out: &mut [T]) {
        self.0.drift(t, z, out)
    }
    #[inline(always)]
    fn input_matrix(&self, out: &mut [T]) {
        self.0.input_matrix(out)
    }
    #[inline(always)]
    fn input_matrix_at(&self, t: T, z: &[T], out: &mut [T]) {
        self.0.input_matrix_at(t, z, out)
    }
    #[inline(always)]
    fn constant_input(&self) -> bool {
        self.0.constant_input()
    }
    #[inline(always)]
    fn domain_fault(&self, t: T, z: &[T]) -> Option<ControllerFault> {
        self.0.domain_fault(t, z)
    }
}

impl<Nm: ModelDims> ModelDims for TypedModel<Nm> {
    type N = Nm::N;
    type M = Nm::M;
    #[inline(always)]
    fn dims(&self) -> (Self::N, Self::M) {
        self.0.dims()
    }
}

/// The truth plant with or without the time-scaled disturbance.
enum Truth<A, B> {
    Plain(A),
    Scaled(B),
}

fn visit_truth<
    const D: usize,
    A: Plant<f64>,
    B: Plant<f64>,
    C: Controller<f64>,
    V: PartsVisitor,
>(
    truth: Truth<A, B>,
    controller: C,
    v: V,
) -> V::Output {
    match truth {
        Truth::Plain(p) => v.visit::<D, _, _>(p, controller),
        Truth::Scaled(p) => v.visit::<D, _, _>(p, controller),
    }
}

fn visit_noisy<
    const D: usize,
    A: Plant<f64>,
    B: Plant<f64>,
    C: Controller<f64>,
    V: PartsVisitor,
>(
    truth: Truth<A, B>,
    controller: C,
    noise: Option<Noise>,
    v: V,
) -> V::Output {
    match noise {
        Some(n) => visit_truth::<D, _, _, _, _>(
            truth,
            NoisyController::new(controller, n.std, n.seed, n.slot),
            v,
        ),
        None => visit_truth::<D, _, _, _, _>(truth, controller, v),
    }
}

/// The nonlinear surface of `sc` with compile-time sizes (the arguments of
/// [`super::build_surface`]).
fn surface<N, M>(sc: &Scenario) -> Option<NonlinearSurface<f64, N, M>>
where
    N: nalgebra::DimName,
    M: nalgebra::DimName,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<M, N>,
{
    let SurfaceSpec::Nonlinear {
        upsilon,
        lambda,
        gamma,
        alpha,
        jacobian,
    } = &sc.surface
    else {
        return None;
    };
    let s = NonlinearSurface::<f64, N, M>::new(
        &dmat(upsilon),
        &dmat(lambda),
        &dmat(gamma),
        *alpha,
        InitialState::Z(&sc.simulation.initial_state),
    )
    .ok()?
    .with_jacobian_form(match jacobian {
        JacobianKind::Exact => JacobianForm::Exact,
        JacobianKind::Paper => JacobianForm::Paper,
    });
    Some(s)
}

/// One named system: `$model` is the nominal model of the controller, `$truth_model` and
/// `$dist` the truth plant's parts; `$n`, `$m` its compile-time sizes and `$d` = n + m + 1 the
/// closed-loop ODE dimension under the paper's law.
macro_rules! typed_system {
    ($nominal:expr, $o:expr, $noise:expr, $v:expr, $model:expr, $truth_model:expr, $dist:expr, $n:ty, $m:ty, $d:expr) => {{
        let (nominal, o, noise, v) = ($nominal, $o, $noise, $v);
        let parts = (|| {
            let model = TypedModel($model.ok()?);
            let tm = $truth_model.ok()?;
            let d = $dist.ok()?;
            let truth = match o.frequency_scale {
                Some(k) => Truth::Scaled(UncertainPlant::new(tm, TimeScaled::new(d, k)).ok()?),
                None => Truth::Plain(UncertainPlant::new(tm, d).ok()?),
            };
            Some((model, truth, surface::<$n, $m>(nominal)?))
        })();
        let Some((model, truth, s)) = parts else {
            return Err(v);
        };
        let options = controller_options(nominal);
        match &nominal.controller {
            ControllerSpec::PaperAsta { gains, safeguards } => {
                let Ok(law) = PaperAsta::<f64>::with_safeguards(nominal.m, *gains, *safeguards)
                else {
                    return Err(v);
                };
                match SlidingModeController::with_options(s, model, law, options) {
                    Ok(c) => Ok(visit_noisy::<{ $d }, _, _, _, _>(truth, c, noise, v)),
                    Err(_) => Err(v),
                }
            }
            _ => {
                let Ok(law) = super::build_law(nominal) else {
                    return Err(v);
                };
                match SlidingModeController::with_options(s, model, law, options) {
                    Ok(c) => Ok(visit_noisy::<0, _, _, _, _>(truth, c, noise, v)),
                    Err(_) => Err(v),
                }
            }
        }
    }};
}

/// Builds the controller of `nominal` and the truth plant of `truth` (with the adapters of `o`
/// and `noise`) as concrete types and hands them to `v`, when the scenario has one of the typed
/// shapes (module docs) and every part builds. Otherwise returns `Err(v)`, and the caller takes
/// the boxed path ([`super::build`]), which reports any construction error at its key.
///
/// `nominal` and `truth` differ in a sweep (parameter mismatch, scaled uncertainty); for a
/// plain run both are the scenario.
pub fn with_typed_parts<V: PartsVisitor>(
    nominal: &Scenario,
    truth: &Scenario,
    o: PlantOptions,
    noise: Option<Noise>,
    v: V,
) -> Result<V::Output, V> {
    let UncertaintySpec::Paper { scale } = truth.uncertainty else {
        return Err(v);
    };
    match (&nominal.plant, &truth.plant) {
        (PlantSpec::Lorenz(pn), PlantSpec::Lorenz(pt)) => typed_system!(
            nominal,
            o,
            noise,
            v,
            pn.model::<f64>(),
            pt.model::<f64>(),
            lorenz_uncertainty(scale).disturbance::<f64>(),
            nalgebra::U3,
            nalgebra::U2,
            6
        ),
        (PlantSpec::Duffing(pn), PlantSpec::Duffing(pt)) => typed_system!(
            nominal,
            o,
            noise,
            v,
            pn.model::<f64>(),
            pt.model::<f64>(),
            duffing_uncertainty(scale).disturbance::<f64>(),
            nalgebra::U2,
            nalgebra::U1,
            4
        ),
        _ => Err(v),
    }
}
