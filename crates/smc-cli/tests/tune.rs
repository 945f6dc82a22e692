//! `smc tune` end to end: the outputs, `tuned.toml` runnable and certified as is, resume after a
//! kill (and from a journal with a torn last line) to the uninterrupted result, exit codes.

mod common;

use std::fs;
use std::path::Path;
use std::process::Command;

use common::{code, smc_s, stderr, Scratch, SMC};

/// The paper's Duffing example, shortened (1 s, h = `h`), with a small `[tune]` table.
fn duffing(h: &str, evaluations: u64) -> String {
    format!(
        r#"
name = "duffing-small"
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
h = {h}
[simulation]
t_final = 1.0
dt_out = 1e-2
initial_state = [1.0, -5.0]
[sweep]
initial_state_min = [0.8, -6.0]
initial_state_max = [1.2, -4.0]
parameter_mismatch = 0.2
[tune]
seed = 4
draws = 3
holdout_draws = 4
max_evaluations = {evaluations}
particles = 4
u_limit = 20.0
[tune.controller]
k1 = [1.0, 40.0]
k2 = [0.01, 20.0]
[tune.surface]
alpha = [0.55, 0.95]
[tune.cost]
itae = 1.0
failure_rate = 1.0
"#
    )
}

fn read(dir: &Path, f: &str) -> String {
    fs::read_to_string(dir.join(f)).unwrap_or_else(|e| panic!("{}: {e}", dir.join(f).display()))
}

fn tune(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "tune",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    smc_s(&args)
}

#[test]
fn tune_writes_a_runnable_certified_tuned_toml_and_resumes_a_torn_journal() {
    let dir = Scratch::new("tune");
    let file = dir.join("d.toml");
    fs::write(&file, duffing("1e-3", 16)).unwrap();
    let whole = dir.join("whole");
    let o = tune(&file, &whole, &["--threads", "2"]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    for f in [
        "tune.json",
        "history.csv",
        "tuned.toml",
        "report.md",
        "convergence.svg",
        "convergence.png",
    ] {
        assert!(whole.join(f).exists(), "{f} missing");
    }
    let history = read(&whole, "history.csv");
    assert_eq!(history.lines().count(), 17, "header + 16 candidates");
    let report = read(&whole, "report.md");
    assert!(report.contains("Wilson 95 % CI"), "{report}");
    assert!(report.contains("Held-out comparison"), "{report}");

    // tuned.toml holds the best feasible record's gains, and runs and certifies as is.
    let header = history.lines().next().unwrap();
    let cols: Vec<&str> = header.split(',').collect();
    let ci = cols.iter().position(|c| *c == "cost").unwrap();
    let best = history
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(ci).is_some_and(|c| !c.is_empty()))
        .min_by(|a, b| {
            let c = |l: &str| l.split(',').nth(ci).unwrap().parse::<f64>().unwrap();
            c(a).total_cmp(&c(b))
        })
        .unwrap();
    let k1: f64 = best.split(',').nth(1).unwrap().parse().unwrap();
    let tuned: toml::Table = read(&whole, "tuned.toml").parse().unwrap();
    assert_eq!(tuned["controller"]["k1"].as_float(), Some(k1));
    let tuned_file = whole.join("tuned.toml");
    let o = smc_s(&["check", tuned_file.to_str().unwrap()]);
    assert_eq!(code(&o), Some(0), "smc check tuned.toml: {}", stderr(&o));
    let o = smc_s(&[
        "run",
        tuned_file.to_str().unwrap(),
        "--out",
        dir.join("run").to_str().unwrap(),
        "--quiet",
        "--no-figures",
    ]);
    assert_eq!(code(&o), Some(0), "smc run tuned.toml: {}", stderr(&o));

    // Without --resume a tuning directory is refused.
    let o = tune(&file, &whole, &[]);
    assert_eq!(code(&o), Some(1));
    assert!(stderr(&o).contains("--resume"), "{}", stderr(&o));

    // An interrupted run: 5 records and half of the 6th in the journal, no outputs yet.
    let cut = dir.join("cut");
    fs::create_dir_all(&cut).unwrap();
    fs::copy(whole.join("tune.json"), cut.join("tune.json")).unwrap();
    let lines: Vec<&str> = history.lines().collect();
    let torn = &lines[6][..lines[6].len() / 2];
    fs::write(
        cut.join("history.csv"),
        format!("{}\n{torn}", lines[..6].join("\n")),
    )
    .unwrap();
    let o = tune(&file, &cut, &["--resume", "--threads", "1", "--no-figures"]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    for f in ["history.csv", "tuned.toml", "report.md"] {
        assert_eq!(read(&cut, f), read(&whole, f), "{f} after resume");
    }

    // A resumed run may extend the budget: the first 16 records are kept.
    let o = tune(
        &file,
        &cut,
        &["--resume", "--max-evaluations", "20", "--no-figures"],
    );
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let longer = read(&cut, "history.csv");
    assert_eq!(longer.lines().count(), 21);
    assert!(longer.starts_with(&history));

    // Another [tune] table in the same directory is refused.
    fs::write(&file, duffing("1e-3", 16).replace("seed = 4", "seed = 5")).unwrap();
    let o = tune(&file, &cut, &["--resume"]);
    assert_eq!(code(&o), Some(1));
    assert!(stderr(&o).contains("[tune] table"), "{}", stderr(&o));
}

#[test]
fn sigkilled_tune_resumes_to_the_uninterrupted_result() {
    let dir = Scratch::new("tune-kill");
    let file = dir.join("d.toml");
    // h = 1e-4: a candidate takes some milliseconds, so the kill lands mid-run.
    fs::write(&file, duffing("1e-4", 40)).unwrap();
    let (killed, whole) = (dir.join("killed"), dir.join("whole"));
    let args = |out: &Path| {
        vec![
            "tune".to_string(),
            file.to_str().unwrap().to_string(),
            "--out".into(),
            out.to_str().unwrap().to_string(),
            "--quiet".into(),
            "--no-figures".into(),
        ]
    };
    let mut child = Command::new(SMC).args(args(&killed)).spawn().unwrap();
    let journal = killed.join("history.csv");
    let t0 = std::time::Instant::now();
    loop {
        let rows = fs::read_to_string(&journal).map_or(0, |t| t.lines().count());
        if rows >= 6 || t0.elapsed().as_secs() > 120 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    let _ = child.wait();
    let kept = fs::read_to_string(&journal).map_or(0, |t| t.lines().count().saturating_sub(1));
    let finished_before = killed.join("report.md").exists();
    eprintln!(
        "killed after {kept} journaled candidates (finished before the kill: {finished_before})"
    );
    assert!(kept >= 5, "{kept}");
    let o = Command::new(SMC)
        .args(args(&killed))
        .arg("--resume")
        .output()
        .unwrap();
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let o = Command::new(SMC).args(args(&whole)).output().unwrap();
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    for f in ["history.csv", "tuned.toml", "report.md"] {
        assert_eq!(read(&killed, f), read(&whole, f), "{f}");
    }
}

#[test]
fn bad_tune_input_is_exit_code_2_at_the_dotted_key() {
    let dir = Scratch::new("tune-bad");
    let file = dir.join("d.toml");
    for (text, key) in [
        (
            duffing("1e-3", 4).replace("k2 = [0.01, 20.0]", "k9 = [0.01, 20.0]"),
            "tune.controller.k9",
        ),
        (
            duffing("1e-3", 4).replace("itae = 1.0", "itea = 1.0"),
            "tune.cost.itea",
        ),
        (
            duffing("1e-3", 4).replace("particles = 4", "particles = 1"),
            "tune.particles",
        ),
        (
            duffing("1e-3", 4)
                .split("[tune]")
                .next()
                .unwrap()
                .to_string(),
            "tune",
        ),
    ] {
        fs::write(&file, text).unwrap();
        let o = tune(&file, &dir.join("out"), &[]);
        assert_eq!(code(&o), Some(2), "{key}: {}", stderr(&o));
        assert!(
            stderr(&o).contains(&format!("key `{key}`")),
            "{key}: {}",
            stderr(&o)
        );
        assert!(!dir.join("out").exists(), "{key}: nothing is written");
    }
    fs::write(&file, duffing("1e-3", 4)).unwrap();
    let o = tune(&file, &dir.join("out"), &["--max-evaluations", "0"]);
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
}
