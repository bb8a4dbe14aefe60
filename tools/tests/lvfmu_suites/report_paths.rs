//! report.md of `lvfmu case-study --engine reference` (1 sample): it opens with the verdict
//! table, every repository path it names exists, and each κ departure is listed once.

use std::path::Path;
use std::process::Command;

use lv_reference::design::backstepping::departures;
use lv_studies::case_study::markdown::repo_paths;

#[test]
fn report_md_opens_with_verdicts_names_existing_paths_and_lists_departures_once() {
    let out = std::env::temp_dir().join(format!("lvfmu-report-paths-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["case-study", "--engine", "reference", "--samples", "1", "--out"])
        .arg(&out)
        .status()
        .expect("lvfmu case-study runs");
    assert!(status.success());
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md written");
    let _ = std::fs::remove_dir_all(&out);

    let after_title: Vec<&str> = md.lines().skip(1).filter(|l| !l.is_empty()).take(2).collect();
    assert_eq!(after_title.first().copied(), Some("## Verdicts"), "{md}");
    assert!(after_title.get(1).is_some_and(|l| l.starts_with("| | paper's claim |")), "{md}");
    for fig in 2..=10 {
        assert!(md.contains(&format!("[Fig {fig}](#fig-{fig})")), "no link to Fig {fig}");
        assert!(md.contains(&format!("\n### Fig {fig}\n")), "no section Fig {fig}");
    }

    let root = Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root");
    let paths = repo_paths(&md);
    assert!(paths.contains(&"docs/kappa-readings.md"), "{paths:?}");
    let missing: Vec<&&str> = paths.iter().filter(|p| !root.join(p).exists()).collect();
    assert!(missing.is_empty(), "report.md names paths that do not exist: {missing:?}");

    for d in departures() {
        let line = format!("→ used `{}`", d.used);
        assert_eq!(md.matches(&line).count(), 1, "{} of `{}`", d.equation, d.variant.name());
    }
}
