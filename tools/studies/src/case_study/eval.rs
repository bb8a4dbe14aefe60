//! Each figure's numbers against the paper's claim.

use std::collections::BTreeMap;

use lv_reference::autopilot::{lyapunov_eq10, BacksteppingLaw};
use lv_reference::case_study::Gains;
use lv_reference::design::pd::{step_metrics, StepMetrics};
use lv_reference::scenario::{self, AutopilotKind, Figure};
use lv_reference::sim::{Column as C, RunSummary, Trajectory};

pub use super::report::transient;
use super::report::{Fig2Report, FigureBody, FigureReport, Range, SetReport};
use super::Done;

/// One figure's numbers: its report.json value, the measured text, and whether the paper's
/// claim holds.
pub struct FigEval {
    pub report: FigureReport,
    pub claim: &'static str,
    pub measured: String,
    pub ok: bool,
}

/// The paper's claim of a closed-loop figure (Figs 3-10; Fig 2: [`fig2`]).
pub fn claim(fig: Figure) -> &'static str {
    match fig {
        Figure::Fig2 => FIG2_CLAIM,
        Figure::Fig3 => "all 20 samples of I1 converge (Theorem 1)",
        Figure::Fig4 => "all 20 samples of I2 track Θc",
        Figure::Fig5 => "PD with τa = 2.5 s is unstable",
        Figure::Fig6 => "all 20 samples of I3 converge; Δ never reaches ±10 deg",
        Figure::Fig7 => "all 20 samples of I4 track Θc; Δ never reaches ±10 deg",
        Figure::Fig8 => "both track Θc; PD slightly better, no overshoot",
        Figure::Fig9 => "adaptive PD's transient substantially worse than PD's",
        Figure::Fig10 => "adaptive PD unstable; backstepping tracks Θc",
    }
}

const FIG2_CLAIM: &str = "Mp ≤ 0.2 %, 5.9 ≤ ts ≤ 8.1 s, 3.65 ≤ tr ≤ 4.46 s (specs Mp ≤ 2 %, ts ≤ 10 s, tr ≤ 5 s)";

/// Evaluates a closed-loop figure's runs against the paper's claim.
pub fn evaluate(fig: Figure, done: &[Done], gains: &Gains, law: &BacksteppingLaw) -> FigEval {
    let conv = done.iter().filter(|d| d.summary.converged).count();
    let n = done.len();
    let claim = claim(fig);
    let set = |report: SetReport, measured: String, ok: bool| FigEval {
        report: FigureReport { body: FigureBody::Set(report), engine: None },
        claim,
        measured,
        ok,
    };
    match fig {
        Figure::Fig3 => {
            let (v, measured) = lyapunov(done, gains, conv, n);
            set(v, measured, conv == n)
        }
        Figure::Fig6 => {
            let (v, measured) = backstepping_regulation(done, law, conv, n);
            let ok = conv == n && v.max_abs_delta_deg < 10.0;
            set(v, measured, ok)
        }
        Figure::Fig4 | Figure::Fig7 => {
            let v = SetReport::of(done);
            let (maxd, track) = (v.max_abs_delta_deg, v.tracking_error_deg);
            let measured =
                format!("{conv}/{n} converge; worst final-window |Θ − Θc| = {track:.3} deg; max |Δ| = {maxd:.3} deg");
            let ok = conv == n && (fig == Figure::Fig4 || maxd < 10.0);
            set(v, measured, ok)
        }
        Figure::Fig5 => {
            let mut v = SetReport::of(done);
            let boundary = gains.pd.kd / gains.pd.kp;
            v.linear_stability_boundary_tau_a_s = Some(boundary);
            v.diverged = Some(conv == 0);
            let measured = format!(
                "{}; linear boundary of PD + lag: τa < kd/kp = {boundary:.3} s (Routh, independent of G)",
                if conv == 0 { "does not converge" } else { "converges" }
            );
            set(v, measured, conv == 0 && boundary < 2.5)
        }
        // Fig 2 has no closed-loop runs ([`fig2`]): an empty comparison, never a claim that holds.
        Figure::Fig2 | Figure::Fig8 | Figure::Fig9 | Figure::Fig10 => comparison(fig, done, claim),
    }
}

/// Fig 3: Theorem 1 along the runs — V of Eq 10 never increases between output points.
fn lyapunov(done: &[Done], gains: &Gains, conv: usize, n: usize) -> (SetReport, String) {
    let mut v = SetReport::of(done);
    let pd = gains.pd;
    let mut rises = 0usize;
    let mut worst: f64 = 0.0;
    for d in done {
        let g = d.run.plant.g_of_t(0.0);
        let dm = d.run.plant.vehicle.delta_max;
        let vs: Vec<f64> = d
            .traj
            .rows
            .iter()
            .map(|r| lyapunov_eq10(pd.kp, pd.kd, g, dm, r[C::Theta] - r[C::ThetaC], r[C::Q]))
            .collect();
        for w in vs.windows(2) {
            let rise = (w[1] - w[0]) / (1.0 + w[0]);
            worst = worst.max(rise);
            if rise > 1e-9 {
                rises += 1;
            }
        }
    }
    v.lyapunov_eq10_increases = Some(rises);
    v.lyapunov_eq10_worst_relative_rise = Some(worst);
    let mut measured = format!(
        "{conv}/{n} converge; V of Eq 10 increased at {rises} of the recorded steps (worst relative rise {worst:.1e})"
    );
    if rises > 0 {
        measured.push_str(
            " — Eq 11 (V̇ ≤ 0) is for the continuous loop; with Δ held over each communication step V can rise slightly",
        );
    }
    (v, measured)
}

/// Fig 6: y of Eq 55 at the end of the runs and v* of Eq 34 along them.
fn backstepping_regulation(done: &[Done], law: &BacksteppingLaw, conv: usize, n: usize) -> (SetReport, String) {
    let mut v = SetReport::of(done);
    let ymax = done.iter().map(|d| d.traj.rows.last().map_or(f64::NAN, |r| y_of(law, r)).abs()).fold(0.0f64, f64::max);
    v.final_abs_y_max = Some(ymax);
    let vmax = done
        .iter()
        .flat_map(|d| d.traj.rows.iter().map(|r| law.v_star(r[C::Theta] - r[C::ThetaC], r[C::Q]).abs()))
        .fold(0.0f64, f64::max);
    v.max_abs_v_star_deg = Some(vmax.to_degrees());
    let maxd = v.max_abs_delta_deg;
    let measured = format!("{conv}/{n} converge; max |Δ| = {maxd:.3} deg; max |y(60 s)| = {ymax:.2e}");
    (v, measured)
}

/// y of Eq 55 at a recorded row.
fn y_of(law: &BacksteppingLaw, r: &lv_reference::sim::Row) -> f64 {
    law.y(r[C::Theta] - r[C::ThetaC], r[C::Q], r[C::Delta])
}

/// Figs 8-10: one run per autopilot, compared.
fn comparison(fig: Figure, done: &[Done], claim: &'static str) -> FigEval {
    let mut by_autopilot = BTreeMap::new();
    let mut cells: Vec<(AutopilotKind, RunSummary, f64, f64)> = Vec::new();
    for d in done {
        let mut v = SetReport::of(std::slice::from_ref(d));
        let (over, settle) = transient(&d.traj);
        v.overshoot_deg = Some(over);
        v.settle_0p5deg_s = Some(settle);
        cells.push((d.run.autopilot, d.summary, over, settle));
        by_autopilot.insert(d.run.autopilot.json_key(), v);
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
        Figure::Fig8 => match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
            (Some(p), Some(a)) => p.1.converged && a.1.converged && p.2 <= a.2,
            _ => false,
        },
        Figure::Fig9 => match (get(AutopilotKind::Pd), get(AutopilotKind::AdaptivePd)) {
            (Some(p), Some(a)) => p.1.converged && (a.2 > 2.0 * p.2.max(0.1) || a.3 > 1.5 * p.3 || !a.1.converged),
            _ => false,
        },
        Figure::Fig10 => match (get(AutopilotKind::AdaptivePd), get(AutopilotKind::Backstepping)) {
            (Some(a), Some(b)) => !a.1.converged && b.1.converged,
            _ => false,
        },
        _ => false,
    };
    FigEval { report: FigureReport { body: FigureBody::ByAutopilot(by_autopilot), engine: None }, claim, measured, ok }
}

/// Fig 2 (no engine: the closed form of Eq 58).
pub struct Fig2 {
    pub report: Fig2Report,
    /// The G samples.
    pub g: Vec<f64>,
    pub claim: &'static str,
    pub measured: String,
    /// The specs (Mp ≤ 2 %, ts ≤ 10 s, tr ≤ 5 s) hold for every sample.
    pub specs: bool,
    /// The paper's printed ranges hold.
    pub paper_ranges: bool,
}

/// Fig 2's numbers.
pub fn fig2(gains: &Gains, samples: usize, seed: u64) -> Fig2 {
    let gs = scenario::fig2_samples(samples, seed);
    let metrics: Vec<_> = gs.iter().map(|g| step_metrics(*g, gains.pd.kp, gains.pd.kd)).collect();
    let mm = |f: fn(&StepMetrics) -> f64| {
        let v: Vec<f64> = metrics.iter().map(f).collect();
        Range {
            min: v.iter().copied().fold(f64::INFINITY, f64::min),
            max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    };
    let (mp, ts, tr) = (mm(|m| m.overshoot_pct), mm(|m| m.settling_time), mm(|m| m.rise_time));
    let specs = mp.max <= 2.0 && ts.max <= 10.0 && tr.max <= 5.0;
    let paper_ranges = mp.max <= 0.2
        && ts.min >= 5.9 - 0.05
        && ts.max <= 8.1 + 0.05
        && tr.min >= 3.65 - 0.005
        && tr.max <= 4.46 + 0.005;
    let measured =
        format!("Mp {:.2}–{:.2} %, ts {:.2}–{:.2} s, tr {:.2}–{:.2} s", mp.min, mp.max, ts.min, ts.max, tr.min, tr.max);
    let report = Fig2Report {
        samples,
        g: gs.clone(),
        overshoot_pct: mp,
        settling_time_s: ts,
        rise_time_s: tr,
        specs_met: specs,
    };
    Fig2 { report, g: gs, claim: FIG2_CLAIM, measured, specs, paper_ranges }
}

/// θ of `b` at time t, linearly interpolated (None outside its rows).
fn theta_at(b: &Trajectory, t: f64) -> Option<f64> {
    let rows = &b.rows;
    let i = rows.partition_point(|r| r[C::Time] < t - 1e-9);
    let r1 = rows.get(i)?;
    if (r1[C::Time] - t).abs() <= 1e-9 {
        return Some(r1[C::Theta]);
    }
    let r0 = rows.get(i.checked_sub(1)?)?;
    Some(r0[C::Theta] + (r1[C::Theta] - r0[C::Theta]) * (t - r0[C::Time]) / (r1[C::Time] - r0[C::Time]))
}

/// max |Θa − Θb| over the rows of `a` that `b` covers, deg (NaN-safe: non-finite → ∞).
pub fn max_abs_dtheta_deg(a: &Trajectory, b: &Trajectory) -> f64 {
    a.rows
        .iter()
        .filter_map(|r| theta_at(b, r[C::Time]).map(|y| (r[C::Theta] - y).abs()))
        .map(|d| if d.is_finite() { d } else { f64::INFINITY })
        .fold(0.0, f64::max)
        .to_degrees()
}

/// First time at which |Θa − Θb| exceeds `tol_deg` (None if never).
pub fn dtheta_onset(a: &Trajectory, b: &Trajectory, tol_deg: f64) -> Option<f64> {
    a.rows
        .iter()
        .find(|r| {
            theta_at(b, r[C::Time]).is_some_and(|y| {
                let d = (r[C::Theta] - y).abs().to_degrees();
                d.is_nan() || d > tol_deg
            })
        })
        .map(|r| r[C::Time])
}
