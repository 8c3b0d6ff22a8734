//! `dfstab report --exact` (issue 11, item 5): the exact figures 12-13 with their files and
//! `results.json` keys, everything of the plain report kept bit for bit, the same bytes on 1
//! and 2 threads, the worked example's exact branch through the `orbit` command's values, and
//! an interrupted run leaving the folder as it was.

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The ids of the figures `--exact` adds.
fn exact_ids() -> Vec<String> {
    let mut v = Vec::new();
    for n in ["12", "13"] {
        for l in ["a", "b", "c", "d", "e"] {
            v.push(format!("exact{n}{l}"));
        }
        v.push(format!("exacterr{n}"));
    }
    v
}

/// Every file of `dir` by name, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

/// Runs `report` (with `extra` arguments) into `out` on `threads` threads.
fn report(out: &Path, extra: &[&str], threads: &str) -> BTreeMap<String, Vec<u8>> {
    let mut args = vec!["report", "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let (o, _) = common::dfstab_in(
        out.parent().unwrap(),
        &args,
        &[("RAYON_NUM_THREADS", threads)],
        Duration::from_secs(1200),
    );
    assert!(o.status.success(), "{o:?}");
    files(out)
}

fn json(f: &BTreeMap<String, Vec<u8>>) -> serde_json::Value {
    serde_json::from_slice(&f["results.json"]).unwrap()
}

/// `report --exact` on 1 and 2 threads and a plain `report`:
/// - the exact run writes every exact figure (SVG, PNG, CSV), `verdict_errors.csv` and the keys
///   `exact_fig12`, `exact_fig13`, `verdict_errors` (one exact curve per `(a0, wn)`, 20 each);
/// - without those keys and the exact figures' entries its `results.json` is the plain
///   report's, value for value, and every other file but `index.html` is byte-identical;
/// - the 1- and 2-thread runs are byte-identical in every file;
/// - at the worked example (a0 20, wn 2, xi 0.4, beta_l 90) an exact branch seeded at a1 = 35
///   starts at the orbit `dfstab orbit --a0 20 --wn 2 --xi 0.4 --a1 35` finds, to 1e-6 in
///   sigma and w;
/// - every wrong-verdict row is an interval `lo < hi` inside the compared range, with
///   verdicts of different kinds, and the CSV has one row per `verdict_errors` entry.
#[test]
fn report_exact_adds_the_exact_figures_and_keeps_the_plain_report() {
    let tmp = tempfile::tempdir().unwrap();
    let one = report(&tmp.path().join("one"), &["--exact"], "1");
    let two = report(&tmp.path().join("two"), &["--exact"], "2");
    let plain = report(&tmp.path().join("plain"), &[], "2");

    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in &one {
        assert!(
            &two[name] == bytes,
            "{name} differs between 1 and 2 threads"
        );
    }

    let ids = exact_ids();
    for id in &ids {
        for ext in ["svg", "png", "csv"] {
            let f = format!("{id}.{ext}");
            assert!(one.get(&f).is_some_and(|b| b.len() > 100), "{f} missing");
            assert!(!plain.contains_key(&f), "{f} in the plain report");
        }
    }
    assert!(one.contains_key("verdict_errors.csv"));
    assert!(!plain.contains_key("verdict_errors.csv"));
    for (name, bytes) in &plain {
        if name != "index.html" && name != "results.json" {
            assert!(&one[name] == bytes, "{name} differs from the plain report");
        }
    }
    let html = String::from_utf8(one["index.html"].clone()).unwrap();
    assert!(html.contains("id=\"exact\"") && html.contains("id=\"verdict-table\""));
    assert!(!String::from_utf8_lossy(&plain["index.html"]).contains("id=\"exact\""));

    let mut ex = json(&one);
    let pl = json(&plain);
    for (k, n) in [("exact_fig12", 20), ("exact_fig13", 20)] {
        let curves = ex[k]["curves"].as_array().unwrap();
        assert_eq!(curves.len(), n, "{k}");
        assert_eq!(ex[k]["verdicts"].as_array().unwrap().len(), n);
    }
    // The worked example against the orbit command.
    let (o, _) = common::dfstab_in(
        tmp.path(),
        &[
            "orbit", "--a0", "20", "--wn", "2", "--xi", "0.4", "--a1", "35", "--format", "json",
        ],
        &[],
        Duration::from_secs(300),
    );
    assert!(o.status.success(), "{o:?}");
    let out: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let orbit = &out["loops"][0]["orbits"][0];
    let (so, wo) = (
        orbit["sigma"].as_f64().unwrap(),
        orbit["w"].as_f64().unwrap(),
    );
    let worked = ex["exact_fig12"]["curves"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["a0"] == 20.0 && c["wn"] == 2.0)
        .unwrap();
    let best = worked["branches"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|b| b["seed"]["a1"] == 35.0)
        .map(|b| {
            let p = &b["branch"]["points"][0];
            let s = p["sigma"].as_f64().unwrap();
            let w = p["orbit"]["w"].as_f64().unwrap();
            (s - so).abs().max((w - wo).abs())
        })
        .fold(f64::INFINITY, f64::min);
    eprintln!("worked example: orbit {so} {wo}, exact branch off by {best:.2e}");
    assert!(best < 1e-6, "{best}");

    // The wrong-verdict rows.
    let errs = ex["verdict_errors"].as_array().unwrap().clone();
    let csv = String::from_utf8(one["verdict_errors.csv"].clone()).unwrap();
    assert_eq!(csv.lines().count(), errs.len() + 1);
    let range = ex["exact_fig12"]["verdict_range"].clone();
    let (lo, hi) = (range[0].as_f64().unwrap(), range[1].as_f64().unwrap());
    for e in &errs {
        let (a, b) = (
            e["lo"]["a1"].as_f64().unwrap(),
            e["hi"]["a1"].as_f64().unwrap(),
        );
        assert!(lo <= a && a < b && b <= hi, "{e}");
        assert_ne!(e["df"]["kind"], e["exact"]["kind"], "{e}");
        assert_eq!(e["agrees"], false);
    }
    eprintln!(
        "{} wrong-verdict intervals, {} resolved",
        errs.len(),
        errs.iter().filter(|e| e["resolved"] == true).count()
    );

    // Everything else as the plain report.
    let obj = ex.as_object_mut().unwrap();
    for k in ["exact_fig12", "exact_fig13", "verdict_errors"] {
        assert!(obj.remove(k).is_some(), "{k} missing");
    }
    let figs = obj["figures"].as_array_mut().unwrap();
    let before = figs.len();
    figs.retain(|f| !ids.iter().any(|id| f["id"] == id.as_str()));
    assert_eq!(before - figs.len(), ids.len());
    assert!(
        ex == pl,
        "results.json without the exact keys differs from the plain report's"
    );
}

/// `report --exact` interrupted while computing (SIGINT after 1.5 s, over a previous complete
/// report) leaves the previous report as it was and nothing beside it.
#[test]
fn interrupted_exact_report_leaves_the_previous_one() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    std::fs::create_dir(&out).unwrap();
    for (k, v) in [
        ("index.html", "old page"),
        ("results.json", "{}"),
        ("fig04a.csv", "x\n"),
    ] {
        std::fs::write(out.join(k), v).unwrap();
    }
    let before = files(&out);
    let mut child = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args([
            "report",
            "--exact",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(start.elapsed() < Duration::from_secs(120), "not stopped");
        std::thread::sleep(Duration::from_millis(10));
    };
    assert!(!status.success());
    assert!(files(&out) == before, "the previous report changed");
    let left: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["r"], "files left beside the report");
}
