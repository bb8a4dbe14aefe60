//! The stiff corner through the coupled Model Exchange master beside the reference engine (a
//! benchmark: it prints and asserts nothing). Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13 constant,
//! τa = 2.75 s, the paper's κ, 60 s; both with lv-reference's Radau IIA at the reference
//! engine's tolerances (rtol 1e-9, atol 1e-12) and output grid (0.05 s).
//!
//! `./target/release/lvfmu build --out target/fmu && cargo bench -p lvfmu --bench me_stiff`
//! (`LVFMU_FMU_DIR` overrides the FMU directory; `LVFMU_BENCH_REPS` the repetitions, default 5).

use std::f64::consts::PI;
use std::time::Instant;

use lv_cosim::me_master::{self, MeOptions};
use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::guidance::Command;
use lv_reference::plant::{Plant, PlantState};
use lv_reference::scenario::{AutopilotKind, Run, T_REGULATION};
use lv_reference::sim::Convergence;

fn median(v: &mut [f64]) -> (f64, f64) {
    v.sort_by(|a, b| a.total_cmp(b));
    (v[v.len() / 2], v[0])
}

fn main() -> anyhow::Result<()> {
    let dir = match std::env::var_os("LVFMU_FMU_DIR") {
        Some(d) => d.into(),
        // This workspace's `lvfmu build` output.
        None => std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/fmu"),
    };
    let reps: usize = std::env::var("LVFMU_BENCH_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(5).max(1);
    let run = Run {
        id: "stiff-corner".into(),
        autopilot: AutopilotKind::Backstepping,
        plant: Plant::constant_g(1.13, 2.75),
        command: Command::Constant(0.0),
        x0: PlantState { theta: PI, q: 0.1, ..Default::default() },
        t_end: T_REGULATION,
        convergence: Convergence::regulation(),
        sample: Vec::new(),
    };
    let gains = Gains::case_study(Variant::Paper);
    let opts = MeOptions::default();
    let (mut wall, mut integ, mut fmi) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..reps {
        let t0 = Instant::now();
        let l = me_master::load(&dir, &run, &gains, &opts)?;
        let r = me_master::run_loaded(&l, &run, &opts);
        wall.push(t0.elapsed().as_secs_f64() * 1e3);
        integ.push(r.wall.as_secs_f64() * 1e3);
        fmi.push(r.fmu_time.as_secs_f64() * 1e3);
        last = Some(r);
    }
    let mut ref_wall = Vec::new();
    let mut ref_last = None;
    for _ in 0..reps.max(20) {
        let t0 = Instant::now();
        let (traj, _) = execute(&run, &gains, &EngineOptions::default());
        ref_wall.push(t0.elapsed().as_secs_f64() * 1e3);
        ref_last = Some(traj);
    }
    let (Some(r), Some(rt)) = (last.as_ref(), ref_last) else { anyhow::bail!("no run") };
    let d = r.traj.rows.iter().zip(&rt.rows).map(|(a, b)| (a[1] - b[1]).abs()).fold(0.0, f64::max);
    let (wm, wmin) = median(&mut wall);
    let (im, _) = median(&mut integ);
    let (fm, _) = median(&mut fmi);
    let (rm, rmin) = median(&mut ref_wall);
    let s = r.stats;
    println!(
        "stiff corner, paper κ, Radau IIA rtol {:e} atol {:e}, 0..60 s, rows every 0.05 s",
        opts.tol.rtol, opts.tol.atol
    );
    println!(
        "  fmu-me (separate lv_plant + lv_backstepping ME FMUs): median {wm:.1} ms (min {wmin:.1}) over {reps} runs incl. \
         loading; integration {im:.1} ms, of which {fm:.1} ms in {} FMI calls",
        last.as_ref().map_or(0, |r| r.fmi_calls)
    );
    println!(
        "    {} steps ({} rejected), {} rhs, {} Jacobians (from directional derivatives: {}), {} LU; {} refused trial \
         points; {:.2} us per rhs+Jacobian share",
        s.accepted,
        s.rejected,
        s.rhs_evals,
        s.jac_evals,
        r.analytic_jacobian,
        s.lu_decomps,
        r.refused,
        im * 1e3 / s.rhs_evals as f64
    );
    let q = rt.stats;
    println!(
        "  reference engine (ClosedLoop, analytic Jacobian): median {rm:.1} ms (min {rmin:.1}) over {} runs",
        reps.max(20)
    );
    println!(
        "    {} steps ({} rejected), {} rhs, {} Jacobians, {} LU",
        q.accepted, q.rejected, q.rhs_evals, q.jac_evals, q.lu_decomps
    );
    println!(
        "  max |Theta_fmu-me - Theta_reference| = {d:.2e} rad; |Theta(60 s)| = {:.2e} rad; ratio of medians {:.1}",
        r.traj.rows.last().map_or(f64::NAN, |x| x[1].abs()),
        wm / rm
    );
    Ok(())
}
