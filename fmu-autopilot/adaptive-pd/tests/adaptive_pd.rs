#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The adaptive PD FMU through lv-fmi2's generic glue functions (its closed loop with the
//! plant FMU is in lv-fmu-tests, `tests/fmu_suites/closed_loop.rs`).

use lv_adaptive_pd::{documentation_html, model_info, AdaptivePdFmu};
use lv_fmu_core::Model;
use lv_fmu_tests::glue::*;
use lv_reference::autopilot::AdaptivePdDesign;

type F = Fmu<AdaptivePdFmu>;

fn start(n: &str) -> f64 {
    model_info().var_by_name(n).unwrap().start.unwrap()
}

#[test]
fn defaults_are_the_design() {
    let d = AdaptivePdDesign::case_study();
    assert_eq!(start("zeta_m"), d.zeta_m);
    assert_eq!(start("omega_m"), d.omega_m);
    assert_eq!(start("gamma_k"), d.gamma_k[(0, 0)]);
    assert_eq!(d.gamma_k, nalgebra::Matrix2::identity() * start("gamma_k"));
    assert_eq!(start("gamma_l"), d.gamma_l);
    assert_eq!(start("g0"), d.g0);
    let f = F::new();
    f.init(0.0, None);
    let (ka, la) = d.initial_gains();
    assert_eq!(f.real("Ka_theta_0"), ka[0]);
    assert_eq!(f.real("Ka_q_0"), ka[1]);
    assert_eq!(f.real("La_0"), la);
    assert_eq!(f.real("Ka_theta"), ka[0]);
    assert_eq!(f.real("Ka_q"), ka[1]);
    assert_eq!(f.real("La"), la);
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
    for eq in ["(60)", "(61)", "(62)"] {
        assert!(h.contains(eq), "{eq}");
    }
}

#[test]
fn feedthrough_and_the_reference_model_start() {
    let (ka, la) = AdaptivePdDesign::case_study().initial_gains();
    // Inputs set in initialization mode.
    let f = F::new();
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    f.set_ok("theta", 0.2);
    f.set_ok("q", 0.01);
    f.set_ok("theta_c", 0.5);
    assert_eq!(f.exit_init(), OK);
    assert_eq!((f.real("theta_m"), f.real("q_m")), (0.2, 0.01));
    assert_eq!(f.real("delta_c"), -(ka[0] * 0.2 + ka[1] * 0.01) + la * 0.5);
    f.set_ok("theta", 0.3);
    assert_eq!(f.real("delta_c"), -(ka[0] * 0.3 + ka[1] * 0.01) + la * 0.5);
    // Inputs set only after initialization, before the first step: the model starts there.
    let g = F::new();
    g.init(0.0, None);
    g.set_ok("theta", 0.4);
    g.set_ok("q", -0.02);
    assert_eq!((g.real("theta_m"), g.real("q_m")), (0.4, -0.02));
    assert_eq!(g.step(0.0, 0.01), OK);
    // After a step the reference model evolves on its own.
    g.set_ok("theta", 1.0);
    assert!((g.real("theta_m") - 0.4).abs() < 1e-3);
    // e = 0 at the start: no adaptation in the first step with Θc = 0 ... but x ≠ xm later.
    assert!(g.real("Ka_theta").is_finite());
}

#[test]
fn bad_parameters_are_refused_naming_the_variable() {
    let f = F::new();
    for n in ["zeta_m", "omega_m", "gamma_k", "gamma_l", "g0"] {
        assert_eq!(f.set(n, 0.0), ERROR);
        f.assert_error(&[n, &format!("{n} > 0")]);
        assert_eq!(f.set(n, -1.0), ERROR);
        f.assert_error(&[n, "[0, +inf]"]);
    }
    assert_eq!(f.set("theta_c", f64::NAN), ERROR);
    f.assert_error(&["theta_c", "not finite"]);
    f.init(0.0, None);
    assert_eq!(f.set("gamma_k", 5.0), ERROR);
    f.assert_error(&["gamma_k", "cannot be set in state stepComplete"]);
    assert_eq!(f.set("Ka_theta", 1.0), ERROR);
}

fn drive(f: &F, k0: usize, k1: usize) -> Vec<Vec<u64>> {
    let h = 0.01;
    (k0..k1)
        .map(|k| {
            let t = k as f64 * h;
            f.set_ok("theta", 0.3 * (0.9 * t).sin());
            f.set_ok("q", 0.27 * (0.9 * t).cos());
            f.set_ok("theta_c", 0.5);
            assert_eq!(f.step(t, h), OK, "{}", f.last_error());
            f.all_reals()
        })
        .collect()
}

#[test]
fn state_save_restore_serialize_is_bit_for_bit() {
    let f = F::new();
    f.init(0.0, None);
    drive(&f, 0, 40);
    let st = f.get_state();
    let bytes = f.serialize(st);
    let uninterrupted = drive(&f, 40, 140);
    assert_eq!(f.set_state(st), OK, "{}", f.last_error());
    assert_eq!(drive(&f, 40, 140), uninterrupted, "rollback");
    f.free_state(st);
    let g = F::new();
    let st2 = g.deserialize(&bytes);
    assert_eq!(g.set_state(st2), OK, "{}", g.last_error());
    g.free_state(st2);
    assert_eq!(drive(&g, 40, 140), uninterrupted, "deserialized");
    // The model state: 5 adaptive states, the step size, the started flag.
    let s = unsafe { lv_fmi2::glue::instance::<AdaptivePdFmu>(g.c) }.unwrap().model().state();
    assert_eq!(s.len(), 7);
    assert!(s[5] > 0.0 && s[6] == 1.0);
    let mut m = AdaptivePdFmu::new(&lv_fmu_core::Values::start(model_info()));
    assert!(m.set_state(&s[..6]).is_err());
    assert!(m.set_state(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5]).is_err());
    assert!(m.set_state(&s).is_ok());
    assert_eq!(m.states(), [s[0], s[1], s[2], s[3], s[4]]);
}
