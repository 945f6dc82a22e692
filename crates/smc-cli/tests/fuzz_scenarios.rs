//! Bad input never panics (issue 9): random bytes, random TOML and structured mutations of the
//! shipped scenarios fed to the scenario parser give either an error that names the file (and a
//! key, for validation errors) or a scenario that satisfies the documented invariants; the
//! builder and the design check on an accepted scenario return `Ok` or a `ScenarioError`, never
//! panic. A few mutated files also go through the real binary: exit code 2 exactly when the
//! library rejects the file, never a panic (exit code 101).

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use proptest::prelude::*;
use proptest::test_runner::Config;
use smc_scenario as scenario;
use smc_scenario::spec::{ControllerSpec, Mode, Scenario, ScenarioError, SurfaceSpec};
use toml::{Table, Value};

const FILE: &str = "fuzz.toml";

/// The invariants a scenario that passed validation must satisfy (docs/scenarios.md).
fn check_valid(sc: &Scenario) -> Result<(), String> {
    let fin = |what: &str, x: f64| {
        if x.is_finite() {
            Ok(())
        } else {
            Err(format!("{what} = {x} accepted"))
        }
    };
    let pos = |what: &str, x: f64| {
        if x.is_finite() && x > 0.0 {
            Ok(())
        } else {
            Err(format!("{what} = {x} accepted, must be > 0"))
        }
    };
    if !(sc.m >= 1 && sc.m < sc.n) {
        return Err(format!("n = {}, m = {}", sc.n, sc.m));
    }
    if sc.simulation.initial_state.len() != sc.n {
        return Err("initial_state length".into());
    }
    for &x in &sc.simulation.initial_state {
        fin("initial_state", x)?;
    }
    pos("t_final", sc.simulation.t_final)?;
    pos("dt_out", sc.simulation.dt_out)?;
    if sc.simulation.dt_out > sc.simulation.t_final {
        return Err("dt_out > t_final accepted".into());
    }
    pos("divergence_bound", sc.simulation.divergence_bound)?;
    if let Mode::Sampled { ts } = sc.simulation.mode {
        pos("ts", ts)?;
    }
    let p = sc.n - sc.m;
    match &sc.surface {
        SurfaceSpec::Nonlinear {
            upsilon,
            lambda,
            gamma,
            alpha,
            ..
        } => {
            if !(*alpha > 0.0 && *alpha < 1.0) {
                return Err(format!("alpha = {alpha} accepted"));
            }
            for (k, mtx) in [("upsilon", upsilon), ("lambda", lambda), ("gamma", gamma)] {
                if (mtx.rows, mtx.cols) != (sc.m, p) || mtx.data.len() != sc.m * p {
                    return Err(format!("{k} is {}×{}", mtx.rows, mtx.cols));
                }
                for &x in &mtx.data {
                    fin(k, x)?;
                }
            }
        }
        SurfaceSpec::Linear { upsilon } => {
            if (upsilon.rows, upsilon.cols) != (sc.m, p) {
                return Err("upsilon shape".into());
            }
            for &x in &upsilon.data {
                fin("upsilon", x)?;
            }
        }
        _ => {}
    }
    match &sc.controller {
        ControllerSpec::PaperAsta { gains: g, .. } => {
            for (k, x) in [("k1", g.k1), ("k2", g.k2), ("k3", g.k3), ("delta", g.delta)] {
                pos(k, x)?;
            }
            fin("kappa0", g.kappa_hat0)?;
            if g.kappa_hat0 < 0.0 {
                return Err("kappa0 < 0 accepted".into());
            }
        }
        ControllerSpec::FirstOrder(p) => {
            pos("k", p.k)?;
            if let Some(phi) = p.switching.width() {
                pos("phi", phi)?;
            }
            fin("k_lin", p.proportional)?;
        }
        ControllerSpec::Sta { gains, .. } => {
            pos("k1", gains.k1)?;
            pos("k2", gains.k2)?;
        }
        ControllerSpec::Msta(g) => {
            pos("k1", g.k1)?;
            pos("k2", g.k2)?;
            pos("k3", g.k3)?;
        }
        ControllerSpec::ShtesselAsta(p) => {
            pos("alpha0", p.alpha0)?;
            pos("alpha_min", p.alpha_min)?;
            if p.alpha0 < p.alpha_min {
                return Err("alpha0 < alpha_min accepted".into());
            }
        }
        _ => {}
    }
    if let Some(a) = &sc.actuator {
        pos("u_max", a.u_max)?;
    }
    Ok(())
}

/// An error must name the file; a validation error must name a key; a position must lie in
/// the text.
fn check_error(e: &ScenarioError, text: &str) -> Result<(), String> {
    let shown = e.to_string();
    if !shown.starts_with(FILE) {
        return Err(format!(
            "message does not start with the file name: {shown}"
        ));
    }
    if let Some(d) = e.diagnostic() {
        if matches!(e, ScenarioError::Invalid(_)) && d.key.is_empty() {
            return Err(format!("validation error without a key: {shown}"));
        }
        if let Some(p) = d.pos {
            let lines = text.lines().count().max(1);
            if p.line == 0 || p.col == 0 || p.line > lines + 1 {
                return Err(format!(
                    "position {p} outside the text ({lines} lines): {shown}"
                ));
            }
        }
        if d.message.trim().is_empty() {
            return Err("empty message".into());
        }
    }
    Ok(())
}

/// What the library made of a file.
#[derive(Debug, PartialEq, Eq)]
struct Verdict {
    /// `scenario::parse` accepted it.
    parsed: bool,
    /// `build::build` accepted it (what `smc run` needs).
    built: bool,
    /// `commands::check_report` accepted it (what `smc check` needs).
    checked: bool,
}

/// Parse, and on success build and check: the whole library path of `smc check`/`smc run`
/// short of simulating.
fn library_path(text: &str) -> Result<Verdict, String> {
    match scenario::parse(Path::new(FILE), text) {
        Err(e) => check_error(&e, text).map(|()| Verdict {
            parsed: false,
            built: false,
            checked: false,
        }),
        Ok(sc) => {
            check_valid(&sc)?;
            // Either may reject the design (uncontrollable, singular QB*, …) with a
            // ScenarioError; neither may panic.
            let built = smc_scenario::build::build(&sc);
            if let Err(e) = &built {
                check_error(e, text)?;
            }
            let checked = smc_cli::commands::check_report(&sc);
            if let Err(e) = &checked {
                check_error(e, text)?;
            }
            Ok(Verdict {
                parsed: true,
                built: built.is_ok(),
                checked: checked.is_ok(),
            })
        }
    }
}

fn shipped_tables() -> Vec<(PathBuf, Table)> {
    common::shipped()
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let t: Table = toml::from_str(&text).unwrap();
            (p, t)
        })
        .collect()
}

/// A path to a value inside a document: keys and array indices.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn leaf_paths(v: &Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, x) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                leaf_paths(x, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                prefix.push(Step::Index(i));
                out.push(prefix.clone());
                leaf_paths(x, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// One structured mutation.
#[derive(Clone, Debug)]
enum Mutation {
    /// Delete the key or array element.
    Delete,
    /// Replace the value with another (any type).
    Replace(Value),
    /// Arrays: push a copy of the last element (a row or column too many).
    Grow,
    /// Arrays: drop the last element.
    Shrink,
    /// Tables: add an unknown key.
    AddKey(String, Value),
    /// A numeric leaf (float or integer): a type-preserving change of its value. Applied to a
    /// randomly chosen *numeric* path, so the document still deserializes and the mutation
    /// lands in validation (range, shape, Assumptions 1–2) or in the builder (regular form,
    /// conditioning of QB*, LMI feasibility) instead of in serde.
    Perturb(Perturbation),
}

/// What [`Mutation::Perturb`] does to a number `x`.
#[derive(Clone, Debug)]
enum Perturbation {
    /// `x · f` (floats; integers are multiplied and rounded, saturating).
    Scale(f64),
    /// `x + δ` (a nonzero entry where the format wants a zero, e.g. the upper rows of `B`).
    Shift(f64),
    /// A special value (NaN, ±∞, 0, extremes) of the leaf's type.
    Set(f64),
}

fn special_float() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(-1.0),
        Just(1.0),
        Just(1e308),
        Just(-1e308),
        Just(1e-308),
        Just(5e-324),
        Just(f64::MAX),
        -1e6..1e6f64,
    ]
}

fn scalar_value() -> impl Strategy<Value = Value> {
    prop_oneof![
        special_float().prop_map(Value::Float),
        any::<i64>().prop_map(Value::Integer),
        any::<bool>().prop_map(Value::Boolean),
        prop_oneof![
            Just("".to_string()),
            Just("duffing".to_string()),
            Just("lorenz".to_string()),
            Just("linear".to_string()),
            Just("paper".to_string()),
            Just("none".to_string()),
            Just("sampled".to_string()),
            Just("sta".to_string()),
            Just("nonlinear".to_string()),
            "[a-z\\-]{0,8}",
        ]
        .prop_map(Value::String),
    ]
}

fn any_value() -> impl Strategy<Value = Value> {
    scalar_value().prop_recursive(3, 24, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::Array),
            prop::collection::btree_map("[a-z_]{1,6}", inner, 0..3)
                .prop_map(|m| Value::Table(m.into_iter().collect())),
        ]
    })
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        2 => Just(Mutation::Delete),
        4 => any_value().prop_map(Mutation::Replace),
        4 => special_float().prop_map(|x| Mutation::Replace(Value::Float(x))),
        2 => Just(Mutation::Grow),
        2 => Just(Mutation::Shrink),
        1 => ("[a-z_]{1,8}", scalar_value()).prop_map(|(k, v)| Mutation::AddKey(k, v)),
        4 => perturbation().prop_map(Mutation::Perturb),
    ]
}

fn perturbation() -> impl Strategy<Value = Perturbation> {
    prop_oneof![
        prop_oneof![
            Just(-1.0),
            Just(0.0),
            Just(1e-9),
            Just(0.5),
            Just(2.0),
            Just(1e9),
            -3.0..3.0f64,
        ]
        .prop_map(Perturbation::Scale),
        prop_oneof![Just(1e-9), Just(-1.0), Just(1.0), -10.0..10.0f64]
            .prop_map(Perturbation::Shift),
        special_float().prop_map(Perturbation::Set),
    ]
}

fn is_number(v: &Value) -> bool {
    matches!(v, Value::Float(_) | Value::Integer(_))
}

fn perturb(v: &mut Value, p: &Perturbation) {
    let f = |x: f64| match *p {
        Perturbation::Scale(k) => x * k,
        Perturbation::Shift(d) => x + d,
        Perturbation::Set(y) => y,
    };
    match v {
        Value::Float(x) => *x = f(*x),
        // `as` saturates and maps NaN to 0: an integer leaf stays an integer.
        #[allow(clippy::cast_possible_truncation, clippy::cast_precision_loss)]
        Value::Integer(i) => *i = f(*i as f64).round() as i64,
        _ => {}
    }
}

fn apply(doc: &mut Value, path: &[Step], m: &Mutation) {
    match m {
        Mutation::Delete => {
            let (last, parent) = path.split_last().expect("non-empty path");
            match (get_mut(doc, parent), last) {
                (Some(Value::Table(t)), Step::Key(k)) => {
                    t.remove(k);
                }
                (Some(Value::Array(a)), Step::Index(i)) if *i < a.len() => {
                    a.remove(*i);
                }
                _ => {}
            }
        }
        Mutation::Replace(v) => {
            if let Some(x) = get_mut(doc, path) {
                *x = v.clone();
            }
        }
        Mutation::Grow => {
            if let Some(Value::Array(a)) = get_mut(doc, path) {
                if let Some(l) = a.last().cloned() {
                    a.push(l);
                }
            }
        }
        Mutation::Shrink => {
            if let Some(Value::Array(a)) = get_mut(doc, path) {
                a.pop();
            }
        }
        Mutation::Perturb(p) => {
            if let Some(x) = get_mut(doc, path) {
                perturb(x, p);
            }
        }
        Mutation::AddKey(k, v) => match get_mut(doc, path) {
            Some(Value::Table(t)) => {
                t.insert(k.clone(), v.clone());
            }
            _ => {
                if let Value::Table(t) = doc {
                    t.insert(k.clone(), v.clone());
                }
            }
        },
    }
}

/// A shipped scenario with 1–3 structured mutations, as TOML text.
fn mutated_scenario() -> impl Strategy<Value = String> {
    let docs = shipped_tables();
    let k = docs.len();
    (
        0..k,
        prop::collection::vec((any::<prop::sample::Index>(), mutation()), 1..4),
    )
        .prop_map(move |(i, muts)| {
            let mut doc = Value::Table(docs[i].1.clone());
            for (idx, m) in &muts {
                let mut paths = Vec::new();
                leaf_paths(&doc, &mut Vec::new(), &mut paths);
                if matches!(m, Mutation::Perturb(_)) {
                    paths.retain(|p| get_mut(&mut doc, p).is_some_and(|v| is_number(v)));
                }
                if paths.is_empty() {
                    continue;
                }
                let p = idx.get(&paths).clone();
                apply(&mut doc, &p, m);
            }
            toml::to_string(&doc).unwrap_or_default()
        })
}

/// A random document over the format's vocabulary (tables, keys and tag values of the real
/// format plus junk), so that many inputs get past the TOML and serde stages.
fn random_toml() -> impl Strategy<Value = String> {
    let section = prop_oneof![
        Just("plant"),
        Just("uncertainty"),
        Just("surface"),
        Just("controller"),
        Just("actuator"),
        Just("integrator"),
        Just("simulation"),
        Just("junk"),
    ];
    let key = prop_oneof![
        Just("system"),
        Just("law"),
        Just("kind"),
        Just("a"),
        Just("b"),
        Just("c"),
        Just("upsilon"),
        Just("lambda"),
        Just("gamma"),
        Just("alpha"),
        Just("k"),
        Just("k1"),
        Just("k2"),
        Just("k3"),
        Just("delta"),
        Just("phi"),
        Just("h"),
        Just("t_final"),
        Just("dt_out"),
        Just("ts"),
        Just("mode"),
        Just("initial_state"),
        Just("u_max"),
        Just("scale"),
    ];
    let num = special_float().prop_map(Value::Float);
    let matrix = prop::collection::vec(prop::collection::vec(special_float(), 0..4), 0..4)
        .prop_map(|rows| {
            Value::Array(
                rows.into_iter()
                    .map(|r| Value::Array(r.into_iter().map(Value::Float).collect()))
                    .collect(),
            )
        });
    let value = prop_oneof![3 => num, 2 => matrix, 2 => scalar_value()];
    prop::collection::vec((section, prop::collection::vec((key, value), 0..8)), 0..8).prop_map(
        |secs| {
            let mut doc = Table::new();
            for (s, kvs) in secs {
                let t = doc
                    .entry(s.to_string())
                    .or_insert_with(|| Value::Table(Table::new()));
                if let Value::Table(t) = t {
                    for (k, v) in kvs {
                        t.insert(k.to_string(), v);
                    }
                }
            }
            toml::to_string(&doc).unwrap_or_default()
        },
    )
}

/// An entry of a random plant matrix: mostly structural zeros and ones, sometimes tiny
/// (near-singular, near-uncontrollable) or arbitrary.
fn matrix_entry() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(0.0),
        2 => Just(1.0),
        1 => Just(-1.0),
        1 => Just(1e-9),
        2 => -2.0..2.0f64,
    ]
}

/// A matrix-given plant (`system = "linear"`, n = 2..4, m = 1..n−1) with random A and B in a
/// scenario that is otherwise valid, under one of the laws that accept matrix plants. This
/// targets what the structured mutations rarely reach: Assumptions 1–2 at validation
/// (rank B, PBH) and the builder's own rejections (B not of the form [0; B2], B2 singular or
/// ill-conditioned, LMI infeasible), since random *numbers* in A and B deserialize fine.
fn random_matrix_scenario() -> impl Strategy<Value = String> {
    (2usize..=4)
        .prop_flat_map(|n| (Just(n), 1..n))
        .prop_flat_map(|(n, m)| {
            (
                Just((n, m)),
                prop::collection::vec(matrix_entry(), n * n),
                prop::collection::vec(matrix_entry(), m * m),
                // The upper n − m rows of B: zero (regular form) three times in four.
                prop::collection::vec(prop_oneof![3 => Just(0.0), 1 => matrix_entry()], (n - m) * m),
                0..4usize,
            )
        })
        .prop_map(|((n, m), a, b2, b1, law)| {
            let p = n - m;
            let rows = |v: &[f64], r: usize, c: usize| {
                let rs: Vec<String> = (0..r)
                    .map(|i| {
                        let e: Vec<String> = (0..c).map(|j| format!("{:?}", v[i * c + j])).collect();
                        format!("[{}]", e.join(", "))
                    })
                    .collect();
                format!("[{}]", rs.join(", "))
            };
            let mut b = b1.clone();
            b.extend_from_slice(&b2);
            let ones = vec![1.0; m * p];
            let z0: Vec<String> = (0..n).map(|i| format!("{:?}", 0.5 + i as f64)).collect();
            let (surface, controller) = match law {
                0 => (
                    format!("[surface]\nkind = \"linear\"\nupsilon = {}\n", rows(&ones, m, p)),
                    "[controller]\nlaw = \"smc-sat\"\nk = 2.0\nphi = 0.01\n".to_string(),
                ),
                1 => (
                    format!(
                        "[surface]\nkind = \"nonlinear\"\nupsilon = {u}\nlambda = {u}\ngamma = {u}\nalpha = 0.8\n",
                        u = rows(&ones, m, p)
                    ),
                    "[controller]\nlaw = \"paper-asta\"\nk1 = 2.0\nk2 = 0.2\nk3 = 5.0\ndelta = 0.5\nkappa0 = 1.0\n"
                        .to_string(),
                ),
                2 => (
                    format!("[surface]\nkind = \"linear\"\nupsilon = {}\n", rows(&ones, m, p)),
                    "[controller]\nlaw = \"smc-ndo\"\nepsilon = 1.0\n".to_string(),
                ),
                _ => (
                    String::new(),
                    "[controller]\nlaw = \"tsmc-lmi\"\nd_bar = 1.0\neta = 0.1\n".to_string(),
                ),
            };
            format!(
                "[plant]\nsystem = \"linear\"\na = {}\nb = {}\n\n{surface}\n{controller}\n\
                 [simulation]\nt_final = 1.0\ninitial_state = [{}]\n",
                rows(&a, n, n),
                rows(&b, n, m),
                z0.join(", ")
            )
        })
}

proptest! {
    #![proptest_config(Config { cases: 256, ..Config::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        library_path(&text).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn random_toml_never_panics(text in random_toml()) {
        library_path(&text).map_err(TestCaseError::fail)?;
    }

    #[test]
    fn random_matrix_plants_never_panic(text in random_matrix_scenario()) {
        library_path(&text).map_err(|e| TestCaseError::fail(format!("{e}\n--- input ---\n{text}")))?;
    }

    #[test]
    fn mutated_shipped_scenarios_never_panic(text in mutated_scenario()) {
        library_path(&text).map_err(|e| TestCaseError::fail(format!("{e}\n--- input ---\n{text}")))?;
    }
}

/// Every shipped scenario is accepted unmutated (the mutation test starts from valid input).
#[test]
fn shipped_scenarios_are_valid() {
    for (p, _) in shipped_tables() {
        let text = std::fs::read_to_string(&p).unwrap();
        let all = Verdict {
            parsed: true,
            built: true,
            checked: true,
        };
        assert_eq!(library_path(&text), Ok(all), "{}", p.display());
    }
}

/// Runs the binary with a deadline (a hang is a failure too).
fn smc_with_deadline(args: &[&std::ffi::OsStr], secs: u64) -> (Option<i32>, String) {
    let mut child = Command::new(common::SMC)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn smc");
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            return (status.code(), err);
        }
        if start.elapsed() > Duration::from_secs(secs) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("smc {args:?} did not finish within {secs} s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

proptest! {
    #![proptest_config(Config { cases: 12, ..Config::default() })]

    /// Through the real binary: `smc check` exits 2 exactly when the library rejects the file
    /// (naming the file), otherwise 0 or 1; never a panic.
    #[test]
    fn mutated_scenarios_through_the_binary(text in mutated_scenario()) {
        let tmp = common::Scratch::new("fuzz-bin");
        let f = tmp.join(FILE);
        std::fs::write(&f, &text).unwrap();
        let verdict = library_path(&text).map_err(TestCaseError::fail)?;
        let accepted = verdict.checked;
        let (code, err) = smc_with_deadline(&[std::ffi::OsStr::new("check"), f.as_os_str()], 60);
        prop_assert!(!err.contains("panicked"), "panic: {}\n{}", err, text);
        if accepted {
            prop_assert!(code == Some(0) || code == Some(1), "exit {:?}: {}\n{}", code, err, text);
        } else {
            prop_assert_eq!(code, Some(2), "{}\n{}", err, text);
            prop_assert!(err.contains(f.to_str().unwrap()), "file not named: {}", err);
        }
        // `smc run` on a short horizon: 0 (complete output) or 1 (a run-time fault, no
        // output) for a file the builder accepts, 2 for one it rejects; never a panic or a hang.
        let out = tmp.join("out");
        let os = std::ffi::OsStr::new;
        let (code, err) = smc_with_deadline(
            &[os("run"), f.as_os_str(), os("--out"), out.as_os_str(), os("--t-final"), os("0.05"),
              os("--no-figures"), os("--quiet")],
            60,
        );
        prop_assert!(!err.contains("panicked"), "panic: {}\n{}", err, text);
        if verdict.built {
            prop_assert!(code == Some(0) || code == Some(1), "exit {:?}: {}\n{}", code, err, text);
        } else {
            prop_assert_eq!(code, Some(2), "{}\n{}", err, text);
        }
        prop_assert_eq!(code == Some(0), out.join("trajectory.csv").is_file(), "{}", err);
        prop_assert_eq!(code == Some(0), out.exists(), "{}", err);
    }
}

/// How many of `n` draws of `strat` stop at each stage: TOML/serde, validation, the builder,
/// or none (built).
#[derive(Debug, Default)]
struct Stages {
    syntax: usize,
    invalid: usize,
    rejected: usize,
    built: usize,
}

fn stages(strat: &impl Strategy<Value = String>, n: usize) -> Stages {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let mut c = Stages::default();
    for _ in 0..n {
        let text = strat.new_tree(&mut runner).unwrap().current();
        match scenario::parse(Path::new(FILE), &text) {
            Err(ScenarioError::Syntax(_)) => c.syntax += 1,
            Err(_) => c.invalid += 1,
            Ok(sc) => {
                if smc_scenario::build::build(&sc).is_ok() {
                    c.built += 1;
                } else {
                    c.rejected += 1;
                }
            }
        }
    }
    c
}

/// Draws per stage count: enough that a count is not at the mercy of one seed.
const STAGE_DRAWS: usize = 2000;

/// A stage must take at least this share of the draws (2 %): the properties above draw 256
/// cases, so a stage at 2 % is expected in ≥ 5 of them and is missed entirely with
/// probability 0.98^256 < 1 %; a stage at 1 % would be missed in about 8 % of runs.
const MIN_SHARE: usize = STAGE_DRAWS / 50;

/// The generators reach every stage: some files are rejected by TOML/serde, some by validation,
/// some by the builder, and some are accepted. (A generator that only produced syntax errors
/// would make the properties above vacuous.)
///
/// History, and why the assertion has this form. The first version counted 300 draws of the
/// mutation generator and required `invalid >= 30`; it failed with 28 after two shipped
/// scenarios were added (ec7dac5, 16 → 18 files). Nothing about validation had changed: the
/// deterministic runner's draws map to different files when the file count changes, and the
/// rate of validation errors was 11.7 % over 3000 draws with 16 or 18 files. At 300 draws that
/// is a mean of 35 with σ ≈ 5.6, so the threshold 30 failed about one time in five under any
/// reshuffle. Now each stage must take ≥ 2 % of 2000 draws ([`MIN_SHARE`], justified by the
/// 256-case properties), many σ below the measured shares (printed; recorded in
/// docs/notes/cli-polish.md), so the test fails only when a stage really becomes rare.
///
/// The mutation generator, which starts from valid files, almost never makes a file that
/// passes validation and fails in the builder (2 of 3000 before `Perturb`): validation checks
/// nearly everything up front. The builder stage is therefore required of the matrix-plant
/// generator, whose random A and B reach the library's own rejections.
#[test]
fn generators_reach_every_stage() {
    let mu = stages(&mutated_scenario(), STAGE_DRAWS);
    let mx = stages(&random_matrix_scenario(), STAGE_DRAWS);
    eprintln!("of {STAGE_DRAWS} mutated shipped scenarios: {mu:?}");
    eprintln!("of {STAGE_DRAWS} random matrix plants: {mx:?}");
    assert!(
        mu.syntax >= MIN_SHARE && mu.invalid >= MIN_SHARE && mu.built >= MIN_SHARE,
        "mutations: a stage below 2 % of the draws: {mu:?}"
    );
    assert!(
        mx.invalid >= MIN_SHARE && mx.rejected >= MIN_SHARE && mx.built >= MIN_SHARE,
        "matrix plants: a stage below 2 % of the draws: {mx:?}"
    );
}
