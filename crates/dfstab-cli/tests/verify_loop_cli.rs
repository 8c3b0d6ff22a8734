//! `dfstab verify --loop` on unstable predictions (issue 10): once listed `not_checked`, an
//! unstable cycle of any loop is now bisected for its basin threshold and its saddle cycle found
//! exactly; the numbers are those of the library's `verify::verify_loop` (tested against the
//! paper's path and closed forms in `crates/dfstab/tests/verify_loop.rs`).

mod common;

use common::dfstab;

fn json(args: &[&str]) -> serde_json::Value {
    let out = dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    serde_json::from_slice(&out.stdout).expect("json")
}

/// `L = 2 (s + 1)^2 / s^3` behind a unit saturation: one unstable cycle at `w = 1`.
const COND: &str = "[linear]\nnum = [1.0, 2.0, 1.0]\nden = [1.0, 0.0, 0.0, 0.0]\ngain = 2.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";

#[test]
fn verify_loop_checks_an_unstable_saturation_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("cond.toml");
    std::fs::write(&f, COND).unwrap();
    let f = f.to_str().unwrap();
    // At the file's gain (without --gain, verify follows the loop's boundary branches).
    let v = json(&["verify", "--loop", f, "--gain", "2", "--format", "json"]);
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{v}");
    let r = &rows[0];
    assert_eq!(r["predicted_stable"], false, "{r}");
    assert_eq!(r["verdict"], "threshold_found", "{r}");
    assert_eq!(r["orbit"]["stability"], "unstable", "{r}");
    assert_eq!(r["stability_agrees"], true, "{r}");
    let pred = r["predicted_amplitude"].as_f64().unwrap();
    let thr = r["threshold_amplitude"].as_f64().unwrap();
    let saddle = r["orbit"]["amplitude"].as_f64().unwrap();
    assert!(
        (r["predicted_w"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{r}"
    );
    assert!((saddle / pred - 1.0 - r["amplitude_error"].as_f64().unwrap()).abs() < 1e-12);
    assert!(thr > 0.25 * pred && thr < 2.0 * pred, "{r}");
    assert_eq!(r["threshold_outcomes"][0], "equilibrium", "{r}");
    // The table names the threshold too.
    let out = dfstab(&["verify", "--loop", f, "--gain", "2"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("threshold_found") && text.contains("threshold_amplitude"),
        "{text}"
    );
}

#[test]
fn paper_flags_and_the_same_loop_file_give_identical_json() {
    // The worked example at a1 = 12 as a vehicle loop file and as the paper's flags: one loop,
    // one code path, so `simulate`, `orbit` and `verify` print the same JSON, key for key. The
    // saddle of the unstable dwell cycle is the one the paper path found (sigma 1.1680, w 0.9483).
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("v.toml");
    std::fs::write(
        &f,
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20\na1 = 12\n[engine]\nxi = 0.4\nwn = 2\nbeta_limit_deg = 90\n",
    )
    .unwrap();
    let f = f.to_str().unwrap();
    let flags = [
        "--a0",
        "20",
        "--wn",
        "2",
        "--xi",
        "0.4",
        "--beta-limit",
        "90",
    ];
    for (command, extra) in [
        ("simulate", vec!["--t-end", "100", "--a1", "12"]),
        // --a1 typed beside the file overrides it, as among the flags.
        ("orbit", vec!["--t-end", "100", "--a1", "35"]),
        ("verify", vec!["--a1", "12"]),
    ] {
        let mut a = vec![command, "--loop", f, "--format", "json"];
        a.extend(extra.iter().copied());
        let mut b = vec![command];
        b.extend(flags);
        b.extend(extra.iter().copied());
        b.extend(["--format", "json"]);
        let (va, vb) = (json(&a), json(&b));
        assert_eq!(va, vb, "{command}: file {va}\nflags {vb}");
    }
    let v = json(&["verify", "--loop", f, "--a1", "12", "--format", "json"]);
    let gen = v["loops"][0]["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["predicted_stable"] == false)
        .expect("unstable row")
        .clone();
    let sg = gen["orbit"]["sigma"].as_f64().unwrap();
    let wg = gen["orbit"]["w"].as_f64().unwrap();
    assert!((sg / 1.167969978796801 - 1.0).abs() < 1e-5, "{sg}");
    assert!((wg / 0.9482712010537346 - 1.0).abs() < 1e-5, "{wg}");
}
