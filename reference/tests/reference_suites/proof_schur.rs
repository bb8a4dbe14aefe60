//! `proof::schur` on the paper's box (G ∈ [1.13, 4.05] s⁻², τa ∈ [2.25, 2.75] s, h = 10 ms):
//! the braking set (the default) is proved Schur stable with Δc in its step and one step late,
//! with a proven spectral-radius bound < 1; the non-vacuity cases — the scheduled set one step
//! late, the memory-less set above the held loop's limit — are not proved and give a
//! counterexample point whose floating-point spectral radius is > 1.

use lv_reference::design::margins;
use lv_reference::proof::interval::{next_down, next_up, Iv};
use lv_reference::proof::schur::{
    box_conditions, conditions, prove_radius_bound, prove_schur, Counterexample, Limits, LoopSpec, ParamBox,
    SchurProof, Verdict,
};
use lv_reference::rng::Sampler;

/// Eq 59.
const KP: f64 = 0.4336283185840708;
const KD: f64 = 0.9911504424778761;
const H: f64 = 0.01;

fn paper_box() -> ParamBox {
    // One ulp outward: the decimal box, not just the floats nearest its ends.
    ParamBox { g: Iv { lo: next_down(1.13), hi: next_up(4.05) }, tau: Iv { lo: next_down(2.25), hi: next_up(2.75) } }
}

/// The braking set at z = 0, K = [(1 + κ1)·kp, (1 + κ1)·kd, κ1], enclosed (the products are the
/// exact reals, not their float roundings).
fn braking(kappa_1: f64) -> [Iv; 3] {
    let one_k = Iv::ONE + Iv::point(kappa_1);
    [one_k * Iv::point(KP), one_k * Iv::point(KD), Iv::point(kappa_1)]
}

/// Memory-less and scheduled sets at z = 0: K = κ1·[kp, kd, 1].
fn scaled(kappa_1: f64) -> [Iv; 3] {
    let k = Iv::point(kappa_1);
    [k * Iv::point(KP), k * Iv::point(KD), k]
}

#[test]
fn criterion_agrees_with_eigenvalues_at_points() {
    // At points, proved / counterexample must agree with the floating-point radius wherever that
    // is not within 1e-9 of 1.
    let b = paper_box();
    for &(k, late) in &[
        (braking(10.0), false),
        (braking(10.0), true),
        (scaled(360.0), true),
        (scaled(500.0), false),
        (scaled(50.0), false),
    ] {
        for i in 0..=8 {
            for j in 0..=8 {
                let g = b.g.lo + (b.g.hi - b.g.lo) * i as f64 / 8.0;
                let t = b.tau.lo + (b.tau.hi - b.tau.lo) * j as f64 / 8.0;
                let spec = LoopSpec { k, h: H, late };
                let p = ParamBox { g: Iv::point(g), tau: Iv::point(t) };
                let r = margins::spectral_radius(g, t, H, k.map(|x| x.mid()), late);
                let c = box_conditions(&p, &spec, 1.0).unwrap_or_else(|e| panic!("{e}"));
                let stable = c.iter().all(|c| c.enclosure.is_pos());
                let unstable = c.iter().any(|c| c.enclosure.is_nonpos());
                if r < 1.0 - 1e-9 {
                    assert!(stable, "{g} {t} {late} r = {r}: {c:?}");
                } else if r > 1.0 + 1e-9 {
                    assert!(unstable, "{g} {t} {late} r = {r}: {c:?}");
                }
            }
        }
    }
    // A polynomial with known roots: q(w) = (w + 0.5)(w + 1.5)(w − 0.2), z = 0.5, −0.5, 1.2.
    let q2 = [Iv::point(-0.15), Iv::point(0.75 - 0.4), Iv::point(2.0 - 0.2), Iv::ONE];
    assert!(conditions(&q2).iter().any(|c| c.enclosure.is_nonpos()));
    // (w + 0.5)(w + 1.5)(w + 0.2): z = 0.5, −0.5, 0.8 — stable.
    let q3 = [Iv::point(0.15), Iv::point(0.75 + 0.4), Iv::point(2.2), Iv::ONE];
    assert!(conditions(&q3).iter().all(|c| c.enclosure.is_pos()));
}

/// The disc of radius ρ < 1 at points: proved iff the floating-point radius is below ρ (away
/// from it by 1e-9).
#[test]
fn scaled_criterion_agrees_with_eigenvalues_at_points() {
    let b = paper_box();
    for late in [false, true] {
        let spec = LoopSpec { k: braking(10.0), h: H, late };
        for rho in [0.99, 0.995, 0.99505, 0.9951, 0.99512, 0.996] {
            for i in 0..=6 {
                for j in 0..=6 {
                    let g = b.g.lo + (b.g.hi - b.g.lo) * i as f64 / 6.0;
                    let t = b.tau.lo + (b.tau.hi - b.tau.lo) * j as f64 / 6.0;
                    let p = ParamBox { g: Iv::point(g), tau: Iv::point(t) };
                    let r = margins::spectral_radius(g, t, H, spec.k.map(|x| x.mid()), late);
                    let c = box_conditions(&p, &spec, rho).unwrap_or_else(|e| panic!("{e}"));
                    if r < rho - 1e-9 {
                        assert!(c.iter().all(|c| c.enclosure.is_pos()), "{g} {t} {rho} r = {r}");
                    } else if r > rho + 1e-9 {
                        assert!(c.iter().any(|c| c.enclosure.is_nonpos()), "{g} {t} {rho} r = {r}");
                    }
                }
            }
        }
    }
}

/// The enclosure over a sub-box meets the (rigorous) enclosure at every point inside it — both
/// hold the true value.
#[test]
fn sub_box_conditions_enclose_the_point_values() {
    let mut s = Sampler::new(34);
    let b = ParamBox { g: Iv { lo: 1.13, hi: 2.0 }, tau: Iv { lo: 2.25, hi: 2.5 } };
    for (k, late, rho) in [(braking(10.0), false, 1.0), (braking(10.0), true, 0.9952), (scaled(360.0), true, 1.0)] {
        let spec = LoopSpec { k, h: H, late };
        let whole = box_conditions(&b, &spec, rho).unwrap_or_else(|e| panic!("{e}"));
        for _ in 0..500 {
            let (g, t) = (b.g.lo + (b.g.hi - b.g.lo) * s.uniform(), b.tau.lo + (b.tau.hi - b.tau.lo) * s.uniform());
            let at = box_conditions(&ParamBox { g: Iv::point(g), tau: Iv::point(t) }, &spec, rho)
                .unwrap_or_else(|e| panic!("{e}"));
            for (w, p) in whole.iter().zip(&at) {
                assert!(
                    p.enclosure.lo <= w.enclosure.hi && w.enclosure.lo <= p.enclosure.hi,
                    "{}: {} vs {}",
                    w.name,
                    w.enclosure,
                    p.enclosure
                );
            }
        }
    }
}

fn report(name: &str, p: &SchurProof) {
    println!(
        "{name}: {:?} rho {} sub-boxes {} proved {} depth {} wall {:.3} s; decisive {:?}; counterexample {:?}",
        p.verdict,
        p.rho,
        p.sub_boxes,
        p.proved_boxes,
        p.max_depth,
        p.wall_s,
        p.decisive(),
        p.counterexample
    );
}

#[test]
fn braking_set_is_proved_schur_stable_in_step_and_one_step_late() {
    for late in [false, true] {
        let spec = LoopSpec { k: braking(10.0), h: H, late };
        let p = prove_schur(&paper_box(), &spec, 1.0, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
        report(if late { "braking late" } else { "braking in step" }, &p);
        assert_eq!(p.verdict, Verdict::Proved);
        let r = prove_radius_bound(&paper_box(), &spec, &Limits { max_boxes: 200_000, ..Limits::default() }, 21, 10)
            .unwrap_or_else(|e| panic!("{e}"));
        println!(
            "  radius bound {:?} (sampled {} at {:?}), {:.2} s: {:?}",
            r.bound, r.sampled, r.sampled_at, r.wall_s, r.attempts
        );
        if let Some(p) = &r.proof {
            report("  at the bound", p);
        }
        let bound = r.bound.unwrap_or(f64::INFINITY);
        assert!(bound < 1.0 && bound >= r.sampled && bound < r.sampled + 1e-4, "{r:?}");
        // Below the sampled worst nothing is proved: a counterexample (radius ≥ ρ there).
        let below = r.sampled - 1e-5;
        let p = prove_schur(&paper_box(), &spec, below, &Limits::default()).unwrap_or_else(|e| panic!("{e}"));
        report("  below the sampled worst", &p);
        assert_eq!(p.verdict, Verdict::Counterexample);
        assert!(p.counterexample.is_some_and(|c| c.radius_fp > below));
    }
}

/// Schur stability on the paper's box (ρ = 1), reported (test helper: panics on a refusal).
#[allow(clippy::panic)]
fn schur(name: &str, k: [Iv; 3], late: bool) -> SchurProof {
    let p = prove_schur(&paper_box(), &LoopSpec { k, h: H, late }, 1.0, &Limits::default())
        .unwrap_or_else(|e| panic!("{e}"));
    report(name, &p);
    p
}

/// The counterexample of a proof that must have one: a box point, floating-point radius > 1.
#[allow(clippy::panic)]
fn unstable_point(p: &SchurProof) -> Counterexample {
    assert_eq!(p.verdict, Verdict::Counterexample);
    let c = p.counterexample.unwrap_or_else(|| panic!("no counterexample"));
    assert!(c.radius_fp > 1.0, "{c:?}");
    assert!(paper_box().g.contains(c.g) && paper_box().tau.contains(c.tau_a));
    c
}

#[test]
fn scheduled_set_one_step_late_is_not_proved() {
    let c = unstable_point(&schur("scheduled 360 late", scaled(360.0), true));
    // The inner loop z² − a·z + (1 − a)·κ1: its root product there and at τ̲a (≈ 1.6).
    let product = |tau: f64| -(-H / tau).exp_m1() * 360.0;
    println!(
        "  root product (1 - a) kappa_1: {:.3} at the counterexample, {:.3} at tau_a = 2.25",
        product(c.tau_a),
        product(2.25)
    );
    assert!((c.radius_fp.powi(2) - product(c.tau_a)).abs() < 0.1 && (product(2.25) - 1.6).abs() < 0.01);
    // Stable with Δc in its step (what the scheduled set was designed for): proved.
    assert_eq!(schur("scheduled 360 in step", scaled(360.0), false).verdict, Verdict::Proved);
}

#[test]
fn memoryless_set_above_the_held_limit_is_not_proved() {
    unstable_point(&schur("memory-less 500 in step", scaled(500.0), false));
    // κ1 = 50 is stable at the equilibrium: proved.
    assert_eq!(schur("memory-less 50 in step", scaled(50.0), false).verdict, Verdict::Proved);
    // The held inner loop's limit coth(h/(2τ̲a)) ≈ 450 at 10 ms, τ̲a = 2.25 s, on either side.
    let limit = 1.0 / (H / (2.0 * 2.25)).tanh();
    assert!((limit - 450.0).abs() < 1.0, "{limit}");
    assert_eq!(schur("memory-less 440 in step", scaled(440.0), false).verdict, Verdict::Proved);
    unstable_point(&schur("memory-less 460 in step", scaled(460.0), false));
}
