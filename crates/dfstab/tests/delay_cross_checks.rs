//! The delay's exact linear numerics against independent computations (issue 23): Newton's method
//! on `P(jw; k) = 0` in the two unknowns `(k, w)` from a dense grid of starts; a high-order Padé
//! loop (rational) through the exact polynomial crossing method of `linear`, whose crossings
//! converge to the exact ones as the order grows; right-half-plane counts and rightmost roots
//! against roots found by Newton from a dense grid in a box that provably holds every root right
//! of the imaginary axis.

use dfstab::delay::DelayLoop;
use dfstab::linear::{self, LoopParams};
use dfstab::poly::Poly;
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;

/// The loops of these checks: name, quasi-polynomial, gain range.
fn loops() -> Vec<(&'static str, DelayLoop, f64, f64)> {
    let plant = Vehicle::max_q().plant().unwrap();
    let p = LoopParams::new(0.4, 2.0, 10.0).unwrap();
    let paper = |tau| DelayLoop::lester(&plant, &p, tau).unwrap();
    // (s + 1)(s^2 + 0.2 s + 4) + ((1 + 0.5 s) + k (0.5 + s)) e^{-s tau}: a lightly damped mode.
    let third = |tau| {
        DelayLoop::new(
            &Poly::new(vec![1.0, 1.0]) * &Poly::new(vec![4.0, 0.2, 1.0]),
            Poly::new(vec![1.0, 0.5]),
            Poly::new(vec![0.5, 1.0]),
            tau,
        )
        .unwrap()
    };
    let first = || {
        DelayLoop::new(
            Poly::new(vec![1.0, 1.0]),
            Poly::default(),
            Poly::constant(1.0),
            1.0,
        )
        .unwrap()
    };
    vec![
        ("paper tau 0.02", paper(0.02), -30.0, 60.0),
        ("paper tau 0.1", paper(0.1), -30.0, 60.0),
        ("paper tau 0.3", paper(0.3), -10.0, 40.0),
        ("third order tau 0.5", third(0.5), -20.0, 20.0),
        ("third order tau 2", third(2.0), -10.0, 10.0),
        ("first order tau 1", first(), -10.0, 10.0),
        // Many crossings: both signs of the gain, up to w ~ 50.
        ("first order tau 1, wide", first(), -50.0, 50.0),
        ("third order tau 2, wide", third(2.0), -60.0, 60.0),
    ]
}

/// `P(jw; k)`, `dP/dk`, `dP/dw`.
fn p_and_partials(q: &DelayLoop, k: f64, w: f64) -> (Complex64, Complex64, Complex64) {
    let s = Complex64::new(0.0, w);
    let e = (-s * q.tau()).exp();
    let (a, b0, b1) = (q.a().eval_c(s), q.b0().eval_c(s), q.b1().eval_c(s));
    let b = b0 + b1 * k;
    let da = q.a().derivative().eval_c(s);
    let db = q.b0().derivative().eval_c(s) + q.b1().derivative().eval_c(s) * k;
    let dps = da + (db - b * q.tau()) * e;
    (a + b * e, b1 * e, Complex64::new(0.0, 1.0) * dps)
}

/// Newton's method on the two real equations `Re P = Im P = 0` in `(k, w)`.
fn newton_crossing(q: &DelayLoop, mut k: f64, mut w: f64) -> Option<(f64, f64)> {
    for _ in 0..60 {
        let (p, pk, pw) = p_and_partials(q, k, w);
        let det = pk.re * pw.im - pw.re * pk.im;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let dk = (p.re * pw.im - pw.re * p.im) / det;
        let dw = (pk.re * p.im - p.re * pk.im) / det;
        k -= dk;
        w -= dw;
        if !(k.is_finite() && w.is_finite()) || k.abs() > 1e6 {
            return None;
        }
        if dk.abs() <= 1e-15 * k.abs().max(1.0) && dw.abs() <= 1e-15 * w.abs().max(1.0) {
            break;
        }
    }
    let (p, _, _) = p_and_partials(q, k, w);
    let size = q.a().eval_c(Complex64::new(0.0, w)).norm();
    (p.norm() <= 1e-10 * size.max(1.0)).then_some((k, w.abs()))
}

#[test]
fn crossings_are_every_solution_newton_finds_from_a_dense_grid() {
    for (name, q, k_min, k_max) in loops() {
        let sweep = q.gain_sweep(k_min, k_max).unwrap();
        let w_max = sweep.w_max;
        // Starts up to 1.5 w_max: a solution in the gain range above w_max would break the bound.
        let mut found: Vec<(f64, f64)> = Vec::new();
        for i in 1..=800 {
            let w0 = 1.5 * w_max * i as f64 / 800.0;
            for j in 0..=10 {
                let k0 = k_min + (k_max - k_min) * j as f64 / 10.0;
                let Some((k, w)) = newton_crossing(&q, k0, w0) else {
                    continue;
                };
                if !(k > k_min && k < k_max && w > 1e-6) {
                    continue;
                }
                if !found.iter().any(|(fk, fw)| {
                    (fk - k).abs() < 1e-8 * k.abs().max(1.0) && (fw - w).abs() < 1e-8 * w
                }) {
                    found.push((k, w));
                }
            }
        }
        let scan: Vec<(f64, f64)> = sweep
            .crossings
            .iter()
            .filter(|c| c.crossing.w > 0.0)
            .map(|c| (c.crossing.a1, c.crossing.w))
            .collect();
        assert!(!scan.is_empty(), "{name}: no crossing to compare");
        for &(k, w) in &found {
            assert!(
                w <= w_max,
                "{name}: a crossing at w = {w} above the bound {w_max}"
            );
            let best = scan
                .iter()
                .map(|(sk, sw)| {
                    ((sk - k) / k.abs().max(1.0))
                        .abs()
                        .max(((sw - w) / w).abs())
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-9,
                "{name}: Newton's crossing ({k}, {w}) missed by the scan ({best:e})"
            );
        }
        for &(k, w) in &scan {
            let best = found
                .iter()
                .map(|(fk, fw)| {
                    ((fk - k) / k.abs().max(1.0))
                        .abs()
                        .max(((fw - w) / w).abs())
                })
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-9,
                "{name}: the scan's crossing ({k}, {w}) not confirmed ({best:e})"
            );
        }
        assert_eq!(found.len(), scan.len(), "{name}");
        eprintln!(
            "{name}: {} crossings at w > 0, all confirmed by Newton; w_max {w_max}",
            scan.len()
        );
    }
}

/// The diagonal Padé approximant `e^{-x} ~ Q(-x)/Q(x)` of order `n`:
/// `Q(x) = sum_j (2n - j)! n! / ((2n)! j! (n - j)!) x^j`, returned as `Q(s tau)`, `Q(-s tau)`.
fn pade(n: usize, tau: f64) -> (Poly, Poly) {
    let mut c = vec![1.0];
    for j in 0..n {
        let next = c[j] * (n - j) as f64 / (((2 * n - j) * (j + 1)) as f64);
        c.push(next);
    }
    let plus = c
        .iter()
        .enumerate()
        .map(|(j, cj)| cj * tau.powi(j as i32))
        .collect();
    let minus = c
        .iter()
        .enumerate()
        .map(|(j, cj)| cj * (-tau).powi(j as i32))
        .collect();
    (Poly::new(plus), Poly::new(minus))
}

#[test]
fn pade_loops_converge_to_the_exact_crossings() {
    // The Padé loop A Q(s tau) + (B0 + k B1) Q(-s tau) is a polynomial affine in k: its crossings
    // by linear's exact method approach the delayed loop's as the order grows, to 1e-9.
    let plant = Vehicle::max_q().plant().unwrap();
    let p = LoopParams::new(0.4, 2.0, 10.0).unwrap();
    let cases = [
        (
            "first order tau 1",
            DelayLoop::new(
                Poly::new(vec![1.0, 1.0]),
                Poly::default(),
                Poly::constant(1.0),
                1.0,
            )
            .unwrap(),
            6.0,
            [2, 4, 6, 8, 10],
        ),
        (
            "paper tau 0.1",
            DelayLoop::lester(&plant, &p, 0.1).unwrap(),
            40.0,
            [1, 2, 3, 4, 5],
        ),
        (
            "paper tau 0.3",
            DelayLoop::lester(&plant, &p, 0.3).unwrap(),
            20.0,
            [1, 2, 4, 6, 8],
        ),
    ];
    for (name, q, k_max, orders) in cases {
        let sweep = q.gain_sweep(0.0, k_max).unwrap();
        let exact: Vec<(f64, f64)> = sweep
            .crossings
            .iter()
            .map(|c| (c.crossing.a1, c.crossing.w))
            .collect();
        assert!(!exact.is_empty(), "{name}");
        let mut errors = Vec::new();
        for n in orders {
            let (qp, qm) = pade(n, q.tau());
            let p0 = &(q.a() * &qp) + &(q.b0() * &qm);
            let p1 = q.b1() * &qm;
            let (_, crossings) = linear::stable_gain_intervals(&p0, &p1);
            let err = exact
                .iter()
                .map(|&(k, w)| {
                    crossings
                        .iter()
                        .map(|c| {
                            ((c.a1 - k) / k)
                                .abs()
                                .max(((c.w - w) / w.max(1e-300)).abs())
                        })
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0f64, f64::max);
            errors.push(err);
        }
        eprintln!("{name}: Padé orders {orders:?}, largest crossing error {errors:?}");
        for pair in errors.windows(2) {
            assert!(
                pair[1] < pair[0] || pair[1] < 1e-11,
                "{name}: not converging {errors:?}"
            );
        }
        assert!(*errors.last().unwrap() < 1e-9, "{name}: {errors:?}");
        assert!(
            errors[0] > 1e-7,
            "{name}: the lowest order should be visibly off {errors:?}"
        );
    }
}

/// Every root with `Re s > sigma` of `P(s; k)` that Newton finds from a dense grid over the box
/// `[sigma, r] x [0, r]`, `r = max(1, sum_{i<n} (|a_i| + e^{-tau sigma} |b_i|)/|a_n|)` (any
/// root right of `sigma` has `|A(s)| <= e^{-tau sigma}|B(s)|`, impossible beyond `r`), with their
/// conjugates.
fn newton_roots(q: &DelayLoop, k: f64, sigma: f64) -> Vec<Complex64> {
    let b = q.b0() + &q.b1().scale(k);
    let n = q.a().degree().unwrap();
    let grow = (-q.tau() * sigma).exp().max(1.0);
    let sum: f64 = (0..n)
        .map(|i| q.a().coeff(i).abs() + grow * b.coeff(i).abs())
        .sum();
    let r = (sum / q.a().leading().abs()).max(1.0) * 1.01;
    let (da, db) = (q.a().derivative(), b.derivative());
    let f = |s: Complex64| {
        let e = (-s * q.tau()).exp();
        let bv = b.eval_c(s);
        (
            q.a().eval_c(s) + bv * e,
            da.eval_c(s) + (db.eval_c(s) - bv * q.tau()) * e,
        )
    };
    let mut roots: Vec<Complex64> = Vec::new();
    let m = 80;
    for i in 0..=m {
        for j in 0..=m {
            let mut z = Complex64::new(
                sigma + (r - sigma) * i as f64 / m as f64,
                r * j as f64 / m as f64,
            );
            let mut ok = false;
            for _ in 0..80 {
                let (p, dp) = f(z);
                let step = p / dp;
                z -= step;
                if !(z.re.is_finite() && z.im.is_finite()) || z.norm() > 10.0 * r {
                    break;
                }
                if step.norm() <= 1e-14 * z.norm().max(1.0) {
                    ok = true;
                    break;
                }
            }
            if !ok || z.re <= sigma {
                continue;
            }
            let z = if z.im < 0.0 { z.conj() } else { z };
            let z = if z.im.abs() < 1e-9 * z.norm().max(1.0) {
                Complex64::new(z.re, 0.0)
            } else {
                z
            };
            if !roots
                .iter()
                .any(|x| (x - z).norm() < 1e-7 * z.norm().max(1.0))
            {
                roots.push(z);
            }
        }
    }
    let mut all = roots.clone();
    all.extend(roots.iter().filter(|z| z.im != 0.0).map(|z| z.conj()));
    all
}

#[test]
fn right_half_plane_counts_equal_the_roots_newton_finds() {
    let mut counted = 0;
    for (name, q, k_min, k_max) in loops() {
        let sweep = q.gain_sweep(k_min, k_max).unwrap();
        for seg in &sweep.segments {
            for t in [0.3, 0.5, 0.7] {
                let k = seg.lo + t * (seg.hi - seg.lo);
                let z = q.rhp_roots(k).unwrap();
                let found = newton_roots(&q, k, 0.0);
                assert_eq!(z, found.len(), "{name} k {k}: {found:?}");
                assert_eq!(z, seg.rhp_roots, "{name} k {k}");
                counted += 1;
            }
        }
    }
    assert!(counted > 40, "{counted}");
}

#[test]
fn rightmost_roots_are_the_roots_newton_finds_right_of_sigma() {
    for (name, q, k_min, k_max) in loops() {
        for t in [0.2, 0.5, 0.8] {
            let k = k_min + t * (k_max - k_min);
            let sigma = -2.0;
            let r = q.rightmost_roots(k, sigma).unwrap();
            assert_eq!(r.count, r.roots.len(), "{name} k {k}");
            let reference: Vec<Complex64> = newton_roots(&q, k, r.sigma_min);
            assert_eq!(
                r.roots.len(),
                reference.len(),
                "{name} k {k}: {r:?} {reference:?}"
            );
            for root in &r.roots {
                let best = reference
                    .iter()
                    .map(|z| (z - root.s).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(
                    best < 1e-10 * root.s.norm().max(1.0),
                    "{name} k {k}: {root:?}"
                );
                assert!(
                    root.error < 1e-12 * root.s.norm().max(1.0),
                    "{name}: {root:?}"
                );
                assert!(q.eval(k, root.s).norm() < 1e-9 * q.a().eval_c(root.s).norm().max(1.0));
            }
            // Sorted rightmost first, and the unstable ones are the right-half-plane count.
            assert!(r.roots.windows(2).all(|w| w[0].s.re >= w[1].s.re));
            let unstable = r.roots.iter().filter(|z| z.s.re > 0.0).count();
            match q.rhp_roots(k) {
                Ok(z) => assert_eq!(z, unstable, "{name} k {k}"),
                Err(e) => panic!("{name} k {k}: {e}"),
            }
        }
    }
}
