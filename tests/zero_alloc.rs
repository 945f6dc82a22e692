//! Zero heap allocation after set-up, proven with dhat's counting global allocator (testing
//! mode): per controller step of the paper's law (eq. 26–28) in fixed-size and runtime-sized
//! (`Dyn`) form, per fixed-step closed-loop RK4 step (continuous mode: plant and controller
//! memory integrated together), per sampled-data period, and per step of the whole
//! `simulate` driver (its allocation count does not grow with the number of steps).
//!
//! Runs without the libtest harness (`harness = false` in the root Cargo.toml): dhat's
//! statistics are process-wide, and the harness's own threads (output capture, the
//! "running for over 60 s" watchdog) allocate at times of their choosing, which made the count
//! flaky. As a plain `main` this process has one thread, so every counted block is ours.

#[path = "../benches/common/mod.rs"]
mod common;

use common::*;
use smc::core::Controller;
use smc::integrate::{Rk4, Stepper};
use smc::plant::systems::{duffing, lorenz};
use smc::sim::{simulate, ClosedLoop, Mode, SimOptions};

use nalgebra::{Dyn, U2, U3};
use smc::control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc::plant::{ControlAffineModel, NoDisturbance, UncertainPlant};
use smc::surface::NonlinearSurface;

/// A drift or input-gain function.
type Fp = fn(f64, &[f64], &mut [f64]);

/// The Lorenz drift with a state-dependent input gain
/// `B2(z) = [[1.5 + 0.5 sin z1, 0.3 z2 / (1 + z2²)], [0.2 cos z3, 1.2]]`, as a
/// `ControlAffineModel` of dimension types `N`, `M` (fixed or `Dyn`).
fn varying_lorenz<N: nalgebra::Dim, M: nalgebra::Dim>(
    n: N,
    m: M,
) -> ControlAffineModel<f64, N, M, Fp, Fp>
where
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<N>,
{
    let drift = |_t: f64, z: &[f64], a: &mut [f64]| {
        a[0] = 10.0 * (z[1] - z[0]);
        a[1] = 28.0 * z[0] - z[1] - z[0] * z[2];
        a[2] = z[0] * z[1] - 8.0 / 3.0 * z[2];
    };
    let b2 = |_t: f64, z: &[f64], b: &mut [f64]| {
        b[0] = 1.5 + 0.5 * z[0].sin();
        b[1] = 0.2 * z[2].cos();
        b[2] = 0.3 * z[1] / (1.0 + z[1] * z[1]);
        b[3] = 1.2;
    };
    ControlAffineModel::new(n, m, drift as Fp, b2 as Fp).unwrap()
}

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

/// Heap blocks allocated so far (process-wide, cumulative).
fn blocks() -> u64 {
    dhat::HeapStats::get().total_blocks
}

/// Runs `steps` controller evaluations after set-up and returns the blocks they allocated.
fn controller_allocs<C: Controller<f64>>(mut c: C, t: f64, z: &[f64], w: &[f64]) -> u64 {
    let m = c.input_dim();
    let setup = blocks();
    let (mut u, mut s, mut dw) = (vec![0.0; m], vec![0.0; m], vec![0.0; c.memory_dim()]);
    let mut z = z.to_vec();
    // the counter does see heap allocations (these four buffers)
    assert_eq!(blocks() - setup, 4);
    let before = blocks();
    for k in 0..1000 {
        z[0] += 1e-3 * (k as f64).sin(); // vary the point: no branch is skipped by luck
        step(&mut c, t, &z, w, &mut u, &mut s, &mut dw);
        assert!(u.iter().all(|x| x.is_finite()));
    }
    blocks() - before
}

fn main() {
    no_heap_allocation_per_step_after_setup();
    println!("zero_alloc: no heap allocation per step after set-up (all checks passed)");
}

fn no_heap_allocation_per_step_after_setup() {
    let _profiler = dhat::Profiler::builder().testing().build();

    // --- controller steps, fixed and Dyn ---
    let (lt, lz, lw) = LORENZ_POINT;
    let (dt, dz, dw) = DUFFING_POINT;
    let (nt, nz, nw) = n12_point();
    let cases = [
        (
            "lorenz fixed",
            controller_allocs(lorenz_paper(), lt, &lz, &lw),
        ),
        (
            "lorenz Dyn",
            controller_allocs(lorenz_paper_dyn(), lt, &lz, &lw),
        ),
        (
            "duffing fixed",
            controller_allocs(duffing_paper(), dt, &dz, &dw),
        ),
        (
            "duffing Dyn",
            controller_allocs(duffing_paper_dyn(), dt, &dz, &dw),
        ),
        (
            "n=12 m=4 fixed",
            controller_allocs(n12_paper(), nt, &nz, &nw),
        ),
        (
            "n=12 m=4 Dyn",
            controller_allocs(n12_paper_dyn(), nt, &nz, &nw),
        ),
        (
            "state-dependent B2(z) fixed",
            controller_allocs(
                SlidingModeController::new(
                    lorenz_surface(),
                    varying_lorenz(U3, U2),
                    PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
                )
                .unwrap(),
                lt,
                &lz,
                &lw,
            ),
        ),
        (
            "state-dependent B2(z) Dyn",
            controller_allocs(
                SlidingModeController::new(
                    lorenz_surface().to_dyn(),
                    varying_lorenz(Dyn(3), Dyn(2)),
                    PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
                )
                .unwrap(),
                lt,
                &lz,
                &lw,
            ),
        ),
    ];
    for (name, n) in cases {
        dhat::assert_eq!(n, 0, "{} controller: {} blocks in 1000 steps", name, n);
    }

    // --- one fixed-step closed-loop RK4 step (continuous mode), fixed and Dyn controller ---
    let mut cl = ClosedLoop::new(lorenz::paper_plant(), lorenz_paper()).unwrap();
    let mut y = vec![0.0; cl.ode_dim()];
    cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
    let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
    let mut t = 0.0;
    let before = blocks();
    for _ in 0..2000 {
        t = rk.step(&mut cl, t, &mut y, 10.0).unwrap();
        cl.project(&mut y);
    }
    let n = blocks() - before;
    dhat::assert_eq!(n, 0, "Lorenz closed-loop RK4: {} blocks in 2000 steps", n);
    assert!(y.iter().all(|x| x.is_finite()) && (t - 0.2).abs() < 1e-9);

    let mut cl = ClosedLoop::new(lorenz::paper_plant(), lorenz_paper_dyn()).unwrap();
    let mut y = vec![0.0; cl.ode_dim()];
    cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
    let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
    let mut t = 0.0;
    let before = blocks();
    for _ in 0..2000 {
        t = rk.step(&mut cl, t, &mut y, 10.0).unwrap();
        cl.project(&mut y);
    }
    let n = blocks() - before;
    dhat::assert_eq!(
        n,
        0,
        "Lorenz (Dyn controller) closed-loop RK4: {} blocks",
        n
    );

    // --- closed-loop RK4 with a state-dependent B2(z) in controller and truth plant ---
    let ctl: SlidingModeController<f64, NonlinearSurface<f64, Dyn, Dyn>, _, _, Dyn, Dyn> =
        SlidingModeController::new(
            lorenz_surface().to_dyn(),
            varying_lorenz(Dyn(3), Dyn(2)),
            PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
        )
        .unwrap();
    let plant =
        UncertainPlant::new(varying_lorenz(Dyn(3), Dyn(2)), NoDisturbance { m: 2 }).unwrap();
    let mut cl = ClosedLoop::new(plant, ctl).unwrap();
    let mut y = vec![0.0; cl.ode_dim()];
    cl.initial_state(0.0, &LORENZ_Z0, &mut y).unwrap();
    let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
    let mut t = 0.0;
    let before = blocks();
    for _ in 0..2000 {
        t = rk.step(&mut cl, t, &mut y, 10.0).unwrap();
        cl.project(&mut y);
    }
    let n = blocks() - before;
    dhat::assert_eq!(n, 0, "state-dependent B2 closed-loop RK4: {} blocks", n);
    assert!(y.iter().all(|x| x.is_finite()) && cl.controller_fault().is_none());

    // --- closed-loop RK4 with plants written as expressions (`system = "custom"`, and
    // `system = "linear"` with f and d in x, evaluated at x = T⁻¹ z; built from the shipped
    // files): the compiled programs evaluate into preallocated registers and scratch ---
    for file in [
        "lorenz-expr.toml",
        "manipulator-expr.toml",
        "linear-x-expressions.toml",
    ] {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/scenarios")
            .join(file);
        let sc = smc::scenario::load(&path).unwrap();
        let b = smc::scenario::build::build(&sc).unwrap();
        let mut cl = ClosedLoop::new(b.plant, b.controller).unwrap();
        let mut y = vec![0.0; cl.ode_dim()];
        cl.initial_state(0.0, &sc.simulation.initial_state, &mut y)
            .unwrap();
        let mut rk = Rk4::new(1e-4, cl.ode_dim()).unwrap();
        let mut t = 0.0;
        let before = blocks();
        for _ in 0..2000 {
            t = rk.step(&mut cl, t, &mut y, 10.0).unwrap();
            cl.project(&mut y);
        }
        let n = blocks() - before;
        dhat::assert_eq!(n, 0, "{} closed-loop RK4: {} blocks in 2000 steps", file, n);
        assert!(y.iter().all(|x| x.is_finite()) && cl.controller_fault().is_none());
    }

    // --- one sampled-data period: sample, ZOH plant RK4 step, memory update ---
    let mut cl = ClosedLoop::new(duffing::paper_plant(), duffing_paper()).unwrap();
    let mut y = vec![0.0; cl.ode_dim()];
    cl.initial_state(0.0, &DUFFING_Z0, &mut y).unwrap();
    let (z, w) = y.split_at_mut(2);
    let mut rk = Rk4::new(1e-4, 2).unwrap();
    let mut t = 0.0;
    let before = blocks();
    for _ in 0..2000 {
        assert!(cl.sample(t, z, w).is_none());
        let tn = rk.step(&mut cl.held_plant(), t, z, t + 1e-4).unwrap();
        cl.advance_memory(tn - t, w);
        t = tn;
    }
    let n = blocks() - before;
    dhat::assert_eq!(
        n,
        0,
        "Duffing sampled-data period: {} blocks in 2000 periods",
        n
    );

    // --- the whole driver: allocations do not grow with the number of steps ---
    // Same output grid (50 points), 10× the steps: the record and buffers are allocated once.
    let run_blocks = |h: f64, mode: Mode| {
        let opts = SimOptions::new(0.0, 0.5, 1e-2).with_mode(mode);
        let dim = if matches!(mode, Mode::Continuous) {
            6
        } else {
            3
        };
        let mut rk = Rk4::new(h, dim).unwrap();
        let before = blocks();
        let o = simulate(
            lorenz::paper_plant(),
            lorenz_paper(),
            &mut rk,
            &LORENZ_Z0,
            &opts,
        )
        .unwrap();
        assert!(o.stop.is_completed(), "{:?}", o.stop);
        (blocks() - before, o.metrics.accepted_steps)
    };
    // One warm-up run first: process-wide one-time initialisations (measured: 4 blocks on the
    // first run) must not be counted against the run that happens to go first.
    run_blocks(1e-4, Mode::Continuous);
    let (b_coarse, s_coarse) = run_blocks(1e-4, Mode::Continuous);
    let (b_fine, s_fine) = run_blocks(1e-5, Mode::Continuous);
    assert!(s_fine >= 9 * s_coarse, "{s_fine} vs {s_coarse} steps");
    dhat::assert_eq!(
        b_fine,
        b_coarse,
        "simulate (continuous): {} blocks for {} steps vs {} for {}",
        b_fine,
        s_fine,
        b_coarse,
        s_coarse
    );
    let sampled = |ts: f64| Mode::Sampled { ts, substeps: 1 };
    let (b_coarse, _) = run_blocks(1e-4, sampled(1e-4));
    let (b_fine, _) = run_blocks(1e-5, sampled(1e-5));
    dhat::assert_eq!(
        b_fine,
        b_coarse,
        "simulate (sampled): {} blocks at Ts = 1e-5 vs {} at Ts = 1e-4",
        b_fine,
        b_coarse
    );
}
