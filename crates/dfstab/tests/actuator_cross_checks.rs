//! Cross-checks of the closed-form engine with stops (`actuator`, `describing`) against the
//! independent event-driven integration (`hybrid::engine_steady_state`), branch by branch.

use std::f64::consts::FRAC_PI_2;

use dfstab::actuator::{all_steady_states, EngineParams, SteadyKind};
use dfstab::describing::{fundamental, Quadrature};
use dfstab::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};

/// Closed form versus integration, branch by branch: every attracting steady state the closed form
/// finds on the grid xi in {0.2, 0.4, 0.7}, Omega in [0.1, 3], sigma in [0.05, 5] (plus the trap
/// points of the reading notes) is the orbit the integrator settles on when started on it, and the
/// fundamental of gamma = sin(beta) agrees to 1e-8 in amplitude and phase (measured: about 1e-12).
#[test]
fn closed_form_matches_integration_branch_by_branch() {
    let settings = SteadyStateSettings::default();
    let mut points = Vec::new();
    for &xi in &[0.2, 0.4, 0.7] {
        for &om in &[0.1, 0.3, 0.5, 0.7, 0.9, 1.0, 1.1, 1.2, 1.5, 2.0, 2.5, 3.0] {
            // (not 0.8 or 0.85: at xi = 0.4, Omega = 1 or 0.5 those are exact grazing, sigma A = 1, where the integrator
            // reports a zero-speed touch of the same waveform)
            for &sg in &[0.05, 0.3, 0.5, 0.87, 0.95, 1.02, 1.3, 2.0, 3.0, 5.0] {
                points.push((xi, om, sg));
            }
        }
    }
    // traps: jump band (both branches), symmetry breaking, a dwell that is not, hit-leave-hit-again
    points.extend([
        (0.4, 1.2, 1.03),
        (0.4, 0.7, 0.7600),
        (0.7, 1.0, 1.5),
        (0.2, 0.3, 1.05),
    ]);
    // light damping: symmetric orbits with two touches per stop, asymmetric two-sided orbits
    for (om, sg) in [
        (0.12, 1.005),
        (0.15, 1.005),
        (0.16, 1.01),
        (0.13, 1.0),
        (0.15, 1.0),
    ] {
        points.push((0.02, om, sg));
    }
    let (mut worst_amp, mut worst_phase, mut compared) = (0.0f64, 0.0f64, 0usize);
    let mut kinds = std::collections::BTreeSet::new();
    for (xi, om, sg) in points {
        let p = EngineParams::new(xi, om, sg).unwrap();
        for st in all_steady_states(&p).unwrap() {
            if !st.attracting() || st.branch.side == Some(dfstab::labels::Stop::Lower) {
                continue;
            }
            let (x0, v0) = st.delta_and_rate(0.0);
            let orbit = engine_steady_state(xi, om, sg, FRAC_PI_2, [x0, v0], &settings)
                .unwrap_or_else(|e| panic!("{xi} {om} {sg} {}: {e}", st.branch));
            let expect_kind = match st.mode {
                SteadyKind::Linear => ResponseKind::NonImpacting,
                SteadyKind::Dwell => ResponseKind::Dwelling,
                _ if st
                    .events
                    .iter()
                    .any(|e| e.kind == dfstab::labels::EventKind::Arrive) =>
                {
                    ResponseKind::Dwelling
                }
                _ => ResponseKind::Touching,
            };
            assert_eq!(orbit.kind, expect_kind, "{xi} {om} {sg} {}", st.branch);
            let f = fundamental(&st, FRAC_PI_2, Quadrature::default());
            let (amp, phase) = (f.norm(), f.arg());
            let g = orbit.gamma_fundamental;
            let da = (g.amplitude - amp).abs();
            let mut dp = (g.phase - phase).abs();
            dp = dp.min(std::f64::consts::TAU - dp);
            assert!(
                da < 1e-8 && dp < 1e-8,
                "{xi} {om} {sg} {}: amplitude {amp} vs {}, phase {phase} vs {}",
                st.branch,
                g.amplitude,
                g.phase
            );
            worst_amp = worst_amp.max(da);
            worst_phase = worst_phase.max(dp);
            compared += 1;
            kinds.insert(format!("{:?}", st.mode));
        }
    }
    eprintln!("compared {compared} branches {kinds:?}: max |d amp| {worst_amp:e}, max |d phase| {worst_phase:e} rad");
    assert!(compared > 300);
    for k in [
        "Linear",
        "Touch",
        "Dwell",
        "OneSided",
        "MultiImpact",
        "Asymmetric",
    ] {
        assert!(kinds.contains(k), "{k} not compared");
    }
}

/// The thin bands found by the closed form, seen by the integrator: both attractors of the sliver
/// just below grazing at Omega = 0.4, and no period-one attractor just above grazing at Omega = 0.8.
#[test]
fn thin_bands_seen_by_integration() {
    let settings = SteadyStateSettings::default();
    let s0 = |om: f64| 1.0 / EngineParams::new(0.4, om, 1.0).unwrap().linear_amplitude();
    let sg = s0(0.4) * (1.0 - 1e-6);
    let p = EngineParams::new(0.4, 0.4, sg).unwrap();
    let att: Vec<_> = all_steady_states(&p)
        .unwrap()
        .into_iter()
        .filter(|s| s.attracting())
        .collect();
    assert_eq!(att.len(), 2);
    for st in &att {
        let (x0, v0) = st.delta_and_rate(0.0);
        let orbit = engine_steady_state(0.4, 0.4, sg, FRAC_PI_2, [x0, v0], &settings).unwrap();
        let f = fundamental(st, FRAC_PI_2, Quadrature::default());
        assert!(
            (orbit.gamma_fundamental.amplitude - f.norm()).abs() < 1e-8,
            "{}",
            st.branch
        );
    }
    let sg = s0(0.8) * (1.0 + 5e-4);
    let p = EngineParams::new(0.4, 0.8, sg).unwrap();
    let all = all_steady_states(&p).unwrap();
    assert!(all.iter().all(|s| !s.attracting()));
    let st = &all[0];
    let (x0, v0) = st.delta_and_rate(0.0);
    let r = engine_steady_state(0.4, 0.8, sg, FRAC_PI_2, [x0, v0], &settings);
    eprintln!(
        "no-attractor point: {:?}",
        r.as_ref()
            .map(|o| (o.kind, o.periodicity_residual, o.monodromy_radius))
            .map_err(|e| e.to_string())
    );
    assert!(r.is_err());
}

#[test]
fn describing_by_integration_matches_closed_form() {
    for (om, sg) in [(1.2, 2.0), (1.2, 1.03), (0.7, 0.76)] {
        let a = dfstab::describing::all_branches(0.4, om, sg, 90.0).unwrap();
        let b = dfstab::describing::by_integration(0.4, om, sg, 90.0, true).unwrap();
        for d in &b {
            let c = a.iter().find(|x| x.value.branch == d.value.branch).unwrap();
            assert!(
                (c.n() - d.n()).norm() < 1e-8,
                "{om} {sg} {}",
                d.value.branch
            );
        }
    }
}

/// The engine with the identity coupling (`u = beta`, `nonlinearity::Coupling::Identity`): its
/// describing function, the fundamental of `beta` itself over `beta0`
/// (`describing::fundamental_of_beta`), against the fundamental of `delta = beta/beta0` of the
/// event-exact integration, every attracting branch of a grid over all kinds of steady state, to
/// 1e-8 in amplitude and phase; on the linear branch it is the engine's transfer function
/// `1/(1 - Omega^2 + 2 j xi Omega)` to rounding, whatever `sigma` and the stop angle.
#[test]
fn identity_coupling_df_matches_integration_branch_by_branch() {
    use dfstab::describing::fundamental_of_beta;
    let settings = SteadyStateSettings::default();
    let mut points = Vec::new();
    for &xi in &[0.2, 0.4, 0.7] {
        for &om in &[0.3, 0.7, 1.0, 1.2, 2.0] {
            for &sg in &[0.3, 0.95, 1.02, 1.3, 2.0, 5.0] {
                points.push((xi, om, sg));
            }
        }
    }
    // traps of the closed-form test: jump band, symmetry breaking (one-sided), light damping
    points.extend([
        (0.4, 1.2, 1.03),
        (0.4, 0.7, 0.7600),
        (0.7, 1.0, 1.5),
        (0.2, 0.3, 1.05),
        (0.02, 0.12, 1.005),
        (0.02, 0.15, 1.005),
        (0.02, 0.16, 1.01),
        (0.02, 0.13, 1.0),
        (0.02, 0.15, 1.0),
    ]);
    let (mut worst, mut compared) = (0.0f64, 0usize);
    let mut kinds = std::collections::BTreeSet::new();
    for (xi, om, sg) in points {
        let p = EngineParams::new(xi, om, sg).unwrap();
        for st in all_steady_states(&p).unwrap() {
            if !st.attracting() || st.branch.side == Some(dfstab::labels::Stop::Lower) {
                continue;
            }
            let n = fundamental_of_beta(&st, FRAC_PI_2, Quadrature::default()) / (sg * FRAC_PI_2);
            if st.mode == SteadyKind::Linear {
                let g = num_complex::Complex64::new(1.0 - om * om, 2.0 * xi * om).inv();
                for bl in [0.1, 0.7, FRAC_PI_2] {
                    let nb = fundamental_of_beta(&st, bl, Quadrature::default()) / (sg * bl);
                    assert!(
                        (nb - g).norm() < 1e-13 * g.norm(),
                        "{xi} {om} {sg}: {nb} vs {g}"
                    );
                }
            }
            let (x0, v0) = st.delta_and_rate(0.0);
            let orbit = engine_steady_state(xi, om, sg, FRAC_PI_2, [x0, v0], &settings)
                .unwrap_or_else(|e| panic!("{xi} {om} {sg} {}: {e}", st.branch));
            let d = orbit.delta_fundamental;
            let da = (d.amplitude - n.norm()).abs();
            let mut dp = (d.phase - n.arg()).abs();
            dp = dp.min(std::f64::consts::TAU - dp);
            assert!(
                da < 1e-8 && dp < 1e-8,
                "{xi} {om} {sg} {}: |N| {} vs {}, arg {} vs {}",
                st.branch,
                n.norm(),
                d.amplitude,
                n.arg(),
                d.phase
            );
            worst = worst.max(da).max(dp);
            compared += 1;
            kinds.insert(format!("{:?}", st.mode));
        }
    }
    eprintln!("identity coupling: compared {compared} branches {kinds:?}: worst {worst:e}");
    assert!(compared > 60);
    for k in ["Linear", "Touch", "Dwell", "MultiImpact", "OneSided"] {
        assert!(kinds.contains(k), "{k} not compared");
    }
}
