//! `NonlinearSurface::for_model` takes the dimension types from the model it will be used with
//! (no turbofish), builds the same surface as `new`, and refuses a Υ whose shape does not fit
//! the model's (n, m) before anything else.

use nalgebra::{Const, Dim, Dyn, Matrix2, SMatrix, U2, U4};
use smc_core::{ModelDims, SlidingSurface};
use smc_surface::{InitialState, NonlinearSurface, SurfaceError};

/// A model that only has sizes: what the surface constructor reads from it.
struct Sizes<N: Dim, M: Dim>(N, M);

impl<N: Dim, M: Dim> ModelDims for Sizes<N, M> {
    type N = N;
    type M = M;
    fn dims(&self) -> (N, M) {
        (self.0, self.1)
    }
}

#[test]
fn infers_the_model_sizes_and_equals_new() {
    let model = Sizes(U4, U2);
    let ups = Matrix2::new(2.0, 0.3, -0.1, 1.5);
    let lam = Matrix2::from_diagonal_element(0.5);
    let gam = Matrix2::from_diagonal_element(0.1);
    let z0 = [1.0, -0.8, 0.2, 0.4];
    // the binding's type is never spelled: N = U4, M = U2 come from `model`
    let inferred =
        NonlinearSurface::for_model(&model, &ups, &lam, &gam, 0.75, InitialState::Z(&z0)).unwrap();
    let explicit =
        NonlinearSurface::<f64, U4, U2>::new(&ups, &lam, &gam, 0.75, InitialState::Z(&z0)).unwrap();
    let z = [0.3, -0.2, 1.1, 0.7];
    let zd = [0.5, 0.1, -0.4, 2.0];
    let (mut s1, mut d1, mut s2, mut d2) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2]);
    inferred.value_and_rate(&z, &zd, &mut s1, &mut d1);
    explicit.value_and_rate(&z, &zd, &mut s2, &mut d2);
    assert_eq!(s1, s2);
    assert_eq!(d1, d2);
    assert_eq!((inferred.state_dim(), inferred.surface_dim()), (4, 2));
}

#[test]
fn refuses_an_upsilon_that_does_not_fit_the_model() {
    // runtime sizes: n = 5, m = 2 wants Υ of 2 × 3; a 2 × 2 Υ (n = 4 by itself) is refused
    let model = Sizes(Dyn(5), Dyn(2));
    let ups = Matrix2::from_diagonal_element(2.0);
    let err = NonlinearSurface::<f64, Dyn, Dyn>::for_model(
        &model,
        &ups,
        &ups,
        &ups,
        0.75,
        InitialState::Z1Norm(1.0),
    )
    .unwrap_err();
    assert_eq!(
        err,
        SurfaceError::Shape {
            param: "upsilon",
            rows: 2,
            cols: 2,
            expected_rows: 2,
            expected_cols: 3,
        }
    );
    // m ≥ n leaves no unactuated state: Υ would be 2 × 0
    let model = Sizes(Const::<2>, Const::<2>);
    let ups = SMatrix::<f64, 2, 1>::new(1.0, 1.0);
    let err =
        NonlinearSurface::for_model(&model, &ups, &ups, &ups, 0.75, InitialState::Z1Norm(1.0))
            .unwrap_err();
    assert!(
        matches!(
            err,
            SurfaceError::Shape {
                expected_cols: 0,
                ..
            }
        ),
        "{err:?}"
    );
}
