//! `dfstab orbit`: the exact periodic orbit of the nonlinear closed loop near a simulated motion,
//! with its Floquet multipliers (the describing function's cycle checked without the
//! approximation).

use dfstab::orbit::{orbit_from_run, OrbitSettings, PeriodicOrbit};
use dfstab::simulate::{near_cycle_initial, simulate, InitialState};

use super::simulate::CycleArg;
use crate::common::{self, Format, LoopArgs, VehicleArg};
use crate::limits;

/// Arguments of `dfstab orbit`.
///
/// Simulates the closed loop from the given start for --t-end s (as `dfstab simulate`), then finds
/// the periodic orbit through the run's last crossing of the Poincaré section theta' = 0 by
/// Newton's method on the return map, and reports it: sigma (fundamental of beta_c / beta_l), w,
/// period, mean, time on the stops, events per period, and the four Floquet multipliers with the
/// stability they give (stable when all lie inside the unit circle). A run that has not settled
/// gives the unstable orbit it passes near: at beta_l = 90 deg, a1 = 35 the symmetric orbit
/// (multipliers 1.65, 1.20, 0.20), while the motion settles only later, on a stable 25-return
/// orbit (`dfstab attractor`).
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    lp: LoopArgs,
    /// Initial attitude theta of the warm-up run, degrees.
    #[arg(long, default_value_t = 5.0, allow_hyphen_values = true)]
    theta0_deg: f64,
    /// Start the warm-up run on the linearised limit cycle of a harmonic-balance prediction
    /// instead: SIGMA:W (amplitude ratio beta0/beta_l, frequency in rad/s).
    #[arg(long, value_name = "SIGMA:W")]
    near_cycle: Option<CycleArg>,
    /// Simulated time of the warm-up run, s.
    #[arg(long, default_value_t = 300.0, allow_hyphen_values = true)]
    t_end: f64,
    /// Required scaled residual of the return map, P(u) - u.
    #[arg(long, default_value_t = 1e-9, allow_hyphen_values = true)]
    tol: f64,
    /// Relative tolerance of the integration of the return map.
    #[arg(long, default_value_t = 1e-11, allow_hyphen_values = true)]
    rtol: f64,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// With --loop: the initial state of the loop's linear part, one value per state (default:
    /// 0.01 in the first state, 0 elsewhere; the element starts at rest).
    #[arg(
        long,
        value_name = "LIST",
        requires = "loop_file",
        allow_hyphen_values = true
    )]
    x0: Option<crate::common::NumList>,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Continue the exact orbit in the gain (a1, or the loop file's gain) over START:STOP by
    /// pseudo-arclength from the orbit at --a1 (or the loop's gain), with its bifurcations
    /// (fold, flip, Neimark-Sacker, grazing, symmetry breaking). At every flip the period-doubled
    /// branch is switched onto and continued on the two-return map (its `returns` is 2).
    #[arg(long = "continue", value_name = "START:STOP")]
    continue_range: Option<String>,
    /// With --continue: where the branches start. `simulation`: the orbit the warm-up run settles
    /// near; `df`: every harmonic-balance limit cycle at the start gain (stable and unstable,
    /// each brought onto the section by a run from its linearised cycle to its first maximum, then
    /// Newton), one pair of branches per cycle that converges; `saddle`: every saddle cycle that
    /// `verify` finds at the start gain (threshold bisection, then the saddle between the runs
    /// either side; the paper's loop only).
    #[arg(long, value_enum, default_value_t = super::orbit_continue::From::Simulation, requires = "continue_range")]
    from: super::orbit_continue::From,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

fn rows(o: &PeriodicOrbit) -> Vec<(String, String, &'static str)> {
    let s = |x: f64| common::sig(x, 7);
    let mut v = vec![
        (
            "stability".into(),
            common::enum_name(o.stability),
            "from the multipliers",
        ),
        ("sigma".into(), s(o.sigma), "fundamental of beta_c / beta_l"),
        ("beta0_deg".into(), s(o.beta0_deg), "deg"),
        (
            "sigma_peak".into(),
            s(o.sigma_peak),
            "half peak-to-peak / beta_l",
        ),
        ("w".into(), s(o.w), "rad/s"),
        ("period".into(), s(o.period), "s"),
        ("mean_deg".into(), s(o.mean_deg), "deg, mean of beta_c"),
        ("stop_fraction".into(), s(o.stop_fraction), "of the period"),
        ("theta_amp_deg".into(), s(o.theta_amp_deg), "deg"),
        (
            "events".into(),
            format!(
                "{} impacts, {} touches, {} releases",
                o.impacts, o.touches, o.releases
            ),
            "per period",
        ),
        (
            "spectral_radius".into(),
            s(o.spectral_radius),
            "largest |multiplier|",
        ),
    ];
    for (k, m) in o.multipliers.iter().enumerate() {
        v.push((
            format!("multiplier_{}", k + 1),
            format!("{} {:+.6}j (|.| {})", common::sig(m.re, 7), m.im, s(m.abs)),
            "Floquet",
        ));
    }
    v.push((
        "residual".into(),
        format!("{:.2e}", o.residual),
        "scaled |P(u) - u|",
    ));
    v.push(("iterations".into(), o.iterations.to_string(), "Newton"));
    v
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(r) = &args.continue_range {
        let range = super::orbit_continue::parse_range(r)?;
        let spec = args
            .looparg
            .spec(|| Ok(crate::general::loop_overrides(&args.lp)))?;
        let (l, paper) = match spec {
            Some(spec) => (spec.build()?, None),
            None => {
                let vehicle = args.vehicle.load()?;
                let mut cfg = dfstab::simulate::SimConfig::new(
                    args.lp.xi, args.lp.wn, args.lp.a0, args.lp.a1,
                );
                cfg.vehicle = vehicle.clone();
                cfg.beta_limit_deg = args.lp.beta_limit;
                let l = dfstab::feedback::Loop::lester(
                    &vehicle,
                    args.lp.a0,
                    args.lp.a1,
                    args.lp.xi,
                    args.lp.wn,
                    args.lp.beta_limit,
                )?;
                (l, Some(cfg))
            }
        };
        return super::orbit_continue::run(
            &l,
            paper.as_ref(),
            range,
            args.t_end,
            args.from,
            args.format,
        );
    }
    if let Some(spec) = args
        .looparg
        .spec(|| Ok(crate::general::loop_overrides(&args.lp)))?
    {
        return crate::general::orbit_loop(
            &spec,
            &args.looparg,
            args.t_end,
            args.x0.as_ref(),
            args.format,
        );
    }
    let mut cfg = args.lp.config();
    cfg.vehicle = args.vehicle.load()?;
    cfg.t_end = args.t_end;
    cfg.initial = match args.near_cycle {
        Some(c) => near_cycle_initial(&cfg, c.sigma, c.w)?,
        None => InitialState {
            theta_deg: args.theta0_deg,
            ..InitialState::default()
        },
    };
    let settings = OrbitSettings {
        tol: args.tol,
        rtol: args.rtol,
        ..OrbitSettings::default()
    };
    // Checked before the warm-up run, so that a bad value fails at once.
    dfstab::error::require_positive("tol", args.tol)?;
    dfstab::error::require_positive("rtol", args.rtol)?;
    cfg.validate()?;
    limits::check_run("t-end", args.t_end, args.lp.wn)?;
    let run = simulate(&cfg)?;
    let orbit = orbit_from_run(&cfg, &run, &settings)?;
    match args.format {
        Format::Json => common::print(&common::to_json(&orbit)?),
        Format::Csv => {
            let o = &orbit;
            let mut header: Vec<String> = [
                "stability",
                "sigma",
                "beta0_deg",
                "sigma_peak",
                "w",
                "period",
                "mean_deg",
                "stop_fraction",
                "theta_amp_deg",
                "impacts",
                "touches",
                "releases",
                "spectral_radius",
                "residual",
                "iterations",
            ]
            .map(String::from)
            .to_vec();
            let mut values: Vec<String> = vec![
                common::enum_name(o.stability),
                common::num(o.sigma),
                common::num(o.beta0_deg),
                common::num(o.sigma_peak),
                common::num(o.w),
                common::num(o.period),
                common::num(o.mean_deg),
                common::num(o.stop_fraction),
                common::num(o.theta_amp_deg),
                o.impacts.to_string(),
                o.touches.to_string(),
                o.releases.to_string(),
                common::num(o.spectral_radius),
                common::num(o.residual),
                o.iterations.to_string(),
            ];
            for (k, m) in o.multipliers.iter().enumerate() {
                header.push(format!("multiplier_{}_re", k + 1));
                header.push(format!("multiplier_{}_im", k + 1));
                values.push(common::num(m.re));
                values.push(common::num(m.im));
            }
            let h: Vec<&str> = header.iter().map(String::as_str).collect();
            common::print(&common::to_csv(&h, &[values])?)
        }
        Format::Table => {
            let mut s = format!(
                "Periodic orbit of the closed loop a0 = {}, a1 = {} s, wn = {} rad/s, xi = {}, \
                 beta_l = {} deg (Newton from the last section crossing of a {} s run)\n\n",
                args.lp.a0, args.lp.a1, args.lp.wn, args.lp.xi, args.lp.beta_limit, args.t_end
            );
            let t: Vec<Vec<String>> = rows(&orbit)
                .into_iter()
                .map(|(k, v, u)| vec![k, v, u.to_string()])
                .collect();
            s.push_str(&common::to_table(&["quantity", "value", "meaning"], &t));
            common::print(&s)
        }
    }
}
