//! A backstepping gain set for the **sampled** loop: Δc computed from Θ, Q, Δ at the
//! communication points t_k = k·h and held over [t_k, t_k + h) — what a co-simulation master does.
//!
//! The paper's κ (up to 1e98) only work in continuous time: with the command held over h, the
//! inner loop Δ → y → Δc multiplies the deviation Δ − v* every step by
//!   m = e^(−h/τa) − (1 − e^(−h/τa))·κ'(y)/β*(z),        1/β*(z) = (1 + ‖z‖²)² (Eq 47),
//! and |m| < 1 needs κ'(y)/β* ≲ 2τa/h ≈ 450 at h = 10 ms — against κ1 = 2e11.
//!
//! Method (documented in the README): keep the law Δc = −κ(y) of Eq 54, Eq 55 and its y, take a
//! linear κ(y) = κ1·y (κ2..κ10 = 0, still odd and class K∞), and choose κ1 so that the held
//! inner loop is *monotone* (0 ≤ m < 1) over the whole box:
//!   κ1 = margin · e^(−h/τ̲a)/(1 − e^(−h/τ̲a)) / B̄,     B̄ = (1 + Θ̃max² + Qmax²)²,
//! with Θ̃max = π (the sets I3, I4) and Qmax a bound on |Q| along the transients. Monotone means Δ
//! moves from Δ(0) towards v*(z) without overshoot, and |v*| < Δ̄ (Eq 34), so |Δ| stays inside the
//! deflection limit. The linearisation at z = 0 then gives the outer-loop margins reported by
//! [`SampledDesign`].

use nalgebra::{Matrix3, Matrix4, Vector3};
use serde::Serialize;

use crate::params::Interval;

/// The sampled-loop design and its margins.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SampledDesign {
    /// Communication step the gain set is designed for, s.
    pub h: f64,
    pub kp: f64,
    pub kd: f64,
    /// Safety factor on the monotonicity limit (0 < margin < 1).
    pub margin: f64,
    /// Θ̃max, rad, and Qmax, rad/s, defining B̄.
    pub theta_max: f64,
    pub q_max: f64,
    /// B̄ = (1 + Θ̃max² + Qmax²)².
    pub b_max: f64,
    /// e^(−h/τ̲a)/(1 − e^(−h/τ̲a)): the largest κ'(y)/β* with a monotone held inner loop.
    pub monotone_limit: f64,
    /// κ1..κ10 (only κ1 ≠ 0).
    pub kappa: [f64; 10],
    /// Largest real part of the continuous-time closed-loop poles at z = 0 over the (G, τa) box
    /// (the slowest mode), 1/s.
    pub slowest_pole: f64,
    /// Largest spectral radius of the sampled closed loop at z = 0 over the box, and at the
    /// design's upper end B̄ (inner loop alone): both must be < 1.
    pub spectral_radius_z0: f64,
    pub inner_multiplier_at_b_max: f64,
    /// Gain margin of κ1 at z = 0: the factor by which κ1 can grow before the sampled loop at
    /// z = 0 loses stability somewhere in the box.
    pub gain_margin_z0: f64,
}

/// Linearisation at z = 0 of plant (Eq 13-Eq 15) + law (Eq 54, Eq 55, κ = κ1 y): states [Θ̃, Q, Δ].
fn continuous_matrix(g: f64, tau: f64, kp: f64, kd: f64, k1: f64) -> Matrix3<f64> {
    // y ≈ Δ + kp Θ̃ + kd Q near 0 (σ'(0) = 1, arcsin' (0) = 1, β* = 1).
    Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, g, -k1 * kp / tau, -k1 * kd / tau, -(1.0 + k1) / tau)
}

/// Zero-order-hold discretisation of the same loop with step h (Δc held).
fn sampled_matrix(g: f64, tau: f64, kp: f64, kd: f64, k1: f64, h: f64) -> Matrix3<f64> {
    let mut m = Matrix4::zeros();
    m[(0, 1)] = h;
    m[(1, 2)] = g * h;
    m[(2, 2)] = -h / tau;
    m[(2, 3)] = h / tau;
    let e = m.exp();
    let ad = e.fixed_view::<3, 3>(0, 0).into_owned();
    let bd = Vector3::new(e[(0, 3)], e[(1, 3)], e[(2, 3)]);
    let k = nalgebra::RowVector3::new(-k1 * kp, -k1 * kd, -k1);
    ad + bd * k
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

/// Designs κ1 for communication step `h` (see the module doc).
pub fn design_sampled(kp: f64, kd: f64, g: Interval, tau: Interval, h: f64, margin: f64) -> SampledDesign {
    let theta_max = std::f64::consts::PI;
    let q_max = 0.5;
    let b_max = (1.0 + theta_max * theta_max + q_max * q_max).powi(2);
    let e = (-h / tau.lo).exp();
    let monotone_limit = e / (1.0 - e);
    let k1 = margin * monotone_limit / b_max;
    let mut kappa = [0.0; 10];
    kappa[0] = k1;
    let worst = |k: f64| {
        let mut rho: f64 = 0.0;
        let mut re = f64::NEG_INFINITY;
        for gi in grid(g, 9) {
            for ti in grid(tau, 5) {
                rho = rho.max(spectral_radius(&sampled_matrix(gi, ti, kp, kd, k, h)));
                re = re.max(max_real(&continuous_matrix(gi, ti, kp, kd, k)));
            }
        }
        (rho, re)
    };
    let (rho, slowest) = worst(k1);
    // Gain margin at z = 0: grow κ1 geometrically until ρ ≥ 1, then bisect.
    let mut lo = 1.0;
    let mut hi = 2.0;
    while worst(k1 * hi).0 < 1.0 && hi < 1e6 {
        lo = hi;
        hi *= 2.0;
    }
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if worst(k1 * mid).0 < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let inner = e - (1.0 - e) * k1 * b_max;
    SampledDesign {
        h,
        kp,
        kd,
        margin,
        theta_max,
        q_max,
        b_max,
        monotone_limit,
        kappa,
        slowest_pole: slowest,
        spectral_radius_z0: rho,
        inner_multiplier_at_b_max: inner,
        gain_margin_z0: lo,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_ms_design_is_monotone_and_stable_at_the_origin() {
        let d = design_sampled(0.43, 0.99, Interval::new(1.13, 4.05), Interval::new(2.25, 2.75), 0.01, 0.8);
        assert!(d.kappa[0] > 1.0 && d.kappa[0] < 2.0, "{d:?}");
        assert!(d.inner_multiplier_at_b_max >= 0.0 && d.inner_multiplier_at_b_max < 1.0);
        assert!(d.spectral_radius_z0 < 1.0 && d.slowest_pole < 0.0);
        assert!(d.gain_margin_z0 > 10.0, "{d:?}");
        assert!(d.kappa[1..].iter().all(|k| *k == 0.0));
    }

    #[test]
    fn zoh_matrix_matches_euler_for_tiny_steps() {
        let (g, t, kp, kd, k1) = (2.0, 2.5, 0.43, 0.99, 1.5);
        let h = 1e-6;
        let a = continuous_matrix(g, t, kp, kd, k1);
        let ad = sampled_matrix(g, t, kp, kd, k1, h);
        let euler = Matrix3::identity() + a * h;
        assert!((ad - euler).norm() < 1e-10);
    }
}
