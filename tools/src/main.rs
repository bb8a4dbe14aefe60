//! `lvfmu`: gain design, simulation and the paper's case study.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

use lv_cosim::fmi_version::FmiVersions;
use lv_package::{binary::GlibcVersion, fmu_build, validate};
use lvfmu::args::{BoxArgs, CaseStudyArgs, CertifyArgs, GainStudyArgs, MonteCarloArgs, SimulateArgs, VariantArg};
use lvfmu::{commands, design_cmd, list, simulate_cmd};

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
    /// Compute the PD gains (Eq 59), the backstepping κ1..κ10 (section 4.3, Appendices A-D)
    /// and the sampled-loop set, for the case study or for any box (--box).
    ///
    /// The proof's inequalities are always checked for the chosen variant (20000 samples) and a
    /// violated one is named. Without --box: the case study's box, kp, kd rounded as section 5.1,
    /// κ compared with the printed ones.
    Design {
        /// Print JSON: {"pd": {...}, "backstepping": {"kappa": [...], "proof_check": [...], ...},
        /// "backstepping_sampled": ..., "backstepping_scheduled": ...} (the sampled sets of
        /// lv_backstepping's gain_set 0 and 2); with --box also "box" and "step".
        #[arg(long)]
        json: bool,
        /// Reading of the printed formulas: paper (default; reproduces the printed κ),
        /// as-printed, corrected, paper-squared, paper-printed-rho, gmax-cstar (docs/kappa-readings.md).
        #[arg(long, default_value = "paper")]
        variant: VariantArg,
        #[command(flatten)]
        design_box: BoxArgs,
        /// With --box: communication step of the sampled-loop set, s, 1e-4 <= h <= 0.05
        /// (default 0.01).
        #[arg(long, value_name = "H", allow_hyphen_values = true)]
        step: Option<f64>,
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
    /// Build and package every FMU as <DIR>/<modelIdentifier>.fmu, in FMI 2.0 and FMI 3.0.
    ///
    /// Runs `cargo build --release --features export` (FMI 2.0; `export3` for FMI 3.0) for the
    /// FMU crates of the registry (into target/fmu-build), then zips modelDescription.xml (from
    /// the crate's variable table), binaries/<platform>/<id>.<ext> and documentation/index.html.
    /// The platform folder is the build host's (FMI 2.0: linux64 → .so, win64 → .dll, darwin64 /
    /// aarch64-darwin → .dylib; FMI 3.0: x86_64-linux, x86_64-windows, aarch64-darwin …). Every
    /// binary is checked before packaging: its folder's format and architecture, exactly the 44
    /// fmi2* exports (FMI 2.0) or the fmi3* set of fmi3Functions.h (FMI 3.0).
    Build {
        /// Output directory: of the FMI 2.0 FMUs (default: <workspace>/target/fmu), or of the
        /// FMI 3.0 ones with --fmi-version 3 (default: <workspace>/target/fmu3).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Output directory of the FMI 3.0 FMUs when both versions are built (default: --out
        /// with `3` appended, e.g. target/fmu3).
        #[arg(long, value_name = "DIR")]
        out3: Option<PathBuf>,
        /// The FMI versions to build: 2, 3 or both (same file names, one directory each).
        #[arg(long, value_name = "2|3|both", default_value = "both")]
        fmi_version: FmiVersions,
        /// Build the linux64 binaries for glibc 2.17 (x86_64-unknown-linux-gnu.2.17) with
        /// cargo-zigbuild, into target/fmu-portable: they load on every Linux with glibc ≥ 2.17
        /// (RHEL 7+, Ubuntu 14.04+). Needs `pip install cargo-zigbuild==0.24.0 ziglang==0.17.0`
        /// (or `cargo install cargo-zigbuild --version 0.24.1 --locked`; the message says what is
        /// missing); refuses a binary needing a newer glibc symbol.
        #[arg(long)]
        portable: bool,
        /// Build only this FMU (model identifier; repeatable). Default: every FMU of the registry.
        #[arg(long, value_name = "ID")]
        only: Vec<String>,
        /// Add a binary built elsewhere: `ID:PLATFORM=FILE` (e.g. lv_pd:win64=lv_pd.dll),
        /// `PLATFORM=FILE` with a single --only ID, or `PLATFORM=DIR` for every FMU from DIR
        /// (<id>.dll, or cargo's lib<id>.so / lib<id>.dylib). Platforms: linux64, linux32,
        /// win64, win32, darwin64, or <arch>-<os> (x86_64-windows, aarch64-linux, aarch64-darwin,
        /// …). Checked before the build: format (ELF / PE / Mach-O), architecture, shared
        /// library, exactly one FMI version's exports (the 44 fmi2* or the fmi3* set): the
        /// binary goes into the FMUs of that version. Repeatable.
        #[arg(long, value_name = "[ID:]PLATFORM=PATH")]
        platform_binary: Vec<fmu_build::PlatformBinaryArg>,
    },
    /// Check packaged FMUs; exits non-zero on any error.
    ///
    /// FMI 2.0 and FMI 3.0 (the version read from fmiVersion). Checks: zip layout;
    /// modelDescription.xml (fmiVersion, guid / instantiationToken, modelIdentifier matching
    /// the binaries; for this workspace's FMUs, that it is exactly what the variable table
    /// gives, and the table checks of the version); every binary under binaries/<platform>/
    /// (the version's folder names): its format, architecture and exported symbols (exactly the
    /// 44 FMI 2.0 functions, or FMI 3.0's set); fmi-rs's parse and validate(). Prints a note per binary (with the highest GLIBC symbol version
    /// an ELF binary needs), rustc-style diagnostics and a summary line per FMU.
    Validate {
        /// Fail any ELF binary that needs a glibc symbol version above this (`2.17` for the
        /// FMUs of `lvfmu build --portable`).
        #[arg(long, value_name = "X.Y")]
        max_glibc: Option<GlibcVersion>,
        /// The .fmu files.
        #[arg(required = true, value_name = "FMU")]
        fmus: Vec<PathBuf>,
    },
    /// Write the case study's closed loops as SSP 1.0 archives: <DIR>/pd.ssp, backstepping.ssp,
    /// adaptive_pd.ssp.
    ///
    /// Each holds SystemStructure.ssd (components guidance → autopilot → plant, every
    /// connection, units on the connectors, the run's parameter values inline, a
    /// DefaultExperiment) and resources/<id>.fmu from --fmu-dir (`lvfmu build`). Open one in an
    /// SSP-capable tool, or run it with `lvfmu simulate --ssp FILE`.
    Ssp {
        /// Output directory (default: <workspace>/target/ssp).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Directory of the packaged FMUs (default: <workspace>/target/fmu).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
    },
    /// Write the FMUs in the FMI cross-check layout: <DIR>/fmus/2.0/cs/linux64/lvfmu/<version>/<model>/
    /// with <model>.fmu, <model>_in.csv (if it has inputs), <model>_ref.csv, <model>_ref.opt, ReadMe.txt.
    ///
    /// The reference results come from the reference crate (lv-reference), the FMUs with their
    /// default parameters, 0..20 s at 10 ms. Check with fmpy's
    /// `fmpy.cross_check.validate_vendor_repo.validate_repo(DIR)`.
    CrossCheck {
        /// Output directory (default: <workspace>/target/cross-check).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Directory of the packaged FMUs (default: <workspace>/target/fmu).
        #[arg(long, value_name = "DIR")]
        fmu_dir: Option<PathBuf>,
    },
    /// Monte Carlo over a sample set I1-I4: runs.csv (one row per sample, streamed), summary.json
    /// (counts, Wilson 95 % interval of the convergence probability, worst samples), figures/.
    ///
    /// Same seed, same numbers, whatever --threads or --shard. Samples are the case study's
    /// (sample i of I3 = fig6-s<i> of `lvfmu case-study` with the same seed).
    MonteCarlo(MonteCarloArgs),
    /// The paper's open question (footnote 2): the smallest backstepping gains that still converge
    /// on every sample of I3 / I4, for κ = s·κ_paper and for κ(y) = κ1·y, in continuous time and
    /// with Δc sampled and held over h (where the held inner loop also bounds κ1 from above).
    ///
    /// A log grid of gains, then a bisection of every pass/fail transition; writes
    /// DIR/gain_study.json (every evaluated gain: converged count, worst settling time, the
    /// failing samples), DIR/report.md and DIR/figures/stable_region.png (κ1 against h).
    GainStudy(GainStudyArgs),
    /// Certify the FMUs on a vehicle box and communication step: design the gains, then a Monte
    /// Carlo through the FMUs (constant command 60 s and the pitch program 575 s), the 2^4
    /// corners, the worst-case search with each worst point re-run on the reference engine.
    ///
    /// Writes DIR/runs.csv (streamed), DIR/certificate.json, DIR/certificate.md and
    /// DIR/figures/*.png. Requirements: R1 max |Δ| <= Δ̄ on every run, R2 every run converged,
    /// R3 the search found no violation, R4 FMU and reference agree at the worst points. Exit
    /// status 0 only when all hold, 3 when one is violated (named on stderr), 1 on an error
    /// (2: a command-line usage error).
    Certify(CertifyArgs),
    /// Build the Python wheel (python/pyproject.toml, maturin): the lvfmu command for glibc 2.17,
    /// the portable FMUs of both FMI versions and the SSP files, the `lvfmu` Python module.
    ///
    /// Needs `pip install maturin==1.16.0 ziglang==0.17.0 cargo-zigbuild==0.24.0`. The FMUs and
    /// SSP files are installed under <prefix>/share/lvfmu, where the installed lvfmu and
    /// `lvfmu.fmu(id)` find them. Prints the wheel's path and size.
    Wheel {
        /// Output directory of the wheel.
        #[arg(long, value_name = "DIR", default_value = "dist")]
        out: PathBuf,
        /// Take the FMUs from DIR (FMI 2.0) and DIR3 (FMI 3.0), as `lvfmu build --portable --out
        /// DIR` wrote them (foreign platforms merged with --platform-binary included), instead of
        /// building them; each must pass `lvfmu validate --max-glibc 2.17`.
        #[arg(long, value_name = "DIR")]
        from_fmus: Option<PathBuf>,
        /// Only link the wheel's lvfmu (maturin: the workspace build's crates, lvfmu linked for
        /// glibc 2.17), write no wheel.
        #[arg(long)]
        compile_only: bool,
    },
    /// List the workspace's FMUs (the registry, lv-fmus): identifier, package, role, autopilot.
    ///
    /// One tab-separated line per FMU (`id package role autopilot`, `-` for the plant), or with
    /// --json an array of {"id", "package", "role", "autopilot", "fmi_versions", "files"} (files:
    /// the default path of each FMI version's .fmu); read by tests/*.sh and the Python tests.
    List {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Write the generated references docs/fmus/<id>.md (every variable of every FMU) and index.md.
    ///
    /// Each page: every variable (causality, variability, unit, range, accepted values,
    /// description with its equation), the intro and equations of the FMU's
    /// documentation/index.html, both FMI versions, the FMI 3.0 arrays, the Model Exchange states.
    ///
    /// With --check nothing is written: exit status 1 and one line per page that differs from what
    /// the tables give, is missing, or is extra.
    Docs {
        /// Output directory (default: <workspace>/docs/fmus).
        #[arg(long, value_name = "DIR")]
        out: Option<PathBuf>,
        /// Compare instead of writing.
        #[arg(long)]
        check: bool,
    },
}

fn run() -> anyhow::Result<ExitCode> {
    match Cli::parse().cmd {
        Cmd::Certify(a) => return commands::certify(a),
        Cmd::Docs { out, check } => return commands::docs(out, check),
        Cmd::Design { json, variant, design_box, step, verify, seed } => {
            design_cmd::design(design_cmd::DesignRequest {
                json,
                variant: variant.0,
                verify,
                seed,
                design_box: design_box.design_box()?,
                step,
            })
        }
        Cmd::Simulate(a) => simulate_cmd::simulate(a),
        Cmd::CaseStudy(a) => commands::case_study(a),
        Cmd::Build { out, out3, fmi_version, portable, only, platform_binary } => {
            fmu_build::build_with(&fmu_build::BuildOptions {
                out,
                out3,
                versions: fmi_version,
                portable,
                only,
                platform_binaries: platform_binary,
            })
            .map(|_| ())
        }
        Cmd::Validate { max_glibc, fmus } => {
            validate::run(&fmus, &validate::Options { max_glibc }).map_err(anyhow::Error::msg)
        }
        Cmd::Ssp { out, fmu_dir } => commands::ssp_write(out, fmu_dir),
        Cmd::CrossCheck { out, fmu_dir } => commands::cross_check(out, fmu_dir),
        Cmd::MonteCarlo(a) => lv_studies::monte_carlo::command(a.config()?),
        Cmd::GainStudy(a) => lv_studies::gain_study::command(a.config()),
        Cmd::Wheel { out, from_fmus, compile_only } => commands::wheel(&out, from_fmus.as_deref(), compile_only),
        Cmd::List { json } => {
            list::print(json);
            Ok(())
        }
    }
    .map(|()| ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    match run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
