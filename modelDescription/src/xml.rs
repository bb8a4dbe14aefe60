//! `modelDescription.xml` writer (quick-xml's event writer, in the FMI 2.0 XSD element order).

use crate::{token, Causality, ModelInfo, VarType};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use std::io;

/// Shortest text that parses back to the same `f64` (valid `xs:double`; the table's numbers
/// are finite, see [`crate::check`]).
pub(crate) fn real(x: f64) -> String {
    if x.is_nan() {
        "NaN".to_string()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.to_string()
    } else {
        format!("{x:?}")
    }
}

fn bool_str(b: bool) -> &'static str {
    if b {
        "true"
    } else {
        "false"
    }
}

struct X {
    w: Writer<Vec<u8>>,
}

impl X {
    fn open(&mut self, e: BytesStart<'_>) -> io::Result<()> {
        self.w.write_event(Event::Start(e))
    }
    fn close(&mut self, name: &str) -> io::Result<()> {
        self.w.write_event(Event::End(BytesEnd::new(name)))
    }
    fn empty(&mut self, e: BytesStart<'_>) -> io::Result<()> {
        self.w.write_event(Event::Empty(e))
    }
}

fn el(name: &str) -> BytesStart<'_> {
    BytesStart::new(name)
}

fn write_all(info: &ModelInfo, generation_date: &str) -> io::Result<Vec<u8>> {
    let mut x = X { w: Writer::new_with_indent(Vec::with_capacity(16 * 1024), b' ', 2) };
    x.w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;

    let guid = token(info);
    let tool = format!("lvfmu {}", env!("CARGO_PKG_VERSION"));
    let mut root = el("fmiModelDescription");
    root.push_attribute(("fmiVersion", "2.0"));
    root.push_attribute(("modelName", info.model_name));
    root.push_attribute(("guid", guid.as_str()));
    if !info.description.is_empty() {
        root.push_attribute(("description", info.description));
    }
    if !info.author.is_empty() {
        root.push_attribute(("author", info.author));
    }
    if !info.version.is_empty() {
        root.push_attribute(("version", info.version));
    }
    root.push_attribute(("generationTool", tool.as_str()));
    if !generation_date.is_empty() {
        root.push_attribute(("generationDateAndTime", generation_date));
    }
    root.push_attribute(("variableNamingConvention", "flat"));
    root.push_attribute(("numberOfEventIndicators", info.event_indicators.to_string().as_str()));
    x.open(root)?;

    let state = bool_str(info.can_get_and_set_fmu_state);
    let ser = bool_str(info.can_serialize);
    let dd = bool_str(info.provides_directional_derivative);
    if info.model_exchange {
        let mut me = el("ModelExchange");
        me.push_attribute(("modelIdentifier", info.model_identifier));
        me.push_attribute(("canNotUseMemoryManagementFunctions", "true"));
        me.push_attribute(("canGetAndSetFMUstate", state));
        me.push_attribute(("canSerializeFMUstate", ser));
        me.push_attribute(("providesDirectionalDerivative", dd));
        x.empty(me)?;
    }
    let mut cs = el("CoSimulation");
    cs.push_attribute(("modelIdentifier", info.model_identifier));
    cs.push_attribute(("needsExecutionTool", "false"));
    cs.push_attribute(("canHandleVariableCommunicationStepSize", bool_str(info.can_handle_variable_step)));
    cs.push_attribute(("canInterpolateInputs", "false"));
    cs.push_attribute(("maxOutputDerivativeOrder", "0"));
    cs.push_attribute(("canRunAsynchronuously", "false"));
    cs.push_attribute(("canBeInstantiatedOnlyOncePerProcess", "false"));
    cs.push_attribute(("canNotUseMemoryManagementFunctions", "true"));
    cs.push_attribute(("canGetAndSetFMUstate", state));
    cs.push_attribute(("canSerializeFMUstate", ser));
    cs.push_attribute(("providesDirectionalDerivative", dd));
    x.empty(cs)?;

    if !info.units.is_empty() {
        x.open(el("UnitDefinitions"))?;
        for u in info.units {
            let mut ue = el("Unit");
            ue.push_attribute(("name", u.name));
            x.open(ue)?;
            let mut b = el("BaseUnit");
            let e = &u.base;
            for (n, v) in [
                ("kg", e.kg),
                ("m", e.m),
                ("s", e.s),
                ("A", e.a),
                ("K", e.k),
                ("mol", e.mol),
                ("cd", e.cd),
                ("rad", e.rad),
            ] {
                if v != 0 {
                    b.push_attribute((n, v.to_string().as_str()));
                }
            }
            if u.factor != 1.0 {
                b.push_attribute(("factor", real(u.factor).as_str()));
            }
            if u.offset != 0.0 {
                b.push_attribute(("offset", real(u.offset).as_str()));
            }
            x.empty(b)?;
            for d in u.display_units {
                let mut de = el("DisplayUnit");
                de.push_attribute(("name", d.name));
                if d.factor != 1.0 {
                    de.push_attribute(("factor", real(d.factor).as_str()));
                }
                if d.offset != 0.0 {
                    de.push_attribute(("offset", real(d.offset).as_str()));
                }
                x.empty(de)?;
            }
            x.close("Unit")?;
        }
        x.close("UnitDefinitions")?;
    }

    if !info.log_categories.is_empty() {
        x.open(el("LogCategories"))?;
        for c in info.log_categories {
            let mut ce = el("Category");
            ce.push_attribute(("name", c.name));
            if !c.description.is_empty() {
                ce.push_attribute(("description", c.description));
            }
            x.empty(ce)?;
        }
        x.close("LogCategories")?;
    }

    if let Some(d) = &info.default_experiment {
        let mut de = el("DefaultExperiment");
        for (n, v) in [
            ("startTime", d.start_time),
            ("stopTime", d.stop_time),
            ("tolerance", d.tolerance),
            ("stepSize", d.step_size),
        ] {
            if let Some(v) = v {
                de.push_attribute((n, real(v).as_str()));
            }
        }
        x.empty(de)?;
    }

    x.open(el("ModelVariables"))?;
    for (i, v) in info.variables.iter().enumerate() {
        x.w.write_event(Event::Comment(quick_xml::events::BytesText::new(&format!(" Index {} ", i + 1))))?;
        let mut sv = el("ScalarVariable");
        sv.push_attribute(("name", v.name));
        sv.push_attribute(("valueReference", v.vr.to_string().as_str()));
        if !v.description.is_empty() {
            sv.push_attribute(("description", v.description));
        }
        sv.push_attribute(("causality", v.causality.as_str()));
        sv.push_attribute(("variability", v.variability.as_str()));
        if let Some(ini) = v.initial {
            sv.push_attribute(("initial", ini.as_str()));
        }
        x.open(sv)?;
        let derivative_of = v.derivative.and_then(|s| info.index_of(s)).map(|i| i.to_string());
        let mut t = el(v.ty.as_str());
        match v.ty {
            VarType::Real => {
                if let Some(u) = v.unit {
                    t.push_attribute(("unit", u));
                }
                if let Some(d) = v.display_unit {
                    t.push_attribute(("displayUnit", d));
                }
                if let Some(i) = &derivative_of {
                    t.push_attribute(("derivative", i.as_str()));
                }
                if let Some(m) = v.min {
                    t.push_attribute(("min", real(m).as_str()));
                }
                if let Some(m) = v.max {
                    t.push_attribute(("max", real(m).as_str()));
                }
                if let Some(s) = v.start {
                    t.push_attribute(("start", real(s).as_str()));
                }
                if let Some(n) = v.nominal {
                    t.push_attribute(("nominal", real(n).as_str()));
                }
            }
            VarType::Integer => {
                // check() guarantees integral values within i32; `as` saturates otherwise.
                for (n, val) in [("min", v.min), ("max", v.max), ("start", v.start)] {
                    if let Some(m) = val {
                        t.push_attribute((n, (m as i64).to_string().as_str()));
                    }
                }
            }
            VarType::Boolean => {
                if let Some(s) = v.start {
                    t.push_attribute(("start", bool_str(s != 0.0)));
                }
            }
        }
        x.empty(t)?;
        x.close("ScalarVariable")?;
    }
    x.close("ModelVariables")?;

    x.open(el("ModelStructure"))?;
    let outputs: Vec<(usize, &crate::VarDef)> = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (i + 1, v))
        .collect();
    if !outputs.is_empty() {
        x.open(el("Outputs"))?;
        for (index, v) in &outputs {
            let mut u = el("Unknown");
            u.push_attribute(("index", index.to_string().as_str()));
            if let Some((_, deps)) = info.outputs_depend_on.iter().find(|(o, _)| *o == v.vr) {
                let mut idx: Vec<usize> = deps.iter().filter_map(|d| info.index_of(*d)).collect();
                idx.sort_unstable();
                idx.dedup();
                let s: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
                u.push_attribute(("dependencies", s.join(" ").as_str()));
            }
            x.empty(u)?;
        }
        x.close("Outputs")?;
    }
    let derivatives: Vec<(usize, &crate::VarDef)> =
        info.variables.iter().enumerate().filter(|(_, v)| v.derivative.is_some()).map(|(i, v)| (i + 1, v)).collect();
    if !derivatives.is_empty() {
        x.open(el("Derivatives"))?;
        for (index, v) in &derivatives {
            let mut u = el("Unknown");
            u.push_attribute(("index", index.to_string().as_str()));
            if let Some((_, deps)) = info.derivatives_depend_on.iter().find(|(o, _)| *o == v.vr) {
                let mut idx: Vec<usize> = deps.iter().filter_map(|d| info.index_of(*d)).collect();
                idx.sort_unstable();
                idx.dedup();
                let s: Vec<String> = idx.iter().map(|i| i.to_string()).collect();
                u.push_attribute(("dependencies", s.join(" ").as_str()));
            }
            x.empty(u)?;
        }
        x.close("Derivatives")?;
    }
    let initial: Vec<usize> = info.initial_unknowns().filter_map(|v| info.index_of(v.vr)).collect();
    if !initial.is_empty() {
        x.open(el("InitialUnknowns"))?;
        for index in initial {
            let mut u = el("Unknown");
            u.push_attribute(("index", index.to_string().as_str()));
            x.empty(u)?;
        }
        x.close("InitialUnknowns")?;
    }
    x.close("ModelStructure")?;
    x.close("fmiModelDescription")?;
    let mut out = x.w.into_inner();
    out.push(b'\n');
    Ok(out)
}

/// `modelDescription.xml` of the table, for FMI 2.0 Co-Simulation (plus Model Exchange when
/// [`ModelInfo::model_exchange`]). `generation_date` is an `xs:dateTime` such as
/// `2024-05-01T12:00:00Z` (left out when empty). Run [`crate::check`] first: the writer does
/// not re-validate the table.
pub fn to_xml(info: &ModelInfo, generation_date: &str) -> String {
    // Writing into a Vec<u8> cannot fail; keep a visible marker instead of panicking anyway.
    match write_all(info, generation_date) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) => format!("<!-- modelDescription writer failed: {e} -->\n"),
    }
}
