//! The oracle's measurement: quadrature, extremes, the outcome and oscillation of a recorded run,
//! and the initial state near a predicted cycle.

use std::sync::OnceLock;

use super::run::Recorder;
use super::*;

/// The 8-point Gauss–Legendre rule on `[-1, 1]` (nodes ascending, weights) of the library's one
/// generator ([`dfstab::quadrature::gauss_legendre`]), built once.
fn gauss8() -> &'static (Vec<f64>, Vec<f64>) {
    static RULE: OnceLock<(Vec<f64>, Vec<f64>)> = OnceLock::new();
    RULE.get_or_init(|| dfstab::quadrature::gauss_legendre(8).expect("8 points"))
}

/// Maximum of `f` on `[a, b]` near the sample maximum: the larger end, or where the slope of
/// `f` (a central difference) falls through zero inside, located by Brent's root finder
/// ([`dfstab::roots::brent`]). At a maximum the value is insensitive to the location, so the
/// difference quotient's error does not reach it. (The library refines by golden-section
/// search; this is the oracle's own way.)
pub fn interval_max(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let ends = f(a).max(f(b));
    if !(b > a) {
        return ends;
    }
    let d = 1e-6 * (b - a);
    let slope = |t: f64| (f(t + d) - f(t - d)) / (2.0 * d);
    let (sa, sb) = (slope(a), slope(b));
    if !(sa > 0.0 && sb < 0.0) {
        return ends;
    }
    match dfstab::roots::brent(slope, a, b, sa, sb, 1e-12 * (b - a)) {
        Ok(t) => ends.max(f(t)),
        Err(_) => ends,
    }
}

/// The stored pieces (in time order) that overlap `[ta, tb]`.
pub fn overlapping(pieces: &[Stored], ta: f64, tb: f64) -> &[Stored] {
    let i0 = pieces.partition_point(|p| p.t1 < ta);
    let i1 = pieces.partition_point(|p| p.t0 <= tb);
    &pieces[i0..i1.max(i0)]
}

/// Extremes `(max, min)` of component `comp` (or of `beta_c` if `comp` is `None`) over the stored
/// pieces within `[ta, tb]`, refined by [`interval_max`] around the best samples.
pub fn extremes(
    pieces: &[Stored],
    sys: &LoopSystem,
    comp: Option<usize>,
    ta: f64,
    tb: f64,
) -> Option<(f64, f64)> {
    const M: usize = 4;
    let val = |p: &Stored, t: f64| match comp {
        Some(i) => p.step.eval_component(t, i),
        None => p.command(sys, t),
    };
    // (value, piece index, sample time lo, hi)
    let mut best_max: Option<(f64, usize, f64, f64)> = None;
    let mut best_min: Option<(f64, usize, f64, f64)> = None;
    let pieces = overlapping(pieces, ta, tb);
    for (i, p) in pieces.iter().enumerate() {
        let a = p.t0.max(ta);
        let b = p.t1.min(tb);
        if b < a {
            continue;
        }
        let h = (b - a) / M as f64;
        for k in 0..=M {
            let t = if k == M { b } else { a + h * k as f64 };
            let v = val(p, t);
            let lo = (t - h).max(a);
            let hi = (t + h).min(b);
            if best_max.is_none_or(|m| v > m.0) {
                best_max = Some((v, i, lo, hi));
            }
            if best_min.is_none_or(|m| v < m.0) {
                best_min = Some((v, i, lo, hi));
            }
        }
    }
    let (mx, imx, amx, bmx) = best_max?;
    let (mn, imn, amn, bmn) = best_min?;
    let pmx = &pieces[imx];
    let pmn = &pieces[imn];
    let mx = mx.max(interval_max(|t| val(pmx, t), amx, bmx));
    let mn = mn.min(-interval_max(|t| -val(pmn, t), amn, bmn));
    Some((mx, mn))
}

/// Integrals over `[ta, tb]` of the stored pieces: `(int beta_c, int beta_c cos(w (t - ta)),
/// int beta_c sin(w (t - ta)), time on the stops)`, by 8-point Gauss–Legendre quadrature on each
/// piece (the harmonic terms are skipped when `w = 0`).
pub fn integrals(
    pieces: &[Stored],
    sys: &LoopSystem,
    ta: f64,
    tb: f64,
    w: f64,
) -> (f64, f64, f64, f64) {
    let (mut i0, mut ic, mut is, mut stop) = (0.0, 0.0, 0.0, 0.0);
    for p in overlapping(pieces, ta, tb) {
        let a = p.t0.max(ta);
        let b = p.t1.min(tb);
        if b <= a {
            continue;
        }
        if p.on_stop {
            stop += b - a;
        }
        let m = 0.5 * (a + b);
        let h = 0.5 * (b - a);
        let (nodes, weights) = gauss8();
        for (x, wq) in nodes.iter().zip(weights) {
            let t = m + h * x;
            let wt = h * wq;
            let v = p.command(sys, t);
            i0 += wt * v;
            if w != 0.0 {
                let (sn, cn) = (w * (t - ta)).sin_cos();
                ic += wt * v * cn;
                is += wt * v * sn;
            }
        }
    }
    (i0, ic, is, stop)
}

pub(super) fn analyse(
    rec: &Recorder,
    sys: &LoopSystem,
    cfg: &SimConfig,
    t_final: f64,
) -> SimResult {
    let bl = sys.beta_limit;
    let s = &cfg.settings;
    let mut r = SimResult {
        outcome: Outcome::Diverged,
        sigma: None,
        sigma_peak: None,
        beta0_deg: None,
        w: None,
        period: None,
        mean_deg: None,
        stop_fraction: None,
        theta_amp_deg: None,
        events: 0,
        steps: 0,
        steadiness: None,
        cycle_change: None,
        cycles: 0,
        cycle_bias_deg: None,
        bias_switches: 0,
        impacts: 0,
        touches: 0,
        releases: 0,
        t_final,
        window_start: rec.window_start,
    };
    if rec.diverged.is_some() {
        return r;
    }
    let ws = rec.window_start;
    let pieces = &rec.pieces;
    let Some((bmax, bmin)) = extremes(pieces, sys, None, ws, t_final) else {
        r.outcome = Outcome::Equilibrium;
        return r;
    };
    let half_pp = 0.5 * (bmax - bmin);
    r.sigma_peak = Some(half_pp / bl);
    if let Some((tmax, tmin)) = extremes(pieces, sys, Some(1), ws, t_final) {
        r.theta_amp_deg = Some((0.5 * (tmax - tmin)).to_degrees());
    }
    let cs: Vec<SectionCrossing> = rec
        .crossings
        .iter()
        .copied()
        .filter(|c| c.t >= ws)
        .collect();
    let cycles = cs.len().saturating_sub(1);
    let quad = |ta: f64, tb: f64, w: f64| integrals(pieces, sys, ta, tb, w);
    if half_pp <= s.equilibrium_tol * bl {
        r.outcome = Outcome::Equilibrium;
        let (i0, _, _, stop) = quad(ws, t_final, 0.0);
        let span = t_final - ws;
        if span > 0.0 {
            r.mean_deg = Some((i0 / span).to_degrees());
            r.stop_fraction = Some(stop / span);
        }
        return r;
    }
    if cycles < MIN_CYCLES {
        // Too few cycles to measure: decaying or a slow drift?
        let mid = 0.5 * (ws + t_final);
        let first = extremes(pieces, sys, None, ws, mid).map(|(a, b)| a - b);
        let second = extremes(pieces, sys, None, mid, t_final).map(|(a, b)| a - b);
        r.outcome = match (first, second) {
            (Some(f), Some(g)) if g < 0.5 * f => Outcome::Equilibrium,
            _ => Outcome::Oscillation,
        };
        let (i0, _, _, stop) = quad(ws, t_final, 0.0);
        let span = t_final - ws;
        r.mean_deg = Some((i0 / span).to_degrees());
        r.stop_fraction = Some(stop / span);
        return r;
    }
    let ta = cs[0].t;
    let tb = cs[cycles].t;
    let span = tb - ta;
    let w = 2.0 * PI * cycles as f64 / span;
    let (i0, ic, is, stop) = quad(ta, tb, w);
    let amp = (2.0 / span) * ic.hypot(is);
    r.cycles = cycles;
    r.w = Some(w);
    r.period = Some(span / cycles as f64);
    r.sigma = Some(amp / bl);
    r.beta0_deg = Some(amp.to_degrees());
    r.mean_deg = Some((i0 / span).to_degrees());
    r.stop_fraction = Some(stop / span);
    // Per-cycle amplitudes.
    let amps: Vec<f64> = cs
        .windows(2)
        .filter_map(|p| extremes(pieces, sys, None, p[0].t, p[1].t).map(|(a, b)| 0.5 * (a - b)))
        .collect();
    let (amax, amin, asum) = amps.iter().fold((f64::MIN, f64::MAX, 0.0), |acc, &a| {
        (acc.0.max(a), acc.1.min(a), acc.2 + a)
    });
    let amean = asum / amps.len() as f64;
    r.steadiness = Some(if amean > 0.0 {
        (amax - amin) / amean
    } else {
        0.0
    });
    // Per-cycle bias and its sign changes.
    let means: Vec<f64> = cs
        .windows(2)
        .map(|p| quad(p[0].t, p[1].t, 0.0).0 / (p[1].t - p[0].t))
        .collect();
    r.cycle_bias_deg = Some(
        means
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()))
            .to_degrees(),
    );
    let mut last_positive: Option<bool> = None;
    for m in &means {
        if m.abs() > 1e-3 * bl {
            let positive = *m > 0.0;
            if last_positive.is_some_and(|p| p != positive) {
                r.bias_switches += 1;
            }
            last_positive = Some(positive);
        }
    }
    // Cycle-to-cycle change of the section state over the last three pairs.
    let theta_amp = r.theta_amp_deg.unwrap_or(0.0).to_radians().max(1e-300);
    let period = span / cycles as f64;
    let mut change: f64 = 0.0;
    let n = cs.len();
    for k in n.saturating_sub(3)..n {
        if k < 2 {
            continue;
        }
        let (a, b, c) = (&cs[k - 2], &cs[k - 1], &cs[k]);
        let dp = ((c.t - b.t) - (b.t - a.t)).abs() / period;
        let dth = (c.y[1] - b.y[1]).abs() / theta_amp;
        let db = (c.y[3] - b.y[3]).abs() / bl;
        let dbd = (c.y[4] - b.y[4]).abs() / (w * bl);
        change = change.max(dp).max(dth).max(db).max(dbd);
    }
    r.cycle_change = Some(change);
    // Decaying: the last few per-cycle amplitudes fall monotonically, and the last is below half
    // the first of the window.
    let tail = &amps[amps.len().saturating_sub(MIN_CYCLES)..];
    let falling = tail.windows(2).all(|p| p[1] < p[0]);
    let decaying = falling && amps.last().copied().unwrap_or(0.0) < 0.5 * amps[0];
    r.outcome = if decaying {
        Outcome::Equilibrium
    } else if change <= s.cycle_tol {
        Outcome::LimitCycle
    } else {
        Outcome::Oscillation
    };
    r
}

/// An initial state on the linearised limit cycle predicted by harmonic balance (eq. 28), for the
/// loop, vehicle and stop angle of `cfg` (its initial state and disturbance are not used).
///
/// With `beta_c = beta0 sin(w t)`, `beta0 = sigma beta_l` (eq. 7) and `theta_p = 0`, eqs. (5)-(6)
/// give the attitude phasor `Theta = -beta0 / (a0 + j a1 w)`; eqs. (1)-(2) then give the normal
/// velocity phasor `Y' = [(na + nar s) - (cf/cm)(s^2 - pd s + ps)] Theta / (s - nd - cf pnr / cm)` at
/// `s = j w` (eliminating `gamma`, in the coefficient names of [`dfstab::vehicle`]); the engine takes the
/// linear response `wn^2/(wn^2 - w^2 + 2 j xi wn w) beta0`, put on the stop (at rest) if it lies
/// beyond it. The state returned is the value of these sinusoids at `t = 0`, where `beta_c` crosses
/// zero upwards.
///
/// # Errors
///
/// `sigma`, `w` not finite and positive; `xi`, `wn`, `beta_limit_deg` out of range; a vehicle with
/// `control_moment = 0` or a singular `y'` relation.
pub fn near_cycle_initial(cfg: &SimConfig, sigma: f64, w: f64) -> Result<InitialState> {
    let (vehicle, xi, wn, beta_limit_deg, a0, a1) = (
        &cfg.vehicle,
        cfg.xi,
        cfg.wn,
        cfg.beta_limit_deg,
        cfg.a0,
        cfg.a1,
    );
    require_positive("sigma", sigma)?;
    require_positive("w", w)?;
    require_positive("wn", wn)?;
    if !(xi.is_finite() && xi >= 0.0) {
        return Err(Error::invalid("xi", xi, "must be a finite number >= 0"));
    }
    if !(beta_limit_deg.is_finite() && beta_limit_deg > 0.0 && beta_limit_deg <= 90.0) {
        return Err(Error::invalid(
            "beta_limit_deg",
            beta_limit_deg,
            "must be in (0, 90]",
        ));
    }
    let c = vehicle.values();
    let (nd, na, nar, cf, pnr, ps, pd, cm) = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]);
    if !(cm.is_finite() && cm != 0.0) {
        return Err(Error::invalid(
            "control_moment",
            cm,
            "must be non-zero for a cycle start",
        ));
    }
    let bl = beta_limit_deg.to_radians();
    let beta0 = sigma * bl;
    let s = Complex64::new(0.0, w);
    let auto = Complex64::new(a0, a1 * w);
    if auto.norm() == 0.0 {
        return Err(Error::invalid("a0", a0, "a0 + j a1 w must be non-zero"));
    }
    let theta = -beta0 / auto;
    let den = s - nd - cf * pnr / cm;
    if den.norm() == 0.0 {
        return Err(Error::Numerical {
            what: "near_cycle_initial",
            detail: "singular normal-velocity relation at this frequency".into(),
        });
    }
    let ydot = ((na + nar * s) - (cf / cm) * (s * s - pd * s + ps)) * theta / den;
    let e = Complex64::new(wn * wn, 0.0) / Complex64::new(wn * wn - w * w, 2.0 * xi * wn * w);
    let beta = e * beta0;
    let (mut b, mut bd) = (beta.im, (s * beta).im);
    if b.abs() >= bl {
        b = bl.copysign(b);
        bd = 0.0;
    }
    let start = InitialState {
        y_dot: ydot.im,
        theta_deg: theta.im.to_degrees(),
        theta_dot_deg_s: (s * theta).im.to_degrees(),
        beta_deg: b.to_degrees().clamp(-beta_limit_deg, beta_limit_deg),
        beta_dot_deg_s: bd.to_degrees(),
    };
    // Regression: `--near-cycle 1e308:1e308` overflowed to a NaN start and was reported as an
    // invalid `y_dot0`, a parameter the user never set. Name the cycle's own values instead.
    let finite = [
        start.y_dot,
        start.theta_deg,
        start.theta_dot_deg_s,
        start.beta_deg,
        start.beta_dot_deg_s,
    ]
    .iter()
    .all(|x| x.is_finite());
    if !finite {
        return Err(Error::invalid(
            "sigma",
            sigma,
            format!(
                "with w = {} rad/s the start on the linearised cycle overflows (not finite)",
                w
            ),
        ));
    }
    Ok(start)
}
