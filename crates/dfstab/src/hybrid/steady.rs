//! The settled periodic response of the forced engine by Newton's method on its period map
//! ([`engine_steady_state`], the oracle of the closed form of Appendix A).
//!
//! The search is not on the time domain's shared Newton solver (`time::newton`, which `hybrid`
//! could not import without a `hybrid <-> time` cycle anyway): each of its iterations chooses
//! between a plain period, a chord step with a reused finite-difference (or exact free-engine)
//! Jacobian and a restart from the transient, and switches the integration tolerance once on the
//! way (see [`engine_steady_state`]'s method). That solver's iteration is one Newton direction per
//! step with a line search or a step bound; the plain periods, which are most of the iterations
//! here (after a dwell the map's Jacobian vanishes), have no place in it.

#![allow(clippy::float_cmp)]

use super::forced::{harmonic, Fourier, NH};
use super::*;
use crate::error::{require_positive, Error, Result};
use std::f64::consts::PI;

/// Integrates one period `tau` in `[0, 1]` from `s` at `tau = 0`; returns the end state and mode.
fn period<O>(
    driver: &mut HybridDriver<'_, SinusoidalEngine, 2>,
    s: [f64; 2],
    h0: f64,
    steps: &mut usize,
    observer: O,
) -> Result<([f64; 2], Mode, Mode)>
where
    O: FnMut(&Piece<2>) -> Control,
{
    driver.set_step_proposal(h0);
    driver.reset(0.0, s)?;
    let mode0 = driver.mode();
    driver.run(1.0, observer)?;
    *steps += driver.counts().ode.accepted;
    Ok((driver.state(), mode0, driver.mode()))
}

fn scaled_norm(d: [f64; 2]) -> f64 {
    d[0].abs().max(d[1].abs() / (2.0 * PI))
}

fn clamp_start(s: [f64; 2], lim: f64) -> [f64; 2] {
    [s[0].clamp(-lim, lim), s[1]]
}

/// Loose-map residual below which the search switches to the tight tolerances.
const SWITCH_TOL: f64 = 1e-7;
/// Contraction per period below which plain periods are used instead of Newton steps.
const PLAIN_RATIO: f64 = 0.05;

/// State of the fixed-point search of [`engine_steady_state`].
struct Search {
    loose: bool,
    jac: Option<[[f64; 2]; 2]>,
    /// `jac` is the exact matrix of the free engine (valid only for non-impacting periods).
    jac_linear: bool,
    last_norm: f64,
    newton_last: bool,
    plain_until: usize,
    next_plain_block: usize,
}

impl Search {
    fn new(loose: bool) -> Self {
        Self {
            loose,
            jac: None,
            jac_linear: false,
            last_norm: f64::INFINITY,
            newton_last: false,
            plain_until: 0,
            next_plain_block: 40,
        }
    }
}

/// Newton step `s - (J - I)^-1 r` for `P(s) = s`, or `None` if singular, implausibly long or
/// beyond the stops.
fn newton_step(j: [[f64; 2]; 2], s: [f64; 2], r: [f64; 2], lim: f64) -> Option<[f64; 2]> {
    let a = [[j[0][0] - 1.0, j[0][1]], [j[1][0], j[1][1] - 1.0]];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    if !(det.is_finite() && det.abs() > 1e-12) {
        return None;
    }
    let ds0 = -(a[1][1] * r[0] - a[0][1] * r[1]) / det;
    let ds1 = -(-a[1][0] * r[0] + a[0][0] * r[1]) / det;
    let big = 4.0 * lim.max(1.0);
    if !(ds0.is_finite() && ds1.is_finite() && ds0.abs() <= big && ds1.abs() <= 2.0 * PI * big) {
        return None;
    }
    let next = [s[0] + ds0, s[1] + ds1];
    // A step beyond the stops is not trusted (near grazing the map is not smooth).
    if next[0].abs() > lim {
        return None;
    }
    Some(next)
}

/// The settled periodic response of the open-loop engine, by integration (the oracle for the
/// closed-form steady state of Appendix A).
///
/// Nondimensional form, eqs. (A4)-(A8): `tau = w t / (2 pi)`, `Omega = w / wn` (`omega_ratio`),
/// `sigma = beta0 / beta_l`, `delta = beta / beta0`, so that `delta'' + 2 xi (2 pi / Omega) delta' +
/// (2 pi / Omega)^2 delta = (2 pi / Omega)^2 sin(2 pi tau)` with `|delta| <= 1 / sigma` and the stop
/// logic of eq. (4). `start = [delta, d delta / d tau]` at `tau = 0`.
///
/// # Method
///
/// The period map `P` (state at `tau = 0` to state at `tau = 1`; the mode at `tau = 0` is always
/// free, since `sin 0 = 0` lies strictly between the stops) is integrated with [`HybridDriver`].
/// Each period starts afresh at `tau = 0` with a fixed first step, so `P` is a deterministic
/// function of the state. The fixed point `P(s) = s` is found as follows:
///
/// 1. Transient periods use the looser `transient_rtol` (default 1e-9, about 2.4 times fewer steps);
///    once the cycle-to-cycle change is below 1e-7 (or a dwell has occurred) the search switches to
///    the tight tolerances of `hybrid.ode` for the rest.
/// 2. A period containing a dwell collapses the map to a point (the engine leaves the stop from
///    rest at a release time set by the forcing alone), so its Jacobian vanishes and a plain period
///    is the Newton step. After a touch the map has rank one.
/// 3. If the linear orbit fits inside the stops (`sigma A < 1`, eq. (A10)), a period that never
///    reaches a stop is affine in the state, with the exact monodromy matrix `exp(A)` of the free
///    engine (eq. (A6)): one Newton step lands on the linear fixed point, and the search goes
///    straight to the tight tolerances.
/// 4. When the plain contraction per period is below 0.05 (measured from successive residuals, or
///    from the spectral radius of the Jacobian) plain periods are used: they beat a chord iteration.
/// 5. Otherwise Newton's method uses the 2x2 monodromy matrix from one-sided finite differences (two
///    extra periods; perturbations point inward at a stop), reused while the residual falls by at
///    least a factor 5 per iteration and recomputed otherwise. A singular or implausibly long
///    Newton step, or one that lands beyond the stops, falls back to a plain period; a Newton step
///    that increases the residual is followed by four plain periods and a fresh Jacobian.
/// 6. Converged means a tight period with cycle-to-cycle change at most `periodic_tol` and the same
///    mode at both ends. If it was reached by a Newton step and the monodromy matrix has spectral
///    radius >= 1 (a saddle, which plain integration would leave), it is rejected and the search
///    restarts from the first transient state with 40 plain periods before Newton is allowed again.
///    As a safeguard against accelerated steps that cycle (near grazing the map has a square-root
///    singularity), after 40 periods without convergence, and every 80 after that, a block of 20
///    plain periods is inserted.
///
/// The converged period itself is the returned orbit: its events, its Fourier coefficients
/// (8-point Gauss–Legendre on every free piece of every accepted step, exact to rounding for the
/// dense-output polynomial times harmonics up to the 9th with `h_max <= 1/16`, and exact integrals
/// over dwells) and its pieces, used by [`IntegratedOrbit::delta_at`]. The accuracy is that of the
/// integration (`rtol` 1e-12 by default): amplitudes and phases agree with eqs. (A9)-(A11) to about
/// 1e-12 in the linear mode.
///
/// # Several steady states
///
/// For some parameters more than one periodic response attracts: a non-impacting and an impacting
/// one above resonance for `sigma A` slightly below and above 1, and asymmetric one-sided orbits
/// near grazing (see the reading notes). This function returns the attracting orbit that the
/// (Newton-accelerated) iteration from `start` reaches; another `start` may give another orbit.
/// Use [`IntegratedOrbit::kind`], `gamma_mean` and the events to tell them apart.
///
/// # Example
///
/// ```
/// use dfstab::hybrid::{engine_steady_state, ResponseKind, SteadyStateSettings};
/// // Figure 4(a) of the paper: xi = 0.4, Omega = 1.2, sigma = 2 (a 45-degree stop).
/// let orbit = engine_steady_state(
///     0.4, 1.2, 2.0, std::f64::consts::FRAC_PI_4, [0.0, 0.0], &SteadyStateSettings::default(),
/// )?;
/// assert_eq!(orbit.kind, ResponseKind::Dwelling);
/// assert!(orbit.periodicity_residual <= 1e-12);
/// // Released where sin(2 pi tau) falls through 1/sigma, at tau = 5/12.
/// assert!((orbit.events[1].tau - 5.0 / 12.0).abs() < 1e-12);
/// let g1 = orbit.gamma_fundamental; // amplitude and phase of gamma = sin(beta)
/// assert!(g1.amplitude > 0.0 && g1.phase < 0.0); // the engine lags
/// # Ok::<(), dfstab::Error>(())
/// ```
///
/// # Errors
///
/// Parameters outside their ranges (`xi`, `omega_ratio`, `sigma` finite and `> 0`; `beta_limit_rad`
/// in `(0, pi/2]`; `start` finite with `|delta| <= 1/sigma`) are [`Error::InvalidParameter`] naming
/// the parameter. No convergence within `max_periods` is [`Error::NoConvergence`].
pub fn engine_steady_state(
    xi: f64,
    omega_ratio: f64,
    sigma: f64,
    beta_limit_rad: f64,
    start: [f64; 2],
    settings: &SteadyStateSettings,
) -> Result<IntegratedOrbit> {
    require_positive("xi", xi)?;
    require_positive("omega_ratio", omega_ratio)?;
    require_positive("sigma", sigma)?;
    if !(beta_limit_rad.is_finite() && beta_limit_rad > 0.0 && beta_limit_rad <= PI / 2.0) {
        return Err(Error::invalid(
            "beta_limit_rad",
            beta_limit_rad,
            "must be in (0, pi/2]",
        ));
    }
    let lim = 1.0 / sigma;
    for (i, v) in start.iter().enumerate() {
        if !v.is_finite() {
            return Err(Error::invalid(
                format!("start[{i}]"),
                *v,
                "must be a finite number",
            ));
        }
    }
    if start[0].abs() > lim {
        return Err(Error::invalid(
            "start[0]",
            start[0],
            format!("must satisfy |delta| <= 1/sigma = {lim}"),
        ));
    }
    if !(settings.periodic_tol.is_finite() && settings.periodic_tol > 0.0) {
        return Err(Error::invalid(
            "periodic_tol",
            settings.periodic_tol,
            "must be a finite number > 0",
        ));
    }
    let sys = SinusoidalEngine {
        wn: 2.0 * PI / omega_ratio,
        xi,
        beta_limit: lim,
        beta0: 1.0,
        omega: 2.0 * PI,
    };
    let linear_amplitude = 1.0
        / (4.0 * xi * xi * omega_ratio * omega_ratio + (1.0 - omega_ratio * omega_ratio).powi(2))
            .sqrt();
    let mut tight = settings.hybrid;
    // Keeps the 8-point Gauss–Legendre quadrature of the 9th harmonic exact to rounding.
    tight.ode.h_max = tight.ode.h_max.min(1.0 / 16.0);
    let mut loose = tight;
    let (lt, tt) = (&mut loose.ode.tolerances, tight.ode.tolerances);
    lt.rtol = settings.transient_rtol.max(tt.rtol);
    lt.atol = tt.atol * (lt.rtol / tt.rtol);
    let use_loose = lt.rtol > tt.rtol;
    let mut driver = HybridDriver::new(&sys, 0.0, start, tight)?;
    let mut driver_loose = HybridDriver::new(&sys, 0.0, start, loose)?;
    let h0 = (1.0f64 / 64.0).min(settings.hybrid.ode.h_max);
    let mut steps = 0usize;
    let mut periods = 0usize;
    let budget = settings.max_periods.max(2);
    let no_obs = |_: &Piece<2>| Control::Continue;

    let mut s = start;
    for _ in 0..settings.warmup_periods {
        s = period(&mut driver_loose, s, h0, &mut steps, no_obs)?.0;
        periods += 1;
    }
    let first_transient = s;
    // Pieces of the latest tight period: the converged one is the returned orbit.
    let mut pieces: Vec<(f64, f64, DenseStep<2>, Mode)> = Vec::with_capacity(64);
    let mut state = Search::new(use_loose);
    let mut converged: Option<(f64, Option<f64>)> = None;
    while periods < budget {
        pieces.clear();
        let d = if state.loose {
            &mut driver_loose
        } else {
            &mut driver
        };
        let record = !state.loose;
        let (p, m0, m1) = period(d, s, h0, &mut steps, |piece: &Piece<2>| {
            if record {
                pieces.push((piece.t0, piece.t1, *piece.step, piece.mode));
            }
            Control::Continue
        })?;
        periods += 1;
        let dwelt = d.events().iter().any(|e| e.kind == EventKind::Arrive);
        let free_period = d.events().is_empty();
        let r = [p[0] - s[0], p[1] - s[1]];
        let nr = scaled_norm(r);
        if !state.loose && nr <= settings.periodic_tol && m0 == m1 {
            // The exact linear matrix describes the orbit only if it is non-impacting too.
            let radius = if dwelt {
                Some(0.0)
            } else if state.jac_linear && !free_period {
                None
            } else {
                state.jac.map(spectral_radius)
            };
            if state.newton_last && radius.is_some_and(|rho| rho >= 1.0) && periods < budget {
                // Newton's method found a saddle: start again from the transient with plain periods.
                s = first_transient;
                state = Search::new(use_loose);
                state.plain_until = periods + 40;
                state.next_plain_block = periods + 120;
                continue;
            }
            converged = Some((nr, radius));
            break;
        }
        let stalled = nr < 1e-5 && nr > 0.5 * state.last_norm;
        if state.loose && (nr <= SWITCH_TOL || dwelt || stalled) {
            // Close to the loose map's fixed point (or no longer approaching it at the loose
            // tolerance's resolution): continue with the tight map.
            state.loose = false;
            state.last_norm = f64::INFINITY;
        }
        let q = nr / state.last_norm;
        state.last_norm = nr;
        if state.newton_last && q > 1.0 {
            // The last Newton step made things worse (a change of impact structure, or a map that
            // is not smooth here): a few plain periods, then a fresh Jacobian.
            state.plain_until = state.plain_until.max(periods + 4);
            state.jac = None;
        }
        state.newton_last = false;
        if periods >= state.next_plain_block {
            // Safeguard against accelerated steps that cycle (e.g. near grazing, where the map has a
            // square-root singularity): a block of plain periods, the physical dynamics.
            state.plain_until = periods + 20;
            state.next_plain_block = periods + 80;
            state.jac = None;
        }
        if free_period && periods >= state.plain_until && sigma * linear_amplitude < 1.0 {
            // The period never reached a stop: the map is affine there, with the exact monodromy
            // matrix exp(A) of eq. (A6). One Newton step lands on the linear fixed point, which is
            // a valid orbit because it fits inside the stops (sigma A < 1, eq. (A10)).
            let j = linear_monodromy(xi, 2.0 * PI / omega_ratio);
            state.jac = Some(j);
            state.jac_linear = true;
            if let Some(next) = newton_step(j, s, r, lim) {
                s = next;
                state.newton_last = true;
                if state.loose {
                    state.loose = false;
                    state.last_norm = f64::INFINITY;
                }
            } else {
                s = p;
            }
            continue;
        }
        // A dwell collapses the map to a point (Jacobian zero), and a fast plain contraction needs no
        // Newton step: take a plain period.
        if dwelt || periods < state.plain_until || (q < PLAIN_RATIO && state.jac.is_none()) {
            s = p;
            continue;
        }
        if state.jac.is_none() || state.jac_linear || q > 0.2 {
            if periods + 2 > budget {
                break;
            }
            let d = if state.loose {
                &mut driver_loose
            } else {
                &mut driver
            };
            let j = fd_jacobian(d, s, p, lim, h0, &mut steps)?;
            periods += 2;
            state.jac = Some(j);
            state.jac_linear = false;
            if spectral_radius(j) < PLAIN_RATIO {
                // Plain periods converge faster than a chord iteration.
                s = p;
                continue;
            }
        }
        let j = state.jac.unwrap_or([[0.0; 2]; 2]);
        s = match newton_step(j, s, r, lim) {
            Some(next) => {
                state.newton_last = true;
                next
            }
            None => p,
        };
    }
    let Some((residual, radius)) = converged else {
        return Err(Error::NoConvergence {
            solver: "engine_steady_state (Newton on the period map)",
            detail: format!(
                "no period-1 response within max_periods = {budget} (the response may be \
                 subharmonic or chaotic at light damping, or the budget too small) \
                 (xi = {xi}, Omega = {omega_ratio}, sigma = {sigma}); last state {s:?}"
            ),
        });
    };

    // The converged period: Fourier coefficients from its pieces; its events are the driver's.
    let mut fourier = Fourier::new(beta_limit_rad * sigma);
    for (t0, t1, st, mode) in &pieces {
        match mode {
            Mode::Free => fourier.add_flow(*t0, *t1, st),
            Mode::OnUpperStop | Mode::OnLowerStop => fourier.add_const(*t0, *t1, st.y0[0]),
        }
    }
    let pieces: Vec<(f64, f64, DenseStep<2>)> =
        pieces.into_iter().map(|(a, b, st, _)| (a, b, st)).collect();
    let events: Vec<OrbitEvent> = driver
        .events()
        .iter()
        .map(|e| OrbitEvent {
            tau: e.t.rem_euclid(1.0),
            kind: e.kind,
            stop: e.stop,
            speed: e.speed,
        })
        .collect();
    let kind = if events.iter().any(|e| e.kind == EventKind::Arrive) {
        ResponseKind::Dwelling
    } else if events.is_empty() {
        ResponseKind::NonImpacting
    } else {
        ResponseKind::Touching
    };
    let gamma_harmonics = (2..NH)
        .map(|k| harmonic(k, fourier.gc[k], fourier.gs[k]))
        .collect();
    Ok(IntegratedOrbit {
        xi,
        omega_ratio,
        sigma,
        beta_limit_rad,
        start: s,
        kind,
        events,
        delta_mean: fourier.dc[0],
        delta_fundamental: harmonic(1, fourier.dc[1], fourier.ds[1]),
        gamma_mean: fourier.gc[0],
        gamma_fundamental: harmonic(1, fourier.gc[1], fourier.gs[1]),
        gamma_harmonics,
        periodicity_residual: residual,
        monodromy_radius: radius,
        periods,
        steps,
        pieces,
    })
}

/// One-sided finite-difference monodromy matrix at `s` (with `p = P(s)`), perturbing inward at a stop.
fn fd_jacobian(
    driver: &mut HybridDriver<'_, SinusoidalEngine, 2>,
    s: [f64; 2],
    p: [f64; 2],
    lim: f64,
    h0: f64,
    steps: &mut usize,
) -> Result<[[f64; 2]; 2]> {
    let mut j = [[0.0; 2]; 2];
    let scales = [lim.max(1e-3), 2.0 * PI * lim.max(1e-3)];
    for col in 0..2 {
        let mut e = 1e-7 * scales[col];
        let mut q = s;
        if col == 0 && s[0] + e > lim {
            e = -e;
        }
        if col == 1 && s[0] >= lim {
            e = -e.abs();
        }
        if col == 1 && s[0] <= -lim {
            e = e.abs();
        }
        q[col] += e;
        let q = clamp_start(q, lim);
        let e_eff = q[col] - s[col];
        if e_eff == 0.0 {
            continue;
        }
        let (pq, _, _) = period(driver, q, h0, steps, |_: &Piece<2>| Control::Continue)?;
        j[0][col] = (pq[0] - p[0]) / e_eff;
        j[1][col] = (pq[1] - p[1]) / e_eff;
    }
    Ok(j)
}

/// Exact monodromy matrix `exp(A)` over one period of the free engine `delta'' + 2 xi k delta' +
/// k^2 delta = forcing` (`k = 2 pi / Omega`), with `A = [[0, 1], [-k^2, -2 xi k]]`.
fn linear_monodromy(xi: f64, k: f64) -> [[f64; 2]; 2] {
    // A = mu I + B with mu = -xi k and B^2 = d I, d = (xi^2 - 1) k^2.
    let mu = -xi * k;
    let d = (xi * xi - 1.0) * k * k;
    let (c, sn) = if d < 0.0 {
        let w = (-d).sqrt();
        (w.cos(), w.sin() / w)
    } else if d > 0.0 {
        let w = d.sqrt();
        (w.cosh(), w.sinh() / w)
    } else {
        (1.0, 1.0)
    };
    let e = mu.exp();
    let b = [[xi * k, 1.0], [-k * k, -xi * k]];
    [
        [e * (c + sn * b[0][0]), e * sn * b[0][1]],
        [e * sn * b[1][0], e * (c + sn * b[1][1])],
    ]
}

fn spectral_radius(j: [[f64; 2]; 2]) -> f64 {
    let tr = j[0][0] + j[1][1];
    let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        let r = disc.sqrt();
        (0.5 * tr + r).abs().max((0.5 * tr - r).abs())
    } else {
        det.abs().sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_monodromy_matches_finite_differences_of_the_map() {
        for &(xi, om) in &[(0.2, 0.6), (0.7, 2.0), (1.0, 1.0), (1.5, 0.8)] {
            let k = 2.0 * PI / om;
            let j = linear_monodromy(xi, k);
            // Far-away stops: the engine is linear.
            let sys = SinusoidalEngine {
                wn: k,
                xi,
                beta_limit: 1e6,
                beta0: 1.0,
                omega: 2.0 * PI,
            };
            let mut d =
                HybridDriver::new(&sys, 0.0, [0.0, 0.0], HybridSettings::default()).unwrap();
            let mut steps = 0;
            let p0 = period(&mut d, [0.0, 0.0], 0.01, &mut steps, |_| Control::Continue)
                .unwrap()
                .0;
            for col in 0..2 {
                let mut s = [0.0, 0.0];
                s[col] = 1.0;
                let p = period(&mut d, s, 0.01, &mut steps, |_| Control::Continue)
                    .unwrap()
                    .0;
                for row in 0..2 {
                    let fd = p[row] - p0[row];
                    assert!(
                        (fd - j[row][col]).abs() < 1e-9 * (1.0 + j[row][col].abs()),
                        "xi {xi} om {om} ({row},{col}): {fd} vs {}",
                        j[row][col]
                    );
                }
            }
        }
    }

    #[test]
    fn spectral_radius_of_known_matrices() {
        assert!((spectral_radius([[0.5, 0.0], [0.0, -0.8]]) - 0.8).abs() < 1e-15);
        // Rotation scaled by 0.3: complex pair of modulus 0.3.
        let (s, c) = 0.7f64.sin_cos();
        let r = spectral_radius([[0.3 * c, -0.3 * s], [0.3 * s, 0.3 * c]]);
        assert!((r - 0.3).abs() < 1e-15);
    }
}
