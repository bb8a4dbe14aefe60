//! The pitch loop closed by the backstepping law in the coordinates w = Δ − v*(z) (Eq 34, Eq 47):
//! state `[Θ̃, Q, w]`, Θc constant, τa > 0. The same system as [`super::PitchLoop`] with
//! [`crate::autopilot::Backstepping`] (the Δ-form, kept as the check), written so that
//! y = β*(z)⁻¹·w (Eq 47) is computed from the state instead of from the difference Δ − v*(z) of
//! two nearly equal numbers: with the paper's κ (κ1 ≈ 2e11 … κ10 ≈ 1e98) that difference's
//! round-off is amplified by κ and the implicit solver must resolve it; in w it is not there.
//!
//! Equations: Δ = w + v*(Θ̃, Q), Θ̃' = Q, Q' = G sin(sat Δ), Δ' = (−κ(y) − Δ)/τa with
//! y = (1 + Θ̃² + Q²)² w, and w' = Δ' − ∂v*/∂Θ̃·Θ̃' − ∂v*/∂Q·Q'. A consistent start is
//! w0 = Δ0 − v*(z0). The right-hand side, the Jacobian and the recorded row are those of
//! `sim::wcore` ([`super::WPitch`]; shared with [`crate::gain_study::WTrackingLoop`], Θ̇c = 0 here).

use nalgebra::DMatrix;

use super::wcore::WPitch3;
use super::{Convergence, Trajectory};
use crate::autopilot::BacksteppingLaw;
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem};
use crate::plant::{Plant, PlantState};

/// [`super::PitchLoop`] + backstepping in the w coordinates.
pub struct WPitchLoop<'a> {
    pub plant: Plant,
    pub law: &'a BacksteppingLaw,
}

impl WPitchLoop<'_> {
    #[inline]
    fn core(&self) -> WPitch3<'_> {
        WPitch3 { plant: &self.plant, law: self.law }
    }
    /// The w state of a Δ-form state `[Θ̃, Q, Δ]`.
    pub fn to_w(&self, x: &[f64; 3]) -> [f64; 3] {
        self.core().to_w(x)
    }
    /// The Δ-form state `[Θ̃, Q, Δ]` of a w state.
    pub fn to_delta(&self, x: &[f64; 3]) -> [f64; 3] {
        self.core().to_delta(x)
    }
}

impl OdeSystem for WPitchLoop<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.core().rhs(t, x, 0.0, dx);
    }
    /// The approximate Jacobian of `sim::wcore` (the curvature of v* left out).
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        self.core().jacobian(t, x, jac);
        true
    }
}

/// A constant-command backstepping run (Figs 6, the set I3) integrated in the w form, recorded
/// every `dt_out` like [`super::simulate`] (extremes against `crit` at every accepted step). U and W are not integrated (Eq 13-Eq 15: they do not
/// feed back into the pitch loop): their columns hold 0, so use this for Θ, Q, Δ, Δc and the
/// summaries, not for U, W.
#[allow(clippy::too_many_arguments)]
pub fn simulate_pitch_w(
    plant: Plant,
    law: &BacksteppingLaw,
    theta_c: f64,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    dt_out: f64,
    integrator: &mut dyn Integrator,
) -> Trajectory {
    let lp = WPitchLoop { plant, law };
    let x0 = [x0.theta - theta_c, x0.q, x0.delta];
    lp.core().simulate(&lp, &x0, &Command::Constant(theta_c), (t_end, crit), dt_out, integrator)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::Backstepping;
    use crate::case_study::Gains;
    use crate::design::backstepping::Variant;
    use crate::integrate::{Integrator, Radau5, Tolerances};
    use crate::scenario::Figure;
    use crate::sim::wcore::tests::assert_w_runs_match_the_case_study;
    use crate::sim::PitchLoop;

    /// On samples of I3 the w-form run and the case study's Δ-form run (full closed loop,
    /// Radau IIA) give the same Θ, Δ and the same verdict.
    #[test]
    fn w_form_runs_match_the_case_study_runs() {
        assert_w_runs_match_the_case_study(&Figure::Fig6.runs(4, 5), |run, law, dt_out, integrator| {
            simulate_pitch_w(run.plant, law, 0.0, &run.x0, run.t_end, &run.convergence, dt_out, integrator)
        });
    }

    /// The w form and the Δ form (the check) integrate the same loop: the paper's κ at a
    /// sample of I3 and at the stiff corner, Θ̃ and Q along the way and Δ at the end.
    #[test]
    fn w_form_matches_the_delta_form() {
        let gains = Gains::case_study(Variant::Paper);
        let law = gains.backstepping_law();
        let bs = Backstepping { law: law.clone() };
        let tol = Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() };
        for (x0, g, tau) in [([std::f64::consts::PI, 0.1, 0.0], 1.13, 2.75), ([-1.2, -0.05, 0.02], 3.3, 2.3)] {
            let plant = Plant::constant_g(g, tau);
            let dl = PitchLoop { plant, autopilot: &bs };
            let wl = WPitchLoop { plant, law: &law };
            let (mut xd, mut xw) = (x0, wl.to_w(&x0));
            let (mut rd, mut rw) = (Radau5::new(tol), Radau5::new(tol));
            let (mut td, mut tw) = (0.0, 0.0);
            for k in 1..=12 {
                let t1 = 5.0 * k as f64;
                assert!(rd.advance(&dl, &mut td, &mut xd, t1).is_ok());
                assert!(rw.advance(&wl, &mut tw, &mut xw, t1).is_ok());
                let back = wl.to_delta(&xw);
                assert!(
                    (back[0] - xd[0]).abs() < 1e-6 && (back[1] - xd[1]).abs() < 1e-6,
                    "t = {t1}: {back:?} vs {xd:?}"
                );
            }
            assert!(xw[0].abs() < 1e-8 && xd[0].abs() < 1e-8, "{xw:?} {xd:?}");
            assert!(rw.stats().accepted < rd.stats().accepted, "w form {:?}, Δ form {:?}", rw.stats(), rd.stats());
        }
    }
}
