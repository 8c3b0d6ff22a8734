//! Figures 4 and 5 of the paper: the stop-limited engine's settled response to a sine (the
//! integrated waveform with the closed form of Appendix A over it), and the inverse describing
//! function of the engine with stops followed by `sin beta`. They draw an
//! [`dfstab::paper::EngineWaveform`] and a [`dfstab::describing::Figure5`]; nothing is computed
//! here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::style::{
    color, font, legend_box, line_key, padded, ramp, standard_mesh, tick, Draw, CAPTION, LINE,
};
use crate::plots::Table;
use dfstab::describing::Figure5;
use dfstab::hybrid::ResponseKind;
use dfstab::paper::EngineWaveform;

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
