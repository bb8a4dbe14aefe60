//! runs.csv: one row per sample, written (and flushed) as each sample finishes.

use anyhow::{bail, Context, Result};
use std::path::Path;

/// The columns after the set's parameters.
pub const CSV_HEADER: [&str; 8] = [
    "converged",
    "completed",
    "settling_time",
    "overshoot",
    "max_abs_delta",
    "final_error",
    "tracking_error",
    "wall_s",
];

/// `index,id,<parameters>,converged,…,wall_s`.
pub fn header(params: &[&str]) -> String {
    let mut h = vec!["index", "id"];
    h.extend_from_slice(params);
    h.extend_from_slice(&CSV_HEADER);
    h.join(",")
}

/// One sample's result, every metric over every step of the run (`RunExtremes`). Angles in rad,
/// times in s; `settling_time` is the time of the last point where |Θ − Θc| exceeds the set's
/// convergence bound (0 if never, inf if the run did not complete).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub index: usize,
    pub id: String,
    pub params: Vec<f64>,
    pub converged: bool,
    pub completed: bool,
    pub settling_time: f64,
    pub overshoot: f64,
    pub max_abs_delta: f64,
    pub final_error: f64,
    pub tracking_error: f64,
    pub wall_s: f64,
}

impl Row {
    /// The row of sample `index`, `run`, from its summary and the wall time it took.
    pub fn from_summary(
        index: usize,
        run: &lv_reference::scenario::Run,
        s: &lv_reference::sim::RunSummary,
        wall_s: f64,
    ) -> Self {
        Row {
            index,
            id: run.id.clone(),
            params: run.sample.iter().map(|p| p.1).collect(),
            converged: s.converged,
            completed: s.completed,
            settling_time: s.settling_time,
            overshoot: s.overshoot,
            max_abs_delta: s.max_abs_delta,
            final_error: s.final_error,
            tracking_error: s.tracking_error,
            wall_s,
        }
    }

    /// The CSV line, newline included. Numbers in Rust's shortest round-trip form, so a row
    /// read back is bit-identical.
    pub fn to_csv(&self) -> String {
        let mut f = vec![self.index.to_string(), self.id.clone()];
        f.extend(self.params.iter().map(|&x| num(x)));
        f.push(u8::from(self.converged).to_string());
        f.push(u8::from(self.completed).to_string());
        for x in [self.settling_time, self.overshoot, self.max_abs_delta, self.final_error, self.tracking_error] {
            f.push(num(x));
        }
        f.push(format!("{:.6}", self.wall_s));
        f.join(",") + "\n"
    }

    /// The metrics, in the order of [`crate::monte_carlo::summary::METRICS`].
    pub fn metric(&self, k: usize) -> f64 {
        [self.settling_time, self.overshoot, self.max_abs_delta, self.final_error][k]
    }
}

/// Shortest round-trip form; exponent notation for small and large magnitudes.
fn num(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-3..1e7).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

/// Reads a runs.csv written by [`Row::to_csv`] (rows in file order). A line cut short by a kill
/// (no trailing newline) is refused with its line number.
pub fn read_rows(path: &Path, n_params: usize) -> Result<Vec<Row>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    let n = 2 + n_params + CSV_HEADER.len();
    for (ln, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != n {
            bail!("{}:{}: {} fields, expected {n}", path.display(), ln + 1, f.len());
        }
        let num = |i: usize| -> Result<f64> {
            f[i].parse::<f64>().with_context(|| format!("{}:{}: field {} `{}`", path.display(), ln + 1, i + 1, f[i]))
        };
        let flag = |i: usize| -> Result<bool> {
            match f[i] {
                "0" => Ok(false),
                "1" => Ok(true),
                x => bail!("{}:{}: field {} `{x}`: expected 0 or 1", path.display(), ln + 1, i + 1),
            }
        };
        let p = 2 + n_params;
        out.push(Row {
            index: f[0].parse().with_context(|| format!("{}:{}: index `{}`", path.display(), ln + 1, f[0]))?,
            id: f[1].to_string(),
            params: (2..p).map(num).collect::<Result<_>>()?,
            converged: flag(p)?,
            completed: flag(p + 1)?,
            settling_time: num(p + 2)?,
            overshoot: num(p + 3)?,
            max_abs_delta: num(p + 4)?,
            final_error: num(p + 5)?,
            tracking_error: num(p + 6)?,
            wall_s: num(p + 7)?,
        });
    }
    Ok(out)
}

/// A runs.csv being written: the header at creation, then one flushed line per [`RowSink::push`]
/// (so a killed run leaves complete rows only); shared by the worker threads.
pub struct RowSink {
    path: std::path::PathBuf,
    w: std::sync::Mutex<std::io::BufWriter<std::fs::File>>,
}

impl RowSink {
    /// Creates (truncates) `path` and writes the header for the parameters `params`.
    pub fn create(path: &Path, params: &[&str]) -> Result<Self> {
        use std::io::Write as _;
        let file = std::fs::File::create(path).with_context(|| format!("cannot create {}", path.display()))?;
        let mut w = std::io::BufWriter::new(file);
        writeln!(w, "{}", header(params))
            .and_then(|()| w.flush())
            .with_context(|| format!("writing {}", path.display()))?;
        Ok(Self { path: path.to_path_buf(), w: std::sync::Mutex::new(w) })
    }

    /// Appends the row and flushes.
    pub fn push(&self, row: &Row) -> Result<()> {
        use std::io::Write as _;
        let line = row.to_csv();
        let mut w = self.w.lock().map_err(|_| anyhow::anyhow!("{} writer poisoned", self.path.display()))?;
        w.write_all(line.as_bytes())
            .and_then(|()| w.flush())
            .with_context(|| format!("writing {}", self.path.display()))
    }
}
