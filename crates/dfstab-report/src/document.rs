//! The documents of a report folder, besides the figures and the page: `results.json` (the
//! results with the list of figure files, [`ResultsDoc`], [`LoopResultsDoc`]), `checkpoints.csv`
//! (the simulation checkpoints, [`checkpoint_table`]) and, with `--exact`, `verdict_errors.csv`
//! (where the describing function's verdict is wrong, [`verdict_table`]); and which file names a
//! report folder may hold ([`is_report_file`]).

use dfstab::paper as results;
use serde::Serialize;

use crate::format::{enum_name, num};
use crate::plots::Rendered;
use results::Results;

/// The files of one figure, relative to the report directory.
#[derive(Debug, Clone, Serialize)]
pub struct FigureFiles {
    /// File stem.
    pub id: String,
    /// Title shown in the page.
    pub title: String,
    /// SVG file name.
    pub svg: String,
    /// PNG file name.
    pub png: String,
    /// CSV file name (the data behind the figure).
    pub csv: String,
}

/// The document written as `results.json`: the results plus the list of figure files.
#[derive(Debug, Serialize)]
pub struct ResultsDoc<'a> {
    /// Every analysis result, parameter and comparison row.
    #[serde(flatten)]
    pub results: &'a Results,
    /// The figures in page order, with their files.
    pub figures: Vec<FigureFiles>,
}

/// The files of each rendered figure.
pub fn figure_files(rendered: &[Rendered]) -> Vec<FigureFiles> {
    rendered
        .iter()
        .map(|r| FigureFiles {
            id: r.id.into(),
            title: r.title.into(),
            svg: format!("{}.svg", r.id),
            png: format!("{}.png", r.id),
            csv: format!("{}.csv", r.id),
        })
        .collect()
}

/// Columns of `checkpoints.csv`.
pub const CHECKPOINT_HEADER: [&str; 23] = [
    "xi",
    "a0",
    "wn_rad_s",
    "branch",
    "point",
    "df_branch",
    "a1_s",
    "predicted",
    "sigma_pred",
    "w_pred_rad_s",
    "outcome",
    "sigma_sim",
    "w_sim_rad_s",
    "sigma_rel_diff",
    "w_rel_diff",
    "threshold_sigma",
    "threshold_rel_diff",
    "verdict",
    "orbit_sigma",
    "orbit_w_rad_s",
    "orbit_stability",
    "orbit_spectral_radius",
    "stability_agrees",
];

/// The simulation checkpoints as CSV rows ([`CHECKPOINT_HEADER`]); `None` when they were not
/// computed. The outcome of an unstable point is `below/above` its bisection threshold, and its
/// simulated `sigma`, `w` are the saddle cycle measured there; `orbit_*` is the exact periodic
/// orbit of the row ([`dfstab::time::orbit`]); empty fields are quantities that do not apply or could
/// not be measured.
pub fn checkpoint_table(r: &Results) -> Option<Vec<Vec<String>>> {
    let opt = |v: Option<f64>| v.map_or_else(String::new, num);
    Some(
        r.checkpoints
            .as_ref()?
            .iter()
            .map(|c| {
                let b = &c.row;
                let v = &b.row;
                let stable = v.predicted_stable;
                let sim = v.simulated.as_ref();
                let saddle = v.orbit.as_ref().filter(|_| !stable);
                let outcome = sim.map_or_else(
                    || {
                        v.threshold_outcomes.map_or_else(String::new, |(lo, hi)| {
                            format!("{}/{}", enum_name(lo), enum_name(hi))
                        })
                    },
                    |s| enum_name(s.outcome),
                );
                vec![
                    num(c.xi),
                    num(c.a0),
                    num(c.wn),
                    b.branch_index.to_string(),
                    b.point_index.to_string(),
                    v.branch.map(|b| b.to_string()).unwrap_or_default(),
                    num(v.gain),
                    if stable { "stable" } else { "unstable" }.into(),
                    num(v.predicted_ratio()),
                    num(v.predicted_w),
                    outcome,
                    opt(sim
                        .and_then(|s| s.sigma())
                        .or(saddle.and_then(|o| o.sigma()))),
                    opt(sim.and_then(|s| s.w).or(saddle.map(|o| o.w))),
                    opt(v.amplitude_error),
                    opt(v.w_error),
                    opt(v.threshold_sigma()),
                    opt(v.threshold_error),
                    enum_name(v.verdict),
                    opt(v.orbit.as_ref().and_then(|o| o.sigma())),
                    opt(v.orbit.as_ref().map(|o| o.w)),
                    v.orbit
                        .as_ref()
                        .map_or_else(String::new, |o| enum_name(o.stability)),
                    opt(v.orbit.as_ref().map(|o| o.spectral_radius)),
                    v.stability_agrees
                        .map_or_else(String::new, |a| a.to_string()),
                ]
            })
            .collect(),
    )
}

/// Columns of `verdict_errors.csv`.
pub const VERDICT_HEADER: [&str; 19] = [
    "xi",
    "a0",
    "wn_rad_s",
    "a1_lo_s",
    "a1_lo_resolution_s",
    "a1_lo_edge",
    "a1_hi_s",
    "a1_hi_resolution_s",
    "a1_hi_edge",
    "a1_sample_s",
    "df_verdict",
    "df_sigma",
    "exact_verdict",
    "exact_sigma",
    "exact_w_rad_s",
    "exact_branch_stopped",
    "resolved",
    "df_branch_unmatched",
    "established",
];

/// The name of an edge's source (with the bifurcation kind or the branch end).
pub fn edge_name(e: &results::exact::Edge) -> String {
    use results::exact::EdgeSource as S;
    match e.source {
        S::Bifurcation { bifurcation } => enum_name(bifurcation),
        S::ExactBranch { end: Some(end) } => format!("exact_branch_end_{}", enum_name(end)),
        S::ExactBranch { end: None } => "exact_branch_turn".into(),
        s => serde_json::to_value(s)
            .ok()
            .and_then(|v| v.get("kind")?.as_str().map(String::from))
            .unwrap_or_default(),
    }
}

/// The kind of a verdict and its amplitude ratio and frequency (empty when it has none).
pub fn verdict_cells(v: &dfstab::balance::Verdict) -> (String, String, String) {
    use dfstab::balance::Verdict as V;
    let kind = serde_json::to_value(v)
        .ok()
        .and_then(|j| j.get("kind")?.as_str().map(String::from))
        .unwrap_or_default();
    match *v {
        V::StableBelow { sigma } => (kind, num(sigma), String::new()),
        V::StableLimitCycle { sigma, w } => (kind, num(sigma), num(w)),
        V::Stable | V::Divergent => (kind, String::new(), String::new()),
    }
}

/// The wrong-verdict intervals as CSV rows ([`VERDICT_HEADER`]); `None` without `--exact`.
pub fn verdict_table(r: &Results) -> Option<Vec<Vec<String>>> {
    Some(
        r.verdict_errors
            .as_ref()?
            .iter()
            .map(|e| {
                let p = &e.piece;
                let (dk, ds, _) = verdict_cells(&p.df);
                let (xk, xs, xw) = verdict_cells(&p.exact);
                vec![
                    num(e.xi),
                    num(e.a0),
                    num(e.wn),
                    num(p.lo.a1),
                    num(p.lo.resolution),
                    edge_name(&p.lo),
                    num(p.hi.a1),
                    num(p.hi.resolution),
                    edge_name(&p.hi),
                    num(p.a1_sample),
                    dk,
                    ds,
                    xk,
                    xs,
                    xw,
                    p.exact_branch_stopped.to_string(),
                    p.resolved.to_string(),
                    p.df_branch_unmatched.to_string(),
                    p.established().to_string(),
                ]
            })
            .collect(),
    )
}

/// The files a report folder may hold: those [`crate::write`] writes (every figure's SVG, PNG and CSV,
/// `checkpoints.csv`, `verdict_errors.csv`, `results.json`, `index.html`). A folder holding
/// anything else is not replaced by a new report.
pub fn is_report_file(name: &str) -> bool {
    if [
        "checkpoints.csv",
        "verdict_errors.csv",
        "results.json",
        "index.html",
    ]
    .contains(&name)
    {
        return true;
    }
    let ids = crate::plots::paper::registry()
        .iter()
        .map(|f| f.id)
        .chain(crate::plots::loops::registry().iter().map(|f| f.id))
        .collect::<Vec<_>>();
    ids.iter().any(|id| {
        ["svg", "png", "csv"]
            .iter()
            .any(|ext| name == format!("{id}.{ext}"))
    })
}

/// The document written as `results.json` by `report --loop`: the loop report plus the figure
/// files.
#[derive(Debug, Serialize)]
pub struct LoopResultsDoc<'a> {
    /// Every analysis of the loop.
    #[serde(flatten)]
    pub results: &'a dfstab::loop_report::LoopReport,
    /// The figures in page order, with their files.
    pub figures: Vec<FigureFiles>,
}
