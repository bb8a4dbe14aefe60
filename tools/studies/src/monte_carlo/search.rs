//! Worst-case search: the 2^d corners of the set's box, then a bounded Nelder-Mead over the box
//! from the worst Monte Carlo samples and from the worst corner, for the largest settling time,
//! overshoot, max |Δ| or final error; the worst point of everything evaluated (a corner or a
//! Nelder-Mead point: [`Found::corner`]) is run again with the other engine.
//!
//! Nelder-Mead (reflection 1, expansion 2, contraction 1/2, shrink 1/2) on coordinates scaled
//! to [0, 1]^d, every trial point clamped to the box (a projection: the search stays feasible).
//! Maximizes; a run that does not complete scores +∞ and ends the search (a divergence found).

use anyhow::{Context, Result};
use std::path::Path;

use lv_reference::params::Interval;
use lv_reference::scenario::{Run, SampleSets};

use super::csv::Row;
use super::summary::{worst_rows, METRICS};
use super::{SampleSet, Setup, WorkerCache};

/// Maximizes `f` over the unit box from `x0` with at most `max_evals` evaluations; returns the
/// best point, its value and the evaluations used.
pub fn nelder_mead_max(
    f: &mut dyn FnMut(&[f64]) -> f64,
    x0: &[f64],
    step: f64,
    max_evals: usize,
) -> (Vec<f64>, f64, usize) {
    let d = x0.len();
    let clamp = |x: Vec<f64>| -> Vec<f64> { x.into_iter().map(|v| v.clamp(0.0, 1.0)).collect() };
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| {
        *evals += 1;
        let v = f(x);
        // Minimize the negative; NaN counts as a divergence.
        if v.is_nan() {
            f64::NEG_INFINITY
        } else {
            -v
        }
    };
    let mut simplex: Vec<(Vec<f64>, f64)> = Vec::with_capacity(d + 1);
    let p0 = clamp(x0.to_vec());
    let v0 = eval(&p0, &mut evals);
    simplex.push((p0.clone(), v0));
    for i in 0..d {
        let mut p = p0.clone();
        p[i] = if p[i] + step <= 1.0 { p[i] + step } else { p[i] - step };
        let v = eval(&p, &mut evals);
        simplex.push((p, v));
    }
    while evals < max_evals {
        simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        if simplex[0].1 == f64::NEG_INFINITY {
            break;
        }
        let spread = simplex[d].1 - simplex[0].1;
        let size = (0..d)
            .map(|i| {
                simplex.iter().map(|s| s.0[i]).fold(f64::NEG_INFINITY, f64::max)
                    - simplex.iter().map(|s| s.0[i]).fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        if size < 1e-6 || (spread.abs() < 1e-14 && size < 1e-3) {
            break;
        }
        let centroid: Vec<f64> = (0..d).map(|i| simplex[..d].iter().map(|s| s.0[i]).sum::<f64>() / d as f64).collect();
        let worst = simplex[d].clone();
        let along = |t: f64| clamp((0..d).map(|i| centroid[i] + t * (worst.0[i] - centroid[i])).collect());
        let xr = along(-1.0);
        let fr = eval(&xr, &mut evals);
        if fr < simplex[0].1 {
            let xe = along(-2.0);
            let fe = eval(&xe, &mut evals);
            simplex[d] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < simplex[d - 1].1 {
            simplex[d] = (xr, fr);
        } else {
            let (xc, fc) = if fr < worst.1 {
                let x = along(-0.5);
                let v = eval(&x, &mut evals);
                (x, v)
            } else {
                let x = along(0.5);
                let v = eval(&x, &mut evals);
                (x, v)
            };
            if fc < worst.1.min(fr) {
                simplex[d] = (xc, fc);
            } else {
                let best = simplex[0].0.clone();
                for s in simplex.iter_mut().skip(1) {
                    s.0 = clamp((0..d).map(|i| best[i] + 0.5 * (s.0[i] - best[i])).collect());
                    s.1 = eval(&s.0, &mut evals);
                }
            }
        }
    }
    simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
    let (x, v) = simplex.swap_remove(0);
    (x, -v, evals)
}

/// The set's box, in the order of its parameters.
pub fn set_box(set: SampleSet) -> Vec<Interval> {
    let s = SampleSets::case_study();
    match set {
        SampleSet::I1 => vec![s.theta0, s.q0, s.g],
        SampleSet::I2 => vec![s.theta0, s.q0, s.thrust],
        SampleSet::I3 => vec![s.theta0, s.q0, s.g, s.tau_a],
        SampleSet::I4 => vec![s.theta0, s.q0, s.thrust, s.tau_a],
    }
}

/// One search's outcome.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Found {
    pub metric: &'static str,
    pub start_index: usize,
    pub start_value: f64,
    pub value: f64,
    pub params: Vec<f64>,
    pub evals: usize,
    pub row: Row,
    /// A corner of the box (`start_index` is then the corner's number k: parameter i at its
    /// upper bound where bit i of k is set), not a Nelder-Mead result.
    pub corner: bool,
}

/// The 2^d corners of `bx`, corner k with parameter i at its upper bound where bit i of k is set.
pub fn box_corners(bx: &[Interval]) -> Vec<Vec<f64>> {
    (0..1usize << bx.len())
        .map(|k| bx.iter().enumerate().map(|(i, b)| if k >> i & 1 == 1 { b.hi } else { b.lo }).collect())
        .collect()
}

/// Evaluates metric `metric` at every corner of the setup's sample box ([`Setup::sample_box`]:
/// the set's, or certify's own space; in parallel, one [`WorkerCache`] per rayon job).
pub fn corners(setup: &Setup, template: &Run, metric: usize) -> Result<Vec<Found>> {
    use rayon::prelude::*;
    let rows = box_corners(&setup.sample_box())
        .into_par_iter()
        .enumerate()
        .map(|(k, params)| -> Result<Row> {
            setup
                .sample_with(k, &setup.run_at(template, &params), &mut WorkerCache::new())
                .with_context(|| format!("corner {k} {params:?}"))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(corners_found(&rows, metric))
}

/// The corners' [`Found`]s for metric `metric` from rows already run there: row k at corner k of
/// [`box_corners`] (what [`corners`] evaluates, and `lvfmu certify`'s corner runs).
pub fn corners_found(rows: &[Row], metric: usize) -> Vec<Found> {
    rows.iter()
        .enumerate()
        .map(|(k, row)| {
            let value = row.metric(metric);
            Found {
                metric: METRICS[metric],
                start_index: k,
                start_value: value,
                value,
                params: row.params.clone(),
                evals: 1,
                row: row.clone(),
                corner: true,
            }
        })
        .collect()
}

/// Evaluates the box's corners ([`corners`]), then searches from the `starts` worst rows of
/// metric `metric` (index into [`METRICS`]) and from the worst corner; returns the corners and
/// the searches (the worst point is the worst of them all).
pub fn search(
    setup: &Setup,
    template: &Run,
    rows: &[Row],
    metric: usize,
    starts: usize,
    max_evals: usize,
) -> Result<Vec<Found>> {
    let corners = corners(setup, template, metric)?;
    search_from_corners(setup, template, rows, corners, metric, starts, max_evals)
}

/// [`search`] with the corners already evaluated (`corners`, e.g. [`corners_found`] of rows
/// run there): Nelder–Mead from the `starts` worst rows and from the worst corner.
pub fn search_from_corners(
    setup: &Setup,
    template: &Run,
    rows: &[Row],
    corners: Vec<Found>,
    metric: usize,
    starts: usize,
    max_evals: usize,
) -> Result<Vec<Found>> {
    use rayon::prelude::*;
    let bx = setup.sample_box();
    let to_unit = |p: &[f64]| -> Vec<f64> { p.iter().zip(&bx).map(|(x, b)| (x - b.lo) / (b.hi - b.lo)).collect() };
    let from_unit = |u: &[f64]| -> Vec<f64> { u.iter().zip(&bx).map(|(x, b)| b.lo + x * (b.hi - b.lo)).collect() };
    let mut begin = worst_rows(rows, metric, starts);
    if let Some(c) = corners.iter().max_by(|a, b| a.value.total_cmp(&b.value)) {
        begin.push(&c.row);
    }
    let searched = begin
        .par_iter()
        .map(|start| -> Result<Found> {
            let mut failure: Option<anyhow::Error> = None;
            // One master (engine fmu) or ME FMU pair (fmu-me) per start, reused by its evaluations.
            let mut cache = WorkerCache::new();
            let mut f = |u: &[f64]| -> f64 {
                let run = setup.run_at(template, &from_unit(u));
                match setup.sample_with(start.index, &run, &mut cache) {
                    Ok(r) => r.metric(metric),
                    Err(e) => {
                        failure.get_or_insert(e);
                        f64::NAN
                    }
                }
            };
            let (u, v, evals) = nelder_mead_max(&mut f, &to_unit(&start.params), 0.05, max_evals);
            if let Some(e) = failure {
                return Err(e.context(format!("worst-case search from sample {}", start.index)));
            }
            let params = from_unit(&u);
            let row = setup.sample_with(start.index, &setup.run_at(template, &params), &mut cache)?;
            Ok(Found {
                metric: METRICS[metric],
                start_index: start.index,
                start_value: start.metric(metric),
                value: v,
                params,
                evals,
                row,
                corner: false,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(corners.into_iter().chain(searched).collect())
}

/// Writes `worst_search.json` in `dir`.
pub fn write(dir: &Path, doc: &serde_json::Value) -> Result<()> {
    let p = dir.join("worst_search.json");
    std::fs::write(&p, serde_json::to_string_pretty(doc)? + "\n")
        .with_context(|| format!("cannot write {}", p.display()))
}

#[cfg(test)]
mod tests {
    use super::nelder_mead_max;

    /// A concave quadratic with its maximum inside the box, and one with it outside (found on
    /// the boundary).
    #[test]
    fn finds_the_maximum_of_a_quadratic_in_and_on_the_box() {
        let mut f = |x: &[f64]| -(x[0] - 0.3).powi(2) - 2.0 * (x[1] - 0.7).powi(2);
        let (x, v, n) = nelder_mead_max(&mut f, &[0.9, 0.1], 0.1, 400);
        assert!((x[0] - 0.3).abs() < 1e-3 && (x[1] - 0.7).abs() < 1e-3 && v > -1e-6, "{x:?} {v} after {n}");
        let mut g = |x: &[f64]| x[0] + 0.5 * x[1] - (x[2] - 0.5).powi(2);
        let (x, _, _) = nelder_mead_max(&mut g, &[0.2, 0.2, 0.2], 0.1, 600);
        assert!(x[0] > 0.999 && x[1] > 0.999 && (x[2] - 0.5).abs() < 1e-2, "{x:?}");
    }
}
