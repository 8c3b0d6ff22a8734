//! The paper's analog computer as it was before the general time domain took it over: the
//! 5-state closed loop `(y', theta, theta', beta, beta')` of eqs. (1)-(6) on the engine driver,
//! with its own outcome rules (Poincaré section `theta' = 0` falling), written for this loop
//! only. Kept as the test oracle of [`dfstab::time::sim`] (`tests/time_paper.rs`): the general
//! loop of `Loop::lester` must give the same motions and outcomes.

#![allow(dead_code, clippy::all)]
// Exact comparisons with the stop angle are intended: resets put `beta` exactly on the stop.
#![allow(clippy::float_cmp)]

use dfstab::error::{require_positive, Error, Result};
use dfstab::hybrid::{Control, EngineSystem, HybridDriver, HybridSettings, Mode, Piece};
use dfstab::ode::{brent_root, DenseStep, OdeSettings};
use dfstab::vehicle::Vehicle;
use num_complex::Complex64;
use std::f64::consts::PI;
use std::ops::ControlFlow;

/// Fewest whole cycles in the window for a limit cycle or for a fundamental to be measured.
pub const MIN_CYCLES: usize = 4;

/// The closed loop as an [`EngineSystem`]: state `[y', theta, theta', beta, beta']`, eqs. (1)-(6),
/// with a constant programmed attitude and a constant added pitch acceleration (one segment of a
/// run).
#[derive(Debug, Clone, PartialEq)]
pub struct LoopSystem {
    /// The eight coefficients of eqs. (1)-(2), in [`Vehicle::values`] order.
    pub coef: [f64; 8],
    /// Engine damping ratio `xi` (eq. 3).
    pub xi: f64,
    /// Engine natural frequency `wn`, rad/s (eq. 3).
    pub wn: f64,
    /// Stop angle `beta_l`, rad (eq. 4).
    pub beta_limit: f64,
    /// Attitude gain `a0` (eq. 6).
    pub a0: f64,
    /// Rate gain `a1`, s (eq. 6).
    pub a1: f64,
    /// Programmed attitude `theta_p`, rad.
    pub theta_p: f64,
    /// Added pitch acceleration (external moment / inertia), rad/s^2.
    pub moment: f64,
}

impl LoopSystem {
    /// The command `beta_c = a0 (theta_p - theta) - a1 theta'` (eqs. 5-6).
    #[inline]
    pub fn command(&self, y: &[f64; 5]) -> f64 {
        self.a0 * (self.theta_p - y[1]) - self.a1 * y[2]
    }
}

impl EngineSystem<5> for LoopSystem {
    const BETA: usize = 3;
    const BETA_DOT: usize = 4;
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
    fn beta_command(&self, _t: f64, y: &[f64; 5]) -> f64 {
        self.command(y)
    }
    #[inline]
    fn other_rhs(&self, _t: f64, y: &[f64; 5], dy: &mut [f64; 5]) {
        let c = &self.coef;
        let gamma = y[3].sin();
        dy[0] = c[0] * y[0] + c[1] * y[1] + c[2] * y[2] - c[3] * gamma;
        dy[1] = y[2];
        dy[2] = c[4] * y[0] - c[5] * y[1] + c[6] * y[2] + c[7] * gamma + self.moment;
    }
}

/// Initial state of the loop, in engineering units.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct InitialState {
    /// Normal velocity `y'`, in/s.
    pub y_dot: f64,
    /// Attitude `theta`, degrees.
    pub theta_deg: f64,
    /// Pitch rate `theta'`, deg/s.
    pub theta_dot_deg_s: f64,
    /// Engine angle `beta`, degrees (`|beta| <= beta_l`).
    pub beta_deg: f64,
    /// Engine rate `beta'`, deg/s.
    pub beta_dot_deg_s: f64,
}

impl InitialState {
    /// The state vector `[y', theta, theta', beta, beta']` in in/s and radians.
    pub fn to_state(&self) -> [f64; 5] {
        [
            self.y_dot,
            self.theta_deg.to_radians(),
            self.theta_dot_deg_s.to_radians(),
            self.beta_deg.to_radians(),
            self.beta_dot_deg_s.to_radians(),
        ]
    }

    /// Multiplies every component by `k` (a disturbance of the same shape, scaled).
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            y_dot: k * self.y_dot,
            theta_deg: k * self.theta_deg,
            theta_dot_deg_s: k * self.theta_dot_deg_s,
            beta_deg: k * self.beta_deg,
            beta_dot_deg_s: k * self.beta_dot_deg_s,
        }
    }
}

/// An external disturbance starting at `t = 0`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub enum Disturbance {
    /// None (the initial state is the only excitation).
    #[default]
    None,
    /// Programmed attitude `theta_p = deg` for all `t >= 0` (eq. 5's reference input).
    AttitudeStep {
        /// Step size, degrees.
        deg: f64,
    },
    /// Programmed attitude `theta_p = deg` for `0 <= t < seconds`, then 0.
    AttitudePulse {
        /// Pulse height, degrees.
        deg: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
    /// External pitching moment: `rad_s2` added to `theta''` in eq. (2) for `0 <= t < seconds`.
    MomentPulse {
        /// Added angular acceleration, rad/s^2.
        rad_s2: f64,
        /// Pulse length, s (> 0).
        seconds: f64,
    },
}

impl Disturbance {
    /// The same disturbance with its size (degrees or rad/s^2) multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        match *self {
            Disturbance::None => Disturbance::None,
            Disturbance::AttitudeStep { deg } => Disturbance::AttitudeStep { deg: k * deg },
            Disturbance::AttitudePulse { deg, seconds } => Disturbance::AttitudePulse {
                deg: k * deg,
                seconds,
            },
            Disturbance::MomentPulse { rad_s2, seconds } => Disturbance::MomentPulse {
                rad_s2: k * rad_s2,
                seconds,
            },
        }
    }

    /// The segments `(t_start, t_stop, theta_p, moment)` of a run to `t_end`.
    fn segments(&self, t_end: f64) -> Vec<(f64, f64, f64, f64)> {
        match *self {
            Disturbance::None => vec![(0.0, t_end, 0.0, 0.0)],
            Disturbance::AttitudeStep { deg } => vec![(0.0, t_end, deg.to_radians(), 0.0)],
            Disturbance::AttitudePulse { deg, seconds } => {
                let mut v = vec![(0.0, seconds.min(t_end), deg.to_radians(), 0.0)];
                if seconds < t_end {
                    v.push((seconds, t_end, 0.0, 0.0));
                }
                v
            }
            Disturbance::MomentPulse { rad_s2, seconds } => {
                let mut v = vec![(0.0, seconds.min(t_end), 0.0, rad_s2)];
                if seconds < t_end {
                    v.push((seconds, t_end, 0.0, 0.0));
                }
                v
            }
        }
    }

    /// Time at which the disturbance has ended (0 for none or a step).
    fn end(&self) -> f64 {
        match *self {
            Disturbance::None | Disturbance::AttitudeStep { .. } => 0.0,
            Disturbance::AttitudePulse { seconds, .. }
            | Disturbance::MomentPulse { seconds, .. } => seconds,
        }
    }
}

/// Tolerances, bounds and output options of a simulation, in one place.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimSettings {
    /// Relative tolerance of the integration (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-12; states are in in/s and rad).
    pub atol: f64,
    /// Largest step, s (default 0.25, a fraction of the fastest period of interest).
    pub h_max: f64,
    /// Largest number of integration steps (default 10 million).
    pub max_steps: usize,
    /// Fraction of the run, at its end, used for the analysis (in (0, 1], default 0.5).
    pub window_fraction: f64,
    /// Equilibrium: half the peak-to-peak of `beta_c` over the window at most this times `beta_l`
    /// (default 1e-6).
    pub equilibrium_tol: f64,
    /// Limit cycle: largest relative cycle-to-cycle change of the section state (default 1e-6).
    pub cycle_tol: f64,
    /// Divergence bound on `|theta|`, degrees (default 45).
    pub theta_limit_deg: f64,
    /// Divergence bound on `|beta_c|` in multiples of `beta_l` (default 100).
    pub beta_c_limit: f64,
    /// Sample interval of the recorded time history, s; `None` records none (default).
    pub sample_dt: Option<f64>,
}

impl Default for SimSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-12,
            h_max: 0.25,
            max_steps: 10_000_000,
            window_fraction: 0.5,
            equilibrium_tol: 1e-6,
            cycle_tol: 1e-6,
            theta_limit_deg: 45.0,
            beta_c_limit: 100.0,
            sample_dt: None,
        }
    }
}

/// One simulation: loop, initial state, disturbance, duration and settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SimConfig {
    /// The vehicle (eqs. 1-2).
    pub vehicle: Vehicle,
    /// Engine damping ratio `xi` (finite, >= 0).
    pub xi: f64,
    /// Engine natural frequency `wn`, rad/s (> 0).
    pub wn: f64,
    /// Stop angle `beta_l`, degrees, in (0, 90].
    pub beta_limit_deg: f64,
    /// Attitude gain `a0` (finite).
    pub a0: f64,
    /// Rate gain `a1`, s (finite).
    pub a1: f64,
    /// Initial state.
    pub initial: InitialState,
    /// External disturbance.
    pub disturbance: Disturbance,
    /// Duration, s (> 0).
    pub t_end: f64,
    /// Tolerances and options.
    pub settings: SimSettings,
}

impl SimConfig {
    /// A configuration with the default vehicle, `beta_l = 90 deg`, zero initial state, no
    /// disturbance, `t_end = 300 s` and default settings.
    pub fn new(xi: f64, wn: f64, a0: f64, a1: f64) -> Self {
        Self {
            vehicle: Vehicle::max_q(),
            xi,
            wn,
            beta_limit_deg: 90.0,
            a0,
            a1,
            initial: InitialState::default(),
            disturbance: Disturbance::None,
            t_end: 300.0,
            settings: SimSettings::default(),
        }
    }

    /// The loop of this configuration as an [`EngineSystem`], with the programmed attitude
    /// `theta_p` (rad) and added pitch acceleration `moment` (rad/s^2) held constant.
    pub fn loop_system(&self, theta_p: f64, moment: f64) -> LoopSystem {
        LoopSystem {
            coef: self.vehicle.values(),
            xi: self.xi,
            wn: self.wn,
            beta_limit: self.beta_limit_deg.to_radians(),
            a0: self.a0,
            a1: self.a1,
            theta_p,
            moment,
        }
    }

    /// Checks every field; the error names the parameter.
    pub fn validate(&self) -> Result<()> {
        self.vehicle.validate()?;
        if !(self.xi.is_finite() && self.xi >= 0.0) {
            return Err(Error::invalid(
                "xi",
                self.xi,
                "must be a finite number >= 0",
            ));
        }
        require_positive("wn", self.wn)?;
        let bl = self.beta_limit_deg;
        if !(bl.is_finite() && bl > 0.0 && bl <= 90.0) {
            return Err(Error::invalid("beta_limit_deg", bl, "must be in (0, 90]"));
        }
        for (name, v) in [("a0", self.a0), ("a1", self.a1)] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number"));
            }
        }
        require_positive("t_end", self.t_end)?;
        let i = &self.initial;
        for (name, v) in [
            ("y_dot0", i.y_dot),
            ("theta0_deg", i.theta_deg),
            ("theta_dot0_deg_s", i.theta_dot_deg_s),
            ("beta_init_deg", i.beta_deg),
            ("beta_dot0_deg_s", i.beta_dot_deg_s),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(name, v, "must be a finite number"));
            }
        }
        if i.beta_deg.abs() > bl {
            return Err(Error::invalid(
                "beta_init_deg",
                i.beta_deg,
                format!("must satisfy |beta| <= beta_limit_deg = {bl}"),
            ));
        }
        if i.theta_deg.abs() > self.settings.theta_limit_deg {
            return Err(Error::invalid(
                "theta0_deg",
                i.theta_deg,
                format!(
                    "must satisfy |theta0| <= theta_limit_deg = {}",
                    self.settings.theta_limit_deg
                ),
            ));
        }
        match self.disturbance {
            Disturbance::None => {}
            Disturbance::AttitudeStep { deg } => {
                if !deg.is_finite() {
                    return Err(Error::invalid(
                        "attitude-step degrees",
                        deg,
                        "must be a finite number",
                    ));
                }
            }
            Disturbance::AttitudePulse { deg, seconds } => {
                if !deg.is_finite() {
                    return Err(Error::invalid(
                        "attitude-pulse degrees",
                        deg,
                        "must be a finite number",
                    ));
                }
                require_positive("attitude-pulse seconds", seconds)?;
            }
            Disturbance::MomentPulse { rad_s2, seconds } => {
                if !rad_s2.is_finite() {
                    return Err(Error::invalid(
                        "moment-pulse rad/s^2",
                        rad_s2,
                        "must be a finite number",
                    ));
                }
                require_positive("moment-pulse seconds", seconds)?;
            }
        }
        let s = &self.settings;
        if !(s.rtol.is_finite() && (1e-14..1e-2).contains(&s.rtol)) {
            return Err(Error::invalid("rtol", s.rtol, "must be in [1e-14, 1e-2)"));
        }
        if !(s.atol.is_finite() && s.atol > 0.0) {
            return Err(Error::invalid(
                "atol",
                s.atol,
                "must be a finite number > 0",
            ));
        }
        require_positive("h_max", s.h_max)?;
        if s.max_steps == 0 {
            return Err(Error::invalid("max_steps", 0.0, "must be >= 1"));
        }
        if !(s.window_fraction.is_finite() && s.window_fraction > 0.0 && s.window_fraction <= 1.0) {
            return Err(Error::invalid(
                "window_fraction",
                s.window_fraction,
                "must be in (0, 1]",
            ));
        }
        require_positive("equilibrium_tol", s.equilibrium_tol)?;
        require_positive("cycle_tol", s.cycle_tol)?;
        require_positive("theta_limit_deg", s.theta_limit_deg)?;
        require_positive("beta_c_limit", s.beta_c_limit)?;
        if let Some(dt) = s.sample_dt {
            require_positive("sample_dt", dt)?;
        }
        Ok(())
    }
}

/// Most samples [`simulate`] collects in memory (`t_end / sample_dt`); [`simulate_observed`]
/// streams them and has no such limit.
pub const MAX_COLLECTED_SAMPLES: f64 = 1e7;

pub use dfstab::time::measure::Outcome;

/// The outcome and the measured oscillation (see the module docs). Quantities that could not be
/// measured (a diverged run, too few cycles) are `None` (JSON `null`).
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult {
    /// What the loop does.
    pub outcome: Outcome,
    /// Fundamental amplitude of `beta_c` over whole cycles divided by `beta_l` (eq. 7's `beta0 /
    /// beta_l`).
    pub sigma: Option<f64>,
    /// Half the peak-to-peak of `beta_c` over the window, divided by `beta_l`.
    pub sigma_peak: Option<f64>,
    /// Fundamental amplitude of `beta_c`, degrees.
    pub beta0_deg: Option<f64>,
    /// Frequency of the oscillation, rad/s.
    pub w: Option<f64>,
    /// Period, s.
    pub period: Option<f64>,
    /// Mean of `beta_c` over the measured cycles (or the window), degrees.
    pub mean_deg: Option<f64>,
    /// Fraction of the measured time the engine dwells on a stop.
    pub stop_fraction: Option<f64>,
    /// Half the peak-to-peak of `theta` over the window, degrees.
    pub theta_amp_deg: Option<f64>,
    /// Number of events (impacts, touches, releases) over the run.
    pub events: usize,
    /// Accepted integration steps over the run.
    pub steps: usize,
    /// Spread `(max - min) / mean` of the per-cycle amplitudes of `beta_c` in the window.
    pub steadiness: Option<f64>,
    /// Largest relative cycle-to-cycle change of the section state over the last three pairs.
    pub cycle_change: Option<f64>,
    /// Whole cycles measured.
    pub cycles: usize,
    /// Largest `|mean of beta_c|` over a single cycle of the window, degrees: large for one-sided
    /// cycles even when they alternate and `mean_deg` averages out.
    pub cycle_bias_deg: Option<f64>,
    /// Sign changes of the per-cycle mean of `beta_c` within the window (cycles whose mean is
    /// below 1e-3 of `beta_l` are not counted): the switches between mirror-image one-sided
    /// oscillations.
    pub bias_switches: usize,
    /// Impacts (arrivals followed by a dwell).
    pub impacts: usize,
    /// Touches (arrivals followed by immediate departure).
    pub touches: usize,
    /// Releases from a dwell.
    pub releases: usize,
    /// Time the run ended, s (`t_end`, or the time of divergence).
    pub t_final: f64,
    /// Start of the analysis window, s.
    pub window_start: f64,
}

/// A sample of the time history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// State `[y', theta, theta', beta, beta']` (in/s, rad, rad/s, rad, rad/s).
    pub state: [f64; 5],
    /// Command `beta_c`, rad.
    pub beta_c: f64,
    /// Whether the engine rests on a stop.
    pub on_stop: bool,
}

/// The result of [`simulate`]: the summary and, if `sample_dt` was set, the time history (samples
/// every `sample_dt`, plus the states just before and just after every event, and the end state).
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    /// The summary.
    pub result: SimResult,
    /// The sampled time history (empty unless `sample_dt` was set).
    pub history: Vec<Sample>,
    /// Final state `[y', theta, theta', beta, beta']`.
    pub final_state: [f64; 5],
    /// Every crossing of the Poincaré section `theta' = 0` falling over the whole run, in time
    /// order (the starting guesses of [`dfstab::orbit`]).
    pub crossings: Vec<SectionCrossing>,
}

/// A stored piece of the window.
pub struct Stored {
    pub t0: f64,
    pub t1: f64,
    pub on_stop: bool,
    pub theta_p: f64,
    pub step: DenseStep<5>,
}

impl Stored {
    pub fn command(&self, sys: &LoopSystem, t: f64) -> f64 {
        let th = self.step.eval_component(t, 1);
        let thd = self.step.eval_component(t, 2);
        sys.a0 * (self.theta_p - th) - sys.a1 * thd
    }
}

/// A crossing of the Poincaré section `theta' = 0` falling (a maximum of the attitude): time and
/// state (`y[2] = 0` exactly).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionCrossing {
    /// Time, s.
    pub t: f64,
    /// State `[y', theta, theta', beta, beta']` (in/s, rad, rad/s, rad, rad/s).
    pub y: [f64; 5],
}

/// What the observer collects while the run goes on.
struct Recorder<'a> {
    sample_dt: Option<f64>,
    next_sample: usize,
    /// Where every history sample goes ([`simulate_observed`]).
    sink: &'a mut dyn FnMut(&Sample) -> ControlFlow<()>,
    /// Samples passed to `sink` so far, and the time of the last one.
    samples: usize,
    last_sample_t: f64,
    /// The sink asked to stop.
    stopped: bool,
    window_start: f64,
    pieces: Vec<Stored>,
    crossings: Vec<SectionCrossing>,
    theta_limit: f64,
    beta_c_limit: f64,
    diverged: Option<f64>,
    prev_cut: bool,
}

/// Sub-intervals per piece for the section search.
const SECTION_SAMPLES: usize = 4;

/// A history sample; `beta` is clamped to the stops (the interpolant can exceed them by rounding
/// just before an arrival, since located events lie just past the crossing).
fn sample(sys: &LoopSystem, t: f64, y: &[f64; 5], on_stop: bool) -> Sample {
    let mut state = *y;
    state[3] = state[3].clamp(-sys.beta_limit, sys.beta_limit);
    Sample {
        t,
        state,
        beta_c: sys.command(y),
        on_stop,
    }
}

/// Appends the crossings of the section `theta' = 0` falling within the piece `p` (the start of
/// the piece excluded: a start on the section is not a crossing).
pub fn section_crossings(p: &Piece<5>, out: &mut Vec<SectionCrossing>) {
    let st = p.step;
    let cut = p.t1 < st.t1;
    let m = SECTION_SAMPLES;
    let mut ta = p.t0;
    let mut ga = st.eval_component(ta, 2);
    for k in 1..=m {
        let tb = if k == m {
            p.t1
        } else {
            p.t0 + (p.t1 - p.t0) * k as f64 / m as f64
        };
        let gb = if k == m && !cut {
            st.y1[2]
        } else {
            st.eval_component(tb, 2)
        };
        if ga > 0.0 && gb <= 0.0 {
            let tc = brent_root(|t| st.eval_component(t, 2), ta, tb, ga, gb);
            let mut y = st.eval(tc);
            y[2] = 0.0;
            out.push(SectionCrossing { t: tc, y });
        }
        ta = tb;
        ga = gb;
    }
}

impl Recorder<'_> {
    fn emit(&mut self, s: Sample) {
        self.samples += 1;
        self.last_sample_t = s.t;
        if !self.stopped && (self.sink)(&s).is_break() {
            self.stopped = true;
        }
    }

    fn piece(&mut self, p: &Piece<5>, sys: &LoopSystem) -> Control {
        let st = p.step;
        let on_stop = p.mode != Mode::Free;
        let cut = p.t1 < st.t1;
        let y1 = if cut { st.eval(p.t1) } else { st.y1 };
        if let Some(dt) = self.sample_dt {
            if self.prev_cut || self.samples == 0 {
                // The state just after an event (or the start).
                self.emit(sample(sys, p.t0, &st.y0, on_stop));
                if self.samples == 1 {
                    self.next_sample = 1;
                }
            }
            loop {
                let ts = self.next_sample as f64 * dt;
                if ts >= p.t1 {
                    break;
                }
                if ts > p.t0 {
                    let y = st.eval(ts);
                    self.emit(sample(sys, ts, &y, on_stop));
                }
                self.next_sample += 1;
            }
            if cut {
                // The state just before the event.
                self.emit(sample(sys, p.t1, &y1, on_stop));
            }
        }
        self.prev_cut = cut;
        section_crossings(p, &mut self.crossings);
        if p.t1 > self.window_start {
            self.pieces.push(Stored {
                t0: p.t0,
                t1: p.t1,
                on_stop,
                theta_p: sys.theta_p,
                step: *st,
            });
        }
        if !(y1[1].abs() <= self.theta_limit && sys.command(&y1).abs() <= self.beta_c_limit) {
            self.diverged = Some(p.t1);
            return Control::Stop;
        }
        if self.stopped {
            return Control::Stop;
        }
        Control::Continue
    }
}

/// Runs one closed-loop simulation (see the module docs).
///
/// ```
/// use dfstab::simulate::{simulate, InitialState, Outcome, SimConfig};
/// // The paper's worked example with a 45-degree stop: a0 = 20, a1 = 35, wn = 2, xi = 0.4.
/// let mut cfg = SimConfig::new(0.4, 2.0, 20.0, 35.0);
/// cfg.beta_limit_deg = 45.0;
/// cfg.initial = InitialState { theta_deg: 5.0, ..Default::default() };
/// cfg.t_end = 100.0;
/// let r = simulate(&cfg)?.result;
/// assert_ne!(r.outcome, Outcome::Diverged);
/// assert!((r.w.unwrap() - 2.0).abs() < 0.2);
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Invalid configurations ([`SimConfig::validate`]) are [`Error::InvalidParameter`] naming the
/// parameter; integrator failures (step budget, chattering) are passed on.
pub fn simulate(cfg: &SimConfig) -> Result<Simulation> {
    cfg.validate()?;
    if let Some(dt) = cfg.settings.sample_dt {
        if cfg.t_end / dt > MAX_COLLECTED_SAMPLES {
            return Err(Error::invalid(
                "sample_dt",
                dt,
                format!(
                    "gives more than {MAX_COLLECTED_SAMPLES:e} samples for t_end = {} \
                     (stream them with simulate_observed)",
                    cfg.t_end
                ),
            ));
        }
    }
    let mut history = Vec::new();
    let mut sim = simulate_observed(cfg, &mut |s: &Sample| {
        history.push(*s);
        ControlFlow::Continue(())
    })?;
    sim.history = history;
    Ok(sim)
}

/// [`simulate`] with the time history passed to `on_sample` as it is produced instead of
/// collected: memory does not grow with the number of samples, so a long history can be
/// streamed to a file. The samples are those [`simulate`] returns in
/// [`Simulation::history`] (which is left empty here), in the same order and bit for bit.
/// `on_sample` returning [`ControlFlow::Break`] ends the run at the current step (to stop on a
/// write error or an interrupt); the summary then describes the run up to that time.
///
/// ```
/// use std::ops::ControlFlow;
/// use dfstab::simulate::{simulate_observed, SimConfig};
/// let mut cfg = SimConfig::new(0.4, 2.0, 20.0, 35.0);
/// cfg.t_end = 20.0;
/// cfg.settings.sample_dt = Some(0.5);
/// let mut n = 0;
/// let sim = simulate_observed(&cfg, &mut |_s| {
///     n += 1;
///     ControlFlow::Continue(())
/// })?;
/// assert!(n >= 41 && sim.history.is_empty());
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// As [`simulate`], without its limit on the number of samples.
pub fn simulate_observed(
    cfg: &SimConfig,
    on_sample: &mut dyn FnMut(&Sample) -> ControlFlow<()>,
) -> Result<Simulation> {
    cfg.validate()?;
    let bl = cfg.beta_limit_deg.to_radians();
    let s = &cfg.settings;
    let hs = HybridSettings {
        ode: OdeSettings {
            rtol: s.rtol,
            atol: s.atol,
            h_max: s.h_max,
            max_steps: s.max_steps,
            ..OdeSettings::default()
        },
        ..HybridSettings::default()
    };
    // The window starts after the disturbance has ended, unless it lasts the whole run.
    let default_start = cfg.t_end * (1.0 - s.window_fraction);
    let dist_end = cfg.disturbance.end();
    let window_start = if dist_end < cfg.t_end {
        default_start.max(dist_end)
    } else {
        default_start
    };
    let mut rec = Recorder {
        sample_dt: s.sample_dt,
        next_sample: 0,
        sink: on_sample,
        samples: 0,
        last_sample_t: f64::NEG_INFINITY,
        stopped: false,
        window_start,
        pieces: Vec::new(),
        crossings: Vec::new(),
        theta_limit: s.theta_limit_deg.to_radians(),
        beta_c_limit: s.beta_c_limit * bl,
        diverged: None,
        prev_cut: false,
    };
    let mut y = cfg.initial.to_state();
    // The rounding of a degree conversion must not put the engine beyond the stop.
    y[3] = y[3].clamp(-bl, bl);
    let mut counts = (0usize, 0usize, 0usize, 0usize);
    let mut last_sys = None;
    let mut t_final = 0.0;
    for (t0, t1, theta_p, moment) in cfg.disturbance.segments(cfg.t_end) {
        let sys = cfg.loop_system(theta_p, moment);
        let mut d = HybridDriver::new(&sys, t0, y, hs)?;
        d.run(t1, |p| rec.piece(p, &sys))?;
        y = d.state();
        t_final = d.t();
        let c = d.counts();
        counts.0 += c.ode.accepted;
        counts.1 += c.impacts;
        counts.2 += c.touches;
        counts.3 += c.releases;
        last_sys = Some(sys);
        if rec.diverged.is_some() || rec.stopped {
            break;
        }
    }
    let Some(sys) = last_sys else {
        return Err(Error::Numerical {
            what: "simulate",
            detail: "no segment to integrate".into(),
        });
    };
    if rec.sample_dt.is_some() {
        let on_stop = y[3].abs() == bl && y[4] == 0.0 && {
            let bc = sys.command(&y);
            (y[3] > 0.0 && bc > bl) || (y[3] < 0.0 && bc < -bl)
        };
        if rec.samples == 0 || rec.last_sample_t < t_final {
            rec.emit(sample(&sys, t_final, &y, on_stop));
        }
    }
    let mut result = analyse(&rec, &sys, cfg, t_final);
    result.steps = counts.0;
    result.impacts = counts.1;
    result.touches = counts.2;
    result.releases = counts.3;
    result.events = counts.1 + counts.2 + counts.3;
    Ok(Simulation {
        result,
        history: Vec::new(),
        final_state: y,
        crossings: rec.crossings,
    })
}

/// 8-point Gauss–Legendre nodes (positive half) and weights on `[-1, 1]`.
#[allow(clippy::excessive_precision)]
pub const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329_0,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
#[allow(clippy::excessive_precision)]
pub const GL_W: [f64; 4] = [
    0.362_683_783_378_362_0,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Maximum of `f` on `[a, b]` near the sample maximum, by golden-section search.
pub fn golden_max(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (a, b);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..60 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
        if (b - a).abs() <= 1e-12 * b.abs().max(1.0) {
            break;
        }
    }
    fc.max(fd).max(f(a)).max(f(b))
}

/// The stored pieces (in time order) that overlap `[ta, tb]`.
pub fn overlapping(pieces: &[Stored], ta: f64, tb: f64) -> &[Stored] {
    let i0 = pieces.partition_point(|p| p.t1 < ta);
    let i1 = pieces.partition_point(|p| p.t0 <= tb);
    &pieces[i0..i1.max(i0)]
}

/// Extremes `(max, min)` of component `comp` (or of `beta_c` if `comp` is `None`) over the stored
/// pieces within `[ta, tb]`, refined by golden-section search around the best samples.
pub fn extremes(
    pieces: &[Stored],
    sys: &LoopSystem,
    comp: Option<usize>,
    ta: f64,
    tb: f64,
) -> Option<(f64, f64)> {
    const M: usize = 4;
    let val = |p: &Stored, t: f64| match comp {
        Some(i) => p.step.eval_component(t, i),
        None => p.command(sys, t),
    };
    // (value, piece index, sample time lo, hi)
    let mut best_max: Option<(f64, usize, f64, f64)> = None;
    let mut best_min: Option<(f64, usize, f64, f64)> = None;
    let pieces = overlapping(pieces, ta, tb);
    for (i, p) in pieces.iter().enumerate() {
        let a = p.t0.max(ta);
        let b = p.t1.min(tb);
        if b < a {
            continue;
        }
        let h = (b - a) / M as f64;
        for k in 0..=M {
            let t = if k == M { b } else { a + h * k as f64 };
            let v = val(p, t);
            let lo = (t - h).max(a);
            let hi = (t + h).min(b);
            if best_max.is_none_or(|m| v > m.0) {
                best_max = Some((v, i, lo, hi));
            }
            if best_min.is_none_or(|m| v < m.0) {
                best_min = Some((v, i, lo, hi));
            }
        }
    }
    let (mx, imx, amx, bmx) = best_max?;
    let (mn, imn, amn, bmn) = best_min?;
    let pmx = &pieces[imx];
    let pmn = &pieces[imn];
    let mx = mx.max(golden_max(|t| val(pmx, t), amx, bmx));
    let mn = mn.min(-golden_max(|t| -val(pmn, t), amn, bmn));
    Some((mx, mn))
}

/// Integrals over `[ta, tb]` of the stored pieces: `(int beta_c, int beta_c cos(w (t - ta)),
/// int beta_c sin(w (t - ta)), time on the stops)`, by 8-point Gauss–Legendre quadrature on each
/// piece (the harmonic terms are skipped when `w = 0`).
pub fn integrals(
    pieces: &[Stored],
    sys: &LoopSystem,
    ta: f64,
    tb: f64,
    w: f64,
) -> (f64, f64, f64, f64) {
    let (mut i0, mut ic, mut is, mut stop) = (0.0, 0.0, 0.0, 0.0);
    for p in overlapping(pieces, ta, tb) {
        let a = p.t0.max(ta);
        let b = p.t1.min(tb);
        if b <= a {
            continue;
        }
        if p.on_stop {
            stop += b - a;
        }
        let m = 0.5 * (a + b);
        let h = 0.5 * (b - a);
        for q in 0..4 {
            for sg in [-1.0, 1.0] {
                let t = m + sg * h * GL_X[q];
                let wt = h * GL_W[q];
                let v = p.command(sys, t);
                i0 += wt * v;
                if w != 0.0 {
                    let (sn, cn) = (w * (t - ta)).sin_cos();
                    ic += wt * v * cn;
                    is += wt * v * sn;
                }
            }
        }
    }
    (i0, ic, is, stop)
}

fn analyse(rec: &Recorder, sys: &LoopSystem, cfg: &SimConfig, t_final: f64) -> SimResult {
    let bl = sys.beta_limit;
    let s = &cfg.settings;
    let mut r = SimResult {
        outcome: Outcome::Diverged,
        sigma: None,
        sigma_peak: None,
        beta0_deg: None,
        w: None,
        period: None,
        mean_deg: None,
        stop_fraction: None,
        theta_amp_deg: None,
        events: 0,
        steps: 0,
        steadiness: None,
        cycle_change: None,
        cycles: 0,
        cycle_bias_deg: None,
        bias_switches: 0,
        impacts: 0,
        touches: 0,
        releases: 0,
        t_final,
        window_start: rec.window_start,
    };
    if rec.diverged.is_some() {
        return r;
    }
    let ws = rec.window_start;
    let pieces = &rec.pieces;
    let Some((bmax, bmin)) = extremes(pieces, sys, None, ws, t_final) else {
        r.outcome = Outcome::Equilibrium;
        return r;
    };
    let half_pp = 0.5 * (bmax - bmin);
    r.sigma_peak = Some(half_pp / bl);
    if let Some((tmax, tmin)) = extremes(pieces, sys, Some(1), ws, t_final) {
        r.theta_amp_deg = Some((0.5 * (tmax - tmin)).to_degrees());
    }
    let cs: Vec<SectionCrossing> = rec
        .crossings
        .iter()
        .copied()
        .filter(|c| c.t >= ws)
        .collect();
    let cycles = cs.len().saturating_sub(1);
    let quad = |ta: f64, tb: f64, w: f64| integrals(pieces, sys, ta, tb, w);
    if half_pp <= s.equilibrium_tol * bl {
        r.outcome = Outcome::Equilibrium;
        let (i0, _, _, stop) = quad(ws, t_final, 0.0);
        let span = t_final - ws;
        if span > 0.0 {
            r.mean_deg = Some((i0 / span).to_degrees());
            r.stop_fraction = Some(stop / span);
        }
        return r;
    }
    if cycles < MIN_CYCLES {
        // Too few cycles to measure: decaying or a slow drift?
        let mid = 0.5 * (ws + t_final);
        let first = extremes(pieces, sys, None, ws, mid).map(|(a, b)| a - b);
        let second = extremes(pieces, sys, None, mid, t_final).map(|(a, b)| a - b);
        r.outcome = match (first, second) {
            (Some(f), Some(g)) if g < 0.5 * f => Outcome::Equilibrium,
            _ => Outcome::Oscillation,
        };
        let (i0, _, _, stop) = quad(ws, t_final, 0.0);
        let span = t_final - ws;
        r.mean_deg = Some((i0 / span).to_degrees());
        r.stop_fraction = Some(stop / span);
        return r;
    }
    let ta = cs[0].t;
    let tb = cs[cycles].t;
    let span = tb - ta;
    let w = 2.0 * PI * cycles as f64 / span;
    let (i0, ic, is, stop) = quad(ta, tb, w);
    let amp = (2.0 / span) * ic.hypot(is);
    r.cycles = cycles;
    r.w = Some(w);
    r.period = Some(span / cycles as f64);
    r.sigma = Some(amp / bl);
    r.beta0_deg = Some(amp.to_degrees());
    r.mean_deg = Some((i0 / span).to_degrees());
    r.stop_fraction = Some(stop / span);
    // Per-cycle amplitudes.
    let amps: Vec<f64> = cs
        .windows(2)
        .filter_map(|p| extremes(pieces, sys, None, p[0].t, p[1].t).map(|(a, b)| 0.5 * (a - b)))
        .collect();
    let (amax, amin, asum) = amps.iter().fold((f64::MIN, f64::MAX, 0.0), |acc, &a| {
        (acc.0.max(a), acc.1.min(a), acc.2 + a)
    });
    let amean = asum / amps.len() as f64;
    r.steadiness = Some(if amean > 0.0 {
        (amax - amin) / amean
    } else {
        0.0
    });
    // Per-cycle bias and its sign changes.
    let means: Vec<f64> = cs
        .windows(2)
        .map(|p| quad(p[0].t, p[1].t, 0.0).0 / (p[1].t - p[0].t))
        .collect();
    r.cycle_bias_deg = Some(
        means
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .to_degrees(),
    );
    let mut last_positive: Option<bool> = None;
    for m in &means {
        if m.abs() > 1e-3 * bl {
            let positive = *m > 0.0;
            if last_positive.is_some_and(|p| p != positive) {
                r.bias_switches += 1;
            }
            last_positive = Some(positive);
        }
    }
    // Cycle-to-cycle change of the section state over the last three pairs.
    let theta_amp = r.theta_amp_deg.unwrap_or(0.0).to_radians().max(1e-300);
    let period = span / cycles as f64;
    let mut change: f64 = 0.0;
    let n = cs.len();
    for k in n.saturating_sub(3)..n {
        if k < 2 {
            continue;
        }
        let (a, b, c) = (&cs[k - 2], &cs[k - 1], &cs[k]);
        let dp = ((c.t - b.t) - (b.t - a.t)).abs() / period;
        let dth = (c.y[1] - b.y[1]).abs() / theta_amp;
        let db = (c.y[3] - b.y[3]).abs() / bl;
        let dbd = (c.y[4] - b.y[4]).abs() / (w * bl);
        change = change.max(dp).max(dth).max(db).max(dbd);
    }
    r.cycle_change = Some(change);
    // Decaying: the last few per-cycle amplitudes fall monotonically, and the last is below half
    // the first of the window.
    let tail = &amps[amps.len().saturating_sub(MIN_CYCLES)..];
    let falling = tail.windows(2).all(|p| p[1] < p[0]);
    let decaying = falling && amps.last().copied().unwrap_or(0.0) < 0.5 * amps[0];
    r.outcome = if decaying {
        Outcome::Equilibrium
    } else if change <= s.cycle_tol {
        Outcome::LimitCycle
    } else {
        Outcome::Oscillation
    };
    r
}

/// An initial state on the linearised limit cycle predicted by harmonic balance (eq. 28), for the
/// loop, vehicle and stop angle of `cfg` (its initial state and disturbance are not used).
///
/// With `beta_c = beta0 sin(w t)`, `beta0 = sigma beta_l` (eq. 7) and `theta_p = 0`, eqs. (5)-(6)
/// give the attitude phasor `Theta = -beta0 / (a0 + j a1 w)`; eqs. (1)-(2) then give the normal
/// velocity phasor `Y' = [(na + nar s) - (cf/cm)(s^2 - pd s + ps)] Theta / (s - nd - cf pnr / cm)` at
/// `s = j w` (eliminating `gamma`, in the coefficient names of [`dfstab::vehicle`]); the engine takes the
/// linear response `wn^2/(wn^2 - w^2 + 2 j xi wn w) beta0`, put on the stop (at rest) if it lies
/// beyond it. The state returned is the value of these sinusoids at `t = 0`, where `beta_c` crosses
/// zero upwards.
///
/// # Errors
///
/// `sigma`, `w` not finite and positive; `xi`, `wn`, `beta_limit_deg` out of range; a vehicle with
/// `control_moment = 0` or a singular `y'` relation.
pub fn near_cycle_initial(cfg: &SimConfig, sigma: f64, w: f64) -> Result<InitialState> {
    let (vehicle, xi, wn, beta_limit_deg, a0, a1) = (
        &cfg.vehicle,
        cfg.xi,
        cfg.wn,
        cfg.beta_limit_deg,
        cfg.a0,
        cfg.a1,
    );
    require_positive("sigma", sigma)?;
    require_positive("w", w)?;
    require_positive("wn", wn)?;
    if !(xi.is_finite() && xi >= 0.0) {
        return Err(Error::invalid("xi", xi, "must be a finite number >= 0"));
    }
    if !(beta_limit_deg.is_finite() && beta_limit_deg > 0.0 && beta_limit_deg <= 90.0) {
        return Err(Error::invalid(
            "beta_limit_deg",
            beta_limit_deg,
            "must be in (0, 90]",
        ));
    }
    let c = vehicle.values();
    let (nd, na, nar, cf, pnr, ps, pd, cm) = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]);
    if !(cm.is_finite() && cm != 0.0) {
        return Err(Error::invalid(
            "control_moment",
            cm,
            "must be non-zero for a cycle start",
        ));
    }
    let bl = beta_limit_deg.to_radians();
    let beta0 = sigma * bl;
    let s = Complex64::new(0.0, w);
    let auto = Complex64::new(a0, a1 * w);
    if auto.norm() == 0.0 {
        return Err(Error::invalid("a0", a0, "a0 + j a1 w must be non-zero"));
    }
    let theta = -beta0 / auto;
    let den = s - nd - cf * pnr / cm;
    if den.norm() == 0.0 {
        return Err(Error::Numerical {
            what: "near_cycle_initial",
            detail: "singular normal-velocity relation at this frequency".into(),
        });
    }
    let ydot = ((na + nar * s) - (cf / cm) * (s * s - pd * s + ps)) * theta / den;
    let e = Complex64::new(wn * wn, 0.0) / Complex64::new(wn * wn - w * w, 2.0 * xi * wn * w);
    let beta = e * beta0;
    let (mut b, mut bd) = (beta.im, (s * beta).im);
    if b.abs() >= bl {
        b = bl.copysign(b);
        bd = 0.0;
    }
    let start = InitialState {
        y_dot: ydot.im,
        theta_deg: theta.im.to_degrees(),
        theta_dot_deg_s: (s * theta).im.to_degrees(),
        beta_deg: b.to_degrees().clamp(-beta_limit_deg, beta_limit_deg),
        beta_dot_deg_s: bd.to_degrees(),
    };
    // Regression: `--near-cycle 1e308:1e308` overflowed to a NaN start and was reported as an
    // invalid `y_dot0`, a parameter the user never set. Name the cycle's own values instead.
    let finite = [
        start.y_dot,
        start.theta_deg,
        start.theta_dot_deg_s,
        start.beta_deg,
        start.beta_dot_deg_s,
    ]
    .iter()
    .all(|x| x.is_finite());
    if !finite {
        return Err(Error::invalid(
            "sigma",
            sigma,
            format!(
                "with w = {} rad/s the start on the linearised cycle overflows (not finite)",
                w
            ),
        ));
    }
    Ok(start)
}
