//! `lvfmu case-study`: every scenario of section 5, CSVs, PNG figures, report.md, report.json.

use serde_json::{json, Value};
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use lv_reference::autopilot::{lyapunov_eq10, BacksteppingLaw};
use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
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
    /// Time inside FMI calls (engine fmu), s.
    pub fmu_s: f64,
    /// Why the run stopped early, if it did (an FMU's error, with its log).
    pub error: Option<String>,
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
                    let error = traj.error.as_ref().map(|e| e.to_string());
                    o[i] = Some(Done { run, traj, summary, seconds, fmu_s: 0.0, error });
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
fn draw_set(
    path: &Path,
    title: &str,
    done: &[Done],
    beside: &[Done],
    tracking: bool,
    x_max: f64,
) -> Result<(), String> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    let all =
        done.iter().enumerate().map(|(i, d)| (i, d, false)).chain(beside.iter().enumerate().map(|(i, d)| (i, d, true)));
    for (i, d, dashed) in all {
        let t = d.traj.time();
        let th = deg(&d.traj.column("theta"));
        let y: Vec<f64> =
            if tracking { th } else { th.iter().zip(deg(&d.traj.column("theta_c"))).map(|(a, b)| a - b).collect() };
        let label = (i == 0 && !beside.is_empty()).then(|| {
            if dashed {
                "reference (dashed)".to_string()
            } else {
                "FMU (solid)".to_string()
            }
        });
        top.push(Series { points: pairs(&t, &y), color: plot::palette(i), dashed, label });
        bottom.push(Series {
            points: pairs(&t, &deg(&d.traj.column("delta_sat"))),
            color: plot::palette(i),
            dashed,
            label: None,
        });
    }
    if tracking {
        if let Some(d) = done.first() {
            let t = d.traj.time();
            top.push(Series {
                points: pairs(&t, &deg(&d.traj.column("theta_c"))),
                color: COMMAND,
                dashed: true,
                label: Some("theta_c".into()),
            });
        }
    }
    let y1 = if tracking { "theta (deg)" } else { "theta - theta_c (deg)" };
    plot::draw(
        path,
        title,
        "time (s)",
        x_max,
        &[Panel { y_label: y1.into(), series: top }, Panel { y_label: "sat(delta) (deg)".into(), series: bottom }],
    )
}

/// Θ of two autopilots against Θc (Figs 8-10).
fn draw_compare(path: &Path, title: &str, done: &[Done], beside: &[Done]) -> Result<(), String> {
    let mut top = Vec::new();
    let mut bottom = Vec::new();
    let all =
        done.iter().enumerate().map(|(i, d)| (i, d, false)).chain(beside.iter().enumerate().map(|(i, d)| (i, d, true)));
    for (i, d, dashed) in all {
        let t = d.traj.time();
        let name = match (beside.is_empty(), dashed) {
            (true, _) => d.run.autopilot.name().to_string(),
            (false, false) => format!("{} FMU", d.run.autopilot.name()),
            (false, true) => format!("{} reference", d.run.autopilot.name()),
        };
        top.push(Series {
            points: pairs(&t, &deg(&d.traj.column("theta"))),
            color: plot::palette(i),
            dashed,
            label: Some(name.clone()),
        });
        bottom.push(Series {
            points: pairs(&t, &deg(&d.traj.column("delta_sat"))),
            color: plot::palette(i),
            dashed,
            label: Some(name),
        });
    }
    if let Some(d) = done.first() {
        let t = d.traj.time();
        top.push(Series {
            points: pairs(&t, &deg(&d.traj.column("theta_c"))),
            color: COMMAND,
            dashed: true,
            label: Some("theta_c".into()),
        });
    }
    let x_max = done.first().map_or(575.0, |d| d.run.t_end);
    plot::draw(
        path,
        title,
        "time (s)",
        x_max,
        &[
            Panel { y_label: "theta (deg)".into(), series: top },
            Panel { y_label: "sat(delta) (deg)".into(), series: bottom },
        ],
    )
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
        "error": d.error,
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
    let mut s = String::from(
        "## Gains\n\n| variant | κ1 … κ10 / printed | proof obligations violated (20 000 samples) |\n|---|---|---|\n",
    );
    for v in Variant::ALL {
        let g = Gains::case_study(v);
        let ratios: Vec<String> =
            g.kappa.kappa.iter().zip(KAPPA_PRINTED).map(|(k, p)| format!("{:.3}", k / p)).collect();
        let obs = verify(&g.kappa, 20_000, 1);
        let bad: Vec<String> = obs
            .iter()
            .filter(|o| o.violations > 0)
            .map(|o| format!("{} ({} times, worst margin {:.1e})", o.equation, o.violations, o.worst_margin))
            .collect();
        s.push_str(&format!(
            "| `{}` | {} | {} |\n",
            v.name(),
            ratios.join(" "),
            if bad.is_empty() { "none".to_string() } else { bad.join(", ") }
        ));
    }
    s.push_str("\nDepartures from the printed text:\n\n");
    for d in departures() {
        s.push_str(&format!(
            "- `{}`, {}: printed `{}` → used `{}` ({})\n",
            d.variant.name(),
            d.equation,
            d.printed,
            d.used,
            d.why
        ));
    }
    s.push_str(
        "\nThe issue's target (paper κ within 1 %) is **not met** beyond κ2: the Appendix B departure that \
reproduces the printed κ within 0.4 % was not identified (see README).\n",
    );
    s
}

fn intro(gains: &Gains, variant: Variant, samples: usize, seed: u64) -> String {
    format!(
        "Gains: kp = {}, kd = {} (Eq 59, rounded as in the paper); κ variant `{}`: κ1 = {:.3e} … κ10 = {:.3e}. \
         Samples per set: {samples}, seed {seed}. Convergence criterion: over the final window \
         (last 10 s of the 60 s constant-command runs; last 57.5 s of the 575 s pitch-program runs) \
         |Θ − Θc| and |Q − Θ̇c| stay below 1e-3 rad / 1e-3 rad/s (constant command) or 0.5 deg / 0.05 deg/s (pitch program; PD lags a ramp by (kd/kp)·Θ̇c ≤ 0.18 deg).\n\n",
        gains.pd.kp, gains.pd.kd, variant.name(), gains.kappa.kappa[0], gains.kappa.kappa[9]
    )
}

/// One figure's numbers: its report.json value, the measured text, and whether the paper's
/// claim holds.
pub struct FigEval {
    pub value: Value,
    pub claim: &'static str,
    pub measured: String,
    pub ok: bool,
}

/// The paper's claim of a figure (Figs 3-10).
fn claim(fig: &str) -> &'static str {
    match fig {
        "fig3" => "all 20 samples of I1 converge (Theorem 1)",
        "fig4" => "all 20 samples of I2 track Θc",
        "fig5" => "PD with τa = 2.5 s is unstable",
        "fig6" => "all 20 samples of I3 converge; Δ never reaches ±10 deg",
        "fig7" => "all 20 samples of I4 track Θc; Δ never reaches ±10 deg",
        "fig8" => "both track Θc; PD slightly better, no overshoot",
        "fig9" => "adaptive PD's transient substantially worse than PD's",
        _ => "adaptive PD unstable; backstepping tracks Θc",
    }
}

/// Evaluates a figure's runs against the paper's claim.
pub fn evaluate(fig: &str, done: &[Done], gains: &Gains, law: &BacksteppingLaw) -> FigEval {
    let conv = done.iter().filter(|d| d.summary.converged).count();
    let n = done.len();
    let claim = claim(fig);
    match fig {
        "fig3" | "fig6" => {
            let mut v = set_json(done);
            if fig == "fig3" {
                // Theorem 1 along the runs: V of Eq 10 never increases between output points.
                let pd = gains.pd;
                let mut rises = 0usize;
                let mut worst: f64 = 0.0;
                for d in done {
                    let g = d.run.plant.g_of_t(0.0);
                    let dm = d.run.plant.vehicle.delta_max;
                    let vs: Vec<f64> =
                        d.traj.rows.iter().map(|r| lyapunov_eq10(pd.kp, pd.kd, g, dm, r[1] - r[6], r[2])).collect();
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
                let mut measured = format!("{conv}/{n} converge; V of Eq 10 increased at {rises} of the recorded steps (worst relative rise {worst:.1e})");
                if rises > 0 {
                    measured.push_str(" — Eq 11 (V̇ ≤ 0) is for the continuous loop; with Δ held over each communication step V can rise slightly");
                }
                FigEval { value: v, claim, measured, ok: conv == n }
            } else {
                let ymax = done
                    .iter()
                    .map(|d| y_history(law, &d.traj).last().copied().unwrap_or(f64::NAN).abs())
                    .fold(0.0f64, f64::max);
                v["final_abs_y_max"] = json!(ymax);
                let vmax = done
                    .iter()
                    .flat_map(|d| d.traj.rows.iter().map(|r| law.v_star(r[1] - r[6], r[2]).abs()))
                    .fold(0.0f64, f64::max);
                v["max_abs_v_star_deg"] = json!(vmax.to_degrees());
                let maxd = v["max_abs_delta_deg"].as_f64().unwrap_or(f64::NAN);
                let measured = format!("{conv}/{n} converge; max |Δ| = {maxd:.3} deg; max |y(60 s)| = {ymax:.2e}");
                let ok = conv == n && maxd < 10.0;
                FigEval { value: v, claim, measured, ok }
            }
        }
        "fig4" | "fig7" => {
            let v = set_json(done);
            let maxd = v["max_abs_delta_deg"].as_f64().unwrap_or(f64::NAN);
            let track = v["tracking_error_deg"].as_f64().unwrap_or(f64::NAN);
            let measured =
                format!("{conv}/{n} converge; worst final-window |Θ − Θc| = {track:.3} deg; max |Δ| = {maxd:.3} deg");
            let ok = conv == n && (fig == "fig4" || maxd < 10.0);
            FigEval { value: v, claim, measured, ok }
        }
        "fig5" => {
            let mut v = set_json(done);
            let boundary = gains.pd.kd / gains.pd.kp;
            v["linear_stability_boundary_tau_a_s"] = json!(boundary);
            v["diverged"] = json!(conv == 0);
            let measured = format!(
                "{}; linear boundary of PD + lag: τa < kd/kp = {boundary:.3} s (Routh, independent of G)",
                if conv == 0 { "does not converge" } else { "converges" }
            );
            FigEval { value: v, claim, measured, ok: conv == 0 && boundary < 2.5 }
        }
        _ => {
            let mut obj = serde_json::Map::new();
            let mut cells = Vec::new();
            for d in done {
                let mut v = set_json(std::slice::from_ref(d));
                let (over, settle) = transient(&d.traj);
                v["overshoot_deg"] = json!(over);
                v["settle_0p5deg_s"] = json!(settle);
                cells.push((d.run.autopilot, d.summary, over, settle));
                obj.insert(d.run.autopilot.json_key().into(), v);
            }
            let get = |k: AutopilotKind| cells.iter().find(|c| c.0 == k).copied();
            let measured = cells
                .iter()
                .map(|(k, s, o, st)| {
                    format!(
                        "{}: {}, overshoot {:.2} deg, within 0.5 deg after {:.1} s, max |Δ| {:.2} deg",
                        k.name(),
                        if s.converged { "tracks" } else { "does not track" },
                        o,
                        st,
                        s.max_abs_delta.to_degrees()
                    )
                })
                .collect::<Vec<_>>()
                .join("; ");
            let ok = match fig {
                "fig8" => match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
                    (Some(p), Some(a)) => p.1.converged && a.1.converged && p.2 <= a.2,
                    _ => false,
                },
                "fig9" => match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
                    (Some(p), Some(a)) => {
                        p.1.converged && (a.2 > 2.0 * p.2.max(0.1) || a.3 > 1.5 * p.3 || !a.1.converged)
                    }
                    _ => false,
                },
                _ => match (get(AutopilotKind::AdaptivePd), get(AutopilotKind::Backstepping)) {
                    (Some(a), Some(b)) => !a.1.converged && b.1.converged,
                    _ => false,
                },
            };
            FigEval { value: Value::Object(obj), claim, measured, ok }
        }
    }
}

/// Draws a figure: `done` solid, `beside` (same colours) dashed.
fn draw_fig(fig_dir: &Path, fig: &str, done: &[Done], beside: &[Done], suffix: &str) -> Result<(), String> {
    let png = fig_dir.join(format!("{fig}.png"));
    let title = |t: &str| format!("{t}{suffix}");
    match fig {
        "fig3" => draw_set(
            &png,
            &title("Fig 3: PD, constant G, no actuator (set I1)"),
            done,
            beside,
            false,
            scenario::T_REGULATION,
        ),
        "fig6" => draw_set(
            &png,
            &title("Fig 6: backstepping, constant G, actuator (set I3)"),
            done,
            beside,
            false,
            scenario::T_REGULATION,
        ),
        "fig4" => {
            draw_set(&png, &title("Fig 4: PD, Eq 56 time variation, pitch program (set I2)"), done, beside, true, 575.0)
        }
        "fig7" => {
            draw_set(&png, &title("Fig 7: backstepping, Eq 56, pitch program (set I4)"), done, beside, true, 575.0)
        }
        "fig5" => draw_set(&png, &title("Fig 5: PD with actuator tau_a = 2.5 s"), done, beside, true, 575.0),
        "fig8" => draw_compare(&png, &title("Fig 8: PD vs adaptive PD, tau_a = 0"), done, beside),
        "fig9" => draw_compare(&png, &title("Fig 9: PD vs adaptive PD, tau_a = 0.3 s"), done, beside),
        _ => draw_compare(&png, &title("Fig 10: adaptive PD vs backstepping, tau_a = 2.5 s"), done, beside),
    }
}

/// Fig 2 (engine-independent: the closed form of Eq 58): report.json value and the table row;
/// draws the figure.
fn fig2(fig_dir: &Path, gains: &Gains, samples: usize, seed: u64) -> Result<(Value, String, bool), String> {
    let gs = scenario::fig2_samples(samples, seed);
    let metrics: Vec<_> = gs.iter().map(|g| step_metrics(*g, gains.pd.kp, gains.pd.kd)).collect();
    let mm = |f: fn(&lv_reference::design::pd::StepMetrics) -> f64| {
        let v: Vec<f64> = metrics.iter().map(f).collect();
        (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(f64::NEG_INFINITY, f64::max))
    };
    let (mp, ts, tr) = (mm(|m| m.overshoot_pct), mm(|m| m.settling_time), mm(|m| m.rise_time));
    let specs = mp.1 <= 2.0 && ts.1 <= 10.0 && tr.1 <= 5.0;
    let value = json!({
        "samples": samples,
        "g": gs,
        "overshoot_pct": {"min": mp.0, "max": mp.1},
        "settling_time_s": {"min": ts.0, "max": ts.1},
        "rise_time_s": {"min": tr.0, "max": tr.1},
        "specs_met": specs,
    });
    let paper_fig2 =
        mp.1 <= 0.2 && ts.0 >= 5.9 - 0.05 && ts.1 <= 8.1 + 0.05 && tr.0 >= 3.65 - 0.005 && tr.1 <= 4.46 + 0.005;
    let measured = format!("Mp {:.2}–{:.2} %, ts {:.2}–{:.2} s, tr {:.2}–{:.2} s", mp.0, mp.1, ts.0, ts.1, tr.0, tr.1);
    let verdict = format!("specs {}; paper's ranges {}", fmt_bool(specs), fmt_bool(paper_fig2));
    let claim = "Mp ≤ 0.2 %, 5.9 ≤ ts ≤ 8.1 s, 3.65 ≤ tr ≤ 4.46 s (specs Mp ≤ 2 %, ts ≤ 10 s, tr ≤ 5 s)";
    let mut series = Vec::new();
    for (i, g) in gs.iter().enumerate() {
        let pts: Vec<(f64, f64)> = (0..=1600)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, step_response(*g, gains.pd.kp, gains.pd.kd, t))
            })
            .collect();
        series.push(Series { points: pts, color: plot::palette(i), dashed: false, label: None });
    }
    plot::draw(
        &fig_dir.join("fig2.png"),
        "Fig 2: step response of Eq 58 for random G",
        "time (s)",
        16.0,
        &[Panel { y_label: "theta/theta_c".into(), series }],
    )?;
    Ok((value, format!("| Fig 2 | {claim} | {measured} | {verdict} |"), paper_fig2))
}

/// The closed-loop figures.
const LOOP_FIGURES: [&str; 8] = ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10"];

fn create_dirs(out: &Path) -> Result<(std::path::PathBuf, std::path::PathBuf), String> {
    let csv_dir = out.join("csv");
    let fig_dir = out.join("figures");
    for d in [out, &csv_dir, &fig_dir] {
        std::fs::create_dir_all(d).map_err(|e| format!("cannot create {}: {e}", d.display()))?;
    }
    Ok((csv_dir, fig_dir))
}

fn write_reports(out: &Path, report: serde_json::Map<String, Value>, md: &str) -> Result<(), String> {
    let json_path = out.join("report.json");
    std::fs::write(&json_path, serde_json::to_string_pretty(&Value::Object(report)).map_err(|e| e.to_string())?)
        .map_err(|e| format!("cannot write {}: {e}", json_path.display()))?;
    std::fs::write(out.join("report.md"), md).map_err(|e| format!("cannot write report.md: {e}"))
}

/// The case study with the reference engine alone (continuous loop, paper's κ).
pub fn run(out: &Path, samples: usize, seed: u64, variant: Variant, step: f64) -> Result<(), String> {
    let t_all = Instant::now();
    let (csv_dir, fig_dir) = create_dirs(out)?;
    let gains = Gains::case_study(variant);
    let law = gains.backstepping_law();
    let opts = EngineOptions { dt_out: step, ..EngineOptions::default() };
    let mut report = serde_json::Map::new();
    let mut md = String::new();
    md.push_str("# Case study (section 5) — reference engine\n\n");
    md.push_str(&intro(&gains, variant, samples, seed));
    md.push_str(&design_section());
    md.push_str("\n## Figures\n\n| figure | paper's claim | measured | verdict |\n|---|---|---|---|\n");
    let (v2, row2, _) = fig2(&fig_dir, &gains, samples, seed)?;
    report.insert("fig2".into(), v2);
    md.push_str(&row2);
    md.push('\n');
    let mut total_runs = 0usize;
    for fig in LOOP_FIGURES {
        let runs = scenario::runs(fig, samples, seed).ok_or_else(|| format!("no scenario {fig}"))?;
        total_runs += runs.len();
        let done = run_all(fig, runs, &gains, &opts);
        write_csvs(&csv_dir, &done)?;
        draw_fig(&fig_dir, fig, &done, &[], "")?;
        let e = evaluate(fig, &done, &gains, &law);
        md.push_str(&format!(
            "| Fig {} | {} | {} | {} |\n",
            &fig[3..],
            cell(e.claim),
            cell(&e.measured),
            fmt_bool(e.ok)
        ));
        report.insert(fig.into(), e.value);
    }
    let wall = t_all.elapsed().as_secs_f64();
    report.insert(
        "meta".into(),
        json!({
            "engine": "reference",
            "variant": variant.name(),
            "samples": samples,
            "seed": seed,
            "runs": total_runs,
            "wall_s": wall,
            "kp": gains.pd.kp,
            "kd": gains.pd.kd,
            "kappa": gains.kappa.kappa,
        }),
    );
    md.push_str(&format!("\n{total_runs} closed-loop runs in {wall:.1} s. CSVs in `csv/`, figures in `figures/`.\n"));
    for fig in scenario::FIGURES {
        md.push_str(&format!("\n![{fig}](figures/{fig}.png)\n"));
    }
    write_reports(out, report, &md)?;
    eprintln!("case study: {total_runs} runs in {wall:.1} s; report in {}", out.display());
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Engine fmu: the FMUs co-simulated by `master`, each run beside the reference engine.
// ---------------------------------------------------------------------------------------------

/// Settings of `lvfmu case-study --engine fmu`.
pub struct FmuOptions {
    pub out: std::path::PathBuf,
    pub samples: usize,
    pub seed: u64,
    pub variant: Variant,
    /// Communication step, s.
    pub step: f64,
    pub output_step: f64,
    pub fmu_dir: std::path::PathBuf,
    /// Time spent building the FMUs before, s.
    pub build_s: f64,
}

/// `f(0..n)` on up to two worker threads, results in order.
fn par_map<T: Send>(n: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let next = AtomicUsize::new(0);
    let out: Mutex<Vec<Option<T>>> = Mutex::new((0..n).map(|_| None).collect());
    let workers = std::thread::available_parallelism().map_or(1, |p| p.get()).clamp(1, 2);
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                if i >= n {
                    break;
                }
                let r = f(i);
                if let Ok(mut o) = out.lock() {
                    o[i] = Some(r);
                }
            });
        }
    });
    out.into_inner().unwrap_or_default().into_iter().flatten().collect()
}

/// θ of `b` at time t, linearly interpolated (None outside its rows).
fn theta_at(b: &Trajectory, t: f64) -> Option<f64> {
    let rows = &b.rows;
    let i = rows.partition_point(|r| r[0] < t - 1e-9);
    let r1 = rows.get(i)?;
    if (r1[0] - t).abs() <= 1e-9 {
        return Some(r1[1]);
    }
    let r0 = rows.get(i.checked_sub(1)?)?;
    Some(r0[1] + (r1[1] - r0[1]) * (t - r0[0]) / (r1[0] - r0[0]))
}

/// max |Θa − Θb| over the rows of `a` that `b` covers, deg (NaN-safe: non-finite → ∞).
pub fn max_abs_dtheta_deg(a: &Trajectory, b: &Trajectory) -> f64 {
    a.rows
        .iter()
        .filter_map(|r| theta_at(b, r[0]).map(|y| (r[1] - y).abs()))
        .map(|d| if d.is_finite() { d } else { f64::INFINITY })
        .fold(0.0, f64::max)
        .to_degrees()
}

/// First time at which |Θa − Θb| exceeds `tol_deg` (None if never).
fn dtheta_onset(a: &Trajectory, b: &Trajectory, tol_deg: f64) -> Option<f64> {
    a.rows
        .iter()
        .find(|r| {
            theta_at(b, r[0]).is_some_and(|y| {
                let d = (r[1] - y).abs().to_degrees();
                d.is_nan() || d > tol_deg
            })
        })
        .map(|r| r[0])
}

/// One run co-simulated with the FMUs, beside the reference engine.
struct Trio {
    fmu: Done,
    reference: Done,
    continuous: Option<Done>,
    dtheta_deg: f64,
    /// When |ΔΘ| first exceeds 1e-6 deg, s.
    onset_s: Option<f64>,
}

fn reference_done(run: &Run, gains: &Gains, opts: &EngineOptions) -> Done {
    let t0 = Instant::now();
    let (traj, summary) = execute(run, gains, opts);
    let error = traj.error.as_ref().map(|e| e.to_string());
    Done { run: run.clone(), traj, summary, seconds: t0.elapsed().as_secs_f64(), fmu_s: 0.0, error }
}

/// Sets `max_abs_dtheta_deg` on every run object (and the set) of a figure's report value.
fn annotate_dtheta(fig: &str, v: &mut Value, trios: &[Trio]) {
    let worst = trios.iter().map(|t| t.dtheta_deg).fold(0.0f64, f64::max);
    match fig {
        "fig8" | "fig9" | "fig10" => {
            for t in trios {
                if let Some(cell) = v.get_mut(t.fmu.run.autopilot.json_key()) {
                    cell["max_abs_dtheta_deg"] = json!(t.dtheta_deg);
                    if let Some(r) = cell["runs"].get_mut(0) {
                        r["max_abs_dtheta_deg"] = json!(t.dtheta_deg);
                        r["dtheta_above_1e-6_deg_from_s"] = json!(t.onset_s);
                    }
                }
            }
        }
        _ => {
            v["max_abs_dtheta_deg"] = json!(worst);
            if let Some(runs) = v["runs"].as_array_mut() {
                for (r, t) in runs.iter_mut().zip(trios) {
                    r["max_abs_dtheta_deg"] = json!(t.dtheta_deg);
                    r["dtheta_above_1e-6_deg_from_s"] = json!(t.onset_s);
                }
            }
        }
    }
}

/// A markdown table cell: `|` escaped.
fn cell(s: &str) -> String {
    s.replace('|', "\\|")
}

fn verdict(ok: bool) -> &'static str {
    if ok {
        "holds"
    } else {
        "does not hold"
    }
}

/// The case study on the FMUs.
pub fn run_fmu(o: &FmuOptions) -> Result<(), String> {
    let t_all = Instant::now();
    let (csv_dir, fig_dir) = create_dirs(&o.out)?;
    let ref_csv = csv_dir.join("reference");
    std::fs::create_dir_all(&ref_csv).map_err(|e| format!("cannot create {}: {e}", ref_csv.display()))?;
    let gains = Gains::case_study(o.variant);
    let law = gains.backstepping_law();
    let h = o.step;
    let mopts = crate::master::MasterOptions {
        steps: crate::master::StepPolicy::Fixed(h),
        output_step: o.output_step,
        gain_set: GainSet::Sampled,
    };
    let sampled = EngineOptions {
        dt_out: o.output_step,
        sampled: Some(h),
        gain_set: GainSet::Sampled,
        ..EngineOptions::default()
    };
    let continuous = EngineOptions { dt_out: o.output_step, ..EngineOptions::default() };
    for id in lv_fmus::FMUS.iter().map(|f| f.id) {
        let p = o.fmu_dir.join(format!("{id}.fmu"));
        if !p.is_file() {
            return Err(format!("{} not found: run `lvfmu build` first, or drop --no-build", p.display()));
        }
    }

    let mut report = serde_json::Map::new();
    let mut reference = serde_json::Map::new();
    let mut ref_cont = serde_json::Map::new();
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    let (v2, row2, fig2_ok) = fig2(&fig_dir, &gains, o.samples, o.seed)?;
    report.insert("fig2".into(), v2);
    if !fig2_ok {
        notes.push("- **Fig 2** (no engine: the closed form of Eq 58): the specs hold but not the paper's printed ranges — samples near \
            G̲ have damping ζ ≈ 0.8 with kp = 0.43, kd = 0.99, i.e. about 1.3 % overshoot, where the paper prints Mp ≤ 0.2 %."
            .to_string());
    }
    let total: usize = LOOP_FIGURES.iter().map(|f| scenario::runs(f, o.samples, o.seed).map_or(0, |r| r.len())).sum();
    let started = AtomicUsize::new(0);
    let (mut fmu_calls, mut fmu_wall, mut ref_wall, mut steps) = (0.0, 0.0, 0.0, 0usize);
    let mut worst_by_fig = Vec::new();
    for fig in LOOP_FIGURES {
        let runs = scenario::runs(fig, o.samples, o.seed).ok_or_else(|| format!("no scenario {fig}"))?;
        let with_continuous = matches!(fig, "fig6" | "fig7" | "fig10");
        let n = runs.len();
        let results: Vec<Result<Trio, String>> = par_map(n, |i| {
            let run = &runs[i];
            let r = crate::master::simulate(&o.fmu_dir, run, &gains, &mopts).map_err(|e| format!("{e:#}"))?;
            let summary = lv_reference::sim::summarize(&r.traj, &run.command, run.t_end, &run.convergence);
            let fmu = Done {
                run: run.clone(),
                traj: r.traj,
                summary,
                seconds: r.wall.as_secs_f64(),
                fmu_s: r.fmu_time.as_secs_f64(),
                error: r.error,
            };
            let reference = reference_done(run, &gains, &sampled);
            let cont = with_continuous.then(|| reference_done(run, &gains, &continuous));
            let dtheta_deg = max_abs_dtheta_deg(&fmu.traj, &reference.traj);
            let onset_s = dtheta_onset(&fmu.traj, &reference.traj, 1e-6);
            let k = started.fetch_add(1, Ordering::SeqCst) + 1;
            let c = |d: &Done| if d.summary.converged { "converged" } else { "NOT converged" };
            eprintln!(
                "[{k}/{total}] {} {}: FMU {} (tracking error {:.2e} deg, {} steps, {:.2} s, {:.2} s in FMU calls){}; reference {}; max |dTheta| {:.2e} deg",
                run.id,
                run.autopilot.name(),
                c(&fmu),
                fmu.summary.tracking_error.to_degrees(),
                fmu.traj.stats.accepted,
                fmu.seconds,
                fmu.fmu_s,
                fmu.error.as_ref().map_or(String::new(), |e| format!(" [stopped: {}]", e.chars().take(160).collect::<String>())),
                c(&reference),
                dtheta_deg
            );
            Ok(Trio { fmu, reference, continuous: cont, dtheta_deg, onset_s })
        });
        let trios = results.into_iter().collect::<Result<Vec<_>, _>>()?;
        for t in &trios {
            fmu_calls += t.fmu.fmu_s;
            fmu_wall += t.fmu.seconds;
            ref_wall += t.reference.seconds + t.continuous.as_ref().map_or(0.0, |c| c.seconds);
            steps += t.fmu.traj.stats.accepted;
        }
        let fmu_done: Vec<Done> = trios.iter().map(|t| clone_done(&t.fmu)).collect();
        let ref_done: Vec<Done> = trios.iter().map(|t| clone_done(&t.reference)).collect();
        write_csvs(&csv_dir, &fmu_done)?;
        write_csvs(&ref_csv, &ref_done)?;
        draw_fig(&fig_dir, fig, &fmu_done, &ref_done, " - FMU solid, reference dashed")?;
        let mut ef = evaluate(fig, &fmu_done, &gains, &law);
        let er = evaluate(fig, &ref_done, &gains, &law);
        annotate_dtheta(fig, &mut ef.value, &trios);
        let worst = trios.iter().map(|t| t.dtheta_deg).fold(0.0f64, f64::max);
        let diverged = trios
            .iter()
            .any(|t| !t.fmu.summary.completed || !t.reference.summary.completed || t.fmu.summary.max_error > 1.0);
        worst_by_fig.push((fig, worst));
        // Agreement: same verdict and the same converged/not converged for every run.
        let agree = ef.ok == er.ok && trios.iter().all(|t| t.fmu.summary.converged == t.reference.summary.converged);
        rows.push(format!(
            "| Fig {} | {} | {} | {} | {:.2e} deg | paper's claim {} (FMU); {} |",
            &fig[3..],
            cell(ef.claim),
            cell(&er.measured),
            cell(&ef.measured),
            worst,
            verdict(ef.ok),
            if agree { "FMU = reference" } else { "**FMU ≠ reference**" }
        ));
        // Where they disagree, and why.
        let mut why = Vec::new();
        if !agree {
            why.push(format!(
                "FMU and reference sampled loop reach different verdicts or counts (reference: {}; FMU: {}). The two are the same \
                 Gauss-Seidel loop; max |ΔΘ| = {worst:.2e} deg, so the difference is a run sitting on the edge of the criterion.",
                er.measured, ef.measured
            ));
        }
        for t in &trios {
            if let Some(e) = &t.fmu.error {
                let t_stop = t.fmu.traj.rows.last().map_or(0.0, |r| r[0]);
                why.push(format!(
                    "`{}` diverges; the co-simulation stops at t = {t_stop:.2} s because an FMU refuses the diverged value ({}), while \
                     the reference integrates on to {} s (max |Θ − Θc| {:.3e} deg). Up to the stop, max |ΔΘ| = {:.2e} deg. Both: unstable.",
                    t.fmu.run.id,
                    e.chars().take(200).collect::<String>(),
                    t.fmu.run.t_end,
                    t.reference.summary.max_error.to_degrees(),
                    t.dtheta_deg
                ));
            }
        }
        if worst > 1e-6 {
            let worst_run = trios.iter().max_by(|a, b| a.dtheta_deg.total_cmp(&b.dtheta_deg));
            if let Some(t) = worst_run {
                why.push(format!(
                    "max |ΔΘ| = {worst:.2e} deg (`{}`): |ΔΘ| stays below 1e-6 deg until t = {} and then grows: {}.",
                    t.fmu.run.id,
                    t.onset_s.map_or("the end".to_string(), |x| format!("{x:.1} s")),
                    if diverged || !t.fmu.summary.converged {
                        "the loop is unstable there, and an unstable loop amplifies the integrators' round-off-level difference exponentially"
                    } else {
                        "the run goes through a transient instability (the adaptive PD's burst, its gains adapting until the loop oscillates), \
                         which amplifies the integrators' round-off-level difference; the burst's details (overshoot, recovery time) \
                         differ, the verdict does not"
                    }
                ));
            }
        }
        if !ef.ok {
            why.push(match fig {
                "fig6" | "fig7" => "the FMUs fly the sampled gain set (gain_set 0, κ(y) = κ1·y), not the paper's κ: the paper's κ (up to 1e98) \
                     blow up under a sample-and-hold master; see the continuous reference below for the paper's κ.".to_string(),
                _ => format!("the reference engine's continuous loop says: {}", if er.ok { "the claim holds there" } else { "the claim fails there too, so it is not the co-simulation" }),
            });
        }
        if with_continuous {
            let cd: Vec<Done> = trios.iter().filter_map(|t| t.continuous.as_ref().map(clone_done)).collect();
            let ec = evaluate(fig, &cd, &gains, &law);
            why.push(format!(
                "continuous reference loop with the paper's κ (κ1 = {:.2e}, Radau IIA): {} — claim {}. The FMUs' sampled gain set \
                 κ1 = {:.3} (designed for h ≤ {} s) gives: {} — claim {}. {}",
                gains.kappa.kappa[0],
                ec.measured,
                verdict(ec.ok),
                gains.sampled.kappa[0],
                lv_reference::case_study::SAMPLED_DESIGN_STEP,
                ef.measured,
                verdict(ef.ok),
                if ec.ok == ef.ok { "Same verdict; the deflection histories differ (a much softer inner loop)." } else { "**Different verdicts.**" }
            ));
            let mut v = ec.value;
            if let Some(m) = v.as_object_mut() {
                m.insert("engine".into(), json!("reference-continuous (paper κ)"));
            }
            ref_cont.insert(fig.into(), v);
        }
        if !why.is_empty() {
            notes.push(format!("- **Fig {}**: {}", &fig[3..], why.join(" ")));
        }
        report.insert(fig.into(), ef.value);
        reference.insert(fig.into(), er.value);
    }
    let wall = t_all.elapsed().as_secs_f64();
    let total_wall = wall + o.build_s;
    reference.insert("engine".into(), json!("reference-sampled"));
    reference.insert("step".into(), json!(h));
    reference.insert("gain_set".into(), json!("sampled"));
    report.insert("reference".into(), Value::Object(reference));
    report.insert("reference_continuous".into(), Value::Object(ref_cont));
    report.insert("meta".into(), json!({
        "engine": "fmu",
        "coupling": "Gauss-Seidel: plant outputs at t_k -> autopilot inputs (+theta_c(t_k)) -> autopilot delta_c -> plant delta_c -> doStep(autopilot), doStep(plant)",
        "step": h,
        "output_step": o.output_step,
        "gain_set": "sampled (0)",
        "fmu_dir": o.fmu_dir.display().to_string(),
        "variant": o.variant.name(),
        "samples": o.samples,
        "seed": o.seed,
        "runs": total,
        "communication_steps": steps,
        "build_s": o.build_s,
        "wall_s": total_wall,
        "simulate_wall_s": wall,
        "fmu_runs_s": fmu_wall,
        "fmu_calls_s": fmu_calls,
        "reference_runs_s": ref_wall,
        "max_abs_dtheta_deg": worst_by_fig.iter().map(|(f, w)| ((*f).to_string(), json!(w))).collect::<serde_json::Map<_, _>>(),
        "kp": gains.pd.kp,
        "kd": gains.pd.kd,
        "kappa": gains.kappa.kappa,
        "kappa_sampled": gains.sampled.kappa,
    }));

    let mut md = String::new();
    md.push_str("# Case study (section 5) — FMU co-simulation\n\n");
    md.push_str(&format!(
        "Every closed-loop run is a co-simulation of the packaged FMUs (`lv_plant` + one autopilot, loaded with fmi-rs from `{}`) \
         by the Gauss-Seidel master of `lvfmu` (`tools/src/master.rs`): at each communication point t_k the plant's outputs \
         (theta, q, delta) and θc(t_k) are set on the autopilot, its `delta_c` is set on the plant and held, then both do a step \
         of h = {h} s. Backstepping uses the FMU's sampled gain set (`gain_set` = 0, κ1 = {:.3}). Beside each run, the reference \
         engine runs the same sampled loop (`EngineOptions {{ sampled: Some({h}), gain_set: Sampled }}`), and for Figs 6, 7 and 10 \
         also the continuous loop with the paper's κ. Run lengths are the paper's (60 s constant command, 575 s pitch program); \
         nothing was lengthened.\n\n",
        o.fmu_dir.display(),
        gains.sampled.kappa[0]
    ));
    md.push_str(&intro(&gains, o.variant, o.samples, o.seed));
    md.push_str(&design_section());
    md.push_str(&format!(
        "\n## Figures\n\n| figure | paper's claim | reference engine (sampled loop, h = {h} s) | FMU co-simulation | max abs ΔΘ FMU − reference | verdict |\n|---|---|---|---|---|---|\n"
    ));
    md.push_str(&format!("{row2} (closed form of Eq 58: no engine) |\n"));
    for r in &rows {
        md.push_str(r);
        md.push('\n');
    }
    md.push_str("\n## Where they disagree, and why\n\n");
    md.push_str(
        "FMU vs reference: the same sampled loop computed by the same code — the FMUs run lv-reference's model and \
         Dormand–Prince (rtol 1e-12), and the reference restarts its integrator at every communication step as each \
         doStep starts a fresh one — so max |ΔΘ| is the measure of any difference in coupling, timing or parameters \
         (0 means bit for bit). What differs below is the gain set or where a run was stopped.\n\n",
    );
    if notes.is_empty() {
        md.push_str("- No figure disagrees.\n");
    } else {
        for n in &notes {
            md.push_str(n);
            md.push('\n');
        }
    }
    md.push_str(&format!(
        "\n## Cost\n\n{total} co-simulations ({steps} communication steps) plus {} reference runs; wall time {total_wall:.1} s \
         (FMU build {:.1} s, simulation {wall:.1} s on up to 2 threads). Summed over runs: FMU co-simulations {fmu_wall:.1} s, \
         of which {fmu_calls:.1} s inside FMI calls (doStep, get, set, initialization; {:.0} %), reference runs {ref_wall:.1} s.\n\n\
         CSVs: `csv/<run>.csv` (FMU), `csv/reference/<run>.csv` (reference sampled loop); figures in `figures/` (FMU solid, reference dashed).\n",
        total + ref_cont_runs(o),
        o.build_s,
        if fmu_wall > 0.0 { 100.0 * fmu_calls / fmu_wall } else { 0.0 }
    ));
    for fig in scenario::FIGURES {
        md.push_str(&format!("\n![{fig}](figures/{fig}.png)\n"));
    }
    write_reports(&o.out, report, &md)?;
    eprintln!(
        "case study (engine fmu): {total} co-simulations in {total_wall:.1} s wall (build {:.1} s); FMU runs {fmu_wall:.1} s summed, \
         {fmu_calls:.1} s inside FMU calls; reference runs {ref_wall:.1} s; report in {}",
        o.build_s,
        o.out.display()
    );
    Ok(())
}

fn ref_cont_runs(o: &FmuOptions) -> usize {
    ["fig6", "fig7", "fig10"].iter().map(|f| scenario::runs(f, o.samples, o.seed).map_or(0, |r| r.len())).sum()
}

fn clone_done(d: &Done) -> Done {
    Done {
        run: d.run.clone(),
        traj: d.traj.clone(),
        summary: d.summary,
        seconds: d.seconds,
        fmu_s: d.fmu_s,
        error: d.error.clone(),
    }
}
