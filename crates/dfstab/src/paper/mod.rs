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
        }
    }
}

/// One connected piece of a linear stability boundary, in the order of its crossing frequency.
#[derive(Debug, Clone, Serialize)]
pub struct BoundaryBranch {
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Points `(w, a0, a1, mu)` along the branch.
    pub points: Vec<BoundaryPoint>,
}

/// Figure 8, one part: the linear stability boundaries for one damping ratio.
#[derive(Debug, Clone, Serialize)]
pub struct Fig8Part {
    /// Engine damping ratio.
    pub xi: f64,
    /// Boundary branches, all `wn`.
    pub branches: Vec<BoundaryBranch>,
    /// The largest stable `a0` per `wn`.
    pub max_a0: Vec<MaxA0>,
    /// Exact stable sets at the check gains `a0` (per `wn`, then `a0`).
    pub sets: Vec<StableSet>,
    /// Points `(mu, a0)` of the boundary that the paper's text states (for the plot).
    pub paper_points: Vec<(f64, f64)>,
}

/// The boundary points the text of figure 8 states: `(xi, mu, a0)` (a0 = 10; wn = 2 and 4).
pub const PAPER_FIG8_POINTS: [(f64, f64, f64); 4] = [
    (0.7, 0.35, 10.0),
    (0.7, 1.2, 10.0),
    (0.7, 0.13, 10.0),
    (0.7, 2.7, 10.0),
];

/// One gain-phase curve.
#[derive(Debug, Clone, Serialize)]
pub struct GainPhaseCurve {
    /// Rate gain `a1`, s.
    pub a1: f64,
    /// Points `(w, |.|, dB, phase)`.
    pub points: Vec<GainPhasePoint>,
}

/// Figure 9: gain-phase curves of `G(jw) = (a0 + a1 s) A/C` (eq. 24).
#[derive(Debug, Clone, Serialize)]
pub struct Fig9 {
    /// Attitude gain.
    pub a0: f64,
    /// One curve per `a1`.
    pub curves: Vec<GainPhaseCurve>,
}

/// The Nichols chart of the linear loop `E(s) G(s)` (engine without stops) with its margins.
#[derive(Debug, Clone, Serialize)]
pub struct Nichols {
    /// Loop parameters (`xi`, `wn`, `a0`).
    pub params: LoopParams,
    /// One curve per `a1`.
    pub curves: Vec<GainPhaseCurve>,
    /// Margins per curve, same order.
    pub margins: Vec<Margins>,
}

/// Figure 4, one part: the settled response `delta(tau)` of the engine with stops to
/// `beta_c = beta0 sin(2 pi tau)`, by event-driven integration.
#[derive(Debug, Clone, Serialize)]
pub struct EngineWaveform {
    /// Damping ratio.
    pub xi: f64,
    /// Frequency ratio `Omega = w/wn`.
    pub omega_ratio: f64,
    /// Amplitude ratio `sigma = beta0/beta_l`.
    pub sigma: f64,
    /// How the settled response meets the stops.
    pub kind: ResponseKind,
    /// `(tau, delta)` with `delta = beta/beta0`; the stops are at `+-1/sigma`.
    pub integrated: Vec<(f64, f64)>,
    /// The closed form of Appendix A (eqs. (13)-(15), `actuator::steady_state`) at the same `tau`,
    /// drawn over the integrated response.
    pub closed_form: Option<Vec<(f64, f64)>>,
    /// Branch label of the closed-form steady state.
    pub closed_form_branch: Option<crate::labels::BranchLabel>,
    /// Largest `|delta_integrated - delta_closed_form|` over the samples.
    pub max_difference: Option<f64>,
    /// Amplitude of the fundamental of `delta`.
    pub delta_fundamental_amplitude: f64,
    /// Phase of the fundamental of `delta`, degrees.
    pub delta_fundamental_phase_deg: f64,
}

/// The plant `theta/gamma = A(s)/C(s)` (eq. 21, common factors cancelled) of the vehicle used.
#[derive(Debug, Clone, Serialize)]
pub struct PlantSummary {
    /// Coefficients of `A(s)`, constant term first.
    pub num: Vec<f64>,
    /// Coefficients of `C(s)`, constant term first.
    pub den: Vec<f64>,
    /// Zeros, 1/s, as `[re, im]`.
    pub zeros: Vec<num_complex::Complex64>,
    /// Poles, 1/s, as `[re, im]`.
    pub poles: Vec<num_complex::Complex64>,
}

/// One case of the worked example: every limit cycle of `1 + N G = 0` (eq. 27) and the verdict.
#[derive(Debug, Clone, Serialize)]
pub struct WorkedCase {
    /// Stop angle `beta_l`, degrees.
    pub beta_limit_deg: f64,
    /// Engine damping ratio.
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Gains, limit cycles and verdict (`balance::case`).
    pub case: Case,
}

/// Harmonic balance at each `(beta_l, a1)` of `par.worked_cases` (one `N` table per stop angle).
fn worked_cases(plant: &crate::tf::Tf, par: &Parameters) -> Result<Vec<WorkedCase>> {
    let (xi, wn, a0) = (par.loop_xi, par.loop_wn, par.gain_phase_a0);
    par.worked_cases
        .par_iter()
        .map(|&(beta, a1)| {
            let nl = EngineDf::new(xi, wn, beta)?;
            let table = DfTable::new(&nl, SearchBox::default())?;
            let c = case(&table, plant, xi, wn, a0, a1)
                .with_context(|| format!("limit cycles for a1 = {a1}, beta_l = {beta}"))?;
            Ok(WorkedCase {
                beta_limit_deg: beta,
                xi,
                wn,
                case: c,
            })
        })
        .collect()
}

/// A limit cycle as marked in figure 10: at the point `G(jw)` of the gain-phase plane.
#[derive(Debug, Clone, Serialize)]
pub struct Fig10Cycle {
    /// Amplitude ratio `sigma = beta0/beta_l`.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Stability (sign of the harmonic-balance Jacobian).
    pub stability: Stability,
    /// Branch of the engine's describing function.
    pub branch: crate::labels::BranchLabel,
    /// `|G(jw)|`.
    pub mag: f64,
    /// Phase of `G(jw)`, degrees, on the same sheet as the drawn `G` curve.
    pub phase_deg: f64,
}

/// Figure 10, one part: the graphical construction of the limit cycles in the gain-phase plane.
#[derive(Debug, Clone, Serialize)]
pub struct Fig10Part {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// Engine damping ratio.
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// `G(jw)` and the dimensioned `1/N` lines (`balance::overlay`, default branch of `N`).
    pub overlay: Overlay,
    /// The limit cycles (`balance::case`, every branch).
    pub cycles: Vec<Fig10Cycle>,
}

fn fig10_part(plant: &crate::tf::Tf, par: &Parameters, a1: f64) -> Result<Fig10Part> {
    let (xi, wn, a0, beta) = (
        par.loop_xi,
        par.loop_wn,
        par.gain_phase_a0,
        par.beta_limit_deg,
    );
    let nl = EngineDf::new(xi, wn, beta)?;
    let table = DfTable::new(&nl, SearchBox::default())?;
    let c = case(&table, plant, xi, wn, a0, a1)
        .with_context(|| format!("figure 10: limit cycles for a1 = {a1}"))?;
    let lp = LinearPart::paper(plant, a0, a1);
    let (w0, w1, nw) = par.fig10_w_range;
    let (s0, s1, ns) = par.fig10_sigma_range;
    let ws = log_grid(w0, w1, nw)?;
    let sigmas = log_grid(s0, s1, ns)?;
    let ov = overlay(
        &nl,
        &lp,
        &ws,
        &sigmas,
        &par.fig10_const_w,
        &par.fig10_const_sigma,
    )
    .with_context(|| format!("figure 10: gain-phase overlay for a1 = {a1}"))?;
    let cycles = c
        .limit_cycles
        .cycles
        .iter()
        .map(|l| {
            let g = lp.g(l.w);
            // The drawn curve's phase at the nearest frequency picks the sheet.
            let near =
                ov.g.iter()
                    .min_by(|a, b| (a.w / l.w).ln().abs().total_cmp(&(b.w / l.w).ln().abs()))
                    .map_or(0.0, |p| p.phase_deg);
            let ph = g.arg().to_degrees();
            let phase_deg = ph + 360.0 * ((near - ph) / 360.0).round();
            Fig10Cycle {
                sigma: l.sigma,
                w: l.w,
                stability: l.stability,
                branch: l.branch,
                mag: g.norm(),
                phase_deg,
            }
        })
        .collect();
    Ok(Fig10Part {
        a0,
        a1,
        xi,
        wn,
        beta_limit_deg: beta,
        overlay: ov,
        cycles,
    })
}

/// Figures 12 (`xi = 0.4`) and 13 (`xi = 0.7`): the limit-cycle amplitude against `a1`.
#[derive(Debug, Clone, Serialize)]
pub struct BoundarySet {
    /// Engine damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// One entry per `(wn, a0)`, `wn` outer (`balance::boundaries`).
    pub curves: Vec<BoundaryCurves>,
}

fn boundary_set(plant: &crate::tf::Tf, par: &Parameters, xi: f64) -> Result<BoundarySet> {
    let beta = par.beta_limit_deg;
    let opts = ContinuationOptions {
        a1_max: par.boundary_a1_max,
        ..ContinuationOptions::default()
    };
    let curves = boundaries(
        |wn| EngineDf::new(xi, wn, beta),
        plant,
        xi,
        &par.boundary_a0,
        &par.boundary_wn,
        SearchBox::default(),
        &opts,
        &|| {},
    )
    .with_context(|| format!("nonlinear stability boundaries for xi = {xi}"))?;
    Ok(BoundarySet {
        xi,
        beta_limit_deg: beta,
        curves,
    })
}

/// One simulation checkpoint: a point of the boundaries of figure 12 or 13 checked in the time
/// domain ([`crate::verify::verify_branches`] on the paper's loop of its `(a0, wn)`).
#[derive(Debug, Clone, Serialize)]
pub struct Checkpoint {
    /// Engine damping ratio of the boundary set.
    pub xi: f64,
    /// Attitude gain of the curve.
    pub a0: f64,
    /// Engine natural frequency of the curve, rad/s.
    pub wn: f64,
    /// The check: branch and point, prediction, verdict, simulated result, relative differences.
    #[serde(flatten)]
    pub row: BoundaryVerifyRow,
}

/// The checkpoints along the boundaries of `sets` (figures 12-13, traced once): a damping ratio of
/// `par.checkpoint_xi` without a set is traced here. Every curve's points are checked on the
/// paper's loop ([`Loop::lester`]) of its `(a0, wn)`, all in parallel.
fn checkpoints(
    vehicle: &Vehicle,
    par: &Parameters,
    sets: &[BoundarySet],
) -> Result<Vec<Checkpoint>> {
    let settings = BoundaryVerifySettings {
        a1_max: par.boundary_a1_max,
        ..BoundaryVerifySettings::default()
    };
    let sets = par
        .checkpoint_xi
        .par_iter()
        .map(|&xi| -> Result<Vec<Checkpoint>> {
            let traced = sets.iter().find(|s| s.xi.to_bits() == xi.to_bits());
            let own;
            let curves = match traced {
                Some(set) => &set.curves,
                None => {
                    own = boundary_set(&vehicle.plant()?, par, xi)?;
                    &own.curves
                }
            };
            let rows = curves
                .par_iter()
                .map(|c| -> Result<Vec<Checkpoint>> {
                    // Built at a1 = 1 (a loop takes a1 > 0); verify_branches runs each point
                    // at its own a1.
                    let l = Loop::lester(vehicle, c.a0, 1.0, xi, c.wn, par.beta_limit_deg)?;
                    let rows = verify_branches(&l, &c.branches, &settings, &|_, _| {})?;
                    Ok(rows
                        .into_iter()
                        .map(|row| Checkpoint {
                            xi,
                            a0: c.a0,
                            wn: c.wn,
                            row,
                        })
                        .collect())
                })
                .collect::<Result<Vec<_>>>()
                .with_context(|| format!("simulation checkpoints for xi = {xi}"))?;
            Ok(rows.into_iter().flatten().collect())
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(sets.into_iter().flatten().collect())
}

/// One row of the worked example checked in the time domain: a harmonic-balance cycle of
/// `par.worked_cases` with its simulated motion, the saddle or exact orbit, and the differences
/// ([`crate::verify::verify_loop`] on the paper's loop, default settings, 300 s runs).
#[derive(Debug, Clone, Serialize)]
pub struct WorkedVerify {
    /// Stop angle `beta_l`, degrees.
    pub beta_limit_deg: f64,
    /// The check.
    #[serde(flatten)]
    pub row: VerifyRow,
}

fn worked_verify(vehicle: &Vehicle, par: &Parameters) -> Result<Vec<WorkedVerify>> {
    let sets = par
        .worked_cases
        .par_iter()
        .map(|&(bl, a1)| -> Result<Vec<WorkedVerify>> {
            let l = Loop::lester(vehicle, par.gain_phase_a0, a1, par.loop_xi, par.loop_wn, bl)?;
            let rows =
                verify_loop(&l, &[a1], &LoopVerifySettings::default()).with_context(|| {
                    format!("worked example by simulation, a1 = {a1}, beta_l = {bl}")
                })?;
            Ok(rows
                .into_iter()
                .map(|row| WorkedVerify {
                    beta_limit_deg: bl,
                    row,
                })
                .collect())
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(sets.into_iter().flatten().collect())
}

/// Figure 11: where a disturbance of each amplitude goes, over `(a1, sigma)`.
#[derive(Debug, Clone, Serialize)]
pub struct Fig11 {
    /// Engine damping ratio.
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// Fates and verdicts (`balance::region_map`). Not in `results.json` (the fate of every cell
    /// is in `fig11.csv`); the verdict per rate gain is, as `verdicts`.
    #[serde(skip)]
    pub map: RegionMap,
    /// Rate gains of the map, s.
    pub a1s: Vec<f64>,
    /// The verdict per rate gain.
    pub verdicts: Vec<Verdict>,
}

fn uniform(first: f64, last: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    (0..n)
        .map(|i| first + (last - first) * i as f64 / (n - 1) as f64)
        .collect()
}

fn fig11(plant: &crate::tf::Tf, par: &Parameters) -> Result<Fig11> {
    let (xi, wn, a0) = par.fig11_case;
    let beta = par.beta_limit_deg;
    let nl = EngineDf::new(xi, wn, beta)?;
    let table = DfTable::new(&nl, SearchBox::default())?;
    let (a, b, n) = par.fig11_a1;
    let (c, d, m) = par.fig11_sigma;
    let map = region_map(
        &table,
        plant,
        xi,
        wn,
        a0,
        &uniform(a, b, n),
        &uniform(c, d, m),
    )
    .context("figure 11: region map")?;
    Ok(Fig11 {
        xi,
        wn,
        beta_limit_deg: beta,
        a1s: map.a1s.clone(),
        verdicts: map.verdicts.clone(),
        map,
    })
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

/// What a report computes beyond the paper's analyses.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// The exact figures 12-13 with these settings (`report --exact`); their `a1_max` is the
    /// report's `boundary_a1_max`.
    pub exact: Option<ExactSettings>,
}

/// Splits points sampled on a log grid of ratio `ratio` into runs of consecutive grid points.
fn split_branches(wn: f64, points: Vec<BoundaryPoint>, ratio: f64) -> Vec<BoundaryBranch> {
    let mut out: Vec<BoundaryBranch> = Vec::new();
    let mut current: Vec<BoundaryPoint> = Vec::new();
    for p in points {
        if let Some(last) = current.last() {
            if p.w / last.w > ratio * (1.0 + 1e-6) {
                out.push(BoundaryBranch {
                    wn,
                    points: std::mem::take(&mut current),
                });
            }
        }
        current.push(p);
    }
    if current.len() > 1 {
        out.push(BoundaryBranch {
            wn,
            points: current,
        });
    }
    out.retain(|b| b.points.len() > 1);
    out
}

fn fig8_part(plant: &crate::tf::Tf, par: &Parameters, xi: f64) -> Result<Fig8Part> {
    let (w0, w1, n) = par.fig8_w_range;
    let ws = log_grid(w0, w1, n)?;
    let ratio = ws[1] / ws[0];
    let per_wn: Vec<(Vec<BoundaryBranch>, MaxA0, Vec<StableSet>)> = par
        .fig8_wn
        .par_iter()
        .map(|&wn| -> Result<_> {
            let branches = split_branches(wn, boundary_curve(plant, xi, wn, &ws), ratio);
            let a0 = max_stable_a0(plant, xi, wn)
                .with_context(|| format!("largest stable a0 for xi = {xi}, wn = {wn}"))?;
            let sets = par
                .fig8_a0_checks
                .iter()
                .map(|&a0| Ok(stable_set(plant, &LoopParams::new(xi, wn, a0)?)))
                .collect::<Result<Vec<_>>>()?;
            Ok((branches, MaxA0 { xi, wn, a0 }, sets))
        })
        .collect::<Result<_>>()?;
    let mut part = Fig8Part {
        xi,
        branches: Vec::new(),
        max_a0: Vec::new(),
        sets: Vec::new(),
        paper_points: PAPER_FIG8_POINTS
            .iter()
            .filter(|p| (p.0 - xi).abs() < 1e-12)
            .map(|p| (p.1, p.2))
            .collect(),
    };
    for (b, m, s) in per_wn {
        part.branches.extend(b);
        part.max_a0.push(m);
        part.sets.extend(s);
    }
    Ok(part)
}

fn engine_waveform(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_deg: f64,
    samples: usize,
) -> Result<EngineWaveform> {
    let orbit = engine_steady_state(
        xi,
        omega_ratio,
        sigma,
        beta_limit_deg.to_radians(),
        [0.0, 0.0],
        &SteadyStateSettings::default(),
    )
    .with_context(|| {
        format!("engine steady state for xi = {xi}, Omega = {omega_ratio}, sigma = {sigma}")
    })?;
    let st = steady_state(&EngineParams::new(xi, omega_ratio, sigma)?).with_context(|| {
        format!("closed-form steady state for xi = {xi}, Omega = {omega_ratio}, sigma = {sigma}")
    })?;
    let integrated = orbit.sample_delta(samples);
    let closed_form: Vec<(f64, f64)> = integrated.iter().map(|&(t, _)| (t, st.delta(t))).collect();
    let max_difference = integrated
        .iter()
        .zip(&closed_form)
        .map(|(a, b)| (a.1 - b.1).abs())
        .fold(0.0, f64::max);
    Ok(EngineWaveform {
        xi,
        omega_ratio,
        sigma,
        kind: orbit.kind,
        integrated,
        closed_form: Some(closed_form),
        closed_form_branch: Some(st.branch),
        max_difference: Some(max_difference),
        delta_fundamental_amplitude: orbit.delta_fundamental.amplitude,
        delta_fundamental_phase_deg: orbit.delta_fundamental.phase * 180.0 / PI,
    })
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

    let (
        ((fig8, (fig4, fig5)), (fig9, (nichols, rl))),
        ((worked, fig10), (((bounds, exact), ckpts), (fig11, worked_ver))),
    ) = rayon::join(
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
                            let r = par
                                .boundary_xi
                                .par_iter()
                                .map(|&xi| boundary_set(&plant, par, xi))
                                .collect::<Result<Vec<_>>>();
                            tick("figures 12-13: nonlinear stability boundaries");
                            // The checkpoints and the exact curves start from these curves:
                            // traced once, not again.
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
                                    let r = fig11(&plant, par);
                                    tick("figure 11: regions");
                                    r
                                },
                                || worked_verify(vehicle, par),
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
pub const ANALYSES: u64 = 11;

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
