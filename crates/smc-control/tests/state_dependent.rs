//! A state-dependent input gain `B*(t, z) = [0; B2(t, z)]` (issue 14): the controller forms
//! `QB*(t, z) = B2(t, z)`, its inverse and `‖QB*(t, z)‖` per evaluation.
//!
//! For random regular-form plants (m ∈ {1,2,3}, n − m ∈ {1,2}) with
//! `B2(t, z) = B2⁰ diag(1 + 0.4 sin(g_iᵀz + t))` and random states, σ, κ̂, gains and a
//! disturbance with ‖d‖ ≤ κ‖s‖^(1/2) (eq. 25), u from `compute` is applied to the true plant
//! `ż = A*z + B*(t, z)(f + u + d)` and
//! * eq. (32) with the state-dependent gain, to 1e-9 relative:
//!   ṡ = −(k1 + ‖B2(t,z)‖κ̂)‖s‖^(−1/2)s − k3 s + σ + B2(t, z) d; and
//!   κ̂̇ = ‖B2(t, z)‖‖s‖^(1/2)/(2δ) (eq. 28 with the current norm);
//! * Theorem 2, eq. (38): V̇2 ≤ −(k1‖s‖^(1/2) + k3‖s‖)/2, and its margin is exactly
//!   ½(‖B2ᵀŝ‖ − ‖B2‖)κ‖s‖^(1/2) for the worst-case direction (the per-step ‖QB*(t, z)‖ of the
//!   law is what makes the bound hold pointwise);
//! * a singular or ill-conditioned `B2(t, z)` is a [`ControllerFault`] with σ_min, not a NaN
//!   passed on silently.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, Dyn};
use proptest::prelude::*;
use smc_control::{ControllerOptions, PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::{ControlOutput, Controller, ControllerFault, NominalModel, SlidingSurface};

/// `ż = A* z + B*(t, z) f(t, z)` with `B2(t, z) = B2⁰ diag(1 + 0.4 sin(g_iᵀz + t))`.
#[derive(Clone, Debug)]
struct VaryingModel {
    base: RegularModel,
    g: DMatrix<f64>, // m×n
}

impl VaryingModel {
    fn b_star(&self, t: f64, z: &[f64]) -> DMatrix<f64> {
        let zv = DVector::from_column_slice(z);
        let y = &self.g * zv;
        let mut b = self.base.b.clone();
        for j in 0..b.ncols() {
            let c = 1.0 + 0.4 * (y[j] + t).sin();
            for i in 0..b.nrows() {
                b[(i, j)] *= c;
            }
        }
        b
    }
    fn b2(&self, t: f64, z: &[f64]) -> DMatrix<f64> {
        let b = self.b_star(t, z);
        let (n, m) = b.shape();
        b.rows(n - m, m).into_owned()
    }
    fn true_rhs(&self, t: f64, z: &[f64], u: &[f64], d: &[f64]) -> DVector<f64> {
        let zv = DVector::from_column_slice(z);
        let v = self.base.f(t, z) + DVector::from_column_slice(u) + DVector::from_column_slice(d);
        &self.base.a * zv + self.b_star(t, z) * v
    }
}

impl smc_core::ModelDims for VaryingModel {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        self.base.dims()
    }
}

impl NominalModel<f64> for VaryingModel {
    fn state_dim(&self) -> usize {
        self.base.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.base.input_dim()
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let zv = DVector::from_column_slice(z);
        let r = &self.base.a * zv + self.b_star(t, z) * self.base.f(t, z);
        out.copy_from_slice(r.as_slice());
    }
    fn input_matrix(&self, out: &mut [f64]) {
        self.base.input_matrix(out)
    }
    fn input_matrix_at(&self, t: f64, z: &[f64], out: &mut [f64]) {
        out.copy_from_slice(self.b_star(t, z).as_slice());
    }
    fn constant_input(&self) -> bool {
        false
    }
}

#[derive(Clone, Debug)]
struct Draw {
    case: Case,
    g: Vec<f64>,
    sigma: Vec<f64>,
    kappa_hat: f64,
    kappa: f64,
    gains: PaperAstaGains,
    ddir: Vec<f64>,
    theta: f64,
    t: f64,
}

fn draw() -> impl Strategy<Value = Draw> {
    (1usize..=3, 1usize..=2).prop_flat_map(|(m, p)| {
        (
            case(m, p),
            prop::collection::vec(-1.0f64..1.0, m * (m + p)),
            prop::collection::vec(-5.0f64..5.0, m),
            0.0f64..5.0,
            0.01f64..5.0,
            (0.1f64..20.0, 0.05f64..5.0, 0.05f64..10.0, 0.05f64..2.0),
            prop::collection::vec(-1.0f64..1.0, m),
            0.0f64..=1.0,
            0.0f64..10.0,
        )
            .prop_map(
                |(case, g, sigma, kappa_hat, kappa, (k1, k2, k3, delta), ddir, theta, t)| Draw {
                    case,
                    g,
                    sigma,
                    kappa_hat,
                    kappa,
                    gains: PaperAstaGains {
                        k1,
                        k2,
                        k3,
                        delta,
                        kappa_hat0: 1.0,
                    },
                    ddir,
                    theta,
                    t,
                },
            )
    })
}

fn model(d: &Draw) -> VaryingModel {
    let m = d.sigma.len();
    let n = d.case.z.len();
    VaryingModel {
        base: d.case.model.clone(),
        g: DMatrix::from_column_slice(m, n, &d.g),
    }
}

type Ctl = SlidingModeController<f64, PaperSurface, VaryingModel, PaperAsta<f64>, Dyn, Dyn>;

fn build(d: &Draw) -> Ctl {
    let law = PaperAsta::new(d.sigma.len(), d.gains).unwrap();
    SlidingModeController::new(d.case.surface.clone(), model(d), law).unwrap()
}

struct Eval {
    s: Vec<f64>,
    sdot: Vec<f64>,
    dw: Vec<f64>,
    /// B2(t, z), computed here independently of the controller.
    b2: DMatrix<f64>,
    /// ‖B2(t, z)‖₂ by nalgebra's SVD.
    b2_norm: f64,
}

/// Evaluates the loop at the draw's point with disturbance `dist(s, B2, ‖B2‖)`.
fn eval(d: &Draw, dist: impl Fn(&[f64], &DMatrix<f64>, f64) -> Vec<f64>) -> (Eval, Vec<f64>) {
    let mut ctl = build(d);
    let vm = model(d);
    let m = d.sigma.len();
    let z = &d.case.z;
    let mut w = d.sigma.clone();
    w.push(d.kappa_hat);
    let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; m + 1]);
    // evaluate once elsewhere first: nothing of that evaluation may leak into this one
    let z_other: Vec<f64> = z.iter().map(|x| 0.5 * x + 0.1).collect();
    for zz in [&z_other, z] {
        ctl.compute(
            d.t,
            zz,
            &w,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        assert!(ctl.fault().is_none(), "{:?}", ctl.fault());
    }
    let b2 = vm.b2(d.t, z);
    let b2_norm = b2.clone().singular_values().max();
    assert!((ctl.qb_norm() - b2_norm).abs() <= 1e-12 * b2_norm);
    assert!((ctl.qb() - &b2).abs().max() <= 1e-15 * b2.abs().max());
    let dvec = dist(&s, &b2, b2_norm);
    let zdot = vm.true_rhs(d.t, z, &u, &dvec);
    let (mut s2, mut sdot) = (vec![0.0; m], vec![0.0; m]);
    d.case
        .surface
        .value_and_rate(z, zdot.as_slice(), &mut s2, &mut sdot);
    assert_eq!(s, s2);
    (
        Eval {
            s,
            sdot,
            dw,
            b2,
            b2_norm,
        },
        dvec,
    )
}

fn random_disturbance(d: &Draw) -> impl Fn(&[f64], &DMatrix<f64>, f64) -> Vec<f64> + '_ {
    move |s, _, _| {
        let nd = norm(&d.ddir);
        if nd == 0.0 {
            return vec![0.0; s.len()];
        }
        let bound = d.kappa * norm(s).sqrt();
        d.ddir.iter().map(|x| x / nd * d.theta * bound).collect()
    }
}

/// `d = c B2ᵀŝ/‖B2ᵀŝ‖`, the direction maximising ŝᵀB2 d for ‖d‖ = c.
fn aligned(s: &[f64], b2: &DMatrix<f64>, c: f64) -> Vec<f64> {
    let g = b2.transpose() * (DVector::from_column_slice(s) / norm(s));
    (g.clone() / g.norm() * c).as_slice().to_vec()
}

/// (V̇2, bound of eq. 38, scale) for V2 = ½‖s‖ + ‖σ‖²/(4k2) + ½δ(κ − κ̂)².
fn vdot2(d: &Draw, e: &Eval) -> (f64, f64, f64) {
    let m = d.sigma.len();
    let ns = norm(&e.s);
    let t1 = 0.5 * dot(&e.s, &e.sdot) / ns;
    let t2 = dot(&d.sigma, &e.dw[..m]) / (2.0 * d.gains.k2);
    let t3 = -d.gains.delta * (d.kappa - d.kappa_hat) * e.dw[m];
    let bound = -(d.gains.k1 * ns.sqrt() + d.gains.k3 * ns) / 2.0;
    (
        t1 + t2 + t3,
        bound,
        t1.abs() + t2.abs() + t3.abs() + bound.abs(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// eq. (32) with B2(t, z): ṡ = −r + B2(t, z) d, and eq. (27)–(28) with ‖B2(t, z)‖.
    #[test]
    fn closed_loop_sdot_eq32_state_dependent(d in draw()) {
        let (e, dist) = eval(&d, random_disturbance(&d));
        let m = d.sigma.len();
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-9);
        let g = d.gains.k1 + e.b2_norm * d.kappa_hat;
        let b2d = &e.b2 * DVector::from_column_slice(&dist);
        let want: Vec<f64> = (0..m)
            .map(|i| -g * e.s[i] / ns.sqrt() - d.gains.k3 * e.s[i] + d.sigma[i] + b2d[i])
            .collect();
        let scale = want.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let drift = e.sdot.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for i in 0..m {
            let tol = 1e-9 * (1.0 + scale + drift);
            prop_assert!((e.sdot[i] - want[i]).abs() <= tol, "i = {i}: {} vs {}", e.sdot[i], want[i]);
        }
        for i in 0..m {
            prop_assert!((e.dw[i] + d.gains.k2 * e.s[i] / ns).abs() <= 1e-12 * d.gains.k2);
        }
        let rate = e.b2_norm * ns.sqrt() / (2.0 * d.gains.delta);
        prop_assert!((e.dw[m] - rate).abs() <= 1e-12 * rate.max(1.0));
    }

    /// Theorem 2, eq. (38), with B2(t, z) and ‖d‖ ≤ κ‖s‖^(1/2).
    #[test]
    fn lyapunov_decrease_eq38_state_dependent(d in draw()) {
        let (e, dist) = eval(&d, random_disturbance(&d));
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-6);
        prop_assert!(norm(&dist) <= d.kappa * ns.sqrt() * (1.0 + 1e-12));
        let (v, bound, scale) = vdot2(&d, &e);
        prop_assert!(v <= bound + 1e-9 * scale, "V2dot = {v}, bound = {bound}, scale = {scale}");
    }

    /// eq. (38) is tight with B2(t, z): worst-case margin ½(‖B2ᵀŝ‖ − ‖B2‖)κ‖s‖^(1/2) ≤ 0, and a
    /// 1.5× oversized disturbance along the top direction violates the bound.
    #[test]
    fn eq38_margin_is_exact_state_dependent(d in draw()) {
        let (e, _) = eval(&d, |s, b2, _| aligned(s, b2, d.kappa * norm(s).sqrt()));
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-6);
        let (v, bound, scale) = vdot2(&d, &e);
        let g = (e.b2.transpose() * (DVector::from_column_slice(&e.s) / ns)).norm();
        let expected = 0.5 * (g - e.b2_norm) * d.kappa * ns.sqrt();
        prop_assert!(((v - bound) - expected).abs() <= 1e-9 * scale);
        let (e2, _) = eval(&d, |s, b2, bn| {
            let g = (b2.transpose() * (DVector::from_column_slice(s) / norm(s))).norm();
            aligned(s, b2, 1.5 * bn * d.kappa * norm(s).sqrt() / g)
        });
        let (v2, bound2, _) = vdot2(&d, &e2);
        prop_assert!(v2 > bound2);
    }

    /// The controller's σ_max/σ_min (one-sided Jacobi) agree with nalgebra's SVD.
    #[test]
    fn per_step_conditioning_matches_svd(d in draw()) {
        let (e, _) = eval(&d, |s, _, _| vec![0.0; s.len()]);
        let ctl = {
            let mut c = build(&d);
            let m = d.sigma.len();
            let mut w = d.sigma.clone();
            w.push(d.kappa_hat);
            let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; m + 1]);
            c.compute(d.t, &d.case.z, &w, ControlOutput { u: &mut u, s: &mut s, dw: &mut dw });
            c
        };
        let sv = e.b2.clone().singular_values();
        let cond = sv.max() / sv.min();
        prop_assert!((ctl.qb_condition() - cond).abs() <= 1e-10 * cond);
        let inv = e.b2.clone().try_inverse().unwrap();
        prop_assert!((ctl.qb_inverse() - &inv).abs().max() <= 1e-11 * inv.abs().max() * cond);
    }
}

/// `n = 2, m = 1`, `B2(z) = 1 − z1` (singular on z1 = 1); and `n = 3, m = 2` with
/// `B2(z) = [[1, z1], [1, 1]]` (singular on z1 = 1).
#[derive(Clone, Debug)]
struct Singular {
    m: usize,
}

impl smc_core::ModelDims for Singular {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        (Dyn(self.m + 1), Dyn(self.m))
    }
}

impl NominalModel<f64> for Singular {
    fn state_dim(&self) -> usize {
        self.m + 1
    }
    fn input_dim(&self) -> usize {
        self.m
    }
    fn drift(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        out.fill(0.0);
        out[0] = z[1];
    }
    fn input_matrix(&self, out: &mut [f64]) {
        self.input_matrix_at(0.0, &[0.0; 3][..self.m + 1], out)
    }
    fn input_matrix_at(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        if self.m == 1 {
            out.copy_from_slice(&[0.0, 1.0 - z[0]]);
        } else {
            out.copy_from_slice(&[0.0, 1.0, 1.0, 0.0, z[0], 1.0]);
        }
    }
    fn constant_input(&self) -> bool {
        false
    }
}

fn singular_controller(
    m: usize,
    options: ControllerOptions,
) -> SlidingModeController<f64, PaperSurface, Singular, PaperAsta<f64>, Dyn, Dyn> {
    let p = 1;
    let ups = DMatrix::from_element(m, p, 1.0);
    let lam = DMatrix::from_element(m, p, 0.5);
    let gam = DMatrix::from_element(m, p, 0.1);
    let surface = PaperSurface::new(
        &ups,
        &lam,
        &gam,
        0.7,
        smc_surface::InitialState::Z1Norm(1.0),
    )
    .unwrap();
    let law = PaperAsta::new(m, PaperAstaGains::DUFFING).unwrap();
    SlidingModeController::with_options(surface, Singular { m }, law, options).unwrap()
}

fn run_at(c: &mut impl Controller<f64>, z: &[f64]) -> Vec<f64> {
    let m = c.input_dim();
    let w = vec![0.5; c.memory_dim()];
    let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; m + 1]);
    c.compute(
        0.3,
        z,
        &w,
        ControlOutput {
            u: &mut u,
            s: &mut s,
            dw: &mut dw,
        },
    );
    u
}

#[test]
fn singular_b2_is_a_fault_naming_sigma_min() {
    // m = 2: cond₂ grows without bound towards z1 = 1
    let mut c = singular_controller(2, ControllerOptions::default());
    assert!(!c.input_gain_is_constant());
    let u = run_at(&mut c, &[0.2, 0.1, -0.3]);
    assert!(u.iter().all(|x| x.is_finite()) && c.fault().is_none());
    let u = run_at(&mut c, &[1.0, 0.1, -0.3]);
    assert!(u.iter().all(|x| x.is_nan()));
    match c.fault() {
        Some(ControllerFault::IllConditioned {
            condition,
            sigma_min,
            ..
        }) => {
            assert!(sigma_min <= 1e-15, "σ_min = {sigma_min}");
            assert!(condition > 1e8);
        }
        other => panic!("expected IllConditioned, got {other:?}"),
    }
    let msg = c.fault().unwrap().to_string();
    assert!(msg.contains("σ_min"), "{msg}");
    // nearly singular: cond₂ ≈ 4/|1 − z1| beyond 1e8
    run_at(&mut c, &[1.0 - 1e-9, 0.1, -0.3]);
    assert!(matches!(
        c.fault(),
        Some(ControllerFault::IllConditioned { .. })
    ));
    // back to a regular point: the fault clears, qb() is of the latest valid evaluation
    let u = run_at(&mut c, &[-0.5, 0.1, -0.3]);
    assert!(u.iter().all(|x| x.is_finite()) && c.fault().is_none());
    assert_eq!(c.qb()[(0, 1)], -0.5);

    // m = 1: cond₂ is always 1; the σ_min floor catches a fading gain
    let floor = ControllerOptions {
        min_singular_value: 0.1,
        ..ControllerOptions::default()
    };
    let mut c1 = singular_controller(1, floor);
    run_at(&mut c1, &[0.85, 1.0]);
    assert!(c1.fault().is_none());
    assert!((c1.qb_norm() - 0.15).abs() < 1e-15);
    run_at(&mut c1, &[0.95, 1.0]);
    match c1.fault() {
        Some(ControllerFault::IllConditioned {
            sigma_min,
            sigma_floor,
            ..
        }) => {
            assert!((sigma_min - 0.05).abs() < 1e-12);
            assert_eq!(sigma_floor, 0.1);
        }
        other => panic!("expected IllConditioned, got {other:?}"),
    }
    // exactly singular without a floor
    let mut c0 = singular_controller(1, ControllerOptions::default());
    run_at(&mut c0, &[1.0, 1.0]);
    assert!(matches!(
        c0.fault(),
        Some(ControllerFault::IllConditioned { sigma_min, .. }) if sigma_min == 0.0
    ));
}

/// A model whose B*(t, z) leaves the regular form (a z1 row becomes nonzero) or is NaN.
#[derive(Clone, Debug)]
struct Leaky;

impl smc_core::ModelDims for Leaky {
    type N = Dyn;
    type M = Dyn;
    fn dims(&self) -> (Dyn, Dyn) {
        (Dyn(2), Dyn(1))
    }
}

impl NominalModel<f64> for Leaky {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, _t: f64, z: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&[z[1], 0.0]);
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0]);
    }
    fn input_matrix_at(&self, t: f64, z: &[f64], out: &mut [f64]) {
        out.copy_from_slice(&[
            if z[0] > 1.0 { 1e-3 } else { 0.0 },
            if t > 5.0 { f64::NAN } else { 1.0 },
        ]);
    }
    fn constant_input(&self) -> bool {
        false
    }
}

#[test]
fn regular_form_and_finiteness_are_checked_per_evaluation() {
    let surface = PaperSurface::new(
        &DMatrix::from_element(1, 1, 1.0),
        &DMatrix::from_element(1, 1, 0.5),
        &DMatrix::from_element(1, 1, 0.1),
        0.7,
        smc_surface::InitialState::Z1Norm(1.0),
    )
    .unwrap();
    let law = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
    let mut c = SlidingModeController::new(surface, Leaky, law).unwrap();
    let (mut u, mut s, mut dw) = ([0.0], [0.0], [0.0; 2]);
    let mut at = |c: &mut SlidingModeController<_, _, _, _, Dyn, Dyn>, t: f64, z: [f64; 2]| {
        c.compute(
            t,
            &z,
            &[0.1, 1.0],
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        c.fault()
    };
    assert_eq!(at(&mut c, 0.0, [0.5, 0.0]), None);
    assert!(matches!(
        at(&mut c, 0.0, [1.5, 0.0]),
        Some(ControllerFault::NotRegularForm { row: 0, col: 0, .. })
    ));
    assert!(matches!(
        at(&mut c, 6.0, [0.5, 0.0]),
        Some(ControllerFault::NonFiniteInputMatrix { row: 1, col: 0, .. })
    ));
}
