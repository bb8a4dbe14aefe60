#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The PD FMU through lv-fmi2's generic glue functions (its closed loop with the plant FMU is
//! in lv-fmu-tests, `tests/closed_loop.rs`).

use lv_fmu_tests::glue::*;
use lv_pd::{documentation_html, model_info, PdFmu};
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;

type F = Fmu<PdFmu>;

#[test]
fn defaults_are_the_design() {
    let g = Gains::case_study(Variant::Paper);
    let start = |n: &str| model_info().var_by_name(n).unwrap().start.unwrap();
    assert_eq!(start("kp"), g.pd.kp);
    assert_eq!(start("kd"), g.pd.kd);
    assert_eq!((start("kp"), start("kd")), (0.43, 0.99));
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
    assert!(h.contains("(8)") && h.contains("(59)"));
}

#[test]
fn output_is_a_direct_feedthrough() {
    let f = F::new();
    f.set_ok("theta", 0.1);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    // Initial unknowns are consistent already in initialization mode.
    assert!((f.real("delta_c") - (-0.43 * 0.1)).abs() < 1e-15);
    assert_eq!(f.exit_init(), OK);
    f.set_ok("theta", 0.2);
    f.set_ok("q", 0.05);
    f.set_ok("theta_c", 0.5);
    assert_eq!(f.real("delta_c"), 0.43 * (0.5 - 0.2) - 0.99 * 0.05);
    // Tunable gains.
    f.set_ok("kp", 1.0);
    assert_eq!(f.real("delta_c"), 1.0 * (0.5 - 0.2) - 0.99 * 0.05);
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!(f.real("delta_c"), 1.0 * (0.5 - 0.2) - 0.99 * 0.05);
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    assert_eq!(f.set("kp", 0.0), ERROR);
    f.assert_error(&["kp", "kp > 0"]);
    assert_eq!(f.set("kd", -1.0), ERROR);
    f.assert_error(&["kd", "[0, +inf]"]);
    assert_eq!(f.set("kd", 0.0), ERROR);
    f.assert_error(&["kd", "kd > 0"]);
    assert_eq!(f.set("theta", f64::NAN), ERROR);
    f.assert_error(&["theta", "not finite"]);
    f.init(0.0, None);
    assert_eq!(f.set("kp", 0.0), ERROR);
    f.assert_error(&["kp", "kp > 0"]);
    assert_eq!(f.real("kp"), 0.43);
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
