//! CLI tests of `limit-cycles` and `boundaries`.

mod common;
use common::dfstab;

#[test]
fn limit_cycles_json_worked_example() {
    let out = dfstab(&[
        "limit-cycles",
        "--a0",
        "20",
        "--a1",
        "12,35",
        "--wn",
        "2",
        "--xi",
        "0.4",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let l = &v["loops"][0];
    assert_eq!(l["loop"]["element"]["beta_limit_deg"], 90.0);
    let cases = l["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    let c35 = &cases[1];
    assert_eq!(c35["gain"], 35.0);
    let lc = &c35["limit_cycles"][0];
    assert_eq!(lc["stability"], "stable");
    assert!((lc["sigma"].as_f64().unwrap() - 0.8918).abs() < 1e-3);
    assert!((lc["w"].as_f64().unwrap() - 2.0164).abs() < 1e-3);
    assert!(lc["residual"].as_f64().unwrap() < 1e-9);
    assert!(lc["harmonic_ratio"].as_f64().unwrap() < 0.2);
    for k in ["branch", "beta0_deg"] {
        assert!(lc.get(k).is_some(), "{k}");
    }
    // The amplitude is in the element input's units: sigma beta_l, beta_l = 90 deg.
    let amp = lc["amplitude"].as_f64().unwrap();
    assert!((amp - lc["sigma"].as_f64().unwrap() * std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert_eq!(c35["verdict"]["kind"], "stable_limit_cycle");
    let c12 = &cases[0];
    let un: Vec<_> = c12["limit_cycles"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| l["stability"] == "unstable")
        .collect();
    assert_eq!(un.len(), 1);
    assert!((un[0]["sigma"].as_f64().unwrap() - 2.052).abs() < 1e-3);
}

#[test]
fn limit_cycles_bad_beta_limit_is_one_line_error() {
    let out = dfstab(&["limit-cycles", "--beta-limit", "120"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(err.contains("beta-limit"));
}

#[test]
fn boundaries_json_and_csv() {
    let out = dfstab(&[
        "boundaries",
        "--xi",
        "0.4",
        "--a0",
        "10",
        "--wn",
        "3",
        "--format",
        "json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // stderr is not a terminal here: no progress bar
    assert!(out.stderr.is_empty());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let c = &v["loops"][0];
    assert_eq!(c["loop"]["a0"], 10.0);
    assert_eq!(c["loop"]["element"]["wn"], 3.0);
    assert_eq!(c["loop"]["element"]["xi"], 0.4);
    let lin: Vec<f64> = c["linear_crossings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(lin.len(), 2);
    let branches = c["branches"].as_array().unwrap();
    assert!(!branches.is_empty());
    let p = &branches[0]["points"][0];
    for k in ["gain", "amplitude", "sigma", "w", "stability"] {
        assert!(p.get(k).is_some(), "{k}");
    }
    // a branch ends on each linear crossing (sigma -> 0)
    for l in lin {
        assert!(branches.iter().any(|b| {
            let b = b["points"].as_array().unwrap();
            [&b[0], &b[b.len() - 1]].iter().any(|p| {
                p["sigma"].as_f64().unwrap() < 1e-6
                    && (p["gain"].as_f64().unwrap() - l).abs() < 1e-4 * l
            })
        }));
    }
    let out = dfstab(&[
        "boundaries",
        "--a0",
        "10",
        "--wn",
        "3",
        "--a1-max",
        "20",
        "--format",
        "csv",
    ]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.starts_with(
            "loop,branch,gain,amplitude,sigma,w,stability,df_branch,unsettled,amplitudes\n"
        ),
        "{text}"
    );
}

/// Regression: at xi = 0.4, wn = 3, a0 = 20, a1 = 42 the engine's linear response coexists with an
/// attracting touching one (the jump band just below grazing), and the stable limit cycle lies on the
/// touching branch (sigma 0.7655, w 2.849). The default search once used the linear branch only and
/// found nothing there (a spurious "divergent" strip in figure 11); it now includes the impacting
/// attractors of the jump band, and `--all-branches` agrees. At a1 = 41 there is no cycle: `N`
/// jumps between the branches across the would-be cycle (a gap of the describing function itself),
/// while the simulation shows a sustained oscillation there.
#[test]
fn the_cycle_inside_the_jump_band_is_found_by_default() {
    let cycles_at = |a1: &str, every: bool| -> Vec<serde_json::Value> {
        let mut args = vec![
            "limit-cycles",
            "--a0",
            "20",
            "--wn",
            "3",
            "--xi",
            "0.4",
            "--a1",
            a1,
            "--format",
            "json",
        ];
        if every {
            args.push("--all-branches");
        }
        let out = dfstab(&args);
        assert!(out.status.success(), "{out:?}");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v["loops"][0]["cases"][0]["limit_cycles"]
            .as_array()
            .unwrap()
            .clone()
    };
    for every in [false, true] {
        let cycles = cycles_at("42", every);
        let stable: Vec<_> = cycles
            .iter()
            .filter(|c| c["stability"] == "stable")
            .collect();
        assert_eq!(stable.len(), 1, "{cycles:?}");
        assert_eq!(stable[0]["branch"], "touch");
        let sigma = stable[0]["sigma"].as_f64().unwrap();
        let w = stable[0]["w"].as_f64().unwrap();
        assert!(
            (sigma - 0.7655).abs() < 1e-3 && (w - 2.849).abs() < 1e-3,
            "sigma {sigma}, w {w}"
        );
    }
    assert!(cycles_at("41", false).is_empty());
    let out = dfstab(&[
        "simulate",
        "--a0",
        "20",
        "--wn",
        "3",
        "--xi",
        "0.4",
        "--a1",
        "41",
        "--theta0-deg",
        "1",
        "--format",
        "json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let v = &v["loops"][0]["runs"][0]["result"];
    assert_ne!(v["outcome"], "diverged", "{v}");
    assert!((v["sigma"].as_f64().unwrap() - 0.75).abs() < 0.05, "{v}");
}
