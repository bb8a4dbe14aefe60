//! The packaged FMUs the integration tests of lvfmu run: one `lvfmu build` per test process
//! into `$CARGO_TARGET_TMPDIR/lvfmu-fmus` (FMI 2.0) and `…/lvfmu-fmus3` (FMI 3.0), or — when
//! `LVFMU_TEST_FMU_DIR=DIR` says the caller has run `lvfmu build --out DIR` (the test command
//! does, before `cargo test`) — DIR and DIR3, checked to hold every FMU of the registry in both
//! versions. The test command sets it so that the suites share its one build instead of
//! rebuilding the FMUs once per test file.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// `<dir>3`: where `lvfmu build --out <dir>` writes the FMI 3.0 FMUs.
fn with_3(dir: &Path) -> PathBuf {
    let mut name = dir.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push("3");
    dir.with_file_name(name)
}

fn dirs() -> &'static (PathBuf, PathBuf) {
    static DIRS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    DIRS.get_or_init(|| {
        if let Some(d) = std::env::var_os("LVFMU_TEST_FMU_DIR") {
            let d = PathBuf::from(d);
            let d3 = with_3(&d);
            let missing: Vec<String> = lv_fmus::FMUS
                .iter()
                .flat_map(|f| [d.join(format!("{}.fmu", f.id)), d3.join(format!("{}.fmu", f.id))])
                .filter(|p| !p.is_file())
                .map(|p| p.display().to_string())
                .collect();
            assert!(
                missing.is_empty(),
                "LVFMU_TEST_FMU_DIR={}: missing {} (run `lvfmu build --out {}` first, or unset it)",
                d.display(),
                missing.join(", "),
                d.display()
            );
            return (d, d3);
        }
        let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("lvfmu-fmus");
        let out = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
            .arg("build")
            .arg("--out")
            .arg(&d)
            .output()
            .unwrap_or_else(|e| panic!("cannot run lvfmu: {e}"));
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "lvfmu build failed ({}):\n{stdout}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        for f in lv_fmus::FMUS {
            assert!(stdout.contains(&format!("{}.fmu", f.id)), "lvfmu build did not report {}.fmu:\n{stdout}", f.id);
        }
        let d3 = with_3(&d);
        (d, d3)
    })
}

/// The FMI 2.0 FMUs.
pub fn fmu_dir() -> &'static Path {
    &dirs().0
}

/// The FMI 3.0 FMUs of the same build.
pub fn fmu3_dir() -> &'static Path {
    &dirs().1
}

/// [`fmu_dir`] as a command-line argument.
pub fn fmus() -> String {
    fmu_dir().to_string_lossy().into_owned()
}

/// The FMI 2.0 `.fmu` of model identifier `id`.
pub fn fmu_path(id: &str) -> PathBuf {
    fmu_dir().join(format!("{id}.fmu"))
}

/// The plant's identifier (from the registry).
pub fn plant_id() -> &'static str {
    lv_fmus::plant().id
}

/// The identifier of the autopilot FMU of `kind` (from the registry).
pub fn autopilot_id(kind: lv_reference::scenario::AutopilotKind) -> &'static str {
    match lv_fmus::autopilot(kind) {
        Some(f) => f.id,
        None => panic!("no autopilot FMU of kind {kind:?} in the registry"),
    }
}
