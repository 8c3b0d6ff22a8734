//! The exact figures of `report --exact` (issue 11): the exact counterparts of figures 12-13
//! (describing-function and exact branches of one `(xi, a0)`, bifurcations marked by kind) and
//! the describing function's relative error along the exact branches. They draw a
//! [`dfstab::paper::ExactFigure`] and the boundary curves it was seeded from; nothing is
//! computed here.

use dfstab::balance::BoundaryCurves;
use dfstab::paper::exact::ExactCurve;
use dfstab::paper::ExactFigure;
use dfstab::time::continuation::BifurcationKind;
use dfstab::time::orbit::OrbitStability;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::boundary::{runs, sigma_a1_chart};
use crate::format::{enum_name, num};
use crate::plots::style::{
    color, font, legend_box, line_key, tick, Draw, AXIS_DESC, CAPTION, GRID, GRID_BOLD, LINE, TICKS,
};
use crate::plots::Table;

/// One exact figure: the describing-function curves of one `(xi, a0)` (one per `wn`) and their
/// exact curves, in the same order.
pub struct ExactPart<'a> {
    /// Engine damping ratio.
    pub xi: f64,
    /// Attitude gain.
    pub a0: f64,
    /// Largest rate gain, s (the x range).
    pub a1_max: f64,
    /// Stop angle, degrees.
    pub beta_limit_deg: f64,
    /// The describing-function curves.
    pub df: Vec<&'a BoundaryCurves>,
    /// Their exact curves.
    pub exact: Vec<&'a ExactCurve>,
}

/// The part of `fig` for attitude gain `a0`, with the describing-function curves `df` of the
/// same boundary set (matched by `(a0, wn)`); `None` when it has no curve of that `a0`.
pub fn part<'a>(
    fig: &'a ExactFigure,
    df: &'a [BoundaryCurves],
    a0: f64,
    a1_max: f64,
) -> Option<ExactPart<'a>> {
    let exact: Vec<&ExactCurve> = fig
        .curves
        .iter()
        .filter(|c| (c.a0 - a0).abs() < 1e-12)
        .collect();
    if exact.is_empty() {
        return None;
    }
    let df = exact
        .iter()
        .filter_map(|e| {
            df.iter()
                .find(|c| (c.a0 - e.a0).abs() < 1e-12 && (c.wn - e.wn).abs() < 1e-12)
        })
        .collect();
    Some(ExactPart {
        xi: fig.xi,
        a0,
        a1_max,
        beta_limit_deg: fig.beta_limit_deg,
        df,
        exact,
    })
}

/// The marker kinds, in legend order, with their names.
const KINDS: [(BifurcationKind, &str); 6] = [
    (BifurcationKind::Fold, "fold"),
    (BifurcationKind::Flip, "flip"),
    (BifurcationKind::NeimarkSacker, "Neimark–Sacker"),
    (BifurcationKind::Grazing, "grazing"),
    (BifurcationKind::SymmetryBreaking, "symmetry breaking"),
    (BifurcationKind::BranchPoint, "branch point"),
];

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the marker of `kind` at data point `at`; with `label`, as an empty series with a
/// legend entry instead.
fn draw_marker<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    kind: BifurcationKind,
    at: (f64, f64),
    label: Option<&str>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    macro_rules! mark {
        ($el:expr) => {{
            match label {
                None => {
                    chart.draw_series(std::iter::once(EmptyElement::at(at) + $el))?;
                }
                Some(l) => {
                    chart
                        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                        .label(l)
                        .legend(move |(x, y)| EmptyElement::at((x + 12, y)) + $el);
                }
            }
        }};
    }
    match kind {
        BifurcationKind::Fold => mark!(Rectangle::new([(-5, -5), (5, 5)], BLACK.filled())),
        BifurcationKind::Flip => mark!(TriangleMarker::new((0, 0), 8, BLACK.filled())),
        BifurcationKind::NeimarkSacker => mark!(Cross::new((0, 0), 6, BLACK.stroke_width(3))),
        BifurcationKind::Grazing => mark!(Circle::new((0, 0), 6, BLACK.stroke_width(2))),
        BifurcationKind::SymmetryBreaking => mark!(Circle::new((0, 0), 6, BLACK.filled())),
        BifurcationKind::BranchPoint => {
            mark!(Rectangle::new([(-5, -5), (5, 5)], BLACK.stroke_width(2)))
        }
    }
    Ok(())
}

/// Data of an exact figure: every describing-function point (`source` = `df`), every exact
/// point (`exact`, with its spectral radius, events per period and, at a branch's last point,
/// why it ended), every located bifurcation (`bifurcation`, its kind in `kind`), and the linear
/// crossings (`linear`).
pub fn exact_data(p: &ExactPart<'_>) -> Option<Table> {
    let mut rows = Vec::new();
    let row = |c: (f64, f64, f64), src: &str, b: usize, a1: f64, s: f64, w: f64| {
        vec![
            num(c.0),
            num(c.1),
            num(c.2),
            src.to_string(),
            b.to_string(),
            num(a1),
            num(s),
            num(w),
        ]
    };
    for c in &p.df {
        let id = (c.xi, c.a0, c.wn);
        for (b, br) in c.branches.iter().enumerate() {
            for q in &br.points {
                let mut r = row(id, "df", b, q.a1, q.sigma, q.w);
                r.extend([
                    enum_name(q.stability),
                    String::new(),
                    String::new(),
                    String::new(),
                ]);
                rows.push(r);
            }
        }
        for &a1 in &c.linear_a1 {
            let mut r = row(id, "linear", 0, a1, 0.0, f64::NAN);
            r[7] = String::new();
            r.extend([String::new(), String::new(), String::new(), String::new()]);
            rows.push(r);
        }
    }
    for c in &p.exact {
        let id = (c.xi, c.a0, c.wn);
        for (b, eb) in c.branches.iter().enumerate() {
            let n = eb.branch.points.len();
            for (i, q) in eb.branch.points.iter().enumerate() {
                let Some(s) = q.sigma else { continue };
                let mut r = row(id, "exact", b, q.gain, s, q.orbit.w);
                r.extend([
                    enum_name(q.orbit.stability),
                    num(q.orbit.spectral_radius),
                    q.orbit.events.to_string(),
                    if i + 1 == n {
                        enum_name(eb.branch.end)
                    } else {
                        String::new()
                    },
                ]);
                rows.push(r);
            }
        }
        for bf in &c.bifurcations {
            let Some(s) = bf.point.sigma else { continue };
            let mut r = row(
                id,
                "bifurcation",
                bf.branch,
                bf.point.gain,
                s,
                bf.point.orbit.w,
            );
            r.extend([
                enum_name(bf.point.orbit.stability),
                num(bf.point.orbit.spectral_radius),
                bf.point.orbit.events.to_string(),
                enum_name(bf.kind),
            ]);
            rows.push(r);
        }
    }
    Some(Table {
        header: vec![
            "xi",
            "a0",
            "wn_rad_s",
            "source",
            "branch",
            "a1_s",
            "sigma",
            "w_rad_s",
            "stability",
            "spectral_radius",
            "events",
            "kind",
        ],
        rows,
    })
}

/// An exact figure: `sigma` against `a1` for every `wn` (one colour each): the
/// describing-function branches thin, the exact branches thick, stable solid and unstable
/// dashed; bifurcations marked by kind; the linear boundary on `sigma = 0`.
pub fn exact<DB: DrawingBackend>(p: &ExactPart<'_>, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let x1 = p.a1_max;
    let df_s =
        p.df.iter()
            .flat_map(|c| c.branches.iter().flat_map(|b| b.points.iter()))
            .map(|q| q.sigma);
    let ex_s = p
        .exact
        .iter()
        .flat_map(|c| c.branches.iter().flat_map(|b| b.branch.points.iter()))
        .filter(|q| q.gain <= x1)
        .filter_map(|q| q.sigma);
    let s_max = df_s.chain(ex_s).fold(0.0f64, f64::max);
    let y1 = (s_max * 1.3).clamp(1.0, 5.4);
    let mut chart = sigma_a1_chart(
        root,
        format!(
            "Exact and describing-function cycles: ξ = {}, a₀ = {}, β_l = {}°",
            p.xi, p.a0, p.beta_limit_deg
        ),
        x1,
        y1,
    )?;
    let in_view = |xy: &(f64, f64)| xy.0 >= 0.0 && xy.0 <= x1 && xy.1 <= y1 * 1.2;
    for (i, c) in p.df.iter().enumerate() {
        let col = color(i).mix(0.6);
        for br in &c.branches {
            let pts = br.points.iter().map(|q| {
                let st = match q.stability {
                    dfstab::balance::Stability::Stable => Some(true),
                    dfstab::balance::Stability::Unstable => Some(false),
                    dfstab::balance::Stability::Indeterminate => None,
                };
                ((q.a1, q.sigma), st)
            });
            for (stable, run) in runs(pts) {
                if stable {
                    chart.draw_series(LineSeries::new(run, col.stroke_width(1)))?;
                } else {
                    chart.draw_series(DashedLineSeries::new(run, 5, 4, col.stroke_width(1)))?;
                }
            }
        }
        chart.draw_series(
            c.linear_a1
                .iter()
                .map(|&a1| TriangleMarker::new((a1, 0.0), 8, color(i).filled())),
        )?;
    }
    let mut kinds = Vec::new();
    for (i, c) in p.exact.iter().enumerate() {
        let col = color(i);
        let mut first = true;
        for eb in &c.branches {
            let pts = eb.branch.points.iter().filter_map(|q| {
                Some((
                    (q.gain, q.sigma?),
                    Some(q.orbit.stability == OrbitStability::Stable),
                ))
            });
            for (stable, run) in runs(pts) {
                let run: Vec<(f64, f64)> = run.into_iter().filter(in_view).collect();
                if run.len() < 2 {
                    continue;
                }
                let s = if stable {
                    chart.draw_series(LineSeries::new(run, col.stroke_width(LINE + 1)))?
                } else {
                    chart.draw_series(DashedLineSeries::new(
                        run,
                        9,
                        6,
                        col.stroke_width(LINE + 1),
                    ))?
                };
                if first {
                    s.label(format!("ωₙ = {} rad/s", c.wn))
                        .legend(line_key(col));
                    first = false;
                }
            }
        }
        for bf in &c.bifurcations {
            let Some(s) = bf.point.sigma else { continue };
            if !in_view(&(bf.point.gain, s)) {
                continue;
            }
            draw_marker(&mut chart, bf.kind, (bf.point.gain, s), None)?;
            if !kinds.contains(&bf.kind) {
                kinds.push(bf.kind);
            }
        }
    }
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("thick: exact orbit, thin: describing function")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, -3), (24, -3)], grey.stroke_width(LINE + 1))
                + PathElement::new(vec![(0, 3), (24, 3)], grey.mix(0.6).stroke_width(1))
        });
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("solid: stable, dashed: unstable")
        .legend(move |(x, y)| {
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (10, 0)], grey.stroke_width(2))
                + PathElement::new(vec![(16, -4), (24, -4)], grey.stroke_width(2))
                + PathElement::new(vec![(16, 4), (24, 4)], grey.stroke_width(2))
        });
    for (k, name) in KINDS {
        if kinds.contains(&k) {
            draw_marker(&mut chart, k, (0.0, 0.0), Some(name))?;
        }
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("linear boundary (σ → 0)")
        .legend(move |(x, y)| TriangleMarker::new((x + 12, y), 7, grey.filled()));
    legend_box(&mut chart, SeriesLabelPosition::UpperRight)?;
    Ok(())
}

/// Data of an error figure: per exact point covered by its seeding describing-function branch,
/// `sigma_df / sigma - 1` and `w_df / w - 1`.
pub fn error_data(f: &ExactFigure) -> Option<Table> {
    let mut rows = Vec::new();
    for c in &f.curves {
        for (b, eb) in c.branches.iter().enumerate() {
            for e in &eb.df_error {
                rows.push(vec![
                    num(c.xi),
                    num(c.a0),
                    num(c.wn),
                    b.to_string(),
                    eb.seed.df_branch.to_string(),
                    num(e.a1),
                    num(e.sigma),
                    num(e.w),
                ]);
            }
        }
    }
    Some(Table {
        header: vec![
            "xi",
            "a0",
            "wn_rad_s",
            "branch",
            "df_branch",
            "a1_s",
            "sigma_rel_error",
            "w_rel_error",
        ],
        rows,
    })
}

/// Largest |relative error| drawn, as a fraction (points beyond are drawn at the edge).
const ERROR_CAP: f64 = 1.0;

/// The error figure: one column per `a0` (`a0s`), `sigma` error above and `w` error below, in
/// per cent against `a1`, one colour per `wn` (the order of the curves).
pub fn error<DB: DrawingBackend>(
    f: &ExactFigure,
    a0s: &[f64],
    a1_max: f64,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let root = root.titled(
        &format!(
            "Describing-function error along the exact branches: ξ = {}, β_l = {}°",
            f.xi, f.beta_limit_deg
        ),
        font(CAPTION),
    )?;
    let cols = a0s.len().max(1);
    let areas = root.split_evenly((2, cols));
    let mut wns: Vec<f64> = Vec::new();
    for c in &f.curves {
        if !wns.iter().any(|w| (w - c.wn).abs() < 1e-12) {
            wns.push(c.wn);
        }
    }
    let clip = |v: f64| 100.0 * v.clamp(-ERROR_CAP, ERROR_CAP);
    for (k, area) in areas.iter().enumerate() {
        let (row, j) = (k / cols, k % cols);
        let Some(&a0) = a0s.get(j) else { continue };
        let val = |e: &dfstab::paper::exact::DfError| if row == 0 { e.sigma } else { e.w };
        let curves: Vec<&ExactCurve> = f
            .curves
            .iter()
            .filter(|c| (c.a0 - a0).abs() < 1e-12)
            .collect();
        let m = curves
            .iter()
            .flat_map(|c| c.branches.iter().flat_map(|b| b.df_error.iter()))
            .filter(|e| e.a1 <= a1_max)
            .map(|e| clip(val(e)).abs())
            .fold(0.0f64, f64::max);
        let y = (m * 1.1).max(5.0);
        let mut chart = ChartBuilder::on(area)
            .caption(
                format!("a₀ = {a0}: {}", if row == 0 { "σ" } else { "ω" }),
                font(TICKS + 1),
            )
            .margin(6)
            .x_label_area_size(if row == 1 { 40 } else { 22 })
            .y_label_area_size(if j == 0 { 58 } else { 40 })
            .build_cartesian_2d(0.0..a1_max, -y..y)?;
        let mut mesh = chart.configure_mesh();
        mesh.label_style(font(TICKS - 3))
            .axis_desc_style(font(AXIS_DESC - 6))
            .x_labels(4)
            .y_labels(5)
            .light_line_style(GRID)
            .bold_line_style(GRID_BOLD)
            .x_label_formatter(&tick)
            .y_label_formatter(&|v| format!("{v:.0}"));
        if row == 1 {
            mesh.x_desc("a₁  [s]");
        }
        if j == 0 {
            mesh.y_desc(if row == 0 {
                "σ_DF/σ − 1  [%]"
            } else {
                "ω_DF/ω − 1  [%]"
            });
        }
        mesh.draw()?;
        chart.draw_series(LineSeries::new(
            [(0.0, 0.0), (a1_max, 0.0)],
            BLACK.stroke_width(1),
        ))?;
        for c in &curves {
            let ci = wns
                .iter()
                .position(|w| (w - c.wn).abs() < 1e-12)
                .unwrap_or(0);
            let col = color(ci);
            for eb in &c.branches {
                let pts: Vec<(f64, f64)> = eb
                    .df_error
                    .iter()
                    .filter(|e| e.a1 <= a1_max)
                    .map(|e| (e.a1, clip(val(e))))
                    .collect();
                chart.draw_series(LineSeries::new(pts, col.stroke_width(LINE)))?;
            }
        }
        if k == 0 {
            for (i, wn) in wns.iter().enumerate() {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                    .label(format!("ωₙ = {wn}"))
                    .legend(line_key(color(i)));
            }
            chart
                .configure_series_labels()
                .label_font(font(TICKS - 3))
                .background_style(WHITE.mix(0.9))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperLeft)
                .draw()?;
        }
    }
    Ok(())
}
