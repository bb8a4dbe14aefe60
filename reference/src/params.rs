//! Vehicle data of the case study (section 5) and the uncertainty boxes used by the designs.
//!
//! Eq 56: lc = lci + l̇c·t, I = Ii + İ·t, m = mi + ṁ·t.  The design treats lc, I, m, Tc and τa as
//! unknown constants inside the intervals below; G = lc·Tc/I (Eq 7) then ranges over
//! [G_min, G_max] with G_min = lc_min·Tc_min/I_max and G_max = lc_max·Tc_max/I_min (section 5.1).

use serde::Serialize;

/// A closed interval `[lo, hi]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub const fn new(lo: f64, hi: f64) -> Self {
        Self { lo, hi }
    }
    pub fn contains(&self, x: f64) -> bool {
        x >= self.lo && x <= self.hi
    }
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }
    /// `lo + u·(hi − lo)` for `u ∈ [0, 1]`.
    pub fn lerp(&self, u: f64) -> f64 {
        self.lo + u * (self.hi - self.lo)
    }
}

/// A parameter that was refused: which one, its value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value} is not allowed: expected {allowed}")]
pub struct ParamError {
    pub name: &'static str,
    pub value: f64,
    pub allowed: String,
}

pub(crate) fn check(name: &'static str, value: f64, ok: bool, allowed: &str) -> Result<(), ParamError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ParamError { name, value, allowed: allowed.to_string() })
    }
}

/// Standard gravity used for Eq 1, Eq 2 (the paper does not print g; it does not enter Eq 3, Eq 4).
pub const G0_STANDARD: f64 = 9.80665;

/// Vehicle data of section 5 (time histories of Eq 56, thrust, deflection limit, actuator).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleData {
    /// lci, m.
    pub lc0: f64,
    /// l̇c, m/s.
    pub lc_rate: f64,
    /// Ii, kg·m².
    pub i0: f64,
    /// İ, kg·m²/s.
    pub i_rate: f64,
    /// mi, kg.
    pub m0: f64,
    /// ṁ, kg/s.
    pub m_rate: f64,
    /// Nominal thrust Tc0, N.
    pub thrust_nominal: f64,
    /// Deflection limit Δ̄ (Eq 5), rad.
    pub delta_max: f64,
    /// Nominal actuator time constant τa (section 5.2), s.
    pub tau_nominal: f64,
    /// Flight time tf, s.
    pub tf: f64,
    /// Gravitational acceleration, m/s².
    pub g: f64,
}

impl Default for VehicleData {
    fn default() -> Self {
        Self::case_study()
    }
}

impl VehicleData {
    /// The data printed in section 5.
    pub const fn case_study() -> Self {
        Self {
            lc0: 1.0,
            lc_rate: 8.70e-4,
            i0: 9200.0,
            i_rate: -7.83,
            m0: 4700.0,
            m_rate: -3.84,
            thrust_nominal: 1.15e4,
            delta_max: 10.0 * std::f64::consts::PI / 180.0,
            tau_nominal: 2.5,
            tf: 575.0,
            g: G0_STANDARD,
        }
    }

    /// lc(t) of Eq 56.
    pub fn lc(&self, t: f64) -> f64 {
        self.lc0 + self.lc_rate * t
    }
    /// I(t) of Eq 56.
    pub fn inertia(&self, t: f64) -> f64 {
        self.i0 + self.i_rate * t
    }
    /// m(t) of Eq 56.
    pub fn mass(&self, t: f64) -> f64 {
        self.m0 + self.m_rate * t
    }

    /// Refuses data that makes the model meaningless over `[0, tf]`.
    pub fn validate(&self) -> Result<(), ParamError> {
        let pi2 = std::f64::consts::FRAC_PI_2;
        check("tf", self.tf, self.tf > 0.0, "tf > 0 s")?;
        check("lc0", self.lc0, self.lc0 > 0.0, "lc0 > 0 m")?;
        check("lc_rate", self.lc_rate, true, "a finite number")?;
        check("lc(tf)", self.lc(self.tf), self.lc(self.tf) > 0.0, "lc(t) > 0 m for all t in [0, tf]")?;
        check("I0", self.i0, self.i0 > 0.0, "I0 > 0 kg.m2")?;
        check("I_rate", self.i_rate, true, "a finite number")?;
        check("I(tf)", self.inertia(self.tf), self.inertia(self.tf) > 0.0, "I(t) > 0 kg.m2 for all t in [0, tf]")?;
        check("m0", self.m0, self.m0 > 0.0, "m0 > 0 kg")?;
        check("m_rate", self.m_rate, true, "a finite number")?;
        check("m(tf)", self.mass(self.tf), self.mass(self.tf) > 0.0, "m(t) > 0 kg for all t in [0, tf]")?;
        check("thrust", self.thrust_nominal, self.thrust_nominal > 0.0, "thrust > 0 N")?;
        check("delta_max", self.delta_max, self.delta_max > 0.0 && self.delta_max < pi2, "0 < delta_max < pi/2 rad")?;
        check("tau_a", self.tau_nominal, self.tau_nominal >= 0.0, "tau_a >= 0 s")?;
        check("g", self.g, self.g >= 0.0, "g >= 0 m/s2")?;
        Ok(())
    }

    /// The box spanned by Eq 56 over [0, tf] with ±`rel_thrust` thrust and ±`rel_tau` τa around
    /// the nominal values. For the case-study data it differs slightly from the printed box
    /// ([`UncertaintyBox::case_study`]): I(575) = 4697.75 vs 4700, Tc ± 10 % = [1.035, 1.265]e4
    /// vs [1.04, 1.27]e4.
    pub fn eq56_box(&self, rel_thrust: f64, rel_tau: f64) -> UncertaintyBox {
        let span = |a: f64, b: f64| Interval::new(a.min(b), a.max(b));
        UncertaintyBox {
            lc: span(self.lc(0.0), self.lc(self.tf)),
            inertia: span(self.inertia(0.0), self.inertia(self.tf)),
            mass: span(self.mass(0.0), self.mass(self.tf)),
            thrust: Interval::new(self.thrust_nominal * (1.0 - rel_thrust), self.thrust_nominal * (1.0 + rel_thrust)),
            tau_a: Interval::new(self.tau_nominal * (1.0 - rel_tau), self.tau_nominal * (1.0 + rel_tau)),
        }
    }
}

/// The intervals of section 5 in which the design must hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct UncertaintyBox {
    pub lc: Interval,
    pub inertia: Interval,
    pub mass: Interval,
    pub thrust: Interval,
    pub tau_a: Interval,
}

/// The G range as printed in section 5.1 (rounded to two decimals).
pub const G_PRINTED: Interval = Interval::new(1.13, 4.05);

impl UncertaintyBox {
    /// The intervals exactly as printed in section 5: lci = 1 <= lc <= lcf = 1.5 m,
    /// If = 4700 <= I <= Ii = 9200 kg m2, mf = 2492 <= m <= mi = 4700 kg,
    /// 1.04e4 <= Tc <= 1.27e4 N, 2.25 <= τa <= 2.75 s. The designs use this box.
    pub const fn case_study() -> Self {
        Self {
            lc: Interval::new(1.0, 1.5),
            inertia: Interval::new(4700.0, 9200.0),
            mass: Interval::new(2492.0, 4700.0),
            thrust: Interval::new(1.04e4, 1.27e4),
            tau_a: Interval::new(2.25, 2.75),
        }
    }

    /// Refuses a box in which the design is meaningless, naming the interval.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, iv) in
            [("lc", self.lc), ("I", self.inertia), ("m", self.mass), ("Tc", self.thrust), ("tau_a", self.tau_a)]
        {
            check(
                name,
                iv.lo,
                iv.lo > 0.0 && iv.lo <= iv.hi && iv.hi.is_finite(),
                "0 < lower bound <= upper bound < inf",
            )?;
        }
        Ok(())
    }

    /// The exact G range: G_min = lc_min·Tc_min/I_max, G_max = lc_max·Tc_max/I_min.
    pub fn g_exact(&self) -> Interval {
        Interval::new(self.lc.lo * self.thrust.lo / self.inertia.hi, self.lc.hi * self.thrust.hi / self.inertia.lo)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn case_study_end_values_match_section_5() {
        let v = VehicleData::case_study();
        // Printed: lcf = 1.5 m, If = 4700 kg m2, mf = 2492 kg.
        assert!((v.lc(575.0) - 1.5).abs() < 1e-3);
        assert!((v.inertia(575.0) - 4697.75).abs() < 1e-9); // printed, rounded: 4700
        assert!((v.mass(575.0) - 2492.0).abs() < 1.0);
        let b = v.eq56_box(0.10, 0.10);
        // Printed: 1.04e4 N <= Tc <= 1.27e4 N (10 % of 1.15e4, rounded), 2.25 s <= τa <= 2.75 s.
        assert!((b.thrust.lo - 1.035e4).abs() < 1.0 && (b.thrust.hi - 1.265e4).abs() < 1.0);
        assert!((b.tau_a.lo - 2.25).abs() < 1e-12 && (b.tau_a.hi - 2.75).abs() < 1e-12);
        assert!(b.lc.contains(1.25) && (b.inertia.lo - 4697.75).abs() < 1e-9);
    }

    #[test]
    fn g_range_rounds_to_printed() {
        let g = UncertaintyBox::case_study().g_exact();
        // 1.0·1.04e4/9200 = 1.1304 and 1.5·1.27e4/4700 = 4.0532: printed 1.13 and 4.05.
        assert!((g.lo - 1.130_434_8).abs() < 1e-6 && (g.hi - 4.053_191_5).abs() < 1e-6, "{g:?}");
        assert_eq!((g.lo * 100.0).round() / 100.0, G_PRINTED.lo);
        assert_eq!((g.hi * 100.0).round() / 100.0, G_PRINTED.hi);
    }

    #[test]
    fn validation_names_the_bad_value() {
        let mut v = VehicleData::case_study();
        v.delta_max = 2.0;
        let e = v.validate().unwrap_err();
        assert_eq!(e.name, "delta_max");
        assert!(e.to_string().contains("pi/2"));
        let mut v = VehicleData::case_study();
        v.m_rate = -10.0; // m(575) < 0
        assert_eq!(v.validate().unwrap_err().name, "m(tf)");
        let mut v = VehicleData::case_study();
        v.tau_nominal = -1.0;
        assert_eq!(v.validate().unwrap_err().name, "tau_a");
    }
}
