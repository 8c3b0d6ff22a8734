//! Tests of the hybrid (stop-limited engine) driver and of the integrated steady state

// Exact comparisons are what these tests check: steps land on t_end exactly, resets put the
// engine exactly on the stop, and repeated runs must be bit-identical.
#![allow(clippy::float_cmp)]
//! (`dfstab::hybrid`).

use dfstab::hybrid::{
    engine_steady_state, Control, EngineSystem, HybridDriver, HybridSettings, IntegratedOrbit,
    Mode, ResponseKind, RunEnd, SinusoidalEngine, SteadyStateSettings,
};
use dfstab::labels::{EventKind, Stop};
use dfstab::Error;
use proptest::prelude::*;
use std::f64::consts::PI;

/// Eqs. (A10)-(A11): linear amplitude and lag (the lag read as the angle in (0, pi)).
fn linear_response(xi: f64, om: f64) -> (f64, f64) {
    let a = 1.0 / (4.0 * xi * xi * om * om + (1.0 - om * om).powi(2)).sqrt();
    let phi2 = (2.0 * xi * om).atan2(1.0 - om * om);
    (a, phi2)
}

fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// Bessel function of the first kind by its power series (|z| < 3 here).
fn bessel_j(n: i32, z: f64) -> f64 {
    let mut term = (0.5 * z).powi(n) / (1..=n).map(f64::from).product::<f64>();
    let mut sum = term;
    for m in 1..40 {
        term *= -(0.25 * z * z) / (f64::from(m) * f64::from(m + n));
        sum += term;
    }
    sum
}

fn steady(xi: f64, om: f64, sigma: f64, bl: f64) -> IntegratedOrbit {
    engine_steady_state(
        xi,
        om,
        sigma,
        bl,
        [0.0, 0.0],
        &SteadyStateSettings::default(),
    )
    .expect("steady state")
}

/// Steady state started on the linear orbit of eq. (A9) (clamped to the band): reaches the
/// non-impacting response where it exists, even where an impacting one coexists.
fn steady_from_linear(xi: f64, om: f64, sigma: f64, bl: f64) -> IntegratedOrbit {
    let (a, phi2) = linear_response(xi, om);
    let start = [
        (-a * phi2.sin()).clamp(-1.0 / sigma, 1.0 / sigma),
        2.0 * PI * a * phi2.cos(),
    ];
    engine_steady_state(xi, om, sigma, bl, start, &SteadyStateSettings::default())
        .expect("steady state")
}

#[test]
fn linear_mode_matches_eqs_a9_to_a11() {
    let bl = PI / 4.0;
    let mut worst: f64 = 0.0;
    for &(xi, om) in &[(0.2, 0.6), (0.4, 1.2), (0.7, 1.0), (0.1, 0.95), (0.4, 3.0)] {
        let (a, phi2) = linear_response(xi, om);
        let sigma = 0.8 / a; // sigma A = 0.8 < 1: the stops are not reached.
        let o = steady_from_linear(xi, om, sigma, bl);
        assert_eq!(o.kind, ResponseKind::NonImpacting, "xi {xi} Om {om}");
        assert!(o.events.is_empty());
        let da = (o.delta_fundamental.amplitude - a).abs();
        let dp = wrap(o.delta_fundamental.phase + phi2).abs();
        worst = worst.max(da).max(dp);
        assert!(
            da < 1e-10,
            "xi {xi} Om {om}: amplitude {} vs {a}",
            o.delta_fundamental.amplitude
        );
        assert!(
            dp < 1e-10,
            "xi {xi} Om {om}: phase {} vs {}",
            o.delta_fundamental.phase,
            -phi2
        );
        assert!(o.delta_mean.abs() < 1e-12);
        assert!(o.periodicity_residual <= 1e-12);
        // gamma = sin(z sin(.)) with z = beta_l sigma A: fundamental 2 J1(z), third 2 J3(z), no
        // even terms (Jacobi–Anger).
        let z = bl * sigma * a;
        let g1 = o.gamma_fundamental.amplitude;
        assert!(
            (g1 - 2.0 * bessel_j(1, z)).abs() < 1e-10,
            "gamma1 {g1} vs {}",
            2.0 * bessel_j(1, z)
        );
        assert!(wrap(o.gamma_fundamental.phase + phi2).abs() < 1e-10);
        let g3 = o.gamma_harmonics[1];
        assert_eq!(g3.order, 3);
        assert!(
            (g3.amplitude - 2.0 * bessel_j(3, z)).abs() < 1e-11,
            "{g3:?}"
        );
        let g2 = o.gamma_harmonics[0];
        assert!(g2.amplitude < 1e-11 && o.gamma_mean.abs() < 1e-11, "{g2:?}");
        // Sampling agrees with the fundamental.
        for (tau, d) in o.sample_delta(7) {
            let exact = a * (2.0 * PI * tau - phi2).sin();
            assert!((d - exact).abs() < 1e-10, "tau {tau}: {d} vs {exact}");
            // One period later (the orbit's phase wraps), delta is the same.
            assert!((o.delta_at(tau + 3.0) - exact).abs() < 1e-10);
        }
    }
    println!("linear mode: worst amplitude/phase error {worst:e}");
}

#[test]
fn impacting_orbit_coexists_with_the_linear_one_far_above_resonance() {
    // xi = 0.4, Omega = 3, sigma A = 0.8: from rest the transient hits the stops and settles on a
    // touching orbit; from the linear orbit it stays linear. Both are periodic to 1e-12.
    let (a, _) = linear_response(0.4, 3.0);
    let from_rest = steady(0.4, 3.0, 0.8 / a, 0.5);
    let from_linear = steady_from_linear(0.4, 3.0, 0.8 / a, 0.5);
    assert_eq!(from_linear.kind, ResponseKind::NonImpacting);
    println!(
        "Omega 3: from rest {:?} delta1 {:?} rho {:?}",
        from_rest.kind, from_rest.delta_fundamental, from_rest.monodromy_radius
    );
    assert_eq!(from_rest.kind, ResponseKind::Touching);
    assert!(from_rest.periodicity_residual <= 1e-12);
    assert!(from_rest.delta_fundamental.amplitude > a);
}

#[test]
fn asymmetric_one_sided_orbit_near_grazing() {
    // Reading notes: for xi = 0.4, Omega 0.5-0.9 and 1 < sigma A < 1.01 the attractor touches one
    // stop per period, so gamma has a mean and even harmonics (against the paper's remark under
    // eq. (8)). At Omega = 0.7, sigma A = 1.005, from rest:
    let (xi, om) = (0.4, 0.7);
    let (a, _) = linear_response(xi, om);
    let o = steady(xi, om, 1.005 / a, 0.8);
    println!(
        "asymmetric: events {:?} gamma mean {:e} second {:?}",
        o.events, o.gamma_mean, o.gamma_harmonics[0]
    );
    assert_eq!(o.kind, ResponseKind::Touching);
    assert_eq!(o.events.len(), 1, "{:?}", o.events);
    assert!(o.gamma_mean.abs() > 1e-3, "mean {}", o.gamma_mean);
    assert!(o.gamma_harmonics[0].amplitude > 1e-3);
    assert!(o.periodicity_residual <= 1e-12);
    let broken = o
        .sample_delta(16)
        .iter()
        .map(|&(t, d)| (o.delta_at(t + 0.5) + d).abs())
        .fold(0.0f64, f64::max);
    assert!(
        broken > 1e-3,
        "half-wave antisymmetry should be broken ({broken})"
    );
    // Just past the band the symmetric touching orbit is back.
    let o = steady(xi, om, 1.02 / a, 0.8);
    assert_eq!(o.events.len(), 2);
    assert!(o.gamma_mean.abs() < 1e-11);
}

#[test]
fn grazing_start_converges() {
    // Regression: started on the linear orbit with sigma A = 1, 1 + 1e-9 (the orbit grazes the
    // stops), Newton steps on the square-root-singular map once cycled with the start clamped to
    // the stop until the period budget ran out. Now steps beyond the stops and steps that raise the
    // residual give way to plain periods.
    for &(xi, om) in &[(0.7, 1.0), (0.2, 0.6), (0.4, 1.2)] {
        let (a, _) = linear_response(xi, om);
        for f in [1.0, 1.0 + 1e-9, 1.0 - 1e-9] {
            let o = steady_from_linear(xi, om, f / a, 0.8);
            assert!(o.periodicity_residual <= 1e-12);
            assert!(
                o.periods < 60,
                "xi {xi} Om {om} sigma A {f}: {} periods",
                o.periods
            );
            if f < 1.0 {
                assert_eq!(o.kind, ResponseKind::NonImpacting);
            } else {
                assert_eq!(o.kind, ResponseKind::Touching);
            }
        }
    }
}

#[test]
fn subharmonic_response_is_reported_not_hidden() {
    // Light damping, xi = 0.05, Omega = 0.72, sigma = 0.5: the engine settles on a period-3
    // response (integration shows the Poincare points cycling through three values), so no
    // period-1 orbit is reached: an error, not a quiet wrong answer.
    match engine_steady_state(
        0.05,
        0.72,
        0.5,
        0.8,
        [0.0, 0.0],
        &SteadyStateSettings::default(),
    ) {
        Err(Error::NoConvergence { detail, .. }) => assert!(detail.contains("period-1")),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn dwell_orbit_paper_figure_4a() {
    // xi = 0.4, Omega = 1.2, sigma = 2 (figure 4(a)): dwells on both stops, released where the
    // forcing sin(2 pi tau) falls through 1/sigma: tau = 5/12 (upper) and 11/12 (lower).
    let o = steady(0.4, 1.2, 2.0, PI / 4.0);
    assert_eq!(o.kind, ResponseKind::Dwelling);
    assert_eq!(o.events.len(), 4, "{:?}", o.events);
    let kinds: Vec<_> = o.events.iter().map(|e| (e.kind, e.stop)).collect();
    assert_eq!(
        kinds,
        [
            (EventKind::Arrive, Stop::Upper),
            (EventKind::Release, Stop::Upper),
            (EventKind::Arrive, Stop::Lower),
            (EventKind::Release, Stop::Lower)
        ]
    );
    assert!(
        (o.events[1].tau - 5.0 / 12.0).abs() < 1e-13,
        "{:?}",
        o.events[1]
    );
    assert!(
        (o.events[3].tau - 11.0 / 12.0).abs() < 1e-13,
        "{:?}",
        o.events[3]
    );
    // Half-wave antisymmetry: impacts half a period apart with equal speeds.
    assert!((o.events[2].tau - o.events[0].tau - 0.5).abs() < 1e-11);
    let (s1, s2) = (o.events[0].speed, o.events[2].speed);
    assert!((s1 - s2).abs() < 1e-9 * s1, "{s1} {s2}");
    // On the stop during the dwell, and symmetric waveform.
    let mid = 0.5 * (o.events[0].tau + o.events[1].tau);
    assert_eq!(o.delta_at(mid), 0.5);
    for (tau, d) in o.sample_delta(16) {
        assert!(d.abs() <= 0.5, "constraint violated at {tau}: {d}");
        assert!(
            (o.delta_at(tau + 0.5) + d).abs() < 1e-10,
            "antisymmetry at {tau}"
        );
    }
    // Even harmonics and mean vanish for the symmetric orbit.
    assert!(o.gamma_mean.abs() < 1e-12 && o.delta_mean.abs() < 1e-12);
    for h in o.gamma_harmonics.iter().filter(|h| h.order % 2 == 0) {
        assert!(h.amplitude < 1e-11, "{h:?}");
    }
    let big = o
        .gamma_harmonics
        .iter()
        .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
        .unwrap();
    assert_eq!(big.order, 3);
    assert_eq!(o.monodromy_radius, Some(0.0));
    assert!(o.periodicity_residual <= 1e-12);
}

#[test]
fn touching_orbit_paper_figure_4b() {
    // xi = 0.2, Omega = 0.6, sigma = 1 (figure 4(b)): reaches the stops and leaves at once.
    let o = steady(0.2, 0.6, 1.0, PI / 4.0);
    assert_eq!(o.kind, ResponseKind::Touching, "{:?}", o.events);
    assert_eq!(o.events.len(), 2);
    assert!(o.events.iter().all(|e| e.kind == EventKind::Touch));
    assert!((o.events[1].tau - o.events[0].tau - 0.5).abs() < 1e-11);
    let max = o
        .sample_delta(2000)
        .iter()
        .map(|p| p.1)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(max <= 1.0 && max > 0.999, "max delta {max}");
    assert!(o.periodicity_residual <= 1e-12);
    // Linear prediction would exceed the stop: the limited amplitude is below A.
    let (a, _) = linear_response(0.2, 0.6);
    assert!(o.delta_fundamental.amplitude < a);
}

#[test]
fn resonant_cusped_orbit_paper_figure_4c() {
    // xi = 0.2, Omega = 1, sigma = 0.5 (figure 4(c)): cusped response, touches.
    let o = steady(0.2, 1.0, 0.5, PI / 2.0);
    assert_eq!(o.kind, ResponseKind::Touching, "{:?}", o.events);
    assert!(o.periodicity_residual <= 1e-12);
    assert!(o.delta_fundamental.amplitude < 2.0 * 1.2);
}

#[test]
fn steady_state_is_bit_identical_between_runs() {
    for &(xi, om, sigma) in &[(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.3, 0.8, 0.4)] {
        let a = steady(xi, om, sigma, 1.0);
        let b = steady(xi, om, sigma, 1.0);
        assert_eq!(a.start.map(f64::to_bits), b.start.map(f64::to_bits));
        assert_eq!(
            a.gamma_fundamental.amplitude.to_bits(),
            b.gamma_fundamental.amplitude.to_bits()
        );
        assert_eq!(
            a.gamma_fundamental.phase.to_bits(),
            b.gamma_fundamental.phase.to_bits()
        );
        assert_eq!(a.events, b.events);
        assert_eq!((a.periods, a.steps), (b.periods, b.steps));
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
    }
}

#[test]
fn bad_input_is_an_error_naming_the_parameter() {
    let s = SteadyStateSettings::default();
    type Case = (f64, f64, f64, f64, [f64; 2], &'static str);
    let cases: [Case; 9] = [
        (0.0, 1.0, 1.0, 0.5, [0.0, 0.0], "xi"),
        (-0.1, 1.0, 1.0, 0.5, [0.0, 0.0], "xi"),
        (0.3, 0.0, 1.0, 0.5, [0.0, 0.0], "omega_ratio"),
        (0.3, 1.0, -2.0, 0.5, [0.0, 0.0], "sigma"),
        (0.3, 1.0, f64::NAN, 0.5, [0.0, 0.0], "sigma"),
        (0.3, 1.0, 1.0, 0.0, [0.0, 0.0], "beta_limit_rad"),
        (0.3, 1.0, 1.0, 1.6, [0.0, 0.0], "beta_limit_rad"),
        (0.3, 1.0, 2.0, 0.5, [0.6, 0.0], "start[0]"),
        (0.3, 1.0, 2.0, 0.5, [0.0, f64::INFINITY], "start[1]"),
    ];
    for (xi, om, sigma, bl, start, name) in cases {
        match engine_steady_state(xi, om, sigma, bl, start, &s) {
            Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("expected an error naming {name}, got {other:?}"),
        }
    }
    // beta_l = pi/2 is allowed.
    assert!(engine_steady_state(0.4, 1.2, 2.0, PI / 2.0, [0.0, 0.0], &s).is_ok());
}

#[test]
fn too_few_periods_is_a_convergence_error() {
    // Light damping: the transient cannot settle in 3 periods.
    let s = SteadyStateSettings {
        max_periods: 3,
        ..SteadyStateSettings::default()
    };
    match engine_steady_state(0.05, 0.9, 0.3, 0.5, [0.0, 0.0], &s) {
        Err(Error::NoConvergence { solver, .. }) => assert!(solver.contains("engine_steady_state")),
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn start_on_the_stop_and_at_rest_inside_the_band() {
    // Starting exactly on a stop is allowed (the start is settled like an arrival).
    let o = engine_steady_state(
        0.4,
        1.2,
        2.0,
        0.5,
        [0.5, 0.0],
        &SteadyStateSettings::default(),
    )
    .unwrap();
    let r = steady(0.4, 1.2, 2.0, 0.5);
    assert!((o.gamma_fundamental.amplitude - r.gamma_fundamental.amplitude).abs() < 1e-12);
}

// ------------------------------------------------------------------------------------------------
// The driver on small test systems.

/// Undamped, unforced engine (xi = 0, beta_c = 0).
struct Undamped {
    wn: f64,
    bl: f64,
}

impl EngineSystem<2> for Undamped {
    const BETA: usize = 0;
    const BETA_DOT: usize = 1;
    fn wn(&self) -> f64 {
        self.wn
    }
    fn xi(&self) -> f64 {
        0.0
    }
    fn beta_limit(&self) -> f64 {
        self.bl
    }
    fn beta_command(&self, _t: f64, _y: &[f64; 2]) -> f64 {
        0.0
    }
    fn other_rhs(&self, _t: f64, _y: &[f64; 2], _dy: &mut [f64; 2]) {}
}

#[test]
fn undamped_engine_conserves_energy_between_impacts() {
    // beta(0) = 0, beta'(0) = 2 wn bl: beta = 2 bl sin(wn t) reaches the stop at t = pi/(6 wn) with
    // speed sqrt(3) wn bl; the drive -wn^2 bl is inward, so it touches and leaves. Afterwards
    // beta = bl cos(wn (t - t1)) just grazes the other stop with zero speed, every half period.
    let sys = Undamped { wn: 3.0, bl: 0.4 };
    let energy = |y: &[f64; 2]| 0.5 * y[1] * y[1] + 0.5 * sys.wn * sys.wn * y[0] * y[0];
    let mut d =
        HybridDriver::new(&sys, 0.0, [0.0, 2.0 * 3.0 * 0.4], HybridSettings::default()).unwrap();
    let e0 = energy(&d.state());
    let e1 = 0.5 * 9.0 * 0.16;
    let t1 = PI / 18.0;
    let mut worst_drift: f64 = 0.0;
    let mut worst_excess: f64 = 0.0;
    let end = d
        .run(5.0, |piece| {
            let e_ref = if piece.t1 <= t1 + 1e-9 { e0 } else { e1 };
            for k in 0..=4 {
                let t = piece.t0 + (piece.t1 - piece.t0) * k as f64 / 4.0;
                let y = piece.step.eval(t);
                worst_drift = worst_drift.max((energy(&y) - e_ref).abs() / e_ref);
                worst_excess = worst_excess.max(y[0].abs() - 0.4);
            }
            Control::Continue
        })
        .unwrap();
    assert_eq!(end, RunEnd::ReachedEnd);
    let ev = d.events();
    assert!(!ev.is_empty());
    assert!((ev[0].t - t1).abs() < 1e-12, "first arrival at {}", ev[0].t);
    assert_eq!((ev[0].kind, ev[0].stop), (EventKind::Touch, Stop::Upper));
    let speed = ev[0].speed;
    assert!(
        (speed - 3f64.sqrt() * 3.0 * 0.4).abs() < 1e-10,
        "speed {speed}"
    );
    // Later arrivals (grazing touches, if detected at all) have ~zero speed.
    for e in &ev[1..] {
        assert_eq!(e.kind, EventKind::Touch, "{e:?}");
        assert!(e.speed < 1e-5, "{e:?}");
    }
    println!(
        "undamped: {} events, worst relative energy drift {worst_drift:e}, worst excess {worst_excess:e}",
        ev.len()
    );
    assert!(worst_drift < 1e-10, "energy drift {worst_drift:e}");
    assert!(worst_excess < 1e-12, "stop exceeded by {worst_excess:e}");
    assert_eq!(d.mode(), Mode::Free);
    assert_eq!(d.t(), 5.0);
}

/// Engine with an extra state x' = sin(beta) (the vehicle, in miniature) and a constant command.
struct WithLoad {
    bc: f64,
}

impl EngineSystem<3> for WithLoad {
    const BETA: usize = 1;
    const BETA_DOT: usize = 2;
    fn wn(&self) -> f64 {
        10.0
    }
    fn xi(&self) -> f64 {
        0.3
    }
    fn beta_limit(&self) -> f64 {
        0.5
    }
    fn beta_command(&self, t: f64, _y: &[f64; 3]) -> f64 {
        self.bc * (if t < 2.0 { 1.0 } else { -1.0 })
    }
    fn other_rhs(&self, _t: f64, y: &[f64; 3], dy: &mut [f64; 3]) {
        dy[0] = y[1].sin();
    }
}

#[test]
fn dwell_keeps_the_rest_of_the_state_integrating_and_releases() {
    // Command 0.8 > beta_l: the engine hits the upper stop and dwells; at t = 2 the command jumps to
    // -0.8 (the drive turns inward): released at t = 2, then hits the lower stop and dwells there.
    let sys = WithLoad { bc: 0.8 };
    let mut d = HybridDriver::new(&sys, 0.0, [0.0, 0.0, 0.0], HybridSettings::default()).unwrap();
    d.run(1.5, |_| Control::Continue).unwrap();
    let ev = d.events().to_vec();
    assert_eq!(ev.len(), 1, "{ev:?}");
    assert_eq!((ev[0].kind, ev[0].stop), (EventKind::Arrive, Stop::Upper));
    assert_eq!(d.mode(), Mode::OnUpperStop);
    let x_imp = ev[0].state[0];
    let y = d.state();
    assert_eq!(y[1], 0.5);
    assert_eq!(y[2], 0.0);
    let expect = x_imp + 0.5f64.sin() * (1.5 - ev[0].t);
    assert!((y[0] - expect).abs() < 1e-12, "{} vs {expect}", y[0]);
    // The command is discontinuous at t = 2: integrate to 2 exactly, then on.
    d.run(2.0, |_| Control::Continue).unwrap();
    d.run(4.0, |_| Control::Continue).unwrap();
    let ev = d.events();
    let kinds: Vec<_> = ev.iter().map(|e| (e.kind, e.stop)).collect();
    assert_eq!(kinds[1], (EventKind::Release, Stop::Upper), "{kinds:?}");
    assert!((ev[1].t - 2.0).abs() < 1e-12, "release at {}", ev[1].t);
    assert_eq!(kinds[2], (EventKind::Arrive, Stop::Lower), "{kinds:?}");
    assert_eq!(d.mode(), Mode::OnLowerStop);
    let c = d.counts();
    assert_eq!((c.impacts, c.releases, c.touches), (2, 1, 0));
    assert!(c.ode.accepted > 0);
}

/// Command beta_c = bl + rate * t: at t = 0 the drive is exactly zero and turns outward.
struct Ramp {
    rate: f64,
}

impl EngineSystem<2> for Ramp {
    const BETA: usize = 0;
    const BETA_DOT: usize = 1;
    fn wn(&self) -> f64 {
        5.0
    }
    fn xi(&self) -> f64 {
        0.5
    }
    fn beta_limit(&self) -> f64 {
        0.3
    }
    fn beta_command(&self, t: f64, _y: &[f64; 2]) -> f64 {
        0.3 + self.rate * t
    }
    fn other_rhs(&self, _t: f64, _y: &[f64; 2], _dy: &mut [f64; 2]) {}
}

#[test]
fn zero_drive_at_rest_on_the_stop_turning_outward_dwells() {
    // Regression for the zero-at-reset trap: the engine rests exactly on the stop (impact function
    // exactly 0) and the drive is exactly 0 but turning outward. The start is not an event, yet the
    // engine must not creep past the stop: the driver sees the outward motion and dwells.
    let sys = Ramp { rate: 1.0 };
    let mut d = HybridDriver::new(&sys, 0.0, [0.3, 0.0], HybridSettings::default()).unwrap();
    assert_eq!(d.mode(), Mode::Free);
    let mut worst: f64 = 0.0;
    d.run(1.0, |p| {
        for k in 0..=8 {
            let t = p.t0 + (p.t1 - p.t0) * k as f64 / 8.0;
            worst = worst.max(p.step.eval(t)[0] - 0.3);
        }
        Control::Continue
    })
    .unwrap();
    assert_eq!(d.mode(), Mode::OnUpperStop);
    assert!(worst <= 0.0, "exceeded the stop by {worst:e}");
    let ev = d.events();
    assert_eq!(ev.len(), 1, "{ev:?}");
    assert_eq!(ev[0].t, 0.0);
    assert_eq!(
        (ev[0].kind, ev[0].stop, ev[0].speed),
        (EventKind::Arrive, Stop::Upper, 0.0)
    );
    // Turning inward instead: the engine leaves without any event, and no re-trigger at t = 0.
    let sys = Ramp { rate: -1.0 };
    let mut d = HybridDriver::new(&sys, 0.0, [0.3, 0.0], HybridSettings::default()).unwrap();
    d.run(0.2, |_| Control::Continue).unwrap();
    assert!(d.events().is_empty(), "{:?}", d.events());
    assert!(d.state()[0] < 0.3);
}

#[test]
fn start_states_on_the_stop() {
    let eng = SinusoidalEngine {
        wn: 10.0,
        xi: 0.3,
        beta_limit: 0.5,
        beta0: 1.0,
        omega: 2.0,
    };
    let hs = HybridSettings::default();
    // At t = 1 the command sin 2 = 0.909 > 0.5: drive outward -> dwell at once, no event.
    let d = HybridDriver::new(&eng, 1.0, [0.5, 0.0], hs).unwrap();
    assert_eq!(d.mode(), Mode::OnUpperStop);
    assert!(d.events().is_empty());
    // Moving outward at the stop: an impact at t0 with that speed.
    let d = HybridDriver::new(&eng, 1.0, [0.5, 2.0], hs).unwrap();
    assert_eq!(d.mode(), Mode::OnUpperStop);
    let e = d.events()[0];
    assert_eq!(
        (e.kind, e.stop, e.speed),
        (EventKind::Arrive, Stop::Upper, 2.0)
    );
    assert_eq!(d.state()[1], 0.0);
    // At t = 0 the command is 0: drive inward -> free; moving outward there is a touch.
    let d = HybridDriver::new(&eng, 0.0, [-0.5, -1.0], hs).unwrap();
    assert_eq!(d.mode(), Mode::Free);
    let e = d.events()[0];
    assert_eq!((e.kind, e.stop), (EventKind::Touch, Stop::Lower));
    // Outside the stops: an error naming beta.
    match HybridDriver::new(&eng, 0.0, [0.5000001, 0.0], hs) {
        Err(Error::InvalidParameter { name, .. }) => assert!(name.contains("beta")),
        other => panic!("expected InvalidParameter, got {:?}", other.err()),
    }
    // Bad engine parameters.
    let bad = SinusoidalEngine { wn: -1.0, ..eng };
    assert!(matches!(
        HybridDriver::new(&bad, 0.0, [0.0, 0.0], hs),
        Err(Error::InvalidParameter { ref name, .. }) if name == "wn"
    ));
}

#[test]
fn observer_can_stop_the_run_and_sees_contiguous_pieces() {
    let eng = SinusoidalEngine {
        wn: 2.0 * PI / 1.2,
        xi: 0.4,
        beta_limit: 0.5,
        beta0: 1.0,
        omega: 2.0 * PI,
    };
    let mut d = HybridDriver::new(&eng, 0.0, [0.0, 0.0], HybridSettings::default()).unwrap();
    let mut last_t1 = 0.0;
    let mut gaps: f64 = 0.0;
    let mut n = 0;
    let end = d
        .run(10.0, |p| {
            gaps = gaps.max((p.t0 - last_t1).abs());
            last_t1 = p.t1;
            n += 1;
            if p.t1 > 3.0 {
                Control::Stop
            } else {
                Control::Continue
            }
        })
        .unwrap();
    assert_eq!(end, RunEnd::StoppedByObserver);
    assert!(d.t() > 3.0 && d.t() < 10.0);
    assert_eq!(gaps, 0.0);
    assert!(n > 10);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any damping and frequency, amplitude below the stop: the integrated response is the linear
    /// one of eqs. (A9)-(A11).
    #[test]
    fn linear_mode_property(xi in 0.15f64..0.9, om in 0.3f64..3.0, frac in 0.1f64..0.95) {
        let (a, phi2) = linear_response(xi, om);
        let sigma = frac / a;
        let o = steady_from_linear(xi, om, sigma, 0.7);
        prop_assert_eq!(o.kind, ResponseKind::NonImpacting);
        prop_assert!((o.delta_fundamental.amplitude - a).abs() < 1e-10);
        prop_assert!(wrap(o.delta_fundamental.phase + phi2).abs() < 1e-10);
    }

    /// Symmetric forcing of a well-damped engine beyond the stops gives a half-wave antisymmetric
    /// response: gamma has no mean and no even harmonics.
    #[test]
    fn limited_response_is_half_wave_antisymmetric(om in 0.8f64..2.5, sigma in 1.2f64..4.0) {
        let o = steady(0.6, om, sigma, 0.9);
        prop_assert!(o.periodicity_residual <= 1e-12);
        prop_assert!(o.gamma_mean.abs() < 1e-10, "mean {}", o.gamma_mean);
        for h in o.gamma_harmonics.iter().filter(|h| h.order % 2 == 0) {
            prop_assert!(h.amplitude < 1e-10, "{:?}", h);
        }
        for (tau, d) in o.sample_delta(8) {
            prop_assert!(d.abs() <= 1.0 / sigma);
            prop_assert!((o.delta_at(tau + 0.5) + d).abs() < 1e-9);
        }
    }
}

/// A miniature closed loop in the paper's layout: state `(y', theta, theta', beta, beta')`, pitch
/// `theta'' = mu_a theta + mu_c sin(beta)` (statically unstable), drift `y'' = -f sin(beta)`,
/// autopilot `beta_c = a0 (theta_p - theta) - a1 theta'` with `theta_p = 0`.
struct MiniLoop {
    mu_a: f64,
    mu_c: f64,
    a0: f64,
    a1: f64,
}

impl EngineSystem<5> for MiniLoop {
    const BETA: usize = 3;
    const BETA_DOT: usize = 4;
    fn wn(&self) -> f64 {
        50.0
    }
    fn xi(&self) -> f64 {
        0.5
    }
    fn beta_limit(&self) -> f64 {
        0.1
    }
    fn beta_command(&self, _t: f64, y: &[f64; 5]) -> f64 {
        -self.a0 * y[1] - self.a1 * y[2]
    }
    fn other_rhs(&self, _t: f64, y: &[f64; 5], dy: &mut [f64; 5]) {
        let gamma = y[3].sin();
        dy[0] = -3.0 * gamma;
        dy[1] = y[2];
        dy[2] = self.mu_a * y[1] + self.mu_c * gamma;
    }
}

#[test]
fn closed_loop_recovers_through_stop_dwells() {
    // A large initial attitude saturates the engine on the lower stop (command -1 rad against a
    // 0.1 rad stop); the state-dependent release is located on the dense output, the vehicle
    // states keep integrating during the dwell, and the loop recovers.
    let sys = MiniLoop {
        mu_a: 1.0,
        mu_c: 20.0,
        a0: 2.0,
        a1: 0.8,
    };
    let mut d = HybridDriver::new(
        &sys,
        0.0,
        [0.0, 0.5, 0.0, 0.0, 0.0],
        HybridSettings::default(),
    )
    .unwrap();
    let mut worst_excess: f64 = f64::NEG_INFINITY;
    let mut dwell_beta_spread: f64 = 0.0;
    let mut theta_moves_in_dwell = false;
    d.run(12.0, |p| {
        let a = p.step.eval(p.t0);
        for k in 0..=4 {
            let t = p.t0 + (p.t1 - p.t0) * k as f64 / 4.0;
            let y = p.step.eval(t);
            worst_excess = worst_excess.max(y[3].abs() - 0.1);
            if p.mode != Mode::Free {
                dwell_beta_spread = dwell_beta_spread.max((y[3] - a[3]).abs());
                theta_moves_in_dwell |= y[1] != a[1];
            }
        }
        Control::Continue
    })
    .unwrap();
    let ev = d.events();
    let impacts = ev.iter().filter(|e| e.kind == EventKind::Arrive).count();
    let releases = ev.iter().filter(|e| e.kind == EventKind::Release).count();
    println!(
        "closed loop: {} events {:?}",
        ev.len(),
        ev.iter().map(|e| (e.t, e.kind)).collect::<Vec<_>>()
    );
    assert!(impacts >= 1 && releases >= 1, "{ev:?}");
    assert_eq!((ev[0].kind, ev[0].stop), (EventKind::Arrive, Stop::Lower));
    // At each release the drive is zero: beta_c = -+beta_l.
    for e in ev.iter().filter(|e| e.kind == EventKind::Release) {
        let bc = sys.beta_command(e.t, &e.state);
        assert!((bc.abs() - 0.1).abs() < 1e-12, "drive at release {bc}");
    }
    // Up to rounding of the dense output (a few ulps of beta_l) just after the release.
    assert!(worst_excess <= 1e-15, "stop exceeded by {worst_excess:e}");
    assert_eq!(dwell_beta_spread, 0.0);
    assert!(theta_moves_in_dwell);
    let y = d.state();
    assert!(
        y[1].abs() < 1e-3 && y[2].abs() < 1e-2,
        "not recovered: {y:?}"
    );
    assert_eq!(d.mode(), Mode::Free);
}

#[test]
fn fourier_coefficients_are_converged_in_the_tolerance() {
    // Self-convergence for impacting orbits (no closed form in this module): tightening rtol from
    // 1e-12 to 1e-14 changes the fundamentals and the third harmonic of gamma by far less than 1e-10.
    let mut fine = SteadyStateSettings::default();
    fine.hybrid.ode.tolerances.rtol = 1e-14;
    fine.hybrid.ode.tolerances.atol = 1e-16;
    fine.periodic_tol = 1e-13;
    let mut worst: f64 = 0.0;
    for &(xi, om, sigma) in &[(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)] {
        let a = steady(xi, om, sigma, PI / 4.0);
        let b = engine_steady_state(xi, om, sigma, PI / 4.0, [0.0, 0.0], &fine).unwrap();
        let d = [
            a.delta_fundamental.amplitude - b.delta_fundamental.amplitude,
            wrap(a.delta_fundamental.phase - b.delta_fundamental.phase),
            a.gamma_fundamental.amplitude - b.gamma_fundamental.amplitude,
            wrap(a.gamma_fundamental.phase - b.gamma_fundamental.phase),
            a.gamma_harmonics[1].amplitude - b.gamma_harmonics[1].amplitude,
        ]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
        worst = worst.max(d);
        assert!(d < 1e-10, "xi {xi} Om {om} sigma {sigma}: change {d:e}");
    }
    println!("Fourier self-convergence: worst change {worst:e}");
}
