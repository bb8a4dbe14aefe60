//! `lvfmu cross-check --out DIR`: our FMUs in the layout of the FMI cross-check repositories
//! (`fmus/2.0/cs/linux64/lvfmu/<version>/<model>/`): `<model>.fmu`, `<model>_in.csv` (FMUs with
//! inputs), `<model>_ref.csv`, `<model>_ref.opt`, `ReadMe.txt`.
//!
//! Every FMU runs with its default parameters (an importer of the cross-check sets none) from
//! t = 0 to [`STOP`] with communication step [`STEP`]. Inputs are smooth signals tabulated at
//! every communication point (linear interpolation there gives the tabulated value; the FMU holds
//! it over the step). The reference results are computed by the reference crate, not by the
//! FMUs: the plant's Eqs 1-6/56 integrated by lv-reference's Dormand–Prince (rtol 1e-12) with
//! Δc held over each step ([`HeldPlant`]); the autopilots' laws ([`Gains::autopilot_with`],
//! the FMUs' default gain sets) evaluated on the inputs at each point, the adaptive PD's states
//! integrated with the measurement held ([`HeldAutopilot`]); the guidance program of
//! [`PitchProgram::default`]. Columns of `_ref.csv`: the plant's `theta`, `q`, `delta`; an
//! autopilot's `delta_c`; the guidance's `theta_c`, `theta_c_dot`.

use anyhow::{anyhow, bail, ensure, Context, Result};
use lv_fmus::{Fmu, Role};
use lv_reference::autopilot::{Autopilot, BacksteppingLaw, Measurement};
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;
use lv_reference::guidance::PitchProgram;
use lv_reference::integrate::{Dopri5, Integrator, Tolerances};
use lv_reference::params::VehicleData;
use lv_reference::plant::{Plant, PlantState, IDELTA, IQ, ITHETA};
use lv_reference::scenario::AutopilotKind;
use lv_reference::sim::{Convergence, HeldAutopilot, HeldPlant};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Communication step and stop time of every reference run, s.
pub const STEP: f64 = 0.01;
pub const STOP: f64 = 20.0;

/// The tabulated input signals (name, value at t).
fn input_signal(name: &str, t: f64) -> Option<f64> {
    Some(match name {
        "delta_c" => 0.02 * (0.5 * t).sin(),
        "theta" => 0.1 + 0.05 * (0.3 * t).sin(),
        "q" => 0.015 * (0.3 * t).cos(),
        "delta" => 0.01 * (0.2 * t).sin(),
        "theta_c" => 0.2,
        "theta_c_dot" => 0.0,
        _ => return None,
    })
}

fn times() -> Vec<f64> {
    let n = (STOP / STEP).round() as usize;
    (0..=n).map(|k| k as f64 * STEP).collect()
}

fn csv(header: &[&str], rows: &[Vec<f64>]) -> String {
    let mut s = header.join(",");
    s.push('\n');
    for r in rows {
        let line: Vec<String> = r.iter().map(|x| format!("{x:e}")).collect();
        s.push_str(&line.join(","));
        s.push('\n');
    }
    s
}

/// The start value of a parameter of an FMU's table.
fn start(fmu: &Fmu, name: &str) -> Result<f64> {
    (fmu.model_info)()
        .var_by_name(name)
        .and_then(|v| v.start)
        .ok_or_else(|| anyhow!("{}: no start value for `{name}`", fmu.id))
}

/// The autopilot an FMU flies with its defaults: `gains` = 0 (designed), so Eq 59 on its default
/// box (exact, not rounded as the case study's 0.43, 0.99) and, for backstepping, the sampled set
/// of its default `gain_set` (3: the braking set; 2: scheduled; 0: memory-less for
/// `theta_err_max`) designed for the
/// communication step [`STEP`], with the command limit when `delta_c_limit` = 1 — computed here
/// with lv-reference's design functions from the table's start values of the design parameters.
fn designed_autopilot(fmu: &Fmu, kind: AutopilotKind, gains: &Gains) -> Result<Box<dyn Autopilot>> {
    use lv_reference::autopilot::{Backstepping, BrakingBackstepping, LimitedBackstepping, Pd, ScheduledBackstepping};
    use lv_reference::design::braking::design_braking;
    use lv_reference::design::pd::{design_pd, PdSpecs};
    use lv_reference::design::sampled::{design_sampled_for, design_scheduled};
    use lv_reference::params::Interval;
    if kind == AutopilotKind::AdaptivePd {
        return Ok(gains.autopilot(kind));
    }
    ensure!(start(fmu, "gains")? == 0.0, "{}: the cross-check expects designed gains (gains = 0) by default", fmu.id);
    let specs = PdSpecs { zeta_min: start(fmu, "zeta_min")?, omega_min: start(fmu, "omega_min")? };
    let g = Interval::new(start(fmu, "G_min")?, start(fmu, "G_max")?);
    let pd = design_pd(&specs, g);
    if kind == AutopilotKind::Pd {
        return Ok(Box::new(Pd { kp: pd.kp, kd: pd.kd }));
    }
    let gain_set = start(fmu, "gain_set")?;
    ensure!(
        gain_set == 0.0 || gain_set == 2.0 || gain_set == 3.0,
        "{}: the cross-check expects gain_set = 0, 2 or 3 by default",
        fmu.id
    );
    let scheduled = gain_set == 2.0;
    let tau = Interval::new(start(fmu, "tau_a_min")?, start(fmu, "tau_a_max")?);
    let delta_max = start(fmu, "delta_max")?;
    if gain_set == 3.0 {
        // The lag-aware braking set (always limited to ±Δ̄).
        let b = design_braking(pd.kp, pd.kd, g, tau, STEP, delta_max, start(fmu, "theta_err_max")?);
        let law = BacksteppingLaw { kp: pd.kp, kd: pd.kd, kappa: b.kappa, delta_max };
        let accel = b.brake.map_or(f64::NAN, |x| x.accel);
        return Ok(Box::new(BrakingBackstepping { law, accel }));
    }
    let margin = lv_fmus::lv_backstepping::SAMPLED_MARGIN;
    let sampled = if scheduled {
        design_scheduled(pd.kp, pd.kd, g, tau, STEP, margin)
    } else {
        design_sampled_for(pd.kp, pd.kd, g, tau, STEP, margin, start(fmu, "theta_err_max")?)
    };
    let law = BacksteppingLaw { kp: pd.kp, kd: pd.kd, kappa: sampled.kappa, delta_max };
    Ok(match (start(fmu, "delta_c_limit")? == 1.0, scheduled) {
        (true, _) => Box::new(LimitedBackstepping { law, scheduled }),
        (false, true) => Box::new(ScheduledBackstepping { law }),
        (false, false) => Box::new(Backstepping { law }),
    })
}

/// Reference outputs (columns, rows) of one FMU with its defaults and the input signals.
fn reference(fmu: &Fmu, inputs: &[&'static str]) -> Result<(Vec<&'static str>, Vec<Vec<f64>>)> {
    let ts = times();
    let tol = Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() };
    let gains = Gains::case_study(Variant::Paper);
    match fmu.role {
        Role::Plant => {
            let v = VehicleData::case_study();
            let plant = Plant::time_varying(v.thrust_nominal, v.tau_nominal);
            let x0 = PlantState::default();
            // The FMU's defaults must be this plant: checked against its table.
            for (n, x) in lv_fmus::lv_plant::parameters_for(&plant, &x0) {
                let s = start(fmu, n)?;
                ensure!(s == x, "{}: default `{n}` = {s}, the reference plant has {x}", fmu.id);
            }
            let mut x = x0.to_array();
            let mut rows = Vec::with_capacity(ts.len());
            let out = |x: &[f64], dc: f64| {
                let delta = if plant.tau_a > 0.0 { x[IDELTA] } else { dc };
                (x[ITHETA], x[IQ], delta)
            };
            for w in ts.windows(2) {
                let (t0, t1) = (w[0], w[1]);
                let dc = input_signal("delta_c", t0).unwrap_or(0.0);
                let (th, q, d) = out(&x, dc);
                rows.push(vec![t0, th, q, d]);
                let held = HeldPlant { plant, delta_c: dc };
                let mut t = t0;
                Dopri5::new(tol).advance(&held, &mut t, &mut x, t1).map_err(|e| anyhow!("reference plant: {e}"))?;
                if plant.tau_a <= 0.0 {
                    x[IDELTA] = 0.0;
                }
            }
            let t_last = STOP;
            let (th, q, d) = out(&x, input_signal("delta_c", t_last).unwrap_or(0.0));
            rows.push(vec![t_last, th, q, d]);
            Ok((vec!["time", "theta", "q", "delta"], rows))
        }
        Role::Autopilot(kind) => {
            let ap = designed_autopilot(fmu, kind, &gains)?;
            let m = |t: f64| Measurement {
                t,
                theta: input_signal("theta", t).unwrap_or(0.0),
                q: input_signal("q", t).unwrap_or(0.0),
                delta: if inputs.contains(&"delta") { input_signal("delta", t).unwrap_or(0.0) } else { 0.0 },
                theta_c: input_signal("theta_c", t).unwrap_or(0.0),
            };
            let mut xs = vec![0.0; ap.n_states()];
            ap.init_states(&m(0.0), &mut xs);
            let mut rows = Vec::with_capacity(ts.len());
            for (k, &t) in ts.iter().enumerate() {
                rows.push(vec![t, ap.command(&m(t), &xs)]);
                if let Some(&t1) = ts.get(k + 1) {
                    if !xs.is_empty() {
                        let held = HeldAutopilot { autopilot: ap.as_ref(), measurement: m(t) };
                        let mut tt = t;
                        Dopri5::new(tol)
                            .advance(&held, &mut tt, &mut xs, t1)
                            .map_err(|e| anyhow!("reference autopilot: {e}"))?;
                    }
                }
            }
            Ok((vec!["time", "delta_c"], rows))
        }
        Role::ClosedLoop => {
            // lv_pitch_loop with its defaults (the paper's gains, the section-5 plant) and the
            // constant command: the Δ-form closed loop of the case study (ClosedLoop +
            // Backstepping; the FMU integrates the w form), Radau IIA at rtol 1e-12.
            use lv_reference::autopilot::Backstepping;
            use lv_reference::guidance::Command;
            use lv_reference::integrate::Radau5;
            use lv_reference::sim::{simulate, ClosedLoop, Column};
            ensure!(start(fmu, "gains")? == 1.0, "{}: the cross-check expects the paper's gains by default", fmu.id);
            ensure!(
                start(fmu, "start_on_manifold")? == 1.0,
                "{}: the cross-check expects the slow start by default",
                fmu.id
            );
            let v = VehicleData::case_study();
            let plant = Plant::time_varying(v.thrust_nominal, v.tau_nominal);
            let x0 = PlantState::default();
            for (n, x) in lv_fmus::lv_pitch_loop::parameters_for(&plant, &x0) {
                let s = start(fmu, n)?;
                ensure!(s == x, "{}: default `{n}` = {s}, the reference plant has {x}", fmu.id);
            }
            let bs = Backstepping { law: gains.backstepping_law() };
            let theta_c = input_signal("theta_c", 0.0).unwrap_or(0.0);
            let command = Command::Constant(theta_c);
            let lp = ClosedLoop { plant, autopilot: &bs, command };
            // The FMU starts on the slow manifold by default (`start_on_manifold` = 1): Δ0 =
            // v*(z0) here (Eq 34; the manifold to O(1/κ1), the rest of the layer lasts ~1e-12 s).
            let x0 = PlantState { delta: bs.law.v_star(x0.theta - theta_c, x0.q), ..x0 };
            let tight = Tolerances { rtol: 1e-12, atol: 1e-15, ..Tolerances::default() };
            let traj = simulate(&lp, &x0, STOP, &Convergence::regulation(), STEP, &mut Radau5::new(tight));
            if let Some(e) = traj.error {
                bail!("reference closed loop: {e}");
            }
            let rows =
                traj.rows.iter().map(|r| vec![r[Column::Time], r[Column::Theta], r[Column::Q], r[Column::Delta]]);
            Ok((vec!["time", "theta", "q", "delta"], rows.collect()))
        }
        Role::Guidance => {
            let p = PitchProgram::default();
            ensure!(start(fmu, "profile")? == 1.0, "{}: the default profile is not the pitch program", fmu.id);
            let rows = ts.iter().map(|&t| vec![t, p.theta_c(t), p.theta_c_dot(t)]).collect();
            Ok((vec!["time", "theta_c", "theta_c_dot"], rows))
        }
    }
}

/// Writes the bundle under `out` from the FMUs in `fmu_dir`; returns the model directories.
pub fn write(out: &Path, fmu_dir: &Path) -> Result<Vec<PathBuf>> {
    let version = env!("CARGO_PKG_VERSION");
    let base = out.join("fmus").join("2.0").join("cs").join("linux64").join("lvfmu").join(version);
    let mut dirs = Vec::new();
    for fmu in lv_fmus::FMUS {
        let info = (fmu.model_info)();
        let src = fmu_dir.join(format!("{}.fmu", fmu.id));
        if !src.is_file() {
            bail!("{} not found: run `lvfmu build` first (or pass --fmu-dir DIR)", src.display());
        }
        let dir = base.join(fmu.id);
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        std::fs::copy(&src, dir.join(format!("{}.fmu", fmu.id)))
            .with_context(|| format!("cannot copy {}", src.display()))?;
        let inputs: Vec<&'static str> = info
            .variables
            .iter()
            .filter(|v| v.causality == lv_model_description::Causality::Input)
            .map(|v| v.name)
            .collect();
        if !inputs.is_empty() {
            let mut header = vec!["time"];
            header.extend(&inputs);
            let rows: Vec<Vec<f64>> = times()
                .into_iter()
                .map(|t| {
                    let mut r = vec![t];
                    r.extend(inputs.iter().map(|n| input_signal(n, t).unwrap_or(0.0)));
                    r
                })
                .collect();
            for n in &inputs {
                ensure!(input_signal(n, 0.0).is_some(), "{}: no input signal for `{n}`", fmu.id);
            }
            std::fs::write(dir.join(format!("{}_in.csv", fmu.id)), csv(&header, &rows))?;
        }
        let (cols, rows) = reference(fmu, &inputs)?;
        std::fs::write(dir.join(format!("{}_ref.csv", fmu.id)), csv(&cols, &rows))?;
        let opt = format!("StartTime,0.0\nStopTime,{STOP:?}\nStepSize,{STEP:?}\nRelTol,1e-6\n");
        std::fs::write(dir.join(format!("{}_ref.opt", fmu.id)), opt)?;
        let mut readme = String::new();
        let _ = writeln!(readme, "{} {} (lvfmu {version}): {}", fmu.id, fmu.role.name(), info.description);
        let _ = writeln!(readme);
        let _ = writeln!(
            readme,
            "FMI 2.0 Co-Simulation, linux64. Simulate from {} s to {STOP} s with communication step {STEP} s and the \
             FMU's default parameters.",
            0.0
        );
        if inputs.is_empty() {
            let _ = writeln!(readme, "No inputs.");
        } else {
            let _ = writeln!(
                readme,
                "Inputs ({}_in.csv): {}, tabulated at every communication point (set them at each point; the FMU \
                 holds them over the step).",
                fmu.id,
                inputs.join(", ")
            );
        }
        let _ = writeln!(
            readme,
            "Reference ({}_ref.csv: {}): computed by the lv-reference crate (the paper's equations), not by the FMU. \
             An autopilot's delta_c is a direct feedthrough: an importer that records outputs after doStep, before \
             setting the next inputs, sees it one communication step late.",
            fmu.id,
            cols[1..].join(", ")
        );
        std::fs::write(dir.join("ReadMe.txt"), readme)?;
        eprintln!("wrote {}", dir.display());
        dirs.push(dir);
    }
    Ok(dirs)
}
