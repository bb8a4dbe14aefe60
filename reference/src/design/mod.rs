//! Gain designs: the PD gains of Eq 59 with the step metrics of Eq 58, the κ synthesis of
//! section 4.3 and Appendices A-D, and the numerical check of the inequalities its proof needs;
//! [`design_box`] runs all of them on a user's box (G, τa, Δ̄) and communication step.

pub mod backstepping;
pub mod braking;
pub mod held_check;
pub mod margins;
pub mod pd;
pub mod sampled;
pub mod verify;

use serde::Serialize;

pub use backstepping::{synthesize, KappaDesign, Variant};
pub use pd::{design_pd, step_metrics, PdDesign, PdSpecs};

use crate::autopilot::BacksteppingLaw;
use crate::params::{check, Interval, ParamError};
use backstepping::KappaInputs;
use braking::design_braking;
use held_check::{check_held, longest_certified_step, longest_step_text, HeldCheck, SampledLaw, THETA_ERR_DEFAULT};
use sampled::{design_sampled_for, design_scheduled, SampledDesign, H_DOMAIN};

/// The communication steps a box design accepts, s.
pub const STEP_RANGE: Interval = Interval::new(1e-4, 0.05);

/// Safety factor of the sampled sets of [`design_box`].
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
    /// Largest attitude error |Θ − Θc| the step is certified from, rad (lv_backstepping's
    /// `theta_err_max`; default [`THETA_ERR_DEFAULT`] = 190 deg).
    pub theta_err_max: f64,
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
            theta_err_max: THETA_ERR_DEFAULT,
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
        check(
            "theta_err_max",
            self.theta_err_max,
            self.theta_err_max > 0.0 && self.theta_err_max <= 2.0 * std::f64::consts::PI,
            "0 < theta_err_max <= 2 pi rad",
        )?;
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
    /// The memory-less sampled set for the box and h (lv_backstepping's gain_set = 0; B̄ from
    /// `theta_err_max`).
    pub sampled: SampledDesign,
    /// The scheduled sampled set (gain_set = 2).
    pub scheduled: SampledDesign,
    /// The lag-aware braking set (gain_set = 3, the FMU's default; [`braking`]) and its
    /// certificate on the box at h ([`held_check`], every corner also with Δc one step late):
    /// [`design_box`] refuses a step it fails.
    pub braking: SampledDesign,
    pub check: HeldCheck,
}

/// The default gain set and why (printed by `lvfmu design`, logged by lv_backstepping).
pub const DEFAULT_SET_REASON: &str = "the lag-aware braking set (lv_backstepping gain_set = 3): |delta_c| <= \
     delta_max by construction, so |delta| <= delta_max in every master (one step late included); its inner gain \
     per step is at most 0.25, so the held loop stays smooth when delta_c arrives one step late (libcosim, Ecos), \
     and its square-root braking curve keeps a lag budget, so the stage stops at theta_c instead of swinging past \
     it (paper's box, 10 ms: every corner of I3 and I4 within 0.5 deg after at most 20 s)";

/// The law the FMU flies with sampled design `s` on a box with Δ̄ = `delta_max` (the command
/// limit on).
pub fn limited_law(s: &SampledDesign, delta_max: f64) -> SampledLaw {
    SampledLaw {
        law: BacksteppingLaw { kp: s.kp, kd: s.kd, kappa: s.kappa, delta_max },
        scheduled: s.scheduled,
        limit: true,
        brake: s.brake.map(|b| b.accel),
    }
}

/// Why [`design_box`] refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// A parameter of the box or the step is out of range.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The default set designed for the step does not pass the held-loop check on the box.
    #[error(
        "step {h} s is not certified on the box G in [{g_lo}, {g_hi}] s^-2, tau_a in [{tau_lo}, {tau_hi}] s \
         from |theta - theta_c| <= {theta_err_max} rad: {why}; {longest}"
    )]
    NotCertified {
        h: f64,
        g_lo: f64,
        g_hi: f64,
        tau_lo: f64,
        tau_hi: f64,
        theta_err_max: f64,
        why: String,
        longest: String,
    },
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
    let sampled = design_sampled_for(pd.kp, pd.kd, bx.g, bx.tau_a, h, BOX_SAMPLED_MARGIN, bx.theta_err_max);
    let scheduled = design_scheduled(pd.kp, pd.kd, bx.g, bx.tau_a, h, BOX_SAMPLED_MARGIN);
    let braking_for = |h: f64| design_braking(pd.kp, pd.kd, bx.g, bx.tau_a, h, bx.delta_max, bx.theta_err_max);
    let braking = braking_for(h);
    let mut check = check_held(&limited_law(&braking, bx.delta_max), bx.g, bx.tau_a, h, bx.theta_err_max);
    // The linearised held loop must be stable on the box's grid too, in step and one step late.
    if let Some(b) = braking.brake {
        check.certified &= b.radius_in_step < 1.0 && b.radius_late < 1.0;
    }
    if !check.certified {
        let law_for = |h: f64| limited_law(&braking_for(h), bx.delta_max);
        let longest = longest_step_text(
            longest_certified_step(law_for, bx.g, bx.tau_a, bx.theta_err_max, H_DOMAIN.lo, h),
            H_DOMAIN.lo,
            h,
            "narrow the box or theta_err_max",
        );
        return Err(DesignError::NotCertified {
            h,
            g_lo: bx.g.lo,
            g_hi: bx.g.hi,
            tau_lo: bx.tau_a.lo,
            tau_hi: bx.tau_a.hi,
            theta_err_max: bx.theta_err_max,
            why: check.describe(),
            longest,
        });
    }
    Ok(BoxDesign { design_box: *bx, h, pd, kappa, sampled, scheduled, braking, check })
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
