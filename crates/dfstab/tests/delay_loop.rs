//! A delay in a `Loop` (issue 23): harmonic balance with the exact `e^{-j w tau}` against closed
//! forms, the delayed crossings against an independent computation on the transfer function,
//! `delay = 0` bit for bit, the margins, loop files and the time domain's refusal.
#![allow(clippy::float_cmp)] // bit-for-bit identity with the undelayed path is intended

use std::f64::consts::PI;

use dfstab::balance::SearchBox;
use dfstab::delay::DelayMargin;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;
use dfstab::Error;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    // ascending coefficients
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

fn relay() -> Element {
    Element::Static {
        element: StaticNonlinearity::Relay { level: 1.0 },
    }
}

fn saturation(breakpoint: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint,
        },
    }
}

/// Bisection to the last bit on a bracket where `f` changes sign.
fn root(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no bracket [{a}, {b}]");
    for _ in 0..300 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Relay (level 1, `N = 4/(pi A)`) around `e^{-theta s}/(T s + 1)`: `1 + N G = 0` needs `G(jw)`
/// real and negative, `w theta + atan(w T) = pi (2m + 1)`, and then `A = 4 |G|/pi =
/// 4/(pi sqrt(1 + w^2 T^2))`. Every limit cycle the search finds is one of these, the first
/// (`m = 0`) among them, to 1e-9.
#[test]
fn relay_with_delayed_first_order_plant_matches_the_closed_form() {
    for (t, theta) in [(1.0, 0.5), (2.0, 0.1), (0.5, 1.0)] {
        let l = Loop::siso(&tf(&[1.0], &[1.0, t]), relay(), "k", 1.0)
            .unwrap()
            .with_delay(theta)
            .unwrap();
        let case = l.case(l.search_box(), false).unwrap();
        let cycles = &case.limit_cycles.cycles;
        assert!(!cycles.is_empty(), "T = {t}, theta = {theta}");
        let closed = |m: i32| {
            let w = root(
                |w| w * theta + (w * t).atan() - PI * (2 * m + 1) as f64,
                1e-9,
                1e4,
            );
            (w, 4.0 / (PI * (1.0 + w * w * t * t).sqrt()))
        };
        let (w0, a0) = closed(0);
        let first = cycles.iter().min_by(|a, b| a.w.total_cmp(&b.w)).unwrap();
        assert!((first.w - w0).abs() <= 1e-9 * w0, "{} vs {w0}", first.w);
        assert!(
            (first.sigma - a0).abs() <= 1e-9 * a0,
            "{} vs {a0}",
            first.sigma
        );
        for c in cycles {
            let m = ((c.w * theta + (c.w * t).atan()) / PI - 1.0) / 2.0;
            let (w, a) = closed(m.round() as i32);
            assert!(
                (c.w - w).abs() <= 1e-9 * w && (c.sigma - a).abs() <= 1e-9 * a,
                "{c:?}"
            );
        }
    }
}

/// The crossings of `k L e^{-s tau}` closed through a unit saturation (`Nlin = 1`), against the
/// transfer function alone: a root at `jw` for the gain `k` means `k L(jw) e^{-j w tau} = -1`,
/// so `Im(L e^{-j w tau}) = 0` with `Re < 0`, found by bisection on a dense grid, and
/// `k = 1/|L(jw)|`. Every crossing up to the gain bound, to 1e-9.
#[test]
fn delayed_crossings_match_the_transfer_function_on_a_dense_grid() {
    // L = (s + 2)/(s (s + 1)(s + 3)), tau = 0.3.
    let den =
        &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
    let l_tf = Tf::new(Poly::new(vec![2.0, 1.0]), den).unwrap();
    let tau = 0.3;
    let l = Loop::siso(&l_tf, saturation(1.0), "k", 1.0)
        .unwrap()
        .with_delay(tau)
        .unwrap();
    let k_max = 1e4;
    let (g, w_max) = l.stable_gains_within(k_max).unwrap();
    let w_max = w_max.unwrap();
    let h = |w: f64| l_tf.eval_jw(w) * num_complex::Complex64::from_polar(1.0, -w * tau);
    let n = 200_000;
    let mut reference = Vec::new();
    let ws: Vec<f64> = (0..=n)
        .map(|i| 1e-4 * (w_max * 1.01 / 1e-4f64).powf(i as f64 / n as f64))
        .collect();
    for p in ws.windows(2) {
        let (a, b) = (h(p[0]), h(p[1]));
        if a.im.signum() != b.im.signum() {
            let w = root(|w| h(w).im, p[0], p[1]);
            let v = h(w);
            if v.re < 0.0 && 1.0 / v.norm() <= k_max {
                reference.push((1.0 / v.norm(), w));
            }
        }
    }
    assert!(reference.len() >= 3, "{reference:?}");
    assert_eq!(
        g.crossings.len(),
        reference.len(),
        "{:?} vs {reference:?}",
        g.crossings
    );
    reference.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (c, (k, w)) in g.crossings.iter().zip(&reference) {
        assert!((c.a1 - k).abs() <= 1e-9 * k, "{} vs {k}", c.a1);
        assert!((c.w - w).abs() <= 1e-9 * w, "{} vs {w}", c.w);
    }
    // The stable interval is (0, first crossing): small gains are stable (a simple integrator).
    assert_eq!(g.stable.len(), 1);
    assert!((g.stable[0].hi.unwrap() - reference[0].0).abs() <= 1e-9 * reference[0].0);
}

/// The paper's loop with an autopilot delay: its crossings in `a1` against the transfer function
/// `E (a0 + a1 s) A/C e^{-s tau}`: at `jw`, `a0 + a1 jw = -1/(E A/C e^{-j w tau})` needs a real
/// `a1`.
#[test]
fn paper_loop_crossings_with_a_delay_match_the_transfer_function() {
    let v = Vehicle::max_q();
    let plant = v.plant().unwrap();
    let (a0, xi, wn, tau) = (10.0, 0.7, 5.0, 0.05);
    let l = Loop::lester(&v, a0, 5.0, xi, wn, 90.0)
        .unwrap()
        .with_delay(tau)
        .unwrap();
    let k_max = 500.0;
    let (g, w_max) = l.stable_gains_within(k_max).unwrap();
    let e = dfstab::linear::engine_tf(xi, wn);
    let z = |w: f64| {
        let f = e.eval_jw(w) * plant.eval_jw(w) * num_complex::Complex64::from_polar(1.0, -w * tau);
        (-1.0 / f - a0) / num_complex::Complex64::new(0.0, w)
    };
    let n = 200_000;
    let top = w_max.unwrap() * 1.01;
    let mut reference = Vec::new();
    let ws: Vec<f64> = (0..=n)
        .map(|i| 1e-3 * (top / 1e-3f64).powf(i as f64 / n as f64))
        .collect();
    for p in ws.windows(2) {
        let (a, b) = (z(p[0]), z(p[1]));
        if a.im.signum() != b.im.signum() && (a.im - b.im).abs() < 1.0 {
            let w = root(|w| z(w).im, p[0], p[1]);
            let a1 = z(w).re;
            if a1 > 0.0 && a1 <= k_max {
                reference.push((a1, w));
            }
        }
    }
    reference.sort_by(|x, y| x.0.total_cmp(&y.0));
    assert!(reference.len() >= 2, "{reference:?}");
    assert_eq!(
        g.crossings.len(),
        reference.len(),
        "{:?} vs {reference:?}",
        g.crossings
    );
    for (c, (k, w)) in g.crossings.iter().zip(&reference) {
        assert!((c.a1 - k).abs() <= 1e-9 * k, "{} vs {k}", c.a1);
        assert!((c.w - w).abs() <= 1e-9 * w, "{} vs {w}", c.w);
    }
}

/// `delay = 0` is the undelayed loop, bit for bit: limit cycles, stable gains, search box.
#[test]
fn zero_delay_is_bit_identical() {
    let v = Vehicle::max_q();
    for l in [
        Loop::lester(&v, 20.0, 35.0, 0.4, 2.0, 90.0).unwrap(),
        Loop::siso(
            &tf(&[1.0], &[0.0, 2.0, 3.0, 1.0]),
            saturation(0.5),
            "k",
            4.0,
        )
        .unwrap(),
    ] {
        let z = l.with_delay(0.0).unwrap();
        assert_eq!(z, l);
        assert_eq!(z.search_box(), l.search_box());
        assert_eq!(
            z.case(z.search_box(), false).unwrap(),
            l.case(l.search_box(), false).unwrap()
        );
        assert_eq!(z.stable_gains().unwrap(), l.stable_gains().unwrap());
        assert_eq!(z.l_jw(1.3), l.l_jw(1.3));
    }
}

/// The delay margin is `PM/w_c` at the crossover that sets it (1e-12), and that extra delay puts
/// a root on the axis there: `P(j w_c)` vanishes to rounding at `tau + margin`.
#[test]
fn delay_margin_is_phase_margin_over_crossover() {
    let v = Vehicle::max_q();
    for tau in [0.0, 0.02, 0.05] {
        let l = Loop::lester(&v, 10.0, 5.0, 0.7, 5.0, 90.0)
            .unwrap()
            .with_delay(tau)
            .unwrap();
        let m = l.linear_margins().unwrap();
        assert_eq!(m.rhp_roots, 0);
        let DelayMargin::Extra { delay, w } = m.delay_margin else {
            panic!("{m:?}")
        };
        let pm = m
            .phase_margins
            .iter()
            .find(|p| p.w == w)
            .expect("the margin's crossover");
        assert!(pm.margin_deg > 0.0);
        let expect = pm.margin_deg.to_radians() / w;
        assert!(
            (delay - expect).abs() <= 1e-12 * expect,
            "{delay} vs {expect}"
        );
        let q = l.delay_loop().unwrap().with_delay(tau + delay).unwrap();
        let s = num_complex::Complex64::new(0.0, w);
        let p = q.eval(5.0, s);
        let size = q.a().eval_c(s).norm();
        assert!(p.norm() <= 1e-9 * size, "|P| = {} of {size}", p.norm());
        // Just below the margin stable, just above unstable.
        let below = l
            .delay_loop()
            .unwrap()
            .with_delay(tau + 0.99 * delay)
            .unwrap();
        let above = l
            .delay_loop()
            .unwrap()
            .with_delay(tau + 1.01 * delay)
            .unwrap();
        assert_eq!(below.rhp_roots(5.0).unwrap(), 0);
        assert_eq!(above.rhp_roots(5.0).unwrap(), 2);
        // The gain margins are the ends of the stable interval of a factor on the loop.
        let (up, down) = (m.gain_up.unwrap(), m.gain_down.unwrap());
        assert!(up.db > 0.0 && down.db < 0.0, "{m:?}");
    }
}

/// A saturation that the amplitude never reaches is linear: its describing-function margins are
/// the linear margins (the DF search bisects on a grid; the linear ones are exact crossings).
#[test]
fn df_margins_equal_linear_ones_when_the_element_is_inactive() {
    for tau in [0.0, 0.1] {
        // L = 4/(s (s + 1)(s + 3)) e^{-s tau}, saturation at 10 > amplitude 1.
        let den =
            &(&Poly::new(vec![0.0, 1.0]) * &Poly::new(vec![1.0, 1.0])) * &Poly::new(vec![3.0, 1.0]);
        let l = Loop::siso(
            &Tf::new(Poly::constant(4.0), den).unwrap(),
            saturation(10.0),
            "k",
            1.0,
        )
        .unwrap()
        .with_delay(tau)
        .unwrap();
        let lin = l.linear_margins().unwrap();
        let df = l.df_margins(1.0).unwrap();
        assert!(df.nominal.is_none());
        let (lu, du) = (lin.gain_up.unwrap(), df.gain_up.unwrap());
        assert!(
            (lu.factor - du.factor).abs() <= 1e-9 * lu.factor,
            "{lu:?} vs {du:?}"
        );
        assert!((lu.w - du.w).abs() <= 1e-9 * lu.w, "{lu:?} vs {du:?}");
        assert_eq!(lin.gain_down.is_none(), df.gain_down.is_none());
        let DelayMargin::Extra { delay, w } = lin.delay_margin else {
            panic!("{lin:?}")
        };
        let dd = df.delay.unwrap();
        assert!(
            (delay - dd.extra_delay).abs() <= 1e-9 * delay,
            "{delay} vs {dd:?}"
        );
        assert!((w - dd.w).abs() <= 1e-9 * w);
    }
}

/// Bad delays are refused naming `delay`; a delay through a direct feedthrough (neutral type) is
/// refused when the loop is built.
#[test]
fn bad_delays_are_refused() {
    let l = Loop::siso(&tf(&[1.0], &[1.0, 1.0]), saturation(1.0), "k", 1.0).unwrap();
    for tau in [-1e-3, f64::NAN, f64::INFINITY, 1e4] {
        let e = l.with_delay(tau).unwrap_err();
        assert!(
            matches!(e, Error::InvalidParameter { ref name, .. } if name == "delay"),
            "{e}"
        );
    }
    let feedthrough = Loop::siso(&tf(&[1.0, 1.0], &[2.0, 1.0]), saturation(1.0), "k", 1.0).unwrap();
    let e = feedthrough.with_delay(0.1).unwrap_err();
    assert!(e.to_string().contains("neutral"), "{e}");
    // The search box of a delayed loop resolves the delay's phase.
    let d = l.with_delay(5.0).unwrap();
    let bx: SearchBox = d.search_box();
    assert!(bx.n_w > l.search_box().n_w);
}

/// The undelayed time domain (`Loop::time_loop`: orbits, attractors, continuation) refuses a
/// delayed loop with one line; the simulation's start does not (the delayed simulation takes
/// the engine, issue 23).
#[test]
fn time_domain_refuses_a_delay() {
    let l = Loop::lester(&Vehicle::max_q(), 10.0, 5.0, 0.7, 5.0, 90.0)
        .unwrap()
        .with_delay(0.02)
        .unwrap();
    let e = l.time_loop().unwrap_err();
    assert!(
        e.to_string()
            .contains("the time domain does not take a delay yet"),
        "{e}"
    );
    assert!(l.cycle_start(0.5, 1.0).is_ok());
    assert!(l.with_delay(0.0).unwrap().time_loop().is_ok());
}

/// Loop files: `[linear] delay` and `[autopilot] delay`, each error naming the key and its line.
#[test]
fn loop_files_take_a_delay() {
    let general =
        "[linear]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay = 0.5\n[nonlinearity]\nkind = \"relay\"\n";
    let l = dfstab::loopfile::parse(general).unwrap().build().unwrap();
    assert_eq!(l.delay(), 0.5);
    let vehicle = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 10.0\na1 = 5.0\ndelay = 0.02\n[engine]\nxi = 0.7\nwn = 5.0\n";
    let l = dfstab::loopfile::parse(vehicle).unwrap().build().unwrap();
    assert_eq!(l.delay(), 0.02);
    assert_eq!(l.plant.as_ref().unwrap().delay, 0.02);
    for (text, line) in [
        (general.replace("0.5", "-0.5"), 4),
        (general.replace("0.5", "5000"), 4),
        (vehicle.replace("0.02", "-1"), 6),
    ] {
        let e = dfstab::loopfile::parse(&text).unwrap_err().to_string();
        assert!(e.contains(&format!("delay (loop file line {line})")), "{e}");
    }
    let neutral = "[linear]\nnum = [1.0, 1.0]\nden = [1.0, 2.0]\ndelay = 0.1\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";
    let e = dfstab::loopfile::parse(neutral).unwrap_err().to_string();
    assert!(
        e.contains("delay (loop file line 4)") && e.contains("neutral"),
        "{e}"
    );
    let nan = general.replace("0.5", "nan");
    assert!(dfstab::loopfile::parse(&nan).is_err());
}
