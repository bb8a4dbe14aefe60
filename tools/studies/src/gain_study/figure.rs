//! figures/stable_region.png: κ1 against the sampling step h, log-log — for each set the lower
//! bound κ1_min(h) (solid, circles) and the upper bound κ1_max(h) (dashed, triangles) of the held
//! loop, the continuous-time κ1_min (thin horizontal line), the paper's κ1 = 1.99e11 (vermillion) and the
//! FMUs' sampled κ1 (black crosses); the window between the bounds is shaded.

use anyhow::{anyhow, Result};
use plotters::prelude::*;
use std::path::Path;

use lv_reference::gain_study::GainForm;

use super::Study;

use crate::plot::{palette, register_font, COMMAND, FONT};

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing stable_region.png: {e}")
}

fn color(i: usize) -> RGBColor {
    palette(i % 2)
}

/// Draws the figure into `path`.
pub fn stable_region(path: &Path, study: &Study) -> Result<()> {
    register_font()?;
    let paper_k1 = study.paper_kappa[0];
    let hs: Vec<f64> = study.steps.iter().flatten().copied().collect();
    let (h_lo, h_hi) = if hs.is_empty() {
        (1e-4, 5e-2)
    } else {
        (hs.iter().copied().fold(f64::INFINITY, f64::min), hs.iter().copied().fold(0.0, f64::max))
    };
    let (x0, x1) = (h_lo / 1.6, h_hi * 1.6);
    // Bounds per set: (h, min) and (h, max) of the main interval; continuous min.
    let mut lows: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut highs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cont: Vec<Option<f64>> = Vec::new();
    let mut all = vec![paper_k1];
    let law = study.paper_law();
    for &set in &study.sets {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for &h in &hs {
            if let Some(r) = study.region(set, Some(h), GainForm::Linear) {
                if let Some(i) = r.main_interval(GainForm::Linear.paper_gain(&law)) {
                    lo.push((h, i.min.passing));
                    hi.push((h, i.max.passing));
                }
            }
        }
        let c = study
            .region(set, None, GainForm::Linear)
            .and_then(|r| r.main_interval(GainForm::Linear.paper_gain(&law)))
            .map(|i| i.min.passing);
        all.extend(lo.iter().chain(&hi).map(|p| p.1));
        all.extend(c);
        lows.push(lo);
        highs.push(hi);
        cont.push(c);
    }
    all.extend(study.fmu_sampled.iter().map(|f| f.kappa_1));
    let y_lo = all.iter().copied().filter(|v| *v > 0.0).fold(f64::INFINITY, f64::min).min(1.0) / 5.0;
    let y_hi = paper_k1 * 20.0;

    let root = BitMapBackend::new(path, (1100, 750)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let title = format!(
        "Backstepping κ(y) = κ1·y: gains converging on all {} samples (seed {}), held Δc over h",
        study.samples, study.seed
    );
    let root = root.titled(&title, (FONT, 20)).map_err(err)?;
    let mut chart = ChartBuilder::on(&root)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d((x0..x1).log_scale(), (y_lo..y_hi).log_scale())
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("sampling step h, s")
        .y_desc("κ1")
        .label_style((FONT, 14))
        .y_label_formatter(&|v| format!("{v:.0e}"))
        .x_label_formatter(&|v| format!("{v:.0e}"))
        .draw()
        .map_err(err)?;
    let red = COMMAND;
    chart
        .draw_series(LineSeries::new(vec![(x0, paper_k1), (x1, paper_k1)], red.stroke_width(2)))
        .map_err(err)?
        .label(format!("paper's κ1 = {paper_k1:.2e} (continuous)"))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2)));
    for (k, &set) in study.sets.iter().enumerate() {
        let c = color(k);
        if !lows[k].is_empty() {
            // The stable window, shaded.
            let band: Vec<(f64, f64)> = lows[k].iter().chain(highs[k].iter().rev()).copied().collect();
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.12).filled()))).map_err(err)?;
            chart
                .draw_series(LineSeries::new(lows[k].clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(format!("{} held: κ1 min(h)", set.name()))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (20, 0)], c.stroke_width(2))
                        + Circle::new((10, 0), 4, c.filled())
                });
            chart.draw_series(lows[k].iter().map(|&p| Circle::new(p, 5, c.filled()))).map_err(err)?;
            chart
                .draw_series(DashedLineSeries::new(highs[k].clone(), 8, 6, c.stroke_width(2)))
                .map_err(err)?
                .label(format!("{} held: κ1 max(h)", set.name()))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (7, 0)], c.stroke_width(2))
                        + PathElement::new(vec![(13, 0), (20, 0)], c.stroke_width(2))
                        + TriangleMarker::new((10, 0), 5, c.filled())
                });
            chart.draw_series(highs[k].iter().map(|&p| TriangleMarker::new(p, 7, c.filled()))).map_err(err)?;
        }
        if let Some(v) = cont[k] {
            chart
                .draw_series(DashedLineSeries::new(vec![(x0, v), (x1, v)], 3, 5, c.stroke_width(1)))
                .map_err(err)?
                .label(format!("{} continuous: κ1 min = {v:.2e}", set.name()))
                .legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (3, 0)], c)
                        + PathElement::new(vec![(8, 0), (11, 0)], c)
                        + PathElement::new(vec![(16, 0), (19, 0)], c)
                });
        }
    }
    let fmu: Vec<(f64, f64)> = study.fmu_sampled.iter().map(|f| (f.h, f.kappa_1)).collect();
    if !fmu.is_empty() {
        chart
            .draw_series(LineSeries::new(fmu.clone(), BLACK.stroke_width(1)))
            .map_err(err)?
            .label("FMUs' sampled κ1 (design_sampled, margin 0.8)")
            .legend(|(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (20, 0)], BLACK)
                    + Cross::new((10, 0), 5, BLACK.stroke_width(2))
            });
        chart.draw_series(fmu.iter().map(|&p| Cross::new(p, 6, BLACK.stroke_width(2)))).map_err(err)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::MiddleRight)
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}
