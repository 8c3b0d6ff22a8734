//! The `df` and `actuator` commands: output shapes, branches, bad input exits 2 with one line.

mod common;
use common::{assert_bad, dfstab};

#[test]
fn df_json_rows_per_point_and_branch() {
    let out = dfstab(&[
        "df",
        "--xi",
        "0.4",
        "--omega-ratio",
        "0.2:2:0.1",
        "--sigma",
        "0.25:3:0.25",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pts = v["points"].as_array().unwrap();
    assert_eq!(pts.len(), 19 * 12);
    for key in [
        "xi",
        "omega_ratio",
        "sigma",
        "beta_limit_deg",
        "mode",
        "attracting",
        "n_mag",
        "n_phase_deg",
        "inv_mag",
        "inv_phase_deg",
    ] {
        assert!(pts[0].get(key).is_some(), "{key}");
    }
    let out = dfstab(&[
        "df",
        "--omega-ratio",
        "1.2",
        "--sigma",
        "1.02",
        "--all-branches",
        "--format",
        "csv",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 4, "{text}"); // header, linear, touch, touch-unstable
    assert!(text.contains(",linear,") && text.contains("touch-unstable"));
}

#[test]
fn df_integrate_agrees_with_closed_form() {
    let run = |m: &str| {
        let out = dfstab(&[
            "df",
            "--omega-ratio",
            "0.7,1.2",
            "--sigma",
            "0.5,2",
            "--method",
            m,
            "--format",
            "json",
        ]);
        assert!(out.status.success(), "{out:?}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["points"].as_array().unwrap().clone()
    };
    let (a, b) = (run("closed-form"), run("integrate"));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        let d = (x["n_mag"].as_f64().unwrap() - y["n_mag"].as_f64().unwrap()).abs();
        assert!(d < 1e-8, "{x} {y}");
        assert_eq!(x["mode"], y["mode"]);
    }
}

#[test]
fn actuator_lists_every_branch() {
    let out = dfstab(&[
        "actuator",
        "--xi",
        "0.4",
        "--omega-ratio",
        "1.2",
        "--sigma",
        "1.02",
        "--points",
        "16",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let st = v["states"].as_array().unwrap();
    assert_eq!(st.len(), 3);
    assert_eq!(st[0]["mode"], "linear");
    assert_eq!(st[1]["samples"].as_array().unwrap().len(), 16);
    let out = dfstab(&[
        "actuator",
        "--omega-ratio",
        "1.2",
        "--sigma",
        "2",
        "--points",
        "8",
    ]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("release") && text.contains("dwell"), "{text}");
}

#[test]
fn bad_input_exits_2_naming_the_parameter() {
    assert_bad(
        &["df", "--xi", "1.5", "--omega-ratio", "1", "--sigma", "1"],
        "xi",
    );
    assert_bad(&["df", "--omega-ratio=-1", "--sigma", "1"], "omega-ratio");
    assert_bad(&["df", "--omega-ratio", "1", "--sigma", "0"], "sigma");
    assert_bad(
        &[
            "df",
            "--omega-ratio",
            "1",
            "--sigma",
            "1",
            "--beta-limit",
            "91",
        ],
        "beta-limit",
    );
    assert_bad(
        &[
            "actuator",
            "--omega-ratio",
            "1",
            "--sigma",
            "1",
            "--points",
            "1",
        ],
        "points",
    );
    assert_bad(
        &["actuator", "--omega-ratio", "1", "--sigma", "nan"],
        "sigma",
    );
}
