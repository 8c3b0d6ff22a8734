//! Orbit assembly: a steady state from its contacts (pieces, events, symmetry, stability from the
//! Floquet multiplier), the linear response, the orbits with a rest and their mirror images, and
//! the keys that tell two orbits apart.

use super::*;

pub(super) fn stability_of(mu: f64) -> Attraction {
    let m = mu.abs();
    if m < 1.0 - 1e-9 {
        Attraction::Attracting
    } else if m <= 1.0 + 1e-9 {
        Attraction::Marginal
    } else {
        Attraction::Unstable
    }
}

pub(super) fn linear_state(p: &EngineParams) -> SteadyState {
    SteadyState {
        params: *p,
        mode: SteadyKind::Linear,
        branch: BranchLabel::of(BranchKind::Linear),
        symmetric: true,
        stability: Attraction::Attracting,
        floquet_multiplier: (-TAU * p.xi / p.omega_ratio).exp(),
        half_period_multiplier: None,
        paper_branch: true,
        contacts_per_period: 0,
        events: Vec::new(),
        pieces: vec![Piece::Linear {
            tau_start: 0.0,
            tau_end: 1.0,
        }],
    }
}

/// Builds a steady state from the contacts of one full period (reference contact first).
pub(super) fn assemble(
    p: &EngineParams,
    full: &[(f64, Stop, Option<f64>)],
    multiplier: f64,
    half_multiplier: Option<f64>,
    symmetric: bool,
) -> SteadyState {
    let t_ref = full[0].0;
    let mut pieces = Vec::new();
    let mut events = Vec::new();
    let n = full.len();
    for (i, &(t, stop, rel)) in full.iter().enumerate() {
        let t_next = if i + 1 < n {
            full[i + 1].0
        } else {
            t_ref + TAU
        };
        let dep = match rel {
            Some(r) => {
                pieces.push(Piece::Rest {
                    tau_start: t / TAU,
                    tau_end: r / TAU,
                    stop,
                });
                events.push(Event {
                    tau: (t / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Arrive,
                });
                events.push(Event {
                    tau: (r / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Release,
                });
                r
            }
            None => {
                events.push(Event {
                    tau: (t / TAU).rem_euclid(1.0),
                    stop,
                    kind: EventKind::Touch,
                });
                t
            }
        };
        pieces.push(Piece::Free {
            tau_start: dep / TAU,
            tau_end: t_next / TAU,
            from: stop,
        });
    }
    // shift so that the first piece starts in [0, 1)
    let shift = (t_ref / TAU).floor();
    for pc in &mut pieces {
        match pc {
            Piece::Linear { tau_start, tau_end }
            | Piece::Free {
                tau_start, tau_end, ..
            }
            | Piece::Rest {
                tau_start, tau_end, ..
            } => {
                *tau_start -= shift;
                *tau_end -= shift;
            }
        }
    }
    events.sort_by(|a, b| a.tau.total_cmp(&b.tau));
    let any_rest = full.iter().any(|c| c.2.is_some());
    let one_side = full.iter().all(|c| c.1 == full[0].1);
    let (mode, branch) = if symmetric {
        if any_rest {
            (SteadyKind::Dwell, BranchLabel::of(BranchKind::Dwell))
        } else if n == 2 {
            (SteadyKind::Touch, BranchLabel::of(BranchKind::Touch))
        } else {
            (
                SteadyKind::MultiImpact,
                BranchLabel::of(BranchKind::MultiImpact { contacts: n }),
            )
        }
    } else if one_side {
        (
            SteadyKind::OneSided,
            BranchLabel {
                side: Some(full[0].1),
                ..BranchLabel::of(BranchKind::OneSided)
            },
        )
    } else {
        (
            SteadyKind::Asymmetric,
            BranchLabel::of(BranchKind::Asymmetric { contacts: n }),
        )
    };
    let stability = if any_rest {
        Attraction::Attracting
    } else {
        stability_of(multiplier)
    };
    let a = p.linear_amplitude();
    let linear = a <= p.limit();
    let paper_branch = !linear
        && ((p.sigma > 1.0 && mode == SteadyKind::Dwell)
            || (p.sigma <= 1.0 && mode == SteadyKind::Touch));
    SteadyState {
        params: *p,
        mode,
        branch,
        symmetric,
        stability,
        floquet_multiplier: multiplier,
        half_period_multiplier: half_multiplier,
        paper_branch,
        contacts_per_period: n,
        events,
        pieces,
    }
}

/// Full period of a symmetric cycle given its half (reference upper contact first).
pub(super) fn mirror_full(half: &[(f64, Stop, Option<f64>)]) -> Vec<(f64, Stop, Option<f64>)> {
    let mut full = half.to_vec();
    full.extend(
        half.iter()
            .map(|&(t, s, r)| (t + PI, s.opposite(), r.map(|r| r + PI))),
    );
    full
}

/// Orbits with a rest (step 2 of the module docs).
pub(super) fn dwell_orbits(p: &EngineParams, d: &Dyn) -> Result<Vec<SteadyState>> {
    let Some(asl) = d.asin_lim else {
        return Ok(Vec::new());
    };
    let t_rel = PI - asl;
    // Only a rest that ends at t_rel + pi (lower) or t_rel + 2 pi (upper) closes an orbit, and both
    // arrive before their release, so the chain need not be followed past t_rel + 2 pi (the 1e-6
    // keeps an arrival at the release phase itself, to round-off, inside the window).
    let chain = d.chain(Stop::Upper, t_rel, t_rel + TAU + 1e-6, true, MAX_CHAIN)?;
    let Some(last) = chain.last() else {
        return Ok(Vec::new());
    };
    let Some(rel) = last.release else {
        return Ok(Vec::new());
    };
    // Contacts of the cycle, starting at the rest on the upper stop (written as arrival = the
    // previous one, so the reference contact is the final rest moved back by its period).
    let mut contacts: Vec<(f64, Stop, Option<f64>)> = Vec::new();
    let symmetric = match last.stop {
        Stop::Lower if (rel - (t_rel + PI)).abs() < 1e-9 => true,
        Stop::Upper if (rel - (t_rel + TAU)).abs() < 1e-9 => false,
        _ => return Ok(Vec::new()),
    };
    let period = if symmetric { PI } else { TAU };
    // reference: the rest that ends at t_rel, arrival = last.t - period
    contacts.push((last.t - period, Stop::Upper, Some(t_rel)));
    contacts.extend(chain[..chain.len() - 1].iter().map(|c| (c.t, c.stop, None)));
    let full = if symmetric {
        mirror_full(&contacts)
    } else {
        contacts
    };
    let st = assemble(p, &full, 0.0, symmetric.then_some(0.0), symmetric);
    let mut out = vec![st];
    if !symmetric {
        out.push(mirror_state(p, &full, 0.0));
    }
    Ok(out)
}

pub(super) fn mirror_state(
    p: &EngineParams,
    full: &[(f64, Stop, Option<f64>)],
    mu: f64,
) -> SteadyState {
    let m: Vec<_> = full
        .iter()
        .map(|&(t, s, r)| (t + PI, s.opposite(), r.map(|r| r + PI)))
        .collect();
    let mut st = assemble(p, &m, mu, None, false);
    // one-sided images are told apart by their stop; two-sided asymmetric ones by this suffix
    if st.mode == SteadyKind::Asymmetric {
        st.branch.mirror = true;
    }
    st
}

pub(super) fn is_symmetric(full: &[(f64, Stop, Option<f64>)]) -> bool {
    let key = cycle_key(full);
    let m: Vec<_> = full
        .iter()
        .map(|&(t, s, r)| (t + PI, s.opposite(), r))
        .collect();
    keys_equal(&key, &cycle_key(&m))
}

pub(super) fn cycle_key(full: &[(f64, Stop, Option<f64>)]) -> Vec<(f64, Stop)> {
    let mut k: Vec<(f64, Stop)> = full
        .iter()
        .map(|&(t, s, _)| (t.rem_euclid(TAU), s))
        .collect();
    k.sort_by(|a, b| a.0.total_cmp(&b.0));
    k
}

pub(super) fn keys_equal(a: &[(f64, Stop)], b: &[(f64, Stop)]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            let dt = (x.0 - y.0).abs();
            x.1 == y.1 && (dt < 1e-7 || (TAU - dt) < 1e-7)
        })
}

pub(super) fn state_key(st: &SteadyState) -> Vec<(f64, Stop)> {
    let mut k: Vec<(f64, Stop)> = st
        .events
        .iter()
        .filter(|e| e.kind != EventKind::Release)
        .map(|e| (e.tau * TAU, e.stop))
        .collect();
    k.sort_by(|a, b| a.0.total_cmp(&b.0));
    k
}
