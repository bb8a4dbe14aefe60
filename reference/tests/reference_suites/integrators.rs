//! Accuracy, order and robustness of the integrators in `lv_reference::integrate`.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lv_reference::integrate::*;
use nalgebra::DMatrix;
use std::f64::consts::PI;

// ---------------------------------------------------------------------------------------------
// Test systems
// ---------------------------------------------------------------------------------------------

/// Linear oscillator x'' = −ω² x, state [x, v]; exact: x = cos ωt, v = −ω sin ωt from [1, 0].
struct Oscillator {
    omega: f64,
}

impl Oscillator {
    fn exact(&self, t: f64) -> [f64; 2] {
        [(self.omega * t).cos(), -self.omega * (self.omega * t).sin()]
    }
}

impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = -self.omega * self.omega * x[0];
    }
}

/// Van der Pol, x' = y, y' = μ (1 − x²) y − x, with analytic Jacobian (period ≈ 1.614 μ).
struct VanDerPol {
    mu: f64,
}

impl OdeSystem for VanDerPol {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = x[1];
        dx[1] = self.mu * (1.0 - x[0] * x[0]) * x[1] - x[0];
    }
    fn jacobian(&self, _t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        jac[(0, 0)] = 0.0;
        jac[(0, 1)] = 1.0;
        jac[(1, 0)] = -2.0 * self.mu * x[0] * x[1] - 1.0;
        jac[(1, 1)] = self.mu * (1.0 - x[0] * x[0]);
        true
    }
}

/// Robertson's chemical kinetics; no analytic Jacobian (exercises the finite differences).
struct Robertson;

impl OdeSystem for Robertson {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, _t: f64, y: &[f64], dy: &mut [f64]) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[2] = 3e7 * y[1] * y[1];
        dy[1] = -dy[0] - dy[2];
    }
}

/// The stiff corner: launch-vehicle pitch loop with robust backstepping, gains up to 1e98.
/// x = [θ_t, q, δ].
struct Corner {
    g: f64,
    tau_a: f64,
    delta_max: f64,
    kp: f64,
    kd: f64,
    kappa: [f64; 10],
}

impl Corner {
    fn new() -> Self {
        Self {
            g: 1.13,
            tau_a: 2.75,
            delta_max: 0.174533,
            kp: 0.43,
            kd: 0.99,
            kappa: [1.99e11, 1.58e21, 7.23e30, 7.71e40, 5.51e50, 2.84e60, 1.17e70, 3.90e79, 8.64e88, 1.08e98],
        }
    }
    fn sigma(&self, r: f64) -> f64 {
        let s = self.delta_max.sin();
        2.0 * s / PI * (PI * r / (2.0 * s)).atan()
    }
    fn sigma_prime(&self, r: f64) -> f64 {
        let u = PI * r / (2.0 * self.delta_max.sin());
        1.0 / (1.0 + u * u)
    }
    /// κ(y) and κ'(y).
    fn kappa(&self, y: f64) -> (f64, f64) {
        let a = y.abs();
        let (mut k, mut dk, mut p) = (0.0, 0.0, 1.0); // p = |y|^(i−1)
        for (i, ki) in self.kappa.iter().enumerate() {
            dk += (i + 1) as f64 * ki * p;
            p *= a;
            k += ki * p;
        }
        (k * y.signum(), dk)
    }
    fn y(&self, x: &[f64]) -> f64 {
        let b = (1.0 + x[0] * x[0] + x[1] * x[1]).powi(2);
        b * (x[2] + self.sigma(self.kp * x[0] + self.kd * x[1]).asin())
    }
}

impl OdeSystem for Corner {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        let (k, _) = self.kappa(self.y(x));
        dx[0] = x[1];
        dx[1] = self.g * x[2].clamp(-self.delta_max, self.delta_max).sin();
        dx[2] = (-k - x[2]) / self.tau_a;
    }
    fn jacobian(&self, _t: f64, x: &[f64], jac: &mut DMatrix<f64>) -> bool {
        let (th, q, d) = (x[0], x[1], x[2]);
        let z2 = 1.0 + th * th + q * q;
        let b = z2 * z2;
        let r = self.kp * th + self.kd * q;
        let sg = self.sigma(r);
        let v = sg.asin();
        let vp = self.sigma_prime(r) / (1.0 - sg * sg).sqrt();
        let (_, dk) = self.kappa(b * (d + v));
        let dy_dth = 4.0 * th * z2 * (d + v) + b * vp * self.kp;
        let dy_dq = 4.0 * q * z2 * (d + v) + b * vp * self.kd;
        jac.fill(0.0);
        jac[(0, 1)] = 1.0;
        jac[(1, 2)] = if d.abs() < self.delta_max { self.g * d.cos() } else { 0.0 };
        jac[(2, 0)] = -dk * dy_dth / self.tau_a;
        jac[(2, 1)] = -dk * dy_dq / self.tau_a;
        jac[(2, 2)] = (-dk * b - 1.0) / self.tau_a;
        true
    }
}

/// A right-hand side that becomes NaN for x > 1.
struct Blowup;

impl OdeSystem for Blowup {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = if x[0] > 1.0 { f64::NAN } else { 1.0 };
    }
}

fn run(integ: &mut dyn Integrator, sys: &dyn OdeSystem, x0: &[f64], t0: f64, t1: f64) -> Vec<f64> {
    let mut t = t0;
    let mut x = x0.to_vec();
    integ.advance(sys, &mut t, &mut x, t1).expect("integration failed");
    assert_eq!(t, t1, "advance must end exactly at t_end");
    x
}

fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------------------
// RK4
// ---------------------------------------------------------------------------------------------

#[test]
fn rk4_is_fourth_order_on_the_oscillator() {
    let sys = Oscillator { omega: 2.0 };
    let t1 = 5.0;
    let errs: Vec<f64> = [0.02, 0.01, 0.005]
        .iter()
        .map(|&h| {
            let mut rk = Rk4::new(h);
            let x = run(&mut rk, &sys, &[1.0, 0.0], 0.0, t1);
            max_err(&x, &sys.exact(t1))
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}, errors {errs:?}");
    }
    assert!(errs[1] < 1e-6 && errs[1] > 1e-9, "error at h = 0.01: {}", errs[1]);
}

#[test]
fn rk4_shortens_the_last_step_and_counts_steps() {
    let sys = Oscillator { omega: 1.0 };
    let mut rk = Rk4::new(0.1);
    let x = run(&mut rk, &sys, &[1.0, 0.0], 0.0, 1.05);
    // 10 full steps and one of 0.05.
    assert_eq!(rk.stats().accepted, 11);
    assert_eq!(rk.stats().rhs_evals, 44);
    assert!(max_err(&x, &sys.exact(1.05)) < 1e-6);
    // A span that is a multiple of h up to rounding takes no sliver step.
    let mut rk = Rk4::new(0.1);
    run(&mut rk, &sys, &[1.0, 0.0], 0.0, 0.3);
    assert_eq!(rk.stats().accepted, 3);
}

#[test]
fn rk4_integrates_backwards() {
    let sys = Oscillator { omega: 1.0 };
    let mut rk = Rk4::new(0.01);
    let x = run(&mut rk, &sys, &sys.exact(2.0), 2.0, 0.0);
    assert!(max_err(&x, &[1.0, 0.0]) < 1e-8, "{x:?}");
}

// ---------------------------------------------------------------------------------------------
// Dormand–Prince 5(4)
// ---------------------------------------------------------------------------------------------

#[test]
fn dopri5_is_fifth_order_with_fixed_steps() {
    // Tolerances so loose that every step is accepted, and h_init = h_max = h: fixed steps.
    let sys = Oscillator { omega: 2.0 };
    let t1 = 5.0;
    let errs: Vec<f64> = [0.05, 0.025, 0.0125]
        .iter()
        .map(|&h| {
            let tol = Tolerances { rtol: 1e6, atol: 1e6, h_max: h, h_init: h, ..Tolerances::default() };
            let mut dp = Dopri5::new(tol);
            let x = run(&mut dp, &sys, &[1.0, 0.0], 0.0, t1);
            assert_eq!(dp.stats().rejected, 0);
            assert_eq!(dp.stats().accepted, (t1 / h).round() as usize);
            max_err(&x, &sys.exact(t1))
        })
        .collect();
    for w in errs.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 5.0).abs() < 0.25, "observed order {order}, errors {errs:?}");
    }
}

#[test]
fn dopri5_error_follows_the_tolerance() {
    let sys = Oscillator { omega: 2.0 };
    let t1 = 10.0 * PI; // ten periods
    let mut prev = f64::INFINITY;
    for &rtol in &[1e-5, 1e-7, 1e-9, 1e-11] {
        let tol = Tolerances { rtol, atol: rtol * 1e-2, ..Tolerances::default() };
        let mut dp = Dopri5::new(tol);
        let x = run(&mut dp, &sys, &[1.0, 0.0], 0.0, t1);
        let err = max_err(&x, &sys.exact(t1));
        // Global error within a modest multiple of the tolerance, and decreasing with it.
        assert!(err < 50.0 * rtol, "rtol {rtol:e}: error {err:e}");
        assert!(err < prev, "rtol {rtol:e}: error {err:e} not below {prev:e}");
        prev = err;
        let st = dp.stats();
        // FSAL: 6 evaluations per step after the first (+1 first, +1 initial-step heuristic).
        assert_eq!(st.rhs_evals, 6 * (st.accepted + st.rejected) + 2);
    }
}

#[test]
fn dopri5_keeps_its_step_between_calls() {
    let sys = Oscillator { omega: 1.0 };
    let tol = Tolerances { rtol: 1e-8, atol: 1e-10, ..Tolerances::default() };
    let mut dp = Dopri5::new(tol);
    let mut t = 0.0;
    let mut x = vec![1.0, 0.0];
    dp.advance(&sys, &mut t, &mut x, 1.0).unwrap();
    let h1 = dp.step_size();
    let before = dp.stats();
    dp.advance(&sys, &mut t, &mut x, 2.0).unwrap();
    let after = dp.stats();
    assert!(h1 > 0.01, "step after 1 s: {h1}");
    // No new initial-step heuristic; the first stage is evaluated afresh (one evaluation), since
    // `advance` may be handed another system (a new held input) than last time.
    let steps = (after.accepted + after.rejected) - (before.accepted + before.rejected);
    assert_eq!(after.rhs_evals - before.rhs_evals, 6 * steps + 1);
    assert!(max_err(&x, &sys.exact(2.0)) < 1e-7);
}

// ---------------------------------------------------------------------------------------------
// Radau IIA
// ---------------------------------------------------------------------------------------------

#[test]
fn radau5_is_accurate_on_the_oscillator() {
    let sys = Oscillator { omega: 2.0 };
    let t1 = 10.0 * PI;
    let mut prev = f64::INFINITY;
    for &rtol in &[1e-5, 1e-7, 1e-9] {
        let mut r5 = Radau5::new(Tolerances { rtol, atol: rtol * 1e-2, ..Tolerances::default() });
        let x = run(&mut r5, &sys, &[1.0, 0.0], 0.0, t1);
        let err = max_err(&x, &sys.exact(t1));
        assert!(err < 100.0 * rtol, "rtol {rtol:e}: error {err:e}");
        assert!(err < prev);
        prev = err;
        // Finite-difference Jacobian: n rhs evaluations per Jacobian are counted.
        assert!(r5.stats().rhs_evals >= 2 * r5.stats().jac_evals);
    }
}

#[test]
fn radau5_van_der_pol_mu_1000_matches_a_tight_reference() {
    let sys = VanDerPol { mu: 1000.0 };
    let x0 = [2.0, 0.0];
    let t1 = 3000.0; // almost two periods (≈ 1614 each), through three fast jumps
    let mut tight = Radau5::new(Tolerances { rtol: 1e-11, atol: 1e-11, ..Tolerances::default() });
    let x_ref = run(&mut tight, &sys, &x0, 0.0, t1);
    let mut r5 = Radau5::new(Tolerances { rtol: 1e-6, atol: 1e-6, ..Tolerances::default() });
    let x = run(&mut r5, &sys, &x0, 0.0, t1);
    let st = r5.stats();
    assert!(st.accepted < 2000, "{st:?}");
    assert!(st.lu_decomps > 0 && st.jac_evals > 0);
    let err = (x[0] - x_ref[0]).abs();
    assert!(err < 1e-3 * x_ref[0].abs().max(1.0), "x = {x:?}, reference {x_ref:?}");

    // Independent check of the reference on the slow, moderately stiff start (|λ| ≈ 3000), where
    // the explicit method is still practical.
    let mut dp = Dopri5::new(Tolerances { rtol: 1e-11, atol: 1e-11, ..Tolerances::default() });
    let x_dp = run(&mut dp, &sys, &x0, 0.0, 2.0);
    let mut r5 = Radau5::new(Tolerances { rtol: 1e-10, atol: 1e-10, ..Tolerances::default() });
    let x_r5 = run(&mut r5, &sys, &x0, 0.0, 2.0);
    assert!(max_err(&x_dp, &x_r5) < 1e-8, "DP5 {x_dp:?} vs Radau5 {x_r5:?}");
}

#[test]
fn radau5_robertson_conserves_mass_and_matches_a_tight_reference() {
    let y0 = [1.0, 0.0, 0.0];
    let t1 = 40.0;
    let mut tight = Radau5::new(Tolerances { rtol: 1e-11, atol: 1e-14, ..Tolerances::default() });
    let y_ref = run(&mut tight, &Robertson, &y0, 0.0, t1);
    // Known values (Hairer & Wanner's test set): y(40) = (0.7158, 9.185e-6, 0.2842).
    assert!(
        (y_ref[0] - 0.7158).abs() < 1e-4 && (y_ref[1] - 9.185e-6).abs() < 1e-8 && (y_ref[2] - 0.2842).abs() < 1e-4,
        "{y_ref:?}"
    );
    let mut r5 = Radau5::new(Tolerances { rtol: 1e-6, atol: 1e-10, ..Tolerances::default() });
    let y = run(&mut r5, &Robertson, &y0, 0.0, t1);
    for i in 0..3 {
        assert!((y[i] - y_ref[i]).abs() <= 1e-4 * y_ref[i].abs() + 1e-10, "component {i}: {y:?} vs {y_ref:?}");
    }
    assert!(r5.stats().accepted < 300, "{:?}", r5.stats());
    // Long run: Runge–Kutta methods keep the linear invariant y1 + y2 + y3 = 1.
    let mut t = t1;
    let mut y = y;
    r5.advance(&Robertson, &mut t, &mut y, 4e10).unwrap();
    assert!((y.iter().sum::<f64>() - 1.0).abs() < 1e-12, "{y:?}");
    assert!(y.iter().all(|v| *v > -1e-12) && y[0] < 1e-3, "{y:?}");
}

fn corner_tolerances() -> Tolerances {
    Tolerances { rtol: 1e-6, atol: 1e-10, ..Tolerances::default() }
}

#[test]
fn corner_analytic_jacobian_matches_finite_differences() {
    let sys = Corner::new();
    // Points near the slow manifold (y small, so κ' is moderate and differences are meaningful).
    for &(th, q) in &[(PI, 0.1), (1.0, -0.5), (0.01, 0.02), (-0.3, 0.2)] {
        let v = sys.sigma(sys.kp * th + sys.kd * q).asin();
        let x = [th, q, -v + 1e-13];
        let mut ja = DMatrix::zeros(3, 3);
        assert!(sys.jacobian(0.0, &x, &mut ja));
        let mut f0 = vec![0.0; 3];
        sys.rhs(0.0, &x, &mut f0);
        // Central differences with steps that keep y = B·(δ + v) on one side of 0, where κ is
        // smooth: |Δy| = |y|/10, with ∂y/∂x_j itself from differences of the (smooth) y.
        let y0 = sys.y(&x);
        for j in 0..3 {
            let (mut xa, mut xb) = (x.to_vec(), x.to_vec());
            xa[j] += 1e-7;
            xb[j] -= 1e-7;
            let dy = (sys.y(&xa) - sys.y(&xb)) / (xa[j] - xb[j]);
            let h = 0.1 * y0.abs() / dy.abs();
            let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
            xp[j] += h;
            xm[j] -= h;
            let h2 = xp[j] - xm[j];
            let (mut fp, mut fm) = (vec![0.0; 3], vec![0.0; 3]);
            sys.rhs(0.0, &xp, &mut fp);
            sys.rhs(0.0, &xm, &mut fm);
            for i in 0..3 {
                let fd = (fp[i] - fm[i]) / h2;
                let row_max = (0..3).map(|c| ja[(i, c)].abs()).fold(0.0, f64::max);
                let tol = 2e-3 * row_max + 8.0 * f64::EPSILON * f0[i].abs().max(1.0) / h2;
                assert!((fd - ja[(i, j)]).abs() <= tol, "∂f{i}/∂x{j} at {x:?}: analytic {} vs fd {fd}", ja[(i, j)]);
            }
        }
    }
}

#[test]
fn radau5_stiff_corner_reaches_the_origin() {
    let sys = Corner::new();
    let mut r5 = Radau5::new(corner_tolerances());
    let x = run(&mut r5, &sys, &[PI, 0.1, 0.0], 0.0, 60.0);
    assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
    assert!(x[0].abs() < 1e-9, "θ_t(60) = {}", x[0]);
    assert!(x[1].abs() < 1e-9 && x[2].abs() < 1e-9, "{x:?}");
    let st = r5.stats();
    assert!(st.accepted > 100 && st.accepted < 20_000, "{st:?}");
    assert!(st.jac_evals > 0 && st.lu_decomps > 0 && st.rhs_evals > st.accepted);
    // The loop turned the vehicle: θ_t left π early on (checked at 10 s).
    let mut r5 = Radau5::new(corner_tolerances());
    let x10 = run(&mut r5, &sys, &[PI, 0.1, 0.0], 0.0, 10.0);
    assert!(x10[0].abs() < 1.0, "θ_t(10) = {}", x10[0]);
}

#[test]
fn radau5_stiff_corner_first_step_is_finite() {
    // f at the initial point is ~4e110 in the δ row: the first-step heuristic must not overflow.
    let sys = Corner::new();
    let mut r5 = Radau5::new(corner_tolerances());
    let mut t = 0.0;
    let mut x = vec![PI, 0.1, 0.0];
    r5.advance(&sys, &mut t, &mut x, 1e-100).unwrap();
    let h = r5.step_size();
    assert!(h.is_finite() && h > 0.0 && h < 1e-90, "first steps: h = {h:e}");
    assert!(x.iter().all(|v| v.is_finite()));
}

// ---------------------------------------------------------------------------------------------
// Output grids: many `advance` calls end where one does
// ---------------------------------------------------------------------------------------------

fn grid_vs_single(
    make: &dyn Fn() -> Box<dyn Integrator>,
    sys: &dyn OdeSystem,
    x0: &[f64],
    t1: f64,
    n_out: usize,
    rel: f64,
) {
    let mut one = make();
    let x_one = run(one.as_mut(), sys, x0, 0.0, t1);
    let mut grid = make();
    let mut t = 0.0;
    let mut x = x0.to_vec();
    for k in 1..=n_out {
        let tk = t1 * k as f64 / n_out as f64;
        grid.advance(sys, &mut t, &mut x, tk).unwrap();
        assert_eq!(t, tk);
    }
    for i in 0..x.len() {
        let d = (x[i] - x_one[i]).abs();
        assert!(d <= rel * (1.0 + x_one[i].abs()), "component {i}: grid {x:?} vs single {x_one:?}");
    }
}

#[test]
fn output_grid_gives_the_same_end_state() {
    let osc = Oscillator { omega: 2.0 };
    // RK4 with a grid that is a multiple of h: identical steps.
    grid_vs_single(&|| Box::new(Rk4::new(0.01)), &osc, &[1.0, 0.0], 5.0, 50, 1e-12);
    let tol = Tolerances { rtol: 1e-9, atol: 1e-12, ..Tolerances::default() };
    grid_vs_single(&|| Box::new(Dopri5::new(tol)), &osc, &[1.0, 0.0], 5.0, 37, 1e-7);
    grid_vs_single(&|| Box::new(Radau5::new(tol)), &osc, &[1.0, 0.0], 5.0, 37, 1e-6);
    let vdp = VanDerPol { mu: 1000.0 };
    let tol = Tolerances { rtol: 1e-7, atol: 1e-7, ..Tolerances::default() };
    grid_vs_single(&|| Box::new(Radau5::new(tol)), &vdp, &[2.0, 0.0], 3000.0, 300, 1e-3);
    // The stiff corner on a 0.1 s grid.
    let corner = Corner::new();
    let mut r5 = Radau5::new(corner_tolerances());
    let mut t = 0.0;
    let mut x = vec![PI, 0.1, 0.0];
    for k in 1..=600 {
        r5.advance(&corner, &mut t, &mut x, k as f64 * 0.1).unwrap();
    }
    assert!(x[0].abs() < 1e-9, "grid: θ_t(60) = {}", x[0]);
    let mut one = Radau5::new(corner_tolerances());
    let x_one = run(&mut one, &corner, &[PI, 0.1, 0.0], 0.0, 60.0);
    assert!(max_err(&x, &x_one) < 1e-9, "{x:?} vs {x_one:?}");
}

// ---------------------------------------------------------------------------------------------
// Errors instead of panics
// ---------------------------------------------------------------------------------------------

#[test]
fn errors_are_reported() {
    let tol = Tolerances::default();
    for mut integ in
        [Box::new(Rk4::new(0.1)) as Box<dyn Integrator>, Box::new(Dopri5::new(tol)), Box::new(Radau5::new(tol))]
    {
        let mut t = 0.0;
        let mut x = vec![0.0];
        let e = integ.advance(&Blowup, &mut t, &mut x, 5.0).unwrap_err();
        assert!(
            matches!(
                e,
                SolveError::NonFinite { .. } | SolveError::StepTooSmall { .. } | SolveError::NewtonFailed { .. }
            ),
            "{e}"
        );
        assert!(t < 2.0 && x[0].is_finite(), "t = {t}, x = {x:?}");
    }
    let tol = Tolerances { max_steps: 10, ..Tolerances::default() };
    let mut dp = Dopri5::new(tol);
    let mut t = 0.0;
    let mut x = vec![1.0, 0.0];
    let e = dp.advance(&Oscillator { omega: 50.0 }, &mut t, &mut x, 100.0).unwrap_err();
    assert!(matches!(e, SolveError::TooManySteps { steps: 10, .. }), "{e}");
    let mut r5 = Radau5::new(tol);
    let e = r5.advance(&VanDerPol { mu: 1000.0 }, &mut 0.0, &mut [2.0, 0.0], 3000.0).unwrap_err();
    assert!(matches!(e, SolveError::TooManySteps { .. }), "{e}");
    let mut rk = Rk4::new(0.0);
    assert!(matches!(rk.advance(&Blowup, &mut 0.0, &mut [0.0], 1.0), Err(SolveError::StepTooSmall { .. })));
}

#[test]
fn reset_forgets_the_step() {
    let sys = Oscillator { omega: 1.0 };
    let mut r5 = Radau5::new(Tolerances::default());
    run(&mut r5, &sys, &[1.0, 0.0], 0.0, 1.0);
    assert!(r5.step_size() > 0.0);
    r5.reset();
    assert_eq!(r5.step_size(), 0.0);
    let mut dp = Dopri5::new(Tolerances::default());
    run(&mut dp, &sys, &[1.0, 0.0], 0.0, 1.0);
    dp.reset();
    assert_eq!(dp.step_size(), 0.0);
}

/// A system whose right-hand side is a held input: ẋ = u.
struct Held {
    u: f64,
}

impl OdeSystem for Held {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&self, _t: f64, _x: &[f64], dx: &mut [f64]) {
        dx[0] = self.u;
    }
}

#[test]
fn dopri5_does_not_reuse_a_derivative_of_another_system() {
    // A sampled loop hands `advance` a new held input each step: the first stage must see it.
    let mut dp = Dopri5::new(Tolerances::default());
    let (mut t, mut x) = (0.0, vec![0.0]);
    dp.advance(&Held { u: 1.0 }, &mut t, &mut x, 1.0).unwrap();
    dp.advance(&Held { u: -3.0 }, &mut t, &mut x, 2.0).unwrap();
    assert!((x[0] - (1.0 - 3.0)).abs() < 1e-12, "x(2) = {}", x[0]);
}
