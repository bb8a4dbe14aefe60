//! [`MasterCache`]: one loaded plant + autopilot pair per worker thread, reset between samples.

use anyhow::Result;
use lv_reference::case_study::Gains;
use lv_reference::scenario::Run;
use std::path::Path;
use std::time::Instant;

use super::{fmu_paths, CoSimResult, Master, MasterOptions};

/// The master a worker thread reuses from sample to sample: the first co-simulation loads it,
/// the next ones [`Master::reset`] it (fmi2Reset) and set their own parameters again — so a
/// Monte Carlo on T threads instantiates the FMUs T times instead of once per sample (and, the
/// instances sharing one unpacked .fmu, [`Unpacked`], unpacks each FMU once per process). A
/// reused master gives the same numbers, bit for bit, as a fresh one (tools/tests/lvfmu_suites/master.rs).
/// Not `Send`: an FMU instance stays on the thread that created it.
#[derive(Default)]
pub struct MasterCache {
    master: Option<Master>,
    /// How many masters this cache has loaded (1 unless a run failed or the FMUs changed).
    pub loads: usize,
    /// Δc one step late ([`Master::late`]) in every run of this cache.
    pub late: bool,
}

impl MasterCache {
    pub fn new() -> Self {
        Self::default()
    }

    /// [`simulate`] on the cached master (loaded on first use, or when `fmu_dir` gives other
    /// files), with `overrides` set on the autopilot after the registry's parameters (e.g.
    /// `gains` = 0 and a design box on lv_backstepping). A master whose initialization or run
    /// failed is dropped, not reused.
    pub fn simulate(
        &mut self,
        fmu_dir: &Path,
        run: &Run,
        gains: &Gains,
        opts: &MasterOptions,
        overrides: &[(&str, f64)],
    ) -> Result<CoSimResult> {
        let t0 = Instant::now();
        let (p, a) = fmu_paths(fmu_dir, run.autopilot)?;
        let reuse = self.master.take().filter(|m| {
            let (mp, ma) = m.paths();
            same_file(mp, &p) && same_file(ma, &a)
        });
        let mut m = match reuse {
            Some(m) => m,
            None => {
                self.loads += 1;
                Master::load(&p, &a)?
            }
        };
        m.initialize(run, gains, opts, overrides)?;
        m.late = self.late;
        let mut r = m.run(run.t_end, &run.convergence, opts);
        r.wall = t0.elapsed();
        if r.error.is_none() {
            self.master = Some(m);
        }
        Ok(r)
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    a == b || matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}
