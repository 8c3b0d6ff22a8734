//! Benchmark: a study of 10,000 cases at one flight condition (the Appendix B vehicle; 10 a0 x
//! 100 a1 gain sets x 10 dispersion samples, Monte Carlo on pitch_stiffness and control_moment;
//! linear interval, limit cycles and verdict for each case; the engine is not dispersed, so one
//! describing-function table serves every case), run through `study::run::run_cases` in a rayon
//! ThreadPool of 1 and of 2 threads. Targets: under 10 s with 2 threads on a 2-core machine;
//! 2 threads at least 1.7 times as fast as 1.
//!
//! Medians recorded 2026-12-15 on the shared 2-core machine under a load average of 7-9 (two other
//! engineers' builds and tests): 1 thread 16.26 s, 2 threads 16.49 s. Under that load the process
//! gets about one core in all, so neither target can be judged from these wall times. CPU time of
//! the same 10,000 cases through `dfstab study` was 6.1 s (user), so on an idle machine one thread
//! takes about 6 s and two about 3 s if the cases scale (they are independent; the only serial
//! part is writing the rows).
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::study::run::run_cases;
use dfstab::study::Study;

const STUDY: &str = r#"
name = "bench 1e4"
seed = 1
[engine]
xi = 0.4
wn = 3.0
beta_limit_deg = 45.0
[gains]
a0 = { from = 2.0, to = 20.0, count = 10 }
a1 = { from = 2.0, to = 60.0, count = 100 }
[dispersions]
method = "monte-carlo"
cases = 9
[[dispersion]]
parameter = "pitch_stiffness"
distribution = "uniform"
low = -0.25
high = 0.25
[[dispersion]]
parameter = "control_moment"
distribution = "normal"
sd = 0.05
low = -0.15
high = 0.15
[[condition]]
time = 62.0
name = "max-q"
vehicle = { normal_damping = -8.955e-3, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -2.655e-2, control_moment = 7.29e-2 }
"#;

fn bench(c: &mut Criterion) {
    let study = Study::parse(STUDY, &|p| {
        Err(dfstab::Error::invalid(p, 0.0, "the bench names no files"))
    })
    .unwrap();
    assert_eq!(study.total_cases(), 10_000);
    let mut g = c.benchmark_group("study");
    g.sample_size(10);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        g.bench_function(format!("cases_10000_threads_{threads}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    let mut n = 0usize;
                    run_cases(&study, 0..study.total_cases(), 256, &mut |rows| {
                        n += rows.len();
                        Ok(true)
                    })
                    .unwrap();
                    assert_eq!(n, 10_000);
                })
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
