//! `system = "linear"` with a nonlinearity f(t, x) and a matched uncertainty d(t, x, u, s)
//! written as expressions in the file's coordinates x, `ẋ = A x + f + B (u + d)`, and run in
//! z = T x. Checked against the same plant transformed BY HAND into z and written as
//! `system = "custom"`; the design checks' linearization against a hand-derived Jacobian.

use std::path::{Path, PathBuf};

use smc_core::NominalModel;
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

/// The tail of both files: surface, law, integrator, horizon (the surface acts on z).
const COMMON: &str = r#"
[surface]
kind = "nonlinear"
upsilon = [[0.5773502691896258], [0.5773502691896258]]
lambda = [[1.0], [1.0]]
gamma = [[0.5], [0.5]]
alpha = 0.8

[controller]
law = "paper-asta"
k1 = 2.0
k2 = 0.2
k3 = 5.0
delta = 0.5
kappa0 = 1.0

[integrator]
kind = "rk4"
h = 1e-4

[simulation]
mode = "continuous"
t_final = 3.0
dt_out = 1e-2
divergence_bound = 1e4
"#;

/// The shipped example's plant, in x as the file gives it.
fn x_file() -> String {
    let text = std::fs::read_to_string(shipped("linear-x-expressions.toml")).unwrap();
    let plant = &text[text.find("[plant]").unwrap()..text.find("[surface]").unwrap()];
    format!(
        "name = \"x\"\n{plant}{}initial_state_x = [1.0, -1.0, 0.5]\n",
        COMMON
    )
}

/// The same plant transformed by hand: with B = [[1, 0], [1, 1], [0, 1]], T1 = [1, −1, 1]/√3,
/// T2 = (BᵀB)⁻¹Bᵀ = [[2, 1, −1], [−1, 1, 2]]/3 and x = T⁻¹ z = T1ᵀ z1 + B z2:
/// x1 = z1/√3 + z2, x2 = −z1/√3 + z2 + z3, x3 = z1/√3 + z3. The drift is ż = T (A x + f(x))
/// written row by row, B* = T B = [0; I] (`inputs = 2`), d at x(z). z(0) = T x(0).
fn z_file() -> String {
    let x1 = "(z1/sqrt(3) + z2)";
    let x2 = "(-z1/sqrt(3) + z2 + z3)";
    let x3 = "(z1/sqrt(3) + z3)";
    let sub = |e: &str| e.replace("x1", x1).replace("x2", x2).replace("x3", x3);
    // ẋ = A x + f(x), A = [[0.5, 1, 0], [−1, 0, 1], [0, 1, −0.5]]
    let xd1 = sub("(0.5*x1 + x2 + c*x2*x3 + 0.1*sin(x1))");
    let xd2 = sub("(-x1 + x3 + c*x2*x3 - 0.2*x1^3 - 0.1*sin(x1))");
    let xd3 = sub("(x2 - 0.5*x3 - 0.2*x1^3 + 0.1*sin(x1))");
    let drift = [
        format!("({xd1} - {xd2} + {xd3})/sqrt(3)"),
        format!("(2*{xd1} + {xd2} - {xd3})/3"),
        format!("(-{xd1} + {xd2} + 2*{xd3})/3"),
    ];
    let d = [
        sub("sqrt(norm(s1, s2))*(0.5*sin(2*t) + 0.2*x1)"),
        sub("sqrt(norm(s1, s2))*0.3*cos(x2) + 0.05*u1"),
    ];
    let x0 = [1.0, -1.0, 0.5];
    let s3 = 3f64.sqrt();
    let z0 = [
        (x0[0] - x0[1] + x0[2]) / s3,
        (2.0 * x0[0] + x0[1] - x0[2]) / 3.0,
        (-x0[0] + x0[1] + 2.0 * x0[2]) / 3.0,
    ];
    format!(
        r#"name = "z"
[plant]
system = "custom"
drift = ["{}", "{}", "{}"]
inputs = 2
[plant.params]
c = 0.3
[plant.truth_params]
c = 0.36
[uncertainty]
kind = "expression"
d = ["{}", "{}"]
{COMMON}initial_state = [{:?}, {:?}, {:?}]
"#,
        drift[0], drift[1], drift[2], d[0], d[1], z0[0], z0[1], z0[2]
    )
}

#[test]
fn x_expressions_give_the_run_of_the_hand_transformed_plant_in_z() {
    let sx = parse(Path::new("x.toml"), &x_file()).unwrap();
    let sz = parse(Path::new("z.toml"), &z_file()).unwrap();
    let (a, b) = (simulate(&sx), simulate(&sz));
    assert!(a.stop.is_completed() && b.stop.is_completed());
    assert_eq!(a.record.len(), b.record.len());
    // z is compared while ‖z‖∞ ≥ 1e-6. Below that the loop chatters at the rounding floor
    // (|z| ≈ 1e-8 at t = 3 s, where s/‖s‖^½ amplifies the last bits): measured, the records
    // differ by ≤ 4e-17 up to t = 2 s and by 6.5e-10 at t = 3 s with |z| = 7e-9 there.
    // u is compared to 1e-12 while ‖s‖ ≥ 1e-6 (reaching phase); on the sliding surface, with
    // ‖s‖ ≈ 1e-9 (RK4's floor for h = 1e-4), the recorded u differs by up to 1.3e-8 (measured)
    // through the unit vector s/‖s‖ and ‖s‖^(−½) of eq. (26)–(27), so the bound there is 1e-7.
    let (mut worst_z, mut reach_u, mut slide_u, mut peak, mut compared) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0);
    for k in 0..a.record.len() {
        let size = a.record.z(k).iter().fold(0.0f64, |m, p| m.max(p.abs()));
        if size < 1e-6 {
            break;
        }
        compared += 1;
        for (p, q) in a.record.z(k).iter().zip(b.record.z(k)) {
            worst_z = worst_z.max((p - q).abs());
            peak = peak.max(p.abs());
        }
        let s_norm = a.record.s(k).iter().fold(0.0f64, |m, p| m.max(p.abs()));
        for (p, q) in a.record.u(k).iter().zip(b.record.u(k)) {
            if s_norm >= 1e-6 {
                reach_u = reach_u.max((p - q).abs() / (1.0 + p.abs()));
            } else {
                slide_u = slide_u.max((p - q).abs());
            }
        }
    }
    // the two differ only by rounding: T computed by smc-linalg vs √3 and thirds written by
    // hand, A* z + T f vs T (A x + f) summed in another order
    assert!(compared > 100, "{compared} samples above the floor");
    assert!(peak > 0.5, "the run moves: peak |z| = {peak}");
    assert!(worst_z <= 1e-12, "max |z_x − z_custom| = {worst_z:e}");
    assert!(
        reach_u <= 1e-12,
        "reaching: max relative |Δu| = {reach_u:e}"
    );
    assert!(slide_u <= 1e-7, "sliding: max |Δu| = {slide_u:e}");
    // below the floor both stay there
    for r in [&a.record, &b.record] {
        for k in compared..r.len() {
            assert!(r.z(k).iter().all(|p| p.abs() < 1e-6), "t = {}", r.t(k));
        }
    }
    let (ka, kb) = (
        a.metrics.final_kappa_hat.unwrap(),
        b.metrics.final_kappa_hat.unwrap(),
    );
    // κ̂ integrates ‖QB*‖‖s‖^½/(2δ), also over the chattering floor (‖s‖^½ ≈ 3e-5 there),
    // where the two runs' s differ: measured 9.9e-10 relative at t = 3 s
    assert!((ka - kb).abs() <= 1e-8 * ka, "κ̂ {ka} vs {kb}");
    // and the closed loop converges (the example's design works)
    assert!(a.metrics.final_norm_z < 1e-2, "{}", a.metrics.final_norm_z);
}

#[test]
fn linearization_is_a_star_plus_t_jacobian_t_inverse() {
    let sc = load(&shipped("linear-x-expressions.toml")).unwrap();
    let (a_lin, b) = build::pair(&sc).unwrap();
    // by hand: ∂f/∂x at 0 is 0.1·[1, −1, 1]ᵀ e1ᵀ (the bilinear and cubic terms vanish), so
    // T ∂f/∂x T⁻¹ = 0.1 (T [1, −1, 1]ᵀ)(e1ᵀ T⁻¹) = 0.1 [√3, 0, 0]ᵀ [1/√3, 1, 0]:
    // A*_lin = A* + [[0.1, 0.1√3, 0], 0, 0]
    let t = sc.plant.transform().unwrap();
    let smc_scenario::spec::PlantSpec::Linear { a: a_star, .. } = &sc.plant else {
        panic!("linear")
    };
    let s3 = 3f64.sqrt();
    let extra = [[0.1, 0.1 * s3, 0.0], [0.0; 3], [0.0; 3]];
    for i in 0..3 {
        for j in 0..3 {
            let want = a_star.get(i, j) + extra[i][j];
            assert!(
                (a_lin[(i, j)] - want).abs() <= 1e-15,
                "A*_lin[{i}][{j}] = {} vs {want}",
                a_lin[(i, j)]
            );
        }
    }
    // hand A11 = −2/3 (linear-general-form.toml) + 0.1
    assert!((a_lin[(0, 0)] - (-2.0 / 3.0 + 0.1)).abs() < 1e-14);
    assert_eq!(b.as_slice(), &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
    // the x Jacobian through the model is the hand one
    let model = build::LinearExprModel::new(&sc, &[("c".into(), 0.3)])
        .unwrap()
        .unwrap();
    let x = [0.4, -0.7, 1.1];
    let mut z = [0.0; 3];
    for (i, zi) in z.iter_mut().enumerate() {
        *zi = (0..3).map(|j| t.t.get(i, j) * x[j]).sum();
    }
    let (_, jx) = model.jacobian(0.0, &z);
    let (c, [x1, x2, x3]) = (0.3, x);
    let cs = 0.1 * x1.cos();
    let want = [
        [cs, c * x3, c * x2],
        [-0.6 * x1 * x1 - cs, c * x3, c * x2],
        [-0.6 * x1 * x1 + cs, 0.0, 0.0],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                (jx[(i, j)] - want[i][j]).abs() <= 1e-15,
                "∂f{}/∂x{} = {} vs {}",
                i + 1,
                j + 1,
                jx[(i, j)],
                want[i][j]
            );
        }
    }
}

#[test]
fn regular_form_b_with_f_runs_z_as_x() {
    // B = [0; 1]: T = I, the expressions read x = z directly; the drift is A z + f(t, z)
    let text = r#"
name = "regular"
[plant]
system = "linear"
a = [[0.0, 1.0], [-1.0, 0.0]]
b = [[0.0], [1.0]]
f = ["0", "a*sin(x1) + x1*x2"]
[plant.params]
a = 2.0
[surface]
kind = "linear"
upsilon = [[1.0]]
[controller]
law = "smc-tanh"
k = 3.0
phi = 0.05
[simulation]
t_final = 1.0
initial_state = [1.0, 0.0]
"#;
    let sc = parse(Path::new("r.toml"), text).unwrap();
    assert!(sc.plant.transform().is_none());
    let model = build::build_model(&sc).unwrap();
    let mut out = [0.0; 2];
    let z = [0.3, -0.2];
    model.drift(0.5, &z, &mut out);
    assert_eq!(out[0], z[1]);
    assert_eq!(out[1], -z[0] + (2.0 * z[0].sin() + z[0] * z[1]));
    let (a, _) = build::pair(&sc).unwrap();
    assert_eq!(
        a.as_slice(),
        &[0.0, 1.0, 1.0, 0.0],
        "A + ∂f/∂x at 0, column-major"
    );
    let out = simulate(&sc);
    assert!(out.stop.is_completed());
}
