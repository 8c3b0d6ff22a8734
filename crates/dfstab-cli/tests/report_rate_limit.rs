//! `dfstab report --loop FILE` of the paper's vehicle with a rate-limited engine (issue 24 item
//! 6, the README's worked example: `a0 = 20`, `wn = 2`, `xi = 0.4`, `beta_l = 90`, 100 deg/s on
//! the command, at `a1 = 25`): the report's rate-limit section read from `results.json`.
//!
//! - Harmonic balance with and without the limit is that of `limit-cycles --loop` on the loop
//!   files with and without `rate_limit_deg_s` at each gain, to 1e-12.
//! - The exact orbits with the limit are the long runs' (chainexact's fixtures: each orbit of
//!   tests/chain_orbit_vehicle.rs agrees with a 900 s run at `rtol = 1e-12` to 1e-6, and these
//!   are its values to seven digits), and their multipliers those of that test.
//! - The errors are the predicted cycle's over the orbit's, minus 1.
//!
//! The report takes about 48 s of CPU (85 s of wall at a load of 10-12 on 2 cores; 65 s of CPU
//! before the chain's table was built once per process, `dfstab::time::chain::balance`'s memo,
//! the files byte for byte the same): the chain's describing function from its exact steady
//! state at every table node, the verify rows' bisections and the chain's boundaries dominate.
//! The harmonic balance to compare with runs `limit-cycles` once per loop file at both gains
//! (one table, not one per gain); the whole test took 52.9 s of CPU, 109 s of wall, at load 11.

mod common;

use common::dfstab;

fn vehicle(a1: f64, rate: bool) -> String {
    format!(
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = {a1:.1}\n[engine]\nxi = 0.4\n\
         wn = 2.0\nbeta_limit_deg = 90.0\n{}",
        if rate {
            "rate_limit_deg_s = 100.0\n"
        } else {
            ""
        }
    )
}

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn close(a: f64, b: f64, tol: f64, what: &str) {
    assert!(
        (a - b).abs() <= tol * a.abs().max(b.abs()),
        "{what}: {a} vs {b}"
    );
}

/// The cycles `(amplitude, w, stability)` of `limit-cycles --loop` of `text` at every gain of
/// `a1` (one run: a chain's describing-function table is built once for all its gains).
fn limit_cycles(
    dir: &std::path::Path,
    name: &str,
    text: &str,
    a1: &str,
) -> Vec<Vec<(f64, f64, String)>> {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    let o = dfstab(&[
        "limit-cycles",
        "--loop",
        f.to_str().unwrap(),
        "--a1",
        a1,
        "--format",
        "json",
    ]);
    assert!(o.status.success(), "{o:?}");
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    v["loops"][0]["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|case| {
            case["limit_cycles"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| {
                    (
                        num(&c["amplitude"]),
                        num(&c["w"]),
                        c["stability"].as_str().unwrap().to_string(),
                    )
                })
                .collect()
        })
        .collect()
}

#[test]
fn the_rate_limited_vehicle_report_compares_describing_function_and_exact_orbits() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("rate.toml");
    std::fs::write(&f, vehicle(25.0, true)).unwrap();
    let out = dir.path().join("report");
    let o = dfstab(&[
        "report",
        "--loop",
        f.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{o:?}");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
    let s = &r["rate_limit"];
    close(num(&s["rate"]), 100f64.to_radians(), 1e-15, "rate");
    assert_eq!(s["without_kind"], "engine");
    assert!(!s["without_limit"].as_array().unwrap().is_empty());
    // The figure and the page's table are there.
    let ids: Vec<&str> = r["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap())
        .collect();
    assert!(ids.contains(&"looprate"), "{ids:?}");
    for ext in ["png", "svg", "csv"] {
        assert!(out.join(format!("looprate.{ext}")).is_file());
    }
    let page = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(page.contains("id=\"rate-limit-table\""));
    // (a1, exact A, exact w, rho) of tests/chain_orbit_vehicle.rs (900 s runs agree to 1e-6).
    let exact = [
        (25.0, 1.249316, 1.684095, 0.838),
        (35.0, 1.700895, 1.634718, 0.672),
    ];
    let points = s["points"].as_array().unwrap();
    assert_eq!(points.len(), exact.len());
    // Harmonic balance with and without the limit at both gains: limit-cycles' own.
    let hb: Vec<_> = [("with_limit", true), ("without_limit", false)]
        .into_iter()
        .map(|(key, rate)| {
            let cases = limit_cycles(
                dir.path(),
                &format!("{key}.toml"),
                &vehicle(25.0, rate),
                "25,35",
            );
            assert_eq!(cases.len(), exact.len(), "{key}");
            (key, cases)
        })
        .collect();
    for (i, (p, (a1, a, w, rho))) in points.iter().zip(exact).enumerate() {
        close(num(&p["gain"]), a1, 1e-12, "gain");
        let o = &p["orbit"];
        close(num(&o["amplitude"]), a, 1e-6, "orbit amplitude");
        close(num(&o["w"]), w, 1e-6, "orbit w");
        close(num(&o["spectral_radius"]), rho, 1e-3, "orbit rho");
        assert_eq!(o["stability"], "stable");
        for (key, cases) in &hb {
            let want = &cases[i];
            let got = p[*key].as_array().unwrap();
            assert_eq!(got.len(), want.len(), "a1 = {a1} {key}");
            for (g, (wa, ww, ws)) in got.iter().zip(want) {
                close(num(&g["amplitude"]), *wa, 1e-12, key);
                close(num(&g["w"]), *ww, 1e-12, key);
                assert_eq!(g["stability"].as_str().unwrap(), ws);
            }
        }
        // The errors are those of the first stable cycle with the limit.
        let c = p["with_limit"]
            .as_array()
            .unwrap()
            .iter()
            .find(|c| c["stability"] == "stable")
            .unwrap();
        let ea = num(&c["amplitude"]) / num(&o["amplitude"]) - 1.0;
        let ew = num(&c["w"]) / num(&o["w"]) - 1.0;
        close(num(&p["amplitude_error"]), ea, 1e-12, "amplitude_error");
        close(num(&p["w_error"]), ew, 1e-12, "w_error");
        eprintln!(
            "a1 = {a1}: HB error {:+.2} % {:+.2} %",
            100.0 * ea,
            100.0 * ew
        );
    }
    // The measured errors (issue 24's note: a1 25 +0.12 %, -0.04 %; a1 35 +4.08 %, -3.81 %).
    let e = |i: usize, k: &str| num(&points[i][k]);
    assert!(e(0, "amplitude_error").abs() < 2e-3 && e(0, "w_error").abs() < 1e-3);
    assert!((e(1, "amplitude_error") - 0.0408).abs() < 1e-3);
    assert!((e(1, "w_error") + 0.0381).abs() < 1e-3);
    // Without the limit the cycle at a1 = 35 is figure 12's (README: 1.4009, 2.0164).
    let n = &points[1]["without_limit"][0];
    close(num(&n["amplitude"]), 1.4009, 1e-4, "no-limit amplitude");
    close(num(&n["w"]), 2.0164, 1e-4, "no-limit w");
}
