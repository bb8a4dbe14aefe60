//! `export_fmi3!` defines exactly the 75 functions of [`FMI3_FUNCTIONS`] (read from the macro's
//! source, so that no FMU crate has to be built here; the symbol table of a built FMU is checked
//! with `nm -D` by the cross-FMU tests), and the list is the header's: 75 distinct names.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing)]

use lv_fmi3::FMI3_FUNCTIONS;
use std::collections::BTreeSet;

/// The names `export_fmi3!` defines: each `fmi3Name(` opening a forwarded line, `fn
/// fmi3GetVersion`, and `fmi3Get<T>` / `fmi3Set<T>` of each `(T, cType, get, set)` row.
fn defined_by_the_macro() -> Vec<String> {
    let src = include_str!("../../../fmi3/src/macros.rs");
    let body = &src[..src.find("macro_rules! __lv_fmi3_forward").unwrap()];
    let mut names = Vec::new();
    for line in body.lines().map(str::trim) {
        if let Some(rest) = line.strip_prefix("pub extern \"C\" fn ") {
            names.push(rest.split('(').next().unwrap().to_string());
        } else if line.starts_with("fmi3") && line.contains('(') {
            let name = line.split('(').next().unwrap();
            if name.chars().all(|c| c.is_ascii_alphanumeric()) {
                names.push(name.to_string());
            }
        } else if let Some(row) = line.strip_prefix('(').and_then(|r| r.strip_suffix("),")) {
            let t = row.split(',').next().unwrap().trim();
            names.push(format!("fmi3Get{t}"));
            names.push(format!("fmi3Set{t}"));
        }
    }
    names
}

#[test]
fn the_macro_exports_exactly_the_75_functions() {
    let defined = defined_by_the_macro();
    let set: BTreeSet<&str> = defined.iter().map(String::as_str).collect();
    assert_eq!(set.len(), defined.len(), "a function defined twice: {defined:?}");
    let listed: BTreeSet<&str> = FMI3_FUNCTIONS.iter().copied().collect();
    assert_eq!(listed.len(), 75);
    let missing: Vec<_> = listed.difference(&set).collect();
    let extra: Vec<_> = set.difference(&listed).collect();
    assert!(missing.is_empty() && extra.is_empty(), "missing {missing:?}, extra {extra:?}");
    assert!(FMI3_FUNCTIONS.iter().all(|f| f.starts_with("fmi3")));
}

/// The dynamic symbols a binary defines (`nm -D --defined-only`, text symbols), or `None` when
/// `nm` is not available.
fn exported(lib: &std::path::Path) -> Option<BTreeSet<String>> {
    let out = std::process::Command::new("nm").args(["-D", "--defined-only"]).arg(lib).output().ok()?;
    assert!(out.status.success(), "nm {}: {}", lib.display(), String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    Some(
        text.lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.len() == 3 && f[1] == "T").then(|| f[2].to_string())
            })
            .collect(),
    )
}

#[test]
fn a_built_fmu_exports_exactly_the_fmi3_functions() {
    // target/<profile>/deps/fmi3_exports-… → target/<profile>/examples/liblag_fmu.so
    let exe = std::env::current_exe().unwrap();
    let lib = exe.parent().unwrap().parent().unwrap().join("examples").join("liblag_fmu.so");
    if !cfg!(target_os = "linux") || !lib.exists() {
        eprintln!("skipped: {} not built (run `cargo test -p lv-fmu-tests`)", lib.display());
        return;
    }
    let Some(symbols) = exported(&lib) else {
        eprintln!("skipped: nm not available");
        return;
    };
    let listed: BTreeSet<String> = FMI3_FUNCTIONS.iter().map(|s| s.to_string()).collect();
    assert_eq!(symbols, listed, "the exported text symbols of {} are not FMI3_FUNCTIONS", lib.display());
    assert!(symbols.iter().all(|s| !s.starts_with("fmi2")));
}
