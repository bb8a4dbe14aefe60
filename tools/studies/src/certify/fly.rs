//! How certify flies its Monte Carlo and corners through the FMUs: the runs of
//! [`crate::monte_carlo::Setup`] (engine fmu) on a worker's [`MasterCache`], measured as a
//! [`Row`] **and** an [`Extra`] (the band settling, s0, the actuator activity at every
//! communication point, [`lv_cosim::master::Activity`]), Gauss-Seidel or with Δc one step late;
//! and the time-varying G(t) of the pitch-program runs.
//!
//! # G(t) of the pitch-program runs ([`program_plant`])
//! Eq 56's shape: lc(t) = lc0·(1 + s·εl·t), I(t) = I0·(1 − s·εI·t) with the case study's relative
//! rates εl = lc_rate/lc0 = 8.70e-4 s⁻¹, εI = −I_rate/I0 = 7.83/9200 s⁻¹ and the nominal thrust, so
//! G(t) = lc(t)·Tc/I(t) rises monotonically from the sampled G(0) = G0 (lc0 = 1 m,
//! I0 = Tc/G0). The case study's own ratio G(tf)/G(0) = 1.5·9200/4698 = 2.94 is kept where the box
//! allows it; otherwise the scale s ∈ [0, 1] of both rates is chosen so that G(t_end) = Ḡ exactly:
//! G(t) ∈ [G0, min(2.94·G0, Ḡ)] ⊂ [G̲, Ḡ] over the whole run (G0 = Ḡ flies a constant G). The mass
//! follows Eq 56 (it does not enter the pitch dynamics).

use anyhow::{bail, Context, Result};
use std::time::Instant;

use lv_cosim::master::{Activity, MasterCache, MasterOptions, StepPolicy};
use lv_reference::design::braking::unavoidable_excursion;
use lv_reference::guidance::Command;
use lv_reference::scenario::Run;
use lv_reference::sim::summarize;

use crate::monte_carlo::Row;
use crate::monte_carlo::{RowSink, Setup};

/// What certify measures of a run beside its [`Row`] (angles in rad).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extra {
    /// Δc one step late.
    pub late: bool,
    /// s0: the excursion past Θc full braking at G̲, τ̄a cannot avoid from (Θ̃0, Q0, Δ0 = 0).
    pub s0: f64,
    /// Overshoot past Θc beyond s0 (∞ if the run did not complete).
    pub overshoot_beyond_s0: f64,
    /// The last exit from the 0.5 deg band, s (∞ if the run did not complete).
    pub settling: f64,
    pub total_variation: f64,
    pub reversals: usize,
    pub total_variation_settled: f64,
    pub reversals_settled: usize,
    /// max |Δc| as output by the autopilot (before the plant's clip).
    pub max_abs_delta_c: f64,
}

/// A run's row and extras.
#[derive(Debug, Clone)]
pub struct Flown {
    pub row: Row,
    pub extra: Extra,
}

/// The feed-forward deflection the command needs, rad: Δ_ff = asin(Θ̈c/G) must follow Θ̈c. The
/// pitch program's Θ̈c falls linearly from +max to −max once (C¹ cubic blend) and G(t) rises
/// monotonically, so TV(Δ_ff) ≤ 3·asin(max |Θ̈c|/G̲); 4× that is taken (0.002 deg on the paper's
/// program). A constant command: 0.
pub fn tracking_allowance(command: &Command, g_lo: f64) -> f64 {
    match command {
        Command::Constant(_) => 0.0,
        Command::Program(p) => {
            let acc = 6.0 * (p.theta_end - p.theta_start).abs() / p.t_end.powi(2);
            4.0 * (acc / g_lo).min(1.0).asin()
        }
    }
}

pub use crate::monte_carlo::program_plant;

/// One run through the FMUs of `setup` (engine fmu) on `cache`: its row and extras; s0 at the
/// box's weakest G `g_lo` and slowest actuator `tau_hi`.
pub fn fly(setup: &Setup, index: usize, run: &Run, cache: &mut MasterCache, g_lo: f64, tau_hi: f64) -> Result<Flown> {
    let t0 = Instant::now();
    let Some(dir) = &setup.fmu_dir else { bail!("certify without an FMU directory") };
    let opts = MasterOptions {
        steps: StepPolicy::Fixed(setup.step.unwrap_or(lv_reference::case_study::SAMPLED_DESIGN_STEP)),
        output_step: setup.output_step,
        gain_set: setup.gain_set,
    };
    let r = cache.simulate(dir, run, &setup.gains, &opts, &setup.fmu_overrides())?;
    let s = summarize(&r.traj);
    let a: &Activity = &r.activity;
    let dm = run.plant.vehicle.delta_max;
    let (theta_err0, q0) = (run.sample[0].1, run.sample[1].1);
    let s0 = unavoidable_excursion(g_lo, tau_hi, dm, theta_err0, q0, 0.0);
    let done = |x: f64| if s.completed { x } else { f64::INFINITY };
    let extra = Extra {
        late: cache.late,
        s0,
        overshoot_beyond_s0: done(s.overshoot - s0),
        settling: done(r.traj.extremes.last_above_band),
        total_variation: done(a.total_variation()),
        reversals: if s.completed { a.reversals() } else { usize::MAX },
        total_variation_settled: done(a.total_variation_settled()),
        reversals_settled: if s.completed { a.reversals_settled() } else { usize::MAX },
        max_abs_delta_c: a.max_abs_delta_c,
    };
    let row = Row::from_summary(index, run, &s, t0.elapsed().as_secs_f64());
    Ok(Flown { row, extra })
}

/// Flies `runs` (index, run) on `threads` workers (one [`MasterCache`] per rayon job, its FMUs
/// reset between runs), Δc one step late if `late`; each row streamed to `sink` when given and
/// ticked on `bar`. In index order; the first failing run is the error.
#[allow(clippy::too_many_arguments)]
pub fn fly_all(
    setup: &Setup,
    runs: &[(usize, Run)],
    late: bool,
    pool: &rayon::ThreadPool,
    sink: Option<&RowSink>,
    bar: &indicatif::ProgressBar,
    g_lo: f64,
    tau_hi: f64,
) -> Result<Vec<Flown>> {
    use rayon::prelude::*;
    pool.install(|| {
        runs.par_iter()
            .map_init(
                || {
                    let mut c = MasterCache::new();
                    c.late = late;
                    c
                },
                |cache, (i, run)| -> Result<Flown> {
                    let f =
                        fly(setup, *i, run, cache, g_lo, tau_hi).with_context(|| format!("run {i} ({})", run.id))?;
                    if let Some(sink) = sink {
                        sink.push(&f.row)?;
                    }
                    bar.inc(1);
                    Ok(f)
                },
            )
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::monte_carlo::eq56_rates;
    use lv_reference::params::Interval;

    /// G(0) is the sampled G, G(t) rises and stays in the box; the case study's ratio where the
    /// box allows it.
    #[test]
    fn the_program_profile_stays_in_the_box() {
        let g = Interval::new(1.13, 4.05);
        let (_, _, r56) = eq56_rates();
        assert!((r56 - 2.938).abs() < 1e-3, "{r56}");
        for g0 in [1.13, 1.3, 2.0, 3.0, 4.05] {
            let p = program_plant(g0, 2.5, 0.17, g, 575.0);
            assert!((p.g_of_t(0.0) - g0).abs() < 1e-12 * g0);
            let mut last = 0.0;
            for k in 0..=575 {
                let x = p.g_of_t(f64::from(k));
                assert!(x >= last && x >= g0 * (1.0 - 1e-12) && x <= g.hi * (1.0 + 1e-12), "{g0}: G({k}) = {x}");
                last = x;
            }
            let end = p.g_of_t(575.0);
            assert!((end - (r56 * g0).min(g.hi)).abs() < 1e-9, "{g0}: {end}");
        }
    }
}
