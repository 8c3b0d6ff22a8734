//! Figures 12 and 13 of the paper: the limit-cycle amplitude ratio `sigma` against the rate gain
//! for every engine frequency, stable branches solid and unstable dashed, with the simulation
//! checkpoints over them. The axes and the runs of one stability are shared with the exact
//! figures ([`super::exact`]). Nothing is computed here.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::style::{color, font, legend_box, line_key, standard_mesh, Draw, CAPTION, LINE};
use crate::plots::{DrawError, Table};
use dfstab::balance::{BoundaryCurves, CurvePoint, Stability};
use dfstab::paper::Checkpoint;
use dfstab::verify::Agreement as SimVerdict;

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
            crate::format::enum_name(c.row.row.verdict),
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
                                format!("ω={}", crate::format::sig(p.w, 2)),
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
