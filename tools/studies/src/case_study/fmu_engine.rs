//! `lvfmu case-study --engine fmu`: the FMUs co-simulated by [`lv_cosim::master`], each run beside
//! the reference engine's sampled loop at the same step (and, for Figs 6, 7 and 10, the
//! continuous loop with the paper's κ). With `--engine fmu-me` ([`FmuOptions::model_exchange`])
//! the paper-κ backstepping runs of Figs 6, 7 and 10 also go through the separate Model Exchange
//! FMUs, beside that continuous loop ([`super::fmu_me`]).

use anyhow::Context;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::{EngineOptions, GainSet, Gains, SAMPLED_DESIGN_STEP};
use lv_reference::design::backstepping::Variant;
use lv_reference::scenario::{Figure, Run};
use lv_reference::sim::Column;

use super::eval::{self, dtheta_onset, max_abs_dtheta_deg, FigEval};
use super::fmu_me::{self, MeRun};
use super::markdown::{self, cell, converged, verdict};
use super::report::{self, FigureBody, FigureReport, Figures, FmuMeta, FmuReport, MeSection, ReferenceSection};
use super::{create_dirs, figures, runner, write_csvs, Done};
use lv_cosim::master::{self, MasterOptions, StepPolicy};

/// Settings of `lvfmu case-study --engine fmu`.
pub struct FmuOptions {
    pub out: PathBuf,
    pub samples: usize,
    pub seed: u64,
    pub variant: Variant,
    /// Communication step, s.
    pub step: f64,
    pub output_step: f64,
    pub fmu_dir: PathBuf,
    /// Time spent building the FMUs before, s.
    pub build_s: f64,
    /// `--engine fmu-me`: the paper-κ backstepping runs of Figs 6, 7, 10 through the separate
    /// Model Exchange FMUs too.
    pub model_exchange: bool,
}

/// The figures also run with the continuous reference loop and the paper's κ.
fn with_continuous(fig: Figure) -> bool {
    matches!(fig, Figure::Fig6 | Figure::Fig7 | Figure::Fig10)
}

/// One run co-simulated with the FMUs, beside the reference engine.
struct Trio {
    fmu: Done,
    reference: Done,
    continuous: Option<Done>,
    /// The run through the Model Exchange FMUs (engine fmu-me), beside `continuous`.
    me: Option<MeRun>,
    dtheta_deg: f64,
    /// When |ΔΘ| first exceeds 1e-6 deg, s.
    onset_s: Option<f64>,
}

/// What every figure's runs share.
struct Setup<'a> {
    o: &'a FmuOptions,
    gains: Gains,
    law: BacksteppingLaw,
    master: MasterOptions,
    sampled: EngineOptions,
    continuous: EngineOptions,
    /// Closed-loop runs over all figures, and how many have started.
    total: usize,
    started: AtomicUsize,
}

/// Sums over the runs for the cost section.
#[derive(Default)]
struct Cost {
    fmu_calls: f64,
    fmu_wall: f64,
    ref_wall: f64,
    steps: usize,
}

/// Everything the report needs, collected figure by figure.
#[derive(Default)]
struct Collected {
    figures: Figures,
    reference: Figures,
    continuous: Figures,
    rows: Vec<String>,
    notes: Vec<String>,
    worst: BTreeMap<&'static str, f64>,
    cost: Cost,
    /// Engine fmu-me: the Model Exchange runs, figure by figure.
    me: Option<MeSection>,
}

/// The case study on the FMUs.
pub fn run_fmu(o: &FmuOptions) -> anyhow::Result<()> {
    let t_all = Instant::now();
    let (csv_dir, fig_dir) = create_dirs(&o.out)?;
    let ref_csv = csv_dir.join("reference");
    std::fs::create_dir_all(&ref_csv).with_context(|| format!("cannot create {}", ref_csv.display()))?;
    master::require_fmus(&o.fmu_dir, lv_fmus::FMUS.iter().map(|f| f.id))
        .context("the case study needs every FMU of the registry (drop --no-build to build them)")?;
    let gains = Gains::case_study(o.variant);
    let setup = Setup {
        o,
        law: gains.backstepping_law(),
        gains,
        master: MasterOptions {
            steps: StepPolicy::Fixed(o.step),
            output_step: o.output_step,
            gain_set: GainSet::Braking,
        },
        sampled: EngineOptions {
            dt_out: o.output_step,
            sampled: Some(o.step),
            gain_set: GainSet::Braking,
            ..EngineOptions::default()
        },
        continuous: EngineOptions { dt_out: o.output_step, ..EngineOptions::default() },
        total: Figure::CLOSED_LOOP.iter().map(|f| f.runs(o.samples, o.seed).len()).sum(),
        started: AtomicUsize::new(0),
    };
    let fig2 = eval::fig2(&setup.gains, o.samples, o.seed);
    figures::draw_fig2(&fig_dir, &setup.gains, &fig2.g)?;
    let mut c = Collected { me: o.model_exchange.then(MeSection::new), ..Collected::default() };
    let me_csv = csv_dir.join("model-exchange");
    if o.model_exchange {
        std::fs::create_dir_all(&me_csv).with_context(|| format!("cannot create {}", me_csv.display()))?;
    }
    if !fig2.paper_ranges {
        c.notes.push(
            "- **Fig 2** (no engine: the closed form of Eq 58): the specs hold but not the paper's printed ranges — \
             samples near G̲ have damping ζ ≈ 0.8 with kp = 0.43, kd = 0.99, i.e. about 1.3 % overshoot, where the \
             paper prints Mp ≤ 0.2 %."
                .to_string(),
        );
    }
    for fig in Figure::CLOSED_LOOP {
        let trios = simulate_figure(&setup, fig)?;
        let fmu_done: Vec<Done> = trios.iter().map(|t| t.fmu.clone()).collect();
        let ref_done: Vec<Done> = trios.iter().map(|t| t.reference.clone()).collect();
        write_csvs(&csv_dir, &fmu_done)?;
        write_csvs(&ref_csv, &ref_done)?;
        let me_done: Vec<Done> = trios.iter().filter_map(|t| t.me.as_ref().map(|m| m.done.clone())).collect();
        write_csvs(&me_csv, &me_done)?;
        figures::draw(&fig_dir, fig, &fmu_done, &ref_done, " - FMU solid, reference dashed")?;
        collect_figure(&setup, fig, &trios, &fmu_done, &ref_done, &mut c);
    }
    let wall = t_all.elapsed().as_secs_f64();
    let md = markdown_report(&setup, &fig2, &c, wall)?;
    let meta = meta(&setup, &c, wall);
    let Collected { figures, reference, continuous, me, .. } = c;
    let reference =
        ReferenceSection { figures: reference, engine: "reference-sampled", step: o.step, gain_set: "braking" };
    let doc =
        FmuReport { fig2: fig2.report, figures, reference, reference_continuous: continuous, model_exchange: me, meta };
    report::write(&o.out, &doc, &md)?;
    eprintln!(
        "case study (engine {}): {} co-simulations in {:.1} s wall (build {:.1} s); FMU runs {:.1} s summed, \
         {:.1} s inside FMU calls; reference runs {:.1} s; report in {}",
        doc.meta.engine,
        setup.total,
        wall + o.build_s,
        o.build_s,
        doc.meta.fmu_runs_s,
        doc.meta.fmu_calls_s,
        doc.meta.reference_runs_s,
        o.out.display()
    );
    Ok(())
}

/// Co-simulates every run of `fig`, each beside the reference engine, on the worker threads.
fn simulate_figure(s: &Setup<'_>, fig: Figure) -> anyhow::Result<Vec<Trio>> {
    let runs = fig.runs(s.o.samples, s.o.seed);
    runner::par_map(&runs, |run| simulate_one(s, fig, run))?.into_iter().collect()
}

/// One run: the FMUs, the reference's sampled loop (and continuous loop), their difference.
fn simulate_one(s: &Setup<'_>, fig: Figure, run: &Run) -> anyhow::Result<Trio> {
    let r = master::simulate(&s.o.fmu_dir, run, &s.gains, &s.master)?;
    let summary = lv_reference::sim::summarize(&r.traj);
    let fmu = Done {
        run: run.clone(),
        traj: r.traj,
        summary,
        seconds: r.wall.as_secs_f64(),
        fmu_s: r.fmu_time.as_secs_f64(),
        error: r.error,
    };
    let reference = runner::reference_done(run, &s.gains, &s.sampled);
    let continuous = with_continuous(fig).then(|| runner::reference_done(run, &s.gains, &s.continuous));
    let me = match &continuous {
        Some(c) if s.o.model_exchange && fmu_me::wanted(fig, run) => {
            Some(fmu_me::run_me(&s.o.fmu_dir, run, &s.gains, s.o.output_step, c)?)
        }
        _ => None,
    };
    let dtheta_deg = max_abs_dtheta_deg(&fmu.traj, &reference.traj);
    let onset_s = dtheta_onset(&fmu.traj, &reference.traj, 1e-6);
    let k = s.started.fetch_add(1, Ordering::SeqCst) + 1;
    let stopped = fmu
        .error
        .as_ref()
        .map_or(String::new(), |e| format!(" [stopped: {}]", e.chars().take(160).collect::<String>()));
    eprintln!(
        "[{k}/{}] {} {}: FMU {} (tracking error {:.2e} deg, {} steps, {:.2} s, {:.2} s in FMU calls){stopped}; \
         reference {}; max |dTheta| {dtheta_deg:.2e} deg",
        s.total,
        run.id,
        run.autopilot.name(),
        converged(&fmu),
        fmu.summary.tracking_error.to_degrees(),
        fmu.traj.stats.accepted,
        fmu.seconds,
        fmu.fmu_s,
        converged(&reference),
    );
    if let Some(m) = &me {
        eprintln!(
            "[{k}/{}] {} through the Model Exchange FMUs (paper κ): {} ({} Radau steps, {:.2} s; reference {} steps, \
             {:.2} s); max |dTheta| vs the continuous reference {:.2e} rad{}",
            s.total,
            run.id,
            converged(&m.done),
            m.stats.accepted,
            m.done.seconds,
            m.reference_stats.accepted,
            m.reference_s,
            m.dtheta_rad,
            m.done.error.as_ref().map_or(String::new(), |e| format!(" [stopped: {e}]"))
        );
    }
    Ok(Trio { fmu, reference, continuous, me, dtheta_deg, onset_s })
}

/// Sets `max_abs_dtheta_deg` on every run (and the set) of a figure's report value.
fn annotate_dtheta(r: &mut FigureReport, trios: &[Trio]) {
    match &mut r.body {
        FigureBody::ByAutopilot(cells) => {
            for t in trios {
                if let Some(cell) = cells.get_mut(t.fmu.run.autopilot.json_key()) {
                    cell.max_abs_dtheta_deg = Some(t.dtheta_deg);
                    if let Some(run) = cell.runs.first_mut() {
                        run.max_abs_dtheta_deg = Some(t.dtheta_deg);
                        run.dtheta_onset_s = Some(t.onset_s);
                    }
                }
            }
        }
        FigureBody::Set(set) => {
            set.max_abs_dtheta_deg = Some(trios.iter().map(|t| t.dtheta_deg).fold(0.0f64, f64::max));
            for (run, t) in set.runs.iter_mut().zip(trios) {
                run.max_abs_dtheta_deg = Some(t.dtheta_deg);
                run.dtheta_onset_s = Some(t.onset_s);
            }
        }
    }
}

/// Evaluates one figure (FMU, reference, continuous reference) into `c`: report values, the
/// table row and the notes on where they disagree.
fn collect_figure(s: &Setup<'_>, fig: Figure, trios: &[Trio], fmu: &[Done], reference: &[Done], c: &mut Collected) {
    for t in trios {
        c.cost.fmu_calls += t.fmu.fmu_s;
        c.cost.fmu_wall += t.fmu.seconds;
        c.cost.ref_wall += t.reference.seconds + t.continuous.as_ref().map_or(0.0, |c| c.seconds);
        c.cost.steps += t.fmu.traj.stats.accepted;
    }
    let mut ef = eval::evaluate(fig, fmu, &s.gains, &s.law);
    let er = eval::evaluate(fig, reference, &s.gains, &s.law);
    annotate_dtheta(&mut ef.report, trios);
    let worst = trios.iter().map(|t| t.dtheta_deg).fold(0.0f64, f64::max);
    c.worst.insert(fig.name(), worst);
    // Agreement: same verdict and the same converged/not converged for every run.
    let agree = ef.ok == er.ok && trios.iter().all(|t| t.fmu.summary.converged == t.reference.summary.converged);
    c.rows.push(format!(
        "| Fig {} | {} | {} | {} | {:.2e} deg | paper's claim {} (FMU); {} | {} |",
        fig.number(),
        cell(ef.claim),
        cell(&er.measured),
        cell(&ef.measured),
        worst,
        verdict(ef.ok),
        if agree { "FMU = reference" } else { "**FMU ≠ reference**" },
        markdown::fig_link(fig)
    ));
    let mut why = disagreements(fig, trios, &ef, &er, agree, worst);
    if with_continuous(fig) {
        let cd: Vec<Done> = trios.iter().filter_map(|t| t.continuous.clone()).collect();
        let mut ec = eval::evaluate(fig, &cd, &s.gains, &s.law);
        why.push(format!(
            "continuous reference loop with the paper's κ (κ1 = {:.2e}, Radau IIA): {} — claim {}. The FMUs' sampled \
             gain set κ1 = {:.3} (designed for h ≤ {} s) gives: {} — claim {}. {}",
            s.gains.kappa.kappa[0],
            ec.measured,
            verdict(ec.ok),
            s.gains.sampled.kappa[0],
            SAMPLED_DESIGN_STEP,
            ef.measured,
            verdict(ef.ok),
            if ec.ok == ef.ok {
                "Same verdict; the deflection histories differ (a much softer inner loop)."
            } else {
                "**Different verdicts.**"
            }
        ));
        if let Some(me) = c.me.as_mut() {
            let runs: Vec<&MeRun> = trios.iter().filter_map(|t| t.me.as_ref()).collect();
            me.add(fig, &runs, &cd, &s.gains, &s.law);
        }
        ec.report.engine = Some("reference-continuous (paper κ)");
        c.continuous.insert(fig.name(), ec.report);
    }
    if !why.is_empty() {
        c.notes.push(format!("- **Fig {}**: {}", fig.number(), why.join(" ")));
    }
    c.figures.insert(fig.name(), ef.report);
    c.reference.insert(fig.name(), er.report);
}

/// Where the FMU and the reference disagree on a figure, why, and why a claim fails.
fn disagreements(fig: Figure, trios: &[Trio], ef: &FigEval, er: &FigEval, agree: bool, worst: f64) -> Vec<String> {
    let mut why = Vec::new();
    if !agree {
        why.push(format!(
            "FMU and reference sampled loop reach different verdicts or counts (reference: {}; FMU: {}). The two are \
             the same Gauss-Seidel loop; max |ΔΘ| = {worst:.2e} deg, so the difference is a run sitting on the edge of \
             the criterion.",
            er.measured, ef.measured
        ));
    }
    for t in trios {
        if let Some(e) = &t.fmu.error {
            let t_stop = t.fmu.traj.rows.last().map_or(0.0, |r| r[Column::Time]);
            why.push(format!(
                "`{}` diverges; the co-simulation stops at t = {t_stop:.2} s because an FMU refuses the diverged value \
                 ({}), while the reference integrates on to {} s (max |Θ − Θc| {:.3e} deg). Up to the stop, max |ΔΘ| = \
                 {:.2e} deg. Both: unstable.",
                t.fmu.run.id,
                e.chars().take(200).collect::<String>(),
                t.fmu.run.t_end,
                t.reference.summary.max_error.to_degrees(),
                t.dtheta_deg
            ));
        }
    }
    let diverged = trios
        .iter()
        .any(|t| !t.fmu.summary.completed || !t.reference.summary.completed || t.fmu.summary.max_error > 1.0);
    if worst > 1e-6 {
        if let Some(t) = trios.iter().max_by(|a, b| a.dtheta_deg.total_cmp(&b.dtheta_deg)) {
            why.push(format!(
                "max |ΔΘ| = {worst:.2e} deg (`{}`): |ΔΘ| stays below 1e-6 deg until t = {} and then grows: {}.",
                t.fmu.run.id,
                t.onset_s.map_or("the end".to_string(), |x| format!("{x:.1} s")),
                if diverged || !t.fmu.summary.converged {
                    "the loop is unstable there, and an unstable loop amplifies the integrators' round-off-level \
                     difference exponentially"
                } else {
                    "the run goes through a transient instability (the adaptive PD's burst, its gains adapting until \
                     the loop oscillates), which amplifies the integrators' round-off-level difference; the burst's \
                     details (overshoot, recovery time) differ, the verdict does not"
                }
            ));
        }
    }
    if !ef.ok {
        why.push(match fig {
            Figure::Fig6 | Figure::Fig7 => "the FMUs fly their default, the lag-aware braking set (gain_set 3), \
                 not the paper's κ: the paper's κ (up to 1e98) blow up under a sample-and-hold master; see the \
                 continuous reference below for the paper's κ."
                .to_string(),
            _ => format!(
                "the reference engine's continuous loop says: {}",
                if er.ok {
                    "the claim holds there"
                } else {
                    "the claim fails there too, so it is not the co-simulation"
                }
            ),
        });
    }
    why
}

/// The `meta` object of report.json.
fn meta(s: &Setup<'_>, c: &Collected, wall: f64) -> FmuMeta {
    let o = s.o;
    FmuMeta {
        engine: if o.model_exchange { "fmu-me" } else { "fmu" },
        coupling: "Gauss-Seidel: plant outputs at t_k -> autopilot inputs (+theta_c(t_k)) -> autopilot delta_c -> \
                   plant delta_c -> doStep(autopilot), doStep(plant)",
        step: o.step,
        output_step: o.output_step,
        gain_set: "braking (3)",
        fmu_dir: o.fmu_dir.display().to_string(),
        variant: o.variant.name(),
        samples: o.samples,
        seed: o.seed,
        runs: s.total,
        communication_steps: c.cost.steps,
        build_s: o.build_s,
        wall_s: wall + o.build_s,
        simulate_wall_s: wall,
        fmu_runs_s: c.cost.fmu_wall,
        fmu_calls_s: c.cost.fmu_calls,
        reference_runs_s: c.cost.ref_wall,
        max_abs_dtheta_deg: c.worst.clone(),
        kp: s.gains.pd.kp,
        kd: s.gains.pd.kd,
        kappa: s.gains.kappa.kappa,
        kappa_sampled: s.gains.braking.kappa,
    }
}

/// report.md of the FMU engine.
fn markdown_report(s: &Setup<'_>, fig2: &eval::Fig2, c: &Collected, wall: f64) -> anyhow::Result<String> {
    let o = s.o;
    let h = o.step;
    let mut md = String::new();
    writeln!(md, "# Case study (section 5) — FMU co-simulation\n")?;
    // The verdict table opens the report; the sections it links to follow.
    let design = markdown::design_section(&["—", "—"], s.o.samples, s.o.seed);
    md.push_str(&markdown::verdict_header(&[
        &format!("reference engine (sampled loop, h = {h} s)"),
        "FMU co-simulation",
        "max abs ΔΘ FMU − reference",
    ]));
    writeln!(md, "{}", design.row)?;
    writeln!(md, "{}", markdown::fig2_row(fig2, &["closed form of Eq 58: no engine", "—"]))?;
    for r in &c.rows {
        writeln!(md, "{r}")?;
    }
    writeln!(
        md,
        "Every closed-loop run is a co-simulation of the packaged FMUs (`lv_plant` + one autopilot, loaded with \
         fmi-rs from `{}`) by the Gauss-Seidel master of `lvfmu` (`tools/cosim/src/master/`): at each communication \
         point t_k the plant's outputs (theta, q, delta) and θc(t_k) are set on the autopilot, its `delta_c` is set \
         on the plant and held, then both do a step of h = {h} s. Backstepping flies the FMU's default law, the \
         lag-aware braking set (`gain_set` = 3, docs/sampled-design.md; the case study's kp = 0.43, kd = 0.99, \
         κ1 = {:.3}, braking deceleration A = {:.4} rad/s²). Beside each run, the reference engine runs the same \
         sampled loop (`EngineOptions {{ sampled: Some({h}), gain_set: Braking }}`), and for Figs 6, 7 and 10 also \
         the continuous loop with the paper's κ. Run lengths are the paper's (60 s constant command, 575 s pitch \
         program); nothing was lengthened.\n",
        o.fmu_dir.display(),
        s.gains.braking.kappa[0],
        s.gains.braking.brake.map_or(f64::NAN, |b| b.accel)
    )?;
    md.push_str(&markdown::intro(&s.gains, o.variant, o.samples, o.seed));
    md.push_str(&design.section);
    writeln!(md, "\n## Where they disagree, and why\n")?;
    writeln!(
        md,
        "FMU vs reference: the same sampled loop computed by the same code — the FMUs run lv-reference's model and \
         Dormand–Prince (rtol 1e-12), and the reference restarts its integrator at every communication step as each \
         doStep starts a fresh one — so max |ΔΘ| is the measure of any difference in coupling, timing or parameters \
         (0 means bit for bit). What differs below is the gain set or where a run was stopped.\n"
    )?;
    if c.notes.is_empty() {
        writeln!(md, "- No figure disagrees.")?;
    }
    for n in &c.notes {
        writeln!(md, "{n}")?;
    }
    let Cost { fmu_calls, fmu_wall, ref_wall, steps } = c.cost;
    let continuous_runs: usize =
        Figure::CLOSED_LOOP.into_iter().filter(|f| with_continuous(*f)).map(|f| f.runs(o.samples, o.seed).len()).sum();
    writeln!(
        md,
        "\n## Cost\n\n{total} co-simulations ({steps} communication steps) plus {} reference runs; wall time \
         {total_wall:.1} s (FMU build {:.1} s, simulation {wall:.1} s on up to 2 threads). Summed over runs: FMU \
         co-simulations {fmu_wall:.1} s, of which {fmu_calls:.1} s inside FMI calls (doStep, get, set, \
         initialization; {:.0} %), reference runs {ref_wall:.1} s.\n\n\
         CSVs: `csv/<run>.csv` (FMU), `csv/reference/<run>.csv` (reference sampled loop); figures in `figures/` \
         (FMU solid, reference dashed).",
        s.total + continuous_runs,
        o.build_s,
        if fmu_wall > 0.0 { 100.0 * fmu_calls / fmu_wall } else { 0.0 },
        total = s.total,
        total_wall = wall + o.build_s,
    )?;
    if let Some(me) = &c.me {
        md.push_str(&me.markdown()?);
    }
    markdown::figure_links(&mut md)?;
    Ok(md)
}
