//! Measurement of a run or an orbit of the general loop: the kept projections of every step, the
//! Poincaré section, the fundamentals by quadrature, the outcome rules, and the engine's and the
//! vehicle's own quantities.
//!
//! # What is kept of a step
//!
//! A `Track` keeps the step's dense output projected on five numbers: `e`, `-C A x` (so `e'`
//! needs no full state), the element's two state slots, and for vehicle loops the attitude
//! `theta` (45 numbers a step), so long runs of large loops stay small.
//!
//! # The section
//!
//! `e' = 0` falling (a maximum of the element's input; `beta_c` for the engine), located on the
//! dense output by Brent; a jump of `e'` from positive to non-positive at an event (a relay
//! switch with `C B != 0`, the start of a disturbance segment) also counts, at the event.
//!
//! # Outcome rules ([`Outcome`]), over the analysis window
//!
//! - **Equilibrium**: half the peak-to-peak of `e` at most `equilibrium_tol` times the loop's
//!   scale (the stop angle `beta_l` for the engine, as in the paper; else the largest `|e|` seen
//!   at a step end over the run), or a decaying oscillation (per-cycle amplitudes falling over the
//!   last cycles, the last below half the first; without cycles, the variation of the window's
//!   second half below half that of its first half).
//! - **Limit cycle**: at least [`MIN_CYCLES`] whole cycles and a cycle-to-cycle change at most
//!   `cycle_tol` over each of the last three pairs of section crossings: the largest change of a
//!   state component divided by its scale, and the relative change of the period. A component's
//!   scale is its largest magnitude over the window, except as in the paper's rule for the engine
//!   (`beta_l` for `beta`, `w beta_l` for `beta'`) and for vehicles (the half peak-to-peak of the
//!   attitude `theta` for `theta`; the normal velocity `y'` is left out: it acts on the attitude
//!   only through the tiny `pitch_normal_rate`, and its own slow drift, with a time constant of
//!   about 100 s for the Appendix B vehicle, is not part of the cycle).
//! - **Oscillation**: anything else that stays bounded. (**Diverged** is decided while the run
//!   goes, [`crate::time::sim`].)
//!
//! # The measured oscillation
//!
//! Over the `K` whole cycles between the window's first and last section crossings:
//! `w = 2 pi K / (t_K - t_0)`, by 8-point Gauss–Legendre quadrature on every piece the fundamental
//! of `e` (`amplitude`) and of `u` (`output_amplitude`, its phase relative to `e`), the mean of
//! `e` (`bias`), and `peak` (half the peak-to-peak of `e` over the window, extremes refined by
//! golden-section search). Engine loops add ([`EngineMeasures`]) the paper's `sigma =
//! amplitude / beta_l`, `beta0_deg`, `sigma_peak`, `mean_deg`, the fraction of the time on the
//! stops, the impacts, touches and releases, and the per-cycle bias of `beta_c` with its sign
//! changes; vehicle loops ([`VehicleMeasures`]) the attitude amplitude `theta_amp_deg`.

use std::f64::consts::PI;

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::ode::{brent_root, DenseStep};
use crate::time::element::{ElementMode, Model, Seg};

/// Fewest whole cycles in the window for a limit cycle or for a fundamental to be measured.
pub const MIN_CYCLES: usize = 4;

/// What the closed loop does (see the module docs for the rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The state settles (or visibly decays) to an equilibrium.
    Equilibrium,
    /// A periodic oscillation, periodic to `cycle_tol`.
    LimitCycle,
    /// A sustained, bounded oscillation that is not periodic to `cycle_tol`.
    Oscillation,
    /// Beyond a divergence bound ([`crate::time::sim::TimeSimSettings`]).
    Diverged,
}

/// The 8-point Gauss–Legendre rule of the forced engine's harmonics, the one table of it.
pub(crate) use crate::hybrid::{GL_W, GL_X};

/// Maximum of `f` on `[a, b]` near the sample maximum, by golden-section search.
pub(crate) fn golden_max(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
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

/// The engine's quantities of a run or an orbit (engine loops only; see the module docs). What
/// could not be measured is `None`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct EngineMeasures {
    /// Fundamental amplitude of `beta_c = e` over whole cycles divided by `beta_l` (eq. 7's
    /// `beta0 / beta_l`).
    pub sigma: Option<f64>,
    /// Half the peak-to-peak of `beta_c` divided by `beta_l`.
    pub sigma_peak: Option<f64>,
    /// Fundamental amplitude of `beta_c`, degrees.
    pub beta0_deg: Option<f64>,
    /// Mean of `beta_c` over the measured cycles (or the window), degrees.
    pub mean_deg: Option<f64>,
    /// Fraction of the measured time the engine dwells on a stop.
    pub stop_fraction: Option<f64>,
    /// Impacts (arrivals followed by a dwell) over the run.
    pub impacts: usize,
    /// Touches (arrivals followed by an immediate departure).
    pub touches: usize,
    /// Releases from a dwell.
    pub releases: usize,
    /// Largest `|mean of beta_c|` over a single cycle of the window, degrees: large for one-sided
    /// cycles even when they alternate and `mean_deg` averages out.
    pub cycle_bias_deg: Option<f64>,
    /// Sign changes of the per-cycle mean of `beta_c` within the window (cycles whose mean is
    /// below 1e-3 of `beta_l` are not counted): the switches between mirror-image one-sided
    /// oscillations.
    pub bias_switches: usize,
}

/// The engine's quantities of one period of an exact orbit (engine loops only).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EngineOrbitMeasures {
    /// Fundamental amplitude of `beta_c = e` over the period divided by `beta_l`.
    pub sigma: f64,
    /// Half the peak-to-peak of `beta_c` divided by `beta_l`.
    pub sigma_peak: f64,
    /// Fundamental amplitude of `beta_c`, degrees.
    pub beta0_deg: f64,
    /// Mean of `beta_c` over the period, degrees (non-zero for a one-sided orbit).
    pub mean_deg: f64,
    /// Fraction of the period the engine dwells on a stop.
    pub stop_fraction: f64,
    /// Impacts in one period.
    pub impacts: usize,
    /// Touches in one period.
    pub touches: usize,
    /// Releases in one period.
    pub releases: usize,
}

impl From<EngineOrbitMeasures> for EngineMeasures {
    /// An orbit's quantities where a run's are read: every one measured, the per-cycle bias
    /// (a run's) not.
    fn from(o: EngineOrbitMeasures) -> Self {
        EngineMeasures {
            sigma: Some(o.sigma),
            sigma_peak: Some(o.sigma_peak),
            beta0_deg: Some(o.beta0_deg),
            mean_deg: Some(o.mean_deg),
            stop_fraction: Some(o.stop_fraction),
            impacts: o.impacts,
            touches: o.touches,
            releases: o.releases,
            cycle_bias_deg: None,
            bias_switches: 0,
        }
    }
}

/// The vehicle's quantities of a run or an orbit (vehicle loops only).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct VehicleMeasures {
    /// Half the peak-to-peak of the attitude `theta` over the window (or the period), degrees.
    // Required when read (`null` when not measured), so that a result without it reads back
    // with no vehicle fields at all.
    #[serde(deserialize_with = "Option::deserialize")]
    pub theta_amp_deg: Option<f64>,
}

/// Impacts, touches and releases.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) struct StopEvents {
    pub(crate) impacts: usize,
    pub(crate) touches: usize,
    pub(crate) releases: usize,
}

/// Index of the attitude in a [`Track`]'s projections.
const P_THETA: usize = 4;

/// A kept piece: its mode and the projections `(e, -C A x, s0, s1, theta)` of its step.
pub(crate) struct Track {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) mode: ElementMode,
    pub(crate) p: DenseStep<5>,
}

impl Track {
    pub(crate) fn of<const N: usize>(model: &Model<N>, s: &Seg<N>) -> Self {
        let theta = model.theta;
        // The coefficients are increments from `y0` (see `DenseStep::eval`): they take the
        // linear part of `e` only, without a disturbance segment's constant.
        let off = model.e_offset();
        Self::projected(s, |y, inc| {
            let (e, ca) = model.e_ca_x(y);
            let s2 = model.track_s(s.mode, y, inc);
            let off = if inc { 0.0 } else { off };
            [e + off, ca, s2, y[N - 1], theta.map_or(0.0, |i| y[i])]
        })
    }

    /// The piece of `s` with its step's end points and coefficients projected by `proj` (`inc`:
    /// a coefficient, an increment from `y0`, rather than a state).
    fn projected<const N: usize>(s: &Seg<N>, proj: impl Fn(&[f64; N], bool) -> [f64; 5]) -> Self {
        let st = s.step;
        let mut coef = [[0.0; 5]; 7];
        for (k, c) in coef.iter_mut().enumerate() {
            *c = proj(&st.coef[k], true);
        }
        Track {
            t0: s.t0,
            t1: s.t1,
            mode: s.mode,
            p: DenseStep {
                t0: st.t0,
                t1: st.t1,
                y0: proj(&st.y0, false),
                y1: proj(&st.y1, false),
                coef,
            },
        }
    }

    /// [`Track::of`] with only what [`section_crossings`] reads of it, for the steps before the
    /// analysis window (half a run by default): `-C A x` and the element's first state slot of
    /// an engine loop, whose `e'` needs no `e`, the other projections left 0; a loop without
    /// stops takes all of [`Track::of`]. The crossings found are the same bit for bit.
    pub(crate) fn for_section<const N: usize>(model: &Model<N>, s: &Seg<N>) -> Self {
        if model.beta_limit <= 0.0 {
            return Self::of(model, s);
        }
        Self::projected(s, |y, inc| {
            [
                0.0,
                model.ca_x_as_paired(y),
                model.track_s(s.mode, y, inc),
                0.0,
                0.0,
            ]
        })
    }

    /// `e'` at `t` (from the projections: no full state needed).
    fn e_dot<const N: usize>(&self, model: &Model<N>, t: f64) -> f64 {
        let p = &self.p;
        // The engine's output is a function of `beta` alone: `e` is not needed.
        let e = if model.beta_limit > 0.0 {
            0.0
        } else {
            p.eval_component(t, 0)
        };
        let (ca_x, s) = p.eval_components(t, 1, 2);
        model.e_dot_of(self.mode, ca_x, e, s)
    }

    fn on_stop(&self) -> bool {
        self.mode.on_engine_stop()
    }
}

/// The kept pieces (in time order) that overlap `[ta, tb]`.
fn overlapping(tracks: &[Track], ta: f64, tb: f64) -> &[Track] {
    let (i0, i1) = overlapping_range(tracks, ta, tb);
    &tracks[i0..i1]
}

/// The indices `i0..i1` of [`overlapping`].
fn overlapping_range(tracks: &[Track], ta: f64, tb: f64) -> (usize, usize) {
    let i0 = tracks.partition_point(|p| p.t1 < ta);
    let i1 = tracks.partition_point(|p| p.t0 <= tb);
    (i0, i1.max(i0))
}

/// Samples per piece of [`range_of`] (the sub-intervals; both ends are sampled).
const RANGE_SAMPLES: usize = 4;

/// The largest and smallest of the samples of [`range_of`] over one whole piece, each with
/// the first sample index that attains it (what the scan of [`range_of`] keeps of a piece).
#[derive(Clone, Copy)]
pub(crate) struct PieceExtremes {
    hi: (f64, usize),
    lo: (f64, usize),
}

/// The sample times of [`range_of`] on `[a, b]`: `(t_k, h)`.
#[inline]
fn range_sample(a: f64, b: f64, k: usize) -> (f64, f64) {
    let h = (b - a) / RANGE_SAMPLES as f64;
    let t = if k == RANGE_SAMPLES {
        b
    } else {
        a + h * k as f64
    };
    (t, h)
}

/// [`PieceExtremes`] of projection `comp` over every piece of `tracks` (computed once for the
/// several ranges taken over the same pieces: the window's, then every cycle's).
pub(crate) fn piece_extremes(tracks: &[Track], comp: usize) -> Vec<PieceExtremes> {
    tracks
        .iter()
        .map(|p| {
            let mut x = PieceExtremes::new();
            for k in 0..=RANGE_SAMPLES {
                x.take(p.p.eval_component(range_sample(p.t0, p.t1, k).0, comp), k);
            }
            x
        })
        .collect()
}

/// [`piece_extremes`] of projections `i` and `j` at once (each the same to the bit; the
/// samples' abscissae computed once).
fn piece_extremes2(
    tracks: &[Track],
    i: usize,
    j: usize,
) -> (Vec<PieceExtremes>, Vec<PieceExtremes>) {
    tracks
        .iter()
        .map(|p| {
            let (mut xi, mut xj) = (PieceExtremes::new(), PieceExtremes::new());
            for k in 0..=RANGE_SAMPLES {
                let (vi, vj) = p.p.eval_components(range_sample(p.t0, p.t1, k).0, i, j);
                xi.take(vi, k);
                xj.take(vj, k);
            }
            (xi, xj)
        })
        .unzip()
}

impl PieceExtremes {
    /// No sample yet.
    fn new() -> Self {
        PieceExtremes {
            hi: (f64::NAN, usize::MAX),
            lo: (f64::NAN, usize::MAX),
        }
    }

    /// Takes sample `k` of value `v` (the first sample that attains an extreme is kept).
    #[inline]
    fn take(&mut self, v: f64, k: usize) {
        if self.hi.1 == usize::MAX || v > self.hi.0 {
            self.hi = (v, k);
        }
        if self.lo.1 == usize::MAX || v < self.lo.0 {
            self.lo = (v, k);
        }
    }
}

/// Largest and smallest projection `comp` over `[ta, tb]`: samples, then golden-section search
/// around the best.
fn range_of(tracks: &[Track], comp: usize, ta: f64, tb: f64) -> Option<(f64, f64)> {
    range_with(tracks, comp, ta, tb, None)
}

/// [`range_of`], the samples of the pieces inside `[ta, tb]` taken from `cache` (the
/// [`piece_extremes`] of `comp` over `tracks`) when given: the same scan, the same result to
/// the bit (a piece's first sample that beats the running extreme is its own first extreme).
fn range_with(
    tracks: &[Track],
    comp: usize,
    ta: f64,
    tb: f64,
    cache: Option<&[PieceExtremes]>,
) -> Option<(f64, f64)> {
    const M: usize = RANGE_SAMPLES;
    let mut hi: Option<(f64, usize, f64, f64)> = None;
    let mut lo: Option<(f64, usize, f64, f64)> = None;
    let (i0, i1) = overlapping_range(tracks, ta, tb);
    let tr = &tracks[i0..i1];
    let window = |a: f64, b: f64, k: usize| {
        let (t, h) = range_sample(a, b, k);
        ((t - h).max(a), (t + h).min(b))
    };
    for (i, p) in tr.iter().enumerate() {
        let (a, b) = (p.t0.max(ta), p.t1.min(tb));
        if b < a {
            continue;
        }
        #[allow(clippy::float_cmp)]
        let whole = a == p.t0 && b == p.t1;
        if let (true, Some(c)) = (whole, cache) {
            let x = c[i0 + i];
            if hi.is_none_or(|m| x.hi.0 > m.0) {
                let w = window(a, b, x.hi.1);
                hi = Some((x.hi.0, i, w.0, w.1));
            }
            if lo.is_none_or(|m| x.lo.0 < m.0) {
                let w = window(a, b, x.lo.1);
                lo = Some((x.lo.0, i, w.0, w.1));
            }
            continue;
        }
        for k in 0..=M {
            let (t, _) = range_sample(a, b, k);
            let v = p.p.eval_component(t, comp);
            let win = window(a, b, k);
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
    let top = vh.max(golden_max(|t| tr[ih].p.eval_component(t, comp), ah, bh));
    let bottom = vl.min(-golden_max(|t| -tr[il].p.eval_component(t, comp), al, bl));
    Some((top, bottom))
}

/// Largest and smallest `e` over `[ta, tb]`: samples, then golden-section search around the best.
pub(crate) fn e_range(tracks: &[Track], ta: f64, tb: f64) -> Option<(f64, f64)> {
    range_of(tracks, 0, ta, tb)
}

/// Time on the engine's stops over `[ta, tb]`.
fn stop_time(tracks: &[Track], ta: f64, tb: f64) -> f64 {
    overlapping(tracks, ta, tb)
        .iter()
        .filter(|p| p.on_stop())
        .fold(0.0, |s, p| s + (p.t1.min(tb) - p.t0.max(ta)).max(0.0))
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
    fundamentals_with(model, tracks, ta, tb, w, GlTerms::None)
}

/// The quadrature terms `w_q e(t_q)` of [`fundamentals`] on a whole piece, in the order they
/// are summed, indexed like the pieces.
type PieceTerms = [f64; 2 * GL_X.len()];

/// What [`fundamentals_with`] does with the terms of whole pieces: nothing, keep them (the
/// harmonic pass over the measured cycles), or add the kept ones instead of evaluating them
/// again (the per-cycle means: the same products added in the same order, the same sum to the
/// bit; a piece whole in a cycle is whole in the cycles' span).
enum GlTerms<'a> {
    None,
    Keep(&'a mut Vec<PieceTerms>),
    Reuse(&'a [PieceTerms]),
}

/// [`fundamentals`], the terms of whole pieces kept or reused as `terms` says.
fn fundamentals_with<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    ta: f64,
    tb: f64,
    w: f64,
    mut terms: GlTerms,
) -> (f64, Complex64, Complex64) {
    let (mut i0, mut ie, mut iu) = (0.0, Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    if let GlTerms::Keep(v) = &mut terms {
        v.clear();
        v.resize(tracks.len(), [f64::NAN; 2 * GL_X.len()]);
    }
    let (j0, j1) = overlapping_range(tracks, ta, tb);
    for (j, p) in tracks[j0..j1].iter().enumerate() {
        let (a, b) = (p.t0.max(ta), p.t1.min(tb));
        if b <= a {
            continue;
        }
        #[allow(clippy::float_cmp)]
        let whole = a == p.t0 && b == p.t1;
        if let (true, GlTerms::Reuse(kept)) = (whole && w == 0.0, &terms) {
            for x in kept[j0 + j] {
                i0 += x;
            }
            continue;
        }
        let mut piece = [0.0; 2 * GL_X.len()];
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        for q in 0..4 {
            for (k, sg) in [-1.0, 1.0].into_iter().enumerate() {
                let t = m + sg * h * GL_X[q];
                let wt = h * GL_W[q];
                if w == 0.0 {
                    i0 += wt * p.p.eval_component(t, 0);
                } else {
                    let (e, s) = p.p.eval_components(t, 0, 2);
                    let term = wt * e;
                    piece[2 * q + k] = term;
                    i0 += term;
                    let u = model.output_of(p.mode, e, s);
                    let (sn, cn) = (w * (t - ta)).sin_cos();
                    let z = Complex64::new(cn, -sn) * wt;
                    ie += z * e;
                    iu += z * u;
                }
            }
        }
        if let (true, GlTerms::Keep(v)) = (whole && w != 0.0, &mut terms) {
            v[j0 + j] = piece;
        }
    }
    (i0, ie, iu)
}

/// Sub-intervals per piece for the section search.
const SECTION_SAMPLES: usize = 4;

/// What [`section_crossings`] keeps of the end of the previous piece: `e'` there, and the
/// state, mode and model (a disturbance segment has its own) it was computed from when the piece
/// ended its step (then the next step starts from that state, unless an event reset it, and `e'`
/// there need not be computed again).
pub(crate) struct SectionEnd<const N: usize> {
    g: f64,
    step_end: Option<([f64; N], ElementMode, *const Model<N>)>,
}

/// Appends the crossings of `e' = 0` falling inside the piece (its start excluded, except for a
/// jump of `e'` from `prev > 0` at the end of the previous piece to `<= 0` at this start).
/// `prev` is updated to the end of this piece.
pub(crate) fn section_crossings<const N: usize>(
    model: &Model<N>,
    s: &Seg<N>,
    track: &Track,
    prev: &mut Option<SectionEnd<N>>,
    out: &mut Vec<(f64, [f64; N])>,
) {
    let st = s.step;
    let g = |t: f64| track.e_dot(model, t);
    let mut ta = s.t0;
    // A piece that starts its step (not the rest of a cut step) follows an event or a step end.
    #[allow(clippy::float_cmp)]
    let starts_step = s.t0 == st.t0;
    // The same state in the same mode as the previous step's end: the same `e'`, bit for bit.
    let same = |p: &SectionEnd<N>| {
        p.step_end.is_some_and(|(y, mode, m)| {
            mode == s.mode
                && std::ptr::eq(m, model)
                && y.iter()
                    .zip(&st.y0)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
        })
    };
    let mut ga = match prev {
        Some(p) if starts_step && same(p) => p.g,
        _ => model.e_dot(s.mode, &st.y0),
    };
    if starts_step && prev.as_ref().is_some_and(|p| p.g > 0.0) && ga <= 0.0 {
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
    *prev = Some(SectionEnd {
        g: ga,
        step_end: (!cut).then_some((st.y1, s.mode, model as *const Model<N>)),
    });
}

/// The fundamental measurement over `[ta, tb]` holding `cycles` whole cycles.
pub(crate) struct Fundamental {
    /// Frequency, rad/s.
    pub(crate) w: f64,
    /// Fundamental amplitude of `e`.
    pub(crate) amplitude: f64,
    /// Mean of `e`.
    pub(crate) mean: f64,
    /// Fundamental amplitude of `u`.
    pub(crate) output_amplitude: f64,
    /// Phase of the fundamental of `u` relative to that of `e`, rad.
    pub(crate) output_phase: f64,
}

/// The fundamental measurement over `[ta, tb]` holding `cycles` whole cycles.
pub(crate) fn measure<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    ta: f64,
    tb: f64,
    cycles: usize,
) -> Fundamental {
    let w = Fundamental::frequency(ta, tb, cycles);
    Fundamental::of(ta, tb, w, fundamentals(model, tracks, ta, tb, w))
}

impl Fundamental {
    /// The frequency of `cycles` whole cycles over `[ta, tb]`, rad/s.
    fn frequency(ta: f64, tb: f64, cycles: usize) -> f64 {
        2.0 * PI * cycles as f64 / (tb - ta)
    }

    /// The measurement over `[ta, tb]` at frequency `w` from the integrals `(i0, ie, iu)` of
    /// [`fundamentals`] there.
    fn of(ta: f64, tb: f64, w: f64, (i0, ie, iu): (f64, Complex64, Complex64)) -> Self {
        let span = tb - ta;
        let phase = if ie.norm() > 0.0 {
            let q = iu / ie;
            if q.re.is_finite() && q.im.is_finite() {
                q.arg()
            } else {
                // |ie|^2 underflows for subnormal amplitudes (fuzz target `numerics`): the
                // difference of the arguments, wrapped to (-pi, pi], is the same angle without
                // the division
                let d = iu.arg() - ie.arg();
                d.sin().atan2(d.cos())
            }
        } else {
            0.0
        };
        Fundamental {
            w,
            amplitude: 2.0 / span * ie.norm(),
            mean: i0 / span,
            output_amplitude: 2.0 / span * iu.norm(),
            output_phase: phase,
        }
    }
}

/// The engine's and the vehicle's quantities of one period `[0, t]` of an orbit whose
/// fundamental is `f` and whose stop events in the period are `ev`.
pub(crate) fn orbit_measures<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    t: f64,
    f: &Fundamental,
    peak: f64,
    ev: StopEvents,
) -> (Option<EngineOrbitMeasures>, Option<VehicleMeasures>) {
    let engine = (model.beta_limit > 0.0).then(|| {
        let bl = model.beta_limit;
        EngineOrbitMeasures {
            sigma: f.amplitude / bl,
            sigma_peak: peak / bl,
            beta0_deg: f.amplitude.to_degrees(),
            mean_deg: f.mean.to_degrees(),
            stop_fraction: stop_time(tracks, 0.0, t) / t,
            impacts: ev.impacts,
            touches: ev.touches,
            releases: ev.releases,
        }
    });
    let vehicle = model.theta.map(|_| VehicleMeasures {
        theta_amp_deg: range_of(tracks, P_THETA, 0.0, t).map(|(a, b)| (0.5 * (a - b)).to_degrees()),
    });
    (engine, vehicle)
}

/// What the analysis of a run's window gives (the fields of
/// [`crate::time::sim::TimeSimResult`] it fills).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Analysis {
    pub(crate) outcome: Outcome,
    pub(crate) amplitude: Option<f64>,
    pub(crate) peak: Option<f64>,
    pub(crate) w: Option<f64>,
    pub(crate) period: Option<f64>,
    pub(crate) bias: Option<f64>,
    pub(crate) output_amplitude: Option<f64>,
    pub(crate) output_phase: Option<f64>,
    pub(crate) events_per_period: Option<f64>,
    pub(crate) cycles: usize,
    pub(crate) cycle_change: Option<f64>,
    pub(crate) steadiness: Option<f64>,
    pub(crate) engine: Option<EngineMeasures>,
    pub(crate) vehicle: Option<VehicleMeasures>,
}

impl Analysis {
    /// Nothing measured (a diverged run keeps only the engine's event counts).
    pub(crate) fn blank<const N: usize>(
        model: &Model<N>,
        outcome: Outcome,
        ev: StopEvents,
    ) -> Self {
        Analysis {
            outcome,
            amplitude: None,
            peak: None,
            w: None,
            period: None,
            bias: None,
            output_amplitude: None,
            output_phase: None,
            events_per_period: None,
            cycles: 0,
            cycle_change: None,
            steadiness: None,
            engine: (model.beta_limit > 0.0).then_some(EngineMeasures {
                impacts: ev.impacts,
                touches: ev.touches,
                releases: ev.releases,
                ..EngineMeasures::default()
            }),
            vehicle: model.theta.map(|_| VehicleMeasures::default()),
        }
    }
}

/// The window `[ws, t_final]` of a run that did not diverge, by the rules of the module docs.
/// `range[k]` is the largest `|y_k|` at the window's step ends, `e_scale` the largest `|e|` at
/// the run's step ends, `events` the times of every event.
#[allow(clippy::too_many_arguments)]
pub(crate) fn analyse<const N: usize>(
    model: &Model<N>,
    tracks: &[Track],
    crossings: &[(f64, [f64; N])],
    events: &[f64],
    range: &[f64; N],
    (equilibrium_tol, cycle_tol): (f64, f64),
    e_scale: f64,
    ws: f64,
    t_final: f64,
    ev: StopEvents,
) -> Analysis {
    let mut r = Analysis::blank(model, Outcome::Equilibrium, ev);
    // The samples of `e` on every piece, for the window's range and every cycle's.
    let (e_ext, theta_ext) = match model.theta {
        Some(_) => {
            let (e, th) = piece_extremes2(tracks, 0, P_THETA);
            (e, Some(th))
        }
        None => (piece_extremes(tracks, 0), None),
    };
    let Some((emax, emin)) = range_with(tracks, 0, ws, t_final, Some(&e_ext)) else {
        return r;
    };
    let bl = model.beta_limit;
    let half_pp = 0.5 * (emax - emin);
    r.peak = Some(half_pp);
    if let Some(v) = r.vehicle.as_mut() {
        v.theta_amp_deg = range_with(tracks, P_THETA, ws, t_final, theta_ext.as_deref())
            .map(|(a, b)| (0.5 * (a - b)).to_degrees());
    }
    if let Some(e) = r.engine.as_mut() {
        e.sigma_peak = Some(half_pp / bl);
    }
    let window_means = |r: &mut Analysis| {
        let span = t_final - ws;
        let mean = fundamentals(model, tracks, ws, t_final, 0.0).0 / span;
        r.bias = Some(mean);
        if let Some(e) = r.engine.as_mut() {
            if span > 0.0 {
                e.mean_deg = Some(mean.to_degrees());
                e.stop_fraction = Some(stop_time(tracks, ws, t_final) / span);
            }
        }
    };
    let cs: Vec<&(f64, [f64; N])> = crossings.iter().filter(|c| c.0 >= ws).collect();
    let cycles = cs.len().saturating_sub(1);
    let scale = if bl > 0.0 { bl } else { e_scale };
    if half_pp <= equilibrium_tol * scale.max(f64::MIN_POSITIVE) {
        window_means(&mut r);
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
        window_means(&mut r);
        return r;
    }
    let (ta, tb) = (cs[0].0, cs[cycles].0);
    // The quadrature terms of the cycles' pieces, for the per-cycle means below.
    let mut terms = Vec::new();
    let w = Fundamental::frequency(ta, tb, cycles);
    let integrals = fundamentals_with(model, tracks, ta, tb, w, GlTerms::Keep(&mut terms));
    let f = Fundamental::of(ta, tb, w, integrals);
    let period = (tb - ta) / cycles as f64;
    r.cycles = cycles;
    r.w = Some(f.w);
    r.period = Some(period);
    r.amplitude = Some(f.amplitude);
    r.bias = Some(f.mean);
    r.output_amplitude = Some(f.output_amplitude);
    r.output_phase = Some(f.output_phase);
    let n_ev = events.iter().filter(|&&t| t >= ta && t < tb).count();
    r.events_per_period = Some(n_ev as f64 / cycles as f64);
    let amps: Vec<f64> = cs
        .windows(2)
        .filter_map(|p| {
            range_with(tracks, 0, p[0].0, p[1].0, Some(&e_ext)).map(|(a, b)| 0.5 * (a - b))
        })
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
    if let Some(e) = r.engine.as_mut() {
        e.sigma = Some(f.amplitude / bl);
        e.beta0_deg = Some(f.amplitude.to_degrees());
        e.mean_deg = Some(f.mean.to_degrees());
        e.stop_fraction = Some(stop_time(tracks, ta, tb) / (tb - ta));
        // Per-cycle bias and its sign changes.
        let means: Vec<f64> = cs
            .windows(2)
            .map(|p| {
                let (a, b) = (p[0].0, p[1].0);
                fundamentals_with(model, tracks, a, b, 0.0, GlTerms::Reuse(&terms)).0 / (b - a)
            })
            .collect();
        e.cycle_bias_deg = Some(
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
                    e.bias_switches += 1;
                }
                last_positive = Some(positive);
            }
        }
    }
    // Cycle-to-cycle change of the section state, component by component relative to its
    // scale (see the module docs).
    let theta_amp = r
        .vehicle
        .and_then(|v| v.theta_amp_deg)
        .map_or(0.0, f64::to_radians)
        .max(1e-300);
    let scale = |i: usize| -> Option<f64> {
        if model.theta == Some(i) {
            Some(theta_amp)
        } else if model.theta.is_some() && i == crate::time::Y_DOT {
            None
        } else if bl > 0.0 && i == N - 2 {
            Some(bl)
        } else if bl > 0.0 && i == N - 1 {
            Some(f.w * bl)
        } else {
            (range[i] > 0.0).then_some(range[i])
        }
    };
    let mut change: f64 = 0.0;
    let n = cs.len();
    for k in n.saturating_sub(3).max(2)..n {
        let (a, b, c) = (cs[k - 2], cs[k - 1], cs[k]);
        change = change.max(((c.0 - b.0) - (b.0 - a.0)).abs() / period);
        for i in model.active() {
            if let Some(sc) = scale(i) {
                change = change.max((c.1[i] - b.1[i]).abs() / sc);
            }
        }
    }
    r.cycle_change = Some(change);
    let tail = &amps[amps.len().saturating_sub(MIN_CYCLES)..];
    let falling = tail.windows(2).all(|p| p[1] < p[0]);
    let decaying = falling && amps.last().copied().unwrap_or(0.0) < 0.5 * amps[0];
    r.outcome = if decaying {
        Outcome::Equilibrium
    } else if change <= cycle_tol {
        Outcome::LimitCycle
    } else {
        Outcome::Oscillation
    };
    r
}
