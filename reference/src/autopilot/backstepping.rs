use super::{Autopilot, Measurement};
use crate::nonlin::{sigma, sigma_prime};

/// The memory-less robust backstepping law of Proposition 2:
/// Δc = −κ(y) (Eq 54), y = (1 + Θ̃² + Q²)²·(Δ + arcsin σ(kp Θ̃ + kd Q)) (Eq 55),
/// with v*(z) = −arcsin σ(kp Θ̃ + kd Q) (Eq 34), σ of Eq 35 and β*(z) = 1/(1 + ‖z‖²)² (Eq 47).
#[derive(Debug, Clone, PartialEq)]
pub struct BacksteppingLaw {
    pub kp: f64,
    pub kd: f64,
    /// κ1..κ10 of Eq 54 (index 0 holds κ1).
    pub kappa: [f64; 10],
    /// Δ̄, rad (enters σ).
    pub delta_max: f64,
}

impl BacksteppingLaw {
    /// Eq 34: v*(z) = −arcsin(σ(kp Θ̃ + kd Q)).
    pub fn v_star(&self, theta_err: f64, q: f64) -> f64 {
        -sigma(self.kp * theta_err + self.kd * q, self.delta_max).asin()
    }
    /// Eq 47 with β*(z) = 1/(1 + ‖z‖²)²: y = (Δ − v*(z))/β*(z) — the same as Eq 55.
    pub fn y(&self, theta_err: f64, q: f64, delta: f64) -> f64 {
        let b = 1.0 + theta_err * theta_err + q * q;
        b * b * (delta - self.v_star(theta_err, q))
    }
    /// Eq 54: κ(y) = Σ κi |y|^i sgn(y), evaluated by Horner's rule on |y|.
    pub fn kappa_of(&self, y: f64) -> f64 {
        let a = y.abs();
        let mut acc = 0.0;
        for k in self.kappa.iter().rev() {
            acc = acc * a + k;
        }
        (acc * a).copysign(y)
    }
    /// dκ/dy = Σ i κi |y|^(i−1).
    pub fn kappa_prime(&self, y: f64) -> f64 {
        let a = y.abs();
        let mut acc = 0.0;
        for (i, k) in self.kappa.iter().enumerate().rev() {
            acc = acc * a + (i as f64 + 1.0) * k;
        }
        acc
    }
    /// Δc = −κ(y).
    pub fn delta_c(&self, theta_err: f64, q: f64, delta: f64) -> f64 {
        -self.kappa_of(self.y(theta_err, q, delta))
    }
    /// The **scheduled** sampled set (a named departure from Eq 54 for the sampled loop, not the
    /// paper's κ): Δc = −κ(β*(z)·y) = −κ(Δ − v*(z)), with β*·y = Δ − v* evaluated directly. With
    /// Δc held over a step the inner multiplier no longer depends on z (`design::sampled`).
    pub fn delta_c_scheduled(&self, theta_err: f64, q: f64, delta: f64) -> f64 {
        -self.kappa_of(delta - self.v_star(theta_err, q))
    }
    /// The braking curve of the lag-aware set (`design::braking`, lv_backstepping's gain_set = 3):
    /// the pitch rate the stage may have at attitude error Θ̃ and still stop at Θc decelerating at
    /// `accel` (rad/s²) once the lag is through, Q_ref(Θ̃) = −sgn(Θ̃)·(√(2A|Θ̃| + c²) − c) with
    /// c = A·kd/kp: slope −kp/kd at Θ̃ = 0 (so the law is Eq 34's there), A·(1 − c/√(…)) ≤ A of
    /// deceleration along it, and Q_ref²/(2A) + Q_ref·kd/kp = |Θ̃| (the stopping distance with a
    /// lead of kd/kp seconds).
    pub fn braking_rate(&self, theta_err: f64, accel: f64) -> f64 {
        let c = accel * self.kd / self.kp;
        -((2.0 * accel * theta_err.abs() + c * c).sqrt() - c).copysign(theta_err)
    }
    /// The virtual control of the lag-aware set: Eq 34 with kp Θ̃ + kd Q replaced by
    /// r_b = kd·(Q − Q_ref(Θ̃)) (Q_ref of [`BacksteppingLaw::braking_rate`]), v*_b(z) =
    /// −arcsin σ(r_b) (Eq 35: |v*_b| < Δ̄); r_b = kp Θ̃ + kd Q + O(Θ̃²) near z = 0.
    pub fn v_star_braking(&self, theta_err: f64, q: f64, accel: f64) -> f64 {
        -sigma(self.braking_arg(theta_err, q, accel), self.delta_max).asin()
    }
    /// r_b = kd·(Q − Q_ref(Θ̃)), the argument of σ in [`BacksteppingLaw::v_star_braking`].
    pub fn braking_arg(&self, theta_err: f64, q: f64, accel: f64) -> f64 {
        self.kd * (q - self.braking_rate(theta_err, accel))
    }
    /// The lag-aware braking set (a named departure from Eq 54, `design::braking`): the
    /// backstepping step for the actuator τa·Δ̇ = Δc − Δ with Δ − v*_b driven down at the rate
    /// (1 + κ1)/τa (v̇*_b omitted): Δc = sat_Δ̄(v*_b − κ1·(Δ − v*_b)), κ1 = `kappa[0]`, `accel`
    /// the braking deceleration A of the box.
    pub fn delta_c_braking(&self, theta_err: f64, q: f64, delta: f64, accel: f64) -> f64 {
        let v = self.v_star_braking(theta_err, q, accel);
        limit_command(v - self.kappa[0] * (delta - v), self.delta_max)
    }
    /// ∂Δc/∂(Θ̃, Q, Δ) of [`BacksteppingLaw::delta_c_braking`] (0 where the limit acts; the
    /// unclipped law's at |Δc| = Δ̄ exactly).
    pub fn delta_c_braking_gradient(&self, theta_err: f64, q: f64, delta: f64, accel: f64) -> [f64; 3] {
        let r = self.braking_arg(theta_err, q, accel);
        let s = sigma(r, self.delta_max);
        let v = -s.asin();
        let k = self.kappa[0];
        if (v - k * (delta - v)).abs() > self.delta_max {
            return [0.0; 3];
        }
        // dv/dr = −σ'(r)/√(1 − σ²); dr/dΘ̃ = −kd·Q_ref'(Θ̃) = kd·A/√(2A|Θ̃| + c²); dr/dQ = kd.
        let dv = -sigma_prime(r, self.delta_max) / (1.0 - s * s).sqrt();
        let c = accel * self.kd / self.kp;
        let dr_de = self.kd * accel / (2.0 * accel * theta_err.abs() + c * c).sqrt();
        let dc_dv = 1.0 + k;
        [dc_dv * dv * dr_de, dc_dv * dv * self.kd, -k]
    }
    /// ∂y/∂(Θ̃, Q, Δ).
    pub fn y_gradient(&self, theta_err: f64, q: f64, delta: f64) -> [f64; 3] {
        self.y_and_gradient(theta_err, q, delta).1
    }
    /// y (Eq 55) and ∂y/∂(Θ̃, Q, Δ), sharing one evaluation of σ and arcsin.
    pub fn y_and_gradient(&self, theta_err: f64, q: f64, delta: f64) -> (f64, [f64; 3]) {
        let n2 = 1.0 + theta_err * theta_err + q * q;
        let b = n2 * n2;
        let r = self.kp * theta_err + self.kd * q;
        let s = sigma(r, self.delta_max);
        let v = s.asin(); // = −v*
        let dv = sigma_prime(r, self.delta_max) / (1.0 - s * s).sqrt();
        let e = delta + v;
        (b * e, [4.0 * theta_err * n2 * e + b * dv * self.kp, 4.0 * q * n2 * e + b * dv * self.kd, b])
    }
}

/// The backstepping autopilot (Eq 55 uses Θ − Θc as Θ̃).
#[derive(Debug, Clone, PartialEq)]
pub struct Backstepping {
    pub law: BacksteppingLaw,
}

impl Autopilot for Backstepping {
    fn name(&self) -> &'static str {
        "backstepping"
    }
    fn command(&self, m: &Measurement, _xs: &[f64]) -> f64 {
        self.law.delta_c(m.theta - m.theta_c, m.q, m.delta)
    }
    fn command_gradient(&self, m: &Measurement) -> Option<[f64; 3]> {
        let (y, g) = self.law.y_and_gradient(m.theta - m.theta_c, m.q, m.delta);
        let k = -self.law.kappa_prime(y);
        Some([k * g[0], k * g[1], k * g[2]])
    }
}

/// The backstepping autopilot with the scheduled sampled set: Δc = −κ(Δ − v*(z))
/// ([`BacksteppingLaw::delta_c_scheduled`]; `gain_set` = 2 of the FMU).
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduledBackstepping {
    pub law: BacksteppingLaw,
}

impl Autopilot for ScheduledBackstepping {
    fn name(&self) -> &'static str {
        "backstepping-scheduled"
    }
    fn command(&self, m: &Measurement, _xs: &[f64]) -> f64 {
        self.law.delta_c_scheduled(m.theta - m.theta_c, m.q, m.delta)
    }
}

/// The **command limit** of the sampled sets — a named departure from Eq 54 (the paper's κ and
/// its continuous law stay as printed in [`Backstepping`]): Δc = sat_Δ̄(law), i.e. the command
/// of the memory-less (Eq 54, Eq 55) or scheduled law clipped to [−Δ̄, Δ̄].
///
/// Why: with Δc held over a communication step, the actuator τa·Δ̇ = Δc − Δ moves Δ along
/// Δ(t) = Δc + (Δ_k − Δc)·e^(−(t − t_k)/τa), a convex combination of Δ_k and Δc. So |Δc| ≤ Δ̄
/// and |Δ(0)| ≤ Δ̄ give |Δ(t)| ≤ Δ̄ **at all times**, by induction over the steps, for any τa,
/// step and gain. Without it the held loop lets the actuator state reach 17.7 deg at the I4
/// corner (Θ0 = −180 deg, Q0 = −0.1 rad/s, Tc = 10 400 N, τa = 2.25 s; Δ̄ = 10 deg).
///
/// Why the structure of section 4's argument survives: (i) the limit is inactive on the set
/// |law| ≤ Δ̄, which contains a neighbourhood of z = 0, Δ = 0, so the linearised held loop (the
/// spectral radius the sampled design minimises, `design::sampled`) is unchanged; (ii) |v*(z)| <
/// Δ̄ (Eq 34, Eq 35), so where the limit acts the clipped command lies between the unclipped one
/// and v*: the next deviation Δ_{k+1} − v* is a convex combination of the unclipped law's and
/// of e^(−h/τa)·(Δ_k − v*), never larger in magnitude than the larger of the two — the inner
/// (y) loop contracts at least as fast as the unclipped law's or as the open actuator. The
/// outer loop sees a slower Δ where the limit acts (measured on the paper's box: the I3 corners
/// settle in 34 s instead of 21 s); global convergence on a box is then *measured*
/// (`design::held_check`, `lvfmu certify`), not proved.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitedBackstepping {
    pub law: BacksteppingLaw,
    /// `false`: Δc = sat(−κ(y)) (memory-less); `true`: Δc = sat(−κ(Δ − v*(z))) (scheduled).
    pub scheduled: bool,
}

/// sat_Δ̄(Δc): the command limit of [`LimitedBackstepping`] (NaN stays NaN).
pub fn limit_command(delta_c: f64, delta_max: f64) -> f64 {
    if delta_c.abs() > delta_max {
        delta_max.copysign(delta_c)
    } else {
        delta_c
    }
}

impl LimitedBackstepping {
    /// The clipped command at Θ̃, Q, Δ.
    pub fn delta_c(&self, theta_err: f64, q: f64, delta: f64) -> f64 {
        let dc = if self.scheduled {
            self.law.delta_c_scheduled(theta_err, q, delta)
        } else {
            self.law.delta_c(theta_err, q, delta)
        };
        limit_command(dc, self.law.delta_max)
    }
}

impl Autopilot for LimitedBackstepping {
    fn name(&self) -> &'static str {
        if self.scheduled {
            "backstepping-scheduled-limited"
        } else {
            "backstepping-limited"
        }
    }
    fn command(&self, m: &Measurement, _xs: &[f64]) -> f64 {
        self.delta_c(m.theta - m.theta_c, m.q, m.delta)
    }
}

/// The lag-aware braking set (`design::braking`; lv_backstepping's gain_set = 3, its default):
/// Δc = sat_Δ̄(v*_b − κ1·(Δ − v*_b)) ([`BacksteppingLaw::delta_c_braking`]), a named departure
/// from Eq 54.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakingBackstepping {
    pub law: BacksteppingLaw,
    /// The braking deceleration A of the box, rad/s².
    pub accel: f64,
}

impl Autopilot for BrakingBackstepping {
    fn name(&self) -> &'static str {
        "backstepping-braking"
    }
    fn command(&self, m: &Measurement, _xs: &[f64]) -> f64 {
        self.law.delta_c_braking(m.theta - m.theta_c, m.q, m.delta, self.accel)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> BacksteppingLaw {
        let mut kappa = [0.0; 10];
        for (i, k) in kappa.iter_mut().enumerate() {
            *k = (i as f64 + 1.0) * 0.5;
        }
        BacksteppingLaw { kp: 0.43, kd: 0.99, kappa, delta_max: 10f64.to_radians() }
    }

    #[test]
    fn kappa_is_odd_and_matches_the_sum() {
        let l = law();
        for &y in &[0.0f64, 0.3, 1.7, -2.2] {
            let direct: f64 = (1..=10).map(|i| l.kappa[i - 1] * y.abs().powi(i as i32)).sum::<f64>() * y.signum();
            assert!((l.kappa_of(y) - direct).abs() < 1e-12 * (1.0 + direct.abs()));
            assert_eq!(l.kappa_of(-y), -l.kappa_of(y));
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let l = law();
        let (e, q, d) = (0.7, -0.05, 0.02);
        let g = l.y_gradient(e, q, d);
        let h = 1e-7;
        let fd = [
            (l.y(e + h, q, d) - l.y(e - h, q, d)) / (2.0 * h),
            (l.y(e, q + h, d) - l.y(e, q - h, d)) / (2.0 * h),
            (l.y(e, q, d + h) - l.y(e, q, d - h)) / (2.0 * h),
        ];
        for i in 0..3 {
            assert!((g[i] - fd[i]).abs() < 1e-6 * (1.0 + g[i].abs()), "{i}: {} vs {}", g[i], fd[i]);
        }
        let y = 0.8;
        assert!((l.kappa_prime(y) - (l.kappa_of(y + h) - l.kappa_of(y - h)) / (2.0 * h)).abs() < 1e-5);
    }

    #[test]
    fn scheduled_law_is_beta_times_y() {
        let mut l = law();
        l.kappa = [0.0; 10];
        l.kappa[0] = 3.0;
        let (e, q, d): (f64, f64, f64) = (2.5, -0.08, 0.05);
        let beta = 1.0 / (1.0 + e * e + q * q).powi(2);
        assert!((l.delta_c_scheduled(e, q, d) - (-3.0 * beta * l.y(e, q, d))).abs() < 1e-12);
        assert!((l.delta_c_scheduled(e, q, d) + 3.0 * (d - l.v_star(e, q))).abs() < 1e-15);
    }

    #[test]
    fn eq55_equals_eq47() {
        let l = law();
        let (e, q, d): (f64, f64, f64) = (1.2, 0.08, -0.03);
        let eq55 = (1.0 + e * e + q * q).powi(2) * (d + sigma(0.43 * e + 0.99 * q, l.delta_max).asin());
        assert!((l.y(e, q, d) - eq55).abs() < 1e-14);
    }

    #[test]
    fn limited_law_clips_to_the_deflection_limit_and_is_the_law_inside() {
        let mut l = law();
        l.kappa = [0.0; 10];
        l.kappa[0] = 50.0;
        let dm = l.delta_max;
        for scheduled in [false, true] {
            let lim = LimitedBackstepping { law: l.clone(), scheduled };
            let mut inside = 0;
            for i in -20..=20 {
                for j in -5..=5 {
                    let (e, q, d) = (i as f64 * 0.2, j as f64 * 0.02, (i - j) as f64 * 0.005);
                    let raw = if scheduled { l.delta_c_scheduled(e, q, d) } else { l.delta_c(e, q, d) };
                    let c = lim.delta_c(e, q, d);
                    assert!(c.abs() <= dm, "{c}");
                    if raw.abs() <= dm {
                        inside += 1;
                        assert_eq!(c.to_bits(), raw.to_bits());
                    } else {
                        assert_eq!(c, dm.copysign(raw));
                    }
                }
            }
            assert!(inside > 0 && inside < 41 * 11, "{inside}");
        }
        assert!(limit_command(f64::NAN, dm).is_nan());
    }

    #[test]
    fn v_star_never_exceeds_the_deflection_limit() {
        let l = law();
        for i in -50..=50 {
            for j in -50..=50 {
                let v = l.v_star(i as f64 * 0.2, j as f64 * 0.2);
                assert!(v.abs() < l.delta_max);
            }
        }
    }
}
