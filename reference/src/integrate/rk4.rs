//! Classic fixed-step fourth-order Runge–Kutta.

// Index loops over stages and components read like the formulas; `!(x > 0.0)` is meant to
// catch NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord, clippy::too_many_arguments)]

use super::{Integrator, OdeSystem, SolveError, Stats};

/// Fixed-step classic RK4. `advance` takes steps of `h` and shortens the last one so that it ends
/// exactly at `t_end`.
#[derive(Debug, Clone)]
pub struct Rk4 {
    /// Step size, s (> 0; its sign is taken from the direction of integration).
    pub h: f64,
    stats: Stats,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    xs: Vec<f64>,
    x_new: Vec<f64>,
}

impl Rk4 {
    /// An RK4 integrator with step `h`.
    pub fn new(h: f64) -> Self {
        Self {
            h,
            stats: Stats::default(),
            k1: Vec::new(),
            k2: Vec::new(),
            k3: Vec::new(),
            k4: Vec::new(),
            xs: Vec::new(),
            x_new: Vec::new(),
        }
    }

    fn ensure(&mut self, n: usize) {
        if self.k1.len() != n {
            for v in [&mut self.k1, &mut self.k2, &mut self.k3, &mut self.k4, &mut self.xs, &mut self.x_new] {
                v.clear();
                v.resize(n, 0.0);
            }
        }
    }

    /// One RK4 step of size `h` from (t, x) into `self.x_new`.
    fn step(&mut self, sys: &dyn OdeSystem, t: f64, x: &[f64], h: f64) {
        let n = x.len();
        sys.rhs(t, x, &mut self.k1);
        for i in 0..n {
            self.xs[i] = x[i] + 0.5 * h * self.k1[i];
        }
        sys.rhs(t + 0.5 * h, &self.xs, &mut self.k2);
        for i in 0..n {
            self.xs[i] = x[i] + 0.5 * h * self.k2[i];
        }
        sys.rhs(t + 0.5 * h, &self.xs, &mut self.k3);
        for i in 0..n {
            self.xs[i] = x[i] + h * self.k3[i];
        }
        sys.rhs(t + h, &self.xs, &mut self.k4);
        for i in 0..n {
            self.x_new[i] = x[i] + h / 6.0 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        self.stats.rhs_evals += 4;
    }
}

impl Integrator for Rk4 {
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
        let h_abs = self.h.abs();
        if !(h_abs > 0.0) || !h_abs.is_finite() {
            return Err(SolveError::StepTooSmall { t: *t, h: self.h });
        }
        // Number of steps: the last one is shortened; a remainder below 1e-10·h is absorbed into
        // the previous step rather than taken as a step of its own.
        let ratio = span.abs() / h_abs;
        let n_full = if ratio.fract() < 1e-10 * ratio.max(1.0) { ratio.floor() } else { ratio.ceil() };
        let n_steps = (n_full.max(1.0)) as u64;
        let t0 = *t;
        for k in 0..n_steps {
            let tk = *t;
            let t_next = if k + 1 == n_steps { t_end } else { t0 + dir * h_abs * (k + 1) as f64 };
            let h = t_next - tk;
            if h == 0.0 {
                continue;
            }
            self.step(sys, tk, x, h);
            if self.x_new.iter().any(|v| !v.is_finite()) {
                // x and t stay at the last finite state.
                return Err(SolveError::NonFinite { t: tk });
            }
            x.copy_from_slice(&self.x_new);
            self.stats.accepted += 1;
            *t = t_next;
            on_step(*t, x);
        }
        *t = t_end;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn reset(&mut self) {}
    fn restart(&mut self) {}
}
