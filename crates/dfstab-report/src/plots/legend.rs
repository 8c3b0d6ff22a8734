//! The legend box every figure uses: entries of a key (a line in its real style, a marker, both,
//! or a colour patch) and a text, laid out in one or more columns, measured with the figure's
//! font so that [`super::layout`] can place it where it covers no data, and drawn at the place
//! chosen.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::layout::Rect;
use super::marks::{Mark, Stroke};
use super::style::{font, LEGEND};
use super::{Draw, DrawError};

/// What a legend entry shows before its text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Key {
    /// A line, solid or dashed as drawn.
    Line(Stroke),
    /// A marker.
    Mark(Mark),
    /// A line with a marker on it.
    LineMark(Stroke, Mark),
    /// Two lines, one above the other (a thick and a thin line, say).
    Pair(Stroke, Stroke),
    /// A filled colour patch (a region's fill).
    Patch(RGBColor),
}

/// Width of a key, pixels.
const KEY: i32 = 28;
/// Space between a key and its text, and between columns, pixels.
const GAP: i32 = 8;
/// Padding inside the box, pixels.
const PAD: i32 = 8;

/// A legend: its entries in order, and the column counts it may be laid out in (in order of
/// preference).
#[derive(Debug, Clone, PartialEq)]
pub struct Legend {
    entries: Vec<(Key, String)>,
    columns: Vec<usize>,
    size: u32,
}

impl Default for Legend {
    fn default() -> Self {
        Legend {
            entries: Vec::new(),
            columns: vec![1, 2],
            size: LEGEND,
        }
    }
}

impl Legend {
    /// An empty legend laid out in one column, else two.
    pub fn new() -> Self {
        Self::default()
    }

    /// The same legend laid out in `cols` columns (in order of preference).
    pub fn columns(mut self, cols: &[usize]) -> Self {
        self.columns = cols.iter().copied().filter(|&c| c > 0).collect();
        if self.columns.is_empty() {
            self.columns.push(1);
        }
        self
    }

    /// The same legend with text of `size` points.
    pub fn text_size(mut self, size: u32) -> Self {
        self.size = size;
        self
    }

    /// Adds an entry.
    pub fn add(&mut self, key: Key, text: impl Into<String>) -> &mut Self {
        self.entries.push((key, text.into()));
        self
    }

    /// The entries, in order.
    pub fn entries(&self) -> &[(Key, String)] {
        &self.entries
    }

    /// Whether the legend has no entry.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// The column counts to try, in order.
    pub fn column_options(&self) -> &[usize] {
        &self.columns
    }

    fn row_height(&self) -> i32 {
        (self.size as i32 + 7).max(20)
    }

    /// The widths of the columns and the box's size in pixels, laid out in `cols` columns (row by
    /// row: entry `i` in column `i % cols`).
    fn measure<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        cols: usize,
    ) -> Result<(Vec<i32>, (u32, u32)), DrawError> {
        let cols = cols.clamp(1, self.entries.len().max(1));
        let style = font(self.size);
        let mut widths = vec![0i32; cols];
        for (i, (_, text)) in self.entries.iter().enumerate() {
            let (w, _) = area
                .estimate_text_size(text, &style)
                .map_err(|e| DrawError(e.to_string()))?;
            let c = i % cols;
            widths[c] = widths[c].max(KEY + GAP + w as i32);
        }
        let rows = self.entries.len().div_ceil(cols) as i32;
        let w = 2 * PAD + widths.iter().sum::<i32>() + GAP * (cols as i32 - 1);
        let h = 2 * PAD - 4 + rows * self.row_height();
        Ok((widths, (w.max(0) as u32, h.max(0) as u32)))
    }

    /// The box's size in pixels laid out in `cols` columns.
    ///
    /// # Errors
    ///
    /// The font's, when a text cannot be measured.
    pub fn size<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        cols: usize,
    ) -> Result<(u32, u32), DrawError> {
        Ok(self.measure(area, cols)?.1)
    }

    /// The box of every entry's key when the legend is drawn in `cols` columns in the box `at`
    /// (pixels relative to `area`), in entry order.
    ///
    /// # Errors
    ///
    /// The font's, when a text cannot be measured.
    pub fn key_boxes<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        at: Rect,
        cols: usize,
    ) -> Result<Vec<Rect>, DrawError> {
        let (widths, _) = self.measure(area, cols)?;
        Ok((0..self.entries.len())
            .map(|i| {
                let (x, y) = self.key_at(&widths, at, i);
                Rect::at((x, y - 8), (KEY as u32 + 1, 17))
            })
            .collect())
    }

    /// The left end of entry `i`'s key, in the middle of its row.
    fn key_at(&self, widths: &[i32], at: Rect, i: usize) -> (i32, i32) {
        let cols = widths.len();
        let (r, c) = ((i / cols) as i32, i % cols);
        let rh = self.row_height();
        let x = at.x0 + PAD + widths[..c].iter().sum::<i32>() + GAP * c as i32;
        let y = at.y0 + PAD - 2 + r * rh + rh / 2;
        (x, y)
    }

    /// Draws the legend in `cols` columns in the box `at` (pixels relative to `area`).
    ///
    /// # Errors
    ///
    /// The drawing backend's.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        at: Rect,
        cols: usize,
    ) -> Draw
    where
        DB::ErrorType: 'static,
    {
        let (widths, _) = self.measure(area, cols)?;
        area.draw(&Rectangle::new(
            [(at.x0, at.y0), (at.x1 - 1, at.y1 - 1)],
            WHITE.mix(0.92).filled(),
        ))?;
        area.draw(&Rectangle::new(
            [(at.x0, at.y0), (at.x1 - 1, at.y1 - 1)],
            BLACK.stroke_width(1),
        ))?;
        for (i, (key, text)) in self.entries.iter().enumerate() {
            let (x, y) = self.key_at(&widths, at, i);
            draw_key(area, key, (x, y))?;
            area.draw(&Text::new(
                text.clone(),
                (x + KEY + GAP, y),
                font(self.size).pos(Pos::new(HPos::Left, VPos::Center)),
            ))?;
        }
        Ok(())
    }
}

/// Draws a key whose left end is at `(x, y)` (the middle of its row).
fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    key: &Key,
    (x, y): (i32, i32),
) -> Draw
where
    DB::ErrorType: 'static,
{
    let line = |s: &Stroke| -> Draw {
        for (a, b) in s.key_segments(KEY) {
            area.draw(&PathElement::new(
                vec![(x + a, y), (x + b, y)],
                s.color.stroke_width(s.width),
            ))?;
        }
        Ok(())
    };
    match key {
        Key::Line(s) => line(s)?,
        Key::Mark(m) => area.draw(&m.at((x + KEY / 2, y)))?,
        Key::LineMark(s, m) => {
            line(s)?;
            area.draw(&m.at((x + KEY / 2, y)))?;
        }
        Key::Pair(a, b) => {
            for (s, dy) in [(a, -4), (b, 4)] {
                for (x0, x1) in s.key_segments(KEY) {
                    area.draw(&PathElement::new(
                        vec![(x + x0, y + dy), (x + x1, y + dy)],
                        s.color.stroke_width(s.width),
                    ))?;
                }
            }
        }
        Key::Patch(c) => area.draw(&Rectangle::new(
            [(x + 2, y - 7), (x + KEY - 2, y + 7)],
            c.filled(),
        ))?,
    }
    Ok(())
}
