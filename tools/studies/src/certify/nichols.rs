//! figures/nichols.png: the open loop L of the held loop broken at Δc ([`super::margins`]) at the
//! four corners of the box, gain (dB) against phase (deg, unwrapped from the lowest frequency),
//! Gauss-Seidel solid and one step late dashed, with the exclusion region of R8's defaults
//! around every critical point (−180 + 360·k deg, 0 dB): |gain| < 6 dB and |phase + 180| < 30 deg.

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

use lv_reference::design::margins::response;

use super::margins::MarginGrid;
use crate::plot::{palette, register_font, FONT};

/// The gain axis, dB (the low-frequency gain of the double integrator is far above it).
const DB_RANGE: (f64, f64) = (-40.0, 40.0);

/// A curve's legend, whether Δc is one step late, its (phase, gain) points.
type Curve = (String, bool, Vec<(f64, f64)>);

/// (phase deg, gain dB) along the sweep, the phase unwrapped.
fn curve(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut prev: Option<f64> = None;
    for (_, l) in response(g, tau, h, k, late, 1500) {
        let mut p = l.arg().to_degrees();
        if let Some(q) = prev {
            p += 360.0 * ((q - p) / 360.0).round();
        } else if p > 0.0 {
            p -= 360.0;
        }
        prev = Some(p);
        let db = 20.0 * l.norm().log10();
        if db.is_finite() {
            out.push((p, db));
        }
    }
    out
}

pub fn draw(path: &Path, m: &MarginGrid, h: f64, gm_db: f64, pm_deg: f64) -> Result<()> {
    register_font()?;
    fn err<E: std::error::Error + Send + Sync>(e: DrawingAreaErrorKind<E>) -> anyhow::Error {
        anyhow::anyhow!("{e}")
    }
    let ctx = || format!("drawing {}", path.display());
    let corners: Vec<(f64, f64)> = m.corners().iter().map(|p| (p.g, p.tau_a)).collect();
    let curves: Vec<Curve> = corners
        .iter()
        .flat_map(|&(g, t)| {
            [false, true].map(|late| {
                let name = format!("G = {g:.3}, τa = {t:.3}{}", if late { ", late" } else { "" });
                (name, late, curve(g, t, h, m.k, late))
            })
        })
        .collect();
    let inside = |&(_, db): &(f64, f64)| (DB_RANGE.0..=DB_RANGE.1).contains(&db);
    let (mut x0, mut x1) = (-270.0f64, -90.0f64);
    for (_, _, c) in &curves {
        for p in c.iter().filter(|p| inside(p)) {
            (x0, x1) = (x0.min(p.0), x1.max(p.0));
        }
    }
    let (x0, x1) = (x0.max(-1080.0) - 10.0, x1.min(360.0) + 10.0);
    let root = BitMapBackend::new(path, (1100, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(err).with_context(ctx)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("Nichols chart of the held loop broken at Δc (corners of the box)", (FONT, 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, DB_RANGE.0..DB_RANGE.1)
        .map_err(err)
        .with_context(ctx)?;
    chart
        .configure_mesh()
        .x_desc("open-loop phase (deg)")
        .y_desc("open-loop gain (dB)")
        .label_style((FONT, 14))
        .draw()
        .map_err(err)
        .with_context(ctx)?;
    let mut crit = -180.0 + 360.0 * ((x0 + 180.0) / 360.0).floor();
    let mut first = true;
    while crit <= x1 {
        let region =
            Rectangle::new([(crit - pm_deg, -gm_db), (crit + pm_deg, gm_db)], RGBColor(230, 80, 80).mix(0.25).filled());
        let s = chart.draw_series(std::iter::once(region)).map_err(err).with_context(ctx)?;
        if first {
            s.label(format!("excluded: |gain| < {gm_db} dB, |phase + 180| < {pm_deg} deg")).legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 15, y + 5)], RGBColor(230, 80, 80).mix(0.4).filled())
            });
            first = false;
        }
        crit += 360.0;
    }
    for (i, (name, late, c)) in curves.iter().enumerate() {
        let color = palette(i / 2);
        let pts: Vec<(f64, f64)> = c.iter().copied().filter(inside).collect();
        let style = color.stroke_width(2);
        let s = if *late {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, style)).map_err(err).with_context(ctx)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(err).with_context(ctx)?
        };
        s.label(name.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)
        .with_context(ctx)?;
    root.present().map_err(err).with_context(ctx)
}
