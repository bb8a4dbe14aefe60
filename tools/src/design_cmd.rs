//! `lvfmu design`.

use serde_json::{json, Value};

use lv_reference::case_study::{Gains, SAMPLED_DESIGN_MARGIN, SAMPLED_DESIGN_STEP};
use lv_reference::design::backstepping::{departures, KappaDesign, Variant, KAPPA_PRINTED};
use lv_reference::design::pd::PdSpecs;
use lv_reference::design::sampled::{design_sampled, design_scheduled};
use lv_reference::design::verify::{verify, Obligation};
use lv_reference::design::{design_box, BoxDesign, DesignBox, DEFAULT_SET_REASON};
use lv_reference::params::{UncertaintyBox, G_PRINTED};
use lv_reference::proof::kappa::{prove_eq43, Eq43Proof};
use lv_reference::proof::obligations::prove_obligations;
use lv_reference::proof::schur::{Limits as ProofLimits, Verdict as ProofVerdict};
use lv_reference::proof::search::{ObligationDomain, ObligationProof};

/// Samples of the proof check `lvfmu design` always runs on the chosen variant.
pub const DEFAULT_CHECK_SAMPLES: usize = 20_000;

fn ratios(k: &[f64; 10]) -> Vec<f64> {
    k.iter().zip(KAPPA_PRINTED).map(|(a, b)| a / b).collect()
}

/// What `lvfmu design` is asked for.
#[derive(Debug, Clone, Copy)]
pub struct DesignRequest {
    pub json: bool,
    pub variant: Variant,
    /// `--verify N`: every variant, N samples.
    pub verify: Option<usize>,
    pub seed: u64,
    /// `--box`: the user's box (None: the case study's, rounded as section 5).
    pub design_box: Option<DesignBox>,
    /// `--step` (with --box; default 0.01 s).
    pub step: Option<f64>,
}

/// The κ synthesis, its departures and the proof check, as JSON.
fn kappa_json(k: &KappaDesign, check: &[Obligation], with_ratios: bool) -> Value {
    let deps: Vec<_> = departures().into_iter().filter(|d| d.variant == k.variant).collect();
    let mut v = json!({
        "variant": k.variant.name(),
        "kappa": k.kappa,
        "inputs": k.inputs,
        "appendix_a": k.appendix_a,
        "appendix_b": k.appendix_b,
        "appendix_c": k.appendix_c,
        "section_4_3": k.section_4_3,
        "appendix_d": k.appendix_d,
        "departures": deps,
        "proof_check": obligations_json(check),
        "proof_violated": violated(check),
    });
    if with_ratios {
        v["kappa_printed"] = json!(KAPPA_PRINTED);
        v["ratio_to_printed"] = json!(ratios(&k.kappa));
    }
    v
}

/// The labels of the violated obligations.
fn violated(obs: &[Obligation]) -> Vec<&'static str> {
    obs.iter().filter(|o| o.violations > 0).map(|o| o.equation).collect()
}

/// The JSON document of `lvfmu design --json` (the case study's box).
pub fn design_json(variant: Variant, seed: u64) -> Value {
    let g = Gains::case_study(variant);
    let gx = UncertaintyBox::case_study().g_exact();
    let specs = PdSpecs::case_study();
    let others: Vec<Value> = Variant::ALL
        .iter()
        .map(|v| {
            let k = Gains::case_study(*v).kappa;
            json!({"variant": v.name(), "kappa": k.kappa, "ratio_to_printed": ratios(&k.kappa)})
        })
        .collect();
    let check = verify(&g.kappa, DEFAULT_CHECK_SAMPLES, seed);
    let mut bs = kappa_json(&g.kappa, &check, true);
    bs["all_departures"] = json!(departures());
    bs["all_variants"] = json!(others);
    json!({
        "pd": {
            "kp": g.pd.kp,
            "kd": g.pd.kd,
            "kp_exact": g.pd_exact.kp,
            "kd_exact": g.pd_exact.kd,
            "zeta_min": specs.zeta_min,
            "omega_min": specs.omega_min,
            "g_min": gx.lo,
            "g_max": gx.hi,
            "g_min_printed": G_PRINTED.lo,
            "g_max_printed": G_PRINTED.hi,
            "equation": "Eq 59: kp = omega_min^2/G_min, kd = 2 zeta_min omega_min/G_min (rounded to 2 decimals as in section 5.1)",
        },
        "backstepping": bs,
        "backstepping_sampled": {
            "h_10ms": g.sampled,
            "h_1ms": design_sampled(g.pd.kp, g.pd.kd, g.kappa.inputs.g, g.kappa.inputs.tau_a, 0.001, SAMPLED_DESIGN_MARGIN),
        },
        // lv_backstepping's gain_set = 2: Δc = −κ1·(Δ − v*(z)), safe from any attitude error.
        "backstepping_scheduled": {
            "h_10ms": g.scheduled,
            "h_1ms": design_scheduled(g.pd.kp, g.pd.kd, g.kappa.inputs.g, g.kappa.inputs.tau_a, 0.001, SAMPLED_DESIGN_MARGIN),
        },
        // lv_backstepping's gain_set = 3, its default: the lag-aware braking set.
        "backstepping_braking": {
            "h_10ms": g.braking,
            "margins_10ms": margins_json(&g.braking),
        },
        "adaptive_pd": {
            "zeta_m": g.adaptive.zeta_m,
            "omega_m": g.adaptive.omega_m,
            "gamma_l": g.adaptive.gamma_l,
            "g0": g.adaptive.g0,
            "P": [[g.adaptive.p()[(0, 0)], g.adaptive.p()[(0, 1)]], [g.adaptive.p()[(1, 0)], g.adaptive.p()[(1, 1)]]],
            "Ka0": g.adaptive.initial_gains().0,
            "La0": g.adaptive.initial_gains().1,
        }
    })
}

/// The JSON document of `lvfmu design --box ... --json`.
pub fn box_json(d: &BoxDesign, check: &[Obligation]) -> Value {
    json!({
        "box": d.design_box,
        "step": d.h,
        "pd": {
            "kp": d.pd.kp,
            "kd": d.pd.kd,
            "zeta_min": d.design_box.specs.zeta_min,
            "omega_min": d.design_box.specs.omega_min,
            "g_min": d.design_box.g.lo,
            "g_max": d.design_box.g.hi,
            "equation": "Eq 59: kp = omega_min^2/G_min, kd = 2 zeta_min omega_min/G_min (not rounded)",
        },
        "backstepping": kappa_json(&d.kappa, check, false),
        "backstepping_sampled": d.sampled,
        "backstepping_scheduled": d.scheduled,
        // lv_backstepping's gain_set = 3 on the same box and step: its default, certified here.
        "backstepping_braking": d.braking,
        "braking_margins": margins_json(&d.braking),
        "default_gain_set": {"gain_set": 3, "why": DEFAULT_SET_REASON},
        "certificate": d.check,
    })
}

/// The worst margins of the braking set `s` over its box (lv-reference design::margins on a
/// 5 × 5 grid, Δc in its step and one step late).
fn margins_json(s: &lv_reference::design::sampled::SampledDesign) -> Value {
    use lv_reference::design::braking::linear_gains;
    use lv_reference::design::margins::margins;
    let k = linear_gains(s.kp, s.kd, s.kappa_1);
    let mut out = serde_json::Map::new();
    for late in [false, true] {
        let mut worst: Option<lv_reference::design::margins::LoopMargins> = None;
        let (mut gm, mut pm, mut dm) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
        for i in 0..5 {
            for j in 0..5 {
                let g = s.g.lerp(i as f64 / 4.0);
                let t = s.tau_a.lo * (s.tau_a.hi / s.tau_a.lo).powf(j as f64 / 4.0);
                let m = margins(g, t, s.h, k, late);
                gm = gm.min(m.gain_margin_db());
                dm = dm.min(m.delay_margin_steps);
                if m.phase_margin_deg < pm {
                    pm = m.phase_margin_deg;
                    worst = Some(m);
                }
            }
        }
        out.insert(
            (if late { "one_step_late" } else { "in_step" }).to_string(),
            json!({"gain_margin_db": gm, "phase_margin_deg": pm, "delay_margin_steps": dm, "worst_phase_point": worst}),
        );
    }
    Value::Object(out)
}

fn obligations_json(obs: &[Obligation]) -> Value {
    Value::Array(
        obs.iter()
            .map(|o| {
                let pt: serde_json::Map<String, Value> = o.worst_point.iter().map(|(k, v)| (k.to_string(), json!(v))).collect();
                json!({"equation": o.equation, "statement": o.statement, "samples": o.samples, "violations": o.violations,
                       "worst_margin": o.worst_margin, "worst_point": pt})
            })
            .collect(),
    )
}

/// One line on the proof check of a design.
fn proof_line(variant: Variant, obs: &[Obligation]) -> String {
    let bad: Vec<String> = obs
        .iter()
        .filter(|o| o.violations > 0)
        .map(|o| {
            format!("{} ({}/{} samples, worst margin {:+.2e})", o.equation, o.violations, o.samples, o.worst_margin)
        })
        .collect();
    let n = obs.first().map_or(0, |o| o.samples);
    if bad.is_empty() {
        format!("Proof obligations of `{}` ({n} samples): all hold", variant.name())
    } else {
        format!(
            "Proof obligations of `{}` ({n} samples): VIOLATED {} — these κ do not carry the paper's proof",
            variant.name(),
            bad.join(", ")
        )
    }
}

/// Eq 43 over the whole half-line ‖z‖ ≥ 0 in intervals ([`lv_reference::proof::kappa`]).
fn eq43_proof(k: &KappaDesign) -> Eq43Proof {
    prove_eq43(k, &ProofLimits::default())
}

/// The line of [`eq43_proof`] under a reading's sampled obligations.
fn eq43_line(k: &KappaDesign) -> String {
    let p = eq43_proof(k);
    match (p.verdict, p.counterexample_r) {
        (ProofVerdict::Proved, _) => format!(
            "  Eq 43  PROVED for every ‖z‖ >= 0 in intervals ({} sub-intervals, {:.3} ms; the reduced polynomial >= {:.3e})",
            p.sub_intervals,
            p.wall_s * 1e3,
            p.worst_lower
        ),
        (ProofVerdict::Counterexample, Some(r)) => format!(
            "  Eq 43  FALSE, proved in intervals at ‖z‖ = {r:.6e} (reduced polynomial <= {:.3e}; margin there {:+.3e})",
            p.counterexample_p_hi.unwrap_or(f64::NAN),
            p.counterexample_margin.unwrap_or(f64::NAN)
        ),
        _ => "  Eq 43  undecided in intervals (a constant of the reduction has the wrong sign, or the limits)".into(),
    }
}

/// Every other obligation proved in intervals on its stated domain
/// ([`lv_reference::proof::obligations`]).
fn obligation_proofs(k: &KappaDesign) -> Vec<ObligationProof> {
    prove_obligations(k, &ObligationDomain::default(), &ProofLimits::default())
}

/// The lines of [`obligation_proofs`], one per obligation.
fn obligation_proof_lines(proofs: &[ObligationProof]) -> Vec<String> {
    proofs
        .iter()
        .map(|p| match (p.verdict, &p.counterexample) {
            (ProofVerdict::Proved, _) => format!(
                "  {:<6} PROVED in intervals on {} ({} sub-boxes, {:.2} s; relative margin >= {:.3e})",
                p.equation, p.domain, p.sub_boxes, p.wall_s, p.worst_relative_margin
            ),
            (ProofVerdict::Counterexample, Some(pt)) => {
                let pt: Vec<String> = pt.iter().map(|(k, x)| format!("{k}={x:.6e}")).collect();
                format!(
                    "  {:<6} FALSE, proved in intervals at {} (rhs - lhs <= {:.3e})",
                    p.equation,
                    pt.join(" "),
                    p.counterexample_hi.unwrap_or(f64::NAN)
                )
            }
            _ => format!("  {:<6} undecided in intervals on {} ({} sub-boxes)", p.equation, p.domain, p.sub_boxes),
        })
        .collect()
}

/// The obligation proofs of several designs, one thread each (each proof is single-threaded).
fn obligation_proofs_of(designs: &[(Variant, KappaDesign)]) -> Vec<(Variant, Vec<ObligationProof>)> {
    std::thread::scope(|s| {
        let handles: Vec<_> = designs.iter().map(|(v, k)| (*v, s.spawn(move || obligation_proofs(k)))).collect();
        // A proof thread that panicked (none should: the proofs have no unwrap) gives an
        // Undecided row per obligation that says so, never a silently missing reading.
        handles
            .into_iter()
            .map(|(v, h)| {
                let proofs = h.join().unwrap_or_else(|_| {
                    lv_reference::proof::obligations::OBLIGATIONS
                        .iter()
                        .map(|e| ObligationProof {
                            equation: "internal error",
                            statement: e,
                            domain: "the proof thread panicked".into(),
                            verdict: ProofVerdict::Undecided,
                            sub_boxes: 0,
                            worst_relative_margin: f64::NAN,
                            counterexample: None,
                            counterexample_hi: None,
                            wall_s: 0.0,
                        })
                        .collect()
                });
                (v, proofs)
            })
            .collect()
    })
}

fn print_obligations(v: Variant, obs: &[Obligation]) {
    println!("Proof obligations, variant `{}`:", v.name());
    for o in obs {
        let pt: Vec<String> = o.worst_point.iter().map(|(k, x)| format!("{k}={x:.4e}")).collect();
        println!(
            "  {:<6} {:<45} {:>7} samples {:>7} violations  worst margin {:+.3e} at {}",
            o.equation,
            o.statement,
            o.samples,
            o.violations,
            o.worst_margin,
            pt.join(" ")
        );
    }
}

fn print_departures(variant: Variant) {
    for d in departures().into_iter().filter(|d| d.variant == variant) {
        println!("  departure {}: printed `{}` -> used `{}`", d.equation, d.printed, d.used);
    }
}

/// `lvfmu design`: prints the gains, the proof check of the chosen variant (and with --verify
/// every variant's obligations in full).
pub fn design(r: DesignRequest) -> anyhow::Result<()> {
    match r.design_box {
        Some(bx) => design_on_box(&r, &bx),
        None => {
            anyhow::ensure!(
                r.step.is_none(),
                "--step needs --box (the case study's sampled sets are at 10 ms and 1 ms)"
            );
            design_case_study(&r)
        }
    }
}

fn design_case_study(r: &DesignRequest) -> anyhow::Result<()> {
    let variant = r.variant;
    let mut doc = design_json(variant, r.seed);
    let mut verified = Vec::new();
    let mut proofs = Vec::new();
    if let Some(n) = r.verify {
        for v in Variant::ALL {
            let g = Gains::case_study(v);
            verified.push((v, verify(&g.kappa, n, r.seed)));
        }
        let m: serde_json::Map<String, Value> =
            verified.iter().map(|(v, o)| (v.name().to_string(), obligations_json(o))).collect();
        doc["verify"] = Value::Object(m);
        let proved: serde_json::Map<String, Value> = Variant::ALL
            .iter()
            .map(|v| (v.name().to_string(), json!(eq43_proof(&Gains::case_study(*v).kappa))))
            .collect();
        doc["eq43_proof"] = Value::Object(proved);
        let designs: Vec<(Variant, KappaDesign)> =
            Variant::ALL.iter().map(|v| (*v, Gains::case_study(*v).kappa)).collect();
        proofs = obligation_proofs_of(&designs);
        let m: serde_json::Map<String, Value> = proofs.iter().map(|(v, p)| (v.name().to_string(), json!(p))).collect();
        doc["obligation_proofs"] = Value::Object(m);
    }
    if r.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    let g = Gains::case_study(variant);
    println!(
        "PD (Eq 59): kp = {:.6} -> {}, kd = {:.6} -> {}  (G in [{:.5}, {:.5}], printed [{}, {}])",
        g.pd_exact.kp,
        g.pd.kp,
        g.pd_exact.kd,
        g.pd.kd,
        g.pd_exact.g_min,
        UncertaintyBox::case_study().g_exact().hi,
        G_PRINTED.lo,
        G_PRINTED.hi
    );
    println!("Backstepping κ (variant `{}`):", variant.name());
    for (i, (k, p)) in g.kappa.kappa.iter().zip(KAPPA_PRINTED).enumerate() {
        println!("  κ{:<2} = {:.4e}   paper {:.2e}   ratio {:.4}", i + 1, k, p, k / p);
    }
    print_departures(variant);
    let check = verify(&g.kappa, DEFAULT_CHECK_SAMPLES, r.seed);
    println!("{}", proof_line(variant, &check));
    println!("Other readings (κ / printed; proof obligations violated):");
    for v in Variant::ALL.into_iter().filter(|v| *v != variant) {
        let k = Gains::case_study(v).kappa;
        let rs: Vec<String> = ratios(&k.kappa).iter().map(|x| format!("{x:.4}")).collect();
        let bad = violated(&verify(&k, DEFAULT_CHECK_SAMPLES, r.seed));
        let bad = if bad.is_empty() { "none".to_string() } else { bad.join(", ") };
        println!("  {:<18} {}   violated: {bad}", v.name(), rs.join(" "));
    }
    let sets = [
        ("Sampled-loop set", g.sampled.kappa_1),
        ("Scheduled sampled set, gain_set = 2, Δc = −κ1·(Δ − v*(z))", g.scheduled.kappa_1),
        ("Lag-aware braking set, gain_set = 3, Δc = sat(v*_b − κ1·(Δ − v*_b)) (the default)", g.braking.kappa_1),
    ];
    for (label, k1) in sets {
        println!("{label} (h = {SAMPLED_DESIGN_STEP} s): κ1 = {k1:.6}");
    }
    println!("Default gain set: {DEFAULT_SET_REASON}.");
    for (v, obs) in &verified {
        print_obligations(*v, obs);
        println!("{}", eq43_line(&Gains::case_study(*v).kappa));
        if let Some((_, p)) = proofs.iter().find(|(pv, _)| pv == v) {
            obligation_proof_lines(p).iter().for_each(|l| println!("{l}"));
        }
    }
    Ok(())
}

fn design_on_box(r: &DesignRequest, bx: &DesignBox) -> anyhow::Result<()> {
    let h = r.step.unwrap_or(SAMPLED_DESIGN_STEP);
    let d = design_box(bx, h, r.variant)?;
    let check = verify(&d.kappa, DEFAULT_CHECK_SAMPLES, r.seed);
    let mut doc = box_json(&d, &check);
    let mut verified = Vec::new();
    let mut designs = Vec::new();
    let mut proofs = Vec::new();
    if let Some(n) = r.verify {
        for v in Variant::ALL {
            // A reading whose κ overflow on this box has nothing to verify (listed above).
            if let Ok(dv) = design_box(bx, h, v) {
                verified.push((v, verify(&dv.kappa, n, r.seed)));
                designs.push((v, dv.kappa));
            }
        }
        let m: serde_json::Map<String, Value> =
            verified.iter().map(|(v, o)| (v.name().to_string(), obligations_json(o))).collect();
        doc["verify"] = Value::Object(m);
        let m: serde_json::Map<String, Value> =
            designs.iter().map(|(v, k)| (v.name().to_string(), json!(eq43_proof(k)))).collect();
        doc["eq43_proof"] = Value::Object(m);
        proofs = obligation_proofs_of(&designs);
        let m: serde_json::Map<String, Value> = proofs.iter().map(|(v, p)| (v.name().to_string(), json!(p))).collect();
        doc["obligation_proofs"] = Value::Object(m);
    }
    if r.json {
        println!("{}", serde_json::to_string_pretty(&doc)?);
        return Ok(());
    }
    println!(
        "Box: G in [{}, {}] s^-2, tau_a in [{}, {}] s, delta_max = {} rad, zeta_min = {}, omega_min = {} rad/s, step {} s",
        bx.g.lo, bx.g.hi, bx.tau_a.lo, bx.tau_a.hi, bx.delta_max, bx.specs.zeta_min, bx.specs.omega_min, h
    );
    println!("PD (Eq 59 on G_min, not rounded): kp = {:.6}, kd = {:.6}", d.pd.kp, d.pd.kd);
    println!("Backstepping κ (variant `{}`, Appendices A-D on the box):", r.variant.name());
    for (i, k) in d.kappa.kappa.iter().enumerate() {
        println!("  κ{:<2} = {:.4e}", i + 1, k);
    }
    print_departures(r.variant);
    println!("{}", proof_line(r.variant, &check));
    println!("Other readings on this box (κ1, κ10; proof obligations violated):");
    for v in Variant::ALL.into_iter().filter(|v| *v != r.variant) {
        let k = match design_box(bx, h, v) {
            Ok(d) => d.kappa,
            Err(e) => {
                println!("  {:<18} {e}", v.name());
                continue;
            }
        };
        let bad = violated(&verify(&k, DEFAULT_CHECK_SAMPLES, r.seed));
        let bad = if bad.is_empty() { "none".to_string() } else { bad.join(", ") };
        println!("  {:<18} κ1 = {:.4e}  κ10 = {:.4e}   violated: {bad}", v.name(), k.kappa[0], k.kappa[9]);
    }
    println!("Sampled-loop set for the box and h = {h} s:");
    let sampled = serde_json::to_value(d.sampled)?;
    if let Value::Object(m) = sampled {
        for (k, v) in m {
            println!("  {k} = {v}");
        }
    }
    println!("Scheduled sampled set (gain_set = 2) for the box and h = {h} s:");
    if let Value::Object(m) = serde_json::to_value(d.scheduled)? {
        for (k, v) in m {
            println!("  {k} = {v}");
        }
    }
    println!("Lag-aware braking set (gain_set = 3, the default) for the box and h = {h} s:");
    if let Value::Object(m) = serde_json::to_value(d.braking)? {
        for (k, v) in m {
            println!("  {k} = {v}");
        }
    }
    println!("  margins = {}", margins_json(&d.braking));
    println!("Default gain set: {DEFAULT_SET_REASON}.");
    println!("Step rule (lv-reference design::held_check) at h = {h} s: {}", d.check.describe());
    for ((v, obs), (_, k)) in verified.iter().zip(&designs) {
        print_obligations(*v, obs);
        println!("{}", eq43_line(k));
        if let Some((_, p)) = proofs.iter().find(|(pv, _)| pv == v) {
            obligation_proof_lines(p).iter().for_each(|l| println!("{l}"));
        }
    }
    Ok(())
}
