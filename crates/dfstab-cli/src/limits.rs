//! The library's limits on work ([`dfstab::limits`]) as the command line applies them: `--force`
//! lifts them (up to the machine's memory), and a refusal says so. Also the bounded reading of
//! input files.
//!
//! The table of limits is in [`dfstab::limits`]; studies and Python apply the same ones.

use std::io::Read;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context, Result};
pub use dfstab::limits::{product, Limit, CURVES, MAX_INPUT_BYTES, POINTS, SAMPLES, SLOW_POINTS};

static FORCE: AtomicBool = AtomicBool::new(false);

/// Sets whether `--force` was given.
pub fn set_force(on: bool) {
    FORCE.store(on, Ordering::SeqCst);
}

/// Whether `--force` was given.
pub fn forced() -> bool {
    FORCE.load(Ordering::SeqCst)
}

/// The library's refusal with what `--force` would do.
fn hint(e: dfstab::Error) -> anyhow::Error {
    let extra = match (&e, forced()) {
        (dfstab::Error::OverLimit { .. }, _) => " (--force runs it anyway)",
        (dfstab::Error::OverMemory { .. }, false) => " (--force allows up to all of it)",
        _ => "",
    };
    anyhow::anyhow!("{e}{extra}")
}

/// A value as typed: exponent form when very large or very small.
pub fn fnum(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e6).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// [`dfstab::limits::check`] with `--force`.
///
/// # Errors
///
/// One line naming the work, the count and the limit.
pub fn check(what: &str, count: u128, limit: Limit) -> Result<()> {
    dfstab::limits::check(what, count, limit, forced()).map_err(hint)
}

/// [`dfstab::limits::check_run`] with `--force`.
///
/// # Errors
///
/// Over the limit without `--force`.
pub fn check_run(name: &str, t_end: f64, wn: f64) -> Result<()> {
    dfstab::limits::check_run(name, t_end, wn, forced()).map_err(hint)
}

/// [`dfstab::limits::check_attractor`] with `--force`.
///
/// # Errors
///
/// Over the limit without `--force`.
pub fn check_attractor(time: f64, transient: f64, wn: f64) -> Result<()> {
    dfstab::limits::check_attractor(time, transient, wn, forced()).map_err(hint)
}

/// [`dfstab::limits::check_memory`] with `--force`.
///
/// # Errors
///
/// One line naming the work and both sizes.
pub fn check_memory(what: &str, count: u128, bytes_each: u128) -> Result<()> {
    dfstab::limits::check_memory(what, count, bytes_each, forced()).map_err(hint)
}

/// Reads a text input file of at most [`MAX_INPUT_BYTES`], reading no more than that (so that
/// `/dev/zero` or a huge file fails at once); `what` names it in messages (`vehicle file`).
///
/// # Errors
///
/// Missing, unreadable, a directory, too large, or not UTF-8; each names the file.
pub fn read_input(path: &Path, what: &str) -> Result<String> {
    let shown = path.display();
    let f = std::fs::File::open(path).with_context(|| format!("cannot read {what} {shown}"))?;
    if f.metadata().is_ok_and(|m| m.is_dir()) {
        bail!("cannot read {what} {shown}: it is a directory");
    }
    let mut bytes = Vec::new();
    f.take(MAX_INPUT_BYTES + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {what} {shown}"))?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        bail!("{what} {shown} is larger than the limit of {MAX_INPUT_BYTES} bytes (1 MiB)");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow::anyhow!(
            "{what} {shown} is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}
