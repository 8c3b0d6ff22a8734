//! Figures 4 and 5 of the paper: the stop-limited engine's settled response to a sine (the
//! integrated waveform with the closed form of Appendix A over it), and the inverse describing
//! function of the engine with stops followed by `sin beta`. They draw an
//! [`dfstab::paper::EngineWaveform`] and a [`dfstab::describing::Figure5`]; nothing is computed
//! here.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Label, Layout, Side};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{color, font, padded, ramp, standard_mesh, tick, CAPTION, LINE};
use crate::plots::{DrawError, Drawn, Table};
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

/// The head room above the forcing's peak of each attempt of figure 4 (the y range is
/// `+-max(1, 1/sigma)` times it).
const FIG4_HEAD: [f64; 5] = [1.25, 1.4, 1.6, 1.85, 2.2];

const STOP_RED: RGBColor = RGBColor(200, 30, 30);
const FORCING_GREY: RGBColor = RGBColor(120, 120, 120);

/// The styles of figure 4: the stops, the forcing, the integrated and the closed-form response.
fn fig4_strokes() -> [Stroke; 4] {
    [
        Stroke::dashed(STOP_RED, 2, 10, 6),
        Stroke::dashed(FORCING_GREY, 2, 6, 5),
        Stroke::solid(color(0), LINE),
        Stroke::dashed(color(1), LINE, 8, 5),
    ]
}

/// The legend of figure 4, each key in the style its line is drawn in.
fn fig4_legend(w: &EngineWaveform) -> Legend {
    let [stops, forcing, integrated, closed] = fig4_strokes();
    let mut l = Legend::new();
    l.add(Key::Line(stops), "stops δ = ±1/σ")
        .add(Key::Line(forcing), "forcing β_c/β₀ = sin 2πτ")
        .add(Key::Line(integrated), "δ(τ), event-driven integration");
    if w.closed_form.is_some() {
        l.add(
            Key::Line(closed),
            match w.max_difference {
                Some(d) => format!("δ(τ), closed form (eqs. 13-15); max |diff| = {d:.1e}"),
                None => "δ(τ), closed form (eqs. 13-15)".to_string(),
            },
        );
    }
    l
}

/// Figure 4 without its legend, with `head` room above the forcing's peak.
fn fig4_body<DB: DrawingBackend>(
    w: &EngineWaveform,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let stop = 1.0 / w.sigma;
    let ymax = 1.0f64.max(stop) * head;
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
    let [stops, forcing_s, integrated, closed] = fig4_strokes();
    for s in [stop, -stop] {
        stops.draw(&mut chart, vec![(0.0, s), (1.0, s)])?;
    }
    let n = 400;
    let forcing: Vec<(f64, f64)> = (0..=n)
        .map(|i| {
            let t = i as f64 / n as f64;
            (t, (2.0 * std::f64::consts::PI * t).sin())
        })
        .collect();
    forcing_s.draw(&mut chart, forcing)?;
    integrated.draw(&mut chart, w.integrated.clone())?;
    if let Some(cf) = &w.closed_form {
        closed.draw(&mut chart, cf.clone())?;
    }
    Ok(Body::new(plot_rect(&chart, root)))
}

/// Figure 4, part `k`: `delta(tau)` over one period, with the forcing and the stops; the legend
/// where it covers no line.
pub fn fig4<DB: DrawingBackend>(w: &EngineWaveform, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let legend = fig4_legend(w);
    Ok(Layout::one(panel!(
        root,
        &legend,
        FIG4_HEAD.len(),
        |a, i| fig4_body(w, a, FIG4_HEAD[i])
    )))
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

/// The head room above the highest line of each attempt of figure 5 (a factor on the log axis).
const FIG5_HEAD: [f64; 6] = [1.12, 1.3, 1.5, 1.8, 2.2, 2.8];

const OMEGA_GREY: RGBColor = RGBColor(130, 130, 130);

/// The style of the lines of constant `Omega`.
fn omega_stroke() -> Stroke {
    Stroke::dashed(OMEGA_GREY, 1, 7, 5)
}

/// The colour of the line of constant `sigma` number `i` of `n`.
fn sigma_color(i: usize, n: usize) -> RGBColor {
    ramp(i as f64 / (n.max(2) - 1) as f64)
}

/// The marker of another attracting steady state.
fn other_mark() -> Mark {
    Mark::open(Shape::Circle, 4, BLACK, 1)
}

/// The legend of figure 5.
fn fig5_legend(f: &Figure5) -> Legend {
    let n = f.constant_sigma.len();
    let mut l = Legend::new();
    l.add(Key::Line(omega_stroke()), "constant Ω = ω/ωₙ (dashed grey)");
    l.add(
        Key::Line(Stroke::solid(sigma_color(0, n), LINE)),
        "constant σ = β₀/β_l (solid, dark blue to orange as σ grows)",
    );
    if f.constant_sigma
        .iter()
        .chain(f.constant_omega.iter())
        .any(|l| !l.other_attracting.is_empty())
    {
        l.add(
            Key::Mark(other_mark()),
            "another attracting steady state (jump region)",
        );
    }
    l
}

/// Figure 5 without its legend and labels, `head` room above the highest line; asks for a label
/// on every line (near the low-`Omega` end of a line of constant `sigma`, the low-`sigma` end of
/// one of constant `Omega`, where it covers no line).
fn fig5_body<DB: DrawingBackend>(
    f: &Figure5,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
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
        (m0 / 1.3, m1 * head)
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
    let mut labels = Vec::new();
    let first_part = |pts: &[(f64, f64)], share: f64| -> Vec<(f64, f64)> {
        let k = ((pts.len() as f64 * share).ceil() as usize).clamp(1, pts.len());
        pts[..k].to_vec()
    };
    for line in &f.constant_omega {
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (p.inv_phase_deg(), p.inv_mag()))
            .collect();
        omega_stroke().draw(&mut chart, pts.clone())?;
        if pts.is_empty() {
            continue;
        }
        labels.push(
            Label::new(
                format!("Ω={}", tick(&line.constant)),
                13,
                RGBColor(80, 80, 80),
                first_part(&pts, 0.5)
                    .into_iter()
                    .map(|p| pixel(&chart, root, p))
                    .collect(),
            )
            .on(&[
                Side::Down,
                Side::DownLeft,
                Side::DownRight,
                Side::Left,
                Side::Right,
            ]),
        );
    }
    let n = f.constant_sigma.len();
    for (i, line) in f.constant_sigma.iter().enumerate() {
        let c = sigma_color(i, n);
        let pts: Vec<(f64, f64)> = line
            .points
            .iter()
            .map(|p| (p.inv_phase_deg(), p.inv_mag()))
            .collect();
        Stroke::solid(c, LINE).draw(&mut chart, pts.clone())?;
        if pts.is_empty() {
            continue;
        }
        labels.push(
            Label::new(
                format!("σ={}", tick(&line.constant)),
                13,
                c,
                first_part(&pts, 0.6)
                    .into_iter()
                    .map(|p| pixel(&chart, root, p))
                    .collect(),
            )
            .on(&[
                Side::UpLeft,
                Side::Up,
                Side::UpRight,
                Side::Left,
                Side::DownLeft,
                Side::Down,
                Side::DownRight,
            ]),
        );
    }
    let others: Vec<(f64, f64)> = f
        .constant_sigma
        .iter()
        .chain(f.constant_omega.iter())
        .flat_map(|l| l.other_attracting.iter())
        .map(|p| (p.inv_phase_deg(), p.inv_mag()))
        .collect();
    chart.draw_series(others.iter().map(|&p| other_mark().at(p)))?;
    Ok(Body {
        labels,
        ..Body::new(plot_rect(&chart, root))
    })
}

/// Figure 5, part `k`: `1/|N|` (log axis) against `180 - psi_1`, lines of constant `sigma` (solid,
/// coloured) and of constant `Omega` (dashed grey), each labelled where its label covers no line;
/// other attracting branches as open circles; the legend where it covers no data.
pub fn fig5<DB: DrawingBackend>(f: &Figure5, root: &DrawingArea<DB, Shift>) -> Drawn
where
    DB::ErrorType: 'static,
{
    let legend = fig5_legend(f);
    Ok(Layout::one(panel!(
        root,
        &legend,
        FIG5_HEAD.len(),
        |a, i| fig5_body(f, a, FIG5_HEAD[i])
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure_checks::{paper, thrice};
    use crate::plots::SIZE;

    /// Runs of key-coloured pixels along the middle row of `key` in the whole figure.
    fn dashes(t: &crate::figure_checks::Thrice, key: crate::plots::layout::Rect) -> usize {
        let y = (key.y0 + key.y1) / 2;
        let mut runs = 0;
        let mut inside = false;
        for x in key.x0..key.x1 {
            let p = t.px(&t.whole, (x, y));
            let ink = p != [255, 255, 255] && p.iter().any(|&c| c < 235);
            if ink && !inside {
                runs += 1;
            }
            inside = ink;
        }
        runs
    }

    #[test]
    fn figure_4s_legend_shows_dashed_lines_dashed_and_the_solid_one_solid() {
        // The legend once showed solid keys for the stops and the forcing, drawn dashed.
        let w = &paper().fig4[0];
        let t = thrice(SIZE, |a| fig4(w, a));
        let legend = fig4_legend(w);
        let rect = t.layout.panels[0].legend.unwrap();
        let (_, layout) = crate::plots::bitmap(SIZE, |a| {
            let cols = [1usize, 2]
                .into_iter()
                .find(|&c| {
                    legend.size(a, c).ok() == Some((rect.width() as u32, rect.height() as u32))
                })
                .unwrap_or(1);
            let keys = legend.key_boxes(a, rect, cols)?;
            Ok(crate::plots::Layout::one(crate::plots::layout::Panel {
                labels: keys,
                ..Default::default()
            }))
        })
        .unwrap();
        let keys = &layout.panels[0].labels;
        let styles: Vec<Option<bool>> = legend
            .entries()
            .iter()
            .map(|(k, _)| match k {
                Key::Line(s) => Some(s.dash.is_some()),
                _ => None,
            })
            .collect();
        assert_eq!(styles, [Some(true), Some(true), Some(false), Some(true)]);
        for (key, dashed) in keys.iter().zip(&styles) {
            let n = dashes(&t, *key);
            match dashed {
                Some(true) => assert!(n >= 2, "a dashed key drawn with {n} dash(es) at {key:?}"),
                _ => assert_eq!(n, 1, "a solid key drawn in {n} pieces at {key:?}"),
            }
        }
        // And the strokes of the keys are those the data are drawn with.
        let drawn = fig4_strokes();
        for (i, (k, _)) in legend.entries().iter().enumerate() {
            assert_eq!(*k, Key::Line(drawn[i]));
        }
    }

    #[test]
    fn figure_5_has_its_labels_apart_and_no_empty_upper_half() {
        for f in &paper().fig5 {
            let t = thrice(SIZE, |a| fig5(f, a));
            let p = &t.layout.panels[0];
            // One label per line (none dropped for want of room).
            assert_eq!(
                p.labels.len(),
                f.constant_sigma.len() + f.constant_omega.len(),
                "xi = {}",
                f.xi
            );
            // The data reach up to the legend: at most the legend's height and a margin of
            // empty plot above the highest line (the y axis once ran to 10 over data below 4.3).
            let (plot, legend) = (p.plot.unwrap(), p.legend.unwrap());
            let top = (plot.y0 + 2..plot.y1 - 2)
                .find(|&y| {
                    (plot.x0 + 2..plot.x1 - 2).any(|x| {
                        let px = t.px(&t.no_overlays, (x, y));
                        !crate::plots::layout::BACKGROUND
                            .iter()
                            .any(|b| [b.0, b.1, b.2] == px)
                    })
                })
                .unwrap();
            assert!(
                top - plot.y0 <= legend.height() + 60,
                "xi = {}: {} px empty above the data, legend {} px",
                f.xi,
                top - plot.y0,
                legend.height()
            );
        }
    }
}
