//! Wrappers that add a sweep's random effects to built parts without touching them:
//! measurement noise on the controller's input. (The time-scaled disturbance is composed into
//! the plant by the builder: `smc_plant::TimeScaled` through `build::PlantOptions`.)

use smc_core::{ControlOutput, Controller, StateLabel};

use super::draw::splitmix64;

/// A standard normal number that is a pure function of `(seed, slot, component)`
/// (Box–Muller on two SplitMix64 uniforms).
pub fn hashed_normal(seed: u64, slot: u64, component: u64) -> f64 {
    let a = splitmix64(seed ^ splitmix64(slot ^ splitmix64(component)));
    let b = splitmix64(a);
    // Uniforms in (0, 1]: 53 random bits, shifted away from 0 so ln is finite.
    let u1 = ((a >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
    let u2 = (b >> 11) as f64 / (1u64 << 53) as f64;
    (-2.0 * u1.ln()).sqrt() * (core::f64::consts::TAU * u2).cos()
}

/// A controller that sees `z + ν` with ν white Gaussian noise of standard deviation `std`,
/// held constant over slots of length `slot` seconds (the sample period in sampled mode, the
/// integrator step in continuous mode). The noise is a pure function of `(seed, ⌊t/slot⌋, i)`,
/// so RK trial stages at the same time see the same noise and runs are reproducible.
pub struct NoisyController<C> {
    /// The wrapped controller.
    pub inner: C,
    /// Standard deviation of ν.
    pub std: f64,
    /// Seed of the noise sequence.
    pub seed: u64,
    /// Slot length (s).
    pub slot: f64,
    buf: Vec<f64>,
}

impl<C: Controller<f64>> NoisyController<C> {
    /// Wraps `inner`.
    pub fn new(inner: C, std: f64, seed: u64, slot: f64) -> Self {
        let n = inner.state_dim();
        Self {
            inner,
            std,
            seed,
            slot,
            buf: vec![0.0; n],
        }
    }
}

impl<C: Controller<f64>> Controller<f64> for NoisyController<C> {
    fn name(&self) -> &'static str {
        self.inner.name()
    }
    fn state_dim(&self) -> usize {
        self.inner.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }
    fn memory_dim(&self) -> usize {
        self.inner.memory_dim()
    }
    fn init_memory(&self, t0: f64, z0: &[f64], w0: &mut [f64]) {
        self.inner.init_memory(t0, z0, w0);
    }
    /// Forwards the true z0 (the noise acts on measurements during the run, not on the
    /// initial state the surface is fixed from).
    fn start(&mut self, t0: f64, z0: &[f64], w0: &mut [f64]) {
        self.inner.start(t0, z0, w0);
    }
    fn compute(&mut self, t: f64, z: &[f64], w: &[f64], out: ControlOutput<'_, f64>) {
        // A relative slack puts sample instants k·Ts (computed with rounding) into slot k.
        let k = (t / self.slot + 1e-6).floor().max(0.0) as u64;
        self.buf.clear();
        for (i, &zi) in z.iter().enumerate() {
            self.buf
                .push(zi + self.std * hashed_normal(self.seed, k, i as u64));
        }
        self.inner.compute(t, &self.buf, w, out);
    }
    fn advance_sampled(&self, ts: f64, w: &mut [f64], dw: &[f64]) {
        self.inner.advance_sampled(ts, w, dw);
    }
    fn project(&self, w: &mut [f64]) {
        self.inner.project(w);
    }
    fn memory_label(&self, i: usize) -> StateLabel {
        self.inner.memory_label(i)
    }
    fn fault(&self) -> Option<smc_core::ControllerFault> {
        self.inner.fault()
    }
}
