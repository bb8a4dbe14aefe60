//! The guidance command Θc(t) of the time-varying scenarios (Figs 4, 5, 7-10).
//!
//! The paper shows only "a typical guidance command" (red dashed line of Fig 4). We use a
//! smooth pitch program: the commanded pitch (measured from the local vertical, Eq 1, Eq 2) goes
//! from 10 deg at ignition to 40 deg at burn-out (tf = 575 s) with a C¹ cubic blend
//! Θc(t) = Θa + (Θb − Θa)·s²(3 − 2s), s = t/tf, so |Θ̇c| <= 1.5·30 deg/575 s = 0.078 deg/s — slow
//! compared with the autopilots, as section 5.1 assumes. In Figs 5 and 8-10 the vehicle starts at
//! Θ0 = 0, so those runs begin with a 10 deg capture of the program (the transient in which the
//! paper compares overshoot).
//!
//! The choice matters for the adaptive PD only: its gains adapt with x = [Θ, Q] itself (Eq 62),
//! so a program at larger absolute angles adapts faster. Measured with a 45 → 80 deg program, the
//! adaptive PD diverges already with τa = 0.3 s (Fig 9), where the paper reports only a worse
//! transient; PD and backstepping are insensitive to the choice.

/// Parameters of the pitch program.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchProgram {
    /// Θc(0), rad.
    pub theta_start: f64,
    /// Θc(t_end), rad.
    pub theta_end: f64,
    /// Duration of the blend, s.
    pub t_end: f64,
}

impl Default for PitchProgram {
    fn default() -> Self {
        Self { theta_start: 10f64.to_radians(), theta_end: 40f64.to_radians(), t_end: 575.0 }
    }
}

impl PitchProgram {
    /// Θc(t), rad.
    pub fn theta_c(&self, t: f64) -> f64 {
        let s = (t / self.t_end).clamp(0.0, 1.0);
        self.theta_start + (self.theta_end - self.theta_start) * s * s * (3.0 - 2.0 * s)
    }
    /// Θ̇c(t), rad/s.
    pub fn theta_c_dot(&self, t: f64) -> f64 {
        let s = t / self.t_end;
        if !(0.0..=1.0).contains(&s) {
            return 0.0;
        }
        (self.theta_end - self.theta_start) * 6.0 * s * (1.0 - s) / self.t_end
    }
}

/// What the autopilot is asked to follow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Θc constant (Figs 3 and 6: Θ̃ = Θ − Θc with Θc = 0).
    Constant(f64),
    /// The pitch program.
    Program(PitchProgram),
}

impl Command {
    pub fn theta_c(&self, t: f64) -> f64 {
        match self {
            Command::Constant(c) => *c,
            Command::Program(p) => p.theta_c(t),
        }
    }
    pub fn theta_c_dot(&self, t: f64) -> f64 {
        match self {
            Command::Constant(_) => 0.0,
            Command::Program(p) => p.theta_c_dot(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn program_is_smooth_and_slow() {
        let p = PitchProgram::default();
        assert!((p.theta_c(0.0) - 10f64.to_radians()).abs() < 1e-15);
        assert!((p.theta_c(575.0) - 40f64.to_radians()).abs() < 1e-15);
        let h = 1e-4;
        let mut max_rate: f64 = 0.0;
        for i in 1..575 {
            let t = i as f64;
            let fd = (p.theta_c(t + h) - p.theta_c(t - h)) / (2.0 * h);
            assert!((fd - p.theta_c_dot(t)).abs() < 1e-9);
            max_rate = max_rate.max(p.theta_c_dot(t).abs());
        }
        assert!(max_rate.to_degrees() < 0.1, "max rate {} deg/s", max_rate.to_degrees());
    }
}
