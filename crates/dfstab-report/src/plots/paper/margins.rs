//! The margins figure: each design's gain margins (left, dB, up above 0 and down below) and delay
//! margins (right, s) by every kind, side by side. It draws the report's
//! [`dfstab::paper::margins::DesignMargins`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::num;
use crate::plots::layout::{plot_rect, Body, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{color, font, padded, AXIS_DESC, GRID, GRID_BOLD, TICKS};
use crate::plots::{DrawError, Drawn, Table};
use dfstab::paper::margins::DesignMargins;

/// The kinds in drawing order, with their marks and their offsets along x (so that the kinds of
/// one design sit side by side).
const KINDS: [(&str, &str, f64); 4] = [
    ("linear", "linear", -0.24),
    ("describing_function", "describing function", -0.08),
    ("time", "time domain", 0.08),
    ("exact", "exact", 0.24),
];

fn mark(k: usize) -> Mark {
    let shape = [
        Shape::Circle,
        Shape::Square,
        Shape::Triangle,
        Shape::Diamond,
    ][k];
    Mark::filled(shape, 6, color(k))
}

/// Data of the margins figure: one row per design and kind.
pub fn margins_data(d: &[DesignMargins]) -> Option<Table> {
    let opt = |x: Option<f64>| x.map(num).unwrap_or_default();
    let rows = d
        .iter()
        .flat_map(|m| {
            m.margins.summary().into_iter().map(move |k| {
                vec![
                    num(m.xi),
                    num(m.a0),
                    num(m.wn),
                    num(m.a1),
                    k.kind.to_string(),
                    opt(k.gain_up_db),
                    opt(k.gain_down_db),
                    opt(k.delay_s),
                ]
            })
        })
        .collect();
    Some(Table {
        header: vec![
            "xi",
            "a0",
            "wn_rad_s",
            "a1_s",
            "kind",
            "gain_up_db",
            "gain_down_db",
            "delay_s",
        ],
        rows,
    })
}

/// The points `(x, y)` of kind `k` in panel `p` (0: gain margins, both directions; 1: delay).
fn points(d: &[DesignMargins], k: usize, p: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for (i, m) in d.iter().enumerate() {
        let Some(s) = m
            .margins
            .summary()
            .into_iter()
            .find(|s| s.kind == KINDS[k].0)
        else {
            continue;
        };
        let x = i as f64 + KINDS[k].2;
        let ys = if p == 0 {
            vec![s.gain_up_db, s.gain_down_db]
        } else {
            vec![s.delay_s]
        };
        out.extend(ys.into_iter().flatten().map(|y| (x, y)));
    }
    out
}

fn body<DB: DrawingBackend>(
    d: &[DesignMargins],
    area: &DrawingArea<DB, Shift>,
    p: usize,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let ys: Vec<f64> = (0..KINDS.len())
        .flat_map(|k| points(d, k, p))
        .map(|(_, y)| y)
        .chain(std::iter::once(0.0))
        .collect();
    let (y0, y1) = padded(ys.into_iter(), 0.08).unwrap_or((-1.0, 1.0));
    let y1 = y0 + (y1 - y0) * head;
    let n = d.len().max(1);
    let mut chart = ChartBuilder::on(area)
        .caption(
            if p == 0 {
                "Gain margins (up > 0, down < 0)"
            } else {
                "Delay margins"
            },
            font(22),
        )
        .margin(15)
        .x_label_area_size(70)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..(n as f64 - 0.5), y0..y1)?;
    // The designs by their number in the margins table (`#1` is the worked example).
    let label = |x: &f64| {
        let i = x.round();
        if (x - i).abs() < 1e-9 && i >= 0.0 && (i as usize) < n {
            format!("#{}", i as usize + 1)
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_labels(n)
        .x_label_formatter(&label)
        .y_label_formatter(&|v: &f64| crate::plots::style::tick(v))
        .x_desc("design (numbered as in the margins table)")
        .y_desc(if p == 0 {
            "margin  [dB]"
        } else {
            "extra delay  [s]"
        })
        .axis_desc_style(font(AXIS_DESC))
        .label_style(font(TICKS))
        .light_line_style(GRID)
        .bold_line_style(GRID_BOLD)
        .disable_x_mesh()
        .draw()?;
    Stroke::solid(BLACK, 1).draw(&mut chart, vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)])?;
    for k in 0..KINDS.len() {
        chart.draw_series(points(d, k, p).into_iter().map(|xy| mark(k).at(xy)))?;
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The margins figure (module docs).
pub fn margins<DB: DrawingBackend>(d: &[DesignMargins], root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let mut legend = Legend::new();
    for (k, (_, name, _)) in KINDS.iter().enumerate() {
        legend.add(Key::Mark(mark(k)), *name);
    }
    const HEAD: [f64; 5] = [1.0, 1.3, 1.6, 2.0, 2.6];
    let fit = crate::plots::layout::fit(&left, &legend, HEAD.len(), |a, i| body(d, a, 0, HEAD[i]))?;
    let head = HEAD[fit.attempt];
    let none = Legend::new();
    let a = panel!(&left, &legend, 1, |a, _i| body(d, a, 0, head));
    let b = panel!(&right, &none, 1, |a, _i| body(d, a, 1, head));
    Ok(Layout { panels: vec![a, b] })
}
