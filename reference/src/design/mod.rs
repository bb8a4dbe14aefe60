//! Gain designs: the PD gains of Eq 59 with the step metrics of Eq 58, the κ synthesis of
//! section 4.3 and Appendices A-D, and the numerical check of the inequalities its proof needs;
//! [`design_box`] runs all of them on a user's box (G, τa, Δ̄) and communication step.

pub mod backstepping;
pub mod pd;
pub mod sampled;
pub mod verify;

use serde::Serialize;

pub use backstepping::{synthesize, KappaDesign, Variant};
pub use pd::{design_pd, step_metrics, PdDesign, PdSpecs};

use crate::params::{check, Interval, ParamError};
use backstepping::KappaInputs;
use sampled::{design_sampled, SampledDesign};

/// The communication steps a box design accepts, s.
pub const STEP_RANGE: Interval = Interval::new(1e-4, 0.05);

/// Safety factor passed to [`design_sampled`] by [`design_box`].
pub const BOX_SAMPLED_MARGIN: f64 = 0.8;

/// What a user's vehicle is designed for: the G and τa intervals, the deflection limit and the
/// PD specifications of Eq 59.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DesignBox {
    /// [G̲, Ḡ], s⁻².
    pub g: Interval,
    /// [τ̲a, τ̄a], s.
    pub tau_a: Interval,
    /// Δ̄, rad.
    pub delta_max: f64,
    /// ζ̲ and ω̲n of Eq 59.
    pub specs: PdSpecs,
}

impl DesignBox {
    /// The case study's box as printed: G ∈ [1.13, 4.05] s⁻², τa ∈ [2.25, 2.75] s, Δ̄ = 10 deg,
    /// ζ̲ = 0.8, ω̲n = 0.7 rad/s.
    pub fn case_study() -> Self {
        Self {
            g: crate::params::G_PRINTED,
            tau_a: crate::params::UncertaintyBox::case_study().tau_a,
            delta_max: crate::params::VehicleData::case_study().delta_max,
            specs: PdSpecs::case_study(),
        }
    }

    /// Refuses a box the synthesis cannot handle, naming the parameter and the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("G_min", self.g.lo, self.g.lo > 0.0, "G_min > 0 s^-2")?;
        check("G_max", self.g.hi, self.g.hi >= self.g.lo, &format!("G_max >= G_min = {} s^-2", self.g.lo))?;
        check("tau_a_min", self.tau_a.lo, self.tau_a.lo > 0.0, "tau_a_min > 0 s")?;
        check(
            "tau_a_max",
            self.tau_a.hi,
            self.tau_a.hi >= self.tau_a.lo,
            &format!("tau_a_max >= tau_a_min = {} s", self.tau_a.lo),
        )?;
        check(
            "delta_max",
            self.delta_max,
            self.delta_max > 0.0 && self.delta_max < std::f64::consts::FRAC_PI_2,
            "0 < delta_max < pi/2 rad",
        )?;
        check("zeta_min", self.specs.zeta_min, self.specs.zeta_min > 0.0, "zeta_min > 0")?;
        check("omega_min", self.specs.omega_min, self.specs.omega_min > 0.0, "omega_min > 0 rad/s")?;
        Ok(())
    }
}

/// Every design of the crate on one box and communication step.
#[derive(Debug, Clone, Serialize)]
pub struct BoxDesign {
    pub design_box: DesignBox,
    /// Communication step of the sampled-loop set, s.
    pub h: f64,
    /// Eq 59 on G̲ (not rounded: the case study's two-decimal rounding is section 5.1's).
    pub pd: PdDesign,
    /// κ1..κ10 of Appendices A-D from that kp, kd and the box.
    pub kappa: KappaDesign,
    /// The sampled-loop gain set for the box and h.
    pub sampled: SampledDesign,
}

/// Why [`design_box`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// A parameter of the box or the step is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The synthesis overflowed: the box is too wide (κ grow like powers of Ḡ/G̲ and 1/τ̲a).
    #[error(
        "the κ synthesis overflows on this box ({which} = {value:e}): G in [{g_lo}, {g_hi}] s^-2, \
         tau_a in [{tau_lo}, {tau_hi}] s; narrow the box"
    )]
    Overflow { which: String, value: f64, g_lo: f64, g_hi: f64, tau_lo: f64, tau_hi: f64 },
}

/// Runs Eq 59, the κ synthesis (reading `variant`) and the sampled-loop design on `bx` and step
/// `h` (in [`STEP_RANGE`]); a bad box or step is refused with the parameter's name, a box whose
/// κ overflow f64 with [`DesignError::Overflow`].
pub fn design_box(bx: &DesignBox, h: f64, variant: Variant) -> Result<BoxDesign, DesignError> {
    bx.validate()?;
    check("step", h, STEP_RANGE.contains(h), &format!("{} s <= step <= {} s", STEP_RANGE.lo, STEP_RANGE.hi))?;
    let pd = design_pd(&bx.specs, bx.g);
    let inputs = KappaInputs { kp: pd.kp, kd: pd.kd, g: bx.g, tau_a: bx.tau_a, delta_max: bx.delta_max };
    let kappa = synthesize(&inputs, variant);
    if let Some((i, k)) = kappa.kappa.iter().enumerate().find(|(_, k)| !k.is_finite()) {
        return Err(DesignError::Overflow {
            which: format!("kappa_{}", i + 1),
            value: *k,
            g_lo: bx.g.lo,
            g_hi: bx.g.hi,
            tau_lo: bx.tau_a.lo,
            tau_hi: bx.tau_a.hi,
        });
    }
    let sampled = design_sampled(pd.kp, pd.kd, bx.g, bx.tau_a, h, BOX_SAMPLED_MARGIN);
    Ok(BoxDesign { design_box: *bx, h, pd, kappa, sampled })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_boxes_name_the_parameter() {
        let ok = DesignBox::case_study();
        assert!(design_box(&ok, 0.01, Variant::Paper).is_ok());
        let cases: [(&str, DesignBox, f64); 8] = [
            ("G_min", DesignBox { g: Interval::new(0.0, 4.0), ..ok }, 0.01),
            ("G_max", DesignBox { g: Interval::new(2.0, 1.0), ..ok }, 0.01),
            ("tau_a_min", DesignBox { tau_a: Interval::new(-1.0, 2.0), ..ok }, 0.01),
            ("tau_a_max", DesignBox { tau_a: Interval::new(2.0, 1.0), ..ok }, 0.01),
            ("delta_max", DesignBox { delta_max: 1.6, ..ok }, 0.01),
            ("delta_max", DesignBox { delta_max: 0.0, ..ok }, 0.01),
            ("step", ok, 0.06),
            ("G_max", DesignBox { g: Interval::new(1.0, f64::NAN), ..ok }, 0.01),
        ];
        for (name, bx, h) in cases {
            match design_box(&bx, h, Variant::Paper) {
                Err(DesignError::Param(e)) => assert_eq!(e.name, name, "{e}"),
                other => panic!("{name}: box {bx:?} h {h}: {other:?}"),
            }
        }
        // A box so wide that κ10 overflows is refused, not returned with infinities.
        let wide = DesignBox { g: Interval::new(1e-3, 1e3), tau_a: Interval::new(0.02, 5.0), ..ok };
        match design_box(&wide, 0.01, Variant::Paper) {
            Err(e @ DesignError::Overflow { .. }) => {
                assert!(e.to_string().contains("overflows on this box (kappa_7 = inf)"), "{e}")
            }
            other => panic!("{other:?}"),
        }
    }
}
