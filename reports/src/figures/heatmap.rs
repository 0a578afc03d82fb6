//! A sweep as a heatmap over two of its axes (the others held at one value), each cell
//! labelled with its value, the best cell marked, and every cell within the seeds' noise of
//! the best (its 95 % CI overlapping the best's) marked too.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// The data of a heatmap: `z[iy][ix]` over the axis values, lower is better.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Title, e.g. the sweep's name.
    pub title: String,
    /// What the other axes are held at, e.g. `controller.guidance.lt_m = 1`.
    pub held: String,
    /// The x axis's parameter.
    pub x_label: String,
    /// The y axis's parameter.
    pub y_label: String,
    /// The x values as printed.
    pub x_values: Vec<String>,
    /// The y values as printed.
    pub y_values: Vec<String>,
    /// What the colour shows, with its unit.
    pub z_label: String,
    /// The values, `z[iy][ix]`; `None` where no run finished.
    pub z: Vec<Vec<Option<f64>>>,
    /// Each value's 95 % confidence interval `(low, high)` in z's unit, `ci[iy][ix]`
    /// (empty, or `None` in a cell, where there is none: one seed).
    pub ci: Vec<Vec<Option<(f64, f64)>>>,
}

impl Heatmap {
    /// The (ix, iy) of the lowest value.
    pub fn best(&self) -> Option<(usize, usize)> {
        let mut best: Option<(usize, usize, f64)> = None;
        for (iy, row) in self.z.iter().enumerate() {
            for (ix, v) in row.iter().enumerate() {
                if let Some(v) = v.filter(|v| v.is_finite()) {
                    if best.is_none_or(|(_, _, b)| v < b) {
                        best = Some((ix, iy, v));
                    }
                }
            }
        }
        best.map(|(ix, iy, _)| (ix, iy))
    }

    /// The cells other than the best whose CI overlaps the best's, the ones the seeds do
    /// not tell apart from it: framed only where that sets them apart, so empty when the
    /// best has no interval and when every other cell overlaps it (a frame on every cell
    /// said nothing; [`Heatmap::all_near_best`] says it in words instead).
    pub fn near_best(&self) -> Vec<(usize, usize)> {
        let near = self.overlapping_best();
        if self.is_every_other_cell(near.len()) {
            Vec::new()
        } else {
            near
        }
    }

    /// Every cell other than the best has a value whose CI overlaps the best's: no cell is
    /// told apart from the best by the seeds.
    pub fn all_near_best(&self) -> bool {
        self.is_every_other_cell(self.overlapping_best().len())
    }

    /// Whether `near` cells (overlapping the best) are all the cells with a value but the
    /// best itself.
    fn is_every_other_cell(&self, near: usize) -> bool {
        let valued = self
            .z
            .iter()
            .flatten()
            .flatten()
            .filter(|v| v.is_finite())
            .count();
        near > 0 && near + 1 == valued
    }

    /// The cells other than the best whose CI overlaps the best's (empty when the best has
    /// no interval).
    fn overlapping_best(&self) -> Vec<(usize, usize)> {
        let ci = |ix: usize, iy: usize| self.ci.get(iy).and_then(|r| r.get(ix)).copied().flatten();
        let Some((bx, by)) = self.best() else {
            return Vec::new();
        };
        let Some((_, best_hi)) = ci(bx, by) else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (iy, row) in self.z.iter().enumerate() {
            for ix in 0..row.len() {
                if (ix, iy) != (bx, by) && ci(ix, iy).is_some_and(|(lo, _)| lo <= best_hi) {
                    out.push((ix, iy));
                }
            }
        }
        out
    }

    fn z_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .z
            .iter()
            .flatten()
            .flatten()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
                (lo.min(v), hi.max(v))
            });
        if lo.is_finite() {
            (lo, hi.max(lo + 1e-9))
        } else {
            (0.0, 1.0)
        }
    }
}

/// The figure of a [`Heatmap`].
pub struct HeatmapFigure<'a> {
    map: &'a Heatmap,
}

impl<'a> HeatmapFigure<'a> {
    /// The figure of `map`.
    pub fn new(map: &'a Heatmap) -> HeatmapFigure<'a> {
        HeatmapFigure { map }
    }
}

/// The subtitle's note when the seeds tell no cell apart from the best.
const ALL_NEAR_NOTE: &str = " · every cell's 95 % CI overlaps the lowest's";

/// The marker of a cell within the noise of the best: white, seen on every colour of the
/// scale and apart from the best's red.
const NEAR: RGBColor = WHITE;

/// Low is good: pale yellow to dark purple-blue would read backwards, so the scale runs
/// from dark (low) to bright (high), viridis-like, by hand to need no colour-map feature.
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = t.clamp(0.0, 1.0);
    let k = STOPS
        .windows(2)
        .position(|w| t <= w[1].0)
        .unwrap_or(STOPS.len() - 2);
    let ((t0, a), (t1, b)) = (STOPS[k], STOPS[k + 1]);
    let f = (t - t0) / (t1 - t0);
    let mix = |i: usize| (a[i] + f * (b[i] - a[i])).round() as u8;
    RGBColor(mix(0), mix(1), mix(2))
}

impl Figure for HeatmapFigure<'_> {
    fn name(&self) -> &str {
        "heatmap"
    }

    fn size_px(&self) -> (u32, u32) {
        (1000, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let m = self.map;
        root.fill(&WHITE).map_err(fail(name))?;
        let (head, rest) = root.split_vertically(64);
        draw_heading(&head, name, m)?;
        let (body, foot) = rest.split_vertically(rest.dim_in_pixel().1 - 36);
        let near_best = m.near_best();
        let mut entries = vec![("lowest mean", Mark::Square(RED))];
        if !near_best.is_empty() {
            entries.push(("95 % CI overlaps the lowest's", Mark::SquareOnDark(NEAR)));
        }
        style::legend(&foot, name, &entries)?;
        let (plot, bar) = body.split_horizontally(body.dim_in_pixel().0 - 130);
        let mut c = grid_chart(&plot, name, m)?;
        let (lo, hi) = m.z_range();
        let (nx, ny) = (m.x_values.len().max(1), m.y_values.len().max(1));
        let cell_px =
            (plot.dim_in_pixel().0 as usize / nx).min(plot.dim_in_pixel().1 as usize / ny);
        let label_px = (cell_px / 5).clamp(9, 16) as u32;
        draw_cells(&mut c, name, m, (lo, hi), label_px)?;
        for (ix, iy) in near_best {
            let (x, y) = (ix as f64, iy as f64);
            c.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.06, y + 0.06), (x + 0.94, y + 0.94)],
                NEAR.stroke_width(3),
            )))
            .map_err(fail(name))?;
        }
        if let Some((ix, iy)) = m.best() {
            let (x, y) = (ix as f64, iy as f64);
            c.draw_series(std::iter::once(Rectangle::new(
                [(x + 0.04, y + 0.04), (x + 0.96, y + 0.96)],
                RED.stroke_width(4),
            )))
            .map_err(fail(name))?;
        }
        draw_colour_bar(&bar, name, &m.z_label, (lo, hi))
    }
}

/// The title, and under it what the colour shows, what the other axes are held at and,
/// when the seeds tell no cell apart from the best, a note that says so.
fn draw_heading<DB: DrawingBackend>(
    head: &DrawingArea<DB, Shift>,
    name: &str,
    m: &Heatmap,
) -> Result<(), FigureError> {
    let (head1, head2) = head.split_vertically(38);
    style::title(&head1, name, &m.title)?;
    head2
        .draw(&Text::new(
            format!(
                "{} · other axes: {}{}",
                m.z_label,
                m.held,
                if m.all_near_best() { ALL_NEAR_NOTE } else { "" }
            ),
            (head2.dim_in_pixel().0 as i32 / 2, 10),
            style::text(style::TICK_PX).pos(Pos::new(HPos::Center, VPos::Center)),
        ))
        .map_err(fail(name))?;
    Ok(())
}

/// A tick formatter that prints `values[i]` at the centre of cell `i` (ticks fall on the
/// cells' edges and centres; only the centres are labelled).
fn centre_label(values: Vec<String>) -> impl Fn(&f64) -> String {
    move |v: &f64| {
        let i = v.floor() as usize;
        if (v - v.floor() - 0.5).abs() < 1e-6 {
            values.get(i).cloned().unwrap_or_default()
        } else {
            String::new()
        }
    }
}

/// The chart of the cells, one unit each (cell `(ix, iy)` spans `ix..ix+1`,
/// `iy..iy+1`), its axes labelled with the axis values.
fn grid_chart<'a, DB: DrawingBackend>(
    plot: &'a DrawingArea<DB, Shift>,
    name: &str,
    m: &Heatmap,
) -> Result<style::Chart<'a, DB>, FigureError> {
    let (nx, ny) = (m.x_values.len().max(1), m.y_values.len().max(1));
    let mut c = ChartBuilder::on(plot)
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
        .map_err(fail(name))?;
    let x_fmt = centre_label(m.x_values.clone());
    let y_fmt = centre_label(m.y_values.clone());
    style::mesh(
        c.configure_mesh()
            .disable_mesh()
            .x_desc(m.x_label.as_str())
            .y_desc(m.y_label.as_str())
            .x_labels(2 * nx + 1)
            .y_labels(2 * ny + 1)
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt),
    )
    .draw()
    .map_err(fail(name))?;
    Ok(c)
}

/// Every cell coloured by its value between `lo` and `hi` (grey where no run finished)
/// and labelled with it, in black on the bright end of the scale and white elsewhere.
fn draw_cells<DB: DrawingBackend>(
    c: &mut style::Chart<'_, DB>,
    name: &str,
    m: &Heatmap,
    (lo, hi): (f64, f64),
    label_px: u32,
) -> Result<(), FigureError> {
    for (iy, row) in m.z.iter().enumerate() {
        for (ix, v) in row.iter().enumerate() {
            let (x, y) = (ix as f64, iy as f64);
            let fill = match v {
                Some(v) if v.is_finite() => colour((v - lo) / (hi - lo)),
                _ => RGBColor(200, 200, 200),
            };
            c.draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                fill.filled(),
            )))
            .map_err(fail(name))?;
            let label = v.map_or_else(|| "–".to_string(), |v| format!("{v:.2}"));
            let ink = if v.is_some_and(|v| (v - lo) / (hi - lo) > 0.6) {
                BLACK
            } else {
                WHITE
            };
            c.draw_series(std::iter::once(Text::new(
                label,
                (x + 0.5, y + 0.5),
                style::text(label_px)
                    .color(&ink)
                    .pos(Pos::new(HPos::Center, VPos::Center)),
            )))
            .map_err(fail(name))?;
        }
    }
    Ok(())
}

/// The colour bar, its 6 ticks with the decimals their step needs (a range of a few
/// millimetres printed with one decimal repeats its labels).
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    name: &str,
    z_label: &str,
    (lo, hi): (f64, f64),
) -> Result<(), FigureError> {
    let bar_decimals = style::decimals(hi - lo);
    let mut cb = ChartBuilder::on(bar)
        .margin_top(12)
        .margin_bottom(62)
        .margin_right(12)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, style::axis(name, "colour bar", (lo, hi))?)
        .map_err(fail(name))?;
    cb.configure_mesh()
        .disable_mesh()
        // White tick marks: drawn, beside the bar they read as a full stop after each
        // label ("4.2."); their length still keeps the labels off the bar.
        .axis_style(WHITE)
        .disable_x_axis()
        .y_desc(z_label)
        .axis_desc_style(style::text(style::TICK_PX))
        .y_labels(6)
        .y_label_formatter(&|v| format!("{v:.bar_decimals$}"))
        .label_style(style::text(style::TICK_PX))
        .draw()
        .map_err(fail(name))?;
    let steps = 100;
    cb.draw_series((0..steps).map(|k| {
        let a = lo + (hi - lo) * k as f64 / steps as f64;
        let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            colour(k as f64 / (steps - 1) as f64).filled(),
        )
    }))
    .map_err(fail(name))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{png, png_rgb, svg, svg_texts};

    fn map() -> Heatmap {
        // A bowl with its minimum at (ix, iy) = (2, 1).
        let z = (0..3)
            .map(|iy| {
                (0..4)
                    .map(|ix| {
                        let (dx, dy) = (ix as f64 - 2.0, iy as f64 - 1.0);
                        (ix != 0 || iy != 2).then_some(4.0 + dx * dx + 2.0 * dy * dy)
                    })
                    .collect()
            })
            .collect();
        Heatmap {
            title: "bowl".into(),
            held: "lt = 1".into(),
            x_label: "kp".into(),
            y_label: "kd".into(),
            x_values: vec!["0.1".into(), "0.2".into(), "0.3".into(), "0.4".into()],
            y_values: vec!["0".into(), "0.5".into(), "1".into()],
            z_label: "XTE RMS (cm)".into(),
            z,
            ci: Vec::new(),
        }
    }

    /// [`map`] with a CI of ± `half_width` around every value.
    fn map_with_ci(half_width: f64) -> Heatmap {
        let mut m = map();
        m.ci =
            m.z.iter()
                .map(|r| {
                    r.iter()
                        .map(|v| v.map(|v| (v - half_width, v + half_width)))
                        .collect()
                })
                .collect();
        m
    }

    /// Caught: the best cell was marked alone when its neighbour was within the noise.
    #[test]
    fn cells_whose_ci_overlaps_the_best_are_marked() {
        // ±0.6 cm around each value: the best (4.0) reaches 4.6, the cells at 5.0 reach
        // down to 4.4 and overlap; those at 6.0 and above do not.
        let mut m = map_with_ci(0.6);
        assert_eq!(m.near_best(), vec![(1, 1), (3, 1)]);
        let doc = svg(&HeatmapFigure::new(&m)).unwrap();
        // Two cells and the legend's swatch.
        assert_eq!(
            doc.matches(r##"fill="none" stroke="#FFFFFF""##).count(),
            2 + 1
        );
        assert!(
            svg_texts(&doc).iter().any(|t| t == "XTE RMS (cm)"),
            "the colour bar's title"
        );
        m.ci.clear();
        assert_eq!(m.near_best(), Vec::<(usize, usize)>::new());
    }

    /// Caught: a sweep whose cells all lay within the seeds' noise framed every cell "CI
    /// overlaps the lowest's", which then said nothing.
    #[test]
    fn when_every_cell_overlaps_the_best_none_is_framed_and_the_subtitle_says_so() {
        let m = map_with_ci(50.0);
        assert!(m.all_near_best());
        assert!(m.near_best().is_empty());
        let doc = svg(&HeatmapFigure::new(&m)).unwrap();
        assert_eq!(doc.matches(r##"fill="none" stroke="#FFFFFF""##).count(), 0);
        let texts = svg_texts(&doc);
        assert!(
            texts.iter().any(|t| t.ends_with(ALL_NEAR_NOTE)),
            "{texts:?}"
        );
        assert!(!texts
            .iter()
            .any(|t| t.contains("overlaps the lowest's") && !t.ends_with(ALL_NEAR_NOTE)));
    }

    /// Caught: a sweep whose cells lie within 2 mm printed its colour bar as `4.4, 4.3, 4.3`.
    #[test]
    fn the_colour_bar_labels_stay_distinct_over_a_narrow_range() {
        let mut m = map();
        m.z = vec![
            vec![Some(4.29), Some(4.44), Some(4.40), Some(4.41)],
            vec![Some(4.35), Some(4.38), Some(4.33), Some(4.36)],
            vec![Some(4.30), Some(4.31), Some(4.42), Some(4.39)],
        ];
        let texts = svg_texts(&svg(&HeatmapFigure::new(&m)).unwrap());
        // The colour bar is drawn last: its labels follow its title.
        let title = texts
            .iter()
            .rposition(|t| *t == m.z_label)
            .expect("the colour bar's title");
        let labels: Vec<&String> = texts[title + 1..]
            .iter()
            .filter(|t| t.parse::<f64>().is_ok())
            .collect();
        assert!(labels.len() >= 3, "{labels:?} of {texts:?}");
        let distinct: std::collections::HashSet<_> = labels.iter().collect();
        assert_eq!(distinct.len(), labels.len(), "repeated labels {labels:?}");
    }

    /// Caught: the colour bar's ticks read "4.2." (each tick mark a dot after its label).
    #[test]
    fn nothing_is_drawn_between_the_colour_bar_and_its_labels() {
        let m = map();
        let fig = HeatmapFigure::new(&m);
        let (w, h, rgb) = png_rgb(&png(&fig).unwrap()).unwrap();
        let at = |x: u32, y: u32| {
            let i = 3 * (y * w + x) as usize;
            (rgb[i], rgb[i + 1], rgb[i + 2])
        };
        let white = (255, 255, 255);
        let y_mid = h / 2;
        // From the right edge: the margin, then the bar.
        let bar_right = (0..w).rev().find(|&x| at(x, y_mid) != white).unwrap();
        let bar_left = (0..bar_right)
            .rev()
            .find(|&x| at(x, y_mid) == white)
            .unwrap()
            + 1;
        let rows: Vec<u32> = (0..h).filter(|&y| at(bar_left + 2, y) != white).collect();
        assert!(rows.len() > 100, "the bar is {} px high", rows.len());
        for &y in &rows {
            for x in bar_left - 4..bar_left - 1 {
                assert_eq!(
                    at(x, y),
                    white,
                    "ink at ({x}, {y}) left of the bar at {bar_left}"
                );
            }
        }
    }

    #[test]
    fn best_is_the_lowest_cell() {
        assert_eq!(map().best(), Some((2, 1)));
        let mut empty = map();
        empty.z = vec![vec![None; 4]; 3];
        assert_eq!(empty.best(), None);
    }

    #[test]
    fn every_value_is_written_in_its_cell() {
        let m = map();
        let texts = svg_texts(&svg(&HeatmapFigure::new(&m)).unwrap());
        let has = |t: &str| texts.iter().any(|s| s == t);
        for row in &m.z {
            for v in row.iter().flatten() {
                assert!(has(&format!("{v:.2}")), "{v}");
            }
        }
        assert!(has("–"), "the missing cell is marked");
        for label in m.x_values.iter().chain(&m.y_values) {
            assert!(has(label), "{label}");
        }
    }

    #[test]
    fn the_png_shows_the_colour_scale_and_the_marker() {
        let m = map();
        let fig = HeatmapFigure::new(&m);
        let (w, h, rgb) = png_rgb(&png(&fig).unwrap()).unwrap();
        assert_eq!((w, h), fig.size_px());
        let has = |c: RGBColor| {
            rgb.chunks_exact(3)
                .any(|p| (p[0], p[1], p[2]) == (c.0, c.1, c.2))
        };
        assert!(has(colour(0.0)), "the lowest colour");
        assert!(has(colour(1.0)), "the highest colour");
        assert!(has(RED), "the marker");
    }

    #[test]
    fn the_colour_scale_runs_dark_to_bright() {
        let lum =
            |c: RGBColor| 0.3 * f64::from(c.0) + 0.59 * f64::from(c.1) + 0.11 * f64::from(c.2);
        let l: Vec<f64> = (0..=10).map(|k| lum(colour(f64::from(k) / 10.0))).collect();
        assert!(l.windows(2).all(|w| w[1] > w[0]), "{l:?}");
    }
}
