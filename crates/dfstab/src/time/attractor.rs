//! What a loop's long motion settles on when no periodic orbit attracts it: the return map, the
//! residence times on either side of a symmetric loop, the largest Lyapunov exponent by two
//! independent methods, a classification with its evidence, and the amplitude band to design
//! against (issue 11, item 4: the switching of the paper's loop at `beta_l = 90 deg`).
//!
//! # Method
//!
//! - **The long run** ([`long_run`]): one continuous event-exact integration
//!   ([`crate::time::sim`]'s driver) of `transient + time` s; from `transient` on, every passage
//!   between two crossings of the Poincaré section `e' = 0` falling is one *return* `k`
//!   ([`SectionReturn`]): its duration, the peak `e` at the section, the extremes of `e`, of the
//!   engine angle `beta` and (vehicle loops) of the attitude `theta` (dense output sampled four
//!   times a step, the best sample refined by golden-section search), and the mean of `e` over
//!   the return (8-point Gauss–Legendre), the *bias* `b_k`.
//! - **The return map** is the list of pairs `(b_k, b_{k+1})` of successive biases (in the
//!   element's units, `sigma` units for the engine: divided by `beta_l`). A periodic orbit is a
//!   point of it, a torus a closed curve, a chaotic set a scatter on a bounded set.
//! - **Residence times**: a symmetric loop (`u(-e) = -u(e)`, `L` real) maps every orbit onto its
//!   mirror image `x -> -x`. The *side* of a return is the sign of its bias; a residence is a
//!   maximal run of returns on one side, its duration in s. At a heteroclinic cycle between the
//!   two mirror-image saddles they grow without bound (geometrically: the mean over the second
//!   half of the run well above that over the first half).
//! - **The largest Lyapunov exponent** ([`Lyapunov`]), along the chain of return maps
//!   `y_{k+1} = P(y_k)` of [`crate::time::orbit`] started from the first section point after the
//!   transient, in the scaled coordinates `y_i / r_i` (`r_i` the largest `|y_i|` over the first
//!   return), as `lambda = sum_k ln g_k / sum_k T_k` (Abramov: the map's exponent per return
//!   divided by the mean return time is the flow's exponent):
//!   - *Benettin* (two nearby trajectories): `w_k = y_k + d0 u_k` (`d0` =
//!     [`AttractorSettings::separation`], `|u_k| = 1`) is mapped beside `y_k`;
//!     `g_k = |P(w_k) - P(y_k)| / d0` and `u_{k+1}` is that difference normalised
//!     (renormalisation at every section crossing). No derivative is used.
//!   - *Tangent propagation*: `v_{k+1} = DP(y_k) v_k / |DP(y_k) v_k|`, `g_k = |DP(y_k) v_k|`, with
//!     the exact derivative of the return map (variational equations, saltation matrices at every
//!     impact, touch and release, and the event map at the section: [`crate::time::monodromy`]).
//!
//!   Both are reported over the whole chain (`T`) and over its first half (`T/2`): their spread is
//!   the convergence evidence.
//! - **The orbits** ([`orbits_at`]): the symmetric orbit (Newton from the long run's last section
//!   point, [`crate::time::orbit::find_orbit`]) and the one-sided pair (Newton from the section
//!   point in the middle of the longest residence on each side), each with its multipliers; the
//!   mirror image of each one-sided orbit is found by Newton from the mirrored point.
//! - **Classification** ([`Classification`]): `Periodic` when the run settles on a limit cycle
//!   (cycle-to-cycle change below 1e-6) and the exponent is negative; `HeteroclinicCycle` when the
//!   residence times grow (second-half mean above twice the first-half mean, and more than
//!   [`MIN_RESIDENCES`] residences); `Chaotic` when the exponent is positive beyond its
//!   uncertainty (`lambda > 3 delta`, `delta` the larger of the two spreads, method against method
//!   and `T` against `T/2`) and the motion stays bounded; `QuasiPeriodic` when it is within its
//!   uncertainty of zero.
//! - **The band** ([`Band`]): minimum, 1st and 99th percentiles and maximum over the returns after
//!   the transient of the per-return half peak-to-peak of `e` (as `sigma`, i.e. over `beta_l`),
//!   of the largest `|beta|` (deg) and of the largest `|theta|` (deg).
//!
//! # Hazards
//!
//! - A finite run cannot prove a heteroclinic cycle or chaos; the classification states what the
//!   run shows and the numbers it rests on.
//! - Grazing returns make the return map non-smooth: the Benettin pair may then take different
//!   event sequences for one return (an outlier of `g_k`); the tangent method takes the one-sided
//!   derivative of the reference's sequence. Their agreement over many returns is the check.
//! - The transient must be long enough to reach the attractor; its default (500 s) is about 150
//!   periods of the paper's loop.
//!
//! # References
//!
//! - G. Benettin, L. Galgani, A. Giorgilli, J.-M. Strelcyn, Lyapunov characteristic exponents for
//!   smooth dynamical systems and for Hamiltonian systems; a method for computing all of them,
//!   Meccanica 15 (1980) 9-20.
//! - P. C. Müller, Calculation of Lyapunov exponents for dynamic systems with discontinuities,
//!   Chaos, Solitons & Fractals 5 (1995) 1671-1681 (saltation matrices in the tangent method).
//! - L. M. Abramov, On the entropy of a flow, Dokl. Akad. Nauk SSSR 128 (1959) (exponents of a
//!   flow from those of its return map).
//! - H. C. Lester, NASA TN D-3035 (1965), eqs. (1)-(6) (the loop).

// Exact comparisons with the stop angle are intended.
#![allow(clippy::float_cmp)]

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::hybrid::{Control, HybridSettings};
use crate::nonlinearity::Element;
use crate::ode::{DenseStep, OdeSettings};
use crate::time::element::{Model, Runner};
use crate::time::measure::{e_range, fundamentals, golden_max, section_crossings, Track};
use crate::time::newton::{newton, Damping, NewtonFailure, NewtonProblem, NewtonSettings};
use crate::time::orbit::OrbitSettings;
use crate::time::orbit::{
    admissible, find_orbit, map_jacobian, return_map_for, scaled_max, section_scales, variables,
    JacobianMethod, LoopOrbit,
};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

/// Fewest residences for a trend of the residence times to count.
pub const MIN_RESIDENCES: usize = 8;

/// The settings of an attractor study, in one place.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AttractorSettings {
    /// Length of the analysed run after the transient, s (default 20000).
    pub time: f64,
    /// Transient left out at the start, s (default 500).
    pub transient: f64,
    /// Relative integration tolerance (default 1e-10; absolute 1e-3 of it).
    pub rtol: f64,
    /// Initial separation `d0` of the Benettin pair, scaled coordinates (default 1e-7).
    pub separation: f64,
}

impl Default for AttractorSettings {
    fn default() -> Self {
        Self {
            time: 20_000.0,
            transient: 500.0,
            rtol: 1e-10,
            separation: 1e-7,
        }
    }
}

impl AttractorSettings {
    /// Checks every field; the error names it.
    pub fn validate(&self) -> Result<()> {
        require_positive("time", self.time)?;
        if !(self.transient.is_finite() && self.transient >= 0.0) {
            return Err(Error::invalid(
                "transient",
                self.transient,
                "must be a finite number >= 0",
            ));
        }
        if !(self.rtol.is_finite() && (1e-13..1e-4).contains(&self.rtol)) {
            return Err(Error::invalid(
                "rtol",
                self.rtol,
                "must be in [1e-13, 1e-4)",
            ));
        }
        if !(self.separation.is_finite() && (1e-12..=1e-3).contains(&self.separation)) {
            return Err(Error::invalid(
                "separation",
                self.separation,
                "must be in [1e-12, 1e-3]",
            ));
        }
        Ok(())
    }

    fn hybrid(&self) -> HybridSettings {
        HybridSettings {
            ode: OdeSettings {
                rtol: self.rtol,
                atol: self.rtol * 1e-3,
                h_max: 0.25,
                max_steps: 100_000_000,
                ..OdeSettings::default()
            },
            max_events: 100_000_000,
            ..HybridSettings::default()
        }
    }

    fn orbit(&self) -> OrbitSettings {
        OrbitSettings {
            rtol: self.rtol,
            ..OrbitSettings::default()
        }
    }
}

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
/// Bad settings or start ([`Error::InvalidParameter`]); integration failures.
pub fn long_run(lp: &Loop, initial: &[f64], settings: &AttractorSettings) -> Result<LongRun> {
    settings.validate()?;
    let tl = lp.time_loop()?;
    let theta = theta_index(lp);
    dispatch!(tl.order(), long_run_n(&tl, theta, initial, settings))
}

fn long_run_n<const N: usize>(
    tl: &TimeLoop,
    theta: Option<usize>,
    initial: &[f64],
    s: &AttractorSettings,
) -> Result<LongRun> {
    let model = Model::<N>::new(tl);
    let y0 = start_state(&model, tl, initial)?;
    let mut runner = Runner::new(&model, 0.0, y0, s.hybrid())?;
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

/// The largest Lyapunov exponent by both methods, over the whole chain and its first half, 1/s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lyapunov {
    /// Benettin's two nearby trajectories over the whole chain.
    pub benettin: f64,
    /// Benettin over the first half of the chain (time `T/2`).
    pub benettin_half: f64,
    /// Tangent propagation with the exact return-map derivative over the whole chain.
    pub tangent: f64,
    /// Tangent propagation over the first half.
    pub tangent_half: f64,
    /// Returns in the chain.
    pub returns: usize,
    /// Time spanned by the chain, s.
    pub time: f64,
    /// The uncertainty `delta`: the larger of `|benettin - tangent|` and the `T` against `T/2`
    /// spreads.
    pub uncertainty: f64,
}

/// The largest Lyapunov exponent of the motion of `lp` from the section point `start` (a state
/// vector at a maximum of `e`, e.g. a point of [`LongRun::section_points`]) over `time` s, by
/// both methods of the module docs; `period` is a guess of the return time (half of it is the
/// shortest return accepted).
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`]); a return map that does not return or
/// diverges ([`Error::NoConvergence`]); a grazing section ([`Error::Numerical`]).
pub fn lyapunov(
    lp: &Loop,
    start: &[f64],
    period: f64,
    time: f64,
    settings: &AttractorSettings,
) -> Result<Lyapunov> {
    settings.validate()?;
    require_positive("period", period)?;
    require_positive("time", time)?;
    let tl = lp.time_loop()?;
    dispatch!(tl.order(), lyapunov_n(&tl, start, period, time, settings))
}

fn lyapunov_n<const N: usize>(
    tl: &TimeLoop,
    start: &[f64],
    period: f64,
    time: f64,
    s: &AttractorSettings,
) -> Result<Lyapunov> {
    let model = Model::<N>::new(tl);
    let os = OrbitSettings {
        max_return: 3.0,
        ..s.orbit()
    };
    let mut exact = return_map_for(&model, period, &os, JacobianMethod::Exact);
    let mut plain = return_map_for(&model, period, &os, JacobianMethod::FiniteDifferences);
    let vars = variables(&model);
    let k = vars.len();
    let mut y = admissible(&model, start_state(&model, tl, start)?);
    let (_, r) = section_scales(&vars, &plain.run(y, false)?.range);
    let d0 = s.separation;
    let unit = |v: &mut Vec<f64>| -> f64 {
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= n);
        n
    };
    let mut u = vec![1.0; k];
    unit(&mut u);
    let mut v = u.clone();
    let (mut sb, mut st, mut t) = (0.0, 0.0, 0.0);
    let mut half: Option<(f64, f64, f64)> = None;
    let mut returns = 0usize;
    while t < time {
        let ret = exact.run(y, false)?;
        // Tangent propagation with the exact derivative (scaled coordinates).
        let dp = map_jacobian(
            &mut exact,
            &vars,
            &r,
            os.fd_step,
            JacobianMethod::Exact,
            &y,
            &ret,
        )?;
        let mut nv: Vec<f64> = (0..k)
            .map(|i| (0..k).map(|j| dp[(i, j)] * r[j] * v[j]).sum::<f64>() / r[i])
            .collect();
        st += unit(&mut nv).ln();
        v = nv;
        // Benettin: the neighbour w = y + d0 u, mapped beside y.
        let mut w = y;
        for (j, &vj) in vars.iter().enumerate() {
            w[vj] += d0 * u[j] * r[j];
        }
        let pw = plain.run(admissible(&model, w), false)?.end;
        let mut du: Vec<f64> = vars
            .iter()
            .zip(&r)
            .map(|(&vi, ri)| (pw[vi] - ret.end[vi]) / ri)
            .collect();
        sb += (unit(&mut du) / d0).ln();
        u = du;
        t += ret.t;
        returns += 1;
        y = admissible(&model, ret.end);
        if half.is_none() && t >= 0.5 * time {
            half = Some((sb / t, st / t, t));
        }
        if !(sb.is_finite() && st.is_finite()) {
            return Err(Error::Numerical {
                what: "Lyapunov exponent",
                detail: format!("a non-finite stretching after {returns} returns"),
            });
        }
    }
    let (bh, th, _) = half.unwrap_or((sb / t, st / t, t));
    let (b, tg) = (sb / t, st / t);
    let uncertainty = (b - tg).abs().max((b - bh).abs()).max((tg - th).abs());
    Ok(Lyapunov {
        benettin: b,
        benettin_half: bh,
        tangent: tg,
        tangent_half: th,
        returns,
        time: t,
        uncertainty,
    })
}

/// A periodic orbit of `returns` passages through the section (a fixed point of `P^K`,
/// `K = returns`), with its multipliers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MultiReturnOrbit {
    /// Returns to the section per period `K`.
    pub returns: usize,
    /// The section point (state vector) it starts from.
    pub state: Vec<f64>,
    /// Period (the sum of the `K` return times), s.
    pub period: f64,
    /// The non-trivial multipliers (eigenvalues of `DP^K`), largest modulus first.
    pub multipliers: Vec<crate::time::orbit::Multiplier>,
    /// Largest modulus of the multipliers.
    pub spectral_radius: f64,
    /// Stable or unstable, from the multipliers.
    pub stability: crate::time::orbit::OrbitStability,
    /// Scaled residual `|P^K(y) - y|` at the returned point.
    pub residual: f64,
}

/// The orbit of `K = returns` returns through the section point nearest `guess` by Newton's
/// method on `P^K(y) - y` (the derivative `DP^K` the product of the exact return-map
/// derivatives along the `K` returns, [`crate::time::monodromy`]; a halving line search), and
/// its multipliers: the eigenvalues of `DP^K` at the fixed point without the one of smallest
/// modulus (the flow direction, which every `DP` maps to zero; the Floquet multiplier 1 of the
/// flow is thus removed). `period` is a guess of one return time. For `K = 1` this is
/// [`find_orbit`]'s orbit.
///
/// # Errors
///
/// Bad arguments ([`Error::InvalidParameter`]); no convergence within `settings.max_iter`
/// iterations or a stalled line search ([`Error::NoConvergence`]).
pub fn find_multi_return_orbit(
    lp: &Loop,
    guess: &[f64],
    period: f64,
    returns: usize,
    settings: &OrbitSettings,
) -> Result<MultiReturnOrbit> {
    require_positive("period", period)?;
    if returns == 0 || returns > 10_000 {
        return Err(Error::invalid(
            "returns",
            returns as f64,
            "must be in [1, 10000]",
        ));
    }
    crate::time::orbit::check_settings(settings)?;
    let tl = lp.time_loop()?;
    dispatch!(tl.order(), multi_n(&tl, guess, period, returns, settings))
}

/// `P^K(y)`, `DP^K(y)` on the variables, and the total time.
fn compose<const N: usize>(
    map: &mut crate::time::orbit::ReturnMap<N>,
    vars: &[usize],
    scale: &[f64],
    fd_step: f64,
    y: [f64; N],
    returns: usize,
) -> Result<([f64; N], nalgebra::DMatrix<f64>, f64)> {
    let k = vars.len();
    let mut m = nalgebra::DMatrix::identity(k, k);
    let mut x = y;
    let mut t = 0.0;
    for _ in 0..returns {
        let ret = map.run(x, false)?;
        let dp = map_jacobian(map, vars, scale, fd_step, JacobianMethod::Exact, &x, &ret)?;
        m = dp * m;
        t += ret.t;
        x = admissible(map.model, ret.end);
    }
    Ok((x, m, t))
}

/// Newton on `P^K(y) - y` as a [`NewtonProblem`]: every evaluation composes the `K` returns
/// and their exact derivatives ([`compose`]), so the direction at an iterate needs no further run.
struct MultiNewton<'m, 'a, const N: usize> {
    map: &'m mut crate::time::orbit::ReturnMap<'a, N>,
    vars: &'m [usize],
    scale: &'m [f64],
    fd_step: f64,
    returns: usize,
}

/// An iterate of [`MultiNewton`]: the section point, `DP^K` there, the total time, the
/// residual and its scaled norm.
struct MultiIterate<const N: usize> {
    y: [f64; N],
    dp: nalgebra::DMatrix<f64>,
    t: f64,
    r: nalgebra::DVector<f64>,
    rn: f64,
}

impl<const N: usize> MultiNewton<'_, '_, N> {
    fn eval(&mut self, y: [f64; N]) -> Result<MultiIterate<N>> {
        let (p, dp, t) = compose(
            self.map,
            self.vars,
            self.scale,
            self.fd_step,
            y,
            self.returns,
        )?;
        let r = nalgebra::DVector::from_iterator(
            self.vars.len(),
            self.vars.iter().map(|&i| p[i] - y[i]),
        );
        let rn = scaled_max(&r, self.scale);
        Ok(MultiIterate { y, dp, t, r, rn })
    }
}

impl<const N: usize> NewtonProblem for MultiNewton<'_, '_, N> {
    type Iterate = MultiIterate<N>;
    fn resid(&self, x: &MultiIterate<N>) -> f64 {
        x.rn
    }
    fn direction(&mut self, x: &MultiIterate<N>) -> Result<Option<nalgebra::DVector<f64>>> {
        let k = self.vars.len();
        let a = &x.dp - nalgebra::DMatrix::identity(k, k);
        Ok(a.lu().solve(&(-&x.r)))
    }
    fn trial(
        &mut self,
        x: &MultiIterate<N>,
        dx: &nalgebra::DVector<f64>,
        lambda: f64,
    ) -> Result<MultiIterate<N>> {
        let mut trial = x.y;
        for (j, &vj) in self.vars.iter().enumerate() {
            trial[vj] += lambda * dx[j];
        }
        let trial = admissible(self.map.model, trial);
        self.eval(trial)
    }
}

fn multi_n<const N: usize>(
    tl: &TimeLoop,
    guess: &[f64],
    period: f64,
    returns: usize,
    s: &OrbitSettings,
) -> Result<MultiReturnOrbit> {
    let model = Model::<N>::new(tl);
    let y = admissible(&model, start_state(&model, tl, guess)?);
    let mut map = return_map_for(&model, period, s, JacobianMethod::Exact);
    let vars = variables(&model);
    let (_, scale) = section_scales(&vars, &map.run(y, false)?.range);
    let no_conv = |detail: String| Error::NoConvergence {
        solver: "multi-return periodic orbit",
        detail,
    };
    let mut pr = MultiNewton {
        map: &mut map,
        vars: &vars,
        scale: &scale,
        fd_step: s.fd_step,
        returns,
    };
    let x0 = pr.eval(y)?;
    let settings = NewtonSettings {
        tol: s.tol,
        max_iter: s.max_iter,
        damping: Damping::Backtrack { halvings: 8 },
        stop_on_stall: false,
    };
    let (x, _) = newton(&mut pr, x0, &settings)?.map_err(|f| {
        no_conv(match f {
            NewtonFailure::MaxIterations { resid } => format!(
                "no {returns}-return orbit within {} Newton iterations (scaled residual {resid:.2e})",
                s.max_iter
            ),
            NewtonFailure::Singular => "singular Newton matrix DP^K - I".into(),
            NewtonFailure::NoDecrease { resid } => {
                format!("Newton's method stalled at scaled residual {resid:.2e}")
            }
            other => format!("Newton's method failed: {other:?}"),
        })
    })?;
    let MultiIterate { y, dp, t, rn, .. } = x;
    let eig = nalgebra::Schur::try_new(dp, f64::EPSILON, 2000)
        .ok_or_else(|| no_conv("the eigenvalues of DP^K did not converge".into()))?
        .complex_eigenvalues();
    let mut mu: Vec<crate::time::orbit::Multiplier> = eig
        .iter()
        .map(|z| crate::time::orbit::Multiplier {
            re: z.re,
            im: z.im,
            abs: z.norm(),
        })
        .collect();
    mu.sort_by(|a, b| b.abs.total_cmp(&a.abs));
    mu.pop();
    let spectral_radius = mu.first().map_or(0.0, |m| m.abs);
    Ok(MultiReturnOrbit {
        returns,
        state: model.unpack(&y),
        period: t,
        multipliers: mu,
        spectral_radius,
        stability: if spectral_radius < 1.0 {
            crate::time::orbit::OrbitStability::Stable
        } else {
            crate::time::orbit::OrbitStability::Unstable
        },
        residual: rn,
    })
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
    /// Half the peak-to-peak of `e` per return, over `beta_l` for the engine (the paper's
    /// `sigma` measure of `beta_c`), else in input units.
    pub sigma: Band,
    /// Largest `|beta|` per return, deg (engine loops).
    pub beta_deg: Option<Band>,
    /// Largest `|theta|` per return, deg (vehicle loops).
    pub theta_deg: Option<Band>,
}

/// What the long motion is (see the module docs for the rules).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AttractorKind {
    /// A stable periodic orbit (of one or several returns).
    Periodic,
    /// Residence times growing without bound: a heteroclinic cycle between mirror-image saddles.
    HeteroclinicCycle,
    /// A zero exponent within its uncertainty, bounded, not periodic: a torus.
    QuasiPeriodic,
    /// A positive exponent beyond its uncertainty, bounded.
    Chaotic,
    /// The motion diverged.
    Diverged,
    /// None of the rules applies to this run (e.g. a negative exponent but no period found yet).
    Undetermined,
}

/// The classification and the numbers it rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Classification {
    /// What it is.
    pub kind: AttractorKind,
    /// Why, in words with the numbers.
    pub reason: String,
    /// Mean residence duration over the first and the second half of the residences, s.
    pub residence_means: Option<[f64; 2]>,
    /// Smallest `K` with the section point repeating after `K` returns (scaled, to 1e-6).
    pub returns_per_period: Option<usize>,
}

/// Everything [`study`] finds (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AttractorStudy {
    /// The loop's gain.
    pub gain: f64,
    /// The unit of the `sigma` measures: `beta_l` in rad for the engine, else 1.
    pub sigma_unit: f64,
    /// The half-wave symmetric period-one orbits found (Newton from the run's section points).
    pub symmetric: Vec<LoopOrbit>,
    /// The one-sided period-one orbits found, each followed by its mirror image.
    pub one_sided: Vec<LoopOrbit>,
    /// The stable orbit the run settles on, when it does.
    pub settled: Option<MultiReturnOrbit>,
    /// The return map: successive biases `(b_k, b_{k+1})` in `sigma` units.
    pub return_map: Vec<[f64; 2]>,
    /// The residences on either side.
    pub residences: Vec<Residence>,
    /// The largest Lyapunov exponent by both methods.
    pub lyapunov: Lyapunov,
    /// What the motion is.
    pub classification: Classification,
    /// The bands to design against.
    pub bands: Bands,
    /// Returns after the transient.
    pub returns: usize,
}

/// The smallest `K <= max_k` with the last section point repeated `K` returns earlier (scaled
/// distance at most `tol`).
fn repeat_period(points: &[Vec<f64>], max_k: usize, tol: f64) -> Option<usize> {
    let n = points.len();
    let last = points.last()?;
    let m = last.len();
    let largest: Vec<f64> = (0..m)
        .map(|i| points.iter().fold(0.0f64, |a, p| a.max(p[i].abs())))
        .collect();
    // A coordinate that vanishes on the section (the state that is `e'` in a companion form,
    // zero to rounding at every maximum of `e`) would be compared to 1e-6 of its own rounding
    // noise: its scale is floored at 1e-3 of the largest coordinate's.
    let floor = 1e-3 * largest.iter().fold(0.0f64, |a, &b| a.max(b));
    let scale: Vec<f64> = largest
        .iter()
        .map(|&s| s.max(floor).max(f64::MIN_POSITIVE))
        .collect();
    (1..=max_k.min(n.saturating_sub(1))).find(|&k| {
        let p = &points[n - 1 - k];
        (0..m).all(|i| (p[i] - last[i]).abs() <= tol * scale[i])
    })
}

/// Whether two orbits are the same (amplitude, bias and period to 1e-6).
fn same(a: &LoopOrbit, b: &LoopOrbit) -> bool {
    let s = a.amplitude.max(b.amplitude);
    (a.amplitude - b.amplitude).abs() <= 1e-6 * s
        && (a.bias - b.bias).abs() <= 1e-6 * s
        && (a.period - b.period).abs() <= 1e-6 * a.period
}

/// The period-one orbits of `lp` that Newton reaches from up to 40 section points of `run`
/// (evenly spaced), split into symmetric ones and one-sided ones (each with its mirror image,
/// from the mirrored section point: a minimum of `e` of the mirror orbit, run on to its next
/// maximum).
///
/// # Errors
///
/// Integration failures of the mirror runs.
pub fn orbits_at(
    lp: &Loop,
    run: &LongRun,
    settings: &AttractorSettings,
) -> Result<(Vec<LoopOrbit>, Vec<LoopOrbit>)> {
    let tl = lp.time_loop()?;
    let os = settings.orbit();
    let n = run.returns.len();
    let mut sym: Vec<LoopOrbit> = Vec::new();
    let mut one: Vec<LoopOrbit> = Vec::new();
    let step = (n / 40).max(1);
    for i in (0..n).step_by(step) {
        let Ok(o) = find_orbit(&tl, &run.section_points[i], run.returns[i].duration, &os) else {
            continue;
        };
        if sym.iter().chain(&one).any(|p| same(p, &o)) {
            continue;
        }
        if o.bias.abs() <= 1e-7 * o.amplitude {
            sym.push(o);
            continue;
        }
        let mirror: Vec<f64> = o.state.iter().map(|x| -x).collect();
        let m = crate::time::sim::simulate(
            &tl,
            &mirror,
            0.9 * o.period,
            &crate::time::sim::TimeSimSettings {
                rtol: settings.rtol,
                atol: settings.rtol * 1e-3,
                ..crate::time::sim::TimeSimSettings::default()
            },
        )?;
        let mo = m
            .crossings
            .first()
            .and_then(|c| find_orbit(&tl, &c.state, o.period, &os).ok());
        one.push(o);
        if let Some(mo) = mo {
            one.push(mo);
        }
    }
    Ok((sym, one))
}

/// The attractor study of `lp` from `initial` (see the module docs): the long run, the return
/// map, the residences, the Lyapunov exponent (both methods over the whole analysed time), the
/// period-one orbits, the settled orbit when there is one, the classification and the bands.
///
/// # Errors
///
/// Bad settings or start ([`Error::InvalidParameter`]); a run with fewer than 4 returns after
/// the transient ([`Error::NoConvergence`]); integration failures.
pub fn study(lp: &Loop, initial: &[f64], settings: &AttractorSettings) -> Result<AttractorStudy> {
    let run = long_run(lp, initial, settings)?;
    let n = run.returns.len();
    if n < 4 {
        return Err(Error::NoConvergence {
            solver: "attractor study",
            detail: format!(
                "{n} returns to the section e' = 0 after the transient ({} s): no oscillation to analyse{}",
                settings.transient,
                if run.diverged { " (the motion diverged)" } else { "" }
            ),
        });
    }
    let unit = match lp.element {
        Element::Engine { beta_limit_deg, .. } => beta_limit_deg.to_radians(),
        _ => 1.0,
    };
    let mean_return = run.returns.iter().map(|r| r.duration).sum::<f64>() / n as f64;
    let lyap = lyapunov(
        lp,
        &run.section_points[0],
        mean_return,
        settings.time,
        settings,
    )?;
    let (symmetric, one_sided) = orbits_at(lp, &run, settings)?;
    let k = repeat_period(&run.section_points, 200, 1e-6);
    let settled = match k {
        Some(k) => {
            let last = n - 1;
            find_multi_return_orbit(
                lp,
                &run.section_points[last],
                mean_return,
                k,
                &settings.orbit(),
            )
            .ok()
        }
        None => None,
    };
    let res = residences(&run.returns);
    let done = &res[..res.len().saturating_sub(1)];
    let residence_means = (done.len() >= 2).then(|| {
        let h = done.len() / 2;
        let mean = |r: &[Residence]| r.iter().map(|x| x.duration).sum::<f64>() / r.len() as f64;
        [mean(&done[..h]), mean(&done[h..])]
    });
    let lam = lyap.tangent;
    let delta = lyap.uncertainty;
    let (kind, reason) = if run.diverged {
        (AttractorKind::Diverged, "the motion diverged".to_string())
    } else if let Some(o) = settled
        .as_ref()
        .filter(|o| o.spectral_radius < 1.0 && lam < 0.0)
    {
        (
            AttractorKind::Periodic,
            format!(
                "the section point repeats after {} returns (period {:.6} s); Newton on the \
                 {}-return map converges (residual {:.1e}) to a stable orbit, spectral radius \
                 {:.6}, ln(rho)/period = {:.6} 1/s against the Lyapunov exponent {:.6} 1/s \
                 (Benettin {:.6})",
                o.returns,
                o.period,
                o.returns,
                o.residual,
                o.spectral_radius,
                o.spectral_radius.ln() / o.period,
                lam,
                lyap.benettin
            ),
        )
    } else if let Some([a, b]) =
        residence_means.filter(|m| done.len() >= MIN_RESIDENCES && m[1] > 2.0 * m[0])
    {
        (
            AttractorKind::HeteroclinicCycle,
            format!(
                "{} residences whose mean duration grows from {a:.3} s (first half) to {b:.3} s \
                 (second half)",
                done.len()
            ),
        )
    } else if lam > 3.0 * delta && lam > 0.0 {
        (
            AttractorKind::Chaotic,
            format!(
                "bounded motion with a positive exponent {lam:.6} 1/s (Benettin {:.6}), above \
                 three times its uncertainty {delta:.1e}",
                lyap.benettin
            ),
        )
    } else if lam.abs() <= 3.0 * delta {
        (
            AttractorKind::QuasiPeriodic,
            format!(
                "bounded, not periodic, exponent {lam:.2e} 1/s within three times its \
                 uncertainty {delta:.1e} of zero"
            ),
        )
    } else {
        (
            AttractorKind::Undetermined,
            format!(
                "exponent {lam:.6} 1/s, but no period of at most 200 returns found and no \
                 growing residences"
            ),
        )
    };
    let sig: Vec<f64> = run
        .returns
        .iter()
        .map(|r| 0.5 * (r.e_max - r.e_min) / unit)
        .collect();
    let engine = matches!(lp.element, Element::Engine { .. });
    let beta: Vec<f64> = run
        .returns
        .iter()
        .map(|r| r.beta_max_abs.to_degrees())
        .collect();
    let theta: Option<Vec<f64>> = run
        .returns
        .iter()
        .map(|r| r.theta_max_abs.map(f64::to_degrees))
        .collect();
    let bands = Bands {
        sigma: Band::of(&sig).ok_or_else(|| Error::Numerical {
            what: "attractor study",
            detail: "non-finite amplitudes".into(),
        })?,
        beta_deg: if engine { Band::of(&beta) } else { None },
        theta_deg: theta.as_deref().and_then(Band::of),
    };
    let return_map = run
        .returns
        .windows(2)
        .map(|w| [w[0].bias / unit, w[1].bias / unit])
        .collect();
    Ok(AttractorStudy {
        gain: lp.gain.value,
        sigma_unit: unit,
        symmetric,
        one_sided,
        settled,
        return_map,
        residences: res,
        lyapunov: lyap,
        classification: Classification {
            kind,
            reason,
            residence_means,
            returns_per_period: k,
        },
        bands,
        returns: n,
    })
}

/// The one-sided orbits of a symmetric loop, by continuation: the symmetric orbit `symmetric`
/// of `lp` continued in the gain towards `toward` ([`crate::time::continuation::continue_orbit`])
/// to its first symmetry breaking, the switch onto the one-sided branch born there
/// ([`crate::time::continuation::switch_branch`]) and that branch continued as far as it goes
/// (within the gain interval between `toward` and the loop's gain). The mirror image of every
/// orbit on it is an orbit too (the loop is symmetric): [`orbits_at`] finds both from a run.
///
/// # Errors
///
/// Those of the continuation; no symmetry breaking on the way ([`Error::NoConvergence`]).
pub fn one_sided_branch(
    lp: &Loop,
    symmetric: &LoopOrbit,
    toward: f64,
) -> Result<crate::time::continuation::Continuation> {
    use crate::time::continuation::{
        continue_orbit, switch_branch, BifurcationKind, ContinuationSettings,
    };
    require_positive("toward", toward.abs())?;
    let g = lp.gain.value;
    let s = ContinuationSettings {
        gain_min: g.min(toward),
        gain_max: g.max(toward),
        ..ContinuationSettings::default()
    };
    let c = continue_orbit(lp, symmetric, toward - g, &s)?;
    let Some(bf) = c
        .bifurcations
        .iter()
        .find(|b| b.kind == BifurcationKind::SymmetryBreaking)
    else {
        return Err(Error::NoConvergence {
            solver: "one-sided orbits",
            detail: format!(
                "no symmetry breaking on the symmetric branch between the gains {g} and {toward}"
            ),
        });
    };
    let mut out = switch_branch(lp, bf, &s)?;
    out.bifurcations.insert(0, bf.clone());
    Ok(out)
}
