//! Implicit Runge–Kutta Radau IIA, 3 stages, order 5 (stiffly accurate, L-stable), with the
//! embedded error estimate of Hairer & Wanner (Solving ODEs II, IV.8).
//!
//! Stage equations, with z_i = Y_i − x0 and Y_i ≈ x(t0 + c_i h):
//!
//! ```text
//!   z_i = h Σ_j a_ij f(t0 + c_j h, x0 + z_j),   x1 = x0 + z_3
//! ```
//!
//! solved by Newton's method on the full 3n×3n real system (n is small here), in two modes:
//!
//! * simplified: the matrix I − h (A ⊗ J(x0)) is factored once per step (Hairer & Wanner's
//!   convergence-rate test decides convergence, or failure early);
//! * exact, the fallback when the simplified iteration contracts poorly or diverges: the matrix
//!   [δ_jk I − h a_jk J(Y_k)] is rebuilt from the stage Jacobians in every iteration.
//!
//! Error estimate (embedded method of order 3 that also uses f(x0)):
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
//!
//! ## Stiff, strongly nonlinear right-hand sides
//!
//! The robust-backstepping gain κ(y) = Σ κ_i |y|^i sign y (κ_10 ~ 1e98) makes the Newton
//! iteration hard in a way that smaller steps do not cure: a state off the slow manifold by
//! |y| ≈ 1e-6 relaxes on a time scale of ~1e-70 s, far below what floating point resolves at
//! t > 0, so the implicit step *must* jump across, and Newton must converge from far away. On
//! κ ≈ κ_p y^p Newton converges only linearly, at the rate 1 − 1/p (as on a root of multiplicity
//! p), and the Newton basin of the simplified iteration is tiny (|Δy| ≲ 1e-10). Hence:
//!
//! * Newton matrices are factored in the stage-local form (A⁻¹/h ⊗ I) − diag(J_1, J_2, J_3) (same
//!   steps as with I − h (A ⊗ I) diag(J_k), but stages whose stiff rows differ by tens of orders
//!   of magnitude do not cancel each other in the elimination);
//! * the starting guess is the extrapolated collocation polynomial of the last step, or zero
//!   when that gives the smaller first simplified Newton step;
//! * the simplified iteration never accepts before its rate has been measured twice (a large
//!   first step followed by a small one is no evidence of convergence here);
//! * the exact mode takes its first step in full (it moves the slow components; through the
//!   curvature of y that can make the fast residual jump — later iterations fix it), then, per
//!   component, reads the residual ratio ρ of each plain step: ρ = (1 − 1/p)^p says "power p",
//!   and the step scaled by p (which would reach the root of y^p) is tried as well; the trial
//!   with the smaller residual is kept;
//! * the exact mode converges when the Newton steps are small (rate measured between two plain
//!   steps) *and* the residual is small or has shrunk superlinearly (or stopped shrinking, at
//!   the rounding floor): a point that is converged in the state but still on the slow branch of
//!   Newton on a power would start the next step off the manifold;
//! * a step size bound tracks Newton's difficulty: it shrinks after costly exact solves or
//!   Newton failures, grows again while the simplified iteration copes. After a Newton failure
//!   the step is cut (×0.5, or ×0.25 on non-finite values) and retried.

// Index loops over stages and components read like the formulas; `!(x > 0.0)` is meant to
// catch NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord, clippy::too_many_arguments)]

use super::dopri5::initial_step;
use super::{err_norm, fd_jacobian, Integrator, OdeSystem, SolveError, Stats, Tolerances};
use nalgebra::DMatrix;

mod lu;
use lu::Lu;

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
const NIT_EXACT: usize = 16;
/// Keep the Jacobian for the next step when Newton contracted at least this fast.
const THETA_REUSE: f64 = 1e-3;
const ACCEL_MAX: f64 = 200.0;
/// Step bound after an exact Newton solve that took this many iterations or more: shrink by
/// `NEWTON_SHRINK`; after a simplified solve the bound grows by `NEWTON_RELAX`.
const NEWTON_COSTLY: usize = 5;
const NEWTON_SHRINK: f64 = 0.5;
const NEWTON_RELAX: f64 = 1.5;

/// A⁻¹ (rows: stages), to f64 precision.
const AINV: [[f64; 3]; 3] = [
    [3.224_744_871_391_588_5, 1.167_840_084_690_405_6, -0.253_197_264_742_181],
    [-3.567_840_084_690_405, 0.775_255_128_608_411_1, 1.053_197_264_742_181],
    [5.531_972_647_421_811, -7.531_972_647_421_809, 5.0],
];

/// p > 1 with (1 − 1/p)^p = ρ, for 0 < ρ < 1/e: the power of a residual that behaves like
/// κ(y) ~ y^p along the Newton ray (one Newton step takes y to (1 − 1/p) y), i.e. the step
/// multiple that reaches the root.
fn power_from_ratio(rho: f64) -> f64 {
    let lr = rho.ln();
    // Start: large-p expansion ln ρ ≈ −1 − 1/(2p), or p ≈ 1 + ρ for small ρ.
    let mut p = if lr < -1.05 { (1.0 / (2.0 * (-1.0 - lr))).max(1.0 + rho) } else { 10.0 };
    p = p.max(1.0 + 1e-9);
    for _ in 0..30 {
        let l1 = (-1.0 / p).ln_1p();
        let g = p * l1 - lr;
        let dg = l1 + 1.0 / (p - 1.0);
        let pn = p - g / dg;
        let pn = if pn <= 1.0 { 0.5 * (p + 1.0) } else { pn };
        if (pn - p).abs() <= 1e-6 * p {
            p = pn;
            break;
        }
        p = pn;
    }
    p.clamp(1.0, ACCEL_MAX)
}

/// Result of one Newton solve of the stage equations.
enum Newton {
    /// `exact`: the exact mode was needed.
    Converged { iters: usize, theta: f64, exact: bool },
    /// `fac`: suggested step reduction factor (< 1).
    Failed { fac: f64 },
}

/// Implicit Radau IIA (3 stages, order 5) with step-size control. Keeps its step size, Jacobian
/// and the last collocation polynomial (for the Newton starting guess) between
/// [`Integrator::advance`] calls, as long as it is called with the state it returned.
#[derive(Debug, Clone)]
pub struct Radau5 {
    pub tol: Tolerances,
    stats: Stats,
    /// Proposed next step size magnitude (0 = choose automatically).
    h: f64,
    n: usize,
    /// Where the integrator left off: (t, x), f there, and the last step's stage increments
    /// and signed step (for extrapolation), valid if `cont_valid`.
    cont_valid: bool,
    last_t: f64,
    last_x: Vec<f64>,
    last_f: Vec<f64>,
    last_z: Vec<f64>,
    last_hd: f64,
    /// Jacobian at the start of the current step (`jac_fresh`) or at an earlier point.
    jac: DMatrix<f64>,
    jac_valid: bool,
    jac_fresh: bool,
    faccon: f64,
    /// Step size bound from Newton's difficulty (see `advance`).
    h_newton: f64,
    // Gustafsson's predictive controller memory.
    h_acc: f64,
    err_acc: f64,
    w: Work,
}

/// Work buffers (3n-long unless noted).
#[derive(Debug, Clone)]
struct Work {
    z: Vec<f64>,
    fz: Vec<f64>,
    r: Vec<f64>,
    dz: Vec<f64>,
    z_start: Vec<f64>,
    zt: Vec<f64>,
    ft: Vec<f64>,
    rt: Vec<f64>,
    za: Vec<f64>,
    fa: Vec<f64>,
    ra: Vec<f64>,
    /// n-long.
    ys: Vec<f64>,
    f0: Vec<f64>,
    x0: Vec<f64>,
    /// 1/(atol' + rtol'|x0|).
    inv_sc: Vec<f64>,
    x1: Vec<f64>,
    tmp: Vec<f64>,
    ev: Vec<f64>,
    stage_jac: [DMatrix<f64>; 3],
    /// Factorizations: simplified Newton matrix, exact Newton matrix, error filter.
    lu_s: Lu,
    lu_x: Lu,
    lu_e: Lu,
}

impl Work {
    fn new(n: usize) -> Self {
        let v3 = || vec![0.0; 3 * n];
        Self {
            z: v3(),
            fz: v3(),
            r: v3(),
            dz: v3(),
            z_start: v3(),
            zt: v3(),
            ft: v3(),
            rt: v3(),
            za: v3(),
            fa: v3(),
            ra: v3(),
            ys: vec![0.0; n],
            f0: vec![0.0; n],
            x0: vec![0.0; n],
            inv_sc: vec![0.0; n],
            x1: vec![0.0; n],
            tmp: vec![0.0; n],
            ev: vec![0.0; n],
            stage_jac: [DMatrix::zeros(n, n), DMatrix::zeros(n, n), DMatrix::zeros(n, n)],
            lu_s: Lu::default(),
            lu_x: Lu::default(),
            lu_e: Lu::default(),
        }
    }
}

/// RMS norm of a 3n stage vector, component k scaled by `inv_sc[k % n]` = 1/(atol + rtol|x0|);
/// rescaled on overflow.
fn stage_norm(v: &[f64], inv_sc: &[f64]) -> f64 {
    let n = inv_sc.len();
    let len = v.len().max(1) as f64;
    let mut s = 0.0;
    for (k, vk) in v.iter().enumerate() {
        let r = vk * inv_sc[k % n];
        s += r * r;
    }
    if s.is_finite() {
        return (s / len).sqrt();
    }
    let mut m = 0.0f64;
    for (k, vk) in v.iter().enumerate() {
        let r = (vk * inv_sc[k % n]).abs();
        if r.is_nan() {
            return f64::NAN;
        }
        m = m.max(r);
    }
    if !m.is_finite() {
        return m;
    }
    let s: f64 = v.iter().enumerate().map(|(k, vk)| (vk * inv_sc[k % n] / m).powi(2)).sum();
    m * (s / len).sqrt()
}

/// Residual r = −z + h (A ⊗ I) F of the stage equations.
fn residual(n: usize, hd: f64, z: &[f64], fz: &[f64], r: &mut [f64]) {
    for j in 0..3 {
        for i in 0..n {
            let s = A[j][0] * fz[i] + A[j][1] * fz[n + i] + A[j][2] * fz[2 * n + i];
            r[j * n + i] = hd * s - z[j * n + i];
        }
    }
}

/// Evaluates f at the stages x0 + z_j into `fz`. False on a non-finite value.
#[allow(clippy::too_many_arguments)]
fn eval_stages(
    sys: &dyn OdeSystem,
    t0: f64,
    x0: &[f64],
    hd: f64,
    z: &[f64],
    fz: &mut [f64],
    ys: &mut [f64],
    stats: &mut Stats,
) -> bool {
    let n = x0.len();
    for j in 0..3 {
        for i in 0..n {
            ys[i] = x0[i] + z[j * n + i];
        }
        sys.rhs(t0 + C[j] * hd, ys, &mut fz[j * n..(j + 1) * n]);
    }
    stats.rhs_evals += 3;
    fz.iter().all(|v| v.is_finite())
}

fn eval_jac(sys: &dyn OdeSystem, t: f64, x: &[f64], fx: &[f64], jac: &mut DMatrix<f64>, stats: &mut Stats) {
    stats.jac_evals += 1;
    if !sys.jacobian(t, x, jac) {
        fd_jacobian(sys, t, x, fx, jac);
        stats.rhs_evals += x.len();
    }
}

/// Factors the Newton matrix in the stage-local form (A⁻¹/h ⊗ I) − diag(J_1, J_2, J_3), which is
/// (A⁻¹ ⊗ I)/h times [δ_jk I − h a_jk J_k]: the same Newton step, but each stage's Jacobian stays
/// in its own diagonal block, so stages whose stiff rows differ by many orders of magnitude do
/// not cancel each other in the elimination, into `lu`. False if singular or non-finite.
fn factor_stage_matrix(n: usize, hd: f64, jacs: [&DMatrix<f64>; 3], stats: &mut Stats, lu: &mut Lu) -> bool {
    let m = 3 * n;
    let a = lu.matrix_mut(m);
    for bj in 0..3 {
        let jk = jacs[bj];
        if jk.nrows() != n || jk.ncols() != n {
            return false;
        }
        // Column-major storage of J_k.
        let js = jk.as_slice();
        for r in 0..n {
            let row = &mut a[(bj * n + r) * m..(bj * n + r + 1) * m];
            for bk in 0..3 {
                row[bk * n + r] = AINV[bj][bk] / hd;
            }
            let blk = &mut row[bj * n..(bj + 1) * n];
            for (c, x) in blk.iter_mut().enumerate() {
                *x -= js[c * n + r];
            }
        }
    }
    stats.lu_decomps += 1;
    lu.factor()
}

/// Newton step: solves the stage matrix for the residual r = −z + h (A ⊗ I) F, i.e.
/// dz = M⁻¹ (A⁻¹ ⊗ I) r / h. False if the solve fails or gives a non-finite value.
fn newton_solve(lu: &Lu, n: usize, hd: f64, r: &[f64], dz: &mut [f64]) -> bool {
    for j in 0..3 {
        for i in 0..n {
            dz[j * n + i] = (AINV[j][0] * r[i] + AINV[j][1] * r[n + i] + AINV[j][2] * r[2 * n + i]) / hd;
        }
    }
    lu.solve(dz)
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
            h_newton: f64::INFINITY,
            h_acc: 0.0,
            err_acc: 1e-2,
            w: Work::new(0),
        }
    }

    /// The step size that the next step will try (0 before the first step).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    fn ensure(&mut self, n: usize) {
        if self.n != n || self.w.x0.len() != n {
            self.n = n;
            self.last_x = vec![0.0; n];
            self.last_f = vec![0.0; n];
            self.last_z = vec![0.0; 3 * n];
            self.jac = DMatrix::zeros(n, n);
            self.w = Work::new(n);
            self.cont_valid = false;
            self.jac_valid = false;
        }
    }

    /// Tolerances that the order-3 error estimate and the Newton test are compared with.
    fn internal_tol(&self) -> Tolerances {
        let mut t = self.tol;
        let rtol = self.tol.rtol.max(1e-15);
        let r = 0.1 * rtol.powf(2.0 / 3.0);
        t.atol = r * self.tol.atol.max(0.0) / rtol;
        if !(t.atol > 0.0) {
            t.atol = f64::MIN_POSITIVE;
        }
        t.rtol = r;
        t
    }

    /// Extrapolates the last collocation polynomial to the stages of a step `hd` into `out`.
    /// False if there is nothing to extrapolate from.
    fn extrapolate(&self, hd: f64, out: &mut [f64]) -> bool {
        let n = self.n;
        if !self.cont_valid || self.last_hd == 0.0 {
            return false;
        }
        // Cubic through (0, 0), (c1, z1), (c2, z2), (1, z3) in s = (t − t_prev)/h_prev, at
        // s = 1 + c_j r, shifted to the new origin x_prev + z3.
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
                let z = &self.last_z;
                out[j * n + i] = w[1] * z[i] + w[2] * z[n + i] + w[3] * z[2 * n + i] - z[2 * n + i];
            }
        }
        out.iter().all(|v| v.is_finite())
    }

    /// Picks the starting guess (into w.z_start, with f and the residual there in w.fz / w.r):
    /// the extrapolation, unless zero gives the smaller simplified Newton step.
    #[allow(clippy::too_many_arguments)]
    fn choose_guess(&mut self, sys: &dyn OdeSystem, t0: f64, hd: f64, lu: &Lu, allow_extrapolation: bool) -> bool {
        let n = self.n;
        // Extrapolation first; a first Newton correction within the tolerance settles it.
        let mut m_ext = f64::INFINITY;
        let mut za = std::mem::take(&mut self.w.za);
        if allow_extrapolation && self.extrapolate(hd, &mut za) {
            let w = &mut self.w;
            if eval_stages(sys, t0, &w.x0, hd, &za, &mut w.fa, &mut w.ys, &mut self.stats) {
                residual(n, hd, &za, &w.fa, &mut w.ra);
                if newton_solve(lu, n, hd, &w.ra, &mut w.dz) {
                    m_ext = stage_norm(&w.dz, &w.inv_sc);
                }
            }
        }
        let w = &mut self.w;
        w.za = za;
        let mut use_ext = m_ext <= 1.0;
        let mut ok0 = false;
        if !use_ext {
            w.zt.iter_mut().for_each(|v| *v = 0.0);
            ok0 = eval_stages(sys, t0, &w.x0, hd, &w.zt, &mut w.ft, &mut w.ys, &mut self.stats);
            let m0 = if ok0 {
                residual(n, hd, &w.zt, &w.ft, &mut w.rt);
                if newton_solve(lu, n, hd, &w.rt, &mut w.dz) {
                    stage_norm(&w.dz, &w.inv_sc)
                } else {
                    f64::INFINITY
                }
            } else {
                f64::INFINITY
            };
            use_ext = m_ext < m0 || (!m0.is_finite() && m_ext.is_finite());
        }
        if use_ext {
            w.z_start.copy_from_slice(&w.za);
            w.fz.copy_from_slice(&w.fa);
            w.r.copy_from_slice(&w.ra);
        } else {
            w.z_start.copy_from_slice(&w.zt);
            w.fz.copy_from_slice(&w.ft);
            w.r.copy_from_slice(&w.rt);
        }
        use_ext || ok0
    }

    /// Simplified Newton from w.z_start (w.fz, w.r evaluated there), with the factored
    /// I − h A ⊗ J(x0); Hairer & Wanner's rate-based test, but never converged before the rate is
    /// measured.
    fn newton_simplified(&mut self, sys: &dyn OdeSystem, t0: f64, hd: f64, fnewt: f64, lu: &Lu) -> Newton {
        let n = self.n;
        let nit = NIT_SIMPLIFIED;
        let w = &mut self.w;
        w.z.copy_from_slice(&w.z_start);
        self.faccon = self.faccon.max(f64::EPSILON).powf(0.8);
        let mut theta = 0.0f64;
        let mut thq_old = 0.0f64;
        let mut dyn_old = 0.0f64;
        for k in 0..nit {
            if k > 0 {
                if !eval_stages(sys, t0, &w.x0, hd, &w.z, &mut w.fz, &mut w.ys, &mut self.stats) {
                    return Newton::Failed { fac: 0.25 };
                }
                residual(n, hd, &w.z, &w.fz, &mut w.r);
            }
            if !newton_solve(lu, n, hd, &w.r, &mut w.dz) {
                return Newton::Failed { fac: 0.5 };
            }
            let dyno = stage_norm(&w.dz, &w.inv_sc);
            if !dyno.is_finite() {
                return Newton::Failed { fac: 0.25 };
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
                        return Newton::Failed { fac: 0.8 * qnewt.powf(-1.0 / (4.0 + remaining as f64)) };
                    }
                } else {
                    return Newton::Failed { fac: 0.5 };
                }
            }
            dyn_old = dyno.max(f64::EPSILON);
            for (zi, di) in w.z.iter_mut().zip(w.dz.iter()) {
                *zi += di;
            }
            if k >= 2 && self.faccon * dyno <= fnewt {
                return Newton::Converged { iters: k + 1, theta, exact: false };
            }
        }
        Newton::Failed { fac: 0.5 }
    }

    /// Exact Newton from w.z_start (w.fz, w.r evaluated there); see the module docs.
    fn newton_exact(&mut self, sys: &dyn OdeSystem, t0: f64, hd: f64, fnewt: f64) -> Newton {
        let n = self.n;
        let w = &mut self.w;
        w.z.copy_from_slice(&w.z_start);
        let mut merit = stage_norm(&w.r, &w.inv_sc);
        let mut dyn_old = 0.0f64;
        // Whether the previous step was a plain Newton step, and not the first one.
        let mut prev_plain = false;
        // Largest residual ratio of the last plain step over the significant components.
        let mut rho_max = 1.0f64;
        let mut iters = 0;
        let mut theta = 1.0;
        loop {
            if iters >= NIT_EXACT {
                return Newton::Failed { fac: 0.5 };
            }
            iters += 1;
            for j in 0..3 {
                for i in 0..n {
                    w.ys[i] = w.x0[i] + w.z[j * n + i];
                }
                eval_jac(sys, t0 + C[j] * hd, &w.ys, &w.fz[j * n..(j + 1) * n], &mut w.stage_jac[j], &mut self.stats);
            }
            if !factor_stage_matrix(
                n,
                hd,
                [&w.stage_jac[0], &w.stage_jac[1], &w.stage_jac[2]],
                &mut self.stats,
                &mut w.lu_x,
            ) {
                return Newton::Failed { fac: 0.5 };
            }
            if !newton_solve(&w.lu_x, n, hd, &w.r, &mut w.dz) {
                return Newton::Failed { fac: 0.5 };
            }
            let dyno = stage_norm(&w.dz, &w.inv_sc);
            if !dyno.is_finite() {
                return Newton::Failed { fac: 0.25 };
            }
            let mut state_ok = dyno <= 1e-3 * fnewt;
            if prev_plain {
                theta = dyno / dyn_old;
                state_ok |= theta < 1.0 && theta / (1.0 - theta) * dyno <= fnewt;
            }
            // Converged in the state; also require the residual to be small, or to have been
            // shrinking superlinearly, or to have stopped shrinking (rounding floor; large
            // steps): a residual that shrinks at a rate in between means that a stiff
            // component is still off its manifold, on the slow branch of Newton on a power.
            let residual_ok = merit <= 1.0 || prev_plain && !(0.05..=0.7).contains(&rho_max);
            if state_ok && residual_ok {
                for (zi, di) in w.z.iter_mut().zip(w.dz.iter()) {
                    *zi += di;
                }
                break;
            }
            // Plain step.
            for k in 0..3 * n {
                w.zt[k] = w.z[k] + w.dz[k];
            }
            let ok_plain = eval_stages(sys, t0, &w.x0, hd, &w.zt, &mut w.ft, &mut w.ys, &mut self.stats);
            let m_plain = if ok_plain {
                residual(n, hd, &w.zt, &w.ft, &mut w.rt);
                stage_norm(&w.rt, &w.inv_sc)
            } else {
                f64::INFINITY
            };
            // Per-component power-law acceleration from the residual ratio of the plain step.
            let mut m_acc = f64::INFINITY;
            let mut rho_new = 0.0f64;
            if ok_plain {
                let mut any = false;
                for j in 0..3 {
                    for i in 0..n {
                        let k = j * n + i;
                        // Stage-local residuals (A⁻¹ ⊗ I) r before and after the plain step.
                        let (mut g0, mut g1) = (0.0, 0.0);
                        for l in 0..3 {
                            g0 += AINV[j][l] * w.r[l * n + i];
                            g1 += AINV[j][l] * w.rt[l * n + i];
                        }
                        let mut s = 1.0;
                        if (g0 * w.inv_sc[i]).abs() > 1.0 {
                            let rho = g1 / g0;
                            rho_new = rho_new.max(rho.abs());
                            if rho > 1e-3 && rho < 0.36 {
                                s = power_from_ratio(rho);
                                any = true;
                            } else if (0.36..0.6).contains(&rho) {
                                // Mixed powers (the effective power falls along the ray).
                                s = 2.5;
                                any = true;
                            }
                        }
                        w.za[k] = w.z[k] + s * w.dz[k];
                    }
                }
                if any && eval_stages(sys, t0, &w.x0, hd, &w.za, &mut w.fa, &mut w.ys, &mut self.stats) {
                    residual(n, hd, &w.za, &w.fa, &mut w.ra);
                    m_acc = stage_norm(&w.ra, &w.inv_sc);
                }
            }
            dyn_old = dyno.max(f64::EPSILON);
            if m_acc < m_plain {
                std::mem::swap(&mut w.z, &mut w.za);
                std::mem::swap(&mut w.fz, &mut w.fa);
                std::mem::swap(&mut w.r, &mut w.ra);
                merit = m_acc;
                prev_plain = false;
                rho_max = 1.0;
            } else if ok_plain && m_plain.is_finite() {
                std::mem::swap(&mut w.z, &mut w.zt);
                std::mem::swap(&mut w.fz, &mut w.ft);
                std::mem::swap(&mut w.r, &mut w.rt);
                merit = m_plain;
                prev_plain = iters > 1;
                rho_max = rho_new;
            } else {
                return Newton::Failed { fac: 0.25 };
            }
        }
        self.faccon = (theta / (1.0 - theta)).clamp(f64::EPSILON, 1.0);
        Newton::Converged { iters, theta, exact: true }
    }

    /// Embedded error estimate, filtered by (I − h γ0 J)⁻¹ (`lu_e`); `refine` re-evaluates f at
    /// x0 + err when the first estimate fails.
    fn error_estimate(
        &mut self,
        sys: &dyn OdeSystem,
        t0: f64,
        hd: f64,
        lu_e: &Lu,
        itol: &Tolerances,
        refine: bool,
    ) -> f64 {
        let n = self.n;
        let w = &mut self.w;
        for i in 0..n {
            w.tmp[i] = GAMMA0 * (DD[0] * w.z[i] + DD[1] * w.z[n + i] + DD[2] * w.z[2 * n + i]);
            w.ev[i] = GAMMA0 * hd * w.f0[i] + w.tmp[i];
        }
        if !lu_e.solve(&mut w.ev) {
            return f64::INFINITY;
        }
        let mut err = err_norm(&w.ev, &w.x0, &w.x1, itol);
        if refine && !(err < 1.0) && err.is_finite() {
            for i in 0..n {
                w.ys[i] = w.x0[i] + w.ev[i];
            }
            let mut fr = vec![0.0; n];
            sys.rhs(t0, &w.ys, &mut fr);
            self.stats.rhs_evals += 1;
            if fr.iter().all(|v| v.is_finite()) {
                for i in 0..n {
                    w.ev[i] = GAMMA0 * hd * fr[i] + w.tmp[i];
                }
                if !lu_e.solve(&mut w.ev) {
                    return f64::INFINITY;
                }
                err = err_norm(&w.ev, &w.x0, &w.x1, itol);
            }
        }
        if err.is_nan() {
            f64::INFINITY
        } else {
            err
        }
    }

    /// Solves the stage equations for a step `hd` from (t0, w.x0): simplified Newton, then (J
    /// refreshed if stale) again, then exact Newton.
    fn solve_stages(&mut self, sys: &dyn OdeSystem, t0: f64, hd: f64, fnewt: f64, extrapolate: bool) -> Newton {
        let mut lu = std::mem::take(&mut self.w.lu_s);
        let res = self.solve_stages_with(sys, t0, hd, fnewt, extrapolate, &mut lu);
        self.w.lu_s = lu;
        res
    }

    /// [`Radau5::solve_stages`] with the storage `lu` for the simplified Newton matrix.
    fn solve_stages_with(
        &mut self,
        sys: &dyn OdeSystem,
        t0: f64,
        hd: f64,
        fnewt: f64,
        extrapolate: bool,
        lu: &mut Lu,
    ) -> Newton {
        let n = self.n;
        let mut refreshed = false;
        loop {
            if !factor_stage_matrix(n, hd, [&self.jac, &self.jac, &self.jac], &mut self.stats, lu) {
                return Newton::Failed { fac: 0.5 };
            }
            let lu: &Lu = lu;
            if !self.choose_guess(sys, t0, hd, lu, extrapolate) {
                return Newton::Failed { fac: 0.25 };
            }
            let res = self.newton_simplified(sys, t0, hd, fnewt, lu);
            if let c @ Newton::Converged { .. } = res {
                return c;
            }
            if !self.jac_fresh && !refreshed {
                let w = &mut self.w;
                eval_jac(sys, t0, &w.x0, &w.f0, &mut self.jac, &mut self.stats);
                self.jac_fresh = true;
                refreshed = true;
                continue;
            }
            // Exact Newton from the same guess (w.fz, w.r were overwritten by the simplified run).
            let w = &mut self.w;
            if !eval_stages(sys, t0, &w.x0, hd, &w.z_start, &mut w.fz, &mut w.ys, &mut self.stats) {
                return Newton::Failed { fac: 0.25 };
            }
            residual(n, hd, &w.z_start, &w.fz, &mut w.r);
            return self.newton_exact(sys, t0, hd, fnewt);
        }
    }
}

impl Integrator for Radau5 {
    fn advance_observed(
        &mut self,
        sys: &dyn OdeSystem,
        t: &mut f64,
        x: &mut [f64],
        t_end: f64,
        on_step: &mut dyn FnMut(f64, &[f64]),
    ) -> Result<(), SolveError> {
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
            self.w.f0.copy_from_slice(&self.last_f);
        } else {
            self.cont_valid = false;
            self.jac_valid = false;
            self.h_acc = 0.0;
            sys.rhs(*t, x, &mut self.w.f0);
            self.stats.rhs_evals += 1;
        }
        if self.w.f0.iter().any(|v| !v.is_finite()) || x.iter().any(|v| !v.is_finite()) {
            return Err(SolveError::NonFinite { t: *t });
        }

        let mut h = self.h.abs();
        let mut first = false;
        if h == 0.0 {
            first = true;
            h = if self.tol.h_init > 0.0 {
                self.tol.h_init
            } else {
                initial_step(sys, *t, x, &self.w.f0, dir, span.abs(), 5, &itol, &mut self.stats)
            };
        }
        h = h.min(h_max);

        let mut steps = 0usize;
        let mut last_rejected = false;
        let mut newton_failed = false;
        loop {
            let remaining = (t_end - *t) * dir;
            if remaining <= 0.0 {
                break;
            }
            if steps >= self.tol.max_steps {
                self.h = h;
                self.cont_valid = false;
                return Err(SolveError::TooManySteps { t: *t, steps });
            }
            steps += 1;
            let h_min = 10.0 * f64::EPSILON * t.abs();
            if !(h > h_min) {
                self.h = 0.0;
                self.cont_valid = false;
                return Err(if newton_failed {
                    SolveError::NewtonFailed { t: *t, h }
                } else {
                    SolveError::StepTooSmall { t: *t, h }
                });
            }
            let last = h * 1.01 >= remaining;
            let hs = if last { remaining } else { h };
            let hd = dir * hs;
            let t0 = *t;
            self.w.x0.copy_from_slice(x);
            for (s, xi) in self.w.inv_sc.iter_mut().zip(x.iter()) {
                *s = 1.0 / (itol.atol + itol.rtol * xi.abs());
            }

            if !self.jac_valid {
                let w = &mut self.w;
                eval_jac(sys, t0, &w.x0, &w.f0, &mut self.jac, &mut self.stats);
                self.jac_valid = true;
                self.jac_fresh = true;
            }

            let (iters, theta) = match self.solve_stages(sys, t0, hd, fnewt, !first) {
                Newton::Converged { iters, theta, exact } => {
                    // Newton-limited step: after the exact mode was needed, do not grow past
                    // where it was cheap, shrink where it was expensive; relax the bound while
                    // the simplified mode copes.
                    self.h_newton = if exact {
                        hs * if iters < NEWTON_COSTLY { 1.0 } else { NEWTON_SHRINK }
                    } else {
                        self.h_newton.max(hs) * NEWTON_RELAX
                    };
                    (iters, theta)
                }
                Newton::Failed { fac } => {
                    self.stats.rejected += 1;
                    newton_failed = true;
                    last_rejected = true;
                    h = hs * fac.clamp(0.05, 0.5);
                    self.h_newton = h;
                    continue;
                }
            };
            newton_failed = false;

            let w = &mut self.w;
            for i in 0..n {
                w.x1[i] = w.x0[i] + w.z[2 * n + i];
            }
            // Error estimate with the filter (I − h γ0 J)⁻¹.
            let mut lu_e = std::mem::take(&mut self.w.lu_e);
            let e = lu_e.matrix_mut(n);
            for r in 0..n {
                for c in 0..n {
                    e[r * n + c] = if r == c { 1.0 } else { 0.0 } - hd * GAMMA0 * self.jac[(r, c)];
                }
            }
            self.stats.lu_decomps += 1;
            let err = if lu_e.factor() {
                self.error_estimate(sys, t0, hd, &lu_e, &itol, first || last_rejected)
            } else {
                f64::INFINITY
            };
            self.w.lu_e = lu_e;

            let fac =
                SAFE.min(SAFE * (1.0 + 2.0 * NIT_SIMPLIFIED as f64) / (iters as f64 + 2.0 * NIT_SIMPLIFIED as f64));
            let mut quot = (err.powf(0.25) / fac).clamp(1.0 / GROW_MAX, SHRINK_MAX);
            if !quot.is_finite() {
                quot = SHRINK_MAX;
            }
            if err < 1.0 {
                // Accept.
                let t_new = if last { t_end } else { t0 + hd };
                let w = &mut self.w;
                sys.rhs(t_new, &w.x1, &mut self.last_f);
                self.stats.rhs_evals += 1;
                if w.x1.iter().any(|v| !v.is_finite()) || self.last_f.iter().any(|v| !v.is_finite()) {
                    self.cont_valid = false;
                    self.h = 0.0;
                    return Err(SolveError::NonFinite { t: t0 });
                }
                self.stats.accepted += 1;
                // Gustafsson's predictive controller.
                if self.h_acc > 0.0 {
                    let facgus = ((self.h_acc / hs) * (err * err / self.err_acc).powf(0.25) / SAFE)
                        .clamp(1.0 / GROW_MAX, SHRINK_MAX);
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
                h = h_new.min(h_max).min(self.h_newton);
                x.copy_from_slice(&w.x1);
                *t = t_new;
                on_step(*t, x);
                w.f0.copy_from_slice(&self.last_f);
                self.last_z.copy_from_slice(&w.z);
                self.last_hd = hd;
                self.cont_valid = true;
                first = false;
                last_rejected = false;
                // Reuse the Jacobian on the next step only if Newton converged very fast.
                if theta <= THETA_REUSE {
                    self.jac_fresh = false;
                } else {
                    self.jac_valid = false;
                }
            } else {
                self.stats.rejected += 1;
                h = if first { hs * 0.1 } else { hs / quot };
                last_rejected = true;
            }
        }
        self.h = h;
        self.last_t = t_end;
        self.last_x.copy_from_slice(x);
        *t = t_end;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn restart(&mut self) {
        let h = self.h;
        self.reset();
        self.h = h;
    }

    fn reset(&mut self) {
        self.h = 0.0;
        self.cont_valid = false;
        self.jac_valid = false;
        self.faccon = 1.0;
        self.h_newton = f64::INFINITY;
        self.h_acc = 0.0;
        self.err_acc = 1e-2;
    }
}
