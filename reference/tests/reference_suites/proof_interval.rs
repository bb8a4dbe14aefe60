//! Soundness of `proof::interval`: at many random points (and at edge cases) a double-double
//! evaluation of the exact result lies inside every enclosure; the same check catches a
//! deliberately unwidened variant (the float result without next_up/next_down), so it can fail.

use crate::dd;

use dd::{inside, random_float, Dd};
use lv_reference::proof::interval::{next_down, next_up, Iv, IvError};
use lv_reference::rng::Sampler;

const N: usize = 20_000;

fn iv(a: f64, b: f64) -> Iv {
    Iv { lo: a.min(b), hi: a.max(b) }
}

/// The exact results at the four endpoint combinations (the extremes of a monotone-in-each-argument
/// operation) and at random interior points.
fn check_binary(
    name: &str,
    op: impl Fn(Iv, Iv) -> Iv,
    exact: impl Fn(Dd, Dd) -> Dd,
    s: &mut Sampler,
    skip: impl Fn(Iv, Iv) -> bool,
) -> usize {
    let mut failures = 0;
    for _ in 0..N {
        let (x, y) = (
            iv(random_float(s, -40, 40), random_float(s, -40, 40)),
            iv(random_float(s, -40, 40), random_float(s, -40, 40)),
        );
        // Also degenerate (point) operands, where rounding is the whole story.
        let x = if s.uniform() < 1.0 / 3.0 { Iv::point(x.lo) } else { x };
        let y = if s.uniform() < 1.0 / 3.0 { Iv::point(y.hi) } else { y };
        if skip(x, y) {
            continue;
        }
        let e = op(x, y);
        let pts = |i: Iv, u: f64| {
            if u < 0.25 {
                i.lo
            } else if u > 0.75 {
                i.hi
            } else {
                i.lo + (i.hi - i.lo) * u
            }
        };
        for _ in 0..4 {
            let (a, b) = (pts(x, s.uniform()), pts(y, s.uniform()));
            let v = exact(Dd::new(a), Dd::new(b));
            if !inside(e.lo, e.hi, v) {
                failures += 1;
                if failures == 1 {
                    println!("{name}: {a:e} op {b:e} = {:e} not in {e}", v.f());
                }
            }
        }
    }
    failures
}

#[test]
fn next_up_down_match_std() {
    #[allow(clippy::incompatible_msrv)]
    for x in [0.0, -0.0, 1.0, -1.0, f64::MIN_POSITIVE, 5e-324, -5e-324, f64::MAX, -f64::MAX, 1e300, -3.5e-310, 0.1] {
        assert_eq!(next_up(x).to_bits(), x.next_up().to_bits(), "{x:e}");
        assert_eq!(next_down(x).to_bits(), x.next_down().to_bits(), "{x:e}");
    }
    assert_eq!(next_up(f64::INFINITY), f64::INFINITY);
    assert_eq!(next_down(f64::INFINITY), f64::MAX);
    assert_eq!(next_up(f64::NEG_INFINITY), -f64::MAX);
    assert!(next_up(f64::NAN).is_nan());
}

#[test]
fn add_sub_mul_div_enclose_the_exact_result() {
    let mut s = Sampler::new(27);
    let never = |_: Iv, _: Iv| false;
    assert_eq!(check_binary("+", |a, b| a + b, |a, b| a.add(b), &mut s, never), 0);
    assert_eq!(check_binary("-", |a, b| a - b, |a, b| a.sub(b), &mut s, never), 0);
    assert_eq!(check_binary("*", |a, b| a * b, |a, b| a.mul(b), &mut s, never), 0);
    assert_eq!(check_binary("/", |a, b| a / b, |a, b| a.div(b), &mut s, |_, d| d.contains(0.0)), 0);
}

#[test]
fn the_check_catches_unwidened_enclosures() {
    let mut s = Sampler::new(28);
    let never = |_: Iv, _: Iv| false;
    let add0 = |a: Iv, b: Iv| Iv { lo: a.lo + b.lo, hi: a.hi + b.hi };
    let mul0 = |a: Iv, b: Iv| {
        let p = [a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi];
        Iv {
            lo: p.iter().copied().fold(f64::INFINITY, f64::min),
            hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    };
    let div0 = |a: Iv, b: Iv| {
        let p = [a.lo / b.lo, a.lo / b.hi, a.hi / b.lo, a.hi / b.hi];
        Iv {
            lo: p.iter().copied().fold(f64::INFINITY, f64::min),
            hi: p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    };
    let caught_add = check_binary("+ unwidened", add0, |a, b| a.add(b), &mut s, never);
    let caught_mul = check_binary("* unwidened", mul0, |a, b| a.mul(b), &mut s, never);
    let caught_div = check_binary("/ unwidened", div0, |a, b| a.div(b), &mut s, |_, d| d.contains(0.0));
    println!("unwidened caught: + {caught_add}, * {caught_mul}, / {caught_div} of {}", 4 * N);
    assert!(caught_add > 0 && caught_mul > 0 && caught_div > 0);
    // sqrt and exp, unwidened (the float result as a point).
    let x = 2.0f64;
    let r = x.sqrt();
    assert!(!inside(r, r, Dd::new(x).sqrt()), "sqrt(2) is irrational: the point is caught");
    let e = Iv::point(1.0).exp();
    let e0 = 1f64.exp();
    assert!(inside(e.lo, e.hi, Dd::new(1.0).exp()) && !inside(e0, e0, Dd::new(1.0).exp()));
}

#[test]
fn division_by_an_interval_across_zero_is_the_whole_line_or_refused() {
    let d = Iv { lo: -1.0, hi: 2.0 };
    assert_eq!(Iv::ONE / d, Iv::ENTIRE);
    assert!(matches!(Iv::ONE.checked_div(d), Err(IvError::DivisorContainsZero(_))));
    assert_eq!(Iv::ONE / Iv::ZERO, Iv::ENTIRE);
    assert!(Iv::new(f64::NAN, 1.0).is_err() && Iv::new(2.0, 1.0).is_err());
    // 0·∞ is 0, not NaN.
    let p = Iv::ZERO * Iv { lo: 1.0, hi: f64::INFINITY };
    assert_eq!(p, Iv::ZERO);
}

#[test]
fn sqrt_sqr_powi_enclose_the_exact_result() {
    let mut s = Sampler::new(29);
    for _ in 0..N {
        let a = random_float(&mut s, -60, 60).abs();
        let b = random_float(&mut s, -60, 60).abs();
        let x = iv(a, b);
        let r = x.sqrt().unwrap_or(Iv::ENTIRE);
        for p in [x.lo, x.hi] {
            let v = Dd::new(p).sqrt();
            assert!(inside(r.lo, r.hi, v), "sqrt({p:e}) = {:e} not in {r}", v.f());
        }
        let y = iv(random_float(&mut s, -20, 20), random_float(&mut s, -20, 20));
        let q = y.sqr();
        for n in [2, 3, 5, 6] {
            let pn = y.powi(n);
            for p in [y.lo, y.hi, y.mid()] {
                let d = Dd::new(p);
                let mut v = Dd::new(1.0);
                for _ in 0..n {
                    v = v.mul(d);
                }
                assert!(inside(pn.lo, pn.hi, v), "{p:e}^{n} = {:e} not in {pn}", v.f());
                if n == 2 {
                    assert!(inside(q.lo, q.hi, v));
                }
            }
        }
        let inv = y.powi(-3);
        if !y.contains(0.0) {
            let v = Dd::new(1.0).div(Dd::new(y.hi).mul(Dd::new(y.hi)).mul(Dd::new(y.hi)));
            assert!(inside(inv.lo, inv.hi, v));
        }
    }
    assert!(Iv { lo: -1.0, hi: 1.0 }.sqrt().is_err());
    assert_eq!(Iv { lo: -2.0, hi: 3.0 }.sqr().lo, 0.0);
}

#[test]
fn exp_encloses_the_exact_result_without_libm() {
    let mut s = Sampler::new(30);
    let (mut worst_rel, mut worst_small) = (0f64, 0f64);
    for i in 0..N {
        let x = match i % 4 {
            0 => random_float(&mut s, -40, -1),
            1 => -660.0 + 1360.0 * s.uniform(),
            _ => random_float(&mut s, -6, 5),
        };
        let e = Iv::point(x).exp();
        let v = Dd::new(x).exp();
        assert!(inside(e.lo, e.hi, v), "exp({x:e}) = {:e} not in {e}", v.f());
        let rel = (e.hi - e.lo) / v.f();
        worst_rel = worst_rel.max(rel);
        if x.abs() <= 1.0 {
            worst_small = worst_small.max(rel);
        }
        // An interval argument: the image of a monotone function.
        let y = iv(x, x + s.uniform());
        let ey = y.exp();
        assert!(inside(ey.lo, ey.hi, Dd::new(y.hi).exp()) && inside(ey.lo, ey.hi, Dd::new(y.lo).exp()));
    }
    println!("exp: worst relative width {worst_rel:e}, {worst_small:e} for |x| <= 1");
    // The documented width, about 2^(m+1)·N ulps: m ≤ 11 up to |x| ≈ 745, m ≤ 1 for |x| ≤ 1.
    assert!(worst_rel < 5e-11 && worst_small < 1e-13, "{worst_rel:e} {worst_small:e}");
    // Overflow and underflow ends.
    assert_eq!(Iv::point(800.0).exp().hi, f64::INFINITY);
    assert!(Iv::point(800.0).exp().lo >= f64::MAX);
    let u = Iv::point(-800.0).exp();
    assert!(u.lo == 0.0 && u.hi > 0.0);
    let sub = Iv::point(-740.0).exp();
    assert!(sub.lo >= 0.0 && sub.hi > 0.0 && sub.hi < 1e-320);
    assert_eq!(Iv::point(0.0).exp(), Iv::ONE);
}
