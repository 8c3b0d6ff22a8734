//! The bad-input corpus of `bad_input.rs`: its fixtures (vehicle, loop and study files good and
//! bad, a directory, a regular file, a folder holding a foreign file) and the invocations with the
//! word each message must contain.

use std::path::Path;

use super::{common, MAX};

/// The fixtures: vehicle files good and bad, a directory, a regular file, a folder holding a
/// foreign file.
pub fn fixtures(dir: &Path) {
    let template = String::from_utf8(common::dfstab(&["vehicle", "--template"]).stdout).unwrap();
    let w = |name: &str, text: &[u8]| std::fs::write(dir.join(name), text).unwrap();
    w("empty.toml", b"");
    w("bad.toml", b"x = [\n");
    w("bin.toml", b"\x00\x01\xff\xfe garbage \x7f");
    let mut huge = template.clone();
    while huge.len() <= (1 << 20) {
        huge.push_str("# padding to make the file larger than the 1 MiB input limit\n");
    }
    w("huge.toml", huge.as_bytes());
    w(
        "nan.toml",
        template
            .replace("pitch_damping = -2.655e-2", "pitch_damping = nan")
            .as_bytes(),
    );
    w(
        "unknown.toml",
        format!("{template}\ncontrol_momnet = 1.0\n").as_bytes(),
    );
    w(
        "missing-key.toml",
        template
            .replace("control_moment =", "# control_moment =")
            .as_bytes(),
    );
    let cm = template
        .lines()
        .map(|l| {
            if l.starts_with("control_moment") {
                "control_moment = 0.0".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    w("cm0.toml", cm.as_bytes());
    w(
        "string.toml",
        template
            .replace("pitch_damping = -2.655e-2", "pitch_damping = \"low\"")
            .as_bytes(),
    );
    // Loop files (issue 10's --loop): a good one to break, and broken ones.
    let lp = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";
    w("loop.toml", lp.as_bytes());
    w("loop-typo.toml", lp.replace("limit", "limt").as_bytes());
    w(
        "loop-delay.toml",
        lp.replace("gain = 12.0\n", "gain = 12.0\ndelay = 0.1\n")
            .as_bytes(),
    );
    w(
        "loop-improper.toml",
        lp.replace("num = [1.0]", "num = [1.0, 0.0, 0.0, 0.0, 0.0]")
            .as_bytes(),
    );
    w(
        "loop-nan.toml",
        lp.replace("limit = 1.0", "limit = nan").as_bytes(),
    );
    w(
        "loop-kind.toml",
        lp.replace("saturation", "saturator").as_bytes(),
    );
    w(
        "loop-relay.toml",
        lp.replace("\"saturation\"\nlimit = 1.0", "\"relay\"")
            .as_bytes(),
    );
    // An engine with a coupling that does not exist (the key takes "sine" or "identity").
    w(
        "loop-coupling.toml",
        lp.replace(
            "\"saturation\"\nlimit = 1.0",
            "\"engine\"\nxi = 0.4\nwn = 2.0\ncoupling = \"cosine\"",
        )
        .as_bytes(),
    );
    let mut big = lp.to_string();
    while big.len() <= (1 << 20) {
        big.push_str("# padding to make the file larger than the 1 MiB input limit\n");
    }
    w("loop-huge.toml", big.as_bytes());
    // Study files (issue 13): a good one to break.
    let st = STUDY;
    w("study.toml", st.as_bytes());
    w(
        "study-typo.toml",
        st.replace("wn = 3.0", "wn = 3.0\nwm = 3.0").as_bytes(),
    );
    w(
        "study-empty-range.toml",
        st.replace(
            "a1 = [6.0, 20.0]",
            "a1 = { from = 6.0, to = 20.0, count = 0 }",
        )
        .as_bytes(),
    );
    w(
        "study-empty-list.toml",
        st.replace("a0 = [5.0]", "a0 = []").as_bytes(),
    );
    w(
        "study-no-bounds.toml",
        st.replace("low = -0.2\n", "").as_bytes(),
    );
    w(
        "study-bad-param.toml",
        st.replace("\"pitch_stiffness\"", "\"pitch_stifness\"")
            .as_bytes(),
    );
    w(
        "study-physical-param.toml",
        st.replace("\"pitch_stiffness\"", "\"mass\"").as_bytes(),
    );
    w(
        "study-no-condition.toml",
        st.split("[[condition]]").next().unwrap().as_bytes(),
    );
    w(
        "study-missing-csv.toml",
        format!(
            "conditions = \"nowhere.csv\"\n{}",
            st.split("[[condition]]").next().unwrap()
        )
        .as_bytes(),
    );
    w(
        "study-nan.toml",
        st.replace("xi = 0.4", "xi = nan").as_bytes(),
    );
    // Issue 22 items 9 and 16: the same limits at every entry point, with the key and line.
    w(
        "loop-engine-wn.toml",
        lp.replace(
            "\"saturation\"\nlimit = 1.0",
            "\"engine\"\nxi = 0.4\nwn = 2e6",
        )
        .as_bytes(),
    );
    w(
        "loop-neg-limit.toml",
        lp.replace("limit = 1.0", "limit = -1.0").as_bytes(),
    );
    let vl = "[vehicle]\npreset = \"max-q\"\n[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\n";
    w("vehicle-loop.toml", vl.as_bytes());
    w(
        "vehicle-a0.toml",
        vl.replace("a0 = 20.0", "a0 = -20.0").as_bytes(),
    );
    w(
        "vehicle-a1.toml",
        vl.replace("a1 = 12.0", "a1 = 0").as_bytes(),
    );
    w(
        "vehicle-wn.toml",
        vl.replace("wn = 2.0", "wn = 2e6").as_bytes(),
    );
    let modes = "[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n";
    w(
        "vehicle-401.toml",
        vl.replace("[autopilot]", &format!("{}[autopilot]", modes.repeat(401)))
            .as_bytes(),
    );
    w(
        "study-wn.toml",
        st.replace("wn = 3.0", "wn = 1000.0").as_bytes(),
    );
    w(
        "study-a0.toml",
        st.replace("a0 = [5.0]", "a0 = [-20.0]").as_bytes(),
    );
    w("plain-file", b"not a folder");
    std::fs::create_dir(dir.join("a-dir")).unwrap();
    std::fs::create_dir(dir.join("foreign")).unwrap();
    w("foreign/notes.txt", b"the user's own file");
}

/// The good study file that the study fixtures break.
pub const STUDY: &str = "name = \"s\"\n[engine]\nxi = 0.4\nwn = 3.0\nbeta_limit_deg = 45.0\n[gains]\na0 = [5.0]\na1 = [6.0, 20.0]\n[dispersions]\nmethod = \"corners\"\n[[dispersion]]\nparameter = \"pitch_stiffness\"\ndistribution = \"uniform\"\nlow = -0.2\nhigh = 0.2\n[[condition]]\ntime = 1.0\nvehicle = { normal_damping = -8.955e-3, normal_attitude = 1036.0, normal_attitude_rate = -6.92, control_force = 42.7, pitch_normal_rate = -9.764e-6, pitch_stiffness = -0.1992, pitch_damping = -2.655e-2, control_moment = 7.29e-2 }\n";

/// The corpus: arguments (`@NAME` is the fixture NAME) and a word the message must contain.
pub fn corpus() -> Vec<(Vec<&'static str>, &'static str)> {
    let c: Vec<(&[&str], &str)> = vec![
        // top level
        (&["frobnicate"], "frobnicate"),
        (&["--bogus"], "--bogus"),
        // vehicle: the file
        (&["vehicle", "--vehicle", "@missing.toml"], "missing.toml"),
        (&["vehicle", "--vehicle", "@a-dir"], "directory"),
        (&["vehicle", "--vehicle", "@empty.toml"], "missing key"),
        (&["vehicle", "--vehicle", "@bad.toml"], "cannot parse"),
        (&["vehicle", "--vehicle", "@bin.toml"], "UTF-8"),
        (&["vehicle", "--vehicle", "@huge.toml"], "1 MiB"),
        (&["vehicle", "--vehicle", "/dev/zero"], "1 MiB"),
        (&["vehicle", "--vehicle", "@nan.toml"], "pitch_damping"),
        (&["vehicle", "--vehicle", "@unknown.toml"], "control_momnet"),
        (
            &["vehicle", "--vehicle", "@missing-key.toml"],
            "control_moment",
        ),
        (&["vehicle", "--vehicle", "@cm0.toml"], "control_moment"),
        (&["vehicle", "--vehicle", "@string.toml"], "pitch_damping"),
        (&["vehicle", "--vehicle"], "--vehicle"),
        (&["vehicle", "--show", "--template"], "--template"),
        (&["vehicle", "--show", "--format", "xml"], "xml"),
        // linear: lists and values
        (&["linear", "--xi", "abc"], "abc"),
        (&["linear", "--xi", ""], "empty"),
        (&["linear", "--xi", "0.4,"], "empty item"),
        (&["linear", "--a0", "5:1:1"], "stop must be >= start"),
        (&["linear", "--a0", "1:5:0"], "step must be > 0"),
        (&["linear", "--a0", "1:5:-1"], "step must be > 0"),
        (&["linear", "--a0", "1:2"], "start:stop:step"),
        (&["linear", "--a0", "nan"], "nan"),
        (&["linear", "--a0", "inf"], "inf"),
        (&["linear", "--a0", "-inf"], "-inf"),
        (&["linear", "--xi", "-1e-9"], "xi"),
        (&["linear", "--xi", "-0.4"], "xi"),
        (&["linear", "--wn", "0"], "wn"),
        (&["linear", "--wn", "-2"], "wn"),
        (&["linear", "--a0", "0"], "a0"),
        (&["linear", "--a0", "1e308"], "a0"),
        (&["linear", "--a0", "0:1e300:1e-300"], "limit"),
        (
            &["linear", "--xi", "0.1:0.9:1e-4", "--wn", "1:5:1e-3"],
            "over the limit",
        ),
        (&["linear", "--vehicle", "@bad.toml"], "cannot parse"),
        // gain-phase
        (&["gain-phase", "--points", "0"], "points"),
        (&["gain-phase", "--points", "1"], "points"),
        (&["gain-phase", "--points", "-5"], "-5"),
        (&["gain-phase", "--points", MAX], "over the limit"),
        (
            &["gain-phase", "--points", "18446744073709551616"],
            "points",
        ),
        (&["gain-phase", "--points", "1e9"], "1e9"),
        (&["gain-phase", "--w-min", "0"], "w-min"),
        (&["gain-phase", "--w-min", "10", "--w-max", "1"], "w-max"),
        (&["gain-phase", "--w-max", "inf"], "w-max"),
        (&["gain-phase", "--a1", "-3"], "a1"),
        (&["gain-phase", "--a1", "0"], "a1"),
        (&["gain-phase", "--a0", "nan"], "a0"),
        (
            &["gain-phase", "--points", "10000000", "--a1", "1:100:1"],
            "over the limit",
        ),
        (&["gain-phase", "--vehicle", "@empty.toml"], "missing key"),
        // root-locus
        (&["root-locus", "--points", "1"], "points"),
        (&["root-locus", "--points", "0"], "points"),
        (&["root-locus", "--points", MAX], "over the limit"),
        (&["root-locus", "--a1-max", "0"], "a1-max"),
        (&["root-locus", "--a1-max", "-inf"], "a1-max"),
        (&["root-locus", "--a1-max", "nan"], "a1-max"),
        (&["root-locus", "--xi", "10"], "xi"),
        // simulate
        (&["simulate", "--t-end", "0"], "t_end"),
        (&["simulate", "--t-end", "-1"], "t_end"),
        (&["simulate", "--t-end", "1e308"], "over the limit"),
        (&["simulate", "--t-end", "inf"], "t_end"),
        (&["simulate", "--t-end", "nan"], "t_end"),
        (&["simulate", "--rtol", "0"], "rtol"),
        (&["simulate", "--rtol", "-1e-10"], "rtol"),
        (
            &["simulate", "--csv", "@h.csv", "--sample-dt", "0"],
            "sample_dt",
        ),
        (
            &["simulate", "--csv", "@h.csv", "--sample-dt", "-0.01"],
            "sample_dt",
        ),
        (
            &["simulate", "--csv", "@h.csv", "--sample-dt", "1e-300"],
            "over the limit",
        ),
        // The linearised cycle overflows: named by its amplitude (sigma) and w.
        (&["simulate", "--near-cycle", "1e308:1e308"], "amplitude"),
        (&["simulate", "--near-cycle", "0:2"], "SIGMA"),
        (&["simulate", "--near-cycle", "1"], "--near-cycle"),
        (&["simulate", "--near-cycle", "1:nan"], "W"),
        (&["simulate", "--disturbance", "gust:3"], "--disturbance"),
        (
            &["simulate", "--disturbance", "attitude-pulse:2:0"],
            "SECONDS",
        ),
        (&["simulate", "--disturbance", "attitude-step:inf"], "DEG"),
        (&["simulate", "--beta-limit", "0"], "beta_limit"),
        (&["simulate", "--beta-limit", "95"], "beta_limit"),
        (&["simulate", "--beta-limit", "-inf"], "beta_limit"),
        (&["simulate", "--window-fraction", "0"], "window_fraction"),
        (&["simulate", "--window-fraction", "1.5"], "window_fraction"),
        (&["simulate", "--cycle-tol", "0"], "cycle_tol"),
        (&["simulate", "--csv", "@a-dir"], "directory"),
        (&["simulate", "--csv", "@plain-file/x.csv"], "--csv"),
        (&["simulate", "--csv", ""], "--csv"),
        (&["simulate", "--csv", "@no-such-dir/h.csv"], "--csv"),
        (&["simulate", "--xi", "-0.1"], "xi"),
        (&["simulate", "--a1", "nan"], "a1"),
        (&["simulate", "--beta-init-deg", "100"], "beta_init_deg"),
        (&["simulate", "--vehicle", "@cm0.toml"], "control_moment"),
        (&["simulate", "--format", "yaml"], "yaml"),
        // Over the engine element's own range (wn <= 1e6 rad/s) before any run-length limit.
        (&["simulate", "--wn", "1e12"], "wn"),
        // orbit
        (&["orbit", "--tol", "0"], "tol"),
        (&["orbit", "--rtol", "-1"], "rtol"),
        (&["orbit", "--rtol", "0.05"], "rtol"), // the one range [1e-14, 1e-2), before the run
        (&["orbit", "--t-end", "0"], "t_end"),
        (&["orbit", "--t-end", "1e12"], "over the limit"),
        (&["orbit", "--near-cycle", "0:0"], "SIGMA"),
        (&["orbit", "--from", "df"], "--continue"),
        (
            &["orbit", "--continue", "30:40", "--from", "bogus"],
            "bogus",
        ),
        (&["orbit", "--wn", "0"], "wn"),
        (&["orbit", "--a0", "-inf"], "a0"),
        (&["orbit", "--vehicle", "@bin.toml"], "UTF-8"),
        // attractor
        (&["attractor", "--time", "0"], "time"),
        (&["attractor", "--time", "nan"], "time"),
        (&["attractor", "--transient", "-1"], "transient"),
        (&["attractor", "--rtol", "1"], "rtol"),
        (&["attractor", "--rtol", "1e-15"], "rtol"),
        (&["attractor", "--time", "1e9"], "over the limit"),
        (&["attractor", "--theta0-deg", "inf"], "theta0"),
        (&["attractor", "--beta-limit", "100"], "beta_limit"),
        (&["attractor", "--wn", "0"], "wn"),
        (&["attractor", "--format", "yaml"], "yaml"),
        (&["attractor", "--vehicle", "@bin.toml"], "UTF-8"),
        (
            &[
                "attractor",
                "--time",
                "10",
                "--return-map",
                "@no-such-dir/r.csv",
            ],
            "--return-map",
        ),
        // verify
        (&["verify", "--a1", "0"], "a1"),
        (&["verify", "--a1", "-1"], "a1"),
        (&["verify", "--points-per-branch", "0"], "points-per-branch"),
        (&["verify", "--points-per-branch", "-1"], "-1"),
        (&["verify", "--cycle", "35:1:2:maybe"], "stable or unstable"),
        (&["verify", "--cycle", "35:1:2"], "A1:SIGMA:W"),
        (&["verify", "--cycle", "0:1:2:stable"], "cycle a1"),
        (&["verify", "--cycle", "35:-1:2:stable"], "cycle sigma"),
        (&["verify", "--a1", "35", "--t-end", "0"], "t-end"),
        (
            &["verify", "--a1", "35", "--t-end", "1e12"],
            "over the limit",
        ),
        (&["verify", "--stable-t-end", "0"], "stable-t-end"),
        (&["verify", "--threshold-t-end", "-5"], "threshold-t-end"),
        (&["verify", "--wn", "1e6"], "wn"),
        (
            &["verify", "--a0", "1:1000:1", "--wn", "1:10:0.1"],
            "over the limit",
        ),
        (&["verify", "--a1", "1:10000:1"], "over the limit"),
        (&["verify", "--rel-tol", "0"], "rel-tol"),
        (&["verify", "--points-per-branch", MAX], "over the limit"),
        (&["verify", "--a1", ""], "empty"),
        // df
        (&["df", "--omega-ratio", "1"], "--sigma"),
        (&["df", "--sigma", "1"], "--omega-ratio"),
        (&["df", "--omega-ratio", "0", "--sigma", "1"], "omega"),
        (&["df", "--omega-ratio", "-1", "--sigma", "1"], "omega"),
        (&["df", "--omega-ratio", "1", "--sigma", "0"], "sigma"),
        (&["df", "--omega-ratio", "1", "--sigma", "-inf"], "-inf"),
        (&["df", "--omega-ratio", "1", "--sigma", "nan"], "nan"),
        (
            &["df", "--omega-ratio", "0:1:1e-6", "--sigma", "0:1:1e-6"],
            "over the limit",
        ),
        (
            &[
                "df",
                "--omega-ratio",
                "0.1:10:0.01",
                "--sigma",
                "0.1:10:0.01",
                "--all-branches",
            ],
            "over the limit",
        ),
        (
            &[
                "df",
                "--omega-ratio",
                "1",
                "--sigma",
                "1",
                "--beta-limit",
                "0",
            ],
            "beta",
        ),
        (
            &[
                "df",
                "--omega-ratio",
                "1",
                "--sigma",
                "1",
                "--beta-limit",
                "91",
            ],
            "beta",
        ),
        (
            &["df", "--omega-ratio", "1", "--sigma", "1", "--xi", "1"],
            "xi",
        ),
        (
            &[
                "df",
                "--omega-ratio",
                "1e-12",
                "--sigma",
                "1",
                "--all-branches",
            ],
            "omega-ratio",
        ),
        (
            &[
                "df",
                "--omega-ratio",
                "1",
                "--sigma",
                "1",
                "--method",
                "fast",
            ],
            "fast",
        ),
        (
            &["df", "--nonlinearity", "saturation", "--amplitude", "1"],
            "--limit",
        ),
        (
            &[
                "df",
                "--nonlinearity",
                "relay",
                "--amplitude",
                "1",
                "--limit",
                "1",
            ],
            "--limit",
        ),
        (
            &[
                "df",
                "--nonlinearity",
                "saturation",
                "--amplitude",
                "0",
                "--limit",
                "1",
            ],
            "amplitude",
        ),
        (
            &[
                "df",
                "--nonlinearity",
                "saturation",
                "--amplitude",
                "-1",
                "--limit",
                "1",
            ],
            "amplitude",
        ),
        (
            &["df", "--nonlinearity", "warp", "--amplitude", "1"],
            "warp",
        ),
        (&["df", "--nonlinearity", "sine"], "--amplitude"),
        (
            &[
                "df",
                "--nonlinearity",
                "dead-zone",
                "--amplitude",
                "1",
                "--limit",
                "-1",
            ],
            "limit",
        ),
        // actuator
        (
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
        ),
        (
            &[
                "actuator",
                "--omega-ratio",
                "1",
                "--sigma",
                "1",
                "--points",
                MAX,
            ],
            "points",
        ),
        (&["actuator", "--omega-ratio", "0", "--sigma", "1"], "omega"),
        (
            &[
                "actuator",
                "--omega-ratio",
                "1",
                "--sigma",
                "1.1",
                "--xi",
                "0.005",
            ],
            "`xi`",
        ),
        (
            &["actuator", "--omega-ratio", "1e-300", "--sigma", "1"],
            "omega-ratio",
        ),
        (
            &["actuator", "--omega-ratio", "1", "--sigma", "inf"],
            "sigma",
        ),
        (
            &["actuator", "--omega-ratio", "1", "--sigma", "-1"],
            "sigma",
        ),
        (
            &[
                "actuator",
                "--omega-ratio",
                "1",
                "--xi",
                "0",
                "--sigma",
                "1",
            ],
            "xi",
        ),
        (&["actuator", "--sigma", "1"], "--omega-ratio"),
        (&["actuator", "--omega-ratio", "x", "--sigma", "1"], "x"),
        // limit-cycles
        (&["limit-cycles", "--wn", "1e6"], "wn"),
        (
            &["limit-cycles", "--a1", "1:100000:1", "--a0", "1:100:1"],
            "over the limit",
        ),
        (&["limit-cycles", "--xi", "0"], "xi"),
        (&["limit-cycles", "--beta-limit", "0"], "beta"),
        (&["limit-cycles", "--a1", "-1"], "a1"),
        (&["limit-cycles", "--wn", "0"], "wn"),
        // Issue 22 item 5 (fuzz/README.md): an every-branch table of a fast engine ran for
        // over 100 s; refused at once by its steady-state scans (a work limit).
        (
            &[
                "limit-cycles",
                "--beta-limit",
                "1e-12",
                "--wn",
                "37.297",
                "--xi",
                "0.27448",
                "--a0",
                "27.45",
                "--a1",
                "27.45",
                "--all-branches",
            ],
            "wn = 37.297",
        ),
        (&["limit-cycles", "--a0", ""], "empty"),
        (&["limit-cycles", "--vehicle", "@nan.toml"], "pitch_damping"),
        // boundaries
        (&["boundaries", "--wn", "1e6"], "wn"),
        (&["boundaries", "--a0", "1:10000:1"], "over the limit"),
        (&["boundaries", "--a1-max", "0"], "a1"),
        (&["boundaries", "--xi", "2"], "xi"),
        (&["boundaries", "--beta-limit", "100"], "beta"),
        // report: checked before any computing
        (
            &["report", "--quiet", "--out", "@plain-file/r"],
            "cannot create output directory",
        ),
        (
            &["report", "--quiet", "--out", "@plain-file"],
            "not a directory",
        ),
        (
            &["report", "--quiet", "--out", "@foreign"],
            "not a report file",
        ),
        (
            &["report", "--quiet", "--out", "@r", "--beta-limit", "120"],
            "beta-limit",
        ),
        (
            &["report", "--quiet", "--out", "@r", "--beta-limit", "nan"],
            "beta-limit",
        ),
        (
            &[
                "report",
                "--quiet",
                "--out",
                "@r",
                "--vehicle",
                "@missing.toml",
            ],
            "vehicle file",
        ),
        (
            &["report", "--quiet", "--out", "@r", "--vehicle", "/dev/zero"],
            "1 MiB",
        ),
        (
            &["report", "--quiet", "--out", "/proc/dfstab-report"],
            "cannot create",
        ),
        (&["report", "--quiet", "--out"], "--out"),
        // --loop FILE
        (
            &["linear", "--loop", "@loop-typo.toml"],
            "unknown key `limt`",
        ),
        (
            &["limit-cycles", "--loop", "@loop-improper.toml"],
            "improper",
        ),
        (&["simulate", "--loop", "@loop-nan.toml"], "finite"),
        (
            &["orbit", "--loop", "@loop-kind.toml"],
            "unknown nonlinearity kind",
        ),
        (&["boundaries", "--loop", "@empty.toml"], "no loop"),
        (
            &["boundaries", "--loop", "@loop.toml", "--exact"],
            "paper's loop only",
        ),
        (&["gain-phase", "--loop", "@bin.toml"], "loop file"),
        (&["verify", "--loop", "@bad.toml"], "loop file line"),
        (
            &["root-locus", "--loop", "@loop-huge.toml"],
            "larger than the limit",
        ),
        (&["df", "--loop", "@loop.toml", "--amplitude", "1"], "--w"),
        (
            &["limit-cycles", "--loop", "@loop-coupling.toml"],
            "coupling",
        ),
        (&["linear", "--loop", "@loop-relay.toml"], "small-signal"),
        (&["linear", "--loop", "@a-dir"], "directory"),
        (&["linear", "--loop", "@no-such.toml"], "cannot read"),
        // report --loop FILE: checked before any computing, nothing left behind
        (
            &[
                "report",
                "--quiet",
                "--out",
                "@r",
                "--loop",
                "@loop-typo.toml",
            ],
            "unknown key `limt`",
        ),
        (
            &[
                "report",
                "--quiet",
                "--out",
                "@r",
                "--loop",
                "@loop.toml",
                "--gain-max",
                "0",
            ],
            "gain-max",
        ),
        (
            &[
                "report",
                "--quiet",
                "--out",
                "@r",
                "--loop",
                "@loop.toml",
                "--gain",
                "nan",
            ],
            "gain",
        ),
        (
            &[
                "report",
                "--quiet",
                "--out",
                "@r",
                "--loop",
                "@loop.toml",
                "--vehicle",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &["report", "--quiet", "--out", "@r", "--gain-max", "3"],
            "--loop",
        ),
        (&["linear", "--loop", "/dev/zero"], "larger than the limit"),
        (
            &["simulate", "--loop", "@loop.toml", "--a1", "3"],
            "vehicle loop",
        ),
        (
            &["simulate", "--loop", "@loop.toml", "--t-end", "1e300"],
            "t-end",
        ),
        (
            &[
                "limit-cycles",
                "--loop",
                "@loop.toml",
                "--gain",
                "0:1000000:1",
            ],
            "over the limit",
        ),
        (
            &["verify", "--loop", "@loop.toml", "--rel-tol", "-1"],
            "rel-tol",
        ),
        (&["loop", "--show", "@loop-typo.toml"], "limt"),
        // study and merge (issue 13)
        (&["study", "@study-typo.toml", "--out", "o"], "wm"),
        (&["study", "@study-empty-range.toml", "--out", "o"], "a1"),
        (&["study", "@study-empty-list.toml", "--out", "o"], "a0"),
        (&["study", "@study-no-bounds.toml", "--out", "o"], "low"),
        (
            &["study", "@study-bad-param.toml", "--out", "o"],
            "pitch_stifness",
        ),
        (
            &["study", "@study-physical-param.toml", "--out", "o"],
            "mass",
        ),
        (
            &["study", "@study-no-condition.toml", "--out", "o"],
            "flight conditions",
        ),
        (
            &["study", "@study-missing-csv.toml", "--out", "o"],
            "nowhere.csv",
        ),
        (&["study", "@study-nan.toml", "--out", "o"], "xi"),
        (&["study", "@missing.toml", "--out", "o"], "missing.toml"),
        (&["study", "@a-dir", "--out", "o"], "directory"),
        (
            &["study", "@study.toml", "--out", "o", "--shard", "0/3"],
            "--shard",
        ),
        (
            &["study", "@study.toml", "--out", "o", "--shard", "4/3"],
            "--shard",
        ),
        (
            &["study", "@study.toml", "--out", "o", "--shard", "x"],
            "--shard",
        ),
        (
            &["study", "@study.toml", "--out", "@plain-file"],
            "plain-file",
        ),
        (&["merge", "@a-dir"], "shards"),
        (
            &["vehicle", "--from-physical", "@missing.toml"],
            "missing.toml",
        ),
        (
            &["vehicle", "--from-physical", "@study.toml"],
            "physical data",
        ),
        (&["report", "--quiet", "--out", "."], "cannot be replaced"),
        // Issue 22 item 8: --vehicle beside --loop is refused (before the vehicle file is read,
        // even one that does not exist), on every command that takes both.
        (
            &[
                "linear",
                "--loop",
                "@loop.toml",
                "--vehicle",
                "@missing.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "limit-cycles",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "boundaries",
                "--vehicle",
                "@study.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "gain-phase",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "root-locus",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "simulate",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "orbit",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        (
            &[
                "verify",
                "--vehicle",
                "@missing.toml",
                "--loop",
                "@loop.toml",
            ],
            "cannot be used with",
        ),
        // Issue 22 item 9: the engine's wn <= 50 rad/s, a0 > 0 and a1 > 0 at every entry point:
        // flags,
        (&["limit-cycles", "--wn", "100"], "(0, 50]"),
        (&["linear", "--wn", "2e6"], "wn"),
        (&["gain-phase", "--wn", "2e6"], "wn"),
        (&["root-locus", "--a0", "-20"], "a0"),
        (&["linear", "--a0", "-20"], "a0"),
        (&["limit-cycles", "--a1", "0"], "a1"),
        (&["loop", "--show", "--wn", "2e6"], "wn"),
        (&["df", "--w", "1", "--sigma", "1", "--wn", "1000"], "wn"),
        // loop files (with the key's line),
        (
            &["limit-cycles", "--loop", "@loop-engine-wn.toml"],
            "wn (loop file line 8)",
        ),
        (
            &["simulate", "--loop", "@loop-engine-wn.toml"],
            "wn (loop file line 8)",
        ),
        (
            &["linear", "--loop", "@vehicle-a0.toml"],
            "a0 (loop file line 4)",
        ),
        (
            &["boundaries", "--loop", "@vehicle-a1.toml"],
            "a1 (loop file line 5)",
        ),
        (
            &["orbit", "--loop", "@vehicle-wn.toml"],
            "wn (loop file line 8)",
        ),
        (
            &["linear", "--loop", "@vehicle-loop.toml", "--a0", "0"],
            "a0",
        ),
        (
            &["linear", "--loop", "@loop.toml", "--wn", "2"],
            "vehicle loops only",
        ),
        (
            &["limit-cycles", "--loop", "@loop.toml", "--gain", "nan"],
            "nan",
        ),
        // studies (with the key's line).
        (
            &["study", "@study-wn.toml", "--out", "o"],
            "study file line 4",
        ),
        (
            &["study", "@study-a0.toml", "--out", "o"],
            "study file line 7",
        ),
        // Issue 22 item 16: a negative saturation `limit` under its own name and line; a vehicle
        // with 401 bending modes refused for its order at the first mode, not as `num = inf`.
        (
            &["limit-cycles", "--loop", "@loop-neg-limit.toml"],
            "limit (loop file line 7)",
        ),
        (
            &["loop", "--show", "@vehicle-401.toml"],
            "bending (loop file line 3)",
        ),
        (
            &["report", "--quiet", "--out", "@a-dir/.."],
            "not a report file",
        ),
    ];
    c.into_iter().map(|(a, n)| (a.to_vec(), n)).collect()
}
