//! `lvfmu`: gain design, simulation and the paper's case study.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use lvfmu::args::{CaseStudyArgs, SimulateArgs, VariantArg};
use lvfmu::{case_study, design_cmd, fmu_build, list, simulate_cmd, validate};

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
        variant: VariantArg,
        /// Sample N points of the state/parameter boxes and check the proof's inequalities
        /// Eq A.1, Eq A.9, Eq B.1, Eq 40, Eq 42, Eq 43, Eq 52 and Eq 25 for every variant.
        #[arg(long, value_name = "N")]
        verify: Option<usize>,
        /// Seed of the --verify sampler.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Simulate one run of a scenario and write a CSV (fmpy's layout, first column `time`).
    Simulate(SimulateArgs),
    /// Run every scenario of section 5 (Figs 2-10): CSVs, PNG figures, report.md, report.json.
    ///
    /// Engine fmu (default): builds the FMUs (unless --no-build), co-simulates every run with
    /// them (communication step --step) and, beside each, runs the reference engine's sampled
    /// loop at the same step (and, for Figs 6, 7 and 10, the continuous loop with the paper's κ);
    /// the report sets the paper's claim, the reference number and the FMU number side by side.
    /// Engine reference: the reference engine alone (continuous loop, paper's κ).
    CaseStudy(CaseStudyArgs),
    /// Build and package every FMU as <DIR>/<modelIdentifier>.fmu.
    ///
    /// Runs `cargo build --release --features export` for the FMU crates of the registry (into
    /// target/fmu-build), then zips modelDescription.xml (from the crate's variable table),
    /// binaries/<platform>/<id>.<ext> and documentation/index.html. The platform folder is the
    /// build host's (linux64 → .so, win64 → .dll, darwin64 / aarch64-darwin → .dylib).
    /// Every binary is checked before packaging: its folder's format and architecture, exactly
    /// the 44 fmi2* exports.
    Build {
        /// Output directory (default: <workspace>/target/fmu).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Build the linux64 binaries for glibc 2.17 (x86_64-unknown-linux-gnu.2.17) with
        /// cargo-zigbuild, into target/fmu-portable: they load on every Linux with glibc ≥ 2.17
        /// (RHEL 7+, Ubuntu 14.04+). Needs `cargo install cargo-zigbuild --version 0.24.1
        /// --locked` and `pip install ziglang==0.17.0` (the message says what is missing);
        /// refuses a binary needing a newer glibc symbol.
        #[arg(long)]
        portable: bool,
        /// Build only this FMU (model identifier; repeatable). Default: every FMU of the registry.
        #[arg(long, value_name = "ID")]
        only: Vec<String>,
        /// Add a binary built elsewhere: `ID:PLATFORM=FILE` (e.g. lv_pd:win64=lv_pd.dll),
        /// `PLATFORM=FILE` with a single --only ID, or `PLATFORM=DIR` for every FMU from DIR
        /// (<id>.dll, or cargo's lib<id>.so / lib<id>.dylib). Platforms: linux64, linux32,
        /// win64, win32, darwin64, or <arch>-<os> (aarch64-linux, aarch64-darwin, …).
        /// Checked before the build: format (ELF / PE / Mach-O), architecture, shared
        /// library, exactly the 44 fmi2* exports. Repeatable.
        #[arg(long, value_name = "[ID:]PLATFORM=PATH")]
        platform_binary: Vec<fmu_build::PlatformBinaryArg>,
    },
    /// Check packaged FMUs; exits non-zero on any error.
    ///
    /// Checks: zip layout; modelDescription.xml (fmiVersion 2.0, guid, modelIdentifier matching
    /// the binaries; for this workspace's FMUs, that it is exactly what the variable table
    /// gives, and lv_model_description::check); every binary under binaries/<platform>/: its
    /// format, architecture and exported symbols (exactly the 44 FMI 2.0 functions); fmi-rs's
    /// parse and validate(). Prints a note per binary (with the highest GLIBC symbol version
    /// an ELF binary needs), rustc-style diagnostics and a summary line per FMU.
    Validate {
        /// Fail any ELF binary that needs a glibc symbol version above this (`2.17` for the
        /// FMUs of `lvfmu build --portable`).
        #[arg(long, value_name = "X.Y")]
        max_glibc: Option<lvfmu::binary::GlibcVersion>,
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

fn run() -> anyhow::Result<()> {
    match Cli::parse().cmd {
        Cmd::Design { json, variant, verify, seed } => design_cmd::design(json, variant.0, verify, seed),
        Cmd::Simulate(a) => simulate_cmd::simulate(a),
        Cmd::CaseStudy(a) => case_study::command(a),
        Cmd::Build { out, portable, only, platform_binary } => {
            fmu_build::build_with(&fmu_build::BuildOptions { out, portable, only, platform_binaries: platform_binary })
                .map(|_| ())
        }
        Cmd::Validate { max_glibc, fmus } => {
            validate::run(&fmus, &validate::Options { max_glibc }).map_err(anyhow::Error::msg)
        }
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
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
