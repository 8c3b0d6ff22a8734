//! Harmonic balance for chains (`dfstab::time::chain::balance`): a rate limit then a saturation
//! before `K/(s(s+1))` has two cycles, the smaller unstable (a basin threshold) and the larger
//! stable; runs of the chain's time domain either side of the threshold come to rest or grow to
//! the stable cycle; each cycle solves the balance with the describing function of a fine
//! fixed-step run written independently (tests/common/chain_fine.rs); a rate limit far above any
//! reachable rate gives the saturation's own cycle.

#[path = "common/rate_limited.rs"]
mod rate_limited;
use dfstab::balance::{SearchBox, Stability};
use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Chain, Element};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::sim::{simulate, TimeSimSettings};
use rate_limited::rate_limited_vehicle;

#[path = "common/chain_fine.rs"]
mod chain_fine;
use chain_fine::{chain, fine_df, sat};

/// `1/(s (s + 1))`.
fn plant2() -> Tf {
    Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap()
}

/// The rate limit (0.5) then the saturation (1) before `2/(s (s + 1))`.
fn two_cycle_loop() -> Loop {
    Loop::siso(
        &plant2(),
        chain(&[Element::RateLimit { rate: 0.5 }, sat(1.0)]),
        "k",
        2.0,
    )
    .unwrap()
}

/// A run from rest but for `e(0) = a0` (the linear state scaled so), the rate limiter's output
/// at 0.
fn run_from(l: &Loop, a0: f64) -> dfstab::time::sim::TimeSimResult {
    let tl = l.simulation_loop().unwrap();
    let mut x = vec![0.0; tl.order()];
    x[0] = 1.0;
    x[0] = a0 / tl.error_signal(&x);
    x.resize(tl.state_len(), 0.0);
    simulate(&tl, &x, 400.0, &TimeSimSettings::default())
        .unwrap()
        .result
}

#[test]
fn a_rate_limit_then_a_saturation_has_an_unstable_and_a_stable_cycle() {
    let l = two_cycle_loop();
    let case = l.chain_case().unwrap();
    assert_eq!(case.cycles.len(), 2, "{case:?}");
    let (small, large) = (&case.cycles[0], &case.cycles[1]);
    assert_eq!(small.cycle.stability, Stability::Unstable);
    assert_eq!(large.cycle.stability, Stability::Stable);
    assert!(small.cycle.sigma < large.cycle.sigma);
    // The loop closed through the linearisation (gain 1) is stable for every K: small motions
    // rest, the unstable cycle is the basin's edge.
    assert_eq!(case.linearly_stable, Some(true));
    // Every element's input amplitude: the chain's input, then the saturation's input (the
    // limiter's output), below the input (the limiter slews).
    for c in [small, large] {
        assert_eq!(c.amplitudes.len(), 2);
        assert!((c.amplitudes[0] - c.cycle.sigma).abs() < 1e-9 * c.cycle.sigma);
        assert!(c.amplitudes[1] < c.amplitudes[0]);
        // The balance with the describing function of the fine fixed-step run: the cycle solves
        // it to the oracle's own accuracy.
        let (a, w) = (c.cycle.sigma, c.cycle.w);
        let fine = fine_df(a, w, 0.5, 1.0, 200_000, 40);
        let resid = (1.0 + fine * l.l_jw(w)).norm();
        let n =
            dfstab::nonlinearity::Nonlinearity::branches(&l.chain_describing().unwrap().0, a, w)
                .unwrap()[0]
                .n;
        eprintln!(
            "cycle A {a:.10} w {w:.10} {:?}: |1 + N_fine L| = {resid:.2e}, |N - N_fine| = {:.2e}, amplitudes {:?}",
            c.cycle.stability,
            (n - fine).norm(),
            c.amplitudes
        );
        assert!(resid < 1e-6, "A {a} w {w}: {resid:e}");
        assert!(c.cycle.residual < 1e-9);
    }
    // Scaling: the rate and the limit doubled double every amplitude at the same frequencies.
    let l2 = Loop::siso(
        &plant2(),
        chain(&[Element::RateLimit { rate: 1.0 }, sat(2.0)]),
        "k",
        2.0,
    )
    .unwrap();
    let c2 = l2.chain_case().unwrap();
    assert_eq!(c2.cycles.len(), 2);
    for (p, q) in case.cycles.iter().zip(&c2.cycles) {
        assert!((2.0 * p.cycle.sigma - q.cycle.sigma).abs() < 1e-9 * q.cycle.sigma);
        assert!((p.cycle.w - q.cycle.w).abs() < 1e-9 * p.cycle.w);
    }
}

#[test]
fn runs_either_side_of_the_threshold_rest_or_reach_the_stable_cycle() {
    let l = two_cycle_loop();
    let case = l.chain_case().unwrap();
    let (threshold, stable) = (&case.cycles[0].cycle, &case.cycles[1].cycle);
    // Below the unstable cycle the run comes to rest; above it, it grows to the stable cycle.
    let below = run_from(&l, 0.9 * threshold.sigma);
    assert_eq!(below.outcome, Outcome::Equilibrium, "{below:?}");
    let above = run_from(&l, 1.1 * threshold.sigma);
    assert_eq!(above.outcome, Outcome::LimitCycle, "{above:?}");
    let (amp, w) = (above.amplitude.unwrap(), above.w.unwrap());
    let (ea, ew) = ((stable.sigma - amp).abs() / amp, (stable.w - w).abs() / w);
    eprintln!(
        "threshold A {:.4}; stable cycle: harmonic balance A {:.4} w {:.4}, run A {amp:.4} w {w:.4} \
         (errors {:.1} % and {:.1} %)",
        threshold.sigma,
        stable.sigma,
        stable.w,
        100.0 * ea,
        100.0 * ew
    );
    // The describing function's own error on this weakly filtering plant (measured: 13 % in
    // amplitude, 9 % in frequency).
    assert!(ea < 0.2 && ew < 0.15, "{ea} {ew}");
    // And from far above, the same cycle.
    let far = run_from(&l, 3.0 * stable.sigma);
    assert_eq!(far.outcome, Outcome::LimitCycle);
    assert!((far.amplitude.unwrap() - amp).abs() < 1e-3 * amp);
}

#[test]
fn a_far_rate_limit_gives_the_saturations_own_cycle() {
    // K/(s (s + 1) (s + 2)) with K = 10: the saturation's cycle at w = sqrt 2 where
    // N(A) = 6/K (the closed form), through the saturation's own closed-form harmonic balance
    // and through the chain's steady states.
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let single = Loop::siso(&tf, sat(1.0), "k", 10.0).unwrap();
    let lc = single
        .case(single.search_box(), false)
        .unwrap()
        .limit_cycles
        .cycles;
    assert_eq!(lc.len(), 1);
    let far = Loop::siso(
        &tf,
        chain(&[Element::RateLimit { rate: 1e6 }, sat(1.0)]),
        "k",
        10.0,
    )
    .unwrap();
    let c = far.chain_case().unwrap();
    assert_eq!(c.cycles.len(), 1, "{c:?}");
    let (p, q) = (&lc[0], &c.cycles[0].cycle);
    eprintln!(
        "saturation A {} w {}; chain A {} w {} (differences {:.1e}, {:.1e})",
        p.sigma,
        p.w,
        q.sigma,
        q.w,
        (p.sigma - q.sigma).abs(),
        (p.w - q.w).abs()
    );
    assert!((p.sigma - q.sigma).abs() < 1e-9 * p.sigma);
    assert!((p.w - q.w).abs() < 1e-9 && (q.w - 2f64.sqrt()).abs() < 1e-9);
    assert_eq!(p.stability, q.stability);
    // The limiter never slews: the saturation's input amplitude is the chain's.
    assert!((c.cycles[0].amplitudes[1] - q.sigma).abs() < 1e-9 * q.sigma);
}

#[test]
fn bad_chains_are_refused_by_name() {
    // A ring's chain has its own harmonic balance.
    let ring = dfstab::nonlinearity::Ring::new(vec![
        dfstab::nonlinearity::ring::Block::Nonlinear(Chain::from(sat(1.0))),
        dfstab::nonlinearity::ring::Block::Linear(plant2()),
        dfstab::nonlinearity::ring::Block::Nonlinear(Chain::from(sat(0.5))),
        dfstab::nonlinearity::ring::Block::Linear(plant2()),
    ])
    .unwrap();
    let l = Loop::from_ring(&ring, "k", 1.0).unwrap();
    let e = l.chain_describing().unwrap_err().to_string();
    assert!(e.contains("block"), "{e}");
    // A box outside the chain's steady states' reach is the search box's own error.
    let bad = SearchBox {
        n_sigma: 1,
        ..SearchBox::default()
    };
    let (df, _) = two_cycle_loop().chain_describing().unwrap();
    assert!(dfstab::balance::DfTable::new(&df, bad).is_err());
}

#[test]
fn the_rate_limited_vehicle_along_a_figure_12_curve_against_runs() {
    // Figure 12's curve a0 = 20, wn = 2 (no a1 is linearly stable): small motions grow to the
    // stable cycle. With the rate limit the describing function's stable cycle moves to a
    // larger command amplitude and a lower frequency; runs of the chain (rate limit > engine
    // with stops and sin) from a small start settle on it. Measured (the command `beta_c`'s
    // amplitude, rad): a1 = 25: harmonic balance A = 1.2508, w = 1.6834 against the run's
    // 1.2493, 1.6841 (0.1 %, 0.04 %); a1 = 35: 1.7702, 1.5724 against 1.7009, 1.6347 (4.1 %,
    // 3.8 %). Elsewhere on the curve the describing function does worse, and this test does
    // not hold it there: at a1 = 30 the run does not settle on a periodic cycle (an
    // oscillation, cycle-to-cycle change 2 %); at a1 = 50 harmonic balance gives 6.2775 at
    // w = 0.5357 against the run's 4.3566 at 0.8900 (44 %, 40 %); at a1 = 20 it finds no
    // stable cycle.
    for (a1, tol) in [(25.0, 0.01), (35.0, 0.06)] {
        let l = rate_limited_vehicle(a1);
        assert_eq!(l.element.kind_name(), "rate-limit > engine");
        let case = l.chain_case().unwrap();
        let stable: Vec<_> = case
            .cycles
            .iter()
            .filter(|c| c.cycle.stability == Stability::Stable)
            .collect();
        assert_eq!(stable.len(), 1, "a1 = {a1}: {case:?}");
        let c = &stable[0].cycle;
        let scale = 90f64.to_radians();
        let (a_hb, w_hb) = (c.sigma * scale, c.w);
        let tl = l.simulation_loop().unwrap();
        let mut x = vec![0.0; tl.state_len()];
        x[0] = 0.01;
        let run = simulate(&tl, &x, 300.0, &TimeSimSettings::default())
            .unwrap()
            .result;
        assert_eq!(run.outcome, Outcome::LimitCycle, "a1 = {a1}: {run:?}");
        let (a, w) = (run.amplitude.unwrap(), run.w.unwrap());
        let (ea, ew) = ((a_hb - a).abs() / a, (w_hb - w).abs() / w);
        eprintln!(
            "a1 = {a1}: harmonic balance A = {a_hb:.4} rad, w = {w_hb:.4}; run A = {a:.4}, w = {w:.4} \
             (errors {:.1} %, {:.1} %); engine input amplitude {:.4}",
            100.0 * ea,
            100.0 * ew,
            stable[0].amplitudes[1]
        );
        assert!(ea < tol && ew < tol, "a1 = {a1}: {ea} {ew}");
    }
}

#[test]
fn boundary_points_carry_every_elements_amplitude() {
    // Rate limit 0.5 then saturation 1 before `2/(s(s+1))`, continued in the gain: at every
    // point the first element's amplitude is the point's own, and the saturation's input (the
    // rate limiter's output) has the fundamental of the rate limiter's closed-form describing
    // function at the point's amplitude and `w`.
    let l = two_cycle_loop();
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: 4.0,
        ..Default::default()
    };
    let traced = l.chain_boundaries(&opts).unwrap();
    // The chain settles at every node of its table: no node unsettled.
    assert_eq!(traced.unsettled, 0);
    let branches = traced.branches;
    let rl = dfstab::ratelimit::RateLimiter::new(0.5).unwrap();
    let pts: Vec<_> = branches.iter().flat_map(|b| &b.points).collect();
    assert!(pts.len() > 5, "{} points", pts.len());
    for p in pts {
        let a = p.sigma;
        assert_eq!(p.amplitudes.len(), 2, "at k {}", p.a1);
        assert!(
            (p.amplitudes[0] - a).abs() < 1e-9 * a,
            "{:?} vs {a}",
            p.amplitudes
        );
        let second = rl.describing_function(a, p.w).unwrap().norm() * a;
        assert!(
            (p.amplitudes[1] - second).abs() < 1e-8 * second,
            "at k {}: {:?} vs {second}",
            p.a1,
            p.amplitudes
        );
    }
}

#[test]
fn a_chains_harmonic_ratio_is_the_single_elements_definition() {
    // A rate limit far above any reachable rate before a saturation 1, around
    // `8/(s(s+1)(s+2))`: the chain's `harmonic_ratio` (the output's harmonics 2..9 through L
    // over the fundamental, from the chain's steady state) against the clipped sine's
    // harmonics in closed form, derived here: with `sin(theta) = d/A` and `k` odd,
    // `b_k = (4/pi) [(A/2)(sin((k-1) theta)/(k-1) - sin((k+1) theta)/(k+1)) + d cos(k theta)/k]`
    // (quarter-wave symmetry; even harmonics vanish). The single element's own ratio (a
    // 2048-sample trapezoidal rule on the kinked waveform) is within 2e-6 of it.
    let plant3 = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let one = Loop::siso(&plant3, Chain::from(sat(1.0)), "k", 8.0).unwrap();
    let ch = Loop::siso(
        &plant3,
        chain(&[Element::RateLimit { rate: 1e6 }, sat(1.0)]),
        "k",
        8.0,
    )
    .unwrap();
    let want = one.case(one.search_box(), false).unwrap();
    let got = ch.chain_case().unwrap();
    assert_eq!(want.limit_cycles.cycles.len(), 1);
    assert_eq!(got.cycles.len(), 1);
    let (a, b) = (&want.limit_cycles.cycles[0], &got.cycles[0].cycle);
    assert!((a.sigma - b.sigma).abs() < 1e-8 * a.sigma);
    let (amp, w, d) = (b.sigma, b.w, 1.0f64);
    let th = (d / amp).asin();
    let pi = std::f64::consts::PI;
    let bk = |k: f64| {
        4.0 / pi
            * (0.5
                * amp
                * (((k - 1.0) * th).sin() / (k - 1.0) - ((k + 1.0) * th).sin() / (k + 1.0))
                + d * (k * th).cos() / k)
    };
    let b1 = 4.0 / pi * (0.5 * amp * (th - (2.0 * th).sin() / 2.0) + d * th.cos());
    let g = |x: f64| plant3.eval_jw(x).norm();
    let exact = [3.0, 5.0, 7.0, 9.0]
        .iter()
        .map(|&k| bk(k).abs() * g(k * w))
        .fold(0.0, f64::max)
        / (b1 * g(w));
    let (ha, hb) = (a.harmonic_ratio.unwrap(), b.harmonic_ratio.unwrap());
    eprintln!("harmonic ratio: closed form {exact:.12}, chain {hb:.12}, saturation alone {ha:.12}");
    assert!(exact > 1e-3, "{exact}");
    assert!((hb - exact).abs() < 1e-8 * exact, "chain {hb} vs {exact}");
    assert!(
        (ha - exact).abs() < 2e-6 * exact,
        "saturation {ha} vs {exact}"
    );
}
