//! Describing functions of static nonlinearities in closed form, with a quadrature oracle.
//!
//! A tour of the module:
//!
//! 1. Free functions, one per element, return the sinusoidal-input describing function `N(A)` in
//!    closed form: [`saturation`], [`dead_zone`], [`relay`], [`relay_hysteresis`], [`backlash`] and
//!    [`sine`] (the element `y = sin(x)`, whose describing function needs [`bessel_j1`]).
//! 2. [`StaticNonlinearity`] carries an element and its parameters (serde, kebab-case `kind` tag) and
//!    offers [`StaticNonlinearity::describing_function`], the time-domain curve
//!    [`StaticNonlinearity::output`] (with the element's memory for the hysteretic ones) and one
//!    steady-state period of the response, [`StaticNonlinearity::periodic_response`].
//! 3. [`quadrature`] is the slow, obviously correct oracle: the fundamental of the output over one
//!    period by composite Gauss–Legendre quadrature, split at the element's breakpoints, with the
//!    memory of hysteretic elements run over the period. Every closed form is tested against it.
//!
//! # Convention
//!
//! The input is `x = A sin(theta)`, `theta = w t`, `A > 0`. The fundamental harmonic of the (steady,
//! periodic) output `y(theta)` is `b1 sin(theta) + a1 cos(theta)` with
//!
//! ```text
//! b1 = (1/pi) int_0^{2 pi} y(theta) sin(theta) dtheta,   a1 = (1/pi) int_0^{2 pi} y(theta) cos(theta) dtheta,
//! N(A) = (b1 + j a1) / A.
//! ```
//!
//! So `N` is the complex gain from the input phasor to the output's fundamental phasor: a fundamental
//! that **lags** the input (relay with hysteresis, backlash) has `a1 < 0`, i.e. a **negative phase**
//! `arg N < 0`. None of these describing functions depends on the frequency `w`.
//!
//! Parameters (all in the input's units unless said otherwise):
//!
//! | element | parameters | `N(A)` |
//! | --- | --- | --- |
//! | `saturation` | slope `k`, breakpoint `delta` (output limit `k delta`) | `k` for `A <= delta`, else `(2k/pi)[asin d + d sqrt(1-d^2)]`, `d = delta/A` |
//! | `dead-zone` | slope `k`, half-width `delta` | `0` for `A <= delta`, else `k - N_sat` |
//! | `relay` | output level `M` | `4M/(pi A)` |
//! | `relay-hysteresis` | level `M`, half-width `h` of the loop (switches at `x = +-h`) | `4M/(pi A) (sqrt(1-(h/A)^2) - j h/A)`, `A >= h` only |
//! | `backlash` | slope `k`, **half-gap** `b` (total gap `2b`) | see [`backlash`], `0` for `A <= b` |
//! | `sine` | none | `2 J1(A)/A` |
//!
//! # Numerical hazards
//!
//! * The describing function keeps only the fundamental. It predicts limit cycles well only when the
//!   linear part filters the harmonics (the filter hypothesis); it is weakest for the relays (square
//!   waves, third harmonic one third of the fundamental) and for the sine element at large `A`, whose
//!   output is rich in harmonics.
//! * Relay with hysteresis: for `A < h` the relay never switches, its output is a constant whose sign
//!   depends on the history, and the describing function is **undefined**; it is reported as an
//!   [`Error::InvalidParameter`] on `amplitude`. At `A = h`, the edge of the domain, the input just
//!   reaches the switching points at its peaks and `N = -j 4M/(pi h)` (phase `-90` degrees, the
//!   limit from above; `dN/dA` is infinite there). Harmonic balance can have its solution exactly
//!   on this edge (around an integrator, where the exact motion is a triangle wave of peak `h`):
//!   [`crate::nonlinearity::Nonlinearity::domain_edge`] tells the search where to look.
//! * Backlash: for `A <= b` the input never takes up the gap and `N = 0` (the output stays where it
//!   was; the periodic response is drawn with the output centred at 0).
//! * Dead zone just above the breakpoint: `N = k - N_sat` is computed as a difference and is accurate
//!   to about `1e-16 k` in absolute terms, not relative to its (tiny) value.
//! * The closed forms are written in `e = (A - delta)/A` rather than `1 - delta/A` where a difference
//!   near 1 would cancel.
//!
//! # References
//!
//! * A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear System
//!   Design*, McGraw-Hill, 1968: chapter 2 (the sinusoidal-input describing function, its definition
//!   and the piecewise-linear and hysteretic elements) and appendix B (the table of sinusoidal-input
//!   describing functions).
//! * M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions*, NBS AMS 55, 1964:
//!   9.1.10 (ascending series of `J_n`), 9.1.27 (recurrence), 9.1.42–9.1.46 (Jacobi–Anger expansions and
//!   `1 = J0 + 2 J2 + 2 J4 + ...`), 9.2.5, 9.2.9, 9.2.10 (Hankel's asymptotic expansion), 9.12 (Miller's
//!   backward recurrence).
//! * NIST Digital Library of Mathematical Functions, sections 10.2, 10.12, 10.17 and 10.74(iii).

pub mod dual;
pub mod quadrature;
pub mod shapes;

use std::f64::consts::{FRAC_PI_2, PI};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_finite, require_non_negative, require_positive, Error, Result};
use crate::labels::{BranchKind, BranchLabel, DfPoint, StaticKind};

/// Arguments up to this use the ascending power series of `J1` (A&S 9.1.10). The largest term at
/// `x = 4` is about 3, so the cancellation costs at most a few units of `1e-16` absolutely.
const J1_SERIES_MAX: f64 = 4.0;

/// Arguments above [`J1_SERIES_MAX`] and up to this use Miller's backward recurrence; beyond it,
/// Hankel's asymptotic expansion, whose smallest term near `x = 25` is below `1e-20`.
const J1_MILLER_MAX: f64 = 25.0;

/// Bessel function of the first kind of order one, `J1(x)`, for any real `x`.
///
/// Three methods, each used where it is accurate to a few units of `1e-16` absolutely:
///
/// * `|x| <= 4`: the ascending series `J1(x) = sum_m (-1)^m (x/2)^(2m+1) / (m! (m+1)!)`
///   (A&S 9.1.10, DLMF 10.2.2);
/// * `4 < |x| <= 25`: Miller's backward recurrence `J_(n-1) = (2n/x) J_n - J_(n+1)` (A&S 9.1.27)
///   from an order well above `x`, normalised by `1 = J0 + 2 (J2 + J4 + ...)` (A&S 9.1.46; A&S 9.12,
///   DLMF 10.74(iii));
/// * `|x| > 25`: Hankel's expansion `J1(x) = sqrt(2/(pi x)) (P cos chi - Q sin chi)`,
///   `chi = x - 3 pi/4` (A&S 9.2.5, 9.2.9, 9.2.10; DLMF 10.17.3), with `cos chi`, `sin chi` expanded
///   from `cos x`, `sin x` so that no phase is lost in forming `chi` for large `x`.
///
/// `J1` is odd. `J1(+-inf) = 0` (the limit); `J1(NaN)` is NaN. Tested against tabulated values and the
/// zeros of `J1` to `1e-13` (see the tests of this module).
///
/// ```
/// let j = dfstab::statics::bessel_j1(1.0);
/// assert!((j - 0.440_050_585_744_933_5).abs() < 1e-15);
/// ```
pub fn bessel_j1(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return -bessel_j1(-x);
    }
    if x.is_infinite() {
        return 0.0;
    }
    if x <= J1_SERIES_MAX {
        j1_series(x)
    } else if x <= J1_MILLER_MAX {
        j1_miller(x)
    } else {
        j1_hankel(x)
    }
}

/// Ascending series (A&S 9.1.10) for `0 <= x <= J1_SERIES_MAX`.
fn j1_series(x: f64) -> f64 {
    let half = 0.5 * x;
    let q = -half * half;
    let mut term = half;
    let mut sum = half;
    for m in 1..60 {
        let mf = m as f64;
        term *= q / (mf * (mf + 1.0));
        sum += term;
        if term.abs() <= 1e-18 * sum.abs() || term == 0.0 {
            break;
        }
    }
    sum
}

/// Miller's backward recurrence (A&S 9.1.27, 9.1.46, 9.12) for moderate `x > 0`.
fn j1_miller(x: f64) -> f64 {
    // Start at an even order far above x: J_n(x) decays like (e x / 2n)^n there, so the unwanted
    // growing solution's contamination is below 1e-20 at n = 1 for x <= 25.
    let start = 2 * ((1.2 * x + 40.0) / 2.0).ceil() as usize;
    let two_over_x = 2.0 / x;
    let mut next = 0.0_f64; // f_(n+1)
    let mut cur = 1e-280_f64; // f_n, arbitrary scale
    let mut norm = 0.0_f64; // 2 (f_2 + f_4 + ...) accumulated so far
    let mut j1 = 0.0_f64;
    let mut n = start;
    while n > 0 {
        if n % 2 == 0 {
            norm += 2.0 * cur;
        }
        let prev = (n as f64) * two_over_x * cur - next;
        next = cur;
        cur = prev;
        n -= 1;
        if n == 1 {
            j1 = cur;
        }
        // Rescale to keep the numbers in range; the ratio j1/norm is unchanged.
        if cur.abs() > 1e200 {
            cur *= 1e-200;
            next *= 1e-200;
            norm *= 1e-200;
            j1 *= 1e-200;
        }
    }
    // `cur` is now f_0.
    j1 / (norm + cur)
}

/// Hankel's asymptotic expansion (A&S 9.2.5, 9.2.9, 9.2.10) for large `x`.
fn j1_hankel(x: f64) -> f64 {
    const MU: f64 = 4.0; // 4 nu^2 for nu = 1
    let eight_x = 8.0 * x;
    let mut p = 1.0_f64;
    let mut q = 0.0_f64;
    let mut term = 1.0_f64; // a_k(1) / x^k, without sign
    let mut last = f64::INFINITY;
    for k in 1..200 {
        let odd = (2 * k - 1) as f64;
        term *= (MU - odd * odd) / (k as f64 * eight_x);
        let size = term.abs();
        // The series is asymptotic: stop at the smallest term.
        if size >= last {
            break;
        }
        last = size;
        // P takes the even k with signs (-1)^(k/2); Q the odd k with signs (-1)^((k-1)/2). The factor
        // (mu - (2k-1)^2) is itself negative from k = 2 on; `term` carries that sign.
        match k % 4 {
            0 => p += term,
            1 => q += term,
            2 => p -= term,
            _ => q -= term,
        }
        if size < 1e-17 {
            break;
        }
    }
    let (s, c) = x.sin_cos();
    // cos(x - 3pi/4) = (s - c)/sqrt2, sin(x - 3pi/4) = -(s + c)/sqrt2.
    (p * (s - c) + q * (s + c)) / (PI * x).sqrt()
}

/// Describing function of the ideal saturation: slope `slope` (`k`) for `|x| <= breakpoint`
/// (`delta`), output held at `+-k delta` beyond.
///
/// `N = k` for `A <= delta`, else `N = (2k/pi) [asin(d) + d sqrt(1 - d^2)]` with `d = delta/A`;
/// real (no phase shift). Gelb & Vander Velde (1968), ch. 2 and appendix B.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `slope`, `breakpoint` or `amplitude` unless each is finite and
/// `> 0`.
///
/// ```
/// let n = dfstab::statics::saturation(2.0, 1.0, 0.5).unwrap();
/// assert!((n.re - 2.0).abs() < 1e-15 && n.im.abs() < 1e-15);
/// ```
pub fn saturation(slope: f64, breakpoint: f64, amplitude: f64) -> Result<Complex64> {
    let k = require_positive("slope", slope)?;
    let delta = require_positive("breakpoint", breakpoint)?;
    let a = require_positive("amplitude", amplitude)?;
    Ok(Complex64::new(k * saturation_fraction(delta, a), 0.0))
}

/// `(2/pi)[asin d + d sqrt(1-d^2)]` for `d = delta/a < 1`, 1 otherwise (the saturation's `N/k`).
fn saturation_fraction(delta: f64, a: f64) -> f64 {
    if a <= delta {
        return 1.0;
    }
    let d = delta / a;
    let e = (a - delta) / a; // 1 - d without cancellation
    let root = (e * (1.0 + d)).sqrt(); // sqrt(1 - d^2)
    (2.0 / PI) * (d.asin() + d * root)
}

/// Describing function of the dead zone: output 0 for `|x| <= half_width` (`delta`), slope `slope`
/// (`k`) beyond, `y = k (x - delta sgn x)`.
///
/// `N = 0` for `A <= delta`, else `N = k - (2k/pi) [asin(d) + d sqrt(1 - d^2)]`, `d = delta/A`: the
/// dead zone is the linear gain minus the saturation with the same slope and breakpoint. Real.
/// Gelb & Vander Velde (1968), ch. 2 and appendix B.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `slope` or `amplitude` unless finite and `> 0`, or `half_width`
/// unless finite and `>= 0` (0 gives the linear gain `k`).
pub fn dead_zone(slope: f64, half_width: f64, amplitude: f64) -> Result<Complex64> {
    let k = require_positive("slope", slope)?;
    let delta = require_non_negative("half_width", half_width)?;
    let a = require_positive("amplitude", amplitude)?;
    Ok(Complex64::new(
        k * (1.0 - saturation_fraction(delta, a)),
        0.0,
    ))
}

/// Describing function of the ideal relay `y = M sgn(x)` with output level `level` (`M`).
///
/// `N = 4M/(pi A)`, real. Gelb & Vander Velde (1968), ch. 2 and appendix B.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `level` or `amplitude` unless finite and `> 0`;
/// [`Error::Numerical`] if `4M/(pi A)` overflows.
pub fn relay(level: f64, amplitude: f64) -> Result<Complex64> {
    let m = require_positive("level", level)?;
    let a = require_positive("amplitude", amplitude)?;
    finite_relay(Complex64::new(4.0 * m / (PI * a), 0.0))
}

/// `4M/(pi A)` overflows for extreme `M/A`; say so instead of returning infinity.
fn finite_relay(n: Complex64) -> Result<Complex64> {
    if n.re.is_finite() && n.im.is_finite() {
        Ok(n)
    } else {
        Err(Error::Numerical {
            what: "relay describing function",
            detail: "4M/(pi A) overflows: level / amplitude is too large".to_string(),
        })
    }
}

/// Describing function of the relay with hysteresis: output `+-M` (`level`), switching to `+M` when
/// `x` rises to `+h` and to `-M` when `x` falls to `-h` (`h` = `half_width`, the loop is `2h` wide).
///
/// For `A >= h`: `N = 4M/(pi A) (sqrt(1 - (h/A)^2) - j h/A)`; the fundamental lags the input by
/// `asin(h/A)` (90 degrees at `A = h`, where the input just reaches the switching points at its
/// peaks). Gelb & Vander Velde (1968), ch. 2 and appendix B.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `level` or `amplitude` unless finite and `> 0`, `half_width`
/// unless finite and `>= 0`, and `amplitude` when `A < h`: the relay then never switches and the
/// describing function is undefined.
///
/// ```
/// let n = dfstab::statics::relay_hysteresis(1.0, 0.5, 1.0).unwrap();
/// assert!(n.im < 0.0); // a lag is a negative phase
/// assert!(dfstab::statics::relay_hysteresis(1.0, 0.5, 0.4).is_err());
/// // At the edge of the domain, A = h: N = -j 4M/(pi h).
/// let edge = dfstab::statics::relay_hysteresis(1.0, 0.5, 0.5).unwrap();
/// assert!(edge.re == 0.0 && (edge.im + 8.0 / std::f64::consts::PI).abs() < 1e-15);
/// ```
pub fn relay_hysteresis(level: f64, half_width: f64, amplitude: f64) -> Result<Complex64> {
    let m = require_positive("level", level)?;
    let h = require_non_negative("half_width", half_width)?;
    let a = require_positive("amplitude", amplitude)?;
    require_switching(h, a)?;
    let r = h / a;
    let e = (a - h) / a; // 1 - r without cancellation
    let root = (e * (1.0 + r)).sqrt(); // sqrt(1 - r^2)
    finite_relay(Complex64::new(root, -r) * (4.0 * m / (PI * a)))
}

/// The relay with hysteresis switches only for `A >= h`.
fn require_switching(h: f64, a: f64) -> Result<()> {
    if a >= h {
        Ok(())
    } else {
        Err(Error::invalid(
            "amplitude",
            a,
            format!(
                "must be at least the hysteresis half-width h = {h}: for A < h the relay never \
                 switches and its describing function is undefined"
            ),
        ))
    }
}

/// Describing function of backlash (play): slope `slope` (`k`), **half-gap** `half_gap` (`b`), so
/// the total gap (dead travel on reversal) is `2b`. The output follows `k (x - b)` while the input
/// rises and pushes it, `k (x + b)` while the input falls and pushes it, and stays put in between.
///
/// For `A > b`, with `d = b/A`:
///
/// ```text
/// Re N = (k/pi) [pi/2 + asin(1 - 2d) + 2 (1 - 2d) sqrt(d (1 - d))]
/// Im N = -(4 k/pi) d (1 - d)
/// ```
///
/// (Gelb & Vander Velde (1968), ch. 2 and appendix B; when comparing with other tables, check
/// whether their `b` is the half-gap, as here, or the total gap), evaluated as `Re N = (2k/pi)[asin(sqrt(1-d)) + (1-2d) sqrt(d (1-d))]`, the same by
/// `pi/2 + asin(1-2d) = 2 asin(sqrt(1-d))`, which does not cancel near `A = b`. `N = 0` for
/// `A <= b`. The phase is negative (a lag).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `slope` or `amplitude` unless finite and `> 0`, or `half_gap`
/// unless finite and `>= 0` (0 gives the linear gain `k`).
pub fn backlash(slope: f64, half_gap: f64, amplitude: f64) -> Result<Complex64> {
    let k = require_positive("slope", slope)?;
    let b = require_non_negative("half_gap", half_gap)?;
    let a = require_positive("amplitude", amplitude)?;
    if a <= b {
        return Ok(Complex64::new(0.0, 0.0));
    }
    let d = b / a;
    let e = (a - b) / a; // 1 - d
    let root = (d * e).sqrt();
    let re = (2.0 * k / PI) * (e.sqrt().asin() + (e - d) * root);
    let im = -(4.0 * k / PI) * d * e;
    Ok(Complex64::new(re, im))
}

/// Describing function of the element `y = sin(x)`: `N = 2 J1(A) / A`, real, tending to 1 as
/// `A -> 0`.
///
/// From the Jacobi–Anger expansion `sin(A sin theta) = 2 sum_k J_(2k+1)(A) sin((2k+1) theta)`
/// (A&S 9.1.43, DLMF 10.12.3), whose fundamental is `2 J1(A) sin theta`; the describing function
/// is defined as in Gelb & Vander Velde (1968), ch. 2. Below `A = 1e-4` the series `1 - A^2/8` is used
/// (its error is below `1e-18`).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `amplitude` unless finite and `> 0`.
pub fn sine(amplitude: f64) -> Result<Complex64> {
    let a = require_positive("amplitude", amplitude)?;
    let n = if a < 1e-4 {
        1.0 - a * a / 8.0
    } else {
        2.0 * bessel_j1(a) / a
    };
    Ok(Complex64::new(n, 0.0))
}

/// A static nonlinearity with its parameters. Serialized with a `kind` tag in kebab-case, e.g.
/// `{"kind": "saturation", "slope": 1.0, "breakpoint": 0.5}` or `kind = "sine"` in TOML. Unknown
/// keys are refused (serde cannot check them for the parameterless `sine`, which ignores them).
///
/// The describing-function convention (`x = A sin theta`, `N = (b1 + j a1)/A`, a lag is a negative
/// phase) and the formulas are in the [module documentation](self).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum StaticNonlinearity {
    /// Ideal saturation, see [`saturation`].
    Saturation {
        /// Slope `k` of the linear range (> 0).
        slope: f64,
        /// Input breakpoint `delta` where the output saturates at `k delta` (> 0).
        breakpoint: f64,
    },
    /// Dead zone, see [`dead_zone`].
    #[serde(rename_all = "snake_case")]
    DeadZone {
        /// Slope `k` outside the dead zone (> 0).
        slope: f64,
        /// Half-width `delta` of the dead zone (>= 0).
        half_width: f64,
    },
    /// Ideal relay, see [`relay`].
    Relay {
        /// Output level `M` (> 0).
        level: f64,
    },
    /// Relay with hysteresis, see [`relay_hysteresis`].
    #[serde(rename_all = "snake_case")]
    RelayHysteresis {
        /// Output level `M` (> 0).
        level: f64,
        /// Half-width `h` of the hysteresis loop: switching at `x = +-h` (>= 0).
        half_width: f64,
    },
    /// Backlash, see [`backlash`].
    #[serde(rename_all = "snake_case")]
    Backlash {
        /// Slope `k` (> 0).
        slope: f64,
        /// Half-gap `b`; the total gap is `2b` (>= 0).
        half_gap: f64,
    },
    /// The element `y = sin(x)`, see [`sine`].
    Sine,
    /// Piecewise linear through a table of points, extended by its end slopes
    /// ([`shapes`]).
    Table {
        /// The points `(x, y)`, inputs strictly increasing.
        points: shapes::Table,
    },
    /// The polynomial `sum_k c_k (x + input_offset)^k + output_offset` ([`shapes`]).
    #[serde(rename_all = "snake_case")]
    Polynomial {
        /// `c_0, c_1, ...`, lowest power first.
        coefficients: shapes::Coefficients,
        /// Added to the input (default 0).
        #[serde(default)]
        input_offset: f64,
        /// Added to the output (default 0).
        #[serde(default)]
        output_offset: f64,
    },
    /// Dead zone plus relay: `0` for `|x + input_offset| < half_width`, `+-level` beyond, plus
    /// `output_offset` ([`shapes`]).
    #[serde(rename_all = "snake_case")]
    ThreeLevelRelay {
        /// Output level `M` (> 0).
        level: f64,
        /// Half-width `d` of the dead band (> 0).
        half_width: f64,
        /// Added to the input (default 0).
        #[serde(default)]
        input_offset: f64,
        /// Added to the output (default 0).
        #[serde(default)]
        output_offset: f64,
    },
    /// Saturation with its own lower and upper output limits:
    /// `clamp(slope (x + input_offset), lower, upper) + output_offset` ([`shapes`]).
    #[serde(rename_all = "snake_case")]
    AsymmetricSaturation {
        /// Slope `k` between the limits (> 0).
        slope: f64,
        /// Lower output limit (< `upper`).
        lower: f64,
        /// Upper output limit.
        upper: f64,
        /// Added to the input (default 0).
        #[serde(default)]
        input_offset: f64,
        /// Added to the output (default 0).
        #[serde(default)]
        output_offset: f64,
    },
}

impl StaticNonlinearity {
    /// Builds and validates an element from the generic parameters used on the command line:
    /// `slope` (saturation, dead zone, backlash), `limit` (the saturation breakpoint, the dead-zone
    /// half-width, the hysteresis half-width or the backlash half-gap) and `level` (relays).
    /// Parameters the kind does not use are ignored.
    ///
    /// # Errors
    ///
    /// As [`StaticNonlinearity::validate`], naming the element's own parameter (`breakpoint`,
    /// `half_width`, `half_gap`, ...).
    pub fn from_kind(kind: StaticKind, slope: f64, limit: f64, level: f64) -> Result<Self> {
        let nl = match kind {
            StaticKind::Saturation => StaticNonlinearity::Saturation {
                slope,
                breakpoint: limit,
            },
            StaticKind::DeadZone => StaticNonlinearity::DeadZone {
                slope,
                half_width: limit,
            },
            StaticKind::Relay => StaticNonlinearity::Relay { level },
            StaticKind::RelayHysteresis => StaticNonlinearity::RelayHysteresis {
                level,
                half_width: limit,
            },
            StaticKind::Backlash => StaticNonlinearity::Backlash {
                slope,
                half_gap: limit,
            },
            StaticKind::Sine => StaticNonlinearity::Sine,
            StaticKind::ThreeLevelRelay => StaticNonlinearity::ThreeLevelRelay {
                level,
                half_width: limit,
                input_offset: 0.0,
                output_offset: 0.0,
            },
            other => {
                return Err(Error::invalid(
                    "kind",
                    f64::NAN,
                    format!(
                        "a {other} element is built from its own parameters (a loop file or the library), not from slope, limit and level"
                    ),
                ))
            }
        };
        nl.validate()?;
        Ok(nl)
    }

    /// The element's kind.
    pub fn kind(&self) -> StaticKind {
        match self {
            StaticNonlinearity::Saturation { .. } => StaticKind::Saturation,
            StaticNonlinearity::DeadZone { .. } => StaticKind::DeadZone,
            StaticNonlinearity::Relay { .. } => StaticKind::Relay,
            StaticNonlinearity::RelayHysteresis { .. } => StaticKind::RelayHysteresis,
            StaticNonlinearity::Backlash { .. } => StaticKind::Backlash,
            StaticNonlinearity::Sine => StaticKind::Sine,
            StaticNonlinearity::Table { .. } => StaticKind::Table,
            StaticNonlinearity::Polynomial { .. } => StaticKind::Polynomial,
            StaticNonlinearity::ThreeLevelRelay { .. } => StaticKind::ThreeLevelRelay,
            StaticNonlinearity::AsymmetricSaturation { .. } => StaticKind::AsymmetricSaturation,
        }
    }

    /// Checks the parameters: slopes, breakpoint and levels finite and `> 0`; half-widths and the
    /// half-gap finite and `>= 0`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming the first offending parameter.
    pub fn validate(&self) -> Result<()> {
        match *self {
            StaticNonlinearity::Saturation { slope, breakpoint } => {
                require_positive("slope", slope)?;
                require_positive("breakpoint", breakpoint)?;
            }
            StaticNonlinearity::DeadZone { slope, half_width } => {
                require_positive("slope", slope)?;
                require_non_negative("half_width", half_width)?;
            }
            StaticNonlinearity::Relay { level } => {
                require_positive("level", level)?;
            }
            StaticNonlinearity::RelayHysteresis { level, half_width } => {
                require_positive("level", level)?;
                require_non_negative("half_width", half_width)?;
            }
            StaticNonlinearity::Backlash { slope, half_gap } => {
                require_positive("slope", slope)?;
                require_non_negative("half_gap", half_gap)?;
            }
            StaticNonlinearity::Sine => {}
            _ => self.validate_shape()?,
        }
        Ok(())
    }

    /// The lower edge of the describing function's domain where `N` is nonzero on the edge:
    /// `h` for the relay with hysteresis (`h > 0`), below which it never switches; `None` for the
    /// other elements, whose `N` is defined for every amplitude (dead zone and backlash have
    /// `N = 0` below their breakpoint, where `1 + N G = 0` has no solution).
    pub fn domain_edge(&self) -> Option<f64> {
        match *self {
            StaticNonlinearity::RelayHysteresis { half_width, .. } if half_width > 0.0 => {
                Some(half_width)
            }
            _ => None,
        }
    }

    /// The describing function `N(A)` in closed form (see the module documentation for the
    /// convention and the free functions for each formula and its reference).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] for bad parameters or amplitude, and for a relay with hysteresis
    /// with `A < h` (undefined).
    ///
    /// ```
    /// use dfstab::statics::StaticNonlinearity;
    /// let relay = StaticNonlinearity::Relay { level: 1.0 };
    /// let n = relay.describing_function(2.0).unwrap();
    /// assert!((n.re - 2.0 / std::f64::consts::PI).abs() < 1e-15);
    /// ```
    pub fn describing_function(&self, amplitude: f64) -> Result<Complex64> {
        match *self {
            StaticNonlinearity::Saturation { slope, breakpoint } => {
                saturation(slope, breakpoint, amplitude)
            }
            StaticNonlinearity::DeadZone { slope, half_width } => {
                dead_zone(slope, half_width, amplitude)
            }
            StaticNonlinearity::Relay { level } => relay(level, amplitude),
            StaticNonlinearity::RelayHysteresis { level, half_width } => {
                relay_hysteresis(level, half_width, amplitude)
            }
            StaticNonlinearity::Backlash { slope, half_gap } => {
                backlash(slope, half_gap, amplitude)
            }
            StaticNonlinearity::Sine => sine(amplitude),
            _ => {
                let a = require_positive("amplitude", amplitude)?;
                self.validate()?;
                Ok(Complex64::new(self.dual_input(0.0, a)?.gain, 0.0))
            }
        }
    }

    /// The time-domain curve: the output at input `x`, given the output just before
    /// (`previous_output`, the element's memory).
    ///
    /// Memoryless elements ignore `previous_output`. The relay with hysteresis returns `+M` for
    /// `x >= h`, `-M` for `x <= -h` and otherwise keeps `previous_output` (pass `+-M`). Backlash
    /// returns `previous_output` clamped to `[k (x - b), k (x + b)]`, the play operator. For an input
    /// sampled along a path, calling this sample after sample is exact as long as the input is
    /// monotone between consecutive samples (include the turning points).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] for bad parameters, or for a non-finite `x` or `previous_output`.
    ///
    /// ```
    /// use dfstab::statics::StaticNonlinearity;
    /// let play = StaticNonlinearity::Backlash { slope: 1.0, half_gap: 0.5 };
    /// let up = play.output(2.0, 0.0).unwrap(); // pushed up: x - b
    /// assert!((up - 1.5).abs() < 1e-15);
    /// let back = play.output(1.8, up).unwrap(); // reversing inside the gap: stays
    /// assert!((back - 1.5).abs() < 1e-15);
    /// ```
    pub fn output(&self, x: f64, previous_output: f64) -> Result<f64> {
        self.validate()?;
        require_finite("x", x)?;
        require_finite("previous_output", previous_output)?;
        Ok(self.step(x, previous_output))
    }

    /// [`StaticNonlinearity::output`] without the checks (parameters already validated).
    pub(crate) fn step(&self, x: f64, previous: f64) -> f64 {
        match *self {
            StaticNonlinearity::Saturation { slope, breakpoint } => {
                slope * x.clamp(-breakpoint, breakpoint)
            }
            StaticNonlinearity::DeadZone { slope, half_width } => {
                slope * (x - x.clamp(-half_width, half_width))
            }
            StaticNonlinearity::Relay { level } => {
                if x > 0.0 {
                    level
                } else if x < 0.0 {
                    -level
                } else {
                    0.0
                }
            }
            StaticNonlinearity::RelayHysteresis { level, half_width } => {
                if x >= half_width {
                    level
                } else if x <= -half_width {
                    -level
                } else {
                    previous
                }
            }
            StaticNonlinearity::Backlash { slope, half_gap } => {
                // clamp would panic if the bounds were crossed; they are not for half_gap >= 0, but
                // max/min cannot panic at all.
                previous
                    .max(slope * (x - half_gap))
                    .min(slope * (x + half_gap))
            }
            StaticNonlinearity::Sine => x.sin(),
            _ => self.shape_value(x),
        }
    }

    /// The output of the periodic steady state at the top of the input, `theta = pi/2`, `x = A`:
    /// the state from which one period of memory is run. `M` for the relay with hysteresis (which
    /// requires `A >= h`); `k (A - b)` for backlash when `A > b`, else 0 (the output centred in the
    /// gap); `y(A)` for memoryless elements.
    pub(crate) fn steady_state_at_top(&self, amplitude: f64) -> Result<f64> {
        match *self {
            StaticNonlinearity::RelayHysteresis { level, half_width } => {
                require_switching(half_width, amplitude)?;
                Ok(level)
            }
            StaticNonlinearity::Backlash { slope, half_gap } => Ok(if amplitude > half_gap {
                slope * (amplitude - half_gap)
            } else {
                0.0
            }),
            _ => Ok(self.step(amplitude, 0.0)),
        }
    }

    /// One period of the steady-state response to `x = A sin(theta)`: `samples + 1` points with
    /// `theta = 2 pi i / samples`, `i = 0..=samples` (the last repeats the first). Hysteretic
    /// elements are run from their steady state at the top of the input through the turning points,
    /// so the curve is exact at every sample.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] for bad parameters or amplitude, for `samples == 0`, and for a
    /// relay with hysteresis with `A < h` (no periodic switching).
    pub fn periodic_response(&self, amplitude: f64, samples: usize) -> Result<Vec<ResponsePoint>> {
        self.validate()?;
        let a = require_positive("amplitude", amplitude)?;
        if samples == 0 {
            return Err(Error::invalid("samples", 0.0, "must be at least 1"));
        }
        // From the top (theta = pi/2) through the bottom (x = -A) to x = 0 rising: the state at
        // theta = 0 (equivalently 2 pi).
        let mut y = self.steady_state_at_top(a)?;
        y = self.step(-a, y);
        y = self.step(0.0, y);
        let mut out = Vec::with_capacity(samples + 1);
        let mut prev_theta = 0.0;
        for i in 0..=samples {
            let theta = 2.0 * PI * (i as f64) / (samples as f64);
            for turn in [FRAC_PI_2, 3.0 * FRAC_PI_2] {
                if prev_theta < turn && turn < theta {
                    y = self.step(a * turn.sin(), y);
                }
            }
            let x = a * theta.sin();
            y = self.step(x, y);
            out.push(ResponsePoint { theta, x, y });
            prev_theta = theta;
        }
        Ok(out)
    }
}

/// A static element's describing function at one amplitude: the value [`DfPoint`] with the
/// amplitude. Serializes to the row `amplitude, n_re, n_im, n_mag, n_phase_deg, inv_mag,
/// inv_phase_deg`.
///
/// `inv_*` describe the inverse `1/N` ([`DfPoint::inv_mag`], [`DfPoint::inv_phase_deg`]); the
/// critical locus `-1/N` of the describing-function stability test has the same magnitude and the
/// phase `inv_phase_deg - 180` (mod 360). They are `None` where `N = 0` (dead zone and backlash
/// below the breakpoint, `sin x` at the zeros of `J1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescribingPoint {
    /// Input amplitude `A`.
    pub amplitude: f64,
    /// `N`, with the element's branch label (`static:KIND`, one attracting branch).
    pub value: DfPoint,
}

/// The serialized row of [`DescribingPoint`].
#[derive(Serialize)]
struct StaticRow {
    amplitude: f64,
    n_re: f64,
    n_im: f64,
    n_mag: f64,
    n_phase_deg: f64,
    inv_mag: Option<f64>,
    inv_phase_deg: Option<f64>,
}

impl Serialize for DescribingPoint {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let v = &self.value;
        StaticRow {
            amplitude: self.amplitude,
            n_re: v.n.re,
            n_im: v.n.im,
            n_mag: v.n_mag(),
            n_phase_deg: v.n_phase_deg(),
            inv_mag: v.inv_mag(),
            inv_phase_deg: v.inv_phase_deg(),
        }
        .serialize(s)
    }
}

impl StaticNonlinearity {
    /// The describing function at `amplitude` as the library's value: `N` on the element's one
    /// branch (`static:KIND`), attracting.
    ///
    /// # Errors
    ///
    /// Those of [`StaticNonlinearity::describing_function`].
    pub fn df_point(&self, amplitude: f64) -> Result<DfPoint> {
        Ok(DfPoint {
            n: self.describing_function(amplitude)?,
            branch: BranchLabel::of(BranchKind::Static(self.kind())),
            attracting: true,
        })
    }

    /// The describing function at each of `amplitudes`, in order.
    ///
    /// # Errors
    ///
    /// The first error of [`StaticNonlinearity::describing_function`] (bad parameters, an amplitude
    /// that is not finite and `> 0`, or `A < h` for the relay with hysteresis), naming `amplitude`
    /// and its value.
    pub fn sweep(&self, amplitudes: &[f64]) -> Result<Vec<DescribingPoint>> {
        amplitudes
            .iter()
            .map(|&amplitude| {
                Ok(DescribingPoint {
                    amplitude,
                    value: self.df_point(amplitude)?,
                })
            })
            .collect()
    }
}

/// One point of a periodic response: phase, input and output.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ResponsePoint {
    /// Phase `theta = w t` in radians.
    pub theta: f64,
    /// Input `x = A sin(theta)`.
    pub x: f64,
    /// Output `y`.
    pub y: f64,
}

#[cfg(test)]
mod tests;
