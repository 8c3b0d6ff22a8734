//! The engine's closed-form dynamics in the forcing phase `theta = 2 pi tau`: the particular
//! solution (eq. (A9)), free flight after leaving a stop (eq. (A14)), rest on a stop (eqs. (A17),
//! (A19)), the next contact of a flight, event chains and the contact-map derivative (see
//! [the module tour](super)).

use super::*;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Dyn {
    pub(super) lim: f64,
    pub(super) a: f64,
    pub(super) wd: f64,
    pub(super) inv_w2: f64,
    pub(super) amp: f64,
    pub(super) phi2: f64,
    /// asin(L) when L < 1 (sigma > 1): the drive can hold the engine on a stop.
    pub(super) asin_lim: Option<f64>,
    /// Sampling step for contact detection.
    pub(super) step: f64,
}

/// A free flight from a stop: `x = p(theta) + e^{-a s}(c1 cos wd s + c2 sin wd s)`, `s = theta - t0`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Flight {
    pub(crate) t0: f64,
    pub(crate) c1: f64,
    pub(crate) c2: f64,
}

/// One contact of an event chain.
#[derive(Debug, Clone, Copy)]
pub(super) struct Contact {
    pub(super) t: f64,
    pub(super) stop: Stop,
    pub(super) velocity: f64,
    /// Release phase if the engine rests.
    pub(super) release: Option<f64>,
}

impl Dyn {
    pub(crate) fn new(p: &EngineParams) -> Self {
        let lim = p.limit();
        let wd = (1.0 - p.xi * p.xi).sqrt() / p.omega_ratio;
        Self {
            lim,
            a: p.xi / p.omega_ratio,
            wd,
            inv_w2: 1.0 / (p.omega_ratio * p.omega_ratio),
            amp: p.linear_amplitude(),
            phi2: p.linear_phase(),
            asin_lim: (lim < 1.0).then(|| lim.asin()),
            step: (TAU / 10.0).min(TAU / wd / 10.0),
        }
    }

    #[inline]
    pub(super) fn particular(&self, t: f64) -> (f64, f64) {
        let (s, c) = (t - self.phi2).sin_cos();
        (self.amp * s, self.amp * c)
    }

    #[inline]
    pub(crate) fn depart(&self, t0: f64, stop: Stop) -> Flight {
        let (p, dp) = self.particular(t0);
        let c1 = stop.sign() * self.lim - p;
        let c2 = (self.a * c1 - dp) / self.wd;
        Flight { t0, c1, c2 }
    }

    /// Position and velocity (per radian of phase) of a flight.
    #[inline]
    pub(crate) fn xv(&self, f: &Flight, t: f64) -> (f64, f64) {
        let s = t - f.t0;
        let e = (-self.a * s).exp();
        let (sn, cs) = (self.wd * s).sin_cos();
        let (p, dp) = self.particular(t);
        let x = p + e * (f.c1 * cs + f.c2 * sn);
        let v = dp
            + e * ((self.wd * f.c2 - self.a * f.c1) * cs - (self.a * f.c2 + self.wd * f.c1) * sn);
        (x, v)
    }

    /// `x(t) - x(t0)` without cancellation for a flight that left a stop at rest, where the acceleration
    /// was `f0`. For `t - t0` below `1e-2` of the fastest time scale a sixth-order Taylor series from
    /// the ODE is used (it resolves the `s^2` and `s^3` behaviour near a release, where the direct form
    /// drowns in round-off); otherwise a form free of the `O(1)` cancellation.
    #[inline]
    pub(super) fn dx_from_start(&self, f: &Flight, f0: f64, t: f64) -> f64 {
        let s = t - f.t0;
        let w2 = self.inv_w2;
        let scale = 1.0f64.max(w2.sqrt()).max(self.a);
        if s * scale < 1e-2 {
            let (sn, cs) = f.t0.sin_cos();
            let x2 = f0;
            let x3 = -2.0 * self.a * x2 + w2 * cs;
            let x4 = -2.0 * self.a * x3 - w2 * x2 - w2 * sn;
            let x5 = -2.0 * self.a * x4 - w2 * x3 - w2 * cs;
            let x6 = -2.0 * self.a * x5 - w2 * x4 + w2 * sn;
            return s
                * s
                * (x2 / 2.0
                    + s * (x3 / 6.0 + s * (x4 / 24.0 + s * (x5 / 120.0 + s * x6 / 720.0))));
        }
        let dp = 2.0 * self.amp * (0.5 * (t + f.t0) - self.phi2).cos() * (0.5 * s).sin();
        let em1 = (-self.a * s).exp_m1();
        let (sn, cs) = (self.wd * s).sin_cos();
        let half = (0.5 * self.wd * s).sin();
        let cm1 = -2.0 * half * half;
        dp + f.c1 * (em1 * cs + cm1) + f.c2 * (1.0 + em1) * sn
    }

    pub(super) fn piece_xv(&self, piece: &Piece, t: f64) -> (f64, f64) {
        match *piece {
            Piece::Linear { .. } => self.particular(t),
            Piece::Rest { stop, .. } => (stop.sign() * self.lim, 0.0),
            Piece::Free {
                tau_start, from, ..
            } => {
                let f = self.depart(tau_start * TAU, from);
                self.xv(&f, t)
            }
        }
    }

    /// Acceleration at rest on `stop` at phase `t` (positive = outward for the upper stop).
    #[inline]
    pub(super) fn rest_accel(&self, t: f64, stop: Stop) -> f64 {
        (t.sin() - stop.sign() * self.lim) * self.inv_w2
    }

    /// If an engine arriving on `stop` at `t` is held there, the release phase (> t).
    pub(super) fn release_after(&self, t: f64, stop: Stop) -> Option<f64> {
        let asl = self.asin_lim?;
        if stop.sign() * t.sin() - self.lim <= 0.0 {
            return None;
        }
        let (lo, rel) = match stop {
            Stop::Upper => (asl, PI - asl),
            Stop::Lower => (PI + asl, TAU - asl),
        };
        let k = ((t - lo) / TAU).floor();
        Some(rel + TAU * k)
    }

    /// The first contact after leaving `from` at rest (flight `f`), up to phase `t_max`.
    pub(super) fn next_contact(
        &self,
        f: &Flight,
        from: Stop,
        t_max: f64,
    ) -> Result<Option<(f64, Stop, f64)>> {
        let lim = self.lim;
        // Acceleration on leaving; exactly zero at a release (sin t0 = +-L to round-off).
        let f0 = {
            let g = f.t0.sin() - from.sign() * lim;
            if g.abs() < 8.0 * f64::EPSILON {
                0.0
            } else {
                g * self.inv_w2
            }
        };
        // Signed distance to each stop, negative inside: g_up = x - L, g_lo = -x - L.
        let near = 0.25 * self.step;
        let dist = |t: f64| -> (f64, f64, f64) {
            let (x, v) = self.xv(f, t);
            let d0 = if t - f.t0 < near {
                self.dx_from_start(f, f0, t)
            } else {
                x - from.sign() * lim
            };
            match from {
                Stop::Upper => (d0, -x - lim, v),
                Stop::Lower => (x - lim, -d0, v),
            }
        };
        let first = (1e-10 * self.step).max(1e-300);
        // Quick return to the stop just left: x - sL ~ g2 s^2/2 + g3 s^3/6 (signs toward the stop).
        // It returns at s ~ -3 g2/g3 only if g3 > 0; sample geometrically from a fraction of that.
        let g2 = from.sign() * f0;
        let g3 = from.sign() * (-2.0 * self.a * f0 + self.inv_w2 * f.t0.cos());
        let mut geometric = if g3 > 0.0 {
            // `step.max(first)`: at extreme frequency ratios (Omega ~ 1e-300) the step underflows
            // below `first`, and `clamp` would panic on a reversed range.
            Some((0.3 * 3.0 * (-g2).max(0.0) / g3).clamp(first, self.step.max(first)))
        } else {
            None
        };
        let mut ta = f.t0 + first;
        if ta >= t_max {
            return Ok(None);
        }
        let (mut ua, mut la, mut va) = dist(ta);
        // A return within `first` of leaving is below resolution: the engine is taken to have left.
        match from {
            Stop::Upper => ua = ua.min(-f64::MIN_POSITIVE),
            Stop::Lower => la = la.min(-f64::MIN_POSITIVE),
        }
        loop {
            // geometric steps first where a quick return is possible, then uniform
            let tb = match geometric {
                Some(s) if s < self.step => {
                    geometric = Some(4.0 * s);
                    f.t0 + s
                }
                _ => ta + self.step,
            }
            .min(t_max);
            let (ub, lb, vb) = dist(tb);
            let mut best: Option<(f64, Stop)> = None;
            // upper: crossing or tangential maximum
            for (stop, ga, gb, sa, sb) in [
                (Stop::Upper, ua, ub, va, vb),
                (Stop::Lower, la, lb, -va, -vb),
            ] {
                let gfun = |t: f64| {
                    let (u, l, _) = dist(t);
                    if stop == Stop::Upper {
                        u
                    } else {
                        l
                    }
                };
                let hit = if gb >= 0.0 {
                    Some(brent(gfun, ta, tb, ga, gb, PHASE_TOL)?)
                } else if sa > 0.0 && sb < 0.0 {
                    let vf = |t: f64| dist(t).2 * stop.sign();
                    let tm = brent(vf, ta, tb, sa, sb, PHASE_TOL)?;
                    let gm = gfun(tm);
                    if gm >= 0.0 {
                        Some(brent(gfun, ta, tm, ga, gm, PHASE_TOL)?)
                    } else {
                        None
                    }
                } else {
                    None
                };
                if let Some(th) = hit {
                    if !matches!(best, Some((tb0, _)) if tb0 <= th) {
                        best = Some((th, stop));
                    }
                }
            }
            if let Some((th, stop)) = best {
                let (_, v) = self.xv(f, th);
                return Ok(Some((th, stop, v)));
            }
            if tb >= t_max {
                return Ok(None);
            }
            ta = tb;
            ua = ub;
            la = lb;
            va = vb;
        }
    }

    /// Event chain from leaving `stop` at rest at phase `t`, up to phase `t_end` or `max_contacts`
    /// contacts, whichever comes first (the contacts found are those of the unlimited chain: each
    /// depends only on the ones before it).
    pub(super) fn chain(
        &self,
        stop: Stop,
        t: f64,
        t_end: f64,
        stop_at_rest: bool,
        max_contacts: usize,
    ) -> Result<Vec<Contact>> {
        let (mut t, mut stop) = (t, stop);
        let mut out = Vec::new();
        for _ in 0..MAX_CHAIN {
            if out.len() >= max_contacts {
                return Ok(out);
            }
            let f = self.depart(t, stop);
            match self.next_contact(&f, stop, t_end)? {
                None => return Ok(out),
                Some((tc, sc, vc)) => {
                    let release = self.release_after(tc, sc);
                    out.push(Contact {
                        t: tc,
                        stop: sc,
                        velocity: vc,
                        release,
                    });
                    if release.is_some() && stop_at_rest {
                        return Ok(out);
                    }
                    t = release.unwrap_or(tc);
                    stop = sc;
                }
            }
        }
        Err(Error::NoConvergence {
            solver: "impact chain",
            detail: format!("more than {MAX_CHAIN} contacts in one period (chattering)"),
        })
    }

    /// Derivative of the next contact time with respect to the departure time, for a departure by
    /// touch at `t_dep` from `stop` and arrival at `t_arr` with velocity `v_arr`.
    pub(super) fn map_derivative(&self, t_dep: f64, stop: Stop, t_arr: f64, v_arr: f64) -> f64 {
        let s = t_arr - t_dep;
        let phi12 = (-self.a * s).exp() * (self.wd * s).sin() / self.wd;
        phi12 * self.rest_accel(t_dep, stop) / v_arr
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dx_from_start_matches_direct() {
        let p = EngineParams::new(0.4, 1.2, 2.0).unwrap();
        let d = Dyn::new(&p);
        let f = d.depart(1.0, Stop::Upper);
        for s in [1e-4, 1e-3, 0.1, 1.0] {
            let direct = d.xv(&f, 1.0 + s).0 - d.lim;
            let f0 = d.rest_accel(1.0, Stop::Upper);
            assert!((direct - d.dx_from_start(&f, f0, 1.0 + s)).abs() < 1e-13);
        }
    }
}
