//! The vehicle-file parser: any text, then (when accepted) the plant it describes.
//!
//! Invariants: no panic; an accepted vehicle has finite coefficients, a plant without NaN, and its
//! own template reads back to the same vehicle.
#![no_main]

use dfstab::vehicle::Vehicle;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(v) = Vehicle::from_toml_str(text) else {
        return;
    };
    let values = v.values();
    assert!(
        values.iter().all(|x| x.is_finite()),
        "accepted vehicle with non-finite coefficients: {values:?}"
    );
    if let Ok(tf) = v.plant() {
        for c in tf.num.coeffs().iter().chain(tf.den.coeffs()) {
            assert!(!c.is_nan(), "plant with a NaN coefficient: {tf:?}");
        }
    }
    let back = Vehicle::from_toml_str(&v.to_toml_template())
        .expect("the template of an accepted vehicle must read back");
    assert_eq!(
        back.values(),
        values,
        "template round trip changed the vehicle"
    );
});
