//! Exact orbits of the general loop: the continuation problem and branch switching.

#![allow(clippy::float_cmp)]

use super::palc::{correct, make, tests_of, trace, trace_from, Eval, Problem, Pt};
use super::*;

pub(super) struct Ctx<'a, const N: usize> {
    pub(super) lp: &'a Loop,
    pub(super) s: &'a ContinuationSettings,
    pub(super) vars: Vec<usize>,
    /// Scales of the variables and of the gain.
    pub(super) r: Vec<f64>,
    pub(super) rp: f64,
    /// A full state for the non-variable entries.
    pub(super) base: [f64; N],
    /// The period of the last recorded point: the return map looks for the section crossing
    /// after half of it. A fixed start period failed once the period had halved along the
    /// branch (the paper's loop at `beta_l = 45` from `a1 = 35` up: the period falls from 2.91 s
    /// to 1.456 s at `a1 = 403`, where the crossing after one period met the bound `t_min` and
    /// the corrector failed).
    pub(super) period: std::cell::Cell<f64>,
    pub(super) beta_limit: Option<f64>,
    /// The time loop at a parameter value, when the parameter is not the loop's gain path.
    pub(super) at: Option<At<'a>>,
}

/// The time loop at a value of the continuation's parameter ([`super::continue_orbit_in`]).
pub(super) type At<'a> = &'a dyn Fn(f64) -> Result<TimeLoop>;

impl<const N: usize> Ctx<'_, N> {
    pub(super) fn gain(&self, z: &DVector<f64>) -> f64 {
        z[self.vars.len()] * self.rp
    }
    pub(super) fn state(&self, z: &DVector<f64>) -> [f64; N] {
        let mut y = self.base;
        for (j, &v) in self.vars.iter().enumerate() {
            y[v] = z[j] * self.r[j];
        }
        y
    }
    pub(super) fn time_loop(&self, p: f64) -> Result<TimeLoop> {
        match self.at {
            Some(at) => at(p),
            None => self.lp.with_gain(p).exact_loop(),
        }
    }
    /// The return map of `model` from the last recorded period, its derivative by `method`.
    pub(super) fn map_for<'m>(
        &self,
        model: &'m Model<N>,
        method: JacobianMethod,
    ) -> crate::time::orbit::ReturnMap<'m, N> {
        return_map_for(model, self.period.get(), &self.s.orbit, method)
    }
    /// The scaled residual `F = (end - y) / r`, its derivative `[D_y F, D_p F]` from the
    /// unscaled map derivative `dp` and the end `end_h` of a run at the gain `p + h`, and the
    /// residual's largest entry.
    pub(super) fn scaled_system(
        &self,
        y: &[f64; N],
        end: &[f64; N],
        dp: &DMatrix<f64>,
        end_h: &[f64; N],
        h: f64,
    ) -> (DVector<f64>, DMatrix<f64>, f64) {
        let k = self.k();
        let f = DVector::from_iterator(
            k,
            self.vars
                .iter()
                .zip(&self.r)
                .map(|(&v, r)| (end[v] - y[v]) / r),
        );
        let mut jf = DMatrix::zeros(k, k + 1);
        for i in 0..k {
            for j in 0..k {
                jf[(i, j)] = dp[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
            let v = self.vars[i];
            jf[(i, k)] = (end_h[v] - end[v]) / h * self.rp / self.r[i];
        }
        let resid = f.amax();
        (f, jf, resid)
    }
    /// The forward-difference step in the gain at `p`.
    pub(super) fn gain_h(&self, p: f64) -> f64 {
        self.s.gain_step * p.abs().max(1.0)
    }
    /// The orbit of a corrected point: the unscaled map derivative from the scaled `D_y F` of
    /// `jf`, the orbit's measures and multipliers by [`finish`] from the state `y`.
    pub(super) fn orbit_of(
        &self,
        model: &Model<N>,
        jf: &DMatrix<f64>,
        y: [f64; N],
        resid: f64,
    ) -> Result<LoopOrbit> {
        let k = self.k();
        let mut map = self.map_for(model, JacobianMethod::FiniteDifferences);
        let dp = DMatrix::from_fn(k, k, |i, j| {
            (jf[(i, j)] + if i == j { 1.0 } else { 0.0 }) * self.r[i] / self.r[j]
        });
        let big = self.r.iter().fold(0.0f64, |m, &x| m.max(x));
        finish(model, &mut map, &self.vars, &self.r, y, &dp, resid, 0, big)
    }
}

impl<const N: usize> Problem for Ctx<'_, N> {
    /// The state at `z`.
    type Data = [f64; N];
    type Point = BranchPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.s
    }
    fn k(&self) -> usize {
        self.vars.len()
    }
    fn rp(&self) -> f64 {
        self.rp
    }

    /// `F` and `[D_y F, D_p F]` (scaled) at `z`.
    fn eval(&self, z: &DVector<f64>) -> Result<Eval<[f64; N]>> {
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut map = self.map_for(&model, JacobianMethod::Exact);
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
        // D_p F by a forward difference in the gain.
        let h = self.gain_h(p);
        let tl2 = self.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let end2 = self
            .map_for(&model2, JacobianMethod::FiniteDifferences)
            .run(y, false)?
            .end;
        let (f, jf, resid) = self.scaled_system(&y, &ret.end, &dp, &end2, h);
        Ok(Eval {
            f,
            jf,
            resid,
            data: y,
        })
    }

    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<[f64; N]>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let k = self.k();
        let p = self.gain(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let orbit = self.orbit_of(&model, &ev.jf, ev.data, ev.resid)?;
        self.period.set(orbit.period);
        Ok(branch_point(p, orbit, self.beta_limit, tau[k]))
    }

    fn equilibrium(&self, p: &BranchPoint) -> bool {
        p.orbit.amplitude <= 1e-7 * self.r.iter().fold(0.0f64, |m, &x| m.max(x))
    }
}

/// The point record of the orbit `orbit` at the parameter `p` (the engine's `beta_l` in rad,
/// the tangent's parameter component), its test values and counts outside the unit circle.
pub(super) fn branch_point(
    p: f64,
    orbit: LoopOrbit,
    beta_limit: Option<f64>,
    tangent_gain: f64,
) -> (BranchPoint, [f64; 3], [usize; 3]) {
    let sigma = beta_limit.map(|bl| orbit.amplitude / bl);
    let symmetric = orbit.bias.abs() <= 1e-7 * orbit.amplitude;
    let (tests, config) = tests_of(&orbit.multipliers);
    (
        BranchPoint {
            gain: p,
            sigma,
            symmetric,
            tangent_gain,
            orbit,
            amplitudes: Vec::new(),
        },
        tests,
        config,
    )
}

/// The working context of a loop continuation from `start` (scales from its period) and its
/// scaled start point.
pub(super) fn loop_ctx<'a, const N: usize>(
    lp: &'a Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    s: &'a ContinuationSettings,
) -> Result<(Ctx<'a, N>, DVector<f64>)> {
    loop_ctx_at(lp, tl, start, s, None)
}

/// [`loop_ctx`] in the parameter of `at` (the time loop there, and the start's value).
pub(super) fn loop_ctx_at<'a, const N: usize>(
    lp: &'a Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    s: &'a ContinuationSettings,
    at: Option<(At<'a>, f64)>,
) -> Result<(Ctx<'a, N>, DVector<f64>)> {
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
    let p0 = at.map_or(lp.gain.value, |a| a.1);
    let beta_limit = match lp.element.single() {
        Some(Element::Engine { beta_limit_deg, .. }) => Some(beta_limit_deg.to_radians()),
        _ => None,
    };
    let ctx = Ctx::<N> {
        lp,
        s,
        vars,
        r,
        rp: p0.abs().max(1.0),
        base: y0,
        period: std::cell::Cell::new(start.period),
        beta_limit,
        at: at.map(|a| a.0),
    };
    let mut z0 = DVector::zeros(k + 1);
    for j in 0..k {
        z0[j] = y0[ctx.vars[j]] / ctx.r[j];
    }
    z0[k] = p0 / ctx.rp;
    Ok((ctx, z0))
}

pub(super) fn continue_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    start: &LoopOrbit,
    direction: f64,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, z0) = loop_ctx::<N>(lp, tl, start, s)?;
    let mut e_p = DVector::zeros(z0.len());
    e_p[z0.len() - 1] = direction.signum();
    trace(&ctx, &z0, &e_p)
}

/// [`continue_n`] in the parameter of `at` ([`super::continue_orbit_in`]).
pub(super) fn continue_at<'a, const N: usize>(
    lp: &'a Loop,
    tl: &TimeLoop,
    at: (At<'a>, f64),
    start: &LoopOrbit,
    direction: f64,
    s: &'a ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, z0) = loop_ctx_at::<N>(lp, tl, start, s, Some(at))?;
    let mut e_p = DVector::zeros(z0.len());
    e_p[z0.len() - 1] = direction.signum();
    trace(&ctx, &z0, &e_p)
}

/// Switches at a located symmetry breaking (or branch point) `bif` of a loop branch onto the
/// branch that crosses there, and continues it (within the gain interval of `settings`): the
/// new branch leaves along the null vector `v` of `DP - I` (scaled; the multiplier +1), so its
/// first point is corrected on the hyperplane `v^T (z - z_b) = eps` (`eps` 1e-3 scaled, then
/// 1e-2 and 1e-4, each sign), which excludes the old branch near the point; a first point that
/// is still half-wave symmetric is rejected at a symmetry breaking. At a symmetry breaking the
/// new branch is one of the pair of mirror-image one-sided orbits.
///
/// # Errors
///
/// Bad settings, or `bif` not a symmetry breaking or branch point ([`Error::InvalidParameter`]);
/// no crossing branch found ([`Error::NoConvergence`]).
pub fn switch_branch(
    lp: &Loop,
    bif: &Bifurcation,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    if !matches!(
        bif.kind,
        BifurcationKind::SymmetryBreaking | BifurcationKind::BranchPoint
    ) {
        return Err(Error::invalid(
            "bif.kind",
            0.0,
            "must be a symmetry breaking or a branch point",
        ));
    }
    let l = lp.with_gain(bif.point.gain);
    let tl = l.exact_loop()?;
    dispatch!(tl.integration_order(), switch_n(&l, &tl, bif, settings))
}

pub(super) fn switch_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    bif: &Bifurcation,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, zb) = loop_ctx::<N>(lp, tl, &bif.point.orbit, s)?;
    let k = ctx.k();
    let ev = ctx.eval(&zb)?;
    let dir = null_direction(ev.jf.columns(0, k).into_owned(), "branch switching")?;
    let want_asym = bif.kind == BifurcationKind::SymmetryBreaking;
    switch_onto(&ctx, &zb, &dir, "branch switching", |first| {
        if want_asym && first.point.symmetric {
            Some("the corrector returned to a symmetric orbit")
        } else {
            None
        }
    })
}

/// The unit right singular vector of the smallest singular value of the square `m`, padded
/// with a zero gain component: the direction of a crossing branch.
pub(super) fn null_direction(m: DMatrix<f64>, what: &'static str) -> Result<DVector<f64>> {
    let k = m.ncols();
    let svd = m.svd(false, true);
    let vt = svd.v_t.ok_or_else(|| Error::Numerical {
        what,
        detail: "no singular vectors".into(),
    })?;
    let (imin, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| Error::Numerical {
            what,
            detail: "empty Jacobian".into(),
        })?;
    let mut dir = DVector::zeros(k + 1);
    for j in 0..k {
        dir[j] = vt[(imin, j)];
    }
    Ok(dir)
}

/// Moves from `zb` onto the branch leaving along `dir`: the first point corrected on the
/// hyperplane `dir^T (z - zb) = eps` (`eps` 1e-3 scaled, then 1e-2 and 1e-4, each sign) and not
/// rejected by `reject` (which says why), then the branch traced from it.
pub(super) fn switch_onto<Q: Problem>(
    pr: &Q,
    zb: &DVector<f64>,
    dir: &DVector<f64>,
    solver: &'static str,
    reject: impl Fn(&Pt<Q::Point>) -> Option<&'static str>,
) -> Result<Continuation<Q::Point>> {
    let mut last = None;
    for eps in [1e-3f64, -1e-3, 1e-2, -1e-2, 1e-4, -1e-4] {
        let d = dir * eps.signum();
        let zp = zb + dir * eps;
        match correct(pr, &zp, &d).and_then(|(z, ev, _)| make(pr, z, ev, &d)) {
            Ok(first) => match reject(&first) {
                None => return trace_from(pr, first),
                Some(why) => {
                    last = Some(Error::NoConvergence {
                        solver,
                        detail: why.into(),
                    })
                }
            },
            Err(e) => last = Some(e),
        }
    }
    Err(last.unwrap_or(Error::NoConvergence {
        solver,
        detail: "no crossing branch".into(),
    }))
}
