//! Loop files: both templates build, a vehicle without modes is the paper's loop exactly, and bad
//! files are refused with the key and line (issue 10).

#![allow(clippy::float_cmp)] // values read from a file are compared exactly

use dfstab::feedback::Loop;
use dfstab::loopfile::{parse, LoopSpec, Overrides, TEMPLATE_GENERAL, TEMPLATE_VEHICLE};
use dfstab::nonlinearity::Element;
use dfstab::statics::StaticNonlinearity;
use dfstab::vehicle::Vehicle;

#[test]
fn both_templates_build() {
    let g = parse(TEMPLATE_GENERAL).unwrap().build().unwrap();
    assert_eq!(g.gain.name, "k");
    assert_eq!(
        g.element.single(),
        Some(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0
            }
        })
    );
    // L = 10/(s^3 + 3 s^2 + 2 s): at s = j, 10/(-j - 3 + 2 j) = 10/(-3 + j).
    let l = g.l_jw(1.0);
    let want = num_complex::Complex64::new(10.0, 0.0) / num_complex::Complex64::new(-3.0, 1.0);
    assert!((l - want).norm() < 1e-14, "{l} vs {want}");
    let v = parse(TEMPLATE_VEHICLE).unwrap().build().unwrap();
    assert_eq!(v.gain.name, "a1");
    assert_eq!(v.gain.value, 12.0);
    assert_eq!(v.a0, Some(20.0));
    assert_eq!(v.plant.as_ref().unwrap().bending.len(), 1);
}

#[test]
fn a_vehicle_without_modes_is_the_papers_loop() {
    let text = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20\na1 = 35\n[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 45\n";
    let l = parse(text).unwrap().build().unwrap();
    let mut want = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, 45.0).unwrap();
    want.plant = l.plant.clone();
    assert_eq!(l, want);
    // Overrides replace the file's values.
    let o = Overrides {
        a1: Some(12.0),
        beta_limit_deg: Some(90.0),
        ..Default::default()
    };
    let l2 = parse(text)
        .unwrap()
        .with_overrides(&o)
        .unwrap()
        .build()
        .unwrap();
    assert_eq!(l2.gain.value, 12.0);
    assert!(
        matches!(l2.element.single(), Some(Element::Engine { beta_limit_deg, .. }) if beta_limit_deg == 90.0)
    );
    // ... and are refused for a general loop.
    let err = parse(TEMPLATE_GENERAL)
        .unwrap()
        .with_overrides(&o)
        .unwrap_err()
        .to_string();
    assert!(err.contains("a1") && err.contains("vehicle loop"), "{err}");
}

#[test]
fn the_state_space_form_equals_its_transfer_function() {
    // x1' = x2, x2' = -2 x1 - 3 x2 + u, y = 10 x1: 10/(s^2 + 3 s + 2).
    let ss = "[linear]\na = [[0.0, 1.0], [-2.0, -3.0]]\nb = [0.0, 1.0]\nc = [10.0, 0.0]\n[nonlinearity]\nkind = \"relay\"\n";
    let tf = "[linear]\nnum = [10.0]\nden = [1.0, 3.0, 2.0]\n[nonlinearity]\nkind = \"relay\"\n";
    let (a, b) = (
        parse(ss).unwrap().build().unwrap(),
        parse(tf).unwrap().build().unwrap(),
    );
    for w in [0.1, 1.0, 7.0] {
        assert!(
            (a.l_jw(w) - b.l_jw(w)).norm() < 1e-12 * b.l_jw(w).norm(),
            "w = {w}"
        );
    }
}

/// Each bad file gives one line naming `needle` (and the line where the file shows the problem).
#[test]
fn bad_loop_files_name_the_key_and_line() {
    let g = "[linear]\nnum = [10.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";
    let cases: Vec<(String, &str)> = vec![
        (
            g.replace("limit = 1.0", "limt = 1.0"),
            "line 6: unknown key `limt`",
        ),
        (g.replace("limit = 1.0\n", ""), "missing key `limit`"),
        (
            g.replace("limit = 1.0", "limit = \"one\""),
            "line 6: `limit` must be a number",
        ),
        (
            g.replace("limit = 1.0", "limit = nan"),
            "line 6: `limit` = NaN must be a finite number",
        ),
        (g.replace("limit = 1.0", "limit = -1.0"), "breakpoint"),
        (
            g.replace("num = [10.0]", "num = [1.0, 0.0, 0.0, 0.0, 0.0]"),
            "line 2: improper transfer function",
        ),
        (
            g.replace("den = [1.0, 3.0, 2.0, 0.0]", "den = [0.0]"),
            "line 3: `den` is the zero polynomial",
        ),
        (
            g.replace("den = [1.0, 3.0, 2.0, 0.0]", "den = []"),
            "line 3: `den` is empty",
        ),
        (
            g.replace("den = [1.0, 3.0, 2.0, 0.0]", "den = [1.0, inf]"),
            "line 3: `den` has the non-finite entry inf",
        ),
        (
            g.replace("\"saturation\"", "\"saturator\""),
            "line 5: unknown nonlinearity kind `saturator`",
        ),
        (
            g.replace("[nonlinearity]", "[nonlinearityy]"),
            "unknown key `nonlinearityy`",
        ),
        (
            g.replace("num = [10.0]", "num = 10.0"),
            "line 2: `num` must be an array of numbers",
        ),
        (
            g.replace("num = [10.0]\n", ""),
            "[linear] needs both `num` and `den`",
        ),
        ("[linear\nnum = [1]".to_string(), "line 1"),
        (String::new(), "no loop"),
        ("\u{0}\u{1}binary".to_string(), "loop file line 1"),
        (
            format!("{g}[engine]\nxi = 0.4\n"),
            "belong to a vehicle loop",
        ),
        (
            TEMPLATE_VEHICLE.replace("a1 = 12.0", "a1 = 12.0\na2 = 1.0"),
            "unknown key `a2` in [autopilot]",
        ),
        (TEMPLATE_VEHICLE.replace("wn = 3.0 ", "wn = -3.0 "), "wn"),
        (
            TEMPLATE_VEHICLE.replace("xi = 0.4 ", ""),
            "missing key `xi` in [engine]",
        ),
        (
            TEMPLATE_VEHICLE.replace("frequency = 8.0 ", "frequency = \"8\" "),
            "frequency",
        ),
        (
            TEMPLATE_VEHICLE.replace("preset = \"max-q\"", "preset = \"min-q\""),
            "unknown preset",
        ),
        (
            TEMPLATE_VEHICLE.replace("damping = 0.01", "dampin = 0.01"),
            "dampin",
        ),
    ];
    for (text, needle) in &cases {
        let err = parse(text).and_then(|s| s.build().map(|_| ()).map(|_| s));
        let msg = match err {
            Ok(_) => panic!("accepted: {text}"),
            Err(e) => e.to_string(),
        };
        assert_eq!(msg.lines().count(), 1, "not one line: {msg}");
        assert!(
            msg.contains(needle),
            "`{msg}` does not contain `{needle}`\n{text}"
        );
    }
}

#[test]
fn a_vehicle_spec_is_built_with_its_modes() {
    let LoopSpec::Vehicle { plant, .. } = parse(TEMPLATE_VEHICLE).unwrap() else {
        panic!("not a vehicle spec")
    };
    assert_eq!(plant.bending[0].frequency, 8.0);
    assert_eq!(plant.bending[0].slope_attitude, 0.1);
    assert_eq!(plant.bending[0].slope_rate, 0.1);
}

/// Issue 22 item 9: the engine's `wn <= 50` rad/s, `a0 > 0` and `a1 > 0` held only on the command
/// line; a loop file with `wn = 1e6` returned a cycle and `a0 = -20` or `a1 = 0` in a vehicle loop
/// file got answers. The library refuses them at every entry point, naming the key and its line.
#[test]
fn the_same_limits_at_every_entry_point() {
    let refused = |text: &str, needle: &str| {
        let e = parse(text).unwrap_err().to_string();
        assert!(e.contains(needle), "`{e}` does not name `{needle}`");
    };
    let vl = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\n";
    assert!(parse(vl).is_ok());
    refused(
        &vl.replace("a0 = 20.0", "a0 = -20.0"),
        "a0 (loop file line 4)",
    );
    refused(&vl.replace("a1 = 12.0", "a1 = 0"), "a1 (loop file line 5)");
    // The element's own range (the linear analyses' wn <= 1e6 rad/s) at the key's line ...
    refused(&vl.replace("wn = 2.0", "wn = 2e6"), "wn (loop file line 8)");
    let general = "[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\n[nonlinearity]\nkind = \"engine\"\nxi = 0.4\nwn = 2e6\n";
    refused(general, "wn (loop file line 7)");
    assert!(parse(&general.replace("2e6", "1000")).is_ok());
    // The constructors: Loop::lester (the paper's flags and Python) and the engine element.
    let v = Vehicle::max_q();
    for (a0, a1, wn, name) in [
        (0.0, 12.0, 2.0, "a0"),
        (-20.0, 12.0, 2.0, "a0"),
        (2e12, 12.0, 2.0, "a0"),
        (20.0, 0.0, 2.0, "a1"),
        (20.0, -1.0, 2.0, "a1"),
        (20.0, 12.0, 2e6, "wn"),
    ] {
        let e = Loop::lester(&v, a0, a1, 0.4, wn, 90.0).unwrap_err();
        assert!(
            matches!(&e, dfstab::Error::InvalidParameter { name: n, .. } if n == name),
            "{e}"
        );
    }
    // ... and the describing function's wn <= 50 rad/s for every analysis built on it, while the
    // linear analyses keep the element's range (a real actuator's wn is often above 50 rad/s).
    let fast = Loop::lester(&v, 20.0, 12.0, 0.4, 1000.0, 90.0).unwrap();
    assert!(fast.stable_gains().is_ok());
    let e = fast.describing(false).unwrap_err();
    assert!(
        matches!(&e, dfstab::Error::InvalidParameter { name, .. } if name == "wn")
            && e.to_string().contains("(0, 50]"),
        "{e}"
    );
    assert!(Element::engine(0.4, 50.000001, 90.0).is_ok());
    // An undamped engine is a model the linear loop takes; harmonic balance needs 0 < xi < 1.
    let undamped = Loop::lester(&v, 20.0, 12.0, 0.0, 2.0, 90.0).unwrap();
    assert!(undamped.stable_gains().is_ok());
    let e = undamped.describing(false).unwrap_err();
    assert!(
        matches!(&e, dfstab::Error::InvalidParameter { name, .. } if name == "xi"),
        "{e}"
    );
    assert!(
        Element::engine(-1e-9, 2.0, 90.0).is_err() && Element::engine(10.0, 2.0, 90.0).is_err()
    );
    assert!(Element::engine(0.4, 1e6, 90.0).is_ok());
    assert!(Element::engine(0.4, 1.000001e6, 90.0).is_err());
    // The overrides go through the same checks.
    let spec = parse(vl).unwrap();
    let o = Overrides {
        wn: Some(2e6),
        ..Default::default()
    };
    assert!(spec.with_overrides(&o).unwrap().build().is_err());
    assert!(parse(vl).unwrap().check_gain(-1.0).is_err());
}

/// Issue 22 item 16: a negative saturation `limit` was reported under the library's name
/// `breakpoint` at the line of `kind`; a vehicle file with 401 bending modes was refused as
/// "`num` = inf" at an unrelated line. Now: `limit` at its own line, and the order of the loop at
/// the first `[[vehicle.bending]]`.
#[test]
fn element_keys_and_the_loop_order_are_refused_by_their_own_names() {
    let sat = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nlimit = -1.0\n";
    let e = parse(sat).unwrap_err().to_string();
    assert!(e.contains("`limit (loop file line 6)` = -1"), "{e}");
    for (kind, extra) in [
        ("dead-zone", ""),
        ("backlash", ""),
        ("relay-hysteresis", ""),
    ] {
        let t = sat.replace("saturation", kind) + extra;
        let e = parse(&t).unwrap_err().to_string();
        assert!(e.contains("limit (loop file line 6)"), "{kind}: {e}");
    }
    let mode = "[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n";
    let v = |n: usize| {
        format!(
            "[vehicle]\npreset = \"max-q\"\n{}[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\n",
            mode.repeat(n)
        )
    };
    // 3 rigid states + 2 per mode: 28 modes are order 59, 29 modes order 61.
    assert!(parse(&v(28)).is_ok());
    let e = parse(&v(29)).unwrap_err().to_string();
    assert!(
        e.contains("bending (loop file line 3)") && e.contains("order 61"),
        "{e}"
    );
    let e = parse(&v(401)).unwrap_err().to_string();
    assert!(
        e.contains("bending (loop file line 3)") && !e.contains("inf"),
        "{e}"
    );
}
