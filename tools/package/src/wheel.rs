//! `lvfmu wheel [--out DIR]`: the Python wheel of `python/pyproject.toml` (maturin, `bindings =
//! "bin"`): the `lvfmu` command built for glibc 2.17 (`maturin build --zig --compatibility
//! manylinux2014`), the `lvfmu` Python module (python/lvfmu), and as wheel data — installed
//! under `<prefix>/share/lvfmu/` — the portable FMUs of both FMI versions (`fmu/`, `fmu3/`, the
//! binaries of `lvfmu build --portable`) and the case study's SSP files made from them (`ssp/`).
//!
//! The data directory is laid out first, in `target/wheel/lvfmu.data/data/share/lvfmu` (the
//! `data` of pyproject.toml), then maturin runs in `python/` in the workspace's own target
//! directory, for the build host's target, with one rustc flag for the `lvfmu` binary alone:
//! `-C linker=target/wheel/zigcc-x86_64-linux-gnu.2.17.sh`, a two-line script that links with
//! `cargo-zigbuild zig cc -target x86_64-linux-gnu.2.17` (zig's glibc 2.17 stubs; maturin's
//! manylinux2014 check then passes). Every other crate is the workspace build's own: only the
//! binary is linked again (seconds, where `maturin --zig` in a target directory of its own
//! compiled the whole dependency graph again, about 6 minutes of a core). Rust's standard
//! library for x86_64-unknown-linux-gnu needs glibc 2.17 at most; C code of a build script
//! compiled against the host's headers could need more, and the link against the 2.17 stubs
//! (then maturin's check) would refuse it. The price: `target/release/lvfmu` is this glibc-2.17
//! link of the same code until the next `cargo build` links it for the host again.

use anyhow::{bail, ensure, Context, Result};
use std::path::{Path, PathBuf};
use std::process::Command;

use crate::fmu_build::{build_with, cargo, BuildOptions};
use crate::home::workspace_root;
use lv_cosim::fmi_version::FmiVersions;

/// The pip requirement of maturin (the version measured to work here).
pub const MATURIN_REQUIREMENT: &str = "maturin==1.16.0";

/// `target/wheel/lvfmu.data/data/share/lvfmu`: what the wheel installs under `<prefix>/share/lvfmu`.
pub fn data_share(root: &Path) -> PathBuf {
    root.join("target").join("wheel").join("lvfmu.data").join("data").join("share").join("lvfmu")
}

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

/// The version line of `python3 -m maturin --version`, or what to install.
fn probe_maturin() -> Result<String> {
    let py = python();
    let o = Command::new(&py).args(["-m", "maturin", "--version"]).output();
    match o {
        Ok(o) if o.status.success() => Ok(String::from_utf8_lossy(&o.stdout).trim().to_string()),
        _ => bail!(
            "`{py} -m maturin` is not available: `pip install {MATURIN_REQUIREMENT} {} {}` (tests/requirements-portable.txt)",
            cargo::ZIGLANG_REQUIREMENT,
            cargo::CARGO_ZIGBUILD_WHEEL
        ),
    }
}

/// Every registry FMU of `from` (FMI 2.0) and `from3` (FMI 3.0), after `lvfmu validate
/// --max-glibc 2.17` finds no error in it: (source, FMI 3.0?) pairs. Writes nothing.
fn checked_fmus(from: &Path, from3: &Path) -> Result<Vec<(PathBuf, bool)>> {
    let opts = crate::validate::Options { max_glibc: Some(cargo::glibc_baseline()) };
    let mut all = Vec::new();
    for (src, v3) in [(from, false), (from3, true)] {
        for f in crate::fmu_build::KNOWN {
            let p = src.join(format!("{}.fmu", f.id));
            ensure!(
                p.is_file(),
                "--from-fmus: {} missing (`lvfmu build --portable --out DIR` writes DIR and DIR3)",
                p.display()
            );
            let rep = crate::validate::validate_fmu_with(&p, &opts);
            ensure!(rep.errors() == 0, "--from-fmus: {} is not a portable FMU of this workspace:\n{rep}", p.display());
            all.push((p, v3));
        }
    }
    Ok(all)
}

/// The linker script of the wheel's `lvfmu` (`target/wheel/zigcc-x86_64-linux-gnu.2.17.sh`),
/// written afresh: `cargo-zigbuild zig cc` for glibc 2.17 (cargo-zigbuild and zig as the portable
/// FMU build finds them; what to install when one is missing).
fn linker_script(root: &Path) -> Result<PathBuf> {
    // maturin builds for the host (the workspace build's crates): only x86_64 Linux makes a
    // manylinux x86_64 wheel that way.
    ensure!(
        cfg!(all(target_os = "linux", target_arch = "x86_64")),
        "lvfmu wheel makes the manylinux x86_64 wheel from this machine's own build: run it on x86_64 Linux"
    );
    let probe = cargo::probe_portable_tools(root);
    if let Some(msg) = cargo::missing_tools(&probe) {
        bail!("lvfmu wheel links the lvfmu command for glibc 2.17 with cargo-zigbuild and zig; missing:\n{msg}");
    }
    let zigbuild = probe.zigbuild_program.context("cargo-zigbuild answered but its path is unknown")?;
    let shown = zigbuild.display().to_string();
    ensure!(!shown.contains('\''), "the path of cargo-zigbuild contains a quote: {shown}");
    let dir = root.join("target").join("wheel");
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let script = dir.join("zigcc-x86_64-linux-gnu.2.17.sh");
    let text = format!(
        "#!/bin/sh\n# Written by `lvfmu wheel`: the linker of the wheel's lvfmu (glibc 2.17, zig through cargo-zigbuild).\n\
         exec '{shown}' zig cc -- -g -fno-sanitize=all -target x86_64-linux-gnu.2.17 \"$@\"\n"
    );
    std::fs::write(&script, text).with_context(|| format!("cannot write {}", script.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755))
            .with_context(|| format!("cannot make {} executable", script.display()))?;
    }
    Ok(script)
}

/// `python3 -m maturin build --release --compatibility manylinux2014 --out OUT -- -C
/// linker=<linker_script>` in python/, in the workspace's target directory (see the module doc).
fn maturin(root: &Path, out: &Path) -> Result<Command> {
    let script = linker_script(root)?;
    let mut cmd = Command::new(python());
    cmd.current_dir(root.join("python"))
        .args(["-m", "maturin", "build", "--release", "--compatibility", "manylinux2014", "--out"])
        .arg(out)
        .arg("--")
        .arg("-C")
        .arg(format!("linker={}", script.display()))
        .env("CARGO_TARGET_DIR", root.join("target"));
    Ok(cmd)
}

fn run(mut cmd: Command, what: &str) -> Result<()> {
    let shown = format!("{cmd:?}");
    eprintln!("wheel: {what}: running {shown}");
    let status = cmd.status().with_context(|| format!("cannot run {shown}"))?;
    ensure!(status.success(), "{shown} failed ({status})");
    Ok(())
}

/// `lvfmu wheel --compile-only`: links the wheel's lvfmu (maturin, see the module doc) and
/// writes no wheel, so that a later `lvfmu wheel` only packages; the data directory is created
/// empty when missing, never emptied. For a test command that compiles it beside other work.
pub fn compile_only() -> Result<()> {
    let root = workspace_root()?;
    let maturin_version = probe_maturin()?;
    let share = data_share(&root);
    std::fs::create_dir_all(&share).with_context(|| format!("cannot create {}", share.display()))?;
    let tmp = root.join("target").join("wheel").join(format!("compile-only-{}", std::process::id()));
    let r = maturin(&root, &tmp).and_then(|cmd| run(cmd, &maturin_version));
    let _ = std::fs::remove_dir_all(&tmp);
    r
}

/// Builds the wheel into `out`; returns its path. `from_fmus`: take the FMUs from DIR and DIR3
/// (what `lvfmu build --portable --out DIR` wrote; each validated at glibc 2.17, so foreign
/// platforms' binaries merged with --platform-binary come along) instead of building them.
pub fn build_wheel(out: &Path, from_fmus: Option<&Path>) -> Result<PathBuf> {
    let root = workspace_root()?;
    // The given FMUs are checked before anything is written or asked for (maturin, a build).
    let given = match from_fmus {
        Some(d) => {
            let mut name = d.file_name().map(|n| n.to_os_string()).unwrap_or_default();
            name.push("3");
            Some(checked_fmus(d, &d.with_file_name(name))?)
        }
        None => None,
    };
    let maturin_version = probe_maturin()?;
    let share = data_share(&root);
    if share.exists() {
        std::fs::remove_dir_all(&share).with_context(|| format!("cannot remove {}", share.display()))?;
    }
    let (fmu2, fmu3, ssp) = (share.join("fmu"), share.join("fmu3"), share.join("ssp"));
    match given {
        Some(fmus) => {
            for d in [&fmu2, &fmu3] {
                std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
            }
            for (p, v3) in fmus {
                let dst = if v3 { &fmu3 } else { &fmu2 };
                let name = p.file_name().context("an FMU path without a file name")?;
                std::fs::copy(&p, dst.join(name)).with_context(|| format!("cannot copy {}", p.display()))?;
            }
        }
        None => {
            build_with(&BuildOptions {
                out: Some(fmu2.clone()),
                out3: Some(fmu3.clone()),
                versions: FmiVersions::Both,
                portable: true,
                ..BuildOptions::default()
            })?;
        }
    }
    lv_cosim::ssp::write::write_all(&ssp, &fmu2)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let out = out.canonicalize().with_context(|| format!("cannot resolve {}", out.display()))?;
    let before: Vec<PathBuf> = wheels(&out);
    run(maturin(&root, &out)?, &maturin_version)?;
    let mut new: Vec<PathBuf> = wheels(&out).into_iter().filter(|w| !before.contains(w)).collect();
    if new.is_empty() {
        // Rebuilt under the same name: the newest wheel.
        new = wheels(&out);
        new.sort_by_key(|w| std::fs::metadata(w).and_then(|m| m.modified()).ok());
        new.reverse();
    }
    let wheel = new.into_iter().next().context("maturin wrote no lvfmu wheel")?;
    let size = std::fs::metadata(&wheel).map_or(0, |m| m.len());
    println!("{} ({:.1} MiB)", wheel.display(), size as f64 / (1024.0 * 1024.0));
    Ok(wheel)
}

/// The `lvfmu-*.whl` files in `dir`.
fn wheels(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .map(|r| {
            r.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension().is_some_and(|x| x == "whl")
                        && p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("lvfmu-"))
                })
                .collect()
        })
        .unwrap_or_default()
}
