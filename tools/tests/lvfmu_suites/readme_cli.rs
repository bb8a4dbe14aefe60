//! The README's "The CLI at a glance" (the lines between `<!-- cli:begin -->` and
//! `<!-- cli:end -->`, each `lvfmu <command>  <summary>`) against the "Commands:" section of
//! `lvfmu --help`: the same subcommands, in the same order, with the same one-line summaries
//! (whitespace aside). clap's own `help` subcommand is not listed in the README.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::PathBuf;
use std::process::Command;

const BEGIN: &str = "<!-- cli:begin -->";
const END: &str = "<!-- cli:end -->";

fn readme_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..").join("README.md")
}

/// Words joined by single spaces (a wrapped summary and an unwrapped one compare equal).
fn normalize(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// `"name   summary"` → (name, summary).
fn split_name(s: &str) -> (String, String) {
    let s = s.trim();
    match s.split_once(char::is_whitespace) {
        Some((name, rest)) => (name.to_string(), normalize(rest)),
        None => (s.to_string(), String::new()),
    }
}

/// (name, summary) of every subcommand in the "Commands:" section of `lvfmu --help`.
fn help_commands() -> Vec<(String, String)> {
    let out = match Command::new(env!("CARGO_BIN_EXE_lvfmu")).arg("--help").env("COLUMNS", "1000").output() {
        Ok(o) => o,
        Err(e) => panic!("cannot run lvfmu --help: {e}"),
    };
    assert!(out.status.success(), "lvfmu --help failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let mut cmds: Vec<(String, String)> = Vec::new();
    let mut inside = false;
    for line in text.lines() {
        if !inside {
            inside = line.trim_end() == "Commands:";
            continue;
        }
        // The section ends at a blank line or at the next heading ("Options:").
        if line.trim().is_empty() || !line.starts_with(' ') {
            break;
        }
        let body = line.trim_start();
        let indent = line.len() - body.len();
        if indent <= 2 {
            cmds.push(split_name(body));
        } else {
            // A summary wrapped by clap onto an indented continuation line.
            let Some(last) = cmds.last_mut() else {
                panic!("lvfmu --help: continuation line before any command: {line:?}");
            };
            last.1 = normalize(&format!("{} {body}", last.1));
        }
    }
    assert!(inside, "lvfmu --help has no \"Commands:\" section:\n{text}");
    cmds.retain(|(name, _)| name != "help");
    cmds
}

/// (name, summary) of every line of the README's CLI block.
fn readme_commands() -> Vec<(String, String)> {
    let path = readme_path();
    let readme = match std::fs::read_to_string(&path) {
        Ok(s) => s,
        Err(e) => panic!("cannot read {}: {e}", path.display()),
    };
    assert_eq!(readme.matches(BEGIN).count(), 1, "README.md: expected exactly one {BEGIN}");
    assert_eq!(readme.matches(END).count(), 1, "README.md: expected exactly one {END}");
    let (Some(b), Some(e)) = (readme.find(BEGIN), readme.find(END)) else {
        panic!("README.md: markers missing");
    };
    assert!(b < e, "README.md: {END} before {BEGIN}");
    let mut cmds = Vec::new();
    for line in readme[b + BEGIN.len()..e].lines() {
        let t = line.trim();
        if t.is_empty() || t.starts_with("```") {
            continue;
        }
        let Some(rest) = t.strip_prefix("lvfmu ") else {
            panic!("README.md CLI block: a line that is not `lvfmu <command> <summary>`: {t:?}");
        };
        cmds.push(split_name(rest));
    }
    cmds
}

#[test]
fn readme_cli_list_matches_lvfmu_help() {
    let help = help_commands();
    let readme = readme_commands();
    assert!(help.len() >= 10, "parsed too few commands from lvfmu --help: {help:?}");

    let help_names: Vec<&str> = help.iter().map(|(n, _)| n.as_str()).collect();
    let readme_names: Vec<&str> = readme.iter().map(|(n, _)| n.as_str()).collect();
    let missing: Vec<&&str> = help_names.iter().filter(|n| !readme_names.contains(n)).collect();
    let extra: Vec<&&str> = readme_names.iter().filter(|n| !help_names.contains(n)).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "README.md's CLI list and `lvfmu --help` differ: not in the README {missing:?}, not in --help {extra:?}"
    );
    assert_eq!(readme_names, help_names, "README.md lists the subcommands in another order than `lvfmu --help`");

    let mut differing = Vec::new();
    for ((name, want), (_, got)) in help.iter().zip(&readme) {
        if want != got {
            differing.push(format!("{name}:\n  --help: {want}\n  README: {got}"));
        }
    }
    assert!(differing.is_empty(), "README.md's CLI summaries differ from `lvfmu --help`:\n{}", differing.join("\n"));
}

#[test]
fn the_parsers_read_wrapped_and_unwrapped_lines_alike() {
    assert_eq!(
        split_name("design   Compute the  PD gains"),
        ("design".to_string(), "Compute the PD gains".to_string())
    );
    assert_eq!(normalize("a\n      b  c"), "a b c");
}
