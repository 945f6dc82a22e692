//! A plant given in general coordinates `ẋ = A x + B f(x) + B (u + d)` with a B that is not
//! `[0; B2]`, brought to regular form by smc-linalg (`smc_plant::GeneralPlant`), controlled in z
//! by the paper's law on a Theorem-1 surface designed from the transform's (A11, A12), and
//! reported back in x.

use nalgebra::{DMatrix, U2, U4};
use smc_control::{ControllerOptions, PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::PlantInput;
use smc_integrate::Rk4;
use smc_plant::{FnDisturbance, FnNonlinearity, GeneralModel, GeneralPlant};
use smc_sim::{simulate, SimOptions};
use smc_surface::theorem1::{design, DesignTargets};
use smc_surface::{InitialState, NonlinearSurface};

type Fx = FnNonlinearity<fn(f64, &[f64], &mut [f64])>;
type Dx = FnDisturbance<fn(f64, &[f64], PlantInput<'_, f64>, &mut [f64])>;

fn a() -> DMatrix<f64> {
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

fn b() -> DMatrix<f64> {
    DMatrix::from_row_slice(4, 2, &[1.0, 0.3, -0.5, 2.0, 0.7, -1.1, 0.2, 0.4])
}

fn f_of_x(_t: f64, x: &[f64], f: &mut [f64]) {
    f[0] = x[0].sin() * x[2];
    f[1] = x[1] * x[3] - 0.2 * x[0] * x[0];
}

/// d(t, x, u, s) = ‖s‖^½ φ(t, x) + 0.05 u: vanishes with s (Assumption 4).
fn d_of_x(t: f64, x: &[f64], input: PlantInput<'_, f64>, d: &mut [f64]) {
    let r = smc_core::norm(input.s).sqrt();
    d[0] = r * (0.5 * (3.0 * t).sin() + 0.3 * x[3]) + 0.05 * input.u[0];
    d[1] = r * (0.4 * x[1].cos() + 0.2 * x[0] * x[2]) + 0.05 * input.u[1];
}

fn model() -> GeneralModel<Fx> {
    GeneralModel::new(
        &a(),
        &b(),
        FnNonlinearity::new(2, f_of_x as fn(f64, &[f64], &mut [f64])),
    )
    .unwrap()
}

#[test]
fn non_regular_pair_closes_the_loop_in_z_and_converges_in_x() {
    let x0 = [1.5, -1.0, 0.8, 2.0];
    let plant: GeneralPlant<Fx, Dx> = GeneralPlant::from_model(
        model(),
        FnDisturbance::new(
            2,
            d_of_x as fn(f64, &[f64], PlantInput<'_, f64>, &mut [f64]),
        ),
    )
    .unwrap();
    let rf = plant.regular_form().clone();
    assert!(!rf.was_already_regular());
    let z0 = plant.model().to_z(&x0).unwrap();

    let targets = DesignTargets {
        chi: 2.0,
        eta: 2.0,
        theta: 0.05,
        alpha: 0.75,
    };
    let d = design(&rf.a11(), &rf.a12(), targets).unwrap();
    let report = d.analyze(&rf.a11(), &rf.a12(), 1e-9).unwrap();
    assert!(report.satisfied(), "{report}");
    let surface: NonlinearSurface<f64, U4, U2> = d.surface(InitialState::Z(&z0)).unwrap();
    // GeneralModel has runtime sizes; the controller keeps the fixed U4, U2 of the surface.
    let ctl: SlidingModeController<_, _, _, _, U4, U2> = SlidingModeController::with_dims(
        surface,
        model(),
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
        ControllerOptions::default(),
    )
    .unwrap();

    let opts = SimOptions::new(0.0, 6.0, 1e-2);
    let mut rk = Rk4::new(1e-4, 4 + 3).unwrap();
    let o = simulate(plant, ctl, &mut rk, &z0, &opts).unwrap();
    assert!(o.stop.is_completed(), "{:?}", o.stop);
    let m = &o.metrics;
    // measured: ‖s‖ < 1e-2 from 0.55 s, ‖z‖ < 1e-3 from 2.10 s, final ‖z‖ 3.7e-8
    assert!(m.convergence_time_1e3.is_some_and(|t| t < 4.0), "{m}");

    // report every row in x and check it is T⁻¹ z and that x converges as well
    let gm = model();
    let mut x = [0.0; 4];
    let mut x_max_late = 0.0f64;
    for k in 0..o.record.len() {
        let z = o.record.z(k);
        gm.z_to_x_into(z, &mut x).unwrap();
        // ‖x‖ ≤ ‖T⁻¹‖_F ‖z‖
        assert!(smc_core::norm(&x) <= rf.t_inv().norm() * smc_core::norm(z) * (1.0 + 1e-12));
        if o.record.t(k) >= 4.0 {
            x_max_late = x_max_late.max(smc_core::norm(&x));
        }
    }
    let x_first = gm.to_x(o.record.z(0)).unwrap();
    for (a, b) in x_first.iter().zip(&x0) {
        assert!(
            (a - b).abs() < 1e-12,
            "x(0) reported {x_first:?}, given {x0:?}"
        );
    }
    // measured 8.9e-8
    assert!(x_max_late < 1e-6, "max ‖x‖ on [4, 6] s = {x_max_late:e}");
}
