//! The largest Lyapunov exponent of a loop with a delay: both methods of the module docs on
//! the return map discretised as the delayed orbits discretise it
//! ([`crate::time::delayed::orbit`]).
//!
//! The state at the section of a delayed loop is the state vector and the input's history
//! over `[-tau, 0]`; [`DelayedMap`] holds the history on `M + 1` Chebyshev nodes and maps the
//! state vector's Newton variables and the `M` node values to their values at the next return.
//! Benettin's pair is two trajectories of that map (`y_k` and `y_k + d0 u_k` in the scaled
//! unknowns, `d0` = [`AttractorSettings::separation`]); the tangent method propagates
//! `v_{k+1} = DP v_k` with `DP` by one-sided differences ([`fd_jacobian`], the derivative whose
//! eigenvalues are the delayed orbits' multipliers). Both run with `2 M` =
//! `2` [`HISTORY_NODES`] nodes (the discretisation of the reported multipliers); the tangent
//! method runs again with `M` nodes, and the change of its exponent is
//! [`Lyapunov::node_change`], part of [`Lyapunov::uncertainty`].

use nalgebra::DVector;

use super::{AttractorSettings, Lyapunov};
use crate::error::{Error, Result};
use crate::time::delayed::orbit::{fd_jacobian, DelayedMap, HISTORY_NODES};
use crate::time::element::Model;
use crate::time::orbit::{admissible, OrbitSettings};
use crate::time::sim::start_state;
use crate::time::TimeLoop;

/// The sums of one chain of returns: `ln g_k` of Benettin's pair and of the tangent method,
/// the time, and the exponents over the first half.
#[derive(Debug, Clone, Copy)]
struct Sums {
    benettin: f64,
    tangent: f64,
    time: f64,
    returns: usize,
    half: Option<(f64, f64)>,
}

/// The exponents of the delayed loop `tl` (its model `model`, the return maps' settings `os`;
/// see the module docs) from the section state `start` (its history held at `e(start)` and
/// warmed up by two returns, as the delayed orbits start), over `time` s of returns of about
/// `period` s.
///
/// # Errors
///
/// Bad start ([`Error::InvalidParameter`](crate::Error::InvalidParameter)); a return map that
/// does not return or diverges ([`Error::NoConvergence`](crate::Error::NoConvergence)); a
/// non-finite stretching ([`Error::Numerical`]).
pub(super) fn exponents<const N: usize>(
    model: &Model<N>,
    tl: &TimeLoop,
    start: &[f64],
    (period, time): (f64, f64),
    s: &AttractorSettings,
    os: &OrbitSettings,
) -> Result<Lyapunov> {
    let tau = tl.delay.as_ref().map_or(0.0, |d| d.tau);
    let y0 = admissible(model, start_state(model, tl, start)?);
    let fine = chain(
        model,
        tau,
        2 * HISTORY_NODES,
        y0,
        (period, time),
        s,
        os,
        true,
    )?;
    let coarse = chain(model, tau, HISTORY_NODES, y0, (period, time), s, os, false)?;
    let t = fine.time;
    let (b, tg) = (fine.benettin / t, fine.tangent / t);
    let (bh, th) = fine.half.unwrap_or((b, tg));
    let node_change = (tg - coarse.tangent / coarse.time).abs();
    let uncertainty = (b - tg)
        .abs()
        .max((b - bh).abs())
        .max((tg - th).abs())
        .max(node_change);
    Ok(Lyapunov {
        benettin: b,
        benettin_half: bh,
        tangent: tg,
        tangent_half: th,
        returns: fine.returns,
        time: t,
        uncertainty,
        history_nodes: Some(2 * HISTORY_NODES),
        node_change: Some(node_change),
    })
}

/// Normalises `v` to unit length and returns its length before.
fn unit(v: &mut DVector<f64>) -> f64 {
    let n = v.norm();
    *v /= n;
    n
}

/// One chain of returns of the map with `nodes` history nodes from `y0` over `time` s: the
/// tangent method, and with `pair` Benettin's pair too (module docs).
#[allow(clippy::too_many_arguments)]
fn chain<const N: usize>(
    model: &Model<N>,
    tau: f64,
    nodes: usize,
    y0: [f64; N],
    (period, time): (f64, f64),
    s: &AttractorSettings,
    os: &OrbitSettings,
    pair: bool,
) -> Result<Sums> {
    let mut map = DelayedMap::new(model, tau, nodes, period, os, y0);
    let mut z = map.warmed(&y0)?;
    let first = map.run(&z, false)?;
    let (_, r) = map.scales(&first);
    let k = z.len();
    let d0 = s.separation;
    let mut u = DVector::from_element(k, 1.0);
    unit(&mut u);
    let mut v = u.clone();
    let mut sums = Sums {
        benettin: 0.0,
        tangent: 0.0,
        time: 0.0,
        returns: 0,
        half: None,
    };
    let mut ret = first;
    while sums.time < time {
        let p = map.unknowns(&ret.end, &ret.nodes);
        // Tangent propagation with the map's derivative, in the scaled unknowns.
        let dp = fd_jacobian(&mut map, &z, &ret, &r, os.fd_step)?;
        let mut nv = DVector::from_fn(k, |i, _| {
            (0..k).map(|j| dp[(i, j)] * r[j] * v[j]).sum::<f64>() / r[i]
        });
        sums.tangent += unit(&mut nv).ln();
        v = nv;
        // Benettin: the neighbour z + d0 u, mapped beside z.
        if pair {
            let w = map.projected(DVector::from_fn(k, |j, _| z[j] + d0 * u[j] * r[j]));
            let pr = map.run(&w, false)?;
            let pw = map.unknowns(&pr.end, &pr.nodes);
            let mut du = DVector::from_fn(k, |i, _| (pw[i] - p[i]) / r[i]);
            sums.benettin += (unit(&mut du) / d0).ln();
            u = du;
        }
        sums.time += ret.t;
        sums.returns += 1;
        if sums.half.is_none() && sums.time >= 0.5 * time {
            sums.half = Some((sums.benettin / sums.time, sums.tangent / sums.time));
        }
        if !(sums.benettin.is_finite() && sums.tangent.is_finite()) {
            return Err(Error::Numerical {
                what: "Lyapunov exponent",
                detail: format!(
                    "a non-finite stretching after {} returns of the delayed map ({nodes} \
                     history nodes)",
                    sums.returns
                ),
            });
        }
        z = map.projected(p);
        if sums.time < time {
            ret = map.run(&z, false)?;
        }
    }
    Ok(sums)
}
