//! Section 5.1: the PD design of Eq 59 and the step metrics of the linearised loop, Eq 58.

use crate::params::Interval;
use serde::Serialize;

/// The specifications of section 5.1, expressed as bounds on the poles of Eq 58.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PdSpecs {
    /// ζ̲: minimum damping ratio.
    pub zeta_min: f64,
    /// ω̲n: minimum natural frequency, rad/s.
    pub omega_min: f64,
}

impl PdSpecs {
    /// ζ ≥ 0.8 and ωn ≥ 0.7 rad/s, the paper's translation of Mp ≤ 2 %, ts ≤ 10 s, tr ≤ 5 s.
    pub const fn case_study() -> Self {
        Self { zeta_min: 0.8, omega_min: 0.7 }
    }
}

/// The result of Eq 59.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PdDesign {
    pub kp: f64,
    pub kd: f64,
    /// The lower bound G̲ the gains were computed from.
    pub g_min: f64,
}

/// Eq 59: kp = ω̲n²/G̲, kd = 2ζ̲ω̲n/G̲. Since ωn = √(G kp) and ζ = G kd/(2ωn) = ζ̲√(G/G̲) grow with
/// G, the bounds hold for every G ≥ G̲: the design uses the *lower* bound of G.
pub fn design_pd(specs: &PdSpecs, g: Interval) -> PdDesign {
    PdDesign { kp: specs.omega_min.powi(2) / g.lo, kd: 2.0 * specs.zeta_min * specs.omega_min / g.lo, g_min: g.lo }
}

/// Step-response metrics of Eq 58 (unit step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepMetrics {
    /// Maximum percentage overshoot, %.
    pub overshoot_pct: f64,
    /// 2 % settling time, s.
    pub settling_time: f64,
    /// 10-90 % rise time, s.
    pub rise_time: f64,
}

/// Unit-step response of Eq 58, Θ/Θc = G kp/(s² + G kd s + G kp), in closed form.
pub fn step_response(g: f64, kp: f64, kd: f64, t: f64) -> f64 {
    let wn = (g * kp).sqrt();
    let z = g * kd / (2.0 * wn);
    if (z - 1.0).abs() < 1e-9 {
        1.0 - (1.0 + wn * t) * (-wn * t).exp()
    } else if z < 1.0 {
        let wd = wn * (1.0 - z * z).sqrt();
        1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin())
    } else {
        let r = (z * z - 1.0).sqrt();
        let (p1, p2) = (wn * (z - r), wn * (z + r));
        1.0 - (p2 * (-p1 * t).exp() - p1 * (-p2 * t).exp()) / (p2 - p1)
    }
}

/// Measures overshoot, 2 % settling time and 10-90 % rise time of Eq 58 for one G: sampled on a
/// 1 ms grid, then crossings refined by bisection to 1e-9 s.
pub fn step_metrics(g: f64, kp: f64, kd: f64) -> StepMetrics {
    let f = |t: f64| step_response(g, kp, kd, t);
    let wn = (g * kp).sqrt();
    let horizon = 40.0 / wn.min(1.0) + 40.0;
    let dt = 1e-3;
    let n = (horizon / dt) as usize;
    let refine = |mut a: f64, mut b: f64, level: f64| {
        // f(a) - level and f(b) - level differ in sign
        let sa = f(a) - level;
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if (f(m) - level) * sa > 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    let mut peak: f64 = 0.0;
    let (mut t10, mut t90) = (f64::NAN, f64::NAN);
    let mut last_out = 0usize; // last grid index outside the ±2 % band
    for i in 1..=n {
        let t = i as f64 * dt;
        let y = f(t);
        peak = peak.max(y);
        if t10.is_nan() && y >= 0.1 {
            t10 = refine(t - dt, t, 0.1);
        }
        if t90.is_nan() && y >= 0.9 {
            t90 = refine(t - dt, t, 0.9);
        }
        if (y - 1.0).abs() > 0.02 {
            last_out = i;
        }
    }
    let ts = {
        let (a, b) = (last_out as f64 * dt, (last_out + 1) as f64 * dt);
        let level = if f(a) > 1.0 { 1.02 } else { 0.98 };
        refine(a, b, level)
    };
    StepMetrics { overshoot_pct: 100.0 * (peak - 1.0).max(0.0), settling_time: ts, rise_time: t90 - t10 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{UncertaintyBox, G_PRINTED};

    #[test]
    fn eq59_gives_the_printed_gains() {
        let d = design_pd(&PdSpecs::case_study(), UncertaintyBox::case_study().g_exact());
        // Printed: kp = 0.43 and kd = 0.99.
        assert_eq!((d.kp * 100.0).round() / 100.0, 0.43, "kp = {}", d.kp);
        assert_eq!((d.kd * 100.0).round() / 100.0, 0.99, "kd = {}", d.kd);
        let d2 = design_pd(&PdSpecs::case_study(), G_PRINTED);
        assert_eq!((d2.kp * 100.0).round() / 100.0, 0.43);
        assert_eq!((d2.kd * 100.0).round() / 100.0, 0.99);
    }

    #[test]
    fn specs_hold_over_the_whole_g_range() {
        let specs = PdSpecs::case_study();
        let g = UncertaintyBox::case_study().g_exact();
        let d = design_pd(&specs, g);
        for i in 0..=20 {
            let gi = g.lerp(i as f64 / 20.0);
            let wn = (gi * d.kp).sqrt();
            let z = gi * d.kd / (2.0 * wn);
            assert!(wn >= specs.omega_min - 1e-12 && z >= specs.zeta_min - 1e-12);
        }
    }

    #[test]
    fn metrics_of_a_known_second_order_system() {
        // ζ = 0.5, ωn = 1: overshoot exp(−π ζ/√(1−ζ²)) = 16.30 %.
        let m = step_metrics(1.0, 1.0, 1.0);
        assert!((m.overshoot_pct - 16.303).abs() < 0.01, "{m:?}");
        // 10-90 % rise time of ζ = 0.5, ωn = 1 is 1.638 s (tabulated value).
        assert!((m.rise_time - 1.638).abs() < 0.01, "{m:?}");
        // settles (2 %) at 8.08 s for ζ = 0.5, ωn = 1 (last exit of the band).
        assert!(m.settling_time > 7.0 && m.settling_time < 8.5, "{m:?}");
        // critically damped: no overshoot, rise time 3.357/ωn
        let c = step_metrics(1.0, 1.0, 2.0);
        assert!(c.overshoot_pct < 1e-9 && (c.rise_time - 3.357).abs() < 0.01, "{c:?}");
    }
}
