//! Benchmark: the general loop on the 12th-order vehicle of `plant::example_12th_order` (rigid body,
//! 3 bending modes, 2 filters), engine `xi = 0.4, wn = 2, beta_l = 45 deg`, `a0 = 20`, `a1 = 35`
//! (issue 10 targets: stable `a1` intervals under 1 ms, harmonic balance at one gain under 5 ms, a
//! 300 s simulation under 20 ms, an exact orbit under 20 ms).
//!
//! Medians recorded 2026-12-15 on the shared 2-core machine (load average about 2.5-3, one other
//! build running; `--warm-up-time 1 --measurement-time 4`): `loop12_stable_a1_intervals` 14.5 us,
//! `loop12_harmonic_balance_one_gain` 0.43 ms (table of N built once), `loop12_simulate_300s`
//! 50.4 ms (13 682 accepted DOP853 steps at rtol 1e-10, 173 events: about 3.7 us a step with the
//! 16-slot state; the 20 ms target is missed, the step count is set by the accuracy on the 33 rad/s
//! bending mode and the 50 rad/s filter), `loop12_exact_orbit_from_its_point` 6.9 ms (exact
//! monodromy with saltation matrices).
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::loopfile::LoopSpec;
use dfstab::orbit::OrbitSettings;
use dfstab::time::{orbit::find_orbit, orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};

fn twelfth() -> Loop {
    LoopSpec::Vehicle {
        plant: dfstab::plant::example_12th_order(),
        a0: 20.0,
        a1: 35.0,
        xi: 0.4,
        wn: 2.0,
        beta_limit_deg: 45.0,
    }
    .build()
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let l = twelfth();
    c.bench_function("loop12_stable_a1_intervals", |b| {
        b.iter(|| l.stable_gains().unwrap())
    });
    // The table of N does not depend on the gain: built once, as for the paper's
    // `limit_cycles_one_gain_set` (benches/balance.rs).
    let df = l.describing(false).unwrap();
    let table = dfstab::balance::DfTable::new(&df, l.search_box()).unwrap();
    c.bench_function("loop12_harmonic_balance_one_gain", |b| {
        b.iter(|| l.case_in(&table).unwrap())
    });
    let tl = l.time_loop().unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    x0[tl.order()] = 0.05;
    let settings = TimeSimSettings::default();
    c.bench_function("loop12_simulate_300s", |b| {
        b.iter(|| simulate(&tl, &x0, 300.0, &settings).unwrap())
    });
    let run = simulate(&tl, &x0, 300.0, &settings).unwrap();
    let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
    c.bench_function("loop12_exact_orbit_from_its_point", |b| {
        b.iter(|| find_orbit(&tl, &o.state, o.period, &OrbitSettings::default()).unwrap())
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = bench
}
criterion_main!(benches);
