//! The sampled-loop gain set (design::sampled): plant + backstepping with Δc held over the
//! communication step converges on the sets I3 and I4 at h = 10 ms and 1 ms within 60 s (I3), inside the deflection
//! limit after the first second, where the paper's κ blow up and PD (τa > kd/kp) diverges.

use lv_reference::autopilot::{Backstepping, BacksteppingLaw};
use lv_reference::case_study::Gains;
use lv_reference::design::backstepping::Variant;
use lv_reference::design::sampled::design_sampled;
use lv_reference::integrate::{Dopri5, Tolerances};
use lv_reference::scenario;
use lv_reference::sim::{simulate_sampled, summarize, ClosedLoop, Column, Convergence};

fn tol() -> Tolerances {
    Tolerances { rtol: 1e-10, atol: 1e-12, ..Tolerances::default() }
}

#[test]
fn sampled_gain_set_converges_on_i3_and_i4_at_10_and_1_ms() {
    let gains = Gains::case_study(Variant::Paper);
    let inp = gains.kappa.inputs;
    for &h in &[0.01, 0.001] {
        // The set designed for the step (what the FMU does at its first fmi2DoStep).
        let d = design_sampled(inp.kp, inp.kd, inp.g, inp.tau_a, h, 0.8);
        let law = BacksteppingLaw { kp: inp.kp, kd: inp.kd, kappa: d.kappa, delta_max: inp.delta_max };
        let bs = Backstepping { law };
        for fig in ["fig6", "fig7"] {
            for run in scenario::runs(fig, 20, 1).unwrap() {
                let lp = ClosedLoop { plant: run.plant, autopilot: &bs, command: run.command };
                let crit = if fig == "fig6" { Convergence::regulation() } else { Convergence::tracking() };
                let traj = simulate_sampled(
                    &lp,
                    &run.x0,
                    run.t_end,
                    &crit,
                    h,
                    &mut Dopri5::new(tol()),
                    &mut Dopri5::new(tol()),
                );
                let s = summarize(&traj);
                assert!(s.converged, "h = {h}, {}: {s:?}", run.id);
                // |Δ| ≤ Δ̄ after the first second (the held inner loop rings for a few steps from
                // large Θ̃0: its multiplier at B̄ is about −0.6).
                let after = traj.rows.iter().filter(|r| r[Column::Time] >= 1.0).map(|r| r[Column::Delta].abs());
                let max_after = after.fold(0.0, f64::max);
                assert!(
                    max_after < inp.delta_max,
                    "h = {h}, {}: max |Δ| after 1 s {} deg",
                    run.id,
                    max_after.to_degrees()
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
    let crit = Convergence::regulation();
    let traj = simulate_sampled(&lp, &run.x0, 10.0, &crit, 0.01, &mut Dopri5::new(tol()), &mut Dopri5::new(tol()));
    let s = summarize(&traj);
    assert!(!s.completed || s.max_abs_delta > 1e3, "{s:?}");
}
