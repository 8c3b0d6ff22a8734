//! Simulation of the general loop, outcome detection and measurement of the settled oscillation.
//!
//! # Method
//!
//! [`simulate`] integrates a [`TimeLoop`] from a state vector (linear states, then element states)
//! with DOP853 and the events of [`crate::time::element`] (the engine through
//! [`crate::hybrid::HybridDriver`]), and analyses the last `window_fraction` of the run with the
//! rules of [`crate::simulate`], with `e` (the element's input) in the place of `beta_c`:
//!
//! - The Poincaré section is `e' = 0` falling (a maximum of `e`), located on the dense output by
//!   Brent; a jump of `e'` from positive to non-positive at an event (a relay switch with
//!   `C B != 0`) also counts, at the event.
//! - **Diverged**: `|e| > e_limit` or a non-finite state at a step end (the run stops there).
//! - **Equilibrium**: half the peak-to-peak of `e` over the window at most `equilibrium_tol` times
//!   the largest `|e|` seen at a step end over the run, or a decaying oscillation (per-cycle
//!   amplitudes falling over the last cycles, the last below half the first; without cycles, the
//!   variation of the window's second half below half that of its first half).
//! - **Limit cycle**: at least [`MIN_CYCLES`] whole cycles and a cycle-to-cycle change at most
//!   `cycle_tol` over each of the last three pairs of section crossings: the largest change of a
//!   state component divided by that component's largest magnitude over the window, and
//!   the relative change of the period.
//! - **Oscillation**: anything else that stays bounded.
//!
//! Over the whole cycles of the window (`K` cycles between the first and the last crossing):
//! `w = 2 pi K / (t_K - t_0)`, and by 8-point Gauss–Legendre quadrature on the dense output of
//! every step the fundamental of `e` (`amplitude`, input units) and of `u` (`output_amplitude`, and
//! its phase relative to `e`: the measured describing function is
//! `output_amplitude / amplitude * exp(j output_phase)`), the mean of `e` (`bias`), and `peak`
//! (half the peak-to-peak of `e`, extremes refined by golden-section search). Only the projections
//! `e(t)` and the element states of each step are kept (37 numbers a step), so long runs of large
//! loops stay small.
//!
//! # Hazards
//!
//! The hazards of [`crate::simulate`] apply (slow transients, coexisting attractors). A relay
//! loop that slides on `e = 0` is an error ([`Error::Numerical`]), not a result.

use std::f64::consts::PI;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::hybrid::{Control, HybridSettings};
use crate::ode::{brent_root, DenseStep, OdeSettings};
use crate::simulate::{golden_max, Outcome, GL_W, GL_X, MIN_CYCLES};
use crate::time::element::{ElementMode, Model, Runner, Seg};
use crate::time::{check_state, dispatch, TimeLoop};

/// Tolerances, bounds and options of a simulation of the general loop, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TimeSimSettings {
    /// Relative tolerance of the integration (default 1e-10).
    pub rtol: f64,
    /// Absolute tolerance (default 1e-10: the states of a loop are of order 1e-3 and more in any
    /// motion worth measuring; the test `twelfth_order_default_tolerances_match_a_tight_reference`
    /// shows the 12th-order loop's measured oscillation unchanged to 4e-12 against rtol 1e-13,
    /// atol 1e-15, in 40 % fewer steps than with atol 1e-12).
    pub atol: f64,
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
    /// Equilibrium threshold, relative to the largest `|e|` of the run (default 1e-6).
    pub equilibrium_tol: f64,
    /// Limit cycle: largest relative cycle-to-cycle change (default 1e-6).
    pub cycle_tol: f64,
    /// Divergence bound on `|e|`, input units (default 1e6).
    pub e_limit: f64,
    /// Sample interval of the recorded history, s; `None` records none (default).
    pub sample_dt: Option<f64>,
}

impl Default for TimeSimSettings {
    fn default() -> Self {
        Self {
            rtol: 1e-10,
            atol: 1e-10,
            h_max: 0.25,
            max_step_growth: default_max_step_growth(),
            max_steps: 10_000_000,
            max_events: 1_000_000,
            window_fraction: 0.5,
            equilibrium_tol: 1e-6,
            cycle_tol: 1e-6,
            e_limit: 1e6,
            sample_dt: None,
        }
    }
}

fn default_max_step_growth() -> f64 {
    1.1
}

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
        if !(self.rtol.is_finite() && (1e-14..1e-2).contains(&self.rtol)) {
            return Err(Error::invalid(
                "rtol",
                self.rtol,
                "must be in [1e-14, 1e-2)",
            ));
        }
        require_positive("atol", self.atol)?;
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
        require_positive("e_limit", self.e_limit)?;
        if let Some(dt) = self.sample_dt {
            require_positive("sample_dt", dt)?;
        }
        Ok(())
    }
}

/// The outcome and the measured oscillation of a run (see the module docs); what could not be
/// measured is `None`.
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
}

/// A sample of the time history.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeSample {
    /// Time, s.
    pub t: f64,
    /// `e`, the element's input.
    pub e: f64,
    /// `u`, the element's output.
    pub u: f64,
    /// The state vector (linear states, then element states).
    pub state: Vec<f64>,
    /// The element's mode.
    pub mode: ElementMode,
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
    /// Samples every `sample_dt` (empty unless asked for).
    pub history: Vec<TimeSample>,
    /// The final state vector.
    pub final_state: Vec<f64>,
    /// Every crossing of the section over the run (the starting guesses of
    /// [`crate::time::orbit`]).
    pub crossings: Vec<LoopCrossing>,
}

/// A kept piece: its mode and the projections `(e, -C A x, s0, s1)` of its step.
pub(crate) struct Track {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) p: DenseStep<4>,
}

impl Track {
    pub(crate) fn of<const N: usize>(model: &Model<N>, s: &Seg<N>) -> Self {
        let st = s.step;
        let proj = |y: &[f64; N]| [model.e(y), model.ca_x(y), y[N - 2], y[N - 1]];
        let mut coef = [[0.0; 4]; 7];
        for (k, c) in coef.iter_mut().enumerate() {
            *c = proj(&st.coef[k]);
        }
        Track {
            t0: s.t0,
            t1: s.t1,
            mode: s.mode,
            p: DenseStep {
                t0: st.t0,
                t1: st.t1,
                y0: proj(&st.y0),
                y1: proj(&st.y1),
                coef,
            },
        }
    }

    fn e(&self, t: f64) -> f64 {
        self.p.eval_component(t, 0)
    }

    /// `e'` at `t` (from the projections: no full state needed; one evaluation of all four gives
    /// each the bits of [`DenseStep::eval_component`]).
    fn e_dot<const N: usize>(&self, model: &Model<N>, t: f64) -> f64 {
        let [e, ca_x, s, _] = self.p.eval(t);
        model.e_dot_of(self.mode, ca_x, e, s)
    }
}

/// The kept pieces (in time order) that overlap `[ta, tb]`.
fn overlapping(tracks: &[Track], ta: f64, tb: f64) -> &[Track] {
    let i0 = tracks.partition_point(|p| p.t1 < ta);
    let i1 = tracks.partition_point(|p| p.t0 <= tb);
    &tracks[i0..i1.max(i0)]
}

/// Largest and smallest `e` over `[ta, tb]`: samples, then golden-section search around the best.
pub(crate) fn e_range(tracks: &[Track], ta: f64, tb: f64) -> Option<(f64, f64)> {
    const M: usize = 4;
    let mut hi: Option<(f64, usize, f64, f64)> = None;
    let mut lo: Option<(f64, usize, f64, f64)> = None;
    let tr = overlapping(tracks, ta, tb);
    for (i, p) in tr.iter().enumerate() {
        let (a, b) = (p.t0.max(ta), p.t1.min(tb));
        if b < a {
            continue;
        }
        let h = (b - a) / M as f64;
        for k in 0..=M {
            let t = if k == M { b } else { a + h * k as f64 };
            let v = p.e(t);
            let win = ((t - h).max(a), (t + h).min(b));
            if hi.is_none_or(|m| v > m.0) {
                hi = Some((v, i, win.0, win.1));
            }
            if lo.is_none_or(|m| v < m.0) {
                lo = Some((v, i, win.0, win.1));
            }
        }
    }
    let (vh, ih, ah, bh) = hi?;
    let (vl, il, al, bl) = lo?;
    let top = vh.max(golden_max(|t| tr[ih].e(t), ah, bh));
    let bottom = vl.min(-golden_max(|t| -tr[il].e(t), al, bl));
    Some((top, bottom))
}

/// Over `[ta, tb]`: `(int e, int e exp(-j w (t - ta)), int u exp(-j w (t - ta)))` by 8-point
/// Gauss–Legendre on every piece (the harmonic terms are skipped when `w = 0`).
pub(crate) fn fundamentals<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    ta: f64,
    tb: f64,
    w: f64,
) -> (f64, Complex64, Complex64) {
    let (mut i0, mut ie, mut iu) = (0.0, Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    for p in overlapping(tracks, ta, tb) {
        let (a, b) = (p.t0.max(ta), p.t1.min(tb));
        if b <= a {
            continue;
        }
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        for q in 0..4 {
            for sg in [-1.0, 1.0] {
                let t = m + sg * h * GL_X[q];
                let wt = h * GL_W[q];
                let [e, _, s, _] = p.p.eval(t);
                i0 += wt * e;
                if w != 0.0 {
                    let u = model.output_of(p.mode, e, s);
                    let (sn, cn) = (w * (t - ta)).sin_cos();
                    let z = Complex64::new(cn, -sn) * wt;
                    ie += z * e;
                    iu += z * u;
                }
            }
        }
    }
    (i0, ie, iu)
}

/// Sub-intervals per piece for the section search.
const SECTION_SAMPLES: usize = 4;

/// Appends the crossings of `e' = 0` falling inside the piece (its start excluded, except for a
/// jump of `e'` from `prev > 0` at the end of the previous piece to `<= 0` at this start).
/// `prev` is updated to the value at the piece's end.
pub(crate) fn section_crossings<const N: usize>(
    model: &Model<N>,
    s: &Seg<N>,
    track: &Track,
    prev: &mut Option<f64>,
    out: &mut Vec<(f64, [f64; N])>,
) {
    let st = s.step;
    let g = |t: f64| track.e_dot(model, t);
    let mut ta = s.t0;
    let mut ga = model.e_dot(s.mode, &st.y0);
    // A piece that starts its step (not the rest of a cut step) follows an event or a step end.
    #[allow(clippy::float_cmp)]
    let starts_step = s.t0 == st.t0;
    if starts_step && prev.is_some_and(|p| p > 0.0) && ga <= 0.0 {
        out.push((s.t0, st.y0));
    }
    let cut = s.t1 < st.t1;
    let m = SECTION_SAMPLES;
    for k in 1..=m {
        let (tb, gb) = if k == m && !cut {
            (st.t1, model.e_dot(s.mode, &st.y1))
        } else {
            let tb = s.t0 + (s.t1 - s.t0) * k as f64 / m as f64;
            (tb, g(tb))
        };
        if ga > 0.0 && gb <= 0.0 {
            let tc = brent_root(g, ta, tb, ga, gb);
            out.push((tc, st.eval(tc)));
        }
        ta = tb;
        ga = gb;
    }
    *prev = Some(ga);
}

/// The integrator and event settings of a run.
pub(crate) fn hybrid_settings(s: &TimeSimSettings) -> HybridSettings {
    HybridSettings {
        ode: OdeSettings {
            rtol: s.rtol,
            atol: s.atol,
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
/// [`TimeLoop::element_states`]) over `[0, t_end]` (see the module docs).
///
/// ```
/// use dfstab::lti::StateSpace;
/// use dfstab::nonlinearity::Element;
/// use dfstab::simulate::Outcome;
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
/// A wrong state length, non-finite entries, a non-positive `t_end`, bad settings
/// ([`Error::InvalidParameter`]); integrator failures (step budget), too many events, chattering
/// or relay sliding ([`Error::NoConvergence`], [`Error::Numerical`]).
pub fn simulate(
    lp: &TimeLoop,
    initial: &[f64],
    t_end: f64,
    settings: &TimeSimSettings,
) -> Result<TimeSimulation> {
    require_positive("t_end", t_end)?;
    settings.validate()?;
    if let Some(dt) = settings.sample_dt {
        if t_end / dt > 1e7 {
            return Err(Error::invalid(
                "sample_dt",
                dt,
                format!("gives more than 1e7 samples for t_end = {t_end}"),
            ));
        }
    }
    dispatch!(lp.order(), simulate_n(lp, initial, t_end, settings))
}

fn simulate_n<const N: usize>(
    lp: &TimeLoop,
    initial: &[f64],
    t_end: f64,
    s: &TimeSimSettings,
) -> Result<TimeSimulation> {
    let model = Model::<N>::new(lp);
    let y0 = start_state(&model, lp, initial)?;
    let window_start = t_end * (1.0 - s.window_fraction);
    let mut runner = Runner::new(&model, 0.0, y0, hybrid_settings(s))?;
    let mut tracks: Vec<Track> = Vec::new();
    let mut crossings: Vec<(f64, [f64; N])> = Vec::new();
    let mut history = Vec::new();
    let mut next_sample = 0usize;
    let mut prev_g = None;
    let mut diverged = false;
    let mut e_scale: f64 = model.e(&y0).abs();
    let mut range = [0.0f64; N];
    let sample = |t: f64, y: &[f64; N], mode: ElementMode| TimeSample {
        t,
        e: model.e(y),
        u: model.output(mode, y),
        state: model.unpack(y),
        mode,
    };
    runner.run(t_end, |seg| {
        let st = seg.step;
        if let Some(dt) = s.sample_dt {
            loop {
                let t = next_sample as f64 * dt;
                if t > seg.t1 || t > t_end {
                    break;
                }
                if t >= seg.t0 {
                    history.push(sample(t, &st.eval(t), seg.mode));
                }
                next_sample += 1;
            }
        }
        let track = Track::of(&model, seg);
        section_crossings(&model, seg, &track, &mut prev_g, &mut crossings);
        let y1 = if seg.t1 < st.t1 {
            st.eval(seg.t1)
        } else {
            st.y1
        };
        if seg.t1 > window_start {
            tracks.push(track);
            for k in model.active() {
                range[k] = range[k].max(y1[k].abs());
            }
        }
        let e1 = model.e(&y1);
        e_scale = e_scale.max(e1.abs());
        if !(e1.abs() <= s.e_limit && model.active().all(|k| y1[k].is_finite())) {
            diverged = true;
            return Control::Stop;
        }
        Control::Continue
    })?;
    let t_final = runner.t();
    let events = runner.event_times();
    let mut result = if diverged {
        blank(Outcome::Diverged, t_final, window_start)
    } else {
        analyse(
            &model,
            &tracks,
            &crossings,
            &events,
            &range,
            s,
            e_scale,
            window_start,
            t_final,
        )
    };
    result.steps = runner.steps();
    result.events = events.len();
    let y = runner.state();
    Ok(TimeSimulation {
        result,
        history,
        final_state: model.unpack(&y),
        crossings: crossings
            .iter()
            .map(|(t, y)| LoopCrossing {
                t: *t,
                state: model.unpack(y),
            })
            .collect(),
    })
}

fn blank(outcome: Outcome, t_final: f64, window_start: f64) -> TimeSimResult {
    TimeSimResult {
        outcome,
        amplitude: None,
        peak: None,
        w: None,
        period: None,
        bias: None,
        output_amplitude: None,
        output_phase: None,
        events_per_period: None,
        events: 0,
        steps: 0,
        cycles: 0,
        cycle_change: None,
        steadiness: None,
        t_final,
        window_start,
    }
}

/// The fundamental measurement over `[ta, tb]` holding `cycles` whole cycles: `(w, amplitude of
/// e, mean of e, amplitude of u, phase of u relative to e)`.
pub(crate) fn measure<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    ta: f64,
    tb: f64,
    cycles: usize,
) -> (f64, f64, f64, f64, f64) {
    let span = tb - ta;
    let w = 2.0 * PI * cycles as f64 / span;
    let (i0, ie, iu) = fundamentals(model, tracks, ta, tb, w);
    let phase = if ie.norm() > 0.0 {
        let q = iu / ie;
        if q.re.is_finite() && q.im.is_finite() {
            q.arg()
        } else {
            // |ie|^2 underflows for subnormal amplitudes (fuzz target `numerics`): the difference of
            // the arguments, wrapped to (-pi, pi], is the same angle without the division
            let d = iu.arg() - ie.arg();
            d.sin().atan2(d.cos())
        }
    } else {
        0.0
    };
    (
        w,
        2.0 / span * ie.norm(),
        i0 / span,
        2.0 / span * iu.norm(),
        phase,
    )
}

#[allow(clippy::too_many_arguments)]
fn analyse<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    crossings: &[(f64, [f64; N])],
    events: &[f64],
    range: &[f64; N],
    s: &TimeSimSettings,
    e_scale: f64,
    ws: f64,
    t_final: f64,
) -> TimeSimResult {
    let mut r = blank(Outcome::Equilibrium, t_final, ws);
    let Some((emax, emin)) = e_range(tracks, ws, t_final) else {
        return r;
    };
    let half_pp = 0.5 * (emax - emin);
    r.peak = Some(half_pp);
    let cs: Vec<&(f64, [f64; N])> = crossings.iter().filter(|c| c.0 >= ws).collect();
    let cycles = cs.len().saturating_sub(1);
    if half_pp <= s.equilibrium_tol * e_scale.max(f64::MIN_POSITIVE) {
        r.bias = Some(fundamentals(model, tracks, ws, t_final, 0.0).0 / (t_final - ws));
        return r;
    }
    if cycles < MIN_CYCLES {
        let mid = 0.5 * (ws + t_final);
        let first = e_range(tracks, ws, mid).map(|(a, b)| a - b);
        let second = e_range(tracks, mid, t_final).map(|(a, b)| a - b);
        r.outcome = match (first, second) {
            (Some(f), Some(g)) if g < 0.5 * f => Outcome::Equilibrium,
            _ => Outcome::Oscillation,
        };
        r.bias = Some(fundamentals(model, tracks, ws, t_final, 0.0).0 / (t_final - ws));
        return r;
    }
    let (ta, tb) = (cs[0].0, cs[cycles].0);
    let (w, amp, mean, uamp, phase) = measure(model, tracks, ta, tb, cycles);
    let period = (tb - ta) / cycles as f64;
    r.cycles = cycles;
    r.w = Some(w);
    r.period = Some(period);
    r.amplitude = Some(amp);
    r.bias = Some(mean);
    r.output_amplitude = Some(uamp);
    r.output_phase = Some(phase);
    let n_ev = events.iter().filter(|&&t| t >= ta && t < tb).count();
    r.events_per_period = Some(n_ev as f64 / cycles as f64);
    let amps: Vec<f64> = cs
        .windows(2)
        .filter_map(|p| e_range(tracks, p[0].0, p[1].0).map(|(a, b)| 0.5 * (a - b)))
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
    // Cycle-to-cycle change of the section state, component by component relative to its
    // largest magnitude at the window's step ends.
    let mut change: f64 = 0.0;
    let n = cs.len();
    for k in n.saturating_sub(3).max(2)..n {
        let (a, b, c) = (cs[k - 2], cs[k - 1], cs[k]);
        change = change.max(((c.0 - b.0) - (b.0 - a.0)).abs() / period);
        for i in model.active() {
            if range[i] > 0.0 {
                change = change.max((c.1[i] - b.1[i]).abs() / range[i]);
            }
        }
    }
    r.cycle_change = Some(change);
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
