//! Issue 5, item 5b: the packaged FMU binaries are thread-safe per instance. Each binary is
//! loaded once (libloading, as a host does); 8 threads each run their own plant + autopilot
//! closed loop (60 s at 10 ms, 6000 steps, through the exported fmi2* symbols); every thread's
//! trajectory is bit-identical to a sequential run of the same loop.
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
