//! `dfstab loop`: loop-file templates, and what a loop file describes.

use anyhow::{bail, Result};
use dfstab::loopfile::{TEMPLATE_GENERAL, TEMPLATE_VEHICLE};
use dfstab::poly::Poly;

use crate::common::{self, Format, NumList, VehicleArg};
use crate::limits;
use crate::render::{self, complex, Cell, LoopOutput};
use crate::resolve::{self, Defaults, Gains, LoopFileArg, PaperArgs, Work};

/// Which template `--template` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TemplateKind {
    /// A transfer function (or state space) with a saturation, relay, backlash, rate limit, ...
    General,
    /// A launch vehicle: rigid body, bending and slosh modes, autopilot filters, engine with stops.
    Vehicle,
}

/// Loop files: a commented template to start from, or the loop that the arguments build.
///
/// A loop file (TOML) is given to `linear`, `gain-phase`, `root-locus`, `limit-cycles`,
/// `boundaries`, `df`, `simulate`, `orbit` and `verify` with --loop FILE. `--show` prints the loop
/// a file builds (`--show FILE`, or `--show --loop FILE` with overrides), or without a file the
/// paper's loop of the flags (defaults: --a0 20 --a1 35 --xi 0.4 --wn 2 --beta-limit 90).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print a commented loop file to edit.
    #[arg(long, value_enum, value_name = "KIND", num_args = 0..=1, default_missing_value = "general")]
    template: Option<TemplateKind>,
    /// Show the loop: the gain path, the element, L(s), its poles and the small-signal
    /// linearisation; of FILE when given.
    #[arg(long, value_name = "FILE", num_args = 0..=1, conflicts_with = "template")]
    show: Option<Option<std::path::PathBuf>>,
    #[command(flatten)]
    paper: PaperArgs,
    /// Rate gain a1, s, of a vehicle loop (one value).
    #[arg(long, value_name = "A1")]
    a1: Option<NumList>,
    #[command(flatten)]
    vehicle: VehicleArg,
    #[command(flatten)]
    looparg: LoopFileArg,
    /// Output format of --show.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

const DEFAULTS: Defaults = Defaults::worked(&[resolve::PAPER_A1]);

fn desc(p: &Poly) -> Vec<f64> {
    p.coeffs().iter().rev().copied().collect()
}

/// Runs the command.
pub fn run(args: &Args) -> Result<()> {
    if let Some(k) = args.template {
        let text = match k {
            TemplateKind::General => TEMPLATE_GENERAL,
            TemplateKind::Vehicle => TEMPLATE_VEHICLE,
        };
        return common::print(text.trim_end());
    }
    let Some(show) = &args.show else {
        bail!("give --template [general|vehicle] or --show [FILE]");
    };
    let mut file = args.looparg.clone();
    if let Some(path) = show {
        if file.loop_file.is_some() {
            bail!("give the loop file once: --show FILE or --show --loop FILE");
        }
        file.loop_file = Some(path.clone());
    }
    let gains = match (&args.a1, &file.gain) {
        (Some(l), _) | (None, Some(l)) if l.0.len() > 1 => {
            bail!(
                "loop --show builds the loop at one gain (got {})",
                l.0.len()
            )
        }
        _ => Gains::Listed {
            a1: args.a1.as_ref(),
        },
    };
    let loops = resolve::resolve(
        &args.paper,
        &args.vehicle,
        &file,
        gains,
        &DEFAULTS,
        &Work {
            command: "loop --show",
            limit: limits::POINTS,
            per_case: 1,
            bytes_each: 10_000,
        },
    )?;
    let mut outs = Vec::new();
    for item in &loops.items {
        let l = &item.lp;
        let tf = l.linear.transfer_function();
        let poles = tf.poles();
        let lin = l.linearisation().ok();
        let mut out = LoopOutput::default();
        out.key("num", desc(&tf.num))?;
        out.key("den", desc(&tf.den))?;
        out.key(
            "poles",
            poles.iter().map(|z| complex(*z)).collect::<Vec<_>>(),
        )?;
        out.key(
            "linearisation",
            lin.as_ref()
                .map(|t| serde_json::json!({"num": desc(&t.num), "den": desc(&t.den)})),
        )?;
        let show = |p: &Poly| {
            desc(p)
                .iter()
                .map(|c| common::sig(*c, 8))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut rows = vec![
            ("gain", format!("{} = {}", l.gain.name, l.gain.value)),
            ("element", serde_json::to_string(&l.element)?),
            ("L num (highest power first)", show(&tf.num)),
            ("L den", show(&tf.den)),
            (
                "poles of L",
                poles
                    .iter()
                    .map(|p| {
                        let sign = if p.im < 0.0 { '-' } else { '+' };
                        format!(
                            "{} {sign} {}j",
                            common::sig(p.re, 6),
                            common::sig(p.im.abs(), 6)
                        )
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            (
                "linearisation",
                lin.map_or("none (a relay has no small-signal gain)".into(), |t| {
                    format!("({}) / ({})", show(&t.num), show(&t.den))
                }),
            ),
        ];
        if let Some(a0) = l.a0 {
            rows.insert(1, ("a0", common::num(a0)));
        }
        out.rows = rows
            .into_iter()
            .map(|(k, v)| vec![Cell::text(k), Cell::Text(v)])
            .collect();
        outs.push(out);
    }
    render::print(args.format, &loops, &["item", "value"], outs)
}
