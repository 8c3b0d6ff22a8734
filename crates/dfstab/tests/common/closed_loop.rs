//! Test oracle: the state matrix of a loop closed through the linear engine, for checks of
//! stability and of time responses independent of the polynomial route and of the simulator.

use dfstab::lti::StateSpace;
use nalgebra::DMatrix;

/// The state matrix of the plant `ss` (`x' = A x + B gamma`, output `C x`) closed through the
/// linear engine `beta'' = wn^2 (beta_c - beta) - 2 xi wn beta'`, `gamma = beta`,
/// `beta_c = -C x`: states `[x; beta; beta']`.
pub fn closed_loop_matrix(ss: &StateSpace, xi: f64, wn: f64) -> DMatrix<f64> {
    let n = ss.a.nrows();
    let mut a = DMatrix::zeros(n + 2, n + 2);
    a.view_mut((0, 0), (n, n)).copy_from(&ss.a);
    for i in 0..n {
        a[(i, n)] = ss.b[i];
        a[(n + 1, i)] = -wn * wn * ss.c[i];
    }
    a[(n, n + 1)] = 1.0;
    a[(n + 1, n)] = -wn * wn;
    a[(n + 1, n + 1)] = -2.0 * xi * wn;
    a
}
