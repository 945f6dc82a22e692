//! # smc-scenario
//!
//! The experiment layer of the `smc` workspace as a library: everything between a scenario file
//! and a [`smc_sim::SimOutcome`], without any application dependency (no command-line parser,
//! no plotting, no progress bars), so that a notebook binding, a GUI or a job scheduler can
//! call it directly.
//!
//! | module | what |
//! |---|---|
//! | [`raw`] | the file's schema as serde structs (`deny_unknown_fields`) |
//! | [`spec`] | the checked types ([`Scenario`]) and diagnostics (file:line:col + dotted key) |
//! | `validate` | raw → checked, one function per table (private; [`parse`] calls it) |
//! | [`build`] | checked scenario → library objects (plant, surface, law, controller) |
//! | [`design`] | the design analysis of `smc check` as a value ([`design::DesignReport`]) |
//! | [`discretisation`] | the explicit vs implicit comparison of the law in sampled-data mode |
//! | [`run`] | simulator options and one simulation with the scenario's integrator |
//! | [`sweep`] | the Monte Carlo engine: seeded draws, `run_one`, summary statistics |
//! | [`tune`] | gain design over Monte Carlo draws with the theorems as hard constraints |
//!
//! Module dependencies point one way: `spec ← validate ← build ← {design, sweep, discretisation}`.
//!
//! ```no_run
//! let sc = smc_scenario::load(std::path::Path::new("examples/scenarios/lorenz.toml"))?;
//! let built = smc_scenario::build::build(&sc)?;
//! let opts = smc_scenario::run::sim_options(&sc);
//! let out = smc_scenario::run::simulate(&sc, built.plant, built.controller, &opts, &mut |_| {})?;
//! println!("‖z(T)‖ = {:e}", out.metrics.final_norm_z);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![forbid(unsafe_code)]

pub mod build;
pub mod design;
pub mod discretisation;
pub mod expr;
mod locate;
pub mod raw;
pub mod run;
pub mod spec;
pub mod sweep;
pub mod tune;
mod validate;

#[cfg(test)]
mod tests;

use std::path::Path;

pub use locate::LineCol;
pub use spec::{Diagnostic, Scenario, ScenarioError, Source};

/// Largest scenario file [`load`] reads (16 MiB): a scenario is a few kilobytes, so anything
/// near this is a mistake (`/dev/zero`, a data file), refused before it fills memory.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Reads and checks a scenario file: [`parse`] of its text, at most [`MAX_FILE_BYTES`] long.
pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
    use std::io::Read as _;
    let io = |source| ScenarioError::Io {
        file: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(ScenarioError::Invalid(Diagnostic {
            file: path.to_path_buf(),
            key: String::new(),
            pos: None,
            message: format!(
                "the file is larger than {} MiB: not a scenario file",
                MAX_FILE_BYTES >> 20
            ),
        }));
    }
    let text = String::from_utf8(bytes)
        .map_err(|e| io(std::io::Error::new(std::io::ErrorKind::InvalidData, e)))?;
    parse(path, &text)
}

/// Parses and checks scenario text (`file` is only used in messages): the TOML schema, every
/// range, shape and cross-key rule, then Assumptions 1–2 of the paper on the plant's
/// (A*, B*). Every error is a [`ScenarioError`] at the dotted key with its file position.
pub fn parse(file: &Path, text: &str) -> Result<Scenario, ScenarioError> {
    let source = Source {
        file: file.to_path_buf(),
        text: text.to_owned(),
    };
    let raw: raw::RawScenario =
        toml::from_str(text).map_err(|e| locate::syntax_error(&source, &e))?;
    let sc = validate::validate(raw, source)?;
    build::check_assumptions(&sc)?;
    Ok(sc)
}

/// Shortens (or lengthens) the horizon to `t` (the `--t-final` of `smc`), keeping
/// `dt_out ≤ t_final`; a `t` that is not finite and > 0 is bad input at `simulation.t_final`.
pub fn override_t_final(sc: &mut Scenario, t: f64) -> Result<(), ScenarioError> {
    if !(t.is_finite() && t > 0.0) {
        return Err(sc.source.invalid(
            "simulation.t_final",
            format!("--t-final must be a finite number > 0, got {t}"),
        ));
    }
    sc.simulation.t_final = t;
    if sc.simulation.dt_out > t {
        sc.simulation.dt_out = t;
    }
    // The new horizon must be able to finish like a file's own (bad input, exit code 2).
    validate::check_budget(sc, "simulation.t_final").map_err(|e| match e {
        ScenarioError::Invalid(mut d) => {
            d.message = format!("--t-final {}: {}", spec::num(t), d.message);
            ScenarioError::Invalid(d)
        }
        other => other,
    })
}

/// An error and its sources in one line, `"outer: inner: …"`, each cause once: a cause whose text
/// the message so far already contains (an error that prints its source and also returns it) is
/// skipped. The `smc` binary prints every error through this function.
pub fn error_chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        let text = c.to_string();
        // A cause whose text a wrapper already quoted (anywhere, not only at the end) is not
        // repeated: `smc` prints this chain for every error.
        if !out.contains(&text) {
            out.push_str(": ");
            out.push_str(&text);
        }
        cur = c.source();
    }
    out
}
