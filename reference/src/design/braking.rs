//! The **lag-aware braking set** (lv_backstepping's `gain_set` = 3, the default) — a named
//! departure from Eq 54, designed here from the box (G̲, Ḡ, τ̲a, τ̄a, Δ̄), the largest attitude
//! error `theta_err_max` and the communication step h.
//!
//! # Why
//! The scheduled set Δc = −κ1·(Δ − v*(z)) with κ1 = 0.8·coth(h/(2τ̲a)) = 360 (paper's box, 10 ms)
//! has a held inner multiplier a − (1 − a)·κ1 ≈ −0.59 (a = e^(−h/τa)): with Δc one step late
//! (libcosim, Ecos) the inner loop z² − a·z + (1 − a)·κ1 has root product (1 − a)·κ1 ≈ 1.6 > 1 and
//! bangs ±Δ̄ at every step. And v*(z) = −arcsin σ(kp Θ̃ + kd Q) switches on the straight line
//! kp Θ̃ + kd Q = 0, i.e. at Q = −(kp/kd)·Θ̃ = 1.36 rad/s from 180 deg: a rate that braking at
//! G̲·sin Δ̄ = 0.196 rad/s² needs 4.7 rad to stop — the stage swings 56-113 deg past Θc.
//!
//! # The law (backstepping in the paper's coordinates)
//! 1. **The virtual control for Δ** brakes on a square-root curve (the proximate time-optimal
//!    servo's idea, Workman; ArduPilot's sqrt_controller): the rate the stage may have at Θ̃ is
//!    Q_ref(Θ̃) = −sgn(Θ̃)·(√(2A|Θ̃| + c²) − c), c = A·kd/kp, and
//!    v*_b(z) = −arcsin σ(kd·(Q − Q_ref(Θ̃)))   (Eq 34 with kd·(Q − Q_ref) for kp Θ̃ + kd Q).
//!    Near z = 0, kd·(Q − Q_ref) = kp Θ̃ + kd Q + O(Θ̃²): the law *is* Eq 34 there, with Eq 59's
//!    kp, kd. Far from it, Q_ref²/(2A) + (kd/kp)·|Q_ref| = |Θ̃|: the stage arrives at a rate it can
//!    stop from at deceleration A with kd/kp seconds to spare.
//! 2. **The lag budget.** A = α·G̲·sin Δ̄ with α = 1/(1 + [`LAG_WEIGHT`]·τ̄a/T), T =
//!    √(theta_err_max/(G̲·sin Δ̄)) the half-turn time at full authority: the slower the actuator
//!    against the turn, the more of the authority is kept for reversing it (paper's box: T =
//!    4.11 s, τ̄a/T = 0.67, α = 0.499, A = 0.0979 rad/s²; G 0.5-0.7, τa 0.5-0.7 s: α = 0.85).
//! 3. **The actuator step** (backstepping through τa·Δ̇ = Δc − Δ, v̇*_b omitted): drive
//!    Δ − v*_b down at the rate (1 + κ1)/τa, Δc = v*_b − κ1·(Δ − v*_b), then the command limit
//!    Δc = sat_Δ̄(…). κ1 = min([`INNER_GAIN_MAX`], [`INNER_STEP_GAIN`]/(1 − e^(−h/τ̲a))): the
//!    inner loop's gain per step (1 − a)·κ1 stays ≤ 0.25, so with Δc one step late
//!    (z² − a·z + (1 − a)·κ1) it is still well damped (root product ≤ 0.25); 10 on the paper's box
//!    (effective actuator τa/11 = 0.25 s).
//!
//! # The deflection lemma (any master)
//! |v*_b| < Δ̄ (Eq 35) and the limit give |Δc| ≤ Δ̄ for every input. Whatever a master does with
//! the commands — applies Δc_k over [t_k, t_k+1) (Gauss-Seidel), Δc_{k−1} (Jacobi: libcosim,
//! Ecos), any older value, or a continuous Δc(t) (Model Exchange) — the actuator receives values
//! in [−Δ̄, Δ̄], and τa·Δ̇ = Δc − Δ keeps Δ in their convex hull with Δ(0): on a held step
//! Δ(t) = Δc + (Δ_k − Δc)·e^(−(t − t_k)/τa) lies between Δ_k and Δc; in continuous time
//! d|Δ|/dt ≤ (Δ̄ − |Δ|)/τa ≤ 0 where |Δ| ≥ Δ̄. So |Δ0| ≤ Δ̄ ⇒ |Δ(t)| ≤ Δ̄ for all t, for every
//! τa > 0, step and box point ([`lemma_holds`] checks it on a given history).
//!
//! # What is kept of Propositions 1-2, what departs
//! Kept: the backstepping structure (v* for Δ, then Δc from Δ − v*), Eq 34's smooth saturation
//! and arcsin (so |v*| < Δ̄), Eq 59's kp, kd (the linearisation at z = 0 is the PD loop of
//! Proposition 1 with a faster actuator τa/(1 + κ1)). Departs: the κ(y) of Eq 54 (here linear in
//! Δ − v*, not in y = (Δ − v*)/β*), the v̇* term of the backstepping step, and the braking curve
//! instead of kp Θ̃ + kd Q — the proof of section 4 does not cover it; its evidence is the held
//! loop linearised at z = 0 (stable with and without the one-step delay on a grid of the box,
//! [`BrakeDesign`]'s radii; margins in `design::margins`), the corner check with Δc one step
//! late (`design::held_check`), and `lvfmu certify` through the FMUs.

use super::margins::spectral_radius;
use super::sampled::{BrakeDesign, SampledDesign, Q_MAX};
use crate::params::Interval;

/// Weight of τ̄a/T in the lag budget α = 1/(1 + LAG_WEIGHT·τ̄a/T).
pub const LAG_WEIGHT: f64 = 1.5;
/// Largest inner gain κ1.
pub const INNER_GAIN_MAX: f64 = 10.0;
/// Largest inner gain per step (1 − e^(−h/τ̲a))·κ1.
pub const INNER_STEP_GAIN: f64 = 0.25;

/// κ1 of the braking set for step h and τ̲a (see the module doc).
pub fn inner_gain(h: f64, tau_lo: f64) -> f64 {
    let one_minus_a = -(-h / tau_lo).exp_m1();
    INNER_GAIN_MAX.min(INNER_STEP_GAIN / one_minus_a)
}

/// The linear feedback K of the braking set at z = 0: Δc = −K·[Θ̃, Q, Δ].
pub fn linear_gains(kp: f64, kd: f64, kappa_1: f64) -> [f64; 3] {
    [(1.0 + kappa_1) * kp, (1.0 + kappa_1) * kd, kappa_1]
}

fn grid(iv: Interval, n: usize, geometric: bool) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1).max(1) as f64;
            if geometric {
                iv.lo * (iv.hi / iv.lo).powf(u)
            } else {
                iv.lerp(u)
            }
        })
        .collect()
}

/// Designs the braking set on the box G ∈ `g`, τa ∈ `tau` for Δ̄ = `delta_max`, step `h` and
/// |Θ̃| ≤ `theta_max` (inputs inside `sampled::check_domain`), with Eq 59's `kp`, `kd`.
pub fn design_braking(
    kp: f64,
    kd: f64,
    g: Interval,
    tau: Interval,
    h: f64,
    delta_max: f64,
    theta_max: f64,
) -> SampledDesign {
    let authority = g.lo * delta_max.sin();
    let turn_time = (theta_max / authority).sqrt();
    let alpha = 1.0 / (1.0 + LAG_WEIGHT * tau.hi / turn_time);
    let accel = alpha * authority;
    let k1 = inner_gain(h, tau.lo);
    let k = linear_gains(kp, kd, k1);
    let (mut worst, mut worst_g, mut worst_tau) = (0.0f64, g.lo, tau.lo);
    let (mut r_in, mut r_late) = (0.0f64, 0.0f64);
    for &gi in &grid(g, 9, false) {
        for &ti in &grid(tau, 9, true) {
            let a = spectral_radius(gi, ti, h, k, false);
            let b = spectral_radius(gi, ti, h, k, true);
            r_in = r_in.max(a);
            r_late = r_late.max(b);
            if a.max(b) > worst {
                (worst, worst_g, worst_tau) = (a.max(b), gi, ti);
            }
        }
    }
    let a = (-h / tau.lo).exp();
    let one_minus_a = -(-h / tau.lo).exp_m1();
    let mut slowest = f64::NEG_INFINITY;
    for &gi in &grid(g, 9, false) {
        for &ti in &grid(tau, 9, true) {
            // Continuous loop τa s³ + (1 + k3) s² + G k2 s + G k1: its largest real part.
            let m = nalgebra::Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, gi, -k[0] / ti, -k[1] / ti, -(1.0 + k[2]) / ti);
            slowest = slowest.max(m.complex_eigenvalues().iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max));
        }
    }
    // Gain margin at z = 0 (one step late): the factor on K before the grid turns unstable.
    let rho_at = |s: f64| {
        let ks = [k[0] * s, k[1] * s, k[2] * s];
        let mut r = 0.0f64;
        for &gi in &grid(g, 5, false) {
            for &ti in &grid(tau, 5, true) {
                r = r.max(spectral_radius(gi, ti, h, ks, true));
            }
        }
        r
    };
    let (mut lo, mut hi) = (1.0, 2.0);
    while rho_at(hi) < 1.0 && hi < 1e6 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..30 {
        let mid = 0.5 * (lo + hi);
        if rho_at(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let decay_rate = -worst.ln() / h;
    let mut kappa = [0.0; 10];
    kappa[0] = k1;
    SampledDesign {
        scheduled: false,
        h,
        kp,
        kd,
        g,
        tau_a: tau,
        margin: INNER_STEP_GAIN,
        theta_max,
        q_max: Q_MAX,
        b_max: 1.0,
        inner_limit: 1.0 / one_minus_a,
        monotone_limit: a / one_minus_a,
        kappa_1: k1,
        kappa,
        limited_by: if k1 == INNER_GAIN_MAX { "inner gain cap" } else { "inner gain per step" },
        spectral_radius_z0: worst,
        worst_g,
        worst_tau_a: worst_tau,
        decay_rate,
        settling_estimate: (theta_max / 1e-3).ln() / decay_rate,
        slowest_pole: slowest,
        inner_multiplier_at_b_max: a - one_minus_a * k1,
        gain_margin_z0: lo,
        brake: Some(BrakeDesign {
            accel,
            alpha,
            turn_time,
            curve_offset: accel * kd / kp,
            radius_in_step: r_in,
            radius_late: r_late,
            delta_max,
        }),
    }
}

/// s0, rad: the excursion past Θc that full braking through the lag cannot avoid from
/// (Θ̃0, Q0, Δ0) at the weakest effectiveness `g` and the slowest actuator `tau` — Δc = ∓Δ̄
/// against Q0 from t = 0, Θ̇ = Q, Q̇ = g·sin(sat Δ), τa·Δ̇ = Δc − Δ, until Q stops. "Past" is the
/// side opposite to Θ̃0 (for Θ̃0 = 0: the side Q0 points to), as the overshoot of a run
/// (`sim::extremes::RunExtremes::overshoot`). 0 when Q0 points away from Θc. Integrated by RK4
/// at 1 ms (the excursion of the paper's worst case, Θ̃0 = 0, Q0 = 0.1 rad/s: 6.91 deg).
pub fn unavoidable_excursion(g: f64, tau: f64, delta_max: f64, theta0: f64, q0: f64, delta0: f64) -> f64 {
    let side = if theta0 != 0.0 { theta0.signum() } else { -q0.signum() };
    // Moving away from Θc (or at rest): nothing is unavoidable.
    if q0 == 0.0 || q0.signum() == side {
        return if theta0 == 0.0 { 0.0 } else { (-side * theta0).max(0.0) };
    }
    let dc = -delta_max * q0.signum();
    let f = |x: [f64; 3]| [x[1], g * crate::nonlin::sat(x[2], delta_max).sin(), (dc - x[2]) / tau];
    let mut x = [theta0, q0, delta0];
    let dt = 1e-3;
    let mut excursion = (-side * theta0).max(0.0);
    for _ in 0..2_000_000 {
        let k1 = f(x);
        let k2 = f([x[0] + 0.5 * dt * k1[0], x[1] + 0.5 * dt * k1[1], x[2] + 0.5 * dt * k1[2]]);
        let k3 = f([x[0] + 0.5 * dt * k2[0], x[1] + 0.5 * dt * k2[1], x[2] + 0.5 * dt * k2[2]]);
        let k4 = f([x[0] + dt * k3[0], x[1] + dt * k3[1], x[2] + dt * k3[2]]);
        for i in 0..3 {
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        excursion = excursion.max(-side * x[0]);
        if x[1].signum() != q0.signum() || x[1] == 0.0 {
            break;
        }
    }
    excursion
}

/// The deflection lemma on one history: commands `dc` (what the actuator received at each step,
/// in order), initial Δ0, τa and step h; true when every |Δ_k| ≤ Δ̄ given every |Δc| ≤ Δ̄ — the
/// exact held solution Δ_{k+1} = Δc + (Δ_k − Δc)·e^(−h/τa).
pub fn lemma_holds(dc: &[f64], delta0: f64, tau: f64, h: f64, delta_max: f64) -> bool {
    let a = (-h / tau).exp();
    let mut d = delta0;
    for &u in dc {
        d = u + (d - u) * a;
        if d.abs() > delta_max {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::BacksteppingLaw;

    const PAPER_G: Interval = Interval::new(1.13, 4.05);
    const PAPER_TAU: Interval = Interval::new(2.25, 2.75);

    #[test]
    fn paper_box_design() {
        let d = design_braking(0.43, 0.99, PAPER_G, PAPER_TAU, 0.01, 10f64.to_radians(), 190f64.to_radians());
        let b = d.brake.unwrap_or_else(|| unreachable!());
        println!("{d:?}");
        assert_eq!(d.kappa_1, INNER_GAIN_MAX);
        assert!((b.alpha - 0.50).abs() < 0.02, "{b:?}");
        assert!(b.radius_in_step < 1.0 && b.radius_late < 1.0, "{b:?}");
        // Inner gain per step ≤ 0.25 everywhere in the domain.
        for (h, t) in [(0.05, 0.02), (0.01, 0.05), (1e-4, 5.0)] {
            let k = inner_gain(h, t);
            assert!(k * -(-h / t).exp_m1() <= INNER_STEP_GAIN * (1.0 + 1e-12) && k > 0.0);
        }
    }

    /// The law is Eq 34's linearisation near z = 0 and |Δc| ≤ Δ̄ everywhere.
    #[test]
    fn braking_law_near_zero_and_bounded() {
        let mut kappa = [0.0; 10];
        kappa[0] = 10.0;
        let l = BacksteppingLaw { kp: 0.43, kd: 0.99, kappa, delta_max: 10f64.to_radians() };
        let a = 0.098;
        let (e, q) = (1e-7, -2e-7);
        let r = l.braking_arg(e, q, a);
        assert!((r - (0.43 * e + 0.99 * q)).abs() < 1e-12, "{r}");
        for i in -40..=40 {
            for j in -20..=20 {
                for dd in [-0.17, 0.0, 0.1] {
                    let dc = l.delta_c_braking(i as f64 * 0.1, j as f64 * 0.05, dd, a);
                    assert!(dc.abs() <= l.delta_max, "{dc}");
                }
            }
        }
        // The gradient against finite differences away from the limit.
        let (e, q, d) = (0.01, 0.002, 0.001);
        let gr = l.delta_c_braking_gradient(e, q, d, a);
        let hh = 1e-7;
        let fd = [
            (l.delta_c_braking(e + hh, q, d, a) - l.delta_c_braking(e - hh, q, d, a)) / (2.0 * hh),
            (l.delta_c_braking(e, q + hh, d, a) - l.delta_c_braking(e, q - hh, d, a)) / (2.0 * hh),
            (l.delta_c_braking(e, q, d + hh, a) - l.delta_c_braking(e, q, d - hh, a)) / (2.0 * hh),
        ];
        for i in 0..3 {
            assert!((gr[i] - fd[i]).abs() < 1e-5 * (1.0 + fd[i].abs()), "{gr:?} {fd:?}");
        }
    }

    /// The step rule's corners (design::held_check), Δc in its step and one step late, on the
    /// paper's box and on a fast vehicle's, at 10 ms and 50 ms: certified; and the scheduled set
    /// one step late on the paper's box chatters (its Δc reverses at almost every step).
    #[test]
    fn corners_pass_in_step_and_one_step_late() {
        use crate::design::held_check::{check_held, SampledLaw};
        let x = 190f64.to_radians();
        let dm = 10f64.to_radians();
        for (g, tau, kp, kd) in
            [(PAPER_G, PAPER_TAU, 0.43, 0.99), (Interval::new(0.5, 0.7), Interval::new(0.5, 0.7), 0.98, 2.24)]
        {
            for h in [0.01, 0.05] {
                let d = design_braking(kp, kd, g, tau, h, dm, x);
                let law = SampledLaw {
                    law: BacksteppingLaw { kp, kd, kappa: d.kappa, delta_max: dm },
                    scheduled: false,
                    limit: true,
                    brake: d.brake.map(|b| b.accel),
                };
                let c = check_held(&law, g, tau, h, x);
                println!("braking set, G {g:?}, tau {tau:?}, h = {h}: {}", c.describe());
                assert!(c.certified, "{c:?}");
                assert_eq!(c.runs.iter().filter(|r| r.late).count(), 12);
                assert!(c.worst.settling_time < 30.0, "{c:?}");
            }
        }
    }

    #[test]
    fn unavoidable_excursion_of_the_worst_case() {
        let s = unavoidable_excursion(1.13, 2.75, 10f64.to_radians(), 0.0, 0.1, 0.0).to_degrees();
        println!("s0(0, 0.1 rad/s) = {s:.3} deg");
        assert!((s - 6.91).abs() < 0.01, "{s}");
        // Pointing away: 0; far away and pointing towards: 0 (it can stop in time).
        assert_eq!(unavoidable_excursion(1.13, 2.75, 0.1745, 1.0, 0.1, 0.0), 0.0);
        assert_eq!(unavoidable_excursion(1.13, 2.75, 0.1745, 3.0, -0.1, 0.0), 0.0);
        // Close and pointing towards: more than with Θ̃0 = 0 minus the distance.
        let e = unavoidable_excursion(1.13, 2.75, 0.1745, 0.02, -0.1, 0.0);
        assert!(e > 0.0 && (e - (s.to_radians() - 0.02)).abs() < 1e-3, "{e}");
    }

    /// The lemma: commands within Δ̄ keep Δ within Δ̄ whatever their order or delay; one
    /// command beyond breaks it (the check can fail).
    #[test]
    fn deflection_lemma_on_histories() {
        let dm = 10f64.to_radians();
        let cmds: Vec<f64> = (0..2000).map(|k| if (k / 7) % 2 == 0 { dm } else { -dm }).collect();
        let late: Vec<f64> = std::iter::once(0.0).chain(cmds.iter().copied()).collect();
        for tau in [0.02, 0.5, 2.75] {
            for h in [1e-4, 0.01, 0.05] {
                assert!(lemma_holds(&cmds, dm, tau, h, dm));
                assert!(lemma_holds(&late, -dm, tau, h, dm));
            }
        }
        let mut bad = cmds.clone();
        bad[100] = 3.0 * dm;
        assert!(!lemma_holds(&bad, 0.0, 0.02, 0.05, dm));
    }
}
