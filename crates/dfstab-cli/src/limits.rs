//! Limits on work, checked before anything is allocated or computed.
//!
//! Every count, grid and product of grids a command will evaluate is counted first (in `u128`, so
//! that no product overflows) and refused with one line giving the count and the limit when it is
//! above the limit below, unless `--force` is given. With `--force` the work runs (with a progress
//! bar on a terminal, stopped cleanly by Ctrl-C), except what could never fit: an estimate of
//! memory above the machine's memory is refused in any case.
//!
//! | limit                  | value            | counts                                                        |
//! |------------------------|------------------|---------------------------------------------------------------|
//! | [`POINTS`]             | 10^7             | cheap evaluations: `df` (closed form) points, `linear` cases,  |
//! |                        |                  | `gain-phase` frequencies x a1, `root-locus` a1 values,         |
//! |                        |                  | `actuator` samples x states, values of one `start:stop:step`   |
//! | [`SLOW_POINTS`]        | 10^5             | `df --all-branches` or `--method integrate` points (~1 ms      |
//! |                        |                  | each), `limit-cycles` cases a0 x a1 x wn (~3 ms each)          |
//! | [`CURVES`]             | 10^3             | `boundaries` and boundary-mode `verify` (a0, wn) pairs, and    |
//! |                        |                  | x points-per-branch, `verify --a1/--cycle` runs (seconds each) |
//! | [`SIM_PERIODS`]        | 10^5             | engine periods of one simulated run, `t_end max(wn, 1)/(2 pi)` |
//! |                        |                  | (`simulate`, `orbit`, `verify` runs; ~3e5 s at wn = 2 rad/s)   |
//! | [`ATTRACTOR_PERIODS`]  | 3 x 10^4         | engine periods of an `attractor` study, `(transient + time)    |
//! |                        |                  | max(wn, 1) / (2 pi)` (~9.4e4 s at wn = 2 rad/s)               |
//! | [`SAMPLES`]            | 10^7             | rows of a `simulate --csv` time history, `t_end / sample_dt`   |
//! | memory                 | 1/4 of the RAM   | an estimate of the bytes the output needs (with `--force`:     |
//! |                        |                  | all of the RAM)                                                |
//! | [`MAX_INPUT_BYTES`]    | 1 MiB            | size of a vehicle (or loop) file; at most this much is read    |
//!
//! The engine's describing-function searches also need `wn <= 50 rad/s` ([`check_engine_wn`]):
//! they go down to `w = 0.05 rad/s`, and the steady states are enumerated only for frequency
//! ratios `w/wn >= 1e-3` ([`dfstab::actuator::MIN_ENUMERATION_OMEGA`]).

use std::io::Read;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{bail, Context, Result};

/// A limit on one kind of work.
#[derive(Debug, Clone, Copy)]
pub struct Limit {
    /// Largest count allowed without `--force`.
    pub max: u128,
    /// What is counted, plural (`points`).
    pub unit: &'static str,
}

/// Cheap evaluations (see the module docs).
pub const POINTS: Limit = Limit {
    max: 10_000_000,
    unit: "points",
};
/// Evaluations of about a millisecond each.
pub const SLOW_POINTS: Limit = Limit {
    max: 100_000,
    unit: "points",
};
/// Boundary traces or verification runs (seconds each).
pub const CURVES: Limit = Limit {
    max: 1_000,
    unit: "traces or runs",
};
/// Engine periods of one simulated run.
pub const SIM_PERIODS: Limit = Limit {
    max: 100_000,
    unit: "engine periods",
};
/// Engine periods of an `attractor` study (its run is integrated about three times: the long
/// run and the two Lyapunov chains).
pub const ATTRACTOR_PERIODS: Limit = Limit {
    max: 30_000,
    unit: "engine periods",
};
/// Rows of a time history written to a file.
pub const SAMPLES: Limit = Limit {
    max: 10_000_000,
    unit: "samples",
};

/// Largest input file read (vehicle, loop), bytes.
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

static FORCE: AtomicBool = AtomicBool::new(false);

/// Sets whether `--force` was given.
pub fn set_force(on: bool) {
    FORCE.store(on, Ordering::SeqCst);
}

fn forced() -> bool {
    FORCE.load(Ordering::SeqCst)
}

/// A count as typed (`1e12` style above a million).
fn show(n: u128) -> String {
    if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.3e}", n as f64)
    }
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

/// The product of the list lengths, without overflow.
pub fn product(lens: &[usize]) -> u128 {
    lens.iter()
        .fold(1u128, |acc, &n| acc.saturating_mul(n as u128))
}

/// Refuses `count` above `limit` unless `--force`; `what` describes the work
/// (`df grid xi x omega-ratio x sigma = 1 x 1000 x 1000`).
///
/// # Errors
///
/// One line naming the work, the count and the limit.
pub fn check(what: &str, count: u128, limit: Limit) -> Result<()> {
    if count > limit.max && !forced() {
        bail!(
            "{what}: {} {} is over the limit of {} {} (--force runs it anyway)",
            show(count),
            limit.unit,
            show(limit.max),
            limit.unit
        );
    }
    Ok(())
}

/// A simulated run's length in engine periods, checked against [`SIM_PERIODS`]; `name` is the
/// option that sets the time (`t-end`).
///
/// # Errors
///
/// Over the limit without `--force`, or a run so long it could never finish.
pub fn check_run(name: &str, t_end: f64, wn: f64) -> Result<()> {
    let Some(count) = engine_periods(t_end, wn) else {
        return Ok(()); // the library names the bad value
    };
    check(
        &format!("--{name} {} s at wn = {} rad/s", fnum(t_end), fnum(wn)),
        count,
        SIM_PERIODS,
    )
}

/// Engine periods in `t` s, `t max(wn, 1) / (2 pi)` rounded up (`None` when not finite).
fn engine_periods(t: f64, wn: f64) -> Option<u128> {
    if !(t.is_finite() && wn.is_finite()) {
        return None;
    }
    let periods = t.max(0.0) * wn.max(1.0) / std::f64::consts::TAU;
    Some(if periods >= 1e30 {
        u128::MAX
    } else {
        periods.ceil() as u128
    })
}

/// The length of an `attractor` study in engine periods, checked against [`ATTRACTOR_PERIODS`].
///
/// # Errors
///
/// Over the limit without `--force`.
pub fn check_attractor(time: f64, transient: f64, wn: f64) -> Result<()> {
    let Some(count) = engine_periods(time + transient, wn) else {
        return Ok(()); // the library names the bad value
    };
    check(
        &format!(
            "--time {} s + --transient {} s at wn = {} rad/s",
            fnum(time),
            fnum(transient),
            fnum(wn)
        ),
        count,
        ATTRACTOR_PERIODS,
    )
}

/// The machine's memory, bytes (`MemTotal` of `/proc/meminfo`; 4 GiB if unknown).
fn total_memory() -> u128 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("MemTotal:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u128>().ok())
        })
        .map_or(4 << 30, |kb| kb * 1024)
}

/// Refuses an output estimated at `count * bytes_each` bytes above a quarter of the machine's
/// memory (unless `--force`), and above all of it in any case.
///
/// # Errors
///
/// One line naming the work and both sizes.
pub fn check_memory(what: &str, count: u128, bytes_each: u128) -> Result<()> {
    let need = count.saturating_mul(bytes_each);
    let total = total_memory();
    let (cap, of) = if forced() {
        (total, "the machine's memory")
    } else {
        (total / 4, "a quarter of the machine's memory")
    };
    if need > cap {
        let gib = |b: u128| {
            let g = b as f64 / (1u128 << 30) as f64;
            if g < 1e4 {
                format!("{g:.1}")
            } else {
                format!("{g:.1e}")
            }
        };
        bail!(
            "{what}: needs about {} GiB, more than {of} ({} GiB){}",
            gib(need),
            gib(cap),
            if forced() {
                ""
            } else {
                " (--force allows up to all of it)"
            }
        );
    }
    Ok(())
}

/// Refuses an engine natural frequency above 50 rad/s for the describing-function searches (see
/// the module docs); `name` is the option.
///
/// # Errors
///
/// One line naming the option and the supported range.
pub fn check_engine_wn(name: &str, wns: &[f64]) -> Result<()> {
    let w_min = dfstab::balance::SearchBox::default().w_min;
    let max = w_min / dfstab::actuator::MIN_ENUMERATION_OMEGA;
    for &wn in wns {
        if wn.is_finite() && wn > max {
            bail!(
                "invalid parameter `{name}` = {}: must be in (0, {max}] rad/s (the search \
                 down to w = {w_min} rad/s needs w/wn >= {})",
                fnum(wn),
                dfstab::actuator::MIN_ENUMERATION_OMEGA
            );
        }
    }
    Ok(())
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
