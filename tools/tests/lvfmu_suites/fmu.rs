//! The packaged FMUs (tests/common: one `lvfmu build`): the archive layout, `lvfmu validate`
//! on good and broken FMUs of both versions, the exported symbols, fmi-rs's validate(). The
//! closed loops through fmi-rs are tests/fmi_rs_loops.rs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::{autopilot_id, fmu3_dir, fmu_path, plant_id};

use lv_package::fmu_build;
use lv_package::validate;

use fmi_rs::fmi2::builder::FMU2Builder;
use lv_reference::scenario::AutopilotKind as Ap;
use std::path::{Path, PathBuf};
use std::process::Command as Process;

/// The registered FMUs' identifiers.
fn ids() -> Vec<&'static str> {
    lv_fmus::FMUS.iter().map(|f| f.id).collect()
}

// ---------------------------------------------------------------------------------------------
// Packaging and validation
// ---------------------------------------------------------------------------------------------

#[test]
fn build_writes_the_documented_layout() {
    for id in ids() {
        let f = std::fs::File::open(fmu_path(id)).unwrap();
        let mut z = zip::ZipArchive::new(f).unwrap();
        let mut names: Vec<String> =
            (0..z.len()).map(|i| z.by_index(i).unwrap().name().unwrap().into_owned()).collect();
        names.sort();
        let want = [
            "binaries/linux64/".to_string() + id + ".so",
            "documentation/index.html".into(),
            "modelDescription.xml".into(),
        ];
        assert_eq!(names, want, "{id}");
        for i in 0..z.len() {
            let e = z.by_index(i).unwrap();
            assert_eq!(e.compression(), zip::CompressionMethod::Deflated, "{id}: {}", e.name().unwrap());
        }
    }
}

#[test]
fn lvfmu_validate_passes_on_all_four() {
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .arg("validate")
        .args(ids().into_iter().map(fmu_path))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "lvfmu validate failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    for id in ids() {
        assert!(stdout.contains(&format!("{id}.fmu: 0 errors, 0 warnings")), "{id}:\n{stdout}");
    }
}

#[test]
fn lvfmu_validate_fails_on_a_broken_fmu() {
    // A PD binary under the plant's modelDescription: the table check passes (it is the
    // plant's XML), but the binary is missing; and a non-zip file.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lvfmu-broken");
    std::fs::create_dir_all(&dir).unwrap();
    let pd = autopilot_id(Ap::Pd);
    let xml = lv_model_description::to_xml((lv_fmus::plant().model_info)(), "2024-01-01T00:00:00Z")
        .replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    let so = {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu_path(pd)).unwrap()).unwrap();
        let mut f = z.by_name(&fmu_build::binary_entry(pd)).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        b
    };
    let broken = dir.join(format!("{}.fmu", plant_id()));
    {
        use std::io::Write;
        let mut z = zip::ZipWriter::new(std::fs::File::create(&broken).unwrap());
        let o = zip::write::SimpleFileOptions::default();
        z.start_file("modelDescription.xml", o).unwrap();
        z.write_all(xml.as_bytes()).unwrap();
        z.start_file(fmu_build::binary_entry(pd), o).unwrap();
        z.write_all(&so).unwrap();
        z.finish().unwrap();
    }
    let rep = validate::validate_fmu(&broken);
    eprintln!("{rep}");
    let checks: Vec<&str> = rep.diags.iter().filter(|d| d.level == validate::Level::Error).map(|d| d.check).collect();
    for c in ["fmi-version", "model-identifier", "layout", "table", "fmi-rs"] {
        assert!(checks.contains(&c), "no `{c}` error in:\n{rep}");
    }
    let garbage = dir.join("garbage.fmu");
    std::fs::write(&garbage, b"not a zip").unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").arg(&garbage).arg(&broken).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success());
    assert!(stdout.contains("error[zip]: not a zip archive"), "{stdout}");
    assert!(stdout.contains("garbage.fmu: 1 error, 0 warnings"), "{stdout}");
}

#[test]
fn exported_symbols_are_exactly_the_44_fmi2_functions() {
    for id in ids() {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu_path(id)).unwrap()).unwrap();
        let mut f = z.by_name(&fmu_build::binary_entry(id)).unwrap();
        let mut so = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut so).unwrap();
        let exported = validate::exported_symbols(&so).unwrap();
        let want: std::collections::BTreeSet<String> = validate::FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        assert_eq!(exported, want, "{id}: {:?}", validate::symbol_diff(&exported));
    }
    // The diff names what is wrong; a non-ELF binary is refused.
    let mut some: std::collections::BTreeSet<String> =
        validate::FMI2_FUNCTIONS[1..].iter().map(|s| s.to_string()).collect();
    some.insert("rust_eh_personality".into());
    let (missing, extra) = validate::symbol_diff(&some);
    assert_eq!(missing, ["fmi2GetTypesPlatform"]);
    assert_eq!(extra, ["rust_eh_personality"]);
    assert!(validate::exported_symbols(b"\x7fELF garbage").is_err());
}

/// The FMI 3.0 FMUs of the same `lvfmu build` (both versions by default): `<dir>3`.
fn fmu3_path(id: &str) -> PathBuf {
    fmu3_dir().join(format!("{id}.fmu"))
}

#[test]
fn fmi3_binaries_export_exactly_the_fmi3_functions() {
    use lv_cosim::fmi_version::FmiVersion;
    let host = lv_cosim::platform::Platform::host().unwrap();
    for id in ids() {
        let mut z = zip::ZipArchive::new(std::fs::File::open(fmu3_path(id)).unwrap()).unwrap();
        assert!(z.by_name(&FmiVersion::V2.entry(host, id)).is_err(), "{id}: an FMI 2.0 folder in the FMI 3.0 FMU");
        let mut f = z.by_name(&FmiVersion::V3.entry(host, id)).unwrap();
        let mut so = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut so).unwrap();
        let exported = validate::exported_symbols(&so).unwrap();
        let want: std::collections::BTreeSet<String> = lv_fmi3::FMI3_FUNCTIONS.iter().map(|s| s.to_string()).collect();
        assert_eq!(exported, want, "{id}: {:?}", lv_package::binary::symbol_diff_in(&exported, FmiVersion::V3));
    }
    assert!(lv_fmi3::FMI3_FUNCTIONS.len() > 60, "{}", lv_fmi3::FMI3_FUNCTIONS.len());
}

#[test]
fn lvfmu_validate_accepts_the_fmi3_fmus_and_names_what_is_wrong() {
    let paths: Vec<PathBuf> = ids().into_iter().map(fmu3_path).collect();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").args(&paths).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{stdout}");
    for id in ids() {
        assert!(stdout.contains(&format!("{id}.fmu: 0 errors, 0 warnings")), "{id}:\n{stdout}");
    }
    assert!(stdout.contains("binaries/x86_64-linux/lv_pd.so: ELF"), "{stdout}");
    // The FMI 2.0 binary in an FMI 3.0 archive: the symbols and the folder are named.
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("fmi3-mixed");
    std::fs::create_dir_all(&dir).unwrap();
    let pd = "lv_pd";
    let read = |path: &Path, entry: &str| {
        let mut z = zip::ZipArchive::new(std::fs::File::open(path).unwrap()).unwrap();
        let mut f = z.by_name(entry).unwrap();
        let mut b = Vec::new();
        std::io::Read::read_to_end(&mut f, &mut b).unwrap();
        b
    };
    let xml3 = String::from_utf8(read(&fmu3_path(pd), "modelDescription.xml")).unwrap();
    let so2 = read(&fmu_path(pd), &fmu_build::binary_entry(pd));
    let doc = String::from_utf8(read(&fmu3_path(pd), "documentation/index.html")).unwrap();
    let mixed = dir.join(format!("{pd}.fmu"));
    fmu_build::write_fmu(
        &mixed,
        &xml3,
        &[("binaries/x86_64-linux/lv_pd.so".to_string(), &so2), ("binaries/linux64/lv_pd.so".to_string(), &so2)],
        &doc,
    )
    .unwrap();
    let out = Process::new(env!("CARGO_BIN_EXE_lvfmu")).arg("validate").arg(&mixed).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(!out.status.success(), "{stdout}");
    assert!(stdout.contains("error[symbols]") && stdout.contains("FMI 3.0 functions not exported"), "{stdout}");
    assert!(stdout.contains("platform folder `linux64` is not an FMI 3.0 name: use `x86_64-linux`"), "{stdout}");
}

#[test]
fn fmi_rs_validate_finds_nothing() {
    for id in ids() {
        let b = FMU2Builder::new(&fmu_path(id)).unwrap();
        let problems: Vec<String> = b.model_description.validate().into_iter().map(|p| p.message).collect();
        assert!(problems.is_empty(), "{id}: {problems:?}");
        assert_eq!(b.model_description.coSimulation.as_ref().unwrap().modelIdentifier, id);
        let k = fmu_build::known(id).unwrap();
        assert_eq!(b.model_description.guid, lv_model_description::token((k.model_info)()), "{id}");
    }
}
