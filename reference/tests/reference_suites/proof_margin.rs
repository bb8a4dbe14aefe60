//! `proof::margin` and `proof::lemma` on the paper's box (G ∈ [1.13, 4.05] s⁻², τa ∈ [2.25, 2.75] s,
//! h = 10 ms): the braking set's gain margin ±6 dB proved (in step and one step late), its delay
//! margin ≥ one step proved; the scheduled set κ1 = 360 in step (gain margin 1.25 < 2 at z = 0)
//! refused with a counterexample (G, τa, k) whose floating-point radius is ≥ 1; the deflection
//! lemma's 0 ≤ a ≤ 1 proved.

use lv_reference::design::braking::linear_gains;
use lv_reference::design::margins;
use lv_reference::proof::interval::{next_down, next_up, Iv};
use lv_reference::proof::lemma::prove_deflection_lemma;
use lv_reference::proof::margin::{prove_gain_margin, prove_one_step_delay, GainProof, GAIN_6DB};
use lv_reference::proof::schur::{Limits, LoopSpec, ParamBox, Verdict};

const KP: f64 = 0.4336283185840708;
const KD: f64 = 0.9911504424778761;
const H: f64 = 0.01;

fn paper_box() -> ParamBox {
    ParamBox { g: Iv { lo: next_down(1.13), hi: next_up(4.05) }, tau: Iv { lo: next_down(2.25), hi: next_up(2.75) } }
}

fn report(name: &str, p: &GainProof) {
    println!(
        "{name}: {:?} sub-boxes {} proved {} depth {} wall {:.3} s; decisive {:?}; counterexample {:?}",
        p.verdict,
        p.sub_boxes,
        p.proved_boxes,
        p.max_depth,
        p.wall_s,
        p.decisive(),
        p.counterexample
    );
}

#[allow(clippy::panic)]
fn gain(name: &str, k: [f64; 3], late: bool) -> GainProof {
    let spec = LoopSpec { k: k.map(Iv::point), h: H, late };
    let p = prove_gain_margin(&paper_box(), &spec, GAIN_6DB, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    report(name, &p);
    p
}

#[test]
fn braking_set_gain_margin_6db_is_proved() {
    let k = linear_gains(KP, KD, 10.0);
    assert_eq!(gain("braking in step", k, false).verdict, Verdict::Proved);
    assert_eq!(gain("braking late", k, true).verdict, Verdict::Proved);
}

#[test]
fn scheduled_set_gain_margin_below_6db_is_not_proved() {
    let k = [360.0 * KP, 360.0 * KD, 360.0];
    let p = gain("scheduled 360 in step", k, false);
    assert_eq!(p.verdict, Verdict::Counterexample);
    let c = p.counterexample.unwrap_or_else(|| panic!("no counterexample"));
    assert!(paper_box().g.contains(c.g) && paper_box().tau.contains(c.tau_a) && GAIN_6DB.contains(c.k));
    assert!(c.radius_fp >= 1.0, "{c:?}");
    assert!(c.k > 1.25, "{c:?}");
    // Independently: K scaled by 2 at the counterexample's (G, τa).
    assert!(margins::spectral_radius(c.g, c.tau_a, H, k.map(|x| x * 2.0), false) > 1.0);
    // On [1/2, 1.2] (below its z = 0 margin 1.25) it is proved.
    let spec = LoopSpec { k: k.map(Iv::point), h: H, late: false };
    let p = prove_gain_margin(&paper_box(), &spec, Iv { lo: 0.5, hi: 1.2 }, &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"));
    report("scheduled 360 in step, k in [0.5, 1.2]", &p);
    assert_eq!(p.verdict, Verdict::Proved);
}

#[test]
fn delay_margin_one_step_is_the_late_schur_proof() {
    let spec = LoopSpec { k: linear_gains(KP, KD, 10.0).map(Iv::point), h: H, late: false };
    let p = prove_one_step_delay(&paper_box(), &spec, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.verdict, Verdict::Proved);
    let s = LoopSpec { k: [360.0 * KP, 360.0 * KD, 360.0].map(Iv::point), h: H, late: false };
    let p = prove_one_step_delay(&paper_box(), &s, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(p.verdict, Verdict::Counterexample);
}

#[test]
fn deflection_lemma_is_proved_on_the_box() {
    let d = 10f64.to_radians();
    let p = prove_deflection_lemma(paper_box().tau, H, d).unwrap_or_else(|e| panic!("{e}"));
    println!("{p:?}");
    assert!(p.proved);
    // a = e^(−h/τa) ∈ [e^(−0.01/2.25), e^(−0.01/2.75)], strictly inside (0, 1).
    assert!(p.a_lo > 0.99 && p.a_lo <= (-H / 2.25f64).exp() && p.a_hi >= (-H / 2.75f64).exp() && p.a_hi < 1.0);
    assert!(p.a_within_hi == 1.0 && p.a_within_lo == p.a_lo);
    assert_eq!(p.bound_rad, d);
    // Intervals alone (the dependency lost) cannot give Δ̄.
    assert!(p.naive_bound_rad > d);
    // A τa box at or below 0 is refused.
    assert!(prove_deflection_lemma(Iv { lo: 0.0, hi: 1.0 }, H, d).is_err());
}
