//! Construction checks, hand-computed values, safeguards, saturation, fixed/Dyn parity, f32.

mod common;

use common::*;
use nalgebra::{Const, DMatrix, Dyn};
use smc_control::*;
use smc_core::{ControlOutput, Controller, StateLabel};
use smc_surface::{DuffingSurface, LinearSurface, LorenzSurface};

/// The paper's Duffing example (Section IV.A) with the paper's surface: Q = [0.52 1],
/// Λ = 5.2, α = 0.85, Γ = 8.0, z0 = [1, −5]; f = −z1³ + l cos(ωt), l = 3.97, ω = 0.68.
#[derive(Clone)]
struct Duffing;
impl smc_core::ModelDims for Duffing {
    type N = Const<2>;
    type M = Const<1>;
    fn dims(&self) -> (Const<2>, Const<1>) {
        (Const, Const)
    }
}

impl smc_core::NominalModel<f64> for Duffing {
    fn state_dim(&self) -> usize {
        2
    }
    fn input_dim(&self) -> usize {
        1
    }
    fn drift(&self, t: f64, z: &[f64], out: &mut [f64]) {
        let f = -z[0].powi(3) + 3.97 * (0.68 * t).cos();
        out[0] = z[1];
        out[1] = z[0] - 0.073 * z[1] + f;
    }
    fn input_matrix(&self, out: &mut [f64]) {
        out.copy_from_slice(&[0.0, 1.0]);
    }
}

fn duffing_surface() -> DuffingSurface<f64> {
    DuffingSurface::paper_duffing([1.0, -5.0]).unwrap()
}

fn eval<C: Controller<f64>>(
    c: &mut C,
    t: f64,
    z: &[f64],
    w: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let m = c.input_dim();
    let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; c.memory_dim()]);
    c.compute(
        t,
        z,
        w,
        ControlOutput {
            u: &mut u,
            s: &mut s,
            dw: &mut dw,
        },
    );
    (u, s, dw)
}

#[test]
fn duffing_hand_computed_eq26() {
    let law = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
    let mut c: SlidingModeController<f64, _, _, _, Const<2>, Const<1>> =
        SlidingModeController::new(duffing_surface(), Duffing, law).unwrap();
    assert_eq!(c.name(), "paper-asta");
    assert_eq!(c.qb_norm(), 1.0);
    let mut w0 = [9.0; 2];
    c.init_memory(0.0, &[1.0, -5.0], &mut w0);
    assert_eq!(w0, [0.0, 1.0]);
    let (t, z, w) = (0.4, [1.0, -5.0], [0.3, 1.7]);
    let (u, s, dw) = eval(&mut c, t, &z, &w);
    // eq. (26) as printed (n − m = 1, so the paper's derivative form is exact)
    let (z1, z2) = (z[0], z[1]);
    let s_hand = 0.52 * z1 + z2 + (5.2 * z1.abs().powf(-0.15) + 8.0 * 1.0) * z1;
    assert!((s[0] - s_hand).abs() < 1e-14);
    let f = -z1.powi(3) + 3.97 * (0.68 * t).cos();
    let a1z = z2; // A1* z = [0 1] z
    let qaz = 0.52 * z2 + (z1 - 0.073 * z2);
    let bracket = qaz
        + f
        + (5.2 * 0.85 * z1.abs().powf(-0.15) + 8.0) * a1z
        + (15.0 + 1.0 * 1.7) * s_hand / s_hand.abs().sqrt()
        + 0.1 * s_hand
        - 0.3;
    assert!(
        (u[0] + bracket).abs() < 1e-12 * bracket.abs(),
        "{} vs {}",
        u[0],
        -bracket
    );
    assert!((dw[0] + 0.1 * s_hand.signum()).abs() < 1e-15);
    assert!((dw[1] - s_hand.abs().sqrt() / (2.0 * 0.85)).abs() < 1e-14);
}

#[test]
fn unit_vector_terms_vanish_at_s_zero() {
    // z on the manifold: choose z2 so that s = 0 exactly for the linear part only (Λ = Γ = 0).
    let surf =
        LinearSurface::<f64, Const<2>, Const<1>>::new(&nalgebra::SMatrix::<f64, 1, 1>::new(0.5))
            .unwrap();
    let law = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
    let mut c: SlidingModeController<f64, _, _, _, Dyn, Dyn> =
        SlidingModeController::with_dims(surf, Duffing, law, ControllerOptions::default()).unwrap();
    let (u, s, dw) = eval(&mut c, 0.0, &[2.0, -1.0], &[0.25, 3.0]);
    assert_eq!(s, vec![0.0]);
    assert_eq!(dw, vec![0.0, 0.0]); // σ̇ = 0 (not −k2·1 as f64::signum would give), κ̂̇ = 0
                                    // u = −(ṡ_drift − σ): ṡ_drift = 0.5·z2 + (z1 − 0.073 z2 − z1³ + 3.97)
    let (z1, z2) = (2.0f64, -1.0f64);
    let sd = 0.5 * z2 + (z1 - 0.073 * z2 - z1.powi(3) + 3.97);
    assert!((u[0] + (sd - 0.25)).abs() < 1e-14);
}

#[test]
fn labels() {
    let law = PaperAsta::<f64>::new(3, PaperAstaGains::LORENZ).unwrap();
    assert_eq!(
        law.memory_label(0),
        StateLabel {
            name: "sigma",
            index: Some(1)
        }
    );
    assert_eq!(
        law.memory_label(2),
        StateLabel {
            name: "sigma",
            index: Some(3)
        }
    );
    assert_eq!(
        law.memory_label(3),
        StateLabel {
            name: "kappa_hat",
            index: None
        }
    );
    let a = AdaptiveSuperTwisting::<f64>::new(2, stp()).unwrap();
    assert_eq!(
        a.memory_label(1),
        StateLabel {
            name: "v",
            index: Some(2)
        }
    );
    assert_eq!(
        a.memory_label(2),
        StateLabel {
            name: "alpha",
            index: Some(1)
        }
    );
}

fn stp() -> AdaptiveStaParams {
    AdaptiveStaParams {
        omega1: 2.0,
        gamma1: 1.0,
        mu: 0.05,
        alpha_min: 0.1,
        eta: 0.5,
        epsilon: 0.5,
        lambda: 0.2,
        alpha0: 1.0,
    }
}

#[test]
fn parameter_errors_name_the_parameter_and_value() {
    let mut g = PaperAstaGains::DUFFING;
    g.k2 = 0.0;
    let e = PaperAsta::<f64>::new(1, g).unwrap_err();
    assert_eq!(
        e,
        ControlError::InvalidParameter {
            name: "k2",
            value: 0.0,
            requirement: "finite and > 0"
        }
    );
    g = PaperAstaGains::DUFFING;
    g.delta = f64::NAN;
    assert!(PaperAsta::<f64>::new(1, g)
        .unwrap_err()
        .to_string()
        .contains("`delta` = NaN"));
    g = PaperAstaGains::DUFFING;
    g.k1 = 1e300;
    let e = PaperAsta::<f32>::new(1, g).unwrap_err();
    assert!(
        e.to_string().contains("k1") && e.to_string().contains("overflows"),
        "{e}"
    );
    let sg = AdaptationSafeguards {
        kappa_max: 0.5,
        ..Default::default()
    };
    let e = PaperAsta::<f64>::with_safeguards(1, PaperAstaGains::DUFFING, sg).unwrap_err();
    assert!(
        e.to_string().contains("kappa_max") && e.to_string().contains("0.5"),
        "{e}"
    );
    assert!(PaperAsta::<f64>::new(0, PaperAstaGains::DUFFING).is_err());
    let e = FirstOrderSmc::<f64>::new(
        1,
        FirstOrderSmcParams {
            k: 1.0,
            proportional: 0.0,
            switching: Switching::Saturation { phi: -1.0 },
        },
    )
    .unwrap_err();
    assert!(
        e.to_string().contains("phi") && e.to_string().contains("-1"),
        "{e}"
    );
    let mut p = stp();
    p.alpha0 = 0.01;
    assert!(AdaptiveSuperTwisting::<f64>::new(1, p)
        .unwrap_err()
        .to_string()
        .contains("alpha0"));
}

/// The paper's Lorenz surface (z0 = [2, 4, −5]) with the Lorenz A* and a chosen B*.
fn lorenz_like(b: DMatrix<f64>) -> (LorenzSurface<f64>, RegularModel) {
    let a = DMatrix::from_row_slice(
        3,
        3,
        &[-8.0, 8.0, 0.0, 60.0, -1.0, 0.0, 0.0, 0.0, -10.0 / 3.0],
    );
    (
        LorenzSurface::paper_lorenz([2.0, 4.0, -5.0]).unwrap(),
        RegularModel {
            a,
            b,
            c: DMatrix::from_row_slice(2, 3, &[1.0, 0.0, -1.0, 0.5, 1.0, 0.0]),
        },
    )
}

#[test]
fn construction_errors_carry_numbers() {
    let law = || PaperAsta::<f64>::new(2, PaperAstaGains::LORENZ).unwrap();
    // z1 row of B* non-zero
    let b = DMatrix::from_row_slice(3, 2, &[1e-3, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let (s, m) = lorenz_like(b);
    let e = SlidingModeController::<f64, _, _, _, Dyn, Dyn>::new(s, m, law())
        .err()
        .unwrap();
    match e {
        ControlError::NotRegularForm {
            row, col, value, ..
        } => assert_eq!((row, col, value), (0, 0, 1e-3)),
        other => panic!("{other}"),
    }
    // singular QB*
    let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 2.0, 1.0, 2.0]);
    let (s, m) = lorenz_like(b);
    let e = SlidingModeController::<f64, _, _, _, Dyn, Dyn>::new(s, m, law())
        .err()
        .unwrap();
    assert!(matches!(e, ControlError::IllConditioned { .. }), "{e}");
    // ill-conditioned: σ = 1 and 1e-9
    let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1e-9]);
    let (s, m) = lorenz_like(b);
    match SlidingModeController::<f64, _, _, _, Dyn, Dyn>::new(s, m, law())
        .err()
        .unwrap()
    {
        ControlError::IllConditioned {
            condition,
            threshold,
            ..
        } => {
            assert!((condition / 1e9 - 1.0).abs() < 1e-6);
            assert_eq!(threshold, 1e8);
        }
        other => panic!("{other}"),
    }
    // wrong law dimension and wrong fixed dimension type
    let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    let (s, m) = lorenz_like(b);
    let e = SlidingModeController::<f64, _, _, _, Dyn, Dyn>::new(
        s.clone(),
        m.clone(),
        PaperAsta::<f64>::new(3, PaperAstaGains::LORENZ).unwrap(),
    )
    .err()
    .unwrap();
    assert_eq!(
        e,
        ControlError::DimensionMismatch {
            what: "law dim",
            expected: 2,
            found: 3
        }
    );
    let e = SlidingModeController::<f64, _, _, _, Const<4>, Const<2>>::with_dims(
        s,
        m,
        law(),
        ControllerOptions::default(),
    )
    .err()
    .unwrap();
    assert_eq!(
        e,
        ControlError::DimensionMismatch {
            what: "state dimension type N",
            expected: 4,
            found: 3
        }
    );
}

#[test]
fn spectral_norm_and_condition() {
    // B2 = [[3, 0], [4, 5]] with Q2 = I: (QB*)ᵀQB* = [[25, 20], [20, 25]] has eigenvalues 45
    // and 5, so ‖QB*‖₂ = sqrt(45) and the condition number is sqrt(45/5) = 3
    let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 3.0, 0.0, 4.0, 5.0]);
    let (s, m) = lorenz_like(b);
    let c = SlidingModeController::<f64, _, _, _, Dyn, Dyn>::new(
        s,
        m,
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap();
    let (smax, smin) = (45f64.sqrt(), 5f64.sqrt());
    assert!((c.qb_norm() - smax).abs() < 1e-12);
    assert!((c.qb_condition() - smax / smin).abs() < 1e-10);
    let id = c.qb() * c.qb_inverse();
    assert!((id - DMatrix::<f64>::identity(2, 2)).norm() < 1e-14);
}

#[test]
fn default_safeguards_are_the_paper_and_options_act() {
    let g = PaperAstaGains {
        k1: 2.0,
        k2: 0.5,
        k3: 1.0,
        delta: 0.25,
        kappa_hat0: 1.0,
    };
    let ctx = LawContext { qb_norm: 2.0 };
    let s = [0.3, -0.4]; // ‖s‖ = 0.5
    let w = [0.1, 0.2, 3.0];
    let (mut r, mut dw) = ([0.0; 2], [0.0; 3]);
    let mut paper = PaperAsta::<f64>::new(2, g).unwrap();
    paper.eval(&ctx, &s, &w, &mut r, &mut dw);
    let gain = 2.0 + 2.0 * 3.0;
    for i in 0..2 {
        assert!((r[i] - (gain * s[i] / 0.5f64.sqrt() + s[i] - w[i])).abs() < 1e-14);
        assert!((dw[i] + 0.5 * s[i] / 0.5).abs() < 1e-15);
    }
    let rate = 2.0 * 0.5f64.sqrt() / 0.5;
    assert!((dw[2] - rate).abs() < 1e-15);

    let eval_with = |sg: AdaptationSafeguards, w: &[f64]| {
        let mut l = PaperAsta::<f64>::with_safeguards(2, g, sg).unwrap();
        let (mut r, mut dw) = ([0.0; 2], [0.0; 3]);
        l.eval(&ctx, &s, w, &mut r, &mut dw);
        (dw[2], l)
    };
    let (d, _) = eval_with(
        AdaptationSafeguards {
            dead_zone: 0.6,
            ..Default::default()
        },
        &w,
    );
    assert_eq!(d, 0.0);
    let (d, _) = eval_with(
        AdaptationSafeguards {
            dead_zone: 0.4,
            ..Default::default()
        },
        &w,
    );
    assert_eq!(d, rate);
    let (d, _) = eval_with(
        AdaptationSafeguards {
            leakage: 0.5,
            ..Default::default()
        },
        &w,
    );
    assert!((d - (rate - 0.5 * (3.0 - 1.0))).abs() < 1e-15);
    let (d, l) = eval_with(
        AdaptationSafeguards {
            kappa_max: 3.0,
            ..Default::default()
        },
        &w,
    );
    assert_eq!(d, 0.0);
    let mut w2 = [0.0, 0.0, 3.5];
    l.project(&mut w2);
    assert_eq!(w2[2], 3.0);
    let (d, _) = eval_with(
        AdaptationSafeguards {
            kappa_max: 3.5,
            ..Default::default()
        },
        &w,
    );
    assert_eq!(d, rate);
}

#[test]
fn saturation_and_anti_windup() {
    let law = PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
    let opts = ControllerOptions {
        saturation: Some(Saturation::new(2.0)),
        ..Default::default()
    };
    let mut c: SlidingModeController<f64, _, _, _, Const<2>, Const<1>> =
        SlidingModeController::with_options(duffing_surface(), Duffing, law.clone(), opts).unwrap();
    let mut free: SlidingModeController<f64, _, _, _, Const<2>, Const<1>> =
        SlidingModeController::new(duffing_surface(), Duffing, law.clone()).unwrap();
    // s > 0 large: unsaturated u ≪ −2; σ̇ = −k2 < 0 pushes u = −(…−σ) further negative: wind-up
    let z = [1.0, 2.0];
    let (uf, sf, dwf) = eval(&mut free, 0.0, &z, &[0.0, 1.0]);
    assert!(sf[0] > 0.0 && uf[0] < -2.0 && dwf[0] < 0.0 && dwf[1] > 0.0);
    let (u, _, dw) = eval(&mut c, 0.0, &z, &[0.0, 1.0]);
    assert_eq!(u[0], -2.0);
    assert_eq!(dw, vec![0.0, 0.0]); // σ frozen (winds up), κ̂ frozen (freeze_adaptation)
                                    // only anti-windup, adaptation free
    let sat = Saturation {
        u_max: 2.0,
        anti_windup: AntiWindup::ConditionalIntegration,
        freeze_adaptation: false,
    };
    let mut c2: SlidingModeController<f64, _, _, _, Const<2>, Const<1>> =
        SlidingModeController::with_options(
            duffing_surface(),
            Duffing,
            law.clone(),
            ControllerOptions {
                saturation: Some(sat),
                ..Default::default()
            },
        )
        .unwrap();
    let (_, _, dw) = eval(&mut c2, 0.0, &z, &[0.0, 1.0]);
    assert_eq!(dw[0], 0.0);
    assert_eq!(dw[1], dwf[1]);
    // no anti-windup: σ keeps integrating
    let sat = Saturation {
        anti_windup: AntiWindup::None,
        ..sat
    };
    let mut c3: SlidingModeController<f64, _, _, _, Const<2>, Const<1>> =
        SlidingModeController::with_options(
            duffing_surface(),
            Duffing,
            law,
            ControllerOptions {
                saturation: Some(sat),
                ..Default::default()
            },
        )
        .unwrap();
    let (u, _, dw) = eval(&mut c3, 0.0, &z, &[0.0, 1.0]);
    assert_eq!(u[0], -2.0);
    assert_eq!(dw, dwf);
    // saturated at +u_max (large positive σ makes r ≪ 0) while s > 0 makes σ̇ = −k2 < 0,
    // which lowers u = −(QB*)⁻¹(ṡ_drift + r): σ̇ unwinds the saturation and is kept
    let (u, s, dw) = eval(&mut c2, 0.0, &[0.1, -0.3], &[100.0, 1.0]);
    assert!(s[0] > 0.0);
    assert_eq!(u[0], 2.0);
    assert_eq!(dw[0], -0.1);
}

#[test]
fn fixed_and_dyn_parity_and_f32() {
    let b = DMatrix::from_row_slice(3, 2, &[0.0, 0.0, 1.0, 0.2, -0.1, 0.9]);
    let (s, m) = lorenz_like(b);
    let law = PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
    let mut cf: SlidingModeController<f64, _, _, _, Const<3>, Const<2>> =
        SlidingModeController::with_dims(
            s.clone(),
            m.clone(),
            law.clone(),
            ControllerOptions::default(),
        )
        .unwrap();
    let mut cd: SlidingModeController<f64, _, _, _, Dyn, Dyn> =
        SlidingModeController::new(s.clone().to_dyn(), m.clone(), law).unwrap();
    let _ = s;
    let mut c32: SlidingModeController<f32, _, _, _, Const<3>, Const<2>> =
        SlidingModeController::with_dims(
            LorenzSurface::<f32>::paper_lorenz([2.0, 4.0, -5.0]).unwrap(),
            RegularModelF32(m),
            PaperAsta::<f32>::new(2, PaperAstaGains::LORENZ).unwrap(),
            ControllerOptions::default(),
        )
        .unwrap();
    for (k, z) in [[2.0, 4.0, -5.0], [-1.0, 0.3, 0.7], [0.2, -3.0, 1.0]]
        .iter()
        .enumerate()
    {
        let w = [0.1 * k as f64, -0.2, 1.0 + k as f64];
        let a = eval(&mut cf, 0.5, z, &w);
        let b = eval(&mut cd, 0.5, z, &w);
        // nalgebra's SVD takes a closed-form path for fixed 2×2 and an iterative one for Dyn,
        // so ‖QB*‖ (and what depends on it) may differ in the last bits; all else is the same
        // code path.
        assert!((cf.qb_norm() - cd.qb_norm()).abs() <= 4.0 * f64::EPSILON * cf.qb_norm());
        for (x, y) in
            a.0.iter()
                .chain(&a.1)
                .chain(&a.2)
                .zip(b.0.iter().chain(&b.1).chain(&b.2))
        {
            assert!(
                (x - y).abs() <= 1e-14 * (1.0 + x.abs()),
                "fixed {x} vs Dyn {y}"
            );
        }
        assert_eq!(a.1, b.1, "s does not involve QB*: bit for bit");
        let z32: Vec<f32> = z.iter().map(|&x| x as f32).collect();
        let w32: Vec<f32> = w.iter().map(|&x| x as f32).collect();
        let (mut u, mut s, mut dw) = ([0f32; 2], [0f32; 2], [0f32; 3]);
        c32.compute(
            0.5,
            &z32,
            &w32,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        let rel = |x: f32, y: f64, sc: f64| ((x as f64 - y) / sc).abs();
        let su = a.0.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for i in 0..2 {
            assert!(
                rel(u[i], a.0[i], su) < 1e-4,
                "u[{i}] f32 {} vs f64 {}",
                u[i],
                a.0[i]
            );
            assert!(rel(s[i], a.1[i], 1.0 + a.1[i].abs()) < 1e-5);
        }
    }
}
