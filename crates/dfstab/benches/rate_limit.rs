//! Benchmarks of the rate limiter's closed-form describing function (`dfstab::ratelimit`) at a few
//! `rho = R/(A w)`: the triangle wave (closed form only), partial tracking (one Brent solve of the
//! catch-up phase plus the piece integrals) and tracking. Quoted as criterion medians.
//!
//! Medians on the shared 2-core machine (load about 5, `--warm-up-time 1 --measurement-time 3`):
//!
//! | case                  | median   |
//! |-----------------------|----------|
//! | triangle rho 0.1      | 43 ns    |
//! | partial rho 0.6       | 0.50 us  |
//! | partial rho 0.9       | 0.73 us  |
//! | partial rho 0.999999  | 1.51 us  |
//! | tracking rho 1.5      | 14 ns    |

// criterion_group! generates an undocumented public function
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use dfstab::ratelimit::RateLimiter;

fn describing_function(c: &mut Criterion) {
    let rl = RateLimiter::new(1.0).unwrap();
    let mut g = c.benchmark_group("rate_limit_df");
    for (name, rho) in [
        ("triangle_rho0.1", 0.1),
        ("partial_rho0.6", 0.6),
        ("partial_rho0.9", 0.9),
        ("partial_rho0.999999", 0.999_999),
        ("tracking_rho1.5", 1.5),
    ] {
        let a = 1.0 / rho;
        g.bench_function(name, |b| {
            b.iter(|| {
                rl.describing_function(black_box(a), black_box(1.0))
                    .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, describing_function);
criterion_main!(benches);
