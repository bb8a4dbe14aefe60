//! `lvfmu build`: builds the FMU cdylibs (release; feature `export` for FMI 2.0, `export3` for
//! FMI 3.0, one cargo call per version) and packages each as `<out>/<modelIdentifier>.fmu`
//! (`target/fmu/` for FMI 2.0, `target/fmu3/` for FMI 3.0, same file names):
//!
//! ```text
//! modelDescription.xml              lv_model_description::to_xml / to_xml3(model_info(), now, UTC)
//! binaries/<platform>/<id>.<ext>    the cdylib of this build (platform: the host, or x86-64 Linux with
//!                                   --portable; folder linux64 in FMI 2.0, x86_64-linux in FMI 3.0)
//! binaries/<other>/<id>.<ext>       --platform-binary: built elsewhere, checked (extra.rs)
//! documentation/index.html          documentation_html()
//! ```
//!
//! The XML and the documentation come from the FMU crates linked into `lvfmu` as plain rlibs
//! (without `export`), so the table that wrote the XML is the table compiled into the binary.
//! Every binary is checked with [`crate::binary::check`] before it is packaged (format and
//! architecture of its platform folder, exactly the version's exports: the 44 `fmi2*`, or the
//! `fmi3*` set); a `--portable` binary also must need no glibc symbol version above 2.17. The
//! table is checked with the version's rules first.

pub mod cargo;
pub mod extra;

pub use crate::version::VersionBuild;
pub use cargo::{Flavor, PORTABLE_TARGET};
pub use extra::PlatformBinaryArg;

use crate::binary;
use anyhow::{bail, Context, Result};
use lv_cosim::fmi_version::{FmiVersion, FmiVersions};
use lv_cosim::platform::Platform;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One FMU of the workspace (the registry's entry: package, model identifier = lib name =
/// binary name, role, and the functions of its crate that give the packaged texts).
pub use lv_fmus::Fmu as KnownFmu;
/// Every FMU `lvfmu build` packages, in build order: the registry.
pub use lv_fmus::FMUS as KNOWN;

/// The FMU of the workspace with this model identifier.
pub fn known(id: &str) -> Option<&'static KnownFmu> {
    lv_fmus::by_id(id)
}

/// Where the linux64 binary of an FMU lives in the archive (the platform of `--portable` and of
/// a build on x86-64 Linux); [`Platform::entry`] for any platform.
pub fn binary_entry(id: &str) -> String {
    Platform::LINUX64.entry(id)
}

pub use lv_cosim::archive::{DOCUMENTATION, MODEL_DESCRIPTION};

pub use crate::home::{fmu_dir_or_default, workspace_root};

/// ISO 8601 UTC, seconds resolution (`2024-05-01T12:34:56Z`), of a time since the Unix epoch.
pub fn iso8601_utc(secs_since_epoch: u64) -> String {
    let days = (secs_since_epoch / 86_400) as i64;
    let rem = secs_since_epoch % 86_400;
    // Civil date from days since 1970-01-01 (H. Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", rem / 3600, (rem / 60) % 60, rem % 60)
}

/// Now, as [`iso8601_utc`].
pub fn now_utc() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    iso8601_utc(secs)
}

/// Writes one `.fmu` (zip, deflate) atomically: a temporary file (named after this process, so
/// concurrent builds do not collide) renamed into place. `binaries`: (archive entry, bytes).
pub fn write_fmu(path: &Path, xml: &str, binaries: &[(String, &[u8])], doc: &str) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let tmp = path.with_extension(format!("fmu.{}.part", std::process::id()));
    let err = || format!("cannot write {}", tmp.display());
    let write = || -> Result<()> {
        let file = fs::File::create(&tmp).with_context(err)?;
        let mut z = zip::ZipWriter::new(file);
        let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        let mut entries: Vec<(&str, &[u8], u32)> = vec![(MODEL_DESCRIPTION, xml.as_bytes(), 0o644)];
        entries.extend(binaries.iter().map(|(name, bytes)| (name.as_str(), *bytes, 0o755)));
        entries.push((DOCUMENTATION, doc.as_bytes(), 0o644));
        for (name, bytes, mode) in entries {
            z.start_file(name, deflate.unix_permissions(mode)).with_context(err)?;
            z.write_all(bytes).with_context(err)?;
        }
        z.finish().with_context(err)?;
        fs::rename(&tmp, path).with_context(|| format!("cannot rename {} to {}", tmp.display(), path.display()))
    };
    let r = write();
    if r.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    r
}

/// What `lvfmu build` does (its command-line arguments).
#[derive(Debug, Clone, Default)]
pub struct BuildOptions {
    /// Output directory of the FMI 2.0 FMUs, or of the FMI 3.0 ones when only those are built
    /// (default `<workspace>/target/fmu`, `<workspace>/target/fmu3`).
    pub out: Option<PathBuf>,
    /// Output directory of the FMI 3.0 FMUs when both versions are built (default: `out` with
    /// `3` appended to its name, e.g. `target/fmu3`).
    pub out3: Option<PathBuf>,
    /// The FMI versions built (default both).
    pub versions: FmiVersions,
    /// Build for x86_64-unknown-linux-gnu.2.17 with cargo-zigbuild (binaries/linux64).
    pub portable: bool,
    /// Only these FMUs (model identifiers); empty: every FMU of the registry.
    pub only: Vec<String>,
    /// Binaries built elsewhere, for other platform folders.
    pub platform_binaries: Vec<PlatformBinaryArg>,
}

impl BuildOptions {
    /// The output directory of FMI version `v` (see [`BuildOptions::out`], [`BuildOptions::out3`]).
    pub fn dir(&self, root: &Path, v: FmiVersion) -> PathBuf {
        let both = self.versions == FmiVersions::Both;
        match (v, &self.out, &self.out3) {
            (FmiVersion::V3, _, Some(d)) => d.clone(),
            (FmiVersion::V3, Some(d), None) if both => {
                let mut name = d.file_name().map(|n| n.to_os_string()).unwrap_or_else(|| "fmu".into());
                name.push("3");
                d.with_file_name(name)
            }
            (_, Some(d), _) => d.clone(),
            (v, None, _) => root.join("target").join(v.default_dir()),
        }
    }
}

/// `lvfmu build [--out DIR]` of the FMI 2.0 FMUs for the build host. Returns the written paths.
pub fn build(out: Option<PathBuf>) -> Result<Vec<PathBuf>> {
    build_version(out, FmiVersion::V2)
}

/// The FMUs of one FMI version for the build host, into `out` (default `target/fmu` or
/// `target/fmu3`). Returns the written paths.
pub fn build_version(out: Option<PathBuf>, v: FmiVersion) -> Result<Vec<PathBuf>> {
    let versions = match v {
        FmiVersion::V2 => FmiVersions::Two,
        FmiVersion::V3 => FmiVersions::Three,
    };
    build_with(&BuildOptions { out, versions, ..BuildOptions::default() })
}

/// The FMUs `--only` selects (all when empty), in registry order.
fn select(only: &[String]) -> Result<Vec<&'static KnownFmu>> {
    for id in only {
        if known(id).is_none() {
            let ids: Vec<&str> = KNOWN.iter().map(|f| f.id).collect();
            bail!("--only {id}: no such FMU (known: {})", ids.join(", "));
        }
    }
    Ok(KNOWN.iter().filter(|f| only.is_empty() || only.iter().any(|o| o == f.id)).collect())
}

/// `lvfmu build [--fmi-version 2|3|both] [--portable] [--only ID]… [--platform-binary
/// [ID:]PLATFORM=PATH]… [--out DIR] [--out3 DIR]`. Returns the written paths (FMI 3.0 first, as built).
pub fn build_with(o: &BuildOptions) -> Result<Vec<PathBuf>> {
    let root = workspace_root()?;
    let fmus = select(&o.only)?;
    let flavor = if o.portable { Flavor::Portable } else { Flavor::Plain };
    let platform = flavor.platform()?;
    let versions = o.versions.list();
    // The binaries from elsewhere are checked before the (long) build.
    let mut extras = extra::resolve(&o.platform_binaries, &fmus, platform, &versions)?;
    let date = now_utc();
    let mut written = Vec::new();
    // FMI 3.0 first: cargo's output directory then ends with the FMI 2.0 cdylibs (see cargo::build).
    for v in versions.into_iter().rev() {
        let out = o.dir(&root, v);
        let release = cargo::build(&root, &fmus, flavor, v)?;
        fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
        for f in &fmus {
            let extra = extras.remove(&(v, f.id)).unwrap_or_default();
            written.push(package(f, v, flavor, platform, &release, &extra, &out, &date)?);
        }
    }
    Ok(written)
}

/// Packages one FMU of one FMI version from the cdylib in `release` and the extra binaries.
#[allow(clippy::too_many_arguments)]
fn package(
    f: &KnownFmu,
    v: FmiVersion,
    flavor: Flavor,
    platform: Platform,
    release: &Path,
    extra: &[extra::Extra],
    out: &Path,
    date: &str,
) -> Result<PathBuf> {
    let info = (f.model_info)();
    if info.model_identifier != f.id {
        bail!(
            "{}: model_info().model_identifier is \"{}\", expected \"{}\" (the lib name)",
            f.package,
            info.model_identifier,
            f.id
        );
    }
    let problems = v.check(info);
    if !problems.is_empty() {
        bail!("{}: the variable table breaks {v} rules:\n  - {}", f.package, problems.join("\n  - "));
    }
    let so_path = release.join(platform.os.cargo_cdylib_name(f.id));
    let so = fs::read(&so_path).with_context(|| format!("cannot read {}", so_path.display()))?;
    let built = binary::check(&so, platform, v).map_err(|problems| {
        anyhow::anyhow!(
            "{}: not a valid {platform} {v} FMU binary:\n  - {}",
            so_path.display(),
            problems.join("\n  - ")
        )
    })?;
    if flavor == Flavor::Portable {
        check_glibc(&so_path, &built, &cargo::glibc_baseline())?;
    }
    let mut binaries: Vec<(String, &[u8])> = vec![(v.entry(platform, f.id), &so)];
    binaries.extend(extra.iter().map(|e| (v.entry(e.platform, f.id), e.bytes.as_slice())));
    let xml = v.model_description(info, date);
    let doc = (f.documentation_html)();
    let path = out.join(format!("{}.fmu", f.id));
    write_fmu(&path, &xml, &binaries, &doc)?;
    // FMI 3.0 writes an array (κ1..κ10) as one variable.
    let n_vars = match v {
        FmiVersion::V2 => info.variables.len(),
        FmiVersion::V3 => info.variables.iter().filter(|x| x.array.is_none_or(|a| a.index == 0)).count(),
    };
    println!(
        "wrote {} ({v}, {n_vars} variables, token {}, {} {} KiB{})",
        path.display(),
        lv_model_description::token(info),
        v.entry(platform, f.id),
        so.len() / 1024,
        built.glibc_summary().map(|g| format!(", {g}")).unwrap_or_default()
    );
    for e in extra {
        println!(
            "  + {} from {} ({}, {} KiB)",
            v.entry(e.platform, f.id),
            e.source.display(),
            e.info.describe(),
            e.bytes.len() / 1024
        );
    }
    Ok(path)
}

/// Refuses a binary that needs a glibc symbol version above `max`, naming the symbols.
pub fn check_glibc(path: &Path, info: &binary::BinaryInfo, max: &binary::GlibcVersion) -> Result<()> {
    let Some(g) = &info.glibc else {
        bail!("{}: no ELF version information read", path.display());
    };
    let above = g.above(max);
    if !above.is_empty() {
        let list: Vec<String> = above.iter().map(|(v, s)| format!("{s}@GLIBC_{v}")).collect();
        bail!("{}: needs glibc above {max}: {}", path.display(), list.join(", "));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_dates() {
        assert_eq!(iso8601_utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(iso8601_utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(iso8601_utc(1_709_251_199), "2024-02-29T23:59:59Z");
        assert_eq!(iso8601_utc(4_102_444_800), "2100-01-01T00:00:00Z");
    }
}
