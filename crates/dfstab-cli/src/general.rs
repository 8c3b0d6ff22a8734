//! `--loop FILE` for the time-domain commands (`simulate`, `orbit`, `verify`) until they resolve
//! their arguments through [`crate::resolve`] as the other loop commands do: a general SISO loop,
//! or a vehicle with bending and slosh modes and autopilot filters, through the library's one loop
//! path ([`dfstab::feedback`]).
//!
//! On vehicle loops, `--a0`, `--a1`, `--xi`, `--wn` and `--beta-limit` typed on the command line
//! override the file (a flag's default does not); the gain path is `a1`. On general loops the gain
//! path is the file's `gain` (named by `gain_name`, `k` by default) and `--gain` lists its values.

use anyhow::{bail, Context, Result};
use dfstab::feedback::Loop;
use dfstab::loopfile::{LoopSpec, Overrides};
use dfstab::orbit::OrbitSettings;
use dfstab::time::{orbit::orbit_from_run, sim::simulate, sim::TimeSimSettings};

use crate::common::{self, Format, NumList};
pub use crate::resolve::LoopFileArg;
use crate::resolve::{engine_scale, summary};

/// Whether `flag` (e.g. `--a1`) was typed on the command line, as `--a1 V` or `--a1=V`.
pub fn given(flag: &str) -> bool {
    std::env::args_os().skip(1).any(|a| {
        a.to_str().is_some_and(|s| {
            s == flag
                || s.strip_prefix(flag)
                    .is_some_and(|rest| rest.starts_with('='))
        })
    })
}

/// The single value of a list flag typed with `--loop` (`None` when not typed).
pub fn single(flag: &str, list: &NumList) -> Result<Option<f64>> {
    if !given(flag) {
        return Ok(None);
    }
    match list.0.as_slice() {
        [v] => Ok(Some(*v)),
        _ => bail!("with --loop, {flag} takes one value (got {})", list.0.len()),
    }
}

/// The value of a scalar flag when typed.
pub fn typed(flag: &str, v: f64) -> Option<f64> {
    given(flag).then_some(v)
}

/// The overrides typed for a sweep command whose `--a0` and `--wn` are lists (one value each with
/// `--loop`): `limit-cycles`, `boundaries`, `verify`.
pub fn sweep_overrides(a0: &NumList, xi: f64, wn: &NumList, beta_limit: f64) -> Result<Overrides> {
    Ok(Overrides {
        a0: single("--a0", a0)?,
        a1: None,
        xi: typed("--xi", xi),
        wn: single("--wn", wn)?,
        beta_limit_deg: typed("--beta-limit", beta_limit),
    })
}

/// The overrides typed for a single-run command (`simulate`, `orbit`).
pub fn loop_overrides(lp: &common::LoopArgs) -> Overrides {
    Overrides {
        a0: typed("--a0", lp.a0),
        a1: typed("--a1", lp.a1),
        xi: typed("--xi", lp.xi),
        wn: typed("--wn", lp.wn),
        beta_limit_deg: typed("--beta-limit", lp.beta_limit),
    }
}

impl LoopFileArg {
    /// The loop file read and checked, with the overrides applied; `None` without `--loop`.
    pub fn spec(&self, o: impl FnOnce() -> Result<Overrides>) -> Result<Option<LoopSpec>> {
        let Some(path) = &self.loop_file else {
            return Ok(None);
        };
        let o = o()?;
        let spec = dfstab::loopfile::read(path)?;
        let spec = spec
            .with_overrides(&o)
            .with_context(|| format!("loop file {}", path.display()))?;
        Ok(Some(spec))
    }

    /// The gains to analyse: `--gain`, else the loop's own.
    pub fn gains(&self, l: &Loop, a1_list: Option<&NumList>) -> Vec<f64> {
        if let Some(g) = &self.gain {
            return g.0.clone();
        }
        if let (Some(_), Some(a1)) = (l.a0, a1_list) {
            if given("--a1") {
                return a1.0.clone();
            }
        }
        vec![l.gain.value]
    }

    /// [`LoopFileArg::gains`], counted against `limit` (one case per gain) before any work.
    pub fn checked_gains(
        &self,
        l: &Loop,
        a1_list: Option<&NumList>,
        limit: crate::limits::Limit,
    ) -> Result<Vec<f64>> {
        let g = self.gains(l, a1_list);
        crate::limits::check(&format!("{} values", l.gain.name), g.len() as u128, limit)?;
        Ok(g)
    }
}

fn out_rows(fmt: Format, header: &[&str], rows: Vec<Vec<String>>) -> Result<()> {
    if fmt == Format::Csv {
        common::print(&common::to_csv(header, &rows)?)
    } else {
        common::print(&common::to_table(header, &rows))
    }
}

fn f(fmt: Format, x: f64) -> String {
    if fmt == Format::Csv {
        common::num(x)
    } else {
        common::sig(x, 6)
    }
}

/// The initial state of a loop run: `x0` for the linear states (default: 0.01 in the first), the
/// element's states at rest.
fn initial(tl: &dfstab::time::TimeLoop, x0: Option<&NumList>) -> Result<Vec<f64>> {
    let mut init = vec![0.0; tl.state_len()];
    match x0 {
        None => init[0] = 0.01,
        Some(v) => {
            if v.0.len() != tl.order() {
                bail!(
                    "--x0 has {} values; the loop's linear part has {} states",
                    v.0.len(),
                    tl.order()
                );
            }
            init[..tl.order()].copy_from_slice(&v.0);
        }
    }
    Ok(init)
}

/// The loop and one time-domain run per gain of `--gain` (counted against the limits first).
type Runs = Vec<(
    f64,
    dfstab::time::TimeLoop,
    dfstab::time::sim::TimeSimulation,
)>;

fn runs(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    t_end: f64,
    x0: Option<&NumList>,
) -> Result<(Loop, Runs)> {
    let base = spec.build()?;
    let gains = arg.checked_gains(&base, None, crate::limits::CURVES)?;
    let wn = match base.element {
        dfstab::nonlinearity::Element::Engine { wn, .. } => wn,
        _ => 1.0,
    };
    crate::limits::check_run("t-end", t_end, wn)?;
    let mut out = Vec::new();
    for &k in &gains {
        let tl = base.with_gain(k).time_loop()?;
        let init = initial(&tl, x0)?;
        let run = simulate(&tl, &init, t_end, &TimeSimSettings::default())?;
        out.push((k, tl, run));
    }
    Ok((base, out))
}

/// `simulate --loop`: one run of the loop, its outcome and measured oscillation.
pub fn simulate_loop(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    t_end: f64,
    x0: Option<&NumList>,
    fmt: Format,
) -> Result<()> {
    let (base, runs) = runs(spec, arg, t_end, x0)?;
    let out: Vec<_> = runs
        .into_iter()
        .map(|(k, _, run)| (k, run.result))
        .collect();
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loop": summary(&base),
            "runs": out.iter().map(|(k, r)| serde_json::json!({
                "gain": k, "sigma": engine_scale(&base).and_then(|b| r.amplitude.map(|a| a / b)), "result": r,
            })).collect::<Vec<_>>(),
        }))?),
        _ => {
            let o = |x: Option<f64>| x.map_or(String::new(), |v| f(fmt, v));
            let rows = out
                .iter()
                .map(|(k, r)| {
                    vec![
                        f(fmt, *k),
                        common::enum_name(r.outcome),
                        o(r.amplitude),
                        o(engine_scale(&base).and_then(|b| r.amplitude.map(|a| a / b))),
                        o(r.w),
                        o(r.period),
                        o(r.bias),
                        o(r.events_per_period),
                        o(r.cycle_change),
                    ]
                })
                .collect();
            let g = base.gain.name.clone();
            out_rows(
                fmt,
                &[
                    &g,
                    "outcome",
                    "amplitude",
                    "sigma",
                    "w_rad_s",
                    "period_s",
                    "bias",
                    "events_per_period",
                    "cycle_change",
                ],
                rows,
            )
        }
    }
}

/// `orbit --loop`: the exact periodic orbit near a simulated motion, with its Floquet multipliers.
pub fn orbit_loop(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    t_end: f64,
    x0: Option<&NumList>,
    fmt: Format,
) -> Result<()> {
    let (base, runs) = runs(spec, arg, t_end, x0)?;
    let mut out = Vec::new();
    for (k, tl, run) in runs {
        let o = orbit_from_run(&tl, &run, &OrbitSettings::default())
            .with_context(|| format!("exact orbit at {} = {k}", base.gain.name))?;
        out.push((k, o));
    }
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loop": summary(&base),
            "orbits": out.iter().map(|(k, o)| serde_json::json!({
                "gain": k, "amplitude": o.amplitude, "sigma": engine_scale(&base).map(|b| o.amplitude / b),
                "w": o.w, "period": o.period, "bias": o.bias,
                "events": o.events,
                "multipliers": o.multipliers.iter().map(|m| [m.re, m.im]).collect::<Vec<_>>(),
                "spectral_radius": o.spectral_radius, "stability": o.stability,
            })).collect::<Vec<_>>(),
        }))?),
        _ => {
            let rows = out
                .iter()
                .map(|(k, o)| {
                    vec![
                        f(fmt, *k),
                        f(fmt, o.amplitude),
                        engine_scale(&base).map_or(String::new(), |b| f(fmt, o.amplitude / b)),
                        f(fmt, o.w),
                        f(fmt, o.period),
                        f(fmt, o.bias),
                        o.events.to_string(),
                        f(fmt, o.spectral_radius),
                        common::enum_name(o.stability),
                    ]
                })
                .collect();
            let g = base.gain.name.clone();
            out_rows(
                fmt,
                &[
                    &g,
                    "amplitude",
                    "sigma",
                    "w_rad_s",
                    "period_s",
                    "bias",
                    "events",
                    "largest_multiplier",
                    "stability",
                ],
                rows,
            )
        }
    }
}

/// `verify --loop`: every harmonic-balance cycle of the loop at each gain, checked in the time
/// domain by the library ([`dfstab::verify::verify_loop`]): a stable prediction is run from its
/// linearised cycle ([`Loop::cycle_start`]) for `t_end` s and the settled motion's fundamental
/// amplitude and frequency compared with it (`confirmed` within `rel_tol`), with the exact
/// periodic orbit of the run and its Floquet stability; an unstable prediction (a basin
/// threshold) is bisected on the start amplitude (runs of `t_end` s) and the saddle cycle found
/// exactly between the runs either side.
pub fn verify_loop(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    a1: Option<&NumList>,
    t_end: f64,
    rel_tol: f64,
    fmt: Format,
) -> Result<()> {
    let base = spec.build()?;
    if !(rel_tol.is_finite() && rel_tol > 0.0) {
        bail!("--rel-tol must be a finite number > 0 (got {rel_tol})");
    }
    let gains = arg.checked_gains(&base, a1, crate::limits::CURVES)?;
    let wn = match base.element {
        dfstab::nonlinearity::Element::Engine { wn, .. } => wn,
        _ => 1.0,
    };
    crate::limits::check_run("t-end", t_end, wn)?;
    let mut settings = dfstab::verify::LoopVerifySettings {
        t_end,
        threshold_t_end: t_end,
        ..Default::default()
    };
    settings.verify.rel_tol = rel_tol;
    let found = dfstab::verify::verify_loop(&base, &gains, &settings)?;
    let rows: Vec<serde_json::Value> = found.iter().map(loop_verify_json).collect::<Result<_>>()?;
    match fmt {
        Format::Json => common::print(&common::to_json(
            &serde_json::json!({"loop": summary(&base), "rows": rows}),
        )?),
        _ => {
            let g = |r: &serde_json::Value, key: &str| match &r[key] {
                serde_json::Value::Number(x) => f(fmt, x.as_f64().unwrap_or(f64::NAN)),
                serde_json::Value::String(s) => s.clone(),
                serde_json::Value::Null => String::new(),
                other => other.to_string(),
            };
            let keys = [
                "gain",
                "predicted_stability",
                "predicted_amplitude",
                "predicted_w",
                "verdict",
                "outcome",
                "simulated_amplitude",
                "simulated_w",
                "threshold_amplitude",
                "orbit_amplitude",
                "orbit_w",
                "orbit_stability",
                "orbit_rho",
            ];
            let table: Vec<Vec<String>> = rows
                .iter()
                .map(|r| keys.iter().map(|k| g(r, k)).collect())
                .collect();
            let name = base.gain.name.clone();
            let mut header: Vec<&str> = keys.to_vec();
            header[0] = &name;
            out_rows(fmt, &header, table)
        }
    }
}

/// One row of `verify --loop` as JSON: the prediction, the verdict, the run (stable) or the
/// threshold (unstable), and the exact orbit (the saddle for an unstable prediction).
pub fn loop_verify_json(r: &dfstab::verify::LoopVerifyRow) -> Result<serde_json::Value> {
    use dfstab::balance::Stability;
    let stability = if r.predicted_stable {
        Stability::Stable
    } else {
        Stability::Unstable
    };
    let mut row = serde_json::json!({
        "gain": r.gain, "predicted_amplitude": r.predicted_amplitude, "predicted_w": r.predicted_w,
        "predicted_stability": stability, "branch": r.branch,
        "verdict": r.verdict,
        "amplitude_error": r.amplitude_error, "w_error": r.w_error,
    });
    if let Some(s) = &r.simulated {
        row["outcome"] = serde_json::to_value(s.outcome)?;
        row["simulated_amplitude"] = s.amplitude.into();
        row["simulated_w"] = s.w.into();
    }
    if let Some((lo, hi)) = r.threshold_outcomes {
        row["outcome"] = format!("{}/{}", common::enum_name(lo), common::enum_name(hi)).into();
        row["threshold_amplitude"] = r.threshold_amplitude.into();
        row["threshold_error"] = r.threshold_error.into();
        row["threshold_runs"] = r.threshold_runs.into();
    }
    if let Some(o) = &r.orbit {
        row["orbit_amplitude"] = o.amplitude.into();
        row["orbit_w"] = o.w.into();
        row["orbit_stability"] = serde_json::to_value(o.stability)?;
        row["orbit_rho"] = o.spectral_radius.into();
        row["orbit_multipliers"] = o
            .multipliers
            .iter()
            .map(|m| serde_json::json!([m.re, m.im]))
            .collect::<Vec<_>>()
            .into();
        row["stability_agrees"] = r.stability_agrees.into();
    }
    if let Some(n) = &r.orbit_note {
        row["orbit_note"] = n.clone().into();
    }
    Ok(row)
}
