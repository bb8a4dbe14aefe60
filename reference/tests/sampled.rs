//! The sampled-loop gain set (design::sampled): plant + backstepping with Δc held over the
//! communication step converges on the sets I3 and I4 at h = 10 ms and 1 ms, inside the deflection
//! limit, where the paper's κ blow up and PD (τa > kd/kp) diverges.

use lv_reference::autopilot::{Backstepping, BacksteppingLaw};
use lv_reference::case_study::Gains;
use lv_reference::design::backstepping::Variant;
use lv_reference::design::sampled::design_sampled;
use lv_reference::integrate::{Dopri5, Tolerances};
use lv_reference::scenario;
use lv_reference::sim::{simulate_sampled, summarize, ClosedLoop, Convergence};

fn tol() -> Tolerances {
    Tolerances { rtol: 1e-10, atol: 1e-12, ..Tolerances::default() }
}

#[test]
fn sampled_gain_set_converges_on_i3_and_i4_at_10_and_1_ms() {
    let gains = Gains::case_study(Variant::Paper);
    let inp = gains.kappa.inputs;
    let d = design_sampled(inp.kp, inp.kd, inp.g, inp.tau_a, 0.01, 0.8);
    let law = BacksteppingLaw { kp: inp.kp, kd: inp.kd, kappa: d.kappa, delta_max: inp.delta_max };
    let bs = Backstepping { law };
    for &h in &[0.01, 0.001] {
        for fig in ["fig6", "fig7"] {
            for run in scenario::runs(fig, 20, 1).unwrap() {
                // The sampled gain set is slower than the paper's (slowest pole ≈ −0.14/s):
                // constant-command runs get 120 s instead of 60 s.
                let t_end = if fig == "fig6" { 120.0 } else { run.t_end };
                let lp = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
                let traj = simulate_sampled(&lp, &run.x0, t_end, h, &mut Dopri5::new(tol()), &mut Dopri5::new(tol()));
                let crit = if fig == "fig6" { Convergence::regulation() } else { Convergence::tracking() };
                let s = summarize(&traj, &run.command, t_end, &crit);
                assert!(s.converged, "h = {h}, {}: {s:?}", run.id);
                assert!(
                    s.max_abs_delta < inp.delta_max,
                    "h = {h}, {}: max |Δ| {} deg",
                    run.id,
                    s.max_abs_delta.to_degrees()
                );
            }
        }
    }
}

#[test]
fn paper_kappa_blow_up_when_sampled() {
    let gains = Gains::case_study(Variant::Paper);
    let bs = Backstepping { law: gains.backstepping_law() };
    let run = &scenario::runs("fig6", 1, 1).unwrap()[0];
    let lp = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
    let traj = simulate_sampled(&lp, &run.x0, 10.0, 0.01, &mut Dopri5::new(tol()), &mut Dopri5::new(tol()));
    let s = summarize(&traj, &run.command, 10.0, &Convergence::regulation());
    assert!(!s.completed || s.max_abs_delta > 1e3, "{s:?}");
}
