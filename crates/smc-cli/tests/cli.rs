//! Integration tests of the real `smc` binary: every shipped scenario in `examples/scenarios`
//! (globbed, so new files are covered), the broken scenarios of `tests/bad/`, `smc check` exit
//! codes, atomic output and the progress bar.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::{code, shipped, smc_s, stderr, stdout, tomls, Scratch};
use serde_json::Value;
use smc_scenario::{self as scenario, Scenario};

/// The CSV as header + rows of numbers.
struct Csv {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Csv {
    fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let mut lines = text.lines();
        let header: Vec<String> = lines
            .next()
            .ok_or("empty CSV")?
            .split(',')
            .map(str::to_owned)
            .collect();
        let mut rows = Vec::new();
        for (i, l) in lines.enumerate() {
            let row: Vec<f64> = l
                .split(',')
                .map(|x| {
                    x.parse::<f64>()
                        .map_err(|e| format!("row {}: {x:?}: {e}", i + 1))
                })
                .collect::<Result<_, _>>()?;
            if row.len() != header.len() {
                return Err(format!(
                    "row {} has {} fields, header has {}",
                    i + 1,
                    row.len(),
                    header.len()
                ));
            }
            rows.push(row);
        }
        Ok(Self { header, rows })
    }
    fn col(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.header.iter().position(|h| h == name)?;
        Some(self.rows.iter().map(|r| r[j]).collect())
    }
    fn cols(&self, prefix: &str, k: usize) -> Vec<Vec<f64>> {
        (1..=k)
            .map(|i| {
                self.col(&format!("{prefix}{i}"))
                    .unwrap_or_else(|| panic!("no column {prefix}{i}"))
            })
            .collect()
    }
}

fn names(prefix: &str, k: usize) -> Vec<String> {
    (1..=k).map(|i| format!("{prefix}{i}")).collect()
}

/// The controller-state columns a law is documented to write (None: a law this test does not
/// know yet; its columns are only checked to be finite).
fn expected_memory(law: &str, m: usize) -> Option<Vec<String>> {
    Some(match law {
        "paper-asta" => {
            let mut v = names("sigma", m);
            v.push("kappa_hat".into());
            v
        }
        "smc-sign" | "smc-sat" | "smc-tanh" => Vec::new(),
        "sta" => names("v", m),
        "msta" => names("sigma", m),
        "shtessel-asta" => {
            let mut v = names("v", m);
            v.extend(names("alpha", m));
            v
        }
        _ => return None,
    })
}

fn norm_rows(cols: &[Vec<f64>]) -> Vec<f64> {
    (0..cols[0].len())
        .map(|k| cols.iter().map(|c| c[k] * c[k]).sum::<f64>().sqrt())
        .collect()
}

fn trapz(t: &[f64], g: &[f64]) -> f64 {
    (1..t.len())
        .map(|k| (t[k] - t[k - 1]) * 0.5 * (g[k] + g[k - 1]))
        .sum()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
}

/// Checks "first grid time after which `v < eps` for good" against the series.
fn check_settle(what: &str, t: &[f64], v: &[f64], eps: f64, got: &Value) -> Result<(), String> {
    let k_first = (0..v.len()).rev().take_while(|&k| v[k] < eps).last();
    match (k_first, got.as_f64()) {
        (None, None) if got.is_null() => Ok(()),
        (Some(k), Some(x)) if (t[k] - x).abs() <= 1e-9 * t[k].abs().max(1.0) => Ok(()),
        (k, _) => Err(format!(
            "{what}: metrics.json says {got}, the CSV says {:?}",
            k.map(|k| t[k])
        )),
    }
}

/// Checks a `{eps, time, dwell, samples}` object of metrics.json against the series: `time`
/// as in [`check_settle`], `samples` = length of the below-ε tail, `dwell` = t_last − time.
fn check_settle_obj(what: &str, t: &[f64], v: &[f64], eps: f64, got: &Value) -> Result<(), String> {
    let o = got
        .as_object()
        .ok_or(format!("`{what}` = {got} is not an object"))?;
    let field = |k: &str| o.get(k).ok_or(format!("`{what}` lacks `{k}`"));
    if field("eps")?.as_f64() != Some(eps) {
        return Err(format!("`{what}`.eps = {}, expected {eps}", field("eps")?));
    }
    check_settle(&format!("{what}.time"), t, v, eps, field("time")?)?;
    let tail = v.iter().rev().take_while(|&&x| x < eps).count();
    let samples = field("samples")?
        .as_u64()
        .ok_or(format!("`{what}`.samples not an integer"))?;
    if samples != tail as u64 {
        return Err(format!(
            "`{what}`.samples = {samples}, the CSV has {tail} samples below {eps}"
        ));
    }
    let dwell = field("dwell")?
        .as_f64()
        .ok_or(format!("`{what}`.dwell not a number"))?;
    let want = if tail == 0 {
        0.0
    } else {
        t[t.len() - 1] - t[t.len() - tail]
    };
    if (dwell - want).abs() > 1e-9 * want.abs().max(1.0) {
        return Err(format!("`{what}`.dwell = {dwell}, the CSV gives {want}"));
    }
    Ok(())
}

/// Everything that must hold for a completed run of `sc` in `out` (horizon `t_final`).
fn check_run_output(sc: &Scenario, out: &Path, t_final: f64, converge: bool) -> Result<(), String> {
    let (n, m) = (sc.n, sc.m);
    let law = sc.controller.law();
    for f in [
        "trajectory.csv",
        "metrics.json",
        "scenario.toml",
        ".smc-output",
    ] {
        if !out.join(f).is_file() {
            return Err(format!("{} missing", out.join(f).display()));
        }
    }
    let copy = std::fs::read_to_string(out.join("scenario.toml")).map_err(|e| e.to_string())?;
    if copy != sc.source.text {
        return Err("scenario.toml is not a copy of the input".into());
    }

    // trajectory.csv: columns, grid, finiteness.
    let csv = Csv::read(&out.join("trajectory.csv"))?;
    let mut want = vec!["t".to_string()];
    want.extend(names("z", n));
    want.extend(names("u", m));
    want.extend(names("s", m));
    if csv.header.len() < want.len() || csv.header[..want.len()] != want[..] {
        return Err(format!(
            "CSV header {:?} does not start with {want:?}",
            csv.header
        ));
    }
    let mut memory = &csv.header[want.len()..];
    // A plant given outside regular form ends with the file's coordinates x1…xn = T⁻¹ z.
    if let Some(tr) = sc.plant.transform() {
        let xs = names("x", n);
        if memory.len() < n || memory[memory.len() - n..] != xs[..] {
            return Err(format!(
                "CSV header {:?} does not end with {xs:?}",
                csv.header
            ));
        }
        memory = &memory[..memory.len() - n];
        // z = T x with the forward T (the writer used T⁻¹), row by row.
        let (z, x) = (csv.cols("z", n), csv.cols("x", n));
        for k in 0..csv.rows.len() {
            let xk: Vec<f64> = x.iter().map(|c| c[k]).collect();
            let mut tz = vec![0.0; n];
            tr.x_to_z(&xk, &mut tz);
            let scale = 1.0 + xk.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            for i in 0..n {
                if (tz[i] - z[i][k]).abs() > 1e-13 * scale {
                    return Err(format!(
                        "row {k}: T x = {tz:?} but z{} = {}",
                        i + 1,
                        z[i][k]
                    ));
                }
            }
        }
    }
    if let Some(mem) = expected_memory(law, m) {
        if memory != &mem[..] {
            return Err(format!(
                "{law}: controller-state columns {memory:?}, expected {mem:?}"
            ));
        }
    }
    let dt = sc.simulation.dt_out.min(t_final);
    let want_rows = (t_final / dt).round() as usize + 1;
    if csv.rows.len() != want_rows {
        return Err(format!("{} rows, expected {want_rows}", csv.rows.len()));
    }
    for (i, r) in csv.rows.iter().enumerate() {
        if let Some(x) = r.iter().find(|x| !x.is_finite()) {
            return Err(format!("row {i}: non-finite value {x}"));
        }
    }
    let t = csv.col("t").ok_or("no t")?;
    if t[0] != 0.0 || (t[t.len() - 1] - t_final).abs() > 1e-9 * t_final {
        return Err(format!(
            "grid runs from {} to {}, expected 0 to {t_final}",
            t[0],
            t[t.len() - 1]
        ));
    }
    if t.windows(2).any(|w| w[1] <= w[0]) {
        return Err("time column not strictly increasing".into());
    }

    // metrics.json: keys, types, and agreement with the CSV.
    let text = std::fs::read_to_string(out.join("metrics.json")).map_err(|e| e.to_string())?;
    let j: BTreeMap<String, Value> = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let get = |k: &str| j.get(k).ok_or(format!("metrics.json lacks `{k}`"));
    for k in [
        "reaching_time",
        "convergence_time_1e-2",
        "convergence_time_1e-3",
        "final_kappa_hat",
    ] {
        let v = get(k)?;
        if !(v.is_null() || v.as_f64().is_some_and(f64::is_finite)) {
            return Err(format!("`{k}` = {v} is neither null nor a finite number"));
        }
    }
    let num = |k: &str| -> Result<f64, String> {
        get(k)?
            .as_f64()
            .filter(|x| x.is_finite())
            .ok_or(format!("`{k}` is not a finite number"))
    };
    let vec_m = |k: &str| -> Result<Vec<f64>, String> {
        let a = get(k)?.as_array().ok_or(format!("`{k}` is not an array"))?;
        let v: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
        if v.len() != m || v.iter().any(|x| !x.is_finite()) {
            return Err(format!("`{k}` = {a:?}: expected {m} finite numbers"));
        }
        Ok(v)
    };
    if get("status")? != "completed" {
        return Err(format!("status {}", get("status")?));
    }
    let rhs = get("rhs_evaluations")?
        .as_u64()
        .ok_or("rhs_evaluations not an integer")?;
    if rhs == 0 {
        return Err("rhs_evaluations = 0".into());
    }
    if num("wall_seconds")? < 0.0 {
        return Err("negative wall_seconds".into());
    }
    let z = csv.cols("z", n);
    let u = csv.cols("u", m);
    let s = csv.cols("s", m);
    let zn = norm_rows(&z);
    let sn = norm_rows(&s);
    let tz: Vec<f64> = t.iter().zip(&zn).map(|(t, x)| t * x).collect();
    let z2: Vec<f64> = zn.iter().map(|x| x * x).collect();
    let un = norm_rows(&u);
    let u2: Vec<f64> = un.iter().map(|x| x * x).collect();
    for (k, want) in [
        ("iae", trapz(&t, &zn)),
        ("ise", trapz(&t, &z2)),
        ("itae", trapz(&t, &tz)),
        ("control_energy", trapz(&t, &u2)),
    ] {
        let got = num(k)?;
        if !close(got, want, 1e-9) {
            return Err(format!(
                "`{k}` = {got}, the trapezoid rule on the CSV gives {want}"
            ));
        }
    }
    let max_u = vec_m("max_abs_u")?;
    let tv_u = vec_m("total_variation_u")?;
    for i in 0..m {
        let mx = u[i].iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let tv: f64 = u[i].windows(2).map(|w| (w[1] - w[0]).abs()).sum();
        if !close(max_u[i], mx, 1e-12) || !close(tv_u[i], tv, 1e-9) {
            return Err(format!(
                "u{}: max |u| {} vs CSV {mx}, total variation {} vs CSV {tv}",
                i + 1,
                max_u[i],
                tv_u[i]
            ));
        }
    }
    if let Some(a) = &sc.actuator {
        if max_u.iter().any(|&x| x > a.u_max * (1.0 + 1e-12)) {
            return Err(format!("max |u| {max_u:?} exceeds u_max = {}", a.u_max));
        }
    }
    match (csv.col("kappa_hat"), get("final_kappa_hat")?.as_f64()) {
        // serde_json's default float parser may be 1 ulp off the shortest representation.
        (Some(k), Some(x)) if close(k[k.len() - 1], x, 4.0 * f64::EPSILON) => {}
        (None, None) => {}
        (k, x) => {
            return Err(format!(
                "final_kappa_hat {x:?} vs last CSV kappa_hat {:?}",
                k.map(|k| k[k.len() - 1])
            ))
        }
    }
    let eps_s = num("reach_eps")?;
    check_settle("reaching_time", &t, &sn, eps_s, get("reaching_time")?)?;
    check_settle(
        "convergence_time_1e-2",
        &t,
        &zn,
        1e-2,
        get("convergence_time_1e-2")?,
    )?;
    check_settle(
        "convergence_time_1e-3",
        &t,
        &zn,
        1e-3,
        get("convergence_time_1e-3")?,
    )?;
    check_settle_obj("reaching", &t, &sn, eps_s, get("reaching")?)?;
    for (key, series) in [("reaching_times", &sn), ("convergence", &zn)] {
        let a = get(key)?
            .as_array()
            .ok_or(format!("`{key}` is not an array"))?;
        if a.len() != 2 {
            return Err(format!(
                "`{key}` has {} entries, expected 2 (ε = 1e-2, 1e-3)",
                a.len()
            ));
        }
        for (x, eps) in a.iter().zip([1e-2, 1e-3]) {
            check_settle_obj(&format!("{key}[ε = {eps}]"), &t, series, eps, x)?;
        }
    }
    if get("controller_evaluations")?.as_u64().is_none()
        || get("rejected_steps")?.as_u64().is_none()
    {
        return Err("controller_evaluations / rejected_steps not integers".into());
    }

    if converge {
        let last = zn[zn.len() - 1];
        if get("convergence_time_1e-2")?.is_null() || last >= 1e-2 {
            return Err(format!("did not converge: ‖z(T)‖ = {last:e}"));
        }
        if get("reaching_time")?.is_null() {
            return Err("never reached the sliding surface".into());
        }
    }
    Ok(())
}

/// Runs every shipped scenario to its full horizon (two at a time) and checks the outputs.
#[test]
fn every_shipped_scenario_runs_converges_and_writes_consistent_files() {
    let files = shipped();
    assert!(
        files.len() >= 2
            && files.iter().any(|f| f.ends_with("duffing.toml"))
            && files.iter().any(|f| f.ends_with("lorenz.toml")),
        "{files:?}"
    );
    let tmp = Scratch::new("shipped");
    let mut failures = Vec::new();
    for chunk in files.chunks(2) {
        let children: Vec<(PathBuf, PathBuf, std::process::Child)> = chunk
            .iter()
            .map(|f| {
                let out = tmp.join(&f.file_stem().unwrap().to_string_lossy());
                let child = std::process::Command::new(common::SMC)
                    .arg("run")
                    .arg(f)
                    .arg("--out")
                    .arg(&out)
                    .args(["--quiet", "--no-figures"])
                    .stdout(std::process::Stdio::piped())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .expect("spawn smc");
                (f.clone(), out, child)
            })
            .collect();
        for (f, out, child) in children {
            let o = child.wait_with_output().expect("wait");
            let name = f.file_name().unwrap().to_string_lossy().into_owned();
            if code(&o) != Some(0) {
                failures.push(format!("{name}: exit {:?}: {}", code(&o), stderr(&o)));
                continue;
            }
            let sc = scenario::load(&f).expect("shipped scenario parses");
            if let Err(e) = check_run_output(&sc, &out, sc.simulation.t_final, true) {
                failures.push(format!("{name}: {e}"));
            }
        }
    }
    // No staging directory left beside the outputs once every run has finished.
    let left: Vec<String> = tmp
        .entries()
        .into_iter()
        .filter(|e| e.contains(".partial-"))
        .collect();
    assert!(left.is_empty(), "staging directories left: {left:?}");
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// `smc check` accepts every shipped scenario and finds all conditions satisfied.
#[test]
fn every_shipped_scenario_passes_check() {
    let mut failures = Vec::new();
    for f in shipped() {
        let o = smc_s(&["check", f.to_str().unwrap()]);
        let out = stdout(&o);
        if code(&o) != Some(0) || !out.contains("all conditions hold") {
            failures.push(format!(
                "{}: exit {:?}\n{out}{}",
                f.display(),
                code(&o),
                stderr(&o)
            ));
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

/// The paper scenarios print the numbers of Theorem 1 that can be derived by hand.
#[test]
fn check_prints_theorem1_numbers_of_the_paper_examples() {
    let d = common::scenario_dir();
    // Duffing: A11 = 0, A12 = 1, Υ = 0.52 ⇒ χ = 1.04; η = Λ = 5.2; θ = Γ = 8.
    let o = smc_s(&["check", d.join("duffing.toml").to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(code(&o), Some(0), "{out}");
    for want in ["χ = 1.040000", "η = 5.200000", "θ = 8.000000"] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    // Lorenz: A11 = −a = −8, A12 = [a 0] = [8 0], Υ = [1.05; −0.25] ⇒ E = −8 − 8.4 = −16.4,
    // χ = 32.8; A12 Λ = 8·0.1 = 0.8; A12 Γ = 8·0.02 = 0.16.
    let o = smc_s(&["check", d.join("lorenz.toml").to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(code(&o), Some(0), "{out}");
    for want in ["χ = 32.800000", "η = 0.800000", "θ = 0.160000"] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
}

/// One run with figures: every standard figure exists as SVG and PNG.
#[test]
fn figures_are_written_as_svg_and_png() {
    let tmp = Scratch::new("figures");
    let out = tmp.join("duffing");
    let f = common::scenario_dir().join("duffing.toml");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--t-final",
        "2",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    for stem in ["states", "inputs", "sliding", "kappa_hat", "phase"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg")))
            .unwrap_or_else(|e| panic!("{stem}.svg: {e}"));
        assert!(svg.contains("<svg"), "{stem}.svg is not SVG");
        let png = std::fs::read(out.join(format!("{stem}.png")))
            .unwrap_or_else(|e| panic!("{stem}.png: {e}"));
        assert!(
            png.len() > 1000 && png.starts_with(b"\x89PNG\r\n\x1a\n"),
            "{stem}.png is not a PNG"
        );
    }
    let sc = scenario::load(&f).unwrap();
    check_run_output(&sc, &out, 2.0, false).unwrap();
}

/// `--t-final` shortens the horizon and the CSV follows it.
#[test]
fn t_final_override_shortens_the_grid() {
    let tmp = Scratch::new("tfinal");
    let out = tmp.join("lorenz");
    let f = common::scenario_dir().join("lorenz.toml");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--t-final",
        "0.25",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let sc = scenario::load(&f).unwrap();
    check_run_output(&sc, &out, 0.25, false).unwrap();
    // Bad override values are bad input.
    for bad in ["0", "-1", "nan", "inf"] {
        let out2 = tmp.join(&format!("bad{bad}"));
        let o = smc_s(&[
            "run",
            f.to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
            "--quiet",
            &format!("--t-final={bad}"),
        ]);
        assert_eq!(code(&o), Some(2), "--t-final {bad}: {}", stderr(&o));
        assert!(!out2.exists());
    }
}

/// The expectations written in a bad scenario's header comments:
/// `# expect-key: controller.k2`, `# expect-pos: 14:6`, `# expect-msg: must be > 0`.
#[derive(Debug, Default)]
struct Expect {
    key: Option<String>,
    pos: Option<String>,
    msg: Vec<String>,
}

fn expectations(text: &str) -> Expect {
    let mut e = Expect::default();
    for l in text.lines() {
        let Some(c) = l.strip_prefix('#') else {
            continue;
        };
        let c = c.trim();
        if let Some(v) = c.strip_prefix("expect-key:") {
            e.key = Some(v.trim().to_string());
        } else if let Some(v) = c.strip_prefix("expect-pos:") {
            e.pos = Some(v.trim().to_string());
        } else if let Some(v) = c.strip_prefix("expect-msg:") {
            e.msg.push(v.trim().to_string());
        }
    }
    e
}

fn bad_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad")
}

/// Every file in tests/bad: exit code 2 from `run` and `check`, a message naming the file, the
/// key and (where the file says so) the line and column, and no output directory.
#[test]
fn bad_scenarios_exit_2_with_file_key_and_position() {
    let files = tomls(&bad_dir());
    assert!(files.len() >= 20, "only {} bad scenarios", files.len());
    let tmp = Scratch::new("bad");
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(f).unwrap();
        let e = expectations(&text);
        if e.key.is_none() && e.pos.is_none() && e.msg.is_empty() {
            failures.push(format!(
                "{name}: no expect-key/expect-pos/expect-msg header"
            ));
            continue;
        }
        let out = tmp.join(&format!("out-{name}"));
        let fs = f.to_str().unwrap();
        for args in [
            vec!["run", fs, "--out", out.to_str().unwrap(), "--no-figures"],
            vec!["check", fs],
        ] {
            let o = smc_s(&args);
            let err = stderr(&o);
            let mut bad = Vec::new();
            if code(&o) != Some(2) {
                bad.push(format!("exit code {:?}, expected 2", code(&o)));
            }
            let prefix = match &e.pos {
                Some(p) => format!("{fs}:{p}:"),
                None => format!("{fs}:"),
            };
            if !err.contains(&prefix) {
                bad.push(format!("message does not contain {prefix:?}"));
            }
            if let Some(k) = &e.key {
                if !err.contains(&format!("key `{k}`")) {
                    bad.push(format!("message does not name key `{k}`"));
                }
            }
            for m in &e.msg {
                if !err.contains(m.as_str()) {
                    bad.push(format!("message does not contain {m:?}"));
                }
            }
            if err.contains("panicked") {
                bad.push("panic".into());
            }
            if !bad.is_empty() {
                failures.push(format!(
                    "{name} ({}): {}\n    stderr: {err}",
                    args[0],
                    bad.join("; ")
                ));
            }
        }
        if out.exists() {
            failures.push(format!("{name}: output directory {} exists", out.display()));
        }
    }
    let left: Vec<String> = tmp
        .entries()
        .into_iter()
        .filter(|e| e.contains("partial"))
        .collect();
    assert!(left.is_empty(), "staging directories left: {left:?}");
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn missing_file_and_bad_command_line_exit_2() {
    let tmp = Scratch::new("missing");
    let f = tmp.join("does-not-exist.toml");
    let o = smc_s(&["check", f.to_str().unwrap()]);
    assert_eq!(code(&o), Some(2));
    assert!(stderr(&o).contains("does-not-exist.toml"), "{}", stderr(&o));
    let o = smc_s(&["run", f.to_str().unwrap()]); // no --out
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    let o = smc_s(&["frobnicate"]);
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
}

fn duffing_text() -> String {
    std::fs::read_to_string(common::scenario_dir().join("duffing.toml")).unwrap()
}

/// `smc check` exits 1 (not 2: the file is well-formed) when a Theorem-1 condition fails, and
/// names the failing condition.
#[test]
fn check_exits_1_when_a_theorem1_condition_fails() {
    let tmp = Scratch::new("thm1");
    let d = duffing_text();
    // Υ = −0.52 ⇒ E = A11 − A12Υ = 0.52 > 0, χ = −1.04: condition (12) fails.
    // Γ = −8 ⇒ θ = −8: condition (13) fails.
    for (what, from, to, cond, value) in [
        (
            "chi",
            "upsilon = [[0.52]]",
            "upsilon = [[-0.52]]",
            "(12)",
            "χ = -1.040000",
        ),
        (
            "theta",
            "gamma = [[8.0]]",
            "gamma = [[-8.0]]",
            "(13) λ_min(A12 Γ)",
            "θ = -8.000000",
        ),
    ] {
        assert!(d.contains(from));
        let f = tmp.join(&format!("{what}.toml"));
        std::fs::write(&f, d.replace(from, to)).unwrap();
        let o = smc_s(&["check", f.to_str().unwrap()]);
        let out = stdout(&o);
        assert_eq!(code(&o), Some(1), "{what}: {out}{}", stderr(&o));
        let line = out
            .lines()
            .find(|l| l.contains(cond))
            .unwrap_or_else(|| panic!("{what}: no line {cond} in\n{out}"));
        assert!(
            line.contains("FAIL") && line.contains(value),
            "{what}: {line}"
        );
        assert!(out.contains("condition(s) FAIL"), "{out}");
    }
}

/// A run that fails at run time (divergence) exits 1 and leaves no output directory, and a
/// failed re-run does not destroy the previous complete output.
#[test]
fn failed_run_exits_1_and_leaves_nothing_that_looks_finished() {
    let tmp = Scratch::new("diverge");
    let f = tmp.join("diverge.toml");
    // Υ = −1: on s = 0, ż1 = +z1 (unstable sliding dynamics), so ‖z‖ grows like eᵗ past the bound.
    std::fs::write(
        &f,
        "[plant]\nsystem = \"linear\"\na = [[0.0, 1.0], [0.0, 0.0]]\nb = [[0.0], [1.0]]\n\
         [surface]\nkind = \"linear\"\nupsilon = [[-1.0]]\n\
         [controller]\nlaw = \"smc-sat\"\nk = 5.0\nphi = 0.01\n\
         [simulation]\nt_final = 20.0\ninitial_state = [1.0, 0.0]\ndivergence_bound = 100.0\n",
    )
    .unwrap();
    let out = tmp.join("out");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("diverge.toml"), "{}", stderr(&o));
    assert!(!out.exists(), "output directory left after a failed run");
    assert_eq!(tmp.entries(), vec!["diverge.toml".to_string()], "leftovers");

    // A complete previous output survives a failed run into the same directory.
    let good = common::scenario_dir().join("duffing.toml");
    let o = smc_s(&[
        "run",
        good.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--t-final",
        "0.5",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let before = std::fs::read(out.join("trajectory.csv")).unwrap();
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code(&o), Some(1));
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
    let o = smc_s(&[
        "run",
        bad_dir().join("gain-negative.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(code(&o), Some(2));
    assert_eq!(std::fs::read(out.join("trajectory.csv")).unwrap(), before);
    let left: Vec<String> = tmp
        .entries()
        .into_iter()
        .filter(|e| e.contains("partial"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// `smc` refuses to replace a directory it did not write.
#[test]
fn foreign_output_directory_is_not_replaced() {
    let tmp = Scratch::new("foreign");
    let out = tmp.join("mine");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("thesis.tex"), "precious").unwrap();
    let f = common::scenario_dir().join("duffing.toml");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--t-final",
        "0.1",
    ]);
    assert_ne!(code(&o), Some(0));
    assert_eq!(
        std::fs::read_to_string(out.join("thesis.tex")).unwrap(),
        "precious"
    );
}

/// Runs `cmd` under a pseudo-terminal with `script(1)` (indicatif draws only on a terminal) and
/// returns everything written to it; None when `script` is not available.
fn under_pty(cmd: &str) -> Option<String> {
    let o = std::process::Command::new("script")
        .args(["-qec", cmd, "/dev/null"])
        .stdin(std::process::Stdio::null())
        .output()
        .ok()?;
    o.status
        .success()
        .then(|| String::from_utf8_lossy(&o.stdout).into_owned())
}

/// The progress bar appears on a terminal for a run longer than about a second, not for a
/// short run, and never with `--quiet`.
#[test]
fn progress_bar_on_long_runs_only_and_not_with_quiet() {
    if std::process::Command::new("script")
        .arg("--version")
        .output()
        .is_err()
    {
        eprintln!("SKIPPED: script(1) is not installed, cannot provide a terminal");
        return;
    }
    let tmp = Scratch::new("progress");
    // The Duffing scenario with a 10× finer step and a coarse output grid: 40 s of model time
    // is 4 000 000 RK4 steps, several seconds even in an optimised build, little output.
    let f = tmp.join("long.toml");
    let text = std::fs::read_to_string(common::scenario_dir().join("duffing.toml"))
        .unwrap()
        .replace("h = 1e-4", "h = 1e-5")
        .replace("dt_out = 1e-3", "dt_out = 0.05");
    assert!(text.contains("h = 1e-5") && text.contains("dt_out = 0.05"));
    std::fs::write(&f, text).unwrap();
    let run = |t: &str, quiet: bool| {
        let out = tmp.join(&format!("o-{t}-{quiet}"));
        let cmd = format!(
            "'{}' run '{}' --out '{}' --no-figures --t-final {t}{}",
            common::SMC,
            f.display(),
            out.display(),
            if quiet { " --quiet" } else { "" }
        );
        let tty = under_pty(&cmd).expect("script(1) run failed");
        assert!(
            out.join("trajectory.csv").is_file(),
            "{cmd}: no output\n{tty}"
        );
        tty
    };
    // The bar's template is "{prefix} [{bar}] {msg} ({elapsed})" with msg "t = … s".
    let bar = |s: &str| s.contains("duffing paper-asta [");
    let long = run("40", false);
    assert!(bar(&long), "no progress bar on a long run:\n{long}");
    let long_quiet = run("40", true);
    assert!(
        !long_quiet.contains("paper-asta"),
        "--quiet printed:\n{long_quiet}"
    );
    let short = run("0.05", false);
    assert!(!bar(&short), "bar on a 0.05 s run:\n{short}");
    assert!(
        short.contains("duffing: paper-asta"),
        "no summary line:\n{short}"
    );
}

/// Hidden `.NAME.*` entries (staging directories, backups, locks) in `dir`.
fn hidden_of(dir: &Path, name: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(&format!(".{name}.")))
        .collect()
}

/// Issue 17.2: three `smc run` racing into one `--out` used one backup name `.NAME.old`; after
/// a collision the backup stayed and every later run into that path failed. Now each run
/// succeeds or says the directory is in use, the result is a complete run and nothing hidden
/// is left.
#[test]
fn racing_runs_into_one_out_succeed_or_say_in_use_and_leave_no_backup() {
    let tmp = Scratch::new("race");
    let out = tmp.join("out");
    let f = common::scenario_dir().join("duffing.toml");
    let args = [
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--t-final",
        "0.05",
    ];
    let mut ok = 0;
    for round in 0..8 {
        let children: Vec<_> = (0..3)
            .map(|_| {
                std::process::Command::new(common::SMC)
                    .args(args)
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for c in children {
            let o = c.wait_with_output().unwrap();
            match code(&o) {
                Some(0) => ok += 1,
                _ => assert!(
                    stderr(&o).contains("in use"),
                    "round {round}: {}",
                    stderr(&o)
                ),
            }
        }
        for file in ["trajectory.csv", "metrics.json", ".smc-output"] {
            assert!(out.join(file).exists(), "round {round}: no {file}");
        }
        assert!(
            hidden_of(&tmp.join(""), "out").is_empty(),
            "round {round}: {:?}",
            hidden_of(&tmp.join(""), "out")
        );
    }
    assert!(ok >= 8, "{ok}");
    // After the races a plain run still works.
    let o = smc_s(&args);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
}

/// Issue 17.5: `--out` that is a symbolic link was replaced by a directory. Rule: `smc run`
/// writes through the link; the link stays.
#[cfg(unix)]
#[test]
fn out_that_is_a_symlink_is_written_through_and_kept() {
    let tmp = Scratch::new("symlink");
    let real = tmp.join("real");
    std::fs::create_dir_all(&real).unwrap();
    let link = tmp.join("link");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let f = common::scenario_dir().join("duffing.toml");
    for _ in 0..2 {
        let o = smc_s(&[
            "run",
            f.to_str().unwrap(),
            "--out",
            link.to_str().unwrap(),
            "--quiet",
            "--no-figures",
            "--t-final",
            "0.05",
        ]);
        assert_eq!(code(&o), Some(0), "{}", stderr(&o));
        let md = std::fs::symlink_metadata(&link).unwrap();
        assert!(md.file_type().is_symlink(), "the link was replaced");
        assert!(real.join("trajectory.csv").exists());
    }
    assert!(hidden_of(&tmp.join(""), "real").is_empty());
}

/// Issue 17.10: SIGINT/SIGTERM during `smc run` left `.out.partial-*` behind. The handlers
/// remove the staging directory and the lock before exiting 128 + signal.
#[cfg(target_os = "linux")]
#[test]
fn interrupted_run_leaves_no_staging_directory() {
    let tmp = Scratch::new("sigint");
    let f = common::scenario_dir().join("duffing.toml");
    for (sig, code_want) in [("INT", 130), ("TERM", 143)] {
        let out = tmp.join("out");
        let mut c = std::process::Command::new(common::SMC)
            .args([
                "run",
                f.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
                "--quiet",
                "--no-figures",
                "--t-final",
                "1000",
            ])
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while hidden_of(&tmp.join(""), "out")
            .iter()
            .all(|n| !n.contains("partial"))
        {
            assert!(t0.elapsed().as_secs() < 60, "no staging directory appeared");
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let k = std::process::Command::new("kill")
            .args([&format!("-{sig}"), &c.id().to_string()])
            .status()
            .unwrap();
        assert!(k.success());
        let st = c.wait().unwrap();
        assert_eq!(st.code(), Some(code_want), "SIG{sig}: {st:?}");
        assert!(
            hidden_of(&tmp.join(""), "out").is_empty(),
            "SIG{sig}: {:?}",
            hidden_of(&tmp.join(""), "out")
        );
        assert!(!out.exists());
    }
}

/// A scenario file is read at most 16 MiB deep (`smc check /dev/zero` used to read until memory
/// ran out): a 17 MiB file is refused with exit code 2 and says why, quickly.
#[test]
fn huge_input_is_refused() {
    let tmp = Scratch::new("huge");
    let f = tmp.join("huge.toml");
    let mut text = duffing_text();
    text.push_str(&format!("# {}\n", "x".repeat(17 << 20)));
    std::fs::write(&f, text).unwrap();
    let o = smc_s(&["check", f.to_str().unwrap()]);
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("larger than 16 MiB"), "{}", stderr(&o));
    #[cfg(target_os = "linux")]
    {
        let o = smc_s(&["check", "/dev/zero"]);
        assert_eq!(code(&o), Some(2), "{}", stderr(&o));
        assert!(stderr(&o).contains("larger than 16 MiB"), "{}", stderr(&o));
    }
}

/// `--t-final` that makes the output grid or the fixed-step count too large is bad input
/// (exit 2 at `simulation.t_final`), not a failed run (exit 1).
#[test]
fn t_final_override_beyond_the_limits_is_bad_input() {
    let tmp = Scratch::new("tbig");
    let f = common::scenario_dir().join("duffing.toml");
    let out = tmp.join("out");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--t-final",
        "1e9",
    ]);
    assert_eq!(code(&o), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("simulation.t_final"), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--t-final 1000000000"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

/// A cause is printed once: an I/O error that the output error both prints and returns as its
/// source used to appear twice ("X: X").
#[cfg(target_os = "linux")]
#[test]
fn causes_are_printed_once() {
    let f = common::scenario_dir().join("duffing.toml");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        "/proc/no-such-dir/out",
        "--quiet",
        "--t-final",
        "0.01",
    ]);
    assert_eq!(code(&o), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
}

/// Issue 15, any (A, B): a plant whose B is not [0; B2] runs in z = T x and `trajectory.csv`
/// ends with x = T⁻¹ z. On A = [[0, 1], [0, 0]], B = [1; 1] the transform is known by hand
/// (T1 = [1, −1]/√2, T2 = [1, 1]/2, T⁻¹ = [[1/√2, 1], [−1/√2, 1]]), so the x columns are
/// checked against that closed form and x(0) against the file's `initial_state_x`.
#[test]
fn general_form_plant_writes_x_columns_equal_to_t_inverse_z() {
    let tmp = Scratch::new("general-form");
    let f = tmp.join("hand.toml");
    std::fs::write(
        &f,
        "[plant]\nsystem = \"linear\"\na = [[0.0, 1.0], [0.0, 0.0]]\nb = [[1.0], [1.0]]\n\
         [surface]\nkind = \"linear\"\nupsilon = [[1.0]]\n\
         [controller]\nlaw = \"smc-sat\"\nk = 2.0\nphi = 0.01\n\
         [simulation]\nt_final = 1.0\ninitial_state_x = [2.0, -1.0]\n",
    )
    .unwrap();
    let out = tmp.join("hand");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let csv = Csv::read(&out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.header, ["t", "z1", "z2", "u1", "s1", "x1", "x2"]);
    let r = std::f64::consts::FRAC_1_SQRT_2;
    let (z, x) = (csv.cols("z", 2), csv.cols("x", 2));
    for k in 0..csv.rows.len() {
        let want = [r * z[0][k] + z[1][k], -r * z[0][k] + z[1][k]];
        for i in 0..2 {
            let tol = 1e-15 * (1.0 + want[i].abs());
            assert!(
                (x[i][k] - want[i]).abs() <= tol,
                "row {k}: x{} = {} vs {}",
                i + 1,
                x[i][k],
                want[i]
            );
        }
    }
    assert!(
        (x[0][0] - 2.0).abs() < 1e-15 && (x[1][0] + 1.0).abs() < 1e-15,
        "x(0) = {}, {}",
        x[0][0],
        x[1][0]
    );
    // z(0) = T x(0) = [3/√2, 1/2]
    assert!((z[0][0] - 3.0 * r).abs() < 1e-15 && (z[1][0] - 0.5).abs() < 1e-15);
}

/// The shipped general-form example: the x columns obey the file's own equation
/// ẋ = A x + B u (f = 0, d = 0), checked with the trapezoid rule on the output grid:
/// x(t+Δ) − x(t) = ∫ (A x + B u) dt, whose quadrature error is O(Δ³ ẍ) per step.
#[test]
fn general_form_example_x_columns_solve_the_files_equation() {
    let f = common::scenario_dir().join("linear-general-form.toml");
    let sc = scenario::load(&f).unwrap();
    let tr = sc
        .plant
        .transform()
        .expect("the example is outside regular form")
        .clone();
    let tmp = Scratch::new("general-form-ode");
    let out = tmp.join("run");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--t-final",
        "2",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let csv = Csv::read(&out.join("trajectory.csv")).unwrap();
    let (n, m) = (sc.n, sc.m);
    let (t, x, u) = (csv.col("t").unwrap(), csv.cols("x", n), csv.cols("u", m));
    let worst_residual = |x: &[Vec<f64>]| -> f64 {
        let rhs = |k: usize| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    (0..n).map(|j| tr.a_x.get(i, j) * x[j][k]).sum::<f64>()
                        + (0..m).map(|j| tr.b_x.get(i, j) * u[j][k]).sum::<f64>()
                })
                .collect()
        };
        let mut worst = 0.0f64;
        for k in 0..t.len() - 1 {
            let (f0, f1, dt) = (rhs(k), rhs(k + 1), t[k + 1] - t[k]);
            for i in 0..n {
                let res = x[i][k + 1] - x[i][k] - 0.5 * dt * (f0[i] + f1[i]);
                worst = worst.max(res.abs());
            }
        }
        worst
    };
    let (good, wrong) = (worst_residual(&x), worst_residual(&csv.cols("z", n)));
    // Measured: 1.2e-5 for the x columns (the trapezoid's own error, largest at the reaching
    // kink t ≈ 0.53 s where u̇ jumps with sign(s)); 1.8e-2 for the z columns read as x (a
    // missing or wrong transform). The bound lies between the two with a decade each side.
    assert!(good < 1e-4, "x columns: trapezoid residual {good:e}");
    assert!(
        wrong > 1e-3,
        "z columns read as x should not solve ẋ = A x + B u: {wrong:e}"
    );
    assert!(
        x[0][0] == 1.0 || (x[0][0] - 1.0).abs() < 1e-15,
        "x1(0) = {}",
        x[0][0]
    );
}

/// `smc check` on the general-form example prints T, T⁻¹, A*, B* and the assumption checks
/// in both coordinates.
#[test]
fn check_prints_the_regular_form_transform_and_both_coordinates() {
    let f = common::scenario_dir().join("linear-general-form.toml");
    let o = smc_s(&["check", f.to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(code(&o), Some(0), "{out}{}", stderr(&o));
    for want in [
        "Regular-form transform z = T x",
        "    T = [[",
        "    T⁻¹ = [[",
        "A* = T A T⁻¹ = [[",
        "B* = T B = [[0.0, 0.0],",
        "(A, B) completely controllable (x coordinates)",
        "(A, B) completely controllable (z coordinates)",
        "rank B = 2 (x coordinates)",
        "rank B = 2 (z coordinates)",
        "C = Υ T1 + T2",
        "χ = 4.0000",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    // The paper examples (B already [0; I]) print no transform.
    let d = common::scenario_dir();
    let o = smc_s(&["check", d.join("linear-paper-asta.toml").to_str().unwrap()]);
    assert!(
        !stdout(&o).contains("Regular-form transform"),
        "{}",
        stdout(&o)
    );
}

/// The x columns of the shipped `linear-x-expressions.toml` run (f and d written in x, B outside
/// regular form) solve the file's equation ẋ = A x + f(t, x) + B (u + d(t, x, u, s)), with f
/// and d written here by hand in Rust (the truth parameter c = 0.36), by the trapezoid rule.
#[test]
fn linear_x_expressions_x_columns_solve_the_files_equation() {
    let f = common::scenario_dir().join("linear-x-expressions.toml");
    let sc = scenario::load(&f).unwrap();
    let tr = sc.plant.transform().expect("outside regular form").clone();
    let tmp = Scratch::new("linear-x-expr-ode");
    let out = tmp.join("run");
    let o = smc_s(&[
        "run",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-figures",
        "--t-final",
        "2",
    ]);
    assert_eq!(code(&o), Some(0), "{}", stderr(&o));
    let csv = Csv::read(&out.join("trajectory.csv")).unwrap();
    let (n, m) = (sc.n, sc.m);
    let (t, x, u, s) = (
        csv.col("t").unwrap(),
        csv.cols("x", n),
        csv.cols("u", m),
        csv.cols("s", m),
    );
    let c = 0.36;
    let residual = |with_f: bool, with_d: bool| -> f64 {
        let rhs = |k: usize| -> Vec<f64> {
            let (x1, x2, x3) = (x[0][k], x[1][k], x[2][k]);
            let f = [
                c * x2 * x3 + 0.1 * x1.sin(),
                c * x2 * x3 - 0.2 * x1.powi(3) - 0.1 * x1.sin(),
                -0.2 * x1.powi(3) + 0.1 * x1.sin(),
            ];
            let ns = s[0][k].hypot(s[1][k]).sqrt();
            let d = [
                ns * (0.5 * (2.0 * t[k]).sin() + 0.2 * x1),
                ns * 0.3 * x2.cos() + 0.05 * u[0][k],
            ];
            (0..n)
                .map(|i| {
                    (0..n).map(|j| tr.a_x.get(i, j) * x[j][k]).sum::<f64>()
                        + if with_f { f[i] } else { 0.0 }
                        + (0..m)
                            .map(|j| tr.b_x.get(i, j) * (u[j][k] + if with_d { d[j] } else { 0.0 }))
                            .sum::<f64>()
                })
                .collect()
        };
        let mut worst = 0.0f64;
        for k in 0..t.len() - 1 {
            let (f0, f1, dt) = (rhs(k), rhs(k + 1), t[k + 1] - t[k]);
            for i in 0..n {
                let res = x[i][k + 1] - x[i][k] - 0.5 * dt * (f0[i] + f1[i]);
                worst = worst.max(res.abs());
            }
        }
        worst
    };
    let (good, no_f, no_d) = (
        residual(true, true),
        residual(false, true),
        residual(true, false),
    );
    assert!(good < 1e-4, "x columns: trapezoid residual {good:e}");
    assert!(no_f > 10.0 * good, "f left out: {no_f:e} vs {good:e}");
    assert!(no_d > 10.0 * good, "d left out: {no_d:e} vs {good:e}");
    eprintln!("trapezoid residuals: {good:e} (with f, d), {no_f:e} (no f), {no_d:e} (no d)");
}

/// `smc check` prints the linearization (A*, B*) that the design checks use, for a custom plant
/// (the Lorenz expressions: A* = the Lorenz matrix of lorenz-expr.toml's parameters, exactly)
/// and for a linear plant with plant.f (∂f/∂x by hand: 0.1 [1, −1, 1]ᵀ e1ᵀ).
#[test]
fn check_prints_the_linearization_of_expression_plants() {
    let d = common::scenario_dir();
    let o = smc_s(&["check", d.join("lorenz-expr.toml").to_str().unwrap()]);
    let out = stdout(&o);
    assert_eq!(code(&o), Some(0), "{out}{}", stderr(&o));
    for want in [
        "Linearization at t = 0, z = 0",
        "exact derivatives (dual numbers",
        "    A* = [[-8.0, 8.0, 0.0],",
        "[60.0, -1.0, ",
        ", -3.3333333333333335]]",
        "    B* = [[0.0, 0.0],",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    let o = smc_s(&[
        "check",
        d.join("linear-x-expressions.toml").to_str().unwrap(),
    ]);
    let out = stdout(&o);
    assert_eq!(code(&o), Some(0), "{out}{}", stderr(&o));
    for want in [
        "Regular-form transform z = T x",
        "Linearization at t = 0, z = 0",
        "    ∂f/∂x = [[0.1, 0.0, 0.0],",
        "[-0.1, 0.0, 0.0],",
        "[0.1, 0.0, 0.0]]",
        "    A*_lin = [[",
        "(A, B) completely controllable (z coordinates)",
        "d(t, x, u, s) enters as B (u + d)",
        "χ = 4.0000",
    ] {
        assert!(out.contains(want), "missing {want:?} in\n{out}");
    }
    // the paper's matrix examples have no nonlinear drift: no linearization section
    let o = smc_s(&["check", d.join("linear-paper-asta.toml").to_str().unwrap()]);
    assert!(!stdout(&o).contains("Linearization at"), "{}", stdout(&o));
}
