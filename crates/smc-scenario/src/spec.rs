//! The checked scenario: every type that [`crate::parse`] produces, and the diagnostics that
//! point at a key of the file (file:line:col + dotted key).
//!
//! These types carry no behaviour beyond small accessors: validation lives in
//! `crate::validate`, the translation into library objects in [`crate::build`].

use std::fmt;
use std::path::PathBuf;

use smc_control::{
    AdaptationSafeguards, AdaptiveStaParams, FirstOrderSmcParams, PaperAstaGains,
    SuperTwistingGains, UnitVectorStaGains,
};
use smc_core::Switching;
use smc_plant::systems::{chen, duffing, hyper_rossler, lorenz, manipulator, quadrotor};

use crate::locate::{locate, LineCol};

/// Where a problem is: the file, the dotted key and, when known, line and column.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// The scenario file.
    pub file: PathBuf,
    /// Dotted key path, e.g. `controller.k1` or `plant.a[1][0]` (empty for file-level errors).
    pub key: String,
    /// Position of the key in the file, when the parser knows it.
    pub pos: Option<LineCol>,
    /// What is wrong, with the offending numbers.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(p) = self.pos {
            write!(f, ":{p}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key `{}`", self.key)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Everything that can be wrong with a scenario file: bad input, exit code 2.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{}: cannot read scenario file: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML does not parse or does not match the schema (unknown key, wrong type, …).
    #[error("{0}")]
    Syntax(Diagnostic),
    /// A value is out of range, a shape is wrong, or a cross-key rule fails.
    #[error("{0}")]
    Invalid(Diagnostic),
    /// A library part (a constructor of `smc-control`, `smc-surface`, `smc-plant`,
    /// `smc-compare`, …) rejected the input: the diagnostic says where in the file, `cause` is
    /// the library's own typed error, whose message is the diagnostic's message.
    #[error("{diagnostic}")]
    Rejected {
        /// Where, and the message.
        diagnostic: Diagnostic,
        /// The library's error.
        #[source]
        cause: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl ScenarioError {
    /// The diagnostic, when the error has one.
    pub fn diagnostic(&self) -> Option<&Diagnostic> {
        match self {
            Self::Io { .. } => None,
            Self::Syntax(d) | Self::Invalid(d) | Self::Rejected { diagnostic: d, .. } => Some(d),
        }
    }
}

/// The source text of a scenario, kept so later stages can point at keys.
#[derive(Clone, Debug)]
pub struct Source {
    /// The file name as given.
    pub file: PathBuf,
    /// Its contents.
    pub text: String,
}

impl Source {
    /// A validation error at `key`, located in the text when possible.
    pub fn invalid(&self, key: impl Into<String>, message: impl Into<String>) -> ScenarioError {
        let key = key.into();
        let pos = locate(&self.text, &key);
        ScenarioError::Invalid(Diagnostic {
            file: self.file.clone(),
            key,
            pos,
            message: message.into(),
        })
    }
}

impl Source {
    /// A library error at `key` (the first of `keys` that the file spells out, so that a key
    /// written under an alias is still located; the first one otherwise), keeping the error as
    /// the cause; `hint` is appended to its message.
    pub fn rejected_at<E>(&self, keys: &[&str], cause: E, hint: &str) -> ScenarioError
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        let (key, pos) = keys
            .iter()
            .find_map(|k| locate(&self.text, k).map(|p| (*k, Some(p))))
            .unwrap_or((keys.first().copied().unwrap_or(""), None));
        ScenarioError::Rejected {
            diagnostic: Diagnostic {
                file: self.file.clone(),
                key: key.to_string(),
                pos,
                message: format!("{cause}{hint}"),
            },
            cause: Box::new(cause),
        }
    }

    /// A library error at `key` with a context before its message (`"{context}: {cause}"`).
    pub fn rejected_in<E>(&self, key: &str, context: &str, cause: E) -> ScenarioError
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        let mut err = self.rejected_at(&[key], cause, "");
        if let ScenarioError::Rejected { diagnostic, .. } = &mut err {
            diagnostic.message = format!("{context}: {}", diagnostic.message);
        }
        err
    }

    /// [`Source::rejected_at`] one key, no hint.
    pub fn rejected<E>(&self, key: impl AsRef<str>, cause: E) -> ScenarioError
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        self.rejected_at(&[key.as_ref()], cause, "")
    }
}

/// A dense real matrix, row-major, with checked shape.
#[derive(Clone, Debug, PartialEq)]
pub struct Mat {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Entries, row-major.
    pub data: Vec<f64>,
}

impl Mat {
    /// Entry (i, j).
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[i * self.cols + j]
    }
    /// The entries column-major (nalgebra's layout).
    pub fn col_major(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.data.len());
        for j in 0..self.cols {
            for i in 0..self.rows {
                out.push(self.get(i, j));
            }
        }
        out
    }
    /// Builds from rows (no checks; used for constants).
    pub fn from_rows(rows: &[&[f64]]) -> Self {
        let r = rows.len();
        let c = rows.first().map_or(0, |x| x.len());
        Self {
            rows: r,
            cols: c,
            data: rows.iter().flat_map(|x| x.iter().copied()).collect(),
        }
    }
}

/// The known nonlinearity f(z, t) of a matrix-given plant.
#[derive(Clone, Debug, PartialEq)]
pub enum Nonlinearity {
    /// f = 0.
    None,
    /// f = [−z1 z3, z1 z2] (the Lorenz/Chen bilinear terms; n = 3, m = 2), entering through
    /// B: `ż = A z + B (f + u + d)`.
    Lorenz,
    /// `plant.f` and/or `[plant.params]`: expressions in the file's coordinates x,
    /// `ẋ = A x + f(t, x) + B (u + d(t, x, u, s))`, run in z = T x as
    /// `ż = A* z + T f(t, T⁻¹ z) + B* (u + d(t, T⁻¹ z, u, s))` (docs/theory.md).
    Expression(Box<LinearExprSpec>),
}

/// The expressions attached to a `system = "linear"` plant (`plant.f`, `[plant.params]`,
/// `[plant.truth_params]`), over t and the file's coordinates x1…xn.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearExprSpec {
    /// f(t, x), n expressions (`None`: f = 0, the parameters serve only the uncertainty d).
    pub f: Option<Vec<String>>,
    /// `[plant.params]`: the design model's values, sorted by name.
    pub params: Vec<(String, f64)>,
    /// The truth plant's values: `params` with `[plant.truth_params]` applied (same order).
    pub truth_params: Vec<(String, f64)>,
}

/// The plant (truth model without uncertainty). The named systems carry `smc_plant`'s own
/// parameter types, whose `Default` holds the published values: the scenario layer keeps no
/// copy of a system's constants (their `z0` field is unused here: `simulation.initial_state`
/// is the initial state).
#[derive(Clone, Debug, PartialEq)]
pub enum PlantSpec {
    /// Duffing–Holmes, eq. (39)–(40).
    Duffing(duffing::DuffingParams),
    /// Lorenz, eq. (41)–(42).
    Lorenz(lorenz::LorenzParams),
    /// Chen's system (Chen & Ueta 1999), `smc_plant::systems::chen`.
    Chen(chen::ChenParams),
    /// Rössler's hyperchaotic system (n = 4, m = 2), `smc_plant::systems::hyper_rossler`.
    HyperRossler(hyper_rossler::HyperRosslerParams),
    /// The planar two-link manipulator (n = 4, m = 2, `B2(z) = M(q)⁻¹`),
    /// `smc_plant::systems::manipulator`.
    Manipulator(manipulator::ManipulatorParams),
    /// The quadrotor attitude (n = 6, m = 3, `B2(η) = W(η) J⁻¹`),
    /// `smc_plant::systems::quadrotor`.
    Quadrotor(quadrotor::QuadrotorParams),
    /// A plant the caller supplies in Rust (`build::build_with_plant`); the file gives n, m.
    External {
        /// n.
        n: usize,
        /// m.
        m: usize,
    },
    /// ż = A z + B (f(z,t) + u + d).
    Linear {
        /// A, n×n (in z: the file's A, or A* = T A T⁻¹ when `transform` is set).
        a: Mat,
        /// B, n×m (in z: the file's B, or B* = [0; I_m] when `transform` is set).
        b: Mat,
        /// f.
        nonlinearity: Nonlinearity,
        /// The regular-form transform z = T x of eq. (4)–(8) when the file's B was not of the
        /// form [0; B2] (`None`: the file's matrices are used as given, z = x).
        transform: Option<Box<RegularTransform>>,
    },
    /// A plant written as expressions, `ż = f(t, z) + [0; B2(t, z)] (u + d)`.
    Custom(Box<CustomSpec>),
}

/// The checked `system = "custom"` plant: expression texts (compiled by [`crate::build`];
/// validation has compiled each once) and the two parameter sets.
#[derive(Clone, Debug, PartialEq)]
pub struct CustomSpec {
    /// n.
    pub n: usize,
    /// m.
    pub m: usize,
    /// f(t, z), n expressions.
    pub drift: Vec<String>,
    /// B2(t, z), m×m expressions, row-major.
    pub b2: Vec<String>,
    /// `[plant.params]`: the design model's values, sorted by name.
    pub params: Vec<(String, f64)>,
    /// The truth plant's values: `params` with `[plant.truth_params]` applied (same order).
    pub truth_params: Vec<(String, f64)>,
}

/// The regular-form transform (paper eq. 4–8) the scenario layer applied to a
/// `system = "linear"` plant whose B was not of the form `[0; B2]`: the file gives
/// ẋ = A x + B (f + u + d) in its own coordinates x, the run simulates z = T x with
/// ż = A* z + B* (f + u + d), A* = T A T⁻¹, B* = T B = [0; I_m] (computed by
/// [`smc_linalg::RegularForm`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RegularTransform {
    /// The file's A (x coordinates), n×n.
    pub a_x: Mat,
    /// The file's B (x coordinates), n×m.
    pub b_x: Mat,
    /// T = [T1; T2], n×n, eq. (4): T1 B = 0 with orthonormal rows, T2 = (BᵀB)⁻¹Bᵀ.
    pub t: Mat,
    /// T⁻¹ = [T1ᵀ B], n×n: x = T⁻¹ z.
    pub t_inv: Mat,
    /// cond₂(B) = σ_max/σ_min (at most [`smc_linalg::REGULAR_FORM_CONDITION_LIMIT`]).
    pub input_condition: f64,
    /// ‖T B − [0; I_m]‖_F as computed (rounding only).
    pub structure_residual: f64,
    /// ‖T T⁻¹ − I‖_F as computed (rounding only).
    pub inverse_residual: f64,
}

impl RegularTransform {
    /// y = M v for a square `m` (row-major, plain sums in index order).
    fn apply(m: &Mat, v: &[f64], out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for (j, x) in v.iter().enumerate() {
                acc += m.get(i, j) * x;
            }
            *o = acc;
        }
    }
    /// z = T x (both of length n).
    pub fn x_to_z(&self, x: &[f64], z: &mut [f64]) {
        Self::apply(&self.t, x, z);
    }
    /// x = T⁻¹ z (both of length n).
    pub fn z_to_x(&self, z: &[f64], x: &mut [f64]) {
        Self::apply(&self.t_inv, z, x);
    }
}

impl PlantSpec {
    /// The paper's Duffing–Holmes system (Section IV-A).
    pub fn paper_duffing() -> Self {
        Self::Duffing(Default::default())
    }
    /// The paper's Lorenz system (Section IV-B).
    pub fn paper_lorenz() -> Self {
        Self::Lorenz(Default::default())
    }
    /// (n, m).
    pub fn dims(&self) -> (usize, usize) {
        match self {
            Self::Duffing { .. } => (2, 1),
            Self::Lorenz { .. } | Self::Chen { .. } => (3, 2),
            Self::HyperRossler { .. } | Self::Manipulator(_) => (4, 2),
            Self::Quadrotor(_) => (6, 3),
            Self::External { n, m } => (*n, *m),
            Self::Linear { a, b, .. } => (a.rows, b.cols),
            Self::Custom(c) => (c.n, c.m),
        }
    }
    /// The regular-form transform z = T x of a `system = "linear"` plant given outside regular
    /// form (`None` for every other plant and when z = x).
    pub fn transform(&self) -> Option<&RegularTransform> {
        match self {
            Self::Linear {
                transform: Some(t), ..
            } => Some(t),
            _ => None,
        }
    }
    /// Short name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Duffing { .. } => "duffing",
            Self::Lorenz { .. } => "lorenz",
            Self::Chen { .. } => "chen",
            Self::HyperRossler { .. } => "hyper-rossler",
            Self::Manipulator(_) => "manipulator",
            Self::Quadrotor(_) => "quadrotor",
            Self::External { .. } => "external",
            Self::Linear { .. } => "linear",
            Self::Custom(_) => "custom",
        }
    }
    /// The named system's scalar parameters with their file keys, in file order (empty for a
    /// matrix-given plant). The sweep's parameter mismatch draws these.
    pub fn named_params(&self) -> Vec<(&'static str, f64)> {
        match self {
            Self::Duffing(p) => vec![("c1", p.c1), ("c2", p.c2), ("l", p.l), ("omega", p.omega)],
            Self::Lorenz(p) => vec![("a", p.a), ("b", p.b), ("c", p.c)],
            Self::Chen(p) => vec![("a", p.a), ("b", p.b), ("c", p.c)],
            Self::HyperRossler(p) => vec![("a", p.a), ("b", p.b), ("c", p.c), ("d", p.d)],
            Self::Manipulator(p) => vec![
                ("m1", p.mass[0]),
                ("m2", p.mass[1]),
                ("i1", p.inertia[0]),
                ("i2", p.inertia[1]),
            ],
            Self::Quadrotor(p) => vec![
                ("jx", p.inertia[0]),
                ("jy", p.inertia[1]),
                ("jz", p.inertia[2]),
            ],
            Self::External { .. } | Self::Linear { .. } | Self::Custom(_) => Vec::new(),
        }
    }
    /// Mutable references to the parameters of [`PlantSpec::named_params`], same order.
    pub fn named_params_mut(&mut self) -> Vec<&mut f64> {
        match self {
            Self::Duffing(p) => vec![&mut p.c1, &mut p.c2, &mut p.l, &mut p.omega],
            Self::Lorenz(p) => vec![&mut p.a, &mut p.b, &mut p.c],
            Self::Chen(p) => vec![&mut p.a, &mut p.b, &mut p.c],
            Self::HyperRossler(p) => vec![&mut p.a, &mut p.b, &mut p.c, &mut p.d],
            Self::Manipulator(p) => {
                let ([m1, m2], [i1, i2]) = (&mut p.mass, &mut p.inertia);
                vec![m1, m2, i1, i2]
            }
            Self::Quadrotor(p) => p.inertia.iter_mut().collect(),
            Self::External { .. } | Self::Linear { .. } | Self::Custom(_) => Vec::new(),
        }
    }
}

/// The lumped matched uncertainty d(z, u, t) of eq. (3).
#[derive(Clone, Debug, PartialEq)]
pub enum UncertaintySpec {
    /// d = 0.
    None,
    /// The named system's documented d, times `scale` (every term, the `u` terms included):
    /// the paper's d (Section IV) for duffing and lorenz, the demonstration uncertainty of
    /// `smc_plant::systems::{chen, hyper_rossler}` for those.
    Paper {
        /// Multiplier.
        scale: f64,
    },
    /// d(t, z, u, s) written as m expressions (`system = "custom"`), times `scale`; evaluated
    /// with the truth parameters.
    Expression {
        /// The expressions.
        d: Vec<String>,
        /// Multiplier.
        scale: f64,
    },
}

/// Which Jacobian the equivalent control uses: the exact derivative of eq. (9), or the
/// paper's factor of eq. (26)/(31), which is exact only when z1 is a scalar.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JacobianKind {
    /// ∂/∂z1 of ‖z1‖^(α−1) z1 exactly: ‖z1‖^(α−1)(I + (α−1) ẑẑᵀ).
    Exact,
    /// The paper's α‖z1‖^(α−1) I of eq. (26)/(31) (exact only for n − m = 1).
    Paper,
}

/// The sliding surface.
#[derive(Clone, Debug, PartialEq)]
pub enum SurfaceSpec {
    /// s = Q z with Q = [Υ I].
    Linear {
        /// Υ, m×(n−m).
        upsilon: Mat,
    },
    /// s = Q z + (Λ‖z1‖^(α−1) + Γ‖z1(0)‖) z1, eq. (9).
    Nonlinear {
        /// Υ, m×(n−m).
        upsilon: Mat,
        /// Λ, m×(n−m).
        lambda: Mat,
        /// Γ, m×(n−m).
        gamma: Mat,
        /// α ∈ (0, 1).
        alpha: f64,
        /// Jacobian form.
        jacobian: JacobianKind,
    },
    /// The integral-type sliding variable `s = G z − w` that the `tsmc-lmi` law defines
    /// itself (`G` is `controller.g`); the file has no `[surface]`.
    Integral,
}

impl SurfaceSpec {
    /// Υ (none for the integral surface of `tsmc-lmi`).
    pub fn upsilon(&self) -> Option<&Mat> {
        match self {
            Self::Linear { upsilon } | Self::Nonlinear { upsilon, .. } => Some(upsilon),
            Self::Integral => None,
        }
    }
}

/// The rate target `ln(100)/(T/2)` (`smc_compare::rate_target`) that the comparison laws'
/// default gains follow, with `T` the file's `simulation.t_final`.
pub fn default_rate(t_final: f64) -> f64 {
    if t_final.is_finite() && t_final > 0.0 {
        100f64.ln() / (0.5 * t_final)
    } else {
        1.0
    }
}

/// The feedback law and its gains. The laws of `smc-control` carry that crate's own parameter
/// types (their range rules are the library constructors', which validation runs); the
/// comparison laws' parameters need the plant and are checked when they are built.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    /// Eq. (26)–(28).
    PaperAsta {
        /// k1, k2, k3, δ, κ̂(0).
        gains: PaperAstaGains,
        /// Dead zone, leakage and bound of the adaptation (defaults: off).
        safeguards: AdaptationSafeguards,
    },
    /// Equivalent control + K ψ(s) + q s with ψ = sgn, sat(·/φ) or tanh(·/φ)
    /// (`smc-sign`, `smc-sat`, `smc-tanh`).
    FirstOrder(FirstOrderSmcParams),
    /// Levant STA.
    Sta {
        /// k1, k2.
        gains: SuperTwistingGains,
        /// L for the gain check of `smc check`.
        lipschitz: Option<f64>,
    },
    /// Nagesh–Edwards multivariable STA.
    Msta(UnitVectorStaGains),
    /// TSMC-LMI, a RECONSTRUCTION of the paper's ref. \[22\] (`smc_compare::TsmcLmi`). Defaults
    /// (applied at validation, from the file's `t_final` T; `--t-final` does not change them):
    /// `decay = ln(100)/(T/2)`, `riccati_q = I`, `riccati_r = I`, `cnf_beta = 1`,
    /// `cnf_gamma = 1`, `output = I_n`, `g = (BᵀB)⁻¹Bᵀ`, `k1 = decay`, `k2 = 1`,
    /// `power = 0.5`, `eta = 0.1`, `switching = sign`; `d_bar` has no default.
    TsmcLmi {
        /// LMI decay rate a ≥ 0.
        decay: f64,
        /// Riccati weights (Q, R); None = (I, I).
        riccati: Option<(Mat, Mat)>,
        /// CNF β ≥ 0.
        cnf_beta: f64,
        /// CNF γ_ρ > 0.
        cnf_gamma: f64,
        /// C (p×n); None = I_n.
        output: Option<Mat>,
        /// G (m×n); None = (BᵀB)⁻¹Bᵀ.
        g: Option<Mat>,
        /// k1 ≥ 0.
        k1: f64,
        /// k2 ≥ 0.
        k2: f64,
        /// γ_t ∈ (0, 1).
        power: f64,
        /// d̄ ≥ 0.
        d_bar: f64,
        /// η > 0.
        eta: f64,
        /// Switching function.
        switching: Switching,
    },
    /// SMC-NDO, a RECONSTRUCTION of the paper's ref. \[28\] (`smc_compare::SmcNdo`) over the
    /// linear surface s = Q z of `[surface]`. Defaults: `k = ln(100)/(T/2)` (T the file's
    /// `t_final`), `epsilon = 1`, `observer_rate = 10 k`, `d_hat0 = 0`, `switching = sign`.
    SmcNdo {
        /// k ≥ 0.
        k: f64,
        /// ε ≥ 0.
        epsilon: f64,
        /// Switching function.
        switching: Switching,
        /// Observer gain: `Ok(ℓ)` for L = ℓ(BᵀB)⁻¹Bᵀ, `Err(L)` for a full m×n matrix.
        observer: Result<f64, Mat>,
        /// d̂(0) (length m).
        d_hat0: Vec<f64>,
    },
    /// Shtessel–Taleb–Plestan adaptive STA.
    ShtesselAsta(AdaptiveStaParams),
}

impl ControllerSpec {
    /// The `law` string of the file.
    pub fn law(&self) -> &'static str {
        match self {
            Self::PaperAsta { .. } => "paper-asta",
            Self::FirstOrder(p) => match p.switching {
                Switching::Sign => "smc-sign",
                Switching::Saturation { .. } => "smc-sat",
                Switching::Tanh { .. } => "smc-tanh",
            },
            Self::Sta { .. } => "sta",
            Self::Msta(_) => "msta",
            Self::ShtesselAsta(_) => "shtessel-asta",
            Self::TsmcLmi { .. } => "tsmc-lmi",
            Self::SmcNdo { .. } => "smc-ndo",
        }
    }
}

/// Actuator saturation.
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatorSpec {
    /// |u_i| ≤ u_max.
    pub u_max: f64,
    /// Conditional integration of σ/v while saturated.
    pub conditional_anti_windup: bool,
    /// Freeze adaptive gains while saturated.
    pub freeze_adaptation: bool,
}

/// The ODE integrator: `smc_integrate`'s run-time stepper description (Euler and RK4 with a
/// step `h`, Dormand–Prince 5(4) with its options; `h_init = 0` picks the initial step
/// automatically).
pub type IntegratorSpec = smc_integrate::StepperConfig;

/// Continuous-time or sampled-data (zero-order hold) control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// u evaluated at every RHS call; controller memory integrated with the plant.
    Continuous,
    /// u computed every `ts` seconds and held; memory advanced once per sample.
    Sampled {
        /// Sample period.
        ts: f64,
    },
}

/// Horizon, output grid and initial condition.
///
/// `Debug` is written out so that the default `discretisation` (explicit) is not rendered: the
/// sweep identity ([`crate::sweep::identity()`]) of every scenario that does not set it stays
/// what it was before the key existed (old shards still merge).
#[derive(Clone, PartialEq)]
pub struct SimulationSpec {
    /// Mode.
    pub mode: Mode,
    /// Final time.
    pub t_final: f64,
    /// Output grid spacing.
    pub dt_out: f64,
    /// z(0).
    pub initial_state: Vec<f64>,
    /// Divergence bound on ‖z‖.
    pub divergence_bound: f64,
    /// How the reaching law is discretised in sampled mode (`simulation.discretisation`).
    pub discretisation: Discretisation,
}

impl core::fmt::Debug for SimulationSpec {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let mut d = f.debug_struct("SimulationSpec");
        d.field("mode", &self.mode)
            .field("t_final", &self.t_final)
            .field("dt_out", &self.dt_out)
            .field("initial_state", &self.initial_state)
            .field("divergence_bound", &self.divergence_bound);
        if self.discretisation != Discretisation::Explicit {
            d.field("discretisation", &self.discretisation);
        }
        d.finish()
    }
}

/// `simulation.discretisation`: the reaching law's discretisation in sampled mode
/// (`smc_control::Discretisation`, whose sample period is the scenario's `simulation.ts`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Discretisation {
    /// The continuous law advanced by explicit Euler once per sample (default).
    #[default]
    Explicit,
    /// Backward Euler over each sample (`smc_control::implicit`); sampled mode only.
    Implicit,
}

/// A checked scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name for reports.
    pub name: String,
    /// Free text.
    pub description: String,
    /// n, number of states.
    pub n: usize,
    /// m, number of inputs.
    pub m: usize,
    /// Plant.
    pub plant: PlantSpec,
    /// Uncertainty.
    pub uncertainty: UncertaintySpec,
    /// Surface.
    pub surface: SurfaceSpec,
    /// Controller.
    pub controller: ControllerSpec,
    /// Actuator saturation (None: unsaturated, as in the paper).
    pub actuator: Option<ActuatorSpec>,
    /// Integrator.
    pub integrator: IntegratorSpec,
    /// Simulation.
    pub simulation: SimulationSpec,
    /// `[sweep]`: what `smc sweep` randomizes (None: nothing).
    pub sweep: Option<SweepSpec>,
    /// `integrator.sliding = "filippov"`: event-located Dormand–Prince through the sliding
    /// mode with these options (None: the plain integrator).
    pub sliding: Option<smc_sim::FilippovOptions>,
    /// The text it came from.
    pub source: Source,
}

/// Default RK4 step when `[integrator]` is absent.
pub const DEFAULT_H: f64 = 1e-4;
/// Default divergence bound on ‖z‖.
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e6;
/// Default number of output intervals when `dt_out` is absent.
pub const DEFAULT_OUTPUT_POINTS: f64 = 2000.0;

/// Most bytes the record of one run may need (every output-grid point of t, z, u, s and the
/// controller memory): a larger request is bad input at `simulation.dt_out`, not an abort.
pub const MAX_RECORD_BYTES: u64 = 1 << 31;

/// A number for messages: Rust's shortest round-trip form, in exponent notation when the
/// positional form would be long (`1e300` rather than 301 digits).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if a.is_finite() && a != 0.0 && !(1e-5..1e15).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// A number for CSV files: Rust's shortest round-trip form (the same bits when read back),
/// in exponent notation only far outside the range of physical values (|x| ≥ 1e16 or below
/// 1e-16), where the positional form runs to hundreds of digits (1e300, 1e-300).
pub fn csv_num(x: f64) -> String {
    let a = x.abs();
    if a.is_finite() && a != 0.0 && !(1e-16..1e16).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Most fixed steps a scenario may ask for (t_final/h): beyond this a run would take hours to
/// days, which is a mistyped `h` rather than a plan (`smc run --t-final` may still go further).
pub const MAX_FIXED_STEPS: f64 = 1e10;

/// Default success threshold on ‖z‖ (the `convergence_time_1e-2` metric of `smc run`).
pub const DEFAULT_SUCCESS_NORM: f64 = 1e-2;

/// What a sweep draws per run (the checked `[sweep]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// Box of initial states: (lower corner, upper corner), each of length n.
    pub initial_state: Option<(Vec<f64>, Vec<f64>)>,
    /// Range of the factor on the uncertainty amplitude (`uncertainty.scale` is multiplied).
    pub uncertainty_scale: Option<(f64, f64)>,
    /// Range of the factor k on the time argument of d: d(t, z, u, s) → d(k t, z, u, s).
    pub disturbance_frequency_scale: Option<(f64, f64)>,
    /// Standard deviation of white Gaussian noise on the measured z (0: none).
    pub measurement_noise_std: f64,
    /// Range of the sample period Ts (sampled-data mode).
    pub ts: Option<(f64, f64)>,
    /// Relative parameter mismatch x ≥ 0: truth parameter = nominal·(1 + x·U(−1, 1)).
    pub parameter_mismatch: f64,
    /// A run succeeds when it completes and ‖z‖ stays below this from some time on.
    pub success_norm: f64,
}

impl Default for SweepSpec {
    fn default() -> Self {
        Self {
            initial_state: None,
            uncertainty_scale: None,
            disturbance_frequency_scale: None,
            measurement_noise_std: 0.0,
            ts: None,
            parameter_mismatch: 0.0,
            success_norm: DEFAULT_SUCCESS_NORM,
        }
    }
}
