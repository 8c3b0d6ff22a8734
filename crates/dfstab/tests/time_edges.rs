//! Issue 22's edges of the time domain. Item 1: a one-state loop whose section crossing is a
//! switching event (a relay with hysteresis around `k/s`), against the triangle wave's closed
//! form. Item 4: the time domain on a badly scaled realisation. A relay around a high-order
//! Padé delay times `1/(s + 1)` has a controllable canonical realisation with entries near 1e16;
//! the run from the default start, its exact orbit and its Floquet multipliers must work on it,
//! and agree with the rational loop's exact relay oscillation (Tsypkin's switching condition as a
//! harmonic series, derived below, computed here without the library's time domain).

use dfstab::feedback::Loop;
use dfstab::nonlinearity::Element;
use dfstab::poly::Poly;
use dfstab::statics::StaticNonlinearity;
use dfstab::tf::Tf;
use dfstab::time::measure::Outcome;
use dfstab::time::orbit::{orbit_from_run, OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::verify::{verify_loop, Agreement, LoopVerifySettings};
use num_complex::Complex64;
use std::f64::consts::PI;

/// The diagonal Padé approximant `e^{-s tau} ~ Q(-s tau)/Q(s tau)` of order `n`:
/// `Q(x) = sum_j (2n - j)! n! / ((2n)! j! (n - j)!) x^j` (as python-control's `pade`), returned
/// as the numerator and denominator in ascending powers of `s`.
fn pade(n: usize, tau: f64) -> (Vec<f64>, Vec<f64>) {
    let mut c = vec![1.0];
    for j in 0..n {
        let next = c[j] * (n - j) as f64 / (((2 * n - j) * (j + 1)) as f64);
        c.push(next);
    }
    let den: Vec<f64> = (0..=n).map(|j| c[j] * tau.powi(j as i32)).collect();
    let num: Vec<f64> = (0..=n).map(|j| c[j] * (-tau).powi(j as i32)).collect();
    (num, den)
}

fn horner(c: &[f64], z: Complex64) -> Complex64 {
    c.iter()
        .rev()
        .fold(Complex64::new(0.0, 0.0), |acc, &a| acc * z + a)
}

fn times_s_plus_1(c: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; c.len() + 1];
    for (j, a) in c.iter().enumerate() {
        out[j] += a;
        out[j + 1] += a;
    }
    out
}

/// Odd harmonics summed by [`tsypkin_e0`].
const HARMONICS: usize = 1_000_000;

/// Tsypkin's switching condition for the symmetric oscillation of an ideal relay (level 1)
/// around the strictly proper `L = num/den` (ascending powers), closed as `e = -L u`,
/// `u = sign(e)`: with the relay switching up at `t = 0` and half-period `h` (`w = pi/h`),
/// `u = (4/pi) sum_{k odd} sin(k w t)/k`, so in the steady state
/// `e(0) = -(4/pi) sum_{k odd} Im L(j k w)/k`, which must vanish. The terms fall as `1/k^2`
/// (`L(s) ~ l_inf/s` with `l_inf` the ratio of the leading coefficients); the tail beyond the
/// `HARMONICS`-th is `-(l_inf/w) sum 1/k^2 ~ -(l_inf/w)/(2K)` with `K = 2 HARMONICS`.
fn tsypkin_e0(num: &[f64], den: &[f64], h: f64) -> f64 {
    let w = std::f64::consts::PI / h;
    let mut sum = 0.0;
    for i in 0..HARMONICS {
        let k = (2 * i + 1) as f64;
        let s = Complex64::new(0.0, k * w);
        sum += (horner(num, s) / horner(den, s)).im / k;
    }
    let l_inf = num[num.len() - 1] / den[den.len() - 1];
    sum -= l_inf / w / (4.0 * HARMONICS as f64);
    -4.0 / std::f64::consts::PI * sum
}

/// The half-period of the root of [`tsypkin_e0`] in `[lo, hi]` (bisection).
fn tsypkin_half_period(num: &[f64], den: &[f64], lo: f64, hi: f64) -> f64 {
    let (mut a, mut b) = (lo, hi);
    let fa = tsypkin_e0(num, den, a);
    assert!(
        fa.signum() != tsypkin_e0(num, den, b).signum(),
        "no switching in the bracket"
    );
    for _ in 0..45 {
        let c = 0.5 * (a + b);
        if tsypkin_e0(num, den, c).signum() == fa.signum() {
            a = c;
        } else {
            b = c;
        }
    }
    0.5 * (a + b)
}

/// Issue 22 item 4. A relay (level 1) around `Pade_n(e^{-s}) / (s + 1)` for `n = 9, 13`
/// (python-control's `pade(1, n)`; denominator coefficients up to 1e16 once made monic): the run
/// from the default start "diverged" at `t = 1.5e-17` (a first state of 0.01 put `e` at 1e14
/// against the bound 1e6), and the orbit from a run near the cycle failed with "grazing ... n^T f =
/// -9.99e-1" (tangency judged against `|n| |f|`, which the realisation's scale inflates). The loop
/// is bounded by construction (a stable `L`, a bounded relay). Now the default start is scaled
/// to `C`, the run settles, and the exact orbit has Tsypkin's half-period and the fundamental
/// `(4/pi) |L(j w)|` of `e` (a square wave through `L`) to 1e-9.
#[test]
fn pade_relay_cycles_match_the_rational_loops_exact_solution() {
    for n in [9, 13] {
        let (pn, pd) = pade(n, 1.0);
        let num = pn.clone();
        let den = times_s_plus_1(&pd);
        let tf = Tf::new(Poly::new(num.clone()), Poly::new(den.clone())).unwrap();
        let relay = Element::Static {
            element: StaticNonlinearity::Relay { level: 1.0 },
        };
        let l = Loop::siso(&tf, relay, "k", 1.0).unwrap();
        let tl = l.time_loop().unwrap();
        let x0 = tl.default_start();
        let run = simulate(&tl, &x0, 300.0, &TimeSimSettings::default()).unwrap();
        assert_eq!(
            run.result.outcome,
            Outcome::LimitCycle,
            "n = {n}: {:#?}",
            run.result
        );
        let o = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
        assert_eq!(o.stability, OrbitStability::Stable, "n = {n}: {o:#?}");
        // Harmonic balance puts the cycle at w = 2.029 (half-period 1.548); the bracket holds
        // one switching solution.
        let h = tsypkin_half_period(&num, &den, 1.40, 1.60);
        let w = std::f64::consts::PI / h;
        let l_jw = horner(&num, Complex64::new(0.0, w)) / horner(&den, Complex64::new(0.0, w));
        let fundamental = 4.0 / std::f64::consts::PI * l_jw.norm();
        let (ep, ea) = (o.period / (2.0 * h) - 1.0, o.amplitude / fundamental - 1.0);
        eprintln!(
            "n = {n}: period {:.12} vs Tsypkin {:.12} ({ep:+.2e}), amplitude {:.12} vs {:.12} \
             ({ea:+.2e})",
            o.period,
            2.0 * h,
            o.amplitude,
            fundamental
        );
        assert!(ep.abs() < 1e-9, "n = {n}: period {ep:e}");
        assert!(ea.abs() < 1e-9, "n = {n}: amplitude {ea:e}");
        // The start itself is small in e, whatever the realisation's scale.
        let e0: f64 = -tl.linear.c.iter().zip(&x0).map(|(c, x)| c * x).sum::<f64>();
        assert!(e0.abs() <= 0.01 + 1e-15, "n = {n}: e0 = {e0}");
    }
}

/// The default start of a well-scaled loop is the one it always was: 0.01 in the first state
/// when `|c_1| <= 1`.
#[test]
fn the_default_start_of_a_well_scaled_loop_is_unchanged() {
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let relay = Element::Static {
        element: StaticNonlinearity::Relay { level: 1.0 },
    };
    let tl = Loop::siso(&tf, relay, "k", 1.0)
        .unwrap()
        .time_loop()
        .unwrap();
    assert_eq!(tl.default_start(), vec![0.01, 0.0, 0.0]);
}

/// Issue 22 item 1, time half. A relay with hysteresis (level `M`, half-width `h`) around `k/s`:
/// `e' = -k u = -+k M` ramps between the switching points `+-h`, so the true motion is a
/// triangle wave of peak `h` and half-period `2h/(k M)`: `w = pi k M/(2h)`, and its fundamental
/// (`(8/pi^2)` times the peak of a triangle) is `8h/pi^2`. `orbit` failed on this one-state loop
/// with "the flow is tangent to the section e' = 0": the section `e' = 0` falling is crossed only
/// as the jump of `e'` at the switch `e = +h`, and the monodromy left out the event at the
/// crossing. `verify` returned no rows. Now the orbit is the switching event's, superstable (no
/// non-trivial multiplier: one state, fixed on the switching surface), and `verify` has a row whose
/// run and orbit have the closed form to 1e-9 (its verdict `mismatch`: harmonic balance, on its
/// domain's edge, gives `A = h` and `w = 4kM/(pi h)`, 19 % and 23 % off).
#[test]
fn relay_with_hysteresis_around_an_integrator_has_its_triangle_wave() {
    for (k, m, h) in [
        (2.0, 1.0, 0.5),
        (1.0, 1.0, 0.5),
        (3.0, 2.0, 0.25),
        (0.5, 0.7, 1.3),
    ] {
        let rh = Element::Static {
            element: StaticNonlinearity::RelayHysteresis {
                level: m,
                half_width: h,
            },
        };
        let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0])).unwrap();
        let l = Loop::siso(&tf, rh, "k", k).unwrap();
        let (w_exact, a_exact) = (PI * k * m / (2.0 * h), 8.0 * h / (PI * PI));
        let rows = verify_loop(&l, &[k], &LoopVerifySettings::default()).unwrap();
        assert_eq!(rows.len(), 1, "k {k} M {m} h {h}: {rows:#?}");
        let r = &rows[0];
        assert!(r.predicted_stable);
        assert_eq!(r.verdict, Agreement::Mismatch, "{r:#?}");
        let sim = r.simulated.as_ref().unwrap();
        assert_eq!(sim.outcome, Outcome::LimitCycle);
        let o = r.orbit.as_ref().expect("the exact orbit");
        assert_eq!(o.stability, OrbitStability::Stable);
        assert!(o.multipliers.is_empty(), "{o:#?}");
        assert_eq!(r.stability_agrees, Some(true));
        for (what, a, w) in [
            ("run", sim.amplitude.unwrap(), sim.w.unwrap()),
            ("orbit", o.amplitude, o.w),
        ] {
            assert!(
                (a / a_exact - 1.0).abs() < 1e-9,
                "k {k} M {m} h {h} {what}: amplitude {a} vs {a_exact}"
            );
            assert!(
                (w / w_exact - 1.0).abs() < 1e-9,
                "k {k} M {m} h {h} {what}: w {w} vs {w_exact}"
            );
        }
        assert!((o.peak / h - 1.0).abs() < 1e-9, "peak {}", o.peak);
        assert!((r.predicted_amplitude - h).abs() <= 1e-12 * h);
    }
}
