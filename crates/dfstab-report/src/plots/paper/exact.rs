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
use plotters::coord::Shift;
use plotters::prelude::*;

use super::boundary::{runs, sigma_a1_chart, sigma_top, SIGMA_HEAD};
use crate::format::{enum_name, num};
use crate::plots::layout::{plot_rect, Body, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{
    color, font, linear_mark, tick, AXIS_DESC, CAPTION, GRID, GRID_BOLD, LINE, TICKS,
};
use crate::plots::{DrawError, Drawn, Table};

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

/// The marker of a bifurcation of `kind`: filled square fold, filled diamond flip, cross
/// Neimark–Sacker, open circle grazing, filled circle symmetry breaking, open square branch
/// point (the linear boundary has the triangle).
pub fn bifurcation_mark(kind: BifurcationKind) -> Mark {
    match kind {
        BifurcationKind::Fold => Mark::filled(Shape::Square, 5, BLACK),
        BifurcationKind::Flip => Mark::filled(Shape::Diamond, 7, BLACK),
        BifurcationKind::NeimarkSacker => Mark::open(Shape::Cross, 6, BLACK, 3),
        BifurcationKind::Grazing => Mark::open(Shape::Circle, 6, BLACK, 2),
        BifurcationKind::SymmetryBreaking => Mark::filled(Shape::Circle, 6, BLACK),
        BifurcationKind::BranchPoint => Mark::open(Shape::Square, 5, BLACK, 2),
    }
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
                        eb.branch.end.name().to_string()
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

/// The line styles of the exact figures: a describing-function branch (thin, faded) and an exact
/// branch (thick) of colour `col`, stable or not.
fn exact_strokes(col: RGBColor, stable: bool) -> (Stroke, Stroke) {
    let faded = col.mix(0.6).to_rgba();
    let faded = RGBColor(
        blend(faded.0, faded.3),
        blend(faded.1, faded.3),
        blend(faded.2, faded.3),
    );
    if stable {
        (Stroke::solid(faded, 1), Stroke::solid(col, LINE + 1))
    } else {
        (
            Stroke::dashed(faded, 1, 5, 4),
            Stroke::dashed(col, LINE + 1, 9, 6),
        )
    }
}

/// A colour channel `c` of opacity `a` over white.
fn blend(c: u8, a: f64) -> u8 {
    (f64::from(c) * a + 255.0 * (1.0 - a)).round() as u8
}

/// The bifurcation kinds marked in `p`, in legend order.
fn kinds_in(p: &ExactPart<'_>) -> Vec<BifurcationKind> {
    KINDS
        .iter()
        .map(|&(k, _)| k)
        .filter(|k| {
            p.exact
                .iter()
                .flat_map(|c| c.bifurcations.iter())
                .any(|b| b.kind == *k && b.point.sigma.is_some())
        })
        .collect()
}

/// An exact figure without its legend, in attempt `attempt` of [`SIGMA_HEAD`].
fn exact_body<DB: DrawingBackend>(
    p: &ExactPart<'_>,
    root: &DrawingArea<DB, Shift>,
    attempt: usize,
) -> Result<Body, DrawError>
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
    let y1 = sigma_top(s_max, SIGMA_HEAD[attempt]);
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
                exact_strokes(color(i), stable).0.draw(&mut chart, run)?;
            }
        }
        chart.draw_series(
            c.linear_a1
                .iter()
                .map(|&a1| linear_mark(color(i)).at((a1, 0.0))),
        )?;
    }
    for (i, c) in p.exact.iter().enumerate() {
        for eb in &c.branches {
            let pts = eb.branch.points.iter().filter_map(|q| {
                Some((
                    (q.gain, q.sigma?),
                    Some(q.orbit.stability == OrbitStability::Stable),
                ))
            });
            for (stable, run) in runs(pts) {
                let run: Vec<(f64, f64)> = run.into_iter().filter(in_view).collect();
                exact_strokes(color(i), stable).1.draw(&mut chart, run)?;
            }
        }
        for bf in &c.bifurcations {
            let Some(s) = bf.point.sigma else { continue };
            if in_view(&(bf.point.gain, s)) {
                chart.draw_series(std::iter::once(
                    bifurcation_mark(bf.kind).at((bf.point.gain, s)),
                ))?;
            }
        }
    }
    Ok(Body::new(plot_rect(&chart, root)))
}

/// An exact figure: `sigma` against `a1` for every `wn` (one colour each): the
/// describing-function branches thin, the exact branches thick, stable solid and unstable
/// dashed; bifurcations marked by kind; the linear boundary on `sigma = 0`; the legend where it
/// covers no data.
pub fn exact<DB: DrawingBackend>(p: &ExactPart<'_>, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let grey = RGBColor(90, 90, 90);
    let mut legend = Legend::new().columns(&[1, 2, 3]);
    for (i, c) in p.exact.iter().enumerate() {
        legend.add(
            Key::Line(Stroke::solid(color(i), LINE + 1)),
            format!("ωₙ = {} rad/s", c.wn),
        );
    }
    let (thin, thick) = exact_strokes(grey, true);
    legend
        .add(
            Key::Pair(thick, thin),
            "thick: exact orbit, thin: describing function",
        )
        .add(Key::Line(thick), "solid: stable")
        .add(Key::Line(exact_strokes(grey, false).1), "dashed: unstable");
    for k in kinds_in(p) {
        let name = KINDS.iter().find(|(q, _)| *q == k).map_or("", |(_, n)| n);
        legend.add(Key::Mark(bifurcation_mark(k)), name);
    }
    legend.add(Key::Mark(linear_mark(grey)), "linear boundary (σ → 0)");
    Ok(Layout::one(panel!(
        root,
        &legend,
        SIGMA_HEAD.len(),
        |a, i| exact_body(p, a, i)
    )))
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

/// The natural frequencies of the curves of `f`, in order of first appearance.
fn wns_of(f: &ExactFigure) -> Vec<f64> {
    let mut wns: Vec<f64> = Vec::new();
    for c in &f.curves {
        if !wns.iter().any(|w| (w - c.wn).abs() < 1e-12) {
            wns.push(c.wn);
        }
    }
    wns
}

/// One panel of the error figure (`row` 0: `sigma`, 1: `w`; column `j`, attitude gain `a0`), its
/// y range `head` times the largest error.
#[allow(clippy::too_many_arguments)]
fn error_body<DB: DrawingBackend>(
    f: &ExactFigure,
    wns: &[f64],
    a0: f64,
    a1_max: f64,
    row: usize,
    j: usize,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let clip = |v: f64| 100.0 * v.clamp(-ERROR_CAP, ERROR_CAP);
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
    let y = (m * 1.1).max(5.0) * head;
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
    Stroke::solid(BLACK, 1).draw(&mut chart, vec![(0.0, 0.0), (a1_max, 0.0)])?;
    for c in &curves {
        let ci = wns
            .iter()
            .position(|w| (w - c.wn).abs() < 1e-12)
            .unwrap_or(0);
        for eb in &c.branches {
            let pts: Vec<(f64, f64)> = eb
                .df_error
                .iter()
                .filter(|e| e.a1 <= a1_max)
                .map(|e| (e.a1, clip(val(e))))
                .collect();
            Stroke::solid(color(ci), LINE).draw(&mut chart, pts)?;
        }
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The error figure: one column per `a0` (`a0s`), `sigma` error above and `w` error below, in
/// per cent against `a1`, one colour per `wn` (the order of the curves); the legend in the first
/// panel, where it covers no data.
pub fn error<DB: DrawingBackend>(
    f: &ExactFigure,
    a0s: &[f64],
    a1_max: f64,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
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
    let wns = wns_of(f);
    let mut legend = Legend::new().text_size(TICKS - 3);
    for (i, wn) in wns.iter().enumerate() {
        legend.add(
            Key::Line(Stroke::solid(color(i), LINE)),
            format!("ωₙ = {wn}"),
        );
    }
    let none = Legend::new();
    const HEAD: [f64; 4] = [1.0, 1.25, 1.5, 2.0];
    let mut panels = Vec::new();
    for (k, area) in areas.iter().enumerate() {
        let (row, j) = (k / cols, k % cols);
        let Some(&a0) = a0s.get(j) else { continue };
        let l = if k == 0 { &legend } else { &none };
        panels.push(panel!(area, l, HEAD.len(), |a, i| {
            error_body(f, &wns, a0, a1_max, row, j, a, HEAD[i])
        }));
    }
    Ok(Layout { panels })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::style::linear_mark;

    #[test]
    fn every_bifurcation_has_its_own_marker_and_none_is_the_linear_boundarys() {
        // "flip" and "linear boundary" were both filled triangles.
        let marks: Vec<Mark> = KINDS.iter().map(|&(k, _)| bifurcation_mark(k)).collect();
        let looks = |m: &Mark| (m.shape, m.filled);
        for (i, a) in marks.iter().enumerate() {
            assert_ne!(looks(a), looks(&linear_mark(BLACK)), "{:?}", KINDS[i].0);
            for b in &marks[i + 1..] {
                assert_ne!(looks(a), looks(b), "{a:?} {b:?}");
            }
        }
    }
}
