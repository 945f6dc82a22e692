//! Theorem 2 of the paper, eq. (32)–(38), checked on the controller's own output.
//!
//! For random regular-form plants (m ∈ {1,2,3}, n − m ∈ {1,2}), random states with s ≠ 0,
//! random σ, κ̂ ≥ 0, κ > 0, gains and a disturbance with ‖d‖ ≤ κ‖s‖^(1/2) (eq. 25): take u from
//! `compute`, apply it to the true plant ż = A*z + B*(f + u + d), get ṡ from the surface's own
//! `value_and_rate` with that ż, and check
//! * eq. (32): ṡ = −(k1 + ‖QB*‖κ̂)‖s‖^(−1/2)s − k3 s + σ + QB* d;
//! * eq. (38): V̇2 ≤ −(k1‖s‖^(1/2) + k3‖s‖)/2 for V2 = ½‖s‖ + ‖σ‖²/(4k2) + ½δ(κ − κ̂)²,
//!   V̇2 = ½ŝᵀṡ + σᵀσ̇/(2k2) − δ(κ − κ̂)κ̂̇ with σ̇, κ̂̇ from the controller's ẇ.
//!
//! The loop is evaluated with the public `smc_control::sliding_rate` and V̇2 with the public
//! `smc_control::Theorem2Lyapunov`; the rate is checked against a central difference of V2.
//!
//! The proof's ξ1 is written as a scalar; for vector s, d/dt ½‖s‖ = ½ŝᵀṡ, which is what we use.

mod common;

use common::*;
use nalgebra::{DMatrix, DVector, Dyn};
use proptest::prelude::*;
use smc_control::{
    sliding_rate, PaperAsta, PaperAstaGains, SlidingModeController, Theorem2Lyapunov,
};
use smc_core::{Plant, PlantInput, SlidingSurface};

#[derive(Clone, Debug)]
struct Draw {
    case: Case,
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
            prop::collection::vec(-5.0f64..5.0, m),
            0.0f64..5.0,
            0.01f64..5.0,
            (0.1f64..20.0, 0.05f64..5.0, 0.05f64..10.0, 0.05f64..2.0),
            prop::collection::vec(-1.0f64..1.0, m),
            0.0f64..=1.0,
            0.0f64..10.0,
        )
            .prop_map(
                |(case, sigma, kappa_hat, kappa, (k1, k2, k3, delta), ddir, theta, t)| Draw {
                    case,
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

struct Eval {
    s: Vec<f64>,
    sdot: Vec<f64>,
    dw: Vec<f64>,
    qb: DMatrix<f64>,
    qb_norm: f64,
}

type Ctl = SlidingModeController<f64, PaperSurface, RegularModel, PaperAsta<f64>, Dyn, Dyn>;

fn build(d: &Draw) -> Ctl {
    let m = d.sigma.len();
    let law = PaperAsta::new(m, d.gains).unwrap();
    SlidingModeController::new(d.case.surface.clone(), d.case.model.clone(), law).unwrap()
}

/// The true plant `ż = A*z + B*(f + u + d)` of a case, with `d = dist(s, QB*, ‖QB*‖)` from the
/// `s` the controller hands the plant (`PlantInput::s`).
struct TruePlant<'a, F> {
    model: &'a RegularModel,
    dist: F,
    qb: DMatrix<f64>,
    qb_norm: f64,
}

impl<F: Fn(&[f64], &DMatrix<f64>, f64) -> Vec<f64>> Plant<f64> for TruePlant<'_, F> {
    fn state_dim(&self) -> usize {
        self.model.a.nrows()
    }
    fn input_dim(&self) -> usize {
        self.model.b.ncols()
    }
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        let d = (self.dist)(input.s, &self.qb, self.qb_norm);
        dz.copy_from_slice(self.model.true_rhs(t, z, input.u, &d).as_slice());
    }
}

/// Evaluates the loop with disturbance `dist` (a function of s and QB*) through the public
/// `smc_control::sliding_rate`: u from `compute`, ż from the true plant, ṡ from the surface.
fn eval(d: &Draw, dist: impl Fn(&[f64], &DMatrix<f64>, f64) -> Vec<f64>) -> (Eval, Vec<f64>) {
    let mut ctl = build(d);
    let m = d.sigma.len();
    let z = &d.case.z;
    let mut w = d.sigma.clone();
    w.push(d.kappa_hat);
    let qb = ctl.qb().clone();
    let qb_norm = ctl.qb_norm();
    let mut plant = TruePlant {
        model: &d.case.model,
        dist,
        qb: qb.clone(),
        qb_norm,
    };
    let lr = sliding_rate(&mut plant, &mut ctl, d.t, z, &w);
    let dvec = (plant.dist)(&lr.s, &qb, qb_norm);
    let mut s2 = vec![0.0; m];
    d.case.surface.value(z, &mut s2);
    assert_eq!(lr.s, s2, "the controller's s must be the surface's s");
    // sliding_rate's uncertainty term is QB* d of eq. (32)
    let qbd = &qb * DVector::from_column_slice(&dvec);
    let big = lr
        .s_dot
        .iter()
        .chain(lr.z_dot.iter())
        .fold(1.0f64, |a, x| a.max(x.abs()));
    for i in 0..m {
        assert!(
            (lr.qb_d[i] - qbd[i]).abs() <= 1e-11 * big,
            "qb_d[{i}] = {} vs QB*d = {}",
            lr.qb_d[i],
            qbd[i]
        );
    }
    (
        Eval {
            s: lr.s,
            sdot: lr.s_dot,
            dw: lr.w_dot,
            qb,
            qb_norm,
        },
        dvec,
    )
}

fn random_disturbance(d: &Draw) -> impl Fn(&[f64], &DMatrix<f64>, f64) -> Vec<f64> + '_ {
    move |s, _qb, _| {
        let nd = norm(&d.ddir);
        let bound = d.kappa * norm(s).sqrt();
        if nd == 0.0 {
            return vec![0.0; s.len()];
        }
        d.ddir.iter().map(|x| x / nd * d.theta * bound).collect()
    }
}

/// `d = c (QB*)ᵀŝ / ‖(QB*)ᵀŝ‖`, the direction that maximises ŝᵀQB*d for a given ‖d‖ = c.
fn aligned(s: &[f64], qb: &DMatrix<f64>, c: f64) -> Vec<f64> {
    let sh = DVector::from_column_slice(s) / norm(s);
    let g = qb.transpose() * sh;
    (g.clone() / g.norm() * c).as_slice().to_vec()
}

/// V̇2 (its three terms) and the bound of eq. (38), from the public `Theorem2Lyapunov` with the
/// controller's memory `w = [σ; κ̂]` and `ẇ`.
fn lyap(d: &Draw) -> Theorem2Lyapunov<f64> {
    Theorem2Lyapunov::new(&d.gains, d.kappa).unwrap()
}

fn memory(d: &Draw) -> Vec<f64> {
    let mut w = d.sigma.clone();
    w.push(d.kappa_hat);
    w
}

/// (V̇2, bound of eq. 38, scale of the terms)
fn vdot2(d: &Draw, e: &Eval) -> (f64, f64, f64) {
    let r = lyap(d).rate_of_memory(&e.s, &e.sdot, &memory(d), &e.dw);
    (r.v_dot(), r.bound, r.scale())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// smc-surface's NonlinearSurface agrees with an independent private implementation of
    /// eq. (9) and its exact Jacobian (value, rate along a random ż, and Jacobian).
    #[test]
    fn surface_cross_check(c in (1usize..=3, 1usize..=2).prop_flat_map(|(m, p)| case(m, p)),
                           zd in prop::collection::vec(-3.0f64..3.0, 5)) {
        let n = c.z.len();
        let (mut s1, mut r1, mut s2, mut r2) = (vec![0.0; c.m], vec![0.0; c.m], vec![0.0; c.m], vec![0.0; c.m]);
        c.surface.value_and_rate(&c.z, &zd[..n], &mut s1, &mut r1);
        c.test_surface.value_and_rate(&c.z, &zd[..n], &mut s2, &mut r2);
        let (mut j1, mut j2) = (vec![0.0; c.m * n], vec![0.0; c.m * n]);
        c.surface.jacobian(&c.z, &mut j1);
        c.test_surface.jacobian(&c.z, &mut j2);
        for (a, b) in s1.iter().chain(&r1).chain(&j1).zip(s2.iter().chain(&r2).chain(&j2)) {
            prop_assert!((a - b).abs() <= 1e-11 * (1.0 + b.abs()), "{a} vs {b}");
        }
    }

    /// eq. (38) with a random disturbance inside the ball of eq. (25).
    #[test]
    fn lyapunov_decrease_eq38(d in draw()) {
        let (e, dist) = eval(&d, random_disturbance(&d));
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-6);
        prop_assert!(norm(&dist) <= d.kappa * ns.sqrt() * (1.0 + 1e-12));
        let (v, bound, scale) = vdot2(&d, &e);
        prop_assert!(v <= bound + 1e-9 * scale, "V2dot = {v}, bound = {bound}, scale = {scale}");
        let ly = lyap(&d);
        let w = memory(&d);
        prop_assert!(ly.rate_of_memory(&e.s, &e.sdot, &w, &e.dw).holds(1e-9));
        // the rate is the time derivative of V2 (central difference along (ṡ, σ̇, κ̂̇))
        prop_assume!(ns > 1e-3);
        let speed = norm(&e.sdot) + norm(&e.dw) + 1.0;
        let h = 1e-4 * ns / speed;
        let at = |sign: f64| {
            let sv: Vec<f64> = e.s.iter().zip(&e.sdot).map(|(a, b)| a + sign * h * b).collect();
            let wv: Vec<f64> = w.iter().zip(&e.dw).map(|(a, b)| a + sign * h * b).collect();
            ly.value_of_memory(&sv, &wv)
        };
        let fd = (at(1.0) - at(-1.0)) / (2.0 * h);
        let v2 = ly.value_of_memory(&e.s, &w);
        // truncation: only ½‖s‖ is not quadratic, its third derivative along a line is
        // O(‖ṡ‖³/‖s‖²), so the error is O(h²‖ṡ‖³/‖s‖²) ≤ O(1e-8 ‖ṡ‖); rounding: O(ε V2 / h)
        let tol = 1e-6 * scale + 1e-7 * norm(&e.sdot) + 1e-13 * v2.abs() / h;
        prop_assert!((fd - v).abs() <= tol, "dV2/dt by difference {fd} vs rate {v} (tol {tol})");
    }

    /// eq. (38) is tight: with the worst-case direction and ‖d‖ = κ‖s‖^(1/2) the margin equals
    /// ½(‖(QB*)ᵀŝ‖ − ‖QB*‖)κ‖s‖^(1/2) ≤ 0; with 1.5× the admissible size along the top
    /// direction the bound is violated (so the check above is not vacuous).
    #[test]
    fn eq38_margin_is_exact(d in draw()) {
        let (e, _) = eval(&d, |s, qb, _| aligned(s, qb, d.kappa * norm(s).sqrt()));
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-6);
        let (v, bound, scale) = vdot2(&d, &e);
        let sh = DVector::from_column_slice(&e.s) / ns;
        let g = (e.qb.transpose() * sh).norm();
        let expected = 0.5 * (g - e.qb_norm) * d.kappa * ns.sqrt();
        prop_assert!(((v - bound) - expected).abs() <= 1e-9 * scale,
            "margin {} vs expected {}", v - bound, expected);

        // over-sized disturbance: c chosen so that ŝᵀQB*d = 1.5 ‖QB*‖ κ ‖s‖^(1/2)
        let (e2, _) = eval(&d, |s, qb, qn| {
            let sh = DVector::from_column_slice(s) / norm(s);
            let g = (qb.transpose() * sh).norm();
            aligned(s, qb, 1.5 * qn * d.kappa * norm(s).sqrt() / g)
        });
        let (v2, bound2, scale2) = vdot2(&d, &e2);
        let excess = 0.25 * e2.qb_norm * d.kappa * ns.sqrt();
        prop_assert!((v2 - bound2 - excess).abs() <= 1e-9 * scale2 + 1e-9 * excess);
        prop_assert!(v2 > bound2);
    }

    /// eq. (32): the closed-loop ṡ.
    #[test]
    fn closed_loop_sdot_eq32(d in draw()) {
        let (e, dist) = eval(&d, random_disturbance(&d));
        let m = d.sigma.len();
        let ns = norm(&e.s);
        prop_assume!(ns > 1e-9);
        let g = d.gains.k1 + e.qb_norm * d.kappa_hat;
        let qbd = &e.qb * DVector::from_column_slice(&dist);
        let mut scale = 0.0f64;
        for i in 0..m {
            scale = scale.max((-g * e.s[i] / ns.sqrt() - d.gains.k3 * e.s[i] + d.sigma[i] + qbd[i]).abs());
        }
        for i in 0..m {
            let want = -g * e.s[i] / ns.sqrt() - d.gains.k3 * e.s[i] + d.sigma[i] + qbd[i];
            // the rounding of u = −(QB*)⁻¹(...) is amplified by the drift size, so scale with
            // the largest term entering the cancellation too
            let tol = 1e-9 * (1.0 + scale + e.sdot.iter().fold(0.0f64, |a, x| a.max(x.abs())));
            prop_assert!((e.sdot[i] - want).abs() <= tol, "i = {i}: {} vs {}", e.sdot[i], want);
        }
        // and the adaptation rates are eq. (27)-(28)
        for i in 0..m {
            prop_assert!((e.dw[i] + d.gains.k2 * e.s[i] / ns).abs() <= 1e-12 * d.gains.k2);
        }
        let rate = e.qb_norm * ns.sqrt() / (2.0 * d.gains.delta);
        prop_assert!((e.dw[m] - rate).abs() <= 1e-12 * rate.max(1.0));
    }
}
