//! Figures 12 and 13 of the paper: the limit-cycle amplitude ratio `sigma` against the rate gain
//! for every engine frequency, stable branches solid and unstable dashed, with the simulation
//! checkpoints over them. The axes and the runs of one stability are shared with the exact
//! figures ([`super::exact`]). Nothing is computed here.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Label, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{branch_stroke, color, font, linear_mark, standard_mesh, CAPTION, LINE};
use crate::plots::{DrawError, Drawn, Table};
use dfstab::balance::{BoundaryCurves, CurvePoint, Stability};
use dfstab::paper::Checkpoint;
use dfstab::verify::Agreement as SimVerdict;

// ---------------------------------------------------------------------------------------------
// Figures 12 and 13: nonlinear stability boundaries

/// One part of figure 12 or 13: the boundary curves of one `(xi, a0)` (every `wn`, in `wn` order,
/// from [`dfstab::balance::boundaries`]) with the simulation checkpoints of that `(xi, a0)`
/// ([`dfstab::verify::verify_boundaries`]).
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
        .filter(|c| c.row.row.predicted.stable)
        .filter_map(|c| {
            let sim = c.row.row.simulated.as_ref()?;
            Some((c, sim.sigma?, sim.w))
        })
        .collect()
}

/// The simulation checkpoints of figure 12/13 (`k`), part `j` that checked an unstable prediction
/// and found the saddle cycle at the threshold: `(checkpoint, saddle sigma, saddle w)`.
fn boundary_saddles<'a>(p: &BoundaryPart<'a>) -> Vec<(&'a Checkpoint, f64, f64)> {
    p.checkpoints
        .iter()
        .copied()
        .filter(|c| !c.row.row.predicted.stable)
        .filter_map(|c| {
            let o = c.row.row.orbit.as_ref()?;
            Some((c, o.sigma, o.w))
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
            num(c.row.a0),
            num(c.row.wn),
            "checkpoint".into(),
            num(c.row.row.predicted.a1),
            num(sigma),
            w.map_or_else(String::new, num),
            crate::format::enum_name(c.row.row.verdict),
            c.row.df_branch.map(|b| b.to_string()).unwrap_or_default(),
        ]);
    }
    for (c, sigma, w) in boundary_saddles(part) {
        rows.push(vec![
            num(c.xi),
            num(c.row.a0),
            num(c.row.wn),
            "saddle".into(),
            num(c.row.row.predicted.a1),
            num(sigma),
            num(w),
            "unstable".into(),
            c.row.df_branch.map(|b| b.to_string()).unwrap_or_default(),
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
pub(crate) fn stability_runs(pts: &[CurvePoint]) -> Vec<(bool, Vec<(f64, f64)>)> {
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
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, DrawError>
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
    Stroke::solid(BLACK, 1).draw(&mut chart, vec![(0.0, 0.0), (x1, 0.0)])?;
    Ok(chart)
}

/// The top of the `sigma` axis of figures 12-13 (and the exact ones) for curves up to `s_max`,
/// with head room `head` (a factor) for the legend.
pub(crate) fn sigma_top(s_max: f64, head: f64) -> f64 {
    (s_max * head).clamp(1.0, 5.4 * head / 1.35)
}

/// The head room of each attempt of figures 12-13 and the exact ones.
pub(crate) const SIGMA_HEAD: [f64; 5] = [1.35, 1.55, 1.8, 2.1, 2.5];

const KEY_GREY: RGBColor = RGBColor(90, 90, 90);

/// The markers of the simulation checkpoints: confirmed, not confirmed, and the saddle found at
/// the threshold of an unstable prediction.
fn checkpoint_marks(col: RGBColor) -> [Mark; 3] {
    [
        Mark::filled(Shape::Circle, 6, col).outlined(BLACK),
        Mark::open(Shape::Circle, 6, col, 2).outlined(BLACK),
        Mark::open(Shape::Cross, 6, col, 2).outlined(BLACK),
    ]
}

/// Anchors for a label at `fraction` of a polyline's length (in plot units `x1`, `y1`): the
/// indices of the points within a tenth of the length of it, nearest first.
pub(crate) fn anchors_at(pts: &[(f64, f64)], x1: f64, y1: f64, fraction: f64) -> Vec<usize> {
    let d = |a: (f64, f64), b: (f64, f64)| ((b.0 - a.0) / x1).hypot((b.1 - a.1) / y1);
    let mut acc = vec![0.0];
    for w in pts.windows(2) {
        acc.push(acc.last().copied().unwrap_or(0.0) + d(w[0], w[1]));
    }
    let total = acc.last().copied().unwrap_or(0.0);
    let target = fraction * total;
    let mut near: Vec<(f64, usize)> = acc
        .iter()
        .enumerate()
        .filter(|(_, &s)| (s - target).abs() <= 0.1 * total)
        .map(|(i, &s)| ((s - target).abs(), i))
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    near.into_iter().map(|(_, i)| i).collect()
}

/// The legend of figures 12-13.
fn boundary_legend(part: &BoundaryPart<'_>) -> Legend {
    let mut legend = Legend::new().columns(&[1, 2, 3]);
    for (i, c) in part.curves.iter().enumerate() {
        legend.add(
            Key::Line(Stroke::solid(color(i), LINE)),
            format!("ωₙ = {} rad/s", c.wn),
        );
    }
    let [confirmed, not_confirmed, saddle] = checkpoint_marks(KEY_GREY);
    if !boundary_saddles(part).is_empty() {
        legend.add(
            Key::Mark(saddle),
            "simulation: saddle cycle at the threshold",
        );
    }
    if !boundary_checkpoints(part).is_empty() {
        legend.add(Key::Mark(confirmed), "simulation: confirmed");
        legend.add(Key::Mark(not_confirmed), "simulation: not confirmed");
    }
    legend
        .add(
            Key::Line(branch_stroke(KEY_GREY, true)),
            "solid: stable limit cycle",
        )
        .add(
            Key::Line(branch_stroke(KEY_GREY, false)),
            "dashed: unstable limit cycle",
        )
        .add(
            Key::Mark(Mark::filled(Shape::Circle, 3, KEY_GREY)),
            "ω = …: frequency in rad/s",
        )
        .add(Key::Mark(linear_mark(KEY_GREY)), "linear boundary (σ → 0)");
    legend
}

/// Figures 12-13 without the legend, in attempt `attempt` of [`SIGMA_HEAD`]; asks for the
/// frequency labels along the branches.
fn boundary_body<DB: DrawingBackend>(
    part: &BoundaryPart<'_>,
    root: &DrawingArea<DB, Shift>,
    attempt: usize,
) -> Result<Body, DrawError>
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
    let y1 = sigma_top(s_max, SIGMA_HEAD[attempt]);
    let mut chart = sigma_a1_chart(
        root,
        format!(
            "Limit-cycle amplitude: ξ = {xi}, a₀ = {a0}, β_l = {}°",
            part.beta_limit_deg
        ),
        x1,
        y1,
    )?;
    let mut labels = Vec::new();
    for (i, c) in curves.iter().enumerate() {
        let col = color(i);
        for br in &c.branches {
            for (stable, run) in stability_runs(&br.points) {
                branch_stroke(col, stable).draw(&mut chart, run)?;
            }
            // Frequency labels at a third and two thirds of the branch length (in plot units),
            // or at its middle for a short branch.
            let shown: Vec<&CurvePoint> = br
                .points
                .iter()
                .filter(|p| p.sigma <= y1 && p.a1 <= x1)
                .collect();
            let pts: Vec<(f64, f64)> = shown.iter().map(|p| (p.a1, p.sigma)).collect();
            let d = |a: (f64, f64), b: (f64, f64)| ((b.0 - a.0) / x1).hypot((b.1 - a.1) / y1);
            let total: f64 = pts.windows(2).map(|w| d(w[0], w[1])).sum();
            let fractions: &[f64] = if total > 0.6 {
                &[1.0 / 3.0, 2.0 / 3.0]
            } else if total > 0.08 {
                &[0.5]
            } else {
                &[]
            };
            for &f in fractions {
                let anchors = anchors_at(&pts, x1, y1, f);
                let w_text = |i: usize| format!("ω={}", crate::format::sig(shown[i].w, 2));
                // The label names the frequency at its anchor: only the anchors where it rounds
                // to the same two digits as at the preferred one may take it.
                let Some(&first) = anchors.first() else {
                    continue;
                };
                let text = w_text(first);
                let same: Vec<(i32, i32)> = anchors
                    .iter()
                    .filter(|&&i| w_text(i) == text)
                    .map(|&i| pixel(&chart, root, pts[i]))
                    .collect();
                // Branches that run together have the same frequency there: one label will do.
                let near_same = labels.iter().any(|l: &Label| {
                    l.text == text
                        && l.anchors
                            .first()
                            .zip(same.first())
                            .is_some_and(|(a, b)| (a.0 - b.0).abs() < 90 && (a.1 - b.1).abs() < 30)
                });
                if near_same {
                    continue;
                }
                labels.push(Label::new(text, 14, col, same).marked(Mark::filled(
                    Shape::Circle,
                    3,
                    col,
                )));
            }
        }
        chart.draw_series(c.linear_a1.iter().map(|&a1| linear_mark(col).at((a1, 0.0))))?;
    }
    // Simulation checkpoints of stable predictions at (a1, simulated sigma), coloured by wn.
    for (cp, sigma, _) in &boundary_checkpoints(part) {
        let a1 = cp.row.row.predicted.a1;
        if a1 > x1 || *sigma > y1 {
            continue;
        }
        let [confirmed, not_confirmed, _] = checkpoint_marks(wn_color(curves, cp.row.wn));
        let m = if checkpoint_confirmed(cp) {
            confirmed
        } else {
            not_confirmed
        };
        chart.draw_series(std::iter::once(m.at((a1, *sigma))))?;
    }
    // Saddle cycles found at the thresholds of unstable predictions, at (a1, saddle sigma).
    for (cp, sigma, _) in &boundary_saddles(part) {
        let a1 = cp.row.row.predicted.a1;
        if a1 > x1 || *sigma > y1 {
            continue;
        }
        let [_, _, saddle] = checkpoint_marks(wn_color(curves, cp.row.wn));
        chart.draw_series(std::iter::once(saddle.at((a1, *sigma))))?;
    }
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// Figure 12/13 (`k`), part `j`: limit-cycle amplitude ratio `sigma` against `a1` for every `wn`
/// (stable solid, unstable dashed), frequencies labelled along the branches, the linear boundary
/// marked on `sigma = 0`, the simulation checkpoints over them; the legend where it covers no
/// data (with more head room above the curves, or in more columns, where it must).
pub fn boundary<DB: DrawingBackend>(part: &BoundaryPart<'_>, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let legend = boundary_legend(part);
    Ok(Layout::one(panel!(
        root,
        &legend,
        SIGMA_HEAD.len(),
        |a, i| boundary_body(part, a, i)
    )))
}
