//! Event location on the dense output: sign changes of event functions within one step,
//! grazing dips, and root refinement by Brent's method (the *Events* section of
//! [the module tour](super)).

use super::*;

// Events

/// Which crossings of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// From negative to non-negative.
    Rising,
    /// From positive to non-positive.
    Falling,
    /// Both.
    Either,
}

/// The direction of a located crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sense {
    /// `g` went from negative to non-negative.
    Rising,
    /// `g` went from positive to non-positive.
    Falling,
}

impl Direction {
    pub(super) fn admits(self, c: Sense) -> bool {
        matches!(
            (self, c),
            (Direction::Either, _)
                | (Direction::Rising, Sense::Rising)
                | (Direction::Falling, Sense::Falling)
        )
    }
}

/// A located event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit {
    /// Index of the event function that crossed.
    pub index: usize,
    /// Time of the crossing (Brent-refined on the dense output).
    pub t: f64,
    /// Direction of the crossing.
    pub crossing: Sense,
}

/// Largest number of sub-intervals per step for the event search.
pub const MAX_SAMPLES: usize = 32;

/// How events are searched for inside a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventSettings {
    /// Number of sub-intervals each step is sampled on (1 to [`MAX_SAMPLES`]; 8 by default).
    pub samples: usize,
    /// Search for grazing dips between samples (see the module docs). On by default.
    pub grazing_search: bool,
}

impl Default for EventSettings {
    fn default() -> Self {
        Self {
            samples: 8,
            grazing_search: true,
        }
    }
}

/// Brent's bracketed root finder (zeroin) for `f` on `[a, b]` with `f(a) = fa`, `f(b) = fb` of opposite
/// signs (or one of them zero). Returns a point within a few ulps of a root, on the side of `b`: the
/// value there is zero or has the sign of `fb`. (For events this means the returned time lies just
/// after the crossing, so a driver that restarts there sees the new sign.) A thin wrapper of
/// [`crate::roots::brent_after_crossing`], which shares its iteration with [`crate::roots::brent`].
#[inline]
pub fn brent_root(f: impl FnMut(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64) -> f64 {
    crate::roots::brent_after_crossing(f, a, b, fa, fb)
}

/// Searches `[a, c]` (with `s*g` at the interior point `b` below both ends) for a point where `s*g <= 0`,
/// by golden-section minimisation of `s*g`. Returns that point and its value.
pub(super) fn golden_dip(
    mut sg: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut c: f64,
    mut fb: f64,
) -> Option<(f64, f64)> {
    const R: f64 = 0.381_966_011_250_105_1;
    let width0 = c - a;
    for _ in 0..80 {
        if fb <= 0.0 {
            return Some((b, fb));
        }
        if c - a <= 1e-12 * width0 + 4.0 * f64::EPSILON * b.abs() {
            return None;
        }
        // Probe the larger side.
        let (x, left) = if b - a > c - b {
            (b - R * (b - a), true)
        } else {
            (b + R * (c - b), false)
        };
        let fx = sg(x);
        if fx <= 0.0 {
            return Some((x, fx));
        }
        if fx < fb {
            if left {
                c = b;
            } else {
                a = b;
            }
            b = x;
            fb = fx;
        } else if left {
            a = x;
        } else {
            c = x;
        }
    }
    None
}

/// Finds the earliest admitted crossing of the event functions inside `step` (see the module docs for
/// the treatment of a zero at the start, of grazing and of a zero at a sample).
///
/// `g(i, t, y)` evaluates event function `i`; `directions[i]` is its filter. Returns `None` when no
/// admitted crossing lies in `(t0, t1]`.
pub fn locate_first_event<const N: usize, G>(
    step: &DenseStep<N>,
    directions: &[Direction],
    mut g: G,
    settings: &EventSettings,
) -> Option<EventHit>
where
    G: FnMut(usize, f64, &[f64; N]) -> f64,
{
    let m = settings.samples.clamp(1, MAX_SAMPLES);
    let (t0, t1) = (step.t0, step.t1);
    let h = t1 - t0;
    // The states at the samples, shared by all event functions (only the `m + 1` in use are
    // written: a fixed array of `MAX_SAMPLES + 1` would be zeroed whole on every call).
    let mut ys: Vec<[f64; N]> = Vec::with_capacity(m + 1);
    ys.push(step.y0);
    for j in 1..m {
        ys.push(step.eval(t0 + h * (j as f64) / (m as f64)));
    }
    ys.push(step.y1);
    let mut best: Option<EventHit> = None;
    for (idx, &dir) in directions.iter().enumerate() {
        let t_limit = best.map_or(t1, |b| b.t);
        if let Some(hit) = first_crossing(step, &ys, idx, dir, &mut g, m, t_limit, h, settings) {
            match best {
                Some(b) if b.t <= hit.t => {}
                _ => best = Some(hit),
            }
        }
    }
    best
}

#[allow(clippy::too_many_arguments)]
pub(super) fn first_crossing<const N: usize, G>(
    step: &DenseStep<N>,
    ys: &[[f64; N]],
    idx: usize,
    dir: Direction,
    g: &mut G,
    m: usize,
    t_limit: f64,
    h: f64,
    settings: &EventSettings,
) -> Option<EventHit>
where
    G: FnMut(usize, f64, &[f64; N]) -> f64,
{
    let (t0, t1) = (step.t0, step.t1);
    let ge = |t: f64, g: &mut G| -> f64 {
        if t == t1 {
            g(idx, t, &step.y1)
        } else {
            let y = step.eval(t);
            g(idx, t, &y)
        }
    };
    let sample_t = |j: usize| -> f64 {
        if j >= m {
            t1
        } else {
            t0 + h * (j as f64) / (m as f64)
        }
    };
    // Left reference: (t, g) with g != 0.
    let g0 = g(idx, t0, &step.y0);
    let mut hist: [(f64, f64); 3] = [(t0, g0); 3];
    let mut nhist = 1usize;
    let mut j = 1usize;
    if g0 == 0.0 {
        // Zero at the start: the sign just after the start decides; not an event in itself.
        let tp = t0 + h * (2.0f64).powi(-20);
        let gp = ge(tp, g);
        if gp != 0.0 {
            hist[0] = (tp, gp);
        } else {
            let mut found = false;
            while j <= m {
                let t = sample_t(j);
                let gv = g(idx, t, &ys[j]);
                j += 1;
                if gv != 0.0 {
                    hist[0] = (t, gv);
                    found = true;
                    break;
                }
            }
            if !found {
                return None;
            }
        }
    }
    let refine = |ta: f64, ga: f64, tb: f64, gb: f64, g: &mut G| -> f64 {
        let mut f = |t: f64| ge(t, g);
        brent_root(&mut f, ta, tb, ga, gb)
    };
    let crossing_of = |ga: f64| {
        if ga < 0.0 {
            Sense::Rising
        } else {
            Sense::Falling
        }
    };
    while j <= m {
        let t = sample_t(j);
        let gv_sample = j;
        j += 1;
        if hist[nhist - 1].0 >= t_limit {
            // An earlier crossing of another function is already known.
            return None;
        }
        let gv = g(idx, t, &ys[gv_sample]);
        let (ta, ga) = hist[nhist - 1];
        if gv == 0.0 || (gv > 0.0) != (ga > 0.0) {
            let c = crossing_of(ga);
            if dir.admits(c) {
                let tr = if gv == 0.0 {
                    t
                } else {
                    refine(ta, ga, t, gv, g)
                };
                return Some(EventHit {
                    index: idx,
                    t: tr,
                    crossing: c,
                });
            }
            if gv != 0.0 {
                hist[0] = (t, gv);
                nhist = 1;
            }
            continue;
        }
        // Same sign: record and look for a grazing dip.
        if nhist < 3 {
            hist[nhist] = (t, gv);
            nhist += 1;
        } else {
            hist[0] = hist[1];
            hist[1] = hist[2];
            hist[2] = (t, gv);
        }
        if settings.grazing_search && nhist >= 2 {
            let s = if gv > 0.0 { 1.0 } else { -1.0 };
            let sg_at = |t: f64, g: &mut G| s * ge(t, g);
            let mut dip: Option<(f64, f64, f64, f64)> = None; // (a, b, c, s*g(b))
            if nhist == 3 {
                let (ta, ga) = hist[0];
                let (tb, gb) = hist[1];
                let (tc, gc) = hist[2];
                let (fa, fb, fc) = (s * ga, s * gb, s * gc);
                if fb < fa && fb <= fc && fb <= 4.0 * ((fa - fb) + (fc - fb)) {
                    dip = Some((ta, tb, tc, fb));
                }
            }
            // End sub-intervals: a parabola through the last three samples with its vertex inside
            // the first or last sub-interval.
            if dip.is_none() && nhist == 3 && (j == 3 || t == t1) {
                let (xa, fa) = (hist[0].0, s * hist[0].1);
                let (xb, fb) = (hist[1].0, s * hist[1].1);
                let (xc, fc) = (hist[2].0, s * hist[2].1);
                let den = (xb - xa) * (fb - fc) - (xb - xc) * (fb - fa);
                if den != 0.0 {
                    let num = (xb - xa).powi(2) * (fb - fc) - (xb - xc).powi(2) * (fb - fa);
                    let xv = xb - 0.5 * num / den;
                    let (lo, hi) = if j == 3 { (xa, xb) } else { (xb, xc) };
                    if xv > lo && xv < hi {
                        let fv = sg_at(xv, g);
                        let (flo, fhi) = if j == 3 { (fa, fb) } else { (fb, fc) };
                        if fv < flo && fv < fhi && fv <= 4.0 * ((flo - fv) + (fhi - fv)) {
                            dip = Some((lo, xv, hi, fv));
                        }
                    }
                }
            }
            if let Some((a, b, c, fb)) = dip {
                let found = golden_dip(|t| sg_at(t, g), a, b, c, fb);
                if let Some((tx, _)) = found {
                    let gx = ge(tx, g);
                    let ga = s * (s * ge(a, g)).abs().max(f64::MIN_POSITIVE);
                    let cr = crossing_of(ga);
                    if dir.admits(cr) {
                        let tr = refine(a, ga, tx, gx, g);
                        return Some(EventHit {
                            index: idx,
                            t: tr,
                            crossing: cr,
                        });
                    }
                    // The way back out of the dip is the opposite crossing.
                    let back = match cr {
                        Sense::Rising => Sense::Falling,
                        Sense::Falling => Sense::Rising,
                    };
                    if dir.admits(back) && gx != 0.0 {
                        let gc = ge(c, g);
                        if (gc > 0.0) != (gx > 0.0) && gc != 0.0 {
                            let tr = refine(tx, gx, c, gc, g);
                            return Some(EventHit {
                                index: idx,
                                t: tr,
                                crossing: back,
                            });
                        }
                    }
                }
            }
        }
    }
    None
}
