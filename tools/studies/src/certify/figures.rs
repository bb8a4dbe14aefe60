//! figures/max_abs_delta.png (a histogram of max |Δ| per command, the Δ̄ line) and
//! figures/settling_time.png (settling times per command): samples and corners, through the FMUs.

use anyhow::{Context, Result};
use plotters::prelude::*;
use std::path::Path;

use super::run::Results;
use super::Certificate;
use crate::monte_carlo::Row;
use crate::plot::{histogram, register_font, DELTA_BAR, FONT};

pub fn draw(dir: &Path, c: &Certificate, res: &Results) -> Result<()> {
    register_font()?;
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let dm = c.delta_max_deg;
    let limit = format!("{DELTA_BAR} = {dm:.2} deg (deflection limit)");
    panels(&dir.join("max_abs_delta.png"), "max |Δ| over each run", res, "max |Δ| (deg)", Some((dm, &limit)), |r| {
        r.max_abs_delta.to_degrees()
    })?;
    panels(&dir.join("settling_time.png"), "settling time of each run", res, "settling time (s)", None, |r| {
        r.settling_time
    })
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
