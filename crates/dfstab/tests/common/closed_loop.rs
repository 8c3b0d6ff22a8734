//! Test oracle: the state matrix of a vehicle loop closed through the linear engine, for checks of
//! stability independent of the polynomial route.

use dfstab::plant::VehicleLoop;
use nalgebra::DMatrix;

/// The state matrix of `l` closed through the linear engine
/// `beta'' = wn^2 (beta_c - beta) - 2 xi wn beta'`, `gamma = beta`, `beta_c = -C x`: states
/// `[x; beta; beta']`.
pub fn closed_loop_matrix(l: &VehicleLoop, a0: f64, a1: f64, xi: f64, wn: f64) -> DMatrix<f64> {
    let ss = l.state_space(a0, a1).unwrap();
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
