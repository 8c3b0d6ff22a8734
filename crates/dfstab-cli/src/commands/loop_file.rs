//! `dfstab loop`: loop-file templates, and what a loop file describes.

use anyhow::{bail, Result};
use dfstab::loopfile::{TEMPLATE_GENERAL, TEMPLATE_VEHICLE};

use crate::common::{self, Format};

/// Which template `--template` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TemplateKind {
    /// A transfer function (or state space) with a saturation, relay, backlash, rate limit, ...
    General,
    /// A launch vehicle: rigid body, bending and slosh modes, autopilot filters, engine with stops.
    Vehicle,
}

/// Loop files: a commented template to start from, or the loop a file describes.
///
/// A loop file (TOML) is given to `linear`, `gain-phase`, `limit-cycles`, `boundaries`,
/// `simulate` and `orbit` with --loop FILE.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print a commented loop file to edit.
    #[arg(long, value_enum, value_name = "KIND", num_args = 0..=1, default_missing_value = "general")]
    template: Option<TemplateKind>,
    /// Read a loop file and show the loop it builds: the gain path, the element, L(s), its poles
    /// and the small-signal linearisation.
    #[arg(long, value_name = "FILE", conflicts_with = "template")]
    show: Option<std::path::PathBuf>,
    /// Output format of --show.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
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
    let Some(path) = &args.show else {
        bail!("give --template [general|vehicle] or --show FILE");
    };
    let l = dfstab::loopfile::read(path)?.build()?;
    let tf = l.linear.transfer_function();
    let poles = tf.poles();
    let lin = l.linearisation().ok();
    match args.format {
        Format::Json => common::print(&common::to_json(&serde_json::json!({
            "gain_name": l.gain.name, "gain": l.gain.value, "a0": l.a0, "element": l.element,
            "num": tf.num.coeffs().iter().rev().collect::<Vec<_>>(),
            "den": tf.den.coeffs().iter().rev().collect::<Vec<_>>(),
            "poles": poles.iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
            "linearisation": lin.as_ref().map(|t| serde_json::json!({
                "num": t.num.coeffs().iter().rev().collect::<Vec<_>>(),
                "den": t.den.coeffs().iter().rev().collect::<Vec<_>>(),
            })),
        }))?),
        _ => {
            let desc = |p: &dfstab::poly::Poly| {
                p.coeffs()
                    .iter()
                    .rev()
                    .map(|c| common::sig(*c, 8))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let mut rows = vec![
                vec!["gain".into(), format!("{} = {}", l.gain.name, l.gain.value)],
                vec!["element".into(), serde_json::to_string(&l.element)?],
                vec!["L num (highest power first)".into(), desc(&tf.num)],
                vec!["L den".into(), desc(&tf.den)],
                vec![
                    "poles of L".into(),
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
                ],
                vec![
                    "linearisation".into(),
                    lin.map_or("none (a relay has no small-signal gain)".into(), |t| {
                        format!("({}) / ({})", desc(&t.num), desc(&t.den))
                    }),
                ],
            ];
            if let Some(a0) = l.a0 {
                rows.insert(1, vec!["a0".into(), common::num(a0)]);
            }
            if args.format == Format::Csv {
                common::print(&common::to_csv(&["item", "value"], &rows)?)
            } else {
                common::print(&common::to_table(&["item", "value"], &rows))
            }
        }
    }
}
