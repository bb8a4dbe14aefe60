//! Implicit Runge–Kutta Radau IIA, 3 stages, order 5 (stiffly accurate, L-stable), with the
//! embedded error estimate of Hairer & Wanner (Solving ODEs II, IV.8).
//!
//! Stage equations, with z_i = Y_i − x0 and Y_i ≈ x(t0 + c_i h):
//!
//! ```text
//!   z_i = h Σ_j a_ij f(t0 + c_j h, x0 + z_j),   x1 = x0 + z_3
//! ```
//!
//! solved by Newton's method on the full 3n×3n real system (n is small here). Two Newton modes:
//!
//! * simplified: the matrix I − h (A ⊗ J(x0)) is factored once per step;
//! * exact: the matrix [δ_ij I − h a_ij J(Y_j)] is rebuilt from the stage Jacobians in every
//!   iteration. Used when the simplified iteration contracts poorly or diverges.
//!
//! Error estimate (embedded method of order 3 that uses f(x0)):
//!
//! ```text
//!   err = (I − h γ0 J)⁻¹ [γ0 h f(x0) + Σ e_i z_i],   e = γ0 (−13 − 7√6, −13 + 7√6, −1)/3
//! ```
//!
//! with γ0 the real eigenvalue of A; the (I − h γ0 J)⁻¹ filter keeps the estimate bounded for
//! stiff components. After a rejected (or the first) step an estimate ≥ 1 is refined once by
//! replacing f(x0) with f(x0 + err).
//!
//! As in Hairer & Wanner's code the user tolerances are mapped to the ones the order-3 estimate
//! is compared with: rtol' = 0.1 rtol^(2/3), atol' = rtol'·atol/rtol.

use super::dopri5::{initial_step, scaled_rms};
use super::{err_norm, fd_jacobian, Integrator, OdeSystem, SolveError, Stats, Tolerances};
use nalgebra::{DMatrix, DVector};

const SQ6: f64 = 2.449_489_742_783_178;
const C: [f64; 3] = [(4.0 - SQ6) / 10.0, (4.0 + SQ6) / 10.0, 1.0];
const A: [[f64; 3]; 3] = [
    [(88.0 - 7.0 * SQ6) / 360.0, (296.0 - 169.0 * SQ6) / 1800.0, (-2.0 + 3.0 * SQ6) / 225.0],
    [(296.0 + 169.0 * SQ6) / 1800.0, (88.0 + 7.0 * SQ6) / 360.0, (-2.0 - 3.0 * SQ6) / 225.0],
    [(16.0 - SQ6) / 36.0, (16.0 + SQ6) / 36.0, 1.0 / 9.0],
];
/// Real eigenvalue of A: (6 + 81^(1/3) − 9^(1/3))/30.
const GAMMA0: f64 = 0.274_888_829_595_677_3;
const DD: [f64; 3] = [-(13.0 + 7.0 * SQ6) / 3.0, (-13.0 + 7.0 * SQ6) / 3.0, -1.0 / 3.0];

const SAFE: f64 = 0.9;
/// Largest growth factor of the step per accepted step.
const GROW_MAX: f64 = 8.0;
/// Largest reduction factor after an error-test failure.
const SHRINK_MAX: f64 = 5.0;
/// Iterations allowed in the simplified and exact Newton modes.
const NIT_SIMPLIFIED: usize = 7;
const NIT_EXACT: usize = 12;
/// Keep the Jacobian for the next step when Newton contracted at least this fast.
const THETA_REUSE: f64 = 1e-3;
/// Contraction rate above which the simplified iteration is judged poor and the exact one tried.
const THETA_POOR: f64 = 0.3;

#[derive(Debug, Clone, Copy, PartialEq)]
enum NewtonMode {
    Simplified,
    Exact,
}

/// Result of one Newton solve of the stage equations.
enum Newton {
    Converged { iters: usize, theta: f64 },
    /// `fac` is the suggested step reduction factor (< 1); `poor` says that the iteration ran
    /// (contracted too slowly or diverged) rather than met a non-finite value or a singular matrix.
    Failed { fac: f64, theta: f64 },
}

/// Implicit Radau IIA (3 stages, order 5) with step-size control. Keeps its step size, Jacobian
/// and the last collocation polynomial (for the Newton starting guess) between
/// [`Integrator::advance`] calls, as long as the state it is called with is the one it returned.
#[derive(Debug, Clone)]
pub struct Radau5 {
    pub tol: Tolerances,
    stats: Stats,
    /// Proposed next step size magnitude (0 = choose automatically).
    h: f64,
    n: usize,
    // Where the integrator left off: (t, x) and f there, valid if `cont_valid`.
    cont_valid: bool,
    last_t: f64,
    last_x: Vec<f64>,
    last_f: Vec<f64>,
    /// Stage increments z (3n) and signed step of the last accepted step (extrapolation).
    last_z: Vec<f64>,
    last_hd: f64,
    /// Jacobian at the start point of the current step, or an older one (`jac_fresh` false).
    jac: DMatrix<f64>,
    jac_valid: bool,
    jac_fresh: bool,
    faccon: f64,
    // Gustafsson's predictive controller memory.
    h_acc: f64,
    err_acc: f64,
    // Work buffers.
    z: Vec<f64>,
    dz: DVector<f64>,
    fz: Vec<f64>,
    ys: Vec<f64>,
    stage_jac: [DMatrix<f64>; 3],
    f0: Vec<f64>,
    x1: Vec<f64>,
    ev: DVector<f64>,
    tmp: Vec<f64>,
}

impl Radau5 {
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            stats: Stats::default(),
            h: 0.0,
            n: 0,
            cont_valid: false,
            last_t: 0.0,
            last_x: Vec::new(),
            last_f: Vec::new(),
            last_z: Vec::new(),
            last_hd: 0.0,
            jac: DMatrix::zeros(0, 0),
            jac_valid: false,
            jac_fresh: false,
            faccon: 1.0,
            h_acc: 0.0,
            err_acc: 1e-2,
            z: Vec::new(),
            dz: DVector::zeros(0),
            fz: Vec::new(),
            ys: Vec::new(),
            stage_jac: [DMatrix::zeros(0, 0), DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)],
            f0: Vec::new(),
            x1: Vec::new(),
            ev: DVector::zeros(0),
            tmp: Vec::new(),
        }
    }

    /// The step size that the next step will try (0 before the first step).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    fn ensure(&mut self, n: usize) {
        if self.n != n {
            self.n = n;
            self.last_x = vec![0.0; n];
            self.last_f = vec![0.0; n];
            self.last_z = vec![0.0; 3 * n];
            self.jac = DMatrix::zeros(n, n);
            self.z = vec![0.0; 3 * n];
            self.dz = DVector::zeros(3 * n);
            self.fz = vec![0.0; 3 * n];
            self.ys = vec![0.0; n];
            self.stage_jac = [DMatrix::zeros(n, n), DMatrix::zeros(n, n), DMatrix::zeros(n, n)];
            self.f0 = vec![0.0; n];
            self.x1 = vec![0.0; n];
            self.ev = DVector::zeros(n);
            self.tmp = vec![0.0; n];
            self.cont_valid = false;
            self.jac_valid = false;
        }
    }

    /// Tolerances the order-3 error estimate and the Newton test are compared with.
    fn internal_tol(&self) -> Tolerances {
        let mut t = self.tol;
        let rtol = self.tol.rtol.max(1e-15);
        let r = 0.1 * rtol.powf(2.0 / 3.0);
        t.atol = r * self.tol.atol / rtol;
        t.rtol = r;
        t
    }

    fn eval_jac(sys: &dyn OdeSystem, t: f64, x: &[f64], fx: &[f64], jac: &mut DMatrix<f64>, stats: &mut Stats) {
        stats.jac_evals += 1;
        if !sys.jacobian(t, x, jac) {
            fd_jacobian(sys, t, x, fx, jac);
            stats.rhs_evals += x.len();
        }
    }

    /// Evaluates f at the three stages x0 + z_j into `fz`. Returns false on a non-finite value.
    fn eval_stages(&mut self, sys: &dyn OdeSystem, t0: f64, x0: &[f64], hd: f64) -> bool {
        let n = self.n;
        for j in 0..3 {
            for i in 0..n {
                self.ys[i] = x0[i] + self.z[j * n + i];
            }
            sys.rhs(t0 + C[j] * hd, &self.ys, &mut self.fz[j * n..(j + 1) * n]);
        }
        self.stats.rhs_evals += 3;
        self.fz.iter().all(|v| v.is_finite())
    }

    /// Builds and factors the Newton matrix [δ_jk I − h a_jk J_k].
    fn newton_matrix(&mut self, hd: f64, mode: NewtonMode) -> Option<nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>> {
        let n = self.n;
        let mut m = DMatrix::<f64>::identity(3 * n, 3 * n);
        for bj in 0..3 {
            for bk in 0..3 {
                let jk = match mode {
                    NewtonMode::Simplified => &self.jac,
                    NewtonMode::Exact => &self.stage_jac[bk],
                };
                let s = hd * A[bj][bk];
                for r in 0..n {
                    for c in 0..n {
                        m[(bj * n + r, bk * n + c)] -= s * jk[(r, c)];
                    }
                }
            }
        }
        self.stats.lu_decomps += 1;
        if m.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let lu = m.lu();
        if lu.is_invertible() {
            Some(lu)
        } else {
            None
        }
    }

    /// Newton iteration on the stage equations, starting from `self.z`.
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &mut self,
        sys: &dyn OdeSystem,
        t0: f64,
        x0: &[f64],
        hd: f64,
        mode: NewtonMode,
        itol: &Tolerances,
        fnewt: f64,
    ) -> Newton {
        let n = self.n;
        let nit = match mode {
            NewtonMode::Simplified => NIT_SIMPLIFIED,
            NewtonMode::Exact => NIT_EXACT,
        };
        let mut lu = None;
        if mode == NewtonMode::Simplified {
            lu = self.newton_matrix(hd, mode);
            if lu.is_none() {
                return Newton::Failed { fac: 0.5, theta: f64::INFINITY };
            }
        }
        self.faccon = self.faccon.max(f64::EPSILON).powf(0.8);
        let mut theta = 0.0f64;
        let mut thq_old = 0.0f64;
        let mut dyn_old = 0.0f64;
        for k in 0..nit {
            if !self.eval_stages(sys, t0, x0, hd) {
                return Newton::Failed { fac: 0.25, theta: f64::INFINITY };
            }
            if mode == NewtonMode::Exact {
                for j in 0..3 {
                    for i in 0..n {
                        self.ys[i] = x0[i] + self.z[j * n + i];
                    }
                    let (fj, sj) = (&self.fz[j * n..(j + 1) * n], &mut self.stage_jac[j]);
                    Self::eval_jac(sys, t0 + C[j] * hd, &self.ys, fj, sj, &mut self.stats);
                }
                lu = self.newton_matrix(hd, mode);
            }
            let Some(lu_ref) = lu.as_ref() else {
                return Newton::Failed { fac: 0.5, theta: f64::INFINITY };
            };
            // Residual r = −z + h (A ⊗ I) F.
            for j in 0..3 {
                for i in 0..n {
                    let mut s = 0.0;
                    for l in 0..3 {
                        s += A[j][l] * self.fz[l * n + i];
                    }
                    self.dz[j * n + i] = hd * s - self.z[j * n + i];
                }
            }
            if !lu_ref.solve_mut(&mut self.dz) {
                return Newton::Failed { fac: 0.5, theta: f64::INFINITY };
            }
            let dyno = newton_norm(self.dz.as_slice(), x0, itol);
            if !dyno.is_finite() {
                return Newton::Failed { fac: 0.25, theta: f64::INFINITY };
            }
            if k >= 1 {
                let thq = dyno / dyn_old;
                theta = if k == 1 { thq } else { (thq * thq_old).sqrt() };
                thq_old = thq;
                if theta < 0.99 {
                    self.faccon = theta / (1.0 - theta);
                    let remaining = (nit - 1 - k) as i32;
                    let dyth = self.faccon * dyno * theta.powi(remaining) / fnewt;
                    if dyth >= 1.0 {
                        // Will not converge within the iteration limit.
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        let fac = 0.8 * qnewt.powf(-1.0 / (4.0 + remaining as f64));
                        return Newton::Failed { fac, theta };
                    }
                } else {
                    return Newton::Failed { fac: 0.5, theta };
                }
            }
            dyn_old = dyno.max(f64::EPSILON);
            for (zi, di) in self.z.iter_mut().zip(self.dz.iter()) {
                *zi += di;
            }
            if self.faccon * dyno <= fnewt {
                return Newton::Converged { iters: k + 1, theta };
            }
        }
        Newton::Failed { fac: 0.5, theta }
    }

    /// Starting guess for z: the last collocation polynomial extrapolated to the new stages, or 0.
    fn start_guess(&mut self, hd: f64, use_extrapolation: bool) {
        let n = self.n;
        if !use_extrapolation || !self.cont_valid || self.last_hd == 0.0 {
            self.z.iter_mut().for_each(|v| *v = 0.0);
            return;
        }
        // Cubic through (0, 0), (c1, z1), (c2, z2), (1, z3) in s = (t − t_prev)/h_prev, evaluated at
        // s = 1 + c_j r and shifted to the new origin (x1 = x_prev + z3).
        let r = hd / self.last_hd;
        let nodes = [0.0, C[0], C[1], C[2]];
        for j in 0..3 {
            let s = 1.0 + C[j] * r;
            let mut w = [0.0; 4];
            for (k, wk) in w.iter_mut().enumerate() {
                let mut p = 1.0;
                for (m, &nm) in nodes.iter().enumerate() {
                    if m != k {
                        p *= (s - nm) / (nodes[k] - nm);
                    }
                }
                *wk = p;
            }
            for i in 0..n {
                let v = w[1] * self.last_z[i] + w[2] * self.last_z[n + i] + w[3] * self.last_z[2 * n + i];
                self.z[j * n + i] = v - self.last_z[2 * n + i];
            }
        }
        if self.z.iter().any(|v| !v.is_finite()) {
            self.z.iter_mut().for_each(|v| *v = 0.0);
        }
    }

    /// Embedded error estimate, filtered by (I − h γ0 J)⁻¹. `refine` re-evaluates f at x0 + err.
    fn error_estimate(
        &mut self,
        sys: &dyn OdeSystem,
        t0: f64,
        x0: &[f64],
        hd: f64,
        lu_e: &nalgebra::LU<f64, nalgebra::Dyn, nalgebra::Dyn>,
        itol: &Tolerances,
        refine: bool,
    ) -> f64 {
        let n = self.n;
        let mut zsum = vec![0.0; n];
        for (i, zs) in zsum.iter_mut().enumerate() {
            *zs = GAMMA0 * (DD[0] * self.z[i] + DD[1] * self.z[n + i] + DD[2] * self.z[2 * n + i]);
        }
        for i in 0..n {
            self.ev[i] = GAMMA0 * hd * self.f0[i] + zsum[i];
        }
        if !lu_e.solve_mut(&mut self.ev) {
            return f64::INFINITY;
        }
        let mut err = err_norm(self.ev.as_slice(), x0, &self.x1, itol);
        if refine && !(err < 1.0) && err.is_finite() {
            for i in 0..n {
                self.ys[i] = x0[i] + self.ev[i];
            }
            sys.rhs(t0, &self.ys, &mut self.tmp);
            self.stats.rhs_evals += 1;
            if self.tmp.iter().all(|v| v.is_finite()) {
                for i in 0..n {
                    self.ev[i] = GAMMA0 * hd * self.tmp[i] + zsum[i];
                }
                if !lu_e.solve_mut(&mut self.ev) {
                    return f64::INFINITY;
                }
                err = err_norm(self.ev.as_slice(), x0, &self.x1, itol);
            }
        }
        if err.is_nan() {
            f64::INFINITY
        } else {
            err
        }
    }
}

/// RMS norm of a 3n stage vector with the scale of x0 (overflow-safe).
fn newton_norm(v: &[f64], x0: &[f64], tol: &Tolerances) -> f64 {
    let n = x0.len();
    let mut m = 0.0f64;
    for (k, vk) in v.iter().enumerate() {
        let r = (vk / (tol.atol + tol.rtol * x0[k % n].abs())).abs();
        if r.is_nan() {
            return f64::NAN;
        }
        m = m.max(r);
    }
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let s: f64 = v.iter().enumerate().map(|(k, vk)| (vk / (tol.atol + tol.rtol * x0[k % n].abs()) / m).powi(2)).sum();
    m * (s / v.len().max(1) as f64).sqrt()
}

impl Integrator for Radau5 {
    fn advance(&mut self, sys: &dyn OdeSystem, t: &mut f64, x: &mut [f64], t_end: f64) -> Result<(), SolveError> {
        let n = x.len();
        self.ensure(n);
        let span = t_end - *t;
        if span == 0.0 {
            return Ok(());
        }
        let dir = span.signum();
        let itol = self.internal_tol();
        let fnewt = (10.0 * f64::EPSILON / itol.rtol).max(0.03f64.min(itol.rtol.sqrt()));
        let h_max = if self.tol.h_max > 0.0 { self.tol.h_max.min(span.abs()) } else { span.abs() };

        // Continue from where we left off only if called with the state we returned.
        let same = self.cont_valid && self.last_t == *t && self.last_x.as_slice() == &x[..] && self.last_hd * dir > 0.0;
        if same {
            self.f0.copy_from_slice(&self.last_f);
        } else {
            self.cont_valid = false;
            self.jac_valid = false;
            self.h_acc = 0.0;
            sys.rhs(*t, x, &mut self.f0);
            self.stats.rhs_evals += 1;
        }
        if self.f0.iter().any(|v| !v.is_finite()) || x.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { t: *t });
        }

        let mut h = self.h.abs();
        let mut first = false;
        if h == 0.0 {
            first = true;
            h = if self.tol.h_init > 0.0 {
                self.tol.h_init
            } else {
                let f0 = self.f0.clone();
                initial_step(sys, *t, x, &f0, dir, span.abs(), 5, &itol, &mut self.stats)
            };
        }
        h = h.min(h_max);

        let mut steps = 0usize;
        let mut last_rejected = false;
        let mut newton_fail_streak = 0usize;
        let mut x0_buf = vec![0.0; n];
        let x0 = &mut x0_buf[..];
        loop {
            let remaining = (t_end - *t) * dir;
            if remaining <= 0.0 {
                break;
            }
            if steps >= self.tol.max_steps {
                self.h = h;
                return Err(SolveError::TooManySteps { t: *t, steps });
            }
            steps += 1;
            let h_min = 10.0 * f64::EPSILON * t.abs();
            if !(h > h_min) {
                self.h = h;
                self.cont_valid = false;
                return Err(if newton_fail_streak > 0 {
                    SolveError::NewtonFailed { t: *t, h }
                } else {
                    SolveError::StepTooSmall { t: *t, h }
                });
            }
            let last = h * 1.01 >= remaining;
            let hs = if last { remaining } else { h };
            let hd = dir * hs;
            let t0 = *t;
            x0.copy_from_slice(x);

            if !self.jac_valid {
                Self::eval_jac(sys, t0, x0, &self.f0, &mut self.jac, &mut self.stats);
                self.jac_valid = true;
                self.jac_fresh = true;
            }

            // Newton: simplified first; on poor contraction refresh J, then go exact.
            self.start_guess(hd, !first);
            let mut outcome = self.newton(sys, t0, x0, hd, NewtonMode::Simplified, &itol, fnewt);
            if let Newton::Failed { .. } = outcome {
                if !self.jac_fresh {
                    Self::eval_jac(sys, t0, x0, &self.f0, &mut self.jac, &mut self.stats);
                    self.jac_fresh = true;
                    self.start_guess(hd, !first);
                    outcome = self.newton(sys, t0, x0, hd, NewtonMode::Simplified, &itol, fnewt);
                }
            }
            if let Newton::Failed { theta, .. } = outcome {
                if theta > THETA_POOR {
                    self.start_guess(hd, !first);
                    outcome = self.newton(sys, t0, x0, hd, NewtonMode::Exact, &itol, fnewt);
                }
            }
            let (iters, theta) = match outcome {
                Newton::Converged { iters, theta } => (iters, theta),
                Newton::Failed { fac, theta } => {
                    if std::env::var("RDBG").is_ok() { eprintln!("t={t0:.3e} h={hs:.3e} NEWTON FAIL fac={fac:.2e} th={theta:.2e}"); }
                    self.stats.rejected += 1;
                    newton_fail_streak += 1;
                    last_rejected = true;
                    h = hs * fac.clamp(0.05, 0.5);
                    continue;
                }
            };
            newton_fail_streak = 0;

            for i in 0..n {
                self.x1[i] = x0[i] + self.z[2 * n + i];
            }
            // Error estimate with the filter (I − h γ0 J)⁻¹.
            let mut e = DMatrix::<f64>::identity(n, n);
            for r in 0..n {
                for c in 0..n {
                    e[(r, c)] -= hd * GAMMA0 * self.jac[(r, c)];
                }
            }
            self.stats.lu_decomps += 1;
            let lu_e = e.lu();
            let err = self.error_estimate(sys, t0, x0, hd, &lu_e, &itol, first || last_rejected);

            if std::env::var("RDBG").is_ok() { eprintln!("t={t0:.3e} h={hs:.3e} err={err:.3e} it={iters} th={theta:.2e} x1={:?} y0={:?}", self.x1, x0); }
            let fac = SAFE.min(SAFE * (1.0 + 2.0 * NIT_SIMPLIFIED as f64) / (iters as f64 + 2.0 * NIT_SIMPLIFIED as f64));
            let mut quot = (err.powf(0.25) / fac).clamp(1.0 / GROW_MAX, SHRINK_MAX);
            if !quot.is_finite() {
                quot = SHRINK_MAX;
            }
            if err < 1.0 {
                // Accept.
                let t_new = if last { t_end } else { t0 + hd };
                sys.rhs(t_new, &self.x1, &mut self.last_f);
                self.stats.rhs_evals += 1;
                if self.x1.iter().any(|v| !v.is_finite()) || self.last_f.iter().any(|v| !v.is_finite()) {
                    self.cont_valid = false;
                    self.h = h;
                    return Err(SolveError::NonFinite { t: t0 });
                }
                self.stats.accepted += 1;
                // Gustafsson's predictive controller.
                if self.h_acc > 0.0 {
                    let facgus = ((self.h_acc / hs) * (err * err / self.err_acc).powf(0.25) / SAFE).clamp(1.0 / GROW_MAX, SHRINK_MAX);
                    if facgus.is_finite() {
                        quot = quot.max(facgus);
                    }
                }
                self.h_acc = hs;
                self.err_acc = err.max(1e-2);
                let mut h_new = hs / quot;
                if last_rejected {
                    h_new = h_new.min(hs);
                }
                if last && hs < h && quot <= 1.0 {
                    // The step was shortened to hit t_end: keep the longer proposal.
                    h_new = h_new.max(h);
                }
                h = h_new.min(h_max);
                x.copy_from_slice(&self.x1);
                *t = t_new;
                self.f0.copy_from_slice(&self.last_f);
                self.last_z.copy_from_slice(&self.z);
                self.last_hd = hd;
                self.cont_valid = true;
                first = false;
                last_rejected = false;
                // Reuse the Jacobian on the next step only if Newton converged very fast.
                if theta <= THETA_REUSE && iters > 0 {
                    self.jac_fresh = false;
                } else {
                    self.jac_valid = false;
                }
            } else {
                self.stats.rejected += 1;
                h = if first { hs * 0.1 } else { hs / quot };
                last_rejected = true;
                // The Jacobian at x0 is still fresh for the retry.
            }
        }
        self.h = h;
        self.last_t = *t;
        self.last_x.copy_from_slice(x);
        *t = t_end;
        self.last_t = t_end;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn reset(&mut self) {
        self.h = 0.0;
        self.cont_valid = false;
        self.jac_valid = false;
        self.faccon = 1.0;
        self.h_acc = 0.0;
        self.err_acc = 1e-2;
    }
}
