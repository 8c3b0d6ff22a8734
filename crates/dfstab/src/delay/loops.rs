//! The delay of a [`Loop`]: its check, the loop's quasi-polynomial ([`Loop::delay_loop`]), and
//! the linear analyses of a delayed loop that [`Loop`] dispatches to when `tau > 0`.
//!
//! A loop's delay sits between the nonlinearity's output and `L(s)` (for vehicle loops, between
//! the autopilot's output and the engine command; a delay anywhere in a SISO loop is the same
//! loop). It is kept in [`crate::balance::LinearPart::delay`], so harmonic balance sees
//! `G(jw) e^{-j w tau}`; with `tau = 0` every analysis takes its undelayed path unchanged.

use crate::error::{Error, Result};
use crate::feedback::{GainStability, Loop};

use super::DelayLoop;

/// Longest delay a loop takes, s. A delay enters every frequency-domain analysis as the phase
/// `w tau`; the certified scans' work grows with `tau w_max` ([`super::MAX_SCAN_PIECES`]) and
/// the harmonic-balance grid is refined until its phase steps stay below a quarter turn. At
/// `1000 s` the phase already turns once every `6e-3 rad/s`; a longer delay is no control
/// loop's (it is usually milliseconds typed as seconds) and would only exhaust those limits.
pub const MAX_DELAY: f64 = 1000.0;

/// The gain bound of the crossings of a delayed loop when the caller gives none
/// ([`Loop::stable_gains`] with `tau > 0`): `|k| <=` this times `max(1, |k0|)`, `k0` the loop's
/// gain. With a delay there are infinitely many crossings, with `|k|` growing along them, so some
/// bound is needed (see [`super`], section 2).
pub const DEFAULT_GAIN_BOUND_FACTOR: f64 = 100.0;

/// Checks a loop's delay: finite, `0 <= tau <=` [`MAX_DELAY`].
///
/// # Errors
///
/// [`Error::InvalidParameter`] named `delay`.
pub fn check_delay(tau: f64) -> Result<f64> {
    if !tau.is_finite() || !(0.0..=MAX_DELAY).contains(&tau) {
        return Err(Error::invalid(
            "delay",
            tau,
            format!(
                "a delay in seconds, 0 <= delay <= {MAX_DELAY} (longer delays exhaust the phase scans; \
                 milliseconds typed as seconds?)"
            ),
        ));
    }
    Ok(tau)
}

impl Loop {
    /// The loop's pure delay `tau`, s (0: none).
    pub fn delay(&self) -> f64 {
        self.linear.delay
    }

    /// The same loop with the delay `tau` (s) between the nonlinearity's output and `L(s)`.
    ///
    /// # Errors
    ///
    /// A delay refused by [`check_delay`]; a loop whose delayed part is not strictly proper
    /// (a direct feedthrough through the element's linearisation makes the delayed loop of
    /// neutral type, [`DelayLoop::new`]), named `delay`.
    pub fn with_delay(&self, tau: f64) -> Result<Self> {
        check_delay(tau)?;
        let mut l = self.clone();
        l.linear.delay = tau;
        if let Some(p) = &mut l.plant {
            p.delay = tau;
        }
        if tau > 0.0 && l.linearisation().is_ok() {
            l.delay_loop()?;
        }
        Ok(l)
    }

    /// The characteristic quasi-polynomial of the loop closed through its linearisation and its
    /// delay, `P(s; k) = A + (B0 + k B1) e^{-s tau}`: [`DelayLoop::lester`] for the paper's form
    /// (with the polynomials of [`Loop::char_poly_parts`] bit for bit), else
    /// [`DelayLoop::from_affine`].
    ///
    /// # Errors
    ///
    /// No linearisation (relays), or the errors of [`DelayLoop::new`].
    pub fn delay_loop(&self) -> Result<DelayLoop> {
        let lin = self.linearisation()?;
        let lp = &self.linear;
        if let Some(crate::nonlinearity::Element::Engine { xi, wn, .. }) = self.element.single() {
            if lp.p1 == crate::poly::Poly::monomial(1.0, 1) && lp.p0.degree().unwrap_or(0) == 0 {
                let p = crate::linear::LoopParams {
                    xi,
                    wn,
                    a0: lp.p0.coeff(0),
                };
                return DelayLoop::lester(&lp.tf, &p, self.delay());
            }
        }
        DelayLoop::from_affine(&self.affine(), &lin, self.delay())
    }

    /// The stable gains of a delayed loop with every crossing of `|k| <= k_max` (for `tau = 0`,
    /// [`Loop::stable_gains`]: every gain, no bound needed), by the certified crossings and
    /// root counts of [`DelayLoop::gain_sweep`] over `(0, k_max]`; also the frequency bound
    /// `w_max` above which no crossing with `|k| <= k_max` lies (`None` without a delay).
    ///
    /// # Errors
    ///
    /// `k_max` not positive and finite (`gain-max`), and the errors of [`Loop::delay_loop`]
    /// and [`DelayLoop::gain_sweep`].
    pub fn stable_gains_within(&self, k_max: f64) -> Result<(GainStability, Option<f64>)> {
        if self.delay() == 0.0 {
            return Ok((self.stable_gains()?, None));
        }
        crate::error::require_positive("gain-max", k_max)?;
        let sweep = self.delay_loop()?.gain_sweep(0.0, k_max)?;
        Ok((
            GainStability {
                gain: self.gain.name.clone(),
                stable: sweep.stable.clone(),
                crossings: sweep.crossings.iter().map(|c| c.crossing).collect(),
            },
            Some(sweep.w_max),
        ))
    }

    /// The default gain bound of a delayed loop's crossings: [`DEFAULT_GAIN_BOUND_FACTOR`]
    /// times `max(1, |k0|)`.
    pub fn default_gain_bound(&self) -> f64 {
        DEFAULT_GAIN_BOUND_FACTOR * self.gain.value.abs().max(1.0)
    }

    /// Whether the loop closed through its linearisation and delay is stable at its gain (the
    /// right-half-plane count of [`DelayLoop::rhp_roots`] is 0), for `tau > 0`.
    ///
    /// # Errors
    ///
    /// Those of [`Loop::delay_loop`] and [`DelayLoop::rhp_roots`].
    pub fn delayed_stable(&self) -> Result<bool> {
        Ok(self.delay_loop()?.rhp_roots(self.linear.k)? == 0)
    }

    /// Refuses a delayed loop where the analysis `what` does not take a delay yet (the time
    /// domain): one check at its entry.
    ///
    /// # Errors
    ///
    /// [`Error::InvalidParameter`] named `delay` when `tau > 0`.
    pub fn require_undelayed(&self, what: &str) -> Result<()> {
        if self.delay() > 0.0 {
            return Err(Error::invalid(
                "delay",
                self.delay(),
                format!(
                    "the time domain does not take a delay yet: {what} need a loop without one \
                     (the frequency-domain analyses take it)"
                ),
            ));
        }
        Ok(())
    }
}
