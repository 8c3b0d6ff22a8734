//! `dfstab gain-phase`: `|G(jw)|` and phase (paper figure 9), and margins of the linear loop.

use dfstab::linear::{gain_phase, log_grid, margins, open_loop_g, LoopParams};

use crate::common::{self, Format, NumList, VehicleArg};
use crate::limits;

/// Arguments of `dfstab gain-phase`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Attitude gain a0 (dimensionless).
    #[arg(long, default_value_t = 20.0, allow_hyphen_values = true)]
    a0: f64,
    /// Rate gain(s) a1, s. Lists: `a,b,c` or `start:stop:step`.
    #[arg(long, default_value = "12,35", allow_hyphen_values = true)]
    a1: NumList,
    /// Engine natural frequency wn, rad/s (for the margins of the linear loop E G).
    #[arg(long, default_value_t = 2.0, allow_hyphen_values = true)]
    wn: f64,
    /// Engine damping ratio xi (for the margins).
    #[arg(long, default_value_t = 0.4, allow_hyphen_values = true)]
    xi: f64,
    /// Lowest frequency, rad/s.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    w_min: f64,
    /// Highest frequency, rad/s.
    #[arg(long, default_value_t = 50.0, allow_hyphen_values = true)]
    w_max: f64,
    /// Number of log-spaced frequencies.
    #[arg(long, default_value_t = 400)]
    points: usize,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: crate::general::LoopFileArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    if let Some(spec) = args
        .looparg
        .spec(|| Ok(crate::general::linear_overrides(args.a0, args.xi, args.wn)))?
    {
        let ws = dfstab::linear::log_grid(args.w_min, args.w_max, args.points)?;
        return crate::general::gain_phase(&spec, &args.looparg, Some(&args.a1), &ws, args.format);
    }
    let vehicle = args.vehicle.load()?;
    let plant = vehicle.plant()?;
    let p = LoopParams::new(args.xi, args.wn, args.a0)?;
    let count = limits::product(&[args.points, args.a1.0.len()]);
    let what = format!(
        "gain-phase grid points x a1 = {} x {}",
        args.points,
        args.a1.0.len()
    );
    limits::check(&what, count, limits::POINTS)?;
    limits::check_memory(&what, count, 500)?;
    let ws = log_grid(args.w_min, args.w_max, args.points)?;
    let mut curves = Vec::new();
    for &a1 in &args.a1.0 {
        dfstab::error::require_positive("a1", a1)?;
        let g = open_loop_g(&plant, args.a0, a1);
        let pts = gain_phase(&g, &ws);
        let m = margins(&plant, &p, a1, args.w_min, args.w_max)?;
        curves.push((a1, pts, m));
    }
    match args.format {
        Format::Json => {
            let doc = serde_json::json!({
                "vehicle": vehicle.name, "a0": args.a0, "wn": args.wn, "xi": args.xi,
                "curves": curves.iter().map(|(a1, pts, m)| serde_json::json!({
                    "a1": a1, "points": pts, "margins": m})).collect::<Vec<_>>(),
            });
            common::print(&common::to_json(&doc)?)
        }
        Format::Csv | Format::Table => {
            let rows: Vec<Vec<String>> = curves
                .iter()
                .flat_map(|(a1, pts, _)| {
                    pts.iter().map(move |q| {
                        vec![
                            common::num(*a1),
                            common::num(q.w),
                            common::num(q.mag),
                            common::num(q.mag_db),
                            common::num(q.phase_deg),
                        ]
                    })
                })
                .collect();
            let header = ["a1", "w", "mag", "mag_db", "phase_deg"];
            if args.format == Format::Csv {
                return common::print(&common::to_csv(&header, &rows)?);
            }
            let mut s = format!(
                "G(jw) = (a0 + a1 s) A(s)/C(s) (eq. 24), a0 = {}; w in rad/s, phase in degrees\n\n",
                args.a0
            );
            s.push_str(&common::to_table(
                &["a1 [s]", "w [rad/s]", "|G|", "|G| [dB]", "phase [deg]"],
                &rows,
            ));
            s.push_str(&format!(
                "\nMargins of the linear loop E(s) G(s) (xi = {}, wn = {} rad/s):\n",
                args.xi, args.wn
            ));
            for (a1, _, m) in &curves {
                let pm: Vec<String> = m
                    .phase_margins
                    .iter()
                    .map(|(w, pm)| format!("{pm:.2} deg at {w:.4} rad/s"))
                    .collect();
                let gm: Vec<String> = m
                    .gain_margins
                    .iter()
                    .map(|(w, gm)| format!("{gm:.2} dB at {w:.4} rad/s"))
                    .collect();
                s.push_str(&format!(
                    "  a1 = {a1}: closed loop {}; phase margins: {}; gain margins: {}\n",
                    if m.closed_loop_stable {
                        "stable"
                    } else {
                        "unstable"
                    },
                    if pm.is_empty() {
                        "none".into()
                    } else {
                        pm.join(", ")
                    },
                    if gm.is_empty() {
                        "none".into()
                    } else {
                        gm.join(", ")
                    },
                ));
            }
            common::print(&s)
        }
    }
}
