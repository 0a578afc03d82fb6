//! SVG text as glyph outlines of the embedded font, so that an SVG draws the same letters
//! wherever it is opened (a `font-family` is whatever the viewer's machine has).
//!
//! [`GlyphSvg`] wraps plotters' SVG backend: every shape goes to it unchanged, every text
//! is laid out exactly as the PNG backend lays it out (plotters' default `draw_text` with
//! the ab_glyph font: the same anchors, integer pixel offsets and rotations) and leaves a
//! numbered placeholder `<text>` in the stream, which [`finish`] replaces by a group of
//! `<use>`s of glyph outlines defined once per glyph and size in `<defs>`. The text itself
//! stays in the group's `aria-label`, for screen readers and for the tests.

use crate::font;
use ab_glyph::{Font, FontRef, OutlineCurve, Point, ScaleFont};
use plotters::prelude::SVGBackend;
use plotters_backend::{
    text_anchor::{HPos, VPos},
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingBackend, DrawingErrorKind,
    FontTransform,
};
use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt::Write;

/// The glyph outlines and text groups of one SVG document, filled while it is drawn.
#[derive(Default)]
pub struct GlyphSheet {
    /// `<path>` elements in the order first used.
    defs: String,
    /// Def id of a glyph at a size (the size's bits: sizes are a handful of exact values).
    ids: HashMap<(u16, u64), Option<usize>>,
    /// One `<g>` per text drawn, in drawing order.
    groups: Vec<String>,
}

/// Placeholder text of the `n`th text group (only placeholders reach the inner backend).
fn placeholder(n: usize) -> String {
    format!("glyphs:{n}")
}

/// Plotters' SVG backend with every text drawn as glyph outlines into `sheet`.
pub struct GlyphSvg<'a, 's> {
    inner: SVGBackend<'a>,
    sheet: &'s RefCell<GlyphSheet>,
    font: FontRef<'static>,
}

impl<'a, 's> GlyphSvg<'a, 's> {
    /// A backend writing into `out`, collecting glyphs in `sheet`.
    pub fn new(
        out: &'a mut String,
        size: (u32, u32),
        sheet: &'s RefCell<GlyphSheet>,
    ) -> GlyphSvg<'a, 's> {
        GlyphSvg {
            inner: SVGBackend::with_string(out, size),
            sheet,
            font: font::face(),
        }
    }
}

/// A coordinate in tenths of a pixel (the precision the outlines are written with).
fn tenths(v: f32) -> i64 {
    (f64::from(v) * 10.0).round() as i64
}

/// Append the number `t` tenths to a path's data with the fewest characters: no trailing
/// `.0`, no leading `0`, and no space before a minus sign.
fn push_num(d: &mut String, t: i64) {
    let s = if t % 10 == 0 {
        (t / 10).to_string()
    } else {
        let sign = if t < 0 { "-" } else { "" };
        let a = t.abs();
        if a < 10 {
            format!("{sign}.{}", a % 10)
        } else {
            format!("{sign}{}.{}", a / 10, a % 10)
        }
    };
    let needs_space = d.ends_with(|c: char| c.is_ascii_digit() || c == '.') && !s.starts_with('-');
    if needs_space {
        d.push(' ');
    }
    d.push_str(&s);
}

/// The path data of a glyph outline whose point `p` (font units, y up) lands at
/// `(p.x * h - min.x, -p.y * v - min.y + y_shift)`: the pixel grid the PNG backend
/// rasterises it on. Relative commands between rounded points, so no rounding accumulates.
fn outline_path(curves: &[OutlineCurve], to_px: impl Fn(Point) -> (i64, i64)) -> String {
    let mut d = String::new();
    // The end of the last curve and the start of its contour, unrounded: a curve that does
    // not start where the last ended begins a new contour.
    let mut at: Option<Point> = None;
    let mut contour_start = Point { x: 0.0, y: 0.0 };
    let start_of = |c: &OutlineCurve| match *c {
        OutlineCurve::Line(a, _)
        | OutlineCurve::Quad(a, _, _)
        | OutlineCurve::Cubic(a, _, _, _) => a,
    };
    for (i, curve) in curves.iter().enumerate() {
        let (p0, rest): (Point, Vec<Point>) = match *curve {
            OutlineCurve::Line(a, b) => (a, vec![b]),
            OutlineCurve::Quad(a, b, c) => (a, vec![b, c]),
            OutlineCurve::Cubic(a, b, c, e) => (a, vec![b, c, e]),
        };
        if at != Some(p0) {
            if at.is_some() {
                d.push('z');
            }
            let m = to_px(p0);
            d.push('M');
            push_num(&mut d, m.0);
            push_num(&mut d, m.1);
            contour_start = p0;
        }
        let end = *rest.last().unwrap_or(&p0);
        at = Some(end);
        let from = to_px(p0);
        let points: Vec<(i64, i64)> = rest.into_iter().map(&to_px).collect();
        // The contour's last line, back to its start, is what `z` draws; a curve rounded to
        // a point draws nothing.
        let last_of_contour = curves.get(i + 1).is_none_or(|c| start_of(c) != end);
        let closing = last_of_contour && points.len() == 1 && end == contour_start;
        if closing || points.iter().all(|&q| q == from) {
            continue;
        }
        d.push(match points.len() {
            1 => 'l',
            2 => 'q',
            _ => 'c',
        });
        for q in points {
            push_num(&mut d, q.0 - from.0);
            push_num(&mut d, q.1 - from.1);
        }
    }
    if at.is_some() {
        d.push('z');
    }
    d
}

/// XML-escape `s` for an attribute value.
fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl GlyphSvg<'_, '_> {
    /// The def id of glyph `c` at `size_px`, defining it on first use; `None` for a glyph
    /// without outline (a space).
    fn glyph_def(&self, c: char, size_px: f64) -> Option<usize> {
        let scaled = self.font.as_scaled(size_px as f32);
        let id = scaled.glyph_id(c);
        let key = (id.0, size_px.to_bits());
        let mut sheet = self.sheet.borrow_mut();
        if let Some(known) = sheet.ids.get(&key) {
            return *known;
        }
        let glyph = scaled.scaled_glyph(c);
        let def = scaled.outline_glyph(glyph).map(|q| {
            let min = q.px_bounds().min;
            // As plotters' ab_glyph drawing: the glyph's top left at x = 0, its rows
            // shifted by half the size plus its top, truncated to whole pixels.
            let y_shift = ((size_px as f32) / 2.0 + min.y) as i32 as f32;
            let (h, v) = (scaled.h_scale_factor(), scaled.v_scale_factor());
            let outline = self.font.outline(id).map(|o| o.curves).unwrap_or_default();
            outline_path(&outline, |p| {
                (tenths(p.x * h - min.x), tenths(-p.y * v - min.y + y_shift))
            })
        });
        let n = def.map(|d| {
            let n = sheet.ids.values().flatten().count();
            let _ = write!(sheet.defs, r#"<path id="g{n}" d="{d}"/>"#);
            n
        });
        sheet.ids.insert(key, n);
        n
    }
}

impl<'a> DrawingBackend for GlyphSvg<'a, '_> {
    type ErrorType = <SVGBackend<'a> as DrawingBackend>::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.inner.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.inner.blit_bitmap(pos, (iw, ih), src)
    }

    /// The layout of plotters' default `draw_text` (the one the PNG backend uses), as
    /// outlines: the layout box gives the anchor's offset, each glyph sits at its
    /// truncated advance, and the rotation maps pixel `(x, y)` as the bitmap does.
    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let ((min_x, min_y), (max_x, max_y)) = style
            .layout_box(text)
            .map_err(|e| DrawingErrorKind::FontError(Box::new(e)))?;
        let (width, height) = (max_x - min_x, max_y - min_y);
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let (ox, oy) = (dx - min_x, dy - min_y);
        let (px, py) = pos;
        // Pixel (x, y) covers [x, x + 1) × [y, y + 1); the bitmap's rotations of whole
        // pixels are these maps of the plane.
        let place = match style.transform() {
            FontTransform::None => format!("translate({} {})", px + ox, py + oy),
            FontTransform::Rotate90 => format!("matrix(0 1 -1 0 {} {})", px + 1 - oy, py + ox),
            FontTransform::Rotate180 => {
                format!("matrix(-1 0 0 -1 {} {})", px + 1 - ox, py + 1 - oy)
            }
            FontTransform::Rotate270 => format!("matrix(0 -1 1 0 {} {})", px + oy, py + 1 - ox),
        };
        let size_px = style.size();
        let scaled = self.font.as_scaled(size_px as f32);
        let mut uses = String::new();
        let mut x_shift = 0f32;
        let mut prev: Option<char> = None;
        for c in text.chars() {
            if let Some(pc) = prev {
                x_shift += scaled.kern(scaled.glyph_id(pc), scaled.glyph_id(c));
            }
            prev = Some(c);
            if let Some(n) = self.glyph_def(c, size_px) {
                let x = x_shift as i32;
                let _ = write!(uses, r##"<use xlink:href="#g{n}" x="{x}"/>"##);
            }
            x_shift += scaled.h_advance(scaled.glyph_id(c));
        }
        let opacity = if color.alpha < 1.0 {
            format!(r#" fill-opacity="{:.3}""#, color.alpha)
        } else {
            String::new()
        };
        let (r, g, b) = color.rgb;
        let group = format!(
            r##"<g aria-label="{}" fill="#{r:02X}{g:02X}{b:02X}"{opacity} transform="{place}">{uses}</g>"##,
            escape(text)
        );
        let n = {
            let mut sheet = self.sheet.borrow_mut();
            sheet.groups.push(group);
            sheet.groups.len() - 1
        };
        self.inner.draw_text(&placeholder(n), style, pos)
    }
}

/// The finished document: each placeholder `<text>` of `doc` replaced by its glyph group,
/// the glyph outlines in `<defs>` at the top. `None` if the placeholders do not match
/// the groups (a plotters change this module would have to follow).
pub fn finish(doc: &str, sheet: GlyphSheet) -> Option<String> {
    let open_end = doc.find("<svg")? + doc[doc.find("<svg")?..].find('>')?;
    let mut out = String::with_capacity(doc.len() + sheet.defs.len());
    out.push_str(&doc[..open_end]);
    out.push_str(r#" xmlns:xlink="http://www.w3.org/1999/xlink">"#);
    let _ = write!(out, "\n<defs>{}</defs>", sheet.defs);
    let mut rest = &doc[open_end + 1..];
    for (n, group) in sheet.groups.iter().enumerate() {
        let start = rest.find("<text")?;
        let body = start + rest[start..].find('>')? + 1;
        let end = body + rest[body..].find("</text>")?;
        if rest[body..end].trim() != placeholder(n) {
            return None;
        }
        out.push_str(&rest[..start]);
        out.push_str(group);
        rest = &rest[end + "</text>".len()..];
    }
    if rest.contains("<text") {
        return None;
    }
    out.push_str(rest);
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::figures::style;
    use crate::render::{png, png_rgb, svg, svg_texts, Figure, FigureError};
    use plotters::coord::Shift;
    use plotters::prelude::*;
    use plotters::style::text_anchor::Pos;

    #[test]
    fn numbers_are_written_in_tenths_with_the_fewest_characters() {
        let mut d = String::from("M");
        for t in [12, -3, 40, 5, -120, 0] {
            push_num(&mut d, t);
        }
        assert_eq!(d, "M1.2-.3 4 .5-12 0");
    }

    /// One text, drawn with `transform` and anchored at its centre.
    struct OneText(FontTransform);

    impl Figure for OneText {
        fn name(&self) -> &str {
            "one text"
        }
        fn size_px(&self) -> (u32, u32) {
            (160, 160)
        }
        fn draw<DB: DrawingBackend>(
            &self,
            root: &DrawingArea<DB, Shift>,
        ) -> Result<(), FigureError> {
            root.fill(&WHITE).map_err(style::fail("one text"))?;
            let font = style::text(20)
                .transform(self.0.clone())
                .pos(Pos::new(HPos::Center, VPos::Center));
            root.draw_text("Hgy & <ok>", &font, (80, 80))
                .map_err(style::fail("one text"))
        }
    }

    /// The box of the pixels darker than mid-grey in a PNG.
    fn ink_box(bytes: &[u8]) -> (f64, f64, f64, f64) {
        let (w, _, rgb) = png_rgb(bytes).unwrap();
        let mut b = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for (i, px) in rgb.chunks(3).enumerate() {
            if px[0] < 128 {
                let (x, y) = ((i as u32 % w) as f64, (i as u32 / w) as f64);
                b = (b.0.min(x), b.1.min(y), b.2.max(x + 1.0), b.3.max(y + 1.0));
            }
        }
        b
    }

    /// The box of the glyph outlines of an SVG of one text group: every path point,
    /// placed by its `<use>` and the group's matrix (control points included, which lie
    /// on or just outside the curves).
    fn outline_box(doc: &str) -> (f64, f64, f64, f64) {
        let attr = |s: &str, name: &str| -> Option<String> {
            let at = s.find(&format!("{name}=\""))? + name.len() + 2;
            Some(s[at..at + s[at..].find('"')?].to_string())
        };
        let nums = |s: &str| -> Vec<f64> {
            let mut out = Vec::new();
            let mut cur = String::new();
            for ch in s.chars() {
                let starts_new = ch == '-' || (ch == '.' && cur.contains('.'));
                if !(ch.is_ascii_digit() || ch == '.' || ch == '-') || starts_new {
                    if !cur.is_empty() {
                        out.push(cur.parse().unwrap());
                    }
                    cur = if starts_new {
                        ch.to_string()
                    } else {
                        String::new()
                    };
                } else {
                    cur.push(ch);
                }
            }
            if !cur.is_empty() {
                out.push(cur.parse().unwrap());
            }
            out
        };
        let group = &doc[doc.find("<g aria-label").unwrap()..];
        let t = attr(group, "transform").unwrap();
        let m: Vec<f64> = if let Some(xy) = t.strip_prefix("translate(") {
            let v = nums(xy);
            vec![1.0, 0.0, 0.0, 1.0, v[0], v[1]]
        } else {
            nums(t.strip_prefix("matrix(").unwrap())
        };
        let mut b = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for u in group.split("<use ").skip(1) {
            let id = attr(u, "xlink:href").unwrap();
            let x: f64 = attr(u, "x").unwrap().parse().unwrap();
            let def = &doc[doc.find(&format!("id=\"{}\"", &id[1..])).unwrap()..];
            let d = attr(def, " d").unwrap();
            // Absolute points of the path: `M` is absolute, the pairs of `l`, `q` and `c`
            // are relative to the point their command starts at and the last moves it.
            let mut at = (0.0, 0.0);
            let mut ops = d.match_indices(|c: char| "Mlqcz".contains(c)).peekable();
            while let Some((i, op)) = ops.next() {
                let j = ops.peek().map_or(d.len(), |&(j, _)| j);
                let v = nums(&d[i + 1..j]);
                let pts: Vec<(f64, f64)> = v
                    .chunks(2)
                    .map(|p| match op {
                        "M" => (p[0], p[1]),
                        _ => (at.0 + p[0], at.1 + p[1]),
                    })
                    .collect();
                for &(gx, gy) in &pts {
                    let gx = gx + x;
                    let (cx, cy) = (m[0] * gx + m[2] * gy + m[4], m[1] * gx + m[3] * gy + m[5]);
                    b = (b.0.min(cx), b.1.min(cy), b.2.max(cx), b.3.max(cy));
                }
                if let Some(&p) = pts.last() {
                    at = p;
                }
            }
        }
        b
    }

    #[test]
    fn text_becomes_outlines_where_the_png_draws_it() {
        for transform in [
            FontTransform::None,
            FontTransform::Rotate90,
            FontTransform::Rotate180,
            FontTransform::Rotate270,
        ] {
            let fig = OneText(transform.clone());
            let doc = svg(&fig).unwrap();
            assert!(
                !doc.contains("<text") && !doc.contains("font-family"),
                "{doc}"
            );
            assert_eq!(svg_texts(&doc), vec!["Hgy & <ok>".to_string()]);
            let ink = ink_box(&png(&fig).unwrap());
            let outline = outline_box(&doc);
            for (a, b) in [
                (ink.0, outline.0),
                (ink.1, outline.1),
                (ink.2, outline.2),
                (ink.3, outline.3),
            ] {
                assert!((a - b).abs() <= 1.0, "{ink:?} vs {outline:?}");
            }
        }
    }
}
