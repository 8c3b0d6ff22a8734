//! The linear figures of the paper's report: figure 8 (the linear stability boundaries in the
//! `(mu, a0)` plane), figure 9 (gain-phase curves of `G(jw)`), the Nichols chart with its margins and
//! the root locus in the rate gain. They draw the library's results; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::style::{
    color, font, legend_box, line_key, padded, standard_mesh, Draw, CAPTION, LINE,
};
use crate::plots::Table;
use dfstab::linear::RootLocus;
use dfstab::paper::{Fig8Part, Fig9, GainPhaseCurve, Nichols};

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

fn gain_phase_rows(curves: &[GainPhaseCurve]) -> Vec<Vec<String>> {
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
