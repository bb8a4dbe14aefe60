//! The plant: pitch-plane rigid-body dynamics (Eq 1-Eq 4) with the deflection saturation (Eq 5),
//! the electro-hydraulic actuator lag (Eq 6) and the linear-in-time lc, I, m of Eq 56.
//!
//! State layout (see [`PlantState`]): `[U, W, Q, Θ, Δ]`. With τa = 0 the actuator is ideal
//! (Δ = Δc): the Δ state is then not integrated and [`Plant::delta`] returns Δc.

use crate::nonlin::sat;
use crate::params::{check, ParamError, VehicleData};

/// Number of plant states.
pub const N_PLANT: usize = 5;
/// Index of U (axial velocity, m/s).
pub const IU: usize = 0;
/// Index of W (normal velocity, m/s).
pub const IW: usize = 1;
/// Index of Q (pitch rate, rad/s).
pub const IQ: usize = 2;
/// Index of Θ (pitch angle, rad).
pub const ITHETA: usize = 3;
/// Index of Δ (engine deflection, rad).
pub const IDELTA: usize = 4;

/// The plant's state, named.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantState {
    pub u: f64,
    pub w: f64,
    pub q: f64,
    pub theta: f64,
    pub delta: f64,
}

impl PlantState {
    pub fn to_array(&self) -> [f64; N_PLANT] {
        [self.u, self.w, self.q, self.theta, self.delta]
    }
    pub fn from_slice(x: &[f64]) -> Self {
        Self { u: x[IU], w: x[IW], q: x[IQ], theta: x[ITHETA], delta: x[IDELTA] }
    }
}

/// The plant of Eq 1-Eq 6 and Eq 56 for one vehicle: vehicle data, the (constant, uncertain) thrust
/// actually flown, and the actuator time constant actually flown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plant {
    pub vehicle: VehicleData,
    /// Tc, N (constant during the flight, section 5).
    pub thrust: f64,
    /// τa, s; 0 = ideal actuator.
    pub tau_a: f64,
}

impl Plant {
    /// The case-study vehicle (Eq 56 time variation) with the given thrust and actuator.
    pub fn time_varying(thrust: f64, tau_a: f64) -> Self {
        Self { vehicle: VehicleData::case_study(), thrust, tau_a }
    }

    /// Constant-parameter mode (Figs 3 and 6: Eq 9 and Eq 13-Eq 15 with constant G): lc = 1 m,
    /// Tc = Tc0, I = lc·Tc/G and m = mi held constant, so that lc·Tc/I = `g_value`.
    pub fn constant_g(g_value: f64, tau_a: f64) -> Self {
        let mut v = VehicleData::case_study();
        v.lc0 = 1.0;
        v.lc_rate = 0.0;
        v.i0 = v.lc0 * v.thrust_nominal / g_value;
        v.i_rate = 0.0;
        v.m_rate = 0.0;
        Self { vehicle: v, thrust: v.thrust_nominal, tau_a }
    }

    /// Refuses parameters that make the model meaningless over [0, tf].
    pub fn validate(&self) -> Result<(), ParamError> {
        self.vehicle.validate()?;
        check("thrust", self.thrust, self.thrust > 0.0, "thrust > 0 N")?;
        check("tau_a", self.tau_a, self.tau_a >= 0.0, "tau_a >= 0 s (0 = ideal actuator)")?;
        Ok(())
    }

    /// G(t) = lc(t)·Tc/I(t) (Eq 7).
    pub fn g_of_t(&self, t: f64) -> f64 {
        self.vehicle.lc(t) * self.thrust / self.vehicle.inertia(t)
    }

    /// Deflection actually applied: the actuator state, or Δc for the ideal actuator.
    pub fn delta(&self, x: &[f64], delta_c: f64) -> f64 {
        if self.tau_a > 0.0 {
            x[IDELTA]
        } else {
            delta_c
        }
    }

    /// Eq 1-Eq 4 and Eq 6: writes ẋ for state `x` and commanded deflection `delta_c`.
    pub fn derivatives(&self, t: f64, x: &[f64], delta_c: f64, dx: &mut [f64]) {
        let v = &self.vehicle;
        let (u, w, q, theta) = (x[IU], x[IW], x[IQ], x[ITHETA]);
        let d = sat(self.delta(x, delta_c), v.delta_max);
        let (sd, cd) = d.sin_cos();
        let (st, ct) = theta.sin_cos();
        let a = self.thrust / v.mass(t);
        // Eq 1: −mg cosΘ + Tc cos(sat Δ) = m(U̇ + QW)
        dx[IU] = -v.g * ct + a * cd - q * w;
        // Eq 2: −mg sinΘ + Tc sin(sat Δ) = m(Ẇ − QU)
        dx[IW] = -v.g * st + a * sd + q * u;
        // Eq 3: lc Tc sin(sat Δ) = I Q̇
        dx[IQ] = self.g_of_t(t) * sd;
        // Eq 4: Θ̇ = Q
        dx[ITHETA] = q;
        // Eq 6: Δ̇ = (Δc − Δ)/τa
        dx[IDELTA] = if self.tau_a > 0.0 { (delta_c - x[IDELTA]) / self.tau_a } else { 0.0 };
    }

    /// Analytic Jacobian of [`Plant::derivatives`] at (t, x, Δc): `(∂ẋ/∂x, ∂ẋ/∂Δc)`, rows and
    /// columns in the state order `[U, W, Q, Θ, Δ]`. At the saturation corners |Δ| = Δ̄ the
    /// one-sided derivative from outside (0) is used, as in [`Plant::pitch_partials`].
    pub fn jacobian(&self, t: f64, x: &[f64], delta_c: f64) -> ([[f64; N_PLANT]; N_PLANT], [f64; N_PLANT]) {
        let v = &self.vehicle;
        let (u, w, q, theta) = (x[IU], x[IW], x[IQ], x[ITHETA]);
        let d = self.delta(x, delta_c);
        let slope = if d.abs() < v.delta_max { 1.0 } else { 0.0 };
        let (sd, cd) = sat(d, v.delta_max).sin_cos();
        let (st, ct) = theta.sin_cos();
        let a = self.thrust / v.mass(t);
        // ∂(applied deflection)/∂x and /∂Δc.
        let mut dd = [0.0; N_PLANT];
        let mut dd_c = 0.0;
        if self.tau_a > 0.0 {
            dd[IDELTA] = slope;
        } else {
            dd_c = slope;
        }
        let mut jx = [[0.0; N_PLANT]; N_PLANT];
        let mut ju = [0.0; N_PLANT];
        let (ku, kw, kq) = (-a * sd, a * cd, self.g_of_t(t) * cd);
        jx[IU][IW] = -q;
        jx[IU][IQ] = -w;
        jx[IU][ITHETA] = v.g * st;
        jx[IW][IU] = q;
        jx[IW][IQ] = u;
        jx[IW][ITHETA] = -v.g * ct;
        jx[ITHETA][IQ] = 1.0;
        for j in 0..N_PLANT {
            jx[IU][j] += ku * dd[j];
            jx[IW][j] += kw * dd[j];
            jx[IQ][j] += kq * dd[j];
        }
        ju[IU] = ku * dd_c;
        ju[IW] = kw * dd_c;
        ju[IQ] = kq * dd_c;
        if self.tau_a > 0.0 {
            jx[IDELTA][IDELTA] = -1.0 / self.tau_a;
            ju[IDELTA] = 1.0 / self.tau_a;
        }
        (jx, ju)
    }

    /// Partial derivatives of [Q̇, Θ̇, Δ̇] with respect to (Q, Θ, Δ, Δc): the pitch/actuator
    /// block used by the stiff solver. Rows: Q̇, Δ̇. Returns (dQ̇/dΔ, dΔ̇/dΔ, dΔ̇/dΔc).
    pub fn pitch_partials(&self, t: f64, x: &[f64], delta_c: f64) -> (f64, f64, f64) {
        let dm = self.vehicle.delta_max;
        let d = self.delta(x, delta_c);
        let dsat = if d.abs() < dm { 1.0 } else { 0.0 };
        let dq_dd = self.g_of_t(t) * sat(d, dm).cos() * dsat;
        if self.tau_a > 0.0 {
            (dq_dd, -1.0 / self.tau_a, 1.0 / self.tau_a)
        } else {
            (dq_dd, 0.0, 0.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_g_mode_has_the_requested_g() {
        let p = Plant::constant_g(2.5, 0.0);
        assert!((p.g_of_t(0.0) - 2.5).abs() < 1e-12 && (p.g_of_t(300.0) - 2.5).abs() < 1e-12);
    }

    #[test]
    fn time_varying_g_follows_eq56() {
        let p = Plant::time_varying(1.15e4, 0.0);
        assert!((p.g_of_t(0.0) - 1.25).abs() < 1e-12); // G0 = lci·Tc0/Ii = 11500/9200
        let gf = 1.50025 * 1.15e4 / 4697.75;
        assert!((p.g_of_t(575.0) - gf).abs() < 1e-9);
    }

    #[test]
    fn equations_1_to_4_and_6() {
        let p = Plant::time_varying(1.15e4, 2.5);
        let x = [100.0, 5.0, 0.02, 0.3, 0.05];
        let mut dx = [0.0; N_PLANT];
        p.derivatives(10.0, &x, 0.1, &mut dx);
        let m = 4700.0 - 38.4;
        let g = p.vehicle.g;
        assert!((dx[IU] - (-g * 0.3f64.cos() + 1.15e4 / m * 0.05f64.cos() - 0.02 * 5.0)).abs() < 1e-12);
        assert!((dx[IW] - (-g * 0.3f64.sin() + 1.15e4 / m * 0.05f64.sin() + 0.02 * 100.0)).abs() < 1e-12);
        assert!((dx[IQ] - p.g_of_t(10.0) * 0.05f64.sin()).abs() < 1e-15);
        assert_eq!(dx[ITHETA], 0.02);
        assert!((dx[IDELTA] - (0.1 - 0.05) / 2.5).abs() < 1e-15);
        // saturation: a 30 deg deflection acts as 10 deg
        let xs = [0.0, 0.0, 0.0, 0.0, 30f64.to_radians()];
        p.derivatives(0.0, &xs, 0.0, &mut dx);
        assert!((dx[IQ] - 1.25 * 10f64.to_radians().sin()).abs() < 1e-14);
    }

    #[test]
    fn ideal_actuator_uses_the_command() {
        let p = Plant::time_varying(1.15e4, 0.0);
        let mut dx = [0.0; N_PLANT];
        p.derivatives(0.0, &[0.0; 5], 0.05, &mut dx);
        assert!((dx[IQ] - 1.25 * 0.05f64.sin()).abs() < 1e-15);
        assert_eq!(dx[IDELTA], 0.0);
    }

    #[test]
    fn jacobian_matches_central_differences() {
        for (tau, x, dc) in [
            (2.5, [100.0, 5.0, 0.02, 0.3, 0.05], 0.1),
            (0.0, [50.0, -3.0, -0.1, 1.2, 0.0], -0.07),
            (0.7, [10.0, 1.0, 0.3, -0.4, 0.3], 0.0), // saturated
        ] {
            let p = Plant::time_varying(1.15e4, tau);
            let (jx, ju) = p.jacobian(10.0, &x, dc);
            let f = |x: &[f64], dc: f64| {
                let mut dx = [0.0; N_PLANT];
                p.derivatives(10.0, x, dc, &mut dx);
                dx
            };
            for j in 0..=N_PLANT {
                let h = 1e-6;
                let (a, b) = if j < N_PLANT {
                    let (mut xp, mut xm) = (x, x);
                    xp[j] += h;
                    xm[j] -= h;
                    (f(&xp, dc), f(&xm, dc))
                } else {
                    (f(&x, dc + h), f(&x, dc - h))
                };
                for i in 0..N_PLANT {
                    let fd = (a[i] - b[i]) / (2.0 * h);
                    let an = if j < N_PLANT { jx[i][j] } else { ju[i] };
                    assert!((fd - an).abs() <= 1e-6 * an.abs().max(1.0), "tau {tau}: d{i}/d{j}: {an} vs {fd}");
                }
            }
        }
    }

    #[test]
    fn bad_parameters_are_refused_by_name() {
        assert_eq!(Plant::time_varying(1.15e4, -0.1).validate().unwrap_err().name, "tau_a");
        assert_eq!(Plant::time_varying(f64::NAN, 0.0).validate().unwrap_err().name, "thrust");
    }
}
