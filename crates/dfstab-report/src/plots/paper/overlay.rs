//! Figure 10 of the paper: the gain-phase construction of the limit cycles, `G(jw)` over the
//! dimensioned inverse describing function, with the exact roots of the harmonic balance marked.
//! It draws a [`dfstab::paper::Fig10Part`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Label, Layout, Side};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{font, padded, ramp, standard_mesh, tick, CAPTION};
use crate::plots::{DrawError, Drawn, Table};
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

const CYCLE_RED: RGBColor = RGBColor(200, 20, 20);
const OMEGA_GREY: RGBColor = RGBColor(120, 120, 120);

/// The marker of a limit cycle (filled stable, open unstable).
fn cycle_mark(stable: bool) -> Mark {
    if stable {
        Mark::filled(Shape::Circle, 9, CYCLE_RED)
    } else {
        Mark::open(Shape::Circle, 9, CYCLE_RED, 3)
    }
}

/// The styles of figure 10: `1/N` at constant `w`, `G(jw)`.
fn fig10_strokes() -> (Stroke, Stroke) {
    (Stroke::dashed(OMEGA_GREY, 1, 7, 5), Stroke::solid(BLACK, 3))
}

/// Figure 10 without its legend, `head` room (a factor on the log axis) above the curves; asks
/// for the labels of the limit cycles, the frequency dots on `G` and the `1/N` lines.
fn fig10_body<DB: DrawingBackend>(
    f: &Fig10Part,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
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
        (m0 / 1.4, m1 * head)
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
    let (omega_s, g_s) = fig10_strokes();
    let px = |chart: &ChartContext<'_, DB, _>, p| pixel(chart, root, p);
    let head_of = |run: &[(f64, f64)], share: f64| -> Vec<(f64, f64)> {
        let k = ((run.len() as f64 * share).ceil() as usize).clamp(1, run.len());
        run[..k].to_vec()
    };
    let mut line_labels = Vec::new();
    for line in &ov.constant_w {
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (sheet(p.phase_deg), mag(p)))
            .collect();
        for (j, run) in runs(pts).into_iter().enumerate() {
            if j == 0 {
                line_labels.push(
                    Label::new(
                        format!("ω={}", tick(&line.constant)),
                        13,
                        RGBColor(80, 80, 80),
                        head_of(&run, 0.4)
                            .into_iter()
                            .map(|p| px(&chart, p))
                            .collect(),
                    )
                    .on(&[
                        Side::DownLeft,
                        Side::Down,
                        Side::Left,
                        Side::DownRight,
                    ]),
                );
            }
            omega_s.draw(&mut chart, run)?;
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
            if j == 0 {
                line_labels.push(
                    Label::new(
                        format!("σ={}", tick(&line.constant)),
                        13,
                        c,
                        head_of(&run, 0.5)
                            .into_iter()
                            .map(|p| px(&chart, p))
                            .collect(),
                    )
                    .on(&[Side::UpRight, Side::UpLeft, Side::Up]),
                );
            }
            Stroke::solid(c, 1).draw(&mut chart, run)?;
        }
    }
    // G(jw), with frequency dots.
    g_s.draw(
        &mut chart,
        ov.g.iter().map(|p| (p.phase_deg, mag(p))).collect(),
    )?;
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
    let dot = Mark::filled(Shape::Circle, 4, BLACK);
    chart.draw_series(marks.iter().map(|&(_, x, y)| dot.at((x, y))))?;
    // The limit cycles, labelled first (their labels matter most), then the dots and the lines.
    let mut labels = Vec::new();
    for c in &f.cycles {
        let stable = c.stability == dfstab::balance::Stability::Stable;
        chart.draw_series(std::iter::once(cycle_mark(stable).at((c.phase_deg, c.mag))))?;
        let mut l = Label::new(
            format!(
                "{}: σ = {}, ω = {} rad/s ({})",
                if stable { "stable" } else { "unstable" },
                crate::format::sig(c.sigma, 3),
                crate::format::sig(c.w, 3),
                c.branch
            ),
            16,
            CYCLE_RED,
            vec![px(&chart, (c.phase_deg, c.mag))],
        );
        l.gap = 12;
        labels.push(l.far());
    }
    for &(w, x, y) in &marks {
        labels.push(
            Label::new(format!("{w}"), 14, BLACK, vec![px(&chart, (x, y))]).on(&[
                Side::DownRight,
                Side::UpRight,
                Side::DownLeft,
                Side::UpLeft,
            ]),
        );
    }
    labels.extend(line_labels);
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// Figure 10, part `k`: `G(jw)` over the `1/N` lines of constant `sigma` and `w`, the limit cycles
/// marked and labelled, labels and legend where they cover no line.
pub fn fig10<DB: DrawingBackend>(f: &Fig10Part, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let (omega_s, g_s) = fig10_strokes();
    let mut legend = Legend::new();
    legend
        .add(Key::Line(omega_s), "1/N at constant ω (dashed, rad/s)")
        .add(
            Key::Line(Stroke::solid(ramp(0.0), 2)),
            "1/N at constant σ (solid, dark blue to orange as σ grows)",
        )
        .add(
            Key::LineMark(g_s, Mark::filled(Shape::Circle, 4, BLACK)),
            format!("G(jω), a₁ = {} s; dots: ω in rad/s", f.a1),
        );
    if f.cycles
        .iter()
        .any(|c| c.stability == dfstab::balance::Stability::Stable)
    {
        legend.add(Key::Mark(cycle_mark(true)), "stable limit cycle");
    }
    if f.cycles
        .iter()
        .any(|c| c.stability != dfstab::balance::Stability::Stable)
    {
        legend.add(Key::Mark(cycle_mark(false)), "unstable limit cycle");
    }
    const HEAD: [f64; 5] = [1.5, 1.9, 2.4, 3.0, 4.0];
    Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| {
        fig10_body(f, a, HEAD[i])
    })))
}
