//! `--loop FILE`: the commands on a loop file (a general SISO loop, or a vehicle with bending and
//! slosh modes and autopilot filters), through the library's one loop path ([`dfstab::feedback`]).
//!
//! On vehicle loops, `--a0`, `--a1`, `--xi`, `--wn` and `--beta-limit` typed on the command line
//! override the file (a flag's default does not); the gain path is `a1`. On general loops the gain
//! path is the file's `gain` (named by `gain_name`, `k` by default) and `--gain` lists its values.

use std::path::PathBuf;

use anyhow::{bail, Context, Result};
use dfstab::feedback::Loop;
use dfstab::loopfile::{LoopSpec, Overrides};

use crate::common::{self, Format, NumList};

/// The `--loop FILE` and `--gain` options.
#[derive(Debug, Clone, clap::Args)]
pub struct LoopFileArg {
    /// Analyse the loop of a loop file (TOML, see `dfstab loop --template`) instead of the paper's
    /// loop: a transfer function or state space with any nonlinearity, or a vehicle with bending
    /// and slosh modes and autopilot filters. On vehicle loops --a0, --a1, --xi, --wn and
    /// --beta-limit typed on the command line override the file.
    #[arg(long = "loop", value_name = "FILE")]
    pub loop_file: Option<PathBuf>,
    /// With --loop: value(s) of the loop's gain path (`a1` for vehicle loops, where --a1 does the
    /// same; the file's `gain` otherwise); default: the file's value. Lists: `a,b,c` or
    /// `start:stop:step`.
    #[arg(
        long,
        value_name = "LIST",
        requires = "loop_file",
        allow_hyphen_values = true
    )]
    pub gain: Option<NumList>,
}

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

/// The overrides typed for a command on the linear loop (`gain-phase`, `root-locus`).
pub fn linear_overrides(a0: f64, xi: f64, wn: f64) -> Overrides {
    Overrides {
        a0: typed("--a0", a0),
        a1: None,
        xi: typed("--xi", xi),
        wn: typed("--wn", wn),
        beta_limit_deg: None,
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

/// `beta_l` in radians for engine loops (so `sigma = amplitude / beta_l`), `None` otherwise.
fn engine_scale(l: &Loop) -> Option<f64> {
    match l.element {
        dfstab::nonlinearity::Element::Engine { beta_limit_deg, .. } => {
            Some(beta_limit_deg.to_radians())
        }
        _ => None,
    }
}

fn describe(l: &Loop) -> serde_json::Value {
    serde_json::json!({
        "gain_name": l.gain.name,
        "gain": l.gain.value,
        "a0": l.a0,
        "element": l.element,
        "order": l.linear.transfer_function().den.degree(),
    })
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

/// `linear --loop`: the exact stable intervals of the gain and every crossing.
pub fn linear(spec: &LoopSpec, fmt: Format) -> Result<()> {
    let l = spec.build()?;
    let g = l
        .stable_gains()
        .context("linear stability of the loop file")?;
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loop": describe(&l),
            "stable": g.stable,
            "crossings": g.crossings.iter().map(|c| serde_json::json!({"gain": c.a1, "w": c.w})).collect::<Vec<_>>(),
        }))?),
        _ => {
            let mut rows = Vec::new();
            for iv in &g.stable {
                rows.push(vec![
                    "stable".into(),
                    f(fmt, iv.lo),
                    iv.hi.map_or("inf".into(), |h| f(fmt, h)),
                    String::new(),
                ]);
            }
            if g.stable.is_empty() {
                rows.push(vec![
                    "stable".into(),
                    "none".into(),
                    String::new(),
                    String::new(),
                ]);
            }
            for c in &g.crossings {
                rows.push(vec![
                    "crossing".into(),
                    f(fmt, c.a1),
                    String::new(),
                    if c.w.is_finite() {
                        f(fmt, c.w)
                    } else {
                        "inf".into()
                    },
                ]);
            }
            let lo = format!("{}_lo", g.gain);
            let hi = format!("{}_hi", g.gain);
            out_rows(fmt, &["row", &lo, &hi, "w_rad_s"], rows)
        }
    }
}

/// `gain-phase --loop`: `|L(jw)|`, dB and continuous phase at each gain.
pub fn gain_phase(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    a1: Option<&NumList>,
    ws: &[f64],
    fmt: Format,
) -> Result<()> {
    let base = spec.build()?;
    let gains = arg.gains(&base, a1);
    crate::limits::check(
        "gain-phase gains x frequencies",
        crate::limits::product(&[gains.len(), ws.len()]),
        crate::limits::POINTS,
    )?;
    let mut curves = Vec::new();
    for &k in &gains {
        let l = base.with_gain(k);
        let tf = l.linear.transfer_function();
        let pts = dfstab::linear::gain_phase(&tf, ws);
        curves.push((k, pts));
    }
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loop": describe(&base),
            "curves": curves.iter().map(|(k, p)| serde_json::json!({"gain": k, "points": p})).collect::<Vec<_>>(),
        }))?),
        _ => {
            let mut rows = Vec::new();
            for (k, pts) in &curves {
                for p in pts {
                    rows.push(vec![
                        f(fmt, *k),
                        f(fmt, p.w),
                        f(fmt, p.mag),
                        f(fmt, p.mag_db),
                        f(fmt, p.phase_deg),
                    ]);
                }
            }
            let g = base.gain.name.clone();
            out_rows(fmt, &[&g, "w_rad_s", "mag", "mag_db", "phase_deg"], rows)
        }
    }
}

/// `limit-cycles --loop`: every solution of `1 + N L = 0` at each gain, with its stability.
pub fn limit_cycles(
    spec: &LoopSpec,
    arg: &LoopFileArg,
    a1: Option<&NumList>,
    all_branches: bool,
    fmt: Format,
) -> Result<()> {
    let base = spec.build()?;
    let gains = arg.checked_gains(&base, a1, crate::limits::SLOW_POINTS)?;
    let df = base.describing(all_branches)?;
    let scale = dfstab::balance::Nonlinearity::beta_limit_rad(&df);
    let table = dfstab::balance::DfTable::new(&df, base.search_box())?;
    let mut cases = Vec::new();
    for &k in &gains {
        cases.push(base.with_gain(k).case_in(&table)?);
    }
    let engine = matches!(base.element, dfstab::nonlinearity::Element::Engine { .. });
    match fmt {
        Format::Json => {
            let cs: Vec<_> = cases
                .iter()
                .map(|c| {
                    serde_json::json!({
                        "gain": c.gain,
                        "linearly_stable": c.linearly_stable,
                        "verdict": c.verdict,
                        "limit_cycles": c.limit_cycles.cycles.iter().map(|l| serde_json::json!({
                            "amplitude": l.sigma * scale,
                            "sigma": engine.then_some(l.sigma),
                            "beta0_deg": engine.then_some(l.beta0_deg),
                            "w": l.w, "stability": l.stability, "branch": l.branch,
                            "residual": l.residual, "harmonic_ratio": l.harmonic_ratio,
                        })).collect::<Vec<_>>(),
                    })
                })
                .collect();
            common::print(&common::to_json(
                &serde_json::json!({"loop": describe(&base), "cases": cs}),
            )?)
        }
        _ => {
            let mut rows = Vec::new();
            for c in &cases {
                let lin = c
                    .linearly_stable
                    .map_or("undefined".to_string(), |s| s.to_string());
                if c.limit_cycles.cycles.is_empty() {
                    rows.push(vec![
                        f(fmt, c.gain),
                        lin.clone(),
                        "none".into(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                        String::new(),
                    ]);
                }
                for l in &c.limit_cycles.cycles {
                    rows.push(vec![
                        f(fmt, c.gain),
                        lin.clone(),
                        f(fmt, l.sigma * scale),
                        if engine {
                            f(fmt, l.sigma)
                        } else {
                            String::new()
                        },
                        f(fmt, l.w),
                        common::enum_name(l.stability),
                        l.branch.to_string(),
                        l.harmonic_ratio.map_or(String::new(), |h| f(fmt, h)),
                    ]);
                }
            }
            let g = base.gain.name.clone();
            out_rows(
                fmt,
                &[
                    &g,
                    "linearly_stable",
                    "amplitude",
                    "sigma",
                    "w_rad_s",
                    "stability",
                    "branch",
                    "harmonic_ratio",
                ],
                rows,
            )
        }
    }
}

/// `boundaries --loop`: the boundary branches `amplitude(gain)` up to `gain_max`.
pub fn boundaries(spec: &LoopSpec, gain_max: f64, fmt: Format) -> Result<()> {
    let l = spec.build()?;
    let opts = dfstab::balance::ContinuationOptions {
        a1_max: gain_max,
        ..Default::default()
    };
    let (branches, linear) = l.boundaries(&opts, false)?;
    let scale = dfstab::balance::Nonlinearity::beta_limit_rad(&l.describing(false)?);
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "loop": describe(&l),
            "linear_crossings": linear,
            "branches": branches.iter().map(|b| serde_json::json!({
                "start": b.start, "end": b.end,
                "points": b.points.iter().map(|p| serde_json::json!({
                    "gain": p.a1, "amplitude": p.sigma * scale, "sigma": p.sigma, "w": p.w,
                    "stability": p.stability, "branch": p.branch,
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        }))?),
        _ => {
            let mut rows = Vec::new();
            for (i, b) in branches.iter().enumerate() {
                for p in &b.points {
                    rows.push(vec![
                        i.to_string(),
                        f(fmt, p.a1),
                        f(fmt, p.sigma * scale),
                        f(fmt, p.w),
                        common::enum_name(p.stability),
                        p.branch.to_string(),
                    ]);
                }
            }
            let g = l.gain.name.clone();
            out_rows(
                fmt,
                &[
                    "branch",
                    &g,
                    "amplitude",
                    "w_rad_s",
                    "stability",
                    "df_branch",
                ],
                rows,
            )
        }
    }
}

/// `root-locus --loop`: the closed-loop roots of the linearised loop from gain 0 to `gain_max`.
pub fn root_locus(spec: &LoopSpec, gain_max: f64, points: usize, fmt: Format) -> Result<()> {
    let l = spec.build()?;
    let (p0, p1) = l.char_poly_parts().context("root locus of the loop file")?;
    let rl = dfstab::linear::root_locus_affine(&p0, &p1, gain_max, points)?;
    match fmt {
        Format::Json => {
            let c =
                |v: &[num_complex::Complex64]| v.iter().map(|z| [z.re, z.im]).collect::<Vec<_>>();
            common::print(&common::to_json(&serde_json::json!({
                "loop": describe(&l), "gains": rl.gains,
                "branches": rl.branches.iter().map(|b| c(b)).collect::<Vec<_>>(),
                "start": c(&rl.start), "end": c(&rl.end),
            }))?)
        }
        _ => {
            let mut rows = Vec::new();
            for (i, k) in rl.gains.iter().enumerate() {
                for (r, b) in rl.branches.iter().enumerate() {
                    rows.push(vec![
                        common::num(*k),
                        r.to_string(),
                        common::num(b[i].re),
                        common::num(b[i].im),
                    ]);
                }
            }
            let g = l.gain.name.clone();
            out_rows(fmt, &[&g, "branch", "re", "im"], rows)
        }
    }
}

/// `df --loop`: the loop element's describing function on the grid `amplitudes x ws`, every branch.
pub fn element_df(
    path: &std::path::Path,
    amplitudes: Option<&NumList>,
    ws: Option<&NumList>,
    fmt: Format,
) -> Result<()> {
    use dfstab::balance::Nonlinearity;
    let l = dfstab::loopfile::read(path)?.build()?;
    let engine = engine_scale(&l).is_some();
    let Some(amps) = amplitudes else {
        bail!(
            "df --loop needs {} (a list)",
            if engine { "--sigma" } else { "--amplitude" }
        );
    };
    let Some(ws) = ws else {
        bail!("df --loop needs --w (frequencies in rad/s, a list)");
    };
    for (name, list) in [("--amplitude", amps), ("--w", ws)] {
        if let Some(v) = list.0.iter().find(|v| **v <= 0.0) {
            bail!("{name} values must be > 0 (got {v})");
        }
    }
    let slow = engine || matches!(l.element, dfstab::nonlinearity::Element::Static { .. });
    crate::limits::check(
        "df --loop grid amplitudes x frequencies",
        crate::limits::product(&[amps.0.len(), ws.0.len()]),
        if slow {
            crate::limits::SLOW_POINTS
        } else {
            crate::limits::POINTS
        },
    )?;
    let df = l.describing(true)?;
    let mut rows = Vec::new();
    let mut pts = Vec::new();
    for &a in &amps.0 {
        for &w in &ws.0 {
            for b in df.branches(a, w)? {
                pts.push(serde_json::json!({
                    "amplitude": if engine { a * df.beta_limit_rad() } else { a },
                    "sigma": engine.then_some(a),
                    "w": w, "n_re": b.n.re, "n_im": b.n.im, "n_mag": b.n.norm(),
                    "n_phase_deg": b.n.arg().to_degrees(), "branch": b.branch, "attracting": b.attracting,
                }));
                rows.push(vec![
                    f(fmt, if engine { a * df.beta_limit_rad() } else { a }),
                    if engine { f(fmt, a) } else { String::new() },
                    f(fmt, w),
                    f(fmt, b.n.norm()),
                    f(fmt, b.n.arg().to_degrees()),
                    b.branch.to_string(),
                    b.attracting.to_string(),
                ]);
            }
        }
    }
    match fmt {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "element": l.element, "points": pts,
        }))?),
        _ => out_rows(
            fmt,
            &[
                "amplitude",
                "sigma",
                "w_rad_s",
                "n_mag",
                "n_phase_deg",
                "branch",
                "attracting",
            ],
            rows,
        ),
    }
}
