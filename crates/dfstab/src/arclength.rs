//! One pseudo-arclength continuation driver, shared by the harmonic-balance boundaries in the
//! gain ([`crate::balance`]) and the exact periodic orbits in the gain ([`crate::time`]'s
//! continuation).
//!
//! A branch is followed from a converged point: a predictor along the point's unit tangent by
//! the step `ds`, the corrector's call on it, and the step control: a rejected step (the
//! corrector failed, or its point is not acceptable) is halved until it falls below the least
//! step; an accepted one grows by 1.5 when the corrector took few iterations (to the largest
//! step) and, optionally, shrinks when it took many. What a point is, its predictor and
//! corrector, and where a branch ends (a fold located, a bound crossed, a closed curve, an
//! equilibrium) belong to the problem ([`Arclength`]); the driver ([`follow`]) owns the loop,
//! the order of its calls and the step.
//!
//! The module imports nothing of the library but its error type: each level that continues a
//! branch implements [`Arclength`] at its own level.

use crate::error::Result;

/// The step control of [`follow`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StepControl {
    /// The first step.
    pub initial: f64,
    /// A step halved below this ends the branch ([`Arclength::exhausted`]).
    pub min: f64,
    /// The largest step.
    pub max: f64,
    /// An accepted step whose corrector took at most this many iterations makes the next step
    /// 1.5 times longer (at most [`StepControl::max`]).
    pub grow_within: usize,
    /// `(n, f)`: an accepted step whose corrector took more than `n` iterations makes the next
    /// step `f` times as long.
    pub shrink_beyond: Option<(usize, f64)>,
}

impl StepControl {
    /// The step after one accepted with `iterations` corrector iterations.
    fn adapt(&self, ds: f64, iterations: usize) -> f64 {
        if iterations <= self.grow_within {
            return (ds * 1.5).min(self.max);
        }
        match self.shrink_beyond {
            Some((n, f)) if iterations > n => ds * f,
            _ => ds,
        }
    }
}

/// What the corrector of [`Arclength::correct`] gives.
pub(crate) enum Step<P, R> {
    /// A converged, acceptable point and the corrector's iterations.
    Accepted(P, usize),
    /// Why the point is refused (the step is then halved).
    Refused(R),
}

/// What [`Arclength::accept`] makes of an accepted point.
pub(crate) enum Flow<P, E> {
    /// Go on from this point.
    Go(P),
    /// The branch ends here.
    End(E),
}

/// A branch to follow by [`follow`].
pub(crate) trait Arclength {
    /// A converged point with its tangent (the current point of the driver).
    type Point;
    /// A predicted point.
    type Pred;
    /// Why the corrector's point was refused.
    type Reject;
    /// How the branch ends.
    type End;
    /// Called before every step: an end (a point cap reached, a cancelled run) or `None`.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn before_step(&mut self, cur: &Self::Point) -> Result<Option<Self::End>>;
    /// The predictor from `cur` by the step `ds`.
    fn predict(&self, cur: &Self::Point, ds: f64) -> Self::Pred;
    /// The corrector from the predicted `zp`: the converged point and its iterations, or why it
    /// is refused.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn correct(
        &mut self,
        cur: &Self::Point,
        zp: Self::Pred,
        ds: f64,
    ) -> Result<Step<Self::Point, Self::Reject>>;
    /// An accepted point after `cur`: recorded (with its tangent) and gone on from, or an end.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn accept(
        &mut self,
        cur: &Self::Point,
        next: Self::Point,
    ) -> Result<Flow<Self::Point, Self::End>>;
    /// Called after an accepted step with the adapted next step: an end or `None`.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn after_step(&mut self, _cur: &Self::Point, _ds: f64) -> Result<Option<Self::End>> {
        Ok(None)
    }
    /// A step `ds` from `cur` was refused for `why`, before it is halved: an end or `None`.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn rejected(
        &mut self,
        cur: &Self::Point,
        ds: f64,
        why: Self::Reject,
    ) -> Result<Option<Self::End>>;
    /// The step fell below [`StepControl::min`] (it is `ds`): how the branch ends.
    ///
    /// # Errors
    ///
    /// Those of the problem; they end the continuation.
    fn exhausted(&mut self, cur: &Self::Point, ds: f64) -> Result<Self::End>;
}

/// Follows the branch of `pr` from its converged point `first` with the step control `ctl`
/// until the problem ends it; returns the end.
///
/// # Errors
///
/// Those of the problem's calls.
pub(crate) fn follow<A: Arclength>(
    pr: &mut A,
    first: A::Point,
    ctl: &StepControl,
) -> Result<A::End> {
    let mut cur = first;
    let mut ds = ctl.initial;
    loop {
        if let Some(end) = pr.before_step(&cur)? {
            return Ok(end);
        }
        let zp = pr.predict(&cur, ds);
        match pr.correct(&cur, zp, ds)? {
            Step::Accepted(next, iterations) => {
                match pr.accept(&cur, next)? {
                    Flow::Go(p) => cur = p,
                    Flow::End(end) => return Ok(end),
                }
                ds = ctl.adapt(ds, iterations);
                if let Some(end) = pr.after_step(&cur, ds)? {
                    return Ok(end);
                }
            }
            Step::Refused(why) => {
                if let Some(end) = pr.rejected(&cur, ds, why)? {
                    return Ok(end);
                }
                ds *= 0.5;
                if ds < ctl.min {
                    return pr.exhausted(&cur, ds);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The unit circle `x^2 + y^2 = 1` from `(1, 0)`, with the exact corrector (the radial
    /// projection) taking `it` iterations: the driver goes round it and the problem ends it
    /// when it closes; a corrector refusing every step longer than 0.05 drives the step down
    /// by halvings and grows it back by 1.5 per accepted step.
    struct Circle {
        points: Vec<[f64; 2]>,
        refuse_above: f64,
        iterations: usize,
        steps: Vec<f64>,
    }

    impl Arclength for Circle {
        type Point = [f64; 2];
        type Pred = [f64; 2];
        type Reject = ();
        type End = &'static str;
        fn before_step(&mut self, _: &[f64; 2]) -> Result<Option<&'static str>> {
            Ok((self.points.len() >= 10_000).then_some("max points"))
        }
        fn predict(&self, p: &[f64; 2], ds: f64) -> [f64; 2] {
            // The tangent of the counter-clockwise circle at p.
            [p[0] - ds * p[1], p[1] + ds * p[0]]
        }
        fn correct(&mut self, _: &[f64; 2], zp: [f64; 2], ds: f64) -> Result<Step<[f64; 2], ()>> {
            self.steps.push(ds);
            if ds > self.refuse_above {
                return Ok(Step::Refused(()));
            }
            let r = zp[0].hypot(zp[1]);
            Ok(Step::Accepted([zp[0] / r, zp[1] / r], self.iterations))
        }
        fn accept(
            &mut self,
            cur: &[f64; 2],
            next: [f64; 2],
        ) -> Result<Flow<[f64; 2], &'static str>> {
            self.points.push(next);
            if cur[1] < 0.0 && next[1] >= 0.0 {
                return Ok(Flow::End("closed"));
            }
            Ok(Flow::Go(next))
        }
        fn rejected(&mut self, _: &[f64; 2], _: f64, _: ()) -> Result<Option<&'static str>> {
            Ok(None)
        }
        fn exhausted(&mut self, _: &[f64; 2], _: f64) -> Result<&'static str> {
            Ok("exhausted")
        }
    }

    fn close(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!((x - y).abs() <= 1e-15, "{a:?} against {b:?}");
        }
    }

    const CTL: StepControl = StepControl {
        initial: 0.025,
        min: 1e-3,
        max: 0.1,
        grow_within: 3,
        shrink_beyond: Some((5, 0.7)),
    };

    #[test]
    fn goes_round_the_circle_and_closes() {
        let mut c = Circle {
            points: Vec::new(),
            refuse_above: f64::INFINITY,
            iterations: 2,
            steps: Vec::new(),
        };
        assert_eq!(follow(&mut c, [1.0, 0.0], &CTL).unwrap(), "closed");
        // 0.025, 0.0375, 0.05625, 0.084375, then the largest step 0.1.
        close(&c.steps[..5], &[0.025, 0.0375, 0.05625, 0.084375, 0.1]);
        // Every point on the circle; the arc covered is one turn.
        assert!(c
            .points
            .iter()
            .all(|p| (p[0].hypot(p[1]) - 1.0).abs() < 1e-15));
        let turn: f64 = c.steps.iter().map(|&h| h.atan()).sum();
        assert!((turn - 2.0 * std::f64::consts::PI).abs() < 0.1, "{turn}");
    }

    #[test]
    fn refused_steps_are_halved_and_many_iterations_shrink_the_step() {
        let mut c = Circle {
            points: Vec::new(),
            refuse_above: 0.05,
            iterations: 2,
            steps: Vec::new(),
        };
        follow(&mut c, [1.0, 0.0], &CTL).unwrap();
        // 0.025, 0.0375, 0.05625 refused, 0.028125 accepted, 0.0421875, 0.06328125 refused.
        close(
            &c.steps[..6],
            &[0.025, 0.0375, 0.05625, 0.028125, 0.0421875, 0.06328125],
        );
        // No step may pass: halved below the least step, the branch is exhausted.
        let mut c = Circle {
            points: Vec::new(),
            refuse_above: 0.0,
            iterations: 2,
            steps: Vec::new(),
        };
        assert_eq!(follow(&mut c, [1.0, 0.0], &CTL).unwrap(), "exhausted");
        // 0.025 / 2^5 < 1e-3 <= 0.025 / 2^4: five refused steps.
        assert_eq!(c.steps.len(), 5);
        // Slow correctors: 0.025 * 0.7 per step; between 3 and 5 iterations the step is kept.
        for (it, second) in [(6, 0.025 * 0.7), (4, 0.025)] {
            let mut c = Circle {
                points: Vec::new(),
                refuse_above: f64::INFINITY,
                iterations: it,
                steps: Vec::new(),
            };
            follow(&mut c, [1.0, 0.0], &CTL).unwrap();
            close(&c.steps[1..2], &[second]);
        }
    }
}
