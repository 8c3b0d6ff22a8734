//! The boundary every call into the library crosses: long calls run without the GIL on a thread
//! of their own while the calling thread watches for `Ctrl-C`, and no Rust panic reaches Python.
//!
//! [`interruptible`] (and [`watched`]) runs the work through [`dfstab::cancel::run`] with a fresh
//! [`dfstab::cancel::Token`] and checks Python's signals ([`Python::check_signals`]) every
//! [`POLL`]: on a signal the token is cancelled, the library's long loops stop at their next poll
//! (an ODE step, a describing-function node, a continuation step), and the signal's exception
//! (`KeyboardInterrupt` for `Ctrl-C`) is raised once the work has returned, whatever it returned.
//! Signals reach only the main thread, so calls from other Python threads run to the end.
//!
//! [`guarded`] catches a panic of the work and raises [`InternalError`] (a `RuntimeError`) with
//! its message; a panic would otherwise become pyo3's `PanicException`, a `BaseException` that
//! `except Exception` does not catch.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

use pyo3::create_exception;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

create_exception!(
    _dfstab,
    InternalError,
    PyRuntimeError,
    "A bug in dfstab: a check inside the library failed (the message says where). Please report it."
);

/// How often the calling thread checks for signals while the work runs.
pub(crate) const POLL: Duration = Duration::from_millis(5);

/// A panic's payload as text.
fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".to_string())
}

/// `f()`, with a panic turned into [`InternalError`].
pub(crate) fn guarded<R>(f: impl FnOnce() -> PyResult<R>) -> PyResult<R> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(p) => Err(InternalError::new_err(format!(
            "internal error in dfstab: {}",
            panic_message(p.as_ref())
        ))),
    }
}

/// Runs `work` without the GIL on a thread of its own, stoppable by `Ctrl-C` (see the module
/// docs). Returns `work`'s value, or the signal's exception, or [`InternalError`] if `work`
/// panicked.
pub(crate) fn interruptible<R: Send>(
    py: Python<'_>,
    work: impl FnOnce() -> R + Send,
) -> PyResult<R> {
    watched(py, || {}, work)
}

/// [`interruptible`], with `on_signal` called too when a signal arrives (the report writer's own
/// stop flag).
pub(crate) fn watched<R: Send>(
    py: Python<'_>,
    on_signal: impl Fn(),
    work: impl FnOnce() -> R + Send,
) -> PyResult<R> {
    let token = dfstab::cancel::Token::new();
    let (tx, rx) = channel();
    // Shared with the waits below, which run without the GIL (a receiver is not `Sync`).
    let rx = std::sync::Mutex::new(rx);
    let wait = |timeout: Option<Duration>| {
        let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
        match timeout {
            Some(t) => rx.recv_timeout(t),
            None => rx.recv().map_err(|_| RecvTimeoutError::Disconnected),
        }
    };
    let done =
        std::thread::scope(|scope| {
            let t = token.clone();
            let spawned = std::thread::Builder::new()
                .name("dfstab-call".into())
                .spawn_scoped(scope, move || {
                    let r = catch_unwind(AssertUnwindSafe(|| dfstab::cancel::run(&t, work)));
                    // The receiver waits for this; a closed one only means nobody is listening.
                    let _ = tx.send(r);
                });
            if let Err(e) = spawned {
                return Err(PyRuntimeError::new_err(format!(
                    "cannot start a thread for the computation: {e}"
                )));
            }
            loop {
                match py.allow_threads(|| wait(Some(POLL))) {
                    Ok(r) => return Ok(r),
                    Err(RecvTimeoutError::Timeout) => {
                        if let Err(e) = py.check_signals() {
                            token.cancel();
                            on_signal();
                            // The work stops at its next poll; its result is dropped.
                            let _ = py.allow_threads(|| wait(None));
                            return Err(e);
                        }
                    }
                    Err(RecvTimeoutError::Disconnected) => return Err(InternalError::new_err(
                        "internal error in dfstab: the computation's thread ended without a result",
                    )),
                }
            }
        })?;
    done.map_err(|p| {
        InternalError::new_err(format!(
            "internal error in dfstab: {}",
            panic_message(p.as_ref())
        ))
    })
}
