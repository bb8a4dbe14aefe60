//! `lvfmu monte-carlo --engine fmu-me` (the coupled Model Exchange master on every core): on I3
//! with the paper's κ its rows are the reference engine's (same verdicts and settling times, the
//! other metrics within the integrators' tolerance), the same seed gives the same rows whatever
//! --threads or --shard, a worker's reused (fmi2Reset) FMU pair gives the rows of fresh ones, and
//! the worst-case search cross-checks fmu-me and the reference engine both ways.
//!
//! The FMUs: tests/common (one `lvfmu build` per test process, or the test command's).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::fmus;

use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lv_studies::monte_carlo::{rows_sorted, Row, Setup, WorkerCache};
use lvfmu::args::MonteCarloArgs;

fn lvfmu(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run lvfmu: {e}"),
    }
}

fn ok(args: &[&str]) -> String {
    let o = lvfmu(args);
    assert!(o.status.success(), "lvfmu {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stderr).to_string()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lvfmu-mcme-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `lvfmu monte-carlo --no-plots <base> <extra> --out <dir>`.
fn mc(dir: &Path, base: &[&str], extra: &[&str]) -> String {
    let mut v = vec!["monte-carlo", "--no-plots"];
    v.extend_from_slice(base);
    v.extend_from_slice(extra);
    let d = dir.to_string_lossy().to_string();
    v.extend_from_slice(&["--out", &d]);
    ok(&v)
}

fn rows(dir: &Path, n_params: usize) -> Vec<Row> {
    match rows_sorted(&dir.join("runs.csv"), n_params) {
        Ok(r) => r,
        Err(e) => panic!("{e:#}"),
    }
}

/// The rows without their wall times (the only column that is not a function of the seed).
fn numbers(dir: &Path, n_params: usize) -> Vec<Row> {
    rows(dir, n_params).into_iter().map(|r| Row { wall_s: 0.0, ..r }).collect()
}

/// (max |a − b|, max |a − b| / |b|) of one metric over the rows.
fn diffs(a: &[Row], b: &[Row], f: impl Fn(&Row) -> f64) -> (f64, f64) {
    a.iter().zip(b).fold((0.0, 0.0), |(m, r), (x, y)| {
        let d = (f(x) - f(y)).abs();
        (f64::max(m, d), f64::max(r, if f(y) != 0.0 { d / f(y).abs() } else { d }))
    })
}

/// A metric of a row.
type Metric = fn(&Row) -> f64;

/// The metrics other than the verdicts and the settling time: name, value, absolute floor of
/// the agreement bound (rad), relative bound of a transient extreme. Both engines integrate with
/// rtol 1e-9, atol 1e-12: on the angles of the transient (overshoot, max |Δ|: up to π rad) rtol
/// 1e-9 times their 1 rad scale, 1e-9 rad; on the final errors (1e-13 rad and below: states near
/// zero, where atol rules), 1e-12 rad. The transient extremes are the maxima over each engine's
/// own accepted steps (`RunExtremes`): the two step sequences differ, so a peak between two
/// steps is caught to O(h²) of each — measured up to 3.9e-4 relative (max |Δ| of the adaptive
/// PD on I1, a 4.9 rad command peak) and 2.5e-5 (an I3 overshoot): bound 1e-3.
const METRICS: [(&str, Metric, f64, f64); 4] = [
    ("overshoot", |r| r.overshoot, 1e-9, 1e-3),
    ("max_abs_delta", |r| r.max_abs_delta, 1e-9, 1e-3),
    ("final_error", |r| r.final_error, 1e-12, 0.0),
    ("tracking_error", |r| r.tracking_error, 1e-12, 0.0),
];

/// fmu-me against a reference-engine run of the same samples: the same samples, verdicts and
/// settling times, and every other metric within |a − b| ≤ rel·|b| + floor ([`METRICS`]; the
/// differences are printed first).
fn assert_agree(label: &str, me: &[Row], reference: &[Row], rel: f64) {
    assert_eq!(me.len(), reference.len());
    for (name, f, _, _) in METRICS {
        let (abs, r) = diffs(me, reference, f);
        println!("{label}: {name}: max |diff| {abs:.3e}, max relative {r:.3e}");
    }
    let (abs, _) = diffs(me, reference, |r| if r.settling_time.is_finite() { r.settling_time } else { 0.0 });
    println!("{label}: settling_time: max |diff| {abs:.3e} s");
    for (m, r) in me.iter().zip(reference) {
        assert_eq!((m.index, &m.id, &m.params), (r.index, &r.id, &r.params), "{label}: not the same samples");
        assert_eq!((m.converged, m.completed), (r.converged, r.completed), "{label}: {} verdicts differ", m.id);
        // The last accepted step with |Θ − Θc| above the bound, on each engine's own steps: within
        // one step of the crossing each (steps there are a few ms to tens of ms): bound 0.1 s.
        let (ta, tb) = (m.settling_time, r.settling_time);
        assert!(ta == tb || (ta - tb).abs() <= 0.1, "{label}: {} settling times differ: {ta} vs {tb}", m.id);
        for (name, f, floor, rel_extreme) in METRICS {
            let (a, b) = (f(m), f(r));
            assert!(
                (a - b).abs() <= rel.max(rel_extreme) * b.abs() + floor,
                "{label}: {} {name}: fmu-me {a:e}, reference {b:e}",
                m.id
            );
        }
    }
}

/// Sum of the per-sample wall times, s, and the per-sample mean, ms.
fn cost(dir: &Path, n: usize) -> (f64, f64) {
    let s: f64 = rows(dir, n).iter().map(|r| r.wall_s).sum();
    (s, 1e3 * s / rows(dir, n).len() as f64)
}

#[test]
fn fmu_me_rows_on_i3_are_the_reference_engines_whatever_the_threads_and_shards() {
    let f = fmus();
    let base = ["--set", "I3", "--samples", "8", "--seed", "3"];
    let me = ["--engine", "fmu-me", "--fmu-dir", &f];
    let (t1, t2, s0, s1, w, d) = (tmp("t1"), tmp("t2"), tmp("s0"), tmp("s1"), tmp("w"), tmp("delta"));
    mc(&t1, &base, &[&me[..], &["--threads", "1"]].concat());
    mc(&t2, &base, &[&me[..], &["--threads", "2"]].concat());
    mc(&s0, &base, &[&me[..], &["--threads", "2", "--shard", "0/2"]].concat());
    mc(&s1, &base, &[&me[..], &["--threads", "1", "--shard", "1/2"]].concat());
    mc(&w, &base, &["--threads", "1"]);
    mc(&d, &base, &["--threads", "1", "--delta-form"]);
    let (r1, r2) = (numbers(&t1, 4), numbers(&t2, 4));
    assert_eq!(r1.len(), 8);
    assert_eq!(r1, r2, "fmu-me: T = 1 and T = 2 differ");
    let mut merged = numbers(&s0, 4);
    assert!(merged.len() == 4 && merged.iter().all(|r| r.index % 2 == 0), "{merged:?}");
    merged.extend(numbers(&s1, 4));
    merged.sort_by_key(|r| r.index);
    assert_eq!(merged, r1, "fmu-me: the shards 0/2 + 1/2 are not the whole run");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(t1.join("summary.json")).unwrap_or_default()).unwrap();
    assert_eq!(summary["engine"], "fmu-me");
    assert_eq!(summary["gains"], "paper");
    assert_eq!(summary["w_form"], false);
    assert_eq!(summary["step"], serde_json::Value::Null);
    // Against the reference engine's default (w form) and its Δ form (the same closed loop
    // and coordinates as the FMUs). Both engines integrate the closed loop with Radau IIA at
    // rtol 1e-9, atol 1e-12 (fmu-me in the FMUs' Δ coordinates, the default reference run in
    // w = Δ − v*(z)): the rows differ by the integrators' errors accumulated over 60 s. Measured
    // on these 8 samples (printed): relative differences ≤ 3e-9 against the w form (overshoot;
    // ≤ 1e-9 on the rest), ≤ 3e-13 against the Δ form. On 10⁴ samples (seed 1, the run of
    // docs/monte-carlo-and-certify.md) against the w form: no verdict or settling time differed; overshoot ≤ 6.0e-10 rad
    // (1.8e-6 relative on one small overshoot, within the 1e-9 rad floor), max |Δ| ≤ 3.9e-11
    // rad, final errors ≤ 4e-22 rad. The bound (1e-6 relative + the floors of METRICS) holds
    // there too, and is far below what another loop gives (another gain set, a lost
    // connection: differences of order 1).
    assert_agree("fmu-me vs reference w form", &r1, &numbers(&w, 4), 1e-6);
    assert_agree("fmu-me vs reference Δ form", &r1, &numbers(&d, 4), 1e-6);
    assert!(r1.iter().filter(|r| r.converged).count() >= 6, "{r1:?}");
    // The cost per sample (printed, never asserted; one thread, the shared machine's load).
    let ((me_s, me_ms), (w_s, w_ms), (d_s, d_ms)) = (cost(&t1, 4), cost(&w, 4), cost(&d, 4));
    println!(
        "I3 paper κ, 8 samples on 1 thread: fmu-me {me_ms:.1} ms per sample ({me_s:.3} s, the first sample loads the \
         FMUs), reference w form {w_ms:.2} ms ({:.0}x), reference Δ form {d_ms:.1} ms ({:.1}x); load average {}",
        me_s / w_s,
        me_s / d_s,
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default().trim()
    );
    for x in [t1, t2, s0, s1, w, d] {
        let _ = std::fs::remove_dir_all(x);
    }
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    mc: MonteCarloArgs,
}

fn setup(args: &[&str]) -> Setup {
    let mut v = vec!["test"];
    v.extend_from_slice(args);
    v.extend_from_slice(&["--out", "unused"]);
    let cli = Cli::try_parse_from(&v).unwrap_or_else(|e| panic!("{e}"));
    Setup::from_config(&cli.mc.config().unwrap_or_else(|e| panic!("{e:#}"))).unwrap_or_else(|e| panic!("{e:#}"))
}

/// One worker's cache flies I3 samples, then I4 samples (another plant: G(t), the pitch
/// program), on one loaded FMU pair reset between samples; every row is the row of fresh FMUs.
#[test]
fn a_reused_fmu_pair_gives_the_rows_of_fresh_ones() {
    let f = fmus();
    let i3 = setup(&["--set", "I3", "--engine", "fmu-me", "--fmu-dir", &f]);
    let i4 = setup(&["--set", "I4", "--engine", "fmu-me", "--fmu-dir", &f]);
    let mut cache = WorkerCache::new();
    let mut n = 0;
    for s in [&i3, &i4] {
        for (i, run) in s.runs(3, 11).iter().enumerate() {
            let reused = s.sample_with(i, run, &mut cache).unwrap_or_else(|e| panic!("{e:#}"));
            let fresh = s.sample(i, run).unwrap_or_else(|e| panic!("{e:#}"));
            assert!(reused.completed, "{reused:?}");
            assert_eq!(Row { wall_s: 0.0, ..reused }, Row { wall_s: 0.0, ..fresh }, "{}: reused vs fresh", run.id);
            n += 1;
        }
    }
    assert_eq!(n, 6);
    assert_eq!(cache.me.loads, 1, "the pair was reloaded");
    assert_eq!(cache.loads(), 1);
}

/// PD on I1 (lv_pd has no directional derivatives: finite-difference Jacobian) and the adaptive
/// PD on I1 through the ME FMUs: the reference engine's verdicts and settling times.
#[test]
fn pd_and_adaptive_pd_on_i1_agree_with_the_reference_engine() {
    let f = fmus();
    for ap in ["pd", "adaptive-pd"] {
        let base = ["--set", "I1", "--samples", "6", "--seed", "2", "--autopilot", ap, "--threads", "2"];
        let (m, r) = (tmp(&format!("{ap}-me")), tmp(&format!("{ap}-ref")));
        mc(&m, &base, &["--engine", "fmu-me", "--fmu-dir", &f]);
        mc(&r, &base, &[]);
        let (rm, rr) = (numbers(&m, 3), numbers(&r, 3));
        assert_eq!(rm.len(), 6);
        // The reference runs these with Dormand-Prince (rtol 1e-9), fmu-me with Radau IIA (the
        // same tolerances): two methods, so the metrics differ by more than on I3. Measured
        // (printed): pd ≤ 4e-8 relative; adaptive-pd ≤ 1.3e-6 relative on overshoot and max |Δ|
        // (64-85 rad on the samples near Θ̃0 = ±180 deg: the adaptation's transient) and on the
        // errors that have not decayed (fig3-s05), ≤ 1e-14 rad absolute on those within 1e-14 of
        // zero (the printed "relative" there divides integrator noise by noise). Bounds: 1e-6
        // (pd) and 5e-5 (adaptive-pd) relative, 25 and 40 times the measured, plus the floors
        // of METRICS.
        let rel = if ap == "pd" { 1e-6 } else { 5e-5 };
        assert_agree(&format!("{ap} on I1: fmu-me vs reference"), &rm, &rr, rel);
        for x in [m, r] {
            let _ = std::fs::remove_dir_all(x);
        }
    }
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_default()).unwrap_or_default()
}

/// `--worst-search` on an fmu-me run re-runs the worst point on the reference engine, and on a
/// reference run on fmu-me: the same settling time both ways.
#[test]
fn the_worst_case_search_cross_checks_fmu_me_and_the_reference_engine() {
    let f = fmus();
    let base = ["--set", "I3", "--samples", "6", "--seed", "4", "--threads", "2"];
    let search = ["--worst-search", "settling-time", "--search-starts", "1", "--search-evals", "8"];
    for (name, engine) in [("me", &["--engine", "fmu-me", "--fmu-dir", &f][..]), ("ref", &["--fmu-dir", &f][..])] {
        let dir = tmp(&format!("search-{name}"));
        mc(&dir, &base, engine);
        let line = mc(&dir, &base, &[engine, &search[..]].concat());
        println!("{name}: {}", line.trim());
        let v = json(&dir.join("worst_search.json"));
        let found = v["worst_found"]["value"].as_f64().unwrap_or(f64::NAN);
        let mc_worst = numbers(&dir, 4).iter().map(|r| r.settling_time).fold(0.0, f64::max);
        assert!(found >= mc_worst && mc_worst > 0.0, "{name}: found {found}, Monte Carlo worst {mc_worst}");
        let checks = v["cross_check"].as_array().cloned().unwrap_or_default();
        let want = if name == "me" { "reference continuous loop" } else { "FMU Model Exchange (fmu-me)" };
        let c = checks
            .iter()
            .find(|c| c["engine"].as_str().is_some_and(|e| e.starts_with(want)))
            .unwrap_or_else(|| panic!("{name}: no `{want}` cross-check in {checks:?}"));
        assert_eq!(c["value"].as_f64(), Some(found), "{name}: cross-check {c}");
        assert_eq!(c["row"]["converged"], v["worst_found"]["row"]["converged"]);
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn options_fmu_me_cannot_honour_are_refused_with_their_name() {
    let f = fmus();
    let d = tmp("bad").to_string_lossy().to_string();
    for (args, want) in [
        (vec!["--set", "I3", "--step", "0.01"], "--step"),
        (vec!["--set", "I1", "--autopilot", "backstepping"], "algebraic loop"),
        (vec!["--set", "I3", "--delta-form"], "--delta-form"),
    ] {
        let mut v = vec!["monte-carlo", "--engine", "fmu-me", "--fmu-dir", &f, "--samples", "1", "--out", &d];
        v.extend_from_slice(&args);
        let o = lvfmu(&v);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
    }
    let _ = std::fs::remove_dir_all(d);
}
