//! `lvfmu`: gain design, simulation and the paper's case study.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::scenario::{self, AutopilotKind};

use lvfmu::{case_study, design_cmd, fmu_build, list, master, validate};

#[derive(Parser)]
#[command(
    name = "lvfmu",
    version,
    about = "Launch-vehicle pitch autopilots after the paper: gain design, simulation, case study."
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Compute the PD gains (Eq 59) and the backstepping κ1..κ10 (section 4.3, Appendices A-D).
    Design {
        /// Print JSON: {"pd": {...}, "backstepping": {"kappa": [...], ...}}.
        #[arg(long)]
        json: bool,
        /// Reading of the printed formulas: as-printed, paper (default), corrected.
        #[arg(long, default_value = "paper")]
        variant: String,
        /// Sample N points of the state/parameter boxes and check the proof's inequalities
        /// (A.1), (A.9), (B.1), (40), (42), (43), (52), (25) for every variant.
        #[arg(long, value_name = "N")]
        verify: Option<usize>,
        /// Seed of the --verify sampler.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Simulate one run of a scenario and write a CSV (fmpy's layout, first column `time`).
    Simulate {
        /// Scenario: fig3 … fig10.
        #[arg(long)]
        scenario: String,
        /// Autopilot: pd, backstepping, adaptive-pd (default: the scenario's own).
        #[arg(long)]
        autopilot: Option<String>,
        /// Engine: fmu (co-simulation of the packaged FMUs, Gauss-Seidel) or reference (the
        /// reference crate's own integrators).
        #[arg(long, default_value = "reference")]
        engine: String,
        /// Communication step (engine fmu, or the reference's --sampled loop), or the output
        /// interval of the continuous reference loop, s.
        #[arg(long, default_value_t = 0.05)]
        step: f64,
        /// Engine fmu: variable communication steps `t0:h0,t1:h1,...` (from t_i on, step h_i;
        /// t0 = 0), instead of the fixed --step.
        #[arg(long, value_name = "SCHEDULE")]
        step_schedule: Option<String>,
        /// Engine fmu: directory holding lv_plant.fmu and the autopilots' .fmu (`lvfmu build`).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
        /// Which sample of the scenario's set to run (0-based).
        #[arg(long, default_value_t = 0)]
        sample: usize,
        /// Size of the sample set the sample is drawn from.
        #[arg(long, default_value_t = 20)]
        samples: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// κ variant for backstepping.
        #[arg(long, default_value = "paper")]
        variant: String,
        /// Reference engine: simulate the sampled loop of a co-simulation with communication
        /// step --step (Δc held over each step), as the FMUs are run.
        #[arg(long)]
        sampled: bool,
        /// Backstepping gain set: paper (default for the continuous loop) or sampled (default
        /// with --sampled and with --engine fmu, where it is the FMU's gain_set 0).
        #[arg(long)]
        gain_set: Option<String>,
        /// Interval of the recorded rows, s (default: --step).
        #[arg(long)]
        output_step: Option<f64>,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run every scenario of section 5 (Figs 2-10): CSVs, PNG figures, report.md, report.json.
    ///
    /// Engine fmu (default): builds the FMUs (unless --no-build), co-simulates every run with
    /// them (communication step --step) and, beside each, runs the reference engine's sampled
    /// loop at the same step (and, for Figs 6, 7 and 10, the continuous loop with the paper's κ);
    /// the report sets the paper's claim, the reference number and the FMU number side by side.
    /// Engine reference: the reference engine alone (continuous loop, paper's κ).
    CaseStudy {
        /// Engine: fmu or reference.
        #[arg(long, default_value = "fmu")]
        engine: String,
        #[arg(long, default_value = "out/case-study")]
        out: PathBuf,
        /// Samples per random set (I1-I4 and Fig 2).
        #[arg(long, default_value_t = 20)]
        samples: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// κ variant for backstepping.
        #[arg(long, default_value = "paper")]
        variant: String,
        /// Engine fmu: communication step, s (engine reference: output interval, default 0.05).
        #[arg(long)]
        step: Option<f64>,
        /// Interval of the recorded trajectories, s (default: 0.05).
        #[arg(long, default_value_t = 0.05)]
        output_step: f64,
        /// Engine fmu: use the FMUs already in --fmu-dir instead of running `lvfmu build`.
        #[arg(long)]
        no_build: bool,
        /// Engine fmu: directory of the .fmu files (default: <workspace>/target/fmu).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
    },
    /// Build and package every FMU as <DIR>/<modelIdentifier>.fmu.
    ///
    /// Runs `cargo build --release --features export` for the four FMU crates (into
    /// target/fmu-build), then zips modelDescription.xml (from the crate's variable table),
    /// binaries/linux64/<id>.so and documentation/index.html.
    Build {
        /// Output directory (default: <workspace>/target/fmu).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
    },
    /// Check packaged FMUs; exits non-zero on any error.
    ///
    /// Checks: zip layout; modelDescription.xml (fmiVersion 2.0, guid, modelIdentifier matching
    /// the binary; for this workspace's FMUs, that it is exactly what the variable table gives,
    /// and lv_model_description::check); the binary's exported dynamic symbols (exactly the 44
    /// FMI 2.0 functions); fmi-rs's parse and validate(). Prints rustc-style diagnostics and a
    /// summary line per FMU.
    Validate {
        /// The .fmu files.
        #[arg(required = true, value_name = "FMU")]
        fmus: Vec<PathBuf>,
    },
    /// List the workspace's FMUs (the registry, lv-fmus): identifier, package, role, autopilot.
    ///
    /// One tab-separated line per FMU (`id package role autopilot`, `-` for the plant), or with
    /// --json an array of {"id", "package", "role", "autopilot"}; read by tests/*.sh and the
    /// Python tests.
    List {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn parse_variant(s: &str) -> Result<Variant, String> {
    Variant::parse(s).ok_or_else(|| format!("unknown --variant `{s}`: expected as-printed, paper or corrected"))
}

#[derive(Clone, Copy, PartialEq)]
enum Engine {
    Fmu,
    Reference,
}

fn parse_engine(engine: &str) -> Result<Engine, String> {
    match engine {
        "reference" => Ok(Engine::Reference),
        "fmu" => Ok(Engine::Fmu),
        other => Err(format!("unknown --engine `{other}`: expected fmu or reference")),
    }
}

/// `--fmu-dir`, or <workspace>/target/fmu.
fn default_fmu_dir(dir: Option<PathBuf>) -> Result<PathBuf, String> {
    match dir {
        Some(d) => Ok(d),
        None => Ok(fmu_build::workspace_root().map_err(|e| format!("{e:#}"))?.join("target").join("fmu")),
    }
}

fn run() -> Result<(), String> {
    match Cli::parse().cmd {
        Cmd::Design { json, variant, verify, seed } => {
            let v = parse_variant(&variant)?;
            design_cmd::design(json, v, verify, seed)
        }
        Cmd::Simulate {
            scenario,
            autopilot,
            engine,
            step,
            step_schedule,
            fmu_dir,
            sample,
            samples,
            seed,
            variant,
            sampled,
            gain_set,
            output_step,
            out,
        } => {
            let engine = parse_engine(&engine)?;
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("--step {step}: expected a step > 0 s"));
            }
            let v = parse_variant(&variant)?;
            let runs = scenario::runs(&scenario, samples, seed)
                .ok_or_else(|| format!("unknown --scenario `{scenario}`: expected fig3 … fig10"))?;
            if runs.is_empty() {
                return Err(format!("scenario `{scenario}` has no closed-loop run (fig2 is the step response of Eq 58; see `lvfmu case-study`)"));
            }
            let mut run = runs.get(sample).cloned().ok_or_else(|| {
                format!("--sample {sample}: scenario `{scenario}` has {} runs (0..{})", runs.len(), runs.len() - 1)
            })?;
            if let Some(a) = autopilot {
                run.autopilot = AutopilotKind::parse(&a)
                    .ok_or_else(|| format!("unknown --autopilot `{a}`: expected pd, backstepping or adaptive-pd"))?;
            }
            if run.autopilot == AutopilotKind::Backstepping && run.plant.tau_a <= 0.0 {
                return Err(format!(
                    "backstepping needs an actuator with tau_a > 0 (scenario `{scenario}` has tau_a = 0)"
                ));
            }
            let gains = Gains::case_study(v);
            let gain_set = match gain_set.as_deref() {
                None if sampled || engine == Engine::Fmu => GainSet::Sampled,
                None => GainSet::Paper,
                Some("paper") => GainSet::Paper,
                Some("sampled") => GainSet::Sampled,
                Some(o) => return Err(format!("unknown --gain-set `{o}`: expected paper or sampled")),
            };
            let dt_out = output_step.unwrap_or(step);
            if !(dt_out.is_finite() && dt_out > 0.0) {
                return Err(format!("--output-step {dt_out}: expected an interval > 0 s"));
            }
            if engine == Engine::Fmu {
                let steps = match &step_schedule {
                    Some(s) => master::StepPolicy::parse_schedule(s).map_err(|e| format!("{e:#}"))?,
                    None => master::StepPolicy::Fixed(step),
                };
                let opts = master::MasterOptions { steps, output_step: dt_out, gain_set };
                let dir = default_fmu_dir(fmu_dir)?;
                let r = master::simulate(&dir, &run, &gains, &opts).map_err(|e| format!("{e:#}"))?;
                std::fs::write(&out, r.traj.to_csv()).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
                let summary = lv_reference::sim::summarize(&r.traj, &run.command, run.t_end, &run.convergence);
                eprintln!(
                    "{}: {} via FMUs ({}), converged = {}, tracking error {:.3e} deg, max |delta| {:.3} deg, {} communication steps, {:.2} s ({:.2} s in FMU calls)",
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
                return match r.error {
                    Some(e) => Err(format!("co-simulation stopped early: {e} (partial CSV written)")),
                    None => Ok(()),
                };
            }
            if step_schedule.is_some() {
                return Err("--step-schedule needs --engine fmu".into());
            }
            let opts = EngineOptions { dt_out, sampled: sampled.then_some(step), gain_set, ..EngineOptions::default() };
            let (traj, summary) = execute(&run, &gains, &opts);
            std::fs::write(&out, traj.to_csv()).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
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
                return Err(format!("integration stopped early: {e} (partial CSV written)"));
            }
            Ok(())
        }
        Cmd::CaseStudy { engine, out, samples, seed, variant, step, output_step, no_build, fmu_dir } => {
            let engine = parse_engine(&engine)?;
            let v = parse_variant(&variant)?;
            if samples == 0 {
                return Err("--samples 0: expected at least 1".into());
            }
            if !(output_step.is_finite() && output_step > 0.0) {
                return Err(format!("--output-step {output_step}: expected an interval > 0 s"));
            }
            match engine {
                Engine::Reference => case_study::run(&out, samples, seed, v, step.unwrap_or(output_step)),
                Engine::Fmu => {
                    let h = step.unwrap_or(lv_reference::case_study::SAMPLED_DESIGN_STEP);
                    if !(h.is_finite() && h > 0.0) {
                        return Err(format!("--step {h}: expected a communication step > 0 s"));
                    }
                    let t0 = std::time::Instant::now();
                    let dir = if no_build {
                        default_fmu_dir(fmu_dir)?
                    } else {
                        eprintln!("case study: building the FMUs (lvfmu build)");
                        let written = fmu_build::build(fmu_dir).map_err(|e| format!("{e:#}"))?;
                        written.first().and_then(|p| p.parent()).map(PathBuf::from).ok_or("lvfmu build wrote no FMU")?
                    };
                    let build_s = t0.elapsed().as_secs_f64();
                    case_study::run_fmu(&case_study::FmuOptions {
                        out,
                        samples,
                        seed,
                        variant: v,
                        step: h,
                        output_step,
                        fmu_dir: dir,
                        build_s,
                    })
                }
            }
        }
        Cmd::Build { out } => fmu_build::build(out).map(|_| ()).map_err(|e| format!("{e:#}")),
        Cmd::Validate { fmus } => validate::run(&fmus),
        Cmd::List { json } => {
            list::print(json);
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
