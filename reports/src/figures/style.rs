//! What every figure shares: fonts, colours and a legend drawn in its own strip, so that
//! it never hides the data.

use crate::font::FAMILY;
use crate::render::FigureError;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Figure titles.
pub const TITLE_PX: u32 = 22;
/// Panel captions.
pub const CAPTION_PX: u32 = 18;
/// Axis descriptions.
pub const AXIS_PX: u32 = 16;
/// Tick labels and legend text.
pub const TICK_PX: u32 = 14;

/// Ground truth.
pub const TRUTH: RGBColor = RGBColor(31, 119, 180);
/// The controller's estimate.
pub const ESTIMATE: RGBColor = RGBColor(255, 127, 14);
/// GPS fixes.
pub const GPS: RGBColor = RGBColor(214, 39, 40);
/// Planned lines.
pub const PLAN: RGBColor = RGBColor(110, 110, 110);
/// The paper's values.
pub const PAPER: RGBColor = BLACK;
/// A second simulated quantity.
pub const SECOND: RGBColor = RGBColor(44, 160, 44);
/// The steering command.
pub const COMMAND: RGBColor = RGBColor(148, 103, 189);
/// The steering angle reached.
pub const REACHED: RGBColor = RGBColor(40, 40, 40);

/// The chart every figure draws on: data coordinates in metres (or the quantity's unit)
/// on both axes. Named once so that a figure's drawing steps can be functions of it.
pub type Chart<'a, DB> = plotters::chart::ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A text style of the embedded font.
pub fn text(size_px: u32) -> TextStyle<'static> {
    (FAMILY, size_px).into_font().color(&BLACK)
}

/// How one legend entry is drawn.
#[derive(Debug, Clone, Copy)]
pub enum Mark {
    /// A line of this colour and width.
    Line(RGBColor, u32),
    /// A dashed line of this colour and width (what `DashedLineSeries` draws).
    Dashed(RGBColor, u32),
    /// A filled band.
    Band(RGBColor),
    /// A dot.
    Dot(RGBColor),
    /// A hollow square (the marker of a chosen cell).
    Square(RGBColor),
    /// A line with a × on it (samples joined by a line).
    LineCross(RGBColor, u32),
    /// A hollow square on a dark swatch (a light marker meant for dark cells).
    SquareOnDark(RGBColor),
    /// A filled triangle (a published single trial).
    Triangle(RGBColor),
    /// A small hollow circle (one seed's run).
    Ring(RGBColor),
    /// A diagonal cross (a sample drawn as a marker).
    Cross(RGBColor),
}

/// Map any plotters error into a figure's error.
pub fn fail<E: std::fmt::Display>(figure: &str) -> impl Fn(E) -> FigureError + '_ {
    move |e| FigureError::new(figure, e)
}

/// The figure's title, centred in `area`.
pub fn title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &str,
    text_: &str,
) -> Result<(), FigureError> {
    let (w, h) = area.dim_in_pixel();
    area.draw(&Text::new(
        text_.to_string(),
        (w as i32 / 2, h as i32 / 2),
        text(TITLE_PX).pos(Pos::new(HPos::Center, VPos::Center)),
    ))
    .map_err(fail(figure))
}

/// A one-line legend, centred in `area` (a strip of its own above or below the charts).
pub fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &str,
    entries: &[(&str, Mark)],
) -> Result<(), FigureError> {
    let (w, h) = area.dim_in_pixel();
    let style = text(TICK_PX);
    let mark_w = 26i32;
    let gap = 24i32;
    let widths: Vec<i32> = entries
        .iter()
        .map(|(label, _)| {
            style
                .font
                .box_size(label)
                .map(|(tw, _)| tw as i32)
                .unwrap_or(8 * label.len() as i32)
        })
        .collect();
    let total: i32 = widths.iter().map(|tw| mark_w + 6 + tw).sum::<i32>()
        + gap * (entries.len() as i32 - 1).max(0);
    let mut x = (w as i32 - total).max(0) / 2;
    let y = h as i32 / 2;
    for ((label, mark), tw) in entries.iter().zip(widths) {
        match *mark {
            Mark::Line(c, width) => area.draw(&PathElement::new(
                vec![(x, y), (x + mark_w, y)],
                c.stroke_width(width),
            )),
            Mark::Dashed(c, width) => [(0, 8), (13, 21)].iter().try_for_each(|&(a, b)| {
                area.draw(&PathElement::new(
                    vec![(x + a, y), (x + b, y)],
                    c.stroke_width(width),
                ))
            }),
            Mark::Band(c) => area.draw(&Rectangle::new(
                [(x, y - 6), (x + mark_w, y + 6)],
                c.mix(0.25).filled(),
            )),
            Mark::Dot(c) => area.draw(&Circle::new((x + mark_w / 2, y), 4, c.filled())),
            Mark::Square(c) => area.draw(&Rectangle::new(
                [(x + mark_w / 2 - 7, y - 7), (x + mark_w / 2 + 7, y + 7)],
                c.stroke_width(3),
            )),
            Mark::LineCross(c, width) => area
                .draw(&PathElement::new(
                    vec![(x, y), (x + mark_w, y)],
                    c.stroke_width(width),
                ))
                .and_then(|()| area.draw(&Cross::new((x + mark_w / 2, y), 4, c.stroke_width(2)))),
            Mark::SquareOnDark(c) => area
                .draw(&Rectangle::new(
                    [(x + mark_w / 2 - 10, y - 10), (x + mark_w / 2 + 10, y + 10)],
                    RGBColor(59, 82, 139).filled(),
                ))
                .and_then(|()| {
                    area.draw(&Rectangle::new(
                        [(x + mark_w / 2 - 7, y - 7), (x + mark_w / 2 + 7, y + 7)],
                        c.stroke_width(3),
                    ))
                }),
            Mark::Triangle(c) => {
                area.draw(&TriangleMarker::new((x + mark_w / 2, y), 6, c.filled()))
            }
            Mark::Ring(c) => area.draw(&Circle::new((x + mark_w / 2, y), 3, c.stroke_width(1))),
            Mark::Cross(c) => area.draw(&Cross::new((x + mark_w / 2, y), 4, c.stroke_width(1))),
        }
        .map_err(fail(figure))?;
        area.draw(&Text::new(
            label.to_string(),
            (x + mark_w + 6, y),
            style.pos(Pos::new(HPos::Left, VPos::Center)),
        ))
        .map_err(fail(figure))?;
        x += mark_w + 6 + tw + gap;
    }
    Ok(())
}

/// A polyline of `width_px` drawn as one filled quadrilateral per segment with round
/// joints, in pixels: plotters' bitmap backend thins a wide line to 1 px on steep
/// segments, this keeps the width whatever the slope. `pixels` are the area's own
/// coordinates (see [`to_area_px`]).
pub fn thick_polyline<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &str,
    pixels: &[(i32, i32)],
    width_px: u32,
    color: RGBColor,
) -> Result<(), FigureError> {
    // Half a pixel more on each side: the polygon fill leaves out its right edge.
    let half = (f64::from(width_px) + 1.0) / 2.0;
    for w in pixels.windows(2) {
        let (x0, y0) = (f64::from(w[0].0), f64::from(w[0].1));
        let (x1, y1) = (f64::from(w[1].0), f64::from(w[1].1));
        let len = (x1 - x0).hypot(y1 - y0);
        if len < 1e-9 {
            continue;
        }
        let (nx, ny) = (-(y1 - y0) / len * half, (x1 - x0) / len * half);
        let corner = |x: f64, y: f64| (x.round() as i32, y.round() as i32);
        area.draw(&Polygon::new(
            vec![
                corner(x0 + nx, y0 + ny),
                corner(x1 + nx, y1 + ny),
                corner(x1 - nx, y1 - ny),
                corner(x0 - nx, y0 - ny),
            ],
            color.filled(),
        ))
        .map_err(fail(figure))?;
    }
    for &p in pixels {
        area.draw(&Circle::new(
            p,
            (half.floor() as i32).max(1) as u32,
            color.filled(),
        ))
        .map_err(fail(figure))?;
    }
    Ok(())
}

/// Data coordinates of `chart` as pixels of its own plotting area (for
/// [`thick_polyline`] on `chart.plotting_area().strip_coord_spec()`).
pub fn to_area_px<DB: DrawingBackend>(
    chart: &Chart<'_, DB>,
    points: &[(f64, f64)],
) -> Vec<(i32, i32)> {
    let (bx, by) = chart.plotting_area().get_base_pixel();
    points
        .iter()
        .map(|p| {
            let (x, y) = chart.backend_coord(p);
            (x - bx, y - by)
        })
        .collect()
}

/// An axis description with a subscript (`L` with `T` below: the paper's L_T), drawn
/// centred at `(x, y)` of `area`: `base`, `sub` smaller and lowered, then `rest`.
pub fn subscripted<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    figure: &str,
    (x, y): (i32, i32),
    (base, sub, rest): (&str, &str, &str),
) -> Result<(), FigureError> {
    let big = text(AXIS_PX);
    let small = text(AXIS_PX * 3 / 4);
    let width = |s: &TextStyle, t: &str| s.font.box_size(t).map_or(0, |(w, _)| w as i32);
    // The font draws no leading space: the rest's is a gap of its own.
    let trimmed = rest.trim_start();
    let gap = if trimmed.len() < rest.len() {
        SPACE_PX
    } else {
        0
    };
    let widths = (width(&big, base), width(&small, sub), width(&big, trimmed));
    let starts = subscript_starts(x, widths, gap);
    let left = |s: TextStyle<'static>| s.pos(Pos::new(HPos::Left, VPos::Center));
    for (t, style, dy, cx) in [
        (base, left(big.clone()), 0, starts[0]),
        (sub, left(small), AXIS_PX as i32 / 3, starts[1]),
        (trimmed, left(big), 0, starts[2]),
    ] {
        area.draw(&Text::new(t.to_string(), (cx, y + dy), style))
            .map_err(fail(figure))?;
    }
    Ok(())
}

/// The width of a space in an axis description, px.
const SPACE_PX: i32 = AXIS_PX as i32 / 3;

/// Where the base, the subscript and the rest of [`subscripted`] start, from their widths:
/// centred on `x`, with `gap_px` before the rest (`L_T (m)`, not `L_T(m)`).
fn subscript_starts(x: i32, (wb, ws, wr): (i32, i32, i32), gap_px: i32) -> [i32; 3] {
    let start = x - (wb + ws + gap_px + wr) / 2;
    [start, start + wb, start + wb + ws + gap_px]
}

/// Decimals enough to tell apart tick labels about `span / 6` apart: a zoom of a few
/// centimetres needs three, a field of 50 m none.
pub fn decimals(span: f64) -> usize {
    let step = (span / 6.0).abs();
    if !step.is_finite() || step <= 0.0 || step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().clamp(0.0, 6.0) as usize
    }
}

/// The frame every figure shares: a white page, the title in a 40-pixel strip at the top,
/// the legend in a 36-pixel strip at the bottom; returns the body between them.
pub fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &str,
    title_text: &str,
    entries: &[(&str, Mark)],
) -> Result<DrawingArea<DB, Shift>, FigureError> {
    root.fill(&WHITE).map_err(fail(figure))?;
    let (head, rest) = root.split_vertically(40);
    let (body, foot) = rest.split_vertically(rest.dim_in_pixel().1.saturating_sub(36));
    title(&head, figure, title_text)?;
    legend(&foot, figure, entries)?;
    Ok(body)
}

/// The text styles every chart's axes share, and no minor grid lines (they crowded the
/// figures).
pub fn mesh<'m, 'a, 'b, X, Y, DB>(
    m: &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>,
) -> &'m mut plotters::chart::MeshStyle<'a, 'b, X, Y, DB>
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
    DB: DrawingBackend,
{
    m.axis_desc_style(text(AXIS_PX))
        .label_style(text(TICK_PX))
        .light_line_style(WHITE)
}

/// An offset chart and its two axis ranges (distance in m, offset in cm).
pub type OffsetChart<'a, DB> = (Chart<'a, DB>, std::ops::Range<f64>, std::ops::Range<f64>);

/// An offset chart on `body`: distance `x_m` (m) across, a symmetric offset in cm up, its
/// half-height 10 % above the largest |offset| of `points` (metres, `[along, offset]`; at
/// least 5 cm), whole numbers on both axes, described by `desc` (across, up). Returns the
/// chart and its two ranges, which [`near`] needs. The overlay and seedling figures draw
/// on it.
pub fn offset_chart<'a, 'p, DB: DrawingBackend>(
    body: &'a DrawingArea<DB, Shift>,
    figure: &str,
    x_m: (f64, f64),
    points: impl Iterator<Item = &'p [f64; 2]>,
    desc: (&str, &str),
) -> Result<OffsetChart<'a, DB>, FigureError> {
    let peak_cm = points.fold(5.0_f64, |m, p| m.max(p[1].abs() * 100.0)) * 1.1;
    let xs = axis(figure, "distance", x_m)?;
    let ys = axis(figure, "offset", (-peak_cm, peak_cm))?;
    let mut c = ChartBuilder::on(body)
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.clone(), ys.clone())
        .map_err(fail(figure))?;
    mesh(
        c.configure_mesh()
            .x_desc(desc.0)
            .y_desc(desc.1)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_label_formatter(&|v| format!("{v:.0}")),
    )
    .draw()
    .map_err(fail(figure))?;
    Ok((c, xs, ys))
}

/// Largest magnitude an axis end may have. No quantity a figure shows comes near it
/// (positions within ±1e5 m and the few thousand kilometres a run could cover, offsets
/// and angles far smaller); plotters' range arithmetic overflows and loops near 1e306,
/// which hung `paddysim report` on a single log value of 1e306.
pub const MAX_AXIS_END: f64 = 1e12;

/// The axis `lo..hi` of `figure`, or an error naming the axis and its ends when they are
/// not finite or beyond [`MAX_AXIS_END`]: such data is refused before anything is drawn.
pub fn axis(
    figure: &str,
    what: &str,
    (lo, hi): (f64, f64),
) -> Result<std::ops::Range<f64>, FigureError> {
    if lo.is_finite() && hi.is_finite() && lo.abs() <= MAX_AXIS_END && hi.abs() <= MAX_AXIS_END {
        Ok(lo..hi)
    } else {
        Err(FigureError::new(
            figure,
            format!(
                "the {what} axis would run from {lo:e} to {hi:e}, beyond ±{MAX_AXIS_END:e}: \
                 the data holds values no run produces"
            ),
        ))
    }
}

/// `(x, y)` held within the chart `xs × ys` widened by its span on each side. Plotters
/// maps coordinates to `i32` pixels and overflows far outside its chart (a track point
/// 1e8 m off a 20-m field panicked); a point clamped this way is still off the chart, so
/// a line to it leaves the chart in about the same direction (the direction changes only
/// for points beyond the margin, which no sound data has).
pub fn near(
    xs: &std::ops::Range<f64>,
    ys: &std::ops::Range<f64>,
    (x, y): (f64, f64),
) -> (f64, f64) {
    let hold = |v: f64, r: &std::ops::Range<f64>| {
        let span = (r.end - r.start).abs();
        v.clamp(r.start.min(r.end) - span, r.start.max(r.end) + span)
    };
    (hold(x, xs), hold(y, ys))
}

/// `lo..hi` widened by `pad` of its span on each side, and to at least `min_span`.
pub fn padded(lo: f64, hi: f64, pad: f64, min_span: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi >= lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = (hi - lo).max(min_span);
    let mid = 0.5 * (lo + hi);
    (
        mid - 0.5 * span * (1.0 + 2.0 * pad),
        mid + 0.5 * span * (1.0 + 2.0 * pad),
    )
}

/// Ranges of x and y widened so that one metre is as long on both axes in a plot area of
/// `w_px × h_px`: a map must not squash a U-turn into an ellipse.
pub fn equal_aspect(
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    (w_px, h_px): (u32, u32),
) -> ((f64, f64), (f64, f64)) {
    let per_px_x = (x1 - x0) / f64::from(w_px.max(1));
    let per_px_y = (y1 - y0) / f64::from(h_px.max(1));
    let per_px = per_px_x.max(per_px_y);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let (hw, hh) = (
        0.5 * per_px * f64::from(w_px),
        0.5 * per_px * f64::from(h_px),
    );
    ((cx - hw, cx + hw), (cy - hh, cy + hh))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Caught: the table's axis read `L_T(m)`: the font drew the leading space of " (m)"
    /// as nothing.
    #[test]
    fn the_rest_of_a_subscripted_label_keeps_its_space() {
        let [b, s, r] = subscript_starts(100, (10, 6, 20), SPACE_PX);
        assert_eq!((s - b, r - s), (10, 6 + SPACE_PX));
        // Centred on x with the gap counted.
        assert_eq!(b + (10 + 6 + SPACE_PX + 20) / 2, 100);
    }

    #[test]
    fn equal_aspect_gives_one_scale_and_keeps_the_data() {
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 10.0), (0.0, 80.0), (400, 400));
        assert!((x1 - x0 - 80.0).abs() < 1e-9 && (y1 - y0 - 80.0).abs() < 1e-9);
        assert!(x0 <= 0.0 && x1 >= 10.0);
        let ((x0, x1), (y0, y1)) = equal_aspect((0.0, 30.0), (0.0, 10.0), (600, 300));
        assert!(((x1 - x0) / 600.0 - (y1 - y0) / 300.0).abs() < 1e-12);
        assert!(y0 <= 0.0 && y1 >= 10.0 && x0 <= 0.0 && x1 >= 30.0);
    }

    /// Caught: a 3-px line drawn by plotters was 1 px wide on a steep segment.
    #[test]
    fn a_thick_line_keeps_its_width_when_steep() {
        let (w, h) = (60u32, 60u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
            thick_polyline(&area, "t", &[(28, 2), (32, 58)], 3, RGBColor(0, 0, 0)).unwrap();
            area.present().unwrap();
        }
        for y in [10u32, 30, 50] {
            let dark = (0..w)
                .filter(|&x| buf[((y * w + x) * 3) as usize] < 128)
                .count();
            assert!((3..=5).contains(&dark), "row {y}: {dark} px");
        }
    }

    #[test]
    fn decimals_follow_the_span() {
        assert_eq!(decimals(50.0), 0);
        assert_eq!(decimals(2.0), 1);
        assert_eq!(decimals(0.3), 2);
        assert_eq!(decimals(0.04), 3);
        let labels: Vec<String> = (0..6)
            .map(|k| format!("{:.*}", decimals(0.3), 51.7 + 0.05 * f64::from(k)))
            .collect();
        let distinct: std::collections::BTreeSet<&String> = labels.iter().collect();
        assert_eq!(distinct.len(), labels.len(), "{labels:?}");
    }

    #[test]
    fn non_physical_axes_are_refused_and_far_points_held_near_the_chart() {
        assert_eq!(axis("f", "x", (0.0, 10.0)), Ok(0.0..10.0));
        let e = axis("offset", "y", (-1.1e306, 1.1e306)).unwrap_err();
        assert!(e.to_string().contains("offset") && e.to_string().contains("-1.1e306"));
        assert!(axis("f", "x", (0.0, f64::NAN)).is_err());
        let (xs, ys) = (0.0..20.0, -5.0..5.0);
        assert_eq!(near(&xs, &ys, (3.0, 1.0)), (3.0, 1.0));
        assert_eq!(near(&xs, &ys, (1e8, -1e8)), (40.0, -15.0));
    }

    #[test]
    fn padding_widens_and_survives_empty_data() {
        assert_eq!(padded(0.0, 10.0, 0.1, 1.0), (-1.0, 11.0));
        let (lo, hi) = padded(5.0, 5.0, 0.0, 2.0);
        assert_eq!((lo, hi), (4.0, 6.0));
        let (lo, hi) = padded(f64::INFINITY, f64::NEG_INFINITY, 0.0, 1.0);
        assert!(lo < hi);
    }
}
