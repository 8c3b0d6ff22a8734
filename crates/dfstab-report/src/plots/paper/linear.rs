//! The linear figures of the paper's report: figure 8 (the linear stability boundaries in the
//! `(mu, a0)` plane), figure 9 (gain-phase curves of `G(jw)`), the Nichols chart with its margins and
//! the root locus in the rate gain. They draw the library's results; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Label, Layout, Side};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{color, font, locus_marks, padded, standard_mesh, CAPTION, LINE};
use crate::plots::{DrawError, Drawn, Table};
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

/// Figure 8 without its legend, the y range `head` times the highest `a0` bound.
fn fig8_body<DB: DrawingBackend>(
    part: &Fig8Part,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let a0_top = part
        .max_a0
        .iter()
        .filter_map(|m| m.a0)
        .fold(0.0f64, f64::max)
        .max(10.0);
    let y_max = (a0_top * head / 10.0).ceil() * 10.0;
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
    for (i, m) in part.max_a0.iter().enumerate() {
        for b in part.branches.iter().filter(|b| (b.wn - m.wn).abs() < 1e-12) {
            let pts: Vec<(f64, f64)> = b
                .points
                .iter()
                .filter(|p| p.a0 <= y_max * 1.5 && p.mu <= x_max * 1.5)
                .map(|p| (p.mu, p.a0))
                .collect();
            Stroke::solid(color(i), LINE).draw(&mut chart, pts)?;
        }
    }
    chart.draw_series(part.paper_points.iter().map(|&p| paper_mark().at(p)))?;
    Ok(Body::new(plot_rect(&chart, root)))
}

/// The marker of the paper's values in figure 8.
fn paper_mark() -> Mark {
    Mark::open(Shape::Cross, 7, BLACK, 2)
}

/// Figure 8, part `k`: boundaries in the `(mu, a0)` plane, one colour per `wn`.
pub fn fig8<DB: DrawingBackend>(part: &Fig8Part, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let mut legend = Legend::new();
    for (i, m) in part.max_a0.iter().enumerate() {
        let label = match m.a0 {
            Some(a0) => format!("ωₙ = {} rad/s (a₀ ≤ {a0:.1})", m.wn),
            None => format!("ωₙ = {} rad/s", m.wn),
        };
        legend.add(Key::Line(Stroke::solid(color(i), LINE)), label);
    }
    if !part.paper_points.is_empty() {
        legend.add(Key::Mark(paper_mark()), "paper (text of fig. 8(a))");
    }
    const HEAD: [f64; 4] = [1.15, 1.3, 1.5, 1.8];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        fig8_body(part, a, HEAD[i])
    })))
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

/// The dot marking a frequency on a gain-phase curve of colour `col`.
fn w_mark(col: RGBColor) -> Mark {
    Mark::filled(Shape::Circle, 5, col)
}

/// One gain-phase curve (phase in degrees against `y` of each point) in `col`, with dots at the
/// marked frequencies; with `labels`, asks for their values beside the dots (on the preferred
/// `sides`).
fn gain_phase_curve<DB, X, Y>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<X, Y>>,
    root: &DrawingArea<DB, Shift>,
    points: &[dfstab::linear::GainPhasePoint],
    y: fn(&dfstab::linear::GainPhasePoint) -> f64,
    col: RGBColor,
    labels: Option<&[Side]>,
) -> Result<Vec<Label>, DrawError>
where
    DB: DrawingBackend,
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    Stroke::solid(col, LINE).draw(chart, points.iter().map(|p| (p.phase_deg, y(p))).collect())?;
    let marks = marked(points);
    chart.draw_series(marks.iter().map(|p| w_mark(col).at((p.phase_deg, y(p)))))?;
    Ok(match labels {
        Some(sides) => marks
            .iter()
            .map(|p| {
                Label::new(
                    w_label(p.w),
                    15,
                    BLACK,
                    vec![pixel(chart, root, (p.phase_deg, y(p)))],
                )
                .on(sides)
            })
            .collect(),
        None => Vec::new(),
    })
}

/// The legend of a gain-phase figure: one line per curve (`text` of its rate gain) and the dots.
fn gain_phase_legend(n: usize, text: impl Fn(usize) -> String) -> Legend {
    let mut legend = Legend::new();
    for i in 0..n {
        legend.add(Key::Line(Stroke::solid(color(i), LINE)), text(i));
    }
    legend.add(
        Key::Mark(w_mark(RGBColor(90, 90, 90))),
        format!(
            "dots: ω = {} rad/s",
            MARKED_W.map(|w| w.to_string()).join(", ")
        ),
    );
    legend
}

/// Figure 9 without its legend, `head` room (a factor) above and below the curves.
fn fig9_body<DB: DrawingBackend>(
    fig: &Fig9,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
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
        (m0 / head, m1 * 1.5)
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
    let mut labels = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        // Frequency labels on the first (lowest) curve only, below and left of the dots, away
        // from the other curves.
        let sides = [Side::DownLeft, Side::Left, Side::Down, Side::DownRight];
        labels.extend(gain_phase_curve(
            &mut chart,
            root,
            &c.points,
            |p| p.mag,
            color(i),
            (i == 0).then_some(&sides[..]),
        )?);
    }
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// Figure 9: `|G|` (log axis) against phase in degrees, frequencies marked along the curves.
pub fn fig9<DB: DrawingBackend>(fig: &Fig9, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let legend = gain_phase_legend(fig.curves.len(), |i| format!("a₁ = {} s", fig.curves[i].a1));
    const HEAD: [f64; 4] = [1.5, 2.0, 3.0, 4.5];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        fig9_body(fig, a, HEAD[i])
    })))
}

/// Data of the Nichols chart.
pub fn nichols_data(n: &Nichols) -> Option<Table> {
    Some(Table {
        header: vec!["a1_s", "w_rad_s", "mag", "mag_db", "phase_deg"],
        rows: gain_phase_rows(&n.curves),
    })
}

const CRITICAL_RED: RGBColor = RGBColor(200, 30, 30);

/// The marker of a critical point of the Nichols chart.
fn critical_mark() -> Mark {
    Mark::open(Shape::Cross, 9, CRITICAL_RED, LINE)
}

/// The Nichols chart without its legend, `head` room (a share of the dB range) below the curves.
fn nichols_body<DB: DrawingBackend>(
    n: &Nichols,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let all = || n.curves.iter().flat_map(|c| c.points.iter());
    let (x0, x1) = padded(all().map(|p| p.phase_deg), 0.03).unwrap_or((-360.0, 0.0));
    let (y0, y1) = padded(all().map(|p| p.mag_db), 0.05).unwrap_or((-40.0, 40.0));
    let y0 = y0 - head * (y1 - y0);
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
    Stroke::solid(BLACK, 1).draw(&mut chart, vec![(x0, 0.0), (x1, 0.0)])?;
    chart.draw_series(critical_points(x0, x1).map(|x| critical_mark().at((x, 0.0))))?;
    let mut labels = Vec::new();
    for (i, c) in n.curves.iter().enumerate() {
        let sides = [Side::UpRight, Side::Right, Side::Up, Side::DownRight];
        labels.extend(gain_phase_curve(
            &mut chart,
            root,
            &c.points,
            |p| p.mag_db,
            color(i),
            (i == 0).then_some(&sides[..]),
        )?);
    }
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// The phases of the critical points (0 dB, -180 deg + k 360 deg) in `[x0, x1]`.
fn critical_points(x0: f64, x1: f64) -> impl Iterator<Item = f64> {
    let k0 = ((x0 + 180.0) / 360.0).ceil() as i64;
    let k1 = ((x1 + 180.0) / 360.0).floor() as i64;
    (k0..=k1).map(|k| -180.0 + 360.0 * k as f64)
}

/// Nichols chart: dB against phase, with the critical points.
pub fn nichols<DB: DrawingBackend>(n: &Nichols, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let mut legend = gain_phase_legend(n.curves.len(), |i| {
        let stable = n.margins.get(i).map_or("", |m| {
            if m.closed_loop_stable {
                " (closed loop stable)"
            } else {
                " (closed loop unstable)"
            }
        });
        format!("a₁ = {} s{stable}", n.curves[i].a1)
    });
    legend.add(Key::Mark(critical_mark()), "critical point (0 dB, -180°)");
    const HEAD: [f64; 4] = [0.0, 0.1, 0.2, 0.35];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        nichols_body(n, a, HEAD[i])
    })))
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

/// The root locus without its legend, `head` room (a share of the height) above the roots.
fn root_locus_body<DB: DrawingBackend>(
    rl: &RootLocus,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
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
    let ym = y0.abs().max(y1.abs()) * (1.0 + head);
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
    Stroke::solid(BLACK, 2).draw(&mut chart, vec![(0.0, -ym), (0.0, ym)])?;
    for (k, b) in rl.branches.iter().enumerate() {
        Stroke::solid(color(k), LINE).draw(&mut chart, b.iter().map(|z| (z.re, z.im)).collect())?;
    }
    chart.draw_series(
        rl.branches
            .iter()
            .enumerate()
            .filter_map(|(k, b)| b.last().map(|z| locus_marks(color(k))[0].at((z.re, z.im)))),
    )?;
    let [_, start, end] = locus_marks(BLACK);
    chart.draw_series(rl.start.iter().map(|z| start.at((z.re, z.im))))?;
    chart.draw_series(rl.end.iter().map(|z| end.at((z.re, z.im))))?;
    Ok(Body::new(plot_rect(&chart, root)))
}

/// Root locus in the complex plane.
pub fn root_locus<DB: DrawingBackend>(rl: &RootLocus, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let a1_max = rl.a1.last().copied().unwrap_or(0.0);
    let [last, start, end] = locus_marks(BLACK);
    let mut legend = Legend::new();
    legend
        .add(Key::Mark(last), format!("a₁ = {a1_max} s"))
        .add(Key::Mark(start), "a₁ = 0");
    if !rl.end.is_empty() {
        legend.add(Key::Mark(end), "a₁ → ∞ (finite ends)");
    }
    const HEAD: [f64; 4] = [0.0, 0.15, 0.3, 0.5];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        root_locus_body(rl, a, HEAD[i])
    })))
}
