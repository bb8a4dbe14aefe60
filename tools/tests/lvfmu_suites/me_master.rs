//! The coupled Model Exchange master (`tools/cosim/src/me_master/`, `--engine fmu-me`) on the packaged
//! FMUs: the paper's κ through separate lv_plant + lv_backstepping ME FMUs against the reference
//! engine's continuous loop (same Radau IIA, same tolerances) on the stiff corner and on the 20
//! samples of I3, and the Jacobian assembled from directional derivatives against central
//! differences of the stacked right-hand side.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::{fmu3_dir, fmu_dir};

use lv_cosim::me_master::{self, Coupled, MeOptions};
use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::guidance::Command;
use lv_reference::integrate::OdeSystem;
use lv_reference::plant::{Plant, PlantState, IDELTA, IQ, ITHETA};
use lv_reference::scenario::{AutopilotKind, Figure, Run, T_REGULATION};
use lv_reference::sim::{ClosedLoop, Convergence, Trajectory};
use nalgebra::DMatrix;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::process::Command as Process;
use std::time::Instant;

/// Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13 constant, τa = 2.75 s, 60 s.
fn stiff_corner() -> Run {
    Run {
        id: "stiff-corner".into(),
        autopilot: AutopilotKind::Backstepping,
        plant: Plant::constant_g(1.13, 2.75),
        command: Command::Constant(0.0),
        x0: PlantState { theta: PI, q: 0.1, ..Default::default() },
        t_end: T_REGULATION,
        convergence: Convergence::regulation(),
        sample: vec![("theta0", PI), ("q0", 0.1), ("G", 1.13), ("tau_a", 2.75)],
    }
}

/// max |Θ_a − Θ_b| over the rows (same time grid), rad.
fn max_dtheta(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    a.rows
        .iter()
        .zip(&b.rows)
        .map(|(x, y)| {
            assert_eq!(x[0], y[0], "time grids differ");
            (x[1] - y[1]).abs()
        })
        .fold(0.0, f64::max)
}

/// The run through the ME FMUs and through the reference engine: (max |ΔΘ| rad, ME Θ(end)).
fn compare(run: &Run, gains: &Gains) -> (f64, f64) {
    let opts = MeOptions::default();
    let t0 = Instant::now();
    let me = me_master::simulate(fmu_dir(), run, gains, &opts).unwrap();
    let me_s = t0.elapsed().as_secs_f64();
    assert!(me.error.is_none(), "{}: {:?}", run.id, me.error);
    assert!(me.analytic_jacobian);
    let t0 = Instant::now();
    let (reference, _) = execute(run, gains, &EngineOptions::default());
    let ref_s = t0.elapsed().as_secs_f64();
    assert!(reference.error.is_none());
    let d = max_dtheta(&me.traj, &reference);
    let (m, r) = (me.stats, reference.stats);
    println!(
        "{}: max |dTheta| {d:.2e} rad; fmu-me {me_s:.3} s ({:.3} s in FMI calls), {} steps ({} rejected), {} rhs, {} \
         jac, {} LU, {} refused trial points, {} events; reference {ref_s:.3} s, {} steps ({} rejected), {} rhs, {} \
         jac, {} LU",
        run.id,
        me.fmu_time.as_secs_f64(),
        m.accepted,
        m.rejected,
        m.rhs_evals,
        m.jac_evals,
        m.lu_decomps,
        me.refused,
        me.events,
        r.accepted,
        r.rejected,
        r.rhs_evals,
        r.jac_evals,
        r.lu_decomps
    );
    (d, me.traj.rows.last().unwrap()[1])
}

#[test]
fn stiff_corner_paper_kappa_agrees_with_the_reference_engine() {
    let gains = Gains::case_study(Variant::Paper);
    let (d, theta_end) = compare(&stiff_corner(), &gains);
    assert!(d <= 1e-8, "max |dTheta| = {d:e} rad");
    assert!(theta_end.abs() < 1e-9, "|Theta(60 s)| = {theta_end:e} rad");
}

#[test]
fn i3_samples_paper_kappa_agree_with_the_reference_engine() {
    let gains = Gains::case_study(Variant::Paper);
    let runs = Figure::Fig6.runs(20, 1);
    assert_eq!(runs.len(), 20);
    let worst = runs.iter().map(|r| compare(r, &gains).0).fold(0.0, f64::max);
    println!("I3 (fig6, 20 samples, seed 1): worst max |dTheta| {worst:.2e} rad");
    assert!(worst <= 1e-8, "worst max |dTheta| = {worst:e} rad");
}

/// Central differences of the stacked right-hand side (through the FMUs) against the Jacobian
/// from directional derivatives, and that against the reference's analytic closed-loop Jacobian.
/// Steps: U, W 1e-6 relative (they do not reach y); Q, Θ, Δ move y (Eq 55) by 1e-5 of |y|, at
/// points where y is resolved (see fmu-tests/tests/fmu_suites/model_exchange.rs).
#[test]
fn jacobian_from_directional_derivatives_matches_central_differences() {
    let gains = Gains::case_study(Variant::Paper);
    let law = gains.backstepping_law();
    let corner = stiff_corner();
    let fig7 = Figure::Fig7.runs(1, 1).remove(0);
    let program = fig7.command;
    // (run, t, [U, W, Q, Θ], Δ − v* scaled by β* (= y), or NaN for Δ = 0)
    let cases: Vec<(&Run, f64, [f64; 4], f64)> = vec![
        (&corner, 0.0, [0.0, 0.0, 0.1, PI], f64::NAN),
        (&corner, 3.0, [310.0, -4.0, 0.0, 0.0], 1e-9),
        (&corner, 7.0, [700.0, 12.0, 0.02, 0.5], 1e-3),
        (&fig7, 100.0, [1500.0, 30.0, -0.05, program.theta_c(100.0) + 0.3], -2e-6),
    ];
    let mut checked = 0;
    for (run, t, [u, w, q, theta], y_target) in cases {
        let l = me_master::load(fmu_dir(), run, &gains, &MeOptions::default()).unwrap();
        let sys = Coupled::new(&l.plant, &l.autopilot, run.command).unwrap();
        let (e, b) = (theta - run.command.theta_c(t), 1.0 + (theta - run.command.theta_c(t)).powi(2) + q * q);
        let delta = if y_target.is_nan() { 0.0 } else { law.v_star(e, q) + y_target / (b * b) };
        let x = [u, w, q, theta, delta];
        let (y, gy) = law.y_and_gradient(e, q, delta);
        let n = sys.dim();
        let mut jac = DMatrix::zeros(n, n);
        assert!(sys.jacobian(t, &x, &mut jac));
        // The reference's analytic Jacobian of the same closed loop (independent code).
        let ap = gains.autopilot(AutopilotKind::Backstepping);
        let lp = ClosedLoop { plant: run.plant, autopilot: ap.as_ref(), command: run.command };
        let mut jref = DMatrix::zeros(n, n);
        assert!(lp.jacobian(t, &x, &mut jref));
        let central = |j: usize, h: f64| {
            let (mut xp, mut xm) = (x, x);
            xp[j] += h;
            xm[j] -= h;
            let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
            sys.rhs(t, &xp, &mut fp);
            sys.rhs(t, &xm, &mut fm);
            (0..n).map(|i| (fp[i] - fm[i]) / (xp[j] - xm[j])).collect::<Vec<f64>>()
        };
        for j in 0..n {
            // The smooth rows (U, W, Q, Θ): a plain step; the actuator row (Δc = −κ(y)): a step
            // moving y by 1e-5 of |y| (Q, Θ, Δ; U and W do not reach y).
            let plain = central(j, 1e-6 * x[j].abs().max(1.0));
            let dy = match j {
                IQ => gy[1],
                ITHETA => gy[0],
                IDELTA => gy[2],
                _ => 0.0,
            };
            let fast = if dy == 0.0 { plain.clone() } else { central(j, 1e-5 * y.abs() / dy.abs()) };
            for i in 0..n {
                let fd = if i == IDELTA { fast[i] } else { plain[i] };
                let a = jac[(i, j)];
                let tol = 1e-6 * a.abs().max(1.0);
                assert!((fd - a).abs() <= tol, "{} t = {t}: J[{i},{j}] = {a:e} vs central difference {fd:e}", run.id);
                let r = jref[(i, j)];
                assert!((r - a).abs() <= 1e-12 * a.abs().max(1.0), "{}: J[{i},{j}] {a:e} vs reference {r:e}", run.id);
                checked += 1;
            }
        }
        assert_eq!(sys.refusals().0, 0);
        println!("{} t = {t}: y = {y:e}, largest |J| = {:e}", run.id, jac.amax());
    }
    assert_eq!(checked, 4 * 25);
}

#[test]
fn refused_trial_points_are_restored_and_counted() {
    // κ(y) overflows for |y| beyond about 1e21: lv_backstepping refuses the point (fmi2Error), the
    // right-hand side is NaN there, the FMUs are restored and evaluate the next point normally.
    let gains = Gains::case_study(Variant::Paper);
    let run = stiff_corner();
    let l = me_master::load(fmu_dir(), &run, &gains, &MeOptions::default()).unwrap();
    let sys = Coupled::new(&l.plant, &l.autopilot, run.command).unwrap();
    let mut dx = [0.0; 5];
    sys.rhs(0.0, &[0.0, 0.0, 0.1, PI, 1e30], &mut dx);
    assert!(dx.iter().all(|v| v.is_nan()), "{dx:?}");
    let (n, last) = sys.refusals();
    assert_eq!(n, 1);
    let last = last.unwrap();
    assert!(last.contains("lv_backstepping") && last.contains("not finite"), "{last}");
    // The next point is evaluated as if nothing happened: the reference's right-hand side.
    let x = [0.0, 0.0, 0.1, PI, 0.0];
    sys.rhs(0.0, &x, &mut dx);
    let ap = gains.autopilot(AutopilotKind::Backstepping);
    let lp = ClosedLoop { plant: run.plant, autopilot: ap.as_ref(), command: run.command };
    let mut dref = [0.0; 5];
    lp.rhs(0.0, &x, &mut dref);
    assert_eq!(dx, dref);
    assert!(dx[IDELTA] < -1e110, "dDelta/dt = {:e}", dx[IDELTA]);
    assert!(sys.fatal().is_none());
}

/// An autopilot with continuous states (the adaptive PD: 5, Jacobian from directional
/// derivatives) and one without directional derivatives (the PD: finite differences of the
/// stacked right-hand side), against the reference engine (its Dormand–Prince, same tolerances),
/// on the first 100 s of Fig 8.
#[test]
fn pd_and_adaptive_pd_through_model_exchange_agree_with_the_reference_engine() {
    let gains = Gains::case_study(Variant::Paper);
    for (kind, analytic) in [(AutopilotKind::AdaptivePd, true), (AutopilotKind::Pd, false)] {
        let mut run = Figure::Fig8.runs(1, 1).into_iter().find(|r| r.autopilot == kind).unwrap();
        run.t_end = 100.0;
        let me = me_master::simulate(fmu_dir(), &run, &gains, &MeOptions::default()).unwrap();
        assert!(me.error.is_none(), "{}: {:?}", run.id, me.error);
        assert_eq!(me.analytic_jacobian, analytic);
        let (reference, _) = execute(&run, &gains, &EngineOptions::default());
        let d = max_dtheta(&me.traj, &reference);
        println!("{} ({}): max |dTheta| {d:.2e} rad, {} steps", run.id, kind.name(), me.stats.accepted);
        assert!(d <= 1e-8, "{}: max |dTheta| = {d:e} rad", run.id);
    }
}

/// `lvfmu case-study --engine fmu-me` end to end (2 samples per set): the `model_exchange`
/// section of report.json beside the co-simulation, its report.md section and CSVs.
#[test]
fn case_study_fmu_me_end_to_end() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("me-case-study");
    let _ = std::fs::remove_dir_all(&out);
    let o = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["case-study", "--engine", "fmu-me", "--samples", "2", "--no-build", "--fmu-dir"])
        .arg(fmu_dir())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("through the Model Exchange FMUs (paper κ)"), "{stderr}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(v["meta"]["engine"], "fmu-me");
    let me = &v["model_exchange"];
    assert_eq!(me["engine"], "fmu-me");
    for (fig, runs) in [("fig6", 2), ("fig7", 2), ("fig10", 1)] {
        let f = &me["figures"][fig];
        assert_eq!(f["runs"], runs, "{fig}: {f}");
        let d = f["max_abs_dtheta_rad"].as_f64().unwrap();
        assert!(d <= 1e-8, "{fig}: max |dTheta| = {d:e} rad");
        assert_eq!(f["claim_holds"], f["reference_claim_holds"], "{fig}");
        assert!(f["steps"].as_u64().unwrap() > 1000 && f["wall_s"].is_number(), "{fig}: {f}");
        // The co-simulation's own sections are still there, beside it.
        assert!(v[fig].is_object() && v["reference_continuous"][fig].is_object(), "{fig}");
    }
    assert!(me["figures"].get("fig3").is_none(), "only Figs 6, 7, 10 run through the ME FMUs");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("FMU co-simulation") && md.contains("separate Model Exchange FMUs (`--engine fmu-me`)"),
        "{md}"
    );
    for id in ["fig6-s00", "fig7-s01", "fig10-backstepping"] {
        assert!(out.join("csv").join("model-exchange").join(format!("{id}.csv")).is_file(), "{id}");
    }
}

#[test]
fn fmi3_model_exchange_gives_the_fmi2_numbers_bit_for_bit() {
    // The FMI 3.0 FMUs of the same `lvfmu build` (both versions by default): `<dir>3`.
    let dir3 = fmu3_dir();
    let gains = Gains::case_study(Variant::Paper);
    let opts = MeOptions::default();
    let mut runs = vec![stiff_corner()];
    // PD (finite-difference Jacobian) and the adaptive PD (directional derivatives), 100 s of Fig 8.
    runs.extend(Figure::Fig8.runs(1, 1).into_iter().map(|mut r| {
        r.t_end = 100.0;
        r
    }));
    for run in &runs {
        let a = me_master::simulate(fmu_dir(), run, &gains, &opts).unwrap();
        let b = me_master::simulate(dir3, run, &gains, &opts).unwrap();
        assert!(a.error.is_none() && b.error.is_none(), "{}: {:?} {:?}", run.id, a.error, b.error);
        assert_eq!(a.analytic_jacobian, b.analytic_jacobian, "{}", run.id);
        assert_eq!((a.stats.accepted, a.stats.rhs_evals), (b.stats.accepted, b.stats.rhs_evals), "{}", run.id);
        assert_eq!(a.traj.rows.len(), b.traj.rows.len(), "{}", run.id);
        for (x, y) in a.traj.rows.iter().zip(&b.traj.rows) {
            let (xb, yb): (Vec<u64>, Vec<u64>) =
                (x.iter().map(|v| v.to_bits()).collect(), y.iter().map(|v| v.to_bits()).collect());
            assert_eq!(xb, yb, "{}: FMI 3.0 row {:?} vs FMI 2.0 {:?}", run.id, y, x);
        }
        println!(
            "{}: FMI 3.0 = FMI 2.0 bit for bit over {} rows, {} Radau steps",
            run.id,
            a.traj.rows.len(),
            a.stats.accepted
        );
    }
}
