//! The analyses behind the paper's figures 8-11 and the worked cases: their result records and
//! the routines that compute them from the library (harmonic balance, exact linear stability, the
//! time domain).

use super::*;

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
pub(super) fn worked_cases(plant: &crate::tf::Tf, par: &Parameters) -> Result<Vec<WorkedCase>> {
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

pub(super) fn fig10_part(plant: &crate::tf::Tf, par: &Parameters, a1: f64) -> Result<Fig10Part> {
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

pub(super) fn boundary_set(
    plant: &crate::tf::Tf,
    par: &Parameters,
    xi: f64,
) -> Result<BoundarySet> {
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
pub(super) fn checkpoints(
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

pub(super) fn worked_verify(vehicle: &Vehicle, par: &Parameters) -> Result<Vec<WorkedVerify>> {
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

pub(super) fn fig11(plant: &crate::tf::Tf, par: &Parameters) -> Result<Fig11> {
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

pub(super) fn fig8_part(plant: &crate::tf::Tf, par: &Parameters, xi: f64) -> Result<Fig8Part> {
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

pub(super) fn engine_waveform(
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
