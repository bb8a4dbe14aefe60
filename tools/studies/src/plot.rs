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

/// One panel: a y label (with its unit), its curves and horizontal reference lines
/// (y, legend label), drawn black dash-dotted (e.g. ±Δ̄).
pub struct Panel {
    pub y_label: String,
    pub series: Vec<Series>,
    pub limits: Vec<(f64, String)>,
}

/// The Okabe-Ito colour-blind-safe palette, less vermillion (kept for [`COMMAND`]).
const OKABE_ITO: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(240, 228, 66),
];

/// A qualitative colour-blind-safe palette (Okabe-Ito) for sample curves.
pub fn palette(i: usize) -> RGBColor {
    OKABE_ITO[i % OKABE_ITO.len()]
}

/// Okabe-Ito vermillion, for the guidance command (dashed, as in the paper) and highlights.
pub const COMMAND: RGBColor = RGBColor(213, 94, 0);

/// Black, for limit lines (Δ̄).
pub const LIMIT: RGBColor = RGBColor(0, 0, 0);

/// The paper's Δ̄ (the deflection limit) as figure text: the combining macron of "Δ̄" is drawn
/// beside the Δ, not over it, by the font rasteriser.
pub const DELTA_BAR: &str = "Δmax";

/// The points of `points` with x ≤ `x_max`, the segment crossing `x_max` cut there (so a sparse
/// output does not end a curve short of the axis' end).
fn clip(points: &[(f64, f64)], x_max: f64) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for &(x, y) in points.iter().filter(|p| p.1.is_finite()) {
        if x <= x_max {
            out.push((x, y));
            continue;
        }
        if let Some(&(x0, y0)) = out.last() {
            if x > x0 {
                out.push((x_max, y0 + (y - y0) * (x_max - x0) / (x - x0)));
            }
        }
        break;
    }
    out
}

/// A tick label for an axis spanning `span`: as many decimals as the tick spacing needs (so no
/// two ticks read the same), scientific notation for very small or very large numbers.
pub fn tick(v: f64, span: f64) -> String {
    // The tick spacing: span / 10 rounded up to 1, 2 or 5 × 10^k (as plotters places ticks).
    let raw = (span.abs() / 10.0).max(f64::MIN_POSITIVE);
    let e = 10f64.powf(raw.log10().floor());
    let m = raw / e;
    let step = e * if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    let decimals = (-step.log10().floor()).max(0.0);
    if v == 0.0 {
        "0".to_string()
    } else if decimals > 4.0 || v.abs() >= 1e5 {
        let digits = ((v.abs() / step).log10().ceil().max(1.0) as usize).min(6);
        format!("{v:.digits$e}")
    } else {
        format!("{v:.prec$}", prec = decimals as usize)
    }
}

/// A count-axis tick label: an integer, never "25.0".
pub fn count(v: f64) -> String {
    format!("{}", v.round() as i64)
}

/// A legend entry for a solid or dashed line of `color`.
fn legend_line(color: RGBColor, dashed: bool, x: i32, y: i32) -> PathElement<(i32, i32)> {
    let pts = if dashed { vec![(x, y), (x + 8, y)] } else { vec![(x, y), (x + 20, y)] };
    PathElement::new(pts, color.stroke_width(2))
}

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
    draw_zoomed(path, title, x_label, x_max, None, panels)
}

/// [`draw`], and with `zoom` = Some(t) each panel again on the right over the first t seconds
/// (the transient, which the full run squeezes into its first few per cent).
pub fn draw_zoomed(
    path: &Path,
    title: &str,
    x_label: &str,
    x_max: f64,
    zoom: Option<f64>,
    panels: &[Panel],
) -> anyhow::Result<()> {
    register_font()?;
    let ctx = || format!("cannot draw {}", path.display());
    let height = 300 * panels.len() as u32 + 60;
    let width = if zoom.is_some() { 1500 } else { 1000 };
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).with_context(ctx)?;
    let root = root.titled(title, (FONT, 22)).with_context(ctx)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, panel) in areas.iter().zip(panels) {
        match zoom {
            Some(z) => {
                let (full, near) = area.split_horizontally(880);
                draw_panel(&full, panel, x_label, x_max, true).with_context(ctx)?;
                let near = near.titled(&format!("first {z:.0} s"), (FONT, 15)).with_context(ctx)?;
                draw_panel(&near, panel, x_label, z.min(x_max), false).with_context(ctx)?;
            }
            None => draw_panel(area, panel, x_label, x_max, true).with_context(ctx)?,
        }
    }
    root.present().with_context(ctx)?;
    Ok(())
}

/// One panel over [0, `x_max`]; the legend (when `legend` and any label) on its right.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
    x_label: &str,
    x_max: f64,
    legend: bool,
) -> anyhow::Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow::anyhow!("{e}");
    let (mut y0, mut y1) = bounds(panel, x_max);
    for (y, _) in &panel.limits {
        let pad = 0.05 * (y1 - y0);
        (y0, y1) = (y0.min(y - pad), y1.max(y + pad));
    }
    let mut chart = ChartBuilder::on(area)
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, y0..y1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(panel.y_label.as_str())
        .x_label_formatter(&|v| tick(*v, x_max))
        .y_label_formatter(&|v| tick(*v, y1 - y0))
        .label_style((FONT, 14))
        .light_line_style(WHITE.mix(0.0))
        .draw()
        .map_err(err)?;
    let mut labelled = false;
    for s in &panel.series {
        let pts = clip(&s.points, x_max);
        let style = ShapeStyle::from(&s.color).stroke_width(if s.dashed { 2 } else { 1 });
        let drawn = if s.dashed {
            chart.draw_series(DashedLineSeries::new(pts, 8, 6, style)).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(err)?
        };
        if let (Some(l), true) = (&s.label, legend) {
            let (c, d) = (s.color, s.dashed);
            drawn.label(l.as_str()).legend(move |(x, y)| {
                EmptyElement::at((x, y)) + legend_line(c, d, 0, 0) + legend_line(c, d, if d { 12 } else { 0 }, 0)
            });
            labelled = true;
        }
    }
    for (i, (y, label)) in panel.limits.iter().enumerate() {
        let drawn = chart
            .draw_series(DashedLineSeries::new(vec![(0.0, *y), (x_max, *y)], 10, 4, LIMIT.stroke_width(1)))
            .map_err(err)?;
        if i == 0 && legend {
            drawn.label(label.as_str()).legend(|(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (10, 0)], LIMIT)
                    + PathElement::new(vec![(14, 0), (20, 0)], LIMIT)
            });
            labelled = true;
        }
    }
    if labelled {
        // Curves of these figures end high on the right (tracking) or settle mid-panel
        // (regulation); limit lines sit at the top and bottom.
        let at =
            if panel.limits.is_empty() { SeriesLabelPosition::LowerRight } else { SeriesLabelPosition::UpperRight };
        draw_legend(&mut chart, at)?;
    }
    Ok(())
}

/// The series' legend, boxed, at `pos`.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .position(pos)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 14))
        .draw()
        .map_err(|e| anyhow::anyhow!("{e}"))
}

/// A histogram of the finite `values` (40 bins) on `area`: x labelled `x_label` (with its unit),
/// y the count of samples on integer ticks; `marker` = (x, label) draws a vermillion vertical line (a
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
        .y_desc("samples (count)")
        .y_labels((top as usize + 1).min(10))
        .y_label_formatter(&|v| count(f64::from(*v)))
        .x_label_formatter(&|v| tick(*v, hi - lo))
        .label_style((FONT, 14))
        .draw()
        .map_err(err)?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x0 = lo + i as f64 * w;
            Rectangle::new([(x0, 0), (x0 + w, c)], palette(0).mix(0.85).filled())
        }))
        .map_err(err)?;
    if let Some((m, label)) = marker {
        chart
            .draw_series(LineSeries::new([(m, 0), (m, top)], COMMAND.stroke_width(3)))
            .map_err(err)?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], COMMAND.stroke_width(3)));
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The labels of ticks `step` apart over [0, span], as plotters places them.
    fn labels(span: f64, step: f64) -> Vec<String> {
        (0..=(span / step).floor() as usize).map(|k| tick(k as f64 * step, span)).collect()
    }

    #[test]
    fn tick_labels_never_repeat() {
        for (span, step) in [(2.2e-11, 5e-12), (7.0, 1.0), (0.2, 0.02), (575.0, 100.0), (0.0035, 5e-4), (2e5, 5e4)] {
            let l = labels(span, step);
            let mut d = l.clone();
            d.dedup();
            assert_eq!(d.len(), l.len(), "{l:?}");
        }
        assert_eq!(tick(160.0, 180.0), "160");
        assert_eq!(tick(0.0, 1.0), "0");
    }

    #[test]
    fn counts_are_integers() {
        assert_eq!(count(25.0), "25");
        assert_eq!(count(0.0), "0");
    }

    #[test]
    fn clip_cuts_the_crossing_segment() {
        assert_eq!(
            clip(&[(0.0, 0.0), (10.0, 1.0), (50.0, 5.0), (60.0, 6.0)], 40.0),
            vec![(0.0, 0.0), (10.0, 1.0), (40.0, 4.0)]
        );
    }
}
