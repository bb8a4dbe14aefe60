//! Reading an SSP 1.0 system: `SystemStructure.ssd` (from a `.ssp` archive, a directory or the
//! `.ssd` file itself) with quick-xml, and the `.ssv` files its parameter bindings name.
//!
//! Supported: one `<ssd:System>` of `<ssd:Component>`s (FMUs, `type` absent or
//! `application/x-fmu-sharedlibrary`), their `<ssd:Connector>`s, `<ssd:Connection>`s between
//! component connectors (optionally with a `<ssd:LinearTransformation factor offset>`),
//! `<ssd:ParameterBinding>`s on components and on the system (inline `ssd:ParameterValues` or
//! `source="….ssv"`, with `prefix`; on the system the names are `<component>.<variable>`),
//! Real, Integer and Boolean parameter values, `<ssd:DefaultExperiment startTime stopTime>`.
//! Refused with a clear error: nested systems, connections to system connectors, a component
//! that is not an FMU, a parameter of another type.

use anyhow::{anyhow, bail, Context, Result};
use quick_xml::events::{BytesStart, Event};
use std::path::{Path, PathBuf};

/// A parameter value of a binding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

impl Value {
    pub fn as_f64(&self) -> f64 {
        match *self {
            Value::Real(x) => x,
            Value::Integer(i) => i as f64,
            Value::Boolean(b) => f64::from(u8::from(b)),
        }
    }
}

/// A connector of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    pub name: String,
    /// `input`, `output`, `parameter`, `calculatedParameter`, …
    pub kind: String,
}

/// A component (an FMU) of the system.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: String,
    /// The FMU, relative to the `.ssd`'s directory (e.g. `resources/lv_plant.fmu`).
    pub source: String,
    pub connectors: Vec<Connector>,
    /// Its parameter values (variable name, value), in binding order.
    pub parameters: Vec<(String, Value)>,
}

/// A connection `start element.connector → end element.connector`, y = factor·x + offset.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub start: (String, String),
    pub end: (String, String),
    pub factor: f64,
    pub offset: f64,
}

/// An SSP system, unpacked.
#[derive(Debug)]
pub struct System {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// Directory of the `.ssd` (component sources are relative to it).
    pub dir: PathBuf,
    /// The temporary directory an archive was unpacked into (removed on drop).
    _unpacked: Option<tempfile::TempDir>,
}

impl System {
    /// The FMU file of a component.
    pub fn fmu_path(&self, c: &Component) -> PathBuf {
        self.dir.join(&c.source)
    }
}

/// Opens `path`: a `.ssp` archive (unpacked into a temporary directory), a directory holding
/// `SystemStructure.ssd`, or an `.ssd` file.
pub fn open(path: &Path) -> Result<System> {
    let (ssd, unpacked) = if path.is_dir() {
        (path.join("SystemStructure.ssd"), None)
    } else if path.extension().is_some_and(|e| e == "ssd") {
        (path.to_path_buf(), None)
    } else {
        let tmp =
            tempfile::Builder::new().prefix("lvfmu-ssp-").tempdir().context("cannot create a temporary directory")?;
        let f = std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
        let mut z = zip::ZipArchive::new(f).with_context(|| format!("{}: not a zip archive (.ssp)", path.display()))?;
        z.extract(tmp.path()).with_context(|| format!("{}: cannot unpack", path.display()))?;
        (tmp.path().join("SystemStructure.ssd"), Some(tmp))
    };
    let xml = std::fs::read_to_string(&ssd).with_context(|| format!("cannot read {}", ssd.display()))?;
    let dir = ssd.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut sys = parse_ssd(&xml, &dir).with_context(|| format!("{}", ssd.display()))?;
    sys._unpacked = unpacked;
    Ok(sys)
}

fn local(name: &str) -> &str {
    name.rsplit(':').next().unwrap_or(name)
}

fn attrs(e: &BytesStart) -> Result<Vec<(String, String)>> {
    let name = e.name().0.to_string();
    let mut v = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| anyhow!("bad attribute in <{name}>: {err}"))?;
        let key = a.key.0.to_string();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|err| anyhow!("bad value of {key} in <{name}>: {err}"))?
            .into_owned();
        v.push((local(&key).to_string(), value));
    }
    Ok(v)
}

fn get<'a>(a: &'a [(String, String)], k: &str) -> Option<&'a str> {
    a.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str())
}

fn need<'a>(a: &'a [(String, String)], k: &str, what: &str) -> Result<&'a str> {
    get(a, k).ok_or_else(|| anyhow!("<{what}> without the attribute `{k}`"))
}

fn num(s: &str, what: &str) -> Result<f64> {
    s.trim().parse::<f64>().map_err(|_| anyhow!("{what} = `{s}` is not a number"))
}

/// One `<ssv:Parameter>` being read: name, value.
type Params = Vec<(String, Value)>;

/// Reads the parameters inside `<ssv:Parameter>` elements of the events, for both an inline
/// set and an `.ssv` file: `on` is called for the start/empty elements; returns whether the
/// element was a parameter part.
fn parameter_event(
    local_name: &str,
    a: &[(String, String)],
    current: &mut Option<String>,
    out: &mut Params,
) -> Result<bool> {
    match local_name {
        "Parameter" => {
            *current = Some(need(a, "name", "ssv:Parameter")?.to_string());
            Ok(true)
        }
        "Real" | "Integer" | "Boolean" | "String" | "Enumeration" | "Binary" if current.is_some() => {
            let name = current.clone().unwrap_or_default();
            let raw = need(a, "value", &format!("ssv:{local_name}"))?;
            let what = format!("parameter `{name}`");
            let v = match local_name {
                "Real" => Value::Real(num(raw, &what)?),
                "Integer" => {
                    Value::Integer(raw.trim().parse().map_err(|_| anyhow!("{what} = `{raw}` is not an integer"))?)
                }
                "Boolean" => Value::Boolean(match raw.trim() {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => bail!("{what} = `{raw}` is not a boolean"),
                }),
                other => bail!("{what}: type {other} is not supported (Real, Integer, Boolean)"),
            };
            out.push((name, v));
            Ok(true)
        }
        _ => Ok(false),
    }
}

/// Parameters of an `.ssv` file.
pub fn parse_ssv(xml: &str) -> Result<Params> {
    let mut r = quick_xml::Reader::from_str(xml);
    r.config_mut().check_end_names = true;
    let mut out = Vec::new();
    let mut current = None;
    loop {
        match r.read_event().map_err(|e| anyhow!("not well-formed XML: {e}"))? {
            Event::Start(e) | Event::Empty(e) => {
                let n = e.name().0.to_string();
                parameter_event(local(&n), &attrs(&e)?, &mut current, &mut out)?;
            }
            Event::End(e) if local(e.name().0) == "Parameter" => current = None,
            Event::Eof => break,
            _ => {}
        }
    }
    Ok(out)
}

/// Where a binding's parameters go.
enum Owner {
    System,
    Component(usize),
}

/// Parses `SystemStructure.ssd`; `dir` resolves `.ssv` sources.
pub fn parse_ssd(xml: &str, dir: &Path) -> Result<System> {
    let mut r = quick_xml::Reader::from_str(xml);
    r.config_mut().check_end_names = true;
    let mut stack: Vec<String> = Vec::new();
    let mut sys = System {
        name: String::new(),
        components: Vec::new(),
        connections: Vec::new(),
        start_time: 0.0,
        stop_time: None,
        dir: dir.to_path_buf(),
        _unpacked: None,
    };
    let mut systems = 0usize;
    let mut binding: Option<(Owner, String, Params)> = None; // owner, prefix, parameters
    let mut current_param = None;
    let mut system_params: Params = Vec::new();
    loop {
        let ev = r.read_event().map_err(|e| anyhow!("not well-formed XML near byte {}: {e}", r.buffer_position()))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) => {
                let n = e.name().0.to_string();
                if local(&n) == "ParameterBinding" {
                    if let Some((owner, prefix, ps)) = binding.take() {
                        let ps = ps.into_iter().map(|(n, v)| (format!("{prefix}{n}"), v));
                        match owner {
                            Owner::System => system_params.extend(ps),
                            Owner::Component(i) => sys.components[i].parameters.extend(ps),
                        }
                    }
                } else if local(&n) == "Parameter" {
                    current_param = None;
                }
                stack.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let qn = e.name().0.to_string();
        let name = local(&qn).to_string();
        let a = attrs(e)?;
        let parent = stack.last().map(String::as_str).unwrap_or("");
        match name.as_str() {
            "System" => {
                systems += 1;
                if systems > 1 {
                    bail!(
                        "nested <ssd:System> `{}` is not supported (one flat system)",
                        get(&a, "name").unwrap_or("?")
                    );
                }
                sys.name = get(&a, "name").unwrap_or("").to_string();
            }
            "Component" => {
                let cname = need(&a, "name", "ssd:Component")?.to_string();
                if let Some(t) = get(&a, "type") {
                    if t != "application/x-fmu-sharedlibrary" {
                        bail!("component `{cname}` has type `{t}`: only FMUs (application/x-fmu-sharedlibrary) are supported");
                    }
                }
                let source = need(&a, "source", "ssd:Component")?.to_string();
                if sys.components.iter().any(|c| c.name == cname) {
                    bail!("two components named `{cname}`");
                }
                sys.components.push(Component { name: cname, source, connectors: Vec::new(), parameters: Vec::new() });
            }
            "SignalDictionaryReference" | "SignalDictionary" => bail!("signal dictionaries are not supported"),
            "Connector" if parent == "Connectors" => {
                let c = Connector {
                    name: need(&a, "name", "ssd:Connector")?.to_string(),
                    kind: need(&a, "kind", "ssd:Connector")?.to_string(),
                };
                let in_component = stack.iter().rev().nth(1).is_some_and(|s| s == "Component");
                if in_component {
                    if let Some(comp) = sys.components.last_mut() {
                        comp.connectors.push(c);
                    }
                }
            }
            "ParameterBinding" => {
                let owner = if stack.iter().any(|s| s == "Component") {
                    Owner::Component(sys.components.len().saturating_sub(1))
                } else {
                    Owner::System
                };
                let prefix = get(&a, "prefix").unwrap_or("").to_string();
                let mut ps = Vec::new();
                if let Some(src) = get(&a, "source") {
                    let p = dir.join(src);
                    let text = std::fs::read_to_string(&p)
                        .with_context(|| format!("parameter binding source {}", p.display()))?;
                    ps = parse_ssv(&text).with_context(|| format!("{}", p.display()))?;
                }
                if empty {
                    let ps = ps.into_iter().map(|(n, v)| (format!("{prefix}{n}"), v));
                    match owner {
                        Owner::System => system_params.extend(ps),
                        Owner::Component(i) => sys.components[i].parameters.extend(ps),
                    }
                } else {
                    binding = Some((owner, prefix, ps));
                }
            }
            "ParameterMapping" => bail!("parameter mappings (.ssm) are not supported"),
            "Connection" => {
                let what = "ssd:Connection";
                let (Some(se), Some(ee)) = (get(&a, "startElement"), get(&a, "endElement")) else {
                    bail!(
                        "connection {:?} → {:?}: connections to system connectors are not supported (give startElement \
                         and endElement)",
                        get(&a, "startConnector"),
                        get(&a, "endConnector")
                    );
                };
                sys.connections.push(Connection {
                    start: (se.to_string(), need(&a, "startConnector", what)?.to_string()),
                    end: (ee.to_string(), need(&a, "endConnector", what)?.to_string()),
                    factor: 1.0,
                    offset: 0.0,
                });
            }
            "LinearTransformation" if parent == "Connection" => {
                if let Some(c) = sys.connections.last_mut() {
                    c.factor =
                        get(&a, "factor").map(|s| num(s, "LinearTransformation factor")).transpose()?.unwrap_or(1.0);
                    c.offset =
                        get(&a, "offset").map(|s| num(s, "LinearTransformation offset")).transpose()?.unwrap_or(0.0);
                }
            }
            "MapTransformation" | "BooleanMappingTransformation" | "IntegerMappingTransformation" => {
                bail!("connection transformation <{qn}> is not supported (LinearTransformation only)")
            }
            "DefaultExperiment" => {
                sys.start_time =
                    get(&a, "startTime").map(|s| num(s, "DefaultExperiment startTime")).transpose()?.unwrap_or(0.0);
                sys.stop_time = get(&a, "stopTime").map(|s| num(s, "DefaultExperiment stopTime")).transpose()?;
            }
            _ => {
                if let Some((_, _, ps)) = binding.as_mut() {
                    parameter_event(&name, &a, &mut current_param, ps)?;
                }
            }
        }
        if !empty {
            stack.push(name);
        }
    }
    if systems == 0 {
        bail!("no <ssd:System>");
    }
    // System-level parameters: `<component>.<variable>`.
    for (n, v) in system_params {
        let Some((comp, var)) = n.split_once('.') else {
            bail!("system parameter `{n}`: expected <component>.<variable>");
        };
        let c = sys
            .components
            .iter_mut()
            .find(|c| c.name == comp)
            .ok_or_else(|| anyhow!("system parameter `{n}`: no component `{comp}`"))?;
        c.parameters.push((var.to_string(), v));
    }
    for c in &sys.connections {
        for (el, con) in [&c.start, &c.end] {
            if !sys.components.iter().any(|k| &k.name == el) {
                bail!(
                    "connection {}.{} → {}.{}: no component `{el}` (connector `{con}`)",
                    c.start.0,
                    c.start.1,
                    c.end.0,
                    c.end.1
                );
            }
        }
    }
    Ok(sys)
}
