//! A corpus of bad invocations across every command (issue 14): wrong types, empty lists,
//! reversed ranges, zero and negative steps, NaN, infinity, zero and negative values, huge counts
//! and grids, malformed, binary, empty and huge vehicle files, directories, missing files and
//! unwritable output paths. Each must exit 2 with exactly one line on standard error naming the
//! problem, print nothing on standard output, leave no file behind and finish within 2 s; a
//! panic (status 101 or "panicked") fails.
//!
//! Also the edges of the documented ranges (1e-12, 1e12, the largest integer): each command
//! there either answers (status 0) or refuses with one line (status 2), without a panic and under
//! a timeout.

mod common;
use common::dfstab_in;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Duration;

const MAX: &str = "18446744073709551615";

#[path = "bad_input/chain.rs"]
mod chain_corpus;
#[path = "bad_input/corpus.rs"]
mod corpus;
#[path = "bad_input/delay.rs"]
mod delay_corpus;
#[path = "bad_input/history.rs"]
mod history_corpus;
#[path = "bad_input/ring.rs"]
mod ring_corpus;
#[path = "bad_input/shapes.rs"]
mod shapes_corpus;
#[path = "bad_input/start.rs"]
mod start_corpus;
#[path = "bad_input/study.rs"]
mod study_corpus;

/// Every fixture.
fn fixtures(dir: &Path) {
    corpus::fixtures(dir);
    study_corpus::fixtures(dir);
    shapes_corpus::fixtures(dir);
    chain_corpus::fixtures(dir);
    ring_corpus::fixtures(dir);
    history_corpus::fixtures(dir);
}

/// Every case.
fn corpus() -> Vec<(Vec<&'static str>, &'static str)> {
    let mut c = corpus::corpus();
    c.extend(study_corpus::cases());
    c.extend(shapes_corpus::cases());
    c.extend(start_corpus::cases());
    c.extend(chain_corpus::cases());
    c.extend(ring_corpus::cases());
    c.extend(delay_corpus::cases());
    c.extend(history_corpus::cases());
    c
}

/// Every path below `dir`, recursively (hidden ones included).
fn listing(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() && !p.is_symlink() {
                stack.push(p.clone());
            }
            out.insert(p);
        }
    }
    out
}

#[test]
fn every_bad_invocation_exits_2_with_one_line_and_leaves_nothing() {
    let fix = tempfile::tempdir().unwrap();
    fixtures(fix.path());
    let cwd = tempfile::tempdir().unwrap();
    let before = listing(fix.path());
    let cases = corpus();
    assert!(cases.len() >= 100, "{} cases", cases.len());
    let mut failures = Vec::new();
    let mut slowest = (Duration::ZERO, String::new());
    for (args, needle) in &cases {
        let args: Vec<String> = args
            .iter()
            .map(|a| match a.strip_prefix('@') {
                Some(name) => fix.path().join(name).to_string_lossy().into_owned(),
                None => a.to_string(),
            })
            .collect();
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let (out, took) = dfstab_in(cwd.path(), &argv, &[], Duration::from_secs(10));
        let err = String::from_utf8_lossy(&out.stderr);
        let shown = format!("{argv:?}");
        if took > slowest.0 {
            slowest = (took, shown.clone());
        }
        let mut why = Vec::new();
        if out.status.code() != Some(2) {
            why.push(format!("status {:?}", out.status.code()));
        }
        if err.contains("panicked") {
            why.push("panicked".into());
        }
        if err.trim_end().lines().count() != 1 || !err.ends_with('\n') {
            why.push("not exactly one line on stderr".into());
        }
        if !err.contains(needle) {
            why.push(format!("does not name `{needle}`"));
        }
        if !out.stdout.is_empty() {
            why.push(format!("{} bytes on stdout", out.stdout.len()));
        }
        // Wall time: a hang guard with a generous margin for loaded machines.
        if took > Duration::from_secs(2) {
            why.push(format!("took {took:?}"));
        }
        if std::fs::read_dir(cwd.path()).unwrap().count() != 0 || listing(fix.path()) != before {
            why.push("left a file behind".into());
        }
        if !why.is_empty() {
            failures.push(format!("{shown}: {}: {}", why.join(", "), err.trim_end()));
        }
    }
    eprintln!(
        "{} bad invocations checked; slowest {:?}: {}",
        cases.len(),
        slowest.0,
        slowest.1
    );
    assert!(
        failures.is_empty(),
        "{} of {} bad invocations mishandled (slowest {:?} {}):\n{}",
        failures.len(),
        cases.len(),
        slowest.0,
        slowest.1,
        failures.join("\n")
    );
}

/// Issue 22 item 16: `report --out` on a mount point failed only after 8 s of computing (the
/// swap of the staging folder into place cannot rename a mount point). It is refused before any
/// work, naming it. Needs an empty directory that is a mount point and whose parent can be
/// written (as `/dev/shm` for root); skipped without one.
#[test]
fn report_on_a_mount_point_is_refused_before_computing() {
    let Ok(info) = std::fs::read_to_string("/proc/self/mountinfo") else {
        return;
    };
    let writable = |p: &Path| {
        let probe = p.join(format!(".dfstab-probe-{}", std::process::id()));
        let ok = std::fs::create_dir(&probe).is_ok();
        let _ = std::fs::remove_dir(&probe);
        ok
    };
    let Some(mount) = info
        .lines()
        .filter_map(|l| l.split(' ').nth(4))
        .map(PathBuf::from)
        .find(|m| {
            m.is_dir()
                && std::fs::read_dir(m).is_ok_and(|mut d| d.next().is_none())
                && m.parent().is_some_and(writable)
        })
    else {
        eprintln!("no empty, replaceable-looking mount point here: skipped");
        return;
    };
    let cwd = tempfile::tempdir().unwrap();
    let out = mount.to_string_lossy().into_owned();
    let (o, _) = dfstab_in(
        cwd.path(),
        &["report", "--quiet", "--out", &out],
        &[],
        Duration::from_secs(60),
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is a mount point"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(std::fs::read_dir(&mount).unwrap().next().is_none());
}

/// Regression: with no command, 34 lines of help went to stderr with status 2.
#[test]
fn no_command_prints_help_on_stdout_with_status_0() {
    let out = common::dfstab(&[]);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(out.stderr.is_empty());
    assert!(String::from_utf8_lossy(&out.stdout).contains("Usage:"));
}

/// Every command at the edges of its documented ranges: answered (0) or refused with one line
/// (2), never a panic, an abort or a hang.
#[test]
fn commands_at_the_edges_of_their_ranges_answer_or_refuse() {
    let cwd = tempfile::tempdir().unwrap();
    let cases: &[&[&str]] = &[
        &["df", "--omega-ratio", "1e-12", "--sigma", "1"],
        &["df", "--omega-ratio", "1e12", "--sigma", "1e12"],
        &["df", "--omega-ratio", "1e-12", "--sigma", "1e-12"],
        &[
            "df",
            "--omega-ratio",
            "1e-3",
            "--sigma",
            "1",
            "--all-branches",
        ],
        &[
            "df",
            "--omega-ratio",
            "1e12",
            "--sigma",
            "1",
            "--method",
            "integrate",
        ],
        &[
            "df",
            "--omega-ratio",
            "1e-12",
            "--sigma",
            "1",
            "--method",
            "integrate",
        ],
        &["df", "--omega-ratio", "1e-300", "--sigma", "1"],
        // once over a minute on one value (the contact scan of 1e8 engine periods)
        &["df", "--omega-ratio", "1e-8", "--sigma", "1.001"],
        &["df", "--omega-ratio", "1e-8", "--sigma", "5"],
        &["actuator", "--omega-ratio", "1e-8", "--sigma", "1.001"],
        &[
            "actuator",
            "--omega-ratio",
            "1e-3",
            "--sigma",
            "1",
            "--points",
            "2",
        ],
        &[
            "actuator",
            "--omega-ratio",
            "1e12",
            "--sigma",
            "1e12",
            "--points",
            "2",
        ],
        &[
            "actuator",
            "--omega-ratio",
            "1",
            "--sigma",
            "1e-12",
            "--points",
            "2",
        ],
        &["actuator", "--omega-ratio", "1e-12", "--sigma", "1"],
        &[
            "actuator",
            "--omega-ratio",
            "1",
            "--sigma",
            "1",
            "--points",
            MAX,
        ],
        &["linear", "--a0", "1e12", "--xi", "0.4", "--wn", "2"],
        &["linear", "--a0", "1e-12", "--xi", "1e-12", "--wn", "1e-12"],
        &["linear", "--wn", "1e6", "--xi", "9.999", "--a0", "1"],
        &["linear", "--wn", "1e12"],
        &[
            "gain-phase",
            "--w-min",
            "1e-12",
            "--w-max",
            "1e12",
            "--points",
            "2",
        ],
        &["gain-phase", "--a1", "1e12", "--a0", "1e12", "--wn", "1e6"],
        &[
            "gain-phase",
            "--a1",
            "1e-12",
            "--a0",
            "1e-12",
            "--wn",
            "1e-12",
            "--xi",
            "1e-12",
        ],
        &["gain-phase", "--points", MAX],
        &["root-locus", "--a1-max", "1e12", "--points", "2"],
        &[
            "root-locus",
            "--a1-max",
            "1e-12",
            "--a0",
            "1e-12",
            "--wn",
            "1e-12",
        ],
        &["root-locus", "--points", MAX],
        &["simulate", "--t-end", "1e-12"],
        &["simulate", "--a1", "1e12"],
        &["simulate", "--a1", "1e-12", "--a0", "1e-12"],
        &["simulate", "--wn", "1e-12"],
        &["simulate", "--wn", "1e12"],
        &["simulate", "--theta0-deg", "1e12"],
        &["simulate", "--t-end", "1e12"],
        &["limit-cycles", "--a1", "1e-12"],
        &["limit-cycles", "--a1", "1e12"],
        &["limit-cycles", "--a0", "1e12"],
        &["limit-cycles", "--wn", "50"],
        &["limit-cycles", "--wn", "1e-12"],
        &["limit-cycles", "--wn", "1e12"],
        &[
            "boundaries",
            "--a0",
            "1e12",
            "--wn",
            "2",
            "--a1-max",
            "1e-12",
        ],
        &[
            "boundaries",
            "--a0",
            "1e-12",
            "--wn",
            "2",
            "--a1-max",
            "1e12",
        ],
        &[
            "verify", "--a1", "1e12", "--a0", "20", "--wn", "2", "--t-end", "1",
        ],
        &[
            "verify",
            "--cycle",
            "1e12:1e12:1e12:stable",
            "--a0",
            "20",
            "--wn",
            "2",
            "--t-end",
            "1",
        ],
        &[
            "verify",
            "--points-per-branch",
            MAX,
            "--a0",
            "1e-12",
            "--wn",
            "2",
        ],
        &["orbit", "--t-end", "1e-12"],
        &["orbit", "--a1", "1e12", "--t-end", "10"],
        &["orbit", "--near-cycle", "1e-12:1e-12", "--t-end", "10"],
    ];
    let mut failures = Vec::new();
    for args in cases {
        let (out, took) = dfstab_in(cwd.path(), args, &[], Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        let ok = match code {
            Some(0) => !err.contains("panicked"),
            Some(2) => err.trim_end().lines().count() == 1 && out.stdout.is_empty(),
            _ => false,
        };
        if !ok {
            failures.push(format!("{args:?}: status {code:?} after {took:?}: {err}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Regression: vehicle-file errors printed their text twice (the library error and its source).
#[test]
fn vehicle_file_errors_say_it_once() {
    let fix = tempfile::tempdir().unwrap();
    let bad = fix.path().join("bad.toml");
    std::fs::write(&bad, "x = [\n").unwrap();
    let out = common::dfstab(&["linear", "--vehicle", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("cannot parse vehicle TOML").count(), 1, "{err}");
}

/// Regression: `df` at a tiny frequency ratio answers by the quasi-static limit (the engine's lag
/// `2 xi Omega`) instead of scanning for over a minute.
#[test]
fn df_at_a_tiny_frequency_ratio_answers() {
    let cwd = tempfile::tempdir().unwrap();
    let (out, _) = dfstab_in(
        cwd.path(),
        &[
            "df",
            "--omega-ratio",
            "1e-8",
            "--sigma",
            "1.001",
            "--xi",
            "0.4",
            "--format",
            "json",
        ],
        &[],
        Duration::from_secs(30),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let row = &v["points"][0];
    let phase = row["n_phase_deg"].as_f64().unwrap();
    let want = -(0.8e-8_f64).to_degrees();
    assert!(
        (phase - want).abs() < 1e-6 * want.abs(),
        "{phase} vs {want}"
    );
    assert_eq!(row["mode"], "dwell");
}
