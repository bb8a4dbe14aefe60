//! Where this `lvfmu` finds its FMUs: an installation (the wheel: `<prefix>/bin/lvfmu` with
//! `<prefix>/share/lvfmu/{fmu,fmu3,ssp}`) or a checkout of the workspace (`target/fmu`,
//! `target/fmu3`, what `lvfmu build` writes). An installed `lvfmu` never falls back to a
//! workspace: what needs one (`build`, `docs`, the default output directories under `target/`)
//! says so.

use anyhow::{bail, Context, Result};
use lv_cosim::fmi_version::FmiVersion;
use std::fs;
use std::path::{Path, PathBuf};

/// The variable that points an `lvfmu` at an installation's data directory explicitly (the layout
/// of `<prefix>/share/lvfmu`).
pub const SHARE_DIR_VAR: &str = "LVFMU_SHARE_DIR";

/// The data directory of an installed `lvfmu`: `$LVFMU_SHARE_DIR`, else `<exe>/../../share/lvfmu`
/// next to this executable (`<prefix>/bin/lvfmu`), when it holds `fmu/`. None for a build in a
/// workspace (`target/release/lvfmu`).
pub fn installed_share() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os(SHARE_DIR_VAR) {
        return Some(PathBuf::from(d));
    }
    let exe = std::env::current_exe().ok()?;
    let share = exe.parent()?.parent()?.join("share").join("lvfmu");
    share.join("fmu").is_dir().then_some(share)
}

fn is_workspace_root(dir: &Path) -> bool {
    fs::read_to_string(dir.join("Cargo.toml")).is_ok_and(|t| t.lines().any(|l| l.trim() == "[workspace]"))
}

/// `dir`, or the default `--fmu-dir` of every command that runs FMUs: the installation's
/// `share/lvfmu/fmu` / `fmu3`, else where `lvfmu build` writes the FMUs of FMI version `v`
/// (`<workspace>/target/fmu`, `<workspace>/target/fmu3`).
pub fn fmu_dir_or_default(dir: Option<PathBuf>, v: FmiVersion) -> Result<PathBuf> {
    match (dir, installed_share()) {
        (Some(d), _) => Ok(d),
        (None, Some(share)) => Ok(share.join(v.default_dir())),
        (None, None) => Ok(workspace_root()?.join("target").join(v.default_dir())),
    }
}

/// The workspace root: the first directory above this crate's manifest directory at compile
/// time (`tools/package`) whose Cargo.toml has a `[workspace]` section, when it is still there,
/// else the first such directory above the current one. An installed `lvfmu`
/// ([`installed_share`]) has none, whatever the directories around it.
pub fn workspace_root() -> Result<PathBuf> {
    if let Some(share) = installed_share() {
        bail!(
            "this lvfmu is an installed one (its FMUs and SSP files are in {}): building the FMUs, `lvfmu docs` \
             and the default output directories under target/ need a checkout of the workspace and cargo \
             (give --out DIR where a command writes files)",
            share.display()
        );
    }
    let compiled = Path::new(env!("CARGO_MANIFEST_DIR"));
    if let Some(p) = compiled.ancestors().skip(1).find(|d| is_workspace_root(d)) {
        return Ok(p.to_path_buf());
    }
    let cwd = std::env::current_dir().context("cannot read the current directory")?;
    cwd.ancestors().find(|d| is_workspace_root(d)).map(Path::to_path_buf).ok_or_else(|| {
        anyhow::anyhow!(
            "no Cargo workspace found: neither above {} nor above {} is a Cargo.toml with [workspace]",
            compiled.display(),
            cwd.display()
        )
    })
}
