//! Criterion benchmark of [`dfstab::orbit`]: Newton on the Poincaré return map of the closed loop
//! for the worked example (`a0 = 20`, `wn = 2`, `xi = 0.4`, `a1 = 35`), from the last section
//! crossing of a 60 s run (the run itself is outside the timing): the stable 45-degree cycle and the
//! unstable symmetric 90-degree cycle (two multipliers outside the unit circle); and the saddle
//! between the two runs either side of the `a1 = 12`, 90-degree threshold.
//!
//! Recorded medians (2 cores, load average about 2): 482 us (stable, 45 deg), 1.05 ms
//! (unstable, 90 deg), 833 us (the saddle).

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::orbit::{find_orbit, saddle_between, OrbitSettings};
use dfstab::simulate::{bisect_threshold, near_cycle_initial, simulate, InitialState, SimConfig};

fn worked(a1: f64, bl: f64) -> SimConfig {
    let mut c = SimConfig::new(0.4, 2.0, 20.0, a1);
    c.beta_limit_deg = bl;
    c.initial = InitialState {
        theta_deg: 5.0,
        ..Default::default()
    };
    c.t_end = 60.0;
    c
}

fn bench(c: &mut Criterion) {
    let s = OrbitSettings::default();
    let mut g = c.benchmark_group("orbit");
    for (label, bl) in [
        ("a1 35 beta_l 45 stable", 45.0),
        ("a1 35 beta_l 90 unstable", 90.0),
    ] {
        let cfg = worked(35.0, bl);
        let run = simulate(&cfg).unwrap();
        let n = run.crossings.len();
        let (a, b) = (run.crossings[n - 2], run.crossings[n - 1]);
        g.bench_function(label, |bch| {
            bch.iter(|| find_orbit(&cfg, b.y, b.t - a.t, &s).unwrap());
        });
    }
    // The a1 = 12 saddle: the runs just below and above the threshold of the start amplitude on
    // the linearised predicted cycle (sigma 2.052, w 0.637), bisected to 1e-9 beforehand.
    let mut base = worked(12.0, 90.0);
    base.t_end = 300.0;
    let make = |k: f64| {
        let mut x = base.clone();
        x.initial = near_cycle_initial(&base, k * 2.052, 0.637)?;
        Ok(x)
    };
    let t = bisect_threshold(make, 0.25, 2.0, 1e-9, 60).unwrap();
    g.bench_function("a1 12 beta_l 90 saddle", |bch| {
        bch.iter(|| saddle_between(&base, &t.lower_crossings, &t.upper_crossings, &s).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
