//! The "must show" list of the reference crate: gains, Lyapunov checks, and the figures of the
//! case study run with the reference engine.

use lv_reference::autopilot::{lyapunov_eq10, Backstepping};
use lv_reference::case_study::{execute, EngineOptions, Gains};
use lv_reference::design::backstepping::{Variant, KAPPA_PRINTED};
use lv_reference::guidance::Command;
use lv_reference::integrate::{Dopri5, Integrator, Radau5, Tolerances};
use lv_reference::plant::{Plant, PlantState};
use lv_reference::scenario::{self, AutopilotKind};
use lv_reference::sim::{simulate, summarize, ClosedLoop, Column as C, Convergence, PitchLoop};

const SEED: u64 = 1;

#[test]
fn appendix_a_departure_is_pinned_by_the_printed_kappa() {
    // γz2/γz1² = αz1 = α°1 whatever Appendix B says. Recover γz1 from κ1 = (2/b̃0)(η01 + η11 γz1)
    // and γz2 from κ10 = (2/b̃0) η15 γz2⁵, with Appendix D as printed.
    let g = Gains::case_study(Variant::Paper);
    let d = &g.kappa.appendix_d;
    let gamma1 = (KAPPA_PRINTED[0] * d.b0 / 2.0 - d.eta01) / d.eta11;
    let gamma2 = (KAPPA_PRINTED[9] * d.b0 / (2.0 * d.eta15)).powf(0.2);
    let implied = gamma2 / (gamma1 * gamma1);
    let paper = g.kappa.appendix_a.alpha1;
    let printed = Gains::case_study(Variant::AsPrinted).kappa.appendix_a.alpha1;
    // κ1 and κ10 are printed with 3 digits (±0.25 %, ±0.5 %): α°1 = γz2/γz1² is known to ±0.7 %.
    assert!((implied / paper - 1.0).abs() < 1e-2, "implied α°1 {implied}, paper reading {paper}");
    assert!((implied / printed - 1.0).abs() > 0.5, "the printed α°1 {printed} would fit too");
}

#[test]
fn paper_variant_reproduces_the_printed_kappa_within_0_35_percent() {
    // The `paper` reading (b = 1 in Appendix A, (π² kd)² in c*, ρ° from Eqs B.15-B.16, printed
    // χz0) against the printed κ (three digits, ±0.5 %). Measured: 0.9967 … 1.0035.
    let ratios = |v: Variant| -> Vec<f64> {
        Gains::case_study(v).kappa.kappa.iter().zip(KAPPA_PRINTED).map(|(k, p)| k / p).collect()
    };
    let r = ratios(Variant::Paper);
    assert!(r.iter().all(|x| (x - 1.0).abs() < 0.0036), "paper {r:?}");
    // With ρ° as printed instead: 0.986 … 0.997 (the numbers).
    let r = ratios(Variant::PaperPrintedRho);
    assert!(r.iter().all(|x| *x > 0.985 && *x < 0.998), "paper-printed-rho {r:?}");
    assert!(r.iter().any(|x| (x - 1.0).abs() > 0.01), "paper-printed-rho {r:?}");
    // The former `paper` reading: 0.4 % on κ1, 7.3 % on κ10.
    let r = ratios(Variant::GmaxCstar);
    assert!((r[0] - 1.0).abs() < 0.005 && r.iter().all(|x| (x - 1.0).abs() < 0.075), "gmax-cstar {r:?}");
    assert!((r[9] - 1.0).abs() > 0.07, "gmax-cstar {r:?}");
    // The as-printed chain is off by factors 0.2-1.5.
    let worst = ratios(Variant::AsPrinted).iter().map(|x| (x - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst > 0.7, "as-printed worst deviation {worst}");
}

#[test]
fn the_paper_reading_makes_its_departures_where_the_text_differs() {
    // Each departure changes the quantity it names, and only the named readings change it.
    let p = Gains::case_study(Variant::Paper).kappa;
    let a = Gains::case_study(Variant::AsPrinted).kappa;
    let (kp, kd, g, s) = (0.43, 0.99, 1.13, 10f64.to_radians().sin());
    // Appendix A, b = 1 (printed b = min{1, kp} = 0.43).
    assert_eq!(a.appendix_a.b, kp);
    assert_eq!(p.appendix_a.b, 1.0);
    assert!((p.appendix_a.alpha0_pw - kp / 16.0).abs() < 1e-15); // a = min{G̲, kp} = kp
    assert!((p.appendix_a.r_star - 4.0 * s / std::f64::consts::PI).abs() < 1e-15);
    // Appendix B, c* = ½ min{G̲² kd sin²Δ̄, G̲ kp sin²Δ̄/(π² kd)²}: the second term is the smaller.
    let pi2 = std::f64::consts::PI.powi(2);
    assert!((p.appendix_b.c_star - 0.5 * g * kp * s * s / (pi2 * kd).powi(2)).abs() < 1e-15);
    assert!((a.appendix_b.c_star - 0.5 * g * kp * s * s / (pi2 * kd)).abs() < 1e-15);
    // The printed discriminants are kept.
    assert!(!Variant::Paper.reading().squared_discriminants);
}

#[test]
fn printed_discriminant_violates_eq43_and_the_corrected_one_does_not() {
    use lv_reference::design::verify::verify;
    let find = |v: Variant| {
        let obs = verify(&Gains::case_study(v).kappa, 20_000, 5);
        obs.into_iter().find(|o| o.equation == "Eq 43").unwrap()
    };
    assert!(find(Variant::AsPrinted).violations > 0);
    assert_eq!(find(Variant::Corrected).violations, 0);
    // The `paper` reading keeps the printed discriminants: it reproduces the printed κ and
    // breaks Eq 43 (measured: 2842 of 20000 samples, worst margin −30 %; before issue 9 the
    // `paper` variant was today's `gmax-cstar`, which holds).
    let paper = find(Variant::Paper);
    assert!(paper.violations > 1000 && paper.worst_margin < -0.2, "{paper:?}");
    assert!(find(Variant::PaperPrintedRho).violations > 0);
    assert_eq!(find(Variant::PaperSquared).violations, 0);
    assert_eq!(find(Variant::GmaxCstar).violations, 0);
}

#[test]
fn pd_lyapunov_function_never_increases() {
    // Theorem 1 / Eq 11 along the Fig 3 trajectories (constant G, ideal actuator).
    let gains = Gains::case_study(Variant::Paper);
    let pd = gains.pd;
    for run in scenario::runs("fig3", 20, SEED).unwrap() {
        let g = run.plant.g_of_t(0.0);
        let lp = ClosedLoop { plant: run.plant, autopilot: &pd, command: run.command };
        let mut integ = Dopri5::new(Tolerances { rtol: 1e-11, atol: 1e-13, ..Tolerances::default() });
        let traj = simulate(&lp, &run.x0, 40.0, &run.convergence, 0.01, &mut integ);
        assert!(traj.error.is_none());
        let dm = run.plant.vehicle.delta_max;
        let v: Vec<f64> = traj.rows.iter().map(|r| lyapunov_eq10(pd.kp, pd.kd, g, dm, r[C::Theta], r[C::Q])).collect();
        for w in v.windows(2) {
            assert!(w[1] <= w[0] + 1e-10 * (1.0 + w[0]), "{}: V rose from {} to {}", run.id, w[0], w[1]);
        }
        assert!(v.last().unwrap() < &(1e-6 * v[0]), "{}: V did not decay: {} -> {}", run.id, v[0], v.last().unwrap());
    }
}

#[test]
fn figs_3_and_4_every_pd_sample_converges() {
    let gains = Gains::case_study(Variant::Paper);
    for fig in ["fig3", "fig4"] {
        for run in scenario::runs(fig, 20, SEED).unwrap() {
            let (_, s) = execute(&run, &gains, &EngineOptions::default());
            assert!(s.converged, "{}: {s:?}", run.id);
        }
    }
}

#[test]
fn figs_6_and_7_backstepping_converges_inside_the_deflection_limit_and_y_vanishes() {
    let gains = Gains::case_study(Variant::Paper);
    let law = gains.backstepping_law();
    for fig in ["fig6", "fig7"] {
        for run in scenario::runs(fig, 20, SEED).unwrap() {
            let (traj, s) = execute(&run, &gains, &EngineOptions::default());
            assert!(s.converged, "{}: {s:?} {:?}", run.id, traj.error);
            assert!(s.max_abs_delta < 10f64.to_radians(), "{}: max |Δ| = {} deg", run.id, s.max_abs_delta.to_degrees());
            // y of Eq 55 goes to 0: tiny over the last 10 % of the run.
            let n = traj.rows.len();
            for r in &traj.rows[n - n / 10..] {
                let y = law.y(r[C::Theta] - r[C::ThetaC], r[C::Q], r[C::Delta]);
                assert!(y.abs() < 1e-9, "{}: y = {y:e} at t = {}", run.id, r[C::Time]);
            }
        }
    }
}

#[test]
fn fig5_pd_with_slow_actuator_diverges_and_matches_the_linear_boundary() {
    let gains = Gains::case_study(Variant::Paper);
    let run = &scenario::runs("fig5", 1, SEED).unwrap()[0];
    let (_, s) = execute(run, &gains, &EngineOptions::default());
    assert!(!s.converged, "Fig 5 should not converge: {s:?}");
    // Linear PD + lag: τa s³ + s² + G kd s + G kp is Hurwitz iff τa < kd/kp (Routh), for all G.
    let boundary = gains.pd.kd / gains.pd.kp;
    assert!(boundary < 2.5 && boundary > 2.25);
    let pd = gains.pd;
    for &g in &[1.13, 2.5, 4.05] {
        for (tau, stable) in [(boundary * 0.95, true), (boundary * 1.05, false)] {
            let lp = ClosedLoop { plant: Plant::constant_g(g, tau), autopilot: &pd, command: Command::Constant(0.0) };
            let x0 = PlantState { theta: 0.01, ..Default::default() };
            let mut integ = Dopri5::new(Tolerances::default());
            let t_end = 600.0;
            let traj = simulate(&lp, &x0, t_end, &Convergence::regulation(), 0.1, &mut integ);
            let s = summarize(&traj);
            assert_eq!(s.converged, stable, "G = {g}, τa = {tau}: {s:?}");
        }
    }
}

#[test]
fn figs_8_to_10_compare_as_measured() {
    let gains = Gains::case_study(Variant::Paper);
    let conv = |fig: &str, kind: AutopilotKind| {
        let run = scenario::runs(fig, 1, SEED).unwrap().into_iter().find(|r| r.autopilot == kind).unwrap();
        execute(&run, &gains, &EngineOptions::default()).1.converged
    };
    // Fig 8 (τa = 0): both track.
    assert!(conv("fig8", AutopilotKind::Pd) && conv("fig8", AutopilotKind::AdaptivePd));
    // Fig 9 (τa = 0.3 s): PD tracks.
    assert!(conv("fig9", AutopilotKind::Pd));
    // Fig 10 (τa = 2.5 s): backstepping tracks, adaptive PD does not.
    assert!(conv("fig10", AutopilotKind::Backstepping));
    assert!(!conv("fig10", AutopilotKind::AdaptivePd));
}

#[test]
fn stiff_corner_reaches_1e_9_rad_with_the_synthesized_kappa() {
    // Θ̃0 = 180 deg, Q0 = 0.1 rad/s, G = 1.13, τa = 2.75 s, paper's κ: |Θ̃(60 s)| < 1e-9 rad.
    let gains = Gains::case_study(Variant::Paper);
    let bs = Backstepping { law: gains.backstepping_law() };
    // Full plant (Eq 1-Eq 6) through the case-study path, and the pitch loop alone (Eq 13-Eq 15).
    let lp = ClosedLoop { plant: Plant::constant_g(1.13, 2.75), autopilot: &bs, command: Command::Constant(0.0) };
    let x0 = PlantState { theta: std::f64::consts::PI, q: 0.1, ..Default::default() };
    let tol = Tolerances { rtol: 1e-6, atol: 1e-12, ..Tolerances::default() };
    let traj = simulate(&lp, &x0, 60.0, &Convergence::regulation(), 60.0, &mut Radau5::new(tol));
    assert!(traj.error.is_none(), "{:?}", traj.error);
    let end = traj.rows.last().unwrap();
    assert!(end[C::Theta].abs() < 1e-9, "|Θ̃(60)| = {:e}", end[C::Theta]);
    let pl = PitchLoop { plant: Plant::constant_g(1.13, 2.75), autopilot: &bs };
    let (mut t, mut x) = (0.0, [std::f64::consts::PI, 0.1, 0.0]);
    Radau5::new(tol).advance(&pl, &mut t, &mut x, 60.0).unwrap();
    assert!(x[0].abs() < 1e-9 && x.iter().all(|v| v.is_finite()), "pitch loop: {x:?}");
}
