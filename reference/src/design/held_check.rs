//! Certifying a sampled gain set on its box **with the held loop itself**: the rule by which
//! lv_backstepping accepts a communication step, `lvfmu design --box … --step …` designs and
//! `lvfmu monte-carlo --step …` runs.
//!
//! The sampled design (`design::sampled`) chooses κ1 from the loop linearised at z = 0 and from
//! the held inner loop's stability; neither says how long the *nonlinear* held loop takes from a
//! large attitude error (measured on the paper's box at h = 0.05 s: no memory-less κ1 converges
//! within 60 s from the I3 corners). So a set is **certified** on (box, h) when the held loop of
//! the design model — Θ̇ = Q, Q̇ = G·sin(sat Δ) (Eq 3, Eq 4 with constant G, Eq 5), the actuator
//! τa·Δ̇ = Δc − Δ (Eq 6) with Δc computed at t_k = k·h and held — meets the case study's
//! regulation criterion (Figs 3 and 6: within 1e-3 rad and 1e-3 rad/s over the last 10 s of
//! 60 s, i.e. settled by 50 s) and keeps |Δ| ≤ Δ̄, from every **corner**: G ∈ {G̲, (G̲ + Ḡ)/2, Ḡ},
//! τa ∈ {τ̲a, τ̄a}, Θ̃0 = ±`theta0_max`, Q0 = ±[`Q0_MAX`]. The law and the plant are odd in
//! (Θ̃, Q, Δ), so (−Θ̃0, −Q0) mirrors (Θ̃0, Q0): 12 runs cover the 24 corners.
//!
//! Integration: Δ is exact on each held step, Δ(t) = Δc + (Δ_k − Δc)·e^(−(t − t_k)/τa), monotone
//! between Δ_k and Δc — so max |Δ| over the run is the maximum at the communication points —, and
//! (Θ, Q) by the classical Runge–Kutta rule on sub-steps no longer than τa/4 (Q̇ depends on t only
//! through Δ(t): Simpson's rule for Q, two sine evaluations a sub-step). A run stops early once
//! |Θ̃|, |Q| and |Δ| are all below 1e-9 (the linearised loop is contracting there: nothing can
//! leave the 1e-3 tube again), and fails at a non-finite value or |Θ̃| > 1e3 rad.
//!
//! This is evidence on the corners of the design model, not a proof over the box; `lvfmu
//! certify` adds the Monte Carlo, the worst-case search and the full plant through the FMUs.

use serde::Serialize;

use crate::autopilot::{limit_command, BacksteppingLaw};
use crate::nonlin::sat;
use crate::params::Interval;

/// The default largest attitude error the sets are certified from, rad: 190 deg — the case
/// study's I4 starts at |Θ0 − Θc(0)| ≤ 180 + 10 deg.
pub const THETA_ERR_DEFAULT: f64 = 190.0f64.to_radians();
/// Largest |Q0| of the corners, rad/s (the case study's Q0 range, sets I1-I4).
pub const Q0_MAX: f64 = 0.1;
/// Length of a check run, s, and of its final window, s; the tolerance on |Θ̃| and |Q| in the
/// window (rad, rad/s): the case study's regulation criterion.
pub const T_RUN: f64 = 60.0;
pub const WINDOW: f64 = 10.0;
pub const TOL: f64 = 1e-3;

/// A sampled law as the FMU flies it.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledLaw {
    /// kp, kd, κ1 (κ2..κ10 = 0 for the sampled sets) and Δ̄.
    pub law: BacksteppingLaw,
    /// Δc = −κ(Δ − v*(z)) (scheduled) instead of −κ(y).
    pub scheduled: bool,
    /// The command limit |Δc| ≤ Δ̄ ([`crate::autopilot::LimitedBackstepping`]).
    pub limit: bool,
    /// The lag-aware braking set (`design::braking`) with this deceleration A, rad/s²: Δc =
    /// sat_Δ̄(v*_b − κ1·(Δ − v*_b)) (always limited). Its corners are also run with Δc one step
    /// late ([`CornerRun::late`]).
    pub brake: Option<f64>,
}

impl SampledLaw {
    /// Δc at Θ̃, Q, Δ.
    pub fn delta_c(&self, theta_err: f64, q: f64, delta: f64) -> f64 {
        if let Some(a) = self.brake {
            return self.law.delta_c_braking(theta_err, q, delta, a);
        }
        let dc = if self.scheduled {
            self.law.delta_c_scheduled(theta_err, q, delta)
        } else {
            self.law.delta_c(theta_err, q, delta)
        };
        if self.limit {
            limit_command(dc, self.law.delta_max)
        } else {
            dc
        }
    }
}

/// One corner run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CornerRun {
    pub g: f64,
    pub tau_a: f64,
    pub theta0: f64,
    pub q0: f64,
    /// Δc reached the plant one step late (the Jacobi masters libcosim and Ecos).
    pub late: bool,
    /// Last communication time with |Θ̃| > [`TOL`] or |Q| > [`TOL`], s (∞: failed).
    pub settling_time: f64,
    /// max |Δ| at the communication points (= over the run, see the module doc), rad.
    pub max_abs_delta: f64,
    /// Settled by T_RUN − WINDOW with |Δ| ≤ Δ̄ all along.
    pub passed: bool,
}

/// The verdict of [`check_held`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldCheck {
    pub h: f64,
    pub theta0_max: f64,
    pub q0_max: f64,
    pub delta_max: f64,
    pub runs: Vec<CornerRun>,
    /// Every corner passed.
    pub certified: bool,
    /// The corner with the longest settling time (the first failed one if any failed).
    pub worst: CornerRun,
}

impl HeldCheck {
    /// One line for logs and messages.
    pub fn describe(&self) -> String {
        let w = &self.worst;
        format!(
            "{} of {} corners pass (settled by {} s with |delta| <= {:.4} rad); worst: G = {:.4} s^-2, tau_a = {:.4} \
             s, theta_err0 = {:.4} rad, q0 = {} rad/s: settling {:.2} s, max |delta| {:.4} rad",
            self.runs.iter().filter(|r| r.passed).count(),
            self.runs.len(),
            T_RUN - WINDOW,
            self.delta_max,
            w.g,
            w.tau_a,
            w.theta0,
            w.q0,
            w.settling_time,
            w.max_abs_delta
        )
    }
}

/// Runs the held loop of `law` with step `h` from every corner of the box G ∈ `g`, τa ∈ `tau`
/// (τ̲a > 0), |Θ̃0| = `theta0_max`, |Q0| = [`Q0_MAX`] (see the module doc).
pub fn check_held(law: &SampledLaw, g: Interval, tau: Interval, h: f64, theta0_max: f64) -> HeldCheck {
    let mut runs = Vec::with_capacity(12);
    for gi in [g.lo, 0.5 * (g.lo + g.hi), g.hi] {
        for ti in [tau.lo, tau.hi] {
            for q0 in [Q0_MAX, -Q0_MAX] {
                runs.push(corner_run(law, gi, ti, h, theta0_max, q0, false));
                if law.brake.is_some() {
                    runs.push(corner_run(law, gi, ti, h, theta0_max, q0, true));
                }
            }
        }
    }
    let certified = runs.iter().all(|r| r.passed);
    let worst = runs
        .iter()
        .copied()
        .find(|r| !r.passed)
        .or_else(|| runs.iter().copied().max_by(|a, b| a.settling_time.total_cmp(&b.settling_time)))
        .unwrap_or(CornerRun {
            g: g.lo,
            tau_a: tau.lo,
            theta0: theta0_max,
            q0: Q0_MAX,
            late: false,
            settling_time: f64::INFINITY,
            max_abs_delta: f64::NAN,
            passed: false,
        });
    HeldCheck { h, theta0_max, q0_max: Q0_MAX, delta_max: law.law.delta_max, runs, certified, worst }
}

fn corner_run(law: &SampledLaw, g: f64, tau: f64, h: f64, theta0: f64, q0: f64, late: bool) -> CornerRun {
    let dm = law.law.delta_max;
    let steps = (T_RUN / h).round().max(1.0) as usize;
    let sub = SubSteps::new(h, tau, (h / (0.25 * tau)).ceil().max(1.0) as usize);
    let (mut th, mut q, mut d) = (theta0, q0, 0.0f64);
    let mut max_d = 0.0f64;
    let mut settle = 0.0;
    let mut failed = false;
    // The command the plant receives: this step's, or (late) the previous step's.
    let mut held = law.delta_c(th, q, d);
    for k in 0..steps {
        let t = k as f64 * h;
        if th.abs() > TOL || q.abs() > TOL {
            settle = t;
        }
        if th.abs() < 1e-9 && q.abs() < 1e-9 && d.abs() < 1e-9 {
            break;
        }
        let now = law.delta_c(th, q, d);
        let dc = if late { std::mem::replace(&mut held, now) } else { now };
        if !dc.is_finite() {
            failed = true;
            break;
        }
        (th, q, d) = held_step([th, q, d], dc, g, dm, &sub);
        max_d = max_d.max(d.abs());
        if !(th.is_finite() && q.is_finite()) || th.abs() > 1e3 {
            failed = true;
            break;
        }
    }
    let settling_time = if failed { f64::INFINITY } else { settle };
    let passed = !failed && settling_time <= T_RUN - WINDOW && max_d <= dm * (1.0 + 1e-12);
    CornerRun { g, tau_a: tau, theta0, q0, late, settling_time, max_abs_delta: max_d, passed }
}

/// `n` sub-steps of a held step h with actuator lag τa.
struct SubSteps {
    n: usize,
    hs: f64,
    /// e^(−hs/τa), e^(−hs/(2τa)).
    decay: f64,
    half: f64,
}

impl SubSteps {
    fn new(h: f64, tau: f64, n: usize) -> Self {
        let hs = h / n as f64;
        SubSteps { n, hs, decay: (-hs / tau).exp(), half: (-0.5 * hs / tau).exp() }
    }
}

/// One held step from [Θ̃, Q, Δ] with command `dc`: Δ exact, (Θ̃, Q) by RK4 on the sub-steps.
fn held_step(x: [f64; 3], dc: f64, g: f64, dm: f64, sub: &SubSteps) -> (f64, f64, f64) {
    let [mut th, mut q, mut d] = x;
    let hs = sub.hs;
    let mut s0 = g * sat(d, dm).sin();
    for _ in 0..sub.n {
        let d_mid = dc + (d - dc) * sub.half;
        let d_end = dc + (d - dc) * sub.decay;
        let s_mid = g * sat(d_mid, dm).sin();
        let s1 = g * sat(d_end, dm).sin();
        th += hs * q + hs * hs / 6.0 * (s0 + 2.0 * s_mid);
        q += hs / 6.0 * (s0 + 4.0 * s_mid + s1);
        d = d_end;
        s0 = s1;
    }
    (th, q, d)
}

/// The longest step in [`lo`, `hi`] at which `law_for(h)` (the set designed for h) passes
/// [`check_held`] on the box, by bisection on ln h (12 halvings: resolution 2.4e-4 of
/// ln(hi/lo), 0.15 % of h on [1e-4, 0.05]); `None` when it fails already at `lo`. Assumes a set designed for a shorter step
/// is not worse (true of the measured cases; the FMU re-checks the step it is given).
pub fn longest_certified_step(
    law_for: impl Fn(f64) -> SampledLaw,
    g: Interval,
    tau: Interval,
    theta0_max: f64,
    lo: f64,
    hi: f64,
) -> Option<f64> {
    let ok = |h: f64| check_held(&law_for(h), g, tau, h, theta0_max).certified;
    if ok(hi) {
        return Some(hi);
    }
    if !ok(lo) {
        return None;
    }
    let (mut a, mut b) = (lo.ln(), hi.ln());
    for _ in 0..12 {
        let m = 0.5 * (a + b);
        if ok(m.exp()) {
            a = m;
        } else {
            b = m;
        }
    }
    Some(a.exp())
}

/// The refusal's ending: "the longest step certified there is …" or, when none is (`None`),
/// "no step in [lo, h] s is certified there (`hint`)".
pub fn longest_step_text(longest: Option<f64>, lo: f64, h: f64, hint: &str) -> String {
    match longest {
        Some(x) => format!("the longest step certified there is {x:.4e} s"),
        None => format!("no step in [{lo}, {h}] s is certified there ({hint})"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::sampled::{design_sampled_for, design_scheduled};

    const PAPER_G: Interval = Interval::new(1.13, 4.05);
    const PAPER_TAU: Interval = Interval::new(2.25, 2.75);

    fn law(kappa_1: f64, scheduled: bool, limit: bool) -> SampledLaw {
        let mut kappa = [0.0; 10];
        kappa[0] = kappa_1;
        SampledLaw {
            law: BacksteppingLaw { kp: 0.43, kd: 0.99, kappa, delta_max: 10f64.to_radians() },
            scheduled,
            limit,
            brake: None,
        }
    }

    /// The sub-stepped integration agrees with a 32 times finer one over 10 s (the limited
    /// scheduled set on its own box, from 172 deg) of held steps.
    #[test]
    fn integration_converges_with_sub_steps() {
        let l = law(design_scheduled(0.43, 0.99, PAPER_G, PAPER_TAU, 0.05, 0.8).kappa_1, true, true);
        let (g, tau, h) = (2.0, 2.25, 0.05);
        let run = |n: usize| {
            let sub = SubSteps::new(h, tau, n);
            let mut x = [3.0, 0.1, 0.0];
            for _ in 0..200 {
                let dc = l.delta_c(x[0], x[1], x[2]);
                let (a, b, c) = held_step(x, dc, g, l.law.delta_max, &sub);
                x = [a, b, c];
            }
            x
        };
        // n = 1 is what corner_run takes at τa = 2.25 s, h = 0.05 s.
        let (coarse, fine) = (run(1), run(32));
        println!("after 10 s: {coarse:?} (1 sub-step) vs {fine:?} (32)");
        for i in 0..3 {
            assert!((coarse[i] - fine[i]).abs() < 1e-6 * (1.0 + fine[i].abs()), "{coarse:?} {fine:?}");
        }
    }

    /// Measured facts of the paper's box: the limited scheduled set passes up to 0.05 s from
    /// 190 deg; the memory-less set (limited or not) fails at 0.05 s; without the limit the
    /// actuator state leaves Δ̄ (so R1 fails even where the loop settles).
    #[test]
    fn paper_box_verdicts() {
        let x = 190f64.to_radians();
        for h in [0.001, 0.01, 0.05] {
            let s = design_scheduled(0.43, 0.99, PAPER_G, PAPER_TAU, h, 0.8);
            let c = check_held(&law(s.kappa_1, true, true), PAPER_G, PAPER_TAU, h, x);
            println!("scheduled, limited, h = {h}: {}", c.describe());
            assert!(c.certified, "{c:?}");
            assert!(c.runs.iter().all(|r| r.max_abs_delta <= 10f64.to_radians()));
            let open = check_held(&law(s.kappa_1, true, false), PAPER_G, PAPER_TAU, h, x);
            println!("scheduled, unlimited, h = {h}: {}", open.describe());
            assert!(!open.certified && open.runs.iter().any(|r| r.max_abs_delta > 12f64.to_radians()));
        }
        let m = design_sampled_for(0.43, 0.99, PAPER_G, PAPER_TAU, 0.05, 0.8, x);
        let c = check_held(&law(m.kappa_1, false, true), PAPER_G, PAPER_TAU, 0.05, x);
        println!("memory-less, limited, h = 0.05: {}", c.describe());
        assert!(!c.certified);
    }

    #[test]
    fn longest_step_of_the_memoryless_set_is_found_by_bisection() {
        let x = 190f64.to_radians();
        let law_for = |h: f64| law(design_sampled_for(0.43, 0.99, PAPER_G, PAPER_TAU, h, 0.8, x).kappa_1, false, true);
        let h = longest_certified_step(law_for, PAPER_G, PAPER_TAU, x, 1e-3, 0.05);
        println!("memory-less limited set, paper box: longest certified step {h:?}");
        let h = h.unwrap_or(0.0);
        assert!(h > 1e-3 && h < 0.05);
        assert!(check_held(&law_for(h), PAPER_G, PAPER_TAU, h, x).certified);
        assert!(!check_held(&law_for(h * 1.01), PAPER_G, PAPER_TAU, h * 1.01, x).certified);
    }
}
