//! The commands whose work is a library call: the options resolved (default directories, the
//! FMUs built first where a command needs them), the library called, its outcome printed.

use anyhow::{bail, ensure, Context, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use lv_cosim::ssp;
use lv_package::fmu_build::{self, workspace_root};
use lv_studies::case_study::{self, FmuOptions};
use lv_studies::{certify, Engine};

use crate::args::{fmu_dir_for, fmu_dir_or_default, CaseStudyArgs, CertifyArgs, SspSimArgs};

/// `lvfmu case-study`: checks the arguments, builds the FMUs (engines fmu, fmu-me, unless
/// --no-build; an installed lvfmu runs its installed FMUs) and runs the engine's case study.
pub fn case_study(a: CaseStudyArgs) -> Result<()> {
    ensure!(a.samples > 0, "--samples 0: expected at least 1");
    let output_step = a.output_step;
    ensure!(output_step.is_finite() && output_step > 0.0, "--output-step {output_step}: expected an interval > 0 s");
    let variant = a.variant.0;
    match a.engine.0 {
        Engine::Reference => case_study::run(&a.out, a.samples, a.seed, variant, a.step.unwrap_or(output_step)),
        Engine::Fmu | Engine::FmuMe => {
            let h = a.step.unwrap_or(lv_reference::case_study::SAMPLED_DESIGN_STEP);
            ensure!(h.is_finite() && h > 0.0, "--step {h}: expected a communication step > 0 s");
            let t0 = std::time::Instant::now();
            let v = a.fmi_version.0;
            let installed = lv_package::home::installed_share();
            let fmu_dir = if a.no_build || (installed.is_some() && a.fmu_dir.is_none()) {
                if let (false, Some(share)) = (a.no_build, &installed) {
                    eprintln!("case study: the installed FMUs of {} (an installed lvfmu builds none)", share.display());
                }
                fmu_dir_for(a.fmu_dir, v)?
            } else {
                eprintln!("case study: building the {v} FMUs (lvfmu build --fmi-version {})", v.number());
                let written = fmu_build::build_version(a.fmu_dir, v)?;
                written.first().and_then(|p| p.parent()).map(PathBuf::from).context("lvfmu build wrote no FMU")?
            };
            let build_s = t0.elapsed().as_secs_f64();
            case_study::run_fmu(&FmuOptions {
                out: a.out,
                samples: a.samples,
                seed: a.seed,
                variant,
                step: h,
                output_step,
                fmu_dir,
                build_s,
                model_exchange: a.engine.0 == Engine::FmuMe,
            })
        }
    }
}

/// `dir`, or `<workspace>/target/<name>`.
fn out_or_target(dir: Option<PathBuf>, name: &str) -> Result<PathBuf> {
    match dir {
        Some(d) => Ok(d),
        None => Ok(workspace_root()?.join("target").join(name)),
    }
}

/// `lvfmu ssp [--out DIR] [--fmu-dir DIR]`.
pub fn ssp_write(out: Option<PathBuf>, fmu_dir: Option<PathBuf>) -> Result<()> {
    ssp::write::write_all(&out_or_target(out, "ssp")?, &fmu_dir_or_default(fmu_dir)?).map(|_| ())
}

/// `lvfmu cross-check [--out DIR] [--fmu-dir DIR]`.
pub fn cross_check(out: Option<PathBuf>, fmu_dir: Option<PathBuf>) -> Result<()> {
    lv_package::cross_check::write(&out_or_target(out, "cross-check")?, &fmu_dir_or_default(fmu_dir)?).map(|_| ())
}

/// `lvfmu simulate --ssp FILE --step H --out FILE.csv`.
pub fn ssp_simulate(a: &SspSimArgs, step: f64, out: &Path) -> Result<()> {
    let Some(path) = &a.ssp else { bail!("--ssp FILE is required") };
    let sys = ssp::read::open(path)?;
    let o = ssp::run::SspOptions {
        step,
        stop_time: a.stop_time,
        scheme: a.scheme.0,
        clock: a.clock.0,
        init_exchange: a.init_exchange,
    };
    let r = ssp::run::run(&sys, &o).with_context(|| format!("{}", path.display()))?;
    std::fs::write(out, r.to_csv()).with_context(|| format!("cannot write {}", out.display()))?;
    let last = r.rows.last().cloned().unwrap_or_default();
    let col = |n: &str| r.columns.iter().position(|c| c == n).and_then(|i| last.get(i).copied());
    let summary = match (col("plant.theta"), col("guidance.theta_c")) {
        (Some(th), Some(tc)) => format!(", theta - theta_c at the end {:.3e} deg", (th - tc).to_degrees()),
        _ => String::new(),
    };
    eprintln!(
        "{}: {} components ({}), {:?}, {} steps of {} s to t = {} s ({}){summary}; {:.2} s ({:.2} s in FMU calls)",
        sys.name,
        sys.components.len(),
        r.order.join(" → "),
        o.scheme,
        r.steps,
        step,
        last.first().copied().unwrap_or(f64::NAN),
        out.display(),
        r.wall.as_secs_f64(),
        r.fmu_time.as_secs_f64()
    );
    Ok(())
}

/// `lvfmu docs`: exit 1 when `--check` finds a page out of date (each on stderr).
pub fn docs(out: Option<PathBuf>, check: bool) -> Result<ExitCode> {
    let shown = out.clone();
    let m = lv_package::docs::command(out, check)?;
    for line in &m {
        eprintln!("docs: {line}");
    }
    if m.is_empty() {
        return Ok(ExitCode::SUCCESS);
    }
    let dir = shown.map_or_else(|| "docs/fmus".to_string(), |d| d.display().to_string());
    eprintln!("docs: {} page(s) of {dir} out of date; run `lvfmu docs` to regenerate them", m.len());
    Ok(ExitCode::FAILURE)
}

/// `lvfmu certify`: exit 0 when every requirement holds (and with `--prove` every property is
/// proved), 3 (each violation, each property not proved, on stderr) otherwise.
pub fn certify(a: CertifyArgs) -> Result<ExitCode> {
    let limits = a.limits()?;
    let prove = a.prove;
    let cfg = a.config()?;
    let cert = certify::command_proving(&cfg, &limits, prove)?;
    let mut v = cert.violations();
    if let Some(p) = &cert.proof {
        v.extend(p.not_proved());
        eprintln!(
            "certify: --prove {} ({:.2} s)",
            if p.proved { "PROVED P1-P3 over the box at this step" } else { "NOT PROVED" },
            p.wall_s
        );
    }
    for line in &v {
        eprintln!("certify: {line}");
    }
    eprintln!(
        "certify: {} ({} runs, {} converged, max |Δ| {:.4} deg against Δ̄ {:.4} deg; {})",
        match (cert.passed, v.is_empty()) {
            (true, true) => "PASSED",
            (true, false) => "requirements PASSED, --prove NOT PROVED",
            (false, _) => "FAILED",
        },
        cert.runs,
        cert.converged,
        cert.max_abs_delta_deg,
        cert.delta_max_deg,
        cfg.out.join("certificate.md").display()
    );
    Ok(if v.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(certify::EXIT_VIOLATED) })
}

/// `lvfmu wheel [--out DIR] [--from-fmus DIR] [--compile-only]`.
pub fn wheel(out: &Path, from_fmus: Option<&Path>, compile_only: bool) -> Result<()> {
    if compile_only {
        ensure!(from_fmus.is_none(), "--compile-only packages no FMUs: drop --from-fmus");
        return lv_package::wheel::compile_only();
    }
    lv_package::wheel::build_wheel(out, from_fmus).map(|_| ())
}
