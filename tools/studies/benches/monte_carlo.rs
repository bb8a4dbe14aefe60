//! The Monte Carlo targets of issue 12, item 4, measured (never asserted): 10⁴ paper-gain
//! samples of I3 (60 s, reference engine) ≤ 60 s on 2 cores, and 10⁴ FMU co-simulations of I4
//! (575 s, h = 10 ms) ≤ 5 min on 2 cores; and, with no target, the paper-gain I3 samples through
//! the Model Exchange FMUs (`--engine fmu-me`). Runs a few hundred samples of each on 2 threads
//! through `lv_studies::monte_carlo::run_parallel` (what `lvfmu monte-carlo` runs) and prints the
//! rate, the CPU time per sample, the projected time of 10⁴ samples (at the measured wall rate,
//! and on 2 otherwise idle cores from the CPU time) and the ratio to the target. The machine may
//! be shared: the load average is printed beside each figure.
//!
//! `cargo bench -p lvfmu --bench monte_carlo` (the I4 part needs the packaged FMUs in
//! `target/fmu`: `./target/release/lvfmu build --out target/fmu`; skipped with a message
//! otherwise). `LVFMU_BENCH_SCALE=0.2` runs a fifth of the samples. The third target (the stiff
//! corner ≤ 2 ms, with the ratio to scipy) is `cargo bench -p lv-reference --bench stiff`.
//!
//! And `lvfmu certify` (issue 18): 10⁴ samples per command on the paper's box at 10 ms ≤ 10 min on
//! 2 cores — the CPU time per sample of each command (constant command 60 s, pitch program 575 s,
//! through the FMUs), the fixed part (corners, worst-case search, reference re-runs) from one
//! whole small certify run, the projected wall time and its ratio to the target.
//! `LVFMU_BENCH_ONLY=certify` runs only that part.
//!
//! And `lvfmu certify --prove` (issue 27): the proof section's wall time on the paper's box and on
//! a second vehicle's box (G 0.5-0.7 s⁻², τa 0.5-0.7 s) at 10 ms, per property and in all, and the
//! ratio to the 60 s target on 2 cores (the proof is single-threaded). `LVFMU_BENCH_ONLY=prove`
//! runs only that part.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_studies::monte_carlo::{run_parallel, Config, SampleSet, Setup, WorkerCache};
use lv_studies::Engine;
use std::path::{Path, PathBuf};
use std::time::Instant;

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

/// The Setup of `lvfmu monte-carlo --set SET` with the FMUs of `fmu_dir`, changed by `edit`.
fn setup(set: SampleSet, fmu_dir: &str, edit: impl FnOnce(&mut Config)) -> Setup {
    let mut c = Config::new(set, fmu_dir.into(), std::env::temp_dir().join("lvfmu-bench-mc"));
    edit(&mut c);
    Setup::from_config(&c).unwrap_or_else(|e| panic!("{e:#}"))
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
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu");
    ["lv_plant.fmu", "lv_backstepping.fmu"].iter().all(|f| d.join(f).is_file()).then_some(d)
}

fn main() {
    let scale: f64 = std::env::var("LVFMU_BENCH_SCALE").ok().and_then(|s| s.parse().ok()).unwrap_or(1.0);
    let n = |k: usize| ((k as f64 * scale).round() as usize).max(4);
    let threads = 2;
    let only = std::env::var("LVFMU_BENCH_ONLY").unwrap_or_default();
    if only == "prove" {
        match fmu_dir() {
            Some(dir) => prove(&dir),
            None => println!("prove: skipped, target/fmu has no lv_plant.fmu / lv_backstepping.fmu"),
        }
        return;
    }
    let only_certify = only == "certify";
    if only_certify {
        match fmu_dir() {
            Some(dir) => certify(&dir, n(100), threads),
            None => println!("certify: skipped, target/fmu has no lv_plant.fmu / lv_backstepping.fmu"),
        }
        return;
    }
    // Target 2: I3, backstepping with the paper's κ, reference engine (continuous loop).
    let w = setup(SampleSet::I3, "", |_| {});
    assert!(w.w_form, "the w form is the default on I3 with the paper's κ");
    measure("I3 paper κ, reference engine, w form (default)", &w, n(1000), threads, Some(60.0));
    let d = setup(SampleSet::I3, "", |c| c.delta_form = true);
    measure("I3 paper κ, reference engine, Δ form (--delta-form, the check)", &d, n(100), threads, Some(60.0));
    // Target 3: I4, backstepping with the FMUs' sampled set, FMU co-simulation at h = 10 ms.
    let Some(dir) = fmu_dir() else {
        println!(
            "I4 FMU co-simulations: skipped, target/fmu has no lv_plant.fmu / lv_backstepping.fmu \
             (run `./target/release/lvfmu build --out target/fmu`)"
        );
        return;
    };
    certify(&dir, n(100), threads);
    prove(&dir);
    let dir = dir.to_string_lossy().to_string();
    // No target: I3, the paper's κ through the Model Exchange FMUs (fmu-me), against the
    // reference engine's w form (its default) and Δ form above.
    let me = setup(SampleSet::I3, &dir, |c| c.engine = Engine::FmuMe);
    measure("I3 paper κ, fmu-me (ME FMUs, Radau IIA; pair reused per thread)", &me, n(100), threads, None);
    let f = setup(SampleSet::I4, &dir, |c| c.engine = Engine::Fmu);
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

/// `lvfmu certify` on the paper's box at 10 ms: per-sample CPU of each command on `n` samples,
/// the fixed part from a whole certify run with 4 samples, the projected 10⁴-sample wall time.
fn certify(dir: &Path, n: usize, threads: usize) {
    use lv_reference::params::Interval;
    use lv_studies::certify::{self, run::Plan, CertifyConfig};
    let mut cfg = CertifyConfig {
        g: Interval::new(1.13, 4.05),
        tau_a: Interval::new(2.25, 2.75),
        step: 0.01,
        delta_max: lv_reference::params::VehicleData::case_study().delta_max,
        theta_err_max: certify::THETA_ERR_MAX_DEFAULT,
        autopilot: lv_reference::scenario::AutopilotKind::Backstepping,
        gain_set: None,
        kappa_1: None,
        samples: 4,
        seed: 1,
        search_starts: certify::SEARCH_STARTS_DEFAULT,
        search_evals: certify::SEARCH_EVALS_DEFAULT,
        threads: Some(threads),
        fmu_dir: dir.to_path_buf(),
        out: std::env::temp_dir().join("lvfmu-bench-certify"),
    };
    let plan = Plan::new(&cfg).unwrap_or_else(|e| {
        println!("certify: {e:#}\n  -> measured with theta_err_max = pi instead");
        cfg.theta_err_max = std::f64::consts::PI;
        Plan::new(&cfg).unwrap_or_else(|e| panic!("{e:#}"))
    });
    let mut per_sample = 0.0;
    for cs in &plan.commands {
        let runs = cs.fmu.runs(n, 1);
        let mine: Vec<(usize, &lv_reference::scenario::Run)> = runs.iter().enumerate().collect();
        let (c0, t0) = (cpu_s(), Instant::now());
        run_parallel(&cs.fmu, &mine, threads, |_| Ok(())).unwrap_or_else(|e| panic!("{e:#}"));
        let (cpu, wall) = (cpu_s() - c0, t0.elapsed().as_secs_f64());
        per_sample += cpu / n as f64;
        println!(
            "certify, {} command: {n} samples on {threads} threads in {wall:.2} s, {:.1} ms CPU per sample",
            cs.name,
            1e3 * cpu / n as f64
        );
    }
    let (c0, t0) = (cpu_s(), Instant::now());
    let cert = certify::command(&cfg).unwrap_or_else(|e| panic!("{e:#}"));
    let (cpu, wall) = (cpu_s() - c0, t0.elapsed().as_secs_f64());
    let fixed = (cpu - cfg.samples as f64 * per_sample).max(0.0);
    let proj = (1e4 * per_sample + fixed) / threads as f64;
    println!(
        "certify, whole run with {} samples per command ({} runs + searches + reference re-runs): {wall:.1} s wall, \
         {cpu:.1} s CPU, of which {fixed:.1} s fixed (corners, search, re-runs); per sample (both commands) \
         {:.1} ms CPU; 10^4 samples per command on {threads} idle cores: {proj:.0} s (ratio to the 600 s target \
         {:.2}); load average {}",
        cfg.samples,
        cert.runs,
        1e3 * per_sample,
        proj / 600.0,
        load()
    );
}

/// `lvfmu certify --prove` on two boxes at 10 ms: the proof section's wall time per property and
/// in all (2 samples and a minimal search: the runs are not what is timed).
fn prove(dir: &Path) {
    use lv_reference::params::Interval;
    use lv_studies::certify::{self, CertifyConfig, Limits};
    for (name, g, tau) in [("paper's box", (1.13, 4.05), (2.25, 2.75)), ("second box", (0.5, 0.7), (0.5, 0.7))] {
        let cfg = CertifyConfig {
            g: Interval::new(g.0, g.1),
            tau_a: Interval::new(tau.0, tau.1),
            step: 0.01,
            delta_max: lv_reference::params::VehicleData::case_study().delta_max,
            theta_err_max: certify::THETA_ERR_MAX_DEFAULT,
            autopilot: lv_reference::scenario::AutopilotKind::Backstepping,
            gain_set: None,
            kappa_1: None,
            samples: 2,
            seed: 1,
            search_starts: 1,
            search_evals: 5,
            threads: Some(2),
            fmu_dir: dir.to_path_buf(),
            out: std::env::temp_dir().join("lvfmu-bench-prove"),
        };
        let cert = certify::command_proving(&cfg, &Limits::default(), true).unwrap_or_else(|e| panic!("{e:#}"));
        let Some(p) = cert.proof else {
            println!("prove, {name}: no proof section");
            continue;
        };
        let parts: Vec<String> = p.properties.iter().map(|q| format!("{} {:.2} s", q.id, q.wall_s)).collect();
        println!(
            "prove, {name}, 10 ms: {} in {:.2} s (ratio to the 60 s target {:.3}); {}; load average {}",
            if p.proved { "PROVED" } else { "NOT PROVED" },
            p.wall_s,
            p.wall_s / 60.0,
            parts.join(", "),
            load()
        );
    }
}
