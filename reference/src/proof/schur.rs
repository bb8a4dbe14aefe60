//! Schur stability of the closed held loop over a box of (G, τa), proved by branch-and-bound in
//! interval arithmetic, and a proven bound on its spectral radius.
//!
//! # The criterion (exact, an iff)
//! With M = A − I (w = z − 1, [`Shifted`]) the characteristic polynomial
//! p(z) = det(zI − A) = q(z − 1), q(w) = det(wI − M), is enclosed coefficient by coefficient
//! from the principal minors of the interval matrix M. The bilinear map z = (1 + s)/(1 − s)
//! takes the open unit disc onto the open left half-plane; with w = z − 1 = 2s/(1 − s),
//!
//! ```text
//! Q(s) = (1 − s)^n · p((1 + s)/(1 − s)) = Σ_k q_k (2s)^k (1 − s)^(n−k),
//! c_j  = Σ_{k≤j} q_k 2^k C(n−k, j−k) (−1)^(j−k)     (c_n = (−1)^n p(−1)),
//! ```
//!
//! and p is Schur stable (all roots in |z| < 1) **iff** Q has degree n and is Hurwitz. By the
//! Liénard–Chipart criterion that is: every c_j > 0 and the Hurwitz determinant
//! Δ_{n−1} > 0 — n = 3: c2·c1 − c3·c0; n = 4: c3·c2·c1 − c4·c1² − c3²·c0. Working in w
//! rather than z matters: the roots are within 0.005 of z = 1 at h = 10 ms, and the z-domain
//! coefficients (Jury's table) would cancel to 10⁻⁶ of their size, so any interval width
//! would swamp them; q's coefficients are computed from Ad − I without cancellation
//! (`matrix`'s closed forms) and c_j is dominated by its k = j term.
//!
//! # Branch and bound
//! On a sub-box every condition's enclosure is computed; if every lower end is > 0 the sub-box
//! is **proved**. Otherwise the conditions are evaluated at the sub-box's centre (a degenerate
//! box: a rigorous evaluation at one point): if one has its upper end ≤ 0 that point is a
//! **counterexample** (proved not Schur stable; its floating-point spectral radius from
//! `design::margins` is reported beside it). Otherwise the sub-box is split in two across its
//! longest side relative to the whole box, until [`Limits`] stop it (**undecided**).
//!
//! # Spectral radius
//! A/ρ Schur stable ⇔ every eigenvalue has |λ| < ρ. [`prove_radius_bound`] bisects ρ between a
//! sampled floor (the worst floating-point radius on a grid, which no proof can go below) and 1;
//! the smallest ρ proved is a proven bound: ρ(A(G, τa)) < ρ on the whole box (a bisection step
//! undecided within [`BISECTION_MAX_BOXES`] ends the bisection).
//!
//! What the proof covers and what it does not: see the `proof` module doc (frozen (G, τa), the
//! linearisation at z = 0, the one step h).

use std::time::Instant;

use serde::Serialize;

use super::interval::{Iv, IvError};
use super::matrix::{zoh, Shifted};
use crate::design::margins;

/// A box of frozen parameters: G ∈ `g` (s⁻²), τa ∈ `tau` (s). Its ends are floats taken as
/// exact: to cover a decimal box (1.13 is no float) widen its ends by one ulp outwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamBox {
    pub g: Iv,
    pub tau: Iv,
}

impl ParamBox {
    pub fn center(&self) -> ParamBox {
        ParamBox { g: Iv::point(self.g.mid()), tau: Iv::point(self.tau.mid()) }
    }
}

/// The loop: feedback gains K (Δc = −K·[Θ̃, Q, Δ]), step h, Δc in its step or one step late.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopSpec {
    pub k: [Iv; 3],
    pub h: f64,
    pub late: bool,
}

/// When branch-and-bound gives up (undecided).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Limits {
    /// Sub-boxes evaluated at most.
    pub max_boxes: usize,
    /// Smallest side of a sub-box relative to the whole box.
    pub min_rel_width: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_boxes: 1_000_000, min_rel_width: 1e-9 }
    }
}

/// The outcome of a proof attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// Every sub-box proved: the property holds on the whole box.
    Proved,
    /// A point where it is proved not to hold.
    Counterexample,
    /// Neither, within the limits.
    Undecided,
}

/// A condition of the criterion and an enclosure of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    pub name: &'static str,
    pub enclosure: Iv,
}

/// A point of the box where a condition is proved ≤ 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Counterexample {
    pub g: f64,
    pub tau_a: f64,
    /// The condition that fails and its (point) enclosure, upper end ≤ 0.
    pub condition: Condition,
    /// Floating-point spectral radius of A there (`design::margins::spectral_radius`).
    pub radius_fp: f64,
}

/// The result of [`prove_schur`].
#[derive(Debug, Clone, PartialEq)]
pub struct SchurProof {
    pub verdict: Verdict,
    /// The disc radius proved (1: Schur stability itself).
    pub rho: f64,
    /// Sub-boxes evaluated, and of them the proved leaves.
    pub sub_boxes: usize,
    pub proved_boxes: usize,
    /// Deepest split.
    pub max_depth: usize,
    /// Per condition, the enclosure with the smallest lower end over the proved leaves.
    pub worst: Vec<Condition>,
    pub counterexample: Option<Counterexample>,
    /// The sub-box that stopped an undecided run.
    pub undecided_box: Option<ParamBox>,
    pub wall_s: f64,
}

/// Of the worst enclosures per condition, the one closest to failing relatively (smallest
/// lo/hi).
pub fn decisive(worst: &[Condition]) -> Option<Condition> {
    worst.iter().copied().min_by(|a, b| {
        let r = |c: &Condition| c.enclosure.lo / c.enclosure.hi;
        r(a).total_cmp(&r(b))
    })
}

impl SchurProof {
    /// The proved condition closest to failing relatively ([`decisive`]).
    pub fn decisive(&self) -> Option<Condition> {
        decisive(&self.worst)
    }
}

const NAMES: [&str; 5] = ["c0", "c1", "c2", "c3", "c4"];

fn binom(n: usize, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
}

/// The Liénard–Chipart conditions (module doc) of the shifted characteristic polynomial `q`
/// (coefficients q_0 … q_n, n = 3 or 4): c_0 … c_n, then Δ_{n−1}.
pub fn conditions(q: &[Iv]) -> Vec<Condition> {
    let n = q.len() - 1;
    let c: Vec<Iv> = (0..=n)
        .map(|j| {
            (0..=j).fold(Iv::ZERO, |acc, k| {
                // 2^k·C(n−k, j−k) is an integer below 2^53: exact.
                let w = Iv::point(2f64.powi(k as i32) * binom(n - k, j - k));
                let t = q[k] * w;
                if (j - k) % 2 == 0 {
                    acc + t
                } else {
                    acc - t
                }
            })
        })
        .collect();
    let mut out: Vec<Condition> =
        c.iter().enumerate().map(|(j, &e)| Condition { name: NAMES[j], enclosure: e }).collect();
    let hurwitz = match n {
        3 => c[2] * c[1] - c[3] * c[0],
        4 => c[3] * c[2] * c[1] - c[4] * c[1].sqr() - c[3].sqr() * c[0],
        2 => c[1],
        _ => Iv::ENTIRE,
    };
    out.push(Condition { name: "hurwitz", enclosure: hurwitz });
    out
}

/// Keeps, condition by condition, the enclosure with the smallest lower bound over the proved
/// sub-boxes (the first proved sub-box's conditions start the list).
pub(crate) fn keep_worst(worst: &mut Vec<Condition>, conds: Vec<Condition>) {
    if worst.is_empty() {
        *worst = conds;
        return;
    }
    for (w, c) in worst.iter_mut().zip(&conds) {
        if c.enclosure.lo < w.enclosure.lo {
            *w = *c;
        }
    }
}

/// The conditions on one sub-box for the disc of radius `rho`.
pub fn box_conditions(b: &ParamBox, spec: &LoopSpec, rho: f64) -> Result<Vec<Condition>, IvError> {
    let z = zoh(b.g, b.tau, spec.h)?;
    let m = Shifted::new(&z, spec.k, spec.late);
    let m = if rho == 1.0 { m } else { m.scaled(rho) };
    Ok(conditions(&m.charpoly()))
}

/// Proves that every eigenvalue of A(G, τa) lies in |z| < `rho` for every (G, τa) in `bx`
/// (`rho` = 1: Schur stability), or finds a counterexample point, by branch-and-bound.
/// Refused if τa ≤ 0 in the box, h is not a positive float, or `rho` ∉ (0, 1].
pub fn prove_schur(bx: &ParamBox, spec: &LoopSpec, rho: f64, limits: &Limits) -> Result<SchurProof, IvError> {
    if rho.is_nan() || rho <= 0.0 || rho > 1.0 {
        return Err(IvError::Invalid(rho, rho));
    }
    let t0 = Instant::now();
    let (wg, wt) = (bx.g.hi - bx.g.lo, bx.tau.hi - bx.tau.lo);
    let rel = |b: &ParamBox| {
        let rg = if wg > 0.0 { (b.g.hi - b.g.lo) / wg } else { 0.0 };
        let rt = if wt > 0.0 { (b.tau.hi - b.tau.lo) / wt } else { 0.0 };
        (rg, rt)
    };
    let mut out = SchurProof {
        verdict: Verdict::Proved,
        rho,
        sub_boxes: 0,
        proved_boxes: 0,
        max_depth: 0,
        worst: Vec::new(),
        counterexample: None,
        undecided_box: None,
        wall_s: 0.0,
    };
    let mut stack = vec![(*bx, 0usize)];
    while let Some((b, depth)) = stack.pop() {
        out.sub_boxes += 1;
        out.max_depth = out.max_depth.max(depth);
        let conds = box_conditions(&b, spec, rho)?;
        if conds.iter().all(|c| c.enclosure.is_pos()) {
            out.proved_boxes += 1;
            keep_worst(&mut out.worst, conds);
            continue;
        }
        if let Some(c) = counterexample(&b, spec, rho)? {
            out.verdict = Verdict::Counterexample;
            out.counterexample = Some(c);
            break;
        }
        let (rg, rt) = rel(&b);
        let split_g = rg >= rt;
        let (side, r) = if split_g { (b.g, rg) } else { (b.tau, rt) };
        let mid = side.mid();
        if out.sub_boxes >= limits.max_boxes || r < limits.min_rel_width || mid <= side.lo || mid >= side.hi {
            out.verdict = Verdict::Undecided;
            out.undecided_box = Some(b);
            break;
        }
        let (l, h) = (Iv { lo: side.lo, hi: mid }, Iv { lo: mid, hi: side.hi });
        let (bl, bh) = if split_g {
            (ParamBox { g: l, ..b }, ParamBox { g: h, ..b })
        } else {
            (ParamBox { tau: l, ..b }, ParamBox { tau: h, ..b })
        };
        stack.push((bh, depth + 1));
        stack.push((bl, depth + 1));
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    Ok(out)
}

/// A point of the sub-box (its centre, then its corners) where a condition is proved ≤ 0.
fn counterexample(b: &ParamBox, spec: &LoopSpec, rho: f64) -> Result<Option<Counterexample>, IvError> {
    let (cg, ct) = (b.g.mid(), b.tau.mid());
    for (g, tau_a) in [(cg, ct), (b.g.lo, b.tau.lo), (b.g.hi, b.tau.lo), (b.g.lo, b.tau.hi), (b.g.hi, b.tau.hi)] {
        let at = box_conditions(&ParamBox { g: Iv::point(g), tau: Iv::point(tau_a) }, spec, rho)?;
        if let Some(c) = at.iter().find(|c| c.enclosure.is_nonpos()) {
            let k = spec.k.map(|x| x.mid());
            let radius_fp = margins::spectral_radius(g, tau_a, spec.h, k, spec.late);
            return Ok(Some(Counterexample { g, tau_a, condition: *c, radius_fp }));
        }
    }
    Ok(None)
}

/// The result of [`prove_radius_bound`].
#[derive(Debug, Clone, PartialEq)]
pub struct RadiusBound {
    /// The smallest ρ proved: ρ(A) < bound on the whole box (None: not even ρ = 1 proved).
    pub bound: Option<f64>,
    /// The worst floating-point spectral radius on the sampling grid (no proof can go below it).
    pub sampled: f64,
    /// Where on the grid.
    pub sampled_at: (f64, f64),
    /// Every attempt: ρ, verdict, sub-boxes, wall time.
    pub attempts: Vec<(f64, Verdict, usize, f64)>,
    /// The proof at `bound`.
    pub proof: Option<SchurProof>,
    pub wall_s: f64,
}

/// Sub-boxes a bisection step of [`prove_radius_bound`] may evaluate (at most `limits.max_boxes`).
/// The sub-boxes a proof at ρ needs grow as ρ nears the true largest radius, about in inverse
/// proportion to the gap (the scheduled set on the paper's box at 10 ms: 5 361 sub-boxes at
/// ρ − sampled = 1.6·10⁻⁴, 47 451 at 1.9·10⁻⁵, 172 239 at 4.9·10⁻⁶, 5.8 s). A step undecided
/// within this many ends the bisection (a smaller ρ would need more): the bound stays the last ρ
/// proved — still a proof, a little less tight.
pub const BISECTION_MAX_BOXES: usize = 50_000;

/// A proven spectral-radius bound: proves Schur stability (ρ = 1) within `limits`, then bisects ρ
/// `iters` times between the sampled floor (a `grid` × `grid` grid, floating point) and the last
/// proved ρ, each step within [`BISECTION_MAX_BOXES`] (an undecided step ends the bisection).
pub fn prove_radius_bound(
    bx: &ParamBox,
    spec: &LoopSpec,
    limits: &Limits,
    grid: usize,
    iters: usize,
) -> Result<RadiusBound, IvError> {
    let t0 = Instant::now();
    let k = spec.k.map(|x| x.mid());
    let n = grid.max(2);
    let mut sampled = (0.0f64, (bx.g.lo, bx.tau.lo));
    for i in 0..n {
        for j in 0..n {
            let g = bx.g.lo + (bx.g.hi - bx.g.lo) * i as f64 / (n - 1) as f64;
            let t = bx.tau.lo + (bx.tau.hi - bx.tau.lo) * j as f64 / (n - 1) as f64;
            let r = margins::spectral_radius(g, t, spec.h, k, spec.late);
            if r > sampled.0 {
                sampled = (r, (g, t));
            }
        }
    }
    let mut out = RadiusBound {
        bound: None,
        sampled: sampled.0,
        sampled_at: sampled.1,
        attempts: Vec::new(),
        proof: None,
        wall_s: 0.0,
    };
    let first = prove_schur(bx, spec, 1.0, limits)?;
    out.attempts.push((1.0, first.verdict, first.sub_boxes, first.wall_s));
    if first.verdict == Verdict::Proved {
        out.bound = Some(1.0);
        out.proof = Some(first);
        let (mut lo, mut hi) = (sampled.0.min(1.0), 1.0);
        for _ in 0..iters {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            let step_limits = Limits { max_boxes: limits.max_boxes.min(BISECTION_MAX_BOXES), ..*limits };
            let p = prove_schur(bx, spec, mid, &step_limits)?;
            out.attempts.push((mid, p.verdict, p.sub_boxes, p.wall_s));
            match p.verdict {
                Verdict::Proved => {
                    hi = mid;
                    out.bound = Some(mid);
                    out.proof = Some(p);
                }
                Verdict::Counterexample => lo = mid,
                Verdict::Undecided => break,
            }
        }
    }
    out.wall_s = t0.elapsed().as_secs_f64();
    Ok(out)
}
