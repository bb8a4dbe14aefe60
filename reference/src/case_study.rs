//! The case study's gains (computed, never typed in) and the execution of one scenario run with
//! the reference engine.

use crate::autopilot::{
    AdaptivePd, AdaptivePdDesign, Autopilot, Backstepping, BacksteppingLaw, BrakingBackstepping, LimitedBackstepping,
    Pd,
};
use crate::design::backstepping::{synthesize, KappaDesign, KappaInputs, Variant};
use crate::design::braking::design_braking;
use crate::design::held_check::{
    check_held, longest_certified_step, longest_step_text, HeldCheck, SampledLaw, THETA_ERR_DEFAULT,
};
use crate::design::pd::{design_pd, PdDesign, PdSpecs};
use crate::design::sampled::H_DOMAIN;
use crate::design::sampled::{design_sampled, design_scheduled, SampledDesign};
use crate::integrate::{Dopri5, Integrator, Radau5, Tolerances};
use crate::params::{Interval, UncertaintyBox};
use crate::scenario::{AutopilotKind, Run};
use crate::sim::{simulate, simulate_sampled_every, summarize, ClosedLoop, RunSummary, Trajectory};

/// Rounds to two decimals, as section 5 does with G̲, Ḡ, kp and kd before using them.
pub fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

/// Every gain of the case study, derived from the data of section 5.
#[derive(Debug, Clone)]
pub struct Gains {
    /// Eq 59 on the exact G̲ (unrounded).
    pub pd_exact: PdDesign,
    /// The gains flown: Eq 59 rounded to two decimals (kp = 0.43, kd = 0.99), as section 5.1.
    pub pd: Pd,
    /// The κ synthesis from the flown kp, kd and the printed (rounded) G range.
    pub kappa: KappaDesign,
    /// The backstepping gain set for a sampled loop (communication step 10 ms, margin 0.8).
    pub sampled: SampledDesign,
    /// The scheduled sampled set Δc = −κ1·(Δ − v*(z)) (lv_backstepping's gain_set = 2; a named
    /// departure from Eq 54's memory-less κ(y)), same box, step and margin as `sampled`.
    pub scheduled: SampledDesign,
    /// The lag-aware braking set (lv_backstepping's gain_set = 3, its default; `design::braking`),
    /// same box and step, from |Θ̃| ≤ 190 deg.
    pub braking: SampledDesign,
    pub adaptive: AdaptivePdDesign,
}

/// Which κ the backstepping law uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainSet {
    /// The synthesized κ of section 4.3 (continuous time only).
    Paper,
    /// κ1 of [`design_sampled`] in Δc = sat_Δ̄(−κ1·y), for a sampled loop (lv_backstepping's
    /// gain_set = 0; the limit: [`LimitedBackstepping`]).
    Sampled,
    /// κ1 of [`design_scheduled`] in Δc = sat_Δ̄(−κ1·(Δ − v*(z))) (lv_backstepping's gain_set = 2).
    Scheduled,
    /// The lag-aware braking set of [`design_braking`]: Δc = sat_Δ̄(v*_b − κ1·(Δ − v*_b))
    /// (lv_backstepping's gain_set = 3, its default).
    Braking,
}

impl GainSet {
    pub const ALL: [GainSet; 4] = [GainSet::Paper, GainSet::Sampled, GainSet::Scheduled, GainSet::Braking];
    /// `paper`, `sampled`, `scheduled` or `braking`.
    pub const fn name(self) -> &'static str {
        match self {
            GainSet::Paper => "paper",
            GainSet::Sampled => "sampled",
            GainSet::Scheduled => "scheduled",
            GainSet::Braking => "braking",
        }
    }

    /// lv_backstepping's `gain_set` parameter for this set: 0 sampled, 1 the paper's κ, 2 scheduled,
    /// 3 braking.
    pub const fn fmu_gain_set(self) -> i32 {
        match self {
            GainSet::Sampled => 0,
            GainSet::Paper => 1,
            GainSet::Scheduled => 2,
            GainSet::Braking => 3,
        }
    }
}

/// Communication step the default sampled gain set is designed for, s.
pub const SAMPLED_DESIGN_STEP: f64 = 0.01;
/// Safety factor of the default sampled gain set.
pub const SAMPLED_DESIGN_MARGIN: f64 = 0.8;

impl Gains {
    pub fn case_study(variant: Variant) -> Self {
        let bx = UncertaintyBox::case_study();
        let g = bx.g_exact();
        let pd_exact = design_pd(&PdSpecs::case_study(), g);
        let pd = Pd { kp: round2(pd_exact.kp), kd: round2(pd_exact.kd) };
        let inputs = KappaInputs {
            kp: pd.kp,
            kd: pd.kd,
            g: Interval::new(round2(g.lo), round2(g.hi)),
            tau_a: bx.tau_a,
            delta_max: crate::params::VehicleData::case_study().delta_max,
        };
        let kappa = synthesize(&inputs, variant);
        let sampled = design_sampled(pd.kp, pd.kd, inputs.g, inputs.tau_a, SAMPLED_DESIGN_STEP, SAMPLED_DESIGN_MARGIN);
        let scheduled =
            design_scheduled(pd.kp, pd.kd, inputs.g, inputs.tau_a, SAMPLED_DESIGN_STEP, SAMPLED_DESIGN_MARGIN);
        let braking = design_braking(
            pd.kp,
            pd.kd,
            inputs.g,
            inputs.tau_a,
            SAMPLED_DESIGN_STEP,
            inputs.delta_max,
            THETA_ERR_DEFAULT,
        );
        Self { pd_exact, pd, kappa, sampled, scheduled, braking, adaptive: AdaptivePdDesign::case_study() }
    }

    /// The same gains with both sampled sets designed for the communication step `h` instead of
    /// 10 ms (the κ synthesis' box and kp, kd, margin 0.8): what lv_backstepping designs for its
    /// step on that box. `h` = 10 ms gives `self`'s sets, bit for bit.
    pub fn with_sampled_step(&self, h: f64) -> Self {
        let (kp, kd, g, tau) = (self.pd.kp, self.pd.kd, self.kappa.inputs.g, self.kappa.inputs.tau_a);
        Self {
            sampled: design_sampled(kp, kd, g, tau, h, SAMPLED_DESIGN_MARGIN),
            scheduled: design_scheduled(kp, kd, g, tau, h, SAMPLED_DESIGN_MARGIN),
            braking: design_braking(kp, kd, g, tau, h, self.kappa.inputs.delta_max, THETA_ERR_DEFAULT),
            ..self.clone()
        }
    }

    /// The step rule of lv_backstepping (design::held_check) for the sampled set `set` of these
    /// gains designed for step `h` (see [`Gains::with_sampled_step`]), on the κ synthesis' box
    /// from |Θ̃0| = 190 deg with the command limit: the check, or the refusal naming the longest
    /// certified step. `GainSet::Paper` has no step rule (continuous time only): `Ok(None)`.
    pub fn certify_sampled(&self, set: GainSet, h: f64) -> Result<Option<HeldCheck>, String> {
        if set == GainSet::Paper {
            return Ok(None);
        }
        let (g, tau) = (self.kappa.inputs.g, self.kappa.inputs.tau_a);
        let law_for = |h: f64| {
            let at = self.with_sampled_step(h);
            SampledLaw {
                law: at.backstepping_law_with(set),
                scheduled: set == GainSet::Scheduled,
                limit: true,
                brake: if set == GainSet::Braking { at.braking.brake.map(|b| b.accel) } else { None },
            }
        };
        let check = check_held(&law_for(h), g, tau, h, THETA_ERR_DEFAULT);
        if check.certified {
            return Ok(Some(check));
        }
        let longest = longest_certified_step(law_for, g, tau, THETA_ERR_DEFAULT, H_DOMAIN.lo, h);
        Err(format!(
            "step {h} s: the {} set is not certified on the box G in [{}, {}] s^-2, tau_a in [{}, {}] s from 190 deg: \
             {}; {}",
            set.name(),
            g.lo,
            g.hi,
            tau.lo,
            tau.hi,
            check.describe(),
            longest_step_text(longest, H_DOMAIN.lo, h, "use the scheduled set")
        ))
    }

    /// The backstepping law with the paper's (synthesized) κ.
    pub fn backstepping_law(&self) -> BacksteppingLaw {
        self.backstepping_law_with(GainSet::Paper)
    }

    /// The backstepping law with the chosen gain set.
    pub fn backstepping_law_with(&self, set: GainSet) -> BacksteppingLaw {
        BacksteppingLaw {
            kp: self.pd.kp,
            kd: self.pd.kd,
            kappa: match set {
                GainSet::Paper => self.kappa.kappa,
                GainSet::Sampled => self.sampled.kappa,
                GainSet::Scheduled => self.scheduled.kappa,
                GainSet::Braking => self.braking.kappa,
            },
            delta_max: self.kappa.inputs.delta_max,
        }
    }

    /// The autopilot object for a kind (backstepping with the paper's κ).
    pub fn autopilot(&self, kind: AutopilotKind) -> Box<dyn Autopilot> {
        self.autopilot_with(kind, GainSet::Paper)
    }

    /// The autopilot object for a kind and a backstepping gain set.
    pub fn autopilot_with(&self, kind: AutopilotKind, set: GainSet) -> Box<dyn Autopilot> {
        match kind {
            AutopilotKind::Pd => Box::new(self.pd),
            AutopilotKind::Backstepping if set == GainSet::Paper => {
                Box::new(Backstepping { law: self.backstepping_law_with(set) })
            }
            AutopilotKind::Backstepping if set == GainSet::Braking => Box::new(BrakingBackstepping {
                law: self.backstepping_law_with(set),
                accel: self.braking.brake.map_or(f64::NAN, |b| b.accel),
            }),
            // The sampled sets with their command limit |Δc| ≤ Δ̄ (lv_backstepping's default
            // delta_c_limit = 1; a named departure from Eq 54, see LimitedBackstepping).
            AutopilotKind::Backstepping => Box::new(LimitedBackstepping {
                law: self.backstepping_law_with(set),
                scheduled: set == GainSet::Scheduled,
            }),
            AutopilotKind::AdaptivePd => Box::new(AdaptivePd::new(self.adaptive)),
        }
    }
}

/// Which integrator the reference engine uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Radau IIA for backstepping (its κ make the loop extremely stiff), Dormand–Prince otherwise.
    Auto,
    Dopri5,
    Radau5,
}

/// Reference-engine settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineOptions {
    pub solver: Solver,
    pub tol: Tolerances,
    /// Output interval, s.
    pub dt_out: f64,
    /// `Some(h)`: the sampled loop of a co-simulation with communication step h (Δc held over
    /// each step, plant and autopilot states integrated with Dormand–Prince at rtol 1e-12), as
    /// the FMUs do; `None`: the continuous loop.
    pub sampled: Option<f64>,
    /// Backstepping gain set.
    pub gain_set: GainSet,
}

impl Default for EngineOptions {
    fn default() -> Self {
        Self {
            solver: Solver::Auto,
            tol: Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() },
            dt_out: 0.05,
            sampled: None,
            gain_set: GainSet::Paper,
        }
    }
}

/// Runs one scenario run with the reference engine.
pub fn execute(run: &Run, gains: &Gains, opts: &EngineOptions) -> (Trajectory, RunSummary) {
    let ap = gains.autopilot_with(run.autopilot, opts.gain_set);
    let lp = ClosedLoop { plant: run.plant, autopilot: ap.as_ref(), command: run.command };
    if let Some(h) = opts.sampled {
        let tight = Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() };
        let every = (opts.dt_out / h).round().max(1.0) as usize;
        let traj = simulate_sampled_every(
            &lp,
            &run.x0,
            run.t_end,
            &run.convergence,
            h,
            every,
            &mut Dopri5::new(tight),
            &mut Dopri5::new(tight),
        );
        let summary = summarize(&traj);
        return (traj, summary);
    }
    let stiff = match opts.solver {
        Solver::Auto => run.autopilot == AutopilotKind::Backstepping,
        Solver::Radau5 => true,
        Solver::Dopri5 => false,
    };
    let mut integ: Box<dyn Integrator> =
        if stiff { Box::new(Radau5::new(opts.tol)) } else { Box::new(Dopri5::new(opts.tol)) };
    let traj = simulate(&lp, &run.x0, run.t_end, &run.convergence, opts.dt_out, integ.as_mut());
    let summary = summarize(&traj);
    (traj, summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gains_are_the_printed_ones() {
        let g = Gains::case_study(Variant::Paper);
        assert_eq!((g.pd.kp, g.pd.kd), (0.43, 0.99));
        assert_eq!(g.kappa.inputs.g, crate::params::G_PRINTED);
    }
}
