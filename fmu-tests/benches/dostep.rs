//! Per-FMU `fmi2DoStep` cost (a benchmark: prints figures, asserts nothing). Each registered
//! autopilot runs in a Gauss-Seidel closed loop with the plant through lv-fmi2's glue functions
//! in-process (the same code the exported C symbols call), h = 10 ms over the 575 s pitch
//! program; the time of every doStep call is accumulated per FMU. An autopilot that reads the
//! actuator (an input `delta`) runs with τa = 2.5 s, the others with τa = 0 and 0.3 s.
//! `cargo bench -p lv-fmu-tests --bench dostep`.

use std::time::{Duration, Instant};

use lv_fmi2::Model;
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

/// One autopilot FMU with the plant, at the actuator lags above.
fn bench<A: Model>(fmu: &lv_fmus::Fmu) {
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
