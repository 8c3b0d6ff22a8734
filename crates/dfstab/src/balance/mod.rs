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
//! No `a1` is linearly stable for this `a0`, `wn` ([`crate::linear`]). With [`crate::describing::EngineDf`]:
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
//!   touching branch is searched too, see [`crate::describing::EngineDf`]). Between the two there can be a gap where
//!   neither branch has a root (at `xi = 0.4`, `wn = 3`, `a0 = 20`: `a1` about 40.5-41.8, where the
//!   simulation oscillates with `sigma` about 0.75). The continuation
//!   uses difference quotients on one labelled branch only and ends a curve at a jump
//!   ([`BranchEnd::Jump`]); a curve on the other side is traced from its own seed.
//! * **Cost of N.** The engine's default `N` costs about 4 us a value, but near grazing it falls back
//!   to the full steady-state search (about 0.3-1 ms); curves that follow `sigma A ~ 1` are dominated by
//!   those evaluations.
//! * **Degenerate stability.** Where `det` vanishes (a fold of the limit-cycle curve in `a1`), the
//!   classification is [`Stability::Indeterminate`].
//! * **Domain edges.** Where `N` is defined only from an amplitude up (the relay with hysteresis:
//!   `A >= h`, [`crate::nonlinearity::Nonlinearity::domain_edge`]), the balance can have its
//!   solution on the edge itself (around an integrator: `A = h` exactly, with `dN/dA` infinite
//!   there). The grid has no cell below the edge and Newton's steps would leave the domain, so the
//!   search also solves the balance along the edge; the Jacobian's `sigma` derivative there is
//!   one-sided.
//! * **Zero small-signal gain.** For a dead zone or a backlash with a gap, small motions leave the
//!   loop open: the linear verdict is whether they come to rest
//!   ([`crate::linear::small_motions_rest`]: a simple integrator holds them at rest), so such a
//!   loop with an unstable cycle is [`Verdict::StableBelow`] it.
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
use crate::labels::{BranchKind, BranchLabel, DfPoint};
use crate::linear;
use crate::nonlinearity::Nonlinearity;
use crate::poly::Poly;
use crate::tf::Tf;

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
            branch: BranchLabel::of(if sigma <= 1.0 {
                BranchKind::Linear
            } else {
                BranchKind::Saturated
            }),
            attracting: true,
        }])
    }
    fn harmonics(
        &self,
        sigma: f64,
        w: f64,
        _b: &BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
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
            branch: BranchLabel::of(BranchKind::Static(crate::labels::StaticKind::Relay)),
            attracting: true,
        }])
    }
    fn harmonics(
        &self,
        _s: f64,
        _w: f64,
        _b: &BranchLabel,
        k_max: usize,
    ) -> Result<Option<Vec<f64>>> {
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
        // The grid is log-spaced: ends far from 1 underflow or overflow on the way.
        for (name, v) in [
            ("amplitude range (sigma-min)", self.sigma_min),
            ("amplitude range (sigma-max)", self.sigma_max),
            ("frequency range (w-min)", self.w_min),
            ("frequency range (w-max)", self.w_max),
        ] {
            if !(1e-150..=1e150).contains(&v) {
                return Err(Error::invalid(
                    name,
                    v,
                    "must be in [1e-150, 1e150] (for a loop file: the nonlinearity's limit, level or gap, or L's poles, are outside the supported range)",
                ));
            }
        }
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
    pub(crate) fn ws(&self) -> Vec<f64> {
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
    /// Node `i * n_w + j` holds the branches at `(sigmas[i], ws[j])`.
    values: crate::nonlinearity::DfGrid,
    /// Interned labels: `ids[p]` is the index in `labels` of `values.points()[p].branch`.
    ids: Vec<u32>,
    labels: Vec<BranchLabel>,
}

impl<'a, N: Nonlinearity + ?Sized> DfTable<'a, N> {
    /// Tabulates `nl` on the grid of `bx` (in parallel).
    pub fn new(nl: &'a N, bx: SearchBox) -> Result<Self> {
        bx.validate()?;
        let sigmas = bx.sigmas();
        let ws = bx.ws();
        let values = nl.tabulate(&sigmas, &ws)?;
        // Labels in order of first appearance, then every point's id.
        let mut labels: Vec<BranchLabel> = Vec::new();
        let ids = values
            .points()
            .iter()
            .map(|d| match labels.iter().position(|l| *l == d.branch) {
                Some(k) => k as u32,
                None => {
                    labels.push(d.branch);
                    (labels.len() - 1) as u32
                }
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
    /// The branches at node `c`.
    fn node(&self, c: usize) -> &[DfPoint] {
        self.values.node(c)
    }
    /// The label ids of the branches at node `c`.
    fn ids_at(&self, c: usize) -> &[u32] {
        let o = self.values.offset(c);
        &self.ids[o..o + self.values.node(c).len()]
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
///
/// A pure delay `tau` ([`LinearPart::delay`]) multiplies `G` by the exact `e^{-s tau}`: harmonic
/// balance then solves `1 + N G(jw) e^{-j w tau} = 0`. With `tau = 0` nothing is multiplied, so
/// every result is bit for bit that of the undelayed loop.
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
    /// A pure delay `tau >= 0` in the loop, s (0: none). Checked by
    /// [`crate::feedback::Loop::with_delay`] ([`crate::delay::check_delay`]).
    pub delay: f64,
}

impl LinearPart {
    /// The paper's `G(s) = (a0 + a1 s) P(s)`, `P = A/C` the plant (eq. (24)); the gain is `a1`.
    pub fn paper(plant: &Tf, a0: f64, a1: f64) -> Self {
        LinearPart {
            p0: Poly::constant(a0),
            p1: Poly::monomial(1.0, 1),
            tf: plant.clone(),
            k: a1,
            delay: 0.0,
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
            delay: 0.0,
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
    /// The same linear part with a delay `tau` (s; not checked here, see [`LinearPart::delay`]).
    pub fn with_delay(&self, tau: f64) -> Self {
        LinearPart {
            delay: tau,
            ..self.clone()
        }
    }
    /// `G(jw)` at gain `k`, times `e^{-j w tau}` when there is a delay.
    pub(crate) fn g_at(&self, k: f64, w: f64) -> Complex64 {
        let g = (self.p0.eval_jw(w) + self.p1.eval_jw(w) * k) * self.tf.eval_jw(w);
        if self.delay > 0.0 {
            g * Complex64::from_polar(1.0, -w * self.delay)
        } else {
            g
        }
    }
    /// `G(s)` at a complex `s`, times `e^{-s tau}` when there is a delay.
    pub(crate) fn g_c(&self, s: Complex64) -> Complex64 {
        let g = (self.p1.eval_c(s) * self.k + self.p0.eval_c(s)) * self.tf.eval_c(s);
        if self.delay > 0.0 {
            g * (-s * self.delay).exp()
        } else {
            g
        }
    }
    /// `d ln G / dk` at `s = jw` and gain `k`: `p1/(p0 + k p1)`.
    pub(crate) fn dlng_dk(&self, k: f64, w: f64) -> Complex64 {
        let p1 = self.p1.eval_jw(w);
        p1 / (p1 * k + self.p0.eval_jw(w))
    }
    /// The rational part of `G` as one transfer function (without the delay's `e^{-s tau}`).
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
    pub branch: BranchLabel,
    /// Whether the nonlinearity's steady state on that branch attracts.
    pub df_attracting: bool,
    /// `|1 + N G(jw)|`.
    pub residual: f64,
    /// `det d(Re Q, Im Q)/d(sigma, w)`, 1/(rad/s).
    pub jacobian_det: f64,
    /// `max_{k=2..9} |gamma_k G(jkw)| / |gamma_1 G(jw)|`, when the harmonics are known.
    pub harmonic_ratio: Option<f64>,
    /// The mean of the element's input over the cycle (the dual-input balance of
    /// [`biased_limit_cycles`]); 0 for a symmetric cycle.
    #[serde(default)]
    pub bias: f64,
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

mod biased;
mod continuation;
mod overlay;
mod regions;
mod rows;
mod search;
mod stability;

pub use biased::{biased_limit_cycles, BiasedCycle, BIAS_POINTS};
pub use continuation::{
    boundaries, boundary_branches, boundary_curves, seed_gains, BoundaryCurves, Branch, BranchEnd,
    ContinuationOptions, CurvePoint,
};
pub use overlay::{overlay, Overlay, OverlayLine, OverlayPoint};
pub use regions::{case, fate, region_map, verdict, Case, Fate, RegionMap, Verdict};
pub use rows::{LimitCycleRow, VerdictKind, VerdictRow};
pub use search::{brute_force_limit_cycles, limit_cycles};
pub use stability::growth_rate;
// Shared by the sibling modules through `use super::*`.
#[allow(unused_imports)]
use {continuation::*, search::*, stability::*};
