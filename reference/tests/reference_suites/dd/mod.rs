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

/// atan x in double-double, by a method unlike the interval code's (which reduces by 1/x and
/// π/4 and sums the series at |u| ≤ 0.4143): repeated angle halving, tan(θ/2) = v/(1 + √(1 + v²))
/// (for |v| > 1 written sgn v/(1/|v| + √(1/v² + 1)), no overflow), until |v| < 10⁻³, then 20 terms of
/// the series (tail < 10⁻¹²⁰) times 2^n. About 10⁻³¹ relative (n ≤ 12 halvings, each one DD sqrt
/// and ÷). ±∞ are not floats of the domain here: use [`pi_dd`]/2.
pub fn atan_dd(x: f64) -> Dd {
    let one = Dd::new(1.0);
    let mut v = Dd::new(x);
    let mut n = 0u32;
    while v.hi.abs() >= 1e-3 {
        v = if v.hi.abs() > 1.0 {
            let r = one.div(if v.hi < 0.0 { v.neg() } else { v });
            let t = one.div(r.add(r.mul(r).add(one).sqrt()));
            if v.hi < 0.0 {
                t.neg()
            } else {
                t
            }
        } else {
            v.div(one.add(v.mul(v).add(one).sqrt()))
        };
        n += 1;
    }
    let s = v.mul(v);
    let mut p = v;
    let mut sum = v;
    for k in 1..20 {
        p = p.mul(s).neg();
        sum = sum.add(p.div(Dd::new((2 * k + 1) as f64)));
    }
    let scale = 2f64.powi(n as i32);
    Dd { hi: sum.hi * scale, lo: sum.lo * scale }
}

/// π in double-double: 4·atan_dd(1) (halving from π/4).
pub fn pi_dd() -> Dd {
    let a = atan_dd(1.0);
    Dd { hi: 4.0 * a.hi, lo: 4.0 * a.lo }
}

/// Newton for e^y = a (a in double-double, a ∈ [1, 2)): y ← y + a·e^(−y) − 1 from the f64 log,
/// three steps (quadratic convergence: 10⁻¹⁶ → 10⁻³² after one).
fn ln_newton_dd(a: Dd) -> Dd {
    let mut y = Dd::new(a.hi.ln());
    for _ in 0..3 {
        y = y.add(a.mul(y.neg().exp())).sub(Dd::new(1.0));
    }
    y
}

/// ln 2 in double-double (Newton on e^y = 2).
pub fn ln2_dd() -> Dd {
    ln_newton_dd(Dd::new(2.0))
}

/// ln(1 + x) in double-double, by methods unlike the interval code's (2·atanh series): for
/// |x| < 10⁻² Mercator's series Σ (−1)^(k+1) x^k/k (30 terms, tail < 10⁻⁶⁰); else 1 + x formed
/// exactly in double-double, scaled by 2^(−k) into [1, 2) (exact), ln by Newton on the DD
/// exponential, plus k·ln 2. About 10⁻³⁰ relative (the worst case is the cancellation of k·ln 2
/// near x = −10⁻², a factor 70). For x > −1 finite.
pub fn ln1p_dd(x: f64) -> Dd {
    if x.abs() < 1e-2 {
        let xd = Dd::new(x);
        let mut p = xd;
        let mut sum = xd;
        for k in 2..30 {
            p = p.mul(xd).neg();
            sum = sum.add(p.div(Dd::new(k as f64)));
        }
        return sum;
    }
    let a = Dd::new(1.0).add(Dd::new(x));
    let k = a.hi.log2().floor() as i32;
    let (h1, h2) = (2f64.powi(-(k / 2)), 2f64.powi(-(k - k / 2)));
    let mut m = Dd { hi: a.hi * h1 * h2, lo: a.lo * h1 * h2 };
    let mut k = k;
    // log2's rounding may put m just outside [1, 2): adjust by exact factors of 2.
    while m.hi >= 2.0 {
        m = Dd { hi: m.hi * 0.5, lo: m.lo * 0.5 };
        k += 1;
    }
    while m.hi < 1.0 {
        m = Dd { hi: m.hi * 2.0, lo: m.lo * 2.0 };
        k -= 1;
    }
    ln_newton_dd(m).add(ln2_dd().mul(Dd::new(k as f64)))
}

#[test]
fn atan_and_ln1p_dd_are_accurate() {
    // π and ln 2 to the digits (3.14159265358979323846264338327950288…, 0.69314718055994530941723…).
    let pi = Dd { hi: std::f64::consts::PI, lo: 1.2246467991473532e-16 };
    assert!(pi_dd().sub(pi).hi.abs() < 1e-30, "{:?}", pi_dd());
    let ln2 = Dd { hi: std::f64::consts::LN_2, lo: 2.3190468138462996e-17 };
    assert!(ln2_dd().sub(ln2).hi.abs() < 1e-32, "{:?}", ln2_dd());
    // atan x + atan(1/x) = π/2 (the two reduction forms), atan(−x) = −atan x.
    for x in [1.5, 3.0, 10.0, 1e5, 1e300] {
        let s = atan_dd(x).add(atan_dd(1.0 / x));
        // 1/x is rounded: atan(1/x) moves by at most ulp(1/x)/(1 + 1/x²).
        let tol = 1e-30 + (1.0 / x) * 1.2e-16;
        assert!(s.sub(Dd { hi: pi.hi * 0.5, lo: pi.lo * 0.5 }).hi.abs() < tol, "{x}");
        assert_eq!(atan_dd(-x), atan_dd(x).neg());
    }
    // atan(1/√3) = π/6 through a DD 1/√3 (atan' ≤ 1: the rounding of 1/√3 to a float is the
    // only gap, measured in DD).
    let r3 = Dd::new(1.0).div(Dd::new(3.0).sqrt());
    let d = atan_dd(r3.hi).sub(pi.div(Dd::new(6.0)));
    assert!(d.sub(Dd::new(r3.hi).sub(r3).mul(Dd::new(0.75))).hi.abs() < 1e-30, "{d:?}");
    // e^(ln1p x) = 1 + x on both branches, and the branches agree across 10⁻².
    for x in [1e-12, -3e-3, 0.009, 0.011, -0.011, 0.5, -0.75, 7.0, 1e10, 1e300, -1.0 + 2f64.powi(-53)] {
        let e = ln1p_dd(x).exp();
        let rel = e.sub(Dd::new(1.0).add(Dd::new(x))).hi.abs() / (1.0 + x);
        assert!(rel < 1e-28, "{x}: {rel:e}");
    }
    let a = ln1p_dd(0.00999).sub(Dd::new(0.00999).sub(Dd::new(0.00999 * 0.00999 * 0.5)));
    assert!(a.hi.abs() < 4e-7, "{a:?}");
}
