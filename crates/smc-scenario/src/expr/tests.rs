use super::*;

fn scope(params: &[(String, f64)]) -> Scope<'_> {
    Scope {
        layout: Layout { n: 3, m: 2 },
        allow_u: true,
        allow_s: true,
        params,
        what: "the test expression",
        state: 'z',
    }
}

fn eval1(text: &str, t: f64, z: &[f64], u: &[f64], s: &[f64]) -> f64 {
    let p = vec![("a".to_string(), 8.0), ("b".to_string(), 60.0)];
    let prog = compile_texts(&[text], scope(&p)).unwrap();
    let ev = Evaluator::new(prog);
    let mut out = [f64::NAN];
    ev.eval(t, z, u, s, &mut out);
    out[0]
}

fn err(text: &str) -> ExprError {
    let p = vec![("a".to_string(), 8.0)];
    let mut sc = scope(&p);
    sc.allow_u = false;
    sc.allow_s = false;
    compile_texts(&[text], sc).unwrap_err().1
}

#[test]
fn precedence_and_associativity() {
    let z = [2.0, 3.0, 5.0];
    assert_eq!(eval1("1 + 2*3", 0.0, &z, &[], &[]), 7.0);
    assert_eq!(eval1("2^3^2", 0.0, &z, &[], &[]), 512.0);
    assert_eq!(eval1("-z1^2", 0.0, &z, &[], &[]), -4.0);
    assert_eq!(eval1("(-z1)^2", 0.0, &z, &[], &[]), 4.0);
    assert_eq!(eval1("2^-1", 0.0, &z, &[], &[]), 0.5);
    assert_eq!(eval1("8 / 2 / 2", 0.0, &z, &[], &[]), 2.0);
    assert_eq!(eval1("10 - 3 - 2", 0.0, &z, &[], &[]), 5.0);
    assert_eq!(eval1("-a*z1 + a*z2", 0.0, &z, &[], &[]), 8.0);
    assert_eq!(eval1("z3^0.5", 0.0, &z, &[], &[]), 5f64.powf(0.5));
    assert_eq!(eval1("z2^4", 0.0, &z, &[], &[]), 81.0);
    assert_eq!(eval1("1.5e1 + .5 + 2E-1", 0.0, &z, &[], &[]), 15.7);
    assert_eq!(eval1("+z1", 0.0, &z, &[], &[]), 2.0);
}

#[test]
fn variables_functions_and_constants() {
    let (t, z, u, s) = (0.7, [0.3, -1.2, 2.5], [0.4, -0.9], [1e-3, -2e-3]);
    let got = eval1(
        "sqrt(norm(s1, s2)) * (0.5*z1*z1 + sin(2*t)*z1 + 0.2*z2 + z3 + t/6 + sin(2*t)^2) + 0.1*u1 + 0.5*u2",
        t, &z, &u, &s,
    );
    // the same arithmetic in Rust, in the same order
    let s2t = (2.0 * t).sin();
    let k = (s[0] * s[0] + s[1] * s[1]).sqrt().sqrt();
    let want = k * (0.5 * z[0] * z[0] + s2t * z[0] + 0.2 * z[1] + z[2] + t / 6.0 + s2t * s2t)
        + 0.1 * u[0]
        + 0.5 * u[1];
    assert_eq!(got.to_bits(), want.to_bits());
    assert_eq!(eval1("atan2(z1, z2)", t, &z, &u, &s), 0.3f64.atan2(-1.2));
    assert_eq!(
        eval1("min(z1, z2) + max(z1, z2)", t, &z, &u, &s),
        0.3 + -1.2
    );
    assert_eq!(
        eval1("sign(z2) + sign(0) + sat(z3) + sat(-0.5)", t, &z, &u, &s),
        -1.0 + 0.0 + 1.0 - 0.5
    );
    assert_eq!(eval1("hypot(3, z1)", t, &z, &u, &s), 3f64.hypot(0.3));
    use std::f64::consts::{E, PI};
    assert_eq!(
        eval1("norm(3, 4) + abs(z2) + pi - pi + e - e", t, &z, &u, &s),
        5.0 + 1.2 + PI - PI + E - E
    );
    assert!(eval1("exp(ln(z3)) - z3", t, &z, &u, &s).abs() < 1e-15);
    assert_eq!(
        eval1(
            "log10(1000) + cbrt(27) + floor(z2) + ceil(z2)",
            t,
            &z,
            &u,
            &s
        ),
        3.0 + 3.0 - 2.0 - 1.0
    );
    assert_eq!(
        eval1(
            "tanh(z1) + cosh(0) + sinh(0) + tan(0) + asin(0) + acos(1) + atan(0)",
            t,
            &z,
            &u,
            &s
        ),
        0.3f64.tanh() + 1.0
    );
    // tiny and huge arguments of norm stay finite
    assert_eq!(
        eval1("norm(1e-200, 1e-200)", t, &z, &u, &s),
        2f64.sqrt() * 1e-200
    );
    assert!(
        (eval1("norm(1e200, 1e200)", t, &z, &u, &s) / (2f64.sqrt() * 1e200) - 1.0).abs() < 1e-15
    );
}

#[test]
fn constants_fold_and_repeats_are_shared() {
    let p = vec![("a".to_string(), 8.0)];
    let prog = compile_texts(&["a*2 + 1", "sin(2*t)*z1 + sin(2*t)^2"], scope(&p)).unwrap();
    assert!(!prog.output_depends(0));
    assert!(prog.output_depends(1));
    // 2*t, sin (once), sin², then `sin*z1 + sin²` as one MulAdd: 4 instructions; nothing for
    // output 0
    assert_eq!(prog.instructions(), 4, "{prog:?}");
    let ev = Evaluator::new(prog);
    let mut out = [0.0; 2];
    ev.eval(0.3, &[2.0, 0.0, 0.0], &[], &[], &mut out);
    let s = 0.6f64.sin();
    assert_eq!(out, [17.0, s * 2.0 + s * s]);
}

/// The fusion of products into sums keeps the written arithmetic bit for bit, in every
/// operand position, and leaves a product that is read twice alone.
#[test]
fn fused_products_keep_the_bits() {
    let (z, t) = ([0.1f64, -2.3, 3.7], 0.9f64);
    let p = vec![("a".to_string(), 8.0), ("b".to_string(), 60.0)];
    let texts = [
        "z1*z2 + z3",
        "z3 + z1*z2",
        "z1*z2 - z3",
        "z3 - z1*z2",
        "z1*z3 - a*z2",
        "z1*t + z1*t*z2",
    ];
    let prog = compile_texts(&texts, scope(&p)).unwrap();
    let ev = Evaluator::new(prog);
    let mut out = [0.0; 6];
    ev.eval(t, &z, &[0.0, 0.0], &[0.0, 0.0], &mut out);
    let want = [
        z[0] * z[1] + z[2],
        z[2] + z[0] * z[1],
        z[0] * z[1] - z[2],
        z[2] - z[0] * z[1],
        z[0] * z[2] - 8.0 * z[1],
        z[0] * t + z[0] * t * z[1],
    ];
    for (g, w) in out.iter().zip(want) {
        assert_eq!(g.to_bits(), w.to_bits(), "{out:?} vs {want:?}");
    }
}

#[test]
fn errors_have_columns() {
    let e = err("z1 + * z2");
    assert_eq!(e.col, 6, "{e}");
    let e = err("z1 + zz2");
    assert_eq!(e.col, 6);
    assert!(e.message.contains("unknown variable `zz2`"), "{e}");
    let e = err("2*sinn(z1)");
    assert_eq!(e.col, 3);
    assert!(e.message.contains("unknown function `sinn`"), "{e}");
    let e = err("z1 + z4");
    assert_eq!(e.col, 6);
    assert!(e.message.contains("n = 3"), "{e}");
    let e = err("z1 - 0.1*u2");
    assert_eq!(e.col, 10);
    assert!(e.message.contains("may not depend on the input u"), "{e}");
    let e = err("sqrt(s1)");
    assert_eq!(e.col, 6);
    assert!(e.message.contains("sliding variable"), "{e}");
    let e = err("(z1 + 2");
    assert_eq!(e.col, 8);
    assert!(e.message.contains("`)`"), "{e}");
    let e = err("");
    assert_eq!(e.col, 1);
    let e = err("2z1");
    assert_eq!(e.col, 2);
    let e = err("z1 # 2");
    assert_eq!(e.col, 4);
    let e = err("atan2(z1)");
    assert_eq!(e.col, 1);
    assert!(e.message.contains("2 argument"), "{e}");
    let e = err("z1 ** 2");
    assert_eq!(e.col, 4);
    let e = err("sin z1");
    assert_eq!(e.col, 5);
    let e = err("sin + 1");
    assert!(e.message.contains("is a function"), "{e}");
    // columns count characters, not bytes
    let e = err("zα + 1");
    assert_eq!(e.col, 1);
    let e = err("1 + (((((z1");
    assert_eq!(e.col, 12);
    let deep = format!(
        "{}z1{}",
        "(".repeat(MAX_DEPTH + 5),
        ")".repeat(MAX_DEPTH + 5)
    );
    assert!(err(&deep).message.contains("nested deeper"));
}

#[test]
fn names_reserved() {
    for r in ["t", "z1", "u2", "s10", "sin", "norm", "pi", "e"] {
        assert!(is_reserved(r), "{r}");
    }
    for r in ["a", "z", "z0", "z01", "mass", "l1"] {
        assert!(!is_reserved(r), "{r}");
    }
}

/// A program with more than 256 registers runs over a slice (the fixed 256-register file is
/// for the smaller ones): same value as the same sum in Rust.
#[test]
fn large_programs_use_the_slice_registers() {
    let text = (1..=300)
        .map(|k| format!("z1*{k}.5"))
        .collect::<Vec<_>>()
        .join(" + ");
    let p = Vec::new();
    let prog = compile_texts(&[&text], scope(&p)).unwrap();
    assert!(prog.register_count() > 256, "{}", prog.register_count());
    let ev = Evaluator::new(prog);
    let mut out = [0.0];
    ev.eval(0.0, &[0.37, 0.0, 0.0], &[], &[], &mut out);
    let want = (1..=300).fold(None, |acc: Option<f64>, k| {
        let x = 0.37 * (k as f64 + 0.5);
        Some(acc.map_or(x, |a| a + x))
    });
    assert_eq!(out[0].to_bits(), want.unwrap().to_bits());
}

/// ∂/∂zⱼ of one expression by central differences with step `h`.
fn central(text: &str, t: f64, z: &[f64], u: &[f64], s: &[f64], h: f64) -> Vec<f64> {
    (0..z.len())
        .map(|j| {
            let (mut zp, mut zm) = (z.to_vec(), z.to_vec());
            zp[j] += h;
            zm[j] -= h;
            (eval1(text, t, &zp, u, s) - eval1(text, t, &zm, u, s)) / (2.0 * h)
        })
        .collect()
}

fn jac1(text: &str, t: f64, z: &[f64], u: &[f64], s: &[f64]) -> Vec<f64> {
    let p = vec![("a".to_string(), 8.0), ("b".to_string(), 60.0)];
    compile_texts(&[text], scope(&p))
        .unwrap()
        .jacobian(t, z, u, s)
}

#[test]
fn jacobian_of_every_operator_and_function_agrees_with_central_differences() {
    // a smooth point away from every kink and jump; every operator and function occurs
    let (t, z, u, s) = (0.7, [0.3, -0.45, 0.6], [0.4, -0.9], [0.2, -0.1]);
    let texts = [
        "z1 + z2 - z3",
        "z1*z2*z3 + a*z1 - z2/z3",
        "z1^2 + z2^3 + z3^4 + z3^-2 + z3^0.5 + z1^z3 + 2^z2",
        "-z1 + (z2 - 3*z3)*(z1 + t)",
        "sin(z1) + cos(z2) + tan(z3) + asin(z1) + acos(z2) + atan(z3)",
        "atan2(z1, z2) + sinh(z1) + cosh(z2) + tanh(z3)",
        "exp(z1) + ln(z3) + log(z3 + 1) + log10(z3) + sqrt(z3) + cbrt(z2)",
        "abs(z2) + sign(z1)*z2 + sat(z1) + floor(z1 + 2)*z3 + ceil(z2)*z1",
        "min(z1, z2) + max(z1, z3) + hypot(z1, z2) + norm(z1, z2, z3) + norm(z1, z3)",
        "u1*z1 + s2*z3^2 + b*t*z2",
    ];
    for text in texts {
        let exact = jac1(text, t, &z, &u, &s);
        let cd = central(text, t, &z, &u, &s, 1e-5);
        for (j, (e, c)) in exact.iter().zip(&cd).enumerate() {
            // central differences: O(h²) truncation + O(ε/h) rounding ≈ 1e-9 here
            assert!(
                (e - c).abs() <= 1e-7 * (1.0 + e.abs()),
                "{text}: ∂/∂z{} exact {e} vs central {c}",
                j + 1
            );
        }
    }
}

#[test]
fn jacobian_matches_hand_derivatives() {
    // the Lorenz drift: J = [[−a, a, 0], [b − z3, −1, −z1], [z2, z1, −c]]
    let p = vec![
        ("a".to_string(), 10.0),
        ("b".to_string(), 28.0),
        ("c".to_string(), 8.0 / 3.0),
    ];
    let prog = compile_texts(
        &["a*(z2 - z1)", "b*z1 - z2 - z1*z3", "z1*z2 - c*z3"],
        Scope {
            allow_u: false,
            allow_s: false,
            ..scope(&p)
        },
    )
    .unwrap();
    let z = [1.5, -2.0, 7.0];
    let j = prog.jacobian(0.0, &z, &[], &[]);
    let want = [
        -10.0,
        10.0,
        0.0,
        28.0 - 7.0,
        -1.0,
        -1.5,
        -2.0,
        1.5,
        -8.0 / 3.0,
    ];
    assert_eq!(j, want);
    // d/dz of z1^z3 = z3 z1^(z3−1) and z1^z3 ln z1; of atan2(z1, z2) = (z2, −z1)/(z1²+z2²)
    let z = [2.0, 3.0, 1.5];
    let j = jac1("z1^z3", 0.0, &z, &[], &[]);
    assert_eq!(
        j,
        vec![1.5 * 2f64.powf(0.5), 0.0, 2f64.powf(1.5) * 2f64.ln()]
    );
    let j = jac1("atan2(z1, z2)", 0.0, &z, &[], &[]);
    assert_eq!(j, vec![3.0 / 13.0, -2.0 / 13.0, 0.0]);
}

#[test]
fn jacobian_at_kinks_is_the_symmetric_derivative() {
    let z = [0.0, 1.0, -1.0];
    // abs, norm, hypot at 0: 0 (what central differences give there, for any step)
    assert_eq!(jac1("abs(z1)", 0.0, &z, &[], &[])[0], 0.0);
    assert_eq!(central("abs(z1)", 0.0, &z, &[], &[], 1e-3)[0], 0.0);
    assert_eq!(jac1("norm(z1, 0*z2)", 0.0, &z, &[], &[])[0], 0.0);
    assert_eq!(jac1("hypot(z1, z1)", 0.0, &z, &[], &[])[0], 0.0);
    // sat at ±1: the mean of 1 and 0; a central difference with any step < 1 gives 1/2 too
    // (a power-of-two step, so that the difference quotient has no rounding)
    assert_eq!(jac1("sat(z2)", 0.0, &z, &[], &[])[1], 0.5);
    assert_eq!(central("sat(z2)", 0.0, &z, &[], &[], 0.0009765625)[1], 0.5);
    assert_eq!(jac1("sat(z3)", 0.0, &z, &[], &[])[2], 0.5);
    // min/max at a tie: the mean of the arguments' derivatives
    assert_eq!(jac1("max(z1, 2*z1)", 0.0, &z, &[], &[])[0], 1.5);
    assert_eq!(
        central("max(z1, 2*z1)", 0.0, &z, &[], &[], 0.0009765625)[0],
        1.5
    );
    // jumps count as 0; sqrt at 0 has no derivative (reported by the caller)
    assert_eq!(
        jac1("sign(z1) + floor(z2)", 0.0, &z, &[], &[]),
        vec![0.0; 3]
    );
    assert_eq!(jac1("sqrt(z1)", 0.0, &z, &[], &[])[0], f64::INFINITY);
    // an infinite partial along another state does not poison this one
    assert_eq!(jac1("sqrt(z1) + 3*z2", 0.0, &z, &[], &[])[1], 3.0);
}

#[test]
fn x_letter_states() {
    let p: Vec<(String, f64)> = Vec::new();
    let sc = Scope {
        state: 'x',
        ..scope(&p)
    };
    let prog = compile_texts(&["x1*x2 + u1", "x3"], sc).unwrap();
    let mut out = [0.0; 2];
    Evaluator::new(prog).eval(0.0, &[2.0, 3.0, 4.0], &[1.0, 0.0], &[], &mut out);
    assert_eq!(out, [7.0, 4.0]);
    let e = compile_texts(&["z1"], sc).unwrap_err().1;
    assert!(e.message.contains("coordinates x"), "{}", e.message);
    assert!(is_x_variable("x2") && !is_x_variable("x0") && !is_x_variable("xa"));
    assert!(!is_reserved("x1"));
}
