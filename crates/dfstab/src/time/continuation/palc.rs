//! The continuation core, shared by every problem: predictor, corrector, step control,
//! bifurcation detection and location.

#![allow(clippy::float_cmp)]

use super::*;
use crate::arclength::{follow, Arclength, Flow, Step, StepControl};
use crate::time::newton::{newton, Damping, NewtonFailure, NewtonProblem, NewtonSettings};

// bifurcation detection and location.

/// What the core reads of a point record.
pub(super) trait OnBranch: Clone {
    fn gain(&self) -> f64;
    fn set_gain(&mut self, g: f64);
    fn events(&self) -> usize;
    fn symmetric(&self) -> bool;
    /// Reverses the recorded tangent (its gain component).
    fn flip_tangent(&mut self);
}

impl OnBranch for BranchPoint {
    fn gain(&self) -> f64 {
        self.gain
    }
    fn set_gain(&mut self, g: f64) {
        self.gain = g;
    }
    fn events(&self) -> usize {
        self.orbit.events
    }
    fn symmetric(&self) -> bool {
        self.symmetric
    }
    fn flip_tangent(&mut self) {
        self.tangent_gain = -self.tangent_gain;
    }
}

/// `F` at a point, its scaled Jacobian `[D_y F, D_p F]`, the scaled residual and what the
/// problem keeps of the run.
pub(super) struct Eval<D> {
    pub(super) f: DVector<f64>,
    pub(super) jf: DMatrix<f64>,
    pub(super) resid: f64,
    pub(super) data: D,
}

/// A zero problem `F(z) = 0`, `z = (y / r, p / r_p)` in scaled coordinates.
pub(super) trait Problem {
    type Data;
    type Point: OnBranch;
    fn settings(&self) -> &ContinuationSettings;
    /// Number of state unknowns (`z` has one more, the gain).
    fn k(&self) -> usize;
    /// Scale of the gain.
    fn rp(&self) -> f64;
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<Self::Data>>;
    /// The point record at a converged `z` with unit tangent `tau`, the test values `det(M - I)`,
    /// `det(M + I)`, the Neimark–Sacker product, and the counts outside the unit circle.
    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<Self::Data>,
        tau: &DVector<f64>,
    ) -> Result<(Self::Point, [f64; 3], [usize; 3])>;
    /// Whether the point is the equilibrium (the branch ends there).
    fn equilibrium(&self, p: &Self::Point) -> bool;
    /// Returns to the section (or forcing periods) per period of the orbits.
    fn returns(&self) -> usize {
        1
    }
}

/// A converged point in the working coordinates.
#[derive(Clone)]
pub(super) struct Pt<P> {
    pub(super) z: DVector<f64>,
    pub(super) tau: DVector<f64>,
    pub(super) point: P,
    /// Section matrix test values: `det(M - I)`, `det(M + I)`, the Neimark–Sacker product.
    pub(super) tests: [f64; 3],
    /// Counts outside the unit circle: real positive, real negative, complex.
    pub(super) config: [usize; 3],
}

/// Newton on `F = 0`, `tau^T (z - zp) = 0` from `zp`, for at most `max_iter` iterations.
pub(super) fn correct<Q: Problem>(
    pr: &Q,
    zp: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<(DVector<f64>, Eval<Q::Data>, usize)> {
    correct_with(pr, zp, tau, false)
}

/// [`correct`], giving up early when `stop_on_stall` and the corrector has [`stalled`](crate::time::newton::stalled): for a
/// continuation step, which is then retried with half the step (a closer predictor). Locating a
/// bifurcation keeps every iteration: next to a branch point `DF` is nearly singular and Newton
/// converges only linearly.
pub(super) fn correct_with<Q: Problem>(
    pr: &Q,
    zp: &DVector<f64>,
    tau: &DVector<f64>,
    stop_on_stall: bool,
) -> Result<(DVector<f64>, Eval<Q::Data>, usize)> {
    let s = pr.settings();
    let mut c = Corrector { pr, zp, tau };
    let x0 = (zp.clone(), pr.eval(zp)?);
    let settings = NewtonSettings {
        tol: s.orbit.tol,
        max_iter: s.orbit.max_iter,
        damping: Damping::MaxStep(0.5),
        stop_on_stall,
    };
    match newton(&mut c, x0, &settings)? {
        Ok(((z, ev), it)) => Ok((z, ev, it)),
        Err(f) => Err(Error::NoConvergence {
            solver: "orbit continuation corrector",
            detail: match f {
                NewtonFailure::NotFinite => "a residual that is not finite".to_string(),
                NewtonFailure::MaxIterations { resid } => format!(
                    "no convergence within {} iterations (scaled residual {resid:.1e})",
                    s.orbit.max_iter
                ),
                NewtonFailure::Stalled { resid, iterations } => {
                    format!("stalled at scaled residual {resid:.1e} after {iterations} iterations")
                }
                NewtonFailure::Singular => "a singular extended Jacobian".to_string(),
                NewtonFailure::StepTooLong { step, iterations } => {
                    format!("a Newton step of {step:.2} (scaled) after {iterations} iterations")
                }
                other => format!("{other:?}"),
            },
        }),
    }
}

/// The corrector as a [`NewtonProblem`]: `F(z) = 0` and `tau^T (z - zp) = 0`.
struct Corrector<'a, Q: Problem> {
    pr: &'a Q,
    zp: &'a DVector<f64>,
    tau: &'a DVector<f64>,
}

impl<Q: Problem> NewtonProblem for Corrector<'_, Q> {
    type Iterate = (DVector<f64>, Eval<Q::Data>);
    fn resid(&self, x: &Self::Iterate) -> f64 {
        x.1.resid
    }
    fn direction(&mut self, (z, ev): &Self::Iterate) -> Result<Option<DVector<f64>>> {
        let k = self.pr.k();
        let mut a = DMatrix::zeros(k + 1, k + 1);
        a.view_mut((0, 0), (k, k + 1)).copy_from(&ev.jf);
        a.view_mut((k, 0), (1, k + 1))
            .copy_from(&self.tau.transpose());
        let mut rhs = DVector::zeros(k + 1);
        rhs.rows_mut(0, k).copy_from(&(-&ev.f));
        rhs[k] = -self.tau.dot(&(z - self.zp));
        Ok(a.lu().solve(&rhs))
    }
    fn trial(
        &mut self,
        (z, _): &Self::Iterate,
        dz: &DVector<f64>,
        lambda: f64,
    ) -> Result<Self::Iterate> {
        let z = z + dz * lambda;
        let ev = self.pr.eval(&z)?;
        Ok((z, ev))
    }
}

/// The unit tangent at a point with `[D_y F, D_p F] = jf`, oriented along `prev`.
pub(super) fn tangent(k: usize, jf: &DMatrix<f64>, prev: &DVector<f64>) -> Result<DVector<f64>> {
    let mut a = DMatrix::zeros(k + 1, k + 1);
    a.view_mut((0, 0), (k, k + 1)).copy_from(jf);
    a.view_mut((k, 0), (1, k + 1)).copy_from(&prev.transpose());
    let mut rhs = DVector::zeros(k + 1);
    rhs[k] = 1.0;
    let t = a.lu().solve(&rhs).ok_or_else(|| Error::Numerical {
        what: "orbit continuation",
        detail: "singular extended Jacobian (a branch point)".into(),
    })?;
    let n = t.norm();
    if !(n.is_finite() && n > 0.0) {
        return Err(Error::Numerical {
            what: "orbit continuation",
            detail: "no tangent".into(),
        });
    }
    Ok(t / n)
}

pub(super) fn make<Q: Problem>(
    pr: &Q,
    z: DVector<f64>,
    ev: Eval<Q::Data>,
    prev_tau: &DVector<f64>,
) -> Result<Pt<Q::Point>> {
    let tau = tangent(pr.k(), &ev.jf, prev_tau)?;
    let (point, tests, config) = pr.record(&z, &ev, &tau)?;
    Ok(Pt {
        z,
        tau,
        point,
        tests,
        config,
    })
}

/// Follows the branch from `z0` (corrected at fixed gain first), the first step along `e_p`.
pub(super) fn trace<Q: Problem>(
    pr: &Q,
    z0: &DVector<f64>,
    e_p: &DVector<f64>,
) -> Result<Continuation<Q::Point>> {
    let (z, ev, _) = correct(pr, z0, e_p)?;
    let first = make(pr, z, ev, e_p)?;
    trace_from(pr, first)
}

/// A branch of exact orbits as an [`Arclength`] problem: the predictor `z + ds tau`, the
/// corrector [`correct_with`] (giving up once it stalls) and the point refused when its tangent
/// turns by more than 30 degrees (accepted at steps of at most 1e-4: a corner of a
/// piecewise-smooth branch); the branch ends at the equilibrium, at a gain bound (its last point
/// corrected onto the bound), at the point cap, or when the corrector fails at the least step.
/// The bifurcations between accepted points are located on the way.
struct Tracer<'a, Q: Problem> {
    pr: &'a Q,
    pts: Vec<Pt<Q::Point>>,
    bifs: Vec<Bifurcation<Q::Point>>,
    detail: Option<String>,
}

impl<Q: Problem> Arclength for Tracer<'_, Q> {
    type Point = Pt<Q::Point>;
    type Pred = DVector<f64>;
    type Reject = String;
    type End = BranchEnd;
    fn before_step(&mut self, _: &Pt<Q::Point>) -> Result<Option<BranchEnd>> {
        let max = self.pr.settings().max_points;
        Ok((self.pts.len() >= max).then_some(BranchEnd::MaxPoints))
    }
    fn predict(&self, cur: &Pt<Q::Point>, ds: f64) -> DVector<f64> {
        &cur.z + &cur.tau * ds
    }
    fn correct(
        &mut self,
        cur: &Pt<Q::Point>,
        zp: DVector<f64>,
        ds: f64,
    ) -> Result<Step<Pt<Q::Point>, String>> {
        let pr = self.pr;
        let next = correct_with(pr, &zp, &cur.tau, true)
            .and_then(|(z, ev, it)| make(pr, z, ev, &cur.tau).map(|p| (p, it)));
        Ok(match next {
            // A sharper turn is accepted at small steps: a corner of a piecewise-smooth branch.
            Ok((p, it)) if p.tau.dot(&cur.tau) >= 0.866 || ds <= 1e-4 => Step::Accepted(p, it),
            Ok(_) => Step::Refused("the tangent turned by more than 30 degrees".into()),
            Err(e) => Step::Refused(e.to_string()),
        })
    }
    fn accept(
        &mut self,
        cur: &Pt<Q::Point>,
        mut p: Pt<Q::Point>,
    ) -> Result<Flow<Pt<Q::Point>, BranchEnd>> {
        let pr = self.pr;
        let s = pr.settings();
        let k = pr.k();
        if p.tau.dot(&cur.tau) < 0.866 && p.tau.dot(&(&p.z - &cur.z)) < 0.0 {
            // Past a corner (grazing) the branch may turn by more than 90 degrees: the
            // tangent is oriented along the secant, away from the corner.
            p.tau = -p.tau;
            p.point.flip_tangent();
        }
        let g = p.point.gain();
        if pr.equilibrium(&p.point) {
            return Ok(Flow::End(BranchEnd::Equilibrium));
        }
        if !(s.gain_min..=s.gain_max).contains(&g) {
            // The last point exactly on the bound: corrected at fixed gain from the
            // chord's crossing of the bound.
            let bound = if g > s.gain_max {
                s.gain_max
            } else {
                s.gain_min
            };
            let (g0, g1) = (cur.point.gain(), g);
            let frac = ((bound - g0) / (g1 - g0)).clamp(0.0, 1.0);
            let mut zb = &cur.z + (&p.z - &cur.z) * frac;
            zb[k] = bound / pr.rp();
            let mut e_b = DVector::zeros(k + 1);
            e_b[k] = 1.0;
            let last = correct(pr, &zb, &e_b).and_then(|(z, ev, _)| make(pr, z, ev, &cur.tau));
            if let Ok(mut last) = last {
                last.point.set_gain(bound);
                if s.detect {
                    let mut found = Vec::new();
                    locate_all(pr, cur, &p, self.pts.len() - 1, &mut found);
                    found.retain(|b| (b.point.gain() - bound) * (b.point.gain() - g0) <= 0.0);
                    self.bifs.extend(found);
                }
                self.pts.push(last);
            }
            return Ok(Flow::End(BranchEnd::GainBound));
        }
        if s.detect {
            locate_all(pr, cur, &p, self.pts.len() - 1, &mut self.bifs);
        }
        self.pts.push(p.clone());
        Ok(Flow::Go(p))
    }
    fn rejected(&mut self, _: &Pt<Q::Point>, _: f64, why: String) -> Result<Option<BranchEnd>> {
        self.detail = Some(why);
        Ok(None)
    }
    fn exhausted(&mut self, _: &Pt<Q::Point>, _: f64) -> Result<BranchEnd> {
        Ok(BranchEnd::CorrectorFailed)
    }
}

/// Follows the branch from its first point `first` along its tangent ([`follow`] on a
/// [`Tracer`]).
pub(super) fn trace_from<Q: Problem>(
    pr: &Q,
    first: Pt<Q::Point>,
) -> Result<Continuation<Q::Point>> {
    let s = pr.settings();
    let ctl = StepControl {
        initial: s.ds,
        min: s.ds_min,
        max: s.ds_max,
        grow_within: 3,
        shrink_beyond: Some((5, 0.7)),
    };
    let mut tr = Tracer {
        pr,
        pts: vec![first.clone()],
        bifs: Vec::new(),
        detail: None,
    };
    let end = follow(&mut tr, first, &ctl)?;
    let detail = if matches!(end, BranchEnd::MaxPoints | BranchEnd::GainBound) {
        None
    } else {
        tr.detail
    };
    Ok(Continuation {
        branches: vec![Branch {
            points: tr.pts.into_iter().map(|p| p.point).collect(),
            end,
            detail,
            returns: pr.returns(),
        }],
        bifurcations: tr.bifs,
    })
}

/// Detects the bifurcations between consecutive points `a` and `b` and locates each.
pub(super) fn locate_all<Q: Problem>(
    pr: &Q,
    a: &Pt<Q::Point>,
    b: &Pt<Q::Point>,
    after: usize,
    out: &mut Vec<Bifurcation<Q::Point>>,
) {
    let k = pr.k();
    let mut kinds: Vec<(BifurcationKind, usize)> = Vec::new();
    let fold = a.tau[k].signum() != b.tau[k].signum();
    if a.point.events() != b.point.events() {
        // A grazing: the branch is not smooth there, so the smooth test functions do not apply
        // across it; a turn of the gain across it is a fold at the grazing point (where an
        // impacting orbit is born from a non-impacting one). Both are located by bisection on
        // the event count.
        if fold {
            kinds.push((BifurcationKind::Fold, 4));
        }
        kinds.push((BifurcationKind::Grazing, 4));
    } else {
        let out_a: usize = a.config.iter().sum();
        let out_b: usize = b.config.iter().sum();
        let flips = |t: usize| a.tests[t].signum() != b.tests[t].signum();
        if fold {
            kinds.push((BifurcationKind::Fold, 3));
        } else if out_a != out_b && flips(0) {
            let kind = if a.point.symmetric() {
                BifurcationKind::SymmetryBreaking
            } else {
                BifurcationKind::BranchPoint
            };
            kinds.push((kind, 0));
        }
        if out_a != out_b && flips(1) {
            kinds.push((BifurcationKind::Flip, 1));
        }
        if out_a != out_b && flips(2) && a.config[2] + b.config[2] > 0 {
            kinds.push((BifurcationKind::NeimarkSacker, 2));
        }
    }
    for (kind, test) in kinds {
        if let Some((point, bracket)) = locate(pr, a, b, test) {
            out.push(Bifurcation {
                kind,
                branch: 0,
                after,
                point,
                gain_bracket: bracket,
            });
        }
    }
}

/// Locates the zero of test `test` (0..3: the entries of [`Pt::tests`]; 3: `tau_p`; 4: the event
/// count, by bisection) between `a` and `b` (see the module docs).
pub(super) fn locate<Q: Problem>(
    pr: &Q,
    a: &Pt<Q::Point>,
    b: &Pt<Q::Point>,
    test: usize,
) -> Option<(Q::Point, f64)> {
    let k = pr.k();
    let s = pr.settings();
    let value = |p: &Pt<Q::Point>| -> f64 {
        match test {
            0..=2 => p.tests[test],
            3 => p.tau[k],
            _ => p.point.events() as f64 - a.point.events() as f64 - 0.5,
        }
    };
    // Trial points on hyperplanes normal to the chord from a to b: the branch crosses each once
    // also when it turns by more than 90 degrees between them (a corner at a grazing).
    let chord = &b.z - &a.z;
    let len = chord.norm();
    if !(len.is_finite() && len > 0.0) {
        return None;
    }
    let dir = chord / len;
    let at = |sv: f64| -> Option<Pt<Q::Point>> {
        let zp = &a.z + &dir * sv;
        let (z, ev, _) = correct(pr, &zp, &dir).ok()?;
        make(pr, z, ev, &a.tau).ok()
    };
    let (mut sa, mut fa, mut ga) = (0.0, value(a), a.point.gain());
    let (mut sb, mut fb, mut gb) = (len, value(b), b.point.gain());
    let mut best = b.clone();
    let mut side = 0i32;
    for _ in 0..s.max_locate {
        let tol = s.locate_tol * ga.abs().max(1.0);
        if (gb - ga).abs() <= tol || (sb - sa).abs() <= 1e-14 {
            break;
        }
        let sm = if test == 4 {
            0.5 * (sa + sb)
        } else {
            let x = (sa * fb - sb * fa) / (fb - fa);
            if x.is_finite() && x > sa && x < sb {
                x
            } else {
                0.5 * (sa + sb)
            }
        };
        // A trial that fails (the corrector near a grazing) ends the search with the bracket so far.
        let Some(pm) = at(sm) else {
            break;
        };
        let fm = value(&pm);
        if fm.signum() == fa.signum() {
            (sa, fa, ga) = (sm, fm, pm.point.gain());
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (sb, fb, gb) = (sm, fm, pm.point.gain());
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        best = pm;
    }
    Some((best.point, (gb - ga).abs()))
}

/// The test functions and the counts outside the unit circle of a multiplier set.
pub(super) fn tests_of(mu: &[Multiplier]) -> ([f64; 3], [usize; 3]) {
    use num_complex::Complex64 as C;
    let z: Vec<C> = mu.iter().map(|m| C::new(m.re, m.im)).collect();
    let one = C::new(1.0, 0.0);
    let fold = z.iter().fold(one, |a, &m| a * (m - one)).re;
    let flip = z.iter().fold(one, |a, &m| a * (m + one)).re;
    let mut ns = one;
    for i in 0..z.len() {
        for j in i + 1..z.len() {
            ns *= z[i] * z[j] - one;
        }
    }
    let mut config = [0usize; 3];
    for m in mu {
        if m.abs > 1.0 {
            let real = m.im.abs() <= 1e-9 * m.abs.max(1e-300);
            let slot = match (real, m.re > 0.0) {
                (true, true) => 0,
                (true, false) => 1,
                _ => 2,
            };
            config[slot] += 1;
        }
    }
    ([fold, flip, ns.re], config)
}
