//! Figures, drawn with `plotters` from library results (they compute nothing).
//!
//! Every figure is one entry of a registry: an id (the file stem), a title, a caption, a function
//! giving the data behind the figure as a CSV [`Table`] (or `None` when the analysis it needs is not
//! in the results: the figure is then left out), and a drawing function for the SVG and one for the
//! bitmap backend. A [`Figure<R>`] reads a result of type `R`: [`paper::registry`] holds the paper's
//! figures, read from a [`dfstab::paper::Results`], [`loops::registry`] those of a loop's report,
//! read from a [`dfstab::loop_report::LoopReport`]. The drawing functions themselves (in the
//! modules of [`paper`] and [`loops`]) take the library result they draw (an engine waveform,
//! boundary curves with their checkpoints, a root locus, ...); the registry's closures adapt the
//! whole result to them. [`render_all`] renders every available figure of a registry (in
//! parallel) to SVG text, PNG bytes and CSV text, with where its parts went ([`Layout`]).
//! [`study`] draws a study's region figure; [`style`] is the look they share, [`marks`] the
//! markers and line styles (each legend key is drawn in the style of its data), [`legend`] the
//! legend box, and [`layout`] puts the legend and the text labels of every panel where they cover
//! no data: a panel's *body* (the axes and the data, generic in the backend) is drawn first on a
//! backend that only records ink, then the labels and the legend are placed on what is free (with
//! more head room above the data, in further attempts, where the legend does not fit), and the
//! body, the labels and the legend are drawn for real (the `panel!` macro). The tests of
//! `checks` hold every figure to that, pixel by pixel.
//!
//! # Adding a figure
//!
//! 1. Put the analysis result into [`dfstab::paper::Results`] as an `Option` field
//!    (`pub fig5: Option<Fig5>`), filled by `dfstab::paper::compute` (inside its `rayon::join`
//!    tree; bump `ANALYSES` for the progress bar). Plots must not run analyses.
//! 2. In a module of [`paper`] (or one of its own beside them), write `pub fn fig5_data(f: &Fig5)
//!    -> Option<Table>` and `pub fn fig5<DB: DrawingBackend>(f: &Fig5, root: &DrawingArea<DB,
//!    Shift>) -> Drawn where DB::ErrorType: 'static` (copy `fig9` in [`paper::linear`] for a
//!    gain-phase plot: log axis, dots, labels): they take the result they draw, not the whole
//!    report. `fig5` builds its [`legend::Legend`] (keys from the same [`marks`] styles the data
//!    use) and returns `Ok(Layout::one(panel!(root, &legend, HEAD.len(), |a, i| fig5_body(f, a,
//!    HEAD[i]))))`, where `fig5_body` draws the axes and the data with head room `HEAD[i]` and
//!    returns a [`layout::Body`] (the plot area, the labels it asks for).
//! 3. Add one `figure!("fig05a", "title", "caption", |r| engine::fig5_data(r.fig5.as_ref()?),
//!    |r, a| part(r.fig5.as_ref(), a, engine::fig5))` entry to [`paper::registry`] in page order
//!    (`part` draws nothing when the field is `None`). The SVG/PNG/CSV files, `results.json`'s
//!    `figures` list, the page (with its contents entry and self-check) and the tests
//!    (`crates/dfstab-cli/tests/report_cli.rs` checks every listed file; add the id to
//!    `EXPECTED_FIGURES` there) follow.
//! 4. For a number the paper states, add a `CheckSpec` to `dfstab::paper::checks::SPECS` whose
//!    `value` reads the new field (or replace the `|_| None` of a pending row).
//!
//! Text is drawn with the DejaVu Sans font compiled into the crate ([`font`]), so PNGs look the
//! same on every machine. SVGs name the font family `DejaVu Sans, sans-serif`; text positions in
//! them are laid out with the same font metrics.

use plotters::coord::Shift;
use plotters::drawing::DrawingAreaErrorKind;
use plotters::prelude::*;
use rayon::prelude::*;

use crate::error::{Error, Result};

/// A [`Figure`] from an id, a title, a caption, a data closure `|r| ...` and a drawing closure
/// `|r, area| ...` (used for both backends, so it must call a function generic in the backend).
macro_rules! figure {
    ($id:expr, $title:expr, $caption:expr, |$r:ident| $data:expr, |$r2:ident, $a:ident| $draw:expr) => {
        $crate::plots::Figure {
            id: $id,
            title: $title,
            caption: $caption,
            data: |$r| $data,
            draw_svg: |$r2, $a| $draw,
            draw_png: |$r2, $a| $draw,
        }
    };
}

/// Lays out and draws one panel: `panel!(area, &legend, attempts, |a, i| body(..., a, i))` draws
/// the body (a function generic in the backend, returning a [`layout::Body`]) in attempt `i` on
/// an ink-recording backend until the legend fits ([`layout::fit`]), then on `area` in the attempt
/// taken, and draws the labels and the legend there ([`layout::finish`]); the value is the
/// [`layout::Panel`] (or the error, returned with `?` from the enclosing function).
macro_rules! panel {
    ($area:expr, $legend:expr, $attempts:expr, |$a:ident, $i:ident| $body:expr) => {{
        let area = $area;
        let legend = $legend;
        let fit = $crate::plots::layout::fit(area, legend, $attempts, |$a, $i| $body)?;
        let body = {
            let $a = area;
            let $i = fit.attempt;
            $body
        }?;
        $crate::plots::layout::finish(area, &fit, legend, &body)?
    }};
}

pub mod font;
pub mod layout;
pub mod legend;
pub mod loops;
pub mod marks;
pub mod paper;
pub mod study;
pub mod style;

pub use layout::Layout;

/// Pixel size of every figure of the reports.
pub const SIZE: (u32, u32) = (1000, 700);

/// The data behind a figure, as CSV columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names (with units).
    pub header: Vec<&'static str>,
    /// Rows of formatted values.
    pub rows: Vec<Vec<String>>,
}

/// Drawing on an SVG canvas.
pub type SvgArea<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// Drawing on an RGB bitmap.
pub type PngArea<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Why a figure could not be drawn: the drawing backend's message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DrawError(pub String);

impl std::fmt::Display for DrawError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DrawError {}

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// Result of a drawing step.
pub type Draw = std::result::Result<(), DrawError>;

/// Result of drawing a whole figure: where its parts went.
pub type Drawn = std::result::Result<Layout, DrawError>;

/// One figure of a report, drawn from a result of type `R` (the paper's
/// [`dfstab::paper::Results`] for [`paper::registry`], a [`dfstab::loop_report::LoopReport`] for
/// [`loops::registry`]).
pub struct Figure<R> {
    /// File stem (`fig08a` gives `fig08a.svg`, `fig08a.png`, `fig08a.csv`).
    pub id: &'static str,
    /// Title shown above the figure in the page.
    pub title: &'static str,
    /// What the figure shows and how it was computed.
    pub caption: &'static str,
    /// The data behind the figure; `None` when its analysis is not available.
    pub data: fn(&R) -> Option<Table>,
    /// Draws the figure on an SVG canvas.
    pub draw_svg: fn(&R, &SvgArea<'_>) -> Drawn,
    /// Draws the figure on a bitmap.
    pub draw_png: fn(&R, &PngArea<'_>) -> Drawn,
}

/// Draws `f` on `area` when the part `part` is there (nothing otherwise).
fn part<T, A>(part: Option<&T>, area: &A, f: impl Fn(&T, &A) -> Drawn) -> Drawn {
    part.map_or(Ok(Layout::default()), |p| f(p, area))
}

/// A figure rendered to its three files.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// File stem.
    pub id: &'static str,
    /// Title.
    pub title: &'static str,
    /// Caption.
    pub caption: &'static str,
    /// SVG document.
    pub svg: String,
    /// PNG file.
    pub png: Vec<u8>,
    /// CSV of the data.
    pub csv: String,
    /// Where the figure's parts went (plot areas, legends, labels), in pixels of the PNG.
    pub layout: Layout,
}

/// Draws a figure of `size` pixels on an SVG canvas and on a bitmap, and encodes the bitmap:
/// the SVG text (naming the embedded font), the PNG bytes and where the figure's parts went.
///
/// # Errors
///
/// The drawing backend's or the encoder's message.
pub fn svg_and_png(
    size: (u32, u32),
    draw_svg: impl FnOnce(&SvgArea<'_>) -> Drawn,
    draw_png: impl FnOnce(&PngArea<'_>) -> Drawn,
) -> std::result::Result<(String, Vec<u8>, Layout), String> {
    font::register()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        draw_svg(&root).map_err(|e| e.0)?;
        root.present().map_err(|e| e.to_string())?;
    }
    let svg = font::name_font_in_svg(&svg);
    let (rgb, layout) = bitmap(size, draw_png)?;
    let png = encode_png(&rgb, size).map_err(|e| e.to_string())?;
    Ok((svg, png, layout))
}

/// Draws a figure of `size` pixels on a white RGB8 bitmap: the pixels, and where the figure's
/// parts went.
///
/// # Errors
///
/// The drawing backend's message.
pub fn bitmap(
    size: (u32, u32),
    draw: impl FnOnce(&PngArea<'_>) -> Drawn,
) -> std::result::Result<(Vec<u8>, Layout), String> {
    font::register()?;
    let mut rgb = vec![255u8; (size.0 * size.1 * 3) as usize];
    let layout = {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let layout = draw(&root).map_err(|e| e.0)?;
        root.present().map_err(|e| e.to_string())?;
        layout
    };
    Ok((rgb, layout))
}

/// Renders one figure; `None` when its data are not in the results.
///
/// # Errors
///
/// [`Error::Figure`] naming the figure when it cannot be drawn or encoded.
pub fn render<R>(fig: &Figure<R>, r: &R) -> Option<Result<Rendered>> {
    let table = (fig.data)(r)?;
    let draw = || -> std::result::Result<Rendered, String> {
        let csv = crate::format::to_csv(&table.header, &table.rows).map_err(|e| e.to_string())?;
        let (svg, png, layout) =
            svg_and_png(SIZE, |a| (fig.draw_svg)(r, a), |a| (fig.draw_png)(r, a))?;
        Ok(Rendered {
            id: fig.id,
            title: fig.title,
            caption: fig.caption,
            svg,
            png,
            csv,
            layout,
        })
    };
    Some(draw().map_err(|message| Error::Figure {
        figure: fig.id.into(),
        message,
    }))
}

/// Renders every available figure of `figs` (the paper's [`paper::registry`], or
/// [`loops::registry`]) in parallel, in registry order; `tick` is called once per figure
/// drawn (not for those whose data are not in the results).
///
/// # Errors
///
/// The first figure that cannot be drawn ([`Error::Figure`]).
pub fn render_all<R: Sync>(
    figs: &[Figure<R>],
    r: &R,
    tick: &(dyn Fn(&str) + Sync),
) -> Result<Vec<Rendered>> {
    figs.par_iter()
        .filter_map(|f| {
            let out = render(f, r)?;
            tick(f.id);
            Some(out)
        })
        .collect()
}

/// The ids of the figures of `figs` that `rendered` leaves out (their data are not in the
/// results), in registry order.
pub fn left_out<R>(figs: &[Figure<R>], rendered: &[Rendered]) -> Vec<&'static str> {
    figs.iter()
        .map(|f| f.id)
        .filter(|id| !rendered.iter().any(|r| r.id == *id))
        .collect()
}

/// Encodes an RGB8 buffer as PNG: adaptive filtering (per row, the filter with the smallest
/// output) and deflate level 1. On the report's 24 figures this encodes in a quarter of the time
/// of the default level 6 with the fixed `Sub` filter (87 ms against 394 ms on one core here) for
/// files 16 % larger (2.07 MB against 1.78 MB in all).
pub(crate) fn encode_png(
    rgb: &[u8],
    (w, h): (u32, u32),
) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_filter(png::Filter::Adaptive);
        enc.set_deflate_compression(png::DeflateCompression::Level(1));
        let mut writer = enc.write_header()?;
        writer.write_image_data(rgb)?;
        writer.finish()?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure_ids_are_unique_file_stems() {
        let figs = paper::registry();
        let mut ids: Vec<&str> = figs.iter().map(|f| f.id).collect();
        assert!(ids
            .iter()
            .all(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric())));
        ids.sort_unstable();
        ids.dedup();
        assert_eq!(ids.len(), figs.len());
        // The loop report's files live in the same kind of folder: no stem may be shared.
        let loop_ids: Vec<&str> = loops::registry().iter().map(|f| f.id).collect();
        assert!(loop_ids
            .iter()
            .all(|id| !id.is_empty() && id.chars().all(|c| c.is_ascii_alphanumeric())));
        assert!(loop_ids.iter().all(|id| !ids.contains(id)), "{loop_ids:?}");
    }
}
