//! The dual-input describing function of any chain (the engine included) from its exact steady
//! state under a biased sinusoid `v_0 = B + A sin(w t)`, and the mean balance of a loop along its
//! biased harmonic balance (issue 24 item 5: the paper's engine at `beta_l = 90` near the symmetry
//! breaking of the exact orbits).
//!
//! # Method
//!
//! As [`super::df`], with the oscillator given a third, constant state: `x_0' = w x_1`,
//! `x_1' = -w x_0`, `x_2' = 0`, `e = x_0 + x_2`, `x = (0, A, B)` at `t = 0`. The chain starts at
//! rest and is integrated period by period (every stage's switch an event) until two consecutive
//! periods' fundamental `U_1 = (2 / T) int u e^{-j w t} dt` and mean `F_0 = (1 / T) int u dt` of
//! the chain's output agree to `max(tol, 10 rtol)` of the amplitude (8-point Gauss-Legendre on
//! every piece between events, as there). `N_A = j U_1 / A`. The branch is the one reached from
//! rest; no shooting (the engine's steady states coexist, [`super::df`]).
//!
//! # The loop's equations
//!
//! With `e = -L(s) u` and `u ~ F_0 + Re(N_A A e^{j w t})`-like fundamentals, the fundamental and
//! the mean balance separately (Gelb and Vander Velde, ch. 6;
//! [`crate::balance::biased_limit_cycles`] for memoryless elements):
//!
//! ```text
//! fundamental:  1 + N_A(B, A, w) L(jw) = 0
//! mean:         M(B) = den(0) B + num(0) F_0(B, A, w) = 0
//! ```
//!
//! For the engine `N_A` is complex and depends on `w`, so the fundamental equation is two real
//! equations in `(A, w)` at every bias. [`mean_balance`] solves them by Newton's method from a
//! start (the symmetric cycle at `B = 0`, then each bias from the one before) and returns the
//! mean equation's residual `M(B)` along them: a biased cycle is a root of `M` at `B != 0`, and
//! for a symmetric loop `M` is odd in `B`, so biased cycles come in mirror pairs.
//!
//! # The paper's engine at `beta_l = 90`
//!
//! Near the symmetry breaking of the exact orbits (the one-sided branch born at `a1 =
//! 28.190636` from the symmetric orbit, ending at `a1 = 29.0201`), biased harmonic balance finds
//! **no biased solution**: along the fundamental balance from the symmetric cycle, `M(B)` keeps
//! the sign of `B` over `0 < |B| <= 0.5 beta_l` at the branch's birth, inside it and at its end
//! (the least `M / B` is 0.084 at the birth, 0.12 inside, 0.16 at the end;
//! tests/chain_balance_engine_biased.rs, which also gives the
//! fundamental balance's amplitude and frequency at each exact one-sided orbit's own bias and the
//! mean residual left there). `L(0)` is finite and the engine's incremental mean gain `dF_0/dB`,
//! though negative at small bias there (the mean output opposes the bias), does not cancel
//! `den(0) B`; the exact orbits break symmetry through a Floquet multiplier of the symmetric
//! orbit passing +1, which the fundamental-plus-mean approximation does not see. So
//! `limit-cycles` reports the engine's symmetric cycles only (`bias` 0), which is the biased
//! balance's answer too.
//!
//! # References
//!
//! A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear System
//! Design*, McGraw-Hill, 1968, chapter 6.

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::df::{gauss_nodes, hs_for, settling_floor, signals, ChainDfSettings};
use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::lti::StateSpace;
use crate::nonlinearity::Chain;
use crate::time::element::{Model, Runner};
use crate::time::TimeLoop;

/// The dual-input describing function of a chain at one `(B, A, w)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BiasedDfPoint {
    /// The input's mean `B`.
    pub bias: f64,
    /// The input's amplitude `A` (> 0).
    pub amplitude: f64,
    /// The frequency, rad/s.
    pub w: f64,
    /// `N_A`: the output's fundamental over the input's (complex).
    pub n: (f64, f64),
    /// `F_0`: the mean of the chain's output over a period.
    pub mean: f64,
    /// Periods integrated until the steady state.
    pub periods: usize,
}

impl BiasedDfPoint {
    /// `N_A` as a complex number.
    pub fn n(&self) -> Complex64 {
        Complex64::new(self.n.0, self.n.1)
    }
}

/// The dual-input describing function of `chain` at `(bias, amplitude, w)` from its exact
/// steady state reached from rest (module docs).
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `bias` (not finite), `amplitude`, `w`, `tol`, `rtol` or
/// the chain's stage; [`Error::NoConvergence`] when the steady state is not reached in
/// [`ChainDfSettings::max_periods`] periods; the integrator's errors.
pub fn biased_chain_df(
    chain: &Chain,
    bias: f64,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
) -> Result<BiasedDfPoint> {
    if !bias.is_finite() {
        return Err(Error::invalid("bias", bias, "must be a finite number"));
    }
    require_positive("w", w)?;
    let osc = StateSpace::new(
        nalgebra::DMatrix::from_row_slice(3, 3, &[0.0, w, 0.0, -w, 0.0, 0.0, 0.0, 0.0, 0.0]),
        nalgebra::DVector::from_vec(vec![0.0, 0.0, 0.0]),
        nalgebra::DVector::from_vec(vec![-1.0, 0.0, -1.0]),
        0.0,
    )?;
    let (tl, mut x0) = super::df::driven_by(chain, osc, amplitude, settings)?;
    x0[2] = bias;
    crate::time::dispatch!(
        tl.integration_order(),
        settle(&tl, &x0, bias, amplitude, w, settings)
    )
}

fn settle<const N: usize>(
    tl: &TimeLoop,
    x0: &[f64],
    bias: f64,
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
) -> Result<BiasedDfPoint> {
    let model = Model::<N>::new(tl);
    let stages = tl.chain.as_ref().map_or(1, Chain::len);
    let mut runner = Runner::new(&model, 0.0, model.pack(x0), hs_for(settings, amplitude))?;
    let period = std::f64::consts::TAU / w;
    let floor = settling_floor(settings) * amplitude;
    let mut prev: Option<(Complex64, f64)> = None;
    for k in 0..settings.max_periods {
        let (ta, tb) = (k as f64 * period, (k + 1) as f64 * period);
        let (mut fund, mut mean) = (Complex64::new(0.0, 0.0), 0.0);
        let mut bad = false;
        gauss_nodes(&mut runner, ta, tb, |t, wt, seg| {
            let u = signals(&model, seg.mode, &seg.step.eval(t), stages)[stages];
            bad |= !u.is_finite();
            let (sn, cn) = (w * t).sin_cos();
            fund += Complex64::new(cn, -sn) * (wt * u);
            mean += wt * u;
        })?;
        if bad {
            return Err(Error::Numerical {
                what: "biased chain describing function",
                detail: format!("the chain's output is not finite in period {}", k + 1),
            });
        }
        let (fund, mean) = (fund * (w / std::f64::consts::PI), mean / period);
        if let Some((pf, pm)) = prev {
            if (fund - pf).norm() <= floor && (mean - pm).abs() <= floor {
                let n = Complex64::new(0.0, 1.0) * fund / amplitude;
                return Ok(BiasedDfPoint {
                    bias,
                    amplitude,
                    w,
                    n: (n.re, n.im),
                    mean,
                    periods: k + 1,
                });
            }
        }
        prev = Some((fund, mean));
    }
    Err(Error::NoConvergence {
        solver: "biased chain describing function",
        detail: format!(
            "the chain's response to B + A sin(w t) (B = {bias}, A = {amplitude}, w = {w}) did not \
             settle to a periodic steady state in {} periods",
            settings.max_periods
        ),
    })
}

/// One point of [`mean_balance`]: the fundamental balance solved at the bias `bias`, and the mean
/// equation's residual there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeanBalancePoint {
    /// The input's mean `B`.
    pub bias: f64,
    /// The amplitude `A` solving the fundamental balance at `B`.
    pub amplitude: f64,
    /// Its frequency `w`, rad/s.
    pub w: f64,
    /// `|1 + N_A L(jw)|` there.
    pub residual: f64,
    /// The chain's mean output `F_0` there.
    pub mean_output: f64,
    /// The mean equation's residual `M(B) = den(0) B + num(0) F_0` over `max(|den(0)|,
    /// |num(0)|)` (module docs): a biased cycle where it vanishes at `B != 0`.
    pub mean_residual: f64,
}

/// Along `biases` (in order, each started from the one before), the fundamental balance
/// `1 + N_A(B, A, w) L(jw) = 0` of the loop `lp` (its chain, its linear part at its gain) solved
/// for `(A, w)` by Newton's method (forward-difference Jacobian, residual below `1e-9`) from
/// `(amplitude, w)`, and the mean equation's residual there (module docs).
///
/// # Errors
///
/// Those of [`biased_chain_df`]; [`Error::NoConvergence`] naming the bias where Newton does not
/// converge in 30 steps.
pub fn mean_balance(
    lp: &Loop,
    biases: &[f64],
    amplitude: f64,
    w: f64,
    settings: &ChainDfSettings,
) -> Result<Vec<MeanBalancePoint>> {
    let tf = lp.linear.transfer_function();
    let (num0, den0) = (tf.num.coeff(0), tf.den.coeff(0));
    let scale = num0.abs().max(den0.abs()).max(f64::MIN_POSITIVE);
    let chain = &lp.element;
    let eval = |b: f64, a: f64, w: f64| -> Result<(Complex64, f64)> {
        let p = biased_chain_df(chain, b, a, w, settings)?;
        Ok((Complex64::new(1.0, 0.0) + p.n() * lp.l_jw(w), p.mean))
    };
    let (mut a, mut w) = (amplitude, w);
    let mut out = Vec::with_capacity(biases.len());
    for &b in biases {
        let mut done = None;
        for _ in 0..30 {
            let (f, mean) = eval(b, a, w)?;
            if f.norm() < 1e-9 {
                done = Some((f.norm(), mean));
                break;
            }
            let (ha, hw) = (1e-6 * a, 1e-6 * w);
            let (fa, _) = eval(b, a + ha, w)?;
            let (fw, _) = eval(b, a, w + hw)?;
            let (da, dw) = ((fa - f) / ha, (fw - f) / hw);
            // [Re; Im] of da, dw: solve J [sa, sw] = -[Re f, Im f].
            let det = da.re * dw.im - dw.re * da.im;
            if !(det.is_finite() && det != 0.0) {
                break;
            }
            let sa = (-f.re * dw.im + dw.re * f.im) / det;
            let sw = (-da.re * f.im + da.im * f.re) / det;
            // Keep A and w positive: at most halve either in one step.
            let t = [
                1.0,
                0.5 * a / sa.abs().max(1e-300),
                0.5 * w / sw.abs().max(1e-300),
            ]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
            a += t * sa;
            w += t * sw;
        }
        let Some((residual, mean)) = done else {
            return Err(Error::NoConvergence {
                solver: "biased harmonic balance",
                detail: format!(
                    "the fundamental balance at bias {b} did not converge in 30 Newton steps"
                ),
            });
        };
        out.push(MeanBalancePoint {
            bias: b,
            amplitude: a,
            w,
            residual,
            mean_output: mean,
            mean_residual: (den0 * b + num0 * mean) / scale,
        });
    }
    Ok(out)
}
