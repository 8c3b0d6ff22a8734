//! The global limit-cycle search: the residual `Q` of eq. (28) tabulated on a grid, candidate
//! cells, and Newton in `(ln sigma, ln w)` on a labelled describing-function branch (see
//! [`crate::balance`], "Global search").

use super::*;

pub(super) const NEWTON_TOL: f64 = 1e-11;
pub(super) const MAX_NEWTON: usize = 40;
pub(super) const FD_LOG_STEP: f64 = 1e-6;

pub(super) fn pick<'p>(
    bs: &'p [DfPoint],
    label: &BranchLabel,
    reference: Option<Complex64>,
) -> Option<&'p DfPoint> {
    if let Some(b) = bs.iter().find(|b| b.branch == *label) {
        return Some(b);
    }
    let r = reference?;
    bs.iter()
        .min_by(|a, b| (a.n - r).norm().total_cmp(&(b.n - r).norm()))
}

/// `Q = ln(N G) - j pi`, imaginary part in (-pi, pi].
pub(super) fn q_of(n: Complex64, g: Complex64) -> Option<Complex64> {
    let v = n * g;
    let r = v.norm();
    if r <= 0.0 || !v.re.is_finite() || !v.im.is_finite() {
        return None;
    }
    let mut ph = v.arg() - PI;
    if ph <= -PI {
        ph += TAU;
    }
    Some(Complex64::new(r.ln(), ph))
}

/// Evaluation of `Q` on a tracked branch.
pub(super) struct Tracker<'a, N: Nonlinearity + ?Sized> {
    pub(super) nl: &'a N,
    pub(super) label: BranchLabel,
    pub(super) n_ref: Complex64,
}

impl<N: Nonlinearity + ?Sized> Tracker<'_, N> {
    pub(super) fn df(&self, sigma: f64, w: f64) -> Result<Option<DfPoint>> {
        let bs = self.nl.branches(sigma, w)?;
        Ok(pick(&bs, &self.label, Some(self.n_ref)).cloned())
    }
    /// Q at a point, updating the tracked label.
    pub(super) fn q(&mut self, lp: &LinearPart, sigma: f64, w: f64) -> Result<Option<Complex64>> {
        let Some(d) = self.df(sigma, w)? else {
            return Ok(None);
        };
        self.label = d.branch;
        self.n_ref = d.n;
        Ok(q_of(d.n, lp.g(w)))
    }
    /// Q at a point on the tracked branch, or the nearest `N` where the label is missing, without
    /// changing the tracked state.
    pub(super) fn q_peek_any(
        &self,
        lp: &LinearPart,
        sigma: f64,
        w: f64,
    ) -> Result<Option<Complex64>> {
        Ok(self.df(sigma, w)?.and_then(|d| q_of(d.n, lp.g(w))))
    }
    /// Q at a perturbed point on the same labelled branch only (`None` elsewhere): difference
    /// quotients never straddle a change of branch, where `N` may jump.
    pub(super) fn q_same(&self, lp: &LinearPart, sigma: f64, w: f64) -> Result<Option<Complex64>> {
        let bs = self.nl.branches(sigma, w)?;
        Ok(bs
            .iter()
            .find(|b| b.branch == self.label)
            .and_then(|d| q_of(d.n, lp.g(w))))
    }
    /// One-sided difference quotient of Q in `ln sigma` (`k = 0`) or `ln w` (`k = 1`), forward if the
    /// forward point is on the same branch, else backward; `None` if neither is.
    pub(super) fn dq(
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

pub(super) fn wrap(x: f64) -> f64 {
    (x + PI).rem_euclid(TAU) - PI
}

/// Central-difference derivatives of `Q` in `(ln sigma, ln w)` at a point.
pub(super) fn q_derivs<N: Nonlinearity + ?Sized>(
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

pub(super) fn q_derivs_fwd<N: Nonlinearity + ?Sized>(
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
pub(super) fn newton<'n, N: Nonlinearity + ?Sized>(
    nl: &'n N,
    lp: &LinearPart,
    bx: &SearchBox,
    start: (f64, f64),
    label: &BranchLabel,
    n_ref: Complex64,
) -> Result<Option<(f64, f64, Tracker<'n, N>)>> {
    let mut tr = Tracker {
        nl,
        label: *label,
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
            let saved = (tr.label, tr.n_ref);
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

pub(super) type Roots<'n, N> = (Vec<(f64, f64, Tracker<'n, N>)>, usize, usize);

/// The global search without the per-root post-processing: roots ascending in `sigma`, candidate
/// count, unconverged count.
pub(super) fn find_roots<'n, N: Nonlinearity + ?Sized>(
    table: &DfTable<'n, N>,
    lp: &LinearPart,
) -> Result<Roots<'n, N>> {
    let (ns, nw) = (table.sigmas.len(), table.ws.len());
    let gs: Vec<Complex64> = table.ws.iter().map(|&w| lp.g(w)).collect();
    // Q at every node and branch
    let mut qflat = Vec::with_capacity(table.values.points().len());
    for k in 0..table.values.len() {
        qflat.extend(table.node(k).iter().map(|d| q_of(d.n, gs[k % nw])));
    }
    let qn = |c: usize, k: usize| qflat[table.values.offset(c) + k];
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
            let single = corners.iter().all(|&c| table.ids_at(c).len() == 1)
                && corners
                    .iter()
                    .all(|&c| table.ids_at(c)[0] == table.ids_at(corners[0])[0]);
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
                        table.ids_at(corners[0])[0],
                        table.node(corners[0])[0].n,
                    ));
                }
                continue;
            }
            labels.clear();
            for &c in &corners {
                for &id in table.ids_at(c) {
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
                    let k = match table.ids_at(c).iter().position(|&id| id == label) {
                        Some(k) => Some(k),
                        None => reference.and_then(|r| {
                            table
                                .node(c)
                                .iter()
                                .enumerate()
                                .min_by(|a, b| (a.1.n - r).norm().total_cmp(&(b.1.n - r).norm()))
                                .map(|(k, _)| k)
                        }),
                    };
                    let Some(q) = k.and_then(|k| {
                        reference = Some(table.node(c)[k].n);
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
        crate::cancel::check()?;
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
    for (s, w, tr) in edge_roots(table, lp)? {
        let dup = roots
            .iter()
            .any(|c| (c.0 - s).abs() <= 1e-7 * s && (c.1 - w).abs() <= 1e-7 * w);
        if !dup {
            roots.push((s, w, tr));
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

/// The limit cycles on the edge of the describing function's domain
/// ([`Nonlinearity::domain_edge`], `sigma_e`): the grid has no cell below the edge and Newton's
/// steps would leave the domain, so the balance is solved on the edge itself. Along
/// `sigma = sigma_e` every sign change of `Re Q` between nodes of the table's frequency grid is
/// refined by Brent's method in `ln w`; it is a root when `|Q| < NEWTON_TOL` there (the edge
/// balance is two equations in one unknown: only where `Im Q` vanishes too, as for the relay with
/// hysteresis around an integrator, is the edge point a solution).
pub(super) fn edge_roots<'n, N: Nonlinearity + ?Sized>(
    table: &DfTable<'n, N>,
    lp: &LinearPart,
) -> Result<Vec<(f64, f64, Tracker<'n, N>)>> {
    let Some(se) = table.nl.domain_edge() else {
        return Ok(Vec::new());
    };
    if !(se >= table.bx.sigma_min && se <= table.bx.sigma_max) {
        return Ok(Vec::new());
    }
    let ws = &table.ws;
    let vals: Vec<Vec<DfPoint>> = ws
        .iter()
        .map(|&w| table.nl.branches(se, w))
        .collect::<Result<_>>()?;
    let mut out: Vec<(f64, f64, Tracker<'n, N>)> = Vec::new();
    for j in 0..ws.len().saturating_sub(1) {
        for d in &vals[j] {
            let Some(d1) = vals[j + 1].iter().find(|b| b.branch == d.branch) else {
                continue;
            };
            let (Some(q0), Some(q1)) = (q_of(d.n, lp.g(ws[j])), q_of(d1.n, lp.g(ws[j + 1]))) else {
                continue;
            };
            if (q0.re > 0.0) == (q1.re > 0.0) && q0.re != 0.0 && q1.re != 0.0 {
                continue;
            }
            let tr = Tracker {
                nl: table.nl,
                label: d.branch,
                n_ref: d.n,
            };
            let mut failed: Option<Error> = None;
            let re_q = |lnw: f64| match tr.q_same(lp, se, lnw.exp()) {
                Ok(Some(q)) => q.re,
                Ok(None) => f64::NAN,
                Err(e) => {
                    failed.get_or_insert(e);
                    f64::NAN
                }
            };
            let root = crate::roots::brent(re_q, ws[j].ln(), ws[j + 1].ln(), q0.re, q1.re, 1e-15);
            if let Some(e) = failed {
                return Err(e);
            }
            let Ok(lnw) = root else {
                continue;
            };
            let w = lnw.exp();
            let Some(q) = tr.q_same(lp, se, w)? else {
                continue;
            };
            let q = Complex64::new(q.re, wrap(q.im));
            let dup = out.iter().any(|c| (c.1 - w).abs() <= 1e-7 * w);
            if q.norm() < NEWTON_TOL && table.bx.contains(se, w) && !dup {
                out.push((se, w, tr));
            }
        }
    }
    Ok(out)
}

/// The cell test: `Re Q` range contains 0 and unwrapped `Im Q` range a multiple of `2 pi`, both
/// widened by `m` of their width.
pub(super) fn cell_test(qs: &[Complex64; 4], m: f64) -> bool {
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

pub(super) fn min_max(it: impl Iterator<Item = f64>) -> (f64, f64) {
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
) -> Result<Vec<(f64, f64, BranchLabel)>> {
    let dense = SearchBox {
        n_sigma: bx.n_sigma * factor,
        n_w: bx.n_w * factor,
        ..*bx
    };
    let mut out: Vec<(f64, f64, BranchLabel)> = Vec::new();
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
