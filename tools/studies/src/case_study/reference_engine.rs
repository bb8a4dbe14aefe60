//! `lvfmu case-study --engine reference`: the reference engine alone (continuous loop, paper's κ).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use lv_reference::case_study::{EngineOptions, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::scenario::Figure;

use super::report::{ReferenceMeta, ReferenceReport};
use super::{create_dirs, eval, figures, markdown, report, runner, write_csvs};

/// The case study with the reference engine alone, written to `out`.
pub fn run(out: &Path, samples: usize, seed: u64, variant: Variant, step: f64) -> anyhow::Result<()> {
    let t_all = Instant::now();
    let (csv_dir, fig_dir) = create_dirs(out)?;
    let gains = Gains::case_study(variant);
    let law = gains.backstepping_law();
    let opts = EngineOptions { dt_out: step, ..EngineOptions::default() };
    // The verdict table opens the report; the sections it links to follow.
    let mut table = markdown::verdict_header(&["measured"]);
    let design = markdown::design_section(&[], samples, seed);
    writeln!(table, "{}", design.row)?;
    let fig2 = eval::fig2(&gains, samples, seed);
    figures::draw_fig2(&fig_dir, &gains, &fig2.g)?;
    writeln!(table, "{}", markdown::fig2_row(&fig2, &[]))?;
    let mut figs = BTreeMap::new();
    let mut total_runs = 0usize;
    for fig in Figure::CLOSED_LOOP {
        let runs = fig.runs(samples, seed);
        total_runs += runs.len();
        let (n, finished) = (runs.len(), AtomicUsize::new(0));
        let done = runner::par_map(&runs, |run| {
            let d = runner::reference_done(run, &gains, &opts);
            let k = finished.fetch_add(1, Ordering::SeqCst) + 1;
            eprintln!(
                "[{fig} {k}/{n}] {} {}: {} (tracking error {:.2e} deg, {:.2} s)",
                run.id,
                run.autopilot.name(),
                markdown::converged(&d),
                d.summary.tracking_error.to_degrees(),
                d.seconds
            );
            d
        })?;
        write_csvs(&csv_dir, &done)?;
        figures::draw(&fig_dir, fig, &done, &[], "")?;
        let e = eval::evaluate(fig, &done, &gains, &law);
        writeln!(
            table,
            "| Fig {} | {} | {} | {} | {} |",
            fig.number(),
            markdown::cell(e.claim),
            markdown::cell(&e.measured),
            markdown::holds(e.ok),
            markdown::fig_link(fig)
        )?;
        figs.insert(fig.name(), e.report);
    }
    let wall = t_all.elapsed().as_secs_f64();
    let meta = ReferenceMeta {
        engine: "reference",
        variant: variant.name(),
        samples,
        seed,
        runs: total_runs,
        wall_s: wall,
        kp: gains.pd.kp,
        kd: gains.pd.kd,
        kappa: gains.kappa.kappa,
    };
    let mut md = String::new();
    writeln!(md, "# Case study (section 5) — reference engine\n")?;
    md.push_str(&table);
    writeln!(md, "\n{total_runs} closed-loop runs in {wall:.1} s. CSVs in `csv/`, figures in `figures/`.\n")?;
    md.push_str(&markdown::intro(&gains, variant, samples, seed));
    md.push_str(&design.section);
    markdown::figure_links(&mut md)?;
    report::write(out, &ReferenceReport { fig2: fig2.report, figures: figs, meta }, &md)?;
    eprintln!("case study: {total_runs} runs in {wall:.1} s; report in {}", out.display());
    Ok(())
}
