//! Issue 5, item 5b: the packaged FMU binaries are thread-safe per instance. Each binary is
//! loaded once (libloading, as a host does); 8 threads each run their own plant + autopilot
//! closed loop (60 s at 10 ms, 6000 steps, through the exported fmi2* symbols); every thread's
//! trajectory is bit-identical to a sequential run of the same loop. A closed-loop FMU
//! (`lv_pitch_loop`) runs alone in each thread, the same way. The FMI 3.0 binaries likewise (CS
//! closed loops and ME instances, through the exported fmi3* symbols).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_fmu_tests::so::*;
use lv_fmus::{Role, FMUS};

#[test]
fn eight_threads_bit_identical_to_sequential() {
    let dir = so_dir(&FMUS.iter().map(|f| f.package).collect::<Vec<_>>());
    let load = |role: fn(Role) -> bool| -> Vec<Lib> {
        FMUS.iter().filter(|f| role(f.role)).map(|f| Lib::load(&dir, f.id, (f.model_info)())).collect()
    };
    let plant = &load(|r| r == Role::Plant)[0];
    let autopilots = load(|r| matches!(r, Role::Autopilot(_)));
    // Thread k: autopilot k % n in registry order (pd, backstepping, adaptive PD), command
    // 0.1 + 0.05 k rad.
    let job = |k: usize| closed_loop(plant, &autopilots[k % autopilots.len()], 0.1 + 0.05 * k as f64, 6000, 0.01);
    let t0 = std::time::Instant::now();
    let sequential: Vec<_> = (0..8).map(job).collect();
    let t_seq = t0.elapsed();
    let t0 = std::time::Instant::now();
    let threaded: Vec<_> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..8).map(|k| s.spawn(move || job(k))).collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let t_par = t0.elapsed();
    for (k, (a, b)) in sequential.iter().zip(&threaded).enumerate() {
        assert_eq!(a.len(), 6000);
        assert!(a == b, "thread {k}: trajectory differs from the sequential run");
        let theta = f64::from_bits(a[5999][0]);
        assert!(theta.is_finite(), "thread {k}: theta = {theta}");
    }
    println!(
        "8 closed loops x 6000 steps: sequential {:.2} s, 8 threads {:.2} s, bit-identical",
        t_seq.as_secs_f64(),
        t_par.as_secs_f64()
    );
}

/// Each closed-loop FMU of the registry: 8 threads, each its own instance (60 s at 10 ms from
/// Θ0 = −1 + 0.25 k rad to the command 0.1 rad), bit-identical to the sequential runs.
#[test]
fn closed_loop_fmus_in_eight_threads_bit_identical_to_sequential() {
    let dir = so_dir(&FMUS.iter().map(|f| f.package).collect::<Vec<_>>());
    let libs: Vec<Lib> =
        FMUS.iter().filter(|f| f.role == Role::ClosedLoop).map(|f| Lib::load(&dir, f.id, (f.model_info)())).collect();
    assert!(!libs.is_empty(), "no closed-loop FMU in the registry");
    for lib in &libs {
        let job = |k: usize| {
            let f = lib.instantiate("loop");
            f.set("theta0", -1.0 + 0.25 * k as f64);
            f.init(0.0, Some(61.0));
            f.set("theta_c", 0.1);
            (0..6000)
                .map(|j| {
                    assert_eq!(f.step(j as f64 * 0.01, 0.01), OK, "{} step {j}", lib.info.model_identifier);
                    [f.get("theta"), f.get("q"), f.get("delta")].map(f64::to_bits)
                })
                .collect::<Vec<_>>()
        };
        let sequential: Vec<_> = (0..8).map(job).collect();
        let threaded: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..8).map(|k| s.spawn(move || job(k))).collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, (a, b)) in sequential.iter().zip(&threaded).enumerate() {
            assert!(a == b, "{} thread {k}: trajectory differs from the sequential run", lib.info.model_identifier);
            let err = f64::from_bits(a[5999][0]) - 0.1;
            assert!(err.abs() < 1e-6, "{} thread {k}: theta - theta_c = {err}", lib.info.model_identifier);
        }
        println!("{}: 8 threads x 6000 steps, bit-identical to the sequential runs", lib.info.model_identifier);
    }
}

/// The packaged FMI 3.0 binaries (target/fmu-build/fmi3, `LV_FMU3_BINARY_DIR` overrides),
/// through their exported fmi3* symbols: 8 threads, each its own plant + autopilot closed loop
/// (Co-Simulation, 20 s at 10 ms) or, for a closed-loop FMU, its own instance; and 8 threads of
/// Model Exchange instances of every FMU (explicit Euler through the ME functions); every result
/// bit-identical to the same job run serially.
#[test]
fn fmi3_binaries_in_eight_threads_bit_identical_to_sequential() {
    use lv_fmu_tests::calls3::*;
    let libs: Vec<(lv_fmus::Role, Lib3)> = FMUS
        .iter()
        .filter_map(|f| fmu3_binary(f.id).map(|p| (f.role, Lib3::open(&p, (f.model_info)()).unwrap())))
        .collect();
    if libs.len() < FMUS.len() {
        println!("SKIPPED: FMI 3.0 binaries not found in {} (run `lvfmu build`)", fmi3_dir().display());
        return;
    }
    let plant = &libs.iter().find(|(r, _)| *r == Role::Plant).unwrap().1;
    let aps: Vec<&Lib3> = libs.iter().filter(|(r, _)| matches!(r, Role::Autopilot(_))).map(|(_, l)| l).collect();
    let loops: Vec<&Lib3> = libs.iter().filter(|(r, _)| *r == Role::ClosedLoop).map(|(_, l)| l).collect();
    let cs_job = |k: usize| -> Vec<u64> {
        let mut out = vec![];
        if k % 4 == 3 && !loops.is_empty() {
            let f = Inst3::new(loops[k % loops.len()], Kind::Cs);
            assert_eq!(f.set("theta0", -1.0 + 0.25 * k as f64), lv_fmi3::types::fmi3Status::fmi3OK);
            f.init_stop(Some(21.0));
            for j in 0..2000 {
                assert_eq!(f.step(j as f64 * 0.01, 0.01).0, lv_fmi3::types::fmi3Status::fmi3OK);
                out.push(f.get("theta").1.to_bits());
            }
            return out;
        }
        let (p, a) = (Inst3::new(plant, Kind::Cs), Inst3::new(aps[k % aps.len()], Kind::CsEvents));
        p.init_stop(Some(21.0));
        a.init_stop(Some(21.0));
        for j in 0..2000 {
            let t = j as f64 * 0.01;
            a.set("theta", p.get("theta").1);
            a.set("q", p.get("q").1);
            a.set("theta_c", 0.1 + 0.05 * k as f64);
            p.set("delta_c", a.get("delta_c").1);
            assert_eq!(p.step(t, 0.01).0, lv_fmi3::types::fmi3Status::fmi3OK, "{}", p.last_error());
            assert_eq!(a.step(t, 0.01).0, lv_fmi3::types::fmi3Status::fmi3OK, "{}", a.last_error());
            out.extend([p.get("theta").1, p.get("q").1, p.get("delta").1].map(f64::to_bits));
        }
        out
    };
    let me_job = |k: usize| -> Vec<u64> {
        let (role, lib) = &libs[k % libs.len()];
        let f = Inst3::new(lib, Kind::Me);
        f.init_stop(Some(10.0));
        for (name, x) in lv_fmu_tests::plausible_inputs(lib.info()) {
            f.set(name, x);
        }
        let h = if *role == Role::ClosedLoop { 1e-12 } else { 0.01 };
        let mut out = f.me_euler(0.0, 300, h);
        out.extend(f.all_reals().unwrap()); // every Float64 after the run (also for 0 states)
        out
    };
    for (name, job) in [("CS closed loops", &cs_job as &(dyn Fn(usize) -> Vec<u64> + Sync)), ("ME Euler", &me_job)] {
        let sequential: Vec<_> = (0..8).map(job).collect();
        let threaded: Vec<_> = std::thread::scope(|s| {
            let hs: Vec<_> = (0..8).map(|k| s.spawn(move || job(k))).collect();
            hs.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, (a, b)) in sequential.iter().zip(&threaded).enumerate() {
            assert!(!a.is_empty() && a == b, "FMI 3.0 {name}, thread {k}: differs from the sequential run");
            assert!(a.iter().all(|x| f64::from_bits(*x).is_finite()), "FMI 3.0 {name}, thread {k}: non-finite");
        }
        println!("FMI 3.0 {name}: 8 threads through {}, bit-identical to the sequential runs", fmi3_dir().display());
    }
}
