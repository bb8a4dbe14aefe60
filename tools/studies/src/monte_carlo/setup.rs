//! [`Setup`]: everything one sample of `lvfmu monte-carlo` (and `lvfmu certify`) needs, resolved
//! from the arguments, and how one sample is simulated and measured on each engine;
//! [`WorkerCache`]: what a worker thread reuses from sample to sample.

use anyhow::{bail, ensure, Context, Result};
use std::path::PathBuf;
use std::time::Instant;

use lv_reference::autopilot::Pd;
use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains, Solver, SAMPLED_DESIGN_STEP};
use lv_reference::design::backstepping::Variant;
use lv_reference::design::sampled::H_DOMAIN;
use lv_reference::design::{design_box, DesignBox};
use lv_reference::integrate::{Radau5, Tolerances};
use lv_reference::plant::Plant;
use lv_reference::scenario::{AutopilotKind, Run};
use lv_reference::sim::{simulate_pitch_w, summarize, RunSummary, Trajectory};

use crate::Engine;
use lv_cosim::master::{self, MasterCache, MasterOptions, StepPolicy};
use lv_cosim::me_master::{MeCache, MeOptions};

use super::{search, Config, GainChoice, Row, SampleSet, Space, SPACE_PARAMS};

/// Everything one sample needs, resolved from the arguments.
#[derive(Clone)]
pub struct Setup {
    pub set: SampleSet,
    pub autopilot: AutopilotKind,
    pub engine: Engine,
    pub gains: Gains,
    pub gain_set: GainSet,
    pub gains_name: &'static str,
    /// Communication step (fmu), or the reference's sampled-loop step.
    pub step: Option<f64>,
    pub output_step: f64,
    pub fmu_dir: Option<PathBuf>,
    /// Reference engine, continuous loop: the integrator and its tolerances.
    pub solver: Solver,
    /// The w-form pitch loop instead of the Δ-form closed loop (the default where it applies;
    /// `--delta-form` turns it off).
    pub w_form: bool,
    pub tol: Tolerances,
    /// `--gains box`: the box the gains were designed on (on the FMUs, lv_backstepping designs
    /// its own gains from it: [`Setup::fmu_overrides`]).
    pub design_box: Option<DesignBox>,
    /// Set on the autopilot FMU after [`Setup::fmu_overrides`]' box parameters (e.g.
    /// `theta_err_max`, by `lvfmu certify`); empty for `lvfmu monte-carlo`.
    pub fmu_params: Vec<(&'static str, f64)>,
    /// A sample space of its own instead of the set's (`lvfmu certify`): its box, runs and
    /// parameter names replace the set's.
    pub space: Option<Space>,
}

impl Setup {
    pub fn from_config(a: &Config) -> Result<Self> {
        let autopilot = a.autopilot.unwrap_or_else(|| a.set.figure().runs(1, 0)[0].autopilot);
        ensure!(
            a.output_step.is_finite() && a.output_step > 0.0,
            "--output-step {}: expected an interval > 0 s",
            a.output_step
        );
        if let Some(h) = a.step {
            ensure!(h.is_finite() && (1e-5..=0.1).contains(&h), "--step {h}: expected 1e-5 <= h <= 0.1 s");
        }
        ensure!(
            !(a.engine == Engine::FmuMe && a.step.is_some()),
            "--step with --engine fmu-me: the Model Exchange master integrates the continuous loop (no \
             communication step; --output-step sets the recorded points)"
        );
        ensure!(
            !(a.engine == Engine::FmuMe
                && autopilot == AutopilotKind::Backstepping
                && matches!(a.set, SampleSet::I1 | SampleSet::I2)),
            "--engine fmu-me with backstepping on {}: tau_a = 0 there, so lv_backstepping's input `delta` equals its \
             output `delta_c` (an algebraic loop the Model Exchange master does not solve); use I3 or I4",
            a.set.name()
        );
        let step = match a.engine {
            Engine::Fmu => Some(a.step.unwrap_or(SAMPLED_DESIGN_STEP)),
            Engine::Reference => a.step,
            Engine::FmuMe => None,
        };
        let gains_arg = a.gains.unwrap_or(match a.engine {
            // The FMU as dropped in designs its own gains: lv_backstepping on its default box;
            // lv_pd and lv_adaptive_pd fly the case study's design, as before.
            Engine::Fmu if autopilot == AutopilotKind::Backstepping => GainChoice::Default,
            Engine::Fmu => GainChoice::Sampled,
            Engine::Reference | Engine::FmuMe => GainChoice::Paper,
        });
        ensure!(
            !(gains_arg == GainChoice::Default && autopilot != AutopilotKind::Backstepping),
            "--gains default: only lv_backstepping designs its own gains on its box (--autopilot backstepping); \
             lv_pd and lv_adaptive_pd fly the case study's gains without --gains"
        );
        let mut gains = Gains::case_study(Variant::Paper);
        ensure!(
            !(gains_arg == GainChoice::Default && a.engine != Engine::Fmu && a.step.is_none()),
            "--gains default: the FMUs' default gain set is a sampled-loop design; give --step (reference engine) \
             or use --engine fmu"
        );
        // `default`: the FMU's own design on its default box (= `box` on the paper's box).
        let bx = if gains_arg == GainChoice::Default { Some(DesignBox::case_study()) } else { a.design_box };
        ensure!(
            a.design_box.is_none() || gains_arg == GainChoice::Box,
            "--box needs --gains box (the box the gains are designed on)"
        );
        if let (GainChoice::Box | GainChoice::Default, Some(h)) = (gains_arg, step) {
            ensure!(
                H_DOMAIN.contains(h),
                "--step {h}: the {} gains are designed for {} s <= h <= {} s (lv-reference design::sampled)",
                gains_arg.name(),
                H_DOMAIN.lo,
                H_DOMAIN.hi
            );
        }
        if let (GainChoice::Sampled | GainChoice::Scheduled | GainChoice::Braking, Some(h)) = (gains_arg, step) {
            // The sampled sets are designed for the step the loop is sampled at (at 10 ms, and on
            // a continuous loop: Gains::case_study's own sets, bit for bit).
            ensure!(
                H_DOMAIN.contains(h),
                "--step {h}: the {} gain set is designed for {} s <= h <= {} s (lv-reference design::sampled)",
                gains_arg.name(),
                H_DOMAIN.lo,
                H_DOMAIN.hi
            );
            gains = gains.with_sampled_step(h);
            let set = match gains_arg {
                GainChoice::Scheduled => GainSet::Scheduled,
                GainChoice::Braking => GainSet::Braking,
                _ => GainSet::Sampled,
            };
            gains.certify_sampled(set, h).map_err(anyhow::Error::msg)?;
        }
        let gain_set = match gains_arg {
            GainChoice::Paper => GainSet::Paper,
            GainChoice::Sampled => GainSet::Sampled,
            GainChoice::Scheduled => GainSet::Scheduled,
            GainChoice::Braking => GainSet::Braking,
            GainChoice::Box | GainChoice::Default => {
                let Some(bx) = bx else { bail!("--gains box needs --box G_min,G_max,tau_a_min,tau_a_max") };
                ensure!(autopilot != AutopilotKind::AdaptivePd, "--gains box: the adaptive PD has no box design");
                let d = design_box(&bx, step.unwrap_or(SAMPLED_DESIGN_STEP), Variant::Paper)?;
                gains = Gains {
                    pd_exact: d.pd,
                    pd: Pd { kp: d.pd.kp, kd: d.pd.kd },
                    kappa: d.kappa,
                    sampled: d.sampled,
                    scheduled: d.scheduled,
                    braking: d.braking,
                    ..gains
                };
                // lv_backstepping's default (braking) set on a sampled loop, certified by
                // design_box at the step; the continuous κ otherwise.
                if step.is_some() {
                    GainSet::Braking
                } else {
                    GainSet::Paper
                }
            }
        };
        ensure!(
            !(a.engine == Engine::Fmu && gain_set == GainSet::Paper && autopilot == AutopilotKind::Backstepping),
            "--gains paper with --engine fmu: the paper's κ (up to 1e98) blow up under a sample-and-hold master; \
             use the reference engine's continuous loop"
        );
        let gains_name = gains_arg.name();
        // The w form applies to the continuous backstepping loop under a constant command; there
        // it is the default (same verdicts as the Δ form on 10⁴ samples of I3, far faster).
        let w_applies = a.engine == Engine::Reference
            && step.is_none()
            && !matches!(gain_set, GainSet::Scheduled | GainSet::Braking)
            && autopilot == AutopilotKind::Backstepping
            && matches!(a.set, SampleSet::I1 | SampleSet::I3);
        ensure!(
            !(a.w_form || a.delta_form) || w_applies,
            "--{}: the reference engine's continuous loop, backstepping, on I1 or I3 (constant command)",
            if a.w_form { "w-form" } else { "delta-form" }
        );
        let fmu_dir = match a.engine {
            Engine::Fmu | Engine::FmuMe => {
                let d = a.fmu_dir.clone().context("engines fmu and fmu-me need the FMUs' directory (--fmu-dir)")?;
                master::fmu_paths(&d, autopilot)?;
                Some(d)
            }
            Engine::Reference => None,
        };
        Ok(Self {
            set: a.set,
            autopilot,
            engine: a.engine,
            gains,
            gain_set,
            gains_name,
            step,
            output_step: a.output_step,
            fmu_dir,
            solver: Solver::Auto,
            tol: EngineOptions::default().tol,
            w_form: w_applies && !a.delta_form,
            design_box: if matches!(gains_arg, GainChoice::Box | GainChoice::Default) { bx } else { None },
            fmu_params: Vec::new(),
            space: None,
        })
    }

    /// What the FMU engine (co-simulation) sets on the autopilot after the registry's parameters: with
    /// `--gains box` on lv_backstepping, `gains` = 0 (designed) and the box's design parameters,
    /// so that the FMU designs kp, kd, κ1..κ10 and the sampled κ1 itself (the registry's manual
    /// gains, also the box's design, are then unused). Nothing otherwise (lv_pd flies the box's
    /// kp, kd as manual gains). Then [`Setup::fmu_params`].
    pub fn fmu_overrides(&self) -> Vec<(&'static str, f64)> {
        let mut v = match (&self.design_box, self.autopilot) {
            (Some(b), AutopilotKind::Backstepping) => master::backstepping_box_parameters(b),
            _ => Vec::new(),
        };
        v.extend_from_slice(&self.fmu_params);
        v
    }

    /// The set's runs (the seed's samples; those of [`Setup::space`] if any), with this setup's
    /// autopilot.
    pub fn runs(&self, samples: usize, seed: u64) -> Vec<Run> {
        let mut runs = match &self.space {
            Some(s) => s.runs(samples, seed),
            None => self.set.figure().runs(samples, seed),
        };
        for r in &mut runs {
            r.autopilot = self.autopilot;
        }
        runs
    }

    /// The box the samples are drawn from, in the order of [`Setup::param_names`].
    pub fn sample_box(&self) -> Vec<lv_reference::params::Interval> {
        self.space.as_ref().map_or_else(|| search::set_box(self.set), |s| s.bounds.to_vec())
    }

    /// A run of the set at a point of its box (the sample's parameter names, in the set's order;
    /// with a [`Setup::space`], its run at that point, named as `template`).
    pub fn run_at(&self, template: &Run, params: &[f64]) -> Run {
        if let Some(s) = &self.space {
            return Run { autopilot: self.autopilot, ..s.run_at(params, template.id.clone()) };
        }
        let mut r = template.clone();
        let tau = params.get(3).copied().unwrap_or(0.0);
        r.x0.theta = params[0];
        r.x0.q = params[1];
        r.plant = match self.set {
            SampleSet::I1 => Plant::constant_g(params[2], 0.0),
            SampleSet::I3 => Plant::constant_g(params[2], tau),
            SampleSet::I2 => Plant::time_varying(params[2], 0.0),
            SampleSet::I4 => Plant::time_varying(params[2], tau),
        };
        for (s, &x) in r.sample.iter_mut().zip(params) {
            s.1 = x;
        }
        r
    }

    /// Simulates one run: its trajectory and summary (the FMU error, if any, in the trajectory's
    /// completion: a stopped co-simulation or ME run is not completed). Engines fmu, fmu-me:
    /// fresh FMU instances.
    pub fn simulate(&self, run: &Run) -> Result<(Trajectory, RunSummary)> {
        self.simulate_with(run, &mut WorkerCache::new())
    }

    /// [`Setup::simulate`], engines fmu and fmu-me on the FMUs of `cache` (a worker thread's,
    /// reused from sample to sample).
    pub fn simulate_with(&self, run: &Run, cache: &mut WorkerCache) -> Result<(Trajectory, RunSummary)> {
        match self.engine {
            Engine::Reference if self.w_form => {
                let law = self.gains.backstepping_law_with(self.gain_set);
                let theta_c = run.command.theta_c(0.0);
                let traj = simulate_pitch_w(
                    run.plant,
                    &law,
                    theta_c,
                    &run.x0,
                    run.t_end,
                    &run.convergence,
                    self.output_step,
                    &mut Radau5::new(self.tol),
                );
                let s = summarize(&traj);
                Ok((traj, s))
            }
            Engine::Reference => {
                let opts = EngineOptions {
                    dt_out: self.output_step,
                    sampled: self.step,
                    gain_set: self.gain_set,
                    solver: self.solver,
                    tol: self.tol,
                };
                Ok(execute(run, &self.gains, &opts))
            }
            Engine::Fmu => {
                let Some(dir) = &self.fmu_dir else { bail!("engine fmu without an FMU directory") };
                let opts = MasterOptions {
                    steps: StepPolicy::Fixed(self.step.unwrap_or(SAMPLED_DESIGN_STEP)),
                    output_step: self.output_step,
                    gain_set: self.gain_set,
                };
                let r = cache.cosim.simulate(dir, run, &self.gains, &opts, &self.fmu_overrides())?;
                let s = summarize(&r.traj);
                Ok((r.traj, s))
            }
            Engine::FmuMe => {
                let Some(dir) = &self.fmu_dir else { bail!("engine fmu-me without an FMU directory") };
                let opts = MeOptions { tol: self.tol, output_step: self.output_step, gain_set: self.gain_set };
                let r = cache.me.simulate(dir, run, &self.gains, &opts)?;
                let s = summarize(&r.traj);
                Ok((r.traj, s))
            }
        }
    }

    /// One sample: simulated, measured, timed (engines fmu, fmu-me: fresh FMU instances).
    pub fn sample(&self, index: usize, run: &Run) -> Result<Row> {
        self.sample_with(index, run, &mut WorkerCache::new())
    }

    /// [`Setup::sample`] on a worker thread's reused FMUs.
    pub fn sample_with(&self, index: usize, run: &Run, cache: &mut WorkerCache) -> Result<Row> {
        let t0 = Instant::now();
        let (_, s) = self.simulate_with(run, cache)?;
        Ok(Row::from_summary(index, run, &s, t0.elapsed().as_secs_f64()))
    }

    /// The names of the set's parameters (runs.csv's columns after `id`).
    pub fn param_names(&self) -> Vec<&'static str> {
        if self.space.is_some() {
            return SPACE_PARAMS.to_vec();
        }
        self.set.figure().runs(1, 0)[0].sample.iter().map(|p| p.0).collect()
    }
}

/// What a worker thread keeps from sample to sample: the co-simulation master (engine fmu) and
/// the Model Exchange FMU pair (engine fmu-me), each loaded on first use and then reset
/// (fmi2Reset) for the next sample. Not `Send`: FMU instances stay on their thread.
#[derive(Default)]
pub struct WorkerCache {
    pub cosim: MasterCache,
    pub me: MeCache,
}

impl WorkerCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// FMU pairs loaded so far (co-simulation and Model Exchange).
    pub fn loads(&self) -> usize {
        self.cosim.loads + self.me.loads
    }
}
