//! Branch enumeration: every steady state at a point with unique branch labels, the default
//! branch the paper's rule describes, the impacting attractors, and the cost limits that refuse
//! what would not finish in useful time.

use super::*;

/// Smallest engine damping ratio of the closed-form steady state (and so of the describing
/// function). Found by the `numerics` fuzz target: at `xi` of 1e-15 and below one harmonic-balance
/// search of a coarse table did not finish in 100 s, while 1e-10 took 3 ms.
pub const MIN_XI: f64 = 1e-6;

/// Most engine periods of free motion per forcing period that [`steady_state`] scans for contacts
/// (about a second of work). The free motion lasts about `(2/pi) asin(1/sigma)` of the forcing period
/// for `sigma > 1` (all of it below), i.e. that fraction over `Omega` engine periods.
pub const MAX_FREE_PERIODS: f64 = 1e6;

/// Refuses an impacting steady state whose contact scan would exceed [`MAX_FREE_PERIODS`]; the
/// describing function there is the quasi-static limit ([`crate::quasistatic`]).
pub(super) fn require_affordable(p: &EngineParams) -> Result<()> {
    let free = if p.sigma > 1.0 {
        std::f64::consts::FRAC_2_PI * p.limit().asin()
    } else {
        1.0
    };
    let periods = free / p.omega_ratio;
    if periods > MAX_FREE_PERIODS {
        return Err(Error::invalid(
            "omega-ratio",
            p.omega_ratio,
            format!(
                "the impacting steady state at sigma = {} is computed for omega-ratio >= {:.3e} \
                 ({periods:.2e} engine periods of free motion per forcing period here, limit \
                 {MAX_FREE_PERIODS:e}); its describing function there is the quasi-static limit",
                p.sigma,
                free / MAX_FREE_PERIODS
            ),
        ));
    }
    Ok(())
}

/// Smallest frequency ratio `Omega` at which the steady states are enumerated
/// ([`all_steady_states`], [`impacting_attractors`]). The searches scan the free motion between
/// contacts, about `1/Omega` engine periods per forcing period, so their cost grows as `1/Omega`:
/// about 0.25 s at `1e-3`, 2 s at `1e-4`; below this they are refused rather than left to run.
pub const MIN_ENUMERATION_OMEGA: f64 = 1e-3;

/// Smallest damping ratio `xi` at which every steady state is enumerated ([`all_steady_states`]).
/// With less damping the free motion between contacts hardly decays and
/// the touch-only searches multiply: harmonic balance on every branch of a 16 x 16 table took 1 s at
/// `xi = 0.4`, 2 s at `0.05`, 4 s at `0.01` and 31 s at `2e-308` on a loaded machine (found by the
/// `numerics` fuzz target). The default
/// branch ([`steady_state`]) is answered for any `xi` in (0, 1).
pub const MIN_ENUMERATION_XI: f64 = 0.01;

/// Refuses damping ratios below [`MIN_ENUMERATION_XI`] for the full enumeration, then as
/// [`require_enumerable`].
pub(super) fn require_fully_enumerable(p: &EngineParams) -> Result<()> {
    if p.xi < MIN_ENUMERATION_XI {
        return Err(Error::invalid(
            "xi",
            p.xi,
            format!(
                "every steady state is enumerated for xi >= {MIN_ENUMERATION_XI} only (below, the \
                 free motion hardly decays and the searches multiply); the default branch is \
                 answered for any xi in (0, 1)"
            ),
        ));
    }
    require_enumerable(p)
}

/// Refuses frequency ratios below [`MIN_ENUMERATION_OMEGA`] (the enumeration would not finish in
/// useful time).
pub(super) fn require_enumerable(p: &EngineParams) -> Result<()> {
    if p.omega_ratio < MIN_ENUMERATION_OMEGA {
        return Err(Error::invalid(
            "omega-ratio",
            p.omega_ratio,
            format!(
                "every steady state is enumerated for omega-ratio >= {MIN_ENUMERATION_OMEGA} \
                 only (the cost grows as 1/omega-ratio)"
            ),
        ));
    }
    Ok(())
}

/// Every period-one steady state at `p`: linear (if `A <= 1/sigma`), the orbits with a rest, and every
/// touch-only orbit with up to [`MAX_CONTACTS_PER_PERIOD`] contacts per half period (symmetric) or
/// period, with their stability. Mirror images of non-symmetric orbits are listed separately.
/// See the module docs for the method. Cost: about a millisecond.
///
/// # Errors
///
/// Invalid parameters, and `xi` below [`MIN_ENUMERATION_XI`] or `Omega` below
/// [`MIN_ENUMERATION_OMEGA`] (refused for their cost).
pub fn all_steady_states(p: &EngineParams) -> Result<Vec<SteadyState>> {
    require_fully_enumerable(p)?;
    enumerate_steady_states(p)
}

/// [`all_steady_states`] without the damping floor (the last resort of [`steady_state`], which
/// answers for any `xi`).
pub(super) fn enumerate_steady_states(p: &EngineParams) -> Result<Vec<SteadyState>> {
    p.validate()?;
    require_enumerable(p)?;
    let d = Dyn::new(p);
    let mut out = Vec::new();
    if p.linear_amplitude() <= p.limit() {
        out.push(linear_state(p));
    }
    out.extend(dwell_orbits(p, &d)?);
    for (u, tg) in touch_fixed_points(&d)? {
        if let Some(st) = touch_state(p, &d, u, tg)? {
            push_unique(&mut out, st, p);
        }
    }
    label_branches(&mut out);
    Ok(out)
}

/// Makes branch labels unique: non-attracting orbits get `-unstable` (or `-marginal`), and further
/// duplicates `-2`, `-3`, ... in the order found. An attracting orbit alone of its kind keeps the
/// plain label, which is what [`steady_state`] reports.
pub(super) fn label_branches(states: &mut [SteadyState]) {
    for s in states.iter_mut() {
        s.branch.attraction = s.stability;
    }
    for i in 0..states.len() {
        let mut k = 1;
        for j in i + 1..states.len() {
            if states[j].branch == states[i].branch {
                k += 1;
                states[j].branch.index = k;
            }
        }
    }
}

pub(super) fn push_unique(out: &mut Vec<SteadyState>, st: SteadyState, p: &EngineParams) {
    let key = state_key(&st);
    if out.iter().any(|o| keys_equal(&state_key(o), &key)) {
        return;
    }
    let mirror = (!st.symmetric).then(|| {
        let full: Vec<_> = st
            .events
            .iter()
            .filter(|e| e.kind == EventKind::Touch)
            .map(|e| (e.tau * TAU, e.stop, None))
            .collect();
        (full, st.floquet_multiplier)
    });
    out.push(st);
    if let Some((full, mu)) = mirror {
        if full.len() == out.last().map_or(0, |s| s.contacts_per_period) {
            let m = mirror_state(p, &full, mu);
            let mk = state_key(&m);
            if !out.iter().any(|o| keys_equal(&state_key(o), &mk)) {
                out.push(m);
            }
        }
    }
}

/// The steady state the engine settles on, for describing-function work (fast path).
///
/// Tie-break when several attract: the paper's rule first. In order:
/// 1. `A <= 1/sigma`: the linear response (eq. (A9)); it always attracts. Above resonance an impacting
///    response may attract as well (the jump band); only [`all_steady_states`] shows it.
/// 2. `sigma > 1`: the orbit with a rest, if the event chain from the release `tau_2` closes
///    (symmetric dwell, eqs. (A16)-(A25), possibly with extra touches; else one-sided with a rest). It
///    is superstable.
/// 3. The attracting symmetric touch orbit (eqs. (A25)-(A26)); of several, the smallest multiplier.
/// 4. The attracting one-sided single-touch orbit (upper stop first; its mirror image has the same
///    describing function).
/// 5. Otherwise the full search of [`all_steady_states`], preferring dwell, touch, multi-impact,
///    one-sided (upper first), asymmetric, then the smallest multiplier.
///
/// If no period-one steady state attracts (thin windows next to grazing, e.g. `xi = 0.4`,
/// `Omega = 0.9`, `1 < sigma A < 1 + 5e-5`, where the response has a longer period), the paper's branch
/// (else the first found) is returned with its `stability` saying it does not attract. Returns
/// [`Error::NoConvergence`] only if no period-one steady state is found at all. Never returns an
/// orbit that does not exist.
pub fn steady_state(p: &EngineParams) -> Result<SteadyState> {
    p.validate()?;
    if p.linear_amplitude() <= p.limit() {
        return Ok(linear_state(p));
    }
    require_affordable(p)?;
    let d = Dyn::new(p);
    if let Some(st) = dwell_orbits(p, &d)?.into_iter().next() {
        return Ok(st);
    }
    if let Some(st) = pick_attracting(single_touch_orbits(p, &d, true)?) {
        return Ok(st);
    }
    if let Some(st) = pick_attracting(single_touch_orbits(p, &d, false)?) {
        return Ok(st);
    }
    let all = enumerate_steady_states(p)?;
    if let Some(st) = pick_attracting(all.clone()) {
        return Ok(st);
    }
    // No period-one steady state attracts: return the paper's branch (or the first found), marked
    // as not attracting, rather than nothing.
    let fallback = all
        .iter()
        .find(|s| s.paper_branch)
        .or_else(|| all.first())
        .cloned();
    fallback.ok_or_else(|| Error::NoConvergence {
        solver: "actuator steady state",
        detail: format!(
            "no period-one steady state found at xi = {}, omega-ratio = {}, sigma = {}",
            p.xi, p.omega_ratio, p.sigma
        ),
    })
}

/// The attracting dwell and single-touch steady states (symmetric and one-sided) at `p`, by the
/// cheap searches [`steady_state`] tries first (microseconds, against about 0.3 ms for
/// [`all_steady_states`]). Below grazing (`sigma A < 1`) these are the impacting responses that can
/// coexist with the linear one (the jump band); multi-impact and asymmetric ones are not looked
/// for.
///
/// # Errors
///
/// Invalid parameters.
pub fn impacting_attractors(p: &EngineParams) -> Result<Vec<SteadyState>> {
    p.validate()?;
    require_enumerable(p)?;
    let d = Dyn::new(p);
    let mut out = dwell_orbits(p, &d)?;
    out.extend(single_touch_orbits(p, &d, true)?);
    out.extend(single_touch_orbits(p, &d, false)?);
    out.retain(SteadyState::attracting);
    Ok(out)
}

/// Chooses the attracting state by the tie-break order of [`steady_state`].
fn pick_attracting(states: Vec<SteadyState>) -> Option<SteadyState> {
    let rank = |s: &SteadyState| match s.mode {
        SteadyKind::Linear => 0,
        SteadyKind::Dwell => 1,
        SteadyKind::Touch => 2,
        SteadyKind::MultiImpact => 3,
        SteadyKind::OneSided => 4,
        SteadyKind::Asymmetric => 5,
    };
    states
        .into_iter()
        .filter(SteadyState::attracting)
        .min_by(|a, b| {
            rank(a).cmp(&rank(b)).then(
                a.floquet_multiplier
                    .abs()
                    .total_cmp(&b.floquet_multiplier.abs()),
            )
        })
}
