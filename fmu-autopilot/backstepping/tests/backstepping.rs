#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The backstepping FMU through lv-fmi2's generic glue functions (its closed loops with the
//! plant FMU are in lv-fmu-tests, `tests/fmu_suites/closed_loop.rs`).

use lv_backstepping::{documentation_html, model_info, BacksteppingFmu, DEFAULT_GAIN_SET, THETA_ERR_MAX_DEFAULT};
use lv_fmu_tests::glue::*;
use lv_reference::autopilot::{BacksteppingLaw, LimitedBackstepping};
use lv_reference::case_study::Gains;
use lv_reference::design::backstepping::KappaInputs;
use lv_reference::design::braking::design_braking;
use lv_reference::design::sampled::{design_sampled, SampledDesign};
use lv_reference::design::{synthesize, Variant};

type F = Fmu<BacksteppingFmu>;

const KAPPA: [&str; 10] =
    ["kappa_1", "kappa_2", "kappa_3", "kappa_4", "kappa_5", "kappa_6", "kappa_7", "kappa_8", "kappa_9", "kappa_10"];

fn start(n: &str) -> f64 {
    model_info().var_by_name(n).unwrap().start.unwrap()
}

/// The law the FMU flies with manual gains = the case study's (kp 0.43, kd 0.99, the sampled set
/// of `Gains` at 10 ms).
fn sampled_law(g: &Gains) -> BacksteppingLaw {
    let i = &g.kappa.inputs;
    let s = design_sampled(g.pd.kp, g.pd.kd, i.g, i.tau_a, 0.01, 0.8);
    BacksteppingLaw { kappa: s.kappa, ..g.backstepping_law() }
}

/// The memory-less law with the command limit (what `gain_set` = 0 flies by default).
fn limited(l: &BacksteppingLaw) -> LimitedBackstepping {
    LimitedBackstepping { law: l.clone(), scheduled: false }
}

/// An instance with the case study's gains (`gains` = 1) and the memory-less set (`gain_set`
/// = 0), initialized.
fn manual() -> F {
    let f = F::new();
    assert_eq!(f.set_int("gains", 1), OK);
    assert_eq!(f.set_int("gain_set", 0), OK);
    f.init(0.0, None);
    f
}

fn logging_on(f: &F) {
    assert_eq!(unsafe { lv_fmi2::glue::set_debug_logging::<BacksteppingFmu>(f.c, 1, 0, std::ptr::null()) }, OK);
}

fn info_lines(f: &F) -> Vec<String> {
    f.log.entries().into_iter().filter(|e| e.category == "logInfo").map(|e| e.message).collect()
}

#[test]
fn defaults_are_the_paper_box_and_the_case_study_gains() {
    let g = Gains::case_study(Variant::Paper);
    let manual = KAPPA.map(|k| k.replace("kappa_", "kappa_manual_"));
    for (name, k) in manual.iter().zip(g.kappa.kappa) {
        assert_eq!(start(name), k, "{name}");
    }
    assert!(start("kappa_manual_10") > 1e97, "{}", start("kappa_manual_10"));
    assert_eq!(start("kappa_sampled_manual_1"), sampled_law(&g).kappa[0]);
    assert_eq!((start("kp_manual"), start("kd_manual")), (0.43, 0.99));
    assert_eq!(start("delta_max"), 10f64.to_radians());
    assert_eq!((start("G_min"), start("G_max"), start("tau_a_min"), start("tau_a_max")), (1.13, 4.05, 2.25, 2.75));
    assert_eq!((start("zeta_min"), start("omega_min"), start("theta_err_max")), (0.8, 0.7, THETA_ERR_MAX_DEFAULT));
    assert_eq!(THETA_ERR_MAX_DEFAULT, 190f64.to_radians());
    assert_eq!((start("gain_set"), start("gains"), start("delta_c_limit")), (f64::from(DEFAULT_GAIN_SET), 0.0, 1.0));
    assert_eq!(DEFAULT_GAIN_SET, 3);
    let brake = g.braking.brake.unwrap();
    assert_eq!(start("brake_accel_manual"), brake.accel);
    assert_eq!(model_info().var_by_name("brake_accel_manual").unwrap().unit, Some("rad/s2"));
    // The gains in effect are calculated parameters: no start value, not settable.
    for n in KAPPA.iter().copied().chain(["kp", "kd", "kappa_sampled_1", "h_design", "rho_sampled", "brake_accel"]) {
        let v = model_info().var_by_name(n).unwrap();
        assert_eq!(v.causality, lv_fmu_core::lv_model_description::Causality::CalculatedParameter, "{n}");
        assert!(v.start.is_none(), "{n}");
    }
    let f = F::new();
    assert_eq!(f.set("kp", 0.5), ERROR);
    f.assert_error(&["kp", "calculatedParameter", "computed by the FMU"]);
}

#[test]
fn table_checks_and_xml_validates() {
    check_and_validate_xml(model_info());
    let h = documentation_html();
    for v in model_info().variables {
        assert!(h.contains(&format!("<code>{}</code>", v.name)), "{}", v.name);
    }
    for eq in ["(34)", "(35)", "(47)", "(54)", "(55)", "(59)"] {
        assert!(h.contains(eq), "{eq}");
    }
}

#[test]
fn designed_gains_on_the_default_box_and_the_first_step() {
    let g = Gains::case_study(Variant::Paper);
    let f = F::new();
    logging_on(&f);
    f.init(0.0, None);
    // Eq 59 on G_min = 1.13, exact: 0.49/1.13, 1.12/1.13.
    assert_eq!(f.real("kp"), 0.7f64.powi(2) / 1.13);
    assert_eq!(f.real("kd"), 2.0 * 0.8 * 0.7 / 1.13);
    // The κ synthesis (variant paper) on the same box with those kp, kd.
    let inputs = KappaInputs { kp: f.real("kp"), kd: f.real("kd"), ..g.kappa.inputs };
    let k = synthesize(&inputs, Variant::Paper).kappa;
    for (n, x) in KAPPA.iter().zip(k) {
        assert_eq!(f.real(n), x, "{n}");
    }
    // Provisional sampled set (10 ms), then the first step's (1 ms): the default braking set.
    let box_ = (g.kappa.inputs.g, g.kappa.inputs.tau_a);
    let dm = g.kappa.inputs.delta_max;
    let braking = |h: f64| design_braking(f.real("kp"), f.real("kd"), box_.0, box_.1, h, dm, THETA_ERR_MAX_DEFAULT);
    let s10 = braking(0.01);
    assert_eq!((f.real("kappa_sampled_1"), f.real("h_design")), (s10.kappa_1, -0.01));
    assert_eq!((f.real("brake_accel"), f.int("sampled_rule")), (accel(&s10), 3));
    let lines = info_lines(&f);
    assert_eq!(lines.len(), 3, "{lines:?}");
    assert!(lines[0].contains("kp = 0.43362") && lines[0].contains("variant paper"), "{lines:?}");
    assert!(lines[1].contains("provisional") && lines[1].contains(&format!("{:.6}", s10.kappa_1)), "{lines:?}");
    assert!(lines[1].contains("lag-aware braking set (gain_set = 3)") && lines[1].contains("one step late"));
    assert!(
        lines[2].contains("lag-aware braking set (gain_set = 3)")
            && lines[2].contains("the default is gain_set = 3")
            && lines[2].contains("one step late"),
        "{lines:?}"
    );
    assert_eq!(f.step(0.0, 0.001), OK);
    let s1 = braking(0.001);
    assert_eq!((f.real("kappa_sampled_1"), f.real("h_design")), (s1.kappa_1, 0.001));
    assert_eq!((f.real("rho_sampled"), f.real("brake_accel")), (s1.spectral_radius_z0, accel(&s1)));
    let lines = info_lines(&f);
    assert_eq!(lines.len(), 5, "{lines:?}");
    assert!(lines[3].contains("certified at h = 0.001 s") && lines[3].contains("24 of 24 corners pass"), "{lines:?}");
    assert!(lines[4].contains("first fmi2DoStep") && lines[4].contains("worst spectral radius"), "{lines:?}");
    // Shorter steps keep the set; a longer one re-designs (logged).
    assert_eq!(f.step(0.001, 0.0005), OK);
    assert_eq!(f.real("h_design"), 0.001);
    assert_eq!(f.step(0.0015, 0.002), OK);
    let s2 = braking(0.002);
    assert_eq!((f.real("kappa_sampled_1"), f.real("h_design")), (s2.kappa_1, 0.002));
    assert!(info_lines(&f).last().unwrap().contains("re-design"), "{:?}", info_lines(&f));
    // The law uses them: the braking set, inside its limit, then limited.
    let law = BacksteppingLaw { kp: f.real("kp"), kd: f.real("kd"), kappa: s2.kappa, delta_max: dm };
    let a = accel(&s2);
    for (th, clipped) in [(0.2502, false), (0.3, true)] {
        for (n, x) in [("theta", th), ("q", -0.0002), ("delta", 0.0001), ("theta_c", 0.25)] {
            f.set_ok(n, x);
        }
        let v = law.v_star_braking(th - 0.25, -0.0002, a);
        let raw = v - s2.kappa_1 * (0.0001 - v);
        assert_eq!(raw.abs() > dm, clipped, "{raw}");
        assert_eq!(f.real("delta_c"), raw.clamp(-dm, dm));
        assert_eq!(f.real("delta_c"), law.delta_c_braking(th - 0.25, -0.0002, 0.0001, a));
    }
    // A step outside the domain is refused, naming it.
    assert_eq!(f.step(0.0035, 0.06), ERROR);
    f.assert_error(&["communication step h = 0.06", "[0.0001, 0.05]"]);
}

/// A of a braking design.
fn accel(s: &SampledDesign) -> f64 {
    s.brake.unwrap().accel
}

#[test]
fn bad_boxes_are_refused_naming_the_parameter() {
    type Case<'a> = (&'a [(&'a str, f64)], &'a [&'a str]);
    let cases: &[Case] = &[
        (&[("G_min", 0.0)], &["G_min", "0.1 ≤ G_min ≤ 20"]),
        (&[("G_min", 3.0), ("G_max", 2.0)], &["G_min", "G_min ≤ G_max = 2"]),
        (&[("tau_a_min", 0.5), ("tau_a_max", 0.2)], &["tau_a_min", "tau_a_min ≤ tau_a_max = 0.2"]),
        (&[("tau_a_max", 6.0)], &["tau_a_max", "0.02 ≤ tau_a_max ≤ 5"]),
        (&[("G_max", 25.0)], &["G_max", "≤ 20"]),
    ];
    for (set, needles) in cases {
        let f = F::new();
        for (n, x) in *set {
            f.set_ok(n, *x);
        }
        assert_eq!(f.setup(0.0, None), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), ERROR, "{set:?}");
        f.assert_error(needles);
    }
    // Refused when set: G_min < 0 (range), delta_max outside (0, π/2), theta_err_max > 2π.
    let f = F::new();
    assert_eq!(f.set("G_min", -1.0), ERROR);
    f.assert_error(&["G_min", "range"]);
    for x in [0.0, std::f64::consts::FRAC_PI_2, 2.0] {
        assert_eq!(f.set("delta_max", x), ERROR);
        f.assert_error(&["delta_max"]);
        let e = f.last_error();
        assert!(e.contains("pi/2") || e.contains("range [0, 1.57"), "{e}");
    }
    assert_eq!(f.set("theta_err_max", 6.3), ERROR);
    f.assert_error(&["theta_err_max"]);
    // With manual gains, no design runs: a box outside the domain is not looked at.
    let f = F::new();
    f.set_ok("G_min", 0.01);
    assert_eq!(f.set_int("gains", 1), OK);
    f.init(0.0, None);
    assert_eq!(f.real("kp"), 0.43);
    assert_eq!(f.step(0.0, 0.2), OK, "{}", f.last_error());
}

#[test]
fn law_and_gain_sets() {
    let g = Gains::case_study(Variant::Paper);
    let f = manual();
    let (th, q, d, tc) = (0.3, -0.02, 0.01, 0.25);
    for (n, x) in [("theta", th), ("q", q), ("delta", d), ("theta_c", tc)] {
        f.set_ok(n, x);
    }
    let s = sampled_law(&g);
    assert_eq!(f.real("delta_c"), limited(&s).delta_c(th - tc, q, d));
    assert_eq!(s.delta_c(th - tc, q, d), limited(&s).delta_c(th - tc, q, d), "inside the limit");
    assert_eq!(f.real("y"), s.y(th - tc, q, d));
    // Manual gains are tunable: a new kp_manual reaches kp and the law at once.
    f.set_ok("kp_manual", 0.5);
    assert_eq!(f.real("kp"), 0.5);
    assert_eq!(f.real("delta_c"), limited(&BacksteppingLaw { kp: 0.5, ..s.clone() }).delta_c(th - tc, q, d));
    f.set_ok("kp_manual", 0.43);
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
    assert_eq!(f.set("kp_manual", 0.0), ERROR);
    f.assert_error(&["kp_manual", "kp_manual > 0"]);
    assert_eq!(f.set("kd_manual", 0.0), ERROR);
    f.assert_error(&["kd_manual", "kd_manual > 0"]);
    assert_eq!(f.set("kappa_manual_3", -1.0), ERROR);
    f.assert_error(&["kappa_manual_3", "[0, +inf]"]);
    assert_eq!(f.set("kappa_sampled_manual_1", 0.0), ERROR);
    f.assert_error(&["kappa_sampled_manual_1", "> 0"]);
    assert_eq!(f.set("delta_max", 0.0), ERROR);
    f.assert_error(&["delta_max", "pi/2"]);
    assert_eq!(f.set_int("gain_set", 4), ERROR);
    f.assert_error(&["gain_set", "[0, 3]"]);
    assert_eq!(f.set("brake_accel_manual", 0.0), ERROR);
    f.assert_error(&["brake_accel_manual", "> 0"]);
    assert_eq!(f.set_int("gains", 2), ERROR);
    f.assert_error(&["gains", "[0, 1]"]);
    assert_eq!(f.set("delta", f64::INFINITY), ERROR);
    f.assert_error(&["delta", "not finite"]);
    // All manual κ zero with gain_set = 1: refused at initialization.
    for k in KAPPA {
        f.set_ok(&k.replace("kappa_", "kappa_manual_"), 0.0);
    }
    assert_eq!(f.set_int("gains", 1), OK);
    assert_eq!(f.set_int("gain_set", 1), OK);
    assert_eq!(f.setup(0.0, None), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), ERROR);
    f.assert_error(&["kappa_manual_1", "kappa_manual_10", "at least one"]);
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

/// The outputs are never stale: the FMU skips re-evaluating the law when neither the inputs nor
/// the parameters changed since the last evaluation (and skips re-writing unchanged manual gains),
/// so every way of changing one of them — an input, a tunable gain set between two steps without
/// a getter in between, a restored FMU state, a signed zero — must show in the next outputs.
#[test]
fn outputs_follow_every_change_of_inputs_and_gains() {
    let g = Gains::case_study(Variant::Paper);
    let law = sampled_law(&g);
    let f = manual();
    let a = (0.3, -0.02, 0.01, 0.25);
    let set_inputs = |(th, q, d, tc): (f64, f64, f64, f64)| {
        for (n, x) in [("theta", th), ("q", q), ("delta", d), ("theta_c", tc)] {
            f.set_ok(n, x);
        }
    };
    let expect = |l: &BacksteppingLaw, (th, q, d, tc): (f64, f64, f64, f64)| limited(l).delta_c(th - tc, q, d);
    set_inputs(a);
    assert_eq!(f.real("delta_c"), expect(&law, a));
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!(f.real("delta_c"), expect(&law, a));
    // The same value set again: still the same outputs.
    f.set_ok("theta", a.0);
    assert_eq!(f.real("delta_c"), expect(&law, a));
    // A new input, read only after a doStep.
    let b = (0.2, 0.01, -0.02, 0.25);
    set_inputs(b);
    assert_eq!(f.step(0.01, 0.01), OK);
    assert_eq!(f.real("delta_c"), expect(&law, b));
    let st = f.get_state();
    // A tunable gain between two steps, no getter in between: the step's outputs use it.
    f.set_ok("kappa_sampled_manual_1", 1.5);
    assert_eq!(f.step(0.02, 0.01), OK);
    let mut k = law.kappa;
    k[0] = 1.5;
    let law15 = BacksteppingLaw { kappa: k, ..law.clone() };
    assert_eq!(f.real("kappa_sampled_1"), 1.5);
    assert_eq!(f.real("delta_c"), expect(&law15, b));
    assert_ne!(expect(&law15, b), expect(&law, b));
    // Back to the state saved with the old gain and inputs b, then inputs a: the old gain again.
    set_inputs(a);
    assert_eq!(f.real("delta_c"), expect(&law15, a));
    assert_eq!(f.set_state(st), OK, "{}", f.last_error());
    assert_eq!((f.real("kappa_sampled_1"), f.real("delta_c")), (law.kappa[0], expect(&law, b)));
    set_inputs(a);
    assert_eq!(f.step(0.02, 0.01), OK);
    assert_eq!(f.real("delta_c"), expect(&law, a));
    f.free_state(st);
    // A manual κ_i of −0.0 after 0.0 reaches the calculated κ_i with its sign (bit for bit).
    f.set_ok("kappa_manual_3", 0.0);
    assert_eq!(f.real("kappa_3").to_bits(), 0.0f64.to_bits());
    f.set_ok("kappa_manual_3", -0.0);
    assert_eq!(f.step(0.03, 0.01), OK);
    assert_eq!(f.real("kappa_3").to_bits(), (-0.0f64).to_bits());
}

/// The step rule: a step the set designed for it is not certified at on the box is refused with
/// fmi2Error naming the step, the box and the longest certified step — which is then accepted.
/// Paper's box, memory-less set (gain_set = 0): certified up to about 10.2 ms (lv-reference
/// design::held_check); the default braking set at 0.05 s (in step and one step late).
#[test]
fn a_step_beyond_the_certified_one_is_refused_naming_the_longest() {
    let f = F::new();
    assert_eq!(f.set_int("gain_set", 0), OK);
    f.init(0.0, None);
    assert_eq!(f.step(0.0, 0.02), ERROR);
    f.assert_error(&[
        "communication step h = 0.02 s is not certified for gain_set = 0",
        "G in [1.13, 4.05] s^-2, tau_a in [2.25, 2.75] s",
        "theta_err_max = 3.316",
        "the longest step certified there is",
    ]);
    let longest = f.longest_certified_step();
    assert!(longest > 0.005 && longest < 0.02, "{longest}");
    // The longest step (printed to 5 digits, rounded down) is accepted by a new instance.
    let g = F::new();
    assert_eq!(g.set_int("gain_set", 0), OK);
    g.init(0.0, None);
    assert_eq!(g.step(0.0, longest * (1.0 - 1e-4)), OK, "{}", g.last_error());
    // The default set is certified at the longest step of the domain.
    let d = F::new();
    d.init(0.0, None);
    assert_eq!(d.step(0.0, 0.05), OK, "{}", d.last_error());
    // Without the command limit the scheduled set is certified at no step (|Δ| leaves Δ̄ at the
    // corners); the braking set is always limited: delta_c_limit = 0 changes nothing.
    let b = F::new();
    assert_eq!(b.set_int("delta_c_limit", 0), OK);
    b.init(0.0, None);
    assert_eq!(b.step(0.0, 0.05), OK, "{}", b.last_error());
    let u = F::new();
    assert_eq!(u.set_int("delta_c_limit", 0), OK);
    assert_eq!(u.set_int("gain_set", 2), OK);
    u.init(0.0, None);
    assert_eq!(u.step(0.0, 0.01), ERROR);
    u.assert_error(&[
        "not certified for gain_set = 2",
        "no step in [0.0001, 0.01] s is certified",
        "delta_c_limit = 1",
    ]);
}

/// The default (gain_set = 3, the lag-aware braking set) is certified at 10 ms on the default
/// box (every corner in step and one step late), and its Δc is lv-reference's
/// `delta_c_braking` of the designed gains, bit for bit.
#[test]
fn the_default_braking_set_is_certified_and_is_the_reference_law() {
    let f = F::new();
    logging_on(&f);
    f.init(0.0, None);
    assert_eq!(f.int("gain_set"), 3);
    assert_eq!(f.step(0.0, 0.01), OK, "{}", f.last_error());
    let lines = info_lines(&f);
    assert!(lines.iter().any(|l| l.contains("certified at h = 0.01 s") && l.contains("24 of 24 corners pass")));
    let i = Gains::case_study(Variant::Paper).kappa.inputs;
    let (g, tau) = (i.g, i.tau_a);
    let (kp, kd, dm) = (f.real("kp"), f.real("kd"), 10f64.to_radians());
    let d = design_braking(kp, kd, g, tau, 0.01, dm, THETA_ERR_MAX_DEFAULT);
    let b = d.brake.unwrap();
    println!(
        "default box, 10 ms: kappa_sampled_1 = {}, brake_accel = {} rad/s2 (alpha {:.4}, T {:.3} s), rho = {} \
         (in step {:.6}, one step late {:.6})",
        f.real("kappa_sampled_1"),
        f.real("brake_accel"),
        b.alpha,
        b.turn_time,
        f.real("rho_sampled"),
        b.radius_in_step,
        b.radius_late
    );
    assert_eq!((f.real("kappa_sampled_1"), f.real("brake_accel"), f.real("h_design")), (d.kappa_1, b.accel, 0.01));
    assert_eq!((f.real("rho_sampled"), f.int("sampled_rule")), (d.spectral_radius_z0, 3));
    assert!(f.real("rho_sampled") < 1.0 && b.radius_late < 1.0);
    let law = BacksteppingLaw { kp, kd, kappa: d.kappa, delta_max: dm };
    for (th, q, dl, tc) in [
        (0.0, 0.0, 0.0, 0.0),
        (0.3, -0.02, 0.01, 0.25),
        (-3.0, -0.1, 0.0, 0.0),
        (1.0, 0.4, -0.17, -0.5),
        (0.2501, -0.001, 0.0005, 0.25),
        (0.25, 1e-9, -1e-7, 0.25),
    ] {
        for (n, x) in [("theta", th), ("q", q), ("delta", dl), ("theta_c", tc)] {
            f.set_ok(n, x);
        }
        let expect = law.delta_c_braking(th - tc, q, dl, b.accel);
        assert_eq!(f.real("delta_c").to_bits(), expect.to_bits(), "{th} {q} {dl} {tc}");
        // y: Eq 55 with v* replaced by v*_b.
        let w = 1.0 + (th - tc).powi(2) + q * q;
        let y = w * w * (dl - law.v_star_braking(th - tc, q, b.accel));
        assert!((f.real("y") - y).abs() <= 1e-15 * (1.0 + y.abs()), "{} {y}", f.real("y"));
    }
}

/// |Δc| ≤ Δ̄ for every input of the braking set, huge ones included (Δ̄ = 10 deg and 25 deg).
#[test]
fn braking_set_command_is_always_within_delta_max() {
    for dm in [10f64.to_radians(), 25f64.to_radians()] {
        let f = F::new();
        f.set_ok("delta_max", dm);
        f.init(0.0, None);
        assert_eq!(f.step(0.0, 0.01), OK, "{}", f.last_error());
        let xs = [0.0, 1e-12, -3e-6, 0.01, -0.2, 1.0, -3.3, 7.0, 1e3, -1e6, 1e12, -1e30, 1e60];
        let mut n = 0;
        let mut at_limit = 0;
        for (i, &th) in xs.iter().enumerate() {
            for (j, &q) in xs.iter().enumerate() {
                for &dl in &[0.0, 0.1, -0.43, 2.0, -1e20] {
                    let tc = xs[(i + j) % xs.len()] * 0.5;
                    for (nm, x) in [("theta", th), ("q", q), ("delta", dl), ("theta_c", tc)] {
                        f.set_ok(nm, x);
                    }
                    let (st, dc) = f.get("delta_c");
                    if st != OK {
                        // Only y may overflow (|Θ̃| or |Q| beyond about 1e77): refused, naming it.
                        assert!((th - tc).abs() > 1e70 || q.abs() > 1e70, "{th} {q} {dl} {tc}: {}", f.last_error());
                        continue;
                    }
                    assert!(dc.abs() <= dm, "{th} {q} {dl} {tc}: {dc}");
                    at_limit += usize::from(dc.abs() == dm);
                    n += 1;
                }
            }
        }
        println!("delta_max = {dm}: {n} inputs, |delta_c| <= delta_max everywhere ({at_limit} at the limit)");
        assert!(n > 500 && at_limit > 100);
    }
}

/// The braking set with gains = 1 flies kappa_sampled_manual_1 and brake_accel_manual; set 2
/// with gains = 1 reports brake_accel = 0.
#[test]
fn manual_braking_gains() {
    let f = F::new();
    assert_eq!(f.set_int("gains", 1), OK);
    f.set_ok("kappa_sampled_manual_1", 4.0);
    f.set_ok("brake_accel_manual", 0.2);
    f.init(0.0, None);
    assert_eq!((f.real("kappa_sampled_1"), f.real("brake_accel")), (4.0, 0.2));
    let (th, q, dl, tc) = (0.3, -0.05, 0.01, 0.2);
    for (n, x) in [("theta", th), ("q", q), ("delta", dl), ("theta_c", tc)] {
        f.set_ok(n, x);
    }
    let mut kappa = [0.0; 10];
    kappa[0] = 4.0;
    let law = BacksteppingLaw { kp: 0.43, kd: 0.99, kappa, delta_max: 10f64.to_radians() };
    assert_eq!(f.real("delta_c"), law.delta_c_braking(th - tc, q, dl, 0.2));
    f.set_ok("brake_accel_manual", 0.05);
    assert_eq!(f.real("delta_c"), law.delta_c_braking(th - tc, q, dl, 0.05));
    assert_eq!(f.set_int("gain_set", 2), OK);
    assert_eq!((f.real("brake_accel"), f.real("delta_c")), (0.0, limited_sched(&law).delta_c(th - tc, q, dl)));
}

fn limited_sched(l: &BacksteppingLaw) -> LimitedBackstepping {
    LimitedBackstepping { law: l.clone(), scheduled: true }
}

/// A step outside the design domain is refused naming the gain_set in effect (3 by default).
#[test]
fn a_step_outside_the_domain_names_the_gain_set_in_effect() {
    for (set, needle) in [(None, "gain_set = 3"), (Some(0), "gain_set = 0"), (Some(2), "gain_set = 2")] {
        let f = F::new();
        if let Some(s) = set {
            assert_eq!(f.set_int("gain_set", s), OK);
        }
        f.init(0.0, None);
        assert_eq!(f.step(0.0, 0.1), ERROR);
        f.assert_error(&["communication step h = 0.1 s is outside the domain", needle, "gains = 0"]);
    }
}

/// gain_set switched to 3 after a step re-designs the braking set for the same step (certified,
/// logged), and back to 2 re-designs the scheduled one: brake_accel follows.
#[test]
fn switching_to_and_from_the_braking_set() {
    let f = F::new();
    assert_eq!(f.set_int("gain_set", 2), OK);
    f.init(0.0, None);
    assert_eq!(f.step(0.0, 0.01), OK);
    assert_eq!((f.int("sampled_rule"), f.real("brake_accel")), (2, 0.0));
    let k2 = f.real("kappa_sampled_1");
    assert_eq!(f.set_int("gain_set", 3), OK);
    assert_eq!(f.step(0.01, 0.01), OK, "{}", f.last_error());
    assert_eq!((f.int("sampled_rule"), f.real("kappa_sampled_1")), (3, 10.0));
    assert!(f.real("brake_accel") > 0.05 && f.real("brake_accel") < 0.15, "{}", f.real("brake_accel"));
    assert_eq!(f.set_int("gain_set", 2), OK);
    assert_eq!((f.real("kappa_sampled_1"), f.real("brake_accel")), (k2, 0.0));
}
