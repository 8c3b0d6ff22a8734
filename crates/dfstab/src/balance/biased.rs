//! Harmonic balance with a bias: limit cycles `e = B + A sin(w t)` of a loop with a memoryless
//! static element, by the dual-input describing function ([`crate::statics::shapes::DualInput`]).
//!
//! # The equations
//!
//! The loop is `e = -L(s) u`, `u = f(e)`, `L = num/den` (with its gain). With `u ~ F0(B, A) +
//! N_A(B, A) A sin(w t)`, the fundamental and the mean balance separately:
//!
//! ```text
//! fundamental:  1 + N_A(B, A) L(jw) = 0
//! mean:         den(0) B + num(0) F0(B, A) = 0
//! ```
//!
//! The mean equation is `B = -L(0) F0` for a finite `L(0)` and `F0(B, A) = 0` (the element's mean
//! output vanishes) when `L` has an integrator (`den(0) = 0`). For a memoryless element `N_A` is
//! real, so the fundamental equation splits: `Im L(jw) = 0` fixes the frequencies (the phase
//! crossings of `L`, found on a log grid and refined by bisection), and at each of them the two real
//! equations `N_A(B, A) = -1/Re L(jw)` and the mean equation fix `(B, A)`.
//!
//! # Every solution
//!
//! For each amplitude of a log grid ([`SearchBox`]'s `sigma` range, `n_sigma` points, as the
//! element's input amplitude) the mean equation is solved for every `B` on a grid of
//! `BIAS_POINTS` points over `|B| <= 2 A + 2 s` (`s` the element's largest breakpoint), by
//! bisection of its sign changes; these curves `B_j(A)` are followed, and where
//! `N_A(B_j(A), A) + 1/Re L` changes sign between neighbouring amplitudes Newton's method on both
//! equations (finite-difference Jacobian) converges to the cycle, to a residual below `1e-12`.
//! Solutions are deduplicated; a cycle with `|B| > 1e-9 (1 + A)` is **biased**. Symmetric
//! solutions (`B = 0`) of an odd element are found as well.
//!
//! # Stability (the rule used)
//!
//! The bias is taken to follow the mean balance quasi-statically, `B = B(A)` along the curve of the
//! mean equation, and Loeb's rule is applied to `1 + N(A) L(jw)` with the total derivative
//! `dN/dA = dN_A/dA + dN_A/dB dB/dA` (`dB/dA = -D_A/D_B` of the mean equation `D`): stable when
//! `Im(H_A/H_w) < 0`, `H = 1 + N L(jw)`, as in [`super`]. This is the classical rule for biased
//! oscillations (Gelb and Vander Velde ch. 6); it neglects the bias's own dynamics, so it is an
//! approximation that the tests check against the time domain.
//!
//! # Hazards
//!
//! The filter hypothesis is weaker than for a symmetric cycle: a biased cycle's output has even
//! harmonics (the second first), which the linear part filters less than the third.
//!
//! # References
//!
//! A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions and Nonlinear System
//! Design*, McGraw-Hill, 1968, chapter 6 (the dual-input describing function; biased limit cycles).

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use super::{LimitCycle, LinearPart, SearchBox, Stability};
use crate::error::{Error, Result};
use crate::labels::{BranchKind, BranchLabel};
use crate::statics::StaticNonlinearity;

/// Points of the bias grid at each amplitude.
pub const BIAS_POINTS: usize = 161;

/// Points of the frequency grid on which the phase crossings of `L` are bracketed.
const W_POINTS: usize = 2000;

/// One limit cycle of the biased harmonic balance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BiasedCycle {
    /// Bias `B`, the mean of the element's input.
    pub bias: f64,
    /// Amplitude `A` of the element input's fundamental.
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// The element's mean output `F0(B, A)`.
    pub output_mean: f64,
    /// `N_A(B, A)`.
    pub gain: f64,
    /// By the rule of the module docs.
    pub stability: Stability,
    /// `max(|1 + N_A L(jw)|, |mean residual|)`.
    pub residual: f64,
    /// Whether `|B| > 1e-9 (1 + A)`.
    pub biased: bool,
    /// `-Im(H_A/H_w)` of the stability rule: positive for a stable cycle.
    pub stability_margin: f64,
}

impl BiasedCycle {
    /// The cycle as a row of [`super::limit_cycles`]' result (`sigma` = the amplitude, the
    /// element's one branch, `jacobian_det` = [`BiasedCycle::stability_margin`], the paper's
    /// rule = the stability: they agree for a frequency-independent `N`).
    pub fn to_limit_cycle(&self, element: &StaticNonlinearity) -> LimitCycle {
        LimitCycle {
            sigma: self.amplitude,
            w: self.w,
            beta0_deg: self.amplitude.to_degrees(),
            stability: self.stability,
            paper_rule: self.stability,
            branch: BranchLabel::of(BranchKind::Static(element.kind())),
            df_attracting: true,
            residual: self.residual,
            jacobian_det: self.stability_margin,
            harmonic_ratio: None,
            bias: self.bias,
        }
    }
}

/// Every biased or symmetric cycle of `element` in the loop `linear` (module docs).
///
/// # Errors
///
/// [`Error::InvalidParameter`] for a bad search box and for elements without a dual-input
/// describing function (the hysteretic ones); the element's own checks.
pub fn biased_limit_cycles(
    element: &StaticNonlinearity,
    linear: &LinearPart,
    bx: &SearchBox,
) -> Result<Vec<BiasedCycle>> {
    bx.validate()?;
    element.dual_input(0.0, 1.0)?;
    let tf = linear.transfer_function();
    let (num0, den0) = (tf.num.eval(0.0), tf.den.eval(0.0));
    let scale = element.amplitude_scale();
    // The mean equation, scaled so that both forms are O(1).
    let dc = |b: f64, a: f64| -> Result<f64> {
        let f0 = element.dual_input(b, a)?.mean;
        Ok(if den0 == 0.0 {
            f0
        } else {
            b + num0 / den0 * f0
        })
    };
    let mut out: Vec<BiasedCycle> = Vec::new();
    for (w, re_l) in phase_crossings(linear, bx.w_min, bx.w_max) {
        let target = -1.0 / re_l;
        let fund = |b: f64, a: f64| -> Result<f64> { Ok(element.dual_input(b, a)?.gain - target) };
        let amps: Vec<f64> = (0..bx.n_sigma)
            .map(|i| {
                bx.sigma_min
                    * (bx.sigma_max / bx.sigma_min).powf(i as f64 / (bx.n_sigma - 1) as f64)
            })
            .collect();
        // The bias roots of the mean equation at each amplitude, with the fundamental's residual.
        let mut prev: Vec<(f64, f64)> = Vec::new();
        let mut prev_a = 0.0;
        for &a in &amps {
            let span = 2.0 * a + 2.0 * scale;
            let mut roots = Vec::new();
            let mut last = (-span, dc(-span, a)?);
            for k in 1..BIAS_POINTS {
                let b = -span + 2.0 * span * k as f64 / (BIAS_POINTS - 1) as f64;
                let v = dc(b, a)?;
                if v == 0.0 {
                    roots.push(b);
                } else if last.1 != 0.0 && (v > 0.0) != (last.1 > 0.0) {
                    roots.push(bisect(|x| dc(x, a), last.0, b)?);
                }
                last = (b, v);
            }
            let cur: Vec<(f64, f64)> = roots
                .into_iter()
                .map(|b| Ok((b, fund(b, a)?)))
                .collect::<Result<_>>()?;
            // Pair each root with the nearest of the previous amplitude; a sign change of the
            // fundamental's residual between them brackets a cycle.
            for &(b, f) in &cur {
                let near = prev
                    .iter()
                    .min_by(|x, y| (x.0 - b).abs().total_cmp(&(y.0 - b).abs()));
                if let Some(&(pb, pf)) = near {
                    if (f > 0.0) != (pf > 0.0) || f == 0.0 {
                        let a0 = (a * prev_a).sqrt();
                        if let Some(c) = newton(element, &dc, &fund, 0.5 * (b + pb), a0)? {
                            push_unique(&mut out, c, w, element, linear, &dc, target)?;
                        }
                    }
                }
            }
            prev = cur;
            prev_a = a;
        }
    }
    out.sort_by(|x, y| x.amplitude.total_cmp(&y.amplitude));
    Ok(out)
}

/// The frequencies in `[w_min, w_max]` where `Im L(jw) = 0` and `Re L != 0`, with `Re L` there.
fn phase_crossings(linear: &LinearPart, w_min: f64, w_max: f64) -> Vec<(f64, f64)> {
    let ws: Vec<f64> = (0..W_POINTS)
        .map(|i| w_min * (w_max / w_min).powf(i as f64 / (W_POINTS - 1) as f64))
        .collect();
    let im = |w: f64| linear.g(w).im;
    let mut out = Vec::new();
    for p in ws.windows(2) {
        let (a, b) = (im(p[0]), im(p[1]));
        if a.is_finite() && b.is_finite() && (a > 0.0) != (b > 0.0) {
            let (mut lo, mut hi) = (p[0], p[1]);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if m <= lo || m >= hi {
                    break;
                }
                if (im(m) > 0.0) == (a > 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let w = 0.5 * (lo + hi);
            let g = linear.g(w);
            // A sign change through a pole is no crossing: |Im| must be small against |L|.
            if g.re != 0.0 && g.im.abs() <= 1e-9 * g.norm() {
                out.push((w, g.re));
            }
        }
    }
    out
}

/// Bisection of a sign change of `f` on `[a, b]`.
fn bisect(f: impl Fn(f64) -> Result<f64>, mut a: f64, mut b: f64) -> Result<f64> {
    let fa = f(a)?;
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (f(m)? > 0.0) == (fa > 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    Ok(0.5 * (a + b))
}

/// Newton's method on (mean, fundamental) in `(B, ln A)`; `None` when it does not converge.
fn newton(
    element: &StaticNonlinearity,
    dc: &dyn Fn(f64, f64) -> Result<f64>,
    fund: &dyn Fn(f64, f64) -> Result<f64>,
    b0: f64,
    a0: f64,
) -> Result<Option<(f64, f64)>> {
    let _ = element;
    let (mut b, mut la) = (b0, a0.ln());
    for _ in 0..60 {
        let a = la.exp();
        let (r1, r2) = (dc(b, a)?, fund(b, a)?);
        if r1.abs() < 1e-13 && r2.abs() < 1e-13 {
            return Ok(Some((b, a)));
        }
        let hb = 1e-7 * (1.0 + b.abs());
        let hl = 1e-7;
        let j11 = (dc(b + hb, a)? - dc(b - hb, a)?) / (2.0 * hb);
        let j21 = (fund(b + hb, a)? - fund(b - hb, a)?) / (2.0 * hb);
        let (ap, am) = ((la + hl).exp(), (la - hl).exp());
        let j12 = (dc(b, ap)? - dc(b, am)?) / (2.0 * hl);
        let j22 = (fund(b, ap)? - fund(b, am)?) / (2.0 * hl);
        let det = j11 * j22 - j12 * j21;
        if det == 0.0 || !det.is_finite() {
            return Ok(None);
        }
        let db = (r1 * j22 - r2 * j12) / det;
        let dl = (j11 * r2 - j21 * r1) / det;
        // Damped: at most a factor e in A per step.
        let s = 1f64.min(1.0 / dl.abs().max(1e-300));
        b -= s * db;
        la -= s * dl;
        if !b.is_finite() || !la.is_finite() || la.abs() > 700.0 {
            return Ok(None);
        }
        if db.abs() < 1e-15 * (1.0 + b.abs()) && dl.abs() < 1e-15 {
            let a = la.exp();
            let (r1, r2) = (dc(b, a)?, fund(b, a)?);
            return Ok((r1.abs() < 1e-11 && r2.abs() < 1e-11).then_some((b, a)));
        }
    }
    Ok(None)
}

/// Adds the cycle at `(B, A)` and `w` unless it is already there; classifies it.
fn push_unique(
    out: &mut Vec<BiasedCycle>,
    (b, a): (f64, f64),
    w: f64,
    element: &StaticNonlinearity,
    linear: &LinearPart,
    dc: &dyn Fn(f64, f64) -> Result<f64>,
    target: f64,
) -> Result<()> {
    if out.iter().any(|c| {
        (c.w - w).abs() < 1e-9 * w
            && (c.amplitude - a).abs() < 1e-7 * a
            && (c.bias - b).abs() < 1e-7 * (1.0 + a)
    }) {
        return Ok(());
    }
    let d = element.dual_input(b, a)?;
    let g = linear.g(w);
    // Loeb's rule with B following the mean balance.
    let ha = 1e-6 * a;
    let hb = 1e-7 * (1.0 + b.abs());
    let dn_da =
        (element.dual_input(b, a + ha)?.gain - element.dual_input(b, a - ha)?.gain) / (2.0 * ha);
    let dn_db =
        (element.dual_input(b + hb, a)?.gain - element.dual_input(b - hb, a)?.gain) / (2.0 * hb);
    let dd_da = (dc(b, a + ha)? - dc(b, a - ha)?) / (2.0 * ha);
    let dd_db = (dc(b + hb, a)? - dc(b - hb, a)?) / (2.0 * hb);
    if dd_db == 0.0 || !dd_db.is_finite() {
        return Err(Error::Numerical {
            what: "biased harmonic balance",
            detail: format!("the mean balance is flat in the bias at B = {b}, A = {a}"),
        });
    }
    let dn = dn_da - dn_db * dd_da / dd_db;
    let hw = 1e-6 * w;
    let h_a = g * dn;
    let h_w = (linear.g(w + hw) - linear.g(w - hw)) / (2.0 * hw) * d.gain;
    let q = h_a / h_w;
    let stability = if !q.im.is_finite() || q.im.abs() < 1e-9 * q.norm() {
        Stability::Indeterminate
    } else if q.im < 0.0 {
        Stability::Stable
    } else {
        Stability::Unstable
    };
    let residual = (Complex64::new(1.0, 0.0) + d.gain * g)
        .norm()
        .max(dc(b, a)?.abs());
    let _ = target;
    out.push(BiasedCycle {
        bias: b,
        amplitude: a,
        w,
        output_mean: d.mean,
        gain: d.gain,
        stability,
        residual,
        biased: b.abs() > 1e-9 * (1.0 + a),
        stability_margin: -q.im,
    });
    Ok(())
}
