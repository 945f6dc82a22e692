//! The scenario file exactly as written: serde structs with `deny_unknown_fields`.
//!
//! Nothing here is checked beyond TOML types; `validate` turns a [`RawScenario`] into
//! the checked [`super::Scenario`]. Every optional key is an `Option` so that validation can
//! tell "absent" (take the documented default) from "given" (check it).

use serde::Deserialize;

/// A matrix written as an array of rows, `[[a11, a12], [a21, a22]]`.
pub type RawMatrix = Vec<Vec<f64>>;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScenario {
    /// Optional name used in reports (default: the file stem).
    pub name: Option<String>,
    /// Optional free text.
    pub description: Option<String>,
    /// `[plant]`.
    pub plant: RawPlant,
    /// `[uncertainty]` (default: none).
    pub uncertainty: Option<RawUncertainty>,
    /// `[surface]` (required by every law except `tsmc-lmi`, which has its own integral
    /// sliding variable and must not have one).
    pub surface: Option<RawSurface>,
    /// `[controller]`.
    pub controller: RawController,
    /// `[actuator]` (default: no saturation).
    pub actuator: Option<RawActuator>,
    /// `[integrator]` (default: rk4, h = 1e-4).
    pub integrator: Option<RawIntegrator>,
    /// `[simulation]`.
    pub simulation: RawSimulation,
    /// `[sweep]`: what `smc sweep` randomizes (ignored by `smc run`).
    pub sweep: Option<RawSweep>,
    /// `[tune]`: what `smc tune` optimises (ignored by `smc run` and `smc sweep`; checked by
    /// `crate::tune::TuneSpec::from_scenario`).
    pub tune: Option<toml::Value>,
}

/// `[plant]`, tagged by `system`.
#[derive(Debug, Deserialize)]
#[serde(tag = "system", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RawPlant {
    /// Duffing–Holmes oscillator, eq. (39)–(40).
    Duffing {
        /// Linear stiffness c1 (paper: −1).
        c1: Option<f64>,
        /// Damping c2 (paper: 0.073).
        c2: Option<f64>,
        /// Excitation amplitude l (paper: 3.97).
        l: Option<f64>,
        /// Excitation frequency ω in rad/s (paper: 0.68).
        omega: Option<f64>,
    },
    /// Lorenz system, eq. (41)–(42).
    Lorenz {
        /// Prandtl number a (paper: 8).
        a: Option<f64>,
        /// Rayleigh number b (paper: 60).
        b: Option<f64>,
        /// Geometric factor c (paper: 10/3).
        c: Option<f64>,
    },
    /// Chen's system (Chen & Ueta 1999), inputs on rows 2–3 (`smc_plant::systems::chen`).
    Chen {
        /// a (default 35).
        a: Option<f64>,
        /// b (default 3).
        b: Option<f64>,
        /// c (default 28).
        c: Option<f64>,
    },
    /// Rössler's hyperchaotic system, n = 4, m = 2, n − m = 2
    /// (`smc_plant::systems::hyper_rossler`).
    HyperRossler {
        /// a (default 0.25).
        a: Option<f64>,
        /// b (default 3).
        b: Option<f64>,
        /// c (default 0.5).
        c: Option<f64>,
        /// d (default 0.05).
        d: Option<f64>,
    },
    /// Planar two-link manipulator, n = 4, m = 2, `B2(z) = M(q)⁻¹`
    /// (`smc_plant::systems::manipulator`; defaults: uniform rods of 1 kg and 1 m).
    Manipulator {
        /// Link 1 mass m1 (kg, > 0; default 1).
        m1: Option<f64>,
        /// Link 2 mass m2 (kg, > 0; default 1).
        m2: Option<f64>,
        /// Link 1 length l1 (m, > 0; default 1).
        l1: Option<f64>,
        /// Link 2 length l2 (m, > 0; default 1).
        l2: Option<f64>,
        /// Joint-1-to-centre-of-mass distance lc1 (m, in [0, l1]; default 0.5).
        lc1: Option<f64>,
        /// Joint-2-to-centre-of-mass distance lc2 (m, in [0, l2]; default 0.5).
        lc2: Option<f64>,
        /// Centroidal inertia I1 (kg·m², ≥ 0; default 1/12).
        i1: Option<f64>,
        /// Centroidal inertia I2 (kg·m², ≥ 0; default 1/12).
        i2: Option<f64>,
        /// Gravitational acceleration g0 (m/s²; default 9.81).
        gravity: Option<f64>,
        /// Payload at the tip that the model assumes (kg, ≥ 0; default 0).
        payload: Option<f64>,
    },
    /// Quadrotor attitude in Z-Y-X Euler angles, n = 6, m = 3, `B2(η) = W(η) J⁻¹`
    /// (`smc_plant::systems::quadrotor`; defaults: Bouabdallah's OS4 inertia).
    Quadrotor {
        /// Jx (kg·m², > 0; default 7.5e-3).
        jx: Option<f64>,
        /// Jy (kg·m², > 0; default 7.5e-3).
        jy: Option<f64>,
        /// Jz (kg·m², > 0; default 1.3e-2).
        jz: Option<f64>,
        /// The model's domain |cos θ| ≥ min_cos_pitch (in (0, 1); default 0.1).
        min_cos_pitch: Option<f64>,
    },
    /// A plant the caller supplies in Rust (`smc_scenario::build::build_with_plant`): the file
    /// gives only its dimensions.
    External {
        /// Number of states n.
        n: usize,
        /// Number of inputs m (1 ≤ m < n).
        m: usize,
    },
    /// A linear regular-form plant `ż = A z + B (f(z,t) + u + d)` given by matrices.
    Linear {
        /// A, n×n, as rows.
        a: RawMatrix,
        /// B, n×m, as rows.
        b: RawMatrix,
        /// Named known nonlinearity f(z, t): "none" (default) or "lorenz" (`[−z1 z3, z1 z2]`,
        /// n = 3, m = 2).
        nonlinearity: Option<String>,
        /// A nonlinearity written as n expressions over t, x1…xn and `params`, in the file's
        /// coordinates: `ẋ = A x + f(t, x) + B (u + d)` (`crate::expr`).
        f: Option<Vec<String>>,
        /// Named constants of `f` and of the uncertainty's `d` (the design model's values).
        params: Option<std::collections::BTreeMap<String, f64>>,
        /// Values the truth plant uses instead (a subset of `params`; default: the same).
        truth_params: Option<std::collections::BTreeMap<String, f64>>,
    },
    /// A plant written as expressions (`crate::expr`):
    /// `ż = f(t, z) + [0; B2(t, z)] (u + d(t, z, u, s))`, d in `[uncertainty]`.
    Custom {
        /// The drift f(t, z), one expression per state (n = its length).
        drift: Vec<String>,
        /// The input gain B2(t, z), m×m as rows of expressions or numbers (default: the
        /// identity, with `inputs` giving m).
        b2: Option<Vec<Vec<RawExpr>>>,
        /// m when `b2` is absent (B2 = I); if both are given they must agree.
        inputs: Option<usize>,
        /// Named constants of the expressions (the design model's values).
        params: Option<std::collections::BTreeMap<String, f64>>,
        /// Values the truth plant uses instead (a subset of `params`; default: the same).
        truth_params: Option<std::collections::BTreeMap<String, f64>>,
    },
}

/// One entry of an expression matrix: a number or an expression.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
pub enum RawExpr {
    /// A number.
    Num(f64),
    /// An expression.
    Text(String),
}

/// `[uncertainty]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawUncertainty {
    /// "paper" (the paper's d(z,u,t); duffing and lorenz only), "builtin" (the named system's
    /// documented uncertainty: the paper's for duffing/lorenz) or "none".
    pub kind: String,
    /// Multiplies d (default 1).
    pub scale: Option<f64>,
    /// `kind = "expression"`: d(t, z, u, s), m expressions (`system = "custom"` only).
    pub d: Option<Vec<String>>,
}

/// `[surface]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSurface {
    /// "linear" (s = Q z) or "nonlinear" (eq. 9, default).
    pub kind: Option<String>,
    /// Υ, m×(n−m): Q = [Υ I] (eq. 10). Required.
    pub upsilon: Option<RawMatrix>,
    /// Λ, m×(n−m) (eq. 9).
    pub lambda: Option<RawMatrix>,
    /// Γ, m×(n−m) (eq. 9).
    pub gamma: Option<RawMatrix>,
    /// α ∈ (0, 1) (eq. 9).
    pub alpha: Option<f64>,
    /// "exact" (default) or "paper" (eq. 26/31's α‖z1‖^(α−1) factor).
    pub jacobian: Option<String>,
}

/// `[controller]`, tagged by `law`.
#[derive(Debug, Deserialize)]
#[serde(tag = "law", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RawController {
    /// The paper's adaptive super-twisting law, eq. (26)–(28).
    PaperAsta {
        /// k1 > 0.
        k1: f64,
        /// k2 > 0.
        k2: f64,
        /// k3 > 0.
        k3: f64,
        /// δ > 0 (eq. 28).
        delta: f64,
        /// κ̂(0) ≥ 0 (default 1); also accepted as `kappa_hat0`, the library's name.
        #[serde(alias = "kappa_hat0")]
        kappa0: Option<f64>,
        /// Safeguard: adaptation stops while ‖s‖ < dead_zone (default 0 = off).
        dead_zone: Option<f64>,
        /// Safeguard: leakage rate ℓ ≥ 0, κ̂' −= ℓ(κ̂ − target) (default 0 = off).
        leakage: Option<f64>,
        /// Safeguard: leakage target (default κ̂(0)).
        leakage_target: Option<f64>,
        /// Safeguard: κ̂ is clipped to this bound (default: none).
        kappa_max: Option<f64>,
    },
    /// First-order SMC with a sign switching function.
    SmcSign {
        /// Switching gain k > 0.
        k: f64,
        /// Optional proportional gain on s (default 0); also accepted as `proportional`.
        #[serde(alias = "proportional")]
        k_lin: Option<f64>,
    },
    /// First-order SMC with a boundary layer sat(s/φ).
    SmcSat {
        /// Switching gain k > 0.
        k: f64,
        /// Boundary-layer width φ > 0.
        phi: f64,
        /// Optional proportional gain on s (default 0); also accepted as `proportional`.
        #[serde(alias = "proportional")]
        k_lin: Option<f64>,
    },
    /// First-order SMC with tanh(s/φ).
    SmcTanh {
        /// Switching gain k > 0.
        k: f64,
        /// Smoothing width φ > 0.
        phi: f64,
        /// Optional proportional gain on s (default 0); also accepted as `proportional`.
        #[serde(alias = "proportional")]
        k_lin: Option<f64>,
    },
    /// Levant's super-twisting algorithm, componentwise.
    Sta {
        /// k1 > 0 (the |s|^(1/2) gain).
        k1: f64,
        /// k2 > 0 (the integral gain).
        k2: f64,
        /// Bound L on |d/dt (QB* d)_i| used by `smc check` (default: not checked).
        lipschitz: Option<f64>,
    },
    /// Nagesh–Edwards multivariable (unit-vector) super-twisting.
    Msta {
        /// k1 > 0 (the ‖s‖^(−1/2) s gain).
        k1: f64,
        /// k2 > 0 (the integral gain).
        k2: f64,
        /// k3 > 0 (linear term).
        k3: f64,
    },
    /// TSMC-LMI, RECONSTRUCTION of the paper's ref. \[22\] (`smc_compare::TsmcLmi`). Has its
    /// own integral sliding variable `s = G z − w`: the scenario must not have `[surface]`.
    TsmcLmi {
        /// LMI decay rate a ≥ 0 (default ln(100)/(t_final/2), `smc_compare::rate_target`).
        decay: Option<f64>,
        /// Riccati state weight Q (n×n, symmetric ≻ 0; default I).
        riccati_q: Option<RawMatrix>,
        /// Riccati input weight R (m×m, symmetric ≻ 0; default I).
        riccati_r: Option<RawMatrix>,
        /// CNF amplitude β ≥ 0 of ρ = −β e^(−γ_ρ‖Cz‖) (default 1).
        cnf_beta: Option<f64>,
        /// CNF decay γ_ρ > 0 (default 1).
        cnf_gamma: Option<f64>,
        /// Output matrix C (p×n, default I_n).
        output: Option<RawMatrix>,
        /// Surface matrix G (m×n, GB invertible; default (BᵀB)⁻¹Bᵀ).
        g: Option<RawMatrix>,
        /// Linear reaching gain k1 ≥ 0 (default = decay).
        k1: Option<f64>,
        /// Power-rate reaching gain k2 ≥ 0 (default 1).
        k2: Option<f64>,
        /// Power 0 < γ_t < 1 of sig^γt(s) (default 0.5).
        power: Option<f64>,
        /// Disturbance bound d̄ ≥ 0 the method needs (required: no default).
        d_bar: f64,
        /// Extra switching gain η > 0 (default 0.1).
        eta: Option<f64>,
        /// "sign" (default) or "sat".
        switching: Option<String>,
        /// Boundary-layer width φ > 0 for switching = "sat".
        phi: Option<f64>,
    },
    /// SMC-NDO, RECONSTRUCTION of the paper's ref. \[28\] (`smc_compare::SmcNdo`): s = Q z with
    /// `[surface] kind = "linear"`, a nonlinear disturbance observer.
    SmcNdo {
        /// Linear reaching gain k ≥ 0 (default ln(100)/(t_final/2)).
        k: Option<f64>,
        /// Switching gain ε ≥ 0 (default 1).
        epsilon: Option<f64>,
        /// "sign" (default) or "sat".
        switching: Option<String>,
        /// Boundary-layer width φ > 0 for switching = "sat".
        phi: Option<f64>,
        /// Observer rate ℓ > 0: L = ℓ (BᵀB)⁻¹Bᵀ, LB = ℓI (default 10 k). Not with observer_gain.
        observer_rate: Option<f64>,
        /// Full observer gain L (m×n, −LB Hurwitz). Not with observer_rate.
        observer_gain: Option<RawMatrix>,
        /// Initial estimate d̂(0) (length m, default zeros).
        d_hat0: Option<Vec<f64>>,
    },
    /// Shtessel–Taleb–Plestan adaptive-gain super-twisting.
    ShtesselAsta {
        /// Initial gain α(0) ≥ alpha_min.
        alpha0: f64,
        /// ω1 > 0.
        omega1: f64,
        /// γ1 > 0 (adaptation rate ω1 sqrt(γ1/2)).
        gamma1: f64,
        /// μ > 0: band |s| ≤ μ where α decreases.
        mu: f64,
        /// α_m > 0: lower bound of the gain.
        alpha_min: f64,
        /// η > 0: growth rate below α_m.
        eta: f64,
        /// ε > 0 in β = 2εα + λ + 4ε².
        epsilon: f64,
        /// λ > 0 in β = 2εα + λ + 4ε².
        lambda: f64,
    },
}

/// `[actuator]`: optional saturation of every input (not in the paper).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawActuator {
    /// |u_i| ≤ u_max.
    pub u_max: f64,
    /// "conditional" (default) or "none".
    pub anti_windup: Option<String>,
    /// Freeze κ̂/α while saturated (default true).
    pub freeze_adaptation: Option<bool>,
}

/// `[integrator]`, tagged by `kind`.
#[derive(Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RawIntegrator {
    /// Explicit Euler, fixed step.
    Euler {
        /// Step h > 0 in seconds.
        h: f64,
    },
    /// Classical Runge–Kutta 4, fixed step.
    Rk4 {
        /// Step h > 0 in seconds.
        h: f64,
    },
    /// Dormand–Prince 5(4), adaptive step.
    Dopri5 {
        /// Relative tolerance (default 1e-6).
        rtol: Option<f64>,
        /// Absolute tolerance (default 1e-9).
        atol: Option<f64>,
        /// Initial step (default: chosen automatically).
        h0: Option<f64>,
        /// Minimum step (default 1e-12).
        h_min: Option<f64>,
        /// Maximum step (default dt_out).
        h_max: Option<f64>,
        /// Step budget (default 10_000_000).
        max_steps: Option<u64>,
        /// "none" (default) or "filippov": event-located integration through the sliding mode.
        sliding: Option<String>,
        /// τ_entry of the sliding entry threshold ρ ≤ k2 τ_entry (default 1e-3 s).
        entry_time: Option<f64>,
        /// Hysteresis η of the sliding entry (default 1e-2).
        entry_margin: Option<f64>,
    },
}

/// `[simulation]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSimulation {
    /// "continuous" (default) or "sampled".
    pub mode: Option<String>,
    /// Sample period Ts > 0 (sampled mode only).
    pub ts: Option<f64>,
    /// Final time > 0 in seconds.
    pub t_final: f64,
    /// Output grid spacing (default t_final/2000).
    pub dt_out: Option<f64>,
    /// z(0), length n (exactly one of `initial_state` and `initial_state_x`).
    pub initial_state: Option<Vec<f64>>,
    /// x(0) in the file's coordinates of a `system = "linear"` plant, length n; z(0) = T x(0)
    /// (eq. 4). Not with `initial_state`.
    pub initial_state_x: Option<Vec<f64>>,
    /// Stop when ‖z‖ exceeds this (default 1e6).
    pub divergence_bound: Option<f64>,
    /// "explicit" (default) or "implicit" (backward-Euler reaching law; sampled mode only).
    pub discretisation: Option<String>,
}

/// `[sweep]`: the parts of the scenario that `smc sweep` draws at random per run
/// (checked into [`crate::spec::SweepSpec`]). Ranges are `[lo, hi]`, drawn uniformly.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    /// Lower corner of the initial-state box, length n (with `initial_state_max`).
    pub initial_state_min: Option<Vec<f64>>,
    /// Upper corner of the initial-state box, length n.
    pub initial_state_max: Option<Vec<f64>>,
    /// `[lo, hi]` multiplying `uncertainty.scale` (the amplitude of d).
    pub uncertainty_scale: Option<Vec<f64>>,
    /// `[lo, hi]` scaling the time argument of d: d(t) → d(k t).
    pub disturbance_frequency_scale: Option<Vec<f64>>,
    /// Standard deviation of white Gaussian noise added to the measured z.
    pub measurement_noise_std: Option<f64>,
    /// `[lo, hi]` of the sample period Ts (switches a continuous scenario to sampled mode).
    pub ts: Option<Vec<f64>>,
    /// Relative mismatch x ≥ 0: each truth-plant parameter is drawn in nominal·[1 − x, 1 + x].
    pub parameter_mismatch: Option<f64>,
    /// A run succeeds when it completes and ‖z‖ stays below this from some time on (default 1e-2).
    pub success_norm: Option<f64>,
}
