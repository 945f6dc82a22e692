//! Explicit vs implicit (backward-Euler) discretisation of the paper's law in sampled-data
//! mode (issue 16, `docs/reproduction.md` "Implicit discrete-time laws"): the paper's Duffing
//! (7 s) and Lorenz (3 s) loops, plant integrated by RK4 with 10 sub-steps per sample, the
//! controller sampled at Ts ∈ {1e-4, 1e-3, 5e-3, 1e-2}. For each Ts and discretisation: sup ‖s‖
//! and sup ‖z‖ after reaching, the total variation of u per second after reaching, final κ̂.
//!
//! ```text
//! cargo run --release -p smc-cli --example discretisation [-- OUT_DIR]
//! ```
//!
//! Prints a Markdown table and writes `OUT_DIR/discretisation_{duffing,lorenz}.svg` (default
//! `OUT_DIR = target/discretisation`): ‖s‖ and κ̂ over time at Ts = 1e-3 for both laws.

use std::error::Error;
use std::path::{Path, PathBuf};

use smc_cli::plot::{render, Figure, Panel, Series};
use smc_scenario::spec::{Discretisation, IntegratorSpec, Mode, Scenario};
use smc_scenario::{build, run};

/// Reaching: the first sample with ‖s‖ ≤ this.
const REACH_EPS: f64 = 1e-2;
/// Sample periods of the issue.
const TS: [f64; 4] = [1e-4, 1e-3, 5e-3, 1e-2];

/// One run's numbers.
struct Row {
    t_reach: Option<f64>,
    sup_s: f64,
    sup_z: f64,
    sup_z_last: f64,
    tv_per_s: f64,
    kappa: f64,
    t: Vec<f64>,
    ns: Vec<f64>,
    kap: Vec<f64>,
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn variant(base: &Scenario, ts: f64, d: Discretisation) -> Scenario {
    let mut sc = base.clone();
    sc.simulation.mode = Mode::Sampled { ts };
    sc.simulation.discretisation = d;
    sc.simulation.dt_out = ts;
    sc.integrator = IntegratorSpec::Rk4 { h: ts / 10.0 };
    sc
}

fn run_one(sc: &Scenario) -> Result<Row, Box<dyn Error>> {
    let built = build::build(sc)?;
    let opts = run::sim_options(sc);
    let out = run::simulate(sc, built.plant, built.controller, &opts, &mut |_| {})?;
    if !out.stop.is_completed() {
        return Err(format!("run stopped: {}", run::status_text(&out.stop)).into());
    }
    let rec = &out.record;
    let m = rec.input_dim();
    let n_t = rec.len();
    let t: Vec<f64> = (0..n_t).map(|k| rec.t(k)).collect();
    let ns: Vec<f64> = (0..n_t).map(|k| norm(rec.s(k))).collect();
    // κ̂ is the memory slot after σ (m entries) for the paper's law
    let kap: Vec<f64> = (0..n_t).map(|k| rec.w(k)[m]).collect();
    let k_r = ns.iter().position(|&x| x <= REACH_EPS);
    let t_end = t[n_t - 1];
    let (mut sup_s, mut sup_z, mut sup_z_last, mut tv) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    if let Some(k0) = k_r {
        for k in k0..n_t {
            sup_s = sup_s.max(ns[k]);
            let nz = norm(rec.z(k));
            sup_z = sup_z.max(nz);
            if t[k] >= t_end - 1.0 {
                sup_z_last = sup_z_last.max(nz);
            }
            if k > k0 {
                let (a, b) = (rec.u(k), rec.u(k - 1));
                tv += a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum::<f64>();
            }
        }
    }
    let t_reach = k_r.map(|k| t[k]);
    let span = t_reach.map_or(f64::NAN, |tr| t_end - tr);
    Ok(Row {
        t_reach,
        sup_s,
        sup_z,
        sup_z_last,
        tv_per_s: tv / span,
        kappa: kap[n_t - 1],
        t,
        ns,
        kap,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    let out_dir: PathBuf = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("target/discretisation"), PathBuf::from);
    std::fs::create_dir_all(&out_dir)?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/scenarios");
    println!(
        "| loop | Ts (s) | discretisation | t_reach (s) | sup ‖s‖ | sup ‖z‖ | sup ‖z‖ last 1 s | TV(u)/s | κ̂(T) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for name in ["duffing", "lorenz"] {
        let base = smc_scenario::load(&root.join(format!("{name}.toml")))?;
        let mut fig_rows = Vec::new();
        for ts in TS {
            for (label, d) in [
                ("explicit", Discretisation::Explicit),
                ("implicit", Discretisation::Implicit),
            ] {
                let row = run_one(&variant(&base, ts, d))?;
                println!(
                    "| {name} | {ts:e} | {label} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {:.6} |",
                    row.t_reach.map_or("—".into(), |t| format!("{t:.4}")),
                    row.sup_s,
                    row.sup_z,
                    row.sup_z_last,
                    row.tv_per_s,
                    row.kappa
                );
                if ts == 1e-3 {
                    fig_rows.push((label, row));
                }
            }
        }
        let mut s_series = Vec::new();
        let mut k_series = Vec::new();
        for (i, (label, row)) in fig_rows.iter().enumerate() {
            s_series.push(Series {
                name: format!("{label}: log10 ‖s‖"),
                x: row.t.clone(),
                y: row.ns.iter().map(|x| x.max(1e-16).log10()).collect(),
                color: i,
                width: 1,
            });
            k_series.push(Series {
                name: format!("{label}: κ̂"),
                x: row.t.clone(),
                y: row.kap.clone(),
                color: i,
                width: 2,
            });
        }
        let fig = Figure::new(
            format!("{name}: sampled Ts = 1 ms, explicit vs implicit law (eq. 26–28)"),
            vec![
                Panel {
                    caption: "log10 ‖s‖ at the samples (−16: exactly 0)".into(),
                    x_label: "t (s)".into(),
                    y_label: "log10 ‖s‖".into(),
                    series: s_series,
                    x_is_time: true,
                    y_range: Some((-16.5, 1.5)),
                    markers: Vec::new(),
                },
                Panel {
                    caption: "adaptive gain κ̂ (eq. 28)".into(),
                    x_label: "t (s)".into(),
                    y_label: "κ̂".into(),
                    series: k_series,
                    x_is_time: true,
                    y_range: None,
                    markers: Vec::new(),
                },
            ],
        );
        render(&out_dir.join(format!("discretisation_{name}")), &fig)?;
    }
    Ok(())
}
