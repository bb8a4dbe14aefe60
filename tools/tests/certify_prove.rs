//! `lvfmu certify --prove`: the default (braking set) on the paper's box at 10 ms proves P1-P3
//! (exit 0, the `proof` section in certificate.json and certificate.md); the scheduled set (its
//! designed κ1 ≈ 360) is refused one step late with a counterexample point of the box whose
//! floating-point spectral radius is > 1 (exit 3, P1-late named on stderr).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;
use common::fmus;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lv_studies::certify::EXIT_VIOLATED;
use serde_json::Value;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lvfmu-certify-prove-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A short certify on the paper's box at 10 ms (2 samples, a minimal search) with `extra`.
fn certify(out: &Path, extra: &[&str]) -> Output {
    let (fmus, out) = (fmus(), out.to_string_lossy().to_string());
    let mut v = vec!["certify", "--box", "1.13,4.05,2.25,2.75", "--step", "0.01", "--samples", "2"];
    v.extend_from_slice(&["--search-starts", "1", "--search-evals", "5", "--threads", "2", "--fmu-dir", &fmus]);
    v.extend_from_slice(&["--out", &out]);
    v.extend_from_slice(extra);
    Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(&v).output().unwrap_or_else(|e| panic!("cannot run lvfmu: {e}"))
}

fn json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("certificate.json")).unwrap()).unwrap()
}

fn property<'a>(proof: &'a Value, id: &str) -> &'a Value {
    proof["properties"].as_array().unwrap().iter().find(|p| p["id"] == id).unwrap_or_else(|| panic!("no {id}"))
}

#[test]
fn default_on_the_paper_box_proves_p1_to_p3() {
    let out = tmp("default");
    let o = certify(&out, &["--prove"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(err.contains("--prove PROVED"), "{err}");
    let c = json(&out);
    let p = &c["proof"];
    assert_eq!(p["proved"], true, "{p}");
    assert_eq!(p["step"], 0.01);
    for id in ["P1-in-step", "P1-late", "P2-gain-in-step", "P2-gain-late", "P2-delay", "P3"] {
        let q = property(p, id);
        assert_eq!(q["status"], "proved", "{q}");
        assert!(q["counterexample"].is_null(), "{q}");
        assert!(q["sub_boxes"].as_u64().unwrap() >= 1 && q["wall_s"].as_f64().unwrap() >= 0.0, "{q}");
    }
    // P1's proven radius bound: < 1, at or above the sampled worst, within 1e-4 of it.
    for id in ["P1-in-step", "P1-late"] {
        let q = property(p, id);
        let (b, s) = (q["radius_bound"].as_f64().unwrap(), q["radius_sampled"].as_f64().unwrap());
        assert!(b < 1.0 && b >= s && b < s + 1e-4, "{q}");
    }
    // The phase margin: stated as not proved, outside the verdict.
    let ph = property(p, "P2-phase");
    assert_eq!(ph["proved"], false);
    assert_eq!(ph["in_verdict"], false);
    assert!(ph["detail"].as_str().unwrap().contains("complex phase parameter"), "{ph}");
    let nc = p["not_covered"].to_string();
    assert!(nc.contains("time-varying G(t)") && nc.contains("P4") && nc.contains("steps other than"), "{nc}");
    // The gains proved are the FMU's: the braking set's linear_gains of the certificate's design.
    assert!(p["law"].as_str().unwrap().starts_with("braking set"), "{p}");
    let md = std::fs::read_to_string(out.join("certificate.md")).unwrap();
    assert!(md.contains("## What is proved (`--prove`)") && md.contains("**PROVED**"), "{md}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn scheduled_set_one_step_late_is_not_proved_with_a_counterexample() {
    let out = tmp("scheduled");
    let o = certify(&out, &["--prove", "--gain-set", "scheduled"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)), "{err}");
    assert!(err.contains("P1-late not proved (counterexample)"), "{err}");
    let c = json(&out);
    let p = &c["proof"];
    assert_eq!(p["proved"], false);
    // In step the scheduled set is what it was designed for: proved.
    assert_eq!(property(p, "P1-in-step")["status"], "proved");
    let late = property(p, "P1-late");
    assert_eq!(late["status"], "counterexample", "{late}");
    let ce = &late["counterexample"];
    let (g, t) = (ce["g"].as_f64().unwrap(), ce["tau_a"].as_f64().unwrap());
    assert!((1.129..=4.051).contains(&g) && (2.249..=2.751).contains(&t), "{ce}");
    assert!(ce["radius_fp"].as_f64().unwrap() > 1.0, "{ce}");
    // Independently: the floating-point radius of the proved K at that point, one step late.
    let k: Vec<f64> = p["k"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let r = lv_reference::design::margins::spectral_radius(g, t, 0.01, [k[0], k[1], k[2]], true);
    assert!(r > 1.0, "{r}");
    // The gain margin in step is below 6 dB (z = 0 margin 1.25): a counterexample with k > 1.25.
    let gm = property(p, "P2-gain-in-step");
    assert_eq!(gm["status"], "counterexample", "{gm}");
    assert!(
        gm["counterexample"]["k"].as_f64().unwrap() > 1.25
            && gm["counterexample"]["radius_fp"].as_f64().unwrap() >= 1.0
    );
    let _ = std::fs::remove_dir_all(&out);
}
