//! Lyapunov and Riccati solvers: closed forms, a Kronecker reference, failure modes with
//! numbers, property tests and timings for n = 4, 16, 64.

mod common;

use common::*;
// The independent (unbounded nalgebra) reference, not the crate's own routine.
use common::spectral_abscissa;
use nalgebra::{dmatrix, DMatrix, Matrix1, Matrix2};
use proptest::prelude::*;
use smc_linalg::*;
use std::time::Instant;

/// Independent CARE residual (relative, same formula as documented).
fn care_res(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    x: &DMatrix<f64>,
) -> f64 {
    let g = b * r.clone().try_inverse().unwrap() * b.transpose();
    let res = a.transpose() * x + x * a - x * &g * x + q;
    res.norm() / (2.0 * a.norm() * x.norm() + g.norm() * x.norm_squared() + q.norm())
}

#[test]
fn scalar_lyapunov() {
    // 2 a x + q = 0 → x = −q / (2a)
    let s = lyapunov(&Matrix1::new(-2.0), &Matrix1::new(3.0)).unwrap();
    assert!((s.x[(0, 0)] - 0.75).abs() < 1e-15, "{}", s.x);
    assert!(s.residual < 1e-15);
}

#[test]
fn diagonal_and_companion_lyapunov() {
    let s = lyapunov(
        &dmatrix![-1.0, 0.0; 0.0, -2.0],
        &DMatrix::<f64>::identity(2, 2),
    )
    .unwrap();
    assert!((s.x - dmatrix![0.5, 0.0; 0.0, 0.25]).norm() < 1e-15);
    // companion A = [[0, 1], [−2, −3]] (λ = −1, −2), Q = I. By hand, entries of
    // A X + X Aᵀ = −I: (1,1) 2 x12 = −1; (2,2) 2(−2 x12 − 3 x22) = −1; (1,2) x22 − 2 x11 − 3 x12 = 0
    // → x12 = −1/2, x22 = 1/2, x11 = 1.
    let a = dmatrix![0.0, 1.0; -2.0, -3.0];
    let q = DMatrix::<f64>::identity(2, 2);
    let s = lyapunov(&a, &q).unwrap();
    assert!(
        (&s.x - dmatrix![1.0, -0.5; -0.5, 0.5]).norm() < 1e-14,
        "{}",
        s.x
    );
    let want = lyap_kron(&a, &q);
    assert!((&s.x - &want).norm() < 1e-14 * want.norm());
    let o = lyapunov_observability(&a, &q).unwrap();
    // AᵀX + XA + I = 0 with X = [[x11, x12], [x12, x22]]:
    // (1,1): −4 x12 + 1 = 0 → x12 = 1/4; (2,2): 2 x12 − 6 x22 + 1 = 0 → x22 = 1/4;
    // (1,2): x11 − 3 x12 − 2 x22 = 0 → x11 = 5/4.
    assert!((o.x - dmatrix![1.25, 0.25; 0.25, 0.25]).norm() < 1e-14);
}

#[test]
fn lyapunov_errors() {
    let e = lyapunov(
        &dmatrix![1.0, 0.0; 0.0, -1.0],
        &DMatrix::<f64>::identity(2, 2),
    )
    .unwrap_err();
    match e {
        LinalgError::NotHurwitz { re, .. } => assert_eq!(re, 1.0),
        other => panic!("{other:?}"),
    }
    assert!(e.to_string().contains("λ = 1 has Re λ = 1"), "{e}");
    // marginal: eigenvalues ±i
    assert!(matches!(
        lyapunov(
            &dmatrix![0.0, 1.0; -1.0, 0.0],
            &DMatrix::<f64>::identity(2, 2)
        ),
        Err(LinalgError::NotHurwitz { .. })
    ));
    assert!(matches!(
        lyapunov(
            &dmatrix![-1.0, 0.0; 0.0, -1.0],
            &dmatrix![1.0, 2.0; 0.0, 1.0]
        ),
        Err(LinalgError::NotSymmetric { what: "Q", .. })
    ));
    assert!(matches!(
        lyapunov(
            &dmatrix![-1.0, 0.0; 0.0, -1.0],
            &DMatrix::<f64>::identity(3, 3)
        ),
        Err(LinalgError::DimensionMismatch { what: "Q", .. })
    ));
    assert!(matches!(
        lyapunov(
            &dmatrix![-1.0, f64::NAN; 0.0, -1.0],
            &DMatrix::<f64>::identity(2, 2)
        ),
        Err(LinalgError::NonFinite {
            what: "A",
            row: 0,
            col: 1,
            ..
        })
    ));
}

#[test]
fn scalar_care_closed_form() {
    // 2 a x − (b²/r) x² + q = 0, stabilizing root x = r (a + √(a² + b² q / r)) / b².
    for &(a, b, q, r) in &[
        (1.0f64, 1.0f64, 1.0f64, 1.0f64),
        (-2.0, 0.5, 3.0, 0.1),
        (5.0, 2.0, 0.0, 4.0),
    ] {
        let want = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        let s = care(
            &Matrix1::new(a),
            &Matrix1::new(b),
            &Matrix1::new(q),
            &Matrix1::new(r),
        )
        .unwrap();
        assert!(
            (s.x[(0, 0)] - want).abs() < 1e-13 * want.abs().max(1.0),
            "a={a}: {} vs {want}",
            s.x
        );
        // closed loop a − b² x / r = −√(a² + b² q / r)
        let cl = -(a * a + b * b * q / r).sqrt();
        assert!((s.closed_loop_eigenvalues[0].re - cl).abs() < 1e-12 * cl.abs());
    }
}

#[test]
fn double_integrator_lqr() {
    // Known: X = [[√3, 1], [1, √3]], K = [1, √3], closed-loop poles −(√3 ± i)/2.
    let a = Matrix2::new(0.0, 1.0, 0.0, 0.0);
    let b = nalgebra::Vector2::new(0.0, 1.0);
    let s3 = 3f64.sqrt();
    let l = lqr(&a, &b, &Matrix2::identity(), &Matrix1::new(1.0)).unwrap();
    assert!(
        (&l.care.x - dmatrix![s3, 1.0; 1.0, s3]).norm() < 1e-13,
        "{}",
        l.care.x
    );
    assert!((&l.k - dmatrix![1.0, s3]).norm() < 1e-13, "{}", l.k);
    assert!(l.care.residual < 1e-15);
    for z in &l.care.closed_loop_eigenvalues {
        assert!((z.re + s3 / 2.0).abs() < 1e-12 && (z.im.abs() - 0.5).abs() < 1e-12);
    }
    assert!(l.to_string().contains("LQR gain"));
}

#[test]
fn paper_pairs_lqr_is_stabilizing() {
    for (a, b) in [examples::duffing_pair(), examples::lorenz_pair()] {
        let n = a.nrows();
        let m = b.ncols();
        let l = lqr(
            &a,
            &b,
            &DMatrix::<f64>::identity(n, n),
            &DMatrix::<f64>::identity(m, m),
        )
        .unwrap();
        assert!(l.care.residual < 1e-13, "{}", l.care);
        assert!(spectral_abscissa(&(&a - &b * &l.k)) < 0.0);
        assert!(
            care_res(
                &a,
                &b,
                &DMatrix::identity(n, n),
                &DMatrix::identity(m, m),
                &l.care.x
            ) < 1e-13
        );
    }
}

#[test]
fn stabilizable_but_uncontrollable_care() {
    // A = diag(−1, 1), B = [0; 1]: the mode −1 is unreachable but stable. Decoupled by hand:
    // x11 = 1/2 (scalar Lyapunov), x22 = 1 + √2 (scalar CARE), x12 = 0 since
    // (a1 + a2 − x22) x12 = 0 with a1 + a2 − x22 = −1 − √2 ≠ 0.
    let s = care(
        &dmatrix![-1.0, 0.0; 0.0, 1.0],
        &dmatrix![0.0; 1.0],
        &DMatrix::<f64>::identity(2, 2),
        &dmatrix![1.0],
    )
    .unwrap();
    let want = dmatrix![0.5, 0.0; 0.0, 1.0 + 2f64.sqrt()];
    assert!((&s.x - want).norm() < 1e-13, "{}", s.x);
    assert!(!controllability(
        &dmatrix![-1.0, 0.0; 0.0, 1.0],
        &dmatrix![0.0; 1.0],
        Tolerance::Auto
    )
    .unwrap()
    .is_controllable());
}

#[test]
fn care_failures_carry_numbers() {
    // not stabilizable: the unstable mode +1 is not reached
    let e = care(
        &dmatrix![1.0, 0.0; 0.0, -1.0],
        &dmatrix![0.0; 1.0],
        &DMatrix::<f64>::identity(2, 2),
        &dmatrix![1.0],
    )
    .unwrap_err();
    match &e {
        LinalgError::NotStabilizable { re, rank, n, .. } => {
            assert_eq!((*re, *rank, *n), (1.0, 1, 2));
        }
        other => panic!("{other:?}"),
    }
    assert!(
        e.to_string()
            .contains("mode λ = 1 (Re λ ≥ 0) has PBH rank 1 < 2"),
        "{e}"
    );
    // undetectable oscillator (Q = 0, A has ±i): Hamiltonian eigenvalues on the axis
    let e = care(
        &dmatrix![0.0, 1.0; -1.0, 0.0],
        &dmatrix![0.0; 1.0],
        &DMatrix::<f64>::zeros(2, 2),
        &dmatrix![1.0],
    )
    .unwrap_err();
    assert!(
        matches!(e, LinalgError::HamiltonianImaginaryAxis { .. }),
        "{e:?}"
    );
    assert!(e.to_string().contains("imaginary axis"), "{e}");
    // R not positive definite
    let e = care(
        &dmatrix![-1.0],
        &dmatrix![1.0],
        &dmatrix![1.0],
        &dmatrix![-2.0],
    )
    .unwrap_err();
    assert_eq!(
        e,
        LinalgError::NotPositiveDefinite {
            what: "R",
            min_eigenvalue: -2.0
        }
    );
    // shapes
    assert!(matches!(
        care(
            &dmatrix![-1.0],
            &dmatrix![1.0],
            &dmatrix![1.0],
            &DMatrix::<f64>::identity(2, 2)
        ),
        Err(LinalgError::DimensionMismatch { what: "R", .. })
    ));
    assert!(matches!(
        care(
            &dmatrix![-1.0],
            &DMatrix::<f64>::zeros(1, 0),
            &dmatrix![1.0],
            &DMatrix::<f64>::zeros(0, 0)
        ),
        Err(LinalgError::Empty { what: "B", .. })
    ));
}

/// A random Hurwitz matrix: M shifted left of its spectral abscissa by `margin`.
fn hurwitz(m: DMatrix<f64>, margin: f64) -> DMatrix<f64> {
    let n = m.nrows();
    let s = spectral_abscissa(&m);
    m - DMatrix::<f64>::identity(n, n) * (s + margin)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn lyapunov_matches_kronecker(
        n in 1usize..=8,
        seed in (mat(8, 8), mat(8, 8)),
        margin in 0.05..2.0f64,
    ) {
        let a = hurwitz(seed.0.view((0, 0), (n, n)).into_owned() * 2.0, margin);
        let c = seed.1.view((0, 0), (n, n)).into_owned();
        let q = &c * c.transpose();
        let s = lyapunov(&a, &q).unwrap();
        prop_assert!(s.residual <= 1e-9, "residual {}", s.residual);
        let want = lyap_kron(&a, &q);
        // Kronecker solve accuracy is limited by sep(A, −Aᵀ); margin ≥ 0.05 keeps it moderate
        prop_assert!((&s.x - &want).norm() <= 1e-8 * want.norm().max(1e-300) / margin, "{} vs {}", s.x, want);
        // symmetric and ⪰ 0 (Q ⪰ 0, A Hurwitz)
        prop_assert!((&s.x - s.x.transpose()).norm() == 0.0);
        let ev = s.x.clone().symmetric_eigen().eigenvalues;
        prop_assert!(ev.iter().all(|&l| l >= -1e-10 * s.x.norm()));
    }

    #[test]
    fn care_random_stabilizing(
        n in 1usize..=8,
        m in 1usize..=3,
        seed in (mat(8, 8), mat(8, 3), mat(8, 8), mat(3, 3)),
        shift in -1.0..1.0f64,
    ) {
        let m = m.min(n);
        let a = seed.0.view((0, 0), (n, n)).into_owned() * 2.0 + DMatrix::<f64>::identity(n, n) * shift;
        let b = seed.1.view((0, 0), (n, m)).into_owned();
        let c = seed.2.view((0, 0), (n, n)).into_owned();
        let q = &c * c.transpose() + DMatrix::<f64>::identity(n, n) * 0.1;
        let d = seed.3.view((0, 0), (m, m)).into_owned();
        let r = &d * d.transpose() + DMatrix::<f64>::identity(m, m) * 0.5;
        // stabilizable with margin (independent PBH via nalgebra SVD over unstable modes)
        let robust = eig(&a).iter().filter(|z| z.re >= -0.05).all(|z| {
            let mut pbh = DMatrix::<nalgebra::Complex<f64>>::zeros(n, n + m);
            for i in 0..n { for j in 0..n {
                pbh[(i, j)] = nalgebra::Complex::new(if i == j { z.re } else { 0.0 } - a[(i, j)], if i == j { z.im } else { 0.0 });
            } for j in 0..m { pbh[(i, n + j)] = nalgebra::Complex::new(b[(i, j)], 0.0); } }
            let sv = pbh.svd(false, false).singular_values;
            sv.iter().cloned().fold(f64::INFINITY, f64::min) > 1e-3
        });
        prop_assume!(robust);
        let l = lqr(&a, &b, &q, &r).unwrap();
        let x = &l.care.x;
        prop_assert!(l.care.residual <= 1e-9, "{}", l.care);
        prop_assert!(care_res(&a, &b, &q, &r, x) <= 1e-9);
        prop_assert!((x - x.transpose()).norm() <= 1e-14 * x.norm());
        // stabilizing (independent eigen-solver) and X ≻ 0 (Q ≻ 0)
        prop_assert!(spectral_abscissa(&(&a - &b * &l.k)) < 0.0);
        let ev = x.clone().symmetric_eigen().eigenvalues;
        prop_assert!(ev.iter().all(|&v| v > 0.0), "X eigenvalues {}", ev);
        // K = R⁻¹BᵀX
        let k = r.clone().try_inverse().unwrap() * b.transpose() * x;
        prop_assert!((&k - &l.k).norm() <= 1e-10 * k.norm().max(1.0));
    }
}

#[test]
fn timings_n_4_16_64() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    for &n in &[4usize, 16, 64] {
        let m = (n / 4).max(1);
        let a = mat(n, n).new_tree(&mut runner).unwrap().current() * (3.0 / (n as f64).sqrt());
        let b = mat(n, m).new_tree(&mut runner).unwrap().current();
        let q = DMatrix::<f64>::identity(n, n);
        let r = DMatrix::<f64>::identity(m, m);
        let ah = hurwitz(a.clone(), 0.5);
        let t0 = Instant::now();
        let ly = lyapunov(&ah, &q).unwrap();
        let t_lyap = t0.elapsed();
        let t0 = Instant::now();
        let l = lqr(&a, &b, &q, &r).unwrap();
        let t_lqr = t0.elapsed();
        println!(
            "n = {n:2}, m = {m:2}: lyapunov {:>9.3?} (residual {:.1e}, {} it), lqr {:>9.3?} (residual {:.1e}, {} it + {} Newton)",
            t_lyap, ly.residual, ly.iterations, t_lqr, l.care.residual, l.care.iterations, l.care.refinement_steps
        );
        assert!(ly.residual <= 1e-9 && l.care.residual <= 1e-9);
        assert!(spectral_abscissa(&(&a - &b * &l.k)) < 0.0);
        assert!(t_lyap.as_secs_f64() < 1.0 && t_lqr.as_secs_f64() < 1.0);
    }
}
