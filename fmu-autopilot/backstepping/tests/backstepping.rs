#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The backstepping FMU through lv-fmi2's generic glue functions (its closed loops with the
//! plant FMU are in lv-fmu-tests, `tests/closed_loop.rs`).

use lv_backstepping::{documentation_html, model_info, BacksteppingFmu};
use lv_fmu_tests::glue::*;
use lv_reference::autopilot::BacksteppingLaw;
use lv_reference::case_study::Gains;
use lv_reference::design::sampled::design_sampled;
use lv_reference::design::Variant;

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
