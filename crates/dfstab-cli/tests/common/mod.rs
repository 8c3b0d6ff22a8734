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
