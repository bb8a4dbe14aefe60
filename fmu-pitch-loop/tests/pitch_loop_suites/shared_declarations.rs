#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The variables lv_pitch_loop has in common with lv_plant and with lv_backstepping are declared
//! once (lv-fmu-decl, `shared(…)` entries): their table entries are equal field by field (name,
//! value reference, type, causality, variability, initial, start, min, max, unit, display unit,
//! nominal, derivative, rule, description), except the fields listed for each, the legitimate
//! differences (each an argument of its lv-fmu-decl function). Every other name the two tables
//! have in common is listed as a different variable. A copied declaration that drifts, a new
//! common variable declared twice, or a listed difference that is gone fails here.

use lv_model_description::{Causality, ModelInfo, VarDef};
use lv_reference::plant::{Plant, PlantState};
use std::collections::BTreeSet;

/// A field that may differ between the two FMUs' entries of a shared variable.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Diff {
    Vr,
    Variability,
    Rule,
    Description,
}
use Diff::*;

/// `b`'s entry with the fields of `diffs` taken from `a`, after checking that they do differ.
fn patched(name: &str, a: &VarDef, b: &VarDef, diffs: &[Diff]) -> VarDef {
    let mut p = *b;
    for d in diffs {
        let differs = match d {
            Vr => a.vr != b.vr,
            Variability => a.variability != b.variability,
            Rule => a.rule != b.rule,
            Description => a.description != b.description,
        };
        assert!(differs, "`{name}`: {d:?} is listed as a difference but is the same in both tables");
        match d {
            Vr => p.vr = a.vr,
            Variability => p.variability = a.variability,
            Rule => p.rule = a.rule,
            Description => p.description = a.description,
        }
    }
    p
}

fn compare(a: &ModelInfo, b: &ModelInfo, shared: &[(&str, &[Diff])], different: &[&str]) -> usize {
    let (an, bn) = (a.model_identifier, b.model_identifier);
    for (name, diffs) in shared {
        let x = a.var_by_name(name).unwrap_or_else(|| panic!("`{name}` missing in {an}"));
        let y = b.var_by_name(name).unwrap_or_else(|| panic!("`{name}` missing in {bn}"));
        assert_eq!(*x, patched(name, x, y, diffs), "`{name}`: the declarations of {an} and {bn} drifted");
    }
    let listed: BTreeSet<&str> = shared.iter().map(|(n, _)| *n).chain(different.iter().copied()).collect();
    assert_eq!(listed.len(), shared.len() + different.len(), "a name listed twice");
    let common: BTreeSet<&str> = a.variables.iter().map(|v| v.name).filter(|n| b.var_by_name(n).is_some()).collect();
    assert_eq!(common, listed, "the names {an} and {bn} have in common are not the listed ones");
    for name in different {
        assert_ne!(a.var_by_name(name), b.var_by_name(name), "`{name}` is listed as different but is the same");
    }
    shared.len()
}

const NONE: &[Diff] = &[];

#[test]
fn the_plant_variables_are_lv_plants() {
    let shared: &[(&str, &[Diff])] = &[
        ("time", NONE),
        ("theta", NONE),
        ("q", NONE),
        // Δ = w + v*(z) here, the actuator state (or Δc with tau_a = 0) in the plant.
        ("delta", &[Description]),
        ("u", NONE),
        ("w", NONE),
        ("delta_sat", NONE),
        ("G", NONE),
        ("mass", NONE),
        ("der_u", NONE),
        ("der_w", NONE),
        ("der_q", NONE),
        ("der_theta", NONE),
        ("lc0", NONE),
        ("lc_rate", NONE),
        ("I0", NONE),
        ("I_rate", NONE),
        ("m0", NONE),
        ("m_rate", NONE),
        ("thrust", NONE),
        // Δ̄ also bounds σ (Eq 35) in the loop.
        ("delta_max", &[Description]),
        // τa > 0 in the loop (no w form for the ideal actuator), ≥ 0 in the plant.
        ("tau_a", &[Rule, Description]),
        ("g", NONE),
        ("theta0", NONE),
        ("q0", NONE),
        // The loop's fifth state starts at Δ0 − v*(z0).
        ("delta0", &[Description]),
        ("u0", NONE),
        ("w0", NONE),
    ];
    // The plant's input Δc (vr 1) is the loop's output Δc = −κ(y) (vr 18).
    let n = compare(lv_pitch_loop::model_info(), lv_plant::model_info(), shared, &["delta_c"]);
    assert_eq!(n, 28);
}

/// The names `parameters_for` sets (one list for both FMUs) are shared parameters of both
/// tables, and every plant parameter of lv_plant but `delta_c_max`.
#[test]
fn parameters_for_sets_the_shared_plant_parameters() {
    let p = Plant::constant_g(2.0, 0.5);
    let set: Vec<&str> =
        lv_fmu_decl::plant::parameters_for(&p, &PlantState::default()).iter().map(|(n, _)| *n).collect();
    for info in [lv_pitch_loop::model_info(), lv_plant::model_info()] {
        for n in &set {
            let v = info.var_by_name(n).unwrap_or_else(|| panic!("`{n}` missing in {}", info.model_identifier));
            assert_eq!(v.causality, Causality::Parameter, "{n}");
        }
    }
    let plant_params: Vec<&str> = lv_plant::model_info()
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter && v.name != "delta_c_max")
        .map(|v| v.name)
        .collect();
    assert_eq!(set, plant_params);
    assert_eq!(
        lv_plant::parameters_for(&p, &PlantState::default()),
        lv_pitch_loop::parameters_for(&p, &PlantState::default())
    );
}

#[test]
fn the_box_and_manual_gains_are_lv_backsteppings() {
    let kappa_manual: Vec<String> = (1..=10).map(|i| format!("kappa_manual_{i}")).collect();
    let kappa: Vec<String> = (1..=10).map(|i| format!("kappa_{i}")).collect();
    // Tunable in lv_backstepping (no design with gains = 1), fixed in the loop (the gains in
    // effect are set at initialization).
    let gain: &[Diff] = &[Variability];
    // The sampled design's domain checked at initialization there, > 0 (a rule) here.
    let bx: &[Diff] = &[Rule, Description];
    let mut shared: Vec<(&str, &[Diff])> = vec![
        ("theta_c", &[Vr]),
        // lv_plant's declaration (lv_fmu_decl::plant::delta_max), at vr 22 in the autopilot.
        ("delta_max", &[Vr, Description]),
        ("G_min", bx),
        ("G_max", bx),
        ("tau_a_min", bx),
        ("tau_a_max", bx),
        ("zeta_min", NONE),
        ("omega_min", NONE),
        ("kp_manual", gain),
        ("kd_manual", gain),
    ];
    shared.extend(kappa_manual.iter().map(|n| (n.as_str(), gain)));
    // Different variables of the same name: the autopilot's own time, its measured inputs Θ, Q,
    // Δ (the loop's outputs), its outputs Δc and y at other vrs, `gains` (default manual in the
    // loop, designed in the autopilot), the gains in effect (other vrs and variabilities).
    let mut different = vec!["time", "theta", "q", "delta", "delta_c", "y", "gains", "kp", "kd"];
    different.extend(kappa.iter().map(String::as_str));
    let n = compare(lv_pitch_loop::model_info(), lv_backstepping::model_info(), &shared, &different);
    assert_eq!(n, 20);
}
