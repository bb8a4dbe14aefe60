//! The extremes of a run, accumulated at every point the engine computes — every accepted
//! integrator step of a continuous loop, every communication point of a sampled loop — not at
//! the recorded rows only (those are an output grid of the user's choice, `dt_out`).
//!
//! # The held loop between communication points
//!
//! In a sampled loop Δc is held over [t_k, t_k+1) and the actuator integrates τa·Δ̇ = Δc − Δ, so
//! Δ(t) = Δc + (Δ_k − Δc)·e^(−(t − t_k)/τa) on the step: monotone from Δ_k towards Δc (with
//! τa = 0, Δ = Δc, constant). |Δ| on the step is therefore at most max(|Δ_k|, |Δ_k+1|), and the
//! max |Δ| over the communication points is the max |Δ| over the whole run. Θ and Q between
//! communication points are not bounded that way; they are measured at the communication points
//! (the points the master, like any co-simulation master, sees).

use super::columns::{Column, Row};
use super::convergence::Convergence;

/// The band of the case-study report's settle time (|Θ − Θc| ≤ 0.5 deg, every figure), rad.
pub const SETTLE_BAND: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// One point of a run as [`RunExtremes::observe`] reads it (angles in rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPoint {
    pub t: f64,
    pub theta: f64,
    pub q: f64,
    /// Δ, the deflection before saturation.
    pub delta: f64,
    pub theta_c: f64,
    /// Θ̇c(t) of the command.
    pub theta_c_dot: f64,
}

impl RunPoint {
    /// The point of a recorded row, with Θ̇c at its time.
    pub fn of_row(r: &Row, theta_c_dot: f64) -> Self {
        Self {
            t: r[Column::Time],
            theta: r[Column::Theta],
            q: r[Column::Q],
            delta: r[Column::Delta],
            theta_c: r[Column::ThetaC],
            theta_c_dot,
        }
    }
}

/// Maxima, minima and last times of a run against its end time and [`Convergence`] criterion,
/// fed one [`RunPoint`] at a time. Every metric of a run (its `RunSummary`, the Monte Carlo's
/// settling time and overshoot) is read from here, so it is the extreme over every observed
/// point, whatever the output grid.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RunExtremes {
    /// The run's end time, s.
    pub t_end: f64,
    /// The criterion the settling time and the final window refer to.
    pub crit: Convergence,
    /// Points observed.
    pub points: usize,
    /// Time of the last observed point, s (NaN before the first).
    pub t_last: f64,
    /// Every observed value was finite.
    pub finite: bool,
    /// Θ − Θc at the first point, rad.
    pub e0: f64,
    /// max (Θ − Θc) and min (Θ − Θc) over the run, rad.
    pub e_max: f64,
    pub e_min: f64,
    /// max |Δ| over the run, rad.
    pub max_abs_delta: f64,
    /// max |Θ − Θc| over the run, rad.
    pub max_error: f64,
    /// Time of the last point where |Θ − Θc| > `crit.theta_tol`, s (0 if none).
    pub last_exceedance: f64,
    /// Time of the last point where |Θ − Θc| > [`SETTLE_BAND`], s (0 if none).
    pub last_above_band: f64,
    /// max |Θ − Θc| and max |Q − Θ̇c| over the final window t ≥ t_end − `crit.window`.
    pub window_error: f64,
    pub window_rate_error: f64,
    /// |Θ − Θc| at the last observed point, rad.
    pub final_error: f64,
}

impl Default for RunExtremes {
    /// Nothing observed, for a 0 s run under [`Convergence::regulation`] (not completed).
    fn default() -> Self {
        Self::new(0.0, &Convergence::regulation())
    }
}

impl RunExtremes {
    /// Nothing observed yet, for a run to `t_end` measured against `crit`.
    pub fn new(t_end: f64, crit: &Convergence) -> Self {
        Self {
            t_end,
            crit: *crit,
            points: 0,
            t_last: f64::NAN,
            finite: true,
            e0: 0.0,
            e_max: f64::NEG_INFINITY,
            e_min: f64::INFINITY,
            max_abs_delta: 0.0,
            max_error: 0.0,
            last_exceedance: 0.0,
            last_above_band: 0.0,
            window_error: 0.0,
            window_rate_error: 0.0,
            final_error: f64::INFINITY,
        }
    }

    /// Adds one point (points come in time order; a non-finite value marks the run not finite).
    pub fn observe(&mut self, p: &RunPoint) {
        let e = p.theta - p.theta_c;
        let rate = (p.q - p.theta_c_dot).abs();
        self.finite &= [p.t, p.theta, p.q, p.delta, p.theta_c, p.theta_c_dot].iter().all(|v| v.is_finite());
        if self.points == 0 {
            self.e0 = e;
        }
        self.points += 1;
        self.t_last = p.t;
        self.e_max = self.e_max.max(e);
        self.e_min = self.e_min.min(e);
        self.max_abs_delta = self.max_abs_delta.max(p.delta.abs());
        self.max_error = self.max_error.max(e.abs());
        if e.abs() > self.crit.theta_tol {
            self.last_exceedance = p.t;
        }
        if e.abs() > SETTLE_BAND {
            self.last_above_band = p.t;
        }
        if p.t >= self.t_end - self.crit.window - 1e-9 {
            self.window_error = self.window_error.max(e.abs());
            self.window_rate_error = self.window_rate_error.max(rate);
        }
        self.final_error = e.abs();
    }

    /// [`RunExtremes::observe`] on a recorded row with Θ̇c at its time.
    pub fn observe_row(&mut self, r: &Row, theta_c_dot: f64) {
        self.observe(&RunPoint::of_row(r, theta_c_dot));
    }

    /// The points reached `t_end` with finite values.
    pub fn reached_end(&self) -> bool {
        self.points > 0 && self.finite && (self.t_last - self.t_end).abs() < 1e-9
    }

    /// The largest excursion of Θ − Θc past zero on the side opposite to the initial error, rad
    /// (0 if it never crosses; with a zero initial error, max |Θ − Θc|).
    pub fn overshoot(&self) -> f64 {
        if self.points == 0 {
            0.0
        } else if self.e0 > 0.0 {
            (-self.e_min).max(0.0)
        } else if self.e0 < 0.0 {
            self.e_max.max(0.0)
        } else {
            self.max_error
        }
    }

    /// Settling time: the last point where |Θ − Θc| > `crit.theta_tol` (0 if none), ∞ unless
    /// the run reached `t_end` with finite values.
    pub fn settling_time(&self) -> f64 {
        if self.reached_end() {
            self.last_exceedance
        } else {
            f64::INFINITY
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pt(t: f64, e: f64, delta: f64) -> RunPoint {
        RunPoint { t, theta: e, q: 0.0, delta, theta_c: 0.0, theta_c_dot: 0.0 }
    }

    /// Hand-computed extremes of a five-point run: max |Δ| in the middle, the crossing's
    /// overshoot, the last exceedance of 1e-3, the window maxima, the final error.
    #[test]
    fn extremes_of_a_short_run() {
        let crit = Convergence { window: 2.0, theta_tol: 1e-3, q_tol: 1e-3 };
        let mut x = RunExtremes::new(4.0, &crit);
        for (t, e, d) in [(0.0, 0.3, 0.1), (1.0, -0.05, -0.4), (2.0, 0.002, 0.2), (3.0, -0.0005, 0.0), (4.0, 0.0, 0.0)]
        {
            x.observe(&pt(t, e, d));
        }
        assert!(x.reached_end());
        assert_eq!(x.max_abs_delta, 0.4);
        assert_eq!(x.overshoot(), 0.05);
        assert_eq!(x.settling_time(), 2.0);
        assert_eq!(x.window_error, 0.002);
        assert_eq!(x.final_error, 0.0);
        assert_eq!(x.max_error, 0.3);
        let mut short = RunExtremes::new(5.0, &crit);
        short.observe(&pt(0.0, 0.3, 0.1));
        assert_eq!(short.settling_time(), f64::INFINITY);
        short.observe(&pt(5.0, f64::NAN, 0.0));
        assert!(!short.reached_end());
    }
}
