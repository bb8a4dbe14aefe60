//! LU factorization with partial pivoting of the small dense matrices of [`super::Radau5`]: the
//! 3n×3n Newton matrices and the n×n error filter. A general path and fully unrolled fixed-size
//! paths (n = 3, 6, 9).

// Index loops read like the formulas; `!(x > 0.0)` is meant to catch NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

/// LU factorization with partial pivoting of a small dense matrix (row-major), for the 3n×3n
/// Newton matrices and the n×n error filter (n ≤ 10 here, where a plain loop beats a general
/// library routine). The storage is reused between factorizations (no allocation per
/// factorization); the common sizes (3, 6, 9) run fully unrolled on stack copies.
#[derive(Debug, Clone, Default)]
pub(super) struct Lu {
    n: usize,
    a: Vec<f64>,
    piv: Vec<usize>,
}

/// Partial-pivoting elimination of the M×M row-major matrix `a` in place (the size known at
/// compile time, so bounds checks vanish); false if a pivot is zero or non-finite.
fn factor_fixed<const M: usize>(a: &mut [f64], piv: &mut [usize]) -> bool {
    let (a, piv) = (&mut a[..M * M], &mut piv[..M]);
    for k in 0..M {
        let mut p = k;
        let mut best = a[k * M + k].abs();
        for i in k + 1..M {
            let v = a[i * M + k].abs();
            if v > best {
                best = v;
                p = i;
            }
        }
        if !(best > 0.0) || !best.is_finite() {
            return false;
        }
        piv[k] = p;
        if p != k {
            for c in 0..M {
                a.swap(k * M + c, p * M + c);
            }
        }
        let inv = 1.0 / a[k * M + k];
        for i in k + 1..M {
            let l = a[i * M + k] * inv;
            a[i * M + k] = l;
            if l != 0.0 {
                for c in k + 1..M {
                    a[i * M + c] -= l * a[k * M + c];
                }
            }
        }
    }
    true
}

fn solve_fixed<const M: usize>(a: &[f64], piv: &[usize], b: &mut [f64]) {
    let (a, piv, b) = (&a[..M * M], &piv[..M], &mut b[..M]);
    for k in 0..M {
        b.swap(k, piv[k]);
    }
    for i in 0..M {
        let mut s = -0.0;
        for j in 0..i {
            s += a[i * M + j] * b[j];
        }
        b[i] -= s;
    }
    for i in (0..M).rev() {
        let mut s = -0.0;
        for j in i + 1..M {
            s += a[i * M + j] * b[j];
        }
        b[i] = (b[i] - s) / a[i * M + i];
    }
}

impl Lu {
    /// Row-major n×n storage, zeroed, to be filled before [`Lu::factor`].
    pub(super) fn matrix_mut(&mut self, n: usize) -> &mut [f64] {
        self.n = n;
        self.a.clear();
        self.a.resize(n * n, 0.0);
        self.piv.resize(n, 0);
        &mut self.a
    }

    /// Factors the matrix filled via [`Lu::matrix_mut`] in place; false if a pivot is zero or a
    /// value non-finite (the factorization is then unusable).
    pub(super) fn factor(&mut self) -> bool {
        let n = self.n;
        if self.a.len() != n * n || self.piv.len() != n {
            return false;
        }
        match n {
            3 => factor_fixed::<3>(&mut self.a, &mut self.piv),
            6 => factor_fixed::<6>(&mut self.a, &mut self.piv),
            9 => factor_fixed::<9>(&mut self.a, &mut self.piv),
            _ => Self::factor_general(n, &mut self.a, &mut self.piv),
        }
    }

    fn factor_general(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
        for k in 0..n {
            let mut p = k;
            let mut best = a[k * n + k].abs();
            for i in k + 1..n {
                let v = a[i * n + k].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0) || !best.is_finite() {
                return false;
            }
            piv[k] = p;
            let (upper, lower) = a.split_at_mut((k + 1) * n);
            let row_k = &mut upper[k * n..];
            if p != k {
                row_k.swap_with_slice(&mut lower[(p - k - 1) * n..(p - k) * n]);
            }
            let inv = 1.0 / row_k[k];
            let tail_k = &row_k[k + 1..];
            for row_i in lower.chunks_exact_mut(n) {
                let l = row_i[k] * inv;
                row_i[k] = l;
                if l != 0.0 {
                    for (x, &y) in row_i[k + 1..].iter_mut().zip(tail_k) {
                        *x -= l * y;
                    }
                }
            }
        }
        true
    }

    /// Solves in place; false if the result is not finite (or the sizes do not match).
    pub(super) fn solve(&self, b: &mut [f64]) -> bool {
        let n = self.n;
        if b.len() < n || self.a.len() != n * n || self.piv.len() != n {
            return false;
        }
        match n {
            3 => solve_fixed::<3>(&self.a, &self.piv, b),
            6 => solve_fixed::<6>(&self.a, &self.piv, b),
            9 => solve_fixed::<9>(&self.a, &self.piv, b),
            _ => {
                for k in 0..n {
                    b.swap(k, self.piv[k]);
                }
                for (i, row) in self.a.chunks_exact(n).enumerate() {
                    let s: f64 = row[..i].iter().zip(&b[..i]).map(|(l, x)| l * x).sum();
                    b[i] -= s;
                }
                for (i, row) in self.a.chunks_exact(n).enumerate().rev() {
                    let s: f64 = row[i + 1..].iter().zip(&b[i + 1..]).map(|(u, x)| u * x).sum();
                    b[i] = (b[i] - s) / row[i];
                }
            }
        }
        b[..n].iter().all(|v| v.is_finite())
    }
}
