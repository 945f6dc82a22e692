//! # smc — robust adaptive sliding-mode control for uncertain MIMO nonlinear systems
//!
//! Facade crate: re-exports the layered crates of the workspace so that one dependency gives
//! the whole library. Users who want less (an embedded target, say) depend on the individual
//! crates instead.
//!
//! | module | crate | what |
//! |---|---|---|
//! | [`core`] | `smc-core` | traits and numeric helpers (no_std) |
//! | [`linalg`] | `smc-linalg` | regular form, controllability, Lyapunov/Riccati (design time) |
//! | [`surface`] | `smc-surface` | sliding surfaces and Theorem 1 |
//! | [`control`] | `smc-control` | control laws, including the paper's eq. (26)–(28) |
//! | [`plant`] | `smc-plant` | truth models and uncertainties |
//! | [`integrate`] | `smc-integrate` | ODE steppers |
//! | [`sim`] | `smc-sim` | closed loop, sampled data, metrics |
//! | [`lmi`] | `smc-lmi` | LMI feasibility (Riccati path; Clarabel SDP behind feature `sdp`) |
//! | [`compare`] | `smc-compare` | the paper's comparison methods, TSMC-LMI and SMC-NDO |
//! | [`scenario`] | `smc-scenario` | scenario files: schema, validation, builder, design report, sweep engine |
//!
//! `scenario` is always re-exported: beyond the crates above it only adds `serde`, `toml` and
//! `rand`, none of the application dependencies (command-line parsing, plotting, progress
//! bars) that stay in the `smc` binary's crate `smc-cli`.

//!
//! ## Example: the paper's Duffing–Holmes loop (Section IV.A), simulated
//!
//! Surface (eq. 9) + nominal model (eq. 39–40) + law (26)–(28) make the controller, whose
//! dimension types come from the model; [`sim`] integrates it with the truth plant (RK4,
//! h = 1e-4) and reports the metrics. No dimension type is written.
//!
//! ```
//! use smc::control::{PaperAsta, PaperAstaGains, SlidingModeController};
//! use smc::integrate::Rk4;
//! use smc::plant::systems::duffing;
//! use smc::sim::{SimOptions, Simulation};
//! use smc::surface::NonlinearSurface;
//!
//! let z0 = duffing::paper_initial_state::<f64>();
//! let surface = NonlinearSurface::paper_duffing(z0)?;
//! let law = PaperAsta::new(1, PaperAstaGains::DUFFING)?;
//! let controller = SlidingModeController::new(surface, duffing::paper_model(), law)?;
//!
//! let options = SimOptions::new(0.0, 3.0, 1e-3);
//! let mut sim = Simulation::new(duffing::paper_plant(), controller, &options)?;
//! let mut rk4 = Rk4::new(1e-4, sim.ode_dim())?;
//! let run = sim.run(&mut rk4, &z0)?;
//! assert!(run.stop.is_completed());
//! let reach = run.metrics.reaching_time.expect("reaches ‖s‖ < 1e-2");
//! assert!(reach < 1.0, "reaching time {reach} s");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub use smc_batch as batch;
pub use smc_compare as compare;
pub use smc_control as control;
pub use smc_core as core;
pub use smc_integrate as integrate;
pub use smc_linalg as linalg;
pub use smc_lmi as lmi;
pub use smc_plant as plant;
pub use smc_scenario as scenario;
pub use smc_sim as sim;
pub use smc_surface as surface;
