//! Vehicles from physical data (`dfstab::physical`): the slender-body integrals against closed
//! forms, and a physical description consistent with Appendix B against the paper's coefficients.

use dfstab::physical::{body_integrals, PhysicalData, INCH};
use dfstab::vehicle::Vehicle;
use std::f64::consts::PI;

/// Cylinder of radius `r` from station 0 to `a`, pointed cone from `a` to `a + l`, c.g. at `c`:
/// by parts, `Jk = [(x - c)^k S] - k int (x - c)^(k-1) S dx`, with `S(0) = pi r^2`, `S(end) = 0`.
fn cone_cylinder(r: f64, a: f64, l: f64, c: f64) -> [f64; 3] {
    let s = PI * r * r;
    let j0 = -s;
    let j1 = s * (c - a - l / 3.0);
    let d = a - c;
    let j2 = -s * (d * d + 2.0 * d * l / 3.0 + l * l / 6.0);
    [j0, j1, j2]
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn cone_cylinder_integrals_match_the_closed_form() {
    let mut worst = 0.0f64;
    for &(r, a, l, c) in &[
        (2.0, 60.0, 12.0, 30.0),
        (0.5, 3.0, 1.5, 1.2),
        (3.3, 80.0, 20.0, 45.0),
        (1.0, 10.0, 10.0, 14.0), // c.g. inside the nose cone
    ] {
        let got = body_integrals(&[0.0, a, a + l], &[r, r, 0.0], c).unwrap();
        let want = cone_cylinder(r, a, l, c);
        for k in 0..3 {
            worst = worst.max(rel(got[k], want[k]));
        }
    }
    assert!(worst < 1e-12, "worst relative error {worst:e}");
}

#[test]
fn cone_cylinder_coefficients_match_the_closed_form() {
    let (r, a, l, c) = (2.0, 60.0, 12.0, 30.0);
    let p = PhysicalData {
        name: "cone-cylinder".into(),
        mass: 1.5e5,
        pitch_inertia: 6.0e7,
        velocity: 450.0,
        density: 0.3,
        thrust: 3.0e6,
        drag: 4.0e5,
        control_thrust: 2.0e5,
        cg_station: c,
        gimbal_station: 0.0,
        stations: vec![0.0, a, a + l],
        radii: vec![r, r, 0.0],
        bending: vec![],
    };
    let v = p.vehicle().unwrap();
    let [j0, j1, j2] = cone_cylinder(r, a, l, c);
    let (m, i, vel, rho) = (p.mass, p.pitch_inertia, p.velocity, p.density);
    let want = [
        rho * vel / m * j0,
        ((p.thrust - p.drag) / m - rho * vel * vel / m * j0) / INCH,
        rho * vel / m * j1 / INCH,
        p.control_thrust / m / INCH,
        rho * vel / i * j1 * INCH,
        rho * vel * vel / i * j1,
        rho * vel / i * j2,
        p.control_thrust * c / i,
    ];
    for (k, (g, w)) in v.values().iter().zip(want).enumerate() {
        assert!(rel(*g, w) < 1e-12, "coefficient {k}: {g} vs {w}");
    }
}

/// Half a unit in the last digit the paper prints for each Appendix B coefficient.
const PRINTED_HALF_UNIT: [f64; 8] = [5e-7, 0.5, 5e-3, 5e-2, 5e-10, 5e-5, 5e-6, 5e-5];

#[test]
fn appendix_b_from_physical_data_to_the_printed_digits() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/studies/max-q-physical.toml"
    ))
    .unwrap();
    let v = PhysicalData::from_toml_str(&text)
        .unwrap()
        .vehicle()
        .unwrap();
    let paper = Vehicle::max_q();
    for (k, ((g, w), h)) in v
        .values()
        .iter()
        .zip(paper.values())
        .zip(PRINTED_HALF_UNIT)
        .enumerate()
    {
        assert!(
            (g - w).abs() <= h,
            "{}: {g} rounds away from the paper's {w}",
            dfstab::vehicle::KEYS[k].0
        );
    }
}

#[test]
fn physical_files_name_bad_keys_and_lines() {
    let text = "mass = 1.0\npitch_inertia = 1.0\nvelocity = 1.0\ndensity = 1.0\nthrust = 1.0\n\
                drag = 0.0\ncontrol_thrust = 1.0\ncg_station = 1.0\ngimbal_station = 0.0\n\
                stations = [0.0, 2.0]\nradii = [1.0, 0.0]\nmas = 3.0\n";
    let e = PhysicalData::from_toml_str(text).unwrap_err().to_string();
    assert!(e.contains("line 12") && e.contains("mas"), "{e}");
    let e = PhysicalData::from_toml_str(
        &text
            .replace("mas = 3.0\n", "")
            .replace("mass = 1.0", "mass = -1.0"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("`mass`"), "{e}");
    let e = PhysicalData::from_toml_str(
        &text
            .replace("mas = 3.0\n", "")
            .replace("gimbal_station = 0.0", "gimbal_station = 1.0"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("gimbal_station"), "{e}");
}

#[test]
fn bending_modes_go_along() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/studies/max-q-physical.toml"
    ))
    .unwrap()
        + "\n[[bending]]\nfrequency = 18.0\ndamping = 0.01\ngain = 2.0\nslope = -0.05\n";
    let p = PhysicalData::from_toml_str(&text).unwrap();
    assert_eq!(p.bending.len(), 1);
    assert!((p.bending[0].frequency - 18.0).abs() < 1e-15);
}
