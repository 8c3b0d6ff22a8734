//! Benchmark: the general loop on the 12th-order vehicle of `plant::example_12th_order` (rigid body,
//! 3 bending modes, 2 filters), engine `xi = 0.4, wn = 2, beta_l = 45 deg`, `a0 = 20`, `a1 = 35`
//! (issue 10 targets: stable `a1` intervals under 1 ms, harmonic balance at one gain under 5 ms, a
//! 300 s simulation under 20 ms, an exact orbit under 20 ms).
//!
//! Medians recorded 2026-12-15 on the shared 2-core machine (load average about 2.5-3, one other
//! build running; `--warm-up-time 1 --measurement-time 4`): `loop12_stable_a1_intervals` 14.5 us,
//! `loop12_harmonic_balance_one_gain` 0.43 ms (table of N built once), `loop12_simulate_300s`
//! 50.4 ms, `loop12_exact_orbit_from_its_point` 6.9 ms (exact monodromy with saltation matrices).
//!
//! `loop12_simulate_300s` after the speed work of issue 10 (DOP853 stage sums vectorised over the
//! components, `A x` and `e = -C x` in one pass over padded columns, a polynomial `sin` on
//! `|beta| <= pi/4`, `TimeSimSettings::atol` 1e-10 instead of 1e-12: 11 123 accepted steps instead
//! of 18 583, 364 events), the old and the new binary run alternately at load average 3.9-4.8
//! (two other engineers building; `--warm-up-time 2 --measurement-time 8`): old 70.8, 73.5,
//! 66.8 ms, new 24.6, 23.2, 17.1 ms in three rounds (ratios 0.35, 0.32, 0.26; at the 50.4 ms of
//! the quieter record they put it at 13-18 ms). In two earlier rounds of every bench (load
//! 3.5-7.5, `--measurement-time 4`): `loop12_stable_a1_intervals` 22.3 / 16.5 us old, 20.7 / 27.3 us new;
//! `loop12_harmonic_balance_one_gain` 0.65 / 0.45 ms old, 0.60 / 0.77 ms new (untouched code:
//! the spread is the load); `loop12_exact_orbit_from_its_point` 10.2 / 9.7 ms old, 9.0 / 7.7 ms
//! new.
//!
//! Session 7, measured (not extrapolated) in a fast spell of the machine, when the report bench
//! ran at 2.30 s (`--warm-up-time 2 --measurement-time 6`): `loop12_stable_a1_intervals` 20.0 us,
//! `loop12_harmonic_balance_one_gain` 0.774 ms, `loop12_simulate_300s` **27.45 ms**,
//! `loop12_exact_orbit_from_its_point` 6.15 ms. Eight alternating runs of the binaries with and
//! without session 7's written-out Runge-Kutta stages gave 27.0-27.5 and 26.5-28.4 ms: the same.
//! **The 300 s simulation misses its 20 ms target**: the 13-18 ms above was inferred from
//! ratios, never measured on a quiet machine. About 2.4 us a step (11 123 steps): DOP853's stage
//! sums 41 %, the right-hand side (`A x` over 12 padded columns of 16) 33 %, the observers (tracks,
//! fundamentals, section crossings) 15 %.
//!
//! Session 8 (2026-12-22), the commits of that day (`fbe19e03`..) against the binary of session 7
//! (`c956e445`), run back to back in one spell (`--warm-up-time 1 --measurement-time 4`):
//! `loop12_simulate_300s` **18.15-20.08 ms** over six runs (median of the medians 18.6 ms: 18.15,
//! 18.37, 18.51, 18.65, 19.23, 20.08), against 24.65-27.39 ms for the old binary in the same
//! minutes; `loop12_stable_a1_intervals` 19.3-20.3 us, `loop12_harmonic_balance_one_gain`
//! 0.64-0.72 ms, `loop12_exact_orbit_from_its_point` 5.72-6.11 ms (old: 19.4 us, 0.66 ms,
//! 6.39 ms). What changed: the general loop's simulation limits the growth of a step to 1.1
//! (`TimeSimSettings::max_step_growth`: 700 rejected steps instead of 3 230, 15 % fewer
//! evaluations of the right-hand side), `A x` over the nonzero entries of `A` grouped by row
//! length (8-10 %), stages and interpolants filled in place, and the event search no longer
//! zeroes 33 state vectors a call. The machine's speed still varies by a third from minute to
//! minute (the old binary took 27-46 ms in the slow spells of the same morning), so only figures
//! taken together compare.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::loopfile::LoopSpec;
use dfstab::time::orbit::OrbitSettings;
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
