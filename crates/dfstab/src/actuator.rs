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
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), Appendix A.

use std::f64::consts::{PI, TAU};

use serde::{Deserialize, Serialize};

use crate::error::{require_open, require_positive, Error, Result};
use crate::labels::{Attraction, BranchKind, BranchLabel, EventKind, Stop};
use crate::roots::brent;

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

    /// `Omega_d = Omega / sqrt(1 - xi^2)` (eq. (A4)).
    pub fn omega_d(&self) -> f64 {
        self.omega_ratio / (1.0 - self.xi * self.xi).sqrt()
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

    /// `tau_0 = asin(1/sigma)/(2 pi)` (eq. (A23)); `None` for `sigma <= 1`.
    pub fn tau0(&self) -> Option<f64> {
        (self.sigma > 1.0).then(|| self.limit().asin() / TAU)
    }

    /// Release time from the upper stop `tau_2 = 1/2 - tau_0` (eq. (A24)); `None` for `sigma <= 1`.
    pub fn release_tau(&self) -> Option<f64> {
        self.tau0().map(|t0| 0.5 - t0)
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

// ----------------------------------------------------------------------------------------------
// Closed-form dynamics in the phase theta = 2 pi tau.

#[derive(Debug, Clone, Copy)]
pub(crate) struct Dyn {
    lim: f64,
    a: f64,
    wd: f64,
    inv_w2: f64,
    amp: f64,
    phi2: f64,
    /// asin(L) when L < 1 (sigma > 1): the drive can hold the engine on a stop.
    asin_lim: Option<f64>,
    /// Sampling step for contact detection.
    step: f64,
}

/// A free flight from a stop: `x = p(theta) + e^{-a s}(c1 cos wd s + c2 sin wd s)`, `s = theta - t0`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flight {
    pub(crate) t0: f64,
    pub(crate) c1: f64,
    pub(crate) c2: f64,
}

/// One contact of an event chain.
#[derive(Debug, Clone, Copy)]
struct Contact {
    t: f64,
    stop: Stop,
    velocity: f64,
    /// Release phase if the engine rests.
    release: Option<f64>,
}

impl Dyn {
    pub(crate) fn new(p: &EngineParams) -> Self {
        let lim = p.limit();
        let wd = (1.0 - p.xi * p.xi).sqrt() / p.omega_ratio;
        Self {
            lim,
            a: p.xi / p.omega_ratio,
            wd,
            inv_w2: 1.0 / (p.omega_ratio * p.omega_ratio),
            amp: p.linear_amplitude(),
            phi2: p.linear_phase(),
            asin_lim: (lim < 1.0).then(|| lim.asin()),
            step: (TAU / 10.0).min(TAU / wd / 10.0),
        }
    }

    #[inline]
    fn particular(&self, t: f64) -> (f64, f64) {
        let (s, c) = (t - self.phi2).sin_cos();
        (self.amp * s, self.amp * c)
    }

    #[inline]
    pub(crate) fn depart(&self, t0: f64, stop: Stop) -> Flight {
        let (p, dp) = self.particular(t0);
        let c1 = stop.sign() * self.lim - p;
        let c2 = (self.a * c1 - dp) / self.wd;
        Flight { t0, c1, c2 }
    }

    /// Position and velocity (per radian of phase) of a flight.
    #[inline]
    pub(crate) fn xv(&self, f: &Flight, t: f64) -> (f64, f64) {
        let s = t - f.t0;
        let e = (-self.a * s).exp();
        let (sn, cs) = (self.wd * s).sin_cos();
        let (p, dp) = self.particular(t);
        let x = p + e * (f.c1 * cs + f.c2 * sn);
        let v = dp
            + e * ((self.wd * f.c2 - self.a * f.c1) * cs - (self.a * f.c2 + self.wd * f.c1) * sn);
        (x, v)
    }

    /// `x(t) - x(t0)` without cancellation for a flight that left a stop at rest, where the acceleration
    /// was `f0`. For `t - t0` below `1e-2` of the fastest time scale a sixth-order Taylor series from
    /// the ODE is used (it resolves the `s^2` and `s^3` behaviour near a release, where the direct form
    /// drowns in round-off); otherwise a form free of the `O(1)` cancellation.
    #[inline]
    fn dx_from_start(&self, f: &Flight, f0: f64, t: f64) -> f64 {
        let s = t - f.t0;
        let w2 = self.inv_w2;
        let scale = 1.0f64.max(w2.sqrt()).max(self.a);
        if s * scale < 1e-2 {
            let (sn, cs) = f.t0.sin_cos();
            let x2 = f0;
            let x3 = -2.0 * self.a * x2 + w2 * cs;
            let x4 = -2.0 * self.a * x3 - w2 * x2 - w2 * sn;
            let x5 = -2.0 * self.a * x4 - w2 * x3 - w2 * cs;
            let x6 = -2.0 * self.a * x5 - w2 * x4 + w2 * sn;
            return s
                * s
                * (x2 / 2.0
                    + s * (x3 / 6.0 + s * (x4 / 24.0 + s * (x5 / 120.0 + s * x6 / 720.0))));
        }
        let dp = 2.0 * self.amp * (0.5 * (t + f.t0) - self.phi2).cos() * (0.5 * s).sin();
        let em1 = (-self.a * s).exp_m1();
        let (sn, cs) = (self.wd * s).sin_cos();
        let half = (0.5 * self.wd * s).sin();
        let cm1 = -2.0 * half * half;
        dp + f.c1 * (em1 * cs + cm1) + f.c2 * (1.0 + em1) * sn
    }

    fn piece_xv(&self, piece: &Piece, t: f64) -> (f64, f64) {
        match *piece {
            Piece::Linear { .. } => self.particular(t),
            Piece::Rest { stop, .. } => (stop.sign() * self.lim, 0.0),
            Piece::Free {
                tau_start, from, ..
            } => {
                let f = self.depart(tau_start * TAU, from);
                self.xv(&f, t)
            }
        }
    }

    /// Acceleration at rest on `stop` at phase `t` (positive = outward for the upper stop).
    #[inline]
    fn rest_accel(&self, t: f64, stop: Stop) -> f64 {
        (t.sin() - stop.sign() * self.lim) * self.inv_w2
    }

    /// If an engine arriving on `stop` at `t` is held there, the release phase (> t).
    fn release_after(&self, t: f64, stop: Stop) -> Option<f64> {
        let asl = self.asin_lim?;
        if stop.sign() * t.sin() - self.lim <= 0.0 {
            return None;
        }
        let (lo, rel) = match stop {
            Stop::Upper => (asl, PI - asl),
            Stop::Lower => (PI + asl, TAU - asl),
        };
        let k = ((t - lo) / TAU).floor();
        Some(rel + TAU * k)
    }

    /// The first contact after leaving `from` at rest (flight `f`), up to phase `t_max`.
    fn next_contact(&self, f: &Flight, from: Stop, t_max: f64) -> Result<Option<(f64, Stop, f64)>> {
        let lim = self.lim;
        // Acceleration on leaving; exactly zero at a release (sin t0 = +-L to round-off).
        let f0 = {
            let g = f.t0.sin() - from.sign() * lim;
            if g.abs() < 8.0 * f64::EPSILON {
                0.0
            } else {
                g * self.inv_w2
            }
        };
        // Signed distance to each stop, negative inside: g_up = x - L, g_lo = -x - L.
        let near = 0.25 * self.step;
        let dist = |t: f64| -> (f64, f64, f64) {
            let (x, v) = self.xv(f, t);
            let d0 = if t - f.t0 < near {
                self.dx_from_start(f, f0, t)
            } else {
                x - from.sign() * lim
            };
            match from {
                Stop::Upper => (d0, -x - lim, v),
                Stop::Lower => (x - lim, -d0, v),
            }
        };
        let first = (1e-10 * self.step).max(1e-300);
        // Quick return to the stop just left: x - sL ~ g2 s^2/2 + g3 s^3/6 (signs toward the stop).
        // It returns at s ~ -3 g2/g3 only if g3 > 0; sample geometrically from a fraction of that.
        let g2 = from.sign() * f0;
        let g3 = from.sign() * (-2.0 * self.a * f0 + self.inv_w2 * f.t0.cos());
        let mut geometric = if g3 > 0.0 {
            // `step.max(first)`: at extreme frequency ratios (Omega ~ 1e-300) the step underflows
            // below `first`, and `clamp` would panic on a reversed range.
            Some((0.3 * 3.0 * (-g2).max(0.0) / g3).clamp(first, self.step.max(first)))
        } else {
            None
        };
        let mut ta = f.t0 + first;
        if ta >= t_max {
            return Ok(None);
        }
        let (mut ua, mut la, mut va) = dist(ta);
        // A return within `first` of leaving is below resolution: the engine is taken to have left.
        match from {
            Stop::Upper => ua = ua.min(-f64::MIN_POSITIVE),
            Stop::Lower => la = la.min(-f64::MIN_POSITIVE),
        }
        loop {
            // geometric steps first where a quick return is possible, then uniform
            let tb = match geometric {
                Some(s) if s < self.step => {
                    geometric = Some(4.0 * s);
                    f.t0 + s
                }
                _ => ta + self.step,
            }
            .min(t_max);
            let (ub, lb, vb) = dist(tb);
            let mut best: Option<(f64, Stop)> = None;
            // upper: crossing or tangential maximum
            for (stop, ga, gb, sa, sb) in [
                (Stop::Upper, ua, ub, va, vb),
                (Stop::Lower, la, lb, -va, -vb),
            ] {
                let gfun = |t: f64| {
                    let (u, l, _) = dist(t);
                    if stop == Stop::Upper {
                        u
                    } else {
                        l
                    }
                };
                let hit = if gb >= 0.0 {
                    Some(brent(gfun, ta, tb, ga, gb, PHASE_TOL)?)
                } else if sa > 0.0 && sb < 0.0 {
                    let vf = |t: f64| dist(t).2 * stop.sign();
                    let tm = brent(vf, ta, tb, sa, sb, PHASE_TOL)?;
                    let gm = gfun(tm);
                    if gm >= 0.0 {
                        Some(brent(gfun, ta, tm, ga, gm, PHASE_TOL)?)
                    } else {
                        None
                    }
                } else {
                    None
                };
                if let Some(th) = hit {
                    if !matches!(best, Some((tb0, _)) if tb0 <= th) {
                        best = Some((th, stop));
                    }
                }
            }
            if let Some((th, stop)) = best {
                let (_, v) = self.xv(f, th);
                return Ok(Some((th, stop, v)));
            }
            if tb >= t_max {
                return Ok(None);
            }
            ta = tb;
            ua = ub;
            la = lb;
            va = vb;
        }
    }

    /// Event chain from leaving `stop` at rest at phase `t`, up to phase `t_end`.
    fn chain(&self, stop: Stop, t: f64, t_end: f64, stop_at_rest: bool) -> Result<Vec<Contact>> {
        let (mut t, mut stop) = (t, stop);
        let mut out = Vec::new();
        for _ in 0..MAX_CHAIN {
            let f = self.depart(t, stop);
            match self.next_contact(&f, stop, t_end)? {
                None => return Ok(out),
                Some((tc, sc, vc)) => {
                    let release = self.release_after(tc, sc);
                    out.push(Contact {
                        t: tc,
                        stop: sc,
                        velocity: vc,
                        release,
                    });
                    if release.is_some() && stop_at_rest {
                        return Ok(out);
                    }
                    t = release.unwrap_or(tc);
                    stop = sc;
                }
            }
        }
        Err(Error::NoConvergence {
            solver: "impact chain",
            detail: format!("more than {MAX_CHAIN} contacts in one period (chattering)"),
        })
    }

    /// Derivative of the next contact time with respect to the departure time, for a departure by
    /// touch at `t_dep` from `stop` and arrival at `t_arr` with velocity `v_arr`.
    fn map_derivative(&self, t_dep: f64, stop: Stop, t_arr: f64, v_arr: f64) -> f64 {
        let s = t_arr - t_dep;
        let phi12 = (-self.a * s).exp() * (self.wd * s).sin() / self.wd;
        phi12 * self.rest_accel(t_dep, stop) / v_arr
    }
}

// ----------------------------------------------------------------------------------------------
// Orbit assembly.

fn stability_of(mu: f64) -> Attraction {
    let m = mu.abs();
    if m < 1.0 - 1e-9 {
        Attraction::Attracting
    } else if m <= 1.0 + 1e-9 {
        Attraction::Marginal
    } else {
        Attraction::Unstable
    }
}

fn linear_state(p: &EngineParams) -> SteadyState {
    SteadyState {
        params: *p,
        mode: SteadyKind::Linear,
        branch: BranchLabel::of(BranchKind::Linear),
        symmetric: true,
        stability: Attraction::Attracting,
        floquet_multiplier: (-TAU * p.xi / p.omega_ratio).exp(),
        half_period_multiplier: None,
        paper_branch: true,
        contacts_per_period: 0,
        events: Vec::new(),
        pieces: vec![Piece::Linear {
            tau_start: 0.0,
            tau_end: 1.0,
        }],
    }
}

/// Builds a steady state from the contacts of one full period (reference contact first).
fn assemble(
    p: &EngineParams,
    full: &[(f64, Stop, Option<f64>)],
    multiplier: f64,
    half_multiplier: Option<f64>,
    symmetric: bool,
) -> SteadyState {
    let t_ref = full[0].0;
    let mut pieces = Vec::new();
    let mut events = Vec::new();
    let n = full.len();
    for (i, &(t, stop, rel)) in full.iter().enumerate() {
        let t_next = if i + 1 < n {
            full[i + 1].0
        } else {
            t_ref + TAU
        };
        let dep = match rel {
            Some(r) => {
                pieces.push(Piece::Rest {
                    tau_start: t / TAU,
                    tau_end: r / TAU,
                    stop,
                });
                events.push(Event {
                    tau: (t / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Arrive,
                });
                events.push(Event {
                    tau: (r / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Release,
                });
                r
            }
            None => {
                events.push(Event {
                    tau: (t / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Touch,
                });
                t
            }
        };
        pieces.push(Piece::Free {
            tau_start: dep / TAU,
            tau_end: t_next / TAU,
            from: stop,
        });
    }
    // shift so that the first piece starts in [0, 1)
    let shift = (t_ref / TAU).floor();
    for pc in &mut pieces {
        match pc {
            Piece::Linear { tau_start, tau_end }
            | Piece::Free {
                tau_start, tau_end, ..
            }
            | Piece::Rest {
                tau_start, tau_end, ..
            } => {
                *tau_start -= shift;
                *tau_end -= shift;
            }
        }
    }
    events.sort_by(|a, b| a.tau.total_cmp(&b.tau));
    let any_rest = full.iter().any(|c| c.2.is_some());
    let one_side = full.iter().all(|c| c.1 == full[0].1);
    let (mode, branch) = if symmetric {
        if any_rest {
            (SteadyKind::Dwell, BranchLabel::of(BranchKind::Dwell))
        } else if n == 2 {
            (SteadyKind::Touch, BranchLabel::of(BranchKind::Touch))
        } else {
            (
                SteadyKind::MultiImpact,
                BranchLabel::of(BranchKind::MultiImpact { contacts: n }),
            )
        }
    } else if one_side {
        (
            SteadyKind::OneSided,
            BranchLabel {
                side: Some(full[0].1),
                ..BranchLabel::of(BranchKind::OneSided)
            },
        )
    } else {
        (
            SteadyKind::Asymmetric,
            BranchLabel::of(BranchKind::Asymmetric { contacts: n }),
        )
    };
    let stability = if any_rest {
        Attraction::Attracting
    } else {
        stability_of(multiplier)
    };
    let a = p.linear_amplitude();
    let linear = a <= p.limit();
    let paper_branch = !linear
        && ((p.sigma > 1.0 && mode == SteadyKind::Dwell)
            || (p.sigma <= 1.0 && mode == SteadyKind::Touch));
    SteadyState {
        params: *p,
        mode,
        branch,
        symmetric,
        stability,
        floquet_multiplier: multiplier,
        half_period_multiplier: half_multiplier,
        paper_branch,
        contacts_per_period: n,
        events,
        pieces,
    }
}

/// Full period of a symmetric cycle given its half (reference upper contact first).
fn mirror_full(half: &[(f64, Stop, Option<f64>)]) -> Vec<(f64, Stop, Option<f64>)> {
    let mut full = half.to_vec();
    full.extend(
        half.iter()
            .map(|&(t, s, r)| (t + PI, s.opposite(), r.map(|r| r + PI))),
    );
    full
}

/// Orbits with a rest (step 2 of the module docs).
fn dwell_orbits(p: &EngineParams, d: &Dyn) -> Result<Vec<SteadyState>> {
    let Some(asl) = d.asin_lim else {
        return Ok(Vec::new());
    };
    let t_rel = PI - asl;
    // Only a rest that ends at t_rel + pi (lower) or t_rel + 2 pi (upper) closes an orbit, and both
    // arrive before their release, so the chain need not be followed past t_rel + 2 pi (the 1e-6
    // keeps an arrival at the release phase itself, to round-off, inside the window).
    let chain = d.chain(Stop::Upper, t_rel, t_rel + TAU + 1e-6, true)?;
    let Some(last) = chain.last() else {
        return Ok(Vec::new());
    };
    let Some(rel) = last.release else {
        return Ok(Vec::new());
    };
    // Contacts of the cycle, starting at the rest on the upper stop (written as arrival = the
    // previous one, so the reference contact is the final rest moved back by its period).
    let mut contacts: Vec<(f64, Stop, Option<f64>)> = Vec::new();
    let symmetric = match last.stop {
        Stop::Lower if (rel - (t_rel + PI)).abs() < 1e-9 => true,
        Stop::Upper if (rel - (t_rel + TAU)).abs() < 1e-9 => false,
        _ => return Ok(Vec::new()),
    };
    let period = if symmetric { PI } else { TAU };
    // reference: the rest that ends at t_rel, arrival = last.t - period
    contacts.push((last.t - period, Stop::Upper, Some(t_rel)));
    contacts.extend(chain[..chain.len() - 1].iter().map(|c| (c.t, c.stop, None)));
    let full = if symmetric {
        mirror_full(&contacts)
    } else {
        contacts
    };
    let st = assemble(p, &full, 0.0, symmetric.then_some(0.0), symmetric);
    let mut out = vec![st];
    if !symmetric {
        out.push(mirror_state(p, &full, 0.0));
    }
    Ok(out)
}

fn mirror_state(p: &EngineParams, full: &[(f64, Stop, Option<f64>)], mu: f64) -> SteadyState {
    let m: Vec<_> = full
        .iter()
        .map(|&(t, s, r)| (t + PI, s.opposite(), r.map(|r| r + PI)))
        .collect();
    let mut st = assemble(p, &m, mu, None, false);
    // one-sided images are told apart by their stop; two-sided asymmetric ones by this suffix
    if st.mode == SteadyKind::Asymmetric {
        st.branch.mirror = true;
    }
    st
}

/// Evaluation of the touch chain from an upper touch at `u`.
struct ChainEval {
    u: f64,
    contacts: Vec<Contact>,
}

/// Target of the fixed-point search: `k` contacts, ending on the lower stop after half a period
/// (symmetric) or on the upper stop after a period.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Target {
    k: usize,
    symmetric: bool,
}

impl ChainEval {
    fn new(d: &Dyn, u: f64) -> Result<Self> {
        let contacts = d.chain(Stop::Upper, u, u + TAU + 0.5, true)?;
        Ok(Self { u, contacts })
    }

    /// `t_k - u - T`, if the chain has the shape the target asks for.
    fn residual(&self, tg: Target) -> Option<f64> {
        if self.contacts.len() < tg.k {
            return None;
        }
        if self.contacts[..tg.k - 1]
            .iter()
            .any(|c| c.release.is_some())
        {
            return None;
        }
        let c = self.contacts[tg.k - 1];
        let (want, span) = if tg.symmetric {
            (Stop::Lower, PI)
        } else {
            (Stop::Upper, TAU)
        };
        (c.stop == want).then_some(c.t - self.u - span)
    }

    fn same_shape(&self, other: &ChainEval, k: usize) -> bool {
        let a = &self.contacts;
        let b = &other.contacts;
        if a.len().min(k) != b.len().min(k) {
            return false;
        }
        a.iter()
            .zip(b.iter())
            .take(k)
            .enumerate()
            .all(|(i, (x, y))| {
                x.stop == y.stop && (i + 1 == k || x.release.is_some() == y.release.is_some())
            })
    }
}

fn targets() -> Vec<Target> {
    let mut v = Vec::new();
    for k in 1..=MAX_CONTACTS_PER_PERIOD {
        v.push(Target { k, symmetric: true });
        v.push(Target {
            k,
            symmetric: false,
        });
    }
    v
}

/// Touch-only orbits (step 3 of the module docs): fixed points `u` with their target.
fn touch_fixed_points(d: &Dyn) -> Result<Vec<(f64, Target)>> {
    let (lo, hi) = match d.asin_lim {
        Some(asl) => (PI - asl, TAU + asl),
        None => (0.0, TAU),
    };
    let evals: Vec<ChainEval> = (0..=SCAN_POINTS)
        .map(|j| ChainEval::new(d, lo + (hi - lo) * j as f64 / SCAN_POINTS as f64))
        .collect::<Result<_>>()?;
    let mut roots = Vec::new();
    let all = targets();
    for w in evals.windows(2) {
        search_cell(d, &w[0], &w[1], &all, 22, &mut roots)?;
    }
    Ok(roots)
}

fn search_cell(
    d: &Dyn,
    a: &ChainEval,
    b: &ChainEval,
    tgs: &[Target],
    depth: u32,
    out: &mut Vec<(f64, Target)>,
) -> Result<()> {
    let mut split = Vec::new();
    for &tg in tgs {
        if a.same_shape(b, tg.k) {
            if let (Some(ra), Some(rb)) = (a.residual(tg), b.residual(tg)) {
                if ra.signum() != rb.signum() || ra == 0.0 || rb == 0.0 {
                    if let Some(u) = solve_cell(d, a.u, b.u, ra, rb, tg, depth)? {
                        out.push((u, tg));
                    }
                }
            }
        } else {
            split.push(tg);
        }
    }
    if !split.is_empty() && depth > 0 {
        let m = ChainEval::new(d, 0.5 * (a.u + b.u))?;
        search_cell(d, a, &m, &split, depth - 1, out)?;
        search_cell(d, &m, b, &split, depth - 1, out)?;
    }
    Ok(())
}

fn solve_cell(
    d: &Dyn,
    ua: f64,
    ub: f64,
    ra: f64,
    rb: f64,
    tg: Target,
    depth: u32,
) -> Result<Option<f64>> {
    let mut shape_lost = false;
    let u = brent(
        |u| match ChainEval::new(d, u).ok().and_then(|e| e.residual(tg)) {
            Some(r) => r,
            None => {
                shape_lost = true;
                f64::NAN
            }
        },
        ua,
        ub,
        ra,
        rb,
        PHASE_TOL,
    );
    let u = match u {
        Ok(u) => u,
        Err(e) => {
            if shape_lost {
                // A grazing inside the cell: split and try both halves.
                if depth == 0 {
                    return Ok(None);
                }
                let m = 0.5 * (ua + ub);
                let em = ChainEval::new(d, m)?;
                if let Some(rm) = em.residual(tg) {
                    if rm.signum() != ra.signum() {
                        return solve_cell(d, ua, m, ra, rm, tg, depth - 1);
                    }
                    return solve_cell(d, m, ub, rm, rb, tg, depth - 1);
                }
                return Ok(None);
            }
            return Err(e);
        }
    };
    let e = ChainEval::new(d, u)?;
    match e.residual(tg) {
        Some(r) if r.abs() <= FIXED_POINT_RESIDUAL => Ok(Some(u)),
        // a jump of the residual through zero (discontinuity), not a fixed point
        _ => Ok(None),
    }
}

/// Builds the steady state of a touch-only fixed point.
fn touch_state(p: &EngineParams, d: &Dyn, u: f64, tg: Target) -> Result<Option<SteadyState>> {
    let e = ChainEval::new(d, u)?;
    let cs = &e.contacts[..tg.k];
    // every contact is a touch (the last one arrives at phase u + span, itself a touch phase; allow
    // round-off at the rest boundary)
    if cs[..tg.k - 1].iter().any(|c| c.release.is_some()) {
        return Ok(None);
    }
    let mut mu = 1.0;
    let (mut td, mut sd) = (u, Stop::Upper);
    for c in cs {
        mu *= d.map_derivative(td, sd, c.t, c.velocity);
        td = c.t;
        sd = c.stop;
    }
    let mut half: Vec<(f64, Stop, Option<f64>)> = vec![(u, Stop::Upper, None)];
    half.extend(cs[..tg.k - 1].iter().map(|c| (c.t, c.stop, None)));
    let st = if tg.symmetric {
        assemble(p, &mirror_full(&half), mu * mu, Some(mu), true)
    } else {
        // a full-period cycle of a symmetric orbit is found by its symmetric target
        if is_symmetric(&half) {
            return Ok(None);
        }
        assemble(p, &half, mu, None, false)
    };
    Ok(Some(st))
}

fn is_symmetric(full: &[(f64, Stop, Option<f64>)]) -> bool {
    let key = cycle_key(full);
    let m: Vec<_> = full
        .iter()
        .map(|&(t, s, r)| (t + PI, s.opposite(), r))
        .collect();
    keys_equal(&key, &cycle_key(&m))
}

fn cycle_key(full: &[(f64, Stop, Option<f64>)]) -> Vec<(f64, Stop)> {
    let mut k: Vec<(f64, Stop)> = full
        .iter()
        .map(|&(t, s, _)| (t.rem_euclid(TAU), s))
        .collect();
    k.sort_by(|a, b| a.0.total_cmp(&b.0));
    k
}

fn keys_equal(a: &[(f64, Stop)], b: &[(f64, Stop)]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            let dt = (x.0 - y.0).abs();
            x.1 == y.1 && (dt < 1e-7 || (TAU - dt) < 1e-7)
        })
}

fn state_key(st: &SteadyState) -> Vec<(f64, Stop)> {
    let mut k: Vec<(f64, Stop)> = st
        .events
        .iter()
        .filter(|e| e.kind != EventKind::Release)
        .map(|e| (e.tau * TAU, e.stop))
        .collect();
    k.sort_by(|a, b| a.0.total_cmp(&b.0));
    k
}

/// Smallest engine damping ratio of the closed-form steady state (and so of the describing
/// function). Found by the `numerics` fuzz target: at `xi` of 1e-15 and below one harmonic-balance
/// search of a coarse table did not finish in 100 s, while 1e-10 took 3 ms.
pub const MIN_XI: f64 = 1e-6;

/// Most engine periods of free motion per forcing period that [`steady_state`] scans for contacts
/// (about a second of work). The free motion lasts about `(2/pi) asin(1/sigma)` of the forcing period
/// for `sigma > 1` (all of it below), i.e. that fraction over `Omega` engine periods.
pub const MAX_FREE_PERIODS: f64 = 1e6;

/// Refuses an impacting steady state whose contact scan would exceed [`MAX_FREE_PERIODS`]; the
/// describing function there is the quasi-static limit ([`crate::quasistatic`]).
fn require_affordable(p: &EngineParams) -> Result<()> {
    let free = if p.sigma > 1.0 {
        std::f64::consts::FRAC_2_PI * p.limit().asin()
    } else {
        1.0
    };
    let periods = free / p.omega_ratio;
    if periods > MAX_FREE_PERIODS {
        return Err(Error::invalid(
            "omega-ratio",
            p.omega_ratio,
            format!(
                "the impacting steady state at sigma = {} is computed for omega-ratio >= {:.3e} \
                 ({periods:.2e} engine periods of free motion per forcing period here, limit \
                 {MAX_FREE_PERIODS:e}); its describing function there is the quasi-static limit",
                p.sigma,
                free / MAX_FREE_PERIODS
            ),
        ));
    }
    Ok(())
}

/// Smallest frequency ratio `Omega` at which the steady states are enumerated
/// ([`all_steady_states`], [`impacting_attractors`]). The searches scan the free motion between
/// contacts, about `1/Omega` engine periods per forcing period, so their cost grows as `1/Omega`:
/// about 0.25 s at `1e-3`, 2 s at `1e-4`; below this they are refused rather than left to run.
pub const MIN_ENUMERATION_OMEGA: f64 = 1e-3;

/// Smallest damping ratio `xi` at which every steady state is enumerated ([`all_steady_states`]).
/// With less damping the free motion between contacts hardly decays and
/// the touch-only searches multiply: harmonic balance on every branch of a 16 x 16 table took 1 s at
/// `xi = 0.4`, 2 s at `0.05`, 4 s at `0.01` and 31 s at `2e-308` on a loaded machine (found by the
/// `numerics` fuzz target). The default
/// branch ([`steady_state`]) is answered for any `xi` in (0, 1).
pub const MIN_ENUMERATION_XI: f64 = 0.01;

/// Refuses damping ratios below [`MIN_ENUMERATION_XI`] for the full enumeration, then as
/// [`require_enumerable`].
fn require_fully_enumerable(p: &EngineParams) -> Result<()> {
    if p.xi < MIN_ENUMERATION_XI {
        return Err(Error::invalid(
            "xi",
            p.xi,
            format!(
                "every steady state is enumerated for xi >= {MIN_ENUMERATION_XI} only (below, the \
                 free motion hardly decays and the searches multiply); the default branch is \
                 answered for any xi in (0, 1)"
            ),
        ));
    }
    require_enumerable(p)
}

/// Refuses frequency ratios below [`MIN_ENUMERATION_OMEGA`] (the enumeration would not finish in
/// useful time).
fn require_enumerable(p: &EngineParams) -> Result<()> {
    if p.omega_ratio < MIN_ENUMERATION_OMEGA {
        return Err(Error::invalid(
            "omega-ratio",
            p.omega_ratio,
            format!(
                "every steady state is enumerated for omega-ratio >= {MIN_ENUMERATION_OMEGA} \
                 only (the cost grows as 1/omega-ratio)"
            ),
        ));
    }
    Ok(())
}

/// Every period-one steady state at `p`: linear (if `A <= 1/sigma`), the orbits with a rest, and every
/// touch-only orbit with up to [`MAX_CONTACTS_PER_PERIOD`] contacts per half period (symmetric) or
/// period, with their stability. Mirror images of non-symmetric orbits are listed separately.
/// See the module docs for the method. Cost: about a millisecond.
///
/// # Errors
///
/// Invalid parameters, and `xi` below [`MIN_ENUMERATION_XI`] or `Omega` below
/// [`MIN_ENUMERATION_OMEGA`] (refused for their cost).
pub fn all_steady_states(p: &EngineParams) -> Result<Vec<SteadyState>> {
    require_fully_enumerable(p)?;
    enumerate_steady_states(p)
}

/// [`all_steady_states`] without the damping floor (the last resort of [`steady_state`], which
/// answers for any `xi`).
fn enumerate_steady_states(p: &EngineParams) -> Result<Vec<SteadyState>> {
    p.validate()?;
    require_enumerable(p)?;
    let d = Dyn::new(p);
    let mut out = Vec::new();
    if p.linear_amplitude() <= p.limit() {
        out.push(linear_state(p));
    }
    out.extend(dwell_orbits(p, &d)?);
    for (u, tg) in touch_fixed_points(&d)? {
        if let Some(st) = touch_state(p, &d, u, tg)? {
            push_unique(&mut out, st, p);
        }
    }
    label_branches(&mut out);
    Ok(out)
}

/// Makes branch labels unique: non-attracting orbits get `-unstable` (or `-marginal`), and further
/// duplicates `-2`, `-3`, ... in the order found. An attracting orbit alone of its kind keeps the
/// plain label, which is what [`steady_state`] reports.
fn label_branches(states: &mut [SteadyState]) {
    for s in states.iter_mut() {
        s.branch.attraction = s.stability;
    }
    for i in 0..states.len() {
        let mut k = 1;
        for j in i + 1..states.len() {
            if states[j].branch == states[i].branch {
                k += 1;
                states[j].branch.index = k;
            }
        }
    }
}

fn push_unique(out: &mut Vec<SteadyState>, st: SteadyState, p: &EngineParams) {
    let key = state_key(&st);
    if out.iter().any(|o| keys_equal(&state_key(o), &key)) {
        return;
    }
    let mirror = (!st.symmetric).then(|| {
        let full: Vec<_> = st
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Touch)
            .map(|e| (e.tau * TAU, e.stop, None))
            .collect();
        (full, st.floquet_multiplier)
    });
    out.push(st);
    if let Some((full, mu)) = mirror {
        if full.len() == out.last().map_or(0, |s| s.contacts_per_period) {
            let m = mirror_state(p, &full, mu);
            let mk = state_key(&m);
            if !out.iter().any(|o| keys_equal(&state_key(o), &mk)) {
                out.push(m);
            }
        }
    }
}

/// The roots `u` in the touch range of the single-touch residual of [`single_touch_orbits`] (not yet
/// validated), ascending: the closed form polished by Newton steps.
fn single_touch_roots(d: &Dyn, symmetric: bool) -> Vec<f64> {
    let (lo, hi) = match d.asin_lim {
        Some(asl) => (PI - asl, TAU + asl),
        None => (0.0, TAU),
    };
    let (span, target) = if symmetric {
        (PI, Stop::Lower)
    } else {
        (TAU, Stop::Upper)
    };
    let e = (-d.a * span).exp();
    let (sw, cw) = (d.wd * span).sin_cos();
    let p_sign = if symmetric { -1.0 } else { 1.0 };
    let h = |u: f64| {
        let (s, c) = (u - d.phi2).sin_cos();
        let (pu, dpu) = (d.amp * s, d.amp * c);
        let c1 = d.lim - pu;
        let c2 = (d.a * c1 - dpu) / d.wd;
        p_sign * pu + e * (c1 * cw + c2 * sw) - target.sign() * d.lim
    };
    // h = P sin(theta) + Q cos(theta) + K with theta = u - phi_2 (the same h, expanded)
    let esw = e * sw / d.wd;
    let pp = d.amp * (p_sign - e * cw - esw * d.a);
    let qq = -d.amp * esw;
    let kk = d.lim * (e * cw + esw * d.a - target.sign());
    let r = pp.hypot(qq);
    let mut roots: Vec<f64> = Vec::with_capacity(2);
    if r > 0.0 && kk.abs() <= r {
        let psi = qq.atan2(pp);
        let alpha = (-kk / r).asin();
        for theta in [alpha - psi, PI - alpha - psi] {
            let mut u = lo + (theta + d.phi2 - lo).rem_euclid(TAU);
            // Newton on h itself (h' = P cos(theta) - Q sin(theta)); the closed form is already
            // within a few ulps except next to a double root, where asin loses half the digits.
            for _ in 0..3 {
                let (s, c) = (u - d.phi2).sin_cos();
                let dh = pp * c - qq * s;
                let hu = h(u);
                if hu == 0.0 || dh == 0.0 {
                    break;
                }
                let step = hu / dh;
                // also stops on a non-finite step
                if step.is_nan() || step.abs() >= 1e-6 {
                    break;
                }
                u -= step;
                if step.abs() <= 4.0 * f64::EPSILON * u.abs() {
                    break;
                }
            }
            // a double root (tangency) is one orbit, not two
            if (lo..=hi).contains(&u) && !roots.iter().any(|&v| (v - u).abs() < 1e-12) {
                roots.push(u);
            }
        }
    }
    roots.sort_by(f64::total_cmp);
    roots
}

/// Single-contact touch orbits in closed form: for `symmetric`, the roots `u` of eqs. (A25)-(A26),
/// `delta_free(u + pi; leave the upper stop at u) = -1/sigma`; otherwise the one-sided orbits,
/// `delta_free(u + 2 pi; leave the upper stop at u) = +1/sigma` (with their mirror images).
///
/// With the span fixed, the residual is `h(u) = P sin(u - phi_2) + Q cos(u - phi_2) + K`: the particular
/// solution is pi-antiperiodic and the homogeneous coefficients `c_1, c_2` of eq. (A14) are linear in
/// `sin, cos (u - phi_2)`, while `e^{-a span}`, `cos, sin (w_d span)` are constants. So its (at most two)
/// roots per period are `asin(-K/R)` and its supplement, shifted by the phase of `P + jQ`
/// (`R = |P + jQ|`), each polished by Newton steps on `h` to the last bits. Every root is then
/// validated: arrival velocity into the stop and no rest there (cheap), then event detection (no
/// earlier contact).
fn single_touch_orbits(p: &EngineParams, d: &Dyn, symmetric: bool) -> Result<Vec<SteadyState>> {
    let (span, target) = if symmetric {
        (PI, Stop::Lower)
    } else {
        (TAU, Stop::Upper)
    };
    let mut out = Vec::new();
    for u in single_touch_roots(d, symmetric) {
        let f = d.depart(u, Stop::Upper);
        let t_end = u + span;
        // The cheap necessary conditions first (arrival moving into the stop, no rest there):
        // a root that fails them (typically the one where the free flight has passed through the
        // stop and comes back) costs no event search.
        let vc = d.xv(&f, t_end).1;
        if target.sign() * vc < 0.0 || d.release_after(t_end, target).is_some() {
            continue;
        }
        // valid if nothing is reached before t_end (a contact within 1e-8 is t_end itself)
        let clear = match d.next_contact(&f, Stop::Upper, t_end - 1e-9)? {
            None => true,
            Some((tc, sc, _)) => sc == target && t_end - tc < 1e-8,
        };
        if clear {
            let mu = d.map_derivative(u, Stop::Upper, t_end, vc);
            let half = [(u, Stop::Upper, None)];
            if symmetric {
                out.push(assemble(p, &mirror_full(&half), mu * mu, Some(mu), true));
            } else {
                out.push(assemble(p, &half, mu, None, false));
                out.push(mirror_state(p, &half, mu));
            }
        }
    }
    Ok(out)
}

/// The steady state the engine settles on, for describing-function work (fast path).
///
/// Tie-break when several attract: the paper's rule first. In order:
/// 1. `A <= 1/sigma`: the linear response (eq. (A9)); it always attracts. Above resonance an impacting
///    response may attract as well (the jump band); only [`all_steady_states`] shows it.
/// 2. `sigma > 1`: the orbit with a rest, if the event chain from the release `tau_2` closes
///    (symmetric dwell, eqs. (A16)-(A25), possibly with extra touches; else one-sided with a rest). It
///    is superstable.
/// 3. The attracting symmetric touch orbit (eqs. (A25)-(A26)); of several, the smallest multiplier.
/// 4. The attracting one-sided single-touch orbit (upper stop first; its mirror image has the same
///    describing function).
/// 5. Otherwise the full search of [`all_steady_states`], preferring dwell, touch, multi-impact,
///    one-sided (upper first), asymmetric, then the smallest multiplier.
///
/// If no period-one steady state attracts (thin windows next to grazing, e.g. `xi = 0.4`,
/// `Omega = 0.9`, `1 < sigma A < 1 + 5e-5`, where the response has a longer period), the paper's branch
/// (else the first found) is returned with its `stability` saying it does not attract. Returns
/// [`Error::NoConvergence`] only if no period-one steady state is found at all. Never returns an
/// orbit that does not exist.
pub fn steady_state(p: &EngineParams) -> Result<SteadyState> {
    p.validate()?;
    if p.linear_amplitude() <= p.limit() {
        return Ok(linear_state(p));
    }
    require_affordable(p)?;
    let d = Dyn::new(p);
    if let Some(st) = dwell_orbits(p, &d)?.into_iter().next() {
        return Ok(st);
    }
    if let Some(st) = pick_attracting(single_touch_orbits(p, &d, true)?) {
        return Ok(st);
    }
    if let Some(st) = pick_attracting(single_touch_orbits(p, &d, false)?) {
        return Ok(st);
    }
    let all = enumerate_steady_states(p)?;
    if let Some(st) = pick_attracting(all.clone()) {
        return Ok(st);
    }
    // No period-one steady state attracts: return the paper's branch (or the first found), marked
    // as not attracting, rather than nothing.
    let fallback = all
        .iter()
        .find(|s| s.paper_branch)
        .or_else(|| all.first())
        .cloned();
    fallback.ok_or_else(|| Error::NoConvergence {
        solver: "actuator steady state",
        detail: format!(
            "no period-one steady state found at xi = {}, omega-ratio = {}, sigma = {}",
            p.xi, p.omega_ratio, p.sigma
        ),
    })
}

/// The attracting dwell and single-touch steady states (symmetric and one-sided) at `p`, by the
/// cheap searches [`steady_state`] tries first (microseconds, against about 0.3 ms for
/// [`all_steady_states`]). Below grazing (`sigma A < 1`) these are the impacting responses that can
/// coexist with the linear one (the jump band); multi-impact and asymmetric ones are not looked
/// for.
///
/// # Errors
///
/// Invalid parameters.
pub fn impacting_attractors(p: &EngineParams) -> Result<Vec<SteadyState>> {
    p.validate()?;
    require_enumerable(p)?;
    let d = Dyn::new(p);
    let mut out = dwell_orbits(p, &d)?;
    out.extend(single_touch_orbits(p, &d, true)?);
    out.extend(single_touch_orbits(p, &d, false)?);
    out.retain(SteadyState::attracting);
    Ok(out)
}

/// Chooses the attracting state by the tie-break order of [`steady_state`].
pub fn pick_attracting(states: Vec<SteadyState>) -> Option<SteadyState> {
    let rank = |s: &SteadyState| match s.mode {
        SteadyKind::Linear => 0,
        SteadyKind::Dwell => 1,
        SteadyKind::Touch => 2,
        SteadyKind::MultiImpact => 3,
        SteadyKind::OneSided => 4,
        SteadyKind::Asymmetric => 5,
    };
    states
        .into_iter()
        .filter(SteadyState::attracting)
        .min_by(|a, b| {
            rank(a).cmp(&rank(b)).then(
                a.floquet_multiplier
                    .abs()
                    .total_cmp(&b.floquet_multiplier.abs()),
            )
        })
}

/// Event-exact integration in closed form: leave `stop` at rest at time `tau_start` and follow the
/// engine for `periods` forcing periods. Returns every switching time (unwrapped `tau`, not reduced
/// modulo 1). This is the event-to-event map of the module docs iterated; it is used to check
/// periodicity and attraction, and to follow transients. Errors on chattering (more than
/// 48 contacts in a period).
pub fn integrate_from_stop(
    p: &EngineParams,
    stop: Stop,
    tau_start: f64,
    periods: f64,
) -> Result<Vec<Event>> {
    p.validate()?;
    crate::error::require_finite("tau-start", tau_start)?;
    require_positive("periods", periods)?;
    let d = Dyn::new(p);
    let t_end = (tau_start + periods) * TAU;
    let (mut t, mut side) = (tau_start * TAU, stop);
    let mut out = Vec::new();
    let max = MAX_CHAIN * (periods.ceil() as usize + 1);
    while out.len() < max {
        let f = d.depart(t, side);
        let Some((tc, sc, _)) = d.next_contact(&f, side, t_end)? else {
            return Ok(out);
        };
        match d.release_after(tc, sc) {
            Some(r) => {
                out.push(Event {
                    tau: tc / TAU,
                    stop: sc,
                    kind: EventKind::Arrive,
                });
                if r > t_end {
                    return Ok(out);
                }
                out.push(Event {
                    tau: r / TAU,
                    stop: sc,
                    kind: EventKind::Release,
                });
                t = r;
            }
            None => {
                out.push(Event {
                    tau: tc / TAU,
                    stop: sc,
                    kind: EventKind::Touch,
                });
                t = tc;
            }
        }
        side = sc;
    }
    Err(Error::NoConvergence {
        solver: "impact chain",
        detail: format!("more than {MAX_CHAIN} contacts per period (chattering)"),
    })
}

/// One panel of the paper's figure 4: `delta(tau)` over one period with its switching times.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WaveformPanel {
    /// Parameters of the panel.
    pub params: EngineParams,
    /// Kind of steady state shown (the default, attracting one).
    pub mode: SteadyKind,
    /// Branch label.
    pub branch: BranchLabel,
    /// `(tau, delta)` samples at `tau = k/n`.
    pub samples: Vec<(f64, f64)>,
    /// Switching times.
    pub events: Vec<Event>,
    /// The paper's `tau_1..tau_4` where they apply.
    pub paper_times: Option<[f64; 4]>,
}

/// Waveform of the default steady state at `p`, sampled at `n` points (figure 4 style).
pub fn waveform(p: &EngineParams, n: usize) -> Result<WaveformPanel> {
    let st = steady_state(p)?;
    Ok(waveform_of(&st, n))
}

/// Waveform of a given steady state, sampled at `n` points.
pub fn waveform_of(st: &SteadyState, n: usize) -> WaveformPanel {
    WaveformPanel {
        params: st.params,
        mode: st.mode,
        branch: st.branch,
        samples: st.sample(n.max(2)),
        events: st.events.clone(),
        paper_times: st.paper_times(),
    }
}

/// The three panels of figure 4: `(xi, Omega, sigma)` = (0.4, 1.2, 2) dwell, (0.2, 0.6, 1) and
/// (0.2, 1.0, 0.5), the cusped (touching) response; `n` samples each.
pub fn figure4(n: usize) -> Result<Vec<WaveformPanel>> {
    [(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)]
        .iter()
        .map(|&(xi, om, sg)| waveform(&EngineParams::new(xi, om, sg)?, n))
        .collect()
}

/// Edges, in `sigma`, of the parameter bands where the paper's rule is incomplete, at one
/// `(xi, Omega)`, found by [`all_steady_states`] and bisection (relative resolution about 1e-6 of
/// `1/A`). `None` when the band is not found (narrower than `1e-9/A`, or absent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandEdges {
    /// Damping ratio.
    pub xi: f64,
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// `1/A`: grazing, where the linear response reaches the stops.
    pub sigma_grazing: f64,
    /// Jump band `(sigma_lo, sigma_hi)`, below `1/A`: the linear response and an impacting one both
    /// attract.
    pub coexistence: Option<(f64, f64)>,
    /// Above `1/A`: a symmetric impacting orbit exists, none attracts, a non-symmetric one does.
    pub symmetry_breaking: Option<(f64, f64)>,
    /// Above `1/A`: no period-one steady state attracts (the response has a longer period).
    pub no_period_one_attractor: Option<(f64, f64)>,
}

#[derive(Clone, Copy)]
struct Flags {
    coexist: bool,
    breaking: bool,
    none: bool,
}

fn flags(p: &EngineParams) -> Result<Flags> {
    let all = all_steady_states(p)?;
    let att = |f: &dyn Fn(&SteadyState) -> bool| all.iter().any(|s| s.attracting() && f(s));
    let lin = att(&|s| s.mode == SteadyKind::Linear);
    let imp = att(&|s| s.mode != SteadyKind::Linear);
    let sym_exists = all
        .iter()
        .any(|s| s.symmetric && s.mode != SteadyKind::Linear);
    Ok(Flags {
        coexist: lin && imp,
        breaking: sym_exists && !att(&|s| s.symmetric) && att(&|s| !s.symmetric),
        none: !all.iter().any(SteadyState::attracting),
    })
}

/// See [`BandEdges`]. About 0.1 s per call.
pub fn band_edges(xi: f64, omega_ratio: f64) -> Result<BandEdges> {
    let base = EngineParams::new(xi, omega_ratio, 1.0)?;
    let s0 = 1.0 / base.linear_amplitude();
    let at = |rel: f64| EngineParams::new(xi, omega_ratio, s0 * rel);
    // geometric grid of relative distances from grazing, on both sides
    let deltas: Vec<f64> = (0..48).map(|k| 1e-9 * 1.6f64.powi(k)).collect();
    let below: Vec<Flags> = deltas
        .iter()
        .filter(|d| **d < 0.9)
        .map(|d| flags(&at(1.0 - d)?))
        .collect::<Result<_>>()?;
    let above: Vec<Flags> = deltas
        .iter()
        .map(|d| flags(&at(1.0 + d)?))
        .collect::<Result<_>>()?;
    // refine an edge between grid deltas d_in (flag true) and d_out (false) by bisection in log d
    let refine = |d_in: f64, d_out: f64, side: f64, pick: fn(&Flags) -> bool| -> Result<f64> {
        let (mut a, mut b) = (d_in.ln(), d_out.ln());
        for _ in 0..20 {
            let m = 0.5 * (a + b);
            if pick(&flags(&at(1.0 + side * m.exp())?)?) {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(1.0 + side * a.exp())
    };
    let band = |fl: &[Flags], side: f64, pick: fn(&Flags) -> bool| -> Result<Option<(f64, f64)>> {
        let Some(first) = fl.iter().position(pick) else {
            return Ok(None);
        };
        let last = fl.iter().rposition(pick).unwrap_or(first);
        let near = if first == 0 {
            1.0 + side * deltas[0]
        } else {
            refine(deltas[first], deltas[first - 1], side, pick)?
        };
        let far = if last + 1 >= fl.len() {
            1.0 + side * deltas[last]
        } else {
            refine(deltas[last], deltas[last + 1], side, pick)?
        };
        let (lo, hi) = if side < 0.0 { (far, near) } else { (near, far) };
        Ok(Some((s0 * lo, s0 * hi)))
    };
    Ok(BandEdges {
        xi,
        omega_ratio,
        sigma_grazing: s0,
        coexistence: band(&below, -1.0, |f| f.coexist)?,
        symmetry_breaking: band(&above, 1.0, |f| f.breaking)?,
        no_period_one_attractor: band(&above, 1.0, |f| f.none)?,
    })
}

/// [`band_edges`] for each `Omega` in `omegas` (parallel), for plotting the bands in `(Omega, sigma)`.
pub fn band_table(xi: f64, omegas: &[f64]) -> Result<Vec<BandEdges>> {
    use rayon::prelude::*;
    omegas.par_iter().map(|&o| band_edges(xi, o)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form single-touch roots against the slow oracle: a dense scan of the residual
    /// written directly as the free flight (`xv`), with Brent on every sign change. The closed form
    /// replaced a 24-cell scan; this checks it finds every root a 1500-cell scan finds, and only roots.
    #[test]
    fn single_touch_roots_match_a_dense_scan() {
        let mut checked = 0;
        for &xi in &[0.1, 0.4, 0.7, 0.95] {
            for i in 0..16 {
                let om = 0.15 + 2.85 * i as f64 / 15.0;
                for j in 0..16 {
                    let sg = 0.3 + 4.7 * j as f64 / 15.0;
                    let p = EngineParams::new(xi, om, sg).unwrap();
                    let d = Dyn::new(&p);
                    let (lo, hi) = match d.asin_lim {
                        Some(asl) => (PI - asl, TAU + asl),
                        None => (0.0, TAU),
                    };
                    for symmetric in [true, false] {
                        let (span, target) = if symmetric {
                            (PI, Stop::Lower)
                        } else {
                            (TAU, Stop::Upper)
                        };
                        let h = |u: f64| {
                            d.xv(&d.depart(u, Stop::Upper), u + span).0 - target.sign() * d.lim
                        };
                        let fast = single_touch_roots(&d, symmetric);
                        for &u in &fast {
                            assert!((lo..=hi).contains(&u));
                            assert!(h(u).abs() < 1e-12, "residual {:e} at {u}", h(u));
                        }
                        let n = 1500;
                        let grid = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
                        for k in 0..n {
                            let (ua, ub) = (grid(k), grid(k + 1));
                            let (ha, hb) = (h(ua), h(ub));
                            if ha.signum() != hb.signum() && hb != 0.0 {
                                let u = brent(h, ua, ub, ha, hb, PHASE_TOL).unwrap();
                                assert!(
                                    fast.iter().any(|&v| (v - u).abs() < 1e-7),
                                    "xi {xi} om {om} sg {sg} sym {symmetric}: root {u} missing \
                                     from {fast:?}"
                                );
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} roots checked");
    }

    #[test]
    fn dx_from_start_matches_direct() {
        let p = EngineParams::new(0.4, 1.2, 2.0).unwrap();
        let d = Dyn::new(&p);
        let f = d.depart(1.0, Stop::Upper);
        for s in [1e-4, 1e-3, 0.1, 1.0] {
            let direct = d.xv(&f, 1.0 + s).0 - d.lim;
            let f0 = d.rest_accel(1.0, Stop::Upper);
            assert!((direct - d.dx_from_start(&f, f0, 1.0 + s)).abs() < 1e-13);
        }
    }
}
