//! The exact counterparts of figures 12 and 13 and the error of the describing-function verdicts.

use super::*;

/// The exact counterpart of figure 12 or 13 ([`exact`]): for every describing-function curve
/// of the boundary set of the same `xi`, its exact curve and the verdict comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ExactFigure {
    /// Engine damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// The settings of the exact curves.
    pub settings: ExactSettings,
    /// The gain range of the verdict comparison `[a1_lo, a1_hi]`, s (that of the exact
    /// continuation: `(1e-3 a1_max, a1_max)`).
    pub verdict_range: (f64, f64),
    /// One per curve of the boundary set, same order (`wn` outer, then `a0`).
    pub curves: Vec<ExactCurve>,
    /// The verdict comparison per curve, same order: the gain range cut into intervals of
    /// constant verdict kinds.
    pub verdicts: Vec<Vec<VerdictPiece>>,
}

/// A gain interval where the describing function's verdict is wrong, with its curve.
#[derive(Debug, Clone, Serialize)]
pub struct VerdictError {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// The interval, its edges and both verdicts.
    #[serde(flatten)]
    pub piece: VerdictPiece,
}

/// The exact figures of the boundary sets `sets` (in their order): every curve's exact curve
/// ([`exact::exact_curve`], in parallel over all curves of all sets, `tick` once per curve),
/// then the verdict comparison against the exact linear stability. The exact part of
/// [`compute_with`] (`settings.a1_max` is replaced by `par.boundary_a1_max`).
///
/// # Errors
///
/// Those of [`exact::exact_curve`] and of the loop parameters.
pub fn exact_figures(
    vehicle: &Vehicle,
    par: &Parameters,
    sets: &[BoundarySet],
    settings: &ExactSettings,
    tick: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ExactFigure>> {
    let plant = vehicle.plant()?;
    let settings = ExactSettings {
        a1_max: par.boundary_a1_max,
        ..settings.clone()
    };
    let range = (1e-3 * settings.a1_max, settings.a1_max);
    let jobs: Vec<(usize, &BoundaryCurves)> = sets
        .iter()
        .enumerate()
        .flat_map(|(k, s)| s.curves.iter().map(move |c| (k, c)))
        .collect();
    let done = jobs
        .par_iter()
        .map(
            |&(k, c)| -> Result<(usize, ExactCurve, Vec<VerdictPiece>)> {
                let e =
                    exact_curve(vehicle, c, par.beta_limit_deg, &settings).with_context(|| {
                        format!(
                            "exact curve for xi = {}, a0 = {}, wn = {}",
                            c.xi, c.a0, c.wn
                        )
                    })?;
                let lin = stable_set(&plant, &LoopParams::new(c.xi, c.wn, c.a0)?);
                let v = verdict_comparison(c, &e, &lin.stable_a1, range);
                tick(&format!(
                    "exact curve xi = {}, a0 = {}, wn = {}",
                    c.xi, c.a0, c.wn
                ));
                Ok((k, e, v))
            },
        )
        .collect::<Result<Vec<_>>>()?;
    let mut figs: Vec<ExactFigure> = sets
        .iter()
        .map(|s| ExactFigure {
            xi: s.xi,
            beta_limit_deg: s.beta_limit_deg,
            settings: settings.clone(),
            verdict_range: range,
            curves: Vec::new(),
            verdicts: Vec::new(),
        })
        .collect();
    for (k, e, v) in done {
        figs[k].curves.push(e);
        figs[k].verdicts.push(v);
    }
    Ok(figs)
}

/// The wrong-verdict intervals of `figs`, in their order (figure, curve, gain).
pub fn verdict_errors(figs: &[&ExactFigure]) -> Vec<VerdictError> {
    figs.iter()
        .flat_map(|f| {
            f.curves.iter().zip(&f.verdicts).flat_map(|(c, v)| {
                v.iter().filter(|p| !p.agrees).map(|p| VerdictError {
                    xi: c.xi,
                    a0: c.a0,
                    wn: c.wn,
                    piece: *p,
                })
            })
        })
        .collect()
}
