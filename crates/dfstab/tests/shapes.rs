//! Elements of any shape (issue 24 item 5): the table, the polynomial, the three-level relay and
//! the asymmetric saturation with offsets, against closed forms, quadratures written here, the
//! saturation they reproduce, and a fine fixed-step integration of the loop written here.

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::statics::quadrature;
use dfstab::statics::shapes::{Coefficients, Table, MAX_POLYNOMIAL_DEGREE, MAX_TABLE_POINTS};
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::Error;
use std::f64::consts::PI;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

fn sat_table() -> StaticNonlinearity {
    StaticNonlinearity::Table {
        points: Table::new(&[(-2.0, -1.0), (-1.0, -1.0), (1.0, 1.0), (2.0, 1.0)]).unwrap(),
    }
}

const SAT: StaticNonlinearity = StaticNonlinearity::Saturation {
    slope: 1.0,
    breakpoint: 1.0,
};

/// The paper's amplitude grid (`sigma` from 0.05 to 20, log-spaced) as amplitudes.
fn grid() -> Vec<f64> {
    (0..97)
        .map(|i| 0.05 * (400f64).powf(i as f64 / 96.0))
        .collect()
}

#[path = "didf_oracle/mod.rs"]
mod didf_oracle;
use didf_oracle::didf_quadrature;

#[test]
fn table_reproduces_saturation_describing_function() {
    let t = sat_table();
    for a in grid() {
        let n_t = t.describing_function(a).unwrap();
        let n_s = SAT.describing_function(a).unwrap();
        assert!((n_t - n_s).norm() < 1e-12, "A = {a}: {n_t} vs {n_s}");
        let d = t.dual_input(0.0, a).unwrap();
        assert!(d.mean.abs() < 1e-12);
    }
}

#[test]
fn table_reproduces_saturation_limit_cycles_and_simulation() {
    // L = 10 / (s (s + 1) (s + 2)): the saturation's stable cycle near w = sqrt(2).
    let l = tf(&[10.0], &[0.0, 2.0, 3.0, 1.0]);
    let cases: Vec<_> = [SAT, sat_table()]
        .iter()
        .map(|&element| {
            let lp =
                dfstab::feedback::Loop::siso(&l, Element::Static { element }, "k", 1.0).unwrap();
            lp.case(lp.search_box(), false).unwrap()
        })
        .collect();
    let (a, b) = (&cases[0].limit_cycles.cycles, &cases[1].limit_cycles.cycles);
    assert_eq!(a.len(), 1);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x.sigma - y.sigma).abs() < 1e-12 * x.sigma, "{x:?} {y:?}");
        assert!((x.w - y.w).abs() < 1e-12 * x.w);
        assert_eq!(x.stability, y.stability);
    }
    let ss = StateSpace::from_tf(&l).unwrap();
    let runs: Vec<_> = [SAT, sat_table()]
        .iter()
        .map(|&element| {
            let lp = TimeLoop::new(ss.clone(), Element::Static { element }).unwrap();
            simulate(&lp, &[0.3, 0.0, 0.0], 60.0, &TimeSimSettings::default()).unwrap()
        })
        .collect();
    for (x, y) in runs[0].final_state.iter().zip(&runs[1].final_state) {
        assert!((x - y).abs() < 1e-12 * (1.0 + x.abs()), "{x} vs {y}");
    }
    let (ra, rb) = (&runs[0].result, &runs[1].result);
    assert!((ra.amplitude.unwrap() - rb.amplitude.unwrap()).abs() < 1e-12);
    assert!((ra.w.unwrap() - rb.w.unwrap()).abs() < 1e-12);
}

#[test]
fn three_level_relay_against_closed_form_and_quadrature() {
    let (m, d) = (1.5, 0.4);
    let r = StaticNonlinearity::ThreeLevelRelay {
        level: m,
        half_width: d,
        input_offset: 0.0,
        output_offset: 0.0,
    };
    for a in grid() {
        let n = r.describing_function(a).unwrap().re;
        let exact = if a <= d {
            0.0
        } else {
            4.0 * m / (PI * a) * (1.0 - (d / a).powi(2)).sqrt()
        };
        assert!(
            (n - exact).abs() < 1e-13 * (1.0 + exact),
            "A = {a}: {n} vs {exact}"
        );
        let q = quadrature::describing_function(&r, a).unwrap();
        assert!((q.re - exact).abs() < 1e-12 * (1.0 + exact) && q.im.abs() < 1e-12);
    }
}

#[test]
fn cubic_against_closed_form_and_quadrature() {
    // The Van der Pol element y = x^3 (3 A^2 / 4) and a general polynomial with even terms.
    let cubic = StaticNonlinearity::Polynomial {
        coefficients: Coefficients::new(&[0.0, 0.0, 0.0, 1.0]).unwrap(),
        input_offset: 0.0,
        output_offset: 0.0,
    };
    let general = StaticNonlinearity::Polynomial {
        coefficients: Coefficients::new(&[0.3, -1.0, 0.5, 0.25, -0.1, 0.02]).unwrap(),
        input_offset: 0.0,
        output_offset: 0.0,
    };
    for a in grid().into_iter().filter(|a| *a <= 5.0) {
        let n = cubic.describing_function(a).unwrap().re;
        assert!((n - 0.75 * a * a).abs() < 1e-13 * (1.0 + n));
        for p in [cubic, general] {
            let n = p.describing_function(a).unwrap();
            let q = quadrature::describing_function(&p, a).unwrap();
            assert!(
                (n - q).norm() < 1e-12 * (1.0 + n.norm()),
                "A = {a}: {n} vs {q}"
            );
        }
        // y = -x + 0.25 x^3 - ... odd terms: c_k A^(k-1) binom(k, (k-1)/2) / 2^(k-1).
        let odd = -1.0 + 0.25 * 0.75 * a * a + 0.02 * a.powi(4) * 10.0 / 16.0;
        let n = general.describing_function(a).unwrap().re;
        assert!((n - odd).abs() < 1e-12 * (1.0 + odd.abs()));
    }
}

#[test]
fn dual_input_against_quadrature_written_here() {
    let poly = Coefficients::new(&[0.3, -1.0, 0.5, 0.25, -0.1, 0.02]).unwrap();
    let elements = [
        (SAT, vec![-1.0, 1.0]),
        (
            StaticNonlinearity::AsymmetricSaturation {
                slope: 2.0,
                lower: -0.5,
                upper: 1.0,
                input_offset: 0.1,
                output_offset: -0.2,
            },
            vec![-0.35, 0.4],
        ),
        (
            StaticNonlinearity::ThreeLevelRelay {
                level: 1.0,
                half_width: 0.3,
                input_offset: -0.05,
                output_offset: 0.1,
            },
            vec![-0.25, 0.35],
        ),
        (
            StaticNonlinearity::Table {
                points: Table::new(&[(-1.0, -2.0), (0.0, 0.0), (0.5, 0.2), (2.0, 3.0)]).unwrap(),
            },
            vec![0.0, 0.5],
        ),
        (
            StaticNonlinearity::Polynomial {
                coefficients: poly,
                input_offset: 0.2,
                output_offset: 0.1,
            },
            vec![],
        ),
    ];
    for (el, breaks) in &elements {
        let f = |x: f64| el.output(x, 0.0).unwrap();
        for b in [-1.3, -0.4, 0.0, 0.17, 0.9, 2.5] {
            for a in [0.05, 0.3, 1.0, 2.2, 7.0] {
                let d = el.dual_input(b, a).unwrap();
                let (m, g) = didf_quadrature(&f, breaks, b, a);
                let scale = 1.0 + m.abs() + g.abs();
                assert!(
                    (d.mean - m).abs() < 1e-12 * scale && (d.gain - g).abs() < 1e-12 * scale,
                    "{el:?} B = {b}, A = {a}: ({}, {}) vs ({m}, {g})",
                    d.mean,
                    d.gain
                );
            }
        }
    }
}

/// `x' = A x + B u`, `e = -C x`, `u = f(e)` by classical RK4 with a fixed step (written here).
fn rk4(ss: &StateSpace, f: &dyn Fn(f64) -> f64, x0: &[f64], t_end: f64, h: f64) -> Vec<f64> {
    let n = x0.len();
    let rhs = |x: &[f64]| -> Vec<f64> {
        let e: f64 = -(0..n).map(|j| ss.c[j] * x[j]).sum::<f64>();
        let u = f(e);
        (0..n)
            .map(|i| (0..n).map(|j| ss.a[(i, j)] * x[j]).sum::<f64>() + ss.b[i] * u)
            .collect()
    };
    let steps = (t_end / h).round() as usize;
    let mut x = x0.to_vec();
    for _ in 0..steps {
        let k1 = rhs(&x);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = rhs(&x2);
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = rhs(&x3);
        let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
        let k4 = rhs(&x4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// The three-level relay's loop with its jumps located: RK4 with the level frozen over a step,
/// and a step that changes the level cut back (bisection) to the crossing (written here).
fn rk4_relay(
    ss: &StateSpace,
    m: f64,
    d: f64,
    c_in: f64,
    x0: &[f64],
    t_end: f64,
    h: f64,
) -> Vec<f64> {
    let n = x0.len();
    let e_of = |x: &[f64]| -(0..n).map(|j| ss.c[j] * x[j]).sum::<f64>();
    let level = |e: f64| {
        if e + c_in >= d {
            1
        } else if e + c_in <= -d {
            -1
        } else {
            0
        }
    };
    let step = |x: &[f64], u: f64, h: f64| -> Vec<f64> {
        let rhs = |x: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| (0..n).map(|j| ss.a[(i, j)] * x[j]).sum::<f64>() + ss.b[i] * u)
                .collect()
        };
        let k1 = rhs(x);
        let x2: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k1[i]).collect();
        let k2 = rhs(&x2);
        let x3: Vec<f64> = (0..n).map(|i| x[i] + 0.5 * h * k2[i]).collect();
        let k3 = rhs(&x3);
        let x4: Vec<f64> = (0..n).map(|i| x[i] + h * k3[i]).collect();
        let k4 = rhs(&x4);
        (0..n)
            .map(|i| x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    };
    let mut x = x0.to_vec();
    let mut lev = level(e_of(&x));
    let mut t = 0.0;
    while t < t_end - 1e-12 {
        let hh = h.min(t_end - t);
        let y = step(&x, m * f64::from(lev), hh);
        if level(e_of(&y)) == lev {
            x = y;
            t += hh;
            continue;
        }
        let (mut lo, mut hi) = (0.0, hh);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if level(e_of(&step(&x, m * f64::from(lev), mid))) == lev {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        x = step(&x, m * f64::from(lev), hi);
        t += hi;
        lev = level(e_of(&x));
    }
    x
}

#[test]
fn asymmetric_elements_in_time_against_fine_step_integration() {
    // L = 4 / (s (s + 1) (s + 2)): the asymmetric saturation's biased cycle, a table and a cubic
    // with an offset (continuous curves: plain fine-step RK4), and the three-level relay with an
    // input offset (jumps: RK4 with the crossings located).
    let l = tf(&[4.0], &[0.0, 2.0, 3.0, 1.0]);
    let ss = StateSpace::from_tf(&l).unwrap();
    let relay = StaticNonlinearity::ThreeLevelRelay {
        level: 0.5,
        half_width: 0.2,
        input_offset: 0.03,
        output_offset: 0.0,
    };
    let elements = [
        StaticNonlinearity::AsymmetricSaturation {
            slope: 1.0,
            lower: -0.5,
            upper: 1.0,
            input_offset: 0.0,
            output_offset: 0.0,
        },
        relay,
        StaticNonlinearity::Table {
            points: Table::new(&[(-1.0, -0.4), (-0.2, -0.3), (0.3, 0.5), (1.5, 0.7)]).unwrap(),
        },
        StaticNonlinearity::Polynomial {
            coefficients: Coefficients::new(&[0.0, 0.8, 0.1, 0.01]).unwrap(),
            input_offset: 0.05,
            output_offset: 0.0,
        },
    ];
    let x0 = [0.7, -0.2, 0.1];
    let t_end = 20.0;
    for el in elements {
        let lp = TimeLoop::new(ss.clone(), Element::Static { element: el }).unwrap();
        let exact = simulate(
            &lp,
            &x0,
            t_end,
            &TimeSimSettings {
                tolerances: Tolerances::new(1e-12, 1e-12),
                ..TimeSimSettings::default()
            },
        )
        .unwrap();
        let fine = if el == relay {
            rk4_relay(&ss, 0.5, 0.2, 0.03, &x0, t_end, 1e-3)
        } else {
            let f = |x: f64| el.output(x, 0.0).unwrap_or_else(|e| panic!("{el:?}: {e}"));
            rk4(&ss, &f, &x0, t_end, 1e-4)
        };
        for (x, y) in exact.final_state.iter().zip(&fine) {
            assert!((x - y).abs() < 1e-6, "{el:?}: {x} vs {y}");
        }
    }
}

#[test]
fn bad_shapes_are_refused_naming_the_key() {
    let name = |r: Result<StaticNonlinearity, Error>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("{other:?}"),
    };
    let wrap = |t: Result<Table, Error>| t.map(|points| StaticNonlinearity::Table { points });
    assert_eq!(name(wrap(Table::new(&[]))), "points");
    assert_eq!(name(wrap(Table::new(&[(0.0, 1.0)]))), "points");
    assert_eq!(
        name(wrap(Table::new(&[(0.0, 1.0), (1.0, 2.0), (0.5, 3.0)]))),
        "points"
    );
    assert_eq!(
        name(wrap(Table::new(&[(0.0, f64::NAN), (1.0, 2.0)]))),
        "points"
    );
    let many: Vec<(f64, f64)> = (0..=MAX_TABLE_POINTS).map(|i| (i as f64, 0.0)).collect();
    assert_eq!(name(wrap(Table::new(&many))), "points");
    let poly = |c: &[f64]| {
        Coefficients::new(c).map(|coefficients| StaticNonlinearity::Polynomial {
            coefficients,
            input_offset: 0.0,
            output_offset: 0.0,
        })
    };
    assert_eq!(name(poly(&[])), "coefficients");
    assert_eq!(name(poly(&[1.0, f64::INFINITY])), "coefficients");
    assert_eq!(
        name(poly(&[1.0; MAX_POLYNOMIAL_DEGREE + 2])),
        "coefficients"
    );
    let asym = |lower, upper| {
        let e = StaticNonlinearity::AsymmetricSaturation {
            slope: 1.0,
            lower,
            upper,
            input_offset: 0.0,
            output_offset: 0.0,
        };
        e.validate().map(|_| e)
    };
    assert_eq!(name(asym(1.0, 1.0)), "lower");
    assert_eq!(name(asym(2.0, 1.0)), "lower");
    assert_eq!(name(asym(f64::NAN, 1.0)), "lower");
    let three = StaticNonlinearity::ThreeLevelRelay {
        level: 1.0,
        half_width: 0.0,
        input_offset: 0.0,
        output_offset: 0.0,
    };
    assert_eq!(name(three.validate().map(|_| three)), "half_width");
    assert_eq!(name(SAT.with_offsets(f64::NAN, 0.0)), "input_offset");
    assert_eq!(
        name(StaticNonlinearity::Sine.with_offsets(0.0, 0.5)),
        "output_offset"
    );
    // Offsets that are taken: a saturation with offsets is the asymmetric one.
    let shifted = SAT.with_offsets(0.2, -0.1).unwrap();
    for x in [-3.0, -1.1, -0.5, 0.0, 0.7, 0.81, 2.0] {
        let want = (x + 0.2f64).clamp(-1.0, 1.0) - 0.1;
        assert!((shifted.output(x, 0.0).unwrap() - want).abs() < 1e-15);
    }
}
