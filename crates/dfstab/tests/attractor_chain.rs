//! The attractor study of a chain loop (issue 24): the long run on the chain's driver, the
//! orbits by Newton on its return map, the tangent Lyapunov exponent with its exact monodromy.

#[path = "common/rate_limited.rs"]
mod rate_limited;

use dfstab::feedback::Loop;
use dfstab::poly::Poly;
use dfstab::tf::Tf;
use dfstab::time::attractor::{study, study_loop, AttractorKind, AttractorSettings};
use dfstab::time::orbit::{orbit_after_run, OrbitSettings, OrbitStability};
use rate_limited::rate_limit_then_saturation;

/// A rate limit 0.5 then a saturation 1 before `2/(s (s + 1))` (README's chains section) settles
/// from `e(0) = 2.5` on its stable exact orbit (A = 4.7074, w = 0.4356: tests/chain_orbit.rs).
/// The study classifies it periodic; its settled orbit is `orbit`'s (the same Newton from
/// another section point) to 1e-9, and both exponents equal `ln rho / T` of that orbit's
/// multipliers within their uncertainty plus the bound of a chain that is not a whole number of
/// periods (3 / time, as in tests/attractor.rs).
#[test]
fn rate_limit_then_saturation_settles_on_its_exact_orbit() {
    let c = rate_limit_then_saturation(0.5, 1.0);
    let tf = Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 1.0, 1.0])).unwrap();
    let l = Loop::siso(&tf, c, "k", 2.0).unwrap();
    let tl = study_loop(&l).unwrap();
    // At rest but for e(0) = 2.5 (every stage's state 0), as tests/chain_orbit.rs starts.
    let mut x0 = vec![0.0; tl.state_len()];
    let j = (0..tl.order()).find(|&j| tl.linear.c[j] != 0.0).unwrap();
    x0[j] = 1.0;
    x0[j] = 2.5 / tl.error_signal(&x0);
    let s = AttractorSettings {
        time: 600.0,
        transient: 400.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &x0, &s).unwrap();
    eprintln!("{:?}\n{:?}", st.classification, st.lyapunov);
    assert_eq!(st.classification.kind, AttractorKind::Periodic, "{st:?}");
    let o = st.settled.as_ref().unwrap();
    assert_eq!(o.returns, 1);
    assert_eq!(o.stability, OrbitStability::Stable);
    let os = OrbitSettings {
        tolerances: s.tolerances,
        ..OrbitSettings::default()
    };
    let r = orbit_after_run(&tl, &x0, 800.0, &os).unwrap();
    eprintln!("settled {o:?}\norbit {r:?}");
    assert!((r.amplitude - 4.7074).abs() < 5e-4 && (r.w - 0.4356).abs() < 5e-4);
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
    let known = r.spectral_radius.ln() / r.period;
    let ly = st.lyapunov;
    let bound = ly.uncertainty + 3.0 / ly.time;
    eprintln!("ln(rho)/T = {known:.8}; {ly:?}; bound {bound:.2e}");
    for (what, lam) in [("tangent", ly.tangent), ("benettin", ly.benettin)] {
        assert!(
            (lam - known).abs() <= bound,
            "{what} {lam} vs ln(rho)/T {known} (bound {bound})"
        );
    }
}
