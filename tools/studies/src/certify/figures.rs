//! figures/max_abs_delta.png (a histogram of max |Δ| per command, the Δ̄ line),
//! figures/settling_time.png (settling times per command): samples and corners, through the FMUs;
//! figures/nichols.png ([`super::nichols`]); figures/worst_<command>_<row>.png: Θ against Θc and
//! Δ, Δc of the worst run of R5 (overshoot beyond s0) and of R7 (total variation) per command,
//! flown again through the FMUs (Gauss-Seidel), on the output grid.

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

use lv_reference::sim::Column;

use super::fly::Extra;
use super::run::{Plan, Results};
use super::{Certificate, CertifyConfig};
use crate::monte_carlo::Row;
use crate::plot::{histogram, palette, register_font, Panel, Series, COMMAND, DELTA_BAR, FONT};

/// A figure of a worst run: file tag, what is worst, the value of a run.
type WorstRow = (&'static str, &'static str, fn(&Extra) -> f64);

pub fn draw(dir: &Path, c: &Certificate, cfg: &CertifyConfig, plan: &Plan, res: &Results) -> Result<()> {
    register_font()?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let dm = c.delta_max_deg;
    let limit = format!("{DELTA_BAR} = {dm:.2} deg (deflection limit)");
    panels(&dir.join("max_abs_delta.png"), "max |Δ| over each run", res, "max |Δ| (deg)", Some((dm, &limit)), |r| {
        r.max_abs_delta.to_degrees()
    })?;
    panels(&dir.join("settling_time.png"), "settling time of each run", res, "settling time (s)", None, |r| {
        r.settling_time
    })?;
    super::nichols::draw(
        &dir.join("nichols.png"),
        &res.margins,
        cfg.step,
        c.limits.gain_margin_min_db,
        c.limits.phase_margin_min_deg,
    )?;
    for (cmd, cs) in res.commands.iter().zip(&plan.commands) {
        let pick = |f: fn(&Extra) -> f64| {
            (0..cmd.extras.len()).max_by(|&a, &b| {
                let key = |i: usize| {
                    let x = f(&cmd.extras[i]);
                    if x.is_nan() {
                        f64::INFINITY
                    } else {
                        x
                    }
                };
                key(a).total_cmp(&key(b))
            })
        };
        let worst: [WorstRow; 2] = [
            ("overshoot", "largest overshoot beyond s0", |e| e.overshoot_beyond_s0),
            ("activity", "largest total variation of clip(Δc)", |e| e.total_variation),
        ];
        for (tag, what, f) in worst {
            let Some(i) = pick(f) else { continue };
            let run = &cmd.runs[i];
            let (traj, _) = cs.fmu.simulate(run).with_context(|| format!("re-flying {}", run.id))?;
            let deg = |c: Column| traj.column(c).into_iter().map(f64::to_degrees);
            let t = traj.time();
            let series = |c: Column, color, dashed, label: &str| Series {
                points: t.iter().copied().zip(deg(c)).collect(),
                color,
                dashed,
                label: Some(label.to_string()),
            };
            let dm = c.delta_max_deg;
            let panels = [
                Panel {
                    y_label: "θ (deg)".into(),
                    series: vec![
                        series(Column::Theta, palette(0), false, "θ"),
                        series(Column::ThetaC, COMMAND, true, "θc"),
                    ],
                    limits: Vec::new(),
                },
                Panel {
                    y_label: "Δ, Δc (deg)".into(),
                    series: vec![
                        series(Column::Delta, palette(0), false, "Δ"),
                        series(Column::DeltaC, palette(1), true, "Δc"),
                    ],
                    limits: vec![(dm, format!("±{DELTA_BAR}")), (-dm, String::new())],
                },
            ];
            let e = &cmd.extras[i];
            let title = format!(
                "{}: {what} — {} (overshoot − s0 {:.2} deg, TV {:.1} deg, {} reversals, settling {:.2} s)",
                cmd.name,
                run.id,
                e.overshoot_beyond_s0.to_degrees(),
                e.total_variation.to_degrees(),
                e.reversals,
                e.settling
            );
            let x_max = run.t_end;
            let zoom = (x_max > 60.0).then_some(60.0);
            crate::plot::draw_zoomed(
                &dir.join(format!("worst_{}_{tag}.png", cmd.name)),
                &title,
                "time (s)",
                x_max,
                zoom,
                &panels,
            )?;
        }
    }
    Ok(())
}

/// One histogram per command, side by side.
fn panels(
    path: &Path,
    what: &str,
    res: &Results,
    x_label: &str,
    marker: Option<(f64, &str)>,
    f: impl Fn(&Row) -> f64,
) -> Result<()> {
    let ctx = || format!("drawing {}", path.display());
    let root = BitMapBackend::new(path, (1200, 500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}")).with_context(ctx)?;
    let root =
        root.titled(&format!("{what} (FMUs; samples and corners)"), (FONT, 22)).map_err(|e| anyhow::anyhow!("{e}"))?;
    for (area, cmd) in root.split_evenly((1, res.commands.len())).iter().zip(&res.commands) {
        let rows: Vec<&Row> = cmd.samples.iter().chain(&cmd.corners).collect();
        let v: Vec<f64> = rows.iter().map(|r| f(r)).collect();
        let lost = v.iter().filter(|x| !x.is_finite()).count();
        let area = area
            .titled(
                &format!(
                    "{}: {} runs{}",
                    cmd.name,
                    v.len(),
                    if lost > 0 { format!(", {lost} non-finite (not drawn)") } else { String::new() }
                ),
                (FONT, 16),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        histogram(&area, &v, x_label, marker).with_context(ctx)?;
    }
    root.present().map_err(|e| anyhow::anyhow!("{e}")).with_context(ctx)
}
