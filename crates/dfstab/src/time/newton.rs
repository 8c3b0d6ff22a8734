//! One Newton iteration for the zeros of the time domain: the periodic orbits `P(u) - u = 0` of a
//! return map ([`crate::time::orbit`]) and the continuation's corrector, `P(u; p) - u = 0` with a
//! hyperplane (phase) condition ([`crate::time::continuation`]).
//!
//! The problem supplies the residual's scaled norm, the Newton direction and the evaluation of a
//! trial point ([`NewtonProblem`]); the driver ([`newton`]) owns the iteration: the convergence
//! test, the iteration cap, the globalisation ([`Damping`]) and the outcome, a converged iterate or
//! a typed failure ([`NewtonFailure`]) that the caller words for its users.

use nalgebra::DVector;

use crate::error::Result;

/// A zero problem for [`newton`].
pub(crate) trait NewtonProblem {
    /// An iterate together with whatever its evaluation produced (the map's run, the residual).
    type Iterate;
    /// The scaled residual norm of `x` (converged when at most the tolerance).
    fn resid(&self, x: &Self::Iterate) -> f64;
    /// The Newton direction at `x`, `None` when the Newton matrix is singular.
    ///
    /// # Errors
    ///
    /// Those of computing the Jacobian; they end the iteration.
    fn direction(&mut self, x: &Self::Iterate) -> Result<Option<DVector<f64>>>;
    /// `x + lambda dx`, evaluated.
    ///
    /// # Errors
    ///
    /// Those of the evaluation: they end the iteration under [`Damping::MaxStep`]; a line search
    /// ([`Damping::Backtrack`]) takes a failed trial as one that does not decrease the residual.
    fn trial(&mut self, x: &Self::Iterate, dx: &DVector<f64>, lambda: f64)
        -> Result<Self::Iterate>;
    /// Called with the step `lambda dx` the iteration accepted (for problems that reuse the last
    /// Jacobian).
    fn accepted(&mut self, _dx: &DVector<f64>, _lambda: f64) {}
}

/// How a Newton step is made safe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Damping {
    /// Backtracking: the full step and then up to `halvings - 1` halvings of it, accepting the first
    /// trial that decreases the residual norm.
    Backtrack {
        /// Trials per iteration.
        halvings: usize,
    },
    /// The full step, refused when its largest scaled component exceeds the bound.
    MaxStep(f64),
}

/// The iteration's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NewtonSettings {
    /// Converged when the scaled residual norm is at most this.
    pub tol: f64,
    /// Most Newton steps.
    pub max_iter: usize,
    /// The globalisation.
    pub damping: Damping,
    /// Whether to give up once the iteration has stalled ([`stalled`]).
    pub stop_on_stall: bool,
}

/// Why the iteration stopped without converging.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum NewtonFailure {
    /// The residual norm is not finite.
    NotFinite,
    /// `max_iter` steps were taken; the residual norm reached.
    MaxIterations {
        /// The scaled residual norm at the end.
        resid: f64,
    },
    /// The Newton matrix is singular.
    Singular,
    /// No trial of the line search decreased the residual.
    NoDecrease {
        /// The scaled residual norm where it stopped.
        resid: f64,
    },
    /// The residual stopped falling ([`stalled`]).
    Stalled {
        /// The scaled residual norm where it stopped.
        resid: f64,
        /// Steps taken.
        iterations: usize,
    },
    /// The full step exceeded [`Damping::MaxStep`] (or is not finite).
    StepTooLong {
        /// The largest scaled component of the step.
        step: f64,
        /// Steps taken before it.
        iterations: usize,
    },
}

/// Newton's method from the evaluated `x0`: the converged iterate and the number of steps taken,
/// or why it did not converge.
///
/// # Errors
///
/// Those of [`NewtonProblem::direction`], and of [`NewtonProblem::trial`] under
/// [`Damping::MaxStep`].
pub(crate) fn newton<P: NewtonProblem>(
    pr: &mut P,
    x0: P::Iterate,
    s: &NewtonSettings,
) -> Result<std::result::Result<(P::Iterate, usize), NewtonFailure>> {
    let mut x = x0;
    let mut resids: Vec<f64> = Vec::new();
    loop {
        let it = resids.len();
        let rn = pr.resid(&x);
        if !rn.is_finite() {
            return Ok(Err(NewtonFailure::NotFinite));
        }
        if rn <= s.tol {
            return Ok(Ok((x, it)));
        }
        if it >= s.max_iter {
            return Ok(Err(NewtonFailure::MaxIterations { resid: rn }));
        }
        if s.stop_on_stall && stalled(&resids, rn) {
            return Ok(Err(NewtonFailure::Stalled {
                resid: rn,
                iterations: it,
            }));
        }
        resids.push(rn);
        let Some(dx) = pr.direction(&x)? else {
            return Ok(Err(NewtonFailure::Singular));
        };
        match s.damping {
            Damping::MaxStep(limit) => {
                if !dx.iter().all(|v| v.is_finite()) || dx.amax() > limit {
                    return Ok(Err(NewtonFailure::StepTooLong {
                        step: dx.amax(),
                        iterations: it,
                    }));
                }
                x = pr.trial(&x, &dx, 1.0)?;
                pr.accepted(&dx, 1.0);
            }
            Damping::Backtrack { halvings } => {
                let mut lambda = 1.0;
                let mut next = None;
                for _ in 0..halvings {
                    if let Ok(t) = pr.trial(&x, &dx, lambda) {
                        if pr.resid(&t) < rn {
                            next = Some(t);
                            break;
                        }
                    }
                    lambda *= 0.5;
                }
                let Some(t) = next else {
                    return Ok(Err(NewtonFailure::NoDecrease { resid: rn }));
                };
                x = t;
                pr.accepted(&dx, lambda);
            }
        }
    }
}

/// Whether an iteration whose earlier residuals were `prev` has stalled at `resid`: after three
/// iterations it has not halved the least of the last three residuals. Newton with the exact
/// Jacobian converges quadratically on a smooth stretch; a corrector that cycles, stagnates or
/// creeps (at a corner of the piecewise-smooth map) would otherwise spend every iteration of
/// `max_iter` before the step is halved anyway.
pub(crate) fn stalled(prev: &[f64], resid: f64) -> bool {
    let n = prev.len();
    n >= 3 && resid > 0.5 * prev[n - 3..].iter().fold(f64::INFINITY, |m, &r| m.min(r))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Error;
    use nalgebra::DMatrix;

    /// `P(u) = A u + c` on `R^2`: the fixed point is `(I - A)^-1 c`; with `f(u) = u^3 - 2` in one
    /// variable the iteration is the textbook cube root. Evaluations are counted.
    struct Affine {
        a: DMatrix<f64>,
        c: DVector<f64>,
        trials: usize,
        fail_trials: bool,
    }
    impl NewtonProblem for Affine {
        type Iterate = (DVector<f64>, DVector<f64>);
        fn resid(&self, x: &Self::Iterate) -> f64 {
            x.1.norm()
        }
        fn direction(&mut self, x: &Self::Iterate) -> Result<Option<DVector<f64>>> {
            let m = &self.a - DMatrix::identity(2, 2);
            Ok(m.lu().solve(&(-&x.1)))
        }
        fn trial(
            &mut self,
            x: &Self::Iterate,
            dx: &DVector<f64>,
            lambda: f64,
        ) -> Result<Self::Iterate> {
            self.trials += 1;
            if self.fail_trials {
                return Err(Error::Numerical {
                    what: "test",
                    detail: "no run".into(),
                });
            }
            let u = &x.0 + dx * lambda;
            let r = &self.a * &u + &self.c - &u;
            Ok((u, r))
        }
    }

    fn start(p: &Affine, u: DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let r = &p.a * &u + &p.c - &u;
        (u, r)
    }

    const BACKTRACK: NewtonSettings = NewtonSettings {
        tol: 1e-12,
        max_iter: 30,
        damping: Damping::Backtrack { halvings: 8 },
        stop_on_stall: false,
    };

    #[test]
    fn an_affine_map_converges_in_one_step_to_its_fixed_point() {
        let mut p = Affine {
            a: DMatrix::from_row_slice(2, 2, &[0.5, 0.2, -0.1, 0.3]),
            c: DVector::from_vec(vec![1.0, -2.0]),
            trials: 0,
            fail_trials: false,
        };
        let x0 = start(&p, DVector::from_vec(vec![3.0, 4.0]));
        let (x, it) = newton(&mut p, x0, &BACKTRACK).unwrap().unwrap();
        let exact = (DMatrix::identity(2, 2) - &p.a).lu().solve(&p.c).unwrap();
        assert_eq!(it, 1);
        assert!((x.0 - exact).amax() < 1e-14);
        let x0 = start(&p, DVector::from_vec(vec![3.0, 4.0]));
        let limited = NewtonSettings {
            damping: Damping::MaxStep(0.5),
            ..BACKTRACK
        };
        match newton(&mut p, x0, &limited).unwrap() {
            Err(NewtonFailure::StepTooLong { step, iterations }) => {
                assert!(step > 0.5 && iterations == 0);
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn failures_are_typed() {
        // A multiplier at 1: DP - I is singular.
        let mut p = Affine {
            a: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.5]),
            c: DVector::from_vec(vec![1.0, 0.0]),
            trials: 0,
            fail_trials: false,
        };
        let x0 = start(&p, DVector::from_vec(vec![0.0, 0.0]));
        assert_eq!(
            newton(&mut p, x0, &BACKTRACK).unwrap().unwrap_err(),
            NewtonFailure::Singular
        );
        // Every trial fails: the line search gives up after its 8 trials.
        let mut p = Affine {
            a: DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 0.5]),
            c: DVector::from_vec(vec![1.0, 0.0]),
            trials: 0,
            fail_trials: true,
        };
        let x0 = start(&p, DVector::from_vec(vec![0.0, 0.0]));
        assert_eq!(
            newton(&mut p, x0, &BACKTRACK).unwrap().unwrap_err(),
            NewtonFailure::NoDecrease { resid: 1.0 }
        );
        assert_eq!(p.trials, 8);
        // A non-finite residual and no steps allowed.
        let x0 = (DVector::zeros(2), DVector::from_vec(vec![f64::NAN, 0.0]));
        assert_eq!(
            newton(&mut p, x0, &BACKTRACK).unwrap().unwrap_err(),
            NewtonFailure::NotFinite
        );
        let x0 = start(&p, DVector::from_vec(vec![0.0, 0.0]));
        let none = NewtonSettings {
            max_iter: 0,
            ..BACKTRACK
        };
        assert_eq!(
            newton(&mut p, x0, &none).unwrap().unwrap_err(),
            NewtonFailure::MaxIterations { resid: 1.0 }
        );
    }

    /// The residual histories of the report's exact curves: quadratic and fast linear
    /// convergence go on; a corrector cycling between two points, stagnating or creeping by less
    /// than half over three iterations gives up.
    #[test]
    fn a_corrector_stalls_only_without_progress() {
        let go_on = |h: &[f64]| (1..h.len()).all(|n| !stalled(&h[..n], h[n]));
        assert!(go_on(&[1e-2, 3e-4, 3e-5, 3e-6, 7e-9, 3e-12]));
        assert!(go_on(&[4e-3, 5e-5, 7e-5, 2e-5, 5e-7, 1e-11]));
        assert!(go_on(&[2e-4, 7e-5, 3e-5, 1e-5, 4e-6, 2e-6, 6e-7]));
        // Cycling, stagnating, creeping: stalled at the fourth residual.
        for h in [
            [1e-1, 4e-3, 1e-1, 4e-3],
            [6e-7, 6e-7, 6e-7, 6e-7],
            [1e-4, 9e-5, 6e-5, 4e-5],
        ] {
            assert!(go_on(&h[..3]), "{h:?}");
            assert!(stalled(&h[..3], h[3]), "{h:?}");
        }
        // Never before three iterations.
        assert!(!stalled(&[1e-3, 1e-3], 1e-3));
    }
}
