//! Touch-only orbits: the event chain from an upper touch at phase `u` scanned on a grid, cells
//! where the contact sequence changes bisected, fixed points solved by Brent's method, and the
//! single-touch roots in closed form (step 3 of [the module tour](super)).

use super::*;

/// Evaluation of the touch chain from an upper touch at `u`.
pub(super) struct ChainEval {
    pub(super) u: f64,
    pub(super) contacts: Vec<Contact>,
}

/// Target of the fixed-point search: `k` contacts, ending on the lower stop after half a period
/// (symmetric) or on the upper stop after a period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Target {
    pub(super) k: usize,
    pub(super) symmetric: bool,
}

impl ChainEval {
    /// The chain's first [`MAX_CONTACTS_PER_PERIOD`] contacts: all that any [`Target`] looks at.
    pub(super) fn new(d: &Dyn, u: f64) -> Result<Self> {
        Self::up_to(d, u, MAX_CONTACTS_PER_PERIOD)
    }

    /// The chain's first `k` contacts (those of one target: its residual and shape read no
    /// further, so a root search of that target follows the chain no further).
    pub(super) fn up_to(d: &Dyn, u: f64, k: usize) -> Result<Self> {
        let contacts = d.chain(Stop::Upper, u, u + TAU + 0.5, true, k)?;
        Ok(Self { u, contacts })
    }

    /// `t_k - u - T`, if the chain has the shape the target asks for.
    pub(super) fn residual(&self, tg: Target) -> Option<f64> {
        if self.contacts.len() < tg.k {
            return None;
        }
        if self.contacts[..tg.k - 1]
            .iter()
            .any(|c| c.release.is_some())
        {
            return None;
        }
        let c = self.contacts[tg.k - 1];
        let (want, span) = if tg.symmetric {
            (Stop::Lower, PI)
        } else {
            (Stop::Upper, TAU)
        };
        (c.stop == want).then_some(c.t - self.u - span)
    }

    pub(super) fn same_shape(&self, other: &ChainEval, k: usize) -> bool {
        let a = &self.contacts;
        let b = &other.contacts;
        if a.len().min(k) != b.len().min(k) {
            return false;
        }
        a.iter()
            .zip(b.iter())
            .take(k)
            .enumerate()
            .all(|(i, (x, y))| {
                x.stop == y.stop && (i + 1 == k || x.release.is_some() == y.release.is_some())
            })
    }
}

pub(super) fn targets() -> Vec<Target> {
    let mut v = Vec::new();
    for k in 1..=MAX_CONTACTS_PER_PERIOD {
        v.push(Target { k, symmetric: true });
        v.push(Target {
            k,
            symmetric: false,
        });
    }
    v
}

/// Touch-only orbits (step 3 of the module docs): fixed points `u` with their target.
pub(super) fn touch_fixed_points(d: &Dyn) -> Result<Vec<(f64, Target)>> {
    let (lo, hi) = match d.asin_lim {
        Some(asl) => (PI - asl, TAU + asl),
        None => (0.0, TAU),
    };
    let evals: Vec<ChainEval> = (0..=SCAN_POINTS)
        .map(|j| ChainEval::new(d, lo + (hi - lo) * j as f64 / SCAN_POINTS as f64))
        .collect::<Result<_>>()?;
    let mut roots = Vec::new();
    let all = targets();
    for w in evals.windows(2) {
        search_cell(d, &w[0], &w[1], &all, 22, &mut roots)?;
    }
    Ok(roots)
}

pub(super) fn search_cell(
    d: &Dyn,
    a: &ChainEval,
    b: &ChainEval,
    tgs: &[Target],
    depth: u32,
    out: &mut Vec<(f64, Target)>,
) -> Result<()> {
    let mut split = Vec::new();
    for &tg in tgs {
        if a.same_shape(b, tg.k) {
            if let (Some(ra), Some(rb)) = (a.residual(tg), b.residual(tg)) {
                if ra.signum() != rb.signum() || ra == 0.0 || rb == 0.0 {
                    if let Some(u) = solve_cell(d, a.u, b.u, ra, rb, tg, depth)? {
                        out.push((u, tg));
                    }
                }
            }
        } else {
            split.push(tg);
        }
    }
    if !split.is_empty() && depth > 0 {
        let m = ChainEval::new(d, 0.5 * (a.u + b.u))?;
        search_cell(d, a, &m, &split, depth - 1, out)?;
        search_cell(d, &m, b, &split, depth - 1, out)?;
    }
    Ok(())
}

pub(super) fn solve_cell(
    d: &Dyn,
    ua: f64,
    ub: f64,
    ra: f64,
    rb: f64,
    tg: Target,
    depth: u32,
) -> Result<Option<f64>> {
    let mut shape_lost = false;
    let u = brent(
        |u| match ChainEval::up_to(d, u, tg.k)
            .ok()
            .and_then(|e| e.residual(tg))
        {
            Some(r) => r,
            None => {
                shape_lost = true;
                f64::NAN
            }
        },
        ua,
        ub,
        ra,
        rb,
        PHASE_TOL,
    );
    let u = match u {
        Ok(u) => u,
        Err(e) => {
            if shape_lost {
                // A grazing inside the cell: split and try both halves.
                if depth == 0 {
                    return Ok(None);
                }
                let m = 0.5 * (ua + ub);
                let em = ChainEval::up_to(d, m, tg.k)?;
                if let Some(rm) = em.residual(tg) {
                    if rm.signum() != ra.signum() {
                        return solve_cell(d, ua, m, ra, rm, tg, depth - 1);
                    }
                    return solve_cell(d, m, ub, rm, rb, tg, depth - 1);
                }
                return Ok(None);
            }
            return Err(e);
        }
    };
    let e = ChainEval::up_to(d, u, tg.k)?;
    match e.residual(tg) {
        Some(r) if r.abs() <= FIXED_POINT_RESIDUAL => Ok(Some(u)),
        // a jump of the residual through zero (discontinuity), not a fixed point
        _ => Ok(None),
    }
}

/// Builds the steady state of a touch-only fixed point.
pub(super) fn touch_state(
    p: &EngineParams,
    d: &Dyn,
    u: f64,
    tg: Target,
) -> Result<Option<SteadyState>> {
    let e = ChainEval::up_to(d, u, tg.k)?;
    let cs = &e.contacts[..tg.k];
    // every contact is a touch (the last one arrives at phase u + span, itself a touch phase; allow
    // round-off at the rest boundary)
    if cs[..tg.k - 1].iter().any(|c| c.release.is_some()) {
        return Ok(None);
    }
    let mut mu = 1.0;
    let (mut td, mut sd) = (u, Stop::Upper);
    for c in cs {
        mu *= d.map_derivative(td, sd, c.t, c.velocity);
        td = c.t;
        sd = c.stop;
    }
    let mut half: Vec<(f64, Stop, Option<f64>)> = vec![(u, Stop::Upper, None)];
    half.extend(cs[..tg.k - 1].iter().map(|c| (c.t, c.stop, None)));
    let st = if tg.symmetric {
        assemble(p, &mirror_full(&half), mu * mu, Some(mu), true)
    } else {
        // a full-period cycle of a symmetric orbit is found by its symmetric target
        if is_symmetric(&half) {
            return Ok(None);
        }
        assemble(p, &half, mu, None, false)
    };
    Ok(Some(st))
}

/// The roots `u` in the touch range of the single-touch residual of [`single_touch_orbits`] (not yet
/// validated), ascending: the closed form polished by Newton steps.
pub(super) fn single_touch_roots(d: &Dyn, symmetric: bool) -> Vec<f64> {
    let (lo, hi) = match d.asin_lim {
        Some(asl) => (PI - asl, TAU + asl),
        None => (0.0, TAU),
    };
    let (span, target) = if symmetric {
        (PI, Stop::Lower)
    } else {
        (TAU, Stop::Upper)
    };
    let e = (-d.a * span).exp();
    let (sw, cw) = (d.wd * span).sin_cos();
    let p_sign = if symmetric { -1.0 } else { 1.0 };
    let h = |u: f64| {
        let (s, c) = (u - d.phi2).sin_cos();
        let (pu, dpu) = (d.amp * s, d.amp * c);
        let c1 = d.lim - pu;
        let c2 = (d.a * c1 - dpu) / d.wd;
        p_sign * pu + e * (c1 * cw + c2 * sw) - target.sign() * d.lim
    };
    // h = P sin(theta) + Q cos(theta) + K with theta = u - phi_2 (the same h, expanded)
    let esw = e * sw / d.wd;
    let pp = d.amp * (p_sign - e * cw - esw * d.a);
    let qq = -d.amp * esw;
    let kk = d.lim * (e * cw + esw * d.a - target.sign());
    let r = pp.hypot(qq);
    let mut roots: Vec<f64> = Vec::with_capacity(2);
    if r > 0.0 && kk.abs() <= r {
        let psi = qq.atan2(pp);
        let alpha = (-kk / r).asin();
        for theta in [alpha - psi, PI - alpha - psi] {
            let mut u = lo + (theta + d.phi2 - lo).rem_euclid(TAU);
            // Newton on h itself (h' = P cos(theta) - Q sin(theta)); the closed form is already
            // within a few ulps except next to a double root, where asin loses half the digits.
            for _ in 0..3 {
                let (s, c) = (u - d.phi2).sin_cos();
                let dh = pp * c - qq * s;
                let hu = h(u);
                if hu == 0.0 || dh == 0.0 {
                    break;
                }
                let step = hu / dh;
                // also stops on a non-finite step
                if step.is_nan() || step.abs() >= 1e-6 {
                    break;
                }
                u -= step;
                if step.abs() <= 4.0 * f64::EPSILON * u.abs() {
                    break;
                }
            }
            // a double root (tangency) is one orbit, not two
            if (lo..=hi).contains(&u) && !roots.iter().any(|&v| (v - u).abs() < 1e-12) {
                roots.push(u);
            }
        }
    }
    roots.sort_by(f64::total_cmp);
    roots
}

/// Single-contact touch orbits in closed form: for `symmetric`, the roots `u` of eqs. (A25)-(A26),
/// `delta_free(u + pi; leave the upper stop at u) = -1/sigma`; otherwise the one-sided orbits,
/// `delta_free(u + 2 pi; leave the upper stop at u) = +1/sigma` (with their mirror images).
///
/// With the span fixed, the residual is `h(u) = P sin(u - phi_2) + Q cos(u - phi_2) + K`: the particular
/// solution is pi-antiperiodic and the homogeneous coefficients `c_1, c_2` of eq. (A14) are linear in
/// `sin, cos (u - phi_2)`, while `e^{-a span}`, `cos, sin (w_d span)` are constants. So its (at most two)
/// roots per period are `asin(-K/R)` and its supplement, shifted by the phase of `P + jQ`
/// (`R = |P + jQ|`), each polished by Newton steps on `h` to the last bits. Every root is then
/// validated: arrival velocity into the stop and no rest there (cheap), then event detection (no
/// earlier contact).
pub(super) fn single_touch_orbits(
    p: &EngineParams,
    d: &Dyn,
    symmetric: bool,
) -> Result<Vec<SteadyState>> {
    let (span, target) = if symmetric {
        (PI, Stop::Lower)
    } else {
        (TAU, Stop::Upper)
    };
    let mut out = Vec::new();
    for u in single_touch_roots(d, symmetric) {
        let f = d.depart(u, Stop::Upper);
        let t_end = u + span;
        // The cheap necessary conditions first (arrival moving into the stop, no rest there):
        // a root that fails them (typically the one where the free flight has passed through the
        // stop and comes back) costs no event search.
        let vc = d.xv(&f, t_end).1;
        if target.sign() * vc < 0.0 || d.release_after(t_end, target).is_some() {
            continue;
        }
        // valid if nothing is reached before t_end (a contact within 1e-8 is t_end itself)
        let clear = match d.next_contact(&f, Stop::Upper, t_end - 1e-9)? {
            None => true,
            Some((tc, sc, _)) => sc == target && t_end - tc < 1e-8,
        };
        if clear {
            let mu = d.map_derivative(u, Stop::Upper, t_end, vc);
            let half = [(u, Stop::Upper, None)];
            if symmetric {
                out.push(assemble(p, &mirror_full(&half), mu * mu, Some(mu), true));
            } else {
                out.push(assemble(p, &half, mu, None, false));
                out.push(mirror_state(p, &half, mu));
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The closed-form single-touch roots against the slow oracle: a dense scan of the residual
    /// written directly as the free flight (`xv`), with Brent on every sign change. The closed form
    /// replaced a 24-cell scan; this checks it finds every root a 1500-cell scan finds, and only roots.
    #[test]
    fn single_touch_roots_match_a_dense_scan() {
        let mut checked = 0;
        for &xi in &[0.1, 0.4, 0.7, 0.95] {
            for i in 0..16 {
                let om = 0.15 + 2.85 * i as f64 / 15.0;
                for j in 0..16 {
                    let sg = 0.3 + 4.7 * j as f64 / 15.0;
                    let p = EngineParams::new(xi, om, sg).unwrap();
                    let d = Dyn::new(&p);
                    let (lo, hi) = match d.asin_lim {
                        Some(asl) => (PI - asl, TAU + asl),
                        None => (0.0, TAU),
                    };
                    for symmetric in [true, false] {
                        let (span, target) = if symmetric {
                            (PI, Stop::Lower)
                        } else {
                            (TAU, Stop::Upper)
                        };
                        let h = |u: f64| {
                            d.xv(&d.depart(u, Stop::Upper), u + span).0 - target.sign() * d.lim
                        };
                        let fast = single_touch_roots(&d, symmetric);
                        for &u in &fast {
                            assert!((lo..=hi).contains(&u));
                            assert!(h(u).abs() < 1e-12, "residual {:e} at {u}", h(u));
                        }
                        let n = 1500;
                        let grid = |k: usize| lo + (hi - lo) * k as f64 / n as f64;
                        for k in 0..n {
                            let (ua, ub) = (grid(k), grid(k + 1));
                            let (ha, hb) = (h(ua), h(ub));
                            if ha.signum() != hb.signum() && hb != 0.0 {
                                let u = brent(h, ua, ub, ha, hb, PHASE_TOL).unwrap();
                                assert!(
                                    fast.iter().any(|&v| (v - u).abs() < 1e-7),
                                    "xi {xi} om {om} sg {sg} sym {symmetric}: root {u} missing \
                                     from {fast:?}"
                                );
                                checked += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(checked > 1000, "only {checked} roots checked");
    }
}
