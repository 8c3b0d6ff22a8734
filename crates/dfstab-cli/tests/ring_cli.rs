//! `dfstab limit-cycles` and `boundaries` on a ring of blocks (issue 24 item 2): the command's one schema (the
//! same JSON keys and CSV columns as a loop of one element, docs/output.md), every element's
//! amplitude, and the same numbers as the library's ring harmonic balance.

mod common;

use std::collections::BTreeSet;

use serde_json::Value;

const RING: &str = "[ring]\ngain = 10.0\n[[block]]\nkind = \"saturation\"\nlimit = 1.0\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n[[block]]\nkind = \"saturation\"\nlimit = 0.5\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 2.0, 0.0]\n";

const PLAIN: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 10.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";

fn write(name: &str, body: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dfstab-ring-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn run(args: &[&str]) -> String {
    let out = common::dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

fn keys(v: &Value, out: &mut BTreeSet<String>, path: &str) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                if path.ends_with(".loop") {
                    continue;
                }
                let p = format!("{path}.{k}");
                out.insert(p.clone());
                keys(x, out, &p);
            }
        }
        Value::Array(a) => a.iter().for_each(|x| keys(x, out, &format!("{path}[]"))),
        _ => {}
    }
}

#[test]
fn limit_cycles_of_a_ring_in_the_one_schema() {
    let ring = write("ring.toml", RING);
    let plain = write("plain.toml", PLAIN);
    let ring = ring.to_str().unwrap();
    let plain = plain.to_str().unwrap();
    let j: Value =
        serde_json::from_str(&run(&["limit-cycles", "--loop", ring, "--format", "json"])).unwrap();
    let p: Value =
        serde_json::from_str(&run(&["limit-cycles", "--loop", plain, "--format", "json"])).unwrap();
    let (mut kr, mut kp) = (BTreeSet::new(), BTreeSet::new());
    keys(&j, &mut kr, "");
    keys(&p, &mut kp, "");
    assert_eq!(
        kr, kp,
        "a ring's JSON has the keys of a loop of one element"
    );
    let c = &j["loops"][0]["cases"][0]["limit_cycles"][0];
    // Against the library's ring harmonic balance, bit for bit.
    let l = dfstab::loopfile::parse(RING).unwrap().build().unwrap();
    let lib = l.ring_case().unwrap();
    let r = &lib.cycles[0];
    assert_eq!(c["w"].as_f64().unwrap().to_bits(), r.cycle.w.to_bits());
    assert_eq!(
        c["amplitude"].as_f64().unwrap().to_bits(),
        r.cycle.sigma.to_bits()
    );
    let amps: Vec<f64> = c["amplitudes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(amps, r.amplitudes);
    assert_eq!(c["stability"], "stable");
    // The loop of one element reports its one amplitude.
    let pc = &p["loops"][0]["cases"][0]["limit_cycles"][0];
    assert_eq!(pc["amplitudes"].as_array().unwrap().len(), 1);
    assert_eq!(pc["amplitudes"][0], pc["amplitude"]);
    // CSV: the same header.
    let hr = run(&["limit-cycles", "--loop", ring, "--format", "csv"]);
    let hp = run(&["limit-cycles", "--loop", plain, "--format", "csv"]);
    assert_eq!(hr.lines().next(), hp.lines().next());
    assert!(
        hr.lines()
            .nth(1)
            .unwrap()
            .contains(&format!("{};{}", amps[0], amps[1])),
        "{hr}"
    );
}

#[test]
fn boundaries_of_a_ring_in_the_one_schema() {
    let ring = write("ring-b.toml", RING);
    let plain = write("plain-b.toml", PLAIN);
    let args = |f: &str| {
        vec![
            "boundaries".to_string(),
            "--loop".into(),
            f.into(),
            "--a1-max".into(),
            "30".into(),
            "--format".into(),
            "json".into(),
        ]
    };
    let go = |f: &std::path::Path| -> Value {
        let a = args(f.to_str().unwrap());
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        serde_json::from_str(&run(&a)).unwrap()
    };
    let (j, p) = (go(&ring), go(&plain));
    let (mut kr, mut kp) = (BTreeSet::new(), BTreeSet::new());
    keys(&j, &mut kr, "");
    keys(&p, &mut kp, "");
    assert_eq!(
        kr, kp,
        "a ring's boundaries have the keys of a loop of one element"
    );
    // Against the library's continuation of the ring, point for point, with the ring's rule.
    let l = dfstab::loopfile::parse(RING).unwrap().build().unwrap();
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: 30.0,
        ..Default::default()
    };
    let b = l.ring_boundaries(&opts).unwrap();
    let (branches, crossings) = (b.branches, b.linear_crossings);
    let lp = &j["loops"][0];
    assert_eq!(
        lp["linear_crossings"].as_array().unwrap().len(),
        crossings.len()
    );
    // A ring's places are closed forms: no unsettled node, in the JSON as in the library.
    assert_eq!(lp["unsettled"], 0);
    assert_eq!(b.unsettled, 0);
    let pts: Vec<&Value> = lp["branches"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|b| b["points"].as_array().unwrap())
        .collect();
    let lib: Vec<_> = branches.iter().flat_map(|b| &b.points).collect();
    assert_eq!(pts.len(), lib.len());
    assert!(lib.len() > 10);
    for (c, r) in pts.iter().zip(&lib) {
        assert_eq!(c["gain"].as_f64().unwrap().to_bits(), r.a1.to_bits());
        assert_eq!(
            c["amplitude"].as_f64().unwrap().to_bits(),
            r.sigma.to_bits()
        );
        assert_eq!(c["w"].as_f64().unwrap().to_bits(), r.w.to_bits());
        // The two-saturation ring's cycle is stable all along (tests/ring.rs), but where both
        // saturations are in their linear range (the linear crossing): neutral there.
        let want = if r.sigma <= 1.0 && r.sigma / 3f64.sqrt() <= 0.5 {
            "indeterminate"
        } else {
            "stable"
        };
        assert_eq!(
            c["stability"], want,
            "at gain {}, amplitude {}",
            r.a1, r.sigma
        );
    }
}

/// The JSON of `cmd --loop FILE --format json` with `extra` arguments.
fn json_of(cmd: &str, f: &std::path::Path, extra: &[&str]) -> Value {
    let mut a = vec![cmd, "--loop", f.to_str().unwrap()];
    a.extend(extra);
    a.extend(["--format", "json"]);
    serde_json::from_str(&run(&a)).unwrap()
}

#[test]
fn simulate_of_a_ring_in_the_one_schema() {
    let ring = write("ring-t.toml", RING);
    let plain = write("plain-t.toml", PLAIN);
    let extra = ["--t-end", "200"];
    let (j, p) = (
        json_of("simulate", &ring, &extra),
        json_of("simulate", &plain, &extra),
    );
    let (mut kr, mut kp) = (BTreeSet::new(), BTreeSet::new());
    keys(&j, &mut kr, "");
    keys(&p, &mut kp, "");
    assert_eq!(kr, kp, "a ring's run has the keys of a loop of one element");
    // The run settles on the ring's cycle, near harmonic balance (tests/ring_time.rs: the
    // describing function's error there is about 2 %).
    let r = &j["loops"][0]["runs"][0]["result"];
    assert_eq!(r["outcome"], "limit_cycle", "{r}");
    let a = r["amplitude"].as_f64().unwrap();
    assert!((a / 1.6597483 - 1.0).abs() < 0.05, "{a}");
    // The CSV history names every stage's mode.
    let hist = ring.with_extension("csv");
    run(&[
        "simulate",
        "--loop",
        ring.to_str().unwrap(),
        "--t-end",
        "20",
        "--csv",
        hist.to_str().unwrap(),
    ]);
    let csv = std::fs::read_to_string(&hist).unwrap();
    assert!(csv.contains(" > "), "{}", &csv[..csv.len().min(400)]);
}

/// `unsettled` (the table's nodes without a periodic steady state, docs/output.md) on every
/// loop's `limit-cycles` cases: a ring's and one element's 0 (closed forms), a chain's the
/// library's `ChainCase::unsettled`; the same value in the JSON, the CSV and the table column.
#[test]
fn limit_cycles_report_unsettled_nodes_for_every_loop() {
    const CHAIN: &str = "[linear]\nnum = [2.0]\nden = [1.0, 1.0, 0.0]\ngain = 1.0\n[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 0.5\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n";
    let chain_lib = {
        let tf = dfstab::tf::Tf::new(
            dfstab::poly::Poly::new(vec![2.0]),
            dfstab::poly::Poly::new(vec![0.0, 1.0, 1.0]),
        )
        .unwrap();
        let ch = dfstab::nonlinearity::Chain::new(vec![
            dfstab::nonlinearity::Stage::Element(dfstab::nonlinearity::Element::RateLimit {
                rate: 0.5,
            }),
            dfstab::nonlinearity::Stage::Element(dfstab::nonlinearity::Element::Static {
                element: dfstab::statics::StaticNonlinearity::Saturation {
                    slope: 1.0,
                    breakpoint: 1.0,
                },
            }),
        ])
        .unwrap();
        dfstab::feedback::Loop::siso(&tf, ch, "k", 1.0)
            .unwrap()
            .chain_case()
            .unwrap()
            .unsettled
    };
    for (name, body, want) in [
        ("ring-u.toml", RING, 0),
        ("plain-u.toml", PLAIN, 0),
        ("chain-u.toml", CHAIN, chain_lib),
    ] {
        let f = write(name, body);
        let f = f.to_str().unwrap();
        let j: Value =
            serde_json::from_str(&run(&["limit-cycles", "--loop", f, "--format", "json"])).unwrap();
        let case = &j["loops"][0]["cases"][0];
        assert_eq!(
            case["unsettled"].as_u64(),
            Some(want as u64),
            "{name}: {case}"
        );
        let csv = run(&["limit-cycles", "--loop", f, "--format", "csv"]);
        let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = head.iter().position(|h| *h == "unsettled").expect("column");
        assert_eq!(head[col - 1], "verdict", "{head:?}");
        let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row[col], want.to_string(), "{name}: {csv}");
        let table = run(&["limit-cycles", "--loop", f]);
        assert!(table.contains("unsettled"), "{table}");
    }
}
