//! Trajectories in SIMD lanes: the paper's closed loop for many trajectories at once.
//!
//! [`run`] advances K trajectories of one design — the nonlinear surface of eq. (9), the
//! adaptive super-twisting law of eq. (26)–(28) with the equivalent control, the paper's Lorenz
//! (eq. 41–42) or Duffing–Holmes (eq. 39–40) truth plant with its uncertainty, classical RK4 —
//! in lane groups: structure of arrays, W trajectories per group, every arithmetic operation one
//! vector instruction over the group. W is picked at run time from the host's vector unit
//! (`pulp`'s safe dispatch: AVX2 → groups of 8 f64 (two 256-bit registers per value), SSE2 or
//! NEON → 4; see [`lane_width`]), so the binary runs on any x86-64 and on aarch64 without
//! `target-cpu=native`. Groups run in blocks of 128 trajectories with one time line: each RK4
//! stage is evaluated for every group of the block before the next stage starts, and the
//! plant's terms in t alone (`sin 2t`, `cos ωt`) once per time for the groups that agree on
//! them; per lane the operations are those of a group stepped alone.
//!
//! # The same numbers as the scalar path
//! Each lane performs the scalar path's operations in the scalar path's order
//! (`SlidingModeController` over `NonlinearSurface` and `PaperAsta`, `UncertainPlant`,
//! `smc_integrate::Rk4`, `smc_sim::Simulation`'s continuous loop and
//! `smc_sim::Metrics::from_record`): `+ − × ÷ √` are correctly rounded, so a vector lane
//! yields the scalar bits; `sin`, `cos` and `powf` (the Lorenz `cos z1`, the Duffing `sin z1` and
//! `‖z1‖^0.85`) have no vector instruction and are called per lane — the same libm routine,
//! the same bits; the branches of the scalar code (fast and max-scaled norms, `s = 0`, the
//! regularised Jacobian factor) are per-lane selects of the value the branch computes, with
//! the rare branches (a norm outside the range of the plain sum of squares) evaluated per lane
//! by the library's own scalar function. No operation is fused (Rust never contracts `a·b + c`
//! into an FMA), so the metrics of every lane are bit-identical to a scalar run of the same
//! trajectory (tested against `smc-scenario`'s sweep rows). That is the default,
//! [`LaneMath::Libm`]; the opt-in [`LaneMath::Polynomial`] and [`LaneMath::Fast`] (a vectorised
//! sin/cos, and with Fast fused multiply–adds and no products by A*'s structural zeros) trade
//! the scalar bits for speed, each with bits of its own that are the same on every host and
//! width (tested: their metrics move no more than a one-ulp change of z(0) moves them, ×10).
//!
//! # Failing lanes
//! A lane whose RK4 stage `k1` or new state is non-finite, whose control at an output sample is
//! non-finite, or whose ‖z‖ exceeds the divergence bound is masked: its state is reset to its
//! (finite) initial value so that nothing non-finite runs through the group, its metrics stop
//! at that point, and its [`LaneStatus::Failed`] names the time and the cause. The other lanes
//! of the group are untouched (lane-wise operations cannot mix lanes).
//!
//! # Scope
//! n − m = 1 (one unactuated coordinate), `B* = [0; I]`, continuous-time control (no
//! sample-and-hold), no actuator saturation, RK4. What is outside is refused by [`run`]
//! ([`BatchError`]); `smc_scenario::sweep::lanes` decides which scenarios qualify.

mod engine;
mod kernel;
mod lane;
mod metrics;

pub use engine::{hardware_fma, lane_width, run, run_with, run_with_width};

use smc_control::{AdaptationSafeguards, PaperAstaGains};
use smc_plant::systems::{duffing, lorenz};
use smc_sim::Metrics;
use smc_surface::JacobianForm;

/// How the lanes evaluate `sin` and `cos` of per-lane arguments (the Lorenz uncertainty's
/// `cos z1`, the Duffing uncertainty's `sin z1`, and time-dependent terms whose argument differs
/// between lanes). A term whose argument is the same in every lane is one libm call per group
/// either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LaneMath {
    /// One libm call per lane: the scalar path's bits (the default).
    #[default]
    Libm,
    /// A branch-free polynomial evaluated in the vector registers (Cody–Waite reduction and
    /// fdlibm's minimax kernels; ≤ 1 ulp from libm on random arguments, a few ulp next to
    /// multiples of π/2, libm itself for |x| > 1e5): faster, but not the scalar path's bits,
    /// so trajectories agree with the scalar path only to the closed loop's sensitivity to
    /// ulp-level perturbations (docs/performance.md, "Trajectories in lanes").
    Polynomial,
    /// The fastest: every product that a sum adds, `c + a·b`, fused into one correctly
    /// rounded multiply–add (the RK4 combinations, the drift, the surface, the law, the
    /// uncertainty; the metrics' norms stay unfused); the products by the structural zeros
    /// and ones of A* and of the surface's identity block left out (they change at most the
    /// sign of a zero); `sin`/`cos` by one polynomial on [−π/2, π/2] after a reduction by π
    /// (within 2 ulp of libm, see `L::sin_cos_poly_with`). `fma` is correctly rounded, so the
    /// bits are the same on every host and at widths 4 and 8 (the only ones it runs at), but
    /// they are neither the scalar path's nor [`LaneMath::Polynomial`]'s. Needs a host with a
    /// hardware multiply–add (x86-64 with AVX2 and FMA, every aarch64; [`crate::hardware_fma`]);
    /// elsewhere [`crate::run_with`] refuses it ([`BatchError::Unsupported`]) rather than
    /// emulate each one in software.
    Fast,
}

/// The plant's scalar parameters (nominal or truth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlantParams {
    /// Lorenz `(a, b, c)`, eq. (41).
    Lorenz([f64; 3]),
    /// Duffing–Holmes `(c1, c2, l, ω)`, eq. (39).
    Duffing([f64; 4]),
}

impl PlantParams {
    /// From `smc_plant`'s Lorenz parameters.
    pub fn lorenz(p: &lorenz::LorenzParams) -> Self {
        Self::Lorenz([p.a, p.b, p.c])
    }
    /// From `smc_plant`'s Duffing parameters.
    pub fn duffing(p: &duffing::DuffingParams) -> Self {
        Self::Duffing([p.c1, p.c2, p.l, p.omega])
    }
    /// (n, m).
    pub fn dims(&self) -> (usize, usize) {
        match self {
            Self::Lorenz(_) => (3, 2),
            Self::Duffing(_) => (2, 1),
        }
    }
}

/// The truth plant's lumped uncertainty d (eq. 3), as `smc_plant` defines it for the system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Uncertainty {
    /// d = 0.
    None,
    /// The Lorenz uncertainty `scale ‖s‖^p φ(t, z) + G u`.
    Lorenz(lorenz::LorenzUncertaintyParams),
    /// The Duffing uncertainty `A cos(νt) + k_s sin z1 + k_p z1 z2 + g u`.
    Duffing(duffing::DuffingUncertaintyParams),
}

/// The nonlinear surface of eq. (9) with n − m = 1: Υ, Λ, Γ are m-vectors.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Υ (m).
    pub upsilon: Vec<f64>,
    /// Λ (m).
    pub lambda: Vec<f64>,
    /// Γ (m).
    pub gamma: Vec<f64>,
    /// α ∈ (0, 1).
    pub alpha: f64,
    /// Regularisation radius ε of the Jacobian factor (`smc_surface::DEFAULT_EPSILON`).
    pub epsilon: f64,
    /// Exact or paper Jacobian form.
    pub jacobian: JacobianForm,
}

/// The reaching law of eq. (26)–(28) and the equivalent control's `(QB*)⁻¹`.
#[derive(Clone, Debug, PartialEq)]
pub struct LawParams {
    /// k1, k2, k3, δ, κ̂(0).
    pub gains: PaperAstaGains,
    /// Dead zone, leakage, bound of the adaptation.
    pub safeguards: AdaptationSafeguards,
    /// ‖QB*‖₂ as the scalar controller computed it (`SlidingModeController::qb_norm`).
    pub qb_norm: f64,
    /// `(QB*)⁻¹` row-major (m × m), `None` when it is exactly the identity (the controller's
    /// `u = −(ṡ_drift + r)` shortcut).
    pub qb_inverse: Option<Vec<f64>>,
}

/// What every lane shares: the nominal model the controller is designed on, surface and law.
#[derive(Clone, Debug, PartialEq)]
pub struct Design {
    /// Nominal plant parameters.
    pub nominal: PlantParams,
    /// The surface.
    pub surface: SurfaceParams,
    /// The law.
    pub law: LawParams,
}

/// One trajectory: what a sweep's draw changes.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// z(0) (length n).
    pub z0: Vec<f64>,
    /// `‖z1(0)‖` of the surface (eq. 9) of this trajectory's controller.
    pub z1_initial_norm: f64,
    /// Truth plant parameters (same system as the design's nominal).
    pub truth: PlantParams,
    /// Truth uncertainty.
    pub uncertainty: Uncertainty,
    /// Factor k on the disturbance's time argument, d(k t, ·) (`smc_plant::TimeScaled`);
    /// `None` = unscaled.
    pub time_scale: Option<f64>,
}

/// Horizon, output grid and integrator step, shared by every lane.
#[derive(Clone, Debug, PartialEq)]
pub struct Horizon {
    /// Start time.
    pub t0: f64,
    /// Final time.
    pub t_final: f64,
    /// Output grid spacing (the metrics' samples).
    pub dt_out: f64,
    /// RK4 step.
    pub h: f64,
    /// Divergence bound on ‖z‖.
    pub divergence_bound: f64,
    /// ε_s of the reaching time (`smc_sim::SimOptions::reach_eps`).
    pub reach_eps: f64,
    /// Further thresholds ε on ‖z‖ whose "stays below" time is reported per lane
    /// ([`LaneResult::extra_convergence`]; a sweep's `success_norm`).
    pub extra_eps: Vec<f64>,
}

/// Why a lane stopped early.
#[derive(Clone, Debug, PartialEq)]
pub enum LaneFault {
    /// A non-finite RK4 derivative `k1` or new state (`t`: the step's start), or a non-finite
    /// control at an output sample (`t`: that sample).
    NonFinite {
        /// Time.
        t: f64,
    },
    /// ‖z‖ above the divergence bound after the step ending at `t`.
    Diverged {
        /// Time.
        t: f64,
        /// ‖z‖.
        norm: f64,
    },
    /// The step did not advance time (the same for every lane of the group).
    StepUnderflow {
        /// Time.
        t: f64,
    },
    /// The trajectory was not started: non-finite z(0) or ‖z(0)‖ above the bound.
    Setup(String),
}

/// How a lane ended.
#[derive(Clone, Debug, PartialEq)]
pub enum LaneStatus {
    /// Reached `t_final`.
    Completed,
    /// Stopped early (masked; the other lanes went on).
    Failed(LaneFault),
}

/// One lane's result.
#[derive(Clone, Debug, PartialEq)]
pub struct LaneResult {
    /// How it ended.
    pub status: LaneStatus,
    /// The metrics of its output-grid samples (as `smc_sim::Metrics::from_record`;
    /// `wall_seconds` is the wall time of its block divided by the block's lanes).
    pub metrics: Metrics,
    /// The "stays below" time of ‖z‖ for each of [`Horizon::extra_eps`].
    pub extra_convergence: Vec<Option<f64>>,
    /// Time reached.
    pub t_reached: f64,
    /// Final z.
    pub final_z: Vec<f64>,
    /// Final controller memory `[σ; κ̂]`.
    pub final_w: Vec<f64>,
}

/// A batch the engine cannot run.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// A shape or a pairing that the engine does not cover.
    #[error("lane engine: {0}")]
    Unsupported(String),
    /// The horizon is invalid (as `smc_sim::SimOptions::validate` says).
    #[error("lane engine: horizon: {0}")]
    Horizon(String),
}
