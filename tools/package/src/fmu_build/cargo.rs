//! The two ways `lvfmu build` compiles the FMU cdylibs:
//!
//! - plain: `cargo build --release` for the build host (target dir `target/fmu-build`), the
//!   platform folder named from the host ([`Platform::host`]);
//! - portable (`--portable`): `cargo zigbuild --release --target x86_64-unknown-linux-gnu.2.17`
//!   (target dir `target/fmu-portable`): zig links against glibc 2.17 symbol stubs, so the
//!   `.so` loads on every Linux with glibc ≥ 2.17 (RHEL/CentOS 7 and later, the manylinux2014
//!   baseline). Needs cargo-zigbuild, zig and the Rust standard library for
//!   x86_64-unknown-linux-gnu; [`probe_portable_tools`] finds them the way cargo-zigbuild does
//!   and [`missing_tools`] says exactly what to install.

use super::KnownFmu;
use crate::binary::GlibcVersion;
use crate::version::VersionBuild;
use anyhow::{bail, Context, Result};
use lv_cosim::fmi_version::FmiVersion;
use lv_cosim::platform::Platform;
use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The target cargo-zigbuild builds the portable FMUs for (the `.2.17` suffix: glibc version).
pub const PORTABLE_TARGET: &str = "x86_64-unknown-linux-gnu.2.17";
/// The Rust target of [`PORTABLE_TARGET`] (the name of cargo's output folder).
pub const PORTABLE_RUST_TARGET: &str = "x86_64-unknown-linux-gnu";
/// The glibc baseline of `--portable`.
pub fn glibc_baseline() -> GlibcVersion {
    GlibcVersion(vec![2, 17])
}
/// The pip requirement of zig (the version measured to work here).
pub const ZIGLANG_REQUIREMENT: &str = "ziglang==0.17.0";
/// The cargo-zigbuild version measured to work here (`cargo install`).
pub const CARGO_ZIGBUILD_VERSION: &str = "0.24.1";
/// The pip requirement of cargo-zigbuild (PyPI's wheel with the binary; the test command's).
pub const CARGO_ZIGBUILD_WHEEL: &str = "cargo-zigbuild==0.24.0";

/// How a build compiles and where cargo puts the cdylibs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flavor {
    Plain,
    Portable,
}

impl Flavor {
    /// The platform folder of the binaries this flavor builds.
    pub fn platform(self) -> Result<Platform> {
        match self {
            Flavor::Plain => Platform::host(),
            Flavor::Portable => Ok(Platform::LINUX64),
        }
    }

    fn target_dir(self, root: &Path) -> PathBuf {
        root.join("target").join(match self {
            Flavor::Plain => "fmu-build",
            Flavor::Portable => "fmu-portable",
        })
    }

    /// Where the FMI 3.0 cdylibs of the last FMI 3.0 build are kept (`target/fmu-build/fmi3`,
    /// `target/fmu-portable/fmi3`): [`build`] copies them there from cargo's output directory.
    pub fn fmi3_dir(self, root: &Path) -> PathBuf {
        self.target_dir(root).join("fmi3")
    }

    /// cargo's target directory for a build of `version`: FMI 2.0 in `target/fmu-build`
    /// (`target/fmu-portable`), FMI 3.0 in its `cargo3/`. Apart because cargo keeps one cdylib
    /// per package and profile, whatever its features: in one directory each build of the other
    /// version compiled the six FMU crates again (15-20 s per version and `lvfmu build`, with
    /// nothing changed). The price: the FMU crates' dependencies are compiled once per version.
    fn cargo_target_dir(self, root: &Path, version: FmiVersion) -> PathBuf {
        match version {
            FmiVersion::V2 => self.target_dir(root),
            FmiVersion::V3 => self.target_dir(root).join("cargo3"),
        }
    }

    /// The directory holding the cdylibs cargo built for `version`.
    pub fn output_dir(self, root: &Path, version: FmiVersion) -> PathBuf {
        let dir = self.cargo_target_dir(root, version);
        match self {
            Flavor::Plain => dir.join("release"),
            Flavor::Portable => dir.join(PORTABLE_RUST_TARGET).join("release"),
        }
    }
}

fn cargo() -> OsString {
    std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into())
}

/// Runs `cargo build` (plain) or `cargo zigbuild --target x86_64-unknown-linux-gnu.2.17`
/// (portable) `--release --features <pkg>/export -p <pkg>… --target-dir <dir>` (`<pkg>/export3`
/// for FMI 3.0), cargo's output streamed through. Returns the directory holding the built
/// cdylibs (FMI 3.0: their copies in [`Flavor::fmi3_dir`]). Each version has its own cargo target
/// directory ([`Flavor::cargo_target_dir`]), so a build with nothing changed compiles nothing.
pub fn build(root: &Path, fmus: &[&KnownFmu], flavor: Flavor, version: FmiVersion) -> Result<PathBuf> {
    if flavor == Flavor::Portable {
        let probe = probe_portable_tools(root);
        if let Some(msg) = missing_tools(&probe) {
            bail!("{msg}");
        }
        eprintln!(
            "portable build with {} and {}",
            probe.zigbuild.as_deref().unwrap_or("?"),
            probe.zig.as_deref().unwrap_or("?")
        );
    }
    let cargo = cargo();
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root);
    match flavor {
        Flavor::Plain => cmd.arg("build"),
        Flavor::Portable => cmd.arg("zigbuild").arg("--target").arg(PORTABLE_TARGET),
    };
    cmd.arg("--release").arg("--target-dir").arg(flavor.cargo_target_dir(root, version));
    for f in fmus {
        cmd.arg("-p").arg(f.package);
    }
    let features: Vec<String> = fmus.iter().map(|f| format!("{}/{}", f.package, version.feature())).collect();
    cmd.arg("--features").arg(features.join(","));
    let shown = format!("{cmd:?}");
    eprintln!("running {shown}");
    // stdout/stderr inherited: cargo's progress and diagnostics go straight to the user.
    let status = cmd.status().with_context(|| format!("cannot run {}", Path::new(&cargo).display()))?;
    if !status.success() {
        bail!("{shown} failed ({status})");
    }
    let release = flavor.output_dir(root, version);
    if version == FmiVersion::V2 {
        return Ok(release);
    }
    // The FMI 3.0 cdylibs are copied to `<target dir>/fmi3/`, where the dlopen suites of
    // lv-fmu-tests and the docs find them (beside `release/`, the FMI 2.0 ones).
    let kept = flavor.fmi3_dir(root);
    std::fs::create_dir_all(&kept).with_context(|| format!("cannot create {}", kept.display()))?;
    let os = flavor.platform()?.os;
    for f in fmus {
        let name = os.cargo_cdylib_name(f.id);
        std::fs::copy(release.join(&name), kept.join(&name))
            .with_context(|| format!("cannot copy {} to {}", release.join(&name).display(), kept.display()))?;
    }
    Ok(kept)
}

/// What [`probe_portable_tools`] found: each tool's version line, or why it is not usable.
#[derive(Debug, Clone)]
pub struct ToolProbe {
    pub zigbuild: Result<String, String>,
    /// The `cargo-zigbuild` that answered (an absolute path when found on PATH), or None.
    pub zigbuild_program: Option<PathBuf>,
    pub zig: Result<String, String>,
    pub rust_std: Result<PathBuf, String>,
}

/// Runs `program args…` and returns its trimmed stdout when it succeeds.
fn output_of(program: &OsString, args: &[&str], dir: &Path) -> Result<String, String> {
    let shown = format!("`{} {}`", Path::new(program).display(), args.join(" "));
    match Command::new(program).args(args).current_dir(dir).output() {
        Err(e) => Err(format!("{shown}: {e}")),
        Ok(o) if !o.status.success() => {
            let err = String::from_utf8_lossy(&o.stderr);
            Err(format!("{shown} failed ({}): {}", o.status, err.lines().next().unwrap_or("").trim()))
        }
        Ok(o) => Ok(String::from_utf8_lossy(&o.stdout).trim().to_string()),
    }
}

/// Where `cargo zigbuild` finds `cargo-zigbuild`: `$CARGO_HOME/bin` (default `~/.cargo/bin`)
/// when it is there, then PATH.
fn zigbuild_candidates() -> Vec<OsString> {
    let cargo_home = std::env::var_os("CARGO_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cargo")));
    let mut candidates: Vec<OsString> = Vec::new();
    if let Some(h) = cargo_home {
        let exe = h.join("bin").join(format!("cargo-zigbuild{}", std::env::consts::EXE_SUFFIX));
        if exe.is_file() {
            candidates.push(exe.into_os_string());
        }
    }
    candidates.push("cargo-zigbuild".into());
    candidates
}

/// `program` as an absolute path: itself when it is one, else its first match on PATH (else as
/// given).
fn absolute_program(program: &OsString) -> PathBuf {
    let p = Path::new(program);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    std::env::var_os("PATH")
        .and_then(|path| std::env::split_paths(&path).map(|d| d.join(p)).find(|f| f.is_file()))
        .unwrap_or_else(|| p.to_path_buf())
}

/// Looks for the portable build's tools as cargo and cargo-zigbuild do: `cargo-zigbuild` in
/// `$CARGO_HOME/bin` or on PATH;
/// zig as `$CARGO_ZIGBUILD_PYTHON_PATH -m ziglang` (default `python3`, the pip package) or
/// `$CARGO_ZIGBUILD_ZIG_PATH` (default `zig`); the Rust standard library of
/// x86_64-unknown-linux-gnu under `rustc --print target-libdir`.
pub fn probe_portable_tools(root: &Path) -> ToolProbe {
    // `cargo zigbuild` runs `cargo-zigbuild` from $CARGO_HOME/bin or PATH (the subcommand
    // itself refuses `--version`; the binary answers it).
    let candidates = zigbuild_candidates();
    let mut tried = Vec::new();
    let mut zigbuild = Err(String::new());
    let mut zigbuild_program = None;
    for c in &candidates {
        match output_of(c, &["--version"], root) {
            Ok(v) if v.starts_with("cargo-zigbuild") => {
                zigbuild = Ok(v);
                zigbuild_program = Some(absolute_program(c));
                break;
            }
            Ok(v) => tried.push(format!("`{} --version` printed `{v}`", Path::new(c).display())),
            Err(e) => tried.push(e),
        }
    }
    let zigbuild = zigbuild.map_err(|_| tried.join("; "));
    let python = std::env::var_os("CARGO_ZIGBUILD_PYTHON_PATH").unwrap_or_else(|| "python3".into());
    let zig_bin = std::env::var_os("CARGO_ZIGBUILD_ZIG_PATH").unwrap_or_else(|| "zig".into());
    let zig = match output_of(&python, &["-m", "ziglang", "version"], root) {
        Ok(v) => Ok(format!("zig {v} ({} -m ziglang)", Path::new(&python).display())),
        Err(e1) => match output_of(&zig_bin, &["version"], root) {
            Ok(v) => Ok(format!("zig {v} ({})", Path::new(&zig_bin).display())),
            Err(e2) => Err(format!("{e1}; {e2}")),
        },
    };
    let rustc = std::env::var_os("RUSTC").unwrap_or_else(|| "rustc".into());
    let rust_std =
        output_of(&rustc, &["--print", "target-libdir", "--target", PORTABLE_RUST_TARGET], root).and_then(|dir| {
            let dir = PathBuf::from(dir);
            let has_std = std::fs::read_dir(&dir).is_ok_and(|entries| {
                entries.flatten().any(|e| {
                    let n = e.file_name();
                    let n = n.to_string_lossy();
                    n.starts_with("libstd-") && n.ends_with(".rlib")
                })
            });
            if has_std {
                Ok(dir)
            } else {
                Err(format!("no libstd-*.rlib in {}", dir.display()))
            }
        });
    ToolProbe { zigbuild, zigbuild_program, zig, rust_std }
}

/// The message for whatever of [`ToolProbe`] is missing, with the exact install commands;
/// `None` when everything is there.
pub fn missing_tools(p: &ToolProbe) -> Option<String> {
    let mut lines = Vec::new();
    if let Err(e) = &p.zigbuild {
        lines.push(format!(
            "  - cargo-zigbuild: install it with `pip install {CARGO_ZIGBUILD_WHEEL}` (PyPI's wheel carries the \
             binary: seconds; its bin directory must be on PATH) or `cargo install cargo-zigbuild --version \
             {CARGO_ZIGBUILD_VERSION} --locked` (about 2 min on 2 cores)\n      tried {e}"
        ));
    }
    if let Err(e) = &p.zig {
        lines.push(format!(
            "  - zig: install it with `pip install {ZIGLANG_REQUIREMENT}` into the python3 on PATH, e.g. \
             `python3 -m venv .venv && .venv/bin/pip install -r tests/requirements-portable.txt && export PATH=$PWD/.venv/bin:$PATH` \
             (or put a zig 0.17 on PATH)\n      tried {e}"
        ));
    }
    if let Err(e) = &p.rust_std {
        lines.push(format!(
            "  - the Rust standard library for {PORTABLE_RUST_TARGET}: install it with `rustup target add {PORTABLE_RUST_TARGET}`\n      tried {e}"
        ));
    }
    if lines.is_empty() {
        return None;
    }
    Some(format!(
        "lvfmu build --portable builds for {PORTABLE_TARGET} (glibc {}) with cargo-zigbuild and zig; missing:\n{}\n\
         (the plain `lvfmu build` needs none of these)",
        glibc_baseline(),
        lines.join("\n")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_message_names_each_missing_tool_and_its_install_command() {
        let all = ToolProbe {
            zigbuild: Ok("cargo-zigbuild 0.24.1".into()),
            zigbuild_program: Some(PathBuf::from("/bin/cargo-zigbuild")),
            zig: Ok("zig 0.17.0".into()),
            rust_std: Ok(PathBuf::from("/x")),
        };
        assert!(missing_tools(&all).is_none());
        let none = ToolProbe {
            zigbuild: Err("a".into()),
            zigbuild_program: None,
            zig: Err("b".into()),
            rust_std: Err("c".into()),
        };
        let m = missing_tools(&none).unwrap_or_default();
        assert!(m.contains("cargo install cargo-zigbuild --version 0.24.1 --locked"), "{m}");
        assert!(m.contains("pip install cargo-zigbuild==0.24.0"), "{m}");
        assert!(m.contains("pip install ziglang==0.17.0"), "{m}");
        assert!(m.contains("rustup target add x86_64-unknown-linux-gnu"), "{m}");
        let only_zig = ToolProbe { zig: Err("b".into()), ..all };
        let m = missing_tools(&only_zig).unwrap_or_default();
        assert!(m.contains("pip install ziglang") && !m.contains("cargo install") && !m.contains("rustup"), "{m}");
    }
}
