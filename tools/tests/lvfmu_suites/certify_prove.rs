//! `lvfmu certify --prove`: the default (braking set) on the paper's box at 10 ms proves P1-P3
//! (exit 0, the `proof` section in certificate.json and certificate.md); the scheduled set (its
//! designed κ1 ≈ 360) is refused one step late with a counterexample point of the box whose
//! floating-point spectral radius is > 1 (exit 3, P1-late named on stderr).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::fmus;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lv_cosim::master::{self, CoSimResult, MasterOptions, StepPolicy};
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::guidance::Command as Theta;
use lv_reference::plant::{Plant, PlantState};
use lv_reference::scenario::{self, AutopilotKind};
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
    for id in [
        "P1-in-step",
        "P1-late",
        "P1-tv-in-step",
        "P1-tv-late",
        "P2-gain-in-step",
        "P2-gain-late",
        "P2-delay",
        "P2-phase-in-step",
        "P2-phase-late",
        "P3",
    ] {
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
    // The common Lyapunov matrix covers G(t) at the box's range per second, with a rate < 1.
    for id in ["P1-tv-in-step", "P1-tv-late"] {
        let d = property(p, id)["detail"].as_str().unwrap().to_string();
        assert!(d.contains("|dG/dt| <= ") && d.contains("gamma <"), "{d}");
    }
    let nc = p["not_covered"].to_string();
    assert!(nc.contains("P4") && nc.contains("steps other than") && !nc.contains("phase"), "{nc}");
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
    // No common Lyapunov matrix for a loop that is not even frozen-stable.
    assert_ne!(property(p, "P1-tv-late")["status"], "proved");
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

/// The default's phase margin is about 47 deg on the paper's box (R8): asked for 50 deg, the
/// proof is refused with a point whose floating-point phase margin is below 50 deg (checked
/// again here with `design::margins`), and the gain and stability proofs still pass.
#[test]
fn phase_margin_above_the_default_s_is_refused_with_a_counterexample() {
    let out = tmp("phase50");
    let o = certify(&out, &["--prove", "--phase-margin-min", "50"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)), "{err}");
    assert!(err.contains("P2-phase-in-step not proved (counterexample)"), "{err}");
    let c = json(&out);
    let p = &c["proof"];
    let ph = property(p, "P2-phase-in-step");
    let ce = &ph["counterexample"];
    let (g, t) = (ce["g"].as_f64().unwrap(), ce["tau_a"].as_f64().unwrap());
    let k: Vec<f64> = p["k"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let m = lv_reference::design::margins::margins(g, t, 0.01, [k[0], k[1], k[2]], false);
    assert!(m.phase_margin_deg < 50.0 && m.phase_margin_deg > 30.0, "{m:?}");
    assert_eq!(property(p, "P1-in-step")["status"], "proved");
    assert_eq!(property(p, "P2-gain-in-step")["status"], "proved");
    let _ = std::fs::remove_dir_all(&out);
}

/// Flies lv_plant + the autopilot FMU at the constant (G, τa), Θc = 0, from Θ̃0 = `theta0`, for
/// `t_end` at h = 10 ms (Δc one step late if `late`); every communication point recorded.
fn fly(kind: AutopilotKind, set: GainSet, g: f64, tau: f64, theta0: f64, t_end: f64, late: bool) -> CoSimResult {
    fly_with(kind, set, &Gains::case_study(Variant::Paper), g, tau, theta0, t_end, late)
}

/// [`fly`] with the given (manual) gains.
#[allow(clippy::too_many_arguments)]
fn fly_with(
    kind: AutopilotKind,
    set: GainSet,
    gains: &Gains,
    g: f64,
    tau: f64,
    theta0: f64,
    t_end: f64,
    late: bool,
) -> CoSimResult {
    let fig = if kind == AutopilotKind::Pd { "fig5" } else { "fig6" };
    let mut run = scenario::runs(fig, 1, 1).unwrap().remove(0);
    run.plant = Plant::constant_g(g, tau);
    run.command = Theta::Constant(0.0);
    run.x0 = PlantState { theta: theta0, ..Default::default() };
    run.t_end = t_end;
    let opts = MasterOptions { steps: StepPolicy::Fixed(0.01), output_step: 0.01, gain_set: set };
    let (p, a) = master::fmu_paths(common::fmu_dir(), kind).unwrap();
    let mut m = master::Master::new(&p, &a, &run, gains, &opts).unwrap();
    m.late = late;
    let r = m.run(t_end, &run.convergence, &opts);
    assert!(r.error.is_none(), "{:?}", r.error);
    r
}

/// max |Θ| over the rows with t in [t0, t1].
fn envelope(r: &CoSimResult, t0: f64, t1: f64) -> f64 {
    r.traj.rows.iter().filter(|x| x[0] >= t0 && x[0] <= t1).map(|x| x[1].abs()).fold(0.0, f64::max)
}

/// Non-vacuity through the FMUs: lv_pd on the paper's box straddles its τa boundary kd/kp
/// (≈ 2.29 s): --prove refuses P1 with a counterexample (G, τa), and lv_plant + lv_pd flown
/// there from a small error grows (the linear instability the proof found), while at a τa below
/// the boundary it decays.
#[test]
fn pd_across_its_tau_boundary_is_refused_and_the_counterexample_grows_in_the_fmus() {
    let out = tmp("pd");
    let o = certify(&out, &["--prove", "--autopilot", "pd"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)), "{err}");
    assert!(err.contains("P1-in-step not proved (counterexample)"), "{err}");
    let c = json(&out);
    let p = &c["proof"];
    let k: Vec<f64> = p["k"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let ce = &property(p, "P1-in-step")["counterexample"];
    let (g, t) = (ce["g"].as_f64().unwrap(), ce["tau_a"].as_f64().unwrap());
    // Above the continuous-time boundary kd/kp (sampling moves it by O(h)).
    assert!(t > k[1] / k[0] - 0.05 && t <= 2.751, "{ce} vs kd/kp = {}", k[1] / k[0]);
    let r = fly(AutopilotKind::Pd, GainSet::Sampled, g, t, 0.01, 240.0, false);
    let (early, late) = (envelope(&r, 0.0, 20.0), envelope(&r, 220.0, 240.0));
    eprintln!(
        "lv_pd at the counterexample ({g}, {t}): max |Theta| {early:.3e} rad over 0-20 s, {late:.3e} over 220-240 s"
    );
    assert!(late > 3.0 * early, "no growth: {early} -> {late}");
    let r = fly(AutopilotKind::Pd, GainSet::Sampled, g, 2.0, 0.01, 240.0, false);
    assert!(envelope(&r, 220.0, 240.0) < 0.1 * envelope(&r, 0.0, 20.0), "tau_a = 2 s must decay");
    let _ = std::fs::remove_dir_all(&out);
}

/// The scheduled set's one-step-late counterexample (P1-late, the test above) through the FMUs:
/// with Δc one step late (libcosim's and Ecos's scheme) the limited law chatters at that point —
/// clip(Δc) reverses over and over (one reversal in three steps or more) — and Gauss-Seidel it does not.
#[test]
fn scheduled_late_counterexample_chatters_in_a_late_master() {
    let (g, t) = (2.59, 2.5);
    let late = fly(AutopilotKind::Backstepping, GainSet::Scheduled, g, t, 0.01, 60.0, true);
    let gs = fly(AutopilotKind::Backstepping, GainSet::Scheduled, g, t, 0.01, 60.0, false);
    let (rl, rg) = (late.activity.reversals(), gs.activity.reversals());
    eprintln!(
        "scheduled at ({g}, {t}): reversals late {rl}, Gauss-Seidel {rg}; TV late {:.1} deg, GS {:.1} deg",
        late.activity.total_variation().to_degrees(),
        gs.activity.total_variation().to_degrees()
    );
    assert!(rl > 1000, "late: {rl} reversals in 6000 steps");
    assert!(rg < 50, "Gauss-Seidel: {rg}");
    let (tl, tg) = (late.activity.total_variation(), gs.activity.total_variation());
    assert!(tl > 100.0 * tg, "TV late {tl} rad vs Gauss-Seidel {tg} rad");
}

/// Non-vacuity at the held inner loop's limit: the memory-less set with κ1 = 500 (above
/// coth(h/(2τ̲a)) ≈ 450) is refused in step with a counterexample (G, τa); flown through
/// lv_plant + lv_backstepping there (Gauss-Seidel), its clip(Δc) reverses over and over, while
/// κ1 = 400 at the same point does not.
#[test]
fn memoryless_above_the_held_limit_is_refused_and_chatters_in_the_fmus() {
    let out = tmp("memoryless500");
    let o = certify(&out, &["--prove", "--gain-set", "sampled", "--kappa-1", "500"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(i32::from(EXIT_VIOLATED)), "{err}");
    assert!(err.contains("P1-in-step not proved (counterexample)"), "{err}");
    let c = json(&out);
    let ce = &property(&c["proof"], "P1-in-step")["counterexample"];
    let (g, t) = (ce["g"].as_f64().unwrap(), ce["tau_a"].as_f64().unwrap());
    let mut gains = Gains::case_study(Variant::Paper);
    let fly_k = |gains: &mut Gains, k: f64| {
        gains.sampled.kappa_1 = k;
        gains.sampled.kappa[0] = k;
        fly_with(AutopilotKind::Backstepping, GainSet::Sampled, gains, g, t, 0.01, 60.0, false)
    };
    let hi = fly_k(&mut gains, 500.0);
    let lo = fly_k(&mut gains, 400.0);
    let (rh, rl) = (hi.activity.reversals(), lo.activity.reversals());
    eprintln!("memory-less at ({g}, {t}): reversals kappa_1 = 500: {rh}, 400: {rl}");
    assert!(rh > 1000 && rl < 200, "{rh} vs {rl}");
    let _ = std::fs::remove_dir_all(&out);
}
