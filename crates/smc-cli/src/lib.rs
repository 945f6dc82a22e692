//! # smc-cli
//!
//! The application behind the `smc` binary: commands, staged output directories, CSV/JSON
//! writers, figures, progress bars, the sweep journal (resume, merge) and the report of
//! `smc paper`, the journal and report of `smc tune`. Everything about scenario files themselves (schema, validation, building,
//! design analysis, the sweep engine) is the library crate `smc-scenario`.
#![forbid(unsafe_code)]

pub mod commands;
pub mod discretisation;
pub mod output;
pub mod paper;
pub mod plot;
pub mod run;
pub mod sweep;
pub mod tune;
