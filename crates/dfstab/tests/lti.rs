//! State space <-> transfer function: the controller-Hessenberg route of
//! `StateSpace::transfer_function` against the transfer function it came from, against direct
//! evaluation `C (sI - A)^-1 B + D` (an LU solve per point, the slow oracle), and the block
//! operations (series, static feedback) against the algebra of their transfer functions.

use dfstab::lti::{eigenvalues, StateSpace};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;
use proptest::prelude::*;

fn c(re: f64, im: f64) -> Complex64 {
    Complex64::new(re, im)
}

/// Largest coefficient difference relative to the largest coefficient of `b`, after making both
/// denominators monic.
fn tf_distance(a: &Tf, b: &Tf) -> f64 {
    let (la, lb) = (a.den.leading(), b.den.leading());
    let scale = |p: &Poly| p.coeffs().iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let diff = |p: &Poly, q: &Poly, sp: f64, sq: f64| {
        let n = p.coeffs().len().max(q.coeffs().len());
        let d = (0..n)
            .map(|i| (p.coeff(i) / sp - q.coeff(i) / sq).abs())
            .fold(0.0f64, f64::max);
        d / (scale(q) / sq.abs()).max(f64::MIN_POSITIVE)
    };
    diff(&a.num, &b.num, la, lb).max(diff(&a.den, &b.den, la, lb))
}

fn sample_tfs() -> Vec<Tf> {
    let r = |re, im| c(re, im);
    let from = |zeros: &[Complex64], poles: &[Complex64], k: f64| {
        Tf::new(
            Poly::from_roots(zeros).scale(k),
            Poly::from_roots(poles).scale(2.5),
        )
        .unwrap()
    };
    vec![
        from(&[r(-1.0, 0.0)], &[r(-2.0, 0.0), r(-3.0, 0.0)], 1.0),
        // lightly damped pairs spanning a decade and a half, a zero at the origin
        from(
            &[r(0.0, 0.0), r(-0.5, 0.0), r(-0.1, 7.0), r(-0.1, -7.0)],
            &[
                r(-0.08, 8.0),
                r(-0.08, -8.0),
                r(-0.095, 19.0),
                r(-0.095, -19.0),
                r(-0.2, 0.0),
                r(0.4, 0.0),
            ],
            3.0,
        ),
        // biproper (D != 0), repeated pole
        from(
            &[r(-1.0, 2.0), r(-1.0, -2.0), r(-4.0, 0.0)],
            &[r(-2.0, 0.0), r(-2.0, 0.0), r(-2.0, 0.0)],
            0.7,
        ),
        // unstable, with the paper's plant
        dfstab::vehicle::Vehicle::max_q().plant().unwrap(),
    ]
}

#[test]
fn tf_to_ss_to_tf_roundtrip_is_exact_to_1e12() {
    let mut worst = 0.0f64;
    for tf in sample_tfs() {
        let ss = StateSpace::from_tf(&tf).unwrap();
        let back = ss.transfer_function();
        assert_eq!(back.den.degree(), tf.den.degree());
        let d = tf_distance(&back, &tf);
        worst = worst.max(d);
        assert!(d < 1e-12, "{tf:?}: relative coefficient error {d:e}");
    }
    println!("roundtrip: worst relative coefficient error {worst:e}");
}

#[test]
fn eval_c_matches_the_transfer_function() {
    let pts = [
        c(0.3, 0.0),
        c(0.0, 1.0),
        c(-0.7, 5.0),
        c(2.0, -13.0),
        c(0.01, 40.0),
    ];
    let mut worst = 0.0f64;
    for tf in sample_tfs() {
        let ss = StateSpace::from_tf(&tf).unwrap();
        for s in pts {
            let a = ss.eval_c(s).unwrap();
            let b = tf.eval_c(s);
            let e = (a - b).norm() / b.norm();
            worst = worst.max(e);
            assert!(e < 1e-11, "{tf:?} at {s}: {a} vs {b}");
        }
    }
    println!("eval_c vs Tf: worst relative error {worst:e}");
}

/// A dense, non-canonical system: its transfer function from the Hessenberg route equals the LU
/// evaluation of `C (sI - A)^-1 B + D`, and its poles are the eigenvalues of `A`.
#[test]
fn transfer_function_of_a_dense_system_matches_direct_evaluation() {
    let n = 9;
    // A deterministic, well-spread matrix (no special structure).
    let a = DMatrix::from_fn(n, n, |i, j| {
        let x = ((i * 7 + j * 13 + 3) % 17) as f64 / 17.0 - 0.5;
        if i == j {
            x - 1.5 * (i as f64 + 1.0)
        } else {
            3.0 * x
        }
    });
    let b = DVector::from_fn(n, |i, _| ((i * 5 + 1) % 7) as f64 - 3.0);
    let cv = DVector::from_fn(n, |i, _| ((i * 3 + 2) % 5) as f64 * 0.4 - 0.8);
    let ss = StateSpace::new(a, b, cv, 0.25).unwrap();
    let tf = ss.transfer_function();
    let mut worst = 0.0f64;
    for s in [
        c(0.0, 0.5),
        c(1.0, 3.0),
        c(-2.0, 10.0),
        c(0.5, -30.0),
        c(4.0, 0.0),
    ] {
        let x = ss.eval_c(s).unwrap();
        let y = tf.eval_c(s);
        let e = (x - y).norm() / x.norm();
        worst = worst.max(e);
        assert!(e < 1e-11, "at {s}: {x} vs {y}");
    }
    // Poles: the eigenvalues are roots of the computed denominator.
    for p in ss.poles().unwrap() {
        let v = tf.den.eval_c(p).norm();
        let scale: f64 = tf
            .den
            .coeffs()
            .iter()
            .enumerate()
            .map(|(k, x)| x.abs() * p.norm().powi(k as i32))
            .sum();
        assert!(v <= 1e-12 * scale, "pole {p}: |den| = {v:e} of {scale:e}");
    }
    println!("dense 9x9: worst relative error {worst:e}");
}

#[test]
fn series_is_the_product_and_feedback_is_g_over_1_plus_kg() {
    let tfs = sample_tfs();
    let (g1, g2) = (&tfs[1], &tfs[2]);
    let s1 = StateSpace::from_tf(g1).unwrap();
    let s2 = StateSpace::from_tf(g2).unwrap();
    let ser = s1.series(&s2);
    assert_eq!(ser.order(), s1.order() + s2.order());
    let k = 0.8;
    let fb = s2.closed_loop_with_gain(k).unwrap();
    for s in [c(0.0, 0.7), c(-0.3, 4.0), c(1.0, 20.0)] {
        let want = g1.eval_c(s) * g2.eval_c(s);
        let got = ser.eval_c(s).unwrap();
        assert!((got - want).norm() <= 1e-11 * want.norm(), "series at {s}");
        let g = g2.eval_c(s);
        let want = g / (1.0 + g * k);
        let got = fb.eval_c(s).unwrap();
        assert!(
            (got - want).norm() <= 1e-11 * want.norm(),
            "feedback at {s}"
        );
    }
    // The series transfer function through the Hessenberg route, too.
    let prod = g1.mul(g2);
    let d = tf_distance(&ser.transfer_function(), &prod);
    assert!(d < 1e-10, "series transfer function: {d:e}");
    // Ill-posed feedback is an error, not a panic: D = 0.7/2.5 = 0.28, k = -1/D.
    assert!(s2.closed_loop_with_gain(-1.0 / s2.d).is_err());
}

#[test]
fn eigenvalues_of_an_empty_matrix_and_a_gain() {
    assert!(eigenvalues(&DMatrix::zeros(0, 0)).unwrap().is_empty());
    let ss =
        StateSpace::from_tf(&Tf::new(Poly::constant(2.0), Poly::constant(4.0)).unwrap()).unwrap();
    assert_eq!(ss.order(), 0);
    let tf = ss.transfer_function();
    assert!((tf.eval_c(c(0.0, 1.0)) - 0.5).norm() < 1e-15);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Random stable and unstable systems of order 1..8 with a random proper numerator.
    #[test]
    fn roundtrip_of_random_transfer_functions(
        poles in prop::collection::vec((-5.0f64..1.0, 0.0f64..20.0), 1..5),
        num in prop::collection::vec(-3.0f64..3.0, 1..4),
    ) {
        let mut roots = Vec::new();
        for (re, im) in poles {
            if im < 2.0 { roots.push(c(re, 0.0)); } else { roots.push(c(re, im)); roots.push(c(re, -im)); }
        }
        let den = Poly::from_roots(&roots);
        let n = den.degree().unwrap();
        let num = Poly::new(num.into_iter().take(n + 1).collect());
        prop_assume!(!num.is_zero());
        let tf = Tf::new(num, den).unwrap();
        let back = StateSpace::from_tf(&tf).unwrap().transfer_function();
        let d = tf_distance(&back, &tf);
        prop_assert!(d < 1e-12, "relative coefficient error {:e}", d);
    }
}
