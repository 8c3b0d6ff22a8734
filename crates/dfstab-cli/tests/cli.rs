//! The command line: outputs parse, bad input exits with status 2 and one line naming the parameter.

#![allow(clippy::float_cmp)] // exact zero coefficients and JSON values are intended

mod common;
use common::{assert_bad, dfstab};

#[test]
fn linear_json_has_the_documented_shape() {
    let out = dfstab(&[
        "linear", "--xi", "0.7", "--wn", "2,3,4,5", "--a0", "10:50:10", "--format", "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let loops = v["loops"].as_array().unwrap();
    assert_eq!(loops.len(), 20);
    let c = &loops[0];
    assert_eq!(c["loop"]["element"]["xi"], 0.7);
    assert_eq!(c["loop"]["element"]["wn"], 2.0);
    assert_eq!(c["loop"]["a0"], 10.0);
    // mu = a0/a1 (figure 8's axis): 1.197 at the lower end of a1 (library doctest of stable_set).
    let mu = c["stable_mu"][0].as_array().unwrap();
    assert!((mu[1].as_f64().unwrap() - 1.197).abs() < 1e-3);
    let a1 = c["stable"][0][0].as_f64().unwrap();
    assert!((mu[1].as_f64().unwrap() - 10.0 / a1).abs() < 1e-12);
    // The largest stable a0 is a property of (xi, wn): the same for every a0 of one pair.
    let top: Vec<f64> = loops
        .iter()
        .map(|l| l["max_a0"].as_f64().unwrap())
        .collect();
    assert!(top[..5].iter().all(|t| *t == top[0]) && top[5] != top[0]);
    assert!(c["loop"]["plant"]["vehicle"]["control_moment"]
        .as_f64()
        .is_some());
}

#[test]
fn linear_default_prints_the_figure_8_table() {
    let out = dfstab(&["linear"]);
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    let head = s.lines().next().unwrap();
    for col in [
        "loop", "xi", "wn", "a0", "row", "gain_lo", "mu_hi", "max_a0",
    ] {
        assert!(head.split_whitespace().any(|c| c == col), "{head}");
    }
    // 2 xi x 4 wn x 5 a0 loops, each with at least one row.
    let loops: std::collections::BTreeSet<&str> = s
        .lines()
        .skip(2)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(loops.len(), 40);
}

#[test]
fn gain_phase_csv_rows() {
    let out = dfstab(&[
        "gain-phase",
        "--a0",
        "20",
        "--a1",
        "12,35",
        "--wn",
        "2",
        "--xi",
        "0.4",
        "--points",
        "50",
        "--format",
        "csv",
    ]);
    assert!(out.status.success(), "{out:?}");
    let s = String::from_utf8(out.stdout).unwrap();
    let mut lines = s.lines();
    assert_eq!(lines.next().unwrap(), "loop,gain,w,mag,mag_db,phase_deg");
    assert_eq!(lines.count(), 100);
}

#[test]
fn root_locus_json() {
    let out = dfstab(&[
        "root-locus",
        "--a0",
        "20",
        "--wn",
        "2",
        "--xi",
        "0.4",
        "--a1-max",
        "50",
        "--points",
        "11",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let branches = v["loops"][0]["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 5);
    for b in branches {
        let gains: Vec<f64> = b
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["gain"].as_f64().unwrap())
            .collect();
        assert_eq!(gains.len(), 11);
        assert_eq!((gains[0], gains[10]), (0.0, 50.0));
    }
}

#[test]
fn vehicle_template_round_trips_through_a_file() {
    let out = dfstab(&["vehicle", "--template"]);
    assert!(out.status.success());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("v.toml");
    std::fs::write(&path, &out.stdout).unwrap();
    let shown = dfstab(&[
        "vehicle",
        "--show",
        "--vehicle",
        path.to_str().unwrap(),
        "--format",
        "json",
    ]);
    assert!(shown.status.success(), "{shown:?}");
    let v: serde_json::Value = serde_json::from_slice(&shown.stdout).unwrap();
    assert_eq!(v["vehicle"]["pitch_stiffness"], -0.1992);
    assert_eq!(v["plant"]["den"].as_array().unwrap().len(), 4);
}

#[test]
fn bad_input_exits_2_naming_the_parameter() {
    assert_bad(&["linear", "--xi", "-1"], "xi");
    assert_bad(&["linear", "--wn", "0"], "wn");
    assert_bad(&["linear", "--a0", "nan"], "a0");
    assert_bad(&["linear", "--a0", "1:0:1"], "a0");
    assert_bad(&["gain-phase", "--a1", "-3"], "a1");
    assert_bad(&["gain-phase", "--w-min", "0"], "w-min");
    assert_bad(&["root-locus", "--a1-max", "0"], "a1-max");
}

#[test]
fn bad_vehicle_files_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let template = String::from_utf8(dfstab(&["vehicle", "--template"]).stdout).unwrap();
    let cases = [
        (
            "missing.toml",
            template.replace("control_moment =", "# control_moment ="),
            "control_moment",
        ),
        (
            "unknown.toml",
            format!("{template}\ncontrol_momnet = 1.0\n"),
            "control_momnet",
        ),
        (
            "nan.toml",
            template.replace("pitch_damping = -2.655e-2", "pitch_damping = nan"),
            "pitch_damping",
        ),
    ];
    for (name, text, key) in cases {
        let path = dir.path().join(name);
        std::fs::write(&path, text).unwrap();
        assert_bad(&["linear", "--vehicle", path.to_str().unwrap()], key);
    }
    assert_bad(
        &["linear", "--vehicle", "/nonexistent/v.toml"],
        "/nonexistent/v.toml",
    );
}

#[test]
fn df_static_nonlinearity_matches_the_closed_form() {
    // Ideal relay, M = 1: N = 4/(pi A).
    let out = dfstab(&[
        "df",
        "--nonlinearity",
        "relay",
        "--amplitude",
        "0.5,2",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 2);
    for p in pts {
        let a = p["amplitude"].as_f64().unwrap();
        let n = p["n_mag"].as_f64().unwrap();
        assert!((n - 4.0 / (std::f64::consts::PI * a)).abs() < 1e-12);
    }
    assert_bad(
        &["df", "--nonlinearity", "saturation", "--amplitude", "1"],
        "limit",
    );
    assert_bad(
        &[
            "df",
            "--nonlinearity",
            "relay",
            "--amplitude",
            "1",
            "--sigma",
            "1",
        ],
        "sigma",
    );
}

/// `orbit --continue --from df` at the worked example (beta_l 45): the branches start from the
/// exact orbit nearest the harmonic-balance cycle, the README's orbit (sigma 1.067400,
/// w 2.158456) to 1e-6, and each names the cycle it started from.
#[test]
fn orbit_continue_from_df_starts_at_the_worked_example() {
    let out = dfstab(&[
        "orbit",
        "--continue",
        "34:36",
        "--a1",
        "35",
        "--beta-limit",
        "45",
        "--from",
        "df",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let br = v["loops"][0]["continuation"]["branches"]
        .as_array()
        .unwrap();
    assert_eq!(br.len(), 2);
    for b in br {
        assert_eq!(b["started_from"]["from"], "df");
        assert_eq!(b["end"]["kind"], "gain_bound");
        let s = b["start"]["sigma"].as_f64().unwrap();
        let w = b["start"]["w"].as_f64().unwrap();
        assert!(
            (s - 1.067400).abs() < 1e-6 && (w - 2.158456).abs() < 1e-6,
            "{s} {w}"
        );
    }
}

/// `boundaries --exact` at the worked example (a0 20, wn 2, beta_l 90): the exact branch seeded
/// at a1 = 35 starts at the exact orbit of `orbit --a1 35` (sigma 0.8931, w 2.0134 in the
/// README; 0.89308239, 2.01337562 from the library test) and every exact point is in the CSV
/// beside the describing-function rows.
#[test]
fn boundaries_exact_adds_the_exact_branches() {
    let out = dfstab(&[
        "boundaries",
        "--a0",
        "20",
        "--wn",
        "2",
        "--exact",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ex = &v["loops"][0]["exact"];
    let branches = ex["branches"].as_array().unwrap();
    let at35: Vec<_> = branches
        .iter()
        .filter(|b| b["seed"]["gain"] == 35.0)
        .collect();
    assert_eq!(at35.len(), 2);
    for b in &at35 {
        let p = &b["points"][0];
        let (s, w) = (p["sigma"].as_f64().unwrap(), p["w"].as_f64().unwrap());
        assert!(
            (s - 0.89308239).abs() < 1e-6 && (w - 2.01337562).abs() < 1e-6,
            "{s} {w}"
        );
    }
    let n_exact: usize = branches
        .iter()
        .map(|b| b["points"].as_array().unwrap().len())
        .sum();
    let csv = dfstab(&[
        "boundaries",
        "--a0",
        "20",
        "--wn",
        "2",
        "--exact",
        "--format",
        "csv",
    ]);
    assert!(csv.status.success());
    let text = String::from_utf8(csv.stdout).unwrap();
    // The `source` column (before the loop's `unsettled` count and every element's
    // `amplitudes`, docs/output.md).
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(
        &header[header.len() - 3..],
        ["source", "unsettled", "amplitudes"]
    );
    let source = |l: &str| l.split(',').nth(header.len() - 3).unwrap_or("").to_string();
    assert_eq!(
        text.lines()
            .skip(1)
            .filter(|l| source(l) == "exact")
            .count(),
        n_exact
    );
    assert!(text.lines().skip(1).any(|l| source(l) == "df"));
}

/// `orbit --continue --from saddle` at a1 = 12 (a0 20, wn 2, beta_l 90): `verify` finds the saddle
/// that bounds the basin (README: sigma 1.1680, w 0.9483) with the paper-loop orbit code; the
/// general loop's Newton from it converges to the same orbit (the command checks 1e-4; here to
/// 1e-6, and against the README's 4 digits) and the branches start there.
#[test]
fn orbit_continue_from_saddle_starts_at_the_verify_saddle() {
    let out = dfstab(&[
        "orbit",
        "--continue",
        "11.5:12.5",
        "--a1",
        "12",
        "--from",
        "saddle",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let br = v["loops"][0]["continuation"]["branches"]
        .as_array()
        .unwrap();
    assert!(!br.is_empty());
    for b in br {
        assert_eq!(b["started_from"]["from"], "saddle");
        let s = b["start"]["sigma"].as_f64().unwrap();
        let w = b["start"]["w"].as_f64().unwrap();
        let (ss, sw) = (
            b["started_from"]["saddle_sigma"].as_f64().unwrap(),
            b["started_from"]["saddle_w"].as_f64().unwrap(),
        );
        eprintln!("start sigma {s} w {w}; verify's saddle {ss} {sw}");
        assert!(
            (s - 1.1680).abs() < 5e-5 && (w - 0.9483).abs() < 5e-5,
            "{s} {w}"
        );
        assert!((s / ss - 1.0).abs() < 1e-6 && (w / sw - 1.0).abs() < 1e-6);
    }
}

/// `orbit --continue` at beta_l = 90, a1 = 12 (the settled orbit has the multiplier -1.195): the
/// flip below a1 = 12 is followed by the period-doubled branch, reported among the branches with
/// `returns` 2 and started from the flip, its period about twice the period-one orbit's there.
#[test]
fn orbit_continue_follows_the_period_doubled_branch() {
    let out = dfstab(&[
        "orbit",
        "--continue",
        "11.5:12.5",
        "--a1",
        "12",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let br = v["loops"][0]["continuation"]["branches"]
        .as_array()
        .unwrap();
    let flip = v["loops"][0]["continuation"]["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["kind"] == "flip")
        .expect("a flip");
    let doubled: Vec<_> = br.iter().filter(|b| b["returns"] == 2).collect();
    assert_eq!(doubled.len(), 1);
    let d = doubled[0];
    assert_eq!(d["started_from"]["from"], "flip");
    assert_eq!(d["started_from"]["gain"], flip["gain"]);
    let p2 = d["start"]["period"].as_f64().unwrap();
    let p1 = 2.0 * std::f64::consts::PI / flip["w"].as_f64().unwrap();
    assert!(
        (p2 / (2.0 * p1) - 1.0).abs() < 1e-3,
        "{p2} against 2 x {p1}"
    );
}
