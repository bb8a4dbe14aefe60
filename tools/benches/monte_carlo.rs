//! The Monte Carlo targets of issue 12, item 4, measured (never asserted): 10⁴ paper-gain
//! samples of I3 (60 s, reference engine) ≤ 60 s on 2 cores, and 10⁴ FMU co-simulations of I4
//! (575 s, h = 10 ms) ≤ 5 min on 2 cores; and, with no target, the paper-gain I3 samples through
//! the Model Exchange FMUs (`--engine fmu-me`). Runs a few hundred samples of each on 2 threads
//! through `lvfmu::monte_carlo::run_parallel` (what `lvfmu monte-carlo` runs) and prints the
//! rate, the CPU time per sample, the projected time of 10⁴ samples (at the measured wall rate,
//! and on 2 otherwise idle cores from the CPU time) and the ratio to the target. The machine may
//! be shared: the load average is printed beside each figure.
//!
//! `cargo bench -p lvfmu --bench monte_carlo` (the I4 part needs the packaged FMUs in
//! `target/fmu`: `./target/release/lvfmu build --out target/fmu`; skipped with a message
//! otherwise). `LVFMU_BENCH_SCALE=0.2` runs a fifth of the samples. The third target (the stiff
//! corner ≤ 2 ms, with the ratio to scipy) is `cargo bench -p lv-reference --bench stiff`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use clap::Parser;
use lvfmu::monte_carlo::{run_parallel, MonteCarloArgs, Setup, WorkerCache};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    mc: MonteCarloArgs,
}

/// User + system CPU time of this process (every thread), s (/proc/self/stat, USER_HZ = 100).
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit_once(')').map_or("", |x| x.1);
    let f: Vec<f64> = after.split_whitespace().filter_map(|x| x.parse().ok()).collect();
    // After the command name: state (not a number, dropped), then fields 4.. ; utime, stime are 14, 15.
    f.get(10).copied().unwrap_or(f64::NAN) / 100.0 + f.get(11).copied().unwrap_or(f64::NAN) / 100.0
}

fn load() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map_or("?".into(), |s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
}

fn setup(args: &[&str]) -> Setup {
    let out = std::env::temp_dir().join("lvfmu-bench-mc");
    let o = out.to_string_lossy().to_string();
    let mut v = vec!["bench"];
    v.extend_from_slice(args);
    v.extend_from_slice(&["--out", &o]);
    let cli = Cli::try_parse_from(&v).unwrap_or_else(|e| panic!("{e}"));
    Setup::from_args(&cli.mc).unwrap_or_else(|e| panic!("{e:#}"))
}

/// Runs `n` samples on `threads` threads; prints the rate, the CPU time per sample, the
/// projected time of 10⁴ samples and (with a target) their ratio to it.
fn measure(label: &str, s: &Setup, n: usize, threads: usize, target_s: Option<f64>) {
    let runs = s.runs(n, 1);
    let mine: Vec<(usize, &lv_reference::scenario::Run)> = runs.iter().enumerate().collect();
    let (c0, t0, l0) = (cpu_s(), Instant::now(), load());
    let rows = run_parallel(s, &mine, threads, |_| Ok(())).unwrap_or_else(|e| panic!("{e:#}"));
    let wall = t0.elapsed().as_secs_f64();
    let cpu = cpu_s() - c0;
    let conv = rows.iter().filter(|r| r.converged).count();
    let rate = n as f64 / wall;
    let proj = 1e4 / rate;
    let proj_idle = 1e4 * cpu / n as f64 / threads as f64;
    let ratio = |x: f64| target_s.map_or(String::new(), |t| format!(" (ratio to the {t:.0} s target {:.2})", x / t));
    println!(
        "{label}: {n} samples ({conv} converged) on {threads} threads in {wall:.2} s: {rate:.1} samples/s, \
         {:.2} ms CPU per sample; 10^4 samples: {proj:.0} s at this rate{}, {proj_idle:.0} s on {threads} idle \
         cores from the CPU time{}; load average {l0} -> {}",
        1e3 * cpu / n as f64,
        ratio(proj),
        ratio(proj_idle),
        load()
    );
}

fn fmu_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    ["lv_plant.fmu", "lv_backstepping.fmu"].iter().all(|f| d.join(f).is_file()).then_some(d)
}

fn main() {
    let scale: f64 = std::env::var("LVFMU_BENCH_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let n = |k: usize| ((k as f64 * scale).round() as usize).max(4);
    let threads = 2;
    // Target 2: I3, backstepping with the paper's κ, reference engine (continuous loop).
    let w = setup(&["--set", "I3"]);
    assert!(w.w_form, "the w form is the default on I3 with the paper's κ");
    measure("I3 paper κ, reference engine, w form (default)", &w, n(1000), threads, Some(60.0));
    let d = setup(&["--set", "I3", "--delta-form"]);
    measure("I3 paper κ, reference engine, Δ form (--delta-form, the check)", &d, n(100), threads, Some(60.0));
    // Target 3: I4, backstepping with the FMUs' sampled set, FMU co-simulation at h = 10 ms.
    let Some(dir) = fmu_dir() else {
        println!(
            "I4 FMU co-simulations: skipped, target/fmu has no lv_plant.fmu / lv_backstepping.fmu \
             (run `./target/release/lvfmu build --out target/fmu`)"
        );
        return;
    };
    let dir = dir.to_string_lossy().to_string();
    // No target: I3, the paper's κ through the Model Exchange FMUs (fmu-me), against the
    // reference engine's w form (its default) and Δ form above.
    let me = setup(&["--set", "I3", "--engine", "fmu-me", "--fmu-dir", &dir]);
    measure("I3 paper κ, fmu-me (ME FMUs, Radau IIA; pair reused per thread)", &me, n(100), threads, None);
    let f = setup(&["--set", "I4", "--engine", "fmu", "--fmu-dir", &dir]);
    measure("I4 sampled set, FMU co-simulation (instances reused per thread)", &f, n(200), threads, Some(300.0));
    // The same samples with fresh FMU instances each (unpacked, loaded and instantiated per
    // sample: the master before the reuse), one thread.
    let runs = f.runs(n(12), 1);
    let t0 = Instant::now();
    for (i, r) in runs.iter().enumerate() {
        f.sample_with(i, r, &mut WorkerCache::new()).unwrap_or_else(|e| panic!("{e:#}"));
    }
    let fresh = t0.elapsed().as_secs_f64() / runs.len() as f64;
    let mut cache = WorkerCache::new();
    let t0 = Instant::now();
    for (i, r) in runs.iter().enumerate() {
        f.sample_with(i, r, &mut cache).unwrap_or_else(|e| panic!("{e:#}"));
    }
    let reused = t0.elapsed().as_secs_f64() / runs.len() as f64;
    println!(
        "I4 FMU co-simulation, 1 thread, {} samples: {:.3} s per sample with fresh instances, {:.3} s reused \
         ({} load); load average {}",
        runs.len(),
        fresh,
        reused,
        cache.loads(),
        load()
    );
}
