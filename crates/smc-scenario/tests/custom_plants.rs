//! `system = "custom"`: plants written as expressions in the scenario file. The Lorenz example
//! in expressions gives the built-in Lorenz run; the manipulator's expressions agree with
//! M(q)⁻¹ computed independently; the truth plant takes `[plant.truth_params]`; the shipped
//! expression plants (the manipulator, and Chua's circuit that no Rust code knows) run and
//! converge.

use std::path::{Path, PathBuf};

use nalgebra::{Matrix2, Vector2};
use smc_core::{NominalModel, PlantInput};
use smc_scenario::{build, load, parse, run, Scenario};

fn shipped(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples/scenarios")
        .join(name)
}

fn simulate(sc: &Scenario) -> smc_sim::SimOutcome {
    let b = build::build(sc).unwrap();
    run::simulate(
        sc,
        b.plant,
        b.controller,
        &run::sim_options(sc),
        &mut |_| {},
    )
    .unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else {
        (a - b).abs() / a.abs().max(b.abs())
    }
}

/// The issue's target: the expression-defined Lorenz plant with the paper's uncertainty gives
/// the built-in run's reaching and convergence times, max |u| and final κ̂ to 1e-9 relative.
/// (The expressions keep the built-in code's order of operations, so the runs are in fact the
/// same bits; that is pinned too.)
#[test]
fn lorenz_in_expressions_gives_the_built_in_metrics() {
    let builtin = load(&shipped("lorenz.toml")).unwrap();
    let expr = load(&shipped("lorenz-expr.toml")).unwrap();
    let (a, b) = (simulate(&builtin), simulate(&expr));
    assert!(a.stop.is_completed() && b.stop.is_completed());
    let (ma, mb) = (&a.metrics, &b.metrics);
    let times = |m: &smc_sim::Metrics| {
        [
            m.reaching_time,
            m.convergence_time_1e2,
            m.convergence_time_1e3,
        ]
        .map(|x| x.expect("reached and converged"))
    };
    for (x, y) in times(ma).into_iter().zip(times(mb)) {
        assert!(rel(x, y) <= 1e-9, "time {x} vs {y}");
    }
    assert_eq!(ma.max_abs_u.len(), 2);
    for (x, y) in ma.max_abs_u.iter().zip(&mb.max_abs_u) {
        assert!(rel(*x, *y) <= 1e-9, "max |u| {x} vs {y}");
    }
    let (ka, kb) = (ma.final_kappa_hat.unwrap(), mb.final_kappa_hat.unwrap());
    assert!(rel(ka, kb) <= 1e-9, "final κ̂ {ka} vs {kb}");
    assert!(ka > 1.0, "κ̂ adapted");
    assert_eq!(a.record.len(), b.record.len());
    for k in 0..a.record.len() {
        assert_eq!(a.record.z(k), b.record.z(k), "sample {k}");
        assert_eq!(a.record.u(k), b.record.u(k), "sample {k}");
    }
}

/// M(q) of the two-link arm of manipulator-expr.toml, by hand from the physical parameters.
fn arm(m2: f64, q2: f64) -> (Matrix2<f64>, f64, f64, f64) {
    let (m1, l1, lc1, lc2, i1, i2, g0) = (
        1.0,
        1.0,
        0.5,
        0.5,
        0.083_333_333_333_333_3,
        0.083_333_333_333_333_3,
        9.81,
    );
    let a1 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2);
    let a2 = m2 * l1 * lc2;
    let a3 = i2 + m2 * lc2 * lc2;
    let c = q2.cos();
    let m = Matrix2::new(a1 + 2.0 * a2 * c, a3 + a2 * c, a3 + a2 * c, a3);
    let g1 = (m1 * lc1 + m2 * l1) * g0;
    let g2 = m2 * lc2 * g0;
    (m, a2, g1, g2)
}

/// The manipulator's expressions are M(q) q̈ + C q̇ + G = u: checked against M⁻¹ from nalgebra
/// at several states, for the design model (m2 = 1) and the truth plant (m2 = 1.3, d = 0 at
/// zero velocity so the truth plant's right-hand side is f + B2 u there).
#[test]
fn manipulator_expressions_match_the_equations_of_motion() {
    let sc = load(&shipped("manipulator-expr.toml")).unwrap();
    let model = build::build_model(&sc).unwrap();
    assert!(!model.constant_input(), "B2 = M(q)⁻¹ depends on q2");
    let mut truth = build::build_plant(&sc).unwrap();
    let states = [
        [0.5, -0.3, 0.0, 0.0],
        [1.2, 2.0, 0.7, -1.1],
        [-2.5, 0.4, -3.0, 2.0],
    ];
    for z in states {
        let (q1, q2, w1, w2) = (z[0], z[1], z[2], z[3]);
        let check = |m2: f64, f: &[f64], b: &[f64]| {
            let (m, a2, g1, g2) = arm(m2, q2);
            let minv = m.try_inverse().unwrap();
            let h = Vector2::new(
                -a2 * q2.sin() * (2.0 * w1 * w2 + w2 * w2) + g1 * q1.cos() + g2 * (q1 + q2).cos(),
                a2 * q2.sin() * w1 * w1 + g2 * (q1 + q2).cos(),
            );
            let acc = -minv * h;
            assert_eq!(&f[..2], &[w1, w2]);
            for i in 0..2 {
                assert!(
                    rel(f[2 + i], acc[i]) < 1e-12,
                    "m2 = {m2}, z = {z:?}: f{} {} vs {}",
                    3 + i,
                    f[2 + i],
                    acc[i]
                );
                for j in 0..2 {
                    // column-major n×m B* = [0; M⁻¹]
                    assert_eq!(b[j * 4 + i], 0.0);
                    let got = b[j * 4 + 2 + i];
                    assert!(
                        rel(got, minv[(i, j)]) < 1e-12,
                        "B2[{i}][{j}] {got} vs {}",
                        minv[(i, j)]
                    );
                }
            }
        };
        let (mut f, mut b) = ([0.0; 4], [0.0; 8]);
        model.drift(0.0, &z, &mut f);
        model.input_matrix_at(0.0, &z, &mut b);
        check(1.0, &f, &b);
        if w1 == 0.0 && w2 == 0.0 {
            // the truth plant at u = e_j: f + B2 e_j (its friction d is 0 at rest)
            let (m, _, g1, g2) = arm(1.3, q2);
            let minv = m.try_inverse().unwrap();
            let h = Vector2::new(g1 * q1.cos() + g2 * (q1 + q2).cos(), g2 * (q1 + q2).cos());
            for j in 0..2 {
                let mut u = [0.0; 2];
                u[j] = 1.0;
                let mut dz = [0.0; 4];
                truth.rhs(0.0, &z, PlantInput { u: &u, s: &[] }, &mut dz);
                let want = minv * (Vector2::new(u[0], u[1]) - h);
                for i in 0..2 {
                    assert!(
                        rel(dz[2 + i], want[i]) < 1e-12,
                        "truth ż{} {} vs {}",
                        3 + i,
                        dz[2 + i],
                        want[i]
                    );
                }
                // the model's value differs: the payload is uncertainty
                let (mut fm, mut bm) = ([0.0; 4], [0.0; 8]);
                model.drift(0.0, &z, &mut fm);
                model.input_matrix_at(0.0, &z, &mut bm);
                let nominal = fm[2] + bm[j * 4 + 2];
                assert!(rel(nominal, dz[2]) > 1e-3, "{nominal} vs {}", dz[2]);
            }
        }
    }
}

/// The shipped expression plants beside Lorenz: both run to the end, reach s = 0 and regulate z.
#[test]
fn shipped_expression_plants_run_and_converge() {
    for file in ["manipulator-expr.toml", "chua-expr.toml"] {
        let sc = load(&shipped(file)).unwrap();
        build::check_assumptions(&sc).unwrap();
        let out = simulate(&sc);
        assert!(out.stop.is_completed(), "{file}: {:?}", out.stop);
        let m = &out.metrics;
        assert!(m.reaching_time.is_some(), "{file}: s = 0 not reached");
        assert!(
            m.convergence_time_1e3.is_some(),
            "{file}: ‖z‖ not below 1e-3"
        );
        assert!(
            m.final_norm_z < 1e-4,
            "{file}: final ‖z‖ = {}",
            m.final_norm_z
        );
    }
}

const SMALL: &str = r#"
name = "small"
[plant]
system = "custom"
drift = ["z2", "-k*sin(z1) - 0.1*z2"]
inputs = 1
[plant.params]
k = 2.0
[plant.truth_params]
k = 3.0
[uncertainty]
kind = "expression"
d = ["0.5*cos(t)*sqrt(abs(s1)) + 0.1*u1"]
scale = 2.0
[surface]
kind = "linear"
upsilon = [[1.0]]
[controller]
law = "smc-sat"
k = 5.0
phi = 0.01
[simulation]
t_final = 0.5
initial_state = [1.0, 0.0]
"#;

/// The truth plant uses `[plant.truth_params]` and `scale · d(t, z, u, s)`; the model the
/// controller sees uses `[plant.params]` and no d: checked against the formulas by hand.
#[test]
fn truth_plant_takes_truth_params_and_the_scaled_uncertainty() {
    let sc = parse(Path::new("small.toml"), SMALL).unwrap();
    let model = build::build_model(&sc).unwrap();
    assert!(model.constant_input());
    let mut plant = build::build_plant(&sc).unwrap();
    let (t, z, u, s) = (0.4, [0.8, -0.6], [1.5], [0.3]);
    let mut f = [0.0; 2];
    model.drift(t, &z, &mut f);
    assert_eq!(f, [-0.6, -2.0 * 0.8f64.sin() - 0.1 * -0.6]);
    let mut dz = [0.0; 2];
    plant.rhs(t, &z, PlantInput { u: &u, s: &s }, &mut dz);
    let d = 2.0 * (0.5 * t.cos() * 0.3f64.sqrt() + 0.1 * 1.5);
    let want = -3.0 * 0.8f64.sin() - 0.1 * -0.6 + (1.5 + d);
    assert_eq!(dz[0], -0.6);
    assert!(rel(dz[1], want) < 1e-15, "{} vs {want}", dz[1]);
}

/// An input gain that reads the state is state-dependent (`input_matrix_at`), one that reads
/// only parameters is constant; B2's rows are the file's rows.
#[test]
fn input_gain_constant_or_state_dependent() {
    let text = SMALL.replace("inputs = 1", "b2 = [[\"k + z1^2\"]]");
    let sc = parse(Path::new("small.toml"), &text).unwrap();
    let model = build::build_model(&sc).unwrap();
    assert!(!model.constant_input());
    let mut b = [0.0; 2];
    model.input_matrix_at(0.0, &[3.0, 1.0], &mut b);
    assert_eq!(b, [0.0, 11.0]);
    model.input_matrix(&mut b);
    assert_eq!(b, [0.0, 2.0], "the reference value at z = 0");
    let text = SMALL.replace("inputs = 1", "b2 = [[\"2*k\"]]");
    let sc = parse(Path::new("small.toml"), &text).unwrap();
    let model = build::build_model(&sc).unwrap();
    assert!(model.constant_input());
    model.input_matrix(&mut b);
    assert_eq!(b, [0.0, 4.0]);
}
