//! `‖z1‖^α` by chained square roots (α a multiple of 1/8, `smc_core::FractionalPower`) against
//! the `powf` evaluation (`NonlinearSurface::with_libm_pow`): the value and the rate of eq. (9)
//! agree to the error bound of the two power evaluations, propagated through Λ.

use nalgebra::{Const, SMatrix};
use proptest::prelude::*;
use smc_core::{PowerPlan, SlidingSurface};
use smc_surface::{InitialState, NonlinearSurface};

type S42 = NonlinearSurface<f64, Const<4>, Const<2>>;

fn surface(alpha: f64) -> S42 {
    let ups = SMatrix::<f64, 2, 2>::new(1.0, -0.5, 0.3, 2.0);
    let lam = SMatrix::<f64, 2, 2>::new(0.7, -1.3, 2.1, 0.4);
    let gam = SMatrix::<f64, 2, 2>::new(0.1, 0.0, -0.2, 0.3);
    NonlinearSurface::new(&ups, &lam, &gam, alpha, InitialState::Z1Norm(1.5)).unwrap()
}

/// `Σ_j |Λ_ij|` for row i.
fn lam_row_abs(s: &S42, i: usize) -> f64 {
    (0..2).map(|j| s.lambda_padded()[(i, j)].abs()).sum()
}

#[test]
fn plans_of_the_paper_surfaces() {
    let lorenz = NonlinearSurface::<f64, _, _>::paper_lorenz([2.0, 4.0, -5.0]).unwrap();
    assert_eq!(
        lorenz.alpha_power().plan(),
        PowerPlan::Dyadic { mask: 3, depth: 2 }
    );
    assert_eq!(lorenz.with_libm_pow().alpha_power().plan(), PowerPlan::Libm);
    let duffing = NonlinearSurface::<f64, _, _>::paper_duffing([1.0, -5.0]).unwrap();
    assert_eq!(duffing.alpha_power().plan(), PowerPlan::Libm); // α = 0.85
}

proptest! {
    #[test]
    fn sqrt_and_powf_evaluations_agree(
        k in prop::sample::select(vec![1u32, 2, 3, 4, 5, 6, 7]),
        e in -12.0f64..6.0,
        dir in prop::array::uniform2(-1.0f64..1.0),
        z2 in prop::array::uniform2(-10.0f64..10.0),
        zdot in prop::array::uniform4(-100.0f64..100.0),
    ) {
        let alpha = k as f64 / 8.0;
        let fast = surface(alpha);
        let libm = surface(alpha).with_libm_pow();
        let dyadic = matches!(fast.alpha_power().plan(), PowerPlan::Dyadic { .. });
        prop_assert!(dyadic, "alpha = {}", alpha);
        let dn = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
        prop_assume!(dn > 1e-3);
        let r = 10f64.powf(e);
        let z = [r * dir[0] / dn, r * dir[1] / dn, z2[0], z2[1]];
        let (mut s1, mut d1, mut s2, mut d2) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
        fast.value_and_rate(&z, &zdot, &mut s1, &mut d1);
        libm.value_and_rate(&z, &zdot, &mut s2, &mut d2);
        // The two powers differ by at most (6.25 + 2)u relative; everything else is the same
        // arithmetic, so the difference is that relative error times the Λ terms (9u leaves a
        // little room for the rounding of the factors that multiply it), plus the rounding of
        // the k = 2 additions of those terms onto the linear part in each of the two results
        // (2·k·u times the magnitude M of the partial sums).
        let u = f64::EPSILON / 2.0;
        let ra = r.powf(alpha);
        let f = if r > fast.epsilon() { ra / r } else { 0.0 };
        let dz1 = (zdot[0] * zdot[0] + zdot[1] * zdot[1]).sqrt();
        let mut lin_z = [0.0; 2];
        let mut lin_zdot = [0.0; 2];
        let lin = |i: usize, j: usize| fast.q()[(i, j)] + 1.5 * fast.gamma_padded()[(i, j)];
        for i in 0..2 {
            for j in 0..4 {
                lin_z[i] += (lin(i, j) * z[j]).abs();
                lin_zdot[i] += (lin(i, j) * zdot[j]).abs();
            }
        }
        for i in 0..2 {
            let lam_s = lam_row_abs(&fast, i) * ra;
            let lam_d = lam_row_abs(&fast, i) * f * 2.0 * dz1;
            let tol_s = 9.0 * u * lam_s + 4.0 * u * (lin_z[i] + lam_s);
            let tol_d = 9.0 * u * lam_d + 4.0 * u * (lin_zdot[i] + lam_d);
            prop_assert!((s1[i] - s2[i]).abs() <= tol_s, "s[{i}]: {} vs {} (tol {tol_s})", s1[i], s2[i]);
            prop_assert!((d1[i] - d2[i]).abs() <= tol_d, "sdot[{i}]: {} vs {} (tol {tol_d})", d1[i], d2[i]);
        }
        let (mut v1, mut v2) = ([0.0; 2], [0.0; 2]);
        fast.value(&z, &mut v1);
        libm.value(&z, &mut v2);
        prop_assert_eq!(v1, s1);
        prop_assert_eq!(v2, s2);
    }
}

proptest! {
    /// The fused column loop of the linear terms performs nalgebra's `gemv` arithmetic: with
    /// Λ = 0, `s` and `ṡ` equal `(Q + ‖z1(0)‖Γ) z` and `(Q + ‖z1(0)‖Γ) ż` formed by nalgebra, bit
    /// for bit, in fixed and runtime sizes.
    #[test]
    fn linear_terms_equal_nalgebra_products(
        ups in prop::array::uniform8(-5.0f64..5.0),
        gam in prop::array::uniform8(-5.0f64..5.0),
        c in 0.0f64..3.0,
        z in prop::array::uniform6(-10.0f64..10.0),
        zd in prop::array::uniform6(-100.0f64..100.0),
    ) {
        // n = 6, m = 2 (so n − m = 4)
        let u = SMatrix::<f64, 2, 4>::from_column_slice(&ups);
        let g = SMatrix::<f64, 2, 4>::from_column_slice(&gam);
        let zero = SMatrix::<f64, 2, 4>::zeros();
        let sf = NonlinearSurface::<f64, Const<6>, Const<2>>::new(
            &u, &zero, &g, 0.75, InitialState::Z1Norm(c),
        ).unwrap();
        let lin = sf.q() + sf.gamma_padded() * c;
        let zv = nalgebra::SVector::<f64, 6>::from_column_slice(&z);
        let dzv = nalgebra::SVector::<f64, 6>::from_column_slice(&zd);
        let (want_s, want_d) = (lin * zv, lin * dzv);
        let (mut s, mut d) = ([0.0; 2], [0.0; 2]);
        sf.value_and_rate(&z, &zd, &mut s, &mut d);
        prop_assert_eq!(&s[..], want_s.as_slice());
        prop_assert_eq!(&d[..], want_d.as_slice());
        let mut v = [0.0; 2];
        sf.value(&z, &mut v);
        prop_assert_eq!(&v[..], want_s.as_slice());
        let dy = sf.to_dyn();
        let (mut s2, mut d2) = ([0.0; 2], [0.0; 2]);
        dy.value_and_rate(&z, &zd, &mut s2, &mut d2);
        prop_assert_eq!(s2, s);
        prop_assert_eq!(d2, d);
    }
}
