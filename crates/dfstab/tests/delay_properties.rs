//! Properties of the delay's linear numerics on random loops (issue 23): at every crossing in the
//! gain the right-half-plane count, evaluated just before and just after it by the argument
//! principle, changes by exactly the crossing's multiplicity with its direction; every crossing is
//! a root on the axis; the stable intervals are stable inside; the rightmost roots right of the
//! axis are as many as the count; without a delay the scan finds the exact polynomial crossings.

use dfstab::delay::DelayLoop;
use dfstab::linear;
use dfstab::poly::Poly;
use num_complex::Complex64;
use proptest::prelude::*;

/// A monic polynomial from real roots and complex pairs `(re, im)`.
fn from_roots(real: &[f64], pairs: &[(f64, f64)]) -> Poly {
    let mut roots: Vec<Complex64> = real.iter().map(|&r| Complex64::new(r, 0.0)).collect();
    for &(re, im) in pairs {
        roots.push(Complex64::new(re, im));
        roots.push(Complex64::new(re, -im));
    }
    Poly::from_roots(&roots)
}

/// A random retarded loop: `A` of degree 1 to 5 with roots in `[-3, 1] x [0, 3]` (some unstable),
/// `B0`, `B1` of lower degree with coefficients in `[-2, 2]` (`B1` not zero).
fn random_loop() -> impl Strategy<Value = (Poly, Poly, Poly)> {
    (
        prop::collection::vec(-3.0f64..1.0, 0..=3),
        prop::collection::vec((-3.0f64..1.0, 0.2f64..3.0), 0..=1),
    )
        .prop_filter("degree >= 1", |(r, p)| !r.is_empty() || !p.is_empty())
        .prop_flat_map(|(real, pairs)| {
            let a = from_roots(&real, &pairs);
            let n = a.degree().unwrap();
            (
                Just(a),
                prop::collection::vec(-2.0f64..2.0, 0..=n),
                prop::collection::vec(-2.0f64..2.0, 1..=n),
            )
        })
        .prop_map(|(a, b0, b1)| (a, Poly::new(b0), Poly::new(b1)))
        .prop_filter("B1 not zero", |(_, _, b1)| !b1.is_zero())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn the_count_changes_by_the_crossing_multiplicity(
        (a, b0, b1) in random_loop(),
        tau in 0.0f64..2.0,
        k_bound in 1.0f64..20.0,
    ) {
        // A root at the origin for every gain leaves the count undefined (refused by the sweep).
        prop_assume!(a.coeff(0) + b0.coeff(0) != 0.0 || b1.coeff(0) != 0.0);
        let q = DelayLoop::new(a, b0, b1, tau).unwrap();
        let sweep = q.gain_sweep(-k_bound, k_bound).unwrap();
        let ks: Vec<f64> = sweep.crossings.iter().map(|c| c.crossing.a1).collect();
        for (i, c) in sweep.crossings.iter().enumerate() {
            let k = c.crossing.a1;
            // Every crossing is a root of P on the axis.
            let s = Complex64::new(0.0, c.crossing.w);
            let size = q.a().eval_c(s).norm() + q.b0().eval_c(s).norm() + q.b1().eval_c(s).norm() * k_bound;
            prop_assert!(q.eval(k, s).norm() <= 1e-9 * size, "{c:?}");
            // Crossings at the same gain count together (a loop with several roots on the axis
            // at one gain, A = s (s^2 + 0.04) at k = 0, once failed the sweep's own check).
            let same = |g: f64| (g - k).abs() <= 1e-9 * (k.abs() + k_bound);
            let change: i32 = sweep
                .crossings
                .iter()
                .filter(|d| same(d.crossing.a1))
                .map(|d| d.count_change)
                .sum();
            if i > 0 && same(ks[i - 1]) {
                continue;
            }
            // Just either side, nearer than any other crossing and the range's ends.
            let gap = ks
                .iter()
                .filter(|&&g| !same(g))
                .map(|g| (g - k).abs())
                .chain([k + k_bound, k_bound - k])
                .fold(f64::INFINITY, f64::min);
            let d = (1e-7 * k.abs().max(1e-2 * k_bound)).min(0.25 * gap);
            let before = q.rhp_roots(k - d).unwrap() as i32;
            let after = q.rhp_roots(k + d).unwrap() as i32;
            prop_assert_eq!(after - before, change, "at {:?}", c);
            prop_assert_eq!(c.count_change.abs(), if c.crossing.w > 0.0 { 2 } else { 1 });
        }
        // The stable intervals are stable inside.
        for iv in &sweep.stable {
            let hi = iv.hi.unwrap();
            for t in [0.1, 0.5, 0.9] {
                prop_assert_eq!(q.rhp_roots(iv.lo + t * (hi - iv.lo)).unwrap(), 0);
            }
        }
    }

    #[test]
    fn rightmost_roots_right_of_the_axis_are_the_counted_ones(
        (a, b0, b1) in random_loop(),
        tau in 0.0f64..2.0,
        k in -10.0f64..10.0,
    ) {
        let q = DelayLoop::new(a, b0, b1, tau).unwrap();
        // A gain with a root on the axis has no count (refused): nothing to compare.
        let Ok(z) = q.rhp_roots(k) else { return Ok(()) };
        let r = q.rightmost_roots(k, -1.0).unwrap();
        prop_assert_eq!(r.roots.len(), r.count);
        prop_assert_eq!(r.roots.iter().filter(|x| x.s.re > 0.0).count(), z);
        for x in &r.roots {
            prop_assert!(x.s.re >= r.sigma_min);
            prop_assert!(x.error <= 1e-10 * x.s.norm().max(1.0), "{x:?}");
        }
    }

    #[test]
    fn without_delay_the_scan_finds_the_exact_polynomial_crossings(
        (a, b0, b1) in random_loop(),
        k_bound in 1.0f64..20.0,
    ) {
        prop_assume!(a.coeff(0) + b0.coeff(0) != 0.0 || b1.coeff(0) != 0.0);
        let q = DelayLoop::new(a, b0, b1, 0.0).unwrap();
        let sweep = q.gain_sweep(0.0, k_bound).unwrap();
        let (p0, p1) = q.undelayed_parts();
        // Not a crossing at k = 0 (an A with roots on the axis), which either side may place
        // at a gain of 1e-18 or -0.
        let inside = |k: f64| k > 1e-12 * k_bound && k < k_bound;
        let exact: Vec<_> = linear::crossings_affine(&p0, &p1, q.scale())
            .into_iter()
            .filter(|c| inside(c.a1) && c.w.is_finite())
            .collect();
        let scan: Vec<_> = sweep.crossings.iter().filter(|c| inside(c.crossing.a1)).collect();
        prop_assert_eq!(scan.len(), exact.len(), "{:?} {:?}", sweep.crossings, exact);
        for (c, e) in scan.iter().zip(&exact) {
            prop_assert!((c.crossing.a1 - e.a1).abs() <= 1e-9 * e.a1.max(1.0), "{c:?} {e:?}");
            prop_assert!((c.crossing.w - e.w).abs() <= 1e-9 * e.w.max(1.0), "{c:?} {e:?}");
        }
    }
}
