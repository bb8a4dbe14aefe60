#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The PD FMU through lv-fmi2's generic glue functions (its closed loop with the plant FMU is
//! in lv-fmu-tests, `tests/fmu_suites/closed_loop.rs`).

use lv_fmu_tests::glue::*;
use lv_pd::{documentation_html, model_info, PdFmu};
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;

type F = Fmu<PdFmu>;

#[test]
fn defaults_are_the_paper_box_and_the_case_study_gains() {
    let g = Gains::case_study(Variant::Paper);
    let start = |n: &str| model_info().var_by_name(n).unwrap().start.unwrap();
    assert_eq!((start("kp_manual"), start("kd_manual")), (g.pd.kp, g.pd.kd));
    assert_eq!((start("kp_manual"), start("kd_manual")), (0.43, 0.99));
    assert_eq!((start("G_min"), start("G_max"), start("zeta_min"), start("omega_min")), (1.13, 4.05, 0.8, 0.7));
    assert_eq!(start("gains"), 0.0);
    for n in ["kp", "kd"] {
        assert!(model_info().var_by_name(n).unwrap().start.is_none(), "{n} is calculated");
    }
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
fn designed_gains_follow_the_box() {
    // Default box: Eq 59 on G_min = 1.13, exact.
    let f = F::new();
    assert_eq!(unsafe { lv_fmi2::glue::set_debug_logging::<PdFmu>(f.c, 1, 0, std::ptr::null()) }, OK);
    f.init(0.0, None);
    assert_eq!((f.real("kp"), f.real("kd")), (0.7f64.powi(2) / 1.13, 2.0 * 0.8 * 0.7 / 1.13));
    let info: Vec<String> =
        f.log.entries().into_iter().filter(|e| e.category == "logInfo").map(|e| e.message).collect();
    assert_eq!(info.len(), 1, "{info:?}");
    assert!(info[0].contains("Eq 59") && info[0].contains("kp = 0.433628"), "{info:?}");
    // Another vehicle and other specs: ω̲n²/G̲, 2ζ̲ω̲n/G̲.
    let f = F::new();
    for (n, x) in [("G_min", 2.0), ("G_max", 3.0), ("zeta_min", 0.9), ("omega_min", 1.2)] {
        f.set_ok(n, x);
    }
    f.init(0.0, None);
    assert_eq!((f.real("kp"), f.real("kd")), (1.2f64.powi(2) / 2.0, 2.0 * 0.9 * 1.2 / 2.0));
    // G_min > G_max: refused at initialization, naming G_min.
    let f = F::new();
    f.set_ok("G_min", 3.0);
    f.set_ok("G_max", 2.0);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["G_min", "G_min <= G_max = 2"]);
}

#[test]
fn output_is_a_direct_feedthrough() {
    let f = F::new();
    assert_eq!(f.set_int("gains", 1), OK);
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
    // Tunable manual gains.
    f.set_ok("kp_manual", 1.0);
    assert_eq!(f.real("delta_c"), 1.0 * (0.5 - 0.2) - 0.99 * 0.05);
    assert_eq!(f.real("kp"), 1.0);
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!(f.real("delta_c"), 1.0 * (0.5 - 0.2) - 0.99 * 0.05);
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    assert_eq!(f.set("kp_manual", 0.0), ERROR);
    f.assert_error(&["kp_manual", "kp_manual > 0"]);
    assert_eq!(f.set("kd_manual", -1.0), ERROR);
    f.assert_error(&["kd_manual", "[0, +inf]"]);
    assert_eq!(f.set("kd_manual", 0.0), ERROR);
    f.assert_error(&["kd_manual", "kd_manual > 0"]);
    assert_eq!(f.set("G_min", 0.0), ERROR);
    f.assert_error(&["G_min", "G_min > 0"]);
    assert_eq!(f.set("omega_min", 0.0), ERROR);
    f.assert_error(&["omega_min", "> 0"]);
    assert_eq!(f.set("kp", 0.5), ERROR);
    f.assert_error(&["kp", "calculatedParameter", "computed by the FMU"]);
    assert_eq!(f.set("theta", f64::NAN), ERROR);
    f.assert_error(&["theta", "not finite"]);
    assert_eq!(f.set_int("gains", 1), OK);
    f.init(0.0, None);
    assert_eq!(f.set("kp_manual", 0.0), ERROR);
    f.assert_error(&["kp_manual", "kp_manual > 0"]);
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
