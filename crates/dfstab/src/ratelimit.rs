//! The ideal rate limiter: describing function in closed form, steady-state waveform, harmonics and an
//! event-exact integration oracle.
//!
//! # The element
//!
//! The output `u` follows the input `e` with `|du/dt| <= R` (`R`, the rate, in input units per
//! second):
//!
//! * **tracking**: while `u = e` and `|de/dt| <= R`, `u = e`;
//! * **slewing**: otherwise `du/dt = R sign(e - u)`, until `u` catches `e` again. At the catch-up the
//!   element tracks if `|de/dt| <= R` there, and otherwise turns round at once (a corner) and slews
//!   the other way. Tracking ends where `|de/dt|` exceeds `R`.
//!
//! # Tour
//!
//! 1. [`RateLimiter::new`] validates the rate; [`RateLimiter::rho`] is the one parameter the
//!    sinusoidal steady state depends on, `rho = R/(A w)`; [`RateLimiter::onset_amplitude`] is
//!    `A = R/w`, where limiting starts; [`RateLimiter::small_signal_gain`] is the linearisation.
//! 2. [`RateLimiter::steady_state`] classifies the periodic steady state under `e = A sin(w t)`
//!    ([`Regime`]) and gives its switching phases, the catch-up phase by Brent's method
//!    ([`crate::roots::brent`]).
//! 3. [`RateLimiter::describing_function`], [`RateLimiter::harmonics`] and
//!    [`RateLimiter::steady_output`]: closed forms on the pieces of that steady state.
//! 4. [`RateLimiter::describing_function_by_integration`] is the slow oracle: it integrates the
//!    element event by event from `u(0) = 0` to its periodic steady state and takes the fundamental
//!    by Gauss–Legendre quadrature; every closed form is tested against it (`tests/rate_limit.rs`).
//!
//! # Convention
//!
//! As in [`crate::statics`]: `theta = w t`, the fundamental of the output is
//! `b1 sin(theta) + a1 cos(theta)` and `N = (b1 + j a1)/A`; a lag is a negative phase. Unlike the
//! static elements, `N` depends on the frequency, but only through `rho = R/(A w)`: in the phase
//! `theta` and the normalised output `y = u/A` the element is a rate limit `|dy/dtheta| <= rho` on
//! `x = sin(theta)`.
//!
//! # Derivation
//!
//! Write `x = sin(theta)`; tracking is possible where `|cos(theta)| <= rho`, i.e. near the peaks and
//! troughs of the input. Let (for `rho < 1`)
//!
//! ```text
//! theta1 = acos(rho) in (0, pi/2],   s1 = sin(theta1) = sqrt(1 - rho^2).
//! ```
//!
//! Every periodic steady state is half-wave antisymmetric, `y(theta + pi) = -y(theta)`, so one
//! half-wave describes it. Three regimes:
//!
//! * **`rho >= 1`, [`Regime::Tracking`]**: `|dx/dtheta| <= 1 <= rho` everywhere, `y = x`, `N = 1`
//!   exactly. This is also the small-signal linearisation (gain 1, no phase): for
//!   `A <= R/w` ([`RateLimiter::onset_amplitude`]) the element is invisible.
//!
//! * **`rho_t <= rho < 1`, [`Regime::PartialTracking`]**: after the input's peak the output leaves
//!   the sine where `cos(theta) = -rho`, at the exit phase `theta_d = pi - theta1`, and slews down on
//!   the line `y = s1 - rho (theta - theta_d)`. The line leaves the sine tangentially, the sine falls
//!   below it, turns at `3 pi/2` and meets the line again at the catch-up phase
//!   `theta_c = pi + psi`, where `psi` solves
//!
//!   ```text
//!   F(psi) = rho (psi + theta1) - sin(psi) - s1 = 0,    psi in [theta1, pi - theta1].     (1)
//!   ```
//!
//!   `F(theta1) = 2 (rho theta1 - s1) < 0` (since `tan theta1 > theta1`) and `F` increases on the
//!   bracket (`F' = rho - cos(psi) >= 0` there), so the root is unique. The element tracks again
//!   only if the sine's slope at the catch-up is within the limit, `cos(theta_c) <= rho`, i.e.
//!   `psi <= pi - theta1`, i.e. `F(pi - theta1) = rho pi - 2 s1 >= 0`. On one half-wave
//!   `[-theta1, pi - theta1]` the output is
//!
//!   ```text
//!   y = -s1 + rho (theta + theta1)    on [-theta1, psi]       (slewing up)
//!   y = sin(theta)                    on [psi, pi - theta1]   (tracking).
//!   ```
//!
//! * **`rho < rho_t`, [`Regime::Triangle`]**: the line never meets the sine within the limit; the
//!   output is a triangle wave of slope `+-rho` that turns round where it crosses the sine (corners).
//!   Its half-period is `pi`, so its peak is `Y = rho pi/2`, reached where the falling sine crosses
//!   it, `theta_p = pi - alpha`, `alpha = asin(Y)`. It is consistent (a corner, not a catch-up) if
//!   the sine's slope there exceeds the limit, `sqrt(1 - Y^2) >= rho`.
//!
//! **The regimes meet** where both conditions are equalities, `sqrt(1 - rho^2) = rho pi/2`:
//!
//! ```text
//! rho_t = 2 / sqrt(4 + pi^2) = 0.53702927214631507685...              (RHO_TRIANGLE)
//! ```
//!
//! where the tracking arc has shrunk to nothing (`psi = pi - theta1`, `alpha = theta1`) and the two
//! waveforms coincide, so `N` is continuous there:
//! `N(rho_t) = 2 rho_t^2 (1 - 2j/pi) = 0.5768009 - 0.3672028 j`, `|N| = 0.6837669`, phase
//! `-atan(2/pi) = -32.48` degrees.
//!
//! **Fourier coefficients.** By half-wave symmetry only odd harmonics appear and, for odd `k`,
//! `b_k = (2/pi) int_half y sin(k theta)`, `a_k = (2/pi) int_half y cos(k theta)`. Each piece is a
//! line or the sine, with the antiderivatives (`k >= 1`, `q` the line's slope, `l(theta)` the line)
//!
//! ```text
//! int l sin(k th) = -l cos(k th)/k + q sin(k th)/k^2,   int l cos(k th) = l sin(k th)/k + q cos(k th)/k^2,
//! int sin(th) sin(k th) = sin((k-1) th)/(2(k-1)) - sin((k+1) th)/(2(k+1))   (k = 1: th/2 - sin(2 th)/4),
//! int sin(th) cos(k th) = cos((k-1) th)/(2(k-1)) - cos((k+1) th)/(2(k+1))   (k = 1: sin(th)^2/2).
//! ```
//!
//! In the triangle regime the integrals collapse to the exact closed form
//!
//! ```text
//! N = (8 Y/pi^2) (Y - j sqrt(1 - Y^2)) = 2 rho^2 - j (4 rho/pi) sqrt(1 - (rho pi/2)^2),
//! |c_k| = 8 Y A/(pi^2 k^2) = 4 R/(pi w k^2)   (k odd),
//! ```
//!
//! valid for all `rho < rho_t`, which is also the asymptotic form as `rho -> 0`: the fundamental has
//! amplitude `(8/pi^2) (R pi/(2 w))` and lags by `pi/2 - asin(rho pi/2) -> 90` degrees,
//! `N ~ -j 4 rho/pi + 2 rho^2`.
//!
//! # Numerical hazards
//!
//! * `rho = R/(A w)` is formed as `R/(A w)` when `A w` is a normal number and through logarithms
//!   otherwise, so `A`, `w` down to `1e-300` or up to `1e300` give the right regime (an overflow to
//!   `inf` means tracking, an underflow to `0` a triangle of negligible size).
//! * Near `rho = 1` the slewing arc has length `3 theta1`, `theta1 ~ sqrt(2 (1 - rho))`, and `F` in
//!   (1) is `O(theta1^3)`: written as the sum of `psi - sin(psi)`, `theta1 - sin(theta1)` (series for
//!   small arguments) and `-(1 - rho)(psi + theta1)`, so the root keeps full relative accuracy
//!   (`psi -> 2 theta1`). `theta1 = atan2(sqrt((1 - rho)(1 + rho)), rho)`, not `acos(rho)`.
//! * `N` itself is summed from `O(1)` terms: it is accurate to about `1e-16` in absolute terms, not
//!   relative to the small deviation `1 - N` near `rho = 1` (`a1 = O((1 - rho)^2)`).
//! * In the triangle regime the output is built from `R/w` directly, not from `A rho`, so a tiny
//!   `rho` does not underflow the waveform.
//! * `N` keeps only the fundamental. The triangle wave's third harmonic is `1/9` of its
//!   fundamental; the filter hypothesis is usually good, but the phase lag grows to 90 degrees as
//!   `rho -> 0`, the well-known destabilising effect of rate limiting in pilot-in-the-loop
//!   oscillations.
//!
//! # References
//!
//! * A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear System
//!   Design*, McGraw-Hill, 1968 (the describing-function definition and convention used here).
//! * H. Duda, "Prediction of pilot-in-the-loop oscillations due to rate saturation", *Journal of
//!   Guidance, Control, and Dynamics* 20(3), 1997, and "Effects of rate limiting elements in flight
//!   control systems - a new PIO criterion", AIAA Guidance, Navigation and Control Conference, 1995:
//!   the onset frequency `w = R/A` and the triangle-wave (fully saturated) regime of the rate
//!   limiter. The derivation above is self-contained (done from the definitions, not copied); it is
//!   checked against the integration oracle rather than against those papers' formulas.
//! * R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall, 1973 (the root
//!   finder).

use std::f64::consts::{PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_finite, require_positive, Error, Result};
use crate::quadrature::gauss_legendre;
use crate::roots::brent;
use crate::statics::quadrature::GAUSS_POINTS;

/// `rho_t = 2/sqrt(4 + pi^2)`, the value of `rho = R/(A w)` below which the steady state is a pure
/// triangle wave ([`Regime::Triangle`]) and above which (up to 1) it tracks part of each half-period
/// ([`Regime::PartialTracking`]).
pub const RHO_TRIANGLE: f64 = 0.537_029_272_146_315_1;

/// Largest harmonic number [`RateLimiter::harmonics`] accepts (its cost and memory grow like it).
pub const MAX_HARMONIC: usize = 100_000;

/// Largest number of events the integration oracle runs before giving up
/// ([`RateLimiter::describing_function_by_integration`]).
pub const ORACLE_MAX_EVENTS: usize = 2_000_000;

/// Largest number of event-function evaluations the integration oracle spends before giving up (a
/// few seconds; it bounds the run even where the events are many and long).
pub const ORACLE_MAX_EVALUATIONS: u64 = 300_000_000;

/// The periodic steady state of the rate limiter under `e = A sin(theta)`, `theta = w t`: which
/// regime, and its switching phases (radians of `theta`, in the order they occur after the input's
/// positive peak at `pi/2`; the other half-period follows by `y(theta + pi) = -y(theta)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "regime", rename_all = "kebab-case")]
pub enum Regime {
    /// `rho >= 1`: the output is the input, `N = 1`.
    Tracking,
    /// `RHO_TRIANGLE <= rho < 1`: tracking near the peaks, slewing in between.
    PartialTracking {
        /// Where tracking ends after the peak, `theta_d = pi - acos(rho)` (in `(pi/2, pi)`).
        exit_phase: f64,
        /// Where the falling output catches the input again, `theta_c = pi + psi` of eq. (1) of the
        /// module docs (in `(pi + acos(rho), 2 pi - acos(rho)]`).
        catch_up_phase: f64,
    },
    /// `rho < RHO_TRIANGLE`: a triangle wave of slope `+-R` that never catches the input.
    Triangle {
        /// Phase of the output's maximum, a corner on the falling sine: `pi - asin(rho pi/2)`.
        peak_phase: f64,
        /// The triangle's amplitude over `A`, `rho pi/2` (the output's amplitude is `R pi/(2 w)`).
        peak: f64,
    },
}

/// The steady state of [`RateLimiter::steady_state`]: the parameter `rho` and the regime.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyState {
    /// `rho = R/(A w)`.
    pub rho: f64,
    /// The regime and its switching phases.
    pub regime: Regime,
}

/// The ideal rate limiter `|du/dt| <= rate` (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RateLimiter {
    /// Largest output rate, input units per second (finite, > 0).
    pub rate: f64,
}

/// One half-wave of the normalised steady state `y(theta)` on `[start, start + pi)`: the line
/// `y0 + rho (theta - start)` on `[start, split)`, then `sin(theta)` up to `start + pi`.
#[derive(Debug, Clone, Copy)]
struct HalfWave {
    start: f64,
    split: f64,
    y0: f64,
    rho: f64,
}

impl HalfWave {
    /// `y(theta)` for any `theta`, by periodicity and half-wave antisymmetry.
    fn eval(&self, theta: f64) -> f64 {
        let r = (theta - self.start).rem_euclid(TAU);
        let (r, sign) = if r >= PI { (r - PI, -1.0) } else { (r, 1.0) };
        let th = self.start + r;
        sign * if th < self.split {
            self.y0 + self.rho * r
        } else {
            th.sin()
        }
    }

    /// `(b_k, a_k)` of the normalised output for odd `k` (closed-form antiderivatives, module docs).
    fn coefficients(&self, k: usize) -> (f64, f64) {
        let kf = k as f64;
        let end = self.start + PI;
        // the line, l(theta) = y0 + rho (theta - start), on [start, split]
        let line_sin = |th: f64| {
            let l = self.y0 + self.rho * (th - self.start);
            let (s, c) = (kf * th).sin_cos();
            (
                -l * c / kf + self.rho * s / (kf * kf),
                l * s / kf + self.rho * c / (kf * kf),
            )
        };
        let (bl1, al1) = line_sin(self.split);
        let (bl0, al0) = line_sin(self.start);
        // the sine on [split, end]
        let sine = |th: f64| {
            if k == 1 {
                let (s, c) = th.sin_cos();
                (0.5 * th - 0.5 * s * c, 0.5 * s * s)
            } else {
                let (km, kp) = (kf - 1.0, kf + 1.0);
                let (sm, cm) = (km * th).sin_cos();
                let (sp, cp) = (kp * th).sin_cos();
                (
                    sm / (2.0 * km) - sp / (2.0 * kp),
                    cm / (2.0 * km) - cp / (2.0 * kp),
                )
            }
        };
        let (bs1, as1) = sine(end);
        let (bs0, as0) = sine(self.split);
        let scale = 2.0 / PI;
        (
            scale * ((bl1 - bl0) + (bs1 - bs0)),
            scale * ((al1 - al0) + (as1 - as0)),
        )
    }
}

/// `x - sin(x)` without cancellation for small `|x|` (Taylor series below 1).
fn x_minus_sin(x: f64) -> f64 {
    if x.abs() >= 1.0 {
        return x - x.sin();
    }
    // x^3/3! - x^5/5! + ... ; 12 terms reach 1/27! ~ 1e-28 at |x| = 1
    let x2 = x * x;
    let mut term = x * x2 / 6.0;
    let mut sum = term;
    let mut n = 3.0;
    for _ in 0..12 {
        term *= -x2 / ((n + 1.0) * (n + 2.0));
        n += 2.0;
        sum += term;
    }
    sum
}

/// `rho = R/(A w)` without spurious overflow or underflow of `A w`.
fn rho_of(rate: f64, amplitude: f64, w: f64) -> f64 {
    let aw = amplitude * w;
    if aw.is_normal() {
        rate / aw
    } else {
        (rate.ln() - amplitude.ln() - w.ln()).exp()
    }
}

/// The catch-up root `psi` of eq. (1) for `RHO_TRIANGLE <= rho < 1`, with `theta1` and `1 - rho`.
fn catch_up_psi(rho: f64, theta1: f64) -> Result<f64> {
    let one_minus_rho = 1.0 - rho;
    let f = |psi: f64| x_minus_sin(psi) + x_minus_sin(theta1) - one_minus_rho * (psi + theta1);
    let (lo, hi) = (theta1, PI - theta1);
    let (flo, fhi) = (f(lo), f(hi));
    if fhi <= 0.0 {
        // at (or, by rounding, just past) the regime boundary: no tracking arc
        return Ok(hi);
    }
    if flo >= 0.0 {
        return Err(Error::NoConvergence {
            solver: "rate-limiter catch-up phase",
            detail: format!("no bracket at rho = {rho:e}: F(theta1) = {flo:e} >= 0"),
        });
    }
    brent(f, lo, hi, flo, fhi, 1e-300)
}

impl RateLimiter {
    /// A rate limiter of rate `rate` (input units per second).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] naming `rate` unless it is finite and `> 0`.
    ///
    /// ```
    /// use dfstab::ratelimit::RateLimiter;
    /// assert!(RateLimiter::new(2.0).is_ok());
    /// assert!(RateLimiter::new(0.0).is_err());
    /// ```
    pub fn new(rate: f64) -> Result<Self> {
        Ok(RateLimiter {
            rate: require_positive("rate", rate)?,
        })
    }

    /// Checks the rate, amplitude and frequency and returns `rho = R/(A w)`.
    fn checked_rho(&self, amplitude: f64, w: f64) -> Result<f64> {
        require_positive("rate", self.rate)?;
        require_positive("amplitude", amplitude)?;
        require_positive("w", w)?;
        Ok(rho_of(self.rate, amplitude, w))
    }

    /// `rho = R/(A w)`, the only parameter of the sinusoidal steady state (the ratio of the rate
    /// limit to the input's largest rate). Limiting occurs for `rho < 1`.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] unless `rate`, `amplitude` and `w` (rad/s) are finite and `> 0`.
    pub fn rho(&self, amplitude: f64, w: f64) -> Result<f64> {
        self.checked_rho(amplitude, w)
    }

    /// The amplitude at which limiting starts at frequency `w` (rad/s): `A = R/w`. Below it the
    /// element is transparent (`N = 1`).
    ///
    /// Total: `w = +inf` gives `0`, and a `w` that is not a positive number (zero, negative, NaN)
    /// gives `+inf` (no amplitude is limited at zero frequency).
    pub fn onset_amplitude(&self, w: f64) -> f64 {
        if w > 0.0 {
            self.rate / w
        } else {
            f64::INFINITY
        }
    }

    /// The small-signal linearisation: gain `1` (no phase) at every frequency. For
    /// `A < R/w` the input's rate never reaches the limit and the output equals the input, so the
    /// linearisation about `e = 0` is the identity (unlike a saturation, the rate limiter has no
    /// small-signal effect at all; its describing function only departs from 1 above the onset
    /// amplitude [`RateLimiter::onset_amplitude`]).
    pub fn small_signal_gain(&self) -> f64 {
        1.0
    }

    /// The periodic steady state under `e = A sin(w t)`: `rho`, the regime and its switching phases
    /// (module docs, eq. (1) for the catch-up phase, solved by [`crate::roots::brent`]).
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] for a bad rate, amplitude or `w`; [`Error::NoConvergence`] if the
    /// catch-up root is not found (not seen).
    pub fn steady_state(&self, amplitude: f64, w: f64) -> Result<SteadyState> {
        let rho = self.checked_rho(amplitude, w)?;
        let regime = if rho >= 1.0 {
            Regime::Tracking
        } else if rho < RHO_TRIANGLE {
            let peak = rho * PI / 2.0;
            Regime::Triangle {
                peak_phase: PI - peak.asin(),
                peak,
            }
        } else {
            let (theta1, _) = theta1_s1(rho);
            let psi = catch_up_psi(rho, theta1)?;
            Regime::PartialTracking {
                exit_phase: PI - theta1,
                catch_up_phase: PI + psi,
            }
        };
        Ok(SteadyState { rho, regime })
    }

    /// The describing function `N = (b1 + j a1)/A` for `e = A sin(w t)` (convention of
    /// [`crate::statics`]; a lag is a negative phase), in closed form (module docs): `1` for
    /// `rho >= 1`, the piecewise integrals for partial tracking, and
    /// `2 rho^2 - j (4 rho/pi) sqrt(1 - (rho pi/2)^2)` for the triangle wave.
    ///
    /// # Errors
    ///
    /// As [`RateLimiter::steady_state`].
    ///
    /// ```
    /// use dfstab::ratelimit::RateLimiter;
    /// let rl = RateLimiter::new(1.0).unwrap();
    /// // below the onset amplitude R/w the element is transparent
    /// assert_eq!(rl.describing_function(0.5, 1.0).unwrap().re, 1.0);
    /// // far above it, a triangle wave lagging by nearly 90 degrees
    /// let n = rl.describing_function(1e6, 1.0).unwrap();
    /// assert!((n.arg().to_degrees() + 90.0).abs() < 1e-3);
    /// ```
    pub fn describing_function(&self, amplitude: f64, w: f64) -> Result<Complex64> {
        let ss = self.steady_state(amplitude, w)?;
        Ok(match ss.regime {
            Regime::Tracking => Complex64::new(1.0, 0.0),
            Regime::Triangle { peak, .. } => {
                let rho = ss.rho;
                Complex64::new(
                    2.0 * rho * rho,
                    -(4.0 * rho / PI) * ((1.0 - peak) * (1.0 + peak)).sqrt(),
                )
            }
            Regime::PartialTracking { .. } => {
                let (b1, a1) = half_wave(&ss).coefficients(1);
                Complex64::new(b1, a1)
            }
        })
    }

    /// Amplitudes of the steady output's harmonics `k = 1..=k_max` (element `k - 1` is harmonic
    /// `k`), in output units: `A |b_k + j a_k|`. Even harmonics are zero (half-wave symmetry).
    /// Closed form on every piece (module docs); for the triangle wave `4 R/(pi w k^2)`.
    ///
    /// # Errors
    ///
    /// As [`RateLimiter::steady_state`], and [`Error::InvalidParameter`] naming `k_max` unless
    /// `1 <= k_max <= MAX_HARMONIC`.
    pub fn harmonics(&self, amplitude: f64, w: f64, k_max: usize) -> Result<Vec<f64>> {
        if k_max == 0 || k_max > MAX_HARMONIC {
            return Err(Error::invalid(
                "k_max",
                k_max as f64,
                format!("must be in 1..={MAX_HARMONIC}"),
            ));
        }
        let ss = self.steady_state(amplitude, w)?;
        let mut out = vec![0.0; k_max];
        for (i, slot) in out.iter_mut().enumerate() {
            let k = i + 1;
            if k % 2 == 0 {
                continue;
            }
            *slot = match ss.regime {
                Regime::Tracking => {
                    if k == 1 {
                        amplitude
                    } else {
                        0.0
                    }
                }
                Regime::Triangle { .. } => 4.0 * self.rate / (PI * w * (k * k) as f64),
                Regime::PartialTracking { .. } => {
                    let (b, a) = half_wave(&ss).coefficients(k);
                    amplitude * b.hypot(a)
                }
            };
        }
        Ok(out)
    }

    /// The steady-state output `u(t)` under `e = A sin(w t)` (the periodic solution, whatever the
    /// start): the waveform of the module docs at `theta = (w t) mod 2 pi`.
    ///
    /// # Errors
    ///
    /// As [`RateLimiter::steady_state`], and [`Error::InvalidParameter`] naming `t` if `t` or
    /// `w t` is not finite.
    pub fn steady_output(&self, amplitude: f64, w: f64, t: f64) -> Result<f64> {
        require_finite("t", t)?;
        let ss = self.steady_state(amplitude, w)?;
        let theta = w * t;
        if !theta.is_finite() {
            return Err(Error::invalid("t", t, "w t must be finite"));
        }
        let theta = theta.rem_euclid(TAU);
        Ok(match ss.regime {
            Regime::Tracking => amplitude * theta.sin(),
            Regime::Triangle { peak_phase, .. } => {
                // unit triangle rising from -1 at peak_phase - pi to +1 at peak_phase
                let r = (theta - (peak_phase - PI)).rem_euclid(TAU);
                let z = if r < PI {
                    -1.0 + 2.0 * r / PI
                } else {
                    1.0 - 2.0 * (r - PI) / PI
                };
                (self.rate / w) * (PI / 2.0) * z
            }
            Regime::PartialTracking { .. } => amplitude * half_wave(&ss).eval(theta),
        })
    }

    /// **The oracle** (slow, obviously correct): `N` by event-exact integration of the element
    /// driven by `A sin(w t)` in physical time, from `u(0) = 0` to the periodic steady state.
    ///
    /// The output is piecewise: tracking `u = e`, or slewing `u = u0 +- R (t - t0)`. Events are
    /// located on these exact expressions: the end of tracking where `|e'(t)| = R` (root of
    /// `|cos(w t)| - R/(A w)`), and the catch-up where `u = e` while slewing; both by scanning in
    /// steps of at most `0.01/w` (smaller near `rho = 1`) and [`crate::roots::brent`] on the
    /// sign change. At a catch-up the element tracks if `|e'| <= R` there, else it turns round. The
    /// phase is reduced modulo the period at every event. The run stops when two successive
    /// upward slew starts agree to `1e-13` (phase and `u/A`), or when tracking lasts a whole
    /// period. Then one more period is integrated and split at its events, and `b1`, `a1` are
    /// taken by composite Gauss–Legendre quadrature (20 nodes, panels of at most 0.5 rad).
    ///
    /// It knows nothing of the regimes or the closed forms. Its cost grows like `1/rho` for small
    /// `rho` (the triangle is approached geometrically, by a factor `(1 - rho)/(1 + rho)` per
    /// half-period, roughly).
    ///
    /// # Errors
    ///
    /// As [`RateLimiter::steady_state`]; [`Error::NoConvergence`] after [`ORACLE_MAX_EVENTS`] events
    /// without settling, or when an event is not found where one must be.
    pub fn describing_function_by_integration(&self, amplitude: f64, w: f64) -> Result<Complex64> {
        let rho = self.checked_rho(amplitude, w)?;
        let sim = Oracle::new(amplitude, w, self.rate, rho);
        // state at t = 0: u = e = 0
        let mut mode = if amplitude * w <= self.rate {
            Mode::Track { grazed: false }
        } else {
            Mode::Slew { dir: 1.0 }
        };
        let (mut t, mut u) = (0.0, 0.0);
        let mut last_up: Option<(f64, f64)> = None;
        let mut settled = false;
        for _ in 0..ORACLE_MAX_EVENTS {
            if sim.exhausted() {
                break;
            }
            match mode {
                Mode::Slew { dir } => {
                    if dir > 0.0 {
                        if let Some((t_prev, u_prev)) = last_up {
                            let dphase = ((w * (t - t_prev)) + PI).rem_euclid(TAU) - PI;
                            if dphase.abs() < 1e-13 && ((u - u_prev) / amplitude).abs() < 1e-13 {
                                settled = true;
                                break;
                            }
                        }
                        last_up = Some((t, u));
                    }
                    let (tc, next) = sim.slew(t, u, dir)?;
                    t = tc;
                    u = sim.e(tc);
                    mode = next;
                }
                Mode::Track { grazed } => match sim.track(t, grazed)? {
                    None => {
                        settled = true;
                        break;
                    }
                    Some((te, dir)) => {
                        t = te;
                        u = sim.e(te);
                        mode = Mode::Slew { dir };
                    }
                },
            }
            t = t.rem_euclid(sim.period);
        }
        if !settled {
            return Err(Error::NoConvergence {
                solver: "rate-limiter integration oracle",
                detail: format!(
                    "no periodic steady state within {ORACLE_MAX_EVENTS} events or \
                     {ORACLE_MAX_EVALUATIONS} evaluations"
                ),
            });
        }
        // one more period from (t, u, mode), split at its events
        let t_end = t + sim.period;
        let mut pieces = Vec::new();
        loop {
            match mode {
                Mode::Track { grazed } => {
                    let next = sim.track(t, grazed)?;
                    let te = next.map_or(t_end, |(te, _)| te.min(t_end));
                    pieces.push(Piece::Track { t0: t, t1: te });
                    match next {
                        Some((te, dir)) if te < t_end => {
                            u = sim.e(te);
                            t = te;
                            mode = Mode::Slew { dir };
                        }
                        _ => break,
                    }
                }
                Mode::Slew { dir } => {
                    let (tc, next) = sim.slew(t, u, dir)?;
                    pieces.push(Piece::Slew {
                        t0: t,
                        t1: tc.min(t_end),
                        u0: u,
                        dir,
                    });
                    if tc >= t_end {
                        break;
                    }
                    u = sim.e(tc);
                    t = tc;
                    mode = next;
                }
            }
        }
        sim.fundamental(&pieces)
    }
}

/// `(theta1, s1) = (acos(rho), sqrt(1 - rho^2))` for `0 <= rho < 1`, accurately near `rho = 1`.
fn theta1_s1(rho: f64) -> (f64, f64) {
    let s1 = ((1.0 - rho) * (1.0 + rho)).sqrt();
    (s1.atan2(rho), s1)
}

/// The normalised half-wave of a steady state (not for [`Regime::Tracking`], where it is the sine
/// with an empty line).
fn half_wave(ss: &SteadyState) -> HalfWave {
    let rho = ss.rho;
    match ss.regime {
        Regime::Tracking => HalfWave {
            start: 0.0,
            split: 0.0,
            y0: 0.0,
            rho,
        },
        Regime::Triangle { peak_phase, peak } => HalfWave {
            start: peak_phase - PI,
            split: peak_phase,
            y0: -peak,
            rho,
        },
        Regime::PartialTracking {
            exit_phase,
            catch_up_phase,
        } => {
            let (_, s1) = theta1_s1(rho);
            HalfWave {
                start: exit_phase - PI,
                split: catch_up_phase - PI,
                y0: -s1,
                rho,
            }
        }
    }
}

/// The oracle's mode between events.
#[derive(Debug, Clone, Copy)]
enum Mode {
    /// `u = e`; `grazed` if entered from a slewing arc of zero length (`|e'| = R` to rounding).
    Track { grazed: bool },
    /// `u' = dir R`.
    Slew { dir: f64 },
}

/// One piece of the oracle's final period.
#[derive(Debug, Clone, Copy)]
enum Piece {
    Track { t0: f64, t1: f64 },
    Slew { t0: f64, t1: f64, u0: f64, dir: f64 },
}

/// The integration oracle's problem: `e = a sin(w t)`, rate `r`.
struct Oracle {
    a: f64,
    w: f64,
    r: f64,
    rho: f64,
    period: f64,
    /// Scan step in `t`.
    h: f64,
    /// Event-function evaluations so far (the work budget, [`ORACLE_MAX_EVALUATIONS`]).
    evaluations: std::cell::Cell<u64>,
}

impl Oracle {
    fn new(a: f64, w: f64, r: f64, rho: f64) -> Self {
        // resolve the short slewing arcs near rho = 1 (their length is about 3 acos(rho))
        let dtheta = if rho < 1.0 {
            (rho.acos() / 16.0).clamp(1e-6, 0.01)
        } else {
            0.01
        };
        Oracle {
            a,
            w,
            r,
            rho,
            period: TAU / w,
            h: dtheta / w,
            evaluations: std::cell::Cell::new(0),
        }
    }

    /// Counts one evaluation of an event function.
    fn count(&self) {
        self.evaluations.set(self.evaluations.get() + 1);
    }

    /// Whether the work budget is spent.
    fn exhausted(&self) -> bool {
        self.evaluations.get() > ORACLE_MAX_EVALUATIONS
    }

    fn e(&self, t: f64) -> f64 {
        self.a * (self.w * t).sin()
    }

    /// From `(t0, u0)` slewing in direction `dir`: the time of the catch-up `u = e` and the mode
    /// after it.
    fn slew(&self, t0: f64, u0: f64, dir: f64) -> Result<(f64, Mode)> {
        debug_assert!((u0 - self.e(t0)).abs() <= 1e-12 * self.a);
        // g > 0 while slewing (e is ahead of u in the direction of motion). Every slew starts on
        // the input, u0 = e(t0), so e(t) - u0 is written as a product (no cancellation): g keeps
        // its relative accuracy near a tangential start, where it is O((t - t0)^2).
        let half = 0.5 * self.w;
        let g = |t: f64| {
            self.count();
            let de = 2.0 * self.a * (half * (t + t0)).cos() * (half * (t - t0)).sin();
            dir * de - self.r * (t - t0)
        };
        // u moves monotonically at rate r and e stays in [-a, a]: a catch-up within this time
        let limit = t0 + (u0.abs() + self.a) / self.r + self.period;
        // g(t0) = 0: start from the first point after t0 where g > 0 (halving the first step, so
        // that an arc shorter than the step is not mistaken for an immediate catch-up)
        let mut first = self.h;
        while g(t0 + first) <= 0.0 && first > 1e-12 * self.period {
            first *= 0.5;
        }
        let mut ta = t0 + first;
        let mut ga = g(ta);
        if ga <= 0.0 {
            // grazing: no slewing arc at all, so |e'| = R to rounding here and the element tracks
            // (without this, rho = 1 to rounding would turn round at every step)
            return Ok((t0, Mode::Track { grazed: true }));
        }
        loop {
            let tb = ta + self.h;
            let gb = g(tb);
            if gb <= 0.0 {
                let tc = if ga <= 0.0 {
                    ta
                } else {
                    brent(g, ta, tb, ga, gb, 1e-16 * self.period)?
                };
                let slope = self.a * self.w * (self.w * tc).cos();
                let next = if slope.abs() <= self.r {
                    Mode::Track { grazed: false }
                } else {
                    Mode::Slew { dir: -dir }
                };
                return Ok((tc, next));
            }
            if tb > limit || self.exhausted() {
                return Err(Error::NoConvergence {
                    solver: "rate-limiter integration oracle",
                    detail: format!("no catch-up after slewing from t = {t0:e}"),
                });
            }
            ta = tb;
            ga = gb;
        }
    }

    /// From `t0` tracking: the time tracking ends (`|e'| = R`) and the slewing direction, or `None`
    /// if it lasts a whole period (then for ever).
    fn track(&self, t0: f64, grazed: bool) -> Result<Option<(f64, f64)>> {
        let f = |t: f64| {
            self.count();
            (self.w * t).cos().abs() - self.rho
        };
        let mut ta = t0;
        let mut fa = if grazed { f(t0) } else { f(t0).min(0.0) };
        // entered after a grazing slew, where |e'| may exceed R by rounding: the exit is the next
        // upward crossing, after |e'| has come back under R
        while fa > 0.0 && ta < t0 + self.period {
            ta += self.h;
            fa = f(ta);
        }
        while ta < t0 + self.period {
            let tb = ta + self.h;
            let fb = f(tb);
            if fb > 0.0 {
                let te = brent(f, ta, tb, fa, fb, 1e-16 * self.period)?;
                let dir = (self.w * te).cos().signum();
                return Ok(Some((te, dir)));
            }
            ta = tb;
            fa = fb;
        }
        Ok(None)
    }

    /// `(b1 + j a1)/A` over the pieces of one period.
    fn fundamental(&self, pieces: &[Piece]) -> Result<Complex64> {
        let (nodes, weights) = gauss_legendre(GAUSS_POINTS)?;
        let (mut b1, mut a1) = (0.0, 0.0);
        for piece in pieces {
            let (t0, t1) = match *piece {
                Piece::Track { t0, t1 } | Piece::Slew { t0, t1, .. } => (t0, t1),
            };
            let (th0, th1) = (self.w * t0, self.w * t1);
            if th1 <= th0 {
                continue;
            }
            let panels = ((th1 - th0) / 0.5).ceil().max(1.0) as usize;
            let width = (th1 - th0) / panels as f64;
            for p in 0..panels {
                let mid = th0 + (p as f64 + 0.5) * width;
                let half = 0.5 * width;
                for (x, wt) in nodes.iter().zip(&weights) {
                    let th = mid + half * x;
                    let (s, c) = th.sin_cos();
                    let u = match *piece {
                        Piece::Track { .. } => self.a * s,
                        Piece::Slew { t0, u0, dir, .. } => u0 + dir * self.r * (th / self.w - t0),
                    };
                    b1 += half * wt * u * s;
                    a1 += half * wt * u * c;
                }
            }
        }
        Ok(Complex64::new(b1, a1) / (PI * self.a))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boundary_constant_is_two_over_sqrt_four_plus_pi_squared() {
        let exact = 2.0 / (4.0 + PI * PI).sqrt();
        assert!((RHO_TRIANGLE - exact).abs() <= f64::EPSILON * exact);
        // at the boundary the two conditions are equalities
        let (_, s1) = theta1_s1(RHO_TRIANGLE);
        assert!((s1 - RHO_TRIANGLE * PI / 2.0).abs() < 1e-15);
    }

    #[test]
    fn x_minus_sin_series_matches_high_precision_values() {
        // references by mpmath at 40 digits (the direct form x - sin(x) cancels for small x)
        for &(x, want) in &[
            (0.999_999, 0.158_528_555_494_830_1),
            (0.5, 0.020_574_461_395_796_998),
            (0.1, 0.000_166_583_353_171_847_68),
            (0.001, 1.666_666_583_333_335_2e-10),
        ] {
            assert!(
                (x_minus_sin(x) - want).abs() <= 4.0 * f64::EPSILON * want,
                "{x}"
            );
        }
        // tiny argument: x^3/6 to full precision
        let x = 1e-6;
        assert!((x_minus_sin(x) / (x * x * x / 6.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn general_piece_integrals_reproduce_the_triangle_closed_form() {
        // the half-wave coefficients of the triangle regime against the collapsed closed form
        let rl = RateLimiter::new(1.0).unwrap();
        for &rho in &[0.05, 0.3, 0.5] {
            let ss = rl.steady_state(1.0 / rho, 1.0).unwrap();
            let hw = half_wave(&ss);
            let n = rl.describing_function(1.0 / rho, 1.0).unwrap();
            let (b1, a1) = hw.coefficients(1);
            assert!(
                (b1 - n.re).abs() < 1e-14 && (a1 - n.im).abs() < 1e-14,
                "{rho}"
            );
            let y = rho * PI / 2.0;
            for k in [3usize, 5, 7, 21] {
                let (b, a) = hw.coefficients(k);
                let want = 8.0 * y / (PI * PI * (k * k) as f64);
                assert!((b.hypot(a) - want).abs() < 1e-14, "{rho} {k}");
            }
        }
    }
}
