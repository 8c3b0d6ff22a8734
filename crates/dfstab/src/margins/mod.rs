//! Stability margins of a loop, the linear ones and those of harmonic balance, side by side.
//!
//! # Linear margins ([`Loop::linear_margins`])
//!
//! Of the open loop `Nlin(s) L(s) e^{-s tau}` (the loop closed through the element's
//! small-signal linearisation and its delay), with the characteristic quasi-polynomial
//! `A + g B e^{-s tau}` (`B = B0 + k B1` at the loop's gain `k`, [`Loop::delay_loop`]) in a factor
//! `g` on the whole open loop, as MATLAB's `margin` scales it:
//!
//! - **gain margins, both directions**: the stable interval `(g_lo, g_hi)` of the factor that
//!   holds `g = 1`, by the exact crossing method (`tau = 0`: [`crate::linear`]'s exact intervals;
//!   `tau > 0`: the certified crossings and root counts of [`crate::delay::DelayLoop::gain_sweep`]
//!   up to [`MAX_FACTOR`]). The upward margin is `20 log10 g_hi` dB at the crossing's frequency,
//!   the downward one `20 log10 g_lo` (negative; none when the loop stays stable down to `g -> 0`).
//! - **phase margins** at every gain crossover `|B/A| = 1` (the exact positive roots of a
//!   polynomial in `w^2`, [`crate::delay::DelayLoop::gain_crossovers`]), each with the extra delay
//!   `PM/w_c` that puts a root at `j w_c`;
//! - **the delay margin**: the smallest of those extra delays, the smallest extra delay that
//!   destabilises a stable loop ([`crate::delay::DelayLoop::delay_margin`]).
//!
//! # Describing-function margins ([`Loop::df_margins`], [`describing`])
//!
//! The gain factor and the extra delay at which harmonic balance first has a solution, a limit
//! cycle of amplitude ratio `sigma <= amplitude` (see that module).
//!
//! # Time-domain margins ([`Loop::time_margins`], [`time`])
//!
//! The gain factor and the extra delay at which a simulated response from a state disturbance
//! stops settling, by bisection on runs (SAVANT's practice; see that module).
//!
//! # Exact margins ([`Loop::exact_margins`], [`exact`])
//!
//! The gain factor and the extra delay at which the exact picture changes: the equilibrium's
//! crossing, or the end (fold, period doubling, torus) or amplitude bound of the exact periodic
//! orbit's branch nearest the nominal point, found by continuing the exact orbits in the factor
//! and in the delay (see that module).
//!
//! # References
//!
//! MATLAB Control System Toolbox, `margin` and `allmargin` (gain margins in both directions, phase
//! margins at every crossover, delay margins `PM/w_c`). NASA SLS practice states the same margins
//! for the loop with its nonlinearities (issue 23).

pub mod describing;
pub mod exact;
pub mod set;
pub mod time;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::delay::{DelayLoop, DelayMargin};
use crate::error::Result;
use crate::feedback::Loop;
use crate::poly::Poly;

pub use describing::{DfDelay, DfFactor, DfMargins, DfOutcome, MAX_AMPLITUDE_GRID};
pub use exact::{EndOrbit, ExactEvent, ExactMarginSettings, ExactMargins, ExactSearch};
pub use set::{MarginSet, MarginSettings, MarginSummary};
pub use time::{TimeMarginSettings, TimeMargins, TimeSearch};

/// Largest factor on the open loop searched for the upward gain margin with a delay (80 dB):
/// with a delay the crossings go on without end, so the search needs a bound.
pub const MAX_FACTOR: f64 = 1e4;

/// One gain margin: the factor on the open loop where a root reaches the imaginary axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GainMargin {
    /// The factor `g` (above 1 upward, below 1 downward).
    pub factor: f64,
    /// `20 log10 g`, dB.
    pub db: f64,
    /// The frequency of the root on the axis there, rad/s (0: a real root at the origin).
    pub w: f64,
}

impl GainMargin {
    fn new(factor: f64, w: f64) -> Self {
        GainMargin {
            factor,
            db: 20.0 * factor.log10(),
            w,
        }
    }
}

/// The phase margin at one gain crossover.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhaseMargin {
    /// The crossover frequency `w_c`, rad/s.
    pub w: f64,
    /// `180 + arg(Nlin L e^{-j w tau})` at `w_c`, degrees in `(-180, 180]`.
    pub margin_deg: f64,
    /// The extra delay that puts a root at `j w_c` first, s: `(PM mod 360 deg)/w_c`.
    pub extra_delay: f64,
}

/// The linear margins of a loop at its gain and delay (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LinearMargins {
    /// The loop's delay, s.
    pub delay: f64,
    /// Right-half-plane roots of the closed loop at its gain and delay.
    pub rhp_roots: usize,
    /// The upward gain margin (`None`: unstable, or stable up to [`MAX_FACTOR`] with a delay, or
    /// for every factor without one).
    pub gain_up: Option<GainMargin>,
    /// The downward gain margin (`None`: unstable, or stable down to `g -> 0`).
    pub gain_down: Option<GainMargin>,
    /// The largest factor searched (`None`: every factor, exactly, without a delay).
    pub factor_max: Option<f64>,
    /// The phase margin at every gain crossover, ascending in frequency.
    pub phase_margins: Vec<PhaseMargin>,
    /// The delay margin.
    pub delay_margin: DelayMargin,
}

impl Loop {
    /// The linear margins of the loop (module docs).
    ///
    /// # Errors
    ///
    /// No linearisation (relays), and the errors of [`DelayLoop`]'s crossings and counts (a root
    /// on the imaginary axis at the loop's gain among them).
    pub fn linear_margins(&self) -> Result<LinearMargins> {
        let q = self.delay_loop()?;
        let k = self.linear.k;
        let tau = self.delay();
        let b = q.b0() + &q.b1().scale(k);
        let scaled = DelayLoop::new(q.a().clone(), Poly::default(), b.clone(), tau)?;
        let rhp_roots = if tau == 0.0 {
            (q.a() + &b)
                .roots()
                .iter()
                .filter(|r: &&Complex64| r.re > 0.0)
                .count()
        } else {
            q.rhp_roots(k)?
        };
        let (stable, crossings) = scaled.stable_gains(MAX_FACTOR)?;
        let at = |g: f64| {
            crossings
                .iter()
                .min_by(|x, y| (x.a1 - g).abs().total_cmp(&(y.a1 - g).abs()))
                .map_or(0.0, |c| c.w)
        };
        let holding = stable
            .iter()
            .find(|iv| iv.lo < 1.0 && iv.hi.is_none_or(|h| h > 1.0));
        let (gain_up, gain_down) = match holding {
            Some(iv) if rhp_roots == 0 => (
                iv.hi
                    .filter(|&h| tau == 0.0 || h < MAX_FACTOR)
                    .map(|h| GainMargin::new(h, at(h))),
                (iv.lo > 0.0).then(|| GainMargin::new(iv.lo, at(iv.lo))),
            ),
            _ => (None, None),
        };
        let crossovers = q.gain_crossovers(k)?;
        let phase_margins = crossovers
            .iter()
            .map(|c| PhaseMargin {
                w: c.w,
                margin_deg: c.phase_margin_deg,
                extra_delay: c.extra_delay,
            })
            .collect();
        let delay_margin = DelayMargin::of(rhp_roots, &crossovers);
        Ok(LinearMargins {
            delay: tau,
            rhp_roots,
            gain_up,
            gain_down,
            factor_max: (tau > 0.0).then_some(MAX_FACTOR),
            phase_margins,
            delay_margin,
        })
    }
}
