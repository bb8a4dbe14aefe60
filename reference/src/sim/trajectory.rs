//! What a run records: named columns, rows, the trajectory and its CSV.

use super::convergence::Convergence;
use super::extremes::RunExtremes;
use crate::integrate::{SolveError, Stats};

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
