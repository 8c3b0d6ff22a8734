//! The region figure of a study, one per flight condition (`dfstab study`): every gain set of the
//! grid as a cell coloured by the share of its dispersed cases that are linearly stable and free of
//! limit cycles up to the study's amplitude. Drawn from a [`dfstab::study::Summary`]; computes
//! nothing.

use plotters::coord::Shift;
use plotters::prelude::*;

use dfstab::study::run::ConditionSummary;
use dfstab::study::{GainAxis, Summary};

use super::font::FAMILY;
use super::Draw;
use crate::error::{Error, Result};

/// Pixel size of a region figure.
pub const SIZE: (u32, u32) = (900, 620);

/// The colour of a cell with `share` of its cases cycle-free: green for all, red for none,
/// orange shades between.
fn colour(share: f64, all: bool) -> RGBColor {
    if all {
        RGBColor(46, 160, 67)
    } else if share <= 0.0 {
        RGBColor(207, 34, 46)
    } else {
        let t = share.clamp(0.0, 1.0);
        RGBColor(240, (120.0 + 100.0 * t) as u8, 60)
    }
}

/// Draws the region of condition `c` of `s`.
pub fn region<DB: DrawingBackend>(
    s: &Summary,
    c: &ConditionSummary,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let (nx, ny) = (s.a1_values.len(), s.axis_values.len());
    let ylabel = match s.axis {
        GainAxis::A0 => "attitude gain a0",
        GainAxis::Mu => "mu = a0/a1, 1/s",
    };
    let title = format!(
        "{}: gain sets cycle-free up to sigma = {} in all {} samples",
        c.name, s.amplitude, s.samples
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FAMILY, 20))
        .margin(16)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5f64..nx as f64 - 0.5, -0.5f64..ny as f64 - 0.5)?;
    let a1 = s.a1_values.clone();
    let ax = s.axis_values.clone();
    let fmt = |v: f64| {
        let t = format!("{v:.3}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    // Cells are centred on their grid index; label only the indices.
    let at = |v: &[f64], x: f64| {
        let i = x.round();
        if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < v.len() {
            fmt(v[i as usize])
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("rate gain a1, s")
        .y_desc(ylabel)
        .x_labels(nx.min(12) + 1)
        .y_labels(ny.min(12) + 1)
        .x_label_formatter(&|x| at(&a1, *x))
        .y_label_formatter(&|y| at(&ax, *y))
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()?;
    chart.draw_series(c.gains.iter().enumerate().map(|(g, gs)| {
        let (i, j) = (g / nx, g % nx);
        let share = if gs.cases > 0 {
            gs.cycle_free as f64 / gs.cases as f64
        } else {
            0.0
        };
        Rectangle::new(
            [
                (j as f64 - 0.5, i as f64 - 0.5),
                (j as f64 + 0.5, i as f64 + 0.5),
            ],
            colour(share, gs.in_region).filled(),
        )
    }))?;
    chart.draw_series(c.gains.iter().enumerate().map(|(g, _)| {
        let (i, j) = (g / nx, g % nx);
        Rectangle::new(
            [
                (j as f64 - 0.5, i as f64 - 0.5),
                (j as f64 + 0.5, i as f64 + 0.5),
            ],
            WHITE.stroke_width(1),
        )
    }))?;
    for (label, col) in [
        ("every sample cycle-free", colour(1.0, true)),
        ("some samples", colour(0.5, false)),
        ("none", colour(0.0, false)),
    ] {
        chart
            .draw_series(std::iter::empty::<Rectangle<(f64, f64)>>())?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 14, y + 6)], col.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FAMILY, 14))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// The region figure of condition `c` as SVG text and PNG bytes.
///
/// # Errors
///
/// [`Error::Figure`] (`region-I`) when it cannot be drawn or encoded.
pub fn render(s: &Summary, c: &ConditionSummary) -> Result<(String, Vec<u8>)> {
    super::svg_and_png(SIZE, |a| region(s, c, a), |a| region(s, c, a)).map_err(|message| {
        Error::Figure {
            figure: format!("region-{}", c.index),
            message,
        }
    })
}
