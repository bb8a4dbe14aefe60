use super::{Autopilot, Measurement};
use nalgebra::{Matrix2, Vector2};

/// Design data of the adaptive PD (MRAC) comparison controller of section 5.3.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptivePdDesign {
    /// ζm of the reference model.
    pub zeta_m: f64,
    /// ωm of the reference model, rad/s.
    pub omega_m: f64,
    /// Q of the Lyapunov equation P Am + Amᵀ P = −Q.
    pub q_lyap: Matrix2<f64>,
    /// ΓK (symmetric positive definite).
    pub gamma_k: Matrix2<f64>,
    /// ΓL > 0.
    pub gamma_l: f64,
    /// G used to initialise Ka(0), La(0): G0 = lci·Tc0/Ii.
    pub g0: f64,
}

impl AdaptivePdDesign {
    /// Section 5.3: ζm = 0.8, ωm = 0.7 rad/s, Q = I, ΓK = 10 I, ΓL = 10, G0 = 1·1.15e4/9200.
    pub fn case_study() -> Self {
        Self {
            zeta_m: 0.8,
            omega_m: 0.7,
            q_lyap: Matrix2::identity(),
            gamma_k: Matrix2::identity() * 10.0,
            gamma_l: 10.0,
            g0: 1.0 * 1.15e4 / 9200.0,
        }
    }
    /// Am of the reference model ẋm = Am xm + Bm Θc.
    pub fn am(&self) -> Matrix2<f64> {
        Matrix2::new(0.0, 1.0, -self.omega_m.powi(2), -2.0 * self.zeta_m * self.omega_m)
    }
    /// Bm of the reference model.
    pub fn bm(&self) -> Vector2<f64> {
        Vector2::new(0.0, self.omega_m.powi(2))
    }
    /// P solving P Am + Amᵀ P = −Q (closed form for the companion-form Am).
    pub fn p(&self) -> Matrix2<f64> {
        let a = self.omega_m.powi(2);
        let b = 2.0 * self.zeta_m * self.omega_m;
        let (q11, q12, q22) = (self.q_lyap[(0, 0)], self.q_lyap[(0, 1)], self.q_lyap[(1, 1)]);
        let p12 = q11 / (2.0 * a);
        let p22 = (p12 + q22 / 2.0) / b;
        let p11 = -q12 + b * p12 + a * p22;
        Matrix2::new(p11, p12, p12, p22)
    }
    /// Ka(0) = [ωm²/G0, 2ζm ωm/G0], La(0) = ωm²/G0: the loop of Eq 60, Eq 61 at t = 0 equals the
    /// reference model.
    pub fn initial_gains(&self) -> ([f64; 2], f64) {
        let w2 = self.omega_m.powi(2);
        ([w2 / self.g0, 2.0 * self.zeta_m * self.omega_m / self.g0], w2 / self.g0)
    }
}

/// The adaptive PD autopilot: Δ = −Ka(t) x + La(t) Θc (Eq 61), x = [Θ, Q] (Eq 60), gains
/// adapted by Eq 62: K̇a = (eᵀ P Bm) xᵀ ΓK, L̇a = −ΓL Θc Bmᵀ P e, e = x − xm.
/// Internal states: [Ka1, Ka2, La, xm1, xm2]; the reference model starts at the plant's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptivePd {
    pub design: AdaptivePdDesign,
    p: Matrix2<f64>,
}

impl AdaptivePd {
    pub fn new(design: AdaptivePdDesign) -> Self {
        Self { design, p: design.p() }
    }
}

impl Autopilot for AdaptivePd {
    fn name(&self) -> &'static str {
        "adaptive-pd"
    }
    fn n_states(&self) -> usize {
        5
    }
    fn init_states(&self, m: &Measurement, xs: &mut [f64]) {
        let (ka, la) = self.design.initial_gains();
        xs[0] = ka[0];
        xs[1] = ka[1];
        xs[2] = la;
        xs[3] = m.theta;
        xs[4] = m.q;
    }
    fn command(&self, m: &Measurement, xs: &[f64]) -> f64 {
        -(xs[0] * m.theta + xs[1] * m.q) + xs[2] * m.theta_c
    }
    fn state_derivatives(&self, m: &Measurement, xs: &[f64], dxs: &mut [f64]) {
        let d = &self.design;
        let x = Vector2::new(m.theta, m.q);
        let xm = Vector2::new(xs[3], xs[4]);
        let e = x - xm;
        let epb = (e.transpose() * self.p * d.bm())[(0, 0)];
        let kdot = (x.transpose() * d.gamma_k) * epb;
        dxs[0] = kdot[(0, 0)];
        dxs[1] = kdot[(0, 1)];
        dxs[2] = -d.gamma_l * m.theta_c * epb;
        let xmdot = d.am() * xm + d.bm() * m.theta_c;
        dxs[3] = xmdot[0];
        dxs[4] = xmdot[1];
    }
}

impl AdaptivePd {
    /// Analytic partial derivatives at (measurement, states `xs` = [Ka1, Ka2, La, xm1, xm2]):
    /// `(∂ẋs/∂xs, ∂ẋs/∂(Θ, Q, Θc), ∂Δc/∂xs, ∂Δc/∂(Θ, Q, Θc))` of
    /// [`Autopilot::state_derivatives`] and [`Autopilot::command`] (Eq 61, Eq 62, reference model).
    #[allow(clippy::type_complexity)]
    pub fn jacobian(&self, m: &Measurement, xs: &[f64]) -> ([[f64; 5]; 5], [[f64; 3]; 5], [f64; 5], [f64; 3]) {
        let d = &self.design;
        let bm = d.bm();
        // eᵀ P Bm = c1 e1 + c2 e2.
        let pb = self.p * bm;
        let (c1, c2) = (pb[0], pb[1]);
        let (e1, e2) = (m.theta - xs[3], m.q - xs[4]);
        let epb = c1 * e1 + c2 * e2;
        let gk = &d.gamma_k;
        let mut jx = [[0.0; 5]; 5];
        let mut ju = [[0.0; 3]; 5];
        for j in 0..2 {
            // K̇a_j = (Θ ΓK[0][j] + Q ΓK[1][j]) epb
            let g = m.theta * gk[(0, j)] + m.q * gk[(1, j)];
            ju[j][0] = gk[(0, j)] * epb + g * c1;
            ju[j][1] = gk[(1, j)] * epb + g * c2;
            jx[j][3] = -g * c1;
            jx[j][4] = -g * c2;
        }
        // L̇a = −ΓL Θc epb
        let gl = d.gamma_l;
        ju[2][0] = -gl * m.theta_c * c1;
        ju[2][1] = -gl * m.theta_c * c2;
        ju[2][2] = -gl * epb;
        jx[2][3] = gl * m.theta_c * c1;
        jx[2][4] = gl * m.theta_c * c2;
        // ẋm = Am xm + Bm Θc
        let am = d.am();
        for i in 0..2 {
            jx[3 + i][3] = am[(i, 0)];
            jx[3 + i][4] = am[(i, 1)];
            ju[3 + i][2] = bm[i];
        }
        let cx = [-m.theta, -m.q, m.theta_c, 0.0, 0.0];
        let cu = [-xs[0], -xs[1], xs[2]];
        (jx, ju, cx, cu)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn jacobian_matches_central_differences() {
        use super::*;
        let ap = AdaptivePd::new(AdaptivePdDesign::case_study());
        let m = Measurement { t: 0.0, theta: 0.3, q: -0.02, delta: 0.0, theta_c: 0.5 };
        let xs = [0.4, 0.9, 0.35, 0.25, 0.01];
        let (jx, ju, cx, cu) = ap.jacobian(&m, &xs);
        let f = |m: &Measurement, xs: &[f64]| {
            let mut d = [0.0; 6];
            ap.state_derivatives(m, xs, &mut d[..5]);
            d[5] = ap.command(m, xs);
            d
        };
        let h = 1e-6;
        for j in 0..8 {
            let (mut mp, mut mm, mut xp, mut xm) = (m, m, xs, xs);
            match j {
                0..=4 => {
                    xp[j] += h;
                    xm[j] -= h;
                }
                5 => (mp.theta, mm.theta) = (m.theta + h, m.theta - h),
                6 => (mp.q, mm.q) = (m.q + h, m.q - h),
                _ => (mp.theta_c, mm.theta_c) = (m.theta_c + h, m.theta_c - h),
            }
            let (a, b) = (f(&mp, &xp), f(&mm, &xm));
            for i in 0..6 {
                let fd = (a[i] - b[i]) / (2.0 * h);
                let an = match (i, j) {
                    (5, 0..=4) => cx[j],
                    (5, _) => cu[j - 5],
                    (_, 0..=4) => jx[i][j],
                    _ => ju[i][j - 5],
                };
                assert!((fd - an).abs() <= 1e-6 * an.abs().max(1.0), "d{i}/d{j}: {an} vs {fd}");
            }
        }
    }

    use super::*;

    #[test]
    fn p_solves_the_lyapunov_equation_and_is_positive_definite() {
        let d = AdaptivePdDesign::case_study();
        let p = d.p();
        let r = p * d.am() + d.am().transpose() * p + d.q_lyap;
        assert!(r.norm() < 1e-12, "residual {r}");
        assert!(p[(0, 0)] > 0.0 && p.determinant() > 0.0);
    }

    #[test]
    fn initial_loop_matches_the_reference_model() {
        let d = AdaptivePdDesign::case_study();
        let (ka, la) = d.initial_gains();
        // Ap − Bp Ka = Am and Bp La = Bm with Bp = [0, G0].
        let a = Matrix2::new(0.0, 1.0, -d.g0 * ka[0], -d.g0 * ka[1]);
        assert!((a - d.am()).norm() < 1e-12);
        assert!((d.g0 * la - d.bm()[1]).abs() < 1e-12);
        assert!((ka[0] - 0.392).abs() < 1e-12 && (ka[1] - 0.896).abs() < 1e-12);
    }

    #[test]
    fn no_adaptation_when_tracking_the_model() {
        let ap = AdaptivePd::new(AdaptivePdDesign::case_study());
        let m = Measurement { t: 0.0, theta: 0.3, q: 0.01, delta: 0.0, theta_c: 0.5 };
        let mut xs = [0.0; 5];
        ap.init_states(&m, &mut xs);
        let mut dx = [0.0; 5];
        ap.state_derivatives(&m, &xs, &mut dx);
        assert_eq!(&dx[..3], &[0.0, 0.0, 0.0]);
    }
}
