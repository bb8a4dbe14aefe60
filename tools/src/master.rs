//! The co-simulation master: FMI 2.0 Co-Simulation FMUs loaded with fmi-rs, connected by
//! variable **names**, stepped with Gauss-Seidel coupling.
//!
//! # The loop
//!
//! Two FMUs — the plant `lv_plant` and one autopilot (`lv_pd`, `lv_backstepping`,
//! `lv_adaptive_pd`) — plus the guidance command Θc(t) of the scenario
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

use fmi_rs::fmi2::builder::FMU2Builder;
use fmi_rs::fmi2::log::Logger;
use fmi_rs::fmi2::types::fmi2Status;
use fmi_rs::fmi2::{CS, FMU2};
use fmi_rs::model_description::fmi2::{Causality, VariableType};
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::guidance::Command;
use lv_reference::scenario::{AutopilotKind, Run};
use lv_reference::sim::Trajectory;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// Model identifier of the plant FMU.
pub const PLANT_ID: &str = "lv_plant";

/// Model identifier of an autopilot's FMU.
pub fn autopilot_id(kind: AutopilotKind) -> &'static str {
    match kind {
        AutopilotKind::Pd => "lv_pd",
        AutopilotKind::Backstepping => "lv_backstepping",
        AutopilotKind::AdaptivePd => "lv_adaptive_pd",
    }
}

/// The .fmu files a run needs, checked to exist.
pub fn fmu_paths(dir: &Path, kind: AutopilotKind) -> Result<(PathBuf, PathBuf), String> {
    let p = dir.join(format!("{PLANT_ID}.fmu"));
    let a = dir.join(format!("{}.fmu", autopilot_id(kind)));
    for f in [&p, &a] {
        if !f.is_file() {
            return Err(format!("{} not found: run `lvfmu build` first (or pass --fmu-dir DIR)", f.display()));
        }
    }
    Ok((p, a))
}

/// Keeps the messages an FMU logs, to attach them to errors.
#[derive(Default)]
struct Recorder(Mutex<Vec<String>>);

impl Logger for Recorder {
    fn log_call(&self, _status: fmi2Status, _message: &str) {}
    fn log_message(&self, status: fmi2Status, category: &str, message: &str) {
        if let Ok(mut v) = self.0.lock() {
            if v.len() >= 64 {
                v.remove(0);
            }
            v.push(format!("{status:?} [{category}] {message}"));
        }
    }
}

/// One Co-Simulation instance of one FMU, its value references by name, and the time spent in
/// its FMI calls.
pub struct Slave {
    pub id: String,
    fmu: Arc<FMU2<CS>>,
    log: Arc<Recorder>,
    vars: BTreeMap<String, (u32, bool, Causality)>,
    pub can_variable_step: bool,
    pub calls: Duration,
    // Dropped after `fmu` (field order): holds the unpacked FMU.
    _builder: FMU2Builder,
}

impl Slave {
    /// Unpacks `path` into a temporary directory and instantiates it (Co-Simulation).
    pub fn load(path: &Path, instance: &str) -> Result<Slave, String> {
        let b = FMU2Builder::new(&path).map_err(|e| format!("{}: cannot load: {e}", path.display()))?;
        let md = &b.model_description;
        let cs = md.coSimulation.as_ref().ok_or_else(|| format!("{}: no CoSimulation interface", path.display()))?;
        let log = Arc::new(Recorder::default());
        let fmu = FMU2::<CS>::new(
            b.unzipdir.path(),
            &cs.modelIdentifier,
            instance,
            &md.guid,
            false,
            false,
            false,
            log.clone(),
            !cs.canNotUseMemoryManagementFunctions,
        )
        .map_err(|e| format!("{}: fmi2Instantiate failed: {e} {}", cs.modelIdentifier, log_text(&log)))?;
        let vars = md
            .modelVariables
            .iter()
            .map(|v| {
                (v.name.clone(), (v.valueReference, matches!(v.variableType, VariableType::Real { .. }), v.causality))
            })
            .collect();
        Ok(Slave {
            id: cs.modelIdentifier.clone(),
            fmu,
            log,
            vars,
            can_variable_step: cs.canHandleVariableCommunicationStepSize,
            calls: Duration::ZERO,
            _builder: b,
        })
    }

    /// Whether the FMU has a variable `name` of causality input.
    pub fn has_input(&self, name: &str) -> bool {
        self.vars.get(name).is_some_and(|v| v.2 == Causality::Input)
    }

    pub fn vr(&self, name: &str) -> Result<u32, String> {
        self.vars
            .get(name)
            .map(|v| v.0)
            .ok_or_else(|| format!("{}: no variable `{name}` in its modelDescription", self.id))
    }

    fn check(&self, what: &dyn Fn() -> String, s: fmi2Status) -> Result<(), String> {
        match s {
            fmi2Status::Ok | fmi2Status::Warning => Ok(()),
            other => Err(format!("{}: {} returned {other:?}: {}", self.id, what(), log_text(&self.log))),
        }
    }

    fn timed<T>(&mut self, f: impl FnOnce(&FMU2<CS>) -> T) -> T {
        let t0 = Instant::now();
        let r = f(&self.fmu);
        self.calls += t0.elapsed();
        r
    }

    pub fn set_reals(&mut self, vrs: &[u32], x: &[f64]) -> Result<(), String> {
        let s = self.timed(|f| f.setReal(vrs, x));
        self.check(&|| format!("fmi2SetReal({vrs:?}, {x:?})"), s)
    }

    pub fn get_reals(&mut self, vrs: &[u32], x: &mut [f64]) -> Result<(), String> {
        let s = self.timed(|f| f.getReal(vrs, x));
        self.check(&|| format!("fmi2GetReal({vrs:?})"), s)
    }

    /// Sets a parameter by name, Real or Integer after the modelDescription.
    pub fn set_param(&mut self, name: &str, x: f64) -> Result<(), String> {
        let (vr, real, _) =
            *self.vars.get(name).ok_or_else(|| format!("{}: no variable `{name}` in its modelDescription", self.id))?;
        if real {
            let s = self.timed(|f| f.setReal(&[vr], &[x]));
            self.check(&|| format!("fmi2SetReal({name} = {x})"), s)
        } else {
            let i = x as i32;
            let s = self.timed(|f| f.setInteger(&[vr], &[i]));
            self.check(&|| format!("fmi2SetInteger({name} = {i})"), s)
        }
    }

    pub fn get(&mut self, name: &str) -> Result<f64, String> {
        let vr = self.vr(name)?;
        let mut x = [f64::NAN];
        self.get_reals(&[vr], &mut x)?;
        Ok(x[0])
    }

    fn enter_init(&mut self, t_end: f64) -> Result<(), String> {
        let s = self.timed(|f| f.setupExperiment(None, 0.0, Some(t_end)));
        self.check(&|| "fmi2SetupExperiment".into(), s)?;
        let s = self.timed(|f| f.enterInitializationMode());
        self.check(&|| "fmi2EnterInitializationMode".into(), s)
    }

    fn exit_init(&mut self) -> Result<(), String> {
        let s = self.timed(|f| f.exitInitializationMode());
        self.check(&|| "fmi2ExitInitializationMode".into(), s)
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let s = self.timed(|f| f.doStep(t, h, 1));
        self.check(&|| format!("fmi2DoStep(t = {t}, h = {h})"), s)
    }
}

fn log_text(log: &Recorder) -> String {
    match log.0.lock() {
        Ok(v) if !v.is_empty() => format!("FMU log: {}", v.join(" | ")),
        _ => "(the FMU logged nothing)".into(),
    }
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

/// Communication step sizes.
#[derive(Debug, Clone, PartialEq)]
pub enum StepPolicy {
    /// t_k = k·h.
    Fixed(f64),
    /// (t_i, h_i) sorted by t_i, t_0 = 0: from t_i on the step is h_i.
    Schedule(Vec<(f64, f64)>),
}

impl StepPolicy {
    /// Parses `t0:h0,t1:h1,…` (t0 must be 0).
    pub fn parse_schedule(s: &str) -> Result<StepPolicy, String> {
        let mut v = Vec::new();
        for part in s.split(',') {
            let (t, h) = part.split_once(':').ok_or_else(|| format!("--step-schedule `{part}`: expected t:h"))?;
            let t: f64 = t.trim().parse().map_err(|_| format!("--step-schedule `{part}`: bad time"))?;
            let h: f64 = h.trim().parse().map_err(|_| format!("--step-schedule `{part}`: bad step"))?;
            if !(h.is_finite() && h > 0.0 && t.is_finite()) {
                return Err(format!("--step-schedule `{part}`: expected a finite time and a step > 0"));
            }
            v.push((t, h));
        }
        if v.first().map(|x| x.0) != Some(0.0) || v.windows(2).any(|w| w[1].0 <= w[0].0) {
            return Err(format!("--step-schedule `{s}`: times must start at 0 and increase"));
        }
        Ok(StepPolicy::Schedule(v))
    }

    /// The smallest step of the policy.
    pub fn min_step(&self) -> f64 {
        match self {
            StepPolicy::Fixed(h) => *h,
            StepPolicy::Schedule(v) => v.iter().map(|x| x.1).fold(f64::INFINITY, f64::min),
        }
    }

    fn h_at(&self, t: f64) -> f64 {
        match self {
            StepPolicy::Fixed(h) => *h,
            StepPolicy::Schedule(v) => v.iter().rev().find(|x| x.0 <= t + 1e-12).map_or(v[0].1, |x| x.1),
        }
    }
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
    /// Time inside FMI calls (doStep, get, set, initialization) of both FMUs.
    pub fmu_time: Duration,
    /// Wall time of the whole run, loading included.
    pub wall: Duration,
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
    fb: (u32, u32),
    row_vr: [u32; 8],
}

/// The autopilot's parameters (the case study's gains; the adaptive PD keeps its defaults,
/// which are the case study's design).
pub fn autopilot_parameters(run: &Run, gains: &Gains, gain_set: GainSet) -> Vec<(&'static str, f64)> {
    match run.autopilot {
        AutopilotKind::Pd => vec![("kp", gains.pd.kp), ("kd", gains.pd.kd)],
        AutopilotKind::Backstepping => vec![
            ("kp", gains.pd.kp),
            ("kd", gains.pd.kd),
            ("delta_max", run.plant.vehicle.delta_max),
            ("gain_set", if gain_set == GainSet::Sampled { 0.0 } else { 1.0 }),
        ],
        AutopilotKind::AdaptivePd => Vec::new(),
    }
}

impl Master {
    /// Loads both FMUs, sets the run's parameters, initializes, and resolves the connections.
    pub fn new(
        plant_fmu: &Path,
        autopilot_fmu: &Path,
        run: &Run,
        gains: &Gains,
        opts: &MasterOptions,
    ) -> Result<Master, String> {
        let mut plant = Slave::load(plant_fmu, "plant")?;
        let mut autopilot = Slave::load(autopilot_fmu, "autopilot")?;
        if matches!(opts.steps, StepPolicy::Schedule(_)) {
            for s in [&plant, &autopilot] {
                if !s.can_variable_step {
                    return Err(format!(
                        "{}: canHandleVariableCommunicationStepSize is false; use a fixed --step",
                        s.id
                    ));
                }
            }
        }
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
        let plant_out = plant_names.iter().map(|n| plant.vr(n)).collect::<Result<Vec<_>, _>>()?;
        let feedback = ("delta_c".to_string(), "delta_c".to_string());
        let fb = (autopilot.vr(&feedback.0)?, plant.vr(&feedback.1)?);
        let mut row_vr = [0u32; 8];
        for (i, n) in ["theta", "q", "delta", "delta_sat", "u", "w", "G", "mass"].iter().enumerate() {
            row_vr[i] = plant.vr(n)?;
        }
        let t_end = run.t_end;
        plant.enter_init(t_end)?;
        autopilot.enter_init(t_end)?;
        for (n, x) in lv_plant::parameters_for(&run.plant, &run.x0) {
            plant.set_param(n, x)?;
        }
        for (n, x) in autopilot_parameters(run, gains, opts.gain_set) {
            autopilot.set_param(n, x)?;
        }
        plant.exit_init()?;
        let mut m = Master {
            plant,
            autopilot,
            command: run.command,
            connections,
            feedback,
            plant_out,
            ap_in,
            conn_src,
            fb,
            row_vr,
        };
        m.feed_autopilot(0.0)?;
        m.autopilot.exit_init()?;
        Ok(m)
    }

    /// Steps 1-2: plant outputs at t (and θc(t)) → autopilot inputs.
    fn feed_autopilot(&mut self, t: f64) -> Result<(), String> {
        let mut y = vec![0.0; self.plant_out.len()];
        self.plant.get_reals(&self.plant_out, &mut y)?;
        let u: Vec<f64> = self.conn_src.iter().map(|s| s.map_or_else(|| self.command.theta_c(t), |i| y[i])).collect();
        let vrs = self.ap_in.clone();
        self.autopilot.set_reals(&vrs, &u)
    }

    /// Steps 1-4 at t: returns the Δc now applied to the plant.
    fn couple(&mut self, t: f64) -> Result<f64, String> {
        self.feed_autopilot(t)?;
        let mut dc = [f64::NAN];
        self.autopilot.get_reals(&[self.fb.0], &mut dc)?;
        self.plant.set_reals(&[self.fb.1], &dc)?;
        Ok(dc[0])
    }

    fn row(&mut self, t: f64, dc: f64) -> Result<[f64; 11], String> {
        let mut y = [0.0; 8];
        let vrs = self.row_vr;
        self.plant.get_reals(&vrs, &mut y)?;
        Ok([t, y[0], y[1], y[2], y[3], dc, self.command.theta_c(t), y[4], y[5], y[6], y[7]])
    }

    /// Runs from 0 to `t_end`. A failing FMU call ends the run: the rows so far are kept and
    /// the error (with the FMU's log) is returned in [`CoSimResult::error`].
    pub fn run(&mut self, t_end: f64, opts: &MasterOptions) -> CoSimResult {
        let t0 = Instant::now();
        let mut traj = Trajectory::default();
        let mut steps = 0usize;
        let error = self.run_inner(t_end, opts, &mut traj, &mut steps).err();
        traj.stats.accepted = steps;
        CoSimResult { traj, error, steps, fmu_time: self.plant.calls + self.autopilot.calls, wall: t0.elapsed() }
    }

    fn run_inner(
        &mut self,
        t_end: f64,
        opts: &MasterOptions,
        traj: &mut Trajectory,
        steps: &mut usize,
    ) -> Result<(), String> {
        let dt_out = opts.output_step;
        let eps = 1e-6 * opts.steps.min_step().min(dt_out);
        let n_out = ((t_end / dt_out) - 1e-9).ceil().max(1.0) as usize; // output points 1..n_out (the last = t_end)
        let out_time = |j: usize| if j >= n_out { t_end } else { j as f64 * dt_out };
        let mut t = 0.0;
        let mut j = 1usize; // next output point
        let mut k_fixed = 0usize;
        let dc = self.couple(t)?;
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
            k_fixed = match opts.steps {
                StepPolicy::Fixed(hf) => (t / hf).round() as usize,
                StepPolicy::Schedule(_) => 0,
            };
            let dc = self.couple(t)?;
            if (t - target).abs() <= eps {
                traj.rows.push(self.row(t, dc)?);
                j += 1;
            }
        }
        Ok(())
    }
}

/// Loads the FMUs of `run` from `fmu_dir` and co-simulates it to `run.t_end`.
pub fn simulate(fmu_dir: &Path, run: &Run, gains: &Gains, opts: &MasterOptions) -> Result<CoSimResult, String> {
    let t0 = Instant::now();
    let (p, a) = fmu_paths(fmu_dir, run.autopilot)?;
    let mut m = Master::new(&p, &a, run, gains, opts)?;
    let mut r = m.run(run.t_end, opts);
    r.wall = t0.elapsed();
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedules_parse() {
        assert_eq!(
            StepPolicy::parse_schedule("0:0.001,10:0.01").ok(),
            Some(StepPolicy::Schedule(vec![(0.0, 0.001), (10.0, 0.01)]))
        );
        assert!(StepPolicy::parse_schedule("1:0.01").is_err());
        assert!(StepPolicy::parse_schedule("0:0.01,0:0.1").is_err());
        assert!(StepPolicy::parse_schedule("0:-1").is_err());
        let s = StepPolicy::parse_schedule("0:0.001,10:0.01").unwrap_or(StepPolicy::Fixed(1.0));
        assert_eq!(s.h_at(5.0), 0.001);
        assert_eq!(s.h_at(10.0), 0.01);
        assert_eq!(s.min_step(), 0.001);
    }
}
