//! Several platforms in one FMU (`lvfmu build --platform-binary`) and the glibc report of
//! `lvfmu validate`, without any foreign toolchain: the ELF of this build under other platforms'
//! names is refused; the portable build without zig says what to install. The tests with real
//! foreign binaries and the portable build are tests/platforms_zig.rs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use crate::platforms_common;
use common::fmu_dir;
use platforms_common::*;

use lv_cosim::platform::Platform;
use lv_package::binary::GlibcVersion;
use lv_package::validate;
use std::io::Write;
use std::process::Command;

// ---------------------------------------------------------------------------------------------
// Refused without any foreign toolchain: the ELF of this build under other platforms
// ---------------------------------------------------------------------------------------------

#[test]
fn a_renamed_elf_is_refused_under_every_other_platform() {
    let id = pd();
    let dir = tmp("renamed");
    let cases = [
        ("win64", "lv_pd.dll", "is ELF 64-bit X86_64 shared library, but win64 needs a PE binary"),
        ("darwin64", "lv_pd.dylib", "is ELF 64-bit X86_64 shared library, but darwin64 needs a Mach-O binary"),
        ("aarch64-linux", "lv_pd_a64.so", "but aarch64-linux needs 64-bit Aarch64"),
        ("linux32", "lv_pd_32.so", "but linux32 needs 32-bit I386"),
    ];
    for (platform, name, why) in cases {
        let copy = renamed_copy(id, &dir, name);
        let out = dir.join(platform);
        let o = build_with(&out, id, &[format!("{id}:{platform}={}", copy.display())]);
        let t = text(&o);
        assert!(!o.status.success(), "{platform}: accepted\n{t}");
        assert!(t.contains("refused as binaries/") && t.contains(why), "{platform}:\n{t}");
        // Refused before the build: nothing was written.
        assert!(!out.join(format!("{id}.fmu")).exists(), "{platform}: an FMU was written");
    }
}

#[test]
fn validate_refuses_a_renamed_elf_in_a_foreign_folder() {
    // The same mismatch in an archive assembled by hand (an FMU packaged by another tool).
    let id = pd();
    let dir = tmp("validate-renamed");
    let src = fmu_dir().join(format!("{id}.fmu"));
    let so = entry(&src, &Platform::LINUX64.entry(id));
    let merged = dir.join(format!("{id}.fmu"));
    {
        let mut z = zip::ZipWriter::new(std::fs::File::create(&merged).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        for name in entries(&src) {
            z.start_file(name.as_str(), o).unwrap();
            z.write_all(&entry(&src, &name)).unwrap();
        }
        z.start_file(Platform::WIN64.entry(id).as_str(), o).unwrap();
        z.write_all(&so).unwrap();
        z.finish().unwrap();
    }
    let rep = validate::validate_fmu(&merged);
    let binary_errors: Vec<&str> = rep
        .diags
        .iter()
        .filter(|d| d.level == validate::Level::Error && d.check == "binary")
        .map(|d| d.message.as_str())
        .collect();
    assert_eq!(binary_errors.len(), 1, "{rep}");
    assert!(
        binary_errors[0].contains("binaries/win64/lv_pd.dll: is ELF") && binary_errors[0].contains("needs a PE binary"),
        "{rep}"
    );
    assert_eq!(rep.errors(), 1, "{rep}");
    // The untouched FMU validates clean.
    let rep = validate::validate_fmu(&src);
    assert_eq!((rep.errors(), rep.warnings()), (0, 0), "{rep}");
}

#[test]
fn the_build_platform_and_an_fmu_less_binary_are_refused() {
    let id = pd();
    let dir = tmp("refusals");
    let copy = renamed_copy(id, &dir, "x.so");
    // linux64 comes from the build itself.
    let o = build_with(&dir.join("a"), id, &[format!("{id}:linux64={}", copy.display())]);
    assert!(!o.status.success() && text(&o).contains("produces binaries/linux64/ itself"), "{}", text(&o));
    // PLATFORM=FILE without an FMU, several FMUs selected.
    let o = lvfmu(&[
        "build",
        "--out",
        dir.join("b").to_str().unwrap(),
        "--platform-binary",
        &format!("win64={}", copy.display()),
    ]);
    assert!(!o.status.success() && text(&o).contains("which FMU?"), "{}", text(&o));
    // An FMU that is not selected, and one that does not exist.
    let plant = lv_fmus::plant().id;
    let o = build_with(&dir.join("c"), id, &[format!("{plant}:win64={}", copy.display())]);
    assert!(!o.status.success() && text(&o).contains("is not among the FMUs of this build"), "{}", text(&o));
    let o = build_with(&dir.join("d"), id, &[format!("lv_nothing:win64={}", copy.display())]);
    assert!(!o.status.success() && text(&o).contains("no FMU `lv_nothing`"), "{}", text(&o));
    let o = lvfmu(&["build", "--only", "lv_nothing", "--out", dir.join("e").to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("--only lv_nothing: no such FMU"), "{}", text(&o));
}

#[test]
fn validate_reports_the_glibc_needs_of_the_plain_build() {
    // The figure of each binary against an independent reading: objdump -T (binutils), the
    // versions in parentheses.
    let objdump = Command::new("objdump").arg("--version").output();
    for f in lv_fmus::FMUS {
        let fmu = fmu_dir().join(format!("{}.fmu", f.id));
        let rep = validate::validate_fmu_with(&fmu, &validate::Options::default());
        assert_eq!(rep.errors(), 0, "{rep}");
        let (name, highest) = rep.glibc.first().cloned().unwrap_or_else(|| panic!("no glibc figure: {rep}"));
        assert_eq!(name, Platform::LINUX64.entry(f.id));
        let highest = highest.unwrap_or_else(|| panic!("{rep}"));
        assert!(rep.notes.iter().any(|n| n.contains(&format!("highest GLIBC_{highest}"))), "{rep}");
        if objdump.as_ref().is_ok_and(|o| o.status.success()) {
            let dir = tmp(&format!("objdump-{}", f.id));
            let so = dir.join("b.so");
            std::fs::write(&so, entry(&fmu, &name)).unwrap();
            let o = Command::new("objdump").arg("-T").arg(&so).output().unwrap();
            let t = String::from_utf8_lossy(&o.stdout);
            let theirs = t
                .split(['(', ')'])
                .filter_map(GlibcVersion::from_version_name)
                .max()
                .unwrap_or_else(|| panic!("objdump found no GLIBC version:\n{t}"));
            assert_eq!(highest, theirs, "{}", f.id);
        }
        // --max-glibc fails exactly the binaries above it.
        let max = GlibcVersion(vec![2, 17]);
        let strict = validate::validate_fmu_with(&fmu, &validate::Options { max_glibc: Some(max.clone()) });
        let glibc_errors = strict.diags.iter().filter(|d| d.check == "glibc").count();
        assert_eq!(glibc_errors, usize::from(highest > max), "{strict}");
        let loose = validate::validate_fmu_with(&fmu, &validate::Options { max_glibc: Some(highest.clone()) });
        assert_eq!(loose.errors(), 0, "{loose}");
    }
    // The command line: the flag and its refusal of a bad version.
    let o = lvfmu(&["validate", "--max-glibc", "2.x", fmu_dir().join("lv_pd.fmu").to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains("not a glibc version"), "{}", text(&o));
}

#[test]
fn without_zig_the_portable_build_says_what_to_install() {
    // Point cargo-zigbuild's own zig lookup (which lvfmu follows) at nothing.
    let o = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["build", "--portable", "--out"])
        .arg(tmp("no-zig"))
        .env("CARGO_ZIGBUILD_PYTHON_PATH", "/nonexistent/python3")
        .env("CARGO_ZIGBUILD_ZIG_PATH", "/nonexistent/zig")
        .output()
        .unwrap();
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(t.contains("pip install ziglang==0.17.0") && t.contains("missing:"), "{t}");
    assert!(!t.contains("running "), "a build was started:\n{t}");
}
