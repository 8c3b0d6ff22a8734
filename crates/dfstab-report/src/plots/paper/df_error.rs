//! How far the describing function is off: the predicted limit cycles of the checkpoints against
//! their exact periodic orbits, relative error in `sigma` and `w` on log axes. It draws the
//! checkpoints of a [`dfstab::paper::Results`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::num;
use crate::plots::style::{
    font, legend_box, line_key, tick, Draw, AXIS_DESC, GRID, GRID_BOLD, TICKS,
};
use crate::plots::Table;
use dfstab::paper::Checkpoint;

// ---------------------------------------------------------------------------------------------
// How far the describing function is off: predicted against exact orbits

/// The checkpoints with an exact orbit: `(checkpoint, orbit)`.
fn orbit_checkpoints(cps: &[Checkpoint]) -> Vec<(&Checkpoint, &dfstab::time::orbit::LoopOrbit)> {
    cps.iter()
        .filter_map(|c| Some((c, c.row.row.orbit.as_ref()?)))
        .collect()
}

/// The three kinds of point of the DF-error figure: stable prediction and stable orbit, stable
/// prediction and unstable orbit, unstable prediction and its saddle.
fn orbit_kind(c: &Checkpoint, o: &dfstab::time::orbit::LoopOrbit) -> &'static str {
    use dfstab::time::orbit::OrbitStability;
    match (c.row.row.predicted_stable, o.stability) {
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
            let v = &c.row.row;
            vec![
                num(c.xi),
                num(c.a0),
                num(c.wn),
                num(v.gain),
                if v.predicted_stable {
                    "stable"
                } else {
                    "unstable"
                }
                .into(),
                num(v.predicted_ratio()),
                num(v.predicted_w),
                num(o.sigma().unwrap_or(f64::NAN)),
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

/// The DF-error figure: exact-orbit `sigma` (left) and `w` (right) against the harmonic-balance
/// prediction, on log axes, with the diagonal.
pub fn df_error<DB: DrawingBackend>(cps: &[Checkpoint], root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let pts = orbit_checkpoints(cps);
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let green = RGBColor(30, 140, 60);
    let red = RGBColor(200, 40, 30);
    let blue = RGBColor(40, 90, 180);
    let panels = [
        (&left, "σ predicted", "σ of the exact orbit"),
        (
            &right,
            "ω predicted  [rad/s]",
            "ω of the exact orbit  [rad/s]",
        ),
    ];
    for (k, (area, xd, yd)) in panels.iter().enumerate() {
        let val = |c: &Checkpoint, o: &dfstab::time::orbit::LoopOrbit| {
            let v = &c.row.row;
            if k == 0 {
                (v.predicted_ratio(), o.sigma().unwrap_or(f64::NAN))
            } else {
                (v.predicted_w, o.w)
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
            .build_cartesian_2d(lo.log10()..hi.log10(), lo.log10()..hi.log10())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .x_desc(*xd)
            .y_desc(*yd)
            .axis_desc_style(font(AXIS_DESC))
            .draw()?;
        let (l0, l1) = (lo.log10(), hi.log10());
        for t in log_ticks(lo, hi) {
            let major = (t - t.round()).abs() < 1e-12;
            let style = if major { GRID_BOLD } else { GRID };
            chart.draw_series(LineSeries::new([(t, l0), (t, l1)], style.stroke_width(1)))?;
            chart.draw_series(LineSeries::new([(l0, t), (l1, t)], style.stroke_width(1)))?;
            let label = tick(&10f64.powf(t));
            // Backend coordinates are those of the whole figure: the labels go on `root`.
            let (px, py) = chart.backend_coord(&(t, l0));
            root.draw(&Text::new(
                label.clone(),
                (px, py + 8),
                font(TICKS).pos(Pos::new(HPos::Center, VPos::Top)),
            ))?;
            let (qx, qy) = chart.backend_coord(&(l0, t));
            root.draw(&Text::new(
                label,
                (qx - 8, qy),
                font(TICKS).pos(Pos::new(HPos::Right, VPos::Center)),
            ))?;
        }
        let (lo, hi) = (lo.log10(), hi.log10());
        chart
            .draw_series(LineSeries::new([(lo, lo), (hi, hi)], BLACK.stroke_width(1)))?
            .label("exact = predicted")
            .legend(line_key(BLACK));
        for (c, o) in &pts {
            let (x, y) = val(c, o);
            let (x, y) = (x.log10(), y.log10());
            let e: DynElement<DB, (f64, f64)> = match orbit_kind(c, o) {
                "stable_confirmed" => Circle::new((x, y), 5, green.filled()).into_dyn(),
                "stable_predicted_orbit_unstable" => {
                    Circle::new((x, y), 6, red.stroke_width(2)).into_dyn()
                }
                _ => Cross::new((x, y), 6, blue.stroke_width(2)).into_dyn(),
            };
            chart.draw_series(std::iter::once(e))?;
        }
        if k == 0 {
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("stable prediction, stable orbit")
                .legend(move |(x, y)| Circle::new((x + 12, y), 5, green.filled()));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("stable prediction, unstable orbit")
                .legend(move |(x, y)| Circle::new((x + 12, y), 6, red.stroke_width(2)));
            chart
                .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
                .label("unstable prediction, saddle at the threshold")
                .legend(move |(x, y)| Cross::new((x + 12, y), 6, blue.stroke_width(2)));
            legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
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
