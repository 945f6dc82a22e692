//! Constant input matrices keep the construction-time `(QB*)⁻¹` and `‖QB*‖`: the controller's
//! outputs (u, s, ẇ of eq. 26–28) for the paper's Lorenz and Duffing examples, a non-identity
//! `B2` and a saturated law are pinned bit for bit to the values recorded before the
//! state-dependent input gain (issue 14) was added.

use nalgebra::{Matrix2, U2, U3};
use smc_control::{
    ControllerOptions, PaperAsta, PaperAstaGains, Saturation, SlidingModeController,
};
use smc_core::{ControlOutput, Controller};
use smc_plant::systems::{duffing, lorenz};
use smc_plant::RegularFormModel;
use smc_surface::NonlinearSurface;

const LORENZ_Z0: [f64; 3] = [2.0, 4.0, -5.0];
const DUFFING_Z0: [f64; 2] = [1.0, -5.0];

/// Bits of u, s, ẇ at a few points (t, z, w), appended to `out`.
fn collect<C: Controller<f64>>(mut c: C, pts: &[(f64, Vec<f64>, Vec<f64>)], out: &mut Vec<u64>) {
    let m = c.input_dim();
    let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; c.memory_dim()]);
    for (t, z, w) in pts {
        c.compute(
            *t,
            z,
            w,
            ControlOutput {
                u: &mut u,
                s: &mut s,
                dw: &mut dw,
            },
        );
        assert!(c.fault().is_none());
        out.extend(u.iter().chain(&s).chain(&dw).map(|x| x.to_bits()));
    }
}

fn lorenz_points() -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    vec![
        (0.05, vec![1.3, 2.1, -3.7], vec![0.02, -0.05, 1.2]),
        (0.0, vec![2.0, 4.0, -5.0], vec![0.0, 0.0, 1.0]),
        (1.7, vec![-0.4, 0.01, 0.3], vec![-1.5, 2.5, 3.0]),
    ]
}

fn duffing_points() -> Vec<(f64, Vec<f64>, Vec<f64>)> {
    vec![
        (0.2, vec![0.8, -2.5], vec![0.01, 1.05]),
        (0.0, vec![1.0, -5.0], vec![0.0, 1.0]),
        (3.1, vec![-0.02, 0.4], vec![-0.7, 2.0]),
    ]
}

fn all_bits() -> Vec<u64> {
    let mut out = Vec::new();
    let ls = || NonlinearSurface::<f64, U3, U2>::paper_lorenz(LORENZ_Z0).unwrap();
    let ll = || PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap();
    let ds = || NonlinearSurface::paper_duffing(DUFFING_Z0).unwrap();
    let dl = || PaperAsta::new(1, PaperAstaGains::DUFFING).unwrap();
    collect(
        SlidingModeController::new(ls(), lorenz::paper_model(), ll()).unwrap(),
        &lorenz_points(),
        &mut out,
    );
    collect(
        SlidingModeController::new(ls().to_dyn(), lorenz::paper_model::<f64>().to_dyn(), ll())
            .unwrap(),
        &lorenz_points(),
        &mut out,
    );
    collect(
        SlidingModeController::new(ds(), duffing::paper_model(), dl()).unwrap(),
        &duffing_points(),
        &mut out,
    );
    collect(
        SlidingModeController::new(ds().to_dyn(), duffing::paper_model::<f64>().to_dyn(), dl())
            .unwrap(),
        &duffing_points(),
        &mut out,
    );
    // a non-identity B2: the general (QB*)⁻¹ product, with and without saturation
    let lm = lorenz::paper_model::<f64>();
    let b2 = Matrix2::new(2.0, 0.3, -0.4, 1.5);
    let model = RegularFormModel::new(*lm.a_star(), b2, *lm.nonlinearity()).unwrap();
    collect(
        SlidingModeController::new(ls(), model.clone(), ll()).unwrap(),
        &lorenz_points(),
        &mut out,
    );
    let opts = ControllerOptions {
        saturation: Some(Saturation::new(5.0)),
        ..ControllerOptions::default()
    };
    collect(
        SlidingModeController::with_options(ls(), model.clone(), ll(), opts).unwrap(),
        &lorenz_points(),
        &mut out,
    );
    collect(
        SlidingModeController::with_options(ls().to_dyn(), model.to_dyn(), ll(), opts).unwrap(),
        &lorenz_points(),
        &mut out,
    );
    out
}

#[test]
fn constant_input_outputs_are_pinned() {
    let bits = all_bits();
    if std::env::var_os("PIN_PRINT").is_some() {
        println!("const PINNED: [u64; {}] = {:#x?};", bits.len(), bits);
    }
    assert_eq!(bits.len(), PINNED.len());
    for (k, (a, b)) in bits.iter().zip(PINNED.iter()).enumerate() {
        assert_eq!(
            a,
            b,
            "output {k}: {} vs pinned {}",
            f64::from_bits(*a),
            f64::from_bits(*b)
        );
    }
}

/// Recorded on main before issue 14 (`PIN_PRINT=1` prints the current values).
const PINNED: [u64; 129] = [
    0xc0604970ba248ca9,
    0x4017caad4f994f6c,
    0x400d1c2746ba8cbf,
    0xc0024cdda31ce6fc,
    0xbfc5ac4c2bc6054a,
    0x3fbb3ffa5f8ab0f0,
    0x401ba470287655e5,
    0xc06aeb5017389ef1,
    0xc00b9200512c59e0,
    0x401964891c276403,
    0xc0082549ccec2fc3,
    0xbfc71eb309973ab2,
    0x3fb5fc06cdb2e84c,
    0x4021accec2b00c45,
    0x403a8fc8ff28560a,
    0x4011777fce3b8674,
    0xbfde7ba7d3990cea,
    0xbfd0d48e43fa8118,
    0x3fc669397dc014b4,
    0x3fb8bf466258a325,
    0x4003ab6ed3b20e2e,
    0xc0604970ba248ca9,
    0x4017caad4f994f6c,
    0x400d1c2746ba8cbf,
    0xc0024cdda31ce6fc,
    0xbfc5ac4c2bc6054a,
    0x3fbb3ffa5f8ab0f0,
    0x401ba470287655e5,
    0xc06aeb5017389ef1,
    0xc00b9200512c59e0,
    0x401964891c276403,
    0xc0082549ccec2fc3,
    0xbfc71eb309973ab2,
    0x3fb5fc06cdb2e84c,
    0x4021accec2b00c45,
    0x403a8fc8ff28560a,
    0x4011777fce3b8674,
    0xbfde7ba7d3990cea,
    0xbfd0d48e43fa8118,
    0x3fc669397dc014b4,
    0x3fb8bf466258a325,
    0x4003ab6ed3b20e2e,
    0xc033a53c762f5868,
    0x40213c35d1c2b45c,
    0xbfb999999999999a,
    0x3ffba102078090bd,
    0x40287dbada9a4f4c,
    0x402170a3d70a3d70,
    0xbfb999999999999a,
    0x3ffbcae85d85837a,
    0xc021700cf8221bfe,
    0x3fa5cd90d51cb6ec,
    0xbfb999999999999a,
    0x3fbf13411bd804f4,
    0xc033a53c762f5868,
    0x40213c35d1c2b45c,
    0xbfb999999999999a,
    0x3ffba102078090bd,
    0x40287dbada9a4f4c,
    0x402170a3d70a3d70,
    0xbfb999999999999a,
    0x3ffbcae85d85837a,
    0xc021700cf8221bfe,
    0x3fa5cd90d51cb6ec,
    0xbfb999999999999a,
    0x3fbf13411bd804f4,
    0xc050ca29d1237232,
    0xc0294e8857b1f547,
    0x400d1c2746ba8cbf,
    0xc0024cdda31ce6fc,
    0xbfc5ac4c2bc6054a,
    0x3fbb3ffa5f8ab0f0,
    0x402c309447127c76,
    0xc05b9e77d13dace5,
    0xc03ef8040f04c7d1,
    0x401964891c276403,
    0xc0082549ccec2fc3,
    0xbfc71eb309973ab2,
    0x3fb5fc06cdb2e84c,
    0x4032066aa0537883,
    0x402a4c90f120526c,
    0x401cc4e836cfe666,
    0xbfde7ba7d3990cea,
    0xbfd0d48e43fa8118,
    0x3fc669397dc014b4,
    0x3fb8bf466258a325,
    0x40140f2775cefcb6,
    0xc014000000000000,
    0xc014000000000000,
    0x400d1c2746ba8cbf,
    0xc0024cdda31ce6fc,
    0x0,
    0x0,
    0x0,
    0xc014000000000000,
    0xc014000000000000,
    0x401964891c276403,
    0xc0082549ccec2fc3,
    0x0,
    0x0,
    0x0,
    0x4014000000000000,
    0x4014000000000000,
    0xbfde7ba7d3990cea,
    0xbfd0d48e43fa8118,
    0x0,
    0x0,
    0x0,
    0xc014000000000000,
    0xc014000000000000,
    0x400d1c2746ba8cbf,
    0xc0024cdda31ce6fc,
    0x0,
    0x0,
    0x0,
    0xc014000000000000,
    0xc014000000000000,
    0x401964891c276403,
    0xc0082549ccec2fc3,
    0x0,
    0x0,
    0x0,
    0x4014000000000000,
    0x4014000000000000,
    0xbfde7ba7d3990cea,
    0xbfd0d48e43fa8118,
    0x0,
    0x0,
    0x0,
];
