//! Timings (a benchmark, not a test: it prints figures and asserts nothing):
//! 1. the stiff corner — Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13, τa = 2.75 s, the synthesized
//!    paper κ (up to 1e98), Radau IIA over 60 s; target ≤ 15 ms on one core;
//! 2. the 20-sample `fig6` set (sets I3, 60 s each) with the reference engine.
//!
//! `cargo bench -p lv-reference --bench stiff` (pin to one core with `taskset -c 0` for the
//! one-core figure).

use std::f64::consts::PI;
use std::time::Instant;

use lv_reference::autopilot::Backstepping;
use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::integrate::{Integrator, Radau5, Tolerances};
use lv_reference::plant::Plant;
use lv_reference::scenario;
use lv_reference::sim::PitchLoop;

/// Wall-clock statistics of repeated runs, ms.
struct Timing {
    median: f64,
    min: f64,
    reps: usize,
}

/// Runs `f` `reps` times (at least once); returns the timing and the last run's result.
fn time_runs<R>(reps: usize, mut f: impl FnMut() -> R) -> (Timing, R) {
    let mut times = Vec::with_capacity(reps.max(1));
    let mut out = None;
    for _ in 0..reps.max(1) {
        let t0 = Instant::now();
        out = Some(f());
        times.push(t0.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(|a, b| a.total_cmp(b));
    let t = Timing { median: times[times.len() / 2], min: times[0], reps: times.len() };
    match out {
        Some(o) => (t, o),
        None => unreachable!("reps.max(1) >= 1"),
    }
}

fn main() {
    let gains = Gains::case_study(Variant::Paper);
    let bs = Backstepping { law: gains.backstepping_law() };
    // Eq 13-Eq 15: the pitch loop alone (U, W do not feed back).
    let lp = PitchLoop { plant: Plant::constant_g(1.13, 2.75), autopilot: &bs };
    let tol = Tolerances { rtol: 1e-6, atol: 1e-10, ..Tolerances::default() };
    let (tm, (res, theta, stats)) = time_runs(50, || {
        let mut x = [PI, 0.1, 0.0];
        let mut solver = Radau5::new(tol);
        let mut t = 0.0;
        let r = solver.advance(&lp, &mut t, &mut x, 60.0);
        (r, x[0], solver.stats())
    });
    println!(
        "stiff corner (paper κ1 = {:.3e} .. κ10 = {:.3e}), Radau5 rtol {:e} atol {:e}, 0..60 s:",
        gains.kappa.kappa[0], gains.kappa.kappa[9], tol.rtol, tol.atol
    );
    println!(
        "  median {:.2} ms, min {:.2} ms over {} runs; target 15 ms: ratio median/target {:.2}",
        tm.median,
        tm.min,
        tm.reps,
        tm.median / 15.0
    );
    println!("  result {res:?}, |theta_err(60 s)| = {:.3e} rad; {stats:?}", theta.abs());

    let runs = scenario::runs("fig6", 20, 1).unwrap_or_default();
    let opts = EngineOptions::default();
    let (tm, summaries) = time_runs(5, || runs.iter().map(|r| execute(r, &gains, &opts)).collect::<Vec<_>>());
    let conv = summaries.iter().filter(|(_, s)| s.converged).count();
    let steps: usize = summaries.iter().map(|(t, _)| t.stats.accepted).sum();
    println!(
        "fig6 set (20 samples of I3, 60 s each, output every {} s, rtol {:e}), sequential: median {:.1} ms, min {:.1} ms over {} runs; {:.2} ms per run; {conv}/20 converged; {steps} accepted steps",
        opts.dt_out, opts.tol.rtol, tm.median, tm.min, tm.reps, tm.median / 20.0
    );
}
