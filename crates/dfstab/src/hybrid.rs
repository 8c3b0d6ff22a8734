//! Event-driven integration of systems containing the control engine with hard stops.
//!
//! # The model
//!
//! The control engine obeys eq. (3) of the paper, `beta'' + 2 xi wn beta' + wn^2 beta = wn^2 beta_c`,
//! subject to the constraints of eq. (4): `|beta| <= beta_l`, and `beta' = 0` on a stop. In words
//! (Appendix A, eqs. (A1)-(A3)):
//!
//! - **Free**: inside the stops eq. (3) holds.
//! - **Arrival** at a stop (`beta` reaches `+-beta_l`): the velocity is set to zero (an inelastic
//!   impact, no buffer). If the drive `wn^2 (beta_c - beta_l)` then pushes outward (for the upper
//!   stop; `beta_c + beta_l < 0` for the lower one) the engine **dwells** on the stop
//!   ([`EventKind::Arrive`]); otherwise it leaves at once ([`EventKind::Touch`]).
//! - **Dwell**: `beta` stays at the stop, `beta' = 0`, while the rest of the state keeps integrating;
//!   the engine is **released** when the drive changes sign ([`EventKind::Release`], the event
//!   function `beta_c - beta_l` falling through zero).
//!
//! A system is described by [`EngineSystem`]: which state components are `beta` and `beta'`, the
//! engine parameters, the command `beta_c(t, y)` and the derivatives of all other components. The
//! [`HybridDriver`] supplies the engine's derivatives according to the [`Mode`], integrates with
//! [`Dop853`], locates the events on the dense output ([`crate::ode::locate_first_event`]) and
//! applies the resets. Every accepted step (cut at events) is shown to an observer as a [`Piece`]
//! with its interpolant, so callers can sample, take Poincaré sections or quadratures, or stop.
//! Two users are in view: the engine alone, forced by `beta_c = beta0 sin(w t)` ([`SinusoidalEngine`],
//! the oracle of the closed-form steady state of Appendix A), and the closed loop
//! `(y', theta, theta', beta, beta')` with `beta_c = a0 (theta_p - theta) - a1 theta'` and
//! `gamma = sin(beta)`.
//!
//! [`engine_steady_state`] finds the settled periodic response of the forced engine in the paper's
//! nondimensional form (eqs. (A4)-(A8)) by Newton's method on the period map, and returns its Fourier
//! description; see its documentation.
//!
//! # Numerical hazards
//!
//! - **Zero at a reset.** After an impact or a release the state sits exactly on the stop, so the
//!   impact event function `beta - beta_l` is exactly zero at the start of the next step. The event
//!   locator does not count such a start and takes the sign just after it from the dense output (see
//!   [`crate::ode`]). Because that sign is usually inward but can be outward when the drive is zero and
//!   turning outward, the driver checks every free step that starts on a stop: if the engine would
//!   move outward, it is an arrival with zero speed at the step's start, and the engine dwells.
//! - **Grazing.** An orbit that just reaches a stop with almost zero speed gives an event function
//!   with a double root; the locator's dip search finds such touches between samples. Whether a
//!   tangency within rounding counts as a touch is immaterial for the response (the speed is ~0).
//! - **Zeno behaviour.** Many events at one instant are reported as an error rather than looping.
//! - **Collapsed maps.** After a dwell the state is reset to the stop with zero speed at a release time
//!   that, for the open-loop engine, depends only on the forcing: the period map is locally constant
//!   and its Jacobian (monodromy matrix) vanishes. After a touch the map has rank one.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (3)-(4) and Appendix A.

// Exact comparisons with the stop angle are intended: resets put `beta` exactly on the stop, and a
// state exactly on the stop is treated as resting there.
#![allow(clippy::float_cmp)]

use crate::error::{require_positive, Error, Result};
use crate::labels::{EventKind, Stop};
use crate::ode::{
    locate_first_event, DenseStep, Direction, Dop853, EventSettings, OdeSettings, OdeStats,
    OdeSystem,
};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A system containing the control engine of eqs. (3)-(4).
///
/// The driver computes the derivatives of `y[BETA]` and `y[BETA_DOT]` itself (eq. (3) when free, zero
/// on a stop); [`EngineSystem::other_rhs`] supplies all other components.
pub trait EngineSystem<const N: usize> {
    /// Index of the engine angle `beta` in the state.
    const BETA: usize;
    /// Index of the engine rate `beta'` in the state.
    const BETA_DOT: usize;
    /// Natural frequency `wn` of the engine (rad per time unit), > 0.
    fn wn(&self) -> f64;
    /// Damping ratio `xi` of the engine, >= 0.
    fn xi(&self) -> f64;
    /// Stop angle `beta_l` (> 0): the engine is confined to `|beta| <= beta_l`.
    fn beta_limit(&self) -> f64;
    /// The engine command `beta_c(t, y)`.
    fn beta_command(&self, t: f64, y: &[f64; N]) -> f64;
    /// Writes the derivatives of every component other than `BETA` and `BETA_DOT` into `dy` (those two
    /// entries are overwritten by the driver). `y[BETA]` is exactly `+-beta_l` during a dwell.
    fn other_rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
    /// [`EngineSystem::other_rhs`] and then [`EngineSystem::beta_command`] at the same point, as
    /// the driver needs them while the engine is free. A system that can compute both in one pass
    /// (the general loop: `beta_c = -C x` beside `A x`) overrides it; the results must be those of
    /// the two calls.
    #[inline]
    fn other_rhs_and_command(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) -> f64 {
        self.other_rhs(t, y, dy);
        self.beta_command(t, y)
    }
}

/// Which regime the engine is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Mode {
    /// Between the stops, eq. (3) holds.
    Free,
    /// Resting on the upper stop `beta = +beta_l`.
    OnUpperStop,
    /// Resting on the lower stop `beta = -beta_l`.
    OnLowerStop,
}

/// A recorded event: its time, kind and the state after the reset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HybridEvent<const N: usize> {
    /// Time of the event.
    pub t: f64,
    /// What happened: a touch, an arrival with a rest (the drive pushing outward: the engine
    /// dwells), or the release at the end of a dwell.
    pub kind: EventKind,
    /// Which stop.
    pub stop: Stop,
    /// `|beta'|` just before a touch or an arrival (0 for a release).
    pub speed: f64,
    /// State just after the event (velocity reset, `beta` exactly on the stop).
    pub state: [f64; N],
}

/// Settings of the hybrid driver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HybridSettings {
    /// Integrator settings.
    pub ode: OdeSettings,
    /// Event search settings.
    pub events: EventSettings,
    /// Largest number of events over the life of a driver (a guard against chattering).
    pub max_events: usize,
}

impl Default for HybridSettings {
    fn default() -> Self {
        Self {
            ode: OdeSettings {
                rtol: 1e-12,
                atol: 1e-14,
                ..OdeSettings::default()
            },
            events: EventSettings::default(),
            max_events: 1_000_000,
        }
    }
}

/// One accepted step, or the part of it before an event, as shown to an observer.
#[derive(Debug, Clone, Copy)]
pub struct Piece<'a, const N: usize> {
    /// Start of the piece.
    pub t0: f64,
    /// End of the piece (the event time if the step was cut).
    pub t1: f64,
    /// The engine mode during the piece.
    pub mode: Mode,
    /// The step's interpolant (valid on `[t0, t1]`; during a dwell `beta` and `beta'` are constant).
    pub step: &'a DenseStep<N>,
}

/// What an observer wants after seeing a piece.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// Keep integrating.
    Continue,
    /// Stop after this piece.
    Stop,
}

/// Why [`HybridDriver::run`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RunEnd {
    /// Reached `t_end`.
    ReachedEnd,
    /// The observer asked to stop.
    StoppedByObserver,
}

/// Work and event counters of a driver.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Counts {
    /// Integrator counters.
    pub ode: OdeStats,
    /// Impacts (arrivals followed by a dwell).
    pub impacts: usize,
    /// Touches (arrivals followed by immediate departure).
    pub touches: usize,
    /// Releases from a dwell.
    pub releases: usize,
}

/// The right-hand side in a given mode.
struct ModeRhs<'a, S> {
    sys: &'a S,
    mode: Mode,
}

impl<S: EngineSystem<N>, const N: usize> OdeSystem<N> for ModeRhs<'_, S> {
    #[inline]
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N] {
        let mut dy = [0.0; N];
        self.rhs_into(t, y, &mut dy);
        dy
    }

    #[inline]
    fn rhs_into(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        *dy = [0.0; N];
        match self.mode {
            Mode::Free => {
                let bc = self.sys.other_rhs_and_command(t, y, dy);
                let wn = self.sys.wn();
                dy[S::BETA] = y[S::BETA_DOT];
                dy[S::BETA_DOT] =
                    wn * wn * (bc - y[S::BETA]) - 2.0 * self.sys.xi() * wn * y[S::BETA_DOT];
            }
            Mode::OnUpperStop | Mode::OnLowerStop => {
                self.sys.other_rhs(t, y, dy);
                dy[S::BETA] = 0.0;
                dy[S::BETA_DOT] = 0.0;
            }
        }
    }
}

/// Event-driven integrator of an [`EngineSystem`] (see the module docs).
///
/// ```
/// use dfstab::hybrid::{Control, HybridDriver, HybridSettings, SinusoidalEngine};
/// use dfstab::labels::EventKind;
/// // The engine forced open loop: wn = 10 rad/s, xi = 0.3, stops at 0.2 rad, command 0.5 sin(8 t).
/// let engine = SinusoidalEngine { wn: 10.0, xi: 0.3, beta_limit: 0.2, beta0: 0.5, omega: 8.0 };
/// let mut driver = HybridDriver::new(&engine, 0.0, [0.0, 0.0], HybridSettings::default())?;
/// let mut peak: f64 = 0.0;
/// driver.run(5.0, |piece| {
///     peak = peak.max(piece.step.eval(0.5 * (piece.t0 + piece.t1))[0].abs());
///     Control::Continue
/// })?;
/// assert!(peak <= 0.2);
/// assert!(driver.events().iter().any(|e| e.kind == EventKind::Release));
/// # Ok::<(), dfstab::Error>(())
/// ```
pub struct HybridDriver<'s, S, const N: usize> {
    sys: &'s S,
    ode: Dop853<N>,
    mode: Mode,
    settings: HybridSettings,
    events: Vec<HybridEvent<N>>,
    counts: Counts,
    events_total: usize,
}

impl<'s, S: EngineSystem<N>, const N: usize> HybridDriver<'s, S, N> {
    /// A driver at `(t0, y0)`. Checks the engine parameters and `|y0[BETA]| <= beta_l`; a start exactly
    /// on a stop is settled like an arrival (moving outward: the speed is reset and recorded as an
    /// impact or touch at `t0`; at rest: dwell if the drive pushes outward, else free).
    pub fn new(sys: &'s S, t0: f64, y0: [f64; N], settings: HybridSettings) -> Result<Self> {
        require_positive("wn", sys.wn())?;
        let xi = sys.xi();
        if !(xi.is_finite() && xi >= 0.0) {
            return Err(Error::invalid("xi", xi, "must be a finite number >= 0"));
        }
        require_positive("beta_limit", sys.beta_limit())?;
        if S::BETA >= N || S::BETA_DOT >= N || S::BETA == S::BETA_DOT {
            return Err(Error::invalid(
                "BETA/BETA_DOT",
                S::BETA as f64,
                format!("state indices must be distinct and < {N}"),
            ));
        }
        if settings.max_events == 0 {
            return Err(Error::invalid("max_events", 0.0, "must be >= 1"));
        }
        let rhs = ModeRhs {
            sys,
            mode: Mode::Free,
        };
        let ode = Dop853::new(&rhs, t0, y0, settings.ode)?;
        let mut d = Self {
            sys,
            ode,
            mode: Mode::Free,
            settings,
            events: Vec::new(),
            counts: Counts::default(),
            events_total: 0,
        };
        d.reset(t0, y0)?;
        Ok(d)
    }

    /// Restarts at `(t, y)` (same checks and settling as [`HybridDriver::new`]); clears the event list
    /// and the counters (so the `max_steps` and `max_events` budgets start again); keeps the
    /// step-size proposal.
    pub fn reset(&mut self, t: f64, y: [f64; N]) -> Result<()> {
        let bl = self.sys.beta_limit();
        let b = y[S::BETA];
        if !(b.is_finite() && b.abs() <= bl) {
            return Err(Error::invalid(
                "beta (initial state)",
                b,
                format!("must satisfy |beta| <= beta_limit = {bl}"),
            ));
        }
        self.events.clear();
        self.counts = Counts::default();
        self.events_total = 0;
        self.ode.reset_stats();
        let mut y = y;
        let v = y[S::BETA_DOT];
        self.mode = Mode::Free;
        if b == bl && v >= 0.0 || b == -bl && v <= 0.0 {
            let stop = if b == bl { Stop::Upper } else { Stop::Lower };
            if v != 0.0 {
                self.arrive(t, &mut y, stop, v.abs());
            } else {
                self.mode = self.settle_mode(t, &y, stop);
            }
        }
        self.ode.restart(&self.rhs(), t, y)?;
        Ok(())
    }

    fn rhs(&self) -> ModeRhs<'s, S> {
        ModeRhs {
            sys: self.sys,
            mode: self.mode,
        }
    }

    /// Drive sign at rest on `stop`: dwell if outward.
    fn settle_mode(&self, t: f64, y: &[f64; N], stop: Stop) -> Mode {
        let bl = self.sys.beta_limit();
        let bc = self.sys.beta_command(t, y);
        match stop {
            Stop::Upper if bc - bl > 0.0 => Mode::OnUpperStop,
            Stop::Lower if bc + bl < 0.0 => Mode::OnLowerStop,
            _ => Mode::Free,
        }
    }

    /// Arrival at `stop` at time `t`: reset and decide dwell or touch; records the event.
    fn arrive(&mut self, t: f64, y: &mut [f64; N], stop: Stop, speed: f64) {
        let bl = self.sys.beta_limit();
        y[S::BETA] = match stop {
            Stop::Upper => bl,
            Stop::Lower => -bl,
        };
        y[S::BETA_DOT] = 0.0;
        self.mode = self.settle_mode(t, y, stop);
        let kind = if self.mode == Mode::Free {
            self.counts.touches += 1;
            EventKind::Touch
        } else {
            self.counts.impacts += 1;
            EventKind::Arrive
        };
        self.events.push(HybridEvent {
            t,
            kind,
            stop,
            speed,
            state: *y,
        });
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.ode.t()
    }

    /// Current state.
    pub fn state(&self) -> [f64; N] {
        *self.ode.y()
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Events recorded since construction or the last [`HybridDriver::reset`], in time order.
    pub fn events(&self) -> &[HybridEvent<N>] {
        &self.events
    }

    /// Counters since construction or the last reset.
    pub fn counts(&self) -> Counts {
        Counts {
            ode: self.ode.stats(),
            ..self.counts
        }
    }

    /// Sets the integrator's next step-size proposal (0 = automatic).
    pub fn set_step_proposal(&mut self, h: f64) {
        self.ode.set_step_proposal(h);
    }

    /// Integrates to `t_end` (exactly), applying the stop logic, and shows every piece to `observer`,
    /// which may stop the run. Returns why it stopped. Errors from the integrator (step size, step
    /// budget), too many events or chattering are returned as errors.
    pub fn run<O>(&mut self, t_end: f64, mut observer: O) -> Result<RunEnd>
    where
        O: FnMut(&Piece<N>) -> Control,
    {
        let bl = self.sys.beta_limit();
        let ev_settings = self.settings.events;
        let mut same_time_events = 0usize;
        let mut last_event_t = f64::NEG_INFINITY;
        // One interpolant, refilled by every step (no copy of a returned one).
        let mut step = DenseStep::zeroed();
        while self.ode.t() < t_end {
            let rhs = self.rhs();
            self.ode.step_into(&rhs, t_end, &mut step)?;
            let st = &step;
            let sys = self.sys;
            // (time, new state, stop, kind of event) if the step is cut.
            let mut cut: Option<(f64, [f64; N], Stop, Cut)> = None;
            match self.mode {
                Mode::Free => {
                    let b0 = st.y0[S::BETA];
                    let on_stop = if b0 == bl {
                        Some(Stop::Upper)
                    } else if b0 == -bl {
                        Some(Stop::Lower)
                    } else {
                        None
                    };
                    if let Some(stop) = on_stop {
                        if leaves_outward::<S, N>(st, stop, bl, ev_settings.samples) {
                            cut = Some((st.t0, st.y0, stop, Cut::OutwardFromRest));
                        }
                    }
                    if cut.is_none() {
                        // A rigorous bound of beta over the step's interpolant excludes most steps
                        // from the event search; only stops within reach are searched.
                        let (lo, hi) = st.component_range(S::BETA);
                        let margin = 4.0 * f64::EPSILON * bl;
                        let stops: &[(Stop, Direction)] =
                            match (hi >= bl - margin, lo <= -bl + margin) {
                                (true, true) => &[
                                    (Stop::Upper, Direction::Rising),
                                    (Stop::Lower, Direction::Falling),
                                ],
                                (true, false) => &[(Stop::Upper, Direction::Rising)],
                                (false, true) => &[(Stop::Lower, Direction::Falling)],
                                (false, false) => &[],
                            };
                        let dirs: [Direction; 2] = [
                            stops.first().map_or(Direction::Either, |s| s.1),
                            stops.get(1).map_or(Direction::Either, |s| s.1),
                        ];
                        let hit = if stops.is_empty() {
                            None
                        } else {
                            locate_first_event(
                                st,
                                &dirs[..stops.len()],
                                |i, _t, y: &[f64; N]| match stops[i].0 {
                                    Stop::Upper => y[S::BETA] - bl,
                                    Stop::Lower => y[S::BETA] + bl,
                                },
                                &ev_settings,
                            )
                        };
                        if let Some(h) = hit {
                            let stop = stops[h.index].0;
                            cut = Some((h.t, st.eval(h.t), stop, Cut::Arrival));
                        }
                    }
                }
                Mode::OnUpperStop | Mode::OnLowerStop => {
                    let (dir, stop, sign) = if self.mode == Mode::OnUpperStop {
                        (Direction::Falling, Stop::Upper, -1.0)
                    } else {
                        (Direction::Rising, Stop::Lower, 1.0)
                    };
                    let hit = locate_first_event(
                        st,
                        &[dir],
                        |_, t, y: &[f64; N]| sys.beta_command(t, y) + sign * bl,
                        &ev_settings,
                    );
                    if let Some(h) = hit {
                        cut = Some((h.t, st.eval(h.t), stop, Cut::Release));
                    }
                }
            }
            let mode_before = self.mode;
            let t1 = cut.map_or(st.t1, |c| c.0);
            // Show the piece before the event.
            let control = if t1 > st.t0 {
                observer(&Piece {
                    t0: st.t0,
                    t1,
                    mode: mode_before,
                    step: st,
                })
            } else {
                Control::Continue
            };
            if let Some((te, mut y, stop, what)) = cut {
                self.events_total += 1;
                if self.events_total > self.settings.max_events {
                    return Err(Error::NoConvergence {
                        solver: "hybrid driver",
                        detail: format!(
                            "more than max_events = {} events by t = {te}",
                            self.settings.max_events
                        ),
                    });
                }
                if te - last_event_t <= 8.0 * f64::EPSILON * te.abs().max(1.0) {
                    same_time_events += 1;
                    if same_time_events > 16 {
                        return Err(Error::Numerical {
                            what: "hybrid driver",
                            detail: format!("chattering: more than 16 events at t = {te}"),
                        });
                    }
                } else {
                    same_time_events = 0;
                }
                last_event_t = te;
                if what == Cut::Arrival {
                    let speed = y[S::BETA_DOT].abs();
                    self.arrive(te, &mut y, stop, speed);
                } else if what == Cut::OutwardFromRest {
                    // At rest on the stop with the engine moving outward just after: the drive
                    // pushes outward (it was zero at the start and turned), so the engine dwells.
                    self.mode = match stop {
                        Stop::Upper => Mode::OnUpperStop,
                        Stop::Lower => Mode::OnLowerStop,
                    };
                    self.counts.impacts += 1;
                    self.events.push(HybridEvent {
                        t: te,
                        kind: EventKind::Arrive,
                        stop,
                        speed: 0.0,
                        state: y,
                    });
                } else {
                    y[S::BETA] = match stop {
                        Stop::Upper => bl,
                        Stop::Lower => -bl,
                    };
                    y[S::BETA_DOT] = 0.0;
                    self.mode = Mode::Free;
                    self.counts.releases += 1;
                    self.events.push(HybridEvent {
                        t: te,
                        kind: EventKind::Release,
                        stop,
                        speed: 0.0,
                        state: y,
                    });
                }
                let rhs = self.rhs();
                self.ode.restart(&rhs, te, y)?;
            }
            if control == Control::Stop {
                return Ok(RunEnd::StoppedByObserver);
            }
        }
        Ok(RunEnd::ReachedEnd)
    }
}

/// Why a step was cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Cut {
    /// The engine reached a stop.
    Arrival,
    /// The engine rests on a stop and would move outward at once.
    OutwardFromRest,
    /// The drive turned inward during a dwell.
    Release,
}

/// Whether a free step that starts at rest on `stop` moves outward (beyond the stop) first.
fn leaves_outward<S: EngineSystem<N>, const N: usize>(
    st: &DenseStep<N>,
    stop: Stop,
    bl: f64,
    samples: usize,
) -> bool {
    let h = st.h();
    let m = samples.max(1);
    let probes =
        std::iter::once(h * (2.0f64).powi(-20)).chain((1..=m).map(|j| h * j as f64 / m as f64));
    for dt in probes {
        let b = if dt >= h {
            st.y1[S::BETA]
        } else {
            st.eval_component(st.t0 + dt, S::BETA)
        };
        let excess = match stop {
            Stop::Upper => b - bl,
            Stop::Lower => -bl - b,
        };
        if excess != 0.0 {
            return excess > 0.0;
        }
    }
    false
}

// ---------------------------------------------------------------------------------------------------
// The engine forced open loop.

/// The engine alone, forced open loop by `beta_c = beta0 sin(omega t)` (eqs. (3), (4), (7)).
///
/// State `[beta, beta']`. With `wn = 2 pi / Omega`, `beta0 = 1`, `omega = 2 pi` and
/// `beta_limit = 1 / sigma` it is the nondimensional system (A6)-(A8) in `tau`, with `delta` in place
/// of `beta`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SinusoidalEngine {
    /// Natural frequency (rad per time unit).
    pub wn: f64,
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle.
    pub beta_limit: f64,
    /// Command amplitude.
    pub beta0: f64,
    /// Command frequency (rad per time unit).
    pub omega: f64,
}

impl EngineSystem<2> for SinusoidalEngine {
    const BETA: usize = 0;
    const BETA_DOT: usize = 1;
    fn wn(&self) -> f64 {
        self.wn
    }
    fn xi(&self) -> f64 {
        self.xi
    }
    fn beta_limit(&self) -> f64 {
        self.beta_limit
    }
    #[inline]
    fn beta_command(&self, t: f64, _y: &[f64; 2]) -> f64 {
        self.beta0 * (self.omega * t).sin()
    }
    fn other_rhs(&self, _t: f64, _y: &[f64; 2], _dy: &mut [f64; 2]) {}
}

/// One harmonic `amplitude * sin(2 pi order tau + phase)` of a periodic signal of period 1 in `tau`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Harmonic {
    /// Harmonic number (1 = fundamental).
    pub order: usize,
    /// Amplitude (>= 0).
    pub amplitude: f64,
    /// Phase in radians, in `(-pi, pi]`, with the convention `amplitude * sin(2 pi order tau + phase)`.
    pub phase: f64,
}

/// How the settled response meets the stops.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ResponseKind {
    /// The stops are never reached (the linear mode of eq. (A9)).
    NonImpacting,
    /// The stops are reached but the engine leaves at once (cusped response).
    Touching,
    /// The engine dwells on a stop at least once per period.
    Dwelling,
}

/// An event of the settled response, with its phase in the period.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OrbitEvent {
    /// Phase `tau` in `[0, 1)`.
    pub tau: f64,
    /// What happened.
    pub kind: EventKind,
    /// Which stop.
    pub stop: Stop,
    /// `|beta'|` just before a touch or an arrival (0 for a release), nondimensional.
    pub speed: f64,
}

/// Settings of [`engine_steady_state`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SteadyStateSettings {
    /// Driver settings (tolerances apply in the nondimensional units; `h_max` is capped at `1/16`,
    /// which keeps the 8-point Gauss–Legendre quadrature of the 9th harmonic exact to rounding).
    pub hybrid: HybridSettings,
    /// Required cycle-to-cycle change of the state at `tau = 0` (max of `|d delta|` and
    /// `|d delta'| / (2 pi)`).
    pub periodic_tol: f64,
    /// Plain periods integrated (at `transient_rtol`) before the search starts.
    pub warmup_periods: usize,
    /// Relative tolerance of the transient periods; the search switches to `hybrid.ode.rtol` once the
    /// cycle-to-cycle change falls below 1e-7. Set it equal to `hybrid.ode.rtol` to integrate every
    /// period at the tight tolerance.
    pub transient_rtol: f64,
    /// Largest number of periods integrated in all (transient, Newton, Jacobians, verification).
    pub max_periods: usize,
}

impl Default for SteadyStateSettings {
    fn default() -> Self {
        let mut hybrid = HybridSettings::default();
        hybrid.ode.h_max = 1.0 / 16.0;
        Self {
            hybrid,
            periodic_tol: 1e-12,
            warmup_periods: 0,
            transient_rtol: 1e-9,
            max_periods: 600,
        }
    }
}

/// The settled periodic response of the forced engine, found by integration (see
/// [`engine_steady_state`]). Phases are in the period `tau` in `[0, 1)` of the forcing `sin(2 pi tau)`.
#[derive(Debug, Clone, Serialize)]
pub struct IntegratedOrbit {
    /// Damping ratio `xi`.
    pub xi: f64,
    /// Frequency ratio `Omega = w / wn`.
    pub omega_ratio: f64,
    /// Amplitude ratio `sigma = beta0 / beta_l`.
    pub sigma: f64,
    /// Stop angle `beta_l` in radians (enters only `gamma`).
    pub beta_limit_rad: f64,
    /// State `[delta, d delta / d tau]` at `tau = 0` on the orbit.
    pub start: [f64; 2],
    /// How the response meets the stops.
    pub kind: ResponseKind,
    /// Events in one period, in phase order.
    pub events: Vec<OrbitEvent>,
    /// Mean of `delta` over the period.
    pub delta_mean: f64,
    /// Fundamental of `delta`.
    pub delta_fundamental: Harmonic,
    /// Mean of `gamma = sin(beta_l sigma delta)` (non-zero for an asymmetric orbit).
    pub gamma_mean: f64,
    /// Fundamental of `gamma`.
    pub gamma_fundamental: Harmonic,
    /// Harmonics 2 to 9 of `gamma`, in order.
    pub gamma_harmonics: Vec<Harmonic>,
    /// Cycle-to-cycle change of the state at `tau = 0` on the returned orbit (see
    /// [`SteadyStateSettings::periodic_tol`]).
    pub periodicity_residual: f64,
    /// Spectral radius of the monodromy matrix used last by the search, when there is one that
    /// describes this orbit: exact for a non-impacting orbit, `0` after a dwell, else from finite
    /// differences at (or, reused, near) the orbit. `< 1` for an attracting orbit; `None` when the
    /// search converged by plain periods without computing one.
    pub monodromy_radius: Option<f64>,
    /// Periods integrated in all.
    pub periods: usize,
    /// Accepted integration steps in all.
    pub steps: usize,
    #[serde(skip)]
    pieces: Vec<(f64, f64, DenseStep<2>)>,
}

impl IntegratedOrbit {
    /// `delta(tau)` on the orbit (any `tau`; the orbit has period 1).
    pub fn delta_at(&self, tau: f64) -> f64 {
        let x = tau.rem_euclid(1.0);
        let i = self.pieces.partition_point(|p| p.1 < x);
        let i = i.min(self.pieces.len().saturating_sub(1));
        match self.pieces.get(i) {
            Some((_, _, st)) => st.eval_component(x, 0),
            None => self.start[0],
        }
    }

    /// `gamma(tau) = sin(beta_l sigma delta(tau))` on the orbit.
    pub fn gamma_at(&self, tau: f64) -> f64 {
        (self.beta_limit_rad * self.sigma * self.delta_at(tau)).sin()
    }

    /// `(tau, delta(tau))` at `n` equally spaced phases `tau = k / n`, `k = 0..n`.
    pub fn sample_delta(&self, n: usize) -> Vec<(f64, f64)> {
        (0..n)
            .map(|k| {
                let tau = k as f64 / n as f64;
                (tau, self.delta_at(tau))
            })
            .collect()
    }

    /// The largest of the harmonics 2 to 9 of `gamma`.
    pub fn largest_gamma_harmonic(&self) -> Option<Harmonic> {
        self.gamma_harmonics
            .iter()
            .copied()
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
    }
}

/// 8-point Gauss–Legendre nodes on `[-1, 1]` (positive half) and weights.
#[allow(clippy::excessive_precision)]
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329_0,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
#[allow(clippy::excessive_precision)]
const GL_W: [f64; 4] = [
    0.362_683_783_378_362_0,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Number of harmonics accumulated (0..=9).
const NH: usize = 10;

/// Running Fourier integrals of `delta` and `gamma`: `int x cos(2 pi k tau)`, `int x sin(2 pi k tau)`.
struct Fourier {
    dc: [f64; NH],
    ds: [f64; NH],
    gc: [f64; NH],
    gs: [f64; NH],
    gain: f64,
}

impl Fourier {
    fn new(gain: f64) -> Self {
        Self {
            dc: [0.0; NH],
            ds: [0.0; NH],
            gc: [0.0; NH],
            gs: [0.0; NH],
            gain,
        }
    }

    fn add_node(&mut self, tau: f64, w: f64, delta: f64) {
        let gamma = (self.gain * delta).sin();
        let (s1, c1) = (2.0 * PI * tau).sin_cos();
        let (mut s, mut c) = (0.0, 1.0);
        for k in 0..NH {
            self.dc[k] += w * delta * c;
            self.ds[k] += w * delta * s;
            self.gc[k] += w * gamma * c;
            self.gs[k] += w * gamma * s;
            let cn = c * c1 - s * s1;
            s = s * c1 + c * s1;
            c = cn;
        }
    }

    /// Gauss–Legendre over a free piece.
    fn add_flow(&mut self, a: f64, b: f64, st: &DenseStep<2>) {
        let m = 0.5 * (a + b);
        let r = 0.5 * (b - a);
        for q in 0..4 {
            for sgn in [-1.0, 1.0] {
                let tau = m + sgn * r * GL_X[q];
                let delta = st.eval_component(tau, 0);
                self.add_node(tau, r * GL_W[q], delta);
            }
        }
    }

    /// Exact integrals over a dwell piece (constant `delta`).
    fn add_const(&mut self, a: f64, b: f64, delta: f64) {
        let gamma = (self.gain * delta).sin();
        self.dc[0] += delta * (b - a);
        self.gc[0] += gamma * (b - a);
        for k in 1..NH {
            let wk = 2.0 * PI * k as f64;
            let (sa, ca) = (wk * a).sin_cos();
            let (sb, cb) = (wk * b).sin_cos();
            let ic = (sb - sa) / wk;
            let is = (ca - cb) / wk;
            self.dc[k] += delta * ic;
            self.ds[k] += delta * is;
            self.gc[k] += gamma * ic;
            self.gs[k] += gamma * is;
        }
    }
}

fn harmonic(order: usize, c: f64, s: f64) -> Harmonic {
    // x = 2 s sin + 2 c cos = amp sin(. + phase).
    let (b, a) = (2.0 * s, 2.0 * c);
    Harmonic {
        order,
        amplitude: a.hypot(b),
        phase: a.atan2(b),
    }
}

/// Integrates one period `tau` in `[0, 1]` from `s` at `tau = 0`; returns the end state and mode.
fn period<O>(
    driver: &mut HybridDriver<'_, SinusoidalEngine, 2>,
    s: [f64; 2],
    h0: f64,
    steps: &mut usize,
    observer: O,
) -> Result<([f64; 2], Mode, Mode)>
where
    O: FnMut(&Piece<2>) -> Control,
{
    driver.set_step_proposal(h0);
    driver.reset(0.0, s)?;
    let mode0 = driver.mode();
    driver.run(1.0, observer)?;
    *steps += driver.counts().ode.accepted;
    Ok((driver.state(), mode0, driver.mode()))
}

fn scaled_norm(d: [f64; 2]) -> f64 {
    d[0].abs().max(d[1].abs() / (2.0 * PI))
}

fn clamp_start(s: [f64; 2], lim: f64) -> [f64; 2] {
    [s[0].clamp(-lim, lim), s[1]]
}

/// Loose-map residual below which the search switches to the tight tolerances.
const SWITCH_TOL: f64 = 1e-7;
/// Contraction per period below which plain periods are used instead of Newton steps.
const PLAIN_RATIO: f64 = 0.05;

/// State of the fixed-point search of [`engine_steady_state`].
struct Search {
    loose: bool,
    jac: Option<[[f64; 2]; 2]>,
    /// `jac` is the exact matrix of the free engine (valid only for non-impacting periods).
    jac_linear: bool,
    last_norm: f64,
    newton_last: bool,
    plain_until: usize,
    next_plain_block: usize,
}

impl Search {
    fn new(loose: bool) -> Self {
        Self {
            loose,
            jac: None,
            jac_linear: false,
            last_norm: f64::INFINITY,
            newton_last: false,
            plain_until: 0,
            next_plain_block: 40,
        }
    }
}

/// Newton step `s - (J - I)^-1 r` for `P(s) = s`, or `None` if singular, implausibly long or
/// beyond the stops.
fn newton_step(j: [[f64; 2]; 2], s: [f64; 2], r: [f64; 2], lim: f64) -> Option<[f64; 2]> {
    let a = [[j[0][0] - 1.0, j[0][1]], [j[1][0], j[1][1] - 1.0]];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if !(det.is_finite() && det.abs() > 1e-12) {
        return None;
    }
    let ds0 = -(a[1][1] * r[0] - a[0][1] * r[1]) / det;
    let ds1 = -(-a[1][0] * r[0] + a[0][0] * r[1]) / det;
    let big = 4.0 * lim.max(1.0);
    if !(ds0.is_finite() && ds1.is_finite() && ds0.abs() <= big && ds1.abs() <= 2.0 * PI * big) {
        return None;
    }
    let next = [s[0] + ds0, s[1] + ds1];
    // A step beyond the stops is not trusted (near grazing the map is not smooth).
    if next[0].abs() > lim {
        return None;
    }
    Some(next)
}

/// The settled periodic response of the open-loop engine, by integration (the oracle for the
/// closed-form steady state of Appendix A).
///
/// Nondimensional form, eqs. (A4)-(A8): `tau = w t / (2 pi)`, `Omega = w / wn` (`omega_ratio`),
/// `sigma = beta0 / beta_l`, `delta = beta / beta0`, so that `delta'' + 2 xi (2 pi / Omega) delta' +
/// (2 pi / Omega)^2 delta = (2 pi / Omega)^2 sin(2 pi tau)` with `|delta| <= 1 / sigma` and the stop
/// logic of eq. (4). `start = [delta, d delta / d tau]` at `tau = 0`.
///
/// # Method
///
/// The period map `P` (state at `tau = 0` to state at `tau = 1`; the mode at `tau = 0` is always
/// free, since `sin 0 = 0` lies strictly between the stops) is integrated with [`HybridDriver`].
/// Each period starts afresh at `tau = 0` with a fixed first step, so `P` is a deterministic
/// function of the state. The fixed point `P(s) = s` is found as follows:
///
/// 1. Transient periods use the looser `transient_rtol` (default 1e-9, about 2.4 times fewer steps);
///    once the cycle-to-cycle change is below 1e-7 (or a dwell has occurred) the search switches to
///    the tight tolerances of `hybrid.ode` for the rest.
/// 2. A period containing a dwell collapses the map to a point (the engine leaves the stop from
///    rest at a release time set by the forcing alone), so its Jacobian vanishes and a plain period
///    is the Newton step. After a touch the map has rank one.
/// 3. If the linear orbit fits inside the stops (`sigma A < 1`, eq. (A10)), a period that never
///    reaches a stop is affine in the state, with the exact monodromy matrix `exp(A)` of the free
///    engine (eq. (A6)): one Newton step lands on the linear fixed point, and the search goes
///    straight to the tight tolerances.
/// 4. When the plain contraction per period is below 0.05 (measured from successive residuals, or
///    from the spectral radius of the Jacobian) plain periods are used: they beat a chord iteration.
/// 5. Otherwise Newton's method uses the 2x2 monodromy matrix from one-sided finite differences (two
///    extra periods; perturbations point inward at a stop), reused while the residual falls by at
///    least a factor 5 per iteration and recomputed otherwise. A singular or implausibly long
///    Newton step, or one that lands beyond the stops, falls back to a plain period; a Newton step
///    that increases the residual is followed by four plain periods and a fresh Jacobian.
/// 6. Converged means a tight period with cycle-to-cycle change at most `periodic_tol` and the same
///    mode at both ends. If it was reached by a Newton step and the monodromy matrix has spectral
///    radius >= 1 (a saddle, which plain integration would leave), it is rejected and the search
///    restarts from the first transient state with 40 plain periods before Newton is allowed again.
///    As a safeguard against accelerated steps that cycle (near grazing the map has a square-root
///    singularity), after 40 periods without convergence, and every 80 after that, a block of 20
///    plain periods is inserted.
///
/// The converged period itself is the returned orbit: its events, its Fourier coefficients
/// (8-point Gauss–Legendre on every free piece of every accepted step, exact to rounding for the
/// dense-output polynomial times harmonics up to the 9th with `h_max <= 1/16`, and exact integrals
/// over dwells) and its pieces, used by [`IntegratedOrbit::delta_at`]. The accuracy is that of the
/// integration (`rtol` 1e-12 by default): amplitudes and phases agree with eqs. (A9)-(A11) to about
/// 1e-12 in the linear mode.
///
/// # Several steady states
///
/// For some parameters more than one periodic response attracts: a non-impacting and an impacting
/// one above resonance for `sigma A` slightly below and above 1, and asymmetric one-sided orbits
/// near grazing (see the reading notes). This function returns the attracting orbit that the
/// (Newton-accelerated) iteration from `start` reaches; another `start` may give another orbit.
/// Use [`IntegratedOrbit::kind`], `gamma_mean` and the events to tell them apart.
///
/// # Example
///
/// ```
/// use dfstab::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};
/// // Figure 4(a) of the paper: xi = 0.4, Omega = 1.2, sigma = 2 (a 45-degree stop).
/// let orbit = engine_steady_state(
///     0.4, 1.2, 2.0, std::f64::consts::FRAC_PI_4, [0.0, 0.0], &SteadyStateSettings::default(),
/// )?;
/// assert_eq!(orbit.kind, ResponseKind::Dwelling);
/// assert!(orbit.periodicity_residual <= 1e-12);
/// // Released where sin(2 pi tau) falls through 1/sigma, at tau = 5/12.
/// assert!((orbit.events[1].tau - 5.0 / 12.0).abs() < 1e-12);
/// let g1 = orbit.gamma_fundamental; // amplitude and phase of gamma = sin(beta)
/// assert!(g1.amplitude > 0.0 && g1.phase < 0.0); // the engine lags
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Parameters outside their ranges (`xi`, `omega_ratio`, `sigma` finite and `> 0`; `beta_limit_rad`
/// in `(0, pi/2]`; `start` finite with `|delta| <= 1/sigma`) are [`Error::InvalidParameter`] naming
/// the parameter. No convergence within `max_periods` is [`Error::NoConvergence`].
pub fn engine_steady_state(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_rad: f64,
    start: [f64; 2],
    settings: &SteadyStateSettings,
) -> Result<IntegratedOrbit> {
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    require_positive("sigma", sigma)?;
    if !(beta_limit_rad.is_finite() && beta_limit_rad > 0.0 && beta_limit_rad <= PI / 2.0) {
        return Err(Error::invalid(
            "beta_limit_rad",
            beta_limit_rad,
            "must be in (0, pi/2]",
        ));
    }
    let lim = 1.0 / sigma;
    for (i, v) in start.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("start[{i}]"),
                *v,
                "must be a finite number",
            ));
        }
    }
    if start[0].abs() > lim {
        return Err(Error::invalid(
            "start[0]",
            start[0],
            format!("must satisfy |delta| <= 1/sigma = {lim}"),
        ));
    }
    if !(settings.periodic_tol.is_finite() && settings.periodic_tol > 0.0) {
        return Err(Error::invalid(
            "periodic_tol",
            settings.periodic_tol,
            "must be a finite number > 0",
        ));
    }
    let sys = SinusoidalEngine {
        wn: 2.0 * PI / omega_ratio,
        xi,
        beta_limit: lim,
        beta0: 1.0,
        omega: 2.0 * PI,
    };
    let linear_amplitude = 1.0
        / (4.0 * xi * xi * omega_ratio * omega_ratio + (1.0 - omega_ratio * omega_ratio).powi(2))
            .sqrt();
    let mut tight = settings.hybrid;
    // Keeps the 8-point Gauss–Legendre quadrature of the 9th harmonic exact to rounding.
    tight.ode.h_max = tight.ode.h_max.min(1.0 / 16.0);
    let mut loose = tight;
    loose.ode.rtol = settings.transient_rtol.max(tight.ode.rtol);
    loose.ode.atol = tight.ode.atol * (loose.ode.rtol / tight.ode.rtol);
    let use_loose = loose.ode.rtol > tight.ode.rtol;
    let mut driver = HybridDriver::new(&sys, 0.0, start, tight)?;
    let mut driver_loose = HybridDriver::new(&sys, 0.0, start, loose)?;
    let h0 = (1.0f64 / 64.0).min(settings.hybrid.ode.h_max);
    let mut steps = 0usize;
    let mut periods = 0usize;
    let budget = settings.max_periods.max(2);
    let no_obs = |_: &Piece<2>| Control::Continue;

    let mut s = start;
    for _ in 0..settings.warmup_periods {
        s = period(&mut driver_loose, s, h0, &mut steps, no_obs)?.0;
        periods += 1;
    }
    let first_transient = s;
    // Pieces of the latest tight period: the converged one is the returned orbit.
    let mut pieces: Vec<(f64, f64, DenseStep<2>, Mode)> = Vec::with_capacity(64);
    let mut state = Search::new(use_loose);
    let mut converged: Option<(f64, Option<f64>)> = None;
    while periods < budget {
        pieces.clear();
        let d = if state.loose {
            &mut driver_loose
        } else {
            &mut driver
        };
        let record = !state.loose;
        let (p, m0, m1) = period(d, s, h0, &mut steps, |piece: &Piece<2>| {
            if record {
                pieces.push((piece.t0, piece.t1, *piece.step, piece.mode));
            }
            Control::Continue
        })?;
        periods += 1;
        let dwelt = d.events().iter().any(|e| e.kind == EventKind::Arrive);
        let free_period = d.events().is_empty();
        let r = [p[0] - s[0], p[1] - s[1]];
        let nr = scaled_norm(r);
        if !state.loose && nr <= settings.periodic_tol && m0 == m1 {
            // The exact linear matrix describes the orbit only if it is non-impacting too.
            let radius = if dwelt {
                Some(0.0)
            } else if state.jac_linear && !free_period {
                None
            } else {
                state.jac.map(spectral_radius)
            };
            if state.newton_last && radius.is_some_and(|rho| rho >= 1.0) && periods < budget {
                // Newton's method found a saddle: start again from the transient with plain periods.
                s = first_transient;
                state = Search::new(use_loose);
                state.plain_until = periods + 40;
                state.next_plain_block = periods + 120;
                continue;
            }
            converged = Some((nr, radius));
            break;
        }
        let stalled = nr < 1e-5 && nr > 0.5 * state.last_norm;
        if state.loose && (nr <= SWITCH_TOL || dwelt || stalled) {
            // Close to the loose map's fixed point (or no longer approaching it at the loose
            // tolerance's resolution): continue with the tight map.
            state.loose = false;
            state.last_norm = f64::INFINITY;
        }
        let q = nr / state.last_norm;
        state.last_norm = nr;
        if state.newton_last && q > 1.0 {
            // The last Newton step made things worse (a change of impact structure, or a map that
            // is not smooth here): a few plain periods, then a fresh Jacobian.
            state.plain_until = state.plain_until.max(periods + 4);
            state.jac = None;
        }
        state.newton_last = false;
        if periods >= state.next_plain_block {
            // Safeguard against accelerated steps that cycle (e.g. near grazing, where the map has a
            // square-root singularity): a block of plain periods, the physical dynamics.
            state.plain_until = periods + 20;
            state.next_plain_block = periods + 80;
            state.jac = None;
        }
        if free_period && periods >= state.plain_until && sigma * linear_amplitude < 1.0 {
            // The period never reached a stop: the map is affine there, with the exact monodromy
            // matrix exp(A) of eq. (A6). One Newton step lands on the linear fixed point, which is
            // a valid orbit because it fits inside the stops (sigma A < 1, eq. (A10)).
            let j = linear_monodromy(xi, 2.0 * PI / omega_ratio);
            state.jac = Some(j);
            state.jac_linear = true;
            if let Some(next) = newton_step(j, s, r, lim) {
                s = next;
                state.newton_last = true;
                if state.loose {
                    state.loose = false;
                    state.last_norm = f64::INFINITY;
                }
            } else {
                s = p;
            }
            continue;
        }
        // A dwell collapses the map to a point (Jacobian zero), and a fast plain contraction needs no
        // Newton step: take a plain period.
        if dwelt || periods < state.plain_until || (q < PLAIN_RATIO && state.jac.is_none()) {
            s = p;
            continue;
        }
        if state.jac.is_none() || state.jac_linear || q > 0.2 {
            if periods + 2 > budget {
                break;
            }
            let d = if state.loose {
                &mut driver_loose
            } else {
                &mut driver
            };
            let j = fd_jacobian(d, s, p, lim, h0, &mut steps)?;
            periods += 2;
            state.jac = Some(j);
            state.jac_linear = false;
            if spectral_radius(j) < PLAIN_RATIO {
                // Plain periods converge faster than a chord iteration.
                s = p;
                continue;
            }
        }
        let j = state.jac.unwrap_or([[0.0; 2]; 2]);
        s = match newton_step(j, s, r, lim) {
            Some(next) => {
                state.newton_last = true;
                next
            }
            None => p,
        };
    }
    let Some((residual, radius)) = converged else {
        return Err(Error::NoConvergence {
            solver: "engine_steady_state (Newton on the period map)",
            detail: format!(
                "no period-1 response within max_periods = {budget} (the response may be \
                 subharmonic or chaotic at light damping, or the budget too small) \
                 (xi = {xi}, Omega = {omega_ratio}, sigma = {sigma}); last state {s:?}"
            ),
        });
    };

    // The converged period: Fourier coefficients from its pieces; its events are the driver's.
    let mut fourier = Fourier::new(beta_limit_rad * sigma);
    for (t0, t1, st, mode) in &pieces {
        match mode {
            Mode::Free => fourier.add_flow(*t0, *t1, st),
            Mode::OnUpperStop | Mode::OnLowerStop => fourier.add_const(*t0, *t1, st.y0[0]),
        }
    }
    let pieces: Vec<(f64, f64, DenseStep<2>)> =
        pieces.into_iter().map(|(a, b, st, _)| (a, b, st)).collect();
    let events: Vec<OrbitEvent> = driver
        .events()
        .iter()
        .map(|e| OrbitEvent {
            tau: e.t.rem_euclid(1.0),
            kind: e.kind,
            stop: e.stop,
            speed: e.speed,
        })
        .collect();
    let kind = if events.iter().any(|e| e.kind == EventKind::Arrive) {
        ResponseKind::Dwelling
    } else if events.is_empty() {
        ResponseKind::NonImpacting
    } else {
        ResponseKind::Touching
    };
    let gamma_harmonics = (2..NH)
        .map(|k| harmonic(k, fourier.gc[k], fourier.gs[k]))
        .collect();
    Ok(IntegratedOrbit {
        xi,
        omega_ratio,
        sigma,
        beta_limit_rad,
        start: s,
        kind,
        events,
        delta_mean: fourier.dc[0],
        delta_fundamental: harmonic(1, fourier.dc[1], fourier.ds[1]),
        gamma_mean: fourier.gc[0],
        gamma_fundamental: harmonic(1, fourier.gc[1], fourier.gs[1]),
        gamma_harmonics,
        periodicity_residual: residual,
        monodromy_radius: radius,
        periods,
        steps,
        pieces,
    })
}

/// One-sided finite-difference monodromy matrix at `s` (with `p = P(s)`), perturbing inward at a stop.
fn fd_jacobian(
    driver: &mut HybridDriver<'_, SinusoidalEngine, 2>,
    s: [f64; 2],
    p: [f64; 2],
    lim: f64,
    h0: f64,
    steps: &mut usize,
) -> Result<[[f64; 2]; 2]> {
    let mut j = [[0.0; 2]; 2];
    let scales = [lim.max(1e-3), 2.0 * PI * lim.max(1e-3)];
    for col in 0..2 {
        let mut e = 1e-7 * scales[col];
        let mut q = s;
        if col == 0 && s[0] + e > lim {
            e = -e;
        }
        if col == 1 && s[0] >= lim {
            e = -e.abs();
        }
        if col == 1 && s[0] <= -lim {
            e = e.abs();
        }
        q[col] += e;
        let q = clamp_start(q, lim);
        let e_eff = q[col] - s[col];
        if e_eff == 0.0 {
            continue;
        }
        let (pq, _, _) = period(driver, q, h0, steps, |_: &Piece<2>| Control::Continue)?;
        j[0][col] = (pq[0] - p[0]) / e_eff;
        j[1][col] = (pq[1] - p[1]) / e_eff;
    }
    Ok(j)
}

/// Exact monodromy matrix `exp(A)` over one period of the free engine `delta'' + 2 xi k delta' +
/// k^2 delta = forcing` (`k = 2 pi / Omega`), with `A = [[0, 1], [-k^2, -2 xi k]]`.
fn linear_monodromy(xi: f64, k: f64) -> [[f64; 2]; 2] {
    // A = mu I + B with mu = -xi k and B^2 = d I, d = (xi^2 - 1) k^2.
    let mu = -xi * k;
    let d = (xi * xi - 1.0) * k * k;
    let (c, sn) = if d < 0.0 {
        let w = (-d).sqrt();
        (w.cos(), w.sin() / w)
    } else if d > 0.0 {
        let w = d.sqrt();
        (w.cosh(), w.sinh() / w)
    } else {
        (1.0, 1.0)
    };
    let e = mu.exp();
    let b = [[xi * k, 1.0], [-k * k, -xi * k]];
    [
        [e * (c + sn * b[0][0]), e * sn * b[0][1]],
        [e * sn * b[1][0], e * (c + sn * b[1][1])],
    ]
}

fn spectral_radius(j: [[f64; 2]; 2]) -> f64 {
    let tr = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        let r = disc.sqrt();
        (0.5 * tr + r).abs().max((0.5 * tr - r).abs())
    } else {
        det.abs().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_8_is_exact_to_degree_15() {
        // int_0^1 x^k dx = 1/(k+1).
        for k in 0..16 {
            let mut acc = 0.0;
            for q in 0..4 {
                for sgn in [-1.0, 1.0] {
                    let x = 0.5 + 0.5 * sgn * GL_X[q];
                    acc += 0.5 * GL_W[q] * x.powi(k);
                }
            }
            let exact = 1.0 / (k as f64 + 1.0);
            assert!((acc - exact).abs() < 2e-16, "degree {k}: {acc} vs {exact}");
        }
    }

    #[test]
    fn dwell_integrals_match_quadrature_of_a_constant() {
        let mut a = Fourier::new(0.7);
        let mut b = Fourier::new(0.7);
        a.add_const(0.13, 0.41, 0.8);
        // Quadrature on many small pieces of the same constant.
        let n = 200;
        for i in 0..n {
            let t0 = 0.13 + 0.28 * i as f64 / n as f64;
            let t1 = 0.13 + 0.28 * (i + 1) as f64 / n as f64;
            let m = 0.5 * (t0 + t1);
            let r = 0.5 * (t1 - t0);
            for q in 0..4 {
                for sgn in [-1.0, 1.0] {
                    b.add_node(m + sgn * r * GL_X[q], r * GL_W[q], 0.8);
                }
            }
        }
        for k in 0..NH {
            assert!((a.dc[k] - b.dc[k]).abs() < 1e-14, "k {k}");
            assert!((a.ds[k] - b.ds[k]).abs() < 1e-14, "k {k}");
            assert!((a.gs[k] - b.gs[k]).abs() < 1e-14, "k {k}");
        }
    }

    #[test]
    fn linear_monodromy_matches_finite_differences_of_the_map() {
        for &(xi, om) in &[(0.2, 0.6), (0.7, 2.0), (1.0, 1.0), (1.5, 0.8)] {
            let k = 2.0 * PI / om;
            let j = linear_monodromy(xi, k);
            // Far-away stops: the engine is linear.
            let sys = SinusoidalEngine {
                wn: k,
                xi,
                beta_limit: 1e6,
                beta0: 1.0,
                omega: 2.0 * PI,
            };
            let mut d =
                HybridDriver::new(&sys, 0.0, [0.0, 0.0], HybridSettings::default()).unwrap();
            let mut steps = 0;
            let p0 = period(&mut d, [0.0, 0.0], 0.01, &mut steps, |_| Control::Continue)
                .unwrap()
                .0;
            for col in 0..2 {
                let mut s = [0.0, 0.0];
                s[col] = 1.0;
                let p = period(&mut d, s, 0.01, &mut steps, |_| Control::Continue)
                    .unwrap()
                    .0;
                for row in 0..2 {
                    let fd = p[row] - p0[row];
                    assert!(
                        (fd - j[row][col]).abs() < 1e-9 * (1.0 + j[row][col].abs()),
                        "xi {xi} om {om} ({row},{col}): {fd} vs {}",
                        j[row][col]
                    );
                }
            }
        }
    }

    #[test]
    fn spectral_radius_of_known_matrices() {
        assert!((spectral_radius([[0.5, 0.0], [0.0, -0.8]]) - 0.8).abs() < 1e-15);
        // Rotation scaled by 0.3: complex pair of modulus 0.3.
        let (s, c) = 0.7f64.sin_cos();
        let r = spectral_radius([[0.3 * c, -0.3 * s], [0.3 * s, 0.3 * c]]);
        assert!((r - 0.3).abs() < 1e-15);
    }
}
