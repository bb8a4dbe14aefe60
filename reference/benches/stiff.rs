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
use lv_reference::sim::{PitchLoop, WPitchLoop};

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

    // The same corner in the coordinates w = Δ − v*(z) (sim::WPitchLoop), consistent start.
    let law = gains.backstepping_law();
    let wl = WPitchLoop { plant: Plant::constant_g(1.13, 2.75), law: &law };
    let mut w_ms = f64::NAN;
    for wtol in [tol, Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() }] {
        let (tw, (res, theta, stats)) = time_runs(50, || {
            let mut x = wl.to_w(&[PI, 0.1, 0.0]);
            let mut solver = Radau5::new(wtol);
            let mut t = 0.0;
            let r = solver.advance(&wl, &mut t, &mut x, 60.0);
            (r, x[0], solver.stats())
        });
        if w_ms.is_nan() {
            w_ms = tw.median;
        }
        println!(
            "stiff corner, w form, Radau5 rtol {:e} atol {:e}: median {:.3} ms, min {:.3} ms over {} runs; \
             target 2 ms: ratio {:.2}; Δ form / w form {:.1}; |theta_err(60 s)| = {:.3e} rad (target < 1e-9); {res:?}; {stats:?}",
            wtol.rtol,
            wtol.atol,
            tw.median,
            tw.min,
            tw.reps,
            tw.median / 2.0,
            tm.median / tw.median,
            theta.abs()
        );
    }
    scipy_ratio(tm.median, w_ms);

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

/// scipy's Radau with an analytic Jacobian on the same corner (Δ form, rtol 1e-8), when python3
/// with scipy is available; prints its time and the ratio to ours.
fn scipy_ratio(ours_ms: f64, w_ms: f64) {
    let gains = Gains::case_study(Variant::Paper);
    let k: Vec<String> = gains.kappa.kappa.iter().map(|x| format!("{x:e}")).collect();
    let law = gains.backstepping_law();
    let script = format!(
        r#"
import math, time
import numpy as np
from scipy.integrate import solve_ivp
K = [{k}]
kp, kd, dm, G, tau = {kp}, {kd}, {dm}, 1.13, 2.75
s = math.sin(dm); c = 2*s/math.pi
def kap(y):
    a = abs(y); acc = 0.0
    for kk in reversed(K): acc = acc*a + kk
    return math.copysign(acc*a, y)
def kapp(y):
    a = abs(y); acc = 0.0
    for i in range(9, -1, -1): acc = acc*a + (i+1)*K[i]
    return acc
def f(t, x):
    th, q, d = x
    r = kp*th + kd*q; sg = c*math.atan(r/c); n2 = 1+th*th+q*q
    y = n2*n2*(d + math.asin(sg))
    return [q, G*math.sin(max(-dm, min(dm, d))), (-kap(y) - d)/tau]
def jac(t, x):
    th, q, d = x
    r = kp*th + kd*q; sg = c*math.atan(r/c); sp = 1/(1+(r/c)**2); n2 = 1+th*th+q*q; b = n2*n2
    u = d + math.asin(sg); y = b*u; dv = sp/math.sqrt(1-sg*sg); k = -kapp(y)
    dy = [4*n2*th*u + b*dv*kp, 4*n2*q*u + b*dv*kd, b]
    sl = G*math.cos(d) if abs(d) < dm else 0.0
    return [[0,1,0],[0,0,sl],[k*dy[0]/tau, k*dy[1]/tau, (k*dy[2]-1)/tau]]
t0 = time.perf_counter()
r = solve_ivp(f, (0, 60), [math.pi, 0.1, 0.0], method="Radau", jac=jac, rtol=1e-8, atol=1e-10)
print((time.perf_counter()-t0)*1e3, r.status, abs(r.y[0,-1]), r.t.size)
"#,
        k = k.join(", "),
        kp = law.kp,
        kd = law.kd,
        dm = law.delta_max
    );
    // $LVFMU_PYTHON, the workspace's .venv (tests/requirements.txt pins scipy), or python3.
    let venv = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python");
    let python = std::env::var("LVFMU_PYTHON").ok().unwrap_or_else(|| {
        if venv.exists() {
            venv.display().to_string()
        } else {
            "python3".to_string()
        }
    });
    match std::process::Command::new(&python).args(["-c", &script]).output() {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            let f: Vec<&str> = text.split_whitespace().collect();
            let ms: f64 = f.first().and_then(|x| x.parse().ok()).unwrap_or(f64::NAN);
            println!(
                "scipy Radau (analytic Jacobian, Δ form, rtol 1e-8, {python}) on the corner: {ms:.0} ms (status {}, \
                 |theta_err(60 s)| {}, {} points); scipy / ours: Δ form {:.0}, w form (rtol 1e-6) {:.0}",
                f.get(1).unwrap_or(&"?"),
                f.get(2).unwrap_or(&"?"),
                f.get(3).unwrap_or(&"?"),
                ms / ours_ms,
                ms / w_ms
            );
        }
        _ => println!("scipy not available ({python} -c 'import scipy' failed; set LVFMU_PYTHON): no ratio"),
    }
}
