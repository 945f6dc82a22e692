//! Issue 17 item 16: a regular form built from an ill-conditioned B says so.

use nalgebra::dmatrix;
use smc_linalg::*;

#[test]
fn ill_conditioned_b_warns() {
    // cond(B) = 1e9: T2 = B⁺ and A* carry relative errors of order ε·cond(B) ≈ 2e-7.
    let a = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -1.0, -2.0, -3.0];
    let b = dmatrix![1.0, 0.0; 0.0, 1e-9; 0.0, 0.0];
    let rf = RegularForm::new(&a, &b).unwrap();
    let c = rf.input_condition();
    assert!((c / 1e9 - 1.0).abs() < 1e-6, "cond(B) = {c}");
    assert!(!rf.is_well_conditioned());
    let w = rf.warning().expect("a warning for cond(B) = 1e9");
    assert!(w.contains("cond(B) = 1e9"), "{w}");
    assert!(w.contains("6.7e7"), "{w}");
    assert!(rf.summary().contains(&w), "{}", rf.summary());
}

#[test]
fn well_conditioned_b_does_not_warn() {
    let (a, b) = examples::lorenz_pair();
    let rf = RegularForm::new(&a, &b).unwrap();
    assert_eq!(rf.input_condition(), 1.0);
    assert!(rf.is_well_conditioned());
    assert!(rf.warning().is_none());
    // just below and above the documented threshold
    let a = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -1.0, -2.0, -3.0];
    let lim = REGULAR_FORM_CONDITION_LIMIT;
    assert!((lim - 1.0 / f64::EPSILON.sqrt()).abs() < 1.0);
    let below = RegularForm::new(&a, &dmatrix![1.0, 0.0; 0.0, 2.0 / lim; 0.0, 0.0]).unwrap();
    assert!(below.is_well_conditioned(), "{}", below.input_condition());
    assert!(below.warning().is_none());
    let above = RegularForm::new(&a, &dmatrix![1.0, 0.0; 0.0, 0.5 / lim; 0.0, 0.0]).unwrap();
    assert!(!above.is_well_conditioned(), "{}", above.input_condition());
    assert!(above.warning().is_some());
}
