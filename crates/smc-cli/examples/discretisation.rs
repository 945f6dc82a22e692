//! Explicit vs implicit (backward-Euler) discretisation of the paper's law in sampled-data
//! mode (issue 16, `docs/reproduction.md` "Implicit discrete-time laws"): the paper's Duffing
//! (7 s) and Lorenz (3 s) loops, plant integrated by RK4 with 10 sub-steps per sample, the
//! controller sampled at Ts ∈ {1e-4, 1e-3, 5e-3, 1e-2}. For each Ts and discretisation: sup ‖s‖
//! and sup ‖z‖ after reaching, the total variation of u per second after reaching, final κ̂.
//! The runs and the table are `smc_scenario::discretisation`, the figures
//! `smc_cli::discretisation` (`smc paper` shows the same comparison).
//!
//! ```text
//! cargo run --release -p smc-cli --example discretisation [-- OUT_DIR]
//! ```
//!
//! Prints a Markdown table and writes `OUT_DIR/discretisation_{duffing,lorenz}.svg` (default
//! `OUT_DIR = target/discretisation`): ‖s‖ and κ̂ over time at Ts = 1e-3 for both laws.

use std::error::Error;
use std::path::{Path, PathBuf};

use smc_cli::discretisation::trace_figure;
use smc_cli::plot::render;
use smc_scenario::discretisation::{compare, markdown_table, SAMPLE_PERIODS};

fn main() -> Result<(), Box<dyn Error>> {
    let out_dir: PathBuf = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("target/discretisation"), PathBuf::from);
    std::fs::create_dir_all(&out_dir)?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    let mut all = Vec::new();
    for name in ["duffing", "lorenz"] {
        let base = smc_scenario::load(&root.join(format!("{name}.toml")))?;
        let rows = compare(&base, name, &SAMPLE_PERIODS)?;
        let at_1ms: Vec<_> = rows.iter().filter(|r| r.ts == 1e-3).collect();
        render(
            &out_dir.join(format!("discretisation_{name}")),
            &trace_figure(name, 1e-3, &at_1ms),
        )?;
        all.extend(rows);
    }
    print!("{}", markdown_table(&all));
    Ok(())
}
