//! Soundness of `proof::elementary`: at many random points (over the whole exponent range, with
//! the reduction borders and the corners) and on random small intervals, a double-double
//! evaluation of atan and ln(1 + x) by independent methods (`dd::atan_dd`: angle halving;
//! `dd::ln1p_dd`: Mercator / Newton on exp) lies inside every enclosure, and the enclosures are
//! tight. The same check catches unwidened variants (the libm float and the enclosure's midpoint
//! taken as exact points), so it can fail.

use crate::dd;

use dd::{atan_dd, inside, ln1p_dd, pi_dd, random_float, Dd};
use lv_reference::proof::interval::IvError;
use lv_reference::proof::interval::{next_down, next_up, Iv};
use lv_reference::rng::Sampler;

const N: usize = 12_000;

/// A random subnormal (or zero) of random sign.
fn subnormal(s: &mut Sampler) -> f64 {
    let x = f64::from_bits(s.next_u64() % (1u64 << 52));
    if s.next_u64() & 1 == 0 {
        x
    } else {
        -x
    }
}

/// A float k ulps from x, |k| ≤ 8.
fn near(s: &mut Sampler, x: f64) -> f64 {
    let k = (s.next_u64() % 17) as i32 - 8;
    let mut y = x;
    for _ in 0..k.unsigned_abs() {
        y = if k > 0 { next_up(y) } else { next_down(y) };
    }
    y
}

fn neighbours(x: f64) -> [f64; 5] {
    [next_down(next_down(x)), next_down(x), x, next_up(x), next_up(next_up(x))]
}

const TAN_PI_8: f64 = 0.41421356237309503; // √2 − 1

fn atan_points(s: &mut Sampler) -> Vec<f64> {
    let mut v = vec![0.0, -0.0, 1e300, -1e300, f64::MAX, -f64::MAX, 1e-12, 1e200];
    for c in [5e-324, 1e-310, f64::MIN_POSITIVE, 2f64.powi(-30), 0.4142, TAN_PI_8, 1.0, 2.0, 1e16] {
        for y in neighbours(c) {
            v.push(y);
            v.push(-y);
        }
    }
    for i in 0..N {
        v.push(match i % 6 {
            0 => random_float(s, -1020, 1020),
            1 => random_float(s, -60, 60),
            2 => random_float(s, -3, 2),
            3 => {
                let c = [TAN_PI_8, 0.4142, 1.0, 2f64.powi(-30)][(s.next_u64() % 4) as usize];
                let y = near(s, c);
                if s.next_u64() & 1 == 0 {
                    y
                } else {
                    -y
                }
            }
            4 => subnormal(s),
            _ => random_float(s, -30, 30),
        });
    }
    v
}

fn ln1p_points(s: &mut Sampler) -> Vec<f64> {
    let mut v = vec![0.0, -0.0, 1e-12, -1e-12, 1e300, f64::MAX, -0.5, 1.0, next_up(-1.0), 1e-300, -1e-300];
    for c in [5e-324, 1e-310, f64::MIN_POSITIVE, 2f64.powi(-60), 0.25, 0.5, 2f64.powi(53), 1e-2] {
        for y in neighbours(c) {
            v.push(y);
            if -y > -1.0 {
                v.push(-y);
            }
        }
    }
    for i in 0..N {
        let x = match i % 7 {
            0 => random_float(s, -1020, 1020).abs(),
            1 => -random_float(s, -1020, -1).abs(),
            2 => -1.0 + random_float(s, -53, -2).abs(),
            3 => {
                let x = random_float(s, -3, 2);
                if x <= -1.0 {
                    1.0 / x
                } else {
                    x
                }
            }
            4 => random_float(s, -60, -1),
            5 => {
                let c = [-0.25, 0.5, 2f64.powi(53), 2f64.powi(-60), -(2f64.powi(-60))][(s.next_u64() % 5) as usize];
                near(s, c)
            }
            _ => subnormal(s),
        };
        v.push(if x <= -1.0 { -0.5 } else { x });
    }
    v
}

/// The relative width (width / |exact|) for a normal result, None for a subnormal or zero one.
fn rel_width(e: Iv, v: Dd) -> Option<f64> {
    let f = v.f().abs();
    if f >= f64::MIN_POSITIVE {
        Some((e.hi - e.lo) / f)
    } else {
        None
    }
}

#[test]
fn atan_encloses_the_exact_value_and_is_tight() {
    let mut s = Sampler::new(41);
    let pts = atan_points(&mut s);
    let (mut worst, mut worst_sub, mut worst_big, mut worst_at) = (0f64, 0f64, 0f64, 0f64);
    let (mut libm_caught, mut mid_caught, mut checked) = (0usize, 0usize, 0usize);
    for &x in &pts {
        let e = Iv::point(x).atan();
        let v = atan_dd(x);
        checked += 1;
        assert!(inside(e.lo, e.hi, v), "atan({x:e}) = {:?} not in {e}", v);
        match rel_width(e, v) {
            Some(r) if x.abs() <= 1e300 => {
                if r > worst {
                    worst_at = x;
                }
                worst = worst.max(r)
            }
            Some(r) => worst_big = worst_big.max(r),
            None => worst_sub = worst_sub.max(e.hi - e.lo),
        }
        // Unwidened: the libm float and the enclosure's midpoint as exact points.
        let l = x.atan();
        if !inside(l, l, v) {
            libm_caught += 1;
        }
        let m = e.mid();
        if !inside(m, m, v) {
            mid_caught += 1;
        }
        // A random small interval around x: its ends and midpoint.
        if x.is_finite() && x != 0.0 {
            let w = x.abs() * s.uniform() * 2f64.powi(-((s.next_u64() % 40) as i32));
            let y = Iv { lo: x, hi: (x + w).clamp(x, f64::MAX.max(x)) };
            let ey = y.atan();
            for p in [y.lo, y.mid(), y.hi] {
                checked += 1;
                assert!(inside(ey.lo, ey.hi, atan_dd(p)), "atan over {y} at {p:e} not in {ey}");
            }
        }
    }
    // ±∞: the ±π/2 enclosures, and the whole line stays inside them.
    let half = {
        let p = pi_dd();
        Dd { hi: 0.5 * p.hi, lo: 0.5 * p.lo }
    };
    let inf = Iv::point(f64::INFINITY).atan();
    assert!(inside(inf.lo, inf.hi, half) && inf.hi - inf.lo < 1e-15, "{inf}");
    let ninf = Iv::point(f64::NEG_INFINITY).atan();
    assert!(inside(ninf.lo, ninf.hi, half.neg()));
    let all = Iv::ENTIRE.atan();
    assert!(
        inside(all.lo, all.hi, half)
            && inside(all.lo, all.hi, half.neg())
            && all.hi <= next_up(std::f64::consts::FRAC_PI_2)
    );
    let pi = Iv::pi();
    assert!(inside(pi.lo, pi.hi, pi_dd()) && pi.hi - pi.lo < 5e-16);
    println!(
        "atan: {} points ({checked} checks incl. intervals); worst relative width {worst:e} (|x| ≤ 1e300, at {worst_at:e}), \
         {worst_big:e} beyond, subnormal absolute {worst_sub:e}; unwidened caught: libm {libm_caught}, \
         midpoint {mid_caught}",
        pts.len()
    );
    assert!(pts.len() >= 10_000);
    assert!(worst < 1e-14 && worst_big < 1e-14, "{worst:e} {worst_big:e}");
    assert!(worst_sub <= 4.0 * 5e-324, "{worst_sub:e}");
    assert!(libm_caught > 0 && mid_caught > 0, "{libm_caught} {mid_caught}");
}

#[test]
fn ln_1p_encloses_the_exact_value_and_is_tight() {
    let mut s = Sampler::new(42);
    let pts = ln1p_points(&mut s);
    let (mut worst, mut worst_small, mut worst_sub, mut worst_at) = (0f64, 0f64, 0f64, 0f64);
    let (mut libm_caught, mut mid_caught, mut checked) = (0usize, 0usize, 0usize);
    for &x in &pts {
        let e = match Iv::point(x).ln_1p() {
            Ok(e) => e,
            Err(err) => panic!("ln_1p({x:e}) refused: {err}"),
        };
        let v = ln1p_dd(x);
        checked += 1;
        assert!(inside(e.lo, e.hi, v), "ln_1p({x:e}) = {:?} not in {e}", v);
        match rel_width(e, v) {
            Some(r) => {
                if r > worst {
                    worst_at = x;
                }
                worst = worst.max(r);
                if x.abs() <= 1e-6 {
                    worst_small = worst_small.max(r);
                }
            }
            None => worst_sub = worst_sub.max(e.hi - e.lo),
        }
        let l = x.ln_1p();
        if !inside(l, l, v) {
            libm_caught += 1;
        }
        let m = e.mid();
        if !inside(m, m, v) {
            mid_caught += 1;
        }
        if x != 0.0 && x < f64::MAX {
            let w = x.abs() * s.uniform() * 2f64.powi(-((s.next_u64() % 40) as i32));
            let y = Iv { lo: x, hi: (x + w).clamp(x, f64::MAX.max(x)) };
            let ey = match y.ln_1p() {
                Ok(e) => e,
                Err(err) => panic!("ln_1p({y}) refused: {err}"),
            };
            for p in [y.lo, y.mid(), y.hi] {
                checked += 1;
                assert!(inside(ey.lo, ey.hi, ln1p_dd(p)), "ln_1p over {y} at {p:e} not in {ey}");
            }
        }
    }
    // x = 1e-12: relative width about 1e-15 (1 + x is never formed).
    let t = Iv::point(1e-12).ln_1p().unwrap();
    let r12 = (t.hi - t.lo) / 1e-12;
    // +∞ and the domain.
    let top = Iv { lo: 1.0, hi: f64::INFINITY }.ln_1p().unwrap();
    assert_eq!(top.hi, f64::INFINITY);
    assert!(inside(top.lo, f64::MAX, ln1p_dd(1.0)));
    let ptop = Iv::point(f64::INFINITY).ln_1p().unwrap();
    assert!(ptop.hi == f64::INFINITY && ptop.lo <= ln1p_dd(f64::MAX).f() && ptop.lo > 709.0);
    for bad in [Iv::point(-1.0), Iv { lo: -1.5, hi: 2.0 }, Iv::point(f64::NEG_INFINITY), Iv { lo: f64::NAN, hi: 0.0 }] {
        assert!(matches!(bad.ln_1p(), Err(IvError::Ln1pDomain(_))), "{bad}");
    }
    println!(
        "ln_1p: {} points ({checked} checks incl. intervals); worst relative width {worst:e} (at {worst_at:e}), \
         {worst_small:e} for |x| ≤ 1e-6 ({r12:e} at 1e-12), subnormal absolute {worst_sub:e}; \
         unwidened caught: libm {libm_caught}, midpoint {mid_caught}",
        pts.len()
    );
    assert!(pts.len() >= 10_000);
    assert!(worst < 1e-14 && worst_small < 1e-14 && r12 < 1e-14, "{worst:e} {worst_small:e} {r12:e}");
    assert!(worst_sub <= 4.0 * 5e-324, "{worst_sub:e}");
    assert!(libm_caught > 0 && mid_caught > 0, "{libm_caught} {mid_caught}");
}
