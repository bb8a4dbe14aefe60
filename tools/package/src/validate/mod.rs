//! `lvfmu validate FMU…`: our own checks of a packaged FMU, then fmi-rs's.
//!
//! | check              | what                                                                 |
//! |--------------------|----------------------------------------------------------------------|
//! | `zip`              | the file opens as a zip archive, entry names are safe relative paths |
//! | `layout`           | `modelDescription.xml`, a `binaries/<platform>/<id>.<so|dll|dylib>`, `documentation/index.html`; platform folders of the version (FMI 2.0 names or `<arch>-<os>`; FMI 3.0 `<arch>-<os>`) |
//! | `xml`              | `modelDescription.xml` is UTF-8 and well-formed, root `fmiModelDescription` |
//! | `fmi-version`      | `fmiVersion="2.0"` or `"3.0"`: the version the other checks apply    |
//! | `guid`             | a non-empty `guid` (FMI 2.0) / `instantiationToken` (FMI 3.0)        |
//! | `model-identifier` | a `<CoSimulation modelIdentifier>`, matching the binary (and the file name) |
//! | `table`            | one of ours: the XML is what `to_xml` / `to_xml3(model_info(), same date)` writes |
//! | `documentation`    | one of ours: `documentation/index.html` is `documentation_html()`    |
//! | `binary`           | each binary has its folder's format (ELF / PE / Mach-O), word size and architecture, and is a shared library |
//! | `symbols`          | each binary exports exactly the version's functions: the 44 of FMI 2.0, FMI 3.0's set (ELF dynamic symbols, PE export table, Mach-O exports less the `_`) |
//! | `glibc`            | with `--max-glibc X.Y`: no ELF binary needs a `GLIBC_*` symbol version above X.Y |
//! | `model-check`      | one of ours: `lv_model_description::check` / `check3` on the table   |
//! | `fmi-rs`           | fmi-rs parses the modelDescription (its 2.0 or 3.0 schema) and its `validate()` finds nothing |
//!
//! Each binary also gets a `note[binary]` line: its format, architecture, number of `fmi2*` /
//! `fmi3*` exports and, for ELF, the highest glibc symbol version it needs (with the symbols that need
//! it). Whether an FMU is meant to be portable is the caller's statement, `--max-glibc 2.17`
//! (what `lvfmu build --portable` promises; the test command passes it): the archive carries no
//! marker, so validation checks the binaries themselves, whoever built them.

mod binaries;

use crate::binary::{self, GlibcVersion};
use crate::fmu_build::{known, DOCUMENTATION, MODEL_DESCRIPTION};
use crate::version::VersionBuild;
use lv_cosim::archive::{read_entry, read_head};
use lv_cosim::fmi_version::FmiVersion;
use lv_cosim::platform::Format;
use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};

pub use binary::symbol_diff;
/// All 44 functions of the FMI 2.0 C API (one list for the whole project: lv-fmi2).
pub use lv_fmi2::FMI2_FUNCTIONS;

/// What `lvfmu validate` is asked to check beyond the always-on checks.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Fail every ELF binary that needs a glibc symbol version above this (`--max-glibc`).
    pub max_glibc: Option<GlibcVersion>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    Error,
    Warning,
}

/// One finding: its level, the check that found it (see the module doc) and a message.
#[derive(Debug, Clone)]
pub struct Diag {
    pub level: Level,
    pub check: &'static str,
    pub message: String,
}

/// Everything found in one FMU.
#[derive(Debug)]
pub struct Report {
    pub path: PathBuf,
    /// The modelIdentifier, when the XML gave one.
    pub id: Option<String>,
    /// The FMI version of the modelDescription, when it is one of the two.
    pub version: Option<FmiVersion>,
    pub diags: Vec<Diag>,
    /// One line per binary of the model identifier: entry, what it is, glibc needs.
    pub notes: Vec<String>,
    /// The highest glibc version per ELF binary entry (`None`: no versioned glibc symbol).
    pub glibc: Vec<(String, Option<GlibcVersion>)>,
}

impl Report {
    fn push(&mut self, level: Level, check: &'static str, message: impl Into<String>) {
        self.diags.push(Diag { level, check, message: message.into() });
    }
    fn error(&mut self, check: &'static str, message: impl Into<String>) {
        self.push(Level::Error, check, message);
    }
    fn warning(&mut self, check: &'static str, message: impl Into<String>) {
        self.push(Level::Warning, check, message);
    }
    pub fn errors(&self) -> usize {
        self.diags.iter().filter(|d| d.level == Level::Error).count()
    }
    pub fn warnings(&self) -> usize {
        self.diags.iter().filter(|d| d.level == Level::Warning).count()
    }
}

fn plural(n: usize, word: &str) -> String {
    format!("{n} {word}{}", if n == 1 { "" } else { "s" })
}

impl fmt::Display for Report {
    /// rustc-style: `error[check]: message` / `  --> file`, then the summary line.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for n in &self.notes {
            writeln!(f, "note[binary]: {n}")?;
        }
        for d in &self.diags {
            let level = match d.level {
                Level::Error => "error",
                Level::Warning => "warning",
            };
            writeln!(f, "{level}[{}]: {}", d.check, d.message)?;
            writeln!(f, "  --> {}", self.path.display())?;
        }
        write!(f, "{}: {}, {}", self.path.display(), plural(self.errors(), "error"), plural(self.warnings(), "warning"))
    }
}

/// Names of the exported functions/data of a shared object: the defined, global (or weak),
/// non-hidden entries of the ELF dynamic symbol table. `Err` if the bytes are not a 64-bit
/// ELF shared object ([`binary::inspect`] reads every format).
pub fn exported_symbols(so: &[u8]) -> Result<BTreeSet<String>, String> {
    let info = binary::inspect(so)?;
    if info.format != Some(Format::Elf) || !info.is_64 {
        return Err(format!("expected a 64-bit ELF shared object, got {}", info.describe()));
    }
    if info.kind != object::ObjectKind::Dynamic {
        return Err(format!("expected an ELF shared object (ET_DYN), got {}", info.describe()));
    }
    Ok(info.exports)
}

/// First line where two texts differ, for a readable `table` diagnostic.
fn first_difference(got: &str, want: &str) -> String {
    let (g, w): (Vec<&str>, Vec<&str>) = (got.lines().collect(), want.lines().collect());
    for i in 0..g.len().max(w.len()) {
        let a = g.get(i).copied();
        let b = w.get(i).copied();
        if a != b {
            let (a, b) = (a.unwrap_or("<end of file>"), b.unwrap_or("<end of file>"));
            // Column of the first differing character, and a window around it in each line.
            let col = a.chars().zip(b.chars()).take_while(|(x, y)| x == y).count();
            let window = |s: &str| -> String {
                let start = col.saturating_sub(30);
                let w: String = s.chars().skip(start).take(70).collect();
                let pre = if start > 0 { "…" } else { "" };
                let post = if s.chars().count() > start + 70 { "…" } else { "" };
                format!("{pre}{}{post}", w.trim_start())
            };
            return format!(
                "line {}, column {}: packaged `{}`, table gives `{}`",
                i + 1,
                col + 1,
                window(a),
                window(b)
            );
        }
    }
    "the texts differ in line endings only".to_string()
}

/// Every check of the module doc on one `.fmu`, without `--max-glibc`.
pub fn validate_fmu(path: &Path) -> Report {
    validate_fmu_with(path, &Options::default())
}

/// Every check of the module doc on one `.fmu`.
pub fn validate_fmu_with(path: &Path, opts: &Options) -> Report {
    let mut rep = Report {
        path: path.to_path_buf(),
        id: None,
        version: None,
        diags: Vec::new(),
        notes: Vec::new(),
        glibc: Vec::new(),
    };

    // zip
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) => {
            rep.error("zip", format!("cannot open the file: {e}"));
            return rep;
        }
    };
    let mut z = match zip::ZipArchive::new(file) {
        Ok(z) => z,
        Err(e) => {
            rep.error("zip", format!("not a zip archive: {e}"));
            return rep;
        }
    };
    let mut names = BTreeSet::new();
    for i in 0..z.len() {
        match z.by_index(i) {
            Ok(f) => {
                let name = f
                    .name()
                    .map(|n| n.into_owned())
                    .unwrap_or_else(|_| String::from_utf8_lossy(f.name_raw()).into_owned());
                if f.enclosed_name().is_none() {
                    rep.error("zip", format!("entry `{name}` is not a safe relative path"));
                }
                names.insert(name);
            }
            Err(e) => rep.error("zip", format!("entry #{i} is unreadable: {e}")),
        }
    }

    // layout: the model description first (it names the binary).
    if !names.contains(MODEL_DESCRIPTION) {
        rep.error("layout", format!("missing entry `{MODEL_DESCRIPTION}`"));
        return rep;
    }
    let xml = match read_entry(&mut z, MODEL_DESCRIPTION)
        .and_then(|b| String::from_utf8(b).map_err(|e| format!("{MODEL_DESCRIPTION} is not UTF-8: {e}")))
    {
        Ok(x) => x,
        Err(e) => {
            rep.error("xml", e);
            return rep;
        }
    };

    // xml, fmi-version, guid, model-identifier
    let head = match read_head(&xml) {
        Ok(h) => h,
        Err(e) => {
            rep.error("xml", format!("{MODEL_DESCRIPTION}: {e}"));
            return rep;
        }
    };
    if head.root != "fmiModelDescription" {
        rep.error("xml", format!("root element is <{}>, expected <fmiModelDescription>", head.root));
    }
    // An unknown or missing version is an error; the other checks then apply FMI 2.0's rules (so
    // that everything else wrong is still reported).
    let version = match head.fmi_version.as_deref() {
        Some(v) => match FmiVersion::from_attribute(v) {
            Some(v) => {
                rep.version = Some(v);
                v
            }
            None => {
                rep.error(
                    "fmi-version",
                    format!("fmiVersion=\"{v}\", expected \"2.0\" or \"3.0\" (checked as FMI 2.0 below)"),
                );
                FmiVersion::V2
            }
        },
        None => {
            rep.error("fmi-version", "no fmiVersion attribute (checked as FMI 2.0 below)");
            FmiVersion::V2
        }
    };
    let token = match version {
        FmiVersion::V2 => head.guid.as_deref(),
        FmiVersion::V3 => head.instantiation_token.as_deref(),
    };
    let attr = version.token_attribute();
    match token {
        Some(g) if !g.trim().is_empty() => {}
        Some(_) => rep.error("guid", format!("the {attr} attribute is empty")),
        None => rep.error("guid", format!("no {attr} attribute ({version})")),
    }
    let id = match (&head.cs_identifier, &head.me_identifier) {
        (Some(id), _) => Some(id.clone()),
        (None, Some(id)) => {
            rep.error("model-identifier", "no <CoSimulation> element (Model Exchange only)");
            Some(id.clone())
        }
        (None, None) => {
            rep.error("model-identifier", "neither <CoSimulation> nor <ModelExchange> has a modelIdentifier");
            None
        }
    };
    if let (Some(cs), Some(me)) = (&head.cs_identifier, &head.me_identifier) {
        if cs != me {
            rep.warning(
                "model-identifier",
                format!("CoSimulation modelIdentifier \"{cs}\" differs from ModelExchange \"{me}\""),
            );
        }
    }
    rep.id = id.clone();

    let ours = id.as_deref().and_then(known);
    if let Some(id) = id.as_deref() {
        if path.file_stem().and_then(|s| s.to_str()) != Some(id) {
            rep.warning("model-identifier", format!("the file is not named after its modelIdentifier (`{id}.fmu`)"));
        }
        binaries::check(&mut rep, &mut z, &names, id, version, opts);
    }
    if !names.contains(DOCUMENTATION) {
        let msg = format!("missing entry `{DOCUMENTATION}`");
        if ours.is_some() {
            rep.error("layout", msg);
        } else {
            rep.warning("layout", msg);
        }
    }

    // table, documentation, model-check: only for the FMUs of this workspace.
    if let Some(k) = ours {
        let info = (k.model_info)();
        let date = head.generation_date.clone().unwrap_or_default();
        let want = version.model_description(info, &date);
        if xml != want {
            rep.error(
                "table",
                format!(
                    "{MODEL_DESCRIPTION} is not what {}'s table gives (the FMU was packaged from another build): {}",
                    k.package,
                    first_difference(&xml, &want)
                ),
            );
        }
        if names.contains(DOCUMENTATION) {
            match read_entry(&mut z, DOCUMENTATION) {
                Ok(doc) if doc == (k.documentation_html)().as_bytes() => {}
                Ok(_) => {
                    rep.warning("documentation", format!("{DOCUMENTATION} differs from {}::documentation_html()", k.id))
                }
                Err(e) => rep.error("documentation", e),
            }
        }
        for p in version.check(info) {
            rep.error("model-check", format!("{}: {p}", k.id));
        }
    }

    fmi_rs_checks(&mut rep, &xml, version);
    rep
}

/// fmi-rs's parse and `validate()` of the modelDescription, in the schema of its version.
fn fmi_rs_checks(rep: &mut Report, xml: &str, version: FmiVersion) {
    let cannot = |e: &dyn fmt::Display| format!("fmi-rs cannot parse {MODEL_DESCRIPTION} ({version}): {e}");
    let (problems, has_cs) = match version {
        FmiVersion::V2 => match fmi_rs::model_description::fmi2::ModelDescription::from_string(xml) {
            Err(e) => return rep.error("fmi-rs", cannot(&e)),
            Ok(md) => (md.validate().into_iter().map(|p| p.message).collect::<Vec<_>>(), md.coSimulation.is_some()),
        },
        FmiVersion::V3 => match fmi_rs::model_description::fmi3::ModelDescription::from_string(xml) {
            Err(e) => return rep.error("fmi-rs", cannot(&e)),
            Ok(md) => (md.validate().into_iter().map(|p| p.message).collect::<Vec<_>>(), md.coSimulation.is_some()),
        },
    };
    for p in problems {
        rep.error("fmi-rs", format!("validate(): {p}"));
    }
    if !has_cs {
        rep.error("fmi-rs", "fmi-rs sees no <CoSimulation> interface");
    }
}

/// `lvfmu validate [--max-glibc X.Y] FMU…`: prints each report; `Err` when any FMU has an error.
pub fn run(fmus: &[PathBuf], opts: &Options) -> Result<(), String> {
    if fmus.is_empty() {
        return Err("no FMU given (usage: lvfmu validate FILE.fmu…)".to_string());
    }
    let mut failed = Vec::new();
    for f in fmus {
        let rep = validate_fmu_with(f, opts);
        println!("{rep}");
        if rep.errors() > 0 {
            failed.push(f.display().to_string());
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("validation failed for {}", failed.join(", ")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forty_four_distinct_names() {
        let set: BTreeSet<&str> = FMI2_FUNCTIONS.iter().copied().collect();
        assert_eq!(set.len(), 44);
        assert!(FMI2_FUNCTIONS.iter().all(|f| f.starts_with("fmi2")));
    }

    #[test]
    fn head_of_a_document() {
        let h = read_head(
            r#"<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" guid="{x}" generationDateAndTime="2024-01-01T00:00:00Z"><CoSimulation modelIdentifier="m"/><ModelVariables><ScalarVariable name="a"/></ModelVariables></fmiModelDescription>"#,
        );
        let h = h.unwrap_or_default();
        assert_eq!(h.root, "fmiModelDescription");
        assert_eq!(h.fmi_version.as_deref(), Some("2.0"));
        assert_eq!(h.guid.as_deref(), Some("{x}"));
        assert_eq!(h.cs_identifier.as_deref(), Some("m"));
        assert!(read_head("<a><b></a>").is_err());
        assert!(read_head("").is_err());
    }
}
