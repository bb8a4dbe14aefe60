//! The rows a GNC engineer reads (R5-R9), each a function of the runs and the margins, with its
//! bound from [`Limits`]:
//!
//! - **R5 overshoot beyond s0**: per run (samples and corners, both commands), the overshoot past
//!   Θc over every communication step (`RunExtremes::overshoot`) minus s0, the excursion that full
//!   braking through the lag at G̲, τ̄a cannot avoid from that run's (Θ̃0, Q0)
//!   (`design::braking::unavoidable_excursion`) ≤ `--overshoot-max`.
//! - **R6 settling**: the last exit from the 0.5 deg band (`RunExtremes::last_above_band`), both
//!   commands ≤ `--settling-max`.
//! - **R7 actuator activity** of clip(Δc) (what the actuator is commanded), at every communication
//!   point ([`lv_cosim::master::Activity`]; a reversal is a move back by more than
//!   [`lv_cosim::master::REVERSAL_DEAD_BAND`] = 1e-6 rad from the last extremum). The bound is the
//!   manoeuvre's, not the measurement's: a turn that brakes in time swings 0 → ±Δ̄ → ∓Δ̄ → 0, TV =
//!   4Δ̄ with two reversals; `--activity-max` k = 8 (Δ̄ units) and `--reversals-max` 4 allow a
//!   second such turn (one re-brake). Added to them: the command's tracking allowance
//!   ([`super::fly::tracking_allowance`]: the feed-forward deflection the pitch program needs) and the
//!   linear tail's reversals ([`tail_reversals`]: the held loop's own oscillation, from Δ̄ down to
//!   the dead band, at its least damped grid point). After settling (inside the band):
//!   `--activity-settled-max` 1·Δ̄ and `--reversals-settled-max` 2 (plus the same allowances).
//! - **R8 margins** over the grid ([`super::margins`]), Δc in its step: stable, gain margin
//!   min(up, down) ≥ `--gain-margin-min`, phase margin ≥ `--phase-margin-min`, delay margin ≥
//!   `--delay-margin-min` steps.
//! - **R9 one step late**: the 16 corners of both commands with Δc one step late (the Jacobi
//!   masters libcosim and Ecos): converged, max |Δ| ≤ Δ̄, and R7's bounds.

use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

use lv_cosim::master::REVERSAL_DEAD_BAND;
use lv_reference::design::margins::closed_loop;

use super::fly::Extra;
use super::margins::{worst_by, MarginGrid};
use super::run::{CommandResult, Results};
use super::verdict::{num, worse, Requirement};
use super::Limits;
use crate::monte_carlo::Row;

/// The reversals of the held loop's linear tail: for every oscillating closed-loop mode
/// r·e^(±jθ) at every grid point (Δc in its step), the half periods π/θ (in steps) for its
/// amplitude to fall from Δ̄ to the dead band, ⌈ln(Δ̄/ε)/(−(π/θ)·ln r)⌉; the largest (0 without an
/// oscillating mode; `usize::MAX / 2` for an unstable point, which R8 fails).
pub fn tail_reversals(m: &MarginGrid, delta_max: f64) -> usize {
    let mut worst = 0usize;
    for p in &m.in_step {
        for z in closed_loop(p.g, p.tau_a, p.h, m.k, false).complex_eigenvalues().iter() {
            let (r, th) = (z.norm(), z.im.atan2(z.re).abs());
            if r.is_nan() || r >= 1.0 {
                return usize::MAX / 2;
            }
            if th > 1e-12 && r > 0.0 {
                let per_half = -(std::f64::consts::PI / th) * r.ln();
                let n = ((delta_max / REVERSAL_DEAD_BAND).ln() / per_half).ceil().max(0.0);
                worst = worst.max(n as usize);
            }
        }
    }
    worst
}

/// R7's bounds of one command: (TV, reversals, TV settled, reversals settled).
pub fn activity_bounds(l: &Limits, delta_max: f64, allowance: f64, tail: usize) -> (f64, usize, f64, usize) {
    (
        l.activity_max * delta_max + allowance,
        l.reversals_max.saturating_add(tail),
        l.activity_settled_max * delta_max + allowance,
        l.reversals_settled_max.saturating_add(tail),
    )
}

/// Whether a run's activity is within the bounds.
fn active_ok(e: &Extra, b: (f64, usize, f64, usize)) -> bool {
    e.total_variation <= b.0 && e.reversals <= b.1 && e.total_variation_settled <= b.2 && e.reversals_settled <= b.3
}

fn at(r: &Row, e: &Extra) -> String {
    let p = &r.params;
    format!(
        "{} (theta_err0 = {:.4} deg, q0 = {:.6} rad/s, G = {:.6} s^-2, tau_a = {:.6} s; s0 = {:.4} deg)",
        r.id,
        p[0].to_degrees(),
        p[1],
        p[2],
        p[3],
        e.s0.to_degrees()
    )
}

/// R5-R9.
pub fn requirements(l: &Limits, delta_max: f64, h: f64, res: &Results) -> Vec<Requirement> {
    let runs = || res.commands.iter().flat_map(|c| c.samples.iter().chain(&c.corners).zip(&c.extras));
    let n = runs().count();
    let pick = |f: &dyn Fn(&Extra) -> f64| runs().max_by(|a, b| worse(f(a.1)).total_cmp(&worse(f(b.1))));
    let deg = f64::to_degrees;
    let over = |f: &dyn Fn(&Extra) -> bool| runs().filter(|(_, e)| f(e)).count();
    let os_max = l.overshoot_max_deg.to_radians();
    let w5 = pick(&|e| e.overshoot_beyond_s0);
    let w6 = pick(&|e| e.settling);
    let n5 = over(&|e| e.overshoot_beyond_s0.is_nan() || e.overshoot_beyond_s0 > os_max);
    let n6 = over(&|e| e.settling.is_nan() || e.settling > l.settling_max_s);
    let tail = tail_reversals(&res.margins, delta_max);
    let bounds = |c: &CommandResult| activity_bounds(l, delta_max, c.tracking_allowance, tail);
    let mut n7 = 0;
    let mut w7: Option<(&Row, &Extra, f64)> = None;
    for c in &res.commands {
        let b = bounds(c);
        for (r, e) in c.samples.iter().chain(&c.corners).zip(&c.extras) {
            n7 += usize::from(!active_ok(e, b));
            if w7.is_none_or(|w| worse(e.total_variation) > worse(w.1.total_variation)) {
                w7 = Some((r, e, b.0));
            }
        }
    }
    let at_of = |w: Option<(&Row, &Extra)>| w.map_or_else(|| "-".to_string(), |(r, e)| at(r, e));
    let b_const = res.commands.first().map(bounds).unwrap_or((f64::NAN, 0, f64::NAN, 0));
    let text7 = format!(
        "actuator activity of clip(Δc) at every communication step: total variation ≤ {}·Δ̄ = {:.2} deg (+ the \
         command's tracking allowance), reversals ≤ {} + {tail} (the held loop's linear tail); after settling TV ≤ \
         {}·Δ̄ = {:.2} deg, reversals ≤ {} + {tail} — a turn that brakes in time is 4Δ̄ and 2 reversals \
         (dead band {REVERSAL_DEAD_BAND:e} rad)",
        l.activity_max,
        deg(b_const.0),
        l.reversals_max,
        l.activity_settled_max,
        deg(b_const.2),
        l.reversals_settled_max
    );
    let m = &res.margins;
    let g = |p: &lv_reference::design::margins::LoopMargins| p.gain_margin_db();
    let bad8 = m
        .in_step
        .iter()
        .filter(|p| {
            !(p.stable
                && g(p) >= l.gain_margin_min_db
                && p.phase_margin_deg >= l.phase_margin_min_deg
                && p.delay_margin_steps >= l.delay_margin_min_steps)
        })
        .count();
    let (wg, wp, wd) = (
        worst_by(&m.in_step, g),
        worst_by(&m.in_step, |p| p.phase_margin_deg),
        worst_by(&m.in_step, |p| p.delay_margin_steps),
    );
    let pt = |p: Option<&lv_reference::design::margins::LoopMargins>| {
        p.map_or_else(|| "-".into(), |p| format!("G = {:.4} s^-2, tau_a = {:.4} s", p.g, p.tau_a))
    };
    let rho = m.in_step.iter().map(|p| p.spectral_radius).fold(0.0, f64::max);
    let late = || res.commands.iter().flat_map(|c| c.late_corners.iter().map(move |f| (c, f)));
    let bad9: Vec<_> = late()
        .filter(|(c, f)| !(f.row.converged && f.row.max_abs_delta <= delta_max && active_ok(&f.extra, bounds(c))))
        .collect();
    let w9 = bad9.first().copied().or_else(|| {
        late().max_by(|a, b| worse(a.1.extra.total_variation).total_cmp(&worse(b.1.extra.total_variation)))
    });
    let n9 = late().count();
    vec![
        Requirement {
            id: "R5",
            text: format!(
                "overshoot past Θc beyond s0 (the excursion full braking at G̲, τ̄a cannot avoid from the run's \
                 initial state) ≤ {} deg over every run",
                l.overshoot_max_deg
            ),
            holds: n5 == 0 && n > 0,
            worst: w5.map_or(f64::NAN, |w| deg(w.1.overshoot_beyond_s0)),
            unit: "deg",
            at: at_of(w5),
            detail: format!("{n5} of {n} runs exceed it"),
        },
        Requirement {
            id: "R6",
            text: format!(
                "settling: the last exit from the 0.5 deg band ≤ {} s over every run (both commands)",
                l.settling_max_s
            ),
            holds: n6 == 0 && n > 0,
            worst: w6.map_or(f64::NAN, |w| w.1.settling),
            unit: "s",
            at: at_of(w6),
            detail: format!("{n6} of {n} runs exceed it"),
        },
        Requirement {
            id: "R7",
            text: text7,
            holds: n7 == 0 && n > 0,
            worst: w7.map_or(f64::NAN, |w| deg(w.1.total_variation)),
            unit: "deg (largest total variation)",
            at: at_of(w7.map(|w| (w.0, w.1))),
            detail: format!(
                "{n7} of {n} runs exceed a bound; at the worst: {} reversals, after settling TV {:.4} deg, {} reversals",
                w7.map_or(0, |w| w.1.reversals),
                w7.map_or(f64::NAN, |w| deg(w.1.total_variation_settled)),
                w7.map_or(0, |w| w.1.reversals_settled)
            ),
        },
        Requirement {
            id: "R8",
            text: format!(
                "classical margins of the held loop broken at Δc, linearised at the equilibrium, on a {n}×{n} grid over \
                 (G, τa) with the corners (Gauss-Seidel, h = {h} s): stable, gain margin ≥ {} dB, phase margin ≥ {} \
                 deg, delay margin ≥ {} step(s)",
                l.gain_margin_min_db,
                l.phase_margin_min_deg,
                l.delay_margin_min_steps,
                n = super::margins::GRID
            ),
            holds: bad8 == 0 && !m.in_step.is_empty(),
            worst: wp.map_or(f64::NAN, |p| p.phase_margin_deg),
            unit: "deg (smallest phase margin)",
            at: pt(wp),
            detail: format!(
                "{bad8} of {} points fail; smallest gain margin {} dB at {}; smallest delay margin {} steps at {}; \
                 largest spectral radius {}",
                m.in_step.len(),
                num(wg.map_or(f64::NAN, g)),
                pt(wg),
                num(wd.map_or(f64::NAN, |p| p.delay_margin_steps)),
                pt(wd),
                num(rho)
            ),
        },
        Requirement {
            id: "R9",
            text: "the 16 corners of both commands with Δc one step late (the Jacobi masters libcosim and Ecos): \
                   converged, max |Δ| ≤ Δ̄, R7's activity bounds"
                .into(),
            holds: bad9.is_empty() && n9 > 0,
            worst: w9.map_or(f64::NAN, |w| deg(w.1.extra.total_variation)),
            unit: "deg (total variation)",
            at: w9.map_or_else(|| "-".into(), |w| at(&w.1.row, &w.1.extra)),
            detail: format!(
                "{} of {n9} late corners fail; converged {}, max |Δ| {:.4} deg, longest settling {:.2} s",
                bad9.len(),
                late().filter(|(_, f)| f.row.converged).count(),
                deg(late().map(|(_, f)| worse(f.row.max_abs_delta)).fold(0.0, f64::max)),
                late().map(|(_, f)| worse(f.extra.settling)).fold(0.0, f64::max)
            ),
        },
    ]
}

/// Where R1's |Δ| ≤ Δ̄ holds by the deflection lemma (`design::braking`, "The deflection
/// lemma"): when every Δc the autopilot output is within ±Δ̄ and Δ0 = 0, the actuator's
/// τa·Δ̇ = Δc − Δ keeps |Δ(t)| ≤ Δ̄ for every τa > 0, step and master, not only at the sampled
/// points. `braking`: the braking set's law, which keeps |Δc| ≤ Δ̄ for every input.
pub fn lemma(braking: bool, max_abs_delta_c: f64, delta_max: f64) -> String {
    if max_abs_delta_c <= delta_max {
        format!(
            "by the deflection lemma{}: every Δc output was within ±Δ̄ (max |Δc| = {:.4} deg) and Δ0 = 0, so |Δ(t)| ≤ Δ̄ \
             holds for all t, every τa > 0, step and master (Gauss-Seidel, one step late, Model Exchange) — over the \
             whole box and beyond the sampled points",
            if braking { " (braking set: |Δc| ≤ Δ̄ by construction, for every input)" } else { "" },
            max_abs_delta_c.to_degrees()
        )
    } else {
        format!(
            "not by the lemma: Δc reached {:.4} deg > Δ̄ (the actuator saturates it), so |Δ| ≤ Δ̄ rests on the sampled \
             runs only",
            max_abs_delta_c.to_degrees()
        )
    }
}

/// activity.csv: every run's extras (samples, corners, late corners of both commands).
pub fn write_activity(dir: &Path, res: &Results) -> Result<()> {
    let mut s = String::from(
        "index,id,late,s0_deg,overshoot_beyond_s0_deg,settling_s,total_variation_deg,reversals,\
         total_variation_settled_deg,reversals_settled,max_abs_delta_c_deg\n",
    );
    let deg = f64::to_degrees;
    for c in &res.commands {
        let flown = c.samples.iter().chain(&c.corners).zip(&c.extras);
        for (r, e) in flown.chain(c.late_corners.iter().map(|f| (&f.row, &f.extra))) {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{}",
                r.index,
                r.id,
                u8::from(e.late),
                deg(e.s0),
                deg(e.overshoot_beyond_s0),
                e.settling,
                deg(e.total_variation),
                e.reversals,
                deg(e.total_variation_settled),
                e.reversals_settled,
                deg(e.max_abs_delta_c)
            );
        }
    }
    let p = dir.join("activity.csv");
    std::fs::write(&p, s).with_context(|| format!("cannot write {}", p.display()))
}
