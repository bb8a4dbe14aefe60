//! Closed-loop simulation of plant (Eq 1-Eq 6, Eq 56) + autopilot + guidance command, and the
//! convergence criterion used everywhere in the case study.

use nalgebra::DMatrix;

use crate::autopilot::{Autopilot, Measurement};
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem, SolveError};
use crate::nonlin::sat;
use crate::plant::{Plant, PlantState, IDELTA, IQ, ITHETA, IU, IW, N_PLANT};

mod columns;
mod convergence;
mod extremes;
mod pitch_loop_w;
mod trajectory;
pub(crate) mod wcore;
mod wform;

pub use columns::{Column, Record, Row, COLUMNS, N_COLUMNS};
pub use convergence::{Convergence, RunSummary};
pub use extremes::{RunExtremes, RunPoint, SETTLE_BAND};
pub use pitch_loop_w::{
    simulate_w, ThetaCommand, WClosedLoop, WPartials, WPoint, IWD, K_THETA_C, K_THETA_C_DOT, N_KNOWN,
};
pub use trajectory::{summarize, Trajectory};
pub use wcore::{v_star_r, WPitch};
pub use wform::{simulate_pitch_w, WPitchLoop};

/// Plant + autopilot + command as one ODE: state `[U, W, Q, Θ, Δ, autopilot states…]`.
pub struct ClosedLoop<'a> {
    pub plant: Plant,
    pub autopilot: &'a dyn Autopilot,
    pub command: Command,
}

impl ClosedLoop<'_> {
    /// The autopilot's view of the state at time t.
    pub fn measurement(&self, t: f64, x: &[f64]) -> Measurement {
        Measurement { t, theta: x[ITHETA], q: x[IQ], delta: x[IDELTA], theta_c: self.command.theta_c(t) }
    }
    /// Δc at (t, x).
    pub fn delta_c(&self, t: f64, x: &[f64]) -> f64 {
        self.autopilot.command(&self.measurement(t, x), &x[N_PLANT..])
    }
}

impl OdeSystem for ClosedLoop<'_> {
    fn dim(&self) -> usize {
        N_PLANT + self.autopilot.n_states()
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let m = self.measurement(t, x);
        let dc = self.autopilot.command(&m, &x[N_PLANT..]);
        self.plant.derivatives(t, x, dc, &mut dx[..N_PLANT]);
        self.autopilot.state_derivatives(&m, &x[N_PLANT..], &mut dx[N_PLANT..]);
    }
    /// Analytic Jacobian for memory-less autopilots that expose ∂Δc/∂(Θ, Q, Δ).
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        if self.autopilot.n_states() > 0 {
            return false;
        }
        let m = self.measurement(t, x);
        let Some(k) = self.autopilot.command_gradient(&m) else { return false };
        let dc = self.autopilot.command(&m, &[]);
        let p = &self.plant;
        let v = &p.vehicle;
        jac.fill(0.0);
        let (u, w, q, theta) = (x[IU], x[IW], x[IQ], x[ITHETA]);
        let d = p.delta(x, dc);
        let dm = v.delta_max;
        let ds = sat(d, dm);
        let slope = if d.abs() < dm { 1.0 } else { 0.0 };
        // ∂(applied deflection)/∂x for x ∈ {Q, Θ, Δ}.
        let mut dd = [0.0; N_PLANT];
        if p.tau_a > 0.0 {
            dd[IDELTA] = slope;
        } else {
            dd[ITHETA] = slope * k[0];
            dd[IQ] = slope * k[1];
        }
        let a = p.thrust / v.mass(t);
        let (st, ct) = theta.sin_cos();
        let (sd, cd) = ds.sin_cos();
        let gq = p.g_of_t(t);
        jac[(IU, IW)] = -q;
        jac[(IU, IQ)] = -w;
        jac[(IU, ITHETA)] = v.g * st;
        jac[(IW, IU)] = q;
        jac[(IW, IQ)] = u;
        jac[(IW, ITHETA)] = -v.g * ct;
        jac[(ITHETA, IQ)] = 1.0;
        for j in 0..N_PLANT {
            jac[(IU, j)] += -a * sd * dd[j];
            jac[(IW, j)] += a * cd * dd[j];
            jac[(IQ, j)] += gq * cd * dd[j];
        }
        if p.tau_a > 0.0 {
            jac[(IDELTA, ITHETA)] = k[0] / p.tau_a;
            jac[(IDELTA, IQ)] = k[1] / p.tau_a;
            jac[(IDELTA, IDELTA)] = (k[2] - 1.0) / p.tau_a;
        }
        true
    }
}

/// Initial condition of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialState {
    pub plant: PlantState,
}

/// Simulates the closed loop from `t = 0` to `t_end`, recording every `dt_out`; the extremes
/// ([`Trajectory::extremes`], measured against `crit`) at every accepted integrator step.
pub fn simulate(
    lp: &ClosedLoop<'_>,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    dt_out: f64,
    integrator: &mut dyn Integrator,
) -> Trajectory {
    let n = lp.dim();
    let mut x = vec![0.0; n];
    x[..N_PLANT].copy_from_slice(&x0.to_array());
    if lp.plant.tau_a <= 0.0 {
        x[IDELTA] = 0.0;
    }
    let m0 = lp.measurement(0.0, &x);
    lp.autopilot.init_states(&m0, &mut x[N_PLANT..]);
    record_on_grid(lp, x, (t_end, crit), dt_out, integrator, |t, x| record(lp, t, x), |t| lp.command.theta_c_dot(t))
}

/// Integrates `sys` from `t = 0` to `t_end` with `integrator`, recording `row(t, x)` at t = 0,
/// every `dt_out` and at `t_end` (the common output loop of the `simulate*` functions), and
/// observing `row(t, x)` (with Θ̇c = `theta_c_dot(t)`) at every accepted step for the extremes
/// against `crit`: a solver error or a non-finite state ends the run with the error recorded
/// and the rows so far kept.
pub(crate) fn record_on_grid<X: AsRef<[f64]> + AsMut<[f64]>>(
    sys: &dyn OdeSystem,
    mut x: X,
    (t_end, crit): (f64, &Convergence),
    dt_out: f64,
    integrator: &mut dyn Integrator,
    row: impl Fn(f64, &[f64]) -> Row,
    theta_c_dot: impl Fn(f64) -> f64,
) -> Trajectory {
    let mut traj = Trajectory::watching(t_end, crit);
    let mut t = 0.0;
    traj.push_observed(row(t, x.as_ref()), theta_c_dot(t));
    let steps = (t_end / dt_out).round().max(1.0) as usize;
    for k in 1..=steps {
        let t_next = if k == steps { t_end } else { k as f64 * dt_out };
        let extremes = &mut traj.extremes;
        let mut on_step = |ts: f64, xs: &[f64]| extremes.observe_row(&row(ts, xs), theta_c_dot(ts));
        if let Err(e) = integrator.advance_observed(sys, &mut t, x.as_mut(), t_next, &mut on_step) {
            traj.error = Some(e);
            break;
        }
        if x.as_ref().iter().any(|v| !v.is_finite()) {
            traj.error = Some(SolveError::NonFinite { t });
            break;
        }
        // Observed already as the last accepted step; observing it again changes no extreme.
        traj.push_observed(row(t, x.as_ref()), theta_c_dot(t));
    }
    traj.stats = integrator.stats();
    traj
}

fn record(lp: &ClosedLoop<'_>, t: f64, x: &[f64]) -> Row {
    record_with(lp, t, x, lp.delta_c(t, x), lp.command.theta_c(t))
}

/// The row at (t, x) for a known Δc and Θc.
fn record_with(lp: &ClosedLoop<'_>, t: f64, x: &[f64], dc: f64, theta_c: f64) -> Row {
    let d = lp.plant.delta(x, dc);
    let v = &lp.plant.vehicle;
    Record {
        time: t,
        theta: x[ITHETA],
        q: x[IQ],
        delta: d,
        delta_sat: sat(d, v.delta_max),
        delta_c: dc,
        theta_c,
        u: x[IU],
        w: x[IW],
        g: lp.plant.g_of_t(t),
        mass: v.mass(t),
    }
    .row()
}

/// The plant alone with Δc held constant: what a plant FMU integrates inside one `doStep`.
pub struct HeldPlant {
    pub plant: Plant,
    pub delta_c: f64,
}

impl OdeSystem for HeldPlant {
    fn dim(&self) -> usize {
        N_PLANT
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        self.plant.derivatives(t, x, self.delta_c, dx);
    }
}

/// An autopilot's own states with its measurement held: what an autopilot FMU integrates inside
/// one `doStep` (the adaptive PD's Ka, La, xm).
pub struct HeldAutopilot<'a> {
    pub autopilot: &'a dyn Autopilot,
    pub measurement: Measurement,
}

impl OdeSystem for HeldAutopilot<'_> {
    fn dim(&self) -> usize {
        self.autopilot.n_states()
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        self.autopilot.state_derivatives(&self.measurement, x, dx);
    }
}

/// The sampled loop of a co-simulation with communication step `h`: at each t_k the autopilot
/// reads Θ, Q, Δ, Θc(t_k) and its Δc is held over [t_k, t_k + h) while the plant integrates;
/// the autopilot's own states integrate over the step with that measurement held. Recorded at
/// every communication point.
pub fn simulate_sampled(
    lp: &ClosedLoop<'_>,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    h: f64,
    plant_integrator: &mut dyn Integrator,
    autopilot_integrator: &mut dyn Integrator,
) -> Trajectory {
    simulate_sampled_every(lp, x0, t_end, crit, h, 1, plant_integrator, autopilot_integrator)
}

/// [`simulate_sampled`] recording only every `every`-th communication point (and the last); the
/// extremes ([`Trajectory::extremes`], against `crit`) are observed at every communication
/// point, recorded or not. Between two points Δ is monotone (the held-loop argument in
/// [`RunExtremes`]'s module), so max |Δ| over the points is max |Δ| over the run.
#[allow(clippy::too_many_arguments)]
pub fn simulate_sampled_every(
    lp: &ClosedLoop<'_>,
    x0: &PlantState,
    t_end: f64,
    crit: &Convergence,
    h: f64,
    every: usize,
    plant_integrator: &mut dyn Integrator,
    autopilot_integrator: &mut dyn Integrator,
) -> Trajectory {
    let every = every.max(1);
    let mut x = vec![0.0; lp.dim()];
    x[..N_PLANT].copy_from_slice(&x0.to_array());
    if lp.plant.tau_a <= 0.0 {
        x[IDELTA] = 0.0;
    }
    let m0 = lp.measurement(0.0, &x);
    lp.autopilot.init_states(&m0, &mut x[N_PLANT..]);
    let mut traj = Trajectory::watching(t_end, crit);
    let steps = (t_end / h).round().max(1.0) as usize;
    let mut t = 0.0;
    for k in 0..steps {
        let m = lp.measurement(t, &x);
        let dc = lp.autopilot.command(&m, &x[N_PLANT..]);
        let row = record_with(lp, t, &x, dc, m.theta_c);
        traj.extremes.observe_row(&row, lp.command.theta_c_dot(t));
        if k % every == 0 {
            traj.rows.push(row);
        }
        let t_next = if k + 1 == steps { t_end } else { (k + 1) as f64 * h };
        let held = HeldPlant { plant: lp.plant, delta_c: dc };
        // Each communication step is a new segment (a new held input), as in the FMUs' doStep.
        plant_integrator.restart();
        autopilot_integrator.restart();
        let mut tp = t;
        if let Err(e) = plant_integrator.advance(&held, &mut tp, &mut x[..N_PLANT], t_next) {
            traj.error = Some(e);
            break;
        }
        if lp.autopilot.n_states() > 0 {
            let ha = HeldAutopilot { autopilot: lp.autopilot, measurement: m };
            let mut ta = t;
            if let Err(e) = autopilot_integrator.advance(&ha, &mut ta, &mut x[N_PLANT..], t_next) {
                traj.error = Some(e);
                break;
            }
        }
        if lp.plant.tau_a <= 0.0 {
            x[IDELTA] = 0.0;
        }
        t = t_next;
        if x.iter().any(|v| !v.is_finite()) {
            traj.error = Some(SolveError::NonFinite { t });
            break;
        }
    }
    if traj.error.is_none() {
        traj.push_observed(record(lp, t, &x), lp.command.theta_c_dot(t));
    }
    traj.stats = plant_integrator.stats();
    traj
}

/// The pitch loop alone, Eq 13-Eq 15 (or Eq 9 with τa = 0) closed by a memory-less autopilot:
/// state `[Θ̃, Q, Δ]` with Θc constant. This is the system of Figs 3 and 6 and of the stiff
/// corner case; U and W (Eq 1, Eq 2) do not feed back into it.
pub struct PitchLoop<'a> {
    pub plant: Plant,
    pub autopilot: &'a dyn Autopilot,
}

impl PitchLoop<'_> {
    fn measurement(t: f64, x: &[f64]) -> Measurement {
        Measurement { t, theta: x[0], q: x[1], delta: x[2], theta_c: 0.0 }
    }
}

impl OdeSystem for PitchLoop<'_> {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        let m = Self::measurement(t, x);
        let dc = self.autopilot.command(&m, &[]);
        let d = if self.plant.tau_a > 0.0 { x[2] } else { dc };
        dx[0] = x[1];
        dx[1] = self.plant.g_of_t(t) * sat(d, self.plant.vehicle.delta_max).sin();
        dx[2] = if self.plant.tau_a > 0.0 { (dc - x[2]) / self.plant.tau_a } else { 0.0 };
    }
    fn jacobian(&self, t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let m = Self::measurement(t, x);
        let Some(k) = self.autopilot.command_gradient(&m) else { return false };
        let tau = self.plant.tau_a;
        let d = if tau > 0.0 { x[2] } else { self.autopilot.command(&m, &[]) };
        let dm = self.plant.vehicle.delta_max;
        let slope = if d.abs() < dm { self.plant.g_of_t(t) * d.cos() } else { 0.0 };
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        if tau > 0.0 {
            jac[(1, 2)] = slope;
            jac[(2, 0)] = k[0] / tau;
            jac[(2, 1)] = k[1] / tau;
            jac[(2, 2)] = (k[2] - 1.0) / tau;
        } else {
            jac[(1, 0)] = slope * k[0];
            jac[(1, 1)] = slope * k[1];
        }
        true
    }
}
