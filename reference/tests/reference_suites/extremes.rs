//! A run's metrics are its extremes over every point the engine computes, whatever the output
//! grid: the sampled loop's communication points (and, for Δ, the held loop between them), the
//! continuous loop's accepted steps.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::integrate::{Dopri5, Integrator, Tolerances};
use lv_reference::plant::{Plant, PlantState, N_PLANT};
use lv_reference::scenario::{Figure, Run};
use lv_reference::sim::{Column as C, HeldPlant, RunSummary, Trajectory};

/// The I4 corner of issue 18 (Θ0 = −180 deg, Q0 = −0.1 rad/s, Tc = 10 400 N, τa = 2.25 s) on the
/// pitch program, shortened to `t_end`.
fn i4_corner(t_end: f64) -> Run {
    let mut run = Figure::Fig7.runs(1, 1).remove(0);
    run.plant = Plant::time_varying(10_400.0, 2.25);
    run.x0 = PlantState { theta: -std::f64::consts::PI, q: -0.1, ..PlantState::default() };
    run.t_end = t_end;
    run
}

/// The reference sampled loop at h = 10 ms on the sampled gain set, recorded every `dt_out`.
fn sampled(run: &Run, dt_out: f64) -> (Trajectory, RunSummary) {
    let h = 0.01;
    let gains = Gains::case_study(Variant::Paper).with_sampled_step(h);
    let opts = EngineOptions { dt_out, sampled: Some(h), gain_set: GainSet::Sampled, ..EngineOptions::default() };
    execute(run, &gains, &opts)
}

fn max_abs(traj: &Trajectory, c: C, every: usize) -> f64 {
    traj.rows.iter().step_by(every).map(|r| r[c].abs()).fold(0.0, f64::max)
}

/// The same sampled run recorded every 0.05 s, 0.01 s and at every communication point: the
/// same metrics, bit for bit, and max |Δ| is the max over every communication point's row
/// (computed here from the rows); the 0.05 s rows alone miss it.
#[test]
fn sampled_metrics_do_not_depend_on_the_output_step() {
    let run = i4_corner(30.0);
    let (every, s_every) = sampled(&run, 0.01);
    assert_eq!(every.rows.len(), 3001);
    for dt_out in [0.05, 0.1, 1.0] {
        let (_, s) = sampled(&run, dt_out);
        assert_eq!(s, s_every, "dt_out = {dt_out}");
    }
    let from_rows = max_abs(&every, C::Delta, 1);
    assert_eq!(s_every.max_abs_delta, from_rows);
    let err = every.rows.iter().map(|r| (r[C::Theta] - r[C::ThetaC]).abs()).fold(0.0, f64::max);
    assert_eq!(s_every.max_error, err);
    // The old metric, the 0.05 s rows, understates the peak at this corner.
    let coarse = max_abs(&every, C::Delta, 5);
    assert!(coarse < from_rows, "0.05 s rows {coarse} vs every step {from_rows}");
    eprintln!(
        "I4 corner, 30 s: max |Δ| {:.4} deg at every communication point, {:.4} deg on the 0.05 s rows",
        from_rows.to_degrees(),
        coarse.to_degrees()
    );
}

/// The held loop between communication points: Δc held, τa·Δ̇ = Δc − Δ, so Δ is monotone on
/// each step and its extreme is at an endpoint. Each of the first 300 steps of the I4 corner is
/// re-integrated from its row (the plant state U, W, Q, Θ, Δ and the held Δc) with 20
/// sub-points: none lies beyond the endpoints' range.
#[test]
fn the_held_deflection_has_its_extremes_at_the_communication_points() {
    let run = i4_corner(3.0);
    let (traj, _) = sampled(&run, 0.01);
    let tight = Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() };
    let mut checked = 0;
    for w in traj.rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let mut x = [a[C::U], a[C::W], a[C::Q], a[C::Theta], a[C::Delta]];
        assert_eq!(x.len(), N_PLANT);
        let held = HeldPlant { plant: run.plant, delta_c: a[C::DeltaC] };
        let (lo, hi) = (a[C::Delta].min(b[C::Delta]), a[C::Delta].max(b[C::Delta]));
        let slack = 1e-9 * hi.abs().max(lo.abs()).max(1e-12);
        let mut integ = Dopri5::new(tight);
        let mut t = a[C::Time];
        let dt = (b[C::Time] - a[C::Time]) / 20.0;
        for j in 1..=20 {
            integ.advance(&held, &mut t, &mut x, a[C::Time] + j as f64 * dt).unwrap();
            let d = x[4];
            assert!(d >= lo - slack && d <= hi + slack, "t = {t}: Δ {d} outside [{lo}, {hi}]");
        }
        checked += 1;
    }
    assert_eq!(checked, 300);
}

/// The continuous loop (Radau IIA, the paper's κ) recorded every 0.05 s and every 10 s: max |Δ|
/// and the max error agree to 1e-6 (the accepted steps differ a little with the grid they
/// land on), and both exceed what the 10 s rows show.
#[test]
fn continuous_metrics_do_not_depend_on_the_output_step() {
    let run = Figure::Fig6.runs(1, 3).remove(0);
    let gains = Gains::case_study(Variant::Paper);
    let at = |dt_out: f64| execute(&run, &gains, &EngineOptions { dt_out, ..EngineOptions::default() });
    let (fine, sf) = at(0.05);
    let (coarse, sc) = at(10.0);
    assert!(sf.converged && sc.converged, "{sf:?} {sc:?}");
    for (a, b) in [(sf.max_abs_delta, sc.max_abs_delta), (sf.max_error, sc.max_error)] {
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{a} vs {b}");
    }
    assert!(sf.max_abs_delta >= max_abs(&fine, C::Delta, 1));
    assert!(max_abs(&coarse, C::Delta, 1) < 0.9 * sc.max_abs_delta, "{sc:?}");
}
