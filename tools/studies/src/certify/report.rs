//! certificate.json and certificate.md: the verdicts (each a function of the rows), the box, the
//! gains and their design, the counts with the Wilson 95 % bound, the worst points.

use anyhow::{Context, Result};
use serde::Serialize;
use serde_json::{json, Map, Value};
use std::fmt::Write as _;
use std::path::Path;

use super::run::{CommandResult, FmuDesign, Plan, Results, WorstPoint};
pub use super::verdict::{num, Requirement};
use super::verdict::{table, worse};
use super::{CertifyConfig, Limits};
use crate::monte_carlo::{wilson95, Row, METRICS, SPACE_PARAMS};

/// R4's relative tolerance between the FMU and the reference engine at a worst point.
pub const AGREE_REL: f64 = 1e-6;
/// R4's absolute tolerance on angles, rad.
pub const AGREE_ABS_RAD: f64 = 1e-9;

/// One command's counts.
#[derive(Debug, Clone, Serialize)]
pub struct CommandCounts {
    pub name: &'static str,
    pub t_end: f64,
    pub criterion: lv_reference::sim::Convergence,
    pub samples: usize,
    pub samples_converged: usize,
    pub corners: usize,
    pub corners_converged: usize,
    /// Wilson 95 % interval of the convergence probability from the random samples (not the corners).
    pub wilson95: (f64, f64),
    pub wilson95_lower: f64,
    pub max_abs_delta_rad: f64,
    pub max_abs_delta_deg: f64,
    pub worst: Vec<WorstPoint>,
    pub searches: Value,
    /// R5-R7 over the command's samples and corners, R9 over its late corners (deg, s).
    pub rows: Value,
}

#[derive(Debug, Clone, Serialize)]
pub struct Certificate {
    pub passed: bool,
    pub requirements: Vec<Requirement>,
    /// The box: G in s⁻², τa in s.
    #[serde(rename = "box")]
    pub bx: Value,
    pub step: f64,
    pub delta_max_rad: f64,
    pub delta_max_deg: f64,
    pub theta_err_max_rad: f64,
    pub theta_err_max_deg: f64,
    pub q0_max: f64,
    /// The sampled parameters (every row's `params`, in this order) and their units.
    pub parameters: Value,
    pub autopilot: &'static str,
    pub seed: u64,
    pub gains: Value,
    pub commands: Vec<CommandCounts>,
    /// Every run (samples and corners of both commands).
    pub runs: usize,
    pub converged: usize,
    pub max_abs_delta_rad: f64,
    pub max_abs_delta_deg: f64,
    /// The bounds of R5-R9.
    pub limits: Limits,
    /// Where |Δ| ≤ Δ̄ holds by the deflection lemma (R1's detail).
    pub lemma: String,
    /// The G(t) of the pitch-program runs.
    pub g_profile: String,
    /// R8: K, the corners' margins (in step and one step late), the worst points.
    pub margins: Value,
    pub timing: Value,
    /// `--prove`: what is proved over the continuum of the box ([`super::prove`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub proof: Option<super::prove::ProofSection>,
}

fn params(r: &Row) -> String {
    let units = ["deg", "rad/s", "s^-2", "s"];
    let v: Vec<String> = SPACE_PARAMS
        .iter()
        .zip(&r.params)
        .zip(units)
        .map(
            |((n, x), u)| {
                if u == "deg" {
                    format!("{n} = {:.4} {u}", x.to_degrees())
                } else {
                    format!("{n} = {x:.6} {u}")
                }
            },
        )
        .collect();
    format!("{} ({})", r.id, v.join(", "))
}

/// max |Δ| ≤ Δ̄ (false for a NaN).
fn within(r: &Row, delta_max: f64) -> bool {
    r.max_abs_delta <= delta_max
}

fn argmax<'a>(rows: impl Iterator<Item = &'a Row>, f: impl Fn(&Row) -> f64) -> Option<&'a Row> {
    rows.max_by(|a, b| worse(f(a)).total_cmp(&worse(f(b))))
}

/// Whether the FMU and the reference agree at a worst point: the same convergence and completion
/// verdicts and, where both completed, every metric within [`AGREE_REL`] relative plus
/// [`AGREE_ABS_RAD`] (angles) or one step (settling time, a time on the step grid) absolute. Two
/// runs that both diverge agree whatever their metrics: the FMUs stop at the first refused value
/// (the plant's |Δc| bound, a non-finite Δc), the reference integrates on towards overflow.
pub fn agree(w: &WorstPoint, h: f64) -> bool {
    let close = |a: f64, b: f64, abs: f64| a == b || (a - b).abs() <= AGREE_REL * a.abs().max(b.abs()) + abs;
    let (f, r) = (&w.fmu, &w.reference);
    f.converged == r.converged
        && f.completed == r.completed
        && (!f.completed
            || (0..METRICS.len()).all(|k| close(f.metric(k), r.metric(k), if k == 0 { h } else { AGREE_ABS_RAD })))
}

/// The largest |FMU − reference| over the metrics where both completed (0 if neither did, ∞ if
/// only one did).
fn gap(w: &WorstPoint) -> f64 {
    let (f, r) = (&w.fmu, &w.reference);
    if !(f.completed && r.completed) {
        return if f.completed == r.completed { 0.0 } else { f64::INFINITY };
    }
    (0..METRICS.len()).map(|k| (f.metric(k) - r.metric(k)).abs()).fold(0.0, f64::max)
}

/// The verdicts, from the rows.
pub fn requirements(delta_max: f64, h: f64, commands: &[CommandResult]) -> Vec<Requirement> {
    let runs = || commands.iter().flat_map(|c| c.samples.iter().chain(&c.corners));
    let n = runs().count();
    let deg = |x: f64| x.to_degrees();
    let over = runs().filter(|r| !within(r, delta_max)).count();
    let w1 = argmax(runs(), |r| r.max_abs_delta);
    let not_conv: Vec<&Row> = runs().filter(|r| !r.converged).collect();
    let w2 = argmax(not_conv.iter().copied(), |r| r.final_error).or_else(|| argmax(runs(), |r| r.settling_time));
    let found = || commands.iter().flat_map(|c| c.searches.iter().flatten());
    let bad_search: Vec<&Row> = found().map(|f| &f.row).filter(|r| !(r.converged && within(r, delta_max))).collect();
    let w3 = argmax(bad_search.iter().copied(), |r| r.max_abs_delta)
        .or_else(|| argmax(found().map(|f| &f.row), |r| r.max_abs_delta));
    let points = || commands.iter().flat_map(|c| c.worst.iter());
    let disagree: Vec<&WorstPoint> = points().filter(|w| !agree(w, h)).collect();
    let w4 = disagree.first().copied().or_else(|| points().max_by(|a, b| worse(gap(a)).total_cmp(&worse(gap(b)))));
    let at = |r: Option<&Row>| r.map_or_else(|| "-".to_string(), params);
    vec![
        Requirement {
            id: "R1",
            text: format!(
                "max |Δ| ≤ Δ̄ = {:.4} deg over every run (samples and corners, both commands)",
                deg(delta_max)
            ),
            holds: over == 0 && n > 0,
            worst: w1.map_or(f64::NAN, |r| deg(r.max_abs_delta)),
            unit: "deg",
            at: at(w1),
            detail: format!("{over} of {n} runs exceed Δ̄"),
        },
        Requirement {
            id: "R2",
            text: "every run converged by the case study's criteria (60 s regulation, 575 s tracking)".into(),
            holds: not_conv.is_empty() && n > 0,
            worst: w2.map_or(f64::NAN, |r| if r.converged { r.settling_time } else { deg(r.final_error) }),
            unit: if not_conv.is_empty() {
                "s (longest settling time)"
            } else {
                "deg (final error of a non-converged run)"
            },
            at: at(w2),
            detail: format!("{} of {n} runs did not converge", not_conv.len()),
        },
        Requirement {
            id: "R3",
            text: "the worst-case search (every metric, both commands) found no run with max |Δ| > Δ̄ or not converged"
                .into(),
            holds: bad_search.is_empty() && found().count() > 0,
            worst: w3.map_or(f64::NAN, |r| deg(r.max_abs_delta)),
            unit: "deg (max |Δ|)",
            at: at(w3),
            detail: format!("{} of {} searches ended on a violation", bad_search.len(), found().count()),
        },
        Requirement {
            id: "R4",
            text: format!(
                "FMU and reference engine agree at every worst point: same convergence verdict, every metric within \
                 {AGREE_REL:e} relative + {AGREE_ABS_RAD:e} rad (settling time: + one step, h = {h} s) — the FMU \
                 co-simulation and lv-reference's sampled loop are the same held loop (Dormand-Prince inside each \
                 step, the same communication times), so they agree to round-off; a larger gap is a bug in one of them"
            ),
            holds: disagree.is_empty() && points().count() > 0,
            worst: w4.map_or(f64::NAN, gap),
            unit: "largest |FMU − reference| over the metrics where both completed (rad or s)",
            at: at(w4.map(|w| &w.fmu)),
            detail: format!("{} of {} worst points disagree", disagree.len(), points().count()),
        },
    ]
}

fn gains(cfg: &CertifyConfig, plan: &Plan) -> Value {
    let d = &plan.reference_design;
    let s = &plan.reference_sampled;
    let f: &FmuDesign = &plan.fmu_design;
    let rel = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    let k1_agree = f.kappa_sampled_1.is_none_or(|k| cfg.kappa_1.is_some() || rel(k, s.kappa_1));
    json!({
        "mode": plan.mode,
        "gain_set": if cfg.autopilot == lv_reference::scenario::AutopilotKind::Backstepping { plan.gain_set.name() } else { "-" },
        "why": plan.gain_set_why,
        "kappa_1_manual": cfg.kappa_1,
        "fmu": f,
        "reference_design": {
            "kp": d.pd.kp, "kd": d.pd.kd,
            "kappa_sampled_1": s.kappa_1, "rho": s.spectral_radius_z0, "limited_by": s.limited_by,
            "inner_limit": s.inner_limit, "b_max": s.b_max, "theta_max": s.theta_max, "settling_estimate_s": s.settling_estimate,
            "kappa": d.kappa.kappa,
        },
        "fmu_matches_reference_design": rel(f.kp, d.pd.kp) && rel(f.kd, d.pd.kd) && k1_agree,
    })
}

impl Certificate {
    pub fn new(cfg: &CertifyConfig, limits: &Limits, plan: &Plan, res: &Results) -> Self {
        let mut requirements = requirements(cfg.delta_max, cfg.step, &res.commands);
        let max_dc = res
            .commands
            .iter()
            .flat_map(|c| c.extras.iter().chain(c.late_corners.iter().map(|f| &f.extra)))
            .map(|e| worse(e.max_abs_delta_c))
            .fold(0.0, f64::max);
        let braking = cfg.autopilot == lv_reference::scenario::AutopilotKind::Backstepping
            && plan.gain_set == lv_reference::case_study::GainSet::Braking;
        let lemma = super::rows::lemma(braking, max_dc, cfg.delta_max);
        if let Some(r1) = requirements.first_mut() {
            r1.detail = format!("{}; {lemma}", r1.detail);
        }
        requirements.extend(super::rows::requirements(limits, cfg.delta_max, cfg.step, res));
        let commands: Vec<CommandCounts> = res
            .commands
            .iter()
            .map(|c| {
                let k = c.samples.iter().filter(|r| r.converged).count();
                let (lo, hi) = wilson95(k, c.samples.len());
                let m = c.samples.iter().chain(&c.corners).map(|r| worse(r.max_abs_delta)).fold(0.0, f64::max);
                let mut searches = Map::new();
                for (name, f) in METRICS.iter().zip(&c.searches) {
                    searches.insert(name.to_string(), json!(f));
                }
                CommandCounts {
                    name: c.name,
                    t_end: c.t_end,
                    criterion: c.convergence,
                    samples: c.samples.len(),
                    samples_converged: k,
                    corners: c.corners.len(),
                    corners_converged: c.corners.iter().filter(|r| r.converged).count(),
                    wilson95: (lo, hi),
                    wilson95_lower: lo,
                    max_abs_delta_rad: m,
                    max_abs_delta_deg: m.to_degrees(),
                    worst: c.worst.clone(),
                    searches: Value::Object(searches),
                    rows: super::report_gnc::command_rows(c),
                }
            })
            .collect();
        let all = || res.commands.iter().flat_map(|c| c.samples.iter().chain(&c.corners));
        let m = all().map(|r| worse(r.max_abs_delta)).fold(0.0, f64::max);
        let n = all().count();
        let cpu: f64 = all().map(|r| r.wall_s).sum();
        Self {
            passed: requirements.iter().all(|r| r.holds),
            requirements,
            bx: json!({ "G_min": cfg.g.lo, "G_max": cfg.g.hi, "tau_a_min": cfg.tau_a.lo, "tau_a_max": cfg.tau_a.hi }),
            step: cfg.step,
            delta_max_rad: cfg.delta_max,
            delta_max_deg: cfg.delta_max.to_degrees(),
            theta_err_max_rad: cfg.theta_err_max,
            theta_err_max_deg: cfg.theta_err_max.to_degrees(),
            q0_max: super::Q0_MAX,
            parameters: json!(SPACE_PARAMS
                .iter()
                .zip(["rad", "rad/s", "s^-2", "s"])
                .map(|(n, u)| json!({ "name": n, "unit": u }))
                .collect::<Vec<_>>()),
            autopilot: cfg.autopilot.name(),
            seed: cfg.seed,
            gains: gains(cfg, plan),
            commands,
            runs: n,
            converged: all().filter(|r| r.converged).count(),
            max_abs_delta_rad: m,
            max_abs_delta_deg: m.to_degrees(),
            limits: *limits,
            lemma,
            g_profile: super::report_gnc::G_PROFILE.to_string(),
            margins: super::report_gnc::margins_json(&res.margins, cfg.delta_max),
            timing: json!({
                "threads": res.threads, "wall_s": res.wall_s, "wall_runs_s": res.wall_runs_s,
                "wall_search_s": res.wall_search_s, "per_run_s": cpu / n.max(1) as f64,
            }),
            proof: None,
        }
    }

    /// One line per violated requirement: its id, worst value and where.
    pub fn violations(&self) -> Vec<String> {
        self.requirements
            .iter()
            .filter(|r| !r.holds)
            .map(|r| {
                format!("{} violated: {} — worst {} {} at {}; {}", r.id, r.text, num(r.worst), r.unit, r.at, r.detail)
            })
            .collect()
    }
}

/// Writes certificate.json and certificate.md in `dir`.
pub fn write(dir: &Path, c: &Certificate) -> Result<()> {
    let p = dir.join("certificate.json");
    std::fs::write(&p, serde_json::to_string_pretty(c)? + "\n")
        .with_context(|| format!("cannot write {}", p.display()))?;
    let p = dir.join("certificate.md");
    std::fs::write(&p, markdown(c)).with_context(|| format!("cannot write {}", p.display()))
}

/// A JSON string without its quotes, anything else as JSON.
fn text(v: &Value) -> String {
    v.as_str().map_or_else(|| v.to_string(), str::to_string)
}

fn markdown(c: &Certificate) -> String {
    let mut s = String::new();
    let verdict = if c.passed { "PASSED" } else { "FAILED" };
    let _ = writeln!(
        s,
        "# Certificate: {} on G ∈ [{}, {}] s⁻², τa ∈ [{}, {}] s at h = {} s — {verdict}\n",
        c.autopilot, c.bx["G_min"], c.bx["G_max"], c.bx["tau_a_min"], c.bx["tau_a_max"], c.step
    );
    table(
        &mut s,
        &["requirement", "verdict", "worst", "where", "count"],
        c.requirements.iter().map(|r| {
            vec![
                format!("{} {}", r.id, r.text),
                (if r.holds { "holds" } else { "**violated**" }).to_string(),
                format!("{} {}", num(r.worst), r.unit),
                r.at.clone(),
                r.detail.clone(),
            ]
        }),
    );
    let g = &c.gains;
    let (f, rd) = (&g["fmu"], &g["reference_design"]);
    let matches = if g["fmu_matches_reference_design"] == true {
        "the FMU's design matches lv-reference's"
    } else {
        "the FMU's gains differ from lv-reference's design"
    };
    let _ = writeln!(
        s,
        "\n## Box and gains\n\n- Δ̄ = {:.4} deg; Θ̃0 ∈ ±{:.2} deg; Q0 ∈ ±{} rad/s; seed {}\n- gains: {} ({matches}), gain \
         set {}: {}\n- FMU (read back): kp = {}, kd = {}, kappa_sampled_1 = {}, rho_sampled = {}, h_design = {} s\n\
         - lv-reference design_box: kp = {}, kd = {}, kappa_sampled_1 = {} ({}), rho = {}\n\n## Runs (through the \
         FMUs)\n",
        c.delta_max_deg,
        c.theta_err_max_deg,
        c.q0_max,
        c.seed,
        text(&g["mode"]),
        text(&g["gain_set"]),
        text(&g["why"]),
        f["kp"],
        f["kd"],
        f["kappa_sampled_1"],
        f["rho_sampled"],
        f["h_design"],
        rd["kp"],
        rd["kd"],
        rd["kappa_sampled_1"],
        text(&rd["limited_by"]),
        rd["rho"]
    );
    table(
        &mut s,
        &["command", "samples converged", "Wilson 95 % lower", "corners converged", "max abs Δ, deg"],
        c.commands.iter().map(|k| {
            vec![
                format!("{} ({} s)", k.name, k.t_end),
                format!("{}/{}", k.samples_converged, k.samples),
                format!("{:.5}", k.wilson95_lower),
                format!("{}/{}", k.corners_converged, k.corners),
                format!("{:.4}", k.max_abs_delta_deg),
            ]
        }),
    );
    let _ = writeln!(
        s,
        "\nAll runs: {}/{} converged, max |Δ| = {:.4} deg against Δ̄ = {:.4} deg.\n\n## Worst points (FMU, and the \
         reference engine re-run there)\n",
        c.converged, c.runs, c.max_abs_delta_deg, c.delta_max_deg
    );
    let value = |k: usize, r: &Row| {
        if k == 0 {
            format!("{:.4} s", r.metric(k))
        } else {
            format!("{:.4} deg", r.metric(k).to_degrees())
        }
    };
    table(
        &mut s,
        &["command", "metric", "source", "where", "FMU", "reference"],
        c.commands.iter().flat_map(|k| {
            k.worst.iter().enumerate().map(move |(i, w)| {
                vec![
                    k.name.to_string(),
                    w.metric.to_string(),
                    format!("{:?}", w.source),
                    params(&w.fmu),
                    value(i, &w.fmu),
                    value(i, &w.reference),
                ]
            })
        }),
    );
    let rows: Vec<(&str, &Value)> = c.commands.iter().map(|k| (k.name, &k.rows)).collect();
    super::report_gnc::gnc_sections(&mut s, &rows, &c.margins, &c.lemma, &c.g_profile);
    let t = |k: &str| c.timing[k].as_f64().unwrap_or(f64::NAN);
    let _ = writeln!(
        s,
        "\nFigures: `figures/max_abs_delta.png`, `figures/settling_time.png`, `figures/nichols.png`, \
         `figures/worst_<command>_<row>.png`. Rows: `runs.csv`, `activity.csv`. Time: {:.1} s wall \
         ({:.1} s the runs, {:.1} s the searches and re-runs) on {} threads, {:.1} ms per run.",
        t("wall_s"),
        t("wall_runs_s"),
        t("wall_search_s"),
        c.timing["threads"],
        1e3 * t("per_run_s")
    );
    if let Some(p) = &c.proof {
        super::prove::markdown(&mut s, p);
    }
    s
}
