//! What a shared library is, read with the `object` crate: its format (ELF, PE, Mach-O), its
//! architecture and word size, its exported names (ELF dynamic symbols, the PE export table,
//! Mach-O exports without the leading `_`) and, for ELF, the glibc symbol versions it needs
//! (the `GLIBC_*` requirements of `.gnu.version_r`, with the undefined dynamic symbols that
//! reference each). `lvfmu build` checks every binary with [`check`] before packaging it,
//! `lvfmu validate` every binary of an archive.

use lv_cosim::platform::{Arch, Format, Platform};
use object::read::elf::{ElfFile, FileHeader, Sym};
use object::{Object, ObjectKind, ObjectSymbol, SymbolKind, SymbolScope};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use crate::version::VersionBuild;
use lv_cosim::fmi_version::FmiVersion;
/// All 44 functions of the FMI 2.0 C API (one list for the whole project: lv-fmi2).
pub use lv_fmi2::FMI2_FUNCTIONS;

/// A glibc symbol version (`GLIBC_2.2.5` → [2, 2, 5]), ordered numerically.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct GlibcVersion(pub Vec<u32>);

impl GlibcVersion {
    /// `2.17` (dot-separated numbers, at least major.minor).
    pub fn parse(s: &str) -> Result<GlibcVersion, String> {
        let parts: Result<Vec<u32>, _> = s.split('.').map(str::parse::<u32>).collect();
        match parts {
            Ok(p) if p.len() >= 2 => Ok(GlibcVersion(p)),
            _ => Err(format!("`{s}` is not a glibc version (expected numbers like 2.17)")),
        }
    }

    /// The version of an ELF version name `GLIBC_2.14`; `None` for other names (`GCC_3.0`,
    /// `GLIBC_PRIVATE`).
    pub fn from_version_name(name: &str) -> Option<GlibcVersion> {
        GlibcVersion::parse(name.strip_prefix("GLIBC_")?).ok()
    }
}

impl fmt::Display for GlibcVersion {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(u32::to_string).collect();
        f.write_str(&parts.join("."))
    }
}

impl std::str::FromStr for GlibcVersion {
    type Err = String;
    fn from_str(s: &str) -> Result<GlibcVersion, String> {
        GlibcVersion::parse(s)
    }
}

/// The glibc versions an ELF binary requires.
#[derive(Debug, Clone, Default)]
pub struct GlibcNeeds {
    /// Every required `GLIBC_x.y` version, with the undefined dynamic symbols bound to it
    /// (a version the loader demands may have no symbol).
    pub versions: BTreeMap<GlibcVersion, BTreeSet<String>>,
}

impl GlibcNeeds {
    /// The highest required version, `None` when the binary needs no versioned glibc symbol.
    pub fn highest(&self) -> Option<&GlibcVersion> {
        self.versions.keys().next_back()
    }

    /// The symbols that need a version above `max`, with their version.
    pub fn above(&self, max: &GlibcVersion) -> Vec<(GlibcVersion, String)> {
        let mut out = Vec::new();
        for (v, syms) in self.versions.iter().filter(|(v, _)| *v > max) {
            if syms.is_empty() {
                out.push((v.clone(), "(no symbol: a version requirement only)".to_string()));
            }
            out.extend(syms.iter().map(|s| (v.clone(), s.clone())));
        }
        out
    }
}

/// One shared library as read by [`inspect`].
#[derive(Debug, Clone)]
pub struct BinaryInfo {
    /// `None` for a format no platform uses (COFF object, Wasm, …): `format_name` says which.
    pub format: Option<Format>,
    pub format_name: String,
    pub arch: object::Architecture,
    pub is_64: bool,
    pub kind: ObjectKind,
    /// Exported names (Mach-O without the leading `_`).
    pub exports: BTreeSet<String>,
    /// ELF only.
    pub glibc: Option<GlibcNeeds>,
}

impl BinaryInfo {
    /// `ELF 64-bit X86_64 shared library`.
    pub fn describe(&self) -> String {
        let kind = match self.kind {
            ObjectKind::Dynamic => "shared library".to_string(),
            k => format!("{k:?}").to_lowercase(),
        };
        format!("{} {}-bit {:?} {kind}", self.format_name, if self.is_64 { 64 } else { 32 }, self.arch)
    }

    /// The glibc part of a one-line summary: `highest GLIBC_2.14`, `no versioned glibc symbol`
    /// or `` (not ELF).
    pub fn glibc_summary(&self) -> Option<String> {
        let g = self.glibc.as_ref()?;
        Some(match g.highest() {
            Some(v) => format!("highest GLIBC_{v}"),
            None => "no versioned glibc symbol".to_string(),
        })
    }
}

/// Reads a shared library. `Err` when the bytes are no object file `object` can parse.
pub fn inspect(bytes: &[u8]) -> Result<BinaryInfo, String> {
    match object::FileKind::parse(bytes) {
        Ok(object::FileKind::MachOFat32 | object::FileKind::MachOFat64) => {
            return Err("a universal (fat) Mach-O binary: give one architecture (`lipo -thin x86_64 -output …`)".into())
        }
        Ok(_) => {}
        Err(e) => return Err(format!("not an object file: {e}")),
    }
    let file = object::File::parse(bytes).map_err(|e| format!("not an object file: {e}"))?;
    let format = match file.format() {
        object::BinaryFormat::Elf => Some(Format::Elf),
        object::BinaryFormat::Pe => Some(Format::Pe),
        object::BinaryFormat::MachO => Some(Format::MachO),
        _ => None,
    };
    let format_name = match format {
        Some(f) => f.to_string(),
        None => format!("{:?}", file.format()),
    };
    let exports = match format {
        Some(Format::Elf) => elf_exports(&file)?,
        Some(Format::Pe) => export_table(&file, false)?,
        Some(Format::MachO) => export_table(&file, true)?,
        None => BTreeSet::new(),
    };
    let glibc = match (format, file.is_64()) {
        (Some(Format::Elf), true) => Some(elf_glibc::<object::elf::FileHeader64<object::Endianness>>(bytes)?),
        (Some(Format::Elf), false) => Some(elf_glibc::<object::elf::FileHeader32<object::Endianness>>(bytes)?),
        _ => None,
    };
    Ok(BinaryInfo {
        format,
        format_name,
        arch: file.architecture(),
        is_64: file.is_64(),
        kind: file.kind(),
        exports,
        glibc,
    })
}

/// The defined, global (or weak), default-visibility entries of the ELF dynamic symbol table.
fn elf_exports(file: &object::File<'_>) -> Result<BTreeSet<String>, String> {
    let mut names = BTreeSet::new();
    for s in file.dynamic_symbols() {
        if s.is_undefined() || !s.is_global() || s.scope() != SymbolScope::Dynamic {
            continue;
        }
        if matches!(s.kind(), SymbolKind::Section | SymbolKind::File) {
            continue;
        }
        let name = s.name().map_err(|e| format!("unreadable dynamic symbol name: {e}"))?;
        names.insert(name.to_string());
    }
    Ok(names)
}

/// Symbols a Mach-O linker defines and exports in every dylib (the image header, the DSO
/// handle): not the library's own exports, so they are not counted (raw names, with `_`).
pub const MACHO_LINKER_SYMBOLS: [&str; 3] = ["__mh_dylib_header", "__mh_bundle_header", "___dso_handle"];

/// The PE export table / the Mach-O exports (their C names start with `_`; the
/// [`MACHO_LINKER_SYMBOLS`] left out).
fn export_table(file: &object::File<'_>, strip_underscore: bool) -> Result<BTreeSet<String>, String> {
    let exports = file.exports().map_err(|e| format!("unreadable export table: {e}"))?;
    let mut names = BTreeSet::new();
    for e in exports {
        let e = e.map_err(|e| format!("unreadable export: {e}"))?;
        // An export by ordinal only cannot be found by name: it counts as a foreign export.
        let name = match e.name() {
            object::read::NameOrOrdinal::Name(n) => String::from_utf8_lossy(n).into_owned(),
            object::read::NameOrOrdinal::Ordinal(o) => format!("#ordinal {o}"),
        };
        if strip_underscore && MACHO_LINKER_SYMBOLS.contains(&name.as_str()) {
            continue;
        }
        let name = match (strip_underscore, name.strip_prefix('_')) {
            (true, Some(stripped)) => stripped.to_string(),
            _ => name,
        };
        names.insert(name);
    }
    Ok(names)
}

/// The `GLIBC_*` version requirements (`.gnu.version_r`) and the undefined dynamic symbols
/// bound to each (`.gnu.version`).
fn elf_glibc<Elf: FileHeader<Endian = object::Endianness>>(data: &[u8]) -> Result<GlibcNeeds, String> {
    let err = |e: object::read::Error| format!("unreadable ELF version information: {e}");
    let file = ElfFile::<Elf>::parse(data).map_err(err)?;
    let endian = file.endian();
    let sections = file.elf_section_table();
    let mut needs = GlibcNeeds::default();
    if let Some((mut verneeds, link)) = sections.gnu_verneed(endian, data).map_err(err)? {
        let strings = sections.strings(endian, data, link).map_err(err)?;
        while let Some((_, mut auxs)) = verneeds.next().map_err(err)? {
            while let Some(aux) = auxs.next().map_err(err)? {
                let name = String::from_utf8_lossy(aux.name(endian, strings).map_err(err)?).into_owned();
                if let Some(v) = GlibcVersion::from_version_name(&name) {
                    needs.versions.entry(v).or_default();
                }
            }
        }
    }
    if let Some(table) = sections.versions(endian, data).map_err(err)? {
        let dynsym = sections.symbols(endian, data, object::elf::SHT_DYNSYM).map_err(err)?;
        for (index, sym) in dynsym.enumerate() {
            if !sym.is_undefined(endian) {
                continue;
            }
            let Some(version) = table.version(table.version_index(endian, index).index()).map_err(err)? else {
                continue;
            };
            let Some(v) = GlibcVersion::from_version_name(&String::from_utf8_lossy(version.name())) else {
                continue;
            };
            let name = String::from_utf8_lossy(sym.name(endian, dynsym.strings()).map_err(err)?).into_owned();
            needs.versions.entry(v).or_default().insert(name);
        }
    }
    Ok(needs)
}

/// Missing and extra names of `exported` against [`FMI2_FUNCTIONS`].
pub fn symbol_diff(exported: &BTreeSet<String>) -> (Vec<&'static str>, Vec<String>) {
    symbol_diff_in(exported, FmiVersion::V2)
}

/// Missing and extra names of `exported` against the functions of FMI version `v`.
pub fn symbol_diff_in(exported: &BTreeSet<String>, v: FmiVersion) -> (Vec<&'static str>, Vec<String>) {
    let all = v.functions();
    let missing = all.iter().copied().filter(|f| !exported.contains(*f)).collect();
    let extra = exported.iter().filter(|s| !all.contains(&s.as_str())).cloned().collect();
    (missing, extra)
}

/// The FMI version whose functions a binary exports (the one with more of its names among the
/// exports; `None` when it exports none of either).
pub fn exported_version(info: &BinaryInfo) -> Option<FmiVersion> {
    let count = |v: FmiVersion| v.functions().iter().filter(|f| info.exports.contains(**f)).count();
    FmiVersion::ALL.into_iter().map(|v| (count(v), v)).filter(|(n, _)| *n > 0).max().map(|(_, v)| v)
}

/// What is wrong with `info` as the binary of `platform`: format, word size, architecture and
/// kind (a shared library). Empty when it fits.
pub fn platform_problems(info: &BinaryInfo, platform: Platform) -> Vec<String> {
    let mut out = Vec::new();
    let want = platform.os.format();
    if info.format != Some(want) {
        out.push(format!("is {}, but {platform} needs a {want} binary", info.describe()));
        // The remaining checks would only repeat the mismatch.
        return out;
    }
    if info.is_64 != platform.arch.is_64() || info.arch != object_arch(platform.arch) {
        out.push(format!(
            "is {}, but {platform} needs {}-bit {:?}",
            info.describe(),
            if platform.arch.is_64() { 64 } else { 32 },
            object_arch(platform.arch)
        ));
    }
    if info.kind != ObjectKind::Dynamic {
        out.push(format!("is {}, not a shared library", info.describe()));
    }
    out
}

/// Exports other than exactly the functions of FMI version `v` (the 44 of FMI 2.0). Empty when
/// they are exactly those.
pub fn symbol_problems(info: &BinaryInfo, v: FmiVersion) -> Vec<String> {
    let mut out = Vec::new();
    let (missing, extra) = symbol_diff_in(&info.exports, v);
    let n = v.functions().len();
    if !missing.is_empty() {
        out.push(format!("{} of the {n} {v} functions not exported: {}", missing.len(), missing.join(", ")));
    }
    if !extra.is_empty() {
        out.push(format!("{} exported symbols are not {v} functions: {}", extra.len(), extra.join(", ")));
    }
    out
}

/// [`platform_problems`] and (when the format is the platform's) [`symbol_problems`].
pub fn problems(info: &BinaryInfo, platform: Platform, v: FmiVersion) -> Vec<String> {
    let mut out = platform_problems(info, platform);
    if info.format == Some(platform.os.format()) {
        out.extend(symbol_problems(info, v));
    }
    out
}

/// [`inspect`] and [`problems`] together: the info when the bytes fit `platform` and FMI
/// version `v`, else every problem.
pub fn check(bytes: &[u8], platform: Platform, v: FmiVersion) -> Result<BinaryInfo, Vec<String>> {
    let info = inspect(bytes).map_err(|e| vec![e])?;
    let p = problems(&info, platform, v);
    if p.is_empty() {
        Ok(info)
    } else {
        Err(p)
    }
}

/// The architecture as the `object` crate reports it for a binary.
pub fn object_arch(a: Arch) -> object::Architecture {
    match a {
        Arch::X86_64 => object::Architecture::X86_64,
        Arch::X86 => object::Architecture::I386,
        Arch::Aarch64 => object::Architecture::Aarch64,
        Arch::Riscv64 => object::Architecture::Riscv64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glibc_versions_order_numerically() {
        let v = |s: &str| GlibcVersion::parse(s).unwrap_or_else(|e| panic!("{e}"));
        assert!(v("2.2.5") < v("2.3"));
        assert!(v("2.9") < v("2.17"));
        assert!(v("2.17") < v("2.34"));
        assert_eq!(v("2.17"), v("2.17"));
        assert_eq!(v("2.2.5").to_string(), "2.2.5");
        assert_eq!(GlibcVersion::from_version_name("GLIBC_2.14"), Some(v("2.14")));
        assert_eq!(GlibcVersion::from_version_name("GLIBC_PRIVATE"), None);
        assert_eq!(GlibcVersion::from_version_name("GCC_3.0"), None);
        assert!(GlibcVersion::parse("2").is_err());
        assert!(GlibcVersion::parse("2.x").is_err());
    }

    #[test]
    fn garbage_is_no_binary() {
        assert!(inspect(b"\x7fELF garbage").is_err());
        assert!(inspect(b"MZ").is_err());
        assert!(inspect(b"").is_err());
    }

    #[test]
    fn the_running_test_binary_is_read() {
        // This test executable itself: an executable of the host's format, not a library, and it
        // exports no fmi2 function: every check that can fail here does.
        let exe = std::env::current_exe().unwrap_or_default();
        let bytes = std::fs::read(&exe).unwrap_or_default();
        let info = inspect(&bytes).unwrap_or_else(|e| panic!("{}: {e}", exe.display()));
        if let Ok(host) = Platform::host() {
            assert_eq!(info.format, Some(host.os.format()), "{}", info.describe());
            let p = problems(&info, host, FmiVersion::V2);
            assert!(p.iter().any(|m| m.contains("44 FMI 2.0 functions not exported")), "{p:?}");
            let p = problems(&info, host, FmiVersion::V3);
            let n = FmiVersion::V3.functions().len();
            assert!(p.iter().any(|m| m.contains(&format!("{n} FMI 3.0 functions not exported"))), "{p:?}");
            assert_eq!(exported_version(&info), None);
        }
        if cfg!(target_os = "linux") && cfg!(target_env = "gnu") {
            let g = info.glibc.as_ref().and_then(GlibcNeeds::highest);
            assert!(g.is_some_and(|v| *v >= GlibcVersion(vec![2, 2])), "{:?}", info.glibc);
        }
    }
}
