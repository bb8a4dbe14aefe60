use super::{Autopilot, Measurement};

/// Eq 8: Δ = kp(Θc − Θ) − kd·Q, with kp > 0 and kd > 0 (Theorem 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pd {
    pub kp: f64,
    pub kd: f64,
}

impl Autopilot for Pd {
    fn name(&self) -> &'static str {
        "pd"
    }
    fn command(&self, m: &Measurement, _xs: &[f64]) -> f64 {
        self.kp * (m.theta_c - m.theta) - self.kd * m.q
    }
    fn command_gradient(&self, _m: &Measurement) -> Option<[f64; 3]> {
        Some([-self.kp, -self.kd, 0.0])
    }
}

/// Eq 10: the Lyapunov function of Theorem 1,
/// V = kp·Q² + 2G ∫₀^{−(kp Θ̃ + kd Q)} sin(sat(Δ)) dΔ, in closed form.
pub fn lyapunov_eq10(kp: f64, kd: f64, g: f64, delta_max: f64, theta_err: f64, q: f64) -> f64 {
    // ∫₀^a sin(sat s) ds is even in a; for |a| <= Δ̄ it is 1 − cos a, beyond it grows linearly.
    let a = (kp * theta_err + kd * q).abs();
    let integral =
        if a <= delta_max { 1.0 - a.cos() } else { 1.0 - delta_max.cos() + (a - delta_max) * delta_max.sin() };
    kp * q * q + 2.0 * g * integral
}
