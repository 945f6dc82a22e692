//! Regression: nalgebra's unbounded `complex_eigenvalues` looped forever on −ℓ(BᵀB)⁻¹BᵀB ≈ −ℓI
//! for this B (found by the smc-cli scenario fuzzer,
//! `crates/smc-cli/tests/bad/ndo-observer-eigenvalues-do-not-converge.toml`). The bounded
//! iteration must return: either eigenvalues that are right, or `None`.

use nalgebra::{dmatrix, DMatrix};
use smc_linalg::{eigenvalues_bounded, spectral_abscissa, LinalgError, EIGEN_MAX_SWEEPS};

#[test]
fn near_identity_observer_matrix_terminates() {
    let b: DMatrix<f64> = dmatrix![
        0.0, 0.0, 0.0;
        1.0, -1.37936881347222, 0.0;
        -1.0, 0.0, 1.0;
        0.8582018347317806, 0.0, -1.0670761500274508
    ];
    let ell = 100f64.ln() / 0.5;
    let btb = b.transpose() * &b;
    let lb = btb.clone().try_inverse().unwrap() * b.transpose() * &b * ell;
    // `None` (no convergence within the sweep limit) is an acceptable answer: reported, not a hang.
    if let Some(ev) = eigenvalues_bounded(&(-&lb)) {
        // −ℓ(BᵀB)⁻¹BᵀB = −ℓI up to rounding: every eigenvalue is −ℓ to 1e-9 relative.
        assert_eq!(ev.len(), 3);
        for z in ev.iter() {
            assert!(
                (z.re + ell).abs() <= 1e-9 * ell && z.im.abs() <= 1e-9 * ell,
                "{z}"
            );
        }
    }
}

#[test]
fn ordinary_matrix_eigenvalues_are_right() {
    assert_eq!(eigenvalues_bounded(&DMatrix::zeros(0, 0)).unwrap().len(), 0);
    // Companion matrix of (λ + 1)(λ + 2)(λ + 3) = λ³ + 6λ² + 11λ + 6.
    let m = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -6.0, -11.0, -6.0];
    let mut re: Vec<f64> = eigenvalues_bounded(&m)
        .unwrap()
        .iter()
        .map(|z| z.re)
        .collect();
    re.sort_by(f64::total_cmp);
    for (got, want) in re.iter().zip([-3.0, -2.0, -1.0]) {
        assert!((got - want).abs() < 1e-10, "{got} vs {want}");
    }
}

#[test]
fn spectral_abscissa_is_the_largest_real_part() {
    let m = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -6.0, -11.0, -6.0];
    let a = spectral_abscissa(&m).unwrap();
    assert!((a + 1.0).abs() < 1e-10, "{a}");
    // Complex pair 1 ± 2i.
    let r = dmatrix![1.0, -2.0; 2.0, 1.0];
    assert!((spectral_abscissa(&r).unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(
        spectral_abscissa(&DMatrix::<f64>::zeros(0, 0)).unwrap(),
        f64::NEG_INFINITY
    );
}

#[test]
fn spectral_abscissa_errors_are_typed() {
    let e = spectral_abscissa(&DMatrix::<f64>::zeros(2, 3)).unwrap_err();
    assert!(
        matches!(
            e,
            LinalgError::NotSquare {
                rows: 2,
                cols: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = spectral_abscissa(&dmatrix![1.0, 0.0; f64::NAN, 1.0]).unwrap_err();
    match e {
        LinalgError::NonFinite {
            row, col, value, ..
        } => {
            assert_eq!((row, col), (1, 0));
            assert!(value.is_nan());
        }
        other => panic!("{other}"),
    }
    // The non-convergence error names the size and the sweep limit.
    let msg = LinalgError::EigenvaluesNoConvergence {
        n: 3,
        sweeps: EIGEN_MAX_SWEEPS,
    }
    .to_string();
    assert!(
        msg.contains("3×3") && msg.contains(&EIGEN_MAX_SWEEPS.to_string()),
        "{msg}"
    );
}
