//! The shipped quadrotor attitude model (`smc::plant::systems::quadrotor`, n = 6, m = 3,
//! `B2(η) = W(η) J⁻¹`) under the paper's controller, eq. (26)–(28): the truth inertia is off by
//! [+20 %, −15 %, +25 %] and a "1 − cosine" gust torque acts on 1 s ≤ t ≤ 1.5 s. Then the same
//! controller from a state beyond the model's domain (|cos θ| < 0.1): the run stops with a
//! controller fault naming the time and the state. The loop of
//! `examples/scenarios/quadrotor.toml`; numbers in docs/reproduction.md.
//!
//! Run with `cargo run --release --example quadrotor`.

use std::error::Error;

use nalgebra::Matrix3;
use smc::control::{PaperAsta, PaperAstaGains, SlidingModeController};
use smc::integrate::Rk4;
use smc::plant::systems::quadrotor::{QuadrotorParams, QuadrotorUncertaintyParams};
use smc::sim::{SimOptions, SimOutcome, Simulation};
use smc::surface::{InitialState, NonlinearSurface};

fn run(z0: [f64; 6], t_final: f64) -> Result<SimOutcome, Box<dyn Error>> {
    let quad = QuadrotorParams::default(); // OS4 inertia, min_cos_pitch = 0.1
    let model = quad.model()?; // the surface's sizes are the model's (ModelDims)
    let surface = NonlinearSurface::for_model(
        &model,
        &Matrix3::from_diagonal_element(2.0), // Υ
        &Matrix3::from_diagonal_element(0.5), // Λ
        &Matrix3::from_diagonal_element(0.1), // Γ
        0.75,                                 // α
        InitialState::Z(&z0),
    )?;
    let gains = PaperAstaGains {
        k1: 3.0,
        k2: 1.0,
        k3: 5.0,
        delta: 200.0,
        kappa_hat0: 1.0,
    };
    let controller = SlidingModeController::new(surface, model, PaperAsta::new(3, gains)?)?;
    let truth = quad.truth(&QuadrotorUncertaintyParams::default())?;
    let mut sim = Simulation::new(truth, controller, &SimOptions::new(0.0, t_final, 1e-3))?;
    let mut rk4 = Rk4::new(1e-4, sim.ode_dim())?;
    Ok(sim.run(&mut rk4, &z0)?)
}

fn main() -> Result<(), Box<dyn Error>> {
    let o = run(QuadrotorParams::default().initial_state(), 5.0)?;
    let m = &o.metrics;
    println!("quadrotor attitude from η = (0.5, −0.4, 0.3) rad, inertia error + gust, paper-asta");
    println!("  reaching time (‖s‖ < 1e-2): {:?} s", m.reaching_time);
    println!(
        "  ‖z‖ < 1e-2 from {:?} s, < 1e-3 from {:?} s",
        m.convergence_time_1e2, m.convergence_time_1e3
    );
    println!(
        "  ‖z(5)‖ = {:.3e}, max |u| = {:?} N·m",
        m.final_norm_z, m.max_abs_u
    );

    // pitched up to 83.1° and still rising at 20 rad/s: outside the model's domain within a few ms
    let o = run([0.0, 1.45, 0.0, 0.0, 20.0, 0.0], 1.0)?;
    match o.stop.fault() {
        Some(f) => println!("  from θ = 83.1°, θ̇ = 20 rad/s: {f}"),
        None => println!("  from θ = 83.1°: no fault ({:?})", o.stop),
    }
    println!(
        "  record kept up to t = {:?} s ({} samples)",
        o.record.times().last(),
        o.record.len()
    );
    Ok(())
}
