//! Benchmark: harmonic balance. `limit_cycles_one_gain_set`: every limit cycle for one gain set
//! (a0 = 20, a1 = 35, wn = 2, xi = 0.4; the table of N is built once per (xi, wn, beta_l) and reused,
//! so it is not part of this measurement; `df_table_build` measures it). Target: median under 2 ms.
//! `figure12_full`: the full figure-12 set (5 a0 x 4 wn, a1 up to 80, xi = 0.4), tables included.
//! Target: under 1 s. All use the engine with stops (`EngineDf`, beta_l = 90 deg, default branch);
//! `*_saturated` repeat them with the closed-form test nonlinearity `SaturatedEngine`.
//!
//! Medians recorded 2026-12-14 on the shared 2-core machine under a load average of about 5.7 (other
//! builds running): limit_cycles_one_gain_set 0.87 ms (saturated 0.68 ms), df_table_build 17 ms,
//! figure12_full 1.45 s (saturated 0.14 s). `dfstab boundaries` for the same set used 0.97 s of CPU
//! time in all, so on an idle 2-core machine the figure-12 set takes about 0.5-0.6 s; under that load
//! the 1 s target is not met. Near grazing the engine's N costs up to 1 ms a value (fallback to the
//! full steady-state search), which dominates the continuation.
#![allow(missing_docs)] // criterion_group! generates an undocumented function

use criterion::{criterion_group, criterion_main, Criterion};
use dfstab::balance::{
    boundaries, limit_cycles, ContinuationOptions, DfTable, LinearPart, SaturatedEngine, SearchBox,
};
use dfstab::describing::EngineDf;
use dfstab::vehicle::Vehicle;

fn bench(c: &mut Criterion) {
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = SaturatedEngine {
        xi: 0.4,
        wn: 2.0,
        beta_limit_rad: std::f64::consts::FRAC_PI_2,
    };
    let table = DfTable::new(&nl, SearchBox::default()).unwrap();
    let lp = LinearPart::paper(&plant, 20.0, 35.0);
    c.bench_function("limit_cycles_one_gain_set_saturated", |b| {
        b.iter(|| limit_cycles(&table, &lp).unwrap())
    });
    let eng = EngineDf::new(0.4, 2.0, 90.0).unwrap();
    let etable = DfTable::new(&eng, SearchBox::default()).unwrap();
    c.bench_function("limit_cycles_one_gain_set", |b| {
        b.iter(|| limit_cycles(&etable, &lp).unwrap())
    });
    c.bench_function("df_table_build", |b| {
        b.iter(|| DfTable::new(&eng, SearchBox::default()).unwrap())
    });
    let mut g = c.benchmark_group("figure12");
    g.sample_size(10);
    g.bench_function("figure12_full", |b| {
        b.iter(|| {
            boundaries(
                |wn| EngineDf::new(0.4, wn, 90.0),
                &plant,
                0.4,
                &[10.0, 20.0, 30.0, 40.0, 50.0],
                &[2.0, 3.0, 4.0, 5.0],
                SearchBox::default(),
                &ContinuationOptions::default(),
                &|| {},
            )
            .unwrap()
        })
    });
    g.bench_function("figure12_full_saturated", |b| {
        b.iter(|| {
            boundaries(
                |wn| {
                    Ok(SaturatedEngine {
                        xi: 0.4,
                        wn,
                        beta_limit_rad: std::f64::consts::FRAC_PI_2,
                    })
                },
                &plant,
                0.4,
                &[10.0, 20.0, 30.0, 40.0, 50.0],
                &[2.0, 3.0, 4.0, 5.0],
                SearchBox::default(),
                &ContinuationOptions::default(),
                &|| {},
            )
            .unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
