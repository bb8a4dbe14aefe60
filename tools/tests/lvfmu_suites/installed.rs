//! An installed lvfmu (the wheel's: FMUs under `<prefix>/share/lvfmu`, found beside the
//! executable or through LVFMU_SHARE_DIR): its commands run the installed FMUs by default, and
//! what needs a checkout says so. The wheel itself is tested in a fresh venv by tests/wheel.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::{fmu3_dir, fmu_dir};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lvfmu(share: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).env("LVFMU_SHARE_DIR", share).output().unwrap()
}

fn text(o: &Output) -> String {
    format!("status {}\n{}\n{}", o.status, String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

/// `<tmp>/share/lvfmu` with fmu/ and fmu3/ copied from the test FMUs.
fn share() -> PathBuf {
    let s = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("installed-{}", std::process::id())).join("lvfmu");
    for (from, to) in [(fmu_dir(), "fmu"), (fmu3_dir(), "fmu3")] {
        let d = s.join(to);
        std::fs::create_dir_all(&d).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "fmu") {
                std::fs::copy(&p, d.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    s
}

#[test]
fn an_installed_lvfmu_runs_its_fmus_and_builds_none() {
    let s = share();
    let out = s.parent().unwrap().join("out");
    std::fs::create_dir_all(&out).unwrap();
    // The FMU engine without --fmu-dir: the installed FMI 2.0 and 3.0 FMUs.
    for v in ["2", "3"] {
        let csv = out.join(format!("fig4-{v}.csv"));
        let o = lvfmu(
            &s,
            &["simulate", "--scenario", "fig4", "--engine", "fmu", "--fmi-version", v, "--out", csv.to_str().unwrap()],
        );
        assert!(o.status.success(), "{}", text(&o));
        assert!(std::fs::read_to_string(&csv).unwrap().lines().count() > 100);
    }
    // A renamed-away FMU makes the default visible: the command looked in the installation.
    std::fs::rename(s.join("fmu").join("lv_plant.fmu"), s.join("fmu").join("lv_plant.fmu.away")).unwrap();
    let o =
        lvfmu(&s, &["simulate", "--scenario", "fig4", "--engine", "fmu", "--out", out.join("x.csv").to_str().unwrap()]);
    assert!(!o.status.success() && text(&o).contains(&s.join("fmu").display().to_string()), "{}", text(&o));
    std::fs::rename(s.join("fmu").join("lv_plant.fmu.away"), s.join("fmu").join("lv_plant.fmu")).unwrap();
    // case-study builds nothing and says where its FMUs are.
    let cs = out.join("cs");
    let o = lvfmu(&s, &["case-study", "--samples", "1", "--out", cs.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("installed FMUs") && !text(&o).contains("cargo"), "{}", text(&o));
    // What needs a checkout says so, and writes nothing.
    for args in [vec!["build", "--out", out.join("b").to_str().unwrap()], vec!["docs", "--check"], vec!["ssp"]] {
        let o = lvfmu(&s, &args);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {}", text(&o));
        assert!(text(&o).contains("installed one") && text(&o).contains("checkout"), "{args:?}: {}", text(&o));
    }
    assert!(!out.join("b").exists());
    let _ = std::fs::remove_dir_all(s.parent().unwrap());
}

/// `lvfmu wheel --from-fmus DIR` packages only portable FMUs of this workspace: the plain build's
/// (glibc above 2.17) is refused before maturin is looked for, naming the FMU and the symbols.
#[test]
fn the_wheel_refuses_fmus_that_are_not_portable() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("wheel-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["wheel", "--out", out.to_str().unwrap(), "--from-fmus", fmu_dir().to_str().unwrap()])
        .output()
        .unwrap();
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("--from-fmus") && t.contains("is not a portable FMU") && t.contains("needs glibc above 2.17"),
        "{t}"
    );
    assert!(!out.exists(), "{t}");
}
