//! `lvfmu gain-study`: the paper's open question (footnote 2) — how much lower than the
//! synthesized κ can the backstepping gains go and still converge on every sample?
//!
//! The physics and the search are `lv_reference::gain_study`; here: the arguments, rayon over
//! the samples, DIR/gain_study.json (every evaluated gain), DIR/figures/stable_region.png
//! ([`figure`]) and DIR/report.md ([`report`]), and the small study of the case-study report
//! ([`case_study_section`]).

use anyhow::{ensure, Context, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::{Gains, SAMPLED_DESIGN_MARGIN};
use lv_reference::design::backstepping::Variant;
use lv_reference::design::sampled::{design_sampled, H_DOMAIN};
use lv_reference::gain_study::{
    evaluate_point, search, GainForm, Point, Region, SampleMap, SampleOutcome, SearchSpec, StudySet,
};
use lv_reference::scenario::Run;

pub mod figure;
pub mod report;

/// One gain study (`lvfmu gain-study`; each field is the option of its name).
#[derive(Debug, Clone)]
pub struct Config {
    /// Sample sets, comma-separated: I3 (Fig 6, constant G, 60 s), I4 (Fig 7, Eq 56 and the pitch
    /// program, 575 s).
    pub sets: Vec<String>,
    /// Samples per set (the case study's: sample i = fig6-s<i> / fig7-s<i> with the same seed).
    pub samples: usize,
    pub seed: u64,
    /// Loops, comma-separated, s: 0 = continuous time (Radau IIA), h > 0 = Δc sampled and held
    /// over h (1e-5 <= h <= 0.5).
    pub steps: Vec<f64>,
    /// Gain families, comma-separated: scaled (κ = s·κ_paper), linear (κ(y) = κ1·y).
    pub forms: Vec<String>,
    /// Bisection stops when the failing and the passing gain are within this ratio (> 1).
    pub ratio: f64,
    /// Worker threads (default: every core).
    pub threads: Option<usize>,
    /// Output directory: gain_study.json, report.md, figures/stable_region.png.
    pub out: PathBuf,
}

/// What the command runs, checked.
#[derive(Debug, Clone)]
pub struct Plan {
    pub sets: Vec<StudySet>,
    pub samples: usize,
    pub seed: u64,
    /// None = continuous.
    pub steps: Vec<Option<f64>>,
    pub forms: Vec<GainForm>,
    pub ratio: f64,
}

impl Plan {
    pub fn from_config(a: &Config) -> Result<Self> {
        ensure!(a.samples > 0, "--samples 0: expected at least 1");
        let sets = a
            .sets
            .iter()
            .map(|s| {
                StudySet::parse(s.trim()).with_context(|| format!("--sets: unknown set `{s}` (expected I3 or I4)"))
            })
            .collect::<Result<Vec<_>>>()?;
        let forms = a
            .forms
            .iter()
            .map(|s| {
                GainForm::ALL
                    .into_iter()
                    .find(|f| f.name() == s.trim())
                    .with_context(|| format!("--forms: unknown family `{s}` (expected scaled or linear)"))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut steps = Vec::new();
        for &h in &a.steps {
            ensure!(
                h == 0.0 || (h.is_finite() && (1e-5..=0.5).contains(&h)),
                "--steps {h}: expected 0 (continuous) or a step 1e-5 <= h <= 0.5 s"
            );
            steps.push((h > 0.0).then_some(h));
        }
        ensure!(!sets.is_empty() && !forms.is_empty() && !steps.is_empty(), "--sets, --forms, --steps: none given");
        ensure!(a.ratio.is_finite() && a.ratio > 1.0, "--ratio {}: expected a ratio > 1", a.ratio);
        Ok(Self { sets, samples: a.samples, seed: a.seed, steps, forms, ratio: a.ratio })
    }
}

/// Samples mapped over the current rayon pool (results in the runs' order).
struct Rayon;

impl SampleMap for Rayon {
    fn map(&self, runs: &[Run], f: &(dyn Fn(&Run) -> SampleOutcome + Sync)) -> Vec<SampleOutcome> {
        runs.par_iter().map(f).collect()
    }
}

/// The FMUs' sampled κ1 (`design::sampled`, margin 0.8, the paper's box) at a step.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FmuSampled {
    pub h: f64,
    pub kappa_1: f64,
    /// κ̄ = coth(h/(2τ̲a))/B̄: the held inner loop's stability limit at B̄.
    pub inner_limit: f64,
}

/// One search and its wall time.
#[derive(Debug, Clone, Serialize)]
pub struct RegionRun {
    #[serde(flatten)]
    pub region: Region,
    pub wall_s: f64,
}

/// gain_study.json.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub samples: usize,
    pub seed: u64,
    pub sets: Vec<StudySet>,
    /// null = continuous.
    pub steps: Vec<Option<f64>>,
    pub forms: Vec<GainForm>,
    pub kp: f64,
    pub kd: f64,
    /// The paper's synthesized κ1..κ10 (variant `paper`).
    pub paper_kappa: [f64; 10],
    pub fmu_sampled: Vec<FmuSampled>,
    /// The FMUs' sampled κ1 flown on each set at its step (stage `fmu`).
    pub fmu_points: Vec<Point>,
    pub regions: Vec<RegionRun>,
    pub threads: usize,
    pub wall_s: f64,
    /// JSON has no ∞: `null` in a gain-study number means ∞ (a run that did not complete).
    pub note: &'static str,
}

impl Study {
    pub fn paper_law(&self) -> BacksteppingLaw {
        Gains::case_study(Variant::Paper).backstepping_law()
    }
    pub fn region(&self, set: StudySet, h: Option<f64>, form: GainForm) -> Option<&Region> {
        self.regions.iter().map(|r| &r.region).find(|r| r.set == set && r.h == h && r.form == form)
    }
    pub fn fmu_kappa_1(&self, h: f64) -> Option<f64> {
        self.fmu_sampled.iter().find(|f| f.h == h).map(|f| f.kappa_1)
    }
    pub fn fmu_point(&self, set: StudySet, h: f64) -> Option<&Point> {
        self.fmu_points.iter().find(|p| p.set == set && p.h == Some(h))
    }
}

/// Runs every search of the plan on the current rayon pool; `progress` sees each point.
pub fn run_plan(plan: &Plan, progress: &mut dyn FnMut(&Point)) -> Study {
    let t0 = Instant::now();
    let gains = Gains::case_study(Variant::Paper);
    let paper = gains.backstepping_law();
    let inp = gains.kappa.inputs;
    let fmu_sampled: Vec<FmuSampled> = plan
        .steps
        .iter()
        .flatten()
        .filter(|h| H_DOMAIN.contains(**h))
        .map(|&h| {
            let d = design_sampled(inp.kp, inp.kd, inp.g, inp.tau_a, h, SAMPLED_DESIGN_MARGIN);
            FmuSampled { h, kappa_1: d.kappa_1, inner_limit: d.inner_limit }
        })
        .collect();
    let mut regions = Vec::new();
    let mut fmu_points = Vec::new();
    for &set in &plan.sets {
        let runs = set.runs(plan.samples, plan.seed);
        if plan.forms.contains(&GainForm::Linear) {
            for f in &fmu_sampled {
                let f: &FmuSampled = f;
                let p = evaluate_point(GainForm::Linear, set, Some(f.h), f.kappa_1, "fmu", &paper, &runs, &Rayon);
                progress(&p);
                fmu_points.push(p);
            }
        }
        for &h in &plan.steps {
            for &form in &plan.forms {
                let spec = SearchSpec { ratio_tol: plan.ratio, ..SearchSpec::default_for(form, h) };
                let t1 = Instant::now();
                let region = search(form, set, h, &spec, &paper, &runs, &Rayon, progress);
                regions.push(RegionRun { region, wall_s: t1.elapsed().as_secs_f64() });
            }
        }
    }
    Study {
        samples: plan.samples,
        seed: plan.seed,
        sets: plan.sets.clone(),
        steps: plan.steps.clone(),
        forms: plan.forms.clone(),
        kp: paper.kp,
        kd: paper.kd,
        paper_kappa: paper.kappa,
        fmu_sampled,
        fmu_points,
        regions,
        threads: rayon::current_num_threads(),
        wall_s: t0.elapsed().as_secs_f64(),
        note: "null in a number field means infinity (a run that did not complete); h null = continuous time",
    }
}

/// "continuous" or "h = 0.01 s".
pub fn loop_name(h: Option<f64>) -> String {
    match h {
        None => "continuous".to_string(),
        Some(h) => format!("h = {h} s"),
    }
}

fn progress_line(p: &Point) {
    eprintln!(
        "gain-study {} {} {} {} = {:.4e} ({}): {}/{} converged{}{}{}, worst settling {:.2} s",
        p.set.name(),
        loop_name(p.h),
        p.form.name(),
        p.form.symbol(),
        p.gain,
        p.stage,
        p.converged,
        p.samples,
        if p.not_converged > 0 { format!(", {} not converged", p.not_converged) } else { String::new() },
        if p.diverged > 0 { format!(", {} diverged", p.diverged) } else { String::new() },
        if p.solver_failed > 0 { format!(", {} SOLVER FAILURES", p.solver_failed) } else { String::new() },
        p.worst_settling_time
    );
}

/// Writes gain_study.json, report.md and figures/stable_region.png into `out`.
pub fn write(out: &Path, study: &Study) -> Result<()> {
    let fig_dir = out.join("figures");
    for d in [out, &fig_dir] {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let json = serde_json::to_string_pretty(study)?;
    let p = out.join("gain_study.json");
    std::fs::write(&p, json).with_context(|| format!("cannot write {}", p.display()))?;
    let p = out.join("report.md");
    std::fs::write(&p, report::report(study)).with_context(|| format!("cannot write {}", p.display()))?;
    figure::stable_region(&fig_dir.join("stable_region.png"), study)
}

/// `lvfmu gain-study`.
pub fn command(a: Config) -> Result<()> {
    let plan = Plan::from_config(&a)?;
    let threads = a.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()));
    ensure!(threads >= 1, "--threads 0: expected at least one thread");
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let study = pool.install(|| run_plan(&plan, &mut progress_line));
    write(&a.out, &study)?;
    eprintln!(
        "gain-study: {} searches in {:.1} s on {threads} threads → {}",
        study.regions.len(),
        study.wall_s,
        a.out.display()
    );
    print!("{}", report::summary_table(&study));
    Ok(())
}

/// The section of the case-study report: the study on I3 with the case study's samples and seed
/// (the paper's 20 and seed 1 by default), continuous and held at the FMUs' 10 ms, both families
/// (a few seconds at 20 samples, in proportion to the samples); the whole grid is `lvfmu
/// gain-study`.
pub fn case_study_section(samples: usize, seed: u64) -> String {
    let plan = Plan {
        sets: vec![StudySet::I3],
        samples,
        seed,
        steps: vec![None, Some(lv_reference::case_study::SAMPLED_DESIGN_STEP)],
        forms: GainForm::ALL.to_vec(),
        ratio: 1.05,
    };
    let study = run_plan(&plan, &mut |_| {});
    let mut s = report::footnote_section(&study);
    s.push_str(&format!(
        "\n(Computed for this report on I3 only, {samples} sample{}, seed {seed}: the case study's; `lvfmu gain-study \
         --out DIR` runs I3 and I4 at h ∈ {{continuous, 1e-4, 1e-3, 1e-2, 5e-2}} s and draws the stable region.)\n",
        if samples == 1 { "" } else { "s" }
    ));
    s
}
