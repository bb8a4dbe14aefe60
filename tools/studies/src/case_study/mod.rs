//! `lvfmu case-study`: every scenario of section 5, CSVs, PNG figures, report.md, report.json.
//!
//! - [`runner`]: the one parallel map over a figure's runs (results in the runs' order);
//! - [`eval`]: each figure's numbers against the paper's claim ([`lv_reference::scenario::Figure`]);
//! - [`report`]: report.json as serde structs; [`markdown`]: report.md's shared parts;
//! - [`figures`]: the PNGs;
//! - [`reference_engine`] and [`fmu_engine`]: the two engines' case studies; [`fmu_me`]: the
//!   Model Exchange runs beside the fmu engine's (`--engine fmu-me`).

use anyhow::Context;
use std::path::{Path, PathBuf};

use lv_reference::scenario::Run;
use lv_reference::sim::{RunSummary, Trajectory};

pub mod eval;
pub mod figures;
pub mod fmu_engine;
pub mod fmu_me;
pub mod markdown;
pub mod reference_engine;
pub mod report;
pub mod runner;

pub use eval::max_abs_dtheta_deg;
pub use fmu_engine::{run_fmu, FmuOptions};
pub use reference_engine::run;

/// A finished run.
#[derive(Debug, Clone)]
pub struct Done {
    pub run: Run,
    pub traj: Trajectory,
    pub summary: RunSummary,
    pub seconds: f64,
    /// Time inside FMI calls (engine fmu), s.
    pub fmu_s: f64,
    /// Why the run stopped early, if it did (an FMU's error, with its log).
    pub error: Option<String>,
}

/// Creates `out`, `out/csv` and `out/figures`; returns the last two.
fn create_dirs(out: &Path) -> anyhow::Result<(PathBuf, PathBuf)> {
    let csv_dir = out.join("csv");
    let fig_dir = out.join("figures");
    for d in [out, &csv_dir, &fig_dir] {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    Ok((csv_dir, fig_dir))
}

/// `dir/<run id>.csv` for every run.
fn write_csvs(dir: &Path, done: &[Done]) -> anyhow::Result<()> {
    for d in done {
        let p = dir.join(format!("{}.csv", d.run.id));
        std::fs::write(&p, d.traj.to_csv()).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}
