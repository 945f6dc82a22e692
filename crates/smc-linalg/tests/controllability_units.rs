//! Issue 17 item 14: the Assumption 1 verdict must not depend on the units of the states or
//! the inputs (a diagonal change of coordinates x = T x̃, u = S ũ).

mod common;

use common::*;
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;
use smc_linalg::*;

#[test]
fn change_of_state_units_keeps_the_verdict() {
    // A = [[1, 1], [0, 2]], B = [0; 1] with x2 measured in units 1e4 times larger.
    let a = dmatrix![1.0, 1e4; 0.0, 2.0];
    let b = dmatrix![0.0; 1e-4];
    let r = controllability(&a, &b, Tolerance::Auto).unwrap();
    assert!(r.is_controllable(), "{r}");
    assert!(check_controllable(&a, &b, Tolerance::Auto).is_ok());
    // the scaling used is in the report: powers of two, here the input is rescaled by ≈ 1e8
    // (equivalent to x2 → 1e-4·x2: both lift B to the size of the coupling 1e4)
    let sc = &r.scaling;
    assert_eq!((sc.state.len(), sc.input.len()), (2, 1));
    for v in sc.state.iter().chain(&sc.input) {
        assert_eq!(v.log2().fract(), 0.0, "{v} not a power of two");
    }
    assert!(!sc.is_identity());
    assert!(sc.spread() >= 2f64.powi(20), "{sc}");
    assert!(r.to_string().contains("scaling"), "{r}");
    // the original units give the same verdict
    let r0 = controllability(
        &dmatrix![1.0, 1.0; 0.0, 2.0],
        &dmatrix![0.0; 1.0],
        Tolerance::Auto,
    )
    .unwrap();
    assert!(r0.is_controllable(), "{r0}");
}

#[test]
fn scaling_keeps_exactly_uncontrollable_modes() {
    // A = [[1, 1e4], [0, 2]], B = [1e-4; 0]: the mode 2 is not reached in any units.
    let r = controllability(
        &dmatrix![1.0, 1e4; 0.0, 2.0],
        &dmatrix![1e-4; 0.0],
        Tolerance::Auto,
    )
    .unwrap();
    let bad: Vec<_> = r.uncontrollable_modes().collect();
    assert_eq!(bad.len(), 1, "{r}");
    assert_eq!(bad[0].eigenvalue.re, 2.0);
    // the balanced test is also used by the CARE's stabilizability check
    let e = care(
        &dmatrix![1.0, 1e4; 0.0, 2.0],
        &dmatrix![1e-4; 0.0],
        &DMatrix::<f64>::identity(2, 2),
        &dmatrix![1.0],
    )
    .unwrap_err();
    assert!(matches!(e, LinalgError::NotStabilizable { .. }), "{e}");
}

/// Random unit changes: 10^u with u ∈ [−6, 6] per state and per input.
fn units(k: usize) -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(-6.0..6.0f64, k).prop_map(|u| u.iter().map(|e| 10f64.powf(*e)).collect())
}

/// (T⁻¹ A T, T⁻¹ B S).
fn change_units(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    t: &[f64],
    s: &[f64],
) -> (DMatrix<f64>, DMatrix<f64>) {
    let a2 = DMatrix::from_fn(a.nrows(), a.ncols(), |i, j| a[(i, j)] * t[j] / t[i]);
    let b2 = DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)] * s[j] / t[i]);
    (a2, b2)
}

/// Independent robustness check: the Kalman matrix (blocks normalised) is far from rank loss.
fn robustly_controllable(a: &DMatrix<f64>, b: &DMatrix<f64>) -> bool {
    let (n, m) = (a.nrows(), b.ncols());
    let mut kal = DMatrix::zeros(n, n * m);
    let mut blk = b.clone();
    for j in 0..n {
        let nb = blk.norm();
        if nb == 0.0 {
            return false;
        }
        kal.columns_mut(j * m, m).copy_from(&(&blk / nb));
        blk = a * &blk;
    }
    let Some(svd) = kal.try_svd(false, false, f64::EPSILON, 10_000) else {
        return false;
    };
    let sv = svd.singular_values;
    let smin = sv.iter().cloned().fold(f64::INFINITY, f64::min);
    let smax = sv.iter().cloned().fold(0.0, f64::max);
    smin > 1e-3 * smax
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn controllable_pairs_stay_controllable_in_any_units(
        seed in (mat(5, 5), mat(5, 2), units(5), units(2)),
        n in 2usize..=5,
        m in 1usize..=2,
    ) {
        let (a, b, t, s) = seed;
        let a = a.view((0, 0), (n, n)).into_owned() * 2.0;
        let b = b.view((0, 0), (n, m)).into_owned();
        prop_assume!(robustly_controllable(&a, &b));
        prop_assert!(controllability(&a, &b, Tolerance::Auto).unwrap().is_controllable());
        let (a2, b2) = change_units(&a, &b, &t[..n], &s[..m]);
        let r = controllability(&a2, &b2, Tolerance::Auto).unwrap();
        prop_assert!(r.is_controllable(), "units {:?} {:?}\n{}", t, s, r);
    }

    #[test]
    fn hidden_modes_stay_hidden_in_any_units(
        nc in 1usize..=4,
        seed in (mat(4, 4), mat(4, 2), similarity(5), units(5), units(2)),
        lam in -3.0..3.0f64,
        m in 1usize..=2,
    ) {
        let (ac, bc, sim, t, s) = seed;
        let n = nc + 1;
        let ac = ac.view((0, 0), (nc, nc)).into_owned() * 2.0;
        let bc = bc.view((0, 0), (nc, m)).into_owned();
        let sim = sim.view((0, 0), (n, n)).into_owned();
        prop_assume!(cond(&sim) < 50.0);
        prop_assume!(eig(&ac).iter().all(|z| (z - nalgebra::Complex::new(lam, 0.0)).norm() > 0.2));
        prop_assume!(robustly_controllable(&ac, &bc));
        let mut a0 = DMatrix::zeros(n, n);
        a0.view_mut((0, 0), (nc, nc)).copy_from(&ac);
        a0[(nc, nc)] = lam;
        let mut b0 = DMatrix::zeros(n, m);
        b0.view_mut((0, 0), (nc, m)).copy_from(&bc);
        let a = &sim * a0 * sim.clone().try_inverse().unwrap();
        let b = &sim * &b0;
        let (a2, b2) = change_units(&a, &b, &t[..n], &s[..m]);
        let r = controllability(&a2, &b2, Tolerance::Auto).unwrap();
        let bad: Vec<_> = r.uncontrollable_modes().collect();
        prop_assert_eq!(bad.len(), 1, "{}", r);
        prop_assert!((bad[0].eigenvalue.re - lam).abs() < 1e-6 * (1.0 + lam.abs()), "{}", r);
    }
}

/// The linearised cart-pole ẋ = A x + B u (states cart position, velocity, pole angle, rate;
/// M = 1 kg, m = 0.1 kg, l = 0.5 m, g = 9.81 m/s²): controllable (Kalman matrix by hand:
/// B = [0, 1, 0, −2], AB = [1, 0, −2, 0], A²B = [0, 1.962, 0, −43.164], A³B = [1.962, 0,
/// −43.164, 0], rank 4), with B outside regular form.
fn cart_pole() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        dmatrix![0.0, 1.0, 0.0, 0.0; 0.0, 0.0, -0.981, 0.0; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, 21.582, 0.0],
        dmatrix![0.0; 1.0; 0.0; -2.0],
    )
}

#[test]
fn rounding_noise_in_a_computed_regular_form_keeps_the_verdict() {
    let (a, b) = cart_pole();
    assert!(controllability(&a, &b, Tolerance::Auto)
        .unwrap()
        .is_controllable());
    // A* = T A T⁻¹ has ~1e-16 where the exact A* has zeros (its first column is zero up to
    // rounding); balancing against that noise once scaled z1 by 2^28 and reported the double
    // eigenvalue 0 as uncontrollable (σ_min 7.6e-9).
    let rf = RegularForm::new(&a, &b).unwrap();
    let col0: f64 = rf.a_star().column(0).norm();
    assert!(
        col0 > 0.0 && col0 < 1e-14,
        "the test needs a noise column, got {col0:e}"
    );
    let r = controllability(rf.a_star(), rf.b_star(), Tolerance::Auto).unwrap();
    assert!(r.is_controllable(), "{r}");
    assert!(r.scaling.spread() < 2f64.powi(8), "{}", r.scaling);
    for md in &r.modes {
        assert!(md.sigma_min > 1e-3, "{r}");
    }
    // the same pair with the noise flushed to exact zeros gets the same scaling
    let clean = rf.a_star().map(|x| if x.abs() < 1e-14 { 0.0 } else { x });
    let r0 = controllability(&clean, rf.b_star(), Tolerance::Auto).unwrap();
    assert_eq!(r0.scaling, r.scaling);
}
