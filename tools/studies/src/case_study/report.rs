//! report.json as serde structs. [`write()`] serializes through `serde_json::Value`, whose map
//! sorts the keys, so the file lists every object's keys alphabetically.

use anyhow::Context;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

use super::Done;
use lv_reference::sim::Trajectory;

/// One run.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    pub id: String,
    pub autopilot: &'static str,
    /// The sampled point, named.
    pub sample: BTreeMap<&'static str, f64>,
    pub converged: bool,
    pub completed: bool,
    pub tracking_error_deg: f64,
    pub rate_error_deg_s: f64,
    pub final_error_deg: f64,
    pub max_abs_delta_deg: f64,
    pub max_error_deg: f64,
    pub overshoot_deg: f64,
    pub settle_0p5deg_s: f64,
    pub steps: usize,
    pub wall_s: f64,
    pub error: Option<String>,
    /// Engine fmu: max |ΔΘ| against the reference engine, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_dtheta_deg: Option<f64>,
    /// Engine fmu: when |ΔΘ| first exceeds 1e-6 deg, s (`Some(None)`: never; written as null).
    #[serde(rename = "dtheta_above_1e-6_deg_from_s", skip_serializing_if = "Option::is_none")]
    pub dtheta_onset_s: Option<Option<f64>>,
}

impl RunReport {
    pub fn of(d: &Done) -> Self {
        let (overshoot_deg, settle_0p5deg_s) = transient(&d.traj);
        let s = &d.summary;
        Self {
            id: d.run.id.clone(),
            autopilot: d.run.autopilot.name(),
            sample: d.run.sample.iter().copied().collect(),
            converged: s.converged,
            completed: s.completed,
            tracking_error_deg: s.tracking_error.to_degrees(),
            rate_error_deg_s: s.rate_error.to_degrees(),
            final_error_deg: s.final_error.to_degrees(),
            max_abs_delta_deg: s.max_abs_delta.to_degrees(),
            max_error_deg: s.max_error.to_degrees(),
            overshoot_deg,
            settle_0p5deg_s,
            steps: d.traj.stats.accepted,
            wall_s: d.seconds,
            error: d.error.clone(),
            max_abs_dtheta_deg: None,
            dtheta_onset_s: None,
        }
    }
}

/// A set of runs (a figure's sample set, or one autopilot's run of Figs 8-10), with the
/// figure-specific numbers set where they apply.
#[derive(Debug, Clone, Serialize)]
pub struct SetReport {
    pub samples: usize,
    pub converged: usize,
    /// Worst final-window |Θ − Θc| over the set, deg.
    pub tracking_error_deg: f64,
    pub max_abs_delta_deg: f64,
    pub runs: Vec<RunReport>,
    /// Fig 3: recorded steps at which V of Eq 10 increased.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov_eq10_increases: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov_eq10_worst_relative_rise: Option<f64>,
    /// Fig 6: max |y| of Eq 55 at the end of the runs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub final_abs_y_max: Option<f64>,
    /// Fig 6: max |v*| of Eq 34 along the runs, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_v_star_deg: Option<f64>,
    /// Fig 5: τa < kd/kp, s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub linear_stability_boundary_tau_a_s: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diverged: Option<bool>,
    /// Figs 8-10 (one run): overshoot beyond the command, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub overshoot_deg: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_0p5deg_s: Option<f64>,
    /// Engine fmu: worst max |ΔΘ| against the reference engine, deg.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_abs_dtheta_deg: Option<f64>,
}

impl SetReport {
    pub fn of(done: &[Done]) -> Self {
        let conv = done.iter().filter(|d| d.summary.converged).count();
        let maxd = done.iter().map(|d| d.summary.max_abs_delta).fold(0.0f64, f64::max);
        let track = done.iter().map(|d| d.summary.tracking_error).fold(0.0f64, f64::max);
        Self {
            samples: done.len(),
            converged: conv,
            tracking_error_deg: track.to_degrees(),
            max_abs_delta_deg: maxd.to_degrees(),
            runs: done.iter().map(RunReport::of).collect(),
            lyapunov_eq10_increases: None,
            lyapunov_eq10_worst_relative_rise: None,
            final_abs_y_max: None,
            max_abs_v_star_deg: None,
            linear_stability_boundary_tau_a_s: None,
            diverged: None,
            overshoot_deg: None,
            settle_0p5deg_s: None,
            max_abs_dtheta_deg: None,
        }
    }
}

/// The numbers of a closed-loop figure.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum FigureBody {
    /// Figs 3-7: one sample set.
    Set(SetReport),
    /// Figs 8-10: one set of one run per autopilot, keyed by `AutopilotKind::json_key`.
    ByAutopilot(BTreeMap<&'static str, SetReport>),
}

/// A closed-loop figure's value in report.json.
#[derive(Debug, Clone, Serialize)]
pub struct FigureReport {
    #[serde(flatten)]
    pub body: FigureBody,
    /// Which engine computed it, where the section holds several (`reference_continuous`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub engine: Option<&'static str>,
}

/// A min/max pair.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Range {
    pub min: f64,
    pub max: f64,
}

/// Fig 2: the step responses of Eq 58.
#[derive(Debug, Clone, Serialize)]
pub struct Fig2Report {
    pub samples: usize,
    pub g: Vec<f64>,
    pub overshoot_pct: Range,
    pub settling_time_s: Range,
    pub rise_time_s: Range,
    pub specs_met: bool,
}

/// Figure name → value.
pub type Figures = BTreeMap<&'static str, FigureReport>;

/// report.json of `--engine reference`.
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceReport {
    pub fig2: Fig2Report,
    #[serde(flatten)]
    pub figures: Figures,
    pub meta: ReferenceMeta,
}

#[derive(Debug, Clone, Serialize)]
pub struct ReferenceMeta {
    pub engine: &'static str,
    pub variant: &'static str,
    pub samples: usize,
    pub seed: u64,
    pub runs: usize,
    pub wall_s: f64,
    pub kp: f64,
    pub kd: f64,
    pub kappa: [f64; 10],
}

/// report.json of `--engine fmu`.
#[derive(Debug, Clone, Serialize)]
pub struct FmuReport {
    pub fig2: Fig2Report,
    /// The FMU co-simulations.
    #[serde(flatten)]
    pub figures: Figures,
    /// The reference engine's sampled loop beside them.
    pub reference: ReferenceSection,
    /// The continuous reference loop with the paper's κ (Figs 6, 7, 10).
    pub reference_continuous: Figures,
    /// `--engine fmu-me`: the paper-κ backstepping runs through the Model Exchange FMUs.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_exchange: Option<MeSection>,
    pub meta: FmuMeta,
}

#[derive(Debug, Clone, Serialize)]
pub struct ReferenceSection {
    #[serde(flatten)]
    pub figures: Figures,
    pub engine: &'static str,
    pub step: f64,
    pub gain_set: &'static str,
}

#[derive(Debug, Clone, Serialize)]
pub struct FmuMeta {
    pub engine: &'static str,
    pub coupling: &'static str,
    pub step: f64,
    pub output_step: f64,
    pub gain_set: &'static str,
    pub fmu_dir: String,
    pub variant: &'static str,
    pub samples: usize,
    pub seed: u64,
    pub runs: usize,
    pub communication_steps: usize,
    pub build_s: f64,
    pub wall_s: f64,
    pub simulate_wall_s: f64,
    pub fmu_runs_s: f64,
    pub fmu_calls_s: f64,
    pub reference_runs_s: f64,
    pub max_abs_dtheta_deg: BTreeMap<&'static str, f64>,
    pub kp: f64,
    pub kd: f64,
    pub kappa: [f64; 10],
    pub kappa_sampled: [f64; 10],
}

/// Writes `out/report.json` and `out/report.md`.
pub fn write(out: &Path, report: &impl Serialize, md: &str) -> anyhow::Result<()> {
    let json_path = out.join("report.json");
    let value = serde_json::to_value(report).context("cannot serialize report.json")?;
    std::fs::write(&json_path, serde_json::to_string_pretty(&value)?)
        .with_context(|| format!("cannot write {}", json_path.display()))?;
    std::fs::write(out.join("report.md"), md).context("cannot write report.md")
}

/// Overshoot beyond the command during the initial capture (Θ0 = 0 < Θc): max(Θ − Θc) after the
/// first crossing, deg; and the time after which |Θ − Θc| stays below 0.5 deg
/// ([`lv_reference::sim::SETTLE_BAND`]). Both over every point the engine computed (accepted
/// steps, communication points: [`Trajectory::extremes`]), not over the recorded rows.
pub fn transient(traj: &Trajectory) -> (f64, f64) {
    let x = &traj.extremes;
    // Θ − Θc never crosses zero before it changes sign: the excursion past zero on the side
    // opposite to the initial error (from a zero error: the excursion above the command).
    let over = if x.e0 == 0.0 { x.e_max.max(0.0) } else { x.overshoot() };
    (over.to_degrees(), x.last_above_band)
}

/// One run of report.json's `model_exchange` section.
#[derive(Debug, Clone, Serialize)]
pub struct MeRunReport {
    pub id: String,
    pub converged: bool,
    pub reference_converged: bool,
    pub max_abs_dtheta_rad: f64,
    pub wall_s: f64,
    pub fmu_calls_s: f64,
    pub reference_wall_s: f64,
    pub steps: usize,
    pub rejected: usize,
    pub rhs_evals: usize,
    pub jac_evals: usize,
    pub lu_decomps: usize,
    pub reference_steps: usize,
    pub reference_rhs_evals: usize,
    pub reference_jac_evals: usize,
    pub refused_trial_points: usize,
    pub events: usize,
    pub error: Option<String>,
}

/// One figure of the `model_exchange` section.
#[derive(Debug, Clone, Serialize)]
pub struct MeFigureReport {
    /// The paper's claim evaluated with the backstepping runs through the ME FMUs (the other
    /// runs of the figure, Fig 10's adaptive PD, from the continuous reference).
    pub claim_holds: bool,
    pub measured: String,
    /// The same claim on the continuous reference alone.
    pub reference_claim_holds: bool,
    pub runs: usize,
    pub max_abs_dtheta_rad: f64,
    pub wall_s: f64,
    pub fmu_calls_s: f64,
    pub reference_wall_s: f64,
    pub steps: usize,
    pub rhs_evals: usize,
    pub jac_evals: usize,
    pub reference_steps: usize,
    pub reference_rhs_evals: usize,
    pub reference_jac_evals: usize,
    pub refused_trial_points: usize,
    pub per_run: Vec<MeRunReport>,
}

/// report.json's `model_exchange` section.
#[derive(Debug, Clone, Serialize)]
pub struct MeSection {
    pub engine: &'static str,
    pub coupling: &'static str,
    pub solver: &'static str,
    pub rtol: f64,
    pub atol: f64,
    pub gain_set: &'static str,
    pub figures: BTreeMap<&'static str, MeFigureReport>,
    /// Over all figures.
    pub max_abs_dtheta_rad: f64,
    pub wall_s: f64,
    pub reference_wall_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set() -> SetReport {
        SetReport::of(&[])
    }

    /// Unset figure-specific numbers are left out; the onset of a run that never departs is null;
    /// a comparison figure's cells sit beside its `engine`.
    #[test]
    fn serializes_like_the_report_json_of_before() -> anyhow::Result<()> {
        let plain = serde_json::to_value(FigureReport { body: FigureBody::Set(set()), engine: None })?;
        assert_eq!(
            plain,
            serde_json::json!({"samples": 0, "converged": 0, "tracking_error_deg": 0.0, "max_abs_delta_deg": 0.0, "runs": []})
        );
        let mut s = set();
        s.overshoot_deg = Some(f64::INFINITY);
        let cells = BTreeMap::from([("pd", s)]);
        let v = serde_json::to_value(FigureReport {
            body: FigureBody::ByAutopilot(cells),
            engine: Some("reference-continuous (paper κ)"),
        })?;
        assert_eq!(v["engine"], "reference-continuous (paper κ)");
        assert!(v["pd"]["overshoot_deg"].is_null(), "non-finite numbers are written as null: {v}");
        let run = RunReport {
            id: "fig9-pd".into(),
            autopilot: "pd",
            sample: BTreeMap::from([("tau_a", 0.3)]),
            converged: true,
            completed: true,
            tracking_error_deg: 0.0,
            rate_error_deg_s: 0.0,
            final_error_deg: 0.0,
            max_abs_delta_deg: 0.0,
            max_error_deg: 0.0,
            overshoot_deg: 0.0,
            settle_0p5deg_s: 0.0,
            steps: 1,
            wall_s: 0.0,
            error: None,
            max_abs_dtheta_deg: Some(0.0),
            dtheta_onset_s: Some(None),
        };
        let v = serde_json::to_value(&run)?;
        assert!(v["error"].is_null() && v["dtheta_above_1e-6_deg_from_s"].is_null());
        assert_eq!(v.as_object().map(|m| m.len()), Some(17));
        Ok(())
    }
}
