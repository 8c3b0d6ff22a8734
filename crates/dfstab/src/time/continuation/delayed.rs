//! Pseudo-arclength continuation of the exact periodic orbits of a loop with a delay, in its
//! gain or in the delay itself: the core of [`super::palc`] on the delayed return map of
//! [`crate::time::delayed::orbit`].
//!
//! The unknowns are the section state's Newton variables and the history's values on the
//! [`2 HISTORY_NODES`](HISTORY_NODES) Chebyshev nodes of the window `[-tau, 0]` (the finer
//! discretisation of the delayed orbits), scaled by their ranges over the start orbit's period,
//! and the parameter. `D_y F` is the one-sided finite-difference Jacobian of the delayed orbits;
//! `D_p F` a forward difference in the parameter. In the delay the nodes stay at the same
//! fractions of the window, so the history's unknowns are the same functions of the orbit.
//!
//! Every recorded point carries the multipliers' accuracy as the delayed orbits do: the
//! largest change of a multiplier when the history's discretisation is halved
//! ([`crate::time::delayed::orbit::DelayedOrbit::multiplier_change`]; here the Jacobian of the
//! coarser map at the point's orbit, without a second Newton solve).
//!
//! A branch ends at the equilibrium when its amplitude falls below [`EQUILIBRIUM`] of the
//! start orbit's (what the finite-difference map resolves), not the undelayed map's `1e-7`.

use std::cell::Cell;

use super::orbits::branch_point;
use super::palc::{trace, Eval, Problem};
use super::*;
use crate::time::delayed::orbit::{
    change, eigen, fd_jacobian, find_delayed_orbit, finish, DRet, DelayedMap, Solved, HISTORY_NODES,
};

/// The parameter of a delayed continuation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ContinuationParameter {
    /// The loop's gain path (`a1` for vehicle loops).
    Gain,
    /// The delay, s (the loop must have one).
    Delay,
}

impl ContinuationParameter {
    /// Checks that the loop `lp` can be continued in this parameter (the delay needs a loop
    /// with one); the error names `delay`.
    ///
    /// # Errors
    ///
    /// The delay as the parameter of a loop without one ([`Error::InvalidParameter`]).
    pub fn check(self, lp: &Loop) -> Result<()> {
        if self == ContinuationParameter::Delay && lp.delay() == 0.0 {
            return Err(Error::invalid(
                "delay",
                0.0,
                "must be > 0 to continue the orbits in the delay",
            ));
        }
        Ok(())
    }

    /// The name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            ContinuationParameter::Gain => "gain",
            ContinuationParameter::Delay => "delay",
        }
    }
}

impl std::str::FromStr for ContinuationParameter {
    type Err = Error;

    /// `gain` or `delay` (the one check of the CLI's `--in` and Python's `parameter`).
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "gain" => Ok(ContinuationParameter::Gain),
            "delay" => Ok(ContinuationParameter::Delay),
            _ => Err(Error::InvalidLabel {
                name: "parameter",
                label: s.to_string(),
                allowed: "`gain` or `delay`".into(),
            }),
        }
    }
}

/// A delayed branch ends at the equilibrium when its orbit's amplitude falls below this
/// fraction of the start orbit's. The undelayed map's `1e-7` of the start's largest range is
/// below what the delayed map resolves: with its finite-difference Jacobians the corrector
/// follows noise there (a design's Hopf branch in the delay, from amplitude 0.27: the tangent's
/// parameter component is smooth down to amplitude 6e-4, then turns from -0.004 to -0.9 over
/// four points and wanders at amplitude 3e-5 for thirty more).
const EQUILIBRIUM: f64 = 2e-3;

struct DCtx<'a, const N: usize> {
    at: &'a dyn Fn(f64) -> Result<TimeLoop>,
    s: &'a ContinuationSettings,
    k: usize,
    r: Vec<f64>,
    rp: f64,
    base: [f64; N],
    period: Cell<f64>,
    beta_limit: Option<f64>,
    /// The start orbit's amplitude.
    amplitude: f64,
}

impl<const N: usize> DCtx<'_, N> {
    fn p(&self, z: &DVector<f64>) -> f64 {
        z[self.k] * self.rp
    }
    fn unscaled(&self, z: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(self.k, (0..self.k).map(|j| z[j] * self.r[j]))
    }
    fn map<'m>(&self, model: &'m Model<N>, tl: &TimeLoop, nodes: usize) -> DelayedMap<'m, N> {
        let tau = tl.delay.as_ref().map_or(0.0, |d| d.tau);
        DelayedMap::new(
            model,
            tau,
            nodes,
            self.period.get(),
            &self.s.orbit,
            self.base,
        )
    }
    fn time_loop(&self, p: f64) -> Result<TimeLoop> {
        let tl = (self.at)(p)?;
        if tl.delay.is_none() {
            return Err(Error::invalid(
                "delay",
                p,
                "must stay > 0 along a delayed continuation",
            ));
        }
        Ok(tl)
    }
}

/// The data of an evaluation: the unscaled unknowns, the unscaled `DP` and the return of the
/// fine map from the unknowns (which [`Problem::record`] takes instead of running it again).
struct Data<const N: usize> {
    zu: DVector<f64>,
    dp: DMatrix<f64>,
    ret: Cell<Option<DRet<N>>>,
}

impl<const N: usize> Problem for DCtx<'_, N> {
    type Data = Data<N>;
    type Point = BranchPoint;

    fn settings(&self) -> &ContinuationSettings {
        self.s
    }
    fn k(&self) -> usize {
        self.k
    }
    fn rp(&self) -> f64 {
        self.rp
    }

    fn eval(&self, z: &DVector<f64>) -> Result<Eval<Data<N>>> {
        let p = self.p(z);
        let zu = self.unscaled(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut map = self.map(&model, &tl, 2 * HISTORY_NODES);
        let ret = map.run(&zu, false)?;
        let dp = fd_jacobian(&mut map, &zu, &ret, &self.r, self.s.orbit.fd_step)?;
        let end = map.unknowns(&ret.end, &ret.nodes);
        let h = self.s.gain_step * p.abs().max(1.0);
        let tl2 = self.time_loop(p + h)?;
        let model2 = Model::<N>::new(&tl2);
        let mut map2 = self.map(&model2, &tl2, 2 * HISTORY_NODES);
        let r2 = map2.run(&zu, false)?;
        let end2 = map2.unknowns(&r2.end, &r2.nodes);
        let k = self.k;
        let f = DVector::from_iterator(k, (0..k).map(|i| (end[i] - zu[i]) / self.r[i]));
        let mut jf = DMatrix::zeros(k, k + 1);
        for i in 0..k {
            for j in 0..k {
                jf[(i, j)] = dp[(i, j)] * self.r[j] / self.r[i] - if i == j { 1.0 } else { 0.0 };
            }
            jf[(i, k)] = (end2[i] - end[i]) / h * self.rp / self.r[i];
        }
        let resid = f.amax();
        Ok(Eval {
            f,
            jf,
            resid,
            data: Data {
                zu,
                dp,
                ret: Cell::new(Some(ret)),
            },
        })
    }

    fn record(
        &self,
        z: &DVector<f64>,
        ev: &Eval<Data<N>>,
        tau: &DVector<f64>,
    ) -> Result<(BranchPoint, [f64; 3], [usize; 3])> {
        let p = self.p(z);
        let tl = self.time_loop(p)?;
        let model = Model::<N>::new(&tl);
        let mut fine = self.map(&model, &tl, 2 * HISTORY_NODES);
        let no = || Error::NoConvergence {
            solver: "delayed orbit continuation",
            detail: "the eigenvalues of the return-map Jacobian did not converge".into(),
        };
        let multipliers = eigen(ev.data.dp.clone()).ok_or_else(no)?;
        // The coarser discretisation's multipliers at the same orbit: the stated accuracy.
        let mut coarse = self.map(&model, &tl, HISTORY_NODES);
        let zc = fine.transfer(&ev.data.zu, &coarse);
        let rc = coarse.run(&zc, false)?;
        let (_, sc) = coarse.scales(&rc);
        let dpc = fd_jacobian(&mut coarse, &zc, &rc, &sc, self.s.orbit.fd_step)?;
        let accuracy = change(&multipliers, &eigen(dpc).ok_or_else(no)?);
        // The fine map's return from the point is the one `eval` made (the same map: the same
        // loop, nodes and period guess, which only `record` changes), taken once.
        let (ret, reused) = match ev.data.ret.take() {
            Some(r) => (r, 1),
            None => (fine.run(&ev.data.zu, false)?, 0),
        };
        let big = self.r.iter().fold(0.0f64, |m, &x| m.max(x));
        let y = fine.state_of(&ev.data.zu);
        let solved = Solved {
            z: ev.data.zu.clone(),
            ret,
            rn: ev.resid,
            iterations: 0,
            multipliers,
            big,
        };
        // The evaluations of the fine map: `eval`'s (when taken) and `finish`'s.
        let mut orbit = finish(&model, &mut fine, &solved, y, reused)?;
        orbit.multiplier_accuracy = Some(accuracy);
        self.period.set(orbit.period);
        Ok(branch_point(p, orbit, self.beta_limit, tau[self.k]))
    }

    /// The orbit has shrunk to the equilibrium: its amplitude below [`EQUILIBRIUM`] of the
    /// start orbit's.
    fn equilibrium(&self, p: &BranchPoint) -> bool {
        p.orbit.amplitude <= EQUILIBRIUM * self.amplitude
    }
}

/// Continues the orbit `start` of the delayed loop `at(p0)` in `p` (module docs).
pub(super) fn continue_delayed_n<const N: usize>(
    lp: &Loop,
    at: &dyn Fn(f64) -> Result<TimeLoop>,
    p0: f64,
    start: &LoopOrbit,
    direction: f64,
    s: &ContinuationSettings,
) -> Result<Continuation> {
    let (ctx, z0) = context::<N>(lp, at, p0, start, s)?;
    let mut e_p = DVector::zeros(ctx.k + 1);
    e_p[ctx.k] = direction.signum();
    trace(&ctx, &z0, &e_p)
}

/// The continuation's problem from the orbit `start` of `at(p0)`, and the start's scaled
/// unknowns.
fn context<'a, const N: usize>(
    lp: &Loop,
    at: &'a dyn Fn(f64) -> Result<TimeLoop>,
    p0: f64,
    start: &LoopOrbit,
    s: &'a ContinuationSettings,
) -> Result<(DCtx<'a, N>, DVector<f64>)> {
    let tl = at(p0)?;
    let d = find_delayed_orbit(&tl, &start.state, start.period, &s.orbit)?;
    let model = Model::<N>::new(&tl);
    let y0 = admissible(&model, start_state(&model, &tl, &d.orbit.state)?);
    let tau = tl.delay.map_or(0.0, |d| d.tau);
    let mut map = DelayedMap::new(&model, tau, 2 * HISTORY_NODES, d.orbit.period, &s.orbit, y0);
    let nodes: Vec<f64> = d.history.iter().skip(1).map(|h| h.1).collect();
    let zu = map.unknowns(&y0, &nodes);
    let ret = map.run(&zu, false)?;
    let (_, r) = map.scales(&ret);
    let k = zu.len();
    let beta_limit = match lp.element.single() {
        Some(Element::Engine { beta_limit_deg, .. }) => Some(beta_limit_deg.to_radians()),
        _ => None,
    };
    let ctx = DCtx::<N> {
        at,
        s,
        k,
        rp: p0.abs().max(1.0),
        base: y0,
        period: Cell::new(d.orbit.period),
        beta_limit,
        amplitude: d.orbit.amplitude,
        r,
    };
    let mut z0 = DVector::zeros(k + 1);
    for j in 0..k {
        z0[j] = zu[j] / ctx.r[j];
    }
    z0[k] = p0 / ctx.rp;
    Ok((ctx, z0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::poly::Poly;
    use crate::statics::StaticNonlinearity;
    use crate::tf::Tf;
    use crate::time::orbit::{orbit_from_run, OrbitSettings};
    use crate::time::sim::{simulate, TimeSimSettings};

    /// `record` at a point, once on `eval`'s return of the fine map and once running that map
    /// again (the second time the return is already taken: the path before the reuse), with the
    /// same period guess.
    fn record_both_ways<const N: usize>(
        lp: &Loop,
        at: &dyn Fn(f64) -> Result<TimeLoop>,
        p0: f64,
        start: &LoopOrbit,
        s: &ContinuationSettings,
    ) -> Result<(String, String)> {
        let (ctx, z0) = context::<N>(lp, at, p0, start, s)?;
        let ev = ctx.eval(&z0)?;
        let mut tau = DVector::zeros(ctx.k + 1);
        tau[ctx.k] = 1.0;
        let period = ctx.period.get();
        let reused = ctx.record(&z0, &ev, &tau)?;
        ctx.period.set(period);
        let fresh = ctx.record(&z0, &ev, &tau)?;
        Ok((format!("{reused:?}"), format!("{fresh:?}")))
    }

    /// The recorded point on `eval`'s return is the point recorded from a fresh run of the
    /// fine map, bit for bit (the orbit, its multipliers and their accuracy, the count of map
    /// evaluations): the relay around a delayed first-order plant.
    #[test]
    fn record_on_evals_return_is_the_record_of_a_fresh_run() {
        let tf = Tf::new(Poly::constant(1.0), Poly::new(vec![1.0, 1.0])).unwrap();
        let element = Element::Static {
            element: StaticNonlinearity::Relay { level: 1.0 },
        };
        let l = Loop::siso(&tf, element, "k", 1.0)
            .unwrap()
            .with_delay(0.5)
            .unwrap();
        let tl = l.simulation_loop().unwrap();
        let run = simulate(&tl, &[0.1], 40.0, &TimeSimSettings::default()).unwrap();
        let start = orbit_from_run(&tl, &run, &OrbitSettings::default()).unwrap();
        let at = |k: f64| l.with_gain(k).simulation_loop();
        let s = ContinuationSettings::default();
        let both = || -> Result<(String, String)> {
            dispatch!(
                tl.order(),
                record_both_ways(&l, &at, l.gain.value, &start, &s)
            )
        };
        let (reused, fresh) = both().unwrap();
        assert!(reused.contains("map_evaluations"), "{reused}");
        assert_eq!(reused, fresh);
    }
}
