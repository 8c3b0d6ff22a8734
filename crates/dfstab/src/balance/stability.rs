//! Limit-cycle stability: the sign of the harmonic-balance Jacobian, the paper's tangent rule as
//! drawn, the filter-hypothesis ratio, and the independent growth-rate check (see
//! [`crate::balance`], "Stability").

use super::*;

pub(super) fn classify(det: f64, scale: f64) -> Stability {
    if det.abs() <= 1e-7 * scale {
        Stability::Indeterminate
    } else if det > 0.0 {
        Stability::Stable
    } else {
        Stability::Unstable
    }
}

/// Builds a [`LimitCycle`] at a converged root: stability, paper rule, harmonics.
pub(super) fn finish<N: Nonlinearity + ?Sized>(
    tr: &Tracker<'_, N>,
    lp: &LinearPart,
    sigma: f64,
    w: f64,
) -> Result<Option<LimitCycle>> {
    let Some(d) = tr.df(sigma, w)? else {
        return Ok(None);
    };
    let g = lp.g(w);
    let Some((qs, qw)) = q_derivs(tr, lp, sigma, w, 1e-5)? else {
        return Ok(None);
    };
    // derivatives in (sigma, w): divide by sigma, w
    let (qs, qw) = (qs / sigma, qw / w);
    let det = qs.re * qw.im - qs.im * qw.re;
    let stability = classify(det, qs.norm() * qw.norm());
    // Paper's rule: V1 = d(ln G)/dw, V2 = d ln(-1/N)/d sigma = -d ln N/d sigma = -qs; in (ln|.|, arg)
    // coordinates (conformal to the complex plane) stable iff V2 points to the left of V1.
    let h = 1e-6 * w;
    let v1 = (lp.g(w + h) / lp.g(w - h)).ln() / (2.0 * h);
    let v2 = -qs;
    let cross = v1.re * v2.im - v1.im * v2.re;
    let paper_rule = classify(cross, v1.norm() * v2.norm());
    let k_max = 9;
    let harmonic_ratio = tr.nl.harmonics(sigma, w, &d.branch, k_max)?.and_then(|h| {
        let f = h.first().copied()? * g.norm();
        if f <= 0.0 || f.is_nan() {
            return None;
        }
        let hi = h
            .iter()
            .enumerate()
            .skip(1)
            .map(|(k, a)| a * lp.g((k + 1) as f64 * w).norm())
            .fold(0.0, f64::max);
        Some(hi / f)
    });
    Ok(Some(LimitCycle {
        sigma,
        w,
        beta0_deg: (sigma * tr.nl.beta_limit_rad()).to_degrees(),
        stability,
        paper_rule,
        branch: d.branch,
        df_attracting: d.attracting,
        residual: (Complex64::new(1.0, 0.0) + d.n * g).norm(),
        jacobian_det: det,
        harmonic_ratio,
        bias: 0.0,
    }))
}

/// Independent stability check: growth rate `eps` of the oscillation at amplitude
/// `lc.sigma + d_sigma`, from the perturbed balance `1 + N~(sigma, w, eps) G(jw + eps) = 0` solved
/// for `(w, eps)` by Newton, with `N~ = N(sigma, w) - j eps dN/dw(sigma, w)` (first-order analytic
/// continuation of `N` off the imaginary axis). A stable limit cycle has `eps < 0` for `d_sigma > 0`
/// and `eps > 0` for `d_sigma < 0`.
pub fn growth_rate<N: Nonlinearity + ?Sized>(
    nl: &N,
    lp: &LinearPart,
    lc: &LimitCycle,
    d_sigma: f64,
) -> Result<f64> {
    let sigma = lc.sigma + d_sigma;
    let tr = Tracker {
        nl,
        label: lc.branch,
        n_ref: Complex64::default(),
    };
    let n_at = |w: f64| -> Result<Complex64> {
        tr.df(sigma, w)?.map(|d| d.n).ok_or(Error::Numerical {
            what: "growth rate",
            detail: format!("no describing-function branch at sigma = {sigma}, w = {w}"),
        })
    };
    let h_of = |w: f64, eps: f64| -> Result<Complex64> {
        let dw = 1e-6 * w;
        let nw = (n_at(w + dw)? - n_at(w - dw)?) / (2.0 * dw);
        let n = n_at(w)? - Complex64::i() * eps * nw;
        Ok(Complex64::new(1.0, 0.0) + n * lp.g_c(Complex64::new(eps, w)))
    };
    let (mut w, mut eps) = (lc.w, 0.0);
    for _ in 0..50 {
        let h0 = h_of(w, eps)?;
        if h0.norm() < 1e-12 {
            return Ok(eps);
        }
        let d = 1e-7 * lc.w;
        let hw = (h_of(w + d, eps)? - h_of(w - d, eps)?) / (2.0 * d);
        let he = (h_of(w, eps + d)? - h_of(w, eps - d)?) / (2.0 * d);
        let det = hw.re * he.im - hw.im * he.re;
        if det == 0.0 || !det.is_finite() {
            break;
        }
        w -= (h0.re * he.im - h0.im * he.re) / det;
        eps -= (hw.re * h0.im - hw.im * h0.re) / det;
    }
    if h_of(w, eps)?.norm() < 1e-9 {
        Ok(eps)
    } else {
        Err(Error::NoConvergence {
            solver: "growth rate (perturbed harmonic balance)",
            detail: format!("no root near w = {}, sigma = {sigma}", lc.w),
        })
    }
}
