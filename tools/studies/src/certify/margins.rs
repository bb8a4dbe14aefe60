//! R8's numbers: the classical margins of the held loop linearised at its equilibrium and broken
//! at Δc ([`lv_reference::design::margins`]), on a 9 × 9 grid over the box (G linear, τa
//! geometric; the four corners are grid points), from the gains the FMU designed and read back
//! (`run::Plan::fmu_design`) and the law's linear feedback K:
//! - braking set (gain_set 3): K = [(1 + κ1)·kp, (1 + κ1)·kd, κ1] ([`linear_gains`]);
//! - memory-less and scheduled sets: K = κ1·[kp, kd, 1];
//! - lv_pd (Eq 8): K = [kp, kd, 0].
//!
//! Each point is read twice: Δc in its step (Gauss-Seidel, the verdict) and one step late (the
//! Jacobi masters; reported, the late corner runs are R9).

use anyhow::{bail, Result};
use serde::Serialize;

use lv_reference::case_study::GainSet;
use lv_reference::design::braking::linear_gains;
use lv_reference::design::margins::{margins, LoopMargins};
use lv_reference::params::Interval;
use lv_reference::scenario::AutopilotKind;

/// Grid points per axis.
pub const GRID: usize = 9;

/// The linear feedback K of the flown law (see the module doc) from the gains the FMU designed.
pub fn feedback(autopilot: AutopilotKind, set: GainSet, kp: f64, kd: f64, kappa_1: Option<f64>) -> Result<[f64; 3]> {
    if autopilot == AutopilotKind::Pd {
        return Ok([kp, kd, 0.0]);
    }
    let Some(k1) = kappa_1 else { bail!("the autopilot FMU reported no kappa_sampled_1") };
    Ok(match set {
        GainSet::Braking => linear_gains(kp, kd, k1),
        _ => [k1 * kp, k1 * kd, k1],
    })
}

/// `n` points over `iv`, geometric or linear, ends included.
pub fn grid(iv: Interval, n: usize, geometric: bool) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let u = i as f64 / (n - 1).max(1) as f64;
            match (geometric, i) {
                (_, 0) => iv.lo,
                (_, i) if i + 1 == n => iv.hi,
                (true, _) => iv.lo * (iv.hi / iv.lo).powf(u),
                (false, _) => iv.lerp(u),
            }
        })
        .collect()
}

/// The margins over the grid.
#[derive(Debug, Clone, Serialize)]
pub struct MarginGrid {
    /// The feedback K, [rad⁻¹·rad, s, 1].
    pub k: [f64; 3],
    /// Δc in its step, then one step late, over the grid (G outer, τa inner).
    pub in_step: Vec<LoopMargins>,
    pub late: Vec<LoopMargins>,
}

impl MarginGrid {
    pub fn new(g: Interval, tau: Interval, h: f64, k: [f64; 3]) -> Self {
        let pts: Vec<(f64, f64)> = grid(g, GRID, false)
            .into_iter()
            .flat_map(|gi| grid(tau, GRID, true).into_iter().map(move |t| (gi, t)))
            .collect();
        let at = |late| pts.iter().map(|&(gi, t)| margins(gi, t, h, k, late)).collect();
        Self { k, in_step: at(false), late: at(true) }
    }

    /// The four corners of the box (in-step margins).
    pub fn corners(&self) -> Vec<&LoopMargins> {
        let n = GRID;
        [0, n - 1, n * (n - 1), n * n - 1].iter().map(|&i| &self.in_step[i]).collect()
    }
}

/// The point with the smallest value of `f` (NaN first).
pub fn worst_by(v: &[LoopMargins], f: impl Fn(&LoopMargins) -> f64) -> Option<&LoopMargins> {
    v.iter().min_by(|a, b| {
        let (x, y) = (f(a), f(b));
        let key = |z: f64| if z.is_nan() { f64::NEG_INFINITY } else { z };
        key(x).total_cmp(&key(y))
    })
}
