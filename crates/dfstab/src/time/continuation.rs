//! Pseudo-arclength continuation of exact periodic orbits of the general loop in its gain, with
//! the detection and location of their bifurcations.
//!
//! # Method
//!
//! A periodic orbit at gain `p` is a zero of `F(y, p) = P(y; p) - y`, `P` the return map of
//! [`crate::time::orbit`] on the Newton variables `y` (the section `e' = 0` falling). In scaled
//! coordinates `z = (y_i / r_i, p / r_p)` (`r_i` the range of component `i` over the first orbit,
//! `r_p = max(|p_0|, 1)`) the branch is followed by Keller's pseudo-arclength method (Kuznetsov
//! 2004, sec. 10.2):
//!
//! - **Predictor** `z_pred = z_j + ds tau_j`, `tau_j` the unit tangent, the null vector of
//!   `[D_y F, D_p F]` oriented by `tau_{j-1}` (`[D_y F, D_p F; tau_{j-1}^T] tau_j = [0; 1]`).
//! - **Corrector**: Newton on `F(z) = 0`, `tau_j^T (z - z_pred) = 0` (a hyperplane through the
//!   predictor). `D_y F = DP - I` is the exact monodromy ([`crate::time::monodromy`]); `D_p F`
//!   is a forward difference in the gain (relative step [`ContinuationSettings::gain_step`]),
//!   which only affects the rate of convergence and the tangent, not the converged orbit.
//! - **Step control**: `ds` grows by 1.5 after a corrector of at most 3 iterations, shrinks by
//!   0.7 after more than 5, is halved after a failure or a turn of the tangent by more than 30
//!   degrees; the branch ends below `ds_min`. At a fold the extended matrix stays regular, so
//!   the branch turns round the fold without special treatment.
//!
//! # Bifurcations
//!
//! Between consecutive points the non-trivial multipliers (eigenvalues of `DP` on the section's
//! tangent space) are counted outside the unit circle: real positive, real negative, complex.
//! The test functions, all smooth along the branch, and what their sign change means:
//!
//! | kind | detected by | located as the zero of |
//! |------|-------------|------------------------|
//! | fold (a multiplier through +1, the branch turns back in the gain) | `tau_p` changes sign | `tau_p` |
//! | symmetry breaking (+1, no turn, half-wave symmetric orbit; else a branch point) | the real positive count changes | `det(M - I)` |
//! | flip (a multiplier through -1) | the real negative count changes | `det(M + I)` |
//! | Neimark–Sacker (a complex pair through the unit circle) | the complex count changes | `prod_{i<j} (mu_i mu_j - 1)` |
//! | grazing (the number of events per period changes) | the event count changes | bisection on the count |
//!
//! with `M` the section matrix. A zero is located on the segment between the points by the
//! Illinois variant of regula falsi in the arclength `s` (each trial point corrected onto the
//! branch on the hyperplane through `z_j + s tau_j`), to [`ContinuationSettings::locate_tol`]
//! in the gain (relative); grazing by bisection to the same tolerance.
//!
//! # Hazards
//!
//! - Near grazing the return map is not smooth (square-root terms): the corrector may need
//!   small steps; the exact monodromy is refused at the tangency itself.
//! - A branch that shrinks to the equilibrium (a Hopf point of the averaged system) or grows
//!   without bound ends with [`BranchEnd::CorrectorFailed`] or [`BranchEnd::Equilibrium`].
//! - Multipliers near zero after a dwell (collapsed maps) are fine; multipliers of equal moduli
//!   crossing together are reported once per kind.
//!
//! # References
//!
//! - Yu. A. Kuznetsov, *Elements of Applied Bifurcation Theory*, 3rd ed., Springer 2004,
//!   ch. 10 (continuation, test functions).
//! - H. B. Keller, Numerical solution of bifurcation and nonlinear eigenvalue problems, in
//!   *Applications of Bifurcation Theory*, Academic Press 1977 (pseudo-arclength).
//! - M. di Bernardo et al., *Piecewise-smooth Dynamical Systems*, Springer 2008, ch. 8
//!   (grazing of periodic orbits).

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::nonlinearity::Element;
use crate::orbit::{Multiplier, OrbitSettings};
use crate::time::element::Model;
use crate::time::orbit::{
    admissible, check_settings, finish, map_jacobian, return_map_for, variables, JacobianMethod,
    LoopOrbit,
};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

/// Tolerances, step bounds and limits of a continuation, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationSettings {
    /// The orbit settings: `tol` (corrector, scaled residual), `max_iter` (corrector iterations),
    /// `rtol`, `max_return`.
    pub orbit: OrbitSettings,
    /// First step in scaled arclength (default 0.02).
    pub ds: f64,
    /// Smallest step: the branch ends below it (default 1e-6).
    pub ds_min: f64,
    /// Largest step (default 0.1).
    pub ds_max: f64,
    /// Largest number of points of a branch (default 200).
    pub max_points: usize,
    /// Gain interval: the branch ends when it leaves it.
    pub gain_min: f64,
    /// Upper end of the gain interval.
    pub gain_max: f64,
    /// Relative forward-difference step of `D_p F` (default 1e-6).
    pub gain_step: f64,
    /// Relative tolerance in the gain of a located bifurcation (default 1e-10).
    pub locate_tol: f64,
    /// Largest number of trial points when locating one bifurcation (default 60).
    pub max_locate: usize,
    /// Whether bifurcations are detected and located (default true).
    pub detect: bool,
}

impl Default for ContinuationSettings {
    fn default() -> Self {
        Self {
            orbit: OrbitSettings {
                max_iter: 12,
                ..OrbitSettings::default()
            },
            ds: 0.02,
            ds_min: 1e-6,
            ds_max: 0.1,
            max_points: 200,
            gain_min: 0.0,
            gain_max: f64::INFINITY,
            gain_step: 1e-6,
            locate_tol: 1e-10,
            max_locate: 60,
            detect: true,
        }
    }
}

impl ContinuationSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        check_settings(&self.orbit)?;
        require_positive("ds", self.ds)?;
        require_positive("ds_min", self.ds_min)?;
        require_positive("ds_max", self.ds_max)?;
        if !(self.ds_min <= self.ds && self.ds <= self.ds_max) {
            return Err(Error::invalid(
                "ds",
                self.ds,
                "must lie in [ds_min, ds_max]",
            ));
        }
        if self.max_points < 2 || self.max_points > 100_000 {
            return Err(Error::invalid(
                "max_points",
                self.max_points as f64,
                "must be in [2, 100000]",
            ));
        }
        if self.gain_min.is_nan() || self.gain_max.is_nan() || self.gain_min >= self.gain_max {
            return Err(Error::invalid(
                "gain_min",
                self.gain_min,
                "must be below gain_max (both not NaN)",
            ));
        }
        require_positive("gain_step", self.gain_step)?;
        require_positive("locate_tol", self.locate_tol)?;
        if self.max_locate == 0 || self.max_locate > 1000 {
            return Err(Error::invalid(
                "max_locate",
                self.max_locate as f64,
                "must be in [1, 1000]",
            ));
        }
        Ok(())
    }
}

/// One point of a branch: the gain and the exact orbit there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BranchPoint {
    /// The gain (the loop's gain path, `a1` for vehicle loops).
    pub gain: f64,
    /// `amplitude / beta_l` for an engine loop (the paper's `sigma`), else `None`.
    pub sigma: Option<f64>,
    /// The orbit (section point, period, fundamental, multipliers, events per period).
    pub orbit: LoopOrbit,
    /// Whether the orbit is half-wave symmetric (`|bias| <= 1e-7 amplitude`).
    pub symmetric: bool,
    /// The gain component of the unit tangent (scaled coordinates); its sign change is a fold.
    pub tangent_gain: f64,
}

/// What kind of bifurcation (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BifurcationKind {
    /// A multiplier through +1 where the branch turns back in the gain: a stable and an unstable
    /// cycle meet.
    Fold,
    /// A multiplier through -1: a period-doubled cycle branches off.
    Flip,
    /// A complex pair of multipliers through the unit circle: a torus branches off.
    NeimarkSacker,
    /// The number of events per period changes: the orbit touches or leaves a stop or surface.
    Grazing,
    /// A multiplier through +1 without a turn on a symmetric orbit: a pair of one-sided orbits
    /// branches off.
    SymmetryBreaking,
    /// A multiplier through +1 without a turn on an asymmetric orbit (transcritical or other).
    BranchPoint,
}

/// A located bifurcation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bifurcation {
    /// Its kind.
    pub kind: BifurcationKind,
    /// Which branch of the result.
    pub branch: usize,
    /// It lies between points `after` and `after + 1` of that branch.
    pub after: usize,
    /// The located point.
    pub point: BranchPoint,
    /// Width of the final bracket in the gain.
    pub gain_bracket: f64,
}

/// Why a branch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BranchEnd {
    /// It left the gain interval.
    GainBound,
    /// It reached `max_points`.
    MaxPoints,
    /// The corrector failed with the step at `ds_min`.
    CorrectorFailed,
    /// The orbit shrank to the equilibrium.
    Equilibrium,
}

/// A continued branch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// The points in the order of continuation.
    pub points: Vec<BranchPoint>,
    /// Why it ended.
    pub end: BranchEnd,
    /// What the last failure said, when it ended on one.
    pub detail: Option<String>,
    /// Returns to the section per period (1; 2 on a period-doubled branch).
    pub returns: usize,
}

/// The branches and the bifurcations found on them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Continuation {
    /// The branches.
    pub branches: Vec<Branch>,
    /// The located bifurcations, in the order found.
    pub bifurcations: Vec<Bifurcation>,
}

/// Continues the orbit `start` of `lp` (at the loop's gain `lp.gain.value`) in the gain, towards
/// increasing gain if `direction > 0` else decreasing, within the gain interval of `settings`.
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`]); no orbit at the start
/// ([`Error::NoConvergence`]). Failures along the branch end it ([`Branch::end`]) instead.
pub fn continue_orbit(
    lp: &Loop,
    start: &LoopOrbit,
    direction: f64,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    if !(direction.is_finite() && direction != 0.0) {
        return Err(Error::invalid(
            "direction",
            direction,
            "must be a non-zero finite number",
        ));
    }
    let tl = lp.time_loop()?;
    dispatch!(tl.order(), continue_n(lp, &tl, start, direction, settings))
}

/// A converged point in the working coordinates.
#[derive(Clone)]
struct Pt {
    z: DVector<f64>,
    tau: DVector<f64>,
    point: BranchPoint,
    /// Section matrix test values: `det(M - I)`, `det(M + I)`, the Neimark–Sacker product.
    tests: [f64; 3],
    /// Counts outside the unit circle: real positive, real negative, complex.
    config: [usize; 3],
}

struct Ctx<'a, const N: usize> {
    lp: &'a Loop,
    s: &'a ContinuationSettings,
    vars: Vec<usize>,
    /// Scales of the variables and of the gain.
    r: Vec<f64>,
    rp: f64,
    /// A full state for the non-variable entries.
    base: [f64; N],
    period: f64,
    beta_limit: Option<f64>,
}

struct Eval<const N: usize> {
    f: DVector<f64>,
    jf: DMatrix<f64>,
    y: [f64; N],
    resid: f64,
}

impl<const N: usize> Ctx<'_, N> {
    fn k(&self) -> usize {
        self.vars.len()
    }
    fn gain(&self, z: &DVector<f64>) -> f64 {
        z[self.k()] * self.rp
    }
    fn state(&self, z: &DVector<f64>) -> [f64; N] {
        let mut y = self.base;
        for (j, &v) in self.vars.iter().enumerate() {
            y[v] = z[j] * self.r[j];
        }
        y
    }
    fn time_loop(&self, p: f64) -> Result<TimeLoop> {
        self.lp.with_gain(p).time_loop()
    }

    /// `F` and `[D_y F, D_p F]` (scaled) at `z`.
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<N>> {
        let k = self.k();
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut map = return_map_for(&model, self.period, &self.s.orbit, JacobianMethod::Exact);
        let y = admissible(&model, self.state(z));
        let ret = map.run(y, false)?;
        let dp = map_jacobian(
            &mut map,
            &self.vars,
            &self.r,
            self.s.orbit.fd_step,
            JacobianMethod::Exact,
            &y,
            &ret,
        )?;
        let f = DVector::from_iterator(
            k,
            self.vars
                .iter()
                .zip(&self.r)
                .map(|(&v, r)| (ret.end[v] - y[v]) / r),
        );
        // D_p F by a forward difference in the gain.
        let h = self.s.gain_step * p.abs().max(1.0);
        let tl2 = self.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let mut map2 = return_map_for(
            &model2,
            self.period,
            &self.s.orbit,
            JacobianMethod::FiniteDifferences,
        );
        let end2 = map2.run(y, false)?.end;
        let mut jf = DMatrix::zeros(k, k + 1);
        for i in 0..k {
            for j in 0..k {
                jf[(i, j)] = dp[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
            let v = self.vars[i];
            jf[(i, k)] = (end2[v] - ret.end[v]) / h * self.rp / self.r[i];
        }
        let resid = f.amax();
        Ok(Eval { f, jf, y, resid })
    }

    /// Newton on `F = 0`, `tau^T (z - zp) = 0` from `zp`.
    fn correct(
        &self,
        zp: &DVector<f64>,
        tau: &DVector<f64>,
    ) -> Result<(DVector<f64>, Eval<N>, usize)> {
        let k = self.k();
        let mut z = zp.clone();
        for it in 0..=self.s.orbit.max_iter {
            let ev = self.eval(&z)?;
            if !ev.resid.is_finite() {
                break;
            }
            if ev.resid <= self.s.orbit.tol {
                return Ok((z, ev, it));
            }
            if it == self.s.orbit.max_iter {
                break;
            }
            let mut a = DMatrix::zeros(k + 1, k + 1);
            a.view_mut((0, 0), (k, k + 1)).copy_from(&ev.jf);
            a.view_mut((k, 0), (1, k + 1)).copy_from(&tau.transpose());
            let mut rhs = DVector::zeros(k + 1);
            rhs.rows_mut(0, k).copy_from(&(-&ev.f));
            rhs[k] = -tau.dot(&(&z - zp));
            let Some(dz) = a.lu().solve(&rhs) else {
                break;
            };
            if !dz.iter().all(|x| x.is_finite()) || dz.amax() > 0.5 {
                break;
            }
            z += dz;
        }
        Err(Error::NoConvergence {
            solver: "orbit continuation corrector",
            detail: format!("no convergence within {} iterations", self.s.orbit.max_iter),
        })
    }

    /// The unit tangent at a point with `[D_y F, D_p F] = jf`, oriented along `prev`.
    fn tangent(&self, jf: &DMatrix<f64>, prev: &DVector<f64>) -> Result<DVector<f64>> {
        let k = self.k();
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

    /// The branch point record at a converged `z`.
    fn point(
        &self,
        z: &DVector<f64>,
        ev: &Eval<N>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let k = self.k();
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut map = return_map_for(
            &model,
            self.period,
            &self.s.orbit,
            JacobianMethod::FiniteDifferences,
        );
        // Unscaled DP from the scaled D_y F.
        let dp = DMatrix::from_fn(k, k, |i, j| {
            (ev.jf[(i, j)] + if i == j { 1.0 } else { 0.0 }) * self.r[i] / self.r[j]
        });
        let big = self.r.iter().fold(0.0f64, |m, &x| m.max(x));
        let orbit = finish(
            &model, &mut map, &self.vars, &self.r, ev.y, &dp, ev.resid, 0, big,
        )?;
        let sigma = self.beta_limit.map(|bl| orbit.amplitude / bl);
        let symmetric = orbit.bias.abs() <= 1e-7 * orbit.amplitude;
        let (tests, config) = tests_of(&orbit.multipliers);
        Ok((
            BranchPoint {
                gain: p,
                sigma,
                symmetric,
                tangent_gain: tau[k],
                orbit,
            },
            tests,
            config,
        ))
    }

    fn make(&self, z: DVector<f64>, ev: Eval<N>, prev_tau: &DVector<f64>) -> Result<Pt> {
        let tau = self.tangent(&ev.jf, prev_tau)?;
        let (point, tests, config) = self.point(&z, &ev, &tau)?;
        Ok(Pt {
            z,
            tau,
            point,
            tests,
            config,
        })
    }
}

/// The test functions and the counts outside the unit circle of a multiplier set.
fn tests_of(mu: &[Multiplier]) -> ([f64; 3], [usize; 3]) {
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

fn continue_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    direction: f64,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let model = Model::<N>::new(tl);
    let y0 = start_state(&model, tl, &start.state)?;
    let vars = variables(&model);
    let k = vars.len();
    // Scales: the largest magnitude of each variable over the start orbit's period.
    let mut map = return_map_for(
        &model,
        start.period,
        &s.orbit,
        JacobianMethod::FiniteDifferences,
    );
    let ret = map.run(admissible(&model, y0), false)?;
    let big = vars.iter().fold(0.0f64, |m, &i| m.max(ret.range[i]));
    let r: Vec<f64> = vars
        .iter()
        .map(|&i| ret.range[i].max(1e-6 * big).max(f64::MIN_POSITIVE))
        .collect();
    let p0 = lp.gain.value;
    let beta_limit = match lp.element {
        Element::Engine { beta_limit_deg, .. } => Some(beta_limit_deg.to_radians()),
        _ => None,
    };
    let ctx = Ctx::<N> {
        lp,
        s,
        vars,
        r,
        rp: p0.abs().max(1.0),
        base: y0,
        period: start.period,
        beta_limit,
    };
    let mut z0 = DVector::zeros(k + 1);
    for j in 0..k {
        z0[j] = y0[ctx.vars[j]] / ctx.r[j];
    }
    z0[k] = p0 / ctx.rp;
    let mut e_p = DVector::zeros(k + 1);
    e_p[k] = direction.signum();
    // The first point: corrected at fixed gain.
    let (z, ev, _) = ctx.correct(&z0, &e_p)?;
    let first = ctx.make(z, ev, &e_p)?;
    let mut pts = vec![first];
    let mut bifs = Vec::new();
    let mut ds = s.ds;
    let mut end = BranchEnd::MaxPoints;
    let mut detail = None;
    while pts.len() < s.max_points {
        let cur = pts.last().cloned().ok_or_else(|| Error::Numerical {
            what: "orbit continuation",
            detail: "empty branch".into(),
        })?;
        let zp = &cur.z + &cur.tau * ds;
        let next = ctx
            .correct(&zp, &cur.tau)
            .and_then(|(z, ev, it)| ctx.make(z, ev, &cur.tau).map(|p| (p, it)));
        match next {
            // A sharper turn is accepted at small steps: a corner of a piecewise-smooth branch.
            Ok((p, it)) if p.tau.dot(&cur.tau) >= 0.866 || ds <= 1e-4 => {
                let g = p.point.gain;
                if p.point.orbit.amplitude <= 1e-7 * ctx.r.iter().fold(0.0f64, |m, &x| m.max(x)) {
                    end = BranchEnd::Equilibrium;
                    break;
                }
                if !(s.gain_min..=s.gain_max).contains(&g) {
                    // The last point exactly on the bound: corrected at fixed gain from the
                    // chord's crossing of the bound.
                    let bound = if g > s.gain_max {
                        s.gain_max
                    } else {
                        s.gain_min
                    };
                    let (g0, g1) = (cur.point.gain, g);
                    let frac = ((bound - g0) / (g1 - g0)).clamp(0.0, 1.0);
                    let mut zb = &cur.z + (&p.z - &cur.z) * frac;
                    zb[k] = bound / ctx.rp;
                    let last = ctx
                        .correct(&zb, &e_p)
                        .and_then(|(z, ev, _)| ctx.make(z, ev, &cur.tau));
                    if let Ok(mut last) = last {
                        last.point.gain = bound;
                        if s.detect {
                            let mut found = Vec::new();
                            locate_all(&ctx, &cur, &p, ds, pts.len() - 1, &mut found);
                            found.retain(|b| (b.point.gain - bound) * (b.point.gain - g0) <= 0.0);
                            bifs.extend(found);
                        }
                        pts.push(last);
                    }
                    end = BranchEnd::GainBound;
                    break;
                }
                if s.detect {
                    locate_all(&ctx, &cur, &p, ds, pts.len() - 1, &mut bifs);
                }
                pts.push(p);
                if it <= 3 {
                    ds = (ds * 1.5).min(s.ds_max);
                } else if it > 5 {
                    ds *= 0.7;
                }
            }
            other => {
                if let Err(e) = other {
                    detail = Some(e.to_string());
                } else {
                    detail = Some("the tangent turned by more than 30 degrees".into());
                }
                ds *= 0.5;
                if ds < s.ds_min {
                    end = BranchEnd::CorrectorFailed;
                    break;
                }
            }
        }
    }
    if end == BranchEnd::MaxPoints {
        detail = None;
    }
    Ok(Continuation {
        branches: vec![Branch {
            points: pts.into_iter().map(|p| p.point).collect(),
            end,
            detail,
            returns: 1,
        }],
        bifurcations: bifs,
    })
}

/// Detects the bifurcations between `a` and `b` (`b` corrected from `a` with step `ds`) and
/// locates each.
fn locate_all<const N: usize>(
    ctx: &Ctx<N>,
    a: &Pt,
    b: &Pt,
    ds: f64,
    after: usize,
    out: &mut Vec<Bifurcation>,
) {
    let k = ctx.k();
    let mut kinds: Vec<(BifurcationKind, usize)> = Vec::new();
    let fold = a.tau[k].signum() != b.tau[k].signum();
    let out_a: usize = a.config.iter().sum();
    let out_b: usize = b.config.iter().sum();
    let flips = |t: usize| a.tests[t].signum() != b.tests[t].signum();
    if fold {
        kinds.push((BifurcationKind::Fold, 3));
    } else if out_a != out_b && flips(0) {
        let kind = if a.point.symmetric {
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
    if a.point.orbit.events != b.point.orbit.events {
        kinds.push((BifurcationKind::Grazing, 4));
    }
    for (kind, test) in kinds {
        if let Some((point, bracket)) = locate(ctx, a, b, ds, test) {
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
/// count, by bisection) on the segment from `a` (see the module docs).
fn locate<const N: usize>(
    ctx: &Ctx<N>,
    a: &Pt,
    b: &Pt,
    ds: f64,
    test: usize,
) -> Option<(BranchPoint, f64)> {
    let k = ctx.k();
    let value = |p: &Pt| -> f64 {
        match test {
            0..=2 => p.tests[test],
            3 => p.tau[k],
            _ => p.point.orbit.events as f64 - a.point.orbit.events as f64 - 0.5,
        }
    };
    let at = |sv: f64| -> Option<Pt> {
        let zp = &a.z + &a.tau * sv;
        let (z, ev, _) = ctx.correct(&zp, &a.tau).ok()?;
        ctx.make(z, ev, &a.tau).ok()
    };
    let (mut sa, mut fa, mut ga) = (0.0, value(a), a.point.gain);
    let (mut sb, mut fb, mut gb) = (ds, value(b), b.point.gain);
    let mut best = b.clone();
    let mut side = 0i32;
    for _ in 0..ctx.s.max_locate {
        let tol = ctx.s.locate_tol * ga.abs().max(1.0);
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
            (sa, fa, ga) = (sm, fm, pm.point.gain);
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            (sb, fb, gb) = (sm, fm, pm.point.gain);
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
        best = pm;
    }
    Some((best.point, (gb - ga).abs()))
}
