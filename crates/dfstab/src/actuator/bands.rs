//! Band edges: where the linear and an impacting response coexist (the jump band), where the
//! symmetric orbit breaks symmetry, and where no period-one attractor exists (the table of
//! [the module tour](super)).

use super::*;

/// Edges, in `sigma`, of the parameter bands where the paper's rule is incomplete, at one
/// `(xi, Omega)`, found by [`all_steady_states`] and bisection (relative resolution about 1e-6 of
/// `1/A`). `None` when the band is not found (narrower than `1e-9/A`, or absent).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BandEdges {
    /// Damping ratio.
    pub xi: f64,
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// `1/A`: grazing, where the linear response reaches the stops.
    pub sigma_grazing: f64,
    /// Jump band `(sigma_lo, sigma_hi)`, below `1/A`: the linear response and an impacting one both
    /// attract.
    pub coexistence: Option<(f64, f64)>,
    /// Above `1/A`: a symmetric impacting orbit exists, none attracts, a non-symmetric one does.
    pub symmetry_breaking: Option<(f64, f64)>,
    /// Above `1/A`: no period-one steady state attracts (the response has a longer period).
    pub no_period_one_attractor: Option<(f64, f64)>,
}

#[derive(Clone, Copy)]
pub(super) struct Flags {
    pub(super) coexist: bool,
    pub(super) breaking: bool,
    pub(super) none: bool,
}

pub(super) fn flags(p: &EngineParams) -> Result<Flags> {
    let all = all_steady_states(p)?;
    let att = |f: &dyn Fn(&SteadyState) -> bool| all.iter().any(|s| s.attracting() && f(s));
    let lin = att(&|s| s.mode == SteadyKind::Linear);
    let imp = att(&|s| s.mode != SteadyKind::Linear);
    let sym_exists = all
        .iter()
        .any(|s| s.symmetric && s.mode != SteadyKind::Linear);
    Ok(Flags {
        coexist: lin && imp,
        breaking: sym_exists && !att(&|s| s.symmetric) && att(&|s| !s.symmetric),
        none: !all.iter().any(SteadyState::attracting),
    })
}

/// See [`BandEdges`]. About 0.1 s per call.
pub fn band_edges(xi: f64, omega_ratio: f64) -> Result<BandEdges> {
    let base = EngineParams::new(xi, omega_ratio, 1.0)?;
    let s0 = 1.0 / base.linear_amplitude();
    let at = |rel: f64| EngineParams::new(xi, omega_ratio, s0 * rel);
    // geometric grid of relative distances from grazing, on both sides
    let deltas: Vec<f64> = (0..48).map(|k| 1e-9 * 1.6f64.powi(k)).collect();
    let below: Vec<Flags> = deltas
        .iter()
        .filter(|d| **d < 0.9)
        .map(|d| flags(&at(1.0 - d)?))
        .collect::<Result<_>>()?;
    let above: Vec<Flags> = deltas
        .iter()
        .map(|d| flags(&at(1.0 + d)?))
        .collect::<Result<_>>()?;
    // refine an edge between grid deltas d_in (flag true) and d_out (false) by bisection in log d
    let refine = |d_in: f64, d_out: f64, side: f64, pick: fn(&Flags) -> bool| -> Result<f64> {
        let (mut a, mut b) = (d_in.ln(), d_out.ln());
        for _ in 0..20 {
            let m = 0.5 * (a + b);
            if pick(&flags(&at(1.0 + side * m.exp())?)?) {
                a = m;
            } else {
                b = m;
            }
        }
        Ok(1.0 + side * a.exp())
    };
    let band = |fl: &[Flags], side: f64, pick: fn(&Flags) -> bool| -> Result<Option<(f64, f64)>> {
        let Some(first) = fl.iter().position(pick) else {
            return Ok(None);
        };
        let last = fl.iter().rposition(pick).unwrap_or(first);
        let near = if first == 0 {
            1.0 + side * deltas[0]
        } else {
            refine(deltas[first], deltas[first - 1], side, pick)?
        };
        let far = if last + 1 >= fl.len() {
            1.0 + side * deltas[last]
        } else {
            refine(deltas[last], deltas[last + 1], side, pick)?
        };
        let (lo, hi) = if side < 0.0 { (far, near) } else { (near, far) };
        Ok(Some((s0 * lo, s0 * hi)))
    };
    Ok(BandEdges {
        xi,
        omega_ratio,
        sigma_grazing: s0,
        coexistence: band(&below, -1.0, |f| f.coexist)?,
        symmetry_breaking: band(&above, 1.0, |f| f.breaking)?,
        no_period_one_attractor: band(&above, 1.0, |f| f.none)?,
    })
}
