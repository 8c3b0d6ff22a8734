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
//! | [`BRANCH_SCANS`]       | 3 x 10^5         | steady-state scans of an every-branch engine table           |
//! |                        |                  | (`limit-cycles --all-branches`; grows as `wn`, [`every_branch_work`]) |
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
/// Steady-state scans of an every-branch engine table ([`every_branch_work`]).
pub const BRANCH_SCANS: Limit = Limit {
    max: 300_000,
    unit: "steady-state scans",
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

/// The work of tabulating every branch of an engine of natural frequency `wn` (rad/s) on a
/// search grid of `n_sigma` amplitudes and `n_w` frequencies log-spaced over `[w_min, w_max]`
/// rad/s: the enumeration of every steady state at a cell scans the free motion for contacts over
/// a length that grows as `1/Omega = wn/w`, so the count is `n_sigma sum_w max(1, wn/w)` (rounded
/// up). Measured (CLI `limit-cycles --all-branches`, default box, `xi = 0.27`, the machine at load
/// 10 on 2 cores): 52,800 scans at `wn = 2` took 9.6 s of CPU, 264,000 at `wn = 10` 29 s; the
/// fuzzer's `wn = 37.3` (985,000) ran for over 100 s. [`BRANCH_SCANS`] keeps the paper's engines
/// (`wn` 2-5) and refuses above about `wn = 11` on the default box. `None` for bad input.
pub fn every_branch_work(
    wn: f64,
    n_sigma: usize,
    n_w: usize,
    w_min: f64,
    w_max: f64,
) -> Option<u128> {
    if !(wn > 0.0 && wn.is_finite() && w_min > 0.0 && w_max >= w_min && w_max.is_finite()) {
        return None;
    }
    let (la, lb) = (w_min.ln(), w_max.ln());
    let steps = n_w.saturating_sub(1).max(1) as f64;
    let per_sigma: f64 = (0..n_w)
        .map(|i| {
            let w = (la + (lb - la) * i as f64 / steps).exp();
            (wn / w).max(1.0)
        })
        .sum();
    let total = (per_sigma * n_sigma as f64).ceil();
    Some(if total >= u128::MAX as f64 {
        u128::MAX
    } else {
        total as u128
    })
}

/// Refuses an every-branch engine table whose [`every_branch_work`] is over [`BRANCH_SCANS`]
/// (unless forced).
///
/// # Errors
///
/// [`Error::OverLimit`] naming `wn`; [`Error::InvalidParameter`] for a non-finite `wn` or grid.
pub fn check_every_branch(
    wn: f64,
    n_sigma: usize,
    n_w: usize,
    w_min: f64,
    w_max: f64,
    force: bool,
) -> Result<()> {
    let Some(count) = every_branch_work(wn, n_sigma, n_w, w_min, w_max) else {
        return Err(Error::invalid(
            "wn",
            wn,
            "must be a finite number > 0 (with a finite frequency range)",
        ));
    };
    check(
        &format!(
            "every branch of the engine with wn = {wn} rad/s on a {n_sigma} x {n_w} grid from w = {w_min} rad/s (a scan per cell growing as wn/w)"
        ),
        count,
        BRANCH_SCANS,
        force,
    )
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

    /// Issue 22 item 5 (`fuzz/README.md`): `limit-cycles --beta-limit 1e-12 --wn 37.297 --xi
    /// 0.27448 --a0 27.45 --a1 27.45 --all-branches` had not finished after 25 s (over 100 s on
    /// the loaded machine; the cost is wn's, not the stop's). It is refused at once; the paper's
    /// engines are not.
    #[test]
    fn every_branch_tables_of_fast_engines_are_refused_unless_forced() {
        let b = crate::balance::SearchBox::default();
        let work = |wn| every_branch_work(wn, b.n_sigma, b.n_w, b.w_min, b.w_max).unwrap();
        // At wn below w_min every cell costs one scan.
        assert_eq!(work(0.01), (b.n_sigma * b.n_w) as u128);
        // The sum against its integral: n_sigma (n_w - 1)/ln(w_max/w_min) wn (1/w_min - 1/w_max),
        // within the trapezoid's end correction.
        let integral = b.n_sigma as f64 * (b.n_w - 1) as f64 / (b.w_max / b.w_min).ln()
            * 2.0
            * (1.0 / b.w_min - 1.0 / b.w_max);
        let w2 = work(2.0) as f64;
        assert!(w2 > integral && w2 < integral * 1.2, "{w2} vs {integral}");
        for wn in [2.0, 3.0, 4.0, 5.0, 10.0] {
            let c = check_every_branch(wn, b.n_sigma, b.n_w, b.w_min, b.w_max, false);
            assert!(c.is_ok(), "wn {wn}: {c:?}");
        }
        let e = check_every_branch(37.297, b.n_sigma, b.n_w, b.w_min, b.w_max, false).unwrap_err();
        assert!(matches!(e, Error::OverLimit { .. }), "{e}");
        assert!(e.to_string().contains("wn = 37.297"), "{e}");
        assert!(check_every_branch(37.297, b.n_sigma, b.n_w, b.w_min, b.w_max, true).is_ok());
        assert!(check_every_branch(f64::NAN, 2, 2, 1.0, 2.0, true).is_err());
    }

    #[test]
    fn memory_beyond_the_machine_is_refused_even_when_forced() {
        assert!(check_memory("x", 1, 1, false).is_ok());
        let e = check_memory("x", u128::MAX, 2, true).unwrap_err();
        assert!(e.to_string().contains("the machine's memory"), "{e}");
    }
}
