//! The linear figures of a loop's report: the root locus of the linearised loop in the gain, the
//! gain-phase plot of `L(jw)` with the `-1/N` loci of the element, and the Bode plot of `L(jw)`.
//! They draw the library's results; nothing is computed here.

use dfstab::balance::Stability;
use dfstab::feedback::GainStability;
use dfstab::linear::GainLocus;
use dfstab::loop_report::{CyclePoint, DfLine, LoopGainPhase};
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::{enum_name, num, sig};
use crate::plots::layout::{pixel, plot_rect, Body, Label, Layout};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{
    color, font, locus_marks, padded, panel_chart, standard_mesh, CAPTION, LINE,
};
use crate::plots::{DrawError, Drawn, Table};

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

/// The root locus without its legend, `head` room (a share of the height) above the roots.
fn root_locus_body<DB: DrawingBackend>(
    rl: &GainLocus,
    lin: Option<&GainStability>,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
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
    let ym = y0.abs().max(y1.abs()).max(1e-3) * (1.0 + head);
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
    Stroke::solid(BLACK, 2).draw(&mut chart, vec![(0.0, -ym), (0.0, ym)])?;
    for (k, b) in rl.branches.iter().enumerate() {
        Stroke::solid(color(k), LINE).draw(&mut chart, b.iter().map(|z| (z.re, z.im)).collect())?;
    }
    chart.draw_series(
        rl.branches
            .iter()
            .enumerate()
            .filter_map(|(k, b)| b.last().map(|z| locus_marks(color(k))[0].at((z.re, z.im)))),
    )?;
    let [_, start, _] = locus_marks(BLACK);
    chart.draw_series(rl.start.iter().map(|z| start.at((z.re, z.im))))?;
    Ok(Body::new(plot_rect(&chart, root)))
}

/// Root locus in the complex plane, the stable intervals of the gain in the title, the
/// imaginary-axis crossings in the legend.
pub fn root_locus<DB: DrawingBackend>(
    rl: Option<&GainLocus>,
    lin: Option<&GainStability>,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let Some(rl) = rl else {
        return Ok(Layout::default());
    };
    let k_max = rl.gains.last().copied().unwrap_or(0.0);
    let [last, start, _] = locus_marks(BLACK);
    let mut legend = Legend::new();
    legend
        .add(Key::Mark(last), format!("{gain_name} = {}", sig(k_max, 4)))
        .add(Key::Mark(start), format!("{gain_name} = 0"));
    if let Some(g) = lin {
        let text = g
            .crossings
            .iter()
            .map(|c| format!("{} (ω = {})", sig(c.a1, 4), sig(c.w, 4)))
            .collect::<Vec<_>>()
            .join(", ");
        legend.add(
            Key::Line(Stroke::solid(BLACK, 2)),
            format!(
                "imaginary axis; crossed at {gain_name} = {}",
                if text.is_empty() { "none".into() } else { text }
            ),
        );
    }
    const HEAD: [f64; 4] = [0.0, 0.15, 0.3, 0.5];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        root_locus_body(rl, lin, gain_name, a, HEAD[i])
    })))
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

const CYCLE_RED: RGBColor = RGBColor(200, 20, 20);

/// The marker of a limit cycle (filled stable, open otherwise).
fn cycle_mark(stable: bool) -> Mark {
    if stable {
        Mark::filled(Shape::Circle, 9, CYCLE_RED)
    } else {
        Mark::open(Shape::Circle, 9, CYCLE_RED, 3)
    }
}

/// The marker of a point of the `-1/N` locus of colour `col`.
fn locus_point(col: RGBColor) -> Mark {
    Mark::filled(Shape::Circle, 2, col)
}

/// The gain-phase curve drawn black: the one at the loop's gain.
fn main_curve(gp: &[LoopGainPhase], gain: f64) -> Option<&LoopGainPhase> {
    gp.iter()
        .min_by(|a, b| (a.gain - gain).abs().total_cmp(&(b.gain - gain).abs()))
}

/// The gain-phase plot without its legend, `head` room (a factor on the log axis) above.
fn gain_phase_body<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    dfl: &[DfLine],
    cycles: &[CyclePoint],
    main: &LoopGainPhase,
    (gain, gain_name): (f64, &str),
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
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
        ((lo / 10.0).max(hi * 1e-8), hi * 10.0 * head)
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
            Stroke::solid(grey, 1).draw(&mut chart, run)?;
        }
    }
    for (i, l) in dfl.iter().enumerate() {
        let m = locus_point(color(i + 1));
        chart.draw_series(
            l.points
                .iter()
                .filter_map(|p| p.critical())
                .map(|(mag, ph)| (sheet(ph), mag))
                .filter(|p| inside(*p))
                .map(|p| m.at(p)),
        )?;
    }
    for run in runs(main.points.iter().map(|p| (p.phase_deg, p.mag)).collect()) {
        Stroke::solid(BLACK, 3).draw(&mut chart, run)?;
    }
    let mut labels = Vec::new();
    for c in cycles {
        if !inside((c.phase_deg, c.mag)) {
            continue;
        }
        chart.draw_series(std::iter::once(
            cycle_mark(c.stability == Stability::Stable).at((c.phase_deg, c.mag)),
        ))?;
        let mut l = Label::new(
            format!("A = {}, ω = {}", sig(c.amplitude, 3), sig(c.w, 3)),
            16,
            CYCLE_RED,
            vec![pixel(&chart, root, (c.phase_deg, c.mag))],
        );
        l.gap = 12;
        labels.push(l.far());
    }
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// `|L|` and `|1/N|` (log axis) against phase; `-1/N` moved to the sheet of the drawn `L`; the
/// cycles marked and labelled; labels and legend where they cover no data.
pub fn gain_phase<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    dfl: &[DfLine],
    cycles: &[CyclePoint],
    gain: f64,
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let Some(main) = main_curve(gp, gain) else {
        return Ok(Layout::default());
    };
    let mut legend = Legend::new();
    for (i, l) in dfl.iter().enumerate() {
        legend.add(
            Key::Mark(locus_point(color(i + 1)).with_size(3)),
            if dfl.len() > 1 {
                format!("−1/N at ω = {} rad/s", sig(l.w, 3))
            } else {
                "−1/N (independent of ω)".to_string()
            },
        );
    }
    legend.add(
        Key::Line(Stroke::solid(BLACK, 3)),
        format!("L(jω), {gain_name} = {} (grey: ×0.5, ×2)", sig(gain, 5)),
    );
    if cycles.iter().any(|c| c.stability == Stability::Stable) {
        legend.add(Key::Mark(cycle_mark(true)), "stable limit cycle");
    }
    if cycles.iter().any(|c| c.stability != Stability::Stable) {
        legend.add(Key::Mark(cycle_mark(false)), "unstable limit cycle");
    }
    const HEAD: [f64; 4] = [1.0, 1.6, 2.5, 4.0];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        gain_phase_body(gp, dfl, cycles, main, (gain, gain_name), a, HEAD[i])
    })))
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

/// One panel of the Bode plot (`k` 0: gain, 1: phase), `head` room (a share of the range)
/// above the curves.
fn bode_body<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    (w0, w1): (f64, f64),
    k: usize,
    area: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let y = |p: &dfstab::linear::GainPhasePoint| if k == 0 { p.mag_db } else { p.phase_deg };
    let (y0, y1) =
        padded(gp.iter().flat_map(|c| c.points.iter()).map(y), 0.05).unwrap_or((-1.0, 1.0));
    let y1 = y1 + head * (y1 - y0);
    let mut chart = panel_chart(
        area,
        if k == 0 {
            "Bode plot of L(jω): gain"
        } else {
            "phase"
        },
        ((w0..w1).log_scale(), y0..y1),
        "frequency ω  [rad/s]",
        if k == 0 { "gain  [dB]" } else { "phase  [deg]" },
    )?;
    for (i, c) in gp.iter().enumerate() {
        Stroke::solid(color(i), LINE).draw(
            &mut chart,
            c.points
                .iter()
                .filter(|p| y(p).is_finite())
                .map(|p| (p.w, y(p)))
                .collect(),
        )?;
    }
    Ok(Body::new(plot_rect(&chart, area)))
}

/// Gain (dB, top) and phase (bottom) against `w` (log axis), one colour per gain; the legend in
/// the gain panel, where it covers no curve.
pub fn bode<DB: DrawingBackend>(
    gp: &[LoopGainPhase],
    gain_name: &str,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (w0, w1) = gp
        .iter()
        .flat_map(|c| c.points.iter())
        .map(|p| p.w)
        .fold((f64::INFINITY, 0.0f64), |(a, b), w| (a.min(w), b.max(w)));
    if w0.is_nan() || w1.is_nan() || w0 >= w1 {
        return Ok(Layout::default());
    }
    let (top, bottom) = root.split_vertically(root.dim_in_pixel().1 / 2);
    let mut legend = Legend::new();
    for (i, c) in gp.iter().enumerate() {
        legend.add(
            Key::Line(Stroke::solid(color(i), LINE)),
            format!("{gain_name} = {}", sig(c.gain, 4)),
        );
    }
    let none = Legend::new();
    const HEAD: [f64; 5] = [0.0, 0.15, 0.3, 0.5, 0.8];
    let a = panel!(&top, &legend, HEAD.len(), |a, i| {
        bode_body(gp, (w0, w1), 0, a, HEAD[i])
    });
    let b = panel!(&bottom, &none, 1, |a, _i| bode_body(
        gp,
        (w0, w1),
        1,
        a,
        0.0
    ));
    Ok(Layout { panels: vec![a, b] })
}
