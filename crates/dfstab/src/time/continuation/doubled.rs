//! Period doubling of loop orbits: the two-return map.

#![allow(clippy::float_cmp)]

use super::orbits::{loop_ctx, null_direction, switch_onto, Ctx};
use super::palc::{tests_of, Eval, Problem};
use super::*;

/// The two-return problem of a loop: `F(y, p) = P(P(y; p); p) - y` in the scaled coordinates of
/// the period-one context `one`, with `D_y F = DP(y_1) DP(y_0) - I` from the exact monodromy
/// of each return and `D_p F` by a forward difference over both returns.
pub(super) struct Ctx2<'a, const N: usize> {
    one: Ctx<'a, N>,
}

/// Two returns from a state.
pub(super) struct TwoReturns<const N: usize> {
    /// The (admissible) start state.
    y: [f64; N],
    /// The state after both returns.
    end: [f64; N],
    /// The two return times.
    times: [f64; 2],
    /// `DP(y_1) DP(y_0)` on the variables.
    dp: DMatrix<f64>,
    /// Events over both returns.
    events: usize,
}

impl<const N: usize> Ctx2<'_, N> {
    /// Both returns from the state at `z`, with the derivative of the two-return map.
    fn two_returns(&self, z: &DVector<f64>) -> Result<TwoReturns<N>> {
        let c = &self.one;
        let tl = c.time_loop(c.gain(z))?;
        let model = Model::<N>::new(&tl);
        let mut map = c.map_for(&model, JacobianMethod::Exact);
        let y = admissible(&model, c.state(z));
        let fd = c.s.orbit.fd_step;
        let r1 = map.run(y, false)?;
        let d1 = map_jacobian(&mut map, &c.vars, &c.r, fd, JacobianMethod::Exact, &y, &r1)?;
        let y1 = admissible(&model, r1.end);
        let r2 = map.run(y1, false)?;
        let d2 = map_jacobian(&mut map, &c.vars, &c.r, fd, JacobianMethod::Exact, &y1, &r2)?;
        Ok(TwoReturns {
            y,
            end: r2.end,
            times: [r1.t, r2.t],
            dp: d2 * d1,
            events: r1.events + r2.events,
        })
    }
}

impl<const N: usize> Problem for Ctx2<'_, N> {
    type Data = ([f64; N], [f64; 2], usize);
    type Point = BranchPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.one.s
    }
    fn k(&self) -> usize {
        self.one.vars.len()
    }
    fn rp(&self) -> f64 {
        self.one.rp
    }

    fn eval(&self, z: &DVector<f64>) -> Result<Eval<Self::Data>> {
        let c = &self.one;
        let p = c.gain(z);
        let TwoReturns {
            y,
            end,
            times,
            dp,
            events,
        } = self.two_returns(z)?;
        let h = c.gain_h(p);
        let tl2 = c.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let mut map2 = c.map_for(&model2, JacobianMethod::FiniteDifferences);
        let e1 = map2.run(y, false)?.end;
        let end2 = map2.run(admissible(&model2, e1), false)?.end;
        let (f, jf, resid) = c.scaled_system(&y, &end, &dp, &end2, h);
        Ok(Eval {
            f,
            jf,
            resid,
            data: (y, times, events),
        })
    }

    /// The point record: the orbit's multipliers are those of `DP^2`; its period and frequency
    /// are of the two returns, its events the sum over both; the fundamental, bias and peak are
    /// measured over the first return.
    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<Self::Data>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let c = &self.one;
        let k = c.k();
        let p = c.gain(z);
        let tl = c.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let (y, times, events) = ev.data;
        let mut orbit = c.orbit_of(&model, &ev.jf, y, ev.resid)?;
        orbit.period = times[0] + times[1];
        orbit.w = TAU / orbit.period;
        orbit.events = events;
        let sigma = c.beta_limit.map(|bl| orbit.amplitude / bl);
        let (tests, config) = tests_of(&orbit.multipliers);
        Ok((
            BranchPoint {
                gain: p,
                sigma,
                symmetric: false,
                tangent_gain: tau[k],
                orbit,
                amplitudes: Vec::new(),
            },
            tests,
            config,
        ))
    }

    fn equilibrium(&self, p: &BranchPoint) -> bool {
        self.one.equilibrium(p)
    }
    fn returns(&self) -> usize {
        2
    }
}

/// The scaled distance `|P(y) - y|` of the first return of a two-return point: zero on the
/// period-one orbit, the separation of the two returns on the period-doubled one.
pub(super) fn return_gap<const N: usize>(two: &Ctx2<N>, z: &DVector<f64>) -> Result<f64> {
    let c = &two.one;
    let tl = c.time_loop(c.gain(z))?;
    let model = Model::<N>::new(&tl);
    let mut map = c.map_for(&model, JacobianMethod::FiniteDifferences);
    let y = admissible(&model, c.state(z));
    let end = map.run(y, false)?.end;
    Ok(c.vars
        .iter()
        .zip(&c.r)
        .fold(0.0f64, |m, (&v, r)| m.max(((end[v] - y[v]) / r).abs())))
}

/// The period-doubled branch born at a flip `flip` of a loop branch (a located
/// [`BifurcationKind::Flip`] of [`continue_orbit`]), continued in the gain within the interval of
/// `settings` on the two-return map `P^2` (the branch's [`Branch::returns`] is 2). Branch
/// switching as in [`continue_period_doubled`]: the null vector `v` of `DP + I` (scaled, the
/// multiplier -1) is the direction of the new branch at the flip, so the first point is
/// corrected on the hyperplane `v^T (z - z_f) = eps` of `P^2 - I` (`eps` 1e-3 scaled, each sign,
/// then 1e-2 and 1e-4); a first point whose two returns coincide (scaled gap below 1e-6) is the
/// period-one orbit and is rejected. Each point's orbit has the multipliers of `DP^2` and the
/// period of both returns; its fundamental and bias are those of the first return.
///
/// # Errors
///
/// Bad settings, `flip` not a flip ([`Error::InvalidParameter`]); no period-two orbit near it
/// ([`Error::NoConvergence`]).
pub fn continue_period_doubled_loop(
    lp: &Loop,
    flip: &Bifurcation,
    settings: &ContinuationSettings,
) -> Result<Continuation> {
    settings.validate()?;
    if flip.kind != BifurcationKind::Flip {
        return Err(Error::invalid("flip.kind", 0.0, "must be a flip"));
    }
    let l = lp.with_gain(flip.point.gain);
    let tl = l.exact_loop()?;
    dispatch!(tl.integration_order(), doubled_n(&l, &tl, flip, settings))
}

pub(super) fn doubled_n<const N: usize>(
    lp: &Loop,
    tl: &TimeLoop,
    flip: &Bifurcation,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, zf) = loop_ctx::<N>(lp, tl, &flip.point.orbit, s)?;
    let k = ctx.k();
    let ev = ctx.eval(&zf)?;
    // DP + I (scaled) = D_y F + 2 I; its null vector is the eigenvector of the multiplier -1.
    let m = DMatrix::from_fn(k, k, |i, j| {
        ev.jf[(i, j)] + 2.0 * f64::from(u8::from(i == j))
    });
    let dir = null_direction(m, "period doubling")?;
    let two = Ctx2 { one: ctx };
    // A first point whose two returns coincide is the period-one orbit.
    switch_onto(&two, &zf, &dir, "period doubling", |first| {
        let gap = return_gap(&two, &first.z).unwrap_or(0.0);
        (gap <= 1e-6).then_some("the corrector returned to the period-one orbit")
    })
}
