//! `dfstab limit-cycles` on a ring of blocks (issue 24 item 2): the command's one schema (the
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
