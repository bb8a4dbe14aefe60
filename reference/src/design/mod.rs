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

/// Runs Eq 59, the κ synthesis (reading `variant`) and the sampled-loop design on `bx` and step
/// `h` (in [`STEP_RANGE`]); a bad box or step is refused with the parameter's name.
pub fn design_box(bx: &DesignBox, h: f64, variant: Variant) -> Result<BoxDesign, ParamError> {
    bx.validate()?;
    check(
        "step",
        h,
        h >= STEP_RANGE.lo && h <= STEP_RANGE.hi,
        &format!("{} s <= step <= {} s", STEP_RANGE.lo, STEP_RANGE.hi),
    )?;
    let pd = design_pd(&bx.specs, bx.g);
    let inputs = KappaInputs { kp: pd.kp, kd: pd.kd, g: bx.g, tau_a: bx.tau_a, delta_max: bx.delta_max };
    let kappa = synthesize(&inputs, variant);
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
                Err(e) => assert_eq!(e.name, name, "{e}"),
                Ok(_) => panic!("{name}: box {bx:?} h {h} accepted"),
            }
        }
    }
}
