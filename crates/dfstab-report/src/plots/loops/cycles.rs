//! The nonlinear figures of a loop's report: the element's describing function, the limit cycles
//! against the gain with the boundary branches, and a predicted cycle in the time domain with its
//! exact orbit. They draw the library's results; nothing is computed here.

use dfstab::balance::{Branch, Stability};
use dfstab::feedback::LoopCase;
use dfstab::loop_report::{CycleRun, DfLine};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::{enum_name, num, sig};
use crate::plots::style::{
    color, font, legend_box, line_key, padded, standard_mesh, tick, Draw, CAPTION, LINE,
};
use crate::plots::Table;

// ---------------------------------------------------------------------------------------------
// Describing function

/// Data of the describing-function figure: every point of every line.
pub fn df_data(dfl: &[DfLine]) -> Option<Table> {
    let rows = dfl
        .iter()
        .flat_map(|l| {
            l.points.iter().map(|p| {
                vec![
                    num(p.w),
                    num(p.amplitude),
                    num(p.sigma),
                    p.value.branch.to_string(),
                    p.value.attracting.to_string(),
                    num(p.value.n.re),
                    num(p.value.n.im),
                    num(p.value.n_mag()),
                    num(p.value.n_phase_deg()),
                ]
            })
        })
        .collect();
    Some(Table {
        header: vec![
            "w_rad_s",
            "amplitude",
            "sigma",
            "branch",
            "attracting",
            "n_re",
            "n_im",
            "n_mag",
            "n_phase_deg",
        ],
        rows,
    })
}

/// `|N|` (top) and its phase (bottom) against the amplitude (log axis), one colour per frequency.
pub fn df<DB: DrawingBackend>(dfl: &[DfLine], kind: &str, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let all = || dfl.iter().flat_map(|l| l.points.iter());
    let (a0, a1) = all()
        .map(|p| p.amplitude)
        .filter(|a| *a > 0.0 && a.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    if a0.is_nan() || a1.is_nan() || a0 >= a1 {
        return Ok(());
    }
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    for (k, area) in [top, bottom].iter().enumerate() {
        let y = |p: &dfstab::loop_report::DfSample| {
            if k == 0 {
                p.value.n_mag()
            } else {
                p.value.n_phase_deg()
            }
        };
        let (y0, y1) = padded(all().map(y), 0.06).unwrap_or((-1.0, 1.0));
        let mut chart = ChartBuilder::on(area)
            .caption(
                if k == 0 {
                    format!("Describing function of the {kind}: |N|")
                } else {
                    "phase of N".to_string()
                },
                font(CAPTION - 4),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((a0..a1).log_scale(), y0..y1)?;
        standard_mesh(
            &mut chart,
            "amplitude of the element's input",
            if k == 0 { "|N|" } else { "phase  [deg]" },
        )?;
        for (i, l) in dfl.iter().enumerate() {
            let col = color(i);
            // The first branch at each amplitude, as a line; the others as circles.
            let mut first: Vec<(f64, f64)> = Vec::new();
            let mut others: Vec<(f64, f64)> = Vec::new();
            let mut last_a = f64::NAN;
            for p in &l.points {
                let xy = (p.amplitude, y(p));
                if p.amplitude.to_bits() == last_a.to_bits() {
                    others.push(xy);
                } else {
                    first.push(xy);
                    last_a = p.amplitude;
                }
            }
            let s = chart.draw_series(LineSeries::new(first, col.stroke_width(LINE)))?;
            if k == 0 {
                s.label(if dfl.len() > 1 {
                    format!("ω = {} rad/s", sig(l.w, 3))
                } else {
                    "N (independent of ω)".to_string()
                })
                .legend(line_key(col));
            }
            chart.draw_series(
                others
                    .into_iter()
                    .map(|p| Circle::new(p, 3, col.stroke_width(1))),
            )?;
        }
        if k == 0 {
            legend_box(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Limit cycles against the gain

/// Data of the limit-cycle figure: the sweep's cycles, the boundary points, the linear crossings.
pub fn cycles_data(
    sweep: &[LoopCase],
    bounds: Option<(&[Branch], &[f64])>,
    scale: f64,
) -> Option<Table> {
    let mut rows = Vec::new();
    for c in sweep {
        for l in &c.limit_cycles.cycles {
            rows.push(vec![
                "sweep".into(),
                num(c.gain),
                num(l.sigma * scale),
                num(l.w),
                enum_name(l.stability),
                l.branch.to_string(),
            ]);
        }
    }
    if let Some((branches, linear)) = bounds {
        for (i, b) in branches.iter().enumerate() {
            for p in &b.points {
                rows.push(vec![
                    format!("boundary_{i}"),
                    num(p.a1),
                    num(p.sigma * scale),
                    num(p.w),
                    enum_name(p.stability),
                    p.branch.to_string(),
                ]);
            }
        }
        for &k in linear {
            rows.push(vec![
                "linear".into(),
                num(k),
                "0".into(),
                String::new(),
                String::new(),
                String::new(),
            ]);
        }
    }
    Some(Table {
        header: vec![
            "kind",
            "gain",
            "amplitude",
            "w_rad_s",
            "stability",
            "df_branch",
        ],
        rows,
    })
}

/// Runs of one stability along a branch as `(gain, value)`; the point where it changes belongs
/// to both runs.
fn runs_by_stability(
    pts: &[dfstab::balance::CurvePoint],
    y: impl Fn(&dfstab::balance::CurvePoint) -> f64,
) -> Vec<(bool, Vec<(f64, f64)>)> {
    let mut out: Vec<(bool, Vec<(f64, f64)>)> = Vec::new();
    for p in pts {
        let xy = (p.a1, y(p));
        let stable = match p.stability {
            Stability::Stable => true,
            Stability::Unstable => false,
            Stability::Indeterminate => out.last().is_none_or(|r| r.0),
        };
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

/// Amplitude (top) and frequency (bottom) of the limit cycles against the gain.
pub fn cycles<DB: DrawingBackend>(
    sweep: &[LoopCase],
    bounds: Option<(&[Branch], &[f64])>,
    scale: f64,
    gain: f64,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let x1 = sweep.last().map_or(1.0, |c| c.gain).max(gain * 1.05);
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    for (k, area) in [top, bottom].iter().enumerate() {
        let val = |sigma: f64, w: f64| if k == 0 { sigma * scale } else { w };
        let sweep_pts = sweep.iter().flat_map(|c| {
            c.limit_cycles
                .cycles
                .iter()
                .map(move |l| (c.gain, val(l.sigma, l.w), l.stability == Stability::Stable))
        });
        let branch_pts = bounds
            .into_iter()
            .flat_map(|(b, _)| b.iter())
            .flat_map(|b| b.points.iter())
            .filter(|p| p.a1 <= x1)
            .map(|p| val(p.sigma, p.w));
        let top_v = sweep_pts
            .clone()
            .map(|p| p.1)
            .chain(branch_pts)
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let y1 = if top_v > 0.0 { top_v * 1.15 } else { 1.0 };
        let mut chart = ChartBuilder::on(area)
            .caption(
                if k == 0 {
                    "Limit cycles: amplitude of e"
                } else {
                    "frequency"
                },
                font(CAPTION - 4),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(0.0..x1, -0.03 * y1..y1)?;
        standard_mesh(
            &mut chart,
            format!("gain {gain_name}"),
            if k == 0 { "amplitude" } else { "ω  [rad/s]" },
        )?;
        chart.draw_series(DashedLineSeries::new(
            vec![(gain, -0.03 * y1), (gain, y1)],
            6,
            4,
            RGBColor(120, 120, 120).stroke_width(1),
        ))?;
        if let Some((branches, linear)) = bounds {
            let mut labelled = [false, false];
            for (i, b) in branches.iter().enumerate() {
                let col = color(i);
                for (stable, run) in runs_by_stability(&b.points, |p| val(p.sigma, p.w)) {
                    let run: Vec<(f64, f64)> = run.into_iter().filter(|p| p.0 <= x1).collect();
                    if run.len() < 2 {
                        continue;
                    }
                    let s = if stable {
                        chart.draw_series(LineSeries::new(run, col.stroke_width(LINE)))?
                    } else {
                        chart.draw_series(DashedLineSeries::new(
                            run,
                            8,
                            6,
                            col.stroke_width(LINE),
                        ))?
                    };
                    let j = usize::from(!stable);
                    if k == 0 && !labelled[j] {
                        labelled[j] = true;
                        let grey = RGBColor(90, 90, 90);
                        s.label(if stable {
                            "boundary branches (one colour each), solid: stable"
                        } else {
                            "dashed: unstable"
                        })
                        .legend(move |(x, y)| {
                            if stable {
                                EmptyElement::at((x, y))
                                    + PathElement::new(
                                        vec![(0, 0), (12, 0)],
                                        grey.stroke_width(LINE),
                                    )
                                    + PathElement::new(
                                        vec![(12, 0), (24, 0)],
                                        grey.stroke_width(LINE),
                                    )
                            } else {
                                EmptyElement::at((x, y))
                                    + PathElement::new(
                                        vec![(0, 0), (8, 0)],
                                        grey.stroke_width(LINE),
                                    )
                                    + PathElement::new(
                                        vec![(14, 0), (24, 0)],
                                        grey.stroke_width(LINE),
                                    )
                            }
                        });
                    }
                }
            }
            if k == 0 {
                chart
                    .draw_series(
                        linear
                            .iter()
                            .filter(|&&a| a <= x1)
                            .map(|&a| TriangleMarker::new((a, 0.0), 8, BLACK.filled())),
                    )?
                    .label("linear crossing")
                    .legend(|(x, y)| TriangleMarker::new((x + 12, y), 7, BLACK.filled()));
            }
        }
        let s = chart.draw_series(sweep_pts.map(|(g, v, stable)| {
            let style = if stable {
                BLACK.filled()
            } else {
                BLACK.stroke_width(2)
            };
            Circle::new((g, v), 4, style)
        }))?;
        if k == 0 {
            s.label("harmonic balance at each gain (filled stable)")
                .legend(|(x, y)| Circle::new((x + 12, y), 4, BLACK.filled()));
            legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// The run and the exact orbit

/// Data of the time-domain figure: the run, its last two periods, the exact orbit.
pub fn sim_data(c: &CycleRun) -> Option<Table> {
    let mut rows = Vec::new();
    for (kind, pts) in [
        ("run", &c.run),
        ("run_tail", &c.run_tail),
        ("orbit", &c.orbit_samples),
    ] {
        for &(t, e, u) in pts {
            rows.push(vec![kind.to_string(), num(t), num(e), num(u)]);
        }
    }
    Some(Table {
        header: vec!["kind", "t_s", "e", "u"],
        rows,
    })
}

/// Left: `e(t)` of the whole run; right: its last two periods, the exact orbit and the DF sine.
pub fn sim<DB: DrawingBackend>(c: Option<&CycleRun>, root: &DrawingArea<DB, Shift>) -> Draw
where
    DB::ErrorType: 'static,
{
    let Some(c) = c else { return Ok(()) };
    let (left, right) = root.split_horizontally(root.dim_in_pixel().0 / 2);
    let (a_pred, w_pred) = c.predicted;
    // Left panel.
    let t1 = c.run.last().map_or(1.0, |p| p.0).max(1e-9);
    let emax = c
        .run
        .iter()
        .map(|p| p.1.abs())
        .filter(|v| v.is_finite())
        .fold(a_pred, f64::max)
        * 1.15;
    let mut chart = ChartBuilder::on(&left)
        .caption(
            format!(
                "Run from the {} prediction",
                if c.predicted_stable {
                    "stable"
                } else {
                    "unstable"
                }
            ),
            font(20),
        )
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, -emax..emax)?;
    standard_mesh(&mut chart, "time t  [s]", "e(t)")?;
    chart
        .draw_series(LineSeries::new(
            c.run.iter().map(|p| (p.0, p.1)),
            color(0).stroke_width(1),
        ))?
        .label("simulated e(t)")
        .legend(line_key(color(0)));
    let red = RGBColor(200, 30, 30);
    for s in [1.0, -1.0] {
        let l = chart.draw_series(DashedLineSeries::new(
            vec![(0.0, s * a_pred), (t1, s * a_pred)],
            8,
            5,
            red.stroke_width(2),
        ))?;
        if s > 0.0 {
            l.label(format!("predicted amplitude {}", sig(a_pred, 4)))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], red.stroke_width(2))
                });
        }
    }
    legend_box(&mut chart, SeriesLabelPosition::LowerRight)?;
    // Right panel.
    let pts = c.run_tail.iter().chain(c.orbit_samples.iter());
    let tr = pts
        .clone()
        .map(|p| p.0)
        .fold(2.0 * std::f64::consts::TAU / w_pred, f64::max);
    let er = pts
        .map(|p| p.1.abs())
        .filter(|v| v.is_finite())
        .fold(a_pred, f64::max)
        * 1.3;
    let mut chart = ChartBuilder::on(&right)
        .caption("Two periods: run, exact orbit, DF sine", font(20))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..tr, -er..er)?;
    standard_mesh(&mut chart, "time from a maximum of e  [s]", "e")?;
    let n = 400;
    let sine: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = tr * i as f64 / n as f64;
            (t, a_pred * (w_pred * t).cos())
        })
        .collect();
    let grey = RGBColor(120, 120, 120);
    chart
        .draw_series(DashedLineSeries::new(sine, 6, 5, grey.stroke_width(2)))?
        .label(format!(
            "DF: {} cos({} t)",
            sig(a_pred, 4),
            tick(&((w_pred * 1e4).round() / 1e4))
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(2)));
    if !c.run_tail.is_empty() {
        chart
            .draw_series(LineSeries::new(
                c.run_tail.iter().map(|p| (p.0, p.1)),
                color(0).stroke_width(LINE + 2),
            ))?
            .label("run, last two periods")
            .legend(line_key(color(0)));
    }
    if let Some(o) = &c.orbit {
        let col = color(1);
        chart
            .draw_series(DashedLineSeries::new(
                c.orbit_samples.iter().map(|p| (p.0, p.1)),
                8,
                4,
                col.stroke_width(LINE),
            ))?
            .label(format!(
                "exact orbit A = {}, ω = {}: {}, |μ| = {}",
                sig(o.amplitude, 4),
                sig(o.w, 4),
                enum_name(o.stability),
                sig(o.spectral_radius, 3)
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(LINE))
            });
    }
    legend_box(&mut chart, SeriesLabelPosition::LowerLeft)?;
    Ok(())
}
