//! The rate-limit figure of a loop's report (issue 24 item 6): the limit cycles against the
//! gain without and with the loop's rate limiter, by describing function (the boundary
//! branches), and the exact periodic orbits of the loop with it
//! ([`dfstab::loop_report::rate_limit`]). Nothing is computed here.

use dfstab::balance::Branch;
use dfstab::loop_report::RateLimitSection;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::cycles::draw_branch;
use crate::format::{enum_name, num, sig};
use crate::plots::layout::{plot_rect, Body, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape};
use crate::plots::style::{branch_stroke, panel_chart};
use crate::plots::{DrawError, Drawn, Table};

const WITHOUT: RGBColor = RGBColor(120, 120, 120);
const WITH: RGBColor = RGBColor(31, 119, 180);
const EXACT: RGBColor = RGBColor(214, 39, 40);

fn exact_mark() -> Mark {
    Mark::filled(Shape::Diamond, 6, EXACT)
}

/// Data of the figure: every point of both sets of branches and every exact orbit.
pub fn rate_data(s: &RateLimitSection, with: &[Branch], scale: f64) -> Option<Table> {
    let mut rows = Vec::new();
    for (kind, set) in [
        ("without_limit", &s.without_limit[..]),
        ("with_limit", with),
    ] {
        for (i, b) in set.iter().enumerate() {
            for p in &b.points {
                rows.push(vec![
                    format!("{kind}_{i}"),
                    num(p.a1),
                    num(p.sigma * scale),
                    num(p.w),
                    enum_name(p.stability),
                ]);
            }
        }
    }
    for p in &s.points {
        if let Some(o) = &p.orbit {
            rows.push(vec![
                "exact_orbit".into(),
                num(p.gain),
                num(o.amplitude),
                num(o.w),
                enum_name(o.stability),
            ]);
        }
    }
    Some(Table {
        header: vec!["kind", "gain", "amplitude", "w_rad_s", "stability"],
        rows,
    })
}

/// One panel (`k` 0: amplitude, 1: frequency).
fn rate_body<DB: DrawingBackend>(
    s: &RateLimitSection,
    with: &[Branch],
    scale: f64,
    (gain_name, x1, vehicle): (&str, f64, bool),
    k: usize,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let val = |sigma: f64, w: f64| if k == 0 { sigma * scale } else { w };
    let exact: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter_map(|p| {
            let o = p.orbit.as_ref()?;
            Some((p.gain, if k == 0 { o.amplitude } else { o.w }))
        })
        .collect();
    let top = s
        .without_limit
        .iter()
        .chain(with)
        .flat_map(|b| b.points.iter())
        .filter(|p| p.a1 <= x1)
        .map(|p| val(p.sigma, p.w))
        .chain(exact.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let y1 = if top > 0.0 { top * head } else { 1.0 };
    let mut chart = panel_chart(
        area,
        if k == 0 {
            "Limit cycles with and without the rate limit: amplitude of e"
        } else {
            "frequency"
        },
        (0.0..x1, 0.0..y1),
        format!("gain {gain_name}"),
        if k == 0 && vehicle {
            "amplitude of βc  [rad]"
        } else if k == 0 {
            "amplitude of e"
        } else {
            "ω  [rad/s]"
        },
    )?;
    for (col, set) in [(WITHOUT, &s.without_limit[..]), (WITH, with)] {
        for b in set {
            draw_branch(&mut chart, b, col, |p| val(p.sigma, p.w), x1)?;
        }
    }
    chart.draw_series(exact.iter().map(|&p| exact_mark().at(p)))?;
    Ok(Body::new(plot_rect(&chart, area)))
}

/// Amplitude (top) and frequency (bottom) against the gain: the branches without the rate limit
/// (grey) and with it (blue), solid stable, dashed unstable; the exact orbits with the limit
/// (red diamonds). A vehicle's rate (rad/s of the command) is shown in deg/s.
pub fn rate<DB: DrawingBackend>(
    s: &RateLimitSection,
    with: &[Branch],
    scale: f64,
    (gain_name, vehicle): (&str, bool),
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let x1 = s
        .without_limit
        .iter()
        .chain(with)
        .flat_map(|b| b.points.iter().map(|p| p.a1))
        .chain(s.points.iter().map(|p| p.gain))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.05;
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let mut legend = Legend::new().columns(&[1, 2]);
    legend.add(
        Key::Line(branch_stroke(WITHOUT, true)),
        format!("describing function, {} (no rate limit)", s.without_kind),
    );
    legend.add(
        Key::Line(branch_stroke(WITH, true)),
        if vehicle {
            format!(
                "describing function, rate limit {} deg/s",
                sig(s.rate.to_degrees(), 4)
            )
        } else {
            format!("describing function, rate limit {}/s", sig(s.rate, 4))
        },
    );
    legend.add(Key::Line(branch_stroke(WITH, false)), "dashed: unstable");
    if s.points.iter().any(|p| p.orbit.is_some()) {
        legend.add(Key::Mark(exact_mark()), "exact orbit with the rate limit");
    }
    let none = Legend::new();
    const HEAD: [f64; 5] = [1.15, 1.35, 1.6, 1.9, 2.3];
    let t = panel!(&top, &legend, HEAD.len(), |a, i| {
        rate_body(s, with, scale, (gain_name, x1, vehicle), 0, a, HEAD[i])
    });
    let b = panel!(&bottom, &none, 1, |a, _i| {
        rate_body(s, with, scale, (gain_name, x1, vehicle), 1, a, 1.15)
    });
    Ok(Layout { panels: vec![t, b] })
}
