//! Continuous algebraic Riccati equation by the matrix sign function, and the PBH test.
//!
//! Interim pure-Rust solver until `smc_linalg::care` lands; kept afterwards as an independent
//! cross-check (different algorithm).

use crate::{check_shape, LmiError};
use nalgebra::{Complex, DMatrix};

/// A stabilising solution of `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct CareSolution {
    /// The symmetric solution P.
    pub p: DMatrix<f64>,
    /// The gain `K = R⁻¹ Bᵀ P` (so `A − B K` is Hurwitz).
    pub k: DMatrix<f64>,
    /// `‖Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q‖_F / (1 + ‖Q‖_F + ‖P‖_F (2‖A‖_F + ‖P B R⁻¹ Bᵀ‖_F))`.
    pub relative_residual: f64,
    /// Largest real part of the eigenvalues of `A − B K` (negative).
    pub closed_loop_abscissa: f64,
    /// Sign-function iterations used.
    pub iterations: usize,
}

/// An uncontrollable mode found by the PBH test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UncontrollableMode {
    /// The eigenvalue λ of A.
    pub lambda: Complex<f64>,
    /// `σ_min([λI − A, B]) / max(1, ‖[A B]‖_F)`.
    pub sigma_min: f64,
}

/// PBH test restricted to the eigenvalues of `A` with `Re λ ≥ re_min`: returns the first mode
/// for which `[λI − A, B]` loses rank (relative smallest singular value below `tol`), or `None`.
///
/// With `re_min = 0` this is the stabilisability test of `(A, B)`. Also `None` when the
/// bounded eigenvalue iteration ([`smc_linalg::eigenvalues_bounded`]) does not converge: no
/// certificate can then be given.
pub fn pbh_uncontrollable_mode(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    re_min: f64,
    tol: f64,
) -> Option<UncontrollableMode> {
    let n = a.nrows();
    let m = b.ncols();
    let scale = (a.norm_squared() + b.norm_squared()).sqrt().max(1.0);
    // No certificate can be given when the bounded eigenvalue iteration fails to converge.
    let eig = smc_linalg::eigenvalues_bounded(a)?;
    for &lambda in eig.iter() {
        if lambda.re < re_min - 1e-12 * scale {
            continue;
        }
        let mut mat = DMatrix::<Complex<f64>>::zeros(n, n + m);
        for i in 0..n {
            for j in 0..n {
                let mut v = Complex::new(-a[(i, j)], 0.0);
                if i == j {
                    v += lambda;
                }
                mat[(i, j)] = v;
            }
            for j in 0..m {
                mat[(i, n + j)] = Complex::new(b[(i, j)], 0.0);
            }
        }
        let sv = mat.singular_values();
        let smin = sv.iter().cloned().fold(f64::INFINITY, f64::min) / scale;
        if smin < tol {
            return Some(UncontrollableMode {
                lambda,
                sigma_min: smin,
            });
        }
    }
    None
}

/// Solves the CARE `Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0` for its stabilising solution by the
/// (determinant-scaled) Newton iteration for the sign of the Hamiltonian
/// `H = [A, −B R⁻¹ Bᵀ; −Q, −Aᵀ]`: with `W = sign(H)`, the stable invariant subspace is
/// `ker(W + I) = span [I; P]`, so `[W12; W22 + I] P = −[W11 + I; W21]` (least squares).
///
/// Requirements: `Q = Qᵀ ⪰ 0`, `R = Rᵀ ≻ 0`, `(A, B)` stabilisable and `(Q, A)` without
/// unobservable modes on the imaginary axis (so that H has none). The returned solution is
/// verified (residual, closed-loop eigenvalues); a failure is [`LmiError::RiccatiFailed`].
pub fn care_sign(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<CareSolution, LmiError> {
    let n = a.nrows();
    check_shape("A", a, n, n)?;
    let m = b.ncols();
    check_shape("B", b, n, m)?;
    check_shape("Q", q, n, n)?;
    check_shape("R", r, m, m)?;
    let r_chol = r.clone().cholesky().ok_or(LmiError::InvalidParameter {
        name: "R (smallest eigenvalue)",
        param: "r",
        value: crate::sym_min_eig(r),
        requirement: "R must be symmetric positive definite",
    })?;
    let rinv_bt = r_chol.solve(&b.transpose());
    let g = b * &rinv_bt;
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-&g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));

    let mut z = h;
    let mut iterations = 0;
    let fail = |reason| LmiError::RiccatiFailed {
        reason,
        residual: f64::NAN,
        abscissa: f64::NAN,
    };
    loop {
        iterations += 1;
        if iterations > 100 {
            return Err(fail("sign iteration did not converge in 100 steps"));
        }
        let lu = z.clone().lu();
        let det = lu.determinant();
        let zinv = lu.try_inverse().ok_or(fail(
            "Hamiltonian iterate singular (eigenvalue on the imaginary axis?)",
        ))?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(-1.0 / (2 * n) as f64)
        } else {
            1.0
        };
        let znew = (&z * c + zinv / c) * 0.5;
        let delta = (&znew - &z).norm();
        let size = znew.norm();
        z = znew;
        if !size.is_finite() {
            return Err(fail("sign iteration diverged"));
        }
        if delta <= 1e-13 * size {
            break;
        }
    }
    let w11 = z.view((0, 0), (n, n)).clone_owned();
    let w12 = z.view((0, n), (n, n)).clone_owned();
    let w21 = z.view((n, 0), (n, n)).clone_owned();
    let w22 = z.view((n, n), (n, n)).clone_owned();
    let ident = DMatrix::<f64>::identity(n, n);
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n)).copy_from(&w12);
    lhs.view_mut((n, 0), (n, n)).copy_from(&(&w22 + &ident));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-(&w11 + &ident)));
    rhs.view_mut((n, 0), (n, n)).copy_from(&(-&w21));
    let svd = lhs.svd(true, true);
    let smax = svd.singular_values.max();
    let p = svd
        .solve(&rhs, 1e-12 * smax.max(1e-300))
        .map_err(|_| fail("least-squares solve for P failed"))?;
    let p = (&p + p.transpose()) * 0.5;
    let k = r_chol.solve(&(b.transpose() * &p));
    let res = a.transpose() * &p + &p * a - &p * &g * &p + q;
    let denom = 1.0 + q.norm() + p.norm() * (2.0 * a.norm() + (&p * &g).norm());
    let relative_residual = res.norm() / denom;
    let acl = a - b * &k;
    let abscissa = crate::spectral_abscissa(&acl);
    let accepted = relative_residual < 1e-8 && abscissa < 0.0 && p.iter().all(|v| v.is_finite());
    if !accepted {
        return Err(LmiError::RiccatiFailed {
            reason: "solution not stabilising or residual too large",
            residual: relative_residual,
            abscissa,
        });
    }
    Ok(CareSolution {
        p,
        k,
        relative_residual,
        closed_loop_abscissa: abscissa,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::dmatrix;

    #[test]
    fn scalar_care_closed_form() {
        // 2 a p − p² b²/r + q = 0 ⇒ p = r (a + sqrt(a² + b² q / r)) / b².
        let (a, b, q, r) = (1.5, 2.0, 3.0, 0.5);
        let s = care_sign(&dmatrix![a], &dmatrix![b], &dmatrix![q], &dmatrix![r]).unwrap();
        let p = r * (a + (a * a + b * b * q / r).sqrt()) / (b * b);
        assert!((s.p[(0, 0)] - p).abs() < 1e-12 * p);
    }

    #[test]
    fn double_integrator_closed_form() {
        // A = [0 1; 0 0], B = [0; 1], Q = I, R = 1: P = [√3 1; 1 √3].
        let s = care_sign(
            &dmatrix![0.0, 1.0; 0.0, 0.0],
            &dmatrix![0.0; 1.0],
            &DMatrix::identity(2, 2),
            &dmatrix![1.0],
        )
        .unwrap();
        let r3 = 3f64.sqrt();
        let expect = dmatrix![r3, 1.0; 1.0, r3];
        assert!((&s.p - expect).norm() < 1e-12, "{}", s.p);
    }

    #[test]
    fn pbh_finds_uncontrollable_unstable_mode() {
        let a = dmatrix![1.0, 0.0; 0.0, -2.0];
        let b = dmatrix![0.0; 1.0];
        let mode = pbh_uncontrollable_mode(&a, &b, 0.0, 1e-9).unwrap();
        assert!((mode.lambda.re - 1.0).abs() < 1e-12);
        // The same pair with the input on the unstable state is controllable.
        assert!(pbh_uncontrollable_mode(&a, &dmatrix![1.0; 0.0], 0.0, 1e-9).is_none());
        // Stable uncontrollable mode is ignored for re_min = 0 but caught for re_min = -3.
        let b2 = dmatrix![1.0; 0.0];
        assert!(pbh_uncontrollable_mode(&a, &b2, 0.0, 1e-9).is_none());
        assert!(pbh_uncontrollable_mode(&a, &b2, -3.0, 1e-9).is_some());
    }
}
