//! What the co-simulation masters read from an `.fmu` before loading it: the entry names of the
//! archive, one entry's bytes, and the head of its modelDescription.xml (root attributes, the
//! model identifiers), which says which FMI version to import it as.

use std::io::Read;

/// The archive entry of the model description.
pub const MODEL_DESCRIPTION: &str = "modelDescription.xml";
/// The archive entry of the documentation.
pub const DOCUMENTATION: &str = "documentation/index.html";

/// What the root element and the interface elements of a modelDescription.xml say.
#[derive(Debug, Default)]
pub struct XmlHead {
    pub root: String,
    pub fmi_version: Option<String>,
    pub guid: Option<String>,
    /// FMI 3.0's `instantiationToken`.
    pub instantiation_token: Option<String>,
    pub generation_date: Option<String>,
    pub cs_identifier: Option<String>,
    pub me_identifier: Option<String>,
}

/// Reads the whole document (so it is checked to be well-formed) with quick-xml, keeping the
/// root's attributes and the `modelIdentifier` of `<CoSimulation>` / `<ModelExchange>`.
pub fn read_head(xml: &str) -> Result<XmlHead, String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    r.config_mut().check_end_names = true;
    let mut head = XmlHead::default();
    let mut depth = 0usize;
    loop {
        let pos = r.buffer_position();
        let ev = r.read_event().map_err(|e| format!("not well-formed XML near byte {pos}: {e}"))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth = depth.saturating_sub(1);
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = e.name().0.to_string();
        let mut attrs = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|err| format!("bad attribute in <{name}>: {err}"))?;
            let key = a.key.0.to_string();
            let value = a
                .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                .map_err(|err| format!("bad value of {key} in <{name}>: {err}"))?
                .into_owned();
            attrs.push((key, value));
        }
        let get = |k: &str| attrs.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
        if depth == 0 {
            if !head.root.is_empty() {
                return Err(format!("a second root element <{name}>"));
            }
            head.root = name.clone();
            head.fmi_version = get("fmiVersion");
            head.guid = get("guid");
            head.instantiation_token = get("instantiationToken");
            head.generation_date = get("generationDateAndTime");
        } else if depth == 1 && name == "CoSimulation" {
            head.cs_identifier = get("modelIdentifier");
        } else if depth == 1 && name == "ModelExchange" {
            head.me_identifier = get("modelIdentifier");
        }
        if !empty {
            depth += 1;
        }
    }
    if head.root.is_empty() {
        return Err("no root element".to_string());
    }
    if depth != 0 {
        return Err("the document ends inside an element".to_string());
    }
    Ok(head)
}

/// The bytes of archive entry `name`.
pub fn read_entry(z: &mut zip::ZipArchive<std::fs::File>, name: &str) -> Result<Vec<u8>, String> {
    let mut f = z.by_name(name).map_err(|e| format!("cannot open entry {name}: {e}"))?;
    let mut bytes = Vec::new();
    f.read_to_end(&mut bytes).map_err(|e| format!("cannot read entry {name}: {e}"))?;
    Ok(bytes)
}
