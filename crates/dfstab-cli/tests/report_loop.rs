//! `dfstab report --loop FILE` (issue 10): a complete report for the user's loop, a general
//! saturation loop with a type-1 third-order plant and a vehicle loop with a bending mode, whose
//! `results.json` numbers are those of the individual commands (`linear --loop`,
//! `limit-cycles --loop`, `verify --loop`) to 1e-12, the same on 1 and 2 threads, and which an
//! interrupt leaves as it was or complete (the staged folder of `crate::output`).

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::dfstab;

const SAT: &str = "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n";

const VEHICLE: &str = "[vehicle]\npreset = \"max-q\"\n[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 90.0\n";

const FIGURES: [&str; 6] = [
    "looprl",
    "loopgp",
    "loopbode",
    "loopdf",
    "loopcycles",
    "loopsim",
];

fn json(args: &[&str]) -> serde_json::Value {
    let out = dfstab(args);
    assert!(out.status.success(), "{args:?}: {out:?}");
    serde_json::from_slice(&out.stdout).expect("json")
}

fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        out.insert(
            e.file_name().to_string_lossy().into_owned(),
            std::fs::read(e.path()).unwrap(),
        );
    }
    out
}

fn f64_of(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300),
        "{what}: {a} vs {b}"
    );
}

/// Runs the loop report and checks it against the individual commands; returns its files.
fn check_report(dir: &Path, name: &str, text: &str, scale: f64) -> BTreeMap<String, Vec<u8>> {
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, text).unwrap();
    let f = f.to_str().unwrap();
    let out = dir.join(format!("{name}-report"));
    let o = dfstab(&[
        "report",
        "--loop",
        f,
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{o:?}");
    assert!(o.stdout.is_empty() && o.stderr.is_empty(), "{o:?}");
    let all = files(&out);
    let r: serde_json::Value = serde_json::from_slice(&all["results.json"]).unwrap();
    // Every figure, with its three files, listed in results.json and shown in the page.
    let ids: Vec<&str> = r["figures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["id"].as_str().unwrap())
        .collect();
    assert_eq!(ids, FIGURES, "{name}");
    let html = String::from_utf8(all["index.html"].clone()).unwrap();
    for id in &ids {
        for ext in ["svg", "png", "csv"] {
            let k = format!("{id}.{ext}");
            assert!(all.get(&k).is_some_and(|b| b.len() > 100), "{name}: {k}");
        }
        assert!(html.contains(&format!("id=\"fig-{id}\"")), "{name}: {id}");
    }
    assert_eq!(all.len(), 3 * FIGURES.len() + 2, "{name}: {:?}", all.keys());
    // Linear stability: `linear --loop`.
    let lin = json(&["linear", "--loop", f, "--format", "json"]);
    let lin = &lin["loops"][0];
    assert_eq!(r["linear"]["stable"], lin["stable"], "{name}");
    let (a, b) = (
        r["linear"]["crossings"].as_array().unwrap(),
        lin["crossings"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len(), "{name}");
    assert!(!a.is_empty(), "{name}");
    for (x, y) in a.iter().zip(b) {
        close(f64_of(&x["a1"]), f64_of(&y["gain"]), "crossing gain");
        close(f64_of(&x["w"]), f64_of(&y["w"]), "crossing w");
    }
    // Harmonic balance at the loop's gain: `limit-cycles --loop`.
    let lc = json(&["limit-cycles", "--loop", f, "--format", "json"]);
    let lc = &lc["loops"][0];
    let (a, b) = (
        r["case"]["limit_cycles"]["cycles"].as_array().unwrap(),
        lc["cases"][0]["limit_cycles"].as_array().unwrap(),
    );
    assert_eq!(a.len(), b.len(), "{name}");
    assert!(!a.is_empty(), "{name}");
    for (x, y) in a.iter().zip(b) {
        close(
            f64_of(&x["sigma"]) * scale,
            f64_of(&y["amplitude"]),
            "amplitude",
        );
        close(f64_of(&x["w"]), f64_of(&y["w"]), "w");
        assert_eq!(x["stability"], y["stability"]);
    }
    // The command gives the verdict's amplitude in the element's units (the library's `sigma`
    // times the scale).
    let (rv, cv) = (&r["case"]["verdict"], &lc["cases"][0]["verdict"]);
    assert_eq!(rv["kind"], cv["kind"], "{name}");
    if !rv["sigma"].is_null() {
        close(
            f64_of(&rv["sigma"]) * scale,
            f64_of(&cv["amplitude"]),
            "verdict amplitude",
        );
    }
    assert_eq!(rv["w"], cv["w"], "{name}");
    // The time-domain checks: `verify --loop`.
    // At the gains the report verified (without --gain, verify follows the boundary branches).
    let a = r["verify"].as_array().unwrap();
    let mut gains: Vec<String> = a.iter().map(|x| x["gain"].to_string()).collect();
    gains.dedup();
    let gains = gains.join(",");
    let ver = if gains.is_empty() {
        json(&["verify", "--loop", f, "--format", "json"])
    } else {
        json(&["verify", "--loop", f, "--gain", &gains, "--format", "json"])
    };
    let b = ver["loops"][0]["rows"].as_array().unwrap();
    assert_eq!(a.len(), b.len(), "{name}");
    for (x, y) in a.iter().zip(b) {
        close(
            f64_of(&x["predicted_amplitude"]),
            f64_of(&y["predicted_amplitude"]),
            "predicted amplitude",
        );
        assert_eq!(x["verdict"], y["verdict"]);
        if !x["orbit"].is_null() {
            close(
                f64_of(&x["orbit"]["amplitude"]),
                f64_of(&y["orbit"]["amplitude"]),
                "orbit amplitude",
            );
            close(
                f64_of(&x["orbit"]["w"]),
                f64_of(&y["orbit"]["w"]),
                "orbit w",
            );
        }
    }
    // The margins: `margins --time --exact --loop` (the report's settings are the command's
    // defaults).
    let m = json(&[
        "margins", "--time", "--exact", "--loop", f, "--format", "json",
    ]);
    assert_eq!(r["margins"], m["loops"][0]["margins"][0], "{name}");
    assert!(r["margins_note"].is_null(), "{name}");
    let section = html
        .split("<section id=\"margins\">")
        .nth(1)
        .expect("margins section")
        .split("</section>")
        .next()
        .unwrap();
    let kinds = 3 + usize::from(!r["margins"]["linear"].is_null());
    assert!(!r["margins"]["exact"].is_null(), "{name}");
    assert_eq!(
        section.matches("<tr>").count(),
        kinds + 1,
        "{name}: {section}"
    );
    // A run and its exact orbit are drawn.
    let sim = &r["simulation"];
    assert!(sim["run"].as_array().unwrap().len() > 100, "{name}");
    assert!(
        sim["orbit_samples"].as_array().unwrap().len() > 100,
        "{name}"
    );
    all
}

#[test]
fn saturation_loop_report_agrees_with_the_commands() {
    let dir = tempfile::tempdir().unwrap();
    let all = check_report(dir.path(), "sat", SAT, 1.0);
    let r: serde_json::Value = serde_json::from_slice(&all["results.json"]).unwrap();
    // The closed form: the stable cycle of k = 12 at w = sqrt 2 (where L(jw) is real, -1/6 k).
    let c = &r["case"]["limit_cycles"]["cycles"][0];
    assert!((f64_of(&c["w"]) - 2f64.sqrt()).abs() < 1e-9, "{c}");
    assert_eq!(r["verify"][0]["verdict"], "confirmed");
}

#[test]
fn vehicle_loop_report_with_a_bending_mode_agrees_with_the_commands() {
    let dir = tempfile::tempdir().unwrap();
    let all = check_report(dir.path(), "veh", VEHICLE, 90f64.to_radians());
    let r: serde_json::Value = serde_json::from_slice(&all["results.json"]).unwrap();
    assert_eq!(r["summary"]["modes"][0], 1, "{}", r["summary"]);
    // Both cycles of the worked example's gain are checked: the stable one by a run, the
    // unstable one by its threshold and saddle.
    let v = r["verify"].as_array().unwrap();
    assert!(v.iter().any(|x| x["verdict"] == "threshold_found"), "{v:?}");
}

#[test]
fn loop_report_is_byte_identical_on_1_and_2_threads() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("sat.toml");
    std::fs::write(&f, SAT).unwrap();
    let mut seen = Vec::new();
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("r{threads}"));
        let o = Command::new(env!("CARGO_BIN_EXE_dfstab"))
            .args(["report", "--quiet", "--loop", f.to_str().unwrap(), "--out"])
            .arg(&out)
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .unwrap();
        assert!(o.status.success(), "{o:?}");
        seen.push(files(&out));
    }
    assert_eq!(seen[0], seen[1]);
}

#[test]
fn interrupted_loop_report_leaves_the_folder_as_before_or_complete() {
    // A previous complete loop report whose every file differs from the new one; SIGINT once
    // the staging folder holds a few files: the folder is the previous one or the new one, whole.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("veh.toml");
    std::fs::write(&f, VEHICLE).unwrap();
    let base_dir = dir.path().join("base");
    let o = dfstab(&[
        "report",
        "--quiet",
        "--loop",
        f.to_str().unwrap(),
        "--out",
        base_dir.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{o:?}");
    let base = files(&base_dir);
    let out = dir.path().join("r");
    std::fs::create_dir(&out).unwrap();
    let mut previous = BTreeMap::new();
    for (k, v) in &base {
        let mut v = v.clone();
        v.extend_from_slice(b"\n<!-- previous report -->\n");
        std::fs::write(out.join(k), &v).unwrap();
        previous.insert(k.clone(), v);
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(["report", "--quiet", "--loop", f.to_str().unwrap(), "--out"])
        .arg(&out)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let stage = dir.path().join(format!(".r.staging-{}", child.id()));
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(120) {
        if std::fs::read_dir(&stage).is_ok_and(|d| d.count() >= 4)
            || child.try_wait().unwrap().is_some()
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let _ = child.wait();
    let after = files(&out);
    assert!(
        after == previous || after == base,
        "mixed or partial folder: {} files",
        after.len()
    );
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["base", "r", "veh.toml"],
        "files left beside the report"
    );
}
