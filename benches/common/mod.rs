//! Shared builders for the benchmarks and the zero-allocation test: the paper's two examples
//! (Section IV) and a generic n = 12, m = 4 system, each in fixed-size (`Const`) and
//! runtime-sized (`Dyn`) form, plus a hand-written straight-line Lorenz law.
#![allow(dead_code)]

use nalgebra::{Const, Dyn, SMatrix, U1, U12, U2, U3, U4};
use smc::control::{PaperAsta, PaperAstaGains, ReachingLaw, SlidingModeController};
use smc::core::{ControlOutput, Controller};
use smc::plant::systems::{duffing, lorenz};
use smc::plant::{Nonlinearity, RegularFormModel};
use smc::surface::{InitialState, NonlinearSurface};

/// The paper's Lorenz initial state z(0) = [2, 4, −5].
pub const LORENZ_Z0: [f64; 3] = [2.0, 4.0, -5.0];
/// The paper's Duffing initial state z(0) = [1, −5].
pub const DUFFING_Z0: [f64; 2] = [1.0, -5.0];

/// A representative mid-transient Lorenz point `(t, z, w = [σ1, σ2, κ̂])`.
pub const LORENZ_POINT: (f64, [f64; 3], [f64; 3]) = (0.05, [1.3, 2.1, -3.7], [0.02, -0.05, 1.2]);
/// A representative Duffing point `(t, z, w = [σ, κ̂])`.
pub const DUFFING_POINT: (f64, [f64; 2], [f64; 2]) = (0.2, [0.8, -2.5], [0.01, 1.05]);

/// Fixed-size Lorenz controller with law `R`.
pub type LorenzCtl<R> = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<3>, Const<2>>,
    lorenz::LorenzModel<f64>,
    R,
    U3,
    U2,
>;
/// Runtime-sized Lorenz controller with law `R`.
pub type LorenzCtlDyn<R> = SlidingModeController<
    f64,
    NonlinearSurface<f64, Dyn, Dyn>,
    RegularFormModel<f64, Dyn, Dyn, lorenz::LorenzNonlinearity>,
    R,
    Dyn,
    Dyn,
>;
/// Fixed-size Duffing controller (paper's law).
pub type DuffingCtl = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<2>, Const<1>>,
    duffing::DuffingModel<f64>,
    PaperAsta<f64>,
    U2,
    U1,
>;
/// Runtime-sized Duffing controller (paper's law).
pub type DuffingCtlDyn = SlidingModeController<
    f64,
    NonlinearSurface<f64, Dyn, Dyn>,
    RegularFormModel<f64, Dyn, Dyn, duffing::DuffingNonlinearity<f64>>,
    PaperAsta<f64>,
    Dyn,
    Dyn,
>;

/// The paper's Lorenz surface (fixed size).
pub fn lorenz_surface() -> NonlinearSurface<f64, Const<3>, Const<2>> {
    NonlinearSurface::paper_lorenz(LORENZ_Z0).unwrap()
}

/// Lorenz controller with any reaching law (fixed size).
pub fn lorenz_with<R: ReachingLaw<f64>>(law: R) -> LorenzCtl<R> {
    SlidingModeController::new(lorenz_surface(), lorenz::paper_model(), law).unwrap()
}

/// Lorenz controller with any reaching law (runtime size).
pub fn lorenz_dyn_with<R: ReachingLaw<f64>>(law: R) -> LorenzCtlDyn<R> {
    SlidingModeController::new(
        lorenz_surface().to_dyn(),
        lorenz::paper_model::<f64>().to_dyn(),
        law,
    )
    .unwrap()
}

/// The paper's Lorenz controller, eq. (26)–(28) with the Section IV-B gains (fixed size).
pub fn lorenz_paper() -> LorenzCtl<PaperAsta<f64>> {
    lorenz_with(PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap())
}

/// [`lorenz_paper`] with `‖z1‖^α` by `powf` (`NonlinearSurface::with_libm_pow`) instead of
/// square roots: the library on the same algorithmic terms as [`lorenz_baseline`].
pub fn lorenz_paper_libm() -> LorenzCtl<PaperAsta<f64>> {
    SlidingModeController::new(
        lorenz_surface().with_libm_pow(),
        lorenz::paper_model(),
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap()
}

/// The paper's Lorenz controller (runtime size).
pub fn lorenz_paper_dyn() -> LorenzCtlDyn<PaperAsta<f64>> {
    lorenz_dyn_with(PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap())
}

/// The paper's Duffing controller, Section IV-A gains (fixed size).
pub fn duffing_paper() -> DuffingCtl {
    SlidingModeController::new(
        NonlinearSurface::paper_duffing(DUFFING_Z0).unwrap(),
        duffing::paper_model(),
        PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap(),
    )
    .unwrap()
}

/// The paper's Duffing controller (runtime size).
pub fn duffing_paper_dyn() -> DuffingCtlDyn {
    SlidingModeController::new(
        NonlinearSurface::paper_duffing(DUFFING_Z0)
            .unwrap()
            .to_dyn(),
        duffing::paper_model::<f64>().to_dyn(),
        PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap(),
    )
    .unwrap()
}

// --- a generic n = 12, m = 4 system (n − m = 8: a vector z1, exact Jacobian matters) ---

/// `f_i(t, z) = z_i z_{i+4} − 0.1 z_{8+i}³ + 0.5 sin(t)` for i = 0..4.
#[derive(Clone, Copy, Debug, Default)]
pub struct N12Nonlinearity;

impl Nonlinearity<f64> for N12Nonlinearity {
    fn dim(&self) -> usize {
        4
    }
    fn state_dim(&self) -> Option<usize> {
        Some(12)
    }
    fn eval(&self, t: f64, z: &[f64], f: &mut [f64]) {
        let st = 0.5 * t.sin();
        for i in 0..4 {
            let x = z[8 + i];
            f[i] = z[i] * z[i + 4] - 0.1 * x * x * x + st;
        }
    }
}

/// Deterministic pseudo-random numbers in [-1, 1) (a 64-bit LCG; no dependency).
pub struct Lcg(pub u64);
impl Lcg {
    /// Next value in [-1, 1).
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// The n = 12 initial state.
pub fn n12_z0() -> [f64; 12] {
    let mut g = Lcg(7);
    core::array::from_fn(|_| 2.0 * g.next())
}

/// Fixed-size n = 12, m = 4 surface.
pub fn n12_surface() -> NonlinearSurface<f64, Const<12>, Const<4>> {
    let mut g = Lcg(42);
    let ups = SMatrix::<f64, 4, 8>::from_fn(|_, _| g.next());
    let lam = SMatrix::<f64, 4, 8>::from_fn(|_, _| 0.5 * g.next());
    let gam = SMatrix::<f64, 4, 8>::from_fn(|_, _| 0.1 * g.next());
    NonlinearSurface::new(&ups, &lam, &gam, 0.75, InitialState::Z(&n12_z0())).unwrap()
}

/// Fixed-size n = 12, m = 4 nominal model with a non-identity B2.
pub fn n12_model() -> RegularFormModel<f64, U12, U4, N12Nonlinearity> {
    let mut g = Lcg(99);
    let a = SMatrix::<f64, 12, 12>::from_fn(|i, j| if i == j { -1.0 } else { 0.3 * g.next() });
    let b2 = SMatrix::<f64, 4, 4>::from_fn(|i, j| if i == j { 1.5 } else { 0.2 * g.next() });
    RegularFormModel::new(a, b2, N12Nonlinearity).unwrap()
}

/// Fixed-size n = 12, m = 4 controller with the paper's law (Lorenz gains).
pub type N12Ctl = SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<12>, Const<4>>,
    RegularFormModel<f64, U12, U4, N12Nonlinearity>,
    PaperAsta<f64>,
    U12,
    U4,
>;
/// Runtime-sized n = 12, m = 4 controller.
pub type N12CtlDyn = SlidingModeController<
    f64,
    NonlinearSurface<f64, Dyn, Dyn>,
    RegularFormModel<f64, Dyn, Dyn, N12Nonlinearity>,
    PaperAsta<f64>,
    Dyn,
    Dyn,
>;

/// The n = 12 controller (fixed size).
pub fn n12_paper() -> N12Ctl {
    SlidingModeController::new(
        n12_surface(),
        n12_model(),
        PaperAsta::new(4, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap()
}

/// The n = 12 controller (runtime size).
pub fn n12_paper_dyn() -> N12CtlDyn {
    SlidingModeController::new(
        n12_surface().to_dyn(),
        n12_model().to_dyn(),
        PaperAsta::new(4, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap()
}

/// A representative n = 12 point `(t, z, w)` (w = [σ (4); κ̂]).
pub fn n12_point() -> (f64, [f64; 12], [f64; 5]) {
    let mut g = Lcg(3);
    (
        0.1,
        core::array::from_fn(|_| g.next()),
        [0.01, -0.02, 0.03, 0.0, 1.1],
    )
}

/// One evaluation of any controller into caller-owned buffers (the unit the benchmarks time).
#[inline(always)]
pub fn step<C: Controller<f64>>(
    c: &mut C,
    t: f64,
    z: &[f64],
    w: &[f64],
    u: &mut [f64],
    s: &mut [f64],
    dw: &mut [f64],
) {
    c.compute(t, z, w, ControlOutput { u, s, dw });
}

// --- the hand-written baseline ---

/// The paper's Lorenz law, eq. (26)–(28), written out by hand for this one system: plain scalar
/// `f64`, no traits, no generics, no loops, the numbers of Section IV-B inlined. This is what a
/// user would write without the library; the benchmark shows the library's cost as a ratio.
///
/// Lorenz (eq. 41–42): a = 8, b = 60, c = 10/3; `Q = [[1.05, 1, 0], [−0.25, 0, 1]]`,
/// Λ = [0.1; 1], Γ = [0.02; 0.2], α = 0.75, `‖z1(0)‖ = 2`; `k1 = 2.1, k2 = 0.2, k3 = 10,
/// δ = 0.15`; `QB* = I` so `u = −(ṡ_drift + r)` and `‖QB*‖ = 1`.
#[inline(never)]
pub fn lorenz_baseline(t: f64, z: &[f64; 3], w: &[f64; 3]) -> ([f64; 2], [f64; 2], [f64; 3]) {
    lorenz_baseline_body(t, z, w, 2.0, |r| r.powf(-0.25), |r| r.powf(0.75))
}

/// [`lorenz_baseline`] with `|z1|^(α−1) = |z1|^(−1/4)` written as `1/√√|z1|` and `|z1|^α` as
/// `√|z1| √√|z1|` instead of `powf`: the hand-written counterpart of the library's square-root evaluation of dyadic
/// exponents (`smc_core::FractionalPower`), so that the abstraction cost can also be compared on
/// equal algorithmic terms.
#[inline(never)]
pub fn lorenz_baseline_sqrt(t: f64, z: &[f64; 3], w: &[f64; 3]) -> ([f64; 2], [f64; 2], [f64; 3]) {
    lorenz_baseline_body(
        t,
        z,
        w,
        2.0,
        |r| 1.0 / r.sqrt().sqrt(),
        |r| r.sqrt() * r.sqrt().sqrt(),
    )
}

/// The body of the two baselines; `c0 = ‖z1(0)‖` (the surface's Γ c0 term, eq. 9: 2 for the
/// paper's z(0)), `pow_am1(r) = r^(α−1)` for `r = |z1| > ε`, `pow_a(r) = r^α` for `0 < r ≤ ε`.
#[inline(always)]
fn lorenz_baseline_body(
    _t: f64,
    z: &[f64; 3],
    w: &[f64; 3],
    c0: f64,
    pow_am1: impl Fn(f64) -> f64,
    pow_a: impl Fn(f64) -> f64,
) -> ([f64; 2], [f64; 2], [f64; 3]) {
    const A: f64 = 8.0;
    const B: f64 = 60.0;
    const C: f64 = 10.0 / 3.0;
    const ALPHA: f64 = 0.75;
    const EPS: f64 = 1e-6;
    let (z1, z2, z3) = (z[0], z[1], z[2]);
    // drift a = A* z + B* f(z), f = [−z1 z3, z1 z2]
    let a1 = -A * z1 + A * z2;
    let a2 = B * z1 - z2 - z1 * z3;
    let a3 = -C * z3 + z1 * z2;
    // s = Υ z1 + z2 + (Λ|z1|^(α−1) + Γ c0) z1  (eq. 9)
    let r = z1.abs();
    // one powf on the common path: p = |z1|^(α−1) (regularised below ε), ψ = |z1|^α sgn z1
    let (p, psi) = if r > EPS {
        let p = pow_am1(r);
        (p, p * z1)
    } else if r > 0.0 {
        (EPS.powf(ALPHA - 1.0), pow_a(r) * z1.signum())
    } else {
        (EPS.powf(ALPHA - 1.0), 0.0)
    };
    let s1 = (1.05 + 0.02 * c0) * z1 + z2 + 0.1 * psi;
    let s2 = (-0.25 + 0.2 * c0) * z1 + z3 + 1.0 * psi;
    // ṡ along the drift: (Υ + Γc0) a1 + a2 + Λ α|z1|^(α−1) a1
    let d1 = (1.05 + 0.02 * c0) * a1 + a2 + 0.1 * ALPHA * p * a1;
    let d2 = (-0.25 + 0.2 * c0) * a1 + a3 + 1.0 * ALPHA * p * a1;
    // reaching law r = (k1 + κ̂) ‖s‖^(-1/2) s + k3 s − σ; σ̇ = −k2 s/‖s‖; κ̂̇ = ‖s‖^½/(2δ)
    let ns = (s1 * s1 + s2 * s2).sqrt();
    let (h, e, sq) = if ns > 0.0 {
        let sq = ns.sqrt();
        (1.0 / sq, 1.0 / ns, sq)
    } else {
        (0.0, 0.0, 0.0)
    };
    let g = 2.1 + w[2];
    let r1 = g * h * s1 + 10.0 * s1 - w[0];
    let r2 = g * h * s2 + 10.0 * s2 - w[1];
    (
        [-(d1 + r1), -(d2 + r2)],
        [s1, s2],
        [-0.2 * e * s1, -0.2 * e * s2, sq / (2.0 * 0.15)],
    )
}

/// The Lorenz nominal model (eq. 42) written by a user as a plain [`smc::core::NominalModel`]
/// (straight-line drift), to separate the controller's abstraction cost from smc-plant's
/// generic `RegularFormModel::drift`.
#[derive(Clone, Copy, Debug, Default)]
pub struct HandLorenzModel;

impl smc::core::NominalModel<f64> for HandLorenzModel {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    #[inline]
    fn drift(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        let (z1, z2, z3) = (z[0], z[1], z[2]);
        out[0] = -8.0 * z1 + 8.0 * z2;
        out[1] = 60.0 * z1 - z2 - z1 * z3;
        out[2] = -(10.0 / 3.0) * z3 + z1 * z2;
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    }
}

impl smc::core::ModelDims for HandLorenzModel {
    type N = U3;
    type M = U2;
    fn dims(&self) -> (U3, U2) {
        (U3, U2)
    }
}

/// The paper's Lorenz controller (fixed size) over the user-written [`HandLorenzModel`].
pub fn lorenz_paper_handmodel() -> SlidingModeController<
    f64,
    NonlinearSurface<f64, Const<3>, Const<2>>,
    HandLorenzModel,
    PaperAsta<f64>,
    U3,
    U2,
> {
    SlidingModeController::new(
        lorenz_surface(),
        HandLorenzModel,
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap()
}

// --- the hand-written closed loop (the floor for the NumPy comparison) ---

/// One right-hand side of the paper's Lorenz closed loop written out by hand: state
/// `y = [z1, z2, z3, σ1, σ2, κ̂]`, truth plant eq. (41) with the paper's uncertainty
/// `d = ‖s‖^½ φ(t, z) + G u` (`smc::plant::systems::lorenz` module docs), law
/// [`lorenz_baseline`]. Plain `f64`, no traits, no generics: the cheapest Rust a user could
/// write for this loop (libm `pow`, `sin`, `cos` and three `sqrt` per call).
#[inline(always)]
pub fn lorenz_loop_rhs_baseline(t: f64, y: &[f64; 6]) -> [f64; 6] {
    lorenz_loop_rhs_with(t, y, lorenz_baseline)
}

/// [`lorenz_loop_rhs_baseline`] with the controller `law` (one of the two baselines).
#[inline(always)]
fn lorenz_loop_rhs_with(t: f64, y: &[f64; 6], law: BaselineLaw) -> [f64; 6] {
    let z = [y[0], y[1], y[2]];
    let (u, s, dw) = law(t, &z, &[y[3], y[4], y[5]]);
    let dz = lorenz_truth_baseline(t, &z, &u, &s);
    [dz[0], dz[1], dz[2], dw[0], dw[1], dw[2]]
}

/// The paper's Lorenz truth plant written out by hand (eq. 41 with the uncertainty φ(t, z)
/// ‖s‖^½ + G u): `ż` from z, the applied u and the sliding variable s.
#[inline(always)]
fn lorenz_truth_baseline(t: f64, z: &[f64; 3], u: &[f64; 2], s: &[f64; 2]) -> [f64; 3] {
    let (z1, z2, z3) = (z[0], z[1], z[2]);
    let k = (s[0] * s[0] + s[1] * s[1]).sqrt().sqrt(); // ‖s‖^½
    let s2t = (2.0 * t).sin();
    let h = 0.5 * z1 * z1;
    let phi0 = h + s2t * z1 + 0.2 * z2 + z3 + t / 6.0 + s2t * s2t;
    let phi1 = h + 0.3 * z1.cos() + 0.5 * z2 * z3;
    let d0 = k * phi0 + 0.1 * u[0] + 0.5 * u[1];
    let d1 = k * phi1 + 0.7 * u[1];
    [
        -8.0 * z1 + 8.0 * z2,
        60.0 * z1 - z2 - z1 * z3 + u[0] + d0,
        -(10.0 / 3.0) * z3 + z1 * z2 + u[1] + d1,
    ]
}

/// The paper's Lorenz truth plant (eq. 41 with its uncertainty) written by a user as a plain
/// [`smc::core::Plant`] (straight-line, the arithmetic of [`lorenz_loop_rhs_baseline`]), to
/// separate smc-plant's generic `UncertainPlant` cost in the closed loop.
#[derive(Clone, Copy, Debug, Default)]
pub struct HandLorenzPlant;

impl smc::core::Plant<f64> for HandLorenzPlant {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    #[inline]
    fn rhs(&mut self, t: f64, z: &[f64], input: smc::core::PlantInput<'_, f64>, dz: &mut [f64]) {
        let d = lorenz_truth_baseline(
            t,
            &[z[0], z[1], z[2]],
            &[input.u[0], input.u[1]],
            &[input.s[0], input.s[1]],
        );
        dz[..3].copy_from_slice(&d);
    }
}

/// One classical RK4 step of [`lorenz_loop_rhs_baseline`] over a stack array (4 RHS).
#[inline(never)]
pub fn rk4_baseline_step(t: f64, y: &mut [f64; 6], h: f64) {
    rk4_baseline_step_with(t, y, h, lorenz_baseline)
}

/// [`rk4_baseline_step`] over [`lorenz_baseline_sqrt`] (`1/√√|z1|` instead of `powf`).
#[inline(never)]
pub fn rk4_baseline_sqrt_step(t: f64, y: &mut [f64; 6], h: f64) {
    rk4_baseline_step_with(t, y, h, lorenz_baseline_sqrt)
}

/// [`rk4_baseline_step`] from any initial state: `c0 = ‖z1(0)‖ = |z0[0]|` is a run-time value
/// (the surface's Γ c0 term, eq. 9), for a batch of hand-written runs over drawn z(0) (the
/// `powf` law, as a user would write it).
#[inline(never)]
pub fn rk4_baseline_step_c0(t: f64, y: &mut [f64; 6], h: f64, c0: f64) {
    let rhs = |t: f64, y: &[f64; 6]| -> [f64; 6] {
        let z = [y[0], y[1], y[2]];
        let (u, s, dw) = lorenz_baseline_body(
            t,
            &z,
            &[y[3], y[4], y[5]],
            c0,
            |r| r.powf(-0.25),
            |r| r.powf(0.75),
        );
        let dz = lorenz_truth_baseline(t, &z, &u, &s);
        [dz[0], dz[1], dz[2], dw[0], dw[1], dw[2]]
    };
    let add = |y: &[f64; 6], k: &[f64; 6], c: f64| core::array::from_fn(|i| y[i] + c * k[i]);
    let k1 = rhs(t, y);
    let k2 = rhs(t + 0.5 * h, &add(y, &k1, 0.5 * h));
    let k3 = rhs(t + 0.5 * h, &add(y, &k2, 0.5 * h));
    let k4 = rhs(t + h, &add(y, &k3, h));
    let w = h / 6.0;
    for i in 0..6 {
        y[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// One of the two hand-written Lorenz laws.
pub type BaselineLaw = fn(f64, &[f64; 3], &[f64; 3]) -> ([f64; 2], [f64; 2], [f64; 3]);

#[inline(always)]
fn rk4_baseline_step_with(t: f64, y: &mut [f64; 6], h: f64, law: BaselineLaw) {
    let add = |y: &[f64; 6], k: &[f64; 6], c: f64| core::array::from_fn(|i| y[i] + c * k[i]);
    let k1 = lorenz_loop_rhs_with(t, y, law);
    let k2 = lorenz_loop_rhs_with(t + 0.5 * h, &add(y, &k1, 0.5 * h), law);
    let k3 = lorenz_loop_rhs_with(t + 0.5 * h, &add(y, &k2, 0.5 * h), law);
    let k4 = lorenz_loop_rhs_with(t + h, &add(y, &k3, h), law);
    let w = h / 6.0;
    for i in 0..6 {
        y[i] += w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

/// Trajectories of the lanes benchmarks (`benches/lanes.rs`, the `lanes_*` kernels of
/// `benches/icount.rs`).
pub const LANES_N: usize = 1024;
/// RK4 step of the lanes benchmarks.
pub const LANES_H: f64 = 1e-4;

/// The lanes benchmarks' initial states: `LANES_N` random points of [−5, 5)³.
pub fn lanes_initial_states() -> Vec<[f64; 3]> {
    let mut g = Lcg(2026);
    (0..LANES_N)
        .map(|_| [5.0 * g.next(), 5.0 * g.next(), 5.0 * g.next()])
        .collect()
}

/// The paper's Lorenz design for `smc::batch` (Section IV-B, eq. 9, 26–28, 41–42).
pub fn lanes_design() -> smc::batch::Design {
    use smc::batch::{Design, LawParams, PlantParams, SurfaceParams};
    Design {
        nominal: PlantParams::lorenz(&lorenz::LorenzParams::default()),
        surface: SurfaceParams {
            upsilon: vec![1.05, -0.25],
            lambda: vec![0.1, 1.0],
            gamma: vec![0.02, 0.2],
            alpha: 0.75,
            epsilon: smc::surface::DEFAULT_EPSILON,
            jacobian: smc::surface::JacobianForm::Exact,
        },
        law: LawParams {
            gains: smc::control::PaperAstaGains::LORENZ,
            safeguards: smc::control::AdaptationSafeguards::default(),
            qb_norm: 1.0,
            qb_inverse: None,
        },
    }
}

/// One trajectory per initial state, each with its own ‖z1(0)‖ and the paper's uncertainty.
pub fn lanes_trajectories(z0: &[[f64; 3]]) -> Vec<smc::batch::Trajectory> {
    use smc::batch::{PlantParams, Trajectory, Uncertainty};
    z0.iter()
        .map(|z| Trajectory {
            z0: z.to_vec(),
            z1_initial_norm: z[0].abs(),
            truth: PlantParams::lorenz(&lorenz::LorenzParams::default()),
            uncertainty: Uncertainty::Lorenz(lorenz::LorenzUncertaintyParams::default()),
            time_scale: None,
        })
        .collect()
}

/// `steps` RK4 steps of `LANES_H`, metrics at every 10th step.
pub fn lanes_horizon(steps: usize) -> smc::batch::Horizon {
    smc::batch::Horizon {
        t0: 0.0,
        t_final: steps as f64 * LANES_H,
        dt_out: 10.0 * LANES_H,
        h: LANES_H,
        divergence_bound: 1e6,
        reach_eps: 1e-2,
        extra_eps: vec![1e-2],
    }
}
