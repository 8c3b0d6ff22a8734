//! Nothing lost (issue 14): real `report` and `simulate --csv` runs interrupted by SIGINT or
//! SIGTERM at several moments (computing, writing, just before the swap), into a new folder and
//! over a previous complete report, leave the output as it was or complete, never mixed, and no
//! temporary file. And the report is byte-identical from run to run and on 1 and 2 threads.
//!
//! Regression: an interrupted report once left some of its 75 files without `index.html`, or a
//! beta-45 `index.html` beside beta-90 data, and hidden `.NAME.tmp-PID` files of up to 265 MB.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Every file of `dir` by name, with its bytes.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd {
            let e = e.unwrap();
            out.insert(
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            );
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

fn spawn(args: &[&str], threads: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .env("RAYON_NUM_THREADS", threads)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run dfstab")
}

fn report(out: &Path, threads: &str) -> Child {
    spawn(
        &["report", "--quiet", "--out", out.to_str().unwrap()],
        threads,
    )
}

fn finish(mut child: Child) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return s;
        }
        if start.elapsed() > Duration::from_secs(300) {
            child.kill().unwrap();
            panic!("dfstab did not finish");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Sends `sig`; a child that has already finished (and been reaped) is not an error.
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

/// A complete report, computed once on one thread: the reference every run is compared with.
fn baseline() -> &'static BTreeMap<String, Vec<u8>> {
    static BASE: OnceLock<BTreeMap<String, Vec<u8>>> = OnceLock::new();
    BASE.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("base");
        assert!(finish(report(&out, "1")).success());
        let f = files(&out);
        assert!(f.contains_key("index.html") && f.contains_key("results.json"));
        f
    })
}

#[test]
fn report_is_byte_identical_on_1_and_2_threads_and_when_run_again() {
    let base = baseline();
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("r");
    assert!(finish(report(&out, "2")).success());
    let two = files(&out);
    assert_eq!(
        two.keys().collect::<Vec<_>>(),
        base.keys().collect::<Vec<_>>()
    );
    for (name, bytes) in base {
        assert!(
            &two[name] == bytes,
            "{name} differs between 1 and 2 threads"
        );
    }
    // Again, over the complete report just written: replaced whole, same bytes.
    assert!(finish(report(&out, "2")).success());
    assert!(files(&out) == *base, "a second run differs");
    assert_eq!(entries(tmp.path()), ["r"], "nothing beside the report");
}

/// When to interrupt a run, by what the staging folder holds.
#[derive(Debug, Clone, Copy)]
enum Moment {
    /// As soon as the staging folder exists (computing has begun).
    Staged,
    /// After this long (computing).
    After(Duration),
    /// Once the staging folder holds this many files (writing).
    Files(usize),
    /// Once `index.html`, the last file, is in the staging folder (around the swap).
    Index,
    /// Once the new `index.html` is in the target (just after the swap, while the old folder
    /// is removed).
    Swapped,
}

#[test]
fn interrupted_reports_leave_the_folder_as_before_or_complete() {
    let base = baseline();
    // A previous complete report whose every file differs from the new one (so that a mix of
    // old and new files is seen).
    let previous: BTreeMap<String, Vec<u8>> = base
        .iter()
        .map(|(k, v)| {
            let mut v = v.clone();
            v.extend_from_slice(b"\n<!-- previous report -->\n");
            (k.clone(), v)
        })
        .collect();
    let cases = [
        (false, "-INT", Moment::Staged),
        (false, "-TERM", Moment::Files(20)),
        (true, "-INT", Moment::After(Duration::from_millis(800))),
        (true, "-TERM", Moment::Index),
        (true, "-INT", Moment::Swapped),
    ];
    let mut seen = Vec::new();
    for (with_previous, sig, moment) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("r");
        let before = if with_previous {
            std::fs::create_dir(&out).unwrap();
            for (k, v) in &previous {
                std::fs::write(out.join(k), v).unwrap();
            }
            previous.clone()
        } else {
            BTreeMap::new()
        };
        let mut child = report(&out, "2");
        // Named `.r.staging-PID-START-HOST` (issue 22 item 15).
        let stage_prefix = format!(".r.staging-{}-", child.id());
        let stage_dir = tmp.path().to_path_buf();
        let stage = move || named(&stage_dir, &stage_prefix);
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
        let status = finish(child);
        let after = files(&out);
        let state = if after == before {
            "as before"
        } else if after == *base {
            "complete"
        } else {
            panic!(
                "{sig} at {moment:?} (with previous: {with_previous}): mixed or partial folder, \
                 {} files",
                after.len()
            );
        };
        let left = entries(tmp.path());
        let expect: Vec<String> = if after.is_empty() && !with_previous {
            Vec::new()
        } else {
            vec!["r".into()]
        };
        assert_eq!(
            left, expect,
            "{sig} at {moment:?}: files left beside the report"
        );
        seen.push(format!(
            "{sig} at {moment:?} (previous: {with_previous}, moment reached: {reached}): \
             {state}, status {:?}",
            status.code()
        ));
    }
    eprintln!("{}", seen.join("\n"));
}

#[test]
fn interrupted_csv_history_leaves_no_temporary_file() {
    for (sig, previous) in [("-INT", false), ("-TERM", true)] {
        let tmp = tempfile::tempdir().unwrap();
        let path: PathBuf = tmp.path().join("h.csv");
        if previous {
            std::fs::write(&path, "old\n").unwrap();
        }
        // 10^7 rows streamed (about 1.3 GB if it ran to the end): interrupted early.
        let mut child = spawn(
            &[
                "simulate",
                "--t-end",
                "100000",
                "--sample-dt",
                "0.01",
                "--csv",
                path.to_str().unwrap(),
            ],
            "1",
        );
        let prefix = format!(".h.csv.tmp-{}-", child.id());
        let reached = wait_until(&mut child, || {
            named(tmp.path(), &prefix)
                .is_some_and(|f| std::fs::metadata(f).is_ok_and(|m| m.len() > 1 << 20))
        });
        assert!(
            reached,
            "the history was not streamed into its temporary file"
        );
        signal(&child, sig);
        let status = finish(child);
        assert!(!status.success());
        let left = entries(tmp.path());
        if previous {
            assert_eq!(left, ["h.csv"]);
            assert_eq!(
                std::fs::read(&path).unwrap(),
                b"old\n",
                "{sig}: not as before"
            );
        } else {
            assert!(left.is_empty(), "{sig}: left {left:?}");
        }
    }
}

/// Regression: `simulate --csv` onto a FIFO, a symbolic link or `/dev/null` replaced it with a
/// regular file. A FIFO and a device are streamed into, a link is followed (its target
/// replaced whole, the link kept).
#[test]
fn csv_onto_a_fifo_a_symlink_or_a_device_keeps_what_it_is() {
    use std::os::unix::fs::FileTypeExt;
    let tmp = tempfile::tempdir().unwrap();
    let sim = |path: &Path| {
        let (out, _) = common::dfstab_in(
            tmp.path(),
            &[
                "simulate",
                "--t-end",
                "5",
                "--sample-dt",
                "0.5",
                "--csv",
                path.to_str().unwrap(),
            ],
            &[],
            Duration::from_secs(60),
        );
        assert!(out.status.success(), "{out:?}");
    };
    // /dev/null stays a character device.
    sim(Path::new("/dev/null"));
    assert!(std::fs::metadata("/dev/null")
        .unwrap()
        .file_type()
        .is_char_device());
    // A symbolic link stays a link; the file it names gets the history.
    let target = tmp.path().join("target.csv");
    std::fs::write(&target, "old\n").unwrap();
    let link = tmp.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    sim(&link);
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(&target).unwrap();
    assert!(text.starts_with("t,y_dot,theta"), "{text}");
    // A FIFO stays a FIFO, and its reader gets the whole history.
    let fifo = tmp.path().join("pipe");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    sim(&fifo);
    let streamed = reader.join().unwrap();
    assert!(streamed.starts_with("t,y_dot,theta") && streamed.ends_with('\n'));
    assert!(std::fs::symlink_metadata(&fifo)
        .unwrap()
        .file_type()
        .is_fifo());
    let mut left = entries(tmp.path());
    left.sort();
    assert_eq!(
        left,
        ["link.csv", "pipe", "target.csv"],
        "no temporary file"
    );
}
