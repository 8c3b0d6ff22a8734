//! Harmonic balance with a bias (issue 24 item 5): the asymmetric saturation `lower = -0.5`,
//! `upper = 1` before `K/(s (s + 1) (s + 2))`, against a dual-input describing function computed
//! here by quadrature and the balance solved here by bisection, and against a long simulation.

use dfstab::balance::{biased_limit_cycles, Stability};
use dfstab::feedback::Loop;
use dfstab::lti::StateSpace;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::time::TimeLoop;

const K: f64 = 7.0;

fn asym() -> StaticNonlinearity {
    StaticNonlinearity::AsymmetricSaturation {
        slope: 1.0,
        lower: -0.5,
        upper: 1.0,
        input_offset: 0.0,
        output_offset: 0.0,
    }
}

fn plant() -> Tf {
    Tf::new(Poly::new(vec![K]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap()
}

#[path = "didf_oracle/mod.rs"]
mod didf_oracle;

/// Mean and fundamental gain of `clamp(B + A sin theta, -0.5, 1)` by the test's quadrature.
fn didf(b: f64, a: f64) -> (f64, f64) {
    didf_oracle::didf_quadrature(&|x: f64| x.clamp(-0.5, 1.0), &[-0.5, 1.0], b, a)
}

/// Bisection for a sign change of `f` on `[lo, hi]`.
fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let flo = f(lo);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if m <= lo || m >= hi {
            break;
        }
        if (f(m) > 0.0) == (flo > 0.0) {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn asymmetric_saturation_biased_cycle_against_quadrature_and_simulation() {
    let lp = Loop::siso(&plant(), Element::Static { element: asym() }, "k", 1.0).unwrap();
    let cycles = biased_limit_cycles(&asym(), &lp.linear, &lp.search_box()).unwrap();
    assert_eq!(cycles.len(), 1, "{cycles:?}");
    let c = cycles[0];
    assert!(c.biased && c.bias < 0.0, "{c:?}");
    assert_eq!(c.stability, Stability::Stable);
    // The phase crossing of 1/(s (s + 1) (s + 2)) is sqrt(2), where |L| = K/6: N_A = 6/K.
    assert!((c.w - 2f64.sqrt()).abs() < 1e-9);
    let target = 6.0 / K;
    // The balance solved here: for each A the bias that zeroes the mean output (around an
    // integrator), then the amplitude whose gain is 6/K.
    let bias_of = |a: f64| bisect(|b| didf(b, a).0, -a - 2.0, a + 2.0);
    let a = bisect(|a| didf(bias_of(a), a).1 - target, 0.01, 50.0);
    let b = bias_of(a);
    println!(
        "biased cycle: B = {:.12}, A = {:.12} (quadrature B = {b:.12}, A = {a:.12}), w = {:.12}",
        c.bias, c.amplitude, c.w
    );
    assert!((c.amplitude - a).abs() < 1e-9, "{} vs {a}", c.amplitude);
    assert!((c.bias - b).abs() < 1e-9, "{} vs {b}", c.bias);
    // The time domain: the settled orbit's bias and amplitude of e.
    let ss = StateSpace::from_tf(&plant()).unwrap();
    let tl = TimeLoop::new(ss, Element::Static { element: asym() }).unwrap();
    let run = simulate(&tl, &[0.1, 0.0, 0.0], 400.0, &TimeSimSettings::default()).unwrap();
    let (sb, sa, sw) = (
        run.result.bias.unwrap(),
        run.result.amplitude.unwrap(),
        run.result.w.unwrap(),
    );
    println!(
        "simulated: bias {sb:.6}, amplitude {sa:.6}, w {sw:.6}; errors of the describing function: \
         bias {:.2e}, amplitude {:.2e} ({:.2} %), w {:.2e} ({:.2} %)",
        c.bias - sb,
        c.amplitude - sa,
        100.0 * (c.amplitude - sa) / sa,
        c.w - sw,
        100.0 * (c.w - sw) / sw
    );
    // The describing function keeps the fundamental only (measured at K = 7: bias off by 9.6e-3,
    // amplitude by 4.8 %, w by 0.8 %): tolerances of 3 % of the amplitude for the bias, 8 % for
    // the amplitude, 2 % for the frequency.
    assert!((c.bias - sb).abs() < 0.03 * sa);
    assert!((c.amplitude - sa).abs() < 0.08 * sa);
    assert!((c.w - sw).abs() < 0.02 * sw);
}

#[test]
fn limit_cycles_rows_carry_the_bias() {
    // The asymmetric element through Loop::case: the biased row; a symmetric saturation: bias 0.
    let lp = Loop::siso(&plant(), Element::Static { element: asym() }, "k", 1.0).unwrap();
    let case = lp.case(lp.search_box(), false).unwrap();
    let rows = &case.limit_cycles.cycles;
    assert_eq!(rows.len(), 1);
    assert!(rows[0].bias < -1e-3);
    let sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: 1.0,
    };
    let lp = Loop::siso(&plant(), Element::Static { element: sat }, "k", 1.0).unwrap();
    let case = lp.case(lp.search_box(), false).unwrap();
    assert!(!case.limit_cycles.cycles.is_empty());
    assert!(case.limit_cycles.cycles.iter().all(|c| c.bias == 0.0));
    // The symmetric saturation through the biased balance: its cycle, unbiased, at the same
    // amplitude as the symmetric search.
    let b = biased_limit_cycles(&sat, &lp.linear, &lp.search_box()).unwrap();
    assert_eq!(b.len(), 1, "{b:?}");
    assert!(!b[0].biased);
    let s = &case.limit_cycles.cycles[0];
    assert!((b[0].amplitude - s.sigma).abs() < 1e-9 * s.sigma);
}
