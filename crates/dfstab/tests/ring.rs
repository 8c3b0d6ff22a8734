//! Rings of several nonlinearities (issue 24 item 2): harmonic balance around a ring against
//! closed forms, the stability rule against runs of the ring in the time domain (written here;
//! tests/ring_time.rs runs the library's), and a ring of one place against the ordinary loop.

#[path = "ring_common/mod.rs"]
mod ring_common;

use dfstab::balance::Stability;
use dfstab::feedback::Loop;
use dfstab::nonlinearity::{Element, Ring};
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use ring_common::*;

/// Bisection of a sign change of `f` on `[a, b]` to the last bit.
fn bisect(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let fa = f(a);
    assert!(fa * f(b) < 0.0, "no sign change on [{a}, {b}]");
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if (f(m) > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The ring of [`ring`] in the time domain (classical RK4, `dt` 1e-3 s), from `e0 = -y = -y0`:
/// the largest `|e0|` over the last 20 s of `t_end`.
fn settled_amplitude(f0: impl Fn(f64) -> f64, f1: impl Fn(f64) -> f64, k: f64, y0: f64) -> f64 {
    // States: x = output of 1/(s+1) (input u0 = f0(e0)), y and v = y' of k/(s(s+2)) (input
    // u1 = f1(x)); e0 = -y.
    let rhs = |s: [f64; 3]| {
        let u0 = f0(-s[1]);
        let u1 = f1(s[0]);
        [-s[0] + u0, s[2], -2.0 * s[2] + k * u1]
    };
    let dt = 1e-3;
    let t_end = 150.0;
    let n = (t_end / dt) as usize;
    let mut s = [0.0, y0, 0.0];
    let mut peak: f64 = 0.0;
    for i in 0..n {
        let add =
            |a: [f64; 3], b: [f64; 3], h: f64| [a[0] + h * b[0], a[1] + h * b[1], a[2] + h * b[2]];
        let k1 = rhs(s);
        let k2 = rhs(add(s, k1, 0.5 * dt));
        let k3 = rhs(add(s, k2, 0.5 * dt));
        let k4 = rhs(add(s, k3, dt));
        for (j, x) in s.iter_mut().enumerate() {
            *x += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
        if (i as f64) * dt > t_end - 20.0 {
            peak = peak.max(s[1].abs());
        }
    }
    peak
}

fn clamp(d: f64) -> impl Fn(f64) -> f64 {
    move |x: f64| x.clamp(-d, d)
}

fn dz(d: f64) -> impl Fn(f64) -> f64 {
    move |x: f64| {
        if x > d {
            x - d
        } else if x < -d {
            x + d
        } else {
            0.0
        }
    }
}

#[test]
fn two_saturations_around_a_ring_match_the_closed_form() {
    // With static elements N_eq = N1(A0) G0(jw) N2(A1) is real times G0, so the phase condition
    // is arg(G0 G1)(jw) = -180 deg: atan w + atan(w/2) = 90 deg, w = sqrt 2, where |G0| = 1/sqrt 3
    // and |G1/k| = 1/sqrt 12. The amplitude solves one real equation:
    //   N1(A0) N2(A1) k / 6 = 1,   A1 = N1(A0) A0 / sqrt 3.
    let (d1, d2, k) = (1.0, 0.5, 10.0);
    let l = Loop::from_ring(&ring(sat(d1), sat(d2)), "k", k).unwrap();
    let case = l.ring_case().unwrap();
    assert_eq!(case.cycles.len(), 1, "{:?}", case.cycles);
    let c = &case.cycles[0];
    let w = 2f64.sqrt();
    let a1_of = |a0: f64| n_sat(d1, a0) * a0 / 3f64.sqrt();
    let a0 = bisect(
        |a| n_sat(d1, a) * n_sat(d2, a1_of(a)) * k / 6.0 - 1.0,
        0.6,
        50.0,
    );
    assert!((c.cycle.w - w).abs() < 1e-9, "w {} against {w}", c.cycle.w);
    assert!(
        (c.cycle.sigma - a0).abs() < 1e-9 * a0,
        "A0 {} against {a0}",
        c.cycle.sigma
    );
    assert_eq!(c.amplitudes.len(), 2);
    assert!((c.amplitudes[0] - a0).abs() < 1e-9 * a0);
    assert!(
        (c.amplitudes[1] - a1_of(a0)).abs() < 1e-9 * a0,
        "{:?}",
        c.amplitudes
    );
    assert!(c.cycle.residual < 1e-9);
    // N_eq decreases with the amplitude: the cycle is stable, and runs from a small and a large
    // start settle on one amplitude near it (the describing function's few per cent).
    assert_eq!(c.cycle.stability, Stability::Stable, "growth {}", c.growth);
    assert!(c.growth < 0.0);
    let small = settled_amplitude(clamp(d1), clamp(d2), k, 0.05);
    let large = settled_amplitude(clamp(d1), clamp(d2), k, 4.0 * a0);
    assert!((small - large).abs() < 1e-3 * a0, "{small} {large}");
    assert!(
        (small - a0).abs() < 0.1 * a0,
        "run {small} against harmonic balance {a0}"
    );
    // Below the linear critical gain (6) there is no cycle, and the loop is linearly stable.
    let below = l.with_gain(5.0).ring_case().unwrap();
    assert!(below.cycles.is_empty());
    assert_eq!(below.linearly_stable, Some(true));
    assert_eq!(case.linearly_stable, Some(false));
}

#[test]
fn a_dead_zone_then_a_saturation_has_a_threshold_and_a_stable_cycle() {
    // N_eq = Ndz(A0) Nsat(A1) rises from 0 and falls again: two cycles where k/6 N_eq = 1, the
    // smaller unstable (a threshold), the larger stable; both against the closed form.
    let (d, s, k) = (0.5, 1.0, 10.0);
    let l = Loop::from_ring(&ring(dead_zone(d), sat(s)), "k", k).unwrap();
    let case = l.ring_case().unwrap();
    assert_eq!(case.cycles.len(), 2, "{:?}", case.cycles);
    let n_dz = |a: f64| if a <= d { 0.0 } else { 1.0 - n_sat(d, a) };
    let a1_of = |a0: f64| n_dz(a0) * a0 / 3f64.sqrt();
    let f = |a: f64| n_dz(a) * n_sat(s, a1_of(a)) * k / 6.0 - 1.0;
    // The peak of N_eq lies between the two roots: found on a fine grid.
    let peak = (1..4000)
        .map(|i| d * (1.0 + i as f64 * 1e-3))
        .max_by(|a, b| f(*a).total_cmp(&f(*b)))
        .unwrap();
    let lo = bisect(f, d * (1.0 + 1e-12), peak);
    let hi = bisect(f, peak, 100.0);
    let (c0, c1) = (&case.cycles[0], &case.cycles[1]);
    for (c, a) in [(c0, lo), (c1, hi)] {
        assert!((c.cycle.w - 2f64.sqrt()).abs() < 1e-9);
        assert!(
            (c.cycle.sigma - a).abs() < 1e-9 * a,
            "{} against {a}",
            c.cycle.sigma
        );
    }
    assert_eq!(
        c0.cycle.stability,
        Stability::Unstable,
        "growth {}",
        c0.growth
    );
    assert_eq!(
        c1.cycle.stability,
        Stability::Stable,
        "growth {}",
        c1.growth
    );
    // Small motions rest in the dead band; the threshold separates rest from the cycle.
    assert_eq!(case.linearly_stable, Some(true));
    let below = settled_amplitude(dz(d), clamp(s), k, 0.7 * lo);
    let above = settled_amplitude(dz(d), clamp(s), k, 1.5 * lo);
    // Below it the motion comes to rest with e0 inside the dead band.
    assert!(below <= d * (1.0 + 1e-9), "below the threshold: {below}");
    assert!((above - hi).abs() < 0.1 * hi, "above: {above} against {hi}");
}

#[test]
fn a_ring_of_one_place_is_the_ordinary_loop() {
    // sat, 1/(s+1), 2/(s(s+2)): the product of the linear blocks is 2/(s^3 + 3 s^2 + 2 s).
    let r = Ring::new(vec![
        lin(&[1.0], &[1.0, 1.0]),
        nl(sat(0.5)),
        lin(&[2.0], &[0.0, 2.0, 1.0]),
    ])
    .unwrap();
    let from_ring = Loop::from_ring(&r, "k", 4.0).unwrap();
    let tf = Tf {
        num: Poly::new(vec![2.0]),
        den: Poly::new(vec![0.0, 2.0, 3.0, 1.0]),
    };
    let plain = Loop::siso(&tf, sat(0.5), "k", 4.0).unwrap();
    assert_eq!(from_ring, plain);
    assert!(from_ring.ring.is_none());
    let (a, b) = (
        from_ring.case(from_ring.search_box(), false).unwrap(),
        plain.case(plain.search_box(), false).unwrap(),
    );
    assert_eq!(a, b);
    assert_eq!(a.limit_cycles.cycles.len(), 1);
}

#[test]
fn one_place_the_ring_rule_is_loebs() {
    // A rate limiter's N depends on w: with one place every factor is analytic in s and the
    // ring's rule sigma/dA = -Im(conj(H_w) H_A)/Im(conj(H_w) H_sigma) must reduce to the
    // single-element Im(H_A/H_w) of dfstab::balance, computed here from the loop function.
    let r = Ring::new(vec![
        nl(Element::RateLimit { rate: 1.0 }),
        lin(&[1.0], &[0.0, 1.0, 1.0]),
    ])
    .unwrap();
    let df = dfstab::ring::RingDf::new(&r).unwrap();
    let l = Loop::siso(
        &Tf {
            num: Poly::new(vec![1.0]),
            den: Poly::new(vec![0.0, 1.0, 1.0]),
        },
        Element::RateLimit { rate: 1.0 },
        "k",
        3.0,
    )
    .unwrap();
    let rl = dfstab::ratelimit::RateLimiter::new(1.0).unwrap();
    let h = |a: f64, w: f64| rl.describing_function(a, w).unwrap() * l.l_jw(w);
    for (a, w) in [(2.0, 0.7), (0.8, 1.3), (5.0, 0.3)] {
        let (ha, hw) = (1e-6 * a, 1e-6 * w);
        let d_a = (h(a + ha, w) - h(a - ha, w)) / (2.0 * ha);
        let d_w = (h(a, w + hw) - h(a, w - hw)) / (2.0 * hw);
        let loeb = (d_a / d_w).im;
        let ring = df.growth(&l.linear, a, w).unwrap();
        assert!(
            (ring - loeb).abs() < 1e-6 * loeb.abs().max(1e-3),
            "at A {a}, w {w}: ring rule {ring}, Loeb {loeb}"
        );
    }
}

#[test]
fn the_ring_is_continued_in_the_gain() {
    // Two saturations: the branch leaves the linear crossing k = 6 at w = sqrt 2 and every
    // point satisfies the closed-form amplitude equation at its own gain.
    let (d1, d2) = (1.0, 0.5);
    let l = Loop::from_ring(&ring(sat(d1), sat(d2)), "k", 10.0).unwrap();
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: 30.0,
        ..Default::default()
    };
    let b = l.ring_boundaries(&opts).unwrap();
    assert_eq!(b.unsettled, 0);
    let (branches, crossings) = (b.branches, b.linear_crossings);
    assert!(
        crossings.iter().any(|c| (c - 6.0).abs() < 1e-9),
        "{crossings:?}"
    );
    let pts: Vec<_> = branches.iter().flat_map(|b| &b.points).collect();
    assert!(pts.len() > 10);
    let mut top: f64 = 0.0;
    for p in pts {
        let a1 = n_sat(d1, p.sigma) * p.sigma / 3f64.sqrt();
        let lhs = n_sat(d1, p.sigma) * n_sat(d2, a1) * p.a1 / 6.0;
        assert!((p.w - 2f64.sqrt()).abs() < 1e-6, "w {}", p.w);
        assert!((lhs - 1.0).abs() < 1e-6, "at k {}: {lhs}", p.a1);
        // Every element's amplitude on the point: the first's is the point's own, the second's
        // the first saturation's fundamental through `1/(s + 1)` at the point's `w` (closed
        // form).
        let second = n_sat(d1, p.sigma) * p.sigma / (1.0 + p.w * p.w).sqrt();
        assert_eq!(p.amplitudes.len(), 2, "at k {}", p.a1);
        assert!((p.amplitudes[0] - p.sigma).abs() <= 1e-15 * p.sigma);
        assert!(
            (p.amplitudes[1] - second).abs() < 1e-12 * second,
            "at k {}: {:?} vs {second}",
            p.a1,
            p.amplitudes
        );
        top = top.max(p.a1);
    }
    assert!(top > 29.0, "reached k = {top}");
}

#[test]
fn analyses_that_take_one_element_refuse_a_ring_naming_block() {
    let l = Loop::from_ring(&ring(sat(1.0), sat(0.5)), "k", 10.0).unwrap();
    let m = l.describing(false).unwrap_err().to_string();
    assert!(m.contains("block") && m.contains("ring"), "{m}");
    // The linear analyses take it: the product of the linearisations, k < 6.
    let g = l.stable_gains().unwrap();
    assert!(
        (g.stable[0].hi.unwrap() - 6.0).abs() < 1e-9,
        "{:?}",
        g.stable
    );
    // A chain at one place of a ring: named by its block.
    let r = Ring::new(vec![
        nl(sat(1.0)),
        nl(Element::RateLimit { rate: 1.0 }),
        lin(&[1.0], &[1.0, 1.0]),
        nl(sat(0.5)),
        lin(&[1.0], &[0.0, 2.0, 1.0]),
    ])
    .unwrap();
    let l = Loop::from_ring(&r, "k", 10.0).unwrap();
    let m = l.ring_case().unwrap_err().to_string();
    assert!(m.contains("block[0]") && m.contains("chain"), "{m}");
}

#[test]
fn the_continued_ring_carries_the_ring_rule() {
    // Dead zone 0.5 then saturation 1: the branch of cycles folds (no linear crossing: the
    // linearisation has the dead zone's zero slope). At every point the stability is the ring
    // rule's at that point's gain, and next to k = 10 the two cycles of `ring_case` are on it
    // with their stabilities.
    let l = Loop::from_ring(&ring(dead_zone(0.5), sat(1.0)), "k", 10.0).unwrap();
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: 30.0,
        ..Default::default()
    };
    let branches = l.ring_boundaries(&opts).unwrap().branches;
    let (df, _) = l.ring_describing().unwrap();
    let pts: Vec<_> = branches.iter().flat_map(|b| &b.points).collect();
    assert!(pts.len() > 10);
    let mut kinds = std::collections::BTreeSet::new();
    for p in &pts {
        let g = df.growth(&l.linear.with_gain(p.a1), p.sigma, p.w).unwrap();
        let want = if g < 0.0 {
            Stability::Stable
        } else {
            Stability::Unstable
        };
        assert_eq!(p.stability, want, "at k {}: growth {g}", p.a1);
        kinds.insert(format!("{:?}", p.stability));
    }
    assert_eq!(kinds.len(), 2, "both stabilities on the fold: {kinds:?}");
    let case = l.ring_case().unwrap();
    for c in &case.cycles {
        let near = pts
            .iter()
            .filter(|p| (p.a1 - 10.0).abs() < 0.5)
            .min_by(|a, b| {
                (a.sigma - c.cycle.sigma)
                    .abs()
                    .total_cmp(&(b.sigma - c.cycle.sigma).abs())
            })
            .unwrap();
        assert!(
            (near.sigma - c.cycle.sigma).abs() < 0.05 * c.cycle.sigma,
            "{} against {}",
            near.sigma,
            c.cycle.sigma
        );
        assert_eq!(near.stability, c.cycle.stability);
    }
}
