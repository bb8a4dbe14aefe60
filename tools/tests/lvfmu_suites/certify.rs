//! `lvfmu certify`: the certificate's fields and verdicts recomputed from its runs.csv, a
//! deliberately bad certificate failing with the violated requirements named, the hardening
//! refusals, and a killed run leaving complete rows.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::fmus;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lv_reference::design::braking::design_braking;
use lv_reference::design::pd::{design_pd, PdSpecs};
use lv_reference::params::Interval;
use lv_studies::certify::EXIT_VIOLATED;
use lv_studies::monte_carlo::{read_rows, wilson95, Row, SPACE_PARAMS};
use serde_json::Value;

const PAPER_BOX: &str = "1.13,4.05,2.25,2.75";
/// Below π: accepted by lv_backstepping before and after issue 18's theta_err_max range change.
const THETA_ERR_MAX: f64 = 3.1;

fn lvfmu(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output().unwrap_or_else(|e| panic!("cannot run lvfmu: {e}"))
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lvfmu-certify-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// `lvfmu certify --box PAPER_BOX --step 0.01 --samples 3` with a short search and `extra`.
fn certify(out: &Path, extra: &[&str]) -> Output {
    let (fmus, out, x) = (fmus(), out.to_string_lossy().to_string(), THETA_ERR_MAX.to_string());
    let mut v = vec!["certify", "--box", PAPER_BOX, "--step", "0.01", "--samples", "3", "--theta-err-max", &x];
    v.extend_from_slice(&["--search-starts", "1", "--search-evals", "6", "--threads", "2", "--fmu-dir", &fmus]);
    v.extend_from_slice(&["--out", &out]);
    v.extend_from_slice(extra);
    lvfmu(&v)
}

fn json(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("certificate.json")).unwrap_or_else(|e| panic!("{e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"))
}

/// A number of the certificate; null is a non-finite value (serde_json writes ∞ and NaN as null;
/// every metric is ≥ 0, so ∞).
fn num(v: &Value) -> f64 {
    if v.is_null() {
        return f64::INFINITY;
    }
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// Equal up to serde_json's float parsing (not correctly rounded without its `float_roundtrip`
/// feature: a few ulps).
fn same(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-14 * a.abs().max(b.abs())
}

fn verdict(c: &Value, id: &str) -> bool {
    let r = c["requirements"].as_array().unwrap().iter().find(|r| r["id"] == id).unwrap_or_else(|| panic!("no {id}"));
    r["holds"].as_bool().unwrap()
}

/// The fields of certificate.json against runs.csv and an independent design; the verdicts and
/// the exit status recomputed from the rows. Returns the certificate.
fn check_certificate(dir: &Path, o: &Output, samples: usize) -> Value {
    let stderr = String::from_utf8_lossy(&o.stderr);
    let c = json(dir);
    let rows = read_rows(&dir.join("runs.csv"), SPACE_PARAMS.len()).unwrap_or_else(|e| panic!("{e:#}"));
    assert_eq!(rows.len(), 2 * (samples + 16), "{stderr}");
    let dm = num(&c["delta_max_rad"]);
    let x = num(&c["theta_err_max_rad"]);
    assert_eq!(x, THETA_ERR_MAX);
    assert!((dm - 10f64.to_radians()).abs() < 1e-15);
    assert_eq!((num(&c["box"]["G_min"]), num(&c["box"]["tau_a_max"]), num(&c["step"])), (1.13, 2.75, 0.01));
    let bounds = [Interval::new(-x, x), Interval::new(-0.1, 0.1), Interval::new(1.13, 4.05), Interval::new(2.25, 2.75)];
    let mut all: Vec<&Row> = Vec::new();
    for (k, name) in ["constant", "program"].iter().enumerate() {
        let cmd = &c["commands"][k];
        assert_eq!(cmd["name"], *name);
        let mine: Vec<&Row> = rows.iter().filter(|r| r.id.starts_with(&format!("{name}-"))).collect();
        let (s, corners): (Vec<&Row>, Vec<&Row>) = mine.iter().partition(|r| r.id.starts_with(&format!("{name}-s")));
        assert_eq!((s.len(), corners.len()), (samples, 16));
        for r in &s {
            assert!(r.params.iter().zip(&bounds).all(|(p, b)| b.contains(*p)), "{r:?}");
        }
        for r in &corners {
            assert!(r.params.iter().zip(&bounds).all(|(p, b)| *p == b.lo || *p == b.hi), "{r:?}");
        }
        let conv = s.iter().filter(|r| r.converged).count();
        assert_eq!(cmd["samples_converged"].as_u64(), Some(conv as u64));
        assert_eq!(cmd["corners_converged"].as_u64(), Some(corners.iter().filter(|r| r.converged).count() as u64));
        assert!(same(num(&cmd["wilson95_lower"]), wilson95(conv, samples).0));
        let m = mine.iter().map(|r| r.max_abs_delta).fold(0.0, f64::max);
        assert!(same(num(&cmd["max_abs_delta_rad"]), m), "{name}: {} vs {m}", cmd["max_abs_delta_rad"]);
        // Each metric's worst point is at least the worst run of the command, and was re-run
        // on the reference engine.
        let worst = cmd["worst"].as_array().unwrap();
        assert_eq!(worst.len(), 4);
        for (i, w) in worst.iter().enumerate() {
            let metric = w["metric"].as_str().unwrap();
            let rows_max = mine.iter().map(|r| r.metric(i)).fold(0.0, f64::max);
            let fmu = num(&w["fmu"][metric]);
            assert!(fmu >= rows_max || same(fmu, rows_max), "{name} {metric}: {fmu} < {rows_max}");
            assert!(w["reference"]["completed"].is_boolean() && w["reference"]["id"] == w["fmu"]["id"], "{w}");
            assert!(["sample", "corner", "search"].contains(&w["source"].as_str().unwrap()));
        }
        all.extend(mine);
    }
    // R1, R2 from the rows; R3 from the searches; R4 from the worst points.
    let r1 = all.iter().all(|r| r.max_abs_delta <= dm);
    let r2 = all.iter().all(|r| r.converged);
    let searches: Vec<&Value> = c["commands"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|k| k["searches"].as_object().unwrap().values().flat_map(|v| v.as_array().unwrap()))
        .collect();
    // Per command and metric: the 2^4 corners of the box, then the Nelder-Mead searches (from
    // the worst rows and the worst corner).
    let (at_corners, searched): (Vec<&Value>, Vec<&Value>) =
        searches.iter().partition(|f| f["corner"].as_bool().unwrap());
    assert_eq!(at_corners.len(), 2 * 4 * 16);
    assert!(searched.len() >= 2 * 4, "{}", searched.len());
    let r3 = searches.iter().all(|f| f["row"]["converged"].as_bool().unwrap() && num(&f["row"]["max_abs_delta"]) <= dm);
    let agree = |w: &Value| {
        let (f, r) = (&w["fmu"], &w["reference"]);
        let done = f["completed"].as_bool().unwrap();
        f["converged"] == r["converged"]
            && f["completed"] == r["completed"]
            && (!done
                || ["settling_time", "overshoot", "max_abs_delta", "final_error"].iter().all(|m| {
                    let (a, b) = (num(&f[*m]), num(&r[*m]));
                    (a - b).abs() <= 1e-6 * a.abs().max(b.abs()) + if *m == "settling_time" { 0.01 } else { 1e-9 }
                }))
    };
    let r4 = c["commands"].as_array().unwrap().iter().flat_map(|k| k["worst"].as_array().unwrap()).all(agree);
    let (r5, r6, r7, r8, r9) = gnc_rows(dir, &c);
    let expected =
        [("R1", r1), ("R2", r2), ("R3", r3), ("R4", r4), ("R5", r5), ("R6", r6), ("R7", r7), ("R8", r8), ("R9", r9)];
    for (id, holds) in expected {
        assert_eq!(verdict(&c, id), holds, "{id}: {stderr}");
        assert_eq!(stderr.contains(&format!("{id} violated")), !holds, "{id}: {stderr}");
    }
    let passed = expected.iter().all(|e| e.1);
    assert_eq!(c["passed"].as_bool(), Some(passed));
    assert_eq!(o.status.code(), Some(if passed { 0 } else { i32::from(EXIT_VIOLATED) }), "{stderr}");
    assert!(same(num(&c["max_abs_delta_rad"]), all.iter().map(|r| r.max_abs_delta).fold(0.0, f64::max)));
    for f in [
        "certificate.md",
        "figures/max_abs_delta.png",
        "figures/settling_time.png",
        "figures/nichols.png",
        "figures/worst_constant_activity.png",
        "figures/worst_program_overshoot.png",
    ] {
        assert!(std::fs::metadata(dir.join(f)).is_ok_and(|m| m.len() > 1000), "{f}");
    }
    let md = std::fs::read_to_string(dir.join("certificate.md")).unwrap();
    assert!(md.lines().nth(2).is_some_and(|l| l.starts_with("| requirement | verdict")), "verdict table first:\n{md}");
    c
}

/// R5-R9 recomputed from activity.csv, the limits, allowances and margins of the certificate.
fn gnc_rows(dir: &Path, c: &Value) -> (bool, bool, bool, bool, bool) {
    let text = std::fs::read_to_string(dir.join("activity.csv")).unwrap();
    let l = &c["limits"];
    let dm = num(&c["delta_max_deg"]);
    let tail = num(&c["margins"]["tail_reversals"]);
    let (mut r5, mut r6, mut r7, mut r9) = (true, true, true, true);
    let mut n = [0usize; 2];
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 11, "{line}");
        let x = |i: usize| f[i].parse::<f64>().unwrap_or_else(|e| panic!("{line}: {e}"));
        let k = usize::from(f[1].starts_with("program"));
        let allow = num(&c["commands"][k]["rows"]["tracking_allowance_deg"]);
        let active = x(6) <= num(&l["activity_max"]) * dm + allow
            && x(7) <= num(&l["reversals_max"]) + tail
            && x(8) <= num(&l["activity_settled_max"]) * dm + allow
            && x(9) <= num(&l["reversals_settled_max"]) + tail;
        assert!(x(3) >= 0.0 && x(10) <= dm * (1.0 + 1e-12), "{line}");
        if f[2] == "1" {
            n[1] += 1;
            r9 &= active;
        } else {
            n[0] += 1;
            r5 &= x(4) <= num(&l["overshoot_max_deg"]);
            r6 &= x(5) <= num(&l["settling_max_s"]);
            r7 &= active;
        }
    }
    assert_eq!(n[1], 32);
    let m = &c["margins"];
    let gm = |p: &Value| num(&p["gain_margin_up_db"]).min(num(&p["gain_margin_down_db"]));
    let r8 = gm(&m["worst_gain_margin"]) >= num(&l["gain_margin_min_db"])
        && num(&m["worst_phase_margin"]["phase_margin_deg"]) >= num(&l["phase_margin_min_deg"])
        && num(&m["worst_delay_margin"]["delay_margin_steps"]) >= num(&l["delay_margin_min_steps"]);
    // The late corners' convergence and |Δ| (R9's other half) from the certificate's counts.
    let late_ok = c["commands"].as_array().unwrap().iter().all(|k| {
        let lc = &k["rows"]["late_corners"];
        lc["converged"] == lc["of"] && num(&lc["max_abs_delta_deg"]) <= dm
    });
    (r5, r6, r7, r8, r9 && late_ok)
}

#[test]
fn paper_box_certificate_is_computed_from_its_rows() {
    let dir = tmp("paper");
    let o = certify(&dir, &[]);
    let c = check_certificate(&dir, &o, 3);
    // The default passes every row, R5-R9 included.
    assert_eq!(c["passed"].as_bool(), Some(true), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(c["requirements"].as_array().unwrap().len(), 9);
    // The gains: the FMU designed the braking set (the default), read back; lv-reference's
    // design for the same box and step, computed here, is the same.
    let g = &c["gains"];
    assert_eq!((g["mode"].as_str(), g["gain_set"].as_str()), (Some("designed"), Some("braking")));
    assert_eq!(g["fmu"]["gains"].as_i64(), Some(0));
    assert_eq!(g["fmu"]["gain_set"].as_i64(), Some(3));
    assert_eq!(num(&g["fmu"]["h_design"]), 0.01);
    let pd = design_pd(&PdSpecs::case_study(), Interval::new(1.13, 4.05));
    let (bg, bt) = (Interval::new(1.13, 4.05), Interval::new(2.25, 2.75));
    let s = design_braking(pd.kp, pd.kd, bg, bt, 0.01, 10f64.to_radians(), THETA_ERR_MAX);
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs();
    assert!(rel(num(&g["fmu"]["kp"]), pd.kp) && rel(num(&g["fmu"]["kd"]), pd.kd), "{g}");
    assert!(rel(num(&g["fmu"]["kappa_sampled_1"]), s.kappa_1), "{g} vs {}", s.kappa_1);
    assert!(rel(num(&g["fmu"]["rho_sampled"]), s.spectral_radius_z0), "{g}");
    let _ = std::fs::remove_dir_all(dir);
}

/// κ1 = 50 with the memory-less set (issue 26): |Δ| ≤ Δ̄ holds (the command limit), every run
/// converges, but Δc bangs between the limits (total variation of hundreds of degrees): R7 (and
/// R9, one step late) fail and are named, exit 3.
#[test]
fn kappa_50_memoryless_fails_the_activity_row() {
    let dir = tmp("k50");
    let o = certify(&dir, &["--gain-set", "sampled", "--kappa-1", "50"]);
    let c = check_certificate(&dir, &o, 3);
    assert!(verdict(&c, "R1") && !verdict(&c, "R7") && !verdict(&c, "R9"), "{c}");
    assert!(num(&c["commands"][0]["rows"]["max_total_variation_deg"]) > 200.0, "{c}");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("R7 violated") && stderr.contains("R9 violated"), "{stderr}");
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)));
    let _ = std::fs::remove_dir_all(dir);
}

/// The default with bounds tighter than it meets: --overshoot-max 0 (the corners overshoot a
/// little beyond s0), --settling-max 1, --phase-margin-min 60 (measured ≈ 47 deg), --activity-max
/// 1 (a turn needs 4Δ̄) fail R5, R6, R8, R7 and R9, each named; R1-R4 still hold.
#[test]
fn tighter_bounds_fail_their_rows() {
    let dir = tmp("tight");
    let args = ["--overshoot-max", "0", "--settling-max", "1", "--phase-margin-min", "60", "--activity-max", "1"];
    let o = certify(&dir, &args);
    let c = check_certificate(&dir, &o, 3);
    let stderr = String::from_utf8_lossy(&o.stderr);
    for id in ["R5", "R6", "R7", "R8", "R9"] {
        assert!(!verdict(&c, id) && stderr.contains(&format!("{id} violated")), "{id}: {stderr}");
    }
    for id in ["R1", "R2", "R3", "R4"] {
        assert!(verdict(&c, id), "{id}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

/// A manual κ1 = 0.05 (the scheduled set's law, 10 ms, paper's box): the held Δ reaches only
/// κ1/(1 + κ1) ≈ 5 % of v* near z = 0, so the loop is far too slow for the case study's criteria.
/// The certificate fails with exit status 3 and names the violated requirement (R2, checked
/// against the rows above); the command limit still holds |Δ| ≤ Δ̄ (R1). The example,
/// κ1 = 50 with the memory-less set, fails no requirement any more since the command limit:
/// measured in the closing note of issue 18.
#[test]
fn a_bad_manual_gain_fails_and_names_the_violated_requirements() {
    let dir = tmp("bad");
    let o = certify(&dir, &["--gain-set", "scheduled", "--kappa-1", "0.05"]);
    let c = check_certificate(&dir, &o, 3);
    assert_eq!(c["passed"].as_bool(), Some(false));
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)));
    assert!(verdict(&c, "R1") && !verdict(&c, "R2"), "{c}");
    assert_eq!(c["gains"]["mode"].as_str(), Some("manual"));
    assert_eq!(num(&c["gains"]["fmu"]["kappa_sampled_1"]), 0.05);
    assert_eq!(c["gains"]["fmu"]["gains"].as_i64(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("R2 violated") && !stderr.contains("R1 violated"), "{stderr}");
    let _ = std::fs::remove_dir_all(dir);
}

/// Options replaced in the base command line, and the words the refusal must contain.
type Case<'a> = (&'a [(&'a str, &'a str)], &'a [&'a str]);

/// Each refusal exits with an error (1, or clap's 2 for a value it cannot parse) before any
/// run, naming the option or parameter, the value and the allowed range.
#[test]
fn bad_inputs_are_refused_with_the_value_and_the_range() {
    let file = tmp("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let under_file = file.join("out").to_string_lossy().to_string();
    let cases: &[Case] = &[
        (&[("--box", "0.05,4.05,2.25,2.75")], &["G_min", "0.05", "0.1 ≤ G_min ≤ 20"]),
        (&[("--box", "1.13,40,2.25,2.75")], &["G_max", "40", "≤ 20"]),
        (&[("--box", "4,1.13,2.25,2.75")], &["G_min", "G_max = 1.13"]),
        (&[("--box", "1.13,4.05,0.01,2.75")], &["tau_a_min", "0.02 ≤ tau_a_min ≤ 5"]),
        (&[("--box", "1.13,nan,2.25,2.75")], &["G_max", "finite"]),
        (&[("--box", "1.13,4.05,2.25")], &["four comma-separated numbers"]),
        (&[("--step", "0.06")], &["`h` = 0.06", "0.0001 ≤ h ≤ 0.05"]),
        (&[("--step", "0")], &["`h` = 0", "0.0001 ≤ h ≤ 0.05"]),
        (&[("--step", "NaN")], &["--step NaN", "finite"]),
        (&[("--samples", "0")], &["--samples 0", "N >= 1"]),
        (&[("--theta-err-max", "7")], &["--theta-err-max 7", "0 < X <= 2 pi"]),
        (&[("--theta-err-max", "inf")], &["--theta-err-max inf", "0 < X <= 2 pi"]),
        (&[("--delta-max", "2")], &["delta_max", "0 < delta_max < pi/2"]),
        (&[("--kappa-1", "-1")], &["--kappa-1 -1", "K > 0"]),
        (&[("--autopilot", "pd"), ("--kappa-1", "1")], &["--kappa-1", "backstepping"]),
        (&[("--search-evals", "2")], &["--search-evals 2", "at least 5"]),
        (&[("--overshoot-max", "nan")], &["--overshoot-max NaN", "0 <= x <= 360 deg"]),
        (&[("--settling-max", "-1")], &["--settling-max -1", "0 <= x <= 575 s"]),
        (&[("--activity-max", "inf")], &["--activity-max inf", "finite"]),
        (&[("--activity-settled-max", "-0.5")], &["--activity-settled-max -0.5", "x delta_max"]),
        (&[("--gain-margin-min", "100")], &["--gain-margin-min 100", "0 <= x <= 60 dB"]),
        (&[("--phase-margin-min", "200")], &["--phase-margin-min 200", "0 <= x <= 180 deg"]),
        (&[("--delay-margin-min", "NaN")], &["--delay-margin-min NaN", "steps"]),
        (&[("--reversals-max", "-1")], &["--reversals-max -1", "0 <= n <= 1000000"]),
        (&[("--reversals-settled-max", "-3")], &["--reversals-settled-max -3", "0 <= n <= 1000000"]),
        (&[("--out", &under_file)], &["--out", &under_file, "cannot create"]),
    ];
    let fmus = fmus();
    for (replace, want) in cases {
        let out = tmp("refused");
        let out_s = out.to_string_lossy().to_string();
        let mut opts = vec![("--box", PAPER_BOX), ("--step", "0.01"), ("--samples", "2"), ("--theta-err-max", "3")];
        opts.extend([("--fmu-dir", fmus.as_str()), ("--out", out_s.as_str())]);
        for (k, x) in *replace {
            opts.retain(|o| o.0 != *k);
            opts.push((k, x));
        }
        let mut v = vec!["certify"];
        v.extend(opts.iter().flat_map(|(k, x)| [*k, *x]));
        let o = lvfmu(&v);
        let e = String::from_utf8_lossy(&o.stderr);
        // clap's own parse errors exit 2; the values it parses but certify refuses exit 1 (the
        // reversal counts are parsed as signed integers so that a negative one is certify's).
        if replace.iter().any(|(k, _)| k.starts_with("--reversals")) {
            assert_eq!(o.status.code(), Some(1), "{replace:?}: {e}");
        } else {
            assert!(matches!(o.status.code(), Some(1 | 2)), "{replace:?}: {:?} {e}", o.status);
        }
        for w in *want {
            assert!(e.contains(w), "{replace:?}: `{w}` missing from: {e}");
        }
        assert!(!out.join("runs.csv").exists(), "{replace:?} ran");
    }
    let _ = std::fs::remove_file(file);
}

/// A run killed in its Monte Carlo leaves runs.csv with a header and complete rows only.
#[test]
fn a_killed_run_leaves_complete_rows() {
    let dir = tmp("killed");
    let (fmus, out) = (fmus(), dir.to_string_lossy().to_string());
    let args = ["certify", "--box", PAPER_BOX, "--step", "0.01", "--samples", "400", "--theta-err-max", "3"];
    let mut child = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(args)
        .args(["--threads", "2", "--fmu-dir", &fmus, "--out", &out])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start lvfmu: {e}"));
    let csv = dir.join("runs.csv");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |s| s.lines().count()) < 6 {
        assert!(t0.elapsed().as_secs() < 120 && child.try_wait().unwrap().is_none(), "no rows, or finished early");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.ends_with('\n'), "a row cut short");
    let rows = read_rows(&csv, SPACE_PARAMS.len()).unwrap_or_else(|e| panic!("{e:#}"));
    assert!(rows.len() >= 5 && rows.len() < 2 * 416, "{}", rows.len());
    assert!(rows.iter().all(|r| r.id.starts_with("constant-s") && r.params.len() == 4));
    let _ = std::fs::remove_dir_all(dir);
}
