//! The describing function of a chain from its exact periodic steady state under
//! `v_0 = A sin(w t)` (issue 24 item 1): the chain's own time domain ([`super`]) driven
//! by the sinusoid instead of the loop, so that there is one chain integrator.
//!
//! # Method
//!
//! The sinusoid is the output of an undamped oscillator put where the loop's linear part is
//! (`x_0' = w x_1`, `x_1' = -w x_0`, `x = (0, A)` at `t = 0`, `e = x_0 = A sin(w t)`; its input
//! vector is zero, so the chain's output does not feed back). The chain starts at rest (every
//! stage state 0) and is integrated period by period, every stage's switch an event; over each
//! period `[k T, (k + 1) T]` the fundamentals `V_i = (2 / T) int v_i e^{-j w t} dt` of every
//! stage's input (and of the output `u`) are summed by 8-point Gauss-Legendre quadrature on every
//! piece between events (exact to rounding for the piecewise-polynomial signals of the dense
//! output). The describing function is `N = j V_len / A` (the fundamental of `u` over that of
//! `A sin(w t)`) over one period of the periodic steady state, found in two ways:
//!
//! * **Shooting** (chains with continuous stage states: rate limiters, backlash, linear blocks,
//!   the engine). After one period from rest, Newton's method on the period map `P(s) - s = 0`
//!   of those states `s` at `t = 0 (mod T)` (the oscillator put back exactly on `(0, A)`), with a
//!   forward-difference Jacobian (one period per state); done when the period map's residual is
//!   below `max(tol, 10 rtol)` of the amplitude (the integration's own noise). The periodic
//!   state must attract: the period map's Jacobian must have its spectral radius below
//!   `1 - 1e-4` (a repelling periodic state of an unstable block, or the neutral family of an
//!   integrator's, is not the steady state). About 3 to 9 periods, where settling from rest
//!   took up to thousands near the onset of the rate limiter's triangle regime (and stalled at
//!   the integrator's noise when asked for more than `10 rtol`).
//! * **Settling**, where the chain has no continuous state or Newton does not converge in 12
//!   steps (a non-smooth period map): period by period until two consecutive periods'
//!   fundamentals agree to `max(tol, 10 rtol)` relative to the input's amplitude.
//!
//! The branch is the attracting one reached from rest (shooting starts from the state one
//! period after rest); a chain whose steady state depends on where it starts (a hysteresis
//! wider than the amplitude, an engine with coexisting steady states) shows that branch only. A
//! chain with a block that has no steady state (a pole on the imaginary axis or in the right
//! half-plane) does not settle and is reported as not converged.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::hybrid::{Control, HybridSettings};
use crate::lti::StateSpace;
use crate::nonlinearity::chain::MAX_STAGES;
use crate::nonlinearity::{Chain, Element, Stage};
use crate::ode::Tolerances;
use crate::statics::StaticNonlinearity;
use crate::time::element::{ElementMode, Model, Runner, Seg};
use crate::time::TimeLoop;
// The eight-point Gauss-Legendre rule (positive half) of the time domain's measurements.
use crate::hybrid::{GL_W, GL_X};

/// How [`chain_describing_function`] settles and integrates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ChainDfSettings {
    /// Steady state: the period map's residual (shooting) or consecutive periods' change
    /// (settling) below `max(tol, 10 rtol)` times the amplitude (default `tol = 1e-10`; module
    /// docs). Settling near the onset of the rate limiter's triangle regime decays slowly
    /// (thousands of periods), hence the default `max_periods` of 20 000.
    pub tol: f64,
    /// Largest number of periods integrated.
    pub max_periods: usize,
    /// Relative tolerance of the integrator (absolute: `1e-3 rtol` times the amplitude).
    pub rtol: f64,
}

impl Default for ChainDfSettings {
    fn default() -> Self {
        Self {
            tol: 1e-10,
            max_periods: 20_000,
            rtol: 1e-12,
        }
    }
}

/// The describing function of a chain at one amplitude and frequency.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainDfPoint {
    /// The amplitude `A` of the chain's input `A sin(w t)`.
    pub amplitude: f64,
    /// The frequency, rad/s.
    pub w: f64,
    /// Real part of `N`.
    pub re: f64,
    /// Imaginary part of `N`.
    pub im: f64,
    /// The fundamental amplitude of every stage's input (the first is `A`), then of the chain's
    /// output `u`.
    pub stage_amplitudes: Vec<f64>,
    /// Periods integrated until the steady state.
    pub periods: usize,
}

impl ChainDfPoint {
    /// `N` as a complex number.
    pub fn n(&self) -> Complex64 {
        Complex64::new(self.re, self.im)
    }
}

/// The describing function of `chain` at input amplitude `amplitude` and frequency `w` from its
/// exact periodic steady state (see the module docs). A chain of one stage runs through the same
/// time domain as a single element ([`crate::time::element`]).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `amplitude`, `w` or the chain's stage (what its time domain
/// does not take, [`super`]); [`Error::NoConvergence`] when the steady state is not reached in
/// [`ChainDfSettings::max_periods`] periods; the integrator's errors.
pub fn chain_describing_function(
    chain: &Chain,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
) -> Result<ChainDfPoint> {
    Ok(chain_describing_function_seeded(chain, amplitude, w, settings, None)?.0)
}

/// A periodic steady state's continuous stage states at `t = 0 (mod T)` and the period map's
/// Jacobian there (when one was computed), handed from one node of a table to the next
/// ([`chain_describing_function_seeded`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainSeed {
    states: Vec<f64>,
    jac: Option<nalgebra::DMatrix<f64>>,
}

impl ChainSeed {
    /// The seed the shooting hands on from a node whose steady state is the rest state's own
    /// first period (every continuous state back at 0, no Jacobian computed): what a node in the
    /// chain's linear range gives ([`super::linear_range`]) when the chain's continuous states
    /// are rate limiters' only (from rest they track a sinusoid through zero from `t = 0`).
    /// `None` for a chain of one (its steady state is settled, not shot) and for a chain with
    /// another continuous state (a linear block's, a backlash's, the engine's): the next node
    /// is then solved from rest.
    pub(crate) fn at_rest(chain: &Chain) -> Option<ChainSeed> {
        if chain.len() < 2 {
            return None;
        }
        let mut n = 0;
        for s in chain.stages() {
            match s {
                Stage::Element(Element::RateLimit { .. }) => n += 1,
                Stage::Element(Element::Static {
                    element: StaticNonlinearity::Backlash { .. },
                }) => return None,
                Stage::Element(Element::Static { .. }) => {}
                Stage::Linear(b) if b.tf.den.degree() == Some(0) => {}
                _ => return None,
            }
        }
        (n > 0).then(|| ChainSeed {
            states: vec![0.0; n],
            jac: None,
        })
    }
}

/// [`chain_describing_function`], its shooting started from `seed` (a neighbouring node's
/// periodic state, [`ChainSeed`]) when one is given and the chain has no engine; returns the
/// point and the seed for the next node (`None` where the steady state was settled period by
/// period, a chain without continuous states).
///
/// From a seed, Newton's method on the period map starts at the seed's states with the seed's
/// Jacobian, updated by Broyden's rule from the periods it integrates (one period per step,
/// against one per state and step with forward differences), and the periodic state it finds
/// must attract as from rest: the Jacobian's spectral radius below `0.99`, or, when it is not,
/// a forward-difference Jacobian's below `1 - 1e-4`. Where that fails, or Newton does not
/// converge, the node is solved from rest as [`chain_describing_function`] does. A chain with
/// the engine (whose steady states coexist) is always solved from rest: a seed could carry a
/// neighbour's branch over.
///
/// # Errors
///
/// Those of [`chain_describing_function`].
pub fn chain_describing_function_seeded(
    chain: &Chain,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
    seed: Option<&ChainSeed>,
) -> Result<(ChainDfPoint, Option<ChainSeed>)> {
    let (tl, x0) = driven(chain, amplitude, w, settings)?;
    let seed = seed.filter(|_| chain.engine().is_none());
    crate::time::dispatch!(
        tl.integration_order(),
        steady_seeded(&tl, &x0, amplitude, w, settings, seed)
    )
}

fn steady_seeded<const N: usize>(
    tl: &TimeLoop,
    x0: &[f64],
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
    seed: Option<&ChainSeed>,
) -> Result<(ChainDfPoint, Option<ChainSeed>)> {
    let (p, s, _) = steady_n::<N>(tl, x0, amplitude, w, settings, seed)?;
    Ok((p, s))
}

/// The amplitudes `gamma_k`, `k = 1..=k_max`, of the harmonics of the chain's output over one
/// period of its periodic steady state under `A sin(w t)` (the state [`chain_describing_function`]
/// finds, then one more period with every harmonic summed by the same quadrature): what the
/// filter hypothesis's `harmonic_ratio` takes, as for a single element.
///
/// # Errors
///
/// Those of [`chain_describing_function`]; [`Error::InvalidParameter`] naming `k_max` for 0.
pub fn chain_output_harmonics(
    chain: &Chain,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
    k_max: usize,
) -> Result<Vec<f64>> {
    if k_max == 0 {
        return Err(Error::invalid("k_max", 0.0, "must be at least 1"));
    }
    let (tl, x0) = driven(chain, amplitude, w, settings)?;
    crate::time::dispatch!(
        tl.integration_order(),
        harmonics_n(&tl, &x0, amplitude, w, settings, k_max)
    )
}

fn harmonics_n<const N: usize>(
    tl: &TimeLoop,
    x0: &[f64],
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
    k_max: usize,
) -> Result<Vec<f64>> {
    let (_, _, mut y) = steady_n::<N>(tl, x0, amplitude, w, settings, None)?;
    let model = Model::<N>::new(tl);
    let stages = tl.chain.as_ref().map_or(1, Chain::len);
    y[0] = 0.0;
    y[1] = amplitude;
    let mut runner = Runner::new(&model, 0.0, y, hs_for(settings, amplitude))?;
    let tb = 2.0 * std::f64::consts::PI / w;
    let mut sums = vec![Complex64::new(0.0, 0.0); k_max];
    gauss_nodes(&mut runner, 0.0, tb, |t, wt, seg| {
        let u = signals(&model, seg.mode, &seg.step.eval(t), stages)[stages];
        for (k, s) in sums.iter_mut().enumerate() {
            let (sn, cn) = ((k + 1) as f64 * w * t).sin_cos();
            *s += Complex64::new(cn, -sn) * (wt * u);
        }
    })?;
    Ok(sums
        .iter()
        .map(|s| (s * (w / std::f64::consts::PI)).norm())
        .collect())
}

/// The chain driven by `A sin(w t)` (checked: `amplitude`, `w`, the settings, the chain) and
/// its start: the oscillator on `(0, A)`, every stage at rest.
fn driven(
    chain: &Chain,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
) -> Result<(TimeLoop, Vec<f64>)> {
    require_positive("w", w)?;
    driven_by(chain, oscillator(w)?, amplitude, settings)
}

/// The chain driven by the oscillator `osc` (its state 1 starting at `amplitude`, the others
/// at 0), with the amplitude, tolerances and chain checked.
pub(super) fn driven_by(
    chain: &Chain,
    osc: StateSpace,
    amplitude: f64,
    settings: &ChainDfSettings,
) -> Result<(TimeLoop, Vec<f64>)> {
    require_positive("amplitude", amplitude)?;
    require_positive("tol", settings.tol)?;
    Tolerances::relative(settings.rtol).validate()?;
    chain.validate()?;
    let tl = TimeLoop::with_chain(osc, chain.clone())?;
    let mut x0 = vec![0.0; tl.state_len()];
    x0[1] = amplitude;
    Ok((tl, x0))
}

/// The sinusoid's oscillator (module docs): `x_0' = w x_1`, `x_1' = -w x_0`, `e = x_0`.
fn oscillator(w: f64) -> Result<StateSpace> {
    StateSpace::new(
        nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]),
        nalgebra::DVector::from_vec(vec![0.0, 0.0]),
        nalgebra::DVector::from_vec(vec![-1.0, 0.0]),
        0.0,
    )
}

/// The integration's settings: the rule of `Tolerances::relative`, with the absolute part
/// scaled by the amplitude.
pub(super) fn hs_for(settings: &ChainDfSettings, amplitude: f64) -> HybridSettings {
    let mut hs = HybridSettings::default();
    let rule = Tolerances::relative(settings.rtol);
    hs.ode.tolerances = Tolerances::new(rule.rtol, rule.atol * amplitude);
    hs.max_events = usize::MAX;
    hs
}

fn steady_n<const N: usize>(
    tl: &TimeLoop,
    x0: &[f64],
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
    seed: Option<&ChainSeed>,
) -> Result<(ChainDfPoint, Option<ChainSeed>, [f64; N])> {
    let model = Model::<N>::new(tl);
    let hs = hs_for(settings, amplitude);
    let y0 = model.pack(x0);
    let mut runner = Runner::new(&model, 0.0, y0, hs)?;
    let period = 2.0 * std::f64::consts::PI / w;
    let stages = tl.chain.as_ref().map_or(1, Chain::len);
    let point = |fund: &[Complex64], periods: usize| {
        let n = Complex64::new(0.0, 1.0) * fund[stages] / amplitude;
        ChainDfPoint {
            amplitude,
            w,
            re: n.re,
            im: n.im,
            stage_amplitudes: fund.iter().map(|f| f.norm()).collect(),
            periods,
        }
    };
    let slots = continuous_slots(&model);
    // Two periods from the same integration cannot agree closer than its own noise.
    let floor = settling_floor(settings) * amplitude;
    let seed_of = |y: &[f64; N], jac: Option<nalgebra::DMatrix<f64>>| {
        Some(ChainSeed {
            states: slots.iter().map(|&i| y[i]).collect(),
            jac,
        })
    };
    if let Some(sd) = seed.filter(|sd| !slots.is_empty() && sd.states.len() == slots.len()) {
        let mut start = y0;
        for (&i, v) in slots.iter().zip(&sd.states) {
            start[i] = *v;
        }
        let sh = Shooting {
            model: &model,
            slots: &slots,
            amplitude,
            w,
            hs,
            stages,
            floor,
        };
        if let Some(shot) = sh.solve(start, &y0, sd.jac.clone())? {
            return Ok((
                point(&shot.fund, shot.periods),
                seed_of(&shot.y, shot.jac),
                shot.y,
            ));
        }
    }
    let mut prev: Option<Vec<Complex64>> = None;
    for k in 0..settings.max_periods {
        let (ta, tb) = (k as f64 * period, (k + 1) as f64 * period);
        let fund = period_fundamentals(&model, &mut runner, ta, tb, w, stages)?;
        if let Some(p) = &prev {
            if change(&fund, p) <= floor {
                return Ok((point(&fund, k + 1), None, runner.state()));
            }
        }
        prev = Some(fund);
        // After the first period from rest, a chain with continuous states solves for its
        // periodic state by shooting (module docs); where Newton does not converge the periods
        // go on from where they are.
        if k + 1 == SHOOT_AFTER && !slots.is_empty() {
            let start = runner.state();
            // Back on its start (rest) after one period: that period is the steady state (a
            // chain that stays in its linear range, or returns to rest, from rest).
            if slots.iter().all(|&i| (start[i] - y0[i]).abs() <= floor) {
                let fund = prev.take().unwrap_or_default();
                return Ok((point(&fund, k + 1), seed_of(&y0, None), y0));
            }
            let sh = Shooting {
                model: &model,
                slots: &slots,
                amplitude,
                w,
                hs,
                stages,
                floor,
            };
            if let Some(shot) = sh.solve_from_rest(start)? {
                return Ok((
                    point(&shot.fund, k + 1 + shot.periods),
                    seed_of(&shot.y, shot.jac),
                    shot.y,
                ));
            }
        }
    }
    Err(Error::NoConvergence {
        solver: "chain describing function",
        detail: format!(
            "the chain's response to A sin(w t) (A = {amplitude}, w = {w}) did not settle to a \
             periodic steady state in {} periods (a block without a steady state, or a slow \
             transient)",
            settings.max_periods
        ),
    })
}

/// Periods integrated from rest before shooting (the state after it is Newton's start).
const SHOOT_AFTER: usize = 1;

/// How far below 1 the period map's spectral radius must be for the shooting's periodic state
/// to count as the attracting one (well above the forward differences' noise, about `1e-5`).
const CONTRACTION_MARGIN: f64 = 1e-4;

/// Newton iterations of the shooting.
const SHOOT_ITERATIONS: usize = 12;

/// The settling tolerance relative to the amplitude: [`ChainDfSettings::tol`], but not below
/// the integration's own noise, `10 rtol`.
pub(super) fn settling_floor(settings: &ChainDfSettings) -> f64 {
    settings.tol.max(10.0 * settings.rtol)
}

/// The largest change between two sets of fundamentals.
fn change(a: &[Complex64], b: &[Complex64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max)
}

/// The slots of the chain's continuous states in the integration array: a rate limiter's and a
/// backlash's output, a linear block's states, the engine's `beta`, `beta'` (a hysteretic
/// relay's level is discrete and is left to the periods). Empty for a single element.
fn continuous_slots<const N: usize>(model: &Model<N>) -> Vec<usize> {
    let Some(Ok(c)) = &model.chain else {
        return Vec::new();
    };
    let mut v = Vec::new();
    for k in &c.stages {
        match *k {
            super::Kind::Rate { slot, .. } | super::Kind::Backlash { slot, .. } => v.push(slot),
            super::Kind::Engine { slot, .. } => v.extend([slot, slot + 1]),
            super::Kind::Linear { slot, ord, .. } => v.extend(slot..slot + ord),
            _ => {}
        }
    }
    v
}

/// One period `[ta, tb]` of `runner`: the fundamentals of every stage's input and of the output.
fn period_fundamentals<const N: usize>(
    model: &Model<N>,
    runner: &mut Runner<'_, N>,
    ta: f64,
    tb: f64,
    w: f64,
    stages: usize,
) -> Result<Vec<Complex64>> {
    let mut sums = vec![Complex64::new(0.0, 0.0); stages + 1];
    let mut failed = None;
    gauss_nodes(runner, ta, tb, |t, wt, seg| {
        let v = signals(model, seg.mode, &seg.step.eval(t), stages);
        let (sn, cn) = (w * t).sin_cos();
        let z = Complex64::new(cn, -sn) * wt;
        for (s, vi) in sums.iter_mut().zip(&v) {
            *s += z * *vi;
        }
        if v.iter().any(|x| !x.is_finite()) {
            failed = Some(t);
        }
    })?;
    if let Some(t) = failed {
        return Err(Error::Numerical {
            what: "chain describing function",
            detail: format!("a stage's signal is not finite at t = {t}"),
        });
    }
    Ok(sums
        .iter()
        .map(|s| s * (w / std::f64::consts::PI))
        .collect())
}

/// Runs `runner` to `tb`, calling `node(t, weight, piece)` at the 8 Gauss–Legendre nodes of
/// every piece's part inside `[ta, tb]` (the weight `h w_q`, `h` the part's half length): the
/// quadrature of a period's signals.
pub(super) fn gauss_nodes<const N: usize>(
    runner: &mut Runner<'_, N>,
    ta: f64,
    tb: f64,
    mut node: impl FnMut(f64, f64, &Seg<N>),
) -> Result<()> {
    runner.run(tb, |seg| {
        let (a, b) = (seg.t0.max(ta), seg.t1.min(tb));
        if b > a {
            let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
            for q in 0..4 {
                for sg in [-1.0, 1.0] {
                    node(m + sg * h * GL_X[q], h * GL_W[q], seg);
                }
            }
        }
        Control::Continue
    })?;
    Ok(())
}

/// The period map from `y` at `t = 0` (the oscillator put back exactly on `(0, A)`): the state
/// one period later and the period's fundamentals.
fn period_map<const N: usize>(
    model: &Model<N>,
    mut y: [f64; N],
    amplitude: f64,
    w: f64,
    hs: HybridSettings,
    stages: usize,
) -> Result<([f64; N], Vec<Complex64>)> {
    y[0] = 0.0;
    y[1] = amplitude;
    let mut r = Runner::new(model, 0.0, y, hs)?;
    let fund = period_fundamentals(
        model,
        &mut r,
        0.0,
        2.0 * std::f64::consts::PI / w,
        w,
        stages,
    )?;
    Ok((r.state(), fund))
}

/// The shooting problem of one node: Newton on `P(s) - s = 0` for the continuous states `s`
/// at `t = 0 (mod T)`, done once the period map's residual at the new state is below `floor`
/// (`max(10 rtol, tol)` of the amplitude, the integration's own noise).
struct Shooting<'a, const N: usize> {
    model: &'a Model<N>,
    slots: &'a [usize],
    amplitude: f64,
    w: f64,
    hs: HybridSettings,
    stages: usize,
    floor: f64,
}

/// A periodic state found by [`Shooting`]: the period's fundamentals, the periods integrated,
/// the state at `t = 0` and the period map's Jacobian there (`P' - I`, the last one used).
struct Shot<const N: usize> {
    fund: Vec<Complex64>,
    periods: usize,
    y: [f64; N],
    jac: Option<nalgebra::DMatrix<f64>>,
}

/// The spectral radius of `jac + I` (the period map's Jacobian).
fn radius(jac: &nalgebra::DMatrix<f64>) -> f64 {
    let m = jac.nrows();
    (jac + nalgebra::DMatrix::<f64>::identity(m, m))
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The spectral radius below which a Broyden Jacobian's periodic state counts as attracting
/// without a forward-difference check ([`chain_describing_function_seeded`]).
const BROYDEN_RADIUS: f64 = 0.99;

impl<const N: usize> Shooting<'_, N> {
    fn map(&self, y: [f64; N]) -> Result<([f64; N], Vec<Complex64>)> {
        period_map(self.model, y, self.amplitude, self.w, self.hs, self.stages)
    }

    fn residual(&self, y: &[f64; N], py: &[f64; N]) -> Vec<f64> {
        self.slots.iter().map(|&i| py[i] - y[i]).collect()
    }

    /// The forward-difference Jacobian of `P(s) - s` at `y` (residual `f`): one period per state.
    fn fd_jacobian(&self, y: &[f64; N], f: &[f64]) -> Result<nalgebra::DMatrix<f64>> {
        let m = self.slots.len();
        let mut jac = nalgebra::DMatrix::<f64>::zeros(m, m);
        for (c, &i) in self.slots.iter().enumerate() {
            let h = 1e-7 * y[i].abs().max(self.amplitude);
            let mut yp = *y;
            yp[i] += h;
            let (q, _) = self.map(yp)?;
            for (r, &j) in self.slots.iter().enumerate() {
                jac[(r, c)] = ((q[j] - yp[j]) - f[r]) / h;
            }
        }
        Ok(jac)
    }

    /// The Newton step `-jac^{-1} f`, `None` where it is singular or not finite.
    fn step(jac: &nalgebra::DMatrix<f64>, f: &[f64]) -> Option<nalgebra::DVector<f64>> {
        let rhs = nalgebra::DVector::from_iterator(f.len(), f.iter().map(|v| -v));
        let step = jac.clone().lu().solve(&rhs)?;
        step.iter().all(|v| v.is_finite()).then_some(step)
    }

    /// From the state one period after rest, with a forward-difference Jacobian at every step
    /// (whose radius must stay below `1 - 1e-4`); `None` when Newton does not converge in
    /// [`SHOOT_ITERATIONS`] steps (non-smooth period map, a state leaving its mode's range) or
    /// the periodic state repels, so that the caller goes on period by period.
    fn solve_from_rest(&self, start: [f64; N]) -> Result<Option<Shot<N>>> {
        let mut y = start;
        let (mut py, f0) = self.map(y)?;
        let mut periods = 1;
        if self
            .slots
            .iter()
            .all(|&i| (py[i] - y[i]).abs() <= self.floor)
        {
            // Already periodic (a chain that never leaves its linear range from rest).
            return Ok(Some(Shot {
                fund: f0,
                periods,
                y,
                jac: None,
            }));
        }
        for _ in 0..SHOOT_ITERATIONS {
            let f = self.residual(&y, &py);
            let jac = self.fd_jacobian(&y, &f)?;
            periods += self.slots.len();
            // Only an attracting periodic state is the steady state reached from rest: the
            // period map's Jacobian `jac + I` must contract (an unstable block's repelling
            // periodic state, or the neutral family of an integrator's, is not one).
            let r = radius(&jac);
            if r.is_nan() || r >= 1.0 - CONTRACTION_MARGIN {
                return Ok(None);
            }
            let Some(step) = Self::step(&jac, &f) else {
                return Ok(None);
            };
            for (c, &i) in self.slots.iter().enumerate() {
                y[i] += step[c];
            }
            let (ny, nf) = self.map(y)?;
            periods += 1;
            py = ny;
            if self
                .slots
                .iter()
                .all(|&i| (py[i] - y[i]).abs() <= self.floor)
            {
                return Ok(Some(Shot {
                    fund: nf,
                    periods,
                    y,
                    jac: Some(jac),
                }));
            }
        }
        Ok(None)
    }

    /// From a neighbour's periodic state and Jacobian (`jac`, or forward differences where
    /// there is none), updated by Broyden's rule after every step (module docs of
    /// [`chain_describing_function_seeded`]); `None` where it does not converge in
    /// [`SHOOT_ITERATIONS`] steps or the periodic state does not attract.
    fn solve(
        &self,
        start: [f64; N],
        rest: &[f64; N],
        jac: Option<nalgebra::DMatrix<f64>>,
    ) -> Result<Option<Shot<N>>> {
        let m = self.slots.len();
        let mut y = start;
        let (py, mut fund) = self.map(y)?;
        let mut periods = 1;
        let mut f = self.residual(&y, &py);
        let mut jac = jac.filter(|j| j.nrows() == m && j.ncols() == m);
        for _ in 0..=SHOOT_ITERATIONS {
            if f.iter().all(|v| v.abs() <= self.floor) {
                let at_rest = self.slots.iter().all(|&i| y[i] == rest[i]);
                let attracting = match &jac {
                    // Periodic at rest itself: the first period from rest is the steady state.
                    None if at_rest => true,
                    Some(j) if radius(j) < BROYDEN_RADIUS => true,
                    _ => {
                        let jf = self.fd_jacobian(&y, &f)?;
                        periods += m;
                        radius(&jf) < 1.0 - CONTRACTION_MARGIN
                    }
                };
                if !attracting {
                    return Ok(None);
                }
                return Ok(Some(Shot {
                    fund,
                    periods,
                    y,
                    jac,
                }));
            }
            let j = match jac.take() {
                Some(j) => j,
                None => {
                    periods += m;
                    self.fd_jacobian(&y, &f)?
                }
            };
            let Some(step) = Self::step(&j, &f) else {
                return Ok(None);
            };
            for (c, &i) in self.slots.iter().enumerate() {
                y[i] += step[c];
            }
            let (py, nf) = self.map(y)?;
            periods += 1;
            let nfv = self.residual(&y, &py);
            // Broyden's update: `J += (df - J dy) dy^T / (dy^T dy)`.
            let df = nalgebra::DVector::from_iterator(m, nfv.iter().zip(&f).map(|(a, b)| a - b));
            let dy2 = step.dot(&step);
            let mut jn = j;
            if dy2 > 0.0 {
                let u = (&df - &jn * &step) / dy2;
                jn += u * step.transpose();
            }
            jac = Some(jn).filter(|j| j.iter().all(|v| v.is_finite()));
            f = nfv;
            fund = nf;
        }
        Ok(None)
    }
}

/// `v_0 = e, ..., v_len = u` at `y` in `mode`: every stage's input and the output (for a chain
/// of one, `e` and the element's output).
pub(super) fn signals<const N: usize>(
    model: &Model<N>,
    mode: ElementMode,
    y: &[f64; N],
    stages: usize,
) -> Vec<f64> {
    match (&model.chain, mode) {
        (Some(Ok(c)), ElementMode::Chain(m)) => {
            let v: [f64; MAX_STAGES + 1] = c.values(&m, y, model.e(y));
            v[..=stages].to_vec()
        }
        _ => vec![model.e(y), model.output(mode, y)],
    }
}
