//! `dfstab vehicle`: show the coefficients in use or print a template.

use crate::common::{self, Format, VehicleArg};

/// Arguments of `dfstab vehicle`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the coefficients in use and the derived plant theta/gamma = A(s)/C(s).
    #[arg(long, conflicts_with = "template")]
    show: bool,
    /// Print a commented TOML vehicle file (the values in use) to edit and pass to --vehicle.
    #[arg(long)]
    template: bool,
    #[command(flatten)]
    vehicle: VehicleArg,
    /// Compute the coefficients from physical data (TOML: mass, pitch_inertia, velocity,
    /// density, thrust, drag, control_thrust, cg_station, gimbal_station, stations, radii; SI
    /// units; see examples/studies/max-q-physical.toml) and show them.
    #[arg(long, value_name = "FILE", conflicts_with = "vehicle")]
    from_physical: Option<std::path::PathBuf>,
    /// Output format for --show.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    format: Format,
}

/// Runs the command.
pub fn run(args: &Args) -> anyhow::Result<()> {
    let v = match &args.from_physical {
        Some(path) => {
            use anyhow::Context;
            let text = crate::limits::read_input(path, "physical data")?;
            dfstab::physical::PhysicalData::from_toml_str(&text)
                .and_then(|p| p.vehicle())
                .with_context(|| format!("physical data {}", path.display()))?
        }
        None => args.vehicle.load()?,
    };
    if args.template {
        return common::print(&v.to_toml_template());
    }
    let plant = v.plant()?;
    match args.format {
        Format::Json => {
            let doc = serde_json::json!({
                "vehicle": v,
                "plant": {"num": plant.num.coeffs(), "den": plant.den.coeffs(),
                          "poles": plant.poles().iter().map(|p| [p.re, p.im]).collect::<Vec<_>>(),
                          "zeros": plant.zeros().iter().map(|p| [p.re, p.im]).collect::<Vec<_>>()},
            });
            common::print(&common::to_json(&doc)?)
        }
        Format::Csv | Format::Table => {
            let rows: Vec<Vec<String>> = dfstab::vehicle::KEYS
                .iter()
                .zip(v.values())
                .map(|((k, unit, what), x)| {
                    vec![
                        k.to_string(),
                        common::num(x),
                        unit.to_string(),
                        what.to_string(),
                    ]
                })
                .collect();
            let header = ["key", "value", "unit", "meaning"];
            if args.format == Format::Csv {
                return common::print(&common::to_csv(&header, &rows)?);
            }
            let mut s = format!("vehicle: {}\n\n", v.name);
            s.push_str(&common::to_table(&header, &rows));
            s.push_str(&format!(
                "\nplant theta/gamma = A(s)/C(s), common factors cancelled (eqs. 20-21):\n  A(s) = {}\n  C(s) = {}\n  poles: {}\n",
                plant.num,
                plant.den,
                plant
                    .poles()
                    .iter()
                    .map(|p| format!("{:.6}{:+.6}j", p.re, p.im))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            common::print(&s)
        }
    }
}
