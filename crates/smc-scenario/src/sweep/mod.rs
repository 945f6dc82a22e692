//! The Monte Carlo sweep engine: what a scenario's `[sweep]` table marks as random (the
//! initial state in a box, the uncertainty amplitude, the disturbance frequency, measurement
//! noise, the sample period, a parameter mismatch between the nominal model and the truth
//! plant), drawn per run from a generator seeded by [`draw::run_seed`]`(S, i)`.
//!
//! Run `i` depends only on `(scenario, S, i)`: not on the thread count, the order in which
//! runs are executed or the shard layout. [`run_one`] never fails: a run that cannot be built
//! or that faults is a row with `success = false` and its reason. [`summarize`] turns rows into
//! the summary statistics (success rate with its Wilson interval, metric distributions).
//! Journals, resuming and merging are file I/O and live in the application (`smc sweep`).

pub mod draw;
pub mod identity;
pub mod lanes;
pub mod one;
pub mod summary;
pub mod table;
pub mod wrap;

pub use identity::{identity, Identity};
pub use one::{guarded_run, run_one};
pub use summary::{summarize, wilson, Summary};
pub use table::{Columns, RunRow};
