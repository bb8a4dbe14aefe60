//! Integrators for the closed loops: fixed-step RK4, adaptive Dormand–Prince 5(4), and an implicit
//! stiff solver with error control (Radau IIA, 3 stages, order 5) that survives the paper's κ.
//!
//! All of them advance an [`OdeSystem`] given as a plain right-hand side (and, optionally, its
//! Jacobian) on a state slice, so the same model code serves the reference simulations and,
//! later, Model Exchange FMUs.

use nalgebra::DMatrix;

mod dopri5;
mod radau5;
mod rk4;

pub use dopri5::Dopri5;
pub use radau5::Radau5;
pub use rk4::Rk4;

/// ẋ = f(t, x).
pub trait OdeSystem {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Writes f(t, x) into `dx`.
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]);
    /// Writes ∂f/∂x into `jac` (dim × dim) and returns true; the default returns false, and the
    /// caller then builds the Jacobian by finite differences.
    fn jacobian(&self, _t: f64, _x: &[f64], _jac: &mut DMatrix<f64>) -> bool {
        false
    }
}

/// Error-control settings of the adaptive integrators.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    pub rtol: f64,
    pub atol: f64,
    /// Largest step, s (0 = unbounded).
    pub h_max: f64,
    /// First step, s (0 = chosen automatically).
    pub h_init: f64,
    /// Maximum number of accepted+rejected steps per `advance` call.
    pub max_steps: usize,
}

impl Default for Tolerances {
    fn default() -> Self {
        Self { rtol: 1e-8, atol: 1e-10, h_max: 0.0, h_init: 0.0, max_steps: 1_000_000 }
    }
}

/// Work counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    pub accepted: usize,
    pub rejected: usize,
    pub rhs_evals: usize,
    pub jac_evals: usize,
    pub lu_decomps: usize,
}

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// The step size fell below what floating point can resolve at time `t`.
    #[error("step size {h:e} s too small at t = {t} s")]
    StepTooSmall { t: f64, h: f64 },
    /// `max_steps` steps were taken without reaching the end time.
    #[error("{steps} steps taken without reaching the end; stopped at t = {t} s")]
    TooManySteps { t: f64, steps: usize },
    /// The state or its derivative became NaN or infinite at time `t`.
    #[error("state became non-finite at t = {t} s")]
    NonFinite { t: f64 },
    /// Newton iteration of the implicit method failed repeatedly at `t`.
    #[error("Newton iteration failed at t = {t} s (h = {h:e} s)")]
    NewtonFailed { t: f64, h: f64 },
}

/// An integrator that carries its own state between calls (last step size, counters), so that a
/// simulation can be advanced interval by interval — an output grid, or a co-simulation step.
pub trait Integrator {
    /// Advances `x` from `*t` to `t_end` (exactly), updating `*t`.
    fn advance(&mut self, sys: &dyn OdeSystem, t: &mut f64, x: &mut [f64], t_end: f64) -> Result<(), SolveError> {
        self.advance_observed(sys, t, x, t_end, &mut |_, _| {})
    }
    /// [`Integrator::advance`], calling `on_step(t, x)` after every accepted step with the new
    /// time and state (the last call at `t_end`): what a run's extremes are measured on
    /// ([`crate::sim::RunExtremes`]), independently of the intervals `advance` is called for.
    fn advance_observed(
        &mut self,
        sys: &dyn OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        on_step: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<(), SolveError>;
    /// Work done so far.
    fn stats(&self) -> Stats;
    /// Forgets the step-size history (e.g. after a discontinuity).
    fn reset(&mut self);
    /// Starts a new segment with a possibly different system (a new held input): keeps the
    /// proposed step size, forgets everything else (controller memory, cached Jacobians). This
    /// is exactly what a fresh integrator seeded with the last proposed step size does — what
    /// the FMUs do in each `doStep` — so a reference loop calling `restart` reproduces them.
    fn restart(&mut self);
}

/// Finite-difference Jacobian (forward differences, scaled increments).
pub fn fd_jacobian(sys: &dyn OdeSystem, t: f64, x: &[f64], f0: &[f64], jac: &mut DMatrix<f64>) {
    let n = x.len();
    let mut xp = x.to_vec();
    let mut fp = vec![0.0; n];
    for j in 0..n {
        let h = f64::EPSILON.sqrt() * x[j].abs().max(1e-5);
        xp[j] = x[j] + h;
        let h = xp[j] - x[j];
        sys.rhs(t, &xp, &mut fp);
        for i in 0..n {
            jac[(i, j)] = (fp[i] - f0[i]) / h;
        }
        xp[j] = x[j];
    }
}

/// Weighted RMS norm used for error control: sqrt(mean((e_i / (atol + rtol·scale_i))²)).
pub(crate) fn err_norm(e: &[f64], x0: &[f64], x1: &[f64], tol: &Tolerances) -> f64 {
    let n = e.len().max(1);
    let s: f64 = e
        .iter()
        .zip(x0.iter().zip(x1))
        .map(|(ei, (a, b))| {
            let sc = tol.atol + tol.rtol * a.abs().max(b.abs());
            (ei / sc).powi(2)
        })
        .sum();
    (s / n as f64).sqrt()
}
