//! The parts of report.md shared by both engines.

use std::fmt::Write as _;

use lv_reference::case_study::Gains;
use lv_reference::design::backstepping::{departures, Departure, Variant, KAPPA_PRINTED};
use lv_reference::design::verify::verify;
use lv_reference::scenario::Figure;

use super::eval::Fig2;
use super::Done;

/// "holds" or "**does not hold**" (bold: the table's verdict column).
pub fn holds(ok: bool) -> &'static str {
    if ok {
        "holds"
    } else {
        "**does not hold**"
    }
}

/// "holds" or "does not hold" (plain: inside a sentence).
pub fn verdict(ok: bool) -> &'static str {
    if ok {
        "holds"
    } else {
        "does not hold"
    }
}

/// "converged" or "NOT converged" (progress lines).
pub fn converged(d: &Done) -> &'static str {
    if d.summary.converged {
        "converged"
    } else {
        "NOT converged"
    }
}

/// A markdown table cell: `|` escaped.
pub fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

/// The link to a figure's section at the end of the report (its heading `### Fig N`).
pub fn fig_link(fig: Figure) -> String {
    format!("[Fig {n}](#fig-{n})", n = fig.number())
}

/// The verdict table's header: claim, measured, verdict, section (`columns` between "paper's
/// claim" and "verdict", e.g. `["measured"]`).
pub fn verdict_header(columns: &[&str]) -> String {
    let mut s = String::from("## Verdicts\n\n| | paper's claim |");
    for c in columns {
        s.push_str(&format!(" {c} |"));
    }
    s.push_str(" verdict | section |\n|---|---|");
    s.push_str(&"---|".repeat(columns.len() + 2));
    s.push('\n');
    s
}

/// Fig 2's verdict row; `extra` are the cells between "measured" and "verdict" (the FMU engine's).
pub fn fig2_row(f: &Fig2, extra: &[&str]) -> String {
    let verdict = format!("specs {}; paper's ranges {}", holds(f.specs), holds(f.paper_ranges));
    let extra: String = extra.iter().map(|c| format!(" {} |", cell(c))).collect();
    format!("| Fig 2 | {} | {} |{extra} {verdict} | {} |", f.claim, f.measured, fig_link(Figure::Fig2))
}

/// The gains, sample sizes and convergence criterion.
pub fn intro(gains: &Gains, variant: Variant, samples: usize, seed: u64) -> String {
    format!(
        "Gains: kp = {}, kd = {} (Eq 59, rounded as in the paper); κ variant `{}`: κ1 = {:.3e} … κ10 = {:.3e}. \
         Samples per set: {samples}, seed {seed}. Convergence criterion: over the final window \
         (last 10 s of the 60 s constant-command runs; last 57.5 s of the 575 s pitch-program runs) \
         |Θ − Θc| and |Q − Θ̇c| stay below 1e-3 rad / 1e-3 rad/s (constant command) or 0.5 deg / 0.05 deg/s \
         (pitch program; PD lags a ramp by (kd/kp)·Θ̇c ≤ 0.18 deg).\n\n",
        gains.pd.kp,
        gains.pd.kd,
        variant.name(),
        gains.kappa.kappa[0],
        gains.kappa.kappa[9]
    )
}

/// A departure from the printed text and the readings that make it.
#[derive(Debug, Clone)]
pub struct SharedDeparture {
    pub departure: Departure,
    pub readings: Vec<Variant>,
}

/// [`departures`] with each departure once: the entries of equal text merged, their variants
/// collected in [`Variant::ALL`]'s order; the departures in the order they first appear.
pub fn shared_departures() -> Vec<SharedDeparture> {
    let mut out: Vec<SharedDeparture> = Vec::new();
    for d in departures() {
        let same = |s: &&mut SharedDeparture| {
            s.departure.equation == d.equation && s.departure.printed == d.printed && s.departure.used == d.used
        };
        match out.iter_mut().find(|s| same(s)) {
            Some(s) => s.readings.push(d.variant),
            None => out.push(SharedDeparture { readings: vec![d.variant], departure: d }),
        }
    }
    out
}

/// The departures' labels (`D1` …) that variant `v` makes.
fn labels_of(shared: &[SharedDeparture], v: Variant) -> Vec<String> {
    shared.iter().enumerate().filter(|(_, s)| s.readings.contains(&v)).map(|(i, _)| format!("D{}", i + 1)).collect()
}

/// The lowest and highest κi / printed κi of a variant.
fn ratio_range(g: &Gains) -> (f64, f64) {
    g.kappa
        .kappa
        .iter()
        .zip(KAPPA_PRINTED)
        .map(|(k, p)| k / p)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), r| (lo.min(r), hi.max(r)))
}

/// The proof obligations violated by a variant's κ (20 000 samples), as a table cell.
fn violations(g: &Gains) -> (usize, String) {
    let bad: Vec<_> = verify(&g.kappa, 20_000, 1).into_iter().filter(|o| o.violations > 0).collect();
    let total = bad.iter().map(|o| o.violations).sum();
    let text: Vec<String> = bad
        .iter()
        .map(|o| format!("{} ({} times, worst margin {:.1e})", o.equation, o.violations, o.worst_margin))
        .collect();
    (total, if text.is_empty() { "none".to_string() } else { text.join(", ") })
}

/// The gains' section ([`gains_section`]) and its verdict row: do the printed κ follow from the
/// synthesis of section 4.3 and Appendices A-D?
pub struct Design {
    pub row: String,
    pub section: String,
}

/// κ of every variant against the printed ones, the proof obligations, the departures once each
/// with the readings that make them, and the verdict row of the printed κ (`extra` as in
/// [`fig2_row`]).
pub fn gains_section(extra: &[&str]) -> Design {
    let shared = shared_departures();
    let mut s = String::from(
        "## Gains\n\n| variant | κ1 … κ10 / printed | departures | proof obligations violated (20 000 samples) |\n\
         |---|---|---|---|\n",
    );
    for v in Variant::ALL {
        let g = Gains::case_study(v);
        let ratios: Vec<String> =
            g.kappa.kappa.iter().zip(KAPPA_PRINTED).map(|(k, p)| format!("{:.3}", k / p)).collect();
        let labels = labels_of(&shared, v);
        let labels = if labels.is_empty() { "none".to_string() } else { labels.join(", ") };
        let (_, bad) = violations(&g);
        let _ = writeln!(s, "| `{}` | {} | {labels} | {bad} |", v.name(), ratios.join(" "));
    }
    s.push_str("\n### Departures from the printed text\n\nEach once, with the readings (variants) that make it:\n\n");
    for (i, sd) in shared.iter().enumerate() {
        let d = &sd.departure;
        let readings: Vec<String> = sd.readings.iter().map(|v| format!("`{}`", v.name())).collect();
        let _ = writeln!(
            s,
            "- **D{}** — {} — readings {}: printed `{}` → used `{}` ({})",
            i + 1,
            d.equation,
            readings.join(", "),
            d.printed,
            d.used,
            d.why
        );
    }
    s.push_str(
        "\nThe `paper` reading reproduces the printed κ within 0.35 % but keeps the printed χz0 \
discriminants, so Eq 43 fails at some points (see docs/kappa-readings.md).\n",
    );
    Design { row: kappa_row(&shared, extra), section: s }
}

/// The verdict row of the printed κ: holds if the formulas as printed give them (within 1 %),
/// partly if a reading with departures does, does not hold otherwise.
fn kappa_row(shared: &[SharedDeparture], extra: &[&str]) -> String {
    let printed = Gains::case_study(Variant::AsPrinted);
    let paper = Gains::case_study(Variant::Paper);
    let (plo, phi) = ratio_range(&printed);
    let (lo, hi) = ratio_range(&paper);
    let (n_bad, bad) = violations(&paper);
    let within = |lo: f64, hi: f64| lo >= 0.99 && hi <= 1.01;
    let verdict = if within(plo, phi) {
        "holds"
    } else if within(lo, hi) {
        "partly"
    } else {
        "**does not hold**"
    };
    let measured = format!(
        "as printed: κi / printed κi from {plo:.3} to {phi:.3}; the `paper` reading (departures {}) gives {lo:.3} to \
         {hi:.3}, proof obligations violated: {}",
        labels_of(shared, Variant::Paper).join(", "),
        if n_bad == 0 { "none".to_string() } else { bad }
    );
    let extra: String = extra.iter().map(|c| format!(" {} |", cell(c))).collect();
    format!(
        "| κ | κ1 … κ10 of section 5 follow from the synthesis of section 4.3 and Appendices A-D (Eq 59's kp, kd) | \
         {} |{extra} {verdict} | [Gains](#gains) |",
        cell(&measured)
    )
}

/// The gains' section followed by the paper's footnote 2 (a small study on I3 with the case
/// study's `samples` and `seed`; the whole study is `lvfmu gain-study`).
pub fn design_section(extra: &[&str], samples: usize, seed: u64) -> Design {
    let mut d = gains_section(extra);
    d.section.push('\n');
    d.section.push_str(&crate::gain_study::case_study_section(samples, seed));
    d
}

/// The image links of every figure under `## Figures`, one `### Fig N` heading each (the verdict
/// table's links), at the end of the report.
pub fn figure_links(md: &mut String) -> std::fmt::Result {
    writeln!(md, "\n## Figures")?;
    for fig in Figure::ALL {
        writeln!(md, "\n### Fig {}\n\n![{fig}](figures/{fig}.png)", fig.number())?;
    }
    Ok(())
}

/// The repository paths a report names: the words of lowercase path components (`a-z`, `0-9`,
/// `_`, `-`, `.`) joined by `/` that end in a source or document extension (`.rs`, `.md`, `.py`,
/// `.sh`, `.toml`) or, with at least two components, in `/` (a folder). Mathematics (`kd/kp`,
/// `h/(2τa)`), placeholders (`DIR/report.md`) and the output directory's own paths (`csv/…`,
/// `figures/…`) are left out.
pub fn repo_paths(md: &str) -> Vec<&str> {
    const EXTENSIONS: [&str; 5] = [".rs", ".md", ".py", ".sh", ".toml"];
    let path_char = |c: char| c.is_ascii_alphanumeric() || "_./-".contains(c);
    let component = |c: &str| {
        c.len() >= 2
            && c.starts_with(|x: char| x.is_ascii_lowercase() || x == '.')
            && c.chars().all(|x| x.is_ascii_lowercase() || x.is_ascii_digit() || "_.-".contains(x))
    };
    let is_path = |w: &str| {
        let folder = w.strip_suffix('/');
        let parts: Vec<&str> = folder.unwrap_or(w).split('/').collect();
        let shape = match folder {
            Some(_) => parts.len() >= 2,
            None => parts.len() >= 2 && EXTENSIONS.iter().any(|e| w.ends_with(e)),
        };
        shape && parts.iter().all(|c| component(c)) && !matches!(parts.first(), Some(&"csv" | &"figures"))
    };
    let mut out: Vec<&str> =
        md.split(|c: char| !path_char(c)).map(|w| w.trim_end_matches('.')).filter(|w| is_path(w)).collect();
    out.sort_unstable();
    out.dedup();
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// The workspace root: two levels above this crate (tools/studies).
    fn workspace() -> &'static Path {
        let here = Path::new(env!("CARGO_MANIFEST_DIR"));
        here.parent().and_then(Path::parent).unwrap_or(Path::new("."))
    }

    #[test]
    fn repo_paths_finds_paths_and_skips_units_and_outputs() {
        let md = "see docs/kappa-readings.md. (`tools/cosim/src/master/`), `tools/src/x.rs`; rad/s, kd/kp, h/(2τa), \
                  z2/, DIR/report.md, csv/fig3-1.csv, figures/fig2.png";
        assert_eq!(repo_paths(md), ["docs/kappa-readings.md", "tools/cosim/src/master/", "tools/src/x.rs"]);
    }

    /// Every path the report-writing code can print exists: the prose of both engines, not only
    /// what one run of the reference engine prints (tools/tests/lvfmu_suites/report_paths.rs checks that).
    #[test]
    fn the_report_code_names_only_existing_paths() {
        // This file's own tests name made-up paths; its code above them does not.
        let own = include_str!("markdown.rs");
        let sources = [
            own.split("#[cfg(test)]").next().unwrap_or(own),
            include_str!("reference_engine.rs"),
            include_str!("fmu_engine.rs"),
            include_str!("fmu_me.rs"),
            include_str!("../gain_study/mod.rs"),
            include_str!("../gain_study/report.rs"),
        ];
        let missing: Vec<&str> =
            sources.iter().flat_map(|s| repo_paths(s)).filter(|p| !workspace().join(p).exists()).collect();
        assert!(missing.is_empty(), "the report code names paths that do not exist: {missing:?}");
        let named: Vec<&str> = sources.iter().flat_map(|s| repo_paths(s)).collect();
        for p in ["tools/cosim/src/master/", "tools/cosim/src/me_master/", "docs/kappa-readings.md"] {
            assert!(named.contains(&p), "{p} not found in {named:?}");
        }
    }

    /// Each departure once, with every reading that makes it; the variants' table refers to them.
    #[test]
    fn each_departure_is_listed_once_with_its_readings() {
        let shared = shared_departures();
        let all = departures();
        assert_eq!(shared.iter().map(|s| s.readings.len()).sum::<usize>(), all.len());
        for d in &all {
            let n = shared.iter().filter(|s| s.departure.used == d.used && s.readings.contains(&d.variant)).count();
            assert_eq!(n, 1, "{} of `{}`", d.equation, d.variant.name());
        }
        let md = gains_section(&[]).section;
        for s in &shared {
            let line = format!("→ used `{}`", s.departure.used);
            assert_eq!(md.matches(&line).count(), 1, "{line}");
        }
        assert_eq!(md.matches("- **D").count(), shared.len());
        // Distinct texts: as many departures as Reading switches any variant sets.
        let switches = |r: lv_reference::design::backstepping::Reading| {
            [r.b_one, r.alpha1_b_squared, r.c_star_squared, r.c_star_g_max, r.rho_from_b15, r.squared_discriminants]
        };
        let used = (0..6).filter(|&i| Variant::ALL.iter().any(|v| switches(v.reading())[i])).count();
        assert_eq!(shared.len(), used);
    }
}
