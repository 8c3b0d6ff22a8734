//! Rings of several nonlinearities (issue 24 item 2): harmonic balance around a ring of linear
//! and nonlinear blocks, its stability rule and its continuation in the gain.
//!
//! The ring's data type and how it becomes a [`Loop`] are in [`crate::nonlinearity::ring`]: the
//! ring read from its first nonlinear block has places `P_0, ..., P_{m-1}` (elements, or chains
//! at one place) and links `G_0, ..., G_{m-1}` (products of linear blocks), the loop gain `k`
//! on the closing link. A ring of one place is the ordinary loop ([`Loop::from_ring`]).
//!
//! # Harmonic balance around a ring
//!
//! Let the first place's input be `e_0 = A_0 sin(w t)`. Each place passes on the fundamental of
//! its output, and each link filters it, so the fundamental amplitude propagates around the
//! ring (phasors, `E_0 = A_0`):
//!
//! ```text
//!   A_i = |E_i|,   U_i = N_i(A_i, w) E_i,   E_{i+1} = G_i(jw) U_i   (i = 0, ..., m-2)
//!   closing:       E_0 = -k G_{m-1}(jw) U_{m-1}
//! ```
//!
//! (a describing function is the same for every phase of its input sinusoid, so `U_i` has the
//! phase of `E_i` turned by `arg N_i`). The ring's loop function is
//! `R(A_0, w) = k G_{m-1}(jw) N_eq(A_0, w)`, with the ring's equivalent describing function from
//! `e_0` to `u_{m-1}`
//!
//! ```text
//!   N_eq(A_0, w) = U_{m-1}/A_0 = N_0(A_0) G_0(jw) N_1(A_1) G_1(jw) ... N_{m-1}(A_{m-1}),
//! ```
//!
//! and a limit cycle solves the two real equations `1 + R(A_0, w) = 0` in `(A_0, w)`. `N_eq`
//! does not depend on the gain (on the closing link only `R` does), so it is tabulated once
//! ([`RingDf`] is a [`crate::nonlinearity::Nonlinearity`]) and the global search of
//! [`crate::balance`] finds every solution: the log residual `ln R - j pi` on a grid log-spaced
//! in `A_0` and `w` (the search box of [`ring_search_box`]: the first element's amplitudes over
//! eight decades around its scale; frequencies from a tenth of the smallest to ten times the
//! largest pole or zero magnitude of every link, 97 x 110 nodes), candidate cells by the range
//! test, Newton in `(ln A_0, ln w)` to `|Q| < 1e-11`. Each place takes its element's default
//! describing-function branch.
//!
//! # Stability: Loeb's criterion on the ring's loop function
//!
//! Perturb the cycle's amplitude to `A_0 + dA`; the oscillation then has `s = sigma + j(w + dw)`,
//! a slowly growing (`sigma > 0`) or decaying envelope. Along the ring, a link passes the
//! envelope `e^{sigma t}` with the gain `G_i(sigma + jw)`, so the amplitude each place sees is
//! `A_i = |E_i(s)|` computed with the links at complex `s`, and a frequency-dependent
//! describing function is continued to first order, `N_i(A, w - j sigma) = N_i - j sigma dN_i/dw`
//! (as [`crate::balance::growth_rate`]). The perturbed balance
//! `H(A_0, w, sigma) = 1 + R(A_0, w, sigma) = 0` to first order is
//!
//! ```text
//!   H_A dA + H_w dw + H_sigma sigma = 0   (one complex equation, two real unknowns dw, sigma)
//! ```
//!
//! and multiplying by `conj(H_w)` and keeping the imaginary part eliminates `dw`:
//!
//! ```text
//!   sigma / dA = -Im(conj(H_w) H_A) / Im(conj(H_w) H_sigma).
//! ```
//!
//! The cycle is **stable** when a larger amplitude decays, `sigma/dA < 0` ([`RingCycle::growth`]).
//! Where every factor of `R` is analytic in `s` (one place: `A_0` is the input itself),
//! `H_sigma = -j H_w` and the rule is the single-element rule of [`crate::balance`],
//! `Im(H_A/H_w) < 0` (Loeb's criterion; the Jacobian determinant of the log residual positive);
//! for a ring the amplitudes `A_i = |E_i|` are not analytic in `s` and `H_sigma` carries their
//! change, `d ln A_i/d sigma = d arg(G_0 ... G_{i-1})/dw`, besides the links' own. The test
//! `tests/ring.rs` checks the rule against runs of the ring in the time domain.
//!
//! The table is built with the work that depends on one axis done once
//! ([`RingDf`]'s [`crate::nonlinearity::Nonlinearity::tabulate`]): every link `G_i(jw)` once per
//! frequency, a first place whose describing function depends on the amplitude only once per
//! amplitude; the values are those of `N_eq` at each node bit for bit. `limit-cycles` and
//! [`Loop::ring_boundaries`] build it once for every gain ([`Loop::ring_case_in`]).
//!
//! # Time domain
//!
//! A ring of several places is the loop `u = P_{m-1}(G_{m-2}(... P_0(e)))`, `e = -k G_{m-1} u`:
//! its chain from the first place on ([`Ring::parts`]) closed by the last link, so it runs in
//! the chain's time domain ([`crate::time::chain`]: every block's states, every element's events
//! located as for a chain). `tests/ring_time.rs` checks it against a fixed-step run of the ring
//! written in the test. Periodic orbits (`orbit`) and `verify` (which starts its runs on the
//! linearised cycle of one element) refuse a ring naming `block`.
//!
//! # Numerical hazards
//!
//! * **Filter hypothesis, place by place.** Each place is assumed to see a sinusoid: the links
//!   between places must filter the harmonics of the place before (no harmonic ratio is
//!   reported for a ring: `harmonic_ratio` is `null`).
//! * **Chains at one place** (two nonlinear blocks with no linear block between) need the chain's
//!   describing function; harmonic balance refuses them naming the block.
//!
//! # References
//!
//! J. M. Loeb, "Advances in nonlinear servo theory", in *Frequency Response*, ed. R. Oldenburger
//! (1956); A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear
//! System Design* (1968), ch. 2 (loops with several nonlinearities, the describing function of
//! each taken at the sinusoid it sees).

mod balance;
mod table;

pub use balance::{ring_search_box, CyclesBoundaries, CyclesCase, RingCase, RingCycle, RingDf};

use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::nonlinearity::Ring;

impl Loop {
    /// The loop of a ring ([`crate::nonlinearity::ring`]): the gain `k` (named `gain_name`) on
    /// the closing link. A ring of one place is exactly [`Loop::siso`] of the product of the
    /// linear blocks with that place's element (or chain); a longer ring is the loop of its
    /// closing link and its chain from the first place on, with [`Loop::ring`] set.
    ///
    /// # Errors
    ///
    /// The ring's own checks ([`Ring::new`]), an improper closing link, a bad gain.
    pub fn from_ring(ring: &Ring, gain_name: &str, k: f64) -> Result<Loop> {
        ring.validate()?;
        let (closing, chain) = ring.parts()?;
        let several = chain.is_ring();
        let mut l = Loop::siso(&closing, chain, gain_name, k).map_err(|e| ring.name_error(e))?;
        if several {
            l.ring = Some(ring.clone());
        }
        Ok(l)
    }

    /// `err` from an analysis of the loop's chain, under the ring's block names when the loop
    /// is a ring of several places ([`Ring::name_error`]: `block[i]`, not the chain's stage
    /// `nonlinearity[j]`); unchanged otherwise.
    pub fn ring_error(&self, err: Error) -> Error {
        match &self.ring {
            Some(r) => r.name_error(err),
            None => err,
        }
    }
}
