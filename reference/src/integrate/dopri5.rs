//! Adaptive explicit Runge–Kutta of Dormand and Prince, order 5 with an embedded order-4 error
//! estimate, first-same-as-last, and a PI step-size controller.

// Index loops over stages and components read like the formulas; `!(x > 0.0)` is meant to
// catch NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord, clippy::too_many_arguments)]

use super::{err_norm, Integrator, OdeSystem, SolveError, Stats, Tolerances};

// Butcher tableau of Dormand & Prince (1980), DOPRI5(4) 7M.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (= the last row, FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// b - b̂ (5th minus 4th order weights).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

// Step-size controller (PI, after Hairer–Nørsett–Wanner II.4).
const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
const ALPHA: f64 = 0.2 - 0.75 * BETA;

/// Adaptive Dormand–Prince 5(4) with FSAL and a PI controller. The last accepted step size is kept
/// between [`Integrator::advance`] calls (the final step of a call may be shortened to hit
/// `t_end`; the unshortened proposal is what is carried over).
#[derive(Debug, Clone)]
pub struct Dopri5 {
    pub tol: Tolerances,
    stats: Stats,
    /// Proposed next step size (0 = choose automatically).
    h: f64,
    err_old: f64,
    k: [Vec<f64>; 7],
    x1: Vec<f64>,
    xs: Vec<f64>,
    err: Vec<f64>,
}

impl Dopri5 {
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            stats: Stats::default(),
            h: 0.0,
            err_old: 1e-4,
            k: Default::default(),
            x1: Vec::new(),
            xs: Vec::new(),
            err: Vec::new(),
        }
    }

    /// The step size that the next step will try (0 before the first step).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    fn ensure(&mut self, n: usize) {
        if self.x1.len() != n {
            for v in self.k.iter_mut().chain([&mut self.x1, &mut self.xs, &mut self.err]) {
                v.clear();
                v.resize(n, 0.0);
            }
        }
    }
}

/// Overflow-safe weighted RMS norm of v/scale (scale_i = atol + rtol|x_i|).
pub(crate) fn scaled_rms(v: &[f64], x: &[f64], tol: &Tolerances) -> f64 {
    let n = v.len().max(1) as f64;
    let mut m = 0.0f64;
    for (vi, xi) in v.iter().zip(x) {
        let r = (vi / (tol.atol + tol.rtol * xi.abs())).abs();
        if r.is_nan() {
            return f64::NAN;
        }
        m = m.max(r);
    }
    if m == 0.0 || !m.is_finite() {
        return m;
    }
    let s: f64 = v.iter().zip(x).map(|(vi, xi)| (vi / (tol.atol + tol.rtol * xi.abs()) / m).powi(2)).sum();
    m * (s / n).sqrt()
}

/// Initial step size after Hairer–Nørsett–Wanner (II.4), for a method of order `order`; guarded
/// against overflow and zero/NaN results. `f0` = f(t, x). Returns a positive magnitude.
pub(crate) fn initial_step(
    sys: &dyn OdeSystem,
    t: f64,
    x: &[f64],
    f0: &[f64],
    dir: f64,
    span: f64,
    order: i32,
    tol: &Tolerances,
    stats: &mut Stats,
) -> f64 {
    let n = x.len();
    let d0 = scaled_rms(x, x, tol);
    let d1 = scaled_rms(f0, x, tol);
    let mut h0 = if d0 < 1e-5 || d1 < 1e-5 || !d1.is_finite() { 1e-6 } else { 0.01 * d0 / d1 };
    if !(h0 > 0.0) || !h0.is_finite() {
        h0 = 1e-6;
    }
    h0 = h0.min(span);
    let x1: Vec<f64> = (0..n).map(|i| x[i] + dir * h0 * f0[i]).collect();
    let mut f1 = vec![0.0; n];
    sys.rhs(t + dir * h0, &x1, &mut f1);
    stats.rhs_evals += 1;
    let df: Vec<f64> = (0..n).map(|i| f1[i] - f0[i]).collect();
    let d2 = scaled_rms(&df, x, tol) / h0;
    let dm = d1.max(d2);
    let h1 = if !dm.is_finite() {
        h0 * 1e-3
    } else if dm <= 1e-15 {
        (h0 * 1e-3).max(1e-6)
    } else {
        (0.01 / dm).powf(1.0 / (order as f64 + 1.0))
    };
    let mut h = (100.0 * h0).min(h1).min(span);
    if tol.h_max > 0.0 {
        h = h.min(tol.h_max);
    }
    if !(h > 0.0) || !h.is_finite() {
        h = (span * 1e-6).max(f64::MIN_POSITIVE);
    }
    h
}

impl Integrator for Dopri5 {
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
        let tol = self.tol;
        let h_max = if tol.h_max > 0.0 { tol.h_max } else { span.abs() };

        // The derivative at the starting point is always evaluated afresh: `advance` may be
        // called with another system than last time (a new held input in a sampled loop), and a
        // derivative cached from the previous call would then be silently wrong. Within one
        // call, FSAL reuses the last stage.
        {
            let (k0, _) = self.k.split_at_mut(1);
            sys.rhs(*t, x, &mut k0[0]);
            self.stats.rhs_evals += 1;
            if self.k[0].iter().any(|v| !v.is_finite()) {
                return Err(SolveError::NonFinite { t: *t });
            }
        }

        let mut h = self.h.abs();
        if h == 0.0 {
            h = if tol.h_init > 0.0 {
                tol.h_init
            } else {
                initial_step(sys, *t, x, &self.k[0], dir, span.abs(), 5, &tol, &mut self.stats)
            };
        }
        h = h.min(h_max);

        let mut steps = 0usize;
        let mut last_rejected = false;
        loop {
            let remaining = (t_end - *t) * dir;
            if remaining <= 0.0 {
                break;
            }
            if steps >= tol.max_steps {
                return Err(SolveError::TooManySteps { t: *t, steps });
            }
            steps += 1;
            let h_min = 10.0 * f64::EPSILON * t.abs();
            if !(h > h_min) {
                return Err(SolveError::StepTooSmall { t: *t, h });
            }
            // Hit t_end exactly; avoid leaving a sliver.
            let last = h >= remaining * (1.0 - 1e-12) || h * 1.01 >= remaining;
            let hs = if last { remaining } else { h };
            let hd = dir * hs;
            let tt = *t;

            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let xs = &mut self.xs;
            for i in 0..n {
                xs[i] = x[i] + hd * A21 * k1[i];
            }
            sys.rhs(tt + C2 * hd, xs, k2);
            for i in 0..n {
                xs[i] = x[i] + hd * (A31 * k1[i] + A32 * k2[i]);
            }
            sys.rhs(tt + C3 * hd, xs, k3);
            for i in 0..n {
                xs[i] = x[i] + hd * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            sys.rhs(tt + C4 * hd, xs, k4);
            for i in 0..n {
                xs[i] = x[i] + hd * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            sys.rhs(tt + C5 * hd, xs, k5);
            for i in 0..n {
                xs[i] = x[i] + hd * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let t_new = if last { t_end } else { tt + hd };
            sys.rhs(tt + hd, xs, k6);
            for i in 0..n {
                self.x1[i] = x[i] + hd * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
            }
            sys.rhs(t_new, &self.x1, k7);
            self.stats.rhs_evals += 6;
            for i in 0..n {
                self.err[i] = hd * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            }
            let err = err_norm(&self.err, x, &self.x1, &tol);

            if err <= 1.0 {
                // Accept.
                self.stats.accepted += 1;
                x.copy_from_slice(&self.x1);
                *t = t_new;
                on_step(*t, x);
                self.k.swap(0, 6);
                let fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    (SAFETY * err.powf(-ALPHA) * self.err_old.powf(BETA)).clamp(FAC_MIN, FAC_MAX)
                };
                self.err_old = err.max(1e-4);
                let fac = if last_rejected { fac.min(1.0) } else { fac };
                last_rejected = false;
                // When the step was shortened to hit t_end, do not let the sliver shrink the
                // step carried over to the next call.
                let mut h_new = hs * fac;
                if last && hs < h && fac >= 1.0 {
                    h_new = h_new.max(h);
                }
                h = h_new.min(h_max);
                if x.iter().any(|v| !v.is_finite()) || self.k[0].iter().any(|v| !v.is_finite()) {
                    self.h = h;
                    return Err(SolveError::NonFinite { t: *t });
                }
            } else {
                self.stats.rejected += 1;
                last_rejected = true;
                let fac = if err.is_finite() { (SAFETY * err.powf(-ALPHA)).clamp(FAC_MIN, 1.0) } else { FAC_MIN };
                h = hs * fac;
            }
        }
        self.h = h;
        *t = t_end;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn restart(&mut self) {
        self.err_old = 1e-4;
    }

    fn reset(&mut self) {
        self.h = 0.0;
        self.err_old = 1e-4;
    }
}
