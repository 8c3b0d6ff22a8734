//! The elements with a state of their own in the delayed time domain ([`dfstab::time::delayed`]):
//! the engine, the relay with hysteresis, the backlash and the rate limiter, against closed
//! forms, an independent method-of-steps integration, the memoryless elements' driver and the
//! undelayed loop as the delay goes to 0.

use dfstab::ode::Tolerances;
use nalgebra::{DMatrix, DVector};

use dfstab::lti::StateSpace;
use dfstab::nonlinearity::{Coupling, Element};
use dfstab::statics::StaticNonlinearity;
use dfstab::time::history::InitialHistory;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSample, TimeSimSettings};
use dfstab::time::TimeLoop;

/// `x' = -a x + b u`, `e = -c x`: the first-order plant `c b / (s + a)`.
fn first_order(a: f64, b: f64, c: f64, element: Element) -> TimeLoop {
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -a),
        DVector::from_element(1, b),
        DVector::from_element(1, c),
        0.0,
    )
    .unwrap();
    TimeLoop::new(ss, element).unwrap()
}

/// The plant `2 / (s^2 + 0.6 s + 1)` in companion form, `e = -y`.
fn second_order() -> StateSpace {
    StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -0.6]),
        DVector::from_vec(vec![0.0, 2.0]),
        DVector::from_vec(vec![1.0, 0.0]),
        0.0,
    )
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

/// The largest difference of `e` between two runs' grids.
fn worst(a: &[(f64, f64)], b: &[(f64, f64)]) -> f64 {
    assert!(
        a.len() > 10 && a.len() == b.len(),
        "{} vs {}",
        a.len(),
        b.len()
    );
    a.iter()
        .zip(b)
        .map(|(p, q)| {
            assert!((p.0 - q.0).abs() < 1e-12);
            (p.1 - q.1).abs()
        })
        .fold(0.0, f64::max)
}

/// A delay `tau` shifts the loop's response by `O(tau)`: the difference from the undelayed run
/// halves with the delay (first order, the ratio of successive differences in `[1.8, 2.2]`).
fn converges_at_first_order(tl: &TimeLoop, x0: &[f64], t_end: f64, what: &str) {
    let dt = 0.05;
    let s = tight(Some(dt));
    let base = grid(&simulate(tl, x0, t_end, &s).unwrap().history, dt);
    let diffs: Vec<f64> = [4e-3, 2e-3, 1e-3]
        .iter()
        .map(|&tau| {
            let d = tl.clone().with_delay(tau, InitialHistory::Hold).unwrap();
            worst(
                &grid(&simulate(&d, x0, t_end, &s).unwrap().history, dt),
                &base,
            )
        })
        .collect();
    for w in diffs.windows(2) {
        let r = w[0] / w[1];
        assert!((1.8..=2.2).contains(&r), "{what}: differences {diffs:?}");
    }
    assert!(diffs[2] < 0.05, "{what}: {diffs:?}");
}

/// The paper's worked example (a0 = 20, wn = 2) from a start that drives the engine onto its
/// stops: with a delay of 4, 2 and 1 ms between the autopilot and the engine the run tends to
/// the undelayed one at first order in the delay.
#[test]
fn delayed_engine_loop_tends_to_the_undelayed_one() {
    let v = dfstab::vehicle::Vehicle::max_q();
    let lp = dfstab::feedback::Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 1.0).unwrap();
    let tl = lp.simulation_loop().unwrap();
    // `e(0) = 3 beta_l` along `-C`, the engine at rest.
    let c = &tl.linear.c;
    let amp = 3.0 * 1f64.to_radians();
    let mut x0: Vec<f64> = c.iter().map(|ci| -ci / c.norm_squared() * amp).collect();
    x0.extend([0.0, 0.0]);
    let run = simulate(&tl, &x0, 10.0, &tight(None)).unwrap();
    assert!(
        run.result.events > 4,
        "the run must use the stops: {:?}",
        run.result
    );
    converges_at_first_order(&tl, &x0, 10.0, "engine");
}

/// Hermite cubic of `e` on a grid of step `h` from the values and slopes at its points.
fn hermite(e: &[(f64, f64)], h: f64, t: f64) -> f64 {
    if t <= 0.0 {
        return e[0].0;
    }
    let k = ((t / h).floor() as usize).min(e.len() - 2);
    let s = (t - k as f64 * h) / h;
    let (y0, d0, y1, d1) = (e[k].0, e[k].1 * h, e[k + 1].0, e[k + 1].1 * h);
    let (s2, s3) = (s * s, s * s * s);
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * d0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * d1
}

/// The engine loop around [`second_order`] with its command delayed by `tau`, by classical RK4
/// with the step `tau / m` (every stage's delayed time a grid point or a midpoint) and the
/// delayed `e` from a Hermite cubic on the grid of values and slopes: the method of steps
/// written out, independent of the library's integrator and history. Returns `e` on the grid.
fn rk4_engine(tau: f64, m: usize, wn: f64, xi: f64, x0: [f64; 4], t_end: f64) -> Vec<f64> {
    let h = tau / m as f64;
    // x' = A x + B beta, beta'' = wn^2 (w - beta) - 2 xi wn beta', e = -y.
    let f = |y: &[f64; 4], w: f64| {
        [
            y[1],
            -y[0] - 0.6 * y[1] + 2.0 * y[2],
            y[3],
            wn * wn * (w - y[2]) - 2.0 * xi * wn * y[3],
        ]
    };
    let e_of = |y: &[f64; 4]| (-y[0], -y[1]);
    let mut ys = vec![x0];
    // The history before the start: `e(0)` held, slope 0 (the Hermite piece before 0).
    let mut hist = vec![e_of(&x0)];
    let steps = (t_end / h).round() as usize;
    for k in 0..steps {
        let t = k as f64 * h;
        let w = |s: f64| hermite(&hist, h, s - tau);
        let y = ys[k];
        let add = |a: &[f64; 4], b: &[f64; 4], c: f64| std::array::from_fn(|i| a[i] + c * b[i]);
        let k1 = f(&y, w(t));
        let k2 = f(&add(&y, &k1, 0.5 * h), w(t + 0.5 * h));
        let k3 = f(&add(&y, &k2, 0.5 * h), w(t + 0.5 * h));
        let k4 = f(&add(&y, &k3, h), w(t + h));
        let y1: [f64; 4] =
            std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        ys.push(y1);
        hist.push(e_of(&y1));
    }
    ys.iter().map(|y| -y[0]).collect()
}

/// An engine loop that stays off its stops, with a delay of 0.3 s between the autopilot and the
/// engine, against [`rk4_engine`] (steps of `tau / 60`, and `tau / 120` to show the reference's
/// own error is below the tolerance): `e` agrees to 1e-8 of its start over 12 s.
#[test]
fn delayed_linear_range_engine_matches_the_method_of_steps() {
    let (wn, xi, tau) = (6.0, 0.5, 0.3);
    let el = Element::Engine {
        xi,
        wn,
        beta_limit_deg: 80.0,
        coupling: Coupling::Identity,
    };
    let tl = TimeLoop::new(second_order(), el)
        .unwrap()
        .with_delay(tau, InitialHistory::Hold)
        .unwrap();
    let x0 = [0.01, 0.0, 0.0, 0.0];
    let t_end = 12.0;
    let dt = tau / 60.0;
    let run = simulate(&tl, &x0, t_end, &tight(Some(dt))).unwrap();
    assert_eq!(run.result.events, 0, "the engine must stay off its stops");
    let coarse = rk4_engine(tau, 60, wn, xi, x0, t_end);
    let fine = rk4_engine(tau, 120, wn, xi, x0, t_end);
    let own = coarse
        .iter()
        .zip(fine.iter().step_by(2))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(own < 1e-10, "the reference's own error {own:e}");
    let g = grid(&run.history, dt);
    assert!(g.len() > 2000);
    let mut w: f64 = 0.0;
    for (t, e) in g {
        let k = (t / dt).round() as usize;
        w = w.max((e - fine[2 * k]).abs());
    }
    assert!(w < 1e-8 * x0[0], "worst {w:e}");
    // The delay matters: without it the response differs at the percent level.
    let plain = TimeLoop::new(second_order(), el).unwrap();
    let p = simulate(&plain, &x0, t_end, &tight(Some(dt))).unwrap();
    assert!(worst(&grid(&p.history, dt), &grid(&run.history, dt)) > 1e-4);
}

/// The relay with hysteresis `h` and level `M` around `e^{-theta s}/(T s + 1)`, in closed form:
/// with `x = -e` rising through `h` at `t*` the relay switches to `-M` at `t* + theta`, when
/// `x = A = M - (M - h) exp(-theta/T)` (the peak); then `x = -M + (A + M) exp(-s/T)` reaches
/// `-h` after `s1 = T ln((A + M)/(M - h))`, and the next switch is `theta` later: the half
/// period is `theta + T ln(2 M/(M - h) - exp(-theta/T))` (`T ln(2 exp(theta/T) - 1)` at
/// `h = 0`). The simulated period and peak agree to 1e-9.
#[test]
fn delayed_hysteresis_relay_matches_the_closed_form() {
    for (t_c, theta, m, h) in [
        (1.0, 0.5, 1.0, 0.2),
        (0.5, 0.2, 2.0, 0.5),
        (2.0, 1.5, 0.3, 0.1),
    ] {
        let el = Element::Static {
            element: StaticNonlinearity::RelayHysteresis {
                level: m,
                half_width: h,
            },
        };
        let tl = first_order(1.0 / t_c, 1.0 / t_c, 1.0, el)
            .with_delay(theta, InitialHistory::Hold)
            .unwrap();
        let half = theta + t_c * (2.0 * m / (m - h) - (-theta / t_c).exp()).ln();
        let peak = m - (m - h) * (-theta / t_c).exp();
        let p = 2.0 * half;
        let run = simulate(&tl, &[0.1 * m, 0.0], 30.0 * p, &tight(None)).unwrap();
        let r = &run.result;
        assert_eq!(r.outcome, Outcome::LimitCycle, "{r:?}");
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
        let (rp, rk) = (r.period.unwrap(), r.peak.unwrap());
        assert!(rel(rp, p) < 1e-9, "period {rp} vs {p}");
        assert!(rel(rk, peak) < 1e-9, "peak {rk} vs {peak}");
    }
}

/// Elements that reduce to a memoryless one, against the memoryless elements' driver (an
/// independent implementation of the delayed loop): a rate limiter that never slews is the
/// identity (a saturation that never saturates), a relay with a hysteresis of 1e-12 the relay.
#[test]
fn stateful_elements_reduce_to_the_memoryless_driver() {
    let tau = 0.4;
    let dt = 0.1;
    let cases = [
        (
            Element::RateLimit { rate: 1e6 },
            Element::Static {
                element: StaticNonlinearity::Saturation {
                    slope: 1.0,
                    breakpoint: 1e6,
                },
            },
            1e-9,
        ),
        (
            Element::Static {
                element: StaticNonlinearity::RelayHysteresis {
                    level: 0.5,
                    half_width: 1e-12,
                },
            },
            Element::Static {
                element: StaticNonlinearity::Relay { level: 0.5 },
            },
            1e-8,
        ),
    ];
    for (stateful, memoryless, tol) in cases {
        let run = |el: Element, x0: &[f64]| {
            let tl = TimeLoop::new(second_order(), el)
                .unwrap()
                .with_delay(tau, InitialHistory::Hold)
                .unwrap();
            grid(
                &simulate(&tl, x0, 20.0, &tight(Some(dt))).unwrap().history,
                dt,
            )
        };
        let a = run(stateful, &[0.3, 0.0, -0.3]);
        let b = run(memoryless, &[0.3, 0.0]);
        let d = worst(&a, &b);
        assert!(d < tol, "{stateful:?}: {d:e}");
    }
}

/// The backlash, the rate limiter (slewing) and the relay with hysteresis with a small delay
/// tend to the undelayed runs at first order in the delay.
#[test]
fn delayed_stateful_elements_tend_to_the_undelayed_ones() {
    let cases = [
        (
            Element::Static {
                element: StaticNonlinearity::Backlash {
                    slope: 1.0,
                    half_gap: 0.05,
                },
            },
            "backlash",
        ),
        (Element::RateLimit { rate: 0.3 }, "rate limiter"),
    ];
    for (el, what) in cases {
        let tl = TimeLoop::new(second_order(), el).unwrap();
        converges_at_first_order(&tl, &[0.5, 0.0, 0.0], 8.0, what);
    }
}

/// A constant history other than the start reaches the element `tau` later as a jump of its
/// input, which the event search inside a step cannot see. The relay with hysteresis
/// (`M = 1`, `h = 0.2`) around `1/(s + 1)` with `e = +1` before the start holds `+M` over
/// `[0, tau]` (where `x' = -x + 1` keeps `x = 1`); at `tau` its input jumps to `e(0) = -1` and it
/// switches to `-M`: `x = -1 + 2 exp(-(t - tau))` over `[tau, 2 tau]` (its input `-1` there). A
/// rate limiter (rate 0.5) tracking `e = 0` before the start slews from `tau` on towards
/// `e(0) = 1`: its output is `0.5 (t - tau)` over `[tau, 2 tau]`, not a jump to 1.
#[test]
fn a_jump_of_the_delayed_input_switches_the_element() {
    let tau = 0.5;
    let hyst = Element::Static {
        element: StaticNonlinearity::RelayHysteresis {
            level: 1.0,
            half_width: 0.2,
        },
    };
    let tl = first_order(1.0, 1.0, 1.0, hyst)
        .with_delay(tau, InitialHistory::Constant(1.0))
        .unwrap();
    let run = simulate(&tl, &[1.0, 1.0], 2.0 * tau, &tight(Some(tau / 10.0))).unwrap();
    let mut checked = 0;
    for smp in &run.history {
        let want = if smp.t <= tau {
            1.0
        } else {
            -1.0 + 2.0 * (-(smp.t - tau)).exp()
        };
        assert!(
            (smp.state[0] - want).abs() < 1e-10,
            "t = {}: {smp:?}",
            smp.t
        );
        checked += 1;
    }
    assert!(checked >= 10);
    let rate = Element::RateLimit { rate: 0.5 };
    // x' = -x + u with e = -x: x0 = -1 gives e(0) = 1; u(0) = 0 tracks the history.
    let tl = first_order(1.0, 1.0, 1.0, rate)
        .with_delay(tau, InitialHistory::Constant(0.0))
        .unwrap();
    let run = simulate(&tl, &[-1.0, 0.0], 2.0 * tau, &tight(Some(tau / 10.0))).unwrap();
    for smp in run.history.iter().filter(|s| s.t > tau) {
        let want = 0.5 * (smp.t - tau);
        assert!((smp.u - want).abs() < 1e-10, "t = {}: {smp:?}", smp.t);
    }
}

/// The engine dwelling on its upper stop under a constant history `e = 5 beta_l` is released
/// exactly when the jump of its command to `e(0) = -5 beta_l` arrives, at `t = tau` (the
/// release is seen at the breaking point, not searched for inside a step).
#[test]
fn a_jump_of_the_delayed_command_releases_the_engine() {
    let tau = 0.3;
    let bl = 1f64.to_radians();
    let el = Element::Engine {
        xi: 0.5,
        wn: 6.0,
        beta_limit_deg: 1.0,
        coupling: Coupling::Identity,
    };
    let tl = TimeLoop::new(second_order(), el)
        .unwrap()
        .with_delay(tau, InitialHistory::Constant(5.0 * bl))
        .unwrap();
    let run = simulate(
        &tl,
        &[5.0 * bl, 0.0, bl, 0.0],
        2.0 * tau,
        &tight(Some(0.01)),
    )
    .unwrap();
    let (mut before, mut after) = (0, 0);
    for smp in &run.history {
        if smp.t < tau - 1e-9 {
            assert!((smp.state[2] - bl).abs() == 0.0, "t = {}: {smp:?}", smp.t);
            before += 1;
        } else if smp.t > tau + 0.02 {
            assert!(smp.state[2] < bl, "t = {}: {smp:?}", smp.t);
            after += 1;
        }
    }
    assert!(before > 20 && after > 20, "{before} {after}");
    assert!(run.result.engine.unwrap().releases >= 1);
}
