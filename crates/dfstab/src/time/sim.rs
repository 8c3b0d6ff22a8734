//! Simulation of the general loop: one event-exact run from a state, with a disturbance, and the
//! outcome and measured oscillation of its end ([`crate::time::measure`]).
//!
//! # Method
//!
//! [`simulate_observed`] integrates a [`TimeLoop`] from a state vector (linear states, then element
//! states; [`InitialState::to_state`] for a vehicle loop in engineering units) with DOP853 and the
//! events of [`crate::time::element`] (the engine through [`crate::hybrid::HybridDriver`]). A
//! [`Disturbance`] with a pulse splits the run into segments, restarted exactly at the pulse's
//! end ([`crate::time::input`]). The analysis window is the last `window_fraction` of the run,
//! and never starts before the disturbance has ended (unless it lasts the whole run); its
//! outcome and measurements follow the rules of [`crate::time::measure`].
//!
//! **Diverged** is decided while the run goes, at every step end: `|e|` above the loop's limit
//! ([`TimeSimSettings::e_limit`]; by default 100 `beta_l` for the engine, the paper's
//! `|beta_c| > 100 beta_l`, and 1e6 otherwise), a vehicle's `|theta|` above
//! [`TimeSimSettings::theta_limit_deg`] (45 deg, the paper's), or a non-finite state; the run
//! stops there.
//!
//! # The time history
//!
//! With `sample_dt`, samples every `sample_dt`, the states just before and just after every
//! event and the end state ([`TimeSample`]; the engine's angle is clamped to the stops, which the
//! interpolant can exceed by rounding just before an arrival). [`simulate_observed`] passes them
//! to a callback as they are produced (no limit on their number), [`simulate`] collects them (at
//! most [`MAX_COLLECTED_SAMPLES`]).
//!
//! # What the paper's worked example does (`a0 = 20`, `wn = 2`, `xi = 0.4`, Appendix B vehicle)
//!
//! No `a1` stabilises the linear loop at `a0 = 20`, `wn = 2` (see [`crate::linear`]), so the
//! equilibrium is always unstable and small disturbances grow. From `theta0 = 5 deg` (rtol
//! 1e-10, analysis over the second half of a 300 s run):
//!
//! | `a1` | `beta_l` | outcome | `sigma` | `w` rad/s | per-cycle bias | what happens |
//! |------|----------|---------|---------|-----------|----------------|--------------|
//! | 35 | 45 deg | limit cycle | 1.0674 | 2.1585 | 0 | clean symmetric cycle, touches only (stop fraction 0) |
//! | 35 | 90 deg | oscillation | 0.92 | 1.93 | up to 20 deg | slow switching between mirror-image one-sided oscillations |
//! | 12 | 90 deg | oscillation | 0.80 | 1.18 | up to 2 deg | small disturbances: bounded, slowly switching; `theta0 > 3.12 deg` diverges |
//! | 12 | 45 deg | diverged | - | - | - | every start diverges |
//!
//! At `beta_l = 90 deg` the symmetric cycle is unstable (two Floquet multipliers outside the unit
//! circle, [`crate::time::orbit`]) and the motion switches between mirror-image one-sided
//! oscillations about every 12 cycles, which is why [`EngineMeasures::cycle_bias_deg`] and
//! [`EngineMeasures::bias_switches`] are reported: the window mean of `beta_c` averages out.
//! Harmonic balance ([`crate::balance`]) predicts `sigma = 1.0713`, `w = 2.1566` at 45 deg (0.4 %
//! and 0.1 % from the run) and `sigma = 0.8918`, `w = 2.0164` at 90 deg, the paper's "sigma ~ 0.9,
//! w ~ 2", which the switching motion only matches on average.
//!
//! # Hazards
//!
//! - **Slow transients.** A cycle whose Floquet multipliers are close to the unit circle is
//!   approached slowly; a `t_end` too short for it reports an [`Outcome::Oscillation`] with a small
//!   `cycle_change`: look at the number, not only the label.
//! - **Coexisting attractors.** Which motion a run reaches depends on the start; mirror-image
//!   one-sided oscillations come in pairs.
//! - **Thresholds depend on the run length.** A run that has not diverged by `t_end` counts as
//!   bounded ([`crate::time::threshold`]).
//! - **Memory.** The projections of every step of the analysis window are kept (45 numbers a
//!   step).
//! - A relay loop that slides on `e = 0` is an error ([`Error::Numerical`]), not a result.

use std::ops::ControlFlow;

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::hybrid::{Control, HybridSettings};
use crate::ode::{OdeSettings, Tolerances};
use crate::time::element::{ElementMode, Model, Runner};
use crate::time::input::Disturbance;
use crate::time::measure::{
    analyse, section_crossings, Analysis, EngineMeasures, Outcome, StopEvents, Track,
    VehicleMeasures,
};
use crate::time::{check_state, dispatch, TimeLoop};

pub use crate::time::input::InitialState;

/// Tolerances, bounds and options of a simulation of the general loop, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimeSimSettings {
    /// Relative and absolute tolerance of the integration (keys `rtol`, `atol`; default both
    /// 1e-10: the states of a loop are of order 1e-3 and more in any motion worth measuring; the
    /// test `twelfth_order_default_tolerances_match_a_tight_reference` shows the 12th-order loop's
    /// measured oscillation unchanged to 4e-12 against rtol 1e-13, atol 1e-15, in 40 % fewer steps
    /// than with atol 1e-12).
    #[serde(flatten)]
    pub tolerances: Tolerances,
    /// Largest step, s (default 0.25).
    pub h_max: f64,
    /// Largest factor by which a step may exceed the last accepted one, `> 1` (default 1.1).
    ///
    /// Lightly damped fast modes (bending) make the error estimate of a step swing with the phase
    /// of their oscillation inside it. With the integrator's usual limit of 10, a step after a low
    /// estimate grows by 20-40 % and is then rejected: on the 12th-order vehicle loop of
    /// `benches/feedback.rs` (300 s), 3 230 rejected steps against 11 123 accepted ones. At 1.1
    /// the same run has 700 rejections and needs 15 % fewer evaluations of the right-hand side
    /// (175 521 against 205 971), with the same accuracy (the test
    /// `twelfth_order_default_tolerances_match_a_tight_reference`). Loops without such modes
    /// hardly change: the paper's loop at `beta_l` 90 deg (300 s) needs 2.9 % fewer evaluations,
    /// a saturation and a relay loop (200 s) 0.6 % and 0.8 % more. (At 1.05 the 12th-order run
    /// is 1-3 % faster still, but the saturation loop takes 8 % more steps.) A step grows by 10
    /// times in 25 steps.
    #[serde(default = "default_max_step_growth")]
    pub max_step_growth: f64,
    /// Largest number of integration steps (default 10 million).
    pub max_steps: usize,
    /// Largest number of events (default 1 million).
    pub max_events: usize,
    /// Fraction of the run, at its end, used for the analysis (in (0, 1], default 0.5).
    pub window_fraction: f64,
    /// Equilibrium threshold, relative to the loop's scale (default 1e-6; see
    /// [`crate::time::measure`]).
    pub equilibrium_tol: f64,
    /// Limit cycle: largest relative cycle-to-cycle change (default 1e-6).
    pub cycle_tol: f64,
    /// Divergence bound on `|e|`, input units; `None` (the default) takes the loop's own:
    /// 100 `beta_l` for the engine (the paper's bound on `|beta_c|`), 1e6 otherwise.
    #[serde(default)]
    pub e_limit: Option<f64>,
    /// Divergence bound on a vehicle's `|theta|`, degrees (default 45, the paper's).
    #[serde(default = "default_theta_limit_deg")]
    pub theta_limit_deg: f64,
    /// Sample interval of the recorded history, s; `None` records none (default).
    pub sample_dt: Option<f64>,
}

impl Default for TimeSimSettings {
    fn default() -> Self {
        Self {
            tolerances: Tolerances::new(1e-10, 1e-10),
            h_max: 0.25,
            max_step_growth: default_max_step_growth(),
            max_steps: 10_000_000,
            max_events: 1_000_000,
            window_fraction: 0.5,
            equilibrium_tol: 1e-6,
            cycle_tol: 1e-6,
            e_limit: None,
            theta_limit_deg: default_theta_limit_deg(),
            sample_dt: None,
        }
    }
}

fn default_max_step_growth() -> f64 {
    1.1
}

fn default_theta_limit_deg() -> f64 {
    45.0
}

/// Most samples [`simulate`] collects in memory (`t_end / sample_dt`); [`simulate_observed`]
/// streams them and has no such limit.
pub const MAX_COLLECTED_SAMPLES: f64 = 1e7;

impl TimeSimSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        if !(self.max_step_growth.is_finite() && self.max_step_growth > 1.0) {
            return Err(Error::invalid(
                "max_step_growth",
                self.max_step_growth,
                "must be a finite number > 1",
            ));
        }
        self.tolerances.validate()?;
        require_positive("h_max", self.h_max)?;
        if self.max_steps == 0 || self.max_steps > 100_000_000 {
            return Err(Error::invalid(
                "max_steps",
                self.max_steps as f64,
                "must be in [1, 1e8]",
            ));
        }
        if self.max_events == 0 || self.max_events > 100_000_000 {
            return Err(Error::invalid(
                "max_events",
                self.max_events as f64,
                "must be in [1, 1e8]",
            ));
        }
        let wf = self.window_fraction;
        if !(wf.is_finite() && wf > 0.0 && wf <= 1.0) {
            return Err(Error::invalid("window_fraction", wf, "must be in (0, 1]"));
        }
        require_positive("equilibrium_tol", self.equilibrium_tol)?;
        require_positive("cycle_tol", self.cycle_tol)?;
        if let Some(l) = self.e_limit {
            require_positive("e_limit", l)?;
        }
        require_positive("theta_limit_deg", self.theta_limit_deg)?;
        if let Some(dt) = self.sample_dt {
            require_positive("sample_dt", dt)?;
        }
        Ok(())
    }

    /// The divergence bound on `|e|` for `lp` (see [`TimeSimSettings::e_limit`]).
    fn e_limit_for(&self, lp: &TimeLoop) -> f64 {
        self.e_limit
            .unwrap_or_else(|| lp.beta_limit().map_or(1e6, |bl| 100.0 * bl))
    }

    /// The divergence bound on `|e|` of a run of `lp` that starts at `e0`: [`Self::e_limit_for`],
    /// and for a loop without the engine and no bound given at least `1e6 |e0|` (a start is never
    /// a divergence by itself, whatever the realisation's scale).
    fn e_limit_from(&self, lp: &TimeLoop, e0: f64) -> f64 {
        let l = self.e_limit_for(lp);
        if self.e_limit.is_none() && lp.beta_limit().is_none() && e0.is_finite() {
            l.max(1e6 * e0.abs())
        } else {
            l
        }
    }
}

impl TimeLoop {
    /// The default start of a run of a loop without a vehicle (the CLI's and Python's when no
    /// state is given): the element at rest, every linear state 0 but the first, `0.01 / max(1,
    /// |c_1|)` with `c_1` the first entry of `C` (so `|e(0)| <= 0.01` however the realisation is
    /// scaled: in the controllable canonical form of a high-order Padé delay `c_1` is near 1e16,
    /// and a first state of 0.01 put `e` at 1e14).
    pub fn default_start(&self) -> Vec<f64> {
        let mut x = vec![0.0; self.state_len()];
        if let Some(c) = self.linear.c.iter().next() {
            x[0] = 0.01 / c.abs().max(1.0);
        }
        x
    }
}

/// The outcome and the measured oscillation of a run (see [`crate::time::measure`]); what could
/// not be measured is `None`. Engine loops add the fields of [`EngineMeasures`], vehicle loops
/// those of [`VehicleMeasures`] (in JSON beside the others; absent for other loops).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeSimResult {
    /// What the loop does.
    pub outcome: Outcome,
    /// Fundamental amplitude of `e` over whole cycles, input units.
    pub amplitude: Option<f64>,
    /// Half the peak-to-peak of `e` over the window.
    pub peak: Option<f64>,
    /// Frequency, rad/s.
    pub w: Option<f64>,
    /// Period, s.
    pub period: Option<f64>,
    /// Mean of `e` over the measured cycles (or the window).
    pub bias: Option<f64>,
    /// Fundamental amplitude of the element output `u` over the measured cycles.
    pub output_amplitude: Option<f64>,
    /// Phase of the fundamental of `u` relative to that of `e`, rad.
    pub output_phase: Option<f64>,
    /// Events per period over the measured cycles.
    pub events_per_period: Option<f64>,
    /// Events over the run.
    pub events: usize,
    /// Accepted integration steps.
    pub steps: usize,
    /// Whole cycles measured.
    pub cycles: usize,
    /// Largest relative cycle-to-cycle change of the last three pairs of crossings.
    pub cycle_change: Option<f64>,
    /// Spread `(max - min) / mean` of the per-cycle half peak-to-peak of `e`.
    pub steadiness: Option<f64>,
    /// Time the run ended (`t_end` or the divergence time), s.
    pub t_final: f64,
    /// Start of the analysis window, s.
    pub window_start: f64,
    /// The engine's quantities (engine loops).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub engine: Option<EngineMeasures>,
    /// The vehicle's quantities (vehicle loops).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleMeasures>,
}

impl TimeSimResult {
    /// The engine's `sigma` (fundamental of `beta_c` over `beta_l`), for engine loops.
    pub fn sigma(&self) -> Option<f64> {
        self.engine.and_then(|e| e.sigma)
    }
}

/// A sample of the time history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeSample {
    /// Time, s.
    pub t: f64,
    /// `e`, the element's input (`beta_c` for the engine).
    pub e: f64,
    /// `u`, the element's output.
    pub u: f64,
    /// The state vector (linear states, then element states; names in
    /// [`TimeLoop::state_names`]).
    pub state: Vec<f64>,
    /// The element's mode.
    pub mode: ElementMode,
}

impl TimeSample {
    /// Whether the engine rests on a stop.
    pub fn on_stop(&self) -> bool {
        self.mode.on_engine_stop()
    }
}

/// A crossing of the section `e' = 0` falling.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoopCrossing {
    /// Time, s.
    pub t: f64,
    /// The state vector there.
    pub state: Vec<f64>,
}

/// The result of [`simulate`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeSimulation {
    /// The summary.
    pub result: TimeSimResult,
    /// Samples every `sample_dt` and on both sides of every event (empty unless asked for, and
    /// empty from [`simulate_observed`], which passes them on instead).
    pub history: Vec<TimeSample>,
    /// The final state vector.
    pub final_state: Vec<f64>,
    /// Every crossing of the section over the run (the starting guesses of
    /// [`crate::time::orbit`]).
    pub crossings: Vec<LoopCrossing>,
}

/// The integrator and event settings of a run.
pub(crate) fn hybrid_settings(s: &TimeSimSettings) -> HybridSettings {
    HybridSettings {
        ode: OdeSettings {
            tolerances: s.tolerances,
            h_max: s.h_max,
            max_steps: s.max_steps,
            max_growth: s.max_step_growth,
            ..OdeSettings::default()
        },
        max_events: s.max_events,
        ..HybridSettings::default()
    }
}

/// Checks a start state; for the engine, `|beta| <= beta_l` (a start a rounding beyond is put on
/// the stop).
pub(crate) fn start_state<const N: usize>(
    model: &Model<N>,
    lp: &TimeLoop,
    v: &[f64],
) -> Result<[f64; N]> {
    check_state("initial", v, lp.state_len())?;
    let mut y = model.pack(v);
    if model.beta_limit > 0.0 {
        let bl = model.beta_limit;
        let b = y[N - 2];
        if b.abs() > bl * (1.0 + 1e-12) {
            return Err(Error::invalid(
                "beta (initial state)",
                b,
                format!("must satisfy |beta| <= beta_limit = {bl}"),
            ));
        }
        y[N - 2] = b.clamp(-bl, bl);
    }
    Ok(y)
}

/// Runs one simulation of the loop from `initial` (linear states, then element states; see
/// [`TimeLoop::element_states`]) over `[0, t_end]`, without a disturbance
/// ([`simulate_observed`] has the details).
///
/// ```
/// use dfstab::lti::StateSpace;
/// use dfstab::nonlinearity::Element;
/// use dfstab::time::measure::Outcome;
/// use dfstab::statics::StaticNonlinearity;
/// use dfstab::tf::Tf;
/// use dfstab::poly::Poly;
/// use dfstab::time::{sim::{simulate, TimeSimSettings}, TimeLoop};
/// // L = 10 / (s (s + 1) (s + 2)) with a unit saturation: a stable limit cycle near w = sqrt(2).
/// let tf = Tf::new(Poly::new(vec![10.0]), Poly::new(vec![0.0, 2.0, 3.0, 1.0]))?;
/// let sat = StaticNonlinearity::Saturation { slope: 1.0, breakpoint: 1.0 };
/// let lp = TimeLoop::new(StateSpace::from_tf(&tf)?, Element::Static { element: sat })?;
/// let run = simulate(&lp, &[0.1, 0.0, 0.0], 200.0, &TimeSimSettings::default())?;
/// assert_eq!(run.result.outcome, Outcome::LimitCycle);
/// assert!((run.result.w.unwrap() - 2f64.sqrt()).abs() < 0.05);
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Those of [`simulate_observed`]; more than [`MAX_COLLECTED_SAMPLES`] samples.
pub fn simulate(
    lp: &TimeLoop,
    initial: &[f64],
    t_end: f64,
    settings: &TimeSimSettings,
) -> Result<TimeSimulation> {
    simulate_disturbed(lp, initial, &Disturbance::None, t_end, settings)
}

/// [`simulate`] with a disturbance ([`crate::time::input`]), the samples collected.
///
/// ```
/// use dfstab::feedback::Loop;
/// use dfstab::time::input::{Disturbance, InitialState};
/// use dfstab::time::measure::Outcome;
/// use dfstab::time::sim::{simulate_disturbed, TimeSimSettings};
/// use dfstab::vehicle::Vehicle;
/// // The paper's loop at a0 = 10, a1 = 14.29 (mu = 0.7), wn = 2, xi = 0.7: linearly stable, so a
/// // programmed-attitude pulse of 1 deg for 2 s dies out.
/// let tl = Loop::lester(&Vehicle::max_q(), 10.0, 10.0 / 0.7, 0.7, 2.0, 90.0)?.time_loop()?;
/// let x0 = InitialState::default().to_state(&tl)?;
/// let pulse = Disturbance::AttitudePulse { deg: 1.0, seconds: 2.0 };
/// let run = simulate_disturbed(&tl, &x0, &pulse, 300.0, &TimeSimSettings::default())?;
/// assert_eq!(run.result.outcome, Outcome::Equilibrium);
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Those of [`simulate_observed`]; more than [`MAX_COLLECTED_SAMPLES`] samples.
pub fn simulate_disturbed(
    lp: &TimeLoop,
    initial: &[f64],
    disturbance: &Disturbance,
    t_end: f64,
    settings: &TimeSimSettings,
) -> Result<TimeSimulation> {
    if let Some(dt) = settings.sample_dt {
        require_positive("t_end", t_end)?;
        require_positive("sample_dt", dt)?;
        if t_end / dt > MAX_COLLECTED_SAMPLES {
            return Err(Error::invalid(
                "sample_dt",
                dt,
                format!(
                    "gives more than {MAX_COLLECTED_SAMPLES:e} samples for t_end = {t_end} \
                     (stream them with simulate_observed)"
                ),
            ));
        }
    }
    let mut history = Vec::new();
    let mut sim = simulate_observed(lp, initial, disturbance, t_end, settings, &mut |s| {
        history.push(s.clone());
        ControlFlow::Continue(())
    })?;
    sim.history = history;
    Ok(sim)
}

/// One simulation of the loop from `initial` with `disturbance` over `[0, t_end]` (see the
/// module docs), the time history passed to `on_sample` as it is produced (memory does not grow
/// with the number of samples). `on_sample` returning [`ControlFlow::Break`] ends the run at the
/// current step (to stop on a write error or an interrupt); the summary then describes the run
/// up to that time.
///
/// # Errors
///
/// A wrong state length, non-finite entries, an engine beyond its stops, a vehicle's attitude
/// beyond `theta_limit_deg` (`theta0_deg`), a non-positive `t_end`, bad settings or a bad
/// disturbance ([`Error::InvalidParameter`]); integrator failures (step budget), too many events,
/// chattering or relay sliding ([`Error::NoConvergence`], [`Error::Numerical`]).
pub fn simulate_observed(
    lp: &TimeLoop,
    initial: &[f64],
    disturbance: &Disturbance,
    t_end: f64,
    settings: &TimeSimSettings,
    on_sample: &mut dyn FnMut(&TimeSample) -> ControlFlow<()>,
) -> Result<TimeSimulation> {
    require_positive("t_end", t_end)?;
    settings.validate()?;
    dispatch!(
        lp.integration_order(),
        simulate_n(lp, initial, disturbance, t_end, settings, on_sample)
    )
}

/// The history's bookkeeping (see the module docs).
struct History<'a> {
    dt: Option<f64>,
    next: usize,
    sink: &'a mut dyn FnMut(&TimeSample) -> ControlFlow<()>,
    samples: usize,
    last_t: f64,
    stopped: bool,
    /// The last piece ended at an event (its state after the event is sampled next).
    after_event: bool,
}

impl History<'_> {
    fn emit(&mut self, s: TimeSample) {
        self.samples += 1;
        self.last_t = s.t;
        if !self.stopped && (self.sink)(&s).is_break() {
            self.stopped = true;
        }
    }
}

fn simulate_n<const N: usize>(
    lp: &TimeLoop,
    initial: &[f64],
    disturbance: &Disturbance,
    t_end: f64,
    s: &TimeSimSettings,
    on_sample: &mut dyn FnMut(&TimeSample) -> ControlFlow<()>,
) -> Result<TimeSimulation> {
    let segments = disturbance.segments(lp, t_end)?;
    let models: Vec<Model<N>> = segments
        .iter()
        .map(|g| Model::with_input(lp, &g.fx, g.fe))
        .collect();
    let first = &models[0];
    let mut y = start_state(first, lp, initial)?;
    let theta_limit = s.theta_limit_deg.to_radians();
    if let Some(i) = first.theta {
        if y[i].abs() > theta_limit {
            return Err(Error::invalid(
                "theta0_deg",
                y[i].to_degrees(),
                format!(
                    "must satisfy |theta0| <= theta_limit_deg = {}",
                    s.theta_limit_deg
                ),
            ));
        }
    }
    let e_limit = s.e_limit_from(lp, first.e(&y));
    let default_start = t_end * (1.0 - s.window_fraction);
    let dist_end = disturbance.end();
    let window_start = if dist_end < t_end {
        default_start.max(dist_end)
    } else {
        default_start
    };
    let hs = hybrid_settings(s);
    let mut tracks: Vec<Track> = Vec::new();
    let mut crossings: Vec<(f64, [f64; N])> = Vec::new();
    let mut prev_g = None;
    let mut diverged = false;
    let mut e_scale: f64 = first.e(&y).abs();
    let mut range = [0.0f64; N];
    let mut hist = History {
        dt: s.sample_dt,
        next: 0,
        sink: on_sample,
        samples: 0,
        last_t: f64::NEG_INFINITY,
        stopped: false,
        after_event: false,
    };
    let bl = first.beta_limit;
    let sample = |model: &Model<N>, t: f64, y: &[f64; N], mode: ElementMode| {
        let mut y = *y;
        if bl > 0.0 {
            y[N - 2] = y[N - 2].clamp(-bl, bl);
        }
        TimeSample {
            t,
            e: model.e(&y),
            u: model.output(mode, &y),
            state: model.unpack(&y),
            mode,
        }
    };
    let (mut steps, mut ev) = (0usize, StopEvents::default());
    let mut events: Vec<f64> = Vec::new();
    let mut t_final = 0.0;
    let mut last_mode = ElementMode::Inner;
    // A delayed run's history, carried across the disturbance's segments.
    let mut carried = None;
    for (seg, model) in segments.iter().zip(&models) {
        let mut runner = Runner::continuing(model, seg.t0, y, hs, carried.take())?;
        runner.run(seg.t1, |p| {
            let st = p.step;
            let cut = p.t1 < st.t1;
            let y1 = if cut { st.eval(p.t1) } else { st.y1 };
            if let Some(dt) = hist.dt {
                let start = hist.samples == 0;
                if hist.after_event || start {
                    // The state just after an event (or the start).
                    hist.emit(sample(model, p.t0, &st.y0, p.mode));
                }
                loop {
                    let ts = hist.next as f64 * dt;
                    if ts >= p.t1 {
                        break;
                    }
                    #[allow(clippy::float_cmp)]
                    let at_start = ts == p.t0;
                    if ts > p.t0 || (at_start && !(hist.after_event || start)) {
                        hist.emit(sample(model, ts, &st.eval(ts), p.mode));
                    }
                    hist.next += 1;
                }
                if cut {
                    // The state just before the event.
                    hist.emit(sample(model, p.t1, &y1, p.mode));
                }
                hist.after_event = cut;
            }
            last_mode = p.mode;
            // Before the window only the section's projections are needed.
            let in_window = p.t1 > window_start;
            let track = if in_window {
                Track::of(model, p)
            } else {
                Track::for_section(model, p)
            };
            section_crossings(model, p, &track, &mut prev_g, &mut crossings);
            if in_window {
                tracks.push(track);
                // Every slot (the unused ones stay 0).
                for (r, v) in range.iter_mut().zip(&y1) {
                    *r = r.max(v.abs());
                }
            }
            let e1 = model.e(&y1);
            e_scale = e_scale.max(e1.abs());
            let theta_ok = model.theta.is_none_or(|i| y1[i].abs() <= theta_limit);
            if !(e1.abs() <= e_limit && theta_ok && y1.iter().all(|v| v.is_finite())) {
                diverged = true;
                return Control::Stop;
            }
            if hist.stopped {
                return Control::Stop;
            }
            Control::Continue
        })?;
        y = runner.state();
        t_final = runner.t();
        steps += runner.steps();
        let e = runner.stop_events();
        ev.impacts += e.impacts;
        ev.touches += e.touches;
        ev.releases += e.releases;
        events.extend(runner.event_times());
        carried = runner.into_delay_state();
        if diverged || hist.stopped {
            break;
        }
    }
    let last = models.last().unwrap_or(first);
    if hist.dt.is_some() && (hist.samples == 0 || hist.last_t < t_final) {
        hist.emit(sample(last, t_final, &y, last_mode));
    }
    let a = if diverged {
        Analysis::blank(last, Outcome::Diverged, ev)
    } else {
        analyse(
            last,
            &tracks,
            &crossings,
            &events,
            &range,
            (s.equilibrium_tol, s.cycle_tol),
            e_scale,
            window_start,
            t_final,
            ev,
        )
    };
    let result = TimeSimResult {
        outcome: a.outcome,
        amplitude: a.amplitude,
        peak: a.peak,
        w: a.w,
        period: a.period,
        bias: a.bias,
        output_amplitude: a.output_amplitude,
        output_phase: a.output_phase,
        events_per_period: a.events_per_period,
        events: events.len(),
        steps,
        cycles: a.cycles,
        cycle_change: a.cycle_change,
        steadiness: a.steadiness,
        t_final,
        window_start,
        engine: a.engine,
        vehicle: a.vehicle,
    };
    Ok(TimeSimulation {
        result,
        history: Vec::new(),
        final_state: last.unpack(&y),
        crossings: crossings
            .iter()
            .map(|(t, y)| LoopCrossing {
                t: *t,
                state: last.unpack(y),
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feedback::Loop;
    use crate::vehicle::Vehicle;

    /// [`simulate_n`] at one capacity.
    type RunAt = fn(
        &TimeLoop,
        &[f64],
        &Disturbance,
        f64,
        &TimeSimSettings,
        &mut dyn FnMut(&TimeSample) -> ControlFlow<()>,
    ) -> Result<TimeSimulation>;

    /// The capacity of the integration array does not change a bit of a run (the error norm
    /// averages over the norm capacity, [`crate::time`]'s *Capacity*): the paper's loop (5
    /// states, run at capacity 5, formerly at 8) at capacities 5, 8 and 16, at both stop angles (touches only at 45 deg; impacts, dwells and the switching
    /// motion at 90 deg), and the same result as the dispatched run.
    #[test]
    fn capacity_leaves_every_bit_of_a_run() {
        for bl in [45.0, 90.0] {
            let tl = Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, bl)
                .unwrap()
                .time_loop()
                .unwrap();
            let x0 = InitialState {
                theta_deg: 5.0,
                ..Default::default()
            }
            .to_state(&tl)
            .unwrap();
            let s = TimeSimSettings {
                sample_dt: Some(0.7),
                ..TimeSimSettings::default()
            };
            let run = |f: RunAt| {
                let mut h = Vec::new();
                let mut sim = f(&tl, &x0, &Disturbance::None, 100.0, &s, &mut |x| {
                    h.push(x.clone());
                    ControlFlow::Continue(())
                })
                .unwrap();
                sim.history = h;
                sim
            };
            let c5 = run(simulate_n::<5>);
            assert!(c5.result.events > 10 && c5.history.len() > 100);
            let bits = |r: &TimeSimulation| -> Vec<u64> {
                let mut v: Vec<u64> = r.final_state.iter().map(|x| x.to_bits()).collect();
                v.extend(
                    r.history
                        .iter()
                        .flat_map(|h| h.state.iter().map(|x| x.to_bits())),
                );
                v.extend(r.crossings.iter().map(|c| c.t.to_bits()));
                v.extend(
                    [r.result.amplitude, r.result.w, r.result.sigma()]
                        .iter()
                        .map(|x| x.unwrap().to_bits()),
                );
                v
            };
            for other in [run(simulate_n::<8>), run(simulate_n::<16>)] {
                assert_eq!(other.result, c5.result, "beta_l {bl}");
                assert_eq!(bits(&other), bits(&c5), "beta_l {bl}");
            }
            let dispatched = simulate(&tl, &x0, 100.0, &s).unwrap();
            assert_eq!(bits(&dispatched), bits(&c5));
        }
    }

    /// The steps before the analysis window keep only the section's projections
    /// (`Track::for_section`): the section crossings of the whole run are the same bit for bit
    /// as with every step fully projected (a window of the whole run), for the paper's loop at
    /// both stop angles and a loop without stops (a saturation, which takes the full track).
    #[test]
    fn the_section_before_the_window_is_bit_identical() {
        let lester = |bl| {
            Loop::lester(&Vehicle::max_q(), 20.0, 35.0, 0.4, 2.0, bl)
                .unwrap()
                .time_loop()
                .unwrap()
        };
        let saturated = {
            let l = crate::tf::Tf::new(
                crate::poly::Poly::new(vec![10.0]),
                crate::poly::Poly::new(vec![0.0, 2.0, 3.0, 1.0]),
            )
            .unwrap();
            let element = crate::nonlinearity::Element::Static {
                element: crate::statics::StaticNonlinearity::Saturation {
                    slope: 1.0,
                    breakpoint: 1.0,
                },
            };
            TimeLoop::new(crate::lti::StateSpace::from_tf(&l).unwrap(), element).unwrap()
        };
        for tl in [lester(45.0), lester(90.0), saturated] {
            let x0 = if tl.state_len() == 3 {
                vec![0.1, 0.0, 0.0]
            } else {
                InitialState {
                    theta_deg: 5.0,
                    ..Default::default()
                }
                .to_state(&tl)
                .unwrap()
            };
            let bits = |wf: f64| -> Vec<u64> {
                let s = TimeSimSettings {
                    window_fraction: wf,
                    ..TimeSimSettings::default()
                };
                let r = simulate(&tl, &x0, 150.0, &s).unwrap();
                r.crossings
                    .iter()
                    .flat_map(|c| std::iter::once(c.t).chain(c.state.iter().copied()))
                    .map(f64::to_bits)
                    .collect()
            };
            let (half, whole) = (bits(0.5), bits(1.0));
            assert!(half.len() > 50, "{} numbers", half.len());
            assert_eq!(half, whole);
        }
    }
}
