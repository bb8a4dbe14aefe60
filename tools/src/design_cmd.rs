//! `lvfmu design`.

use serde_json::{json, Value};

use lv_reference::case_study::{Gains, SAMPLED_DESIGN_MARGIN};
use lv_reference::design::backstepping::{departures, Variant, KAPPA_PRINTED};
use lv_reference::design::pd::PdSpecs;
use lv_reference::design::sampled::design_sampled;
use lv_reference::design::verify::{verify, Obligation};
use lv_reference::params::{UncertaintyBox, G_PRINTED};

fn ratios(k: &[f64; 10]) -> Vec<f64> {
    k.iter().zip(KAPPA_PRINTED).map(|(a, b)| a / b).collect()
}

/// The JSON document of `lvfmu design --json`.
pub fn design_json(variant: Variant) -> Value {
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
        "backstepping": {
            "variant": variant.name(),
            "kappa": g.kappa.kappa,
            "kappa_printed": KAPPA_PRINTED,
            "ratio_to_printed": ratios(&g.kappa.kappa),
            "inputs": g.kappa.inputs,
            "appendix_a": g.kappa.appendix_a,
            "appendix_b": g.kappa.appendix_b,
            "appendix_c": g.kappa.appendix_c,
            "section_4_3": g.kappa.section_4_3,
            "appendix_d": g.kappa.appendix_d,
            "departures": departures(),
            "all_variants": others,
        },
        "backstepping_sampled": {
            "h_10ms": design_sampled(g.pd.kp, g.pd.kd, g.kappa.inputs.g, g.kappa.inputs.tau_a, 0.01, SAMPLED_DESIGN_MARGIN),
            "h_1ms": design_sampled(g.pd.kp, g.pd.kd, g.kappa.inputs.g, g.kappa.inputs.tau_a, 0.001, SAMPLED_DESIGN_MARGIN),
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

/// `lvfmu design [--json] [--verify N]`: prints the gains (and the proof obligations).
pub fn design(json_out: bool, variant: Variant, verify_n: Option<usize>, seed: u64) -> anyhow::Result<()> {
    let mut doc = design_json(variant);
    let mut verified = Vec::new();
    if let Some(n) = verify_n {
        for v in Variant::ALL {
            let g = Gains::case_study(v);
            verified.push((v, verify(&g.kappa, n, seed)));
        }
        let m: serde_json::Map<String, Value> =
            verified.iter().map(|(v, o)| (v.name().to_string(), obligations_json(o))).collect();
        doc["verify"] = Value::Object(m);
    }
    if json_out {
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
    for d in departures() {
        println!("  departure [{}] {}: printed `{}` -> used `{}`", d.variant.name(), d.equation, d.printed, d.used);
    }
    for (v, obs) in &verified {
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
    Ok(())
}
