//! The start of a chain loop's run (and a ring's) on a harmonic-balance cycle: what
//! [`crate::feedback::Loop::cycle_start`] gives a single element, built for every stage.
//!
//! # Method
//!
//! A cycle predicts `e(t) = A sin(w t)` at the chain's input. The chain alone is driven by that
//! sine until its stages settle into their periodic steady state: the chain is closed around
//! the oscillator `x0' = w x1`, `x1' = -w x0` (`e = x0`, `x(0) = (0, A)`, no feedback) and run
//! period by period through the chain's driver, the oscillator put back on `(0, A)` at each
//! period's end, until the stages' states repeat (to 1e-10 of their range, at most
//! [`MAX_PERIODS`] periods). Over the last period the fundamental of the chain's output is
//! projected, `u ~ a cos w t + b sin w t = Im(U e^{jwt})` with `U = b + j a` (Gauss-Legendre on
//! every piece of the dense output), and the linear part's state is the forced response to it,
//! `x = Im((jwI - A)^-1 B U)` (as for one element, with the chain's own `U = N A`). The start is
//! that `x` with the stages' states at the period's end (`e = 0` rising).
//!
//! For a ring, run as its chain `P_0 > G_0 > ... > P_{m-1}` closed by `k G_{m-1}`, this gives
//! every link's states but the closing one's from the stages' own steady state, and the closing
//! link's from `U`: the start the phasor alone could not give.
//!
//! # Hazards
//!
//! The stages' steady state under the sine is the one reached from rest (as the chain's
//! describing function's); a chain with several has the others left out. A chain that does not
//! settle (a subharmonic response) gives the state of its last period: the start is then only
//! a guess, which is all a start is.

use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::hybrid::{Control, HybridSettings};
use crate::lti::StateSpace;
use crate::nonlinearity::{Element, Stage};
use crate::ode::{OdeSettings, Tolerances};
use crate::time::element::{ElementMode, Model, Runner};
use crate::time::{dispatch, TimeLoop};

/// Most periods of the sine the stages are driven for.
pub const MAX_PERIODS: usize = 400;

/// Gauss–Legendre nodes per piece of the output's projection (as
/// [`super::orbit::element_amplitudes`]).
const NODES: usize = 8;

impl Loop {
    /// The amplitude scale of a chain's (or a ring's) cycles: `beta_l` in rad when the cycle's
    /// `sigma` is an engine's (a chain with the engine; a ring whose first place is the engine),
    /// else 1 (as [`super::balance::ChainDf`] and the ring's describing function scale them).
    pub(crate) fn chain_scale(&self) -> f64 {
        let engine = if self.ring.is_some() {
            match self.element.stages().first() {
                Some(Stage::Element(e @ Element::Engine { .. })) => Some(*e),
                _ => None,
            }
        } else {
            self.element.engine()
        };
        match engine {
            Some(Element::Engine { beta_limit_deg, .. }) => beta_limit_deg.to_radians(),
            _ => 1.0,
        }
    }

    /// [`Loop::cycle_start`] of a chain or a ring (see the module docs): `amplitude` is the
    /// cycle's `sigma` (the amplitude of `e` over [`Loop::chain_scale`]).
    ///
    /// # Errors
    ///
    /// A frequency at a pole of the state matrix, a start that is not finite, or the errors of
    /// [`Loop::simulation_loop`] and of the runs.
    pub(crate) fn chain_cycle_start(&self, amplitude: f64, w: f64) -> Result<Vec<f64>> {
        let tl = self.simulation_loop()?;
        let a = amplitude * self.chain_scale();
        let osc = StateSpace::new(
            DMatrix::from_row_slice(2, 2, &[0.0, w, -w, 0.0]),
            DVector::zeros(2),
            DVector::from_vec(vec![-1.0, 0.0]),
            0.0,
        )?;
        let driven = TimeLoop::with_chain(osc, self.element.clone())?;
        let (stages, u) = dispatch!(driven.integration_order(), steady_n(&driven, a, w))?;
        let xs = crate::feedback::forced_state(&tl.linear, w, u)?;
        if xs.iter().chain(&stages).any(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "amplitude",
                amplitude,
                format!(
                    "with w = {} rad/s the start on the cycle is not finite",
                    crate::error::show(w)
                ),
            ));
        }
        tl.state(&xs, &stages)
    }
}

/// The stages' states at the end of the steady period under `a sin(w t)` and the phasor `U` of
/// the chain's output (see the module docs).
fn steady_n<const N: usize>(driven: &TimeLoop, a: f64, w: f64) -> Result<(Vec<f64>, Complex64)> {
    let model = Model::<N>::new(driven);
    let Some(Ok(c)) = &model.chain else {
        return Err(Error::invalid(
            "nonlinearity",
            0.0,
            "a chain of several stages",
        ));
    };
    let period = std::f64::consts::TAU / w;
    let hs = HybridSettings {
        ode: OdeSettings {
            tolerances: Tolerances::relative(1e-11),
            h_max: 0.25 * period.min(1.0),
            ..OdeSettings::default()
        },
        ..HybridSettings::default()
    };
    let (gx, gw) = crate::quadrature::gauss_legendre(NODES)?;
    let len = c.stages.len();
    let active: Vec<usize> = model.active().collect();
    let stage_slots = &active[2..];
    let mut y = [0.0; N];
    y[1] = a;
    let mut range = vec![0.0f64; stage_slots.len()];
    let mut u = Complex64::new(0.0, 0.0);
    for _ in 0..MAX_PERIODS {
        let (mut ca, mut sb) = (0.0, 0.0);
        let mut r = Runner::new(&model, 0.0, y, hs)?;
        r.run(period, |seg| {
            if let ElementMode::Chain(m) = seg.mode {
                let t1 = seg.t1.min(period);
                let (mid, half) = (0.5 * (seg.t0 + t1), 0.5 * (t1 - seg.t0));
                for (xi, wi) in gx.iter().zip(&gw) {
                    let t = mid + half * xi;
                    let ys = seg.step.eval(t);
                    let v = c.values(&m, &ys, model.e(&ys));
                    let (s, co) = (w * t).sin_cos();
                    ca += wi * half * v[len] * co;
                    sb += wi * half * v[len] * s;
                }
                for (rg, &i) in range.iter_mut().zip(stage_slots) {
                    *rg = rg.max(seg.step.y1[i].abs());
                }
            }
            Control::Continue
        })?;
        let mut next = r.state();
        next[0] = 0.0;
        next[1] = a;
        u = Complex64::new(sb, ca) * (2.0 / period);
        let moved = stage_slots
            .iter()
            .zip(&range)
            .any(|(&i, rg)| (next[i] - y[i]).abs() > 1e-10 * rg.max(1e-300));
        y = next;
        if !moved {
            break;
        }
    }
    Ok((stage_slots.iter().map(|&i| y[i]).collect(), u))
}
