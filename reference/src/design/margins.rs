//! The held loop linearised at its equilibrium (z = 0, Δ = 0) and its classical margins, broken
//! at Δc — what a control engineer reads on a Nichols chart.
//!
//! Near z = 0 every sampled set of the crate is a linear state feedback Δc = −K·[Θ̃, Q, Δ]
//! (σ'(0) = 1, arcsin'(0) = 1, β*(0) = 1, the braking curve's slope −kp/kd):
//! - memory-less κ(y) = κ1·y and scheduled −κ1·(Δ − v*): K = κ1·[kp, kd, 1];
//! - the lag-aware braking set Δc = v* − κ1·(Δ − v*): K = [(1 + κ1)·kp, (1 + κ1)·kd, κ1].
//!
//! The plant from the held Δc to [Θ̃, Q, Δ] is the zero-order-hold discretisation of
//! Θ̈ = G·Δ, τa·Δ̇ = Δc − Δ with step h: x_{k+1} = Ad·x_k + Bd·u_k. Broken at Δc the loop is
//! L(z) = K·(zI − Ad)⁻¹·Bd, and z⁻¹·L(z) when Δc reaches the plant one step late (libcosim,
//! Ecos). Margins, read on a logarithmic frequency sweep ω ∈ [1e-4, π/h] rad/s ([`SWEEP`] points,
//! crossings located by linear interpolation between neighbours, the Nyquist point itself
//! included) — a floating-point reading on a grid, not a proof:
//! - **gain margin up**: 1/|L| at the crossings of the negative real axis with |L| < 1 (how much
//!   the loop gain may grow), **down**: |L| at those with |L| > 1 (how much it may shrink — the
//!   double integrator with a lagging actuator is conditionally stable);
//! - **phase margin**: 180 deg + arg L at the gain crossovers |L| = 1 (the smallest);
//! - **delay margin**: the smallest phase margin_i / crossover frequency_i over every gain
//!   crossover, in seconds and in steps of h (0 for a crossover with a negative phase margin).
//!
//! All of them mean something only for a stable closed loop; [`LoopMargins::stable`] is the
//! spectral radius test of the closed loop itself (4 states with the one-step delay).

use nalgebra::{Complex, Matrix3, Matrix4, RowVector3, Vector3};
use serde::Serialize;

/// Points of the frequency sweep.
pub const SWEEP: usize = 4000;

/// Zero-order-hold discretisation of Θ̈ = G·Δ, τa·Δ̇ = Δc − Δ with step h: (Ad, Bd), states
/// [Θ̃, Q, Δ].
pub fn zoh(g: f64, tau: f64, h: f64) -> (Matrix3<f64>, Vector3<f64>) {
    let mut m = Matrix4::zeros();
    m[(0, 1)] = h;
    m[(1, 2)] = g * h;
    m[(2, 2)] = -h / tau;
    m[(2, 3)] = h / tau;
    let e = m.exp();
    (e.fixed_view::<3, 3>(0, 0).into_owned(), Vector3::new(e[(0, 3)], e[(1, 3)], e[(2, 3)]))
}

/// The closed held loop Δc = −K·x: 3 × 3 (Gauss-Seidel: Δc applied in the step it is computed
/// for), or with the one-step delay as a 4 × 4 matrix over [Θ̃, Q, Δ, Δc_{k−1}].
pub fn closed_loop(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool) -> Matrix4<f64> {
    let (ad, bd) = zoh(g, tau, h);
    let kr = RowVector3::new(k[0], k[1], k[2]);
    let mut m = Matrix4::zeros();
    if late {
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&ad);
        m.fixed_view_mut::<3, 1>(0, 3).copy_from(&bd);
        m.fixed_view_mut::<1, 3>(3, 0).copy_from(&(-kr));
    } else {
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(ad - bd * kr));
    }
    m
}

/// Spectral radius of [`closed_loop`] (NaN counts as unstable: ∞).
pub fn spectral_radius(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool) -> f64 {
    let r = closed_loop(g, tau, h, k, late).complex_eigenvalues().iter().map(|c| c.norm()).fold(0.0, f64::max);
    if r.is_nan() {
        f64::INFINITY
    } else {
        r
    }
}

/// The margins of one (G, τa) point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LoopMargins {
    pub g: f64,
    pub tau_a: f64,
    pub h: f64,
    /// Δc one step late (z⁻¹ in the loop).
    pub late: bool,
    /// Spectral radius of the closed loop (< 1: stable).
    pub spectral_radius: f64,
    /// The closed loop is stable (spectral radius < 1).
    pub stable: bool,
    /// Upward and downward gain margins, dB (∞: no such crossing).
    pub gain_margin_up_db: f64,
    pub gain_margin_down_db: f64,
    /// Phase margin, deg (∞: |L| never crosses 1).
    pub phase_margin_deg: f64,
    /// Crossover frequency of the phase margin, rad/s.
    pub crossover: f64,
    /// Delay margin, s and in steps of h.
    pub delay_margin_s: f64,
    pub delay_margin_steps: f64,
}

impl LoopMargins {
    /// min(up, down) gain margin, dB.
    pub fn gain_margin_db(&self) -> f64 {
        self.gain_margin_up_db.min(self.gain_margin_down_db)
    }
}

/// L(e^{jωh}) = K·(e^{jωh}I − Ad)⁻¹·Bd (·e^{−jωh} when late).
pub fn loop_gain(ad: &Matrix3<f64>, bd: &Vector3<f64>, k: [f64; 3], w: f64, h: f64, late: bool) -> Complex<f64> {
    let z = Complex::from_polar(1.0, w * h);
    let a: Matrix3<Complex<f64>> = ad.map(|x| Complex::new(-x, 0.0)) + Matrix3::from_diagonal_element(z);
    let b: Vector3<Complex<f64>> = bd.map(|x| Complex::new(x, 0.0));
    let x = a.lu().solve(&b).unwrap_or_else(|| Vector3::from_element(Complex::new(f64::NAN, f64::NAN)));
    let l = x[0] * k[0] + x[1] * k[1] + x[2] * k[2];
    if late {
        l / z
    } else {
        l
    }
}

/// The frequency response on the sweep: (ω, L).
pub fn response(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool, n: usize) -> Vec<(f64, Complex<f64>)> {
    let (ad, bd) = zoh(g, tau, h);
    let (lo, hi) = (1e-4f64.ln(), (std::f64::consts::PI / h).ln());
    (0..n)
        .map(|i| {
            let w =
                if i + 1 == n { std::f64::consts::PI / h } else { (lo + (hi - lo) * i as f64 / (n - 1) as f64).exp() };
            (w, loop_gain(&ad, &bd, k, w, h, late))
        })
        .collect()
}

/// The margins at (G, τa) of the loop with feedback gains `k` (see the module doc).
pub fn margins(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool) -> LoopMargins {
    let rho = spectral_radius(g, tau, h, k, late);
    let resp = response(g, tau, h, k, late, SWEEP);
    let (mut up, mut down) = (f64::INFINITY, f64::INFINITY);
    let (mut pm, mut wc) = (f64::INFINITY, f64::NAN);
    // The delay margin is the smallest PM_i/ω_i over every crossover (not only the one with the
    // smallest phase margin).
    let mut dm = f64::INFINITY;
    for pair in resp.windows(2) {
        let ((w0, l0), (w1, l1)) = (pair[0], pair[1]);
        // Negative real axis: Im changes sign with Re < 0 (interpolated).
        if l0.im == 0.0 || l0.im * l1.im < 0.0 {
            let t = if l0.im == l1.im { 0.0 } else { l0.im / (l0.im - l1.im) };
            let re = l0.re + t * (l1.re - l0.re);
            if re < 0.0 {
                let m = -re;
                if m < 1.0 {
                    up = up.min(1.0 / m);
                } else {
                    down = down.min(m);
                }
            }
        }
        let (m0, m1) = (l0.norm() - 1.0, l1.norm() - 1.0);
        if m0 == 0.0 || m0 * m1 < 0.0 {
            let t = if m0 == m1 { 0.0 } else { m0 / (m0 - m1) };
            let l = l0 + (l1 - l0) * t;
            let w = w0 + t * (w1 - w0);
            // 180 + arg L, wrapped to (−180, 180].
            let p = (l.arg() + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI);
            let p = if p > std::f64::consts::PI { p - 2.0 * std::f64::consts::PI } else { p };
            if p.to_degrees() < pm {
                pm = p.to_degrees();
                wc = w;
            }
            if w > 0.0 {
                dm = dm.min(p.max(0.0) / w);
            }
        }
    }
    // The Nyquist point: L real there.
    if let Some(&(_, l)) = resp.last() {
        if l.re < 0.0 && l.re.abs() < 1.0 && l.im.abs() < 1e-9 * l.norm().max(1e-300) {
            up = up.min(1.0 / -l.re);
        }
    }

    let db = |x: f64| 20.0 * x.log10();
    LoopMargins {
        g,
        tau_a: tau,
        h,
        late,
        spectral_radius: rho,
        stable: rho < 1.0,
        gain_margin_up_db: db(up),
        gain_margin_down_db: db(down),
        phase_margin_deg: pm,
        crossover: wc,
        delay_margin_s: dm,
        delay_margin_steps: dm / h,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A known loop: with an ideal-ish fast actuator and PD gains the phase margin of the
    /// double integrator is atan of the PD's lead at crossover; here checked against the closed
    /// loop: scaling K by the upward gain margin puts a pole on the unit circle.
    #[test]
    fn gain_margin_is_where_the_closed_loop_turns_unstable() {
        let (g, tau, h) = (2.0, 0.3, 0.05);
        let k = [2.0, 3.0, 1.0];
        let m = margins(g, tau, h, k, false);
        println!("{m:?}");
        assert!(m.stable, "{m:?}");
        assert!(m.gain_margin_up_db.is_finite(), "{m:?}");
        let f = 10f64.powf(m.gain_margin_up_db / 20.0);
        let scaled = |s: f64| spectral_radius(g, tau, h, [k[0] * s, k[1] * s, k[2] * s], false);
        assert!(scaled(f * 0.99) < 1.0 && scaled(f * 1.01) > 1.0, "{} {}", scaled(f * 0.99), scaled(f * 1.01));
        // Delay margin: stable with ⌊dm⌋ whole steps of delay, unstable with ⌈dm⌉ + 1.
        assert!(m.delay_margin_steps > 1.0, "{m:?}");
        assert!(margins(g, tau, h, k, true).stable);
        let d_lo = m.delay_margin_steps.floor() as usize;
        assert!(delayed_radius(g, tau, h, k, d_lo) < 1.0, "{m:?}");
        assert!(delayed_radius(g, tau, h, k, d_lo + 2) > 1.0, "{m:?}");
    }

    /// Spectral radius of the held loop with `d` whole steps of delay on Δc (states [x, u_{k−1}, …,
    /// u_{k−d}]).
    fn delayed_radius(g: f64, tau: f64, h: f64, k: [f64; 3], d: usize) -> f64 {
        let (ad, bd) = zoh(g, tau, h);
        let n = 3 + d;
        let mut m = nalgebra::DMatrix::<f64>::zeros(n, n);
        for i in 0..3 {
            for j in 0..3 {
                m[(i, j)] = ad[(i, j)];
            }
        }
        if d == 0 {
            for i in 0..3 {
                for j in 0..3 {
                    m[(i, j)] -= bd[i] * k[j];
                }
            }
        } else {
            // x_{k+1} = Ad x + Bd u_{k−d}; u_k = −K x_k shifts in.
            for i in 0..3 {
                m[(i, n - 1)] = bd[i];
            }
            for j in 0..3 {
                m[(3, j)] = -k[j];
            }
            for r in 4..n {
                m[(r, r - 1)] = 1.0;
            }
        }
        m.complex_eigenvalues().iter().map(|c| c.norm()).fold(0.0, f64::max)
    }

    /// The downward gain margin of a conditionally stable loop: τa·kp/kd > 1 + κ1 makes a small
    /// gain unstable (Routh on τa s³ + (1 + k3) s² + G k2 s + G k1).
    #[test]
    fn downward_margin_of_a_conditionally_stable_loop() {
        let (g, tau, h) = (1.13, 2.75, 0.01);
        let (kp, kd, k1) = (0.43, 0.99, 10.0);
        let k = [(1.0 + k1) * kp, (1.0 + k1) * kd, k1];
        let m = margins(g, tau, h, k, false);
        println!("{m:?}");
        let f = 10f64.powf(-m.gain_margin_down_db / 20.0);
        assert!(f < 1.0 && f > 0.0, "{m:?}");
        let scaled = |s: f64| spectral_radius(g, tau, h, [k[0] * s, k[1] * s, k[2] * s], false);
        assert!(scaled(f * 1.02) < 1.0 && scaled(f * 0.98) > 1.0, "{} {}", scaled(f * 1.02), scaled(f * 0.98));
    }
}
