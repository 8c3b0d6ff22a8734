//! The Fourier integrals of the engine's output over a steady state: `J_1` for the linear mode,
//! exact rests, Gauss-Legendre on the free flights (the *Quadrature* section of
//! [the module tour](super)), the fundamental and the harmonic content.

use super::*;

/// `J_1(c)` by its power series (accurate to round-off for `|c| <= 4`).
pub fn bessel_j1(c: f64) -> f64 {
    let h = 0.5 * c;
    let h2 = h * h;
    let mut term = h;
    let mut sum = term;
    for m in 1..30 {
        term *= -h2 / (m as f64 * (m as f64 + 1.0));
        sum += term;
        if term.abs() < 1e-18 * sum.abs() {
            break;
        }
    }
    sum
}

/// The `n`-point Gauss–Legendre rule ([`crate::quadrature`]) as `(node, weight)` pairs, largest
/// node first (the symmetric node factors of [`integrate_pieces`] take the first half); the
/// default 12-point rule is built once.
pub(super) fn nodes(n: usize) -> std::borrow::Cow<'static, [(f64, f64)]> {
    static DEFAULT: OnceLock<Vec<(f64, f64)>> = OnceLock::new();
    let rule = |n: usize| -> Vec<(f64, f64)> {
        // Newton converges for every n the callers pass (2..=64, `crate::quadrature`'s tests).
        let (x, w) = crate::quadrature::gauss_legendre(n.max(1))
            .expect("the Gauss-Legendre rule converges for n <= 64");
        x.into_iter().zip(w).rev().collect()
    };
    if n == 12 {
        std::borrow::Cow::Borrowed(DEFAULT.get_or_init(|| rule(12)).as_slice())
    } else {
        std::borrow::Cow::Owned(rule(n))
    }
}

/// Visits `(theta, weight, gamma)` at quadrature nodes of every free piece in `pieces`, and rests as
/// `(start, end, gamma)`, with `gamma = coupling(beta)` (`sin` for the paper's engine, the identity
/// for the fundamental of `beta` itself).
pub(super) fn integrate_pieces(
    st: &SteadyState,
    pieces: &[Piece],
    beta_l: f64,
    q: Quadrature,
    coupling: impl Fn(f64) -> f64,
    mut node: impl FnMut(f64, f64, f64, f64),
    mut rest: impl FnMut(f64, f64, f64),
) {
    let p = &st.params;
    let c = beta_l * p.sigma;
    let xi = p.xi;
    let om = p.omega_ratio;
    let a = xi / om;
    let wd = (1.0 - xi * xi).sqrt() / om;
    let amp = p.linear_amplitude();
    let (sp2, cp2) = p.linear_phase().sin_cos();
    let lim = p.limit();
    let gl = nodes(q.nodes.clamp(2, 64));
    let hmax = q.max_subinterval.min(0.25 * TAU / wd);
    for piece in pieces {
        match *piece {
            Piece::Rest {
                tau_start,
                tau_end,
                stop,
            } => rest(
                tau_start * TAU,
                tau_end * TAU,
                coupling(stop.sign() * beta_l),
            ),
            Piece::Free {
                tau_start,
                tau_end,
                from,
            } => {
                let t0 = tau_start * TAU;
                let t1 = tau_end * TAU;
                let (s0, c0) = t0.sin_cos();
                let p0 = amp * (s0 * cp2 - c0 * sp2);
                let dp0 = amp * (c0 * cp2 + s0 * sp2);
                let c1 = from.sign() * lim - p0;
                let c2 = (a * c1 - dp0) / wd;
                let m = ((t1 - t0) / hmax).ceil().max(1.0) as usize;
                let h = (t1 - t0) / m as f64;
                let hh = 0.5 * h;
                // Every subinterval has the same offsets `hh x_k` of its nodes from its midpoint, so
                // the node factors of `sin t`, `sin(w_d s)` and `e^{-a s}` are formed once per piece
                // and combined with the midpoint's by the addition theorems (a few ulps, far below
                // the 1e-10 quadrature budget): per node one `sin` (of `gamma`) is left instead of
                // two `sin_cos`, an `exp` and a `sin`.
                // The rule is symmetric (`x_{n-1-k} = -x_k` to round-off), so half the factors
                // give the other half: sin odd, cos even, exp inverted.
                let n = gl.len();
                let mut off = [(0.0, 0.0, 0.0, 0.0, 0.0); 64];
                for k in 0..n.div_ceil(2) {
                    let y = hh * gl[k].0;
                    let (sx, cx) = y.sin_cos();
                    let (swx, cwx) = (wd * y).sin_cos();
                    let ex = (-a * y).exp();
                    off[k] = (sx, cx, swx, cwx, ex);
                    off[n - 1 - k] = (-sx, cx, -swx, cwx, 1.0 / ex);
                }
                for j in 0..m {
                    let mid = t0 + (j as f64 + 0.5) * h;
                    let (sm, cm) = mid.sin_cos();
                    let (swm, cwm) = (wd * (mid - t0)).sin_cos();
                    let em = (-a * (mid - t0)).exp();
                    for (&(_, w), &(sx, cx, swx, cwx, ex)) in gl.iter().zip(off.iter()) {
                        let st_ = sm * cx + cm * sx;
                        let ct = cm * cx - sm * sx;
                        let sw = swm * cwx + cwm * swx;
                        let cw = cwm * cwx - swm * swx;
                        let delta = amp * (st_ * cp2 - ct * sp2) + em * ex * (c1 * cw + c2 * sw);
                        node(st_, ct, hh * w, coupling(c * delta));
                    }
                }
            }
            Piece::Linear { .. } => {}
        }
    }
}

/// Pieces to integrate and the factor: half a period doubled for symmetric impacting orbits.
pub(super) fn pieces_for(st: &SteadyState) -> (&[Piece], f64) {
    let n = st.pieces.len();
    if st.symmetric && n >= 2 && n % 2 == 0 && st.mode != SteadyKind::Linear {
        (&st.pieces[..n / 2], 2.0)
    } else {
        (&st.pieces[..], 1.0)
    }
}

/// `a_1 + j b_1` of `gamma = sin(beta_l sigma delta)` (so `N = (a_1 + j b_1)/(sigma beta_l)`),
/// `beta_l` in radians.
pub fn fundamental(st: &SteadyState, beta_l_rad: f64, q: Quadrature) -> Complex64 {
    let p = &st.params;
    if st.mode == SteadyKind::Linear {
        let c = beta_l_rad * p.sigma * p.linear_amplitude();
        return Complex64::from_polar(2.0 * bessel_j1(c), -p.linear_phase());
    }
    fundamental_of_pieces(st, beta_l_rad, q, f64::sin)
}

/// `a_1 + j b_1` of `beta = beta_l sigma delta` itself: the engine's describing function with the
/// identity coupling ([`crate::nonlinearity::Coupling::Identity`]) is this over `beta0 =
/// sigma beta_l`, which depends on `sigma` and `Omega` only (`beta` is homogeneous in the stop
/// angle). On the linear branch it is `beta0 A e^{-j phi}` with `A e^{-j phi}` the engine's
/// response (eq. (A9)): `N` is then the engine's transfer function, exactly.
pub fn fundamental_of_beta(st: &SteadyState, beta_l_rad: f64, q: Quadrature) -> Complex64 {
    let p = &st.params;
    if st.mode == SteadyKind::Linear {
        let c = beta_l_rad * p.sigma * p.linear_amplitude();
        return Complex64::from_polar(c, -p.linear_phase());
    }
    fundamental_of_pieces(st, beta_l_rad, q, |b| b)
}

pub(super) fn fundamental_of_pieces(
    st: &SteadyState,
    beta_l_rad: f64,
    q: Quadrature,
    coupling: impl Fn(f64) -> f64,
) -> Complex64 {
    let (pieces, factor) = pieces_for(st);
    let (mut sa, mut sb) = (0.0, 0.0);
    let (mut ra, mut rb) = (0.0, 0.0);
    integrate_pieces(
        st,
        pieces,
        beta_l_rad,
        q,
        coupling,
        |s, c, w, g| {
            sa += w * g * s;
            sb += w * g * c;
        },
        |t0, t1, g| {
            ra += g * (t0.cos() - t1.cos());
            rb += g * (t1.sin() - t0.sin());
        },
    );
    Complex64::new(sa + ra, sb + rb) * (factor / PI)
}

/// Harmonic content of `gamma` up to `k_max` (>= 2) for a steady state: mean, `gamma_k`, the largest
/// higher harmonic and the largest even one (eq. (8); even ones vanish only on symmetric orbits).
pub fn harmonics(st: &SteadyState, beta_limit_deg: f64, k_max: usize) -> Result<HarmonicContent> {
    harmonics_with(st, beta_limit_deg, k_max, f64::sin)
}

/// [`harmonics`] of `beta` itself (the identity coupling): `gamma_k` are then the harmonic
/// amplitudes of the engine angle, rad.
pub(crate) fn harmonics_of_beta(
    st: &SteadyState,
    beta_limit_deg: f64,
    k_max: usize,
) -> Result<HarmonicContent> {
    harmonics_with(st, beta_limit_deg, k_max, |b| b)
}

pub(super) fn harmonics_with(
    st: &SteadyState,
    beta_limit_deg: f64,
    k_max: usize,
    coupling: impl Fn(f64) -> f64 + Copy,
) -> Result<HarmonicContent> {
    let bl = validate_beta_limit(beta_limit_deg)?.to_radians();
    validate_beta0(st.params.sigma, bl)?;
    let k_max = k_max.max(2);
    let mut a = vec![0.0; k_max + 1];
    let mut b = vec![0.0; k_max + 1];
    if st.mode == SteadyKind::Linear {
        // the linear waveform is not a flight from a stop: integrate it directly
        let p = &st.params;
        let (amp, phi2) = (p.linear_amplitude(), p.linear_phase());
        let gl = nodes(32);
        let m = 16;
        let h = TAU / m as f64;
        for j in 0..m {
            let mid = (j as f64 + 0.5) * h;
            for &(x, w) in gl.iter() {
                let t = mid + 0.5 * h * x;
                let g = coupling(bl * p.sigma * amp * (t - phi2).sin());
                let (s, c) = t.sin_cos();
                accumulate(&mut a, &mut b, s, c, 0.5 * h * w * g);
            }
        }
    } else {
        let mut rests = Vec::new();
        integrate_pieces(
            st,
            &st.pieces,
            bl,
            Quadrature::default(),
            coupling,
            |s, c, w, g| accumulate(&mut a, &mut b, s, c, w * g),
            |t0, t1, g| rests.push((t0, t1, g)),
        );
        for (t0, t1, g) in rests {
            a[0] += g * (t1 - t0);
            for k in 1..=k_max {
                let kf = k as f64;
                a[k] += g * ((kf * t0).cos() - (kf * t1).cos()) / kf;
                b[k] += g * ((kf * t1).sin() - (kf * t0).sin()) / kf;
            }
        }
    }
    let mean = a[0] / TAU;
    let amplitudes: Vec<f64> = (1..=k_max).map(|k| a[k].hypot(b[k]) / PI).collect();
    let largest = |even: bool| {
        (2..=k_max)
            .filter(|k| !even || k % 2 == 0)
            .map(|k| (k, amplitudes[k - 1]))
            .fold((0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc })
    };
    Ok(HarmonicContent {
        mean,
        largest_higher: largest(false),
        largest_even: largest(true),
        amplitudes,
    })
}

pub(super) fn accumulate(a: &mut [f64], b: &mut [f64], s1: f64, c1: f64, wg: f64) {
    // a[0] holds the integral of gamma; a[k], b[k] those of gamma sin k t, gamma cos k t
    a[0] += wg;
    let (mut s, mut c) = (s1, c1);
    for k in 1..a.len() {
        a[k] += wg * s;
        b[k] += wg * c;
        let s_next = s * c1 + c * s1;
        c = c * c1 - s * s1;
        s = s_next;
    }
}
