//! `--loop FILE` on the commands, and `dfstab loop` (issue 10): numbers against the library, and
//! bad loop files refused with one line and exit status 2.

mod common;

use common::{assert_bad, dfstab};

fn write(dir: &std::path::Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_str().unwrap().to_string()
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    serde_json::from_slice(&out.stdout).expect("json")
}

const SAT: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";

#[test]
fn templates_parse_and_show() {
    let dir = tempfile::tempdir().unwrap();
    for kind in ["general", "vehicle"] {
        let out = dfstab(&["loop", "--template", kind]);
        assert!(out.status.success());
        let f = write(
            dir.path(),
            &format!("{kind}.toml"),
            &String::from_utf8_lossy(&out.stdout),
        );
        let v = json(&["loop", "--show", &f, "--format", "json"]);
        assert!(v["loops"][0]["den"].as_array().unwrap().len() >= 4, "{v}");
    }
}

#[test]
fn saturation_loop_through_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "sat.toml", SAT);
    // linear: k/(s(s+1)(s+2)) closed through the unit slope is stable for k < 6.
    let v = json(&["linear", "--loop", &f, "--format", "json"]);
    let v = &v["loops"][0];
    let hi = v["stable"][0][1].as_f64().unwrap();
    assert_eq!(v["stable"][0][0].as_f64(), Some(0.0), "{v}");
    assert!((hi - 6.0).abs() < 1e-9, "{v}");
    // limit-cycles: w = sqrt 2, N_sat(A) = 6/12.
    let v = json(&["limit-cycles", "--loop", &f, "--format", "json"]);
    let c = &v["loops"][0]["cases"][0]["limit_cycles"][0];
    assert!(
        c.get("sigma").is_none(),
        "no sigma on a saturation loop: {c}"
    );
    assert!((c["w"].as_f64().unwrap() - 2f64.sqrt()).abs() < 1e-9, "{c}");
    assert_eq!(c["stability"], "stable");
    let a = c["amplitude"].as_f64().unwrap();
    let d: f64 = 1.0 / a;
    let n = 2.0 / std::f64::consts::PI * (d.asin() + d * (1.0 - d * d).sqrt());
    assert!((n - 0.5).abs() < 1e-9, "N(A) = {n}");
    // gain-phase at w = 1: |L| = 12/|j(j+1)(j+2)| = 12/sqrt(10).
    let v = json(&[
        "gain-phase",
        "--loop",
        &f,
        "--w-min",
        "1",
        "--w-max",
        "2",
        "--points",
        "2",
        "--format",
        "json",
    ]);
    let m = v["loops"][0]["curves"][0]["points"][0]["mag"]
        .as_f64()
        .unwrap();
    assert!((m - 12.0 / 10f64.sqrt()).abs() < 1e-12, "{m}");
    // simulate and orbit: the exact orbit is near the harmonic-balance cycle and stable.
    let v = json(&["orbit", "--loop", &f, "--t-end", "200", "--format", "json"]);
    let o = &v["loops"][0]["orbits"][0];
    assert_eq!(o["stability"], "stable", "{o}");
    assert!(
        (o["w"].as_f64().unwrap() / 2f64.sqrt() - 1.0).abs() < 0.05,
        "{o}"
    );
    assert!(
        (o["amplitude"].as_f64().unwrap() / a - 1.0).abs() < 0.1,
        "{o} vs {a}"
    );
    let v = json(&[
        "simulate", "--loop", &f, "--t-end", "200", "--gain", "12", "--format", "json",
    ]);
    assert_eq!(
        v["loops"][0]["runs"][0]["result"]["outcome"], "limit_cycle",
        "{v}"
    );
    // boundaries: one branch from the linear crossing k = 6 upwards.
    let v = json(&[
        "boundaries",
        "--loop",
        &f,
        "--a1-max",
        "20",
        "--format",
        "json",
    ]);
    let v = &v["loops"][0];
    assert_eq!(
        v["linear_crossings"][0]
            .as_f64()
            .map(|k| (k - 6.0).abs() < 1e-9),
        Some(true),
        "{v}"
    );
    assert!(!v["branches"].as_array().unwrap().is_empty());
}

#[test]
fn verify_on_a_loop_file() {
    // The stable saturation cycle (A 2.033, w sqrt 2 by harmonic balance at k = 12) is run from its
    // linearised cycle: the settled motion is within 5 % and its exact orbit is stable.
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "sat.toml", SAT);
    let v = json(&[
        "verify", "--loop", &f, "--gain", "12", "--t-end", "200", "--format", "json",
    ]);
    let r = &v["loops"][0]["rows"][0];
    assert_eq!(r["verdict"], "confirmed", "{r}");
    assert!(r["amplitude_error"].as_f64().unwrap().abs() < 0.05, "{r}");
    assert!(r["w_error"].as_f64().unwrap().abs() < 0.05, "{r}");
    assert_eq!(r["orbit"]["stability"], "stable", "{r}");
    assert_bad(&["verify", "--loop", &f, "--rel-tol", "0"], "rel-tol");
}

#[test]
fn df_and_root_locus_on_a_loop_file() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "sat.toml", SAT);
    // The saturation's N at A = 2 (closed form 2/pi (asin 1/2 + sqrt 3/4)), frequency independent.
    let v = json(&[
        "df",
        "--loop",
        &f,
        "--amplitude",
        "2",
        "--w",
        "1,5",
        "--format",
        "json",
    ]);
    let want = 2.0 / std::f64::consts::PI * ((0.5f64).asin() + 0.5 * 0.75f64.sqrt());
    for p in v["loops"][0]["points"].as_array().unwrap() {
        assert!((p["n_mag"].as_f64().unwrap() - want).abs() < 1e-14, "{p}");
    }
    assert_bad(&["df", "--loop", &f, "--w", "1"], "--amplitude");
    assert_bad(&["df", "--loop", &f, "--amplitude", "1"], "--w");
    assert_bad(
        &["df", "--loop", &f, "--amplitude", "-1", "--w", "1"],
        "> 0",
    );
    // Root locus of k/(s(s+1)(s+2)) + 1: at k = 6 a pair crosses at +-j sqrt 2.
    let v = json(&[
        "root-locus",
        "--loop",
        &f,
        "--a1-max",
        "6",
        "--points",
        "2",
        "--format",
        "json",
    ]);
    let last: Vec<f64> = v["loops"][0]["branches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| {
            assert_eq!(b[1]["gain"], 6.0);
            b[1]["re"].as_f64().unwrap().abs()
                + (b[1]["im"].as_f64().unwrap().abs() - 2f64.sqrt()).abs()
        })
        .collect();
    assert!(last.iter().filter(|d| **d < 1e-9).count() == 2, "{v}");
}

#[test]
fn vehicle_loop_overrides_and_paper_agreement() {
    // A vehicle loop file without modes is the paper's loop: limit-cycles --loop gives the
    // worked example (README: sigma 1.0713, w 2.1566 at 45 degrees, a1 = 35).
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "v.toml",
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20\na1 = 12\n[engine]\nxi = 0.4\nwn = 2\nbeta_limit_deg = 90\n",
    );
    let v = json(&[
        "limit-cycles",
        "--loop",
        &f,
        "--a1",
        "35",
        "--beta-limit",
        "45",
        "--format",
        "json",
    ]);
    let c = &v["loops"][0]["cases"][0]["limit_cycles"][0];
    assert!((c["sigma"].as_f64().unwrap() - 1.0713).abs() < 1e-4, "{c}");
    assert!((c["w"].as_f64().unwrap() - 2.1566).abs() < 1e-4, "{c}");
    let old = json(&[
        "limit-cycles",
        "--a1",
        "35",
        "--beta-limit",
        "45",
        "--format",
        "json",
    ]);
    assert_eq!(
        old["loops"][0]["cases"][0]["limit_cycles"][0]["sigma"], c["sigma"],
        "the loop file and the paper's path agree exactly"
    );
}

#[test]
fn bad_loop_files_are_one_line_and_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        (
            SAT.replace("limit = 1.0", "limt = 1.0"),
            "unknown key `limt`",
        ),
        (SAT.replace("limit = 1.0\n", ""), "missing key `limit`"),
        (
            SAT.replace("num = [1.0]", "num = [1.0, 0.0, 0.0, 0.0, 0.0]"),
            "improper",
        ),
        (SAT.replace("limit = 1.0", "limit = nan"), "finite"),
        (
            SAT.replace("limit = 1.0", "limit = \"x\""),
            "must be a number",
        ),
        ("not toml at all [".to_string(), "loop file line 1"),
        (String::new(), "no loop"),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let f = write(d, &format!("bad{i}.toml"), text);
        for cmd in [
            "linear",
            "limit-cycles",
            "simulate",
            "orbit",
            "gain-phase",
            "boundaries",
        ] {
            assert_bad(&[cmd, "--loop", &f], needle);
        }
    }
    assert_bad(
        &["linear", "--loop", "/nonexistent/loop.toml"],
        "cannot read",
    );
    assert_bad(&["linear", "--loop", d.to_str().unwrap()], "directory");
    let f = write(d, "sat.toml", SAT);
    assert_bad(&["simulate", "--loop", &f, "--a1", "3"], "vehicle loop");
    assert_bad(
        &["simulate", "--loop", &f, "--x0", "1,2"],
        "`x0` = 2: must have one value per state",
    );
    assert_bad(&["linear", "--gain", "3"], "required");
    let relay = write(
        d,
        "relay.toml",
        &SAT.replace("\"saturation\"\nlimit = 1.0", "\"relay\""),
    );
    assert_bad(&["linear", "--loop", &relay], "small-signal");
    // Regression: a breakpoint of 1e-300 put the log-spaced search grid into underflow (an
    // `amplitude = 0` message the user never typed), and a leading denominator coefficient of
    // 1e-300 overflowed the realisation into a message about `c`.
    let tiny = write(
        d,
        "tiny.toml",
        &SAT.replace("limit = 1.0", "limit = 1e-300"),
    );
    assert_bad(&["limit-cycles", "--loop", &tiny], "amplitude range");
    assert_bad(&["boundaries", "--loop", &tiny], "amplitude range");
    let lead = write(
        d,
        "lead.toml",
        &SAT.replace("num = [1.0]", "num = [1e300]").replace(
            "den = [1.0, 3.0, 2.0, 0.0]",
            "den = [1e-300, 3.0, 2.0, 0.0]",
        ),
    );
    assert_bad(&["simulate", "--loop", &lead], "leading coefficient");
}
