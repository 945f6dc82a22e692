//! Independent checks of the two mechanical plants with a state-dependent input gain
//! (issue 14): the two-link manipulator against its Lagrangian written from Cartesian
//! kinematics (finite differences), a hand-derived case and energy conservation under RK4;
//! the quadrotor attitude model against a rotation-matrix integration of the rigid body,
//! `W(η) E(η) = I`, kinetic-energy conservation and its Euler-singularity domain.

use smc_core::{ControllerFault, Disturbance, NominalModel, Plant, PlantInput};
use smc_plant::systems::manipulator::{
    ManipulatorModel, ManipulatorParams, ManipulatorUncertaintyParams,
};
use smc_plant::systems::quadrotor::{QuadrotorModel, QuadrotorParams, QuadrotorUncertaintyParams};

/// Classical RK4 on `ż = f(t, z)` from `z` over `steps` steps of `h`.
fn rk4<const N: usize>(
    f: &mut dyn FnMut(f64, &[f64; N]) -> [f64; N],
    z: &mut [f64; N],
    t0: f64,
    h: f64,
    steps: usize,
) {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| {
        let mut o = *a;
        for i in 0..N {
            o[i] += s * b[i];
        }
        o
    };
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let k1 = f(t, z);
        let k2 = f(t + 0.5 * h, &add(z, &k1, 0.5 * h));
        let k3 = f(t + 0.5 * h, &add(z, &k2, 0.5 * h));
        let k4 = f(t + h, &add(z, &k3, h));
        for i in 0..N {
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

/// The Lagrangian `T − P` of the arm from Cartesian kinematics: link centres of mass, link
/// angular rates and a point payload at the tip (none of the model's formulas).
fn lagrangian(p: &ManipulatorParams, q: [f64; 2], v: [f64; 2]) -> f64 {
    let ([m1, m2], [l1, l2], [lc1, lc2], [i1, i2]) = (p.mass, p.length, p.com, p.inertia);
    let (s1, c1) = q[0].sin_cos();
    let (s12, c12) = (q[0] + q[1]).sin_cos();
    let w2 = v[0] + v[1];
    // velocities of the centres of mass and of the tip
    let vc1 = [-lc1 * s1 * v[0], lc1 * c1 * v[0]];
    let vc2 = [
        -l1 * s1 * v[0] - lc2 * s12 * w2,
        l1 * c1 * v[0] + lc2 * c12 * w2,
    ];
    let vt = [
        -l1 * s1 * v[0] - l2 * s12 * w2,
        l1 * c1 * v[0] + l2 * c12 * w2,
    ];
    let sq = |a: [f64; 2]| a[0] * a[0] + a[1] * a[1];
    let kinetic = 0.5 * m1 * sq(vc1)
        + 0.5 * i1 * v[0] * v[0]
        + 0.5 * m2 * sq(vc2)
        + 0.5 * i2 * w2 * w2
        + 0.5 * p.payload * sq(vt);
    let y = [lc1 * s1, l1 * s1 + lc2 * s12, l1 * s1 + l2 * s12];
    let potential = p.gravity * (m1 * y[0] + m2 * y[1] + p.payload * y[2]);
    kinetic - potential
}

/// The Euler–Lagrange residual `d/dt ∂L/∂q̇ − ∂L/∂q − τ` along the model's own acceleration,
/// by central differences (step `e` in q and q̇, `e` in time).
fn euler_lagrange_residual(
    model: &ManipulatorModel<f64>,
    p: &ManipulatorParams,
    z: [f64; 4],
    tau: [f64; 2],
) -> [f64; 2] {
    let mut a = [0.0; 4];
    model.drift(0.0, &z, &mut a);
    let mut b = [0.0; 8];
    model.input_matrix_at(0.0, &z, &mut b);
    let qdd = [
        a[2] + b[2] * tau[0] + b[6] * tau[1],
        a[3] + b[3] * tau[0] + b[7] * tau[1],
    ];
    let e = 1e-4;
    let unit = |i: usize| if i == 0 { [e, 0.0] } else { [0.0, e] };
    let plus = |x: [f64; 2], d: [f64; 2], s: f64| [x[0] + s * d[0], x[1] + s * d[1]];
    // ∂L/∂q̇_i at (q, v)
    let dl_dv = |q: [f64; 2], v: [f64; 2], i: usize| {
        (lagrangian(p, q, plus(v, unit(i), 1.0)) - lagrangian(p, q, plus(v, unit(i), -1.0)))
            / (2.0 * e)
    };
    let (q, v) = ([z[0], z[1]], [z[2], z[3]]);
    let mut r = [0.0; 2];
    for (i, ri) in r.iter_mut().enumerate() {
        // along q(t ± e) ≈ q ± e v + e²/2 q̈, v(t ± e) ≈ v ± e q̈ (second order in e)
        let qf = plus(plus(q, v, e), qdd, 0.5 * e * e);
        let qb = plus(plus(q, v, -e), qdd, 0.5 * e * e);
        let ddt = (dl_dv(qf, plus(v, qdd, e), i) - dl_dv(qb, plus(v, qdd, -e), i)) / (2.0 * e);
        let dl_dq = (lagrangian(p, plus(q, unit(i), 1.0), v)
            - lagrangian(p, plus(q, unit(i), -1.0), v))
            / (2.0 * e);
        *ri = ddt - dl_dq - tau[i];
    }
    r
}

#[test]
fn manipulator_satisfies_the_euler_lagrange_equations_of_its_cartesian_lagrangian() {
    let base = ManipulatorParams::default();
    let arms = [
        base,
        base.with_extra_payload(0.5),
        ManipulatorParams {
            mass: [2.0, 0.7],
            length: [0.8, 1.3],
            com: [0.3, 0.9],
            inertia: [0.05, 0.2],
            gravity: 9.81,
            payload: 0.25,
            ..base
        },
    ];
    let states = [
        [0.3, -1.1, 0.7, 2.0],
        [-2.0, 2.5, -1.5, 0.4],
        [1.0, 0.0, 3.0, -3.0],
    ];
    for p in &arms {
        let model = p.model().unwrap();
        for z in states {
            let r = euler_lagrange_residual(&model, p, z, [1.5, -0.7]);
            // torques are O(10 N·m); the differences are accurate to ~1e-7 here
            assert!(
                r[0].abs() < 1e-5 && r[1].abs() < 1e-5,
                "{p:?} at {z:?}: {r:?}"
            );
        }
    }
    // the check is sensitive: a model with another payload than the Lagrangian's fails it
    let wrong = base.with_extra_payload(0.05).model().unwrap();
    let r = euler_lagrange_residual(&wrong, &base, states[0], [1.5, -0.7]);
    assert!(r[0].abs().max(r[1].abs()) > 1e-2, "{r:?}");
}

#[test]
fn manipulator_hand_derived_case() {
    // default arm at q = 0, q̇ = 0: M = [[8/3, 5/6], [5/6, 1/3]], det = 7/36,
    // g(q) = [(0.5 + 1) 9.81 + 0.5·9.81, 0.5·9.81] = [19.62, 4.905]
    let model: ManipulatorModel<f64> = ManipulatorParams::default().model().unwrap();
    let m = model.mass_matrix(0.0);
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1.0);
    assert!(close(m[0], 8.0 / 3.0) && close(m[1], 5.0 / 6.0) && close(m[2], 1.0 / 3.0));
    let mut b = [f64::NAN; 8];
    model.input_matrix_at(0.0, &[0.0; 4], &mut b);
    // M⁻¹ = [[12/7, −30/7], [−30/7, 96/7]]
    let want_b = [
        0.0,
        0.0,
        12.0 / 7.0,
        -30.0 / 7.0,
        0.0,
        0.0,
        -30.0 / 7.0,
        96.0 / 7.0,
    ];
    for (x, y) in b.iter().zip(want_b) {
        assert!(close(*x, y), "{b:?}");
    }
    let mut a = [f64::NAN; 4];
    model.drift(0.0, &[0.0; 4], &mut a);
    // q̈ = −M⁻¹ g = [−(12·19.62 − 30·4.905)/7, (30·19.62 − 96·4.905)/7]
    assert_eq!(&a[..2], &[0.0, 0.0]);
    assert!(close(a[2], -88.29 / 7.0), "{a:?}");
    assert!(close(a[3], 117.72 / 7.0), "{a:?}");
    assert!(!model.constant_input());
    assert!(model.domain_fault(0.0, &[0.0, 3.0, 0.0, 0.0]).is_none());
}

#[test]
fn unforced_frictionless_manipulator_conserves_energy_under_rk4() {
    for p in [
        ManipulatorParams::default(),
        ManipulatorParams::default().with_extra_payload(0.5),
    ] {
        let model: ManipulatorModel<f64> = p.model().unwrap();
        let mut z = [1.0, -0.8, 0.5, -2.0];
        let e0 = model.energy(&z);
        let mut f = |t: f64, z: &[f64; 4]| {
            let mut dz = [0.0; 4];
            model.drift(t, z, &mut dz);
            dz
        };
        rk4(&mut f, &mut z, 0.0, 1e-3, 5000);
        let e1 = model.energy(&z);
        // a chaotic double pendulum for 5 s: RK4's energy error at h = 1e-3 is ~1e-9 here
        assert!((e1 - e0).abs() < 1e-7 * e0.abs().max(1.0), "{e0} -> {e1}");
        // it moved (the check is not of a resting arm)
        assert!((z[0] - 1.0).abs() > 0.1, "{z:?}");
    }
}

#[test]
fn manipulator_truth_plant_has_the_payloads_gain_and_friction() {
    let p = ManipulatorParams::default();
    let unc = ManipulatorUncertaintyParams::default();
    let mut plant = p.truth::<f64>(&unc).unwrap();
    let truth: ManipulatorModel<f64> = p.with_extra_payload(0.5).model().unwrap();
    let nominal: ManipulatorModel<f64> = p.model().unwrap();
    let z = [0.4, 0.9, 0.3, -0.6];
    let u = [2.0, -1.0];
    let mut dz = [0.0; 4];
    plant.rhs(0.0, &z, PlantInput { u: &u, s: &[] }, &mut dz);
    // by hand: q̈ = a'(z) + M'⁻¹ (u − b q̇ − f_c tanh(q̇/ε))
    let mut a = [0.0; 4];
    truth.drift(0.0, &z, &mut a);
    let inv = truth.inverse_mass_matrix(z[1]);
    let d: Vec<f64> = (0..2)
        .map(|i| -(unc.viscous[i] * z[2 + i] + unc.coulomb[i] * (z[2 + i] / 0.01).tanh()))
        .collect();
    let w = [u[0] + d[0], u[1] + d[1]];
    let want = [
        a[2] + inv[0] * w[0] + inv[1] * w[1],
        a[3] + inv[1] * w[0] + inv[2] * w[1],
    ];
    assert!((dz[2] - want[0]).abs() < 1e-12 && (dz[3] - want[1]).abs() < 1e-12);
    // the truth's input gain is not the model's
    let (mut bt, mut bn) = ([0.0; 8], [0.0; 8]);
    truth.input_matrix_at(0.0, &z, &mut bt);
    nominal.input_matrix_at(0.0, &z, &mut bn);
    assert!(
        (bt[2] - bn[2]).abs() > 0.05 * bn[2].abs(),
        "{bt:?} vs {bn:?}"
    );
    let dist = unc.disturbance::<f64>().unwrap();
    let mut dd = [0.0; 2];
    dist.eval(0.0, &z, PlantInput { u: &u, s: &[] }, &mut dd);
    assert_eq!(dd.to_vec(), d);
    assert!(ManipulatorParams {
        com: [1.5, 0.5],
        ..p
    }
    .model::<f64>()
    .is_err());
}

/// `R = Rz(ψ) Ry(θ) Rx(φ)` (body to world), row-major.
fn rotation(phi: f64, theta: f64, psi: f64) -> [[f64; 3]; 3] {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    [
        [cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf],
        [sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf],
        [-st, ct * sf, ct * cf],
    ]
}

fn torque(t: f64) -> [f64; 3] {
    [
        0.01 * (3.0 * t).sin(),
        -0.008 * (2.0 * t).cos(),
        0.005 + 0.004 * t,
    ]
}

#[test]
fn quadrotor_euler_model_matches_a_rotation_matrix_integration_of_the_rigid_body() {
    let params = QuadrotorParams::default();
    let model: QuadrotorModel<f64> = params.model().unwrap();
    let j = params.inertia;
    let (eta0, deta0) = ([0.3, -0.5, 1.0], [0.8, -0.4, 0.6]);
    // body model: y = [R (row-major, 9), ω (3)], Ṙ = R [ω]×, J ω̇ = τ − ω × J ω
    let mut y = [0.0; 12];
    let r0 = rotation(eta0[0], eta0[1], eta0[2]);
    for i in 0..3 {
        for k in 0..3 {
            y[3 * i + k] = r0[i][k];
        }
    }
    let e = model.body_rate_matrix(eta0[0], eta0[1]);
    for i in 0..3 {
        y[9 + i] = (0..3).map(|k| e[3 * k + i] * deta0[k]).sum();
    }
    let mut body = |t: f64, y: &[f64; 12]| {
        let w = [y[9], y[10], y[11]];
        let mut dy = [0.0; 12];
        for i in 0..3 {
            let r = [y[3 * i], y[3 * i + 1], y[3 * i + 2]];
            // (R [ω]×)_i = r × ... : row i of R times [ω]×
            dy[3 * i] = r[1] * w[2] - r[2] * w[1];
            dy[3 * i + 1] = r[2] * w[0] - r[0] * w[2];
            dy[3 * i + 2] = r[0] * w[1] - r[1] * w[0];
        }
        let jw = [j[0] * w[0], j[1] * w[1], j[2] * w[2]];
        let tau = torque(t);
        let cross = [
            w[1] * jw[2] - w[2] * jw[1],
            w[2] * jw[0] - w[0] * jw[2],
            w[0] * jw[1] - w[1] * jw[0],
        ];
        for i in 0..3 {
            dy[9 + i] = (tau[i] - cross[i]) / j[i];
        }
        dy
    };
    let mut z = [eta0[0], eta0[1], eta0[2], deta0[0], deta0[1], deta0[2]];
    let mut euler = |t: f64, z: &[f64; 6]| {
        let mut a = [0.0; 6];
        model.drift(t, z, &mut a);
        let mut b = [0.0; 18];
        model.input_matrix_at(t, z, &mut b);
        let tau = torque(t);
        for r in 0..6 {
            a[r] += (0..3).map(|c| b[c * 6 + r] * tau[c]).sum::<f64>();
        }
        a
    };
    let (h, steps) = (1e-4, 10_000);
    rk4(&mut body, &mut y, 0.0, h, steps);
    rk4(&mut euler, &mut z, 0.0, h, steps);
    // Euler angles of the body's R (θ stays within ±90° on this run)
    let theta = -y[6].asin();
    let phi = y[7].atan2(y[8]);
    let psi = y[3].atan2(y[0]);
    let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
    for (got, want) in [(z[0], phi), (z[1], theta), (z[2], psi)] {
        assert!(
            (wrap(got) - wrap(want)).abs() < 1e-8,
            "Euler model {z:?} vs body {phi}, {theta}, {psi}"
        );
    }
    // rates: ω from the Euler model equals the body's ω
    let w = model.body_rates(&z);
    for i in 0..3 {
        assert!((w[i] - y[9 + i]).abs() < 1e-7, "{w:?} vs {:?}", &y[9..]);
    }
    // it moved
    assert!((z[2] - eta0[2]).abs() > 0.3);
}

#[test]
fn quadrotor_euler_rate_matrix_inverts_the_body_rate_matrix_and_b2_is_w_j_inverse() {
    let model: QuadrotorModel<f64> = QuadrotorParams::default().model().unwrap();
    for (phi, theta) in [(0.3, -0.5), (-2.0, 1.2), (1.0, 1.45)] {
        let w = model.euler_rate_matrix(phi, theta);
        let e = model.body_rate_matrix(phi, theta);
        for i in 0..3 {
            for k in 0..3 {
                let p: f64 = (0..3).map(|l| w[3 * l + i] * e[3 * k + l]).sum();
                let want = if i == k { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-12, "W E at ({phi}, {theta})");
            }
        }
        let mut b = [f64::NAN; 18];
        let z = [phi, theta, 0.7, 0.1, 0.2, 0.3];
        model.input_matrix_at(0.0, &z, &mut b);
        let j = model.inertia();
        for c in 0..3 {
            for r in 0..3 {
                assert_eq!(b[c * 6 + r], 0.0);
                assert!((b[c * 6 + 3 + r] - w[3 * c + r] / j[c]).abs() < 1e-12);
            }
        }
    }
    // at η = 0: B2 = J⁻¹
    let mut b = [0.0; 18];
    model.input_matrix(&mut b);
    assert!((b[3] - 1.0 / 7.5e-3).abs() < 1e-9 && (b[17] - 1.0 / 1.3e-2).abs() < 1e-9);
    assert!(b[4] == 0.0 && b[9] == 0.0);
}

#[test]
fn torque_free_quadrotor_conserves_kinetic_energy_under_rk4() {
    let model: QuadrotorModel<f64> = QuadrotorParams::default().model().unwrap();
    let mut z = [0.2, 0.3, -0.4, 2.0, -1.0, 3.0];
    let k0 = model.kinetic_energy(&z);
    let mut f = |t: f64, z: &[f64; 6]| {
        let mut dz = [0.0; 6];
        model.drift(t, z, &mut dz);
        dz
    };
    rk4(&mut f, &mut z, 0.0, 1e-4, 5000);
    let k1 = model.kinetic_energy(&z);
    assert!((k1 - k0).abs() < 1e-9 * k0, "{k0} -> {k1}");
    assert!(
        z[1].cos().abs() > 0.1,
        "stayed away from the singularity: {z:?}"
    );
}

#[test]
fn quadrotor_refuses_states_near_the_euler_singularity() {
    let model: QuadrotorModel<f64> = QuadrotorParams::default().model().unwrap();
    let limit = 0.1f64.acos(); // 84.26°
    assert!(model
        .domain_fault(0.0, &[0.0, limit - 1e-6, 0.0, 0.0, 0.0, 0.0])
        .is_none());
    for theta in [limit + 1e-6, -(limit + 1e-6), std::f64::consts::FRAC_PI_2] {
        match model.domain_fault(0.0, &[0.4, theta, 0.0, 0.0, 0.0, 0.0]) {
            Some(f @ ControllerFault::OutsideModelDomain { value, limit, .. }) => {
                assert!((value - theta.cos().abs()).abs() < 1e-15);
                assert_eq!(limit, 0.1);
                assert!(f.to_string().contains("Euler-angle singularity"), "{f}");
            }
            other => panic!("θ = {theta}: {other:?}"),
        }
    }
    assert!(QuadrotorParams {
        min_cos_pitch: 0.0,
        ..Default::default()
    }
    .model::<f64>()
    .is_err());
}

#[test]
fn quadrotor_truth_plant_has_its_own_inertia_and_the_gust() {
    let p = QuadrotorParams::default();
    let unc = QuadrotorUncertaintyParams::default();
    let mut plant = p.truth::<f64>(&unc).unwrap();
    let truth: QuadrotorModel<f64> = QuadrotorParams {
        inertia: [7.5e-3 * 1.2, 7.5e-3 * 0.85, 1.3e-2 * 1.25],
        ..p
    }
    .model()
    .unwrap();
    let z = [0.1, -0.2, 0.3, 0.5, 0.4, -0.3];
    let u = [0.01, -0.02, 0.005];
    let t = 1.25; // gust peak: d = A
    let mut dz = [0.0; 6];
    plant.rhs(t, &z, PlantInput { u: &u, s: &[] }, &mut dz);
    let mut a = [0.0; 6];
    truth.drift(t, &z, &mut a);
    let mut b = [0.0; 18];
    truth.input_matrix_at(t, &z, &mut b);
    for r in 0..6 {
        let want = a[r]
            + (0..3)
                .map(|c| b[c * 6 + r] * (u[c] + unc.gust_amplitude[c]))
                .sum::<f64>();
        assert!((dz[r] - want).abs() < 1e-9 * want.abs().max(1.0), "row {r}");
    }
    let gust = unc.disturbance::<f64>().unwrap();
    let mut d = [1.0; 3];
    for (t, shape) in [
        (0.99, 0.0),
        (1.0, 0.0),
        (1.125, 0.5),
        (1.25, 1.0),
        (1.6, 0.0),
    ] {
        gust.eval(t, &z, PlantInput { u: &u, s: &[] }, &mut d);
        for i in 0..3 {
            assert!(
                (d[i] - shape * unc.gust_amplitude[i]).abs() < 1e-15,
                "t = {t}"
            );
        }
    }
}
