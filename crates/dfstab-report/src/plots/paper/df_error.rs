//! How far the describing function is off: the predicted limit cycles of the checkpoints against
//! their exact periodic orbits, relative error in `sigma` and `w` on log axes. It draws the
//! checkpoints of a [`dfstab::paper::Results`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{font, tick, AXIS_DESC, GRID, GRID_BOLD, TICKS};
use crate::plots::{DrawError, Drawn, Table};
use dfstab::paper::Checkpoint;

// ---------------------------------------------------------------------------------------------
// How far the describing function is off: predicted against exact orbits

/// The checkpoints with an exact orbit: `(checkpoint, orbit)`.
fn orbit_checkpoints(cps: &[Checkpoint]) -> Vec<(&Checkpoint, &dfstab::orbit::PeriodicOrbit)> {
    cps.iter()
        .filter_map(|c| Some((c, c.row.row.orbit.as_ref()?)))
        .collect()
}

/// The three kinds of point of the DF-error figure: stable prediction and stable orbit, stable
/// prediction and unstable orbit, unstable prediction and its saddle.
fn orbit_kind(c: &Checkpoint, o: &dfstab::orbit::PeriodicOrbit) -> &'static str {
    use dfstab::orbit::OrbitStability;
    match (c.row.row.predicted.stable, o.stability) {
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
            let p = &c.row.row.predicted;
            vec![
                num(c.xi),
                num(c.row.a0),
                num(c.row.wn),
                num(p.a1),
                if p.stable { "stable" } else { "unstable" }.into(),
                num(p.sigma),
                num(p.w),
                num(o.sigma),
                num(o.w),
                crate::format::enum_name(o.stability),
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

const GREEN: RGBColor = RGBColor(30, 140, 60);
const RED: RGBColor = RGBColor(200, 40, 30);
const BLUE: RGBColor = RGBColor(40, 90, 180);

/// The marker of each kind of point ([`orbit_kind`]).
fn kind_mark(kind: &str) -> Mark {
    match kind {
        "stable_confirmed" => Mark::filled(Shape::Circle, 5, GREEN),
        "stable_predicted_orbit_unstable" => Mark::open(Shape::Circle, 6, RED, 2),
        _ => Mark::open(Shape::Cross, 6, BLUE, 2),
    }
}

/// Panel `k` (0: `sigma`, 1: `w`) of the DF-error figure, without its legend.
fn df_error_body<DB: DrawingBackend>(
    pts: &[(&Checkpoint, &dfstab::orbit::PeriodicOrbit)],
    area: &DrawingArea<DB, Shift>,
    k: usize,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let (xd, yd) = if k == 0 {
        ("σ predicted", "σ of the exact orbit")
    } else {
        ("ω predicted  [rad/s]", "ω of the exact orbit  [rad/s]")
    };
    let val = |c: &Checkpoint, o: &dfstab::orbit::PeriodicOrbit| {
        let p = &c.row.row.predicted;
        if k == 0 {
            (p.sigma, o.sigma)
        } else {
            (p.w, o.w)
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
        .build_cartesian_2d(lo.log10()..hi.log10(), lo.log10()..(hi * head).log10())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(0)
        .y_labels(0)
        .x_desc(xd)
        .y_desc(yd)
        .axis_desc_style(font(AXIS_DESC))
        .draw()?;
    let (l0, l1, t1) = (lo.log10(), hi.log10(), (hi * head).log10());
    for t in log_ticks(lo, hi * head) {
        let major = (t - t.round()).abs() < 1e-12;
        let style = if major { GRID_BOLD } else { GRID };
        let label = tick(&10f64.powf(t));
        if t <= l1 {
            chart.draw_series(LineSeries::new([(t, l0), (t, t1)], style.stroke_width(1)))?;
            let (px, py) = pixel(&chart, area, (t, l0));
            area.draw(&Text::new(
                label.clone(),
                (px, py + 8),
                font(TICKS).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
        }
        chart.draw_series(LineSeries::new([(l0, t), (l1, t)], style.stroke_width(1)))?;
        let (qx, qy) = pixel(&chart, area, (l0, t));
        area.draw(&Text::new(
            label,
            (qx - 8, qy),
            font(TICKS).pos(Pos::new(HPos::Right, VPos::Center)),
        ))?;
    }
    Stroke::solid(BLACK, 1).draw(&mut chart, vec![(l0, l0), (l1, l1)])?;
    for (c, o) in pts {
        let (x, y) = val(c, o);
        chart.draw_series(std::iter::once(
            kind_mark(orbit_kind(c, o)).at((x.log10(), y.log10())),
        ))?;
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// The DF-error figure: exact-orbit `sigma` (left) and `w` (right) against the harmonic-balance
/// prediction, on log axes, with the diagonal.
pub fn df_error<DB: DrawingBackend>(cps: &[Checkpoint], root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let pts = orbit_checkpoints(cps);
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let mut legend = Legend::new();
    legend
        .add(Key::Line(Stroke::solid(BLACK, 1)), "exact = predicted")
        .add(
            Key::Mark(kind_mark("stable_confirmed")),
            "stable prediction, stable orbit",
        )
        .add(
            Key::Mark(kind_mark("stable_predicted_orbit_unstable")),
            "stable prediction, unstable orbit",
        )
        .add(
            Key::Mark(kind_mark("saddle")),
            "unstable prediction, saddle at the threshold",
        );
    // Head room above the points, in both panels alike, until the legend fits in the left one.
    const HEAD: [f64; 6] = [1.0, 1.5, 2.0, 2.6, 3.4, 4.5];
    let fit = crate::plots::layout::fit(&left, &legend, HEAD.len(), |a, i| {
        df_error_body(&pts, a, 0, HEAD[i])
    })?;
    let head = HEAD[fit.attempt];
    let none = Legend::new();
    let a = panel!(&left, &legend, 1, |a, _i| df_error_body(&pts, a, 0, head));
    let b = panel!(&right, &none, 1, |a, _i| df_error_body(&pts, a, 1, head));
    Ok(Layout { panels: vec![a, b] })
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
