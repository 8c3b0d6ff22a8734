//! The paper's reproduction driver: every number a figure, a table or `results.json` of
//! `dfstab report` shows, computed once from the library's analyses ([`compute`]), and the
//! comparison with the numbers the paper states ([`checks`]). The CLI's plots and HTML page, and the
//! Python package, only read a [`Results`].
//!
//! Analyses are `Option` fields where they may be missing (harmonic balance: `worked`, `fig10`,
//! `fig11`, `boundaries`; the closed-loop simulation checkpoints, `checkpoints`); a figure or
//! section whose field is `None` is left out of the report.

use std::f64::consts::PI;

use crate::actuator::{steady_state, EngineParams};
use crate::balance::{
    boundaries, case, overlay, region_map, BoundaryCurves, Case, ContinuationOptions, DfTable,
    LinearPart, Overlay, RegionMap, SearchBox, Stability, Verdict,
};
use crate::describing::{figure5_paper, EngineDf, Figure5};
use crate::error::{Error, Result};
use crate::feedback::Loop;
use crate::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};
use crate::linear::{
    boundary_curve, gain_phase, linear_open_loop, log_grid, margins, max_stable_a0, open_loop_g,
    root_locus, stable_set, BoundaryPoint, GainPhasePoint, LoopParams, Margins, MaxA0, RootLocus,
    StableSet,
};
use crate::vehicle::Vehicle;
use crate::verify::{
    verify_branches, verify_loop, BoundaryVerifyRow, BoundaryVerifySettings, LoopVerifySettings,
    VerifyRow,
};
use rayon::prelude::*;
use serde::Serialize;

pub mod checks;
pub mod exact;
mod exact_figures;
mod figures;
pub mod margins;

pub use exact_figures::{exact_figures, verdict_errors, ExactFigure, VerdictError};
use figures::{
    boundary_set, checkpoints, engine_waveform, fig10_part, fig11, fig8_part, worked_cases,
    worked_verify,
};
pub use figures::{
    BoundaryBranch, BoundarySet, Checkpoint, EngineWaveform, Fig10Cycle, Fig10Part, Fig11,
    Fig8Part, Fig9, GainPhaseCurve, Nichols, PlantSummary, WorkedCase, WorkedVerify,
    PAPER_FIG8_POINTS,
};

use checks::Check;
use exact::{exact_curve, verdict_comparison, ExactCurve, ExactSettings, VerdictPiece};

/// What the report computes: every parameter of every analysis, in one place.
#[derive(Debug, Clone, Serialize)]
pub struct Parameters {
    /// Stop angle `beta_l`, degrees (enters `gamma = sin(beta)`).
    pub beta_limit_deg: f64,
    /// Figure 8: engine damping ratios of parts (a) and (b).
    pub fig8_xi: Vec<f64>,
    /// Figure 8: engine natural frequencies, rad/s.
    pub fig8_wn: Vec<f64>,
    /// Figure 8: frequency range `[w_min, w_max]` (rad/s) and points of the boundary parametrisation.
    pub fig8_w_range: (f64, f64, usize),
    /// Figure 8: attitude gains at which the stable `mu` intervals are listed (the paper's text).
    pub fig8_a0_checks: Vec<f64>,
    /// Figure 9 and Nichols chart: attitude gain `a0`.
    pub gain_phase_a0: f64,
    /// Figure 9 and Nichols chart: rate gains `a1`, s.
    pub gain_phase_a1: Vec<f64>,
    /// Figure 9: frequency range `[w_min, w_max]` (rad/s) and points.
    pub gain_phase_w_range: (f64, f64, usize),
    /// Nichols chart and root locus: engine damping ratio `xi`.
    pub loop_xi: f64,
    /// Nichols chart and root locus: engine natural frequency `wn`, rad/s.
    pub loop_wn: f64,
    /// Root locus: largest `a1` (s) and number of `a1` values.
    pub root_locus_a1: (f64, usize),
    /// Figure 4: `(xi, Omega, sigma)` of parts (a), (b), (c).
    pub fig4_cases: Vec<(f64, f64, f64)>,
    /// Figure 4: samples per period.
    pub fig4_samples: usize,
    /// The worked example of figure 10 (harmonic balance at `a0 = gain_phase_a0`, `xi = loop_xi`,
    /// `wn = loop_wn`): `(beta_l in degrees, a1)` of each case. The paper's stated numbers are for
    /// these stop angles, whatever the report's `beta_limit_deg`.
    pub worked_cases: Vec<(f64, f64)>,
    /// Figure 10: rate gains of parts (a) and (b), s (at `a0 = gain_phase_a0`, `xi = loop_xi`,
    /// `wn = loop_wn`, the report's stop angle).
    pub fig10_a1: Vec<f64>,
    /// Figure 10: frequency range `[w_min, w_max]` (rad/s) and points of `G` and of the
    /// constant-`sigma` lines.
    pub fig10_w_range: (f64, f64, usize),
    /// Figure 10: amplitude-ratio range and points of the constant-`w` lines.
    pub fig10_sigma_range: (f64, f64, usize),
    /// Figure 10: frequencies of the constant-`w` lines of `1/N`, rad/s.
    pub fig10_const_w: Vec<f64>,
    /// Figure 10: amplitude ratios of the constant-`sigma` lines of `1/N`.
    pub fig10_const_sigma: Vec<f64>,
    /// Figures 12 and 13: engine damping ratios (one figure each).
    pub boundary_xi: Vec<f64>,
    /// Figures 12 and 13: attitude gains (parts a-e).
    pub boundary_a0: Vec<f64>,
    /// Figures 12 and 13: engine natural frequencies, rad/s (one curve family each).
    pub boundary_wn: Vec<f64>,
    /// Figures 12 and 13: largest rate gain traced, s.
    pub boundary_a1_max: f64,
    /// Simulation checkpoints (`verify::verify_boundaries`, default settings, along the
    /// boundaries of figures 12-13 for the same `a0`, `wn` and `a1_max`): the damping ratios
    /// checked, a subset of `boundary_xi` (kept small for the report's time budget).
    pub checkpoint_xi: Vec<f64>,
    /// Figure 11: `(xi, wn, a0)` of the region map (a case where all four regions appear).
    pub fig11_case: (f64, f64, f64),
    /// Figure 11: rate gains `(first, last, count)`, uniform, s.
    pub fig11_a1: (f64, f64, usize),
    /// Figure 11: amplitude ratios `(first, last, count)`, uniform.
    pub fig11_sigma: (f64, f64, usize),
    /// The margins section ([`mod@margins`]): `(xi, a0, wn, a1)` of each design, `a1 = None` for the
    /// geometric middle of the stable interval of `a1`.
    pub margin_designs: Vec<(f64, f64, f64, Option<f64>)>,
    /// The margins section: the largest amplitude ratio of the describing-function margins and
    /// the runs' start `e(0)/beta_l`.
    pub margin_amplitude: f64,
}

impl Parameters {
    /// The paper's parameters, with stop angle `beta_limit_deg`.
    pub fn paper(beta_limit_deg: f64) -> Self {
        Parameters {
            beta_limit_deg,
            fig8_xi: vec![0.7, 0.4],
            fig8_wn: vec![2.0, 3.0, 4.0, 5.0],
            fig8_w_range: (0.01, 200.0, 1500),
            fig8_a0_checks: vec![10.0, 20.0, 30.0, 40.0, 50.0],
            gain_phase_a0: 20.0,
            gain_phase_a1: vec![12.0, 20.0, 35.0, 50.0],
            gain_phase_w_range: (0.1, 20.0, 300),
            loop_xi: 0.4,
            loop_wn: 2.0,
            root_locus_a1: (100.0, 401),
            fig4_cases: vec![(0.4, 1.2, 2.0), (0.2, 0.6, 1.0), (0.2, 1.0, 0.5)],
            fig4_samples: 400,
            worked_cases: vec![(90.0, 35.0), (90.0, 12.0), (45.0, 35.0)],
            fig10_a1: vec![35.0, 12.0],
            fig10_w_range: (0.3, 5.0, 160),
            fig10_sigma_range: (0.3, 3.0, 100),
            fig10_const_w: vec![0.6, 0.8, 1.0, 1.2, 1.6, 2.0, 2.5, 3.0],
            fig10_const_sigma: vec![0.5, 0.7, 0.9, 1.2, 1.5, 2.0, 3.0],
            boundary_xi: vec![0.4, 0.7],
            boundary_a0: vec![10.0, 20.0, 30.0, 40.0, 50.0],
            boundary_wn: vec![2.0, 3.0, 4.0, 5.0],
            boundary_a1_max: 80.0,
            checkpoint_xi: vec![0.4, 0.7],
            fig11_case: (0.4, 3.0, 20.0),
            fig11_a1: (0.5, 80.0, 160),
            fig11_sigma: (0.025, 5.0, 200),
            margin_designs: vec![
                (0.4, 20.0, 2.0, Some(35.0)),
                (0.4, 10.0, 2.0, None),
                (0.4, 20.0, 3.0, None),
                (0.4, 20.0, 5.0, None),
                (0.7, 20.0, 3.0, None),
            ],
            margin_amplitude: 1.0,
        }
    }
}

/// Everything the report shows.
#[derive(Debug, Clone, Serialize)]
pub struct Results {
    /// Tool name and version that produced the results.
    pub generator: String,
    /// The vehicle used.
    pub vehicle: Vehicle,
    /// Its plant transfer function.
    pub plant: PlantSummary,
    /// Parameters of every analysis.
    pub parameters: Parameters,
    /// Figure 8 (a) and (b).
    pub fig8: Vec<Fig8Part>,
    /// Figure 9.
    pub fig9: Fig9,
    /// Root locus of the linear loop as `a1` varies.
    pub root_locus: RootLocus,
    /// Nichols chart of the linear loop.
    pub nichols: Nichols,
    /// Figure 4 (a), (b), (c) from integration and in closed form.
    pub fig4: Vec<EngineWaveform>,
    /// Figure 5 (a) `xi = 0.4` and (b) `xi = 0.7`: the inverse describing function
    /// (`describing::figure5_paper` at the report's stop angle).
    pub fig5: Vec<Figure5>,
    /// The worked example of figure 10 (`par.worked_cases`): limit cycles by harmonic balance.
    pub worked: Option<Vec<WorkedCase>>,
    /// Figure 10 (a) and (b): the gain-phase construction of the limit cycles.
    pub fig10: Option<Vec<Fig10Part>>,
    /// Figures 12 and 13, in the order of `par.boundary_xi`.
    pub boundaries: Option<Vec<BoundarySet>>,
    /// Figure 11: the four regions.
    pub fig11: Option<Fig11>,
    /// Simulation checkpoints along the boundaries of figures 12-13 (`par.checkpoint_xi`), in the
    /// order of `checkpoint_xi`, then `wn`, `a0`, branch and point.
    pub checkpoints: Option<Vec<Checkpoint>>,
    /// The worked example (`par.worked_cases`) checked by simulation, with the saddle cycle of the
    /// unstable prediction and the exact orbit of every row.
    pub worked_verify: Option<Vec<WorkedVerify>>,
    /// The margins of the worked example and of stable designs by every kind (`par.margin_designs`).
    pub margins: Option<Vec<margins::DesignMargins>>,
    /// The comparison with the numbers the paper states, one row each.
    pub checks: Vec<Check>,
    /// The exact figure 12 (`report --exact` only; absent from `results.json` otherwise).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact_fig12: Option<ExactFigure>,
    /// The exact figure 13 (`report --exact` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exact_fig13: Option<ExactFigure>,
    /// The gain intervals where the describing function's verdict is wrong, over both exact
    /// figures (`report --exact` only; [`exact::verdict_comparison`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub verdict_errors: Option<Vec<VerdictError>>,
}

/// What a report computes beyond the paper's analyses.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// The exact figures 12-13 with these settings (`report --exact`); their `a1_max` is the
    /// report's `boundary_a1_max`.
    pub exact: Option<ExactSettings>,
}

/// Runs every analysis of the report. `tick` is called once per finished analysis (for a progress
/// bar); the number of calls is [`ANALYSES`].
pub fn compute(
    vehicle: &Vehicle,
    par: &Parameters,
    tick: &(dyn Fn(&str) + Sync),
) -> Result<Results> {
    compute_with(vehicle, par, &Extras::default(), tick)
}

/// Number of `tick` calls [`compute_with`] makes: [`ANALYSES`], plus one per exact curve (every
/// `(xi, a0, wn)` of figures 12-13) with `extras.exact`.
pub fn analyses(par: &Parameters, extras: &Extras) -> u64 {
    let exact = if extras.exact.is_some() {
        par.boundary_xi.len() * par.boundary_a0.len() * par.boundary_wn.len()
    } else {
        0
    };
    ANALYSES + exact as u64
}

/// [`compute`] with the [`Extras`]: with `extras.exact`, the exact figures 12-13 (computed
/// beside the simulation checkpoints, from the same traced boundaries) and the wrong-verdict
/// intervals. The paper's analyses are the same as [`compute`]'s, bit for bit.
pub fn compute_with(
    vehicle: &Vehicle,
    par: &Parameters,
    extras: &Extras,
    tick: &(dyn Fn(&str) + Sync),
) -> Result<Results> {
    crate::error::require_open_closed("beta-limit", par.beta_limit_deg, 0.0, 90.0)?;
    let plant = vehicle.plant()?;
    let loop_p = LoopParams::new(par.loop_xi, par.loop_wn, par.gain_phase_a0)?;

    // The longest chain first: the boundaries of figures 12-13, then the simulation checkpoints
    // (and the exact curves) that start from them; everything else is left to the other
    // thread(s) to take. Each analysis is independent: the order changes no number.
    let (
        ((bounds, exact), ckpts),
        (
            ((fig8, (fig4, fig5)), (fig9, (nichols, rl))),
            ((worked, fig10), (fig11, (worked_ver, margins_r))),
        ),
    ) = rayon::join(
        || {
            let r = par
                .boundary_xi
                .par_iter()
                .map(|&xi| boundary_set(&plant, par, xi))
                .collect::<Result<Vec<_>>>();
            tick("figures 12-13: nonlinear stability boundaries");
            // The checkpoints and the exact curves start from these curves: traced once, not
            // again.
            let (c, e) = match &r {
                Ok(sets) => rayon::join(
                    || {
                        let c = checkpoints(vehicle, par, sets);
                        tick("simulation checkpoints");
                        c
                    },
                    || {
                        extras
                            .exact
                            .as_ref()
                            .map(|s| exact_figures(vehicle, par, sets, s, tick))
                    },
                ),
                Err(_) => {
                    tick("simulation checkpoints");
                    (Ok(Vec::new()), None)
                }
            };
            ((r, e), c)
        },
        || {
            rayon::join(
                || {
                    rayon::join(
                        || {
                            rayon::join(
                                || {
                                    let r = par
                                        .fig8_xi
                                        .par_iter()
                                        .map(|&xi| fig8_part(&plant, par, xi))
                                        .collect::<Result<Vec<_>>>();
                                    tick("figure 8: linear stability boundaries");
                                    r
                                },
                                || {
                                    rayon::join(
                                        || {
                                            let r = par
                                                .fig4_cases
                                                .par_iter()
                                                .map(|&(xi, om, sg)| {
                                                    engine_waveform(
                                                        xi,
                                                        om,
                                                        sg,
                                                        par.beta_limit_deg,
                                                        par.fig4_samples,
                                                    )
                                                })
                                                .collect::<Result<Vec<_>>>();
                                            tick("figure 4: engine waveforms");
                                            r
                                        },
                                        || {
                                            let r = figure5_paper(par.beta_limit_deg)
                                                .context("figure 5: inverse describing function");
                                            tick("figure 5: inverse describing function");
                                            r
                                        },
                                    )
                                },
                            )
                        },
                        || {
                            rayon::join(
                                || -> Result<Fig9> {
                                    let (w0, w1, n) = par.gain_phase_w_range;
                                    let ws = log_grid(w0, w1, n)?;
                                    let curves = par
                                        .gain_phase_a1
                                        .iter()
                                        .map(|&a1| GainPhaseCurve {
                                            a1,
                                            points: gain_phase(
                                                &open_loop_g(&plant, par.gain_phase_a0, a1),
                                                &ws,
                                            ),
                                        })
                                        .collect();
                                    tick("figure 9: gain-phase of G");
                                    Ok(Fig9 {
                                        a0: par.gain_phase_a0,
                                        curves,
                                    })
                                },
                                || {
                                    rayon::join(
                                        || -> Result<Nichols> {
                                            let (w0, w1, n) = par.gain_phase_w_range;
                                            let ws = log_grid(w0, w1, n)?;
                                            let mut curves = Vec::new();
                                            let mut ms = Vec::new();
                                            for &a1 in &par.gain_phase_a1 {
                                                let eg = linear_open_loop(&plant, &loop_p, a1);
                                                curves.push(GainPhaseCurve {
                                                    a1,
                                                    points: gain_phase(&eg, &ws),
                                                });
                                                ms.push(margins(&plant, &loop_p, a1, w0, w1)?);
                                            }
                                            tick("Nichols chart of E G");
                                            Ok(Nichols {
                                                params: loop_p,
                                                curves,
                                                margins: ms,
                                            })
                                        },
                                        || -> Result<RootLocus> {
                                            let (a1_max, n) = par.root_locus_a1;
                                            let r = root_locus(&plant, &loop_p, a1_max, n)?;
                                            tick("root locus");
                                            Ok(r)
                                        },
                                    )
                                },
                            )
                        },
                    )
                },
                || {
                    rayon::join(
                        || {
                            rayon::join(
                                || {
                                    let r = worked_cases(&plant, par);
                                    tick("harmonic balance: worked example");
                                    r
                                },
                                || {
                                    let r = par
                                        .fig10_a1
                                        .par_iter()
                                        .map(|&a1| fig10_part(&plant, par, a1))
                                        .collect::<Result<Vec<_>>>();
                                    tick("figure 10: gain-phase construction");
                                    r
                                },
                            )
                        },
                        || {
                            rayon::join(
                                || {
                                    let r = fig11(&plant, par);
                                    tick("figure 11: regions");
                                    r
                                },
                                || {
                                    rayon::join(
                                        || worked_verify(vehicle, par),
                                        || {
                                            let r = margins::design_margins(vehicle, par);
                                            tick("margins: worked example and stable designs");
                                            r
                                        },
                                    )
                                },
                            )
                        },
                    )
                },
            )
        },
    );
    let mut results = Results {
        generator: format!("dfstab {}", env!("CARGO_PKG_VERSION")),
        vehicle: vehicle.clone(),
        plant: PlantSummary {
            num: plant.num.coeffs().to_vec(),
            den: plant.den.coeffs().to_vec(),
            zeros: plant.zeros(),
            poles: plant.poles(),
        },
        parameters: par.clone(),
        fig8: fig8?,
        fig9: fig9?,
        root_locus: rl?,
        nichols: nichols?,
        fig4: fig4?,
        fig5: fig5?,
        worked: Some(worked?),
        fig10: Some(fig10?),
        boundaries: Some(bounds?),
        fig11: Some(fig11?),
        checkpoints: Some(ckpts?),
        worked_verify: Some(worked_ver?),
        margins: Some(margins_r?),
        checks: Vec::new(),
        exact_fig12: None,
        exact_fig13: None,
        verdict_errors: None,
    };
    if let Some(figs) = exact.transpose()? {
        let mut figs = figs.into_iter();
        results.exact_fig12 = figs.next();
        results.exact_fig13 = figs.next();
        let both: Vec<&ExactFigure> = results
            .exact_fig12
            .iter()
            .chain(&results.exact_fig13)
            .collect();
        results.verdict_errors = Some(verdict_errors(&both));
    }
    results.checks = checks::evaluate(&results);
    Ok(results)
}

/// Number of `tick` calls [`compute`] makes.
pub const ANALYSES: u64 = 12;

/// Adds what was being computed to an error (the message the CLI prints).
trait Context<T> {
    fn context(self, what: &str) -> Result<T>;
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T>;
}

impl<T> Context<T> for Result<T> {
    fn context(self, what: &str) -> Result<T> {
        self.map_err(|e| Error::Context {
            what: what.to_string(),
            source: Box::new(e),
        })
    }
    fn with_context(self, what: impl FnOnce() -> String) -> Result<T> {
        self.map_err(|e| Error::Context {
            what: what(),
            source: Box::new(e),
        })
    }
}
