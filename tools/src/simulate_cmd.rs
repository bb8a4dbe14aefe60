//! `lvfmu simulate`: one run of a scenario, with the FMUs or the reference engine, as a CSV.

use anyhow::{bail, ensure, Context};

use lv_reference::autopilot::Pd;
use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains, SAMPLED_DESIGN_STEP};
use lv_reference::design::design_box;
use lv_reference::scenario::{AutopilotKind, Run};
use lv_reference::sim::summarize;

use crate::args::{fmu_dir_for, SimulateArgs};
use lv_cosim::{master, me_master};
use lv_studies::Engine;

/// `lvfmu simulate`.
pub fn simulate(a: SimulateArgs) -> anyhow::Result<()> {
    let step = a.step;
    ensure!(step.is_finite() && step > 0.0, "--step {step}: expected a step > 0 s");
    if a.ssp.ssp.is_some() {
        return crate::commands::ssp_simulate(&a.ssp, step, &a.out);
    }
    let Some(scenario) = a.scenario.map(|s| s.0) else { bail!("--scenario or --ssp is required") };
    let runs = scenario.runs(a.samples, a.seed);
    ensure!(
        !runs.is_empty(),
        "scenario `{scenario}` has no closed-loop run (fig2 is the step response of Eq 58; see `lvfmu case-study`)"
    );
    let Some(mut run) = runs.get(a.sample).cloned() else {
        bail!("--sample {}: scenario `{scenario}` has {} runs (0..{})", a.sample, runs.len(), runs.len() - 1);
    };
    if let Some(ap) = a.autopilot {
        run.autopilot = ap.0;
    }
    ensure!(
        run.autopilot != AutopilotKind::Backstepping || run.plant.tau_a > 0.0,
        "backstepping needs an actuator with tau_a > 0 (scenario `{scenario}` has tau_a = 0)"
    );
    // Without --gain-set a sampled loop flies what lv_backstepping flies as dropped in: its default
    // gain set, the braking set (gain_set 3); the continuous loop flies the paper's κ.
    let gain_set = match a.gain_set {
        Some(g) => g.0,
        None if a.sampled || a.engine.0 == Engine::Fmu => {
            if run.autopilot == AutopilotKind::Backstepping {
                lv_studies::certify::default_gain_set().0
            } else {
                GainSet::Sampled
            }
        }
        None => GainSet::Paper,
    };
    let mut gains = Gains::case_study(a.variant.0);
    if let Some(bx) = a.design_box.design_box()? {
        ensure!(
            a.engine.0 == Engine::Reference,
            "--box needs --engine reference: the FMU master sets only kp, kd on the autopilot FMU, so the \
             FMU's κ would stay the case study's"
        );
        ensure!(
            run.autopilot != AutopilotKind::AdaptivePd,
            "--box designs the PD and backstepping gains; the adaptive PD has no box design"
        );
        // The sampled set is designed for the step the loop is sampled at (10 ms otherwise).
        let h = if a.sampled { step } else { SAMPLED_DESIGN_STEP };
        let d = design_box(&bx, h, a.variant.0)?;
        eprintln!(
            "gains designed on the box G in [{}, {}], tau_a in [{}, {}], delta_max {} rad (h = {h} s): kp = {:.6}, \
             kd = {:.6}, kappa_1 = {:.4e}, sampled kappa_1 = {:.6}",
            bx.g.lo,
            bx.g.hi,
            bx.tau_a.lo,
            bx.tau_a.hi,
            bx.delta_max,
            d.pd.kp,
            d.pd.kd,
            d.kappa.kappa[0],
            d.sampled.kappa[0]
        );
        gains =
            Gains { pd_exact: d.pd, pd: Pd { kp: d.pd.kp, kd: d.pd.kd }, kappa: d.kappa, sampled: d.sampled, ..gains };
    }
    let dt_out = a.output_step.unwrap_or(step);
    ensure!(dt_out.is_finite() && dt_out > 0.0, "--output-step {dt_out}: expected an interval > 0 s");
    match a.engine.0 {
        Engine::Fmu => return simulate_fmu(&a, &run, &gains, gain_set, dt_out),
        Engine::FmuMe => return simulate_fmu_me(&a, &run, &gains, gain_set, dt_out),
        Engine::Reference => {}
    }
    ensure!(a.step_schedule.is_none(), "--step-schedule needs --engine fmu");
    let out = &a.out;
    let opts = EngineOptions { dt_out, sampled: a.sampled.then_some(step), gain_set, ..EngineOptions::default() };
    let (traj, summary) = execute(&run, &gains, &opts);
    std::fs::write(out, traj.to_csv()).with_context(|| format!("cannot write {}", out.display()))?;
    eprintln!(
        "{}: {} ({}), converged = {}, tracking error {:.3e} deg, max |delta| {:.3} deg, {} steps",
        run.id,
        run.autopilot.name(),
        out.display(),
        summary.converged,
        summary.tracking_error.to_degrees(),
        summary.max_abs_delta.to_degrees(),
        traj.stats.accepted
    );
    if let Some(e) = traj.error {
        bail!("integration stopped early: {e} (partial CSV written)");
    }
    Ok(())
}

/// `--engine fmu`: the run co-simulated by the master.
fn simulate_fmu(a: &SimulateArgs, run: &Run, gains: &Gains, gain_set: GainSet, dt_out: f64) -> anyhow::Result<()> {
    let steps = match &a.step_schedule {
        Some(s) => master::StepPolicy::parse_schedule(s)?,
        None => master::StepPolicy::Fixed(a.step),
    };
    let opts = master::MasterOptions { steps, output_step: dt_out, gain_set };
    let dir = fmu_dir_for(a.fmu_dir.clone(), a.fmi_version.0)?;
    let r = master::simulate(&dir, run, gains, &opts)?;
    let out = &a.out;
    std::fs::write(out, r.traj.to_csv()).with_context(|| format!("cannot write {}", out.display()))?;
    let summary = summarize(&r.traj);
    eprintln!(
        "{}: {} via FMUs ({}), converged = {}, tracking error {:.3e} deg, max |delta| {:.3} deg, {} communication \
         steps, {:.2} s ({:.2} s in FMU calls)",
        run.id,
        run.autopilot.name(),
        out.display(),
        summary.converged,
        summary.tracking_error.to_degrees(),
        summary.max_abs_delta.to_degrees(),
        r.steps,
        r.wall.as_secs_f64(),
        r.fmu_time.as_secs_f64()
    );
    if let Some(e) = r.error {
        bail!("co-simulation stopped early: {e} (partial CSV written)");
    }
    Ok(())
}

/// `--engine fmu-me`: the run through the separate Model Exchange FMUs, coupled by
/// [`me_master`] (Radau IIA, the reference engine's tolerances; rows every --output-step, or
/// --step).
fn simulate_fmu_me(a: &SimulateArgs, run: &Run, gains: &Gains, gain_set: GainSet, dt_out: f64) -> anyhow::Result<()> {
    ensure!(!a.sampled, "--sampled is the reference engine's sample-and-hold loop; --engine fmu-me is continuous");
    ensure!(a.step_schedule.is_none(), "--step-schedule needs --engine fmu");
    let opts = me_master::MeOptions { output_step: dt_out, gain_set, ..me_master::MeOptions::default() };
    let dir = fmu_dir_for(a.fmu_dir.clone(), a.fmi_version.0)?;
    let r = me_master::simulate(&dir, run, gains, &opts)?;
    let out = &a.out;
    std::fs::write(out, r.traj.to_csv()).with_context(|| format!("cannot write {}", out.display()))?;
    let summary = summarize(&r.traj);
    let s = r.stats;
    eprintln!(
        "{}: {} via Model Exchange FMUs ({}), converged = {}, tracking error {:.3e} deg, max |delta| {:.3} deg; \
         Radau IIA (rtol {:e}, atol {:e}, Jacobian from {}): {} steps ({} rejected), {} right-hand sides, {} \
         Jacobians, {} LU; {} trial points refused by an FMU; {:.2} s ({:.2} s in FMU calls)",
        run.id,
        run.autopilot.name(),
        out.display(),
        summary.converged,
        summary.tracking_error.to_degrees(),
        summary.max_abs_delta.to_degrees(),
        opts.tol.rtol,
        opts.tol.atol,
        if r.analytic_jacobian { "directional derivatives" } else { "finite differences" },
        s.accepted,
        s.rejected,
        s.rhs_evals,
        s.jac_evals,
        s.lu_decomps,
        r.refused,
        r.wall.as_secs_f64(),
        r.fmu_time.as_secs_f64()
    );
    if let Some(e) = r.error {
        bail!("Model Exchange run stopped early: {e} (partial CSV written)");
    }
    Ok(())
}
