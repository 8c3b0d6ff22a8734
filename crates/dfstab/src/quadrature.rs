//! The Gauss–Legendre rule: the one generator of nodes and weights for every quadrature in the
//! library (the engine's describing function, the static elements' oracle, the rate limiter's and
//! the quasi-static describing functions).
//!
//! The `n` nodes are the roots of the Legendre polynomial `P_n`, found by Newton's method from
//! Tricomi's first guess `cos(pi (i + 3/4) / (n + 1/2))` on the three-term recurrence; the weights
//! are `2 / ((1 - x^2) P_n'(x)^2)` with `P_n'` of the last Newton iterate (the one whose step was
//! below `1e-16`). Every root is found on its own; the rule is symmetric to round-off (`x_{n-1-i}`
//! and `-x_i` within `6e-17`, the weights within `2e-15` relative, for `n <= 64`), and exact to
//! round-off (the weights sum to 2 within `3e-15`).
//!
//! # References
//!
//! G. H. Golub and J. H. Welsch, "Calculation of Gauss quadrature rules", Math. Comp. 23 (1969);
//! M. Abramowitz and I. A. Stegun, *Handbook of Mathematical Functions* (1964), 22.7.10 and 25.4.29.

use std::f64::consts::PI;

use crate::error::{Error, Result};

/// Nodes (ascending) and weights of the `n`-point Gauss–Legendre rule on `[-1, 1]`, exact for
/// polynomials of degree `2 n - 1`.
///
/// # Errors
///
/// [`Error::InvalidParameter`] naming `points` if `n == 0`; [`Error::NoConvergence`] if Newton's
/// method fails (not seen for `n <= 64`, the tests).
///
/// ```
/// let (x, w) = dfstab::quadrature::gauss_legendre(5).unwrap();
/// // Exact for x^8: the integral over [-1, 1] is 2/9.
/// let i: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(8)).sum();
/// assert!((i - 2.0 / 9.0).abs() < 1e-15);
/// ```
pub fn gauss_legendre(n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    if n == 0 {
        return Err(Error::invalid("points", 0.0, "must be at least 1"));
    }
    let nf = n as f64;
    let (mut nodes, mut weights) = (Vec::with_capacity(n), Vec::with_capacity(n));
    // Largest root first; reversed at the end.
    for i in 0..n {
        // Tricomi's first guess for the i-th largest root.
        let mut x = (PI * (i as f64 + 0.75) / (nf + 0.5)).cos();
        let mut dp = 1.0;
        let mut converged = false;
        for _ in 0..100 {
            let (pn, pnm1) = legendre_pair(n, x);
            // P_n' = n (x P_n - P_(n-1)) / (x^2 - 1)
            dp = nf * (x * pn - pnm1) / (x * x - 1.0);
            let dx = pn / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(Error::NoConvergence {
                solver: "Gauss-Legendre nodes (Newton)",
                detail: format!("root {i} of P_{n}"),
            });
        }
        nodes.push(x);
        weights.push(2.0 / ((1.0 - x * x) * dp * dp));
    }
    nodes.reverse();
    weights.reverse();
    Ok((nodes, weights))
}

/// `(P_n(x), P_(n-1)(x))` by the recurrence `k P_k = (2k-1) x P_(k-1) - (k-1) P_(k-2)`.
fn legendre_pair(n: usize, x: f64) -> (f64, f64) {
    if n == 1 {
        return (x, 1.0);
    }
    let (mut p0, mut p1) = (1.0, x);
    for k in 2..=n {
        let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
        p0 = p1;
        p1 = p2;
    }
    (p1, p0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact to degree `2 n - 1` for every `n` the library uses (1 to 64), and not to `2 n` (where
    /// the error, `2^(2n+1) (n!)^4 / ((2n+1) ((2n)!)^2)`, is still visible: `n <= 8`).
    #[test]
    fn the_rule_is_exact_to_degree_2n_minus_1_and_no_further() {
        for n in 1..=64 {
            let (x, w) = gauss_legendre(n).unwrap();
            let moment = |k: i32| -> f64 { x.iter().zip(&w).map(|(x, w)| w * x.powi(k)).sum() };
            for k in 0..2 * n as i32 {
                let want = if k % 2 == 0 {
                    2.0 / (k + 1) as f64
                } else {
                    0.0
                };
                assert!((moment(k) - want).abs() < 1e-14, "n {n} degree {k}");
            }
            let k = 2 * n as i32;
            if n <= 8 {
                assert!(
                    (moment(k) - 2.0 / (k + 1) as f64).abs() > 1e-6,
                    "n {n} degree {k}"
                );
            }
            assert!(x.windows(2).all(|p| p[0] < p[1]), "ascending");
            assert!(
                (0..n).all(|i| (x[i] + x[n - 1 - i]).abs() < 1e-16),
                "n {n} nodes"
            );
            assert!(
                (0..n).all(|i| (w[i] / w[n - 1 - i] - 1.0).abs() < 2e-15),
                "n {n} weights"
            );
        }
        assert!(gauss_legendre(0).is_err());
    }
}
