#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The FMI 3.0 writer: structure of `to_xml3` on the sample table and on a hand-built Model
//! Exchange + Co-Simulation table, the round trip of every number, `derivative` and
//! `dependencies` as value references, `check3`'s FMI 3.0 rules, and fmpy's validation of the
//! XML (`tests/validate_xml.py`, as the 2.0 tests run it).

use crate::common;

use common::tree::{parse, Node};
use common::INFO;
use lv_model_description::*;

const DATE: &str = "2024-05-01T12:00:00Z";

static ME_UNITS: [UnitDef; 3] = [units::RAD, units::RAD_PER_S, units::S];

/// Value references deliberately out of table order (and with gaps), so that an index written
/// where a value reference belongs shows.
static ME_VARS: [VarDef; 11] = [
    VarDef::independent("time", 0, "Simulation time").unit("s"),
    VarDef::input("u", 5, 0.125, "Command").range(-0.5, 0.5).unit("rad").display("deg"),
    VarDef::output("x", 7, "Angle (a state)").unit("rad").display("deg").nominal(0.3),
    VarDef::local("z", 3, "Rate (a state with an exact start)").initial(Initial::Exact).start(0.25).unit("rad/s"),
    VarDef::derivative("der_x", 20, 7, "dx/dt").unit("rad/s"),
    VarDef::derivative("der_z", 21, 3, "dz/dt"),
    VarDef::fixed("n", 30, 3.0, "Substeps").of_type(VarType::Integer).range(-2.0, 10.0),
    VarDef::output("flag", 31, "At the limit").of_type(VarType::Boolean).variability(Variability::Discrete),
    VarDef::fixed("on", 32, 1.0, "Enabled").of_type(VarType::Boolean),
    VarDef::tunable("k", 40, 0.1 + 0.2, "Gain").min(1e-300).max(1.7976931348623157e308),
    VarDef::calculated("w", 41, "Bandwidth").unit("rad/s"),
];

static ME: ModelInfo = ModelInfo {
    model_name: "me3",
    model_identifier: "me3",
    description: "ME + CS table <&>",
    author: "lvfmu",
    variables: &ME_VARS,
    outputs_depend_on: &[(7, &[7]), (31, &[5])],
    model_exchange: true,
    derivatives_depend_on: &[(20, &[3]), (21, &[7, 5, 3, 5])],
    provides_directional_derivative: true,
    default_experiment: Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(2.5),
        tolerance: Some(1e-8),
        step_size: None,
    }),
    units: &ME_UNITS,
    ..ModelInfo::DEFAULT
};

/// Writes the sample XMLs where `validate_xml.py` (or a person) can find them.
#[test]
fn write_sample_file() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    let cs = to_xml3(&INFO, DATE);
    let me = to_xml3(&ME, DATE);
    std::fs::write(dir.join("sample_modelDescription3.xml"), &cs).unwrap();
    std::fs::write(dir.join("sample_me_modelDescription3.xml"), &me).unwrap();
    if let Ok(p) = std::env::var("LV_MD_XML3_OUT") {
        std::fs::write(p, &cs).unwrap();
    }
    if let Ok(p) = std::env::var("LV_MD_XML3_OUT_ME") {
        std::fs::write(p, &me).unwrap();
    }
}

#[test]
fn tables_are_clean_for_both_versions() {
    for info in [&INFO, &ME] {
        assert_eq!(check(info), Vec::<String>::new(), "{}", info.model_name);
        assert_eq!(check3(info), Vec::<String>::new(), "{}", info.model_name);
    }
}

#[test]
fn root_and_interface_attributes() {
    let xml = to_xml3(&ME, DATE);
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    let root = parse(&xml);
    assert_eq!(root.name, "fmiModelDescription");
    assert_eq!(
        root.attr_order,
        [
            "fmiVersion",
            "modelName",
            "instantiationToken",
            "description",
            "author",
            "version",
            "generationTool",
            "generationDateAndTime",
            "variableNamingConvention"
        ]
    );
    assert_eq!(root.attr("fmiVersion"), Some("3.0"));
    assert_eq!(root.attr("instantiationToken"), Some(token(&ME).as_str()));
    assert_eq!(root.attr("description"), Some("ME + CS table <&>"));
    assert_eq!(root.attr("generationDateAndTime"), Some(DATE));
    assert_eq!(root.attr("variableNamingConvention"), Some("flat"));
    assert_eq!(root.attr("guid"), None);
    assert_eq!(root.attr("numberOfEventIndicators"), None);
    assert_eq!(
        root.names(),
        [
            "ModelExchange",
            "CoSimulation",
            "UnitDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    // The same token as the 2.0 guid.
    assert_eq!(parse(&to_xml(&ME, DATE)).attr("guid"), root.attr("instantiationToken"));

    let common = [
        ("modelIdentifier", "me3"),
        ("needsExecutionTool", "false"),
        ("canBeInstantiatedOnlyOncePerProcess", "false"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        ("providesDirectionalDerivatives", "true"),
        ("providesAdjointDerivatives", "true"),
    ];
    let me = root.child("ModelExchange");
    let mut want: Vec<(&str, &str)> = common.to_vec();
    want.push(("needsCompletedIntegratorStep", "false"));
    assert_eq!(me.attr_order, want.iter().map(|(k, _)| *k).collect::<Vec<_>>());
    for (k, v) in &want {
        assert_eq!(me.attr(k), Some(*v), "ModelExchange {k}");
    }
    let cs = root.child("CoSimulation");
    let mut want: Vec<(&str, &str)> = common.to_vec();
    want.extend([
        ("canHandleVariableCommunicationStepSize", "true"),
        ("providesIntermediateUpdate", "false"),
        ("canReturnEarlyAfterIntermediateUpdate", "false"),
        ("hasEventMode", "true"),
    ]);
    assert_eq!(cs.attr_order, want.iter().map(|(k, _)| *k).collect::<Vec<_>>());
    for (k, v) in &want {
        assert_eq!(cs.attr(k), Some(*v), "CoSimulation {k}");
    }

    // Co-Simulation only, without directional derivatives, FMU state or variable steps.
    let cs_only = ModelInfo {
        model_exchange: false,
        variables: &INFO.variables[..1],
        outputs_depend_on: &[],
        can_get_and_set_fmu_state: false,
        can_serialize: false,
        can_handle_variable_step: false,
        ..INFO
    };
    let root = parse(&to_xml3(&cs_only, ""));
    assert_eq!(root.attr("generationDateAndTime"), None);
    assert_eq!(root.names()[0], "CoSimulation");
    let cs = root.child("CoSimulation");
    for k in [
        "canGetAndSetFMUState",
        "canSerializeFMUState",
        "providesDirectionalDerivatives",
        "providesAdjointDerivatives",
        "canHandleVariableCommunicationStepSize",
    ] {
        assert_eq!(cs.attr(k), Some("false"), "{k}");
    }
}

#[test]
fn units_categories_experiment_as_in_2_0() {
    let r3 = parse(&to_xml3(&ME, DATE));
    let r2 = parse(&to_xml(&ME, DATE));
    for name in ["UnitDefinitions", "LogCategories", "DefaultExperiment"] {
        assert_eq!(format!("{:?}", r3.child(name)), format!("{:?}", r2.child(name)), "{name}");
    }
    let units: Vec<&Node> = r3.child("UnitDefinitions").children_named("Unit").collect();
    assert_eq!(units.iter().map(|u| u.attr("name").unwrap()).collect::<Vec<_>>(), ["rad", "rad/s", "s"]);
    assert_eq!(units[0].names(), ["BaseUnit", "DisplayUnit"]);
    assert_eq!(units[0].child("DisplayUnit").attr("name"), Some("deg"));
    assert_eq!(units[0].child("DisplayUnit").attr("factor").unwrap().parse::<f64>().unwrap(), units::DEG_PER_RAD);
    let b = units[1].child("BaseUnit");
    assert_eq!((b.attr("rad"), b.attr("s")), (Some("1"), Some("-1")));
    let de = r3.child("DefaultExperiment");
    assert_eq!(de.attr_order, ["startTime", "stopTime", "tolerance"]);
    assert_eq!(de.attr("tolerance").unwrap().parse::<f64>().unwrap(), 1e-8);
}

/// Every variable: element by type, attributes in XSD order, every number parsed back to the
/// same f64, Integer values as integers, Boolean start as true/false.
fn assert_variables_round_trip(info: &ModelInfo) {
    let root = parse(&to_xml3(info, DATE));
    let mv = root.child("ModelVariables");
    assert_eq!(mv.children.len(), info.variables.len());
    // Attribute order of fmi3Float64 / fmi3Int32 / fmi3Boolean (XSD derivation order).
    let order = [
        "name",
        "valueReference",
        "description",
        "causality",
        "variability",
        "initial",
        "unit",
        "displayUnit",
        "min",
        "max",
        "nominal",
        "start",
        "derivative",
    ];
    for (e, v) in mv.children.iter().zip(info.variables) {
        let want = match v.ty {
            VarType::Real => "Float64",
            VarType::Integer => "Int32",
            VarType::Boolean => "Boolean",
        };
        assert_eq!(e.name, want, "{}", v.name);
        assert!(e.children.is_empty());
        let pos: Vec<usize> = e.attr_order.iter().map(|a| order.iter().position(|o| o == a).unwrap()).collect();
        assert!(pos.windows(2).all(|w| w[0] < w[1]), "{}: {:?}", v.name, e.attr_order);
        assert_eq!(e.attr("name"), Some(v.name));
        assert_eq!(e.attr("valueReference"), Some(v.vr.to_string().as_str()));
        assert_eq!(e.attr("description"), Some(v.description).filter(|d| !d.is_empty()));
        assert_eq!(e.attr("causality"), Some(v.causality.as_str()));
        assert_eq!(e.attr("variability"), Some(v.variability.as_str()));
        assert_eq!(e.attr("initial"), v.initial.map(Initial::as_str));
        let num = |n: &str| e.attr(n).map(|s| s.parse::<f64>().unwrap());
        match v.ty {
            VarType::Real => {
                for (n, x) in [("start", v.start), ("min", v.min), ("max", v.max), ("nominal", v.nominal)] {
                    assert_eq!(num(n).map(f64::to_bits), x.map(f64::to_bits), "{}.{n}", v.name);
                }
                assert_eq!(e.attr("unit"), v.unit);
                assert_eq!(e.attr("displayUnit"), v.display_unit);
                assert_eq!(e.attr("derivative"), v.derivative.map(|s| s.to_string()).as_deref());
            }
            VarType::Integer => {
                for (n, x) in [("start", v.start), ("min", v.min), ("max", v.max)] {
                    assert_eq!(e.attr(n).map(|s| s.parse::<i32>().unwrap()), x.map(|x| x as i32), "{}.{n}", v.name);
                }
            }
            VarType::Boolean => {
                assert_eq!(e.attr("start"), v.start.map(|s| if s != 0.0 { "true" } else { "false" }));
                assert_eq!((e.attr("min"), e.attr("max")), (None, None));
            }
        }
        if v.causality == Causality::Independent {
            assert_eq!((e.attr("start"), e.attr("initial")), (None, None));
        }
    }
}

#[test]
fn variables_round_trip() {
    assert_variables_round_trip(&INFO);
    assert_variables_round_trip(&ME);
    let root = parse(&to_xml3(&ME, DATE));
    let by_name = |n: &str| root.child("ModelVariables").children.iter().find(|e| e.attr("name") == Some(n)).unwrap();
    assert_eq!(by_name("k").attr("start"), Some("0.30000000000000004"));
    assert_eq!(by_name("n").attr("min"), Some("-2"));
    assert_eq!(by_name("n").attr("start"), Some("3"));
    assert_eq!(by_name("on").attr("start"), Some("true"));
    assert_eq!(by_name("u").attr("displayUnit"), Some("deg"));
    assert_eq!(by_name("x").attr("nominal"), Some("0.3"));
    // `derivative` is the state's value reference (x: vr 7, index 3; z: vr 3, index 4).
    assert_eq!(by_name("der_x").attr("derivative"), Some("7"));
    assert_eq!(by_name("der_z").attr("derivative"), Some("3"));
}

fn structure(info: &ModelInfo) -> Vec<(String, String, Option<String>)> {
    let root = parse(&to_xml3(info, DATE));
    root.child("ModelStructure")
        .children
        .iter()
        .map(|u| {
            (u.name.clone(), u.attr("valueReference").unwrap().to_string(), u.attr("dependencies").map(str::to_string))
        })
        .collect()
}

#[test]
fn model_structure_uses_value_references() {
    let s = |e: &str, vr: &str, d: Option<&str>| (e.to_string(), vr.to_string(), d.map(str::to_string));
    assert_eq!(
        structure(&ME),
        [
            // outputs in table order; dependencies as value references, sorted, once each
            s("Output", "7", Some("7")),
            s("Output", "31", Some("5")),
            // the state derivatives in table order (the state vector order)
            s("ContinuousStateDerivative", "20", Some("3")),
            s("ContinuousStateDerivative", "21", Some("3 5 7")),
            // calculated output x (also a state), both derivatives, calculated parameter w,
            // the calculated discrete output flag; not z (a state with initial="exact")
            s("InitialUnknown", "7", None),
            s("InitialUnknown", "20", None),
            s("InitialUnknown", "21", None),
            s("InitialUnknown", "31", None),
            s("InitialUnknown", "41", None),
        ]
    );
    // Sample table (CS only): theta (vr 2) depends on nothing, q (3) not listed = on all,
    // saturated (8) on delta_c (1); initial unknowns theta, omega (calculatedParameter), saturated.
    assert_eq!(
        structure(&INFO),
        [
            s("Output", "2", Some("")),
            s("Output", "3", None),
            s("Output", "8", Some("1")),
            s("InitialUnknown", "2", None),
            s("InitialUnknown", "6", None),
            s("InitialUnknown", "8", None),
        ]
    );
    // A derivative with initial="exact" is no initial unknown in FMI 3.0 (its state, exact
    // too, neither), whereas the 2.0 writer's list (ModelInfo::initial_unknowns) has it.
    static EXACT: [VarDef; 3] = [
        VarDef::independent("time", 0, ""),
        VarDef::local("s", 1, "").initial(Initial::Exact).start(1.0),
        VarDef::derivative("der_s", 2, 1, "").initial(Initial::Exact).start(0.0),
    ];
    let exact = ModelInfo {
        model_name: "e",
        model_identifier: "e",
        variables: &EXACT,
        model_exchange: true,
        ..ModelInfo::DEFAULT
    };
    assert!(check3(&exact).is_empty(), "{:?}", check3(&exact));
    assert_eq!(structure(&exact), [s("ContinuousStateDerivative", "2", None)]);
}

#[test]
fn exactly_one_independent_variable() {
    let one_message = |p: Vec<String>, n: usize| {
        let hits: Vec<&String> = p.iter().filter(|m| m.contains("causality=\"independent\"")).collect();
        assert_eq!(hits.len(), 1, "{p:#?}");
        assert!(hits[0].starts_with(&format!("{n} variables")) && hits[0].contains("exactly one"), "{}", hits[0]);
    };
    // None: fine for 2.0, not for 3.0.
    let none = ModelInfo { variables: &INFO.variables[1..], ..INFO };
    assert!(check(&none).is_empty(), "{:?}", check(&none));
    one_message(check3(&none), 0);
    // Two: both refuse it.
    let mut two = INFO.variables.to_vec();
    two.push(VarDef::independent("time2", 99, ""));
    let two = ModelInfo { variables: Box::leak(two.into_boxed_slice()), ..INFO };
    assert!(check(&two).iter().any(|m| m.contains("at most one")), "{:?}", check(&two));
    one_message(check3(&two), 2);
    // The independent variable must be Real (Float64).
    let mut int_time = INFO.variables.to_vec();
    int_time[0] = VarDef::independent("time", 0, "").of_type(VarType::Integer);
    let p = check3(&ModelInfo { variables: Box::leak(int_time.into_boxed_slice()), ..INFO });
    assert!(p.iter().any(|m| m.contains("\"time\"") && m.contains("Float64")), "{p:?}");
}

#[test]
fn event_indicators_are_refused_by_check3() {
    let ei = ModelInfo { event_indicators: 2, ..ME };
    assert!(check(&ei).is_empty(), "{:?}", check(&ei));
    let p = check3(&ei);
    assert_eq!(p.len(), 1, "{p:?}");
    assert!(p[0].contains("event_indicators = 2") && p[0].contains("FMI 3.0"), "{}", p[0]);
}

#[test]
fn check3_names_fmi_3_in_the_combination_rule() {
    let mut v = ME_VARS.to_vec();
    v[1] = VarDef::input("u", 5, 0.0, "").variability(Variability::Fixed);
    let info = ModelInfo {
        variables: Box::leak(v.into_boxed_slice()),
        outputs_depend_on: &[],
        derivatives_depend_on: &[],
        ..ME
    };
    assert!(check(&info).iter().any(|m| m.contains("not allowed by FMI 2.0")), "{:?}", check(&info));
    assert!(check3(&info).iter().any(|m| m.contains("not allowed by FMI 3.0")), "{:?}", check3(&info));
}

/// fmpy (XSD + semantic checks) through `tests/validate_xml.py`, as the FMU crates' 2.0 test
/// runs it (`lv_fmu_tests::glue::check_and_validate_xml`): `python3` from PATH; prints SKIPPED
/// and passes only when python3 or fmpy is not available; fails on any problem fmpy reports.
#[test]
fn fmpy_validates_the_sample_tables() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("xml3-fmpy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut files = Vec::new();
    for (name, info) in [("cs", &INFO), ("me", &ME)] {
        let f = dir.join(format!("{name}_modelDescription3.xml"));
        std::fs::write(&f, to_xml3(info, DATE)).unwrap();
        files.push(f);
    }
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/validate_xml.py");
    match std::process::Command::new("python3").arg(script).args(&files).output() {
        Err(e) => println!("SKIPPED: python3 not available ({e}); the XML was not validated by fmpy"),
        Ok(out) => {
            let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
            match out.status.code() {
                Some(0) => println!("{text}"),
                Some(2) if text.contains("SKIPPED") => println!("{text}"),
                _ => panic!("validate_xml.py failed:\n{text}"),
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
