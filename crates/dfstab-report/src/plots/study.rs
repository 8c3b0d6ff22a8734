//! The region figure of a study, one per flight condition (`dfstab study`): every gain set of the
//! grid as a cell coloured by the class of the share of its dispersed cases that are linearly
//! stable and free of limit cycles up to the study's amplitude (every one, more than half, half or
//! fewer, none), with that count. Drawn from a [`dfstab::study::Summary`]; computes
//! nothing.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use dfstab::study::run::ConditionSummary;
use dfstab::study::{GainAxis, Summary};

use super::font::FAMILY;
use super::layout::{pixel, plot_rect, Body, Layout};
use super::legend::{Key, Legend};
use super::style::font;
use super::{DrawError, Drawn};
use crate::error::{Error, Result};

/// Pixel size of a region figure.
pub const SIZE: (u32, u32) = (900, 620);

/// The classes of a cell by the share of its dispersed cases that are cycle-free, each with its
/// colour and its legend text, from best to worst.
pub const CLASSES: [(RGBColor, &str); 4] = [
    (RGBColor(46, 160, 67), "every sample cycle-free"),
    (RGBColor(236, 200, 60), "more than half"),
    (RGBColor(240, 140, 60), "half or fewer"),
    (RGBColor(207, 34, 46), "none"),
];

/// The class ([`CLASSES`] index) of a gain set with `cycle_free` of its `cases` cycle-free
/// (`in_region`: all of them).
pub fn class(cycle_free: u64, cases: u64, in_region: bool) -> usize {
    if in_region {
        0
    } else if cycle_free == 0 || cases == 0 {
        3
    } else if 2 * cycle_free > cases {
        1
    } else {
        2
    }
}

/// The head room above the grid of each attempt, in cells (the legend goes there).
const HEAD: [f64; 5] = [0.55, 0.75, 1.0, 1.3, 1.7];

/// The region figure without its legend, `head` cells of room above the grid.
fn region_body<DB: DrawingBackend>(
    s: &Summary,
    c: &ConditionSummary,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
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
        .build_cartesian_2d(-0.5f64..nx as f64 - 0.5, -0.5f64..ny as f64 - 0.5 + head)?;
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
    let cell = |g: usize| {
        let (i, j) = (g / nx.max(1), g % nx.max(1));
        [
            (j as f64 - 0.5, i as f64 - 0.5),
            (j as f64 + 0.5, i as f64 + 0.5),
        ]
    };
    chart.draw_series(c.gains.iter().enumerate().map(|(g, gs)| {
        let k = class(gs.cycle_free, gs.cases, gs.in_region);
        Rectangle::new(cell(g), CLASSES[k].0.filled())
    }))?;
    chart.draw_series(
        c.gains
            .iter()
            .enumerate()
            .map(|(g, _)| Rectangle::new(cell(g), WHITE.stroke_width(1))),
    )?;
    // The count of cycle-free cases in every cell wide enough for it.
    let (p0, p1) = (
        pixel(&chart, root, (0.0, 0.0)),
        pixel(&chart, root, (1.0, 1.0)),
    );
    let (cw, ch) = ((p1.0 - p0.0).abs(), (p0.1 - p1.1).abs());
    let style = font(13);
    for (g, gs) in c.gains.iter().enumerate() {
        let text = format!("{}/{}", gs.cycle_free, gs.cases);
        let (tw, th) = root.estimate_text_size(&text, &style)?;
        if (tw as i32) + 6 > cw || (th as i32) + 4 > ch {
            continue;
        }
        let k = class(gs.cycle_free, gs.cases, gs.in_region);
        let ink = if k == 1 { BLACK } else { WHITE };
        let (i, j) = (g / nx.max(1), g % nx.max(1));
        let p = pixel(&chart, root, (j as f64, i as f64));
        root.draw(&Text::new(
            text,
            p,
            style
                .clone()
                .color(&ink)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
    }
    Ok(Body::new(plot_rect(&chart, root)))
}

/// Draws the region of condition `c` of `s`: every gain set a cell coloured by its class
/// ([`CLASSES`]) with its count of cycle-free cases; the legend in a row above the grid.
pub fn region<DB: DrawingBackend>(
    s: &Summary,
    c: &ConditionSummary,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let mut legend = Legend::new().columns(&[4, 2]).text_size(14);
    for (col, text) in CLASSES {
        legend.add(Key::Patch(col), text);
    }
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        region_body(s, c, a, HEAD[i])
    })))
}

/// The region figure of condition `c` as SVG text and PNG bytes.
///
/// # Errors
///
/// [`Error::Figure`] (`region-I`) when it cannot be drawn or encoded.
pub fn render(s: &Summary, c: &ConditionSummary) -> Result<(String, Vec<u8>)> {
    super::svg_and_png(SIZE, |a| region(s, c, a), |a| region(s, c, a))
        .map(|(svg, png, _)| (svg, png))
        .map_err(|message| Error::Figure {
            figure: format!("region-{}", c.index),
            message,
        })
}

/// Where the parts of the region figure of condition `c` go (the figure drawn on a bitmap that is
/// thrown away), as [`render`] draws it.
///
/// # Errors
///
/// [`Error::Figure`] (`region-I`) when it cannot be drawn.
pub fn layout(s: &Summary, c: &ConditionSummary) -> Result<Layout> {
    super::bitmap(SIZE, |a| region(s, c, a))
        .map(|(_, l)| l)
        .map_err(|message| Error::Figure {
            figure: format!("region-{}", c.index),
            message,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure_checks::{study, thrice};

    #[test]
    fn every_cell_has_one_of_the_four_colours_of_the_legend() {
        // The map had a fourth colour (a shade of the share) its legend did not show.
        assert_eq!(class(5, 5, true), 0);
        assert_eq!(class(4, 5, false), 1);
        assert_eq!(class(2, 4, false), 2);
        assert_eq!(class(1, 5, false), 2);
        assert_eq!(class(0, 5, false), 3);
        let (_, s) = study();
        for c in &s.conditions {
            let t = thrice(SIZE, |a| region(s, c, a));
            let plot = t.layout.panels[0].plot.unwrap();
            let (nx, ny) = (s.a1_values.len(), s.axis_values.len());
            // Cell (i, j) spans a 1/nx of the width; the grid fills the plot but for the head
            // room above it. Sample each cell a quarter in from its lower left corner (clear of
            // its count's text).
            let cell_w = plot.width() as f64 / nx as f64;
            let bottom = plot.y1 as f64;
            let top_cell = t.layout.panels[0].legend.unwrap().y1 as f64;
            let cell_h = (bottom - top_cell) / (ny as f64 + 0.55);
            for (g, gs) in c.gains.iter().enumerate() {
                let (i, j) = (g / nx, g % nx);
                let x = plot.x0 as f64 + (j as f64 + 0.2) * cell_w;
                let y = bottom - (i as f64 + 0.2) * cell_h;
                let want = CLASSES[class(gs.cycle_free, gs.cases, gs.in_region)].0;
                assert_eq!(
                    t.px(&t.whole, (x as i32, y as i32)),
                    [want.0, want.1, want.2],
                    "cell {g} of {}",
                    c.name
                );
            }
        }
    }
}
