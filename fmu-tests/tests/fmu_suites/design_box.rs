//! Issue 9, item 2: the backstepping FMU designs its sampled gain set for the user's box and the
//! communication step, and the held loop through the FMUs (plant FMU with constant G + backstepping
//! FMU, through lv-fmi2's glue, Gauss–Seidel) is both safe and fast:
//! every corner (G, τa, Θ̃0 = ±180 deg, Q0 = ±0.1 rad/s) and 50 random points of the box
//! converge by the reference crate's criterion (`Convergence::regulation`: the last 10 s of 60 s
//! within 1e-3 rad, 1e-3 rad/s), |Δ| ≤ Δ̄ after the first second, no NaN ever.
//!
//! Holds for the paper's box (τa ∈ [2.25, 2.75] s, G ∈ [1.13, 4.05]) at 10 ms and 1 ms and for
//! the fast-actuator box (τa ∈ [0.05, 0.15] s, G ∈ [1.5, 3.5]) at 1 ms. It does **not** hold for
//! the fast box at 10 ms: safety from 180 deg caps κ1 at 0.8·coth(h/(2τ̲a))/B̄ = 0.065, the held Δ
//! then reaches only κ1/(1 + κ1) ≈ 6 % of v* near the origin and the loop needs minutes (the
//! design's own estimate: 250 s). That case is tested for what is true: safe (no NaN, |Δ| ≤ Δ̄
//! after 1 s) but not converged in 60 s; converged in 600 s.
//!
//! The scheduled sampled set (`gain_set` = 2, Δc = −κ1·(Δ − v*(z)), a named departure from
//! Eq 54; `lv_reference::design::sampled::design_scheduled`) meets the requirement on both
//! boxes at both steps, the fast box at 10 ms included (κ1 = 8.03 instead of 0.065).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_tests::glue::*;
use lv_fmus::lv_backstepping::BacksteppingFmu;
use lv_fmus::lv_plant::{self, PlantFmu};
use lv_reference::params::Interval;
use lv_reference::plant::{Plant, PlantState};
use lv_reference::rng::Sampler;
use lv_reference::sim::{summarize, Convergence, RunPoint, Trajectory};

const DELTA_MAX: f64 = 0.17453292519943295; // 10 deg, the plant's and the FMU's default

#[derive(Debug, Clone, Copy)]
struct Case {
    g: f64,
    tau: f64,
    theta0: f64,
    q0: f64,
}

#[derive(Debug, Clone, Copy)]
struct Outcome {
    converged: bool,
    /// Last communication point with |Θ̃| > 1e-3 rad or |Q| > 1e-3 rad/s.
    settling: f64,
    /// max |Δ| for t ≥ 1 s.
    max_delta_after_1s: f64,
    nan: bool,
    kappa_1: f64,
    rho: f64,
}

/// Plant FMU (constant G, τa) + backstepping FMU with the box set, from (θ0, q0), Θc = 0.
fn fly(g_box: Interval, tau_box: Interval, c: Case, h: f64, t_end: f64, gain_set: i32) -> Outcome {
    let plant = Fmu::<PlantFmu>::new();
    let bs = Fmu::<BacksteppingFmu>::new();
    let x0 = PlantState { theta: c.theta0, q: c.q0, ..Default::default() };
    for (n, x) in lv_plant::parameters_for(&Plant::constant_g(c.g, c.tau), &x0) {
        plant.set_ok(n, x);
    }
    for (n, x) in [("G_min", g_box.lo), ("G_max", g_box.hi), ("tau_a_min", tau_box.lo), ("tau_a_max", tau_box.hi)] {
        bs.set_ok(n, x);
    }
    assert_eq!(bs.set_int("gain_set", gain_set), OK);
    plant.init(0.0, Some(t_end));
    bs.init(0.0, Some(t_end));
    let steps = (t_end / h).round() as usize;
    let every = ((0.01 / h).round() as usize).max(1);
    let mut traj = Trajectory::watching(t_end, &Convergence::regulation());
    let (mut settling, mut max_d, mut nan) = (0.0f64, 0.0f64, false);
    let (mut kappa_1, mut rho) = (f64::NAN, f64::NAN);
    let mut t = 0.0;
    for k in 0..=steps {
        let (theta, q, delta) = (plant.real("theta"), plant.real("q"), plant.real("delta"));
        nan |= !(theta.is_finite() && q.is_finite() && delta.is_finite());
        if theta.abs() > 1e-3 || q.abs() > 1e-3 {
            settling = t;
        }
        if t >= 1.0 {
            max_d = max_d.max(delta.abs());
        }
        if nan {
            break;
        }
        bs.set_ok("theta", theta);
        bs.set_ok("q", q);
        bs.set_ok("delta", delta);
        bs.set_ok("theta_c", 0.0);
        let dc = bs.real("delta_c");
        traj.extremes.observe(&RunPoint { t, theta, q, delta, theta_c: 0.0, theta_c_dot: 0.0 });
        if k % every == 0 || k == steps {
            let r = |n: &str| plant.real(n);
            traj.rows.push([t, theta, q, delta, r("delta_sat"), dc, 0.0, r("u"), r("w"), r("G"), r("mass")]);
        }
        if k == steps {
            break;
        }
        if plant.set("delta_c", dc) != OK || plant.step(t, h) != OK || bs.step(t, h) != OK {
            nan = true;
            break;
        }
        if k == 0 {
            kappa_1 = bs.real("kappa_sampled_1");
            rho = bs.real("rho_sampled");
            assert_eq!(bs.real("h_design"), h);
            assert_eq!(bs.int("sampled_rule"), gain_set);
        }
        t = (k + 1) as f64 * h;
    }
    let s = summarize(&traj);
    Outcome { converged: s.converged && !nan, settling, max_delta_after_1s: max_d, nan, kappa_1, rho }
}

/// The 16 corners and 50 random points (seeded) of a box.
fn cases(g: Interval, tau: Interval, seed: u64) -> Vec<Case> {
    let mut v = Vec::new();
    for gi in [g.lo, g.hi] {
        for ti in [tau.lo, tau.hi] {
            for th in [-180f64, 180.0] {
                for q0 in [-0.1, 0.1] {
                    v.push(Case { g: gi, tau: ti, theta0: th.to_radians(), q0 });
                }
            }
        }
    }
    let mut s = Sampler::new(seed);
    let th = Interval::new(-std::f64::consts::PI, std::f64::consts::PI);
    let qi = Interval::new(-0.1, 0.1);
    for _ in 0..50 {
        v.push(Case { g: s.in_interval(g), tau: s.in_interval(tau), theta0: s.in_interval(th), q0: s.in_interval(qi) });
    }
    v
}

struct Tally {
    label: String,
    n: usize,
    converged: usize,
    worst_settling: f64,
    max_delta: f64,
    nan: usize,
    kappa_1: f64,
    rho: f64,
    failures: Vec<(Case, Outcome)>,
}

fn run_box(label: &str, g: Interval, tau: Interval, h: f64, gain_set: i32) -> Tally {
    let cs = cases(g, tau, 9);
    let mut t = Tally {
        label: format!("{label}, h = {h} s, gain_set = {gain_set}"),
        n: cs.len(),
        converged: 0,
        worst_settling: 0.0,
        max_delta: 0.0,
        nan: 0,
        kappa_1: f64::NAN,
        rho: f64::NAN,
        failures: Vec::new(),
    };
    for c in cs {
        let o = fly(g, tau, c, h, 60.0, gain_set);
        t.kappa_1 = o.kappa_1;
        t.rho = o.rho;
        t.converged += o.converged as usize;
        t.nan += o.nan as usize;
        t.worst_settling = t.worst_settling.max(o.settling);
        t.max_delta = t.max_delta.max(o.max_delta_after_1s);
        if !o.converged || o.nan || o.max_delta_after_1s > DELTA_MAX {
            t.failures.push((c, o));
        }
    }
    println!(
        "{}: kappa_sampled_1 = {:.6}, worst spectral radius {:.6}; {}/{} converged within 60 s, worst settling \
         {:.2} s, max |delta| after 1 s {:.3} deg, NaN {}",
        t.label,
        t.kappa_1,
        t.rho,
        t.converged,
        t.n,
        t.worst_settling,
        t.max_delta.to_degrees(),
        t.nan
    );
    t
}

const PAPER: (Interval, Interval) = (Interval::new(1.13, 4.05), Interval::new(2.25, 2.75));
const FAST: (Interval, Interval) = (Interval::new(1.5, 3.5), Interval::new(0.05, 0.15));

#[test]
fn designed_sampled_set_is_safe_and_fast_on_the_paper_box_and_the_fast_box() {
    let jobs = [("paper box", PAPER, 0.01), ("paper box", PAPER, 0.001), ("fast box", FAST, 0.001)];
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let hs: Vec<_> = jobs.iter().map(|(l, b, h)| s.spawn(move || run_box(l, b.0, b.1, *h, 0))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in &tallies {
        assert_eq!(t.n, 66);
        assert!(t.failures.is_empty(), "{}: {:?}", t.label, t.failures);
        assert_eq!(t.converged, t.n, "{}", t.label);
        assert!(t.rho < 1.0 && t.kappa_1 > 0.0, "{}", t.label);
    }
}

/// Measured before the step rule: the memory-less set on the fast box at 10 ms was safe (no NaN,
/// |Δ| ≤ Δ̄) but too slow (the corners needed minutes). Now lv_backstepping refuses that step,
/// naming the longest step it certifies there (about 1.1 ms), which it then accepts.
#[test]
fn fast_box_at_10_ms_memoryless_is_refused_naming_the_longest_step() {
    let (g, tau) = FAST;
    let start = || {
        let bs = Fmu::<BacksteppingFmu>::new();
        for (n, x) in [("G_min", g.lo), ("G_max", g.hi), ("tau_a_min", tau.lo), ("tau_a_max", tau.hi)] {
            bs.set_ok(n, x);
        }
        assert_eq!(bs.set_int("gain_set", 0), OK);
        bs.init(0.0, Some(1.0));
        bs
    };
    let bs = start();
    assert_eq!(bs.step(0.0, 0.01), ERROR);
    bs.assert_error(&["communication step h = 0.01 s is not certified for gain_set = 0", "G in [1.5, 3.5]"]);
    let longest = bs.longest_certified_step();
    println!("fast box, memory-less set: longest certified step {longest} s");
    assert!(longest > 1e-4 && longest < 0.01, "{longest}");
    assert_eq!(start().step(0.0, longest * (1.0 - 1e-4)), OK);
}

/// The scheduled sampled set (gain_set = 2, Δc = −κ1·(Δ − v*(z))): the requirement holds on both
/// boxes at both steps, the fast box at 10 ms included.
#[test]
fn scheduled_sampled_set_meets_the_requirement_on_both_boxes_at_both_steps() {
    let jobs =
        [("paper box", PAPER, 0.01), ("paper box", PAPER, 0.001), ("fast box", FAST, 0.01), ("fast box", FAST, 0.001)];
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let hs: Vec<_> = jobs.iter().map(|(l, b, h)| s.spawn(move || run_box(l, b.0, b.1, *h, 2))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in &tallies {
        assert_eq!(t.n, 66);
        assert!(t.failures.is_empty(), "{}: {:?}", t.label, t.failures);
        assert_eq!(t.converged, t.n, "{}", t.label);
        assert!(t.rho < 1.0 && t.kappa_1 > 0.0, "{}", t.label);
    }
}

/// The lag-aware braking set (gain_set = 3, the default): the requirement holds on both boxes at
/// both steps, like the scheduled set.
#[test]
fn braking_set_meets_the_requirement_on_both_boxes_at_both_steps() {
    let jobs =
        [("paper box", PAPER, 0.01), ("paper box", PAPER, 0.001), ("fast box", FAST, 0.01), ("fast box", FAST, 0.001)];
    let tallies: Vec<Tally> = std::thread::scope(|s| {
        let hs: Vec<_> = jobs.iter().map(|(l, b, h)| s.spawn(move || run_box(l, b.0, b.1, *h, 3))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in &tallies {
        assert_eq!(t.n, 66);
        assert!(t.failures.is_empty(), "{}: {:?}", t.label, t.failures);
        assert_eq!(t.converged, t.n, "{}", t.label);
        assert!(t.rho < 1.0 && t.kappa_1 > 0.0, "{}", t.label);
    }
}

/// `gain_set` is tunable: switching between 0, 2 and 3 after a step re-designs the sampled set
/// for the step in effect (`sampled_rule` follows), at the next evaluation of the outputs.
#[test]
fn switching_between_the_sampled_sets_re_designs() {
    use lv_reference::design::braking::design_braking;
    use lv_reference::design::pd::{design_pd, PdSpecs};
    use lv_reference::design::sampled::{design_sampled_for, design_scheduled};
    // At 1 ms: the memory-less set is certified on the fast box up to about 1.1 ms from 190 deg
    // (design::held_check), the scheduled one up to 0.05 s.
    let (g, tau, h) = (FAST.0, FAST.1, 0.001);
    let pd = design_pd(&PdSpecs::case_study(), g);
    let x = lv_reference::design::held_check::THETA_ERR_DEFAULT;
    let (memoryless, scheduled) =
        (design_sampled_for(pd.kp, pd.kd, g, tau, h, 0.8, x), design_scheduled(pd.kp, pd.kd, g, tau, h, 0.8));
    let bs = Fmu::<BacksteppingFmu>::new();
    for (n, x) in [("G_min", g.lo), ("G_max", g.hi), ("tau_a_min", tau.lo), ("tau_a_max", tau.hi)] {
        bs.set_ok(n, x);
    }
    assert_eq!(bs.set_int("gain_set", 2), OK);
    bs.init(0.0, Some(1.0));
    assert_eq!(bs.step(0.0, h), OK, "{}", bs.last_error());
    assert_eq!((bs.real("kappa_sampled_1"), bs.int("sampled_rule")), (scheduled.kappa_1, 2));
    assert_eq!(bs.set_int("gain_set", 0), OK);
    bs.set_ok("theta", 1.0);
    assert!(bs.real("delta_c").is_finite());
    assert_eq!((bs.real("kappa_sampled_1"), bs.int("sampled_rule")), (memoryless.kappa_1, 0));
    assert_eq!(bs.real("h_design"), h);
    assert_eq!(bs.step(h, h), OK, "{}", bs.last_error());
    assert_eq!(bs.set_int("gain_set", 2), OK);
    assert_eq!(bs.step(2.0 * h, h), OK);
    assert_eq!((bs.real("kappa_sampled_1"), bs.int("sampled_rule")), (scheduled.kappa_1, 2));
    // The braking set (the default): re-designed for the step, certified at it, with its A.
    let braking = design_braking(pd.kp, pd.kd, g, tau, h, 10f64.to_radians(), x);
    assert_eq!(bs.set_int("gain_set", 3), OK);
    assert_eq!(bs.step(3.0 * h, h), OK, "{}", bs.last_error());
    assert_eq!((bs.real("kappa_sampled_1"), bs.int("sampled_rule")), (braking.kappa_1, 3));
    assert_eq!(bs.real("brake_accel"), braking.brake.unwrap().accel);
    // At 10 ms the memory-less set is not certified there: switching to it is refused at the step.
    let bs = Fmu::<BacksteppingFmu>::new();
    for (n, x) in [("G_min", g.lo), ("G_max", g.hi), ("tau_a_min", tau.lo), ("tau_a_max", tau.hi)] {
        bs.set_ok(n, x);
    }
    assert_eq!(bs.set_int("gain_set", 2), OK);
    bs.init(0.0, Some(1.0));
    assert_eq!(bs.step(0.0, 0.01), OK);
    assert_eq!(bs.set_int("gain_set", 0), OK);
    assert_eq!(bs.step(0.01, 0.01), ERROR);
    bs.assert_error(&["not certified for gain_set = 0", "the longest step certified there is"]);
}
