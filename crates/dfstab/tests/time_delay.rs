//! The loop with a delay in the time domain ([`dfstab::time::delayed`]) against closed forms:
//! the relay oscillation of a delayed first-order plant, and a delayed first-order linear loop
//! solved by the method of steps in closed form; a zero delay leaves every run bit for bit.

use dfstab::ode::Tolerances;
use std::f64::consts::PI;

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::statics::StaticNonlinearity;
use dfstab::time::history::InitialHistory;
use dfstab::time::input::Disturbance;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, simulate_disturbed, TimeSimSettings};
use dfstab::time::TimeLoop;

/// `x' = -a x + b u`, `e = -c x`: the first-order plant `c b / (s + a)`.
fn first_order(a: f64, b: f64, c: f64, element: StaticNonlinearity) -> TimeLoop {
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -a),
        DVector::from_element(1, b),
        DVector::from_element(1, c),
        0.0,
    )
    .unwrap();
    TimeLoop::new(ss, Element::Static { element }).unwrap()
}

fn tight() -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    }
}

/// The relay `u = M sign e(t - theta)` around `1/(T s + 1)`.
///
/// The closed form (Tsypkin): let `x = -e` cross 0 rising at `t*`; the relay switches to `-M`
/// at `t* + theta`, when `x = X = M (1 - exp(-theta/T))` (it has risen from 0 towards `M` for
/// `theta`): that is the peak. Then `x = -M + (X + M) exp(-s/T)` crosses 0 at
/// `s1 = T ln((X + M)/M) = T ln(2 - exp(-theta/T))`, and the next switch is `theta` later: the
/// half period is `s1 + theta = T ln(2 exp(theta/T) - 1)`. The fundamental of the half-wave
/// antisymmetric `x` is `(4/P) int_0^{P/2} x(s) exp(-j w s) ds` with `w = 2 pi / P`, `w P/2 = pi`:
/// `(4/P) (-2 M/(j w) + (X + M) (1 + exp(-P/(2T))) / (1/T + j w))`.
#[test]
fn relay_with_a_delayed_first_order_plant_matches_the_closed_form() {
    for (t_c, theta, m) in [(1.0, 0.5, 1.0), (0.5, 0.2, 2.0), (2.0, 1.5, 0.3)] {
        let tl = first_order(
            1.0 / t_c,
            1.0 / t_c,
            1.0,
            StaticNonlinearity::Relay { level: m },
        )
        .with_delay(theta, InitialHistory::Hold)
        .unwrap();
        let half = t_c * (2.0 * (theta / t_c).exp() - 1.0).ln();
        let peak = m * (1.0 - (-theta / t_c).exp());
        let p = 2.0 * half;
        let w = 2.0 * PI / p;
        let j = Complex64::new(0.0, 1.0);
        let c1 = (4.0 / p)
            * (-2.0 * m / (j * w) + (peak + m) * (1.0 + (-half / t_c).exp()) / (1.0 / t_c + j * w));
        let run = simulate(&tl, &[0.1 * m], 30.0 * p, &tight()).unwrap();
        let r = &run.result;
        assert_eq!(r.outcome, Outcome::LimitCycle, "{r:?}");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        assert!(
            rel(r.period.unwrap(), p) < 1e-9,
            "{} vs {p}",
            r.period.unwrap()
        );
        assert!(
            rel(r.peak.unwrap(), peak) < 1e-9,
            "{} vs {peak}",
            r.peak.unwrap()
        );
        assert!(
            rel(r.amplitude.unwrap(), c1.norm()) < 1e-9,
            "{} vs {}",
            r.amplitude.unwrap(),
            c1.norm()
        );
        // Two switches a period.
        assert!((r.events_per_period.unwrap() - 2.0).abs() < 1e-9);
        // Without the delay the relay around a first-order plant slides on `e = 0`.
        let undelayed = first_order(
            1.0 / t_c,
            1.0 / t_c,
            1.0,
            StaticNonlinearity::Relay { level: m },
        );
        assert!(simulate(&undelayed, &[0.1 * m], 10.0, &tight()).is_err());
    }
}

/// `x' = -a x + b u`, `u = k e(t - tau)`, `e = -c x`, `x(t) = x0` for `t <= 0`, on the
/// intervals `[j tau, (j + 1) tau]`: `x_j(s) = P_j(s) + Q_j(s) exp(-a s)` (local time `s`), the
/// polynomials found from `x_{j-1}` exactly (the method of steps in closed form).
struct Steps {
    a: f64,
    tau: f64,
    /// `(P_j, Q_j)`, coefficients from the constant term up.
    pieces: Vec<(Vec<f64>, Vec<f64>)>,
}

fn poly(c: &[f64], s: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &v| acc * s + v)
}

impl Steps {
    fn new(a: f64, gain: f64, tau: f64, x0: f64, intervals: usize) -> Self {
        // gain = k b c: x' = -a x - gain x(t - tau).
        let mut prev: (Vec<f64>, Vec<f64>) = (vec![x0], vec![0.0]);
        let mut start = x0;
        let mut pieces = Vec::new();
        for _ in 0..intervals {
            // R' + a R = -gain P_prev (a polynomial R of the same degree, from the top).
            let g: Vec<f64> = prev.0.iter().map(|v| -gain * v).collect();
            let mut r = vec![0.0; g.len()];
            for m in (0..g.len()).rev() {
                let next = if m + 1 < g.len() {
                    (m + 1) as f64 * r[m + 1]
                } else {
                    0.0
                };
                r[m] = (g[m] - next) / a;
            }
            // S' = -gain Q_prev, S(0) = 0.
            let mut q = vec![0.0; prev.1.len() + 1];
            for (m, v) in prev.1.iter().enumerate() {
                q[m + 1] = -gain * v / (m + 1) as f64;
            }
            q[0] = start - r[0];
            let piece = (r, q);
            start = poly(&piece.0, tau) + poly(&piece.1, tau) * (-a * tau).exp();
            pieces.push(piece.clone());
            prev = piece;
        }
        Self { a, tau, pieces }
    }

    fn x(&self, t: f64) -> f64 {
        let j = ((t / self.tau).floor() as usize).min(self.pieces.len() - 1);
        let s = t - j as f64 * self.tau;
        let (p, q) = &self.pieces[j];
        poly(p, s) + poly(q, s) * (-self.a * s).exp()
    }
}

/// A saturation that stays in its linear range around a delayed first-order plant, against the
/// method of steps in closed form on `[0, 3 tau]` (and beyond, to `6 tau`), to 1e-9.
#[test]
fn delayed_linear_range_saturation_matches_the_method_of_steps() {
    for (a, b, c, k, tau) in [
        (1.0, 1.0, 1.0, 0.8, 0.7),
        (2.0, 0.5, 3.0, 2.5, 0.3),
        (0.5, 1.0, 1.0, 4.0, 1.1),
    ] {
        let x0 = 0.1;
        let sat = StaticNonlinearity::Saturation {
            slope: k,
            breakpoint: 100.0,
        };
        let tl = first_order(a, b, c, sat)
            .with_delay(tau, InitialHistory::Hold)
            .unwrap();
        let refr = Steps::new(a, k * b * c, tau, x0, 6);
        let s = TimeSimSettings {
            sample_dt: Some(tau / 16.0),
            ..tight()
        };
        let run = simulate(&tl, &[x0], 6.0 * tau, &s).unwrap();
        let mut worst: f64 = 0.0;
        for smp in &run.history {
            let d = (smp.state[0] - refr.x(smp.t)).abs();
            worst = worst.max(d);
            // e is the element's undelayed input.
            assert!((smp.e + c * smp.state[0]).abs() < 1e-15);
        }
        assert!(run.history.len() > 90);
        assert!(worst < 1e-9 * x0, "a = {a}, tau = {tau}: worst {worst:e}");
    }
}

/// A constant history other than the start: `e(t) = h` for `t < 0` drives the loop with `k h`
/// over `[0, tau]`: `x(t) = x0 e^{-a t} + (b k h / a)(1 - e^{-a t})` there.
#[test]
fn a_constant_history_drives_the_first_interval() {
    let (a, b, c, k, tau, x0, h) = (1.0, 1.0, 1.0, 0.8, 0.7, 0.1, -0.3);
    let sat = StaticNonlinearity::Saturation {
        slope: k,
        breakpoint: 100.0,
    };
    let tl = first_order(a, b, c, sat)
        .with_delay(tau, InitialHistory::Constant(h))
        .unwrap();
    let s = TimeSimSettings {
        sample_dt: Some(tau / 10.0),
        ..tight()
    };
    let run = simulate(&tl, &[x0], tau, &s).unwrap();
    for smp in &run.history {
        let t = smp.t;
        let x = x0 * (-a * t).exp() + b * k * h / a * (1.0 - (-a * t).exp());
        assert!((smp.state[0] - x).abs() < 1e-12, "t = {t}");
    }
}

/// A zero delay is no delay: the loop is unchanged and every run is bit for bit the same, with
/// and without a disturbance.
#[test]
fn zero_delay_runs_are_bit_identical() {
    let tf = dfstab::tf::Tf::new(
        dfstab::poly::Poly::new(vec![10.0]),
        dfstab::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0]),
    )
    .unwrap();
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    };
    let tl = TimeLoop::new(
        StateSpace::from_tf(&tf).unwrap(),
        Element::Static { element: sat },
    )
    .unwrap();
    let tl0 = tl.clone().with_delay(0.0, InitialHistory::Hold).unwrap();
    assert_eq!(tl0, tl);
    let s = TimeSimSettings {
        sample_dt: Some(0.5),
        ..TimeSimSettings::default()
    };
    let d = Disturbance::ReferenceStep { value: 0.2 };
    let a = simulate_disturbed(&tl, &[0.1, 0.0, 0.0], &d, 100.0, &s).unwrap();
    let b = simulate_disturbed(&tl0, &[0.1, 0.0, 0.0], &d, 100.0, &s).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    // Through the loop: a loop without a delay simulates as before.
    let l = dfstab::feedback::Loop::lester(
        &dfstab::vehicle::Vehicle::max_q(),
        20.0,
        35.0,
        0.4,
        2.0,
        45.0,
    )
    .unwrap();
    assert_eq!(l.simulation_loop().unwrap(), l.time_loop().unwrap());
}

/// Bad delays and histories are refused with one line naming them.
#[test]
fn bad_delays_say_so() {
    let relay = first_order(1.0, 1.0, 1.0, StaticNonlinearity::Relay { level: 1.0 });
    for tau in [-0.1, f64::NAN, f64::INFINITY] {
        let e = relay
            .clone()
            .with_delay(tau, InitialHistory::Hold)
            .unwrap_err();
        assert!(e.to_string().contains("delay"), "{e}");
    }
    let e = relay
        .clone()
        .with_delay(0.1, InitialHistory::Constant(f64::NAN))
        .unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
}
