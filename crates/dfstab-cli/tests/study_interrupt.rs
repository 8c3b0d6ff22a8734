//! Nothing lost, nothing left (issue 22 items 13 and 15), as `report_interrupt.rs` checks the
//! report: real `study` runs interrupted by SIGINT or SIGTERM at many moments (as soon as the
//! staging folder exists, while computing, while writing, around the swap), into a new folder and
//! over a previous complete study with its `shards/`, leave the folder as it was or complete,
//! never mixed, exit with 128 + the signal and one line on stderr, and leave no temporary path.
//! And after SIGKILL, which no process can clean up after, the next run into the same place
//! removes what the killed run left (`report`, `study`, `simulate --csv`).
//!
//! Regressions: a signal in the ~40 ms after `cases.csv` was renamed left a partial study folder,
//! or the new `cases.csv` beside the old summary and figures; one interrupted run exited 2 with
//! two lines on stderr instead of 130; 12 of 14 SIGKILLed runs left staging folders and
//! temporary files behind for good.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn ascent() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies/ascent.toml")
}

/// Every file below `dir` by relative path, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// The entry of `dir` whose name starts with `prefix` (a temporary path of a writer).
fn named(dir: &Path, prefix: &str) -> Option<PathBuf> {
    std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .find(|e| e.file_name().to_string_lossy().starts_with(prefix))
        .map(|e| e.path())
}

fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .env("RAYON_NUM_THREADS", "2")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run dfstab")
}

fn study(out: &Path) -> Child {
    spawn(&[
        "study",
        ascent().to_str().unwrap(),
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ])
}

/// Waits for the child; returns its status and standard error.
fn finish(child: Child) -> (std::process::ExitStatus, String) {
    let start = Instant::now();
    let mut child = child;
    loop {
        if child.try_wait().unwrap().is_some() {
            let out = child.wait_with_output().unwrap();
            return (
                out.status,
                String::from_utf8_lossy(&out.stderr).into_owned(),
            );
        }
        if start.elapsed() > Duration::from_secs(300) {
            child.kill().unwrap();
            panic!("dfstab did not finish");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn signal(child: &Child, sig: &str) {
    let _ = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .stderr(Stdio::null())
        .status();
}

/// Waits until `cond` holds or the child has exited; returns whether `cond` held.
fn wait_until(child: &mut Child, cond: impl Fn() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(300) {
        if cond() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    panic!("timed out waiting");
}

/// A complete study, computed once: the reference every run is compared with.
fn baseline() -> &'static BTreeMap<String, Vec<u8>> {
    static BASE: OnceLock<BTreeMap<String, Vec<u8>>> = OnceLock::new();
    BASE.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("base");
        let (status, err) = finish(study(&out));
        assert!(status.success(), "{err}");
        let f = files(&out);
        assert!(f.contains_key("index.html") && f.contains_key("cases.csv"));
        f
    })
}

/// When to interrupt a run, by what the staging folder holds.
#[derive(Debug, Clone, Copy)]
enum Moment {
    /// As soon as the staging folder exists (computing has begun).
    Staged,
    /// After this long (computing).
    After(Duration),
    /// Once the staging folder holds this many files (writing the summary and figures).
    Files(usize),
    /// Once `index.html`, the last file, is in the staging folder (around the swap).
    Index,
    /// Once the new `index.html` is in the target (just after the swap).
    Swapped,
}

#[test]
fn interrupted_studies_leave_the_folder_as_before_or_complete() {
    let base = baseline();
    // A previous complete study whose every file differs from the new one, with a shard of an
    // earlier sharded run (kept by every run).
    let mut previous: BTreeMap<String, Vec<u8>> = base
        .iter()
        .map(|(k, v)| {
            let mut v = v.clone();
            v.extend_from_slice(b"\n<!-- previous study -->\n");
            (k.clone(), v)
        })
        .collect();
    let shard = "shards/shard-1-of-2.csv".to_string();
    previous.insert(shard.clone(), b"0,0,10,0,5,4\n".to_vec());
    let mut complete_over_previous = base.clone();
    complete_over_previous.insert(shard.clone(), previous[&shard].clone());
    let cases = [
        (false, "-INT", Moment::Staged),
        (false, "-TERM", Moment::After(Duration::from_millis(400))),
        (false, "-INT", Moment::Files(3)),
        (false, "-TERM", Moment::Index),
        (true, "-TERM", Moment::Staged),
        (true, "-INT", Moment::After(Duration::from_millis(1500))),
        (true, "-TERM", Moment::Files(2)),
        (true, "-INT", Moment::Files(6)),
        (true, "-TERM", Moment::Index),
        (true, "-INT", Moment::Swapped),
    ];
    let mut seen = Vec::new();
    for (with_previous, sig, moment) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("s");
        let before = if with_previous {
            for (k, v) in &previous {
                let p = out.join(k);
                std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                std::fs::write(p, v).unwrap();
            }
            previous.clone()
        } else {
            BTreeMap::new()
        };
        let complete = if with_previous {
            &complete_over_previous
        } else {
            base
        };
        let mut child = study(&out);
        // Named `.s.staging-PID-START-HOST` (item 15).
        let prefix = format!(".s.staging-{}-", child.id());
        let dir = tmp.path().to_path_buf();
        let stage = move || named(&dir, &prefix);
        let reached = match moment {
            Moment::Staged => wait_until(&mut child, || stage().is_some()),
            Moment::After(d) => {
                std::thread::sleep(d);
                true
            }
            Moment::Files(n) => wait_until(&mut child, || {
                stage().is_some_and(|st| std::fs::read_dir(st).is_ok_and(|d| d.count() >= n))
            }),
            Moment::Index => wait_until(&mut child, || {
                stage().is_some_and(|st| st.join("index.html").exists())
            }),
            Moment::Swapped => wait_until(&mut child, || {
                std::fs::read(out.join("index.html")).is_ok_and(|b| b == base["index.html"])
            }),
        };
        signal(&child, sig);
        let (status, err) = finish(child);
        let after = files(&out);
        let state = if after == before {
            "as before"
        } else if after == *complete {
            "complete"
        } else {
            panic!(
                "{sig} at {moment:?} (with previous: {with_previous}): mixed or partial folder, \
                 {} files",
                after.len()
            );
        };
        let code = if sig == "-INT" { 130 } else { 143 };
        if state == "as before" {
            // Interrupted: the signal's status and its one line (never 2 with two lines).
            assert_eq!(status.code(), Some(code), "{sig} at {moment:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{sig} at {moment:?}: {err}");
            assert!(err.contains("interrupted"), "{err}");
        } else {
            assert!(
                status.success() || status.code() == Some(code),
                "{sig} at {moment:?}: {status:?} {err}"
            );
        }
        let left = entries(tmp.path());
        let expect: Vec<String> = if after.is_empty() && !with_previous {
            Vec::new()
        } else {
            vec!["s".into()]
        };
        assert_eq!(
            left, expect,
            "{sig} at {moment:?}: files left beside the study"
        );
        seen.push(format!(
            "{sig} at {moment:?} (previous: {with_previous}, moment reached: {reached}): \
             {state}, status {:?}",
            status.code()
        ));
    }
    eprintln!("{}", seen.join("\n"));
}

/// SIGKILLs `args` once `left(dir)` finds the temporary path it writes, then runs `again`
/// into the same place; returns what the killed run left and what is there afterwards.
fn killed_then_rerun(
    dir: &Path,
    args: &[&str],
    left: &dyn Fn(u32) -> Option<PathBuf>,
    again: &[&str],
) -> (PathBuf, Vec<String>) {
    let mut child = spawn(args);
    let pid = child.id();
    assert!(
        wait_until(&mut child, || left(pid).is_some()),
        "{args:?}: no temporary path seen"
    );
    signal(&child, "-KILL");
    let (status, _) = finish(child);
    assert_eq!(status.code(), None, "killed by a signal");
    let stale = left(pid).expect("SIGKILL leaves the temporary path");
    let (status, err) = finish(spawn(again));
    assert!(status.success(), "{again:?}: {err}");
    (stale, entries(dir))
}

/// Issue 22 item 15: after SIGKILL the staging folder (`report`, `study`) or the temporary file
/// (`simulate --csv`) stayed behind for good. The next run into the same place removes it: its
/// name carries the killed process's id and start time, and that process is gone.
#[test]
fn the_next_run_removes_what_a_sigkilled_run_left() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let s = ascent();
    let s = s.to_str().unwrap();
    let out = d.join("s");
    let o = out.to_str().unwrap();
    let (stale, left) = killed_then_rerun(
        d,
        &["study", s, "--quiet", "--out", o],
        &|pid| named(d, &format!(".s.staging-{pid}-")),
        &["study", s, "--quiet", "--out", o],
    );
    assert!(!stale.exists(), "{}", stale.display());
    assert_eq!(left, ["s"]);

    let r = d.join("r");
    let r = r.to_str().unwrap();
    let (stale, left) = killed_then_rerun(
        d,
        &["report", "--quiet", "--out", r],
        &|pid| named(d, &format!(".r.staging-{pid}-")),
        &["report", "--quiet", "--out", r],
    );
    assert!(!stale.exists(), "{}", stale.display());
    assert_eq!(left, ["r", "s"]);

    let h = d.join("h.csv");
    let h = h.to_str().unwrap();
    let (stale, left) = killed_then_rerun(
        d,
        &[
            "simulate",
            "--t-end",
            "100000",
            "--sample-dt",
            "0.01",
            "--csv",
            h,
        ],
        &|pid| named(d, &format!(".h.csv.tmp-{pid}-")),
        &["simulate", "--t-end", "5", "--sample-dt", "0.5", "--csv", h],
    );
    assert!(!stale.exists(), "{}", stale.display());
    assert_eq!(left, ["h.csv", "r", "s"]);
}
