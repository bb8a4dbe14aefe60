//! The saturation functions of the κ synthesis in intervals: σ (Eq 35), Φ = ∫σ (Eq 36), sin Δ̄
//! and the arcsin of v* (Eq 38), each enclosed at the ends of its argument where it is monotone.

use super::interval::{next_up, Iv, IvError};
use crate::design::backstepping::KappaDesign;

/// sin x for a float |x| ≤ 1, enclosed by the Taylor polynomial Σ_{k<N} (−1)^k x^(2k+1)/(2k+1)!
/// in intervals plus the remainder: the series alternates with terms decreasing in size for
/// |x| ≤ 1, so the error is at most the first omitted term |x|^(2N+1)/(2N+1)! (N = 12: < 10⁻²²).
pub fn sin_point(x: f64) -> Result<Iv, IvError> {
    if x.is_nan() || x.abs() > 1.0 {
        return Err(IvError::Invalid(x, x));
    }
    let xi = Iv::point(x);
    let x2 = xi.sqr();
    let mut term = xi;
    let mut sum = xi;
    let mut rem = x.abs();
    const N: usize = 12;
    for k in 1..=N {
        let d = Iv::point(((2 * k) * (2 * k + 1)) as f64);
        term = -(term * x2 / d);
        if k < N {
            sum = sum + term;
        } else {
            rem = term.mag();
        }
    }
    let rho = next_up(rem);
    Ok(sum + Iv { lo: -rho, hi: rho })
}

/// The constants every obligation needs, as intervals.
pub(super) struct Consts {
    pub(super) kp: Iv,
    pub(super) kd: Iv,
    /// c = 2 sin Δ̄/π (σ(r) = c·atan(r/c)).
    pub(super) c: Iv,
}

impl Consts {
    pub(super) fn new(d: &KappaDesign) -> Result<Consts, IvError> {
        let s = sin_point(d.inputs.delta_max)?;
        let c = Iv::point(2.0) * s / Iv::pi();
        Ok(Consts { kp: Iv::point(d.inputs.kp), kd: Iv::point(d.inputs.kd), c })
    }
    fn sigma_at(&self, x: f64) -> Iv {
        self.c * (Iv::point(x) / self.c).atan()
    }
    /// σ over an interval (σ increasing).
    pub(super) fn sigma(&self, r: Iv) -> Iv {
        Iv { lo: self.sigma_at(r.lo).lo, hi: self.sigma_at(r.hi).hi }
    }
    /// Φ(x) = c·[x·atan(x/c) − (c/2)·ln(1 + (x/c)²)] at a float x ≥ 0.
    fn phi_at(&self, x: f64) -> Result<Iv, IvError> {
        if x == 0.0 {
            return Ok(Iv::ZERO);
        }
        let u = Iv::point(x) / self.c;
        let v = self.c * (Iv::point(x) * u.atan() - Iv::point(0.5) * self.c * u.sqr().ln_1p()?);
        // Φ ≥ 0 (σ has the sign of its argument).
        Ok(Iv { lo: v.lo.max(0.0), hi: v.hi })
    }
    /// Φ over an interval (even, increasing in |r|).
    pub(super) fn phi(&self, r: Iv) -> Result<Iv, IvError> {
        let mig = if r.contains(0.0) { 0.0 } else { r.lo.abs().min(r.hi.abs()) };
        Ok(Iv { lo: self.phi_at(mig)?.lo, hi: self.phi_at(r.mag())?.hi })
    }
}

pub(super) fn abs(x: Iv) -> Iv {
    if x.lo >= 0.0 {
        x
    } else if x.hi <= 0.0 {
        -x
    } else {
        Iv { lo: 0.0, hi: x.mag() }
    }
}

/// An increasing function of one nonnegative interval argument, enclosed at its two ends.
pub(super) fn increasing(x: Iv, f: impl Fn(Iv) -> Iv) -> Iv {
    Iv { lo: f(Iv::point(x.lo.max(0.0))).lo, hi: f(Iv::point(x.hi)).hi }
}

/// sin over an interval inside [−1, 1] (increasing there), from [`sin_point`] at the ends.
pub(super) fn sin_iv(x: Iv) -> Result<Iv, IvError> {
    Ok(Iv { lo: sin_point(x.lo)?.lo, hi: sin_point(x.hi)?.hi })
}

/// arcsin over an interval inside (−1, 1): arcsin s = arctan(s/√(1 − s²)), increasing, so
/// enclosed at the two ends.
pub(super) fn asin_iv(s: Iv) -> Result<Iv, IvError> {
    let at = |x: f64| -> Result<Iv, IvError> {
        let p = Iv::point(x);
        let den = (Iv::ONE - p.sqr()).sqrt()?;
        Ok(p.checked_div(den)?.atan())
    };
    Ok(Iv { lo: at(s.lo)?.lo, hi: at(s.hi)?.hi })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sin_point encloses sin at a few points (libm's value, 1 ulp off at most, lies inside or
    /// within one ulp) and refuses |x| > 1.
    #[test]
    fn sin_point_encloses_and_refuses() {
        for x in [0.0, 1e-300, 0.1745329251994, -0.5, 1.0] {
            let s = sin_point(x).unwrap();
            let f: f64 = x.sin();
            assert!(s.lo <= next_up(f) && crate::proof::interval::next_down(f) <= s.hi, "{x}: {s}");
            assert!(s.width() <= 32.0 * f64::EPSILON * f.abs().max(1e-300), "{x}: {s}");
        }
        assert!(sin_point(1.5).is_err() && sin_point(f64::NAN).is_err());
    }
}
