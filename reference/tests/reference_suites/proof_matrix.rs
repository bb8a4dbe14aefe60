//! `proof::matrix`: the closed-form interval ZOH against `design::margins::zoh` (matrix
//! exponential, floating point) at points and inside sub-boxes, the φ_m enclosures against a
//! double-double series, the characteristic polynomial against nalgebra determinants.

use crate::dd;

use dd::{inside, phi_dd, Dd};
use lv_reference::design::margins;
use lv_reference::proof::interval::Iv;
use lv_reference::proof::matrix::{phi, x_phi, zoh, IMat, Shifted};
use lv_reference::rng::Sampler;
use nalgebra::Matrix4;

#[test]
fn phi_encloses_the_double_double_value() {
    let mut s = Sampler::new(31);
    for i in 0..20_000 {
        let x = match i % 3 {
            0 => 1e-4 + 0.01 * s.uniform(),
            1 => -1.0 + 2.0 * s.uniform(),
            _ => -5.0 + 25.0 * s.uniform(),
        };
        for m in 0..4 {
            let e = phi(m, Iv::point(x));
            let v = phi_dd(m, x);
            assert!(inside(e.lo, e.hi, v), "phi_{m}({x:e}) = {:e} not in {e}", v.f());
            assert!(e.hi - e.lo <= 1e-13 * v.f().abs().max(1e-300) * 10.0, "phi_{m}({x}) {e}");
            if m >= 1 {
                let xe = x_phi(m, Iv::point(x));
                let xv = xd_mul(x, v);
                assert!(inside(xe.lo, xe.hi, xv), "x phi_{m}({x:e}) = {:e} not in {xe}", xv.f());
            }
            // Over an interval: both end values inside (monotone).
            let y = Iv { lo: x, hi: x + 0.1 * s.uniform() };
            let ey = phi(m, y);
            assert!(inside(ey.lo, ey.hi, phi_dd(m, y.lo)) && inside(ey.lo, ey.hi, phi_dd(m, y.hi)));
        }
    }
}

fn xd_mul(x: f64, v: Dd) -> Dd {
    Dd::new(x).mul(v)
}

fn close(iv: Iv, v: f64, tol: f64) -> bool {
    iv.lo - tol * (1.0 + v.abs()) <= v && v <= iv.hi + tol * (1.0 + v.abs())
}

#[test]
fn zoh_matches_the_matrix_exponential_at_points() {
    for &(g, tau, h) in
        &[(1.13, 2.25, 0.01), (4.05, 2.75, 0.01), (2.0, 2.5, 0.002), (0.5, 0.1, 0.5), (3.0, 1.0, 3.0), (1.0, 0.7, 0.05)]
    {
        let z = zoh(Iv::point(g), Iv::point(tau), h).unwrap_or_else(|e| panic!("{e}"));
        let (ad, bd) = margins::zoh(g, tau, h);
        let a = z.ad();
        for i in 0..3 {
            for j in 0..3 {
                assert!(
                    close(a.0[i][j], ad[(i, j)], 1e-13),
                    "Ad[{i}][{j}] at {g} {tau} {h}: {} vs {}",
                    a.0[i][j],
                    ad[(i, j)]
                );
                assert!(a.0[i][j].width() <= 1e-14 * (1.0 + ad[(i, j)].abs()));
            }
            assert!(close(z.bd[i], bd[i], 1e-13), "Bd[{i}] at {g} {tau} {h}: {} vs {}", z.bd[i], bd[i]);
            // The small entries relatively too (Bd[0] ≈ G h³/(6 τ) is 1e-7 at 10 ms).
            assert!((z.bd[i].mid() - bd[i]).abs() <= 1e-11 * bd[i].abs(), "Bd[{i}] {} vs {:e}", z.bd[i], bd[i]);
            assert!(z.bd[i].width() <= 1e-13 * bd[i].abs(), "Bd[{i}] {}", z.bd[i]);
        }
    }
}

#[test]
fn zoh_of_a_sub_box_encloses_every_point_in_it() {
    let mut s = Sampler::new(32);
    let (g, tau, h) = (Iv { lo: 1.13, hi: 1.5 }, Iv { lo: 2.25, hi: 2.4 }, 0.01);
    let z = zoh(g, tau, h).unwrap_or_else(|e| panic!("{e}"));
    let k = [Iv::point(4.77), Iv::point(10.9), Iv::point(10.0)];
    for late in [false, true] {
        let m = Shifted::new(&z, k, late);
        for _ in 0..2000 {
            let (gp, tp) = (g.lo + (g.hi - g.lo) * s.uniform(), tau.lo + (tau.hi - tau.lo) * s.uniform());
            let (ad, bd) = margins::zoh(gp, tp, h);
            let a = z.ad();
            for i in 0..3 {
                for j in 0..3 {
                    assert!(close(a.0[i][j], ad[(i, j)], 1e-14));
                }
                assert!(close(z.bd[i], bd[i], 1e-14));
            }
            let cl = margins::closed_loop(gp, tp, h, [4.77, 10.9, 10.0], late);
            let n = if late { 4 } else { 3 };
            for i in 0..n {
                for j in 0..n {
                    let e = match &m {
                        Shifted::InStep(m) => m.0[i][j],
                        Shifted::Late(m) => m.0[i][j],
                    };
                    let id = if i == j { 1.0 } else { 0.0 };
                    assert!(close(e, cl[(i, j)] - id, 1e-13), "M[{i}][{j}] {e} vs {}", cl[(i, j)] - id);
                }
            }
        }
    }
    assert!(zoh(g, Iv { lo: 0.0, hi: 1.0 }, h).is_err() && zoh(g, tau, 0.0).is_err());
}

#[test]
fn charpoly_matches_determinants() {
    let mut s = Sampler::new(33);
    for _ in 0..200 {
        let a: [[f64; 4]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| -1.0 + 2.0 * s.uniform()));
        let m = IMat::from_f64(a);
        let q = m.charpoly();
        let na = Matrix4::from_fn(|i, j| a[i][j]);
        for w in [-1.3, 0.0, 0.4, 2.0] {
            let d = (Matrix4::identity() * w - na).determinant();
            let p = q.iter().rev().fold(Iv::ZERO, |acc, c| acc * Iv::point(w) + *c);
            assert!(close(p, d, 1e-12), "{p} vs {d}");
        }
        assert_eq!(q[4], Iv::ONE);
        assert!(close(m.det(), na.determinant(), 1e-12));
        // Products: (M·I) = M, M·v.
        assert!(m.mul(&IMat::identity()).contains(&a));
        let v = m.mul_vec(&[Iv::ONE, Iv::ZERO, Iv::ZERO, Iv::ZERO]);
        assert!((0..4).all(|i| v[i].contains(a[i][0])));
    }
}
