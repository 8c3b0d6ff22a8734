//! Criterion benchmarks of issue 11: one exact orbit with its exact monodromy for the worked
//! example (a0 20, a1 35, wn 2, xi 0.4; Newton from its own section point slightly perturbed) at
//! beta_l 45 (stable) and beta_l 90 (the unstable symmetric cycle), and a continued branch of 200
//! points (beta_l 45 from a1 = 35 up, bifurcation detection off, no gain bound; the bench asserts
//! that it has 200 points). Targets: under 1 ms and under 0.3 s.
//!
//! Recorded medians (2 cores shared with other builds): exact orbit 1.26 ms (2 Newton iterations,
//! 4 return-map runs); branch 123 ms, but it ended after 118 points (corrector failure near
//! a1 = 403), not 200. After the generic continuation core (issue 11, second part), at load average
//! 5-7: exact orbit 1.85 ms, branch 177 ms (still 118 points).
//!
//! Before the speed work, at load average 7: exact orbit 3.05 ms, branch 228 ms (118 points).
//! After it (exact monodromy on stack matrices with the balanced Padé exponential; the return-map
//! bound following the branch's period), at load average 7-9: exact orbit 1.13 ms (beta_l 45),
//! 1.34 ms (beta_l 90; both 2 iterations, 4 runs), branch 172 ms with 200 points (to a1 = 712).
//! The 1 ms target is not shown met at this load; whether it holds on a quieter machine was not
//! measured (the old code's 1.26 ms and 3.05 ms above differ by 2.4 times in load alone).
//!
//! On the quiet machine (no other work, load average 1.4-2.1 from the bench itself), after the
//! merge of the speed work with the period-doubling continuation: exact orbit 0.798 ms (beta_l 45,
//! estimate 0.775-0.823 ms) and 0.929 ms (beta_l 90, 0.899-0.966 ms); branch of 200 points 98.0 ms
//! (96.9-99.4 ms). All three targets met.
//!
//! Session 7 (sixth-order Magnus steps of 0.05 s; the stalled-corrector rule): exact orbit 1.048 ms
//! (beta_l 45, estimate 1.044-1.051 ms; over the 1 ms target) and 0.744 ms (beta_l 90). Then with
//! the monodromy's matrices at the capacity of the active coordinates (5 instead of 8 for this
//! loop; bit-identical): **0.561 ms** (beta_l 45, 0.543-0.584 ms) and **0.632 ms** (beta_l 90,
//! 0.608-0.662 ms); branch of 200 points **109.0 ms** (92.4-133.9 ms; the machine's speed varied by
//! a third between runs). All three targets met.

// criterion_group! generates an undocumented function.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::feedback::Loop;
use dfstab::time::continuation::{continue_orbit, ContinuationSettings};
use dfstab::time::orbit::OrbitSettings;
use dfstab::time::orbit::{find_orbit, orbit_from_run, LoopOrbit};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

/// The worked example at `beta_l`: the loop and its orbit from the end of a 200 s run.
fn worked(beta_l: f64) -> (Loop, dfstab::time::TimeLoop, LoopOrbit) {
    let l = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, beta_l).unwrap();
    let lp = l.time_loop().unwrap();
    let mut init = vec![0.0; lp.state_len()];
    init[0] = 0.2;
    let run = simulate(&lp, &init, 200.0, &TimeSimSettings::default()).unwrap();
    let o = orbit_from_run(&lp, &run, &OrbitSettings::default()).unwrap();
    (l, lp, o)
}

fn bench(c: &mut Criterion) {
    let os = OrbitSettings::default();
    let mut keep = None;
    for (label, bl) in [
        ("exact orbit with exact monodromy (worked example)", 45.0),
        (
            "exact orbit with exact monodromy (worked example, beta_l 90, unstable)",
            90.0,
        ),
    ] {
        let (l, lp, o) = worked(bl);
        let guess: Vec<f64> = o.state.iter().map(|x| x * (1.0 + 1e-4)).collect();
        let g = find_orbit(&lp, &guess, o.period, &os).unwrap();
        eprintln!(
            "worked example, beta_l {bl}: sigma {:.6}, w {:.6}, {:?}, {} iterations, {} maps",
            g.amplitude / f64::to_radians(bl),
            g.w,
            g.stability,
            g.iterations,
            g.map_evaluations
        );
        c.bench_function(label, |b| {
            b.iter(|| find_orbit(&lp, &guess, o.period, &os).unwrap())
        });
        if keep.is_none() {
            keep = Some((l, o));
        }
    }
    let (l, o) = keep.unwrap();
    let s = ContinuationSettings {
        max_points: 200,
        detect: false,
        ..ContinuationSettings::default()
    };
    let br = continue_orbit(&l, &o, 1.0, &s).unwrap();
    assert_eq!(br.branches[0].points.len(), 200, "{:?}", br.branches[0].end);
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
