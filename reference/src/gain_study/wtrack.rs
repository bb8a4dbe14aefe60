//! The pitch loop closed by the backstepping law in the w coordinates (w = Δ − v*(z), as
//! [`crate::sim::WPitchLoop`]) **with a time-varying command**: state `[Θ̃, Q, w]`, Θ̃ = Θ − Θc(t),
//! for the pitch-program runs of I4 (Fig 7), which [`crate::sim::simulate_pitch_w`] (constant Θc)
//! does not carry.
//!
//! Equations: Θ̃' = Q − Θ̇c(t), Q' = G(t) sin(sat Δ) (Eq 3 with Eq 7, Eq 56: U and W do not feed
//! back into it), Δ = w + v*(Θ̃, Q), Δ' = (−κ(y) − Δ)/τa with y = (1 + Θ̃² + Q²)² w (Eq 55 with
//! Θ̃ = Θ − Θc, as the autopilot computes it), and w' = Δ' − dv*/dr·(kp Θ̃' + kd Q'). U and W are
//! not integrated (their columns hold 0): use the trajectory for Θ, Q, Δ, Δc and the summaries.

use nalgebra::DMatrix;

use crate::autopilot::BacksteppingLaw;
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem};
use crate::nonlin::{sat, sigma, sigma_prime};
use crate::plant::{Plant, PlantState};
use crate::sim::{record_on_grid, Record, Row, Trajectory};

/// The tracking pitch loop in w.
pub struct WTrackingLoop<'a> {
    pub plant: Plant,
    pub law: &'a BacksteppingLaw,
    pub command: Command,
}

impl WTrackingLoop<'_> {
    /// v*(Θ̃, Q) and dv*/dr, r = kp Θ̃ + kd Q.
    fn v_star(&self, th: f64, q: f64) -> (f64, f64) {
        let l = self.law;
        let r = l.kp * th + l.kd * q;
        let s = sigma(r, l.delta_max);
        (-s.asin(), -sigma_prime(r, l.delta_max) / (1.0 - s * s).sqrt())
    }
}

impl OdeSystem for WTrackingLoop<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let (th, q, w) = (x[0], x[1], x[2]);
        let (v, dv) = self.v_star(th, q);
        let delta = w + v;
        let n2 = 1.0 + th * th + q * q;
        let dc = -self.law.kappa_of(n2 * n2 * w);
        let qdot = self.plant.g_of_t(t) * sat(delta, self.plant.vehicle.delta_max).sin();
        let thdot = q - self.command.theta_c_dot(t);
        dx[0] = thdot;
        dx[1] = qdot;
        dx[2] = (dc - delta) / self.plant.tau_a - dv * (self.law.kp * thdot + self.law.kd * qdot);
    }
    /// The dominant terms exactly, the curvature of v* left out (as [`crate::sim::WPitchLoop`]).
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let (th, q, w) = (x[0], x[1], x[2]);
        let (v, dv) = self.v_star(th, q);
        let delta = w + v;
        let n2 = 1.0 + th * th + q * q;
        let b = n2 * n2;
        let kprime = self.law.kappa_prime(b * w);
        let tau = self.plant.tau_a;
        let g = self.plant.g_of_t(t);
        let slope = if delta.abs() < self.plant.vehicle.delta_max { g * delta.cos() } else { 0.0 };
        let (kp, kd) = (self.law.kp, self.law.kd);
        let dd = [dv * kp, dv * kd, 1.0];
        let dy = [4.0 * n2 * th * w, 4.0 * n2 * q * w, b];
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        for j in 0..3 {
            let dqdot = slope * dd[j];
            jac[(1, j)] = dqdot;
            let dthdot = if j == 1 { 1.0 } else { 0.0 };
            jac[(2, j)] = (-kprime * dy[j] - dd[j]) / tau - dv * (kp * dthdot + kd * dqdot);
        }
        true
    }
}

/// A backstepping run with any command integrated in w, recorded every `dt_out` like
/// [`crate::sim::simulate`] (U, W columns 0).
pub fn simulate_tracking_w(
    plant: Plant,
    law: &BacksteppingLaw,
    command: Command,
    x0: &PlantState,
    t_end: f64,
    dt_out: f64,
    integrator: &mut dyn Integrator,
) -> Trajectory {
    let lp = WTrackingLoop { plant, law, command };
    let th0 = x0.theta - command.theta_c(0.0);
    let x = [th0, x0.q, x0.delta - lp.v_star(th0, x0.q).0];
    let row = |t: f64, x: &[f64; 3]| -> Row {
        let delta = x[2] + lp.v_star(x[0], x[1]).0;
        let n2 = 1.0 + x[0] * x[0] + x[1] * x[1];
        let theta_c = command.theta_c(t);
        Record {
            time: t,
            theta: x[0] + theta_c,
            q: x[1],
            delta,
            delta_sat: sat(delta, plant.vehicle.delta_max),
            delta_c: -law.kappa_of(n2 * n2 * x[2]),
            theta_c,
            u: 0.0,
            w: 0.0,
            g: plant.g_of_t(t),
            mass: plant.vehicle.mass(t),
        }
        .row()
    };
    record_on_grid(&lp, x, t_end, dt_out, integrator, row)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case_study::{execute, EngineOptions, Gains};
    use crate::design::backstepping::Variant;
    use crate::integrate::Radau5;
    use crate::scenario::Figure;
    use crate::sim::{summarize, Column};

    /// On samples of I4 (pitch program, Eq 56) with the paper's κ, the w-form run and the case
    /// study's Δ-form run of the full plant give the same Θ, Δ and the same verdict.
    #[test]
    fn tracking_w_form_matches_the_case_study_runs() {
        let gains = Gains::case_study(Variant::Paper);
        let law = gains.backstepping_law();
        let opts = EngineOptions::default();
        for run in Figure::Fig7.runs(3, 2) {
            let (td, sd) = execute(&run, &gains, &opts);
            assert!(sd.completed, "{}", run.id);
            let tw = simulate_tracking_w(
                run.plant,
                &law,
                run.command,
                &run.x0,
                run.t_end,
                opts.dt_out,
                &mut Radau5::new(opts.tol),
            );
            let sw = summarize(&tw, &run.command, run.t_end, &run.convergence);
            assert_eq!(td.rows.len(), tw.rows.len());
            assert_eq!(sd.converged, sw.converged, "{}", run.id);
            for (a, b) in td.rows.iter().zip(&tw.rows) {
                assert!((a[Column::Theta] - b[Column::Theta]).abs() < 1e-6, "{}: {a:?} vs {b:?}", run.id);
                assert!((a[Column::Delta] - b[Column::Delta]).abs() < 1e-6, "{}: {a:?} vs {b:?}", run.id);
                assert_eq!(a[Column::ThetaC], b[Column::ThetaC]);
            }
        }
    }
}
