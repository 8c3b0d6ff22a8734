//! Helpers shared by the CLI integration tests: run the binary, and check a bad-input rejection.

// Each test binary uses a subset of these helpers.
#![allow(dead_code)]

use std::process::{Command, Output};

/// Runs the `dfstab` binary built for these tests with `args`.
pub fn dfstab(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .output()
        .expect("run dfstab")
}

/// Asserts that `args` is rejected as the brief requires: exit status 2, exactly one line on
/// standard error, naming `needle`, and no panic.
pub fn assert_bad(args: &[&str], needle: &str) {
    let out = dfstab(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "{args:?}: not one line: {err}"
    );
    assert!(
        err.contains(needle),
        "{args:?}: `{err}` does not name `{needle}`"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
}

/// Runs `dfstab` with `args` in the folder `cwd`, with optional extra environment, killing it
/// after `timeout`; returns its output (status `None` when killed) and the time it took.
pub fn dfstab_in(
    cwd: &std::path::Path,
    args: &[&str],
    env: &[(&str, &str)],
    timeout: std::time::Duration,
) -> (Output, std::time::Duration) {
    use std::io::Read;
    use std::process::Stdio;
    let start = std::time::Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_dfstab"))
        .args(args)
        .envs(env.iter().copied())
        .current_dir(cwd)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run dfstab");
    // Drain the pipes on threads so that a large output cannot block the child.
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        if start.elapsed() > timeout {
            let _ = child.kill();
            break child.wait().expect("wait");
        }
        std::thread::sleep(std::time::Duration::from_millis(2));
    };
    let elapsed = start.elapsed();
    let out = Output {
        status,
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
    };
    (out, elapsed)
}
