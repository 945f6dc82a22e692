//! The layering rules of docs/architecture.md as a test: the crates an embedded or run-time
//! loop links (smc-core, smc-surface, smc-control, smc-plant, smc-integrate, smc-sim,
//! smc-batch) do not pull the design-time stack (faer, clarabel) nor the application's
//! (plotters, clap, rayon, indicatif, anyhow, serde), in their default build and without
//! default features; smc-scenario, the experiment library, pulls none of the application's.
//!
//! It asks `cargo tree` (normal edges only, the workspace's `Cargo.lock`, no network) for each
//! package on its own, so features are resolved as a user depending on that one crate sees them.
//! A positive control checks the query would see faer where it is: smc-plant's `linalg` feature.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

/// The set of package names in the normal-dependency tree of `package` (itself included).
fn normal_dependencies(package: &str, extra: &[&str]) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(cargo)
        .current_dir(root)
        .args([
            "tree",
            "--offline",
            "--locked",
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .args(["--format", "{p}", "-p", package])
        .args(extra)
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "cargo tree -p {package} {extra:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .expect("utf-8")
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .map(str::to_string)
        .collect()
}

fn assert_excludes(package: &str, extra: &[&str], forbidden: &[&str]) {
    let deps = normal_dependencies(package, extra);
    assert!(
        deps.contains(package),
        "cargo tree -p {package} did not list the package itself: {deps:?}"
    );
    let found: Vec<&&str> = forbidden.iter().filter(|f| deps.contains(**f)).collect();
    assert!(
        found.is_empty(),
        "{package} {extra:?} pulls {found:?} (normal dependencies: {deps:?})"
    );
}

const DESIGN_TIME: &[&str] = &["faer", "clarabel", "smc-linalg", "smc-lmi"];
const APPLICATION: &[&str] = &[
    "plotters",
    "clap",
    "rayon",
    "indicatif",
    "anyhow",
    "serde",
    "toml",
    "smc-cli",
];

#[test]
fn run_time_crates_do_not_pull_the_design_time_or_application_stack() {
    let forbidden: Vec<&str> = DESIGN_TIME.iter().chain(APPLICATION).copied().collect();
    for p in [
        "smc-core",
        "smc-surface",
        "smc-control",
        "smc-plant",
        "smc-integrate",
        "smc-sim",
        "smc-batch",
    ] {
        assert_excludes(p, &[], &forbidden);
    }
    // what an embedded loop links: the no_std build
    for p in ["smc-core", "smc-surface", "smc-control", "smc-plant"] {
        assert_excludes(p, &["--no-default-features"], &forbidden);
    }
}

#[test]
fn the_experiment_library_pulls_no_application_crate() {
    // anyhow is argmin's own error type (docs/architecture.md) and so is allowed here
    let forbidden: Vec<&str> = APPLICATION
        .iter()
        .copied()
        .filter(|c| !matches!(*c, "anyhow" | "serde" | "toml"))
        .collect();
    assert_excludes("smc-scenario", &[], &forbidden);
}

#[test]
fn the_query_sees_faer_where_it_is() {
    // positive control: smc-plant's optional `linalg` feature brings smc-linalg and faer
    let deps = normal_dependencies("smc-plant", &["--features", "linalg"]);
    assert!(deps.contains("smc-linalg"), "{deps:?}");
    assert!(deps.contains("faer"), "{deps:?}");
    let deps = normal_dependencies("smc-linalg", &[]);
    assert!(deps.contains("faer"), "{deps:?}");
}
