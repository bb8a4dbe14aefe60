//! Interpolation of the `profile` = 2 table: points (t_i, θ_i), i = 1..n, t strictly increasing.
//! Outside [t_1, t_n] the command is held (θ_1 before, θ_n after; rate 0).
//!
//! - linear: θ piecewise linear; the rate is the slope of the segment [t_i, t_i+1) containing t
//!   (right-continuous at the points).
//! - cubic: the monotone piecewise-cubic Hermite interpolant (Fritsch–Carlson, the PCHIP slopes
//!   of Fritsch & Butland): C¹, no overshoot between points (a monotone table gives a monotone
//!   command), slope 0 at t_1 and t_n so that it joins the held ends C¹. With two points it is
//!   the cubic blend θ_1 + (θ_2 − θ_1)·s²(3 − 2s) of the `profile` = 1 program.

/// Interpolation of the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Cubic,
}

/// (θ(t), θ̇(t)) of the table `t`, `theta` (same length ≥ 2, `t` strictly increasing: checked
/// by the caller).
pub fn eval(t: &[f64], theta: &[f64], interp: Interpolation, x: f64) -> (f64, f64) {
    let n = t.len().min(theta.len());
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let (first, last) = (0, n - 1);
    if x <= t[first] {
        return (theta[first], 0.0);
    }
    if x >= t[last] {
        return (theta[last], 0.0);
    }
    // t[i] <= x < t[i + 1]
    let i = t[..n].partition_point(|&ti| ti <= x).saturating_sub(1).min(n - 2);
    let h = t[i + 1] - t[i];
    let delta = (theta[i + 1] - theta[i]) / h;
    match interp {
        Interpolation::Linear => (theta[i] + delta * (x - t[i]), delta),
        Interpolation::Cubic => {
            let d0 = slope(t, theta, i, n);
            let d1 = slope(t, theta, i + 1, n);
            let s = (x - t[i]) / h;
            let (s2, s3) = (s * s, s * s * s);
            let y = (2.0 * s3 - 3.0 * s2 + 1.0) * theta[i]
                + (s3 - 2.0 * s2 + s) * h * d0
                + (-2.0 * s3 + 3.0 * s2) * theta[i + 1]
                + (s3 - s2) * h * d1;
            let dy = (6.0 * s2 - 6.0 * s) / h * theta[i]
                + (3.0 * s2 - 4.0 * s + 1.0) * d0
                + (-6.0 * s2 + 6.0 * s) / h * theta[i + 1]
                + (3.0 * s2 - 2.0 * s) * d1;
            (y, dy)
        }
    }
}

/// The Fritsch–Butland (PCHIP) slope at point `k`; 0 at the ends and at a local extremum.
fn slope(t: &[f64], theta: &[f64], k: usize, n: usize) -> f64 {
    if k == 0 || k + 1 >= n {
        return 0.0;
    }
    let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
    let (d0, d1) = ((theta[k] - theta[k - 1]) / h0, (theta[k + 1] - theta[k]) / h1);
    if d0 * d1 <= 0.0 {
        return 0.0;
    }
    let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
    (w1 + w2) / (w1 / d0 + w2 / d1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_and_held_ends() {
        let (t, y) = ([0.0, 10.0, 20.0], [1.0, 3.0, 2.0]);
        assert_eq!(eval(&t, &y, Interpolation::Linear, -1.0), (1.0, 0.0));
        assert_eq!(eval(&t, &y, Interpolation::Linear, 5.0), (2.0, 0.2));
        assert_eq!(eval(&t, &y, Interpolation::Linear, 10.0), (3.0, -0.1));
        assert_eq!(eval(&t, &y, Interpolation::Linear, 25.0), (2.0, 0.0));
    }

    #[test]
    fn cubic_interpolates_is_c1_and_monotone() {
        let (t, y) = ([0.0, 10.0, 15.0, 40.0], [0.0, 1.0, 1.5, 1.6]);
        for (ti, yi) in t.iter().zip(&y) {
            assert!((eval(&t, &y, Interpolation::Cubic, *ti).0 - yi).abs() < 1e-15);
        }
        let mut prev = -1.0;
        for k in 0..=4000 {
            let x = k as f64 * 0.01;
            let (v, d) = eval(&t, &y, Interpolation::Cubic, x);
            assert!(v >= prev - 1e-15, "monotone at {x}");
            prev = v;
            let e = 1e-6;
            let fd =
                (eval(&t, &y, Interpolation::Cubic, x + e).0 - eval(&t, &y, Interpolation::Cubic, x - e).0) / (2.0 * e);
            assert!((fd - d).abs() < 1e-6, "rate at {x}: {fd} vs {d}");
        }
    }
}
