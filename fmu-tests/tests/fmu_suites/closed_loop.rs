//! Each autopilot FMU in a closed loop with the plant FMU, through lv-fmi2's glue (as a
//! Gauss–Seidel master calls them), compared with the reference crate's sampled loop
//! (`lv_reference::sim::simulate_sampled`) and, for the backstepping FMU, on every sample of the
//! sets I3 and I4. Moved from the autopilot crates so that no FMU crate depends on another.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod pd {
    use lv_fmu_tests::glue::*;
    use lv_fmus::lv_pd::PdFmu;
    use lv_fmus::lv_plant::{self, PlantFmu};
    use lv_reference::autopilot::Pd;
    use lv_reference::case_study::Gains;
    use lv_reference::design::Variant;
    use lv_reference::guidance::{Command, PitchProgram};
    use lv_reference::integrate::{Dopri5, Tolerances};
    use lv_reference::plant::{Plant, PlantState};
    use lv_reference::sim::{simulate_sampled, ClosedLoop, Convergence, Trajectory};

    type F = Fmu<PdFmu>;

    /// Plant FMU + PD FMU through the glue (Gauss–Seidel at each communication point: plant outputs
    /// → PD inputs → delta_c → plant input; then both step), recorded like `simulate_sampled`.
    fn cosimulate(tau: f64, theta0: f64, command: Command, t_end: f64, h: f64) -> Vec<[f64; 11]> {
        let plant = Fmu::<PlantFmu>::new();
        let pd = F::new();
        plant.set_ok("tau_a", tau);
        plant.set_ok("theta0", theta0);
        plant.init(0.0, Some(t_end));
        // The case study's gains (kp = 0.43, kd = 0.99: Eq 59 rounded), as the reference flies.
        assert_eq!(pd.set_int("gains", 1), OK);
        pd.init(0.0, Some(t_end));
        let steps = (t_end / h).round() as usize;
        let mut rows = Vec::with_capacity(steps + 1);
        let mut t = 0.0;
        for k in 0..=steps {
            let (theta, q) = (plant.real("theta"), plant.real("q"));
            let tc = command.theta_c(t);
            pd.set_ok("theta", theta);
            pd.set_ok("q", q);
            pd.set_ok("theta_c", tc);
            let dc = pd.real("delta_c");
            plant.set_ok("delta_c", dc);
            let r = |n: &str| plant.real(n);
            rows.push([t, theta, q, r("delta"), r("delta_sat"), dc, tc, r("u"), r("w"), r("G"), r("mass")]);
            if k == steps {
                break;
            }
            assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
            assert_eq!(pd.step(t, h), OK, "{}", pd.last_error());
            t = if k + 1 == steps { t_end } else { (k + 1) as f64 * h };
        }
        rows
    }

    fn max_diff(a: &[[f64; 11]], b: &Trajectory) -> f64 {
        assert_eq!(a.len(), b.rows.len());
        let mut m: f64 = 0.0;
        for (x, y) in a.iter().zip(&b.rows) {
            for (i, (p, q)) in x.iter().zip(y).enumerate() {
                let scale = if i == 7 || i == 8 || i == 10 { p.abs().max(1.0) } else { 1.0 };
                m = m.max((p - q).abs() / scale);
            }
        }
        m
    }

    #[test]
    fn closed_loop_with_the_plant_matches_simulate_sampled() {
        let g = Gains::case_study(Variant::Paper);
        let command = Command::Program(PitchProgram::default());
        for (tau, theta0) in [(0.0, 0.0), (0.3, 0.2)] {
            let (t_end, h) = (30.0, 0.01);
            let fmu = cosimulate(tau, theta0, command, t_end, h);
            let pd: Pd = g.pd;
            let lp = ClosedLoop { plant: Plant::time_varying(1.15e4, tau), autopilot: &pd, command };
            let x0 = PlantState { theta: theta0, ..Default::default() };
            let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
            let mut ai = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
            let reference = simulate_sampled(&lp, &x0, t_end, &Convergence::regulation(), h, &mut pi, &mut ai);
            assert!(reference.error.is_none());
            let d = max_diff(&fmu, &reference);
            assert!(d <= 1e-12, "tau_a = {tau}: max difference {d:e}");
            // The loop does track (sanity): within 0.5 deg of the program at the end.
            let last = fmu.last().unwrap();
            assert!((last[1] - last[6]).abs() < 0.5f64.to_radians(), "{last:?}");
            // For the record: simulate_sampled with one Dopri5 kept across steps reuses the FSAL
            // derivative computed with the previous step's Δc (Dopri5 only checks t and x).
            let tol = Tolerances { rtol: lv_plant::RTOL, atol: lv_plant::ATOL, ..Tolerances::default() };
            let mut p2 = Dopri5::new(tol);
            let mut a2 = Dopri5::new(tol);
            let kept = simulate_sampled(&lp, &x0, t_end, &Convergence::regulation(), h, &mut p2, &mut a2);
            println!(
                "tau_a = {tau}: FMU vs simulate_sampled(fresh Dopri5 per step) {d:e}; vs one Dopri5 kept across steps {:e}",
                max_diff(&fmu, &kept)
            );
        }
    }
}

mod backstepping {
    use lv_fmu_tests::glue::*;
    use lv_fmus::lv_backstepping::BacksteppingFmu;
    use lv_fmus::lv_plant::{self, PlantFmu};
    use lv_reference::autopilot::{BacksteppingLaw, LimitedBackstepping};
    use lv_reference::case_study::Gains;
    use lv_reference::design::sampled::design_sampled;
    use lv_reference::design::Variant;
    use lv_reference::guidance::Command;
    use lv_reference::plant::{Plant, PlantState};
    use lv_reference::sim::{simulate_sampled, Convergence};

    type F = Fmu<BacksteppingFmu>;

    fn sampled_law(g: &Gains) -> BacksteppingLaw {
        let i = &g.kappa.inputs;
        let s = design_sampled(g.pd.kp, g.pd.kd, i.g, i.tau_a, 0.01, 0.8);
        BacksteppingLaw { kappa: s.kappa, ..g.backstepping_law() }
    }

    #[test]
    fn closed_loop_with_the_plant_matches_simulate_sampled() {
        let g = Gains::case_study(Variant::Paper);
        let (tau, theta0, q0, t_end, h) = (2.5, 1.0, 0.1, 40.0, 0.01);
        let command = Command::Constant(0.0);
        let plant = Fmu::<PlantFmu>::new();
        let bs = F::new();
        plant.set_ok("tau_a", tau);
        plant.set_ok("theta0", theta0);
        plant.set_ok("q0", q0);
        plant.init(0.0, Some(t_end));
        // Manual gains: the case study's (kp 0.43, kd 0.99, the sampled set of `Gains` at 10 ms).
        // The memory-less set (gain_set = 0) with the command limit (delta_c_limit = 1, default).
        assert_eq!(bs.set_int("gains", 1), OK);
        assert_eq!(bs.set_int("gain_set", 0), OK);
        bs.init(0.0, Some(t_end));
        let law = sampled_law(&g);
        let ap = LimitedBackstepping { law, scheduled: false };
        let lp = lv_reference::sim::ClosedLoop { plant: Plant::time_varying(1.15e4, tau), autopilot: &ap, command };
        let x0 = PlantState { theta: theta0, q: q0, ..Default::default() };
        let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let mut ai = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let reference = simulate_sampled(&lp, &x0, t_end, &Convergence::regulation(), h, &mut pi, &mut ai);
        assert!(reference.error.is_none());
        let steps = (t_end / h).round() as usize;
        assert_eq!(reference.rows.len(), steps + 1);
        let mut worst: f64 = 0.0;
        let mut max_delta: f64 = 0.0;
        let mut t = 0.0;
        for (k, row) in reference.rows.iter().enumerate() {
            for n in ["theta", "q", "delta"] {
                bs.set_ok(n, plant.real(n));
            }
            bs.set_ok("theta_c", command.theta_c(t));
            let dc = bs.real("delta_c");
            plant.set_ok("delta_c", dc);
            for (i, x) in [plant.real("theta"), plant.real("q"), plant.real("delta"), dc].iter().enumerate() {
                worst = worst.max((x - row[[1, 2, 3, 5][i]]).abs());
            }
            max_delta = max_delta.max(plant.real("delta").abs());
            if k == steps {
                break;
            }
            assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
            assert_eq!(bs.step(t, h), OK, "{}", bs.last_error());
            t = (k + 1) as f64 * h;
        }
        assert!(worst <= 1e-12, "max difference {worst:e}");
        // Converged, deflection within the limit.
        assert!(plant.real("theta").abs() < 1e-3, "{}", plant.real("theta"));
        assert!(max_delta < 10f64.to_radians());
        println!("backstepping (sampled set) + plant vs simulate_sampled: max difference {worst:e}");
    }

    /// gain_set = 2 (the scheduled sampled set, designed by the FMU on the fast-actuator box for the
    /// step it is given; command limit on) against `simulate_sampled` with `LimitedBackstepping` and the reference
    /// crate's designs: to 1e-12 like the memory-less set's test above (measured 1.8e-14, that one
    /// 1.2e-14: not bit for bit, the same small difference in both).
    #[test]
    fn scheduled_set_with_the_plant_matches_simulate_sampled() {
        use lv_reference::design::pd::{design_pd, PdSpecs};
        use lv_reference::design::sampled::design_scheduled;
        use lv_reference::params::Interval;
        let (gb, tb) = (Interval::new(1.5, 3.5), Interval::new(0.05, 0.15));
        let (g, tau, theta0, q0, t_end, h) = (2.2, 0.08, 2.5, -0.1, 30.0, 0.01);
        let command = Command::Constant(0.0);
        let plant = Fmu::<PlantFmu>::new();
        let bs = F::new();
        let x0 = PlantState { theta: theta0, q: q0, ..Default::default() };
        let p = Plant::constant_g(g, tau);
        for (n, x) in lv_plant::parameters_for(&p, &x0) {
            plant.set_ok(n, x);
        }
        plant.init(0.0, Some(t_end));
        for (n, x) in [("G_min", gb.lo), ("G_max", gb.hi), ("tau_a_min", tb.lo), ("tau_a_max", tb.hi)] {
            bs.set_ok(n, x);
        }
        assert_eq!(bs.set_int("gain_set", 2), OK);
        bs.init(0.0, Some(t_end));
        let pd = design_pd(&PdSpecs::case_study(), gb);
        let s = design_scheduled(pd.kp, pd.kd, gb, tb, h, 0.8);
        let law = BacksteppingLaw { kp: pd.kp, kd: pd.kd, kappa: s.kappa, delta_max: 10f64.to_radians() };
        let ap = LimitedBackstepping { law, scheduled: true };
        let lp = lv_reference::sim::ClosedLoop { plant: p, autopilot: &ap, command };
        let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let mut ai = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
        let reference = simulate_sampled(&lp, &x0, t_end, &Convergence::regulation(), h, &mut pi, &mut ai);
        assert!(reference.error.is_none());
        let steps = (t_end / h).round() as usize;
        let mut worst: f64 = 0.0;
        let mut t = 0.0;
        for (k, row) in reference.rows.iter().enumerate() {
            for n in ["theta", "q", "delta"] {
                bs.set_ok(n, plant.real(n));
            }
            bs.set_ok("theta_c", 0.0);
            let dc = bs.real("delta_c");
            plant.set_ok("delta_c", dc);
            for (i, x) in [plant.real("theta"), plant.real("q"), plant.real("delta"), dc].iter().enumerate() {
                worst = worst.max((x - row[[1, 2, 3, 5][i]]).abs());
            }
            if k == steps {
                break;
            }
            assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
            assert_eq!(bs.step(t, h), OK, "{}", bs.last_error());
            if k == 0 {
                assert_eq!((bs.real("kappa_sampled_1"), bs.real("h_design")), (s.kappa_1, h));
                assert_eq!(bs.int("sampled_rule"), 2);
            }
            t = (k + 1) as f64 * h;
        }
        assert!(worst <= 1e-12, "max difference {worst:e}");
        assert!(plant.real("theta").abs() < 1e-3, "{}", plant.real("theta"));
        println!("backstepping (scheduled set, fast box) + plant vs simulate_sampled: max difference {worst:e}");
    }

    /// Plant + backstepping FMUs (through the glue, as a master would call them) with the gains the
    /// FMU designs on its default box (the paper's) for the step `h`, Gauss-Seidel, on one scenario
    /// run; returns
    /// (|θ − θc| at the end, max over the last 10 % of |θ − θc|, max |Δ| for t ≥ 1 s).
    fn co_simulate(run: &lv_reference::scenario::Run, t_end: f64, h: f64) -> (f64, f64, f64) {
        let plant = Fmu::<PlantFmu>::new();
        let bs = F::new();
        for (n, x) in lv_plant::parameters_for(&run.plant, &run.x0) {
            plant.set_ok(n, x);
        }
        plant.init(0.0, Some(t_end));
        bs.init(0.0, Some(t_end));
        let steps = (t_end / h).round() as usize;
        let (mut tail, mut max_delta) = (0.0f64, 0.0f64);
        let mut t = 0.0;
        for k in 0..=steps {
            let (theta, q, delta) = (plant.real("theta"), plant.real("q"), plant.real("delta"));
            let err = (theta - run.command.theta_c(t)).abs();
            if t >= 1.0 {
                max_delta = max_delta.max(delta.abs());
            }
            if t >= 0.9 * t_end {
                tail = tail.max(err);
            }
            if k == steps {
                return (err, tail, max_delta);
            }
            bs.set_ok("theta", theta);
            bs.set_ok("q", q);
            bs.set_ok("delta", delta);
            bs.set_ok("theta_c", run.command.theta_c(t));
            plant.set_ok("delta_c", bs.real("delta_c"));
            assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
            assert_eq!(bs.step(t, h), OK, "{}", bs.last_error());
            t = (k + 1) as f64 * h;
        }
        unreachable!()
    }

    // h = 10 ms and 1 ms, every sample of I3 (constant G, Θc = 0, 60 s) and I4 (Eq 56, pitch
    // program, 575 s), τa ∈ [2.25, 2.75] s, with the gains the FMU designs for its default box
    // and the step; the deflection stays inside ±10 deg after the first second (the held inner
    // loop rings at the start: κ1 = 2.9 at 10 ms, inner multiplier −0.6 at B̄, and Δ passes
    // Δ̄ for a few steps from large Θ̃0). One test per (set, step), so that they run side by side.
    #[test]
    fn designed_sampled_set_through_the_fmus_converges_on_every_sample_of_i3_at_10_ms() {
        every_sample_converges("fig6", 60.0, 1e-3, 0.01);
    }

    #[test]
    fn designed_sampled_set_through_the_fmus_converges_on_every_sample_of_i3_at_1_ms() {
        every_sample_converges("fig6", 60.0, 1e-3, 0.001);
    }

    #[test]
    fn designed_sampled_set_through_the_fmus_converges_on_every_sample_of_i4_at_10_ms() {
        every_sample_converges("fig7", 575.0, 0.5f64.to_radians(), 0.01);
    }

    #[test]
    fn designed_sampled_set_through_the_fmus_converges_on_every_sample_of_i4_at_1_ms() {
        every_sample_converges("fig7", 575.0, 0.5f64.to_radians(), 0.001);
    }

    /// Every one of the 20 samples of `fig`'s set flown for `t_end` at step `h`: the tail error
    /// below `tol`, |Δ| < 10 deg after the first second.
    fn every_sample_converges(fig: &str, t_end: f64, tol: f64, h: f64) {
        let mut worst = (0.0f64, 0.0f64);
        for run in lv_reference::scenario::runs(fig, 20, 1).unwrap() {
            let (end, tail, max_delta) = co_simulate(&run, t_end, h);
            assert!(tail < tol, "h = {h}, {}: max |θ − θc| over the last 10 % = {tail:e} (end {end:e})", run.id);
            assert!(
                max_delta < 10f64.to_radians(),
                "h = {h}, {}: max |Δ| after 1 s = {} deg",
                run.id,
                max_delta.to_degrees()
            );
            worst = (worst.0.max(tail / tol), worst.1.max(max_delta));
        }
        println!(
            "{fig} ({t_end} s) at h = {h}: worst tail error / bound {:.3}, max |Δ| after 1 s {:.3} deg",
            worst.0,
            worst.1.to_degrees()
        );
    }
}

mod adaptive_pd {
    use lv_fmu_tests::glue::*;
    use lv_fmus::lv_adaptive_pd::{self, AdaptivePdFmu};
    use lv_fmus::lv_plant::{self, PlantFmu};
    use lv_reference::autopilot::{AdaptivePd, AdaptivePdDesign};
    use lv_reference::guidance::{Command, PitchProgram};
    use lv_reference::plant::{Plant, PlantState};
    use lv_reference::sim::{simulate_sampled, ClosedLoop, Convergence};

    type F = Fmu<AdaptivePdFmu>;

    #[test]
    fn closed_loop_with_the_plant_matches_simulate_sampled() {
        let command = Command::Program(PitchProgram::default());
        for (tau, t_end) in [(0.0, 60.0), (0.3, 30.0)] {
            let h = 0.01;
            let plant = Fmu::<PlantFmu>::new();
            let ap = F::new();
            plant.set_ok("tau_a", tau);
            plant.init(0.0, Some(t_end));
            ap.init(0.0, Some(t_end));
            let law = AdaptivePd::new(AdaptivePdDesign::case_study());
            let lp = ClosedLoop { plant: Plant::time_varying(1.15e4, tau), autopilot: &law, command };
            let mut pi = fresh_dopri5(lv_plant::RTOL, lv_plant::ATOL);
            let mut ai = fresh_dopri5(lv_adaptive_pd::RTOL, lv_adaptive_pd::ATOL);
            let reference =
                simulate_sampled(&lp, &PlantState::default(), t_end, &Convergence::regulation(), h, &mut pi, &mut ai);
            assert!(reference.error.is_none());
            let steps = (t_end / h).round() as usize;
            assert_eq!(reference.rows.len(), steps + 1);
            let mut worst: f64 = 0.0;
            let mut t = 0.0;
            for (k, row) in reference.rows.iter().enumerate() {
                ap.set_ok("theta", plant.real("theta"));
                ap.set_ok("q", plant.real("q"));
                ap.set_ok("theta_c", command.theta_c(t));
                let dc = ap.real("delta_c");
                plant.set_ok("delta_c", dc);
                for (i, x) in [plant.real("theta"), plant.real("q"), plant.real("delta"), dc].iter().enumerate() {
                    worst = worst.max((x - row[[1, 2, 3, 5][i]]).abs());
                }
                if k == steps {
                    break;
                }
                assert_eq!(plant.step(t, h), OK, "{}", plant.last_error());
                assert_eq!(ap.step(t, h), OK, "{}", ap.last_error());
                t = (k + 1) as f64 * h;
            }
            assert!(worst <= 1e-11, "tau_a = {tau}: max difference {worst:e}");
            println!("adaptive PD + plant (tau_a = {tau}) vs simulate_sampled: max difference {worst:e}");
        }
    }
}
