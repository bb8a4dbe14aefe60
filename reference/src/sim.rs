//! Closed-loop simulation of plant (Eq 1-Eq 6, Eq 56) + autopilot + guidance command, and the
//! convergence criterion used everywhere in the case study.

use nalgebra::DMatrix;

use crate::autopilot::{Autopilot, Measurement};
use crate::guidance::Command;
use crate::integrate::{Integrator, OdeSystem, SolveError, Stats};
use crate::nonlin::sat;
use crate::plant::{Plant, PlantState, IDELTA, IQ, ITHETA, IU, IW, N_PLANT};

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

/// A recorded column of a [`Trajectory`] (angles in rad): `r[Column::Theta]` on a [`Row`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Column {
    /// t, s.
    Time,
    /// Θ, rad.
    Theta,
    /// Q, rad/s.
    Q,
    /// Δ, the deflection before saturation, rad.
    Delta,
    /// sat(Δ) (Eq 5), rad.
    DeltaSat,
    /// Δc, the autopilot's command, rad.
    DeltaC,
    /// Θc, the guidance command, rad.
    ThetaC,
    /// U, m/s.
    U,
    /// W, m/s.
    W,
    /// G(t) of Eq 7, s⁻².
    G,
    /// m(t) of Eq 56, kg.
    Mass,
}

/// Number of recorded columns.
pub const N_COLUMNS: usize = 11;

impl Column {
    /// Every column, in the order of a [`Row`] and of the CSV.
    pub const ALL: [Column; N_COLUMNS] = [
        Column::Time,
        Column::Theta,
        Column::Q,
        Column::Delta,
        Column::DeltaSat,
        Column::DeltaC,
        Column::ThetaC,
        Column::U,
        Column::W,
        Column::G,
        Column::Mass,
    ];
    /// The CSV header name.
    pub const fn name(self) -> &'static str {
        match self {
            Column::Time => "time",
            Column::Theta => "theta",
            Column::Q => "q",
            Column::Delta => "delta",
            Column::DeltaSat => "delta_sat",
            Column::DeltaC => "delta_c",
            Column::ThetaC => "theta_c",
            Column::U => "u",
            Column::W => "w",
            Column::G => "G",
            Column::Mass => "mass",
        }
    }
    /// Position in a [`Row`].
    pub const fn index(self) -> usize {
        self as usize
    }
    /// The column of a CSV header name (None for an unknown name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// Names of the recorded columns, in order (the CSV header).
pub const COLUMNS: [&str; N_COLUMNS] = {
    let mut names = [""; N_COLUMNS];
    let mut i = 0;
    while i < N_COLUMNS {
        names[i] = Column::ALL[i].name();
        i += 1;
    }
    names
};

/// One recorded point: the values of [`Column::ALL`], in order. Index it with a [`Column`].
pub type Row = [f64; N_COLUMNS];

impl std::ops::Index<Column> for Row {
    type Output = f64;
    fn index(&self, c: Column) -> &f64 {
        &self[c.index()]
    }
}

/// The values of one recorded point, by name; [`Record::row`] puts them in [`Column`] order.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Record {
    pub time: f64,
    pub theta: f64,
    pub q: f64,
    pub delta: f64,
    pub delta_sat: f64,
    pub delta_c: f64,
    pub theta_c: f64,
    pub u: f64,
    pub w: f64,
    pub g: f64,
    pub mass: f64,
}

impl Record {
    pub const fn row(&self) -> Row {
        let Record { time, theta, q, delta, delta_sat, delta_c, theta_c, u, w, g, mass } = *self;
        [time, theta, q, delta, delta_sat, delta_c, theta_c, u, w, g, mass]
    }
}

/// One recorded run: rows of [`COLUMNS`] (angles in rad).
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub rows: Vec<Row>,
    pub stats: Stats,
    /// Set when the integration stopped early (the rows then end where it stopped).
    pub error: Option<SolveError>,
}

impl Trajectory {
    /// The values of one column, one per row.
    pub fn column(&self, c: Column) -> Vec<f64> {
        self.rows.iter().map(|r| r[c]).collect()
    }
    pub fn time(&self) -> Vec<f64> {
        self.column(Column::Time)
    }
    /// Writes the trajectory as CSV (fmpy's layout: header row, first column `time`).
    pub fn to_csv(&self) -> String {
        let mut s = COLUMNS.join(",");
        s.push('\n');
        for r in &self.rows {
            let line: Vec<String> = r.iter().map(|v| format!("{v:.12e}")).collect();
            s.push_str(&line.join(","));
            s.push('\n');
        }
        s
    }
}

/// Initial condition of a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialState {
    pub plant: PlantState,
}

/// Simulates the closed loop from `t = 0` to `t_end`, recording every `dt_out`.
pub fn simulate(
    lp: &ClosedLoop<'_>,
    x0: &PlantState,
    t_end: f64,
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
    let mut traj = Trajectory::default();
    let mut t = 0.0;
    traj.rows.push(record(lp, t, &x));
    let steps = (t_end / dt_out).round().max(1.0) as usize;
    for k in 1..=steps {
        let t_next = if k == steps { t_end } else { k as f64 * dt_out };
        if let Err(e) = integrator.advance(lp, &mut t, &mut x, t_next) {
            traj.error = Some(e);
            break;
        }
        if x.iter().any(|v| !v.is_finite()) {
            traj.error = Some(SolveError::NonFinite { t });
            break;
        }
        traj.rows.push(record(lp, t, &x));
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

/// The convergence criterion used everywhere: a run *converges* when, over the final
/// `window` seconds, |Θ − Θc| ≤ `theta_tol` and |Q − Θ̇c| ≤ `q_tol` at every recorded point, and the
/// integration reached the end with finite values.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Convergence {
    /// Length of the final window, s.
    pub window: f64,
    /// Bound on |Θ − Θc| in the window, rad.
    pub theta_tol: f64,
    /// Bound on |Q − Θ̇c| in the window, rad/s.
    pub q_tol: f64,
}

impl Convergence {
    /// Constant-command runs (Figs 3 and 6, 60 s): the last 10 s within 1e-3 rad and 1e-3 rad/s.
    pub const fn regulation() -> Self {
        Self { window: 10.0, theta_tol: 1e-3, q_tol: 1e-3 }
    }
    /// Pitch-program runs (575 s): the last 57.5 s (10 %) within 0.5 deg and 0.05 deg/s. The
    /// PD law of Eq 8 damps Q rather than Q − Θ̇c, so it lags a ramp by (kd/kp)·Θ̇c: 0.18 deg at
    /// the program's peak rate of 0.078 deg/s — the bound leaves room for that lag.
    pub fn tracking() -> Self {
        Self { window: 57.5, theta_tol: 0.5f64.to_radians(), q_tol: 0.05f64.to_radians() }
    }
}

/// What a run measured against the criterion.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunSummary {
    pub converged: bool,
    /// Reached t_end with finite values.
    pub completed: bool,
    /// max |Θ − Θc| over the final window, rad (∞ if incomplete).
    pub tracking_error: f64,
    /// max |Q − Θ̇c| over the final window, rad/s.
    pub rate_error: f64,
    /// |Θ − Θc| at the end, rad.
    pub final_error: f64,
    /// max |Δ| over the run, rad.
    pub max_abs_delta: f64,
    /// max |Θ − Θc| over the whole run, rad.
    pub max_error: f64,
}

/// Applies [`Convergence`] to a trajectory.
pub fn summarize(traj: &Trajectory, command: &Command, t_end: f64, crit: &Convergence) -> RunSummary {
    use Column::{Delta, Theta, ThetaC, Time, Q};
    let completed = traj.error.is_none()
        && traj.rows.last().is_some_and(|r| (r[Time] - t_end).abs() < 1e-9)
        && traj.rows.iter().all(|r| r.iter().all(|v| v.is_finite()));
    let mut tracking: f64 = 0.0;
    let mut rate: f64 = 0.0;
    let mut max_delta: f64 = 0.0;
    let mut max_err: f64 = 0.0;
    for r in &traj.rows {
        let e = (r[Theta] - r[ThetaC]).abs();
        max_delta = max_delta.max(r[Delta].abs());
        max_err = max_err.max(e);
        if r[Time] >= t_end - crit.window - 1e-9 {
            tracking = tracking.max(e);
            rate = rate.max((r[Q] - command.theta_c_dot(r[Time])).abs());
        }
    }
    let final_error = traj.rows.last().map_or(f64::INFINITY, |r| (r[Theta] - r[ThetaC]).abs());
    if !completed {
        tracking = f64::INFINITY;
        rate = f64::INFINITY;
    }
    RunSummary {
        converged: completed && tracking <= crit.theta_tol && rate <= crit.q_tol,
        completed,
        tracking_error: tracking,
        rate_error: rate,
        final_error,
        max_abs_delta: max_delta,
        max_error: max_err,
    }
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
    h: f64,
    plant_integrator: &mut dyn Integrator,
    autopilot_integrator: &mut dyn Integrator,
) -> Trajectory {
    simulate_sampled_every(lp, x0, t_end, h, 1, plant_integrator, autopilot_integrator)
}

/// [`simulate_sampled`] recording only every `every`-th communication point (and the last).
pub fn simulate_sampled_every(
    lp: &ClosedLoop<'_>,
    x0: &PlantState,
    t_end: f64,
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
    let mut traj = Trajectory::default();
    let steps = (t_end / h).round().max(1.0) as usize;
    let mut t = 0.0;
    for k in 0..steps {
        let m = lp.measurement(t, &x);
        let dc = lp.autopilot.command(&m, &x[N_PLANT..]);
        if k % every == 0 {
            traj.rows.push(record_with(lp, t, &x, dc, m.theta_c));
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
        traj.rows.push(record(lp, t, &x));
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_named_in_row_order() {
        assert_eq!(COLUMNS, ["time", "theta", "q", "delta", "delta_sat", "delta_c", "theta_c", "u", "w", "G", "mass"]);
        for (i, c) in Column::ALL.into_iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(Column::from_name(c.name()), Some(c));
        }
        assert_eq!(Column::from_name("thetta"), None);
        let r = Record {
            time: 1.0,
            theta: 2.0,
            q: 3.0,
            delta: 4.0,
            delta_sat: 5.0,
            delta_c: 6.0,
            theta_c: 7.0,
            u: 8.0,
            w: 9.0,
            g: 10.0,
            mass: 11.0,
        }
        .row();
        let traj = Trajectory { rows: vec![r, r], ..Trajectory::default() };
        assert_eq!(r[Column::ThetaC], 7.0);
        assert_eq!(r[Column::Mass], 11.0);
        assert_eq!(traj.column(Column::DeltaSat), vec![5.0, 5.0]);
        assert_eq!(traj.time(), vec![1.0, 1.0]);
        assert!(traj
            .to_csv()
            .starts_with("time,theta,q,delta,delta_sat,delta_c,theta_c,u,w,G,mass\n1.000000000000e0,"));
    }
}
