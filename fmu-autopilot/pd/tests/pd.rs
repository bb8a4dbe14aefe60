#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The PD FMU through lv-fmi2's generic glue functions, alone and in a closed loop with the
//! plant FMU.

#[path = "../../../fmu-plant/tests/support/mod.rs"]
mod support;

use lv_pd::{documentation_html, model_info, PdFmu};
use lv_plant::PlantFmu;
use lv_reference::autopilot::Pd;
use lv_reference::case_study::Gains;
use lv_reference::design::Variant;
use lv_reference::guidance::{Command, PitchProgram};
use lv_reference::integrate::{Dopri5, Tolerances};
use lv_reference::plant::{Plant, PlantState};
use lv_reference::sim::{simulate_sampled, ClosedLoop, Trajectory};
use support::*;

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

/// Plant FMU + PD FMU through the glue (Gauss–Seidel at each communication point: plant outputs
/// → PD inputs → delta_c → plant input; then both step), recorded like `simulate_sampled`.
fn cosimulate(tau: f64, theta0: f64, command: Command, t_end: f64, h: f64) -> Vec<[f64; 11]> {
    let plant = Fmu::<PlantFmu>::new();
    let pd = F::new();
    plant.set_ok("tau_a", tau);
    plant.set_ok("theta0", theta0);
    plant.init(0.0, Some(t_end));
    pd.init(0.0, Some(t_end));
    let steps = (t_end / h).round() as usize;
    let mut rows = Vec::with_capacity(steps + 1);
    let mut t = 0.0;
    for k in 0..=steps {
        let (theta, q) = (plant.real("theta"), plant.real("q"));
        let tc = command.theta_c(t);
        pd.set_ok("theta", theta);
        pd.set_ok("q", q);
        pd.set_ok("theta_c", tc);
        let dc = pd.real("delta_c");
        plant.set_ok("delta_c", dc);
        let r = |n: &str| plant.real(n);
        rows.push([t, theta, q, r("delta"), r("delta_sat"), dc, tc, r("u"), r("w"), r("G"), r("mass")]);
        if k == steps {
            break;
        }
        assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
        assert_eq!(pd.step(t, h), OK, "{}", pd.last_error());
        t = if k + 1 == steps { t_end } else { (k + 1) as f64 * h };
    }
    rows
}

fn max_diff(a: &[[f64; 11]], b: &Trajectory) -> f64 {
    assert_eq!(a.len(), b.rows.len());
    let mut m: f64 = 0.0;
    for (x, y) in a.iter().zip(&b.rows) {
        for (i, (p, q)) in x.iter().zip(y).enumerate() {
            let scale = if i == 7 || i == 8 || i == 10 { p.abs().max(1.0) } else { 1.0 };
            m = m.max((p - q).abs() / scale);
        }
    }
    m
}

#[test]
fn closed_loop_with_the_plant_matches_simulate_sampled() {
    let g = Gains::case_study(Variant::Paper);
    let command = Command::Program(PitchProgram::default());
    for (tau, theta0) in [(0.0, 0.0), (0.3, 0.2)] {
        let (t_end, h) = (30.0, 0.01);
        let fmu = cosimulate(tau, theta0, command, t_end, h);
        let pd: Pd = g.pd;
        let lp = ClosedLoop { plant: Plant::time_varying(1.15e4, tau), autopilot: &pd, command };
        let x0 = PlantState { theta: theta0, ..Default::default() };
        let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let mut ai = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let reference = simulate_sampled(&lp, &x0, t_end, h, &mut pi, &mut ai);
        assert!(reference.error.is_none());
        let d = max_diff(&fmu, &reference);
        assert!(d <= 1e-12, "tau_a = {tau}: max difference {d:e}");
        // The loop does track (sanity): within 0.5 deg of the program at the end.
        let last = fmu.last().unwrap();
        assert!((last[1] - last[6]).abs() < 0.5f64.to_radians(), "{last:?}");
        // For the record: simulate_sampled with one Dopri5 kept across steps reuses the FSAL
        // derivative computed with the previous step's Δc (Dopri5 only checks t and x).
        let tol = Tolerances { rtol: lv_plant::RTOL, atol: lv_plant::ATOL, ..Tolerances::default() };
        let mut p2 = Dopri5::new(tol);
        let mut a2 = Dopri5::new(tol);
        let kept = simulate_sampled(&lp, &x0, t_end, h, &mut p2, &mut a2);
        println!(
            "tau_a = {tau}: FMU vs simulate_sampled(fresh Dopri5 per step) {d:e}; vs one Dopri5 kept across steps {:e}",
            max_diff(&fmu, &kept)
        );
    }
}
