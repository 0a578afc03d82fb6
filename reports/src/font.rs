//! The one font every figure is drawn with, embedded so that a machine with only a Rust
//! toolchain (no fontconfig, no system fonts) draws the same pixels as any other.
//!
//! DejaVu Sans, under the Bitstream Vera licence (`fonts/DejaVuSans-LICENSE.txt`).

use plotters::style::FontStyle;
use std::sync::Once;

/// The family name the figures ask for.
pub const FAMILY: &str = "sans-serif";

static FONT_TTF: &[u8] = include_bytes!("../fonts/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// The embedded font itself, for drawing its glyph outlines into SVGs
/// ([`crate::glyphs`]).
pub fn face() -> ab_glyph::FontRef<'static> {
    // The same bytes plotters is given in `register`, checked by its test below.
    ab_glyph::FontRef::try_from_slice(FONT_TTF).expect("the embedded font parses")
}

/// Register the embedded font with plotters (once per process; cheap after the first).
pub fn register() {
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType file checked in with the crate; a failure here
        // would show as "font unavailable" in the first figure, which the tests draw.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT_TTF);
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::style::{FontDesc, FontFamily};

    #[test]
    fn the_embedded_font_measures_text() {
        register();
        let font = FontDesc::new(FontFamily::Name(FAMILY), 20.0, FontStyle::Normal);
        let (w_short, _) = font.box_size("ab").unwrap();
        let (w_long, h) = font.box_size("abcdefgh").unwrap();
        assert!(w_long > 3 * w_short && h > 10, "{w_short} {w_long} {h}");
    }

    #[test]
    fn the_embedded_font_has_outlines() {
        use ab_glyph::Font;
        let face = face();
        assert!(face.outline(face.glyph_id('a')).is_some());
    }
}
