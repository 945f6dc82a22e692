//! One source of truth for `‖z1(0)‖` (issue 14): a controller reused for a run from another
//! initial state gives exactly the run of a controller built for that state, for both of the
//! paper's examples. `Simulation::run` starts every run with `Controller::start`, which resets
//! the surface's `‖z1(0)‖` (eq. 9) from the run's z0.

mod paper;

use paper::{HandDuffing, HandLorenz};
use smc_control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc_core::SlidingSurface;
use smc_integrate::StepperConfig;
use smc_sim::{SimOptions, SimOutcome, Simulation};
use smc_surface::NonlinearSurface;

const DUFFING_Z0: [f64; 2] = [1.0, -5.0];
const LORENZ_Z0: [f64; 3] = [2.0, 4.0, -5.0];

fn assert_same_run(a: &SimOutcome, b: &SimOutcome) {
    assert_eq!(a.stop, b.stop);
    assert_eq!(a.record.len(), b.record.len());
    for k in 0..a.record.len() {
        let (x, y) = (a.record.sample(k), b.record.sample(k));
        assert_eq!(x.t.to_bits(), y.t.to_bits(), "t at sample {k}");
        for (what, p, q) in [
            ("z", x.z, y.z),
            ("u", x.u, y.u),
            ("s", x.s, y.s),
            ("w", x.w, y.w),
        ] {
            let (pb, qb): (Vec<u64>, Vec<u64>) = (
                p.iter().map(|v| v.to_bits()).collect(),
                q.iter().map(|v| v.to_bits()).collect(),
            );
            assert_eq!(pb, qb, "{what} at sample {k} (t = {})", x.t);
        }
    }
    assert_eq!(a.final_z, b.final_z);
    assert_eq!(a.final_w, b.final_w);
}

/// Runs `$first` then `$second` on one [`Simulation`] (one controller whose surface was built
/// for `$first`) and `$second` on a fresh one built for it, with RK4 and Euler.
macro_rules! check_reuse {
    ($surface:path, $plant:expr, $gains:expr, $m:expr, $first:expr, $second:expr, $t:expr) => {{
        let build = |z0| {
            SlidingModeController::new(
                $surface(z0).unwrap(),
                $plant,
                PaperAsta::new($m, $gains).unwrap(),
            )
            .unwrap()
        };
        let opts = SimOptions::new(0.0, $t, 1e-2);
        let n = $first.len();
        for cfg in [
            StepperConfig::Rk4 { h: 1e-4 },
            StepperConfig::Euler { h: 1e-4 },
        ] {
            let mk = || cfg.build(n + $m + 1).unwrap();
            let mut reused = Simulation::new($plant, build($first), &opts).unwrap();
            let first = reused.run(&mut mk(), &$first).unwrap();
            let norm_before = reused
                .closed_loop()
                .controller()
                .surface()
                .z1_initial_norm();
            let again = reused.run(&mut mk(), &$second).unwrap();
            let norm_after = reused
                .closed_loop()
                .controller()
                .surface()
                .z1_initial_norm();
            let mut fresh = Simulation::new($plant, build($second), &opts).unwrap();
            let expected = fresh.run(&mut mk(), &$second).unwrap();
            // the test is sensitive: the two initial states have different ‖z1(0)‖, and the
            // first run is a different run
            assert_ne!(norm_before, norm_after);
            assert_eq!(
                norm_after,
                fresh.closed_loop().controller().surface().z1_initial_norm()
            );
            assert_ne!(first.record.z(1), expected.record.z(1));
            assert_same_run(&again, &expected);
            // and back: the reused controller reproduces its own first run
            let back = reused.run(&mut mk(), &$first).unwrap();
            assert_same_run(&back, &first);
        }
    }};
}

#[test]
fn reused_duffing_controller_runs_as_a_fresh_one() {
    check_reuse!(
        NonlinearSurface::paper_duffing,
        HandDuffing,
        PaperAstaGains::DUFFING,
        1,
        DUFFING_Z0,
        [-2.0, 3.0],
        3.0
    );
}

#[test]
fn reused_lorenz_controller_runs_as_a_fresh_one() {
    check_reuse!(
        NonlinearSurface::paper_lorenz,
        HandLorenz,
        PaperAstaGains::LORENZ,
        2,
        LORENZ_Z0,
        [-6.0, 1.0, 3.0],
        2.0
    );
}

/// The surface of a started controller is the only place `‖z1(0)‖` lives: a surface built
/// with another norm is reset to the run's, bit for bit as if built from it.
#[test]
fn start_resets_the_surface_norm_bit_for_bit() {
    use smc_core::Controller;
    let mut c = SlidingModeController::new(
        NonlinearSurface::paper_lorenz([10.0, 0.0, 0.0]).unwrap(),
        HandLorenz,
        PaperAsta::new(2, PaperAstaGains::LORENZ).unwrap(),
    )
    .unwrap();
    let fresh = NonlinearSurface::paper_lorenz(LORENZ_Z0).unwrap();
    let mut w0 = [0.0; 3];
    // init_memory is a pure query: the surface keeps its norm
    c.init_memory(0.0, &LORENZ_Z0, &mut w0);
    assert_eq!(c.surface().z1_initial_norm(), 10.0);
    c.start(0.0, &LORENZ_Z0, &mut w0);
    assert_eq!(
        c.surface().z1_initial_norm().to_bits(),
        fresh.z1_initial_norm().to_bits()
    );
    let (mut s1, mut s2) = ([0.0; 2], [0.0; 2]);
    c.surface().value(&[0.3, -0.2, 0.1], &mut s1);
    fresh.value(&[0.3, -0.2, 0.1], &mut s2);
    assert_eq!(s1, s2);
    // a z0 of the wrong length leaves it unchanged (the simulator refuses such a z0 first)
    let mut surf = fresh.clone();
    surf.reset_initial_state(&[1.0]);
    assert_eq!(surf.z1_initial_norm(), fresh.z1_initial_norm());
}
