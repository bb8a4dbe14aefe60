//! The three autopilots of the paper: PD (Eq 8), robust backstepping (Eq 34, Eq 35, Eq 47, Eq 54, Eq 55) and
//! the adaptive PD / MRAC comparison controller (Eq 60-Eq 62).
//!
//! An autopilot sees the measurements Θ, Q, Δ and the command Θc, may carry states of its own
//! (the MRAC gains and reference model), and returns the commanded deflection Δc.

mod adaptive_pd;
mod backstepping;
mod pd;

pub use adaptive_pd::{AdaptivePd, AdaptivePdDesign};
pub use backstepping::{
    limit_command, Backstepping, BacksteppingLaw, BrakingBackstepping, LimitedBackstepping, ScheduledBackstepping,
};
pub use pd::{lyapunov_eq10, Pd};

/// What the autopilot measures at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    pub t: f64,
    /// Θ, rad.
    pub theta: f64,
    /// Q, rad/s.
    pub q: f64,
    /// Δ, rad (the actuator's output).
    pub delta: f64,
    /// Θc, rad.
    pub theta_c: f64,
}

/// A control law Δc = k(measurement, own states).
pub trait Autopilot {
    /// Short name (`pd`, `backstepping`, `adaptive-pd`).
    fn name(&self) -> &'static str;
    /// Number of internal states.
    fn n_states(&self) -> usize {
        0
    }
    /// Initial internal states given the first measurement.
    fn init_states(&self, _m: &Measurement, _xs: &mut [f64]) {}
    /// Commanded deflection Δc, rad.
    fn command(&self, m: &Measurement, xs: &[f64]) -> f64;
    /// Time derivatives of the internal states.
    fn state_derivatives(&self, _m: &Measurement, _xs: &[f64], _dxs: &mut [f64]) {}
    /// ∂Δc/∂(Θ, Q, Δ) when the law is memory-less and differentiable (used by the stiff solver).
    fn command_gradient(&self, _m: &Measurement) -> Option<[f64; 3]> {
        None
    }
}
