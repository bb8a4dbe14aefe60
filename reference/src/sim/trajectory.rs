//! What a run records: the rows of its named columns ([`super::columns`]), its extremes, its CSV;
//! and what it measured against its criterion ([`summarize`]).

use super::columns::{Column, Row, COLUMNS};
use super::convergence::{Convergence, RunSummary};
use super::extremes::RunExtremes;
use crate::integrate::{SolveError, Stats};

/// One recorded run: rows of [`COLUMNS`] (angles in rad) on the output grid, and the run's
/// extremes over every point the engine computed (the metrics are read from those, not from
/// the rows).
#[derive(Debug, Clone, Default)]
pub struct Trajectory {
    pub rows: Vec<Row>,
    /// The extremes over every accepted step / communication point, recorded or not.
    pub extremes: RunExtremes,
    pub stats: Stats,
    /// Set when the integration stopped early (the rows then end where it stopped).
    pub error: Option<SolveError>,
}

impl Trajectory {
    /// No rows yet, extremes to be measured for a run to `t_end` against `crit`.
    pub fn watching(t_end: f64, crit: &Convergence) -> Self {
        Self { extremes: RunExtremes::new(t_end, crit), ..Self::default() }
    }
    /// Records `row` and observes it (Θ̇c at its time: `theta_c_dot`).
    pub fn push_observed(&mut self, row: Row, theta_c_dot: f64) {
        self.extremes.observe_row(&row, theta_c_dot);
        self.rows.push(row);
    }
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

/// Applies the trajectory's own [`Convergence`] criterion to its extremes
/// ([`super::RunExtremes`]: every accepted step or communication point, not only the recorded
/// rows): converged when the run completed (no solver error, reached t_end, finite values at every
/// observed point and row) and max |Θ − Θc|, max |Q − Θ̇c| over the final window are within
/// the criterion's bounds.
pub fn summarize(traj: &Trajectory) -> RunSummary {
    let x = &traj.extremes;
    let crit = &x.crit;
    let completed =
        traj.error.is_none() && x.reached_end() && traj.rows.iter().all(|r| r.iter().all(|v| v.is_finite()));
    let (tracking, rate) =
        if completed { (x.window_error, x.window_rate_error) } else { (f64::INFINITY, f64::INFINITY) };
    RunSummary {
        converged: completed && tracking <= crit.theta_tol && rate <= crit.q_tol,
        completed,
        tracking_error: tracking,
        rate_error: rate,
        final_error: x.final_error,
        max_abs_delta: x.max_abs_delta,
        max_error: x.max_error,
        settling_time: if completed { x.last_exceedance } else { f64::INFINITY },
        overshoot: x.overshoot(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::Record;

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
