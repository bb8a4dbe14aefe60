//! Soundness of `proof::phase` and `proof::lyapunov` against double-double: at random points of
//! (G, τa), steps, gains and frequencies, the value of every enclosed quantity — the phase
//! proof's |A|² − |B|² and Re(−A·B̄) − cos φm·|A|², the Lyapunov decrease D = −(MᵀP + PM + MᵀPM)
//! − e·P — computed in double-double (about 106 bits) lies inside the interval enclosure; and
//! the same check catches an enclosure that is not widened (its midpoint taken as a point).

#![allow(clippy::needless_range_loop, clippy::type_complexity)] // matrix index loops; the case tuple

use crate::dd;

use dd::{inside, zoh_dd, Dd};
use lv_reference::design::braking::linear_gains;
use lv_reference::proof::interval::Iv;
use lv_reference::proof::lyapunov::decrease_enclosure;
use lv_reference::proof::phase::{cos_deg, exclusion};
use lv_reference::proof::schur::{LoopSpec, ParamBox};
use lv_reference::rng::Sampler;

fn zero() -> Dd {
    Dd::new(0.0)
}

/// Q(s) = Σ_k q_k (2s)^k (1 − s)^(n−k) in double-double (the map of `proof::phase`).
fn bilinear_dd(q: &[Dd]) -> Vec<Dd> {
    let n = q.len() - 1;
    let binom = |n: usize, k: usize| (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64);
    (0..=n)
        .map(|j| {
            (0..=j).fold(zero(), |acc, k| {
                let t = q[k].mul(Dd::new(2f64.powi(k as i32) * binom(n - k, j - k)));
                if (j - k) % 2 == 0 {
                    acc.add(t)
                } else {
                    acc.sub(t)
                }
            })
        })
        .collect()
}

/// P(jν) (or νⁿ·P(j/ν) reversed) in double-double: (Re, Im).
fn eval_dd(p: &[Dd], nu: f64, reversed: bool) -> (Dd, Dd) {
    let n = p.len() - 1;
    let (mut re, mut im) = (zero(), zero());
    let mut pow = Dd::new(1.0);
    for m in 0..=n {
        let k = if reversed { n - m } else { m };
        let t = p[k].mul(pow);
        match k % 4 {
            0 => re = re.add(t),
            1 => im = im.add(t),
            2 => re = re.sub(t),
            _ => im = im.sub(t),
        }
        pow = pow.mul(Dd::new(nu));
    }
    (re, im)
}

/// The phase proof's two quantities at a point, in double-double (cos 30 deg = √3/2).
fn exclusion_dd(g: f64, tau: f64, h: f64, k: [f64; 3], late: bool, nu: f64, reversed: bool) -> (Dd, Dd) {
    let z = zoh_dd(g, tau, h);
    let n = &z.ad_minus_i;
    let (hh, n13, n23, e1) = (n[0][1], n[0][2], n[1][2], n[2][2].neg());
    let [b1, b2, b3] = z.bd;
    let [k1, k2, k3] = k.map(Dd::new);
    let inner = e1.mul(b2).add(n23.mul(b3));
    let beta = [
        k1.mul(hh).mul(inner),
        k1.mul(e1.mul(b1).add(hh.mul(b2)).add(n13.mul(b3))).add(k2.mul(inner)),
        k1.mul(b1).add(k2.mul(b2)).add(k3.mul(b3)),
    ];
    let one = Dd::new(1.0);
    let qa = if late { vec![zero(), zero(), e1, one.add(e1), one] } else { vec![zero(), zero(), e1, one] };
    let mut qb = vec![zero(); qa.len()];
    qb[..3].copy_from_slice(&beta);
    let (pa, pb) = (bilinear_dd(&qa), bilinear_dd(&qb));
    let (ar, ai) = eval_dd(&pa, nu, reversed);
    let (br, bi) = eval_dd(&pb, nu, reversed);
    let ma = ar.mul(ar).add(ai.mul(ai));
    let mb = br.mul(br).add(bi.mul(bi));
    let u = ar.mul(br).add(ai.mul(bi)).neg();
    let c = Dd::new(3.0).sqrt().div(Dd::new(2.0));
    (ma.sub(mb), u.sub(c.mul(ma)))
}

fn point(g: f64, tau: f64) -> ParamBox {
    ParamBox { g: Iv::point(g), tau: Iv::point(tau) }
}

/// Random (G, τa, h, K, late, ν, reversed) points.
fn cases(n: usize, seed: u64) -> Vec<(f64, f64, f64, [f64; 3], bool, f64, bool)> {
    let mut s = Sampler::new(seed);
    (0..n)
        .map(|i| {
            let g = 0.5 + 3.55 * s.uniform();
            let tau = 0.5 + 2.25 * s.uniform();
            let h = [0.01, 0.002, 0.05][i % 3];
            let k = linear_gains(0.2 + 0.5 * s.uniform(), 0.5 + 1.5 * s.uniform(), 1.0 + 20.0 * s.uniform());
            // ν spread over decades: the crossovers sit near 0.005-0.05 at 10 ms.
            let nu = 10f64.powf(-4.0 * s.uniform());
            (g, tau, h, k, i % 2 == 0, nu, i % 4 >= 2)
        })
        .collect()
}

#[test]
fn phase_exclusion_encloses_the_double_double_values() {
    let cos = cos_deg(30.0).unwrap();
    let mut unwidened_caught = 0;
    let all = cases(4000, 71);
    for &(g, tau, h, k, late, nu, rev) in &all {
        let spec = LoopSpec { k: k.map(Iv::point), h, late };
        let (m, p) = exclusion(&point(g, tau), &spec, Iv::point(nu), rev, cos).unwrap();
        let (mv, pv) = exclusion_dd(g, tau, h, k, late, nu, rev);
        assert!(inside(m.lo, m.hi, mv), "|A|^2-|B|^2 {:e} not in {m} at {g} {tau} {h} {late} {nu} {rev}", mv.f());
        assert!(inside(p.lo, p.hi, pv), "phase test {:e} not in {p} at {g} {tau} {h} {late} {nu} {rev}", pv.f());
        // Not wider than it needs to be by much: the enclosure stays informative.
        assert!(m.width() <= 1e-9 * (m.mag() + 1e-300), "{m}");
        let (mm, pm) = (m.mid(), p.mid());
        if !inside(mm, mm, mv) || !inside(pm, pm, pv) {
            unwidened_caught += 1;
        }
    }
    // The midpoint alone (no outward rounding) misses the double-double value at most points.
    assert!(unwidened_caught > all.len() / 2, "caught only {unwidened_caught} of {}", all.len());
}

#[test]
fn lyapunov_decrease_encloses_the_double_double_value() {
    let mut s = Sampler::new(72);
    let mut unwidened_caught = 0;
    let mut total = 0;
    for &(g, tau, h, k, late, _, _) in &cases(1500, 73) {
        let n = if late { 4 } else { 3 };
        // A random symmetric positive definite P (diagonally dominant), e small.
        let mut p = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in i..n {
                let v = if i == j { 50.0 + 1000.0 * s.uniform() } else { 20.0 * (s.uniform() - 0.5) };
                p[i][j] = v;
                p[j][i] = v;
            }
        }
        let e = 1e-4 * s.uniform();
        let spec = LoopSpec { k: k.map(Iv::point), h, late };
        let d = decrease_enclosure(&point(g, tau), &spec, &p, e).unwrap();
        // M = A − I in double-double.
        let z = zoh_dd(g, tau, h);
        let mut m = vec![vec![zero(); n]; n];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] = if late { z.ad_minus_i[i][j] } else { z.ad_minus_i[i][j].sub(z.bd[i].mul(Dd::new(k[j]))) };
            }
        }
        if late {
            for i in 0..3 {
                m[i][3] = z.bd[i];
                m[3][i] = Dd::new(-k[i]);
            }
            m[3][3] = Dd::new(-1.0);
        }
        let pd: Vec<Vec<Dd>> = p.iter().map(|r| r.iter().map(|&x| Dd::new(x)).collect()).collect();
        let mul = |a: &Vec<Vec<Dd>>, b: &Vec<Vec<Dd>>, ta: bool| -> Vec<Vec<Dd>> {
            (0..n)
                .map(|i| {
                    (0..n)
                        .map(|j| (0..n).fold(zero(), |acc, l| acc.add(if ta { a[l][i] } else { a[i][l] }.mul(b[l][j]))))
                        .collect()
                })
                .collect()
        };
        let mtp = mul(&m, &pd, true);
        let pm = mul(&pd, &m, false);
        let mtpm = mul(&mtp, &m, false);
        for i in 0..n {
            for j in 0..n {
                let v = mtp[i][j].add(pm[i][j]).add(mtpm[i][j]).neg().sub(Dd::new(e).mul(pd[i][j]));
                let iv = d[i][j];
                assert!(inside(iv.lo, iv.hi, v), "D[{i}][{j}] {:e} not in {iv} at {g} {tau} {h} {late}", v.f());
                total += 1;
                if iv.width() > 0.0 && !inside(iv.mid(), iv.mid(), v) {
                    unwidened_caught += 1;
                }
            }
        }
    }
    assert!(unwidened_caught > total / 2, "caught only {unwidened_caught} of {total}");
}
