//! The report driver for any loop (`dfstab report --loop FILE`): every analysis that applies to a
//! [`Loop`], computed once from the library's one loop path ([`compute`]), as plain data. The CLI
//! only draws the figures and writes the files; the Python package can call it too.
//!
//! What it gathers, for a loop `e = -L(s) u`, `u = N(e)` with gain path `k`:
//!
//! - the exact stable intervals of `k` and every imaginary-axis crossing of the loop closed through
//!   the element's linearisation ([`Loop::stable_gains`]), with the root locus from `k = 0` to
//!   [`LoopReportParameters::gain_max`] (none for a relay, which has no small-signal gain);
//! - `L(jw)` at several gains (gain, phase, continuous in `w`), and the `-1/N` loci of the element
//!   at a few frequencies (one for a static element), where a limit cycle is `L(jw) = -1/N` (eq. 27);
//! - the element's describing function on an amplitude grid, every branch;
//! - the limit cycles at the loop's gain ([`Loop::case_in`], as `dfstab limit-cycles --loop`) and
//!   along a sweep of the gain, with the boundary branches `amplitude(k)` by continuation
//!   ([`Loop::boundaries`], as `dfstab boundaries --loop`);
//! - every cycle at the loop's gain checked in the time domain ([`crate::verify::verify_loop`]: a
//!   run from a stable prediction, the threshold bisection and the saddle for an unstable one, with
//!   the exact orbits), and the samples of the run from the first checked cycle with those of its
//!   exact orbit over two periods.
//!
//! The numbers are those of the individual commands bit for bit: the same functions on the same
//! inputs.

use num_complex::Complex64;
use rayon::prelude::*;
use serde::Serialize;

use crate::balance::{Branch, DfTable, Stability};
use crate::error::{Error, Result};
use crate::feedback::{GainStability, Loop, LoopCase};
use crate::labels::DfPoint;
use crate::linear::{gain_phase, log_grid, GainLocus, GainPhasePoint};
use crate::nonlinearity::{Element, Nonlinearity};
use crate::time::orbit::LoopOrbit;
use crate::time::sim::TimeSimSettings;
use crate::verify::{verify_loop, LoopVerifySettings, VerifyRow};

mod chain;
pub mod rate_limit;
pub use rate_limit::{RateCycle, RateLimitPoint, RateLimitSection};

/// What the loop report computes; [`LoopReportParameters::for_loop`] picks ranges that fit the loop.
#[derive(Debug, Clone, Serialize)]
pub struct LoopReportParameters {
    /// Largest gain of the root locus, the sweep and the continuation.
    pub gain_max: f64,
    /// Gains of the limit-cycle sweep (uniform on `(0, gain_max]`).
    pub sweep_points: usize,
    /// Gains at which `L(jw)` is drawn.
    pub gain_phase_gains: Vec<f64>,
    /// Frequencies `(w_min, w_max, points)` of `L(jw)`, rad/s, log-spaced.
    pub w_range: (f64, f64, usize),
    /// Amplitude ratios `(min, max, points)` of the describing function and of the `-1/N` loci,
    /// log-spaced (amplitudes of `e` over [`Nonlinearity::beta_limit_rad`]).
    pub sigma_range: (f64, f64, usize),
    /// Frequencies of the describing function and of the `-1/N` loci, rad/s (one is enough for a
    /// static element).
    pub df_w: Vec<f64>,
    /// Gains of the root locus.
    pub root_locus_points: usize,
    /// The time-domain checks ([`verify_loop`]).
    pub verify: LoopVerifySettings,
    /// Samples per period of the drawn run and orbit.
    pub samples_per_period: usize,
    /// The margins section ([`Loop::margins`]; default: amplitude 1, time-domain and exact
    /// margins with [`crate::margins::TimeMarginSettings`]'s and
    /// [`crate::margins::ExactMarginSettings`]'s defaults, as `dfstab margins --time --exact`).
    pub margins: crate::margins::MarginSettings,
    /// The gains of the rate-limit section ([`rate_limit`]; default
    /// [`rate_limit::default_gains`]: none unless the nonlinearity has a rate limiter).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rate_limit_gains: Vec<f64>,
}

impl LoopReportParameters {
    /// Ranges that fit `l`: the gain up to the larger of four times the loop's gain and 1.5 times
    /// its first positive linear crossing; frequencies and amplitudes from [`Loop::search_box`];
    /// the describing function at the search box's geometric mid frequency and a factor of 3
    /// either side (one frequency for static elements); default time-domain checks.
    pub fn for_loop(l: &Loop) -> Self {
        let first_crossing = l
            .stable_gains()
            .ok()
            .and_then(|g| {
                g.crossings
                    .iter()
                    .filter(|c| c.a1.is_finite() && c.a1 > 0.0)
                    .map(|c| c.a1)
                    .reduce(f64::min)
            })
            .unwrap_or(0.0);
        let k = l.gain.value.abs();
        let gain_max = (4.0 * k).max(1.5 * first_crossing).max(1e-9);
        let bx = l.search_box();
        let wm = (bx.w_min * bx.w_max).sqrt();
        let df_w = match l.element.single() {
            Some(Element::Static { .. }) => vec![wm],
            _ => vec![wm / 3.0, wm, 3.0 * wm],
        };
        let mut gains = vec![0.5 * k, k, 2.0 * k];
        gains.retain(|g| *g > 0.0);
        if gains.is_empty() {
            gains.push(k);
        }
        LoopReportParameters {
            gain_max,
            sweep_points: 40,
            gain_phase_gains: gains,
            w_range: (bx.w_min, bx.w_max, 1500),
            sigma_range: (bx.sigma_min, bx.sigma_max, 120),
            df_w,
            root_locus_points: 301,
            verify: LoopVerifySettings::default(),
            samples_per_period: 100,
            margins: crate::margins::MarginSettings::new(1.0)
                .with_time(crate::margins::TimeMarginSettings::default())
                .with_exact(crate::margins::ExactMarginSettings::default()),
            rate_limit_gains: rate_limit::default_gains(l),
        }
    }
}

/// What the loop is, for the report's header.
#[derive(Debug, Clone, Serialize)]
pub struct LoopSummary {
    /// Name of the gain path.
    pub gain_name: String,
    /// Its value.
    pub gain: f64,
    /// Vehicle loops: the attitude gain.
    pub a0: Option<f64>,
    /// The nonlinearity.
    pub element: crate::nonlinearity::Chain,
    /// Its kind (`saturation`, `engine`, ...).
    pub kind: String,
    /// Whether the loop is a vehicle's (rigid body, modes, filters, engine).
    pub vehicle: bool,
    /// Vehicle loops: bending modes, slosh modes and filters.
    pub modes: Option<(usize, usize, usize)>,
    /// `L(s)` at the loop's gain: numerator, constant term first.
    pub num: Vec<f64>,
    /// Denominator, constant term first.
    pub den: Vec<f64>,
    /// Poles of `L`.
    pub poles: Vec<Complex64>,
    /// Zeros of `L`.
    pub zeros: Vec<Complex64>,
    /// Order of the state-space realisation of `L`.
    pub order: usize,
}

/// `L(jw)` at one gain.
#[derive(Debug, Clone, Serialize)]
pub struct LoopGainPhase {
    /// The gain.
    pub gain: f64,
    /// Points `(w, |L|, dB, phase)`, phase continuous in `w`.
    pub points: Vec<GainPhasePoint>,
}

/// One point of the describing function: the value [`DfPoint`] at `(sigma, w)`. Serializes to
/// `sigma, amplitude, w, n, n_mag, n_phase_deg, inv_mag, inv_phase_deg, branch, attracting`, where
/// `inv_*` are the magnitude and phase of `-1/N` (phase in degrees in `(-360, 0]`, the sheet the
/// gain-phase figure draws), `null` where `N = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DfSample {
    /// Amplitude ratio (amplitude over [`Nonlinearity::beta_limit_rad`]).
    pub sigma: f64,
    /// Amplitude of `e`, input units.
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// `N` with its branch label and whether the steady state attracts.
    pub value: DfPoint,
}

impl DfSample {
    /// `|-1/N|` and the phase of `-1/N` in degrees in `(-360, 0]`; `None` where `N = 0`.
    pub fn critical(&self) -> Option<(f64, f64)> {
        let inv = self.value.inv_mag()?;
        let mut ph = self.value.critical_phase_deg();
        if ph > 0.0 {
            ph -= 360.0;
        }
        Some((inv, ph))
    }
}

/// The serialized row of [`DfSample`].
#[derive(Serialize)]
struct SampleRow {
    sigma: f64,
    amplitude: f64,
    w: f64,
    n: Complex64,
    n_mag: f64,
    n_phase_deg: f64,
    inv_mag: Option<f64>,
    inv_phase_deg: Option<f64>,
    branch: crate::labels::BranchLabel,
    attracting: bool,
}

impl Serialize for DfSample {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        let v = &self.value;
        let c = self.critical();
        SampleRow {
            sigma: self.sigma,
            amplitude: self.amplitude,
            w: self.w,
            n: v.n,
            n_mag: v.n_mag(),
            n_phase_deg: v.n_phase_deg(),
            inv_mag: c.map(|c| c.0),
            inv_phase_deg: c.map(|c| c.1),
            branch: v.branch,
            attracting: v.attracting,
        }
        .serialize(s)
    }
}

/// The describing function at one frequency over the amplitude grid.
#[derive(Debug, Clone, Serialize)]
pub struct DfLine {
    /// Frequency, rad/s.
    pub w: f64,
    /// Every branch at every amplitude, in amplitude order.
    pub points: Vec<DfSample>,
}

/// The boundary branches `amplitude(k)` ([`Loop::boundaries`]).
#[derive(Debug, Clone, Serialize)]
pub struct LoopBoundaries {
    /// Branches by continuation.
    pub branches: Vec<Branch>,
    /// Gains of the linear crossings the continuation started from.
    pub linear_crossings: Vec<f64>,
}

/// A sample `(t, e, u)` of a run.
pub type Sample = (f64, f64, f64);

/// A run from a predicted cycle with its exact orbit.
#[derive(Debug, Clone, Serialize)]
pub struct CycleRun {
    /// The gain.
    pub gain: f64,
    /// The prediction: amplitude of `e` and frequency.
    pub predicted: (f64, f64),
    /// Whether harmonic balance calls it stable.
    pub predicted_stable: bool,
    /// The run from the linearised cycle (stable) or from just above the threshold (unstable),
    /// sampled over its whole length.
    pub run: Vec<Sample>,
    /// The exact orbit (as in the verification row).
    pub orbit: Option<LoopOrbit>,
    /// The exact orbit over two periods from its section point (a maximum of `e`, `t = 0`).
    pub orbit_samples: Vec<Sample>,
    /// The last two periods of the run from a maximum of `e`, with `t = 0` there.
    pub run_tail: Vec<Sample>,
}

/// A limit cycle at the loop's gain as marked on the gain-phase plot: the point `L(jw) = -1/N`.
#[derive(Debug, Clone, Serialize)]
pub struct CyclePoint {
    /// Amplitude of `e`, input units.
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Stability by harmonic balance.
    pub stability: Stability,
    /// Describing-function branch.
    pub branch: crate::labels::BranchLabel,
    /// `|L(jw)|`.
    pub mag: f64,
    /// Phase of `L(jw)`, degrees, on the sheet of the drawn curve at the loop's gain.
    pub phase_deg: f64,
}

/// Everything the loop report shows.
#[derive(Debug, Clone, Serialize)]
pub struct LoopReport {
    /// Tool name and version.
    pub generator: String,
    /// The loop.
    pub summary: LoopSummary,
    /// Parameters of every analysis.
    pub parameters: LoopReportParameters,
    /// Exact linear stability in the gain (`None` when the element has no linearisation).
    pub linear: Option<GainStability>,
    /// Why [`Self::linear`] is absent.
    pub linear_note: Option<String>,
    /// Root locus of the linearised loop from 0 to `gain_max`.
    pub root_locus: Option<GainLocus>,
    /// `L(jw)` at `gain_phase_gains`.
    pub gain_phase: Vec<LoopGainPhase>,
    /// The describing function (and `-1/N`) at each of `df_w`.
    pub describing: Vec<DfLine>,
    /// Harmonic balance at the loop's gain (as `dfstab limit-cycles --loop`).
    pub case: LoopCase,
    /// The cycles of [`Self::case`] on the gain-phase plot.
    pub cycle_points: Vec<CyclePoint>,
    /// Harmonic balance along the sweep of the gain.
    pub sweep: Vec<LoopCase>,
    /// The boundary branches (`None` with the reason in [`Self::boundaries_note`]).
    pub boundaries: Option<LoopBoundaries>,
    /// Why [`Self::boundaries`] is absent.
    pub boundaries_note: Option<String>,
    /// Every cycle at the loop's gain checked in the time domain.
    pub verify: Vec<VerifyRow>,
    /// The run and exact orbit of the first checked cycle with an orbit (stable ones first).
    pub simulation: Option<CycleRun>,
    /// Every kind of margin at the loop's gain (`None` with the reason in
    /// [`Self::margins_note`]).
    pub margins: Option<crate::margins::MarginSet>,
    /// Why [`Self::margins`] is absent.
    pub margins_note: Option<String>,
    /// A loop whose nonlinearity has a rate limiter: the limit cycles with and without it, by
    /// describing function and exactly ([`rate_limit`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_limit: Option<RateLimitSection>,
}

/// Number of `tick` calls [`compute`] makes.
pub const LOOP_ANALYSES: u64 = 7;

fn df_lines(l: &Loop, par: &LoopReportParameters) -> Result<Vec<DfLine>> {
    if l.element.single().is_some() {
        df_lines_of(&l.describing(true)?, par)
    } else {
        df_lines_of(&l.chain_describing()?.0, par)
    }
}

fn df_lines_of(df: &impl Nonlinearity, par: &LoopReportParameters) -> Result<Vec<DfLine>> {
    let scale = df.beta_limit_rad();
    let (s0, s1, n) = par.sigma_range;
    let sigmas = log_grid(s0, s1, n)?;
    par.df_w
        .iter()
        .map(|&w| {
            let mut points = Vec::new();
            for &s in &sigmas {
                for value in df.branches(s, w)? {
                    points.push(DfSample {
                        sigma: s,
                        amplitude: s * scale,
                        w,
                        value,
                    });
                }
            }
            Ok(DfLine { w, points })
        })
        .collect()
}

fn uniform_gains(gain_max: f64, n: usize) -> Vec<f64> {
    let n = n.max(1);
    (1..=n).map(|i| gain_max * i as f64 / n as f64).collect()
}

/// Samples `(t, e, u)` of a run of `l` from `x0` for `t_end` s every `dt`.
fn sampled(
    l: &Loop,
    x0: &[f64],
    t_end: f64,
    dt: f64,
    sim: &TimeSimSettings,
) -> Result<crate::time::sim::TimeSimulation> {
    // The loop's own time domain: its chain, its delay (none: the undelayed loop, bit for bit).
    let tl = l.simulation_loop()?;
    let s = TimeSimSettings {
        sample_dt: Some(dt),
        ..*sim
    };
    crate::time::sim::simulate(&tl, x0, t_end, &s)
}

fn cycle_run(l: &Loop, rows: &[VerifyRow], par: &LoopReportParameters) -> Result<Option<CycleRun>> {
    let pick = rows
        .iter()
        .filter(|r| r.orbit.is_some())
        .min_by_key(|r| !r.predicted_stable);
    let Some(r) = pick else {
        return Ok(None);
    };
    let lk = l.with_gain(r.gain);
    let spp = par.samples_per_period.max(8) as f64;
    let period = 2.0 * std::f64::consts::PI / r.predicted_w;
    let dt = period / spp;
    let (x0, t_end) = if r.predicted_stable {
        (
            lk.cycle_start(r.predicted_ratio(), r.predicted_w)?,
            par.verify.t_end,
        )
    } else {
        let k = r
            .threshold_amplitude
            .map_or(1.0, |t| t / r.predicted_amplitude)
            * (1.0 + 1e-6);
        (
            lk.cycle_start(k * r.predicted_ratio(), r.predicted_w)?,
            par.verify.threshold_t_end,
        )
    };
    let run = sampled(&lk, &x0, t_end, dt, &par.verify.sim)?;
    let to_s = |h: &[crate::time::sim::TimeSample], t0: f64| -> Vec<Sample> {
        h.iter().map(|p| (p.t - t0, p.e, p.u)).collect()
    };
    let samples = to_s(&run.history, 0.0);
    let (orbit_samples, run_tail) = match &r.orbit {
        Some(o) => {
            let odt = o.period / spp;
            let orun = sampled(&lk, &o.state, 2.0 * o.period, odt, &par.verify.sim)?;
            let c = &run.crossings;
            let tail = if c.len() >= 3 {
                let t0 = c[c.len() - 3].t;
                let t1 = c[c.len() - 1].t;
                to_s(
                    &run.history
                        .iter()
                        .filter(|p| p.t >= t0 && p.t <= t1)
                        .cloned()
                        .collect::<Vec<_>>(),
                    t0,
                )
            } else {
                Vec::new()
            };
            (to_s(&orun.history, 0.0), tail)
        }
        None => (Vec::new(), Vec::new()),
    };
    Ok(Some(CycleRun {
        gain: r.gain,
        predicted: (r.predicted_amplitude, r.predicted_w),
        predicted_stable: r.predicted_stable,
        run: samples,
        orbit: r.orbit.clone(),
        orbit_samples,
        run_tail,
    }))
}

fn summary(l: &Loop) -> Result<LoopSummary> {
    let tf = l.linear.transfer_function();
    Ok(LoopSummary {
        gain_name: l.gain.name.clone(),
        gain: l.gain.value,
        a0: l.a0,
        element: l.element.clone(),
        kind: l.element.kind_name(),
        vehicle: l.plant.is_some(),
        modes: l
            .plant
            .as_ref()
            .map(|p| (p.bending.len(), p.slosh.len(), p.filters.len())),
        num: tf.num.coeffs().to_vec(),
        den: tf.den.coeffs().to_vec(),
        poles: tf.poles(),
        zeros: tf.zeros(),
        order: l.state_space()?.order(),
    })
}

/// Runs every analysis of the loop report. `tick` is called once per finished analysis (for a
/// progress bar); the number of calls is [`LOOP_ANALYSES`].
///
/// # Errors
///
/// Bad parameters ([`Error::InvalidParameter`]); the errors of harmonic balance at the loop's gain,
/// of the describing function and of the time-domain checks. An element without linearisation
/// (relays) has no linear analysis and a failed continuation no boundaries: both are noted, not
/// errors.
pub fn compute(
    l: &Loop,
    par: &LoopReportParameters,
    tick: &(dyn Fn(&str) + Sync),
) -> Result<LoopReport> {
    crate::error::require_positive("gain_max", par.gain_max)?;
    l.require_default_history("report --loop")?;
    if par.gain_phase_gains.iter().any(|g| !g.is_finite()) {
        return Err(Error::invalid(
            "gain_phase_gains",
            f64::NAN,
            "must be finite numbers",
        ));
    }
    let summary = summary(l)?;
    let (w0, w1, nw) = par.w_range;
    let ws = log_grid(w0, w1, nw)?;
    chain::warm_table(l);
    let ((lin, (gp, dfs)), (cases, ((bounds, (margins, rate)), ver))) = rayon::join(
        || {
            rayon::join(
                || -> Result<(Option<GainStability>, Option<String>, Option<GainLocus>)> {
                    let r = match l.stable_gains() {
                        Ok(g) => {
                            let (p0, p1) = l.char_poly_parts()?;
                            let rl = crate::linear::root_locus_affine(
                                &p0,
                                &p1,
                                par.gain_max,
                                par.root_locus_points,
                            )?;
                            (Some(g), None, Some(rl))
                        }
                        Err(e @ Error::InvalidParameter { .. }) => {
                            (None, Some(e.to_string()), None)
                        }
                        Err(e) => return Err(e),
                    };
                    tick("linear stability and root locus");
                    Ok(r)
                },
                || {
                    let gp: Vec<LoopGainPhase> = par
                        .gain_phase_gains
                        .iter()
                        .map(|&k| LoopGainPhase {
                            gain: k,
                            points: gain_phase(&l.with_gain(k).linear.transfer_function(), &ws),
                        })
                        .collect();
                    let d = df_lines(l, par);
                    tick("gain-phase and describing function");
                    (gp, d)
                },
            )
        },
        || {
            rayon::join(
                || -> Result<(LoopCase, Vec<LoopCase>)> {
                    let gains = uniform_gains(par.gain_max, par.sweep_points);
                    if l.element.single().is_none() {
                        let r = chain::cases(l, &gains)?;
                        tick("limit cycles");
                        return Ok(r);
                    }
                    let df = l.describing(false)?;
                    let table = DfTable::new(&df, l.search_box())?;
                    let case = l.case_in(&table)?;
                    let sweep = gains
                        .par_iter()
                        .map(|&k| l.with_gain(k).case_in(&table))
                        .collect::<Result<Vec<_>>>()?;
                    tick("limit cycles");
                    Ok((case, sweep))
                },
                || {
                    rayon::join(
                        || {
                            rayon::join(
                                || {
                                    let opts = crate::balance::ContinuationOptions {
                                        a1_max: par.gain_max,
                                        ..Default::default()
                                    };
                                    let r = match chain::boundaries(l, &opts) {
                                        Ok((branches, linear_crossings)) => (
                                            Some(LoopBoundaries {
                                                branches,
                                                linear_crossings,
                                            }),
                                            None,
                                        ),
                                        Err(e) => (None, Some(e.to_string())),
                                    };
                                    tick("boundaries");
                                    r
                                },
                                || {
                                    rayon::join(
                                        || {
                                            // A loop whose margins cannot be computed (no
                                            // time domain, a run that fails) has the reason in
                                            // the report instead.
                                            let r = match l.margins(&par.margins) {
                                                Ok(m) => (Some(m), None),
                                                Err(e) => (None, Some(e.to_string())),
                                            };
                                            tick("margins");
                                            r
                                        },
                                        || rate_limit::compute(l, par),
                                    )
                                },
                            )
                        },
                        || {
                            let r = verify_loop(l, &[l.gain.value], &par.verify).and_then(|rows| {
                                let run = cycle_run(l, &rows, par)?;
                                Ok((rows, run))
                            });
                            tick("time-domain checks");
                            r
                        },
                    )
                },
            )
        },
    );
    let (linear, linear_note, root_locus) = lin?;
    let (case, sweep) = cases?;
    let describing = dfs?;
    let scale = chain::scale(l)?;
    let drawn = gp
        .iter()
        .min_by(|a, b| {
            (a.gain - l.gain.value)
                .abs()
                .total_cmp(&(b.gain - l.gain.value).abs())
        })
        .map(|c| c.points.as_slice())
        .unwrap_or(&[]);
    let cycle_points = case
        .limit_cycles
        .cycles
        .iter()
        .map(|c| {
            let g = l.l_jw(c.w);
            let near = drawn
                .iter()
                .min_by(|a, b| (a.w / c.w).ln().abs().total_cmp(&(b.w / c.w).ln().abs()))
                .map_or(0.0, |p| p.phase_deg);
            let ph = g.arg().to_degrees();
            CyclePoint {
                amplitude: c.sigma * scale,
                w: c.w,
                stability: c.stability,
                branch: c.branch,
                mag: g.norm(),
                phase_deg: ph + 360.0 * ((near - ph) / 360.0).round(),
            }
        })
        .collect();
    let (verify, simulation) = ver?;
    tick("report");
    Ok(LoopReport {
        generator: format!("dfstab {}", env!("CARGO_PKG_VERSION")),
        summary,
        parameters: par.clone(),
        linear,
        linear_note,
        root_locus,
        gain_phase: gp,
        describing,
        case,
        cycle_points,
        sweep,
        boundaries: bounds.0,
        boundaries_note: bounds.1,
        verify,
        simulation,
        margins: margins.0,
        margins_note: margins.1,
        rate_limit: rate?,
    })
}

/// Whether the cycle is stable by harmonic balance (for the drawing code).
pub fn is_stable(s: Stability) -> bool {
    s == Stability::Stable
}
