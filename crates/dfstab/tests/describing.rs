//! Tests of the describing function of engine-with-stops plus `sin(beta)` (eqs. (9), (16), (17)).

use std::f64::consts::PI;

use dfstab::actuator::{all_steady_states, steady_state, EngineParams, SteadyKind};
use dfstab::describing::{
    all_branches, bessel_j1, branch_map, describing_function, fundamental, harmonics, of_state,
    Quadrature,
};
use dfstab::Error;
use num_complex::Complex64;

#[test]
fn small_sigma_tends_to_engine_transfer_function() {
    for &xi in &[0.2, 0.4, 0.7] {
        for &om in &[0.1, 0.5, 1.0, 1.2, 3.0] {
            let d = describing_function(xi, om, 1e-5, 90.0).unwrap();
            let g = Complex64::new(1.0, 0.0) / Complex64::new(1.0 - om * om, 2.0 * xi * om);
            assert!((d.n() - g).norm() < 1e-8 * g.norm(), "{xi} {om}");
        }
    }
}

#[test]
fn bessel_series_matches_integral_form() {
    // J1(c) = (1/pi) int_0^pi cos(x - c sin x) dx, trapezoid (periodic integrand: spectral)
    for &c in &[0.1, 0.7, 1.2, PI / 2.0] {
        let n = 64;
        let s: f64 = (0..n)
            .map(|k| {
                let x = 2.0 * PI * k as f64 / n as f64;
                (x - c * x.sin()).cos()
            })
            .sum::<f64>()
            / n as f64;
        assert!((bessel_j1(c) - s).abs() < 1e-15);
    }
}

#[test]
fn linear_fundamental_matches_quadrature() {
    // the exact Bessel form against Gauss-Legendre over the linear waveform (harmonics())
    let p = EngineParams::new(0.4, 0.5, 0.3).unwrap();
    let st = steady_state(&p).unwrap();
    assert_eq!(st.mode, SteadyKind::Linear);
    let f = fundamental(&st, 1.0, Quadrature::default());
    let h = harmonics(&st, 1.0f64.to_degrees(), 7).unwrap();
    assert!((f.norm() - h.amplitudes[0]).abs() < 1e-13);
    assert!(h.mean.abs() < 1e-14 && h.largest_even.1 < 1e-13);
}

#[test]
fn quadrature_error_below_1e10_by_refinement() {
    let mut worst: f64 = 0.0;
    for &xi in &[0.2, 0.4, 0.7] {
        for i in 0..15 {
            let om = 0.1 + 2.9 * i as f64 / 14.0;
            for j in 0..10 {
                let sg = 0.05 + 4.95 * j as f64 / 9.0;
                let p = EngineParams::new(xi, om, sg).unwrap();
                for st in all_steady_states(&p).unwrap() {
                    let q = Quadrature::default();
                    let a = fundamental(&st, PI / 2.0, q);
                    let b = fundamental(&st, PI / 2.0, q.refined().refined());
                    worst = worst.max((a - b).norm());
                }
            }
        }
    }
    assert!(worst < 1e-10, "quadrature error {worst:e}");
}

#[test]
fn n_depends_on_beta_limit_not_only_sigma() {
    let a = describing_function(0.4, 1.2, 2.0, 90.0).unwrap();
    let b = describing_function(0.4, 1.2, 2.0, 45.0).unwrap();
    assert!((a.value.n_mag() - b.value.n_mag()).abs() > 1e-2);
    // tiny beta_l: sin(beta) ~ beta, so N is the engine-with-stops describing function of delta:
    // the dwell phase is the same (to O(beta_l^2))
    let c = describing_function(0.4, 1.2, 2.0, 1e-3).unwrap();
    let d = describing_function(0.4, 1.2, 2.0, 2e-3).unwrap();
    assert!((c.n() - d.n()).norm() < 1e-9);
    assert_eq!(a.mode, SteadyKind::Dwell);
}

#[test]
fn inverse_form_and_serde_fields() {
    let d = describing_function(0.4, 1.2, 2.0, 90.0).unwrap();
    assert!((d.inv_mag() * d.value.n_mag() - 1.0).abs() < 1e-15);
    assert!((d.inv_phase_deg() - (180.0 - d.value.n_phase_deg())).abs() < 1e-12);
    assert!(d.value.n_phase_deg() < 0.0, "the engine lags");
    let v = serde_json::to_value(&d).unwrap();
    for key in [
        "xi",
        "omega_ratio",
        "sigma",
        "beta_limit_deg",
        "mode",
        "attracting",
        "n_mag",
        "n_phase_deg",
        "inv_mag",
        "inv_phase_deg",
    ] {
        assert!(v.get(key).is_some(), "{key}");
    }
    assert_eq!(v["mode"], "dwell");
}

#[test]
fn thin_jump_at_the_onset_of_touching_below_resonance() {
    // Regression/finding: even at Omega = 0.4 (xi = 0.4), far below the visible jump band, the
    // touching orbit is not born from the linear one. Near grazing a plastic impact makes the
    // contact map's derivative ~ 1/(arrival velocity), so the grazing orbit is a saddle; the
    // attracting touch orbit appears by a saddle-node at sigma A ~ 1 - 1e-4 and N jumps by ~1e-3 at
    // sigma A = 1.
    let p = EngineParams::new(0.4, 0.4, 1.0).unwrap();
    let s0 = 1.0 / p.linear_amplitude();
    let below = describing_function(0.4, 0.4, s0 * (1.0 - 1e-9), 90.0).unwrap();
    let above = describing_function(0.4, 0.4, s0 * (1.0 + 1e-9), 90.0).unwrap();
    assert_eq!(below.mode, SteadyKind::Linear);
    assert_eq!(above.mode, SteadyKind::Touch);
    let jump = (below.n() - above.n()).norm();
    assert!(jump > 5e-4 && jump < 2e-3, "{jump}");
    let inside = all_branches(0.4, 0.4, s0 * (1.0 - 1e-6), 90.0).unwrap();
    assert_eq!(inside.iter().filter(|d| d.value.attracting).count(), 2);
    let outside = all_branches(0.4, 0.4, s0 * (1.0 - 1e-3), 90.0).unwrap();
    assert_eq!(outside.len(), 1);
}

#[test]
fn jump_between_coexisting_branches() {
    // xi = 0.4, Omega = 1.2: both the linear and an impacting response attract; N differs
    let b = all_branches(0.4, 1.2, 1.05, 90.0).unwrap();
    let att: Vec<_> = b.iter().filter(|d| d.value.attracting).collect();
    assert_eq!(att.len(), 2);
    let jump = (att[0].n() - att[1].n()).norm();
    assert!(jump > 0.1, "jump {jump}");
    // the default is the paper's (linear) branch
    let d = describing_function(0.4, 1.2, 1.05, 90.0).unwrap();
    assert_eq!(d.mode, SteadyKind::Linear);
    assert!(d.paper_branch);
}

#[test]
fn harmonics_even_terms_only_for_one_sided_orbits() {
    let p = EngineParams::new(
        0.4,
        0.7,
        1.005 / EngineParams::new(0.4, 0.7, 1.0).unwrap().linear_amplitude(),
    )
    .unwrap();
    let all = all_steady_states(&p).unwrap();
    let one = all.iter().find(|s| s.mode == SteadyKind::OneSided).unwrap();
    let sym = all.iter().find(|s| s.mode == SteadyKind::Touch).unwrap();
    let h1 = harmonics(one, 90.0, 9).unwrap();
    let hs = harmonics(sym, 90.0, 9).unwrap();
    assert!(h1.mean.abs() > 1e-3 && h1.largest_even.1 > 1e-3);
    assert!(hs.mean.abs() < 1e-12 && hs.largest_even.1 < 1e-12);
    assert!(hs.largest_higher.0 % 2 == 1 && hs.largest_higher.1 > 1e-4);
    // the fundamental agrees with the describing function's
    let d = of_state(one, 90.0).unwrap();
    let beta0 = p.sigma * PI / 2.0;
    assert!((h1.amplitudes[0] / beta0 - d.value.n_mag()).abs() < 1e-12);
    // symmetry breaking changes N only slightly (about 1e-3)
    let ds = of_state(sym, 90.0).unwrap();
    assert!((d.value.n_mag() - ds.value.n_mag()).abs() < 5e-3);
}

#[test]
fn branch_map_finds_the_bands() {
    let oms = [0.7, 1.2];
    let sigmas: Vec<f64> = (0..9).map(|i| 0.745 + 0.04 * i as f64).collect();
    let m = branch_map(0.4, 90.0, &oms, &sigmas).unwrap();
    assert!(m
        .bands
        .iter()
        .any(|b| b.kind == "coexistence" && (b.omega_ratio - 1.2).abs() < 1e-15));
    let sb = m
        .points
        .iter()
        .find(|p| (p.omega_ratio - 0.7).abs() < 1e-15 && (p.sigma - 0.745).abs() < 1e-12);
    assert!(sb.is_some());
}

#[test]
fn bad_input_names_the_parameter() {
    let name = |r: dfstab::Result<dfstab::describing::DescribingFunction>| match r {
        Err(Error::InvalidParameter { name, .. }) => name,
        other => panic!("expected an error, got {other:?}"),
    };
    assert_eq!(name(describing_function(0.4, 1.2, 2.0, 0.0)), "beta-limit");
    assert_eq!(name(describing_function(0.4, 1.2, 2.0, 90.5)), "beta-limit");
    assert_eq!(
        name(describing_function(0.4, 1.2, 2.0, f64::NAN)),
        "beta-limit"
    );
    assert_eq!(name(describing_function(1.4, 1.2, 2.0, 90.0)), "xi");
    assert_eq!(
        name(describing_function(0.4, -1.0, 2.0, 90.0)),
        "omega-ratio"
    );
    assert_eq!(name(describing_function(0.4, 1.2, 0.0, 90.0)), "sigma");
}

#[test]
fn figure5_lines_have_the_jump() {
    // constant sigma = 1.02 across resonance (xi = 0.4): the default is linear at Omega = 1.2 and
    // the coexisting impacting branch is listed as another attractor
    let f =
        dfstab::describing::figure5(0.4, 90.0, &[1.02], &[0.8, 1.2], &[1.2], &[0.5, 2.0]).unwrap();
    let line = &f.constant_sigma[0];
    assert_eq!(line.points.len(), 2);
    assert_eq!(line.points[1].mode, SteadyKind::Linear);
    assert!(line
        .other_attracting
        .iter()
        .any(|d| d.mode == SteadyKind::Touch));
    assert_eq!(f.constant_omega[0].points[1].mode, SteadyKind::Dwell);
}
