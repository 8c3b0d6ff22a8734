//! Output files written whole or not at all ([`dfstab_report::output`]: [`OutFile`] for a file,
//! a staging folder swapped in whole for a report), and nothing left behind on SIGINT, SIGTERM or
//! SIGHUP: [`install_signal_handlers`] starts a thread that, on a signal, removes every unfinished
//! output ([`dfstab_report::output::interrupt_process`]), clears the progress bar, prints one line
//! and exits with status 128 + the signal number.

use anyhow::{Context, Result};

pub use dfstab_report::output::{interrupted, OutFile};

/// Starts the thread that cleans up and exits on SIGINT, SIGTERM and SIGHUP.
pub fn install_signal_handlers() -> Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])
        .context("cannot install signal handlers")?;
    std::thread::spawn(move || {
        if let Some(sig) = signals.forever().next() {
            // Held until the process exits: nothing is put in place any more.
            let _frozen = dfstab_report::output::interrupt_process();
            crate::progress::clear_for_exit();
            let name = match sig {
                SIGINT => "SIGINT",
                SIGTERM => "SIGTERM",
                _ => "SIGHUP",
            };
            eprintln!("dfstab: interrupted ({name}); unfinished output removed");
            std::process::exit(128 + sig);
        }
    });
    Ok(())
}
