//! Several platforms in one FMU with real foreign binaries, and the portable build
//! (`lvfmu build --portable`).
//!
//! Every test here is `#[ignore]`d: they need zig (`pip install ziglang==0.17.0`, found as
//! `python3 -m ziglang` or `zig`) and, for the portable build, cargo-zigbuild; `tests/run-all.sh`
//! installs both and runs them with `cargo test --release --workspace --test lvfmu_suites -- --ignored platforms_zig::`.
//! The foreign binaries are real ones, compiled at test time with `zig cc` from a C file that
//! defines the 44 `fmi2*` functions as stubs (win64 PE, darwin64 Mach-O, aarch64-linux ELF,
//! linux32 ELF); nothing binary is checked in.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use crate::platforms_common;
use common::fmu_dir;
use platforms_common::*;

use lv_cosim::platform::Platform;
use lv_package::binary::{self, GlibcVersion};
use lv_package::validate;
use std::path::{Path, PathBuf};
use std::process::Command;

// ---------------------------------------------------------------------------------------------
// Real foreign binaries from zig cc (run by tests/run-all.sh)
// ---------------------------------------------------------------------------------------------

/// `python3 -m ziglang` (pip's zig) or `zig`.
fn zig() -> Vec<String> {
    let python = std::env::var("CARGO_ZIGBUILD_PYTHON_PATH").unwrap_or_else(|_| "python3".into());
    let ok = |c: &[&str]| Command::new(c[0]).args(&c[1..]).output().is_ok_and(|o| o.status.success());
    if ok(&[&python, "-m", "ziglang", "version"]) {
        return vec![python, "-m".into(), "ziglang".into()];
    }
    if ok(&["zig", "version"]) {
        return vec!["zig".into()];
    }
    panic!("zig not found: `pip install ziglang==0.17.0` (tests/requirements-portable.txt) or put zig on PATH");
}

/// A C file defining `names` as stub functions (exported: dllexport / default visibility).
fn stub_source(names: &[&str]) -> String {
    let mut s = String::from(
        "#ifdef _WIN32\n#define EXPORT __declspec(dllexport)\n\
         int __stdcall DllMainCRTStartup(void *h, unsigned r, void *p) { (void)h; (void)r; (void)p; return 1; }\n\
         #else\n#define EXPORT __attribute__((visibility(\"default\")))\n#endif\n",
    );
    for n in names {
        s.push_str(&format!("EXPORT int {n}(void) {{ return 0; }}\n"));
    }
    s
}

/// `zig cc -target <target> -shared -nostdlib` of a stub exporting `names` (no C library: a
/// few kB, no libc build, a fraction of a second).
fn zig_stub(dir: &Path, target: &str, out: &str, names: &[&str]) -> PathBuf {
    let src = dir.join(format!("{out}.c"));
    std::fs::write(&src, stub_source(names)).unwrap();
    let out = dir.join(out);
    let z = zig();
    let o = Command::new(&z[0])
        .args(&z[1..])
        .args(["cc", "-target", target, "-shared", "-nostdlib", "-fPIC", "-o"])
        .arg(&out)
        .arg(&src)
        .output()
        .unwrap();
    assert!(o.status.success(), "zig cc -target {target}: {}", text(&o));
    out
}

fn all44() -> Vec<&'static str> {
    binary::FMI2_FUNCTIONS.to_vec()
}

#[test]
#[ignore = "needs zig and cargo-zigbuild: run by tests/run-all.sh"]
fn real_foreign_binaries_are_merged_and_the_fmu_validates() {
    let id = lv_fmus::plant().id;
    let dir = tmp("merge");
    let dll = zig_stub(&dir, "x86_64-windows-gnu", &format!("{id}.dll"), &all44());
    let dylib = zig_stub(&dir, "x86_64-macos", &format!("lib{id}.dylib"), &all44());
    let a64 = zig_stub(&dir, "aarch64-linux-gnu", &format!("lib{id}.so"), &all44());
    let x86 = zig_stub(&dir, "x86-linux-gnu", &format!("{id}_32.so"), &all44());
    for (p, f) in [(Platform::WIN64, &dll), (Platform::DARWIN64, &dylib)] {
        let info = binary::inspect(&std::fs::read(f).unwrap()).unwrap();
        assert_eq!(info.format, Some(p.os.format()), "{}", info.describe());
        assert_eq!(info.exports.len(), 44, "{}: {:?}", info.describe(), info.exports);
    }
    // The whole delivery: the portable linux64 build plus the four foreign binaries.
    let out = dir.join("fmu");
    let o = build_portable_with(
        &out,
        id,
        &[
            format!("{id}:win64={}", dll.display()),
            format!("{id}:darwin64={}", dylib.display()),
            format!("{id}:aarch64-linux={}", a64.display()),
            format!("{id}:linux32={}", x86.display()),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let fmu = out.join(format!("{id}.fmu"));
    let names = entries(&fmu);
    for p in ["linux64", "linux32", "win64", "darwin64", "aarch64-linux"] {
        let e = Platform::parse(p).unwrap().entry(id);
        assert!(names.contains(&e), "{e} not in {names:?}");
    }
    // The packaged bytes are the given files.
    assert_eq!(entry(&fmu, &Platform::WIN64.entry(id)), std::fs::read(&dll).unwrap());
    // lvfmu validate: clean, a note per binary.
    let o = lvfmu(&["validate", "--max-glibc", "2.17", fmu.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success() && t.contains(&format!("{id}.fmu: 0 errors, 0 warnings")), "{t}");
    for want in [
        "binaries/win64/lv_plant.dll: PE 64-bit X86_64 shared library, 44 fmi2* exports",
        "binaries/darwin64/lv_plant.dylib: Mach-O 64-bit X86_64 shared library, 44 fmi2* exports",
        "binaries/aarch64-linux/lv_plant.so: ELF 64-bit Aarch64 shared library, 44 fmi2* exports",
        "binaries/linux32/lv_plant.so: ELF 32-bit I386 shared library, 44 fmi2* exports",
    ] {
        assert!(t.contains(want), "no `{want}` in\n{t}");
    }
    // fmpy: validate_fmu finds nothing, and the merged FMU still runs (its portable linux64
    // binary) with the same result as the plain single-platform FMU.
    let script = r#"
import sys, numpy as np
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
merged, plain = sys.argv[1], sys.argv[2]
problems = validate_fmu(merged)
assert problems == [], problems
start = {'theta0': 0.1, 'q0': 0.02, 'delta_c': 0.01}
a = simulate_fmu(merged, stop_time=2.0, output_interval=0.01, start_values=start)
b = simulate_fmu(plain, stop_time=2.0, output_interval=0.01, start_values=start)
assert len(a) == len(b) == 201, (len(a), len(b))
assert a['theta'].max() - a['theta'].min() > 1e-3, 'theta does not move'
assert (a['theta'] == b['theta']).all() and (a['q'] == b['q']).all()
print('fmpy: validate_fmu [] ; merged == plain over', len(a), 'rows; theta 0 -> 2 s:', a['theta'][0], '->', a['theta'][-1])
"#;
    let plain = fmu_dir().join(format!("{id}.fmu"));
    let python = std::env::var("LVFMU_PYTHON").unwrap_or_else(|_| "python3".into());
    let o = Command::new(python).arg("-c").arg(script).arg(&fmu).arg(&plain).output().unwrap();
    assert!(o.status.success(), "fmpy (needs the tests/requirements.txt venv on PATH): {}", text(&o));
    eprintln!("{}", String::from_utf8_lossy(&o.stdout));
}

#[test]
#[ignore = "needs zig (pip install ziglang==0.17.0): run by tests/run-all.sh"]
fn real_foreign_binaries_with_the_wrong_symbols_or_architecture_are_refused() {
    let id = pd();
    let dir = tmp("refuse-real");
    let mut short: Vec<&str> = all44();
    short.retain(|n| *n != "fmi2DoStep" && *n != "fmi2GetReal");
    let missing = zig_stub(&dir, "x86_64-windows-gnu", "missing.dll", &short);
    let mut more = all44();
    more.push("helper_function");
    let extra = zig_stub(&dir, "x86_64-macos", "extra.dylib", &more);
    let pe64 = zig_stub(&dir, "x86_64-windows-gnu", "pe64.dll", &all44());
    let a64 = zig_stub(&dir, "aarch64-linux-gnu", "a64.so", &all44());
    let cases = [
        (
            format!("{id}:win64={}", missing.display()),
            "2 of the 44 FMI 2.0 functions not exported: fmi2GetReal, fmi2DoStep",
        ),
        (format!("{id}:darwin64={}", extra.display()), "1 exported symbols are not FMI 2.0 functions: helper_function"),
        (format!("{id}:win32={}", pe64.display()), "but win32 needs 32-bit I386"),
        (format!("{id}:aarch64-darwin={}", pe64.display()), "needs a Mach-O binary"),
        (format!("{id}:linux32={}", a64.display()), "but linux32 needs 32-bit I386"),
        (format!("{id}:win64={}", a64.display()), "needs a PE binary"),
    ];
    for (arg, why) in cases {
        let out = dir.join("out");
        let o = build_with(&out, id, std::slice::from_ref(&arg));
        let t = text(&o);
        assert!(!o.status.success() && t.contains(why), "{arg}: no `{why}` in\n{t}");
        assert!(!out.join(format!("{id}.fmu")).exists(), "{arg}: an FMU was written");
    }
}

#[test]
#[ignore = "needs zig (pip install ziglang==0.17.0): run by tests/run-all.sh"]
fn a_directory_gives_every_fmu_its_binary() {
    // win64=DIR: <id>.dll for every FMU, as a Windows build leaves them in target/fmu-build/release.
    let dir = tmp("dir");
    let bins = dir.join("win64");
    std::fs::create_dir_all(&bins).unwrap();
    for f in lv_fmus::FMUS {
        zig_stub(&bins, "x86_64-windows-gnu", &format!("{}.dll", f.id), &all44());
    }
    let out = dir.join("fmu");
    let o =
        lvfmu(&["build", "--out", out.to_str().unwrap(), "--platform-binary", &format!("win64={}", bins.display())]);
    assert!(o.status.success(), "{}", text(&o));
    for f in lv_fmus::FMUS {
        let fmu = out.join(format!("{}.fmu", f.id));
        assert!(entries(&fmu).contains(&Platform::WIN64.entry(f.id)), "{}", f.id);
        let rep = validate::validate_fmu(&fmu);
        assert_eq!((rep.errors(), rep.warnings()), (0, 0), "{rep}");
    }
    // One missing file: refused, naming it.
    std::fs::remove_file(bins.join(format!("{}.dll", pd()))).unwrap();
    let o =
        lvfmu(&["build", "--out", out.to_str().unwrap(), "--platform-binary", &format!("win64={}", bins.display())]);
    assert!(!o.status.success() && text(&o).contains(&format!("no win64 binary of {}", pd())), "{}", text(&o));
}

#[test]
#[ignore = "needs zig and cargo-zigbuild: run by tests/run-all.sh"]
fn the_portable_fmus_need_at_most_glibc_2_17_and_run_like_the_plain_ones() {
    let dir = tmp("portable");
    let o = lvfmu(&["build", "--portable", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let max = GlibcVersion(vec![2, 17]);
    for f in lv_fmus::FMUS {
        let fmu = dir.join(format!("{}.fmu", f.id));
        let rep = validate::validate_fmu_with(&fmu, &validate::Options { max_glibc: Some(max.clone()) });
        assert_eq!((rep.errors(), rep.warnings()), (0, 0), "{rep}");
        assert_eq!(rep.glibc.len(), 1, "{rep}");
        let highest = rep.glibc[0].1.clone().unwrap_or_else(|| panic!("{rep}"));
        assert!(highest <= max, "{}: GLIBC_{highest}", f.id);
        eprintln!("{}: highest GLIBC_{highest}", rep.glibc[0].0);
    }
    // The same closed loop through both sets of FMUs: identical CSVs.
    let csv = |fmus: &Path, name: &str| -> String {
        let out = dir.join(name);
        let o = lvfmu(&[
            "simulate",
            "--scenario",
            "fig7",
            "--autopilot",
            "backstepping",
            "--engine",
            "fmu",
            "--fmu-dir",
            fmus.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        std::fs::read_to_string(out).unwrap()
    };
    let a = csv(&dir, "portable.csv");
    let b = csv(fmu_dir(), "plain.csv");
    assert!(a.lines().count() > 1000, "{} rows", a.lines().count());
    assert!(a == b, "the portable and the plain FMUs give different results");
}

#[test]
#[ignore = "needs zig (pip install ziglang==0.17.0): run by tests/run-all.sh"]
fn fmi3_binaries_of_other_platforms_go_into_the_fmi3_fmus() {
    use lv_cosim::fmi_version::FmiVersion;
    use lv_package::fmu_build::VersionBuild;
    let id = pd();
    let dir = tmp("merge3");
    let (d2, d3) = (dir.join("win-fmi2"), dir.join("win-fmi3"));
    std::fs::create_dir_all(&d2).unwrap();
    std::fs::create_dir_all(&d3).unwrap();
    let all75: Vec<&str> = FmiVersion::V3.functions().to_vec();
    let dll2 = zig_stub(&d2, "x86_64-windows-gnu", &format!("{id}.dll"), &all44());
    let dll3 = zig_stub(&d3, "x86_64-windows-gnu", &format!("{id}.dll"), &all75);
    let mac3 = zig_stub(&dir, "aarch64-macos", &format!("lib{id}.dylib"), &all75);
    // One directory of FMI 2.0 DLLs and one of FMI 3.0 DLLs for the same platform (both
    // spellings), an FMI 3.0 dylib: each goes to the FMUs of the version it exports.
    let out = dir.join("fmu");
    let o = build_with(
        &out,
        id,
        &[
            format!("win64={}", d2.display()),
            format!("x86_64-windows={}", d3.display()),
            format!("{id}:aarch64-darwin={}", mac3.display()),
        ],
    );
    assert!(o.status.success(), "{}", text(&o));
    let (fmu2, fmu3) = (out.join(format!("{id}.fmu")), dir.join("fmu3").join(format!("{id}.fmu")));
    let (e2, e3) = (entries(&fmu2), entries(&fmu3));
    assert!(e2.contains(&FmiVersion::V2.entry(Platform::WIN64, id)), "{e2:?}");
    assert!(!e2.iter().any(|e| e.contains("darwin")), "an FMI 3.0 binary in the FMI 2.0 FMU: {e2:?}");
    for p in [Platform::LINUX64, Platform::WIN64, Platform::parse("aarch64-darwin").unwrap()] {
        assert!(e3.contains(&FmiVersion::V3.entry(p, id)), "{p}: {e3:?}");
    }
    assert_eq!(entry(&fmu2, &FmiVersion::V2.entry(Platform::WIN64, id)), std::fs::read(&dll2).unwrap());
    assert_eq!(entry(&fmu3, &FmiVersion::V3.entry(Platform::WIN64, id)), std::fs::read(&dll3).unwrap());
    let o = lvfmu(&["validate", fmu2.to_str().unwrap(), fmu3.to_str().unwrap()]);
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    for want in [
        format!("binaries/x86_64-windows/{id}.dll: PE 64-bit X86_64 shared library, 75 fmi3* exports"),
        format!("binaries/aarch64-darwin/{id}.dylib: Mach-O 64-bit Aarch64 shared library, 75 fmi3* exports"),
        format!("binaries/win64/{id}.dll: PE 64-bit X86_64 shared library, 44 fmi2* exports"),
        format!("{id}.fmu: 0 errors, 0 warnings"),
    ] {
        assert!(t.contains(&want), "no `{want}` in\n{t}");
    }
    // fmpy's FMI 3.0 validation of the merged archive.
    let python = std::env::var("LVFMU_PYTHON").unwrap_or_else(|_| "python3".into());
    let script =
        "import sys; from fmpy.validation import validate_fmu; p = validate_fmu(sys.argv[1]); assert p == [], p";
    let o = Command::new(python).arg("-c").arg(script).arg(&fmu3).output().unwrap();
    assert!(o.status.success(), "fmpy (needs the tests/requirements.txt venv on PATH): {}", text(&o));
    // An FMI 3.0 binary for a build of FMI 2.0 only: refused, naming both versions.
    let o = lvfmu(&[
        "build",
        "--fmi-version",
        "2",
        "--only",
        id,
        "--out",
        dir.join("only2").to_str().unwrap(),
        "--platform-binary",
        &format!("{id}:win64={}", dll3.display()),
    ]);
    let t = text(&o);
    assert!(
        !o.status.success() && t.contains("exports the FMI 3.0 functions, but this build makes FMI 2.0 FMUs only"),
        "{t}"
    );
}
