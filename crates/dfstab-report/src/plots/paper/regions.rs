//! Figure 11 of the paper: the four regions of the `(a1, sigma)` plane (where a disturbance of
//! amplitude ratio `sigma` goes, for each rate gain), with the limit-cycle curves and the linear
//! boundary. It draws a [`dfstab::paper::Fig11`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::boundary::stability_runs;
use crate::format::num;
use crate::plots::style::{font, legend_box, tick, Draw, AXIS_DESC, CAPTION, LINE, TICKS};
use crate::plots::Table;
use dfstab::balance::{BoundaryCurves, Fate, Verdict};
use dfstab::paper::Fig11;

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
