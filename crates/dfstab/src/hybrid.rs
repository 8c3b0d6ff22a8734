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
    OdeSystem, Tolerances,
};
use serde::{Deserialize, Serialize};

mod forced;
mod steady;

pub use forced::{
    Harmonic, IntegratedOrbit, OrbitEvent, ResponseKind, SinusoidalEngine, SteadyStateSettings,
};
pub(crate) use forced::{GL_W, GL_X};
pub use steady::engine_steady_state;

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
    /// The components the integrator's error norm averages over ([`OdeSystem::norm_len`]).
    #[inline]
    fn norm_len(&self) -> usize {
        N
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
                tolerances: Tolerances::new(1e-12, 1e-14),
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

    #[inline(always)]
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

    #[inline]
    fn norm_len(&self) -> usize {
        self.sys.norm_len()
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
