//! Issue 5, item 5b: the packaged FMU binaries are thread-safe per instance. Each binary is
//! loaded once (libloading, as a host does); 8 threads each run their own plant + autopilot
//! closed loop (60 s at 10 ms, 6000 steps, through the exported fmi2* symbols); every thread's
//! trajectory is bit-identical to a sequential run of the same loop. A closed-loop FMU
//! (`lv_pitch_loop`) runs alone in each thread, the same way.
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
