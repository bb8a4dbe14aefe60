#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The closed-loop FMU through lv-fmi2's generic glue functions: Co-Simulation against the
//! reference's Δ-form loop at any communication step, the FMU state (save, restore, serialize)
//! continuing bit for bit, the designed gains, the refusals.

use lv_fmu_tests::glue::*;
use lv_pitch_loop::{documentation_html, model_info, PitchLoopFmu};
use lv_reference::autopilot::Backstepping;
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;
use lv_reference::guidance::{Command, PitchProgram};
use lv_reference::integrate::{Integrator, Radau5, Tolerances};
use lv_reference::plant::{Plant, PlantState, IQ, ITHETA};
use lv_reference::sim::ClosedLoop;
use std::f64::consts::PI;

type F = Fmu<PitchLoopFmu>;

fn constant_g(f: &F, g: f64, tau: f64) {
    for (n, x) in lv_pitch_loop::parameters_for(&Plant::constant_g(g, tau), &PlantState::default()) {
        f.set_ok(n, x);
    }
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
}

/// The reference's Δ form (ClosedLoop + Backstepping, Radau IIA at rtol 1e-12) at the times `ts`.
fn reference(plant: Plant, command: Command, x0: PlantState, ts: &[f64]) -> Vec<[f64; 5]> {
    let bs = Backstepping { law: Gains::case_study(Variant::Paper).backstepping_law() };
    let lp = ClosedLoop { plant, autopilot: &bs, command };
    let mut r = Radau5::new(Tolerances { rtol: 1e-12, atol: 1e-15, ..Tolerances::default() });
    let mut x = x0.to_array().to_vec();
    let mut t = 0.0;
    ts.iter()
        .map(|&t1| {
            r.advance(&lp, &mut t, &mut x, t1).unwrap();
            [x[0], x[1], x[2], x[3], x[4]]
        })
        .collect()
}

/// The stiff corner (Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13, τa = 2.75 s) at communication
/// steps from 1 ms to 2 s: Θ and Q within 1e-9 rad of the Δ-form reference at every second,
/// |Θ̃(60 s)| < 1e-9 rad.
#[test]
fn co_simulation_matches_the_reference_at_any_step() {
    let ts: Vec<f64> = (1..=60).map(|k| k as f64).collect();
    let x0 = PlantState { theta: PI, q: 0.1, ..PlantState::default() };
    let refs = reference(Plant::constant_g(1.13, 2.75), Command::Constant(0.0), x0, &ts);
    for h in [0.001f64, 0.01, 0.08, 0.5, 2.0] {
        let f = F::new();
        constant_g(&f, 1.13, 2.75);
        f.set_ok("theta0", PI);
        f.set_ok("q0", 0.1);
        f.init(0.0, Some(60.0));
        let mut t = 0.0;
        let mut worst: f64 = 0.0;
        for (k, t1) in ts.iter().enumerate() {
            while t < t1 - 1e-9 {
                let step = h.min(t1 - t);
                assert_eq!(f.step(t, step), OK, "{}", f.last_error());
                t += step;
            }
            worst = worst.max((f.real("theta") - refs[k][ITHETA]).abs()).max((f.real("q") - refs[k][IQ]).abs());
        }
        println!("h = {h} s: max |Θ − Θ_ref|, |Q − Q_ref| = {worst:.2e}, Θ(60 s) = {:.2e}", f.real("theta"));
        assert!(worst < 1e-9, "h = {h}: {worst:e}");
        assert!(f.real("theta").abs() < 1e-9);
        assert!(f.real("delta").abs() < 10f64.to_radians() && f.real("y").is_finite());
    }
}

/// Eq 56 (time-varying G), the pitch program as theta_c with its derivative: the FMU at 10 ms
/// against the Δ-form reference, U and W included.
#[test]
fn co_simulation_tracks_the_pitch_program_like_the_reference() {
    let prog = PitchProgram::default();
    let plant = Plant::time_varying(1.2e4, 2.4);
    let x0 = PlantState { theta: 0.5, q: -0.02, ..PlantState::default() };
    let ts: Vec<f64> = (1..=12).map(|k| k as f64 * 10.0).collect();
    let refs = reference(plant, Command::Program(prog), x0, &ts);
    let f = F::new();
    for (n, x) in lv_pitch_loop::parameters_for(&plant, &x0) {
        f.set_ok(n, x);
    }
    f.set_ok("theta_c", prog.theta_c(0.0));
    f.set_ok("theta_c_dot", prog.theta_c_dot(0.0));
    f.init(0.0, Some(120.0));
    let h = 0.01;
    let mut k = 0usize;
    let mut worst = [0.0f64; 3];
    for (j, t1) in ts.iter().enumerate() {
        while (k as f64) * h < t1 - 1e-9 {
            let t = k as f64 * h;
            f.set_ok("theta_c", prog.theta_c(t));
            f.set_ok("theta_c_dot", prog.theta_c_dot(t));
            assert_eq!(f.step(t, h), OK, "{}", f.last_error());
            k += 1;
        }
        worst[0] = worst[0].max((f.real("theta") - refs[j][ITHETA]).abs());
        worst[1] = worst[1].max((f.real("u") - refs[j][0]).abs());
        worst[2] = worst[2].max((f.real("w") - refs[j][1]).abs());
    }
    println!(
        "pitch program, Eq 56, h = 10 ms: max |ΔΘ| {:.2e} rad, |ΔU| {:.2e}, |ΔW| {:.2e} m/s",
        worst[0], worst[1], worst[2]
    );
    // Over a step the FMU extrapolates Θc linearly; the program's curvature (≤ 1e-6 rad/s²)
    // gives ≤ 1e-11 rad per step.
    assert!(worst[0] < 1e-8 && worst[1] < 1e-6 && worst[2] < 1e-6, "{worst:?}");
}

/// A state saved at 20 s (and serialized, restored in a fresh instance) continues bit for bit.
#[test]
fn fmu_state_continues_bit_for_bit() {
    let f = F::new();
    constant_g(&f, 2.0, 2.5);
    f.set_ok("theta0", -2.0);
    f.init(0.0, Some(60.0));
    let h = 0.05;
    let n = 400;
    for k in 0..n {
        assert_eq!(f.step(k as f64 * h, h), OK);
    }
    let s = f.get_state();
    let bytes = f.serialize(s);
    let run = |f: &F| -> Vec<Vec<u64>> {
        (n..2 * n)
            .map(|k| {
                assert_eq!(f.step(k as f64 * h, h), OK, "{}", f.last_error());
                f.all_reals()
            })
            .collect()
    };
    let first = run(&f);
    assert_eq!(f.set_state(s), OK);
    assert_eq!(run(&f), first);
    f.free_state(s);
    let g = F::new();
    constant_g(&g, 2.0, 2.5);
    g.set_ok("theta0", -2.0);
    g.init(0.0, Some(60.0));
    let s2 = g.deserialize(&bytes);
    assert_eq!(g.set_state(s2), OK);
    assert_eq!(run(&g), first);
    g.free_state(s2);
}

/// gains = 0 designs kp, kd (Eq 59 exact) and κ (Appendices A-D) on the box; refusals name the
/// parameter.
#[test]
fn designed_gains_and_refusals() {
    let f = F::new();
    assert_eq!(f.set_int("gains", 0), OK);
    f.init(0.0, Some(60.0));
    assert!((f.real("kp") - 0.7f64.powi(2) / 1.13).abs() < 1e-12, "{}", f.real("kp"));
    let k1 = f.real("kappa_1");
    let paper = Gains::case_study(Variant::Paper).kappa.kappa[0];
    assert!(k1 > 0.0 && k1 != paper && (k1 / paper - 1.0).abs() < 0.5, "{k1} vs {paper}");

    let f = F::new();
    assert_ne!(f.set("tau_a", 0.0), OK);
    assert!(f.last_error().contains("tau_a > 0 s"), "{}", f.last_error());
    let f = F::new();
    assert_eq!(f.set_int("gains", 0), OK);
    f.set_ok("G_min", 3.0);
    f.set_ok("G_max", 2.0);
    assert_eq!(f.setup(0.0, Some(60.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_ne!(f.exit_init(), OK);
    assert!(f.last_error().contains("G_min") && f.last_error().contains("G_max"), "{}", f.last_error());
    let f = F::new();
    for i in 1..=10 {
        f.set_ok(&format!("kappa_manual_{i}"), 0.0);
    }
    assert_eq!(f.setup(0.0, Some(60.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_ne!(f.exit_init(), OK);
    assert!(f.last_error().contains("kappa_manual_1"), "{}", f.last_error());
}
