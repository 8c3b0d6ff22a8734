//! The shaped elements (table, polynomial, three-level relay, asymmetric saturation, with their
//! offsets) in the delayed time domain ([`dfstab::time::delayed`]), against independent runs:
//! shapes that equal the saturation against the saturation's run, the polynomial with both
//! offsets against a fixed-step RK4 method of steps written here, and a three-level relay with a
//! vanishing dead band against the relay's closed form.

use nalgebra::{DMatrix, DVector};

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::statics::shapes::{Coefficients, Table};
use dfstab::statics::StaticNonlinearity;
use dfstab::time::history::InitialHistory;
use dfstab::time::orbit::{orbit_from_run, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSample, TimeSimSettings};
use dfstab::time::TimeLoop;

/// The plant `2 / (s^2 + 0.6 s + 1)` in companion form, `e = -y`, with `element` and `tau`.
fn second_order(element: StaticNonlinearity, tau: f64) -> TimeLoop {
    let ss = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.6]),
        DVector::from_vec(vec![0.0, 2.0]),
        DVector::from_vec(vec![1.0, 0.0]),
        0.0,
    )
    .unwrap();
    TimeLoop::new(ss, Element::Static { element })
        .unwrap()
        .with_delay(tau, InitialHistory::Hold)
        .unwrap()
}

fn tight(sample_dt: Option<f64>) -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        sample_dt,
        ..TimeSimSettings::default()
    }
}

/// The samples of `e` on the regular grid (the event samples left out).
fn grid(h: &[TimeSample], dt: f64) -> Vec<(f64, f64)> {
    h.iter()
        .filter(|s| ((s.t / dt).round() * dt - s.t).abs() < 1e-12)
        .map(|s| (s.t, s.e))
        .collect()
}

fn worst(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    assert!(
        a.len() > 10 && a.len() == b.len(),
        "{} vs {}",
        a.len(),
        b.len()
    );
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            assert!((x.0 - y.0).abs() < 1e-9);
            (x.1 - y.1).abs()
        })
        .fold(0.0, f64::max)
}

/// A table and an asymmetric saturation drawn as the unit saturation run as the saturation
/// does with a delay (a gain that gives a limit cycle, so every breakpoint is crossed), and
/// their exact orbits have its period.
#[test]
fn shapes_equal_to_the_saturation_run_as_it_does() {
    let k = 3.0;
    let sat = StaticNonlinearity::Saturation {
        slope: k,
        breakpoint: 1.0,
    };
    let table = StaticNonlinearity::Table {
        points: Table::new(&[(-2.0, -k), (-1.0, -k), (1.0, k), (2.0, k)]).unwrap(),
    };
    let asym = StaticNonlinearity::AsymmetricSaturation {
        slope: k,
        lower: -k,
        upper: k,
        input_offset: 0.0,
        output_offset: 0.0,
    };
    let dt = 0.05;
    let run = |el| {
        let tl = second_order(el, 0.4);
        let r = simulate(&tl, &[0.5, 0.0], 80.0, &tight(Some(dt))).unwrap();
        let o = orbit_from_run(&tl, &r, &OrbitSettings::default()).unwrap();
        (grid(&r.history, dt), o.period)
    };
    let (reference, period) = run(sat);
    for el in [table, asym] {
        let (e, p) = run(el);
        let d = worst(&reference, &e);
        assert!(d < 1e-9, "{el:?}: {d}");
        assert!(
            (p - period).abs() < 1e-9 * period,
            "{el:?}: {p} vs {period}"
        );
    }
}

/// `u = p(e(t - tau))` with `p(x) = (x + 0.1) - 0.3 (x + 0.1)^3 + 0.05` (both offsets) around
/// the second-order plant, integrated here by RK4 with step `h = tau / m` (the delayed input at
/// a stage from the grid, cubic Hermite between grid points, the start held before 0): the
/// driver's run agrees with the RK4 runs to their own error, which falls by about 16 when `h`
/// halves.
#[test]
fn delayed_polynomial_matches_an_rk4_method_of_steps() {
    let (c0, off_in, off_out) = ([0.0, 1.0, 0.0, -0.3], 0.1, 0.05);
    let poly = StaticNonlinearity::Polynomial {
        coefficients: Coefficients::new(&c0).unwrap(),
        input_offset: off_in,
        output_offset: off_out,
    };
    let p = |x: f64| {
        let z = x + off_in;
        z - 0.3 * z * z * z + off_out
    };
    let tau = 0.3;
    let t_end = 12.0;
    let x0 = [0.8, 0.0];
    let dt = 0.1;
    let tl = second_order(poly, tau);
    let r = simulate(&tl, &x0, t_end, &tight(Some(dt))).unwrap();
    let ours = grid(&r.history, dt);
    let rk4 = |m: usize| -> Vec<(f64, f64)> {
        let h = tau / m as f64;
        let steps = (t_end / h).round() as usize;
        let f = |x: [f64; 2], u: f64| [x[1], -x[0] - 0.6 * x[1] + 2.0 * u];
        // e = -x0, e' = -x1 at the grid points.
        let mut es: Vec<(f64, f64)> = vec![(-x0[0], -x0[1])];
        let e_at = |es: &[(f64, f64)], s: f64| -> f64 {
            // e at the time s (in steps from 0, may be fractional or negative).
            if s <= 0.0 {
                return es[0].0;
            }
            let i = s.floor() as usize;
            let th = s - i as f64;
            if th == 0.0 {
                return es[i].0;
            }
            let (a, b) = (es[i], es[i + 1]);
            let (h00, h10, h01, h11) = (
                2.0 * th.powi(3) - 3.0 * th * th + 1.0,
                th.powi(3) - 2.0 * th * th + th,
                -2.0 * th.powi(3) + 3.0 * th * th,
                th.powi(3) - th * th,
            );
            h00 * a.0 + h10 * h * a.1 + h01 * b.0 + h11 * h * b.1
        };
        let mut x = x0;
        for k in 0..steps {
            let base = k as f64 - m as f64;
            let (u0, u1, u2) = (
                p(e_at(&es, base)),
                p(e_at(&es, base + 0.5)),
                p(e_at(&es, base + 1.0)),
            );
            let k1 = f(x, u0);
            let k2 = f([x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]], u1);
            let k3 = f([x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]], u1);
            let k4 = f([x[0] + h * k3[0], x[1] + h * k3[1]], u2);
            for i in 0..2 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            es.push((-x[0], -x[1]));
        }
        let every = (dt / h).round() as usize;
        es.iter()
            .enumerate()
            .filter(|(k, _)| k % every == 0)
            .map(|(k, e)| (k as f64 * h, e.0))
            .collect()
    };
    let (coarse, fine) = (worst(&ours, &rk4(30)), worst(&ours, &rk4(60)));
    assert!(fine < 1e-8, "{coarse} {fine}");
    assert!(
        coarse / fine > 10.0,
        "{coarse} / {fine}: not the RK4's fourth order"
    );
}

/// A three-level relay whose dead band is 1e-10 wide around `e^{-theta s}/(s + 1)` oscillates
/// as the relay: half period `ln(2 e^theta - 1)` (derived in `tests/delay_orbit.rs`) to 1e-8.
#[test]
fn three_level_relay_with_a_vanishing_band_is_the_relay() {
    let theta = 0.5;
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -1.0),
        DVector::from_element(1, 1.0),
        DVector::from_element(1, 1.0),
        0.0,
    )
    .unwrap();
    let tl = TimeLoop::new(
        ss,
        Element::Static {
            element: StaticNonlinearity::ThreeLevelRelay {
                level: 1.0,
                half_width: 1e-10,
                input_offset: 0.0,
                output_offset: 0.0,
            },
        },
    )
    .unwrap()
    .with_delay(theta, InitialHistory::Hold)
    .unwrap();
    let r = simulate(&tl, &[0.1], 40.0, &tight(None)).unwrap();
    let half = (2.0 * theta.exp() - 1.0).ln();
    let period = r.result.period.unwrap();
    assert!(
        (period - 2.0 * half).abs() < 1e-8,
        "{period} vs {}",
        2.0 * half
    );
    let o = orbit_from_run(&tl, &r, &OrbitSettings::default()).unwrap();
    assert!(
        (o.period - 2.0 * half).abs() < 1e-8,
        "{} vs {}",
        o.period,
        2.0 * half
    );
}
