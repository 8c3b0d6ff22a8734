//! `dfstab orbit --continue START:STOP`: the exact periodic orbit continued in the loop's gain
//! (`a1` for the paper's loop), or with `--in delay` in its delay, by pseudo-arclength, with its
//! bifurcations ([`dfstab::time::continuation`]).

use anyhow::{bail, Context, Result};
use dfstab::feedback::Loop;
use dfstab::time::continuation::{
    continue_orbit_by, continue_period_doubled_loop, BifurcationKind, BranchPoint, Continuation,
    ContinuationParameter, ContinuationSettings,
};
use dfstab::time::orbit::{
    orbit_after_run, orbit_near_cycle, warm_up_start, LoopOrbit, OrbitSettings,
};

use super::time_domain::{self, Cell, LoopOutput, StartArgs};
use crate::common::Format;

/// Where the continued branches start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum From {
    /// The orbit a warm-up run settles near.
    Simulation,
    /// Every harmonic-balance limit cycle at the start gain.
    Df,
    /// Every saddle cycle `verify` finds at the start gain.
    Saddle,
}

/// The parameter continued in (`--in`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum In {
    /// The loop's gain.
    Gain,
    /// The loop's delay.
    Delay,
}

impl In {
    fn parameter(self) -> ContinuationParameter {
        match self {
            In::Gain => ContinuationParameter::Gain,
            In::Delay => ContinuationParameter::Delay,
        }
    }
}

/// A gain range `START:STOP`.
pub fn parse_range(s: &str) -> Result<(f64, f64)> {
    let Some((a, b)) = s.split_once(':') else {
        bail!("--continue expects START:STOP (e.g. 10:80), got `{s}`");
    };
    let a: f64 = a
        .trim()
        .parse()
        .with_context(|| format!("--continue start `{a}`"))?;
    let b: f64 = b
        .trim()
        .parse()
        .with_context(|| format!("--continue stop `{b}`"))?;
    if !(a.is_finite() && b.is_finite() && a < b) {
        bail!("--continue START:STOP needs finite START < STOP, got {a}:{b}");
    }
    Ok((a, b))
}

/// A branch point as a JSON row: `gain`, `returns` (1, or 2 on a period-doubled branch), the
/// engine's `sigma` (engine loops), and the orbit's measures with its multipliers.
fn point_json(p: &BranchPoint, returns: usize) -> serde_json::Value {
    let o = &p.orbit;
    let mut v = serde_json::json!({
        "gain": p.gain,
        "returns": returns,
        "amplitude": o.amplitude,
        "w": o.w,
        "period": o.period,
        "bias": o.bias,
        "events": o.events,
        "multipliers": o.multipliers,
        "spectral_radius": o.spectral_radius,
        "stability": o.stability,
        "amplitudes": p.amplitudes,
    });
    if let Some(s) = p.sigma {
        v["sigma"] = s.into();
    }
    if let Some(a) = o.multiplier_accuracy {
        v["multiplier_accuracy"] = a.into();
    }
    v
}

type Starts = (Vec<(LoopOrbit, serde_json::Value)>, Vec<String>);

/// Every harmonic-balance cycle of the loop at its gain: the element's (its first engine
/// branch, as `limit-cycles --loop`), a chain's ([`Loop::chain_case`]) or a ring's
/// ([`Loop::ring_case`]).
fn df_cycles(l: &Loop) -> Result<Vec<dfstab::balance::LimitCycle>> {
    Ok(if l.ring.is_some() {
        l.ring_case()?.cycles.into_iter().map(|c| c.cycle).collect()
    } else if l.element.single().is_none() {
        l.chain_case()?
            .cycles
            .into_iter()
            .map(|c| c.cycle)
            .collect()
    } else {
        l.case(l.search_box(), false)?.limit_cycles.cycles
    })
}

/// The start orbits: the one a warm-up run of `t_end` s settles near, or the exact orbits nearest
/// every harmonic-balance cycle at the loop's gain (with what each started from; cycles whose
/// Newton fails are left out, with the reason).
fn starts(l: &Loop, start: &StartArgs, t_end: f64, from: From) -> Result<Starts> {
    let name = &l.gain.name;
    let k0 = l.gain.value;
    // The warm-up and the orbit are the delayed ones with a delay, and a chain's (and a ring's)
    // run through the chain's driver.
    let tl = l.simulation_loop()?;
    match from {
        From::Simulation => {
            // Without a start flag the warm-up starts where `orbit --continue` always has
            // (`warm_up_start`).
            let typed = [
                "--theta0-deg",
                "--theta-dot0-deg-s",
                "--beta-init-deg",
                "--beta-dot0-deg-s",
                "--y-dot0",
                "--near-cycle",
                "--x0",
            ]
            .iter()
            .any(|f| crate::general::given(f));
            let init = if typed {
                time_domain::start(l, &tl, start)?
            } else {
                warm_up_start(&tl)
            };
            let start = orbit_after_run(&tl, &init, t_end, &OrbitSettings::default())
                .with_context(|| format!("exact orbit at {name} = {k0} to start from"))?;
            Ok((
                vec![(
                    start,
                    serde_json::json!({"from": "simulation", "t_end": t_end}),
                )],
                Vec::new(),
            ))
        }
        From::Df => {
            let mut out = Vec::new();
            let mut skipped = Vec::new();
            for c in &df_cycles(l)? {
                let what = serde_json::json!({
                    "from": "df", "df_sigma": c.sigma, "df_w": c.w,
                    "df_stability": c.stability, "df_branch": c.branch,
                });
                match orbit_near_cycle(l, c.sigma, c.w, &OrbitSettings::default()) {
                    Ok(o) => out.push((o, what)),
                    Err(e) => skipped.push(format!(
                        "describing-function cycle sigma {} w {}: {e}",
                        c.sigma, c.w
                    )),
                }
            }
            if out.is_empty() {
                bail!(
                    "no exact orbit to start from at {name} = {k0}: {}",
                    if skipped.is_empty() {
                        "harmonic balance predicts no limit cycle".to_string()
                    } else {
                        skipped.join("; ")
                    }
                );
            }
            Ok((out, skipped))
        }
        From::Saddle => {
            // The saddles of the unstable harmonic-balance cycles at the start gain, found by
            // `verify` on this very loop: they start the branches as they are.
            let rows = dfstab::verify::verify_loop(
                l,
                &[k0],
                &dfstab::verify::LoopVerifySettings::default(),
            )?;
            let mut out = Vec::new();
            let mut skipped = Vec::new();
            for r in rows.iter().filter(|r| !r.predicted_stable) {
                let Some(s) = &r.orbit else {
                    skipped.push(format!(
                        "unstable prediction amplitude {}: no saddle ({})",
                        r.predicted_amplitude,
                        r.orbit_note.as_deref().unwrap_or("none found")
                    ));
                    continue;
                };
                let mut what = serde_json::json!({
                    "from": "saddle", "saddle_amplitude": s.amplitude, "saddle_w": s.w,
                    "saddle_spectral_radius": s.spectral_radius,
                    "df_amplitude": r.predicted_amplitude, "df_w": r.predicted_w,
                });
                if let (Some(ss), Some(e)) = (s.sigma(), r.engine) {
                    what["saddle_sigma"] = ss.into();
                    what["df_sigma"] = e.predicted_sigma.into();
                }
                out.push((s.clone(), what));
            }
            if out.is_empty() {
                bail!(
                    "no saddle to start from at {name} = {k0}: {}",
                    if skipped.is_empty() {
                        "harmonic balance predicts no unstable cycle".to_string()
                    } else {
                        skipped.join("; ")
                    }
                );
            }
            Ok((out, skipped))
        }
    }
}

/// The CSV and table columns of the branch points (after `loop`).
const HEADER: [&str; 13] = [
    "branch",
    "returns",
    "gain",
    "sigma",
    "amplitude",
    "w",
    "period",
    "bias",
    "events",
    "spectral_radius",
    "stability",
    "multipliers",
    "amplitudes",
];

pub fn run(
    l: &Loop,
    start: &StartArgs,
    range: (f64, f64),
    t_end: f64,
    from: From,
    parameter: In,
    fmt: Format,
) -> Result<()> {
    let (name, k0) = match parameter {
        In::Gain => (l.gain.name.clone(), l.gain.value),
        In::Delay => ("delay".to_string(), l.delay()),
    };
    if !(range.0 <= k0 && k0 <= range.1) {
        bail!(
            "the start value {name} = {k0} must lie in the --continue range {}:{}",
            range.0,
            range.1
        );
    }
    parameter.parameter().check(l)?;
    let (starts, skipped) = starts(l, start, t_end, from)?;
    let settings = ContinuationSettings {
        gain_min: range.0,
        gain_max: range.1,
        ..ContinuationSettings::default()
    };
    let mut all = Continuation {
        branches: Vec::new(),
        bifurcations: Vec::new(),
    };
    let mut origin = Vec::new();
    let mut add = |c: Continuation, what: &serde_json::Value, all: &mut Continuation| {
        origin.extend(c.branches.iter().map(|_| what.clone()));
        all.extend(c);
    };
    for (start, what) in &starts {
        for dir in [1.0, -1.0] {
            add(
                continue_orbit_by(l, parameter.parameter(), start, dir, &settings)?,
                what,
                &mut all,
            );
        }
    }
    // Every flip of a period-one branch: the period-doubled branch, switched onto and continued
    // on the two-return map (a failed switch is reported with the flip, not an error).
    let flips: Vec<_> = all
        .bifurcations
        .iter()
        .filter(|b| b.kind == BifurcationKind::Flip && all.branches[b.branch].returns == 1)
        .cloned()
        .collect();
    let mut switch_notes = Vec::new();
    for f in &flips {
        let what = serde_json::json!({"from": "flip", "gain": f.point.gain, "branch": f.branch});
        match continue_period_doubled_loop(l, f, &settings) {
            Ok(c) => add(c, &what, &mut all),
            Err(e) => switch_notes.push(format!(
                "flip at {name} = {}: no period-doubled branch ({e})",
                f.point.gain
            )),
        }
    }
    // Every element's input amplitude on every point, as on `orbit`'s rows.
    dfstab::time::chain::orbit::fill_amplitudes(
        l,
        parameter.parameter(),
        &mut all,
        &OrbitSettings::default(),
    )?;
    let delayed = l.delay() > 0.0;
    let mut header = HEADER.to_vec();
    if delayed {
        header.push("multiplier_accuracy");
    }
    let mut out = LoopOutput::default();
    out.key(
        "continuation",
        serde_json::json!({
            "parameter": parameter.parameter().name(),
            "skipped_starts": skipped,
            "period_doubling_notes": switch_notes,
            "branches": all.branches.iter().zip(&origin).map(|(b, what)| serde_json::json!({
                "started_from": what,
                "returns": b.returns,
                "start": point_json(&b.points[0], b.returns),
                "end": b.end,
                "detail": b.detail,
                "points": b.points.iter().map(|p| point_json(p, b.returns)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "bifurcations": all.bifurcations.iter().map(|b| {
                let mut v = serde_json::json!({
                    "kind": b.kind,
                    "gain": b.point.gain,
                    "amplitude": b.point.orbit.amplitude,
                    "w": b.point.orbit.w,
                    "branch": b.branch,
                    "gain_bracket": b.gain_bracket,
                });
                if let Some(s) = b.point.sigma {
                    v["sigma"] = s.into();
                }
                v
            }).collect::<Vec<_>>(),
        }),
    )?;
    for (i, b) in all.branches.iter().enumerate() {
        for p in &b.points {
            let o = &p.orbit;
            out.rows.push(vec![
                Cell::Int(i),
                Cell::Int(b.returns),
                Cell::Num(p.gain),
                Cell::Opt(p.sigma),
                Cell::Num(o.amplitude),
                Cell::Num(o.w),
                Cell::Num(o.period),
                Cell::Num(o.bias),
                Cell::Int(o.events),
                Cell::Num(o.spectral_radius),
                Cell::name(o.stability),
                Cell::Text(time_domain::multipliers_text(&o.multipliers)),
                super::ring_cycles::amplitudes_cell(&p.amplitudes),
            ]);
            if let Some(row) = out.rows.last_mut().filter(|_| delayed) {
                row.push(Cell::Opt(o.multiplier_accuracy));
            }
        }
    }
    let bif: Vec<String> = all
        .bifurcations
        .iter()
        .map(|b| {
            format!(
                "  {} at {name} = {} (branch {}, w = {} rad/s)",
                crate::common::enum_name(b.kind),
                crate::common::sig(b.point.gain, 8),
                b.branch,
                crate::common::sig(b.point.orbit.w, 6)
            )
        })
        .collect();
    let notes = if bif.is_empty() {
        "No bifurcations.".to_string()
    } else {
        format!("Bifurcations\n{}", bif.join("\n"))
    };
    time_domain::print(
        fmt,
        &[l],
        &header,
        vec![out],
        &format!(
            "Exact periodic orbits continued in {name} over {}:{} from {name} = {k0}",
            range.0, range.1
        ),
        &notes,
    )
}
