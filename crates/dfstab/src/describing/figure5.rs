//! The paper's figure 5: the inverse describing function along lines of constant `sigma` or
//! constant `Omega`.

use super::*;

/// A line of figure 5: the inverse describing function along constant `sigma` or constant `Omega`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure5Line {
    /// The value held constant (`sigma` for [`Figure5::constant_sigma`], `Omega` otherwise).
    pub constant: f64,
    /// Default-branch values along the line, in the order of the varying parameter.
    pub points: Vec<DescribingFunction>,
    /// Other attracting branches met along the line (the jump region), from [`all_branches`].
    pub other_attracting: Vec<DescribingFunction>,
}

/// Data of figure 5 for one damping ratio: `1/|N|` against `180 - psi_1` (no plotting here).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Figure5 {
    /// Damping ratio.
    pub xi: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// Lines of constant `sigma` (varying `Omega`).
    pub constant_sigma: Vec<Figure5Line>,
    /// Lines of constant `Omega` (varying `sigma`).
    pub constant_omega: Vec<Figure5Line>,
}

pub(super) fn figure5_line(
    xi: f64,
    beta_limit_deg: f64,
    constant: f64,
    varying: &[f64],
    sigma_constant: bool,
) -> Result<Figure5Line> {
    use rayon::prelude::*;
    let rows: Vec<(DescribingFunction, Vec<DescribingFunction>)> = varying
        .par_iter()
        .map(|&v| {
            let (om, sg) = if sigma_constant {
                (v, constant)
            } else {
                (constant, v)
            };
            let main = describing_function(xi, om, sg, beta_limit_deg)?;
            let others: Vec<DescribingFunction> = all_branches(xi, om, sg, beta_limit_deg)?
                .into_iter()
                .filter(|b| b.value.attracting && (b.n() - main.n()).norm() > 1e-9)
                .collect();
            Ok((main, others))
        })
        .collect::<Result<_>>()?;
    let mut points = Vec::new();
    let mut other_attracting = Vec::new();
    for (m, o) in rows {
        points.push(m);
        other_attracting.extend(o);
    }
    Ok(Figure5Line {
        constant,
        points,
        other_attracting,
    })
}

/// Figure 5 data: for each `sigma` in `sigmas` a line over `omegas`, and for each `Omega` in `omegas_const`
/// a line over `sigmas_fine`. The paper draws `xi = 0.4` and `0.7`.
pub fn figure5(
    xi: f64,
    beta_limit_deg: f64,
    sigmas: &[f64],
    omegas: &[f64],
    omegas_const: &[f64],
    sigmas_fine: &[f64],
) -> Result<Figure5> {
    let constant_sigma = sigmas
        .iter()
        .map(|&s| figure5_line(xi, beta_limit_deg, s, omegas, true))
        .collect::<Result<_>>()?;
    let constant_omega = omegas_const
        .iter()
        .map(|&o| figure5_line(xi, beta_limit_deg, o, sigmas_fine, false))
        .collect::<Result<_>>()?;
    Ok(Figure5 {
        xi,
        beta_limit_deg,
        constant_sigma,
        constant_omega,
    })
}

/// Figure 5 on default grids for the paper's two damping ratios, `xi = 0.4` and `0.7`: lines of
/// constant `sigma` in {0.25, 0.5, ..., 3} over `Omega` = 0.2..2 (step 0.05), and lines of constant
/// `Omega` in {0.4, 0.6, ..., 2} over `sigma` = 0.25..3 (step 0.05).
pub fn figure5_paper(beta_limit_deg: f64) -> Result<Vec<Figure5>> {
    let sigmas: Vec<f64> = (1..=12).map(|k| 0.25 * k as f64).collect();
    let omegas: Vec<f64> = (0..=36).map(|k| 0.2 + 0.05 * k as f64).collect();
    let omegas_const: Vec<f64> = (0..=8).map(|k| 0.4 + 0.2 * k as f64).collect();
    let sigmas_fine: Vec<f64> = (0..=55).map(|k| 0.25 + 0.05 * k as f64).collect();
    [0.4, 0.7]
        .iter()
        .map(|&xi| {
            figure5(
                xi,
                beta_limit_deg,
                &sigmas,
                &omegas,
                &omegas_const,
                &sigmas_fine,
            )
        })
        .collect()
}
