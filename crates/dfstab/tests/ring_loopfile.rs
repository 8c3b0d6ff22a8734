//! Ring loop files (`[[block]]` entries, loopfile/ring.rs): the loop they build, and bad input
//! refused in one line naming the entry.

use dfstab::loopfile::parse;

const TWO_SATURATIONS: &str = r#"
[ring]
gain = 10.0
[[block]]
kind = "saturation"
limit = 1.0
[[block]]
kind = "linear"
num = [1.0]
den = [1.0, 1.0]
[[block]]
kind = "saturation"
limit = 0.5
[[block]]
kind = "linear"
num = [1.0]
den = [1.0, 2.0, 0.0]
"#;

#[test]
fn a_ring_file_builds_the_ring() {
    let l = parse(TWO_SATURATIONS).unwrap().build().unwrap();
    let ring = l.ring.as_ref().expect("a ring of two places");
    assert_eq!(ring.n_places(), 2);
    assert_eq!(l.gain.value.to_bits(), 10f64.to_bits());
    assert_eq!(l.element.kind_name(), "saturation > linear > saturation");
    let c = l.ring_case().unwrap();
    assert_eq!(c.cycles.len(), 1);
    assert!((c.cycles[0].cycle.w - 2f64.sqrt()).abs() < 1e-9);
    // The state-space form of a linear block is the same block.
    let ss = TWO_SATURATIONS.replace(
        "num = [1.0]\nden = [1.0, 1.0]",
        "a = [[-1.0]]\nb = [1.0]\nc = [1.0]",
    );
    let l2 = parse(&ss).unwrap().build().unwrap();
    let c2 = l2.ring_case().unwrap();
    assert!((c2.cycles[0].cycle.sigma - c.cycles[0].cycle.sigma).abs() < 1e-9);
}

#[test]
fn a_ring_file_of_one_place_is_the_ordinary_loop_file() {
    let ring = r#"
[ring]
gain = 4.0
[[block]]
kind = "linear"
num = [1.0]
den = [1.0, 1.0]
[[block]]
kind = "saturation"
limit = 0.5
[[block]]
kind = "linear"
num = [2.0]
den = [1.0, 2.0, 0.0]
"#;
    let plain = r#"
[linear]
num = [2.0]
den = [1.0, 3.0, 2.0, 0.0]
gain = 4.0
[nonlinearity]
kind = "saturation"
limit = 0.5
"#;
    let (a, b) = (parse(ring).unwrap(), parse(plain).unwrap());
    assert_eq!(a, b);
    assert_eq!(a.build().unwrap(), b.build().unwrap());
}

fn err(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn bad_rings_are_refused_naming_the_entry() {
    let only_linear = "[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n";
    let m = err(only_linear);
    assert!(m.contains("block") && m.contains("nonlinear block"), "{m}");
    let improper = TWO_SATURATIONS.replace(
        "num = [1.0]\nden = [1.0, 1.0]",
        "num = [1.0, 0.0, 0.0]\nden = [1.0, 1.0]",
    );
    let m = err(&improper);
    assert!(
        m.contains("block[1].num") && m.contains("proper") && m.contains("line 9"),
        "{m}"
    );
    let unknown = TWO_SATURATIONS
        .replace("limit = 0.5", "limit = 0.5\n")
        .replace(
            "kind = \"saturation\"\nlimit = 0.5",
            "kind = \"saturator\"\nlimit = 0.5",
        );
    let m = err(&unknown);
    assert!(
        m.contains("block[2]") && m.contains("saturator") && m.contains("chain"),
        "{m}"
    );
    let m = err(&TWO_SATURATIONS.replace("limit = 0.5", "limit = -0.5"));
    assert!(m.contains("block[2].limit"), "{m}");
    let m = err(&format!(
        "{TWO_SATURATIONS}\n[linear]\nnum = [1.0]\nden = [1.0]\n"
    ));
    assert!(m.contains("[[block]]") && m.contains("only"), "{m}");
    let m = err(&TWO_SATURATIONS.replace("gain = 10.0", "gain = 10.0\ndelay = 0.1"));
    assert!(m.contains("delay") && m.contains("[ring]"), "{m}");
    let m = err("[ring]\ngain = 1.0\n");
    assert!(m.contains("[[block]]"), "{m}");
}

#[test]
fn a_chain_block_sits_at_one_place() {
    let text = TWO_SATURATIONS.replace(
        "[[block]]\nkind = \"saturation\"\nlimit = 1.0",
        "[[block]]\nkind = \"chain\"\n[[block.stage]]\nkind = \"rate-limit\"\nrate = 2.0\n[[block.stage]]\nkind = \"saturation\"\nlimit = 1.0",
    );
    let l = parse(&text).unwrap().build().unwrap();
    assert_eq!(l.ring.as_ref().unwrap().n_places(), 2);
    assert_eq!(
        l.element.kind_name(),
        "rate-limit > saturation > linear > saturation"
    );
    // Harmonic balance takes one element per place so far: refused naming the block.
    let m = l.ring_case().unwrap_err().to_string();
    assert!(m.contains("block[0]") && m.contains("chain"), "{m}");
    let m = err(&text.replace(
        "kind = \"rate-limit\"\nrate = 2.0",
        "kind = \"rate-limit\"\nrate = -2.0",
    ));
    assert!(
        m.contains("block[0].nonlinearity[0].rate") || m.contains("block[0]"),
        "{m}"
    );
}
