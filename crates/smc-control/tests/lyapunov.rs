//! The public Theorem 2 helpers: `Theorem2Lyapunov` by hand, `sliding_rate` on a plant with a
//! known uncertainty, and `estimate_kappa` (grid and seeded random sampling).

mod common;

use common::*;
use nalgebra::{dmatrix, DMatrix, DVector};
use proptest::prelude::*;
use smc_control::{
    estimate_kappa, sliding_rate, theorem2_xi1, ControlError, PaperAsta, PaperAstaGains, Sampling,
    SlidingModeController, StateBox, Theorem2Lyapunov,
};
use smc_core::{Controller, Plant, PlantInput};
use smc_surface::InitialState;

#[test]
fn v2_and_bound_by_hand() {
    let g = PaperAstaGains {
        k1: 2.0,
        k2: 0.5,
        k3: 3.0,
        delta: 0.25,
        kappa_hat0: 1.0,
    };
    let ly = Theorem2Lyapunov::<f64>::new(&g, 1.5).unwrap();
    assert_eq!(ly.kappa(), 1.5);
    // s = (3, 4): ‖s‖ = 5; σ = (1, 1): ‖σ‖² = 2; κ̂ = 0.5: κ − κ̂ = 1
    // V2 = 2.5 + 2/(4·0.5) + ½·0.25·1 = 2.5 + 1 + 0.125
    let s = [3.0, 4.0];
    assert!((ly.value(&s, &[1.0, 1.0], 0.5) - 3.625).abs() < 1e-15);
    assert_eq!(
        ly.value(&s, &[1.0, 1.0], 0.5),
        ly.value_of_memory(&s, &[1.0, 1.0, 0.5])
    );
    // (38): −½(2·√5 + 3·5)
    let b = -(2.0 * 5f64.sqrt() + 15.0) / 2.0;
    assert!((ly.rate_bound(&s) - b).abs() < 1e-14);
    // V̇2 terms: ½ŝᵀṡ with ṡ = (−3, 0): ½·(−9/5); σᵀσ̇/(2k2) with σ̇ = (1, −3): −2/1;
    // −δ(κ − κ̂)κ̂̇ with κ̂̇ = 2: −0.5
    let r = ly.rate_of_memory(&s, &[-3.0, 0.0], &[1.0, 1.0, 0.5], &[1.0, -3.0, 2.0]);
    assert!((r.surface_term + 0.9).abs() < 1e-15);
    assert!((r.integral_term + 2.0).abs() < 1e-15);
    assert!((r.adaptation_term + 0.5).abs() < 1e-15);
    assert!((r.v_dot() + 3.4).abs() < 1e-14);
    assert_eq!(r.bound, ly.rate_bound(&s));
    assert!((r.margin() - (b + 3.4)).abs() < 1e-14);
    assert!(!r.holds(0.0)); // −3.4 > −9.74
    assert!((r.scale() - (0.9 + 2.0 + 0.5 + b.abs())).abs() < 1e-14);
    // at s = 0 the ½‖s‖ term has no derivative: taken as 0, the bound is 0
    let r0 = ly.rate(&[0.0, 0.0], &[1.0, 1.0], &[0.0, 0.0], &[0.0, 0.0], 1.5, 0.0);
    assert_eq!((r0.surface_term, r0.v_dot(), r0.bound), (0.0, 0.0, 0.0));
    // ξ1 of eq. (29)
    let mut xi = [0.0; 2];
    assert!((theorem2_xi1(&s, &mut xi) - 5f64.sqrt()).abs() < 1e-15);
    assert!((xi[0] - 3.0 / 5f64.sqrt()).abs() < 1e-15 && (xi[1] - 4.0 / 5f64.sqrt()).abs() < 1e-15);
    assert_eq!(theorem2_xi1(&[0.0, 0.0], &mut xi), 0.0);
    assert_eq!(xi, [0.0, 0.0]);
    // validation names the parameter
    let e = Theorem2Lyapunov::<f64>::new(&g, -1.0).unwrap_err();
    assert_eq!(e.param(), Some("kappa"));
    let e = Theorem2Lyapunov::<f64>::new(&PaperAstaGains { k2: 0.0, ..g }, 1.0).unwrap_err();
    assert_eq!(e.param(), Some("k2"));
    assert_eq!(ly.with_kappa(3.0).unwrap().kappa(), 3.0);
    // f32 works too
    let l32 = Theorem2Lyapunov::<f32>::new(&g, 1.5).unwrap();
    assert!((l32.value(&[3.0f32, 4.0], &[1.0, 1.0], 0.5) - 3.625).abs() < 1e-6);
}

/// n = 3, m = 2 plant `ż = A z + B (u + d)`, B = [0; B2], with `d = c ‖s‖^(1/2) e` for a fixed
/// unit vector e, or a constant `d` (which violates Assumption 4).
struct Plant32 {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: f64,
    e: [f64; 2],
    constant: Option<[f64; 2]>,
}

impl Plant<f64> for Plant32 {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, _t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        let d = match self.constant {
            Some(d) => d,
            None => {
                let k = self.c * norm(input.s).sqrt();
                [k * self.e[0], k * self.e[1]]
            }
        };
        let v = DVector::from_column_slice(&[input.u[0] + d[0], input.u[1] + d[1]]);
        let r = &self.a * DVector::from_column_slice(z) + &self.b * v;
        dz.copy_from_slice(r.as_slice());
    }
}

type Ctl = SlidingModeController<
    f64,
    PaperSurface,
    RegularModel,
    PaperAsta<f64>,
    nalgebra::Dyn,
    nalgebra::Dyn,
>;

fn setup() -> (Plant32, Ctl) {
    let a = dmatrix![-1.0, 0.5, 0.0; 0.2, 0.0, 1.0; 0.0, -1.0, 0.3];
    let b = dmatrix![0.0, 0.0; 1.5, 0.2; 0.0, 0.8];
    let model = RegularModel {
        a: a.clone(),
        b: b.clone(),
        c: DMatrix::zeros(2, 3),
    };
    let surface = PaperSurface::new(
        &dmatrix![0.4; -0.2],
        &dmatrix![1.0; 0.5],
        &dmatrix![0.1; 0.1],
        0.7,
        InitialState::Z1Norm(1.0),
    )
    .unwrap();
    let law = PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
    let ctl = SlidingModeController::new(surface, model, law).unwrap();
    // the model's f(t, z) is sin(t) (C = 0); the truth plant adds it through `WithF`
    let plant = Plant32 {
        a,
        b,
        c: 0.7,
        e: [0.6, 0.8],
        constant: None,
    };
    (plant, ctl)
}

/// The model's f(t, z) = sin(c·z + t) + … with c = 0 is sin(t); the truth plant must contain it.
struct WithF(Plant32, DMatrix<f64>);

impl Plant<f64> for WithF {
    fn state_dim(&self) -> usize {
        3
    }
    fn input_dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, z: &[f64], input: PlantInput<'_, f64>, dz: &mut [f64]) {
        self.0.rhs(t, z, input, dz);
        let f = DVector::from_element(2, t.sin());
        let bf = &self.1 * f;
        for i in 0..3 {
            dz[i] += bf[i];
        }
    }
}

#[test]
fn sliding_rate_sees_the_uncertainty_as_qb_d() {
    let (plant, mut ctl) = setup();
    let b = plant.b.clone();
    let mut plant = WithF(plant, b);
    let z = [0.7, -0.3, 1.1];
    let w = [0.2, -0.1, 1.3];
    let lr = sliding_rate(&mut plant, &mut ctl, 0.4, &z, &w);
    let ns = norm(&lr.s);
    assert!(ns > 0.1);
    let k = 0.7 * ns.sqrt();
    let d = DVector::from_column_slice(&[k * 0.6, k * 0.8]);
    let qbd = ctl.qb() * d;
    for i in 0..2 {
        assert!(
            (lr.qb_d[i] - qbd[i]).abs() < 1e-12,
            "{:?} vs {qbd}",
            lr.qb_d
        );
    }
    // eq. (32): ṡ = −r + QB*d; r = (k1 + ‖QB*‖κ̂)‖s‖^(-1/2)s + k3 s − σ
    let g = PaperAstaGains::LORENZ;
    let gain = g.k1 + ctl.qb_norm() * w[2];
    for i in 0..2 {
        let r = gain * lr.s[i] / ns.sqrt() + g.k3 * lr.s[i] - w[i];
        assert!((lr.s_dot[i] - (-r + qbd[i])).abs() < 1e-11);
    }
    assert_eq!(lr.u.len(), 2);
    assert_eq!(lr.z_dot.len(), 3);
    assert_eq!(lr.w_dot.len(), 3);
}

#[test]
fn estimate_kappa_recovers_a_known_bound() {
    let (plant, mut ctl) = setup();
    let b = plant.b.clone();
    let mut plant = WithF(plant, b);
    let region = StateBox {
        t: (0.0, 2.0),
        lo: vec![-1.0, -1.0, -1.0],
        hi: vec![1.0, 1.0, 1.0],
    };
    // ‖QB* d‖/‖s‖^(1/2) = 0.7 ‖QB* e‖ at every point with s ≠ 0
    let qb = ctl.qb().clone();
    let expected_ratio = 0.7 * (&qb * DVector::from_column_slice(&[0.6, 0.8])).norm();
    let grid = estimate_kappa(
        &mut plant,
        &mut ctl,
        None,
        &region,
        Sampling::Grid { per_axis: 5 },
        1e-9,
    )
    .unwrap();
    assert_eq!(grid.evaluated + grid.skipped, 5usize.pow(4));
    assert!(
        (grid.qbd_ratio - expected_ratio).abs() < 1e-9 * expected_ratio,
        "{grid:?}"
    );
    assert!((grid.kappa - expected_ratio / ctl.qb_norm()).abs() < 1e-9);
    // κ ≤ c = 0.7 since ‖QB* d‖ ≤ ‖QB*‖ ‖d‖
    assert!(grid.kappa <= 0.7 * (1.0 + 1e-12));
    assert_eq!(grid.worst_z.len(), 3);
    assert!(grid.skipped_max_qbd < 1e-6);
    // seeded random sampling: reproducible, the seed matters
    let rnd = |seed, ctl: &mut _, plant: &mut _| {
        estimate_kappa(
            plant,
            ctl,
            Some(&[0.0, 0.0, 1.0]),
            &region,
            Sampling::Random { points: 300, seed },
            1e-9,
        )
        .unwrap()
    };
    let r1 = rnd(7, &mut ctl, &mut plant);
    let r2 = rnd(7, &mut ctl, &mut plant);
    let r3 = rnd(8, &mut ctl, &mut plant);
    assert_eq!(r1, r2);
    assert_ne!(r1.worst_z, r3.worst_z);
    assert_eq!(r1.evaluated + r1.skipped, 300);
    assert!((r1.qbd_ratio - expected_ratio).abs() < 1e-9 * expected_ratio);
    for x in r1.worst_z.iter() {
        assert!((-1.0..=1.0).contains(x));
    }
    assert!((0.0..=2.0).contains(&r1.worst_t));
}

#[test]
fn estimate_kappa_flags_an_uncertainty_that_does_not_vanish_on_s_zero() {
    let (mut plant, mut ctl) = setup();
    plant.constant = Some([0.5, 0.0]);
    let b = plant.b.clone();
    let mut plant = WithF(plant, b);
    // a box around the origin, where s = 0 lies on the grid (z = 0)
    let region = StateBox {
        t: (0.0, 0.0),
        lo: vec![-1.0; 3],
        hi: vec![1.0; 3],
    };
    let fine = estimate_kappa(
        &mut plant,
        &mut ctl,
        None,
        &region,
        Sampling::Grid { per_axis: 9 },
        1e-12,
    )
    .unwrap();
    assert_eq!(fine.evaluated + fine.skipped, 9usize.pow(3));
    assert!(fine.skipped >= 1, "z = 0 is a grid point with s = 0");
    // QB*d = QB*(0.5, 0): its norm is seen at s = 0
    let qbd = (ctl.qb() * DVector::from_column_slice(&[0.5, 0.0])).norm();
    assert!((fine.skipped_max_qbd - qbd).abs() < 1e-12);
    // the ratio is largest where ‖s‖ is smallest
    assert!((fine.qbd_ratio - qbd / fine.worst_s_norm.sqrt()).abs() < 1e-9 * fine.qbd_ratio);
    // errors
    let bad = StateBox {
        lo: vec![0.0; 2],
        ..region.clone()
    };
    assert!(matches!(
        estimate_kappa(
            &mut plant,
            &mut ctl,
            None,
            &bad,
            Sampling::Grid { per_axis: 2 },
            0.0
        ),
        Err(ControlError::DimensionMismatch {
            expected: 3,
            found: 2,
            ..
        })
    ));
    let e = estimate_kappa(
        &mut plant,
        &mut ctl,
        None,
        &region,
        Sampling::Random { points: 0, seed: 1 },
        0.0,
    )
    .unwrap_err();
    assert_eq!(e.param(), Some("points"));
    let e = estimate_kappa(
        &mut plant,
        &mut ctl,
        None,
        &region,
        Sampling::Grid { per_axis: 2 },
        -1.0,
    )
    .unwrap_err();
    assert_eq!(e.param(), Some("s_min"));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// With κ from `estimate_kappa` over a box, eq. (38) holds at the sampled states for any
    /// memory (σ, κ̂): the workflow of `docs/own-plant.md`.
    #[test]
    fn estimated_kappa_makes_eq38_hold(
        z in prop::collection::vec(-1.0f64..1.0, 3),
        sigma in prop::collection::vec(-3.0f64..3.0, 2),
        kappa_hat in 0.0f64..5.0,
        t in 0.0f64..2.0,
    ) {
        let (plant, mut ctl) = setup();
        let b = plant.b.clone();
        let mut plant = WithF(plant, b);
        let region = StateBox { t: (0.0, 2.0), lo: vec![-1.0; 3], hi: vec![1.0; 3] };
        let est = estimate_kappa(&mut plant, &mut ctl, None, &region,
            Sampling::Random { points: 64, seed: 3 }, 1e-9).unwrap();
        let ly = Theorem2Lyapunov::new(ctl.law().gains(), est.kappa * (1.0 + 1e-9)).unwrap();
        let w = [sigma[0], sigma[1], kappa_hat];
        let lr = sliding_rate(&mut plant, &mut ctl, t, &z, &w);
        prop_assume!(norm(&lr.s) > 1e-6);
        let r = ly.rate_of_memory(&lr.s, &lr.s_dot, &w, &lr.w_dot);
        prop_assert!(r.holds(1e-9), "{r:?}");
        // the memory rate is the controller's
        let mut dw = [0.0; 3];
        let (mut u, mut s) = ([0.0; 2], [0.0; 2]);
        ctl.compute(t, &z, &w, smc_core::ControlOutput { u: &mut u, s: &mut s, dw: &mut dw });
        prop_assert_eq!(&lr.w_dot[..], &dw[..]);
        prop_assert_eq!(&lr.u[..], &u[..]);
    }
}
