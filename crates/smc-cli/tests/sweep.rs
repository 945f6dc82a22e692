//! Monte Carlo sweeps: reproducibility across thread counts, shards + merge = one sweep,
//! resume after an interruption, failed runs counted with their reason, and the statistics
//! (Wilson interval, percentiles) against hand-computed values.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use smc_cli::sweep::{merge, run_sweep, spec_of, SweepError, SweepOptions};
use smc_core::{Plant, PlantInput};
use smc_scenario::sweep::draw::{draw, plant_params, run_seed};
use smc_scenario::sweep::summary::{quantile, Z95};
use smc_scenario::sweep::table::{Columns, RunRow};
use smc_scenario::sweep::wilson;
use smc_scenario::sweep::wrap::hashed_normal;
use smc_scenario::{self as scenario, Scenario};

/// The paper's Duffing example, shortened (1 s, h = 1e-3) so a sweep of a dozen runs is quick.
fn duffing(sweep: &str) -> String {
    format!(
        r#"
name = "duffing"
[plant]
system = "duffing"
[uncertainty]
kind = "paper"
[surface]
kind = "nonlinear"
upsilon = [[0.52]]
lambda = [[5.2]]
gamma = [[8.0]]
alpha = 0.85
[controller]
law = "paper-asta"
k1 = 15.0
k2 = 0.1
k3 = 0.1
delta = 0.85
[integrator]
kind = "rk4"
h = 1e-3
[simulation]
t_final = 1.0
dt_out = 1e-2
initial_state = [1.0, -5.0]
{sweep}
"#
    )
}

const FULL: &str = r#"
[sweep]
initial_state_min = [-2.0, -6.0]
initial_state_max = [2.0, 6.0]
uncertainty_scale = [0.5, 1.5]
disturbance_frequency_scale = [0.5, 2.0]
measurement_noise_std = 1e-3
ts = [1e-3, 5e-3]
parameter_mismatch = 0.2
"#;

fn load(text: &str) -> Scenario {
    scenario::parse(Path::new("test.toml"), text).expect("valid scenario")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("smc-sweep-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    d
}

fn opts(runs: u64, seed: u64) -> SweepOptions {
    SweepOptions {
        runs,
        seed,
        shard: None,
        resume: false,
        quiet: true,
        figures: false,
    }
}

fn read(dir: &Path, f: &str) -> String {
    fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

#[test]
fn same_seed_same_runs_csv_with_one_and_two_threads() {
    let sc = load(&duffing(FULL));
    let (a, b) = (tmp("t1"), tmp("t2"));
    let ra = pool(1)
        .install(|| run_sweep(&sc, &opts(12, 7), &a))
        .unwrap();
    let rb = pool(2)
        .install(|| run_sweep(&sc, &opts(12, 7), &b))
        .unwrap();
    assert_eq!((ra.ran, rb.ran), (12, 12));
    assert_eq!(read(&a, "runs.csv"), read(&b, "runs.csv"));
    assert_eq!(read(&a, "summary.json"), read(&b, "summary.json"));
    // One header and 12 rows, indices 0..12 in order, the journal gone.
    let csv = read(&a, "runs.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 13);
    for (i, l) in lines[1..].iter().enumerate() {
        assert!(
            l.starts_with(&format!("{i},{},", run_seed(7, i as u64))),
            "{l}"
        );
    }
    assert!(!a.join("runs.partial.csv").exists());
    // Another seed gives other draws.
    let c = tmp("t3");
    run_sweep(&sc, &opts(12, 8), &c).unwrap();
    assert_ne!(read(&a, "runs.csv"), read(&c, "runs.csv"));
    // Every row is a success or a counted failure.
    let failed: u64 = ra.summary.failures.values().sum();
    assert_eq!(ra.summary.success.successes + failed, 12);
    for d in [a, b, c] {
        let _ = fs::remove_dir_all(d);
    }
}

#[test]
fn shards_merge_to_the_single_sweep() {
    let sc = load(&duffing(FULL));
    let one = tmp("one");
    pool(2)
        .install(|| run_sweep(&sc, &opts(10, 3), &one))
        .unwrap();
    let mut dirs = Vec::new();
    let mut ran = 0;
    for k in 0..3 {
        let d = tmp(&format!("shard{k}"));
        let o = SweepOptions {
            shard: Some((k, 3)),
            ..opts(10, 3)
        };
        let r = run_sweep(&sc, &o, &d).unwrap();
        assert_eq!(r.summary.runs_recorded, [4, 3, 3][k as usize]);
        assert_eq!(r.summary.missing, 10 - r.summary.runs_recorded);
        ran += r.ran;
        dirs.push(d);
    }
    assert_eq!(ran, 10);
    let merged = tmp("merged");
    let s = merge(&dirs, &merged, false).unwrap();
    assert_eq!(s.missing, 0);
    assert_eq!(read(&merged, "runs.csv"), read(&one, "runs.csv"));
    assert_eq!(read(&merged, "summary.json"), read(&one, "summary.json"));
    assert_eq!(read(&merged, "sweep.json"), read(&one, "sweep.json"));
    // A shard of another seed is refused.
    let other = tmp("other");
    run_sweep(
        &sc,
        &SweepOptions {
            shard: Some((0, 3)),
            ..opts(10, 4)
        },
        &other,
    )
    .unwrap();
    let bad = tmp("bad-merge");
    let e = merge(&[dirs[1].clone(), other.clone()], &bad, false).unwrap_err();
    assert!(
        matches!(e, SweepError::Mismatch { what: "seed", .. }),
        "{e}"
    );
    for d in dirs.into_iter().chain([one, merged, other, bad]) {
        let _ = fs::remove_dir_all(d);
    }
}

#[test]
fn resume_skips_finished_runs_and_ignores_a_torn_line() {
    let sc = load(&duffing(FULL));
    let full = tmp("full");
    run_sweep(&sc, &opts(6, 11), &full).unwrap();
    // An interrupted sweep: manifest, and a journal with 3 finished rows and a torn 4th.
    let cut = tmp("cut");
    fs::create_dir_all(&cut).unwrap();
    fs::copy(full.join("sweep.json"), cut.join("sweep.json")).unwrap();
    let csv = read(&full, "runs.csv");
    let lines: Vec<&str> = csv.lines().collect();
    // Finished out of order, as parallel runs do.
    let journal = format!(
        "{}\n{}\n{}\n{}\n{}",
        lines[0],
        lines[3],
        lines[1],
        lines[5],
        &lines[2][..lines[2].len() / 2]
    );
    fs::write(cut.join("runs.partial.csv"), journal).unwrap();
    // Without --resume the directory is refused.
    let e = run_sweep(&sc, &opts(6, 11), &cut).unwrap_err();
    assert!(matches!(e, SweepError::Exists { .. }), "{e}");
    let r = run_sweep(
        &sc,
        &SweepOptions {
            resume: true,
            ..opts(6, 11)
        },
        &cut,
    )
    .unwrap();
    assert_eq!((r.ran, r.skipped), (3, 3));
    assert_eq!(read(&cut, "runs.csv"), csv);
    // Resuming a finished sweep runs nothing.
    let r = run_sweep(
        &sc,
        &SweepOptions {
            resume: true,
            ..opts(6, 11)
        },
        &cut,
    )
    .unwrap();
    assert_eq!((r.ran, r.skipped), (0, 6));
    // Resuming with another seed is refused.
    let e = run_sweep(
        &sc,
        &SweepOptions {
            resume: true,
            ..opts(6, 12)
        },
        &cut,
    )
    .unwrap_err();
    assert!(
        matches!(e, SweepError::Mismatch { what: "seed", .. }),
        "{e}"
    );
    for d in [full, cut] {
        let _ = fs::remove_dir_all(d);
    }
}

#[test]
fn failed_runs_are_counted_with_their_reason_and_the_sweep_goes_on() {
    // Divergence bound 4: every draw with ‖z0‖ ≥ 4 is rejected at setup; the others run.
    let text = duffing(
        r#"
[sweep]
initial_state_min = [-3.0, -5.0]
initial_state_max = [3.0, 5.0]
"#,
    )
    .replace(
        "initial_state = [1.0, -5.0]",
        "initial_state = [1.0, -2.0]\ndivergence_bound = 4.0",
    );
    let sc = load(&text);
    let d = tmp("fail");
    let r = run_sweep(&sc, &opts(20, 5), &d).unwrap();
    let cols = Columns::new(&sc, &spec_of(&sc));
    let csv = read(&d, "runs.csv");
    let rows: Vec<RunRow> = csv
        .lines()
        .skip(1)
        .map(|l| RunRow::parse(l, &cols).unwrap())
        .collect();
    assert_eq!(rows.len(), 20);
    let beyond = rows
        .iter()
        .filter(|r| r.drawn[0].hypot(r.drawn[1]) > 4.0)
        .count() as u64;
    assert!(beyond > 0 && beyond < 20, "{beyond}");
    assert_eq!(
        r.summary.failures.get("setup").copied().unwrap_or(0),
        beyond
    );
    for row in rows.iter().filter(|r| r.drawn[0].hypot(r.drawn[1]) > 4.0) {
        assert!(!row.success);
        assert!(
            row.reason.contains("beyond the divergence bound"),
            "{}",
            row.reason
        );
    }
    let failed: u64 = r.summary.failures.values().sum();
    assert_eq!(r.summary.success.successes + failed, 20);
    let _ = fs::remove_dir_all(d);
}

#[test]
fn step_budget_fault_is_a_failed_row_with_the_fault_text() {
    let text = duffing("").replace(
        "kind = \"rk4\"\nh = 1e-3",
        "kind = \"dopri5\"\nmax_steps = 50",
    );
    let sc = load(&text);
    let d = tmp("budget");
    let r = run_sweep(&sc, &opts(3, 1), &d).unwrap();
    assert_eq!(r.summary.success.successes, 0);
    assert_eq!(r.summary.failures.get("step-budget").copied(), Some(3));
    let csv = read(&d, "runs.csv");
    let row = csv.lines().nth(1).unwrap();
    assert!(row.contains("step budget of 50 steps"), "{row}");
    let _ = fs::remove_dir_all(d);
}

#[test]
fn drawn_parameters_stay_in_their_ranges() {
    let sc = load(&duffing(FULL));
    let spec = spec_of(&sc);
    let nominal = plant_params(&sc.plant);
    let mut lo = vec![f64::INFINITY; nominal.len()];
    let mut hi = vec![f64::NEG_INFINITY; nominal.len()];
    for i in 0..400 {
        let d = draw(&sc, &spec, 99, i);
        assert!((-2.0..=2.0).contains(&d.z0[0]) && (-6.0..=6.0).contains(&d.z0[1]));
        let us = d.uncertainty_scale.unwrap();
        assert!((0.5..=1.5).contains(&us));
        let fs = d.frequency_scale.unwrap();
        assert!((0.5..=2.0).contains(&fs));
        // Ts rounded to a multiple of h = 1e-3 inside [1e-3, 5e-3].
        let ts = d.ts.unwrap();
        assert!(
            (ts / 1e-3 - (ts / 1e-3).round()).abs() < 1e-9 && (1e-3..=5e-3 + 1e-12).contains(&ts)
        );
        for (j, ((_, v), (_, v0))) in d.params.iter().zip(&nominal).enumerate() {
            let r = v / v0;
            assert!((0.8..=1.2).contains(&r), "{r}");
            lo[j] = lo[j].min(r);
            hi[j] = hi[j].max(r);
        }
    }
    // 400 uniform draws cover the ±20 % range (the chance of missing 0.81 or 1.19 is ~2e-2⁰).
    for j in 0..nominal.len() {
        assert!(lo[j] < 0.81 && hi[j] > 1.19, "{j}: [{}, {}]", lo[j], hi[j]);
    }
    // The draw is a function of (seed, index) alone.
    assert_eq!(draw(&sc, &spec, 99, 17), draw(&sc, &spec, 99, 17));
    assert_ne!(draw(&sc, &spec, 99, 17).z0, draw(&sc, &spec, 99, 18).z0);
}

#[test]
fn wilson_interval_matches_closed_forms() {
    let z2 = Z95 * Z95;
    // k = n: lower bound n/(n + z²), upper 1.
    for n in [1u64, 8, 100, 1000] {
        let (lo, hi) = wilson(n, n, Z95);
        assert!((lo - n as f64 / (n as f64 + z2)).abs() < 1e-12);
        assert!((hi - 1.0).abs() < 1e-12);
    }
    // Endpoints p0 solve n(p̂ − p0)² = z² p0(1 − p0).
    for (k, n) in [(3u64, 10u64), (50, 100), (981, 1000), (1, 1000)] {
        let p = k as f64 / n as f64;
        let (lo, hi) = wilson(k, n, Z95);
        for p0 in [lo, hi] {
            let lhs = n as f64 * (p - p0).powi(2);
            let rhs = z2 * p0 * (1.0 - p0);
            assert!(
                (lhs - rhs).abs() < 1e-9 * (1.0 + rhs),
                "{k}/{n}: {lhs} vs {rhs}"
            );
        }
        assert!(lo < p && p < hi);
    }
    // Symmetric around 1/2 for k = n/2.
    let (lo, hi) = wilson(50, 100, Z95);
    assert!((lo + hi - 1.0).abs() < 1e-12);
}

#[test]
fn quantiles_are_numpy_type_7() {
    let v = [1.0, 2.0, 3.0, 4.0, 5.0];
    // numpy.percentile([1,2,3,4,5], [5, 50, 95]) = [1.2, 3.0, 4.8].
    assert!((quantile(&v, 0.05).unwrap() - 1.2).abs() < 1e-12);
    assert_eq!(quantile(&v, 0.5), Some(3.0));
    assert!((quantile(&v, 0.95).unwrap() - 4.8).abs() < 1e-12);
    assert_eq!(quantile(&[], 0.5), None);
    assert_eq!(quantile(&[7.0], 0.95), Some(7.0));
}

#[test]
fn csv_rows_round_trip_byte_for_byte() {
    let sc = load(&duffing(FULL));
    let cols = Columns::new(&sc, &spec_of(&sc));
    let mut metrics = vec![Some(0.1 + 0.2); cols.metrics.len()];
    metrics[2] = None;
    metrics[3] = Some(1e-300);
    metrics[4] = Some(f64::INFINITY);
    let row = RunRow {
        index: 42,
        seed: u64::MAX,
        drawn: (0..cols.drawn.len()).map(|i| -(i as f64) / 3.0).collect(),
        success: false,
        metrics,
        reason: "diverged: at t = 1, z = [1.0, 2.0] \"quoted\"".into(),
    };
    let line = row.to_line();
    let back = RunRow::parse(&line, &cols).unwrap();
    assert_eq!(back, row);
    assert_eq!(back.to_line(), line);
    assert_eq!(back.reason_class(), "diverged");
    // A torn line does not parse.
    assert!(RunRow::parse(&line[..line.len() - 3], &cols).is_none());
    // The header names every field of a row.
    assert_eq!(cols.header().split(',').count(), cols.len());
}

#[test]
fn hashed_noise_is_standard_normal() {
    let n = 200_000u64;
    let (mut s1, mut s2) = (0.0, 0.0);
    for k in 0..n {
        let x = hashed_normal(12345, k, k % 3);
        s1 += x;
        s2 += x * x;
    }
    let mean = s1 / n as f64;
    let var = s2 / n as f64 - mean * mean;
    // Standard errors: 1/√n ≈ 2.2e-3 for the mean, √(2/n) ≈ 3.2e-3 for the variance.
    assert!(mean.abs() < 1e-2, "{mean}");
    assert!((var - 1.0).abs() < 1.5e-2, "{var}");
    assert_eq!(hashed_normal(1, 2, 3), hashed_normal(1, 2, 3));
}

/// The sweep's frequency scale acts on the disturbance only (`smc_plant::TimeScaled`, composed
/// by the builder): k = 1 is the plain plant bit for bit, k = 2 moves only d's time argument.
#[test]
fn frequency_scaled_plant_is_the_plant_at_k_1_and_shifts_only_d() {
    use smc_scenario::build::{build_plant, build_plant_with, PlantOptions};
    let sc = load(&duffing(""));
    let scaled = |k: f64| {
        build_plant_with(
            &sc,
            PlantOptions {
                frequency_scale: Some(k),
            },
        )
        .unwrap()
    };
    let (z, u, s) = ([0.7, -1.3], [2.0], [0.4]);
    let input = PlantInput { u: &u, s: &s };
    for t in [0.0, 0.3, 1.7] {
        let mut f_d = [0.0; 2];
        build_plant(&sc).unwrap().rhs(t, &z, input, &mut f_d);
        let mut f1 = [0.0; 2];
        scaled(1.0).rhs(t, &z, input, &mut f1);
        assert_eq!(f1, f_d);
        // k = 2: the nominal part at t, the uncertainty at 2t. Duffing's d (eq. 40) is
        // 0.5 cos(5πt) + 0.2 sin z1 + 2 z1 z2 + 0.1 u: only the cosine term moves.
        let mut f2 = [0.0; 2];
        scaled(2.0).rhs(t, &z, input, &mut f2);
        let pi5 = 5.0 * std::f64::consts::PI;
        let expect = f_d[1] + 0.5 * ((pi5 * 2.0 * t).cos() - (pi5 * t).cos());
        assert_eq!(f2[0], f_d[0]);
        assert!((f2[1] - expect).abs() < 1e-12, "{} vs {expect}", f2[1]);
    }
}

#[test]
fn sweep_table_errors_name_the_key() {
    for (sweep, key) in [
        (
            "initial_state_min = [0.0]\ninitial_state_max = [1.0, 1.0]",
            "sweep.initial_state_min",
        ),
        ("initial_state_min = [0.0, 0.0]", "sweep"),
        ("uncertainty_scale = [2.0, 1.0]", "sweep.uncertainty_scale"),
        ("ts = [0.0, 1e-3]", "sweep.ts"),
        ("parameter_mismatch = 1.5", "sweep.parameter_mismatch"),
        (
            "measurement_noise_std = -1.0",
            "sweep.measurement_noise_std",
        ),
        ("success_norm = 0.0", "sweep.success_norm"),
    ] {
        let text = duffing(&format!("[sweep]\n{sweep}\n"));
        let e = scenario::parse(Path::new("t.toml"), &text).unwrap_err();
        let d = e.diagnostic().expect("diagnostic");
        assert_eq!(d.key, key, "{e}");
    }
    // An unknown key in [sweep] is a syntax error naming it.
    let e = scenario::parse(Path::new("t.toml"), &duffing("[sweep]\nruns = 3\n")).unwrap_err();
    assert!(e.to_string().contains("runs"), "{e}");
}

#[test]
fn binary_sweep_and_merge_exit_codes() {
    let dir = tmp("bin");
    fs::create_dir_all(&dir).unwrap();
    let file = dir.join("d.toml");
    fs::write(&file, duffing(FULL)).unwrap();
    let smc = env!("CARGO_BIN_EXE_smc");
    let run = |args: &[&str]| Command::new(smc).args(args).output().unwrap();
    let f = file.to_str().unwrap();
    let o = dir.join("o");
    let o = o.to_str().unwrap();
    // Bad shard: exit 2 (bad command line).
    let out = run(&["sweep", f, "--runs", "4", "--out", o, "--shard", "3/3"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s0 = dir.join("s0");
    let s1 = dir.join("s1");
    for (k, d) in [(0, &s0), (1, &s1)] {
        let out = run(&[
            "sweep",
            f,
            "--runs",
            "4",
            "--seed",
            "2",
            "--out",
            d.to_str().unwrap(),
            "--shard",
            &format!("{k}/2"),
            "--quiet",
            "--no-figures",
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let m = dir.join("m");
    let out = run(&[
        "merge",
        s0.to_str().unwrap(),
        s1.to_str().unwrap(),
        "--out",
        m.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(read(&m, "runs.csv").lines().count(), 5);
    assert!(m.join("histograms.png").exists() && m.join("scatter.svg").exists());
    // Sweeping into a finished sweep without --resume: exit 1 with the reason.
    let out = run(&[
        "sweep",
        f,
        "--runs",
        "4",
        "--seed",
        "2",
        "--out",
        m.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--resume"));
    let _ = fs::remove_dir_all(dir);
}

mod props {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// Any (S, i): the draw lies in the `[sweep]` ranges and is a function of (S, i).
        #[test]
        fn draws_stay_in_range(seed in any::<u64>(), index in any::<u64>()) {
            let sc = load(&duffing(FULL));
            let spec = spec_of(&sc);
            let d = draw(&sc, &spec, seed, index);
            prop_assert_eq!(d.seed, run_seed(seed, index));
            prop_assert!((-2.0..=2.0).contains(&d.z0[0]) && (-6.0..=6.0).contains(&d.z0[1]));
            for ((_, v), (_, v0)) in d.params.iter().zip(plant_params(&sc.plant)) {
                prop_assert!((0.8..=1.2).contains(&(v / v0)));
            }
            prop_assert_eq!(draw(&sc, &spec, seed, index), d);
        }

        /// Any row (finite or infinite numbers, absent metrics, any one-line reason) survives
        /// the CSV format unchanged.
        #[test]
        fn rows_round_trip(
            index in any::<u64>(),
            seed in any::<u64>(),
            success in any::<bool>(),
            x in prop::collection::vec(prop_oneof![
                any::<f64>().prop_filter("not NaN", |v| !v.is_nan()).prop_map(Some),
                Just(None),
            ], 40),
            reason in "[ -~]{0,60}",
        ) {
            let sc = load(&duffing(FULL));
            let cols = Columns::new(&sc, &spec_of(&sc));
            let row = RunRow {
                index,
                seed,
                drawn: x.iter().take(cols.drawn.len()).map(|v| v.unwrap_or(0.5)).collect(),
                success,
                metrics: x.iter().cycle().take(cols.metrics.len()).copied().collect(),
                reason,
            };
            let back = RunRow::parse(&row.to_line(), &cols);
            prop_assert_eq!(back, Some(row));
        }
    }
}

#[test]
fn sigkilled_sweep_resumes_to_the_uninterrupted_result() {
    let dir = tmp("kill");
    fs::create_dir_all(&dir).unwrap();
    let file = dir.join("d.toml");
    // h = 1e-4: each run takes a few milliseconds, so the kill lands mid-sweep.
    fs::write(
        &file,
        duffing(FULL)
            .replace("h = 1e-3", "h = 1e-4")
            .replace("ts = [1e-3, 5e-3]\n", ""),
    )
    .unwrap();
    let smc = env!("CARGO_BIN_EXE_smc");
    let f = file.to_str().unwrap();
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let args = |out: &Path| {
        vec![
            "sweep".to_string(),
            f.to_string(),
            "--runs".into(),
            "120".into(),
            "--seed".into(),
            "9".into(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
            "--quiet".into(),
            "--no-figures".into(),
        ]
    };
    let mut child = Command::new(smc).args(args(&killed)).spawn().unwrap();
    let journal = killed.join("runs.partial.csv");
    let t0 = std::time::Instant::now();
    loop {
        let rows = fs::read_to_string(&journal).map_or(0, |t| t.lines().count());
        if rows >= 6 || t0.elapsed().as_secs() > 60 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let _ = child.wait();
    let finished_before = !journal.exists();
    let kept = fs::read_to_string(&journal).map_or(0, |t| t.lines().count().saturating_sub(1));
    eprintln!("killed after {kept} journaled rows (finished before the kill: {finished_before})");
    assert!(finished_before || kept >= 5, "{kept}");
    let out = Command::new(smc)
        .args(args(&killed))
        .arg("--resume")
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = Command::new(smc).args(args(&whole)).output().unwrap();
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(read(&killed, "runs.csv"), read(&whole, "runs.csv"));
    assert_eq!(read(&killed, "summary.json"), read(&whole, "summary.json"));
    let _ = fs::remove_dir_all(dir);
}

fn resume(runs: u64, seed: u64) -> SweepOptions {
    SweepOptions {
        resume: true,
        ..opts(runs, seed)
    }
}

/// Issue 17.1: `--t-final 0.2` then `--resume` without it (or a merge of shards of different
/// horizons) pooled 0.2 s and 1 s runs into one success rate; the text hash could not see it.
#[test]
fn resume_or_merge_across_another_t_final_is_refused_naming_the_horizon() {
    let long = load(&duffing(FULL));
    let mut short = load(&duffing(FULL));
    scenario::override_t_final(&mut short, 0.5).unwrap();
    let d = tmp("tfinal");
    run_sweep(&short, &opts(3, 1), &d).unwrap();
    let e = run_sweep(&long, &resume(3, 1), &d).unwrap_err().to_string();
    assert!(e.contains("t_final") && e.contains("0.5"), "{e}");
    // Same horizon, another gain: the scenario differs, and the field is named.
    let other = load(&duffing(FULL).replace("k1 = 15.0", "k1 = 16.0"));
    let mut other_short = other.clone();
    scenario::override_t_final(&mut other_short, 0.5).unwrap();
    let e = run_sweep(&other_short, &resume(3, 1), &d)
        .unwrap_err()
        .to_string();
    assert!(e.contains("scenario") && e.contains("controller"), "{e}");
    // Shards of one sweep run with different --t-final are not merged.
    let (s0, s1) = (tmp("tfinal-s0"), tmp("tfinal-s1"));
    let shard = |k| SweepOptions {
        shard: Some((k, 2)),
        ..opts(4, 1)
    };
    run_sweep(&short, &shard(0), &s0).unwrap();
    run_sweep(&long, &shard(1), &s1).unwrap();
    let m = tmp("tfinal-m");
    let e = merge(&[s0.clone(), s1.clone()], &m, false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("t_final"), "{e}");
    assert!(!m.join("runs.csv").exists());
    // The same horizon resumes as before.
    run_sweep(&short, &resume(3, 1), &d).unwrap();
    for x in [d, s0, s1, m] {
        let _ = fs::remove_dir_all(x);
    }
}

/// Issue 17.1: a manifest of an older version has no effective identity; it is refused with a
/// clear message rather than trusted.
#[test]
fn old_manifest_without_effective_identity_is_refused_clearly() {
    let sc = load(&duffing(FULL));
    let d = tmp("legacy");
    run_sweep(&sc, &opts(2, 1), &d).unwrap();
    let man: serde_json::Value = serde_json::from_str(&read(&d, "sweep.json")).unwrap();
    let mut old = serde_json::Map::new();
    for k in [
        "scenario",
        "scenario_hash",
        "seed",
        "runs",
        "shard",
        "header",
        "success_norm",
    ] {
        old.insert(k.to_string(), man[k].clone());
    }
    fs::write(
        d.join("sweep.json"),
        serde_json::to_string_pretty(&old).unwrap(),
    )
    .unwrap();
    let e = run_sweep(&sc, &resume(2, 1), &d).unwrap_err().to_string();
    assert!(e.contains("older smc"), "{e}");
    let e = merge(std::slice::from_ref(&d), &tmp("legacy-m"), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("older smc"), "{e}");
    let _ = fs::remove_dir_all(d);
}

/// An interrupted sweep: the manifest of a full one and a journal with the given body.
fn cut_sweep(name: &str, runs: u64, body: impl Fn(&[&str]) -> String) -> (PathBuf, String) {
    let sc = load(&duffing(FULL));
    let full = tmp(&format!("{name}-full"));
    run_sweep(&sc, &opts(runs, 11), &full).unwrap();
    let cut = tmp(name);
    fs::create_dir_all(&cut).unwrap();
    fs::copy(full.join("sweep.json"), cut.join("sweep.json")).unwrap();
    let csv = read(&full, "runs.csv");
    let lines: Vec<&str> = csv.lines().collect();
    fs::write(cut.join("runs.partial.csv"), body(&lines)).unwrap();
    let _ = fs::remove_dir_all(full);
    (cut, csv)
}

/// Issue 17.3: a torn last line got the next row appended onto it. Resume now truncates the
/// journal to its last complete line before appending. Seen in the journal of a resume that
/// fails after its runs (a directory where a figure must go).
#[test]
fn torn_journal_line_is_truncated_before_resume_appends() {
    let (cut, csv) = cut_sweep("torn", 4, |l| {
        format!("{}\n{}\n{}", l[0], l[2], &l[1][..l[1].len() / 2])
    });
    let j = cut.join("runs.partial.csv");
    let sc = load(&duffing(FULL));
    let cols = Columns::new(&sc, &spec_of(&sc));
    // A resume refused at once (another seed) does not touch the journal.
    let before = fs::read(&j).unwrap();
    assert!(run_sweep(&sc, &resume(4, 12), &cut).is_err());
    assert_eq!(fs::read(&j).unwrap(), before);
    fs::create_dir_all(cut.join("histograms.svg")).unwrap();
    let o = SweepOptions {
        figures: true,
        ..resume(4, 11)
    };
    assert!(run_sweep(&sc, &o, &cut).is_err());
    let text = read(&cut, "runs.partial.csv");
    assert!(text.ends_with('\n'), "{text}");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5, "{text}");
    for l in &lines[1..] {
        let r = RunRow::parse(l, &cols);
        assert_eq!(r.map(|r| r.to_line()).as_deref(), Some(*l), "glued: {l}");
    }
    fs::remove_dir_all(cut.join("histograms.svg")).unwrap();
    let r = run_sweep(&sc, &resume(4, 11), &cut).unwrap();
    assert_eq!((r.ran, r.skipped), (0, 4));
    assert_eq!(read(&cut, "runs.csv"), csv);
    assert!(!j.exists());
    let _ = fs::remove_dir_all(cut);
}

/// Resume says which torn line it dropped.
#[test]
fn resume_names_the_torn_line_it_dropped() {
    let (cut, csv) = cut_sweep("torn-note", 3, |l| {
        format!("{}\n{}\n{}", l[0], l[2], &l[1][..3])
    });
    let sc = load(&duffing(FULL));
    let r = run_sweep(&sc, &resume(3, 11), &cut).unwrap();
    assert_eq!((r.ran, r.skipped), (2, 1));
    assert!(
        r.notes.iter().any(|n| n.contains("runs.partial.csv:3")),
        "{:?}",
        r.notes
    );
    assert_eq!(read(&cut, "runs.csv"), csv);
    let _ = fs::remove_dir_all(cut);
}

/// Issue 17.3: a garbled complete line (a torn row with the next one glued on, as older
/// versions wrote) was skipped or even accepted; resume and merge now refuse it, naming file
/// and line. Merge also refuses a torn last line instead of silently dropping it.
#[test]
fn garbled_or_torn_journal_lines_are_refused_with_file_and_line() {
    let (glued, _) = cut_sweep("glued", 4, |l| {
        // Row 1 torn inside its reason field, row 3 glued onto it: parses, but is not a row.
        let torn = &l[2][..l[2].len() - 1];
        format!("{}\n{}\n{torn}{}\n", l[0], l[1], l[4])
    });
    let sc = load(&duffing(FULL));
    let e = run_sweep(&sc, &resume(4, 11), &glued)
        .unwrap_err()
        .to_string();
    assert!(e.contains("runs.partial.csv:3"), "{e}");
    let e = merge(std::slice::from_ref(&glued), &tmp("glued-m"), false)
        .unwrap_err()
        .to_string();
    assert!(e.contains("runs.partial.csv:3"), "{e}");
    let (torn, _) = cut_sweep("torn-merge", 4, |l| {
        format!("{}\n{}\n{}", l[0], l[2], &l[1][..5])
    });
    let m = tmp("torn-merge-m");
    let e = merge(std::slice::from_ref(&torn), &m, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("runs.partial.csv:3") && e.contains("torn"),
        "{e}"
    );
    for d in [glued, torn, m, tmp("glued-m")] {
        let _ = fs::remove_dir_all(d);
    }
}

/// Issue 17.4: `--resume` with another `--runs` rewrote the manifest and reported more runs
/// recorded than requested. Rule: a larger --runs extends the sweep, a smaller one is refused.
#[test]
fn resume_with_more_runs_extends_and_with_fewer_is_refused() {
    let sc = load(&duffing(FULL));
    let (d, whole) = (tmp("extend"), tmp("extend-whole"));
    run_sweep(&sc, &opts(3, 5), &d).unwrap();
    run_sweep(&sc, &opts(5, 5), &whole).unwrap();
    let r = run_sweep(&sc, &resume(5, 5), &d).unwrap();
    assert_eq!((r.ran, r.skipped), (2, 3));
    assert_eq!((r.summary.runs_requested, r.summary.runs_recorded), (5, 5));
    assert_eq!(read(&d, "runs.csv"), read(&whole, "runs.csv"));
    assert_eq!(read(&d, "summary.json"), read(&whole, "summary.json"));
    assert_eq!(read(&d, "sweep.json"), read(&whole, "sweep.json"));
    let before = read(&d, "sweep.json");
    let e = run_sweep(&sc, &resume(2, 5), &d).unwrap_err().to_string();
    assert!(e.contains("extend") && e.contains("--runs 2"), "{e}");
    assert_eq!(read(&d, "sweep.json"), before);
    for x in [d, whole] {
        let _ = fs::remove_dir_all(x);
    }
}

/// Issues 17.8 and 17.11: `--runs 1e9` built an 8 GB index list before the first run, and
/// `--runs 0` or a nominal scenario that cannot be built became "0/N succeeded", exit 0.
/// All are exit 2 before any run, with nothing written.
#[test]
fn absurd_or_zero_runs_and_unbuildable_nominal_exit_2_before_any_run() {
    let dir = tmp("bad-runs");
    fs::create_dir_all(&dir).unwrap();
    let file = dir.join("d.toml");
    fs::write(&file, duffing(FULL)).unwrap();
    let smc = env!("CARGO_BIN_EXE_smc");
    let o = dir.join("o");
    let sweep = |f: &Path, runs: &str| {
        let t0 = std::time::Instant::now();
        let out = Command::new(smc)
            .args(["sweep", f.to_str().unwrap(), "--runs", runs, "--quiet"])
            .arg("--out")
            .arg(&o)
            .output()
            .unwrap();
        (out, t0.elapsed())
    };
    for runs in ["0", "1000000000", "18446744073709551615"] {
        let (out, took) = sweep(&file, runs);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--runs {runs}: {err}");
        assert!(err.contains("--runs"), "{err}");
        assert!(took.as_secs() < 10, "{took:?}");
        assert!(!o.exists());
    }
    // A scenario that parses but whose nominal build fails (from tests/bad).
    let bad = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let unbuildable = fs::read_dir(&bad)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .find(|p| scenario::load(p).is_ok_and(|sc| smc_scenario::build::build(&sc).is_err()))
        .expect("a tests/bad scenario that fails only at build");
    let (out, _) = sweep(&unbuildable, "3");
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}: {}",
        unbuildable.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!o.exists());
    let _ = fs::remove_dir_all(dir);
}

#[test]
fn shard_len_counts_the_shard_arithmetically() {
    for runs in 0..20 {
        for n in 1..6 {
            for k in 0..n {
                let want = (0..runs).filter(|i| i % n == k).count() as u64;
                assert_eq!(smc_cli::sweep::shard_len(runs, k, n), want);
            }
        }
    }
    assert_eq!(smc_cli::sweep::shard_len(u64::MAX, 0, 1), u64::MAX);
}

/// Two writers of one `--out`: a sweep or a merge into a directory whose lock a live process
/// holds is refused, naming the lock, before it writes anything (it would otherwise append its
/// rows to the other sweep's journal). The lock is taken in place, beside the directory, as
/// `smc run` takes it for its staged output.
#[test]
fn sweep_and_merge_into_a_directory_another_smc_holds_are_refused() {
    let sc = load(&duffing(""));
    let out = tmp("locked");
    let lock_of = |d: &Path| {
        let name = d.file_name().unwrap().to_string_lossy().into_owned();
        d.parent().unwrap().join(format!(".{name}.lock"))
    };
    let lock = lock_of(&out);
    let lock_name = lock.file_name().unwrap().to_string_lossy().into_owned();
    let _ = fs::remove_file(&lock);
    // This test process is alive: the lock is not stale.
    fs::write(&lock, format!("{}\n", std::process::id())).unwrap();
    let refused = |e: SweepError| {
        let text = e.to_string();
        assert!(
            text.contains("in use by another smc process") && text.contains(&lock_name),
            "{text}"
        );
    };
    refused(run_sweep(&sc, &opts(2, 1), &out).unwrap_err());
    assert!(!out.exists(), "nothing written while the lock is held");
    let src = tmp("locked-src");
    run_sweep(&sc, &opts(2, 1), &src).unwrap();
    refused(merge(std::slice::from_ref(&src), &out, false).unwrap_err());
    assert!(!out.exists());
    // Released: both go through, and the guard removes its lock file again.
    fs::remove_file(&lock).unwrap();
    merge(&[src], &out, false).unwrap();
    assert!(!lock.exists());
    let out2 = tmp("locked-2");
    run_sweep(&sc, &opts(2, 1), &out2).unwrap();
    assert!(!lock_of(&out2).exists());
}

/// `lorenz-filippov.toml` (Dormand–Prince through the sliding mode) shortened to 1.2 s (past
/// the sliding onset at ≈ 0.84 s), with a `[sweep]` table.
fn lorenz_filippov(sweep: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    let text = fs::read_to_string(root.join("lorenz-filippov.toml")).unwrap();
    assert!(text.contains("t_final = 3.0"));
    format!(
        "{}\n{sweep}",
        text.replace("t_final = 3.0", "t_final = 1.2")
    )
}

/// The metric columns of a sweep row that `smc run`'s metrics have under another name, from
/// `m` and `t_reached`.
fn row_metrics_of(cols: &Columns, m: &smc_sim::Metrics, t_reached: f64) -> Vec<(String, f64)> {
    let mut out = vec![
        ("t_reached".to_string(), Some(t_reached)),
        ("reaching_time".into(), m.reaching_time),
        ("convergence_time_1e-2".into(), m.convergence_time_1e2),
        ("convergence_time_1e-3".into(), m.convergence_time_1e3),
        ("iae".into(), Some(m.iae)),
        ("ise".into(), Some(m.ise)),
        ("itae".into(), Some(m.itae)),
        ("control_energy".into(), Some(m.control_energy)),
        ("final_norm_z".into(), Some(m.final_norm_z)),
        ("final_kappa_hat".into(), m.final_kappa_hat),
        ("rhs_evaluations".into(), Some(m.rhs_evals as f64)),
        ("accepted_steps".into(), Some(m.accepted_steps as f64)),
    ];
    for (i, (&a, &tv)) in m.max_abs_u.iter().zip(&m.total_variation_u).enumerate() {
        out.push((format!("max_abs_u_{}", i + 1), Some(a)));
        out.push((format!("total_variation_u_{}", i + 1), Some(tv)));
    }
    assert!(out.iter().all(|(k, _)| cols.metrics.contains(k)));
    out.into_iter()
        .map(|(k, v)| (k, v.expect("every compared metric is present")))
        .collect()
}

/// A sweep of an `integrator.sliding = "filippov"` scenario runs (it was refused): each row's
/// metrics are, bit for bit, those of the full recorded run of the same draw (what `smc run`
/// computes from its record), the metrics-only run's located events are those of the recorded
/// run, and the draws actually differ.
#[test]
fn filippov_sweep_rows_equal_the_recorded_runs_of_the_same_draws() {
    let sc = load(&lorenz_filippov(
        "[sweep]\ninitial_state_min = [1.5, 3.5, -5.5]\ninitial_state_max = [2.5, 4.5, -4.5]\nuncertainty_scale = [0.8, 1.2]\n",
    ));
    let spec = spec_of(&sc);
    let cols = Columns::new(&sc, &spec);
    let mut rhs = Vec::new();
    for i in 0..3 {
        let row = smc_scenario::sweep::run_one(&sc, &spec, &cols, 11, i);
        assert!(row.success, "run {i}: {}", row.reason);
        let d = draw(&sc, &spec, 11, i);
        let (_, truth) = smc_scenario::sweep::draw::apply(&sc, &d);
        // smc run's path: build, simulate with the typed parts, metrics from the record
        let built = smc_scenario::build::build(&truth).unwrap();
        let opts = smc_scenario::run::sim_options(&truth);
        let full = smc_scenario::run::simulate_built(&truth, built, &opts, &mut |_| {}).unwrap();
        assert!(full.stop.is_completed());
        let sl = full
            .metrics
            .sliding
            .as_ref()
            .expect("events in the metrics");
        assert_eq!(sl.entries, 1, "run {i}: {sl:?}");
        assert!(sl.sliding_at_end);
        for (k, v) in row_metrics_of(&cols, &full.metrics, full.t_reached) {
            let j = cols.metrics.iter().position(|c| *c == k).unwrap();
            assert_eq!(row.metrics[j], Some(v), "run {i}, {k}");
        }
        assert_eq!(row.metrics[0], Some(1.0), "completed");
        // the metrics-only run: the same metrics, the events included
        let built = smc_scenario::build::build(&truth).unwrap();
        let (mo, _) =
            smc_scenario::run::simulate_metrics(&truth, built.plant, built.controller, &opts, &[])
                .unwrap();
        assert_eq!(mo.record.len(), 0, "no rows stored");
        let (mut a, mut b) = (mo.metrics.clone(), full.metrics.clone());
        a.wall_seconds = 0.0;
        b.wall_seconds = 0.0;
        assert_eq!(a, b, "run {i}");
        rhs.push(full.metrics.rhs_evals);
    }
    assert!(
        rhs[0] != rhs[1] && rhs[1] != rhs[2],
        "draws differ: {rhs:?}"
    );
}

/// The number(s) of the first `"key": …` of a JSON text, parsed by Rust's exact `f64` parser
/// (serde_json's default float parser may be one ulp off, and the comparison is bit for bit).
fn json_numbers(text: &str, key: &str) -> Vec<f64> {
    let pat = format!("\"{key}\": ");
    let at = text.find(&pat).unwrap_or_else(|| panic!("no {key}")) + pat.len();
    let rest = &text[at..];
    let raw = if rest.starts_with('[') {
        &rest[1..rest.find(']').unwrap()]
    } else {
        &rest[..rest.find([',', '\n']).unwrap()]
    };
    raw.split(',')
        .map(|x| x.trim().parse().unwrap_or_else(|_| panic!("{key}: {x:?}")))
        .collect()
}

/// `smc sweep` of a Filippov scenario whose draw is the file itself (a degenerate box) gives
/// per-run metrics equal to `smc run`'s metrics.json; a random sample period or measurement
/// noise is refused at its key (exit code 2).
#[test]
fn binary_filippov_sweep_equals_smc_run_and_refuses_sampling_and_noise() {
    let dir = tmp("filippov-bin");
    fs::create_dir_all(&dir).unwrap();
    let file = dir.join("lf.toml");
    fs::write(
        &file,
        lorenz_filippov(
            "[sweep]\ninitial_state_min = [2.0, 4.0, -5.0]\ninitial_state_max = [2.0, 4.0, -5.0]\n",
        ),
    )
    .unwrap();
    let smc = env!("CARGO_BIN_EXE_smc");
    let run = |args: &[&str]| Command::new(smc).args(args).output().unwrap();
    let f = file.to_str().unwrap();
    let (sw, one) = (dir.join("sw"), dir.join("one"));
    let o = run(&[
        "sweep",
        f,
        "--runs",
        "2",
        "--quiet",
        "--out",
        sw.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = run(&[
        "run",
        f,
        "--quiet",
        "--no-figures",
        "--out",
        one.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = read(&one, "metrics.json");
    let m: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(m["sliding"]["entries"], 1);
    let csv = read(&sw, "runs.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |row: &[&str], k: &str| -> f64 {
        let j = header.iter().position(|h| *h == k).unwrap();
        row[j].parse().unwrap()
    };
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    for row in &rows {
        assert_eq!(
            row[header.iter().position(|h| *h == "success").unwrap()],
            "true"
        );
        for (k, key) in [
            ("iae", "iae"),
            ("itae", "itae"),
            ("control_energy", "control_energy"),
            ("final_norm_z", "final_norm_z"),
            ("final_kappa_hat", "final_kappa_hat"),
            ("rhs_evaluations", "rhs_evaluations"),
            ("accepted_steps", "accepted_steps"),
            ("t_reached", "t_final"),
        ] {
            assert_eq!(col(row, k), json_numbers(&text, key)[0], "{k}");
        }
        let tv = json_numbers(&text, "total_variation_u");
        assert_eq!(tv.len(), 2);
        for (i, v) in tv.iter().enumerate() {
            assert_eq!(col(row, &format!("total_variation_u_{}", i + 1)), *v);
        }
    }
    for (table, key) in [
        ("ts = [1e-3, 2e-3]", "sweep.ts"),
        (
            "measurement_noise_std = 1e-4",
            "sweep.measurement_noise_std",
        ),
    ] {
        let bad = dir.join("bad.toml");
        fs::write(&bad, lorenz_filippov(&format!("[sweep]\n{table}\n"))).unwrap();
        let out = dir.join("bad-out");
        let o = run(&[
            "sweep",
            bad.to_str().unwrap(),
            "--runs",
            "1",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{table}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(key) && err.contains("filippov"), "{err}");
    }
    let _ = fs::remove_dir_all(&dir);
}
