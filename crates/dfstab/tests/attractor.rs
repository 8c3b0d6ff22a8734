//! The long motion of the paper's loop at beta_l = 90 deg (issue 11, item 4): the Lyapunov
//! exponent by two methods, against the multipliers of the orbit the motion settles on, the
//! mirror symmetry of the orbits, and the amplitude band.

use dfstab::feedback::Loop;
use dfstab::time::attractor::*;
use dfstab::time::orbit::{OrbitSettings, OrbitStability};
use dfstab::time::sim::{simulate, TimeSimSettings};
use dfstab::vehicle::Vehicle;

fn paper(a1: f64, bl: f64) -> Loop {
    Loop::lester(&Vehicle::max_q(), 20.0, a1, 0.4, 2.0, bl).unwrap()
}

const START: [f64; 5] = [0.2, 0.0, 0.0, 0.0, 0.0];

/// At a1 = 35, beta_l = 90 the run settles, after switching sides every 12-13 returns, on a
/// stable orbit of 25 returns. The two Lyapunov methods (Benettin's pair, separation 1e-7, and
/// the tangent with the exact return-map derivative) follow the same reference chain, so they
/// differ only by the finite separation: agreement to 1e-6 relative. Both must equal
/// ln(rho)/period of that orbit's multipliers (Newton on the 25-return map, exact derivative):
/// the average over a chain that is not a whole number of periods differs from the per-period
/// rate by at most (the largest swing of the accumulated log-stretching within one period) / T;
/// the swing is below 3 (it is |ln rho| = 2.67 over the period), so the tolerance is 3 / T, and
/// the T/2 value must be within 6 / T.
#[test]
fn lyapunov_methods_agree_and_match_the_settled_orbit() {
    let l = paper(35.0, 90.0);
    let s = AttractorSettings {
        time: 10_000.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &START, &s).unwrap();
    let ly = st.lyapunov;
    eprintln!("{ly:?}");
    eprintln!("{:?}", st.classification);
    assert!((ly.benettin - ly.tangent).abs() <= 1e-6 * ly.tangent.abs());
    assert!((ly.benettin_half - ly.tangent_half).abs() <= 1e-6 * ly.tangent.abs());
    assert_eq!(st.classification.kind, AttractorKind::Periodic);
    let o = st.settled.as_ref().unwrap();
    assert_eq!(o.returns, 25);
    assert_eq!(o.stability, OrbitStability::Stable);
    let known = o.spectral_radius.ln() / o.period;
    eprintln!(
        "ln(rho)/period = {known:.8} (rho {:.6}, period {:.6} s); lambda T {:.8}, T/2 {:.8}",
        o.spectral_radius, o.period, ly.tangent, ly.tangent_half
    );
    assert!(known < 0.0);
    assert!((ly.tangent - known).abs() <= 3.0 / ly.time);
    assert!((ly.tangent_half - known).abs() <= 6.0 / ly.time);
    // Residence times do not grow: 12 and 13 returns alternately.
    let done = &st.residences[..st.residences.len() - 1];
    assert!(done.iter().all(|r| r.returns == 12 || r.returns == 13));
    let [a, b] = st.classification.residence_means.unwrap();
    assert!((b / a - 1.0).abs() < 0.01);
}

/// A stable period-one orbit (beta_l = 45, a1 = 35, where the engine dwells on its stops): the
/// exponent of both methods equals ln(rho)/period of `find_orbit`'s multipliers to 3 / T (the
/// same bound as above).
#[test]
fn lyapunov_on_a_stable_period_one_orbit() {
    let l = paper(35.0, 45.0);
    let s = AttractorSettings {
        time: 4000.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &START, &s).unwrap();
    let o = st.settled.as_ref().unwrap();
    assert_eq!(o.returns, 1);
    let known = o.spectral_radius.ln() / o.period;
    let ly = st.lyapunov;
    eprintln!("known {known:.8}, {ly:?}");
    assert_eq!(st.classification.kind, AttractorKind::Periodic);
    assert!((ly.tangent - known).abs() <= 3.0 / ly.time);
    assert!((ly.benettin - known).abs() <= 3.0 / ly.time);
    // find_orbit's multipliers (section basis) agree with the one-return map's eigenvalues.
    let tl = l.time_loop().unwrap();
    let f = dfstab::time::orbit::find_orbit(&tl, &o.state, o.period, &OrbitSettings::default())
        .unwrap();
    assert!((f.spectral_radius - o.spectral_radius).abs() <= 1e-6);
}

/// The loop is symmetric: the mirror image of the settled 25-return orbit is the same orbit
/// (Newton from the mirrored section point, brought to the next maximum of e by a short run,
/// converges to an orbit of the same period and spectral radius, to 1e-8). One-sided orbits
/// come in mirror pairs: on the branch born at the symmetry breaking (a1 = 28.19) each orbit's
/// mirror image is an orbit with the opposite bias (checked by `orbits_at`'s runs at the gain of
/// a branch point).
#[test]
fn orbits_are_mirror_images() {
    let l = paper(35.0, 90.0);
    let s = AttractorSettings {
        time: 1000.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &START, &s).unwrap();
    let o = st.settled.unwrap();
    let tl = l.time_loop().unwrap();
    let mirror: Vec<f64> = o.state.iter().map(|x| -x).collect();
    let run = simulate(&tl, &mirror, 2.0, &TimeSimSettings::default()).unwrap();
    let guess = &run.crossings.first().unwrap().state;
    let m =
        find_multi_return_orbit(&l, guess, o.period / 25.0, 25, &OrbitSettings::default()).unwrap();
    eprintln!(
        "orbit {} s rho {}; mirror {} s rho {}",
        o.period, o.spectral_radius, m.period, m.spectral_radius
    );
    assert!((m.period - o.period).abs() <= 1e-8 * o.period);
    assert!((m.spectral_radius - o.spectral_radius).abs() <= 1e-6);
    // The symmetric period-one orbit found from the run: bias zero, the known multipliers.
    let sym = &st.symmetric[0];
    assert!(sym.bias.abs() <= 1e-7 * sym.amplitude);
    assert!((sym.multipliers[0].re - 1.6502).abs() < 1e-4);
    assert!((sym.multipliers[1].re - 1.1989).abs() < 1e-4);
    // The one-sided branch by continuation down from it, and mirror pairs on it.
    let c = one_sided_branch(&l, sym, 20.0).unwrap();
    let born = c.bifurcations[0].point.gain;
    assert!((born - 28.1906364).abs() < 1e-6);
    let br = &c.branches[0];
    let p = &br.points[br.points.len() / 2];
    let lg = l.with_gain(p.gain);
    let short = AttractorSettings {
        time: 20.0,
        transient: 0.0,
        ..AttractorSettings::default()
    };
    let run = long_run(&lg, &p.orbit.state, &short).unwrap();
    let (_, one) = orbits_at(&lg, &run, &short).unwrap();
    assert!(one.len() >= 2);
    let (a, b) = (&one[0], &one[1]);
    eprintln!("a1 {}: bias {:+.8} and {:+.8}", p.gain, a.bias, b.bias);
    assert!((a.bias + b.bias).abs() <= 1e-8 * a.amplitude);
    assert!((a.amplitude - b.amplitude).abs() <= 1e-8 * a.amplitude);
    assert!((a.spectral_radius - b.spectral_radius).abs() <= 1e-5 * a.spectral_radius);
}

/// The band contains the settled orbit's amplitudes, measured independently: a plain simulation
/// from the orbit's section point over its 25 returns, the half peak-to-peak of e per return
/// (between successive section crossings), over beta_l.
#[test]
fn band_contains_the_settled_orbit() {
    let l = paper(35.0, 90.0);
    let s = AttractorSettings {
        time: 2000.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &START, &s).unwrap();
    let o = st.settled.unwrap();
    let tl = l.time_loop().unwrap();
    let run = simulate(
        &tl,
        &o.state,
        o.period * 1.001,
        &TimeSimSettings {
            sample_dt: Some(0.002),
            ..TimeSimSettings::default()
        },
    )
    .unwrap();
    let bl = 90f64.to_radians();
    let c = &run.crossings;
    assert!(c.len() >= 25);
    let b = st.bands.sigma.expect("an engine loop has the sigma band");
    let amp = st.bands.amplitude;
    assert_eq!(
        [amp.min / bl, amp.p01 / bl, amp.p99 / bl, amp.max / bl].map(f64::to_bits),
        [b.min, b.p01, b.p99, b.max].map(f64::to_bits),
        "the engine's sigma band is its amplitude band over beta_l"
    );
    for w in c.windows(2).take(25) {
        let e: Vec<f64> = run
            .history
            .iter()
            .filter(|h| h.t >= w[0].t && h.t <= w[1].t)
            .map(|h| h.e)
            .collect();
        let hi = e.iter().cloned().fold(f64::MIN, f64::max);
        let lo = e.iter().cloned().fold(f64::MAX, f64::min);
        let a = 0.5 * (hi - lo) / bl;
        // Sampled extremes lie within 1e-5 of the true ones (dt 2 ms, w 2 rad/s).
        assert!(a >= b.min - 1e-5 && a <= b.max + 1e-5, "{a} outside {b:?}");
    }
    let sym = &st.symmetric[0];
    eprintln!(
        "band sigma_peak {b:?}; symmetric orbit sigma_peak {}",
        sym.peak / bl
    );
}

/// A saturation loop, `12/(s(s+1)(s+2))` around a unit saturation, settles on its stable
/// symmetric cycle (one return per period). Before, the classification was `undetermined` ("no
/// period of at most 200 returns found"): in the companion form one state is `e'`'s and vanishes
/// at every maximum of `e`, and its points were compared to 1e-6 of their own rounding noise.
#[test]
fn a_saturation_loop_settles_on_a_period_one_orbit() {
    use dfstab::nonlinearity::Element;
    use dfstab::poly::Poly;
    use dfstab::statics::StaticNonlinearity;
    let tf =
        dfstab::tf::Tf::new(Poly::new(vec![1.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0])).unwrap();
    let sat = Element::Static {
        element: StaticNonlinearity::Saturation {
            slope: 1.0,
            breakpoint: 1.0,
        },
    };
    let l = Loop::siso(&tf, sat, "k", 12.0).unwrap();
    let tl = l.time_loop().unwrap();
    let s = AttractorSettings {
        time: 2000.0,
        ..AttractorSettings::default()
    };
    let st = study(&l, &tl.default_start(), &s).unwrap();
    assert_eq!(
        st.classification.kind,
        AttractorKind::Periodic,
        "{:?}",
        st.classification
    );
    assert_eq!(st.classification.returns_per_period, Some(1));
    let o = st.settled.as_ref().unwrap();
    assert_eq!(o.returns, 1);
    assert_eq!(o.stability, OrbitStability::Stable);
    // The exponent is the settled orbit's ln(rho)/period (the bound of the tests above).
    let known = o.spectral_radius.ln() / o.period;
    assert!((st.lyapunov.tangent - known).abs() <= 3.0 / st.lyapunov.time);
    // The band of a loop without the engine is its amplitude (input units), never a `sigma`:
    // settled on the cycle, the band is the symmetric orbit's half peak-to-peak.
    assert!(st.bands.sigma.is_none() && st.bands.beta_deg.is_none());
    let peak = st.symmetric[0].peak;
    let b = st.bands.amplitude;
    for x in [b.min, b.max] {
        assert!(
            (x - peak).abs() < 1e-3 * peak,
            "band {b:?}, orbit half peak-to-peak {peak}"
        );
    }
    let json = serde_json::to_value(st.bands).unwrap();
    assert!(
        json.get("sigma").is_none() && json.get("amplitude").is_some(),
        "{json}"
    );
}
