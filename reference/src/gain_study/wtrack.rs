//! The pitch loop closed by the backstepping law in the w coordinates (w = Δ − v*(z), as
//! [`crate::sim::WPitchLoop`]) **with a time-varying command**: state `[Θ̃, Q, w]`, Θ̃ = Θ − Θc(t),
//! for the pitch-program runs of I4 (Fig 7), which [`crate::sim::simulate_pitch_w`] (constant Θc)
//! does not carry.
//!
//! Equations: Θ̃' = Q − Θ̇c(t), Q' = G(t) sin(sat Δ) (Eq 3 with Eq 7, Eq 56: U and W do not feed
//! back into it), Δ = w + v*(Θ̃, Q), Δ' = (−κ(y) − Δ)/τa with y = (1 + Θ̃² + Q²)² w (Eq 55 with
//! Θ̃ = Θ − Θc, as the autopilot computes it), and w' = Δ' − dv*/dr·(kp Θ̃' + kd Q'). U and W are
//! not integrated (their columns hold 0): use the trajectory for Θ, Q, Δ, Δc and the summaries.
//! The right-hand side, the Jacobian and the recorded row are those of `sim::wcore` (shared with
//! [`crate::sim::WPitchLoop`], which is this loop with Θ̇c = 0).

use nalgebra::DMatrix;

use crate::autopilot::BacksteppingLaw;
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem};
use crate::plant::{Plant, PlantState};
use crate::sim::wcore::WPitch3;
use crate::sim::{Convergence, Trajectory};

/// The tracking pitch loop in w.
pub struct WTrackingLoop<'a> {
    pub plant: Plant,
    pub law: &'a BacksteppingLaw,
    pub command: Command,
}

impl WTrackingLoop<'_> {
    #[inline]
    fn core(&self) -> WPitch3<'_> {
        WPitch3 { plant: &self.plant, law: self.law }
    }
}

impl OdeSystem for WTrackingLoop<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.core().rhs(t, x, self.command.theta_c_dot(t), dx);
    }
    /// The dominant terms exactly, the curvature of v* left out (as [`crate::sim::WPitchLoop`]).
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        self.core().jacobian(t, x, jac);
        true
    }
}

/// A backstepping run with any command integrated in w, recorded every `dt_out` like
/// [`crate::sim::simulate`] (U, W columns 0; extremes against `crit` at every accepted step).
#[allow(clippy::too_many_arguments)]
pub fn simulate_tracking_w(
    plant: Plant,
    law: &BacksteppingLaw,
    command: Command,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    dt_out: f64,
    integrator: &mut dyn Integrator,
) -> Trajectory {
    let lp = WTrackingLoop { plant, law, command };
    let x0 = [x0.theta - command.theta_c(0.0), x0.q, x0.delta];
    lp.core().simulate(&lp, &x0, &command, (t_end, crit), dt_out, integrator)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Figure;
    use crate::sim::wcore::tests::assert_w_runs_match_the_case_study;

    /// On samples of I4 (pitch program, Eq 56) with the paper's κ, the w-form run and the case
    /// study's Δ-form run of the full plant give the same Θ, Δ and the same verdict.
    #[test]
    fn tracking_w_form_matches_the_case_study_runs() {
        assert_w_runs_match_the_case_study(&Figure::Fig7.runs(3, 2), |run, law, dt_out, integrator| {
            simulate_tracking_w(run.plant, law, run.command, &run.x0, run.t_end, &run.convergence, dt_out, integrator)
        });
    }
}
