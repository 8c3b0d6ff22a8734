//! Figure 10 of the paper: the gain-phase construction of the limit cycles, `G(jw)` over the
//! dimensioned inverse describing function, with the exact roots of the harmonic balance marked.
//! It draws a [`dfstab::paper::Fig10Part`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::style::{font, legend_box, padded, ramp, standard_mesh, tick, Draw, CAPTION};
use crate::plots::Table;
use dfstab::paper::Fig10Part;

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
            crate::format::sig(c.sigma, 3),
            crate::format::sig(c.w, 3),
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
