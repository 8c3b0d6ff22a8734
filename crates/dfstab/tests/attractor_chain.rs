//! The attractor study of a chain loop and of a ring (issue 24): the long run on the chain's
//! driver, the orbits by Newton on its return map, the tangent Lyapunov exponent with its exact
//! monodromy, and every element's input amplitude over the settled orbit.

#[path = "common/rate_limited.rs"]
mod rate_limited;
#[path = "ring_common/mod.rs"]
#[allow(dead_code)] // The ring tests' shared elements: this file builds the ring of saturations.
mod ring_common;

use dfstab::feedback::Loop;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::attractor::{study, study_loop, AttractorKind, AttractorSettings};
use dfstab::time::chain::orbit::element_amplitudes;
use dfstab::time::orbit::{orbit_after_run, OrbitSettings, OrbitStability};
use rate_limited::rate_limit_then_saturation;
use ring_common::{ring, sat};

/// The study of `l` from rest but for `e(0) = e0` (every stage's state 0, as
/// tests/chain_orbit.rs starts) over `transient + time` s: classified periodic, its settled
/// orbit of one return stable and equal to `orbit`'s (the same Newton from another section
/// point, after a run of `t_orbit` s) to 1e-9 in period and state; every element's input
/// amplitude over it (issue 24 item 4) `orbit`'s of the same orbit to 1e-9, the first one
/// `orbit`'s own fundamental of `e` (a separate measurement); both exponents equal `ln rho / T`
/// of that orbit's multipliers within their uncertainty plus the bound of a chain that is not a
/// whole number of periods (3 / time, as in tests/attractor.rs). Returns the settled
/// amplitudes and `orbit`'s `(amplitude, w)`.
fn settles_on_its_exact_orbit(
    l: &Loop,
    e0: f64,
    (time, transient, t_orbit): (f64, f64, f64),
) -> (Vec<f64>, (f64, f64)) {
    let tl = study_loop(l).unwrap();
    let mut x0 = vec![0.0; tl.state_len()];
    let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x0[j] = 1.0;
    x0[j] = e0 / tl.error_signal(&x0);
    let s = AttractorSettings {
        time,
        transient,
        ..AttractorSettings::default()
    };
    let st = study(l, &x0, &s).unwrap();
    eprintln!("{:?}\n{:?}", st.classification, st.lyapunov);
    assert_eq!(st.classification.kind, AttractorKind::Periodic, "{st:?}");
    let o = st.settled.as_ref().unwrap();
    assert_eq!(o.returns, 1);
    assert_eq!(o.stability, OrbitStability::Stable);
    let os = OrbitSettings {
        tolerances: s.tolerances,
        ..OrbitSettings::default()
    };
    let r = orbit_after_run(&tl, &x0, t_orbit, &os).unwrap();
    eprintln!("settled {o:?}\norbit {r:?}");
    assert!((o.period - r.period).abs() < 1e-9 * r.period);
    let scale = r.state.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (a, b) in o.state.iter().zip(&r.state) {
        assert!(
            (a - b).abs() < 1e-9 * scale,
            "{:?} vs {:?}",
            o.state,
            r.state
        );
    }
    let amps = element_amplitudes(&tl, &r, &os).unwrap();
    eprintln!("settled amplitudes {:?}, orbit's {amps:?}", o.amplitudes);
    assert_eq!(o.amplitudes.len(), amps.len());
    for (a, b) in o.amplitudes.iter().zip(&amps) {
        assert!((a - b).abs() < 1e-9 * b, "{:?} vs {amps:?}", o.amplitudes);
    }
    assert!((o.amplitudes[0] - r.amplitude).abs() < 1e-9 * r.amplitude);
    let known = r.spectral_radius.ln() / r.period;
    let ly = &st.lyapunov;
    let bound = ly.uncertainty + 3.0 / ly.time;
    eprintln!("ln(rho)/T = {known:.8}; {ly:?}; bound {bound:.2e}");
    for (what, lam) in [("tangent", ly.tangent), ("benettin", ly.benettin)] {
        assert!(
            (lam - known).abs() <= bound,
            "{what} {lam} vs ln(rho)/T {known} (bound {bound})"
        );
    }
    (o.amplitudes.clone(), (r.amplitude, r.w))
}

/// A rate limit 0.5 then a saturation 1 before `2/(s (s + 1))` (README's chains section) settles
/// from `e(0) = 2.5` on its stable exact orbit (A = 4.7074, w = 0.4356: tests/chain_orbit.rs),
/// as [`settles_on_its_exact_orbit`] checks.
#[test]
fn rate_limit_then_saturation_settles_on_its_exact_orbit() {
    let c = rate_limit_then_saturation(0.5, 1.0);
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let l = Loop::siso(&tf, c, "k", 2.0).unwrap();
    let (amps, (a, w)) = settles_on_its_exact_orbit(&l, 2.5, (600.0, 400.0, 800.0));
    assert!((a - 4.7074).abs() < 5e-4 && (w - 0.4356).abs() < 5e-4);
    assert_eq!(amps.len(), 2);
    // The saturation's input is the rate limiter's output: below its own input's amplitude.
    assert!(amps[1] < amps[0]);
}

/// The README's ring (saturation 1, `1/(s+1)`, saturation 0.5, `10/(s(s+2))` closing) settles
/// from `e(0) = 1` on its stable exact orbit (tests/chain_orbit.rs: the same orbit against a long
/// run to 1e-6; the README's long run A = 1.62366 at w = 1.43335), as
/// [`settles_on_its_exact_orbit`] checks.
#[test]
fn the_readme_ring_settles_on_its_exact_orbit() {
    let l = Loop::from_ring(&ring(sat(1.0), sat(0.5)), "k", 10.0).unwrap();
    let (amps, (a, w)) = settles_on_its_exact_orbit(&l, 1.0, (300.0, 100.0, 400.0));
    assert!((a - 1.62366).abs() < 1e-5 && (w - 1.43335).abs() < 1e-5);
    assert_eq!(amps.len(), 2);
}
