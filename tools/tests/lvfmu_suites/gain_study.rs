//! `lvfmu gain-study`: the files are written, gain_study.json parses and holds every evaluated
//! gain, the report has the footnote-2 section, bad arguments are refused naming the option.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::{Command, Output};

fn lvfmu(args: &[&str]) -> Output {
    match Command::new(env!("CARGO_BIN_EXE_lvfmu")).args(args).output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run lvfmu: {e}"),
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lvfmu-gs-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn gain_study_writes_json_report_and_figure() {
    let out = tmp("small");
    let o = lvfmu(&[
        "gain-study",
        "--sets",
        "I3",
        "--samples",
        "2",
        "--steps",
        "0,1e-2",
        "--forms",
        "linear",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(out.join("gain_study.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["samples"], 2);
    let regions = v["regions"].as_array().unwrap();
    assert_eq!(regions.len(), 2, "one search per loop");
    for r in regions {
        assert_eq!(r["set"], "I3");
        assert_eq!(r["form"], "linear");
        let points = r["points"].as_array().unwrap();
        assert!(points.len() >= 10, "the grid alone has 10 points: {}", points.len());
        for p in points {
            assert!(p["gain"].as_f64().unwrap() > 0.0);
            let c = p["converged"].as_u64().unwrap();
            assert!(c <= 2);
            assert_eq!(p["passes"].as_bool().unwrap(), c == 2);
            assert!(p.get("worst_settling_time").is_some() && p.get("h").is_some());
        }
        // The continuous loop passes at the paper's κ1 (2e11 lies inside the grid's last decade),
        // so the search has an interval reaching the top of the grid.
        let iv = r["intervals"].as_array().unwrap();
        assert!(!iv.is_empty(), "{r}");
    }
    let h: Vec<serde_json::Value> = regions.iter().map(|r| r["h"].clone()).collect();
    assert!(h.contains(&serde_json::Value::Null) && h.iter().any(|x| x.as_f64() == Some(0.01)));
    let fmu = v["fmu_sampled"].as_array().unwrap();
    assert_eq!(fmu.len(), 1);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## The paper's open question (footnote 2)"), "{md}");
    assert!(md.contains("orders of magnitude below the paper's κ1"), "{md}");
    let png = std::fs::read(out.join("figures").join("stable_region.png")).unwrap();
    assert!(png.len() > 10_000 && png.starts_with(b"\x89PNG\r\n\x1a\n"), "{} bytes", png.len());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn gain_study_refuses_bad_arguments_naming_them() {
    let out = tmp("bad");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--steps", "1"], "--steps 1"),
        (vec!["--steps", "-1e-3"], "--steps -0.001"),
        (vec!["--sets", "I5"], "--sets: unknown set `I5`"),
        (vec!["--forms", "cubic"], "--forms: unknown family `cubic`"),
        (vec!["--samples", "0"], "--samples 0"),
        (vec!["--ratio", "1"], "--ratio 1"),
    ] {
        let mut a = vec!["gain-study", "--out", o];
        a.extend(args.iter());
        let r = lvfmu(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{args:?} accepted");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
    assert!(!out.join("gain_study.json").exists());
}

/// The case-study report carries the footnote-2 section (the small I3 study: continuous and
/// held at 10 ms), with the continuous linear minimum far below the paper's κ1.
#[test]
fn case_study_report_has_the_footnote_2_section() {
    let out = tmp("case-study");
    let o = lvfmu(&["case-study", "--engine", "reference", "--samples", "1", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let at = md.find("## The paper's open question (footnote 2)").unwrap_or_else(|| panic!("{md}"));
    let section = &md[at..];
    assert!(section.contains("| I3 | continuous |") && section.contains("| I3 | h = 0.01 s |"), "{section}");
    assert!(section.contains("orders of magnitude below the paper's κ1"), "{section}");
    let _ = std::fs::remove_dir_all(&out);
}
