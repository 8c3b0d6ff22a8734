//! The largest Lyapunov exponent of a loop's motion by Benettin's pair and by tangent
//! propagation with the exact return-map derivative (a loop with a delay: on its discretised
//! return map, [`super::delayed`]).

use serde::{Deserialize, Serialize};

use super::AttractorSettings;
use crate::error::{require_positive, Error, Result};
use crate::feedback::Loop;
use crate::time::element::Model;
use crate::time::orbit::{
    admissible, map_jacobian, return_map_for, section_scales, variables, JacobianMethod,
    OrbitSettings,
};
use crate::time::sim::start_state;
use crate::time::{dispatch, TimeLoop};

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
    /// spreads (and, with a delay, [`Lyapunov::node_change`]).
    pub uncertainty: f64,
    /// A loop with a delay: the exponents are those of the return map with the history
    /// discretised on this many Chebyshev nodes past the section point's own (the delayed
    /// orbits' finer discretisation, [`crate::time::delayed::orbit`]); `None` (absent from the
    /// JSON) without a delay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history_nodes: Option<usize>,
    /// A loop with a delay: the change of the tangent exponent from half as many nodes to
    /// [`Lyapunov::history_nodes`], 1/s (the discretisation's error); `None` without a delay.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node_change: Option<f64>,
}

/// The largest Lyapunov exponent of the motion of `lp` from the section point `start` (a state
/// vector at a maximum of `e`, e.g. a point of [`LongRun::section_points`](super::LongRun::section_points)) over `time` s, by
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
    let tl = super::study_loop(lp)?;
    dispatch!(
        tl.integration_order(),
        lyapunov_n(&tl, start, period, time, settings)
    )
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
    if tl.delay.is_some() {
        // The history is part of the state: the discretised map ([`super::delayed`]).
        return super::delayed::exponents(&model, tl, start, (period, time), s, &os);
    }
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
        history_nodes: None,
        node_change: None,
    })
}
