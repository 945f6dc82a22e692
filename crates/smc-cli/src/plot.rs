//! Figures (SVG and PNG) with plotters, using the embedded DejaVu Sans font (no system fonts).
//!
//! A [`Figure`] is a column of [`Panel`]s, each a set of line [`Series`] with labelled axes and
//! a legend. [`render`] writes `STEM.svg` and `STEM.png`. Long time series are thinned per
//! pixel column with a min/max envelope, so chattering stays visible at any zoom.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The embedded font (DejaVu Sans 2.37, Bitstream Vera license: `assets/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
/// The font family every figure uses (the embedded font is registered under it).
pub(crate) const FAMILY: &str = "sans-serif";

/// An axis tick label: plotters' default for `f64` axes (shortest decimal within 1e-5, at least
/// one decimal), except that a tick at a tiny negative value, which plotters prints as "-0.0",
/// prints as "0.0".
pub(crate) fn tick_label(v: &f64) -> String {
    let s = plotters::data::float::FloatPrettyPrinter {
        allow_scientific: false,
        min_decimal: 1,
        max_decimal: 5,
    }
    .print(*v);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

/// Registers the embedded font under the family the figures use (once per process). Shared
/// with `crate::sweep::figures`, so the binary embeds the font once.
pub(crate) fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file shipped with the crate; failure is impossible
        // short of a corrupted checkout, in which case text is simply not drawn.
        let _ = register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

/// One curve.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Index into the colour palette.
    pub color: usize,
    /// Line width in pixels.
    pub width: u32,
}

/// One set of axes.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Axis caption above the panel (may be empty).
    pub caption: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// `true` when x is time (series are thinned by min/max envelope); `false` for phase
    /// portraits (thinned by stride).
    pub x_is_time: bool,
    /// Fixed vertical range (a zoom); `None` = fit the data. Curves are clipped to it.
    pub y_range: Option<(f64, f64)>,
    /// Vertical lines at event times (e.g. reaching, entering and leaving the sliding motion);
    /// empty for most figures, which then render exactly as without the field.
    pub markers: Vec<Marker>,
}

/// A vertical line across a panel at `x`, with a legend entry per distinct name.
#[derive(Clone, Debug)]
pub struct Marker {
    /// Abscissa (s).
    pub x: f64,
    /// Legend entry (shared by markers of the same kind).
    pub name: String,
    /// Index into the colour palette.
    pub color: usize,
}

/// A column of panels with a title.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title at the top.
    pub title: String,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Size in pixels (width, height).
    pub size: (u32, u32),
}

impl Figure {
    /// A figure sized for `panels` panels (width 1000, 320 px per panel plus the title).
    pub fn new(title: impl Into<String>, panels: Vec<Panel>) -> Self {
        let h = 60 + 320 * panels.len().max(1) as u32;
        Self {
            title: title.into(),
            panels,
            size: (1000, h),
        }
    }
}

/// Palette: the paper's law first (dark red), then well-separated colours.
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(200, 20, 20),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(90, 90, 90),
];

/// Errors of figure rendering (plotters' backend errors, flattened to text).
#[derive(Debug, thiserror::Error)]
#[error("figure {file}: {message}")]
pub struct PlotError {
    /// The file being written.
    pub file: String,
    /// What went wrong.
    pub message: String,
}

/// Writes `stem.svg` and `stem.png`.
pub fn render(stem: &Path, fig: &Figure) -> Result<(), PlotError> {
    ensure_font();
    let svg = stem.with_extension("svg");
    let png = stem.with_extension("png");
    let e = |p: &Path| {
        let file = p.display().to_string();
        move |message: String| PlotError {
            file: file.clone(),
            message,
        }
    };
    {
        let root = SVGBackend::new(&svg, fig.size).into_drawing_area();
        draw(&root, fig, false).map_err(e(&svg))?;
        root.present().map_err(|x| x.to_string()).map_err(e(&svg))?;
    }
    {
        let root = BitMapBackend::new(&png, fig.size).into_drawing_area();
        draw(&root, fig, true).map_err(e(&png))?;
        root.present().map_err(|x| x.to_string()).map_err(e(&png))?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    fig: &Figure,
    bitmap: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(s)?;
    let body = root
        .titled(&fig.title, (FAMILY, 26).into_font())
        .map_err(s)?;
    let areas = body.split_evenly((fig.panels.len().max(1), 1));
    let width = fig.size.0 as usize;
    for (area, panel) in areas.iter().zip(&fig.panels) {
        draw_panel(area, panel, width, bitmap)?;
    }
    Ok(())
}

fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    (lo <= hi).then_some((lo, hi))
}

fn padded(r: Option<(f64, f64)>, pad: f64) -> (f64, f64) {
    let (lo, hi) = r.unwrap_or((-1.0, 1.0));
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + lo.abs().max(hi.abs())) {
        let d = 0.5 * lo.abs().max(1e-3);
        return (lo - d, hi + d);
    }
    (lo - pad * span, hi + pad * span)
}

/// Thins a time series to at most `2·buckets` points, keeping each bucket's min and max in
/// time order (the envelope a plot of every point would show).
pub fn envelope(x: &[f64], y: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= 2 * buckets || buckets == 0 {
        return x.iter().zip(y).map(|(&a, &b)| (a, b)).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    let per = n.div_ceil(buckets);
    for start in (0..n).step_by(per) {
        let end = (start + per).min(n);
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if b != a {
            out.push((x[b], y[b]));
        }
    }
    if let (Some(&lx), Some(&ly)) = (x.get(n - 1), y.get(n - 1)) {
        out.push((lx, ly));
    }
    out
}

/// Clips a polyline to the band `lo ≤ y ≤ hi`: the pieces inside, with the crossing points
/// interpolated (so a zoomed panel shows gaps, not curves flattened along its edge).
pub fn clip_polyline(pts: &[(f64, f64)], lo: f64, hi: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let inside = |y: f64| y >= lo && y <= hi;
    if pts.len() == 1 && inside(pts[0].1) {
        return vec![pts.to_vec()];
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dy = b.1 - a.1;
        let (t0, t1) = if dy == 0.0 {
            if inside(a.1) {
                (0.0, 1.0)
            } else {
                (1.0, 0.0)
            }
        } else {
            let ta = (lo - a.1) / dy;
            let tb = (hi - a.1) / dy;
            (ta.min(tb).max(0.0), ta.max(tb).min(1.0))
        };
        if t0 > t1 {
            if !cur.is_empty() {
                out.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let at = |t: f64| {
            if t <= 0.0 {
                a
            } else if t >= 1.0 {
                b
            } else {
                (a.0 + t * (b.0 - a.0), a.1 + t * dy)
            }
        };
        if t0 > 0.0 && !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
        if cur.is_empty() {
            cur.push(at(t0));
        }
        cur.push(at(t1));
        if t1 < 1.0 {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &Panel,
    width: usize,
    bitmap: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let s = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let xr = padded(
        finite_range(p.series.iter().flat_map(|s| s.x.iter().copied())),
        if p.x_is_time { 0.0 } else { 0.05 },
    );
    let yr = match p.y_range {
        Some((lo, hi)) if lo.is_finite() && hi.is_finite() && lo < hi => (lo, hi),
        _ => padded(
            finite_range(p.series.iter().flat_map(|s| s.y.iter().copied())),
            0.05,
        ),
    };
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .caption(&p.caption, (FAMILY, 20).into_font())
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(s)?;
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .label_style((FAMILY, 15).into_font())
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .axis_desc_style((FAMILY, 17).into_font())
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(s)?;
    // Legend entries in series order (the paper's law first), as empty series; then the curves
    // in reverse so the first series ends up on top.
    for ser in &p.series {
        let color = PALETTE[ser.color % PALETTE.len()];
        let w = ser.width.max(2);
        chart
            .draw_series(std::iter::empty::<PathElement<(f64, f64)>>())
            .map_err(s)?
            .label(ser.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(
                    vec![(x, y), (x + 24, y)],
                    ShapeStyle {
                        color: color.to_rgba(),
                        filled: false,
                        stroke_width: w,
                    },
                )
            });
    }
    // Curves: the busiest (largest total variation, e.g. a chattering input) at the bottom so
    // it cannot hide the others; ties keep the first series on top.
    let tv = |y: &[f64]| -> f64 {
        y.windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .filter(|d| d.is_finite())
            .sum()
    };
    let mut order: Vec<(usize, f64)> = p
        .series
        .iter()
        .enumerate()
        .map(|(i, ser)| (i, tv(&ser.y)))
        .collect();
    order.sort_by(|a, b| b.1.total_cmp(&a.1).then(b.0.cmp(&a.0)));
    for ser in order.iter().map(|&(i, _)| &p.series[i]) {
        let color = PALETTE[ser.color % PALETTE.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: ser.width.max(1),
        };
        let pts: Vec<(f64, f64)> = if p.x_is_time {
            envelope(&ser.x, &ser.y, width)
        } else {
            let stride = (ser.x.len() / 20_000).max(1);
            ser.x
                .iter()
                .zip(&ser.y)
                .step_by(stride)
                .map(|(&a, &b)| (a, b))
                .collect()
        };
        let pts: Vec<(f64, f64)> = pts
            .into_iter()
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect();
        let pieces = match p.y_range {
            Some(_) => clip_polyline(&pts, yr.0, yr.1),
            None => vec![pts],
        };
        for piece in pieces {
            if bitmap && style.stroke_width > 1 {
                // The bitmap backend joins wide polylines with unbounded miters: at the sharp
                // reversals of a chattering signal they shoot across the image. Separate
                // segments have no joins.
                chart
                    .draw_series(
                        piece
                            .windows(2)
                            .map(|w| PathElement::new(vec![w[0], w[1]], style)),
                    )
                    .map_err(s)?;
            } else {
                chart
                    .draw_series(LineSeries::new(piece, style))
                    .map_err(s)?;
            }
        }
    }
    let mut named: Vec<&str> = Vec::new();
    for mk in p.markers.iter().filter(|mk| mk.x.is_finite()) {
        let style = ShapeStyle {
            color: PALETTE[mk.color % PALETTE.len()].to_rgba(),
            filled: false,
            stroke_width: 1,
        };
        let line = chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(mk.x, yr.0), (mk.x, yr.1)],
                style,
            )))
            .map_err(s)?;
        if !named.contains(&mk.name.as_str()) {
            named.push(&mk.name);
            line.label(mk.name.clone()).legend(move |(x, y)| {
                PathElement::new(vec![(x + 12, y - 7), (x + 12, y + 7)], style)
            });
        }
    }
    if p.series.iter().any(|s| !s.name.is_empty()) || !named.is_empty() {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(150, 150, 150))
            .label_font((FAMILY, 15).into_font())
            .draw()
            .map_err(s)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_have_no_negative_zero() {
        // What plotters' own f64 formatter makes of a tick computed as a tiny negative number.
        let plotters_default = plotters::data::float::FloatPrettyPrinter {
            allow_scientific: false,
            min_decimal: 1,
            max_decimal: 5,
        };
        assert_eq!(plotters_default.print(-1e-17), "-0.0");
        for z in [-1e-17, -0.0, 0.0, -4e-6] {
            assert_eq!(tick_label(&z), "0.0", "{z:e}");
        }
        assert_eq!(tick_label(&-0.5), "-0.5");
        assert_eq!(tick_label(&-2.0), "-2.0");
        assert_eq!(tick_label(&0.25), "0.25");
        assert_eq!(tick_label(&-1e-4), "-0.0001");
        assert_eq!(tick_label(&10.0), "10.0");
    }

    #[test]
    fn envelope_keeps_extremes_and_order() {
        let x: Vec<f64> = (0..10_000).map(|i| i as f64).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|&t| {
                if t as usize == 5_003 {
                    9.0
                } else {
                    (t * 0.01).sin()
                }
            })
            .collect();
        let e = envelope(&x, &y, 100);
        assert!(e.len() <= 202);
        assert!(e.iter().any(|&(a, b)| a == 5_003.0 && b == 9.0));
        assert!(e.windows(2).all(|w| w[0].0 <= w[1].0));
        assert_eq!(
            e.last().copied(),
            Some((9_999.0, (9_999.0f64 * 0.01).sin()))
        );
    }

    #[test]
    fn clipping_splits_at_the_band_and_interpolates_crossings() {
        // 0 → 2 → 0 with band [−1, 1]: two pieces, crossing y = 1 at x = 0.5 and x = 1.5.
        let pts = [(0.0, 0.0), (1.0, 2.0), (2.0, 0.0)];
        let p = clip_polyline(&pts, -1.0, 1.0);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0], vec![(0.0, 0.0), (0.5, 1.0)]);
        assert_eq!(p[1], vec![(1.5, 1.0), (2.0, 0.0)]);
        // Entirely inside: one piece, unchanged.
        let q = [(0.0, 0.1), (1.0, -0.2), (2.0, 0.3)];
        assert_eq!(clip_polyline(&q, -1.0, 1.0), vec![q.to_vec()]);
        // Entirely outside: nothing.
        assert!(clip_polyline(&[(0.0, 5.0), (1.0, 6.0)], -1.0, 1.0).is_empty());
    }

    #[test]
    fn renders_svg_and_png() {
        let dir = std::env::temp_dir().join(format!("smc-cli-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let fig = Figure::new(
            "test",
            vec![Panel {
                caption: "sine".into(),
                x_label: "time t (s)".into(),
                y_label: "z1".into(),
                series: vec![Series {
                    name: "sin".into(),
                    x: t.clone(),
                    y: t.iter().map(|v| v.sin()).collect(),
                    color: 0,
                    width: 2,
                }],
                x_is_time: true,
                y_range: None,
                markers: Vec::new(),
            }],
        );
        render(&dir.join("fig"), &fig).unwrap();
        let png = std::fs::read(dir.join("fig.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(dir.join("fig.svg")).unwrap();
        assert!(svg.contains("<svg") && svg.contains("time t (s)"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
