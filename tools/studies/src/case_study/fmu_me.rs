//! `lvfmu case-study --engine fmu-me`: the case study of engine fmu, plus the paper-κ
//! backstepping runs of Figs 6, 7 and 10 through the separate Model Exchange FMUs
//! ([`lv_cosim::me_master`]), each beside the reference engine's continuous loop (same Radau IIA,
//! same tolerances, same output grid): max |Θ_fmu-me − Θ_reference| per figure, wall time, steps.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::integrate::Stats;
use lv_reference::scenario::{AutopilotKind, Figure, Run};

use super::report::{MeFigureReport, MeRunReport, MeSection};
use super::{eval, markdown, Done};
use lv_cosim::me_master::{self, MeOptions};

/// Whether a run of `fig` goes through the Model Exchange FMUs too: the backstepping runs of the
/// figures that also run the continuous reference loop with the paper's κ.
pub fn wanted(fig: Figure, run: &Run) -> bool {
    matches!(fig, Figure::Fig6 | Figure::Fig7 | Figure::Fig10) && run.autopilot == AutopilotKind::Backstepping
}

/// One run through the Model Exchange FMUs, beside the reference engine's continuous loop.
#[derive(Debug, Clone)]
pub struct MeRun {
    pub done: Done,
    /// max |Θ_fmu-me − Θ_reference| over the recorded rows, rad (infinite if the grids differ).
    pub dtheta_rad: f64,
    pub stats: Stats,
    pub reference_stats: Stats,
    pub reference_s: f64,
    pub refused: usize,
    pub events: usize,
}

/// The run through the ME FMUs (paper κ, the reference engine's tolerances, rows every
/// `output_step`), compared with `continuous` (the reference engine's run on the same grid).
pub fn run_me(fmu_dir: &Path, run: &Run, gains: &Gains, output_step: f64, continuous: &Done) -> anyhow::Result<MeRun> {
    let opts = MeOptions { output_step, gain_set: GainSet::Paper, ..MeOptions::default() };
    let r = me_master::simulate(fmu_dir, run, gains, &opts)?;
    let summary = lv_reference::sim::summarize(&r.traj);
    let (a, b) = (&r.traj.rows, &continuous.traj.rows);
    let same_grid = a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x[0] == y[0]);
    let dtheta_rad =
        if same_grid { a.iter().zip(b).map(|(x, y)| (x[1] - y[1]).abs()).fold(0.0, f64::max) } else { f64::INFINITY };
    Ok(MeRun {
        done: Done {
            run: run.clone(),
            traj: r.traj,
            summary,
            seconds: r.wall.as_secs_f64(),
            fmu_s: r.fmu_time.as_secs_f64(),
            error: r.error,
        },
        dtheta_rad,
        stats: r.stats,
        reference_stats: continuous.traj.stats,
        reference_s: continuous.seconds,
        refused: r.refused,
        events: r.events,
    })
}

impl MeSection {
    pub fn new() -> Self {
        let tol = MeOptions::default().tol;
        MeSection {
            engine: "fmu-me",
            coupling: "lv_plant + lv_backstepping Model Exchange FMUs, states stacked; plant theta, q, delta -> \
                       autopilot; theta_c(t) -> autopilot; autopilot delta_c -> plant",
            solver: "lv-reference Radau IIA, Jacobian from fmi2GetDirectionalDerivative and the connections",
            rtol: tol.rtol,
            atol: tol.atol,
            gain_set: "paper (1)",
            figures: BTreeMap::new(),
            max_abs_dtheta_rad: 0.0,
            wall_s: 0.0,
            reference_wall_s: 0.0,
        }
    }

    /// Adds a figure: `me` its runs through the ME FMUs, `continuous` all its continuous
    /// reference runs (in the figure's order; the ME runs replace their backstepping ones for
    /// the verdict).
    pub fn add(&mut self, fig: Figure, me: &[&MeRun], continuous: &[Done], gains: &Gains, law: &BacksteppingLaw) {
        if me.is_empty() {
            return;
        }
        let mixed: Vec<Done> = continuous
            .iter()
            .map(|c| me.iter().find(|m| m.done.run.id == c.run.id).map_or_else(|| c.clone(), |m| m.done.clone()))
            .collect();
        let e = eval::evaluate(fig, &mixed, gains, law);
        let er = eval::evaluate(fig, continuous, gains, law);
        let per_run: Vec<MeRunReport> = me
            .iter()
            .map(|m| {
                let reference_converged =
                    continuous.iter().find(|c| c.run.id == m.done.run.id).is_some_and(|c| c.summary.converged);
                MeRunReport {
                    id: m.done.run.id.clone(),
                    converged: m.done.summary.converged,
                    reference_converged,
                    max_abs_dtheta_rad: m.dtheta_rad,
                    wall_s: m.done.seconds,
                    fmu_calls_s: m.done.fmu_s,
                    reference_wall_s: m.reference_s,
                    steps: m.stats.accepted,
                    rejected: m.stats.rejected,
                    rhs_evals: m.stats.rhs_evals,
                    jac_evals: m.stats.jac_evals,
                    lu_decomps: m.stats.lu_decomps,
                    reference_steps: m.reference_stats.accepted,
                    reference_rhs_evals: m.reference_stats.rhs_evals,
                    reference_jac_evals: m.reference_stats.jac_evals,
                    refused_trial_points: m.refused,
                    events: m.events,
                    error: m.done.error.clone(),
                }
            })
            .collect();
        let sum = |f: &dyn Fn(&MeRunReport) -> f64| per_run.iter().map(f).sum::<f64>();
        let sumu = |f: &dyn Fn(&MeRunReport) -> usize| per_run.iter().map(f).sum::<usize>();
        let r = MeFigureReport {
            claim_holds: e.ok,
            measured: e.measured,
            reference_claim_holds: er.ok,
            runs: per_run.len(),
            max_abs_dtheta_rad: per_run.iter().map(|r| r.max_abs_dtheta_rad).fold(0.0, f64::max),
            wall_s: sum(&|r| r.wall_s),
            fmu_calls_s: sum(&|r| r.fmu_calls_s),
            reference_wall_s: sum(&|r| r.reference_wall_s),
            steps: sumu(&|r| r.steps),
            rhs_evals: sumu(&|r| r.rhs_evals),
            jac_evals: sumu(&|r| r.jac_evals),
            reference_steps: sumu(&|r| r.reference_steps),
            reference_rhs_evals: sumu(&|r| r.reference_rhs_evals),
            reference_jac_evals: sumu(&|r| r.reference_jac_evals),
            refused_trial_points: sumu(&|r| r.refused_trial_points),
            per_run,
        };
        self.max_abs_dtheta_rad = self.max_abs_dtheta_rad.max(r.max_abs_dtheta_rad);
        self.wall_s += r.wall_s;
        self.reference_wall_s += r.reference_wall_s;
        self.figures.insert(fig.name(), r);
    }

    /// report.md's section.
    pub fn markdown(&self) -> anyhow::Result<String> {
        let mut md = String::new();
        writeln!(md, "\n## The paper's κ through separate Model Exchange FMUs (`--engine fmu-me`)\n")?;
        writeln!(
            md,
            "The backstepping runs of Figs 6, 7 and 10 with the paper's κ (gain_set = 1, κ1 … κ10 up to 1e98), \
             through `lv_plant` and `lv_backstepping` as separate Model Exchange FMUs: their states stacked and \
             integrated by lv-reference's Radau IIA (rtol {:e}, atol {:e}) with the Jacobian assembled from \
             fmi2GetDirectionalDerivative and the connections (`tools/cosim/src/me_master/`). Beside each, the reference \
             engine's continuous loop (the same Radau, tolerances and output grid).\n",
            self.rtol, self.atol
        )?;
        writeln!(
            md,
            "| figure | runs | paper's claim (ME runs) | max abs ΔΘ fmu-me − reference | wall fmu-me (in FMI calls) | wall \
             reference | Radau steps fmu-me / reference | rhs / Jacobians fmu-me | rhs / Jacobians reference | \
             refused trial points |\n|---|---|---|---|---|---|---|---|---|---|"
        )?;
        for (name, r) in Figure::CLOSED_LOOP.iter().filter_map(|f| self.figures.get(f.name()).map(|r| (f.name(), r))) {
            writeln!(
                md,
                "| {name} | {} | {} ({}) | {:.2e} rad | {:.2} s ({:.2} s) | {:.2} s | {} / {} | {} / {} | {} / {} | {} |",
                r.runs,
                markdown::holds(r.claim_holds),
                markdown::cell(&r.measured),
                r.max_abs_dtheta_rad,
                r.wall_s,
                r.fmu_calls_s,
                r.reference_wall_s,
                r.steps,
                r.reference_steps,
                r.rhs_evals,
                r.jac_evals,
                r.reference_rhs_evals,
                r.reference_jac_evals,
                r.refused_trial_points
            )?;
        }
        writeln!(
            md,
            "\nOver all figures: max |ΔΘ| = {:.2e} rad; {:.1} s through the FMUs against {:.2} s for the reference \
             engine (summed over runs). A refused trial point is a Newton iterate of the stiff solver at which an FMU \
             refuses to evaluate (κ(y) overflows, |y| beyond about 1e21): the right-hand side is NaN there — the \
             reference engine's own value — the solver cuts the step as in the reference, and the FMUs are restored \
             with fmi2SetFMUstate. CSVs in `csv/model-exchange/`.",
            self.max_abs_dtheta_rad, self.wall_s, self.reference_wall_s
        )?;
        Ok(md)
    }
}

impl Default for MeSection {
    fn default() -> Self {
        Self::new()
    }
}
