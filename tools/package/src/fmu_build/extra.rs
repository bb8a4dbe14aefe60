//! `lvfmu build --platform-binary [ID:]PLATFORM=PATH`: binaries built elsewhere, added to the
//! FMUs under `binaries/<PLATFORM>/<id>.<so|dll|dylib>`.
//!
//! - `lv_pd:win64=lv_pd.dll` — that file for that FMU;
//! - `win64=lv_pd.dll` — the same, allowed only when the build selects one FMU (`--only lv_pd`);
//! - `win64=DIR` — every selected FMU's binary from DIR: `DIR/<id>.dll` or, as cargo names it
//!   on unix, `DIR/lib<id>.so` / `DIR/lib<id>.dylib` (so DIR can be another machine's
//!   `target/fmu-build/release`); `lv_pd:win64=DIR` takes lv_pd's only.
//!
//! Each binary is checked before anything is built ([`crate::binary::check`]): the format of
//! the platform (ELF / PE / Mach-O), its word size and architecture, a shared library, and
//! exports of exactly the functions of one FMI version (the 44 of FMI 2.0, or FMI 3.0's): it
//! goes into that version's FMU (`binaries/win64/` in FMI 2.0, `binaries/x86_64-windows/` in
//! FMI 3.0). The platform the build itself produces cannot be given (its binary comes from this
//! build).

use super::KnownFmu;
use crate::binary::{self, BinaryInfo};
use anyhow::{anyhow, bail, Context, Result};
use lv_cosim::fmi_version::FmiVersion;
use lv_cosim::platform::Platform;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One `--platform-binary` argument.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PlatformBinaryArg {
    /// The FMU's model identifier (`lv_pd:`), when given.
    pub fmu: Option<String>,
    pub platform: Platform,
    /// A binary, or a directory of binaries named after the FMUs.
    pub path: PathBuf,
}

impl std::str::FromStr for PlatformBinaryArg {
    type Err = anyhow::Error;
    /// `[ID:]PLATFORM=PATH` (the first `=` ends the platform: a Windows path keeps its `C:`).
    fn from_str(s: &str) -> Result<Self> {
        let (left, path) = s
            .split_once('=')
            .ok_or_else(|| anyhow!("`{s}`: expected [ID:]PLATFORM=FILE, e.g. lv_pd:win64=lv_pd.dll"))?;
        if path.is_empty() {
            bail!("`{s}`: no file after `=`");
        }
        let (fmu, platform) = match left.split_once(':') {
            Some((id, p)) if !id.is_empty() => (Some(id.to_string()), p),
            Some(_) => bail!("`{s}`: empty FMU identifier before `:`"),
            None => (None, left),
        };
        Ok(PlatformBinaryArg { fmu, platform: Platform::parse(platform)?, path: PathBuf::from(path) })
    }
}

/// A checked binary for one FMU and platform.
#[derive(Debug, Clone)]
pub struct Extra {
    pub platform: Platform,
    pub source: PathBuf,
    pub bytes: Vec<u8>,
    pub info: BinaryInfo,
}

/// The file of FMU `id` for `platform` in directory `dir`.
fn in_dir(dir: &Path, id: &str, platform: Platform) -> Result<PathBuf> {
    let names = [format!("{id}.{}", platform.os.extension()), platform.os.cargo_cdylib_name(id)];
    let tried: Vec<PathBuf> = names.iter().map(|n| dir.join(n)).collect();
    tried.iter().find(|p| p.is_file()).cloned().ok_or_else(|| {
        let shown: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
        anyhow!("no {platform} binary of {id} in {}: tried {}", dir.display(), shown.join(", "))
    })
}

/// Resolves and checks every argument against the selected FMUs, the platform the build
/// produces and the FMI versions it builds. Each binary goes to the FMUs of the FMI version it
/// exports the functions of (a directory of FMI 2.0 binaries and one of FMI 3.0 binaries can be
/// given for the same platform). Returns, per (version, model identifier), its extra binaries
/// (sorted by platform).
pub fn resolve(
    args: &[PlatformBinaryArg],
    selected: &[&KnownFmu],
    built: Platform,
    versions: &[FmiVersion],
) -> Result<BTreeMap<(FmiVersion, &'static str), Vec<Extra>>> {
    let mut out: BTreeMap<(FmiVersion, &'static str), Vec<Extra>> = BTreeMap::new();
    let ids: Vec<&str> = selected.iter().map(|f| f.id).collect();
    for a in args {
        let shown = format!(
            "--platform-binary {}{}={}",
            a.fmu.as_deref().map(|f| format!("{f}:")).unwrap_or_default(),
            a.platform,
            a.path.display()
        );
        if a.platform == built {
            bail!(
                "{shown}: this build produces binaries/{built}/ itself; --platform-binary adds the binaries of other platforms"
            );
        }
        let targets: Vec<&'static str> = match &a.fmu {
            Some(id) => match selected.iter().find(|f| f.id == id) {
                Some(f) => vec![f.id],
                None if super::known(id).is_some() => {
                    bail!("{shown}: {id} is not among the FMUs of this build ({})", ids.join(", "))
                }
                None => bail!("{shown}: no FMU `{id}` (known: {})", super::KNOWN.iter().map(|f| f.id).collect::<Vec<_>>().join(", ")),
            },
            None if a.path.is_dir() => selected.iter().map(|f| f.id).collect(),
            None if selected.len() == 1 => vec![selected[0].id],
            None => bail!(
                "{shown}: which FMU? write `<id>:{}={}` (one of {}), select one FMU with --only <id>, or give a directory \
                 holding a binary per FMU",
                a.platform,
                a.path.display(),
                ids.join(", ")
            ),
        };
        for id in targets {
            let file = if a.path.is_dir() { in_dir(&a.path, id, a.platform)? } else { a.path.clone() };
            let bytes = std::fs::read(&file).with_context(|| format!("{shown}: cannot read {}", file.display()))?;
            let refused = |v: FmiVersion, problems: Vec<String>| {
                anyhow!(
                    "{shown}: {} refused as {}:\n  - {}",
                    file.display(),
                    v.entry(a.platform, id),
                    problems.join("\n  - ")
                )
            };
            // The version whose functions it exports; with none, the checks of the first version
            // built say what is missing.
            let exported = binary::inspect(&bytes).ok().as_ref().and_then(binary::exported_version);
            let v = exported.unwrap_or(versions.first().copied().unwrap_or(FmiVersion::V2));
            let info = binary::check(&bytes, a.platform, v).map_err(|p| refused(v, p))?;
            if !versions.contains(&v) {
                let built: Vec<String> = versions.iter().map(FmiVersion::to_string).collect();
                bail!(
                    "{shown}: {} exports the {v} functions, but this build makes {} FMUs only (--fmi-version)",
                    file.display(),
                    built.join(" and ")
                );
            }
            let list = out.entry((v, id)).or_default();
            if list.iter().any(|e| e.platform == a.platform) {
                bail!("{shown}: a second {v} {} binary for {id}", a.platform);
            }
            list.push(Extra { platform: a.platform, source: file, bytes, info });
            list.sort_by_key(|e| e.platform);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<PlatformBinaryArg> {
        s.parse()
    }

    #[test]
    fn the_argument_syntax() {
        let a = parse("lv_pd:win64=C:\\build\\lv_pd.dll").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.fmu.as_deref(), Some("lv_pd"));
        assert_eq!(a.platform, Platform::WIN64);
        assert_eq!(a.path, PathBuf::from("C:\\build\\lv_pd.dll"));
        let a = parse("aarch64-linux=dir").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((a.fmu, a.platform.folder()), (None, "aarch64-linux".to_string()));
        let a = parse("x86_64-windows=dir").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.platform, Platform::WIN64, "FMI 3.0's tuple of win64");
        for bad in ["win64", "lv_pd:win64=", ":win64=x", "lv_pd:win65=x", "x86_64-vms=x"] {
            assert!(parse(bad).is_err(), "{bad} accepted");
        }
    }
}
