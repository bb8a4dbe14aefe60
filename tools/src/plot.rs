//! PNG figures (plotters, bitmap backend): stacked panels sharing the time axis.
//!
//! Text is drawn with DejaVu Sans from the `dejavu` crate (plotters' `ab_glyph` feature), so
//! drawing needs no system font packages (fontconfig, freetype, fonts-dejavu).

use anyhow::Context;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

/// The font family every text of the figures uses (this module's, the Monte Carlo's and the
/// gain study's).
pub(crate) const FONT: &str = "sans-serif";

/// Registers DejaVu Sans as [`FONT`] (once per process).
pub(crate) fn register_font() -> anyhow::Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular()).is_ok());
    anyhow::ensure!(ok, "the embedded DejaVu Sans font could not be loaded");
    Ok(())
}

/// One curve.
pub struct Series {
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub dashed: bool,
    pub label: Option<String>,
}

/// One panel: a y label and its curves.
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
}

/// A qualitative palette for sample curves.
pub fn palette(i: usize) -> RGBColor {
    const P: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
        RGBColor(31, 31, 31),
    ];
    P[i % P.len()]
}

/// Red, for the guidance command (dashed, as in the paper).
pub const COMMAND: RGBColor = RGBColor(214, 39, 40);

fn bounds(panel: &Panel, x_max: f64) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in &panel.series {
        for &(x, y) in &s.points {
            if x <= x_max && y.is_finite() {
                lo = lo.min(y);
                hi = hi.max(y);
            }
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (-1.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draws `panels` stacked vertically into a PNG at `path`.
pub fn draw(path: &Path, title: &str, x_label: &str, x_max: f64, panels: &[Panel]) -> anyhow::Result<()> {
    register_font()?;
    let ctx = || format!("cannot draw {}", path.display());
    let height = 300 * panels.len() as u32 + 60;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).with_context(ctx)?;
    let root = root.titled(title, (FONT, 22)).with_context(ctx)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        let (y0, y1) = bounds(panel, x_max);
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..x_max, y0..y1)
            .with_context(ctx)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(panel.y_label.as_str())
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .with_context(ctx)?;
        let mut labelled = false;
        for s in &panel.series {
            let pts: Vec<(f64, f64)> = s.points.iter().copied().filter(|(x, y)| *x <= x_max && y.is_finite()).collect();
            let style = ShapeStyle::from(&s.color).stroke_width(if s.dashed { 2 } else { 1 });
            let drawn = if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 8, 6, style)).with_context(ctx)?
            } else {
                chart.draw_series(LineSeries::new(pts, style)).with_context(ctx)?
            };
            if let Some(l) = &s.label {
                let c = s.color;
                drawn.label(l.as_str()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
                labelled = true;
            }
        }
        if labelled {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .with_context(ctx)?;
        }
    }
    root.present().with_context(ctx)?;
    Ok(())
}

/// A histogram of the finite `values` (40 bins) on `area`: x labelled `x_label` (with its unit),
/// y the count of samples on integer ticks; `marker` = (x, label) draws a red vertical line (a
/// limit, e.g. Δ̄) with its label in the legend. Non-finite values are left out (the caller
/// counts them).
pub fn histogram<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    values: &[f64],
    x_label: &str,
    marker: Option<(f64, &str)>,
) -> anyhow::Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    let v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    let (mut lo, mut hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    if let Some((m, _)) = marker {
        (lo, hi) = (lo.min(m), hi.max(m));
    }
    let (lo, hi) = if lo.is_finite() && hi > lo {
        let pad = 0.02 * (hi - lo);
        (lo - pad, hi + pad)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    const BINS: usize = 40;
    let w = (hi - lo) / BINS as f64;
    let mut counts = [0u32; BINS];
    for x in &v {
        counts[(((x - lo) / w) as usize).min(BINS - 1)] += 1;
    }
    let max = counts.iter().copied().max().unwrap_or(0);
    let top = max + (max / 20).max(1);
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(lo..hi, 0u32..top)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("samples")
        .y_labels((top as usize + 1).min(10))
        .label_style((FONT, 14))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + i as f64 * w;
            Rectangle::new([(x0, 0), (x0 + w, c)], RGBColor(31, 119, 180).filled())
        }))
        .map_err(err)?;
    if let Some((m, label)) = marker {
        chart
            .draw_series(LineSeries::new([(m, 0), (m, top)], COMMAND.stroke_width(2)))
            .map_err(err)?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], COMMAND.stroke_width(2)));
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .label_font((FONT, 14))
            .draw()
            .map_err(err)?;
    }
    Ok(())
}
