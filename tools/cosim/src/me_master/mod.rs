//! The coupled Model Exchange master (`--engine fmu-me`): the registry's plant and the run's
//! autopilot as separate **Model Exchange** FMUs (the packaged `.fmu` files, loaded with fmi-rs's
//! `FMU2<ME>`), their continuous states stacked `[plant…, autopilot…]` and integrated by the
//! reference crate's Radau IIA ([`lv_reference::integrate::Radau5`]) with a Jacobian assembled
//! from the FMUs' directional derivatives and the connections ([`Coupled`]).
//!
//! This is how the paper's κ (up to 1e98) run through separate FMUs: a sample-and-hold master
//! cannot fly them (they need a step below 2e-11 s), a stiff solver on the coupled system can.
//!
//! # Connections (by name, as the co-simulation master's)
//!
//! ```text
//! plant.theta → autopilot.theta,  plant.q → autopilot.q,  plant.delta → autopilot.delta (backstepping)
//! θc(t) of the scenario → autopilot.theta_c,   autopilot.delta_c → plant.delta_c
//! ```
//!
//! The autopilot's `delta_c` is a direct feedthrough (backstepping: an algebraic law, no
//! states); with τa > 0 the plant's outputs do not depend on `delta_c`, so there is no algebraic
//! loop. An autopilot reading `delta` with τa = 0 (`delta` = `delta_c`) would be one: refused.
//!
//! # Run
//!
//! Initialization as the co-simulation master's (parameters from the registry, [`lv_fmus`]; the
//! plant leaves initialization mode first, its outputs at t = 0 go to the autopilot, which
//! leaves it), plus `delta_c_max` = the largest double on the plant (with the paper's κ,
//! Δc(0) ≈ −1e111 at Θ̃0 = 180 deg). Both FMUs then do the event iteration and enter
//! continuous-time mode; their FMU states are saved there (to come back after a refused trial
//! point, see [`Coupled`]). The integrator advances from output point to output point (every
//! `output_step`, as the reference engine's `sim::simulate`); at each output point the master
//! calls fmi2CompletedIntegratorStep (lv-reference's Radau has no per-step hook, so it is called
//! per output point, not per internal step — our FMUs do nothing there but report no event),
//! reads the event indicators (the plant's saturation corners) and, on a sign change or an
//! event request, runs the event iteration (fmi2EnterEventMode, fmi2NewDiscreteStates,
//! fmi2EnterContinuousTimeMode), restarting the integrator only if an FMU changed its states.
//! The solver is not stopped at the corners (as in the reference engine): the right-hand side
//! is continuous there.
//!
//! # Reuse (Monte Carlo)
//!
//! [`MeCache`] keeps a loaded pair from run to run: fmi2Reset on both, then the initialization
//! above with the next run's parameters ([`load_fmus`], [`initialize`]; `lvfmu monte-carlo
//! --engine fmu-me`, one pair per worker thread). A reused pair gives the rows of fresh FMUs
//! (tools/tests/lvfmu_suites/monte_carlo_me.rs).
//!
//! # Recording
//!
//! The rows of [`lv_reference::sim::COLUMNS`] at t = 0 and every output point, from the plant's
//! outputs and the Δc in effect: a [`Trajectory`] with the Radau's [`Stats`], as the reference
//! engine and the co-simulation master produce.

mod coupled;
mod fmu;

pub use coupled::{Coupled, PLANT_TO_AUTOPILOT};
pub use fmu::{EventResult, MeFmu};

use anyhow::{bail, Context, Result};
use lv_reference::case_study::{EngineOptions, GainSet, Gains};
use lv_reference::integrate::{Integrator, Radau5, SolveError, Stats, Tolerances};
use lv_reference::scenario::{AutopilotKind, Run};
use lv_reference::sim::{Record, Trajectory};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use crate::master::{autopilot_parameters, fmu_paths};

/// Settings of one coupled Model Exchange run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeOptions {
    /// Radau IIA tolerances (default: the reference engine's, rtol 1e-9, atol 1e-12).
    pub tol: Tolerances,
    /// Interval of the recorded rows, s.
    pub output_step: f64,
    /// Backstepping gain set (default: the paper's κ, `gain_set` = 1 on the FMU).
    pub gain_set: GainSet,
}

impl Default for MeOptions {
    fn default() -> Self {
        let r = EngineOptions::default();
        MeOptions { tol: r.tol, output_step: r.dt_out, gain_set: GainSet::Paper }
    }
}

/// One finished run.
pub struct MeResult {
    pub traj: Trajectory,
    /// Why the run stopped early (a solver failure with the last FMU refusal, or an FMU failure).
    pub error: Option<String>,
    /// The solver's work (steps, right-hand sides, Jacobians, LU decompositions).
    pub stats: Stats,
    /// Trial points refused by an FMU (see [`Coupled`]) and the last refusal.
    pub refused: usize,
    pub last_refusal: Option<String>,
    /// Event iterations run at output points (sign changes of the event indicators).
    pub events: usize,
    /// Whether the Jacobian came from directional derivatives (else finite differences).
    pub analytic_jacobian: bool,
    /// Time inside FMI calls of both FMUs, and their number (initialization included). The
    /// time is zero on a [`MeCache`]'s pair, which does not time its calls (for speed).
    pub fmu_time: Duration,
    pub fmi_calls: usize,
    /// Wall time of the whole run, loading included.
    pub wall: Duration,
}

/// The plant and autopilot ME instances of a run, initialized and in continuous-time mode.
pub struct Loaded {
    pub plant: MeFmu,
    pub autopilot: MeFmu,
}

/// The plant parameter that bounds |delta_c| (lv_plant: 1e6 rad by default; set to the largest
/// double here).
pub const DELTA_C_MAX: &str = "delta_c_max";

/// Loads the run's FMUs from `fmu_dir` and initializes them (module docs).
pub fn load(fmu_dir: &Path, run: &Run, gains: &Gains, opts: &MeOptions) -> Result<Loaded> {
    let l = load_fmus(fmu_dir, run.autopilot)?;
    initialize(&l, run, gains, opts)?;
    Ok(l)
}

/// Instantiates the plant's and the autopilot's ME FMUs from `fmu_dir` (not initialized:
/// [`initialize`]).
pub fn load_fmus(fmu_dir: &Path, kind: AutopilotKind) -> Result<Loaded> {
    let (pp, ap) = fmu_paths(fmu_dir, kind)?;
    let plant = MeFmu::load(&pp, "plant")?;
    let autopilot = MeFmu::load(&ap, "autopilot")?;
    for f in [&plant, &autopilot] {
        if !f.can_get_and_set_state {
            bail!("{}: canGetAndSetFMUstate is false; the Model Exchange master needs it (module docs)", f.id);
        }
    }
    Ok(Loaded { plant, autopilot })
}

impl Loaded {
    /// fmi2Reset on both instances (every variable back to its start value; the kept log lines
    /// and the FMI call time and count cleared), ready for [`initialize`].
    pub fn reset(&self) -> Result<()> {
        self.plant.reset()?;
        self.autopilot.reset()
    }
}

/// Sets the run's parameters on instantiated (or reset) FMUs, initializes them and enters
/// continuous-time mode (module docs).
pub fn initialize(l: &Loaded, run: &Run, gains: &Gains, opts: &MeOptions) -> Result<()> {
    let Loaded { plant, autopilot } = l;
    if autopilot.has_input("delta") && run.plant.tau_a <= 0.0 {
        bail!(
            "{}: reads `delta`, which the plant makes equal to `delta_c` when tau_a = 0: an algebraic loop the \
             Model Exchange master does not solve (use tau_a > 0)",
            autopilot.id
        );
    }
    plant.enter_init(opts.tol.rtol, run.t_end)?;
    autopilot.enter_init(opts.tol.rtol, run.t_end)?;
    for (n, x) in (lv_fmus::plant().parameters)(run, gains, opts.gain_set) {
        plant.set_param(n, x)?;
    }
    plant.set_param(DELTA_C_MAX, f64::MAX).context("the plant FMU must accept any finite delta_c")?;
    for (n, x) in autopilot_parameters(run, gains, opts.gain_set)? {
        autopilot.set_param(n, x)?;
    }
    plant.exit_init()?;
    // The plant's outputs at t = 0 (and θc(0)) as the autopilot's inputs before it leaves
    // initialization mode (the adaptive PD starts its reference model from them).
    let mut y = [0.0; 3];
    let mut names = Vec::new();
    for n in PLANT_TO_AUTOPILOT {
        if autopilot.has_input(n) {
            names.push(n);
        }
    }
    for (i, n) in names.iter().enumerate() {
        plant.get_reals(&[plant.vr(n)?], &mut y[i..=i])?;
        autopilot.set_reals(&[autopilot.vr(n)?], &y[i..=i])?;
    }
    if autopilot.has_input("theta_c") {
        autopilot.set_reals(&[autopilot.vr("theta_c")?], &[run.command.theta_c(0.0)])?;
    }
    autopilot.exit_init()?;
    for f in [plant, autopilot] {
        f.event_iteration()?;
        f.save_state()?;
    }
    Ok(())
}

/// The ME FMU pair a worker thread reuses from sample to sample (the Model Exchange
/// counterpart of [`crate::master::MasterCache`]): the first run loads it, the next ones reset
/// it (fmi2Reset) and initialize it with their own parameters — so a Monte Carlo on T threads
/// unpacks and instantiates the FMUs T times instead of once per sample. A reused pair gives the
/// same numbers, bit for bit, as a fresh one (tools/tests/lvfmu_suites/monte_carlo_me.rs). Its FMI calls are
/// not timed ([`MeResult::fmu_time`] is zero: the clock reads cost about 15 % of a sample). Not
/// `Send`: an FMU instance stays on the thread that created it.
#[derive(Default)]
pub struct MeCache {
    loaded: Option<(PathBuf, PathBuf, Loaded)>,
    /// How many pairs this cache has loaded (1 unless a run failed or the FMUs changed).
    pub loads: usize,
}

impl MeCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// [`simulate`] on the cached pair (loaded on first use, or when `fmu_dir` or the autopilot
    /// gives other files). A pair whose initialization or run failed is dropped, not reused.
    pub fn simulate(&mut self, fmu_dir: &Path, run: &Run, gains: &Gains, opts: &MeOptions) -> Result<MeResult> {
        let t0 = Instant::now();
        let (p, a) = fmu_paths(fmu_dir, run.autopilot)?;
        let reuse = self.loaded.take().filter(|(lp, la, _)| same_file(lp, &p) && same_file(la, &a));
        let l = match reuse {
            Some((_, _, l)) => {
                l.reset()?;
                l
            }
            None => {
                self.loads += 1;
                let l = load_fmus(fmu_dir, run.autopilot)?;
                l.plant.set_timing(false);
                l.autopilot.set_timing(false);
                l
            }
        };
        initialize(&l, run, gains, opts)?;
        let mut r = run_loaded(&l, run, opts);
        r.wall = t0.elapsed();
        if r.error.is_none() {
            self.loaded = Some((p, a, l));
        }
        Ok(r)
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// The recorded row at the point the FMUs hold (after [`Coupled::set_point`]).
fn row(c: &Coupled<'_>, t: f64, dc: f64, vrs: &[u32; 8]) -> Result<[f64; 11]> {
    let mut y = [0.0; 8];
    c.plant.get_reals(vrs, &mut y)?;
    let [theta, q, delta, delta_sat, u, w, g, mass] = y;
    Ok(Record { time: t, theta, q, delta, delta_sat, delta_c: dc, theta_c: c.command.theta_c(t), u, w, g, mass }.row())
}

/// Signs of the event indicators of both FMUs.
fn indicator_signs(fmus: &[&MeFmu]) -> Result<Vec<bool>> {
    let mut out = Vec::new();
    for f in fmus {
        let mut z = vec![0.0; f.n_event_indicators];
        if !z.is_empty() {
            f.get_event_indicators(&mut z)?;
        }
        out.extend(z.iter().map(|v| *v > 0.0));
    }
    Ok(out)
}

/// Runs from 0 to `run.t_end` on loaded FMUs.
pub fn run_loaded(l: &Loaded, run: &Run, opts: &MeOptions) -> MeResult {
    let t0 = Instant::now();
    let mut traj = Trajectory::watching(run.t_end, &run.convergence);
    let mut solver = Radau5::new(opts.tol);
    let mut events = 0usize;
    let sys = Coupled::new(&l.plant, &l.autopilot, run.command);
    let analytic = sys.as_ref().is_ok_and(|s| s.analytic);
    let error = match &sys {
        Ok(sys) => integrate(sys, run, opts, &mut solver, &mut traj, &mut events).err().map(|e| {
            let (n, last) = sys.refusals();
            match last {
                Some(m) if n > 0 => format!("{e:#} (last of {n} refused trial points: {m})"),
                _ => format!("{e:#}"),
            }
        }),
        Err(e) => Some(format!("{e:#}")),
    };
    let (refused, last_refusal) = sys.as_ref().map_or((0, None), |s| s.refusals());
    traj.stats = solver.stats();
    MeResult {
        stats: traj.stats,
        traj,
        error,
        refused,
        last_refusal,
        events,
        analytic_jacobian: analytic,
        fmu_time: l.plant.fmi_time() + l.autopilot.fmi_time(),
        fmi_calls: l.plant.fmi_calls() + l.autopilot.fmi_calls(),
        wall: t0.elapsed(),
    }
}

fn integrate(
    sys: &Coupled<'_>,
    run: &Run,
    opts: &MeOptions,
    solver: &mut Radau5,
    traj: &mut Trajectory,
    events: &mut usize,
) -> Result<()> {
    let (np, na) = (sys.plant.n_states(), sys.autopilot.n_states());
    let mut x = vec![0.0; np + na];
    sys.plant.get_states(&mut x[..np])?;
    if na > 0 {
        sys.autopilot.get_states(&mut x[np..])?;
    }
    let mut vrs = [0u32; 8];
    for (v, n) in vrs.iter_mut().zip(["theta", "q", "delta", "delta_sat", "u", "w", "G", "mass"]) {
        *v = sys.plant.vr(n)?;
    }
    let fmus = [sys.plant, sys.autopilot];
    let mut t = 0.0;
    let dc = sys.set_point(t, &x)?;
    traj.push_observed(row(sys, t, dc, &vrs)?, run.command.theta_c_dot(t));
    let mut signs = indicator_signs(&fmus)?;
    let dt_out = opts.output_step;
    let steps = (run.t_end / dt_out).round().max(1.0) as usize;
    for k in 1..=steps {
        let t_next = if k == steps { run.t_end } else { k as f64 * dt_out };
        // Every accepted step is observed for the extremes (the FMUs read at the step's point).
        let mut observed: Result<()> = Ok(());
        let extremes = &mut traj.extremes;
        let r = solver.advance_observed(sys, &mut t, &mut x, t_next, &mut |ts, xs| {
            if observed.is_ok() {
                observed = sys.observe(ts, xs).map(|p| extremes.observe(&p));
            }
        });
        if let Some(e) = sys.fatal() {
            bail!("{e}");
        }
        observed?;
        if let Err(e) = r {
            traj.error = Some(e.clone());
            return Err(e).context(format!("Radau IIA stopped at t = {t} s"));
        }
        if x.iter().any(|v| !v.is_finite()) {
            traj.error = Some(SolveError::NonFinite { t });
            bail!("state became non-finite at t = {t} s");
        }
        sys.invalidate();
        let dc = sys.set_point(t, &x)?;
        let mut event = false;
        for f in fmus {
            if f.completed_step_needed {
                event |= f.completed_integrator_step()?;
            }
        }
        let now = indicator_signs(&fmus)?;
        event |= now != signs;
        if event {
            *events += 1;
            let mut changed = false;
            for f in fmus {
                changed |= f.handle_event()?.states_changed;
            }
            sys.invalidate();
            if changed {
                sys.plant.get_states(&mut x[..np])?;
                if na > 0 {
                    sys.autopilot.get_states(&mut x[np..])?;
                }
                solver.reset();
            }
            sys.set_point(t, &x)?;
            signs = indicator_signs(&fmus)?;
        } else {
            signs = now;
        }
        traj.push_observed(row(sys, t, dc, &vrs)?, run.command.theta_c_dot(t));
    }
    Ok(())
}

/// Loads the FMUs of `run` from `fmu_dir` and integrates it to `run.t_end`.
pub fn simulate(fmu_dir: &Path, run: &Run, gains: &Gains, opts: &MeOptions) -> Result<MeResult> {
    let t0 = Instant::now();
    let l = load(fmu_dir, run, gains, opts)?;
    let mut r = run_loaded(&l, run, opts);
    r.wall = t0.elapsed();
    Ok(r)
}
