//! The parts of certificate.json and certificate.md that R5-R9 add ([`super::rows`]): per-command
//! summaries, the margins at the corners, the G(t) profile, their markdown sections.

use serde_json::{json, Value};
use std::fmt::Write as _;

use super::run::CommandResult;
use super::verdict::{table, worse};

/// The G(t) of the pitch-program runs (certificate.json's `g_profile`; [`super::fly`]).
pub const G_PROFILE: &str = "pitch program: G(t) = lc(t)·Tc/I(t) with lc(t) = 1 + s·8.70e-4·t m, I(t) = I0·(1 − \
     s·8.51e-4·t), I0 = Tc/G0 (Eq 56's relative rates scaled by s ≤ 1): G(0) = G0, the sampled G, rising monotonically \
     to min(2.94·G0, G_max) at 575 s (s = 1 where the box allows the case study's ratio 2.94); the regulation runs fly \
     the constant G0; the worst-case search flies each command's plant (the program's G(t) too)";

/// Max over finite-or-worse values.
fn max_of(v: impl Iterator<Item = f64>) -> f64 {
    v.map(worse).fold(0.0, f64::max)
}

/// R5-R7 and R9 summaries of one command.
pub(super) fn command_rows(c: &CommandResult) -> Value {
    let e = &c.extras;
    let late = || c.late_corners.iter().map(|f| &f.extra);
    let deg = f64::to_degrees;
    json!({
        "g_profile": c.g_profile,
        "tracking_allowance_deg": deg(c.tracking_allowance),
        "max_s0_deg": deg(max_of(e.iter().map(|x| x.s0))),
        "max_overshoot_beyond_s0_deg": deg(max_of(e.iter().map(|x| x.overshoot_beyond_s0))),
        "max_settling_s": max_of(e.iter().map(|x| x.settling)),
        "max_total_variation_deg": deg(max_of(e.iter().map(|x| x.total_variation))),
        "max_reversals": e.iter().map(|x| x.reversals).max(),
        "max_total_variation_settled_deg": deg(max_of(e.iter().map(|x| x.total_variation_settled))),
        "max_reversals_settled": e.iter().map(|x| x.reversals_settled).max(),
        "late_corners": {
            "converged": c.late_corners.iter().filter(|f| f.row.converged).count(),
            "of": c.late_corners.len(),
            "max_abs_delta_deg": deg(max_of(c.late_corners.iter().map(|f| f.row.max_abs_delta))),
            "max_settling_s": max_of(late().map(|x| x.settling)),
            "max_overshoot_beyond_s0_deg": deg(max_of(late().map(|x| x.overshoot_beyond_s0))),
            "max_total_variation_deg": deg(max_of(late().map(|x| x.total_variation))),
            "max_reversals": late().map(|x| x.reversals).max(),
        },
    })
}

pub(super) fn margins_json(m: &super::margins::MarginGrid, delta_max: f64) -> Value {
    use super::margins::worst_by;
    let g = |p: &lv_reference::design::margins::LoopMargins| p.gain_margin_db();
    let n = super::margins::GRID;
    let corner = [0, n - 1, n * (n - 1), n * n - 1];
    json!({
        "k": m.k,
        "grid": format!("{n} x {n}: G linear, tau_a geometric, ends included"),
        "corners": m.corners(),
        "corners_late": corner.iter().map(|&i| m.late[i]).collect::<Vec<_>>(),
        "worst_gain_margin": worst_by(&m.in_step, g),
        "worst_phase_margin": worst_by(&m.in_step, |p| p.phase_margin_deg),
        "worst_delay_margin": worst_by(&m.in_step, |p| p.delay_margin_steps),
        "worst_gain_margin_late": worst_by(&m.late, g),
        "worst_phase_margin_late": worst_by(&m.late, |p| p.phase_margin_deg),
        "tail_reversals": super::rows::tail_reversals(m, delta_max),
    })
}

/// The sections of R5-R9: per command, the margins at the corners, the lemma and the profile.
pub(super) fn gnc_sections(s: &mut String, rows: &[(&str, &Value)], margins: &Value, lemma: &str, g_profile: &str) {
    let f = |v: &Value| v.as_f64().map_or_else(|| "∞".to_string(), |x| format!("{x:.4}"));
    let _ = writeln!(s, "\n## Overshoot, settling, actuator activity (R5-R7, R9)\n");
    table(
        s,
        &[
            "command",
            "max s0, deg",
            "max overshoot − s0, deg",
            "max settling, s",
            "max TV, deg",
            "max reversals",
            "max TV settled, deg",
            "max reversals settled",
            "late corners: converged, max TV deg, max settling s",
        ],
        rows.iter().map(|&(name, r)| {
            let l = &r["late_corners"];
            vec![
                format!("{} ({})", name, if r["g_profile"] == true { "G(t)" } else { "constant G" }),
                f(&r["max_s0_deg"]),
                f(&r["max_overshoot_beyond_s0_deg"]),
                f(&r["max_settling_s"]),
                f(&r["max_total_variation_deg"]),
                r["max_reversals"].to_string(),
                f(&r["max_total_variation_settled_deg"]),
                r["max_reversals_settled"].to_string(),
                format!(
                    "{}/{}, {}, {}",
                    l["converged"],
                    l["of"],
                    f(&l["max_total_variation_deg"]),
                    f(&l["max_settling_s"])
                ),
            ]
        }),
    );
    let m = margins;
    let _ = writeln!(
        s,
        "\n## Margins of the held loop broken at Δc (R8)\n\nK = {} (Δc = −K·[Θ̃, Q, Δ] at the equilibrium); linear \
         tail: {} reversals. At the corners (Gauss-Seidel | one step late):\n",
        m["k"], m["tail_reversals"]
    );
    let late = m["corners_late"].as_array().cloned().unwrap_or_default();
    let corners = m["corners"].as_array().cloned().unwrap_or_default();
    table(
        s,
        &[
            "G, s⁻²",
            "τa, s",
            "gain margin up / down, dB",
            "phase margin, deg",
            "delay margin, steps",
            "spectral radius",
        ],
        corners.iter().zip(&late).map(|(p, q)| {
            let two = |k: &str| format!("{} | {}", f(&p[k]), f(&q[k]));
            vec![
                f(&p["g"]),
                f(&p["tau_a"]),
                format!(
                    "{} / {} | {} / {}",
                    f(&p["gain_margin_up_db"]),
                    f(&p["gain_margin_down_db"]),
                    f(&q["gain_margin_up_db"]),
                    f(&q["gain_margin_down_db"])
                ),
                two("phase_margin_deg"),
                two("delay_margin_steps"),
                two("spectral_radius"),
            ]
        }),
    );
    let _ = writeln!(s, "\n- R1, where it holds: {}\n- G(t): {}", lemma, g_profile);
}
