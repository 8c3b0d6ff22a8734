//! Progress of long work: an `indicatif` bar on standard error, drawn only when standard error is
//! a terminal (never into a pipe, a file or a test's capture). Ctrl-C (SIGINT), SIGTERM and
//! SIGHUP end the program cleanly at any moment: [`crate::output`] removes unfinished output,
//! clears the bar ([`clear_for_exit`]) and exits with status 128 + the signal number. Commands
//! that only print to standard output have nothing to clean and stop at once.

use std::io::IsTerminal;
use std::sync::Mutex;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The bar being drawn, so that a signal can clear it before the program exits.
static ACTIVE: Mutex<Option<ProgressBar>> = Mutex::new(None);

/// A progress bar of `len` steps counted in `unit` (hidden unless standard error is a terminal
/// and `quiet` is false).
pub fn bar(len: u64, unit: &str, quiet: bool) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template(&format!(
            "{{spinner}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{elapsed}} {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = Some(b.clone());
    b
}

/// Clears the bar drawn, if any (called once, before the program exits on a signal).
pub fn clear_for_exit() {
    if let Ok(mut active) = ACTIVE.try_lock() {
        if let Some(b) = active.take() {
            b.finish_and_clear();
        }
    }
}
