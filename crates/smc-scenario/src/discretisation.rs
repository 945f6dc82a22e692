//! The explicit vs implicit discretisation comparison of the reaching law in sampled-data mode
//! (docs/theory.md, "Measured: explicit vs implicit on the paper's loops"; docs/reproduction.md,
//! "Implicit discrete-time laws").
//!
//! A scenario is turned into one sampled-data variant per sample period Ts and discretisation
//! ([`variant`]: controller sampled at Ts, plant integrated by RK4 with [`SUBSTEPS`] sub-steps
//! per sample, output at the samples), and each variant is summarised by the quantities of the
//! table ([`Comparison`]): sup ‖s‖ and sup ‖z‖ after reaching, the total variation of u per
//! second after reaching, and the final adaptive gain κ̂ (eq. 28). `smc paper` and the
//! `discretisation` example of smc-cli both call [`compare`].

use std::fmt::Write as _;

use crate::build;
use crate::run::{self, RunError};
use crate::spec::{Discretisation, IntegratorSpec, Mode, Scenario};
use crate::ScenarioError;

/// Reaching: the first sample with ‖s‖ ≤ this.
pub const REACH_EPS: f64 = 1e-2;
/// The sample periods of the comparison (s).
pub const SAMPLE_PERIODS: [f64; 4] = [1e-4, 1e-3, 5e-3, 1e-2];
/// RK4 sub-steps of the plant per sample period.
pub const SUBSTEPS: usize = 10;
/// Both discretisations, in table order, with their table labels.
pub const DISCRETISATIONS: [(Discretisation, &str); 2] = [
    (Discretisation::Explicit, "explicit"),
    (Discretisation::Implicit, "implicit"),
];

/// Errors of one comparison run.
#[derive(Debug, thiserror::Error)]
pub enum DiscretisationError {
    /// The variant does not build (e.g. a law without an implicit form).
    #[error("{name} at Ts = {ts:e}: build")]
    Build {
        /// Scenario name.
        name: String,
        /// Sample period (s).
        ts: f64,
        /// The builder's error (boxed: it is large, and this is the cold path).
        #[source]
        source: Box<ScenarioError>,
    },
    /// The simulator refused the configuration.
    #[error("{name} at Ts = {ts:e}: run")]
    Run {
        /// Scenario name.
        name: String,
        /// Sample period (s).
        ts: f64,
        /// The run's error (boxed: it is large, and this is the cold path).
        #[source]
        source: Box<RunError>,
    },
    /// The run stopped before the end of the horizon.
    #[error("{name} at Ts = {ts:e}: run stopped: {status}")]
    Stopped {
        /// Scenario name.
        name: String,
        /// Sample period (s).
        ts: f64,
        /// [`run::status_text`] of the stop.
        status: String,
    },
}

/// The sampled-data variant of `base` at sample period `ts` with discretisation `d`: the
/// controller sampled and held at `ts`, the plant integrated by RK4 with `ts / SUBSTEPS`, one
/// output row per sample.
pub fn variant(base: &Scenario, ts: f64, d: Discretisation) -> Scenario {
    let mut sc = base.clone();
    sc.simulation.mode = Mode::Sampled { ts };
    sc.simulation.discretisation = d;
    sc.simulation.dt_out = ts;
    sc.integrator = IntegratorSpec::Rk4 {
        h: ts / SUBSTEPS as f64,
    };
    sc.sliding = None;
    sc
}

/// The time traces of one run at the samples (for figures).
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Sample times (s).
    pub t: Vec<f64>,
    /// ‖s‖ at the samples.
    pub norm_s: Vec<f64>,
    /// κ̂ at the samples (eq. 28; empty for a law without it).
    pub kappa_hat: Vec<f64>,
}

/// One row of the comparison: one scenario, one sample period, one discretisation.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// Name of the loop (the caller's label, e.g. "lorenz").
    pub loop_name: String,
    /// Sample period (s).
    pub ts: f64,
    /// The discretisation.
    pub discretisation: Discretisation,
    /// First sample with ‖s‖ ≤ [`REACH_EPS`] (None: never).
    pub t_reach: Option<f64>,
    /// sup ‖s‖ over the samples from `t_reach` on (0 if never reached).
    pub sup_s: f64,
    /// sup ‖z‖ over the samples from `t_reach` on (0 if never reached).
    pub sup_z: f64,
    /// sup ‖z‖ over the samples of the last second of the horizon, from `t_reach` on.
    pub sup_z_last: f64,
    /// Total variation of u (summed over the inputs) from `t_reach` on, per second of that
    /// span (NaN if never reached).
    pub tv_per_s: f64,
    /// κ̂ at the last sample (None for a law without it).
    pub kappa_final: Option<f64>,
    /// The traces.
    pub trace: Trace,
}

impl Comparison {
    /// The discretisation's table label ("explicit" / "implicit").
    pub fn label(&self) -> &'static str {
        match self.discretisation {
            Discretisation::Explicit => "explicit",
            Discretisation::Implicit => "implicit",
        }
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Runs `sc` (a [`variant`]) and summarises it; `loop_name` labels the row.
pub fn run_variant(sc: &Scenario, loop_name: &str) -> Result<Comparison, DiscretisationError> {
    let (ts, d) = match sc.simulation.mode {
        Mode::Sampled { ts } => (ts, sc.simulation.discretisation),
        Mode::Continuous => (f64::NAN, sc.simulation.discretisation),
    };
    let built = build::build(sc).map_err(|source| DiscretisationError::Build {
        name: sc.name.clone(),
        ts,
        source: Box::new(source),
    })?;
    let opts = run::sim_options(sc);
    let out =
        run::simulate(sc, built.plant, built.controller, &opts, &mut |_| {}).map_err(|source| {
            DiscretisationError::Run {
                name: sc.name.clone(),
                ts,
                source: Box::new(source),
            }
        })?;
    if !out.stop.is_completed() {
        return Err(DiscretisationError::Stopped {
            name: sc.name.clone(),
            ts,
            status: run::status_text(&out.stop),
        });
    }
    let rec = &out.record;
    let n_t = rec.len();
    let t: Vec<f64> = (0..n_t).map(|k| rec.t(k)).collect();
    let norm_s: Vec<f64> = (0..n_t).map(|k| norm(rec.s(k))).collect();
    let kappa_hat: Vec<f64> = rec
        .memory_index("kappa_hat")
        .map(|i| (0..n_t).map(|k| rec.w(k)[i]).collect())
        .unwrap_or_default();
    let k_r = norm_s.iter().position(|&x| x <= REACH_EPS);
    let t_end = t.last().copied().unwrap_or(0.0);
    let (mut sup_s, mut sup_z, mut sup_z_last, mut tv) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    if let Some(k0) = k_r {
        for k in k0..n_t {
            sup_s = sup_s.max(norm_s[k]);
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
    Ok(Comparison {
        loop_name: loop_name.to_string(),
        ts,
        discretisation: d,
        t_reach,
        sup_s,
        sup_z,
        sup_z_last,
        tv_per_s: tv / span,
        kappa_final: kappa_hat.last().copied(),
        trace: Trace {
            t,
            norm_s,
            kappa_hat,
        },
    })
}

/// The comparison of `base` (labelled `loop_name`): for each period of `periods` (in order),
/// the explicit then the implicit [`variant`], run and summarised.
pub fn compare(
    base: &Scenario,
    loop_name: &str,
    periods: &[f64],
) -> Result<Vec<Comparison>, DiscretisationError> {
    let mut rows = Vec::with_capacity(2 * periods.len());
    for &ts in periods {
        for (d, _) in DISCRETISATIONS {
            rows.push(run_variant(&variant(base, ts, d), loop_name)?);
        }
    }
    Ok(rows)
}

fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or_else(|| "—".to_string(), f)
}

/// The rows as a Markdown table (the columns of docs/theory.md's table).
pub fn markdown_table(rows: &[Comparison]) -> String {
    let mut t = String::from(
        "| loop | Ts (s) | discretisation | t_reach (s) | sup ‖s‖ | sup ‖z‖ | sup ‖z‖ last 1 s | TV(u)/s | κ̂(T) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(
            t,
            "| {} | {:e} | {} | {} | {:.3e} | {:.3e} | {:.3e} | {:.3e} | {} |",
            r.loop_name,
            r.ts,
            r.label(),
            opt(r.t_reach, |t| format!("{t:.4}")),
            r.sup_s,
            r.sup_z,
            r.sup_z_last,
            r.tv_per_s,
            opt(r.kappa_final, |k| format!("{k:.6}")),
        );
    }
    t
}

/// The rows as CSV (full precision; an empty cell for a missing value).
pub fn csv(rows: &[Comparison]) -> String {
    let mut t = String::from(
        "loop,ts,discretisation,t_reach,sup_s,sup_z,sup_z_last_1s,tv_u_per_s,kappa_hat_final\n",
    );
    let o = |x: Option<f64>| x.map_or_else(String::new, |v| format!("{v:e}"));
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:e}")
        } else {
            String::new()
        }
    };
    for r in rows {
        let _ = writeln!(
            t,
            "{},{:e},{},{},{},{},{},{},{}",
            r.loop_name,
            r.ts,
            r.label(),
            o(r.t_reach),
            f(r.sup_s),
            f(r.sup_z),
            f(r.sup_z_last),
            f(r.tv_per_s),
            o(r.kappa_final),
        );
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's Duffing loop, shortened, through the comparison: the variant is what it
    /// says, the explicit law at Ts = 1e-3 chatters more than the implicit one after reaching,
    /// and the numbers are those of a direct summary of the same record.
    #[test]
    fn variant_and_compare_on_a_short_duffing_loop() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/scenarios/duffing.toml");
        let mut base = crate::load(&path).unwrap();
        crate::override_t_final(&mut base, 1.5).unwrap();
        let v = variant(&base, 1e-3, Discretisation::Implicit);
        assert_eq!(v.simulation.mode, Mode::Sampled { ts: 1e-3 });
        assert_eq!(v.simulation.dt_out, 1e-3);
        assert!(matches!(v.integrator, IntegratorSpec::Rk4 { h } if (h - 1e-4).abs() < 1e-18));
        let rows = compare(&base, "duffing", &[1e-3]).unwrap();
        assert_eq!(rows.len(), 2);
        let (ex, im) = (&rows[0], &rows[1]);
        assert_eq!(ex.discretisation, Discretisation::Explicit);
        assert_eq!(im.discretisation, Discretisation::Implicit);
        for r in &rows {
            let tr = r.t_reach.expect("reaches within 1.5 s");
            assert!(tr > 0.0 && tr < 1.0, "{tr}");
            assert_eq!(r.trace.t.len(), 1501);
            // sup ‖s‖ after reaching from the trace
            let k0 = r.trace.t.iter().position(|&t| t == tr).unwrap();
            let sup = r.trace.norm_s[k0..].iter().copied().fold(0.0, f64::max);
            assert_eq!(sup, r.sup_s);
            assert_eq!(r.kappa_final, r.trace.kappa_hat.last().copied());
            assert!(r.kappa_final.unwrap() > 1.0);
        }
        assert!(
            im.tv_per_s < ex.tv_per_s,
            "implicit {} vs explicit {}",
            im.tv_per_s,
            ex.tv_per_s
        );
        let md = markdown_table(&rows);
        assert_eq!(md.lines().count(), 4);
        assert!(md.contains("| duffing | 1e-3 | implicit |"), "{md}");
        let c = csv(&rows);
        let line: Vec<&str> = c.lines().nth(2).unwrap().split(',').collect();
        assert_eq!(line.len(), 9);
        assert_eq!(line[2], "implicit");
        assert_eq!(line[8].parse::<f64>().unwrap(), im.kappa_final.unwrap());
    }
}
