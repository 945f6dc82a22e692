//! `smc paper` end to end: runs the real binary with a short horizon and checks the output
//! directory (figures 1–17, per-run files, report table, finite numbers, atomic output).

use std::path::{Path, PathBuf};
use std::process::Command;

fn smc() -> Command {
    Command::new(env!("CARGO_BIN_EXE_smc"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("smc-paper-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const FIGURES: [&str; 17] = [
    "fig01_duffing_phase",
    "fig02_duffing_states_uncontrolled",
    "fig03_duffing_z1",
    "fig04_duffing_z2",
    "fig05_duffing_u",
    "fig06_duffing_s",
    "fig07_duffing_kappa_hat",
    "fig08_lorenz_phase",
    "fig09_lorenz_states_uncontrolled",
    "fig10_lorenz_z1",
    "fig11_lorenz_z2",
    "fig12_lorenz_z3",
    "fig13_lorenz_u1",
    "fig14_lorenz_u2",
    "fig15_lorenz_s1",
    "fig16_lorenz_s2",
    "fig17_lorenz_kappa_hat",
];

const RUNS: [&str; 10] = [
    "duffing-uncontrolled",
    "duffing-paper-asta",
    "duffing-tsmc-lmi",
    "duffing-smc-ndo",
    "lorenz-uncontrolled",
    "lorenz-paper-asta",
    "lorenz-tsmc-lmi",
    "lorenz-smc-ndo",
    "duffing-filippov",
    "lorenz-filippov",
];

/// The figures beyond the paper's (issue 16): the discretisation over Ts, its traces at
/// Ts = 1 ms, Dormand–Prince through the sliding mode next to RK4.
const BEYOND: [&str; 5] = [
    "discretisation_ts_sweep",
    "discretisation_duffing",
    "discretisation_lorenz",
    "filippov_duffing",
    "filippov_lorenz",
];

/// Every number in a table row after the method name, `—` excluded.
fn row_numbers(row: &str) -> Vec<f64> {
    row.split('|')
        .skip(2)
        .flat_map(|cell| cell.split('/'))
        .map(str::trim)
        .filter(|c| !c.is_empty() && *c != "—")
        .map(|c| {
            c.parse::<f64>()
                .unwrap_or_else(|_| panic!("not a number: {c:?} in {row}"))
        })
        .collect()
}

fn check_json_finite(v: &serde_json::Value, path: &str) {
    match v {
        serde_json::Value::Number(n) => {
            let x = n.as_f64().unwrap();
            assert!(x.is_finite(), "{path} = {x}");
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                check_json_finite(x, &format!("{path}[{i}]"));
            }
        }
        serde_json::Value::Object(o) => {
            for (k, x) in o {
                check_json_finite(x, &format!("{path}.{k}"));
            }
        }
        _ => {}
    }
}

#[test]
fn paper_writes_every_figure_run_and_the_comparison_table() {
    let out = tmp("full");
    let st = smc()
        .args(["paper", "--quiet", "--t-final", "0.4", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success(), "smc paper failed: {st}");
    for f in FIGURES.iter().chain(&BEYOND) {
        for ext in ["svg", "png"] {
            let p = out.join(format!("{f}.{ext}"));
            let len = std::fs::metadata(&p)
                .unwrap_or_else(|_| panic!("missing {}", p.display()))
                .len();
            assert!(len > 1000, "{} is only {len} bytes", p.display());
        }
        let png = std::fs::read(out.join(format!("{f}.png"))).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    for r in RUNS {
        let dir = out.join("runs").join(r);
        let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[0], "t");
        let mut rows = 0;
        for line in lines {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{r}: ragged row {line}");
            for c in cells {
                let x: f64 = c.parse().unwrap();
                assert!(x.is_finite(), "{r}: non-finite {c}");
            }
            rows += 1;
        }
        assert!(rows > 10, "{r}: only {rows} rows");
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        assert_eq!(m["status"], "completed", "{r}");
        check_json_finite(&m, r);
    }
    // The comparison laws' memory columns are their own states.
    let h = std::fs::read_to_string(out.join("runs/lorenz-tsmc-lmi/trajectory.csv")).unwrap();
    assert!(h.lines().next().unwrap().ends_with("tsmc_w1,tsmc_w2"));
    let h = std::fs::read_to_string(out.join("runs/duffing-smc-ndo/trajectory.csv")).unwrap();
    assert!(h.lines().next().unwrap().ends_with("ndo_p1"));
    let h = std::fs::read_to_string(out.join("runs/duffing-paper-asta/trajectory.csv")).unwrap();
    assert!(h.lines().next().unwrap().contains("kappa_hat"));

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for f in FIGURES {
        assert!(report.contains(&format!("({f}.png)")), "report lacks {f}");
    }
    for k in 1..=17 {
        assert!(
            report.contains(&format!("**Figure {k}.**")),
            "no caption {k}"
        );
    }
    let header_rows = report
        .lines()
        .filter(|l| l.starts_with("| method | reaching time (s)"))
        .count();
    assert_eq!(header_rows, 2, "one comparison table per example");
    for method in ["proposed", "TSMC-LMI", "SMC-NDO"] {
        let rows: Vec<&str> = report
            .lines()
            .filter(|l| l.starts_with(&format!("| {method}")))
            .collect();
        assert_eq!(rows.len(), 2, "{method}: one row per example");
        for row in rows {
            let nums = row_numbers(row);
            // 8 columns; reaching and convergence times may be — in a 0.4 s window, the
            // other five (max |u|, TV, energy, IAE, ‖z(T)‖) are always there.
            assert!(nums.len() >= 5, "{row}");
            assert!(nums.len() <= 10, "{row}");
            assert!(nums.iter().all(|x| x.is_finite() && *x >= 0.0), "{row}");
        }
    }
    assert!(
        report.contains("d̄ = 30") && report.contains("d̄ = 50"),
        "gains listed"
    );
    assert!(report.contains("k1 = 15") && report.contains("k1 = 2.1"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // the eight runs of the figures, then the two Dormand–Prince runs
    let rows = summary.as_array().unwrap();
    assert_eq!(rows.len(), 10);
    check_json_finite(&summary, "summary");
    for (row, ex) in rows[8..].iter().zip(["duffing", "lorenz"]) {
        assert_eq!(row["example"], ex);
        assert_eq!(row["metrics"]["integrator"], "dopri5");
        assert!(row["metrics"]["rhs_evaluations"].as_u64().unwrap() > 0);
        assert!(
            row["metrics"]["sliding"].is_object(),
            "events in the summary"
        );
    }
    // the discretisation table next to its figure: 2 loops × 4 periods × 2 laws
    let csv = std::fs::read_to_string(out.join("discretisation_ts_sweep.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 17, "{csv}");
    assert!(lines[0].starts_with("loop,ts,discretisation,"));
    for (k, l) in lines[1..].iter().enumerate() {
        let c: Vec<&str> = l.split(',').collect();
        assert_eq!(c[0], if k < 8 { "duffing" } else { "lorenz" });
        assert_eq!(c[2], if k % 2 == 0 { "explicit" } else { "implicit" });
        let kappa: f64 = c[8].parse().unwrap();
        assert!(kappa.is_finite() && kappa >= 1.0, "{l}");
    }
    let md = std::fs::read_to_string(out.join("discretisation_ts_sweep.md")).unwrap();
    assert_eq!(md.lines().count(), 18);
    assert!(report.contains(&md), "the table is in the report");
    for f in BEYOND {
        assert!(report.contains(&format!("({f}.png)")), "report lacks {f}");
    }
    // the integration table: an RK4 and a Dormand–Prince row per example, with counts
    let integ: Vec<&str> = report
        .lines()
        .filter(|l| l.contains("| RK4 h = 1e-4 |") || l.contains("| Dormand–Prince + Filippov"))
        .collect();
    assert_eq!(integ.len(), 4, "{integ:?}");
    assert!(integ
        .iter()
        .all(|l| l.split('|').nth(3).unwrap().trim().parse::<u64>().unwrap() > 0));
    // No staging directory left beside the output.
    let parent = out.parent().unwrap();
    let name = out.file_name().unwrap().to_string_lossy().into_owned();
    let leftovers: Vec<_> = std::fs::read_dir(parent)
        .unwrap()
        .filter_map(Result::ok)
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with(&format!(".{name}.partial"))
        })
        .collect();
    assert!(leftovers.is_empty(), "staging directory left behind");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn paper_with_a_missing_scenario_dir_fails_without_output() {
    let out = tmp("missing");
    let empty = tmp("empty-scenarios");
    std::fs::create_dir_all(&empty).unwrap();
    let o = smc()
        .args(["paper", "--quiet", "--t-final", "0.1", "--out"])
        .arg(&out)
        .arg("--scenarios")
        .arg(&empty)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "a missing scenario file is bad input"
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("duffing.toml"), "{err}");
    assert!(!Path::new(&out).exists(), "output left behind");
    let _ = std::fs::remove_dir_all(&empty);
}

#[test]
fn paper_reads_scenarios_from_a_directory() {
    // The paper scenarios from a directory, with a changed gain; the comparison files fall back
    // to the built-in copies.
    let dir = tmp("scen");
    std::fs::create_dir_all(&dir).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    let duffing = std::fs::read_to_string(root.join("duffing.toml"))
        .unwrap()
        .replace("k1 = 15.0", "k1 = 12.5");
    std::fs::write(dir.join("duffing.toml"), duffing).unwrap();
    std::fs::copy(root.join("lorenz.toml"), dir.join("lorenz.toml")).unwrap();
    let out = tmp("scen-out");
    let st = smc()
        .args(["paper", "--quiet", "--t-final", "0.2", "--out"])
        .arg(&out)
        .arg("--scenarios")
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("k1 = 12.5"),
        "the directory's duffing.toml was not used"
    );
    assert!(report.contains("duffing-tsmc-lmi.toml (built in)"));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&dir);
}
