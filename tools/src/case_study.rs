//! `lvfmu case-study`: every scenario of section 5, CSVs, PNG figures, report.md, report.json.

use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use lv_reference::autopilot::{lyapunov_eq10, BacksteppingLaw};
use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::design::pd::{step_metrics, step_response};
use lv_reference::scenario::{self, AutopilotKind, Run};
use lv_reference::sim::{RunSummary, Trajectory};

use crate::plot::{self, Panel, Series, COMMAND};

/// A finished run.
pub struct Done {
    pub run: Run,
    pub traj: Trajectory,
    pub summary: RunSummary,
    pub seconds: f64,
}

/// Runs `runs` on up to two worker threads, printing progress to stderr.
fn run_all(figure: &str, runs: Vec<Run>, gains: &Gains, opts: &EngineOptions) -> Vec<Done> {
    let n = runs.len();
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<Done>>> = Mutex::new((0..n).map(|_| None).collect());
    let workers = std::thread::available_parallelism().map_or(1, |p| p.get()).clamp(1, 2);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n {
                    break;
                }
                let run = runs[i].clone();
                let t0 = Instant::now();
                let (traj, summary) = execute(&run, gains, opts);
                let seconds = t0.elapsed().as_secs_f64();
                let k = finished.fetch_add(1, Ordering::SeqCst) + 1;
                eprintln!(
                    "[{figure} {k}/{n}] {} {}: {} (tracking error {:.2e} deg, {:.2} s)",
                    run.id,
                    run.autopilot.name(),
                    if summary.converged { "converged" } else { "NOT converged" },
                    summary.tracking_error.to_degrees(),
                    seconds
                );
                if let Ok(mut o) = out.lock() {
                    o[i] = Some(Done { run, traj, summary, seconds });
                }
            });
        }
    });
    out.into_inner().unwrap_or_default().into_iter().flatten().collect()
}

fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x.to_degrees()).collect()
}

fn pairs(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    t.iter().copied().zip(y.iter().copied()).collect()
}

/// y of Eq 55 along a backstepping trajectory.
fn y_history(law: &BacksteppingLaw, traj: &Trajectory) -> Vec<f64> {
    traj.rows.iter().map(|r| law.y(r[1] - r[6], r[2], r[3])).collect()
}

/// Overshoot beyond the command during the initial capture (Θ0 = 0 < Θc): max(Θ − Θc) after the
/// first crossing, deg; and the time after which |Θ − Θc| stays below 0.5 deg.
fn transient(traj: &Trajectory) -> (f64, f64) {
    let mut crossed = false;
    let mut over: f64 = 0.0;
    let mut settle = 0.0;
    let sign0 = traj.rows.first().map_or(1.0, |r| (r[6] - r[1]).signum());
    for r in &traj.rows {
        let e = (r[1] - r[6]) * sign0; // positive beyond the command
        if e >= 0.0 {
            crossed = true;
        }
        if crossed {
            over = over.max(e);
        }
        if (r[1] - r[6]).abs() > 0.5f64.to_radians() {
            settle = r[0];
        }
    }
    (over.to_degrees(), settle)
}

fn write_csvs(dir: &Path, done: &[Done]) -> Result<(), String> {
    for d in done {
        let p = dir.join(format!("{}.csv", d.run.id));
        std::fs::write(&p, d.traj.to_csv()).map_err(|e| format!("cannot write {}: {e}", p.display()))?;
    }
    Ok(())
}

/// Θ (or Θ̃) and sat(Δ) panels for a set of runs.
fn draw_set(path: &Path, title: &str, done: &[Done], tracking: bool, x_max: f64) -> Result<(), String> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, d) in done.iter().enumerate() {
        let t = d.traj.time();
        let th = deg(&d.traj.column("theta"));
        let y: Vec<f64> = if tracking {
            th
        } else {
            th.iter().zip(deg(&d.traj.column("theta_c"))).map(|(a, b)| a - b).collect()
        };
        top.push(Series { points: pairs(&t, &y), color: plot::palette(i), dashed: false, label: None });
        bottom.push(Series {
            points: pairs(&t, &deg(&d.traj.column("delta_sat"))),
            color: plot::palette(i),
            dashed: false,
            label: None,
        });
    }
    if tracking {
        if let Some(d) = done.first() {
            let t = d.traj.time();
            top.push(Series { points: pairs(&t, &deg(&d.traj.column("theta_c"))), color: COMMAND, dashed: true, label: Some("theta_c".into()) });
        }
    }
    let y1 = if tracking { "theta (deg)" } else { "theta - theta_c (deg)" };
    plot::draw(path, title, "time (s)", x_max, &[
        Panel { y_label: y1.into(), series: top },
        Panel { y_label: "sat(delta) (deg)".into(), series: bottom },
    ])
}

/// Θ of two autopilots against Θc (Figs 8-10).
fn draw_compare(path: &Path, title: &str, done: &[Done]) -> Result<(), String> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    for (i, d) in done.iter().enumerate() {
        let t = d.traj.time();
        top.push(Series { points: pairs(&t, &deg(&d.traj.column("theta"))), color: plot::palette(i), dashed: false, label: Some(d.run.autopilot.name().into()) });
        bottom.push(Series { points: pairs(&t, &deg(&d.traj.column("delta_sat"))), color: plot::palette(i), dashed: false, label: Some(d.run.autopilot.name().into()) });
    }
    if let Some(d) = done.first() {
        let t = d.traj.time();
        top.push(Series { points: pairs(&t, &deg(&d.traj.column("theta_c"))), color: COMMAND, dashed: true, label: Some("theta_c".into()) });
    }
    let x_max = done.first().map_or(575.0, |d| d.run.t_end);
    plot::draw(path, title, "time (s)", x_max, &[
        Panel { y_label: "theta (deg)".into(), series: top },
        Panel { y_label: "sat(delta) (deg)".into(), series: bottom },
    ])
}

fn run_json(d: &Done) -> Value {
    let sample: serde_json::Map<String, Value> = d.run.sample.iter().map(|(k, v)| (k.to_string(), json!(v))).collect();
    let (over, settle) = transient(&d.traj);
    json!({
        "id": d.run.id,
        "autopilot": d.run.autopilot.name(),
        "sample": sample,
        "converged": d.summary.converged,
        "completed": d.summary.completed,
        "tracking_error_deg": d.summary.tracking_error.to_degrees(),
        "rate_error_deg_s": d.summary.rate_error.to_degrees(),
        "final_error_deg": d.summary.final_error.to_degrees(),
        "max_abs_delta_deg": d.summary.max_abs_delta.to_degrees(),
        "max_error_deg": d.summary.max_error.to_degrees(),
        "overshoot_deg": over,
        "settle_0p5deg_s": settle,
        "steps": d.traj.stats.accepted,
        "wall_s": d.seconds,
        "error": d.traj.error.as_ref().map(|e| e.to_string()),
    })
}

fn set_json(done: &[Done]) -> Value {
    let conv = done.iter().filter(|d| d.summary.converged).count();
    let maxd = done.iter().map(|d| d.summary.max_abs_delta).fold(0.0f64, f64::max);
    let track = done.iter().map(|d| d.summary.tracking_error).fold(0.0f64, f64::max);
    json!({
        "samples": done.len(),
        "converged": conv,
        "tracking_error_deg": track.to_degrees(),
        "max_abs_delta_deg": maxd.to_degrees(),
        "runs": done.iter().map(run_json).collect::<Vec<_>>(),
    })
}

fn fmt_bool(ok: bool) -> &'static str {
    if ok {
        "holds"
    } else {
        "**does not hold**"
    }
}

/// κ of every variant against the printed ones, and the proof obligations.
fn design_section() -> String {
    use lv_reference::design::backstepping::{departures, KAPPA_PRINTED};
    use lv_reference::design::verify::verify;
    let mut s = String::from("## Gains\n\n| variant | κ1 … κ10 / printed | proof obligations violated (20 000 samples) |\n|---|---|---|\n");
    for v in Variant::ALL {
        let g = Gains::case_study(v);
        let ratios: Vec<String> = g.kappa.kappa.iter().zip(KAPPA_PRINTED).map(|(k, p)| format!("{:.3}", k / p)).collect();
        let obs = verify(&g.kappa, 20_000, 1);
        let bad: Vec<String> = obs.iter().filter(|o| o.violations > 0)
            .map(|o| format!("{} ({} times, worst margin {:.1e})", o.equation, o.violations, o.worst_margin)).collect();
        s.push_str(&format!("| `{}` | {} | {} |\n", v.name(), ratios.join(" "), if bad.is_empty() { "none".to_string() } else { bad.join(", ") }));
    }
    s.push_str("\nDepartures from the printed text:\n\n");
    for d in departures() {
        s.push_str(&format!("- `{}`, {}: printed `{}` → used `{}` ({})\n", d.variant.name(), d.equation, d.printed, d.used, d.why));
    }
    s.push_str("\nThe issue's target (paper κ within 1 %) is **not met** beyond κ2: the Appendix B departure that \
reproduces the printed κ within 0.4 % was not identified (see README).\n");
    s
}

/// The case study.
pub fn run(out: &Path, samples: usize, seed: u64, variant: Variant, step: f64) -> Result<(), String> {
    let t_all = Instant::now();
    let csv_dir = out.join("csv");
    let fig_dir = out.join("figures");
    for d in [out, &csv_dir, &fig_dir] {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    let gains = Gains::case_study(variant);
    let law = gains.backstepping_law();
    let opts = EngineOptions { dt_out: step, ..EngineOptions::default() };
    let mut report = serde_json::Map::new();
    let mut md = String::new();
    md.push_str("# Case study (section 5) — reference engine\n\n");
    md.push_str(&format!(
        "Gains: kp = {}, kd = {} (Eq 59, rounded as in the paper); κ variant `{}`: κ1 = {:.3e} … κ10 = {:.3e}. \
         Samples per set: {samples}, seed {seed}. Convergence criterion: over the final window \
         (last 10 s of the 60 s constant-command runs; last 57.5 s of the 575 s pitch-program runs) \
         |Θ − Θc| and |Q − Θ̇c| stay below 1e-3 rad / 1e-3 rad/s (constant command) or 0.5 deg / 0.05 deg/s (pitch program; PD lags a ramp by (kd/kp)·Θ̇c ≤ 0.18 deg).\n\n",
        gains.pd.kp, gains.pd.kd, variant.name(), gains.kappa.kappa[0], gains.kappa.kappa[9]
    ));
    md.push_str(&design_section());
    md.push_str("\n## Figures\n\n| figure | paper's claim | measured | verdict |\n|---|---|---|---|\n");

    // Fig 2: step responses of Eq 58.
    let gs = scenario::fig2_samples(samples, seed);
    let metrics: Vec<_> = gs.iter().map(|g| step_metrics(*g, gains.pd.kp, gains.pd.kd)).collect();
    let mm = |f: fn(&lv_reference::design::pd::StepMetrics) -> f64| {
        let v: Vec<f64> = metrics.iter().map(f).collect();
        (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    };
    let (mp, ts, tr) = (mm(|m| m.overshoot_pct), mm(|m| m.settling_time), mm(|m| m.rise_time));
    let specs = mp.1 <= 2.0 && ts.1 <= 10.0 && tr.1 <= 5.0;
    report.insert("fig2".into(), json!({
        "samples": samples,
        "g": gs,
        "overshoot_pct": {"min": mp.0, "max": mp.1},
        "settling_time_s": {"min": ts.0, "max": ts.1},
        "rise_time_s": {"min": tr.0, "max": tr.1},
        "specs_met": specs,
    }));
    let paper_fig2 = mp.1 <= 0.2 && ts.0 >= 5.9 - 0.05 && ts.1 <= 8.1 + 0.05 && tr.0 >= 3.65 - 0.005 && tr.1 <= 4.46 + 0.005;
    md.push_str(&format!(
        "| Fig 2 | Mp ≤ 0.2 %, 5.9 ≤ ts ≤ 8.1 s, 3.65 ≤ tr ≤ 4.46 s (specs Mp ≤ 2 %, ts ≤ 10 s, tr ≤ 5 s) | Mp {:.2}–{:.2} %, ts {:.2}–{:.2} s, tr {:.2}–{:.2} s | specs {}; paper's ranges {} |\n",
        mp.0, mp.1, ts.0, ts.1, tr.0, tr.1, fmt_bool(specs), fmt_bool(paper_fig2)
    ));
    let mut series = Vec::new();
    for (i, g) in gs.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..=1600).map(|k| {
            let t = k as f64 * 0.01;
            (t, step_response(*g, gains.pd.kp, gains.pd.kd, t))
        }).collect();
        series.push(Series { points: pts, color: plot::palette(i), dashed: false, label: None });
    }
    plot::draw(&fig_dir.join("fig2.png"), "Fig 2: step response of Eq 58 for random G", "time (s)", 16.0,
        &[Panel { y_label: "theta/theta_c".into(), series }])?;

    // Figs 3-10.
    let mut total_runs = 0usize;
    let mut lyap_note = String::new();
    for fig in ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10"] {
        let runs = scenario::runs(fig, samples, seed).ok_or_else(|| format!("no scenario {fig}"))?;
        total_runs += runs.len();
        let done = run_all(fig, runs, &gains, &opts);
        write_csvs(&csv_dir, &done)?;
        let png = fig_dir.join(format!("{fig}.png"));
        let conv = done.iter().filter(|d| d.summary.converged).count();
        let n = done.len();
        match fig {
            "fig3" | "fig6" => {
                let title = if fig == "fig3" { "Fig 3: PD, constant G, no actuator (set I1)" } else { "Fig 6: backstepping, constant G, actuator (set I3)" };
                draw_set(&png, title, &done, false, scenario::T_REGULATION)?;
                let mut v = set_json(&done);
                if fig == "fig3" {
                    // Theorem 1 along the runs: V of Eq 10 never increases between output points.
                    let pd = gains.pd;
                    let mut rises = 0usize;
                    let mut worst: f64 = 0.0;
                    for d in &done {
                        let g = d.run.plant.g_of_t(0.0);
                        let dm = d.run.plant.vehicle.delta_max;
                        let vs: Vec<f64> = d.traj.rows.iter().map(|r| lyapunov_eq10(pd.kp, pd.kd, g, dm, r[1] - r[6], r[2])).collect();
                        for w in vs.windows(2) {
                            let rise = (w[1] - w[0]) / (1.0 + w[0]);
                            worst = worst.max(rise);
                            if rise > 1e-9 {
                                rises += 1;
                            }
                        }
                    }
                    v["lyapunov_eq10_increases"] = json!(rises);
                    v["lyapunov_eq10_worst_relative_rise"] = json!(worst);
                    lyap_note = format!("; V of Eq 10 increased at {rises} of the recorded steps (worst relative rise {worst:.1e})");
                }
                if fig == "fig6" {
                    let ymax = done.iter().map(|d| {
                        let ys = y_history(&law, &d.traj);
                        ys.last().copied().unwrap_or(f64::NAN).abs()
                    }).fold(0.0f64, f64::max);
                    v["final_abs_y_max"] = json!(ymax);
                    let vmax = done.iter().flat_map(|d| d.traj.rows.iter().map(|r| law.v_star(r[1] - r[6], r[2]).abs())).fold(0.0f64, f64::max);
                    v["max_abs_v_star_deg"] = json!(vmax.to_degrees());
                    let maxd = v["max_abs_delta_deg"].as_f64().unwrap_or(f64::NAN);
                    md.push_str(&format!("| Fig 6 | all 20 samples of I3 converge; Δ never reaches ±10 deg | {conv}/{n} converge; max |Δ| = {maxd:.3} deg; max |y(60 s)| = {ymax:.2e} | convergence {}; deflection bound {} |\n",
                        fmt_bool(conv == n), fmt_bool(maxd < 10.0)));
                } else {
                    md.push_str(&format!("| Fig 3 | all 20 samples of I1 converge (Theorem 1) | {conv}/{n} converge{lyap_note} | {} |\n", fmt_bool(conv == n)));
                }
                report.insert(fig.into(), v);
            }
            "fig4" | "fig7" => {
                let title = if fig == "fig4" { "Fig 4: PD, Eq 56 time variation, pitch program (set I2)" } else { "Fig 7: backstepping, Eq 56, pitch program (set I4)" };
                draw_set(&png, title, &done, true, 575.0)?;
                let v = set_json(&done);
                let maxd = v["max_abs_delta_deg"].as_f64().unwrap_or(f64::NAN);
                if fig == "fig7" {
                    md.push_str(&format!("| Fig 7 | all 20 samples of I4 track Θc; Δ never reaches ±10 deg | {conv}/{n} converge; max |Δ| = {maxd:.3} deg | convergence {}; deflection bound {} |\n",
                        fmt_bool(conv == n), fmt_bool(maxd < 10.0)));
                } else {
                    md.push_str(&format!("| Fig 4 | all 20 samples of I2 track Θc | {conv}/{n} converge | {} |\n", fmt_bool(conv == n)));
                }
                report.insert(fig.into(), v);
            }
            "fig5" => {
                draw_set(&png, "Fig 5: PD with actuator tau_a = 2.5 s", &done, true, 575.0)?;
                let mut v = set_json(&done);
                let boundary = gains.pd.kd / gains.pd.kp;
                v["linear_stability_boundary_tau_a_s"] = json!(boundary);
                v["diverged"] = json!(conv == 0);
                md.push_str(&format!("| Fig 5 | PD with τa = 2.5 s is unstable | {} ; linear boundary of PD + lag: τa < kd/kp = {boundary:.3} s (Routh, independent of G) | {} |\n",
                    if conv == 0 { "does not converge" } else { "converges" }, fmt_bool(conv == 0 && boundary < 2.5)));
                report.insert(fig.into(), v);
            }
            _ => {
                let title = match fig {
                    "fig8" => "Fig 8: PD vs adaptive PD, tau_a = 0",
                    "fig9" => "Fig 9: PD vs adaptive PD, tau_a = 0.3 s",
                    _ => "Fig 10: adaptive PD vs backstepping, tau_a = 2.5 s",
                };
                draw_compare(&png, title, &done)?;
                let mut obj = serde_json::Map::new();
                let mut cells = Vec::new();
                for d in &done {
                    let mut v = set_json(std::slice::from_ref(d));
                    let (over, settle) = transient(&d.traj);
                    v["overshoot_deg"] = json!(over);
                    v["settle_0p5deg_s"] = json!(settle);
                    cells.push((d.run.autopilot, d.summary, over, settle));
                    obj.insert(d.run.autopilot.json_key().into(), v);
                }
                let get = |k: AutopilotKind| cells.iter().find(|c| c.0 == k).copied();
                let line = cells.iter().map(|(k, s, o, st)| format!("{}: {}, overshoot {:.2} deg, within 0.5 deg after {:.1} s",
                    k.name(), if s.converged { "tracks" } else { "does not track" }, o, st)).collect::<Vec<_>>().join("; ");
                let (claim, ok) = match fig {
                    "fig8" => ("both track Θc; PD slightly better, no overshoot", match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
                        (Some(p), Some(a)) => p.1.converged && a.1.converged && p.2 <= a.2,
                        _ => false,
                    }),
                    "fig9" => ("adaptive PD's transient substantially worse than PD's", match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
                        (Some(p), Some(a)) => p.1.converged && (a.2 > 2.0 * p.2.max(0.1) || a.3 > 1.5 * p.3 || !a.1.converged),
                        _ => false,
                    }),
                    _ => ("adaptive PD unstable; backstepping tracks Θc", match (get(AutopilotKind::AdaptivePd), get(AutopilotKind::Backstepping)) {
                        (Some(a), Some(b)) => !a.1.converged && b.1.converged,
                        _ => false,
                    }),
                };
                md.push_str(&format!("| Fig {} | {claim} | {line} | {} |\n", &fig[3..], fmt_bool(ok)));
                report.insert(fig.into(), Value::Object(obj));
            }
        }
    }
    let wall = t_all.elapsed().as_secs_f64();
    report.insert("meta".into(), json!({
        "engine": "reference",
        "variant": variant.name(),
        "samples": samples,
        "seed": seed,
        "runs": total_runs,
        "wall_s": wall,
        "kp": gains.pd.kp,
        "kd": gains.pd.kd,
        "kappa": gains.kappa.kappa,
    }));
    md.push_str(&format!("\n{total_runs} closed-loop runs in {wall:.1} s. CSVs in `csv/`, figures in `figures/`.\n"));
    for fig in scenario::FIGURES {
        md.push_str(&format!("\n![{fig}](figures/{fig}.png)\n"));
    }
    let json_path = out.join("report.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&Value::Object(report)).map_err(|e| e.to_string())?)
        .map_err(|e| format!("cannot write {}: {e}", json_path.display()))?;
    std::fs::write(out.join("report.md"), md).map_err(|e| format!("cannot write report.md: {e}"))?;
    eprintln!("case study: {total_runs} runs in {wall:.1} s; report in {}", out.display());
    Ok(())
}
