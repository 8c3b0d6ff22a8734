//! Polynomial properties: roots rebuild the polynomial; `p(jw)` equals Horner in complex arithmetic.

use dfstab::poly::Poly;
use num_complex::Complex64;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn roots_rebuild_the_polynomial(
        re in prop::collection::vec(-5.0f64..5.0, 1..4),
        pairs in prop::collection::vec((-3.0f64..3.0, 0.1f64..3.0), 0..3),
        lead in 0.2f64..5.0,
    ) {
        let mut roots: Vec<Complex64> = re.iter().map(|&r| Complex64::new(r, 0.0)).collect();
        for &(a, b) in &pairs {
            roots.push(Complex64::new(a, b));
            roots.push(Complex64::new(a, -b));
        }
        let p = Poly::from_roots(&roots).scale(lead);
        let found = p.roots();
        prop_assert_eq!(found.len(), roots.len());
        let rebuilt = Poly::from_roots(&found).scale(lead);
        let scale: f64 = p.coeffs().iter().map(|c| c.abs()).fold(0.0, f64::max);
        for i in 0..=p.degree().unwrap() {
            prop_assert!((rebuilt.coeff(i) - p.coeff(i)).abs() <= 1e-8 * scale,
                "coefficient {} : {} vs {}", i, rebuilt.coeff(i), p.coeff(i));
        }
        // every computed root is a root
        for r in &found {
            let v = p.eval_c(*r).norm();
            prop_assert!(v <= 1e-7 * scale * (1.0 + r.norm()).powi(p.degree().unwrap() as i32), "|p(r)| = {}", v);
        }
    }

    #[test]
    fn eval_jw_is_horner(c in prop::collection::vec(-10.0f64..10.0, 1..9), w in 0.0f64..20.0) {
        let p = Poly::new(c);
        let a = p.eval_jw(w);
        let b = p.eval_c(Complex64::new(0.0, w));
        prop_assert!((a - b).norm() <= 1e-12 * (1.0 + b.norm()));
    }

    #[test]
    fn product_evaluates_to_product(a in prop::collection::vec(-3.0f64..3.0, 1..5),
                                    b in prop::collection::vec(-3.0f64..3.0, 1..5), x in -2.0f64..2.0) {
        let (pa, pb) = (Poly::new(a), Poly::new(b));
        let prod = &pa * &pb;
        let expect = pa.eval(x) * pb.eval(x);
        prop_assert!((prod.eval(x) - expect).abs() <= 1e-10 * (1.0 + expect.abs()));
    }
}
