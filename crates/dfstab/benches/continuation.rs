//! Criterion benchmarks of issue 11: one exact orbit with its exact monodromy for the worked
//! example (a0 20, a1 35, wn 2, xi 0.4, beta_l 45; Newton from its own section point slightly
//! perturbed), and a continued branch of 200 points (bifurcation detection off, no gain bound).
//! Targets: under 1 ms and under 0.3 s. Recorded medians (2 cores shared with other builds):
//! exact orbit 1.26 ms (2 Newton iterations, 4 return-map runs); branch 123 ms, but it ends
//! after 118 points (corrector failure near a1 = 403), not 200. After the generic continuation
//! core (issue 11, second part), at load average 5-7 on the 2 cores: exact orbit 1.85 ms (its
//! code is unchanged, so the difference is the load), branch 177 ms (still 118 points).

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::orbit::OrbitSettings;
use dfstab::time::continuation::{continue_orbit, ContinuationSettings};
use dfstab::time::orbit::{find_orbit, orbit_from_run};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    let lp = l.time_loop().unwrap();
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 0.2;
    let run = simulate(&lp, &init, 200.0, &TimeSimSettings::default()).unwrap();
    let os = OrbitSettings::default();
    let o = orbit_from_run(&lp, &run, &os).unwrap();
    let guess: Vec<f64> = o.state.iter().map(|x| x * (1.0 + 1e-4)).collect();
    let g = find_orbit(&lp, &guess, o.period, &os).unwrap();
    eprintln!(
        "worked example: sigma {:.6}, w {:.6}, {} iterations, {} maps",
        g.amplitude / 45f64.to_radians(),
        g.w,
        g.iterations,
        g.map_evaluations
    );
    c.bench_function("exact orbit with exact monodromy (worked example)", |b| {
        b.iter(|| find_orbit(&lp, &guess, o.period, &os).unwrap())
    });
    let s = ContinuationSettings {
        max_points: 200,
        detect: false,
        ..ContinuationSettings::default()
    };
    let br = continue_orbit(&l, &o, 1.0, &s).unwrap();
    eprintln!(
        "branch: {} points to a1 = {:.2} ({:?})",
        br.branches[0].points.len(),
        br.branches[0].points.last().unwrap().gain,
        br.branches[0].end
    );
    let mut g = c.benchmark_group("continuation");
    g.sample_size(10);
    g.bench_function("branch of 200 points (a1 from 35 up)", |b| {
        b.iter(|| continue_orbit(&l, &o, 1.0, &s).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
