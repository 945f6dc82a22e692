//! `GeneralPlant` (feature `linalg`, always on in tests through the self dev-dependency):
//! a non-regular (A, B) pair brought to regular form by smc-linalg.
//!
//! Independent checks: the z-coordinate right-hand side equals `T` times the x-coordinate
//! right-hand side written straight from (A, B); x ↔ z round trips; integrating in z and in x
//! (two separate ODEs) gives the same trajectory; an already-regular pair reproduces the
//! hand-checked `RegularFormModel` bit for bit.

use nalgebra::{DMatrix, Matrix4x2};
use proptest::prelude::*;
use smc_core::{NominalModel, Plant, PlantInput};
use smc_integrate::{integrate, FnSystem, Rk4};
use smc_plant::systems::lorenz;
use smc_plant::{
    FnDisturbance, FnNonlinearity, GeneralModel, GeneralPlant, NoDisturbance, PlantError,
    ZeroNonlinearity,
};

/// A "random-ish" 4×4 A (fixed digits, no structure).
fn a4() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        4,
        4,
        &[
            0.3, -1.2, 0.7, 0.05, //
            1.1, 0.4, -0.6, 0.9, //
            -0.8, 0.2, -0.5, 1.3, //
            0.6, -0.9, 0.25, -0.35,
        ],
    )
}

/// A 4×2 B with every row nonzero (so it is *not* of the form [0; B2]).
fn b4() -> Matrix4x2<f64> {
    Matrix4x2::new(1.0, 0.3, -0.5, 2.0, 0.7, -1.1, 0.2, 0.4)
}

fn f_of_x(t: f64, x: &[f64], f: &mut [f64]) {
    f[0] = x[0].sin() * x[2] + 0.3 * t.cos();
    f[1] = x[1] * x[3] - 0.2 * x[0] * x[0];
}

type Fx = FnNonlinearity<fn(f64, &[f64], &mut [f64])>;
type Dx = FnDisturbance<fn(f64, &[f64], PlantInput<'_, f64>, &mut [f64])>;

fn d_of_x(t: f64, x: &[f64], input: PlantInput<'_, f64>, d: &mut [f64]) {
    let ns = input.s.iter().map(|v| v * v).sum::<f64>().sqrt();
    d[0] = 0.4 * (3.0 * t).sin() + 0.1 * x[3] + 0.05 * input.u[0] + ns;
    d[1] = 0.2 * x[1].cos() + 0.1 * input.u[1] - 0.3 * ns;
}

fn plant() -> GeneralPlant<Fx, Dx> {
    GeneralPlant::new(
        &a4(),
        &b4(),
        FnNonlinearity::new(2, f_of_x as fn(f64, &[f64], &mut [f64])),
        FnDisturbance::new(
            2,
            d_of_x as fn(f64, &[f64], PlantInput<'_, f64>, &mut [f64]),
        ),
    )
    .unwrap()
}

fn mat_vec(m: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)] * x[j]).sum())
        .collect()
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs())))
}

#[test]
fn the_pair_is_not_regular_and_the_transform_is_consistent() {
    let p = plant();
    let rf = p.regular_form();
    assert!(!rf.was_already_regular());
    let t = rf.t();
    // T B = [0; I] (eq. 7) computed independently here
    let b = DMatrix::from_fn(4, 2, |i, j| b4()[(i, j)]);
    let tb = t * &b;
    let want = DMatrix::from_row_slice(4, 2, &[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0]);
    assert!((tb - want).norm() < 1e-13);
    // A* = T A T⁻¹ (eq. 6)
    let a_star = t * a4() * rf.t_inv();
    assert!((a_star - p.model().a_star()).norm() < 1e-13);
    // B* reported by the nominal model is exactly [0; I]
    let mut bs = [9.0; 8];
    p.model().input_matrix(&mut bs);
    assert_eq!(bs, [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
}

proptest! {
    /// ż(T x) = T ẋ(x): the plant in z-coordinates is the original equation transformed.
    #[test]
    fn rhs_in_z_equals_t_times_rhs_in_x(
        x in prop::array::uniform4(-3.0f64..3.0),
        u in prop::array::uniform2(-5.0f64..5.0),
        s in prop::array::uniform2(-1.0f64..1.0),
        t in 0.0f64..10.0,
    ) {
        let mut p = plant();
        let input = PlantInput { u: &u, s: &s };
        let mut dx = [0.0; 4];
        p.rhs_x(t, &x, input, &mut dx);
        let z = p.model().to_z(&x).unwrap();
        let mut dz = [0.0; 4];
        p.rhs(t, &z, input, &mut dz);
        let want = mat_vec(p.regular_form().t(), &dx);
        prop_assert!(close(&dz, &want, 1e-12), "ż = {dz:?}, T ẋ = {want:?}");
        // and the nominal drift is the same with u = 0, d = 0: ż = A* z + B* f
        let mut a = [0.0; 4];
        p.model().drift(t, &z, &mut a);
        let mut f = [0.0; 2];
        f_of_x(t, &x, &mut f);
        let az = mat_vec(p.model().a_star(), &z);
        let want = [az[0], az[1], az[2] + f[0], az[3] + f[1]];
        prop_assert!(close(&a, &want, 1e-12), "{a:?} vs {want:?}");
    }

    /// x → z → x and z → x → z are the identity (T T⁻¹ = I to rounding).
    #[test]
    fn x_z_round_trip(v in prop::array::uniform4(-100.0f64..100.0)) {
        let p = plant();
        let m = p.model();
        let back = m.to_x(&m.to_z(&v).unwrap()).unwrap();
        prop_assert!(close(&back, &v, 1e-13), "{back:?} vs {v:?}");
        let mut z = [0.0; 4];
        let mut x = [0.0; 4];
        m.z_to_x_into(&v, &mut x).unwrap();
        m.x_to_z_into(&x, &mut z).unwrap();
        prop_assert!(close(&z, &v, 1e-13), "{z:?} vs {v:?}");
    }

    /// The input only enters the z2 rows, with unit gain (B* = [0; I]).
    #[test]
    fn input_enters_only_z2_with_unit_gain(
        z in prop::array::uniform4(-3.0f64..3.0),
        u in prop::array::uniform2(-5.0f64..5.0),
    ) {
        // no disturbance so the u-dependence is u alone
        let mut p = GeneralPlant::new(
            &a4(),
            &b4(),
            FnNonlinearity::new(2, f_of_x as fn(f64, &[f64], &mut [f64])),
            NoDisturbance { m: 2 },
        )
        .unwrap();
        let (mut d0, mut d1) = ([0.0; 4], [0.0; 4]);
        p.rhs(0.3, &z, PlantInput { u: &[0.0, 0.0], s: &[] }, &mut d0);
        p.rhs(0.3, &z, PlantInput { u: &u, s: &[] }, &mut d1);
        prop_assert_eq!(d1[0], d0[0]);
        prop_assert_eq!(d1[1], d0[1]);
        prop_assert!((d1[2] - d0[2] - u[0]).abs() < 1e-12);
        prop_assert!((d1[3] - d0[3] - u[1]).abs() < 1e-12);
    }
}

/// Integrating the z-plant and the x-equation separately (RK4, 1 s, with a fixed input)
/// gives the same trajectory: states reported in x via T⁻¹ z match the direct solution.
#[test]
fn trajectories_in_z_and_x_agree() {
    let x0 = [0.5, -0.4, 0.8, 0.2];
    let u = [0.3, -0.2];
    let s = [0.1, 0.05];
    let mut pz = plant();
    let mut px = plant();
    let mut z = pz.model().to_z(&x0).unwrap();
    let mut x = x0.to_vec();
    let mut rk = Rk4::new(1e-3, 4).unwrap();
    integrate(
        &mut rk,
        &mut FnSystem::new(4, |t, y: &[f64], dy: &mut [f64]| {
            pz.rhs(t, y, PlantInput { u: &u, s: &s }, dy)
        }),
        0.0,
        1.0,
        &mut z,
    )
    .unwrap();
    let mut rk = Rk4::new(1e-3, 4).unwrap();
    integrate(
        &mut rk,
        &mut FnSystem::new(4, |t, y: &[f64], dy: &mut [f64]| {
            px.rhs_x(t, y, PlantInput { u: &u, s: &s }, dy)
        }),
        0.0,
        1.0,
        &mut x,
    )
    .unwrap();
    let xz = plant().model().to_x(&z).unwrap();
    assert!(close(&xz, &x, 1e-11), "T⁻¹z(1) = {xz:?}, x(1) = {x:?}");
    // and the state really moved (the check is not vacuous)
    assert!(!close(&x, &x0, 1e-2));
}

/// An already-regular pair (the paper's Lorenz A*, B* = [0; I]) gives T = I and the same
/// drift as the hand-checked `RegularFormModel`, bit for bit.
#[test]
fn already_regular_pair_reproduces_the_regular_form_model() {
    let reg = lorenz::paper_model::<f64>();
    let a = *reg.a_star();
    let mut b = [0.0; 6];
    reg.input_matrix(&mut b);
    let b = DMatrix::from_column_slice(3, 2, &b);
    let gen = GeneralModel::new(&a, &b, lorenz::LorenzNonlinearity).unwrap();
    assert!(gen.regular_form().was_already_regular());
    assert_eq!(gen.regular_form().t(), &DMatrix::<f64>::identity(3, 3));
    for (t, z) in [(0.0, [2.0, 4.0, -5.0]), (1.7, [-0.3, 11.0, 0.25])] {
        let (mut d1, mut d2) = ([0.0; 3], [0.0; 3]);
        reg.drift(t, &z, &mut d1);
        gen.drift(t, &z, &mut d2);
        assert_eq!(d1, d2);
    }
}

#[test]
fn construction_errors_carry_the_numbers() {
    // rank-deficient B (second column = 2 × first): Assumption 2 fails in smc-linalg
    let b = DMatrix::from_row_slice(4, 2, &[1.0, 2.0, 0.5, 1.0, -1.0, -2.0, 0.3, 0.6]);
    match GeneralModel::new(&a4(), &b, ZeroNonlinearity { m: 2 }) {
        Err(PlantError::Transform(e)) => {
            // The smc-linalg error is kept (as the source), not flattened into text.
            assert!(
                matches!(
                    e,
                    smc_linalg::LinalgError::RankDeficientInput { rank: 1, m: 2, .. }
                ),
                "{e}"
            );
            let err = PlantError::Transform(e.clone());
            let src = std::error::Error::source(&err).expect("a source");
            assert_eq!(src.to_string(), e.to_string());
        }
        other => panic!("expected a transform error, got {other:?}"),
    }
    // f of the wrong length
    match GeneralModel::new(&a4(), &b4(), ZeroNonlinearity { m: 3 }) {
        Err(PlantError::DimensionMismatch {
            expected: 2,
            got: 3,
            ..
        }) => {}
        other => panic!("{other:?}"),
    }
    // disturbance of the wrong length
    let r = GeneralPlant::new(
        &a4(),
        &b4(),
        ZeroNonlinearity { m: 2 },
        NoDisturbance { m: 1 },
    );
    assert!(matches!(
        r,
        Err(PlantError::DimensionMismatch {
            expected: 2,
            got: 1,
            ..
        })
    ));
    // NaN in A
    let mut a = a4();
    a[(2, 1)] = f64::NAN;
    assert!(matches!(
        GeneralModel::new(&a, &b4(), ZeroNonlinearity { m: 2 }),
        Err(PlantError::Transform(smc_linalg::LinalgError::NonFinite {
            row: 2,
            col: 1,
            ..
        }))
    ));
    // wrong vector length on conversion
    let m = GeneralModel::new(&a4(), &b4(), ZeroNonlinearity { m: 2 }).unwrap();
    assert!(matches!(
        m.to_z(&[1.0, 2.0, 3.0]),
        Err(PlantError::DimensionMismatch {
            expected: 4,
            got: 3,
            ..
        })
    ));
}
