//! Figures and table files of the explicit vs implicit discretisation comparison
//! ([`smc_scenario::discretisation`]), shared by `smc paper` and the `discretisation` example.

use std::path::Path;

use smc_scenario::discretisation::{self as disc, Comparison};
use smc_scenario::spec::Discretisation;

use crate::output;
use crate::plot::{Figure, Panel, Series};

/// ‖s‖ and κ̂ over time of one loop at one sample period, explicit and implicit law (the rows
/// of `rows` at that period, in their order; the figures `discretisation_{duffing,lorenz}` of
/// docs/figures at Ts = 1 ms).
pub fn trace_figure(loop_name: &str, ts: f64, rows: &[&Comparison]) -> Figure {
    let mut s_series = Vec::new();
    let mut k_series = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let label = row.label();
        s_series.push(Series {
            name: format!("{label}: log10 ‖s‖"),
            x: row.trace.t.clone(),
            y: row
                .trace
                .norm_s
                .iter()
                .map(|x| x.max(1e-16).log10())
                .collect(),
            color: i,
            width: 1,
        });
        k_series.push(Series {
            name: format!("{label}: κ̂"),
            x: row.trace.t.clone(),
            y: row.trace.kappa_hat.clone(),
            color: i,
            width: 2,
        });
    }
    let period = if ts == 1e-3 {
        "1 ms".to_string()
    } else {
        format!("{ts:e} s")
    };
    Figure::new(
        format!("{loop_name}: sampled Ts = {period}, explicit vs implicit law (eq. 26–28)"),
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
    )
}

/// One panel of the Ts sweep: title, y label and the value of a row.
type Quantity<'a> = (&'a str, &'a str, &'a dyn Fn(&Comparison) -> f64);

/// The Ts sweep: the four table quantities against log10 Ts, one curve per loop and
/// discretisation (explicit solid and thin, implicit thick, one colour per loop). A quantity
/// that is not defined for a row (never reached) is left out of its curve.
pub fn ts_sweep_figure(rows: &[Comparison]) -> Figure {
    let mut loops: Vec<&str> = Vec::new();
    for r in rows {
        if !loops.contains(&r.loop_name.as_str()) {
            loops.push(&r.loop_name);
        }
    }
    let log = |x: f64| if x > 0.0 { x.log10() } else { f64::NAN };
    let quantities: [Quantity<'_>; 4] = [
        (
            "sup ‖s‖ after reaching",
            "log10 sup ‖s‖",
            &|r: &Comparison| log(r.sup_s),
        ),
        (
            "sup ‖z‖ after reaching",
            "log10 sup ‖z‖",
            &|r: &Comparison| log(r.sup_z),
        ),
        (
            "total variation of u per second after reaching",
            "log10 TV(u)/s",
            &|r: &Comparison| log(r.tv_per_s),
        ),
        (
            "final adaptive gain κ-hat(T) (eq. 28)",
            "κ-hat(T)",
            &|r: &Comparison| r.kappa_final.unwrap_or(f64::NAN),
        ),
    ];
    let panels = quantities
        .iter()
        .map(|(caption, y_label, get)| {
            let mut series = Vec::new();
            for (li, name) in loops.iter().enumerate() {
                for (d, label) in disc::DISCRETISATIONS {
                    let pts: Vec<&Comparison> = rows
                        .iter()
                        .filter(|r| r.loop_name == *name && r.discretisation == d)
                        .collect();
                    series.push(Series {
                        name: format!("{name}, {label}"),
                        x: pts.iter().map(|r| r.ts.log10()).collect(),
                        y: pts.iter().map(|r| get(r)).collect(),
                        color: 2 * li + usize::from(d == Discretisation::Implicit),
                        width: if d == Discretisation::Implicit { 3 } else { 2 },
                    });
                }
            }
            // head room above the curves for the legend
            let (lo, hi) = series
                .iter()
                .flat_map(|s| s.y.iter().copied())
                .filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                });
            let span = if hi > lo { hi - lo } else { 1.0 };
            Panel {
                caption: (*caption).to_string(),
                x_label: "log10 Ts (s)".into(),
                y_label: (*y_label).to_string(),
                series,
                // a handful of points per curve: drawn as they are, not thinned
                x_is_time: false,
                y_range: lo
                    .is_finite()
                    .then_some((lo - 0.05 * span, hi + 0.75 * span)),
                markers: Vec::new(),
            }
        })
        .collect();
    let mut f = Figure::new(
        "Sampled law (eq. 26–28): explicit vs implicit over the sample period Ts",
        panels,
    );
    f.size = (1000, 1340);
    f
}

/// Writes the comparison as `stem.csv` and `stem.md` ([`disc::csv`], [`disc::markdown_table`]).
pub fn write_tables(stem: &Path, rows: &[Comparison]) -> anyhow::Result<()> {
    output::write_text(&stem.with_extension("csv"), &disc::csv(rows))?;
    output::write_text(&stem.with_extension("md"), &disc::markdown_table(rows))?;
    Ok(())
}
