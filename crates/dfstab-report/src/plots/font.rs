//! The embedded font: DejaVu Sans (see `assets/fonts/README.md` and its license beside it),
//! registered with plotters' `ab_glyph` text renderer as the `sans-serif` family.

use std::sync::OnceLock;

use plotters::style::FontStyle;

/// DejaVu Sans 2.37 (Debian `fonts-dejavu-core`).
static DEJAVU_SANS: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// The family name every figure uses.
pub const FAMILY: &str = "sans-serif";

/// Registers the embedded font once (further calls return the first outcome).
///
/// # Errors
///
/// The font cannot be loaded (a message saying so).
pub fn register() -> Result<(), String> {
    static DONE: OnceLock<Result<(), String>> = OnceLock::new();
    DONE.get_or_init(|| {
        plotters::style::register_font(FAMILY, FontStyle::Normal, DEJAVU_SANS)
            .map_err(|_| "the embedded font DejaVu Sans cannot be loaded".to_string())
    })
    .clone()
}

/// Names the embedded font in an SVG's text elements, so a viewer uses the same face (with the generic
/// family as fallback) as the layout did.
pub fn name_font_in_svg(svg: &str) -> String {
    svg.replace(
        "font-family=\"sans-serif\"",
        "font-family=\"DejaVu Sans, sans-serif\"",
    )
}
