//! The dual-input describing function by quadrature, written for the tests (independent of the
//! library's quadrature): shared by `shapes.rs` and `biased_balance.rs`.

use std::f64::consts::PI;

/// Mean and fundamental gain of `f(B + A sin theta)` by the midpoint rule on `m` points per
/// period, refined by splitting at every phase in `breaks` where `f` has a kink or jump
/// (Gauss-Legendre on each smooth piece, 30 panels of 16 points): written here, independent of
/// the library's quadrature.
pub fn didf_quadrature(f: &dyn Fn(f64) -> f64, breaks_x: &[f64], b: f64, a: f64) -> (f64, f64) {
    // Phases in (0, 2 pi) where B + A sin(theta) crosses a breakpoint.
    let mut edges = vec![0.0, 2.0 * PI];
    for &x in breaks_x {
        let u = (x - b) / a;
        if u.abs() < 1.0 {
            let s = u.asin();
            for t in [s, PI - s, s + 2.0 * PI] {
                if t > 0.0 && t < 2.0 * PI {
                    edges.push(t);
                }
            }
        }
    }
    edges.sort_by(f64::total_cmp);
    // 16-point Gauss-Legendre nodes and weights on [-1, 1] (tabulated).
    const X: [f64; 8] = [
        0.095_012_509_837_637_44,
        0.281_603_550_779_258_9,
        0.458_016_777_657_227_4,
        0.617_876_244_402_643_7,
        0.755_404_408_355_003,
        0.865_631_202_387_831_8,
        0.944_575_023_073_232_6,
        0.989_400_934_991_649_9,
    ];
    const W: [f64; 8] = [
        0.189_450_610_455_068_5,
        0.182_603_415_044_923_6,
        0.169_156_519_395_002_5,
        0.149_595_988_816_576_7,
        0.124_628_971_255_533_9,
        0.095_158_511_682_492_78,
        0.062_253_523_938_647_89,
        0.027_152_459_411_754_09,
    ];
    let (mut m, mut g) = (0.0, 0.0);
    for piece in edges.windows(2) {
        let panels = 30;
        let h = (piece[1] - piece[0]) / panels as f64;
        for p in 0..panels {
            let mid = piece[0] + (p as f64 + 0.5) * h;
            for (x, w) in X.iter().zip(&W) {
                for t in [mid - 0.5 * h * x, mid + 0.5 * h * x] {
                    let y = f(b + a * t.sin());
                    m += 0.5 * h * w * y;
                    g += 0.5 * h * w * y * t.sin();
                }
            }
        }
    }
    (m / (2.0 * PI), g / (PI * a))
}
