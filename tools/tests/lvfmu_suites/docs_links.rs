//! README.md and docs/*.md name no stale path:
//! - every relative Markdown link `[text](target)` (outside code) points to an existing file or
//!   directory, resolved from the page's own directory (`#anchor` and `?query` dropped; `http(s):`,
//!   `mailto:` and in-page `#…` links skipped);
//! - every repository path in an inline code span (`tools/cosim/src/master/`, `reference/src/guidance.rs`,
//!   `fmu-tests/tests/fmu_suites/conformance.rs`, `examples/…`, …) exists, from the workspace root;
//! - in fenced code blocks (the recipes), every word naming a script or source path (`examples/…`,
//!   `tests/…`, `python/…`, `tools/src/…`, `reference/src/…`) exists.
//!
//! Placeholders (`<id>`, `*`, `{a,b}`, `…`) are not paths and are skipped.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

/// Inline code spans starting with one of these (and holding a `/`) are repository paths.
const CODE_PREFIXES: &[&str] = &[
    "tools/",
    "reference/",
    "fmi2/",
    "fmi3/",
    "modelDescription/",
    "registry/",
    "fmu-",
    "tests/",
    "examples/",
    "python/",
    "docs/",
    ".ci/",
];

/// Words of fenced code blocks starting with one of these are repository paths.
const FENCE_PREFIXES: &[&str] = &["examples/", "tests/", "python/", "tools/src/", "reference/src/"];

/// Characters that mark a placeholder or a pattern, not a path.
const PLACEHOLDER: &[char] = &['<', '>', '*', '{', '}', '…', '|', '$'];

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn pages() -> Vec<PathBuf> {
    let root = workspace();
    let mut pages = vec![root.join("README.md")];
    let docs = root.join("docs");
    let entries = match std::fs::read_dir(&docs) {
        Ok(e) => e,
        Err(e) => panic!("cannot read {}: {e}", docs.display()),
    };
    let mut md: Vec<PathBuf> =
        entries.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "md")).collect();
    md.sort();
    assert!(!md.is_empty(), "docs/ has no .md page");
    pages.extend(md);
    pages
}

fn is_placeholder(s: &str) -> bool {
    s.contains(PLACEHOLDER) || s.is_empty()
}

/// The targets of `](target)` in a piece of text outside code spans.
fn link_targets(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        let after = &rest[i + 2..];
        let end = after.find([')', ' ']).unwrap_or(after.len());
        out.push(after[..end].to_string());
        rest = &after[end..];
    }
    out
}

/// A link target as a path to check, or None when it is not a relative file link.
fn relative_target(target: &str) -> Option<String> {
    let t = target.trim().trim_start_matches('<').trim_end_matches('>');
    if t.is_empty() || t.starts_with('#') || t.contains("://") || t.starts_with("mailto:") {
        return None;
    }
    let t = t.split(['#', '?']).next().unwrap_or("");
    (!t.is_empty()).then(|| t.to_string())
}

/// Every stale path of one page, as "page:line: what".
fn stale_paths(page: &Path, root: &Path) -> Vec<String> {
    let text = match std::fs::read_to_string(page) {
        Ok(s) => s,
        Err(e) => panic!("cannot read {}: {e}", page.display()),
    };
    let dir = page.parent().unwrap_or(root);
    let name = page.strip_prefix(root).unwrap_or(page).display().to_string();
    let mut stale = Vec::new();
    let mut fenced = false;
    // An inline code span may wrap onto the next line of its paragraph.
    let mut in_code = false;
    for (n, line) in text.lines().enumerate() {
        let at = format!("{name}:{}", n + 1);
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            in_code = false;
            continue;
        }
        if line.trim().is_empty() {
            in_code = false;
        }
        if fenced {
            for word in line.split(|c: char| c.is_whitespace() || "\"'=(),;".contains(c)) {
                if FENCE_PREFIXES.iter().any(|p| word.starts_with(p))
                    && !is_placeholder(word)
                    && !root.join(word).exists()
                {
                    stale.push(format!("{at}: path in a code block `{word}` does not exist"));
                }
            }
            continue;
        }
        // Pieces between backticks alternate between prose and inline code.
        for (i, piece) in line.split('`').enumerate() {
            if (i % 2 == 1) == in_code {
                for target in link_targets(piece) {
                    if let Some(t) = relative_target(&target) {
                        if !is_placeholder(&t) && !dir.join(&t).exists() {
                            stale.push(format!("{at}: link ({target}) points to no file"));
                        }
                    }
                }
            } else {
                let code = piece.trim();
                let is_path = CODE_PREFIXES.iter().any(|p| code.starts_with(p))
                    && code.contains('/')
                    && !code.contains(char::is_whitespace)
                    && !is_placeholder(code);
                if is_path && !root.join(code).exists() {
                    stale.push(format!("{at}: path `{code}` does not exist"));
                }
            }
        }
        if line.matches('`').count() % 2 == 1 {
            in_code = !in_code;
        }
    }
    stale
}

#[test]
fn readme_and_docs_name_no_stale_path() {
    let root = workspace();
    let stale: Vec<String> = pages().iter().flat_map(|p| stale_paths(p, &root)).collect();
    assert!(stale.is_empty(), "stale paths in README.md / docs/*.md:\n{}", stale.join("\n"));
}

#[test]
fn the_link_parser_finds_targets_and_skips_urls() {
    let t = link_targets("see [a](docs/x.md#top) and [b](https://example.org) or [c](../y.md)");
    assert_eq!(t, ["docs/x.md#top", "https://example.org", "../y.md"]);
    assert_eq!(relative_target("docs/x.md#top").as_deref(), Some("docs/x.md"));
    assert_eq!(relative_target("https://example.org"), None);
    assert_eq!(relative_target("#section"), None);
    assert!(is_placeholder("docs/fmus/<id>.md"));
}
