//! The oracle's runs: results, the recorder (samples, Poincaré crossings, stored pieces) and
//! the simulation drivers.

use super::measure::analyse;
use super::*;

/// Most samples [`simulate`] collects in memory (`t_end / sample_dt`); [`simulate_observed`]
/// streams them and has no such limit.
pub const MAX_COLLECTED_SAMPLES: f64 = 1e7;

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
pub(super) struct Recorder<'a> {
    pub(super) sample_dt: Option<f64>,
    pub(super) next_sample: usize,
    /// Where every history sample goes ([`simulate_observed`]).
    pub(super) sink: &'a mut dyn FnMut(&Sample) -> ControlFlow<()>,
    /// Samples passed to `sink` so far, and the time of the last one.
    pub(super) samples: usize,
    pub(super) last_sample_t: f64,
    /// The sink asked to stop.
    pub(super) stopped: bool,
    pub(super) window_start: f64,
    pub(super) pieces: Vec<Stored>,
    pub(super) crossings: Vec<SectionCrossing>,
    pub(super) theta_limit: f64,
    pub(super) beta_c_limit: f64,
    pub(super) diverged: Option<f64>,
    pub(super) prev_cut: bool,
}

/// Sub-intervals per piece for the section search.
pub(super) const SECTION_SAMPLES: usize = 4;

/// A history sample; `beta` is clamped to the stops (the interpolant can exceed them by rounding
/// just before an arrival, since located events lie just past the crossing).
pub(super) fn sample(sys: &LoopSystem, t: f64, y: &[f64; 5], on_stop: bool) -> Sample {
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
            tolerances: Tolerances::new(s.rtol, s.atol),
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
