//! Per-FMU `fmi2DoStep` cost (a benchmark: prints figures, asserts nothing). Each registered
//! autopilot runs in a Gauss-Seidel closed loop with the plant through lv-fmi2's glue functions
//! in-process (the same code the exported C symbols call), h = 10 ms over the 575 s pitch
//! program; the time of every doStep call is accumulated per FMU. An autopilot that reads the
//! actuator (an input `delta`) runs with τa = 2.5 s, the others with τa = 0 and 0.3 s. A
//! closed-loop FMU runs alone (the stiff corner, 60 s).
//! `cargo bench -p lv-fmu-tests --bench dostep`.

use std::time::{Duration, Instant};

use lv_fmu_core::Model;
use lv_fmu_tests::glue::Fmu;
use lv_fmus::lv_plant::PlantFmu;
use lv_fmus::{for_each_fmu, Role};
use lv_reference::guidance::PitchProgram;

struct Cost {
    plant: Duration,
    autopilot: Duration,
    exchange: Duration,
    steps: usize,
}

fn closed_loop<A: Model>(tau_a: f64, has_delta: bool) -> Cost {
    let plant = Fmu::<PlantFmu>::new();
    let ap = Fmu::<A>::new();
    let t_end = 575.0;
    plant.set_ok("tau_a", tau_a);
    plant.init(0.0, Some(t_end));
    ap.init(0.0, Some(t_end));
    let prog = PitchProgram::default();
    let h = 0.01;
    let n = (t_end / h).round() as usize;
    let mut cost = Cost { plant: Duration::ZERO, autopilot: Duration::ZERO, exchange: Duration::ZERO, steps: n };
    for k in 0..n {
        let t = k as f64 * h;
        let t0 = Instant::now();
        ap.set_ok("theta", plant.real("theta"));
        ap.set_ok("q", plant.real("q"));
        if has_delta {
            ap.set_ok("delta", plant.real("delta"));
        }
        ap.set_ok("theta_c", prog.theta_c(t));
        plant.set_ok("delta_c", ap.real("delta_c"));
        let t1 = Instant::now();
        plant.step(t, h);
        let t2 = Instant::now();
        ap.step(t, h);
        let t3 = Instant::now();
        cost.exchange += t1 - t0;
        cost.plant += t2 - t1;
        cost.autopilot += t3 - t2;
    }
    cost
}

fn report(name: &str, c: &Cost) {
    let per = |d: Duration| d.as_secs_f64() * 1e6 / c.steps as f64;
    println!(
        "{name:<36} {:>7} steps: plant doStep {:6.2} us, autopilot doStep {:6.2} us, get/set exchange {:5.2} us per step; \
         575 s at h = 10 ms in {:.3} s",
        c.steps,
        per(c.plant),
        per(c.autopilot),
        per(c.exchange),
        (c.plant + c.autopilot + c.exchange).as_secs_f64()
    );
}

/// One autopilot FMU with the plant, at the actuator lags above; a closed-loop FMU alone on
/// the stiff corner (Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13, τa = 2.75 s, 60 s at 10 ms).
fn bench<A: Model>(fmu: &lv_fmus::Fmu) {
    if fmu.role == Role::ClosedLoop {
        let f = Fmu::<A>::new();
        let g = 1.13;
        for (n, x) in [("lc0", 1.0), ("lc_rate", 0.0), ("I0", 11500.0 / g), ("I_rate", 0.0), ("m_rate", 0.0)] {
            f.set_ok(n, x);
        }
        f.set_ok("tau_a", 2.75);
        f.set_ok("theta0", std::f64::consts::PI);
        f.set_ok("q0", 0.1);
        f.init(0.0, Some(60.0));
        let (h, n) = (0.01, 6000);
        let t0 = Instant::now();
        for k in 0..n {
            f.step(k as f64 * h, h);
        }
        let d = t0.elapsed();
        println!(
            "{:<36} {n:>7} steps: doStep {:6.2} us per step (Radau IIA inside); 60 s of the stiff corner in {:.3} s, \
             theta(60 s) = {:.2e}",
            fmu.id,
            d.as_secs_f64() * 1e6 / n as f64,
            d.as_secs_f64(),
            f.real("theta")
        );
        return;
    }
    if !matches!(fmu.role, Role::Autopilot(_)) {
        return;
    }
    let has_delta = A::info().var_by_name("delta").is_some();
    let taus: &[f64] = if has_delta { &[2.5] } else { &[0.0, 0.3] };
    for &tau in taus {
        report(&format!("plant (tau_a {tau}) + {}", fmu.id), &closed_loop::<A>(tau, has_delta));
    }
}

fn main() {
    for_each_fmu!(bench);
}
