#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use crate::common;

use common::{INFO, VARS};
use lv_model_description::*;

/// Problems of INFO with its variables replaced by `vars` (leaked: tests only).
fn problems_with(vars: Vec<VarDef>) -> Vec<String> {
    let vars: &'static [VarDef] = Box::leak(vars.into_boxed_slice());
    check(&ModelInfo { variables: vars, outputs_depend_on: &[], ..INFO })
}

fn with_var(i: usize, f: impl FnOnce(&mut VarDef)) -> Vec<String> {
    let mut v = VARS.to_vec();
    f(&mut v[i]);
    problems_with(v)
}

fn assert_problem(p: &[String], needles: &[&str]) {
    assert!(p.iter().any(|m| needles.iter().all(|n| m.contains(n))), "no problem containing {needles:?} in {p:#?}");
}

#[test]
fn sample_table_is_clean() {
    assert_eq!(check(&INFO), Vec::<String>::new());
}

#[test]
fn duplicate_names_and_vrs() {
    let p = with_var(3, |v| v.name = "theta");
    assert_problem(&p, &["\"theta\"", "declared twice"]);
    let p = with_var(3, |v| v.vr = 2);
    assert_problem(&p, &["\"q\"", "value reference 2", "\"theta\""]);
}

#[test]
fn illegal_combinations() {
    let p = with_var(1, |v| v.variability = Variability::Fixed);
    assert_problem(&p, &["\"delta_c\"", "causality=\"input\"", "variability=\"fixed\"", "not allowed"]);
    let p = with_var(1, |v| v.initial = Some(Initial::Exact));
    assert_problem(&p, &["\"delta_c\"", "must not have initial"]);
    let p = with_var(4, |v| v.initial = Some(Initial::Approx));
    assert_problem(&p, &["\"tau_a\"", "initial=\"approx\"", "allowed: exact"]);
    let p = with_var(7, |v| v.variability = Variability::Continuous);
    assert_problem(&p, &["\"n_sub\"", "Integer", "cannot be continuous"]);
    let p = with_var(6, |v| v.variability = Variability::Constant);
    assert_problem(&p, &["\"omega\"", "calculatedParameter", "constant"]);
}

#[test]
fn start_required_and_forbidden() {
    let p = with_var(1, |v| v.start = None);
    assert_problem(&p, &["\"delta_c\"", "start value is required"]);
    let p = with_var(4, |v| v.start = None);
    assert_problem(&p, &["\"tau_a\"", "start value is required"]);
    let p = with_var(9, |v| v.start = None); // initial = approx
    assert_problem(&p, &["\"x_int\"", "start value is required", "approx"]);
    let p = with_var(2, |v| v.start = Some(0.0)); // output, initial calculated by default
    assert_problem(&p, &["\"theta\"", "must not have a start value", "calculated"]);
    let p = with_var(6, |v| v.start = Some(1.0));
    assert_problem(&p, &["\"omega\"", "must not have a start value"]);
    let p = with_var(0, |v| v.start = Some(0.0));
    assert_problem(&p, &["\"time\"", "must not have a start value", "independent"]);
}

#[test]
fn ranges() {
    let p = with_var(1, |v| v.start = Some(0.7));
    assert_problem(&p, &["\"delta_c\"", "start = 0.7", "outside", "[-0.5, 0.5]"]);
    let p = with_var(1, |v| v.min = Some(1.0));
    assert_problem(&p, &["\"delta_c\"", "min = 1", "greater than max = 0.5"]);
    let p = with_var(4, |v| v.start = Some(f64::NAN));
    assert_problem(&p, &["\"tau_a\"", "not finite"]);
    let p = with_var(7, |v| v.start = Some(2.5));
    assert_problem(&p, &["\"n_sub\"", "not a 32-bit integer"]);
    let p = with_var(8, |v| v.max = Some(1.0));
    assert_problem(&p, &["\"saturated\"", "Boolean", "no max"]);
}

#[test]
fn units() {
    let p = with_var(2, |v| v.unit = Some("furlong"));
    assert_problem(&p, &["\"theta\"", "unit \"furlong\"", "not declared"]);
    let p = with_var(3, |v| v.display_unit = Some("deg"));
    assert_problem(&p, &["\"q\"", "displayUnit \"deg\"", "\"rad/s\"", "deg/s"]);
    let p = with_var(9, |v| v.display_unit = Some("deg"));
    assert_problem(&p, &["\"x_int\"", "without a unit"]);
    let p = with_var(7, |v| v.unit = Some("s"));
    assert_problem(&p, &["\"n_sub\"", "only Real"]);
    static DUP: [UnitDef; 2] = [units::RAD, units::RAD];
    let p = check(&ModelInfo { units: &DUP, ..INFO });
    assert_problem(&p, &["unit \"rad\"", "declared twice"]);
}

#[test]
fn model_structure_and_misc() {
    let p = check(&ModelInfo { outputs_depend_on: &[(1, &[])], ..INFO });
    assert_problem(&p, &["\"delta_c\"", "not an output"]);
    let p = check(&ModelInfo { outputs_depend_on: &[(2, &[4])], ..INFO });
    assert_problem(&p, &["\"theta\"", "depends on \"tau_a\"", "neither an input nor a continuous state"]);
    let p = check(&ModelInfo { outputs_depend_on: &[(2, &[99])], ..INFO });
    assert_problem(&p, &["\"theta\"", "vr 99"]);
    let p = check(&ModelInfo { model_identifier: "bad id", ..INFO });
    assert_problem(&p, &["modelIdentifier", "C identifier"]);
    let p = check(&ModelInfo { log_categories: &[], ..INFO });
    assert_problem(&p, &["logStatusError", "missing"]);
    let p = check(&ModelInfo { can_get_and_set_fmu_state: false, ..INFO });
    assert_problem(&p, &["canSerializeFMUstate"]);
    let p = check(&ModelInfo {
        default_experiment: Some(DefaultExperiment {
            start_time: Some(1.0),
            stop_time: Some(0.0),
            tolerance: None,
            step_size: Some(0.0),
        }),
        ..INFO
    });
    assert_problem(&p, &["stopTime = 0", "startTime = 1"]);
    assert_problem(&p, &["stepSize"]);
}

#[test]
fn effective_initial_defaults() {
    assert_eq!(VARS[2].effective_initial(), Some(Initial::Calculated));
    assert_eq!(VARS[1].effective_initial(), Some(Initial::Exact));
    assert_eq!(VARS[0].effective_initial(), None);
    assert_eq!(VARS[6].effective_initial(), Some(Initial::Calculated));
    assert_eq!(VARS[4].effective_initial(), Some(Initial::Exact));
}

#[test]
fn token_is_guid_shaped_deterministic_and_sensitive() {
    let t = token(&INFO);
    assert_eq!(t.len(), 38);
    let inner = &t[1..37];
    assert!(t.starts_with('{') && t.ends_with('}'));
    let groups: Vec<&str> = inner.split('-').collect();
    assert_eq!(groups.iter().map(|g| g.len()).collect::<Vec<_>>(), vec![8, 4, 4, 4, 12]);
    assert!(inner.chars().all(|c| c == '-' || c.is_ascii_hexdigit() && !c.is_ascii_uppercase()));
    assert_eq!(t, token(&INFO));

    let mut seen = std::collections::HashSet::new();
    seen.insert(t.clone());
    // Each of these small interface changes must give a new token.
    type Change = Box<dyn Fn(&mut VarDef)>;
    let changes: Vec<Change> = vec![
        Box::new(|v| v.name = "delta_cmd"),
        Box::new(|v| v.vr = 100),
        Box::new(|v| v.max = Some(0.6)),
        Box::new(|v| v.min = None),
        Box::new(|v| v.start = Some(0.1)),
        Box::new(|v| v.description = "Commanded deflection."),
        Box::new(|v| v.display_unit = None),
    ];
    for c in &changes {
        let mut vars = VARS.to_vec();
        c(&mut vars[1]);
        let vars: &'static [VarDef] = Box::leak(vars.into_boxed_slice());
        let t2 = token(&ModelInfo { variables: vars, ..INFO });
        assert!(seen.insert(t2), "token did not change");
    }
    for info in [
        ModelInfo { model_name: "other", ..INFO },
        ModelInfo { version: "0.1.1", ..INFO },
        ModelInfo { can_serialize: false, ..INFO },
        ModelInfo { outputs_depend_on: &[(2, &[1]), (8, &[1])], ..INFO },
        ModelInfo { units: &[], ..INFO },
    ] {
        assert!(seen.insert(token(&info)), "token did not change for {}", info.model_name);
    }
}
