//! The engine's side of [`Model`]: the loop as an [`EngineSystem`] of [`crate::hybrid`], whose
//! driver integrates it unchanged, and the fast `sin(beta)` of its coupling.

use super::{ElementMode, Model};
use crate::hybrid::{EngineSystem, Mode};
use crate::nonlinearity::{Coupling, Element};

impl<const N: usize> EngineSystem<N> for Model<N> {
    const BETA: usize = N - 2;
    const BETA_DOT: usize = N - 1;
    fn wn(&self) -> f64 {
        match self.element {
            Element::Engine { wn, .. } => wn,
            _ => 1.0,
        }
    }
    fn xi(&self) -> f64 {
        match self.element {
            Element::Engine { xi, .. } => xi,
            _ => 0.0,
        }
    }
    fn beta_limit(&self) -> f64 {
        self.beta_limit
    }
    #[inline]
    fn beta_command(&self, _t: f64, y: &[f64; N]) -> f64 {
        self.e(y)
    }
    #[inline]
    fn other_rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self.other_rhs_and_command(t, y, dy);
    }
    // Inlined into every stage of the integrator (no call per stage); the bulky paths (sparse
    // rows, other elements) stay out of line.
    #[inline(always)]
    fn other_rhs_and_command(&self, _t: f64, y: &[f64; N], dy: &mut [f64; N]) -> f64 {
        // The engine's output needs beta only (not e): `output` without computing `e = -C x`,
        // which comes out of the pass over the columns of `A` (row `N - 1`).
        let beta = y[N - 2];
        let u = match self.coupling {
            Some(Coupling::Sine) => sin_engine(beta),
            Some(Coupling::Identity) => beta,
            None => self.output_out_of_line(ElementMode::Engine(Mode::Free), y),
        };
        self.linear_rhs_only(y, u, dy)
    }
    #[inline]
    fn norm_len(&self) -> usize {
        self.norm_len
    }
}

/// `sin x` for the engine's coupling `u = sin(beta)`, evaluated on every right-hand side.
///
/// On `|x| <= pi/4` (the engine between stops of up to 45 degrees, where it spends its time) it
/// is the odd minimax polynomial of fdlibm's `__kernel_sin` (error below one unit in the last
/// place; about a third of the cost of a general `sin`, which must first reduce its argument);
/// elsewhere it is [`f64::sin`]. The test `sin_engine_is_within_one_ulp_of_libm` holds it to
/// within one unit in the last place of [`f64::sin`] on a dense grid of `[-pi/4, pi/4]`.
///
/// # References
///
/// Sun Microsystems, fdlibm 5.3, `k_sin.c` (the coefficients `S1`..`S6`).
#[inline]
#[allow(clippy::excessive_precision)] // the coefficients keep the digits they were published with
pub(super) fn sin_engine(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let a = x.abs();
    if a < 7.450_580_596_923_828e-9 {
        // |x| < 2^-27: sin x = x to rounding (and the sign of a zero is kept).
        x
    } else if a <= std::f64::consts::FRAC_PI_4 {
        let z = x * x;
        let v = z * x;
        let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
        x + v * (S1 + z * r)
    } else {
        x.sin()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// place on 2 000 001 points of `[-pi/4, pi/4]` (and the tiny and boundary arguments), and the
    /// library's value outside.
    #[test]
    fn sin_engine_is_within_one_ulp_of_libm() {
        let q = std::f64::consts::FRAC_PI_4;
        let ulps = |a: f64, b: f64| (a.to_bits() as i64 - b.to_bits() as i64).abs();
        let mut worst = 0;
        let m = 1_000_000;
        for k in -m..=m {
            let x = q * k as f64 / m as f64;
            let d = ulps(sin_engine(x), x.sin());
            worst = worst.max(d);
        }
        for x in [
            1e-300,
            -1e-300,
            1e-8,
            0.0,
            -0.0,
            q,
            -q,
            f64::from_bits(q.to_bits() - 1),
        ] {
            assert!(ulps(sin_engine(x), x.sin()) <= 1, "x = {x:e}");
        }
        assert!(worst <= 1, "worst {worst} ulps");
        for x in [f64::from_bits(q.to_bits() + 1), 1.0, -1.5, 3.0, 100.0] {
            assert_eq!(sin_engine(x).to_bits(), x.sin().to_bits());
        }
    }
}
