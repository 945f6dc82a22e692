//! # smc-core
//!
//! The traits every other crate of the `smc` workspace is composed through, and the small
//! numeric helpers (`sgn` with `sgn(0) = 0`, `sig`, `sat`, safe unit vectors) that sliding-mode
//! control needs everywhere. `no_std` (disable the default `std` feature), generic over the
//! scalar type [`Real`] (`f32` and `f64`).
//!
//! ## Conventions (binding for every crate)
//!
//! * The system is in the regular form of the paper, eq. (5)/(8): `z = [z1; z2]`,
//!   `z1 ∈ R^(n-m)` unactuated, `z2 ∈ R^m` actuated, `ż = A* z + B* f(z,t) + B* (u + d)`.
//! * Vectors cross trait boundaries as slices (`&[T]`, `&mut [T]`); matrices as column-major
//!   slices (nalgebra's layout). Implementations use nalgebra internally and are generic over
//!   `nalgebra::Dim`, so one implementation serves fixed (`Const<N>`) and runtime (`Dyn`) sizes.
//!   Slices make every trait object-safe, so a scenario file can pick parts at run time.
//! * **Controller memory is state.** The super-twisting integral σ, the adaptive gain κ̂ and any
//!   observer state live in a slice `w` owned by the simulator and integrated with the plant (or
//!   advanced once per sample in sampled-data mode). [`Controller::compute`] never mutates it; it
//!   returns `ẇ`. `&mut self` on evaluation methods is for preallocated scratch buffers only.
//! * Evaluation allocates nothing.
#![cfg_attr(not(feature = "std"), no_std)]
#![forbid(unsafe_code)]

pub use nalgebra;

pub mod num;
pub mod switching;

pub use num::{norm, sat, sgn, sig, sig_half, unit_pow, FractionalPower, PowerPlan};
pub use switching::{InvalidSwitching, Switching};

/// The scalar type of the workspace: a real field that is `Copy` (`f32`, `f64`).
///
/// `f32` exists for microcontrollers with a single-precision FPU (Cortex-M4F); design-time
/// crates (`smc-linalg`) are `f64` only.
pub trait Real: nalgebra::RealField + Copy {
    /// Converts an `f64` literal or parameter into this scalar (rounding for `f32`).
    fn lit(x: f64) -> Self;
    /// Converts back to `f64` (exact for both `f32` and `f64`).
    fn to_f64(self) -> f64;
}

impl Real for f64 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
}

/// The nominal (design) model a controller is built on: the control-affine regular form of
/// eq. (5) without the lumped uncertainty, `ż = a(t, z) + B*(t, z) u` with
/// `a = A* z + B* f(z, t)` and `B*(t, z) = [0; B2(t, z)]` (eq. 7).
///
/// The paper's `B*` is constant; a model whose input gain depends on time and state (a
/// manipulator's inverse inertia, a gain-scheduled actuator) says so with
/// [`NominalModel::constant_input`] `= false` and provides [`NominalModel::input_matrix_at`].
/// Consumers that rely on a constant `B*` (construction-time `(QB*)⁻¹`, LMI designs) read
/// `constant_input` once at construction.
///
/// It is kept apart from the *truth* model ([`Plant`]) that a simulation integrates.
pub trait NominalModel<T: Real> {
    /// n, the number of states.
    fn state_dim(&self) -> usize;
    /// m, the number of inputs.
    fn input_dim(&self) -> usize;
    /// The drift `a(t, z) = A* z + B* f(z, t)` of eq. (5), written into `out` (length n).
    fn drift(&self, t: T, z: &[T], out: &mut [T]);
    /// The input matrix `B* = [0; B2]` of eq. (7), column-major n×m, into `out`. For a model
    /// with [`NominalModel::constant_input`] `= false` this is its value at the model's
    /// reference (design) point, which construction-time checks use; the value along a
    /// trajectory is [`NominalModel::input_matrix_at`].
    fn input_matrix(&self, out: &mut [T]);
    /// `B*(t, z) = [0; B2(t, z)]` (eq. 7 with a state-dependent `B2`), column-major n×m, into
    /// `out`. Default: the constant [`NominalModel::input_matrix`]. Must not allocate.
    #[inline]
    fn input_matrix_at(&self, _t: T, _z: &[T], out: &mut [T]) {
        self.input_matrix(out)
    }
    /// `true` (default) when `B*` does not depend on `(t, z)`, i.e.
    /// [`NominalModel::input_matrix_at`] always equals [`NominalModel::input_matrix`]: then
    /// `QB*`, `(QB*)⁻¹` and `‖QB*‖` of eq. (26)–(28) are computed once. Read once at
    /// construction by consumers.
    fn constant_input(&self) -> bool {
        true
    }
    /// `Some` when `(t, z)` lies outside the region where the model is defined (e.g. a
    /// coordinate singularity such as the Euler-angle one of a quadrotor's `B2(η)`): a
    /// controller asks before it evaluates `B*(t, z)` and reports the answer as its fault
    /// instead of producing an input from a meaningless gain. Default: `None` (defined
    /// everywhere). Read per evaluation only for models with a state-dependent `B*`.
    fn domain_fault(&self, t: T, z: &[T]) -> Option<ControllerFault> {
        let _ = (t, z);
        None
    }
}

/// The nalgebra dimension types of a model (`Const<K>` for sizes fixed at compile time, `Dyn`
/// for runtime sizes), so that code built on it — a controller, a truth-plant wrapper — can
/// size its buffers from the model's type instead of being told the sizes again.
pub trait ModelDims {
    /// The state dimension type (`Const<N>` or `Dyn`).
    type N: nalgebra::Dim;
    /// The input dimension type.
    type M: nalgebra::Dim;
    /// The dimension values (n, m).
    fn dims(&self) -> (Self::N, Self::M);
}

/// The signals a truth model may see besides its own state: the applied input and the
/// controller's current sliding variable (the paper's Lorenz uncertainty is scaled by ‖s‖^(1/2)).
#[derive(Clone, Copy, Debug)]
pub struct PlantInput<'a, T> {
    /// Applied control input u (length m).
    pub u: &'a [T],
    /// The controller's sliding variable s (length m; empty when the controller has none).
    pub s: &'a [T],
}

/// A truth model `ż = F(t, z, u, s)`, uncertainty included.
pub trait Plant<T: Real> {
    /// n, the number of states.
    fn state_dim(&self) -> usize;
    /// m, the number of inputs.
    fn input_dim(&self) -> usize;
    /// Writes `ż` into `dz` (length n). `&mut self` is for scratch only: the result must depend
    /// on the arguments alone.
    fn rhs(&mut self, t: T, z: &[T], input: PlantInput<'_, T>, dz: &mut [T]);
}

/// A lumped matched uncertainty `d(z, u, t)` of eq. (3), entering as `B* (u + d)`.
pub trait Disturbance<T: Real> {
    /// m, its length.
    fn dim(&self) -> usize;
    /// Writes `d(t, z, u, s)` into `d` (length m).
    fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]);
}

/// A sliding surface `s(z) ∈ R^m` of the regular-form family `s = Q z + φ(z1)`, where the
/// nonlinear part φ depends only on the first `unactuated_dim()` = n − m coordinates.
///
/// Consequently the Jacobian is `∂s/∂z = Q + [∂φ/∂z1  0]` and, because `B* = [0; B2]`,
/// `(∂s/∂z) B* = Q B*` — the fact eq. (26) relies on; constant for a constant `B*`, and
/// `Q2 B2(t, z)` (`= B2(t, z)` for `Q = [Υ I]`) for a state-dependent one.
pub trait SlidingSurface<T: Real> {
    /// n, the length of z.
    fn state_dim(&self) -> usize;
    /// m, the length of s.
    fn surface_dim(&self) -> usize;
    /// n − m: the number of leading coordinates (z1) the nonlinear part acts on.
    fn unactuated_dim(&self) -> usize {
        self.state_dim() - self.surface_dim()
    }
    /// `s(z)` into `s` (length m).
    fn value(&self, z: &[T], s: &mut [T]);
    /// `s(z)` and its rate along a given `ż`: `ṡ = (∂s/∂z) ż`, without forming the Jacobian.
    fn value_and_rate(&self, z: &[T], zdot: &[T], s: &mut [T], sdot: &mut [T]);
    /// The Jacobian `∂s/∂z` (column-major m×n) into `jac`.
    fn jacobian(&self, z: &[T], jac: &mut [T]);
    /// The constant linear part `Q` (column-major m×n) into `q`; it equals the Jacobian on the
    /// z2 columns everywhere.
    fn linear_part(&self, q: &mut [T]);
    /// Fixes the constants that depend on the run's initial state from `z0` (length n, finite
    /// entries: callers check, a surface leaves itself unchanged otherwise). For the paper's
    /// surface this is `‖z1(0)‖` of eq. (9); surfaces without such a constant ignore the call
    /// (the default). Called by [`Controller::start`] — the one place a run's initial state
    /// reaches the surface.
    fn reset_initial_state(&mut self, z0: &[T]) {
        let _ = z0;
    }
}

/// Names a component of a controller's state for recording (`sigma1`, `kappa_hat`, …).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateLabel {
    /// Base name, e.g. `"sigma"` or `"kappa_hat"`.
    pub name: &'static str,
    /// 1-based index for vector-valued components (`sigma1`), `None` for scalars.
    pub index: Option<usize>,
}

/// Output buffers of one controller evaluation.
#[derive(Debug)]
pub struct ControlOutput<'a, T> {
    /// Control input u (length m).
    pub u: &'a mut [T],
    /// Sliding variable s (length m); left as zeros by laws without one.
    pub s: &'a mut [T],
    /// Derivative of the controller state, ẇ (length `state_dim()`).
    pub dw: &'a mut [T],
}

/// Why a controller could not produce an admissible input at one evaluation (reported by
/// [`Controller::fault`]): with a state-dependent input matrix `B*(t, z)` the checks that a
/// constant `B*` passes once at construction are made at every evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ControllerFault {
    /// `QB*(t, z)` (= `B2(t, z)` for `Q = [Υ I]`, eq. 26) is singular, its 2-norm condition
    /// number `σ_max/σ_min` exceeds the controller's threshold, or `σ_min` is below the
    /// controller's floor, so `(QB*)⁻¹` of eq. (26) does not exist numerically or is too large.
    IllConditioned {
        /// `σ_max/σ_min` (`∞` when `σ_min = 0`).
        condition: f64,
        /// The admissible maximum of the condition number.
        threshold: f64,
        /// The admissible minimum of `σ_min` (0 when only the condition number is checked).
        sigma_floor: f64,
        /// Largest singular value of `QB*(t, z)`.
        sigma_max: f64,
        /// Smallest singular value of `QB*(t, z)`.
        sigma_min: f64,
    },
    /// A z1 row of `B*(t, z)` is not zero: the regular form of eq. (7) is lost, and with it
    /// `(∂s/∂z) B* = Q B*`.
    NotRegularForm {
        /// Row (0-based, `< n − m`).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The entry.
        value: f64,
        /// The admissible magnitude (relative tolerance × max|B*|).
        tolerance: f64,
    },
    /// The state lies outside the model's domain ([`NominalModel::domain_fault`]), e.g. too
    /// close to a coordinate singularity: `value` (what `what` names) is beyond `limit`.
    OutsideModelDomain {
        /// What is measured, e.g. `"|cos θ| (Euler-angle singularity at θ = ±90°)"`.
        what: &'static str,
        /// Its value at the state.
        value: f64,
        /// The admissible limit.
        limit: f64,
    },
    /// An entry of `B*(t, z)` is NaN or infinite.
    NonFiniteInputMatrix {
        /// Row (0-based).
        row: usize,
        /// Column (0-based).
        col: usize,
        /// The entry.
        value: f64,
    },
}

impl core::fmt::Display for ControllerFault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ControllerFault::IllConditioned {
                condition,
                threshold,
                sigma_floor,
                sigma_max,
                sigma_min,
            } => write!(
                f,
                "QB*(t, z) is singular or ill-conditioned: σ_min = {sigma_min:e}, \
                 σ_max = {sigma_max:e}, cond₂ = {condition:e} (admissible: cond₂ ≤ {threshold:e}, \
                 σ_min ≥ {sigma_floor:e})"
            ),
            ControllerFault::NotRegularForm {
                row,
                col,
                value,
                tolerance,
            } => write!(
                f,
                "B*(t, z) is not in regular form: B*[{row}][{col}] = {value:e} \
                 (|.| > {tolerance:e}) on a z1 row"
            ),
            ControllerFault::OutsideModelDomain { what, value, limit } => write!(
                f,
                "state outside the model's domain: {what} = {value:e} is beyond the limit {limit:e}"
            ),
            ControllerFault::NonFiniteInputMatrix { row, col, value } => {
                write!(f, "B*(t, z)[{row}][{col}] = {value} is not finite")
            }
        }
    }
}

/// A feedback law with memory held outside itself (see the crate docs).
///
/// Continuous mode: the simulator integrates `[z; w]` with `ẇ` from [`Controller::compute`].
/// Sampled-data mode: once per sample period `Ts` it calls `compute`, holds `u` and advances `w`
/// with [`Controller::advance_sampled`].
pub trait Controller<T: Real> {
    /// A short name for reports (`"paper-asta"`, `"sta"`, …).
    fn name(&self) -> &'static str;
    /// n, the plant state dimension it expects.
    fn state_dim(&self) -> usize;
    /// m, the number of inputs it produces (and the length of s).
    fn input_dim(&self) -> usize;
    /// The length of the controller's own state w (0 for memoryless laws).
    fn memory_dim(&self) -> usize;
    /// Initial controller state for a run starting at `(t0, z0)` into `w0`. A pure query: it
    /// changes nothing in the controller (so it may also be asked for a default memory at
    /// sampled points, as `smc_control::lyapunov` does). To *start a run* use
    /// [`Controller::start`], which also fixes what the law takes from the initial state.
    fn init_memory(&self, t0: T, z0: &[T], w0: &mut [T]);
    /// Starts a run at `(t0, z0)`: fixes every constant the law takes from the run's initial
    /// state — for the paper's surface `‖z1(0)‖` of eq. (9), through
    /// [`SlidingSurface::reset_initial_state`] — and writes the initial memory into `w0`
    /// ([`Controller::init_memory`]). `smc-sim` calls it at the start of every run, so a
    /// controller reused from another initial state behaves exactly as one built for it.
    /// `z0` must have length n and finite entries (the simulator checks). Default:
    /// [`Controller::init_memory`] only (laws with nothing taken from z0); wrappers forward it.
    fn start(&mut self, t0: T, z0: &[T], w0: &mut [T]) {
        self.init_memory(t0, z0, w0);
    }
    /// Evaluates the law at `(t, z, w)`: writes u, s and ẇ. Must not depend on anything but its
    /// arguments (RK stages are trial points).
    fn compute(&mut self, t: T, z: &[T], w: &[T], out: ControlOutput<'_, T>);
    /// Advances the memory over one sample period `ts` given the ẇ computed at the sample.
    /// Default: explicit Euler followed by [`Controller::project`]. Laws with an exact
    /// discretisation (a linear observer part) override it.
    fn advance_sampled(&self, ts: T, w: &mut [T], dw: &[T]) {
        for (wi, di) in w.iter_mut().zip(dw) {
            *wi += ts * *di;
        }
        self.project(w);
    }
    /// Keeps the memory in its admissible set after an accepted step (e.g. κ̂ ≤ κ̂_max).
    /// Default: nothing.
    fn project(&self, _w: &mut [T]) {}
    /// The label of memory component `i` (0-based).
    fn memory_label(&self, i: usize) -> StateLabel;
    /// The fault of the latest [`Controller::compute`], if that evaluation could not produce an
    /// admissible input (e.g. `QB*(t, z)` singular along the trajectory); `None` (default) when
    /// it was valid. A faulted evaluation **must** write a non-finite u (NaN), so that a caller
    /// that never asks cannot apply it unnoticed; `smc-sim` checks `fault()` after every grid
    /// and sample evaluation and, inside integrator stages, when u is non-finite, and stops
    /// with the time, the state and this reason.
    fn fault(&self) -> Option<ControllerFault> {
        None
    }
}

/// Boxed trait objects forward to their contents, so a scenario file can choose parts at run time
/// (`Box<dyn Plant<f64>>` is a `Plant<f64>`) while the simulator stays generic.
#[cfg(feature = "std")]
mod boxed {
    use super::*;
    extern crate std;
    use std::boxed::Box;

    impl<T: Real, P: NominalModel<T> + ?Sized> NominalModel<T> for Box<P> {
        fn state_dim(&self) -> usize {
            (**self).state_dim()
        }
        fn input_dim(&self) -> usize {
            (**self).input_dim()
        }
        fn drift(&self, t: T, z: &[T], out: &mut [T]) {
            (**self).drift(t, z, out)
        }
        fn input_matrix(&self, out: &mut [T]) {
            (**self).input_matrix(out)
        }
        fn input_matrix_at(&self, t: T, z: &[T], out: &mut [T]) {
            (**self).input_matrix_at(t, z, out)
        }
        fn constant_input(&self) -> bool {
            (**self).constant_input()
        }
        fn domain_fault(&self, t: T, z: &[T]) -> Option<ControllerFault> {
            (**self).domain_fault(t, z)
        }
    }

    /// A boxed model chosen at run time has runtime sizes: `N = M = Dyn`.
    impl<T: Real> ModelDims for Box<dyn NominalModel<T>> {
        type N = nalgebra::Dyn;
        type M = nalgebra::Dyn;
        fn dims(&self) -> (nalgebra::Dyn, nalgebra::Dyn) {
            (
                nalgebra::Dyn(self.state_dim()),
                nalgebra::Dyn(self.input_dim()),
            )
        }
    }

    /// As for `Box<dyn NominalModel<T>>`: `N = M = Dyn`.
    impl<T: Real> ModelDims for Box<dyn NominalModel<T> + Send> {
        type N = nalgebra::Dyn;
        type M = nalgebra::Dyn;
        fn dims(&self) -> (nalgebra::Dyn, nalgebra::Dyn) {
            (
                nalgebra::Dyn(self.state_dim()),
                nalgebra::Dyn(self.input_dim()),
            )
        }
    }

    /// As for `Box<dyn NominalModel<T>>`: `N = M = Dyn`.
    impl<T: Real> ModelDims for Box<dyn NominalModel<T> + Send + Sync> {
        type N = nalgebra::Dyn;
        type M = nalgebra::Dyn;
        fn dims(&self) -> (nalgebra::Dyn, nalgebra::Dyn) {
            (
                nalgebra::Dyn(self.state_dim()),
                nalgebra::Dyn(self.input_dim()),
            )
        }
    }

    impl<T: Real, P: Plant<T> + ?Sized> Plant<T> for Box<P> {
        fn state_dim(&self) -> usize {
            (**self).state_dim()
        }
        fn input_dim(&self) -> usize {
            (**self).input_dim()
        }
        fn rhs(&mut self, t: T, z: &[T], input: PlantInput<'_, T>, dz: &mut [T]) {
            (**self).rhs(t, z, input, dz)
        }
    }

    impl<T: Real, D: Disturbance<T> + ?Sized> Disturbance<T> for Box<D> {
        fn dim(&self) -> usize {
            (**self).dim()
        }
        fn eval(&self, t: T, z: &[T], input: PlantInput<'_, T>, d: &mut [T]) {
            (**self).eval(t, z, input, d)
        }
    }

    impl<T: Real, S: SlidingSurface<T> + ?Sized> SlidingSurface<T> for Box<S> {
        fn state_dim(&self) -> usize {
            (**self).state_dim()
        }
        fn surface_dim(&self) -> usize {
            (**self).surface_dim()
        }
        fn unactuated_dim(&self) -> usize {
            (**self).unactuated_dim()
        }
        fn value(&self, z: &[T], s: &mut [T]) {
            (**self).value(z, s)
        }
        fn value_and_rate(&self, z: &[T], zdot: &[T], s: &mut [T], sdot: &mut [T]) {
            (**self).value_and_rate(z, zdot, s, sdot)
        }
        fn jacobian(&self, z: &[T], jac: &mut [T]) {
            (**self).jacobian(z, jac)
        }
        fn linear_part(&self, q: &mut [T]) {
            (**self).linear_part(q)
        }
        fn reset_initial_state(&mut self, z0: &[T]) {
            (**self).reset_initial_state(z0)
        }
    }

    impl<T: Real, C: Controller<T> + ?Sized> Controller<T> for Box<C> {
        fn name(&self) -> &'static str {
            (**self).name()
        }
        fn state_dim(&self) -> usize {
            (**self).state_dim()
        }
        fn input_dim(&self) -> usize {
            (**self).input_dim()
        }
        fn memory_dim(&self) -> usize {
            (**self).memory_dim()
        }
        fn init_memory(&self, t0: T, z0: &[T], w0: &mut [T]) {
            (**self).init_memory(t0, z0, w0)
        }
        fn start(&mut self, t0: T, z0: &[T], w0: &mut [T]) {
            (**self).start(t0, z0, w0)
        }
        fn compute(&mut self, t: T, z: &[T], w: &[T], out: ControlOutput<'_, T>) {
            (**self).compute(t, z, w, out)
        }
        fn advance_sampled(&self, ts: T, w: &mut [T], dw: &[T]) {
            (**self).advance_sampled(ts, w, dw)
        }
        fn project(&self, w: &mut [T]) {
            (**self).project(w)
        }
        fn memory_label(&self, i: usize) -> StateLabel {
            (**self).memory_label(i)
        }
        fn fault(&self) -> Option<ControllerFault> {
            (**self).fault()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lit_roundtrip() {
        assert_eq!(<f32 as Real>::lit(0.5), 0.5f32);
        assert_eq!(<f64 as Real>::lit(0.1).to_f64(), 0.1);
    }
}
