//! `lvfmu monte-carlo`: the same seed gives the same rows whatever the thread count or the
//! shard, a killed run leaves only complete rows (which a re-run reproduces), and summary.json
//! is a function of the rows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::fmu_dir;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use lv_studies::monte_carlo::{rows_sorted, Row};

fn lvfmu(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run lvfmu: {e}"),
    }
}

fn ok(args: &[&str]) {
    let o = lvfmu(args);
    assert!(o.status.success(), "lvfmu {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lvfmu-mc-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The rows without their wall times (the only column that is not a function of the seed).
fn numbers(dir: &Path, n_params: usize) -> Vec<Row> {
    let rows = match rows_sorted(&dir.join("runs.csv"), n_params) {
        Ok(r) => r,
        Err(e) => panic!("{e:#}"),
    };
    rows.into_iter().map(|r| Row { wall_s: 0.0, ..r }).collect()
}

fn summary(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    if let Some(m) = v.as_object_mut() {
        m.remove("timing");
    }
    v
}

#[test]
fn same_seed_same_numbers_whatever_the_threads_and_shards() {
    let (a, b, s0, s1) = (tmp("t1"), tmp("t2"), tmp("s0"), tmp("s1"));
    let base = ["monte-carlo", "--set", "I3", "--samples", "12", "--seed", "7", "--no-plots"];
    let run = |dir: &Path, extra: &[&str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        let d = dir.to_string_lossy().to_string();
        v.extend_from_slice(&["--out", &d]);
        ok(&v);
    };
    run(&a, &["--threads", "1"]);
    run(&b, &["--threads", "2"]);
    run(&s0, &["--threads", "2", "--shard", "0/2"]);
    run(&s1, &["--threads", "1", "--shard", "1/2"]);
    let (ra, rb) = (numbers(&a, 4), numbers(&b, 4));
    assert_eq!(ra.len(), 12);
    assert_eq!(ra, rb, "T = 1 and T = 2 differ");
    assert_eq!(summary(&a), summary(&b));
    assert_eq!(summary(&a)["samples"], 12);
    // The shards: disjoint, together the whole run.
    let mut merged = numbers(&s0, 4);
    assert!(merged.iter().all(|r| r.index % 2 == 0) && merged.len() == 6);
    merged.extend(numbers(&s1, 4));
    merged.sort_by_key(|r| r.index);
    assert_eq!(merged, ra);
    // The samples are the case study's: sample 3 of I3 is fig6-s03.
    let fig6 = lv_reference::scenario::Figure::Fig6.runs(12, 7);
    assert_eq!(ra[3].id, "fig6-s03");
    assert_eq!(ra[3].params, fig6[3].sample.iter().map(|p| p.1).collect::<Vec<_>>());
    // --summarize-only on the whole rows gives the same summary.
    ok(&[
        "monte-carlo",
        "--set",
        "I3",
        "--samples",
        "12",
        "--seed",
        "7",
        "--no-plots",
        "--summarize-only",
        "--out",
        &a.to_string_lossy(),
    ]);
    assert_eq!(summary(&a), summary(&b));
    for d in [a, b, s0, s1] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn a_killed_run_keeps_complete_rows_that_a_rerun_reproduces() {
    let dir = tmp("kill");
    let d = dir.to_string_lossy().to_string();
    let mut child = match Command::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args([
            "monte-carlo",
            "--set",
            "I3",
            "--samples",
            "4000",
            "--seed",
            "3",
            "--threads",
            "1",
            "--no-plots",
            "--out",
            &d,
        ])
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("cannot start lvfmu: {e}"),
    };
    let csv = dir.join("runs.csv");
    let t0 = Instant::now();
    loop {
        let lines = std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count());
        if lines >= 6 || t0.elapsed() > Duration::from_secs(120) {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if let Err(e) = child.kill() {
        panic!("cannot kill lvfmu: {e}");
    }
    let status = child.wait();
    assert!(status.is_ok_and(|s| !s.success()), "the run should have been killed before its end");
    let text = std::fs::read_to_string(&csv).unwrap_or_default();
    assert!(text.ends_with('\n'), "the last row is cut short");
    assert!(!dir.join("summary.json").exists(), "a killed run wrote its summary");
    let kept = numbers(&dir, 4);
    assert!(kept.len() >= 5 && kept.len() < 4000, "{} rows kept", kept.len());
    // The same seed again, up to the last kept sample.
    let n = kept.iter().map(|r| r.index).max().unwrap_or(0) + 1;
    let again = tmp("kill-again");
    ok(&[
        "monte-carlo",
        "--set",
        "I3",
        "--samples",
        &n.to_string(),
        "--seed",
        "3",
        "--no-plots",
        "--out",
        &again.to_string_lossy(),
    ]);
    let all = numbers(&again, 4);
    for r in &kept {
        assert_eq!(Some(r), all.iter().find(|x| x.index == r.index), "sample {} differs after a re-run", r.index);
    }
    for d in [dir, again] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_default_w_form_gives_the_verdicts_of_the_delta_form() {
    // I3 with the paper's κ on the reference engine: the w form by default, --delta-form the check.
    let (w, d) = (tmp("w"), tmp("delta"));
    let base = ["monte-carlo", "--set", "I3", "--samples", "16", "--seed", "11", "--no-plots"];
    let run = |dir: &Path, extra: &[&str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        let s = dir.to_string_lossy().to_string();
        v.extend_from_slice(&["--out", &s]);
        ok(&v);
    };
    run(&w, &[]);
    run(&d, &["--delta-form"]);
    assert_eq!(summary(&w)["w_form"], true);
    assert_eq!(summary(&d)["w_form"], false);
    let (rw, rd) = (numbers(&w, 4), numbers(&d, 4));
    assert_eq!(rw.len(), 16);
    assert!(rw.iter().all(|r| r.converged), "{rw:?}");
    for (a, b) in rw.iter().zip(&rd) {
        assert_eq!((a.index, a.converged, a.completed), (b.index, b.converged, b.completed));
        // The metrics are extremes over each form's own accepted steps, which differ between the
        // two integrations: the peaks agree to what those steps resolve, not to 1e-7 as on a
        // common output grid.
        assert!((a.settling_time - b.settling_time).abs() <= 0.1, "sample {}", a.index);
        for (x, y, what) in [
            (a.overshoot, b.overshoot, "overshoot"),
            (a.max_abs_delta, b.max_abs_delta, "max |delta|"),
            (a.final_error, b.final_error, "final error"),
        ] {
            assert!((x - y).abs() <= 1e-5, "sample {} {what}: w {x} vs delta {y}", a.index);
        }
    }
    assert_ne!(rw, rd, "the two forms are different integrations: they cannot agree to the last bit");
    // Where the w form does not apply, asking for a form is refused.
    let o = lvfmu(&["monte-carlo", "--set", "I4", "--delta-form", "--out", &tmp("bad-form").to_string_lossy()]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--delta-form"));
    for dir in [w, d] {
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn bad_options_are_refused_with_their_name() {
    for (args, want) in [
        (vec!["--shard", "2/2"], "0 <= k < K"),
        (vec!["--gains", "box"], "--gains box needs --box"),
        (vec!["--box", "1,2,0.1,0.2"], "--box needs --gains box"),
        (vec!["--step", "0"], "--step 0"),
        (vec!["--samples", "0"], "--samples 0"),
    ] {
        let dir = tmp("bad");
        let d = dir.to_string_lossy().to_string();
        let mut v = vec!["monte-carlo", "--set", "I1", "--out", &d];
        v.extend(args.iter().copied());
        let o = lvfmu(&v);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want), "{args:?}: {err}");
        let _ = std::fs::remove_dir_all(dir);
    }
}

#[test]
fn pd_on_i1_writes_the_figures_and_a_summary_of_the_rows() {
    let dir = tmp("i1");
    ok(&["monte-carlo", "--set", "I1", "--samples", "30", "--out", &dir.to_string_lossy()]);
    let rows = numbers(&dir, 3);
    let s = summary(&dir);
    let conv = rows.iter().filter(|r| r.converged).count();
    assert_eq!(s["converged"], conv);
    assert_eq!(s["samples"], 30);
    assert_eq!(s["autopilot"], "pd");
    let worst = rows.iter().map(|r| r.max_abs_delta).fold(0.0, f64::max);
    assert_eq!(s["worst"]["max_abs_delta"][0]["value"].as_f64(), Some(worst));
    for f in ["histograms.png", "worst_scatter.png"] {
        let len = std::fs::metadata(dir.join("figures").join(f)).map_or(0, |m| m.len());
        assert!(len > 10_000, "{f}: {len} bytes");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_worst_case_search_finds_at_least_the_monte_carlo_worst_and_cross_checks_it() {
    let dir = tmp("search");
    let d = dir.to_string_lossy().to_string();
    ok(&["monte-carlo", "--set", "I1", "--samples", "10", "--no-plots", "--out", &d]);
    ok(&[
        "monte-carlo",
        "--set",
        "I1",
        "--worst-search",
        "max-abs-delta",
        "--search-starts",
        "2",
        "--search-evals",
        "25",
        "--out",
        &d,
    ]);
    let text = std::fs::read_to_string(dir.join("worst_search.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let mc = numbers(&dir, 3).iter().map(|r| r.max_abs_delta).fold(0.0, f64::max);
    let found = v["worst_found"]["value"].as_f64().unwrap_or(f64::NAN);
    assert!(found >= mc && mc > 0.0, "found {found} < Monte Carlo worst {mc}");
    assert_eq!(v["monte_carlo_worst"].as_f64(), Some(mc));
    // The point stays in I1's box.
    let p = &v["worst_found"]["params"];
    let g = p["G"].as_f64().unwrap_or(f64::NAN);
    let th = p["theta0"].as_f64().unwrap_or(f64::NAN);
    assert!((1.13..=4.06).contains(&g) && th.abs() <= std::f64::consts::PI, "{p}");
    // The cross-check (Radau IIA at rtol 1e-10 against Dormand-Prince at 1e-9) agrees.
    let other = v["cross_check"][0]["value"].as_f64().unwrap_or(f64::NAN);
    assert!((other - found).abs() <= 1e-6 * found, "cross-check {other} vs {found}");
    let _ = std::fs::remove_dir_all(dir);
}

/// `lvfmu monte-carlo --set I4 --samples 4 --seed SEED --no-plots --threads 2 EXTRA… --out DIR`.
fn run_i4(seed: &str, dir: &Path, extra: &[&str]) {
    let mut v = vec!["monte-carlo", "--set", "I4", "--samples", "4", "--seed", seed, "--no-plots", "--threads", "2"];
    v.extend_from_slice(extra);
    let d = dir.to_string_lossy().to_string();
    v.extend_from_slice(&["--out", &d]);
    ok(&v);
}

#[test]
fn gains_box_on_the_fmus_is_the_reference_sampled_loop_with_the_box_design() {
    // lv_backstepping designs its own gains (gains = 0) on the box; the reference engine's
    // sampled loop flies lv-reference's design_box for the same box and step: the same loop.
    let fmus = fmu_dir().to_string_lossy().to_string();
    let (f, r, s) = (tmp("box-fmu"), tmp("box-ref"), tmp("box-sampled"));
    let run = |dir: &Path, extra: &[&str]| run_i4("5", dir, extra);
    let bx = ["--gains", "box", "--box", "1.13,4.05,2.25,2.75"];
    run(&f, &[&["--engine", "fmu", "--fmu-dir", &fmus][..], &bx[..]].concat());
    run(&r, &[&["--engine", "reference", "--step", "0.01"][..], &bx[..]].concat());
    run(&s, &["--engine", "fmu", "--fmu-dir", &fmus, "--gains", "sampled"]);
    // --engine fmu without --gains: the FMU as dropped in, i.e. its own design on its default box
    // (the paper's) with its default gain set: the same numbers as --gains box on that box.
    let dflt = tmp("box-default");
    run(&dflt, &["--engine", "fmu", "--fmu-dir", &fmus]);
    let (rf, rr, rs) = (numbers(&f, 4), numbers(&r, 4), numbers(&s, 4));
    assert_eq!(rf.len(), 4);
    assert_eq!(rf, rr, "FMU with the box design vs the reference sampled loop");
    assert_eq!(numbers(&dflt, 4), rf, "--engine fmu's default is not the FMU's own default design");
    assert_eq!(summary(&dflt)["gains"], "default");
    assert!(rf.iter().all(|x| x.converged), "{rf:?}");
    // The box's design (kp, kd of Eq 59 not rounded) is not the case study's flown set.
    assert_ne!(rf, rs, "--gains box gave the numbers of the memory-less sampled set");
    for d in [f, r, s, dflt] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn the_scheduled_set_on_the_fmus_is_the_reference_sampled_loop_and_sets_follow_the_step() {
    // `--gains scheduled` sets lv_backstepping's gain_set = 2 with the scheduled κ1; the reference
    // engine's sampled loop flies lv-reference's LimitedBackstepping (scheduled) with the same κ1: the same loop.
    let fmus = fmu_dir().to_string_lossy().to_string();
    let (f, r, s) = (tmp("sched-fmu"), tmp("sched-ref"), tmp("sched-sampled"));
    let run = |dir: &Path, extra: &[&str]| run_i4("3", dir, extra);
    run(&f, &["--engine", "fmu", "--fmu-dir", &fmus, "--gains", "scheduled"]);
    run(&r, &["--engine", "reference", "--step", "0.01", "--gains", "scheduled"]);
    run(&s, &["--engine", "fmu", "--fmu-dir", &fmus, "--gains", "sampled"]);
    let (rf, rr, rs) = (numbers(&f, 4), numbers(&r, 4), numbers(&s, 4));
    assert_eq!(rf.len(), 4);
    assert_eq!(rf, rr, "FMU gain_set 2 vs the reference sampled loop with the scheduled law");
    assert_ne!(rf, rs, "--gains scheduled gave the numbers of the memory-less sampled set");
    // The κ1 flown, as designed by lv-reference for the case study's box (kp, kd, G, τa of
    // section 5) at the step: 10 ms here, 20 ms below.
    let g = lv_reference::params::Interval { lo: 1.13, hi: 4.05 };
    let tau = lv_reference::params::Interval { lo: 2.25, hi: 2.75 };
    let k1 = |dir: &Path| summary(dir)["kappa_1"].as_f64();
    let scheduled_10 = lv_reference::design::sampled::design_scheduled(0.43, 0.99, g, tau, 0.01, 0.8).kappa_1;
    assert_eq!((k1(&f), k1(&r)), (Some(scheduled_10), Some(scheduled_10)));
    let t = tmp("sampled-5ms");
    run(&t, &["--engine", "fmu", "--fmu-dir", &fmus, "--gains", "sampled", "--step", "0.005"]);
    let sampled_5 = lv_reference::design::sampled::design_sampled(0.43, 0.99, g, tau, 0.005, 0.8).kappa_1;
    let sampled_10 = lv_reference::design::sampled::design_sampled(0.43, 0.99, g, tau, 0.01, 0.8).kappa_1;
    assert_ne!(sampled_5, sampled_10);
    assert_eq!((k1(&t), k1(&s)), (Some(sampled_5), Some(sampled_10)));
    // The memory-less set is certified on the case study's box up to about 12.7 ms: 20 ms is
    // refused, naming the longest certified step; the scheduled set is certified there.
    let o = lvfmu(&[
        "monte-carlo",
        "--set",
        "I4",
        "--samples",
        "1",
        "--engine",
        "fmu",
        "--gains",
        "sampled",
        "--step",
        "0.02",
        "--out",
        "x",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("not certified") && err.contains("the longest step certified"),
        "{err}"
    );
    // Outside the design's step domain: refused, naming --step and the range.
    let o = lvfmu(&["monte-carlo", "--set", "I4", "--samples", "1", "--engine", "fmu", "--step", "0.1", "--out", "x"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("--step 0.1") && err.contains("0.05 s"), "{err}");
    for d in [f, r, s, t] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Every metric of runs.csv is the extreme over every communication point, not over the
/// recorded rows: the same I4 samples on the FMUs with `--output-step 0.05` and `0.01` (every
/// communication point recorded) give the same rows, and each max |Δ| and max-based metric is
/// the one of the reference sampled loop's rows at every communication point (computed here
/// from its rows, not from the metrics code).
#[test]
fn fmu_metrics_do_not_depend_on_the_output_step() {
    use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
    use lv_reference::design::backstepping::Variant;
    use lv_reference::scenario::Figure;
    use lv_reference::sim::Column as C;
    let fd = fmu_dir().to_string_lossy().to_string();
    let (a, b) = (tmp("grid-005"), tmp("grid-001"));
    run_i4("8", &a, &["--engine", "fmu", "--fmu-dir", &fd, "--gains", "sampled", "--output-step", "0.05"]);
    run_i4("8", &b, &["--engine", "fmu", "--fmu-dir", &fd, "--gains", "sampled", "--output-step", "0.01"]);
    let (ra, rb) = (numbers(&a, 4), numbers(&b, 4));
    assert_eq!(ra, rb);
    let gains = Gains::case_study(Variant::Paper).with_sampled_step(0.01);
    let opts =
        EngineOptions { dt_out: 0.01, sampled: Some(0.01), gain_set: GainSet::Sampled, ..EngineOptions::default() };
    let mut understated = 0;
    for (row, run) in rb.iter().zip(Figure::Fig7.runs(4, 8)) {
        assert_eq!(row.id, run.id);
        let (traj, _) = execute(&run, &gains, &opts);
        let e = |r: &[f64; 11]| r[C::Theta] - r[C::ThetaC];
        let max_delta = traj.rows.iter().map(|r| r[C::Delta].abs()).fold(0.0, f64::max);
        let e0 = e(&traj.rows[0]);
        let over = traj.rows.iter().map(|r| (-e0.signum() * e(r)).max(0.0)).fold(0.0, f64::max);
        let tol = run.convergence.theta_tol;
        let settle = traj.rows.iter().rev().find(|r| e(r).abs() > tol).map_or(0.0, |r| r[C::Time]);
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(1e-9);
        assert!(close(row.max_abs_delta, max_delta), "{}: {} vs {max_delta}", row.id, row.max_abs_delta);
        assert!(close(row.overshoot, over), "{}: {} vs {over}", row.id, row.overshoot);
        assert!((row.settling_time - settle).abs() < 1e-9, "{}: {} vs {settle}", row.id, row.settling_time);
        let coarse = traj.rows.iter().step_by(5).map(|r| r[C::Delta].abs()).fold(0.0, f64::max);
        understated += usize::from(coarse < max_delta);
    }
    // The 0.05 s rows miss the peak of at least one sample (what the old metric reported).
    assert!(understated > 0);
    let _ = std::fs::remove_dir_all(a);
    let _ = std::fs::remove_dir_all(b);
}

/// The worst-case search on the FMUs evaluates the 16 corners of I4's box, and reports at least
/// the worst of them (and of the Monte Carlo); the issue-18 corner (Θ0 = −180 deg, Q0 = −0.1
/// rad/s, Tc = 10 400 N, τa = 2.25 s) is among them, its max |Δ| the reference sampled loop's.
#[test]
fn the_worst_case_search_evaluates_every_corner() {
    use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
    use lv_reference::plant::{Plant, PlantState};
    use lv_reference::scenario::Figure;
    let fd = fmu_dir().to_string_lossy().to_string();
    let dir = tmp("corners");
    run_i4("8", &dir, &["--engine", "fmu", "--fmu-dir", &fd, "--gains", "sampled"]);
    let d = dir.to_string_lossy().to_string();
    let args = ["--worst-search", "max-abs-delta", "--search-starts", "1", "--search-evals", "4"];
    run_i4("8", &dir, &[&["--engine", "fmu", "--fmu-dir", &fd, "--gains", "sampled"][..], &args].concat());
    let text = std::fs::read_to_string(dir.join("worst_search.json")).unwrap_or_default();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap_or_default();
    let searches = v["searches"].as_array().cloned().unwrap_or_default();
    let corners: Vec<_> = searches.iter().filter(|s| s["corner"] == true).collect();
    assert_eq!(corners.len(), 16, "{d}");
    let worst_corner = corners.iter().map(|s| s["value"].as_f64().unwrap_or(f64::NAN)).fold(0.0, f64::max);
    let found = v["worst_found"]["value"].as_f64().unwrap_or(f64::NAN);
    let mc = numbers(&dir, 4).iter().map(|r| r.max_abs_delta).fold(0.0, f64::max);
    assert!(found >= worst_corner && found >= mc, "found {found}, corners {worst_corner}, Monte Carlo {mc}");
    assert_eq!(v["corners_worst"].as_f64(), Some(worst_corner));
    let mut run = Figure::Fig7.runs(1, 8).remove(0);
    run.plant = Plant::time_varying(10_400.0, 2.25);
    run.x0 = PlantState { theta: -std::f64::consts::PI, q: -0.1, ..PlantState::default() };
    let gains = Gains::case_study(lv_reference::design::backstepping::Variant::Paper).with_sampled_step(0.01);
    let opts =
        EngineOptions { dt_out: 0.01, sampled: Some(0.01), gain_set: GainSet::Sampled, ..EngineOptions::default() };
    let (traj, _) = execute(&run, &gains, &opts);
    let corner = traj.rows.iter().map(|r| r[lv_reference::sim::Column::Delta].abs()).fold(0.0, f64::max);
    assert!(worst_corner >= corner * (1.0 - 1e-9), "corners {worst_corner} < issue-18 corner {corner}");
    let _ = std::fs::remove_dir_all(dir);
}

/// `--engine fmu` without `--gains` for lv_pd and lv_adaptive_pd: the case study's gains, as
/// before the backstepping default became the FMU's own design (`--gains default` refused for
/// them, naming the autopilot).
#[test]
fn the_fmu_default_of_pd_and_adaptive_pd_is_the_case_study_design() {
    let fmus = fmu_dir().to_string_lossy().to_string();
    for ap in ["pd", "adaptive-pd"] {
        let (a, b) = (tmp(&format!("{ap}-nogains")), tmp(&format!("{ap}-sampled")));
        for (dir, extra) in [(&a, &[][..]), (&b, &["--gains", "sampled"][..])] {
            let d = dir.to_string_lossy().to_string();
            let mut v = vec!["monte-carlo", "--set", "I1", "--samples", "2", "--no-plots", "--engine", "fmu"];
            v.extend_from_slice(&["--autopilot", ap, "--fmu-dir", &fmus, "--out", &d]);
            v.extend_from_slice(extra);
            ok(&v);
        }
        assert_eq!(numbers(&a, 3), numbers(&b, 3), "{ap}");
        let o = lvfmu(&[
            "monte-carlo",
            "--set",
            "I1",
            "--samples",
            "1",
            "--engine",
            "fmu",
            "--autopilot",
            ap,
            "--gains",
            "default",
            "--fmu-dir",
            &fmus,
            "--out",
            "x",
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("--gains default") && err.contains("lv_backstepping"), "{err}");
        for d in [a, b] {
            let _ = std::fs::remove_dir_all(d);
        }
    }
}
