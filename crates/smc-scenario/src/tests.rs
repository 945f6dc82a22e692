use std::path::Path;

use crate::parse;
use crate::spec::*;

const DUFFING: &str = r#"
name = "duffing"
[plant]
system = "duffing"
[uncertainty]
kind = "paper"
[surface]
upsilon = [[0.52]]
lambda = [[5.2]]
gamma = [[8.0]]
alpha = 0.85
[controller]
law = "paper-asta"
k1 = 15
k2 = 0.1
k3 = 0.1
delta = 0.85
kappa0 = 1.0
[integrator]
kind = "rk4"
h = 1e-4
[simulation]
t_final = 7.0
dt_out = 1e-3
initial_state = [1.0, -5.0]
"#;

fn p(text: &str) -> Result<Scenario, ScenarioError> {
    parse(Path::new("test.toml"), text)
}

fn err(text: &str) -> Diagnostic {
    match p(text) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.diagnostic().cloned().expect("diagnostic"),
    }
}

#[test]
fn paper_duffing_parses() {
    let s = p(DUFFING).unwrap();
    assert_eq!((s.n, s.m), (2, 1));
    assert_eq!(s.plant, PlantSpec::paper_duffing());
    assert!(matches!(s.controller, ControllerSpec::PaperAsta { gains, .. } if gains.k1 == 15.0));
    assert_eq!(s.simulation.dt_out, 1e-3);
}

#[test]
fn unknown_key_names_key_and_line() {
    let d = err(&DUFFING.replace("k3 = 0.1", "k3 = 0.1\nk9 = 1.0"));
    assert!(d.message.contains("k9"), "{d}");
    assert_eq!(d.pos.map(|p| p.line), Some(17), "{d}");
    assert_eq!(d.key, "controller.k9", "{d}");
}

#[test]
fn unknown_top_level_table() {
    let d = err(&format!("{DUFFING}\n[extra]\nx = 1\n"));
    assert!(d.message.contains("extra"), "{d}");
}

#[test]
fn negative_gain_rejected_with_key() {
    let d = err(&DUFFING.replace("k2 = 0.1", "k2 = -0.1"));
    assert_eq!(d.key, "controller.k2");
    assert!(d.message.contains("-0.1"), "{d}");
    assert_eq!(d.pos.map(|p| p.line), Some(15));
}

#[test]
fn alpha_outside_unit_interval() {
    for a in ["1.0", "0.0", "1.5", "-0.2"] {
        let d = err(&DUFFING.replace("alpha = 0.85", &format!("alpha = {a}")));
        assert_eq!(d.key, "surface.alpha", "{d}");
    }
}

#[test]
fn non_finite_rejected() {
    let d = err(&DUFFING.replace("lambda = [[5.2]]", "lambda = [[nan]]"));
    assert_eq!(d.key, "surface.lambda[0][0]", "{d}");
    let d = err(&DUFFING.replace("t_final = 7.0", "t_final = inf"));
    assert_eq!(d.key, "simulation.t_final", "{d}");
}

#[test]
fn wrong_matrix_shape() {
    let d = err(&DUFFING.replace("upsilon = [[0.52]]", "upsilon = [[0.52, 1.0]]"));
    assert!(d.key.starts_with("surface.upsilon"), "{d}");
    assert!(d.message.contains("1×1"), "{d}");
}

#[test]
fn wrong_initial_state_length() {
    let d = err(&DUFFING.replace("[1.0, -5.0]", "[1.0, -5.0, 3.0]"));
    assert_eq!(d.key, "simulation.initial_state");
    assert!(d.message.contains("expected 2"), "{d}");
}

#[test]
fn unknown_law_is_a_syntax_error_at_law() {
    let d = err(&DUFFING.replace("\"paper-asta\"", "\"magic\""));
    assert!(d.message.contains("magic"), "{d}");
    assert_eq!(d.pos.map(|p| p.line), Some(13), "{d}");
}

#[test]
fn missing_required_key() {
    let d = err(&DUFFING.replace("delta = 0.85\n", ""));
    assert!(d.message.contains("delta"), "{d}");
}

#[test]
fn sampled_mode_needs_ts_and_integer_ratio() {
    let d = err(&DUFFING.replace("t_final = 7.0", "t_final = 7.0\nmode = \"sampled\""));
    assert!(d.message.contains("ts"), "{d}");
    let d = err(&DUFFING.replace(
        "t_final = 7.0",
        "t_final = 7.0\nmode = \"sampled\"\nts = 2.5e-4",
    ));
    assert_eq!(d.key, "integrator.h", "{d}");
    let s = p(&DUFFING.replace(
        "t_final = 7.0",
        "t_final = 7.0\nmode = \"sampled\"\nts = 1e-3",
    ))
    .unwrap();
    assert_eq!(s.simulation.mode, Mode::Sampled { ts: 1e-3 });
}

#[test]
fn linear_plant_dimensions() {
    let text = DUFFING
        .replace(
            "system = \"duffing\"",
            "system = \"linear\"\na = [[0,1,0],[0,0,1],[1,2,3]]\nb = [[0],[0],[1]]",
        )
        .replace("[uncertainty]\nkind = \"paper\"", "")
        .replace("[[0.52]]", "[[1.0, 2.0]]")
        .replace("[[5.2]]", "[[1.0, 0.5]]")
        .replace("[[8.0]]", "[[0.0, 0.0]]")
        .replace("[1.0, -5.0]", "[1.0, 0.0, 0.0]");
    let s = p(&text).unwrap();
    assert_eq!((s.n, s.m), (3, 1));
    let d = err(&text.replace("b = [[0],[0],[1]]", "b = [[0],[1]]"));
    assert_eq!(d.key, "plant.b", "{d}");
}

#[test]
fn display_has_file_line_and_key() {
    let d = err(&DUFFING.replace("k1 = 15", "k1 = 0"));
    let shown = d.to_string();
    assert!(shown.starts_with("test.toml:14:"), "{shown}");
    assert!(shown.contains("`controller.k1`"), "{shown}");
}

/// The record of a run is bounded in bytes, not only in points: n = 60, m = 59 at the allowed
/// grid asked for 19 GB and aborted; now it is bad input at `simulation.dt_out`.
#[test]
fn record_bytes_are_bounded() {
    let n = 60;
    let m = 59;
    let row = |w: usize, entries: &[(usize, f64)]| {
        let v: Vec<String> = (0..w)
            .map(|j| {
                let x = entries.iter().find(|(k, _)| *k == j).map_or(0.0, |e| e.1);
                format!("{x:?}")
            })
            .collect();
        format!("[{}]", v.join(", "))
    };
    // A = −I with z1 driven by z2; inputs on the last m states (regular form, controllable).
    let a: Vec<String> = (0..n)
        .map(|i| {
            if i == 0 {
                row(n, &[(0, -1.0), (1, 1.0)])
            } else {
                row(n, &[(i, -1.0)])
            }
        })
        .collect();
    let b: Vec<String> = (0..n)
        .map(|i| {
            if i >= n - m {
                row(m, &[(i - (n - m), 1.0)])
            } else {
                row(m, &[])
            }
        })
        .collect();
    let text = format!(
        "[plant]\nsystem = \"linear\"\na = [{}]\nb = [{}]\n[surface]\nkind = \"linear\"\nupsilon = [{}]\n\
         [controller]\nlaw = \"smc-sign\"\nk = 1.0\n[simulation]\nt_final = 999.0\ndt_out = 1e-4\n\
         initial_state = [{}]\n",
        a.join(", "),
        b.join(", "),
        (0..m).map(|_| "[1.0]").collect::<Vec<_>>().join(", "),
        (0..n).map(|_| "0.1").collect::<Vec<_>>().join(", ")
    );
    let d = err(&text);
    assert_eq!(d.key, "simulation.dt_out", "{d}");
    assert!(d.message.contains("bytes"), "{d}");
    // The same plant on a coarse grid is accepted by the budget (and fails nowhere else).
    assert!(p(&text.replace("dt_out = 1e-4", "dt_out = 1.0")).is_ok());
}

#[test]
fn discretisation_key() {
    let sampled = "t_final = 7.0\nmode = \"sampled\"\nts = 1e-3";
    // default explicit
    let s = p(&DUFFING.replace("t_final = 7.0", sampled)).unwrap();
    assert_eq!(s.simulation.discretisation, Discretisation::Explicit);
    let s = p(&DUFFING.replace(
        "t_final = 7.0",
        &format!("{sampled}\ndiscretisation = \"implicit\""),
    ))
    .unwrap();
    assert_eq!(s.simulation.discretisation, Discretisation::Implicit);
    // continuous mode refuses it, at the key
    let d = err(&DUFFING.replace(
        "t_final = 7.0",
        "t_final = 7.0\ndiscretisation = \"implicit\"",
    ));
    assert_eq!(d.key, "simulation.discretisation", "{d}");
    assert!(d.message.contains("sampled"), "{d}");
    // an unknown value
    let d = err(&DUFFING.replace(
        "t_final = 7.0",
        &format!("{sampled}\ndiscretisation = \"trapezoidal\""),
    ));
    assert_eq!(d.key, "simulation.discretisation", "{d}");
}

/// Final κ̂ of the paper's Lorenz loop (eq. 26–28) in sampled mode, and its growth over
/// [1 s, 3 s] (after sliding onset at ≈ 0.36 s).
fn lorenz_kappa(ts: f64, implicit: bool) -> (f64, f64) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios/lorenz.toml");
    let mut sc = crate::load(&root).unwrap();
    sc.simulation.mode = Mode::Sampled { ts };
    sc.simulation.dt_out = ts;
    sc.integrator = IntegratorSpec::Rk4 { h: ts / 10.0 };
    if implicit {
        sc.simulation.discretisation = Discretisation::Implicit;
    }
    let built = crate::build::build(&sc).unwrap();
    let opts = crate::run::sim_options(&sc);
    let out = crate::run::simulate(&sc, built.plant, built.controller, &opts, &mut |_| {}).unwrap();
    assert!(out.stop.is_completed());
    let rec = &out.record;
    let k1 = (0..rec.len()).position(|k| rec.t(k) >= 1.0).unwrap();
    let kap = |k: usize| rec.w(k)[2];
    (kap(rec.len() - 1), kap(rec.len() - 1) - kap(k1))
}

/// κ̂ after sliding onset: the explicit law's keeps growing, the more the larger Ts; the
/// implicit law's moves only while a sample ends off the surface. Measured (docs/theory.md
/// table): growth over [1, 3] s explicit 0.026 (Ts = 1e-3) and 0.435 (1e-2); implicit exactly
/// 0 and 0.057; final κ̂ explicit 2.062 / 2.506, implicit 2.036 / 2.038.
#[test]
fn kappa_does_not_drift_with_ts_implicit() {
    let (ke3, ge3) = lorenz_kappa(1e-3, false);
    let (ke2, ge2) = lorenz_kappa(1e-2, false);
    let (ki3, gi3) = lorenz_kappa(1e-3, true);
    let (ki2, gi2) = lorenz_kappa(1e-2, true);
    println!("κ̂ growth over [1, 3] s: explicit {ge3:e} / {ge2:e}, implicit {gi3:e} / {gi2:e}");
    // explicit: grows, and more at the larger Ts
    assert!(ge2 > 5.0 * ge3 && ge3 > 0.0, "explicit {ge3} {ge2}");
    // implicit: none at Ts = 1e-3, a fifth of the explicit growth at 1e-2
    assert!(
        gi3.abs() < 0.1 * ge3 && gi2.abs() < 0.2 * ge2,
        "implicit {gi3} {gi2}"
    );
    // the final κ̂ hardly depends on Ts
    assert!(
        (ki2 - ki3).abs() < 0.1 * (ke2 - ke3),
        "implicit {ki3} {ki2}, explicit {ke3} {ke2}"
    );
}
