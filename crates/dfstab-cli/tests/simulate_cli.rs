//! `dfstab simulate`: JSON summary fields, the CSV time history, and bad input (exit status 2 with
//! one line naming the parameter).

#![allow(clippy::float_cmp)] // the last sample lands exactly on t_end

mod common;
use common::{assert_bad, dfstab};

#[test]
fn json_summary_has_every_documented_field() {
    let out = dfstab(&[
        "simulate",
        "--a0",
        "20",
        "--a1",
        "35",
        "--wn",
        "2",
        "--xi",
        "0.4",
        "--beta-limit",
        "45",
        "--t-end",
        "200",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // One loop, one run: {"loops": [{"loop": .., "runs": [{"gain": .., "result": {..}}]}]}.
    let v = &all["loops"][0]["runs"][0]["result"];
    for key in [
        "outcome",
        "sigma",
        "sigma_peak",
        "beta0_deg",
        "w",
        "period",
        "mean_deg",
        "stop_fraction",
        "theta_amp_deg",
        "events",
        "steps",
    ] {
        assert!(v.get(key).is_some(), "{key} missing: {v}");
    }
    assert_eq!(v["outcome"], "limit_cycle");
    let sigma = v["sigma"].as_f64().unwrap();
    let w = v["w"].as_f64().unwrap();
    assert!(
        (sigma - 1.0674).abs() < 1e-3 && (w - 2.1585).abs() < 1e-3,
        "{v}"
    );
    assert!(v["steps"].as_u64().unwrap() > 100);
}

#[test]
fn csv_history_is_written_whole_with_its_header() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("history.csv");
    let p = path.to_str().unwrap();
    let out = dfstab(&[
        "simulate",
        "--t-end",
        "20",
        "--disturbance",
        "moment-pulse:0.05:1",
        "--theta0-deg",
        "0",
        "--csv",
        p,
        "--sample-dt",
        "0.1",
        "--format",
        "csv",
    ]);
    assert!(out.status.success(), "{out:?}");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,y_dot,theta,theta_dot,beta,beta_dot,beta_c,on_stop"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 201, "{}", rows.len());
    assert!(rows.iter().all(|r| r.len() == 8));
    assert_eq!(rows.last().unwrap()[0], 20.0);
    // The summary as CSV: a header and one row.
    let summary = String::from_utf8(out.stdout).unwrap();
    assert_eq!(summary.lines().count(), 2);
    assert!(summary.starts_with("loop,gain,outcome,"), "{summary}");
    assert!(
        summary.lines().next().unwrap().contains(",sigma,"),
        "{summary}"
    );
    // No temporary file is left beside it.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[test]
fn table_output_names_the_outcome() {
    let out = dfstab(&["simulate", "--t-end", "50", "--beta-limit", "45"]);
    assert!(out.status.success(), "{out:?}");
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("outcome") && s.contains("sigma"), "{s}");
}

#[test]
fn bad_input_exits_2_with_one_line_naming_the_parameter() {
    assert_bad(&["simulate", "--beta-limit", "95"], "beta_limit");
    assert_bad(&["simulate", "--wn", "0"], "wn");
    assert_bad(&["simulate", "--t-end", "-1"], "t_end");
    assert_bad(&["simulate", "--xi", "nan"], "xi");
    assert_bad(&["simulate", "--beta-init-deg", "100"], "beta_init_deg");
    assert_bad(&["simulate", "--disturbance", "gust:3"], "--disturbance");
    assert_bad(
        &["simulate", "--disturbance", "attitude-pulse:2:0"],
        "SECONDS",
    );
    assert_bad(&["simulate", "--near-cycle", "0.9"], "--near-cycle");
    assert_bad(
        &["simulate", "--csv", "/tmp/x.csv", "--sample-dt", "0"],
        "sample_dt",
    );
    assert_bad(
        &[
            "simulate",
            "--csv",
            "/nonexistent-dir/h.csv",
            "--t-end",
            "1",
        ],
        "--csv",
    );
}

#[test]
fn near_cycle_start_reaches_the_same_cycle() {
    let out = dfstab(&[
        "simulate",
        "--beta-limit",
        "45",
        "--near-cycle",
        "1.0674:2.1585",
        "--t-end",
        "200",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let all: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = &all["loops"][0]["runs"][0]["result"];
    assert_eq!(v["outcome"], "limit_cycle");
    assert!((v["sigma"].as_f64().unwrap() - 1.0674).abs() < 1e-3);
}

#[test]
fn verify_tables_predicted_against_simulated() {
    let out = dfstab(&[
        "verify",
        "--a0",
        "20",
        "--wn",
        "2",
        "--beta-limit",
        "45",
        "--cycle",
        "35:1.0713:2.1566:stable",
        "--t-end",
        "200",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = &v["loops"][0]["rows"];
    assert_eq!(rows.as_array().unwrap().len(), 1);
    let row = &rows[0];
    assert_eq!(row["verdict"], "confirmed");
    assert_eq!(row["simulated"]["outcome"], "limit_cycle");
    assert!(row["amplitude_error"].as_f64().unwrap().abs() < 0.01);
    assert_bad(&["verify", "--cycle", "35:1:2"], "--cycle");
    assert_bad(&["verify", "--a0", "20,x"], "--a0");
    assert_bad(&["verify", "--xi", "1.5", "--a0", "20", "--wn", "2"], "xi");
    assert_bad(&["verify", "--a0", "20", "--wn", "-2"], "wn");
    // Along the harmonic-balance predictions.
    let out = dfstab(&[
        "verify",
        "--a0",
        "20",
        "--wn",
        "2",
        "--beta-limit",
        "45",
        "--a1",
        "35",
        "--t-end",
        "200",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = &v["loops"][0]["rows"];
    assert_eq!(v[0]["branch"], "touch");
    assert_eq!(v[0]["verdict"], "confirmed");
    assert_bad(&["verify", "--cycle", "35:-1:2:stable"], "sigma");
}

#[test]
fn verify_along_the_boundaries_has_rows_with_context() {
    let out = dfstab(&[
        "verify",
        "--xi",
        "0.4",
        "--a0",
        "20",
        "--wn",
        "2",
        "--beta-limit",
        "45",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // The loop's parameters once under "loop"; each row names its branch and point.
    assert_eq!(v["loops"][0]["loop"]["a0"], 20.0);
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert!(!rows.is_empty());
    for r in rows {
        for key in [
            "branch_index",
            "point_index",
            "branch",
            "gain",
            "predicted_sigma",
            "predicted_w",
            "predicted_stable",
            "verdict",
            "simulated",
            "amplitude_error",
            "w_error",
            "threshold_sigma",
            "threshold_outcomes",
            "threshold_error",
        ] {
            assert!(r.get(key).is_some(), "missing `{key}` in {r}");
        }
    }
    assert!(rows
        .iter()
        .any(|r| r["verdict"] == "confirmed" || r["verdict"] == "confirmed_not_periodic"));
    let csv = dfstab(&[
        "verify",
        "--a0",
        "20",
        "--wn",
        "2",
        "--beta-limit",
        "45",
        "--format",
        "csv",
    ]);
    assert!(csv.status.success(), "{csv:?}");
    let text = String::from_utf8_lossy(&csv.stdout);
    assert!(
        text.lines()
            .next()
            .unwrap()
            .starts_with("loop,branch,point,gain"),
        "{text}"
    );
    assert_eq!(text.lines().count(), rows.len() + 1);
}

#[test]
fn verify_measures_the_saddle_and_the_exact_orbits_of_the_worked_example() {
    // beta_l = 90 deg, a1 = 12 and 35 (the worked example): the unstable prediction gets the
    // saddle cycle measured at its threshold (sigma_error is the saddle's), and every row the exact
    // periodic orbit of its simulated motion with its Floquet stability.
    let out = dfstab(&[
        "verify", "--a0", "20", "--wn", "2", "--a1", "12,35", "--format", "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3, "{v}");
    let unstable: Vec<_> = rows
        .iter()
        .filter(|r| r["predicted_stable"] == false)
        .collect();
    assert_eq!(unstable.len(), 1);
    let u = unstable[0];
    assert_eq!(u["verdict"], "threshold_found");
    assert_eq!(u["orbit"]["stability"], "unstable");
    assert_eq!(u["stability_agrees"], true);
    let saddle_sigma = u["orbit"]["sigma"].as_f64().unwrap();
    let pred = u["predicted_sigma"].as_f64().unwrap();
    let err = u["amplitude_error"].as_f64().unwrap();
    assert!((err - (saddle_sigma / pred - 1.0)).abs() < 1e-12, "{u}");
    // The saddle lies inside the basin boundary the bisection found on the start amplitude.
    assert!(saddle_sigma > 0.5 && saddle_sigma < u["threshold_sigma"].as_f64().unwrap());
    // a1 = 35: the symmetric orbit harmonic balance predicts is there, within 1 %, but unstable.
    let r35 = rows.iter().find(|r| r["gain"] == 35.0).unwrap();
    assert_eq!(r35["orbit"]["stability"], "unstable");
    assert_eq!(r35["stability_agrees"], false);
    assert!(
        r35["orbit_amplitude_error"].as_f64().unwrap().abs() < 0.01,
        "{r35}"
    );
    assert!(r35["orbit_w_error"].as_f64().unwrap().abs() < 0.01, "{r35}");
    // The table shows the orbit columns.
    let out = dfstab(&["verify", "--a0", "20", "--wn", "2", "--a1", "12"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    for col in ["orbit_sigma", "orbit_stability", "orbit_rho"] {
        assert!(text.contains(col), "{text}");
    }
}

#[test]
fn orbit_command_finds_the_cycle_and_its_multipliers() {
    // The same loop for both commands: the worked example with a 45-degree stop.
    let json_of = |command: &str| -> serde_json::Value {
        let mut args = vec![command];
        args.extend([
            "--a0",
            "20",
            "--a1",
            "35",
            "--wn",
            "2",
            "--xi",
            "0.4",
            "--beta-limit",
            "45",
            "--format",
            "json",
        ]);
        let out = dfstab(&args);
        assert!(out.status.success(), "{out:?}");
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let o = json_of("orbit");
    let o = &o["loops"][0]["orbits"][0];
    // The same cycle as `simulate` measures (1.0674, 2.1585), stable.
    let s = json_of("simulate");
    let s = &s["loops"][0]["runs"][0]["result"];
    for key in ["sigma", "w", "period"] {
        let (a, b) = (o[key].as_f64().unwrap(), s[key].as_f64().unwrap());
        assert!((a / b - 1.0).abs() < 1e-7, "{key}: orbit {a} simulate {b}");
    }
    assert_eq!(o["stability"], "stable");
    let m = o["multipliers"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    assert!(m.iter().all(|x| x["abs"].as_f64().unwrap() < 1.0));
    assert!(o["residual"].as_f64().unwrap() <= 1e-9);
    // CSV: one header and one row, the multipliers as numbers.
    let out = dfstab(&["orbit", "--beta-limit", "45", "--format", "csv"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    assert!(lines[0].contains("multipliers"), "{text}");
    assert_eq!(lines[0].split(',').count(), lines[1].split(',').count());
    // Bad input and a diverged warm-up run: one line, exit 2.
    assert_bad(&["orbit", "--tol", "-1"], "tol");
    assert_bad(&["orbit", "--beta-limit", "120"], "beta_limit");
    assert_bad(&["orbit", "--near-cycle", "1"], "--near-cycle");
    assert_bad(
        &[
            "orbit",
            "--a1",
            "12",
            "--beta-limit",
            "45",
            "--t-end",
            "100",
        ],
        "diverged",
    );
}
