//! Criterion benchmark of [`dfstab::time`] on a 12th-order loop with the engine: the paper's
//! rigid vehicle and autopilot (`a0 = 20`, `a1 = 35`, 3 states) followed by four second-order
//! low-pass filters (`wn` = 40, 50, 60, 80 rad/s, damping 0.7) and a first-order one (100 rad/s),
//! closed around the engine with 45-degree stops (`xi = 0.4`, `wn = 2`, `u = sin(beta)`): a 300 s
//! simulation from a small state (it settles on the limit cycle), and one exact orbit (Newton on
//! the return map with its multipliers, from the last section crossing of that run; the run is
//! outside the timing).
//!
//! Targets (issue 10): under 20 ms each. Recorded medians (2 cores, load average about 6 from
//! other jobs): 300 s simulation 45.9 ms (10 051 steps, about 4.6 us a step for the 16-slot
//! state), exact orbit 27.0 ms (1 Newton iteration, 31 periods of integration: two
//! finite-difference Jacobians of 14 columns). Both miss the target on this loaded machine; the
//! step count is set by the 80 and 100 rad/s filters (DOP853 at `rtol` 1e-10 takes about 33 steps
//! a second). With filters at 15-30 rad/s the same loop takes 5 610 steps and the orbit 17 periods
//! (the last Newton Jacobian reused for the multipliers).
//!
//! Session 8 (2026-12-22), against the binary of session 7 in the same minutes: 300 s simulation
//! 10.66-11.31 ms (old 14.62-15.62 ms; the step growth limit of 1.1 and the sparse `A x`), exact
//! orbit 8.22-8.47 ms (old 8.27-8.32 ms).

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::orbit::find_orbit;
use dfstab::time::orbit::OrbitSettings;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

fn filtered_paper_loop() -> TimeLoop {
    let tf = |n: Vec<f64>, d: Vec<f64>| Tf::new(Poly::new(n), Poly::new(d)).unwrap();
    let l = Vehicle::max_q()
        .plant()
        .unwrap()
        .mul(&tf(vec![20.0, 35.0], vec![1.0]));
    let mut ss = StateSpace::from_tf(&l).unwrap();
    for w in [40.0, 50.0, 60.0, 80.0] {
        let f = tf(vec![w * w], vec![w * w, 1.4 * w, 1.0]);
        ss = ss.series(&StateSpace::from_tf(&f).unwrap());
    }
    let f = tf(vec![100.0], vec![100.0, 1.0]);
    ss = ss.series(&StateSpace::from_tf(&f).unwrap());
    assert_eq!(ss.order(), 12);
    TimeLoop::new(ss, Element::engine(0.4, 2.0, 45.0).unwrap()).unwrap()
}

fn bench(c: &mut Criterion) {
    let lp = filtered_paper_loop();
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 1e-3;
    let s = TimeSimSettings::default();
    // The orbit starts from the last crossing of a run with the step growth limited to 10, as it
    // did before the default became 1.1: the run has not settled (outcome `Oscillation`), and from
    // the crossing of a run at 1.1 Newton needs 2 iterations instead of 1 (4 maps, 11.0 ms against
    // 3 maps, 7.8 ms): a different start, not slower orbit code.
    let seed = TimeSimSettings {
        max_step_growth: 10.0,
        ..s
    };
    let run = simulate(&lp, &init, 300.0, &seed).unwrap();
    let os = OrbitSettings::default();
    let n = run.crossings.len();
    let (a, b) = (&run.crossings[n - 2], &run.crossings[n - 1]);
    let orbit = find_orbit(&lp, &b.state, b.t - a.t, &os).unwrap();
    eprintln!(
        "12th-order loop: {:?}, sigma {:.6}, w {:.6}, steps {}; orbit sigma {:.6}, w {:.6}, rho {:.4}, {} maps, {} iterations",
        run.result.outcome,
        run.result.amplitude.unwrap_or(0.0) / 45f64.to_radians(),
        run.result.w.unwrap_or(0.0),
        run.result.steps,
        orbit.amplitude / 45f64.to_radians(),
        orbit.w,
        orbit.spectral_radius,
        orbit.map_evaluations,
        orbit.iterations
    );
    let mut g = c.benchmark_group("loop_time");
    g.bench_function("12th order + engine: 300 s simulation", |bch| {
        bch.iter(|| simulate(&lp, &init, 300.0, &s).unwrap());
    });
    g.bench_function("12th order + engine: exact orbit", |bch| {
        bch.iter(|| find_orbit(&lp, &b.state, b.t - a.t, &os).unwrap());
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);
