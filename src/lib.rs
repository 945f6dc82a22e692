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
