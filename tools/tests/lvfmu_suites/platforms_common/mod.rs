//! Helpers of tests/platforms.rs and tests/platforms_zig.rs: temp directories, the command,
//! the archive's entries, `lvfmu build --only ID --platform-binary …`.
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use lv_cosim::platform::Platform;

use super::common::fmu_dir;

pub fn tmp(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("platforms").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn lvfmu(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output().unwrap()
}

pub fn text(o: &Output) -> String {
    format!(
        "status {}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

pub fn pd() -> &'static str {
    lv_fmus::autopilot(lv_reference::scenario::AutopilotKind::Pd).unwrap().id
}

pub fn entry(fmu: &Path, name: &str) -> Vec<u8> {
    let mut z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut f = z.by_name(name).unwrap_or_else(|e| panic!("{}: {name}: {e}", fmu.display()));
    let mut b = Vec::new();
    f.read_to_end(&mut b).unwrap();
    b
}

pub fn entries(fmu: &Path) -> Vec<String> {
    let z = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut n: Vec<String> = z.file_names().map(|r| r.unwrap().into_owned()).collect();
    n.sort();
    n
}

/// The plain build's linux64 `.so` of `id`, copied out of its `.fmu` under another name.
pub fn renamed_copy(id: &str, dir: &Path, name: &str) -> PathBuf {
    let so = entry(&fmu_dir().join(format!("{id}.fmu")), &Platform::LINUX64.entry(id));
    let p = dir.join(name);
    std::fs::write(&p, so).unwrap();
    p
}

/// `lvfmu build --only <id> --out <dir> --platform-binary …`.
pub fn build_with(dir: &Path, id: &str, extra: &[String]) -> Output {
    build_args(dir, id, extra, false)
}

/// `lvfmu build --portable --only <id> --out <dir> --platform-binary …`.
pub fn build_portable_with(dir: &Path, id: &str, extra: &[String]) -> Output {
    build_args(dir, id, extra, true)
}

pub fn build_args(dir: &Path, id: &str, extra: &[String], portable: bool) -> Output {
    let mut args = vec!["build".to_string(), "--only".into(), id.into(), "--out".into(), dir.display().to_string()];
    if portable {
        args.push("--portable".into());
    }
    for e in extra {
        args.push("--platform-binary".into());
        args.push(e.clone());
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    lvfmu(&args)
}
