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
    /// The rotation of one `step` ([`Rotor`]): `sin_cos(step)`, `sin_cos(wd step)` and
    /// `exp(-a step)`.
    turn: ((f64, f64), (f64, f64), f64),
}

/// Uniform samples of a flight rotated from one `step` to the next before a fresh start.
const ROTOR_RESEED: usize = 32;

/// The phases of a flight at a sample: `sin_cos(t - phi2)` of the particular solution,
/// `sin_cos(wd s)` and `exp(-a s)` of the free motion (`s = t - t0`), advanced by one `step` by
/// the rotation [`Dyn`] keeps. Each advance adds a few units in the last place to each.
#[derive(Debug, Clone, Copy)]
struct Rotor {
    p: (f64, f64),
    w: (f64, f64),
    e: f64,
    turn: ((f64, f64), (f64, f64), f64),
}

impl Rotor {
    /// The phases at `t`, directly.
    fn at(d: &Dyn, f: &Flight, t: f64) -> Self {
        let s = t - f.t0;
        Rotor {
            p: (t - d.phi2).sin_cos(),
            w: (d.wd * s).sin_cos(),
            e: (-d.a * s).exp(),
            turn: d.turn,
        }
    }

    /// The phases one `step` later.
    #[inline]
    fn advanced(self) -> Self {
        let rot = |(s, c): (f64, f64), (sh, ch): (f64, f64)| (s * ch + c * sh, c * ch - s * sh);
        let ((p1, w1, e1), t) = (self.turn, self.turn);
        Rotor {
            p: rot(self.p, p1),
            w: rot(self.w, w1),
            e: self.e * e1,
            turn: t,
        }
    }

    /// Position and velocity of the flight ([`Dyn::xv`]'s formula on these phases).
    #[inline]
    fn xv(&self, d: &Dyn, f: &Flight) -> (f64, f64) {
        let (sn, cs) = self.w;
        let (p, dp) = (d.amp * self.p.0, d.amp * self.p.1);
        let e = self.e;
        let x = p + e * (f.c1 * cs + f.c2 * sn);
        let v = dp + e * ((d.wd * f.c2 - d.a * f.c1) * cs - (d.a * f.c2 + d.wd * f.c1) * sn);
        (x, v)
    }
}

/// How far rotated samples may be from the direct ones, in position and in velocity: the
/// scales of the terms of `x`, `v` and `v'` ([`Dyn::rotation_margin`]).
#[derive(Debug, Clone, Copy)]
struct Margin {
    x: f64,
    v: f64,
    acc: f64,
}

impl Margin {
    /// `(position, velocity)` margins at phase `t`: `1e-9` of the scale, plus `1e-13 |t|` times
    /// the next derivative's scale for the rounding of the sample time itself.
    #[inline]
    fn at(&self, t: f64) -> (f64, f64) {
        let r = 1e-13 * t.abs();
        (1e-9 * self.x + r * self.v, 1e-9 * self.v + r * self.acc)
    }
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
        let step = (TAU / 10.0).min(TAU / wd / 10.0);
        Self {
            lim,
            a: p.xi / p.omega_ratio,
            wd,
            inv_w2: 1.0 / (p.omega_ratio * p.omega_ratio),
            amp: p.linear_amplitude(),
            phi2: p.linear_phase(),
            asin_lim: (lim < 1.0).then(|| lim.asin()),
            step,
            turn: (
                step.sin_cos(),
                (wd * step).sin_cos(),
                (-(p.xi / p.omega_ratio) * step).exp(),
            ),
        }
    }

    /// The scales of the margin of the rotated samples ([`Rotor`]). After at most
    /// [`ROTOR_RESEED`] advances a rotated phase is off by a few units in the last place per
    /// advance, about `1e-14` of the scale of each term of `x` and `v`; the margin is `1e-9` of
    /// it, with the rounding of the sample time (`ulp(t)` times the next derivative) on top.
    fn rotation_margin(&self, f: &Flight) -> Margin {
        let c = f.c1.abs() + f.c2.abs();
        let r = self.wd + self.a;
        Margin {
            x: self.amp.abs() + c + self.lim,
            v: self.amp.abs() + r * c,
            acc: self.amp.abs() + r * r * c,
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
    ///
    /// The flight is sampled every `step` (after geometric samples where a quick return is
    /// possible) and each sub-interval where a stop is reached, or the velocity changes sign, is
    /// refined by Brent. The uniform samples are advanced by rotating the phases (`Rotor`)
    /// instead of evaluating `exp`, `sin` and `cos` at each; a sample whose rotated values are
    /// within a safe margin of a sign change is evaluated directly, together with the start of its
    /// sub-interval, and every decision and every Brent search is taken on the direct values: the
    /// contacts are those of the sampling on direct values alone, bit for bit (the test
    /// `rotated_scan_finds_the_sampled_contacts_bit_for_bit`).
    #[inline]
    pub(super) fn next_contact(
        &self,
        f: &Flight,
        from: Stop,
        t_max: f64,
    ) -> Result<Option<(f64, Stop, f64)>> {
        self.next_contact_scan(f, from, t_max, true)
    }

    /// [`Dyn::next_contact`], with the uniform samples rotated (`rotate`) or evaluated directly.
    fn next_contact_scan(
        &self,
        f: &Flight,
        from: Stop,
        t_max: f64,
        rotate: bool,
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
        // Whether `(ua, la, va)` are the direct values at `ta` (else rotated ones), and the
        // rotated phases at `ta` with the uniform steps since they were last evaluated directly.
        let mut direct_at_a = true;
        let mut rotor: Option<(Rotor, usize)> = None;
        let margin = self.rotation_margin(f);
        loop {
            // geometric steps first where a quick return is possible, then uniform
            let (tb, uniform) = match geometric {
                Some(s) if s < self.step => {
                    geometric = Some(4.0 * s);
                    (f.t0 + s, false)
                }
                _ => (ta + self.step, true),
            };
            let tb_clamped = tb.min(t_max);
            #[allow(clippy::float_cmp)]
            let whole = uniform && tb_clamped == tb;
            let tb = tb_clamped;
            if rotate && whole {
                // `tb - f.t0 >= step > near`: the direct `dist(tb)` takes `x - sL` too.
                let (r, n) = match rotor.take() {
                    Some((r, n)) if n < ROTOR_RESEED => (r, n),
                    _ => (Rotor::at(self, f, ta), 0),
                };
                let r = r.advanced();
                let (x, v) = r.xv(self, f);
                rotor = Some((r, n + 1));
                let (ub, lb) = (x - lim, -x - lim);
                let (mx, mv) = margin.at(tb);
                let clear = ub < -mx && lb < -mx && ((va > mv && v > mv) || (va < -mv && v < -mv));
                if clear && tb < t_max {
                    // No stop reached and no turn inside: by the direct values too.
                    ta = tb;
                    (ua, la, va) = (ub, lb, v);
                    direct_at_a = false;
                    continue;
                }
            } else {
                rotor = None;
            }
            if !direct_at_a {
                (ua, la, va) = dist(ta);
                direct_at_a = true;
            }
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

    /// The rotated scan of [`Dyn::next_contact`] finds the contacts of the scan on direct values
    /// (its oracle, `next_contact_scan(.., false)`) bit for bit: time, stop and velocity (or no
    /// contact, or the same error), over damping ratios from 0.01 to 0.9, frequency ratios from 0.05
    /// to 8, amplitude ratios from 0.5 to 20, departures from both stops over a period, and
    /// windows of one to six periods, including long flights (low damping, many samples between
    /// reseeds) and quick returns.
    #[test]
    fn rotated_scan_finds_the_sampled_contacts_bit_for_bit() {
        let (mut cases, mut hits, mut long) = (0, 0, 0);
        for &xi in &[0.01, 0.05, 0.2, 0.4, 0.7, 0.9] {
            for &om in &[0.05, 0.3, 0.8, 1.0, 1.3, 2.5, 8.0] {
                for &sg in &[0.5, 0.99, 1.01, 1.5, 3.0, 20.0] {
                    let d = Dyn::new(&EngineParams::new(xi, om, sg).unwrap());
                    for k in 0..12 {
                        let t0 = TAU * k as f64 / 12.0 + 0.1;
                        for stop in [Stop::Upper, Stop::Lower] {
                            for periods in [1.0, 6.0] {
                                let f = d.depart(t0, stop);
                                let t_max = t0 + periods * TAU;
                                let fast = d.next_contact_scan(&f, stop, t_max, true);
                                let slow = d.next_contact_scan(&f, stop, t_max, false);
                                let bits = |r: &Result<Option<(f64, Stop, f64)>>| match r {
                                    Ok(Some((t, s, v))) => {
                                        format!("{} {s:?} {}", t.to_bits(), v.to_bits())
                                    }
                                    Ok(None) => "none".into(),
                                    Err(e) => format!("error {e}"),
                                };
                                assert_eq!(
                                    bits(&fast),
                                    bits(&slow),
                                    "xi {xi} Omega {om} sigma {sg} t0 {t0} {stop:?}"
                                );
                                cases += 1;
                                if let Ok(Some((t, ..))) = slow {
                                    hits += 1;
                                    if t - t0 > 40.0 * d.step {
                                        long += 1;
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        assert!(
            hits > cases / 3 && long > 20,
            "{cases} cases, {hits} hits, {long} long"
        );
    }
}
