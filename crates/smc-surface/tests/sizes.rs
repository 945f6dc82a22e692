//! The runtime-sized (`Dyn`) surface dispatches small sizes (n ≤ 4) to size-specialised copies
//! of its hot path and evaluates larger ones generically; every path must give the fixed-size
//! (`Const`) result bit for bit, in both Jacobian forms and at z1 = 0.

use nalgebra::{Const, SMatrix};
use proptest::prelude::*;
use smc_core::SlidingSurface;
use smc_surface::{InitialState, JacobianForm, NonlinearSurface};

fn check<const N: usize, const M: usize, const K: usize>(
    p: &[f64],
    z: &[f64],
    zd: &[f64],
    zero_z1: bool,
) -> Result<(), TestCaseError> {
    let ups = SMatrix::<f64, M, K>::from_fn(|i, j| p[i * K + j]);
    let lam = SMatrix::<f64, M, K>::from_fn(|i, j| p[20 + i * K + j]);
    let gam = SMatrix::<f64, M, K>::from_fn(|i, j| p[40 + i * K + j]);
    let mut z = z[..N].to_vec();
    if zero_z1 {
        z[..K].fill(0.0);
    }
    for form in [JacobianForm::Exact, JacobianForm::Paper] {
        for alpha in [0.75, 0.6] {
            let fixed = NonlinearSurface::<f64, Const<N>, Const<M>>::new(
                &ups,
                &lam,
                &gam,
                alpha,
                InitialState::Z1Norm(1.3),
            )
            .unwrap()
            .with_jacobian_form(form);
            let dynamic = fixed.to_dyn();
            let (mut s1, mut d1, mut s2, mut d2) = ([0.0; M], [0.0; M], [0.0; M], [0.0; M]);
            fixed.value_and_rate(&z, &zd[..N], &mut s1, &mut d1);
            dynamic.value_and_rate(&z, &zd[..N], &mut s2, &mut d2);
            prop_assert_eq!(s1, s2, "s, n = {}, m = {}, {:?}", N, M, form);
            prop_assert_eq!(d1, d2, "sdot, n = {}, m = {}, {:?}", N, M, form);
            prop_assert!(s1.iter().chain(&d1).all(|x| x.is_finite()));
        }
    }
    Ok(())
}

proptest! {
    #[test]
    fn dyn_equals_fixed_bit_for_bit(
        p in prop::collection::vec(-3.0f64..3.0, 60),
        z in prop::collection::vec(-5.0f64..5.0, 6),
        zd in prop::collection::vec(-50.0f64..50.0, 6),
        zero_z1 in any::<bool>(),
    ) {
        check::<2, 1, 1>(&p, &z, &zd, zero_z1)?;
        check::<3, 1, 2>(&p, &z, &zd, zero_z1)?;
        check::<3, 2, 1>(&p, &z, &zd, zero_z1)?;
        check::<4, 1, 3>(&p, &z, &zd, zero_z1)?;
        check::<4, 2, 2>(&p, &z, &zd, zero_z1)?;
        check::<4, 3, 1>(&p, &z, &zd, zero_z1)?;
        // generic paths: n = 5 (not dispatched) and n = 6
        check::<5, 2, 3>(&p, &z, &zd, zero_z1)?;
        check::<6, 3, 3>(&p, &z, &zd, zero_z1)?;
    }
}
