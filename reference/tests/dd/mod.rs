//! Double-double arithmetic (≈ 106-bit significands) for the soundness tests of `proof`: a value
//! `hi + lo` with |lo| ≤ ulp(hi)/2. Error-free transformations (Knuth's two-sum, the FMA
//! product) make +, −, × and ÷ accurate to about 2⁻¹⁰⁴ relative — far below the one ulp (2⁻⁵²) by
//! which the interval type widens, so a DD value outside an enclosure means the enclosure is
//! wrong, not the reference. A module of the `proof_*` tests (`mod dd;`), with the double-double
//! φ_m and ZOH they compare the interval ones with.
#![allow(dead_code, clippy::should_implement_trait)]

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dd {
    pub hi: f64,
    pub lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd { hi: s, lo: b - (s - a) }
}

fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

impl Dd {
    pub fn new(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }
    pub fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let r = quick_two_sum(s, e + t);
        quick_two_sum(r.hi, r.lo + f)
    }
    pub fn neg(self) -> Dd {
        Dd { hi: -self.hi, lo: -self.lo }
    }
    pub fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }
    pub fn mul(self, o: Dd) -> Dd {
        let (p, e) = two_prod(self.hi, o.hi);
        quick_two_sum(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
    pub fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self.sub(o.mul(Dd::new(q1)));
        let q2 = r.hi / o.hi;
        let r = r.sub(o.mul(Dd::new(q2)));
        let q3 = r.hi / o.hi;
        quick_two_sum(q1, q2).add(Dd::new(q3))
    }
    pub fn sqrt(self) -> Dd {
        if self.hi <= 0.0 {
            return Dd::new(0.0);
        }
        let x = self.hi.sqrt();
        let r = self.sub(Dd::new(x).mul(Dd::new(x)));
        Dd::new(x).add(Dd::new(r.hi / (2.0 * x)))
    }
    /// e^x: x/2^m with |r| ≤ 1/2, 40 Taylor terms, m squarings.
    pub fn exp(self) -> Dd {
        let mut r = self;
        let mut m = 0;
        while r.hi.abs() > 0.5 {
            r = Dd { hi: r.hi * 0.5, lo: r.lo * 0.5 };
            m += 1;
        }
        let mut term = Dd::new(1.0);
        let mut sum = Dd::new(1.0);
        for k in 1..40 {
            term = term.mul(r).div(Dd::new(k as f64));
            sum = sum.add(term);
        }
        for _ in 0..m {
            sum = sum.mul(sum);
        }
        sum
    }
    /// The value rounded to f64.
    pub fn f(self) -> f64 {
        self.hi + self.lo
    }
    /// Sign of self − x (exact for the comparisons the tests make).
    pub fn minus(self, x: f64) -> f64 {
        self.sub(Dd::new(x)).hi
    }
}

/// `lo ≤ v ≤ hi` with v a double-double.
pub fn inside(lo: f64, hi: f64, v: Dd) -> bool {
    v.minus(lo) >= 0.0 && v.minus(hi) <= 0.0
}

/// A float of random sign, significand and binary exponent in [e_lo, e_hi].
pub fn random_float(s: &mut lv_reference::rng::Sampler, e_lo: i32, e_hi: i32) -> f64 {
    let m = 1.0 + s.uniform();
    let e = e_lo + (s.next_u64() % (e_hi - e_lo + 1) as u64) as i32;
    let x = m * 2f64.powi(e);
    if s.next_u64() & 1 == 0 {
        x
    } else {
        -x
    }
}

/// The ZOH of [`lv_reference::proof::matrix::zoh`] at a point in double-double: Ad − I's
/// nonzero entries (h, G·h²·φ2, G·h·φ1, −x·φ1) and Bd, x = h/τa.
pub struct ZohDd {
    pub ad_minus_i: [[Dd; 3]; 3],
    pub bd: [Dd; 3],
}

pub fn zoh_dd(g: f64, tau: f64, h: f64) -> ZohDd {
    let (gd, hd) = (Dd::new(g), Dd::new(h));
    // x = h/τa rounded to a float xf: the interval code's enclosure of h/τa holds xf, and every
    // entry below is the exact function of xf (to double-double accuracy), so a member of the
    // set the interval entries enclose.
    let xf = hd.div(Dd::new(tau)).f();
    let xp = |m: usize| Dd::new(xf).mul(phi_dd(m, xf));
    let gh = gd.mul(hd);
    let gh2 = gh.mul(hd);
    let z = Dd::new(0.0);
    let e1 = xp(1);
    ZohDd {
        ad_minus_i: [[z, hd, gh2.mul(phi_dd(2, xf))], [z, z, gh.mul(phi_dd(1, xf))], [z, z, e1.neg()]],
        bd: [gh2.mul(xp(3)), gh.mul(xp(2)), e1],
    }
}

/// φ_m(x) in double-double: the series for |x| ≤ 1, the recurrence from e^(−x) above.
pub fn phi_dd(m: usize, x: f64) -> Dd {
    let xd = Dd::new(x);
    if x.abs() <= 1.0 {
        let mut fact = Dd::new(1.0);
        for k in 1..=m {
            fact = fact.mul(Dd::new(k as f64));
        }
        let mut t = Dd::new(1.0).div(fact);
        let mut sum = t;
        for k in 1..60 {
            t = t.mul(xd.neg()).div(Dd::new((k + m) as f64));
            sum = sum.add(t);
        }
        sum
    } else {
        let mut p = xd.neg().exp();
        let mut fact = Dd::new(1.0);
        for j in 0..m {
            p = Dd::new(1.0).div(fact).sub(p).div(xd);
            fact = fact.mul(Dd::new((j + 1) as f64));
        }
        p
    }
}

#[test]
fn dd_is_more_precise_than_f64() {
    // (1 + 2⁻⁶⁰) − 1 is lost in f64, kept in DD.
    let a = Dd::new(1.0).add(Dd::new(2f64.powi(-60)));
    assert_eq!(a.sub(Dd::new(1.0)).hi, 2f64.powi(-60));
    // 1/3·3 = 1 to ~1e-32.
    let t = Dd::new(1.0).div(Dd::new(3.0)).mul(Dd::new(3.0));
    assert!(t.sub(Dd::new(1.0)).hi.abs() < 1e-30, "{t:?}");
    // √2² = 2, e^1 = e (to the f64 constant's half-ulp).
    let r = Dd::new(2.0).sqrt();
    assert!(r.mul(r).sub(Dd::new(2.0)).hi.abs() < 1e-30);
    let e = Dd::new(1.0).exp();
    assert!(
        e.minus(std::f64::consts::E).abs()
            <= 0.5 * (lv_reference::proof::interval::next_up(std::f64::consts::E) - std::f64::consts::E)
    );
    // e^(ln 2 as f64)·… : e^x·e^−x = 1.
    let x = Dd::new(3.7);
    assert!(x.exp().mul(x.neg().exp()).sub(Dd::new(1.0)).hi.abs() < 1e-29);
}
