//! `lvfmu build`: builds the FMU cdylibs (release, feature `export`) and packages each as
//! `<out>/<modelIdentifier>.fmu`:
//!
//! ```text
//! modelDescription.xml          lv_model_description::to_xml(model_info(), now, UTC)
//! binaries/linux64/<id>.so      target/fmu-build/release/lib<id>.so
//! documentation/index.html      documentation_html()
//! ```
//!
//! The XML and the documentation come from the FMU crates linked into `lvfmu` as plain rlibs
//! (without `export`), so the table that wrote the XML is the table compiled into the binary.

use anyhow::{bail, Context, Result};
use lv_model_description::to_xml;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// One FMU of the workspace (the registry's entry: package, model identifier = lib name =
/// binary name, role, and the functions of its crate that give the packaged texts).
pub use lv_fmus::Fmu as KnownFmu;
/// Every FMU `lvfmu build` packages, in build order: the registry.
pub use lv_fmus::FMUS as KNOWN;

/// The FMU of the workspace with this model identifier.
pub fn known(id: &str) -> Option<&'static KnownFmu> {
    lv_fmus::by_id(id)
}

/// Where a binary of an FMU lives in the archive (FMI 2.0, 64-bit Linux).
pub fn binary_entry(id: &str) -> String {
    format!("binaries/linux64/{id}.so")
}

pub const MODEL_DESCRIPTION: &str = "modelDescription.xml";
pub const DOCUMENTATION: &str = "documentation/index.html";

fn is_workspace_root(dir: &Path) -> bool {
    fs::read_to_string(dir.join("Cargo.toml")).is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]"))
}

/// The workspace root: the parent of this crate's manifest directory at compile time when it
/// is still there, else the first directory above the current one whose Cargo.toml has a
/// `[workspace]` section.
pub fn workspace_root() -> Result<PathBuf> {
    let compiled = Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Some(p) = compiled.parent() {
        if is_workspace_root(p) {
            return Ok(p.to_path_buf());
        }
    }
    let cwd = std::env::current_dir().context("cannot read the current directory")?;
    cwd.ancestors().find(|d| is_workspace_root(d)).map(Path::to_path_buf).ok_or_else(|| {
        anyhow::anyhow!(
            "no Cargo workspace found: neither {} nor any directory above {} has a Cargo.toml with [workspace]",
            compiled.display(),
            cwd.display()
        )
    })
}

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

/// Runs `cargo build --release --features <pkg>/export -p <pkg>… --target-dir <target>`,
/// cargo's output streamed through. Returns the directory holding the built `lib<id>.so`.
fn cargo_build(root: &Path, fmus: &[&KnownFmu]) -> Result<PathBuf> {
    let target = root.join("target").join("fmu-build");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root).arg("build").arg("--release").arg("--target-dir").arg(&target);
    for f in fmus {
        cmd.arg("-p").arg(f.package);
    }
    let features: Vec<String> = fmus.iter().map(|f| format!("{}/export", f.package)).collect();
    cmd.arg("--features").arg(features.join(","));
    let shown = format!("{cmd:?}");
    eprintln!("running {shown}");
    // stdout/stderr inherited: cargo's progress and diagnostics go straight to the user.
    let status = cmd.status().with_context(|| format!("cannot run {}", Path::new(&cargo).display()))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    Ok(target.join("release"))
}

/// Writes one `.fmu` (zip, deflate) atomically: a temporary file (named after this process, so
/// concurrent builds do not collide) renamed into place.
pub fn write_fmu(path: &Path, xml: &str, id: &str, so: &[u8], doc: &str) -> Result<()> {
    use zip::write::SimpleFileOptions;
    let tmp = path.with_extension(format!("fmu.{}.part", std::process::id()));
    let err = || format!("cannot write {}", tmp.display());
    let write = || -> Result<()> {
        let file = fs::File::create(&tmp).with_context(err)?;
        let mut z = zip::ZipWriter::new(file);
        let deflate = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
        let entries: [(String, &[u8], u32); 3] = [
            (MODEL_DESCRIPTION.to_string(), xml.as_bytes(), 0o644),
            (binary_entry(id), so, 0o755),
            (DOCUMENTATION.to_string(), doc.as_bytes(), 0o644),
        ];
        for (name, bytes, mode) in entries {
            z.start_file(&name, deflate.unix_permissions(mode)).with_context(err)?;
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

/// `lvfmu build [--out DIR]`: every FMU of [`KNOWN`]. Returns the written paths.
pub fn build(out: Option<PathBuf>) -> Result<Vec<PathBuf>> {
    let root = workspace_root()?;
    let out = out.unwrap_or_else(|| root.join("target").join("fmu"));
    let fmus: Vec<&KnownFmu> = KNOWN.iter().collect();
    let release = cargo_build(&root, &fmus)?;
    fs::create_dir_all(&out).with_context(|| format!("cannot create {}", out.display()))?;
    let date = now_utc();
    let mut written = Vec::new();
    for f in fmus {
        let info = (f.model_info)();
        if info.model_identifier != f.id {
            bail!(
                "{}: model_info().model_identifier is \"{}\", expected \"{}\" (the lib name)",
                f.package,
                info.model_identifier,
                f.id
            );
        }
        let so_path = release.join(format!("lib{}.so", f.id));
        let so = fs::read(&so_path).with_context(|| format!("cannot read {}", so_path.display()))?;
        let xml = to_xml(info, &date);
        let doc = (f.documentation_html)();
        let path = out.join(format!("{}.fmu", f.id));
        write_fmu(&path, &xml, f.id, &so, &doc)?;
        println!(
            "wrote {} ({} variables, guid {}, {} KiB binary)",
            path.display(),
            info.variables.len(),
            lv_model_description::token(info),
            so.len() / 1024
        );
        written.push(path);
    }
    Ok(written)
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
