//! The generated references `docs/fmus/*.md` (`lvfmu docs`): the checked-in pages are what the
//! tables give, `--check` reports a changed page, and both documentation pages of an FMU come
//! from the same `documentation()`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::fs;
use std::path::PathBuf;
use std::process::Command;

use lv_package::docs::{check_dir, first_difference, pages, write_dir, Mismatch};

fn checked_in_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("docs").join("fmus")
}

#[test]
fn checked_in_pages_are_what_the_tables_give() {
    let dir = checked_in_dir();
    let pages = pages().unwrap();
    assert_eq!(pages.len(), lv_fmus::FMUS.len() + 1, "one page per FMU + index.md");
    for p in &pages {
        let path = dir.join(&p.file);
        let Ok(text) = fs::read_to_string(&path) else {
            panic!("{} is missing: run `lvfmu docs`", path.display());
        };
        if let Some(n) = first_difference(&text, &p.text) {
            panic!(
                "docs/fmus/{} differs from what the tables give, first at line {n}:\n  checked in: {:?}\n  generated:  {:?}\n\
                 run `lvfmu docs` and commit the pages",
                p.file,
                text.lines().nth(n - 1).unwrap_or("<end of file>"),
                p.text.lines().nth(n - 1).unwrap_or("<end of file>"),
            );
        }
    }
    assert_eq!(check_dir(&dir, &pages).unwrap(), Vec::new(), "no missing or extra page");
}

#[test]
fn every_variable_and_the_token_are_on_its_page() {
    for (f, p) in lv_fmus::FMUS.iter().zip(pages().unwrap()) {
        let info = (f.model_info)();
        assert_eq!(p.file, format!("{}.md", f.id));
        assert!(p.text.contains(&lv_model_description::token(info)), "{}: token", f.id);
        for v in info.variables {
            let row = format!("\n| `{}`", v.name);
            assert!(p.text.contains(&row), "{}: no row for {}", f.id, v.name);
        }
        assert_eq!(p.text.contains("## Model Exchange: continuous states"), info.model_exchange && info.n_states() > 0);
        assert_eq!(p.text.contains("## FMI 3.0 arrays"), info.variables.iter().any(|v| v.array.is_some()));
    }
    let bs = pages().unwrap().into_iter().find(|p| p.file == "lv_backstepping.md").unwrap();
    assert!(bs.text.contains("`kappa_manual_1` (FMI 3.0: `kappa_manual`[0])"), "{}", bs.text);
}

#[test]
fn html_and_markdown_pages_share_one_source() {
    for f in lv_fmus::FMUS {
        let d = (f.documentation)();
        assert_eq!(d.html((f.model_info)()), (f.documentation_html)(), "{}", f.id);
        // Each paragraph's first words of the intro are on the Markdown page too.
        let md = d.markdown((f.model_info)()).unwrap();
        let first = lv_model_description::html_to_markdown(&d.intro_html).unwrap();
        assert!(md.contains(&first), "{}: intro", f.id);
    }
}

#[test]
fn check_reports_a_changed_missing_or_extra_page() {
    let tmp = tempfile::tempdir().unwrap();
    let pages = pages().unwrap();
    write_dir(tmp.path(), &pages).unwrap();
    assert_eq!(check_dir(tmp.path(), &pages).unwrap(), Vec::new());

    let lvfmu = |dir: &std::path::Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_lvfmu"))
            .args(["docs", "--check", "--out"])
            .arg(dir)
            .output()
            .expect("run lvfmu docs --check");
        (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
    };
    let (ok, err) = lvfmu(tmp.path());
    assert!(ok, "{err}");

    // A modified copy: one character of a row of the plant's page.
    let plant = tmp.path().join("lv_plant.md");
    let text = fs::read_to_string(&plant).unwrap();
    let line = text.lines().position(|l| l.starts_with("| `theta`")).unwrap();
    let changed: Vec<String> =
        text.lines().enumerate().map(|(i, l)| if i == line { l.replacen("rad", "deg", 1) } else { l.into() }).collect();
    fs::write(&plant, changed.join("\n") + "\n").unwrap();
    fs::remove_file(tmp.path().join("lv_pd.md")).unwrap();
    fs::write(tmp.path().join("stale.md"), "# old\n").unwrap();
    fs::write(tmp.path().join("notes.txt"), "not a page\n").unwrap();

    assert_eq!(
        check_dir(tmp.path(), &pages).unwrap(),
        vec![
            Mismatch::Differs { file: "lv_plant.md".into(), line: line + 1 },
            Mismatch::Missing { file: "lv_pd.md".into() },
            Mismatch::Extra { file: "stale.md".into() },
        ]
    );
    let (ok, err) = lvfmu(tmp.path());
    assert!(!ok, "--check passed on a modified page: {err}");
    assert!(err.contains(&format!("lv_plant.md: differs from the tables (first at line {})", line + 1)), "{err}");
    assert!(err.contains("lv_pd.md: missing"), "{err}");
    assert!(err.contains("stale.md: extra"), "{err}");
    assert!(!err.contains("notes.txt"), "{err}");
    // --check wrote nothing.
    assert!(!tmp.path().join("lv_pd.md").exists());
}

#[test]
fn first_difference_names_the_line() {
    assert_eq!(first_difference("a\nb\n", "a\nb\n"), None);
    assert_eq!(first_difference("a\nb\n", "a\nc\n"), Some(2));
    assert_eq!(first_difference("a\n", "a\nb\n"), Some(2));
    assert_eq!(first_difference("a\n", "a"), Some(2));
}
