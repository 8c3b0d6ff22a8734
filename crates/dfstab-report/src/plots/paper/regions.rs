//! Figure 11 of the paper: the four regions of the `(a1, sigma)` plane (where a disturbance of
//! amplitude ratio `sigma` goes, for each rate gain), with the limit-cycle curves and the linear
//! boundary. It draws a [`dfstab::paper::Fig11`]; nothing is computed here.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::boundary::stability_runs;
use crate::format::num;
use crate::plots::layout::{pixel, plot_rect, Body, Layout, Rect};
use crate::plots::legend::{Key, Legend};
use crate::plots::marks::{Mark, Shape, Stroke};
use crate::plots::style::{font, tick, AXIS_DESC, CAPTION, LINE, TICKS};
use crate::plots::{DrawError, Drawn, Table};
use dfstab::balance::{BoundaryCurves, Fate, Verdict};
use dfstab::paper::Fig11;

// ---------------------------------------------------------------------------------------------
// Figure 11: the four regions

fn fate_name(f: &Fate) -> &'static str {
    match f {
        Fate::Decays => "decays",
        Fate::LimitCycle { .. } => "limit_cycle",
        Fate::Diverges => "diverges",
    }
}

fn verdict_name(v: &Verdict) -> &'static str {
    match v {
        Verdict::Stable => "stable",
        Verdict::StableBelow { .. } => "stable_below",
        Verdict::StableLimitCycle { .. } => "stable_limit_cycle",
        Verdict::Divergent => "divergent",
    }
}

/// Data of figure 11: the fate of every `(a1, sigma)` of the grid and the verdict of its `a1`.
pub fn fig11_data(f: &Fig11) -> Option<Table> {
    let m = &f.map;
    let mut rows = Vec::new();
    for (i, &a1) in m.a1s.iter().enumerate() {
        for (j, &s) in m.sigmas.iter().enumerate() {
            let fate = &m.fates[i][j];
            rows.push(vec![
                num(a1),
                num(s),
                fate_name(fate).into(),
                match fate {
                    Fate::LimitCycle { sigma } => num(*sigma),
                    _ => String::new(),
                },
                verdict_name(&m.verdicts[i]).into(),
            ]);
        }
    }
    Some(Table {
        header: vec!["a1_s", "sigma", "fate", "limit_cycle_sigma", "verdict"],
        rows,
    })
}

const DECAYS: RGBColor = RGBColor(198, 234, 198);
const SETTLES: RGBColor = RGBColor(192, 218, 245);
const DIVERGES: RGBColor = RGBColor(248, 204, 198);

/// The words for where a disturbance goes, shared by the legend (the cells' colours) and the band
/// names (the verdict of each rate gain).
const DECAYS_TEXT: &str = "decays to equilibrium";
const SETTLES_TEXT: &str = "settles on the stable limit cycle";
const DIVERGES_TEXT: &str = "diverges";

/// The name of a band of rate gains with verdict `v`, in the legend's words.
pub fn band_name(v: &Verdict) -> &'static str {
    match v {
        Verdict::Stable => DECAYS_TEXT,
        Verdict::StableBelow { .. } => "decays below the unstable limit cycle",
        Verdict::StableLimitCycle { .. } => SETTLES_TEXT,
        Verdict::Divergent => DIVERGES_TEXT,
    }
}

/// The bands of figure 11: runs of rate gains of one verdict kind, as `(a1_lo, a1_hi, name)`
/// (the cells' edges, s).
pub fn fig11_bands(f: &Fig11) -> Vec<(f64, f64, &'static str)> {
    let m = &f.map;
    let n = m.a1s.len();
    if n == 0 {
        return Vec::new();
    }
    let da = if n > 1 {
        (m.a1s[n - 1] - m.a1s[0]) / (n - 1) as f64
    } else {
        1.0
    };
    let mut out = Vec::new();
    let mut i0 = 0;
    for i in 1..=n {
        if i < n && verdict_name(&m.verdicts[i]) == verdict_name(&m.verdicts[i0]) {
            continue;
        }
        out.push((
            (m.a1s[i0] - da / 2.0).max(0.0),
            m.a1s[i - 1] + da / 2.0,
            band_name(&m.verdicts[i0]),
        ));
        i0 = i;
    }
    out
}

/// The head room above the cells of each attempt of figure 11 (the band names and the legend go
/// there).
const FIG11_HEAD: [f64; 8] = [1.12, 1.16, 1.2, 1.25, 1.32, 1.4, 1.5, 1.65];

/// Font size of the band names.
const BAND_TEXT: u32 = 14;

/// A band's name placed above the cells: its lines, its box, its row (0: over the band itself,
/// two lines high; 1, 2, ...: the rows above, one line high) and, for a name not over its band,
/// the leader from the name's bottom to the band's middle (`(x at the name, x at the band)`).
#[derive(Debug, Clone, PartialEq)]
pub struct BandName {
    /// The text, one or two lines.
    pub lines: Vec<String>,
    /// The box of the text.
    pub rect: Rect,
    /// The row.
    pub row: usize,
    /// The leader's ends, pixels.
    pub leader: Option<(i32, i32)>,
}

/// The best split of `text` into two lines (at a space, the wider line as narrow as can be):
/// the lines and that width; `None` for a single word.
fn two_lines(text: &str, width: &dyn Fn(&str) -> i32) -> Option<(Vec<String>, i32)> {
    text.match_indices(' ')
        .map(|(i, _)| {
            let (a, b) = (&text[..i], &text[i + 1..]);
            (vec![a.to_string(), b.to_string()], width(a).max(width(b)))
        })
        .min_by_key(|(_, w)| *w)
}

/// Places the name of every band above the cells (the cells' top at pixel `top`, the plot from
/// `x0` to `x1`): over its band, on one or two lines, when it fits there; else in the lowest row
/// above where it overlaps no other name and no leader, as near its band's middle as it can, with
/// a leader down to the band. `bands` are the bands' pixel edges and names; `width` measures a
/// line of text, `line` is the height of a line.
pub fn place_band_names(
    bands: &[(i32, i32, &str)],
    (x0, x1, top): (i32, i32, i32),
    width: &dyn Fn(&str) -> i32,
    line: i32,
) -> Vec<BandName> {
    let row0_bottom = top - 4;
    let row_top = |row: usize| row0_bottom - 2 * line - row as i32 * (line + 2);
    let mut out: Vec<BandName> = Vec::new();
    let mut narrow = Vec::new();
    for (k, &(a, b, text)) in bands.iter().enumerate() {
        let room = b - a - 6;
        let one = width(text);
        let lines = if one <= room {
            Some((vec![text.to_string()], one))
        } else {
            two_lines(text, width).filter(|(_, w)| *w <= room)
        };
        match lines {
            Some((lines, w)) => {
                let h = line * lines.len() as i32;
                let y = row0_bottom - 2 * line + (2 * line - h) / 2;
                out.push(BandName {
                    lines,
                    rect: Rect::at(((a + b - w) / 2, y), (w as u32, h as u32)),
                    row: 0,
                    leader: None,
                });
            }
            None => narrow.push(k),
        }
    }
    for k in narrow {
        let (a, b, text) = bands[k];
        let c = (a + b) / 2;
        let w = width(text);
        let mut placed = None;
        for row in 1..=bands.len() {
            let y = row_top(row);
            let lo = x0 + 2;
            let hi = (x1 - 2 - w).max(lo);
            // Candidates by distance from the centred place, those over the band's middle first.
            let centred = (c - w / 2).clamp(lo, hi);
            let mut xs: Vec<i32> = (lo..=hi).step_by(2).collect();
            xs.sort_by_key(|&x| {
                let covers = x + 2 <= c && c <= x + w - 2;
                (!covers, (x - centred).abs())
            });
            let fits = |x: i32| {
                let r = Rect::at((x, y), (w as u32, line as u32));
                let lead = c.clamp(x + 2, x + w - 2);
                let clear_of_names = out.iter().all(|n| {
                    let gap = if n.row == row { 12 } else { 0 };
                    // The new leader must not cross a name between its row and the cells.
                    let crossed =
                        n.row > 0 && n.row < row && (n.rect.x0 - 3..=n.rect.x1 + 3).contains(&lead);
                    !(n.rect.inflate(gap).intersects(&r) || crossed)
                });
                // Nor may the box cover a leader from a higher row.
                let clear_of_leaders = out.iter().all(|n| match n.leader {
                    Some((lx, _)) if n.row > row => !(r.x0 - 3..=r.x1 + 3).contains(&lx),
                    _ => true,
                });
                clear_of_names && clear_of_leaders
            };
            if let Some(&x) = xs.iter().find(|&&x| fits(x)) {
                placed = Some((x, y, row));
                break;
            }
        }
        let (x, y, row) = placed.unwrap_or((x0 + 2, row_top(bands.len() + 1), bands.len() + 1));
        out.push(BandName {
            lines: vec![text.to_string()],
            rect: Rect::at((x, y), (w as u32, line as u32)),
            row,
            leader: Some((c.clamp(x + 2, x + w - 2), c)),
        });
    }
    out
}

/// The height of the band names above the cells' top, pixels.
fn band_names_height(names: &[BandName], top: i32) -> i32 {
    names.iter().map(|n| top - n.rect.y0).max().unwrap_or(0)
}

/// The style of a limit-cycle curve of figure 11.
fn fig11_stroke(stable: bool) -> Stroke {
    if stable {
        Stroke::solid(BLACK, LINE)
    } else {
        Stroke::dashed(BLACK, LINE, 8, 6)
    }
}

/// The legend of figure 11: the cells' colours, then the curves.
fn fig11_legend(has_curves: bool) -> Legend {
    let mut l = Legend::new().columns(&[3, 2]);
    l.add(Key::Patch(DECAYS), DECAYS_TEXT)
        .add(Key::Patch(SETTLES), SETTLES_TEXT)
        .add(Key::Patch(DIVERGES), DIVERGES_TEXT);
    if has_curves {
        l.add(
            Key::Line(fig11_stroke(false)),
            "unstable limit cycle (fig. 12)",
        )
        .add(
            Key::Line(fig11_stroke(true)),
            "stable limit cycle (fig. 12)",
        )
        .add(
            Key::Mark(Mark::filled(Shape::Triangle, 8, BLACK)),
            "linear stability boundary",
        );
    }
    l
}

/// Figure 11 without its legend, with `head` room above the cells: the cells, the curves, and
/// the band names in rows above the cells.
fn fig11_body<DB: DrawingBackend>(
    f: &Fig11,
    curves: Option<&BoundaryCurves>,
    root: &DrawingArea<DB, Shift>,
    head: f64,
) -> Result<Body, DrawError>
where
    DB::ErrorType: 'static,
{
    let m = &f.map;
    let (Some(&a_first), Some(&a_last), Some(&s_first), Some(&s_last)) = (
        m.a1s.first(),
        m.a1s.last(),
        m.sigmas.first(),
        m.sigmas.last(),
    ) else {
        return Ok(Body::default());
    };
    let da = (a_last - a_first) / (m.a1s.len().max(2) - 1) as f64;
    let ds = (s_last - s_first) / (m.sigmas.len().max(2) - 1) as f64;
    let (x0, x1) = ((a_first - da / 2.0).max(0.0), a_last + da / 2.0);
    let (y0, y1) = ((s_first - ds / 2.0).max(0.0), s_last + ds / 2.0);
    let y_top = y1 * head;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Regions: ξ = {}, ωₙ = {} rad/s, a₀ = {}, β_l = {}°",
                f.xi, f.wn, m.a0, f.beta_limit_deg
            ),
            font(CAPTION),
        )
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..x1, 0.0..y_top)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("rate gain a₁  [s]")
        .y_desc("disturbance amplitude σ = β₀/β_l")
        .axis_desc_style(font(AXIS_DESC))
        .label_style(font(TICKS))
        .x_label_formatter(&tick)
        .y_label_formatter(&|y| {
            if *y <= y1 + 1e-9 {
                tick(y)
            } else {
                String::new()
            }
        })
        .draw()?;
    // Cells, merged along sigma where the fate's kind repeats.
    let col = |f: &Fate| match f {
        Fate::Decays => DECAYS,
        Fate::LimitCycle { .. } => SETTLES,
        Fate::Diverges => DIVERGES,
    };
    let mut rects = Vec::new();
    for (i, &a1) in m.a1s.iter().enumerate() {
        let xa = (a1 - da / 2.0).max(x0);
        let xb = a1 + da / 2.0;
        let mut j0 = 0;
        for j in 1..=m.sigmas.len() {
            if j == m.sigmas.len() || fate_name(&m.fates[i][j]) != fate_name(&m.fates[i][j0]) {
                let ya = (m.sigmas[j0] - ds / 2.0).max(y0.min(0.0));
                let yb = m.sigmas[j - 1] + ds / 2.0;
                rects.push(Rectangle::new(
                    [(xa, ya), (xb, yb)],
                    col(&m.fates[i][j0]).filled(),
                ));
                j0 = j;
            }
        }
    }
    chart.draw_series(rects)?;
    // Light grid over the cells.
    let grid = RGBColor(150, 150, 150).mix(0.35);
    chart
        .configure_mesh()
        .disable_x_axis()
        .disable_y_axis()
        .light_line_style(TRANSPARENT)
        .bold_line_style(grid)
        .y_label_formatter(&|y| {
            if *y <= y1 + 1e-9 {
                tick(y)
            } else {
                String::new()
            }
        })
        .draw()?;
    // The limit-cycle curves of the same case.
    if let Some(c) = curves {
        for br in &c.branches {
            for (stable, run) in stability_runs(&br.points) {
                let run: Vec<(f64, f64)> = run.into_iter().filter(|p| p.1 <= y1).collect();
                fig11_stroke(stable).draw(&mut chart, run)?;
            }
        }
        let tri = Mark::filled(Shape::Triangle, 9, BLACK);
        chart.draw_series(c.linear_a1.iter().map(|&a1| tri.at((a1, 0.0))))?;
    }
    // White above the cells (the grid is not drawn there), then the band names in rows.
    let plot = plot_rect(&chart, root);
    let top = pixel(&chart, root, (0.0, y1)).1;
    root.draw(&Rectangle::new(
        [(plot.x0, plot.y0), (plot.x1 - 1, top - 1)],
        WHITE.filled(),
    ))?;
    let bands = fig11_bands(f);
    let style = font(BAND_TEXT);
    let width = |t: &str| {
        root.estimate_text_size(t, &style)
            .map_or(t.len() as i32 * 8, |(w, _)| w as i32)
    };
    let line = root
        .estimate_text_size("Ag", &style)
        .map_or(16, |(_, h)| h as i32)
        + 3;
    let px: Vec<(i32, i32, &str)> = bands
        .iter()
        .map(|&(a, b, name)| {
            (
                pixel(&chart, root, (a, y1)).0,
                pixel(&chart, root, (b, y1)).0,
                name,
            )
        })
        .collect();
    let names = place_band_names(&px, (plot.x0, plot.x1, top), &width, line);
    let strip = band_names_height(&names, top);
    for &(a, b, _) in &px {
        // The band's edges, as ticks above the cells.
        for x in [a, b] {
            root.draw(&PathElement::new(
                vec![(x, top), (x, top - 4 - 2 * line)],
                BLACK.stroke_width(1),
            ))?;
        }
    }
    let mut fixed = Vec::new();
    for n in &names {
        for (i, l) in n.lines.iter().enumerate() {
            let w = width(l);
            root.draw(&Text::new(
                l.clone(),
                ((n.rect.x0 + n.rect.x1 - w) / 2, n.rect.y0 + i as i32 * line),
                style.clone().pos(Pos::new(HPos::Left, VPos::Top)),
            ))?;
        }
        if let Some((from, to)) = n.leader {
            root.draw(&PathElement::new(
                vec![(from, n.rect.y1 + 1), (to, top - 1)],
                RGBColor(60, 60, 60).stroke_width(1),
            ))?;
        }
        fixed.push(n.rect);
    }
    root.draw(&PathElement::new(
        vec![(plot.x0, top), (plot.x1 - 1, top)],
        BLACK.stroke_width(1),
    ))?;
    let legend_region = Rect {
        y1: top - strip - 4,
        ..plot
    };
    Ok(Body {
        fixed,
        legend_region: Some(legend_region),
        ..Body::new(plot)
    })
}

/// Figure 11: where a disturbance of amplitude ratio `sigma` goes, for each `a1` (filled cells),
/// with the limit-cycle curves of figure 12 for the same `(xi, a0, wn)` (stable solid, unstable
/// dashed) and the linear boundary; every band of `a1` named by its verdict in the legend's
/// words, above the cells; the legend above the names.
pub fn fig11<DB: DrawingBackend>(
    f: &Fig11,
    curves: Option<&BoundaryCurves>,
    root: &DrawingArea<DB, Shift>,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let legend = fig11_legend(curves.is_some());
    Ok(Layout::one(panel!(
        root,
        &legend,
        FIG11_HEAD.len(),
        |a, i| fig11_body(f, curves, a, FIG11_HEAD[i])
    )))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figure_checks::{paper, thrice};
    use crate::plots::SIZE;

    #[test]
    fn figure_11_names_every_band_in_the_legends_words() {
        // Only three of the seven bands were named, in other words than the legend's.
        let r = paper();
        let f = r.fig11.as_ref().unwrap();
        let bands = fig11_bands(f);
        assert_eq!(bands.len(), 7, "{bands:?}");
        let fig = super::super::registry()
            .into_iter()
            .find(|f| f.id == "fig11")
            .unwrap();
        let t = thrice(SIZE, |a| (fig.draw_png)(r, a));
        let p = &t.layout.panels[0];
        assert_eq!(p.names.len(), bands.len());
        let legend = fig11_legend(true);
        let words: Vec<&str> = legend.entries().iter().map(|(_, t)| t.as_str()).collect();
        for (_, _, name) in &bands {
            let known = words.contains(name) || *name == "decays below the unstable limit cycle";
            assert!(known, "`{name}` is not in the legend's words {words:?}");
        }
        // The names are over the cells, below the legend, apart (the layout checks also hold).
        let legend_box = p.legend.unwrap();
        for n in &p.names {
            assert!(
                n.y0 >= legend_box.y1,
                "{n:?} above the legend {legend_box:?}"
            );
        }
    }

    #[test]
    fn band_names_that_do_not_fit_go_up_a_row_with_a_leader_that_crosses_no_name() {
        let width = |t: &str| 7 * t.len() as i32;
        let bands = [
            (0, 60, "diverges"),
            (60, 65, "settles on the stable limit cycle"),
            (65, 285, "decays below the unstable limit cycle"),
            (285, 296, "decays to equilibrium"),
            (296, 446, "settles on the stable limit cycle"),
            (446, 457, "diverges"),
            (457, 880, "settles on the stable limit cycle"),
        ];
        let names = place_band_names(&bands, (0, 880, 300), &width, 18);
        assert_eq!(names.len(), bands.len());
        for (i, a) in names.iter().enumerate() {
            assert!(
                a.rect.x0 >= 0 && a.rect.x1 <= 880 && a.rect.y1 <= 300,
                "{a:?}"
            );
            for b in &names[i + 1..] {
                assert!(!a.rect.intersects(&b.rect), "{a:?} {b:?}");
            }
            if let Some((from, to)) = a.leader {
                assert!(a.row > 0 && (a.rect.x0..=a.rect.x1).contains(&from));
                // The leader goes down to its band, through no name of a lower row.
                for b in names.iter().filter(|b| b.row < a.row && b.row > 0) {
                    assert!(
                        !(b.rect.x0..=b.rect.x1).contains(&from),
                        "{a:?} crosses {b:?}"
                    );
                }
                assert!(bands.iter().any(|&(l, r, _)| (l + r) / 2 == to));
            } else {
                // A name without a leader stands over its own band.
                assert_eq!(a.row, 0);
                assert!(bands
                    .iter()
                    .any(|&(l, r, t)| t == a.lines.join(" ") && l <= a.rect.x0 && a.rect.x1 <= r));
            }
        }
    }
}
