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

/// The values at one point `(Omega, sigma)` of figure 5: the default branch, and the other
/// attracting branches of [`all_branches`].
fn figure5_point(
    xi: f64,
    beta_limit_deg: f64,
    om: f64,
    sg: f64,
) -> Result<(DescribingFunction, Vec<DescribingFunction>)> {
    let main = describing_function(xi, om, sg, beta_limit_deg)?;
    let others: Vec<DescribingFunction> = all_branches(xi, om, sg, beta_limit_deg)?
        .into_iter()
        .filter(|b| b.value.attracting && (b.n() - main.n()).norm() > 1e-9)
        .collect();
    Ok((main, others))
}

/// The points `(Omega, sigma)` of the lines of figure 5: for each `sigma` in `sigmas` the line
/// over `omegas`, then for each `Omega` in `omegas_const` the line over `sigmas_fine`.
fn figure5_points<'a>(
    sigmas: &'a [f64],
    omegas: &'a [f64],
    omegas_const: &'a [f64],
    sigmas_fine: &'a [f64],
) -> impl Iterator<Item = (f64, f64)> + 'a {
    let by_sigma = sigmas
        .iter()
        .flat_map(move |&s| omegas.iter().map(move |&o| (o, s)));
    let by_omega = omegas_const
        .iter()
        .flat_map(move |&o| sigmas_fine.iter().map(move |&s| (o, s)));
    by_sigma.chain(by_omega)
}

/// Figure 5 data: for each `sigma` in `sigmas` a line over `omegas`, and for each `Omega` in `omegas_const`
/// a line over `sigmas_fine`. The paper draws `xi = 0.4` and `0.7`.
///
/// A point on lines of both families (the same `Omega` and `sigma`, bit for bit: 72 of the 948
/// of [`figure5_paper`]'s grids) is computed once; every point of both families in one parallel
/// pass. The values are those of each point computed on its own.
pub fn figure5(
    xi: f64,
    beta_limit_deg: f64,
    sigmas: &[f64],
    omegas: &[f64],
    omegas_const: &[f64],
    sigmas_fine: &[f64],
) -> Result<Figure5> {
    use rayon::prelude::*;
    use std::collections::HashMap;
    let key = |(o, s): (f64, f64)| (o.to_bits(), s.to_bits());
    let mut index: HashMap<(u64, u64), usize> = HashMap::new();
    let mut unique: Vec<(f64, f64)> = Vec::new();
    for p in figure5_points(sigmas, omegas, omegas_const, sigmas_fine) {
        index.entry(key(p)).or_insert_with(|| {
            unique.push(p);
            unique.len() - 1
        });
    }
    let values = unique
        .par_iter()
        .map(|&(om, sg)| figure5_point(xi, beta_limit_deg, om, sg))
        .collect::<Result<Vec<_>>>()?;
    let line = |constant: f64, pts: &mut dyn Iterator<Item = (f64, f64)>| {
        let mut points = Vec::new();
        let mut other_attracting = Vec::new();
        for p in pts {
            let (m, o) = &values[index[&key(p)]];
            points.push(m.clone());
            other_attracting.extend(o.iter().cloned());
        }
        Figure5Line {
            constant,
            points,
            other_attracting,
        }
    };
    let constant_sigma = sigmas
        .iter()
        .map(|&s| line(s, &mut omegas.iter().map(|&o| (o, s))))
        .collect();
    let constant_omega = omegas_const
        .iter()
        .map(|&o| line(o, &mut sigmas_fine.iter().map(|&s| (o, s))))
        .collect();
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Lines whose points are shared between the two families (and repeated within one) give
    /// the values of every point computed on its own, line by line as before the sharing: the
    /// default branch and the other attracting branches, bit for bit (`PartialEq` on `f64`).
    #[test]
    fn shared_points_give_each_line_its_own_values_bit_for_bit() {
        let (xi, bl) = (0.4, 90.0);
        let sigmas = [0.5, 1.02, 1.5];
        let omegas = [0.4, 0.8, 1.2, 0.8];
        let omegas_const = [0.4, 1.2];
        let sigmas_fine = [0.5, 1.02, 2.0];
        let f = figure5(xi, bl, &sigmas, &omegas, &omegas_const, &sigmas_fine).unwrap();
        let plain = |constant: f64, pts: Vec<(f64, f64)>| {
            let mut line = Figure5Line {
                constant,
                points: Vec::new(),
                other_attracting: Vec::new(),
            };
            for (om, sg) in pts {
                let main = describing_function(xi, om, sg, bl).unwrap();
                line.other_attracting.extend(
                    all_branches(xi, om, sg, bl)
                        .unwrap()
                        .into_iter()
                        .filter(|b| b.value.attracting && (b.n() - main.n()).norm() > 1e-9),
                );
                line.points.push(main);
            }
            line
        };
        let by_sigma: Vec<Figure5Line> = sigmas
            .iter()
            .map(|&s| plain(s, omegas.iter().map(|&o| (o, s)).collect()))
            .collect();
        let by_omega: Vec<Figure5Line> = omegas_const
            .iter()
            .map(|&o| plain(o, sigmas_fine.iter().map(|&s| (o, s)).collect()))
            .collect();
        assert_eq!(f.constant_sigma, by_sigma);
        assert_eq!(f.constant_omega, by_omega);
        // The jump region of figure 5 (a) is met: the sharing carries the other branches too.
        assert!(!f.constant_sigma[1].other_attracting.is_empty());
    }
}
