//! The house rules: no circle among the modules of any crate of the workspace (at each level of
//! the module tree: `a::x` using `b::y` is an edge a → b between the siblings a and b); for the
//! four crates in tools/ (lvfmu, lv-cosim, lv-studies, lv-package) also no `.rs` file over 500
//! lines, and the
//! libraries free of the command line's types (no clap in lv-cosim, lv-studies, lv-package).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 4] = ["src", "cosim/src", "studies/src", "package/src"];
const MAX_LINES: usize = 500;

fn tools() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<PathBuf> = match std::fs::read_dir(dir) {
        Ok(r) => r.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(e) => panic!("{}: {e}", dir.display()),
    };
    entries.sort();
    for p in entries {
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                rs_files(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a source file under a crate's `src/` (`a/b.rs`, `a/b/mod.rs` → [a, b]).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap_or(file).with_extension("");
    let mut m: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    if m.last().is_some_and(|l| l == "mod" || l == "lib" || l == "main") {
        m.pop();
    }
    m
}

fn ident_at(s: &[u8], mut i: usize) -> (String, usize) {
    let start = i;
    while i < s.len() && (s[i].is_ascii_alphanumeric() || s[i] == b'_') {
        i += 1;
    }
    (String::from_utf8_lossy(&s[start..i]).into_owned(), i)
}

/// The paths a source names through `crate::` and `super::` (absolute, as module paths; a
/// `{a, b::c}` group gives one path per item), comments removed.
fn references(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let text: String = code.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    let s = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let at_word = i == 0 || !(s[i - 1].is_ascii_alphanumeric() || s[i - 1] == b'_' || s[i - 1] == b':');
        let mut base: Option<Vec<String>> = None;
        let mut j = i;
        if at_word && s[i..].starts_with(b"crate::") {
            base = Some(Vec::new());
            j = i + 7;
        } else if at_word && s[i..].starts_with(b"super::") {
            // `super` of a.rs and of a/mod.rs alike is the parent of module a.
            let mut b = module.to_vec();
            while s[j..].starts_with(b"super::") {
                b.pop();
                j += 7;
            }
            base = Some(b);
        }
        let Some(mut path) = base else {
            i += 1;
            continue;
        };
        loop {
            if j < s.len() && s[j] == b'{' {
                // One path per top-level item of the group.
                let mut depth = 0;
                let mut item_start = true;
                j += 1;
                while j < s.len() {
                    match s[j] {
                        b'{' => depth += 1,
                        b'}' if depth == 0 => break,
                        b'}' => depth -= 1,
                        b',' if depth == 0 => item_start = true,
                        c if item_start && (c.is_ascii_alphabetic() || c == b'_') => {
                            let (id, k) = ident_at(s, j);
                            if id != "self" {
                                let mut p = path.clone();
                                p.push(id);
                                out.push(p);
                            }
                            item_start = false;
                            j = k;
                            continue;
                        }
                        _ => {}
                    }
                    j += 1;
                }
                break;
            }
            let (id, k) = ident_at(s, j);
            if id.is_empty() {
                break;
            }
            path.push(id);
            j = k;
            if s[j..].starts_with(b"::") {
                j += 2;
            } else {
                break;
            }
        }
        if !path.is_empty() {
            out.push(path);
        }
        i = j.max(i + 1);
    }
    out
}

/// The sibling edges of one crate: (from, to) module paths with a common parent.
fn edges(src: &Path) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut files = Vec::new();
    rs_files(src, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(src, f)).collect();
    let mut g: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for f in &files {
        let m = module_of(src, f);
        let code = std::fs::read_to_string(f).unwrap_or_default();
        // A file's unit tests (its `#[cfg(test)]` module, at the end) are not part of the
        // module graph: they may use what stands above their module.
        let code = code.split("\n#[cfg(test)]").next().unwrap_or_default();
        for r in references(code, &m) {
            let Some(t) = (1..=r.len()).rev().map(|k| r[..k].to_vec()).find(|p| modules.contains(p)) else { continue };
            let common = m.iter().zip(&t).take_while(|(a, b)| a == b).count();
            if common == m.len() || common == t.len() {
                continue; // the module itself, an ancestor or a descendant
            }
            g.entry(m[..=common].to_vec()).or_default().insert(t[..=common].to_vec());
        }
    }
    g
}

fn cycles(g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<String> {
    fn dfs(
        g: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        u: &Vec<String>,
        stack: &mut Vec<Vec<String>>,
        done: &mut BTreeSet<Vec<String>>,
        found: &mut Vec<String>,
    ) {
        stack.push(u.clone());
        for v in g.get(u).into_iter().flatten() {
            if let Some(i) = stack.iter().position(|x| x == v) {
                let mut c: Vec<String> = stack[i..].iter().map(|m| m.join("::")).collect();
                c.push(v.join("::"));
                found.push(c.join(" -> "));
            } else if !done.contains(v) {
                dfs(g, v, stack, done, found);
            }
        }
        stack.pop();
        done.insert(u.clone());
    }
    let mut found = Vec::new();
    let mut done = BTreeSet::new();
    for u in g.keys() {
        if !done.contains(u) {
            dfs(g, u, &mut Vec::new(), &mut done, &mut found);
        }
    }
    found
}

/// The `src/` of every crate of the workspace (the members of the root Cargo.toml, globs
/// expanded), as paths relative to the workspace root.
fn workspace_crates() -> Vec<String> {
    let root = tools().join("..");
    let manifest = std::fs::read_to_string(root.join("Cargo.toml")).unwrap_or_else(|e| panic!("{e}"));
    let line = manifest.lines().find(|l| l.trim_start().starts_with("members")).expect("workspace members");
    let mut out = Vec::new();
    for m in line.split('"').skip(1).step_by(2) {
        let dirs: Vec<String> = match m.strip_suffix("/*") {
            Some(parent) => {
                let mut d: Vec<String> = std::fs::read_dir(root.join(parent))
                    .unwrap_or_else(|e| panic!("{parent}: {e}"))
                    .filter_map(|e| e.ok())
                    .filter(|e| e.path().join("Cargo.toml").is_file())
                    .map(|e| format!("{parent}/{}", e.file_name().to_string_lossy()))
                    .collect();
                d.sort();
                d
            }
            None => vec![m.to_string()],
        };
        out.extend(dirs.into_iter().map(|d| format!("{d}/src")).filter(|d| root.join(d).is_dir()));
    }
    out
}

#[test]
fn no_module_circles() {
    let root = tools().join("..");
    let crates = workspace_crates();
    for c in CRATES {
        assert!(crates.contains(&format!("tools/{c}")), "tools/{c} is not scanned: {crates:?}");
    }
    assert!(crates.contains(&"reference/src".to_string()), "reference/src is not scanned: {crates:?}");
    let mut all = Vec::new();
    for c in &crates {
        let g = edges(&root.join(c));
        let tool_lib = CRATES.iter().any(|t| format!("tools/{t}") == *c && *t != "src");
        assert!(!g.is_empty() || !tool_lib, "{c}: no module edge found (the scanner is broken)");
        all.extend(cycles(&g).into_iter().map(|x| format!("{c}: {x}")));
    }
    assert!(all.is_empty(), "module circles:\n{}", all.join("\n"));
}

/// The scanner finds the circle it is meant to find (and `use super::{a, b}` groups).
#[test]
fn the_scanner_sees_a_circle() {
    let dir = std::env::temp_dir().join(format!("lvfmu-house-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(src.join("a")).unwrap_or_else(|e| panic!("{e}"));
    let files = [
        ("lib.rs", "pub mod a;\npub mod b;\n"),
        ("a/mod.rs", "pub mod x;\npub mod y;\n"),
        ("a/x.rs", "use super::{y, z};\n"),
        ("a/y.rs", "// use super::x; (a comment)\npub fn f() { crate::b::g() }\n"),
        ("b.rs", "use crate::a::x::{self};\npub fn g() {}\n"),
    ];
    for (f, text) in files {
        std::fs::write(src.join(f), text).unwrap_or_else(|e| panic!("{e}"));
    }
    let c = cycles(&edges(&src));
    assert_eq!(c, ["a -> b -> a"], "{c:?}");
    let g = edges(&src);
    assert!(g[&vec!["a".to_string(), "x".to_string()]].contains(&vec!["a".to_string(), "y".to_string()]), "{g:?}");
    assert!(!g.contains_key(&vec!["a".to_string(), "y".to_string()]), "a comment made an edge: {g:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn no_file_over_500_lines() {
    let mut files = Vec::new();
    rs_files(&tools(), &mut files);
    assert!(files.len() > 50, "{} files", files.len());
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).map_or(0, |s| s.lines().count());
            (n > MAX_LINES).then(|| format!("{} ({n} lines)", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_LINES} lines:\n{}", long.join("\n"));
}

/// The libraries take plain structs: clap is a dependency of the command line only.
#[test]
fn clap_stops_at_the_command_line() {
    for c in ["cosim", "studies", "package"] {
        let manifest = std::fs::read_to_string(tools().join(c).join("Cargo.toml")).unwrap_or_default();
        assert!(manifest.contains("[package]"), "tools/{c}/Cargo.toml");
        assert!(!manifest.lines().any(|l| l.trim_start().starts_with("clap")), "tools/{c} depends on clap");
    }
}
