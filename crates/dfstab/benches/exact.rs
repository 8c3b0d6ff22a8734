//! Criterion benchmark of issue 11: the exact curves of all 20 `(a0, wn)` pairs of figure 12
//! (`xi = 0.4`, `beta_l = 90`, `a0` 10..50, `wn` 2..5; [`dfstab::paper::exact::exact_curves`]
//! with the default settings, the describing-function curves computed once outside the timing).
//! Target: under 10 s on the 2-core machine. Recorded median: 13.98 s (10 samples, range
//! 12.0-16.4 s; load average 4-5 on the 2 cores shared with other builds): not met.
//!
//! After the faster exact monodromy (stack matrices, balanced Padé exponential) and the
//! continuation's return-map bound following the branch's period: 17.0 s (10 samples, range
//! 15.3-18.7 s, load average 5-7): still not met, and not comparable to the figure above. The
//! fix lets four branches (`wn = 2`, `a0 = 20..50`) that used to stop with `CorrectorFailed` once
//! their period passed three times the seed's run on to 120 points (5001 points in all instead of
//! 4769), through the large unstable cycles of period up to 15 s, whose points cost about five
//! times an ordinary one. Single runs of the same code at the same load: 9.96 s with the old
//! bound, 13.9 s with the new one.
//!
//! And the exact part of `dfstab report --exact` ([`dfstab::paper::exact_figures`]): the exact
//! curves of all 40 `(xi, a0, wn)` curves of figures 12 and 13 with the verdict comparison,
//! the boundary sets traced once outside the timing. Target (the whole `report --exact`):
//! under 10 s. Recorded median: 57.9 s (10 samples, range 30.7-102.5 s; load average 7-9 on
//! the 2 cores, shared with other helpers' builds and one of this branch's): not met. The
//! whole `dfstab report --exact` took 54-67 s wall (`/usr/bin/time -v`, load average 6-8),
//! the exact curves running beside the simulation checkpoints; the plain report took 14 s
//! under the same load.
//!
//! On the quiet machine (no other work), after merging the speed work: the 20 figure-12 curves
//! 4.530 s (10 samples, estimate 4.258-4.948 s): met. The whole `dfstab report --exact`
//! (`/usr/bin/time`, three runs): 10.28, 10.47 and 10.84 s wall, 19.9-21.0 s CPU (both cores
//! busy to the end: the 40 exact curves finish at 9.65-10.20 s, the simulation checkpoints at
//! 4.6-5.0 s, the drawing and files take 0.6 s): just above the 10 s target, not met.
//!
//! Session 7, after the sixth-order Magnus step, the stalled-corrector rule and the monodromy's
//! matrices at the capacity of the active coordinates: the 20 figure-12 curves **3.123 s** (10
//! samples, estimate 2.922-3.351 s); the exact part of `report --exact` **5.536 s** (5.407-5.678
//! s). The whole `dfstab report --exact` (`/usr/bin/time`, five runs in a row): 7.95, 8.29, 8.76,
//! 8.80 and 9.26 s wall (median 8.76 s), 15.3-17.9 s CPU; forty minutes later, five more:
//! 6.99-7.53 s (median 7.26 s, 13.5-14.6 s CPU): under the 10 s target. This machine's
//! speed varies by a third from one minute to the next (the same binary's plain report took
//! 2.4 s and, half an hour later, 4.2 s), so compare figures taken back to back only.

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::balance::{boundaries, ContinuationOptions, SearchBox};
use dfstab::describing::EngineDf;
use dfstab::paper::exact::{exact_curves, ExactSettings};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let v = Vehicle::max_q();
    let plant = v.plant().unwrap();
    let df = boundaries(
        |wn| EngineDf::new(0.4, wn, 90.0),
        &plant,
        0.4,
        &[10.0, 20.0, 30.0, 40.0, 50.0],
        &[2.0, 3.0, 4.0, 5.0],
        SearchBox::default(),
        &ContinuationOptions::default(),
        &|| {},
    )
    .unwrap();
    let s = ExactSettings::default();
    let mut g = c.benchmark_group("exact");
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(1));
    g.measurement_time(Duration::from_secs(60));
    g.bench_function("figure 12: exact curves of 20 (a0, wn) pairs", |b| {
        b.iter(|| exact_curves(&v, &df, 90.0, &s).unwrap())
    });
    let par = dfstab::paper::Parameters::paper(90.0);
    let sets: Vec<dfstab::paper::BoundarySet> = par
        .boundary_xi
        .iter()
        .map(|&xi| dfstab::paper::BoundarySet {
            xi,
            beta_limit_deg: 90.0,
            curves: boundaries(
                |wn| EngineDf::new(xi, wn, 90.0),
                &plant,
                xi,
                &par.boundary_a0,
                &par.boundary_wn,
                SearchBox::default(),
                &ContinuationOptions {
                    a1_max: par.boundary_a1_max,
                    ..ContinuationOptions::default()
                },
                &|| {},
            )
            .unwrap(),
        })
        .collect();
    g.bench_function(
        "report --exact: exact figures 12-13 and verdicts (40 curves)",
        |b| b.iter(|| dfstab::paper::exact_figures(&v, &par, &sets, &s, &|_| {}).unwrap()),
    );
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
