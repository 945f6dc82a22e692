//! The closed loop as one ODE (continuous mode) and the plant under a zero-order hold
//! (sampled-data mode).

use smc_core::{ControlOutput, Controller, Plant, PlantInput};
use smc_integrate::OdeSystem;

use crate::error::{ConfigError, Fault};

/// A non-finite control value seen inside a right-hand side evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlFaultMark {
    /// Time of the (trial) evaluation.
    pub t: f64,
    /// Index of the offending input component (0-based).
    pub index: usize,
    /// The value (NaN or ±∞).
    pub value: f64,
}

/// Plant and controller composed into one ODE on `y = [z (n); w (q)]`, where `z` is the plant
/// state and `w` the controller memory (σ, κ̂, …).
///
/// **Continuous mode.** [`OdeSystem::rhs`] evaluates the controller at every call (every RK
/// stage), feeds `u` and the controller's sliding variable `s` to the plant
/// (`PlantInput { u, s }`) and returns `ẏ = [F(t, z, u, s); ẇ]`. It never mutates `w`: stages are
/// trial points. The simulator calls [`Controller::project`] on the accepted memory after each
/// step. All buffers are allocated in [`ClosedLoop::new`]; a right-hand side allocates nothing.
///
/// **Sampled-data mode** uses the same object through [`ClosedLoop::held_plant`]: the plant alone,
/// driven by the `u` and `s` held since the last sample instant.
#[derive(Debug, Clone)]
pub struct ClosedLoop<P, C> {
    plant: P,
    controller: C,
    n: usize,
    m: usize,
    q: usize,
    /// u of the latest evaluation (rhs stage, grid evaluation).
    u: Vec<f64>,
    /// s of the latest evaluation.
    s: Vec<f64>,
    /// ẇ scratch for evaluations whose ẇ is not needed (recording).
    dw: Vec<f64>,
    /// Held values of the sampled-data mode.
    u_held: Vec<f64>,
    s_held: Vec<f64>,
    dw_held: Vec<f64>,
    /// First non-finite control value seen in a right-hand side since the last reset.
    control_fault: Option<ControlFaultMark>,
    /// First controller fault ([`Controller::fault`]) since the last reset, with its time; the
    /// state and memory of that evaluation are in `fault_z`, `fault_w` (preallocated).
    controller_fault: Option<(f64, smc_core::ControllerFault)>,
    fault_z: Vec<f64>,
    fault_w: Vec<f64>,
}

impl<P: Plant<f64>, C: Controller<f64>> ClosedLoop<P, C> {
    /// Composes `plant` and `controller`, checking that they agree on n (state) and m (inputs).
    pub fn new(plant: P, controller: C) -> Result<Self, ConfigError> {
        let n = plant.state_dim();
        let m = plant.input_dim();
        if controller.state_dim() != n {
            return Err(ConfigError::DimensionMismatch {
                what: "controller state_dim vs plant state_dim",
                expected: n,
                got: controller.state_dim(),
            });
        }
        if controller.input_dim() != m {
            return Err(ConfigError::DimensionMismatch {
                what: "controller input_dim vs plant input_dim",
                expected: m,
                got: controller.input_dim(),
            });
        }
        if n == 0 {
            return Err(ConfigError::DimensionMismatch {
                what: "plant state_dim (must be at least 1)",
                expected: 1,
                got: 0,
            });
        }
        let q = controller.memory_dim();
        Ok(Self {
            plant,
            controller,
            n,
            m,
            q,
            u: vec![0.0; m],
            s: vec![0.0; m],
            dw: vec![0.0; q],
            u_held: vec![0.0; m],
            s_held: vec![0.0; m],
            dw_held: vec![0.0; q],
            control_fault: None,
            controller_fault: None,
            fault_z: vec![0.0; n],
            fault_w: vec![0.0; q],
        })
    }

    /// n, the plant state dimension.
    pub fn state_dim(&self) -> usize {
        self.n
    }
    /// m, the number of inputs (and the length of s).
    pub fn input_dim(&self) -> usize {
        self.m
    }
    /// q, the controller memory dimension.
    pub fn memory_dim(&self) -> usize {
        self.q
    }
    /// n + q, the dimension of the continuous-mode ODE state `y = [z; w]`.
    pub fn ode_dim(&self) -> usize {
        self.n + self.q
    }
    /// The plant.
    pub fn plant(&self) -> &P {
        &self.plant
    }
    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }
    /// The plant, mutably (to change parameters between runs).
    pub fn plant_mut(&mut self) -> &mut P {
        &mut self.plant
    }
    /// The controller, mutably (to change parameters between runs).
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }
    /// Gives back plant and controller.
    pub fn into_parts(self) -> (P, C) {
        (self.plant, self.controller)
    }

    /// Starts a run: writes `y0 = [z0; w0]` with `w0` from [`Controller::start`] (which also
    /// fixes what the controller takes from z0, e.g. the surface's `‖z1(0)‖` of eq. 9, so a
    /// reused controller runs as a fresh one). Checks lengths and finiteness of `z0` (before
    /// the controller sees it) and `w0`.
    pub fn initial_state(
        &mut self,
        t0: f64,
        z0: &[f64],
        y0: &mut [f64],
    ) -> Result<(), ConfigError> {
        if z0.len() != self.n {
            return Err(ConfigError::DimensionMismatch {
                what: "initial state z0",
                expected: self.n,
                got: z0.len(),
            });
        }
        if y0.len() != self.n + self.q {
            return Err(ConfigError::DimensionMismatch {
                what: "ODE state buffer y0",
                expected: self.n + self.q,
                got: y0.len(),
            });
        }
        if let Some(i) = z0.iter().position(|x| !x.is_finite()) {
            return Err(ConfigError::NonFiniteInitial {
                what: "z0",
                index: i,
                value: z0[i],
            });
        }
        let (z, w) = y0.split_at_mut(self.n);
        z.copy_from_slice(z0);
        self.controller.start(t0, z0, w);
        if let Some(i) = w.iter().position(|x| !x.is_finite()) {
            return Err(ConfigError::NonFiniteInitial {
                what: "controller memory w0 (init_memory)",
                index: i,
                value: w[i],
            });
        }
        Ok(())
    }

    /// Evaluates the controller at `(t, y = [z; w])` and returns `(u, s)` (its ẇ is discarded).
    /// Used to record u and s on the output grid in continuous mode.
    pub fn evaluate(&mut self, t: f64, y: &[f64]) -> (&[f64], &[f64]) {
        let (z, w) = y.split_at(self.n);
        self.controller.compute(
            t,
            z,
            w,
            ControlOutput {
                u: &mut self.u,
                s: &mut self.s,
                dw: &mut self.dw,
            },
        );
        self.note_controller_fault(t, z, w);
        (&self.u, &self.s)
    }

    /// u and s of the latest [`ClosedLoop::evaluate`].
    pub fn output(&self) -> (&[f64], &[f64]) {
        (&self.u, &self.s)
    }

    /// Records the controller's fault of the evaluation just made at `(t, z, w)`, unless one is
    /// already recorded. Out of line and cold: inside right-hand sides it is reached only after
    /// a non-finite u, and the stage code stays as small as without it.
    #[cold]
    #[inline(never)]
    fn note_controller_fault(&mut self, t: f64, z: &[f64], w: &[f64]) {
        if self.controller_fault.is_none() {
            if let Some(reason) = self.controller.fault() {
                self.controller_fault = Some((t, reason));
                self.fault_z.copy_from_slice(z);
                self.fault_w.copy_from_slice(w);
            }
        }
    }

    /// The first controller fault ([`Controller::fault`]) seen by an evaluation (right-hand
    /// side, grid point or sample) since the last [`ClosedLoop::clear_control_fault`], as a
    /// [`Fault::Controller`] naming the time, state and memory of that evaluation.
    pub fn controller_fault(&self) -> Option<Fault> {
        self.controller_fault.map(|(t, reason)| Fault::Controller {
            t,
            z: self.fault_z.clone(),
            w: self.fault_w.clone(),
            reason,
        })
    }

    /// Applies [`Controller::project`] to the memory part of `y`.
    pub fn project(&self, y: &mut [f64]) {
        self.controller.project(&mut y[self.n..]);
    }

    /// The first non-finite control value seen by a right-hand side since the last
    /// [`ClosedLoop::clear_control_fault`].
    pub fn control_fault(&self) -> Option<ControlFaultMark> {
        self.control_fault
    }

    /// Forgets a recorded non-finite control value and controller fault (done before each
    /// step).
    pub fn clear_control_fault(&mut self) {
        self.control_fault = None;
        self.controller_fault = None;
    }

    /// Sampled-data mode, at a sample instant: evaluates the controller once at `(t, z, w)` and
    /// stores `u`, `s` and `ẇ` in the hold. Returns the first non-finite `u` component, if any.
    pub fn sample(&mut self, t: f64, z: &[f64], w: &[f64]) -> Option<(usize, f64)> {
        self.controller.compute(
            t,
            z,
            w,
            ControlOutput {
                u: &mut self.u_held,
                s: &mut self.s_held,
                dw: &mut self.dw_held,
            },
        );
        self.note_controller_fault(t, z, w);
        first_non_finite(&self.u_held)
    }

    /// Sampled-data mode: advances the memory over one sample period of length `ts` with the ẇ
    /// held from the last sample ([`Controller::advance_sampled`], which also projects).
    pub fn advance_memory(&self, ts: f64, w: &mut [f64]) {
        self.controller.advance_sampled(ts, w, &self.dw_held);
    }

    /// The held `(u, s, ẇ)` of the sampled-data mode.
    pub fn held(&self) -> (&[f64], &[f64], &[f64]) {
        (&self.u_held, &self.s_held, &self.dw_held)
    }

    /// The plant alone under the zero-order hold: `ż = F(t, z, u_held, s_held)`, an
    /// [`OdeSystem`] of dimension n. Between two samples the plant sees the *held* `s` (the
    /// sliding variable computed at the last sample instant), exactly as a real sampled
    /// controller would transmit it; it is not recomputed from the moving state.
    pub fn held_plant(&mut self) -> HeldPlant<'_, P> {
        HeldPlant {
            plant: &mut self.plant,
            u: &self.u_held,
            s: &self.s_held,
        }
    }
}

/// The plant driven by held inputs (sampled-data mode): see [`ClosedLoop::held_plant`].
#[derive(Debug)]
pub struct HeldPlant<'a, P> {
    plant: &'a mut P,
    u: &'a [f64],
    s: &'a [f64],
}

impl<P: Plant<f64>> OdeSystem for HeldPlant<'_, P> {
    fn dim(&self) -> usize {
        self.plant.state_dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.plant.rhs(
            t,
            y,
            PlantInput {
                u: self.u,
                s: self.s,
            },
            dy,
        );
    }
}

impl<P: Plant<f64>, C: Controller<f64>> OdeSystem for ClosedLoop<P, C> {
    fn dim(&self) -> usize {
        self.n + self.q
    }

    /// The controller, then the plant at the controller's `(u, s)`. Always inlined into the
    /// stepper (once per stage, instantiated in the caller's crate), so that the stage, the
    /// plant and the loop's bookkeeping are one body; the controller's own evaluation stays a
    /// call (see `SlidingModeController`'s `compute_into`).
    #[inline(always)]
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let (z, w) = y.split_at(self.n);
        let (dz, dw) = dy.split_at_mut(self.n);
        self.controller.compute(
            t,
            z,
            w,
            ControlOutput {
                u: &mut self.u,
                s: &mut self.s,
                dw,
            },
        );
        // a faulted evaluation writes a non-finite u (the contract of `Controller::fault`), so
        // the fault is looked up only then: nothing is added to the per-stage hot path
        if self.control_fault.is_none() {
            if let Some((index, value)) = first_non_finite(&self.u) {
                self.control_fault = Some(ControlFaultMark { t, index, value });
                self.note_controller_fault(t, z, w);
            }
        }
        self.plant.rhs(
            t,
            z,
            PlantInput {
                u: &self.u,
                s: &self.s,
            },
            dz,
        );
    }
}

/// Index and value of the first non-finite entry.
///
/// `#[inline]`: called once per right-hand side from [`ClosedLoop`]'s `rhs`, which is
/// instantiated in the caller's crate; without it that is a cross-crate call per RK stage.
#[inline]
pub(crate) fn first_non_finite(v: &[f64]) -> Option<(usize, f64)> {
    v.iter().position(|x| !x.is_finite()).map(|i| (i, v[i]))
}
