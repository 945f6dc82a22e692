//! The shipped two-link manipulator (`smc::plant::systems::manipulator`, n = 4, m = 2,
//! `B2(z) = M(q)⁻¹`) under the paper's controller, eq. (26)–(28): the design model has no
//! payload, the truth plant carries 0.5 kg at the tip (its own `M'(q)`) and joint friction.
//! The same loop as `examples/scenarios/manipulator.toml` (`smc run` gives its figures);
//! numbers in docs/reproduction.md, "Beyond the paper's plant class".
//!
//! Run with `cargo run --release --example manipulator`.

use std::error::Error;

use nalgebra::Matrix2;
use smc::control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc::integrate::Rk4;
use smc::plant::systems::manipulator::{ManipulatorParams, ManipulatorUncertaintyParams};
use smc::sim::{SimOptions, Simulation};
use smc::surface::{InitialState, NonlinearSurface};

fn main() -> Result<(), Box<dyn Error>> {
    let arm = ManipulatorParams::default(); // uniform rods: 1 kg, 1 m, I = m l²/12
    let z0 = arm.initial_state::<f64>(); // q = [1.0, −0.8] rad, at rest
    let model = arm.model()?; // the surface's sizes are the model's (ModelDims)
    let surface = NonlinearSurface::for_model(
        &model,
        &Matrix2::from_diagonal_element(2.0), // Υ
        &Matrix2::from_diagonal_element(0.5), // Λ
        &Matrix2::from_diagonal_element(0.1), // Γ
        0.75,                                 // α
        InitialState::Z(&z0),
    )?;
    let gains = PaperAstaGains {
        k1: 3.0,
        k2: 50.0,
        k3: 5.0,
        delta: 2.0,
        kappa_hat0: 1.0,
    };
    let controller = SlidingModeController::new(surface, model, PaperAsta::new(2, gains)?)?;
    let truth = arm.truth(&ManipulatorUncertaintyParams::default())?;

    let mut sim = Simulation::new(truth, controller, &SimOptions::new(0.0, 5.0, 1e-3))?;
    let mut rk4 = Rk4::new(1e-4, sim.ode_dim())?;
    let run = sim.run(&mut rk4, &z0)?;
    let m = &run.metrics;
    println!("two-link manipulator, unknown 0.5 kg payload + friction, paper-asta");
    println!("  reaching time (‖s‖ < 1e-2): {:?} s", m.reaching_time);
    println!(
        "  ‖z‖ < 1e-2 from {:?} s, < 1e-3 from {:?} s",
        m.convergence_time_1e2, m.convergence_time_1e3
    );
    println!(
        "  ‖z(5)‖ = {:.3e}, max |u| = {:?} N·m, κ̂(5) = {:?}",
        m.final_norm_z, m.max_abs_u, m.final_kappa_hat
    );
    let u_end = run.record.u(run.record.len() - 1);
    // at q = 0 the held torque is the true arm's gravity torque [g1' + g2', g2']
    let truth_arm = arm.with_extra_payload(0.5);
    let [g1, g2] = truth_arm.gravity_coefficients();
    println!(
        "  u(5) = [{:.4}, {:.4}] N·m; gravity torque of the loaded arm at q = 0: [{:.4}, {:.4}]",
        u_end[0],
        u_end[1],
        g1 + g2,
        g2
    );
    Ok(())
}
