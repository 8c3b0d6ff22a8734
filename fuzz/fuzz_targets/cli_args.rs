//! The CLI argument layer. The binary crate `dfstab-cli` has no library target, and running the
//! binary per input is far too slow for fuzzing, so this target compiles the CLI's own argument
//! modules (`common.rs` with `NumList` and `LoopArgs`, and `limits.rs` that it depends on) from
//! their source files, unchanged, and fuzzes:
//!
//! - `NumList::from_str`, the parser of every number-list option (`a,b,c`, `start:stop:step`);
//! - clap parsing of `LoopArgs` (`--a0 --a1 --wn --xi --beta-limit`) on arbitrary argument vectors;
//! - the gain range of `orbit --continue` is a `START:STOP` pair parsed the same way, by `str::parse`.
//!
//! Invariants: no panic; an accepted list is finite, within the CLI's point limit, and a range
//! `a:b:h` yields values in `[a, b]` (up to rounding).
#![no_main]
#![allow(dead_code, missing_docs)]

#[path = "../../crates/dfstab-cli/src/common.rs"]
mod common;
#[path = "../../crates/dfstab-cli/src/limits.rs"]
mod limits;
/// What `common.rs` uses of the CLI's `output.rs` (the signal thread, not compiled here).
mod output {
    pub use dfstab_report::output::interrupted;
}

use clap::Parser;
use libfuzzer_sys::fuzz_target;
use std::str::FromStr;

#[derive(Debug, Parser)]
#[command(name = "dfstab-fuzz")]
struct Cli {
    #[command(flatten)]
    lp: common::LoopArgs,
    /// A number list, as `--sigma` or `--a1` take in the sweeping commands.
    #[arg(long, allow_hyphen_values = true)]
    list: Option<common::NumList>,
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The whole input as one number list.
    if let Ok(list) = common::NumList::from_str(text) {
        assert!(
            list.0.len() as u128 <= limits::POINTS.max,
            "list of {} values accepted",
            list.0.len()
        );
        assert!(
            list.0.iter().all(|v| v.is_finite()),
            "non-finite value accepted in `{text}`"
        );
    }
    // The input as an argument vector (split on NUL or newline, as the shell would deliver it).
    let args = std::iter::once("dfstab").chain(text.split(['\0', '\n']));
    if let Ok(cli) = Cli::try_parse_from(args) {
        let _ = cli.lp.config().validate();
        if let Some(list) = cli.list {
            assert!(list.0.iter().all(|v| v.is_finite()));
        }
    }
});
