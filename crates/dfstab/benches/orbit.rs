//! Criterion benchmark of [`dfstab::time::orbit`] on the paper's loop (`Loop::lester`): Newton on
//! the Poincaré return map with the exact monodromy for the worked example (`a0 = 20`, `wn = 2`,
//! `xi = 0.4`, `a1 = 35`), from the last section crossing of a 60 s run (the run itself is
//! outside the timing): the stable 45-degree cycle and the unstable symmetric 90-degree cycle (two
//! multipliers outside the unit circle); and the saddle between the two runs either side of the
//! `a1 = 12`, 90-degree threshold.
//!
//! Recorded medians of the paper's orbit code it replaced (finite-difference Jacobian, section
//! `theta' = 0`; 2 cores, load average about 2): 482 us (stable, 45 deg), 1.05 ms (unstable,
//! 90 deg), 833 us (the saddle).
//!
//! Session 5 (helper house4), main's bench binary and this branch's alternated twice, 3 s
//! measurements, load average 7-8: stable 45 deg 592/849 us (main) against 914/793 us (branch),
//! unstable 90 deg 2.28/2.40 ms against 2.19/1.94 ms, the saddle 971 us/1.20 ms against
//! 1.10/1.02 ms: no difference beyond the load's noise (the branch does not touch the orbit
//! search's arithmetic), within the 10 % of main.
//!
//! Session 6 (helper house5; nothing in the orbit search changed), main's bench binary and this
//! branch's alternated twice, 3 s measurements, load average 7-8: stable 45 deg 1.14 ms/965 us
//! (main) against 1.12/1.09 ms (branch), unstable 90 deg 3.03/3.17 ms against 2.50/3.37 ms, the
//! saddle 1.27/1.30 ms against 1.40/1.15 ms: main within the noise, within 10 %.

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::time::input::InitialState;
use dfstab::time::orbit::{find_orbit, OrbitSettings};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::threshold::{bisect_threshold, saddle_between, Excitation};
use dfstab::time::TimeLoop;
use dfstab::vehicle::Vehicle;

fn worked(a1: f64, bl: f64) -> (Loop, TimeLoop) {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, a1, 0.4, 2.0, bl).unwrap();
    let tl = l.time_loop().unwrap();
    (l, tl)
}

fn bench(c: &mut Criterion) {
    let s = OrbitSettings::default();
    let sim = TimeSimSettings::default();
    let mut g = c.benchmark_group("orbit");
    for (label, bl) in [
        ("a1 35 beta_l 45 stable", 45.0),
        ("a1 35 beta_l 90 unstable", 90.0),
    ] {
        let (_, tl) = worked(35.0, bl);
        let x0 = InitialState {
            theta_deg: 5.0,
            ..Default::default()
        }
        .to_state(&tl)
        .unwrap();
        let run = simulate(&tl, &x0, 60.0, &sim).unwrap();
        let n = run.crossings.len();
        let (a, b) = (&run.crossings[n - 2], &run.crossings[n - 1]);
        g.bench_function(label, |bch| {
            bch.iter(|| find_orbit(&tl, &b.state, b.t - a.t, &s).unwrap());
        });
    }
    // The a1 = 12 saddle: the runs just below and above the threshold of the start amplitude on
    // the linearised predicted cycle (sigma 2.052, w 0.637), bisected to 1e-9 beforehand.
    let (l, tl) = worked(12.0, 90.0);
    let n = tl.order();
    let base = l.cycle_start(2.052, 0.637).unwrap();
    let make = |k: f64| {
        let mut x = l.cycle_start(k * 2.052, 0.637)?;
        for (xi, bi) in x.iter_mut().zip(&base).take(n) {
            *xi = k * bi;
        }
        Ok(Excitation::state(x))
    };
    let t = bisect_threshold(&tl, make, 0.25, 2.0, 1e-9, 60, 300.0, &sim).unwrap();
    g.bench_function("a1 12 beta_l 90 saddle", |bch| {
        bch.iter(|| saddle_between(&tl, &t.at_lower, &t.at_upper, &s).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
