//! The recorded columns of a run: `Column` (a typo is a compile error), `Row`, `Record`.

/// A recorded column of a [`Trajectory`](super::Trajectory) (angles in rad): `r[Column::Theta]` on a [`Row`].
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
