//! Interval matrices and the interval zero-order-hold discretisation of the actuated double
//! integrator Θ̈ = G·Δ, τa·Δ̇ = Δc − Δ (states [Θ̃, Q, Δ], input Δc held over a step h).
//!
//! # The ZOH in closed form
//! Over one step with Δc held, Δ(t) = Δc + (Δ0 − Δc)·e^(−t/τa); integrating twice,
//! with x = h/τa and the entire functions φ_m(x) = Σ_{k≥0} (−x)^k/(k+m)!
//! (φ_0 = e^(−x), φ_{m+1} = (1/m! − φ_m)/x):
//!
//! ```text
//! Ad = [[1, h, G·h²·φ2], [0, 1, G·h·φ1], [0, 0, φ0]],
//! Bd = [G·h²·x·φ3, G·h·x·φ2, x·φ1]          (x·φ1 = 1 − e^(−x), x·φ2 = 1 − φ1, x·φ3 = 1/2 − φ2)
//! ```
//!
//! (∫_0^h Δ = Δc·h + (Δ0 − Δc)·h·φ1, ∫_0^h∫_0^t Δ = Δc·h²/2 + (Δ0 − Δc)·h²·φ2). These forms have
//! no cancellation for small h/τa (the naive 1 − e^(−x) and h²/2 − τa·h + τa²(1 − e^(−x)) lose
//! most digits at x = 0.004), and [`Zoh::ad_minus_i`] keeps Ad − I exactly (its zeros are zeros),
//! so the shifted characteristic polynomial of `schur` is computed without cancellation either.
//!
//! # Why the enclosures hold
//! φ_m(x) = ∫_0^1 (1−s)^(m−1)/(m−1)!·e^(−xs) ds (m ≥ 1) is **decreasing** on the whole line
//! (its derivative −∫ s·(1−s)^(m−1)/(m−1)!·e^(−xs) ds < 0), φ_0 = e^(−x) too, and x·φ_m(x) =
//! 1/(m−1)! − φ_{m−1}(x) is **increasing**: the image of an interval [x] is spanned by the
//! enclosures at its two end points. At a point x:
//! - |x| ≤ 1: the series Σ_{k<N} (−x)^k/(k+m)! in interval arithmetic (terms by the recurrence
//!   t_k = t_{k−1}·x/(k+m)), plus the tail bound |Σ_{k≥N}| ≤ |x|^N/(N+m)!·1/(1 − |x|/(N+m+1)),
//!   N = [`PHI_TERMS`];
//! - |x| > 1: the recurrence from φ_0 = e^(−x) ([`Iv::exp`]), which loses at most a few bits there.

use super::interval::{Iv, IvError};

/// Terms of the φ_m series for |x| ≤ 1 (tail below 1/24! ≈ 1.6·10⁻²⁴).
pub const PHI_TERMS: usize = 24;

/// An N × N interval matrix, row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IMat<const N: usize>(pub [[Iv; N]; N]);

impl<const N: usize> IMat<N> {
    pub fn zeros() -> Self {
        IMat([[Iv::ZERO; N]; N])
    }

    pub fn identity() -> Self {
        let mut m = Self::zeros();
        for i in 0..N {
            m.0[i][i] = Iv::ONE;
        }
        m
    }

    /// Degenerate intervals of the floats `a[i][j]`.
    pub fn from_f64(a: [[f64; N]; N]) -> Self {
        IMat(a.map(|r| r.map(Iv::point)))
    }

    pub fn add(&self, o: &Self) -> Self {
        let mut m = *self;
        for i in 0..N {
            for j in 0..N {
                m.0[i][j] = self.0[i][j] + o.0[i][j];
            }
        }
        m
    }

    pub fn sub(&self, o: &Self) -> Self {
        let mut m = *self;
        for i in 0..N {
            for j in 0..N {
                m.0[i][j] = self.0[i][j] - o.0[i][j];
            }
        }
        m
    }

    pub fn scale(&self, s: Iv) -> Self {
        IMat(self.0.map(|r| r.map(|x| x * s)))
    }

    /// self + s·I.
    pub fn shift(&self, s: Iv) -> Self {
        let mut m = *self;
        for i in 0..N {
            m.0[i][i] = m.0[i][i] + s;
        }
        m
    }

    pub fn mul(&self, o: &Self) -> Self {
        let mut m = Self::zeros();
        for i in 0..N {
            for j in 0..N {
                let mut acc = Iv::ZERO;
                for k in 0..N {
                    acc = acc + self.0[i][k] * o.0[k][j];
                }
                m.0[i][j] = acc;
            }
        }
        m
    }

    pub fn mul_vec(&self, v: &[Iv; N]) -> [Iv; N] {
        let mut r = [Iv::ZERO; N];
        for (ri, row) in r.iter_mut().zip(self.0.iter()) {
            *ri = row.iter().zip(v).fold(Iv::ZERO, |acc, (a, b)| acc + *a * *b);
        }
        r
    }

    /// Whether every entry of `self` contains the float `a[i][j]`.
    pub fn contains(&self, a: &[[f64; N]; N]) -> bool {
        (0..N).all(|i| (0..N).all(|j| self.0[i][j].contains(a[i][j])))
    }

    /// Determinant of the submatrix on `rows` × `cols` (same length), Laplace along the first row.
    fn minor(&self, rows: &[usize], cols: &[usize]) -> Iv {
        match rows.len() {
            0 => Iv::ONE,
            1 => self.0[rows[0]][cols[0]],
            2 => {
                self.0[rows[0]][cols[0]] * self.0[rows[1]][cols[1]]
                    - self.0[rows[0]][cols[1]] * self.0[rows[1]][cols[0]]
            }
            n => {
                let mut acc = Iv::ZERO;
                let mut rest = [0usize; N];
                for j in 0..n {
                    let a = self.0[rows[0]][cols[j]];
                    if a == Iv::ZERO {
                        continue;
                    }
                    let mut c = 0;
                    for (jj, &col) in cols.iter().enumerate() {
                        if jj != j {
                            rest[c] = col;
                            c += 1;
                        }
                    }
                    let t = a * self.minor(&rows[1..], &rest[..n - 1]);
                    acc = if j % 2 == 0 { acc + t } else { acc - t };
                }
                acc
            }
        }
    }

    pub fn det(&self) -> Iv {
        let idx: [usize; N] = std::array::from_fn(|i| i);
        self.minor(&idx, &idx)
    }

    /// The coefficients q_0 … q_N (q_N = 1) of det(w·I − self) = Σ q_k w^k: q_{N−k} = (−1)^k·E_k,
    /// E_k the sum of the k × k principal minors.
    pub fn charpoly(&self) -> Vec<Iv> {
        let mut q = vec![Iv::ZERO; N + 1];
        q[N] = Iv::ONE;
        for mask in 1u32..(1u32 << N) {
            let mut idx = [0usize; N];
            let mut k = 0;
            for (i, slot) in (0..N).filter(|i| mask & (1 << i) != 0).zip(0..) {
                idx[slot] = i;
                k += 1;
            }
            let e = self.minor(&idx[..k], &idx[..k]);
            let c = N - k;
            q[c] = if k % 2 == 0 { q[c] + e } else { q[c] - e };
        }
        q
    }
}

fn factorial(n: usize) -> Iv {
    (1..=n).fold(Iv::ONE, |acc, k| acc * Iv::point(k as f64))
}

/// φ_m at one float x (module doc).
fn phi_point(m: usize, x: f64) -> Iv {
    let xi = Iv::point(x);
    if x.abs() <= 1.0 {
        let mut t = Iv::ONE / factorial(m);
        let mut sum = t;
        let mx = -xi;
        for k in 1..PHI_TERMS {
            t = t * mx / Iv::point((k + m) as f64);
            sum = sum + t;
        }
        // Tail: |x|^N/(N+m)!·1/(1 − |x|/(N+m+1)), with |t_{N−1}·x/(N+m)| = |x|^N/(N+m)!.
        let first = (t * xi / Iv::point((PHI_TERMS + m) as f64)).mag();
        let ratio = Iv::ONE - Iv::point(x.abs()) / Iv::point((PHI_TERMS + m + 1) as f64);
        let tail = (Iv::point(first) / ratio).hi;
        sum + Iv { lo: -tail, hi: tail }
    } else {
        let mut p = (-xi).exp();
        let mut fact = Iv::ONE;
        for j in 0..m {
            // φ_{j+1} = (1/j! − φ_j)/x.
            p = (Iv::ONE / fact - p) / xi;
            fact = fact * Iv::point((j + 1) as f64);
        }
        p
    }
}

/// An enclosure of φ_m over the interval `x` (decreasing: [φ_m(x.hi), φ_m(x.lo)]).
pub fn phi(m: usize, x: Iv) -> Iv {
    Iv { lo: phi_point(m, x.hi).lo, hi: phi_point(m, x.lo).hi }
}

/// An enclosure of x·φ_m(x) over the interval `x` (m ≥ 1: increasing).
pub fn x_phi(m: usize, x: Iv) -> Iv {
    let at = |p: f64| Iv::point(p) * phi_point(m, p);
    Iv { lo: at(x.lo).lo, hi: at(x.hi).hi }
}

/// The interval ZOH matrices of a sub-box (module doc), with Ad − I kept apart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zoh {
    /// Ad − I = [[0, h, G·h²·φ2], [0, 0, G·h·φ1], [0, 0, −(1 − e^(−h/τa))]].
    pub ad_minus_i: IMat<3>,
    /// Bd.
    pub bd: [Iv; 3],
}

impl Zoh {
    pub fn ad(&self) -> IMat<3> {
        self.ad_minus_i.add(&IMat::identity())
    }
}

/// The ZOH of Θ̈ = G·Δ, τa·Δ̇ = Δc − Δ with step `h` over G ∈ `g`, τa ∈ `tau` (refused unless
/// τa > 0 and h > 0 is finite).
pub fn zoh(g: Iv, tau: Iv, h: f64) -> Result<Zoh, IvError> {
    if tau.lo.is_nan() || tau.lo <= 0.0 {
        return Err(IvError::DivisorContainsZero(tau));
    }
    if !h.is_finite() || h <= 0.0 {
        return Err(IvError::Invalid(h, h));
    }
    let hi = Iv::point(h);
    let x = hi.checked_div(tau)?;
    let (p1, p2) = (phi(1, x), phi(2, x));
    let gh = g * hi;
    let gh2 = gh * hi;
    let e1 = x_phi(1, x);
    let ad_minus_i = IMat([[Iv::ZERO, hi, gh2 * p2], [Iv::ZERO, Iv::ZERO, gh * p1], [Iv::ZERO, Iv::ZERO, -e1]]);
    let bd = [gh2 * x_phi(3, x), gh * x_phi(2, x), e1];
    Ok(Zoh { ad_minus_i, bd })
}

/// The closed held loop Δc = −K·x minus the identity, M = A − I: 3 × 3 with Δc in its step
/// (A = Ad − Bd·K), 4 × 4 over [Θ̃, Q, Δ, Δc_{k−1}] with Δc one step late
/// (A = [[Ad, Bd], [−K, 0]]) — the matrices of `design::margins::closed_loop`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shifted {
    InStep(IMat<3>),
    Late(IMat<4>),
}

impl Shifted {
    /// Builds M from the ZOH and the gains.
    pub fn new(z: &Zoh, k: [Iv; 3], late: bool) -> Shifted {
        let n = &z.ad_minus_i.0;
        if late {
            let mut m = IMat::<4>::zeros();
            for (i, row) in n.iter().enumerate() {
                m.0[i][..3].copy_from_slice(row);
                m.0[i][3] = z.bd[i];
                m.0[3][i] = -k[i];
            }
            m.0[3][3] = -Iv::ONE;
            Shifted::Late(m)
        } else {
            let mut m = z.ad_minus_i;
            for ((row, nrow), b) in m.0.iter_mut().zip(n).zip(&z.bd) {
                for ((e, nij), kj) in row.iter_mut().zip(nrow).zip(&k) {
                    *e = *nij - *b * *kj;
                }
            }
            Shifted::InStep(m)
        }
    }

    /// For A/ρ: (A − ρI)/ρ = (M + (1 − ρ)·I)/ρ, with ρ ∈ (0, 1] taken as exact.
    pub fn scaled(&self, rho: f64) -> Shifted {
        let eps = Iv::ONE - Iv::point(rho);
        let inv = Iv::ONE / Iv::point(rho);
        match self {
            Shifted::InStep(m) => Shifted::InStep(m.shift(eps).scale(inv)),
            Shifted::Late(m) => Shifted::Late(m.shift(eps).scale(inv)),
        }
    }

    /// Coefficients of det(w·I − M), w = z − 1.
    pub fn charpoly(&self) -> Vec<Iv> {
        match self {
            Shifted::InStep(m) => m.charpoly(),
            Shifted::Late(m) => m.charpoly(),
        }
    }

    /// The dimension (3 or 4).
    pub fn dim(&self) -> usize {
        match self {
            Shifted::InStep(_) => 3,
            Shifted::Late(_) => 4,
        }
    }
}
