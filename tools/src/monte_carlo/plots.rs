//! figures/histograms.png (one histogram per metric) and figures/worst_scatter.png (every
//! sample over the box, the worst ones and the non-converged ones marked).

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

use super::csv::Row;
use super::summary::{worst_rows, Summary, METRICS};
use super::Setup;

use crate::plot::{histogram, register_font, FONT};

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("{e}")
}

/// Unit and scale for a metric (angles in deg).
fn scaled(k: usize, x: f64) -> f64 {
    if k == 0 {
        x
    } else {
        x.to_degrees()
    }
}

pub fn draw(dir: &Path, setup: &Setup, rows: &[Row], names: &[&str], s: &Summary) -> Result<()> {
    register_font()?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    histograms(&dir.join("histograms.png"), rows, s).with_context(|| format!("drawing {}", dir.display()))?;
    scatter(&dir.join("worst_scatter.png"), setup, rows, names).with_context(|| format!("drawing {}", dir.display()))
}

fn histograms(path: &Path, rows: &[Row], s: &Summary) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let title = format!(
        "{} {} ({} engine, {} gains): {}/{} converged",
        s.set, s.autopilot, s.engine, s.gains, s.converged, s.samples
    );
    let root = root.titled(&title, (FONT, 22)).map_err(err)?;
    let labels = ["settling time, s", "overshoot, deg", "max |delta|, deg", "final |theta - theta_c|, deg"];
    for (k, area) in root.split_evenly((2, 2)).iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| scaled(k, r.metric(k))).collect();
        histogram(area, &v, labels[k], None)?;
        let _ = METRICS[k];
    }
    root.present().map_err(err)?;
    Ok(())
}

fn scatter(path: &Path, setup: &Setup, rows: &[Row], names: &[&str]) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let root = root
        .titled(
            &format!("{}: samples (grey), 20 longest settling times (red), not converged (black)", setup.set.name()),
            (FONT, 20),
        )
        .map_err(err)?;
    let worst: Vec<usize> = worst_rows(rows, 0, 20).iter().map(|r| r.index).collect();
    let pairs: Vec<(usize, usize)> = if names.len() >= 4 { vec![(0, 1), (2, 3)] } else { vec![(0, 1), (0, 2)] };
    for (area, &(i, j)) in root.split_evenly((1, 2)).iter().zip(&pairs) {
        let range = |k: usize| {
            let (lo, hi) = rows
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| (a.min(r.params[k]), b.max(r.params[k])));
            if lo.is_finite() && hi > lo {
                let pad = 0.02 * (hi - lo);
                (lo - pad)..(hi + pad)
            } else {
                (lo - 1.0)..(lo + 1.0)
            }
        };
        let mut chart = ChartBuilder::on(area)
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(range(i), range(j))
            .map_err(err)?;
        chart.configure_mesh().x_desc(names[i]).y_desc(names[j]).label_style((FONT, 14)).draw().map_err(err)?;
        let grey = RGBColor(180, 180, 180);
        chart
            .draw_series(rows.iter().map(|r| Circle::new((r.params[i], r.params[j]), 1, grey.filled())))
            .map_err(err)?;
        chart
            .draw_series(
                rows.iter()
                    .filter(|r| worst.contains(&r.index))
                    .map(|r| Circle::new((r.params[i], r.params[j]), 4, RGBColor(214, 39, 40).filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(
                rows.iter()
                    .filter(|r| !r.converged)
                    .map(|r| Cross::new((r.params[i], r.params[j]), 6, BLACK.stroke_width(2))),
            )
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
