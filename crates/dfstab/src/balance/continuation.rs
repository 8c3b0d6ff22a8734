//! The stability boundaries of figures 12-13: pseudo-arclength continuation of limit cycles in
//! `(ln sigma, ln w, gain)`, seeded at the linear crossings and by the global search.

use super::*;
use crate::arclength::{follow, Arclength, Flow, Step, StepControl};

/// Knobs of the boundary continuation (one place).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContinuationOptions {
    /// Largest rate gain traced, s (figures 12-13 go to 80).
    pub a1_max: f64,
    /// Rate gains at which the global search seeds branches per range (uniform in `(0, a1_max]`,
    /// and, for `a1_max` above [`ContinuationOptions::seed_range`], in every range of
    /// [`seed_gains`]), besides the linear crossings.
    pub n_seeds: usize,
    /// The smallest seeding range: above it, the seeds of `(0, seed_range]` and of every tenth of
    /// `a1_max` down to it are kept, so that a larger `a1_max` seeds every gain a smaller one does
    /// (figures 12-13 go to 80).
    #[serde(default = "default_seed_range")]
    pub seed_range: f64,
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
            seed_range: default_seed_range(),
            h_max: 0.1,
            h_min: 1e-5,
            max_points: 3000,
            sigma_floor: 2e-3,
        }
    }
}

fn default_seed_range() -> f64 {
    80.0
}

/// The gains at which [`boundary_branches`] seeds the global search, in the order searched:
/// `n_seeds` uniform in `(0, a1_max]` when `a1_max <= seed_range`; above it, the same uniform
/// seeds in `(0, seed_range]`, then in `(0, a1_max / 10^j]` for every `j` with
/// `a1_max / 10^j > seed_range` (from the smallest such range up), then in `(0, a1_max]`.
///
/// Why: `boundaries --a0 20 --wn 2` found two branches with `--a1-max 80`, one from 1000 to 6500
/// and none from 7000 up, because ten seeds uniform over `(0, 7000]` all lie far above the rate
/// gains (10-80) where its limit cycles are. With these seeds every `a1_max >= seed_range` seeds
/// the gains of `seed_range` and of each decade in between, so a larger range finds what a smaller
/// one finds (`tests/balance_regressions.rs`).
pub fn seed_gains(opts: &ContinuationOptions) -> Vec<f64> {
    let n = opts.n_seeds;
    let uniform = |r: f64| (0..n).map(move |k| r * (k as f64 + 0.5) / n as f64);
    let top = opts.a1_max;
    let above = opts.seed_range.is_finite() && opts.seed_range > 0.0 && top > opts.seed_range;
    if !above {
        return uniform(top).collect();
    }
    let mut ranges = vec![top];
    let mut r = top / 10.0;
    while r > opts.seed_range {
        ranges.push(r);
        r /= 10.0;
    }
    ranges.push(opts.seed_range);
    ranges.reverse();
    let mut out: Vec<f64> = Vec::with_capacity(ranges.len() * n);
    for r in ranges {
        for g in uniform(r) {
            if g.is_finite() && g > 0.0 && !out.contains(&g) {
                out.push(g);
            }
        }
    }
    out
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
    pub branch: BranchLabel,
    /// `|Q|` (log form of eq. (28)) at the point.
    pub residual: f64,
    /// The input amplitude of every nonlinear element, from the first, for a ring
    /// ([`crate::ring`]) or a chain ([`crate::time::chain::balance`]); empty for a single
    /// element (whose one amplitude is `sigma` times the scale) and not serialised then.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub amplitudes: Vec<f64>,
}

pub use crate::labels::BranchEnd;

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

pub(super) const A_SCALE: f64 = 10.0;

/// `F(y)`, `y = (ln sigma, ln w, a1/A_SCALE)`, and its 2x3 Jacobian (forward differences in the first
/// two, exact in `a1`).
pub(super) struct Cont<'a, N: Nonlinearity + ?Sized> {
    pub(super) tr: Tracker<'a, N>,
    pub(super) base: &'a LinearPart,
}

impl<N: Nonlinearity + ?Sized> Cont<'_, N> {
    pub(super) fn lp(&self, alpha: f64) -> LinearPart {
        self.base.with_gain(alpha * A_SCALE)
    }
    pub(super) fn f(&mut self, y: [f64; 3]) -> Result<Option<Complex64>> {
        let lp = self.lp(y[2]);
        self.tr.q(&lp, y[0].exp(), y[1].exp())
    }
    pub(super) fn jac(&self, y: [f64; 3], f0: Complex64) -> Result<Option<[Complex64; 3]>> {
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

pub(super) fn tangent(j: &[Complex64; 3]) -> [f64; 3] {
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

pub(super) fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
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

pub(super) fn point_of(
    y: [f64; 3],
    j: &[Complex64; 3],
    label: &BranchLabel,
    res: f64,
) -> CurvePoint {
    let det = j[0].re * j[1].im - j[0].im * j[1].re;
    CurvePoint {
        a1: y[2] * A_SCALE,
        sigma: y[0].exp(),
        w: y[1].exp(),
        stability: classify(det, j[0].norm() * j[1].norm()),
        branch: *label,
        residual: res,
        amplitudes: Vec::new(),
    }
}

/// A corrected point, its Jacobian and the iterations taken.
pub(super) type Corrected = ([f64; 3], [Complex64; 3], usize);

/// Corrector: Newton on `[F(y); t . (y - yp)] = 0`, or with `fixed = Some(k)` on `F = 0` with `y_k`
/// held. Returns the converged point, its Jacobian and iterations.
pub(super) fn correct<N: Nonlinearity + ?Sized>(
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

pub(super) struct TraceCtx<'a> {
    pub(super) bx: &'a SearchBox,
    pub(super) opts: &'a ContinuationOptions,
}

/// One direction of a boundary branch as an [`Arclength`] problem: the current point is
/// `(y, DF(y), t)`, the predictor `y + h t`, the corrector [`correct`] on the hyperplane normal to
/// `t` (refused when it lands more than `2h` from `y`, and the tracked label restored); the branch
/// ends at the search box, on the linear boundary (`sigma` below the floor), at a describing-
/// function branch's end ([`label_end`]), where it closes onto its start, or stalls.
struct Direction<'c, 'a, N: Nonlinearity + ?Sized> {
    c: &'c mut Cont<'a, N>,
    ctx: &'c TraceCtx<'c>,
    y0: [f64; 3],
    out: Vec<CurvePoint>,
    saved: (BranchLabel, Complex64),
}

/// A point of [`Direction`]: `y`, its Jacobian and its unit tangent.
type DirPoint = ([f64; 3], [Complex64; 3], [f64; 3]);

impl<N: Nonlinearity + ?Sized> Arclength for Direction<'_, '_, N> {
    type Point = DirPoint;
    type Pred = [f64; 3];
    type Reject = ();
    type End = BranchEnd;
    fn before_step(&mut self, _: &DirPoint) -> Result<Option<BranchEnd>> {
        crate::cancel::check()?;
        Ok((self.out.len() >= self.ctx.opts.max_points).then_some(BranchEnd::MaxPoints))
    }
    fn predict(&self, (y, _, t): &DirPoint, h: f64) -> [f64; 3] {
        [y[0] + h * t[0], y[1] + h * t[1], y[2] + h * t[2]]
    }
    fn correct(
        &mut self,
        (y, _, t): &DirPoint,
        yp: [f64; 3],
        h: f64,
    ) -> Result<Step<DirPoint, ()>> {
        self.saved = (self.c.tr.label, self.c.tr.n_ref);
        let res = correct(self.c, yp, *t, None)?;
        let ok = res.filter(|(yn, _, _)| {
            let d: f64 = (0..3).map(|k| (yn[k] - y[k]).powi(2)).sum::<f64>().sqrt();
            d <= 2.0 * h
        });
        Ok(match ok {
            Some((yn, jn, its)) => Step::Accepted((yn, jn, *t), its),
            None => {
                self.c.tr.label = self.saved.0;
                self.c.tr.n_ref = self.saved.1;
                Step::Refused(())
            }
        })
    }
    fn accept(
        &mut self,
        (_, _, t): &DirPoint,
        (yn, jn, _): DirPoint,
    ) -> Result<Flow<DirPoint, BranchEnd>> {
        let (ctx, c) = (self.ctx, &mut *self.c);
        let a_max = ctx.opts.a1_max / A_SCALE;
        let (s, w, a) = (yn[0].exp(), yn[1].exp(), yn[2]);
        if s > ctx.bx.sigma_max || w < ctx.bx.w_min || w > ctx.bx.w_max || a > a_max || a <= 0.0 {
            return Ok(Flow::End(BranchEnd::SearchBox));
        }
        if s < ctx.opts.sigma_floor {
            // close onto sigma -> 0: hold sigma at a tiny value, solve for (w, a1)
            let yl = [(1e-9f64).ln(), yn[1], yn[2]];
            if let Some((yl, jl, _)) = correct(c, yl, *t, Some(0))? {
                let f = c.f(yl)?.map_or(f64::NAN, |f| f.norm());
                let label = c.tr.label;
                self.out.push(point_of(yn, &jn, &label, 0.0));
                self.out.push(point_of(yl, &jl, &label, f));
                return Ok(Flow::End(BranchEnd::Linear {
                    a1: yl[2] * A_SCALE,
                }));
            }
            return Ok(Flow::End(BranchEnd::Stalled));
        }
        let f = c.f(yn)?.map_or(f64::NAN, |f| f.norm());
        let label = c.tr.label;
        self.out.push(point_of(yn, &jn, &label, f));
        let mut tn = tangent(&jn);
        if tn[0] * t[0] + tn[1] * t[1] + tn[2] * t[2] < 0.0 {
            tn = [-tn[0], -tn[1], -tn[2]];
        }
        Ok(Flow::Go((yn, jn, tn)))
    }
    fn after_step(&mut self, (y, _, _): &DirPoint, h: f64) -> Result<Option<BranchEnd>> {
        let y0 = self.y0;
        let d0: f64 = (0..3).map(|k| (y[k] - y0[k]).powi(2)).sum::<f64>().sqrt();
        Ok((self.out.len() > 8 && d0 < 1.5 * h).then_some(BranchEnd::Closed))
    }
    fn rejected(&mut self, (y, _, t): &DirPoint, h: f64, _: ()) -> Result<Option<BranchEnd>> {
        label_end(self.c, *y, *t, h)
    }
    fn exhausted(&mut self, (y, j, t): &DirPoint, _: f64) -> Result<BranchEnd> {
        // distinguish a describing-function branch that ends, or jumps, from a stall
        let d = 10.0 * self.ctx.opts.h_min;
        let yd = [y[0] + d * t[0], y[1] + d * t[1], y[2] + d * t[2]];
        let jn = j.iter().map(|z| z.norm()).fold(0.0, f64::max);
        Ok(match self.c.f(yd)? {
            None => BranchEnd::BranchLost,
            Some(f) if f.norm() > 100.0 * d * jn => BranchEnd::Jump,
            Some(_) => BranchEnd::Stalled,
        })
    }
}

/// Traces one direction from a converged point ([`follow`] on a [`Direction`]); returns points
/// (excluding the start) and the end.
pub(super) fn trace_dir<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    ctx: &TraceCtx<'_>,
    y0: [f64; 3],
    j0: [Complex64; 3],
    dir: f64,
    start_label: &BranchLabel,
) -> Result<(Vec<CurvePoint>, BranchEnd)> {
    let t = tangent(&j0);
    let t = [t[0] * dir, t[1] * dir, t[2] * dir];
    c.tr.label = *start_label;
    let saved = (c.tr.label, c.tr.n_ref);
    let ctl = StepControl {
        initial: ctx.opts.h_max * 0.25,
        min: ctx.opts.h_min,
        max: ctx.opts.h_max,
        grow_within: 3,
        shrink_beyond: None,
    };
    let mut d = Direction {
        c,
        ctx,
        y0,
        out: Vec::new(),
        saved,
    };
    let end = follow(&mut d, (y0, j0, t), &ctl)?;
    Ok((d.out, end))
}

/// After a failed step of length `h` from `y` along `t`: if the tracked label is missing at the
/// predictor, locate where it ends by bisection (to `h/2^14`) and, if `Q` jumps there, end the branch
/// (`Jump`; `BranchLost` if nothing exists beyond). `None`: no label end, or a continuous seam.
pub(super) fn label_end<N: Nonlinearity + ?Sized>(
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

pub(super) fn trace_both<N: Nonlinearity + ?Sized>(
    c: &mut Cont<'_, N>,
    ctx: &TraceCtx<'_>,
    y0: [f64; 3],
    j0: [Complex64; 3],
) -> Result<Branch> {
    let label = c.tr.label;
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

pub(super) fn on_branch(b: &Branch, a1: f64, sigma: f64, w: f64) -> bool {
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
/// global search finds at the rate gains of [`seed_gains`] that does not already lie on a traced
/// branch. Each seed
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
/// cycle the global search finds at the gains of [`seed_gains`] that does not already lie on a
/// traced branch;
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
    let mk = |label: &BranchLabel, n_ref: Complex64| Cont {
        tr: Tracker {
            nl: table.nl,
            label: *label,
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
    for a1 in seed_gains(opts) {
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
