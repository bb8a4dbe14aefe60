//! The co-simulation master (`tools/cosim/src/master/`) on the packaged FMUs: closed loops against
//! the reference engine's sampled loop, variable communication steps, FMU errors carrying the
//! FMU's log, and `lvfmu case-study` end to end.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::{fmu3_dir, fmu_dir};

use lv_cosim::master;

use lv_reference::case_study::{execute, EngineOptions, GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::scenario::{self, Run};
use lv_reference::sim::{summarize, Trajectory};
use master::{MasterOptions, StepPolicy};
use std::path::{Path, PathBuf};
use std::process::Command as Process;

fn max_dtheta_deg(a: &Trajectory, b: &Trajectory) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    a.rows
        .iter()
        .zip(&b.rows)
        .map(|(x, y)| {
            assert!((x[0] - y[0]).abs() < 1e-9, "time grids differ: {} vs {}", x[0], y[0]);
            (x[1] - y[1]).abs()
        })
        .fold(0.0, f64::max)
        .to_degrees()
}

fn fixed(h: f64, out: f64) -> MasterOptions {
    MasterOptions { steps: StepPolicy::Fixed(h), output_step: out, gain_set: GainSet::Sampled }
}

fn run_of(fig: &str, i: usize) -> Run {
    scenario::runs(fig, 20, 1).unwrap().remove(i)
}

#[test]
fn connections_are_by_name() {
    let (p, a) = master::fmu_paths(fmu_dir(), scenario::AutopilotKind::Backstepping).unwrap();
    let run = run_of("fig7", 0);
    let gains = Gains::case_study(Variant::Paper);
    let m = master::Master::new(&p, &a, &run, &gains, &fixed(0.01, 0.01)).unwrap();
    let names: Vec<String> = m.connections.iter().map(|c| format!("{:?}->{}", c.from, c.to)).collect();
    assert_eq!(names, ["Plant(\"theta\")->theta", "Plant(\"q\")->q", "Plant(\"delta\")->delta", "Guidance->theta_c"]);
    assert_eq!(m.feedback, ("delta_c".to_string(), "delta_c".to_string()));
    let (p, a) = master::fmu_paths(fmu_dir(), scenario::AutopilotKind::Pd).unwrap();
    let m = master::Master::new(&p, &a, &run_of("fig4", 0), &gains, &fixed(0.01, 0.01)).unwrap();
    assert!(!m.connections.iter().any(|c| c.to == "delta"), "PD has no input delta");
}

#[test]
fn pd_fig4_closed_loop_matches_the_reference_sampled_loop() {
    let run = run_of("fig4", 0);
    let gains = Gains::case_study(Variant::Paper);
    let h = 0.01;
    let t0 = std::time::Instant::now();
    let r = master::simulate(fmu_dir(), &run, &gains, &fixed(h, h)).unwrap();
    let wall = t0.elapsed();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.steps, 57_500);
    let opts = EngineOptions { dt_out: h, sampled: Some(h), gain_set: GainSet::Sampled, ..EngineOptions::default() };
    let (reference, _) = execute(&run, &gains, &opts);
    let d = max_dtheta_deg(&r.traj, &reference);
    let s = summarize(&r.traj);
    eprintln!(
        "master pd fig4 s00, h = {h} s, 575 s: max |dTheta| FMU vs reference sampled = {d:.3e} deg; converged {}; {:.2?} ({:.2?} in FMU calls)",
        s.converged, wall, r.fmu_time
    );
    assert!(s.converged, "{s:?}");
    // Same code, same communication times: bit for bit (a tolerance of 1e-12 deg leaves room only
    // for last-bit effects of a future refactoring).
    assert!(d <= 1e-12, "max |dTheta| = {d} deg");
}

#[test]
fn adaptive_pd_fig8_matches_the_reference_sampled_loop() {
    let run = run_of("fig8", 1);
    let gains = Gains::case_study(Variant::Paper);
    let h = 0.01;
    let r = master::simulate(fmu_dir(), &run, &gains, &fixed(h, 0.05)).unwrap();
    assert!(r.error.is_none(), "{:?}", r.error);
    let opts = EngineOptions { dt_out: 0.05, sampled: Some(h), gain_set: GainSet::Sampled, ..EngineOptions::default() };
    let (reference, _) = execute(&run, &gains, &opts);
    let d = max_dtheta_deg(&r.traj, &reference);
    eprintln!("master adaptive PD fig8, h = {h} s: max |dTheta| = {d:.3e} deg");
    assert!(d <= 1e-12, "max |dTheta| = {d} deg");
}

#[test]
fn variable_communication_steps_work_and_converge() {
    let gains = Gains::case_study(Variant::Paper);
    // PD, pitch program: 1 ms during the capture, then 10 ms, then 25 ms.
    let run = run_of("fig4", 0);
    let sched = StepPolicy::parse_schedule("0:0.001,5:0.01,60:0.025").unwrap();
    let opts = MasterOptions { steps: sched, output_step: 0.05, gain_set: GainSet::Sampled };
    let v = master::simulate(fmu_dir(), &run, &gains, &opts).unwrap();
    assert!(v.error.is_none(), "{:?}", v.error);
    assert_eq!(v.steps, 5000 + 5500 + 20_600);
    // Every output point is a communication point, and recorded.
    assert_eq!(v.traj.rows.len(), 11_501);
    for (j, r) in v.traj.rows.iter().enumerate() {
        assert!((r[0] - j as f64 * 0.05).abs() < 1e-9, "row {j} at t = {}", r[0]);
    }
    let s = summarize(&v.traj);
    assert!(s.converged, "{s:?}");
    // Same loop with a fixed 1 ms step: the variable-step run converges towards it.
    let f = master::simulate(fmu_dir(), &run, &gains, &fixed(0.001, 0.05)).unwrap();
    let d = max_dtheta_deg(&v.traj, &f.traj);
    eprintln!("variable steps (1/10/25 ms), pd fig4 s00: {} steps, max |dTheta| vs fixed 1 ms = {d:.3e} deg", v.steps);
    assert!(d < 0.5, "max |dTheta| = {d} deg");

    // Backstepping (sampled gain set), constant G: 1 ms then 5 ms then 10 ms.
    let run = run_of("fig6", 0);
    let sched = StepPolicy::parse_schedule("0:0.001,2:0.005,10:0.01").unwrap();
    let opts = MasterOptions { steps: sched, output_step: 0.05, gain_set: GainSet::Sampled };
    let v = master::simulate(fmu_dir(), &run, &gains, &opts).unwrap();
    assert!(v.error.is_none(), "{:?}", v.error);
    let s = summarize(&v.traj);
    eprintln!(
        "variable steps, backstepping fig6 s00: {} steps, converged {}, tracking error {:.2e} deg",
        v.steps,
        s.converged,
        s.tracking_error.to_degrees()
    );
    assert!(s.converged, "{s:?}");
}

#[test]
fn output_points_off_the_step_grid_never_lengthen_a_step() {
    // h = 0.02 s, output every 0.05 s over 1 s: the communication points are the union of both
    // grids, 50 + 20 - 10 common points = 60 steps, none longer than h.
    let mut run = run_of("fig7", 0);
    run.t_end = 1.0;
    let gains = Gains::case_study(Variant::Paper);
    let r = master::simulate(fmu_dir(), &run, &gains, &fixed(0.02, 0.05)).unwrap();
    assert!(r.error.is_none(), "{:?}", r.error);
    assert_eq!(r.steps, 60);
    assert_eq!(r.traj.rows.len(), 21);
}

#[test]
fn a_refused_parameter_carries_the_fmu_message() {
    let mut run = run_of("fig4", 0);
    run.plant.tau_a = -1.0;
    let gains = Gains::case_study(Variant::Paper);
    let e = master::simulate(fmu_dir(), &run, &gains, &fixed(0.01, 0.01)).err().expect("tau_a = -1 must be refused");
    let e = format!("{e:#}");
    eprintln!("{e}");
    assert!(e.contains(lv_fmus::plant().id) && e.contains("tau_a") && e.contains("FMU log"), "{e}");
}

#[test]
fn missing_fmus_say_run_lvfmu_build() {
    let e = master::fmu_paths(Path::new("/nonexistent"), scenario::AutopilotKind::Pd).unwrap_err().to_string();
    assert!(e.contains("lvfmu build"), "{e}");
}

#[test]
fn lvfmu_simulate_engine_fmu_writes_an_fmpy_csv() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("master-sim.csv");
    let o = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args([
            "simulate",
            "--engine",
            "fmu",
            "--scenario",
            "fig7",
            "--step",
            "0.01",
            "--output-step",
            "0.5",
            "--fmu-dir",
        ])
        .arg(fmu_dir())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(lv_reference::sim::COLUMNS.join(",").as_str()));
    assert_eq!(lines.count(), 1151);
    assert!(String::from_utf8_lossy(&o.stderr).contains("converged = true"));
}

/// `lvfmu simulate` of fig6 with `extra` (10 ms, rows every step), the CSV's text.
fn simulate_fig6(name: &str, extra: &[&str]) -> String {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("master-sim-{name}.csv"));
    let o = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["simulate", "--scenario", "fig6", "--step", "0.01", "--output-step", "0.01", "--fmu-dir"])
        .arg(fmu_dir())
        .arg("--out")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(o.status.success(), "{extra:?}: {}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(&out).unwrap()
}

/// Without --gain-set, a sampled loop of lv_backstepping flies what the FMU flies as dropped in:
/// the braking set (gain_set 3) — through the FMUs and in the reference's sampled loop alike.
#[test]
fn simulate_flies_the_backstepping_fmu_default_gain_set() {
    let fmu = simulate_fig6("fmu-default", &["--engine", "fmu"]);
    assert_eq!(fmu, simulate_fig6("fmu-braking", &["--engine", "fmu", "--gain-set", "braking"]));
    assert_ne!(fmu, simulate_fig6("fmu-sampled", &["--engine", "fmu", "--gain-set", "sampled"]));
    let reference = simulate_fig6("ref-default", &["--engine", "reference", "--sampled"]);
    assert_eq!(
        reference,
        simulate_fig6("ref-braking", &["--engine", "reference", "--sampled", "--gain-set", "braking"])
    );
    // The FMU and the reference's sampled loop fly the same law: Θ equal to 1e-9 rad.
    let theta = |t: &str| -> Vec<f64> {
        t.lines().skip(1).map(|l| l.split(',').nth(1).unwrap().parse::<f64>().unwrap()).collect()
    };
    let (a, b) = (theta(&fmu), theta(&reference));
    assert_eq!(a.len(), b.len());
    let d = a.iter().zip(&b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(d < 1e-9, "max |dTheta| FMU vs reference, default gain set: {d} rad");
}

#[test]
fn case_study_end_to_end() {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("master-case-study");
    let _ = std::fs::remove_dir_all(&out);
    let o = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
        .args(["case-study", "--samples", "2", "--no-build", "--fmu-dir"])
        .arg(fmu_dir())
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    assert!(stderr.contains("[1/") && stderr.contains("inside FMU calls"), "no progress/timing on stderr:\n{stderr}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    for fig in scenario::FIGURES {
        assert!(v.get(fig).is_some(), "report.json lacks {fig}");
        assert!(out.join("figures").join(format!("{fig}.png")).is_file(), "{fig}.png");
    }
    for fig in ["fig3", "fig4", "fig5", "fig6", "fig7"] {
        assert!(v[fig]["samples"].is_u64() && v[fig]["converged"].is_u64(), "{fig}: {}", v[fig]);
        assert!(v[fig]["max_abs_dtheta_deg"].is_number(), "{fig}");
        assert!(v["reference"][fig]["converged"].is_u64(), "reference {fig}");
    }
    for fig in ["fig6", "fig7"] {
        assert!(v[fig]["max_abs_delta_deg"].is_number(), "{fig}");
        assert!(v["reference_continuous"][fig]["max_abs_delta_deg"].is_number(), "{fig}");
    }
    for fig in ["fig8", "fig9"] {
        assert!(v[fig]["pd"].is_object() && v[fig]["adaptive_pd"].is_object(), "{fig}");
    }
    assert!(v["fig10"]["adaptive_pd"].is_object() && v["fig10"]["backstepping"].is_object());
    assert_eq!(v["fig3"]["samples"], 2);
    assert_eq!(v["meta"]["engine"], "fmu");
    assert!(v["meta"]["fmu_calls_s"].is_number() && v["meta"]["wall_s"].is_number());
    // The FMUs fly their default law on Figs 6, 7 (the braking set, gain_set 3), as the reference
    // sampled loop does.
    assert_eq!(v["meta"]["gain_set"], "braking (3)");
    assert_eq!(v["reference"]["gain_set"], "braking");
    // PD on fig3/fig4 and the braking set on fig6/fig7: FMU and reference sampled loop agree to
    // round-off.
    for fig in ["fig3", "fig4", "fig6", "fig7"] {
        let d = v[fig]["max_abs_dtheta_deg"].as_f64().unwrap();
        assert!(d < 1e-12, "{fig}: max |dTheta| = {d}");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("FMU co-simulation") && md.contains("Where they disagree"), "{md}");
    assert!(
        out.join("csv").join("fig4-s00.csv").is_file()
            && out.join("csv").join("reference").join("fig4-s00.csv").is_file()
    );
}

/// Every recorded value of two trajectories, bit for bit.
fn assert_bit_identical(what: &str, a: &master::CoSimResult, b: &master::CoSimResult) {
    assert!(a.error.is_none() && b.error.is_none(), "{what}: {:?} {:?}", a.error, b.error);
    assert_eq!(a.steps, b.steps, "{what}: communication steps");
    assert_eq!(a.traj.rows.len(), b.traj.rows.len(), "{what}: recorded rows");
    for (k, (x, y)) in a.traj.rows.iter().zip(&b.traj.rows).enumerate() {
        for c in 0..x.len() {
            assert_eq!(x[c].to_bits(), y[c].to_bits(), "{what}: row {k} column {c}: {} vs {}", x[c], y[c]);
        }
    }
}

#[test]
fn a_reused_master_gives_the_numbers_of_a_fresh_one() {
    let gains = Gains::case_study(Variant::Paper);
    let opts = fixed(0.01, 0.05);
    let (a, b, c) = (run_of("fig7", 0), run_of("fig7", 1), run_of("fig6", 3));
    let fresh_a = master::simulate(fmu_dir(), &a, &gains, &opts).unwrap();
    let fresh_b = master::simulate(fmu_dir(), &b, &gains, &opts).unwrap();
    let mut cache = master::MasterCache::new();
    // Another sample (another plant model and command) first, then b and a on the same instances.
    let reused_c = cache.simulate(fmu_dir(), &c, &gains, &opts, &[]).unwrap();
    assert!(reused_c.error.is_none() && reused_c.traj.rows.len() == 1201, "{:?}", reused_c.error);
    let reused_b = cache.simulate(fmu_dir(), &b, &gains, &opts, &[]).unwrap();
    let reused_a = cache.simulate(fmu_dir(), &a, &gains, &opts, &[]).unwrap();
    assert_eq!(cache.loads, 1, "the instances must be reused, not loaded again");
    assert_bit_identical("fig7-s00 fresh vs reused", &fresh_a, &reused_a);
    assert_bit_identical("fig7-s01 fresh vs reused", &fresh_b, &reused_b);
    assert!(fresh_a.traj.rows != fresh_b.traj.rows, "two samples must differ");
    // A refused parameter drops the master; the next run loads a new one and is again the fresh run.
    let mut bad = a.clone();
    bad.plant.tau_a = -1.0;
    assert!(cache.simulate(fmu_dir(), &bad, &gains, &opts, &[]).is_err());
    let again = cache.simulate(fmu_dir(), &a, &gains, &opts, &[]).unwrap();
    assert_eq!(cache.loads, 2);
    assert_bit_identical("fig7-s00 fresh vs after a refused run", &fresh_a, &again);
}

#[test]
fn gains_box_the_backstepping_fmu_designs_what_lv_reference_designs() {
    use lv_reference::design::{design_box, DesignBox};
    use lv_reference::params::Interval;
    let gains = Gains::case_study(Variant::Paper);
    let (p, a) = master::fmu_paths(fmu_dir(), scenario::AutopilotKind::Backstepping).unwrap();
    let fast = DesignBox { g: Interval::new(1.5, 3.5), tau_a: Interval::new(0.05, 0.15), ..DesignBox::case_study() };
    let mut m = master::Master::load(&p, &a).unwrap();
    for (bx, h) in [(fast, 0.02), (DesignBox::case_study(), 0.01), (fast, 0.005), (fast, 0.02)] {
        let d = design_box(&bx, h, Variant::Paper).unwrap();
        let mut run = run_of("fig7", 2);
        run.t_end = 0.1;
        // Output points on the step grid: every step is h (a longer one would re-design the set).
        // The FMU's default set (braking, gain_set 3), as `monte-carlo --gains box` flies it, and
        // the scheduled set (gain_set 2).
        for (set, designed) in [(GainSet::Braking, &d.braking), (GainSet::Scheduled, &d.scheduled)] {
            let opts = master::MasterOptions { gain_set: set, ..fixed(h, h) };
            m.initialize(&run, &gains, &opts, &master::backstepping_box_parameters(&bx)).unwrap();
            let r = m.run(run.t_end, &run.convergence, &opts);
            assert!(r.error.is_none(), "{:?}", r.error);
            let ap = &mut m.autopilot;
            let got = |ap: &mut master::Slave, n: &str| ap.get(n).unwrap();
            assert_eq!(ap.get_integer("gains").unwrap(), 0, "designed gains");
            assert_eq!(got(ap, "kp"), d.pd.kp, "{bx:?}: kp");
            assert_eq!(got(ap, "kd"), d.pd.kd, "{bx:?}: kd");
            for (i, k) in d.kappa.kappa.iter().enumerate() {
                assert_eq!(got(ap, &format!("kappa_{}", i + 1)), *k, "{bx:?}: kappa_{}", i + 1);
            }
            assert_eq!(got(ap, "kappa_sampled_1"), designed.kappa[0], "{bx:?}, h = {h}: kappa_sampled_1");
            assert_eq!(ap.get_integer("sampled_rule").unwrap(), set.fmu_gain_set());
            assert_eq!(got(ap, "h_design"), h);
            // Not the case study's flown gains (kp rounded to 0.43, the manual values the registry set).
            assert_ne!(got(ap, "kp"), gains.pd.kp);
            eprintln!(
            "box G [{}, {}], tau_a [{}, {}], h = {h}: FMU kp {:.6} kd {:.6} kappa_1 {:.4e} kappa_sampled_1 {:.6} = lv-reference's",
            bx.g.lo,
            bx.g.hi,
            bx.tau_a.lo,
            bx.tau_a.hi,
            d.pd.kp,
            d.pd.kd,
            d.kappa.kappa[0],
            designed.kappa[0]
        );
        }
    }
}

#[test]
fn fmi3_fmus_give_the_fmi2_numbers_bit_for_bit() {
    // Every autopilot and the guidance input (the pitch program), through fmi-rs's FMI 3.0
    // importer and its FMI 2.0 one: two C interfaces over one model.
    let gains = Gains::case_study(Variant::Paper);
    let opts = fixed(0.01, 0.05);
    for (fig, i) in [("fig4", 0), ("fig7", 1), ("fig6", 3), ("fig9", 0)] {
        for run in scenario::runs(fig, 20, 1).unwrap().into_iter().skip(i).take(if fig == "fig9" { 2 } else { 1 }) {
            let r2 = master::simulate(fmu_dir(), &run, &gains, &opts).unwrap();
            let r3 = master::simulate(fmu3_dir(), &run, &gains, &opts).unwrap();
            assert_bit_identical(&format!("{} FMI 3.0 vs FMI 2.0", run.id), &r2, &r3);
        }
    }
    // A reused FMI 3.0 master (fmi3Reset between samples) too.
    let mut cache = master::MasterCache::new();
    let (a, c) = (run_of("fig7", 0), run_of("fig6", 3));
    let fresh = master::simulate(fmu_dir(), &a, &gains, &opts).unwrap();
    cache.simulate(fmu3_dir(), &c, &gains, &opts, &[]).unwrap();
    let reused = cache.simulate(fmu3_dir(), &a, &gains, &opts, &[]).unwrap();
    assert_eq!(cache.loads, 1);
    assert_bit_identical("fig7-s00 FMI 2.0 fresh vs FMI 3.0 reused", &fresh, &reused);
}

#[test]
fn an_fmi3_error_carries_the_fmu_message() {
    let mut bad = run_of("fig7", 0);
    bad.plant.tau_a = -1.0;
    let e = master::simulate(fmu3_dir(), &bad, &Gains::case_study(Variant::Paper), &fixed(0.01, 0.05))
        .err()
        .map(|e| format!("{e:#}"))
        .unwrap_or_default();
    assert!(e.contains("fmi3SetFloat64") && e.contains("tau_a"), "{e}");
}

#[test]
fn case_study_through_fmi3_equals_fmi2() {
    let run = |v: &str, dir: &Path| {
        let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("master-case-study-fmi{v}"));
        let _ = std::fs::remove_dir_all(&out);
        let o = Process::new(env!("CARGO_BIN_EXE_lvfmu"))
            .args(["case-study", "--samples", "1", "--no-build", "--fmi-version", v, "--fmu-dir"])
            .arg(dir)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (a, b) = (run("2", fmu_dir()), run("3", fmu3_dir()));
    // Every CSV the same bytes; report.json the same but for the wall times.
    let mut n = 0;
    for sub in ["csv", "csv/reference"] {
        for e in std::fs::read_dir(a.join(sub)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "csv") {
                let name = p.file_name().unwrap();
                let other = b.join(sub).join(name);
                assert!(std::fs::read(&p).unwrap() == std::fs::read(&other).unwrap(), "{} differs", other.display());
                n += 1;
            }
        }
    }
    assert!(n > 20, "only {n} CSVs compared");
    // The messages of the runs that fail (Fig 10's adaptive PD diverges) name the version's
    // function and status (`fmi3SetFloat64 … fmi3Error`): compared in FMI 2.0's words.
    let strip = |p: &Path| {
        let text = std::fs::read_to_string(p)
            .unwrap()
            .replace("fmi3SetFloat64", "fmi2SetReal")
            .replace("fmi3Error", "fmi2Error");
        let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
        // The wall times (per run and in meta) are the only other difference.
        fn drop_walls(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    m.remove("meta");
                    m.remove("wall_s");
                    m.values_mut().for_each(drop_walls);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(drop_walls),
                _ => {}
            }
        }
        drop_walls(&mut v);
        v
    };
    let text3 = std::fs::read_to_string(b.join("report.json")).unwrap();
    assert!(text3.contains("fmi3SetFloat64") && !text3.contains("fmi2SetReal"), "the FMI 3.0 run's messages");
    assert_eq!(strip(&a.join("report.json")), strip(&b.join("report.json")));
}

/// `Master::late` hands the plant the previous communication point's Δc (the first point its
/// own); Gauss-Seidel this point's. Checked against the law itself on the recorded plant outputs:
/// lv_backstepping is memory-less, so its output at t_k is lv-reference's braking law of the
/// plant outputs of t_k (the registry's manual gains: the case study's braking set).
#[test]
fn late_hands_the_plant_the_previous_points_delta_c() {
    use lv_reference::sim::Column as C;
    let gains = Gains::case_study(Variant::Paper);
    let law = gains.backstepping_law_with(GainSet::Braking);
    let accel = gains.braking.brake.map_or(f64::NAN, |b| b.accel);
    let f = |r: &[f64; 11]| law.delta_c_braking(r[C::Theta] - r[C::ThetaC], r[C::Q], r[C::Delta], accel);
    let (p, a) = master::fmu_paths(fmu_dir(), scenario::AutopilotKind::Backstepping).unwrap();
    let mut run = run_of("fig7", 0);
    run.t_end = 3.0;
    // A small error: the law is off its limit, so Δc moves at every step.
    run.x0.theta = run.command.theta_c(0.0) + 0.02;
    run.x0.q = 0.01;
    let opts = MasterOptions { gain_set: GainSet::Braking, ..fixed(0.01, 0.01) };
    for late in [false, true] {
        let mut m = master::Master::load(&p, &a).unwrap();
        m.late = late;
        m.initialize(&run, &gains, &opts, &[]).unwrap();
        let r = m.run(run.t_end, &run.convergence, &opts);
        assert!(r.error.is_none(), "{:?}", r.error);
        let rows = &r.traj.rows;
        assert_eq!(rows.len(), 301);
        assert_eq!(rows[0][C::DeltaC].to_bits(), f(&rows[0]).to_bits(), "late = {late}: the first point");
        let mut moved = 0;
        for k in 1..rows.len() {
            let want = if late { f(&rows[k - 1]) } else { f(&rows[k]) };
            assert_eq!(rows[k][C::DeltaC].to_bits(), want.to_bits(), "late = {late}, row {k}");
            moved += usize::from(f(&rows[k]) != f(&rows[k - 1]));
        }
        assert!(moved > 250, "{moved}");
    }
}
