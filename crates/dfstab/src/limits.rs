//! The limits every entry point applies the same way (command line, loop files, studies, Python):
//! the ranges of the parameters the analyses support, and limits on work, counted before anything
//! is allocated or computed.
//!
//! # Parameter ranges
//!
//! The engine's natural frequency `wn` is at most [`MAX_ENGINE_WN`] (checked by the engine
//! element, [`crate::nonlinearity::Element::validate`]); a vehicle loop's `a0` is in
//! `(0, `[`crate::linear::MAX_A0`]`]` and its `a1 > 0` ([`crate::plant::check_gains`]); a loop's
//! `L(s)` has order at most [`MAX_LOOP_ORDER`].
//!
//! # Work
//!
//! Every count, grid and product of grids is counted first (in `u128`, so that no product
//! overflows, [`product`]) and refused by [`check`] when it is above its limit, unless the caller
//! forces the work (`--force` on the command line); an estimate of memory above a quarter of the
//! machine's is refused by [`check_memory`] (forced: above all of it).
//!
//! | limit                  | value            | counts                                                        |
//! |------------------------|------------------|---------------------------------------------------------------|
//! | [`POINTS`]             | 10^7             | cheap evaluations: `df` (closed form) points, `linear` cases,  |
//! |                        |                  | `gain-phase` frequencies x gains, `root-locus` gains,          |
//! |                        |                  | `actuator` samples x states, values of one `start:stop:step`   |
//! | [`SLOW_POINTS`]        | 10^5             | `df --all-branches` or `--method integrate` points (~1 ms      |
//! |                        |                  | each), `limit-cycles` cases (~3 ms each), study cases          |
//! | [`CURVES`]             | 10^3             | `boundaries` loops and boundary-mode `verify` (a0, wn) pairs,  |
//! |                        |                  | and x points-per-branch, `verify --a1/--cycle` runs            |
//! | [`SIM_PERIODS`]        | 10^5             | engine periods of one simulated run, `t_end max(wn, 1)/(2 pi)` |
//! |                        |                  | (`simulate`, `orbit`, `verify` runs; ~3e5 s at wn = 2 rad/s)   |
//! | [`ATTRACTOR_PERIODS`]  | 3 x 10^4         | engine periods of an `attractor` study, `(transient + time)    |
//! |                        |                  | max(wn, 1) / (2 pi)` (~9.4e4 s at wn = 2 rad/s)               |
//! | [`SAMPLES`]            | 10^7             | rows of a `simulate --csv` time history, `t_end / sample_dt`   |
//! | memory                 | 1/4 of the RAM   | an estimate of the bytes the output needs (forced: all of it)  |
//! | [`MAX_INPUT_BYTES`]    | 1 MiB            | size of a vehicle, loop or study file; at most this much read  |

use crate::error::{Error, Result};

/// Largest engine natural frequency `wn`, rad/s: the describing-function searches go down to
/// `w = 0.05` rad/s ([`crate::balance::SearchBox::default`]) and the engine's steady states are
/// enumerated for frequency ratios `w/wn >= 1e-3` ([`crate::actuator::MIN_ENUMERATION_OMEGA`]),
/// so `wn <= 0.05 / 1e-3 = 50` rad/s.
pub const MAX_ENGINE_WN: f64 = 50.0;

/// Largest order of a loop's `L(s)` (a general loop file's `den` degree or `a` size, a vehicle
/// loop's states). Found by the `loop_file` fuzz target: a `den` of degree 163 with entries near
/// 1e90 took 2.7 s to read back; a vehicle file with 401 bending modes expanded into infinite
/// coefficients. Launch-vehicle loops are of order 10-30.
pub const MAX_LOOP_ORDER: usize = 60;

/// A limit on one kind of work.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limit {
    /// Largest count allowed without forcing.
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

/// Largest input file read (vehicle, loop, study), bytes.
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// The product of the list lengths, without overflow.
pub fn product(lens: &[usize]) -> u128 {
    lens.iter()
        .fold(1u128, |acc, &n| acc.saturating_mul(n as u128))
}

/// Refuses `count` above `limit` unless `force`; `what` describes the work
/// (`df grid xi x omega-ratio x sigma = 1 x 1000 x 1000`).
///
/// # Errors
///
/// [`Error::OverLimit`] naming the work, the count and the limit.
pub fn check(what: &str, count: u128, limit: Limit, force: bool) -> Result<()> {
    if count > limit.max && !force {
        return Err(Error::OverLimit {
            what: what.to_string(),
            count,
            max: limit.max,
            unit: limit.unit,
        });
    }
    Ok(())
}

/// Engine periods in `t` s, `t max(wn, 1) / (2 pi)` rounded up (`None` when not finite).
pub fn engine_periods(t: f64, wn: f64) -> Option<u128> {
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

/// A simulated run's length in engine periods, checked against [`SIM_PERIODS`]; `name` is the
/// option or key that sets the time (`t-end`).
///
/// # Errors
///
/// Over the limit without `force`. A time that is not finite passes here: the analysis names it.
pub fn check_run(name: &str, t_end: f64, wn: f64, force: bool) -> Result<()> {
    let Some(count) = engine_periods(t_end, wn) else {
        return Ok(());
    };
    check(
        &format!(
            "--{name} {} s at wn = {} rad/s",
            crate::error::show(t_end),
            crate::error::show(wn)
        ),
        count,
        SIM_PERIODS,
        force,
    )
}

/// The length of an `attractor` study in engine periods, checked against [`ATTRACTOR_PERIODS`].
///
/// # Errors
///
/// Over the limit without `force`.
pub fn check_attractor(time: f64, transient: f64, wn: f64, force: bool) -> Result<()> {
    let Some(count) = engine_periods(time + transient, wn) else {
        return Ok(());
    };
    check(
        &format!(
            "--time {} s + --transient {} s at wn = {} rad/s",
            crate::error::show(time),
            crate::error::show(transient),
            crate::error::show(wn)
        ),
        count,
        ATTRACTOR_PERIODS,
        force,
    )
}

/// The machine's memory, bytes (`MemTotal` of `/proc/meminfo`; 4 GiB if unknown).
pub fn total_memory() -> u128 {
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
/// memory (unless `force`), and above all of it in any case.
///
/// # Errors
///
/// [`Error::OverMemory`] naming the work and both sizes.
pub fn check_memory(what: &str, count: u128, bytes_each: u128, force: bool) -> Result<()> {
    let need = count.saturating_mul(bytes_each);
    let total = total_memory();
    let (cap, of) = if force {
        (total, "the machine's memory")
    } else {
        (total / 4, "a quarter of the machine's memory")
    };
    if need > cap {
        return Err(Error::OverMemory {
            what: what.to_string(),
            need,
            cap,
            of,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_engine_bound_follows_from_the_search_box_and_the_enumeration() {
        let w_min = crate::balance::SearchBox::default().w_min;
        let bound = w_min / crate::actuator::MIN_ENUMERATION_OMEGA;
        assert!(
            (bound - MAX_ENGINE_WN).abs() <= 1e-12 * MAX_ENGINE_WN,
            "{bound}"
        );
    }

    #[test]
    fn counts_over_a_limit_are_refused_unless_forced() {
        assert!(check("x", POINTS.max, POINTS, false).is_ok());
        let e = check("grid a x b = 2 x 3", POINTS.max + 1, POINTS, false).unwrap_err();
        assert!(matches!(e, Error::OverLimit { count, .. } if count == POINTS.max + 1));
        let text = e.to_string();
        assert!(
            text.starts_with(
                "grid a x b = 2 x 3: 1.000e7 points is over the limit of 1.000e7 points"
            ),
            "{text}"
        );
        assert!(check("x", u128::MAX, POINTS, true).is_ok());
        // Products never overflow: they saturate, and are refused.
        assert_eq!(product(&[usize::MAX, usize::MAX, 2]), u128::MAX);
        assert!(check("x", product(&[usize::MAX, 3]), CURVES, false).is_err());
    }

    #[test]
    fn run_lengths_are_counted_in_engine_periods() {
        // 2 pi s at wn = 1 rad/s is one period; wn below 1 counts as 1.
        assert_eq!(engine_periods(std::f64::consts::TAU, 1.0), Some(1));
        assert_eq!(engine_periods(std::f64::consts::TAU, 0.5), Some(1));
        assert_eq!(engine_periods(f64::NAN, 1.0), None);
        assert_eq!(engine_periods(1e300, 2.0), Some(u128::MAX));
        assert!(check_run("t-end", 3e5, 2.0, false).is_ok());
        assert!(check_run("t-end", 4e5, 2.0, false).is_err());
        assert!(check_attractor(9e4, 0.0, 2.0, false).is_ok());
        assert!(check_attractor(9e4, 1e4, 2.0, false).is_err());
    }

    #[test]
    fn memory_beyond_the_machine_is_refused_even_when_forced() {
        assert!(check_memory("x", 1, 1, false).is_ok());
        let e = check_memory("x", u128::MAX, 2, true).unwrap_err();
        assert!(e.to_string().contains("the machine's memory"), "{e}");
    }
}
