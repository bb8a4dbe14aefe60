#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The backstepping FMU through lv-fmi2's generic glue functions, alone and in a closed loop
//! with the plant FMU.

#[path = "../../../fmu-plant/tests/support/mod.rs"]
mod support;

use lv_backstepping::{documentation_html, model_info, BacksteppingFmu};
use lv_plant::PlantFmu;
use lv_reference::autopilot::{Backstepping, BacksteppingLaw};
use lv_reference::case_study::Gains;
use lv_reference::design::sampled::design_sampled;
use lv_reference::design::Variant;
use lv_reference::guidance::Command;
use lv_reference::plant::{Plant, PlantState};
use lv_reference::sim::simulate_sampled;
use support::*;

type F = Fmu<BacksteppingFmu>;

const KAPPA: [&str; 10] =
    ["kappa_1", "kappa_2", "kappa_3", "kappa_4", "kappa_5", "kappa_6", "kappa_7", "kappa_8", "kappa_9", "kappa_10"];

fn start(n: &str) -> f64 {
    model_info().var_by_name(n).unwrap().start.unwrap()
}

fn sampled_law(g: &Gains) -> BacksteppingLaw {
    let i = &g.kappa.inputs;
    let s = design_sampled(g.pd.kp, g.pd.kd, i.g, i.tau_a, 0.01, 0.8);
    BacksteppingLaw { kappa: s.kappa, ..g.backstepping_law() }
}

#[test]
fn defaults_are_the_designs() {
    let g = Gains::case_study(Variant::Paper);
    for (name, k) in KAPPA.iter().zip(g.kappa.kappa) {
        assert_eq!(start(name), k, "{name}");
    }
    assert!(start("kappa_10") > 1e97, "{}", start("kappa_10"));
    let s = sampled_law(&g);
    assert_eq!(start("kappa_sampled_1"), s.kappa[0]);
    assert!((start("kappa_sampled_1") - 1.45).abs() < 0.01, "{}", start("kappa_sampled_1"));
    assert_eq!((start("kp"), start("kd")), (0.43, 0.99));
    assert_eq!(start("delta_max"), 10f64.to_radians());
    assert_eq!(start("gain_set"), 0.0);
    let d = model_info().var_by_name("gain_set").unwrap().description;
    assert!(d.contains("continuous time") && d.contains("10 ms"), "{d}");
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
    for eq in ["(34)", "(35)", "(47)", "(54)", "(55)"] {
        assert!(h.contains(eq), "{eq}");
    }
}

#[test]
fn law_and_gain_sets() {
    let g = Gains::case_study(Variant::Paper);
    let f = F::new();
    f.init(0.0, None);
    let (th, q, d, tc) = (0.3, -0.02, 0.01, 0.25);
    for (n, x) in [("theta", th), ("q", q), ("delta", d), ("theta_c", tc)] {
        f.set_ok(n, x);
    }
    let s = sampled_law(&g);
    assert_eq!(f.real("delta_c"), s.delta_c(th - tc, q, d));
    assert_eq!(f.real("y"), s.y(th - tc, q, d));
    // The paper κ at a tiny y.
    assert_eq!(f.set_int("gain_set", 1), OK);
    let p = g.backstepping_law();
    for (n, x) in [("theta", 0.0), ("q", 0.0), ("delta", 1e-13), ("theta_c", 0.0)] {
        f.set_ok(n, x);
    }
    let expect = p.delta_c(0.0, 0.0, 1e-13);
    assert!(expect.is_finite() && expect != 0.0);
    assert_eq!(f.real("delta_c"), expect);
    // At |y| ~ 1 κ(y) is huge but finite; far out it overflows: refused with a clear message.
    f.set_ok("theta", 1.0);
    assert!(f.real("delta_c").abs() > 1e90, "{}", f.real("delta_c"));
    f.set_ok("theta", 1e11);
    assert_eq!(f.get("delta_c").0, ERROR);
    f.assert_error(&["delta_c", "not finite", "gain_set = 1", "continuous time"]);
    // Back to the sampled set: fine again.
    assert_eq!(f.set_int("gain_set", 0), OK);
    assert!(f.real("delta_c").is_finite());
    // A step with the paper κ at that point fails (the FMU goes to the error state).
    assert_eq!(f.set_int("gain_set", 1), OK);
    assert_eq!(f.step(0.0, 0.01), ERROR);
    f.assert_error(&["not finite"]);
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    assert_eq!(f.set("kp", 0.0), ERROR);
    f.assert_error(&["kp", "kp > 0"]);
    assert_eq!(f.set("kd", 0.0), ERROR);
    f.assert_error(&["kd", "kd > 0"]);
    assert_eq!(f.set("kappa_3", -1.0), ERROR);
    f.assert_error(&["kappa_3", "[0, +inf]"]);
    assert_eq!(f.set("kappa_sampled_1", 0.0), ERROR);
    f.assert_error(&["kappa_sampled_1", "> 0"]);
    assert_eq!(f.set("delta_max", 0.0), ERROR);
    f.assert_error(&["delta_max", "pi/2"]);
    assert_eq!(f.set_int("gain_set", 2), ERROR);
    f.assert_error(&["gain_set", "[0, 1]"]);
    assert_eq!(f.set("delta", f64::INFINITY), ERROR);
    f.assert_error(&["delta", "not finite"]);
    // All paper κ zero with gain_set = 1: refused at initialization.
    for k in KAPPA {
        f.set_ok(k, 0.0);
    }
    assert_eq!(f.set_int("gain_set", 1), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["kappa_1", "kappa_10", "at least one"]);
}

#[test]
fn state_round_trip() {
    let f = F::new();
    f.init(0.0, None);
    f.set_ok("theta", 0.3);
    assert_eq!(f.step(0.0, 0.01), OK);
    let st = f.get_state();
    let bytes = f.serialize(st);
    let before = f.all_reals();
    f.set_ok("theta", -0.3);
    assert_eq!(f.step(0.01, 0.01), OK);
    assert_eq!(f.set_state(st), OK);
    assert_eq!(f.all_reals(), before);
    f.free_state(st);
    let g = F::new();
    let st = g.deserialize(&bytes);
    assert_eq!(g.set_state(st), OK, "{}", g.last_error());
    assert_eq!(g.all_reals(), before);
    g.free_state(st);
}

#[test]
fn closed_loop_with_the_plant_matches_simulate_sampled() {
    let g = Gains::case_study(Variant::Paper);
    let (tau, theta0, q0, t_end, h) = (2.5, 1.0, 0.1, 40.0, 0.01);
    let command = Command::Constant(0.0);
    let plant = Fmu::<PlantFmu>::new();
    let bs = F::new();
    plant.set_ok("tau_a", tau);
    plant.set_ok("theta0", theta0);
    plant.set_ok("q0", q0);
    plant.init(0.0, Some(t_end));
    bs.init(0.0, Some(t_end));
    let law = sampled_law(&g);
    let ap = Backstepping { law };
    let lp = lv_reference::sim::ClosedLoop { plant: Plant::time_varying(1.15e4, tau), autopilot: &ap, command };
    let x0 = PlantState { theta: theta0, q: q0, ..Default::default() };
    let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
    let mut ai = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
    let reference = simulate_sampled(&lp, &x0, t_end, h, &mut pi, &mut ai);
    assert!(reference.error.is_none());
    let steps = (t_end / h).round() as usize;
    assert_eq!(reference.rows.len(), steps + 1);
    let mut worst: f64 = 0.0;
    let mut max_delta: f64 = 0.0;
    let mut t = 0.0;
    for (k, row) in reference.rows.iter().enumerate() {
        for n in ["theta", "q", "delta"] {
            bs.set_ok(n, plant.real(n));
        }
        bs.set_ok("theta_c", command.theta_c(t));
        let dc = bs.real("delta_c");
        plant.set_ok("delta_c", dc);
        for (i, x) in [plant.real("theta"), plant.real("q"), plant.real("delta"), dc].iter().enumerate() {
            worst = worst.max((x - row[[1, 2, 3, 5][i]]).abs());
        }
        max_delta = max_delta.max(plant.real("delta").abs());
        if k == steps {
            break;
        }
        assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
        assert_eq!(bs.step(t, h), OK, "{}", bs.last_error());
        t = (k + 1) as f64 * h;
    }
    assert!(worst <= 1e-12, "max difference {worst:e}");
    // Converged, deflection within the limit.
    assert!(plant.real("theta").abs() < 1e-3, "{}", plant.real("theta"));
    assert!(max_delta < 10f64.to_radians());
    println!("backstepping (sampled set) + plant vs simulate_sampled: max difference {worst:e}");
}

/// Plant + backstepping FMUs (through the glue, as a master would call them) with the default
/// sampled gain set, Gauss-Seidel at communication step `h`, on one scenario run; returns
/// (|θ − θc| at the end, max over the last 10 % of |θ − θc|, max |Δ|).
fn co_simulate(run: &lv_reference::scenario::Run, t_end: f64, h: f64) -> (f64, f64, f64) {
    let plant = Fmu::<PlantFmu>::new();
    let bs = F::new();
    for (n, x) in lv_plant::parameters_for(&run.plant, &run.x0) {
        plant.set_ok(n, x);
    }
    plant.init(0.0, Some(t_end));
    bs.init(0.0, Some(t_end));
    let steps = (t_end / h).round() as usize;
    let (mut tail, mut max_delta) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    for k in 0..=steps {
        let (theta, q, delta) = (plant.real("theta"), plant.real("q"), plant.real("delta"));
        let err = (theta - run.command.theta_c(t)).abs();
        max_delta = max_delta.max(delta.abs());
        if t >= 0.9 * t_end {
            tail = tail.max(err);
        }
        if k == steps {
            return (err, tail, max_delta);
        }
        bs.set_ok("theta", theta);
        bs.set_ok("q", q);
        bs.set_ok("delta", delta);
        bs.set_ok("theta_c", run.command.theta_c(t));
        plant.set_ok("delta_c", bs.real("delta_c"));
        assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
        assert_eq!(bs.step(t, h), OK, "{}", bs.last_error());
        t = (k + 1) as f64 * h;
    }
    unreachable!()
}

#[test]
fn sampled_gain_set_through_the_fmus_converges_on_every_sample_of_i3_and_i4() {
    // The requirement: h = 10 ms and 1 ms, every sample of I3 (constant G, Θc = 0; 120 s,
    // the sampled set being slower than the paper's κ) and I4 (Eq 56, pitch program, 575 s),
    // τa ∈ [2.25, 2.75] s; the deflection stays inside ±10 deg.
    for &h in &[0.01, 0.001] {
        for (fig, t_end, tol) in [("fig6", 120.0, 1e-3), ("fig7", 575.0, 0.5f64.to_radians())] {
            for run in lv_reference::scenario::runs(fig, 20, 1).unwrap() {
                let (end, tail, max_delta) = co_simulate(&run, t_end, h);
                assert!(tail < tol, "h = {h}, {}: max |θ − θc| over the last 10 % = {tail:e} (end {end:e})", run.id);
                assert!(
                    max_delta < 10f64.to_radians(),
                    "h = {h}, {}: max |Δ| = {} deg",
                    run.id,
                    max_delta.to_degrees()
                );
            }
        }
    }
}
