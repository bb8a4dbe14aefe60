//! The case study's PNG figures.

use anyhow::Result;
use std::path::Path;

use lv_reference::case_study::Gains;
use lv_reference::design::pd::step_response;
use lv_reference::scenario::{self, Figure};
use lv_reference::sim::{Column, Trajectory};

use super::Done;
use crate::plot::{self, Panel, Series, COMMAND};

/// Length of the pitch-program runs drawn, s.
const T_PROGRAM: f64 = 575.0;

/// Runs longer than this get a zoomed panel of their first [`ZOOM`] seconds.
const ZOOM_AFTER: f64 = 100.0;
const ZOOM: f64 = 40.0;

/// `Some(ZOOM)` for the long (pitch-program) runs.
fn zoom(x_max: f64) -> Option<f64> {
    (x_max > ZOOM_AFTER).then_some(ZOOM)
}

/// ±Δ̄ of the first run, deg, for the sat(Δ) panel.
fn delta_limits(done: &[Done]) -> Vec<(f64, String)> {
    done.first().map_or_else(Vec::new, |d| {
        let dm = d.run.plant.vehicle.delta_max.to_degrees();
        vec![(dm, format!("±{} = ±{dm:.0} deg (deflection limit)", plot::DELTA_BAR)), (-dm, String::new())]
    })
}

/// What solid and dashed mean when only one engine is drawn.
fn sample_label(i: usize, n: usize) -> Option<String> {
    (i == 0).then(|| format!("{n} sampled runs (solid, one colour each)"))
}

/// A column in degrees.
fn deg(traj: &Trajectory, c: Column) -> Vec<f64> {
    traj.rows.iter().map(|r| r[c].to_degrees()).collect()
}

fn pairs(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    t.iter().copied().zip(y.iter().copied()).collect()
}

/// `done` solid, then `beside` dashed, each with its index in its own list (the colour).
fn solid_then_dashed<'a>(done: &'a [Done], beside: &'a [Done]) -> impl Iterator<Item = (usize, &'a Done, bool)> {
    done.iter().enumerate().map(|(i, d)| (i, d, false)).chain(beside.iter().enumerate().map(|(i, d)| (i, d, true)))
}

/// Θc of the first run, red dashed.
fn command_series(done: &[Done]) -> Option<Series> {
    done.first().map(|d| Series {
        points: pairs(&d.traj.time(), &deg(&d.traj, Column::ThetaC)),
        color: COMMAND,
        dashed: true,
        label: Some("θc, guidance command (dashed)".into()),
    })
}

/// How a sample set is drawn: Θ against Θc (`tracking`) or Θ − Θc.
struct SetPlot<'a> {
    title: &'a str,
    tracking: bool,
    x_max: f64,
}

/// Θ (or Θ − Θc) and sat(Δ) panels for a set of runs.
fn draw_set(path: &Path, p: &SetPlot<'_>, done: &[Done], beside: &[Done]) -> Result<()> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, d, dashed) in solid_then_dashed(done, beside) {
        let t = d.traj.time();
        let th = deg(&d.traj, Column::Theta);
        let y: Vec<f64> =
            if p.tracking { th } else { th.iter().zip(deg(&d.traj, Column::ThetaC)).map(|(a, b)| a - b).collect() };
        let label = if beside.is_empty() {
            sample_label(i, done.len())
        } else {
            (i == 0).then(|| {
                if dashed {
                    "reference engine (dashed)".to_string()
                } else {
                    "FMU (solid; colour = sample)".to_string()
                }
            })
        };
        top.push(Series { points: pairs(&t, &y), color: plot::palette(i), dashed, label });
        bottom.push(Series {
            points: pairs(&t, &deg(&d.traj, Column::DeltaSat)),
            color: plot::palette(i),
            dashed,
            label: None,
        });
    }
    if p.tracking {
        top.extend(command_series(done));
    }
    let y1 = if p.tracking { "θ (deg)" } else { "θ − θc (deg)" };
    plot::draw_zoomed(
        path,
        p.title,
        "time (s)",
        p.x_max,
        zoom(p.x_max),
        &[
            Panel { y_label: y1.into(), series: top, limits: Vec::new() },
            Panel { y_label: "sat(Δ) (deg)".into(), series: bottom, limits: delta_limits(done) },
        ],
    )
}

/// Θ of two autopilots against Θc (Figs 8-10).
fn draw_compare(path: &Path, title: &str, done: &[Done], beside: &[Done]) -> Result<()> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, d, dashed) in solid_then_dashed(done, beside) {
        let t = d.traj.time();
        let name = match (beside.is_empty(), dashed) {
            (true, _) => format!("{} (solid)", d.run.autopilot.name()),
            (false, false) => format!("{} FMU (solid)", d.run.autopilot.name()),
            (false, true) => format!("{} reference engine (dashed)", d.run.autopilot.name()),
        };
        top.push(Series {
            points: pairs(&t, &deg(&d.traj, Column::Theta)),
            color: plot::palette(i),
            dashed,
            label: Some(name.clone()),
        });
        bottom.push(Series {
            points: pairs(&t, &deg(&d.traj, Column::DeltaSat)),
            color: plot::palette(i),
            dashed,
            label: None,
        });
    }
    top.extend(command_series(done));
    let x_max = done.first().map_or(T_PROGRAM, |d| d.run.t_end);
    plot::draw_zoomed(
        path,
        title,
        "time (s)",
        x_max,
        zoom(x_max),
        &[
            Panel { y_label: "θ (deg)".into(), series: top, limits: Vec::new() },
            Panel { y_label: "sat(Δ) (deg)".into(), series: bottom, limits: delta_limits(done) },
        ],
    )
}

/// Draws a closed-loop figure: `done` solid, `beside` (same colours) dashed; `suffix` ends the title.
pub fn draw(fig_dir: &Path, fig: Figure, done: &[Done], beside: &[Done], suffix: &str) -> Result<()> {
    let png = fig_dir.join(format!("{fig}.png"));
    let set = |title: &str, tracking: bool, x_max: f64| {
        let title = format!("{title}{suffix}");
        draw_set(&png, &SetPlot { title: &title, tracking, x_max }, done, beside)
    };
    let compare = |title: &str| draw_compare(&png, &format!("{title}{suffix}"), done, beside);
    match fig {
        Figure::Fig2 => Ok(()),
        Figure::Fig3 => set("Fig 3: PD, constant G, no actuator (set I1)", false, scenario::T_REGULATION),
        Figure::Fig4 => set("Fig 4: PD, Eq 56 time variation, pitch program (set I2)", true, T_PROGRAM),
        Figure::Fig5 => set("Fig 5: PD with actuator tau_a = 2.5 s", true, T_PROGRAM),
        Figure::Fig6 => set("Fig 6: backstepping, constant G, actuator (set I3)", false, scenario::T_REGULATION),
        Figure::Fig7 => set("Fig 7: backstepping, Eq 56, pitch program (set I4)", true, T_PROGRAM),
        Figure::Fig8 => compare("Fig 8: PD vs adaptive PD, tau_a = 0"),
        Figure::Fig9 => compare("Fig 9: PD vs adaptive PD, tau_a = 0.3 s"),
        Figure::Fig10 => compare("Fig 10: adaptive PD vs backstepping, tau_a = 2.5 s"),
    }
}

/// Fig 2: the step responses of Eq 58 for the sampled G.
pub fn draw_fig2(fig_dir: &Path, gains: &Gains, gs: &[f64]) -> Result<()> {
    let series = gs
        .iter()
        .enumerate()
        .map(|(i, g)| {
            let points = (0..=1600)
                .map(|k| {
                    let t = k as f64 * 0.01;
                    (t, step_response(*g, gains.pd.kp, gains.pd.kd, t))
                })
                .collect();
            let label = (i == 0).then(|| format!("{} sampled G (solid, one colour each)", gs.len()));
            Series { points, color: plot::palette(i), dashed: false, label }
        })
        .collect();
    plot::draw(
        &fig_dir.join("fig2.png"),
        "Fig 2: step response of Eq 58 for random G",
        "time (s)",
        16.0,
        &[Panel { y_label: "θ / θc (ratio, no unit)".into(), series, limits: Vec::new() }],
    )
}
