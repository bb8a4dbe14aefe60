//! figures/histograms.png (one histogram per metric) and figures/worst_scatter.png (every
//! sample over the box, the worst ones and the non-converged ones marked).

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

use super::csv::Row;
use super::summary::{worst_rows, Summary, METRICS};
use super::Setup;

use crate::plot::{histogram, palette, register_font, tick, DELTA_BAR, FONT};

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
    // Δ̄ of the set's plant (a sample space of its own, `lvfmu certify`, draws its own).
    let delta_max = if setup.space.is_some() {
        None
    } else {
        setup.set.figure().runs(1, 0).first().map(|r| r.plant.vehicle.delta_max.to_degrees())
    };
    histograms(&dir.join("histograms.png"), rows, s, delta_max)
        .with_context(|| format!("drawing {}", dir.display()))?;
    scatter(&dir.join("worst_scatter.png"), setup, rows, names).with_context(|| format!("drawing {}", dir.display()))
}

/// A sampled parameter's axis label (with its unit) and its scale from the CSV's SI value
/// (angles to deg).
fn param_axis(name: &str) -> (String, f64) {
    let deg = 180.0 / std::f64::consts::PI;
    match name {
        "theta0" => ("θ0 (deg)".into(), deg),
        "theta_err0" => ("θ̃0 = θ0 − θc (deg)".into(), deg),
        "q0" => ("q0 (deg/s)".into(), deg),
        "G" => ("G (1/s²)".into(), 1.0),
        "tau_a" => ("τa (s)".into(), 1.0),
        "thrust" => ("thrust (N)".into(), 1.0),
        other => (other.to_string(), 1.0),
    }
}

fn histograms(path: &Path, rows: &[Row], s: &Summary, delta_max: Option<f64>) -> Result<()> {
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let title = format!(
        "{} {} ({} engine, {} gains): {}/{} converged",
        s.set, s.autopilot, s.engine, s.gains, s.converged, s.samples
    );
    let root = root.titled(&title, (FONT, 22)).map_err(err)?;
    let labels = ["settling time (s)", "overshoot (deg)", "max |Δ| (deg)", "final |θ − θc| (deg)"];
    let limit = delta_max.map(|dm| (dm, format!("{DELTA_BAR} = {dm:.0} deg (deflection limit)")));
    for (k, area) in root.split_evenly((2, 2)).iter().enumerate() {
        let v: Vec<f64> = rows.iter().map(|r| scaled(k, r.metric(k))).collect();
        let marker = if k == 2 { limit.as_ref().map(|(m, l)| (*m, l.as_str())) } else { None };
        histogram(area, &v, labels[k], marker)?;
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
            &format!(
                "{}: samples (grey dots), 20 longest settling times (orange discs), not converged (black crosses)",
                setup.set.name()
            ),
            (FONT, 20),
        )
        .map_err(err)?;
    let worst: Vec<usize> = worst_rows(rows, 0, 20).iter().map(|r| r.index).collect();
    let pairs: Vec<(usize, usize)> = if names.len() >= 4 { vec![(0, 1), (2, 3)] } else { vec![(0, 1), (0, 2)] };
    for (area, &(i, j)) in root.split_evenly((1, 2)).iter().zip(&pairs) {
        let ((x_name, sx), (y_name, sy)) = (param_axis(names[i]), param_axis(names[j]));
        let at = |r: &Row| (r.params[i] * sx, r.params[j] * sy);
        let range = |k: usize, scale: f64| {
            let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.params[k] * scale), b.max(r.params[k] * scale))
            });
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
            .build_cartesian_2d(range(i, sx), range(j, sy))
            .map_err(err)?;
        let (xr, yr) = (chart.x_range(), chart.y_range());
        chart
            .configure_mesh()
            .x_desc(x_name)
            .y_desc(y_name)
            .x_label_formatter(&|v| tick(*v, xr.end - xr.start))
            .y_label_formatter(&|v| tick(*v, yr.end - yr.start))
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        let grey = RGBColor(180, 180, 180);
        chart.draw_series(rows.iter().map(|r| Circle::new(at(r), 2, grey.filled()))).map_err(err)?;
        chart
            .draw_series(
                rows.iter().filter(|r| worst.contains(&r.index)).map(|r| Circle::new(at(r), 4, palette(1).filled())),
            )
            .map_err(err)?;
        chart
            .draw_series(rows.iter().filter(|r| !r.converged).map(|r| Cross::new(at(r), 6, BLACK.stroke_width(2))))
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
