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
    let v = json(&["verify", "--loop", f, "--format", "json"]);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{v}");
    let r = &rows[0];
    assert_eq!(r["predicted_stability"], "unstable", "{r}");
    assert_eq!(r["verdict"], "threshold_found", "{r}");
    assert_eq!(r["orbit_stability"], "unstable", "{r}");
    assert_eq!(r["stability_agrees"], true, "{r}");
    let pred = r["predicted_amplitude"].as_f64().unwrap();
    let thr = r["threshold_amplitude"].as_f64().unwrap();
    let saddle = r["orbit_amplitude"].as_f64().unwrap();
    assert!(
        (r["predicted_w"].as_f64().unwrap() - 1.0).abs() < 1e-9,
        "{r}"
    );
    assert!((saddle / pred - 1.0 - r["amplitude_error"].as_f64().unwrap()).abs() < 1e-12);
    assert!(thr > 0.25 * pred && thr < 2.0 * pred, "{r}");
    assert!(
        r["outcome"].as_str().unwrap().starts_with("equilibrium/"),
        "{r}"
    );
    // The table names the threshold too.
    let out = dfstab(&["verify", "--loop", f]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("threshold_found") && text.contains("threshold_amplitude"),
        "{text}"
    );
}

#[test]
fn verify_loop_on_a_vehicle_loop_matches_the_paper_path() {
    // The worked example at a1 = 12 as a vehicle loop file: the saddle of the unstable dwell
    // cycle is the one `dfstab verify` finds on the paper's loop (sigma 1.1680, w 0.9483).
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("v.toml");
    std::fs::write(
        &f,
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20\na1 = 12\n[engine]\nxi = 0.4\nwn = 2\nbeta_limit_deg = 90\n",
    )
    .unwrap();
    let f = f.to_str().unwrap();
    let v = json(&["verify", "--loop", f, "--format", "json"]);
    let old = json(&[
        "verify", "--a0", "20", "--wn", "2", "--xi", "0.4", "--a1", "12", "--format", "json",
    ]);
    let gen = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["predicted_stability"] == "unstable")
        .expect("unstable row")
        .clone();
    let bl = 90f64.to_radians();
    let old_rows = old
        .as_array()
        .or_else(|| old["rows"].as_array())
        .expect("rows");
    let o = old_rows
        .iter()
        .find(|r| r["predicted"]["stable"] == false)
        .expect("unstable row of the paper path");
    let so = o["orbit"]["sigma"].as_f64().unwrap();
    let wo = o["orbit"]["w"].as_f64().unwrap();
    let sg = gen["orbit_amplitude"].as_f64().unwrap() / bl;
    let wg = gen["orbit_w"].as_f64().unwrap();
    assert!((sg / so - 1.0).abs() < 1e-5, "{sg} {so}");
    assert!((wg / wo - 1.0).abs() < 1e-5, "{wg} {wo}");
    let tg = gen["threshold_amplitude"].as_f64().unwrap() / bl;
    let to = o["threshold_sigma"].as_f64().unwrap();
    assert!((tg / to - 1.0).abs() < 1e-6, "{tg} {to}");
}
