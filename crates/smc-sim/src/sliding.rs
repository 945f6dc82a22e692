//! Event-located integration through the sliding mode (continuous mode, Dormand–Prince).
//!
//! The closed loop of a super-twisting-type law is one ODE on `y = [z; σ; κ̂ …]` whose right-hand
//! side is discontinuous at `s = 0` (`σ̇ = −k2 s/‖s‖`, eq. 27). An error-controlled integrator
//! cannot step through exact sliding: once `s` reaches 0, every step straddles the
//! discontinuity, the error estimate is of order `k2 h` and the step size collapses (the paper's
//! Lorenz loop exhausts Dormand–Prince's step budget at t ≈ 0.85 s). This module integrates the
//! Filippov solution instead (derivation: docs/theory.md, "Integration through the sliding
//! mode"):
//!
//! * **Free motion** (the full ODE) with Dormand–Prince and its dense output. For m = 1 every
//!   sign change of `s` inside an accepted step is located on the dense output (bisection to
//!   the resolution of t) and the step is cut there, so no later step straddles it
//!   ([`EventKind::Crossing`]).
//! * **Entering the sliding motion** ([`EventKind::EnterSliding`]): the distance to the
//!   second-order sliding set `{s = 0, ṡ = 0}` is measured by the homogeneous residual
//!   `ρ = (k2 |s|)^(1/2) + |Φ|`, where `Φ = ṡ` evaluated with the law at `s = 0` (the rate
//!   `s` would have on the surface) and `|·|` the gauge of the law's sign set. When `ρ` falls to
//!   `k2 τ_entry` (located on the dense output) and the sliding condition holds with margin,
//!   `z` is projected onto `s = 0` (along z2, exactly: `s` is affine in z2) and `σ` is set to its
//!   equivalent value `σ_eq(t, z)`, the root of `Φ(t, z, σ) = 0`.
//! * **Sliding motion**: a DAE integrated by Dormand–Prince on `z` alone: `σ = σ_eq(t, z)` is
//!   solved (Newton–chord) inside every right-hand side, the law is evaluated on the surface
//!   ([`smc_core::Controller::compute_on_surface`]: `σ̇` set-valued, replaced by its equivalent
//!   value; `κ̂̇ = ‖QB*‖ ‖s‖^(1/2)/(2δ) = 0`), the plant sees `s = 0`. After each accepted step
//!   `z` is projected back onto `s = 0` and `σ` set to `σ_eq`.
//! * **Leaving** ([`EventKind::LeaveSliding`]): the equivalent rate `σ̇_eq = d/dt σ_eq(t, z(t))`
//!   (central difference along the sliding vector field) must lie in the law's set `k2 U`;
//!   the first time its gauge reaches `k2` is located on the dense output and the free motion
//!   resumes there (from `s = 0`, `σ = σ_eq`). Also when `σ_eq` cannot be found (e.g. a
//!   saturated input no longer depends on σ), the free motion resumes at the step start.
//!
//! Every right-hand side of either motion and every residual evaluation is one plant and one
//! controller evaluation; all of them are counted in [`crate::Metrics::rhs_evals`].

use smc_core::{ControlOutput, Controller, FilippovStructure, Plant, PlantInput};
use smc_integrate::{DormandPrince, OdeSystem};

use crate::closed_loop::{first_non_finite, ClosedLoop};
use crate::error::{ConfigError, Fault};

/// Options of the event-located integration through the sliding mode.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default))]
pub struct FilippovOptions {
    /// `τ_entry > 0` (seconds): the sliding motion is entered when the homogeneous residual
    /// `ρ = (k2|s|)^(1/2) + |Φ|` falls to `k2 τ_entry`. The jump this makes is at most
    /// `ρ ≤ k2 τ_entry` in σ's rate-balance `Φ` and `|s| ≤ k2 τ_entry²` in s (docs/theory.md).
    /// Default `1e-3`: Dormand–Prince's step size collapses near the sliding set before a much
    /// smaller threshold is met (on the paper's Lorenz loop at ρ ≈ 3e-5 = k2 · 1.5e-4 s for
    /// every rtol in [1e-8, 1e-6]).
    pub entry_time: f64,
    /// `η ∈ [0, 1)`: enter only if the gauge of `σ̇_eq` is at most `(1 − η) k2` (leave when it
    /// exceeds `k2`): a hysteresis against entering where the motion would leave at once.
    /// Default `1e-2`.
    pub entry_margin: f64,
    /// Largest number of events recorded (guards a run with a Zeno-like accumulation of
    /// crossings that never reaches the entry threshold); beyond it the run stops with a
    /// fault. Default `1_000_000`.
    pub max_events: usize,
}

impl Default for FilippovOptions {
    fn default() -> Self {
        Self {
            entry_time: 1e-3,
            entry_margin: 1e-2,
            max_events: 1_000_000,
        }
    }
}

impl FilippovOptions {
    /// Checks the fields (errors name the field).
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |name, value, requirement| {
            Err(ConfigError::InvalidOption {
                name,
                value,
                requirement,
            })
        };
        if !(self.entry_time.is_finite() && self.entry_time > 0.0) {
            return bad("entry_time", self.entry_time, "must be finite and > 0");
        }
        if !(self.entry_margin >= 0.0 && self.entry_margin < 1.0) {
            return bad("entry_margin", self.entry_margin, "must lie in [0, 1)");
        }
        if self.max_events == 0 {
            return bad("max_events", 0.0, "must be at least 1");
        }
        Ok(())
    }
}

/// What happened at an event.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum EventKind {
    /// `s` changed sign (m = 1) in the free motion: located on the dense output, the step cut.
    Crossing,
    /// The sliding motion was entered (the entry threshold was met with the sliding condition).
    EnterSliding,
    /// The sliding motion was left: the sliding condition failed (or σ_eq was not found).
    LeaveSliding,
}

/// One located event.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SlidingEvent {
    /// Time (s).
    pub t: f64,
    /// What happened.
    pub kind: EventKind,
    /// The figure the event was decided on: the residual `ρ = (k2|s|)^(1/2) + |Φ|` at the
    /// located point for a crossing (there `ρ ≈ |Φ| = |ṡ|`, the crossing rate) and an entry; `gauge(σ̇_eq)/k2` for a departure (NaN when σ_eq
    /// was not found).
    #[cfg_attr(feature = "serde", serde(with = "crate::serde_num"))]
    pub value: f64,
}

/// Summary of the events of a run (in [`crate::Metrics::sliding`], `metrics.json` key
/// `sliding`).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SlidingSummary {
    /// First time `s = 0` was reached exactly: the first crossing or entry (None if never).
    pub reaching_time: Option<f64>,
    /// First entry into the sliding motion (None if never).
    pub sliding_onset: Option<f64>,
    /// Number of located crossings of `s = 0`.
    pub crossings: usize,
    /// Number of entries into the sliding motion.
    pub entries: usize,
    /// Number of departures from it.
    pub exits: usize,
    /// Total time spent on the sliding motion up to the end of the record (s).
    pub time_sliding: f64,
    /// `true` when the run ended on the sliding motion.
    pub sliding_at_end: bool,
    /// Every event, in time order.
    pub events: Vec<SlidingEvent>,
}

impl SlidingSummary {
    /// The summary of `events` for a record ending at `t_end`.
    pub fn new(events: &[SlidingEvent], t_end: f64) -> Self {
        let mut time_sliding = 0.0;
        let mut since: Option<f64> = None;
        let (mut crossings, mut entries, mut exits) = (0, 0, 0);
        for e in events {
            match e.kind {
                EventKind::Crossing => crossings += 1,
                EventKind::EnterSliding => {
                    entries += 1;
                    since = Some(e.t);
                }
                EventKind::LeaveSliding => {
                    exits += 1;
                    if let Some(t0) = since.take() {
                        time_sliding += e.t - t0;
                    }
                }
            }
        }
        let sliding_at_end = since.is_some();
        if let Some(t0) = since {
            time_sliding += (t_end - t0).max(0.0);
        }
        Self {
            reaching_time: events
                .iter()
                .find(|e| e.kind != EventKind::LeaveSliding)
                .map(|e| e.t),
            sliding_onset: events
                .iter()
                .find(|e| e.kind == EventKind::EnterSliding)
                .map(|e| e.t),
            crossings,
            entries,
            exits,
            time_sliding,
            sliding_at_end,
            events: events.to_vec(),
        }
    }
}

/// Newton iterations of the equivalent-σ solve before the chord Jacobian is refreshed.
const NEWTON_MAX: usize = 8;
/// Bisection steps of an event location on the dense output (θ to ~1e-15).
const BISECT_MAX: usize = 52;

/// Scratch and settings of the Filippov machinery (allocated once per run).
pub(crate) struct Filippov {
    n: usize,
    m: usize,
    q: usize,
    off: usize,
    k2: f64,
    fs: FilippovStructure,
    /// `Q2⁻¹` (m×m, row-major): `∂s/∂z2 = Q2` is constant (the nonlinear part acts on z1).
    q2_inv: Vec<f64>,
    /// Chord Jacobian `∂Φ/∂σ` and its inverse (row-major m×m).
    jac_inv: Vec<f64>,
    jac_valid: bool,
    u: Vec<f64>,
    s: Vec<f64>,
    zeros: Vec<f64>,
    dw: Vec<f64>,
    zdot: Vec<f64>,
    phi: Vec<f64>,
    phi2: Vec<f64>,
    w: Vec<f64>,
    sig: Vec<f64>,
    sig_a: Vec<f64>,
    sig_b: Vec<f64>,
    zz: Vec<f64>,
    mat: Vec<f64>,
    /// Plant evaluations made by this machinery (residuals, σ_eq solves, sliding rhs).
    pub(crate) plant_evals: u64,
    /// Controller evaluations without a plant evaluation (s on the dense output).
    pub(crate) controller_evals: u64,
    /// Set by a sliding rhs whose σ_eq solve failed.
    pub(crate) failed: bool,
    /// Tolerance of the σ_eq solve (absolute, on the Newton update).
    sig_tol: f64,
}

/// Solves `a x = b` in place for a small row-major m×m `a` (partial pivoting); `a` is
/// destroyed. Returns false if singular or non-finite.
fn solve_small(m: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    for k in 0..m {
        let mut p = k;
        for i in k + 1..m {
            if a[i * m + k].abs() > a[p * m + k].abs() {
                p = i;
            }
        }
        if !(a[p * m + k].abs() > 0.0) {
            return false;
        }
        if p != k {
            for j in 0..m {
                a.swap(k * m + j, p * m + j);
            }
            b.swap(k, p);
        }
        for i in k + 1..m {
            let f = a[i * m + k] / a[k * m + k];
            for j in k..m {
                a[i * m + j] -= f * a[k * m + j];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..m).rev() {
        let mut acc = b[k];
        for j in k + 1..m {
            acc -= a[k * m + j] * b[j];
        }
        b[k] = acc / a[k * m + k];
    }
    b.iter().all(|x| x.is_finite())
}

/// The inverse of a row-major m×m matrix into `inv` (`work`: m² scratch).
fn invert_small(m: usize, a: &[f64], work: &mut [f64], inv: &mut [f64]) -> bool {
    let mut col = vec![0.0; m];
    for j in 0..m {
        work.copy_from_slice(a);
        col.iter_mut().for_each(|x| *x = 0.0);
        col[j] = 1.0;
        if !solve_small(m, work, &mut col) {
            return false;
        }
        for i in 0..m {
            inv[i * m + j] = col[i];
        }
    }
    true
}

impl Filippov {
    /// The machinery for `cl`, or an error naming why the event-located mode cannot run.
    pub(crate) fn new<P: Plant<f64>, C: Controller<f64>>(
        cl: &mut ClosedLoop<P, C>,
    ) -> Result<Self, ConfigError> {
        let n = cl.state_dim();
        let m = cl.input_dim();
        let q = cl.memory_dim();
        let Some(fs) = cl.controller().filippov() else {
            return Err(ConfigError::InvalidOption {
                name: "sliding",
                value: f64::NAN,
                requirement: "needs a super-twisting-type law (paper-asta, unit-vector-sta, sta)",
            });
        };
        if fs.integral_offset + m > q || !(fs.rate_bound > 0.0) || m > n {
            return Err(ConfigError::InvalidOption {
                name: "sliding",
                value: fs.rate_bound,
                requirement:
                    "the law's Filippov structure must name m memory components and k2 > 0",
            });
        }
        // Q2 = ∂s/∂z2 column by column (exact: s is affine in z2)
        let mut z = vec![0.0; n];
        let mut e = vec![0.0; n];
        let mut sd = vec![0.0; m];
        let mut q2 = vec![0.0; m * m];
        for j in 0..m {
            e.iter_mut().for_each(|x| *x = 0.0);
            e[n - m + j] = 1.0;
            if !cl.controller_mut().surface_rate(&z, &e, &mut sd) {
                return Err(ConfigError::InvalidOption {
                    name: "sliding",
                    value: f64::NAN,
                    requirement: "needs a controller that reports its surface rate",
                });
            }
            for i in 0..m {
                q2[i * m + j] = sd[i];
            }
        }
        z.iter_mut().for_each(|x| *x = 0.0);
        let mut q2_inv = vec![0.0; m * m];
        let mut work = vec![0.0; m * m];
        if !invert_small(m, &q2, &mut work, &mut q2_inv) {
            return Err(ConfigError::InvalidOption {
                name: "sliding",
                value: f64::NAN,
                requirement: "the surface's z2 block Q2 must be invertible",
            });
        }
        Ok(Self {
            n,
            m,
            q,
            off: fs.integral_offset,
            k2: fs.rate_bound,
            fs,
            q2_inv,
            jac_inv: vec![0.0; m * m],
            jac_valid: false,
            u: vec![0.0; m],
            s: vec![0.0; m],
            zeros: vec![0.0; m],
            dw: vec![0.0; q],
            zdot: vec![0.0; n],
            phi: vec![0.0; m],
            phi2: vec![0.0; m],
            w: vec![0.0; q],
            sig: vec![0.0; m],
            sig_a: vec![0.0; m],
            sig_b: vec![0.0; m],
            zz: vec![0.0; n],
            mat: vec![0.0; 2 * m * m],
            plant_evals: 0,
            controller_evals: 0,
            failed: false,
            sig_tol: 1e-14,
        })
    }

    /// k2.
    pub(crate) fn k2(&self) -> f64 {
        self.k2
    }

    /// u and s (actual) of the latest on-surface evaluation.
    pub(crate) fn output(&self) -> (&[f64], &[f64]) {
        (&self.u, &self.s)
    }

    fn gauge(&self, v: &[f64]) -> f64 {
        self.fs.set.gauge(v)
    }

    /// On-surface evaluation at `(t, z, w)` (w in `self.w`): u, s (actual), ẇ, ż (plant with
    /// s = 0) and `Φ = (∂s/∂z) ż` into `self.phi`. One plant evaluation.
    fn eval_surface<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        z: &[f64],
    ) {
        cl.controller_mut().compute_on_surface(
            t,
            z,
            &self.w,
            ControlOutput {
                u: &mut self.u,
                s: &mut self.s,
                dw: &mut self.dw,
            },
        );
        cl.plant_mut().rhs(
            t,
            z,
            PlantInput {
                u: &self.u,
                s: &self.zeros,
            },
            &mut self.zdot,
        );
        cl.controller_mut()
            .surface_rate(z, &self.zdot, &mut self.phi);
        self.plant_evals += 1;
    }

    /// `Φ(t, z, w)` and the residual `ρ = (k2 |s|)^(1/2) + |Φ|` at a state `y = [z; w]`.
    pub(crate) fn residual<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        y: &[f64],
    ) -> f64 {
        let (z, w) = y.split_at(self.n);
        self.w.copy_from_slice(w);
        self.eval_surface(cl, t, z);
        (self.k2 * self.gauge(&self.s)).sqrt() + self.gauge(&self.phi)
    }

    /// Refreshes the chord Jacobian `∂Φ/∂σ` at `(t, z, self.w)` by forward differences
    /// (`self.phi` must hold Φ there; it is restored).
    fn refresh_jacobian<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        z: &[f64],
    ) -> bool {
        let m = self.m;
        self.phi2.copy_from_slice(&self.phi);
        let mut jac = vec![0.0; m * m];
        for j in 0..m {
            let k = self.off + j;
            let orig = self.w[k];
            let d = 1e-4 * (1.0 + orig.abs());
            self.w[k] = orig + d;
            self.eval_surface(cl, t, z);
            for i in 0..m {
                jac[i * m + j] = (self.phi[i] - self.phi2[i]) / d;
            }
            self.w[k] = orig;
        }
        self.phi.copy_from_slice(&self.phi2);
        let (work, _) = self.mat.split_at_mut(m * m);
        self.jac_valid = invert_small(m, &jac, work, &mut self.jac_inv);
        self.jac_valid
    }

    /// Solves `Φ(t, z, σ) = 0` for σ, starting from σ in `w`; on success `self.w` holds `w` with
    /// σ replaced by σ_eq, and `self.u`, `self.dw`, `self.zdot` are those of the last iterate
    /// (equal to σ_eq's to the solve's tolerance). Newton–chord with a frozen Jacobian, refreshed
    /// once when it stalls.
    pub(crate) fn solve_sigma<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        z: &[f64],
        w: &[f64],
    ) -> bool {
        let m = self.m;
        self.w.copy_from_slice(w);
        for attempt in 0..2 {
            if attempt == 1 || !self.jac_valid {
                self.eval_surface(cl, t, z);
                if !self.refresh_jacobian(cl, t, z) {
                    return false;
                }
            }
            for _ in 0..NEWTON_MAX {
                self.eval_surface(cl, t, z);
                if first_non_finite(&self.phi).is_some() || first_non_finite(&self.u).is_some() {
                    return false;
                }
                let mut step_norm = 0.0f64;
                let mut sig_norm = 0.0f64;
                for i in 0..m {
                    let mut acc = 0.0;
                    for j in 0..m {
                        acc += self.jac_inv[i * m + j] * self.phi[j];
                    }
                    self.sig[i] = acc;
                    step_norm = step_norm.max(acc.abs());
                    sig_norm = sig_norm.max(self.w[self.off + i].abs());
                }
                for i in 0..m {
                    self.w[self.off + i] -= self.sig[i];
                }
                if step_norm <= self.sig_tol + 1e-13 * sig_norm {
                    return true;
                }
            }
        }
        false
    }

    /// Projects `z` onto `s(z) = 0` along z2: `z2 −= Q2⁻¹ s(z)` (exact in one step: s is affine
    /// in z2). Uses one controller evaluation.
    pub(crate) fn project_z<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        y: &mut [f64],
    ) {
        let (n, m) = (self.n, self.m);
        let (z, w) = y.split_at_mut(n);
        self.w.copy_from_slice(w);
        cl.controller_mut().compute_on_surface(
            t,
            z,
            &self.w,
            ControlOutput {
                u: &mut self.u,
                s: &mut self.s,
                dw: &mut self.dw,
            },
        );
        self.controller_evals += 1;
        for i in 0..m {
            let mut acc = 0.0;
            for j in 0..m {
                acc += self.q2_inv[i * m + j] * self.s[j];
            }
            z[n - m + i] -= acc;
        }
    }

    /// Sets σ of `y` to σ_eq at `(t, z)`; false if not found.
    pub(crate) fn set_sigma_eq<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        y: &mut [f64],
    ) -> bool {
        let n = self.n;
        let (z, w) = y.split_at_mut(n);
        if !self.solve_sigma(cl, t, z, w) {
            return false;
        }
        w.copy_from_slice(&self.w);
        true
    }

    /// `gauge(σ̇_eq)/k2` at `(t, y)` (σ of y a warm start): central difference of σ_eq along
    /// the sliding vector field. `None` if σ_eq is not found.
    pub(crate) fn condition<P: Plant<f64>, C: Controller<f64>>(
        &mut self,
        cl: &mut ClosedLoop<P, C>,
        t: f64,
        y: &[f64],
    ) -> Option<f64> {
        let (n, m, off) = (self.n, self.m, self.off);
        let (z, w) = y.split_at(n);
        if !self.solve_sigma(cl, t, z, w) {
            return None;
        }
        let zdot = self.zdot.clone();
        let w0 = self.w.clone();
        let d = 1e-5;
        for (sign, out) in [(1.0, 0usize), (-1.0, 1usize)] {
            for i in 0..n {
                self.zz[i] = z[i] + sign * d * zdot[i];
            }
            let zz = self.zz.clone();
            if !self.solve_sigma(cl, t + sign * d, &zz, &w0) {
                return None;
            }
            let dst = if out == 0 {
                &mut self.sig_a
            } else {
                &mut self.sig_b
            };
            dst.copy_from_slice(&self.w[off..off + m]);
        }
        for i in 0..m {
            self.sig[i] = (self.sig_a[i] - self.sig_b[i]) / (2.0 * d);
        }
        Some(self.gauge(&self.sig) / self.k2)
    }
}

/// The sliding motion as an ODE on `y = [z; w]` (σ in w only a warm start, its rate 0).
pub(crate) struct SlidingSystem<'a, P, C> {
    pub(crate) cl: &'a mut ClosedLoop<P, C>,
    pub(crate) f: &'a mut Filippov,
}

impl<P: Plant<f64>, C: Controller<f64>> OdeSystem for SlidingSystem<'_, P, C> {
    fn dim(&self) -> usize {
        self.f.n + self.f.q
    }
    fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        let f = &mut *self.f;
        let n = f.n;
        let (z, w) = y.split_at(n);
        if !f.solve_sigma(self.cl, t, z, w) {
            f.failed = true;
            // the driver discards the step; NaN makes the stepper reject it meanwhile
            dy.iter_mut().for_each(|x| *x = f64::NAN);
            return;
        }
        dy[..n].copy_from_slice(&f.zdot);
        dy[n..].copy_from_slice(&f.dw);
        for i in 0..f.m {
            dy[n + f.off + i] = 0.0;
        }
    }
}

/// Bisection on `[0, 1]` for the first sign change of `g` (`g(0) ≤ 0 < g(1)` assumed): returns
/// `(θ_lo, θ_hi)` with `g(θ_lo) ≤ 0 < g(θ_hi)`, `θ_hi − θ_lo` at the resolution of the step.
pub(crate) fn bisect(mut g: impl FnMut(f64) -> f64, h: f64, t0: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..BISECT_MAX {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || (hi - lo) * h <= 4.0 * f64::EPSILON * t0.abs().max(h) {
            break;
        }
        if g(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (lo, hi)
}

/// The dense output of `dp` at θ into `out` (the stepper's last accepted step).
pub(crate) fn dense(dp: &DormandPrince, theta: f64, out: &mut [f64]) {
    let ok = dp.dense(theta, out);
    debug_assert!(ok);
}

/// A fault for a run that recorded too many events.
pub(crate) fn too_many_events(t: f64, n: usize) -> Fault {
    Fault::StepBudgetExhausted {
        t,
        steps: n as u64,
        budget: "events",
    }
}
