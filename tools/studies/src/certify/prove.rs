//! `lvfmu certify --prove`: the certificate's `proof` section — statements proved over the
//! **continuum** of the box at the chosen step h with outward-rounded interval arithmetic and
//! branch-and-bound ([`lv_reference::proof`]), not sampled:
//!
//! - **P1** robust local stability: the held loop linearised at z = 0 (Δc = −K·x, K the flown
//!   law's linear feedback from the gains the FMU designed, [`super::margins::feedback`]) is
//!   Schur stable for every frozen (G, τa) of the box, Δc in its step and one step late, with a
//!   proven spectral-radius bound;
//! - **P1-tv** the same loop with G varying in time inside the box (|Ġ| ≤ one of [`g_rates`], τa
//!   constant): one common quadratic Lyapunov matrix P ([`lv_reference::proof::lyapunov`]);
//! - **P2** margins: gain ±6 dB (K scaled by every k ∈ [1/2, 2], in step and one step late),
//!   delay ≥ one step (the one-step-late loop of P1) and phase ≥ `--phase-margin-min`
//!   (zero exclusion on the unit circle, [`lv_reference::proof::phase`]);
//! - **P3** the deflection lemma: 0 ≤ e^(−h/τa) ≤ 1 over the τa box (so Δ_{k+1} is a convex
//!   combination of Δ_k and Δc and |Δ| ≤ Δ̄), with the hypothesis |Δc| ≤ Δ̄ by construction for
//!   the braking set only.
//!
//! Each property: proved / not proved, sub-boxes, the worst (decisive) enclosure, wall time, a
//! counterexample point where one is found. [`ProofSection::not_proved`] names what is not
//! proved (`lvfmu certify --prove` exits 3 then).

use anyhow::{anyhow, Result};
use serde::Serialize;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::time::Instant;

use lv_reference::case_study::GainSet;
use lv_reference::proof::interval::{next_down, next_up, Iv};
use lv_reference::proof::lemma::prove_deflection_lemma;
use lv_reference::proof::lyapunov::{prove_common_lyapunov, LyapunovProof};
use lv_reference::proof::margin::{prove_gain_margin, GainProof, GAIN_6DB};
use lv_reference::proof::phase::{prove_phase_margin, PhaseProof};
use lv_reference::proof::schur::{
    prove_radius_bound, prove_schur, Condition, Limits, LoopSpec, ParamBox, SchurProof, Verdict,
};
use lv_reference::scenario::AutopilotKind;

use super::margins::feedback;
use super::run::Plan;
use super::CertifyConfig;

/// One property of the proof section.
#[derive(Debug, Clone, Serialize)]
pub struct Property {
    /// `P1-in-step`, `P1-late`, `P2-gain-in-step`, `P2-gain-late`, `P2-delay`, `P2-phase`, `P3`.
    pub id: &'static str,
    pub text: String,
    /// `proved`, `counterexample`, `undecided` or `not attempted`.
    pub status: &'static str,
    pub proved: bool,
    /// Counts towards `--prove`'s exit status (false only for what is not implemented).
    pub in_verdict: bool,
    pub sub_boxes: Option<usize>,
    /// The proved condition closest to failing, and its enclosure over the worst sub-box.
    pub worst_enclosure: Option<String>,
    /// P1: the proven spectral-radius bound ρ(A) < bound, and the sampled worst (21 × 21 grid).
    pub radius_bound: Option<f64>,
    pub radius_sampled: Option<f64>,
    pub counterexample: Option<Value>,
    pub wall_s: f64,
    pub detail: String,
}

/// certificate.json's `proof`.
#[derive(Debug, Clone, Serialize)]
pub struct ProofSection {
    /// Every property in the verdict proved.
    pub proved: bool,
    /// The box proved over (G s⁻², τa s; the decimal ends widened by one ulp outwards) and h.
    pub g: [f64; 2],
    pub tau_a: [f64; 2],
    pub step: f64,
    /// The linear feedback K of the flown law at z = 0, and which law.
    pub k: [f64; 3],
    pub law: String,
    pub properties: Vec<Property>,
    /// What the proof does not cover.
    pub not_covered: Vec<&'static str>,
    pub wall_s: f64,
}

/// What no `--prove` property covers.
pub const NOT_COVERED: [&str; 2] = [
    "the nonlinear loop and its basin (P4): saturations, arcsin, the braking curve away from z = 0 — only the \
     linearisation at the equilibrium z = 0 is proved; reaching it from |Theta~0| <= theta_err_max rests on the \
     Monte Carlo, the corners and the search",
    "steps other than the chosen h: every statement is for this communication step only",
];

/// The |Ġ| P1-tv tries, largest first: the box's whole G range in 1 s, 10 s, 100 s (the largest
/// proved is reported; it must cover the pitch program's G(t), [`program_rate`]).
pub fn g_rates(g: &lv_reference::params::Interval) -> [f64; 3] {
    let r = (g.hi - g.lo).max(0.0);
    [r, r / 10.0, r / 100.0]
}

/// The largest |Ġ| of the pitch-program runs' G(t) ([`super::fly::program_plant`]) on this box.
pub fn program_rate(cfg: &CertifyConfig, plan: &Plan) -> Option<f64> {
    plan.commands
        .iter()
        .filter(|c| c.g_profile)
        .find_map(|c| c.fmu.space.as_ref().map(|s| crate::monte_carlo::program_rate_max(cfg.g, s.template.t_end)))
}

impl ProofSection {
    /// One line per property in the verdict that is not proved.
    pub fn not_proved(&self) -> Vec<String> {
        self.properties
            .iter()
            .filter(|p| p.in_verdict && !p.proved)
            .map(|p| {
                let at = p.counterexample.as_ref().map_or_else(String::new, |c| format!(", counterexample {c}"));
                format!("{} not proved ({}): {}{at}; {}", p.id, p.status, p.text, p.detail)
            })
            .collect()
    }
}

fn status(v: Verdict) -> &'static str {
    match v {
        Verdict::Proved => "proved",
        Verdict::Counterexample => "counterexample",
        Verdict::Undecided => "undecided",
    }
}

fn enclosure(c: Option<Condition>) -> Option<String> {
    c.map(|c| format!("{} in [{:e}, {:e}]", c.name, c.enclosure.lo, c.enclosure.hi))
}

impl Property {
    /// A property of the verdict from a branch-and-bound's outcome; the rest empty.
    fn of(id: &'static str, text: String, verdict: Verdict, sub_boxes: usize, wall_s: f64, detail: String) -> Self {
        Property {
            id,
            text,
            status: status(verdict),
            proved: verdict == Verdict::Proved,
            in_verdict: true,
            sub_boxes: Some(sub_boxes),
            worst_enclosure: None,
            radius_bound: None,
            radius_sampled: None,
            counterexample: None,
            wall_s,
            detail,
        }
    }
}

fn schur_property(id: &'static str, text: String, p: &SchurProof, bound: Option<f64>, sampled: f64) -> Property {
    let counterexample = p.counterexample.map(|c| {
        json!({ "g": c.g, "tau_a": c.tau_a, "condition": c.condition.name,
                "condition_hi": c.condition.enclosure.hi, "radius_fp": c.radius_fp })
    });
    let detail = match (p.verdict, bound) {
        (Verdict::Proved, Some(b)) => {
            format!("spectral radius < {b:.7} on the whole box (sampled worst {sampled:.7})")
        }
        (Verdict::Proved, None) => "Schur stable on the whole box".to_string(),
        (Verdict::Counterexample, _) => "a box point where the loop is proved not Schur stable".to_string(),
        (Verdict::Undecided, _) => format!("undecided within the limits at {:?}", p.undecided_box),
    };
    Property {
        worst_enclosure: enclosure(p.decisive()),
        radius_bound: bound,
        radius_sampled: Some(sampled),
        counterexample,
        ..Property::of(id, text, p.verdict, p.sub_boxes, p.wall_s, detail)
    }
}

fn gain_property(id: &'static str, text: String, p: &GainProof) -> Property {
    let detail = match p.verdict {
        Verdict::Proved => "Schur stable for every (G, tau_a, k) of the box x [1/2, 2]".to_string(),
        Verdict::Counterexample => "a point (G, tau_a, k) where the scaled loop is proved not Schur stable".into(),
        Verdict::Undecided => format!("undecided within the limits at {:?}", p.undecided_box),
    };
    Property {
        worst_enclosure: enclosure(p.decisive()),
        counterexample: p.counterexample.map(|c| json!(c)),
        ..Property::of(id, text, p.verdict, p.sub_boxes, p.wall_s, detail)
    }
}

fn lyapunov_property(id: &'static str, text: String, p: &LyapunovProof) -> Property {
    let detail = match p.verdict {
        Verdict::Proved => format!(
            "one P for the whole box: |x_k|_P <= gamma^k |x_0|_P with gamma < {:.9}, for every G(t) in the box \
                 with |dG/dt| <= {:.4} s^-3 (each leaf widened by {:.3e} in G) and tau_a constant; P = {:?}",
            p.gamma_hi, p.g_rate, p.widen, p.p
        ),
        _ => match p.failing_point {
            Some((g, t)) if !p.p.is_empty() => {
                format!("the candidate P found on the grid does not decrease at (G, tau_a) = ({g}, {t})")
            }
            _ => "no candidate P: the grid's semidefinite program has no strictly decreasing common P".into(),
        },
    };
    Property {
        worst_enclosure: (p.verdict == Verdict::Proved)
            .then(|| format!("smallest Cholesky pivot of γ²P − AᵀPA >= {:e}", p.worst_pivot)),
        ..Property::of(id, text, p.verdict, p.sub_boxes, p.wall_s, detail)
    }
}

fn phase_property(id: &'static str, text: String, p: &PhaseProof) -> Property {
    let detail = match p.verdict {
        _ if p.nominal.verdict != Verdict::Proved => format!(
            "the loop is not proved Schur stable at phi = 0 ({} in P1), so no phase lag is examined",
            status(p.nominal.verdict)
        ),
        Verdict::Proved => format!(
            "no root on the unit circle for any phase lag |phi| <= {} deg inserted at Δc, every frozen (G, tau_a) \
                 (stable at phi = 0: P1)",
            p.phase_deg
        ),
        Verdict::Counterexample => "a box point whose floating-point phase margin is below the threshold (not an \
                                        interval proof: |L| = 1 is an equality; no master can show a phase lag)"
            .into(),
        Verdict::Undecided => {
            format!("undecided within the limits (nominal loop: {:?}) at {:?}", p.nominal.verdict, p.undecided_box)
        }
    };
    Property {
        worst_enclosure: Some(format!(
            "{} sub-boxes of (G, tau_a, nu) excluded by |L| != 1, {} by the phase test",
            p.by_modulus, p.by_phase
        )),
        counterexample: p.counterexample.map(|c| json!(c)),
        ..Property::of(id, text, p.verdict, p.sub_boxes, p.wall_s, detail)
    }
}

/// The proof section for the flown law (the gains the FMU designed, `plan.fmu_design`).
pub fn prove(cfg: &CertifyConfig, req: &super::Limits, plan: &Plan) -> Result<ProofSection> {
    let t0 = Instant::now();
    let fd = &plan.fmu_design;
    let k = feedback(cfg.autopilot, plan.gain_set, fd.kp, fd.kd, fd.kappa_sampled_1)?;
    let braking = cfg.autopilot == AutopilotKind::Backstepping && plan.gain_set == GainSet::Braking;
    let law = match cfg.autopilot {
        AutopilotKind::Pd => "lv_pd: K = [kp, kd, 0]".to_string(),
        _ if braking => "braking set: K = [(1 + kappa_1) kp, (1 + kappa_1) kd, kappa_1] (linear_gains)".to_string(),
        _ => format!("{:?} set: K = kappa_1 [kp, kd, 1]", plan.gain_set),
    };
    let bx = ParamBox {
        g: Iv { lo: next_down(cfg.g.lo), hi: next_up(cfg.g.hi) },
        tau: Iv { lo: next_down(cfg.tau_a.lo), hi: next_up(cfg.tau_a.hi) },
    };
    let kiv = k.map(Iv::point);
    let h = cfg.step;
    let limits = Limits { max_boxes: 200_000, ..Limits::default() };
    let err = |e| anyhow!("--prove: {e}");
    let mut properties = Vec::new();
    let mut delay = None;
    for late in [false, true] {
        let spec = LoopSpec { k: kiv, h, late };
        let t1 = Instant::now();
        let first = prove_schur(&bx, &spec, 1.0, &limits).map_err(err)?;
        let (id, text) = if late {
            ("P1-late", "Schur stable, Δc one step late (4 x 4), every frozen (G, tau_a) of the box".to_string())
        } else {
            ("P1-in-step", "Schur stable, Δc in its step (3 x 3), every frozen (G, tau_a) of the box".to_string())
        };
        let mut p = if first.verdict == Verdict::Proved {
            let r = prove_radius_bound(&bx, &spec, &limits, 21, 10).map_err(err)?;
            let mut p = schur_property(id, text, &first, r.bound, r.sampled);
            if let Some(at) = &r.proof {
                p.worst_enclosure = enclosure(at.decisive()).map(|e| format!("{e} (at rho = {})", at.rho));
            }
            p
        } else {
            let mut p = schur_property(id, text, &first, None, f64::NAN);
            p.radius_sampled = None;
            p
        };
        p.wall_s = t1.elapsed().as_secs_f64();
        if late {
            delay = Some(p.clone());
        }
        properties.push(p);
    }
    let program = program_rate(cfg, plan).unwrap_or(0.0);
    for late in [false, true] {
        let spec = LoopSpec { k: kiv, h, late };
        let mut tried = Vec::new();
        for rate in g_rates(&cfg.g) {
            let l = prove_common_lyapunov(&bx, &spec, rate, &limits).map_err(err)?;
            let done = l.verdict == Verdict::Proved || rate < program;
            tried.push(l);
            if done {
                break;
            }
        }
        let (id, when) = if late { ("P1-tv-late", "one step late") } else { ("P1-tv-in-step", "in step") };
        let text = format!(
            "exponentially stable for time-varying G(t) in the box (one common Lyapunov P), Δc {when}, \
             covering the pitch program's |dG/dt| <= {program:.4} s^-3 (its largest on a 1001-point grid of G0)"
        );
        if let Some(last) = tried.last() {
            let mut p = lyapunov_property(id, text, last);
            if last.verdict == Verdict::Proved && last.g_rate < program {
                p.status = "undecided";
                p.proved = false;
                p.detail = format!("proved only up to |dG/dt| <= {:.4}, below the program's {program:.4}", last.g_rate);
            }
            if tried.len() > 1 {
                let not = tried[..tried.len() - 1].iter().map(|t| format!("{:.4}", t.g_rate)).collect::<Vec<_>>();
                p.detail = format!("{} (not proved at |dG/dt| <= {})", p.detail, not.join(", "));
            }
            p.wall_s = tried.iter().map(|t| t.wall_s).sum();
            properties.push(p);
        }
    }
    for late in [false, true] {
        let spec = LoopSpec { k: kiv, h, late };
        let g = prove_gain_margin(&bx, &spec, GAIN_6DB, &limits).map_err(err)?;
        let (id, when) = if late { ("P2-gain-late", "one step late") } else { ("P2-gain-in-step", "in step") };
        properties.push(gain_property(id, format!("gain margin >= 6 dB (K scaled by k in [1/2, 2]), Δc {when}"), &g));
    }
    if let Some(d) = delay {
        properties.push(Property {
            id: "P2-delay",
            text: "delay margin >= one step: the loop with Δc one step late is Schur stable (P1-late; delays of 0 \
                   and exactly one step, not the fractional delays in between)"
                .to_string(),
            detail: format!("= P1-late: {}", d.detail),
            ..d
        });
    }
    let pm = req.phase_margin_min_deg;
    if pm > 90.0 {
        return Err(anyhow!(
            "--prove: --phase-margin-min = {pm} deg is not supported by the phase proof (0 to 90 deg)"
        ));
    }
    for late in [false, true] {
        let spec = LoopSpec { k: kiv, h, late };
        let p = prove_phase_margin(&bx, &spec, pm, &limits).map_err(err)?;
        let (id, when) = if late { ("P2-phase-late", "one step late") } else { ("P2-phase-in-step", "in step") };
        properties.push(phase_property(id, format!("phase margin >= {pm} deg, Δc {when}"), &p));
    }
    let l = prove_deflection_lemma(bx.tau, h, cfg.delta_max).map_err(err)?;
    let hyp = if braking {
        "the hypothesis |Δc| <= Δ̄ holds by construction (the braking set's command is limited to ±Δ̄)"
    } else {
        "NOT proved: this law's command is not limited to ±Δ̄ by construction, so the hypothesis |Δc| <= Δ̄ rests on \
         the runs (R1's detail)"
    };
    properties.push(Property {
        id: "P3",
        text: "deflection lemma: a = exp(-h/tau_a) in [0, 1] over the tau_a box, so Δ_{k+1} = a Δ_k + (1 - a) Δc is a \
               convex combination and |Δ| <= Δ̄ (one step late: the plant holds an earlier command, also within Δ̄)"
            .to_string(),
        status: if l.proved && braking { "proved" } else { "not proved" },
        proved: l.proved && braking,
        in_verdict: true,
        sub_boxes: Some(1),
        worst_enclosure: Some(format!(
            "a in [{:.16}, {:.16}], within the step a(s) in [{:.16}, {}]; naive interval bound {:.6} deg vs Δ̄ {:.6} deg",
            l.a_lo,
            l.a_hi,
            l.a_within_lo,
            l.a_within_hi,
            l.naive_bound_rad.to_degrees(),
            l.bound_rad.to_degrees()
        )),
        radius_bound: None,
        radius_sampled: None,
        counterexample: None,
        wall_s: l.wall_s,
        detail: format!(
            "0 <= a <= 1 {}; {hyp}",
            if l.proved { "proved in intervals" } else { "NOT proved" }
        ),
    });
    Ok(ProofSection {
        proved: properties.iter().filter(|p| p.in_verdict).all(|p| p.proved),
        g: [bx.g.lo, bx.g.hi],
        tau_a: [bx.tau.lo, bx.tau.hi],
        step: h,
        k,
        law,
        properties,
        not_covered: NOT_COVERED.to_vec(),
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

/// certificate.md's "What is proved (`--prove`)" section.
pub fn markdown(s: &mut String, p: &ProofSection) {
    let _ = writeln!(
        s,
        "\n## What is proved (`--prove`)\n\n{} over the continuum of the box G in [{}, {}] s^-2, tau_a in [{}, {}] s \
         (every frozen (G, tau_a); the decimal ends one ulp outwards) at h = {} s, for the loop linearised at z = 0 \
         with {} = [{:.6}, {:.6}, {:.6}]: outward-rounded interval arithmetic and branch-and-bound \
         (lv_reference::proof). Wall time {:.2} s.\n",
        if p.proved { "**PROVED**" } else { "**NOT PROVED**" },
        p.g[0],
        p.g[1],
        p.tau_a[0],
        p.tau_a[1],
        p.step,
        p.law,
        p.k[0],
        p.k[1],
        p.k[2],
        p.wall_s
    );
    let _ = writeln!(s, "| property | status | sub-boxes | worst enclosure | wall | detail |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for q in &p.properties {
        let ce = q.counterexample.as_ref().map_or_else(String::new, |c| format!("; counterexample {c}"));
        let _ = writeln!(
            s,
            "| {} {} | {} | {} | {} | {:.3} s | {}{ce} |",
            q.id,
            q.text,
            q.status,
            q.sub_boxes.map_or_else(|| "-".to_string(), |n| n.to_string()),
            q.worst_enclosure.as_deref().unwrap_or("-"),
            q.wall_s,
            q.detail
        );
    }
    let _ = writeln!(s, "\nNot covered by the proof (statistical: the Monte Carlo, corners and search above):\n");
    for n in &p.not_covered {
        let _ = writeln!(s, "- {n}");
    }
}
