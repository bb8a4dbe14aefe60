//! report.md of `lvfmu gain-study` and its section "The paper's open question (footnote 2)",
//! also used by the case-study report.

use std::fmt::Write as _;

use lv_reference::gain_study::{Edge, GainForm, Region, StableInterval};

use super::{loop_name, Study};

/// The paper's footnote 2 (section 5.2), as printed.
pub const FOOTNOTE_2: &str = "Such large gains might lead to numerical instability in the real engineering. However, \
since design of stabilizers by robust backstepping tends to be conservative, it is extremely likely that that much \
lower gains can be employed in practical applications. Investigating numerically the latter fact goes beyond the \
objective of the present work";

fn e(x: f64) -> String {
    format!("{x:.3e}")
}

/// The lower end of an interval: "1.234e0 (fails at 1.18e0)" or "≤ 1e-3 (grid bottom)".
fn fmt_min(m: &Edge) -> String {
    match m.failing {
        Some(f) => format!("{} (fails at {})", e(m.passing), e(f)),
        None => format!("≤ {} (lowest gain tried)", e(m.passing)),
    }
}

/// The upper end: "2.9e0 (fails at 3.1e0)" or "≥ 1e12 (highest gain tried)".
fn fmt_max(m: &Edge) -> String {
    match m.failing {
        Some(f) => format!("{} (fails at {})", e(m.passing), e(f)),
        None => format!("≥ {} (highest gain tried)", e(m.passing)),
    }
}

/// The interval reported for a region: the one holding the paper's gain, else the widest.
fn main_interval<'a>(study: &Study, r: &'a Region) -> Option<&'a StableInterval> {
    r.main_interval(r.form.paper_gain(&study.paper_law()))
}

fn cells(study: &Study, r: Option<&Region>) -> (String, String) {
    match r {
        None => ("—".into(), "—".into()),
        Some(r) => match main_interval(study, r) {
            None => (format!("none ({})", best(r)), "—".into()),
            Some(i) => {
                let extra = if r.intervals.len() > 1 {
                    format!(" (+{} more intervals)", r.intervals.len() - 1)
                } else {
                    String::new()
                };
                (fmt_min(&i.min), format!("{}{extra}", fmt_max(&i.max)))
            }
        },
    }
}

/// "best 19/20 at κ1 = 1.155e0": the gain with the most converged samples (the smallest such gain).
fn best(r: &Region) -> String {
    let mut pts: Vec<&lv_reference::gain_study::Point> = r.points.iter().collect();
    pts.sort_by(|a, b| a.gain.total_cmp(&b.gain));
    let top = pts.iter().map(|p| p.converged).max().unwrap_or(0);
    match pts.iter().find(|p| p.converged == top) {
        Some(p) if p.converged > 0 => {
            format!("best {}/{} at {} = {}", p.converged, p.samples, r.form.symbol(), e(p.gain))
        }
        _ => "no sample converges at any gain tried".to_string(),
    }
}

/// The stable-region table: one row per set and loop.
pub fn summary_table(study: &Study) -> String {
    let mut s = "| set | loop | κ1 min | κ1 max | s min | s max | FMUs' sampled κ1 |\n|---|---|---|---|---|---|---|\n"
        .to_string();
    for &set in &study.sets {
        for &h in &study.steps {
            let (lmin, lmax) = cells(study, study.region(set, h, GainForm::Linear));
            let (smin, smax) = cells(study, study.region(set, h, GainForm::Scaled));
            let fmu = h.and_then(|h| study.fmu_kappa_1(h)).map_or("—".to_string(), |k| {
                let c = h
                    .and_then(|h| study.fmu_point(set, h))
                    .map_or(String::new(), |p| format!(": {}/{} converged", p.converged, p.samples));
                format!("{}{c}", e(k))
            });
            let _ = writeln!(s, "| {} | {} | {lmin} | {lmax} | {smin} | {smax} | {fmu} |", set.name(), loop_name(h));
        }
    }
    s
}

/// ", 19/20 converged there" for the FMUs' κ1 at a step.
fn fmu_count(study: &Study, set: lv_reference::gain_study::StudySet, h: Option<f64>) -> String {
    h.and_then(|h| study.fmu_point(set, h))
        .map_or(String::new(), |p| format!(" ({}/{} converged there)", p.converged, p.samples))
}

/// log10(a / b), one decimal.
fn orders(a: f64, b: f64) -> String {
    format!("{:.1}", (a / b).log10())
}

/// The point of a region at (about) `gain`, if it was evaluated.
fn point_at(r: &Region, gain: f64) -> Option<&lv_reference::gain_study::Point> {
    r.points.iter().find(|p| (p.gain / gain).ln().abs() < 1e-9)
}

/// The section "The paper's open question (footnote 2)" (markdown, starting with its `##` title).
pub fn footnote_section(study: &Study) -> String {
    let paper = study.paper_law();
    let k1 = paper.kappa[0];
    let n = study.samples;
    let mut s = String::from("## The paper's open question (footnote 2)\n\n");
    let _ = writeln!(s, "> {FOOTNOTE_2}. (footnote 2, section 5.2)\n");
    let _ = writeln!(
        s,
        "Searched (`lv_reference::gain_study`): for κ(y) = κ1·y and for κ(y) = s·κ_paper(y) (κ_paper: κ1 = {} … \
         κ10 = {}), the gains at which **all {n}** samples (seed {}) converge by the case study's criterion; a log \
         grid, then a bisection of each pass/fail transition to a ratio of {}. \"fails at\" is the neighbouring \
         gain where at least one sample did not converge.\n",
        e(k1),
        e(paper.kappa[9]),
        study.seed,
        study.regions.first().map_or(1.05, |r| r.region.spec.ratio_tol)
    );
    s.push_str(&summary_table(study));
    s.push('\n');
    let mut answer = Vec::new();
    for &set in &study.sets {
        if let Some(r) = study.region(set, None, GainForm::Linear) {
            match main_interval(study, r) {
                Some(i) => answer.push(format!(
                    "in continuous time the linear law converges on all {n} samples of {} down to κ1 = {} — {} orders \
                     of magnitude below the paper's κ1 = {}",
                    set.name(),
                    e(i.min.passing),
                    orders(k1, i.min.passing),
                    e(k1)
                )),
                None => {
                    answer.push(format!("in continuous time no linear κ1 tried converges on all of {}", set.name()))
                }
            }
        }
        if let Some(r) = study.region(set, None, GainForm::Scaled) {
            if let Some(i) = main_interval(study, r) {
                let worst = point_at(r, i.min.passing).map_or(f64::NAN, |p| p.worst_tracking_error);
                // The final-window error along the grid, every 20 decades of s down to s_min.
                let mut trend: Vec<String> = r
                    .points
                    .iter()
                    .filter(|p| p.stage == "grid" && p.passes && (p.gain.log10().round() as i64) % 20 == 0)
                    .map(|p| format!("{} at s = {}", e(p.worst_tracking_error), e(p.gain)))
                    .collect();
                trend.reverse();
                answer.push(format!(
                    "the paper's polynomial scaled by s converges on {} down to s = {} ({} orders of magnitude; its \
                     linear coefficient s·κ1 = {} is then negligible: near y = 0 the law is almost flat, like a dead \
                     zone, so small errors are hardly corrected — the worst final-window |Θ − Θc| grows as s falls, \
                     {}, and {} rad at s_min, where it crosses the criterion's bound: s_min measures the \
                     criterion's tolerance as much as the law)",
                    set.name(),
                    e(i.min.passing),
                    orders(1.0, i.min.passing),
                    e(i.min.passing * k1),
                    trend.join(", "),
                    e(worst)
                ));
            }
        }
    }
    let mut held = Vec::new();
    for &set in &study.sets {
        for h in study.steps.iter().flatten() {
            let h = Some(*h);
            if let Some(r) = study.region(set, h, GainForm::Linear) {
                let fmu = h.and_then(|h| study.fmu_kappa_1(h));
                match main_interval(study, r) {
                    Some(i) => {
                        let inside = fmu.map_or(String::new(), |f| {
                            let within = i.min.passing <= f && f <= i.max.passing;
                            format!("; the FMUs' κ1 = {} is {}", e(f), if within { "inside" } else { "**outside**" })
                        });
                        let inside = format!("{inside}{}", fmu_count(study, set, h));
                        held.push(format!(
                            "{} at {}: κ1 ∈ [{}, {}], {}–{} orders of magnitude below the paper's κ1{inside}",
                            set.name(),
                            loop_name(h),
                            e(i.min.passing),
                            e(i.max.passing),
                            orders(k1, i.max.passing),
                            orders(k1, i.min.passing)
                        ));
                    }
                    None => held.push(format!(
                        "{} at {}: no κ1 tried converges on all samples ({}){}",
                        set.name(),
                        loop_name(h),
                        best(r),
                        fmu.map_or(String::new(), |f| format!("; the FMUs' κ1 = {}{}", e(f), fmu_count(study, set, h)))
                    )),
                }
            }
            if let Some(r) = study.region(set, h, GainForm::Scaled) {
                let p1 = point_at(r, 1.0).map_or("not evaluated".to_string(), |p| {
                    format!("{}/{} converged, {} diverged", p.converged, p.samples, p.diverged)
                });
                let si = match main_interval(study, r) {
                    Some(i) => format!("s ∈ [{}, {}]", e(i.min.passing), e(i.max.passing)),
                    None => {
                        let first_div =
                            r.points.iter().filter(|p| p.diverged > 0).map(|p| p.gain).fold(f64::INFINITY, f64::min);
                        if first_div.is_finite() {
                            format!(
                                "no s tried converges on all samples (a sample blows up from s = {} on, every grid \
                                 gain below that is too weak)",
                                e(first_div)
                            )
                        } else {
                            "no s tried converges on all samples".to_string()
                        }
                    }
                };
                held.push(format!("{} at {}, scaled: {si}; the paper's κ (s = 1): {p1}", set.name(), loop_name(h)));
            }
        }
    }
    s.push_str("**What the numbers show.** ");
    if answer.is_empty() {
        s.push_str("(no continuous-time search in this study)");
    } else {
        s.push_str("Yes, much lower gains do: ");
        s.push_str(&answer.join("; "));
        s.push('.');
    }
    s.push('\n');
    if !held.is_empty() {
        s.push_str(
            "\nWith Δc sampled and held (what a digital autopilot or an FMU co-simulation does) the question \
             turns around: the paper's κ are not merely conservative but unusable, and the gains must lie in a \
             window bounded above by the held inner loop's stability (κ'(y)·(1 + ‖z‖²)² below about \
             coth(h/(2τa)) ≈ 2τa/h, `design::sampled`) and below by the convergence in the run's time:\n\n",
        );
        for l in held {
            let _ = writeln!(s, "- {l}");
        }
    }
    // The bisection's assumption and the solver failures.
    let non_monotone: Vec<String> = study
        .regions
        .iter()
        .filter(|r| !r.region.monotone_on_grid)
        .map(|r| format!("{} {} {}", r.region.set.name(), loop_name(r.region.h), r.region.form.name()))
        .collect();
    let _ = writeln!(
        s,
        "\nMonotonicity (the bisection's assumption): {}",
        if non_monotone.is_empty() {
            "on every search the gains that pass form one interval on the grid (every grid point, a decade \
             apart for κ1, five decades for s), and at each edge the gains 2× and 4× beyond it fail and 2× and \
             4× inside it pass."
                .to_string()
        } else {
            format!(
                "**does not hold** for {} (several intervals on the grid, or a check point 2×/4× from an edge that \
                 disagrees with it: `contradictions` in gain_study.json).",
                non_monotone.join(", ")
            )
        }
    );
    let failures: Vec<String> = study
        .regions
        .iter()
        .flat_map(|r| r.region.points.iter())
        .filter(|p| p.solver_failed > 0)
        .map(|p| {
            let ids: Vec<String> = p
                .failures
                .iter()
                .filter(|f| f.1 == lv_reference::gain_study::Verdict::SolverFailed)
                .map(|f| format!("{} ({})", f.0, f.2.as_deref().unwrap_or("?")))
                .collect();
            format!(
                "{} {} {} {} = {}: {}",
                p.set.name(),
                loop_name(p.h),
                p.form.name(),
                p.form.symbol(),
                e(p.gain),
                ids.join(", ")
            )
        })
        .collect();
    let retried: usize = study.regions.iter().flat_map(|r| r.region.points.iter()).map(|p| p.retried).sum();
    let runs: usize = study.regions.iter().flat_map(|r| r.region.points.iter()).map(|p| p.samples).sum();
    let _ = writeln!(
        s,
        "\nRetries: {retried} of {runs} runs stopped with the integrator giving up and were run again — \
         continuous: the w form at rtol 1e-11 (atol 1e-14) instead of 1e-9, then the Δ form at rtol 1e-11; \
         held: the same run recording every step, to see whether |Δ| had passed {:e} rad (then counted as \
         diverged) before Dormand–Prince failed (`lv_reference::gain_study::attempts`).",
        lv_reference::gain_study::BLOWN_UP_DELTA
    );
    if failures.is_empty() {
        let _ = writeln!(
            s,
            "\nSolver failures: none (every sample either converged, ran to the end unconverged, or blew up)."
        );
    } else {
        let _ = writeln!(
            s,
            "\nSolver failures (counted as not converged, not as a verdict on the gain): {}",
            failures.len()
        );
        for f in failures.iter().take(20) {
            let _ = writeln!(s, "- {f}");
        }
    }
    s
}

/// The whole report.md.
pub fn report(study: &Study) -> String {
    let mut s = String::from("# Gain study\n\n");
    let sets: Vec<&str> = study.sets.iter().map(|x| x.name()).collect();
    let _ = writeln!(
        s,
        "Sets {} ({} samples each, seed {}; I3 = Fig 6: constant G, Θc = 0, 60 s; I4 = Fig 7: Eq 56, the \
         pitch program, 575 s), loops {}, kp = {}, kd = {}. Continuous runs: the pitch loop in w = Δ − v*(z) \
         (I3 `simulate_pitch_w`, I4 `simulate_tracking_w`, Θ̃' = Q − Θ̇c), Radau IIA, rtol 1e-9; \
         held runs: Δc held over h, the plant integrated with Dormand–Prince at rtol 1e-12 inside each step. \
         {} searches, {} gains evaluated, {:.1} s wall on {} threads.\n",
        sets.join(", "),
        study.samples,
        study.seed,
        study.steps.iter().map(|h| loop_name(*h)).collect::<Vec<_>>().join(", "),
        study.kp,
        study.kd,
        study.regions.len(),
        study.regions.iter().map(|r| r.region.points.len()).sum::<usize>(),
        study.wall_s,
        study.threads
    );
    s.push_str(&footnote_section(study));
    s.push_str(
        "\n## Searches\n\n| set | loop | family | gains evaluated | intervals | wall, s |\n|---|---|---|---|---|---|\n",
    );
    for r in &study.regions {
        let iv: Vec<String> =
            r.region.intervals.iter().map(|i| format!("[{}, {}]", e(i.min.passing), e(i.max.passing))).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.1} |",
            r.region.set.name(),
            loop_name(r.region.h),
            r.region.form.name(),
            r.region.points.len(),
            if iv.is_empty() { "none".to_string() } else { iv.join(" ") },
            r.wall_s
        );
    }
    s.push_str("\n![stable region](figures/stable_region.png)\n");
    s
}
