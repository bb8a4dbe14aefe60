//! The targets of issue 26 for lv_backstepping's default (the lag-aware braking set, gain_set 3),
//! measured through the FMUs (never asserted): I3 and I4 at h = 10 ms, the 16 corners and
//! `LVFMU_BENCH_SAMPLES` (default 10⁴) seeded samples each, the FMU as dropped in (`--gains
//! default`: the FMU designs its gains on its default box) beside the former default (the
//! scheduled set, `--gains scheduled`). Every metric is the true extreme over every
//! communication step (output step = h, so every step is a row):
//! - converged (the run's own criterion), max |Δ| against Δ̄;
//! - overshoot past Θc beyond s0 (lv-reference `design::braking::unavoidable_excursion` at G̲,
//!   τ̄a of the paper's box from the sample's initial state) — target ≤ 5 deg;
//! - settling: the last exit from the 0.5 deg band — target ≤ 20 s;
//! - total variation of the command the actuator receives (clip(Δc) to ±Δ̄) over the run.
//!
//! Prints the worst of each, where, and the ratio default / former default.
//! `cargo bench -p lv-studies --bench braking_targets` with the packaged FMUs in `target/fmu`
//! (`lvfmu build`). `LVFMU_BENCH_SAMPLES=1000` for a shorter run; `LVFMU_BENCH_SETS=I4`;
//! `LVFMU_BENCH_GAINS=default` runs the default only (no ratios).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_reference::design::braking::unavoidable_excursion;
use lv_reference::params::{UncertaintyBox, VehicleData};
use lv_reference::scenario::Run;
use lv_reference::sim::Column;
use lv_studies::monte_carlo::{Config, GainChoice, SampleSet, Setup, WorkerCache};
use lv_studies::Engine;
use rayon::prelude::*;
use std::time::Instant;

#[derive(Debug, Clone, Copy, Default)]
struct Worst {
    value: f64,
    at: [f64; 4],
}

impl Worst {
    fn take(&mut self, v: f64, at: &[f64]) {
        if v > self.value || v.is_nan() {
            self.value = v;
            self.at.copy_from_slice(&at[..4]);
        }
    }
}

#[derive(Debug, Clone, Copy, Default)]
struct Figures {
    n: usize,
    not_converged: usize,
    above_limit: usize,
    over_s0: Worst,
    settling: Worst,
    tv: Worst,
    max_delta: Worst,
}

fn measure(setup: &Setup, runs: &[Run], delta_max: f64) -> Figures {
    let b = UncertaintyBox::case_study();
    let (g_lo, tau_hi) = (b.g_exact().lo, b.tau_a.hi);
    let per: Vec<Figures> = runs
        .par_chunks(runs.len().div_ceil(2).max(1))
        .map(|chunk| {
            let mut cache = WorkerCache::new();
            let mut f = Figures::default();
            for run in chunk {
                let (traj, s) = setup.simulate_with(run, &mut cache).unwrap_or_else(|e| panic!("{e:#}"));
                let at: Vec<f64> = run.sample.iter().map(|p| p.1).collect();
                let x = &traj.extremes;
                let theta_err0 = run.x0.theta - run.command.theta_c(0.0);
                let s0 = unavoidable_excursion(g_lo, tau_hi, delta_max, theta_err0, run.x0.q, run.x0.delta);
                let dc = traj.column(Column::DeltaC);
                let tv: f64 = dc
                    .windows(2)
                    .map(|w| (w[1].clamp(-delta_max, delta_max) - w[0].clamp(-delta_max, delta_max)).abs())
                    .sum();
                f.n += 1;
                f.not_converged += usize::from(!s.converged);
                f.above_limit += usize::from(s.max_abs_delta > delta_max);
                f.over_s0.take((x.overshoot() - s0).to_degrees(), &at);
                f.settling.take(x.last_above_band, &at);
                f.tv.take(tv.to_degrees(), &at);
                f.max_delta.take(s.max_abs_delta.to_degrees(), &at);
            }
            f
        })
        .collect();
    let mut all = Figures::default();
    for f in per {
        all.n += f.n;
        all.not_converged += f.not_converged;
        all.above_limit += f.above_limit;
        for (a, b) in [
            (&mut all.over_s0, f.over_s0),
            (&mut all.settling, f.settling),
            (&mut all.tv, f.tv),
            (&mut all.max_delta, f.max_delta),
        ] {
            a.take(b.value, &b.at);
        }
    }
    all
}

/// The packaged FMUs: `LVFMU_TEST_FMU_DIR`, or the workspace's target/fmu.
fn fmu_dir() -> std::path::PathBuf {
    std::env::var_os("LVFMU_TEST_FMU_DIR")
        .map(Into::into)
        .unwrap_or_else(|| std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"))
}

fn setup(set: SampleSet, gains: GainChoice) -> Setup {
    let mut c = Config::new(set, fmu_dir(), std::env::temp_dir().join("lvfmu-bench-braking"));
    c.engine = Engine::Fmu;
    c.gains = Some(gains);
    c.step = Some(0.01);
    c.output_step = 0.01;
    Setup::from_config(&c).unwrap_or_else(|e| panic!("{e:#}"))
}

fn corners(s: &Setup) -> Vec<Run> {
    let template = s.runs(1, 1).remove(0);
    let bx = s.sample_box();
    let mut v = Vec::new();
    for i in 0..16usize {
        let p: Vec<f64> = (0..4).map(|k| if i >> k & 1 == 0 { bx[k].lo } else { bx[k].hi }).collect();
        v.push(s.run_at(&template, &p));
    }
    v
}

fn main() {
    if !fmu_dir().join("lv_backstepping.fmu").exists() {
        println!("braking_targets: no {}/lv_backstepping.fmu (run `lvfmu build` first); skipped", fmu_dir().display());
        return;
    }
    rayon::ThreadPoolBuilder::new().num_threads(2).build_global().ok();
    let n: usize = std::env::var("LVFMU_BENCH_SAMPLES").ok().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let sets = std::env::var("LVFMU_BENCH_SETS").unwrap_or_else(|_| "I3,I4".into());
    let dm = VehicleData::case_study().delta_max;
    for set in [SampleSet::I3, SampleSet::I4] {
        if !sets.split(',').any(|x| x == set.name()) {
            continue;
        }
        let mut rows = Vec::new();
        let only_default = std::env::var("LVFMU_BENCH_GAINS").is_ok_and(|g| g == "default");
        for gains in [GainChoice::Default, GainChoice::Scheduled] {
            if only_default && gains != GainChoice::Default {
                continue;
            }
            let s = setup(set, gains);
            for (what, runs) in [("16 corners", corners(&s)), ("samples", s.runs(n, 1))] {
                let t0 = Instant::now();
                let f = measure(&s, &runs, dm);
                println!(
                    "{} {:>9} {:>10} ({:>5} runs, {:6.1} s): not converged {}, above delta_max {}, max |delta| {:.2} deg, \
                     overshoot beyond s0 {:.2} deg at {:?}, settling (0.5 deg) {:.2} s at {:?}, TV(clip dc) {:.1} deg at {:?}",
                    set.name(),
                    gains.name(),
                    what,
                    f.n,
                    t0.elapsed().as_secs_f64(),
                    f.not_converged,
                    f.above_limit,
                    f.max_delta.value,
                    f.over_s0.value,
                    f.over_s0.at,
                    f.settling.value,
                    f.settling.at,
                    f.tv.value,
                    f.tv.at
                );
                rows.push((gains, what, f));
            }
        }
        for what in ["16 corners", "samples"] {
            let get = |g: GainChoice| rows.iter().find(|r| r.0 == g && r.1 == what).map(|r| r.2);
            if let (Some(d), Some(o)) = (get(GainChoice::Default), get(GainChoice::Scheduled)) {
                println!(
                    "{} {what}: default / former default: overshoot beyond s0 {:.3}, settling {:.3}, TV {:.3} \
                     (targets: overshoot beyond s0 <= 5 deg: {}, settling <= 20 s: {})",
                    set.name(),
                    d.over_s0.value / o.over_s0.value,
                    d.settling.value / o.settling.value,
                    d.tv.value / o.tv.value,
                    if d.over_s0.value <= 5.0 { "met" } else { "MISSED" },
                    if d.settling.value <= 20.0 { "met" } else { "MISSED" },
                );
            }
        }
    }
}
