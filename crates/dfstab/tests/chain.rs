//! Chains of elements at one place of the loop (issue 24 item 1): a chain of one is its element
//! (same loop, same results, bit for bit), a longer chain's linear analysis closes the loop through
//! the product of its stages' linearisations (checked against Routh's closed form), vehicle loops'
//! actuator limits build the chain `command saturation > rate limit > engine`, and the analyses
//! that do not take a longer chain yet refuse it by name (simulations take it: tests/chain_time.rs).

// Exact comparisons are intended: the limits are the file's degrees converted by `to_radians`.
#![allow(clippy::float_cmp)]

use dfstab::loopfile::parse;
use dfstab::nonlinearity::{Chain, Element, Stage};
use dfstab::statics::StaticNonlinearity;

const LINEAR: &str = "[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ngain = 1.2\n";

#[test]
fn a_chain_of_one_entry_is_the_element_bit_for_bit() {
    let one = parse(&format!(
        "{LINEAR}[nonlinearity]\nkind = \"saturation\"\nlimit = 0.5\n"
    ))
    .unwrap()
    .build()
    .unwrap();
    let chain = parse(&format!(
        "{LINEAR}[[nonlinearity]]\nkind = \"saturation\"\nlimit = 0.5\n"
    ))
    .unwrap()
    .build()
    .unwrap();
    assert_eq!(one, chain);
    assert!(chain.element.single().is_some());
    // The same analyses on the same element: identical outputs, to the bit.
    let bx = one.search_box();
    let a = serde_json::to_string(&one.case(bx, false).unwrap()).unwrap();
    let b = serde_json::to_string(&chain.case(bx, false).unwrap()).unwrap();
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&one.stable_gains().unwrap()).unwrap(),
        serde_json::to_string(&chain.stable_gains().unwrap()).unwrap()
    );
    // The element's JSON is what it was before chains existed.
    assert_eq!(
        serde_json::to_string(&chain.element).unwrap(),
        r#"{"kind":"static","element":{"kind":"saturation","slope":1.0,"breakpoint":0.5}}"#
    );
}

#[test]
fn a_chains_linear_stability_is_rouths_closed_form() {
    // rate limit (gain 1) > 1/(0.5 s + 1) > saturation of slope 2, around K/(s (s + 1)):
    // 0.5 s^3 + 1.5 s^2 + s + 2 K = 0 is stable iff 1.5 * 1 > 0.5 * 2 K, K < 1.5, where the
    // roots cross at w = sqrt(1/0.5) = sqrt(2).
    let text = format!(
        "{LINEAR}[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"linear\"\nnum = [1.0]\nden = [0.5, 1.0]\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\nslope = 2.0\n"
    );
    let l = parse(&text).unwrap().build().unwrap();
    assert_eq!(l.element.len(), 3);
    assert_eq!(l.element.kind_name(), "rate-limit > linear > saturation");
    let g = l.stable_gains().unwrap();
    assert_eq!(g.stable.len(), 1, "{g:?}");
    assert!(g.stable[0].lo.abs() < 1e-12, "{g:?}");
    assert!((g.stable[0].hi.unwrap() - 1.5).abs() < 1e-9, "{g:?}");
    assert_eq!(g.crossings.len(), 1, "{g:?}");
    assert!((g.crossings[0].w - 2f64.sqrt()).abs() < 1e-9, "{g:?}");
}

#[test]
fn vehicle_actuator_limits_build_the_chain_in_signal_order() {
    let base = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 12.0\n";
    let plain = parse(&format!("{base}[engine]\nxi = 0.4\nwn = 3.0\n"))
        .unwrap()
        .build()
        .unwrap();
    let limited = parse(&format!(
        "{base}command_limit_deg = 10.0\n[engine]\nxi = 0.4\nwn = 3.0\nrate_limit_deg_s = 30.0\n"
    ))
    .unwrap()
    .build()
    .unwrap();
    let stages = limited.element.stages();
    assert_eq!(stages.len(), 3);
    assert!(matches!(
        stages[0],
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation { slope, breakpoint }
        }) if slope == 1.0 && breakpoint == 10f64.to_radians()
    ));
    assert!(matches!(
        stages[1],
        Stage::Element(Element::RateLimit { rate }) if rate == 30f64.to_radians()
    ));
    assert_eq!(stages[2], Stage::Element(plain.element.single().unwrap()));
    // Both limits have unit small-signal gain: the linear stable gains are the engine's alone
    // (computed here without the engine's frequency scaling, so to rounding, not to the bit).
    let (a, b) = (
        plain.stable_gains().unwrap(),
        limited.stable_gains().unwrap(),
    );
    assert_eq!(a.stable.len(), b.stable.len());
    for (x, y) in a.stable.iter().zip(&b.stable) {
        assert!(
            (x.lo - y.lo).abs() <= 1e-9 * x.lo.abs().max(1.0),
            "{a:?} {b:?}"
        );
        let (xh, yh) = (x.hi.unwrap_or(f64::MAX), y.hi.unwrap_or(f64::MAX));
        assert!((xh - yh).abs() <= 1e-9 * xh.abs().max(1.0), "{a:?} {b:?}");
    }
    // Without limits the vehicle loop is the paper's loop, element for element.
    assert!(plain.element.is_engine());
}

#[test]
fn analyses_that_take_one_element_refuse_a_longer_chain_by_name() {
    let c = Chain::new(vec![
        Stage::Element(Element::RateLimit { rate: 1.0 }),
        Stage::Element(Element::Static {
            element: StaticNonlinearity::Saturation {
                slope: 1.0,
                breakpoint: 1.0,
            },
        }),
    ])
    .unwrap();
    let l = parse(&format!("{LINEAR}[nonlinearity]\nkind = \"sine\"\n"))
        .unwrap()
        .build()
        .unwrap();
    let l = dfstab::feedback::Loop { element: c, ..l };
    // The time domain's simulations, orbits and attractors take the chain (tests/chain_time.rs,
    // tests/attractor_chain.rs); the single-element time domain (`Loop::time_loop`) does not.
    assert!(l.simulation_loop().unwrap().chain.is_some());
    for msg in [
        l.describing(false).unwrap_err().to_string(),
        l.time_loop().unwrap_err().to_string(),
    ] {
        assert!(
            msg.contains("nonlinearity") && msg.contains("rate-limit > saturation"),
            "{msg}"
        );
    }
}

#[test]
fn a_bad_chain_entry_is_named_by_its_index_and_line() {
    let text = format!(
        "{LINEAR}[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 1.0\n[[nonlinearity]]\nkind = \"rate-limit\"\nrate = -2.0\n"
    );
    let msg = parse(&text).unwrap_err().to_string();
    // The second entry's `rate` is on line 10 (the first's on line 7).
    assert!(
        msg.contains("nonlinearity[1].rate") && msg.contains("line 10"),
        "{msg}"
    );
}
