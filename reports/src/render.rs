//! Drawing a figure to PNG bytes or an SVG string: one drawing routine, two backends.

use crate::font;
use crate::glyphs::{self, GlyphSheet, GlyphSvg};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::cell::RefCell;

/// A figure that could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("figure {figure}: {reason}")]
pub struct FigureError {
    /// Which figure.
    pub figure: String,
    /// What went wrong.
    pub reason: String,
}

impl FigureError {
    /// An error of the figure `figure`.
    pub fn new(figure: &str, reason: impl std::fmt::Display) -> FigureError {
        FigureError {
            figure: figure.to_string(),
            reason: reason.to_string(),
        }
    }
}

/// Something that draws itself on any plotters backend.
pub trait Figure {
    /// A short name for errors and file names, e.g. `track`.
    fn name(&self) -> &str;
    /// Size in pixels (SVG user units).
    fn size_px(&self) -> (u32, u32);
    /// Draw onto `root`, which has the figure's size.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError>;
}

/// Draw `fig` as a PNG file's bytes (8-bit RGB).
pub fn png<F: Figure>(fig: &F) -> Result<Vec<u8>, FigureError> {
    font::register();
    let (w, h) = fig.size_px();
    let mut rgb = vec![255u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        fig.draw(&root)?;
        root.present()
            .map_err(|e| FigureError::new(fig.name(), e))?;
    }
    let mut bytes = Vec::new();
    let mut encoder = png::Encoder::new(&mut bytes, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder
        .write_header()
        .and_then(|mut writer| writer.write_image_data(&rgb))
        .map_err(|e| FigureError::new(fig.name(), e))?;
    Ok(bytes)
}

/// Draw `fig` as an SVG document, its text as the embedded font's glyph outlines laid out
/// as in the PNG (a viewer's `font-family` would differ from machine to machine).
pub fn svg<F: Figure>(fig: &F) -> Result<String, FigureError> {
    font::register();
    let mut out = String::new();
    let sheet = RefCell::new(GlyphSheet::default());
    {
        let root = GlyphSvg::new(&mut out, fig.size_px(), &sheet).into_drawing_area();
        fig.draw(&root)?;
        root.present()
            .map_err(|e| FigureError::new(fig.name(), e))?;
    }
    glyphs::finish(&out, sheet.into_inner())
        .ok_or_else(|| FigureError::new(fig.name(), "SVG text placeholders out of order"))
}

/// Width and height of a PNG file's bytes, from its header; `None` if they are not a PNG.
pub fn png_size(bytes: &[u8]) -> Option<(u32, u32)> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().ok()?;
    let info = reader.info();
    Some((info.width, info.height))
}

/// Decode a PNG into its size and 8-bit RGB pixels (for tests that look at what was drawn).
pub fn png_rgb(bytes: &[u8]) -> Option<(u32, u32, Vec<u8>)> {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().ok()?;
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).ok()?;
    if frame.color_type != png::ColorType::Rgb || frame.bit_depth != png::BitDepth::Eight {
        return None;
    }
    buf.truncate(frame.buffer_size());
    Some((frame.width, frame.height, buf))
}

/// The text of every text drawn in an SVG document of [`svg`] (the `aria-label` of its
/// glyph group), trimmed and unescaped (for tests that check what a figure says).
pub fn svg_texts(doc: &str) -> Vec<String> {
    doc.split("<g aria-label=\"")
        .skip(1)
        .filter_map(|chunk| {
            let label = &chunk[..chunk.find('"')?];
            let plain = label
                .replace("&quot;", "\"")
                .replace("&lt;", "<")
                .replace("&gt;", ">")
                .replace("&amp;", "&");
            Some(plain.trim().to_string())
        })
        .collect()
}
