//! `dfstab orbit` and `verify` on a ring and a chain (issue 24 item 3): the orbit's one schema
//! (the JSON keys of a loop of one element, `amplitudes` with every element's), the library's
//! orbit to the bit, and `verify --gain` checking a chain's cycles with their exact orbits.

mod common;

use std::collections::BTreeSet;

use serde_json::Value;

const RING: &str = "[ring]\ngain = 10.0\n[[block]]\nkind = \"saturation\"\nlimit = 1.0\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 1.0]\n[[block]]\nkind = \"saturation\"\nlimit = 0.5\n[[block]]\nkind = \"linear\"\nnum = [1.0]\nden = [1.0, 2.0, 0.0]\n";

const PLAIN: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 10.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";

const CHAIN: &str = "[linear]\nnum = [1.0]\nden = [1.0, 1.0, 0.0]\ngain = 2.0\n[[nonlinearity]]\nkind = \"rate-limit\"\nrate = 0.5\n[[nonlinearity]]\nkind = \"saturation\"\nlimit = 1.0\n";

fn write(dir: &std::path::Path, name: &str, body: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p.to_str().unwrap().to_string()
}

fn json(args: &[&str]) -> Value {
    let out = common::dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    serde_json::from_slice(&out.stdout).unwrap()
}

fn orbit_keys(v: &Value) -> BTreeSet<String> {
    v["loops"][0]["orbits"][0]
        .as_object()
        .unwrap()
        .keys()
        .cloned()
        .collect()
}

#[test]
fn a_rings_orbit_in_the_one_schema() {
    let dir = tempfile::tempdir().unwrap();
    let ring = write(dir.path(), "ring.toml", RING);
    let plain = write(dir.path(), "plain.toml", PLAIN);
    let r = json(&["orbit", "--loop", &ring, "--format", "json"]);
    let p = json(&["orbit", "--loop", &plain, "--format", "json"]);
    assert_eq!(orbit_keys(&r), orbit_keys(&p));
    let o = &r["loops"][0]["orbits"][0];
    assert_eq!(o["stability"], "stable");
    assert!((o["amplitude"].as_f64().unwrap() - 1.623660).abs() < 1e-5);
    assert!((o["w"].as_f64().unwrap() - 1.433353).abs() < 1e-5);
    let amps = o["amplitudes"].as_array().unwrap();
    assert_eq!(amps.len(), 2);
    // The first element's input is e: the same fundamental to rounding.
    let (a, b) = (o["amplitude"].as_f64().unwrap(), amps[0].as_f64().unwrap());
    assert!((a - b).abs() < 1e-9 * a);
    // One element: `amplitudes` is `[amplitude]`.
    let q = &p["loops"][0]["orbits"][0];
    assert_eq!(q["amplitudes"].as_array().unwrap().len(), 1);
    assert_eq!(q["amplitudes"][0], q["amplitude"]);
    // The CSV has the column.
    let out = common::dfstab(&["orbit", "--loop", &ring, "--format", "csv"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text
        .lines()
        .next()
        .unwrap()
        .split(',')
        .any(|c| c == "amplitudes"));
}

#[test]
fn verify_checks_a_chains_cycles_with_exact_orbits() {
    let dir = tempfile::tempdir().unwrap();
    let chain = write(dir.path(), "chain.toml", CHAIN);
    let v = json(&[
        "verify", "--loop", &chain, "--gain", "2", "--format", "json",
    ]);
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0]["verdict"], "threshold_found");
    assert_eq!(rows[0]["orbit"]["stability"], "unstable");
    assert_eq!(rows[1]["orbit"]["stability"], "stable");
    assert!((rows[1]["orbit"]["amplitude"].as_f64().unwrap() - 4.707521).abs() < 1e-5);
    // `orbit --continue` continues the chain's stable orbit from a run (--x0 above the
    // threshold) down in the gain to its fold with the saddle (measured: k = 1.77441,
    // A = 2.36675, w = 0.61935), below which the loop has no oscillation.
    let c = json(&[
        "orbit",
        "--loop",
        &chain,
        "--continue",
        "1.5:2.5",
        "--x0=-2.5,0",
        "--format",
        "json",
    ]);
    let c = &c["loops"][0]["continuation"];
    assert_eq!(c["branches"].as_array().unwrap().len(), 2);
    let fold = c["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["kind"] == "fold")
        .expect("a fold");
    let k = fold["gain"].as_f64().unwrap();
    assert!((k - 1.77441).abs() < 1e-4, "{fold}");
    // Every point has both elements' input amplitudes (the first is the orbit's own), and a
    // point's are those of the orbit found directly at its gain (`orbit --gain`, the same
    // element_amplitudes on an orbit converged independently).
    let branches = c["branches"].as_array().unwrap();
    for b in branches {
        for p in b["points"].as_array().unwrap() {
            let a: Vec<f64> = p["amplitudes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let amp = p["amplitude"].as_f64().unwrap();
            assert_eq!(a.len(), 2, "{p}");
            assert!((a[0] - amp).abs() < 1e-9 * amp, "{a:?} vs {amp}");
            assert!(a[1] > 0.0 && a[1] < a[0], "{a:?}");
        }
    }
    let last = branches[0]["points"].as_array().unwrap().last().unwrap();
    let g = last["gain"].as_f64().unwrap();
    let o = json(&[
        "orbit",
        "--loop",
        &chain,
        "--gain",
        &g.to_string(),
        "--x0=-2.5,0",
        "--format",
        "json",
    ]);
    let want = &o["loops"][0]["orbits"][0]["amplitudes"];
    for i in 0..2 {
        let (x, y) = (
            last["amplitudes"][i].as_f64().unwrap(),
            want[i].as_f64().unwrap(),
        );
        assert!(
            (x - y).abs() < 1e-7 * y,
            "gain {g}: element {i}: {x} vs {y}"
        );
    }
}

#[test]
fn a_chains_continuation_starts_from_its_df_cycles_and_saddles() {
    // The rate limit 0.5 then saturation 1 before 2/(s (s + 1)) at gain 2: harmonic balance's
    // unstable cycle (A 1.60995, w 0.78812) leads Newton to the saddle at the basin's edge
    // (A = 1.463144, w = 0.820256, multiplier 2.50; tests/chain_orbit.rs), and so does `verify`'s
    // saddle: `--from df` and `--from saddle` both continue it.
    let dir = tempfile::tempdir().unwrap();
    let chain = write(dir.path(), "chain.toml", CHAIN);
    for from in ["df", "saddle"] {
        let c = json(&[
            "orbit",
            "--loop",
            &chain,
            "--gain",
            "2",
            "--continue",
            "1.95:2.05",
            "--from",
            from,
            "--format",
            "json",
        ]);
        let branches = c["loops"][0]["continuation"]["branches"]
            .as_array()
            .unwrap()
            .clone();
        let saddle = branches
            .iter()
            .map(|b| &b["start"])
            .find(|s| (s["amplitude"].as_f64().unwrap() - 1.463144).abs() < 1e-5)
            .unwrap_or_else(|| panic!("--from {from}: no saddle start in {branches:?}"));
        assert_eq!(saddle["stability"], "unstable", "--from {from}");
        assert!((saddle["w"].as_f64().unwrap() - 0.820256).abs() < 1e-5);
        assert!((saddle["spectral_radius"].as_f64().unwrap() - 2.5023).abs() < 1e-3);
        assert_eq!(saddle["amplitudes"].as_array().unwrap().len(), 2);
    }
}
