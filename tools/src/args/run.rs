//! The arguments of `lvfmu simulate` (a scenario, or `--ssp FILE`) and `lvfmu case-study`.

use clap::Args;
use std::path::PathBuf;

use super::{AutopilotArg, BoxArgs, ClockArg, EngineArg, FigureArg, FmiVersionArg, GainSetArg, SchemeArg, VariantArg};

/// `lvfmu simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Scenario: fig3 … fig10 (not with --ssp).
    #[arg(long, required_unless_present = "ssp", conflicts_with = "ssp")]
    pub scenario: Option<FigureArg>,
    /// `--ssp FILE` and its options ([`SspSimArgs`]).
    #[command(flatten)]
    pub ssp: SspSimArgs,
    /// Autopilot (default: the scenario's own).
    #[arg(long)]
    pub autopilot: Option<AutopilotArg>,
    /// Engine: fmu (co-simulation of the packaged FMUs, Gauss-Seidel), reference (the
    /// reference crate's own integrators) or fmu-me (the FMUs as Model Exchange FMUs, coupled
    /// and integrated by Radau IIA; paper κ by default).
    #[arg(long, default_value = "reference")]
    pub engine: EngineArg,
    /// Communication step (engine fmu, or the reference's --sampled loop), or the output
    /// interval of the continuous reference loop, s.
    #[arg(long, default_value_t = 0.05)]
    pub step: f64,
    /// Engine fmu: variable communication steps `t0:h0,t1:h1,...` (from t_i on, step h_i;
    /// t0 = 0), instead of the fixed --step.
    #[arg(long, value_name = "SCHEDULE")]
    pub step_schedule: Option<String>,
    /// Engine fmu: directory holding lv_plant.fmu and the autopilots' .fmu (`lvfmu build`).
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Engines fmu, fmu-me: the FMI version of the FMUs (2: target/fmu, 3: target/fmu3, unless
    /// --fmu-dir).
    #[arg(long, value_name = "2|3", default_value = "2")]
    pub fmi_version: FmiVersionArg,
    /// Which sample of the scenario's set to run (0-based).
    #[arg(long, default_value_t = 0)]
    pub sample: usize,
    /// Size of the sample set the sample is drawn from.
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// κ variant for backstepping.
    #[arg(long, default_value = "paper")]
    pub variant: VariantArg,
    /// Reference engine: simulate the sampled loop of a co-simulation with communication
    /// step --step (Δc held over each step), as the FMUs are run.
    #[arg(long)]
    pub sampled: bool,
    /// Backstepping gain set: paper (default for the continuous loop), braking (default with
    /// --sampled and with --engine fmu: the FMU's own default, gain_set 3), sampled (the FMU's
    /// gain_set 0) or scheduled (Δc = −κ1·(Δ − v*(z)), the FMU's gain_set 2); the sampled sets
    /// are the case study's, designed for 10 ms whatever --step (`lvfmu monte-carlo` designs them
    /// for its --step).
    #[arg(long)]
    pub gain_set: Option<GainSetArg>,
    /// Interval of the recorded rows, s (default: --step).
    #[arg(long)]
    pub output_step: Option<f64>,
    /// Output CSV file.
    #[arg(long)]
    pub out: PathBuf,
    /// The autopilot's gains designed on a box (the plant stays the scenario's).
    #[command(flatten)]
    pub design_box: BoxArgs,
}

/// `lvfmu case-study`.
#[derive(Debug, Args)]
pub struct CaseStudyArgs {
    /// Engine: fmu, reference, or fmu-me (engine fmu, plus the paper-κ backstepping runs of
    /// Figs 6, 7 and 10 through the separate Model Exchange FMUs, beside the reference engine's
    /// continuous loop).
    #[arg(long, default_value = "fmu")]
    pub engine: EngineArg,
    #[arg(long, default_value = "out/case-study")]
    pub out: PathBuf,
    /// Samples per random set (I1-I4 and Fig 2).
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// κ variant for backstepping.
    #[arg(long, default_value = "paper")]
    pub variant: VariantArg,
    /// Engine fmu: communication step, s (engine reference: output interval, default 0.05).
    #[arg(long)]
    pub step: Option<f64>,
    /// Interval of the recorded trajectories, s (default: 0.05).
    #[arg(long, default_value_t = 0.05)]
    pub output_step: f64,
    /// Engine fmu: use the FMUs already in --fmu-dir instead of running `lvfmu build`.
    #[arg(long)]
    pub no_build: bool,
    /// Engine fmu: directory of the .fmu files (default: <workspace>/target/fmu, or
    /// target/fmu3 with --fmi-version 3).
    #[arg(long, value_name = "DIR")]
    pub fmu_dir: Option<PathBuf>,
    /// Engines fmu, fmu-me: the FMI version of the FMUs built and run (2 or 3; the results are the
    /// same bit for bit).
    #[arg(long, value_name = "2|3", default_value = "2")]
    pub fmi_version: FmiVersionArg,
}

/// The options of `lvfmu simulate` that apply with `--ssp` (with `--step` and `--out`).
#[derive(Debug, Clone, Args)]
pub struct SspSimArgs {
    /// Run this SSP system (a .ssp archive, a directory with SystemStructure.ssd, or a .ssd)
    /// instead of a scenario: any FMI 2.0 Co-Simulation FMUs connected output → input. Uses
    /// --step (fixed) and --out; see --scheme, --clock, --stop-time, --init-exchange.
    #[arg(long, value_name = "FILE")]
    pub ssp: Option<PathBuf>,
    /// With --ssp: coupling scheme.
    #[arg(long, default_value = "gauss-seidel", requires = "ssp")]
    pub scheme: SchemeArg,
    /// With --ssp: how the communication times are computed.
    #[arg(long, default_value = "product", requires = "ssp")]
    pub clock: ClockArg,
    /// With --ssp: stop time, s (default: the .ssd's DefaultExperiment stopTime).
    #[arg(long, value_name = "T", requires = "ssp")]
    pub stop_time: Option<f64>,
    /// With --ssp --scheme jacobi: exchanges in initialization mode (default: the number of
    /// components; 0 = none, as fmpy's simulate_ssp).
    #[arg(long, value_name = "N", requires = "ssp")]
    pub init_exchange: Option<usize>,
}
