//! The matrix exponential (scaling and squaring with Padé approximants, Higham 2005) and the
//! sixth-order Magnus step of the variational equation in the smooth nonlinear modes.

use super::mat::Mat;

/// The coefficients `b_0..b_m` of the diagonal Padé approximants `r_m = q_m(-A)^-1 q_m(A)` of
/// `exp` used by [`expm`] (Higham 2005, eq. (2.2) and table 2.3).
pub(super) const PADE3: [f64; 4] = [120.0, 60.0, 12.0, 1.0];
pub(super) const PADE5: [f64; 6] = [30240.0, 15120.0, 3360.0, 420.0, 30.0, 1.0];
pub(super) const PADE7: [f64; 8] = [
    17_297_280.0,
    8_648_640.0,
    1_995_840.0,
    277_200.0,
    25_200.0,
    1_512.0,
    56.0,
    1.0,
];
pub(super) const PADE9: [f64; 10] = [
    17_643_225_600.0,
    8_821_612_800.0,
    2_075_673_600.0,
    302_702_400.0,
    30_270_240.0,
    2_162_160.0,
    110_880.0,
    3_960.0,
    90.0,
    1.0,
];
pub(super) const PADE13: [f64; 14] = [
    64_764_752_532_480_000.0,
    32_382_376_266_240_000.0,
    7_771_770_303_897_600.0,
    1_187_353_796_428_800.0,
    129_060_195_264_000.0,
    10_559_470_521_600.0,
    670_442_572_800.0,
    33_522_128_640.0,
    1_323_241_920.0,
    40_840_800.0,
    960_960.0,
    16_380.0,
    182.0,
    1.0,
];

/// The largest 1-norms for which the Padé approximants of degree 3, 5, 7, 9 and 13 give `exp` to
/// unit roundoff in backward error (Higham 2005, table 2.3, `theta_m`).
pub(super) const THETA: [f64; 5] = [
    1.495_585_217_958_292e-2,
    2.539_398_330_063_23e-1,
    9.504_178_996_162_932e-1,
    2.097_847_961_257_068,
    5.371_920_351_148_152,
];

/// The commutator `[a, b] = a b - b a`.
pub(super) fn commutator<const N: usize>(a: &Mat<N>, b: &Mat<N>) -> Mat<N> {
    let mut c = a.mul(b);
    c.axpy(-1.0, &b.mul(a));
    c
}

/// The exponent `Omega` of one sixth-order Magnus step of length `h` for `Phi' = J(t) Phi`, with
/// `j(c)` the Jacobian at `t0 + c h`: three-point Gauss–Legendre nodes
/// `c = 1/2 - sqrt(15)/10, 1/2, 1/2 + sqrt(15)/10` and the scheme of Blanes, Casas & Ros (2000),
/// in the form of Blanes, Casas, Oteo & Ros (2009, eq. 253): with `A_i = h J(c_i)`,
///
/// ```text
/// a1 = A2,  a2 = sqrt(15)/3 (A3 - A1),  a3 = 10/3 (A3 - 2 A2 + A1),
/// C1 = [a1, a2],  C2 = -1/60 [a1, 2 a3 + C1],
/// Omega = a1 + a3/12 + 1/240 [-20 a1 - a3 + C1, a2 + C2].
/// ```
///
/// Its local error is `O(h^7)`; the fourth-order step it replaced (two nodes, one commutator)
/// needed two and a half times the steps for the same accuracy of the multipliers (see
/// [`MAGNUS_STEP`]). For the engine the differences `A3 - A1` and `A3 - 2 A2 + A1` have one
/// non-zero column (only `cos(beta)` varies), so `C1` costs little.
pub(super) fn magnus6<const N: usize>(h: f64, j: impl Fn(f64) -> Mat<N>) -> Mat<N> {
    let r = 15f64.sqrt() / 10.0;
    let (j1, j2, j3) = (j(0.5 - r), j(0.5), j(0.5 + r));
    let a1 = j2.scaled(h);
    let mut a2 = j3;
    a2.axpy(-1.0, &j1);
    let a2 = a2.scaled(h * 15f64.sqrt() / 3.0);
    let mut a3 = j3;
    a3.axpy(-2.0, &j2);
    a3.axpy(1.0, &j1);
    let a3 = a3.scaled(h * 10.0 / 3.0);
    let c1 = commutator(&a1, &a2);
    let mut inner = a3.scaled(2.0);
    inner.axpy(1.0, &c1);
    let c2 = commutator(&a1, &inner).scaled(-1.0 / 60.0);
    let mut left = a1.scaled(-20.0);
    left.axpy(-1.0, &a3);
    left.axpy(1.0, &c1);
    let mut right = a2;
    right.axpy(1.0, &c2);
    let mut omega = a1;
    omega.axpy(1.0 / 12.0, &a3);
    omega.axpy(1.0 / 240.0, &commutator(&left, &right));
    omega
}

/// The matrix exponential by scaling and squaring with a diagonal Padé approximant of degree 3,
/// 5, 7, 9 or 13 chosen by the 1-norm (Higham 2005, algorithm 2.3, as in MATLAB's and SciPy's
/// `expm`): backward error at unit roundoff. A Magnus step needs degree 5 or 7 (three or four
/// matrix products and one solve), where the Taylor polynomial of degree 16 it replaces
/// (`expm_taylor` in the tests, kept as the oracle) took sixteen products and a few squarings.
///
/// # References
///
/// N. J. Higham, The scaling and squaring method for the matrix exponential revisited, SIAM J.
/// Matrix Anal. Appl. 26 (2005) 1179-1193.
pub(crate) fn expm<const N: usize>(a: &Mat<N>) -> Mat<N> {
    let norm = a.norm1();
    let k = a.k;
    // q_m(+-A) = V +- U with U the odd and V the even part; r_m = (V - U)^-1 (V + U).
    let pade = |u: Mat<N>, v: Mat<N>| -> Mat<N> {
        let mut num = v;
        num.axpy(1.0, &u);
        let mut den = v;
        den.axpy(-1.0, &u);
        // The denominator is regular for these norms (its eigenvalues are near b_0 > 0); a
        // non-finite input gives a non-finite result, which the callers' checks catch.
        den.solve(&num).unwrap_or_else(|| {
            let mut m = Mat::zeros(k);
            for c in m.col.iter_mut().take(k) {
                c[..k].fill(f64::NAN);
            }
            m
        })
    };
    // Degrees 3 to 9: U = A sum b_{2i+1} A^{2i}, V = sum b_{2i} A^{2i}.
    let low = |b: &[f64], a: &Mat<N>| -> Mat<N> {
        let a2 = a.mul(a);
        let mut pw = a2;
        let (mut u, mut v) = (Mat::zeros(k), Mat::zeros(k));
        u.add_identity(b[1]);
        v.add_identity(b[0]);
        for i in 1..b.len() / 2 {
            pw = if i == 1 { a2 } else { pw.mul(&a2) };
            u.axpy(b[2 * i + 1], &pw);
            v.axpy(b[2 * i], &pw);
        }
        pade(a.mul(&u), v)
    };
    for (&theta, b) in THETA.iter().zip([&PADE3[..], &PADE5, &PADE7, &PADE9]) {
        if norm <= theta {
            return low(b, a);
        }
    }
    let s = if norm > THETA[4] {
        (norm / THETA[4]).log2().ceil().max(0.0) as i32
    } else {
        0
    };
    let a = a.scaled(2f64.powi(-s));
    let b = &PADE13;
    let a2 = a.mul(&a);
    let a4 = a2.mul(&a2);
    let a6 = a4.mul(&a2);
    // Higham's evaluation of the degree-13 parts, odd (j = 1; U is A times it) and even (j = 0):
    // A6 (b[12+j] A6 + b[10+j] A4 + b[8+j] A2) + b[6+j] A6 + b[4+j] A4 + b[2+j] A2 + b[j] I.
    let part = |j: usize| -> Mat<N> {
        let mut inner = a6.scaled(b[12 + j]);
        inner.axpy(b[10 + j], &a4);
        inner.axpy(b[8 + j], &a2);
        let mut p = a6.mul(&inner);
        p.axpy(b[6 + j], &a6);
        p.axpy(b[4 + j], &a4);
        p.axpy(b[2 + j], &a2);
        p.add_identity(b[j]);
        p
    };
    let u = a.mul(&part(1));
    let mut r = pade(u, part(0));
    for _ in 0..s {
        r = r.mul(&r);
    }
    r
}
