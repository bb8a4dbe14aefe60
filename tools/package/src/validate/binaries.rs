//! The `binaries/<platform>/<id>.<ext>` entries of an FMU: the `layout`, `binary`, `symbols`
//! and `glibc` checks of the module doc, and a note per binary.

use super::{read_entry, Options, Report};
use crate::binary;
use crate::version::VersionBuild;
use lv_cosim::fmi_version::FmiVersion;
use std::collections::BTreeSet;

/// The `binaries/` entries of model identifier `id`: layout, binary, symbols, glibc (and a note
/// per binary).
pub(super) fn check(
    rep: &mut Report,
    z: &mut zip::ZipArchive<std::fs::File>,
    names: &BTreeSet<String>,
    id: &str,
    version: FmiVersion,
    opts: &Options,
) {
    let mut found = 0usize;
    let mut linux = 0usize;
    for name in names.iter().filter(|n| n.starts_with("binaries/") && !n.ends_with('/')) {
        let parts: Vec<&str> = name.split('/').collect();
        let [_, folder, _] = parts.as_slice() else {
            rep.warning("layout", format!("entry `{name}` is not binaries/<platform>/<file>"));
            continue;
        };
        let platform = match version.parse_folder(folder) {
            Ok(p) => p,
            Err(e) => {
                rep.warning("layout", format!("entry `{name}`: {e}"));
                continue;
            }
        };
        let entry = version.entry(platform, id);
        if *name != entry {
            rep.warning("layout", format!("entry `{name}` is not the binary of modelIdentifier \"{id}\" (`{entry}`)"));
            continue;
        }
        found += 1;
        let info = match read_entry(z, name).and_then(|b| binary::inspect(&b)) {
            Ok(i) => i,
            Err(e) => {
                rep.error("binary", format!("{name}: {e}"));
                continue;
            }
        };
        for p in binary::platform_problems(&info, platform) {
            rep.error("binary", format!("{name}: {p}"));
        }
        if info.format == Some(platform.os.format()) {
            for p in binary::symbol_problems(&info, version) {
                rep.error("symbols", format!("{name}: {p}"));
            }
        }
        let n_fmi = info.exports.iter().filter(|s| version.functions().contains(&s.as_str())).count();
        let mut note = format!("{name}: {}, {n_fmi} {}* exports", info.describe(), version.prefix());
        if let Some(g) = &info.glibc {
            linux += 1;
            let highest = g.highest().cloned();
            match &highest {
                Some(v) => {
                    let syms: Vec<&String> = g.versions.get(v).map(|s| s.iter().take(4).collect()).unwrap_or_default();
                    let more = g.versions.get(v).map_or(0, |s| s.len().saturating_sub(4));
                    let more = if more > 0 { format!(" and {more} more") } else { String::new() };
                    let list: Vec<&str> = syms.iter().map(|s| s.as_str()).collect();
                    note.push_str(&format!(", highest GLIBC_{v} ({}{more})", list.join(", ")));
                }
                None => note.push_str(", no versioned glibc symbol"),
            }
            if let Some(max) = &opts.max_glibc {
                let above = g.above(max);
                if !above.is_empty() {
                    let list: Vec<String> = above.iter().map(|(v, s)| format!("{s}@GLIBC_{v}")).collect();
                    rep.error("glibc", format!("{name} needs glibc above {max}: {}", list.join(", ")));
                }
            }
            rep.glibc.push((name.clone(), highest));
        }
        rep.notes.push(note);
    }
    if found == 0 {
        rep.error(
            "model-identifier",
            format!(
                "modelIdentifier \"{id}\" but no binary `binaries/<platform>/{id}.<so|dll|dylib>` for any platform"
            ),
        );
    }
    if let (Some(max), 0) = (&opts.max_glibc, linux) {
        rep.warning("glibc", format!("--max-glibc {max}: no ELF binary of \"{id}\" to check"));
    }
}
