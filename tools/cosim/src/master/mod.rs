//! The co-simulation master: FMI 2.0 Co-Simulation FMUs loaded with fmi-rs, connected by
//! variable **names**, stepped with Gauss-Seidel coupling.
//!
//! # The loop
//!
//! Two FMUs — the registry's plant and the autopilot FMU registered for the run's
//! [`AutopilotKind`] ([`lv_fmus`]) — plus the guidance command Θc(t) of the scenario
//! ([`lv_reference::guidance::Command`], evaluated by the master). The connections
//! ([`Connection`], [`connections`]) are:
//!
//! ```text
//! plant.theta      → autopilot.theta
//! plant.q          → autopilot.q
//! plant.delta      → autopilot.delta      (only when the autopilot has an input `delta`: backstepping)
//! guidance θc(t)   → autopilot.theta_c
//! autopilot.delta_c → plant.delta_c
//! ```
//!
//! # Coupling order (Gauss-Seidel), one communication step [t_k, t_k + h_k]
//!
//! 1. read the plant's outputs at t_k;
//! 2. set them, and θc(t_k), as the autopilot's inputs;
//! 3. read the autopilot's `delta_c` (direct feedthrough: it is the law evaluated on the inputs
//!    of t_k and the autopilot's state at t_k);
//! 4. set `delta_c` on the plant (held over the step: zero-order hold);
//! 5. `fmi2DoStep(t_k, h_k)` on the autopilot, then on the plant.
//!
//! So the autopilot always sees the plant's outputs of the *current* communication point (not
//! the previous one, as a Jacobi master would). This is the loop of
//! [`lv_reference::sim::simulate_sampled`]; the only difference is that the plant FMU starts a
//! fresh Dormand–Prince in every `doStep`, while the reference carries one integrator.
//!
//! Initialization: parameters are set in initialization mode, the plant leaves it first, then
//! its outputs at t = 0 are fed to the autopilot (steps 1-2), which leaves it (the adaptive PD
//! initializes its reference model from them).
//!
//! # Communication steps
//!
//! [`StepPolicy::Fixed`] (t_k = k·h, no drift), or [`StepPolicy::Schedule`]: piecewise-constant
//! step sizes `t0:h0,t1:h1,…` (from t_i on, use h_i), which requires every FMU to declare
//! `canHandleVariableCommunicationStepSize`. In both cases a step is shortened so that it lands
//! on the next output point and on t_end: every output point is a communication point.
//!
//! # Recording
//!
//! A row of [`lv_reference::sim::COLUMNS`] (time, theta, q, delta, delta_sat, delta_c, theta_c,
//! u, w, G, mass) at t = 0, at every multiple of the output step, and at t_end, read after step 4
//! (so `delta_c` is the one applied from that point on). The result is a
//! [`Trajectory`], so `summarize()`, the CSV writer and the report code are shared with the
//! reference engine.
//!
//! # Extremes
//!
//! Θ, Q, Δ (read with step 1) and θc(t_k) are observed at **every** communication point, recorded
//! or not ([`Trajectory::extremes`]): the metrics do not depend on the output step. Between two
//! points the plant integrates τa·Δ̇ = Δc − Δ with Δc held, so Δ(t) = Δc + (Δ_k − Δc)·e^(−(t−t_k)/τa)
//! is monotone on the step (τa = 0: Δ = Δc): max |Δ| over the communication points is max |Δ|
//! over the run (`lv_reference::sim::RunExtremes`; tested in reference/tests/reference_suites/extremes.rs).
//! The command applied at each point also feeds [`Activity`] (total variation and reversals of
//! clip(Δc), [`CoSimResult::activity`]).
//!
//! # Δc one step late ([`Master::late`])
//!
//! With `late` set, step 4 hands the plant the Δc of the *previous* communication point (the
//! first step gets the first Δc): Δc_k is applied over [t_k+1, t_k+2), the scheme of the Jacobi
//! masters libcosim and Ecos (docs/masters.md) and of `lv_reference::design::held_check`'s late
//! corners. The recorded `delta_c` is then the one applied.

mod activity;
mod cache;
mod recorder;
mod slave;
mod steps;

pub use activity::{Activity, REVERSAL_DEAD_BAND};
pub use cache::MasterCache;
pub(crate) use slave::{causality3, elements3, fmi3_library, replace, Element};
pub use slave::{fmi_version_of, Recorder, Slave, Unpacked};
pub use steps::StepPolicy;

use anyhow::{anyhow, bail, Result};
use lv_fmus::Fmu;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::DesignBox;
use lv_reference::guidance::Command;
use lv_reference::scenario::{AutopilotKind, Run};
use lv_reference::sim::{Convergence, RunPoint, Trajectory};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Model identifier of the plant FMU (the registry's plant).
pub fn plant_id() -> &'static str {
    lv_fmus::plant().id
}

/// The registered FMU of an autopilot kind.
pub fn autopilot_fmu(kind: AutopilotKind) -> Result<&'static Fmu> {
    lv_fmus::autopilot(kind).ok_or_else(|| anyhow!("no FMU of autopilot `{}` in the registry (lv-fmus)", kind.name()))
}

/// Model identifier of an autopilot's FMU.
pub fn autopilot_id(kind: AutopilotKind) -> Result<&'static str> {
    autopilot_fmu(kind).map(|f| f.id)
}

/// `<dir>/<id>.fmu` of every FMU in `ids`, checked to exist.
pub fn require_fmus(dir: &Path, ids: impl IntoIterator<Item = &'static str>) -> Result<Vec<PathBuf>> {
    ids.into_iter()
        .map(|id| {
            let f = dir.join(format!("{id}.fmu"));
            if !f.is_file() {
                bail!("{} not found: run `lvfmu build` first (or pass --fmu-dir DIR)", f.display());
            }
            Ok(f)
        })
        .collect()
}

/// The .fmu files a run needs (the plant's and the autopilot's), checked to exist.
pub fn fmu_paths(dir: &Path, kind: AutopilotKind) -> Result<(PathBuf, PathBuf)> {
    let v = require_fmus(dir, [plant_id(), autopilot_id(kind)?])?;
    Ok((v[0].clone(), v[1].clone()))
}

/// Where a connection takes its value.
#[derive(Debug, Clone, PartialEq)]
pub enum Source {
    /// An output of the plant FMU, by name.
    Plant(String),
    /// The guidance command θc(t) of the scenario.
    Guidance,
}

/// An input of the autopilot fed from a [`Source`]. The autopilot → plant connection
/// (`delta_c`) is [`Master::feedback`].
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: Source,
    pub to: String,
}

/// The case study's connections for an autopilot FMU: `plant.theta → theta`, `plant.q → q`,
/// `plant.delta → delta` if the autopilot has an input `delta`, and θc → `theta_c`.
pub fn connections(autopilot: &Slave) -> Vec<Connection> {
    let mut c = vec![
        Connection { from: Source::Plant("theta".into()), to: "theta".into() },
        Connection { from: Source::Plant("q".into()), to: "q".into() },
    ];
    if autopilot.has_input("delta") {
        c.push(Connection { from: Source::Plant("delta".into()), to: "delta".into() });
    }
    c.push(Connection { from: Source::Guidance, to: "theta_c".into() });
    c
}

/// The parameters that make `lv_backstepping` design its own gains on a box (set after the
/// registry's, which fly manual gains): `gains` = 0 (designed), `G_min`, `G_max`, `tau_a_min`,
/// `tau_a_max`, `delta_max`, `zeta_min`, `omega_min`. The FMU then computes kp, kd (Eq 59, not
/// rounded), κ1..κ10 and, at the first fmi2DoStep, the sampled κ1 for the step in use — what
/// [`lv_reference::design::design_box`] computes for the same box and step (tools/tests/lvfmu_suites/master.rs).
pub fn backstepping_box_parameters(b: &DesignBox) -> Vec<(&'static str, f64)> {
    vec![
        ("gains", 0.0),
        ("G_min", b.g.lo),
        ("G_max", b.g.hi),
        ("tau_a_min", b.tau_a.lo),
        ("tau_a_max", b.tau_a.hi),
        ("delta_max", b.delta_max),
        ("zeta_min", b.specs.zeta_min),
        ("omega_min", b.specs.omega_min),
        ("theta_err_max", b.theta_err_max),
    ]
}

/// Settings of one co-simulation.
#[derive(Debug, Clone)]
pub struct MasterOptions {
    pub steps: StepPolicy,
    /// Interval of the recorded rows, s.
    pub output_step: f64,
    /// Backstepping `gain_set` (0 = sampled, the default; 1 = the paper's κ).
    pub gain_set: GainSet,
}

/// One finished co-simulation.
pub struct CoSimResult {
    pub traj: Trajectory,
    /// The FMU failure that stopped the run early (with the FMU's logged messages).
    pub error: Option<String>,
    /// Communication steps taken.
    pub steps: usize,
    /// Time inside FMI calls (doStep, get, set, initialization) of both FMUs: initialization call
    /// by call, the loop of communication steps as one block — so it also counts the master's
    /// own work in the loop (step arithmetic, θc(t), the recorded rows; less than 2 % of
    /// the loop's CPU in an I4 Monte Carlo, measured with perf).
    pub fmu_time: Duration,
    /// Wall time of the whole run, loading included.
    pub wall: Duration,
    /// What the actuator was commanded, at every communication point.
    pub activity: Activity,
}

/// Plant + autopilot + guidance, connected by name.
pub struct Master {
    pub plant: Slave,
    pub autopilot: Slave,
    pub command: Command,
    pub connections: Vec<Connection>,
    /// The autopilot's output fed back to the plant: (autopilot output, plant input).
    pub feedback: (String, String),
    plant_out: Vec<u32>,
    ap_in: Vec<u32>,
    /// Index into the batch of plant outputs for each connection, or None for guidance.
    conn_src: Vec<Option<usize>>,
    /// Indices of theta, q, delta in the batch of plant outputs (read at every communication
    /// point for the extremes).
    obs_src: [usize; 3],
    fb: (u32, u32),
    row_vr: [u32; 8],
    /// Buffers of the coupling (no allocation per communication step).
    y_buf: Vec<f64>,
    u_buf: Vec<f64>,
    /// Whether the instances have been initialized since they were instantiated or reset.
    initialized: bool,
    /// Δc reaches the plant one communication step late (see the module doc); false: Gauss-Seidel.
    pub late: bool,
    /// The Δc held back for the next step (late), None before the first.
    held: Option<f64>,
    /// Δ̄ of the run's plant (the clip of [`Activity`]).
    delta_max: f64,
}

/// The autopilot's parameters (the case study's gains; the adaptive PD keeps its defaults,
/// which are the case study's design).
pub fn autopilot_parameters(run: &Run, gains: &Gains, gain_set: GainSet) -> Result<Vec<(&'static str, f64)>> {
    Ok((autopilot_fmu(run.autopilot)?.parameters)(run, gains, gain_set))
}

impl Master {
    /// Loads both FMUs, sets the run's parameters, initializes, and resolves the connections.
    pub fn new(
        plant_fmu: &Path,
        autopilot_fmu: &Path,
        run: &Run,
        gains: &Gains,
        opts: &MasterOptions,
    ) -> Result<Master> {
        let mut m = Master::load(plant_fmu, autopilot_fmu)?;
        m.initialize(run, gains, opts, &[])?;
        Ok(m)
    }

    /// Instantiates both FMUs (each unpacked once per process: [`slave::Unpacked`]) and resolves
    /// the connections; no parameter set, not initialized ([`Master::initialize`]).
    pub fn load(plant_fmu: &Path, autopilot_fmu: &Path) -> Result<Master> {
        let plant = Slave::load(plant_fmu, "plant")?;
        let autopilot = Slave::load(autopilot_fmu, "autopilot")?;
        let connections = connections(&autopilot);
        let mut plant_names: Vec<String> = Vec::new();
        let mut conn_src = Vec::new();
        let mut ap_in = Vec::new();
        for c in &connections {
            ap_in.push(autopilot.vr(&c.to)?);
            conn_src.push(match &c.from {
                Source::Plant(n) => {
                    let i = plant_names.iter().position(|x| x == n).unwrap_or_else(|| {
                        plant_names.push(n.clone());
                        plant_names.len() - 1
                    });
                    Some(i)
                }
                Source::Guidance => None,
            });
        }
        let mut obs_src = [0usize; 3];
        for (o, n) in obs_src.iter_mut().zip(["theta", "q", "delta"]) {
            *o = plant_names.iter().position(|x| x == n).unwrap_or_else(|| {
                plant_names.push(n.to_string());
                plant_names.len() - 1
            });
        }
        let plant_out = plant_names.iter().map(|n| plant.vr(n)).collect::<Result<Vec<_>>>()?;
        let feedback = ("delta_c".to_string(), "delta_c".to_string());
        let fb = (autopilot.vr(&feedback.0)?, plant.vr(&feedback.1)?);
        let mut row_vr = [0u32; 8];
        for (i, n) in ["theta", "q", "delta", "delta_sat", "u", "w", "G", "mass"].iter().enumerate() {
            row_vr[i] = plant.vr(n)?;
        }
        Ok(Master {
            plant,
            autopilot,
            command: Command::Constant(0.0),
            connections,
            feedback,
            y_buf: vec![0.0; plant_out.len()],
            u_buf: vec![0.0; ap_in.len()],
            plant_out,
            ap_in,
            conn_src,
            obs_src,
            fb,
            row_vr,
            initialized: false,
            late: false,
            held: None,
            delta_max: f64::INFINITY,
        })
    }

    /// Sets the run's parameters (the registry's for the run, then `overrides`, by name) in
    /// initialization mode and initializes: the plant first, then the autopilot on the plant's
    /// outputs at t = 0. On instances already initialized, [`Master::reset`]s them first.
    pub fn initialize(
        &mut self,
        run: &Run,
        gains: &Gains,
        opts: &MasterOptions,
        overrides: &[(&str, f64)],
    ) -> Result<()> {
        if self.initialized {
            self.reset()?;
        }
        if matches!(opts.steps, StepPolicy::Schedule(_)) {
            for s in [&self.plant, &self.autopilot] {
                if !s.can_variable_step {
                    bail!("{}: canHandleVariableCommunicationStepSize is false; use a fixed --step", s.id);
                }
            }
        }
        self.initialized = true;
        let t_end = run.t_end;
        self.command = run.command;
        self.delta_max = run.plant.vehicle.delta_max;
        self.plant.enter_init(t_end)?;
        self.autopilot.enter_init(t_end)?;
        for (n, x) in (lv_fmus::plant().parameters)(run, gains, opts.gain_set) {
            self.plant.set_param(n, x)?;
        }
        for (n, x) in autopilot_parameters(run, gains, opts.gain_set)? {
            self.autopilot.set_param(n, x)?;
        }
        for &(n, x) in overrides {
            self.autopilot.set_param(n, x)?;
        }
        self.plant.exit_init()?;
        self.feed_autopilot(0.0)?;
        self.autopilot.exit_init()
    }

    /// fmi2Reset on both instances (every variable back to its start value, call times zero).
    pub fn reset(&mut self) -> Result<()> {
        self.plant.reset()?;
        self.autopilot.reset()?;
        self.initialized = false;
        Ok(())
    }

    /// The .fmu files of the plant and the autopilot.
    pub fn paths(&self) -> (&Path, &Path) {
        (&self.plant.unpacked().path, &self.autopilot.unpacked().path)
    }

    /// Steps 1-2: plant outputs at t (and θc(t)) → autopilot inputs.
    fn feed_autopilot(&mut self, t: f64) -> Result<()> {
        self.plant.get_reals(&self.plant_out, &mut self.y_buf)?;
        for (u, s) in self.u_buf.iter_mut().zip(&self.conn_src) {
            *u = s.map_or_else(|| self.command.theta_c(t), |i| self.y_buf[i]);
        }
        self.autopilot.set_reals(&self.ap_in, &self.u_buf)
    }

    /// Steps 1-4 at t: returns the Δc now applied to the plant (late: the previous point's).
    fn couple(&mut self, t: f64) -> Result<f64> {
        self.feed_autopilot(t)?;
        let mut dc = [f64::NAN];
        self.autopilot.get_reals(&[self.fb.0], &mut dc)?;
        if self.late {
            dc[0] = self.held.replace(dc[0]).unwrap_or(dc[0]);
        }
        self.plant.set_reals(&[self.fb.1], &dc)?;
        Ok(dc[0])
    }

    /// The point of the run at t ([`Master::point`]) into the extremes, and Δc into `activity`.
    fn observe(&self, t: f64, dc: f64, traj: &mut Trajectory, activity: &mut Activity) {
        let p = self.point(t);
        traj.extremes.observe(&p);
        activity.observe(p.theta - p.theta_c, dc);
    }

    /// The point of the run at t as step 1 read it (plant outputs of t, θc(t), Θ̇c(t)).
    fn point(&self, t: f64) -> RunPoint {
        let [i_theta, i_q, i_delta] = self.obs_src;
        RunPoint {
            t,
            theta: self.y_buf[i_theta],
            q: self.y_buf[i_q],
            delta: self.y_buf[i_delta],
            theta_c: self.command.theta_c(t),
            theta_c_dot: self.command.theta_c_dot(t),
        }
    }

    fn row(&mut self, t: f64, dc: f64) -> Result<[f64; 11]> {
        let mut y = [0.0; 8];
        let vrs = self.row_vr;
        self.plant.get_reals(&vrs, &mut y)?;
        Ok([t, y[0], y[1], y[2], y[3], dc, self.command.theta_c(t), y[4], y[5], y[6], y[7]])
    }

    /// Runs from 0 to `t_end`, the extremes measured against `crit` at every communication
    /// point. A failing FMU call ends the run: the rows so far are kept and the error (with the
    /// FMU's log) is returned in [`CoSimResult::error`].
    pub fn run(&mut self, t_end: f64, crit: &Convergence, opts: &MasterOptions) -> CoSimResult {
        let t0 = Instant::now();
        let mut traj = Trajectory::watching(t_end, crit);
        let mut steps = 0usize;
        let mut activity = Activity::new(self.delta_max);
        self.plant.timing = false;
        self.autopilot.timing = false;
        let c0 = Instant::now();
        let error = self.run_inner(t_end, opts, &mut traj, &mut activity, &mut steps).err().map(|e| format!("{e:#}"));
        let loop_calls = c0.elapsed();
        self.plant.timing = true;
        self.autopilot.timing = true;
        traj.stats.accepted = steps;
        let fmu_time = self.plant.calls + self.autopilot.calls + loop_calls;
        CoSimResult { traj, error, steps, fmu_time, wall: t0.elapsed(), activity }
    }

    /// The loop of communication steps (timed as one block by [`Master::run`]).
    fn run_inner(
        &mut self,
        t_end: f64,
        opts: &MasterOptions,
        traj: &mut Trajectory,
        activity: &mut Activity,
        steps: &mut usize,
    ) -> Result<()> {
        let dt_out = opts.output_step;
        let eps = 1e-6 * opts.steps.min_step().min(dt_out);
        let n_out = ((t_end / dt_out) - 1e-9).ceil().max(1.0) as usize; // output points 1..n_out (the last = t_end)
        let out_time = |j: usize| if j >= n_out { t_end } else { j as f64 * dt_out };
        traj.rows.reserve(n_out + 1);
        let mut t = 0.0;
        let mut j = 1usize; // next output point
        let mut k_fixed = 0usize;
        self.held = None;
        let dc = self.couple(t)?;
        self.observe(t, dc, traj, activity);
        traj.rows.push(self.row(t, dc)?);
        while t < t_end - eps {
            let target = out_time(j);
            let h_want = opts.steps.h_at(t);
            let mut t_next = match opts.steps {
                StepPolicy::Fixed(h) => (k_fixed + 1) as f64 * h,
                StepPolicy::Schedule(_) => t + h_want,
            };
            // Land on an output point that falls inside the step (or within eps of its end).
            // With a fixed step, an output point that coincides with t_k = k·h keeps k·h, so
            // that the communication times are exactly those of the reference's sampled loop.
            let coincides = (t_next - target).abs() <= eps;
            if t_next > target - eps && !(coincides && matches!(opts.steps, StepPolicy::Fixed(_))) {
                t_next = target;
            }
            let h = t_next - t;
            self.autopilot.do_step(t, h)?;
            self.plant.do_step(t, h)?;
            *steps += 1;
            t = t_next;
            let dc = self.couple(t)?;
            self.observe(t, dc, traj, activity);
            k_fixed = match opts.steps {
                // The last grid point k·h at or before t (an output point between grid points
                // must not round up: the next step would be longer than h).
                StepPolicy::Fixed(hf) => (t / hf + 1e-9).floor() as usize,
                StepPolicy::Schedule(_) => 0,
            };
            if (t - target).abs() <= eps {
                traj.rows.push(self.row(t, dc)?);
                j += 1;
            }
        }
        Ok(())
    }
}

/// Loads the FMUs of `run` from `fmu_dir` and co-simulates it to `run.t_end`.
pub fn simulate(fmu_dir: &Path, run: &Run, gains: &Gains, opts: &MasterOptions) -> Result<CoSimResult> {
    let t0 = Instant::now();
    let (p, a) = fmu_paths(fmu_dir, run.autopilot)?;
    let mut m = Master::new(&p, &a, run, gains, opts)?;
    let mut r = m.run(run.t_end, &run.convergence, opts);
    r.wall = t0.elapsed();
    Ok(r)
}
