//! The layout of every figure checked against its own pixels (tests only).
//!
//! Each figure of the paper's report (with the exact figures of `--exact`), of two loop reports (a saturation loop and a vehicle loop
//! with a bending mode) and the region figures of a small study is drawn three times on a bitmap:
//! whole, without its legends, and without its legends and placed labels. Then, for every panel:
//!
//! - the legend's box lies inside the panel's plot area, and so does every label's;
//! - no two labels, and no label and the legend, overlap;
//! - the figure without its legends has nothing but background (white, the grid) under each
//!   legend's box: the legend hides no data, no label;
//! - the figure without its overlays has nothing but background under each label's box: the
//!   label sits on no line;
//! - the whole figure and the one without legends differ only inside the legends' boxes: a legend
//!   is drawn inside the box the layout reports (so that box is the one to check).

use std::sync::OnceLock;

use dfstab::loop_report::LoopReport;
use dfstab::paper::Results;
use dfstab::study::run::Summary;

use crate::plots::layout::{with_legends_hidden, with_overlays_hidden, Layout, Rect, BACKGROUND};
use crate::plots::{bitmap, Drawn, PngArea, SIZE};

/// The paper's results, computed once for all the tests.
pub(crate) fn paper() -> &'static Results {
    static R: OnceLock<Results> = OnceLock::new();
    R.get_or_init(|| {
        let i = crate::write::PaperInputs::paper();
        dfstab::paper::compute_with(&i.vehicle, &i.params, &i.extras, &|_| {})
            .expect("the paper's analyses")
    })
}

/// The paper's results with the exact figures 12-13 (`report --exact`), computed once.
pub(crate) fn paper_exact() -> &'static Results {
    static R: OnceLock<Results> = OnceLock::new();
    R.get_or_init(|| {
        let mut i = crate::write::PaperInputs::paper();
        i.extras.exact = Some(Default::default());
        dfstab::paper::compute_with(&i.vehicle, &i.params, &i.extras, &|_| {})
            .expect("the paper's analyses with the exact figures")
    })
}

/// A saturation loop (type-1 third-order plant, gain 12, one stable cycle) and the paper's vehicle
/// with a bending mode (two cycles at a1 = 12): the loop reports of `report --loop`'s tests.
pub(crate) const LOOPS: [&str; 2] = [
    "[linear]\nnum = [1.0]\nden = [1.0, 3.0, 2.0, 0.0]\ngain = 12.0\n[nonlinearity]\nkind = \"saturation\"\nlimit = 1.0\n",
    "[vehicle]\npreset = \"max-q\"\n[[vehicle.bending]]\nfrequency = 8.0\ndamping = 0.01\ngain = 0.5\nslope = 0.1\n[autopilot]\na0 = 20.0\na1 = 12.0\n[engine]\nxi = 0.4\nwn = 2.0\nbeta_limit_deg = 90.0\n",
];

/// The loop reports of [`LOOPS`], computed once.
pub(crate) fn loops() -> &'static [LoopReport] {
    static R: OnceLock<Vec<LoopReport>> = OnceLock::new();
    R.get_or_init(|| {
        LOOPS
            .iter()
            .map(|text| {
                let l = dfstab::loopfile::parse(text)
                    .and_then(|s| s.build())
                    .expect("loop file");
                let p = dfstab::loop_report::LoopReportParameters::for_loop(&l);
                dfstab::loop_report::compute(&l, &p, &|_| {}).expect("loop report")
            })
            .collect()
    })
}

/// The small study of the examples (two conditions, corner dispersions, a 2 x 3 gain grid) with
/// its summary, run once.
pub(crate) fn study() -> &'static (dfstab::study::Study, Summary) {
    static R: OnceLock<(dfstab::study::Study, Summary)> = OnceLock::new();
    R.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/studies");
        let text = std::fs::read_to_string(dir.join("small.toml")).expect("small.toml");
        let read = |name: &str| -> dfstab::Result<String> {
            std::fs::read_to_string(dir.join(name)).map_err(|e| dfstab::Error::InputFile {
                what: "study file",
                line: None,
                detail: e.to_string(),
            })
        };
        let study = dfstab::study::Study::parse(&text, &read).expect("small study");
        let mut summary = Summary::new(&study);
        dfstab::study::run::run_cases(&study, 0..study.total_cases(), 16, &mut |rows| {
            for r in &rows {
                summary.add(&study, r);
            }
            Ok(true)
        })
        .expect("the study's cases");
        summary.finish();
        (study, summary)
    })
}

/// A figure drawn whole, without its legends, and without its legends and labels.
pub(crate) struct Thrice {
    /// Size, pixels.
    pub size: (u32, u32),
    /// The whole figure (RGB8).
    pub whole: Vec<u8>,
    /// Without legends.
    pub no_legends: Vec<u8>,
    /// Without legends and placed labels.
    pub no_overlays: Vec<u8>,
    /// The layout.
    pub layout: Layout,
}

impl Thrice {
    /// The pixel `(x, y)` of `img`.
    pub fn px(&self, img: &[u8], (x, y): (i32, i32)) -> [u8; 3] {
        let i = 3 * (y as usize * self.size.0 as usize + x as usize);
        [img[i], img[i + 1], img[i + 2]]
    }
}

/// Draws a figure three times ([`Thrice`]).
pub(crate) fn thrice(size: (u32, u32), draw: impl Fn(&PngArea<'_>) -> Drawn) -> Thrice {
    let (whole, layout) = bitmap(size, &draw).expect("figure");
    let (no_legends, l2) = with_legends_hidden(|| bitmap(size, &draw)).expect("figure");
    let (no_overlays, l3) = with_overlays_hidden(|| bitmap(size, &draw)).expect("figure");
    assert_eq!(layout, l2, "the layout does not depend on what is drawn");
    assert_eq!(layout, l3, "the layout does not depend on what is drawn");
    Thrice {
        size,
        whole,
        no_legends,
        no_overlays,
        layout,
    }
}

fn is_background(p: [u8; 3]) -> bool {
    BACKGROUND.iter().any(|b| [b.0, b.1, b.2] == p)
}

/// The problems of a figure's layout (empty when it passes every check of the module doc).
pub(crate) fn problems(name: &str, t: &Thrice) -> Vec<String> {
    let mut out = Vec::new();
    let canvas = Rect::at((0, 0), t.size);
    let mut say = |s: String| out.push(format!("{name}: {s}"));
    let mut all_labels: Vec<Rect> = Vec::new();
    for (k, p) in t.layout.panels.iter().enumerate() {
        let Some(plot) = p.plot else {
            continue;
        };
        if !canvas.contains(&plot) {
            say(format!("panel {k}: plot {plot:?} outside the canvas"));
        }
        for r in &p.labels {
            if !plot.contains(r) {
                say(format!("panel {k}: label {r:?} outside the plot {plot:?}"));
            }
            let foreign = count(t, &t.no_overlays, *r, |_| true);
            if foreign > 0 {
                say(format!(
                    "panel {k}: {foreign} pixels of data under the label {r:?}"
                ));
            }
        }
        all_labels.extend(p.labels.iter().chain(&p.names).copied());
        if let Some(l) = p.legend {
            if !plot.contains(&l) {
                say(format!("panel {k}: legend {l:?} outside the plot {plot:?}"));
            }
            let under = count(t, &t.no_legends, l.inflate(1), |_| true);
            if under > 0 {
                say(format!(
                    "panel {k}: the legend {l:?} covers {under} pixels of data"
                ));
            }
            if let Some(r) = p.labels.iter().chain(&p.names).find(|r| r.intersects(&l)) {
                say(format!(
                    "panel {k}: the legend {l:?} overlaps the label {r:?}"
                ));
            }
        }
    }
    for (i, a) in all_labels.iter().enumerate() {
        if let Some(b) = all_labels[i + 1..].iter().find(|b| a.intersects(b)) {
            say(format!("labels {a:?} and {b:?} overlap"));
        }
    }
    // Outside the legends, the figure is the same with and without them.
    let legends: Vec<Rect> = t.layout.panels.iter().filter_map(|p| p.legend).collect();
    let mut differ = 0;
    for y in 0..t.size.1 as i32 {
        for x in 0..t.size.0 as i32 {
            if legends.iter().any(|l| l.contains_point((x, y))) {
                continue;
            }
            if t.px(&t.whole, (x, y)) != t.px(&t.no_legends, (x, y)) {
                differ += 1;
            }
        }
    }
    if differ > 0 {
        say(format!(
            "{differ} pixels outside the legends' boxes belong to a legend"
        ));
    }
    out
}

/// The pixels of `img` in `r` (clipped to the canvas) that are not background and pass `keep`.
fn count(t: &Thrice, img: &[u8], r: Rect, keep: impl Fn([u8; 3]) -> bool) -> usize {
    let r = r.clip(&Rect::at((0, 0), t.size));
    let mut n = 0;
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let p = t.px(img, (x, y));
            if !is_background(p) && keep(p) {
                n += 1;
            }
        }
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_all<R: Sync>(what: &str, figs: &[crate::plots::Figure<R>], r: &R) -> usize {
        use rayon::prelude::*;
        let found: Vec<(String, Vec<String>)> = figs
            .par_iter()
            .filter(|f| (f.data)(r).is_some())
            .map(|f| {
                let t = thrice(SIZE, |a| (f.draw_png)(r, a));
                let mut p = problems(&format!("{what} {}", f.id), &t);
                if !t.layout.panels.iter().any(|p| p.legend.is_some()) {
                    p.push(format!("{what} {}: no legend", f.id));
                }
                (f.id.to_string(), p)
            })
            .collect();
        let bad: Vec<&String> = found.iter().flat_map(|(_, p)| p).collect();
        assert!(bad.is_empty(), "{bad:#?}");
        found.len()
    }

    #[test]
    fn every_figure_of_the_paper_has_its_legend_and_labels_where_they_cover_no_data() {
        let n = check_all("paper", &crate::plots::paper::registry(), paper());
        // Every figure but the exact ones (report --exact) is drawn.
        assert_eq!(n, 25);
    }

    #[test]
    fn every_exact_figure_has_its_legend_where_it_covers_no_data() {
        let figs: Vec<_> = crate::plots::paper::registry()
            .into_iter()
            .filter(|f| f.id.starts_with("exact"))
            .collect();
        let n = check_all("paper --exact", &figs, paper_exact());
        assert_eq!(n, 12);
    }

    #[test]
    fn every_figure_of_the_loop_reports_has_its_legends_where_they_cover_no_data() {
        for (i, r) in loops().iter().enumerate() {
            let n = check_all(&format!("loop {i}"), &crate::plots::loops::registry(), r);
            assert_eq!(n, 6, "loop {i}");
        }
    }

    #[test]
    fn the_region_figures_of_a_study_have_their_legend_above_the_cells() {
        let (_, s) = study();
        assert_eq!(s.conditions.len(), 2);
        for c in &s.conditions {
            let t = thrice(crate::plots::study::SIZE, |a| {
                crate::plots::study::region(s, c, a)
            });
            let p = problems(&format!("region {}", c.index), &t);
            assert!(p.is_empty(), "{p:#?}");
            let panel = &t.layout.panels[0];
            let (legend, plot) = (panel.legend.unwrap(), panel.plot.unwrap());
            // Above every cell: the legend's bottom is over the top row of cells, whose middle
            // the grid's top index marks.
            assert!(
                legend.y1 < plot.y0 + plot.height() / 4,
                "{legend:?} {plot:?}"
            );
        }
    }

    #[test]
    fn the_checks_see_a_legend_over_data_and_a_legend_drawn_outside_its_box() {
        // A line under a legend's box, and a legend drawn a little off its box: both reported.
        use plotters::prelude::{Color, PathElement, BLACK, RED};
        let draw = |shift: i32| {
            move |a: &PngArea<'_>| -> Drawn {
                use crate::plots::layout::{Body, Fit, Panel};
                use crate::plots::legend::{Key, Legend};
                use crate::plots::marks::Stroke;
                a.draw(&PathElement::new(
                    vec![(0, 50), (200, 50)],
                    BLACK.stroke_width(2),
                ))?;
                let mut legend = Legend::new();
                legend.add(Key::Line(Stroke::solid(RED, 2)), "x");
                let fit = Fit {
                    attempt: 0,
                    labels: Vec::new(),
                    legend: Some((Rect::at((40 + shift, 30), (60, 40)), 1)),
                    covered: 0,
                };
                let body = Body::new(Rect::at((0, 0), (200, 100)));
                let mut p: Panel = crate::plots::layout::finish(a, &fit, &legend, &body)?;
                p.legend = Some(Rect::at((40, 30), (60, 40)));
                Ok(Layout::one(p))
            }
        };
        let t = thrice((200, 100), draw(0));
        let p = problems("probe", &t);
        assert!(p.iter().any(|s| s.contains("covers")), "{p:?}");
        assert!(
            !p.iter().any(|s| s.contains("outside the legends")),
            "{p:?}"
        );
        let t = thrice((200, 100), draw(10));
        let p = problems("probe", &t);
        assert!(p.iter().any(|s| s.contains("outside the legends")), "{p:?}");
    }
}
