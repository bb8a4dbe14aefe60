//! `lvfmu monte-carlo`: thousands of samples of a set I1-I4 on all cores, streamed to `runs.csv`
//! (one flushed row per sample, so a killed run keeps what it did), `summary.json` (counts,
//! worst values with their samples, the Wilson 95 % interval of the convergence probability)
//! and PNG histograms and a scatter of the worst samples over the box.
//!
//! Samples are those of the case study's sets (`Figure::runs(N, seed)`: sample i of I3 with
//! seed S is `fig6-s<i>` of `lvfmu case-study --seed S`), so the numbers depend on the seed
//! only, never on the thread count or the shard: `--shard k/K` runs the samples i with
//! i mod K = k, and the shards' rows together are the rows of the whole run.
//!
//! Engines (`--engine`): `reference` (lv-reference's integrators; the w form where it applies),
//! `fmu` (co-simulation of the packaged FMUs, [`lv_cosim::master`]) and `fmu-me` (the packaged FMUs
//! as Model Exchange FMUs under lv-reference's Radau IIA, [`lv_cosim::me_master`]: the continuous
//! loop, the paper's κ by default). On the FMU engines each worker thread keeps one loaded pair
//! ([`WorkerCache`]), reset between samples.

mod config;
mod csv;
mod metrics;
mod plots;
pub mod search;
mod setup;
mod space;
mod summary;

pub use config::{Config, GainChoice, Metric, SampleSet, Shard};

pub use csv::{read_rows, Row, RowSink, CSV_HEADER};
pub use metrics::{overshoot, settling_time};
pub use setup::{Setup, WorkerCache};
#[cfg(test)]
pub(crate) use space::eq56_rates;
pub use space::{program_plant, program_rate_max, Space, SPACE_PARAMS};
pub use summary::{wilson95, worst_rows, Summary, METRICS};

use anyhow::{ensure, Context, Result};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use lv_reference::case_study::{GainSet, Solver, SAMPLED_DESIGN_STEP};
use lv_reference::integrate::Tolerances;
use lv_reference::scenario::{AutopilotKind, Run};

use crate::Engine;
use lv_cosim::master::{self};

/// `lvfmu monte-carlo`.
pub fn command(a: Config) -> Result<()> {
    let setup = Setup::from_config(&a)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("cannot create {}", a.out.display()))?;
    let csv_path = a.out.join("runs.csv");
    let names = setup.param_names();
    if let Some(m) = a.worst_search {
        let rows = read_rows(&csv_path, names.len())?;
        return worst_search(&a, &setup, &rows, m as usize);
    }
    if a.summarize_only {
        let rows = read_rows(&csv_path, names.len())?;
        return finish(&a, &setup, &rows, None);
    }
    ensure!(a.samples > 0, "--samples 0: expected at least one sample");
    let threads = a.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()));
    ensure!(threads >= 1, "--threads 0: expected at least one thread");
    let runs = setup.runs(a.samples, a.seed);
    let mine: Vec<(usize, &Run)> =
        runs.iter().enumerate().filter(|(i, _)| a.shard.is_none_or(|s| i % s.of == s.k)).collect();
    let sink = RowSink::create(&csv_path, &names)?;
    let bar = progress_bar(mine.len() as u64);
    let t0 = Instant::now();
    let rows = run_streamed(&setup, &mine, threads, &sink, &bar);
    bar.finish_and_clear();
    let rows = rows?;
    let wall = t0.elapsed().as_secs_f64();
    finish(&a, &setup, &rows, Some((wall, threads)))
}

/// [`run_parallel`] with each finished row appended to `sink` (flushed) and ticked on `bar`.
pub fn run_streamed(
    setup: &Setup,
    samples: &[(usize, &Run)],
    threads: usize,
    sink: &RowSink,
    bar: &indicatif::ProgressBar,
) -> Result<Vec<Row>> {
    run_parallel(setup, samples, threads, |row| {
        sink.push(row)?;
        bar.inc(1);
        Ok(())
    })
}

/// Runs `samples` (index, run) on `threads` worker threads, each with its own [`WorkerCache`]
/// (engines fmu, fmu-me: FMU instances stay on their thread and are reused from sample to
/// sample), taking the
/// next sample from a shared counter; `on_row` gets each finished row (the CSV writer, the
/// progress bar). The rows are returned sorted by index. The first failing sample stops the
/// others at their next sample and is the error.
pub fn run_parallel(
    setup: &Setup,
    samples: &[(usize, &Run)],
    threads: usize,
    on_row: impl Fn(&Row) -> Result<()> + Sync,
) -> Result<Vec<Row>> {
    let next = AtomicUsize::new(0);
    let work = |cache: &mut WorkerCache| -> Result<Vec<Row>> {
        let mut done = Vec::new();
        while let Some(&(i, run)) = samples.get(next.fetch_add(1, Ordering::Relaxed)) {
            let row = setup.sample_with(i, run, cache).with_context(|| format!("sample {i} ({})", run.id))?;
            on_row(&row)?;
            done.push(row);
        }
        Ok(done)
    };
    let mut rows = std::thread::scope(|s| -> Result<Vec<Row>> {
        let handles: Vec<_> = (0..threads.max(1))
            .map(|_| {
                s.spawn(|| {
                    let r = work(&mut WorkerCache::new());
                    if r.is_err() {
                        next.store(usize::MAX / 2, Ordering::Relaxed);
                    }
                    r
                })
            })
            .collect();
        let mut all = Vec::new();
        for h in handles {
            all.extend(h.join().map_err(|_| anyhow::anyhow!("a worker thread panicked"))??);
        }
        Ok(all)
    })?;
    rows.sort_by_key(|r| r.index);
    Ok(rows)
}

/// summary.json and the figures from the rows.
fn finish(a: &Config, setup: &Setup, rows: &[Row], timing: Option<(f64, usize)>) -> Result<()> {
    let names = setup.param_names();
    let s = Summary::new(a, setup, rows, &names, timing);
    let path = a.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&s)? + "\n")
        .with_context(|| format!("cannot write {}", path.display()))?;
    if !a.no_plots {
        plots::draw(&a.out.join("figures"), setup, rows, &names, &s)?;
    }
    eprintln!("{}", s.one_line());
    Ok(())
}

/// An indicatif bar with rate and ETA on a terminal; hidden otherwise.
pub(crate) fn progress_bar(n: u64) -> indicatif::ProgressBar {
    use std::io::IsTerminal as _;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(n);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40}] {pos}/{len} samples, {per_sec}, ETA {eta_precise}",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

/// The rows of a runs.csv, sorted by sample index (for the tests and the worst-case search).
pub fn rows_sorted(path: &Path, n_params: usize) -> Result<Vec<Row>> {
    let mut r = read_rows(path, n_params)?;
    r.sort_by_key(|r| r.index);
    Ok(r)
}

/// The same point with the other engines: FMU co-simulation ↔ the reference's sampled loop at
/// the same step and gains (the same loop: expected bit for bit); fmu-me ↔ the reference's
/// continuous loop on the same gains, Δ form with the same Radau IIA and tolerances (and the w
/// form, the reference engine's default, where it applies); for the continuous reference loop,
/// Radau IIA at rtol 1e-10 instead of 1e-9, the Model Exchange FMUs on the same gains (where the
/// ME master applies: not backstepping on I1, I2), and the co-simulated FMUs with their own
/// (sampled) gain set at 10 ms. The FMUs: from `fmu_dir` (`--fmu-dir`) or the default directory.
fn other_engines(setup: &Setup, fmu_dir: Option<&Path>) -> Result<Vec<(String, Setup)>> {
    let need_dir = || {
        fmu_dir
            .map(Path::to_path_buf)
            .context("the worst-case search's FMU cross-check needs the FMUs' directory (--fmu-dir)")
    };
    let mut v = Vec::new();
    match (setup.engine, setup.step) {
        (Engine::FmuMe, _) => {
            let reference = Setup { engine: Engine::Reference, fmu_dir: None, step: None, ..setup.clone() };
            v.push((
                "reference continuous loop, Δ form, Radau IIA at the same tolerances, same gains".to_string(),
                Setup { w_form: false, solver: Solver::Radau5, ..reference.clone() },
            ));
            if setup.autopilot == AutopilotKind::Backstepping && setup.set == SampleSet::I3 {
                v.push((
                    "reference continuous loop, w form (the reference engine's default on I3), same gains".to_string(),
                    Setup { w_form: true, ..reference },
                ));
            }
        }
        (Engine::Fmu, Some(h)) => v.push((
            format!("reference sampled loop, h = {h} s, same gains"),
            Setup { engine: Engine::Reference, fmu_dir: None, ..setup.clone() },
        )),
        (Engine::Reference, Some(h)) => {
            let d = need_dir()?;
            v.push((
                format!("FMU co-simulation, h = {h} s, same gains"),
                Setup { engine: Engine::Fmu, fmu_dir: Some(d), ..setup.clone() },
            ))
        }
        _ => {
            v.push((
                "reference continuous loop, Δ form, Radau IIA at rtol 1e-10 (the run: rtol 1e-9, Radau IIA for backstepping, Dormand-Prince otherwise; the w form where it applies)".to_string(),
                Setup {
                    w_form: false,
                    solver: Solver::Radau5,
                    tol: Tolerances { rtol: 1e-10, atol: 1e-13, ..Tolerances::default() },
                    ..setup.clone()
                },
            ));
            let d = need_dir()?;
            let have_fmus = master::fmu_paths(&d, setup.autopilot).is_ok();
            let me_applies =
                setup.autopilot != AutopilotKind::Backstepping || matches!(setup.set, SampleSet::I3 | SampleSet::I4);
            if have_fmus && me_applies {
                v.push((
                    "FMU Model Exchange (fmu-me), Radau IIA at the run's tolerances, same gains".to_string(),
                    Setup { engine: Engine::FmuMe, fmu_dir: Some(d.clone()), w_form: false, ..setup.clone() },
                ));
            }
            if setup.autopilot != AutopilotKind::AdaptivePd && have_fmus {
                v.push((
                    format!("FMU co-simulation, h = {SAMPLED_DESIGN_STEP} s, the FMUs' sampled gain set (not the same gains)"),
                    Setup { engine: Engine::Fmu, fmu_dir: Some(d), step: Some(SAMPLED_DESIGN_STEP), gain_set: GainSet::Sampled, ..setup.clone() },
                ));
            }
        }
    }
    Ok(v)
}

/// `--worst-search METRIC`.
fn worst_search(a: &Config, setup: &Setup, rows: &[Row], metric: usize) -> Result<()> {
    ensure!(!rows.is_empty(), "{}: no rows to start the search from", a.out.join("runs.csv").display());
    let t0 = Instant::now();
    let template = setup.runs(1, a.seed).remove(0);
    let threads = a.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |p| p.get()));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let found = pool.install(|| search::search(setup, &template, rows, metric, a.search_starts, a.search_evals))?;
    let best =
        found.iter().max_by(|x, y| x.value.total_cmp(&y.value)).ok_or_else(|| anyhow::anyhow!("no search started"))?;
    let run = setup.run_at(&template, &best.params);
    let mut checks = Vec::new();
    for (label, other) in other_engines(setup, a.fmu_dir.as_deref())? {
        let r = other.sample(best.start_index, &run)?;
        checks.push(serde_json::json!({ "engine": label, "value": r.metric(metric), "row": r }));
    }
    let names = setup.param_names();
    let doc = serde_json::json!({
        "set": setup.set.name(),
        "engine": setup.engine.name(),
        "gains": setup.gains_name,
        "step": setup.step,
        "metric": summary::METRICS[metric],
        "method": "the 2^d corners of the box, then Nelder-Mead on the box scaled to [0,1]^d, trial points clamped to the box, from the worst Monte Carlo samples and the worst corner; the worst of everything evaluated",
        "parameters": names,
        "monte_carlo_worst": rows.iter().map(|r| r.metric(metric)).fold(f64::NEG_INFINITY, f64::max),
        "corners_worst": found.iter().filter(|f| f.corner).map(|f| f.value).fold(f64::NEG_INFINITY, f64::max),
        "worst_found": { "value": best.value, "corner": best.corner, "params": names.iter().zip(&best.params).map(|(n, x)| (n.to_string(), serde_json::json!(x))).collect::<serde_json::Map<_, _>>(), "row": best.row },
        "cross_check": checks,
        "searches": found,
        "wall_s": t0.elapsed().as_secs_f64(),
    });
    search::write(&a.out, &doc)?;
    eprintln!(
        "worst-case search ({}): Monte Carlo worst {:.6e}, corners worst {:.6e}, found {:.6e} at {:?}{} ({} corners, {} searches, {:.1} s); cross-check: {}",
        summary::METRICS[metric],
        doc["monte_carlo_worst"].as_f64().unwrap_or(f64::NAN),
        doc["corners_worst"].as_f64().unwrap_or(f64::NAN),
        best.value,
        best.params,
        if best.corner { " (a corner)" } else { "" },
        found.iter().filter(|f| f.corner).count(),
        found.iter().filter(|f| !f.corner).count(),
        t0.elapsed().as_secs_f64(),
        doc["cross_check"].as_array().map_or(String::new(), |c| c.iter().map(|x| format!("{} -> {}", x["engine"], x["value"])).collect::<Vec<_>>().join("; "))
    );
    Ok(())
}
