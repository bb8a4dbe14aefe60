//! `lvfmu ssp`: one `.ssp` per closed loop of the case study, generated from the registry and
//! the FMUs' variable tables.
//!
//! Each archive holds `SystemStructure.ssd` and `resources/<id>.fmu` (the packaged FMUs of
//! `lvfmu build`). The system: components `guidance` (lv_guidance), `autopilot` and `plant`
//! (in that order: [`super::run`] breaks a direct-feedthrough cycle at the earlier component,
//! which gives the case-study master's Gauss-Seidel order), one connector per input and output
//! of each FMU (type Real, with its unit; the units declared in `<ssd:Units>`), the connections
//!
//! ```text
//! guidance.theta_c   → autopilot.theta_c
//! plant.theta        → autopilot.theta
//! plant.q            → autopilot.q
//! plant.delta        → autopilot.delta     (backstepping)
//! autopilot.delta_c  → plant.delta_c
//! ```
//!
//! per component an inline `ParameterBinding` with one parameter set named
//! [`super::PARAMETER_SET`]: the parameter values the registry gives for the scenario's run
//! (the same as the case-study master sets), and the guidance parameters of the run's command;
//! `<ssd:DefaultExperiment startTime="0" stopTime="t_end"/>` of the run.

use anyhow::{anyhow, Context, Result};
use lv_fmus::Fmu;
use lv_model_description::{Causality, ModelInfo, UnitDef, VarType};
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::Variant;
use lv_reference::scenario::{AutopilotKind, Figure, Run};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::{NS_SSC, NS_SSD, NS_SSV, PARAMETER_SET};
use crate::master::require_fmus;

/// One closed loop written as `<name>.ssp`: the scenario's run it takes its parameters from.
#[derive(Debug, Clone)]
pub struct Loop {
    /// File stem: `pd`, `backstepping`, `adaptive_pd`.
    pub name: String,
    pub run: Run,
}

/// The three closed loops: the single (unsampled) runs of the comparison figures — PD and the
/// adaptive PD of Fig 8 (τa = 0), backstepping of Fig 10 (τa = 2.5 s); all follow the pitch
/// program from Θ0 = 0, 575 s.
pub fn loops() -> Result<Vec<Loop>> {
    let pick = |fig: Figure, kind: AutopilotKind| -> Result<Run> {
        fig.runs(1, 1)
            .into_iter()
            .find(|r| r.autopilot == kind)
            .ok_or_else(|| anyhow!("{fig} has no {} run", kind.name()))
    };
    Ok(vec![
        Loop { name: "pd".into(), run: pick(Figure::Fig8, AutopilotKind::Pd)? },
        Loop { name: "backstepping".into(), run: pick(Figure::Fig10, AutopilotKind::Backstepping)? },
        Loop { name: "adaptive_pd".into(), run: pick(Figure::Fig8, AutopilotKind::AdaptivePd)? },
    ])
}

/// A component of the system: its instance name, FMU and parameter values.
struct Component {
    name: &'static str,
    fmu: &'static Fmu,
    parameters: Vec<(&'static str, f64)>,
}

fn components(run: &Run, gains: &Gains) -> Result<Vec<Component>> {
    let gain_set = GainSet::Sampled;
    let guidance = lv_fmus::guidance().ok_or_else(|| anyhow!("no guidance FMU in the registry (lv-fmus)"))?;
    let autopilot = crate::master::autopilot_fmu(run.autopilot)?;
    let plant = lv_fmus::plant();
    Ok([("guidance", guidance), ("autopilot", autopilot), ("plant", plant)]
        .into_iter()
        .map(|(name, fmu)| Component { name, fmu, parameters: (fmu.parameters)(run, gains, gain_set) })
        .collect())
}

fn esc(s: &str) -> String {
    quick_xml::escape::escape(s).into_owned()
}

/// The connections of the loop: (start element, start connector, end element, end connector).
fn connections(autopilot: &ModelInfo) -> Vec<(&'static str, &'static str, &'static str, &'static str)> {
    let mut c = vec![("guidance", "theta_c", "autopilot", "theta_c")];
    for v in ["theta", "q", "delta"] {
        if autopilot.var_by_name(v).is_some_and(|d| d.causality == Causality::Input) {
            c.push(("plant", v, "autopilot", v));
        }
    }
    c.push(("autopilot", "delta_c", "plant", "delta_c"));
    c
}

fn type_element(ty: VarType, unit: Option<&str>) -> String {
    match (ty, unit) {
        (VarType::Real, Some(u)) => format!("<ssc:Real unit=\"{}\"/>", esc(u)),
        (VarType::Real, None) => "<ssc:Real/>".into(),
        (VarType::Integer, _) => "<ssc:Integer/>".into(),
        (VarType::Boolean, _) => "<ssc:Boolean/>".into(),
    }
}

fn unit_element(u: &UnitDef) -> String {
    let b = u.base;
    let mut a = String::new();
    for (n, e) in
        [("kg", b.kg), ("m", b.m), ("s", b.s), ("A", b.a), ("K", b.k), ("mol", b.mol), ("cd", b.cd), ("rad", b.rad)]
    {
        if e != 0 {
            let _ = write!(a, " {n}=\"{e}\"");
        }
    }
    if u.factor != 1.0 {
        let _ = write!(a, " factor=\"{:?}\"", u.factor);
    }
    if u.offset != 0.0 {
        let _ = write!(a, " offset=\"{:?}\"", u.offset);
    }
    format!("      <ssc:Unit name=\"{}\"><ssc:BaseUnit{a}/></ssc:Unit>\n", esc(u.name))
}

/// `SystemStructure.ssd` of a loop.
pub fn ssd(l: &Loop, gains: &Gains) -> Result<String> {
    let comps = components(&l.run, gains)?;
    let ap_info = (comps[1].fmu.model_info)();
    let conns = connections(ap_info);
    let mut units: Vec<UnitDef> = Vec::new();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" xmlns:ssv=\"{NS_SSV}\" \
         version=\"1.0\" name=\"{}\" generationTool=\"lvfmu {}\">",
        esc(&l.name),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        "  <ssd:System name=\"{}\" description=\"{}\">",
        esc(&l.name),
        esc(&format!(
            "Closed loop lv_guidance -> {} -> lv_plant of the case study's run {} ({}, tau_a = {} s); parameters of \
             the run in the parameter set '{PARAMETER_SET}'",
            comps[1].fmu.id,
            l.run.id,
            l.run.autopilot.name(),
            l.run.plant.tau_a
        ))
    );
    x.push_str("    <ssd:Elements>\n");
    for c in &comps {
        let info = (c.fmu.model_info)();
        let _ = writeln!(
            x,
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">",
            c.name, c.fmu.id
        );
        x.push_str("        <ssd:Connectors>\n");
        for v in info.variables.iter().filter(|v| matches!(v.causality, Causality::Input | Causality::Output)) {
            let kind = if v.causality == Causality::Input { "input" } else { "output" };
            if let Some(u) = v.unit.and_then(|u| info.units.iter().find(|d| d.name == u)) {
                if !units.iter().any(|d| d.name == u.name) {
                    units.push(*u);
                }
            }
            let _ = writeln!(
                x,
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\">{}</ssd:Connector>",
                esc(v.name),
                type_element(v.ty, v.unit)
            );
        }
        x.push_str("        </ssd:Connectors>\n");
        if !c.parameters.is_empty() {
            x.push_str("        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n");
            let _ = writeln!(x, "              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">");
            x.push_str("                <ssv:Parameters>\n");
            for (n, value) in &c.parameters {
                let v = info.var_by_name(n).ok_or_else(|| anyhow!("{}: no parameter `{n}`", c.fmu.id))?;
                let typed = match v.ty {
                    VarType::Real => match v.unit {
                        Some(u) => format!("<ssv:Real value=\"{value:?}\" unit=\"{}\"/>", esc(u)),
                        None => format!("<ssv:Real value=\"{value:?}\"/>"),
                    },
                    VarType::Integer => format!("<ssv:Integer value=\"{}\"/>", *value as i64),
                    VarType::Boolean => format!("<ssv:Boolean value=\"{}\"/>", *value != 0.0),
                };
                if let Some(u) = v.unit.and_then(|u| info.units.iter().find(|d| d.name == u)) {
                    if v.ty == VarType::Real && !units.iter().any(|d| d.name == u.name) {
                        units.push(*u);
                    }
                }
                let _ = writeln!(x, "                  <ssv:Parameter name=\"{}\">{typed}</ssv:Parameter>", esc(n));
            }
            x.push_str("                </ssv:Parameters>\n              </ssv:ParameterSet>\n");
            x.push_str("            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n");
        }
        x.push_str("      </ssd:Component>\n");
    }
    x.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for (se, sc, ee, ec) in conns {
        let _ = writeln!(
            x,
            "      <ssd:Connection startElement=\"{se}\" startConnector=\"{sc}\" endElement=\"{ee}\" endConnector=\"{ec}\"/>"
        );
    }
    x.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    if !units.is_empty() {
        x.push_str("  <ssd:Units>\n");
        for u in &units {
            x.push_str(&unit_element(u));
        }
        x.push_str("  </ssd:Units>\n");
    }
    let _ = writeln!(x, "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{:?}\"/>", l.run.t_end);
    x.push_str("</ssd:SystemStructureDescription>\n");
    Ok(x)
}

/// Writes `<out>/<loop>.ssp` for every loop of [`loops`], with the FMUs of `fmu_dir`; returns
/// the paths.
pub fn write_all(out: &Path, fmu_dir: &Path) -> Result<Vec<PathBuf>> {
    let gains = Gains::case_study(Variant::Paper);
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    for l in loops()? {
        let comps = components(&l.run, &gains)?;
        let fmus = require_fmus(fmu_dir, comps.iter().map(|c| c.fmu.id))?;
        let xml = ssd(&l, &gains)?;
        let path = out.join(format!("{}.ssp", l.name));
        let file = std::fs::File::create(&path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut zip = zip::ZipWriter::new(file);
        let opts = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        zip.start_file("SystemStructure.ssd", opts)?;
        zip.write_all(xml.as_bytes())?;
        for (c, f) in comps.iter().zip(&fmus) {
            let bytes = std::fs::read(f).with_context(|| format!("cannot read {}", f.display()))?;
            zip.start_file(format!("resources/{}.fmu", c.fmu.id), opts)?;
            zip.write_all(&bytes)?;
        }
        zip.finish()?;
        eprintln!(
            "wrote {} ({}: {} + {} + {}, run {})",
            path.display(),
            l.name,
            comps[0].fmu.id,
            comps[1].fmu.id,
            comps[2].fmu.id,
            l.run.id
        );
        written.push(path);
    }
    Ok(written)
}
