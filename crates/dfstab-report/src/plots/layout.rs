//! Where the legend and the text labels of a figure go: where they cover no data.
//!
//! A panel of a figure is drawn by a *body* function, generic in the drawing backend, that draws
//! the axes and the data and returns the plot area and the labels it asks for ([`Body`]). [`fit`]
//! first draws the body on an [`InkBackend`], which records every pixel the data put ink on
//! (white and the grid colours are not ink), then places each label beside its anchor where its
//! box meets no ink and no other label, and then the legend box where it meets no ink (preferring
//! the plot's corners, the upper ones first). A body can be drawn in several *attempts* (more
//! head room above the data, say): the first attempt where the legend fits is taken. [`finish`]
//! then draws the labels and the legend on the real backend after the body has been drawn there,
//! and returns where everything went ([`Panel`]), which the tests check against the pixels of the
//! figure drawn with and without its legend, and which the pages hand to the browser test.
//!
//! [`crate::plots`]' `panel!` macro runs the two passes for one panel.

use std::cell::Cell;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};
use serde::Serialize;

use super::legend::Legend;
use super::marks::Mark;
use super::style::{font, GRID, GRID_BOLD};
use super::DrawError;

/// A rectangle of pixels `[x0, x1) x [y0, y1)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct Rect {
    /// Left edge (included).
    pub x0: i32,
    /// Top edge (included).
    pub y0: i32,
    /// Right edge (excluded).
    pub x1: i32,
    /// Bottom edge (excluded).
    pub y1: i32,
}

impl Rect {
    /// The rectangle of width `w` and height `h` with its top left corner at `(x, y)`.
    pub fn at((x, y): (i32, i32), (w, h): (u32, u32)) -> Self {
        Rect {
            x0: x,
            y0: y,
            x1: x + w as i32,
            y1: y + h as i32,
        }
    }

    /// Width, pixels.
    pub fn width(&self) -> i32 {
        self.x1 - self.x0
    }

    /// Height, pixels.
    pub fn height(&self) -> i32 {
        self.y1 - self.y0
    }

    /// Whether `other` lies inside this rectangle.
    pub fn contains(&self, other: &Rect) -> bool {
        other.x0 >= self.x0 && other.y0 >= self.y0 && other.x1 <= self.x1 && other.y1 <= self.y1
    }

    /// Whether the pixel `(x, y)` is in the rectangle.
    pub fn contains_point(&self, (x, y): (i32, i32)) -> bool {
        x >= self.x0 && x < self.x1 && y >= self.y0 && y < self.y1
    }

    /// Whether the two rectangles share a pixel.
    pub fn intersects(&self, other: &Rect) -> bool {
        self.x0 < other.x1 && other.x0 < self.x1 && self.y0 < other.y1 && other.y0 < self.y1
    }

    /// The rectangle grown by `d` pixels on every side (shrunk for negative `d`).
    pub fn inflate(&self, d: i32) -> Rect {
        Rect {
            x0: self.x0 - d,
            y0: self.y0 - d,
            x1: self.x1 + d,
            y1: self.y1 + d,
        }
    }

    /// The rectangle moved by `(dx, dy)`.
    pub fn shift(&self, (dx, dy): (i32, i32)) -> Rect {
        Rect {
            x0: self.x0 + dx,
            y0: self.y0 + dy,
            x1: self.x1 + dx,
            y1: self.y1 + dy,
        }
    }

    /// The part of the rectangle inside `other` (empty rectangles have `x1 <= x0` or
    /// `y1 <= y0`).
    pub fn clip(&self, other: &Rect) -> Rect {
        Rect {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        }
    }
}

/// Where the parts of one panel of a figure went, in pixels of the whole figure.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Panel {
    /// The plot area (inside the axes).
    pub plot: Option<Rect>,
    /// The legend box, if the panel has a legend.
    pub legend: Option<Rect>,
    /// The boxes of the text labels placed beside the data where they cover none.
    pub labels: Vec<Rect>,
    /// The boxes of the names the panel's body placed itself (band names above a plot, say).
    pub names: Vec<Rect>,
}

/// Where the parts of a figure went: one [`Panel`] per chart.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Layout {
    /// The panels, in drawing order.
    pub panels: Vec<Panel>,
}

impl Layout {
    /// The layout of a figure of one panel.
    pub fn one(p: Panel) -> Self {
        Layout { panels: vec![p] }
    }
}

/// The colours that are not ink: the paper and the grid lines.
pub const BACKGROUND: [RGBColor; 3] = [WHITE, GRID, GRID_BOLD];

/// Whether a pixel of colour `c` (opaque enough to be seen) is ink.
pub fn is_ink(c: BackendColor) -> bool {
    c.alpha >= 0.3 && !BACKGROUND.iter().any(|b| (b.0, b.1, b.2) == c.rgb)
}

/// A drawing backend that records which pixels receive ink ([`is_ink`]) and draws nothing.
pub struct InkBackend<'a> {
    cells: &'a mut [bool],
    size: (u32, u32),
}

impl<'a> InkBackend<'a> {
    /// A backend of `size` pixels recording into `cells` (row by row, `size.0 * size.1` of them).
    pub fn new(cells: &'a mut [bool], size: (u32, u32)) -> Self {
        debug_assert_eq!(cells.len(), (size.0 * size.1) as usize);
        InkBackend { cells, size }
    }
}

impl DrawingBackend for InkBackend<'_> {
    type ErrorType = std::convert::Infallible;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        (x, y): BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let (w, h) = (self.size.0 as i32, self.size.1 as i32);
        if x >= 0 && y >= 0 && x < w && y < h && is_ink(color) {
            self.cells[(y * w + x) as usize] = true;
        }
        Ok(())
    }
}

/// The ink of a drawn body, with a summed-area table for counting ink in rectangles.
struct Ink {
    w: i32,
    h: i32,
    cells: Vec<bool>,
}

impl Ink {
    fn canvas(&self) -> Rect {
        Rect {
            x0: 0,
            y0: 0,
            x1: self.w,
            y1: self.h,
        }
    }

    /// Pixels of ink in `r` (counted directly).
    fn count(&self, r: Rect) -> u32 {
        let r = r.clip(&self.canvas());
        let mut n = 0;
        for y in r.y0..r.y1 {
            let row = &self.cells[(y * self.w) as usize..((y + 1) * self.w) as usize];
            n += row[r.x0.max(0) as usize..r.x1.max(r.x0) as usize]
                .iter()
                .filter(|&&c| c)
                .count() as u32;
        }
        n
    }

    /// Marks `r` as ink.
    fn fill(&mut self, r: Rect) {
        let r = r.clip(&self.canvas());
        for y in r.y0..r.y1 {
            for x in r.x0..r.x1 {
                self.cells[(y * self.w + x) as usize] = true;
            }
        }
    }

    /// The summed-area table: `t[(y) * (w + 1) + x]` is the ink in `[0, x) x [0, y)`.
    fn table(&self) -> Table {
        let (w, h) = (self.w as usize, self.h as usize);
        let mut t = vec![0u32; (w + 1) * (h + 1)];
        for y in 0..h {
            let mut row = 0u32;
            for x in 0..w {
                row += u32::from(self.cells[y * w + x]);
                t[(y + 1) * (w + 1) + x + 1] = t[y * (w + 1) + x + 1] + row;
            }
        }
        Table {
            w: self.w,
            h: self.h,
            t,
        }
    }
}

/// A summed-area table of ink.
struct Table {
    w: i32,
    h: i32,
    t: Vec<u32>,
}

impl Table {
    fn count(&self, r: Rect) -> u32 {
        let x0 = r.x0.clamp(0, self.w) as usize;
        let x1 = r.x1.clamp(0, self.w) as usize;
        let y0 = r.y0.clamp(0, self.h) as usize;
        let y1 = r.y1.clamp(0, self.h) as usize;
        if x1 <= x0 || y1 <= y0 {
            return 0;
        }
        let s = self.w as usize + 1;
        self.t[y1 * s + x1] + self.t[y0 * s + x0] - self.t[y0 * s + x1] - self.t[y1 * s + x0]
    }
}

/// Where a label may go relative to its anchor.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// Above and to the right.
    UpRight,
    /// Below and to the right.
    DownRight,
    /// Above and to the left.
    UpLeft,
    /// Below and to the left.
    DownLeft,
    /// To the right, centred.
    Right,
    /// To the left, centred.
    Left,
    /// Above, centred.
    Up,
    /// Below, centred.
    Down,
}

/// Every side, in the default order of preference.
pub const SIDES: [Side; 8] = [
    Side::UpRight,
    Side::DownRight,
    Side::UpLeft,
    Side::DownLeft,
    Side::Right,
    Side::Left,
    Side::Up,
    Side::Down,
];

/// A text label a body asks for: its text and style, and the points (pixels relative to the
/// panel's area) it may be put beside, in order of preference.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The text.
    pub text: String,
    /// Font size, points.
    pub size: u32,
    /// Colour.
    pub color: RGBColor,
    /// The anchors, in order of preference.
    pub anchors: Vec<(i32, i32)>,
    /// The sides of an anchor it may go, in order of preference.
    pub sides: Vec<Side>,
    /// Distance from the anchor to the box, pixels.
    pub gap: i32,
    /// A marker drawn at the anchor the label is put at.
    pub mark: Option<Mark>,
    /// Whether the label may go farther from its anchor (up to 100 pixels more than `gap`) with
    /// a leader line to it when there is no room nearer.
    pub far: bool,
}

impl Label {
    /// A label of `text` in `color` at one of `anchors`, on any side, 5 pixels away.
    pub fn new(
        text: impl Into<String>,
        size: u32,
        color: RGBColor,
        anchors: Vec<(i32, i32)>,
    ) -> Self {
        Label {
            text: text.into(),
            size,
            color,
            anchors,
            sides: SIDES.to_vec(),
            gap: 5,
            mark: None,
            far: false,
        }
    }

    /// The same label, allowed farther from its anchor with a leader line.
    pub fn far(mut self) -> Self {
        self.far = true;
        self
    }

    /// The same label with `mark` drawn at the anchor it is put at (the gap grows to clear it).
    pub fn marked(mut self, mark: Mark) -> Self {
        self.gap = self.gap.max(mark.size as i32 + 3);
        self.mark = Some(mark);
        self
    }

    /// The same label, on the sides `sides` only.
    pub fn on(mut self, sides: &[Side]) -> Self {
        self.sides = sides.to_vec();
        self
    }
}

/// A label with its place: the top left corner of its text box, pixels relative to the area.
#[derive(Debug, Clone, PartialEq)]
pub struct Placed {
    /// The text.
    pub text: String,
    /// Font size, points.
    pub size: u32,
    /// Colour.
    pub color: RGBColor,
    /// The text's box.
    pub rect: Rect,
    /// The anchor it was put at.
    pub anchor: (i32, i32),
    /// The marker drawn at the anchor.
    pub mark: Option<Mark>,
    /// Whether a leader line joins the anchor to the box (a label put far from its anchor).
    pub leader: bool,
}

/// What a body drew: its plot area, the labels it asks [`fit`] to place, the boxes of labels it
/// placed and drew itself, and where the legend may go (the plot area by default); pixels
/// relative to the panel's area.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Body {
    /// The plot area.
    pub plot: Rect,
    /// Labels to place.
    pub labels: Vec<Label>,
    /// Boxes of text the body placed itself (recorded in the [`Panel`]).
    pub fixed: Vec<Rect>,
    /// The region the legend must lie in, if not the plot area.
    pub legend_region: Option<Rect>,
}

impl Body {
    /// A body with plot area `plot` and nothing else.
    pub fn new(plot: Rect) -> Self {
        Body {
            plot,
            ..Default::default()
        }
    }
}

/// The plot area of `chart`, pixels relative to `area`.
pub fn plot_rect<DB: DrawingBackend, CT: plotters::coord::CoordTranslate>(
    chart: &ChartContext<'_, DB, CT>,
    area: &DrawingArea<DB, Shift>,
) -> Rect {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let (bx, by) = area.get_base_pixel();
    Rect {
        x0: xr.start - bx,
        y0: yr.start - by,
        x1: xr.end - bx,
        y1: yr.end - by,
    }
}

/// The pixel of the data point `p` of `chart`, relative to `area`.
pub fn pixel<DB, X, Y>(
    chart: &ChartContext<'_, DB, Cartesian2d<X, Y>>,
    area: &DrawingArea<DB, Shift>,
    p: (X::ValueType, Y::ValueType),
) -> (i32, i32)
where
    DB: DrawingBackend,
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
{
    let (x, y) = chart.backend_coord(&p);
    let (bx, by) = area.get_base_pixel();
    (x - bx, y - by)
}

/// The result of [`fit`]: the attempt taken, the labels placed, and the legend's box and column
/// count (`None` without a legend).
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The attempt of the body to draw.
    pub attempt: usize,
    /// The labels placed (a label with no free place is left out).
    pub labels: Vec<Placed>,
    /// The legend's box (relative to the area) and its column count.
    pub legend: Option<(Rect, usize)>,
    /// Pixels of ink under the legend (0 unless no attempt had room for it).
    pub covered: u32,
}

/// The box of a label of size `(w, h)` on `side` of `anchor`, `gap` pixels away.
fn label_box((ax, ay): (i32, i32), (w, h): (i32, i32), side: Side, gap: i32) -> Rect {
    let (x, y) = match side {
        Side::UpRight => (ax + gap, ay - gap - h),
        Side::DownRight => (ax + gap, ay + gap),
        Side::UpLeft => (ax - gap - w, ay - gap - h),
        Side::DownLeft => (ax - gap - w, ay + gap),
        Side::Right => (ax + gap, ay - h / 2),
        Side::Left => (ax - gap - w, ay - h / 2),
        Side::Up => (ax - w / 2, ay - gap - h),
        Side::Down => (ax - w / 2, ay + gap),
    };
    Rect::at((x, y), (w as u32, h as u32))
}

/// Places the labels one by one at their first free place (no ink within a pixel of the box,
/// inside the plot area), marking each placed box as ink.
fn place_labels(ink: &mut Ink, plot: Rect, labels: &[Label], sizes: &[(u32, u32)]) -> Vec<Placed> {
    let inside = plot.inflate(-2);
    let mut out = Vec::new();
    for (l, &(w, h)) in labels.iter().zip(sizes) {
        let size = (w as i32, h as i32);
        let extra: &[i32] = if l.far { &[0, 20, 40, 70, 100] } else { &[0] };
        let found = extra.iter().find_map(|&more| {
            l.anchors.iter().find_map(|&a| {
                l.sides.iter().find_map(|&s| {
                    let r = label_box(a, size, s, l.gap + more);
                    (inside.contains(&r) && ink.count(r.inflate(1)) == 0).then_some((
                        r,
                        a,
                        more > 0,
                    ))
                })
            })
        });
        if let Some((r, a, leader)) = found {
            ink.fill(r.inflate(1));
            if let Some(m) = l.mark {
                let s = m.size as i32;
                ink.fill(Rect::at(
                    (a.0 - s, a.1 - s),
                    (2 * s as u32 + 1, 2 * s as u32 + 1),
                ));
            }
            out.push(Placed {
                text: l.text.clone(),
                size: l.size,
                color: l.color,
                rect: r,
                anchor: a,
                mark: l.mark,
                leader,
            });
        }
    }
    out
}

/// How far a legend box `r` is from the nearest corner of `region` (the lower corners count
/// 40 pixels farther).
fn corner_distance(r: &Rect, region: &Rect) -> f64 {
    let d = |dx: i32, dy: i32| f64::from(dx).hypot(f64::from(dy));
    let left = r.x0 - region.x0;
    let right = region.x1 - r.x1;
    let top = r.y0 - region.y0;
    let bottom = region.y1 - r.y1;
    d(left, top)
        .min(d(right, top))
        .min(d(left, bottom) + 40.0)
        .min(d(right, bottom) + 40.0)
}

/// The place for a box of `size` in `region` with the least ink within 4 pixels of it, nearest a
/// corner among equals: `(box, ink)`; `None` when it does not fit in the region.
fn place_box(table: &Table, region: Rect, (w, h): (u32, u32)) -> Option<(Rect, u32)> {
    let (w, h) = (w as i32, h as i32);
    if w > region.width() || h > region.height() {
        return None;
    }
    let step = 4;
    let xs = (region.x0..=region.x1 - w)
        .step_by(step)
        .chain([region.x1 - w]);
    let mut best: Option<(u32, f64, Rect)> = None;
    for x in xs {
        let ys = (region.y0..=region.y1 - h)
            .step_by(step)
            .chain([region.y1 - h]);
        for y in ys {
            let r = Rect::at((x, y), (w as u32, h as u32));
            let n = table.count(r.inflate(4));
            let score = corner_distance(&r, &region);
            if best.is_none_or(|(bn, bs, _)| (n, score) < (bn, bs)) {
                best = Some((n, score, r));
            }
        }
    }
    best.map(|(n, _, r)| (r, n))
}

thread_local! {
    /// What is left out of the figures drawn on this thread: 0 nothing, 1 the legends, 2 the
    /// legends and the placed labels (see [`with_legends_hidden`], [`with_overlays_hidden`]).
    static HIDDEN: Cell<u8> = const { Cell::new(0) };
}

fn hidden_while<T>(level: u8, f: impl FnOnce() -> T) -> T {
    let before = HIDDEN.with(|h| h.replace(level));
    let out = f();
    HIDDEN.with(|h| h.set(before));
    out
}

/// Runs `f` with legends placed but not drawn on this thread: the figure as it would be without
/// its legends, for checking that nothing but background lies under a legend's box.
pub fn with_legends_hidden<T>(f: impl FnOnce() -> T) -> T {
    hidden_while(1, f)
}

/// Runs `f` with legends and placed labels (with their markers and leaders) laid out but not
/// drawn on this thread, for checking that nothing but background lies under a label's box.
pub fn with_overlays_hidden<T>(f: impl FnOnce() -> T) -> T {
    hidden_while(2, f)
}

/// Draws `body` in attempt after attempt (`attempts` of them, at least one) on an
/// [`InkBackend`] of `area`'s size, places its labels, and takes the first attempt where the
/// legend fits without covering ink (in the first of its column counts that does); if none
/// does, the attempt and place where it covers the least ink.
///
/// # Errors
///
/// The body's, or the font's.
pub fn fit<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    legend: &Legend,
    attempts: usize,
    body: impl Fn(&DrawingArea<InkBackend<'_>, Shift>, usize) -> Result<Body, DrawError>,
) -> Result<Fit, DrawError> {
    let (w, h) = area.dim_in_pixel();
    let mut best: Option<Fit> = None;
    let mut last = None;
    for attempt in 0..attempts.max(1) {
        let mut cells = vec![false; (w * h) as usize];
        let (b, label_sizes, legend_sizes) = {
            let ink_area = InkBackend::new(&mut cells, (w, h)).into_drawing_area();
            let b = body(&ink_area, attempt)?;
            let label_sizes = b
                .labels
                .iter()
                .map(|l| {
                    ink_area
                        .estimate_text_size(&l.text, &font(l.size))
                        .map_err(|e| DrawError(e.to_string()))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let legend_sizes = legend
                .column_options()
                .iter()
                .map(|&c| Ok((c, legend.size(&ink_area, c)?)))
                .collect::<Result<Vec<_>, DrawError>>()?;
            (b, label_sizes, legend_sizes)
        };
        let mut ink = Ink {
            w: w as i32,
            h: h as i32,
            cells,
        };
        let labels = place_labels(&mut ink, b.plot, &b.labels, &label_sizes);
        if legend.is_empty() {
            return Ok(Fit {
                attempt,
                labels,
                legend: None,
                covered: 0,
            });
        }
        let table = ink.table();
        let region = b.legend_region.unwrap_or(b.plot).inflate(-6);
        if let Some(&(cols, size)) = legend_sizes.first() {
            last = Some(Fit {
                attempt,
                labels: labels.clone(),
                legend: Some((Rect::at((region.x0, region.y0), size), cols)),
                covered: u32::MAX,
            });
        }
        for &(cols, size) in &legend_sizes {
            let Some((r, n)) = place_box(&table, region, size) else {
                continue;
            };
            let fit = Fit {
                attempt,
                labels: labels.clone(),
                legend: Some((r, cols)),
                covered: n,
            };
            if n == 0 {
                return Ok(fit);
            }
            if best.as_ref().is_none_or(|b| n < b.covered) {
                best = Some(fit);
            }
        }
    }
    // A legend larger than its region: at the region's top left, flagged as covering everything
    // (the layout checks report it).
    best.or(last)
        .ok_or_else(|| DrawError("a legend without column counts".into()))
}

/// Draws the labels and the legend `fit` placed on `area` (after `body` was drawn there) and
/// returns where the panel's parts went, in pixels of the whole figure.
///
/// # Errors
///
/// The drawing backend's.
pub fn finish<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fit: &Fit,
    legend: &Legend,
    body: &Body,
) -> Result<Panel, DrawError>
where
    DB::ErrorType: 'static,
{
    let hidden = HIDDEN.with(Cell::get);
    for l in fit.labels.iter().filter(|_| hidden < 2) {
        if let Some(m) = l.mark {
            area.draw(&m.at(l.anchor))?;
        }
        if l.leader {
            let r = l.rect.inflate(2);
            let end = (
                l.anchor.0.clamp(r.x0, r.x1 - 1),
                l.anchor.1.clamp(r.y0, r.y1 - 1),
            );
            area.draw(&PathElement::new(
                vec![l.anchor, end],
                l.color.stroke_width(1),
            ))?;
        }
        area.draw(&Text::new(
            l.text.clone(),
            (l.rect.x0, l.rect.y0),
            font(l.size)
                .color(&l.color)
                .pos(Pos::new(HPos::Left, VPos::Top)),
        ))?;
    }
    if let Some((r, cols)) = fit.legend {
        if hidden < 1 {
            legend.draw(area, r, cols)?;
        }
    }
    let base = area.get_base_pixel();
    Ok(Panel {
        plot: Some(body.plot.shift(base)),
        legend: fit.legend.map(|(r, _)| r.shift(base)),
        labels: fit.labels.iter().map(|l| l.rect.shift(base)).collect(),
        names: body.fixed.iter().map(|r| r.shift(base)).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ink_with(w: i32, h: i32, marks: &[Rect]) -> Ink {
        let mut ink = Ink {
            w,
            h,
            cells: vec![false; (w * h) as usize],
        };
        for r in marks {
            ink.fill(*r);
        }
        ink
    }

    #[test]
    fn the_summed_area_table_counts_as_a_direct_count_does() {
        let ink = ink_with(
            50,
            40,
            &[Rect::at((3, 4), (10, 5)), Rect::at((20, 20), (30, 30))],
        );
        let t = ink.table();
        for r in [
            Rect::at((0, 0), (50, 40)),
            Rect::at((5, 5), (20, 20)),
            Rect::at((-5, -5), (12, 12)),
            Rect::at((45, 35), (20, 20)),
            Rect::at((14, 0), (5, 40)),
        ] {
            assert_eq!(t.count(r), ink.count(r), "{r:?}");
        }
        assert_eq!(t.count(Rect::at((0, 0), (50, 40))), 50 + 30 * 20);
    }

    #[test]
    fn a_box_goes_to_the_free_corner_and_overlaps_no_ink() {
        // Ink in the upper left quarter: the box goes to the upper right corner.
        let ink = ink_with(200, 100, &[Rect::at((0, 0), (100, 50))]);
        let region = Rect::at((0, 0), (200, 100));
        let (r, n) = place_box(&ink.table(), region, (60, 30)).unwrap();
        assert_eq!(n, 0);
        assert_eq!((r.x1, r.y0), (200, 0), "{r:?}");
        // No room anywhere: the least-covered place is returned with its count.
        let full = ink_with(200, 100, &[region]);
        let (_, n) = place_box(&full.table(), region, (60, 30)).unwrap();
        assert!(n > 0);
        assert!(place_box(&ink.table(), region, (300, 30)).is_none());
    }

    #[test]
    fn labels_avoid_ink_and_each_other() {
        let mut ink = ink_with(200, 100, &[Rect::at((0, 48), (200, 4))]);
        let plot = Rect::at((0, 0), (200, 100));
        let label = |x| Label::new("x", 10, BLACK, vec![(x, 50)]);
        let labels = [label(50), label(52), label(54)];
        let placed = place_labels(&mut ink, plot, &labels, &[(30, 12); 3]);
        assert!(placed.len() >= 2, "{placed:?}");
        for (i, a) in placed.iter().enumerate() {
            assert!(!a.rect.intersects(&Rect::at((0, 48), (200, 4))), "{a:?}");
            for b in &placed[i + 1..] {
                assert!(!a.rect.intersects(&b.rect), "{a:?} {b:?}");
            }
        }
    }
}
