//! Numerical check of the inequalities the backstepping proof relies on, which the paper does
//! not do: Eq A.1, Eq A.9, Eq B.1, Eq 40, Eq 42, Eq 43, Eq 52 and Eq 25, each sampled at N points of the
//! state and parameter boxes, reporting the violations and the worst point.
//!
//! Sampling: z = r·(cos φ, sin φ) with r log-uniform in [1e-3, 1e3] and φ uniform; G uniform in
//! [G̲, Ḡ]; τa uniform in [τ̲a, τ̄a]; y signed, |y| log-uniform in [1e-12, 1e3] (y enters κ with
//! κ10 ~ 1e98, so only small |y| are representable; Eq 25 is checked on |y| ≤ 1e3).

use serde::Serialize;

use super::backstepping::KappaDesign;
use crate::autopilot::BacksteppingLaw;
use crate::nonlin::{phi, sat, sigma, sigma_prime};
use crate::rng::Sampler;

/// One checked inequality.
#[derive(Debug, Clone, Serialize)]
pub struct Obligation {
    /// Equation label, e.g. "Eq A.1".
    pub equation: &'static str,
    /// What is checked, as `lhs <= rhs`.
    pub statement: &'static str,
    pub samples: usize,
    pub violations: usize,
    /// The smallest margin (rhs − lhs)/(|rhs| + |lhs|) seen; negative means violated.
    pub worst_margin: f64,
    /// The point of the worst margin, named.
    pub worst_point: Vec<(&'static str, f64)>,
}

impl Obligation {
    fn new(equation: &'static str, statement: &'static str) -> Self {
        Self { equation, statement, samples: 0, violations: 0, worst_margin: f64::INFINITY, worst_point: Vec::new() }
    }
    /// Records lhs <= rhs at `point`. A relative slack of 1e-12 absorbs rounding.
    fn record(&mut self, lhs: f64, rhs: f64, point: &[(&'static str, f64)]) {
        self.samples += 1;
        let scale = lhs.abs() + rhs.abs();
        let margin = if scale > 0.0 { (rhs - lhs) / scale } else { 0.0 };
        let margin = if margin.is_nan() { f64::NEG_INFINITY } else { margin };
        if margin < -1e-12 {
            self.violations += 1;
        }
        if margin < self.worst_margin {
            self.worst_margin = margin;
            self.worst_point = point.to_vec();
        }
    }
}

/// The eight obligations for one design.
pub fn verify(design: &KappaDesign, n: usize, seed: u64) -> Vec<Obligation> {
    let inp = &design.inputs;
    let (kp, kd, dm) = (inp.kp, inp.kd, inp.delta_max);
    let a = &design.appendix_a;
    let b = &design.appendix_b;
    let s43 = &design.section_4_3;
    let ahat0 = design.appendix_c.alpha_hat0;
    let law = BacksteppingLaw { kp, kd, kappa: design.kappa, delta_max: dm };
    let mut rng = Sampler::new(seed);

    let mut a1 = Obligation::new("Eq A.1", "α°(‖z‖) <= V°(z,G)");
    let mut a9 = Obligation::new("Eq A.9", "V°(z,G) <= ᾱ°0 ‖z‖²");
    let mut b1 = Obligation::new("Eq B.1", "α°_B(‖z‖) <= W0(z,G)");
    let mut e40 = Obligation::new("Eq 40", "∂V°/∂z·fz(z,v*(z),G) <= −α°_B(‖z‖)");
    let mut e42 = Obligation::new("Eq 42", "|∂Vz/∂Q(z,G)| <= α̂0 ‖z‖³");
    let mut e43 = Obligation::new("Eq 43", "Ḡ α̂(‖z‖) β*(z) χz⁻¹(‖z‖) <= α*(‖z‖)/2");
    let mut e52 = Obligation::new("Eq 52", "|q̃(z,y,G,τa)| <= η0(|y|) + η1(‖z‖)");
    let mut e25 = Obligation::new("Eq 25", "(2/b̃0)(η0(y) + η1(γz(y))) <= κ(y)");

    let log_uniform = |rng: &mut Sampler, lo: f64, hi: f64| (lo.ln() + rng.uniform() * (hi.ln() - lo.ln())).exp();
    for _ in 0..n {
        let r = log_uniform(&mut rng, 1e-3, 1e3);
        let ang = rng.uniform() * std::f64::consts::TAU;
        let (th, q) = (r * ang.cos(), r * ang.sin());
        let g = rng.in_interval(inp.g);
        let tau = rng.in_interval(inp.tau_a);
        let ymag = log_uniform(&mut rng, 1e-12, 1e3);
        let y = if rng.uniform() < 0.5 { -ymag } else { ymag };
        let pt = [("theta_err", th), ("q", q), ("G", g), ("tau_a", tau), ("y", y)];
        let norm = r;

        // Eq 36 and its gradient.
        let (ra, rb) = (kp * th, kp * th + kd * q);
        let v0 = g * (phi(ra, dm) + phi(rb, dm)) + kp * q * q;
        let dv_dth = g * kp * (sigma(ra, dm) + sigma(rb, dm));
        let dv_dq = g * kd * sigma(rb, dm) + 2.0 * kp * q;
        a1.record(a.alpha0 * norm * norm / (1.0 + a.alpha1 * norm), v0, &pt);
        a9.record(v0, a.alpha0_up * norm * norm, &pt);

        // Eq 39 / Eq B.1: W0 in closed form; Eq 40 from the vector field directly.
        let w0 = g * kp * q * (sigma(rb, dm) - sigma(ra, dm)) + g * g * kd * sigma(rb, dm).powi(2);
        let alpha_b = b.alpha0 * norm * norm / (1.0 + b.alpha1 * norm * norm);
        b1.record(alpha_b, w0, &pt);
        let v_star = law.v_star(th, q);
        let f = [q, g * sat(v_star, dm).sin()];
        e40.record(dv_dth * f[0] + dv_dq * f[1], -alpha_b, &pt);

        // Eq 42: Vz = V°²/2.
        e42.record((v0 * dv_dq).abs(), ahat0 * norm.powi(3), &pt);

        // Eq 43, a function of r only.
        let alpha_star = s43.alpha_star0 * norm.powi(4)
            / (1.0 + s43.alpha_star1 * norm + s43.alpha_star2 * norm * norm + s43.alpha_star3 * norm.powi(3));
        let beta = 1.0 / (1.0 + norm * norm).powi(2);
        e43.record(inp.g.hi * ahat0 * norm.powi(3) * beta * norm / s43.chi_z0, alpha_star / 2.0, &pt);

        // Eq 52: q̃ of Eq 49 evaluated directly.
        let delta = v_star + beta * y;
        let ft = [q, g * sat(delta, dm).sin()];
        let rr = kp * th + kd * q;
        let sg = sigma(rr, dm);
        let dv = -sigma_prime(rr, dm) / (1.0 - sg * sg).sqrt();
        let dvf = dv * (kp * ft[0] + kd * ft[1]);
        let db = -4.0 / (1.0 + norm * norm).powi(3);
        let dbf = db * (th * ft[0] + q * ft[1]);
        let q_tilde = -(v_star / tau + dvf + dbf * y) / beta - y / tau;
        e52.record(q_tilde.abs(), design.eta0(y.abs()) + design.eta1(norm), &pt);

        // Eq 25 with the exact iss gain γz = αz⁻¹ ∘ ᾱz ∘ χz (the formula after Eq 44).
        let gz = gamma_exact(design, y.abs());
        let lhs = 2.0 / design.appendix_d.b0 * (design.eta0(y.abs()) + design.eta1(gz));
        e25.record(lhs, law.kappa_of(y.abs()), &pt);
    }
    vec![a1, a9, b1, e40, e42, e43, e52, e25]
}

/// γz(r) = χz0 r/(2αz0)·(√(4αz0√ᾱz0 + αz1²ᾱz0χz0²r²) + αz1√ᾱz0 χz0 r).
pub fn gamma_exact(design: &KappaDesign, r: f64) -> f64 {
    let s = &design.section_4_3;
    let (a0, a1, au, chi) = (s.alpha_z0, s.alpha_z1, s.alpha_z0_up, s.chi_z0);
    chi * r / (2.0 * a0) * ((4.0 * a0 * au.sqrt() + a1 * a1 * au * chi * chi * r * r).sqrt() + a1 * au.sqrt() * chi * r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::backstepping::{synthesize, KappaInputs, Variant};

    #[test]
    fn appendix_a_c_d_bounds_hold_and_checks_can_fail() {
        // Every reading, including `paper` with b = 1 in Appendix A, keeps Eq A.1 and the bounds
        // of Appendices B-D (the readings differ on Eq 43 only; see tests/reference_suites/case_study.rs).
        for v in Variant::ALL {
            let d = synthesize(&KappaInputs::case_study_printed(), v);
            let obs = verify(&d, 20_000, 3);
            for o in &obs {
                if ["Eq A.1", "Eq A.9", "Eq B.1", "Eq 40", "Eq 42", "Eq 52", "Eq 25"].contains(&o.equation) {
                    assert_eq!(o.violations, 0, "{}: {o:?}", v.name());
                }
            }
        }
        let d = synthesize(&KappaInputs::case_study_printed(), Variant::Paper);
        // The checker is able to fail: a design with κ scaled down violates Eq 25.
        let mut weak = d.clone();
        for k in weak.kappa.iter_mut() {
            *k *= 0.5;
        }
        let obs = verify(&weak, 2_000, 3);
        let e25 = obs.iter().find(|o| o.equation == "Eq 25").unwrap();
        assert!(e25.violations > 0 && e25.worst_margin < 0.0);
    }
}
