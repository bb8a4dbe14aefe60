//! The backstepping pitch loop in the coordinates w = Δ − v*(z), z = (Θ̃, Q): the part that the
//! three w forms share, written once — [`super::WPitchLoop`] (state `[Θ̃, Q, w]`, Θc constant),
//! [`crate::gain_study::WTrackingLoop`] (state `[Θ̃, Q, w]`, Θ̃' = Q − Θ̇c(t), the pitch program)
//! and [`super::WClosedLoop`] (state `[U, W, Q, Θ, w]`, the whole plant, exact partials).
//!
//! With r = kp Θ̃ + kd Q:
//!
//! ```text
//! v*(z)  = −arcsin σ(r)                                  (Eq 34, σ of Eq 35, σ' of Eq A.3)
//! Δ      = w + v*(z)
//! y      = β*(z)⁻¹·w = (1 + Θ̃² + Q²)² w                  (Eq 47; Eq 55 with Δ − v* = w)
//! Δc     = −κ(y)                                          (Eq 54)
//! Δ'     = (Δc − Δ)/τa                                    (Eq 6, Eq 15)
//! w'     = Δ' − dv*/dr·(kp Θ̃' + kd Q')                   (w' = Δ' − dv*/dt)
//! ∂w'    = (∂Δc − ∂Δ)/τa − d²v*/dr²·∂r·(kp Θ̃' + kd Q') − dv*/dr·(kp ∂Θ̃' + kd ∂Q')
//! ```
//!
//! Every function keeps the operation order of the code it replaced, so the three forms give the
//! same bits as before they shared it.

use nalgebra::DMatrix;

use super::{record_on_grid, Convergence, Record, Row, Trajectory};
use crate::autopilot::BacksteppingLaw;
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem};
use crate::nonlin::{sat, sigma, sigma_prime};
use crate::plant::Plant;
use std::f64::consts::PI;

/// Eq 34 with σ of Eq 35 (limit Δ̄ = `delta_max`) and σ' of Eq A.3: (v*(r), dv*/dr, d²v*/dr²),
/// v*(r) = −arcsin σ(r).
#[inline]
pub fn v_star_r(r: f64, delta_max: f64) -> (f64, f64, f64) {
    let s = sigma(r, delta_max);
    let sp = sigma_prime(r, delta_max);
    let c = PI / (2.0 * delta_max.sin());
    let x = c * r;
    let spp = -2.0 * c * x / ((1.0 + x * x) * (1.0 + x * x));
    let one = 1.0 - s * s;
    let root = one.sqrt();
    (-s.asin(), -sp / root, -(spp / root + sp * sp * s / (one * root)))
}

/// The law's quantities at one z = (Θ̃, Q) and w (module doc: Eq 34, Eq 47, Eq 54).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WPitch {
    /// r = kp Θ̃ + kd Q.
    pub r: f64,
    /// v*(z) (Eq 34) and its derivatives dv*/dr, d²v*/dr².
    pub v_star: f64,
    pub dv: f64,
    pub d2v: f64,
    /// Δ = w + v*(z).
    pub delta: f64,
    /// 1 + ‖z‖² and β*(z)⁻¹ = (1 + ‖z‖²)² (Eq 47).
    pub n2: f64,
    pub b: f64,
    /// y = β*(z)⁻¹·w (Eq 47).
    pub y: f64,
}

impl WPitch {
    /// At Θ̃ = `theta_err`, Q = `q` and w = `w`.
    #[inline]
    pub fn at(law: &BacksteppingLaw, theta_err: f64, q: f64, w: f64) -> Self {
        let r = law.kp * theta_err + law.kd * q;
        let (v_star, dv, d2v) = v_star_r(r, law.delta_max);
        let n2 = 1.0 + theta_err * theta_err + q * q;
        let b = n2 * n2;
        WPitch { r, v_star, dv, d2v, delta: w + v_star, n2, b, y: b * w }
    }
    /// Δc = −κ(y) (Eq 54).
    #[inline]
    pub fn delta_c(&self, law: &BacksteppingLaw) -> f64 {
        -law.kappa_of(self.y)
    }
    /// kp Θ̃' + kd Q' = dr/dt.
    #[inline]
    pub fn r_dot(law: &BacksteppingLaw, theta_err_dot: f64, q_dot: f64) -> f64 {
        law.kp * theta_err_dot + law.kd * q_dot
    }
    /// w' = (Δc − Δ)/τa − dv*/dr·(kp Θ̃' + kd Q') (Eq 6 minus dv*/dt).
    #[inline]
    pub fn w_dot(&self, law: &BacksteppingLaw, delta_c: f64, tau_a: f64, theta_err_dot: f64, q_dot: f64) -> f64 {
        let ddelta = (delta_c - self.delta) / tau_a;
        ddelta - self.dv * Self::r_dot(law, theta_err_dot, q_dot)
    }
    /// ∂w' along one direction from the partials of Δc, Δ, Θ̃', Q' along it (the chain rule of
    /// [`WPitch::w_dot`]). `curvature` = Some((∂r, kp Θ̃' + kd Q')) includes the term
    /// d²v*/dr²·∂r·(kp Θ̃' + kd Q') (the exact partials); None leaves it out (the approximate
    /// Jacobian of the 3-state loops).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn w_dot_partial(
        &self,
        law: &BacksteppingLaw,
        tau_a: f64,
        d_delta_c: f64,
        d_delta: f64,
        d_theta_err_dot: f64,
        d_q_dot: f64,
        curvature: Option<(f64, f64)>,
    ) -> f64 {
        let c = match curvature {
            Some((d_r, r_dot)) => self.d2v * d_r * r_dot,
            None => 0.0,
        };
        (d_delta_c - d_delta) / tau_a - c - self.dv * Self::r_dot(law, d_theta_err_dot, d_q_dot)
    }
}

/// The 3-state loop `[Θ̃, Q, w]` of [`super::WPitchLoop`] and [`crate::gain_study::WTrackingLoop`]
/// (U and W left out: Eq 13-Eq 15, they do not feed back): Θ̃' = Q − Θ̇c (Eq 13 with a moving
/// command), Q' = G(t) sin(sat Δ) (Eq 14, Eq 3), w' of [`WPitch::w_dot`] (Eq 15 in w). Needs τa > 0.
#[derive(Debug, Clone)]
pub(crate) struct WPitch3<'a> {
    pub plant: &'a Plant,
    pub law: &'a BacksteppingLaw,
}

impl WPitch3<'_> {
    /// The w state of a Δ-form state `[Θ̃, Q, Δ]` (the consistent start w0 = Δ0 − v*(z0)).
    #[inline]
    pub fn to_w(&self, x: &[f64; 3]) -> [f64; 3] {
        [x[0], x[1], x[2] - self.law.v_star(x[0], x[1])]
    }
    /// The Δ-form state `[Θ̃, Q, Δ]` of a w state.
    #[inline]
    pub fn to_delta(&self, x: &[f64; 3]) -> [f64; 3] {
        [x[0], x[1], x[2] + self.law.v_star(x[0], x[1])]
    }
    /// ẋ at (t, x) with Θ̇c = `theta_c_dot`.
    #[inline(always)]
    pub fn rhs(&self, t: f64, x: &[f64], theta_c_dot: f64, dx: &mut [f64]) {
        let (th, q, w) = (x[0], x[1], x[2]);
        let p = WPitch::at(self.law, th, q, w);
        let dc = p.delta_c(self.law);
        let qdot = self.plant.g_of_t(t) * sat(p.delta, self.plant.vehicle.delta_max).sin();
        let thdot = q - theta_c_dot;
        dx[0] = thdot;
        dx[1] = qdot;
        dx[2] = p.w_dot(self.law, dc, self.plant.tau_a, thdot, qdot);
    }
    /// The dominant terms exactly (the fast κ'(y)·β*⁻¹/τa direction and the plant); the curvature
    /// terms of v* (d²v*/dr²) are left out — Radau IIA's Newton iteration only needs an
    /// approximate Jacobian, and its error control sees the exact right-hand side. Θ̇c does not
    /// depend on the state.
    #[inline(always)]
    pub fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) {
        let (th, q, w) = (x[0], x[1], x[2]);
        let p = WPitch::at(self.law, th, q, w);
        let kprime = self.law.kappa_prime(p.y);
        let tau = self.plant.tau_a;
        let g = self.plant.g_of_t(t);
        let slope = if p.delta.abs() < self.plant.vehicle.delta_max { g * p.delta.cos() } else { 0.0 };
        let (kp, kd, dv, n2, b) = (self.law.kp, self.law.kd, p.dv, p.n2, p.b);
        // ∂Δ/∂(Θ̃, Q, w) = (dv·kp, dv·kd, 1); ∂y/∂(Θ̃, Q, w) = (4 n2 Θ̃ w, 4 n2 Q w, β*⁻¹).
        // ∂y is rounded as (4 n2 Θ̃)·w here and as (4 n2 w)·(Θ̃ ∂Θ̃ + Q ∂Q) in
        // `WClosedLoop::partials`: the same value; one grouping for both moves the gain study's
        // I4 tracking errors by up to 9e-12 (relative), so each keeps its own.
        let dd = [dv * kp, dv * kd, 1.0];
        let dy = [4.0 * n2 * th * w, 4.0 * n2 * q * w, b];
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        for j in 0..3 {
            let dqdot = slope * dd[j];
            jac[(1, j)] = dqdot;
            let dthdot = if j == 1 { 1.0 } else { 0.0 };
            jac[(2, j)] = p.w_dot_partial(self.law, tau, -kprime * dy[j], dd[j], dthdot, dqdot, None);
        }
    }
    /// The recorded row at (t, x) for Θc(t) = `theta_c` (U, W columns 0: not integrated).
    #[inline]
    pub fn row(&self, t: f64, x: &[f64], theta_c: f64) -> Row {
        let p = WPitch::at(self.law, x[0], x[1], x[2]);
        let plant = self.plant;
        Record {
            time: t,
            theta: x[0] + theta_c,
            q: x[1],
            delta: p.delta,
            delta_sat: sat(p.delta, plant.vehicle.delta_max),
            delta_c: p.delta_c(self.law),
            theta_c,
            u: 0.0,
            w: 0.0,
            g: plant.g_of_t(t),
            mass: plant.vehicle.mass(t),
        }
        .row()
    }
    /// Integrates `sys` (a loop built on this one) from the Δ-form start `x0` = `[Θ̃0, Q0, Δ0]`
    /// (w0 = Δ0 − v*(z0)), recording [`WPitch3::row`] with Θc(t) = `command.theta_c(t)` every
    /// `dt_out`, its extremes against `crit` at every accepted step (Θ̇c from `command`).
    pub fn simulate(
        &self,
        sys: &dyn OdeSystem,
        x0: &[f64; 3],
        command: &Command,
        (t_end, crit): (f64, &Convergence),
        dt_out: f64,
        integrator: &mut dyn Integrator,
    ) -> Trajectory {
        let row = |t, x: &[f64]| self.row(t, x, command.theta_c(t));
        record_on_grid(sys, self.to_w(x0), (t_end, crit), dt_out, integrator, row, |t| command.theta_c_dot(t))
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::case_study::{execute, EngineOptions, Gains};
    use crate::design::backstepping::Variant;
    use crate::integrate::Radau5;
    use crate::scenario::Run;
    use crate::sim::{summarize, Column};

    /// For each run, the w-form run `run_w(run, law, dt_out, integrator)` (paper κ, the case
    /// study's tolerances) against the case study's Δ-form run of the full plant: both complete,
    /// the same number of rows, the same verdict, Θ and Δ within 1e-6 rad, the same Θc.
    pub(crate) fn assert_w_runs_match_the_case_study(
        runs: &[Run],
        run_w: impl Fn(&Run, &BacksteppingLaw, f64, &mut dyn Integrator) -> Trajectory,
    ) {
        let gains = Gains::case_study(Variant::Paper);
        let law = gains.backstepping_law();
        let opts = EngineOptions::default();
        assert!(!runs.is_empty());
        for run in runs {
            let (td, sd) = execute(run, &gains, &opts);
            let tw = run_w(run, &law, opts.dt_out, &mut Radau5::new(opts.tol));
            let sw = summarize(&tw);
            assert!(sd.completed && sw.completed, "{}", run.id);
            assert_eq!(td.rows.len(), tw.rows.len(), "{}", run.id);
            assert_eq!(sd.converged, sw.converged, "{}", run.id);
            for (a, b) in td.rows.iter().zip(&tw.rows) {
                assert!((a[Column::Theta] - b[Column::Theta]).abs() < 1e-6, "{}: {a:?} vs {b:?}", run.id);
                assert!((a[Column::Delta] - b[Column::Delta]).abs() < 1e-6, "{}: {a:?} vs {b:?}", run.id);
                assert_eq!(a[Column::ThetaC], b[Column::ThetaC], "{}", run.id);
            }
        }
    }

    fn law() -> BacksteppingLaw {
        Gains::case_study(Variant::Paper).backstepping_law()
    }

    /// v*(r) is the law's own v*(z) (Eq 34, two implementations: the autopilot's and this one)
    /// to the bit, and dv*/dr, d²v*/dr² are its derivatives (central differences, 1e-7).
    #[test]
    fn v_star_r_is_the_law_and_its_derivatives() {
        let l = law();
        let mut n = 0;
        for (e, q) in [(0.0, 0.0), (3.1, 0.1), (-1.2, -0.05), (0.01, 0.002), (0.4, -0.3), (-0.2, 0.04)] {
            let r = l.kp * e + l.kd * q;
            let (v, dv, d2v) = v_star_r(r, l.delta_max);
            assert_eq!(v.to_bits(), l.v_star(e, q).to_bits(), "({e}, {q})");
            let h = 1e-5;
            let (vp, dvp, _) = v_star_r(r + h, l.delta_max);
            let (vm, dvm, _) = v_star_r(r - h, l.delta_max);
            let fd1 = (vp - vm) / (2.0 * h);
            let fd2 = (dvp - dvm) / (2.0 * h);
            assert!((fd1 - dv).abs() < 1e-7 * dv.abs().max(1.0), "r = {r}: dv {dv} vs {fd1}");
            assert!((fd2 - d2v).abs() < 1e-7 * d2v.abs().max(1.0), "r = {r}: d2v {d2v} vs {fd2}");
            // v* is odd and bounded by Δ̄ in magnitude, decreasing in r.
            assert!(v.abs() < l.delta_max && dv < 0.0 && (d2v == 0.0) == (r == 0.0), "r = {r}: {v} {dv} {d2v}");
            n += 1;
        }
        assert_eq!(n, 6);
    }

    /// y = β*(z)⁻¹·w is Eq 47/Eq 55 of the Δ form at Δ = w + v*(z), and w' = Δ' − dv*/dt along
    /// the flow (Δ' the actuator's (Δc − Δ)/τa, dv*/dt by central differences in time).
    #[test]
    fn w_point_is_the_delta_form() {
        let l = law();
        let tau = 2.5;
        for (e, q, w, e_dot, q_dot) in
            [(0.3, 0.02, 1e-12, 0.015, -0.01), (-1.0, -0.05, -3e-13, -0.05, 0.2), (2.0, 0.1, 0.2, 0.1, 0.0)]
        {
            let p = WPitch::at(&l, e, q, w);
            let y = l.y(e, q, p.delta);
            // y of the Δ form loses the digits of Δ − v* (Δ ≈ v*): compare to that rounding.
            let lost = 4.0 * f64::EPSILON * p.v_star.abs() * p.b;
            assert!((y - p.y).abs() <= lost + 1e-12 * p.y.abs(), "{y} vs {}", p.y);
            let dc = p.delta_c(&l);
            let wd = p.w_dot(&l, dc, tau, e_dot, q_dot);
            let h = 1e-5;
            let v_at = |s: f64| l.v_star(e + s * e_dot, q + s * q_dot);
            let dv_dt = (v_at(h) - v_at(-h)) / (2.0 * h);
            let ddelta = (dc - p.delta) / tau;
            assert!((wd + dv_dt - ddelta).abs() < 1e-8 * ddelta.abs().max(1.0), "{wd} + {dv_dt} vs {ddelta}");
        }
    }

    /// ∂w' with the curvature term is the directional derivative of w' (central differences
    /// along Θ̃ with Θ̃', Q' held); without it, it differs by exactly that term.
    #[test]
    fn w_dot_partial_is_the_chain_rule() {
        let l = law();
        let tau = 2.5;
        let (e, q, w, e_dot, q_dot) = (0.3, 0.02, 0.05, 0.015, -0.01);
        // With Δc held (∂Δc = 0) so that only v*, Δ and dv*/dr move with Θ̃.
        let dc = 0.01;
        let wd = |e: f64| WPitch::at(&l, e, q, w).w_dot(&l, dc, tau, e_dot, q_dot);
        let h = 1e-6;
        let fd = (wd(e + h) - wd(e - h)) / (2.0 * h);
        let p = WPitch::at(&l, e, q, w);
        let d_delta = p.dv * l.kp;
        let r_dot = WPitch::r_dot(&l, e_dot, q_dot);
        let exact = p.w_dot_partial(&l, tau, 0.0, d_delta, 0.0, 0.0, Some((l.kp, r_dot)));
        let approx = p.w_dot_partial(&l, tau, 0.0, d_delta, 0.0, 0.0, None);
        assert!((exact - fd).abs() < 1e-7 * fd.abs().max(1e-3), "{exact} vs {fd}");
        let curvature = p.d2v * l.kp * r_dot;
        assert!(curvature.abs() > 1e-6, "{curvature}");
        assert!(((approx - exact) - curvature).abs() < 1e-12, "{approx} {exact} {curvature}");
    }
}
