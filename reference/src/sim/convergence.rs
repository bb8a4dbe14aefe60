//! The convergence criterion used everywhere in the case study, and what a run measured against it
//! ([`RunSummary`], made by [`super::summarize`]).

/// The convergence criterion used everywhere: a run *converges* when, over the final
/// `window` seconds, |Θ − Θc| ≤ `theta_tol` and |Q − Θ̇c| ≤ `q_tol` at every point of the run (every
/// accepted step, every communication point: [`super::RunExtremes`]), and the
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
    /// The last time |Θ − Θc| > the criterion's `theta_tol`, s (0 if never; ∞ if incomplete).
    pub settling_time: f64,
    /// The largest excursion of Θ − Θc past zero on the side opposite to the initial error, rad
    /// ([`super::RunExtremes::overshoot`]).
    pub overshoot: f64,
}
