//! The long run of an attractor study: its returns to the section `e' = 0`, their residences
//! on either side and the amplitude bands over them.

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use serde::{Deserialize, Serialize};

use super::AttractorSettings;
use crate::error::Result;
use crate::feedback::Loop;
use crate::hybrid::Control;
use crate::nonlinearity::Element;
use crate::ode::DenseStep;
use crate::time::element::{Model, Runner};
use crate::time::measure::{e_range, fundamentals, golden_max, section_crossings, Track};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

/// One passage between successive crossings of the section `e' = 0` falling.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SectionReturn {
    /// Time of the crossing that ends it, s.
    pub t: f64,
    /// Its duration, s.
    pub duration: f64,
    /// `e` at the crossing that starts it (a maximum of `e`), input units (rad for the engine).
    pub e_peak: f64,
    /// Largest `e` over it.
    pub e_max: f64,
    /// Smallest `e` over it.
    pub e_min: f64,
    /// Mean of `e` over it.
    pub bias: f64,
    /// Largest `|beta|` over it, rad (engine loops; else 0).
    pub beta_max_abs: f64,
    /// Largest `|theta|` over it, rad (vehicle loops; else `None`).
    pub theta_max_abs: Option<f64>,
}

/// The long run's returns (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LongRun {
    /// Every return after the transient, in time order.
    pub returns: Vec<SectionReturn>,
    /// The section points (state vectors) that start each return.
    pub section_points: Vec<Vec<f64>>,
    /// Whether the motion diverged (`|e|` above 1e6 or a non-finite state): the run stops there.
    pub diverged: bool,
}

/// Where the attitude is among the states: `theta` is state 1 of the vehicle realisations
/// ([`crate::plant::VehicleLoop::state_space`]).
fn theta_index(lp: &Loop) -> Option<usize> {
    lp.plant.as_ref().map(|_| 1)
}

/// A kept piece: its interval (the part of the step before an event) and the step.
type Piece<const N: usize> = (f64, f64, DenseStep<N>);

/// Largest `|f|` over `[ta, tb]` of the kept steps: four samples a step, the best refined by
/// golden-section search.
fn max_abs<const N: usize>(
    steps: &[Piece<N>],
    ta: f64,
    tb: f64,
    f: impl Fn(&[f64; N]) -> f64,
) -> f64 {
    let mut best: Option<(f64, usize, f64, f64)> = None;
    for (i, (t0, t1, st)) in steps.iter().enumerate() {
        let (a, b) = (t0.max(ta), t1.min(tb));
        if b < a {
            continue;
        }
        let h = (b - a) / 4.0;
        for q in 0..=4 {
            let t = if q == 4 { b } else { a + h * q as f64 };
            let v = f(&st.eval(t)).abs();
            if best.is_none_or(|m| v > m.0) {
                best = Some((v, i, (t - h).max(a), (t + h).min(b)));
            }
        }
    }
    let Some((v, i, a, b)) = best else {
        return 0.0;
    };
    let st = &steps[i].2;
    v.max(golden_max(|t| f(&st.eval(t)).abs(), a, b))
}

/// The long run of `lp` from `initial` (see the module docs).
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`](crate::Error::InvalidParameter)); integration
/// failures.
pub fn long_run(lp: &Loop, initial: &[f64], settings: &AttractorSettings) -> Result<LongRun> {
    settings.validate()?;
    let tl = super::study_loop(lp)?;
    let theta = theta_index(lp);
    dispatch!(
        tl.integration_order(),
        long_run_n(&tl, theta, initial, settings)
    )
}

fn long_run_n<const N: usize>(
    tl: &TimeLoop,
    theta: Option<usize>,
    initial: &[f64],
    s: &AttractorSettings,
) -> Result<LongRun> {
    let model = Model::<N>::new(tl);
    let y0 = start_state(&model, tl, initial)?;
    // A delayed loop's driver starts from the loop's initial history ([`crate::time::delayed`]).
    let mut runner = Runner::continuing(&model, 0.0, y0, s.hybrid(), None)?;
    let mut tracks: Vec<Track> = Vec::new();
    let mut steps: Vec<Piece<N>> = Vec::new();
    let mut prev = None;
    let mut found: Vec<(f64, [f64; N])> = Vec::new();
    let mut last: Option<(f64, [f64; N])> = None;
    let mut out = LongRun {
        returns: Vec::new(),
        section_points: Vec::new(),
        diverged: false,
    };
    let engine = matches!(model.element, Element::Engine { .. });
    let t_end = s.transient + s.time;
    runner.run(t_end, |seg| {
        let track = Track::of(&model, seg);
        found.clear();
        section_crossings(&model, seg, &track, &mut prev, &mut found);
        if last.is_some() {
            tracks.push(track);
            steps.push((seg.t0, seg.t1, *seg.step));
        }
        for &(tc, yc) in &found {
            if let Some((ta, ya)) = last {
                let (e_max, e_min) = e_range(&tracks, ta, tc).unwrap_or((0.0, 0.0));
                let mean = fundamentals(&model, &tracks, ta, tc, 0.0).0 / (tc - ta);
                out.returns.push(SectionReturn {
                    t: tc,
                    duration: tc - ta,
                    e_peak: model.e(&ya),
                    e_max,
                    e_min,
                    bias: mean,
                    beta_max_abs: if engine {
                        max_abs(&steps, ta, tc, |y| y[N - 2])
                    } else {
                        0.0
                    },
                    theta_max_abs: theta.map(|i| max_abs(&steps, ta, tc, |y| y[i])),
                });
                out.section_points.push(model.unpack(&ya));
                tracks.retain(|p| p.t1 >= tc);
                steps.retain(|p| p.1 >= tc);
            }
            if tc >= s.transient {
                if last.is_none() {
                    tracks.push(Track::of(&model, seg));
                    steps.push((seg.t0, seg.t1, *seg.step));
                }
                last = Some((tc, yc));
            }
        }
        let y1 = seg.step.eval(seg.t1);
        if !(model.e(&y1).abs() <= 1e6 && model.active().all(|k| y1[k].is_finite())) {
            out.diverged = true;
            return Control::Stop;
        }
        Control::Continue
    })?;
    Ok(out)
}

/// A maximal run of returns on one side (the sign of their bias).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Residence {
    /// `+1` (positive bias) or `-1`.
    pub side: i8,
    /// Returns in it.
    pub returns: usize,
    /// Its duration, s.
    pub duration: f64,
}

/// The residences of a list of returns (the last, unfinished one included).
pub fn residences(returns: &[SectionReturn]) -> Vec<Residence> {
    let mut out: Vec<Residence> = Vec::new();
    for r in returns {
        let side = if r.bias >= 0.0 { 1 } else { -1 };
        match out.last_mut() {
            Some(last) if last.side == side => {
                last.returns += 1;
                last.duration += r.duration;
            }
            _ => out.push(Residence {
                side,
                returns: 1,
                duration: r.duration,
            }),
        }
    }
    out
}

/// Minimum, 1st and 99th percentiles (nearest rank) and maximum of a measure over the returns.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Band {
    /// Smallest value.
    pub min: f64,
    /// 1st percentile.
    pub p01: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest value.
    pub max: f64,
}

impl Band {
    /// The band of `values` (`None` when empty or not all finite).
    pub fn of(values: &[f64]) -> Option<Band> {
        if values.is_empty() || !values.iter().all(|v| v.is_finite()) {
            return None;
        }
        let mut v = values.to_vec();
        v.sort_by(f64::total_cmp);
        let rank = |p: f64| v[((p * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1];
        Some(Band {
            min: v[0],
            p01: rank(0.01),
            p99: rank(0.99),
            max: v[v.len() - 1],
        })
    }
}

/// The amplitude bands over the returns after the transient.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Bands {
    /// Half the peak-to-peak of `e` per return, in the element input's units (every loop).
    pub amplitude: Band,
    /// The same over `beta_l`, the paper's `sigma` measure of `beta_c` (engine loops only; absent
    /// from the JSON of other loops, as every engine field).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma: Option<Band>,
    /// Largest `|beta|` per return, deg (engine loops).
    pub beta_deg: Option<Band>,
    /// Largest `|theta|` per return, deg (vehicle loops).
    pub theta_deg: Option<Band>,
}
