//! `--delay` and loop-file delays on the command line (issue 23): `--delay 0` is the undelayed
//! output byte for byte, the delayed outputs carry their bounds, `margins` has the `{loops: [...]}`
//! layout, `orbit` gives the delayed relay's exact orbit, and the time-domain commands that take
//! no delay yet refuse a delayed loop with one line.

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

const VEHICLE: &str = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 10.0\na1 = 5.0\ndelay = 0.05\n[engine]\nxi = 0.7\nwn = 5.0\n";
/// The bad-input corpus's `loop.toml`: a saturation before `1/(s (s + 1)(s + 2))`, gain 12.
const SATURATION: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";
const RELAY: &str =
    "[linear]\nnum = [1.0]\nden = [1.0, 1.0]\ndelay = 0.5\n[nonlinearity]\nkind = \"relay\"\n";

#[test]
fn zero_delay_is_byte_identical() {
    for args in [
        vec!["linear", "--xi", "0.4", "--wn", "2,3", "--a0", "10"],
        vec!["gain-phase", "--points", "50"],
        vec!["limit-cycles"],
        vec!["root-locus", "--points", "11"],
        vec![
            "margins", "--a0", "10", "--xi", "0.7", "--wn", "5", "--a1", "5",
        ],
        // The exact branches with `--delay 0` are the undelayed ones (no delayed map).
        vec!["boundaries", "--exact", "--a0", "20", "--wn", "2"],
    ] {
        for fmt in ["json", "csv"] {
            let mut plain = args.clone();
            plain.extend(["--format", fmt]);
            let mut zero = plain.clone();
            zero.extend(["--delay", "0"]);
            let (a, b) = (dfstab(&plain), dfstab(&zero));
            assert!(a.status.success(), "{plain:?}: {a:?}");
            assert_eq!(a.stdout, b.stdout, "{plain:?}");
        }
    }
}

#[test]
fn delayed_commands_state_their_bounds() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "v.toml", VEHICLE);
    let v = json(&["linear", "--loop", &f, "--format", "json"]);
    let l = &v["loops"][0];
    assert_eq!(l["loop"]["delay"], 0.05);
    assert!(l["bound"]["gain_max"].as_f64().unwrap() > 0.0, "{l}");
    assert!(l["bound"]["w_max"].as_f64().unwrap() > 0.0, "{l}");
    for c in l["crossings"].as_array().unwrap() {
        assert!(c["w"].as_f64().unwrap() <= l["bound"]["w_max"].as_f64().unwrap());
    }
    // --delay overrides the file's value; the table says the bound.
    let out = dfstab(&["linear", "--loop", &f, "--delay", "0.02"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("delay 0.02 s: every crossing with gain <="),
        "{text}"
    );
    let v = json(&["linear", "--loop", &f, "--delay", "0", "--format", "json"]);
    assert!(v["loops"][0]["bound"].is_null());
    // root-locus: rightmost roots, each with its error.
    let v = json(&[
        "root-locus",
        "--loop",
        &f,
        "--points",
        "3",
        "--a1-max",
        "10",
        "--format",
        "json",
    ]);
    let r = &v["loops"][0]["rightmost"];
    assert_eq!(r.as_array().unwrap().len(), 3);
    assert!(r[1]["roots"][0]["error"].as_f64().unwrap() < 1e-8, "{r}");
    // Harmonic balance of the relay: w theta + atan(w T) = pi.
    let g = write(dir.path(), "r.toml", RELAY);
    let v = json(&["limit-cycles", "--loop", &g, "--format", "json"]);
    let c = &v["loops"][0]["cases"][0]["limit_cycles"][0];
    let w = c["w"].as_f64().unwrap();
    assert!(
        (0.5 * w + w.atan() - std::f64::consts::PI).abs() < 1e-9,
        "{c}"
    );
}

#[test]
fn margins_layout() {
    let v = json(&[
        "margins", "--a0", "10", "--xi", "0.7", "--wn", "5", "--a1", "5", "--delay", "0.05",
        "--format", "json",
    ]);
    let m = &v["loops"][0]["margins"][0];
    assert_eq!(m["gain"], 5.0);
    let lin = &m["linear"];
    let dm = lin["delay_margin"]["Extra"]["delay"].as_f64().unwrap();
    let pm = lin["phase_margins"][0]["margin_deg"].as_f64().unwrap();
    let wc = lin["phase_margins"][0]["w"].as_f64().unwrap();
    assert!((dm - pm.to_radians() / wc).abs() < 1e-12 * dm, "{lin}");
    assert!(lin["gain_up"]["db"].as_f64().unwrap() > 0.0);
    assert!(lin["gain_down"]["db"].as_f64().unwrap() < 0.0);
    assert!(
        m["describing_function"]["gain_up"]["db"].as_f64().unwrap() > 0.0,
        "{m}"
    );
    let out = dfstab(&["margins", "--format", "csv"]);
    assert!(out.status.success());
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(
        csv.starts_with("loop,gain,kind,margin,value,unit,w,sigma,note"),
        "{csv}"
    );
    assert_bad(&["margins", "--amplitude", "-1"], "amplitude");
}

#[test]
fn bad_delays_are_refused() {
    assert_bad(&["linear", "--delay", "-0.1"], "delay");
    assert_bad(&["gain-phase", "--delay", "nan"], "delay");
    assert_bad(&["limit-cycles", "--delay", "1e9"], "delay");
    assert_bad(&["linear", "--gain-max", "10"], "--gain-max");
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "v.toml", &VEHICLE.replace("0.05", "-1"));
    assert_bad(&["linear", "--loop", &f], "delay (loop file line 6)");
}

/// `boundaries --exact --delay` (issue 23): the exact branches of the delayed loop, each point
/// and bifurcation with its multipliers' accuracy (JSON, and the table's and CSV's last column,
/// empty on the describing-function rows); a negative delay and a user's history are refused
/// with one line naming them. Figure 12's curve a0 40, wn 4 up to a1 = 40 (the stable branch
/// from the upper linear crossing, seeded at 35).
#[test]
fn boundaries_exact_takes_a_delay() {
    let args = [
        "boundaries",
        "--exact",
        "--a0",
        "40",
        "--wn",
        "4",
        "--a1-max",
        "40",
        "--delay",
        "0.02",
    ];
    let mut a = args.to_vec();
    a.extend(["--format", "json"]);
    let v = json(&a);
    let l = &v["loops"][0];
    assert_eq!(l["loop"]["delay"], 0.02);
    assert!(!l["branches"].as_array().unwrap().is_empty());
    let ex = &l["exact"];
    let branches = ex["branches"].as_array().unwrap();
    assert!(!branches.is_empty(), "{ex}");
    let mut n = 0;
    for b in branches {
        for p in b["points"].as_array().unwrap() {
            let acc = p["multiplier_accuracy"].as_f64().unwrap();
            assert!((0.0..1e-2).contains(&acc), "{p}");
            n += 1;
        }
    }
    for b in ex["bifurcations"].as_array().unwrap() {
        assert!(b["multiplier_accuracy"].as_f64().is_some(), "{b}");
    }
    let mut a = args.to_vec();
    a.extend(["--format", "csv"]);
    let out = dfstab(&a);
    assert!(out.status.success(), "{out:?}");
    let csv = String::from_utf8(out.stdout).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .ends_with(",source,unsettled,amplitudes,multiplier_accuracy"));
    let (mut df, mut exact) = (0, 0);
    for row in lines {
        let last = row.rsplit(',').next().unwrap();
        if row.contains(",exact,") {
            exact += 1;
            assert!(last.parse::<f64>().is_ok(), "{row}");
        } else {
            df += 1;
            assert!(last.is_empty(), "{row}");
        }
    }
    assert_eq!(exact, n);
    assert!(df > 0);
    assert_bad(&["boundaries", "--exact", "--delay", "-0.02"], "delay");
    // A periodic orbit does not depend on the initial history: refused, named.
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "h.toml",
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 35.0\ndelay = 0.02\n\
         history = { t = [-0.02, 0.0], value_deg = [0.0, 1.0] }\n[engine]\nxi = 0.4\nwn = 2.0\n",
    );
    assert_bad(
        &["boundaries", "--exact", "--loop", &f, "--a1-max", "20"],
        "history",
    );
}

#[test]
fn time_domain_refuses_a_delay() {
    let dir = tempfile::tempdir().unwrap();
    let v = write(dir.path(), "v.toml", VEHICLE);
    // `orbit --continue` takes the delay (this loop settles: no orbit to start from).
    assert_bad(
        &["orbit", "--continue", "4:6", "--loop", &v],
        "settles to the equilibrium",
    );
    // The engine is simulated with its command delayed: simulate and verify run, and orbit
    // looks for the exact orbit (this loop settles: it says so).
    assert_bad(&["orbit", "--loop", &v], "settles to the equilibrium");
    for args in [
        vec!["simulate", "--loop", &v],
        vec!["verify", "--loop", &v],
        vec!["simulate", "--delay", "0.02"],
    ] {
        let out = dfstab(&args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // --delay is among simulate's, orbit's and attractor's options only.
    for (cmd, has) in [
        ("simulate", true),
        ("orbit", true),
        ("verify", false),
        ("attractor", true),
    ] {
        let out = dfstab(&[cmd, "--help"]);
        assert_eq!(
            String::from_utf8_lossy(&out.stdout).contains("--delay"),
            has,
            "{cmd}"
        );
    }
}

/// `orbit` of the relay with `e^{-theta s}/(s + 1)` (issue 23): the exact orbit's period is
/// `2 ln(2 e^theta - 1)` to 1e-9 (the closed form derived in `dfstab/tests/delay_orbit.rs`), and
/// its JSON carries the multipliers' accuracy from the refined history.
#[test]
fn orbit_takes_a_delay() {
    let dir = tempfile::tempdir().unwrap();
    let r = write(dir.path(), "r.toml", RELAY);
    let v = json(&["orbit", "--loop", &r, "--format", "json"]);
    let o = &v["loops"][0]["orbits"][0];
    let p = 2.0 * (2.0 * 0.5f64.exp() - 1.0).ln();
    assert!((o["period"].as_f64().unwrap() - p).abs() < 1e-9 * p, "{o}");
    assert!(o["multiplier_accuracy"].as_f64().unwrap() < 1e-6, "{o}");
    let plain = json(&["orbit", "--format", "json"]);
    assert!(plain["loops"][0]["orbits"][0]
        .get("multiplier_accuracy")
        .is_none());
    // `--delay` overrides the file's: the same delay gives the same orbit, another one the
    // closed form's period at that delay; the CSV's last column is the multipliers' accuracy.
    let same = json(&["orbit", "--loop", &r, "--delay", "0.5", "--format", "json"]);
    assert_eq!(same["loops"][0]["orbits"], v["loops"][0]["orbits"]);
    let other = json(&["orbit", "--loop", &r, "--delay", "0.3", "--format", "json"]);
    let p3 = 2.0 * (2.0 * 0.3f64.exp() - 1.0).ln();
    let o3 = &other["loops"][0]["orbits"][0];
    assert!(
        (o3["period"].as_f64().unwrap() - p3).abs() < 1e-9 * p3,
        "{o3}"
    );
    let out = dfstab(&["orbit", "--loop", &r, "--format", "csv"]);
    assert!(out.status.success(), "{out:?}");
    let csv = String::from_utf8_lossy(&out.stdout);
    let header = csv.lines().next().unwrap();
    assert!(header.ends_with(",multiplier_accuracy"), "{header}");
    let row = csv.lines().nth(1).unwrap();
    let acc: f64 = row.rsplit(',').next().unwrap().parse().unwrap();
    let j = o["multiplier_accuracy"].as_f64().unwrap();
    assert!((acc - j).abs() <= 1e-6 * j, "{acc} vs {j}");
    assert_bad(&["orbit", "--delay", "-1"], "delay");
}

/// `orbit --continue` of the relay with `e^{-theta s}/(s + 1)` (issue 23): in the delay
/// (`--in delay`) every point's period is the closed form `2 ln(2 e^theta - 1)` at its delay, in
/// the gain it stays the closed form at `theta = 0.5` (the gain scales the amplitude only, which
/// grows in proportion); every point carries its multipliers' accuracy, in the JSON and as the
/// CSV's last column.
#[test]
fn orbit_continues_a_delayed_loop() {
    let dir = tempfile::tempdir().unwrap();
    let r = write(dir.path(), "r.toml", RELAY);
    let closed = |theta: f64| 2.0 * (2.0 * theta.exp() - 1.0).ln();
    for (range, param) in [("0.3:0.8", "delay"), ("0.5:2", "gain")] {
        let v = json(&[
            "orbit",
            "--continue",
            range,
            "--in",
            param,
            "--loop",
            &r,
            "--format",
            "json",
        ]);
        let c = &v["loops"][0]["continuation"];
        assert_eq!(c["parameter"], param);
        let mut n = 0;
        for b in c["branches"].as_array().unwrap() {
            assert_eq!(b["end"]["kind"], "gain_bound", "{}", b["detail"]);
            for p in b["points"].as_array().unwrap() {
                let g = p["gain"].as_f64().unwrap();
                let theta = if param == "delay" { g } else { 0.5 };
                let period = p["period"].as_f64().unwrap();
                assert!(
                    (period - closed(theta)).abs() < 1e-8 * period,
                    "{param} {g}: {period} vs {}",
                    closed(theta)
                );
                if param == "gain" {
                    let a = p["amplitude"].as_f64().unwrap();
                    let a1 = c["branches"][0]["points"][0]["amplitude"].as_f64().unwrap();
                    assert!((a / g - a1).abs() < 1e-8 * a1, "{a} at {g}, {a1} at 1");
                }
                assert!(p["multiplier_accuracy"].as_f64().unwrap() < 1e-4, "{p}");
                n += 1;
            }
        }
        assert!(n >= 10, "{param}: {n} points");
    }
    let out = dfstab(&[
        "orbit",
        "--continue",
        "0.3:0.8",
        "--in",
        "delay",
        "--loop",
        &r,
        "--format",
        "csv",
    ]);
    assert!(out.status.success(), "{out:?}");
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(
        csv.lines()
            .next()
            .unwrap()
            .ends_with(",multiplier_accuracy"),
        "{csv}"
    );
}

/// `simulate` of the relay with `e^{-theta s}/(s + 1)` (issue 23): the period is
/// `2 ln(2 e^theta - 1)` (Tsypkin's closed form, derived in `dfstab/tests/time_delay.rs`), the
/// peak `1 - e^-theta`; `--delay` overrides the file's; `--delay 0` on a loop file without one is
/// byte for byte the run without the flag.
#[test]
fn simulate_takes_a_delay() {
    let dir = tempfile::tempdir().unwrap();
    let r = write(dir.path(), "r.toml", RELAY);
    for (extra, theta) in [(None, 0.5), (Some("0.3"), 0.3)] {
        let mut args = vec!["simulate", "--loop", &r, "--t-end", "60", "--rtol", "1e-12"];
        if let Some(d) = extra {
            args.extend(["--delay", d]);
        }
        args.extend(["--format", "json"]);
        let out = dfstab(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let lp = &v["loops"][0];
        assert_eq!(lp["loop"]["delay"], theta);
        let res = &lp["runs"][0]["result"];
        assert_eq!(res["outcome"], "limit_cycle");
        let p = 2.0 * (2.0 * f64::exp(theta) - 1.0).ln();
        let period = res["period"].as_f64().unwrap();
        assert!((period / p - 1.0).abs() < 1e-9, "{period} vs {p}");
        let peak = res["peak"].as_f64().unwrap();
        assert!(
            (peak / (1.0 - f64::exp(-theta)) - 1.0).abs() < 1e-9,
            "{peak}"
        );
    }
    let sat = write(
        dir.path(),
        "s.toml",
        "[linear]\nnum = [10.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n",
    );
    let a = dfstab(&["simulate", "--loop", &sat, "--t-end", "50"]);
    let b = dfstab(&["simulate", "--loop", &sat, "--t-end", "50", "--delay", "0"]);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
}

/// `margins --time` (issue 23): the time-domain margins of `4/(s (s + 1)(s + 3))` with a
/// saturation the disturbance never reaches bracket the linear ones (gain factor 3; 300 s runs
/// place the margins on the safe side: the factor within 1 %, the delay within 3 %), and `time` is `null` without the flag.
#[test]
fn margins_time_brackets_the_linear_margins() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(
        dir.path(),
        "m.toml",
        "[linear]\nnum = [4.0]\nden = [1.0, 4.0, 3.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nlimit = 10.0\n",
    );
    let json = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "margins",
            "--loop",
            &f,
            "--amplitude",
            "0.05",
            "--format",
            "json",
        ];
        args.extend(extra);
        let out = dfstab(&args);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let v = json(&["--time", "--factor-max", "50"]);
    let m = &v["loops"][0]["margins"][0];
    let up = &m["time"]["gain_up"];
    assert_eq!(up["result"], "bracket", "{up}");
    let g = up["value"].as_f64().unwrap();
    assert!(g < 3.0 && g > 0.98 * 3.0, "{g}");
    assert!(up["settles"].as_f64().unwrap() < up["unsettled"].as_f64().unwrap());
    let dm = m["linear"]["delay_margin"]["Extra"]["delay"]
        .as_f64()
        .unwrap();
    let d = m["time"]["delay"]["value"].as_f64().unwrap();
    assert!(d < dm && d > 0.96 * dm, "{d} vs {dm}");
    assert_eq!(m["time"]["gain_down"]["result"], "settles_to_bound");
    let v = json(&[]);
    assert!(v["loops"][0]["margins"][0]["time"].is_null());
}

/// `attractor` without a delay is the study it was before it took one (issue 23: a zero
/// delay is no delay): its JSON, with and without `--delay 0`, equals the fixture the binary
/// wrote before (`attractor --time 200 --transient 50 --format json` on the paper's loop and
/// on the saturation loop below: fixtures/attractor_undelayed.json). The delayed relay's study
/// is periodic with the closed-form period `2 ln(2 e^theta - 1)` to 1e-9, its exponents those
/// of the return map with the history on 24 nodes; a negative delay is refused naming `delay`.
#[test]
fn attractor_takes_a_delay_and_is_unchanged_without_one() {
    let dir = tempfile::tempdir().unwrap();
    let sat = write(dir.path(), "s.toml", SATURATION);
    let fixture: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures/attractor_undelayed.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let base = [
        "attractor",
        "--time",
        "200",
        "--transient",
        "50",
        "--format",
        "json",
    ];
    for (key, extra) in [("paper", vec![]), ("loop", vec!["--loop", sat.as_str()])] {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(&extra);
        assert_eq!(json(&args), fixture[key], "{args:?}");
        args.extend(["--delay", "0"]);
        assert_eq!(json(&args), fixture[key], "{args:?}");
    }
    let r = write(dir.path(), "r.toml", RELAY);
    let relay = [
        "attractor",
        "--loop",
        &r,
        "--time",
        "40",
        "--transient",
        "10",
    ];
    let v = json(&[&relay[..], &["--format", "json"]].concat());
    let l = &v["loops"][0];
    assert_eq!(l["loop"]["delay"], 0.5);
    let st = &l["attractor"];
    assert_eq!(st["classification"]["kind"], "periodic", "{st}");
    let p = 2.0 * (2.0 * 0.5f64.exp() - 1.0).ln();
    let period = st["settled"]["period"].as_f64().unwrap();
    assert!((period - p).abs() < 1e-9 * p, "{period} vs {p}");
    assert_eq!(st["lyapunov"]["history_nodes"], 24);
    assert!(st["lyapunov"]["tangent"].as_f64().unwrap() < 0.0, "{st}");
    let out = dfstab(&relay);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("with a delay of 0.5 s"), "{text}");
    assert!(text.contains("on 24 Chebyshev nodes"), "{text}");
    assert_bad(&["attractor", "--delay", "-0.1"], "delay");
}

/// `--history FILE.csv` (issue 23: "a constant initial history by default, or one given by the
/// user") gives the JSON of the same history written in the loop file, byte for byte (a vehicle
/// loop in degrees, a general loop in the element's units; `simulate` and `orbit`), and is
/// refused as a loop file's history is: the wrong column, samples not covering the delay, no
/// delay, a malformed line, each naming `history`. About 1 s in release.
#[test]
fn history_file_equals_the_loop_files_history() {
    let dir = tempfile::tempdir().unwrap();
    let vehicle =
        "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 35.0\ndelay = 0.02\n\
                   HISTORY[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 45.0\n";
    let in_file = write(
        dir.path(),
        "vh.toml",
        &vehicle.replace(
            "HISTORY",
            "history = { t = [-0.02, -0.01, 0.0], value_deg = [0.0, 1.5, 0.5] }\n",
        ),
    );
    let bare = write(dir.path(), "v.toml", &vehicle.replace("HISTORY", ""));
    let deg = write(
        dir.path(),
        "deg.csv",
        "# beta_c before the start\nt,value_deg\n-0.02,0.0\n-0.01,1.5\n\n0.0,0.5\n",
    );
    let run = ["simulate", "--t-end", "30", "--format", "json"];
    let want = dfstab(&[&run[..], &["--loop", &in_file]].concat());
    let got = dfstab(&[&run[..], &["--loop", &bare, "--history", &deg]].concat());
    assert!(want.status.success(), "{want:?}");
    assert_eq!(got.stdout, want.stdout);
    let v: serde_json::Value = serde_json::from_slice(&got.stdout).unwrap();
    assert!(v["loops"][0]["loop"].get("history").is_some(), "{v}");
    // The paper's flags with --delay take it too (columns in either order).
    let swapped = write(
        dir.path(),
        "swapped.csv",
        "value_deg,t\n0.0,-0.02\n1.5,-0.01\n0.5,0.0\n",
    );
    let flags = [
        "--a0",
        "20",
        "--a1",
        "35",
        "--xi",
        "0.4",
        "--wn",
        "2",
        "--beta-limit",
        "45",
        "--delay",
        "0.02",
        "--history",
        &swapped,
    ];
    assert_eq!(dfstab(&[&run[..], &flags].concat()).stdout, want.stdout);

    // A general loop: the element's input, column `value`; `orbit` starts its first run from it.
    let general = SATURATION.replace("gain = 12.0\n", "gain = 12.0\ndelay = 0.1\n");
    let g_in = write(
        dir.path(),
        "gh.toml",
        &general.replace(
            "delay = 0.1\n",
            "delay = 0.1\nhistory = { t = [-0.1, -0.05, 0.0], value = [0.0, 0.5, 0.2] }\n",
        ),
    );
    let g_bare = write(dir.path(), "g.toml", &general);
    let val = write(
        dir.path(),
        "val.csv",
        "t,value\n-0.1,0.0\n-0.05,0.5\n0.0,0.2\n",
    );
    for cmd in [
        &["simulate", "--t-end", "30"][..],
        &["orbit", "--t-end", "60"][..],
    ] {
        let a = dfstab(&[cmd, &["--format", "json", "--loop", &g_in]].concat());
        let b = dfstab(
            &[
                cmd,
                &["--format", "json", "--loop", &g_bare, "--history", &val],
            ]
            .concat(),
        );
        assert!(a.status.success(), "{cmd:?}: {a:?}");
        assert_eq!(a.stdout, b.stdout, "{cmd:?}");
    }

    // Refusals, one line naming `history`.
    assert_bad(&["simulate", "--loop", &bare, "--history", &val], "history");
    assert_bad(
        &["simulate", "--loop", &g_bare, "--history", &deg],
        "history",
    );
    let short = write(dir.path(), "short.csv", "t,value\n-0.05,0.0\n0.0,0.2\n");
    assert_bad(
        &["simulate", "--loop", &g_bare, "--history", &short],
        "history",
    );
    assert_bad(
        &[
            "simulate",
            "--loop",
            &write(dir.path(), "nodelay.toml", SATURATION),
            "--history",
            &val,
        ],
        "history",
    );
    let broken = write(
        dir.path(),
        "broken.csv",
        "t,value\n-0.1,0.0\n-0.05,x\n0.0,0.2\n",
    );
    assert_bad(
        &["attractor", "--loop", &g_bare, "--history", &broken],
        "history",
    );
    let extra = write(
        dir.path(),
        "extra.csv",
        "t,value,w\n-0.1,0.0,1\n0.0,0.2,1\n",
    );
    assert_bad(
        &["orbit", "--loop", &g_bare, "--history", &extra],
        "history",
    );
    assert_bad(
        &[
            "simulate",
            "--loop",
            &g_bare,
            "--history",
            &dir.path().join("missing.csv").to_string_lossy(),
        ],
        "missing.csv",
    );
}
