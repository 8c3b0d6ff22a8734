//! Harmonic-balance regressions from the audit of issue 22 (items 1, 2 and 5): each test names the
//! input that once gave a wrong answer and why, and derives the right answer itself.

use std::f64::consts::PI;

use dfstab::balance::{boundary_curves, ContinuationOptions, SearchBox, Stability, Verdict};
use dfstab::describing::EngineDf;
use dfstab::feedback::Loop;
use dfstab::linear::small_motions_rest;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::vehicle::Vehicle;

fn tf(num: &[f64], den_ascending: &[f64]) -> Tf {
    Tf::new(Poly::new(num.to_vec()), Poly::new(den_ascending.to_vec())).unwrap()
}

/// Issue 22 item 1. A relay with hysteresis (level `M`, half-width `h`) around `k/s`: the true motion
/// is a triangle wave. The relay output is `+-M`, so `e' = -k u` ramps at `k M` between the
/// switching points `+-h`: peak `h`, half period `2h/(k M)`, so `w = pi k M/(2h)`, and the
/// fundamental of a triangle of peak `h` is `8h/pi^2`. Harmonic balance sits on the edge of the
/// describing function's domain: `-1/N(A) = -(pi/(4M)) (sqrt(A^2 - h^2) + j h)` meets the negative
/// imaginary axis `G(jw) = -j k/w` only at `A = h`, where `k/w = pi h/(4M)`: `w = 4 k M/(pi h)`,
/// `8/pi^2` of the exact frequency, with the amplitude `A = h` equal to the triangle's peak. Once
/// `limit-cycles` reported no cycle and the verdict "divergent" (the grid has no cell below the
/// edge, and Newton's steps leave the domain). As the amplitude grows past `h`, `-1/N` moves left
/// of the Nyquist curve traversed upward: the cycle is stable (Loeb), and the verdict follows.
#[test]
fn relay_with_hysteresis_around_an_integrator_has_its_cycle_on_the_domain_edge() {
    for (k, m, h) in [
        (1.0, 1.0, 0.5),
        (2.0, 1.0, 0.5),
        (3.0, 2.0, 0.25),
        (0.5, 0.7, 1.3),
    ] {
        let rh = Element::Static {
            element: StaticNonlinearity::RelayHysteresis {
                level: m,
                half_width: h,
            },
        };
        let l = Loop::siso(&tf(&[1.0], &[0.0, 1.0]), rh, "k", k).unwrap();
        let case = l.case(l.search_box(), false).unwrap();
        let cycles = &case.limit_cycles.cycles;
        assert_eq!(cycles.len(), 1, "k {k} M {m} h {h}: {cycles:?}");
        let c = &cycles[0];
        let w_exact = PI * k * m / (2.0 * h);
        let w_hb = 4.0 * k * m / (PI * h);
        assert!((w_hb / w_exact - 8.0 / (PI * PI)).abs() < 1e-15);
        assert!(
            (c.sigma - h).abs() <= 1e-15 * h,
            "amplitude {} vs h {h}",
            c.sigma
        );
        assert!((c.w - w_hb).abs() < 1e-9 * w_hb, "w {} vs {w_hb}", c.w);
        assert!(c.residual < 1e-11, "{}", c.residual);
        assert_eq!(c.stability, Stability::Stable);
        // The exact triangle wave's fundamental is below the peak the harmonic balance gives.
        let fundamental = 8.0 * h / (PI * PI);
        assert!(fundamental < c.sigma && c.sigma / fundamental < 1.24);
        assert_eq!(case.linearly_stable, None);
        assert_eq!(
            case.verdict,
            Verdict::StableLimitCycle {
                sigma: c.sigma,
                w: c.w
            }
        );
    }
}

/// The describing function on the edge `A = h` itself (the limit from above, `-j 4M/(pi h)`), and
/// undefined below it.
#[test]
fn relay_with_hysteresis_is_defined_from_the_edge_up() {
    let n = dfstab::statics::relay_hysteresis(2.0, 0.5, 0.5).unwrap();
    assert!(n.re.abs() < 1e-300, "{n}");
    assert!((n.im + 16.0 / PI).abs() < 1e-14);
    let above = dfstab::statics::relay_hysteresis(2.0, 0.5, 0.5 * (1.0 + 1e-12)).unwrap();
    assert!((above - n).norm() < 1e-5);
    assert!(dfstab::statics::relay_hysteresis(2.0, 0.5, 0.5 * (1.0 - 1e-12)).is_err());
}

/// Issue 22 item 2. A dead zone (half-width 0.5, slope 2) with `6/(s(s+1)(s+2))`: its small-signal
/// gain is zero, so small motions leave the loop open, and the integrator holds them at rest inside
/// the dead zone (the simulation settles at an equilibrium). The only cycle is the unstable one
/// where `G(jw) = -1/N`: `G` is real and negative at `w = sqrt 2` with `G(j sqrt 2) = -1`, so `N = 1`,
/// i.e. `2 - (4/pi)(asin d + d sqrt(1 - d^2)) = 1` with `d = 0.5/A`. Once the verdict was
/// "divergent" (the linearised loop counted as unstable for its pole at `s = 0`); it must be
/// "stable below" the cycle, as for the rate limiter loops.
#[test]
fn dead_zone_loop_is_stable_below_its_unstable_cycle() {
    let dz = Element::Static {
        element: StaticNonlinearity::DeadZone {
            slope: 2.0,
            half_width: 0.5,
        },
    };
    let l = Loop::siso(&tf(&[6.0], &[0.0, 2.0, 3.0, 1.0]), dz, "k", 1.0).unwrap();
    let case = l.case(l.search_box(), false).unwrap();
    // The amplitude by bisection on the closed form written out here: N(A) decreases from 2 to 0
    // as d = 0.5/A grows from 0 to 1.
    let n_of = |a: f64| {
        let d: f64 = 0.5 / a;
        2.0 - 4.0 / PI * (d.asin() + d * (1.0 - d * d).sqrt())
    };
    let (mut lo, mut hi) = (0.5, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if n_of(mid) > 1.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let a = 0.5 * (lo + hi);
    let cycles = &case.limit_cycles.cycles;
    assert_eq!(cycles.len(), 1, "{cycles:?}");
    let c = &cycles[0];
    assert!((c.w - 2f64.sqrt()).abs() < 1e-9, "w {}", c.w);
    assert!((c.sigma - a).abs() < 1e-9 * a, "A {} vs {a}", c.sigma);
    assert_eq!(c.stability, Stability::Unstable);
    assert_eq!(case.linearly_stable, Some(true));
    assert_eq!(case.verdict, Verdict::StableBelow { sigma: c.sigma });
}

/// The small-signal rule for every element whose small-signal gain is zero (dead zone, backlash
/// with a gap): motions inside the band come to rest when `L` has its poles in the open left half
/// plane and at most a simple pole at 0; a double integrator drifts out of the band, an undamped
/// oscillator keeps oscillating, an unstable pole grows. Elements with a gain keep the Hurwitz test.
#[test]
fn small_motions_rest_only_with_at_most_one_integrator() {
    let p = |c: &[f64]| Poly::new(c.to_vec());
    assert!(small_motions_rest(&p(&[0.0, 2.0, 3.0, 1.0]), true)); // s (s+1)(s+2)
    assert!(small_motions_rest(&p(&[2.0, 3.0, 1.0]), true)); // (s+1)(s+2)
    assert!(small_motions_rest(&p(&[0.0, 1.0]), true)); // s
    assert!(!small_motions_rest(&p(&[0.0, 0.0, 1.0, 1.0]), true)); // s^2 (s+1)
    assert!(!small_motions_rest(&p(&[0.0, 1.0, 0.0, 1.0]), true)); // s (s^2 + 1)
    assert!(!small_motions_rest(&p(&[-1.0, 1.0]), true)); // s - 1
    assert!(!small_motions_rest(&p(&[0.0, 2.0, 3.0, 1.0]), false)); // Hurwitz without a band
    for element in [
        StaticNonlinearity::DeadZone {
            slope: 1.0,
            half_width: 0.3,
        },
        StaticNonlinearity::Backlash {
            slope: 1.0,
            half_gap: 0.3,
        },
    ] {
        assert!(Element::Static { element }.has_dead_band());
    }
    for element in [
        StaticNonlinearity::DeadZone {
            slope: 1.0,
            half_width: 0.0,
        },
        StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 0.3,
        },
    ] {
        assert!(!Element::Static { element }.has_dead_band());
    }
    // A backlash with a gap around the same plant: its verdict follows the same rule.
    let bl = Element::Static {
        element: StaticNonlinearity::Backlash {
            slope: 2.0,
            half_gap: 0.5,
        },
    };
    let l = Loop::siso(&tf(&[6.0], &[0.0, 2.0, 3.0, 1.0]), bl, "k", 1.0).unwrap();
    let case = l.case(l.search_box(), false).unwrap();
    assert_eq!(case.linearly_stable, Some(true));
}

/// Issue 22 item 5. `boundaries --a0 20 --wn 2` found two branches with `--a1-max 80`, one from
/// 1000 to 6500 and none from 7000 up (and Python's `a1_max = 1e308` none): its ten seeds were
/// uniform over `(0, a1_max]`, all far above the rate gains where the limit cycles are. A larger
/// range must find every branch a smaller one finds: every point traced with a smaller range is a
/// point of a branch traced with a larger one.
#[test]
fn boundary_branches_only_grow_with_the_range() {
    let plant = Vehicle::max_q().plant().unwrap();
    let nl = EngineDf::new(0.4, 2.0, 90.0).unwrap();
    let table = dfstab::balance::DfTable::new(&nl, SearchBox::default()).unwrap();
    let ranges = [80.0, 1000.0, 6500.0, 7000.0, 1e308];
    let sets: Vec<_> = ranges
        .iter()
        .map(|&a1_max| {
            let opts = ContinuationOptions {
                a1_max,
                ..ContinuationOptions::default()
            };
            boundary_curves(&table, &plant, 0.4, 20.0, 2.0, &opts)
                .unwrap()
                .branches
        })
        .collect();
    assert_eq!(sets[0].len(), 2, "the paper's range has two branches");
    for (i, pair) in sets.windows(2).enumerate() {
        let (small, large) = (&pair[0], &pair[1]);
        for b in small {
            for p in &b.points {
                let found = large.iter().flat_map(|c| &c.points).any(|q| {
                    (q.a1 - p.a1).abs() <= 1e-9 * p.a1
                        && (q.sigma - p.sigma).abs() <= 1e-9 * p.sigma
                        && (q.w - p.w).abs() <= 1e-9 * p.w
                });
                assert!(
                    found,
                    "a1-max {} -> {}: point {p:?} lost",
                    ranges[i],
                    ranges[i + 1]
                );
            }
        }
    }
}
