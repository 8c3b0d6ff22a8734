//! Harmonic balance: limit cycles, their stability, and the nonlinear stability boundaries
//! (Lester 1965, eqs. (25)-(28), figures 6, 7 and 10-13).
//!
//! # Tour
//!
//! 1. [`Nonlinearity`]: an amplitude- and frequency-dependent describing function `N(sigma, w)`
//!    (eq. (9), (25)) that may have several coexisting branches, each a [`DfPoint`]. Test problems with
//!    closed forms ship here: [`SaturatedEngine`] (ideal saturation of the command followed by the
//!    linear engine) and [`Relay`] (with a frequency-independent `N = 4/(pi sigma)`).
//! 2. [`DfTable`]: `N` tabulated once on the search grid (it does not depend on the gains).
//! 3. [`limit_cycles`]: every solution `(sigma, w)` of `1 + N G(jw) = 0` (eq. (27)) in a [`SearchBox`],
//!    on every branch, each classified [`Stability::Stable`] or [`Stability::Unstable`], with its
//!    filter-hypothesis figure `harmonic_ratio`.
//! 4. [`boundaries`]: the curves `sigma(a1)` of figures 12-13 by pseudo-arclength continuation.
//! 5. [`verdict`] and [`region_map`]: the four regions of figure 11; [`overlay`]: figure-10 data.
//!
//! # The residual
//!
//! With `G(s) = (a0 + a1 s) A(s)/C(s)` (eq. (24)), eq. (27) is solved in the logarithmic form of
//! eq. (28): `Q(sigma, w) = ln(N G(jw)) - j pi`, i.e.
//! `Re Q = ln|G| + ln|N|` (`|G| = 1/|N|`) and `Im Q = arg G + psi_1 - 180 deg` (mod 360;
//! `arg G = 180 deg - psi_1`). The log form is far better conditioned than `1 + N G`, whose parts vary
//! over decades along the search box. The reported `residual` is `|1 + N G|`.
//!
//! # Global search
//!
//! `Q` is tabulated on a grid, log-spaced in `sigma` and `w` ([`SearchBox`]). A cell is a candidate
//! for a branch when, over its four corners (branch values matched by label, or by the nearest `N`
//! where the label changes), the range of `Re Q` contains 0 and the range of the unwrapped `Im Q`
//! contains a multiple of `2 pi`, both ranges widened by [`SearchBox::margin`] of their width (so
//! that roots in cells where a residual is not monotone are not lost). Newton's method in
//! `(ln sigma, ln w)`, with finite-difference derivatives of `N`, runs from each candidate's centre to
//! `|Q| < 1e-11`; roots are deduplicated. The test `brute_force_finds_nothing_more` runs Newton from
//! every node of a grid three times denser on random parameter sets and finds no root the fast method
//! missed.
//!
//! # Stability (sign convention)
//!
//! Perturb a limit cycle `(sigma0, w0)` to amplitude `sigma0 + d sigma`; the oscillation then has
//! `s = j(w0 + d w) + eps` with growth rate `eps`. Continuing `N` analytically in `s`
//! (`dN/ds = -j dN/dw`), linearising `H = 1 + N(sigma, s) G(s)` gives
//! `H_sigma d sigma + H_w (d w - j eps) = 0`, hence `eps = Im(H_sigma/H_w) d sigma`. The limit cycle
//! is stable when a larger amplitude decays, `eps/d sigma < 0`, i.e. `Im(H_sigma/H_w) < 0`, i.e.
//! **the Jacobian determinant `det d(Re Q, Im Q)/d(sigma, w)` is positive** (for `Q`, `1 + N G` and
//! `G + 1/N` alike: at a root they differ by nonzero complex factors that cancel in `H_sigma/H_w`).
//! For a frequency-independent `N` this is Loeb's rule: the critical point `-1/N` moves, with growing
//! amplitude, to the left of the Nyquist curve of `G` traversed with increasing `w`; in the
//! gain-phase plane (phase on the abscissa, gain on the ordinate: axes swapped, orientation reversed)
//! it is the paper's rule "V2 crosses V1 from left to right = stable". The paper's rule uses the
//! constant-`w` tangent `V2` only; [`LimitCycle::paper_rule`] evaluates it as drawn and the
//! Jacobian keeps the extra term `dN/dw` that the rule leaves out (they agree in the worked
//! examples). The independent check [`growth_rate`] solves the perturbed balance at a finite
//! `d sigma` for `(w, eps)`; for [`SaturatedEngine`] the tests also compare with the exact roots of the
//! closed-loop polynomial with the gain scaled by the saturation's `N`.
//!
//! # The worked example (a0 = 20, wn = 2, xi = 0.4; figure 10)
//!
//! No `a1` is linearly stable for this `a0`, `wn` ([`crate::linear`]). With [`EngineDf`]:
//!
//! | `beta_l` | `a1` | `sigma` | `w`, rad/s | `beta0`, deg | stability | branch |
//! |---|---|---|---|---|---|---|
//! | 90 | 35 | 0.8918 | 2.0164 | 80.26 | stable | touch |
//! | 90 | 12 | 0.8045 | 1.1842 | 72.40 | stable | one-sided-upper |
//! | 90 | 12 | 2.0520 | 0.6369 | 184.68 | unstable | dwell |
//! | 45 | 35 | 1.0713 | 2.1566 | 48.21 | stable | touch |
//! | 45 | 12 | none: the branch folds at `a1` = 12.01 (`sigma` = 2.26, `w` = 0.77) | | | | |
//!
//! The paper reads `sigma = 0.9`, `w = 2` for `a1 = 35` (and `beta0 = 0.9 x 45 = 40.5` deg for 45-degree
//! stops, a rescaling that `sin(beta)` does not allow): `beta_l = 90` deg reproduces it within 1 %,
//! `beta_l = 45` deg does not (19 % in `sigma`), so the figures were evidently drawn for 90 degrees.
//! For `a1 = 12` the paper reads an unstable limit cycle at `sigma = 1.5`, `w = 0.8`; the exact
//! intersection is `sigma = 2.052`, `w = 0.637` (residual 2e-13). The difference is a graphical
//! reading error, not a different model: at low frequency the `G` curve and the `1/N` curves run
//! almost parallel in the gain-phase plane (the Jacobian determinant is 0.04 against 1.6 for the
//! `a1 = 35` cycle), and the paper's point `(1.5, 0.8)` misses eq. (28) by only 0.04 dB and 0.6 degrees,
//! far below what can be read off figures 5 and 9. The paper also misses the stable limit cycle at
//! `sigma = 0.80` on the one-sided (symmetry-breaking) branch, which the linear instability requires:
//! small motions grow to it; motions above `sigma = 2.05` diverge. Both lie on one curve of figure
//! 12(b) that folds at `a1 = 10.92` (`sigma = 0.905`, `w = 1.07`, 90-degree stops): below that rate gain
//! there is no limit cycle and the loop diverges from any amplitude.
//!
//! # The paper's tangent rule
//!
//! For a frequency-independent `N` (relay) the rule and the Jacobian agree exactly. For `N` that
//! depends on `w` they can disagree, because the rule leaves out `dN/dw`: for [`SaturatedEngine`]
//! (`N = saturation x E(jw)`) with a0 = 20, wn = 2, a1 = 12 or 35 the rule as drawn calls the stable
//! cycles unstable, while the exact closed-loop roots confirm the Jacobian. For the engine with stops at the worked example both
//! agree. [`LimitCycle::stability`] is the Jacobian's verdict.
//!
//! # Numerical hazards
//!
//! * **Filter hypothesis.** `N` keeps only the fundamental of `gamma`. Every limit cycle reports
//!   `harmonic_ratio = max_k |gamma_k G(jkw)| / |gamma_1 G(jw)|` (k = 2..9); above about 0.2 the
//!   prediction is doubtful. It is large at low `w` (where `G` barely attenuates the harmonics of a
//!   dwelling engine) and for `sigma >> 1` (nearly square `gamma`).
//! * **Coexisting branches.** Where the engine has several periodic steady states (the jump band
//!   above resonance, symmetry breaking), each gives its own `N` and its own limit cycles; each
//!   limit cycle names its branch and whether that engine steady state attracts. Mirror-image
//!   one-sided orbits have the same `N` and give one reported limit cycle.
//! * **Jumps of N.** A branch ends where its engine steady state disappears (a fold); the search
//!   matches corners by label, and falls back to the nearest `N` only where labels change along a
//!   continuous branch. A root lying exactly on a jump is not a root of either branch and is not
//!   reported.
//! * **Jumps along the boundaries.** The default engine branch jumps (e.g. from the linear response
//!   to the touching one at `sigma A = 1` inside the jump band above resonance; the coexisting
//!   touching branch is searched too, see [`EngineDf`]). Between the two there can be a gap where
//!   neither branch has a root (at `xi = 0.4`, `wn = 3`, `a0 = 20`: `a1` about 40.5-41.8, where the
//!   simulation oscillates with `sigma` about 0.75). The continuation
//!   uses difference quotients on one labelled branch only and ends a curve at a jump
//!   ([`BranchEnd::Jump`]); a curve on the other side is traced from its own seed.
//! * **Cost of N.** The engine's default `N` costs about 4 us a value, but near grazing it falls back
//!   to the full steady-state search (about 0.3-1 ms); curves that follow `sigma A ~ 1` are dominated by
//!   those evaluations.
//! * **Degenerate stability.** Where `det` vanishes (a fold of the limit-cycle curve in `a1`), the
//!   classification is [`Stability::Indeterminate`].
//! * **Search box.** Limit cycles with `sigma` below [`SearchBox::sigma_min`] (default 0.01) are only
//!   found by continuation from the linear boundary, not by the grid.
//!
//! # References
//!
//! H. C. Lester, NASA TN D-3035 (1965), eqs. (24)-(28), figures 6-13. Loeb's criterion: J. M. Loeb,
//! "Advances in nonlinear servo theory", in *Frequency Response*, ed. R. Oldenburger (1956); see also
//! A. Gelb and W. E. Vander Velde, *Multiple-Input Describing Functions* (1968), ch. 2.

use std::f64::consts::{FRAC_2_PI, PI, TAU};

use num_complex::Complex64;
use serde::{Deserialize, Serialize};

use crate::error::{require_finite, require_positive, Error, Result};
use crate::linear;
use crate::poly::Poly;
use crate::tf::Tf;

/// One value of a describing function on one branch (eq. (9)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DfPoint {
    /// `N = (gamma_1/beta0) e^{j psi_1}`, per radian of command amplitude.
    pub n: Complex64,
    /// Branch label, stable along a branch (e.g. `linear`, `touch`, `dwell`).
    pub branch: String,
    /// Whether the nonlinearity's steady state on this branch attracts.
    pub attracting: bool,
}

/// An amplitude- and frequency-dependent describing function `N(beta0, w)` with branches (eq. (25)).
///
/// `sigma = beta0/beta_l` (eq. (10)), `w` in rad/s. The first branch returned is the default one
/// (the attracting branch the paper uses); further entries are coexisting steady states.
pub trait Nonlinearity: Sync {
    /// Every branch of `N` at `(sigma, w)`; empty where none exists.
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>>;
    /// Amplitudes `gamma_k`, `k = 1..=k_max`, of the output on `branch` (for the filter hypothesis);
    /// `None` when the nonlinearity cannot give them.
    fn harmonics(&self, sigma: f64, w: f64, branch: &str, k_max: usize)
        -> Result<Option<Vec<f64>>>;
    /// The stop (or saturation) angle `beta_l` in radians, to turn `sigma` into `beta0`.
    fn beta_limit_rad(&self) -> f64;
}

/// `N/N(0)` of an ideal unit saturation at level `1/sigma` of a unit sine (closed form).
pub fn saturation_gain(sigma: f64) -> f64 {
    if sigma <= 1.0 {
        1.0
    } else {
        let u = 1.0 / sigma;
        FRAC_2_PI * (u.asin() + u * (1.0 - u * u).sqrt())
    }
}

fn odd_harmonics_of(f: impl Fn(f64) -> f64, k_max: usize) -> Vec<f64> {
    // Fourier sine/cosine amplitudes by the trapezoidal rule (exact for trigonometric polynomials,
    // spectrally accurate for the piecewise-smooth waveforms used in the tests).
    let m = 512;
    let mut out = vec![0.0; k_max];
    for (k, o) in out.iter_mut().enumerate() {
        let kf = (k + 1) as f64;
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..m {
            let t = TAU * (i as f64 + 0.5) / m as f64;
            let v = f(t);
            a += v * (kf * t).sin();
            b += v * (kf * t).cos();
        }
        *o = 2.0 * a.hypot(b) / m as f64;
    }
    out
}

/// Test nonlinearity: ideal saturation of the command at `beta_l` followed by the linear engine
/// `wn^2/(s^2 + 2 xi wn s + wn^2)`: `N(sigma, w) = saturation_gain(sigma) E(jw)`.
///
/// Its limit cycles are known exactly: `w` is a phase crossover of the linear loop `E G` and
/// `saturation_gain(sigma) = -1/(E G)(jw)`. As `sigma -> 0` `N` is the engine transfer function, as
/// for the engine with stops.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SaturatedEngine {
    /// Engine damping ratio.
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Saturation level, radians.
    pub beta_limit_rad: f64,
}

impl Nonlinearity for SaturatedEngine {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        let e = linear::engine_tf(self.xi, self.wn).eval_jw(w);
        Ok(vec![DfPoint {
            n: e * saturation_gain(sigma),
            branch: if sigma <= 1.0 { "linear" } else { "saturated" }.into(),
            attracting: true,
        }])
    }
    fn harmonics(&self, sigma: f64, w: f64, _b: &str, k_max: usize) -> Result<Option<Vec<f64>>> {
        let e = linear::engine_tf(self.xi, self.wn);
        let lim = 1.0 / sigma;
        let h = odd_harmonics_of(|t| t.sin().clamp(-lim, lim), k_max);
        let b0 = sigma * self.beta_limit_rad;
        Ok(Some(
            h.iter()
                .enumerate()
                .map(|(k, a)| a * b0 * e.eval_jw((k + 1) as f64 * w).norm())
                .collect(),
        ))
    }
    fn beta_limit_rad(&self) -> f64 {
        self.beta_limit_rad
    }
}

/// Test nonlinearity: an ideal relay of output `+-1` driven by `beta0 sin(w t)`, `beta0 = sigma`
/// (`beta_l = 1`): `N = 4/(pi sigma)`, frequency independent.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Relay;

impl Nonlinearity for Relay {
    fn branches(&self, sigma: f64, _w: f64) -> Result<Vec<DfPoint>> {
        Ok(vec![DfPoint {
            n: Complex64::new(4.0 / (PI * sigma), 0.0),
            branch: "relay".into(),
            attracting: true,
        }])
    }
    fn harmonics(&self, _s: f64, _w: f64, _b: &str, k_max: usize) -> Result<Option<Vec<f64>>> {
        Ok(Some(
            (1..=k_max)
                .map(|k| {
                    if k % 2 == 1 {
                        4.0 / (PI * k as f64)
                    } else {
                        0.0
                    }
                })
                .collect(),
        ))
    }
    fn beta_limit_rad(&self) -> f64 {
        1.0
    }
}

/// The search box and grid of the global limit-cycle search (one place for these knobs).
///
/// Defaults: `sigma` in `[0.01, 5]` (figures 12-13 reach about 4), `w` in `[0.05, 20]` rad/s (the
/// rigid-body and engine modes of the paper's vehicle lie between 0.3 and 10 rad/s), 72 x 110
/// log-spaced nodes, margin 0.25.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SearchBox {
    /// Smallest tabulated amplitude ratio.
    pub sigma_min: f64,
    /// Largest amplitude ratio.
    pub sigma_max: f64,
    /// Lowest frequency, rad/s.
    pub w_min: f64,
    /// Highest frequency, rad/s.
    pub w_max: f64,
    /// Nodes in `sigma`.
    pub n_sigma: usize,
    /// Nodes in `w`.
    pub n_w: usize,
    /// Relative widening of the corner ranges in the cell test.
    pub margin: f64,
}

impl Default for SearchBox {
    fn default() -> Self {
        SearchBox {
            sigma_min: 0.01,
            sigma_max: 5.0,
            w_min: 0.05,
            w_max: 20.0,
            n_sigma: 72,
            n_w: 110,
            margin: 0.25,
        }
    }
}

impl SearchBox {
    /// Checks the box.
    pub fn validate(&self) -> Result<()> {
        require_positive("sigma-min", self.sigma_min)?;
        require_positive("w-min", self.w_min)?;
        if !(self.sigma_max > self.sigma_min && self.sigma_max.is_finite()) {
            return Err(Error::invalid(
                "sigma-max",
                self.sigma_max,
                "must be finite and > sigma-min",
            ));
        }
        if !(self.w_max > self.w_min && self.w_max.is_finite()) {
            return Err(Error::invalid(
                "w-max",
                self.w_max,
                "must be finite and > w-min",
            ));
        }
        if self.n_sigma < 2 || self.n_w < 2 {
            return Err(Error::invalid(
                "grid",
                self.n_sigma.min(self.n_w) as f64,
                "needs at least 2 nodes per axis",
            ));
        }
        require_finite("margin", self.margin)?;
        Ok(())
    }
    fn sigmas(&self) -> Vec<f64> {
        log_space(self.sigma_min, self.sigma_max, self.n_sigma)
    }
    fn ws(&self) -> Vec<f64> {
        log_space(self.w_min, self.w_max, self.n_w)
    }
    fn contains(&self, sigma: f64, w: f64) -> bool {
        sigma > 0.0
            && sigma <= self.sigma_max * (1.0 + 1e-12)
            && w >= self.w_min * (1.0 - 1e-12)
            && w <= self.w_max * (1.0 + 1e-12)
    }
}

fn log_space(a: f64, b: f64, n: usize) -> Vec<f64> {
    let (la, lb) = (a.ln(), b.ln());
    (0..n)
        .map(|i| (la + (lb - la) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

/// `N` tabulated on the grid of a [`SearchBox`] (independent of the gains, so reused across them).
pub struct DfTable<'a, N: Nonlinearity + ?Sized> {
    nl: &'a N,
    bx: SearchBox,
    sigmas: Vec<f64>,
    ws: Vec<f64>,
    /// `values[i * n_w + j]` = branches at `(sigmas[i], ws[j])`.
    values: Vec<Vec<DfPoint>>,
    /// Interned labels: `ids[i * n_w + j][k]` is the index in `labels` of `values[..][k].branch`.
    ids: Vec<Vec<u32>>,
    labels: Vec<String>,
}

impl<'a, N: Nonlinearity + ?Sized> DfTable<'a, N> {
    /// Tabulates `nl` on the grid of `bx` (in parallel).
    pub fn new(nl: &'a N, bx: SearchBox) -> Result<Self> {
        use rayon::prelude::*;
        bx.validate()?;
        let sigmas = bx.sigmas();
        let ws = bx.ws();
        let pts: Vec<(f64, f64)> = sigmas
            .iter()
            .flat_map(|&s| ws.iter().map(move |&w| (s, w)))
            .collect();
        let values = pts
            .par_iter()
            .map(|&(s, w)| nl.branches(s, w))
            .collect::<Result<Vec<_>>>()?;
        let mut labels: Vec<String> = Vec::new();
        let ids = values
            .iter()
            .map(|bs| {
                bs.iter()
                    .map(|d| {
                        let k = labels
                            .iter()
                            .position(|l| *l == d.branch)
                            .unwrap_or_else(|| {
                                labels.push(d.branch.clone());
                                labels.len() - 1
                            });
                        k as u32
                    })
                    .collect()
            })
            .collect();
        Ok(DfTable {
            nl,
            bx,
            sigmas,
            ws,
            values,
            ids,
            labels,
        })
    }
    /// The search box.
    pub fn search_box(&self) -> &SearchBox {
        &self.bx
    }
    /// The nonlinearity.
    pub fn nonlinearity(&self) -> &N {
        self.nl
    }
}

/// The linear part of the loop between the nonlinearity's output and its input, affine in the loop
/// gain `k`: `G(s) = (p0(s) + k p1(s)) F(s)` (negative feedback, limit cycles where `1 + N G = 0`).
///
/// The paper's loop (eq. (24)) is `G = (a0 + a1 s) A(s)/C(s)`: `p0 = a0`, `p1 = s`, `F = A/C`, gain
/// `k = a1` ([`LinearPart::paper`]). Any loop `L = (n0 + k n1)/d` of [`crate::lti::AffineTf`] is
/// `p0 = n0`, `p1 = n1`, `F = 1/d` ([`LinearPart::affine`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearPart {
    /// Gain-independent part of the gain polynomial.
    pub p0: Poly,
    /// Part of the gain polynomial multiplied by the gain.
    pub p1: Poly,
    /// The fixed factor `F(s)`.
    pub tf: Tf,
    /// The loop gain `k` (`a1`, s, for vehicle loops).
    pub k: f64,
}

impl LinearPart {
    /// The paper's `G(s) = (a0 + a1 s) P(s)`, `P = A/C` the plant (eq. (24)); the gain is `a1`.
    pub fn paper(plant: &Tf, a0: f64, a1: f64) -> Self {
        LinearPart {
            p0: Poly::constant(a0),
            p1: Poly::monomial(1.0, 1),
            tf: plant.clone(),
            k: a1,
        }
    }
    /// `L = (n0 + k n1)/d` at gain `k`.
    pub fn affine(l: &crate::lti::AffineTf, k: f64) -> Self {
        LinearPart {
            p0: l.n0.clone(),
            p1: l.n1.clone(),
            tf: Tf {
                num: Poly::constant(1.0),
                den: l.d.clone(),
            },
            k,
        }
    }
    /// The same linear part at another gain.
    pub fn with_gain(&self, k: f64) -> Self {
        LinearPart { k, ..self.clone() }
    }
    /// `G(jw)`.
    pub fn g(&self, w: f64) -> Complex64 {
        self.g_at(self.k, w)
    }
    /// `G(jw)` at gain `k`.
    pub fn g_at(&self, k: f64, w: f64) -> Complex64 {
        (self.p0.eval_jw(w) + self.p1.eval_jw(w) * k) * self.tf.eval_jw(w)
    }
    /// `G(s)` at a complex `s`.
    pub fn g_c(&self, s: Complex64) -> Complex64 {
        (self.p1.eval_c(s) * self.k + self.p0.eval_c(s)) * self.tf.eval_c(s)
    }
    /// `d ln G / dk` at `s = jw` and gain `k`: `p1/(p0 + k p1)`.
    pub fn dlng_dk(&self, k: f64, w: f64) -> Complex64 {
        let p1 = self.p1.eval_jw(w);
        p1 / (p1 * k + self.p0.eval_jw(w))
    }
    /// `G` as one transfer function.
    pub fn transfer_function(&self) -> Tf {
        Tf {
            num: &(&self.p0 + &self.p1.scale(self.k)) * &self.tf.num,
            den: self.tf.den.clone(),
        }
    }
}

/// Limit-cycle stability (see the module docs for the sign convention).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Stability {
    /// Small amplitude perturbations decay: `det d(Re Q, Im Q)/d(sigma, w) > 0`.
    Stable,
    /// They grow: `det < 0`.
    Unstable,
    /// `det` vanishes to working accuracy (a fold).
    Indeterminate,
}

/// One limit cycle: a solution of eq. (27)/(28).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitCycle {
    /// Amplitude ratio `sigma = beta0/beta_l` of the engine command.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Command amplitude `beta0 = sigma beta_l`, degrees.
    pub beta0_deg: f64,
    /// Classification by the Jacobian sign.
    pub stability: Stability,
    /// The paper's graphical rule as drawn (tangents `V1` of `G` and `V2` of `1/N` at constant `w`).
    pub paper_rule: Stability,
    /// Describing-function branch.
    pub branch: String,
    /// Whether the nonlinearity's steady state on that branch attracts.
    pub df_attracting: bool,
    /// `|1 + N G(jw)|`.
    pub residual: f64,
    /// `det d(Re Q, Im Q)/d(sigma, w)`, 1/(rad/s).
    pub jacobian_det: f64,
    /// `max_{k=2..9} |gamma_k G(jkw)| / |gamma_1 G(jw)|`, when the harmonics are known.
    pub harmonic_ratio: Option<f64>,
}

/// Result of [`limit_cycles`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LimitCycles {
    /// Every limit cycle found, ascending in `sigma`.
    pub cycles: Vec<LimitCycle>,
    /// Candidate cells tried.
    pub candidates: usize,
    /// Candidates whose Newton iteration did not converge or left the box (most are cells that
    /// passed the widened range test without holding a root).
    pub unconverged: usize,
}

const NEWTON_TOL: f64 = 1e-11;
const MAX_NEWTON: usize = 40;
const FD_LOG_STEP: f64 = 1e-6;

fn pick<'p>(bs: &'p [DfPoint], label: &str, reference: Option<Complex64>) -> Option<&'p DfPoint> {
    if let Some(b) = bs.iter().find(|b| b.branch == label) {
        return Some(b);
    }
    let r = reference?;
    bs.iter()
        .min_by(|a, b| (a.n - r).norm().total_cmp(&(b.n - r).norm()))
}

/// `Q = ln(N G) - j pi`, imaginary part in (-pi, pi].
fn q_of(n: Complex64, g: Complex64) -> Option<Complex64> {
    let v = n * g;
    if v.norm() <= 0.0 || !v.re.is_finite() || !v.im.is_finite() {
        return None;
    }
    let mut ph = v.arg() - PI;
    if ph <= -PI {
        ph += TAU;
    }
    Some(Complex64::new(v.norm().ln(), ph))
}

/// Evaluation of `Q` on a tracked branch.
struct Tracker<'a, N: Nonlinearity + ?Sized> {
    nl: &'a N,
    label: String,
    n_ref: Complex64,
}

impl<N: Nonlinearity + ?Sized> Tracker<'_, N> {
    fn df(&self, sigma: f64, w: f64) -> Result<Option<DfPoint>> {
        let bs = self.nl.branches(sigma, w)?;
        Ok(pick(&bs, &self.label, Some(self.n_ref)).cloned())
    }
    /// Q at a point, updating the tracked label.
    fn q(&mut self, lp: &LinearPart, sigma: f64, w: f64) -> Result<Option<Complex64>> {
        let Some(d) = self.df(sigma, w)? else {
            return Ok(None);
        };
        self.label = d.branch;
        self.n_ref = d.n;
        Ok(q_of(d.n, lp.g(w)))
    }
    /// Q at a point on the tracked branch, or the nearest `N` where the label is missing, without
    /// changing the tracked state.
    fn q_peek_any(&self, lp: &LinearPart, sigma: f64, w: f64) -> Result<Option<Complex64>> {
        Ok(self.df(sigma, w)?.and_then(|d| q_of(d.n, lp.g(w))))
    }
    /// Q at a perturbed point on the same labelled branch only (`None` elsewhere): difference
    /// quotients never straddle a change of branch, where `N` may jump.
    fn q_same(&self, lp: &LinearPart, sigma: f64, w: f64) -> Result<Option<Complex64>> {
        let bs = self.nl.branches(sigma, w)?;
        Ok(bs
            .iter()
            .find(|b| b.branch == self.label)
            .and_then(|d| q_of(d.n, lp.g(w))))
    }
    /// One-sided difference quotient of Q in `ln sigma` (`k = 0`) or `ln w` (`k = 1`), forward if the
    /// forward point is on the same branch, else backward; `None` if neither is.
    fn dq(
        &self,
        lp: &LinearPart,
        sigma: f64,
        w: f64,
        q0: Complex64,
        k: usize,
        h: f64,
    ) -> Result<Option<Complex64>> {
        for hs in [h, -h] {
            let e = hs.exp();
            let (s, ww) = if k == 0 {
                (sigma * e, w)
            } else {
                (sigma, w * e)
            };
            if let Some(p) = self.q_same(lp, s, ww)? {
                return Ok(Some(Complex64::new(p.re - q0.re, wrap(p.im - q0.im)) / hs));
            }
        }
        Ok(None)
    }
}

fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(TAU) - PI
}

/// Central-difference derivatives of `Q` in `(ln sigma, ln w)` at a point.
fn q_derivs<N: Nonlinearity + ?Sized>(
    tr: &Tracker<'_, N>,
    lp: &LinearPart,
    sigma: f64,
    w: f64,
    h: f64,
) -> Result<Option<(Complex64, Complex64)>> {
    let e = h.exp();
    let Some(q0) = tr.q_same(lp, sigma, w)? else {
        return Ok(None);
    };
    let d = |p: Complex64, m: Complex64| Complex64::new(p.re - m.re, wrap(p.im - m.im)) / (2.0 * h);
    let mut out = [Complex64::default(); 2];
    for (k, o) in out.iter_mut().enumerate() {
        let (p, m) = if k == 0 {
            (tr.q_same(lp, sigma * e, w)?, tr.q_same(lp, sigma / e, w)?)
        } else {
            (tr.q_same(lp, sigma, w * e)?, tr.q_same(lp, sigma, w / e)?)
        };
        *o = match (p, m) {
            (Some(p), Some(m)) => d(p, m),
            _ => match tr.dq(lp, sigma, w, q0, k, h)? {
                Some(v) => v,
                None => return Ok(None),
            },
        };
    }
    Ok(Some((out[0], out[1])))
}

fn q_derivs_fwd<N: Nonlinearity + ?Sized>(
    tr: &Tracker<'_, N>,
    lp: &LinearPart,
    sigma: f64,
    w: f64,
    q0: Complex64,
    h: f64,
) -> Result<Option<(Complex64, Complex64)>> {
    let (Some(a), Some(b)) = (
        tr.dq(lp, sigma, w, q0, 0, h)?,
        tr.dq(lp, sigma, w, q0, 1, h)?,
    ) else {
        return Ok(None);
    };
    Ok(Some((a, b)))
}

/// Newton in `(ln sigma, ln w)` from a start on a labelled branch.
fn newton<'n, N: Nonlinearity + ?Sized>(
    nl: &'n N,
    lp: &LinearPart,
    bx: &SearchBox,
    start: (f64, f64),
    label: &str,
    n_ref: Complex64,
) -> Result<Option<(f64, f64, Tracker<'n, N>)>> {
    let mut tr = Tracker {
        nl,
        label: label.to_string(),
        n_ref,
    };
    let (mut u, mut v) = (start.0.ln(), start.1.ln());
    let Some(mut q) = tr.q(lp, u.exp(), v.exp())? else {
        return Ok(None);
    };
    let mut checkpoint = q.norm();
    for it in 0..MAX_NEWTON {
        if q.norm() < NEWTON_TOL {
            return Ok(Some((u.exp(), v.exp(), tr)));
        }
        // give up on a stall (a cell that straddles a jump of N holds no root): every 6 iterations
        // the residual must have fallen tenfold
        if it > 0 && it % 6 == 0 {
            if q.norm() > 0.1 * checkpoint {
                return Ok(None);
            }
            checkpoint = q.norm();
        }
        let Some((qs, qw)) = q_derivs_fwd(&tr, lp, u.exp(), v.exp(), q, FD_LOG_STEP)? else {
            return Ok(None);
        };
        let det = qs.re * qw.im - qs.im * qw.re;
        if det == 0.0 || !det.is_finite() {
            return Ok(None);
        }
        let mut du = -(q.re * qw.im - q.im * qw.re) / det;
        let mut dv = -(qs.re * q.im - qs.im * q.re) / det;
        let step = du.abs().max(dv.abs());
        if step > 0.5 {
            du *= 0.5 / step;
            dv *= 0.5 / step;
        }
        // backtracking on |Q|
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..8 {
            let (nu, nv) = (u + lam * du, v + lam * dv);
            let (s, w) = (nu.exp(), nv.exp());
            if s > 2.0 * bx.sigma_max || w < 0.5 * bx.w_min || w > 2.0 * bx.w_max || s < 1e-9 {
                return Ok(None);
            }
            let saved = (tr.label.clone(), tr.n_ref);
            if let Some(nq) = tr.q(lp, s, w)? {
                if nq.norm() < q.norm() || lam < 0.05 {
                    u = nu;
                    v = nv;
                    q = nq;
                    accepted = true;
                    break;
                }
            }
            tr.label = saved.0;
            tr.n_ref = saved.1;
            lam *= 0.5;
        }
        if !accepted {
            return Ok(None);
        }
    }
    if q.norm() < NEWTON_TOL {
        Ok(Some((u.exp(), v.exp(), tr)))
    } else {
        Ok(None)
    }
}

fn classify(det: f64, scale: f64) -> Stability {
    if det.abs() <= 1e-7 * scale {
        Stability::Indeterminate
    } else if det > 0.0 {
        Stability::Stable
    } else {
        Stability::Unstable
    }
}

/// Builds a [`LimitCycle`] at a converged root: stability, paper rule, harmonics.
fn finish<N: Nonlinearity + ?Sized>(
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
        branch: d.branch.clone(),
        df_attracting: d.attracting,
        residual: (Complex64::new(1.0, 0.0) + d.n * g).norm(),
        jacobian_det: det,
        harmonic_ratio,
    }))
}

/// Every limit cycle of the loop `N(sigma, w) G(jw)` (eq. (27)) in the table's search box.
///
/// ```
/// use dfstab::balance::{limit_cycles, DfTable, LinearPart, Relay, SearchBox, Stability};
/// use dfstab::{poly::Poly, tf::Tf};
/// // Relay + 1/(s (s+1) (s+2)): the textbook limit cycle at w = sqrt 2, amplitude 2/(3 pi).
/// let plant = Tf::new(Poly::constant(1.0), Poly::new(vec![0.0, 2.0, 3.0, 1.0]))?;
/// let table = DfTable::new(&Relay, SearchBox::default())?;
/// let lc = limit_cycles(&table, &LinearPart::paper(&plant, 1.0, 0.0))?;
/// assert_eq!(lc.cycles.len(), 1);
/// let c = &lc.cycles[0];
/// assert!((c.w - 2f64.sqrt()).abs() < 1e-9 && (c.sigma - 2.0 / (3.0 * std::f64::consts::PI)).abs() < 1e-9);
/// assert_eq!(c.stability, Stability::Stable);
/// # Ok::<(), dfstab::Error>(())
/// ```
pub fn limit_cycles<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    lp: &LinearPart,
) -> Result<LimitCycles> {
    let (roots, candidates, unconverged) = find_roots(table, lp)?;
    let mut cycles = Vec::with_capacity(roots.len());
    for (s, w, tr) in &roots {
        cycles.extend(finish(tr, lp, *s, *w)?);
    }
    Ok(LimitCycles {
        cycles,
        candidates,
        unconverged,
    })
}

type Roots<'n, N> = (Vec<(f64, f64, Tracker<'n, N>)>, usize, usize);

/// The global search without the per-root post-processing: roots ascending in `sigma`, candidate
/// count, unconverged count.
fn find_roots<'n, N: Nonlinearity + ?Sized>(
    table: &DfTable<'n, N>,
    lp: &LinearPart,
) -> Result<Roots<'n, N>> {
    let (ns, nw) = (table.sigmas.len(), table.ws.len());
    let gs: Vec<Complex64> = table.ws.iter().map(|&w| lp.g(w)).collect();
    // Q at every node and branch
    let mut offs = Vec::with_capacity(table.values.len() + 1);
    let mut qflat = Vec::with_capacity(table.values.len());
    for (k, bs) in table.values.iter().enumerate() {
        offs.push(qflat.len());
        qflat.extend(bs.iter().map(|d| q_of(d.n, gs[k % nw])));
    }
    offs.push(qflat.len());
    let qn = |c: usize, k: usize| qflat[offs[c] + k];
    let m = table.bx.margin;
    let mut cands: Vec<(f64, f64, u32, Complex64)> = Vec::new();
    let mut labels: Vec<u32> = Vec::new();
    for i in 0..ns - 1 {
        for j in 0..nw - 1 {
            let corners = [
                i * nw + j,
                (i + 1) * nw + j,
                i * nw + j + 1,
                (i + 1) * nw + j + 1,
            ];
            let single = corners.iter().all(|&c| table.ids[c].len() == 1)
                && corners
                    .iter()
                    .all(|&c| table.ids[c][0] == table.ids[corners[0]][0]);
            if single {
                // fast path: one branch, same label at all corners
                let mut qs = [Complex64::default(); 4];
                let mut ok = true;
                for (slot, &c) in corners.iter().enumerate() {
                    match qn(c, 0) {
                        Some(q) => qs[slot] = q,
                        None => ok = false,
                    }
                }
                if ok && cell_test(&qs, m) {
                    let s = (table.sigmas[i] * table.sigmas[i + 1]).sqrt();
                    let w = (table.ws[j] * table.ws[j + 1]).sqrt();
                    cands.push((
                        s,
                        w,
                        table.ids[corners[0]][0],
                        table.values[corners[0]][0].n,
                    ));
                }
                continue;
            }
            labels.clear();
            for &c in &corners {
                for &id in &table.ids[c] {
                    if !labels.contains(&id) {
                        labels.push(id);
                    }
                }
            }
            for &label in &labels {
                let mut reference: Option<Complex64> = None;
                let mut qs = [Complex64::default(); 4];
                let mut ok = true;
                for (slot, &c) in corners.iter().enumerate() {
                    let k = match table.ids[c].iter().position(|&id| id == label) {
                        Some(k) => Some(k),
                        None => reference.and_then(|r| {
                            table.values[c]
                                .iter()
                                .enumerate()
                                .min_by(|a, b| (a.1.n - r).norm().total_cmp(&(b.1.n - r).norm()))
                                .map(|(k, _)| k)
                        }),
                    };
                    let Some(q) = k.and_then(|k| {
                        reference = Some(table.values[c][k].n);
                        qn(c, k)
                    }) else {
                        ok = false;
                        break;
                    };
                    qs[slot] = q;
                }
                if !ok {
                    continue;
                }
                if !cell_test(&qs, m) {
                    continue;
                }
                let s = (table.sigmas[i] * table.sigmas[i + 1]).sqrt();
                let w = (table.ws[j] * table.ws[j + 1]).sqrt();
                cands.push((s, w, label, reference.unwrap_or_default()));
            }
        }
    }
    let mut roots: Vec<(f64, f64, Tracker<'n, N>)> = Vec::new();
    let mut unconverged = 0;
    for (s, w, label, n_ref) in &cands {
        let label = &table.labels[*label as usize];
        match newton(table.nl, lp, &table.bx, (*s, *w), label, *n_ref)? {
            Some((s, w, tr)) if table.bx.contains(s, w) => {
                let dup = roots
                    .iter()
                    .any(|c| (c.0 - s).abs() <= 1e-7 * s && (c.1 - w).abs() <= 1e-7 * w);
                if !dup {
                    roots.push((s, w, tr));
                }
            }
            Some(_) => {}
            None => unconverged += 1,
        }
    }
    // Coexisting branches that are too thin for the grid (e.g. the one-sided orbits of the
    // symmetry-breaking band, about 1 % wide in sigma): seed them from every root found.
    let mut k = 0;
    while k < roots.len() {
        let (s0, w0) = (roots[k].0, roots[k].1);
        let here = table.nl.branches(s0, w0)?;
        for d in &here {
            if d.branch == roots[k].2.label {
                continue;
            }
            if let Some((s, w, tr)) = newton(table.nl, lp, &table.bx, (s0, w0), &d.branch, d.n)? {
                let dup = roots
                    .iter()
                    .any(|c| (c.0 - s).abs() <= 1e-7 * s && (c.1 - w).abs() <= 1e-7 * w);
                if !dup && table.bx.contains(s, w) {
                    roots.push((s, w, tr));
                }
            }
        }
        k += 1;
    }
    roots.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok((roots, cands.len(), unconverged))
}

/// The cell test: `Re Q` range contains 0 and unwrapped `Im Q` range a multiple of `2 pi`, both
/// widened by `m` of their width.
fn cell_test(qs: &[Complex64; 4], m: f64) -> bool {
    let q0 = qs[0].im;
    let (rlo, rhi) = min_max(qs.iter().map(|q| q.re));
    let (ilo, ihi) = min_max(qs.iter().map(|q| q0 + wrap(q.im - q0)));
    let (rw, iw) = (rhi - rlo, ihi - ilo);
    if rlo - m * rw > 0.0 || rhi + m * rw < 0.0 {
        return false;
    }
    let (ilo, ihi) = (ilo - m * iw, ihi + m * iw);
    (ilo / TAU).ceil() <= (ihi / TAU).floor()
}

fn min_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
    it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    })
}

/// Slow oracle for tests: Newton from every node of a grid `factor` times denser than the table's,
/// on every branch present at the node. Returns the roots, deduplicated.
pub fn brute_force_limit_cycles<N: Nonlinearity + ?Sized>(
    nl: &N,
    bx: &SearchBox,
    lp: &LinearPart,
    factor: usize,
) -> Result<Vec<(f64, f64, String)>> {
    let dense = SearchBox {
        n_sigma: bx.n_sigma * factor,
        n_w: bx.n_w * factor,
        ..*bx
    };
    let mut out: Vec<(f64, f64, String)> = Vec::new();
    for &s in &dense.sigmas() {
        for &w in &dense.ws() {
            for d in nl.branches(s, w)? {
                if let Some((rs, rw, tr)) = newton(nl, lp, bx, (s, w), &d.branch, d.n)? {
                    if bx.contains(rs, rw)
                        && rs >= bx.sigma_min
                        && !out
                            .iter()
                            .any(|o| (o.0 - rs).abs() <= 1e-7 * rs && (o.1 - rw).abs() <= 1e-7 * rw)
                    {
                        out.push((rs, rw, tr.label));
                    }
                }
            }
        }
    }
    Ok(out)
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
        label: lc.branch.clone(),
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

// ---------------------------------------------------------------------------------------------
// Regions (figure 11)
// ---------------------------------------------------------------------------------------------

/// What the loop does for given gains (figure 11). Only limit cycles on attracting
/// describing-function branches with a definite stability count.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Verdict {
    /// Linearly stable and no limit cycle: every disturbance in the search box decays.
    Stable,
    /// Linearly stable, but an unstable limit cycle at `sigma` bounds the region of attraction:
    /// disturbances with `beta0/beta_l < sigma` decay, larger ones do not.
    StableBelow {
        /// Threshold amplitude ratio (the lowest unstable limit cycle).
        sigma: f64,
    },
    /// Linearly unstable; the motion settles on the stable limit cycle `(sigma, w)`.
    StableLimitCycle {
        /// Amplitude ratio of the limit cycle.
        sigma: f64,
        /// Its frequency, rad/s.
        w: f64,
    },
    /// Linearly unstable and no stable limit cycle: the motion grows out of the search box.
    Divergent,
}

fn usable(lcs: &[LimitCycle]) -> Vec<&LimitCycle> {
    let mut v: Vec<&LimitCycle> = lcs
        .iter()
        .filter(|c| c.df_attracting && c.stability != Stability::Indeterminate)
        .collect();
    v.sort_by(|a, b| a.sigma.total_cmp(&b.sigma));
    v
}

/// The figure-11 verdict from the limit cycles and the linear (`sigma -> 0`) stability.
pub fn verdict(lcs: &[LimitCycle], linearly_stable: bool) -> Verdict {
    let v = usable(lcs);
    if linearly_stable {
        match v.iter().find(|c| c.stability == Stability::Unstable) {
            Some(c) => Verdict::StableBelow { sigma: c.sigma },
            None => Verdict::Stable,
        }
    } else {
        match v.iter().find(|c| c.stability == Stability::Stable) {
            Some(c) => Verdict::StableLimitCycle {
                sigma: c.sigma,
                w: c.w,
            },
            None => Verdict::Divergent,
        }
    }
}

/// Where a disturbance of amplitude ratio `sigma` goes, in the slowly-varying-amplitude picture.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Fate {
    /// Decays to the equilibrium.
    Decays,
    /// Settles on the stable limit cycle of amplitude ratio `sigma`.
    LimitCycle {
        /// The limit cycle's amplitude ratio.
        sigma: f64,
    },
    /// Grows out of the search box.
    Diverges,
}

/// The fate of amplitude `sigma`: between consecutive limit cycles the amplitude moves monotonically,
/// upward just above an unstable limit cycle (or above 0 when linearly unstable), downward otherwise.
pub fn fate(lcs: &[LimitCycle], linearly_stable: bool, sigma: f64) -> Fate {
    let v = usable(lcs);
    let k = v.iter().take_while(|c| c.sigma < sigma).count();
    let grows = if k == 0 {
        !linearly_stable
    } else {
        v[k - 1].stability == Stability::Unstable
    };
    if grows {
        match v.get(k) {
            Some(c) if c.stability == Stability::Stable => Fate::LimitCycle { sigma: c.sigma },
            _ => Fate::Diverges,
        }
    } else if k > 0 && v[k - 1].stability == Stability::Stable {
        Fate::LimitCycle {
            sigma: v[k - 1].sigma,
        }
    } else {
        Fate::Decays
    }
}

/// Limit cycles and verdict for one gain set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Case {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gain, s.
    pub a1: f64,
    /// Whether the linear loop (`sigma -> 0`, engine transfer function) is stable (linear.rs).
    pub linearly_stable: bool,
    /// The limit cycles.
    pub limit_cycles: LimitCycles,
    /// Figure-11 verdict.
    pub verdict: Verdict,
}

/// Limit cycles and verdict of the loop with plant `plant`, gains `a0`, `a1`; the linear verdict is
/// that of the loop with the linear engine `(xi, wn)` (the `sigma -> 0` limit of the engine's `N`).
pub fn case<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    plant: &Tf,
    xi: f64,
    wn: f64,
    a0: f64,
    a1: f64,
) -> Result<Case> {
    require_positive("a1", a1)?;
    let set = linear::stable_set(plant, &linear::LoopParams::new(xi, wn, a0)?);
    let linearly_stable = set.stable_a1.iter().any(|iv| iv.contains(a1));
    let lp = LinearPart::paper(plant, a0, a1);
    let limit_cycles = limit_cycles(table, &lp)?;
    let verdict = verdict(&limit_cycles.cycles, linearly_stable);
    Ok(Case {
        a0,
        a1,
        linearly_stable,
        limit_cycles,
        verdict,
    })
}

/// The figure-11 map over `(a1, sigma)` for one `a0`: `fates[i][j]` for `a1s[i]`, `sigmas[j]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RegionMap {
    /// Attitude gain.
    pub a0: f64,
    /// Rate gains (rows).
    pub a1s: Vec<f64>,
    /// Amplitude ratios (columns).
    pub sigmas: Vec<f64>,
    /// Fates.
    pub fates: Vec<Vec<Fate>>,
    /// Verdict per rate gain.
    pub verdicts: Vec<Verdict>,
}

/// Computes a [`RegionMap`] (parallel over `a1s`).
pub fn region_map<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    plant: &Tf,
    xi: f64,
    wn: f64,
    a0: f64,
    a1s: &[f64],
    sigmas: &[f64],
) -> Result<RegionMap> {
    use rayon::prelude::*;
    let rows = a1s
        .par_iter()
        .map(|&a1| {
            let c = case(table, plant, xi, wn, a0, a1)?;
            let f: Vec<Fate> = sigmas
                .iter()
                .map(|&s| fate(&c.limit_cycles.cycles, c.linearly_stable, s))
                .collect();
            Ok((f, c.verdict))
        })
        .collect::<Result<Vec<_>>>()?;
    let (fates, verdicts) = rows.into_iter().unzip();
    Ok(RegionMap {
        a0,
        a1s: a1s.to_vec(),
        sigmas: sigmas.to_vec(),
        fates,
        verdicts,
    })
}

// ---------------------------------------------------------------------------------------------
// Gain-phase overlay (figure 10)
// ---------------------------------------------------------------------------------------------

/// A point of the gain-phase plane (figures 9, 10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverlayPoint {
    /// Amplitude ratio (`None` on the `G` curve).
    pub sigma: Option<f64>,
    /// Frequency, rad/s.
    pub w: f64,
    /// Gain in dB: `20 log10 |G|` or `20 log10 (1/|N|)`.
    pub mag_db: f64,
    /// Phase in degrees: `arg G` (continuous in `w`), or `180 - psi_1` in [0, 360) (eq. (28)).
    pub phase_deg: f64,
}

/// A constant-`sigma` or constant-`w` line of the dimensioned `1/N` plot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OverlayLine {
    /// The constant value (`sigma`, or `w` in rad/s).
    pub constant: f64,
    /// Points (default branch of `N`).
    pub points: Vec<OverlayPoint>,
}

/// Figure-10 data: `G(jw)` with the `1/N` curves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Overlay {
    /// `G(jw)` at the given frequencies.
    pub g: Vec<OverlayPoint>,
    /// `1/N` at constant `w`, `sigma` varying.
    pub constant_w: Vec<OverlayLine>,
    /// `1/N` at constant `sigma`, `w` varying.
    pub constant_sigma: Vec<OverlayLine>,
}

fn inv_point<N: Nonlinearity + ?Sized>(nl: &N, sigma: f64, w: f64) -> Result<Option<OverlayPoint>> {
    let bs = nl.branches(sigma, w)?;
    Ok(bs.first().map(|d| OverlayPoint {
        sigma: Some(sigma),
        w,
        mag_db: -20.0 * d.n.norm().log10(),
        phase_deg: (180.0 - d.n.arg().to_degrees()).rem_euclid(360.0),
    }))
}

/// Gain-phase overlay of `G` (frequencies `ws`) and of `1/N` along `w in const_ws` (over `sigmas`) and
/// `sigma in const_sigmas` (over `ws`).
pub fn overlay<N: Nonlinearity + ?Sized>(
    nl: &N,
    lp: &LinearPart,
    ws: &[f64],
    sigmas: &[f64],
    const_ws: &[f64],
    const_sigmas: &[f64],
) -> Result<Overlay> {
    let f = lp.transfer_function();
    Tf::new(f.num.clone(), f.den.clone())?;
    let f = f.factored();
    let g = ws
        .iter()
        .map(|&w| OverlayPoint {
            sigma: None,
            w,
            mag_db: 20.0 * lp.g(w).norm().log10(),
            phase_deg: f.phase(w).to_degrees(),
        })
        .collect();
    let mut constant_w = Vec::new();
    for &w in const_ws {
        let mut pts = Vec::new();
        for &s in sigmas {
            pts.extend(inv_point(nl, s, w)?);
        }
        constant_w.push(OverlayLine {
            constant: w,
            points: pts,
        });
    }
    let mut constant_sigma = Vec::new();
    for &s in const_sigmas {
        let mut pts = Vec::new();
        for &w in ws {
            pts.extend(inv_point(nl, s, w)?);
        }
        constant_sigma.push(OverlayLine {
            constant: s,
            points: pts,
        });
    }
    Ok(Overlay {
        g,
        constant_w,
        constant_sigma,
    })
}

// ---------------------------------------------------------------------------------------------
// Stability boundaries (figures 12, 13): pseudo-arclength continuation in (sigma, w, a1)
// ---------------------------------------------------------------------------------------------

/// Knobs of the boundary continuation (one place).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationOptions {
    /// Largest rate gain traced, s (figures 12-13 go to 80).
    pub a1_max: f64,
    /// Rate gains at which the global search seeds branches (uniform in `(0, a1_max]`), besides the
    /// linear crossings.
    pub n_seeds: usize,
    /// Largest arclength step in `(ln sigma, ln w, a1/10)`.
    pub h_max: f64,
    /// Smallest step before a branch is declared stalled.
    pub h_min: f64,
    /// Points per branch before it is cut.
    pub max_points: usize,
    /// Below this `sigma` a branch is closed onto the linear boundary (`sigma -> 0`).
    pub sigma_floor: f64,
}

impl Default for ContinuationOptions {
    fn default() -> Self {
        ContinuationOptions {
            a1_max: 80.0,
            n_seeds: 10,
            h_max: 0.1,
            h_min: 1e-5,
            max_points: 3000,
            sigma_floor: 2e-3,
        }
    }
}

/// One traced point of a boundary curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurvePoint {
    /// Rate gain, s.
    pub a1: f64,
    /// Amplitude ratio.
    pub sigma: f64,
    /// Frequency, rad/s.
    pub w: f64,
    /// Limit-cycle stability at fixed `a1` (Jacobian sign).
    pub stability: Stability,
    /// Describing-function branch.
    pub branch: String,
    /// `|Q|` (log form of eq. (28)) at the point.
    pub residual: f64,
}

/// How a traced branch ends.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum BranchEnd {
    /// At `sigma -> 0`, on the linear boundary at rate gain `a1`.
    Linear {
        /// The rate gain reached.
        a1: f64,
    },
    /// At the edge of the search box (`sigma_max`, `w` range, `a1` in `(0, a1_max]`).
    SearchBox,
    /// The branch closes on itself.
    Closed,
    /// The describing-function branch ends (its steady state disappears).
    BranchLost,
    /// `N` jumps here (the default engine branch switches between coexisting steady states, see
    /// the module docs); the continuation does not jump between solutions.
    Jump,
    /// The step size fell below `h_min` (reported, not hidden).
    Stalled,
    /// `max_points` reached.
    MaxPoints,
}

/// A traced branch: points in order along the curve.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Branch {
    /// The points.
    pub points: Vec<CurvePoint>,
    /// How the first point ends the branch.
    pub start: BranchEnd,
    /// How the last point ends it.
    pub end: BranchEnd,
}

/// The curves of figures 12-13 for one `(xi, a0, wn)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoundaryCurves {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Traced branches.
    pub branches: Vec<Branch>,
    /// The linear crossings `a1` in `(0, a1_max]` (linear.rs), where curves meet `sigma = 0`.
    pub linear_a1: Vec<f64>,
}

const A_SCALE: f64 = 10.0;

/// `F(y)`, `y = (ln sigma, ln w, a1/A_SCALE)`, and its 2x3 Jacobian (forward differences in the first
/// two, exact in `a1`).
struct Cont<'a, N: Nonlinearity + ?Sized> {
    tr: Tracker<'a, N>,
    base: &'a LinearPart,
}

impl<N: Nonlinearity + ?Sized> Cont<'_, N> {
    fn lp(&self, alpha: f64) -> LinearPart {
        self.base.with_gain(alpha * A_SCALE)
    }
    fn f(&mut self, y: [f64; 3]) -> Result<Option<Complex64>> {
        let lp = self.lp(y[2]);
        self.tr.q(&lp, y[0].exp(), y[1].exp())
    }
    fn jac(&self, y: [f64; 3], f0: Complex64) -> Result<Option<[Complex64; 3]>> {
        let lp = self.lp(y[2]);
        let (s, w) = (y[0].exp(), y[1].exp());
        let h: f64 = 1e-7;
        let (Some(qs), Some(qw)) = (
            self.tr.dq(&lp, s, w, f0, 0, h)?,
            self.tr.dq(&lp, s, w, f0, 1, h)?,
        ) else {
            return Ok(None);
        };
        let qa = lp.dlng_dk(lp.k, w) * A_SCALE;
        Ok(Some([qs, qw, qa]))
    }
}

fn tangent(j: &[Complex64; 3]) -> [f64; 3] {
    let r1 = [j[0].re, j[1].re, j[2].re];
    let r2 = [j[0].im, j[1].im, j[2].im];
    let t = [
        r1[1] * r2[2] - r1[2] * r2[1],
        r1[2] * r2[0] - r1[0] * r2[2],
        r1[0] * r2[1] - r1[1] * r2[0],
    ];
    let n = (t[0] * t[0] + t[1] * t[1] + t[2] * t[2]).sqrt();
    [t[0] / n, t[1] / n, t[2] / n]
}

fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    if d == 0.0 || !d.is_finite() {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for r in 0..3 {
            mk[r][k] = b[r];
        }
        *xk = det(&mk) / d;
    }
    Some(x)
}

fn point_of(y: [f64; 3], j: &[Complex64; 3], label: &str, res: f64) -> CurvePoint {
    let det = j[0].re * j[1].im - j[0].im * j[1].re;
    CurvePoint {
        a1: y[2] * A_SCALE,
        sigma: y[0].exp(),
        w: y[1].exp(),
        stability: classify(det, j[0].norm() * j[1].norm()),
        branch: label.to_string(),
        residual: res,
    }
}

/// A corrected point, its Jacobian and the iterations taken.
type Corrected = ([f64; 3], [Complex64; 3], usize);

/// Corrector: Newton on `[F(y); t . (y - yp)] = 0`, or with `fixed = Some(k)` on `F = 0` with `y_k`
/// held. Returns the converged point, its Jacobian and iterations.
fn correct<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    mut y: [f64; 3],
    t: [f64; 3],
    fixed: Option<usize>,
) -> Result<Option<Corrected>> {
    let yp = y;
    let mut prev = f64::INFINITY;
    for it in 0..10 {
        let Some(f) = c.f(y)? else { return Ok(None) };
        if it >= 2 && f.norm() > 0.5 * prev {
            return Ok(None); // not converging: let the caller shorten the step
        }
        prev = f.norm();
        let Some(j) = c.jac(y, f)? else {
            return Ok(None);
        };
        if f.norm() < NEWTON_TOL {
            return Ok(Some((y, j, it)));
        }
        let last = match fixed {
            Some(k) => {
                let mut e = [0.0; 3];
                e[k] = 1.0;
                (e, 0.0)
            }
            None => (
                t,
                t[0] * (y[0] - yp[0]) + t[1] * (y[1] - yp[1]) + t[2] * (y[2] - yp[2]),
            ),
        };
        let m = [
            [j[0].re, j[1].re, j[2].re],
            [j[0].im, j[1].im, j[2].im],
            last.0,
        ];
        let Some(dy) = solve3(m, [-f.re, -f.im, -last.1]) else {
            return Ok(None);
        };
        for k in 0..3 {
            y[k] += dy[k];
        }
        if dy.iter().map(|x| x.abs()).fold(0.0, f64::max) > 0.5 {
            return Ok(None);
        }
    }
    Ok(None)
}

struct TraceCtx<'a> {
    bx: &'a SearchBox,
    opts: &'a ContinuationOptions,
}

/// Traces one direction from a converged point; returns points (excluding the start) and the end.
fn trace_dir<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    ctx: &TraceCtx<'_>,
    y0: [f64; 3],
    j0: [Complex64; 3],
    dir: f64,
    start_label: &str,
) -> Result<(Vec<CurvePoint>, BranchEnd)> {
    let mut out = Vec::new();
    let (mut y, mut j) = (y0, j0);
    let mut t = tangent(&j);
    t = [t[0] * dir, t[1] * dir, t[2] * dir];
    let mut h = ctx.opts.h_max * 0.25;
    c.tr.label = start_label.to_string();
    let a_max = ctx.opts.a1_max / A_SCALE;
    loop {
        if out.len() >= ctx.opts.max_points {
            return Ok((out, BranchEnd::MaxPoints));
        }
        let saved = (c.tr.label.clone(), c.tr.n_ref);
        let yp = [y[0] + h * t[0], y[1] + h * t[1], y[2] + h * t[2]];
        let res = correct(c, yp, t, None)?;
        let ok = res.filter(|(yn, _, _)| {
            let d: f64 = (0..3).map(|k| (yn[k] - y[k]).powi(2)).sum::<f64>().sqrt();
            d <= 2.0 * h
        });
        let Some((yn, jn, its)) = ok else {
            c.tr.label = saved.0.clone();
            c.tr.n_ref = saved.1;
            if let Some(end) = label_end(c, y, t, h)? {
                return Ok((out, end));
            }
            h *= 0.5;
            if h < ctx.opts.h_min {
                // distinguish a describing-function branch that ends, or jumps, from a stall
                let d = 10.0 * ctx.opts.h_min;
                let yd = [y[0] + d * t[0], y[1] + d * t[1], y[2] + d * t[2]];
                let jn = j.iter().map(|z| z.norm()).fold(0.0, f64::max);
                let end = match c.f(yd)? {
                    None => BranchEnd::BranchLost,
                    Some(f) if f.norm() > 100.0 * d * jn => BranchEnd::Jump,
                    Some(_) => BranchEnd::Stalled,
                };
                return Ok((out, end));
            }
            continue;
        };
        let (s, w, a) = (yn[0].exp(), yn[1].exp(), yn[2]);
        if s > ctx.bx.sigma_max || w < ctx.bx.w_min || w > ctx.bx.w_max || a > a_max || a <= 0.0 {
            return Ok((out, BranchEnd::SearchBox));
        }
        if s < ctx.opts.sigma_floor {
            // close onto sigma -> 0: hold sigma at a tiny value, solve for (w, a1)
            let yl = [(1e-9f64).ln(), yn[1], yn[2]];
            if let Some((yl, jl, _)) = correct(c, yl, t, Some(0))? {
                let f = c.f(yl)?.map_or(f64::NAN, |f| f.norm());
                let label = c.tr.label.clone();
                out.push(point_of(yn, &jn, &label, 0.0));
                out.push(point_of(yl, &jl, &label, f));
                return Ok((
                    out,
                    BranchEnd::Linear {
                        a1: yl[2] * A_SCALE,
                    },
                ));
            }
            return Ok((out, BranchEnd::Stalled));
        }
        let f = c.f(yn)?.map_or(f64::NAN, |f| f.norm());
        let label = c.tr.label.clone();
        out.push(point_of(yn, &jn, &label, f));
        let mut tn = tangent(&jn);
        if tn[0] * t[0] + tn[1] * t[1] + tn[2] * t[2] < 0.0 {
            tn = [-tn[0], -tn[1], -tn[2]];
        }
        y = yn;
        j = jn;
        t = tn;
        if its <= 3 {
            h = (h * 1.5).min(ctx.opts.h_max);
        }
        let d0: f64 = (0..3).map(|k| (y[k] - y0[k]).powi(2)).sum::<f64>().sqrt();
        if out.len() > 8 && d0 < 1.5 * h {
            return Ok((out, BranchEnd::Closed));
        }
    }
}

/// After a failed step of length `h` from `y` along `t`: if the tracked label is missing at the
/// predictor, locate where it ends by bisection (to `h/2^14`) and, if `Q` jumps there, end the branch
/// (`Jump`; `BranchLost` if nothing exists beyond). `None`: no label end, or a continuous seam.
fn label_end<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    y: [f64; 3],
    t: [f64; 3],
    h: f64,
) -> Result<Option<BranchEnd>> {
    let at = |s: f64| [y[0] + s * t[0], y[1] + s * t[1], y[2] + s * t[2]];
    let has = |c: &Cont<'_, N>, s: f64| -> Result<bool> {
        let p = at(s);
        Ok(c.tr
            .nl
            .branches(p[0].exp(), p[1].exp())?
            .iter()
            .any(|b| b.branch == c.tr.label))
    };
    if has(c, h)? {
        return Ok(None);
    }
    let (mut lo, mut hi) = (0.0, h);
    for _ in 0..14 {
        let mid = 0.5 * (lo + hi);
        if has(c, mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (pl, ph) = (at(lo), at(hi));
    let lp = c.lp(pl[2]);
    let q_lo = c.tr.q_same(&lp, pl[0].exp(), pl[1].exp())?;
    let lp = c.lp(ph[2]);
    let q_hi = c.tr.q_peek_any(&lp, ph[0].exp(), ph[1].exp())?;
    Ok(match (q_lo, q_hi) {
        (_, None) => Some(BranchEnd::BranchLost),
        (Some(a), Some(b)) => {
            let d = Complex64::new(a.re - b.re, wrap(a.im - b.im)).norm();
            (d > 1e-3).then_some(BranchEnd::Jump)
        }
        (None, Some(_)) => None,
    })
}

fn trace_both<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    ctx: &TraceCtx<'_>,
    y0: [f64; 3],
    j0: [Complex64; 3],
) -> Result<Branch> {
    let label = c.tr.label.clone();
    let n_ref = c.tr.n_ref;
    let f0 = c.f(y0)?.map_or(f64::NAN, |f| f.norm());
    let p0 = point_of(y0, &j0, &label, f0);
    let (fwd, end) = trace_dir(c, ctx, y0, j0, 1.0, &label)?;
    if end == BranchEnd::Closed {
        let mut pts = vec![p0];
        pts.extend(fwd);
        return Ok(Branch {
            points: pts,
            start: BranchEnd::Closed,
            end,
        });
    }
    c.tr.n_ref = n_ref;
    let (bwd, start) = trace_dir(c, ctx, y0, j0, -1.0, &label)?;
    let mut pts: Vec<CurvePoint> = bwd.into_iter().rev().collect();
    pts.push(p0);
    pts.extend(fwd);
    Ok(Branch {
        points: pts,
        start,
        end,
    })
}

fn on_branch(b: &Branch, a1: f64, sigma: f64, w: f64) -> bool {
    b.points.windows(2).any(|p| {
        let (p0, p1) = (&p[0], &p[1]);
        let (lo, hi) = (p0.a1.min(p1.a1), p0.a1.max(p1.a1));
        if a1 < lo - 1e-9 || a1 > hi + 1e-9 {
            return false;
        }
        let r = if hi > lo {
            (a1 - p0.a1) / (p1.a1 - p0.a1)
        } else {
            0.5
        };
        let ls = p0.sigma.ln() + r * (p1.sigma.ln() - p0.sigma.ln());
        let lw = p0.w.ln() + r * (p1.w.ln() - p0.w.ln());
        (ls - sigma.ln()).abs() < 0.03 && (lw - w.ln()).abs() < 0.03
    })
}

/// The boundary curves of figures 12-13 for one `(xi, a0, wn)` and the table of `N` for that `wn`.
///
/// Seeds: each linear crossing `a1` (continued from `sigma = sigma_floor`) and every limit cycle the
/// global search finds at `n_seeds` rate gains that does not already lie on a traced branch. Each seed
/// is traced both ways by pseudo-arclength continuation, which follows folds in `a1`.
pub fn boundary_curves<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    plant: &Tf,
    xi: f64,
    a0: f64,
    wn: f64,
    opts: &ContinuationOptions,
) -> Result<BoundaryCurves> {
    require_positive("a1-max", opts.a1_max)?;
    let cr = linear::crossings(plant, &linear::LoopParams::new(xi, wn, a0)?);
    let (branches, linear_a1) =
        boundary_branches(table, &LinearPart::paper(plant, a0, 0.0), &cr, opts)?;
    Ok(BoundaryCurves {
        xi,
        a0,
        wn,
        branches,
        linear_a1,
    })
}

/// The boundary branches `sigma(k)` of any loop along its gain `k` (`base` at any gain; `opts.a1_max`
/// is the largest gain traced): seeds at the linear crossings `cr` of the loop with the
/// nonlinearity's small-signal linearisation (continued from `sigma = sigma_floor`), and every limit
/// cycle the global search finds at `n_seeds` gains that does not already lie on a traced branch;
/// each traced both ways by pseudo-arclength continuation. Returns the branches and the crossing
/// gains in `(0, a1_max]`.
pub fn boundary_branches<N: Nonlinearity + ?Sized>(
    table: &DfTable<'_, N>,
    base: &LinearPart,
    cr: &[linear::Crossing],
    opts: &ContinuationOptions,
) -> Result<(Vec<Branch>, Vec<f64>)> {
    require_positive("a1-max", opts.a1_max)?;
    let bx = *table.search_box();
    let ctx = TraceCtx { bx: &bx, opts };
    let linear_a1: Vec<f64> = cr
        .iter()
        .filter(|c| c.a1 <= opts.a1_max && c.w.is_finite() && c.w > 0.0)
        .map(|c| c.a1)
        .collect();
    let mut branches: Vec<Branch> = Vec::new();
    let mk = |label: &str, n_ref: Complex64| Cont {
        tr: Tracker {
            nl: table.nl,
            label: label.to_string(),
            n_ref,
        },
        base,
    };
    // seeds on the linear boundary
    for c in cr
        .iter()
        .filter(|c| c.a1 <= opts.a1_max && c.w >= bx.w_min && c.w <= bx.w_max)
    {
        let s0 = 2.0 * opts.sigma_floor;
        let Some(d) = table.nl.branches(s0, c.w)?.into_iter().next() else {
            continue;
        };
        if branches.iter().any(|b| {
            matches!(b.start, BranchEnd::Linear{a1} if (a1 - c.a1).abs() < 1e-6 * c.a1)
                || matches!(b.end, BranchEnd::Linear{a1} if (a1 - c.a1).abs() < 1e-6 * c.a1)
        }) {
            continue;
        }
        let mut cont = mk(&d.branch, d.n);
        let y = [s0.ln(), c.w.ln(), c.a1 / A_SCALE];
        if let Some((y, j, _)) = correct(&mut cont, y, [0.0; 3], Some(0))? {
            branches.push(trace_both(&mut cont, &ctx, y, j)?);
        }
    }
    // seeds from the global search
    for k in 0..opts.n_seeds {
        let a1 = opts.a1_max * (k as f64 + 0.5) / opts.n_seeds as f64;
        let lp = base.with_gain(a1);
        for (sigma, w, tr) in find_roots(table, &lp)?.0 {
            if branches.iter().any(|b| on_branch(b, a1, sigma, w)) {
                continue;
            }
            let mut cont = mk(&tr.label, tr.n_ref);
            let y = [sigma.ln(), w.ln(), a1 / A_SCALE];
            if let Some((y, j, _)) = correct(&mut cont, y, [0.0; 3], Some(2))? {
                branches.push(trace_both(&mut cont, &ctx, y, j)?);
            }
        }
    }
    Ok((branches, linear_a1))
}

/// Figures 12-13 for every `(a0, wn)`: one table of `N` per `wn` (built by `make_nl(wn)`), then the
/// curves for each pair, in parallel (rayon); the result, ordered `wn` outer and `a0` inner, does
/// not depend on the number of threads. `progress` is called once per finished pair.
#[allow(clippy::too_many_arguments)] // the problem (nonlinearity, plant, xi, gains) and the knobs
pub fn boundaries<N, F>(
    make_nl: F,
    plant: &Tf,
    xi: f64,
    a0s: &[f64],
    wns: &[f64],
    bx: SearchBox,
    opts: &ContinuationOptions,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<BoundaryCurves>>
where
    N: Nonlinearity + Send,
    F: Fn(f64) -> Result<N> + Sync,
{
    use rayon::prelude::*;
    let nls = wns
        .iter()
        .map(|&wn| make_nl(wn))
        .collect::<Result<Vec<N>>>()?;
    let tables = nls
        .par_iter()
        .map(|nl| DfTable::new(nl, bx))
        .collect::<Result<Vec<_>>>()?;
    let pairs: Vec<(usize, f64)> = (0..wns.len())
        .flat_map(|i| a0s.iter().map(move |&a0| (i, a0)))
        .collect();
    pairs
        .par_iter()
        .map(|&(i, a0)| {
            let r = boundary_curves(&tables[i], plant, xi, a0, wns[i], opts);
            progress();
            r
        })
        .collect()
}

// ---------------------------------------------------------------------------------------------
// The engine with stops (describing.rs)
// ---------------------------------------------------------------------------------------------

/// Where the default engine branch is the linear response with `sigma A` at least this (`A` the
/// engine's linear amplitude ratio, grazing at `sigma A = 1`), [`EngineDf`] also looks for the
/// attracting impacting steady states that coexist with it in the jump band.
pub const JUMP_SCAN: f64 = 0.85;

/// The paper's nonlinearity: the control engine with stops followed by `gamma = sin(beta)`
/// ([`crate::describing`], eqs. (7)-(17)), dimensioned by `wn` (`Omega = w/wn`, eq. (10)).
///
/// With `every_branch = false` (the default of [`EngineDf::new`]) the default, attracting steady
/// state of [`crate::describing::describing_function`] is used (about 4 us a value), and, where that
/// is the linear response with `sigma A >= JUMP_SCAN` ([`JUMP_SCAN`]), also the attracting dwell and
/// single-touch states that coexist with it in the jump band ([`crate::actuator::impacting_attractors`],
/// a few microseconds more); with `true`
/// every coexisting steady state ([`crate::describing::all_branches`], about 0.3 ms a value) is a
/// branch, attracting ones first, mirror images (equal `N`) listed once. Where the engine has no
/// period-one steady state (thin windows next to grazing; the actuator reports
/// [`Error::NoConvergence`]) there is no describing function and no branch: continuation ends there
/// with [`BranchEnd::BranchLost`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineDf {
    /// Engine damping ratio, in (0, 1).
    pub xi: f64,
    /// Engine natural frequency, rad/s.
    pub wn: f64,
    /// Stop angle `beta_l`, degrees in (0, 90] (default 90).
    pub beta_limit_deg: f64,
    /// Use every coexisting steady state, not only the default one.
    pub every_branch: bool,
}

impl EngineDf {
    /// The default-branch engine describing function; checks the parameters.
    pub fn new(xi: f64, wn: f64, beta_limit_deg: f64) -> Result<Self> {
        crate::error::require_open("xi", xi, 0.0, 1.0)?;
        require_positive("wn", wn)?;
        crate::error::require_open_closed("beta-limit", beta_limit_deg, 0.0, 90.0)?;
        Ok(EngineDf {
            xi,
            wn,
            beta_limit_deg,
            every_branch: false,
        })
    }
    /// The same with every coexisting branch.
    pub fn with_every_branch(self) -> Self {
        EngineDf {
            every_branch: true,
            ..self
        }
    }
    fn state(
        &self,
        sigma: f64,
        w: f64,
        branch: &str,
    ) -> Result<Option<crate::actuator::SteadyState>> {
        use crate::actuator::{all_steady_states, steady_state, EngineParams};
        let p = EngineParams::new(self.xi, w / self.wn, sigma)?;
        let default = if self.every_branch {
            None
        } else {
            Some(steady_state(&p)?)
        };
        match default {
            Some(st) if st.branch == branch => Ok(Some(st)),
            _ => Ok(all_steady_states(&p)?
                .into_iter()
                .find(|s| s.branch == branch)),
        }
    }
}

impl Nonlinearity for EngineDf {
    fn branches(&self, sigma: f64, w: f64) -> Result<Vec<DfPoint>> {
        use crate::actuator::{impacting_attractors, EngineParams};
        use crate::describing::{all_branches, describing_function, of_state};
        let om = w / self.wn;
        let to = |d: crate::describing::DescribingFunction| DfPoint {
            n: d.n(),
            branch: d.branch,
            attracting: d.attracting,
        };
        if !self.every_branch {
            return match describing_function(self.xi, om, sigma, self.beta_limit_deg) {
                Ok(d) => {
                    let first = to(d);
                    if first.branch != "linear"
                        || sigma * EngineParams::new(self.xi, om, sigma)?.linear_amplitude()
                            < JUMP_SCAN
                    {
                        return Ok(vec![first]);
                    }
                    // Close below grazing the linear response may coexist with an attracting
                    // impacting one (the jump band): those are branches too.
                    let mut out = vec![first];
                    let ep = EngineParams::new(self.xi, om, sigma)?;
                    for st in impacting_attractors(&ep)? {
                        let p = to(of_state(&st, self.beta_limit_deg)?);
                        if p.attracting
                            && !out
                                .iter()
                                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
                        {
                            out.push(p);
                        }
                    }
                    Ok(out)
                }
                // No period-one steady state (thin windows next to grazing where the response has a
                // longer period): the describing function does not exist there, which is "no branch".
                Err(Error::NoConvergence {
                    solver: "actuator steady state",
                    ..
                }) => Ok(Vec::new()),
                Err(e) => Err(e),
            };
        }
        let mut all = all_branches(self.xi, om, sigma, self.beta_limit_deg)?;
        all.sort_by_key(|d| (!(d.attracting && d.paper_branch), !d.attracting));
        let mut out: Vec<DfPoint> = Vec::with_capacity(all.len());
        for d in all {
            let p = to(d);
            if !out
                .iter()
                .any(|o| (o.n - p.n).norm() <= 1e-12 * p.n.norm().max(1e-300))
            {
                out.push(p);
            }
        }
        Ok(out)
    }
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        branch: &str,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
        match self.state(sigma, w, branch) {
            Ok(Some(st)) => Ok(Some(
                crate::describing::harmonics(&st, self.beta_limit_deg, k_max)?.amplitudes,
            )),
            Ok(None) | Err(Error::NoConvergence { .. }) => Ok(None),
            Err(e) => Err(e),
        }
    }
    fn beta_limit_rad(&self) -> f64 {
        self.beta_limit_deg.to_radians()
    }
}
