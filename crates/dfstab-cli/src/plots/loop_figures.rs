//! The figures of `dfstab report --loop FILE`, drawn from a [`LoopReport`] (computed by
//! [`dfstab::loop_report::compute`]; nothing is computed here). Each drawing function takes the
//! library result it draws (a root locus, gain-phase curves, describing-function lines, harmonic
//! balance cases and boundary branches, a run with its exact orbit); [`registry`] adapts the
//! report to them, in page order, as [`super::registry`] does for the paper.

use dfstab::balance::{Branch, Stability};
use dfstab::feedback::{GainStability, LoopCase};
use dfstab::linear::GainLocus;
use dfstab::loop_report::{CyclePoint, CycleRun, DfLine, LoopGainPhase, LoopReport};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::figures::{
    color, font, legend_box, line_key, padded, standard_mesh, tick, Draw, CAPTION, LINE,
};
use super::{Figure, Table};
use crate::common::{enum_name, num, sig};

/// The figures of the loop report, in page order; a figure whose data are absent (no
/// linearisation, no cycle with an exact orbit) is left out.
pub fn registry() -> Vec<Figure<LoopReport>> {
    vec![
        Figure {
            id: "looprl",
            title: "Linear stability in the gain: root locus",
            caption: "Closed-loop roots of the loop closed through the element's small-signal \
                      linearisation (feedback::Loop::linearisation) as the gain grows from 0 \
                      (squares) to the report's largest gain (dots), with the exact stable \
                      intervals and imaginary-axis crossings of the gain in the title and the \
                      legend (Loop::stable_gains: the crossing method of linear on P0 + k P1). \
                      Not drawn for a relay (no small-signal gain).",
            data: |r| root_locus_data(r.root_locus.as_ref()?),
            draw_svg: |r, a| {
                root_locus(
                    r.root_locus.as_ref(),
                    r.linear.as_ref(),
                    &r.summary.gain_name,
                    a,
                )
            },
            draw_png: |r, a| {
                root_locus(
                    r.root_locus.as_ref(),
                    r.linear.as_ref(),
                    &r.summary.gain_name,
                    a,
                )
            },
        },
        Figure {
            id: "loopgp",
            title: "Gain-phase plot of L(jω) with the −1/N loci",
            caption: "|L(jω)| (log axis) against its phase (continuous in ω) at the loop's gain \
                      (black) and at half and twice it (grey), with the loci of −1/N of the \
                      element (nonlinearity::Nonlinearity, every branch; one locus per frequency for \
                      a frequency-dependent element, coloured) over the report's amplitude grid. \
                      A limit cycle is where L(jω) = −1/N at the same ω and amplitude (eq. 27): \
                      the red marks are the exact roots of harmonic balance at the loop's gain \
                      (balance::limit_cycles; filled stable, open unstable).",
            data: |r| gain_phase_data(&r.gain_phase, &r.describing, &r.cycle_points),
            draw_svg: |r, a| {
                gain_phase(
                    &r.gain_phase,
                    &r.describing,
                    &r.cycle_points,
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            },
            draw_png: |r, a| {
                gain_phase(
                    &r.gain_phase,
                    &r.describing,
                    &r.cycle_points,
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            },
        },
        Figure {
            id: "loopbode",
            title: "Bode plot of L(jω)",
            caption: "Gain in dB (top) and phase (bottom) of the linear part L(jω) against the \
                      frequency, at the loop's gain and at half and twice it; for vehicle loops \
                      the bending and slosh resonances and the filters show here.",
            data: |r| bode_data(&r.gain_phase),
            draw_svg: |r, a| bode(&r.gain_phase, &r.summary.gain_name, a),
            draw_png: |r, a| bode(&r.gain_phase, &r.summary.gain_name, a),
        },
        Figure {
            id: "loopdf",
            title: "Describing function of the element",
            caption: "|N| (top) and phase of N (bottom) against the amplitude of the element's \
                      input (log axis), at each frequency of the report (one for a static \
                      element, whose describing function does not depend on ω); every branch \
                      (steady state) of the element at each amplitude: line through the first \
                      branch, small open circles for the others.",
            data: |r| df_data(&r.describing),
            draw_svg: |r, a| df(&r.describing, &r.summary.kind, a),
            draw_png: |r, a| df(&r.describing, &r.summary.kind, a),
        },
        Figure {
            id: "loopcycles",
            title: "Limit cycles against the gain, with the boundaries",
            caption: "Amplitude of e (top) and frequency (bottom) of every limit cycle of \
                      1 + N L = 0 against the gain. Lines: the boundary branches traced by \
                      pseudo-arclength continuation from the linear crossings and from the cycles \
                      the global search finds (Loop::boundaries; solid stable, dashed unstable by \
                      the sign of the harmonic-balance Jacobian); markers: the global search at \
                      each gain of a uniform sweep (Loop::case_in; filled stable, open unstable); \
                      triangles: the linear crossings; the vertical line: the loop's gain.",
            data: |r| {
                cycles_data(
                    &r.sweep,
                    r.boundaries
                        .as_ref()
                        .map(|b| (b.branches.as_slice(), b.linear_crossings.as_slice())),
                    scale(r),
                )
            },
            draw_svg: |r, a| {
                cycles(
                    &r.sweep,
                    r.boundaries
                        .as_ref()
                        .map(|b| (b.branches.as_slice(), b.linear_crossings.as_slice())),
                    scale(r),
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            },
            draw_png: |r, a| {
                cycles(
                    &r.sweep,
                    r.boundaries
                        .as_ref()
                        .map(|b| (b.branches.as_slice(), b.linear_crossings.as_slice())),
                    scale(r),
                    r.summary.gain,
                    &r.summary.gain_name,
                    a,
                )
            },
        },
        Figure {
            id: "loopsim",
            title: "A predicted cycle in the time domain, and its exact orbit",
            caption: "Left: e(t) of the nonlinear loop (time::sim, events at every mode change) \
                      started on the linearised predicted cycle (Loop::cycle_start; for an \
                      unstable prediction, just above the simulated basin threshold), with the \
                      predicted amplitude dashed. Right: the last two periods of the run from a \
                      maximum of e, the exact periodic orbit (time::orbit: Newton on the return \
                      map, with its Floquet multipliers in the legend) over two periods from its \
                      section point, and the describing function's sine A cos ωt.",
            data: |r| sim_data(r.simulation.as_ref()?),
            draw_svg: |r, a| sim(r.simulation.as_ref(), a),
            draw_png: |r, a| sim(r.simulation.as_ref(), a),
        },
    ]
}

/// `beta_l` (rad) for engine loops, 1 otherwise: amplitude = sigma * scale.
fn scale(r: &LoopReport) -> f64 {
    match r.summary.element {
        dfstab::nonlinearity::Element::Engine { beta_limit_deg, .. } => beta_limit_deg.to_radians(),
        _ => 1.0,
    }
}

// ---------------------------------------------------------------------------------------------
// Root locus

/// Data of the root locus: `gain, branch, re, im`.
pub fn root_locus_data(rl: &GainLocus) -> Option<Table> {
    let mut rows = Vec::new();
    for (k, b) in rl.branches.iter().enumerate() {
        for (i, z) in b.iter().enumerate() {
            rows.push(vec![num(rl.gains[i]), k.to_string(), num(z.re), num(z.im)]);
        }
    }
    Some(Table {
        header: vec!["gain", "branch", "re_1_s", "im_1_s"],
        rows,
    })
}

/// The stable intervals as text: `0 < k < 6`, `none`.
fn intervals_text(g: &GainStability) -> String {
    if g.stable.is_empty() {
        return "none".into();
    }
    g.stable
        .iter()
        .map(|iv| match iv.hi {
            Some(h) => format!("{} < {} < {}", sig(iv.lo, 4), g.gain, sig(h, 4)),
            None => format!("{} > {}", g.gain, sig(iv.lo, 4)),
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Root locus in the complex plane, the stable intervals of the gain in the title.
pub fn root_locus<DB: DrawingBackend>(
    rl: Option<&GainLocus>,
    lin: Option<&GainStability>,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let Some(rl) = rl else { return Ok(()) };
    let pts = || {
        rl.branches
            .iter()
            .flatten()
            .chain(rl.start.iter())
            .chain(rl.end.iter())
            .filter(|z| z.re.is_finite() && z.im.is_finite())
    };
    let (x0, x1) = padded(pts().map(|z| z.re), 0.08).unwrap_or((-5.0, 1.0));
    let (y0, y1) = padded(pts().map(|z| z.im), 0.08).unwrap_or((-5.0, 5.0));
    let ym = y0.abs().max(y1.abs()).max(1e-3);
    let x1 = x1.max(0.05 * (x1 - x0));
    let k_max = rl.gains.last().copied().unwrap_or(0.0);
    let stable = lin.map_or_else(|| "-".into(), intervals_text);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Root locus, {gain_name} = 0 … {}; stable: {stable}",
                sig(k_max, 4)
            ),
            font(CAPTION - 4),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, -ym..ym)?;
    standard_mesh(&mut chart, "real part  [1/s]", "imaginary part  [rad/s]")?;
    chart.draw_series(LineSeries::new(
        vec![(0.0, -ym), (0.0, ym)],
        BLACK.stroke_width(2),
    ))?;
    for (k, b) in rl.branches.iter().enumerate() {
        chart.draw_series(LineSeries::new(
            b.iter().map(|z| (z.re, z.im)),
            color(k).stroke_width(LINE),
        ))?;
    }
    chart
        .draw_series(rl.branches.iter().enumerate().filter_map(|(k, b)| {
            b.last()
                .map(|z| Circle::new((z.re, z.im), 6, color(k).filled()))
        }))?
        .label(format!("{gain_name} = {}", sig(k_max, 4)))
        .legend(|(x, y)| Circle::new((x + 12, y), 6, BLACK.filled()));
    chart
        .draw_series(rl.start.iter().map(|z| {
            EmptyElement::at((z.re, z.im))
                + Rectangle::new([(-6, -6), (6, 6)], BLACK.stroke_width(2))
        }))?
        .label(format!("{gain_name} = 0"))
        .legend(|(x, y)| Rectangle::new([(x + 6, y - 6), (x + 18, y + 6)], BLACK.stroke_width(2)));
    if let Some(g) = lin {
        let text = g
            .crossings
            .iter()
            .map(|c| format!("{} (ω = {})", sig(c.a1, 4), sig(c.w, 4)))
            .collect::<Vec<_>>()
            .join(", ");
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
            .label(format!(
                "crossings at {gain_name} = {}",
                if text.is_empty() { "none".into() } else { text }
            ))
            .legend(|(x, y)| {
                PathElement::new(
                    vec![(x + 12, y - 7), (x + 12, y + 7)],
                    BLACK.stroke_width(2),
                )
            });
    }
    legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Gain-phase plot with the -1/N loci

/// Data of the gain-phase plot: `L(jw)` per gain, the `-1/N` points per frequency, the cycles.
pub fn gain_phase_data(
    gp: &[LoopGainPhase],
    dfl: &[DfLine],
    cycles: &[CyclePoint],
) -> Option<Table> {
    let mut rows = Vec::new();
    for c in gp {
        for p in &c.points {
            rows.push(vec![
                "L".into(),
                num(c.gain),
                num(p.w),
                String::new(),
                num(p.mag),
                num(p.phase_deg),
                String::new(),
            ]);
        }
    }
    for l in dfl {
        // N = 0 (a dead zone below its breakpoint) has no -1/N
        for (p, (inv_mag, inv_phase_deg)) in
            l.points.iter().filter_map(|p| Some((p, p.critical()?)))
        {
            rows.push(vec![
                "minus_inv_N".into(),
                String::new(),
                num(l.w),
                num(p.amplitude),
                num(inv_mag),
                num(inv_phase_deg),
                p.value.branch.to_string(),
            ]);
        }
    }
    for c in cycles {
        rows.push(vec![
            "limit_cycle".into(),
            String::new(),
            num(c.w),
            num(c.amplitude),
            num(c.mag),
            num(c.phase_deg),
            format!("{} {}", enum_name(c.stability), c.branch),
        ]);
    }
    Some(Table {
        header: vec![
            "kind",
            "gain",
            "w_rad_s",
            "amplitude",
            "mag",
            "phase_deg",
            "branch",
        ],
        rows,
    })
}

/// `|L|` and `|1/N|` (log axis) against phase; `-1/N` moved to the sheet of the drawn `L`.
pub fn gain_phase<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    dfl: &[DfLine],
    cycles: &[CyclePoint],
    gain: f64,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let main = gp
        .iter()
        .min_by(|a, b| (a.gain - gain).abs().total_cmp(&(b.gain - gain).abs()));
    let Some(main) = main else { return Ok(()) };
    let ok = |m: f64| m > 0.0 && m.is_finite();
    let (x0, x1) = padded(
        main.points
            .iter()
            .filter(|p| ok(p.mag))
            .map(|p| p.phase_deg),
        0.06,
    )
    .unwrap_or((-270.0, -90.0));
    let xc = 0.5 * (x0 + x1);
    let sheet = |ph: f64| ph + 360.0 * ((xc - ph) / 360.0).round();
    // Magnitudes: the -1/N loci and the cycles set the range, widened to a decade of L.
    let mags: Vec<f64> = dfl
        .iter()
        .flat_map(|l| l.points.iter().filter_map(|p| Some(p.critical()?.0)))
        .chain(cycles.iter().map(|c| c.mag))
        .filter(|m| ok(*m))
        .collect();
    let (lo, hi) = mags
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &m| (a.min(m), b.max(m)));
    let (m0, m1) = if lo < hi {
        ((lo / 10.0).max(hi * 1e-8), hi * 10.0)
    } else {
        (1e-3, 1e3)
    };
    let inside = |(x, y): (f64, f64)| x >= x0 && x <= x1 && y >= m0 && y <= m1;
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
            format!("L(jω) and −1/N, {gain_name} = {}", sig(gain, 5)),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(x0..x1, (m0..m1).log_scale())?;
    standard_mesh(&mut chart, "phase  [deg]", "|L| and |1/N|  (log scale)")?;
    let grey = RGBColor(150, 150, 150);
    for c in gp.iter().filter(|c| !std::ptr::eq(*c, main)) {
        for run in runs(c.points.iter().map(|p| (p.phase_deg, p.mag)).collect()) {
            chart.draw_series(LineSeries::new(run, grey.stroke_width(1)))?;
        }
    }
    for (i, l) in dfl.iter().enumerate() {
        let col = color(i + 1);
        let pts: Vec<(f64, f64)> = l
            .points
            .iter()
            .filter_map(|p| p.critical())
            .map(|(m, ph)| (sheet(ph), m))
            .collect();
        let inside_pts: Vec<(f64, f64)> = pts.iter().copied().filter(|p| inside(*p)).collect();
        let s = chart.draw_series(inside_pts.iter().map(|&p| Circle::new(p, 2, col.filled())))?;
        s.label(if dfl.len() > 1 {
            format!("−1/N at ω = {} rad/s", sig(l.w, 3))
        } else {
            "−1/N (independent of ω)".to_string()
        })
        .legend(move |(x, y)| Circle::new((x + 12, y), 3, col.filled()));
    }
    let mut first = true;
    for run in runs(main.points.iter().map(|p| (p.phase_deg, p.mag)).collect()) {
        let s = chart.draw_series(LineSeries::new(run, BLACK.stroke_width(3)))?;
        if first {
            first = false;
            s.label(format!(
                "L(jω), {gain_name} = {} (grey: ×0.5, ×2)",
                sig(gain, 5)
            ))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(3)));
        }
    }
    let red = RGBColor(200, 20, 20);
    for c in cycles {
        if !inside((c.phase_deg, c.mag)) {
            continue;
        }
        let stable = c.stability == Stability::Stable;
        let style = if stable {
            red.filled()
        } else {
            red.stroke_width(3)
        };
        chart.draw_series(std::iter::once(
            EmptyElement::at((c.phase_deg, c.mag))
                + Circle::new((0, 0), 9, style)
                + Text::new(
                    format!("A = {}, ω = {}", sig(c.amplitude, 3), sig(c.w, 3)),
                    (12, -4),
                    font(16).color(&red).pos(Pos::new(HPos::Left, VPos::Bottom)),
                ),
        ))?;
    }
    chart
        .draw_series(std::iter::empty::<Circle<(f64, f64), u32>>())?
        .label("limit cycle: filled stable, open unstable")
        .legend(move |(x, y)| Circle::new((x + 12, y), 6, red.filled()));
    legend_box(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Bode plot

/// Data of the Bode plot: `gain, w, mag, dB, phase`.
pub fn bode_data(gp: &[LoopGainPhase]) -> Option<Table> {
    let rows = gp
        .iter()
        .flat_map(|c| {
            c.points.iter().map(move |p| {
                vec![
                    num(c.gain),
                    num(p.w),
                    num(p.mag),
                    num(p.mag_db),
                    num(p.phase_deg),
                ]
            })
        })
        .collect();
    Some(Table {
        header: vec!["gain", "w_rad_s", "mag", "mag_db", "phase_deg"],
        rows,
    })
}

/// Gain (dB, top) and phase (bottom) against `w` (log axis), one colour per gain.
pub fn bode<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Draw
where
    DB::ErrorType: 'static,
{
    let all = || gp.iter().flat_map(|c| c.points.iter());
    let (w0, w1) = all()
        .map(|p| p.w)
        .fold((f64::INFINITY, 0.0f64), |(a, b), w| (a.min(w), b.max(w)));
    if w0.is_nan() || w1.is_nan() || w0 >= w1 {
        return Ok(());
    }
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    for (k, area) in [top, bottom].iter().enumerate() {
        let y = |p: &dfstab::linear::GainPhasePoint| if k == 0 { p.mag_db } else { p.phase_deg };
        let (y0, y1) = padded(all().map(y), 0.05).unwrap_or((-1.0, 1.0));
        let mut chart = ChartBuilder::on(area)
            .caption(
                if k == 0 {
                    "Bode plot of L(jω): gain"
                } else {
                    "phase"
                },
                font(CAPTION - 4),
            )
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((w0..w1).log_scale(), y0..y1)?;
        standard_mesh(
            &mut chart,
            "frequency ω  [rad/s]",
            if k == 0 { "gain  [dB]" } else { "phase  [deg]" },
        )?;
        for (i, c) in gp.iter().enumerate() {
            let col = color(i);
            let s = chart.draw_series(LineSeries::new(
                c.points
                    .iter()
                    .filter(|p| y(p).is_finite())
                    .map(|p| (p.w, y(p))),
                col.stroke_width(LINE),
            ))?;
            if k == 0 {
                s.label(format!("{gain_name} = {}", sig(c.gain, 4)))
                    .legend(line_key(col));
            }
        }
        if k == 0 {
            legend_box(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
    }
    Ok(())
}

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
