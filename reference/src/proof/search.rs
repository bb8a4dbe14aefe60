//! The branch-and-bound search of [`super::obligations`] and its report: a box of any dimension
//! is proved where the enclosure of rhs − lhs has its lower end > 0, refused at a float point
//! where the upper end is < 0, and halved otherwise; the sub-box whose enclosure reached lowest
//! is split first.

use std::collections::BinaryHeap;
use std::time::Instant;

use serde::Serialize;

use super::interval::{Iv, IvError};
use super::schur::{Limits, Verdict};

/// The bounded domain of the proofs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObligationDomain {
    /// ‖z‖∞ ≥ `z_min` (the ball around the equilibrium left out).
    pub z_min: f64,
    /// ‖z‖∞ ≤ `z_max`.
    pub z_max: f64,
    /// |y| ≤ `y_max` (Eq 25; from 0).
    pub y_max: f64,
}

impl Default for ObligationDomain {
    fn default() -> Self {
        ObligationDomain { z_min: 1e-3, z_max: 1e3, y_max: 1e3 }
    }
}

/// One obligation's proof outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObligationProof {
    pub equation: &'static str,
    pub statement: &'static str,
    /// The domain proved on, in words.
    pub domain: String,
    pub verdict: Verdict,
    pub sub_boxes: usize,
    /// The smallest proved relative margin lower bound (rhs − lhs).lo/(|lhs| + |rhs|) over the
    /// proved sub-boxes.
    pub worst_relative_margin: f64,
    /// A proved counterexample (named coordinates) and the upper end (< 0) of rhs − lhs there.
    pub counterexample: Option<Vec<(&'static str, f64)>>,
    pub counterexample_hi: Option<f64>,
    pub wall_s: f64,
}

/// What [`branch_and_bound`] returns: the verdict, the sub-boxes evaluated, the worst proved
/// relative margin, a counterexample point and the upper end of rhs − lhs there.
pub(super) type Outcome = (Verdict, usize, f64, Option<Vec<(&'static str, f64)>>, Option<f64>);

/// Branch-and-bound over boxes of any dimension: `sides` encloses (lhs, rhs) on a box,
/// `split` names the dimension to halve. Proved where (rhs − lhs).lo > 0 on every leaf; a
/// counterexample ends the search at once.
pub(super) fn branch_and_bound<const D: usize>(
    initial: Vec<[Iv; D]>,
    names: [&'static str; D],
    limits: &Limits,
    sides: impl Fn(&[Iv; D]) -> Result<(Iv, Iv), IvError>,
    split: impl Fn(&[Iv; D]) -> usize,
) -> Outcome {
    // Best first: the sub-box whose parent's enclosure reached lowest (relatively) is split
    // next, so a violated region is found before the search refines the boundary of another.
    let mut heap: BinaryHeap<Pending<D>> = initial.into_iter().map(|b| Pending { key: f64::NEG_INFINITY, b }).collect();
    let mut boxes = 0usize;
    let mut worst = f64::INFINITY;
    let mut undecided_leaves = 0usize;
    while let Some(Pending { b, .. }) = heap.pop() {
        boxes += 1;
        let mut key = f64::NEG_INFINITY;
        if let Ok((l, r)) = sides(&b) {
            let m = r - l;
            let rel = m.lo / (l.mag() + r.mag());
            if m.lo > 0.0 {
                worst = worst.min(rel);
                continue;
            }
            if !rel.is_nan() {
                key = rel;
            }
        }
        let c: [Iv; D] = std::array::from_fn(|i| Iv::point(b[i].mid()));
        if let Ok((l, r)) = sides(&c) {
            let m = r - l;
            if m.hi < 0.0 {
                let pt = (0..D).map(|i| (names[i], c[i].lo)).collect();
                return (Verdict::Counterexample, boxes, worst, Some(pt), Some(m.hi));
            }
        }
        let i = split(&b);
        let m = b[i].mid();
        if boxes >= limits.max_boxes {
            return (Verdict::Undecided, boxes, worst, None, None);
        }
        if m <= b[i].lo || m >= b[i].hi {
            // A leaf at the floats' resolution, neither proved nor refuted (on the boundary of
            // a violated set lhs = rhs to the last bit): the verdict can no longer be Proved,
            // but the search goes on for a counterexample elsewhere.
            undecided_leaves += 1;
            continue;
        }
        let (mut lo, mut hi) = (b, b);
        lo[i].hi = m;
        hi[i].lo = m;
        heap.push(Pending { key, b: hi });
        heap.push(Pending { key, b: lo });
    }
    let verdict = if undecided_leaves == 0 { Verdict::Proved } else { Verdict::Undecided };
    (verdict, boxes, worst, None, None)
}

/// The ring r0 ≤ ‖z‖∞ ≤ r1 of (Θ̃, Q) as four rectangles, each completed by `rest`.
pub(super) fn ring<const D: usize>(r0: f64, r1: f64, rest: impl Fn(Iv, Iv) -> [Iv; D]) -> Vec<[Iv; D]> {
    let iv = |lo: f64, hi: f64| Iv { lo, hi };
    [(iv(-r1, r1), iv(r0, r1)), (iv(-r1, r1), iv(-r1, -r0)), (iv(-r1, -r0), iv(-r0, r0)), (iv(r0, r1), iv(-r0, r0))]
        .into_iter()
        .map(|(th, q)| rest(th, q))
        .collect()
}

/// A sub-box waiting in [`branch_and_bound`]'s queue, the lowest key first.
struct Pending<const D: usize> {
    key: f64,
    b: [Iv; D],
}

impl<const D: usize> PartialEq for Pending<D> {
    fn eq(&self, o: &Self) -> bool {
        self.key.total_cmp(&o.key).is_eq()
    }
}
impl<const D: usize> Eq for Pending<D> {}
impl<const D: usize> PartialOrd for Pending<D> {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl<const D: usize> Ord for Pending<D> {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.key.total_cmp(&self.key)
    }
}

pub(super) fn mig(x: Iv) -> f64 {
    if x.contains(0.0) {
        0.0
    } else {
        x.lo.abs().min(x.hi.abs())
    }
}

/// The report of one branch-and-bound run started at `t0`.
pub(super) fn proof_of(
    equation: &'static str,
    statement: &'static str,
    domain: String,
    (verdict, sub_boxes, worst, counterexample, counterexample_hi): Outcome,
    t0: Instant,
) -> ObligationProof {
    ObligationProof {
        equation,
        statement,
        domain,
        verdict,
        sub_boxes,
        worst_relative_margin: worst,
        counterexample,
        counterexample_hi,
        wall_s: t0.elapsed().as_secs_f64(),
    }
}

/// Undecided before any box (a constant that could not be enclosed, a reduction that does not
/// apply): the caller may replace `domain` by the reason.
pub(super) fn undecided(equation: &'static str, statement: &'static str) -> ObligationProof {
    ObligationProof {
        equation,
        statement,
        domain: "none: a constant of the design could not be enclosed".into(),
        verdict: Verdict::Undecided,
        sub_boxes: 0,
        worst_relative_margin: f64::NAN,
        counterexample: None,
        counterexample_hi: None,
        wall_s: 0.0,
    }
}
