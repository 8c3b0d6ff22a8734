//! The exact margins' branch by pseudo-arclength (the one driver, [`crate::arclength`], through
//! [`crate::time::continuation`]), in the factor and in the delay, with or without a delay (a
//! delayed loop on the delayed return map's palc core, `time/continuation/delayed.rs`): it
//! turns round folds and locates them, where natural continuation ([`Searcher::follow`]) stops
//! short of them; and the point where the orbit's amplitude passes the bound, located by regula
//! falsi on exact orbits at fixed factor or delay.

use super::{measure, Axis, Searcher, Tracked, BEYOND};
use crate::error::{Error, Result};
use crate::labels::BranchEnd;
use crate::time::continuation::{continue_orbit_in, BifurcationKind, ContinuationSettings};
use crate::time::orbit::find_orbit;

use super::super::time::scaled_loop;

/// How a followed branch ended (towards the nominal point).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum TraceEnd {
    /// At the nominal point (its last point there).
    Nominal,
    /// At the far bound of the search.
    Bound,
    /// Elsewhere: the corrector failed, the orbit shrank to the equilibrium, or (natural
    /// continuation) the step fell below the resolution.
    Open,
}

/// A followed branch: its points in order, its located folds (with their brackets in `u`) and
/// its end.
pub(super) struct Traced {
    /// The seed's `u` (the branch's resolution is relative to its distance from the nominal
    /// point).
    pub(super) seed_u: f64,
    pub(super) pts: Vec<Tracked>,
    pub(super) folds: Vec<(Tracked, f64)>,
    pub(super) end: TraceEnd,
}

/// One trace's points, located folds (with their brackets in `u`) and end.
type Branchlet = (Vec<Tracked>, Vec<(Tracked, f64)>, TraceEnd);

/// The nearest extra delay a trace in the delay of a loop without one reaches, relative to the
/// search's far end (the delayed continuation needs a delay; the end there is open).
pub(super) const MIN_EXTRA_DELAY: f64 = 1e-9;

/// The first and largest step (scaled arclength) of a trace on the delayed map. A design's
/// Hopf branch in the delay (amplitude 0.27 to the equilibrium): 54 points at the default
/// steps (0.02 growing to 0.1), 19 at 0.3, 12 at 0.5 (as many as natural continuation took),
/// each ending at the same delay to 4e-9 s.
const DELAYED_STEP: f64 = 0.5;

/// Regula falsi iterations locating the amplitude bound on a branch.
const BOUND_ITERATIONS: usize = 30;

impl Searcher<'_> {
    /// Follows the branch of `seed` towards the nominal point (`g = 1`, or no extra delay) by
    /// pseudo-arclength, round its folds, until it reaches the nominal point or the far bound, shrinks
    /// to the equilibrium or its corrector fails (module docs of [`super`]). A seed whose
    /// amplitude is beyond the bound (the describing function's cycle was not exact) is
    /// followed away from the nominal point too: its orbits may come inside the bound there.
    ///
    /// `far` bounds the search in `u` (the crossing's, or the search's bound); `None` when the
    /// continuation cannot start from the seed (its corrector fails there).
    pub(super) fn follow_arclength(
        &mut self,
        axis: Axis,
        seed: &Tracked,
        far: f64,
    ) -> Result<Option<Traced>> {
        // Towards the nominal point `u = 0` (seeds lie at `u != 0`), first no farther out
        // than just beyond the seed: a branch that turns back there after a fold inside the
        // bound has its margin (everything beyond the seed is farther from the nominal point).
        let towards = -seed.u.signum();
        let amp_bound = self.s.runs.amplitude;
        let short = seed.u.abs() * (1.0 + BEYOND) < far.abs();
        let near_far = if short { seed.u * (1.0 + BEYOND) } else { far };
        let Some((mut pts, mut folds, mut end)) = self.trace(axis, seed, towards, near_far)? else {
            return Ok(None);
        };
        if end == TraceEnd::Bound && short && !folds.iter().any(|(f, _)| f.amp <= amp_bound) {
            // Turned back past the seed with no fold inside the bound: on to `far`.
            let last = pts[pts.len() - 1].clone();
            if let Some((more, more_folds, more_end)) = self.trace(axis, &last, -towards, far)? {
                pts.extend(more.into_iter().skip(1));
                folds.extend(more_folds);
                end = more_end;
            }
        }
        if seed.amp <= amp_bound {
            return Ok(Some(Traced {
                seed_u: seed.u,
                pts,
                folds,
                end,
            }));
        }
        let Some((away, away_folds, _)) = self.trace(axis, seed, -towards, far)? else {
            return Ok(Some(Traced {
                seed_u: seed.u,
                pts,
                folds,
                end,
            }));
        };
        folds.extend(away_folds);
        let mut all: Vec<Tracked> = away.into_iter().rev().collect();
        all.extend(pts.into_iter().skip(1));
        Ok(Some(Traced {
            seed_u: seed.u,
            pts: all,
            folds,
            end,
        }))
    }

    /// One pseudo-arclength trace of the branch of `seed` towards decreasing (`direction < 0`)
    /// or increasing parameter (the factor, or the extra delay) within the search's interval
    /// (between the nominal point and `far`; in the delay of a loop without one, from
    /// [`MIN_EXTRA_DELAY`] times `far`: the continuation needs a delay): its points (the seed
    /// first), its located folds (their brackets in `u`) and its end; `None` when its corrector
    /// fails at the seed.
    fn trace(
        &mut self,
        axis: Axis,
        seed: &Tracked,
        direction: f64,
        far: f64,
    ) -> Result<Option<Branchlet>> {
        let far = axis.param(far);
        // The nominal end of the interval: `g = 1` or no extra delay (`MIN_EXTRA_DELAY far` for
        // a loop without a delay of its own, where the branch's orbit is the nominal loop's
        // to within that delay).
        let near = match axis {
            Axis::Delay if self.tau == 0.0 => MIN_EXTRA_DELAY * far,
            _ => axis.param(0.0),
        };
        let (lo, hi) = if far > near { (near, far) } else { (far, near) };
        let p0 = axis.param(seed.u);
        let budget = self.s.max_orbits.saturating_sub(self.orbits);
        if budget < 2 {
            return Err(self.over_budget());
        }
        let delayed = self.tau > 0.0 || axis == Axis::Delay;
        let d = ContinuationSettings::default();
        let cs = ContinuationSettings {
            max_points: budget,
            gain_min: lo,
            gain_max: hi,
            // On the delayed map the unknowns are the section state and 24 history nodes,
            // each scaled to O(1): a branch is several times longer in scaled arclength than
            // the undelayed one, so the steps are [`DELAYED_STEP`] from the start (the
            // 30-degree tangent test still refuses sharper turns).
            ds: if delayed { DELAYED_STEP } else { d.ds },
            ds_max: if delayed { DELAYED_STEP } else { d.ds_max },
            ..d
        };
        let (base, tau) = (&self.base, self.tau);
        let at = |p: f64| {
            let (g, d) = axis.factor_delay(axis.coord(p));
            scaled_loop(base, tau, g, d)
        };
        self.orbits += 1;
        let Ok(c) = continue_orbit_in(self.lp, &at, p0, &seed.orbit, direction, &cs) else {
            return Ok(None);
        };
        let Some(branch) = c.branches.into_iter().next() else {
            return Ok(None);
        };
        self.orbits += branch.points.len() + c.bifurcations.len();
        if branch.end == BranchEnd::MaxPoints {
            return Err(self.over_budget());
        }
        // A fold's bracket in `u`: relative in the factor, in s in the delay.
        let in_u = |p: f64, bracket: f64| match axis {
            Axis::Delay => bracket,
            _ => bracket / p,
        };
        let track = |gain: f64, orbit| Tracked {
            u: axis.coord(gain),
            amp: measure(&orbit),
            orbit,
        };
        let folds = c
            .bifurcations
            .into_iter()
            .filter(|b| b.kind == BifurcationKind::Fold)
            .map(|b| {
                let g = b.point.gain;
                (track(g, b.point.orbit), in_u(g, b.gain_bracket))
            })
            .collect();
        let end = match branch.end {
            // The last point is corrected exactly onto the bound it crossed.
            BranchEnd::GainBound
                if branch
                    .points
                    .last()
                    .is_some_and(|p| (p.gain - near).abs() <= 1e-12 * near.abs().max(1.0)) =>
            {
                TraceEnd::Nominal
            }
            BranchEnd::GainBound => TraceEnd::Bound,
            _ => TraceEnd::Open,
        };
        let pts = branch
            .points
            .into_iter()
            .map(|p| track(p.gain, p.orbit))
            .collect();
        Ok(Some((pts, folds, end)))
    }

    /// The error of a search that computed `max_orbits` orbits.
    pub(super) fn over_budget(&self) -> Error {
        Error::NoConvergence {
            solver: "exact margin",
            detail: format!(
                "max_orbits = {} orbits computed before the branch ended",
                self.s.max_orbits
            ),
        }
    }

    /// Where the amplitude passes `bound` between the branch's consecutive points `a` and `b`
    /// (on opposite sides of it): `u` there, the orbit there, and the bracket in `u`. Regula
    /// falsi (Illinois) in `u` on exact orbits at fixed `u`, each from the state interpolated
    /// between the bracket's ends; a trial that fails, or leaves the amplitudes' interval (the
    /// orbit of another branch), ends it with the chord's crossing and the bracket so far.
    pub(super) fn amplitude_crossing(
        &mut self,
        axis: Axis,
        a: &Tracked,
        b: &Tracked,
        bound: f64,
    ) -> Result<(f64, Tracked, f64)> {
        let (mut lo, mut hi) = (a.clone(), b.clone());
        let (mut flo, mut fhi) = (lo.amp - bound, hi.amp - bound);
        let (amin, amax) = (a.amp.min(b.amp), a.amp.max(b.amp));
        let mut side = 0i32;
        let chord = |lo: &Tracked, hi: &Tracked, flo: f64, fhi: f64| {
            let f = flo / (flo - fhi);
            lo.u + f * (hi.u - lo.u)
        };
        for _ in 0..BOUND_ITERATIONS {
            let u = chord(&lo, &hi, flo, fhi);
            if (hi.u - lo.u).abs() <= 1e-12 * u.abs().max(1e-12) || self.orbits >= self.s.max_orbits
            {
                break;
            }
            let f = (u - lo.u) / (hi.u - lo.u);
            let guess: Vec<f64> = lo
                .orbit
                .state
                .iter()
                .zip(&hi.orbit.state)
                .map(|(x, y)| x + f * (y - x))
                .collect();
            let period = lo.orbit.period + f * (hi.orbit.period - lo.orbit.period);
            self.orbits += 1;
            let tl = self.at(axis, u)?;
            let Some(orbit) = find_orbit(&tl, &guess, period, &self.s.orbit).ok() else {
                break;
            };
            let amp = measure(&orbit);
            if !(amin..=amax).contains(&amp) {
                break;
            }
            let fm = amp - bound;
            let t = Tracked { u, orbit, amp };
            if fm.abs() <= 1e-12 * bound {
                let br = (hi.u - lo.u).abs();
                return Ok((u, t, br));
            }
            if fm.signum() == flo.signum() {
                (lo, flo) = (t, fm);
                if side == -1 {
                    fhi *= 0.5;
                }
                side = -1;
            } else {
                (hi, fhi) = (t, fm);
                if side == 1 {
                    flo *= 0.5;
                }
                side = 1;
            }
        }
        let u = chord(&lo, &hi, flo, fhi);
        let inside = if lo.amp <= bound {
            lo.clone()
        } else {
            hi.clone()
        };
        Ok((u, inside, (hi.u - lo.u).abs()))
    }
}
