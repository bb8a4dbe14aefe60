//! A backstepping gain set for the **sampled** loop: Δc computed from Θ, Q, Δ at the
//! communication points t_k = k·h and held over [t_k, t_k + h) — what a co-simulation master does.
//!
//! The paper's κ (up to 1e98) only work in continuous time: with the command held over h, the
//! inner loop Δ → y → Δc multiplies the deviation Δ − v* every step by
//!   m(z) = a − (1 − a)·κ'(y)/β*(z),        a = e^(−h/τa),   1/β*(z) = (1 + ‖z‖²)² (Eq 47),
//! and |m| < 1 needs κ'(y)/β* < (1 + a)/(1 − a) = coth(h/(2τa)) ≈ 2τa/h — against κ1 = 2e11.
//!
//! # Method
//! Keep the law Δc = −κ(y) of Eq 54, Eq 55 and its y, with a linear κ(y) = κ1·y (κ2..κ10 = 0,
//! still odd and of class K∞). Two facts fix κ1:
//!
//! 1. **Safety at large ‖z‖** (the nonlinear part). 1/β*(z) grows to B̄ = (1 + Θ̃max² + Qmax²)²
//!    = 123.6 (Θ̃max = π, Qmax = 0.5 rad/s) along the transients from |Θ̃0| ≤ 180 deg, so the
//!    held inner loop stays stable (|m| < 1) in the whole set only if
//!    κ1 < κ̄ = coth(h/(2τ̲a))/B̄ (the worst τa is the smallest). The design takes at most
//!    `margin`·κ̄ (inner multiplier at B̄ then m = a − margin·(1 + a) ∈ [−margin, 1 − 2·margin]:
//!    −0.6 for margin 0.8 and h ≪ τ̲a, oscillating but contracting). [`design_sampled_for`] takes a smaller Θ̃max (the FMU's
//!    `theta_err_max`): larger κ̄, faster, but no longer safe from larger attitude errors.
//! 2. **Speed near z = 0** (the linear part). The ZOH discretisation of the 3-state loop
//!    (Θ̃, Q, Δ), Δc = −κ1·(Δ + kp Θ̃ + kd Q) (y linearised at z = 0), has a spectral radius
//!    ρ(κ1; G, τa); the design minimises the worst ρ over a 9 × 9 grid of (G, τa) in the box
//!    (τa geometrically spaced) for κ1 in (0, margin·κ̄] (log grid of 161 points, then a golden-
//!    section refinement when the minimum is inside).
//!
//! Usually ρ still decreases at the cap, so κ1 = margin·κ̄ ([`SampledDesign::limited_by`]).
//! Near z = 0 the held Δ only reaches κ1/(1 + κ1) of v* (the inner loop's DC gain), so a small
//! κ̄ — fast actuator with a long step, h/τ̲a large — makes the outer loop slow: the price of
//! safety from Θ̃0 = 180 deg with this law. [`SampledDesign::settling_estimate`] is
//! ln(π/1e-3)/rate with rate = −ln(ρ)/h: about the time to bring Θ̃ from π to 1e-3 rad.
//! Measured (nonlinear loop, tests): the paper's box converges from every corner within 60 s
//! at 10 ms and 1 ms; the fast box τa ∈ [0.05, 0.15] s, G ∈ [1.5, 3.5] s⁻² at 1 ms, but
//! **not at 10 ms** (κ̄ = 0.081: the loop is safe but needs minutes) — the scheduled set below does.
//!
//! # The scheduled sampled set ([`design_scheduled`]) — a named departure
//! **Departure from Eq 54 for the sampled set** (not for the paper's κ, which stay as printed):
//! κ(y, z) = κ1·β*(z)·y, i.e. Δc = −κ1·(Δ − v*(z))
//! ([`BacksteppingLaw::delta_c_scheduled`](crate::autopilot::BacksteppingLaw::delta_c_scheduled);
//! the FMU's `gain_set` = 2). The gain now depends on z as well as on y, so it is no longer
//! the memory-less κ(y) of Proposition 2, and the proof of section 4 does not cover it. Its held
//! inner multiplier a − (1 − a)·κ1 does not depend on z: B̄ = 1, κ̄ = coth(h/(2τ̲a)), and κ1 up
//! to margin·κ̄ is safe for every attitude error — about 1/B̄ = 124 times the memory-less cap.
//! The linearisation at z = 0 is the same (β*(0) = 1), so κ1 comes from the same search.
//! Measured (margin 0.8, Eq 59 gains on the box, 9 × 9 grid):
//!
//! | box | h | memory-less κ1, worst ρ | scheduled κ1, worst ρ |
//! |---|---|---|---|
//! | paper (G 1.13-4.05, τa 2.25-2.75 s) | 10 ms | 2.9116, 0.996692 | 360.00, 0.995016 |
//! | paper | 1 ms | 29.115, 0.999501 | 3600.0, 0.999500 |
//! | fast (G 1.5-3.5, τa 0.05-0.15 s) | 10 ms | 0.064917, 0.999678 | 8.0266, 0.995016 |
//! | fast | 1 ms | 0.64703, 0.999780 | 80.003, 0.999447 |
//!
//! In every case ρ still falls at the cap (κ1 = margin·κ̄; the z = 0 loop itself turns unstable
//! at κ̄, gain margin 1/margin = 1.25). The steady-state fraction κ1/(1 + κ1) of v* that the held
//! Δ reaches scales the effective PD gains of the outer loop near z = 0: on the fast box at 10 ms
//! (κ1 = 8.03, fraction 0.889) the worst decay rate is −ln(ρ)/h = 0.4999/s, which is the slowest
//! pole of the continuous PD loop Θ̈ = −G·0.889·(kp Θ̃ + kd Q) at G̲ (0.498/s); with Δ = v*
//! exactly the PD loop's slowest pole over the box is 0.556/s (at Ḡ): the fraction costs about
//! 10 % of the decay rate there, and nothing where κ1 is large (paper box: κ1 = 360). The design
//! does not compensate it (it is inside the ρ it minimises); through the FMUs every corner and
//! 50 random points of both boxes converge within 60 s at 10 ms and 1 ms with it
//! (`fmu-tests/tests/fmu_suites/design_box.rs`).
//!
//! Supported domain ([`check_domain`]): τa in [0.02, 5] s, G in [0.1, 20] s⁻², h in
//! [1e-4, 0.05] s.

use nalgebra::{Matrix3, RowVector3, Vector3};
use serde::Serialize;

use super::margins::zoh;
use crate::params::{Interval, ParamError};

/// The supported range of G, s⁻².
pub const G_DOMAIN: Interval = Interval::new(0.1, 20.0);
/// The supported range of τa, s.
pub const TAU_A_DOMAIN: Interval = Interval::new(0.02, 5.0);
/// The supported range of the communication step h, s.
pub const H_DOMAIN: Interval = Interval::new(1e-4, 0.05);
/// Θ̃max, rad, and Qmax, rad/s, of B̄.
pub const THETA_MAX: f64 = std::f64::consts::PI;
pub const Q_MAX: f64 = 0.5;

/// The sampled-loop design and its margins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampledDesign {
    /// `false`: the memory-less set κ(y) = κ1·y (B̄ = (1 + Θ̃max² + Qmax²)²); `true`: the scheduled
    /// set Δc = −κ1·(Δ − v*(z)) ([`design_scheduled`]; B̄ = 1).
    pub scheduled: bool,
    /// Communication step the gain set is designed for, s.
    pub h: f64,
    pub kp: f64,
    pub kd: f64,
    /// The box.
    pub g: Interval,
    pub tau_a: Interval,
    /// Safety factor on the inner-loop stability limit κ̄ (0 < margin < 1).
    pub margin: f64,
    /// Θ̃max, rad, and Qmax, rad/s, defining B̄.
    pub theta_max: f64,
    pub q_max: f64,
    /// B̄ = (1 + Θ̃max² + Qmax²)².
    pub b_max: f64,
    /// κ̄ = coth(h/(2τ̲a))/B̄: the largest κ1 with a stable held inner loop at B̄.
    pub inner_limit: f64,
    /// e^(−h/τ̲a)/(1 − e^(−h/τ̲a))/B̄: the largest κ1 with a monotone held inner loop at B̄ (the
    /// former design rule, for comparison).
    pub monotone_limit: f64,
    /// The designed κ1 (= `kappa[0]`).
    pub kappa_1: f64,
    /// κ1..κ10 (only κ1 ≠ 0).
    pub kappa: [f64; 10],
    /// `"inner-loop stability at B̄"` (κ1 = margin·κ̄) or `"minimum of the spectral radius"`.
    pub limited_by: &'static str,
    /// Largest spectral radius of the sampled closed loop at z = 0 over the (G, τa) grid, and
    /// where it is reached.
    pub spectral_radius_z0: f64,
    pub worst_g: f64,
    pub worst_tau_a: f64,
    /// −ln(ρ)/h, 1/s, and ln(Θ̃max/1e-3)/rate, s (see the module doc).
    pub decay_rate: f64,
    pub settling_estimate: f64,
    /// Largest real part of the continuous-time closed-loop poles at z = 0 over the box, 1/s.
    pub slowest_pole: f64,
    /// Inner multiplier e^(−h/τ̲a) − (1 − e^(−h/τ̲a))·κ1·B̄ at B̄ (in (−1, 1)).
    pub inner_multiplier_at_b_max: f64,
    /// Gain margin of κ1 at z = 0: the factor by which κ1 can grow before the sampled loop at
    /// z = 0 loses stability somewhere in the box.
    pub gain_margin_z0: f64,
    /// The lag-aware braking set's own numbers (`design::braking`, gain_set = 3); None for the
    /// memory-less and scheduled sets.
    pub brake: Option<BrakeDesign>,
}

/// What the braking design (`design::braking`, gain_set = 3) adds to a [`SampledDesign`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrakeDesign {
    /// A, rad/s²: the deceleration of the braking curve.
    pub accel: f64,
    /// α = A/(G̲·sin Δ̄).
    pub alpha: f64,
    /// T = √(theta_err_max/(G̲·sin Δ̄)), s.
    pub turn_time: f64,
    /// c = A·kd/kp, rad/s.
    pub curve_offset: f64,
    /// Worst spectral radius of the linearised held loop over the grid, Δc in its step and one
    /// step late.
    pub radius_in_step: f64,
    pub radius_late: f64,
    /// Δ̄ the design is for, rad.
    pub delta_max: f64,
}

/// Refuses a box or a step outside the supported domain (or an empty box), naming the
/// quantity: `G_min`, `G_max`, `tau_a_min`, `tau_a_max` or `h`.
pub fn check_domain(g: Interval, tau: Interval, h: f64) -> Result<(), ParamError> {
    let within = |name: &'static str, x: f64, d: Interval, unit: &str| -> Result<(), ParamError> {
        if x.is_finite() && d.contains(x) {
            Ok(())
        } else {
            Err(ParamError {
                name,
                value: x,
                allowed: format!("{} ≤ {name} ≤ {} {unit} (the domain of the sampled-loop design)", d.lo, d.hi),
            })
        }
    };
    within("G_min", g.lo, G_DOMAIN, "s^-2")?;
    within("G_max", g.hi, G_DOMAIN, "s^-2")?;
    if g.lo > g.hi {
        return Err(ParamError { name: "G_min", value: g.lo, allowed: format!("G_min ≤ G_max = {}", g.hi) });
    }
    within("tau_a_min", tau.lo, TAU_A_DOMAIN, "s")?;
    within("tau_a_max", tau.hi, TAU_A_DOMAIN, "s")?;
    if tau.lo > tau.hi {
        return Err(ParamError {
            name: "tau_a_min",
            value: tau.lo,
            allowed: format!("tau_a_min ≤ tau_a_max = {} s", tau.hi),
        });
    }
    within("h", h, H_DOMAIN, "s")
}

/// Linearisation at z = 0 of plant (Eq 13-Eq 15) + law (Eq 54, Eq 55, κ = κ1 y): states [Θ̃, Q, Δ].
fn continuous_matrix(g: f64, tau: f64, kp: f64, kd: f64, k1: f64) -> Matrix3<f64> {
    // y ≈ Δ + kp Θ̃ + kd Q near 0 (σ'(0) = 1, arcsin' (0) = 1, β* = 1).
    Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, g, -k1 * kp / tau, -k1 * kd / tau, -(1.0 + k1) / tau)
}

fn closed(ad: &Matrix3<f64>, bd: &Vector3<f64>, kp: f64, kd: f64, k1: f64) -> Matrix3<f64> {
    ad + bd * RowVector3::new(-k1 * kp, -k1 * kd, -k1)
}

fn spectral_radius(m: &Matrix3<f64>) -> f64 {
    m.complex_eigenvalues().iter().map(|c| c.norm()).fold(0.0, f64::max)
}

fn max_real(m: &Matrix3<f64>) -> f64 {
    m.complex_eigenvalues().iter().map(|c| c.re).fold(f64::NEG_INFINITY, f64::max)
}

fn grid(iv: Interval, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| iv.lerp(i as f64 / (n - 1).max(1) as f64))
}

/// Geometric grid (τa spans up to two decades).
fn geo_grid(iv: Interval, n: usize) -> impl Iterator<Item = f64> {
    let r = iv.hi / iv.lo;
    (0..n).map(move |i| iv.lo * r.powf(i as f64 / (n - 1).max(1) as f64))
}

/// The (G, τa) grid with its ZOH matrices.
struct Grid {
    pts: Vec<(f64, f64, Matrix3<f64>, Vector3<f64>)>,
}

impl Grid {
    fn new(g: Interval, tau: Interval, h: f64) -> Self {
        let mut pts = Vec::with_capacity(81);
        for gi in grid(g, 9) {
            for ti in geo_grid(tau, 9) {
                let (ad, bd) = zoh(gi, ti, h);
                pts.push((gi, ti, ad, bd));
            }
        }
        Grid { pts }
    }
    /// Worst spectral radius and where.
    fn worst(&self, kp: f64, kd: f64, k1: f64) -> (f64, f64, f64) {
        let mut w = (0.0, f64::NAN, f64::NAN);
        for (g, t, ad, bd) in &self.pts {
            let r = spectral_radius(&closed(ad, bd, kp, kd, k1));
            // A NaN radius counts as unstable.
            let r = if r.is_nan() { f64::INFINITY } else { r };
            if r > w.0 {
                w = (r, *g, *t);
            }
        }
        w
    }
}

/// Designs κ1 for communication step `h` on the box G ∈ `g`, τa ∈ `tau` (see the module doc),
/// safe for |Θ̃| up to [`THETA_MAX`] = π. The inputs are expected inside the domain of
/// [`check_domain`]; `margin` in (0, 1).
pub fn design_sampled(kp: f64, kd: f64, g: Interval, tau: Interval, h: f64, margin: f64) -> SampledDesign {
    design_sampled_for(kp, kd, g, tau, h, margin, THETA_MAX)
}

/// [`design_sampled`] for a smaller safe set |Θ̃| ≤ `theta_max` (rad, in (0, π]): B̄ =
/// (1 + theta_max² + Qmax²)² shrinks, κ̄ grows, and the loop is faster — but it is no longer
/// guaranteed (and in general diverges) from attitude errors beyond `theta_max`.
pub fn design_sampled_for(
    kp: f64,
    kd: f64,
    g: Interval,
    tau: Interval,
    h: f64,
    margin: f64,
    theta_max: f64,
) -> SampledDesign {
    let b_max = (1.0 + theta_max * theta_max + Q_MAX * Q_MAX).powi(2);
    design_for_bound(kp, kd, g, tau, h, margin, theta_max, b_max, false)
}

/// The **scheduled** sampled set (a departure from the paper's memory-less κ(y), see the module
/// doc): Δc = −κ1·β*(z)·y = −κ1·(Δ − v*(z)). Its held inner multiplier a − (1 − a)·κ1 does not
/// depend on z, so B̄ = 1 and κ1 ≤ `margin`·coth(h/(2τ̲a)) keeps the held inner loop stable for
/// every attitude error; κ1 minimises the same worst spectral radius (the loop linearised at
/// z = 0 is the same as the memory-less set's, β*(0) = 1).
pub fn design_scheduled(kp: f64, kd: f64, g: Interval, tau: Interval, h: f64, margin: f64) -> SampledDesign {
    design_for_bound(kp, kd, g, tau, h, margin, THETA_MAX, 1.0, true)
}

#[allow(clippy::too_many_arguments)]
fn design_for_bound(
    kp: f64,
    kd: f64,
    g: Interval,
    tau: Interval,
    h: f64,
    margin: f64,
    theta_max: f64,
    b_max: f64,
    scheduled: bool,
) -> SampledDesign {
    let x = h / tau.lo;
    let a = (-x).exp();
    let one_minus_a = -(-x).exp_m1();
    let inner_limit = (1.0 + a) / one_minus_a / b_max;
    let monotone_limit = a / one_minus_a / b_max;
    let cap = margin * inner_limit;
    let grid_pts = Grid::new(g, tau, h);
    let rho = |k: f64| grid_pts.worst(kp, kd, k).0;
    // Log grid over (cap·1e-4, cap], then golden section around an interior minimum.
    let n = 161;
    let ks: Vec<f64> = (0..n).map(|i| cap * 10f64.powf(-4.0 * (1.0 - i as f64 / (n - 1) as f64))).collect();
    let rs: Vec<f64> = ks.iter().map(|&k| rho(k)).collect();
    let mut best = n - 1;
    for i in 0..n {
        if rs[i] < rs[best] {
            best = i;
        }
    }
    let (k1, limited_by) = if best == n - 1 {
        (cap, if scheduled { "inner-loop stability" } else { "inner-loop stability at B̄" })
    } else {
        let (mut lo, mut hi) = (ks[best.saturating_sub(1)].ln(), ks[(best + 1).min(n - 1)].ln());
        let phi = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..60 {
            let m1 = hi - phi * (hi - lo);
            let m2 = lo + phi * (hi - lo);
            if rho(m1.exp()) < rho(m2.exp()) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        let k = (0.5 * (lo + hi)).exp();
        (if rho(k) <= rs[best] { k } else { ks[best] }, "minimum of the spectral radius")
    };
    let mut kappa = [0.0; 10];
    kappa[0] = k1;
    let (rho_w, worst_g, worst_tau_a) = grid_pts.worst(kp, kd, k1);
    let mut slowest = f64::NEG_INFINITY;
    for gi in grid(g, 9) {
        for ti in geo_grid(tau, 9) {
            slowest = slowest.max(max_real(&continuous_matrix(gi, ti, kp, kd, k1)));
        }
    }
    // Gain margin at z = 0: grow κ1 geometrically until ρ ≥ 1, then bisect.
    let mut lo = 1.0;
    let mut hi = 2.0;
    while rho(k1 * hi) < 1.0 && hi < 1e6 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if rho(k1 * mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let decay_rate = -rho_w.ln() / h;
    SampledDesign {
        scheduled,
        h,
        kp,
        kd,
        g,
        tau_a: tau,
        margin,
        theta_max,
        q_max: Q_MAX,
        b_max,
        inner_limit,
        monotone_limit,
        kappa_1: k1,
        kappa,
        limited_by,
        spectral_radius_z0: rho_w,
        worst_g,
        worst_tau_a,
        decay_rate,
        settling_estimate: (theta_max / 1e-3).ln() / decay_rate,
        slowest_pole: slowest,
        inner_multiplier_at_b_max: a - one_minus_a * k1 * b_max,
        gain_margin_z0: lo,
        brake: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper(h: f64) -> SampledDesign {
        design_sampled(0.43, 0.99, Interval::new(1.13, 4.05), Interval::new(2.25, 2.75), h, 0.8)
    }

    #[test]
    fn ten_ms_design_is_stable_in_the_inner_loop_and_at_the_origin() {
        let d = paper(0.01);
        // κ̄ = coth(0.01/4.5)/123.6 = 3.64; 0.8 κ̄ = 2.91.
        assert!((d.inner_limit - 450.0 / 123.6).abs() < 0.01, "{d:?}");
        assert!(d.kappa_1 > 2.0 && d.kappa_1 <= 0.8 * d.inner_limit + 1e-12, "{d:?}");
        assert!(d.inner_multiplier_at_b_max > -1.0 && d.inner_multiplier_at_b_max < 1.0, "{d:?}");
        assert!(d.spectral_radius_z0 < 1.0 && d.slowest_pole < 0.0, "{d:?}");
        assert!(d.kappa[1..].iter().all(|k| *k == 0.0));
        assert_eq!(d.kappa[0], d.kappa_1);
        // faster than the former monotone rule (slowest pole −0.140/s at κ1 = 1.4525)
        assert!(d.slowest_pole < -0.14, "{d:?}");
    }

    #[test]
    fn scheduled_set_is_larger_and_faster_on_the_fast_box_at_10_ms() {
        let (kp, kd) = (0.49 / 1.5, 1.12 / 1.5);
        let (g, tau) = (Interval::new(1.5, 3.5), Interval::new(0.05, 0.15));
        for h in [0.01, 0.001] {
            let m = design_sampled(kp, kd, g, tau, h, 0.8);
            let s = design_scheduled(kp, kd, g, tau, h, 0.8);
            println!(
                "fast box h = {h}: memory-less κ1 = {:.6} ρ = {:.6} ({}); scheduled κ1 = {:.6} ρ = {:.6} ({}), \
                 inner multiplier {:.4}, gain margin {:.3}, settling estimate {:.1} s",
                m.kappa_1,
                m.spectral_radius_z0,
                m.limited_by,
                s.kappa_1,
                s.spectral_radius_z0,
                s.limited_by,
                s.inner_multiplier_at_b_max,
                s.gain_margin_z0,
                s.settling_estimate
            );
            assert!(s.scheduled && !m.scheduled && s.b_max == 1.0);
            assert!(s.kappa_1 > 10.0 * m.kappa_1, "{s:?}");
            assert!(s.kappa_1 <= 0.8 * s.inner_limit * (1.0 + 1e-12));
            assert!(s.spectral_radius_z0 < m.spectral_radius_z0, "{s:?}");
            assert!(s.inner_multiplier_at_b_max.abs() < 1.0);
        }
        for h in [0.01, 0.001] {
            let s = design_scheduled(0.43, 0.99, Interval::new(1.13, 4.05), Interval::new(2.25, 2.75), h, 0.8);
            println!(
                "paper box h = {h}: scheduled κ1 = {:.6} ρ = {:.6} ({}), inner multiplier {:.4}",
                s.kappa_1, s.spectral_radius_z0, s.limited_by, s.inner_multiplier_at_b_max
            );
            assert!(s.spectral_radius_z0 < paper(h).spectral_radius_z0);
        }
    }

    #[test]
    fn zoh_matrix_matches_euler_for_tiny_steps() {
        let (g, t, kp, kd, k1) = (2.0, 2.5, 0.43, 0.99, 1.5);
        let h = 1e-6;
        let a = continuous_matrix(g, t, kp, kd, k1);
        let (ad, bd) = zoh(g, t, h);
        let euler = Matrix3::identity() + a * h;
        assert!((closed(&ad, &bd, kp, kd, k1) - euler).norm() < 1e-10);
    }

    #[test]
    fn domain_refusals_name_the_quantity() {
        let ok = (Interval::new(1.0, 2.0), Interval::new(0.1, 0.2), 0.01);
        assert_eq!(check_domain(ok.0, ok.1, ok.2), Ok(()));
        let name = |g, t, h| check_domain(g, t, h).err().map(|e| e.name);
        assert_eq!(name(Interval::new(0.05, 2.0), ok.1, ok.2), Some("G_min"));
        assert_eq!(name(Interval::new(2.0, 1.0), ok.1, ok.2), Some("G_min"));
        assert_eq!(name(ok.0, Interval::new(0.1, 6.0), ok.2), Some("tau_a_max"));
        assert_eq!(name(ok.0, Interval::new(0.3, 0.2), ok.2), Some("tau_a_min"));
        assert_eq!(name(ok.0, ok.1, 0.1), Some("h"));
        assert_eq!(name(ok.0, ok.1, f64::NAN), Some("h"));
    }
}
