//! Issue 22's edges on the command line: a spurious describing-function cycle without a threshold
//! (item 3), a badly scaled realisation (item 4). The numbers are the library's, tested against
//! independent references in `crates/dfstab/tests/verify_loop.rs` and `time_edges.rs`.

mod common;

use common::dfstab;

fn json(args: &[&str]) -> serde_json::Value {
    let out = dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    serde_json::from_slice(&out.stdout).expect("json")
}

/// Issue 22 item 3: backlash (half-gap 1) around `5/(s(s+1))`. The smaller harmonic-balance
/// cycle (A = 1.0557) has no periodic orbit; `verify` reported `threshold_found` at
/// 0.99999999764, just the gap. Now its row says `no_exact_orbit`, with the reason and no
/// threshold, in JSON and in the table.
#[test]
fn verify_names_a_spurious_backlash_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("backlash.toml");
    std::fs::write(
        &f,
        "[linear]\nnum = [5.0]\nden = [1.0, 1.0, 0.0]\n[nonlinearity]\nkind = \"backlash\"\nlimit = 1.0\n",
    )
    .unwrap();
    let f = f.to_str().unwrap();
    let v = json(&["verify", "--loop", f, "--gain", "1", "--format", "json"]);
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2, "{v}");
    let r = &rows[0];
    assert_eq!(r["verdict"], "no_exact_orbit", "{r}");
    assert!(r["threshold_amplitude"].is_null(), "{r}");
    assert!(r["orbit"].is_null(), "{r}");
    assert!(
        r["orbit_note"].as_str().unwrap().contains("dead band"),
        "{r}"
    );
    assert_eq!(rows[1]["verdict"], "confirmed", "{}", rows[1]);
    let out = dfstab(&["verify", "--loop", f, "--gain", "1"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("no_exact_orbit"));
}

/// Issue 22 item 4: a relay around python-control's `pade(1, 13)` times `1/(s+1)` (denominator
/// coefficients up to 9.7e16). `simulate` "diverged" at t = 1.5e-17 from the default start,
/// `orbit` failed, and `orbit --near-cycle` said "grazing ... n^T f = -9.99e-1". Now both find the
/// stable orbit of period 2.979113280 (Tsypkin's, `time_edges.rs`).
#[test]
fn orbit_works_on_a_high_order_pade_relay_loop() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("pade13.toml");
    std::fs::write(&f, PADE13).unwrap();
    let f = f.to_str().unwrap();
    let s = json(&["simulate", "--loop", f, "--format", "json"]);
    assert_eq!(
        s["loops"][0]["runs"][0]["result"]["outcome"], "limit_cycle",
        "{s}"
    );
    for extra in [&[][..], &["--near-cycle", "0.562925:2.02876"][..]] {
        let mut args = vec!["orbit", "--loop", f, "--format", "json"];
        args.extend_from_slice(extra);
        let v = json(&args);
        let o = &v["loops"][0]["orbits"][0];
        assert_eq!(o["stability"], "stable", "{v}");
        let period = o["period"].as_f64().unwrap();
        assert!((period / 2.979113280154 - 1.0).abs() < 1e-9, "{v}");
    }
}

/// python-control 0.10: `ct.pade(1.0, 13)` times `1/(s+1)`, as printed by Python.
const PADE13: &str = "[linear]
num = [-1.0, 182.0, -16380.0, 960960.0000000002, -40840800.00000001, 1323241920.0000002, -33522128640.00001, 670442572800.0002, -10559470521600.004, 129060195264000.06, -1187353796428800.5, 7771770303897605.0, -3.2382376266240024e+16, 6.476475253248005e+16]
den = [1.0, 183.0, 16562.0, 977340.0000000002, 41801760.00000001, 1364082720.0000002, 34845370560.000015, 703964701440.0002, 11229913094400.004, 139619665785600.06, 1316413991692800.5, 8959124100326406.0, 4.015414657013763e+16, 9.714712879872006e+16, 6.476475253248005e+16]
[nonlinearity]
kind = \"relay\"
level = 1.0
";

/// Issue 22 item 1: a relay with hysteresis (level 1, half-width 0.5) around `2/s`. `orbit` failed
/// with "the flow is tangent to the section e' = 0" and `verify` had no rows; the motion is a
/// triangle wave of peak 0.5, fundamental `8h/pi^2 = 4/pi^2`, `w = pi k M/(2h) = 2 pi`.
#[test]
fn orbit_and_verify_on_a_relay_with_hysteresis_around_an_integrator() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("hyst.toml");
    std::fs::write(
        &f,
        "[linear]\nnum = [2.0]\nden = [1.0, 0.0]\n[nonlinearity]\nkind = \"relay-hysteresis\"\nlevel = 1.0\nlimit = 0.5\n",
    )
    .unwrap();
    let f = f.to_str().unwrap();
    let pi = std::f64::consts::PI;
    let v = json(&["orbit", "--loop", f, "--format", "json"]);
    let o = &v["loops"][0]["orbits"][0];
    assert_eq!(o["stability"], "stable", "{v}");
    assert!((o["amplitude"].as_f64().unwrap() / (4.0 / (pi * pi)) - 1.0).abs() < 1e-9);
    assert!((o["w"].as_f64().unwrap() / (2.0 * pi) - 1.0).abs() < 1e-9);
    let v = json(&["verify", "--loop", f, "--gain", "1", "--format", "json"]);
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 1, "{v}");
    assert_eq!(rows[0]["verdict"], "mismatch", "{v}");
    assert!((rows[0]["orbit"]["w"].as_f64().unwrap() / (2.0 * pi) - 1.0).abs() < 1e-9);
}

/// Issue 22 item 6, re-checked: `orbit --continue` over a range crossing a flip (the worked
/// example at beta_l = 90 deg, a1 = 12; flip at a1 = 11.970, period-two branch `returns` 2). The
/// period-one rows once lacked `returns`: the table's columns shifted (`a1` showed sigma) and
/// `--format csv` failed with "found record with 11 fields, but the previous record has 12". Every
/// CSV record has the header's fields, both branch kinds are there, and in the table the gain
/// sits under `gain` on every row.
#[test]
fn orbit_continue_rows_across_a_flip_have_the_same_fields() {
    let args = ["orbit", "--continue", "11.5:12.5", "--a1", "12"];
    let out = dfstab(&[&args[..], &["--format", "csv"]].concat());
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ret, gain) = (col("returns"), col("gain"));
    let mut seen = std::collections::BTreeSet::new();
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), header.len(), "{l}");
        seen.insert(f[ret].to_string());
        let g: f64 = f[gain].parse().unwrap();
        assert!((11.5..=12.5).contains(&g), "{l}");
    }
    assert!(seen.contains("1") && seen.contains("2"), "{seen:?}");
    let out = dfstab(&args);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let mut rows = text.lines().skip_while(|l| !l.starts_with("loop"));
    let head: Vec<&str> = rows.next().unwrap().split_whitespace().collect();
    assert_eq!(&head[..4], &["loop", "branch", "returns", "gain"], "{text}");
    let mut n = 0;
    for l in rows.skip(1).take_while(|l| !l.trim().is_empty()) {
        let t: Vec<&str> = l.split_whitespace().collect();
        assert!(t[2] == "1" || t[2] == "2", "{l}");
        let g: f64 = t[3].parse().unwrap();
        assert!((11.5..=12.5).contains(&g), "{l}");
        n += 1;
    }
    assert!(n > 100, "{text}");
}
