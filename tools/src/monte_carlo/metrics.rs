//! Settling time and overshoot of a run, from its recorded points.

use lv_reference::scenario::Run;
use lv_reference::sim::{Column, Trajectory};

/// The time of the last recorded point where |Θ − Θc| > the run's convergence bound
/// (`theta_tol`): 0 if the error never exceeds it, ∞ if the run did not reach t_end with
/// finite values.
pub fn settling_time(traj: &Trajectory, run: &Run) -> f64 {
    let done = traj.error.is_none()
        && traj.rows.last().is_some_and(|r| (r[Column::Time] - run.t_end).abs() < 1e-9)
        && traj.rows.iter().all(|r| r.iter().all(|v| v.is_finite()));
    if !done {
        return f64::INFINITY;
    }
    let tol = run.convergence.theta_tol;
    traj.rows.iter().rev().find(|r| (r[Column::Theta] - r[Column::ThetaC]).abs() > tol).map_or(0.0, |r| r[Column::Time])
}

/// The largest excursion of Θ − Θc past zero on the side opposite to the initial error, rad
/// (0 if it never crosses; with a zero initial error, max |Θ − Θc|).
pub fn overshoot(traj: &Trajectory) -> f64 {
    let e = |r: &[f64; 11]| r[Column::Theta] - r[Column::ThetaC];
    let Some(first) = traj.rows.first() else { return 0.0 };
    let s = e(first).signum();
    let e0 = e(first);
    traj.rows.iter().map(|r| if e0 == 0.0 { e(r).abs() } else { (-s * e(r)).max(0.0) }).fold(0.0, f64::max)
}
