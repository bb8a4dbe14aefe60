//! An outward-rounded interval type on `f64`: [`Iv`] `{ lo, hi }` encloses a set of reals, and
//! every operation returns an interval that contains the exact result for every choice of
//! operands inside its inputs.
//!
//! # Why each enclosure holds
//! - **+, −, ×, ÷, sqrt** are *correctly rounded* in IEEE 754 (round to nearest, ties to even;
//!   Rust's `f64` operators and `f64::sqrt` are the hardware's IEEE operations): the computed `r`
//!   is the float nearest the exact value `v`, so `v` lies between the floats either side of `r`:
//!   `pred(r) ≤ v ≤ succ(r)`. One [`next_down`] on the lower end and one [`next_up`] on the upper
//!   end therefore suffice. This holds in the subnormal range too (the spacing there is fixed and
//!   rounding is still to the nearest), and on overflow (`r = ±∞`: `succ(+∞) = +∞`,
//!   `pred(+∞) = f64::MAX ≤ v`). A product with an exact zero factor is exactly zero (no
//!   widening, and `0·∞` is taken as 0, the convention of interval arithmetic: the set
//!   `{x·y : x ∈ X, y ∈ Y}` is what is enclosed, and its points are finite reals).
//! - **÷** by an interval that contains 0 encloses nothing finite: the operator returns the
//!   whole line `[−∞, +∞]` (sound, never NaN) and [`Iv::checked_div`] refuses it with
//!   [`IvError::DivisorContainsZero`].
//! - **sqr, powi** are built from × on the endpoints with the sign cases of x ↦ x² (an even power
//!   of an interval across 0 starts at 0), each product outward-rounded.
//! - **exp** does *not* use libm (std's `exp` is not correctly rounded and its error bound is the
//!   platform's): [`Iv::exp`] evaluates e^x at each endpoint by
//!   1. argument reduction by a power of two, r = x/2^m with |r| ≤ 1/2 (division by 2 is exact
//!      above the subnormal range, and |r| ≥ 1/4 there);
//!   2. the Taylor polynomial Σ_{k<N} r^k/k! (N = [`EXP_TERMS`]) in interval arithmetic, plus
//!      the Lagrange remainder |R_N| = |e^ξ·r^N/N!| ≤ 2·|r|^N/N! (e^(1/2) < 2), added as
//!      [−ρ, ρ] with ρ rounded up;
//!   3. m outward-rounded interval squarings (e^x = (e^r)^(2^m)).
//!
//!   The result does not depend on libm's accuracy; its relative width is about 2^(m+1)·N ulps
//!   (m ≤ 11 for finite results: ≈ 2·10⁻¹¹ at |x| ≈ 700, below 10⁻¹³ for |x| ≤ 1). e^x is increasing, so the image of [lo, hi] is [e^lo, e^hi]; arguments
//!   above 709.79 (e^x > f64::MAX) give [f64::MAX, +∞], below −745.2 (e^x < 2^(−1075)) give
//!   [0, 2^(−1074)], and the lower end is never below 0.
//!
//! `next_up` / `next_down` are written here on the bit pattern (the workspace's MSRV is older
//! than `f64::next_up`, stable since Rust 1.86); a test compares them with std's.

use std::fmt;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Terms of the Taylor polynomial of [`Iv::exp`] (|r| ≤ 1/2: the remainder 2·2⁻²⁰/20! is
/// 8·10⁻²⁵, far below one ulp).
pub const EXP_TERMS: usize = 20;

/// The smallest float greater than `x` (`+∞` stays, NaN stays; −0 and +0 give the smallest
/// positive subnormal) — `f64::next_up`.
pub fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The largest float less than `x` — `f64::next_down`.
pub fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// What an interval operation refuses.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum IvError {
    /// NaN endpoint, or lo > hi, or lo = +∞, or hi = −∞.
    #[error("not an interval: [{0}, {1}]")]
    Invalid(f64, f64),
    /// The divisor contains 0.
    #[error("divisor {0} contains 0")]
    DivisorContainsZero(Iv),
    /// sqrt of an interval with negative points.
    #[error("sqrt of {0}: negative points")]
    SqrtDomain(Iv),
    /// ln(1 + x) of an interval with points ≤ −1 (or a NaN end).
    #[error("ln(1 + x) of {0}: points at or below -1")]
    Ln1pDomain(Iv),
}

/// A closed interval `[lo, hi]` of reals, `lo ≤ hi`, no NaN; infinite ends mean unbounded.
/// Build it with [`Iv::new`] (checked) or [`Iv::point`]; the fields are public for reading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iv {
    pub lo: f64,
    pub hi: f64,
}

impl fmt::Display for Iv {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{:e}, {:e}]", self.lo, self.hi)
    }
}

fn mul_dn(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        next_down(a * b)
    }
}

fn mul_up(a: f64, b: f64) -> f64 {
    if a == 0.0 || b == 0.0 {
        0.0
    } else {
        next_up(a * b)
    }
}

impl Iv {
    /// The whole line.
    pub const ENTIRE: Iv = Iv { lo: f64::NEG_INFINITY, hi: f64::INFINITY };
    pub const ZERO: Iv = Iv { lo: 0.0, hi: 0.0 };
    pub const ONE: Iv = Iv { lo: 1.0, hi: 1.0 };

    /// `[lo, hi]`, refused unless `lo ≤ hi`, neither NaN, `lo < +∞`, `hi > −∞`.
    pub fn new(lo: f64, hi: f64) -> Result<Iv, IvError> {
        if lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY {
            Ok(Iv { lo, hi })
        } else {
            Err(IvError::Invalid(lo, hi))
        }
    }

    /// The degenerate interval `[x, x]` of a float taken as exact (a NaN gives the whole line).
    pub fn point(x: f64) -> Iv {
        if x.is_nan() {
            Iv::ENTIRE
        } else {
            Iv { lo: x, hi: x }
        }
    }

    /// The smallest interval holding both.
    pub fn hull(self, o: Iv) -> Iv {
        Iv { lo: self.lo.min(o.lo), hi: self.hi.max(o.hi) }
    }

    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Width rounded up.
    pub fn width(&self) -> f64 {
        next_up(self.hi - self.lo)
    }

    /// A float inside (the midpoint, rounded; 0 for the whole line).
    pub fn mid(&self) -> f64 {
        if self.lo == f64::NEG_INFINITY && self.hi == f64::INFINITY {
            return 0.0;
        }
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return if self.lo.is_finite() { self.lo } else { self.hi };
        }
        let m = 0.5 * self.lo + 0.5 * self.hi;
        m.clamp(self.lo, self.hi)
    }

    /// max |x| over the interval.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// Every point is > 0.
    pub fn is_pos(&self) -> bool {
        self.lo > 0.0
    }

    /// Every point is ≤ 0.
    pub fn is_nonpos(&self) -> bool {
        self.hi <= 0.0
    }

    /// The quotient, refused when the divisor contains 0.
    pub fn checked_div(self, d: Iv) -> Result<Iv, IvError> {
        if d.contains(0.0) {
            return Err(IvError::DivisorContainsZero(d));
        }
        if !(self.lo.is_finite() && self.hi.is_finite() && d.lo.is_finite() && d.hi.is_finite()) {
            // ∞/∞ is not a number; the whole line is a sound enclosure of the quotient set.
            return Ok(Iv::ENTIRE);
        }
        let q = [self.lo / d.lo, self.lo / d.hi, self.hi / d.lo, self.hi / d.hi];
        let lo = q.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Ok(Iv { lo: next_down(lo), hi: next_up(hi) })
    }

    /// x² (the image of the interval, not the product of two independent copies).
    pub fn sqr(self) -> Iv {
        if self.lo >= 0.0 {
            Iv { lo: mul_dn(self.lo, self.lo), hi: mul_up(self.hi, self.hi) }
        } else if self.hi <= 0.0 {
            Iv { lo: mul_dn(self.hi, self.hi), hi: mul_up(self.lo, self.lo) }
        } else {
            let m = self.mag();
            Iv { lo: 0.0, hi: mul_up(m, m) }
        }
    }

    /// x^n (n < 0: the reciprocal of x^|n|, the whole line if 0 is inside).
    pub fn powi(self, n: i32) -> Iv {
        let e = n.unsigned_abs();
        let p = self.powu(e);
        if n < 0 {
            Iv::ONE / p
        } else {
            p
        }
    }

    /// x^e: even e by squaring the image x² (≥ 0, where the power is increasing); odd e is
    /// increasing on the line, so the image is [lo^e, hi^e], each end enclosed at its point.
    fn powu(self, e: u32) -> Iv {
        match e {
            0 => Iv::ONE,
            1 => self,
            _ if e & 1 == 0 => self.sqr().powu(e / 2),
            _ => {
                let at = |a: f64| Iv::point(a) * Iv::point(a).sqr().powu(e / 2);
                Iv { lo: at(self.lo).lo, hi: at(self.hi).hi }
            }
        }
    }

    /// √x, refused if any point is negative.
    pub fn sqrt(self) -> Result<Iv, IvError> {
        if self.lo < 0.0 {
            return Err(IvError::SqrtDomain(self));
        }
        Ok(Iv { lo: next_down(self.lo.sqrt()).max(0.0), hi: next_up(self.hi.sqrt()) })
    }

    /// e^x (see the module doc: reduction by 2^m, Taylor with Lagrange remainder, squarings).
    pub fn exp(self) -> Iv {
        Iv { lo: exp_point(self.lo).lo.max(0.0), hi: exp_point(self.hi).hi }
    }
}

/// An enclosure of e^x at one float x (possibly ±∞).
fn exp_point(x: f64) -> Iv {
    if x == f64::NEG_INFINITY {
        return Iv::ZERO;
    }
    if x > 709.79 {
        return Iv { lo: f64::MAX, hi: f64::INFINITY };
    }
    if x < -745.2 {
        return Iv { lo: 0.0, hi: f64::from_bits(1) };
    }
    if x == 0.0 {
        return Iv::ONE;
    }
    let mut r = x;
    let mut m = 0u32;
    while r.abs() > 0.5 {
        r *= 0.5;
        m += 1;
    }
    let ri = Iv::point(r);
    // Σ_{k<N} r^k/k!, term_k = term_{k−1}·r/k.
    let mut term = Iv::ONE;
    let mut sum = Iv::ONE;
    for k in 1..EXP_TERMS {
        term = term * ri / Iv::point(k as f64);
        sum = sum + term;
    }
    // Lagrange: |R_N| ≤ e^{|r|}·|r|^N/N! ≤ 2·|term_{N−1}·r/N|.
    let rest = (term * ri / Iv::point(EXP_TERMS as f64)).mag();
    let bound = next_up(2.0 * rest);
    let mut y = sum + Iv { lo: -bound, hi: bound };
    for _ in 0..m {
        y = y.sqr();
    }
    Iv { lo: y.lo.max(0.0), hi: y.hi }
}

impl Add for Iv {
    type Output = Iv;
    fn add(self, o: Iv) -> Iv {
        Iv { lo: next_down(self.lo + o.lo), hi: next_up(self.hi + o.hi) }
    }
}

impl Sub for Iv {
    type Output = Iv;
    fn sub(self, o: Iv) -> Iv {
        Iv { lo: next_down(self.lo - o.hi), hi: next_up(self.hi - o.lo) }
    }
}

impl Neg for Iv {
    type Output = Iv;
    fn neg(self) -> Iv {
        Iv { lo: -self.hi, hi: -self.lo }
    }
}

impl Mul for Iv {
    type Output = Iv;
    fn mul(self, o: Iv) -> Iv {
        let (a, b, c, d) = (self.lo, self.hi, o.lo, o.hi);
        let lo = mul_dn(a, c).min(mul_dn(a, d)).min(mul_dn(b, c)).min(mul_dn(b, d));
        let hi = mul_up(a, c).max(mul_up(a, d)).max(mul_up(b, c)).max(mul_up(b, d));
        Iv { lo, hi }
    }
}

impl Div for Iv {
    type Output = Iv;
    /// The quotient; the whole line when the divisor contains 0 (see [`Iv::checked_div`]).
    fn div(self, o: Iv) -> Iv {
        self.checked_div(o).unwrap_or(Iv::ENTIRE)
    }
}

impl From<f64> for Iv {
    fn from(x: f64) -> Iv {
        Iv::point(x)
    }
}
