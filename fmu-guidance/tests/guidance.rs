#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The guidance FMU through lv-fmi2's generic glue functions.

use lv_fmu_tests::glue::*;
use lv_guidance::{documentation_html, model_info, GuidanceFmu};
use lv_reference::guidance::PitchProgram;

type F = Fmu<GuidanceFmu>;

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
}

#[test]
fn blend_outputs_at_init_and_after_each_step() {
    let f = F::new();
    f.init(0.0, None);
    let p = PitchProgram::default();
    assert_eq!(f.real("theta_c"), p.theta_c(0.0));
    assert_eq!(f.real("theta_c_dot"), 0.0);
    let mut t = 0.0;
    for k in 1..=100 {
        assert_eq!(f.step(t, 1.0), OK);
        t = k as f64;
        assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (p.theta_c(t), p.theta_c_dot(t)), "t = {t}");
    }
}

#[test]
fn shifted_blend_constant_and_table() {
    // Blend from 0.1 to 0.3 rad between t = 10 and 20 s.
    let f = F::new();
    for (n, x) in [("theta_start", 0.1), ("theta_end", 0.3), ("t_start", 10.0), ("t_end", 20.0)] {
        f.set_ok(n, x);
    }
    f.init(0.0, None);
    assert_eq!(f.real("theta_c"), 0.1);
    assert_eq!(f.step(0.0, 15.0), OK);
    assert!((f.real("theta_c") - 0.2).abs() < 1e-15, "midpoint of the blend");
    assert!((f.real("theta_c_dot") - 1.5 * 0.2 / 10.0).abs() < 1e-15, "peak rate 1.5 (θb − θa)/T");
    assert_eq!(f.step(15.0, 10.0), OK);
    assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (0.3, 0.0));

    let f = F::new();
    assert_eq!(f.set_int("profile", 0), OK);
    f.set_ok("theta_constant", -0.25);
    f.init(0.0, None);
    assert_eq!(f.step(0.0, 3.0), OK);
    assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (-0.25, 0.0));

    // Linear table (0, 0) (10, 1) (20, 0.5).
    let f = F::new();
    assert_eq!(f.set_int("profile", 2), OK);
    assert_eq!(f.set_int("interpolation", 0), OK);
    assert_eq!(f.set_int("table_n", 3), OK);
    for (n, x) in [("table_t_1", 0.0), ("table_theta_1", 0.0), ("table_t_2", 10.0), ("table_theta_2", 1.0)] {
        f.set_ok(n, x);
    }
    f.set_ok("table_t_3", 20.0);
    f.set_ok("table_theta_3", 0.5);
    f.init(0.0, None);
    assert_eq!(f.step(0.0, 5.0), OK);
    assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (0.5, 0.1));
    assert_eq!(f.step(5.0, 10.0), OK);
    assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (0.75, -0.05));
    assert_eq!(f.step(15.0, 10.0), OK);
    assert_eq!((f.real("theta_c"), f.real("theta_c_dot")), (0.5, 0.0));
}

#[test]
fn two_point_cubic_table_is_the_blend() {
    let f = F::new();
    assert_eq!(f.set_int("profile", 2), OK);
    f.init(0.0, None);
    let p = PitchProgram::default();
    let mut t = 0.0;
    for k in 1..=600 {
        assert_eq!(f.step(t, 1.0), OK);
        t = k as f64;
        assert!((f.real("theta_c") - p.theta_c(t)).abs() < 1e-15, "t = {t}");
        assert!((f.real("theta_c_dot") - p.theta_c_dot(t)).abs() < 1e-17, "t = {t}");
    }
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    assert_eq!(f.set_int("profile", 3), ERROR);
    f.assert_error(&["profile"]);
    assert_eq!(f.set_int("table_n", 9), ERROR);
    f.assert_error(&["table_n"]);
    assert_eq!(f.set_int("interpolation", -1), ERROR);
    f.assert_error(&["interpolation"]);
    // Cross-parameter checks at initialization.
    f.set_ok("t_end", -1.0);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["t_end", "t_start"]);

    let f = F::new();
    assert_eq!(f.set_int("profile", 2), OK);
    assert_eq!(f.set_int("table_n", 3), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["table_t_3", "strictly increasing"]);
}

#[test]
fn state_round_trip() {
    let f = F::new();
    f.init(0.0, None);
    assert_eq!(f.step(0.0, 100.0), OK);
    let st = f.get_state();
    let bytes = f.serialize(st);
    let before = f.all_reals();
    assert_eq!(f.step(100.0, 100.0), OK);
    assert_eq!(f.set_state(st), OK);
    assert_eq!(f.all_reals(), before);
    let g = F::new();
    g.init(0.0, None);
    let s2 = g.deserialize(&bytes);
    assert_eq!(g.set_state(s2), OK);
    assert_eq!(g.step(100.0, 100.0), OK);
    assert_eq!(g.real("theta_c"), PitchProgram::default().theta_c(200.0));
    f.free_state(st);
    g.free_state(s2);
}
