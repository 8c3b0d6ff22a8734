//! The linear figures of a loop's report: the root locus of the linearised loop in the gain, the
//! gain-phase plot of `L(jw)` with the `-1/N` loci of the element, and the Bode plot of `L(jw)`.
//! They draw the library's results; nothing is computed here.

use dfstab::balance::Stability;
use dfstab::feedback::GainStability;
use dfstab::linear::GainLocus;
use dfstab::loop_report::{CyclePoint, DfLine, LoopGainPhase};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::format::{enum_name, num, sig};
use crate::plots::style::{
    color, font, legend_box, line_key, padded, standard_mesh, Draw, CAPTION, LINE,
};
use crate::plots::Table;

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
