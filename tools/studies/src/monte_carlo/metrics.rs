//! Settling time and overshoot of a run, from its extremes ([`Trajectory::extremes`]: every
//! accepted integrator step or communication point of the engine, not the recorded rows).

use lv_reference::scenario::Run;
use lv_reference::sim::{summarize, Trajectory};

/// The time of the last observed point (every step, recorded or not) where |Θ − Θc| > the
/// run's convergence bound (`theta_tol`): 0 if the error never exceeds it, ∞ if the run did not
/// reach t_end with finite values. The trajectory was measured against `run.convergence` by the
/// engine; `run` is kept for the callers.
pub fn settling_time(traj: &Trajectory, run: &Run) -> f64 {
    debug_assert_eq!(traj.extremes.crit, run.convergence);
    summarize(traj).settling_time
}

/// The largest excursion of Θ − Θc past zero on the side opposite to the initial error, rad
/// (0 if it never crosses; with a zero initial error, max |Θ − Θc|), over every observed point.
pub fn overshoot(traj: &Trajectory) -> f64 {
    traj.extremes.overshoot()
}
