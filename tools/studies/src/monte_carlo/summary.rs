//! summary.json: counts, the Wilson 95 % interval of the convergence probability, the worst
//! values with their samples. Everything but `timing` is a function of the rows alone, so the
//! merge of shards gives the same summary as the single run.

use super::csv::Row;
use super::{Config, Setup};

/// The metrics whose worst samples are reported (all: larger is worse).
pub const METRICS: [&str; 4] = ["settling_time", "overshoot", "max_abs_delta", "final_error"];

/// The Wilson score interval (z = 1.96) of a proportion k/n; (0, 1) for n = 0.
pub fn wilson95(k: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054_f64;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let denom = 1.0 + z2 / nf;
    let center = (p + z2 / (2.0 * nf)) / denom;
    let half = z / denom * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    ((center - half).max(0.0), (center + half).min(1.0))
}

/// One worst sample of a metric.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Worst {
    pub value: f64,
    pub index: usize,
    pub id: String,
    pub params: serde_json::Map<String, serde_json::Value>,
    pub converged: bool,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Timing {
    pub wall_s: f64,
    pub threads: usize,
    pub samples_per_s: f64,
    /// Sum of the per-sample wall times, s.
    pub sample_s_sum: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct Summary {
    pub set: &'static str,
    pub figure: &'static str,
    pub autopilot: &'static str,
    pub engine: &'static str,
    pub gains: &'static str,
    pub step: Option<f64>,
    /// The w-form pitch loop (`--w-form`) instead of the Δ-form closed loop.
    pub w_form: bool,
    pub output_step: f64,
    pub seed: u64,
    /// The whole run's sample count (`--samples`).
    pub samples_requested: usize,
    pub samples: usize,
    pub converged: usize,
    pub not_converged: usize,
    pub not_completed: usize,
    pub p_converged: f64,
    pub wilson95: (f64, f64),
    /// The indices of the samples that did not converge (all of them).
    pub not_converged_samples: Vec<usize>,
    /// Per metric, the 5 worst samples (worst first; ties by index).
    pub worst: serde_json::Map<String, serde_json::Value>,
    pub kp: f64,
    pub kd: f64,
    pub kappa_1: f64,
    /// Not a function of the rows: absent with --summarize-only.
    pub timing: Option<Timing>,
}

/// The `n` rows with the largest metric `k` (non-finite values first), worst first, ties by index.
pub fn worst_rows(rows: &[Row], k: usize, n: usize) -> Vec<&Row> {
    let mut v: Vec<&Row> = rows.iter().collect();
    let key = |r: &Row| {
        let x = r.metric(k);
        if x.is_nan() {
            f64::INFINITY
        } else {
            x
        }
    };
    v.sort_by(|a, b| key(b).total_cmp(&key(a)).then(a.index.cmp(&b.index)));
    v.truncate(n);
    v
}

impl Summary {
    pub fn new(a: &Config, setup: &Setup, rows: &[Row], names: &[&str], timing: Option<(f64, usize)>) -> Self {
        let n = rows.len();
        let conv = rows.iter().filter(|r| r.converged).count();
        let mut worst = serde_json::Map::new();
        for (k, m) in METRICS.iter().enumerate() {
            let list: Vec<Worst> = worst_rows(rows, k, 5)
                .into_iter()
                .map(|r| Worst {
                    value: r.metric(k),
                    index: r.index,
                    id: r.id.clone(),
                    params: names.iter().zip(&r.params).map(|(n, x)| (n.to_string(), serde_json::json!(x))).collect(),
                    converged: r.converged,
                })
                .collect();
            worst.insert(m.to_string(), serde_json::json!(list));
        }
        let kappa_1 = match setup.gain_set {
            lv_reference::case_study::GainSet::Paper => setup.gains.kappa.kappa[0],
            lv_reference::case_study::GainSet::Sampled => setup.gains.sampled.kappa[0],
            lv_reference::case_study::GainSet::Scheduled => setup.gains.scheduled.kappa[0],
            lv_reference::case_study::GainSet::Braking => setup.gains.braking.kappa[0],
        };
        Self {
            set: setup.set.name(),
            figure: setup.set.figure().name(),
            autopilot: setup.autopilot.name(),
            engine: setup.engine.name(),
            gains: setup.gains_name,
            step: setup.step,
            w_form: setup.w_form,
            output_step: setup.output_step,
            seed: a.seed,
            samples_requested: a.samples,
            samples: n,
            converged: conv,
            not_converged: n - conv,
            not_completed: rows.iter().filter(|r| !r.completed).count(),
            p_converged: if n > 0 { conv as f64 / n as f64 } else { f64::NAN },
            wilson95: wilson95(conv, n),
            not_converged_samples: rows.iter().filter(|r| !r.converged).map(|r| r.index).collect(),
            worst,
            kp: setup.gains.pd.kp,
            kd: setup.gains.pd.kd,
            kappa_1,
            timing: timing.map(|(wall_s, threads)| Timing {
                wall_s,
                threads,
                samples_per_s: n as f64 / wall_s.max(1e-12),
                sample_s_sum: rows.iter().map(|r| r.wall_s).sum(),
            }),
        }
    }

    pub fn one_line(&self) -> String {
        let t = self.timing.as_ref().map_or(String::new(), |t| {
            format!(", {:.1} s wall on {} threads ({:.1} samples/s)", t.wall_s, t.threads, t.samples_per_s)
        });
        format!(
            "monte-carlo {} ({}, {} engine, {} gains): {}/{} converged, Wilson 95 % [{:.5}, {:.5}]{t}",
            self.set,
            self.autopilot,
            self.engine,
            self.gains,
            self.converged,
            self.samples,
            self.wilson95.0,
            self.wilson95.1
        )
    }
}

#[cfg(test)]
mod tests {
    use super::wilson95;

    /// Values from the closed form worked by hand: k = n = 10000 → lower = 1/(1 + z²/n).
    #[test]
    fn wilson_interval_known_values() {
        let (lo, hi) = wilson95(10_000, 10_000);
        let z2 = 1.959_963_984_540_054_f64.powi(2);
        assert!((lo - 1.0 / (1.0 + z2 / 1e4)).abs() < 1e-12, "{lo}");
        assert!((hi - 1.0).abs() < 1e-12);
        // 50 of 100: centre 0.5, half-width 0.0960 (Wilson 1927; e.g. Brown, Cai, DasGupta 2001).
        let (lo, hi) = wilson95(50, 100);
        assert!((lo - 0.40383).abs() < 1e-4 && (hi - 0.59617).abs() < 1e-4, "{lo} {hi}");
        assert_eq!(wilson95(0, 0), (0.0, 1.0));
    }
}
