//! The control engine with hard stops under a sinusoidal command: every periodic steady state in
//! closed form (Lester 1965, Appendix A, eqs. (A1)-(A26)).
//!
//! # The problem
//!
//! The engine obeys `beta'' + 2 xi wn beta' + wn^2 beta = wn^2 beta0 sin(w t)` (eq. (A1)) with
//! `|beta| <= beta_l` and `beta' = 0` on a stop (eqs. (A2)-(A3)). With `tau = w t / (2 pi)`,
//! `Omega = w/wn`, `Omega_d = Omega / sqrt(1 - xi^2)`, `sigma = beta0/beta_l` and `delta = beta/beta0`
//! (eq. (A4)) it becomes eqs. (A6)-(A8):
//! `delta_tautau + 2 xi (2 pi/Omega) delta_tau + (2 pi/Omega)^2 delta = (2 pi/Omega)^2 sin(2 pi tau)`,
//! `|delta| <= L = 1/sigma`, `delta_tau = 0` on a stop.
//!
//! Internally the module works in the forcing phase `theta = 2 pi tau` (radians). Then
//! `delta'' + 2 a delta' + (1/Omega^2) delta = sin(theta)/Omega^2` with decay rate `a = xi/Omega`
//! and damped frequency `w_d = sqrt(1 - xi^2)/Omega = 1/Omega_d`; public results are in `tau`.
//!
//! # Derivation (checked against the OCR of the paper)
//!
//! * **Linear mode** (eqs. (A9)-(A11)). The particular solution is `delta_p = A sin(theta - phi_2)` with
//!   `A e^{-j phi_2} = 1/(1 - Omega^2 + 2 j xi Omega)`, i.e. `A = 1/sqrt(4 xi^2 Omega^2 + (1-Omega^2)^2)`
//!   and `phi_2 = atan2(2 xi Omega, 1 - Omega^2)` in `(0, pi)`. The OCR's `tan^-1(2 xi Omega/(1-Omega^2))`
//!   must be read as this two-argument angle, or the phase jumps by 180 degrees at resonance. It is a
//!   steady state exactly when `A <= 1/sigma`, and it always attracts (Floquet multipliers of modulus
//!   `exp(-2 pi xi / Omega)`).
//! * **Free flight after leaving a stop** (eq. (A14)). Leaving stop `s L` (s = +-1) at rest at phase
//!   `theta_0`, the motion is `delta = delta_p(theta) + e^{-a t'}(c_1 cos w_d t' + c_2 sin w_d t')`,
//!   `t' = theta - theta_0`, with `c_1 = s L - A sin(theta_0 - phi_2)` and
//!   `c_2 = (a c_1 - A cos(theta_0 - phi_2)) / w_d`. In the paper's form `B e^{-a t'} sin(w_d t' + phi_0)`
//!   this is `B sin phi_0 = c_1 = 1/sigma - A sin phi_1` and
//!   `B cos phi_0 = c_2 = xi (Omega_d/Omega)(1/sigma - A sin phi_1) - Omega_d A cos phi_1` with
//!   `phi_1 = theta_0 - phi_2` (eq. (A15)). The OCR of eq. (14c)/(A15) lost the left-hand side
//!   `phi_0 =` and prints a fraction without its numerator in (A15); the two components above are what
//!   the initial conditions (A12) give, and they avoid the quadrant ambiguity of `tan^-1`. We never form
//!   `B` and `phi_0`; `c_1, c_2` are the same numbers without a division by `sin phi_0` (which vanishes
//!   when the engine leaves the stop with `A sin phi_1 = 1/sigma`).
//! * **Rest on a stop** (eqs. (A17), (A19), (A23), (A24)). On the upper stop at rest the acceleration is
//!   `(sin theta - L)/Omega^2`; the stop holds the engine while this is positive, so for `sigma > 1` an
//!   engine that arrives with `sin theta > L` rests until `sin theta` falls through `L`, at
//!   `theta_2 = pi - asin(L)`, i.e. `tau_2 = 1/2 - tau_0`, `tau_0 = asin(1/sigma)/(2 pi)` (eq. (14e) is
//!   `tau_0`, not `tau_3` as the OCR prints). An engine that arrives with `sin theta <= L` (always the
//!   case for `sigma <= 1`) leaves at once: a *touch* (the paper's cusp).
//! * **Switching times.** Eq. (A25) is "the free flight from the release reaches `-L`"; eq. (A26)
//!   `tau_3 - tau_2 = 1/2` is the half-period symmetry of a touching orbit. The paper's rule, dwell for
//!   `sigma > 1` and touch for `sigma <= 1`, is incomplete; see *Traps* below.
//!
//! # How every steady state is found
//!
//! Between events the motion is the exact closed form above, so the response is an exact event map.
//! After every contact the state is `(+-L, 0)`, so an impacting orbit is determined by one contact
//! phase: the map is one-dimensional.
//!
//! 1. *Linear*: exists iff `A <= L` ([`EngineParams::linear_amplitude`]).
//! 2. *Orbits with a rest*: every such orbit passes through the release state `(theta_2, +L, 0)` or its
//!    mirror, so one event chain from the release decides everything: if its first rest is on the lower
//!    stop the orbit is the symmetric dwell orbit (touches on the way are allowed: hit-leave-hit-again);
//!    if it is on the upper stop one period later, a pair of one-sided dwelling orbits; otherwise no
//!    period-one orbit with a rest exists. The rest makes the map constant: multiplier 0 (superstable).
//! 3. *Touch-only orbits*: starting from an upper touch at phase `u` (all phases allowed by
//!    `sin u <= L`), the event chain gives contact times `t_k(u)`. A symmetric orbit with `k` contacts
//!    per half period solves `t_k(u) = u + pi` with contact `k` on the lower stop; an orbit of the full
//!    period solves `t_k(u) = u + 2 pi` with contact `k` on the upper stop. Each is scanned on a grid
//!    of `u`, cells where the contact sequence changes (grazing) are bisected, and sign changes are
//!    solved by Brent's method ([`crate::roots::brent`]); roots are verified (residual, sequence) and
//!    duplicates merged. Up to [`MAX_CONTACTS_PER_PERIOD`] contacts per half period (symmetric) or per
//!    period are searched; orbits of longer period (subharmonics) are not.
//! 4. *Attraction*: the derivative of the contact-to-contact map is
//!    `dt_{i+1}/dt_i = Phi_12(t_{i+1} - t_i) f_i / v_{i+1}`, with `Phi_12(t) = e^{-a t} sin(w_d t)/w_d`,
//!    `f_i` the acceleration just after leaving contact `i` and `v_{i+1}` the arrival velocity
//!    (it is 0 after a rest). The Floquet multiplier is the product over one period; the orbit attracts
//!    iff its modulus is below 1.
//!
//! # Example
//!
//! ```
//! use dfstab::actuator::{all_steady_states, steady_state, EngineParams, SteadyKind};
//! // Figure 4(a): xi = 0.4, Omega = 1.2, sigma = 2 rests on the stops; released at tau_2 = 5/12.
//! let p = EngineParams::new(0.4, 1.2, 2.0)?;
//! let st = steady_state(&p)?;
//! assert_eq!(st.mode, SteadyKind::Dwell);
//! let [_, tau2, _, _] = st.paper_times().unwrap();
//! assert!((tau2 - 5.0 / 12.0).abs() < 1e-12);
//! // In the jump band both the linear and an impacting response attract.
//! let all = all_steady_states(&EngineParams::new(0.4, 1.2, 1.02)?)?;
//! assert_eq!(all.iter().filter(|s| s.attracting()).count(), 2);
//! # Ok::<(), dfstab::Error>(())
//! ```
//!
//! # Traps (all covered by tests)
//!
//! * A dwell that is not: `xi = 0.7, Omega = 1, sigma = 1.5` has no root of (A25) with `tau_3 <= tau_4`;
//!   the true response touches and leaves although `sigma > 1`.
//! * Hit, leave, hit again: for `sigma` just above 1 at low `Omega`, four contacts a period.
//! * Jump: above resonance, the linear response and an impacting one both attract for `sigma` just
//!   below `1/A` (band opens near `Omega` 0.91-0.92 for `xi = 0.4`; `0.99 < sigma < 1.056` at
//!   `Omega = 1.2`), with an unstable touching orbit between them.
//! * Symmetry breaking: `xi = 0.4`, `Omega` about 0.5-0.9, `1 < sigma A < 1.01`: the symmetric touching
//!   orbit exists but its half-period multiplier is below -1; the attractor hits one stop per period.
//!
//! # Bands found (`band_edges`; relative to grazing `sigma A = 1`, `beta_l`-independent)
//!
//! | xi  | Omega       | phenomenon | extent in `sigma A - 1` |
//! |-----|-------------|------------|--------------------------|
//! | 0.4 | 0.92 - 2+   | jump: linear and impacting both attract | `-7.6e-6` (0.92), `-3.2e-3` (0.98), `-4.7e-2` (1.16), `-6.9e-2` (1.22), `-0.24` (1.94) up to 0 |
//! | 0.4 | 0.2 - 0.56  | thin jump slivers (saddle-node just below grazing) | up to `-1e-4` (0.38) |
//! | 0.4 | 0.5 - 0.86  | symmetry breaking: one-sided attractors | from `1e-6`..`1.3e-3` up to `6e-4` (0.5), `1.5e-2` (0.68), `1.6e-2` (0.74), `4.6e-3` (0.86) |
//! | 0.4 | 0.62 - 0.86 | no period-one attractor (between grazing and symmetry breaking) | up to `1.3e-3` (0.80) |
//! | 0.7 | 0.74 - 2+   | jump | `-1.3e-5` (0.74), `-1.2e-3` (0.86), `-1.0e-2` (1.04), `-0.13` (1.94) up to 0 |
//! | 0.7 | 0.38 - 0.68 | symmetry breaking | up to `2e-4` |
//! | 0.7 | 0.50 - 0.68 | no period-one attractor | up to `5e-7` |
//!
//! At `xi = 0.4, Omega = 1.2` the jump band is `0.9913 < sigma < 1.0560`: the paper's rule (linear for
//! `A <= 1/sigma`) misses the impacting attractor there and its `N` jumps by up to 0.29 (`beta_l = 90`).
//! Near grazing a plastic impact makes the contact-map derivative scale like 1/(arrival velocity), so
//! grazing orbits are saddles and impacting attractors are generically not born continuously from the
//! linear response: `N` jumps (by about 1e-3 at `xi = 0.4, Omega = 0.4`) at `sigma A = 1` even where
//! the bands are thin.
//!
//! # Numerical hazards
//!
//! Contacts are located by sampling the closed form at steps of at most 1/10 of the shorter of the
//! forcing and damped periods and bracketing sign changes of `delta -+ L` and, for a tangential
//! approach, of the velocity (local extrema). Two extrema inside one step, or a return to the stop
//! just left within `1e-10` of a step, can be missed; both only happen at grazing, where orbits are
//! born or die. Right after leaving a stop, `delta - L` is computed without cancellation (a
//! sixth-order Taylor series for the first instants, which resolves the `s^3` start after a release).
//! Orbits near a saddle-node (where two roots merge) may be missed by the grid scan; the default
//! solver ([`steady_state`]) does not depend on the scan unless the paper's branch fails.
//!
//! # Layout
//!
//! This file holds the parameters and the result types; the work is split along the method's
//! steps: `closed_form` (the dynamics between events, eqs. (A9)-(A19)), `assemble` (a steady
//! state from its contacts, with its Floquet multiplier), `touch` (the touch-only orbits, step 3),
//! `enumerate` (every branch at a point, the default branch, cost limits), `waveform` (sampled
//! waveforms, figure 4) and `bands` (the band edges above).
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), Appendix A.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use crate::error::{require_open, require_positive, Error, Result};
use crate::labels::{Attraction, BranchKind, BranchLabel, EventKind, Stop};
use crate::roots::brent;

mod assemble;
mod bands;
mod closed_form;
mod enumerate;
mod touch;
mod waveform;

pub use bands::{band_edges, BandEdges};
pub use enumerate::{
    all_steady_states, impacting_attractors, steady_state, MAX_FREE_PERIODS, MIN_ENUMERATION_OMEGA,
    MIN_ENUMERATION_XI, MIN_XI,
};
pub use waveform::{figure4, integrate_from_stop, waveform, WaveformPanel};

#[allow(unused_imports)]
use {assemble::*, closed_form::*, enumerate::*, touch::*};

/// Most contacts searched per half period (symmetric orbits) or per period (other orbits).
pub const MAX_CONTACTS_PER_PERIOD: usize = 4;

/// Grid of contact phases scanned for touch-only orbits in [`all_steady_states`].
const SCAN_POINTS: usize = 192;
/// Longest event chain before the integration gives up (chattering).
const MAX_CHAIN: usize = 48;
/// Root tolerance in phase (radians).
const PHASE_TOL: f64 = 1e-14;
/// Largest residual accepted for a fixed point (radians of phase).
const FIXED_POINT_RESIDUAL: f64 = 1e-9;

/// The three nondimensional parameters of eqs. (A4)-(A8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EngineParams {
    /// Damping ratio `xi`, in (0, 1) for the closed form.
    pub xi: f64,
    /// Frequency ratio `Omega = w/wn` (> 0).
    pub omega_ratio: f64,
    /// Amplitude ratio `sigma = beta0/beta_l` (> 0).
    pub sigma: f64,
}

impl EngineParams {
    /// Validated parameters; errors name the parameter (`xi`, `omega-ratio`, `sigma`).
    pub fn new(xi: f64, omega_ratio: f64, sigma: f64) -> Result<Self> {
        let p = Self {
            xi,
            omega_ratio,
            sigma,
        };
        p.validate()?;
        Ok(p)
    }

    /// Checks `xi` in [`MIN_XI`, 1), `Omega > 0`, `sigma > 0`, all finite.
    pub fn validate(&self) -> Result<()> {
        require_open("xi", self.xi, 0.0, 1.0)?;
        if self.xi < MIN_XI {
            return Err(Error::invalid(
                "xi",
                self.xi,
                format!(
                    "must be in [{MIN_XI:e}, 1) for the engine's steady state (below, the free \
                     motion does not decay and the contact searches do not finish)"
                ),
            ));
        }
        require_positive("omega-ratio", self.omega_ratio)?;
        require_positive("sigma", self.sigma)?;
        Ok(())
    }

    /// Linear amplitude ratio `A` of eq. (A10).
    pub fn linear_amplitude(&self) -> f64 {
        let w = self.omega_ratio;
        1.0 / (4.0 * self.xi * self.xi * w * w + (1.0 - w * w).powi(2)).sqrt()
    }

    /// Linear phase lag `phi_2` of eq. (A11), radians in (0, pi) (two-argument arctangent).
    pub fn linear_phase(&self) -> f64 {
        let w = self.omega_ratio;
        (2.0 * self.xi * w).atan2(1.0 - w * w)
    }

    /// Stop position `L = 1/sigma` in units of `delta` (eq. (A7)).
    pub fn limit(&self) -> f64 {
        1.0 / self.sigma
    }
}

/// Kind of steady state (serde names `linear`, `touch`, `dwell`, `one-sided`, `multi-impact`,
/// `asymmetric`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SteadyKind {
    /// Never reaches a stop: eq. (A9).
    Linear,
    /// Symmetric, one touch (arrive and leave at once) per stop per period: the paper's cusp,
    /// eqs. (A25)-(A26).
    Touch,
    /// Symmetric, rests on each stop until the drive turns inward: eqs. (A16)-(A25); may include extra
    /// touches before the rest (hit-leave-hit-again).
    Dwell,
    /// Reaches only one of the two stops (with or without a rest); its mirror image is a separate orbit.
    OneSided,
    /// Symmetric, more than one touch per stop per period, no rest.
    MultiImpact,
    /// Reaches both stops but is not half-wave antisymmetric.
    Asymmetric,
}

/// A switching time of a steady state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Time in periods, in [0, 1).
    pub tau: f64,
    /// Which stop.
    pub stop: Stop,
    /// What happens.
    pub kind: EventKind,
}

/// One piece of the waveform `delta(tau)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Piece {
    /// `delta = A sin(2 pi tau - phi_2)` (eq. (A9)).
    Linear {
        /// Start, periods.
        tau_start: f64,
        /// End, periods.
        tau_end: f64,
    },
    /// Free flight that left stop `from` at rest at `tau_start` (eq. (A14)).
    Free {
        /// Start, periods.
        tau_start: f64,
        /// End, periods.
        tau_end: f64,
        /// The stop left at `tau_start`.
        from: Stop,
    },
    /// Resting on a stop (eqs. (A17), (A19)).
    Rest {
        /// Start, periods.
        tau_start: f64,
        /// End, periods.
        tau_end: f64,
        /// The stop.
        stop: Stop,
    },
}

impl Piece {
    /// `(tau_start, tau_end)`.
    pub fn span(&self) -> (f64, f64) {
        match *self {
            Piece::Linear { tau_start, tau_end }
            | Piece::Free {
                tau_start, tau_end, ..
            }
            | Piece::Rest {
                tau_start, tau_end, ..
            } => (tau_start, tau_end),
        }
    }
}

/// A periodic steady state of the engine with stops.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SteadyState {
    /// The parameters it belongs to.
    pub params: EngineParams,
    /// Its kind.
    pub mode: SteadyKind,
    /// Which of the coexisting branches this is, e.g. `touch`, `one-sided-upper`, `dwell`,
    /// `touch-unstable` (unique within one [`all_steady_states`] result).
    pub branch: BranchLabel,
    /// Half-wave antisymmetric, `delta(tau + 1/2) = -delta(tau)` (then `gamma` has odd harmonics only).
    pub symmetric: bool,
    /// Local stability.
    pub stability: Attraction,
    /// The nontrivial Floquet multiplier of the one-period map: product of contact-map derivatives
    /// for impacting orbits (0 with a rest: superstable), `exp(-2 pi xi/Omega)` (modulus) for linear.
    pub floquet_multiplier: f64,
    /// For symmetric impacting orbits, the multiplier of the half-period map composed with the mirror
    /// `delta -> -delta` (its square is `floquet_multiplier`); below -1 means symmetry breaking.
    pub half_period_multiplier: Option<f64>,
    /// Whether this is the response the paper's rule describes (linear if `A <= 1/sigma`, else the
    /// symmetric dwell for `sigma > 1`, the symmetric touch for `sigma <= 1`).
    pub paper_branch: bool,
    /// Contacts per period.
    pub contacts_per_period: usize,
    /// Switching times over one period, sorted by `tau` in [0, 1).
    pub events: Vec<Event>,
    /// Waveform pieces covering exactly one period `[tau_ref, tau_ref + 1]` (`tau_ref` in [0, 1)).
    pub pieces: Vec<Piece>,
}

impl SteadyState {
    /// Whether it attracts.
    pub fn attracting(&self) -> bool {
        self.stability == Attraction::Attracting
    }

    /// `delta(tau)` for any `tau` (periodic extension), by the closed form of its piece.
    pub fn delta(&self, tau: f64) -> f64 {
        self.delta_and_rate(tau).0
    }

    /// `(delta, d delta / d tau)` at `tau`.
    pub fn delta_and_rate(&self, tau: f64) -> (f64, f64) {
        let d = Dyn::new(&self.params);
        let t0 = self.pieces[0].span().0;
        let t = t0 + (tau - t0).rem_euclid(1.0);
        let piece = self
            .pieces
            .iter()
            .find(|p| t <= p.span().1)
            .unwrap_or(&self.pieces[self.pieces.len() - 1]);
        let (x, v) = d.piece_xv(piece, t * TAU);
        (x, v * TAU)
    }

    /// Samples `delta` at `n` equally spaced times `tau = k/n`, `k = 0..n`.
    pub fn sample(&self, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let tau = k as f64 / n as f64;
                (tau, self.delta(tau))
            })
            .collect()
    }

    /// The paper's switching times `(tau_1, tau_2, tau_3, tau_4)` (eqs. (A21)-(A24)) for a symmetric
    /// orbit: arrival at and departure from the upper stop, then the lower. For a touch
    /// `tau_1 = tau_2`. `None` for other orbits.
    pub fn paper_times(&self) -> Option<[f64; 4]> {
        if !matches!(self.mode, SteadyKind::Touch | SteadyKind::Dwell) {
            return None;
        }
        let upper = |kind: EventKind| {
            self.events
                .iter()
                .find(|e| e.stop == Stop::Upper && e.kind == kind)
                .map(|e| e.tau)
        };
        let (t1, t2) = match self.mode {
            SteadyKind::Dwell => (upper(EventKind::Arrive)?, upper(EventKind::Release)?),
            _ => {
                let t = upper(EventKind::Touch)?;
                (t, t)
            }
        };
        Some([t1, t2, (t1 + 0.5) % 1.0, (t2 + 0.5) % 1.0])
    }
}
