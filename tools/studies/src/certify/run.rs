//! What `lvfmu certify` runs: the gains (designed by the FMU and read back, beside lv-reference's
//! design), one [`Setup`] per command on the FMU engine and on the reference engine, the Monte
//! Carlo and the corners streamed to runs.csv ([`super::fly`]: rows and actuator activity), the
//! corners again with Δc one step late, the worst-case search, the reference re-runs and the
//! margins over the box ([`super::margins`]).

use anyhow::{bail, Context, Result};
use std::time::Instant;

use lv_reference::autopilot::Pd;
use lv_reference::case_study::{EngineOptions, GainSet, Gains, Solver};
use lv_reference::design::braking::design_braking;
use lv_reference::design::sampled::{design_sampled_for, design_scheduled, SampledDesign};
use lv_reference::design::{design_box, BoxDesign, Variant, BOX_SAMPLED_MARGIN};
use lv_reference::guidance::{Command, PitchProgram};
use lv_reference::params::{Interval, VehicleData};
use lv_reference::plant::{Plant, PlantState};
use lv_reference::scenario::{AutopilotKind, Run, T_REGULATION};
use lv_reference::sim::Convergence;

use super::fly::{fly_all, Extra, Flown};
use super::margins::{feedback, MarginGrid};
use super::{CertifyConfig, Q0_MAX};
use crate::monte_carlo::search::{self, Found};
use crate::monte_carlo::Row;
use crate::monte_carlo::{progress_bar, worst_rows, RowSink, SampleSet, Setup, Space, METRICS, SPACE_PARAMS};
use crate::Engine;
use lv_cosim::master::{self, Master, MasterOptions, StepPolicy};

/// The design the autopilot FMU computed, read back after its first fmi2DoStep at the step
/// (its calculatedParameters; None where the FMU has no such variable: lv_pd).
#[derive(Debug, Clone, serde::Serialize)]
pub struct FmuDesign {
    pub kp: f64,
    pub kd: f64,
    pub kappa_sampled_1: Option<f64>,
    pub rho_sampled: Option<f64>,
    pub h_design: Option<f64>,
    /// lv_backstepping `gains` (0 designed, 1 manual), `gain_set` and `sampled_rule`.
    pub gains: Option<i32>,
    pub gain_set: Option<i32>,
    pub sampled_rule: Option<i32>,
}

/// One command of the certificate: its FMU and reference setups (their [`Setup::space`] is the
/// certified box under this command).
pub struct CommandSetup {
    /// `constant` or `program` (the prefix of its run ids).
    pub name: &'static str,
    /// The runs fly [`super::fly::program_plant`]'s G(t) (the program), not a constant G.
    pub g_profile: bool,
    pub fmu: Setup,
    pub reference: Setup,
}

/// Everything decided before the first run.
pub struct Plan {
    /// lv-reference's design on the box and step (`design_box`).
    pub reference_design: BoxDesign,
    /// lv-reference's sampled set of the flown gain set for the box, step and theta_err_max.
    pub reference_sampled: SampledDesign,
    pub fmu_design: FmuDesign,
    pub gain_set: GainSet,
    pub gain_set_why: &'static str,
    /// `designed` (the FMU designs its gains on the box) or `manual` (--kappa-1).
    pub mode: &'static str,
    pub commands: Vec<CommandSetup>,
}

/// The sampled box [Θ̃0, Q0, G, τa].
pub fn sample_box(cfg: &CertifyConfig) -> [Interval; 4] {
    [Interval::new(-cfg.theta_err_max, cfg.theta_err_max), Interval::new(-Q0_MAX, Q0_MAX), cfg.g, cfg.tau_a]
}

/// The two commands' template runs: Θc = 0 for 60 s (regulation) and the pitch program for
/// 575 s (tracking), with the box's Δ̄ (the constant-G plant; the program's space gives its runs
/// their G(t), `monte_carlo::Space::g_profile`).
fn templates(cfg: &CertifyConfig) -> [Run; 2] {
    let v = VehicleData::case_study();
    let mut plant = Plant::constant_g(cfg.g.lerp(0.5), cfg.tau_a.lerp(0.5));
    plant.vehicle.delta_max = cfg.delta_max;
    let run = |id: &str, command, t_end, convergence| Run {
        id: id.to_string(),
        autopilot: cfg.autopilot,
        plant,
        command,
        x0: PlantState::default(),
        t_end,
        convergence,
        sample: Vec::new(),
    };
    [
        run("constant", Command::Constant(0.0), T_REGULATION, Convergence::regulation()),
        run(
            "program",
            Command::Program(PitchProgram { t_end: v.tf, ..PitchProgram::default() }),
            v.tf,
            Convergence::tracking(),
        ),
    ]
}

impl Plan {
    /// Designs (lv-reference), reads the FMU's own design back, and builds the setups.
    pub fn new(cfg: &CertifyConfig) -> Result<Self> {
        let bx = cfg.design_box();
        let h = cfg.step;
        let d = design_box(&bx, h, Variant::Paper)?;
        let (gain_set, gain_set_why) = match cfg.autopilot {
            AutopilotKind::Backstepping => cfg.gain_set(),
            _ => (GainSet::Sampled, "lv_pd: no gain set"),
        };
        let memoryless = design_sampled_for(d.pd.kp, d.pd.kd, bx.g, bx.tau_a, h, BOX_SAMPLED_MARGIN, cfg.theta_err_max);
        let scheduled = design_scheduled(d.pd.kp, d.pd.kd, bx.g, bx.tau_a, h, BOX_SAMPLED_MARGIN);
        let braking = design_braking(d.pd.kp, d.pd.kd, bx.g, bx.tau_a, h, bx.delta_max, cfg.theta_err_max);
        let reference_sampled = match gain_set {
            GainSet::Scheduled => scheduled,
            GainSet::Braking => braking,
            _ => memoryless,
        };
        let mut gains = Gains {
            pd_exact: d.pd,
            pd: Pd { kp: d.pd.kp, kd: d.pd.kd },
            kappa: d.kappa.clone(),
            sampled: memoryless,
            scheduled,
            braking,
            ..Gains::case_study(Variant::Paper)
        };
        let manual = cfg.kappa_1.is_some();
        if let Some(k) = cfg.kappa_1 {
            for s in [&mut gains.sampled, &mut gains.scheduled, &mut gains.braking] {
                s.kappa_1 = k;
                s.kappa[0] = k;
            }
        }
        let fmu_dir = cfg.fmu_dir.clone();
        master::fmu_paths(&fmu_dir, cfg.autopilot)?;
        let designed_on_fmu = !manual && cfg.autopilot == AutopilotKind::Backstepping;
        let base = Setup {
            set: SampleSet::I3,
            autopilot: cfg.autopilot,
            engine: Engine::Fmu,
            gains,
            gain_set,
            gains_name: if manual { "manual" } else { "box" },
            step: Some(h),
            // The metrics are the extremes over every communication step (RunExtremes), whatever
            // is recorded; rows every ~0.05 s, a multiple of h (an output point between two
            // communication points would shorten a step).
            output_step: h * (0.05 / h).round().max(1.0),
            fmu_dir: Some(fmu_dir),
            solver: Solver::Auto,
            w_form: false,
            tol: EngineOptions::default().tol,
            design_box: (!manual).then_some(bx),
            fmu_params: if designed_on_fmu { vec![("theta_err_max", cfg.theta_err_max)] } else { Vec::new() },
            space: None,
        };
        let [constant, program] = templates(cfg);
        let fmu_design = read_fmu_design(&base, &constant)?;
        // The reference engine flies the gains the FMU computed (R4 compares the loops; the
        // designs are compared in the certificate's `gains` section).
        let mut gains = base.gains.clone();
        gains.pd = Pd { kp: fmu_design.kp, kd: fmu_design.kd };
        if let Some(k) = fmu_design.kappa_sampled_1 {
            let s = match gain_set {
                GainSet::Scheduled => &mut gains.scheduled,
                GainSet::Braking => &mut gains.braking,
                _ => &mut gains.sampled,
            };
            s.kappa_1 = k;
            s.kappa[0] = k;
        }
        let bounds = sample_box(cfg);
        let commands = [("constant", constant), ("program", program)]
            .into_iter()
            .map(|(name, template)| {
                let g_profile = (name == "program").then_some(cfg.g);
                let space = Space { template, bounds, g_profile };
                let fmu = Setup { gains: gains.clone(), space: Some(space), ..base.clone() };
                let reference = Setup { engine: Engine::Reference, fmu_dir: None, ..fmu.clone() };
                CommandSetup { name, g_profile: name == "program", fmu, reference }
            })
            .collect();
        Ok(Self {
            reference_design: d,
            reference_sampled,
            fmu_design,
            gain_set,
            gain_set_why,
            mode: if manual { "manual" } else { "designed" },
            commands,
        })
    }
}

/// One co-simulation step at h on `run`, then the autopilot's calculatedParameters.
fn read_fmu_design(setup: &Setup, run: &Run) -> Result<FmuDesign> {
    let Some(dir) = &setup.fmu_dir else { bail!("no FMU directory") };
    let h = setup.step.unwrap_or(lv_reference::case_study::SAMPLED_DESIGN_STEP);
    let (p, a) = master::fmu_paths(dir, setup.autopilot)?;
    let mut m = Master::load(&p, &a)?;
    let opts = MasterOptions { steps: StepPolicy::Fixed(h), output_step: h, gain_set: setup.gain_set };
    let what = || {
        format!(
            "the autopilot FMU {} refused the parameters of the certificate (the box, the step, gain_set and \
             theta_err_max from --box, --step, --gain-set, --theta-err-max)",
            a.display()
        )
    };
    m.initialize(run, &setup.gains, &opts, &setup.fmu_overrides()).with_context(what)?;
    if let Some(e) = m.run(h, &run.convergence, &opts).error {
        return Err(anyhow::anyhow!("{e}")).with_context(what);
    }
    let ap = &mut m.autopilot;
    let real = |ap: &mut master::Slave, n: &str| ap.variable(n).map(|_| ap.get(n)).transpose();
    let int = |ap: &mut master::Slave, n: &str| ap.variable(n).map(|_| ap.get_integer(n)).transpose();
    Ok(FmuDesign {
        kp: ap.get("kp")?,
        kd: ap.get("kd")?,
        kappa_sampled_1: real(ap, "kappa_sampled_1")?,
        rho_sampled: real(ap, "rho_sampled")?,
        h_design: real(ap, "h_design")?,
        gains: int(ap, "gains")?,
        gain_set: int(ap, "gain_set")?,
        sampled_rule: int(ap, "sampled_rule")?,
    })
}

/// Where a run of the certificate comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    Sample,
    Corner,
    Search,
}

/// The worst point of one metric under one command: the FMU's row and the reference's there.
#[derive(Debug, Clone, serde::Serialize)]
pub struct WorstPoint {
    pub metric: &'static str,
    pub source: Source,
    pub fmu: Row,
    pub reference: Row,
}

/// One command's runs.
pub struct CommandResult {
    pub name: &'static str,
    /// Monte Carlo samples, then the corners (runs.csv's rows of this command).
    pub samples: Vec<Row>,
    pub corners: Vec<Row>,
    /// The extras of the samples, then of the corners (the order of `samples`, `corners`).
    pub extras: Vec<Extra>,
    /// The runs flown (samples, then corners), for the figures.
    pub runs: Vec<Run>,
    /// The 16 corners with Δc one step late.
    pub late_corners: Vec<Flown>,
    /// The command's tracking allowance of R7, rad ([`super::fly::tracking_allowance`]).
    pub tracking_allowance: f64,
    pub g_profile: bool,
    /// Per metric ([`METRICS`] order), every search's outcome.
    pub searches: Vec<Vec<Found>>,
    /// Per metric, the worst of samples, corners and searches, with the reference re-run.
    pub worst: Vec<WorstPoint>,
    pub convergence: Convergence,
    pub t_end: f64,
}

/// Everything measured.
pub struct Results {
    pub commands: Vec<CommandResult>,
    /// R8: the margins over the box.
    pub margins: MarginGrid,
    pub threads: usize,
    /// Wall time of the Monte Carlo and corners, of the searches and re-runs, and in all, s.
    pub wall_runs_s: f64,
    pub wall_search_s: f64,
    pub wall_s: f64,
}

/// Runs the Monte Carlo and the corners of every command (streamed to `<out>/runs.csv`), then
/// the searches and the reference re-runs.
pub fn execute(cfg: &CertifyConfig, plan: &Plan) -> Result<Results> {
    let t0 = Instant::now();
    let threads = cfg.threads();
    let sink = RowSink::create(&cfg.out.join("runs.csv"), &SPACE_PARAMS)
        .with_context(|| format!("--out {}: cannot write there", cfg.out.display()))?;
    let per_command = cfg.samples + 16;
    let bar = progress_bar((plan.commands.len() * (per_command + 16 + METRICS.len())) as u64);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let (g_lo, tau_hi) = (cfg.g.lo, cfg.tau_a.hi);
    let mut runs_done = Vec::new();
    for (c, cs) in plan.commands.iter().enumerate() {
        let Some(space) = &cs.fmu.space else { bail!("command {} without a sample space", cs.name) };
        let all: Vec<Run> = cs.fmu.runs(cfg.samples, cfg.seed).into_iter().chain(space.corners()).collect();
        let indexed: Vec<(usize, Run)> =
            all.iter().enumerate().map(|(i, r)| (c * per_command + i, r.clone())).collect();
        let (mut rows, extras): (Vec<Row>, Vec<Extra>) =
            fly_all(&cs.fmu, &indexed, false, &pool, Some(&sink), &bar, g_lo, tau_hi)?
                .into_iter()
                .map(|f| (f.row, f.extra))
                .unzip();
        let corners = rows.split_off(cfg.samples);
        let late_runs: Vec<(usize, Run)> = indexed[cfg.samples..]
            .iter()
            .map(|(i, r)| (*i, Run { id: format!("{}-late", r.id), ..r.clone() }))
            .collect();
        let late = fly_all(&cs.fmu, &late_runs, true, &pool, None, &bar, g_lo, tau_hi)?;
        runs_done.push((rows, corners, extras, all, late));
    }
    let fd = &plan.fmu_design;
    let k = feedback(cfg.autopilot, plan.gain_set, fd.kp, fd.kd, fd.kappa_sampled_1)?;
    let margins = MarginGrid::new(cfg.g, cfg.tau_a, cfg.step, k);
    let wall_runs_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    // Every (command, metric) search at once (each with its starts in parallel), so that the
    // threads stay busy when one search converges early.
    let mut commands = Vec::new();
    for (cs, (samples, corners, extras, all, late)) in plan.commands.iter().zip(runs_done) {
        let Some(space) = &cs.fmu.space else { bail!("command {} without a sample space", cs.name) };
        let pool_rows: Vec<Row> = samples.iter().chain(&corners).cloned().collect();
        let template = space.run_at(&pool_rows[0].params, format!("{}-search", cs.name));
        commands.push((cs, samples, corners, pool_rows, template, (extras, all, late)));
    }
    let jobs: Vec<(usize, usize)> = (0..commands.len()).flat_map(|c| (0..METRICS.len()).map(move |k| (c, k))).collect();
    let done: Vec<(Vec<Found>, WorstPoint)> = pool.install(|| {
        use rayon::prelude::*;
        jobs.par_iter()
            .map(|&(c, k)| -> Result<(Vec<Found>, WorstPoint)> {
                let (cs, _, corners, pool_rows, template, _) = &commands[c];
                // The corners were run with the samples (row k at corner k of search::box_corners).
                let at_corners = search::corners_found(corners, k);
                let found = search::search_from_corners(
                    &cs.fmu,
                    template,
                    pool_rows,
                    at_corners,
                    k,
                    cfg.search_starts,
                    cfg.search_evals,
                )?;
                let mut candidates: Vec<Row> = pool_rows.clone();
                candidates.extend(found.iter().map(|f| f.row.clone()));
                let Some(w) = worst_rows(&candidates, k, 1).first().map(|r| (*r).clone()) else { bail!("no runs") };
                let source = if w.id.ends_with("-search") {
                    Source::Search
                } else if corners.iter().any(|r| r.id == w.id) {
                    Source::Corner
                } else {
                    Source::Sample
                };
                let run = cs.fmu.run_at(&Run { id: w.id.clone(), ..template.clone() }, &w.params);
                // Every run of the program (samples, corners, searches) flies its G(t): the
                // space's runs carry it (monte_carlo::Space::g_profile).
                let reference =
                    cs.reference.sample(w.index, &run).with_context(|| format!("reference re-run of {}", w.id))?;
                bar.inc(1);
                Ok((found, WorstPoint { metric: METRICS[k], source, fmu: w, reference }))
            })
            .collect::<Result<Vec<_>>>()
    })?;
    let mut done = done.into_iter();
    let commands = commands
        .into_iter()
        .map(|(cs, samples, corners, _, template, (extras, runs, late_corners))| {
            let (searches, worst) = done.by_ref().take(METRICS.len()).unzip();
            let (convergence, t_end) = (template.convergence, template.t_end);
            let tracking_allowance = super::fly::tracking_allowance(&template.command, cfg.g.lo);
            CommandResult {
                name: cs.name,
                samples,
                corners,
                extras,
                runs,
                late_corners,
                tracking_allowance,
                g_profile: cs.g_profile,
                searches,
                worst,
                convergence,
                t_end,
            }
        })
        .collect();
    bar.finish_and_clear();
    Ok(Results {
        commands,
        margins,
        threads,
        wall_runs_s,
        wall_search_s: t1.elapsed().as_secs_f64(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}
