//! The gain-phase overlay of figure 10: `G(jw)` with the `1/N` curves.

use super::*;

/// A point of the gain-phase plane (figures 9, 10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverlayPoint {
    /// Amplitude ratio (`None` on the `G` curve).
    pub sigma: Option<f64>,
    /// Frequency, rad/s.
    pub w: f64,
    /// Gain in dB: `20 log10 |G|` or `20 log10 (1/|N|)`.
    pub mag_db: f64,
    /// Phase in degrees: `arg G` (continuous in `w`), or `180 - psi_1` in [0, 360) (eq. (28)).
    pub phase_deg: f64,
}

/// A constant-`sigma` or constant-`w` line of the dimensioned `1/N` plot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverlayLine {
    /// The constant value (`sigma`, or `w` in rad/s).
    pub constant: f64,
    /// Points (default branch of `N`).
    pub points: Vec<OverlayPoint>,
}

/// Figure-10 data: `G(jw)` with the `1/N` curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Overlay {
    /// `G(jw)` at the given frequencies.
    pub g: Vec<OverlayPoint>,
    /// `1/N` at constant `w`, `sigma` varying.
    pub constant_w: Vec<OverlayLine>,
    /// `1/N` at constant `sigma`, `w` varying.
    pub constant_sigma: Vec<OverlayLine>,
}

pub(super) fn inv_point<N: Nonlinearity + ?Sized>(
    nl: &N,
    sigma: f64,
    w: f64,
) -> Result<Option<OverlayPoint>> {
    let bs = nl.branches(sigma, w)?;
    Ok(bs.first().map(|d| OverlayPoint {
        sigma: Some(sigma),
        w,
        mag_db: -20.0 * d.n.norm().log10(),
        phase_deg: (180.0 - d.n.arg().to_degrees()).rem_euclid(360.0),
    }))
}

/// Gain-phase overlay of `G` (frequencies `ws`) and of `1/N` along `w in const_ws` (over `sigmas`) and
/// `sigma in const_sigmas` (over `ws`).
pub fn overlay<N: Nonlinearity + ?Sized>(
    nl: &N,
    lp: &LinearPart,
    ws: &[f64],
    sigmas: &[f64],
    const_ws: &[f64],
    const_sigmas: &[f64],
) -> Result<Overlay> {
    let f = lp.transfer_function();
    Tf::new(f.num.clone(), f.den.clone())?;
    let f = f.factored();
    let g = ws
        .iter()
        .map(|&w| OverlayPoint {
            sigma: None,
            w,
            mag_db: 20.0 * lp.g(w).norm().log10(),
            phase_deg: f.phase(w).to_degrees(),
        })
        .collect();
    let mut constant_w = Vec::new();
    for &w in const_ws {
        let mut pts = Vec::new();
        for &s in sigmas {
            pts.extend(inv_point(nl, s, w)?);
        }
        constant_w.push(OverlayLine {
            constant: w,
            points: pts,
        });
    }
    let mut constant_sigma = Vec::new();
    for &s in const_sigmas {
        let mut pts = Vec::new();
        for &w in ws {
            pts.extend(inv_point(nl, s, w)?);
        }
        constant_sigma.push(OverlayLine {
            constant: s,
            points: pts,
        });
    }
    Ok(Overlay {
        g,
        constant_w,
        constant_sigma,
    })
}
