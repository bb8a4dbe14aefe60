//! The case study's one parallel map, and a reference-engine run timed.

use std::time::Instant;

use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::scenario::Run;

use super::Done;

/// Worker threads of the case study: the machine's parallelism, at most 2.
pub fn workers() -> usize {
    std::thread::available_parallelism().map_or(1, |p| p.get()).clamp(1, 2)
}

/// `f` over `items` on [`workers`] threads; the results in the order of `items`.
pub fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync + Send) -> anyhow::Result<Vec<R>> {
    use rayon::prelude::*;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(workers()).build()?;
    Ok(pool.install(|| items.par_iter().map(f).collect()))
}

/// One run of the reference engine, timed.
pub fn reference_done(run: &Run, gains: &Gains, opts: &EngineOptions) -> Done {
    let t0 = Instant::now();
    let (traj, summary) = execute(run, gains, opts);
    let error = traj.error.as_ref().map(|e| e.to_string());
    Done { run: run.clone(), traj, summary, seconds: t0.elapsed().as_secs_f64(), fmu_s: 0.0, error }
}

#[cfg(test)]
mod tests {
    #[test]
    fn par_map_keeps_the_order() -> anyhow::Result<()> {
        let items: Vec<u64> = (0..100).collect();
        let out = super::par_map(&items, |&i| {
            std::thread::sleep(std::time::Duration::from_micros((100 - i) * 10));
            i * i
        })?;
        assert_eq!(out, items.iter().map(|i| i * i).collect::<Vec<_>>());
        Ok(())
    }
}
