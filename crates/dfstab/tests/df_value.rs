//! The one describing-function value ([`dfstab::labels::DfPoint`]): its derived forms, and
//! the table rows that wrap it (engine, static element, loop report) serialize the columns they
//! always had, computed from it.

// The rows are computed by the same methods: exact equality is the claim.
#![allow(clippy::float_cmp)]

use dfstab::describing::describing_function;
use dfstab::describing::EngineDf;
use dfstab::labels::DfPoint;
use dfstab::labels::{BranchKind, BranchLabel};
use dfstab::loop_report::DfSample;
use dfstab::nonlinearity::Nonlinearity;
use dfstab::statics::StaticNonlinearity;
use num_complex::Complex64;

fn point(n: Complex64) -> DfPoint {
    DfPoint {
        n,
        branch: BranchLabel::of(BranchKind::Linear),
        attracting: true,
    }
}

#[test]
fn derived_forms_of_a_lagging_value() {
    let p = point(Complex64::from_polar(2.0, (-30.0f64).to_radians()));
    assert!((p.n_mag() - 2.0).abs() < 1e-15);
    assert!((p.n_phase_deg() + 30.0).abs() < 1e-12);
    assert!((p.inv_mag().unwrap() - 0.5).abs() < 1e-15);
    assert!((p.inv_phase_deg().unwrap() - 30.0).abs() < 1e-12);
    // -1/N = 0.5 e^{j 210 deg}: figure 5's 180 - psi
    let c = p.critical().unwrap();
    assert!((c - Complex64::from_polar(0.5, 210f64.to_radians())).norm() < 1e-15);
    assert!((p.critical_phase_deg() - 210.0).abs() < 1e-12);
    let mut a = c.arg().to_degrees();
    if a < 0.0 {
        a += 360.0;
    }
    assert!((a - p.critical_phase_deg()).abs() < 1e-12);
}

#[test]
fn a_zero_value_has_no_inverse() {
    let p = point(Complex64::new(0.0, 0.0));
    assert_eq!(p.inv_mag(), None);
    assert_eq!(p.inv_phase_deg(), None);
    assert_eq!(p.critical(), None);
    let s = DfSample {
        sigma: 0.5,
        amplitude: 0.5,
        w: 1.0,
        value: p,
    };
    assert_eq!(s.critical(), None);
    let j = serde_json::to_value(s).unwrap();
    assert!(
        j["inv_mag"].is_null() && j["inv_phase_deg"].is_null(),
        "{j}"
    );
    // a dead zone below its breakpoint: N = 0, no -1/N, no NaN in the row
    let dz = StaticNonlinearity::DeadZone {
        slope: 1.0,
        half_width: 1.0,
    };
    let rows = dz.sweep(&[0.5, 2.0]).unwrap();
    let j = serde_json::to_value(rows).unwrap();
    assert!(j[0]["inv_mag"].is_null());
    assert!(j[1]["inv_mag"].as_f64().unwrap() > 1.0);
    assert_eq!(
        j[1]["n_mag"].as_f64().unwrap(),
        dz.df_point(2.0).unwrap().n_mag()
    );
}

#[test]
fn the_loop_sample_phase_is_on_the_lagging_sheet() {
    for psi in [-170.0f64, -90.0, -30.0, 0.0, 45.0, 179.0] {
        let s = DfSample {
            sigma: 1.0,
            amplitude: 1.0,
            w: 1.0,
            value: point(Complex64::from_polar(1.5, psi.to_radians())),
        };
        let (m, ph) = s.critical().unwrap();
        assert!((m - 1.0 / 1.5).abs() < 1e-15);
        assert!(ph <= 0.0 && ph > -360.0, "{psi}: {ph}");
        let back = Complex64::from_polar(m, ph.to_radians());
        assert!((back - s.value.critical().unwrap()).norm() < 1e-14, "{psi}");
    }
}

#[test]
fn the_engine_row_keeps_its_columns() {
    let d = describing_function(0.4, 1.2, 2.0, 90.0).unwrap();
    let j = serde_json::to_value(&d).unwrap();
    let keys: Vec<&str> = j.as_object().unwrap().keys().map(String::as_str).collect();
    let mut want = vec![
        "xi",
        "omega_ratio",
        "sigma",
        "beta_limit_deg",
        "mode",
        "branch",
        "attracting",
        "paper_branch",
        "n_mag",
        "n_phase_deg",
        "inv_mag",
        "inv_phase_deg",
    ];
    let mut got = keys.clone();
    got.sort_unstable();
    want.sort_unstable();
    assert_eq!(got, want);
    assert_eq!(j["branch"], "dwell");
    assert_eq!(j["n_mag"].as_f64().unwrap(), d.value.n_mag());
    assert!((j["inv_mag"].as_f64().unwrap() * d.value.n_mag() - 1.0).abs() < 1e-15);
    assert!((j["inv_phase_deg"].as_f64().unwrap() - (180.0 - d.value.n_phase_deg())).abs() < 1e-12);
}

#[test]
fn harmonic_balance_gets_the_tables_value() {
    // EngineDf hands harmonic balance the closed form's N (through |N| and degrees: one ulp)
    let e = EngineDf::new(0.4, 2.0, 90.0).unwrap();
    for (om, sg) in [(1.2, 2.0), (0.7, 0.76), (0.9, 0.3)] {
        let d = describing_function(0.4, om, sg, 90.0).unwrap();
        let b = e.branches(sg, om * 2.0).unwrap();
        assert_eq!(b[0].branch, d.value.branch);
        assert_eq!(b[0].attracting, d.value.attracting);
        assert!((b[0].n - d.n()).norm() <= 4.0 * f64::EPSILON * d.value.n_mag());
    }
}
