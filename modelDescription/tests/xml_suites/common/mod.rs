//! A sample table using every feature the writer supports.
#![allow(dead_code)]

use lv_model_description::*;

/// A small XML tree for the tests' structure checks.
pub mod tree;

pub static UNITS: [UnitDef; 4] = [units::RAD, units::RAD_PER_S, units::S, units::KG_M2];

pub static VARS: [VarDef; 10] = [
    VarDef {
        name: "time",
        vr: 0,
        causality: Causality::Independent,
        unit: Some("s"),
        description: "Simulation time",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "delta_c",
        vr: 1,
        causality: Causality::Input,
        start: Some(0.0),
        min: Some(-0.5),
        max: Some(0.5),
        unit: Some("rad"),
        display_unit: Some("deg"),
        description: "Commanded deflection",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "theta",
        vr: 2,
        causality: Causality::Output,
        unit: Some("rad"),
        display_unit: Some("deg"),
        description: "Pitch angle",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "q",
        vr: 3,
        causality: Causality::Output,
        initial: Some(Initial::Exact),
        start: Some(0.0),
        unit: Some("rad/s"),
        description: "Pitch rate",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "tau_a",
        vr: 4,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start: Some(0.02),
        min: Some(0.0),
        unit: Some("s"),
        description: "Actuator time constant (0 = ideal)",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "I0",
        vr: 5,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        start: Some(1.0e5),
        min: Some(1e-9),
        unit: Some("kg.m2"),
        description: "Inertia at t = 0",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "omega",
        vr: 6,
        causality: Causality::CalculatedParameter,
        variability: Variability::Fixed,
        unit: Some("rad/s"),
        description: "Derived bandwidth",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "n_sub",
        vr: 7,
        ty: VarType::Integer,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start: Some(4.0),
        min: Some(1.0),
        max: Some(1000.0),
        description: "Internal substeps per communication step",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "saturated",
        vr: 8,
        ty: VarType::Boolean,
        causality: Causality::Output,
        variability: Variability::Discrete,
        description: "Actuator at its limit",
        ..VarDef::DEFAULT
    },
    VarDef {
        name: "x_int",
        vr: 9,
        causality: Causality::Local,
        initial: Some(Initial::Approx),
        start: Some(0.0),
        description: "An internal value with a guess",
        ..VarDef::DEFAULT
    },
];

pub static INFO: ModelInfo = ModelInfo {
    model_name: "sample_plant",
    model_identifier: "sample_plant",
    description: "Sample table for the writer's tests <&\"'>",
    author: "lvfmu",
    version: "0.1.0",
    variables: &VARS,
    outputs_depend_on: &[(2, &[]), (8, &[1])],
    default_experiment: Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(10.0),
        tolerance: Some(1e-6),
        step_size: Some(1e-3),
    }),
    units: &UNITS,
    model_exchange: false,
    ..ModelInfo::DEFAULT
};
