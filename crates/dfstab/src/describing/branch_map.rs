//! Where the engine's steady states coexist on the `(Omega, sigma)` plane: one [`BranchPoint`]
//! per point and the bands of coexistence.

use super::*;

/// What coexists at one `(Omega, sigma)` point (from [`all_branches`]).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchPoint {
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// Amplitude ratio.
    pub sigma: f64,
    /// Modes of the attracting steady states (mirror pairs of one-sided orbits counted once).
    pub attracting: Vec<SteadyKind>,
    /// Number of steady states found, attracting or not (mirror images counted separately).
    pub steady_states: usize,
    /// The linear response and an impacting one both attract (the jump band).
    pub coexistence: bool,
    /// A symmetric impacting orbit exists but none attracts, while a non-symmetric one does.
    pub symmetry_breaking: bool,
    /// Largest `|N_i - N_j|` between attracting branches (0 if only one).
    pub jump: f64,
    /// `|N|` of the default branch minus `|N|` of the paper's branch, when both exist (else 0).
    pub paper_error: f64,
}

/// A contiguous range of `sigma` at one `Omega` where a phenomenon occurs (grid resolution).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Band {
    /// `coexistence` or `symmetry-breaking`.
    pub kind: String,
    /// Frequency ratio.
    pub omega_ratio: f64,
    /// First grid `sigma` of the range.
    pub sigma_lo: f64,
    /// Last grid `sigma` of the range.
    pub sigma_hi: f64,
}

/// Map of coexisting steady states over an `(Omega, sigma)` grid for one `xi`, with the bands of
/// coexistence (jump) and symmetry breaking summarized per `Omega` (data for a later report).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BranchMap {
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// Every grid point, `Omega` outer, `sigma` inner.
    pub points: Vec<BranchPoint>,
    /// The bands.
    pub bands: Vec<Band>,
}

/// Computes a [`BranchMap`] (parallel over the grid; about a millisecond a point).
pub fn branch_map(
    xi: f64,
    beta_limit_deg: f64,
    omegas: &[f64],
    sigmas: &[f64],
) -> Result<BranchMap> {
    use rayon::prelude::*;
    let grid: Vec<(f64, f64)> = omegas
        .iter()
        .flat_map(|&o| sigmas.iter().map(move |&s| (o, s)))
        .collect();
    let points: Vec<BranchPoint> = grid
        .par_iter()
        .map(|&(om, sg)| {
            let all = all_branches(xi, om, sg, beta_limit_deg)?;
            let att: Vec<&DescribingFunction> = all
                .iter()
                .filter(|b| {
                    b.value.attracting && b.value.branch.side != Some(crate::labels::Stop::Lower)
                })
                .collect();
            let lin = att.iter().any(|b| b.mode == SteadyKind::Linear);
            let imp = att.iter().any(|b| b.mode != SteadyKind::Linear);
            let sym_exists = all.iter().any(|b| {
                matches!(
                    b.mode,
                    SteadyKind::Touch | SteadyKind::Dwell | SteadyKind::MultiImpact
                )
            });
            let sym_att = att.iter().any(|b| {
                matches!(
                    b.mode,
                    SteadyKind::Touch | SteadyKind::Dwell | SteadyKind::MultiImpact
                )
            });
            let asym_att = att
                .iter()
                .any(|b| matches!(b.mode, SteadyKind::OneSided | SteadyKind::Asymmetric));
            let mut jump: f64 = 0.0;
            for i in 0..att.len() {
                for j in i + 1..att.len() {
                    jump = jump.max((att[i].n() - att[j].n()).norm());
                }
            }
            let default = describing_function(xi, om, sg, beta_limit_deg)?;
            let paper_error = all
                .iter()
                .find(|b| b.paper_branch)
                .map_or(0.0, |pb| default.value.n_mag() - pb.value.n_mag());
            Ok(BranchPoint {
                omega_ratio: om,
                sigma: sg,
                attracting: att.iter().map(|b| b.mode).collect(),
                steady_states: all.len(),
                coexistence: lin && imp,
                symmetry_breaking: sym_exists && !sym_att && asym_att,
                jump,
                paper_error,
            })
        })
        .collect::<Result<_>>()?;
    let mut bands = Vec::new();
    for (kind, pick) in [
        (
            "coexistence",
            (|p: &BranchPoint| p.coexistence) as fn(&BranchPoint) -> bool,
        ),
        ("symmetry-breaking", |p: &BranchPoint| p.symmetry_breaking),
    ] {
        for col in points.chunks(sigmas.len().max(1)) {
            let mut start: Option<f64> = None;
            let mut last = 0.0;
            for p in col {
                if pick(p) {
                    start.get_or_insert(p.sigma);
                    last = p.sigma;
                } else if let Some(lo) = start.take() {
                    bands.push(Band {
                        kind: kind.into(),
                        omega_ratio: p.omega_ratio,
                        sigma_lo: lo,
                        sigma_hi: last,
                    });
                }
            }
            if let Some(lo) = start {
                bands.push(Band {
                    kind: kind.into(),
                    omega_ratio: col[0].omega_ratio,
                    sigma_lo: lo,
                    sigma_hi: last,
                });
            }
        }
    }
    Ok(BranchMap {
        xi,
        beta_limit_deg,
        points,
        bands,
    })
}
