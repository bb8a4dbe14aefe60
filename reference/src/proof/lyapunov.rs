//! One common quadratic Lyapunov function for the whole box: the linearised held loop stays
//! exponentially stable when G **varies in time** inside the box (Eq 56's lc(t)·Tc/I(t)), which
//! frozen-G Schur stability ([`super::schur`]) does not imply.
//!
//! # The statement
//! For a symmetric P and a γ < 1: if P ≻ 0 and γ²·P − AᵀPA ≻ 0 for every A of the set the step
//! matrices can take, then V(x) = xᵀPx shrinks by at least γ² at every step whatever sequence of
//! such matrices the loop meets, so |x_k|_P ≤ γ^k·|x_0|_P. With A = I + M (M = A − I of
//! [`super::matrix::Shifted`], kept apart to avoid cancellation):
//!
//! ```text
//! γ²P − AᵀPA = −(MᵀP + PM + MᵀPM) − (1 − γ²)·P
//! ```
//!
//! # Which matrices a time-varying G(t) gives
//! Over one step with τa constant, Q and Θ̃ integrate G(t)·Δ(t) with Δ(t) affine in (Δ_k, Δc),
//! and every weight is nonnegative (e^(−s/τa), 1 − e^(−s/τa), (h − s)·…): each entry of the exact
//! step matrix is G's weighted mean times the frozen-G entry's weight, so it lies in the
//! **interval** step matrix evaluated with G ∈ [min G, max G] over that step (the entries taken
//! independently, as interval arithmetic does). If |Ġ| ≤ `g_rate`, G moves at most δ = g_rate·h
//! in a step: the step matrix lies in the interval matrix of the sub-box containing G(t_k), its G
//! side widened by δ on both sides (clipped to the box). The branch-and-bound verifies every leaf
//! so widened. τa is constant over a run (an actuator's lag), anywhere in the box.
//!
//! # Finding P (floating point; only the verification is a proof)
//! On a grid of the box, maximise t subject to −(MᵢᵀP + PMᵢ + MᵢᵀPMᵢ) ⪰ t·I, I ⪯ P ⪯ c·I:
//! a small semidefinite program, solved here by a log-det barrier method with Newton steps
//! ([`find_common_p`]; n(n+1)/2 + 1 ≤ 11 unknowns). Then 1 − γ² = t/(2·λmax(P)) leaves t/2 of
//! room between the grid points.
//!
//! # The verification (intervals)
//! On a sub-box the interval matrix D = γ²P − AᵀPA is enclosed (P a point matrix, M an interval
//! matrix) and an interval Cholesky factorisation is run on it: if every pivot's lower end is
//! positive, every symmetric matrix with entries in D is positive definite (the pivots of each member
//! lie in the computed intervals). P ≻ 0 itself is checked the same way. A sub-box whose
//! factorisation fails is halved across its longest relative side; a floating-point failure at
//! its centre means **this P** does not work there (undecided, not a counterexample to
//! stability: another P, or none, may exist).

use std::time::Instant;

use nalgebra::DMatrix;

use super::interval::{Iv, IvError};
use super::matrix::{zoh, IMat, Shifted};
use super::schur::{Limits, LoopSpec, ParamBox, Verdict};

/// The upper bound c of P ⪯ c·I in the program (P ⪰ I normalises it).
pub const P_CEILING: f64 = 1.0e4;

/// One LMI block of the program: F = F0 + Σ_k x_k·F_k (P's unknowns) + t·F_t.
struct Block {
    f0: DMatrix<f64>,
    dp: Vec<DMatrix<f64>>,
    dt: DMatrix<f64>,
}

/// A candidate P (floating point) and the program's optimum t.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub p: DMatrix<f64>,
    pub t: f64,
}

/// M = A − I at a point (G, τa) (the midpoint of the interval evaluation, no cancellation).
fn point_m(g: f64, tau: f64, spec: &LoopSpec) -> Result<DMatrix<f64>, IvError> {
    let z = zoh(Iv::point(g), Iv::point(tau), spec.h)?;
    let k = spec.k.map(|x| Iv::point(x.mid()));
    Ok(match Shifted::new(&z, k, spec.late) {
        Shifted::InStep(m) => DMatrix::from_fn(3, 3, |i, j| m.0[i][j].mid()),
        Shifted::Late(m) => DMatrix::from_fn(4, 4, |i, j| m.0[i][j].mid()),
    })
}

/// The symmetric basis matrix of unknown `idx` (upper-triangle order (0,0), (0,1), … (n−1,n−1)).
fn basis(n: usize, idx: usize) -> DMatrix<f64> {
    let mut k = 0;
    for a in 0..n {
        for b in a..n {
            if k == idx {
                let mut e = DMatrix::zeros(n, n);
                e[(a, b)] = 1.0;
                e[(b, a)] = 1.0;
                return e;
            }
            k += 1;
        }
    }
    DMatrix::zeros(n, n)
}

/// −(MᵀE + EM + MᵀEM): the Lyapunov decrease's linear map applied to E.
fn decrease(m: &DMatrix<f64>, e: &DMatrix<f64>) -> DMatrix<f64> {
    let mt = m.transpose();
    -(&mt * e + e * m + &mt * e * m)
}

/// Finds a candidate P on a `ng` × `nt` grid of the box (module doc), or None if the barrier
/// method fails (no strictly feasible start, a singular Newton system) or t* ≤ 0 (no common P
/// on the grid).
pub fn find_common_p(bx: &ParamBox, spec: &LoopSpec, ng: usize, nt: usize) -> Result<Option<Candidate>, IvError> {
    let mut ms = Vec::new();
    for i in 0..ng {
        for j in 0..nt {
            let u = |i: usize, n: usize| if n > 1 { i as f64 / (n - 1) as f64 } else { 0.5 };
            let g = bx.g.lo + (bx.g.hi - bx.g.lo) * u(i, ng);
            let t = bx.tau.lo + (bx.tau.hi - bx.tau.lo) * u(j, nt);
            ms.push(point_m(g, t, spec)?);
        }
    }
    let n = ms.first().map_or(3, |m| m.nrows());
    let nv = n * (n + 1) / 2;
    let basis: Vec<DMatrix<f64>> = (0..nv).map(|k| basis(n, k)).collect();
    // Per constraint block, the derivative of F with respect to each P unknown, and to t.
    let eye = DMatrix::<f64>::identity(n, n);
    let mut blocks: Vec<Block> = ms
        .iter()
        .map(|m| Block { f0: DMatrix::zeros(n, n), dp: basis.iter().map(|e| decrease(m, e)).collect(), dt: -&eye })
        .collect();
    // P − I ⪰ 0 and c·I − P ⪰ 0 (no t).
    blocks.push(Block { f0: -&eye, dp: basis.clone(), dt: DMatrix::zeros(n, n) });
    blocks.push(Block { f0: &eye * P_CEILING, dp: basis.iter().map(|e| -e).collect(), dt: DMatrix::zeros(n, n) });
    let value = |x: &[f64], blk: &Block| {
        let mut f = blk.f0.clone();
        for (xk, d) in x[..nv].iter().zip(&blk.dp) {
            f += d * *xk;
        }
        f + &blk.dt * x[nv]
    };
    // Start: P = 2I, t below every block's smallest eigenvalue.
    let mut x = vec![0.0; nv + 1];
    for (k, e) in basis.iter().enumerate() {
        if e.trace() > 0.0 {
            x[k] = 2.0;
        }
    }
    let mut tmin = f64::INFINITY;
    for blk in &blocks[..ms.len()] {
        let f = value(&x, blk);
        let l = f.symmetric_eigenvalues().min();
        tmin = tmin.min(l);
    }
    x[nv] = tmin - 1.0;
    let barrier = |x: &[f64]| -> Option<f64> {
        let mut s = 0.0;
        for blk in &blocks {
            let ch = value(x, blk).cholesky()?;
            s -= 2.0 * ch.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
        }
        Some(s)
    };
    let dims = (blocks.len() * n) as f64;
    let mut s = 1.0 / x[nv].abs().max(1e-6);
    // A Newton system that goes singular late in the path ends it: x stays strictly feasible.
    'path: for _outer in 0..40 {
        for _newton in 0..60 {
            let mut grad = vec![0.0; nv + 1];
            let mut hess = DMatrix::<f64>::zeros(nv + 1, nv + 1);
            grad[nv] = -s;
            for blk in &blocks {
                let Some(fi) = value(&x, blk).try_inverse() else { break 'path };
                let ds: Vec<DMatrix<f64>> = blk.dp.iter().chain(std::iter::once(&blk.dt)).map(|d| &fi * d).collect();
                for (k, dk) in ds.iter().enumerate() {
                    grad[k] -= dk.trace();
                    for (l, dl) in ds.iter().enumerate().skip(k) {
                        let v = (dk * dl).trace();
                        hess[(k, l)] += v;
                        if l != k {
                            hess[(l, k)] += v;
                        }
                    }
                }
            }
            let Some(ch) = hess.clone().cholesky() else { break 'path };
            let step = ch.solve(&DMatrix::from_column_slice(nv + 1, 1, &grad));
            let decrement: f64 = (0..=nv).map(|k| grad[k] * step[(k, 0)]).sum::<f64>();
            if decrement < 1e-10 {
                break;
            }
            // Backtracking: stay strictly feasible, decrease s·(−t) + barrier.
            let obj = |x: &[f64]| barrier(x).map(|b| b - s * x[nv]);
            let Some(f0) = obj(&x) else { break 'path };
            let mut alpha = 1.0;
            loop {
                let y: Vec<f64> = (0..=nv).map(|k| x[k] - alpha * step[(k, 0)]).collect();
                if let Some(f1) = obj(&y) {
                    if f1 <= f0 - 0.25 * alpha * decrement {
                        x = y;
                        break;
                    }
                }
                alpha *= 0.5;
                if alpha < 1e-12 {
                    break;
                }
            }
            if alpha < 1e-12 {
                break;
            }
        }
        if dims / s < 1e-6 * x[nv].abs().max(1e-12) {
            break;
        }
        s *= 8.0;
    }
    if x[nv] <= 0.0 {
        return Ok(None);
    }
    let mut p = DMatrix::zeros(n, n);
    for (xk, e) in x[..nv].iter().zip(&basis) {
        p += e * *xk;
    }
    Ok(Some(Candidate { p, t: x[nv] }))
}

/// The result of [`prove_common_lyapunov`].
#[derive(Debug, Clone, PartialEq)]
pub struct LyapunovProof {
    pub verdict: Verdict,
    /// P (as proved: these floats exactly), γ² and an upper bound of γ = √γ².
    pub p: Vec<Vec<f64>>,
    pub gamma_sq: f64,
    pub gamma_hi: f64,
    /// |Ġ| ≤ g_rate (s⁻³) covered, and the widening δ = g_rate·h of the G side.
    pub g_rate: f64,
    pub widen: f64,
    pub late: bool,
    pub sub_boxes: usize,
    pub proved_boxes: usize,
    pub max_depth: usize,
    /// The smallest pivot lower end over the proved leaves.
    pub worst_pivot: f64,
    /// Where this P fails in floating point (undecided), or the leaf that stopped the run.
    pub failing_point: Option<(f64, f64)>,
    pub wall_s: f64,
}

fn transpose<const N: usize>(m: &IMat<N>) -> IMat<N> {
    let mut t = IMat::<N>::zeros();
    for i in 0..N {
        for j in 0..N {
            t.0[i][j] = m.0[j][i];
        }
    }
    t
}

/// The smallest lower end of the interval Cholesky pivots of the symmetric interval matrix `d`
/// (each off-diagonal pair intersected), or None when a pivot's enclosure reaches 0 or below.
#[allow(clippy::needless_range_loop)] // the textbook index form of the factorisation
pub fn cholesky_min_pivot<const N: usize>(d: &IMat<N>) -> Option<f64> {
    let mut s = d.0;
    for i in 0..N {
        for j in 0..i {
            let (a, b) = (s[i][j], s[j][i]);
            let m = Iv { lo: a.lo.max(b.lo), hi: a.hi.min(b.hi) };
            if m.lo > m.hi {
                return None;
            }
            s[i][j] = m;
            s[j][i] = m;
        }
    }
    let mut l = [[Iv::ZERO; N]; N];
    let mut min_pivot = f64::INFINITY;
    for j in 0..N {
        let mut piv = s[j][j];
        for lk in l[j].iter().take(j) {
            piv = piv - lk.sqr();
        }
        if piv.lo.is_nan() || piv.lo <= 0.0 {
            return None;
        }
        min_pivot = min_pivot.min(piv.lo);
        let ljj = piv.sqrt().ok()?;
        l[j][j] = ljj;
        for i in j + 1..N {
            let mut v = s[i][j];
            for k in 0..j {
                v = v - l[i][k] * l[j][k];
            }
            l[i][j] = v.checked_div(ljj).ok()?;
        }
    }
    Some(min_pivot)
}

/// D = −(MᵀP + PM + MᵀPM) − e·P (e = 1 − γ², taken as exact) over one sub-box, row-major.
pub fn decrease_enclosure(b: &ParamBox, spec: &LoopSpec, p: &[Vec<f64>], e: f64) -> Result<Vec<Vec<Iv>>, IvError> {
    fn go<const N: usize>(m: &IMat<N>, p: &[Vec<f64>], e: f64) -> Vec<Vec<Iv>> {
        let pm = IMat::<N>(std::array::from_fn(|i| std::array::from_fn(|j| Iv::point(p[i][j]))));
        let mt = transpose(m);
        let q = mt.mul(&pm).add(&pm.mul(m)).add(&mt.mul(&pm).mul(m));
        let d = q.scale(-Iv::ONE).sub(&pm.scale(Iv::point(e)));
        d.0.iter().map(|r| r.to_vec()).collect()
    }
    let z = zoh(b.g, b.tau, spec.h)?;
    Ok(match Shifted::new(&z, spec.k, spec.late) {
        Shifted::InStep(m) if p.len() == 3 => go(&m, p, e),
        Shifted::Late(m) if p.len() == 4 => go(&m, p, e),
        _ => return Err(IvError::Invalid(p.len() as f64, p.len() as f64)),
    })
}

/// The smallest pivot of [`decrease_enclosure`] on one (widened) sub-box.
fn leaf_pivot(b: &ParamBox, spec: &LoopSpec, p: &[Vec<f64>], one_minus_g2: f64) -> Result<Option<f64>, IvError> {
    let d = decrease_enclosure(b, spec, p, one_minus_g2)?;
    Ok(match d.len() {
        3 => cholesky_min_pivot(&IMat::<3>(std::array::from_fn(|i| std::array::from_fn(|j| d[i][j])))),
        4 => cholesky_min_pivot(&IMat::<4>(std::array::from_fn(|i| std::array::from_fn(|j| d[i][j])))),
        _ => None,
    })
}

/// P ≻ 0, by interval Cholesky of the point matrix.
fn p_positive(p: &[Vec<f64>]) -> bool {
    fn go<const N: usize>(p: &[Vec<f64>]) -> bool {
        let pm = IMat::<N>(std::array::from_fn(|i| std::array::from_fn(|j| Iv::point(p[i][j]))));
        cholesky_min_pivot(&pm).is_some()
    }
    match p.len() {
        3 => go::<3>(p),
        4 => go::<4>(p),
        _ => false,
    }
}

/// Proves γ²P − AᵀPA ≻ 0 and P ≻ 0 over the box for every step matrix a G(t) with |Ġ| ≤
/// `g_rate` (τa constant) can give (module doc), finding P on a 17 × 9 grid first. Refused if τa
/// ≤ 0 or h is not positive; undecided if no candidate P is found or this P fails somewhere.
pub fn prove_common_lyapunov(
    bx: &ParamBox,
    spec: &LoopSpec,
    g_rate: f64,
    limits: &Limits,
) -> Result<LyapunovProof, IvError> {
    if !(g_rate.is_finite() && g_rate >= 0.0) {
        return Err(IvError::Invalid(g_rate, g_rate));
    }
    let t0 = Instant::now();
    // Rounded outwards: the widened leaf must hold every G within g_rate·h of the leaf.
    let widen = super::interval::next_up(g_rate * spec.h);
    let mut out = LyapunovProof {
        verdict: Verdict::Undecided,
        p: Vec::new(),
        gamma_sq: 1.0,
        gamma_hi: 1.0,
        g_rate,
        widen,
        late: spec.late,
        sub_boxes: 0,
        proved_boxes: 0,
        max_depth: 0,
        worst_pivot: f64::INFINITY,
        failing_point: None,
        wall_s: 0.0,
    };
    let Some(cand) = find_common_p(bx, spec, 17, 9)? else {
        out.wall_s = t0.elapsed().as_secs_f64();
        return Ok(out);
    };
    let n = cand.p.nrows();
    // Symmetric by construction; taken as these exact floats.
    out.p = (0..n).map(|i| (0..n).map(|j| 0.5 * (cand.p[(i, j)] + cand.p[(j, i)])).collect()).collect();
    let lmax = cand.p.clone().symmetric_eigenvalues().max();
    let one_minus_g2 = cand.t / (2.0 * lmax);
    // The proof is for γ² = 1 − e, e = `one_minus_g2` the exact float: its enclosure's upper end.
    let g2 = Iv::ONE - Iv::point(one_minus_g2);
    out.gamma_sq = g2.hi;
    out.gamma_hi = g2.sqrt().map_or(1.0, |g| g.hi);
    if !p_positive(&out.p) {
        out.wall_s = t0.elapsed().as_secs_f64();
        return Ok(out);
    }
    out.verdict = Verdict::Proved;
    let (wg, wt) = (bx.g.hi - bx.g.lo, bx.tau.hi - bx.tau.lo);
    let mut stack = vec![(*bx, 0usize)];
    while let Some((b, depth)) = stack.pop() {
        out.sub_boxes += 1;
        out.max_depth = out.max_depth.max(depth);
        let wide = ParamBox {
            g: Iv {
                lo: super::interval::next_down(b.g.lo - widen).max(bx.g.lo),
                hi: super::interval::next_up(b.g.hi + widen).min(bx.g.hi),
            },
            tau: b.tau,
        };
        if let Some(piv) = leaf_pivot(&wide, spec, &out.p, one_minus_g2)? {
            out.proved_boxes += 1;
            out.worst_pivot = out.worst_pivot.min(piv);
            continue;
        }
        let c = b.center();
        if leaf_pivot(&c, spec, &out.p, one_minus_g2)?.is_none() {
            // Checked in intervals at the point: this P's decrease is not proved there.
            let m = point_m(c.g.lo, c.tau.lo, spec)?;
            let pm = DMatrix::from_fn(n, n, |i, j| out.p[i][j]);
            let d = decrease(&m, &pm) - &pm * one_minus_g2;
            if d.symmetric_eigenvalues().min() <= 0.0 {
                out.verdict = Verdict::Undecided;
                out.failing_point = Some((c.g.lo, c.tau.lo));
                break;
            }
        }
        let rg = if wg > 0.0 { (b.g.hi - b.g.lo) / wg } else { 0.0 };
        let rt = if wt > 0.0 { (b.tau.hi - b.tau.lo) / wt } else { 0.0 };
        let split_g = rg >= rt;
        let side = if split_g { b.g } else { b.tau };
        let mid = side.mid();
        if out.sub_boxes >= limits.max_boxes || rg.max(rt) < limits.min_rel_width || mid <= side.lo || mid >= side.hi {
            out.verdict = Verdict::Undecided;
            out.failing_point = Some((b.g.mid(), b.tau.mid()));
            break;
        }
        let (lo, hi) = (Iv { lo: side.lo, hi: mid }, Iv { lo: mid, hi: side.hi });
        let (l, h) = if split_g {
            (ParamBox { g: lo, ..b }, ParamBox { g: hi, ..b })
        } else {
            (ParamBox { tau: lo, ..b }, ParamBox { tau: hi, ..b })
        };
        stack.push((h, depth + 1));
        stack.push((l, depth + 1));
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_box() -> ParamBox {
        ParamBox { g: Iv { lo: 1.13, hi: 4.05 }, tau: Iv { lo: 2.25, hi: 2.75 } }
    }

    fn spec(late: bool) -> LoopSpec {
        let k = crate::design::braking::linear_gains(0.43, 0.99, 10.0);
        LoopSpec { k: k.map(Iv::point), h: 0.01, late }
    }

    #[test]
    fn interval_cholesky_accepts_definite_and_refuses_indefinite() {
        let pd = IMat::<3>::from_f64([[4.0, 1.0, 0.0], [1.0, 3.0, 0.5], [0.0, 0.5, 2.0]]);
        assert!(cholesky_min_pivot(&pd).is_some_and(|p| p > 1.0));
        let indef = IMat::<3>::from_f64([[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]);
        assert!(cholesky_min_pivot(&indef).is_none());
        // A wide entry that lets a member be singular: refused.
        let mut wide = pd;
        wide.0[0][0] = Iv { lo: 0.0, hi: 4.0 };
        assert!(cholesky_min_pivot(&wide).is_none());
    }

    #[test]
    fn candidate_decreases_on_its_grid() {
        for late in [false, true] {
            let c = find_common_p(&paper_box(), &spec(late), 9, 5).ok().flatten();
            let c = c.unwrap_or_else(|| panic!("no candidate P (late {late})"));
            assert!(c.t > 0.0, "{c:?}");
            let m = point_m(4.05, 2.75, &spec(late)).unwrap_or_else(|_| DMatrix::zeros(1, 1));
            let d = decrease(&m, &c.p);
            assert!(d.symmetric_eigenvalues().min() >= 0.9 * c.t, "{d}");
        }
    }

    #[test]
    fn common_p_proved_for_the_braking_gains_and_refused_for_an_unstable_loop() {
        for late in [false, true] {
            let p = prove_common_lyapunov(&paper_box(), &spec(late), 2.92, &Limits::default());
            let p = p.unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(p.verdict, Verdict::Proved, "late {late}: {p:?}");
            assert!(p.gamma_hi < 1.0 && p.worst_pivot > 0.0);
        }
        // κ1 = 500 is not Schur stable at the equilibrium at τa = 2.25 s (`schur`'s test): no P.
        let k = crate::design::braking::linear_gains(0.43, 0.99, 500.0);
        let sp = LoopSpec { k: k.map(Iv::point), h: 0.01, late: false };
        let p = prove_common_lyapunov(&paper_box(), &sp, 0.0, &Limits { max_boxes: 2000, min_rel_width: 1e-6 });
        assert!(p.is_ok_and(|p| p.verdict != Verdict::Proved));
    }
}
