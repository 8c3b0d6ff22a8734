//! `dfstab orbit --continue START:STOP`: the exact periodic orbit continued in the loop's gain
//! (`a1` for the paper's loop) by pseudo-arclength, with its bifurcations
//! ([`dfstab::time::continuation`]).

use anyhow::{bail, Context, Result};
use dfstab::feedback::Loop;
use dfstab::orbit::OrbitSettings;
use dfstab::time::continuation::{
    continue_orbit, continue_period_doubled_loop, BifurcationKind, BranchPoint, Continuation,
    ContinuationSettings,
};
use dfstab::time::orbit::{orbit_from_run, orbit_near_cycle, LoopOrbit};
use dfstab::time::sim::{simulate, TimeSimSettings};

use crate::common::{self, Format};

/// Where the continued branches start.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum From {
    /// The orbit a warm-up run settles near.
    Simulation,
    /// Every harmonic-balance limit cycle at the start gain.
    Df,
    /// Every saddle cycle `verify` finds at the start gain (the paper's loop only).
    Saddle,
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

fn point_json(name: &str, p: &BranchPoint) -> serde_json::Value {
    let o = &p.orbit;
    serde_json::json!({
        name: p.gain,
        "sigma": p.sigma,
        "amplitude": o.amplitude,
        "w": o.w,
        "period": o.period,
        "bias": o.bias,
        "events": o.events,
        "multipliers": o.multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
        "spectral_radius": o.spectral_radius,
        "stability": o.stability,
    })
}

/// The start orbits, each with what it started from (JSON), and the starts left out with why.
type Starts = (Vec<(LoopOrbit, serde_json::Value)>, Vec<String>);

/// The start orbits: the one a warm-up run of `t_end` s settles near, or the exact orbits nearest
/// every harmonic-balance cycle at the loop's gain (with what each started from; cycles whose
/// Newton fails are left out, with the reason).
fn starts(
    l: &Loop,
    t_end: f64,
    from: From,
    paper: Option<&dfstab::simulate::SimConfig>,
) -> Result<Starts> {
    let name = &l.gain.name;
    let k0 = l.gain.value;
    let tl = l.time_loop()?;
    match from {
        From::Simulation => {
            let mut init = vec![0.0; tl.state_len()];
            init[0] = 0.2;
            let sim = simulate(&tl, &init, t_end, &TimeSimSettings::default())?;
            let start = orbit_from_run(&tl, &sim, &OrbitSettings::default())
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
            let case = l.case(l.search_box(), false)?;
            let mut out = Vec::new();
            let mut skipped = Vec::new();
            for c in &case.limit_cycles.cycles {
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
            let Some(cfg) = paper else {
                bail!("--from saddle works on the paper's loop only, not with --loop");
            };
            let rows = dfstab::verify::verify_balance(
                cfg,
                &[k0],
                &dfstab::verify::VerifySettings::default(),
            )?;
            let bl = cfg.beta_limit_deg.to_radians();
            let mut out = Vec::new();
            let mut skipped = Vec::new();
            for r in rows.iter().filter(|r| !r.predicted.stable) {
                let Some(s) = &r.orbit else {
                    skipped.push(format!(
                        "unstable prediction sigma {}: no saddle ({})",
                        r.predicted.sigma,
                        r.orbit_note.as_deref().unwrap_or("none found")
                    ));
                    continue;
                };
                // The saddle of the paper-loop orbit code seeds the general loop's Newton; the
                // orbit it converges to must be that saddle.
                let what = serde_json::json!({
                    "from": "saddle", "saddle_sigma": s.sigma, "saddle_w": s.w,
                    "saddle_spectral_radius": s.spectral_radius,
                    "df_sigma": r.predicted.sigma, "df_w": r.predicted.w,
                });
                match orbit_near_cycle(l, s.sigma, s.w, &OrbitSettings::default()) {
                    Ok(o)
                        if (o.amplitude / bl / s.sigma - 1.0).abs() <= 1e-4
                            && (o.w / s.w - 1.0).abs() <= 1e-4 =>
                    {
                        out.push((o, what))
                    }
                    Ok(o) => skipped.push(format!(
                        "saddle sigma {} w {}: Newton went to another orbit (sigma {}, w {})",
                        s.sigma,
                        s.w,
                        o.amplitude / bl,
                        o.w
                    )),
                    Err(e) => skipped.push(format!("saddle sigma {} w {}: {e}", s.sigma, s.w)),
                }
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

/// Runs the continuation of the loop `l` (at its gain) from the start orbits of `from`, up to
/// `stop` and down to `start`, and prints it in `fmt`.
pub fn run(
    l: &Loop,
    paper: Option<&dfstab::simulate::SimConfig>,
    range: (f64, f64),
    t_end: f64,
    from: From,
    fmt: Format,
) -> Result<()> {
    let name = l.gain.name.clone();
    let k0 = l.gain.value;
    if !(range.0 <= k0 && k0 <= range.1) {
        bail!(
            "the start gain {name} = {k0} must lie in the --continue range {}:{}",
            range.0,
            range.1
        );
    }
    let (starts, skipped) = starts(l, t_end, from, paper)?;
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
        let offset = all.branches.len();
        origin.extend(c.branches.iter().map(|_| what.clone()));
        all.branches.extend(c.branches);
        all.bifurcations
            .extend(c.bifurcations.into_iter().map(|mut b| {
                b.branch += offset;
                b
            }));
    };
    for (start, what) in &starts {
        for dir in [1.0, -1.0] {
            add(continue_orbit(l, start, dir, &settings)?, what, &mut all);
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
        let what =
            serde_json::json!({"from": "flip", name.as_str(): f.point.gain, "branch": f.branch});
        match continue_period_doubled_loop(l, f, &settings) {
            Ok(c) => add(c, &what, &mut all),
            Err(e) => switch_notes.push(format!(
                "flip at {name} = {}: no period-doubled branch ({e})",
                f.point.gain
            )),
        }
    }
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "gain_name": name,
            "skipped_starts": skipped,
            "period_doubling_notes": switch_notes,
            "branches": all.branches.iter().zip(&origin).map(|(b, what)| serde_json::json!({
                "started_from": what,
                "start": point_json(&name, &b.points[0]),
                "end": b.end,
                "detail": b.detail,
                "returns": b.returns,
                "points": b.points.iter().map(|p| point_json(&name, p)).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "bifurcations": all.bifurcations.iter().map(|b| serde_json::json!({
                "kind": b.kind,
                name.as_str(): b.point.gain,
                "sigma": b.point.sigma,
                "amplitude": b.point.orbit.amplitude,
                "w": b.point.orbit.w,
                "branch": b.branch,
                "gain_bracket": b.gain_bracket,
            })).collect::<Vec<_>>(),
        }))?),
        Format::Csv | Format::Table => {
            let mut rows = Vec::new();
            for (i, b) in all.branches.iter().enumerate() {
                for p in &b.points {
                    let o = &p.orbit;
                    let mut r = vec![
                        i.to_string(),
                        common::num(p.gain),
                        p.sigma.map_or(String::new(), common::num),
                        common::num(o.amplitude),
                        common::num(o.w),
                        common::num(o.period),
                        common::num(o.bias),
                        o.events.to_string(),
                        common::num(o.spectral_radius),
                        common::enum_name(o.stability),
                    ];
                    let mu: Vec<String> = o
                        .multipliers
                        .iter()
                        .map(|m| format!("{}{:+}j", common::num(m.re), m.im))
                        .collect();
                    r.push(mu.join(" "));
                    rows.push(r);
                }
            }
            let header = [
                "branch",
                "returns",
                name.as_str(),
                "sigma",
                "amplitude",
                "w_rad_s",
                "period_s",
                "bias",
                "events",
                "spectral_radius",
                "stability",
                "multipliers",
            ];
            if fmt == Format::Csv {
                return common::print(&common::to_csv(&header, &rows)?);
            }
            let mut s = format!(
                "Exact periodic orbits continued in {name} over {}:{} from {name} = {k0}\n\n",
                range.0, range.1
            );
            s.push_str(&common::to_table(&header, &rows));
            s.push_str("\nBifurcations\n\n");
            let brows: Vec<Vec<String>> = all
                .bifurcations
                .iter()
                .map(|b| {
                    vec![
                        common::enum_name(b.kind),
                        common::num(b.point.gain),
                        b.point.sigma.map_or(String::new(), common::num),
                        common::num(b.point.orbit.w),
                        b.branch.to_string(),
                    ]
                })
                .collect();
            s.push_str(&common::to_table(
                &["kind", name.as_str(), "sigma", "w_rad_s", "branch"],
                &brows,
            ));
            common::print(&s)
        }
    }
}
