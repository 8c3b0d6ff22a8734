//! The time domain of a chain of elements (issue 24 item 1): a rate limit far above any reachable
//! rate, or a saturation far above any reachable amplitude, leaves the other element's results
//! (to 1e-9), the chain's engine against the paper's engine driver included; and a rate limit then
//! a saturation before `K/(s(s+1))` against a fine fixed-step simulation written here.

use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::ode::Tolerances;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSimResult, TimeSimSettings, TimeSimulation};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

fn rate(r: f64) -> Element {
    Element::RateLimit { rate: r }
}

fn plant3() -> Tf {
    Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap()
}

fn rel(a: Option<f64>, b: Option<f64>) -> f64 {
    let (a, b) = (a.unwrap(), b.unwrap());
    (a - b).abs() / b.abs().max(1e-300)
}

/// The measured cycle of two runs agrees to `tol` (relative).
fn same_cycle(a: &TimeSimResult, b: &TimeSimResult, tol: f64) {
    assert_eq!(a.outcome, b.outcome);
    assert_eq!(a.outcome, Outcome::LimitCycle, "{a:?}");
    for (name, x, y) in [
        ("amplitude", a.amplitude, b.amplitude),
        ("w", a.w, b.w),
        ("output_amplitude", a.output_amplitude, b.output_amplitude),
        ("bias+1", a.bias.map(|v| v + 1.0), b.bias.map(|v| v + 1.0)),
    ] {
        let r = rel(x, y);
        assert!(r < tol, "{name}: {x:?} vs {y:?} ({r:e})");
    }
}

/// A single element and the chain with a far limit, from the same start (the chain's extra
/// state, the far rate limiter's output, starts at its input: tracking).
fn far_pair(
    tf: &Tf,
    k: f64,
    single: Element,
    stages: &[Element],
    t_end: f64,
) -> (TimeSimulation, TimeSimulation) {
    let l1 = Loop::siso(tf, single, "k", k).unwrap();
    let l2 = Loop::siso(tf, chain(stages), "k", k).unwrap();
    let (t1, t2) = (l1.simulation_loop().unwrap(), l2.simulation_loop().unwrap());
    assert!(t2.chain.is_some());
    // The linear states, then every element state at the element's input (a rate limiter
    // tracking from the start).
    let mut x1 = vec![0.0; t1.order()];
    x1[0] = 0.2;
    let e0 = t1.error_signal(&x1);
    let mut x2 = x1.clone();
    x1.resize(t1.state_len(), e0);
    x2.resize(t2.state_len(), e0);
    // Tight tolerances, so that the two integrations (whose step sequences differ: the chain
    // has the far limiter's state) agree to well below the 1e-9 asked.
    let s = TimeSimSettings {
        sample_dt: Some(0.5),
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    };
    let a = simulate(&t1, &x1, t_end, &s).unwrap();
    let b = simulate(&t2, &x2, t_end, &s).unwrap();
    (a, b)
}

/// The `e` and `u` of two runs sampled every 0.5 s agree to `tol` relative to the run's scale
/// (the samples at the events, which the histories also hold, are left out).
fn same_history(a: &TimeSimulation, b: &TimeSimulation, tol: f64) {
    let grid = |r: &TimeSimulation| -> Vec<dfstab::time::sim::TimeSample> {
        r.history
            .iter()
            .filter(|h| (2.0 * h.t - (2.0 * h.t).round()).abs() < 1e-9)
            .cloned()
            .collect()
    };
    let (ga, gb) = (grid(a), grid(b));
    assert_eq!(ga.len(), gb.len());
    assert!(ga.len() > 100);
    let scale = ga.iter().fold(0.0f64, |m, h| m.max(h.e.abs()));
    for (p, q) in ga.iter().zip(&gb) {
        assert!((p.t - q.t).abs() < 1e-9);
        let d = (p.e - q.e).abs().max((p.u - q.u).abs());
        assert!(d <= tol * scale, "t = {}: {p:?} vs {q:?}", p.t);
    }
}

#[test]
fn a_far_rate_limit_before_a_saturation_leaves_the_saturations_cycle() {
    let (a, b) = far_pair(&plant3(), 1.0, sat(1.0), &[rate(1e6), sat(1.0)], 200.0);
    same_cycle(&a.result, &b.result, 1e-9);
    same_history(&a, &b, 1e-9);
}

#[test]
fn a_far_saturation_before_a_rate_limit_leaves_the_rate_limits_run() {
    // K/(s (s + 1) (s + 2) (0.2 s + 1)) = K/(0.2 s^4 + 1.6 s^3 + 3.4 s^2 + 2 s).
    let tf = Tf::new(
        Poly::new(vec![1.0]),
        Poly::new(vec![0.0, 2.0, 3.4, 1.6, 0.2]),
    )
    .unwrap();
    // The loop is linearly unstable at K = 5 and the rate limit's lag lets the oscillation
    // grow (to e of about 400 by 300 s): the runs' histories agree throughout.
    let (a, b) = far_pair(&tf, 5.0, rate(0.5), &[sat(1e6), rate(0.5)], 300.0);
    assert_eq!(a.result.outcome, b.result.outcome);
    assert_eq!(a.result.events, b.result.events);
    assert!(a.result.events >= 4, "{:?}", a.result);
    same_history(&a, &b, 1e-9);
}

#[test]
fn a_far_rate_limit_before_the_engine_leaves_the_papers_cycle() {
    // The chain's own engine stage (impacts, dwell and release written for chains) against the
    // paper's engine driver: a0 = 20, a1 = 35, wn = 2, xi = 0.4, beta_l = 45.
    let l1 = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let mut l2 = l1.clone();
    let engine = l1.element.single().unwrap();
    l2.element = chain(&[rate(1e6), engine]);
    let (t1, t2) = (l1.simulation_loop().unwrap(), l2.simulation_loop().unwrap());
    assert_eq!(t1.state_names()[..5], t2.state_names()[..5]);
    assert_eq!(t2.state_names().len(), 6);
    let x1 = dfstab::time::input::InitialState {
        theta_deg: 2.0,
        ..Default::default()
    }
    .to_state(&t1)
    .unwrap();
    let mut x2 = x1.clone();
    x2.push(t1.error_signal(&x1));
    let s = TimeSimSettings::default();
    let a = simulate(&t1, &x1, 300.0, &s).unwrap().result;
    let b = simulate(&t2, &x2, 300.0, &s).unwrap().result;
    same_cycle(&a, &b, 1e-9);
    let (ea, eb) = (a.engine.unwrap(), b.engine.unwrap());
    assert!(rel(ea.sigma, eb.sigma) < 1e-9, "{ea:?} vs {eb:?}");
    let sf = (ea.stop_fraction.unwrap() - eb.stop_fraction.unwrap()).abs();
    assert!(sf < 1e-9, "{ea:?} vs {eb:?}");
}

/// The loop `x' = A x + B u`, `e = -C x` of `ss` (the realisation the time domain runs on) with
/// a rate limiter (`rate`) then a unit saturation, by fixed steps of `dt`, a predictor-corrector
/// written for this test: the linear states by the classical Runge-Kutta step with `u` held
/// (predictor) and then with `u` linear over the step (corrector) between the saturated
/// limiter outputs at its ends; the limiter's output over the step is the ideal limiter's exact
/// response to the input linear between `e` at the step's start and its predicted end
/// ([`limiter_step`]). Returns `(e, s)` (`s` the limiter's output) at the multiples of `every`
/// steps.
fn fine_run(
    ss: &dfstab::lti::StateSpace,
    rate: f64,
    x0: &[f64],
    t_end: f64,
    dt: f64,
    every: usize,
) -> Vec<(f64, f64)> {
    let n = ss.order();
    let f = |x: &[f64], u: f64| -> Vec<f64> {
        (0..n)
            .map(|i| ss.b[i] * u + (0..n).map(|j| ss.a[(i, j)] * x[j]).sum::<f64>())
            .collect()
    };
    let e_of = |x: &[f64]| -(0..n).map(|j| ss.c[j] * x[j]).sum::<f64>();
    let axpy = |x: &[f64], h: f64, k: &[f64]| -> Vec<f64> {
        x.iter().zip(k).map(|(a, b)| a + h * b).collect()
    };
    // One classical Runge-Kutta step with `u` linear from `ua` to `ub` over the step.
    let rk4 = |x: &[f64], ua: f64, ub: f64| -> Vec<f64> {
        let um = 0.5 * (ua + ub);
        let k1 = f(x, ua);
        let k2 = f(&axpy(x, 0.5 * dt, &k1), um);
        let k3 = f(&axpy(x, 0.5 * dt, &k2), um);
        let k4 = f(&axpy(x, dt, &k3), ub);
        (0..n)
            .map(|j| x[j] + dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]))
            .collect()
    };
    let mut x = x0[..n].to_vec();
    let mut s = x0[n];
    let steps = (t_end / dt).round() as usize;
    let mut out = Vec::new();
    for i in 0..=steps {
        if i % every == 0 {
            out.push((e_of(&x), s));
        }
        let u0 = s.clamp(-1.0, 1.0);
        let e1 = e_of(&rk4(&x, u0, u0));
        let s1 = limiter_step(s, e_of(&x), e1, rate, dt);
        let u1 = s1.clamp(-1.0, 1.0);
        x = rk4(&x, u0, u1);
        s = s1;
    }
    out
}

#[path = "common/chain_fine.rs"]
mod chain_fine;
use chain_fine::{chain, limiter_step, sat};

#[test]
fn a_rate_limit_then_a_saturation_matches_a_fine_fixed_step_run() {
    let (k, r) = (2.0, 0.6);
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let l = Loop::siso(&tf, chain(&[rate(r), sat(1.0)]), "k", k).unwrap();
    let tl: TimeLoop = l.simulation_loop().unwrap();
    assert_eq!(tl.state_names(), ["x0", "x1", "u0"]);
    // Start at rest with e = -1.5 (the limiter's output at its input): the limiter slews and
    // the saturation saturates in the first seconds.
    let mut x0 = vec![0.0; 3];
    let j = (0..2).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x0[j] = 1.5 / tl.linear.c[j];
    x0[2] = tl.error_signal(&x0);
    let t_end = 20.0;
    let s = TimeSimSettings {
        sample_dt: Some(0.5),
        tolerances: Tolerances::new(1e-12, 1e-14),
        ..TimeSimSettings::default()
    };
    let run = simulate(&tl, &x0, t_end, &s).unwrap();
    // The fixed-step runs at 1.25e-5 and 5e-6 s steps (grids not nested).
    let coarse = fine_run(&tl.linear, r, &x0, t_end, 1.25e-5, 40_000);
    let fine = fine_run(&tl.linear, r, &x0, t_end, 5e-6, 100_000);
    let (mut worst, mut worst_coarse): (f64, f64) = (0.0, 0.0);
    for (i, (c, f)) in coarse.iter().zip(&fine).enumerate() {
        let t = 0.5 * i as f64;
        let smp = run
            .history
            .iter()
            .find(|h| (h.t - t).abs() < 1e-9)
            .unwrap_or_else(|| panic!("no sample at t = {t}"));
        worst = worst.max((smp.e - f.0).abs());
        worst_coarse = worst_coarse.max((smp.e - c.0).abs());
    }
    eprintln!("worst |e - e_fine| = {worst:e} (5e-6 s steps), {worst_coarse:e} (1.25e-5 s steps)");
    assert!(worst < 1e-6, "worst |e - e_fine| = {worst:e}");
    // And the run does something: the limiter slews, the saturation saturates.
    assert!(run.result.events >= 4, "{:?}", run.result);
    // The samples' modes name every stage's (the CSV history's `mode` column), and read back.
    let m = run.history.iter().find(|h| h.t > 0.4).unwrap().mode;
    let json = serde_json::to_string(&m).unwrap();
    assert_eq!(json, r#""slew-up > lower""#);
    assert_eq!(
        serde_json::from_str::<dfstab::time::ElementMode>(&json).unwrap(),
        m
    );
}
