//! Periodic orbits of several returns to the section: Newton ([`crate::time::newton`]) on
//! `P^K(y) - y` with the product of the exact return-map derivatives.

use serde::{Deserialize, Serialize};

use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::time::delayed::orbit::find_delayed_orbit;
use crate::time::element::Model;
use crate::time::newton::{newton, Damping, NewtonFailure, NewtonProblem, NewtonSettings};
use crate::time::orbit::{
    admissible, map_jacobian, return_map_for, scaled_max, section_scales, stepped, variables,
    JacobianMethod, OrbitSettings,
};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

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
    /// A loop with a delay: the multipliers' accuracy, their change when the discretised
    /// history is refined ([`crate::time::delayed::orbit`]); `None` (absent from the JSON)
    /// without a delay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub multiplier_accuracy: Option<f64>,
    /// The settled orbit of an attractor study of a chain or a ring
    /// ([`super::AttractorStudy::settled`]): the fundamental amplitude of every element's input over the
    /// orbit's period, from the first (the chain's input `e`), in each element's input units, as
    /// `orbit` reports them ([`crate::time::chain::orbit::element_amplitudes`]); empty (absent
    /// from the JSON) otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitudes: Vec<f64>,
}

/// The orbit of `K = returns` returns through the section point nearest `guess` by Newton's
/// method on `P^K(y) - y` (the derivative `DP^K` the product of the exact return-map
/// derivatives along the `K` returns, [`crate::time::monodromy`]; a halving line search), and
/// its multipliers: the eigenvalues of `DP^K` at the fixed point without the one of smallest
/// modulus (the flow direction, which every `DP` maps to zero; the Floquet multiplier 1 of the
/// flow is thus removed). `period` is a guess of one return time. For `K = 1` this is
/// [`find_orbit`](crate::time::orbit::find_orbit)'s orbit.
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
    settings.validate()?;
    let tl = super::study_loop(lp)?;
    if tl.delay.is_some() {
        return delayed_orbit(&tl, guess, period, returns, settings);
    }
    dispatch!(
        tl.integration_order(),
        multi_n(&tl, guess, period, returns, settings)
    )
}

/// The orbit of a loop with a delay: Newton on its discretised one-return map
/// ([`find_delayed_orbit`]: the history on Chebyshev nodes, refined from
/// [`HISTORY_NODES`](crate::time::delayed::orbit::HISTORY_NODES) to twice as many), its
/// multipliers those of the finer discretisation with their accuracy.
///
/// # Errors
///
/// `returns` above 1 ([`Error::InvalidParameter`]: the delayed orbits are fixed points of the
/// one-return map), and those of [`find_delayed_orbit`].
fn delayed_orbit(
    tl: &TimeLoop,
    guess: &[f64],
    period: f64,
    returns: usize,
    settings: &OrbitSettings,
) -> Result<MultiReturnOrbit> {
    if returns != 1 {
        return Err(Error::invalid(
            "returns",
            returns as f64,
            "must be 1 for a loop with a delay: its orbits are found on the one-return map so far",
        ));
    }
    let d = find_delayed_orbit(tl, guess, period, settings)?;
    let o = d.orbit;
    Ok(MultiReturnOrbit {
        returns,
        state: o.state,
        period: o.period,
        multipliers: o.multipliers,
        spectral_radius: o.spectral_radius,
        stability: o.stability,
        residual: o.residual,
        multiplier_accuracy: Some(d.multiplier_change),
        amplitudes: Vec::new(),
    })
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
        let trial = stepped(self.map.model, &x.y, self.vars, dx, lambda);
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
        multiplier_accuracy: None,
        amplitudes: Vec::new(),
    })
}
