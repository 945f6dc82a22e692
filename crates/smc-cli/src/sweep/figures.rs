//! Sweep figures: `histograms.{svg,png}` (convergence time, max |u|, chattering, final κ̂) and
//! `scatter.{svg,png}` (convergence time against each drawn parameter; failed runs as red
//! crosses on the top edge). Drawn with plotters and the crate's embedded DejaVu Sans.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::plot::{ensure_font, tick_label, PlotError, FAMILY};

use smc_scenario::sweep::{Columns, RunRow};

/// Bin counts of `v` over `[lo, hi]` in `bins` equal bins.
pub fn histogram(v: &[f64], bins: usize) -> (f64, f64, Vec<u64>) {
    let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let bins = bins.max(1);
    let mut counts = vec![0u64; bins];
    if !(lo <= hi) {
        return (0.0, 1.0, counts);
    }
    let (lo, hi) = if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        (lo - 0.5 * lo.abs().max(1e-3), hi + 0.5 * hi.abs().max(1e-3))
    } else {
        (lo, hi)
    };
    for &x in v {
        let k = (((x - lo) / (hi - lo)) * bins as f64).floor() as usize;
        counts[k.min(bins - 1)] += 1;
    }
    (lo, hi, counts)
}

fn err(p: &Path) -> impl Fn(String) -> PlotError + '_ {
    move |message| PlotError {
        file: p.display().to_string(),
        message,
    }
}

type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type PngArea<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

fn render(
    stem: &Path,
    size: (u32, u32),
    draw: &dyn Fn(&SvgArea<'_>) -> Result<(), String>,
    draw_png: &dyn Fn(&PngArea<'_>) -> Result<(), String>,
) -> Result<(), PlotError> {
    ensure_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        draw(&root).map_err(err(&svg))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(err(&svg))?;
    }
    {
        let root = BitMapBackend::new(&png, size).into_drawing_area();
        draw_png(&root).map_err(err(&png))?;
        root.present()
            .map_err(|e| e.to_string())
            .map_err(err(&png))?;
    }
    Ok(())
}

struct Hist {
    label: String,
    values: Vec<f64>,
}

fn draw_hists<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    hists: &[Hist],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let body = root.titled(title, (FAMILY, 24).into_font()).map_err(s)?;
    let cells = body.split_evenly((hists.len().div_ceil(2).max(1), 2));
    for (area, h) in cells.iter().zip(hists) {
        let (lo, hi, counts) = histogram(&h.values, 30);
        let ymax = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.1;
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .caption(
                format!("{} (n = {})", h.label, h.values.len()),
                (FAMILY, 18).into_font(),
            )
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(lo..hi, 0.0..ymax)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc(h.label.as_str())
            .y_desc("runs")
            .label_style((FAMILY, 13).into_font())
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .draw()
            .map_err(s)?;
        let w = (hi - lo) / counts.len() as f64;
        chart
            .draw_series(counts.iter().enumerate().map(|(k, &c)| {
                let x0 = lo + k as f64 * w;
                Rectangle::new(
                    [(x0, 0.0), (x0 + w, c as f64)],
                    RGBColor(31, 119, 180).mix(0.8).filled(),
                )
            }))
            .map_err(s)?;
    }
    Ok(())
}

struct Scatter {
    label: String,
    ok: Vec<(f64, f64)>,
    failed: Vec<f64>,
}

fn draw_scatter<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Scatter],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let body = root.titled(title, (FAMILY, 24).into_font()).map_err(s)?;
    let cells = body.split_evenly((panels.len().div_ceil(2).max(1), 2));
    for (area, p) in cells.iter().zip(panels) {
        let xs = p.ok.iter().map(|q| q.0).chain(p.failed.iter().copied());
        let (xlo, xhi) = span(xs);
        let (ylo, yhi) = span(p.ok.iter().map(|q| q.1));
        let ytop = yhi + 0.08 * (yhi - ylo);
        let mut chart = ChartBuilder::on(area)
            .margin(12)
            .caption(
                format!("{} ({} ok, {} failed)", p.label, p.ok.len(), p.failed.len()),
                (FAMILY, 18).into_font(),
            )
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(xlo..xhi, ylo..ytop)
            .map_err(s)?;
        chart
            .configure_mesh()
            .x_desc(p.label.as_str())
            .y_desc("convergence time (s)")
            .label_style((FAMILY, 13).into_font())
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .draw()
            .map_err(s)?;
        chart
            .draw_series(
                p.ok.iter()
                    .map(|&(x, y)| Circle::new((x, y), 2, RGBColor(31, 119, 180).filled())),
            )
            .map_err(s)?;
        chart
            .draw_series(
                p.failed
                    .iter()
                    .map(|&x| Cross::new((x, ytop), 4, RGBColor(200, 20, 20))),
            )
            .map_err(s)?;
    }
    Ok(())
}

fn span(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if !(lo <= hi) {
        return (0.0, 1.0);
    }
    if hi - lo <= 1e-12 * (1.0 + lo.abs()) {
        let d = 0.5 * lo.abs().max(1e-3);
        return (lo - d, hi + d);
    }
    let pad = 0.03 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Writes `histograms.{svg,png}` and `scatter.{svg,png}` into `dir`.
pub fn write_figures(
    dir: &Path,
    title: &str,
    cols: &Columns,
    rows: &[RunRow],
) -> Result<(), PlotError> {
    let metric = |name: &str, pick: &dyn Fn(&RunRow) -> bool| -> Vec<f64> {
        cols.metric(name).map_or_else(Vec::new, |c| {
            rows.iter()
                .filter(|r| pick(r))
                .filter_map(|r| r.metrics[c])
                .filter(|x| x.is_finite())
                .collect()
        })
    };
    let completed = |r: &RunRow| cols.metric("completed").and_then(|c| r.metrics[c]) == Some(1.0);
    let mut hists = vec![
        Hist {
            label: "convergence time (s)".into(),
            values: metric("convergence_time", &|r| r.success),
        },
        Hist {
            label: "max |u|".into(),
            values: metric("max_abs_u", &completed),
        },
        Hist {
            label: "total variation of u (chattering)".into(),
            values: metric("total_variation_u", &completed),
        },
    ];
    let kappa = metric("final_kappa_hat", &completed);
    if !kappa.is_empty() {
        hists.push(Hist {
            label: "final κ̂".into(),
            values: kappa,
        });
    }
    let size = (1100, 60 + 380 * hists.len().div_ceil(2) as u32);
    let t = format!("{title}: distributions over {} runs", rows.len());
    render(
        &dir.join("histograms"),
        size,
        &|a| draw_hists(a, &t, &hists),
        &|a| draw_hists(a, &t, &hists),
    )?;

    let conv = cols.metric("convergence_time");
    let panels: Vec<Scatter> = cols
        .drawn
        .iter()
        .enumerate()
        .take(8)
        .map(|(j, name)| Scatter {
            label: name.clone(),
            ok: rows
                .iter()
                .filter(|r| r.success)
                .filter_map(|r| conv.and_then(|c| r.metrics[c]).map(|y| (r.drawn[j], y)))
                .collect(),
            failed: rows
                .iter()
                .filter(|r| !r.success)
                .map(|r| r.drawn[j])
                .collect(),
        })
        .collect();
    if !panels.is_empty() {
        let size = (1100, 60 + 340 * panels.len().div_ceil(2) as u32);
        let t = format!("{title}: convergence time against the drawn parameters");
        render(
            &dir.join("scatter"),
            size,
            &|a| draw_scatter(a, &t, &panels),
            &|a| draw_scatter(a, &t, &panels),
        )?;
    }
    Ok(())
}
