//! More elementary enclosures for [`Iv`], in the style of [`Iv::exp`]: π, ln 2, arctan and
//! ln(1 + x), all **without libm** — the result of each holds the exact value for every real in
//! the input, and its proof rests only on the correctly rounded +, −, ×, ÷ of IEEE 754 (see
//! [`crate::proof::interval`]) and on a stated truncation bound.
//!
//! # Why each enclosure holds
//! - **π** ([`Iv::pi`]): `std::f64::consts::PI` is π correctly rounded (the literal in std has 37
//!   digits and Rust's float literals round to nearest), and it lies *below* π:
//!   PI = 3.141592653589793115997…, π = 3.141592653589793238462…, π − PI ≈ 1.2246·10⁻¹⁶ (the
//!   familiar `sin(PI) ≈ 1.2246e-16`), less than the spacing 2⁻⁵¹ ≈ 4.44·10⁻¹⁶ of the floats in
//!   [2, 4). So π ∈ [PI, succ(PI)], one ulp wide (relative 1.4·10⁻¹⁶). π/2 and π/4 are this
//!   interval halved and quartered, which is exact (a power of two, far from the subnormal range).
//!   A unit test checks it against Machin's formula evaluated by the arctan below.
//! - **ln 2** ([`Iv::ln2`]): likewise `std::f64::consts::LN_2` = 0.693147180559945286226…
//!   lies below ln 2 = 0.693147180559945309417… (by 2.3·10⁻¹⁷, less than the spacing 2⁻⁵³ ≈
//!   1.1·10⁻¹⁶ in [1/2, 1)), so ln 2 ∈ [LN_2, succ(LN_2)]. A unit test checks it against the
//!   series 2·atanh(1/3) = 4·atanh(1/7) + 2·atanh(1/17) below (an independent enclosure).
//! - **arctan** ([`Iv::atan`]) is odd and increasing, so the image of [lo, hi] is
//!   [atan(lo), atan(hi)]: each end is enclosed at its float, negative ones by oddness, and the
//!   result is intersected with the sound bounds |atan x| ≤ min(|x|, π/2), sgn atan x = sgn x. At a
//!   float t ≥ 0:
//!   1. t < 2⁻³⁰: atan t ∈ [t − t³/3, t] (the series is alternating with decreasing terms), the
//!      cube outward-rounded — this also covers the subnormals, where t³ underflows to at most the
//!      smallest subnormal (the upward product of two nonzero factors is never below it);
//!   2. t > 1: atan t = π/2 − atan(1/t), with 1/t enclosed as an interval [a, b] ⊂ (0, 1] (up to one
//!      ulp above 1) and atan([a, b]) = [atan a, atan b] by monotonicity;
//!   3. t ∈ [0.4142, 1] (tan(π/8) ≈ 0.41421356): atan t = π/4 + atan(u), u = (t − 1)/(t + 1) (an
//!      identity for every t > −1), u enclosed as an interval, |u| ≤ 0.41423;
//!   4. the series atan u = Σ_{k<N} (−1)^k u^(2k+1)/(2k+1), N = [`ATAN_TERMS`], Horner in
//!      interval arithmetic on u², plus the remainder: for |u| ≤ 1 the series alternates with
//!      terms decreasing in magnitude, so the tail is at most the first omitted term,
//!      |R_N| ≤ |u|^(2N+1)/(2N+1), computed from |u|'s upper bound with upward rounding and added as
//!      [−ρ, ρ]. At |u| ≤ 0.4143 that is ≤ 1.4·10⁻¹⁹, a relative 3.2·10⁻¹⁹ of atan u.
//!
//!   The series is evaluated at each float end of the interval u (atan is increasing), so u's
//!   width enters once, not once per power. A NaN end gives [−π/2, π/2]; ±∞ gives the ±π/2
//!   enclosure (the supremum of atan over an unbounded interval). Measured width
//!   (`tests/reference_suites/proof_elementary.rs`, 12 098 point inputs over the whole exponent range): relative
//!   ≤ 2.9·10⁻¹⁵ (the worst just below tan(π/8), where the π/4 shift meets the series), ≤ 2.9·10⁻¹⁶
//!   for |x| > 10³⁰⁰; subnormal inputs: 2 subnormal spacings (10⁻³²³), absolute.
//! - **ln(1 + x)** ([`Iv::ln_1p`]), defined for x > −1 and refused with
//!   [`IvError::Ln1pDomain`] if any point is ≤ −1 (as [`Iv::sqrt`] refuses negative
//!   points). It is increasing, so the image is [ln1p(lo), ln1p(hi)], each end enclosed at its
//!   float, then intersected with the sound bounds ln(1 + x) ≤ x (all x > −1) and ≥ 0 (x ≥ 0). At a
//!   float x:
//!   1. |x| < 2⁻⁶⁰: ln(1 + x) ∈ [x − x², x] (x − x²/2 ≤ ln(1+x) for x ≥ 0; for −1/2 ≤ x < 0,
//!      ln(1+x) = −Σ|x|^k/k ≥ −|x| − |x|²/(2(1 − |x|)) ≥ x − x²), x² rounded up — subnormals too;
//!   2. x ∈ [−0.25, 0.5]: ln(1 + x) = 2·atanh(w), w = x/(2 + x) enclosed as an interval — 1 + x is
//!      never formed, so small x keep their relative accuracy (x = 10⁻¹² is enclosed to a relative
//!      2.2·10⁻¹⁵); |w| ≤ 0.2;
//!   3. x > 2⁵³: ln(1 + x) = ln x + ln(1 + 1/x) ∈ [ln x, ln x + 1/x] (0 < ln(1 + ε) ≤ ε), ln x as in 4
//!      with y = x exact;
//!   4. otherwise 1 + x is enclosed as an interval [y₋, y₊] (one outward rounding) and ln is
//!      evaluated at y₋ for the lower end, at y₊ for the upper: y = 2^k·m exactly (k and m read off
//!      the bit pattern; m ∈ [1/√2, √2]), ln y = k·ln 2 + 2·atanh(w), w = (m − 1)/(m + 1) as an
//!      interval, |w| ≤ 0.1716;
//!   5. atanh w = Σ_{k<N} w^(2k+1)/(2k+1), N = [`LN_TERMS`], Horner on w², plus the remainder
//!      Σ_{k≥N} |w|^(2k+1)/(2k+1) ≤ |w|^(2N+1)/((2N+1)(1 − w²)) (a geometric majorant), rounded up
//!      and added as [−ρ, ρ]: at |w| ≤ 0.2 that is ≤ 1.4·10⁻¹⁹, a relative 7·10⁻¹⁹ of atanh w.
//!
//!   The series is evaluated at each float end of the interval w (atanh is increasing), and the
//!   doubling is exact. +∞ gives [ln(f64::MAX) rounded down, +∞]. Measured width (12 086 point
//!   inputs over (−1, f64::MAX]): relative ≤ 4.9·10⁻¹⁵ (the worst near x = −0.3, where
//!   −ln 2 + 2·atanh w cancels), ≤ 2.7·10⁻¹⁵ for |x| ≤ 10⁻⁶; subnormal inputs: 2 subnormal
//!   spacings, absolute.
//!
//! The truncation orders are chosen so the remainders are some 10³ times below one ulp: the widths
//! are the outward roundings (one ulp each side per operation; the last few of the reduction and
//! of Horner's scheme dominate, the earlier Horner steps are damped by u² ≤ 0.18), not the series
//! truncation.

use super::interval::{next_up, Iv, IvError};

/// Terms of the arctan series of [`Iv::atan`] (|u| ≤ 0.4143: |u|⁴⁵/45 ≤ 1.4·10⁻¹⁹).
pub const ATAN_TERMS: usize = 22;

/// Terms of the atanh series of [`Iv::ln_1p`] (|w| ≤ 0.2: |w|²⁵/(25·0.96) ≤ 1.4·10⁻¹⁹).
pub const LN_TERMS: usize = 12;

/// The π enclosure's halves and quarters: exact scalings of [PI, succ(PI)].
fn scaled_pi(s: f64) -> Iv {
    let p = Iv::pi();
    Iv { lo: p.lo * s, hi: p.hi * s }
}

impl Iv {
    /// An enclosure of π: [PI, succ(PI)] (std's PI is π rounded to nearest, and below π).
    pub fn pi() -> Iv {
        Iv { lo: std::f64::consts::PI, hi: next_up(std::f64::consts::PI) }
    }

    /// An enclosure of ln 2: [LN_2, succ(LN_2)] (std's LN_2 is ln 2 rounded to nearest, below it).
    pub fn ln2() -> Iv {
        Iv { lo: std::f64::consts::LN_2, hi: next_up(std::f64::consts::LN_2) }
    }

    /// arctan over the interval (see the module doc: oddness, 1/x and π/4 reductions, alternating
    /// series with its first omitted term as the remainder). Always inside the ±π/2 enclosures.
    pub fn atan(self) -> Iv {
        let half_pi = scaled_pi(0.5);
        if self.lo.is_nan() || self.hi.is_nan() {
            return Iv { lo: -half_pi.hi, hi: half_pi.hi };
        }
        let lo = atan_point(self.lo).lo.max(-half_pi.hi);
        let hi = atan_point(self.hi).hi.min(half_pi.hi);
        Iv { lo, hi }
    }

    /// ln(1 + x) over the interval, refused unless every point is > −1 (see the module doc:
    /// 2·atanh(x/(2 + x)) near 0, 2^k·m reduction elsewhere).
    pub fn ln_1p(self) -> Result<Iv, IvError> {
        if self.lo.is_nan() || self.hi.is_nan() || self.lo <= -1.0 {
            return Err(IvError::Ln1pDomain(self));
        }
        let mut lo = ln1p_point(self.lo).lo;
        let hi = ln1p_point(self.hi).hi.min(self.hi);
        if self.lo >= 0.0 {
            lo = lo.max(0.0);
        }
        Ok(Iv { lo, hi })
    }
}

/// Below this, atan t ∈ [t − t³/3, t] is used directly.
const ATAN_TINY: f64 = 9.313225746154785e-10; // 2⁻³⁰

/// tan(π/8) ≈ 0.41421356, rounded down to 4 digits: the start of the π/4 reduction.
const ATAN_SHIFT: f64 = 0.4142;

/// An enclosure of atan x at one float x (possibly ±∞, not NaN).
fn atan_point(x: f64) -> Iv {
    if x < 0.0 {
        return -atan_nonneg(-x);
    }
    atan_nonneg(x)
}

/// atan t for a float t ≥ 0 (or +∞), intersected with [0, min(t, π/2)].
fn atan_nonneg(t: f64) -> Iv {
    let half_pi = scaled_pi(0.5);
    if t == 0.0 {
        return Iv::ZERO;
    }
    if t == f64::INFINITY {
        return half_pi;
    }
    let r = if t < ATAN_TINY {
        // t − t³/3 ≤ atan t ≤ t.
        let ti = Iv::point(t);
        let cube = ti.powi(3) / Iv::point(3.0);
        Iv { lo: (ti - cube).lo, hi: t }
    } else if t > 1.0 {
        // atan t = π/2 − atan(1/t), 1/t ∈ [a, b] ⊂ (0, 1 + ulp], atan increasing.
        let inv = Iv::ONE / Iv::point(t);
        let a = atan_unit(inv.lo);
        let b = atan_unit(inv.hi);
        half_pi - Iv { lo: a.lo, hi: b.hi }
    } else {
        atan_unit(t)
    };
    Iv { lo: r.lo.max(0.0), hi: r.hi.min(t).min(half_pi.hi) }
}

/// atan t for a float t ∈ [0, 1 + ulp]: the π/4 shift above tan(π/8), then the series.
fn atan_unit(t: f64) -> Iv {
    if t < ATAN_SHIFT {
        return atan_series(Iv::point(t));
    }
    let ti = Iv::point(t);
    let u = (ti - Iv::ONE) / (ti + Iv::ONE);
    scaled_pi(0.25) + mono(atan_series, u)
}

/// f over an interval u for an increasing f enclosed at points by `f_at`: [f(u.lo), f(u.hi)],
/// each end evaluated at its float (tighter than the series over the interval, which counts the
/// width of u once per power).
fn mono(f_at: fn(Iv) -> Iv, u: Iv) -> Iv {
    Iv { lo: f_at(Iv::point(u.lo)).lo, hi: f_at(Iv::point(u.hi)).hi }
}

/// Σ_{k<N} (−1)^k u^(2k+1)/(2k+1) + [−ρ, ρ], ρ = |u|^(2N+1)/(2N+1) rounded up; valid for |u| ≤ 1.
fn atan_series(u: Iv) -> Iv {
    let s = u.sqr();
    let coef = |k: usize| {
        let c = Iv::ONE / Iv::point((2 * k + 1) as f64);
        if k & 1 == 0 {
            c
        } else {
            -c
        }
    };
    let mut acc = coef(ATAN_TERMS - 1);
    for k in (0..ATAN_TERMS - 1).rev() {
        acc = acc * s + coef(k);
    }
    let m = Iv::point(u.mag());
    let rho = (m.powi(2 * ATAN_TERMS as i32 + 1) / Iv::point((2 * ATAN_TERMS + 1) as f64)).hi;
    u * acc + Iv { lo: -rho, hi: rho }
}

/// Below this, ln(1 + x) ∈ [x − x², x] is used directly.
const LN_TINY: f64 = 8.673617379884035e-19; // 2⁻⁶⁰

/// 2⁵³: above it, ln(1 + x) ∈ [ln x, ln x + 1/x].
const LN_BIG: f64 = 9007199254740992.0;

/// An enclosure of ln(1 + x) at one float x > −1 (possibly +∞).
fn ln1p_point(x: f64) -> Iv {
    if x == 0.0 {
        return Iv::ZERO;
    }
    if x == f64::INFINITY {
        return Iv { lo: ln_point(f64::MAX).lo, hi: f64::INFINITY };
    }
    if x.abs() < LN_TINY {
        let xi = Iv::point(x);
        return Iv { lo: (xi - xi.sqr()).lo, hi: x };
    }
    if (-0.25..=0.5).contains(&x) {
        let xi = Iv::point(x);
        let w = xi / (Iv::point(2.0) + xi);
        return twice(mono(atanh_series, w));
    }
    if x > LN_BIG {
        let l = ln_point(x);
        let inv = Iv::ONE / Iv::point(x);
        return Iv { lo: l.lo, hi: next_up(l.hi + inv.hi) };
    }
    let y = Iv::ONE + Iv::point(x);
    if y.lo <= 0.0 {
        // Not reached for x > −1 (1 + x ≥ 2⁻⁵³ is exact there); sound regardless.
        return Iv { lo: f64::NEG_INFINITY, hi: ln_point(y.hi).hi };
    }
    Iv { lo: ln_point(y.lo).lo, hi: ln_point(y.hi).hi }
}

/// ln y for a float y > 0 (finite): y = 2^k·m, m ∈ [1/√2, √2], ln y = k·ln 2 + 2·atanh((m−1)/(m+1)).
fn ln_point(y: f64) -> Iv {
    let (m, k) = split(y);
    let mi = Iv::point(m);
    let w = (mi - Iv::ONE) / (mi + Iv::ONE);
    Iv::point(k as f64) * Iv::ln2() + twice(mono(atanh_series, w))
}

/// 2·[lo, hi], exact (doubling a float of magnitude < 1 neither rounds nor overflows).
fn twice(a: Iv) -> Iv {
    Iv { lo: 2.0 * a.lo, hi: 2.0 * a.hi }
}

/// y = 2^k·m with m ∈ [1/√2, √2] exactly, for a finite float y > 0 (from the bit pattern; a
/// subnormal y is first scaled by 2⁶⁴, exactly).
fn split(y: f64) -> (f64, i32) {
    const FRAC: u64 = (1u64 << 52) - 1;
    let (y, shift) = if y < f64::MIN_POSITIVE { (y * 18446744073709551616.0, -64) } else { (y, 0) };
    let b = y.to_bits();
    let e = ((b >> 52) & 0x7ff) as i32 - 1023;
    // f ∈ [1, 2): y's significand with the exponent of 1.
    let f = f64::from_bits((b & FRAC) | (1023u64 << 52));
    if f > std::f64::consts::SQRT_2 {
        (f * 0.5, e + 1 + shift)
    } else {
        (f, e + shift)
    }
}

/// Σ_{k<N} w^(2k+1)/(2k+1) + [−ρ, ρ], ρ = |w|^(2N+1)/((2N+1)(1 − w²)) rounded up; for |w| < 1.
fn atanh_series(w: Iv) -> Iv {
    let s = w.sqr();
    let coef = |k: usize| Iv::ONE / Iv::point((2 * k + 1) as f64);
    let mut acc = coef(LN_TERMS - 1);
    for k in (0..LN_TERMS - 1).rev() {
        acc = acc * s + coef(k);
    }
    let m = Iv::point(w.mag());
    let den = Iv::point((2 * LN_TERMS + 1) as f64) * (Iv::ONE - m.sqr());
    let rho = (m.powi(2 * LN_TERMS as i32 + 1) / den).hi;
    w * acc + Iv { lo: -rho, hi: rho }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Machin: π = 16·atan(1/5) − 4·atan(1/239), 1/5 and 1/239 enclosed as intervals.
    fn machin() -> Iv {
        let a = Iv::ONE / Iv::point(5.0);
        let b = Iv::ONE / Iv::point(239.0);
        let at = |i: Iv| Iv { lo: atan_series(Iv::point(i.lo)).lo, hi: atan_series(Iv::point(i.hi)).hi };
        Iv::point(16.0) * at(a) - Iv::point(4.0) * at(b)
    }

    #[test]
    fn pi_and_ln2_enclosures() {
        let p = Iv::pi();
        assert_eq!(p.hi, next_up(p.lo));
        // An independent enclosure of π (Machin) meets [PI, succ(PI)]; the double-double π lies
        // inside it in tests/reference_suites/proof_elementary.rs.
        let m = machin();
        assert!(m.lo <= p.hi && p.lo <= m.hi, "{m} vs {p}");
        assert!(m.width() < 1e-14);
        // ln 2 = 2·atanh(1/3) = 4·atanh(1/7) + 2·atanh(1/17) (atanh a + atanh b =
        // atanh((a + b)/(1 + ab)); |w| ≤ 0.2, the range of the series' remainder bound).
        let at = |d: f64| {
            let i = Iv::ONE / Iv::point(d);
            Iv { lo: atanh_series(Iv::point(i.lo)).lo, hi: atanh_series(Iv::point(i.hi)).hi }
        };
        let l = Iv::point(4.0) * at(7.0) + Iv::point(2.0) * at(17.0);
        let e = Iv::ln2();
        assert!(l.lo <= e.hi && e.lo <= l.hi, "{l} vs {e}");
        assert!(l.width() < 4e-15, "{l}: {:e}", l.width());
    }

    #[test]
    fn atan_one_is_a_quarter_pi_and_the_limits_are_half_pi() {
        let q = Iv::ONE.atan();
        let p4 = scaled_pi(0.25);
        assert!(q.lo <= p4.lo && p4.hi <= q.hi, "{q}");
        assert!(q.width() < 1e-15);
        assert_eq!(Iv::point(f64::INFINITY).atan(), scaled_pi(0.5));
        assert_eq!(Iv::point(f64::NEG_INFINITY).atan(), -scaled_pi(0.5));
        assert_eq!(Iv::ENTIRE.atan(), Iv { lo: -scaled_pi(0.5).hi, hi: scaled_pi(0.5).hi });
        assert_eq!(Iv::ZERO.atan(), Iv::ZERO);
        let big = Iv::point(1e300).atan();
        assert!(big.hi <= scaled_pi(0.5).hi && big.lo > 1.57);
    }

    #[test]
    fn atan_is_odd_and_monotone() {
        let mut prev = f64::NEG_INFINITY;
        let mut x = -40.0;
        while x <= 40.0 {
            let a = Iv::point(x).atan();
            let b = Iv::point(-x).atan();
            assert_eq!(a, -b, "odd at {x}");
            assert!(a.lo <= a.hi && a.hi >= prev, "monotone at {x}");
            prev = a.lo;
            x += 0.0625;
        }
        let w = Iv { lo: -2.0, hi: 0.5 }.atan();
        assert!(w.lo < -1.107 && w.hi > 0.4636 && w.lo <= w.hi);
    }

    #[test]
    fn ln_1p_at_zero_and_its_domain() {
        assert_eq!(Iv::ZERO.ln_1p(), Ok(Iv::ZERO));
        assert!(matches!(Iv::point(-1.0).ln_1p(), Err(IvError::Ln1pDomain(_))));
        assert!(Iv { lo: -2.0, hi: 1.0 }.ln_1p().is_err());
        assert!(Iv { lo: f64::NAN, hi: 1.0 }.ln_1p().is_err());
        let near = Iv::point(next_up(-1.0)).ln_1p().unwrap_or(Iv::ENTIRE);
        assert!(near.lo < -36.7 && near.hi > -36.8 && near.width() < 1e-13, "{near}");
        let top = Iv { lo: 0.0, hi: f64::INFINITY }.ln_1p().unwrap_or(Iv::ZERO);
        assert_eq!(top, Iv { lo: 0.0, hi: f64::INFINITY });
        // ln 2 = ln(1 + 1) inside the enclosure of ln_1p(1).
        let one = Iv::ONE.ln_1p().unwrap_or(Iv::ENTIRE);
        assert!(one.lo <= Iv::ln2().lo && Iv::ln2().hi <= one.hi, "{one}");
        // Monotone.
        let mut prev = f64::NEG_INFINITY;
        let mut x = -0.9990234375;
        while x < 100.0 {
            let a = Iv::point(x).ln_1p().unwrap_or(Iv::ENTIRE);
            assert!(a.hi >= prev, "monotone at {x}");
            prev = a.lo;
            x += 0.0078125;
        }
    }

    #[test]
    fn split_is_exact() {
        for y in [
            1.0,
            0.5,
            1.5,
            3.0,
            1e300,
            2.0f64.powi(-53),
            5e-324,
            1e-310,
            f64::MAX,
            std::f64::consts::SQRT_2,
            next_up(std::f64::consts::SQRT_2),
        ] {
            let (m, k) = split(y);
            let r = std::f64::consts::FRAC_1_SQRT_2;
            assert!(m >= r * (1.0 - 1e-15) && m <= std::f64::consts::SQRT_2, "{y:e}: {m}");
            // Exact: m·2^k reproduces y (scaling in two steps to stay in range).
            let back = m * 2f64.powi(k / 2) * 2f64.powi(k - k / 2);
            assert_eq!(back, y, "{y:e}");
        }
    }
}
