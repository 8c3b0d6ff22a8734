//! A fine fixed-step run of a rate limiter then a saturation under `A sin(w t)`, written
//! independently of the library's event-exact chain (tests/chain_df.rs, tests/chain_balance.rs):
//! the oracle of the chain's describing function.

use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::statics::StaticNonlinearity;
use num_complex::Complex64;

/// A unit-slope saturation at `limit`.
pub fn sat(limit: f64) -> Element {
    Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: limit,
        },
    }
}

/// The chain of `stages`, each an element.
pub fn chain(stages: &[Element]) -> Chain {
    Chain::new(stages.iter().map(|e| Stage::Element(*e)).collect()).unwrap()
}

/// The ideal rate limiter's output after `dt` from `s0`, its input linear from `e0` to `e1`
/// (as in tests/chain_time.rs): slewing at `rate` towards the input until it catches it, then
/// tracking it if the input's slope is within the rate, else slewing on.
pub fn limiter_step(s0: f64, e0: f64, e1: f64, rate: f64, dt: f64) -> f64 {
    let g = (e1 - e0) / dt;
    let d0 = e0 - s0;
    let after_catch = |tc: f64| {
        if g.abs() <= rate {
            e1
        } else {
            e0 + g * tc + g.signum() * rate * (dt - tc)
        }
    };
    if d0 == 0.0 {
        return after_catch(0.0);
    }
    let dir = d0.signum();
    let closing = rate - dir * g;
    if closing > 0.0 {
        let tc = dir * d0 / closing;
        if tc < dt {
            return after_catch(tc);
        }
    }
    s0 + dir * rate * dt
}

/// The fundamental of `sat(limit, rate_limit(rate, A sin wt))` over `u`'s fundamental of `A sin`,
/// by `m` fixed steps a period: the limiter by [`limiter_step`] on the sampled input, run from
/// rest for `periods` periods, the last one's fundamental by the trapezoidal rule on the samples
/// (exact for the trigonometric polynomials of a periodic signal up to its aliasing; the kinks
/// of the limiter's and saturation's output make it second order in `1/m`).
#[allow(dead_code)] // tests/chain_time.rs takes the limiter step only
pub fn fine_df(
    amplitude: f64,
    w: f64,
    rate: f64,
    limit: f64,
    m: usize,
    periods: usize,
) -> Complex64 {
    let period = 2.0 * std::f64::consts::PI / w;
    let dt = period / m as f64;
    let mut s = 0.0;
    let mut acc = Complex64::new(0.0, 0.0);
    let mut e_prev = 0.0;
    for k in 1..=periods * m {
        let t = k as f64 * dt;
        let e = amplitude * (w * t).sin();
        s = limiter_step(s, e_prev, e, rate, dt);
        e_prev = e;
        if k > (periods - 1) * m {
            let u = s.clamp(-limit, limit);
            acc += Complex64::new((w * t).cos(), -(w * t).sin()) * u;
        }
    }
    // (2/T) sum u e^{-jwt} dt, times j / A.
    Complex64::new(0.0, 1.0) * acc * (2.0 * dt / period) / amplitude
}
