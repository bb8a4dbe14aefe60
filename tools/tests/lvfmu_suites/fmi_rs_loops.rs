//! Closed loops of the packaged FMUs driven through fmi-rs directly (not through lv-cosim's
//! master): plant + autopilot with Gauss-Seidel coupling compared with the reference crate's
//! sampled loop (`lv_reference::sim::simulate_sampled`), and the FMU state replayed in fresh
//! instances.
//!
//! Master (one communication step [t, t+h]): read the plant's outputs at t, set them (and
//! Θc(t)) as the autopilot's inputs, read its `delta_c`, step the autopilot, set `delta_c` on
//! the plant, step the plant. Value references are looked up by name in each FMU's
//! modelDescription.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use crate::common;
use common::{autopilot_id, fmu_dir, fmu_path, plant_id};

use lv_cosim::master;
use lv_reference::autopilot::Autopilot;
use lv_reference::case_study::{GainSet, Gains};
use lv_reference::design::backstepping::Variant;
use lv_reference::guidance::Command;
use lv_reference::integrate::{Dopri5, Tolerances};
use lv_reference::scenario::{self, AutopilotKind as Ap, Run};
use lv_reference::sim::{simulate_sampled, summarize, ClosedLoop, Convergence, Trajectory};
use std::cell::RefCell;

// ---------------------------------------------------------------------------------------------
// A slave with names
// ---------------------------------------------------------------------------------------------

/// The co-simulation master's slave ([`master::Slave`]) of one FMU, a failing call a test
/// failure (with the FMU's log).
struct Slave(RefCell<master::Slave>);

fn ok<T>(r: anyhow::Result<T>) -> T {
    r.unwrap_or_else(|e| panic!("{e:#}"))
}

impl Slave {
    /// Unpacks (its own temp directory) and instantiates a Co-Simulation instance.
    fn new(id: &str, instance: &str) -> Slave {
        Slave(RefCell::new(ok(master::Slave::load(&fmu_path(id), instance))))
    }

    fn set(&self, name: &str, x: f64) {
        ok(self.0.borrow_mut().set(name, x));
    }

    /// A parameter by name, Real or Integer after the modelDescription.
    fn set_param(&self, name: &str, x: f64) {
        ok(self.0.borrow_mut().set_param(name, x));
    }

    fn get(&self, name: &str) -> f64 {
        ok(self.0.borrow_mut().get(name))
    }

    fn init(&self, t_end: f64) {
        ok(self.0.borrow_mut().enter_init(t_end));
    }

    fn exit_init(&self) {
        ok(self.0.borrow_mut().exit_init());
    }

    fn step(&self, t: f64, h: f64) {
        ok(self.0.borrow_mut().do_step(t, h));
    }

    /// fmi2GetFMUstate + serialize, then free.
    fn save(&self) -> Vec<u8> {
        ok(self.0.borrow_mut().save_state())
    }

    /// deserialize + fmi2SetFMUstate, then free.
    fn restore(&self, bytes: &[u8]) {
        ok(self.0.borrow_mut().restore_state(bytes));
    }
}

// ---------------------------------------------------------------------------------------------
// The closed loop
// ---------------------------------------------------------------------------------------------

/// Whether the autopilot FMU of `kind` has an input `delta` (the actuator state).
fn reads_delta(kind: Ap) -> bool {
    use lv_model_description::Causality;
    let info = (lv_fmus::autopilot(kind).unwrap().model_info)();
    info.var_by_name("delta").is_some_and(|v| v.causality == Causality::Input)
}

struct Loop {
    plant: Slave,
    ap: Slave,
    /// The autopilot has an input `delta` (the actuator state).
    reads_delta: bool,
    command: Command,
    /// The run's criterion (what [`Loop::run`] measures its extremes against).
    crit: Convergence,
    h: f64,
    /// Index of the next communication point: t = k·h.
    k: usize,
}

impl Loop {
    /// Instantiates plant + autopilot for a scenario run, sets the parameters and initializes.
    fn new(run: &Run, kind: Ap, h: f64, t_end: f64) -> Loop {
        let plant = Slave::new(plant_id(), "plant");
        let ap = Slave::new(autopilot_id(kind), "autopilot");
        plant.init(t_end);
        ap.init(t_end);
        // The parameters the co-simulation master sets (the registry's), the sampled gain set.
        let gains = Gains::case_study(Variant::Paper);
        for (n, x) in (lv_fmus::plant().parameters)(run, &gains, GainSet::Sampled) {
            plant.set_param(n, x);
        }
        let mut run = run.clone();
        run.autopilot = kind;
        for (n, x) in (lv_fmus::autopilot(kind).unwrap().parameters)(&run, &gains, GainSet::Sampled) {
            ap.set_param(n, x);
        }
        plant.exit_init();
        let lp =
            Loop { plant, ap, reads_delta: reads_delta(kind), command: run.command, crit: run.convergence, h, k: 0 };
        lp.feed_autopilot(0.0);
        lp.ap.exit_init();
        lp
    }

    fn feed_autopilot(&self, t: f64) {
        self.ap.set("theta", self.plant.get("theta"));
        self.ap.set("q", self.plant.get("q"));
        if self.reads_delta {
            self.ap.set("delta", self.plant.get("delta"));
        }
        self.ap.set("theta_c", self.command.theta_c(t));
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.h
    }

    /// Recorded row at the current communication point, in `sim::COLUMNS` order.
    fn row(&self, dc: f64) -> [f64; 11] {
        let t = self.t();
        let p = &self.plant;
        [
            t,
            p.get("theta"),
            p.get("q"),
            p.get("delta"),
            p.get("delta_sat"),
            dc,
            self.command.theta_c(t),
            p.get("u"),
            p.get("w"),
            p.get("G"),
            p.get("mass"),
        ]
    }

    /// One Gauss-Seidel communication step; returns the row of the point it started from.
    fn step(&mut self) -> [f64; 11] {
        let t = self.t();
        self.feed_autopilot(t);
        let dc = self.ap.get("delta_c");
        self.plant.set("delta_c", dc);
        let row = self.row(dc);
        self.ap.step(t, self.h);
        self.plant.step(t, self.h);
        self.k += 1;
        row
    }

    /// `n` steps, then the row of the point reached (Δc computed there, not applied).
    fn run(&mut self, n: usize) -> Trajectory {
        let mut traj = Trajectory::watching(self.t() + n as f64 * self.h, &self.crit);
        for _ in 0..n {
            let t = self.t();
            traj.push_observed(self.step(), self.command.theta_c_dot(t));
        }
        self.feed_autopilot(self.t());
        let dc = self.ap.get("delta_c");
        self.plant.set("delta_c", dc);
        traj.push_observed(self.row(dc), self.command.theta_c_dot(self.t()));
        traj
    }
}

fn reference_sampled(run: &Run, kind: Ap, h: f64, t_end: f64) -> Trajectory {
    let gains = Gains::case_study(Variant::Paper);
    let ap: Box<dyn Autopilot> = match kind {
        Ap::Pd => Box::new(gains.pd),
        Ap::AdaptivePd => gains.autopilot(scenario::AutopilotKind::AdaptivePd),
        Ap::Backstepping => panic!("no reference comparison for the sampled backstepping gain set"),
    };
    let lp = ClosedLoop { plant: run.plant, autopilot: ap.as_ref(), command: run.command };
    let tol = Tolerances { rtol: 1e-12, atol: 1e-14, ..Tolerances::default() };
    let mut pi = Dopri5::new(tol);
    let mut ai = Dopri5::new(tol);
    simulate_sampled(&lp, &run.x0, t_end, &run.convergence, h, &mut pi, &mut ai)
}

/// The sampled PD loop as the plant FMU integrates it: a new Dormand–Prince per communication
/// step (no derivative carried over from the previous step, whose held Δc differed), started
/// with the step size the previous one proposed. `simulate_sampled` instead carries one
/// integrator, whose FSAL derivative (same t, same x) is reused across the change of Δc.
fn reference_per_step(run: &Run, h: f64, t_end: f64) -> Trajectory {
    use lv_reference::integrate::Integrator;
    use lv_reference::plant::{ITHETA, N_PLANT};
    use lv_reference::sim::HeldPlant;
    let gains = Gains::case_study(Variant::Paper);
    let lp = ClosedLoop { plant: run.plant, autopilot: &gains.pd, command: run.command };
    let mut x = run.x0.to_array().to_vec();
    let mut h_next = 0.0;
    let n = (t_end / h).round() as usize;
    let mut traj = Trajectory::default();
    for k in 0..=n {
        let t = k as f64 * h;
        let mut row = [0.0; 11];
        row[0] = t;
        row[1] = x[ITHETA];
        traj.rows.push(row);
        if k == n {
            break;
        }
        let dc = lp.delta_c(t, &x);
        let mut integ = Dopri5::new(Tolerances { rtol: 1e-12, atol: 1e-14, h_init: h_next, ..Tolerances::default() });
        let mut tt = t;
        integ.advance(&HeldPlant { plant: run.plant, delta_c: dc }, &mut tt, &mut x[..N_PLANT], t + h).unwrap();
        h_next = integ.step_size();
    }
    traj
}

/// max over common rows of |a − b| in column `c`.
fn max_diff(a: &Trajectory, b: &Trajectory, c: usize) -> f64 {
    assert_eq!(a.rows.len(), b.rows.len());
    a.rows.iter().zip(&b.rows).map(|(x, y)| (x[c] - y[c]).abs()).fold(0.0, f64::max)
}

/// Horizon of the long runs: 575 s unless `LVFMU_TEST_HORIZON` says otherwise.
fn horizon(full: f64) -> f64 {
    std::env::var("LVFMU_TEST_HORIZON").ok().and_then(|s| s.parse().ok()).map_or(full, |x: f64| x.min(full))
}

#[test]
fn pd_fig4_matches_the_reference_sampled_loop() {
    let run = scenario::runs("fig4", 20, 1).unwrap().remove(0);
    assert_eq!(run.plant.tau_a, 0.0);
    let h = 1e-3;
    let t_end = horizon(run.t_end);
    let n = (t_end / h).round() as usize;
    fmu_dir();
    let t0 = std::time::Instant::now();
    let fmu = Loop::new(&run, Ap::Pd, h, t_end).run(n);
    let t_fmu = t0.elapsed();
    let t1 = std::time::Instant::now();
    let reference = reference_sampled(&run, Ap::Pd, h, t_end);
    let t_ref = t1.elapsed();
    assert!(reference.error.is_none(), "{:?}", reference.error);
    let dtheta = max_diff(&fmu, &reference, 1).to_degrees();
    let dq = max_diff(&fmu, &reference, 2).to_degrees();
    let ddc = max_diff(&fmu, &reference, 5).to_degrees();
    let s = summarize(&fmu);
    let per_step = reference_per_step(&run, h, t_end);
    let dtheta_per_step = max_diff(&fmu, &per_step, 1).to_degrees();
    eprintln!(
        "pd fig4 s00 (theta0 {:.3} deg, q0 {:.4} rad/s, thrust {:.0} N), h = {h} s, {t_end} s ({n} steps): \
         max |dTheta| = {dtheta:.3e} deg, max |dQ| = {dq:.3e} deg/s, max |d delta_c| = {ddc:.3e} deg; \
         tracking error {:.3e} deg; FMU loop {:.2?}, reference {:.2?}; \
         vs the reference model with a fresh integrator per step (as the plant FMU does): max |dTheta| = {dtheta_per_step:.3e} deg",
        run.x0.theta.to_degrees(),
        run.x0.q,
        run.plant.thrust,
        s.tracking_error.to_degrees(),
        t_fmu,
        t_ref
    );
    assert!(dtheta <= 1e-3, "max |dTheta| = {dtheta} deg");
    assert!(dtheta_per_step <= 1e-9, "max |dTheta| vs per-step reference = {dtheta_per_step} deg");
    if t_end == run.t_end {
        assert!(s.converged, "{s:?}");
    }
}

#[test]
fn backstepping_sampled_gains_converge_on_an_i4_sample() {
    let run = scenario::runs("fig7", 20, 1).unwrap().remove(0);
    assert!(run.plant.tau_a > 0.0);
    let h = 1e-2;
    let t_end = run.t_end;
    let n = (t_end / h).round() as usize;
    let fmu = Loop::new(&run, Ap::Backstepping, h, t_end).run(n);
    let s = summarize(&fmu);
    eprintln!(
        "backstepping gain_set 0, fig7 s00 (theta0 {:.2} deg, thrust {:.0} N, tau_a {:.3} s), h = {h} s: converged {}, \
         tracking error {:.3e} deg, rate error {:.3e} deg/s, max |delta| {:.3} deg",
        run.x0.theta.to_degrees(),
        run.plant.thrust,
        run.plant.tau_a,
        s.converged,
        s.tracking_error.to_degrees(),
        s.rate_error.to_degrees(),
        s.max_abs_delta.to_degrees()
    );
    assert!(s.converged, "{s:?}");
    assert!(s.max_abs_delta < 10f64.to_radians(), "{s:?}");
}

#[test]
fn adaptive_pd_fig8_tracks() {
    let run = scenario::runs("fig8", 20, 1).unwrap().remove(1);
    assert_eq!(run.autopilot, scenario::AutopilotKind::AdaptivePd);
    assert_eq!(run.plant.tau_a, 0.0);
    let h = 1e-2;
    let t_end = run.t_end;
    let n = (t_end / h).round() as usize;
    let fmu = Loop::new(&run, Ap::AdaptivePd, h, t_end).run(n);
    let s = summarize(&fmu);
    let reference = reference_sampled(&run, Ap::AdaptivePd, h, t_end);
    let dtheta = max_diff(&fmu, &reference, 1).to_degrees();
    eprintln!(
        "adaptive PD fig8, h = {h} s: converged {}, tracking error {:.3e} deg, max |Theta - Theta_c| {:.3e} deg; \
         vs reference sampled loop: max |dTheta| = {dtheta:.3e} deg",
        s.converged,
        s.tracking_error.to_degrees(),
        s.max_error.to_degrees()
    );
    assert!(s.converged, "{s:?}");
    assert!(dtheta <= 1e-2, "max |dTheta| = {dtheta} deg");
}

/// Runs `n1` steps, saves both FMU states (serialized bytes), runs `n2` more; then fresh
/// instances (unpacked anew) restore the bytes and run the same `n2` steps: every recorded
/// number must be bit-identical.
fn state_roundtrip(kind: Ap, figure: &str, index: usize, h: f64, n1: usize, n2: usize) {
    let run = scenario::runs(figure, 20, 1).unwrap().remove(index);
    let t_end = run.t_end;
    let mut a = Loop::new(&run, kind, h, t_end);
    a.run(n1);
    let (plant_bytes, ap_bytes) = (a.plant.save(), a.ap.save());
    let k = a.k;
    let first = a.run(n2);

    let mut b = Loop {
        plant: Slave::new(plant_id(), "plant2"),
        ap: Slave::new(autopilot_id(kind), "autopilot2"),
        reads_delta: reads_delta(kind),
        command: run.command,
        crit: run.convergence,
        h,
        k,
    };
    b.plant.restore(&plant_bytes);
    b.ap.restore(&ap_bytes);
    let second = b.run(n2);
    assert_eq!(first.rows.len(), second.rows.len());
    for (r1, r2) in first.rows.iter().zip(&second.rows) {
        let bits1: Vec<u64> = r1.iter().map(|x| x.to_bits()).collect();
        let bits2: Vec<u64> = r2.iter().map(|x| x.to_bits()).collect();
        assert_eq!(bits1, bits2, "{kind:?}: restored run differs at t = {}: {r1:?} vs {r2:?}", r1[0]);
    }
    eprintln!(
        "{kind:?} {figure}: state saved at t = {} s ({} + {} bytes), {n2} steps replayed bit for bit",
        k as f64 * h,
        plant_bytes.len(),
        ap_bytes.len()
    );
}

#[test]
fn fmu_state_restored_in_fresh_instances_replays_bit_for_bit() {
    state_roundtrip(Ap::Pd, "fig4", 0, 1e-2, 1000, 1000);
    state_roundtrip(Ap::Backstepping, "fig7", 0, 1e-2, 1000, 1000);
    state_roundtrip(Ap::AdaptivePd, "fig9", 1, 1e-2, 35_000, 2000);
}
