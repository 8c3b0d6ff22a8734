//! The time domain of the general loop (`dfstab::time`): exact orbits against closed-form and
//! independent solutions, multipliers against perturbed runs, the linear range against the
//! matrix exponential, the rate limiter against its piecewise-exact waveform, the paper's loop
//! against the paper's loop through the vehicle's physical states, and bad input.

#[path = "common/closed_loop.rs"]
mod closed_loop;
use closed_loop::closed_loop_matrix;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::{Coupling, Element};
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{find_orbit, orbit_from_run};
use dfstab::time::orbit::{OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::Error;
use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;

fn tf(num: &[f64], den: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den.to_vec())).unwrap()
}

fn stat(element: StaticNonlinearity) -> Element {
    Element::Static { element }
}

/// Bisection for a sign change of `f` on `[a, b]` (independent of the library's root finders).
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    for _ in 0..200 {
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

/// Maximum of `f` on `[a, b]`: a dense scan, then golden-section refinement.
fn maximum(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let m = 400;
    let (mut best, mut tb) = (f64::MIN, a);
    for i in 0..=m {
        let t = a + (b - a) * i as f64 / m as f64;
        if f(t) > best {
            best = f(t);
            tb = t;
        }
    }
    let h = (b - a) / m as f64;
    let (mut lo, mut hi) = ((tb - h).max(a), (tb + h).min(b));
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let c = hi - g * (hi - lo);
        let d = lo + g * (hi - lo);
        if f(c) > f(d) {
            hi = d;
        } else {
            lo = c;
        }
    }
    best.max(f(0.5 * (lo + hi)))
}

/// Relay with `L = K/(s + a)^n`, `n = 3`, `K = 2`, `a = 1`, level 1. Tsypkin's exact symmetric
/// oscillation, derived here from the matrix exponential: with `u = +M` on `(0, T/2)` the periodic
/// state at the switch is `x0 = -(I + Phi)^-1 (Phi - I) A^-1 B M`, `Phi = exp(A T/2)`, and the
/// switching condition `C x0 = 0` fixes `T`.
#[test]
fn relay_orbit_equals_tsypkin() {
    let l = tf(&[2.0], &[1.0, 3.0, 3.0, 1.0]);
    let ss = StateSpace::from_tf(&l).unwrap();
    let lp = TimeLoop::new(ss.clone(), stat(StaticNonlinearity::Relay { level: 1.0 })).unwrap();
    let (a, b, c) = (ss.a.clone(), ss.b.clone(), ss.c.clone());
    let m = 1.0;
    let ainv_b = a.clone().try_inverse().unwrap() * &b * m;
    let n = a.nrows();
    let x0_of = |half: f64| -> DVector<f64> {
        let phi = (&a * half).exp();
        let lhs = DMatrix::identity(n, n) + &phi;
        -(lhs.try_inverse().unwrap() * (&phi - DMatrix::identity(n, n)) * &ainv_b)
    };
    let state_at = |x0: &DVector<f64>, t: f64| -> DVector<f64> {
        let phi = (&a * t).exp();
        &phi * x0 + (&phi - DMatrix::identity(n, n)) * &ainv_b
    };
    // Switching condition: C x0 = 0 with e rising through 0 at t = 0 (u switches to +M).
    let g = |half: f64| c.dot(&x0_of(half));
    let grid: Vec<f64> = (1..400).map(|i| 0.01 * i as f64).collect();
    let mut half = None;
    for w in grid.windows(2) {
        if g(w[0]).signum() != g(w[1]).signum() {
            let h = bisect(g, w[0], w[1]);
            let x0 = x0_of(h);
            // e = -C x must rise at t = 0 (e' = -C (A x0 + B M) > 0).
            if -c.dot(&(&a * &x0 + &b * m)) > 0.0 {
                half = Some(h);
                break;
            }
        }
    }
    let half = half.expect("a switching solution");
    let x0 = x0_of(half);
    let e_max = maximum(|t| -c.dot(&state_at(&x0, t)), 0.0, half);
    let period = 2.0 * half;

    let run = simulate(&lp, &[0.1, 0.0, 0.0], 100.0, &TimeSimSettings::default()).unwrap();
    assert_eq!(run.result.outcome, Outcome::LimitCycle);
    let orbit = orbit_from_run(&lp, &run, &OrbitSettings::default()).unwrap();
    let dp = orbit.period / period - 1.0;
    let da = orbit.peak / e_max - 1.0;
    let de = lp.error_signal(&orbit.state) / e_max - 1.0;
    eprintln!(
        "relay: Tsypkin T = {period:.12}, e_max = {e_max:.12}; orbit T = {:.12}, peak = {:.12}; \
         rel. errors {dp:.2e}, {da:.2e}, section e {de:.2e}; multipliers {:?}",
        orbit.period, orbit.peak, orbit.multipliers
    );
    assert!(dp.abs() < 1e-7, "period {dp:e}");
    assert!(da.abs() < 1e-7, "peak {da:e}");
    assert!(de.abs() < 1e-7, "section e {de:e}");
    assert_eq!(orbit.stability, OrbitStability::Stable);
}

/// Saturation (slope 1, breakpoint 1) with `L = 10 / (s (s + 1) (s + 2))`: the exact orbit is
/// stable, and its largest multiplier is the per-cycle decay of a small perturbation in a plain
/// simulation.
#[test]
fn saturation_orbit_stable_and_multipliers_match_perturbed_run() {
    let l = tf(&[10.0], &[0.0, 2.0, 3.0, 1.0]);
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    };
    let lp = TimeLoop::new(StateSpace::from_tf(&l).unwrap(), stat(sat)).unwrap();
    let run = simulate(&lp, &[0.1, 0.0, 0.0], 200.0, &TimeSimSettings::default()).unwrap();
    assert_eq!(run.result.outcome, Outcome::LimitCycle);
    let os = OrbitSettings {
        tolerances: Tolerances::relative(1e-12),
        fd_step: 1e-5,
        ..OrbitSettings::default()
    };
    let orbit = orbit_from_run(&lp, &run, &os).unwrap();
    assert_eq!(orbit.stability, OrbitStability::Stable);
    assert_eq!(orbit.multipliers.len(), 2);
    let rho = orbit.multipliers[0];
    eprintln!(
        "saturation orbit: w {:.9}, amplitude {:.9}, multipliers {:?}",
        orbit.w, orbit.amplitude, orbit.multipliers
    );
    // Perturb the section state and follow the section crossings of a long run.
    let y = &orbit.state;
    let scale = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let start: Vec<f64> = y
        .iter()
        .enumerate()
        .map(|(i, v)| v + 1e-3 * scale * [1.0, -0.5, 0.3][i])
        .collect();
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-13, 1e-15),
        ..TimeSimSettings::default()
    };
    let pert = simulate(&lp, &start, 12.0 * orbit.period, &s).unwrap();
    let dev: Vec<f64> = pert
        .crossings
        .iter()
        .map(|c| {
            c.state
                .iter()
                .zip(y)
                .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        })
        .collect();
    eprintln!("deviations per cycle: {dev:?}");
    // Per-cycle ratio over the cycles where the dominant multiplier has taken over and the
    // deviation is well above the integration error.
    // (Once the deviation reaches the orbit's own accuracy, about 2e-11, the ratio means nothing.)
    let (k0, k1) = (2, 6);
    assert!(dev[k1] > 1e2 * dev[dev.len() - 1]);
    let measured = (dev[k1] / dev[k0]).powf(1.0 / (k1 - k0) as f64);
    let rel = measured / rho.abs - 1.0;
    eprintln!(
        "largest multiplier {:.6}, measured decay {measured:.6}, rel {rel:.2e}",
        rho.abs
    );
    assert!(rel.abs() < 1e-3, "measured {measured} vs {}", rho.abs);
}

/// One damped second-order mode `g w^2 / (s^2 + 2 z w s + w^2)`.
fn mode(w: f64, z: f64, g: f64) -> StateSpace {
    StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * z * w]),
        DVector::from_vec(vec![0.0, g * w * w]),
        DVector::from_vec(vec![1.0, 0.0]),
        0.0,
    )
    .unwrap()
}

/// A stable 12-state chain of six damped modes (loop gain 0.2 at low frequency).
fn twelve() -> StateSpace {
    let modes = [
        (1.0, 0.5, 0.2),
        (3.0, 0.3, 1.0),
        (5.0, 0.4, 1.0),
        (8.0, 0.2, 1.0),
        (13.0, 0.5, 1.0),
        (21.0, 0.3, 1.0),
    ];
    let mut ss = mode(modes[0].0, modes[0].1, modes[0].2);
    for &(w, z, g) in &modes[1..] {
        ss = ss.series(&mode(w, z, g));
    }
    ss
}

/// 12th-order loop with the engine (identity coupling) from a small state that never reaches the
/// stops: `e(t)` equals the closed-loop linear solution `exp(A_cl t) x0`.
#[test]
fn twelfth_order_engine_loop_matches_linear_closed_loop() {
    let ss = twelve();
    let (xi, wn) = (0.5, 10.0);
    let el = Element::Engine {
        xi,
        wn,
        beta_limit_deg: 10.0,
        coupling: Coupling::Identity,
    };
    let lp = TimeLoop::new(ss.clone(), el).unwrap();
    let n = 12;
    let mut x0 = vec![0.0; n + 2];
    for (i, v) in x0.iter_mut().enumerate().take(n) {
        *v = 1e-3 * ((i as f64) * 0.7).sin();
    }
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-15),
        sample_dt: Some(0.25),
        ..TimeSimSettings::default()
    };
    let run = simulate(&lp, &x0, 20.0, &s).unwrap();
    assert_eq!(run.result.events, 0, "the engine must stay off the stops");
    // Closed loop: x' = A x + B beta, beta'' = wn^2 (-C x - beta) - 2 xi wn beta'.
    let acl = closed_loop_matrix(&ss, xi, wn);
    let x0v = DVector::from_vec(x0.clone());
    let mut worst: f64 = 0.0;
    let mut emax: f64 = 0.0;
    for smp in &run.history {
        let x = (&acl * smp.t).exp() * &x0v;
        let e = -ss.c.dot(&x.rows(0, n).into_owned());
        worst = worst.max((smp.e - e).abs());
        emax = emax.max(e.abs());
    }
    assert!(run.history.len() > 70);
    eprintln!(
        "12th order: max |e - e_linear| = {worst:.2e}, max |e| = {emax:.2e}, relative {:.2e}",
        worst / emax
    );
    assert!(worst / emax < 1e-8, "relative error {}", worst / emax);
    // The default tolerances (rtol 1e-10, atol 1e-10) in the small-signal range (|e| about 1e-3,
    // where atol, not rtol, sets the local error): still the matrix exponential's answer
    // (measured 1.8e-8 relative).
    let s = TimeSimSettings {
        sample_dt: Some(0.25),
        ..TimeSimSettings::default()
    };
    let run = simulate(&lp, &x0, 20.0, &s).unwrap();
    let mut worst_default: f64 = 0.0;
    for smp in &run.history {
        let x = (&acl * smp.t).exp() * &x0v;
        let e = -ss.c.dot(&x.rows(0, n).into_owned());
        worst_default = worst_default.max((smp.e - e).abs());
    }
    eprintln!(
        "12th order, default tolerances: relative {:.2e} in {} steps",
        worst_default / emax,
        run.result.steps
    );
    assert!(
        worst_default / emax < 1e-7,
        "relative error {}",
        worst_default / emax
    );
}

/// The default settings of `TimeSimSettings` (rtol 1e-10, atol 1e-10, a step at most 1.1 times
/// the last; atol was 1e-12 until the 12th-order simulation had to run in under 20 ms: 11 123
/// instead of 18 583 steps) against a reference at rtol 1e-13, atol 1e-15 (42 711 steps) on the
/// loop of `benches/feedback.rs`: the 12th-order vehicle (3 bending modes, 2 filters) with the
/// engine on 45-degree stops, 300 s. Everything the run reports agrees to far better than it is
/// printed or than `cycle_tol` (measured: 2.7e-12 relative in amplitude, 1.2e-12 in w, 1.4e-9 of
/// the largest final state, in 11 117 steps; with the step growth limit at 10: 3.9e-12, 5.8e-13
/// and 6.5e-10, in 11 123 steps and 3 230 rejections).
#[test]
fn twelfth_order_default_tolerances_match_a_tight_reference() {
    let l = dfstab::loopfile::LoopSpec::Vehicle {
        plant: dfstab::plant::example_12th_order(),
        a0: 20.0,
        a1: 35.0,
        xi: 0.4,
        wn: 2.0,
        beta_limit_deg: 45.0,
    }
    .build()
    .unwrap();
    let tl = l.time_loop().unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    x0[tl.order()] = 0.05;
    let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
    let tight = TimeSimSettings {
        tolerances: Tolerances::new(1e-13, 1e-15),
        ..TimeSimSettings::default()
    };
    let reference = simulate(&tl, &x0, 300.0, &tight).unwrap();
    let (r, q) = (&run.result, &reference.result);
    assert_eq!(r.outcome, q.outcome);
    assert_eq!(r.events, q.events);
    assert_eq!(r.cycles, q.cycles);
    let rel = |a: Option<f64>, b: Option<f64>| (a.unwrap() / b.unwrap() - 1.0).abs();
    let checks = [
        ("amplitude", rel(r.amplitude, q.amplitude)),
        ("w", rel(r.w, q.w)),
        (
            "output_amplitude",
            rel(r.output_amplitude, q.output_amplitude),
        ),
        (
            "output_phase",
            (r.output_phase.unwrap() - q.output_phase.unwrap()).abs(),
        ),
        (
            "bias",
            (r.bias.unwrap() - q.bias.unwrap()).abs() / q.amplitude.unwrap(),
        ),
    ];
    let scale = reference
        .final_state
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let final_diff = run
        .final_state
        .iter()
        .zip(&reference.final_state)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
        / scale;
    eprintln!(
        "default {} steps, reference {} steps: {checks:?}, final state {final_diff:.2e}",
        r.steps, q.steps
    );
    for (name, d) in checks {
        assert!(d < 1e-9, "{name}: {d:e}");
    }
    assert!(final_diff < 1e-7, "final state {final_diff:e}");
    // `peak` is the largest sampled-and-refined maximum over the window; this oscillation still
    // grows by about 1e-5 a cycle (outcome `Oscillation`), so which cycle's maximum wins depends on
    // where the samples fall, not on the integration (measured 1.4e-6).
    let peak = rel(r.peak, q.peak);
    assert!(peak < 1e-5, "peak {peak:e}");
}

/// The rate limiter (rate 0.8) forced open loop by `e = sin t`: the linear part is an autonomous
/// oscillator (`B = 0`) whose output is the sine. The measured fundamental of `u` equals a
/// quadrature of the piecewise-exact waveform: slew down from `t1` (`cos t1 = -rate`,
/// `u = sin t1 - rate (t - t1)`) until `u` meets `e` at `t2`, track `u = sin t` to `t1 + pi`, and the
/// mirror image.
#[test]
fn rate_limiter_fundamental_matches_exact_waveform() {
    let (amp, w, rate) = (1.0, 1.0, 0.8);
    let osc = StateSpace::new(
        DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]),
        DVector::from_vec(vec![0.0, 0.0]),
        DVector::from_vec(vec![-amp, 0.0]),
        0.0,
    )
    .unwrap();
    let lp = TimeLoop::new(osc, Element::RateLimit { rate }).unwrap();
    let s = TimeSimSettings {
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    };
    let run = simulate(&lp, &[0.0, 1.0, 0.0], 40.0 * PI, &s).unwrap();
    let r = &run.result;
    // The exact waveform over one period [t1, t1 + 2 pi).
    let t1 = (-rate / (amp * w)).acos() / w;
    let slew = |t: f64| amp * (w * t1).sin() - rate * (t - t1);
    let t2 = bisect(|t| amp * (w * t).sin() - slew(t), t1 + 1e-9, t1 + PI / w);
    assert!(
        amp * w * (w * t2).cos() <= rate,
        "tracking after the catch-up"
    );
    let half = PI / w;
    let u = |t: f64| -> f64 {
        let tau = (t - t1).rem_euclid(2.0 * half);
        let (sign, tau) = if tau < half {
            (1.0, tau)
        } else {
            (-1.0, tau - half)
        };
        let t = t1 + tau;
        sign * if t < t2 { slew(t) } else { amp * (w * t).sin() }
    };
    // Gauss-Legendre (20 points) on 40 sub-intervals of each smooth piece.
    let (gx, gw) = dfstab::quadrature::gauss_legendre(20).unwrap();
    let mut z = num_complex::Complex64::new(0.0, 0.0);
    let pieces = [t1, t2, t1 + half, t2 + half, t1 + 2.0 * half];
    for p in pieces.windows(2) {
        let sub = 40;
        for k in 0..sub {
            let a = p[0] + (p[1] - p[0]) * k as f64 / sub as f64;
            let b = p[0] + (p[1] - p[0]) * (k + 1) as f64 / sub as f64;
            let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
            for (x, wt) in gx.iter().zip(&gw) {
                let t = m + h * x;
                z += num_complex::Complex64::from_polar(1.0, -w * t) * (u(t) * h * wt);
            }
        }
    }
    let u1 = z * (w / PI);
    let e1 = num_complex::Complex64::new(0.0, -amp); // fundamental of amp sin(w t)
    let exact_amp = u1.norm();
    let exact_phase = (u1 / e1).arg();
    let sim_amp = r.output_amplitude.unwrap();
    let sim_phase = r.output_phase.unwrap();
    eprintln!(
        "rate limiter: exact |U1| = {exact_amp:.12}, phase {exact_phase:.12}; simulated {sim_amp:.12}, {sim_phase:.12}; \
         N = {:.10} at {:.10} rad; errors {:.2e}, {:.2e}",
        exact_amp / amp, exact_phase, sim_amp / exact_amp - 1.0, sim_phase - exact_phase
    );
    assert!((sim_amp / exact_amp - 1.0).abs() < 1e-8);
    assert!((sim_phase - exact_phase).abs() < 1e-8);
    assert!((r.amplitude.unwrap() - amp).abs() < 1e-9);
    assert!((r.w.unwrap() - w).abs() < 1e-9);
    assert_eq!(r.events_per_period, Some(4.0));
}

/// Every element runs in a loop; the paper's engine loop (`sin(beta)` coupling, `a0 = 20`,
/// `a1 = 35`, `wn = 2`, `xi = 0.4`, 45-degree stops) has the exact orbit of `dfstab::orbit`.
#[test]
fn every_element_runs_and_paper_loop_matches() {
    let l = tf(&[10.0], &[0.0, 2.0, 3.0, 1.0]);
    let ss = StateSpace::from_tf(&l).unwrap();
    let elements = [
        stat(StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        }),
        stat(StaticNonlinearity::DeadZone {
            slope: 0.5,
            half_width: 0.1,
        }),
        stat(StaticNonlinearity::Relay { level: 1.0 }),
        stat(StaticNonlinearity::RelayHysteresis {
            level: 1.0,
            half_width: 0.1,
        }),
        stat(StaticNonlinearity::Backlash {
            slope: 0.5,
            half_gap: 0.1,
        }),
        stat(StaticNonlinearity::Sine),
        Element::RateLimit { rate: 0.5 },
        Element::engine(0.5, 5.0, 30.0).unwrap(),
    ];
    for el in elements {
        let lp = TimeLoop::new(ss.clone(), el).unwrap();
        let mut init = vec![0.0; lp.state_len()];
        init[0] = 0.2;
        let run = simulate(&lp, &init, 100.0, &TimeSimSettings::default()).unwrap();
        let r = &run.result;
        eprintln!(
            "{:>16}: {:?}, amplitude {:?}, w {:?}, events/period {:?}, change {:?}",
            el.kind().name(),
            r.outcome,
            r.amplitude,
            r.w,
            r.events_per_period,
            r.cycle_change
        );
        if r.outcome == Outcome::LimitCycle {
            let o = orbit_from_run(&lp, &run, &OrbitSettings::default());
            match o {
                Ok(o) => eprintln!(
                    "{:>16}  orbit: amplitude {:.6}, w {:.6}, rho {:.4}",
                    "", o.amplitude, o.w, o.spectral_radius
                ),
                Err(e) => eprintln!("{:>16}  orbit: {e}", ""),
            }
        }
    }

    // The paper's loop.
    let plant = dfstab::vehicle::Vehicle::max_q().plant().unwrap();
    let (a0, a1) = (20.0, 35.0);
    let l = plant.mul(&tf(&[a0, a1], &[1.0]));
    let ss = StateSpace::from_tf(&l).unwrap();
    let bl_deg = 45.0;
    let lp = TimeLoop::new(ss, Element::engine(0.4, 2.0, bl_deg).unwrap()).unwrap();
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 1e-3;
    let run = simulate(&lp, &init, 300.0, &TimeSimSettings::default()).unwrap();
    assert_eq!(run.result.outcome, Outcome::LimitCycle);
    let bl = bl_deg.to_radians();
    let sigma_sim = run.result.amplitude.unwrap() / bl;
    let orbit = orbit_from_run(&lp, &run, &OrbitSettings::default()).unwrap();
    let sigma = orbit.amplitude / bl;

    // The same loop through the vehicle's physical states (`Loop::lester`), from the paper's
    // start: another realisation, another section point, the same orbit.
    let l = dfstab::feedback::Loop::lester(
        &dfstab::vehicle::Vehicle::max_q(),
        a0,
        a1,
        0.4,
        2.0,
        bl_deg,
    )
    .unwrap();
    let ptl = l.time_loop().unwrap();
    let x0 = dfstab::time::input::InitialState {
        theta_deg: 5.0,
        ..Default::default()
    }
    .to_state(&ptl)
    .unwrap();
    let prun = simulate(&ptl, &x0, 60.0, &TimeSimSettings::default()).unwrap();
    let po = orbit_from_run(&ptl, &prun, &OrbitSettings::default()).unwrap();
    let po_sigma = po.sigma().unwrap();
    eprintln!(
        "paper loop: general orbit sigma {sigma:.9}, w {:.9}, rho {:.6}; paper orbit sigma {:.9}, w {:.9}, rho {:.6}; \
         general run sigma {sigma_sim:.7}, w {:.7}",
        orbit.w, orbit.spectral_radius, po_sigma, po.w, po.spectral_radius, run.result.w.unwrap()
    );
    assert!((sigma - po_sigma).abs() < 1e-6);
    assert!((orbit.w - po.w).abs() < 1e-6);
    assert!((sigma - 1.0674).abs() < 1e-4 && (orbit.w - 2.1585).abs() < 1e-4);
    assert_eq!(orbit.stability, OrbitStability::Stable);
    assert!((orbit.spectral_radius - po.spectral_radius).abs() < 1e-6);
    assert!((sigma_sim - 1.0674).abs() < 1e-4);
}

/// Bad input gives typed errors, never a panic.
#[test]
fn bad_input_is_a_typed_error() {
    let relay = stat(StaticNonlinearity::Relay { level: 1.0 });
    let ss = StateSpace::from_tf(&tf(&[1.0], &[1.0, 1.0])).unwrap();
    // Direct feedthrough.
    let ssd = StateSpace::from_tf(&tf(&[1.0, 1.0], &[2.0, 1.0])).unwrap();
    assert!(matches!(
        TimeLoop::new(ssd, relay),
        Err(Error::InvalidParameter { ref name, .. }) if name == "d"
    ));
    // Too large an order.
    let big = StateSpace::new(
        DMatrix::identity(31, 31) * -1.0,
        DVector::from_element(31, 1.0),
        DVector::from_element(31, 1.0),
        0.0,
    )
    .unwrap();
    assert!(TimeLoop::new(big, relay).is_err());
    let sat = stat(StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    });
    let lp = TimeLoop::new(ss.clone(), sat).unwrap();
    let st = TimeSimSettings::default();
    assert!(matches!(
        simulate(&lp, &[f64::NAN], 10.0, &st),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(simulate(&lp, &[1.0, 2.0], 10.0, &st).is_err());
    for t_end in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            simulate(&lp, &[1.0], t_end, &st),
            Err(Error::InvalidParameter { .. })
        ));
    }
    let huge = TimeSimSettings {
        max_steps: usize::MAX,
        ..st
    };
    assert!(matches!(
        simulate(&lp, &[1.0], 10.0, &huge),
        Err(Error::InvalidParameter { .. })
    ));
    let tiny = TimeSimSettings { max_steps: 3, ..st };
    assert!(simulate(&lp, &[1.0], 1000.0, &tiny).is_err());
    for g in [1.0, 0.0, f64::NAN, f64::INFINITY] {
        let bad = TimeSimSettings {
            max_step_growth: g,
            ..st
        };
        let e = simulate(&lp, &[1.0], 10.0, &bad).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidParameter { .. })
                && e.to_string().contains("max_step_growth"),
            "{g}: {e}"
        );
    }
    let samples = TimeSimSettings {
        sample_dt: Some(1e-9),
        ..st
    };
    assert!(simulate(&lp, &[1.0], 1000.0, &samples).is_err());
    // A first-order relay loop slides on e = 0: a typed error, not chattering.
    let lr = TimeLoop::new(ss, relay).unwrap();
    let err = simulate(&lr, &[1.0], 10.0, &st).unwrap_err();
    assert!(matches!(err, Error::Numerical { .. }), "{err}");
    // The engine beyond its stop, and bad orbit inputs.
    let le = TimeLoop::new(twelve(), Element::engine(0.4, 2.0, 10.0).unwrap()).unwrap();
    let mut init = vec![0.0; 14];
    init[12] = 1.0;
    assert!(simulate(&le, &init, 10.0, &st).is_err());
    assert!(find_orbit(&le, &init, -1.0, &OrbitSettings::default()).is_err());
    assert!(find_orbit(&le, &[0.0; 3], 1.0, &OrbitSettings::default()).is_err());
    let zero = vec![0.0; 14];
    assert!(find_orbit(&le, &zero, 1.0, &OrbitSettings::default()).is_err());
}
