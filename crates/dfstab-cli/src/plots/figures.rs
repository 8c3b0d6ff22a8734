//! The drawing and data functions of every figure of the paper's report. Each
//! `fn name<DB>(result, area)` draws one figure on any plotters backend from the library result it
//! shows (an engine waveform, a figure-5 set, linear boundaries, gain-phase curves, a root locus, a
//! gain-phase overlay, boundary curves with their checkpoints, a region map, the checkpoints'
//! orbits); each `name_data` gives the figure's data as a [`Table`]. The registry in
//! [`super::registry`] adapts the whole [`crate::report::results::Results`] to them. Axis ranges,
//! labels and styling are chosen here; no analysis is run.

use dfstab::balance::{BoundaryCurves, CurvePoint, Fate, Stability, Verdict};
use dfstab::hybrid::ResponseKind;
use dfstab::verify::Agreement as SimVerdict;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::font::FAMILY;
use super::Table;
use crate::common::num;
use crate::report::results::{
    Checkpoint, EngineWaveform, Fig10Part, Fig11, Fig8Part, Fig9, GainPhaseCurve, Nichols,
};
use dfstab::describing::Figure5;
use dfstab::linear::RootLocus;

/// Result of a drawing function.
pub type Draw = anyhow::Result<()>;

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

/// The legend box every figure uses, at `pos`.
pub(crate) fn legend_box<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    pos: SeriesLabelPosition,
) -> Draw
where
    DB: DrawingBackend + 'a,
    DB::ErrorType: 'static,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font(font(LEGEND))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .position(pos)
        .draw()?;
    Ok(())
}

/// A legend key: a short line in `col`.
pub(crate) fn line_key(col: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(LINE))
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

// ---------------------------------------------------------------------------------------------
// Figure 4: engine waveforms

/// Data of figure 4, part `k`: `tau, delta`.
pub fn fig4_data(w: &EngineWaveform) -> Option<Table> {
    let mut header = vec!["tau", "delta_integrated"];
    if w.closed_form.is_some() {
        header.push("delta_closed_form");
    }
    let rows = w
        .integrated
        .iter()
        .enumerate()
        .map(|(i, (t, d))| {
            let mut row = vec![num(*t), num(*d)];
            if let Some(cf) = &w.closed_form {
                row.push(cf.get(i).map_or_else(String::new, |p| num(p.1)));
            }
            row
        })
        .collect();
    Some(Table { header, rows })
}

/// Figure 4, part `k`: `delta(tau)` over one period, with the forcing and the stops.
pub fn fig4<DB: DrawingBackend>(w: &EngineWaveform, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let stop = 1.0 / w.sigma;
    let ymax = 1.0f64.max(stop) * 1.25;
    let kind = match w.kind {
        ResponseKind::NonImpacting => "stops not reached",
        ResponseKind::Touching => "touches the stops",
        ResponseKind::Dwelling => "dwells on the stops",
    };
    let title = format!(
        "Engine response: ξ = {}, Ω = {}, σ = {} ({kind})",
        w.xi, w.omega_ratio, w.sigma
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, font(CAPTION))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0f64..1.0, -ymax..ymax)?;
    standard_mesh(&mut chart, "nondimensional time τ = ωt/2π", "δ = β/β₀")?;
    let red = RGBColor(200, 30, 30);
    chart
        .draw_series(DashedLineSeries::new(
            vec![(0.0, stop), (1.0, stop)],
            10,
            6,
            red.stroke_width(2),
        ))?
        .label("stops δ = ±1/σ")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], red.stroke_width(2)));
    chart.draw_series(DashedLineSeries::new(
        vec![(0.0, -stop), (1.0, -stop)],
        10,
        6,
        red.stroke_width(2),
    ))?;
    let n = 400;
    let forcing: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            (t, (2.0 * std::f64::consts::PI * t).sin())
        })
        .collect();
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(DashedLineSeries::new(forcing, 6, 5, grey.stroke_width(2)))?
        .label("forcing β_c/β₀ = sin 2πτ")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2)));
    let c = color(0);
    chart
        .draw_series(LineSeries::new(
            w.integrated.iter().copied(),
            c.stroke_width(LINE),
        ))?
        .label("δ(τ), event-driven integration")
        .legend(line_key(c));
    if let Some(cf) = &w.closed_form {
        let c2 = color(1);
        chart
            .draw_series(DashedLineSeries::new(
                cf.iter().copied(),
                8,
                5,
                c2.stroke_width(LINE),
            ))?
            .label(match w.max_difference {
                Some(d) => format!("δ(τ), closed form (eqs. 13-15); max |diff| = {d:.1e}"),
                None => "δ(τ), closed form (eqs. 13-15)".to_string(),
            })
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], c2.stroke_width(LINE))
            });
    }
    legend_box(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figure 5: inverse describing function

/// Data of figure 5, part `k`: every point of every line, and the other attracting branches.
pub fn fig5_data(f: &Figure5) -> Option<Table> {
    let mut rows = Vec::new();
    let lines = f
        .constant_sigma
        .iter()
        .map(|l| ("constant_sigma", l))
        .chain(f.constant_omega.iter().map(|l| ("constant_omega", l)));
    for (kind, line) in lines {
        let pts = line.points.iter().map(|p| ("default", p)).chain(
            line.other_attracting
                .iter()
                .map(|p| ("other_attracting", p)),
        );
        for (which, p) in pts {
            rows.push(vec![
                kind.to_string(),
                num(line.constant),
                which.to_string(),
                num(p.xi),
                num(p.omega_ratio),
                num(p.sigma),
                p.value.branch.to_string(),
                p.value.attracting.to_string(),
                num(p.inv_mag()),
                num(p.inv_phase_deg()),
                num(p.value.n_mag()),
                num(p.value.n_phase_deg()),
            ]);
        }
    }
    Some(Table {
        header: vec![
            "line",
            "constant",
            "point",
            "xi",
            "omega_ratio",
            "sigma",
            "branch",
            "attracting",
            "inv_mag",
            "inv_phase_deg",
            "n_mag",
            "n_phase_deg",
        ],
        rows,
    })
}

/// A colour from dark blue to orange for `t` in `[0, 1]` (lines of constant `sigma`).
pub(crate) fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
    RGBColor(lerp(20.0, 230.0), lerp(60.0, 120.0), lerp(160.0, 20.0))
}

/// Figure 5, part `k`: `1/|N|` (log axis) against `180 - psi_1`, lines of constant `sigma` (solid,
/// coloured, labelled at their low-`Omega` end) and of constant `Omega` (dashed grey, labelled at
/// their low-`sigma` end); other attracting branches as open circles.
pub fn fig5<DB: DrawingBackend>(f: &Figure5, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let all = || {
        f.constant_sigma
            .iter()
            .chain(f.constant_omega.iter())
            .flat_map(|l| l.points.iter().chain(l.other_attracting.iter()))
    };
    let (x0, x1) = padded(all().map(|p| p.inv_phase_deg()), 0.04).unwrap_or((180.0, 360.0));
    let (m0, m1) = all()
        .map(|p| p.inv_mag())
        .filter(|m| *m > 0.0 && m.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(m), b.max(m)));
    let (m0, m1) = if m0 < m1 {
        // Head room above the lines for the legend.
        (m0 / 1.3, m1 * 2.4)
    } else {
        (0.1, 10.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Inverse describing function: ξ = {}, β_l = {}°",
                f.xi, f.beta_limit_deg
            ),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, (m0..m1).log_scale())?;
    standard_mesh(
        &mut chart,
        "phase of 1/N: 180° − ψ₁  [deg]",
        "|1/N|  (log scale)",
    )?;
    let grey = RGBColor(130, 130, 130);
    for (i, line) in f.constant_omega.iter().enumerate() {
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (p.inv_phase_deg(), p.inv_mag()))
            .collect();
        let s = chart.draw_series(DashedLineSeries::new(
            pts.clone(),
            7,
            5,
            grey.stroke_width(1),
        ))?;
        if i == 0 {
            s.label("constant Ω (dashed, labelled at small σ)")
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(1))
                });
        }
        if let Some(&(x, y)) = pts.first() {
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y))
                    + Text::new(
                        format!("Ω={}", tick(&line.constant)),
                        (-5, 5),
                        font(13)
                            .color(&RGBColor(80, 80, 80))
                            .pos(Pos::new(HPos::Right, VPos::Top)),
                    ),
            ))?;
        }
    }
    let n = f.constant_sigma.len().max(2) - 1;
    for (i, line) in f.constant_sigma.iter().enumerate() {
        let c = ramp(i as f64 / n as f64);
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (p.inv_phase_deg(), p.inv_mag()))
            .collect();
        let s = chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(LINE)))?;
        if i == 0 {
            s.label("constant σ (solid, labelled at small Ω)")
                .legend(line_key(c));
        }
        if let Some(&(x, y)) = pts.first() {
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, y))
                    + Text::new(
                        format!("σ={}", tick(&line.constant)),
                        (2, -3),
                        font(13).color(&c).pos(Pos::new(HPos::Left, VPos::Bottom)),
                    ),
            ))?;
        }
    }
    let others: Vec<(f64, f64)> = f
        .constant_sigma
        .iter()
        .chain(f.constant_omega.iter())
        .flat_map(|l| l.other_attracting.iter())
        .map(|p| (p.inv_phase_deg(), p.inv_mag()))
        .collect();
    if !others.is_empty() {
        chart
            .draw_series(
                others
                    .iter()
                    .map(|&p| Circle::new(p, 4, BLACK.stroke_width(1))),
            )?
            .label("another attracting steady state (jump region)")
            .legend(|(x, y)| Circle::new((x + 12, y), 4, BLACK.stroke_width(1)));
    }
    legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figure 8: linear stability boundaries

/// Data of figure 8, part `k`: boundary points per `wn` and branch.
pub fn fig8_data(part: &Fig8Part) -> Option<Table> {
    let mut rows = Vec::new();
    for (bi, b) in part.branches.iter().enumerate() {
        for p in &b.points {
            rows.push(vec![
                num(part.xi),
                num(b.wn),
                bi.to_string(),
                num(p.w),
                num(p.mu),
                num(p.a0),
                num(p.a1),
            ]);
        }
    }
    Some(Table {
        header: vec![
            "xi", "wn_rad_s", "branch", "w_rad_s", "mu_1_s", "a0", "a1_s",
        ],
        rows,
    })
}

/// Figure 8, part `k`: boundaries in the `(mu, a0)` plane, one colour per `wn`.
pub fn fig8<DB: DrawingBackend>(part: &Fig8Part, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let a0_top = part
        .max_a0
        .iter()
        .filter_map(|m| m.a0)
        .fold(0.0f64, f64::max)
        .max(10.0);
    let y_max = (a0_top * 1.15 / 10.0).ceil() * 10.0;
    let x_max = part
        .branches
        .iter()
        .flat_map(|b| b.points.iter())
        .filter(|p| p.a0 <= y_max)
        .map(|p| p.mu)
        .fold(0.0f64, f64::max);
    let x_max = (x_max * 1.05).clamp(1.0, 20.0);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Linear stability boundaries, ξ = {}", part.xi),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0f64..x_max, 0.0f64..y_max)?;
    standard_mesh(&mut chart, "μ = a₀/a₁  [1/s]", "attitude gain a₀")?;
    let wns: Vec<f64> = part.max_a0.iter().map(|m| m.wn).collect();
    for (i, &wn) in wns.iter().enumerate() {
        let c = color(i);
        let label = match part.max_a0[i].a0 {
            Some(a0) => format!("ωₙ = {wn} rad/s (a₀ ≤ {a0:.1})"),
            None => format!("ωₙ = {wn} rad/s"),
        };
        let mut first = true;
        for b in part.branches.iter().filter(|b| (b.wn - wn).abs() < 1e-12) {
            let pts: Vec<(f64, f64)> = b
                .points
                .iter()
                .filter(|p| p.a0 <= y_max * 1.5 && p.mu <= x_max * 1.5)
                .map(|p| (p.mu, p.a0))
                .collect();
            let s = chart.draw_series(LineSeries::new(pts, c.stroke_width(LINE)))?;
            if first {
                s.label(label.clone()).legend(line_key(c));
                first = false;
            }
        }
    }
    if !part.paper_points.is_empty() {
        chart
            .draw_series(
                part.paper_points
                    .iter()
                    .map(|&(mu, a0)| Cross::new((mu, a0), 8, BLACK.stroke_width(2))),
            )?
            .label("paper (text of fig. 8(a))")
            .legend(|(x, y)| Cross::new((x + 12, y), 6, BLACK.stroke_width(2)));
    }
    legend_box(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figure 9 and the Nichols chart

fn gain_phase_rows(curves: &[crate::report::results::GainPhaseCurve]) -> Vec<Vec<String>> {
    curves
        .iter()
        .flat_map(|c| {
            c.points.iter().map(move |p| {
                vec![
                    num(c.a1),
                    num(p.w),
                    num(p.mag),
                    num(p.mag_db),
                    num(p.phase_deg),
                ]
            })
        })
        .collect()
}

/// Data of figure 9.
pub fn fig9_data(curves: &[GainPhaseCurve]) -> Option<Table> {
    Some(Table {
        header: vec!["a1_s", "w_rad_s", "mag", "mag_db", "phase_deg"],
        rows: gain_phase_rows(curves),
    })
}

/// Frequencies marked along gain-phase curves, rad/s.
const MARKED_W: [f64; 7] = [0.2, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0];

/// The points of `pts` nearest to each marked frequency inside the curve's range.
fn marked(pts: &[dfstab::linear::GainPhasePoint]) -> Vec<dfstab::linear::GainPhasePoint> {
    let (Some(first), Some(last)) = (pts.first(), pts.last()) else {
        return Vec::new();
    };
    MARKED_W
        .iter()
        .filter(|&&w| w >= first.w && w <= last.w)
        .filter_map(|&w| {
            pts.iter()
                .min_by(|a, b| {
                    (a.w.ln() - w.ln())
                        .abs()
                        .total_cmp(&(b.w.ln() - w.ln()).abs())
                })
                .map(|p| dfstab::linear::GainPhasePoint { w, ..*p })
        })
        .collect()
}

fn w_label(w: f64) -> String {
    format!("ω={w}")
}

/// One gain-phase curve (phase in degrees against `y` of each point) in `col`, with a legend entry,
/// dots at the marked frequencies and, if `labels` gives their offset and anchor, their values.
fn gain_phase_curve<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    points: &[dfstab::linear::GainPhasePoint],
    y: fn(&dfstab::linear::GainPhasePoint) -> f64,
    col: RGBColor,
    label: String,
    labels: Option<((i32, i32), Pos)>,
) -> Draw
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series(LineSeries::new(
            points.iter().map(|p| (p.phase_deg, y(p))),
            col.stroke_width(LINE),
        ))?
        .label(label)
        .legend(line_key(col));
    let marks = marked(points);
    chart.draw_series(
        marks
            .iter()
            .map(|p| Circle::new((p.phase_deg, y(p)), 5, col.filled())),
    )?;
    if let Some((offset, pos)) = labels {
        chart.draw_series(marks.iter().map(|p| {
            EmptyElement::at((p.phase_deg, y(p)))
                + Text::new(w_label(p.w), offset, font(15).pos(pos))
        }))?;
    }
    Ok(())
}

/// Figure 9: `|G|` (log axis) against phase in degrees, frequencies marked along the curves.
pub fn fig9<DB: DrawingBackend>(fig: &Fig9, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let curves = &fig.curves;
    let all = || curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = padded(all().map(|p| p.phase_deg), 0.03).unwrap_or((-180.0, 180.0));
    let (m0, m1) = all()
        .map(|p| p.mag)
        .filter(|m| *m > 0.0 && m.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(m), b.max(m)));
    let (m0, m1) = if m0 < m1 {
        (m0 / 1.5, m1 * 1.5)
    } else {
        (0.1, 10.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("Gain-phase plot of G(jω), a₀ = {}", fig.a0),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, (m0..m1).log_scale())?;
    standard_mesh(&mut chart, "phase of G  [deg]", "|G|  (log scale)")?;
    for (i, c) in curves.iter().enumerate() {
        let col = color(i);
        // Frequency labels on the first (lowest) curve only, below and left of the dot, away
        // from the other curves.
        let labels = (i == 0).then_some(((-7, 4), Pos::new(HPos::Right, VPos::Top)));
        gain_phase_curve(
            &mut chart,
            &c.points,
            |p| p.mag,
            col,
            format!("a₁ = {} s", c.a1),
            labels,
        )?;
    }
    marks_legend(&mut chart)?;
    legend_box(&mut chart, SeriesLabelPosition::LowerLeft)?;
    Ok(())
}

/// A legend entry explaining the frequency dots.
fn marks_legend<DB: DrawingBackend, X: Ranged<ValueType = f64>, Y: Ranged<ValueType = f64>>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label(format!(
            "dots: ω = {} rad/s",
            MARKED_W.map(|w| w.to_string()).join(", ")
        ))
        .legend(move |(x, y)| Circle::new((x + 12, y), 5, grey.filled()));
    Ok(())
}

/// Data of the Nichols chart.
pub fn nichols_data(n: &Nichols) -> Option<Table> {
    Some(Table {
        header: vec!["a1_s", "w_rad_s", "mag", "mag_db", "phase_deg"],
        rows: gain_phase_rows(&n.curves),
    })
}

/// Nichols chart: dB against phase, with the critical points.
pub fn nichols<DB: DrawingBackend>(n: &Nichols, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let all = || n.curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = padded(all().map(|p| p.phase_deg), 0.03).unwrap_or((-360.0, 0.0));
    let (y0, y1) = padded(all().map(|p| p.mag_db), 0.05).unwrap_or((-40.0, 40.0));
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Nichols chart of E(s)G(s): ξ = {}, ωₙ = {} rad/s, a₀ = {}",
                n.params.xi, n.params.wn, n.params.a0
            ),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    standard_mesh(&mut chart, "phase of E·G  [deg]", "gain of E·G  [dB]")?;
    chart.draw_series(LineSeries::new(
        vec![(x0, 0.0), (x1, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    let red = RGBColor(200, 30, 30);
    let k0 = ((x0 + 180.0) / 360.0).ceil() as i64;
    let k1 = ((x1 + 180.0) / 360.0).floor() as i64;
    let crit: Vec<f64> = (k0..=k1).map(|k| -180.0 + 360.0 * k as f64).collect();
    if !crit.is_empty() {
        chart
            .draw_series(
                crit.iter()
                    .map(|&x| Cross::new((x, 0.0), 10, red.stroke_width(LINE))),
            )?
            .label("critical point (0 dB, -180°)")
            .legend(move |(x, y)| Cross::new((x + 12, y), 6, red.stroke_width(LINE)));
    }
    for (i, c) in n.curves.iter().enumerate() {
        let col = color(i);
        let stable = n
            .margins
            .get(i)
            .map(|m| {
                if m.closed_loop_stable {
                    "stable"
                } else {
                    "unstable"
                }
            })
            .unwrap_or("");
        let labels = (i == 0).then_some(((7, -3), Pos::new(HPos::Left, VPos::Bottom)));
        gain_phase_curve(
            &mut chart,
            &c.points,
            |p| p.mag_db,
            col,
            format!("a₁ = {} s (closed loop {stable})", c.a1),
            labels,
        )?;
    }
    marks_legend(&mut chart)?;
    legend_box(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Root locus

/// Data of the root locus: `a1, branch, re, im`.
pub fn root_locus_data(rl: &RootLocus) -> Option<Table> {
    let mut rows = Vec::new();
    for (k, b) in rl.branches.iter().enumerate() {
        for (i, z) in b.iter().enumerate() {
            rows.push(vec![num(rl.a1[i]), k.to_string(), num(z.re), num(z.im)]);
        }
    }
    Some(Table {
        header: vec!["a1_s", "branch", "re_1_s", "im_1_s"],
        rows,
    })
}

/// Root locus in the complex plane.
pub fn root_locus<DB: DrawingBackend>(rl: &RootLocus, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let pts = || {
        rl.branches
            .iter()
            .flatten()
            .chain(rl.start.iter())
            .chain(rl.end.iter())
    };
    let (x0, x1) = padded(pts().map(|z| z.re), 0.08).unwrap_or((-5.0, 1.0));
    let (y0, y1) = padded(pts().map(|z| z.im), 0.08).unwrap_or((-5.0, 5.0));
    let ym = y0.abs().max(y1.abs());
    let x1 = x1.max(0.5);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Root locus: a₀ = {}, ωₙ = {} rad/s, ξ = {}, a₁ = 0 … {} s",
                rl.params.a0,
                rl.params.wn,
                rl.params.xi,
                rl.a1.last().copied().unwrap_or(0.0)
            ),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, -ym..ym)?;
    standard_mesh(&mut chart, "real part  [1/s]", "imaginary part  [rad/s]")?;
    chart.draw_series(LineSeries::new(
        vec![(0.0, -ym), (0.0, ym)],
        BLACK.stroke_width(2),
    ))?;
    for (k, b) in rl.branches.iter().enumerate() {
        let col = color(k);
        chart.draw_series(LineSeries::new(
            b.iter().map(|z| (z.re, z.im)),
            col.stroke_width(LINE),
        ))?;
    }
    let a1_max = rl.a1.last().copied().unwrap_or(0.0);
    chart
        .draw_series(rl.branches.iter().enumerate().filter_map(|(k, b)| {
            b.last()
                .map(|z| Circle::new((z.re, z.im), 6, color(k).filled()))
        }))?
        .label(format!("a₁ = {a1_max} s"))
        .legend(|(x, y)| Circle::new((x + 12, y), 6, BLACK.filled()));
    chart
        .draw_series(rl.start.iter().map(|z| {
            EmptyElement::at((z.re, z.im))
                + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(2))
        }))?
        .label("a₁ = 0")
        .legend(|(x, y)| Rectangle::new([(x + 6, y - 6), (x + 18, y + 6)], BLACK.stroke_width(2)));
    chart
        .draw_series(rl.end.iter().map(|z| {
            EmptyElement::at((z.re, z.im)) + Circle::new((0, 0), 9, BLACK.stroke_width(2))
        }))?
        .label("a₁ → ∞ (finite ends)")
        .legend(|(x, y)| Circle::new((x + 12, y), 7, BLACK.stroke_width(2)));
    legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figure 10: the gain-phase construction of the limit cycles

/// Data of figure 10, part `k`: `G(jw)` and the `1/N` lines (one `kind` per curve family), then
/// the limit cycles.
pub fn fig10_data(f: &Fig10Part) -> Option<Table> {
    let ov = &f.overlay;
    let mut rows = Vec::new();
    let mut push = |kind: &str, constant: String, p: &dfstab::balance::OverlayPoint| {
        rows.push(vec![
            kind.to_string(),
            constant,
            p.sigma.map_or_else(String::new, num),
            num(p.w),
            num(10f64.powf(p.mag_db / 20.0)),
            num(p.phase_deg),
            String::new(),
        ]);
    };
    for p in &ov.g {
        push("G", String::new(), p);
    }
    for l in &ov.constant_w {
        for p in &l.points {
            push("inv_N_constant_w", num(l.constant), p);
        }
    }
    for l in &ov.constant_sigma {
        for p in &l.points {
            push("inv_N_constant_sigma", num(l.constant), p);
        }
    }
    for c in &f.cycles {
        rows.push(vec![
            "limit_cycle".into(),
            c.branch.to_string(),
            num(c.sigma),
            num(c.w),
            num(c.mag),
            num(c.phase_deg),
            format!("{:?}", c.stability).to_lowercase(),
        ]);
    }
    Some(Table {
        header: vec![
            "kind",
            "constant_or_branch",
            "sigma",
            "w_rad_s",
            "mag",
            "phase_deg",
            "stability",
        ],
        rows,
    })
}

/// Frequencies marked along the `G` curve of figure 10, rad/s.
const FIG10_MARKED_W: [f64; 6] = [0.4, 0.6, 1.0, 1.5, 2.0, 3.0];

/// Figure 10, part `k`: `|G|` and `|1/N|` (log axis) against phase; lines of constant `w` (dashed
/// grey) and of constant `sigma` (solid, coloured); the limit cycles where `G` meets the `1/N` line
/// of the same `w` and `sigma` (filled: stable, open: unstable).
pub fn fig10<DB: DrawingBackend>(f: &Fig10Part, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let ov = &f.overlay;
    let mag = |p: &dfstab::balance::OverlayPoint| 10f64.powf(p.mag_db / 20.0);
    let (x0, x1) = padded(ov.g.iter().map(|p| p.phase_deg), 0.06).unwrap_or((-270.0, -90.0));
    let xc = 0.5 * (x0 + x1);
    // `1/N` phases (in [0, 360)) moved to the sheet of the G curve.
    let sheet = |ph: f64| ph + 360.0 * ((xc - ph) / 360.0).round();
    let (m0, m1) =
        ov.g.iter()
            .map(mag)
            .chain(f.cycles.iter().map(|c| c.mag))
            .filter(|m| *m > 0.0 && m.is_finite())
            .fold((f64::INFINITY, 0.0f64), |(a, b), m| (a.min(m), b.max(m)));
    let (m0, m1) = if m0 < m1 {
        (m0 / 1.4, m1 * 2.2)
    } else {
        (0.1, 10.0)
    };
    let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= m0 && y <= m1;
    // Runs of consecutive points inside the plot (lines are cut at the frame, not drawn across it).
    let runs = |pts: Vec<(f64, f64)>| -> Vec<Vec<(f64, f64)>> {
        let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for p in pts {
            if inside(p) {
                out.last_mut().expect("non-empty").push(p);
            } else if !out.last().expect("non-empty").is_empty() {
                out.push(Vec::new());
            }
        }
        out.retain(|r| r.len() > 1);
        out
    };
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Limit cycles: a₀ = {}, a₁ = {} s, ωₙ = {} rad/s, ξ = {}, β_l = {}°",
                f.a0, f.a1, f.wn, f.xi, f.beta_limit_deg
            ),
            font(CAPTION - 2),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, (m0..m1).log_scale())?;
    standard_mesh(
        &mut chart,
        "phase of G, and of 1/N: 180° − ψ₁ − 360°  [deg]",
        "|G| and |1/N|  (log scale)",
    )?;
    let grey = RGBColor(120, 120, 120);
    for (i, line) in ov.constant_w.iter().enumerate() {
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (sheet(p.phase_deg), mag(p)))
            .collect();
        for (j, run) in runs(pts).into_iter().enumerate() {
            let s = chart.draw_series(DashedLineSeries::new(
                run.clone(),
                7,
                5,
                grey.stroke_width(1),
            ))?;
            if i == 0 && j == 0 {
                s.label("1/N at constant ω (dashed, rad/s)")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(1))
                    });
            }
            if j == 0 {
                let &(x, y) = run.first().expect("run has points");
                chart.draw_series(std::iter::once(
                    EmptyElement::at((x, y))
                        + Text::new(
                            format!("ω={}", tick(&line.constant)),
                            (-4, 4),
                            font(13)
                                .color(&RGBColor(80, 80, 80))
                                .pos(Pos::new(HPos::Right, VPos::Top)),
                        ),
                ))?;
            }
        }
    }
    let n = ov.constant_sigma.len().max(2) - 1;
    for (i, line) in ov.constant_sigma.iter().enumerate() {
        let c = ramp(i as f64 / n as f64);
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (sheet(p.phase_deg), mag(p)))
            .collect();
        for (j, run) in runs(pts).into_iter().enumerate() {
            let s = chart.draw_series(LineSeries::new(run.clone(), c.stroke_width(1)))?;
            if i == 0 && j == 0 {
                s.label("1/N at constant σ (solid, coloured)")
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], c.stroke_width(2))
                    });
            }
            if j == 0 {
                let &(x, y) = run.first().expect("run has points");
                chart.draw_series(std::iter::once(
                    EmptyElement::at((x, y))
                        + Text::new(
                            format!("σ={}", tick(&line.constant)),
                            (3, -2),
                            font(13).color(&c).pos(Pos::new(HPos::Left, VPos::Bottom)),
                        ),
                ))?;
            }
        }
    }
    // G(jw), with frequency dots.
    chart
        .draw_series(LineSeries::new(
            ov.g.iter().map(|p| (p.phase_deg, mag(p))),
            BLACK.stroke_width(3),
        ))?
        .label(format!("G(jω), a₁ = {} s; dots: ω in rad/s", f.a1))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
    let near_cycle = |w: f64| f.cycles.iter().any(|c| (c.w / w).ln().abs() < 0.08);
    let marks: Vec<(f64, f64, f64)> = FIG10_MARKED_W
        .iter()
        .filter(|&&w| !near_cycle(w))
        .filter_map(|&w| {
            ov.g.iter()
                .min_by(|a, b| (a.w / w).ln().abs().total_cmp(&(b.w / w).ln().abs()))
                .filter(|p| (p.w / w).ln().abs() < 0.05)
                .map(|p| (w, p.phase_deg, mag(p)))
        })
        .collect();
    chart.draw_series(marks.iter().map(|&(w, x, y)| {
        EmptyElement::at((x, y))
            + Circle::new((0, 0), 4, BLACK.filled())
            + Text::new(
                format!("{w}"),
                (6, 6),
                font(14).pos(Pos::new(HPos::Left, VPos::Top)),
            )
    }))?;
    // The limit cycles.
    let red = RGBColor(200, 20, 20);
    for (i, c) in f.cycles.iter().enumerate() {
        let stable = c.stability == dfstab::balance::Stability::Stable;
        let label = format!(
            "{}: σ = {}, ω = {} rad/s ({})",
            if stable { "stable" } else { "unstable" },
            crate::common::sig(c.sigma, 3),
            crate::common::sig(c.w, 3),
            c.branch
        );
        let style = if stable {
            red.filled()
        } else {
            red.stroke_width(3)
        };
        chart.draw_series(std::iter::once(Circle::new((c.phase_deg, c.mag), 9, style)))?;
        // Label on a white box, above-left of the point; a second cycle's label goes below-right.
        let style = font(16).color(&red);
        let (tw, th) = root.estimate_text_size(&label, &style)?;
        let (tw, th) = (tw as i32, th as i32);
        let (dx, dy) = if i % 2 == 0 {
            (-14 - tw, -12 - th)
        } else {
            (14, 12)
        };
        let (px, py) = chart.backend_coord(&(c.phase_deg, c.mag));
        root.draw(&Rectangle::new(
            [
                (px + dx - 3, py + dy - 2),
                (px + dx + tw + 3, py + dy + th + 2),
            ],
            WHITE.filled(),
        ))?;
        root.draw(&Text::new(
            label,
            (px + dx, py + dy),
            style.pos(Pos::new(HPos::Left, VPos::Top)),
        ))?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("limit cycle: filled stable, open unstable")
        .legend(move |(x, y)| Circle::new((x + 12, y), 6, red.filled()));
    legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figures 12 and 13: nonlinear stability boundaries

/// One part of figure 12 or 13: the boundary curves of one `(xi, a0)` (every `wn`, in `wn` order,
/// from [`dfstab::balance::boundaries`]) with the simulation checkpoints of that `(xi, a0)`
/// ([`dfstab::verify::verify_branches`]).
pub struct BoundaryPart<'a> {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Largest rate gain traced, s (the x range).
    pub a1_max: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// The curves, one per `wn`.
    pub curves: Vec<&'a BoundaryCurves>,
    /// The checkpoints of this `(xi, a0)`.
    pub checkpoints: Vec<&'a Checkpoint>,
}

/// Whether a checkpoint's verdict confirms its stable prediction (filled circle).
pub fn checkpoint_confirmed(c: &Checkpoint) -> bool {
    matches!(
        c.row.row.verdict,
        SimVerdict::Confirmed | SimVerdict::ConfirmedNotPeriodic
    )
}

/// The simulation checkpoints of figure 12/13 (`k`), part `j` that checked a stable prediction
/// and measured an amplitude: `(checkpoint, simulated sigma, simulated w)`.
fn boundary_checkpoints<'a>(p: &BoundaryPart<'a>) -> Vec<(&'a Checkpoint, f64, Option<f64>)> {
    p.checkpoints
        .iter()
        .copied()
        .filter(|c| c.row.row.predicted_stable)
        .filter_map(|c| {
            let sim = c.row.row.simulated.as_ref()?;
            Some((c, sim.sigma()?, sim.w))
        })
        .collect()
}

/// The simulation checkpoints of figure 12/13 (`k`), part `j` that checked an unstable prediction
/// and found the saddle cycle at the threshold: `(checkpoint, saddle sigma, saddle w)`.
fn boundary_saddles<'a>(p: &BoundaryPart<'a>) -> Vec<(&'a Checkpoint, f64, f64)> {
    p.checkpoints
        .iter()
        .copied()
        .filter(|c| !c.row.row.predicted_stable)
        .filter_map(|c| {
            let o = c.row.row.orbit.as_ref()?;
            Some((c, o.sigma()?, o.w))
        })
        .collect()
}

/// The colour of the curve of natural frequency `wn` among `curves` (black if none).
fn wn_color(curves: &[&BoundaryCurves], wn: f64) -> RGBColor {
    curves
        .iter()
        .position(|c| (c.wn - wn).abs() < 1e-12)
        .map_or(BLACK, color)
}

/// Data of figure 12/13 (`k`), part `j`: every traced point, then the linear crossings, then the
/// simulation checkpoints of stable predictions (`branch` = `checkpoint`, simulated `sigma` and
/// `w`, the verdict in `stability`), then the saddle cycles measured at the thresholds of unstable
/// ones (`branch` = `saddle`, the exact orbit's `sigma` and `w`).
pub fn boundary_data(part: &BoundaryPart<'_>) -> Option<Table> {
    let curves = &part.curves;
    let mut rows = Vec::new();
    for c in curves.iter() {
        for (b, br) in c.branches.iter().enumerate() {
            for p in &br.points {
                rows.push(vec![
                    num(c.xi),
                    num(c.a0),
                    num(c.wn),
                    b.to_string(),
                    num(p.a1),
                    num(p.sigma),
                    num(p.w),
                    format!("{:?}", p.stability).to_lowercase(),
                    p.branch.to_string(),
                ]);
            }
        }
        for &a1 in &c.linear_a1 {
            rows.push(vec![
                num(c.xi),
                num(c.a0),
                num(c.wn),
                "linear".into(),
                num(a1),
                "0".into(),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    for (c, sigma, w) in boundary_checkpoints(part) {
        rows.push(vec![
            num(c.xi),
            num(c.a0),
            num(c.wn),
            "checkpoint".into(),
            num(c.row.row.gain),
            num(sigma),
            w.map_or_else(String::new, num),
            crate::common::enum_name(c.row.row.verdict),
            c.row.row.branch.map(|b| b.to_string()).unwrap_or_default(),
        ]);
    }
    for (c, sigma, w) in boundary_saddles(part) {
        rows.push(vec![
            num(c.xi),
            num(c.a0),
            num(c.wn),
            "saddle".into(),
            num(c.row.row.gain),
            num(sigma),
            num(w),
            "unstable".into(),
            c.row.row.branch.map(|b| b.to_string()).unwrap_or_default(),
        ]);
    }
    Some(Table {
        header: vec![
            "xi",
            "a0",
            "wn_rad_s",
            "branch",
            "a1_s",
            "sigma",
            "w_rad_s",
            "stability",
            "df_branch",
        ],
        rows,
    })
}

/// Runs of one stability along a branch; the point where it changes belongs to both runs.
fn stability_runs(pts: &[CurvePoint]) -> Vec<(bool, Vec<(f64, f64)>)> {
    runs(pts.iter().map(|p| {
        let stable = match p.stability {
            Stability::Stable => Some(true),
            Stability::Unstable => Some(false),
            Stability::Indeterminate => None,
        };
        ((p.a1, p.sigma), stable)
    }))
}

/// Runs of one stability along a polyline of `(point, stable)`; a point of unknown stability
/// (`None`) continues the run it is in; the point where it changes belongs to both runs.
pub(crate) fn runs(
    pts: impl IntoIterator<Item = ((f64, f64), Option<bool>)>,
) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for (xy, st) in pts {
        let stable = st.unwrap_or_else(|| out.last().is_none_or(|r| r.0));
        match out.last_mut() {
            Some(run) if run.0 == stable => run.1.push(xy),
            Some(run) => {
                let last = *run.1.last().expect("runs are non-empty");
                out.push((stable, vec![last, xy]));
            }
            None => out.push((stable, vec![xy])),
        }
    }
    out
}

/// The axes of figures 12-13 and of their exact counterparts: `sigma` in `[-0.04 y1, y1]`
/// against `a1` in `[0, x1]`, with the `sigma = 0` line.
pub(crate) fn sigma_a1_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    caption: String,
    x1: f64,
    y1: f64,
) -> anyhow::Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>>
where
    DB::ErrorType: 'static,
{
    let mut chart = ChartBuilder::on(root)
        .caption(caption, font(CAPTION))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..x1, -0.04 * y1..y1)?;
    standard_mesh(
        &mut chart,
        "rate gain a₁  [s]",
        "amplitude ratio σ = β₀/β_l",
    )?;
    chart.draw_series(LineSeries::new(
        [(0.0, 0.0), (x1, 0.0)],
        BLACK.stroke_width(1),
    ))?;
    Ok(chart)
}

/// Figure 12/13 (`k`), part `j`: limit-cycle amplitude ratio `sigma` against `a1` for every `wn`
/// (stable solid, unstable dashed), frequencies labelled along the branches, the linear boundary
/// marked on `sigma = 0`.
pub fn boundary<DB: DrawingBackend>(part: &BoundaryPart<'_>, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let (a0, curves) = (part.a0, &part.curves);
    let xi = part.xi;
    let x1 = part.a1_max;
    let s_max = curves
        .iter()
        .flat_map(|c| c.branches.iter().flat_map(|b| b.points.iter()))
        .map(|p| p.sigma)
        .fold(0.0f64, f64::max);
    let y1 = (s_max * 1.35).clamp(1.0, 5.4);
    // The legend goes in the upper corner with fewer curve points under it.
    let under = |left: bool| {
        curves
            .iter()
            .flat_map(|c| c.branches.iter().flat_map(|b| b.points.iter()))
            .filter(|p| p.sigma > 0.68 * y1 && (p.a1 < 0.34 * x1) == left)
            .filter(|p| left || p.a1 > 0.66 * x1)
            .count()
    };
    let corner = if under(true) < under(false) {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    };
    let mut chart = sigma_a1_chart(
        root,
        format!(
            "Limit-cycle amplitude: ξ = {xi}, a₀ = {a0}, β_l = {}°",
            part.beta_limit_deg
        ),
        x1,
        y1,
    )?;
    let mut labels: Vec<(i32, i32)> = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let col = color(i);
        let mut first = true;
        for br in &c.branches {
            for (stable, run) in stability_runs(&br.points) {
                if run.len() < 2 {
                    continue;
                }
                let s = if stable {
                    chart.draw_series(LineSeries::new(run, col.stroke_width(LINE)))?
                } else {
                    chart.draw_series(DashedLineSeries::new(run, 8, 6, col.stroke_width(LINE)))?
                };
                if first {
                    s.label(format!("ωₙ = {} rad/s", c.wn))
                        .legend(line_key(col));
                    first = false;
                }
            }
            // Frequency labels at a third and two thirds of the branch length (in plot units),
            // skipped where another label is already near.
            let pts = &br.points;
            let d = |a: &CurvePoint, b: &CurvePoint| {
                ((b.a1 - a.a1) / x1).hypot((b.sigma - a.sigma) / y1)
            };
            let total: f64 = pts.windows(2).map(|w| d(&w[0], &w[1])).sum();
            let fractions: &[f64] = if total > 0.6 {
                &[1.0 / 3.0, 2.0 / 3.0]
            } else if total > 0.08 {
                &[0.5]
            } else {
                &[]
            };
            let mut acc = 0.0;
            let mut next = fractions.iter().peekable();
            for w in pts.windows(2) {
                acc += d(&w[0], &w[1]);
                let Some(&&f) = next.peek() else { break };
                if acc >= f * total {
                    next.next();
                    let p = &w[1];
                    if p.sigma > y1 || p.a1 > x1 {
                        continue;
                    }
                    let px = chart.backend_coord(&(p.a1, p.sigma));
                    if labels
                        .iter()
                        .any(|q| (q.0 - px.0).abs() < 60 && (q.1 - px.1).abs() < 18)
                    {
                        continue;
                    }
                    labels.push(px);
                    chart.draw_series(std::iter::once(
                        EmptyElement::at((p.a1, p.sigma))
                            + Circle::new((0, 0), 3, col.filled())
                            + Text::new(
                                format!("ω={}", crate::common::sig(p.w, 2)),
                                (5, -3),
                                font(14).color(&col).pos(Pos::new(HPos::Left, VPos::Bottom)),
                            ),
                    ))?;
                }
            }
        }
        chart.draw_series(
            c.linear_a1
                .iter()
                .map(|&a1| TriangleMarker::new((a1, 0.0), 8, col.filled())),
        )?;
    }
    // Simulation checkpoints of stable predictions at (a1, simulated sigma), coloured by wn.
    let cps = boundary_checkpoints(part);
    for (cp, sigma, _) in &cps {
        let a1 = cp.row.row.gain;
        if a1 > x1 || *sigma > y1 {
            continue;
        }
        let col = wn_color(curves, cp.wn);
        let style = if checkpoint_confirmed(cp) {
            col.filled()
        } else {
            col.stroke_width(2)
        };
        chart.draw_series(std::iter::once(
            EmptyElement::at((a1, *sigma))
                + Circle::new((0, 0), 7, BLACK.stroke_width(1))
                + Circle::new((0, 0), 6, style),
        ))?;
    }
    // Saddle cycles found at the thresholds of unstable predictions, at (a1, saddle sigma).
    let saddles = boundary_saddles(part);
    for (cp, sigma, _) in &saddles {
        let a1 = cp.row.row.gain;
        if a1 > x1 || *sigma > y1 {
            continue;
        }
        let col = wn_color(curves, cp.wn);
        chart.draw_series(std::iter::once(
            EmptyElement::at((a1, *sigma))
                + Cross::new((0, 0), 7, BLACK.stroke_width(4))
                + Cross::new((0, 0), 6, col.stroke_width(2)),
        ))?;
    }
    let grey = RGBColor(90, 90, 90);
    if !saddles.is_empty() {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label("simulation: saddle cycle at the threshold")
            .legend(move |(x, y)| {
                EmptyElement::at((x + 12, y))
                    + Cross::new((0, 0), 7, BLACK.stroke_width(4))
                    + Cross::new((0, 0), 6, grey.stroke_width(2))
            });
    }
    if !cps.is_empty() {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label("simulation: confirmed")
            .legend(move |(x, y)| {
                EmptyElement::at((x + 12, y))
                    + Circle::new((0, 0), 7, BLACK.stroke_width(1))
                    + Circle::new((0, 0), 6, grey.filled())
            });
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label("simulation: not confirmed")
            .legend(move |(x, y)| {
                EmptyElement::at((x + 12, y))
                    + Circle::new((0, 0), 7, BLACK.stroke_width(1))
                    + Circle::new((0, 0), 6, grey.stroke_width(2))
            });
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("solid: stable limit cycle")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2)));
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("dashed: unstable limit cycle")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (8, 0)], grey.stroke_width(2))
                + PathElement::new(vec![(14, 0), (24, 0)], grey.stroke_width(2))
        });
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("linear boundary (σ → 0)")
        .legend(move |(x, y)| TriangleMarker::new((x + 12, y), 7, grey.filled()));
    legend_box(&mut chart, corner)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Figure 11: the four regions

fn fate_name(f: &Fate) -> &'static str {
    match f {
        Fate::Decays => "decays",
        Fate::LimitCycle { .. } => "limit_cycle",
        Fate::Diverges => "diverges",
    }
}

fn verdict_name(v: &Verdict) -> &'static str {
    match v {
        Verdict::Stable => "stable",
        Verdict::StableBelow { .. } => "stable_below",
        Verdict::StableLimitCycle { .. } => "stable_limit_cycle",
        Verdict::Divergent => "divergent",
    }
}

/// Data of figure 11: the fate of every `(a1, sigma)` of the grid and the verdict of its `a1`.
pub fn fig11_data(f: &Fig11) -> Option<Table> {
    let m = &f.map;
    let mut rows = Vec::new();
    for (i, &a1) in m.a1s.iter().enumerate() {
        for (j, &s) in m.sigmas.iter().enumerate() {
            let fate = &m.fates[i][j];
            rows.push(vec![
                num(a1),
                num(s),
                fate_name(fate).into(),
                match fate {
                    Fate::LimitCycle { sigma } => num(*sigma),
                    _ => String::new(),
                },
                verdict_name(&m.verdicts[i]).into(),
            ]);
        }
    }
    Some(Table {
        header: vec!["a1_s", "sigma", "fate", "limit_cycle_sigma", "verdict"],
        rows,
    })
}

const DECAYS: RGBColor = RGBColor(198, 234, 198);
const SETTLES: RGBColor = RGBColor(192, 218, 245);
const DIVERGES: RGBColor = RGBColor(248, 204, 198);

/// Figure 11: where a disturbance of amplitude ratio `sigma` goes, for each `a1` (filled cells),
/// with the limit-cycle curves of figure 12 for the same `(xi, a0, wn)` (stable solid, unstable
/// dashed) and the linear boundary; each band of `a1` named by its verdict.
pub fn fig11<DB: DrawingBackend>(
    f: &Fig11,
    curves: Option<&BoundaryCurves>,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let m = &f.map;
    let (Some(&a_first), Some(&a_last), Some(&s_first), Some(&s_last)) = (
        m.a1s.first(),
        m.a1s.last(),
        m.sigmas.first(),
        m.sigmas.last(),
    ) else {
        return Ok(());
    };
    let da = (a_last - a_first) / (m.a1s.len().max(2) - 1) as f64;
    let ds = (s_last - s_first) / (m.sigmas.len().max(2) - 1) as f64;
    let (x0, x1) = ((a_first - da / 2.0).max(0.0), a_last + da / 2.0);
    let (y0, y1) = ((s_first - ds / 2.0).max(0.0), s_last + ds / 2.0);
    let y_top = y1 * 1.12; // room for the band names
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Regions: ξ = {}, ωₙ = {} rad/s, a₀ = {}, β_l = {}°",
                f.xi, f.wn, m.a0, f.beta_limit_deg
            ),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..x1, 0.0..y_top)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("rate gain a₁  [s]")
        .y_desc("disturbance amplitude σ = β₀/β_l")
        .axis_desc_style(font(AXIS_DESC))
        .label_style(font(TICKS))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .draw()?;
    // Cells, merged along sigma where the fate's kind repeats.
    let col = |f: &Fate| match f {
        Fate::Decays => DECAYS,
        Fate::LimitCycle { .. } => SETTLES,
        Fate::Diverges => DIVERGES,
    };
    let mut rects = Vec::new();
    for (i, &a1) in m.a1s.iter().enumerate() {
        let xa = (a1 - da / 2.0).max(x0);
        let xb = a1 + da / 2.0;
        let mut j0 = 0;
        for j in 1..=m.sigmas.len() {
            if j == m.sigmas.len() || fate_name(&m.fates[i][j]) != fate_name(&m.fates[i][j0]) {
                let ya = (m.sigmas[j0] - ds / 2.0).max(y0.min(0.0));
                let yb = m.sigmas[j - 1] + ds / 2.0;
                rects.push(Rectangle::new(
                    [(xa, ya), (xb, yb)],
                    col(&m.fates[i][j0]).filled(),
                ));
                j0 = j;
            }
        }
    }
    chart.draw_series(rects)?;
    // Light grid over the cells.
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .light_line_style(TRANSPARENT)
        .bold_line_style(RGBColor(150, 150, 150).mix(0.35))
        .draw()?;
    for (c, label) in [
        (DECAYS, "decays to equilibrium"),
        (SETTLES, "settles on the stable limit cycle"),
        (DIVERGES, "diverges"),
    ] {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label(label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 7), (x + 24, y + 7)], c.filled()));
    }
    // The limit-cycle curves of the same case.
    if let Some(c) = curves {
        let mut first = [true, true];
        for br in &c.branches {
            for (stable, run) in stability_runs(&br.points) {
                let run: Vec<(f64, f64)> = run.into_iter().filter(|p| p.1 <= y1).collect();
                if run.len() < 2 {
                    continue;
                }
                let s = if stable {
                    chart.draw_series(LineSeries::new(run, BLACK.stroke_width(LINE)))?
                } else {
                    chart.draw_series(DashedLineSeries::new(run, 8, 6, BLACK.stroke_width(LINE)))?
                };
                let k = usize::from(!stable);
                if first[k] {
                    first[k] = false;
                    s.label(if stable {
                        "stable limit cycle (fig. 12)"
                    } else {
                        "unstable limit cycle (fig. 12)"
                    })
                    .legend(move |(x, y)| {
                        if stable {
                            PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(LINE))
                        } else {
                            PathElement::new(vec![(x, y), (x + 10, y)], BLACK.stroke_width(LINE))
                        }
                    });
                }
            }
        }
        chart
            .draw_series(
                c.linear_a1
                    .iter()
                    .map(|&a1| TriangleMarker::new((a1, 0.0), 9, BLACK.filled())),
            )?
            .label("linear stability boundary")
            .legend(|(x, y)| TriangleMarker::new((x + 12, y), 7, BLACK.filled()));
    }
    // Band names: runs of one verdict kind along a1.
    let mut i0 = 0;
    for i in 1..=m.a1s.len() {
        if i < m.a1s.len() && verdict_name(&m.verdicts[i]) == verdict_name(&m.verdicts[i0]) {
            continue;
        }
        let xa = (m.a1s[i0] - da / 2.0).max(0.0);
        let xb = m.a1s[i - 1] + da / 2.0;
        let text = match m.verdicts[i0] {
            Verdict::Stable => "stable",
            Verdict::StableBelow { .. } => "stable below the unstable cycle",
            Verdict::StableLimitCycle { .. } => "stable limit cycle",
            Verdict::Divergent => "divergent",
        };
        let style = font(15);
        let (tw, _) = root.estimate_text_size(text, &style)?;
        let (pa, pb) = (
            chart.backend_coord(&(xa, y1)),
            chart.backend_coord(&(xb, y1)),
        );
        if (pb.0 - pa.0) as u32 > tw + 6 {
            chart.draw_series(std::iter::once(Text::new(
                text,
                (0.5 * (xa + xb), 0.5 * (y1 + y_top)),
                style.pos(Pos::new(HPos::Center, VPos::Center)),
            )))?;
        }
        chart.draw_series(LineSeries::new(
            [(xb, y1), (xb, y_top)],
            BLACK.stroke_width(1),
        ))?;
        i0 = i;
    }
    chart.draw_series(LineSeries::new(
        [(0.0, y1), (x1, y1)],
        BLACK.stroke_width(1),
    ))?;
    let legend_at = (
        chart.backend_coord(&(0.55 * x1, 0.0)).0 - root.get_base_pixel().0,
        chart.backend_coord(&(0.0, 0.96 * y1)).1 - root.get_base_pixel().1,
    );
    legend_box(
        &mut chart,
        SeriesLabelPosition::Coordinate(legend_at.0, legend_at.1),
    )?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// How far the describing function is off: predicted against exact orbits

/// The checkpoints with an exact orbit: `(checkpoint, orbit)`.
fn orbit_checkpoints(cps: &[Checkpoint]) -> Vec<(&Checkpoint, &dfstab::time::orbit::LoopOrbit)> {
    cps.iter()
        .filter_map(|c| Some((c, c.row.row.orbit.as_ref()?)))
        .collect()
}

/// The three kinds of point of the DF-error figure: stable prediction and stable orbit, stable
/// prediction and unstable orbit, unstable prediction and its saddle.
fn orbit_kind(c: &Checkpoint, o: &dfstab::time::orbit::LoopOrbit) -> &'static str {
    use dfstab::time::orbit::OrbitStability;
    match (c.row.row.predicted_stable, o.stability) {
        (true, OrbitStability::Stable) => "stable_confirmed",
        (true, OrbitStability::Unstable) => "stable_predicted_orbit_unstable",
        (false, _) => "saddle",
    }
}

/// Data of the DF-error figure: one row per checkpoint with an exact orbit.
pub fn df_error_data(cps: &[Checkpoint]) -> Option<Table> {
    let rows = orbit_checkpoints(cps)
        .into_iter()
        .map(|(c, o)| {
            let v = &c.row.row;
            vec![
                num(c.xi),
                num(c.a0),
                num(c.wn),
                num(v.gain),
                if v.predicted_stable {
                    "stable"
                } else {
                    "unstable"
                }
                .into(),
                num(v.predicted_ratio()),
                num(v.predicted_w),
                num(o.sigma().unwrap_or(f64::NAN)),
                num(o.w),
                crate::common::enum_name(o.stability),
                num(o.spectral_radius),
                orbit_kind(c, o).into(),
            ]
        })
        .collect();
    Some(Table {
        header: vec![
            "xi",
            "a0",
            "wn_rad_s",
            "a1_s",
            "predicted",
            "sigma_pred",
            "w_pred_rad_s",
            "sigma_orbit",
            "w_orbit_rad_s",
            "orbit_stability",
            "spectral_radius",
            "kind",
        ],
        rows,
    })
}

/// `log10` of the values 1, 2, 5 x 10^k in `[lo, hi]` (tick positions of a log axis drawn in log10).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = lo.log10().floor() as i32;
    while 10f64.powi(k) <= hi {
        for m in [1.0, 2.0, 5.0] {
            let v = m * 10f64.powi(k);
            if v >= lo && v <= hi {
                out.push(v.log10());
            }
        }
        k += 1;
    }
    out
}

/// The DF-error figure: exact-orbit `sigma` (left) and `w` (right) against the harmonic-balance
/// prediction, on log axes, with the diagonal.
pub fn df_error<DB: DrawingBackend>(cps: &[Checkpoint], root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let pts = orbit_checkpoints(cps);
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let green = RGBColor(30, 140, 60);
    let red = RGBColor(200, 40, 30);
    let blue = RGBColor(40, 90, 180);
    let panels = [
        (&left, "σ predicted", "σ of the exact orbit"),
        (
            &right,
            "ω predicted  [rad/s]",
            "ω of the exact orbit  [rad/s]",
        ),
    ];
    for (k, (area, xd, yd)) in panels.iter().enumerate() {
        let val = |c: &Checkpoint, o: &dfstab::time::orbit::LoopOrbit| {
            let v = &c.row.row;
            if k == 0 {
                (v.predicted_ratio(), o.sigma().unwrap_or(f64::NAN))
            } else {
                (v.predicted_w, o.w)
            }
        };
        let all: Vec<f64> = pts
            .iter()
            .flat_map(|(c, o)| {
                let (x, y) = val(c, o);
                [x, y]
            })
            .filter(|v| *v > 0.0 && v.is_finite())
            .collect();
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = all.iter().copied().fold(0.0f64, f64::max);
        let (lo, hi) = if lo < hi {
            (lo / 1.3, hi * 1.3)
        } else {
            (0.1, 10.0)
        };
        let mut chart = ChartBuilder::on(area)
            .caption(
                if k == 0 {
                    "Amplitude: prediction against exact orbit"
                } else {
                    "Frequency: prediction against exact orbit"
                },
                font(22),
            )
            .margin(15)
            .x_label_area_size(55)
            .y_label_area_size(70)
            // Log axes drawn as linear axes of log10, with ticks at 1, 2, 5 x 10^k drawn here
            // (plotters' own log axes label no tick below 1 at these ranges).
            .build_cartesian_2d(lo.log10()..hi.log10(), lo.log10()..hi.log10())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc(*xd)
            .y_desc(*yd)
            .axis_desc_style(font(AXIS_DESC))
            .draw()?;
        let (l0, l1) = (lo.log10(), hi.log10());
        for t in log_ticks(lo, hi) {
            let major = (t - t.round()).abs() < 1e-12;
            let style = if major { GRID_BOLD } else { GRID };
            chart.draw_series(LineSeries::new([(t, l0), (t, l1)], style.stroke_width(1)))?;
            chart.draw_series(LineSeries::new([(l0, t), (l1, t)], style.stroke_width(1)))?;
            let label = tick(&10f64.powf(t));
            // Backend coordinates are those of the whole figure: the labels go on `root`.
            let (px, py) = chart.backend_coord(&(t, l0));
            root.draw(&Text::new(
                label.clone(),
                (px, py + 8),
                font(TICKS).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            let (qx, qy) = chart.backend_coord(&(l0, t));
            root.draw(&Text::new(
                label,
                (qx - 8, qy),
                font(TICKS).pos(Pos::new(HPos::Right, VPos::Center)),
            ))?;
        }
        let (lo, hi) = (lo.log10(), hi.log10());
        chart
            .draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.stroke_width(1)))?
            .label("exact = predicted")
            .legend(line_key(BLACK));
        for (c, o) in &pts {
            let (x, y) = val(c, o);
            let (x, y) = (x.log10(), y.log10());
            let e: DynElement<DB, (f64, f64)> = match orbit_kind(c, o) {
                "stable_confirmed" => Circle::new((x, y), 5, green.filled()).into_dyn(),
                "stable_predicted_orbit_unstable" => {
                    Circle::new((x, y), 6, red.stroke_width(2)).into_dyn()
                }
                _ => Cross::new((x, y), 6, blue.stroke_width(2)).into_dyn(),
            };
            chart.draw_series(std::iter::once(e))?;
        }
        if k == 0 {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("stable prediction, stable orbit")
                .legend(move |(x, y)| Circle::new((x + 12, y), 5, green.filled()));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("stable prediction, unstable orbit")
                .legend(move |(x, y)| Circle::new((x + 12, y), 6, red.stroke_width(2)));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("unstable prediction, saddle at the threshold")
                .legend(move |(x, y)| Cross::new((x + 12, y), 6, blue.stroke_width(2)));
            legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::log_ticks;

    #[test]
    fn log_ticks_are_1_2_5_per_decade_within_the_range() {
        let t: Vec<f64> = log_ticks(0.15, 6.0)
            .into_iter()
            .map(|v| 10f64.powf(v))
            .collect();
        let want = [0.2, 0.5, 1.0, 2.0, 5.0];
        assert_eq!(t.len(), want.len(), "{t:?}");
        for (a, b) in t.iter().zip(want) {
            assert!((a / b - 1.0).abs() < 1e-12, "{t:?}");
        }
        assert!(log_ticks(3.0, 4.0).is_empty());
    }
}
