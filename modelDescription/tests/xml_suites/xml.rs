#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Writes the sample table's modelDescription.xml, parses it back with quick-xml and checks the
//! structure. `tests/validate_xml.py` validates the same file with fmpy (XSD + semantic checks).

use crate::common;

use common::INFO;
use lv_model_description::*;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::BTreeMap;

#[derive(Debug)]
struct Node {
    name: String,
    attrs: BTreeMap<String, String>,
    children: Vec<Node>,
}

impl Node {
    fn child(&self, name: &str) -> &Node {
        self.children.iter().find(|c| c.name == name).unwrap_or_else(|| panic!("<{}> has no <{name}>", self.name))
    }
    fn children_named<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Node> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.get(name).map(String::as_str)
    }
    fn names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
}

fn parse(xml: &str) -> Node {
    let mut r = Reader::from_str(xml);
    let mut stack: Vec<Node> = vec![Node { name: "#doc".into(), attrs: BTreeMap::new(), children: vec![] }];
    let mk = |e: &quick_xml::events::BytesStart| Node {
        name: AsRef::<str>::as_ref(&e.name()).to_string(),
        attrs: e
            .attributes()
            .map(|a| {
                let a = a.unwrap();
                (
                    AsRef::<str>::as_ref(&a.key).to_string(),
                    a.normalized_value(quick_xml::XmlVersion::Implicit1_0).unwrap().into_owned(),
                )
            })
            .collect(),
        children: vec![],
    };
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => stack.push(mk(&e)),
            Event::Empty(e) => {
                let n = mk(&e);
                stack.last_mut().unwrap().children.push(n);
            }
            Event::End(_) => {
                let n = stack.pop().unwrap();
                stack.last_mut().unwrap().children.push(n);
            }
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(stack.len(), 1, "unbalanced XML");
    let mut doc = stack.pop().unwrap();
    assert_eq!(doc.children.len(), 1);
    doc.children.pop().unwrap()
}

const DATE: &str = "2024-05-01T12:00:00Z";

/// Writes the sample XML where `validate_xml.py` (or a person) can find it.
#[test]
fn write_sample_file() {
    let xml = to_xml(&INFO, DATE);
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR"));
    std::fs::write(dir.join("sample_modelDescription.xml"), &xml).unwrap();
    if let Ok(p) = std::env::var("LV_MD_XML_OUT") {
        std::fs::write(p, &xml).unwrap();
    }
    let me = ModelInfo { model_exchange: true, ..INFO };
    std::fs::write(dir.join("sample_me_modelDescription.xml"), to_xml(&me, DATE)).unwrap();
    if let Ok(p) = std::env::var("LV_MD_XML_OUT_ME") {
        std::fs::write(p, to_xml(&me, DATE)).unwrap();
    }
}

#[test]
fn root_attributes_and_element_order() {
    let xml = to_xml(&INFO, DATE);
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    let root = parse(&xml);
    assert_eq!(root.name, "fmiModelDescription");
    assert_eq!(root.attr("fmiVersion"), Some("2.0"));
    assert_eq!(root.attr("modelName"), Some("sample_plant"));
    assert_eq!(root.attr("guid"), Some(token(&INFO).as_str()));
    assert_eq!(root.attr("description"), Some("Sample table for the writer's tests <&\"'>"));
    assert_eq!(root.attr("author"), Some("lvfmu"));
    assert_eq!(root.attr("version"), Some("0.1.0"));
    assert!(root.attr("generationTool").unwrap().starts_with("lvfmu "));
    assert_eq!(root.attr("generationDateAndTime"), Some(DATE));
    assert_eq!(root.attr("variableNamingConvention"), Some("flat"));
    assert_eq!(root.attr("numberOfEventIndicators"), Some("0"));
    assert_eq!(
        root.names(),
        ["CoSimulation", "UnitDefinitions", "LogCategories", "DefaultExperiment", "ModelVariables", "ModelStructure"]
    );
    let cs = root.child("CoSimulation");
    assert_eq!(cs.attr("modelIdentifier"), Some("sample_plant"));
    assert_eq!(cs.attr("canHandleVariableCommunicationStepSize"), Some("true"));
    assert_eq!(cs.attr("canGetAndSetFMUstate"), Some("true"));
    assert_eq!(cs.attr("canSerializeFMUstate"), Some("true"));
    assert_eq!(cs.attr("canNotUseMemoryManagementFunctions"), Some("true"));

    let me = parse(&to_xml(&ModelInfo { model_exchange: true, ..INFO }, DATE));
    assert_eq!(&me.names()[..2], ["ModelExchange", "CoSimulation"]);
}

#[test]
fn units_categories_experiment() {
    let root = parse(&to_xml(&INFO, DATE));
    let units: Vec<&Node> = root.child("UnitDefinitions").children_named("Unit").collect();
    assert_eq!(units.iter().map(|u| u.attr("name").unwrap()).collect::<Vec<_>>(), ["rad", "rad/s", "s", "kg.m2"]);
    let rad = units[0];
    assert_eq!(rad.names(), ["BaseUnit", "DisplayUnit"]);
    assert_eq!(rad.child("BaseUnit").attr("rad"), Some("1"));
    let deg = rad.child("DisplayUnit");
    assert_eq!(deg.attr("name"), Some("deg"));
    assert_eq!(deg.attr("factor").unwrap().parse::<f64>().unwrap(), 57.29577951308232);
    let radps = units[1].child("BaseUnit");
    assert_eq!((radps.attr("rad"), radps.attr("s")), (Some("1"), Some("-1")));
    let kgm2 = units[3].child("BaseUnit");
    assert_eq!((kgm2.attr("kg"), kgm2.attr("m"), kgm2.attr("s")), (Some("1"), Some("2"), None));

    let cats: Vec<&str> =
        root.child("LogCategories").children_named("Category").map(|c| c.attr("name").unwrap()).collect();
    assert_eq!(cats, ["logStatusError", "logStatusWarning", "logAll"]);

    let de = root.child("DefaultExperiment");
    assert_eq!(de.attr("startTime").unwrap().parse::<f64>().unwrap(), 0.0);
    assert_eq!(de.attr("stopTime").unwrap().parse::<f64>().unwrap(), 10.0);
    assert_eq!(de.attr("tolerance").unwrap().parse::<f64>().unwrap(), 1e-6);
    assert_eq!(de.attr("stepSize").unwrap().parse::<f64>().unwrap(), 1e-3);
}

#[test]
fn variables_round_trip() {
    let root = parse(&to_xml(&INFO, DATE));
    let svs: Vec<&Node> = root.child("ModelVariables").children_named("ScalarVariable").collect();
    assert_eq!(svs.len(), INFO.variables.len());
    for (sv, v) in svs.iter().zip(INFO.variables) {
        assert_eq!(sv.attr("name"), Some(v.name));
        assert_eq!(sv.attr("valueReference"), Some(v.vr.to_string().as_str()));
        assert_eq!(sv.attr("causality"), Some(v.causality.as_str()));
        assert_eq!(sv.attr("variability"), Some(v.variability.as_str()));
        assert_eq!(sv.attr("initial"), v.initial.map(Initial::as_str));
        assert_eq!(sv.children.len(), 1);
        let t = &sv.children[0];
        assert_eq!(t.name, v.ty.as_str());
        let num = |n: &str| t.attr(n).map(|s| s.parse::<f64>().unwrap());
        match v.ty {
            VarType::Boolean => {
                assert_eq!(t.attr("start"), v.start.map(|s| if s != 0.0 { "true" } else { "false" }))
            }
            _ => {
                assert_eq!(num("start"), v.start, "{}", v.name);
                assert_eq!(num("min"), v.min, "{}", v.name);
                assert_eq!(num("max"), v.max, "{}", v.name);
            }
        }
        assert_eq!(t.attr("unit"), v.unit);
        assert_eq!(t.attr("displayUnit"), v.display_unit);
    }
    // Integer values are written as integers.
    let n_sub = svs[7].child("Integer");
    assert_eq!((n_sub.attr("start"), n_sub.attr("min"), n_sub.attr("max")), (Some("4"), Some("1"), Some("1000")));
}

#[test]
fn model_structure() {
    let root = parse(&to_xml(&INFO, DATE));
    let ms = root.child("ModelStructure");
    assert_eq!(ms.names(), ["Outputs", "InitialUnknowns"]);
    // outputs: theta (index 3, no feedthrough), q (4, not listed: depends on all), saturated (9, on delta_c = 2)
    let outs: Vec<(Option<&str>, Option<&str>)> =
        ms.child("Outputs").children_named("Unknown").map(|u| (u.attr("index"), u.attr("dependencies"))).collect();
    assert_eq!(outs, [(Some("3"), Some("")), (Some("4"), None), (Some("9"), Some("2"))]);
    // initial unknowns: theta (calculated output), omega (calculatedParameter, 7), saturated (9);
    // q is an output with initial="exact": not an initial unknown.
    let init: Vec<&str> =
        ms.child("InitialUnknowns").children_named("Unknown").map(|u| u.attr("index").unwrap()).collect();
    assert_eq!(init, ["3", "7", "9"]);
}

#[test]
fn minimal_table_without_outputs_or_units() {
    static V: [VarDef; 1] = [VarDef {
        name: "k",
        vr: 0,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        start: Some(1.0),
        ..VarDef::DEFAULT
    }];
    let info = ModelInfo { model_name: "m", model_identifier: "m", variables: &V, ..ModelInfo::DEFAULT };
    assert!(check(&info).is_empty(), "{:?}", check(&info));
    let root = parse(&to_xml(&info, ""));
    assert_eq!(root.attr("generationDateAndTime"), None);
    assert_eq!(root.names(), ["CoSimulation", "LogCategories", "ModelVariables", "ModelStructure"]);
    assert!(root.child("ModelStructure").children.is_empty());
}

/// A Model Exchange table: a state output `x` with its derivative `der_x`, a local state `z`
/// with `der_z`, nominals, dependencies, event indicators, directional derivatives.
#[test]
fn model_exchange_states_derivatives_and_structure() {
    static VARS: [VarDef; 6] = [
        VarDef::independent("time", 0, ""),
        VarDef::input("u", 1, 0.0, ""),
        VarDef::output("x", 2, "").nominal(10.0),
        VarDef::local("z", 3, ""),
        VarDef::derivative("der_x", 4, 2, ""),
        VarDef::derivative("der_z", 5, 3, ""),
    ];
    static ME: ModelInfo = ModelInfo {
        model_name: "me",
        model_identifier: "me",
        variables: &VARS,
        outputs_depend_on: &[(2, &[2])],
        model_exchange: true,
        derivatives_depend_on: &[(4, &[3]), (5, &[1, 3])],
        event_indicators: 2,
        provides_directional_derivative: true,
        ..ModelInfo::DEFAULT
    };
    assert!(check(&ME).is_empty(), "{:?}", check(&ME));
    assert_eq!(ME.n_states(), 2);
    assert_eq!(ME.states().map(|(s, d)| (s.name, d.name)).collect::<Vec<_>>(), [("x", "der_x"), ("z", "der_z")]);
    let root = parse(&to_xml(&ME, DATE));
    assert_eq!(root.attr("numberOfEventIndicators"), Some("2"));
    assert_eq!(root.child("ModelExchange").attr("providesDirectionalDerivative"), Some("true"));
    assert_eq!(root.child("CoSimulation").attr("providesDirectionalDerivative"), Some("true"));
    let vars: Vec<&Node> = root.child("ModelVariables").children_named("ScalarVariable").collect();
    assert_eq!(vars[2].child("Real").attr("nominal"), Some("10.0"));
    assert_eq!(vars[4].child("Real").attr("derivative"), Some("3"));
    assert_eq!(vars[5].child("Real").attr("derivative"), Some("4"));
    let ms = root.child("ModelStructure");
    assert_eq!(ms.names(), ["Outputs", "Derivatives", "InitialUnknowns"]);
    let der: Vec<_> =
        ms.child("Derivatives").children_named("Unknown").map(|u| (u.attr("index"), u.attr("dependencies"))).collect();
    assert_eq!(der, [(Some("5"), Some("4")), (Some("6"), Some("2 4"))]);
    let init: Vec<_> =
        ms.child("InitialUnknowns").children_named("Unknown").map(|u| u.attr("index").unwrap()).collect();
    assert_eq!(init, ["3", "4", "5", "6"]);
    // A derivative of a non-state and a bad nominal are reported by name.
    static BAD: [VarDef; 3] = [
        VarDef::fixed("k", 0, 1.0, ""),
        VarDef::derivative("der_k", 1, 0, ""),
        VarDef::output("y", 2, "").nominal(-1.0),
    ];
    let p = check(&ModelInfo {
        model_name: "b",
        model_identifier: "b",
        variables: &BAD,
        model_exchange: true,
        ..ModelInfo::DEFAULT
    });
    assert!(p.iter().any(|m| m.contains("\"der_k\": derivative of \"k\", which is not a continuous Real")), "{p:?}");
    assert!(p.iter().any(|m| m.contains("\"y\": nominal = -1")), "{p:?}");
}
