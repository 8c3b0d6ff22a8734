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
    assert!(df.value.n_mag().is_finite() && df.value.n_phase_deg().is_finite());
    assert!(
        (df.value.n_mag() * 1e308 - 1.0610864).abs() < 1e-6,
        "{}",
        df.value.n_mag()
    );
}

/// Target `loop_file`: a state-space loop file with `a = [[0.01e308, 1.0], [-2.0, -3.0]]` never
/// finished parsing. `StateSpace::transfer_function` balances `A` first, and nalgebra's
/// Parlett-Reinsch balancing loops forever once a squared column norm overflows to infinity
/// (`inf >= 2 inf`). Entries above `lti::MAX_ENTRY` (1e150) are now refused with a typed error that
/// names the matrix; 1e150 itself still parses.
#[test]
fn loop_file_with_huge_state_matrix_entry_is_refused_not_hung() {
    let file = |a11: &str| {
        format!(
            "[linear]\na = [[{a11}, 1.0], [-2.0, -3.0]]\nb = [0.1, 1.0]\nc = [10.0, 0.0]\nd = 0.0\n\
             [nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n"
        )
    };
    let err = dfstab::loopfile::parse(&file("0.01e308")).unwrap_err();
    assert!(err.to_string().contains('a'), "{err}");
    assert!(dfstab::loopfile::parse(&file("1e200")).is_err());
    let ok = dfstab::loopfile::parse(&file("1e150")).unwrap();
    ok.build().unwrap();
}

/// Target `vehicle_file`: a vehicle named `"\u0085-q"` (a C1 control character, accepted by the
/// TOML parser) wrote a template with Rust's debug escape `"\u{85}-q"`, which is not TOML, so
/// `Vehicle::to_toml_template` did not read back ("invalid unicode 4-digit hex code"). The name is
/// now written as a TOML string.
#[test]
fn vehicle_template_with_control_character_in_name_reads_back() {
    use dfstab::vehicle::Vehicle;
    let text = "name = \"\u{85}-q\"\nnormal_damping = -7.954e-2\nnormal_attitude = 1.03e36\n\
                normal_attitude_rate = -6.92\ncontrol_force = 42.7\npitch_normal_rate = -2.64e-6\n\
                pitch_stiffness = -5.1992\npitch_damping = 55e-2\ncontrol_moment = 7.29e-2\n";
    let v = Vehicle::from_toml_str(text).unwrap();
    let back = Vehicle::from_toml_str(&v.to_toml_template()).unwrap();
    assert_eq!(back, v);
    for name in ["max-q", "a \"quoted\" \\ name", "tab\there", "\u{7f}\u{1b}"] {
        let v = Vehicle {
            name: name.into(),
            ..Vehicle::max_q()
        };
        assert_eq!(Vehicle::from_toml_str(&v.to_toml_template()).unwrap(), v);
    }
}

/// Target `numerics` (harmonic balance, timeout): an engine with `xi = 2.2e-308` (the smallest normal
/// number) on every branch of a coarse 8 x 8 table took 9 s (31 s at 16 x 16): the free motion between
/// contacts hardly decays and the touch-only searches multiply. The full enumeration is now refused
/// below `actuator::MIN_ENUMERATION_XI` with a typed error naming `xi`; the default branch is still
/// answered, and for the same loop.
#[test]
fn undamped_engine_on_every_branch_is_refused_not_slow() {
    use dfstab::feedback::Loop;
    use dfstab::nonlinearity::Element;
    use dfstab::poly::Poly;
    use dfstab::tf::Tf;
    let tf = Tf::new(
        Poly::new(vec![-6.406252388005669]),
        Poly::new(vec![
            10.0,
            9.999897321686124,
            8.046603085949691,
            -7.130657661969462,
            1.0,
        ]),
    )
    .unwrap();
    for xi in [f64::MIN_POSITIVE, 1e-6, 0.0099] {
        let el = Element::engine(xi, 7.162838235302558, 88.41912233001067).unwrap();
        let lp = Loop::siso(&tf, el, "k", -88.11587779506013).unwrap();
        let mut bx = lp.search_box();
        bx.n_sigma = 8;
        bx.n_w = 8;
        let err = lp.case(bx, true).unwrap_err();
        assert!(err.to_string().contains("`xi`"), "{err}");
        // the default branch: answered down to actuator::MIN_XI, refused below (next test)
        if xi >= dfstab::actuator::MIN_XI {
            lp.case(bx, false).unwrap();
        } else {
            assert!(lp.case(bx, false).unwrap_err().to_string().contains("`xi`"));
        }
    }
    let p = dfstab::actuator::EngineParams::new(0.01, 1.2, 1.02).unwrap();
    assert!(dfstab::actuator::all_steady_states(&p).is_ok());
}

/// Target `numerics` (`time::sim::simulate`): with a gain of -5e-257 the motion is about 1e-262, the
/// fundamentals' `|e_1|^2` underflows in the complex division, and `output_phase` came out NaN in an
/// `Ok` result. The phase is now the difference of the arguments there.
#[test]
fn subnormal_motion_gives_a_finite_output_phase() {
    use dfstab::feedback::Loop;
    use dfstab::nonlinearity::Element;
    use dfstab::poly::Poly;
    use dfstab::statics::StaticNonlinearity;
    use dfstab::tf::Tf;
    use dfstab::time::sim::{simulate, TimeSimSettings};
    let tf = Tf::new(
        Poly::new(vec![-8.73582463216405, 9.999943235889063]),
        Poly::new(vec![10.0, 2.1272381423337468, 1.0]),
    )
    .unwrap();
    let el = Element::Static {
        element: StaticNonlinearity::Sine,
    };
    let lp = Loop::siso(&tf, el, "k", -5.043357716423337e-257).unwrap();
    let tl = lp.time_loop().unwrap();
    let settings = TimeSimSettings {
        max_steps: 200_000,
        max_events: 20_000,
        ..TimeSimSettings::default()
    };
    let r = simulate(
        &tl,
        &[3.665705976421289e-167, 0.1503385217279054],
        19.936934267156044,
        &settings,
    )
    .unwrap()
    .result;
    for v in [r.amplitude, r.output_amplitude, r.output_phase, r.w, r.bias] {
        assert!(v.is_none_or(f64::is_finite), "{r:?}");
    }
}

/// Target `numerics` (harmonic balance, timeout): `xi = 1.66e-49` with `wn = 20` on the default
/// branch of an 8 x 8 table ran for 145 s (no finish within 100 s for any `xi` up to 1e-15; 3 ms at
/// 1e-10). The engine's closed form now requires `xi >= actuator::MIN_XI` (1e-6) and says so.
#[test]
fn nearly_undamped_engine_is_refused_with_its_range() {
    use dfstab::feedback::Loop;
    use dfstab::nonlinearity::Element;
    use dfstab::poly::Poly;
    use dfstab::tf::Tf;
    let tf = Tf::new(
        Poly::new(vec![10.0]),
        Poly::new(vec![
            4.922791718254516,
            -7.820394350639637,
            -4.833811236273919,
            -9.17194880991521,
            1.0,
        ]),
    )
    .unwrap();
    for (xi, ok) in [
        (1.6602903663720844e-49, false),
        (1e-10, false),
        (1e-6, true),
    ] {
        let el = Element::engine(xi, 20.0, 13.346468192373045).unwrap();
        let lp = Loop::siso(&tf, el, "k", 1.053934536701446e95).unwrap();
        let mut bx = lp.search_box();
        bx.n_sigma = 8;
        bx.n_w = 8;
        match lp.case(bx, false) {
            Ok(_) => assert!(ok, "xi {xi} was answered"),
            Err(e) => {
                assert!(!ok, "xi {xi}: {e}");
                assert!(e.to_string().contains("[1e-6, 1)"), "{e}");
            }
        }
    }
}

/// Target `numerics` (engine describing function): at `sigma = 2.2e-315` and `beta_l = 4.2e-314`
/// degrees the command amplitude `beta0` is subnormal (zero, here) and `N = gamma_1/beta0` came out
/// NaN in an `Ok` result. A subnormal `beta0` and a stop angle below 1e-300 degrees are now refused,
/// naming the parameter; the smallest normal `beta0` is still answered (the linear value `A`).
#[test]
fn subnormal_command_amplitude_is_refused_not_nan() {
    let (xi, om) = (0.44985765159359614, 4.069964905285734);
    let err = describing_function(xi, om, 2.187769517e-315, 4.243959203e-314).unwrap_err();
    assert!(err.to_string().contains("beta-limit"), "{err}");
    let err = describing_function(xi, om, 1e-310, 1.0).unwrap_err();
    assert!(err.to_string().contains("`sigma`"), "{err}");
    let sigma = 2.0 * f64::MIN_POSITIVE / 1f64.to_radians();
    let df = describing_function(xi, om, sigma, 1.0).unwrap();
    let p = dfstab::actuator::EngineParams::new(xi, om, sigma).unwrap();
    assert!(
        (df.value.n_mag() - p.linear_amplitude()).abs() < 1e-12,
        "{}",
        df.value.n_mag()
    );
}

/// Target `loop_file` (near-timeout): a `den` of degree 163 with entries near 1e90 took 2.7 s to read
/// back in a release build. The order of a general loop's `L(s)` is now capped at
/// `loopfile::MAX_ORDER` (60), with an error naming the key and line; order 60 still reads.
#[test]
fn loop_file_of_very_high_order_is_refused_naming_the_key() {
    let file = |order: usize| {
        let den: Vec<String> = (0..=order).map(|i| format!("{}.0", 1 + i % 3)).collect();
        format!(
            "[linear]\nnum = [1.0]\nden = [{}]\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n",
            den.join(", ")
        )
    };
    let err = dfstab::loopfile::parse(&file(dfstab::loopfile::MAX_ORDER + 1)).unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("den") && msg.contains("line 3"), "{msg}");
    dfstab::loopfile::parse(&file(dfstab::loopfile::MAX_ORDER))
        .unwrap()
        .build()
        .unwrap();
}

/// Target `loop_file`: a relay with hysteresis of half-width 1e308 gave the default search box
/// `sigma_max = inf`. The box's amplitude scale is now capped at 1e300, so it stays finite and
/// ordered, and harmonic balance refuses it by the box's range check instead of answering.
#[test]
fn extreme_element_parameters_give_a_finite_search_box() {
    for (hw, usable) in [("1e308", false), ("1e-308", true), ("1.0", true)] {
        let text = format!(
            "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\n\
             kind = \"relay-hysteresis\"\nlevel = 1.0\nlimit = {hw}\n"
        );
        let lp = dfstab::loopfile::parse(&text).unwrap().build().unwrap();
        let bx = lp.search_box();
        assert!(
            bx.sigma_min.is_finite()
                && bx.sigma_max.is_finite()
                && 0.0 < bx.sigma_min
                && bx.sigma_min < bx.sigma_max,
            "{hw}: {bx:?}"
        );
        let case = lp.case(bx, false);
        if usable {
            case.unwrap();
        } else {
            let err = case.unwrap_err().to_string();
            assert!(err.contains("amplitude"), "{hw}: {err}");
        }
    }
}

/// Target `python_args`: an element sent from Python as JSON (`Element(spec)` parses
/// `json.dumps` of a dict with `serde_json`), `{"kind": "rate-limit", "rate":
/// 9.999298789606946e+299}`, did not read back equal from its own JSON: without serde_json's
/// `float_roundtrip` its fast float parser is off by an ulp for some numbers (9.999298789606949e299
/// one way, ...948e299 the other), so a value typed in Python reached the library one bit off. The
/// library's serde_json takes `float_roundtrip`: JSON numbers parse as `str::parse::<f64>` does, and
/// the element reads back to the bit.
#[test]
fn json_numbers_from_python_read_back_to_the_bit() {
    use dfstab::nonlinearity::Element;
    let text = r#"{"kind":"rate-limit","rate":9.999298789606946e+299}"#;
    let el: Element = serde_json::from_str(text).unwrap();
    let want = "9.999298789606946e+299".parse::<f64>().unwrap();
    assert_eq!(el, Element::RateLimit { rate: want });
    let again: Element = serde_json::from_str(&serde_json::to_string(&el).unwrap()).unwrap();
    assert_eq!(again, el);
    // And over many values of every magnitude: shortest round-trip digits parse back exactly.
    let mut x = 1.2345678901234567e-300_f64;
    while x < 1e300 {
        let back: f64 = serde_json::from_str(&serde_json::to_string(&x).unwrap()).unwrap();
        assert_eq!(back.to_bits(), x.to_bits(), "{x:e}");
        x *= 1.0009765625e1;
    }
}
