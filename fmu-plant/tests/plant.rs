#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The plant FMU through lv-fmi2's generic glue functions.

use lv_fmu_core::Model;
use lv_fmu_tests::glue::*;
use lv_plant::{documentation_html, model_info, PlantFmu};
use lv_reference::integrate::{Integrator, Rk4};
use lv_reference::params::VehicleData;
use lv_reference::plant::{Plant, PlantState, N_PLANT};
use lv_reference::sim::HeldPlant;

type F = Fmu<PlantFmu>;

fn start(name: &str) -> f64 {
    model_info().var_by_name(name).unwrap().start.unwrap()
}

#[test]
fn defaults_are_the_case_study_data() {
    let v = VehicleData::case_study();
    for (name, x) in [
        ("lc0", v.lc0),
        ("lc_rate", v.lc_rate),
        ("I0", v.i0),
        ("I_rate", v.i_rate),
        ("m0", v.m0),
        ("m_rate", v.m_rate),
        ("thrust", 1.15e4),
        ("delta_max", 10f64.to_radians()),
        ("tau_a", 2.5),
        ("g", v.g),
        ("theta0", 0.0),
        ("q0", 0.0),
        ("delta0", 0.0),
        ("u0", 0.0),
        ("w0", 0.0),
        ("delta_c", 0.0),
    ] {
        assert_eq!(start(name), x, "{name}");
    }
    // The glue starts from them too.
    let f = F::new();
    f.init(0.0, Some(575.0));
    assert_eq!(f.real("G"), 1.25);
    assert_eq!(f.real("mass"), 4700.0);
    assert_eq!(f.real("tau_a"), 2.5);
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
}

#[test]
fn documentation_is_generated_from_the_table() {
    let h = documentation_html();
    assert!(h.starts_with("<!DOCTYPE html>") && h.ends_with("</html>\n"));
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
    for eq in ["(1)", "(2)", "(3)", "(4)", "(5)", "(6)", "(56)"] {
        assert!(h.contains(eq), "{eq}");
    }
}

/// Reads the five states back from the outputs (Δ = 0 when tau_a = 0, as the FMU stores it).
fn states(f: &F, tau: f64) -> [f64; N_PLANT] {
    let d = if tau > 0.0 { f.real("delta") } else { 0.0 };
    [f.real("u"), f.real("w"), f.real("q"), f.real("theta"), d]
}

/// RK4 with 1 µs steps: a reference for one held step (local error ~1e-24 rad).
fn reference_step(p: Plant, dc: f64, t: f64, h: f64, x: &mut [f64; N_PLANT]) {
    let held = HeldPlant { plant: p, delta_c: dc };
    let mut rk = Rk4::new(1e-5);
    let mut tt = t;
    rk.advance(&held, &mut tt, x, t + h).unwrap();
}

#[test]
fn error_per_10ms_step_is_below_1e_9_rad() {
    for tau in [2.5, 0.3, 0.0] {
        let f = F::new();
        f.set_ok("tau_a", tau);
        f.set_ok("theta0", 0.2);
        f.set_ok("q0", -0.05);
        f.set_ok("u0", 150.0);
        f.set_ok("delta0", 0.02);
        f.init(0.0, Some(575.0));
        let p = Plant::time_varying(1.15e4, tau);
        let h = 0.01;
        let mut worst: f64 = 0.0;
        for k in 0..300 {
            let t = k as f64 * h;
            // A command that changes every step, saturating part of the time.
            let dc = 0.3 * (0.7 * t).sin() + 0.01 * (k % 3) as f64;
            f.set_ok("delta_c", dc);
            let mut x = states(&f, tau);
            assert_eq!(f.step(t, h), OK, "{}", f.last_error());
            reference_step(p, dc, t, h, &mut x);
            let y = states(&f, tau);
            worst = worst.max((y[3] - x[3]).abs()).max((y[2] - x[2]).abs());
        }
        assert!(worst <= 1e-9, "tau_a = {tau}: worst local error {worst:e}");
        println!("tau_a = {tau}: worst error per 10 ms step (theta, q) = {worst:e}");
    }
}

#[test]
fn accuracy_does_not_depend_on_the_master_step() {
    // Constant command: the exact solution does not depend on the communication grid.
    let t_end = 20.0;
    let dc = 0.05;
    let tau = 2.5;
    let p = Plant::time_varying(1.15e4, tau);
    let mut x_ref = PlantState { theta: 0.3, q: 0.01, u: 100.0, ..Default::default() }.to_array();
    reference_step(p, dc, 0.0, t_end, &mut x_ref);
    for h in [0.001, 0.01, 0.1, 1.0, 5.0, 20.0] {
        let f = F::new();
        f.set_ok("theta0", 0.3);
        f.set_ok("q0", 0.01);
        f.set_ok("u0", 100.0);
        f.set_ok("delta_c", dc);
        f.init(0.0, Some(t_end));
        let n = (t_end / h).round() as usize;
        let mut t = 0.0;
        for _ in 0..n {
            assert_eq!(f.step(t, h), OK, "{}", f.last_error());
            t += h;
        }
        let e = (f.real("theta") - x_ref[3]).abs();
        let eq = (f.real("q") - x_ref[2]).abs();
        assert!(e <= 1e-9 && eq <= 1e-9, "h = {h}: theta error {e:e}, q error {eq:e}");
        println!("h = {h}: |theta - ref| = {e:e} after {t_end} s");
    }
}

#[test]
fn ideal_actuator_is_a_declared_feedthrough() {
    let deps = model_info().outputs_depend_on;
    let dc = F::vr("delta_c");
    for (name, feed) in [
        ("theta", false),
        ("q", false),
        ("delta", true),
        ("delta_sat", true),
        ("u", false),
        ("w", false),
        ("G", false),
        ("mass", false),
    ] {
        let d = deps.iter().find(|(o, _)| *o == F::vr(name)).unwrap().1;
        assert_eq!(d.contains(&dc), feed, "{name}");
        // Besides delta_c, only continuous states (Model Exchange knowns).
        assert!(d.iter().all(|k| *k == dc || model_info().is_state(*k)), "{name}: {d:?}");
    }
    let f = F::new();
    f.set_ok("tau_a", 0.0);
    f.set_ok("delta0", 0.07); // ignored with the ideal actuator
    f.init(0.0, None);
    assert_eq!(f.real("delta"), 0.0);
    f.set_ok("delta_c", 0.05);
    assert_eq!(f.real("delta"), 0.05);
    assert_eq!(f.real("delta_sat"), 0.05);
    f.set_ok("delta_c", -0.5);
    assert_eq!(f.real("delta"), -0.5);
    assert_eq!(f.real("delta_sat"), -10f64.to_radians());
    assert_eq!(f.step(0.0, 0.01), OK);
    assert!(f.real("q") < 0.0);
    // With an actuator lag, setting delta_c does not move delta.
    let f = F::new();
    f.set_ok("delta0", 0.07);
    f.init(0.0, None);
    assert_eq!(f.real("delta"), 0.07);
    f.set_ok("delta_c", 0.5);
    assert_eq!(f.real("delta"), 0.07);
    assert_eq!(f.real("delta_sat"), 0.07);
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    assert_eq!(f.set("tau_a", -1.0), ERROR);
    f.assert_error(&["tau_a", "[0, +inf]"]);
    assert_eq!(f.set("delta_max", 0.0), ERROR);
    f.assert_error(&["delta_max", "0 < delta_max < pi/2"]);
    assert_eq!(f.set("delta_max", std::f64::consts::FRAC_PI_2), ERROR);
    f.assert_error(&["delta_max", "pi/2"]);
    assert_eq!(f.set("delta_max", 2.0), ERROR);
    f.assert_error(&["delta_max", "outside its range"]);
    assert_eq!(f.set("thrust", 0.0), ERROR);
    f.assert_error(&["thrust", "thrust > 0 N"]);
    assert_eq!(f.set("thrust", f64::INFINITY), ERROR);
    f.assert_error(&["thrust", "not finite"]);
    assert_eq!(f.set("I0", 0.0), ERROR);
    f.assert_error(&["I0", "I0 > 0"]);
    assert_eq!(f.set("m0", -5.0), ERROR);
    f.assert_error(&["m0"]);
    assert_eq!(f.set("lc0", 0.0), ERROR);
    f.assert_error(&["lc0"]);
    assert_eq!(f.set("delta_c", f64::NAN), ERROR);
    f.assert_error(&["delta_c", "not finite"]);
    assert_eq!(f.set("delta_c", 2e6), ERROR);
    f.assert_error(&["delta_c", "|delta_c| <= 1e6 rad (parameter delta_c_max"]);
    assert_eq!(f.set("delta_c_max", 0.0), ERROR);
    f.assert_error(&["delta_c_max", "delta_c_max > 0 rad"]);
    assert_eq!(f.set("g", -9.8), ERROR);
    f.assert_error(&["\"g\""]);
    // Nothing was stored: the defaults still initialize.
    f.init(0.0, Some(575.0));
    assert_eq!(f.real("tau_a"), 2.5);
    // delta_c_max raised (a Model Exchange master with the paper's κ): a huge finite command passes.
    let g = F::new();
    g.set_ok("delta_c_max", f64::MAX);
    g.set_ok("delta_c", -1e300);
    assert_eq!(g.set("delta_c", f64::INFINITY), ERROR);
    // Fixed parameters cannot change after initialization.
    assert_eq!(f.set("tau_a", 1.0), ERROR);
    f.assert_error(&["tau_a", "cannot be set in state stepComplete"]);

    // Mass reaching zero within [start, stop]: refused at exitInitializationMode.
    let f = F::new();
    f.set_ok("m_rate", -10.0); // m(470 s) = 0
    assert_eq!(f.setup(0.0, Some(600.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["`m0`", "`m_rate`", "m(t) > 0 kg", "stopTime = 600"]);
    // Same for I(t) and lc(t).
    let f = F::new();
    f.set_ok("I_rate", -20.0);
    assert_eq!(f.setup(0.0, Some(575.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["`I0`", "`I_rate`", "I(t) > 0"]);
    let f = F::new();
    f.set_ok("lc_rate", -0.01);
    assert_eq!(f.setup(0.0, Some(575.0)), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["`lc0`", "`lc_rate`", "lc(t) > 0"]);
    // Without a stop time: the step that would reach m <= 0 fails, naming the parameters.
    let f = F::new();
    f.set_ok("m_rate", -10.0);
    f.init(0.0, None);
    let mut t = 0.0;
    let mut failed_at = None;
    for _ in 0..100 {
        if f.step(t, 10.0) != OK {
            failed_at = Some(t);
            break;
        }
        t += 10.0;
    }
    assert_eq!(failed_at, Some(460.0));
    f.assert_error(&["`m0`", "`m_rate`", "m(t) > 0 kg", "t = 470"]);
}

fn drive(f: &F, k0: usize, k1: usize) -> Vec<Vec<u64>> {
    let h = 0.01;
    (k0..k1)
        .map(|k| {
            let t = k as f64 * h;
            f.set_ok("delta_c", 0.2 * (1.3 * t).sin());
            assert_eq!(f.step(t, h), OK, "{}", f.last_error());
            f.all_reals()
        })
        .collect()
}

#[test]
fn state_save_restore_serialize_is_bit_for_bit() {
    for tau in [2.5, 0.0] {
        let f = F::new();
        f.set_ok("tau_a", tau);
        f.set_ok("theta0", 0.1);
        f.init(0.0, Some(575.0));
        drive(&f, 0, 40);
        let st = f.get_state();
        let bytes = f.serialize(st);
        let uninterrupted = drive(&f, 40, 120);
        // Roll back the same instance.
        assert_eq!(f.set_state(st), OK, "{}", f.last_error());
        assert_eq!(drive(&f, 40, 120), uninterrupted, "tau_a = {tau}: rollback");
        f.free_state(st);
        // A fresh instance from the serialized bytes.
        let g = F::new();
        let st2 = g.deserialize(&bytes);
        assert_eq!(g.set_state(st2), OK, "{}", g.last_error());
        g.free_state(st2);
        assert_eq!(drive(&g, 40, 120), uninterrupted, "tau_a = {tau}: deserialized");
        // The model state carries the integrator's step size.
        let s = unsafe { lv_fmi2::glue::instance::<PlantFmu>(g.c) }.unwrap().model().state();
        assert_eq!(s.len(), 6);
        assert!(s[5] > 0.0);
    }
}

#[test]
fn model_refuses_bad_states() {
    let mut m = PlantFmu::new(&lv_fmu_core::Values::start(model_info()));
    assert!(m.set_state(&[0.0; 5]).is_err());
    assert!(m.set_state(&[0.0, 0.0, 0.0, f64::NAN, 0.0, 0.0]).is_err());
    assert!(m.set_state(&[0.0, 0.0, 0.0, 0.0, 0.0, -1.0]).is_err());
    assert!(m.set_state(&[1.0, 2.0, 3.0, 4.0, 5.0, 0.01]).is_ok());
    assert_eq!(m.states(), [1.0, 2.0, 3.0, 4.0, 5.0]);
}
