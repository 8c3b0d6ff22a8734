//! A user-given initial history of a delayed loop ([`dfstab::initial_history`]) against
//! independent references: a fixed-step method-of-steps RK4 written here (the history
//! interpolated the same way, piecewise linearly), the closed-form first interval of a linear
//! loop, a constant given as samples (bit for bit the constant's run), and the rate limiter's
//! driver against the memoryless one.

use nalgebra::{DMatrix, DVector};

use dfstab::initial_history::{HistorySamples, InitialHistory};
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::statics::StaticNonlinearity;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;

/// The paper's worked example (a0 20, a1 35, xi 0.4, wn 2, stops at 45 deg).
fn worked_example() -> dfstab::feedback::Loop {
    dfstab::feedback::Loop::lester(
        &dfstab::vehicle::Vehicle::max_q(),
        20.0,
        35.0,
        0.4,
        2.0,
        45.0,
    )
    .unwrap()
}

fn samples(t: &[f64], v: &[f64]) -> InitialHistory {
    InitialHistory::Samples(HistorySamples::new(t.to_vec(), v.to_vec()).unwrap())
}

fn tight(sample_dt: f64) -> TimeSimSettings {
    TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        sample_dt: Some(sample_dt),
        ..TimeSimSettings::default()
    }
}

/// `x' = A x + B u`, `e = -C x`, with `A = [[0, 1], [-1, -2 zeta]]`, `B = [0, 1]`, `C = [c, 0]`.
fn second_order(zeta: f64, c: f64, element: StaticNonlinearity) -> TimeLoop {
    let ss = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, -2.0 * zeta]),
        DVector::from_vec(vec![0.0, 1.0]),
        DVector::from_vec(vec![c, 0.0]),
        0.0,
    )
    .unwrap();
    TimeLoop::new(ss, Element::Static { element }).unwrap()
}

/// The piecewise-linear interpolant of `(t, v)` at `s` (end values held outside), written
/// again here: the reference's own reading of the samples.
fn pwl(t: &[f64], v: &[f64], s: f64) -> f64 {
    if s <= t[0] {
        return v[0];
    }
    for i in 0..t.len() - 1 {
        if s <= t[i + 1] {
            return v[i] + (v[i + 1] - v[i]) * (s - t[i]) / (t[i + 1] - t[i]);
        }
    }
    v[t.len() - 1]
}

/// A fixed-step RK4 of the delayed loop `x' = A x + B f(w)`, `w(t) = e(t - tau)`, `e = -C x`,
/// with `e(t)` for `t < 0` the samples `(ht, hv)` (interpolated linearly), by the method of
/// steps on the grid `t_k = k h`, `tau = m h`: the delayed input at a stage is the history, or
/// the grid value of `e`, or at a step's midpoint the cubic Hermite interpolant of `e` and `e'`
/// at the step's ends (error `h^4 max|e''''| / 384`). The history's kinks, its jump at `t = 0`
/// and (for the saturation) its crossings of the breakpoints must lie on the grid, so every
/// step's right-hand side is smooth and RK4 keeps its fourth order. Returns `(x_k, e_k)`.
#[allow(clippy::too_many_arguments)]
fn rk4_reference(
    zeta: f64,
    c: f64,
    f: impl Fn(f64) -> f64,
    (ht, hv): (&[f64], &[f64]),
    x0: [f64; 2],
    tau: f64,
    m: usize,
    steps: usize,
) -> (Vec<[f64; 2]>, Vec<f64>) {
    let h = tau / m as f64;
    let rhs = |x: [f64; 2], u: f64| [x[1], -x[0] - 2.0 * zeta * x[1] + u];
    let e_of = |x: [f64; 2]| -c * x[0];
    let de_of = |x: [f64; 2], u: f64| -c * rhs(x, u)[0];
    let mut xs = vec![x0];
    // e at each grid point, and e' at each step's start (right) and end (left).
    let mut es = vec![e_of(x0)];
    let mut de_start: Vec<f64> = Vec::new();
    let mut de_end: Vec<f64> = Vec::new();
    // The delayed input at `t_k + c h` (c in {0, 1/2, 1}; from the left at c = 1).
    let w = |k: usize, half: u8, es: &[f64], ds: &[f64], de: &[f64]| -> f64 {
        // The delayed time is t_{k - m} + (half / 2) h.
        let j = k as i64 - m as i64;
        let s = (j as f64 + half as f64 / 2.0) * h;
        // Before the start, and at it from the left (the jump at t = tau), the history.
        if s < 0.0 || (s == 0.0 && half == 2) {
            return pwl(ht, hv, s);
        }
        let j = j as usize;
        match half {
            0 => es[j],
            2 => es[j + 1],
            _ => {
                let (a, b) = (es[j], es[j + 1]);
                0.5 * (a + b) + h * (ds[j] - de[j]) / 8.0
            }
        }
    };
    for k in 0..steps {
        let x = xs[k];
        let u1 = f(w(k, 0, &es, &de_start, &de_end));
        let u2 = f(w(k, 1, &es, &de_start, &de_end));
        let u4 = f(w(k, 2, &es, &de_start, &de_end));
        let k1 = rhs(x, u1);
        let xa = [x[0] + 0.5 * h * k1[0], x[1] + 0.5 * h * k1[1]];
        let k2 = rhs(xa, u2);
        let xb = [x[0] + 0.5 * h * k2[0], x[1] + 0.5 * h * k2[1]];
        let k3 = rhs(xb, u2);
        let xc = [x[0] + h * k3[0], x[1] + h * k3[1]];
        let k4 = rhs(xc, u4);
        let xn = [
            x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ];
        de_start.push(de_of(x, u1));
        de_end.push(de_of(xn, u4));
        xs.push(xn);
        es.push(e_of(xn));
    }
    (xs, es)
}

/// The library's run against the RK4 reference at every sample on the grid: the largest
/// difference of the states, and the reference's largest `|e|` after the start.
fn compare(
    tl: &TimeLoop,
    x0: [f64; 2],
    t_end: f64,
    reference: &(Vec<[f64; 2]>, Vec<f64>),
    h: f64,
) -> (f64, f64) {
    let run = simulate(tl, &x0, t_end, &tight(0.01)).unwrap();
    let mut worst: f64 = 0.0;
    let mut on_grid = 0;
    for smp in &run.history {
        let k = (smp.t / h).round();
        if (smp.t - k * h).abs() > 1e-9 * h {
            continue;
        }
        let r = reference.0[k as usize];
        worst = worst
            .max((smp.state[0] - r[0]).abs())
            .max((smp.state[1] - r[1]).abs());
        on_grid += 1;
    }
    assert!(on_grid as f64 > 0.9 * t_end / 0.01, "{on_grid} samples");
    let e_max = reference.1.iter().fold(0.0f64, |a, &e| a.max(e.abs()));
    (worst, e_max)
}

/// `sin(w)` driven from a history with two kinks and a jump at `t = tau` (its value at 0 is
/// not `e(0)`), over 25 delays: the breaking points propagate, and the library's event-exact
/// run agrees with the RK4 reference to 1e-10 (measured 1.5e-12; the reference's own error,
/// from halving its step, is 2.7e-13).
#[test]
fn a_sampled_history_drives_the_loop_as_an_rk4_reference() {
    let (zeta, c, tau) = (0.2, 1.5, 0.4);
    let (ht, hv) = ([-0.4, -0.3, -0.1, 0.0], [0.2, 1.1, -0.6, 0.3]);
    let x0 = [0.1, 0.0];
    let t_end = 10.0;
    let tl = second_order(zeta, c, StaticNonlinearity::Sine)
        .with_delay(tau, samples(&ht, &hv))
        .unwrap();
    let m = 400;
    let h = tau / m as f64;
    let steps = (t_end / h).round() as usize;
    let fine = rk4_reference(zeta, c, f64::sin, (&ht, &hv), x0, tau, m, steps);
    let coarse = rk4_reference(zeta, c, f64::sin, (&ht, &hv), x0, tau, m / 2, steps / 2);
    // The reference's error: RK4's fourth order makes the fine error ~1/15 of the difference.
    let own = (0..=steps / 2)
        .map(|k| (fine.0[2 * k][0] - coarse.0[k][0]).abs())
        .fold(0.0, f64::max);
    assert!(own / 15.0 < 1e-11, "reference error ~{:.1e}", own / 15.0);
    let (worst, _) = compare(&tl, x0, t_end, &fine, h);
    eprintln!(
        "sine: library vs RK4 {worst:.2e}, reference error ~{:.1e}",
        own / 15.0
    );
    assert!(worst < 1e-10, "library vs RK4: {worst:.2e}");
    // The history matters: the held start gives another run.
    let held = second_order(zeta, c, StaticNonlinearity::Sine)
        .with_delay(tau, InitialHistory::Hold)
        .unwrap();
    let (other, _) = compare(&held, x0, t_end, &fine, h);
    assert!(other > 1e-3, "{other}");
}

/// A saturation whose history crosses both breakpoints four times before the start (on the
/// grid, so the reference's steps stay smooth): each crossing is a switch `tau` later, at its
/// exact time; the loop then stays in its linear range (checked on the reference), and the run
/// agrees with the RK4 reference to 1e-10 (measured 1.4e-13).
#[test]
fn a_history_crossing_the_breakpoints_switches_the_saturation() {
    let (zeta, c, tau, d) = (0.3, 0.3, 0.4, 0.5);
    let ht = [-0.4, -0.3, -0.2, -0.1, 0.0];
    let hv = [0.0, 1.0, 0.0, -1.0, 0.0];
    let x0 = [0.1, 0.0];
    let t_end = 6.0;
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: d,
    };
    let tl = second_order(zeta, c, sat)
        .with_delay(tau, samples(&ht, &hv))
        .unwrap();
    let m = 400;
    let h = tau / m as f64;
    let steps = (t_end / h).round() as usize;
    let reference = rk4_reference(zeta, c, |w| w.clamp(-d, d), (&ht, &hv), x0, tau, m, steps);
    let (worst, e_max) = compare(&tl, x0, t_end, &reference, h);
    assert!(e_max < d, "the loop leaves the linear range: {e_max}");
    eprintln!("saturation: library vs RK4 {worst:.2e}, max |e| {e_max:.3}");
    assert!(worst < 1e-10, "library vs RK4: {worst:.2e}");
    // The four switches of the history, at the crossings plus tau.
    let run = simulate(&tl, &x0, t_end, &tight(0.01)).unwrap();
    assert_eq!(run.result.events, 4, "{:?}", run.result);
}

/// A linear loop over its first interval: for `t` in `[0, tau]` the delayed input is the
/// history, so `x(t) = x0 e^{-a t} + b k int_0^t e^{-a (t - s)} h(s - tau) ds`, in closed form
/// on each linear segment of `h`: to 1e-10 (with a jump at `tau`: `h(0)` is not `e(0)`).
#[test]
fn the_first_interval_is_the_closed_form_convolution() {
    let (a, b, c, k, tau, x0) = (0.7, 1.3, 1.0, 0.9, 0.8, 0.25);
    let ht = [-1.0, -0.6, -0.5, -0.1, 0.0];
    let hv = [2.0, -0.4, 0.3, 1.2, -0.7];
    let ss = StateSpace::new(
        DMatrix::from_element(1, 1, -a),
        DVector::from_element(1, b),
        DVector::from_element(1, c),
        0.0,
    )
    .unwrap();
    let sat = StaticNonlinearity::Saturation {
        slope: k,
        breakpoint: 100.0,
    };
    let tl = TimeLoop::new(ss, Element::Static { element: sat })
        .unwrap()
        .with_delay(tau, samples(&ht, &hv))
        .unwrap();
    // int_{sa}^{sb} e^{a s} (p + q s) ds = [e^{a s} ((p + q s)/a - q/a^2)].
    let prim = |s: f64, p: f64, q: f64| (a * s).exp() * ((p + q * s) / a - q / (a * a));
    let exact = |t: f64| {
        // The segments of h(s - tau) for s in [0, t]: breaks at t_i + tau.
        let mut brk: Vec<f64> = ht
            .iter()
            .map(|&x| x + tau)
            .filter(|&x| x > 0.0 && x < t)
            .collect();
        brk.insert(0, 0.0);
        brk.push(t);
        let mut acc = 0.0;
        for wnd in brk.windows(2) {
            let (sa, sb) = (wnd[0], wnd[1]);
            let (va, vb) = (pwl(&ht, &hv, sa - tau), pwl(&ht, &hv, sb - tau));
            let q = (vb - va) / (sb - sa);
            let p = va - q * sa;
            acc += prim(sb, p, q) - prim(sa, p, q);
        }
        x0 * (-a * t).exp() + b * k * (-a * t).exp() * acc
    };
    let run = simulate(&tl, &[x0], tau, &tight(tau / 40.0)).unwrap();
    assert!(run.history.len() > 40);
    let mut worst: f64 = 0.0;
    for smp in &run.history {
        worst = worst.max((smp.state[0] - exact(smp.t)).abs());
    }
    eprintln!("first interval vs closed form: {worst:.2e}");
    assert!(worst < 1e-10, "{worst:.2e}");
}

/// A constant given as two equal samples runs bit for bit as the constant, for the memoryless
/// elements, the elements with a state and the engine.
#[test]
fn a_constant_as_samples_is_the_constant_bit_for_bit() {
    let tau = 0.3;
    let v = 0.35;
    let flat = samples(&[-tau, 0.0], &[v, v]);
    let s = tight(0.05);
    for element in [
        StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 0.5,
        },
        StaticNonlinearity::Relay { level: 1.0 },
        StaticNonlinearity::RelayHysteresis {
            level: 1.0,
            half_width: 0.1,
        },
        StaticNonlinearity::Backlash {
            slope: 1.0,
            half_gap: 0.05,
        },
    ] {
        let base = second_order(0.3, 2.0, element);
        let n = base.order() + base.element_states();
        let mut x0 = vec![0.0; n];
        x0[0] = 0.2;
        let a = simulate(
            &base
                .clone()
                .with_delay(tau, InitialHistory::Constant(v))
                .unwrap(),
            &x0,
            20.0,
            &s,
        )
        .unwrap();
        let b = simulate(&base.with_delay(tau, flat.clone()).unwrap(), &x0, 20.0, &s).unwrap();
        assert_eq!(format!("{a:?}"), format!("{b:?}"), "{element:?}");
    }
    // The engine, through the loop (the history of the engine command, rad).
    let l = worked_example().with_delay(0.02).unwrap();
    let tl = l.simulation_loop().unwrap();
    let mut x0 = vec![0.0; tl.order() + tl.element_states()];
    x0[dfstab::time::THETA] = 0.02;
    let a = simulate(
        &tl.clone()
            .with_delay(0.02, InitialHistory::Constant(0.1))
            .unwrap(),
        &x0,
        20.0,
        &s,
    )
    .unwrap();
    let lh = l.with_history(samples(&[-0.02, 0.0], &[0.1, 0.1])).unwrap();
    let b = simulate(&lh.simulation_loop().unwrap(), &x0, 20.0, &s).unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

/// The rate limiter's driver (events located on the delayed input read from the history)
/// with a rate it never reaches is the identity: it agrees with the memoryless driver's run of
/// the identity from the same sampled history to 1e-9 (a history continuous at the start: a jump
/// of the delayed input at `tau` the limiter slews through, in `jump / rate`).
#[test]
fn the_rate_limiter_reads_the_history_as_the_memoryless_driver() {
    let tau = 0.4;
    let hist = samples(&[-0.4, -0.3, -0.1, 0.0], &[0.2, 1.1, -0.6, 0.3]);
    let ss = second_order(0.2, 1.5, StaticNonlinearity::Sine).linear;
    let identity = TimeLoop::new(
        ss.clone(),
        Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1e3,
            },
        },
    )
    .unwrap()
    .with_delay(tau, hist.clone())
    .unwrap();
    let limiter = TimeLoop::new(ss, Element::RateLimit { rate: 1e6 })
        .unwrap()
        .with_delay(tau, hist)
        .unwrap();
    let s = tight(0.01);
    // `e(0) = -1.5 x_0 = h(0)`: no jump at `tau`, which the limiter would slew through. The
    // limiter's output starts at the delayed input's value at the start, `h(-tau)`.
    let a = simulate(&identity, &[-0.2, 0.0], 8.0, &s).unwrap();
    let b = simulate(&limiter, &[-0.2, 0.0, 0.2], 8.0, &s).unwrap();
    let on_grid = |r: &dfstab::time::sim::TimeSimulation| -> Vec<(i64, [f64; 2])> {
        r.history
            .iter()
            .filter(|p| (p.t / 0.01 - (p.t / 0.01).round()).abs() < 1e-9)
            .map(|p| ((p.t / 0.01).round() as i64, [p.state[0], p.state[1]]))
            .collect()
    };
    let (ga, gb) = (on_grid(&a), on_grid(&b));
    let mut worst: f64 = 0.0;
    let mut n = 0;
    for (ka, p) in &ga {
        if let Some((_, q)) = gb.iter().find(|(kb, _)| kb == ka) {
            worst = worst.max((p[0] - q[0]).abs()).max((p[1] - q[1]).abs());
            n += 1;
        }
    }
    eprintln!("rate limiter vs identity: {worst:.2e} over {n} samples");
    assert!(n > 700 && worst < 1e-9, "{n} samples, {worst:.2e}");
}

/// Bad histories are refused naming `history`: not covering `[-tau, 0]`, without a delay, and
/// through the loop.
#[test]
fn bad_histories_say_so() {
    let tl = second_order(0.2, 1.5, StaticNonlinearity::Sine);
    let short = samples(&[-0.2, 0.0], &[0.0, 1.0]);
    for (tau, h) in [(0.4, short.clone()), (0.0, short.clone())] {
        let e = tl.clone().with_delay(tau, h).unwrap_err();
        assert!(e.to_string().contains("history"), "{e}");
    }
    let l = worked_example();
    let e = l.with_history(short.clone()).unwrap_err();
    assert!(e.to_string().contains("needs a delay"), "{e}");
    let l = l.with_delay(0.4).unwrap();
    assert!(l.with_history(short.clone()).is_err());
    // A later delay the samples do not cover is refused where the run is built.
    let ok = l.with_delay(0.2).unwrap().with_history(short).unwrap();
    let e = ok.with_delay(0.3).unwrap().simulation_loop().unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
    let e = ok.require_default_history("margins").unwrap_err();
    assert!(
        e.to_string().contains("history") && e.to_string().contains("margins"),
        "{e}"
    );
}

// The interpolation rule, its kinks and crossings, the sampling of a function, and the checks.
fn hs() -> HistorySamples {
    HistorySamples::new(vec![-1.0, -0.5, -0.2, 0.0], vec![0.0, 1.0, 1.0, -0.5]).unwrap()
}

/// Values and slopes of the interpolant, from the right and from the left at a sample.
#[test]
#[allow(clippy::float_cmp)] // the samples' values and slopes are exact in binary
fn piecewise_linear_values_and_slopes() {
    let h = hs();
    assert_eq!(h.eval(-0.75, false), (0.5, 2.0));
    assert_eq!(h.eval(-0.5, false), (1.0, 0.0));
    assert_eq!(h.eval(-0.5, true), (1.0, 2.0));
    assert_eq!(h.eval(0.0, true), (-0.5, -7.5));
    assert_eq!(h.eval(0.0, false), (-0.5, 0.0));
    assert_eq!(h.eval(-3.0, false), (0.0, 0.0));
    // The first sample from the right is on the first segment (a run's start, `t = -tau`).
    assert_eq!(h.eval(-1.0, false), (0.0, 2.0));
    assert_eq!(h.eval(-1.0, true), (0.0, 0.0));
    // From the left, a rounding error past a sample still reads the segment before it.
    assert_eq!(h.eval(-0.5 + 1e-16, true).1, 2.0);
    let (v, d) = h.eval(-0.1, false);
    assert!((v - 0.25).abs() < 1e-15 && (d + 7.5).abs() < 1e-15);
}

/// Kinks and crossings: the collinear sample is no kink; crossings on the segments.
#[test]
fn kinks_and_crossings() {
    let h = HistorySamples::new(vec![-1.0, -0.5, -0.25, 0.0], vec![0.0, 1.0, 1.5, -0.5]).unwrap();
    assert_eq!(h.kinks(-1.0, 0.0), vec![-0.25]);
    let c = h.crossings(0.5, -1.0, 0.0);
    assert_eq!(c.len(), 2);
    assert!((c[0].0 + 0.75).abs() < 1e-15 && c[0].1);
    assert!((c[1].0 + 0.125).abs() < 1e-15 && !c[1].1);
    // Only inside the range asked for.
    assert_eq!(h.crossings(0.5, -0.6, 0.0).len(), 1);
}

/// A smooth function is sampled until its interpolant is within the tolerance at the
/// midpoints, and then is within it everywhere (checked at 1000 times); a jump is refused.
#[test]
fn a_function_is_sampled_to_the_tolerance() {
    let f = |t: f64| (3.0 * t).sin() + 0.3;
    let h = HistorySamples::from_fn(0.5, |t| Ok(f(t))).unwrap();
    let n = h.times().len();
    assert!(n > 65 && (n - 1).is_power_of_two(), "{n}");
    assert_eq!((h.times()[0], h.times()[n - 1]), (-0.5, 0.0));
    let worst = (0..=1000)
        .map(|k| {
            let t = -0.5 * k as f64 / 1000.0;
            (h.eval(t, false).0 - f(t)).abs()
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 1.5 * dfstab::initial_history::FN_TOLERANCE,
        "{worst:.2e}"
    );
    // A coarser grid would not do: the check is not idle.
    assert!(n > 1000, "{n}");
    let e = HistorySamples::from_fn(0.5, |t| Ok(if t < -0.2 { 0.0 } else { 1.0 })).unwrap_err();
    assert!(e.to_string().contains("smooth"), "{e}");
    let e = HistorySamples::from_fn(0.5, |_| Ok(f64::NAN)).unwrap_err();
    assert!(e.to_string().contains("history"), "{e}");
    assert!(HistorySamples::from_fn(0.0, |_| Ok(1.0)).is_err());
}

#[test]
fn bad_samples_are_refused_naming_history() {
    for (t, v) in [
        (vec![-1.0, 0.0], vec![1.0]),
        (vec![0.0], vec![1.0]),
        (vec![-1.0, f64::NAN], vec![1.0, 2.0]),
        (vec![-1.0, 0.0], vec![1.0, f64::INFINITY]),
        (vec![-1.0, -1.0, 0.0], vec![1.0, 2.0, 3.0]),
        (vec![0.0, -1.0], vec![1.0, 2.0]),
        (vec![-1.0, 0.5], vec![1.0, 2.0]),
    ] {
        let e = HistorySamples::new(t.clone(), v).unwrap_err();
        assert!(e.to_string().contains("history"), "{t:?}: {e}");
    }
    let h = hs();
    assert!(h.check_covers(1.0).is_ok());
    assert!(h.check_covers(1.0 + 1e-12).is_ok());
    assert!(h
        .check_covers(1.1)
        .unwrap_err()
        .to_string()
        .contains("cover"));
    let late = HistorySamples::new(vec![-1.0, -0.1], vec![0.0, 1.0]).unwrap();
    assert!(late.check_covers(0.5).is_err());
    let e = InitialHistory::Samples(h).check(0.0).unwrap_err();
    assert!(e.to_string().contains("needs a delay"), "{e}");
    assert!(InitialHistory::Hold.check(0.0).is_ok());
}
