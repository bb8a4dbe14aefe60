//! The whole closed loop — plant of Eqs 1-6 with Eq 56 (time-varying G, U, W), actuator lag,
//! backstepping law of Eqs 34, 47, 54, 55 and a time-varying command Θc(t) — in the
//! coordinates w = Δ − v*(z) (z = (Θ − Θc, Q)): state `[U, W, Q, Θ, w]`, the plant's layout with
//! the actuator state Δ replaced by w. This is [`super::ClosedLoop`] with
//! [`crate::autopilot::Backstepping`] (the Δ form, kept as the check) written so that
//! y = β*(z)⁻¹·w (Eq 47) comes from the state, not from the difference Δ − v*(z) of two nearly
//! equal numbers that κ1 ≈ 2e11 … κ10 ≈ 1e98 amplify; [`super::WPitchLoop`] is its 3-state,
//! constant-G, constant-Θc special case.
//!
//! Equations, with Θ̃ = Θ − Θc(t), r = kp Θ̃ + kd Q, v*(r) = −arcsin σ(r) (Eq 34),
//! Δ = w + v*, y = (1 + Θ̃² + Q²)² w (Eq 47), Δc = −κ(y) (Eq 54), a = Tc/m(t):
//!
//! ```text
//! U' = −g cos Θ + a cos(sat Δ) − Q W        (Eq 1)
//! W' = −g sin Θ + a sin(sat Δ) + Q U        (Eq 2)
//! Q' = G(t) sin(sat Δ)                      (Eq 3, Eq 56)
//! Θ' = Q                                    (Eq 4)
//! w' = (Δc − Δ)/τa − v*'(r)·(kp (Q − Θc') + kd Q')   (Eq 6 minus dv*/dt)
//! ```
//!
//! A consistent start is w0 = Δ0 − v*(z0). The Jacobian ([`WClosedLoop::partials`]) is exact,
//! with respect to the five states and the two command inputs Θc, Θc' (what a Model Exchange FMU
//! declares), including the curvature of v* (d²v*/dr²). Needs τa > 0 (the law is designed for
//! the actuator lag; with τa = 0 there is no actuator state to replace).

use nalgebra::DMatrix;

use super::wcore::WPitch;
use super::{record_on_grid, Convergence, Record, Row, Trajectory};
use crate::autopilot::BacksteppingLaw;
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem};
use crate::nonlin::sat;
use crate::plant::{Plant, PlantState, IDELTA, IQ, ITHETA, IU, IW, N_PLANT};

/// Index of w = Δ − v*(z) in the state (where the plant has Δ).
pub const IWD: usize = IDELTA;
/// Number of knowns of [`WClosedLoop::partials`]: the 5 states, Θc, Θc'.
pub const N_KNOWN: usize = N_PLANT + 2;
/// Column of Θc in the partials.
pub const K_THETA_C: usize = N_PLANT;
/// Column of Θc' in the partials.
pub const K_THETA_C_DOT: usize = N_PLANT + 1;

/// The command seen by the loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThetaCommand {
    /// Θc(t) = `theta_c` + `theta_c_dot`·(t − `t0`): an FMU's input and its derivative, held
    /// (or extrapolated) from the communication point `t0`.
    Ramp { t0: f64, theta_c: f64, theta_c_dot: f64 },
    /// A guidance command of the case study.
    Guidance(Command),
}

impl ThetaCommand {
    /// (Θc(t), Θc'(t)).
    pub fn at(&self, t: f64) -> (f64, f64) {
        match self {
            ThetaCommand::Ramp { t0, theta_c, theta_c_dot } => (theta_c + theta_c_dot * (t - t0), *theta_c_dot),
            ThetaCommand::Guidance(c) => (c.theta_c(t), c.theta_c_dot(t)),
        }
    }
}

/// Everything the loop computes at one (t, x): the applied quantities and the derivative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WPoint {
    /// Θc, Θc'.
    pub theta_c: f64,
    pub theta_c_dot: f64,
    /// v*(z) (Eq 34).
    pub v_star: f64,
    /// Δ = w + v*(z).
    pub delta: f64,
    /// sat(Δ) (Eq 5).
    pub delta_sat: f64,
    /// y = (1 + ‖z‖²)² w (Eq 47).
    pub y: f64,
    /// Δc = −κ(y) (Eq 54).
    pub delta_c: f64,
    /// G(t), m(t).
    pub g: f64,
    pub mass: f64,
    /// The state derivative.
    pub dx: [f64; N_PLANT],
}

/// The partial derivatives at one (t, x) with respect to `[U, W, Q, Θ, w, Θc, Θc']`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WPartials {
    /// ∂ẋ_i/∂k.
    pub dx: [[f64; N_KNOWN]; N_PLANT],
    pub delta: [f64; N_KNOWN],
    pub delta_sat: [f64; N_KNOWN],
    pub y: [f64; N_KNOWN],
    pub delta_c: [f64; N_KNOWN],
}

/// The quantities shared by [`WClosedLoop::eval`] and [`WClosedLoop::partials`] at one (t, x).
struct At {
    theta_c: f64,
    theta_c_dot: f64,
    /// Θ̃ = Θ − Θc.
    e: f64,
    z: WPitch,
    /// sat Δ, its sine and cosine; sin Θ, cos Θ.
    ds: f64,
    sd: f64,
    cd: f64,
    st: f64,
    ct: f64,
    /// m(t), Tc/m, G(t), Q' = G sin(sat Δ).
    mass: f64,
    a: f64,
    g: f64,
    qdot: f64,
}

/// Plant + actuator + backstepping + command in the w coordinates (module doc).
#[derive(Debug, Clone)]
pub struct WClosedLoop<'a> {
    pub plant: Plant,
    pub law: &'a BacksteppingLaw,
    pub command: ThetaCommand,
}

impl WClosedLoop<'_> {
    /// v*(z) at (t, Θ, Q).
    pub fn v_star(&self, t: f64, theta: f64, q: f64) -> f64 {
        let (tc, _) = self.command.at(t);
        self.law.v_star(theta - tc, q)
    }

    /// The w-form state of a Δ-form state `[U, W, Q, Θ, Δ]` at t (the consistent start
    /// w0 = Δ0 − v*(z0)).
    pub fn to_w(&self, t: f64, x: &[f64; N_PLANT]) -> [f64; N_PLANT] {
        let mut o = *x;
        o[IWD] = x[IDELTA] - self.v_star(t, x[ITHETA], x[IQ]);
        o
    }

    /// The Δ-form state `[U, W, Q, Θ, Δ]` of a w-form state at t.
    pub fn to_delta(&self, t: f64, x: &[f64; N_PLANT]) -> [f64; N_PLANT] {
        let mut o = *x;
        o[IDELTA] = x[IWD] + self.v_star(t, x[ITHETA], x[IQ]);
        o
    }

    /// The start on the slow manifold: `x` with w replaced by the root of w' = 0 at fixed
    /// (t, U, W, Q, Θ) — the end of the initial boundary layer, in which an off-manifold Δ0 (e.g.
    /// Δ0 = 0 at a large attitude error) reaches v*(z) within about τa/(κ1 β*⁻¹) ≈ 1e-12 s while
    /// Θ and Q move by less than |Q|·1e-12. With the paper's κ the layer's own rates (up to 1e110
    /// rad/s at Δ0 = 0, Θ̃0 = 180 deg) are beyond what an importer's error-controlled solver
    /// can start from; on the manifold they are those of the slow loop. w' is strictly
    /// decreasing in w (the −κ′(y)·β*⁻¹/τa term dominates), so the root is bracketed from w = 0
    /// and found by bisection to the last bit.
    pub fn slow_start(&self, t: f64, x: &[f64; N_PLANT]) -> [f64; N_PLANT] {
        let f = |w: f64| {
            let mut xs = *x;
            xs[IWD] = w;
            self.eval(t, &xs).dx[IWD]
        };
        let f0 = f(0.0);
        if f0 == 0.0 || !f0.is_finite() {
            return {
                let mut o = *x;
                o[IWD] = 0.0;
                o
            };
        }
        // The root has the sign of w'(0); expand the bracket until w' changes sign.
        let dir = f0.signum();
        let (mut lo, mut hi) = (0.0f64, dir * 1e-16);
        while f(hi).signum() == dir && hi.abs() < 1.0 {
            lo = hi;
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            let fm = f(mid);
            if !fm.is_finite() || fm.signum() != dir {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let mut o = *x;
        o[IWD] = if f(lo).abs() <= f(hi).abs() { lo } else { hi };
        o
    }

    /// What [`WClosedLoop::eval`] and [`WClosedLoop::partials`] both need at (t, x).
    #[inline(always)]
    fn at(&self, t: f64, x: &[f64]) -> At {
        let (p, l) = (&self.plant, self.law);
        let v = &p.vehicle;
        let (theta_c, theta_c_dot) = self.command.at(t);
        let (q, theta) = (x[IQ], x[ITHETA]);
        let e = theta - theta_c;
        let z = WPitch::at(l, e, q, x[IWD]);
        let ds = sat(z.delta, v.delta_max);
        let (sd, cd) = ds.sin_cos();
        let (st, ct) = theta.sin_cos();
        let mass = v.mass(t);
        let a = p.thrust / mass;
        let g = p.g_of_t(t);
        At { theta_c, theta_c_dot, e, z, ds, sd, cd, st, ct, mass, a, g, qdot: g * sd }
    }

    /// Every quantity of the loop at (t, x).
    pub fn eval(&self, t: f64, x: &[f64]) -> WPoint {
        let (p, l) = (&self.plant, self.law);
        let v = &p.vehicle;
        let (u, wv, q) = (x[IU], x[IW], x[IQ]);
        let At { theta_c, theta_c_dot, z, ds, sd, cd, st, ct, mass, a, g, qdot, .. } = self.at(t, x);
        let delta_c = z.delta_c(l);
        let dx = [
            -v.g * ct + a * cd - q * wv,
            -v.g * st + a * sd + q * u,
            qdot,
            q,
            z.w_dot(l, delta_c, p.tau_a, q - theta_c_dot, qdot),
        ];
        WPoint { theta_c, theta_c_dot, v_star: z.v_star, delta: z.delta, delta_sat: ds, y: z.y, delta_c, g, mass, dx }
    }

    /// The exact partial derivatives at (t, x) w.r.t. the states and Θc, Θc' ([`WPartials`]).
    /// At the saturation corners |Δ| = Δ̄ the one-sided derivative from outside (0) is used.
    pub fn partials(&self, t: f64, x: &[f64]) -> WPartials {
        let (p, l) = (&self.plant, self.law);
        let v = &p.vehicle;
        let (u, wv, q, w) = (x[IU], x[IW], x[IQ], x[IWD]);
        let At { theta_c_dot, e, z, sd, cd, st, ct, a, g, qdot, .. } = self.at(t, x);
        let (delta, dv, n2, b) = (z.delta, z.dv, z.n2, z.b);
        let kprime = l.kappa_prime(z.y);
        let slope = if delta.abs() < v.delta_max { 1.0 } else { 0.0 };
        let tau = p.tau_a;
        // Unit vectors of the knowns [U, W, Q, Θ, w, Θc, Θc'].
        let unit = |k: usize| {
            let mut o = [0.0; N_KNOWN];
            o[k] = 1.0;
            o
        };
        let (d_q, d_theta, d_w, d_tc, d_tcd) =
            (unit(IQ), unit(ITHETA), unit(IWD), unit(K_THETA_C), unit(K_THETA_C_DOT));
        let mut r_ = [0.0; N_KNOWN];
        let mut e_ = [0.0; N_KNOWN];
        for k in 0..N_KNOWN {
            e_[k] = d_theta[k] - d_tc[k];
            r_[k] = l.kp * e_[k] + l.kd * d_q[k];
        }
        let mut out = WPartials {
            dx: [[0.0; N_KNOWN]; N_PLANT],
            delta: [0.0; N_KNOWN],
            delta_sat: [0.0; N_KNOWN],
            y: [0.0; N_KNOWN],
            delta_c: [0.0; N_KNOWN],
        };
        let r_dot = WPitch::r_dot(l, q - theta_c_dot, qdot);
        for k in 0..N_KNOWN {
            let dd = d_w[k] + dv * r_[k];
            let dsat = slope * dd;
            // (rounded unlike the 3-state loops' approximate Jacobian: see `sim::wcore`)
            let dy = b * d_w[k] + 4.0 * n2 * w * (e * e_[k] + q * d_q[k]);
            let ddc = -kprime * dy;
            let dqdot = g * cd * dsat;
            out.delta[k] = dd;
            out.delta_sat[k] = dsat;
            out.y[k] = dy;
            out.delta_c[k] = ddc;
            out.dx[IU][k] = v.g * st * d_theta[k] - a * sd * dsat - wv * d_q[k] - q * unit(IW)[k];
            out.dx[IW][k] = -v.g * ct * d_theta[k] + a * cd * dsat + u * d_q[k] + q * unit(IU)[k];
            out.dx[IQ][k] = dqdot;
            out.dx[ITHETA][k] = d_q[k];
            out.dx[IWD][k] = z.w_dot_partial(l, tau, ddc, dd, d_q[k] - d_tcd[k], dqdot, Some((r_[k], r_dot)));
        }
        out
    }
}

impl OdeSystem for WClosedLoop<'_> {
    fn dim(&self) -> usize {
        N_PLANT
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&self.eval(t, x).dx);
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let p = self.partials(t, x);
        for i in 0..N_PLANT {
            for j in 0..N_PLANT {
                jac[(i, j)] = p.dx[i][j];
            }
        }
        true
    }
}

/// A backstepping run of the case study (any plant: constant or Eq 56 G; any command)
/// integrated in the w form from the Δ-form start `x0` (w0 = Δ0 − v*(z0)), recorded every
/// `dt_out` like [`super::simulate`] (all columns, U and W included; extremes against `crit` at
/// every accepted step).
#[allow(clippy::too_many_arguments)]
pub fn simulate_w(
    plant: Plant,
    law: &BacksteppingLaw,
    command: Command,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    dt_out: f64,
    integrator: &mut dyn Integrator,
) -> Trajectory {
    let lp = WClosedLoop { plant, law, command: ThetaCommand::Guidance(command) };
    let x = lp.to_w(0.0, &x0.to_array());
    let row = |t: f64, x: &[f64]| -> Row {
        let pt = lp.eval(t, x);
        Record {
            time: t,
            theta: x[ITHETA],
            q: x[IQ],
            delta: pt.delta,
            delta_sat: pt.delta_sat,
            delta_c: pt.delta_c,
            theta_c: pt.theta_c,
            u: x[IU],
            w: x[IW],
            g: pt.g,
            mass: pt.mass,
        }
        .row()
    };
    record_on_grid(&lp, x, (t_end, crit), dt_out, integrator, row, |t| command.theta_c_dot(t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autopilot::Backstepping;
    use crate::case_study::Gains;
    use crate::design::backstepping::Variant;
    use crate::guidance::PitchProgram;
    use crate::integrate::{Radau5, Tolerances};
    use crate::scenario::Figure;
    use crate::sim::{simulate, ClosedLoop, Column};
    use std::f64::consts::PI;

    fn law() -> BacksteppingLaw {
        Gains::case_study(Variant::Paper).backstepping_law()
    }

    /// The partials against central differences of [`WClosedLoop::eval`], 1e-6 relative, at
    /// points on and off the slow manifold, saturated and not, with constant and Eq 56 G and a
    /// moving command. Steps are scaled to each known (w ~ 1e-12: the κ(y) polynomial is
    /// strongly curved beyond |y| ~ 1e-11).
    #[test]
    fn partials_match_central_differences() {
        let law = law();
        // t0 = t: Θc and Θc' are independent knowns there (as the FMU's inputs).
        let prog = ThetaCommand::Ramp { t0: 7.5, theta_c: 0.4, theta_c_dot: 0.01 };
        let mut n = 0;
        for (plant, x, cmd) in [
            (Plant::constant_g(1.13, 2.75), [0.0, 0.0, 0.1, PI, 3e-13], prog),
            (Plant::time_varying(1.15e4, 2.4), [120.0, -4.0, -0.05, 1.2, -2e-12], prog),
            (Plant::time_varying(1.2e4, 2.3), [50.0, 3.0, 0.02, 0.3, 0.4], prog), // saturated: Δ ≈ 0.4 rad
            (
                Plant::constant_g(3.0, 2.5),
                [0.0, 0.0, -0.01, -0.2, 1e-14],
                ThetaCommand::Ramp { t0: 7.5, theta_c: 0.1, theta_c_dot: 0.0 },
            ),
        ] {
            let lp = WClosedLoop { plant, law: &law, command: cmd };
            let t = 7.5;
            let p = lp.partials(t, &x);
            let values = |lp: &WClosedLoop<'_>, x: &[f64]| {
                let pt = lp.eval(t, x);
                let mut o = pt.dx.to_vec();
                o.extend([pt.delta, pt.delta_sat, pt.y, pt.delta_c]);
                o
            };
            let rows = |k: usize| {
                let mut o: Vec<f64> = (0..N_PLANT).map(|i| p.dx[i][k]).collect();
                o.extend([p.delta[k], p.delta_sat[k], p.y[k], p.delta_c[k]]);
                o
            };
            // Central differences of all unknowns for a step h along known k.
            // (central difference, rounding floor 4ε·max|f|/h) of every unknown.
            let diff = |k: usize, h: f64| -> Vec<(f64, f64)> {
                let (a, b) = if k < N_PLANT {
                    let (mut xp, mut xm) = (x, x);
                    xp[k] += h;
                    xm[k] -= h;
                    (values(&lp, &xp), values(&lp, &xm))
                } else {
                    let shifted = |s: f64| {
                        let ThetaCommand::Ramp { t0, theta_c, theta_c_dot } = lp.command else { unreachable!() };
                        let command = if k == K_THETA_C {
                            ThetaCommand::Ramp { t0, theta_c: theta_c + s, theta_c_dot }
                        } else {
                            ThetaCommand::Ramp { t0, theta_c, theta_c_dot: theta_c_dot + s }
                        };
                        values(&WClosedLoop { command, ..lp.clone() }, &x)
                    };
                    (shifted(h), shifted(-h))
                };
                let floor = |a: f64, b: f64| 4.0 * f64::EPSILON * a.abs().max(b.abs()) / h;
                a.iter().zip(&b).map(|(a, b)| ((a - b) / (2.0 * h), floor(*a, *b))).collect()
            };
            for k in 0..N_KNOWN {
                let h = match k {
                    IU | IW => 1e-4,
                    _ => 1e-7,
                };
                let coarse = diff(k, h);
                // Along w the rows through κ(y) (w', Δc) need a step within the linear range of
                // κ; the others are smooth in w and need a step above their rounding.
                let fine = diff(k, if k == IWD { 1e-6 * x[IWD].abs().max(1e-14) } else { h });
                let an = rows(k);
                for i in 0..an.len() {
                    let (fd, floor) = if i == IWD || i == N_PLANT + 3 { fine[i] } else { coarse[i] };
                    assert!(
                        (fd - an[i]).abs() <= 1e-6 * an[i].abs().max(1.0) + floor,
                        "x = {x:?}: d(unknown {i})/d(known {k}): analytic {} vs central {fd}",
                        an[i]
                    );
                    n += 1;
                }
            }
        }
        assert_eq!(n, 4 * N_KNOWN * 9);
    }

    /// The w form against the Δ form (the full closed loop of the case study, Radau IIA at
    /// rtol 1e-11): I3 samples, the stiff corner, and I4 samples (Eq 56 G, the pitch program,
    /// U and W), over the whole run. Prints the largest differences (the figures of the FMU's
    /// documentation).
    #[test]
    fn w_form_matches_the_delta_form_on_the_full_loop() {
        let gains = Gains::case_study(Variant::Paper);
        let law = gains.backstepping_law();
        let bs = Backstepping { law: law.clone() };
        let tol = Tolerances { rtol: 1e-11, atol: 1e-14, ..Tolerances::default() };
        let mut runs: Vec<_> = Figure::Fig6.runs(6, 1);
        runs.extend(Figure::Fig7.runs(2, 1).into_iter().map(|mut r| {
            r.t_end = 60.0;
            r
        }));
        let mut corner = runs[0].clone();
        corner.plant = Plant::constant_g(1.13, 2.75);
        corner.x0 = PlantState { theta: PI, q: 0.1, ..PlantState::default() };
        corner.id = "corner".into();
        runs.push(corner);
        let (mut max_theta, mut max_delta, mut max_uw) = (0.0f64, 0.0f64, 0.0f64);
        let (mut work_w, mut work_d) = ((0, 0, 0), (0, 0, 0));
        for run in &runs {
            let dl = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
            let td = simulate(&dl, &run.x0, run.t_end, &run.convergence, 0.5, &mut Radau5::new(tol));
            let tw = simulate_w(
                run.plant,
                &law,
                run.command,
                &run.x0,
                run.t_end,
                &run.convergence,
                0.5,
                &mut Radau5::new(tol),
            );
            assert!(td.error.is_none() && tw.error.is_none(), "{}: {:?} {:?}", run.id, td.error, tw.error);
            assert_eq!(td.rows.len(), tw.rows.len());
            for (a, b) in td.rows.iter().zip(&tw.rows) {
                max_theta = max_theta.max((a[Column::Theta] - b[Column::Theta]).abs());
                max_delta = max_delta.max((a[Column::Delta] - b[Column::Delta]).abs());
                max_uw = max_uw.max((a[Column::U] - b[Column::U]).abs()).max((a[Column::W] - b[Column::W]).abs());
            }
            let last = tw.rows.last().map_or(f64::NAN, |r| r[Column::Theta] - r[Column::ThetaC]);
            assert!(run.id.starts_with("fig7") || last.abs() < 1e-9, "{}: final error {last}", run.id);
            for (s, o) in [(&tw.stats, &mut work_w), (&td.stats, &mut work_d)] {
                o.0 += s.accepted;
                o.1 += s.jac_evals;
                o.2 += s.lu_decomps;
            }
        }
        println!("w form vs Δ form (rtol 1e-11): max |ΔΘ| {max_theta:.2e} rad, max |ΔΔ| {max_delta:.2e} rad, max |ΔU|, |ΔW| {max_uw:.2e} m/s");
        println!("steps, Jacobians, LU: w form {work_w:?}, Δ form {work_d:?}");
        assert!(max_theta < 1e-8 && max_delta < 1e-8, "{max_theta} {max_delta}");
        assert!(max_uw < 1e-6, "{max_uw}");
    }

    /// The slow start: w' = 0 there, and the run from it matches the run that crosses the
    /// initial layer (Δ0 = 0 at the stiff corner) to 1e-11 rad.
    #[test]
    fn slow_start_is_the_end_of_the_initial_layer() {
        let law = law();
        let plant = Plant::constant_g(1.13, 2.75);
        let lp = WClosedLoop { plant, law: &law, command: ThetaCommand::Guidance(Command::Constant(0.0)) };
        let x0 = PlantState { theta: PI, q: 0.1, ..PlantState::default() };
        let exact = lp.to_w(0.0, &x0.to_array());
        let slow = lp.slow_start(0.0, &exact);
        assert!(exact[IWD] > 0.1 && slow[IWD].abs() < 1e-9, "{exact:?} {slow:?}");
        let d = lp.eval(0.0, &slow).dx[IWD];
        assert!(d.abs() < 1e-3, "w' = {d} at the slow start");
        let tol = Tolerances { rtol: 1e-11, atol: 1e-15, ..Tolerances::default() };
        let (mut xa, mut xb, mut ta, mut tb) = (exact, slow, 0.0, 0.0);
        let (mut ra, mut rb) = (Radau5::new(tol), Radau5::new(tol));
        for k in 1..=60 {
            let t1 = k as f64;
            assert!(ra.advance(&lp, &mut ta, &mut xa, t1).is_ok() && rb.advance(&lp, &mut tb, &mut xb, t1).is_ok());
            assert!(
                (xa[ITHETA] - xb[ITHETA]).abs() < 1e-11 && (xa[IQ] - xb[IQ]).abs() < 1e-11,
                "t = {t1}: {xa:?} {xb:?}"
            );
        }
    }

    /// An importer that gives Θc(t) but leaves Θc' = 0 (what Model Exchange does without the
    /// `theta_c_dot` input): the pitch program from Θ0 = 0.5 rad, Eq 56, against the exact
    /// w form. Prints the difference (the figure of the FMU's documentation).
    #[test]
    fn a_missing_command_rate_costs_little() {
        struct NoRate<'a>(WClosedLoop<'a>);
        impl OdeSystem for NoRate<'_> {
            fn dim(&self) -> usize {
                N_PLANT
            }
            fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
                let (theta_c, _) = self.0.command.at(t);
                let held =
                    WClosedLoop { command: ThetaCommand::Ramp { t0: t, theta_c, theta_c_dot: 0.0 }, ..self.0.clone() };
                held.rhs(t, x, dx);
            }
        }
        let law = law();
        let plant = Plant::time_varying(1.15e4, 2.5);
        let exact = WClosedLoop {
            plant,
            law: &law,
            command: ThetaCommand::Guidance(Command::Program(PitchProgram::default())),
        };
        let x0 =
            exact.slow_start(0.0, &exact.to_w(0.0, &PlantState { theta: 0.5, ..PlantState::default() }.to_array()));
        let tol = Tolerances { rtol: 1e-11, atol: 1e-15, ..Tolerances::default() };
        let no_rate = NoRate(exact.clone());
        let (mut xa, mut xb, mut ta, mut tb) = (x0, x0, 0.0, 0.0);
        let (mut ra, mut rb) = (Radau5::new(tol), Radau5::new(tol));
        let (mut d_theta, mut d_delta) = (0.0f64, 0.0f64);
        for k in 1..=200 {
            let t1 = k as f64;
            assert!(
                ra.advance(&exact, &mut ta, &mut xa, t1).is_ok() && rb.advance(&no_rate, &mut tb, &mut xb, t1).is_ok()
            );
            d_theta = d_theta.max((xa[ITHETA] - xb[ITHETA]).abs());
            d_delta = d_delta.max((exact.to_delta(t1, &xa)[IDELTA] - exact.to_delta(t1, &xb)[IDELTA]).abs());
        }
        println!("pitch program without Θc': max |ΔΘ| {d_theta:.2e} rad, max |ΔΔ| {d_delta:.2e} rad over 200 s");
        assert!(d_theta < 1e-11 && d_delta < 1e-11, "{d_theta} {d_delta}");
    }

    /// The w form with a moving command (the pitch program) is the Δ form: Θc' enters w'.
    #[test]
    fn the_command_derivative_enters_w_prime() {
        let law = law();
        let plant = Plant::time_varying(1.15e4, 2.5);
        let cmd = Command::Program(PitchProgram::default());
        let lp = WClosedLoop { plant, law: &law, command: ThetaCommand::Guidance(cmd) };
        let x = [100.0, 2.0, 0.01, 0.3, 1e-12];
        let t = 200.0;
        // Δ = w + v*(t, Θ, Q): dΔ/dt = w' + dv*/dt along the flow (v* smooth: central
        // differences) must be the actuator equation (Δc − Δ)/τa of the Δ form.
        let pt = lp.eval(t, &x);
        let h = 1e-5;
        let vs = |s: f64| lp.v_star(t + s, x[ITHETA] + s * pt.dx[ITHETA], x[IQ] + s * pt.dx[IQ]);
        let ddelta = pt.dx[IWD] + (vs(h) - vs(-h)) / (2.0 * h);
        let actuator = (pt.delta_c - pt.delta) / plant.tau_a;
        assert!((ddelta - actuator).abs() < 1e-8, "{ddelta} vs {actuator}");
        // Without Θc' in w' the implied Δ' would be off by v*'·kp·Θc'.
        assert!(pt.theta_c_dot.abs() > 1e-5);
    }
}
