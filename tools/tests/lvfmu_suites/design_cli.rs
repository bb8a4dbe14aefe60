//! `lvfmu design` and `lvfmu simulate --box` through the binary.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::{Command, Output};

use serde_json::Value;

fn lvfmu(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run lvfmu {args:?}: {e}"),
    }
}

fn json_of(args: &[&str]) -> Value {
    let o = lvfmu(args);
    assert!(o.status.success(), "lvfmu {args:?}: {}", String::from_utf8_lossy(&o.stderr));
    match serde_json::from_slice(&o.stdout) {
        Ok(v) => v,
        Err(e) => panic!("lvfmu {args:?} printed no JSON: {e}"),
    }
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
}

/// κ1..κ10 as printed in section 5.2 of the paper (typed from the text, not taken from the crate).
const PRINTED: [f64; 10] = [1.99e11, 1.58e21, 7.23e30, 7.71e40, 5.51e50, 2.84e60, 1.17e70, 3.90e79, 8.64e88, 1.08e98];

#[test]
fn paper_kappa_within_one_percent_of_the_printed_values() {
    let doc = json_of(&["design", "--json"]);
    let bs = &doc["backstepping"];
    assert_eq!(bs["variant"], "paper");
    let k = floats(&bs["kappa"]);
    assert_eq!(k.len(), 10, "{bs}");
    let ratios: Vec<f64> = k.iter().zip(PRINTED).map(|(k, p)| k / p).collect();
    assert!(ratios.iter().all(|r| (r - 1.0).abs() < 0.01), "κ / printed = {ratios:?}");
    // Measured: 0.9967 … 1.0035 (the printed κ have three digits, ±0.5 %).
    assert!(ratios.iter().all(|r| (r - 1.0).abs() < 0.0036), "κ / printed = {ratios:?}");
    // The three departures are named with their equations.
    let eqs: Vec<&str> =
        bs["departures"].as_array().into_iter().flatten().filter_map(|d| d["equation"].as_str()).collect();
    assert_eq!(eqs.len(), 3, "{eqs:?}");
    assert!(eqs[0].starts_with("Appendix A") && eqs[1].contains("c*") && eqs[2].contains("ρ°"), "{eqs:?}");
    // The reading reproduces the numbers but breaks Eq 43 (printed discriminants): the output says so.
    let violated: Vec<&str> = bs["proof_violated"].as_array().into_iter().flatten().filter_map(Value::as_str).collect();
    assert_eq!(violated, ["Eq 43"]);
}

/// `--verify` adds Eq 43 proved over the whole half-line ‖z‖ ≥ 0 in intervals, per reading: the
/// `paper` reading refused with a proved counterexample r whose sampled-style margin is negative,
/// `corrected` proved; the text output says both.
#[test]
fn verify_proves_eq43_for_corrected_and_refutes_it_for_paper() {
    let doc = json_of(&["design", "--json", "--verify", "500"]);
    let p = &doc["eq43_proof"];
    assert_eq!(p["paper"]["verdict"], "Counterexample", "{p}");
    assert!(p["paper"]["counterexample_margin"].as_f64().unwrap() < 0.0, "{p}");
    assert!(p["paper"]["counterexample_r"].as_f64().unwrap() > 0.0);
    assert_eq!(p["corrected"]["verdict"], "Proved", "{p}");
    assert!(p["corrected"]["worst_lower"].as_f64().unwrap() > 0.0);
    let o = lvfmu(&["design", "--verify", "500"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Eq 43  FALSE, proved in intervals at ‖z‖ = "), "{text}");
    assert!(text.contains("Eq 43  PROVED for every ‖z‖ >= 0"), "{text}");
}

#[test]
fn text_output_names_the_violated_inequality() {
    let o = lvfmu(&["design"]);
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("Proof obligations of `paper` (20000 samples): VIOLATED Eq 43"), "{out}");
    assert!(out.contains("gmax-cstar") && out.contains("paper-squared"), "{out}");
}

#[test]
fn design_on_a_box() {
    let doc = json_of(&["design", "--json", "--box", "1.5,3.5,0.05,0.15", "--step", "0.001"]);
    // Eq 59 on G_min = 1.5 with ζ̲ = 0.8, ω̲n = 0.7: kp = 0.49/1.5, kd = 1.12/1.5.
    assert!((doc["pd"]["kp"].as_f64().unwrap_or(0.0) - 0.49 / 1.5).abs() < 1e-12, "{}", doc["pd"]);
    assert!((doc["pd"]["kd"].as_f64().unwrap_or(0.0) - 1.12 / 1.5).abs() < 1e-12, "{}", doc["pd"]);
    assert_eq!(doc["step"].as_f64(), Some(0.001));
    assert_eq!(doc["box"]["g"]["lo"].as_f64(), Some(1.5));
    assert_eq!(doc["box"]["tau_a"]["hi"].as_f64(), Some(0.15));
    let k = floats(&doc["backstepping"]["kappa"]);
    assert!(k.len() == 10 && k.iter().all(|x| x.is_finite() && *x > 0.0), "{k:?}");
    // The sampled set is the whole SampledDesign for that box and step.
    let s = &doc["backstepping_sampled"];
    assert_eq!(s["h"].as_f64(), Some(0.001));
    assert!(s["kappa"][0].as_f64().is_some_and(|k1| k1 > 0.0), "{s}");
    assert!(s["spectral_radius_z0"].as_f64().is_some_and(|r| r < 1.0), "{s}");
    // The scheduled set (lv_backstepping's gain_set = 2) for the same box and step: what
    // lv-reference designs from the document's own kp, kd and box.
    let sch = &doc["backstepping_scheduled"];
    assert_eq!((sch["h"].as_f64(), sch["scheduled"].as_bool()), (Some(0.001), Some(true)), "{sch}");
    let (kp, kd) = (doc["pd"]["kp"].as_f64().unwrap_or(0.0), doc["pd"]["kd"].as_f64().unwrap_or(0.0));
    let g = lv_reference::params::Interval { lo: 1.5, hi: 3.5 };
    let tau = lv_reference::params::Interval { lo: 0.05, hi: 0.15 };
    let want = lv_reference::design::sampled::design_scheduled(kp, kd, g, tau, 0.001, 0.8).kappa_1;
    assert_eq!(sch["kappa_1"].as_f64(), Some(want), "{sch}");
    assert!(want > s["kappa_1"].as_f64().unwrap_or(f64::INFINITY), "scheduled κ1 {want} vs {s}");
    // A different box gives different gains (nothing is the case study's by accident).
    let other = json_of(&["design", "--json", "--box", "1.13,4.05,2.25,2.75"]);
    assert_ne!(other["backstepping"]["kappa"], doc["backstepping"]["kappa"]);
    assert_eq!(other["step"].as_f64(), Some(0.01));
}

#[test]
fn bad_boxes_are_refused_naming_the_parameter_and_range() {
    let cases: [(&[&str], &str); 11] = [
        (&["--box", "0,4,1,2"], "`G_min` = 0 is not allowed: expected G_min > 0"),
        (&["--box", "-1,4,1,2"], "`G_min` = -1"),
        (&["--box", "3,2,1,2"], "`G_max` = 2 is not allowed: expected G_max >= G_min = 3"),
        (&["--box", "1,2,3,2"], "`tau_a_max` = 2 is not allowed: expected tau_a_max >= tau_a_min = 3"),
        (&["--box", "1,2,0,2"], "`tau_a_min` = 0 is not allowed: expected tau_a_min > 0"),
        (
            &["--box", "1,2,1,2", "--delta-max", "1.6"],
            "`delta_max` = 1.6 is not allowed: expected 0 < delta_max < pi/2",
        ),
        (&["--box", "1,2,1,2", "--delta-max", "-0.1"], "`delta_max` = -0.1"),
        (&["--box", "1,2,1,2", "--step", "0.06"], "`step` = 0.06 is not allowed: expected 0.0001 s <= step <= 0.05 s"),
        (&["--box", "1,2,1,2", "--step", "0.00005"], "`step` = 0.00005"),
        (&["--box", "1,2,1"], "expected four comma-separated numbers G_min,G_max,tau_a_min,tau_a_max"),
        (&["--box", "1e-3,1e3,0.02,5"], "the κ synthesis overflows on this box"),
    ];
    for (args, msg) in cases {
        let mut a = vec!["design"];
        a.extend_from_slice(args);
        let o = lvfmu(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "lvfmu {a:?} accepted");
        assert!(err.contains(msg), "lvfmu {a:?}: {err}");
    }
    // --step and --delta-max need --box.
    let o = lvfmu(&["design", "--step", "0.01"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--step needs --box"));
    let o = lvfmu(&["design", "--delta-max", "0.1"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("need --box"));
}

#[test]
fn simulate_with_a_box_designs_the_gains_on_it() {
    let dir = std::env::temp_dir().join(format!("lvfmu-box-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let out = dir.join("fig6.csv");
    let out_s = out.to_string_lossy().to_string();
    // The plant is fig6's first sample (G in [1.13, 4.05], τa in [2.25, 2.75]); the box contains it.
    // design_box certifies the default set (the braking set since issue 26): from 190 deg (the
    // default theta_err_max) this box is certified at 10 ms — the scheduled set, the former
    // default, was not at any step (its corner G = 4.5, τa = 3 s settled in 55 s) — and from 2.5 rad.
    let args = |x: &'static str| {
        ["simulate", "--scenario", "fig6", "--box", "1.0,4.5,2.0,3.0", "--sampled", "--step", "0.01", "--out", &out_s]
            .into_iter()
            .map(str::to_string)
            .chain(if x.is_empty() { vec![] } else { vec!["--theta-err-max".to_string(), x.to_string()] })
            .collect::<Vec<_>>()
    };
    let from_190 = lvfmu(&args("").iter().map(String::as_str).collect::<Vec<_>>());
    let e = String::from_utf8_lossy(&from_190.stderr).to_string();
    assert!(from_190.status.success() && e.contains("kp = 0.490000"), "{e}");
    // A step outside the design's domain is refused, naming it.
    let o = lvfmu(&[
        "simulate",
        "--scenario",
        "fig6",
        "--box",
        "1.0,4.5,2.0,3.0",
        "--sampled",
        "--step",
        "0.06",
        "--out",
        &out_s,
    ]);
    let e = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success() && e.contains("`step` = 0.06") && e.contains("0.05 s"), "{e}");
    let o = lvfmu(&args("2.5").iter().map(String::as_str).collect::<Vec<_>>());
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    // Eq 59 on G_min = 1: kp = 0.49, kd = 1.12 (the case study flies 0.43, 0.99).
    assert!(err.contains("kp = 0.490000") && err.contains("kd = 1.120000"), "{err}");
    assert!(err.contains("converged = true"), "{err}");
    let csv = std::fs::read_to_string(&out).unwrap_or_default();
    assert!(csv.starts_with("time,") && csv.lines().count() > 6000, "{} lines", csv.lines().count());
    // A bad box is refused before anything runs; --box with the FMU engine is refused (see the message).
    let o = lvfmu(&["simulate", "--scenario", "fig6", "--box", "1,2,0,2", "--out", &out_s]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("`tau_a_min` = 0"));
    let o = lvfmu(&["simulate", "--scenario", "fig6", "--engine", "fmu", "--box", "1,2,1,2", "--out", &out_s]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--box needs --engine reference"));
    let _ = std::fs::remove_dir_all(&dir);
}
