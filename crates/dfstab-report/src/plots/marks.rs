//! Markers and line styles, shared by the data and the legend keys so that a key shows exactly
//! what the data look like: a [`Mark`] (shape, size, colour, filled or open, optional outline)
//! drawn at a point by [`MarkAt`], and a [`Stroke`] (colour, width, solid or dashed) drawn along
//! a polyline of a chart or as a short key.

use plotters::coord::CoordTranslate;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};

use super::Draw;

/// The shape of a marker.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A circle.
    Circle,
    /// An axis-aligned square.
    Square,
    /// A triangle pointing up.
    Triangle,
    /// A square standing on a corner.
    Diamond,
    /// A diagonal cross (×).
    Cross,
}

/// A marker: its shape, half-size in pixels, colour, and whether it is filled (else drawn open
/// with a line of `width` pixels), with an optional outline (a filled shape one pixel larger
/// drawn under it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    /// The shape.
    pub shape: Shape,
    /// Half-size (radius), pixels.
    pub size: u32,
    /// Colour.
    pub color: RGBColor,
    /// Filled, or open.
    pub filled: bool,
    /// Line width of an open shape or a cross, pixels.
    pub width: u32,
    /// Colour of an outline drawn under the mark, one pixel larger (open marks and crosses: a
    /// line two pixels wider).
    pub outline: Option<RGBColor>,
}

impl Mark {
    /// A filled marker.
    pub fn filled(shape: Shape, size: u32, color: RGBColor) -> Self {
        Mark {
            shape,
            size,
            color,
            filled: true,
            width: 1,
            outline: None,
        }
    }

    /// An open marker (or a cross) drawn with a line of `width` pixels.
    pub fn open(shape: Shape, size: u32, color: RGBColor, width: u32) -> Self {
        Mark {
            shape,
            size,
            color,
            filled: false,
            width,
            outline: None,
        }
    }

    /// The same marker of half-size `size`.
    pub fn with_size(self, size: u32) -> Self {
        Mark { size, ..self }
    }

    /// The same marker with an outline of colour `c`.
    pub fn outlined(self, c: RGBColor) -> Self {
        Mark {
            outline: Some(c),
            ..self
        }
    }

    /// The marker at `at` (data or pixel coordinates), as a plotters element.
    pub fn at<C>(self, at: C) -> MarkAt<C> {
        MarkAt { at, mark: self }
    }

    /// Draws the marker centred on the backend pixel `c`.
    fn draw_on<DB: DrawingBackend>(
        &self,
        backend: &mut DB,
        c: BackendCoord,
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        if let Some(o) = self.outline {
            let under = if self.filled && self.shape != Shape::Cross {
                Mark {
                    size: self.size + 1,
                    color: o,
                    outline: None,
                    ..*self
                }
            } else {
                Mark {
                    color: o,
                    width: self.width + 2,
                    outline: None,
                    ..*self
                }
            };
            under.draw_on(backend, c)?;
        }
        let s = self.size as i32;
        let style = if self.filled {
            self.color.filled()
        } else {
            self.color.stroke_width(self.width)
        };
        let (x, y) = c;
        let closed = |pts: &[BackendCoord]| -> Vec<BackendCoord> {
            let mut v = pts.to_vec();
            v.push(pts[0]);
            v
        };
        match self.shape {
            Shape::Circle => backend.draw_circle(c, self.size, &style, self.filled),
            Shape::Square => {
                if self.filled {
                    backend.draw_rect((x - s, y - s), (x + s, y + s), &style, true)
                } else {
                    let pts = [
                        (x - s, y - s),
                        (x + s, y - s),
                        (x + s, y + s),
                        (x - s, y + s),
                    ];
                    backend.draw_path(closed(&pts), &style)
                }
            }
            Shape::Triangle | Shape::Diamond => {
                let pts: Vec<BackendCoord> = if self.shape == Shape::Triangle {
                    // Equilateral, centred on its centroid.
                    let h = (1.5 * s as f64).round() as i32;
                    let half = (0.866 * 1.2 * s as f64).round() as i32;
                    vec![(x, y - s), (x + half, y + h - s), (x - half, y + h - s)]
                } else {
                    vec![(x, y - s), (x + s, y), (x, y + s), (x - s, y)]
                };
                if self.filled {
                    backend.fill_polygon(pts, &style)
                } else {
                    backend.draw_path(closed(&pts), &style)
                }
            }
            Shape::Cross => {
                let line = self.color.stroke_width(self.width);
                backend.draw_path([(x - s, y - s), (x + s, y + s)], &line)?;
                backend.draw_path([(x - s, y + s), (x + s, y - s)], &line)
            }
        }
    }
}

/// A [`Mark`] at a point, drawable on a chart (data coordinates) or an area (pixels).
#[derive(Debug, Clone, Copy)]
pub struct MarkAt<C> {
    at: C,
    mark: Mark,
}

impl<'a, C: 'a> PointCollection<'a, C> for &'a MarkAt<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.at)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for MarkAt<C> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        match pos.next() {
            Some(c) => self.mark.draw_on(backend, c),
            None => Ok(()),
        }
    }
}

/// A line style: colour, width, and dashes (`(dash, gap)` in pixels along the line) or solid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stroke {
    /// Colour.
    pub color: RGBColor,
    /// Width, pixels.
    pub width: u32,
    /// Dash and gap lengths, pixels; `None` for a solid line.
    pub dash: Option<(u32, u32)>,
}

impl Stroke {
    /// A solid line.
    pub fn solid(color: RGBColor, width: u32) -> Self {
        Stroke {
            color,
            width,
            dash: None,
        }
    }

    /// A dashed line.
    pub fn dashed(color: RGBColor, width: u32, dash: u32, gap: u32) -> Self {
        Stroke {
            color,
            width,
            dash: Some((dash, gap)),
        }
    }

    /// Draws the polyline `pts` on a chart in this style.
    pub fn draw<DB, CT>(&self, chart: &mut ChartContext<'_, DB, CT>, pts: Vec<(f64, f64)>) -> Draw
    where
        DB: DrawingBackend,
        DB::ErrorType: 'static,
        CT: CoordTranslate<From = (f64, f64)>,
    {
        if pts.len() < 2 {
            return Ok(());
        }
        let style = self.color.stroke_width(self.width);
        match self.dash {
            None => chart.draw_series(LineSeries::new(pts, style))?,
            Some((d, g)) => chart.draw_series(DashedLineSeries::new(pts, d, g, style))?,
        };
        Ok(())
    }

    /// The segments of a key `len` pixels long from `x0` (relative): the whole line, or its
    /// dashes (at least two, shortened when the dash pattern is longer than the key).
    pub fn key_segments(&self, len: i32) -> Vec<(i32, i32)> {
        match self.dash {
            None => vec![(0, len)],
            Some((d, g)) => {
                let (mut d, mut g) = (d as i32, g as i32);
                if 2 * d + g > len {
                    let k = len as f64 / (2 * d + g) as f64;
                    d = ((d as f64 * k).floor() as i32).max(2);
                    g = ((g as f64 * k).floor() as i32).max(2);
                }
                let mut out = Vec::new();
                let mut x = 0;
                while x < len {
                    out.push((x, (x + d).min(len)));
                    x += d + g;
                }
                out
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dashed_keys_show_at_least_two_dashes_and_solid_keys_one_line() {
        let solid = Stroke::solid(BLACK, 2);
        assert_eq!(solid.key_segments(28), vec![(0, 28)]);
        for (d, g) in [(8, 6), (10, 6), (6, 5), (7, 5), (20, 10)] {
            let s = Stroke::dashed(BLACK, 2, d, g).key_segments(28);
            assert!(s.len() >= 2, "{d},{g}: {s:?}");
            assert!(s.iter().all(|&(a, b)| 0 <= a && a < b && b <= 28), "{s:?}");
            assert!(s.windows(2).all(|w| w[0].1 < w[1].0), "gaps: {s:?}");
        }
    }
}
