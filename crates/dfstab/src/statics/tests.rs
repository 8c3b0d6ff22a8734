//! Tests of the closed forms against tabulated values, limits and the quadrature oracle.

use std::f64::consts::PI;

use proptest::prelude::*;

use super::quadrature;
use super::*;

/// Whether the output depends on the input's history (relay with hysteresis, backlash).
fn has_memory(nl: &StaticNonlinearity) -> bool {
    matches!(
        nl,
        StaticNonlinearity::RelayHysteresis { .. } | StaticNonlinearity::Backlash { .. }
    )
}

/// `J1(x)` to 20 digits (mpmath 1.3, 30-digit arithmetic, for the exact binary value of `x`).
// The values are quoted to the digits computed, more than f64 holds, so they can be checked.
#[allow(clippy::excessive_precision)]
const J1_TABLE: [(f64, f64); 27] = [
    (0.001, 0.000_499_999_937_500_002_614_57),
    (0.1, 0.049_937_526_036_242_000_321),
    (0.5, 0.242_268_457_674_873_886_38),
    (1.0, 0.440_050_585_744_933_515_96),
    (2.0, 0.576_724_807_756_873_387_2),
    (2.5, 0.497_094_102_464_274_038_01),
    (3.5, 0.137_377_527_362_327_185_72),
    (4.0, -0.066_043_328_023_549_136_143),
    (4.5, -0.231_060_431_923_370_634_01),
    (5.0, -0.327_579_137_591_465_222_04),
    (7.5, 0.135_248_427_579_705_505_18),
    (8.0, 0.234_636_346_853_914_624_38),
    (8.5, 0.273_121_963_674_053_744_27),
    (10.0, 0.043_472_746_168_861_436_67),
    (12.0, -0.223_447_104_490_627_612_37),
    (15.0, 0.205_104_038_613_522_761_15),
    (20.0, 0.066_833_124_175_850_045_579),
    (24.5, -0.158_978_411_819_328_078_79),
    (25.0, -0.125_350_249_580_289_904_65),
    (25.5, -0.062_048_536_491_484_101_721),
    (30.0, -0.118_751_062_616_622_936_52),
    (35.0, 0.043_990_942_179_625_639_97),
    (50.0, -0.097_511_828_125_175_137_661),
    (100.0, -0.077_145_352_014_112_158_033),
    (1000.0, 0.004_728_311_907_089_523_917_6),
    (123_456.789, -0.001_686_542_423_004_578_009_5),
    (1e-300, 5.000_000_000_000_000_125_3e-301),
];

/// The first ten positive zeros of `J1` (mpmath `besseljzero(1, k)`).
#[allow(clippy::excessive_precision)]
const J1_ZEROS: [f64; 10] = [
    3.831_705_970_207_512_315_6,
    7.015_586_669_815_618_753_5,
    10.173_468_135_062_722_077,
    13.323_691_936_314_223_032,
    16.470_630_050_877_632_813,
    19.615_858_510_468_242_021,
    22.760_084_380_592_771_898,
    25.903_672_087_618_382_625,
    29.046_828_534_916_855_067,
    32.189_679_910_974_403_627,
];

#[test]
fn j1_matches_table() {
    for (x, want) in J1_TABLE {
        let got = bessel_j1(x);
        assert!(
            (got - want).abs() <= 1e-13,
            "J1({x}) = {got:e}, want {want:e}, diff {:e}",
            got - want
        );
        // Below the first maximum the values are also right relatively (the series has no
        // cancellation there).
        if x <= 1.0 {
            assert!((got - want).abs() <= 1e-15 * want.abs(), "J1({x}) relative");
        }
        assert!((bessel_j1(-x) + got).abs() <= 0.0, "J1 is odd at {x}");
    }
}

#[test]
fn j1_vanishes_at_its_zeros() {
    for z in J1_ZEROS {
        let v = bessel_j1(z);
        assert!(v.abs() < 1e-13, "J1({z}) = {v:e}");
    }
    // Sign changes on both sides: a real zero, not a small value nearby.
    for z in J1_ZEROS {
        assert!(
            bessel_j1(z - 1e-6) * bessel_j1(z + 1e-6) < 0.0,
            "no sign change at {z}"
        );
    }
}

#[test]
fn j1_special_arguments() {
    assert!(bessel_j1(f64::NAN).is_nan());
    assert!(bessel_j1(f64::INFINITY).abs() <= 0.0);
    assert!(bessel_j1(f64::NEG_INFINITY).abs() <= 0.0);
    assert!(bessel_j1(0.0).abs() <= 0.0);
    let huge = bessel_j1(1e300);
    assert!(huge.is_finite() && huge.abs() < 1e-150);
}

#[test]
fn j1_is_continuous_where_the_method_changes() {
    // The series, Miller and Hankel branches must agree across their seams.
    for seam in [J1_SERIES_MAX, J1_MILLER_MAX] {
        let below = bessel_j1(seam * (1.0 - 1e-15));
        let above = bessel_j1(seam * (1.0 + 1e-15));
        assert!(
            (below - above).abs() < 1e-14,
            "seam at {seam}: {below} vs {above}"
        );
        // Each method evaluated at the seam itself agrees with the others.
        let (s, m, h) = (j1_series(seam), j1_miller(seam), j1_hankel(seam));
        if seam <= J1_SERIES_MAX {
            assert!((s - m).abs() < 1e-14, "series {s} vs Miller {m} at {seam}");
        } else {
            assert!((m - h).abs() < 1e-14, "Miller {m} vs Hankel {h} at {seam}");
        }
    }
}

/// `J1(x) = (1/2pi) int_0^{2pi} cos(theta - x sin theta) dtheta` (A&S 9.1.21): the trapezoidal rule
/// with `m` points is exact up to `J_(m-1)(x) + J_(m+1)(x)`-sized aliasing, negligible for
/// `m > x + 60`.
fn j1_trapezoid(x: f64) -> f64 {
    let m = (x + 80.0) as usize;
    let sum: f64 = (0..m)
        .map(|j| {
            let t = 2.0 * PI * j as f64 / m as f64;
            (t - x * t.sin()).cos()
        })
        .sum();
    sum / m as f64
}

proptest! {
    #[test]
    fn j1_matches_integral_representation(x in 0.0f64..80.0) {
        let got = bessel_j1(x);
        let want = j1_trapezoid(x);
        prop_assert!((got - want).abs() < 1e-13, "J1({}) = {} vs {}", x, got, want);
    }
}

/// The scale against which an element's describing function is compared: its slope, `M/A` for the
/// relays, 1 for the sine element.
fn scale(nl: &StaticNonlinearity, a: f64) -> f64 {
    match *nl {
        StaticNonlinearity::Saturation { slope, .. }
        | StaticNonlinearity::DeadZone { slope, .. }
        | StaticNonlinearity::Backlash { slope, .. } => slope,
        StaticNonlinearity::Relay { level } | StaticNonlinearity::RelayHysteresis { level, .. } => {
            level / a
        }
        StaticNonlinearity::ThreeLevelRelay { level, .. } => level / a,
        _ => 1.0,
    }
}

/// The kinds [`StaticNonlinearity::from_kind`] builds from `slope`, `limit` and `level` (the
/// table, polynomial and asymmetric saturation have their own parameters: `tests/shapes.rs`).
fn from_kind_kinds() -> impl Iterator<Item = StaticKind> {
    StaticKind::ALL.into_iter().filter(|k| {
        !matches!(
            k,
            StaticKind::Table | StaticKind::Polynomial | StaticKind::AsymmetricSaturation
        )
    })
}

/// `|closed form - quadrature| / scale` at amplitude `a`.
fn closed_vs_quadrature(nl: &StaticNonlinearity, a: f64) -> f64 {
    let fast = nl.describing_function(a).unwrap();
    let slow = quadrature::describing_function(nl, a).unwrap();
    (fast - slow).norm() / scale(nl, a)
}

fn element(kind: StaticKind, slope: f64, limit: f64, level: f64) -> StaticNonlinearity {
    StaticNonlinearity::from_kind(kind, slope, limit, level).unwrap()
}

/// A dense deterministic scan of every element over amplitudes from 1e-3 to 1e3 times its
/// breakpoint. Prints the worst relative difference per element (`--nocapture`) and holds it well
/// below the 1e-9 asked of the proptests.
#[test]
fn closed_forms_match_quadrature_on_a_scan() {
    for kind in from_kind_kinds() {
        let nl = element(kind, 1.7, 0.8, 2.3);
        let mut worst: f64 = 0.0;
        for i in 0..=240 {
            let a = 0.8 * 10f64.powf(-3.0 + 6.0 * f64::from(i) / 240.0);
            if kind == StaticKind::RelayHysteresis && a < 0.8 {
                continue;
            }
            if kind == StaticKind::Sine && a > 200.0 {
                continue;
            }
            worst = worst.max(closed_vs_quadrature(&nl, a));
        }
        eprintln!("{kind}: max |closed - quadrature| / scale = {worst:.2e}");
        assert!(worst < 1e-12, "{kind}: {worst:e}");
    }
}

fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn saturation_matches_quadrature(k in log_uniform(0.1, 10.0), d in log_uniform(0.01, 10.0),
                                     r in log_uniform(1e-3, 1e3)) {
        let nl = StaticNonlinearity::Saturation { slope: k, breakpoint: d };
        prop_assert!(closed_vs_quadrature(&nl, r * d) < 1e-9);
    }

    #[test]
    fn dead_zone_matches_quadrature(k in log_uniform(0.1, 10.0), d in log_uniform(0.01, 10.0),
                                    r in log_uniform(1e-3, 1e3)) {
        let nl = StaticNonlinearity::DeadZone { slope: k, half_width: d };
        prop_assert!(closed_vs_quadrature(&nl, r * d) < 1e-9);
    }

    #[test]
    fn relay_matches_quadrature(m in log_uniform(0.1, 10.0), a in log_uniform(1e-3, 1e3)) {
        let nl = StaticNonlinearity::Relay { level: m };
        prop_assert!(closed_vs_quadrature(&nl, a) < 1e-9);
    }

    #[test]
    fn relay_hysteresis_matches_quadrature(m in log_uniform(0.1, 10.0), h in log_uniform(0.01, 10.0),
                                           r in log_uniform(1.0 + 1e-9, 1e3)) {
        let nl = StaticNonlinearity::RelayHysteresis { level: m, half_width: h };
        let a = r * h;
        prop_assume!(a > h);
        prop_assert!(closed_vs_quadrature(&nl, a) < 1e-9);
    }

    #[test]
    fn backlash_matches_quadrature(k in log_uniform(0.1, 10.0), b in log_uniform(0.01, 10.0),
                                   r in log_uniform(1e-3, 1e3)) {
        let nl = StaticNonlinearity::Backlash { slope: k, half_gap: b };
        prop_assert!(closed_vs_quadrature(&nl, r * b) < 1e-9);
    }

    #[test]
    fn sine_matches_quadrature(a in log_uniform(1e-3, 150.0)) {
        prop_assert!(closed_vs_quadrature(&StaticNonlinearity::Sine, a) < 1e-9);
    }

    /// The hysteretic elements lag (negative phase), the others do not shift the phase at all.
    #[test]
    fn only_hysteretic_elements_lag(w in log_uniform(0.01, 10.0), r in log_uniform(1.0 + 1e-6, 1e3)) {
        for kind in from_kind_kinds() {
            let nl = element(kind, 1.0, w, 1.0);
            let n = nl.describing_function(r * w).unwrap();
            if has_memory(&nl) {
                prop_assert!(n.im < 0.0, "{} at A = {}: {}", kind, r * w, n);
            } else {
                prop_assert!(n.im.abs() <= 0.0, "{} at A = {}: {}", kind, r * w, n);
            }
        }
    }

    /// The steady-state response is half-wave antisymmetric: y(theta + pi) = -y(theta).
    #[test]
    fn periodic_response_is_half_wave_antisymmetric(w in log_uniform(0.01, 10.0),
                                                     r in log_uniform(1.0 + 1e-6, 1e2)) {
        for kind in from_kind_kinds() {
            let nl = element(kind, 1.3, w, 0.7);
            let pts = nl.periodic_response(r * w, 64).unwrap();
            prop_assert_eq!(pts.len(), 65);
            for i in 0..32 {
                let (p, q) = (pts[i], pts[i + 32]);
                let tol = 1e-12 * (1.0 + p.y.abs());
                // Skip the samples that sit on a switching threshold (x = +-h, or x = 0 for the
                // ideal relay, where sin(pi) is not exactly 0 in floating point).
                let threshold = if kind == StaticKind::Relay { 0.0 } else { w };
                if (p.x.abs() - threshold).abs() < 1e-9 * w {
                    continue;
                }
                prop_assert!((p.y + q.y).abs() <= tol, "{} at theta = {}: {} vs {}",
                    kind, p.theta, p.y, q.y);
            }
        }
    }
}

#[test]
fn saturation_limits() {
    // Linear range: exactly the slope.
    let n = saturation(2.5, 1.0, 1.0).unwrap();
    assert!((n.re - 2.5).abs() <= 0.0 && n.im.abs() <= 0.0);
    assert!((saturation(2.5, 1.0, 1e-6).unwrap().re - 2.5).abs() <= 0.0);
    // Large amplitude: like a relay of level k delta, 4 k delta/(pi A) (1 + O(d^2)).
    let (k, delta, a) = (2.0, 0.5, 1e4);
    let want = 4.0 * k * delta / (PI * a);
    let got = saturation(k, delta, a).unwrap().re;
    assert!((got - want).abs() < 1e-8 * want, "{got} vs {want}");
    // Monotonically decreasing in A above the breakpoint.
    let mut last = k;
    for i in 1..100 {
        let n = saturation(k, delta, delta * (1.0 + 0.1 * f64::from(i)))
            .unwrap()
            .re;
        assert!(n < last);
        last = n;
    }
}

#[test]
fn relay_limits() {
    let n = relay(1.5, 3.0).unwrap();
    assert!((n.re - 2.0 / PI).abs() < 1e-15 && n.im.abs() <= 0.0);
    // Hysteresis -> 0 gives the ideal relay.
    let h0 = relay_hysteresis(1.5, 0.0, 3.0).unwrap();
    assert!((h0 - n).norm() < 1e-15);
    // |N| of the hysteretic relay is that of the ideal relay; the phase is -asin(h/A).
    let nh = relay_hysteresis(1.5, 1.0, 3.0).unwrap();
    assert!((nh.norm() - n.re).abs() < 1e-15);
    assert!((nh.arg() + (1.0_f64 / 3.0).asin()).abs() < 1e-15);
    // A saturation with a tiny breakpoint tends to the relay of level k delta.
    let s = saturation(1e6, 1.5e-6, 3.0).unwrap();
    assert!((s.re - n.re).abs() < 1e-12);
}

#[test]
fn sine_limits() {
    assert!((sine(1e-8).unwrap().re - 1.0).abs() < 1e-16);
    for a in [1e-5_f64, 1e-4, 2e-4, 1e-3, 1e-2] {
        let want = 1.0 - a * a / 8.0 + a.powi(4) / 192.0;
        let got = sine(a).unwrap().re;
        assert!((got - want).abs() < 1e-15, "A = {a}: {got} vs {want}");
    }
    // N vanishes at the zeros of J1.
    for z in J1_ZEROS {
        assert!(sine(z).unwrap().norm() < 1e-13);
    }
}

#[test]
fn dead_zone_and_saturation_add_to_the_slope() {
    for i in 0..50 {
        let a = 0.1 + 0.2 * f64::from(i);
        let sum = saturation(1.7, 0.9, a).unwrap() + dead_zone(1.7, 0.9, a).unwrap();
        assert!((sum.re - 1.7).abs() < 1e-15 && sum.im.abs() <= 0.0);
    }
    assert!((dead_zone(1.7, 0.0, 2.0).unwrap().re - 1.7).abs() < 1e-15);
    assert!(dead_zone(1.7, 0.9, 0.9).unwrap().norm() <= 0.0);
}

#[test]
fn backlash_limits() {
    // No gap: the linear gain.
    assert!((backlash(2.0, 0.0, 1.0).unwrap() - Complex64::new(2.0, 0.0)).norm() < 1e-15);
    // Inside the gap: no output.
    assert!(backlash(2.0, 1.0, 1.0).unwrap().norm() <= 0.0);
    assert!(backlash(2.0, 1.0, 0.3).unwrap().norm() <= 0.0);
    // Large amplitude: N -> k (1 - ...), phase -> -4b/(pi A).
    let n = backlash(1.0, 1e-3, 1.0).unwrap();
    assert!((n.re - 1.0).abs() < 1e-2);
    assert!((n.arg() + 4e-3 / PI).abs() < 1e-4);
    // The standard form and the non-cancelling form used in the code agree.
    for i in 1..100 {
        let d = f64::from(i) / 100.0;
        let k = 1.3;
        let re = (k / PI)
            * (PI / 2.0 + (1.0 - 2.0 * d).asin() + 2.0 * (1.0 - 2.0 * d) * (d * (1.0 - d)).sqrt());
        let got = backlash(k, d, 1.0).unwrap();
        assert!((got.re - re).abs() < 1e-14, "d = {d}");
        assert!((got.im + 4.0 * k / PI * d * (1.0 - d)).abs() < 1e-14);
    }
}

#[test]
fn describing_functions_are_continuous_at_breakpoints() {
    let eps = 1e-10;
    let k = 1.7;
    let d = 0.8;
    let at = |nl: StaticNonlinearity, a: f64| nl.describing_function(a).unwrap();
    let sat = StaticNonlinearity::Saturation {
        slope: k,
        breakpoint: d,
    };
    assert!((at(sat, d * (1.0 + eps)) - at(sat, d)).norm() < 1e-12);
    let dz = StaticNonlinearity::DeadZone {
        slope: k,
        half_width: d,
    };
    assert!((at(dz, d * (1.0 + eps)) - at(dz, d)).norm() < 1e-12);
    // Backlash leaves zero like sqrt(A - b): continuous, with an infinite slope.
    let bl = StaticNonlinearity::Backlash {
        slope: k,
        half_gap: d,
    };
    assert!(at(bl, d * (1.0 + eps)).norm() < 1e-4);
    assert!(at(bl, d * (1.0 + eps)).norm() > 0.0);
    // Relay with hysteresis tends to -j 4M/(pi h) as A -> h+.
    let rh = StaticNonlinearity::RelayHysteresis {
        level: 2.0,
        half_width: d,
    };
    let limit = Complex64::new(0.0, -8.0 / (PI * d));
    assert!((at(rh, d * (1.0 + eps)) - limit).norm() < 1e-4);
    // And the quadrature agrees just above every breakpoint too.
    for nl in [sat, dz, bl, rh] {
        assert!(
            closed_vs_quadrature(&nl, d * (1.0 + 1e-7)) < 1e-12,
            "{:?}",
            nl.kind()
        );
    }
}

fn assert_invalid(result: Result<Complex64>, name: &str) {
    match result {
        Err(Error::InvalidParameter { name: got, .. }) => assert_eq!(got, name),
        other => panic!("expected InvalidParameter on `{name}`, got {other:?}"),
    }
}

#[test]
fn bad_input_is_a_typed_error_naming_the_parameter() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -1.0, 0.0] {
        assert_invalid(saturation(bad, 1.0, 1.0), "slope");
        assert_invalid(saturation(1.0, bad, 1.0), "breakpoint");
        assert_invalid(saturation(1.0, 1.0, bad), "amplitude");
        assert_invalid(dead_zone(bad, 1.0, 1.0), "slope");
        assert_invalid(dead_zone(1.0, 1.0, bad), "amplitude");
        assert_invalid(relay(bad, 1.0), "level");
        assert_invalid(relay(1.0, bad), "amplitude");
        assert_invalid(relay_hysteresis(bad, 0.1, 1.0), "level");
        assert_invalid(relay_hysteresis(1.0, 0.1, bad), "amplitude");
        assert_invalid(backlash(bad, 0.1, 1.0), "slope");
        assert_invalid(backlash(1.0, 0.1, bad), "amplitude");
        assert_invalid(sine(bad), "amplitude");
    }
    // Half-widths and the half-gap may be 0 but not negative or non-finite.
    for bad in [f64::NAN, f64::INFINITY, -1e-300] {
        assert_invalid(dead_zone(1.0, bad, 1.0), "half_width");
        assert_invalid(relay_hysteresis(1.0, bad, 1.0), "half_width");
        assert_invalid(backlash(1.0, bad, 1.0), "half_gap");
    }
    // A relay with hysteresis that never switches has no describing function.
    assert_invalid(relay_hysteresis(1.0, 0.5, 0.4999999), "amplitude");
    assert_invalid(relay_hysteresis(1.0, 0.5, 0.1), "amplitude");
    let rh = StaticNonlinearity::RelayHysteresis {
        level: 1.0,
        half_width: 0.5,
    };
    assert_invalid(quadrature::describing_function(&rh, 0.4), "amplitude");
    assert!(rh.periodic_response(0.4, 8).is_err());
    // Overflow of 4M/(pi A) is reported, not returned as infinity.
    assert!(matches!(relay(1e308, 1e-10), Err(Error::Numerical { .. })));
    assert!(matches!(
        relay_hysteresis(1e308, 1e-12, 1e-10),
        Err(Error::Numerical { .. })
    ));
    // The oracle refuses sine amplitudes whose cost would be unbounded.
    assert_invalid(
        quadrature::describing_function(&StaticNonlinearity::Sine, 1e12),
        "amplitude",
    );
    // Through the enum, the builder and the time-domain curve.
    let bad_sat = StaticNonlinearity::Saturation {
        slope: 1.0,
        breakpoint: -1.0,
    };
    assert_invalid(bad_sat.describing_function(1.0), "breakpoint");
    assert_invalid(quadrature::describing_function(&bad_sat, 1.0), "breakpoint");
    assert!(matches!(
        StaticNonlinearity::from_kind(StaticKind::Backlash, 1.0, f64::NAN, 1.0),
        Err(Error::InvalidParameter { ref name, .. }) if name == "half_gap"
    ));
    assert!(matches!(
        bad_sat.output(0.5, 0.0),
        Err(Error::InvalidParameter { ref name, .. }) if name == "breakpoint"
    ));
    let sine_el = StaticNonlinearity::Sine;
    assert!(matches!(
        sine_el.output(f64::NAN, 0.0),
        Err(Error::InvalidParameter { ref name, .. }) if name == "x"
    ));
    assert!(matches!(
        sine_el.periodic_response(1.0, 0),
        Err(Error::InvalidParameter { ref name, .. }) if name == "samples"
    ));
}

#[test]
fn time_domain_curves() {
    let sat = StaticNonlinearity::Saturation {
        slope: 2.0,
        breakpoint: 1.0,
    };
    assert!((sat.output(0.5, 0.0).unwrap() - 1.0).abs() <= 0.0);
    assert!((sat.output(-3.0, 0.0).unwrap() + 2.0).abs() <= 0.0);
    let dz = StaticNonlinearity::DeadZone {
        slope: 2.0,
        half_width: 1.0,
    };
    assert!(dz.output(0.5, 0.0).unwrap().abs() <= 0.0);
    assert!((dz.output(-3.0, 0.0).unwrap() + 4.0).abs() <= 0.0);
    let rh = StaticNonlinearity::RelayHysteresis {
        level: 1.0,
        half_width: 0.5,
    };
    assert!(
        (rh.output(0.2, -1.0).unwrap() + 1.0).abs() <= 0.0,
        "inside the loop: memory"
    );
    assert!(
        (rh.output(0.5, -1.0).unwrap() - 1.0).abs() <= 0.0,
        "switches at +h"
    );
    // Backlash over one steady period: at theta = 0 (x = 0 rising) the output is -k min(A - b, b).
    let bl = StaticNonlinearity::Backlash {
        slope: 2.0,
        half_gap: 0.5,
    };
    for (a, want) in [(3.0, -1.0), (0.8, -0.6)] {
        let pts = bl.periodic_response(a, 400).unwrap();
        assert!((pts[0].y - want).abs() < 1e-15, "A = {a}: {}", pts[0].y);
        // sin(2 pi) is -2.4e-16 in floating point, hence the looser tolerance at the period's end.
        assert!((pts[400].y - want).abs() < 1e-14, "periodic at A = {a}");
        let max = pts.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (max - 2.0 * (a - 0.5)).abs() < 1e-12,
            "top output k (A - b)"
        );
    }
}

#[test]
fn serde_uses_kebab_case_kinds() {
    let all = [
        (
            StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 0.5,
            },
            "saturation",
        ),
        (
            StaticNonlinearity::DeadZone {
                slope: 1.0,
                half_width: 0.5,
            },
            "dead-zone",
        ),
        (StaticNonlinearity::Relay { level: 2.0 }, "relay"),
        (
            StaticNonlinearity::RelayHysteresis {
                level: 2.0,
                half_width: 0.1,
            },
            "relay-hysteresis",
        ),
        (
            StaticNonlinearity::Backlash {
                slope: 1.0,
                half_gap: 0.1,
            },
            "backlash",
        ),
        (StaticNonlinearity::Sine, "sine"),
    ];
    for (nl, name) in all {
        let json = serde_json::to_string(&nl).unwrap();
        assert!(json.contains(&format!("\"kind\":\"{name}\"")), "{json}");
        let back: StaticNonlinearity = serde_json::from_str(&json).unwrap();
        assert_eq!(back, nl);
        assert_eq!(nl.kind().name(), name);
        let kind_json = serde_json::to_string(&nl.kind()).unwrap();
        assert_eq!(kind_json, format!("\"{name}\""));
    }
    let from_toml: StaticNonlinearity =
        toml::from_str("kind = \"relay-hysteresis\"\nlevel = 1.5\nhalf_width = 0.25\n").unwrap();
    assert_eq!(
        from_toml,
        StaticNonlinearity::RelayHysteresis {
            level: 1.5,
            half_width: 0.25
        }
    );
    assert!(serde_json::from_str::<StaticNonlinearity>("{\"kind\":\"deadzone\"}").is_err());
    // A misspelt or foreign key is an error, not silently ignored.
    let typo = "{\"kind\":\"relay\",\"level\":1.0,\"half_widht\":0.1}";
    assert!(serde_json::from_str::<StaticNonlinearity>(typo).is_err());
    assert!(toml::from_str::<StaticNonlinearity>(
        "kind = \"backlash\"\nslope = 2.0\nhalf_gap = 0.1\nlimit = 1.0\n"
    )
    .is_err());
}

#[test]
fn sweep_reports_inverse_and_zero() {
    let rh = StaticNonlinearity::RelayHysteresis {
        level: 1.0,
        half_width: 0.5,
    };
    let pts = rh.sweep(&[1.0, 2.0]).unwrap();
    assert_eq!(pts.len(), 2);
    let n = relay_hysteresis(1.0, 0.5, 1.0).unwrap();
    assert!((pts[0].value.n_mag() - n.norm()).abs() < 1e-15);
    assert!(
        (pts[0].value.n_phase_deg() + 30.0).abs() < 1e-12,
        "{}",
        pts[0].value.n_phase_deg()
    );
    assert!((pts[0].value.inv_phase_deg().unwrap() - 30.0).abs() < 1e-12);
    assert!((pts[0].value.inv_mag().unwrap() * n.norm() - 1.0).abs() < 1e-15);
    // N = 0 inside the dead zone: no inverse.
    let dz = StaticNonlinearity::DeadZone {
        slope: 1.0,
        half_width: 1.0,
    };
    let p = dz.sweep(&[0.5]).unwrap()[0];
    assert!(p.value.inv_mag().is_none() && p.value.inv_phase_deg().is_none());
    assert!(rh.sweep(&[1.0, 0.2]).is_err());
}
