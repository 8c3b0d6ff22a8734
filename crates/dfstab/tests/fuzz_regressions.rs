//! Inputs found by the fuzz targets in `fuzz/` (see `fuzz/README.md`), kept as regression tests.
//! Each test names the target that found it and what failed.

use dfstab::describing::describing_function;

/// Target `numerics` (engine describing function): at `sigma = f64::MAX` the command amplitude
/// `beta0 = sigma beta_l` overflowed to infinity, the quadrature took `sin(inf)`, and
/// `describing_function` returned `Ok` with `n_mag = NaN`. It is now refused with a typed error; just
/// below the overflow the value is still answered (`|N| ~ 1.06/sigma`, the dwell's square wave).
#[test]
fn engine_df_at_largest_sigma_is_refused_not_nan() {
    let (xi, om, bl) = (0.3915976340397256, 1.0, 58.81994764293077);
    let err = describing_function(xi, om, f64::MAX, bl).unwrap_err();
    assert!(err.to_string().contains("sigma"), "{err}");
    let df = describing_function(xi, om, 1e308, bl).unwrap();
    assert!(df.n_mag.is_finite() && df.n_phase_deg.is_finite());
    assert!((df.n_mag * 1e308 - 1.0610864).abs() < 1e-6, "{}", df.n_mag);
}
