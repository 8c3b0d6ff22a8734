//! Temporary paths that a killed process left behind, and the proof that their writer is dead.
//!
//! A process that exits on a signal removes its temporary files and staging folders itself
//! ([`super::interrupt_process`]); one killed by SIGKILL (or the out-of-memory killer, or a power
//! cut) cannot. So every temporary path names its writer: `.NAME.tmp-ID`, `.NAME.staging-ID` and
//! `.NAME.old-ID`, where `ID` is `PID-START-HOST`:
//!
//! - `PID`, the process id;
//! - `START`, the process's start time (clock ticks since boot, field 22 of `/proc/PID/stat`), so
//!   that a later process that reuses the id is told apart;
//! - `HOST`, 12 hex digits of the SHA-256 of the machine's boot id
//!   (`/proc/sys/kernel/random/boot_id`) and the process's PID namespace (`/proc/self/ns/pid`):
//!   the process ids are only those of this boot of this machine, seen from this namespace.
//!
//! The next output to the same path ([`remove_stale`]) removes the ones it can prove dead: same
//! `HOST`, owned by the same user, and `/proc/PID` is gone or belongs to a process that started at
//! another time. Everything else is left alone: a writer on another machine sharing the folder
//! (a cluster's file system), in another container, under another user (`/proc` may hide other
//! users' processes), or a name of an older form (`.NAME.tmp-PID`) cannot be proven dead. Without
//! `/proc` the names are `.NAME.tmp-PID` and nothing is ever removed as stale.

use std::ffi::OsStr;
use std::os::unix::fs::MetadataExt;
use std::path::Path;
use std::sync::OnceLock;

use sha2::{Digest, Sha256};

/// The kinds of temporary paths beside an output `NAME`.
const KINDS: [&str; 3] = ["tmp-", "staging-", "old-"];

/// A writer as its temporary paths name it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct Writer {
    pid: u32,
    start: u64,
    host: String,
}

impl Writer {
    fn parse(id: &str) -> Option<Writer> {
        let mut it = id.split('-');
        let (pid, start, host) = (it.next()?, it.next()?, it.next()?);
        if it.next().is_some() || host.len() != 12 || !host.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        Some(Writer {
            pid: pid.parse().ok()?,
            start: start.parse().ok()?,
            host: host.to_string(),
        })
    }
}

/// The start time of process `pid` (clock ticks since boot): `Ok(None)` when there is no such
/// process, `Err` when it cannot be told.
fn start_time(pid: u32) -> std::io::Result<Option<u64>> {
    let text = match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(e),
    };
    // `PID (COMM) STATE ...`: COMM may hold spaces and parentheses, so fields are counted after
    // the last `)`; the start time is field 22, the 20th after it.
    let after = text
        .rfind(')')
        .map(|i| &text[i + 1..])
        .ok_or_else(|| std::io::Error::other("unreadable /proc stat"))?;
    after
        .split_whitespace()
        .nth(19)
        .and_then(|s| s.parse().ok())
        .map(Some)
        .ok_or_else(|| std::io::Error::other("unreadable /proc stat"))
}

/// 12 hex digits naming this boot of this machine and this PID namespace.
fn host() -> Option<String> {
    let boot = std::fs::read_to_string("/proc/sys/kernel/random/boot_id").ok()?;
    let ns = std::fs::read_link("/proc/self/ns/pid").ok()?;
    let mut h = Sha256::new();
    h.update(boot.trim().as_bytes());
    h.update(b"\n");
    h.update(ns.as_os_str().as_encoded_bytes());
    let d = h.finalize();
    Some(d[..6].iter().map(|b| format!("{b:02x}")).collect())
}

/// This process, as it is named in its temporary paths.
fn me() -> Option<&'static Writer> {
    static ME: OnceLock<Option<Writer>> = OnceLock::new();
    ME.get_or_init(|| {
        let pid = std::process::id();
        Some(Writer {
            pid,
            start: start_time(pid).ok()??,
            host: host()?,
        })
    })
    .as_ref()
}

/// The `ID` of this process's temporary paths: `PID-START-HOST`, or `PID` without `/proc`.
pub(crate) fn id() -> String {
    match me() {
        Some(w) => format!("{}-{}-{}", w.pid, w.start, w.host),
        None => std::process::id().to_string(),
    }
}

/// Whether the writer that `id` names is proven dead (see the module docs); `owner` is the user
/// id of the path.
fn proven_dead(id: &str, owner: u32) -> bool {
    let (Some(me), Some(w)) = (me(), Writer::parse(id)) else {
        return false;
    };
    if w == *me || w.host != me.host {
        return false;
    }
    // The user this process runs as owns `/proc/self`.
    if std::fs::metadata("/proc/self").map(|m| m.uid()).ok() != Some(owner) {
        return false;
    }
    match start_time(w.pid) {
        Ok(None) => true,
        Ok(Some(start)) => start != w.start,
        Err(_) => false,
    }
}

/// Removes from `dir` the temporary paths of the output `name` (`.NAME.tmp-ID`,
/// `.NAME.staging-ID`, `.NAME.old-ID`) whose writer is proven dead; returns how many. Errors are
/// ignored: whatever cannot be read or removed stays as it was.
pub(crate) fn remove_stale(dir: &Path, name: &OsStr) -> usize {
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in entries.flatten() {
        let file = e.file_name();
        let Some(rest) = file.to_str().and_then(|f| f.strip_prefix(&prefix)) else {
            continue;
        };
        let Some(id) = KINDS.iter().find_map(|k| rest.strip_prefix(k)) else {
            continue;
        };
        let Ok(meta) = std::fs::symlink_metadata(e.path()) else {
            continue;
        };
        if proven_dead(id, meta.uid()) {
            super::remove_path(&e.path());
            if std::fs::symlink_metadata(e.path()).is_err() {
                removed += 1;
            }
        }
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A process that has exited (its id is then free, and, if reused, with another start time).
    fn dead_pid() -> u32 {
        let mut c = std::process::Command::new("true").spawn().unwrap();
        let pid = c.id();
        c.wait().unwrap();
        pid
    }

    #[test]
    fn this_process_is_named_by_pid_start_and_host() {
        let id = id();
        let w = Writer::parse(&id).expect("an id of three parts on Linux");
        assert_eq!(w.pid, std::process::id());
        assert_eq!(me(), Some(&w));
        assert!(!proven_dead(&id, 0));
    }

    #[test]
    fn only_paths_of_dead_writers_of_this_host_are_removed() {
        let tmp = tempfile::tempdir().unwrap();
        let me = me().unwrap().clone();
        let dead = format!("{}-{}-{}", dead_pid(), me.start, me.host);
        // A live process (this one) under another start time is a reused id: dead.
        let reused = format!("{}-{}-{}", me.pid, me.start + 1, me.host);
        let alive = id();
        let other_host = format!("{}-{}-000000000000", dead_pid(), me.start);
        let names = [
            format!(".x.csv.tmp-{dead}"),
            format!(".r.staging-{reused}"),
            format!(".r.old-{dead}"),
            format!(".x.csv.tmp-{alive}"),
            format!(".x.csv.tmp-{other_host}"),
            // Older names, and names that only look alike, are never removed.
            format!(".x.csv.tmp-{}", dead_pid()),
            format!(".x.csv.bak-{dead}"),
            format!("x.csv.tmp-{dead}"),
        ];
        for n in &names {
            if n.contains("staging") || n.contains("old") {
                std::fs::create_dir(tmp.path().join(n)).unwrap();
                std::fs::write(tmp.path().join(n).join("index.html"), "x").unwrap();
            } else {
                std::fs::write(tmp.path().join(n), "x").unwrap();
            }
        }
        assert_eq!(remove_stale(tmp.path(), OsStr::new("x.csv")), 1);
        assert_eq!(remove_stale(tmp.path(), OsStr::new("r")), 2);
        let mut left: Vec<String> = std::fs::read_dir(tmp.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        let mut want: Vec<String> = names[3..].to_vec();
        want.sort();
        assert_eq!(left, want);
    }

    #[test]
    fn ids_parse_strictly_and_a_missing_process_has_no_start_time() {
        // This process's own entry parses; a missing one is "no such process".
        assert!(start_time(std::process::id()).unwrap().is_some());
        assert_eq!(start_time(u32::MAX).unwrap(), None);
        assert_eq!(Writer::parse("12-34-0123456789ab").map(|w| w.pid), Some(12));
        for bad in [
            "12",
            "12-34",
            "12-34-xyz",
            "12-34-0123456789ab-1",
            "-1-2-0123456789ab",
        ] {
            assert_eq!(Writer::parse(bad), None, "{bad}");
        }
    }
}
