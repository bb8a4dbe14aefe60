//! The scalar nonlinearities of the paper: the deflection saturation (Eq 5), the smooth
//! saturation σ (Eq 35), its integral Φ (section 4.3), and τ, the inverse of σ² (Appendix B).

use std::f64::consts::PI;

/// Eq 5: sat_Δ̄(Δ) = clamp(Δ, −Δ̄, Δ̄).
pub fn sat(delta: f64, delta_max: f64) -> f64 {
    delta.clamp(-delta_max, delta_max)
}

/// Eq 35: σ(r) = (2 sin Δ̄/π)·arctan(π r/(2 sin Δ̄)); a smooth, strictly increasing saturation with
/// limit sin Δ̄.
pub fn sigma(r: f64, delta_max: f64) -> f64 {
    let s = delta_max.sin();
    2.0 * s / PI * (PI * r / (2.0 * s)).atan()
}

/// Eq A.3: σ'(r) = 1/(1 + (π r/(2 sin Δ̄))²).
pub fn sigma_prime(r: f64, delta_max: f64) -> f64 {
    let x = PI * r / (2.0 * delta_max.sin());
    1.0 / (1.0 + x * x)
}

/// Φ(r) = ∫₀ʳ σ(s) ds (section 4.3, Eq 36), in closed form:
/// Φ(r) = c·[r·atan(r/c) − (c/2)·ln(1 + (r/c)²)] with c = 2 sin Δ̄/π.
pub fn phi(r: f64, delta_max: f64) -> f64 {
    let c = 2.0 * delta_max.sin() / PI;
    let x = r / c;
    c * (r * x.atan() - 0.5 * c * (x * x).ln_1p())
}

/// Appendix B: τ, the inverse of σ² on [0, ∞): τ(r) = (2 sin Δ̄/π)·tan(π√r/(2 sin Δ̄)),
/// defined for 0 <= r < sin² Δ̄.
pub fn tau_inv_sigma2(r: f64, delta_max: f64) -> f64 {
    let s = delta_max.sin();
    2.0 * s / PI * (PI * r.sqrt() / (2.0 * s)).tan()
}

#[cfg(test)]
mod tests {
    use super::*;
    const D: f64 = 10.0 * PI / 180.0;

    #[test]
    fn sigma_is_a_smooth_saturation() {
        assert_eq!(sigma(0.0, D), 0.0);
        assert!((sigma(1e-6, D) - 1e-6).abs() < 1e-15);
        assert!(sigma(1e9, D) < D.sin() && sigma(1e9, D) > D.sin() * 0.999_999);
        assert!((sigma(-0.3, D) + sigma(0.3, D)).abs() < 1e-16);
        // σ(r) <= r for r >= 0 (used in A.9 and D.2).
        for i in 0..100 {
            let r = i as f64 * 0.05;
            assert!(sigma(r, D) <= r + 1e-16);
        }
    }

    #[test]
    fn derivative_and_integral_are_consistent() {
        let h = 1e-6;
        for &r in &[-2.0, -0.1, 0.0, 0.05, 0.3, 1.7] {
            let ds = (sigma(r + h, D) - sigma(r - h, D)) / (2.0 * h);
            assert!((ds - sigma_prime(r, D)).abs() < 1e-8, "σ' at {r}");
            let dphi = (phi(r + h, D) - phi(r - h, D)) / (2.0 * h);
            assert!((dphi - sigma(r, D)).abs() < 1e-8, "Φ' at {r}");
        }
        // Φ(r) <= r²/2 (Appendix A).
        for &r in &[0.01, 0.2, 1.0, 10.0] {
            assert!(phi(r, D) <= r * r / 2.0);
        }
    }

    #[test]
    fn tau_inverts_sigma_squared() {
        for &r in &[0.0, 0.01, 0.1, 1.0, 3.0] {
            let s2 = sigma(r, D).powi(2);
            assert!((tau_inv_sigma2(s2, D) - r).abs() < 1e-9 * (1.0 + r));
        }
    }

    #[test]
    fn sat_clamps() {
        assert_eq!(sat(0.5, D), D);
        assert_eq!(sat(-0.5, D), -D);
        assert_eq!(sat(0.1, D), 0.1);
    }
}
