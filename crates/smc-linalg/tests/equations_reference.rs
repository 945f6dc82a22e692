//! CARE and Lyapunov solutions against 40-digit references (issue 17, items 13 and 15).
//!
//! The references are in `tests/data/equations_reference.txt`, written by
//! `tests/reference/equations_reference.py` (mpmath, 50 working digits: Newton–Kleinman for
//! the CARE, the Kronecker system for Lyapunov). Cargo does not run the script.

use nalgebra::DMatrix;
use smc_linalg::*;

/// One stored case.
struct Case {
    name: String,
    kind: String,
    a: DMatrix<f64>,
    b: Option<DMatrix<f64>>,
    q: DMatrix<f64>,
    r: Option<DMatrix<f64>>,
    x: DMatrix<f64>,
}

fn parse_matrix(vals: &[&str], rows: usize, cols: usize) -> DMatrix<f64> {
    assert_eq!(vals.len(), rows * cols, "wrong entry count");
    let v: Vec<f64> = vals.iter().map(|s| s.parse::<f64>().unwrap()).collect();
    DMatrix::from_row_slice(rows, cols, &v)
}

fn cases() -> Vec<Case> {
    let text = include_str!("data/equations_reference.txt");
    let mut out = Vec::new();
    for block in text.split("end\n").filter(|b| !b.trim().is_empty()) {
        let mut fields = std::collections::HashMap::new();
        for line in block.lines() {
            let mut it = line.split_whitespace();
            let key = it.next().unwrap();
            fields.insert(key, it.collect::<Vec<_>>());
        }
        let n: usize = fields["n"][0].parse().unwrap();
        let m: usize = fields.get("m").map_or(0, |v| v[0].parse().unwrap());
        let kind = fields["kind"][0].to_string();
        let care = kind == "care";
        out.push(Case {
            name: fields["case"][0].to_string(),
            a: parse_matrix(&fields["A"], n, n),
            b: care.then(|| parse_matrix(&fields["B"], n, m)),
            q: parse_matrix(&fields["Q"], n, n),
            r: care.then(|| parse_matrix(&fields["R"], m, m)),
            x: parse_matrix(&fields["X"], n, n),
            kind,
        });
    }
    out
}

fn rel_err(x: &DMatrix<f64>, want: &DMatrix<f64>) -> f64 {
    (x - want).norm() / want.norm()
}

/// Residual of the CARE relative to the sum of the norms of its terms, computed here
/// independently of the crate.
fn care_term_residual(c: &Case, x: &DMatrix<f64>) -> f64 {
    let (b, r) = (c.b.as_ref().unwrap(), c.r.as_ref().unwrap());
    let g = b * r.clone().try_inverse().unwrap() * b.transpose();
    let xa = x * &c.a;
    let xgx = x * &g * x;
    let res = xa.transpose() + &xa - &xgx + &c.q;
    res.norm() / (c.q.norm() + 2.0 * xa.norm() + xgx.norm())
}

/// Relative-error bound per CARE case against the 40-digit reference (what this solver
/// reaches; SciPy 1.17 for comparison in the comment).
fn care_bound(name: &str) -> f64 {
    match name {
        "weak_unstable_mode" => 1e-12, // SciPy 6.0e-12
        "cheap_control" => 1e-14,      // SciPy 2.2e-16
        "bad_units" => 1e-13,          // SciPy 2.6e-15
        "q_spread" => 1e-13,           // SciPy 4.9e-16
        "near_unstabilisable" => 1e-9, // SciPy 4.1e-10
        "well_conditioned" => 1e-14,   // SciPy 5.3e-15
        other => panic!("no bound for {other}"),
    }
}

#[test]
fn care_matches_40_digit_references() {
    let mut failures = Vec::new();
    for c in cases().iter().filter(|c| c.kind == "care") {
        let s = care(&c.a, c.b.as_ref().unwrap(), &c.q, c.r.as_ref().unwrap()).unwrap();
        let err = rel_err(&s.x, &c.x);
        let true_res = care_term_residual(c, &s.x);
        println!(
            "{:<22} rel err {:.2e}  reported residual {:.2e}  term residual {:.2e}  steps {}",
            c.name, err, s.residual, true_res, s.refinement_steps
        );
        if err > care_bound(&c.name) {
            failures.push(format!("{}: rel err {err:.2e}", c.name));
        }
        // the reported residual is the true one (same formula, independent arithmetic)
        if (s.residual - true_res).abs() > 0.5 * true_res.max(1e-17) {
            failures.push(format!(
                "{}: reported residual {:.2e} vs recomputed {true_res:.2e}",
                c.name, s.residual
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn care_reproducer_reports_its_true_residual() {
    // Issue 17 item 13: A = diag(2, −1), B = [1e-5; 1], Q = I, R = 1. Before the fix the
    // reported residual was 2e-17 while X had a relative error of 2.6e-7.
    let c = cases()
        .into_iter()
        .find(|c| c.name == "weak_unstable_mode")
        .unwrap();
    let s = care(&c.a, c.b.as_ref().unwrap(), &c.q, c.r.as_ref().unwrap()).unwrap();
    assert!(s.refinement_steps >= 1, "{s}");
    assert!(rel_err(&s.x, &c.x) <= 1e-12, "{:.2e}", rel_err(&s.x, &c.x));
    assert!(s.residual <= 1e-15, "{s}");
}

#[test]
fn lyapunov_matches_40_digit_references() {
    let mut failures = Vec::new();
    for c in cases().iter().filter(|c| c.kind == "lyap") {
        let s = lyapunov(&c.a, &c.q).unwrap();
        let err = rel_err(&s.x, &c.x);
        let res = (&c.a * &s.x + &s.x * c.a.transpose() + &c.q).norm()
            / (2.0 * c.a.norm() * s.x.norm() + c.q.norm());
        println!(
            "{:<22} rel err {:.2e}  reported residual {:.2e}  recomputed {:.2e}",
            c.name, err, s.residual, res
        );
        // Issue 17 item 15: SLICOT reaches 4e-17 on near_axis_rotation; 2e-11 before the fix.
        if res > 1e-15 {
            failures.push(format!("{}: residual {res:.2e}", c.name));
        }
        if err > 1e-12 {
            failures.push(format!("{}: rel err {err:.2e}", c.name));
        }
    }
    assert!(failures.is_empty(), "{failures:#?}");
}
