//! The house style of every figure: the palette, text sizes, grid colours, tick labels, the
//! standard mesh, the styles of limit-cycle branches, linear boundaries and root loci, and padded
//! axis ranges. The paper's figures
//! ([`super::paper`]), the loop report's ([`super::loops`]) and the study's region figure draw with
//! these, so that all figures look alike.

use plotters::prelude::*;

use super::font::FAMILY;
use super::marks::{Mark, Shape, Stroke};

pub use super::Draw;

/// Line colours (colour-blind friendly, from the Okabe–Ito palette), in curve order.
pub const COLORS: [RGBColor; 6] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
];

pub(crate) const CAPTION: u32 = 26;
pub(crate) const AXIS_DESC: u32 = 21;
pub(crate) const TICKS: u32 = 17;
pub(crate) const LEGEND: u32 = 17;
pub(crate) const GRID: RGBColor = RGBColor(236, 236, 236);
pub(crate) const GRID_BOLD: RGBColor = RGBColor(200, 200, 200);
/// Width of data lines, pixels.
pub(crate) const LINE: u32 = 2;

/// Tick labels: the shortest form of the value rounded to 6 decimals (`100`, `0.5`, `-180`).
pub(crate) fn tick(v: &f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        "0".into()
    } else {
        format!("{r}")
    }
}

pub(crate) fn color(i: usize) -> RGBColor {
    COLORS[i % COLORS.len()]
}

pub(crate) fn font(size: u32) -> TextStyle<'static> {
    (FAMILY, size).into_font().color(&BLACK)
}

/// The grid, ticks and axis descriptions every cartesian figure uses.
pub(crate) fn standard_mesh<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    x_desc: impl Into<String>,
    y_desc: impl Into<String>,
) -> Draw
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .axis_desc_style(font(AXIS_DESC))
        .label_style(font(TICKS))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(GRID)
        .bold_line_style(GRID_BOLD)
        .draw()?;
    Ok(())
}

/// A panel's chart on `area` as the loop report's two-panel figures draw it (the limit cycles,
/// the rate limit, the Bode plot): `caption` in the panel's caption size, the house margins and
/// label areas, the axes `x` and `y`, and the standard mesh with `x_desc` and `y_desc`.
pub(crate) fn panel_chart<'a, DB, X>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    caption: &str,
    (x, y): (X, std::ops::Range<f64>),
    x_desc: impl Into<String>,
    y_desc: &str,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<X::CoordDescType, plotters::coord::types::RangedCoordf64>>,
    super::DrawError,
>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
    X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut chart = ChartBuilder::on(area)
        .caption(caption, font(CAPTION - 4))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(x, y)?;
    standard_mesh(&mut chart, x_desc, y_desc)?;
    Ok(chart)
}

/// The line style of a limit-cycle branch of colour `col`: solid when stable, dashed when not.
pub(crate) fn branch_stroke(col: RGBColor, stable: bool) -> Stroke {
    if stable {
        Stroke::solid(col, LINE)
    } else {
        Stroke::dashed(col, LINE, 8, 6)
    }
}

/// The marker of a linear stability boundary (or crossing) on the zero-amplitude axis.
pub(crate) fn linear_mark(col: RGBColor) -> Mark {
    Mark::filled(Shape::Triangle, 8, col)
}

/// The markers of a root locus: the roots at the largest gain (in the branch's colour `col`),
/// at zero gain, and the finite ends as the gain grows without bound.
pub(crate) fn locus_marks(col: RGBColor) -> [Mark; 3] {
    [
        Mark::filled(Shape::Circle, 6, col),
        Mark::open(Shape::Square, 6, BLACK, 2),
        Mark::open(Shape::Circle, 9, BLACK, 2),
    ]
}

/// The range `[lo, hi]` of `values`, widened by `pad` of its width on each side.
pub(crate) fn padded(values: impl Iterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    let w = if hi > lo { hi - lo } else { 1.0 };
    Some((lo - pad * w, hi + pad * w))
}

/// A colour from dark blue to orange for `t` in `[0, 1]` (lines of constant `sigma`).
pub(crate) fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(20.0, 230.0), lerp(60.0, 120.0), lerp(160.0, 20.0))
}
