//! A run's track, as in the paper's Figs. 4 and 5: the planned passes, the ground truth,
//! the controller's estimate and the GPS fixes, U-turns included; beside it a zoom where
//! the 1 Hz fixes and the 5 Hz estimates can be told apart. A run of a single row has no
//! map worth drawing at 1:1 (a strip a few centimetres wide): its whole row is drawn as
//! the offset from the line against the distance along it instead, above the zoom.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use crate::trace::{rate_label, RunTrace};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The track figure of a run.
pub struct TrackFigure<'a> {
    trace: &'a RunTrace,
    zoom: std::ops::Range<usize>,
}

/// The legend's mark of the planned pass: dashed, as the pass is drawn.
const PLANNED_PASS_MARK: Mark = Mark::Dashed(BLACK, 1);

/// Seconds of row following the zoom shows.
const ZOOM_S: f64 = 8.0;

impl<'a> TrackFigure<'a> {
    /// The figure of `trace`; the zoom shows `ZOOM_S` seconds from the middle of the first
    /// row it follows.
    pub fn new(trace: &'a RunTrace) -> TrackFigure<'a> {
        let s = &trace.samples;
        let zoom = trace
            .row_stretches()
            .into_iter()
            .max_by_key(|r| r.len())
            .map(|r| {
                let mid = r.start + r.len() / 2;
                let t0 = s[mid].t_s - 0.5 * ZOOM_S;
                let a = (r.start..mid).find(|&i| s[i].t_s >= t0).unwrap_or(r.start);
                let b = (mid..r.end)
                    .find(|&i| s[i].t_s > t0 + ZOOM_S)
                    .unwrap_or(r.end);
                a..b
            })
            .unwrap_or(0..s.len());
        TrackFigure { trace, zoom }
    }

    /// The samples the zoom shows.
    pub fn zoom(&self) -> std::ops::Range<usize> {
        self.zoom.clone()
    }

    /// The legend's names of the estimate and the fixes, with their measured rates.
    pub fn legend_labels(&self) -> RateLabels {
        let with_rate = |what: &str, hz: Option<f64>| match hz {
            Some(hz) => format!("{what} ({})", rate_label(hz)),
            None => what.to_string(),
        };
        RateLabels {
            estimate: with_rate("estimate", self.trace.tick_rate_hz()),
            fix: with_rate("GPS fix", self.trace.fix_rate_hz()),
        }
    }

    /// The zoom's caption: its window in seconds from the run's start (a capture's clock
    /// reads seconds of the UTC day, 86409 s meant nothing).
    pub fn zoom_caption(&self) -> String {
        let s = &self.trace.samples;
        let start = s.first().map_or(0.0, |x| x.t_s);
        let z = &s[self.zoom.clone()];
        let (t0, t1) = (
            z.first().map_or(start, |x| x.t_s) - start,
            z.last().map_or(start, |x| x.t_s) - start,
        );
        format!("zoom: {t0:.0}–{t1:.0} s from the start (axes not to scale)")
    }

    /// The layout this run gets: [`Layout::Row`] for a run of one pass.
    pub fn layout(&self) -> Layout {
        if self.trace.passes.len() == 1 {
            Layout::Row
        } else {
            Layout::Map
        }
    }
}

/// The legend's names of the sampled series, each with its measured rate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RateLabels {
    /// The controller's estimate: "estimate (5 Hz)".
    pub estimate: String,
    /// The GPS fixes: "GPS fix (10 Hz)".
    pub fix: String,
}

/// Distance along the pass `a`–`b` from `a` and offset from it, positive to the right of
/// the direction of travel (the controller's sign), both in m.
fn along_and_offset(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> (f64, f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len = (dx * dx + dy * dy).sqrt().max(f64::MIN_POSITIVE);
    let (ux, uy) = (dx / len, dy / len);
    let (px, py) = (p[0] - a[0], p[1] - a[1]);
    (px * ux + py * uy, px * uy - py * ux)
}

/// The point of segment `a`–`b` nearest to `p`.
fn nearest_on_segment(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [a[0] + t * dx, a[1] + t * dy]
}

/// The segment of the planned passes nearest to `p`.
fn nearest_segment(passes: &[[[f64; 2]; 2]], p: [f64; 2]) -> Option<([f64; 2], [f64; 2])> {
    let d2 = |q: [f64; 2]| (q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2);
    passes.iter().map(|s| (s[0], s[1])).min_by(|a, b| {
        d2(nearest_on_segment(a.0, a.1, p)).total_cmp(&d2(nearest_on_segment(b.0, b.1, p)))
    })
}

/// The part of segment `a`–`b` inside the box `xs × ys` (Liang–Barsky), if any.
fn clip(
    a: [f64; 2],
    b: [f64; 2],
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<([f64; 2], [f64; 2])> {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a[0] - x0),
        (dx, x1 - a[0]),
        (-dy, a[1] - y0),
        (dy, y1 - a[1]),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then(|| {
        (
            [a[0] + t0 * dx, a[1] + t0 * dy],
            [a[0] + t1 * dx, a[1] + t1 * dy],
        )
    })
}

/// How the track is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// The field at 1:1 beside (or above) the zoom: several passes.
    Map,
    /// One pass: the whole row as offset (cm) against distance along it (m), above the
    /// zoom (at 1:1 it was a strip a few centimetres wide that showed nothing).
    Row,
}

/// Which part of a one-pass run a row panel shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RowPart {
    /// The whole row, the zoomed stretch marked.
    Whole,
    /// The zoomed stretch.
    Zoom,
}

/// The map's panel and the zoom's, fitted to the map's aspect (width over height): a wide
/// field goes above the zoom at full width (side by side, three quarters of its panel
/// stayed empty), a tall one gets a narrow strip and the zoom the rest.
fn layout<DB: DrawingBackend>(
    body: &DrawingArea<DB, Shift>,
    aspect: f64,
) -> (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>) {
    let (w, h) = body.dim_in_pixel();
    if aspect > 2.0 {
        let map_h = (f64::from(w) / aspect + 100.0).clamp(f64::from(h) / 3.0, f64::from(h) / 2.0);
        body.split_vertically(map_h as u32)
    } else if aspect < 0.5 {
        body.split_horizontally(w / 4)
    } else {
        body.split_horizontally(w * 11 / 20)
    }
}

fn bounds<'p>(points: impl Iterator<Item = &'p [f64; 2]>) -> ((f64, f64), (f64, f64)) {
    points.fold(
        (
            (f64::INFINITY, f64::NEG_INFINITY),
            (f64::INFINITY, f64::NEG_INFINITY),
        ),
        |((x0, x1), (y0, y1)), p| ((x0.min(p[0]), x1.max(p[0])), (y0.min(p[1]), y1.max(p[1]))),
    )
}

impl TrackFigure<'_> {
    /// The whole track at 1:1 on `left`, with the zoomed window `zx × zy` marked.
    fn draw_map<DB: DrawingBackend>(
        &self,
        left: &DrawingArea<DB, Shift>,
        (xr, yr): ((f64, f64), (f64, f64)),
        (zx, zy): ((f64, f64), (f64, f64)),
    ) -> Result<(), FigureError> {
        let name = self.name();
        let tr = self.trace;
        let fixes = tr.fixes();
        let truth: Vec<(f64, f64)> = tr
            .samples
            .iter()
            .map(|s| (s.true_xy_m[0], s.true_xy_m[1]))
            .collect();
        let est: Vec<(f64, f64)> = tr
            .samples
            .iter()
            .filter_map(|s| s.est_xy_m.map(|p| (p[0], p[1])))
            .collect();
        let (lw, lh) = left.dim_in_pixel();
        let (xr, yr) = style::equal_aspect(xr, yr, (lw.saturating_sub(90), lh.saturating_sub(90)));
        let (xs, ys) = (style::axis(name, "x", xr)?, style::axis(name, "y", yr)?);
        let mut map = ChartBuilder::on(left)
            .caption("whole run (1:1)", style::text(style::CAPTION_PX))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(50)
            .build_cartesian_2d(xs.clone(), ys.clone())
            .map_err(fail(name))?;
        style::mesh(
            map.configure_mesh()
                .x_desc("field x (m)")
                .y_desc("field y (m)")
                .x_label_formatter(&|v| format!("{v:.0}"))
                .y_label_formatter(&|v| format!("{v:.0}")),
        )
        .draw()
        .map_err(fail(name))?;
        map.draw_series(LineSeries::new(truth.clone(), style::TRUTH.stroke_width(2)))
            .map_err(fail(name))?;
        for pass in &tr.passes {
            map.draw_series(DashedLineSeries::new(
                pass.iter().map(|p| (p[0], p[1])),
                6,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(fail(name))?;
        }
        // The estimate and the fixes are not in the map's bounds: held near the chart.
        map.draw_series(LineSeries::new(
            est.iter().map(|&p| style::near(&xs, &ys, p)),
            style::ESTIMATE.stroke_width(1),
        ))
        .map_err(fail(name))?;
        map.draw_series(fixes.iter().map(|(_, p)| {
            Circle::new(style::near(&xs, &ys, (p[0], p[1])), 2, style::GPS.filled())
        }))
        .map_err(fail(name))?;

        map.draw_series(std::iter::once(Rectangle::new(
            [(zx.0, zy.0), (zx.1, zy.1)],
            style::SECOND.stroke_width(3),
        )))
        .map_err(fail(name))?;
        Ok(())
    }

    /// A panel of a one-pass run in the row's own coordinates: offset from the pass (cm)
    /// against the distance along it (m), the pass at 0. `part` is the whole row (with the
    /// zoomed stretch marked) or the zoom (estimates as × and larger fixes).
    fn draw_row<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        pass: [[f64; 2]; 2],
        part: RowPart,
    ) -> Result<(), FigureError> {
        let name = self.name();
        let series = self.row_series(pass, part);
        let (len_m, _) = along_and_offset(pass[0], pass[1], pass[1]);
        let (xs, ys) = row_axes(name, &series, len_m, part)?;
        let RowSeries { truth, est, fixes } = series;
        let caption = match part {
            RowPart::Whole => "whole row: offset from the planned pass (axes not to scale)".into(),
            RowPart::Zoom => self.zoom_caption(),
        };
        let mut chart = row_chart(area, name, caption, (&xs, &ys))?;
        let (dash_w, fix_r) = match part {
            RowPart::Whole => (1, 2),
            RowPart::Zoom => (2, 5),
        };
        chart
            .draw_series(DashedLineSeries::new(
                [(xs.start.max(0.0), 0.0), (xs.end.min(len_m), 0.0)],
                8,
                5,
                BLACK.stroke_width(dash_w),
            ))
            .map_err(fail(name))?;
        if let (RowPart::Whole, Some((zx, zy))) = (part, self.row_zoom_box(pass)) {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [
                        style::near(&xs, &ys, (zx.0, zy.0)),
                        style::near(&xs, &ys, (zx.1, zy.1)),
                    ],
                    style::SECOND.stroke_width(3),
                )))
                .map_err(fail(name))?;
        }
        chart
            .draw_series(LineSeries::new(truth, style::TRUTH.stroke_width(2)))
            .map_err(fail(name))?;
        let est: Vec<(f64, f64)> = est.into_iter().map(|p| style::near(&xs, &ys, p)).collect();
        chart
            .draw_series(LineSeries::new(
                est.clone(),
                style::ESTIMATE.stroke_width(1),
            ))
            .map_err(fail(name))?;
        if part == RowPart::Zoom {
            chart
                .draw_series(
                    est.into_iter()
                        .map(|p| Cross::new(p, 4, style::ESTIMATE.stroke_width(2))),
                )
                .map_err(fail(name))?;
        }
        chart
            .draw_series(
                fixes
                    .into_iter()
                    .map(|p| Circle::new(style::near(&xs, &ys, p), fix_r, style::GPS.filled())),
            )
            .map_err(fail(name))?;
        Ok(())
    }

    /// The truth, the estimates and the fixes of `part` of a one-pass run in the row's
    /// coordinates (m along `pass`, cm right of it).
    fn row_series(&self, pass: [[f64; 2]; 2], part: RowPart) -> RowSeries {
        let tr = self.trace;
        let row = |p: [f64; 2]| {
            let (a, o) = along_and_offset(pass[0], pass[1], p);
            (a, o * 100.0)
        };
        let samples = match part {
            RowPart::Whole => &tr.samples[..],
            RowPart::Zoom => &tr.samples[self.zoom.clone()],
        };
        let (t0, t1) = (
            samples.first().map_or(0.0, |s| s.t_s),
            samples.last().map_or(0.0, |s| s.t_s),
        );
        RowSeries {
            truth: samples.iter().map(|s| row(s.true_xy_m)).collect(),
            est: samples.iter().filter_map(|s| s.est_xy_m.map(row)).collect(),
            fixes: tr
                .fixes()
                .iter()
                .filter(|(t, _)| *t >= t0 && *t <= t1)
                .map(|(_, p)| row(*p))
                .collect(),
        }
    }

    /// The zoomed stretch of a one-pass run in the row's coordinates (m along, cm across).
    fn row_zoom_box(&self, pass: [[f64; 2]; 2]) -> Option<((f64, f64), (f64, f64))> {
        let z = &self.trace.samples[self.zoom.clone()];
        let points: Vec<(f64, f64)> = z
            .iter()
            .flat_map(|s| std::iter::once(s.true_xy_m).chain(s.est_xy_m))
            .map(|p| along_and_offset(pass[0], pass[1], p))
            .filter(|p| p.1.abs() <= 1.0)
            .collect();
        let first = points.first()?;
        let ((a0, a1), (o0, o1)) = points.iter().fold(
            ((first.0, first.0), (first.1, first.1)),
            |((a0, a1), (o0, o1)), p| ((a0.min(p.0), a1.max(p.0)), (o0.min(p.1), o1.max(p.1))),
        );
        Some(((a0, a1), style::padded(o0 * 100.0, o1 * 100.0, 0.12, 0.5)))
    }
}

/// The series of a row panel, in the row's coordinates: (m along the pass, cm right of it).
struct RowSeries {
    /// The true positions.
    truth: Vec<(f64, f64)>,
    /// The controller's estimates.
    est: Vec<(f64, f64)>,
    /// The GPS fixes.
    fixes: Vec<(f64, f64)>,
}

/// A row panel's axes (m along, cm across): the ranges of the truth, the line itself and
/// whatever else lies within a metre of it (an estimate far off is held at the edge rather
/// than shrinking the row to a line); the whole row shows the whole pass, `len_m` long.
fn row_axes(
    name: &str,
    RowSeries { truth, est, fixes }: &RowSeries,
    len_m: f64,
    part: RowPart,
) -> Result<(std::ops::Range<f64>, std::ops::Range<f64>), FigureError> {
    let ends = match part {
        RowPart::Whole => vec![(0.0, 0.0), (len_m, 0.0)],
        RowPart::Zoom => Vec::new(),
    };
    let range = |points: &mut dyn Iterator<Item = &(f64, f64)>| {
        points.fold(
            (
                (f64::INFINITY, f64::NEG_INFINITY),
                (f64::INFINITY, f64::NEG_INFINITY),
            ),
            |((a0, a1), (o0, o1)), p| ((a0.min(p.0), a1.max(p.0)), (o0.min(p.1), o1.max(p.1))),
        )
    };
    let near_line = |p: &&(f64, f64)| p.1.abs() <= 100.0;
    let ((a0, a1), (o0, o1)) = range(
        &mut truth
            .iter()
            .chain(est.iter().chain(fixes.iter()).filter(near_line))
            .chain(ends.iter())
            .chain([(truth.first().map_or(0.0, |p| p.0), 0.0)].iter()),
    );
    let (along_pad, offset_pad) = match part {
        RowPart::Whole => (0.02, 0.08),
        RowPart::Zoom => (0.03, 0.12),
    };
    let xs = style::axis(name, "along the row", style::padded(a0, a1, along_pad, 0.5))?;
    let ys = style::axis(name, "row offset", style::padded(o0, o1, offset_pad, 2.0))?;
    Ok((xs, ys))
}

/// A row panel's chart over `xs × ys`, its mesh drawn: ten ticks along, six across
/// (`decimals` reckons with six).
fn row_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    name: &str,
    caption: String,
    (xs, ys): (&std::ops::Range<f64>, &std::ops::Range<f64>),
) -> Result<style::Chart<'a, DB>, FigureError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, style::text(style::CAPTION_PX))
        .margin(12)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(xs.clone(), ys.clone())
        .map_err(fail(name))?;
    let dx = style::decimals((xs.end - xs.start) * 6.0 / 10.0);
    let dy = style::decimals(ys.end - ys.start);
    style::mesh(
        chart
            .configure_mesh()
            .x_desc("distance along the planned pass (m)")
            .y_desc("offset (cm), + right of the pass")
            .x_labels(10)
            .y_labels(6)
            .x_label_formatter(&|v| format!("{v:.dx$}"))
            .y_label_formatter(&|v| format!("{v:.dy$}")),
    )
    .draw()
    .map_err(fail(name))?;
    Ok(chart)
}

impl Figure for TrackFigure<'_> {
    fn name(&self) -> &str {
        "track"
    }

    fn size_px(&self) -> (u32, u32) {
        (1300, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let tr = self.trace;
        let labels = self.legend_labels();
        let body = style::frame(
            root,
            name,
            &format!("Track: {}", tr.title),
            &[
                ("planned pass", PLANNED_PASS_MARK),
                (tr.truth.track_label(), Mark::Line(style::TRUTH, 2)),
                (
                    labels.estimate.as_str(),
                    Mark::LineCross(style::ESTIMATE, 1),
                ),
                (labels.fix.as_str(), Mark::Dot(style::GPS)),
                ("zoomed window", Mark::Square(style::SECOND)),
            ],
        )?;
        if let (Layout::Row, Some(&pass)) = (self.layout(), tr.passes.first()) {
            let (whole, zoom) = body.split_vertically(body.dim_in_pixel().1 * 9 / 20);
            self.draw_row(&whole, pass, RowPart::Whole)?;
            return self.draw_row(&zoom, pass, RowPart::Zoom);
        }
        let window = self.zoom_window();
        // The whole track, one metre as long on both axes.
        let all = bounds(
            tr.samples
                .iter()
                .map(|s| &s.true_xy_m)
                .chain(tr.passes.iter().flatten()),
        );
        let xr = style::padded(all.0 .0, all.0 .1, 0.05, 2.0);
        let yr = style::padded(all.1 .0, all.1 .1, 0.05, 2.0);
        let (left, right) = layout(&body, (xr.1 - xr.0) / (yr.1 - yr.0));
        self.draw_map(&left, (xr, yr), (window.x, window.y))?;
        self.draw_zoom(&right, &window)
    }
}

/// The zoom of a run of several passes, in field coordinates (m): a few seconds of one
/// row, axes not to scale.
struct ZoomWindow {
    /// The x range.
    x: (f64, f64),
    /// The y range.
    y: (f64, f64),
    /// The fixes received in its seconds.
    fixes: Vec<[f64; 2]>,
}

impl TrackFigure<'_> {
    /// The zoom's window: its samples, the fixes of its seconds and the planned pass's
    /// points nearest to them, so that the pass beside the zoomed stretch is in view.
    fn zoom_window(&self) -> ZoomWindow {
        let tr = self.trace;
        let z = &tr.samples[self.zoom.clone()];
        let (t0, t1) = (
            z.first().map_or(0.0, |s| s.t_s),
            z.last().map_or(0.0, |s| s.t_s),
        );
        let fixes: Vec<[f64; 2]> = tr
            .fixes()
            .iter()
            .filter(|(t, _)| *t >= t0 && *t <= t1)
            .map(|(_, p)| *p)
            .collect();
        let on_pass: Vec<[f64; 2]> = z
            .iter()
            .filter_map(|s| {
                let (a, b) = nearest_segment(&tr.passes, s.true_xy_m)?;
                Some(nearest_on_segment(a, b, s.true_xy_m))
            })
            .collect();
        let zb = bounds(
            z.iter()
                .map(|s| &s.true_xy_m)
                .chain(z.iter().filter_map(|s| s.est_xy_m.as_ref()))
                .chain(fixes.iter())
                .chain(on_pass.iter()),
        );
        ZoomWindow {
            x: style::padded(zb.0 .0, zb.0 .1, 0.12, 0.02),
            y: style::padded(zb.1 .0, zb.1 .1, 0.12, 0.02),
            fixes,
        }
    }

    /// The zoom's chart over `zx × zy`, its mesh drawn. Across the row the ticks are the
    /// offset from the pass in cm (the absolute 4.980 … 5.020 m said nothing); along it,
    /// metres of the field.
    fn zoom_chart<'a, DB: DrawingBackend>(
        &self,
        right: &'a DrawingArea<DB, Shift>,
        (zx, zy): ((f64, f64), (f64, f64)),
    ) -> Result<style::Chart<'a, DB>, FigureError> {
        let name = self.name();
        let tr = self.trace;
        let z = &tr.samples[self.zoom.clone()];
        let mid = z.get(z.len() / 2).map(|s| s.true_xy_m);
        let seg = mid.and_then(|p| nearest_segment(&tr.passes, p));
        let along_y = seg.is_some_and(|(a, b)| (b[1] - a[1]).abs() >= (b[0] - a[0]).abs());
        let line_at = |p: [f64; 2]| seg.map(|(a, b)| nearest_on_segment(a, b, p));
        let across = mid.and_then(line_at);
        let (dx, dy) = (
            style::decimals(zx.1 - zx.0),
            style::decimals((zy.1 - zy.0) * 6.0 / 8.0),
        );
        let x_fmt = move |v: &f64| match across.filter(|_| along_y) {
            Some(l) => format!("{:.1}", (v - l[0]) * 100.0),
            None => format!("{v:.dx$}"),
        };
        let y_fmt = move |v: &f64| match across.filter(|_| !along_y) {
            Some(l) => format!("{:.1}", (v - l[1]) * 100.0),
            None => format!("{v:.dy$}"),
        };
        let (x_desc, y_desc) = match (across, along_y) {
            (Some(_), true) => ("offset from the planned pass, x (cm)", "field y (m)"),
            (Some(_), false) => ("field x (m)", "offset from the planned pass, y (cm)"),
            (None, _) => ("field x (m)", "field y (m)"),
        };
        let mut zoom = ChartBuilder::on(right)
            .caption(self.zoom_caption(), style::text(style::CAPTION_PX))
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                style::axis(name, "zoom x", zx)?,
                style::axis(name, "zoom y", zy)?,
            )
            .map_err(fail(name))?;
        style::mesh(
            zoom.configure_mesh()
                .x_desc(x_desc)
                .y_desc(y_desc)
                .x_labels(6)
                .y_labels(8)
                .x_label_formatter(&x_fmt)
                .y_label_formatter(&y_fmt),
        )
        .draw()
        .map_err(fail(name))?;
        Ok(zoom)
    }

    /// The zoom of a run of several passes: the passes clipped to it, the truth, the
    /// estimates as a line with a × at each, and the fixes.
    fn draw_zoom<DB: DrawingBackend>(
        &self,
        right: &DrawingArea<DB, Shift>,
        window: &ZoomWindow,
    ) -> Result<(), FigureError> {
        let name = self.name();
        let tr = self.trace;
        let z = &tr.samples[self.zoom.clone()];
        let (zx, zy) = (window.x, window.y);
        let mut zoom = self.zoom_chart(right, (zx, zy))?;
        for pass in &tr.passes {
            if let Some((a, b)) = clip(pass[0], pass[1], zx, zy) {
                zoom.draw_series(DashedLineSeries::new(
                    [(a[0], a[1]), (b[0], b[1])],
                    8,
                    5,
                    BLACK.stroke_width(2),
                ))
                .map_err(fail(name))?;
            }
        }
        zoom.draw_series(LineSeries::new(
            z.iter().map(|s| (s.true_xy_m[0], s.true_xy_m[1])),
            style::TRUTH.stroke_width(2),
        ))
        .map_err(fail(name))?;
        let zest: Vec<(f64, f64)> = z
            .iter()
            .filter_map(|s| s.est_xy_m.map(|p| (p[0], p[1])))
            .collect();
        zoom.draw_series(LineSeries::new(
            zest.clone(),
            style::ESTIMATE.stroke_width(1),
        ))
        .map_err(fail(name))?;
        zoom.draw_series(
            zest.iter()
                .map(|&p| Cross::new(p, 4, style::ESTIMATE.stroke_width(2))),
        )
        .map_err(fail(name))?;
        zoom.draw_series(
            window
                .fixes
                .iter()
                .map(|p| Circle::new((p[0], p[1]), 5, style::GPS.filled())),
        )
        .map_err(fail(name))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{png, png_size, svg, svg_texts};
    use crate::trace::tests::synthetic_trace;

    /// Caught: a 10 Hz capture's fixes labelled "GPS fix (1 Hz)"; the zoom titled
    /// "t = 86409–86417 s" (a capture's seconds of the UTC day); the planned pass, drawn
    /// dashed, shown solid in the legend.
    #[test]
    fn the_legend_and_the_zoom_say_what_is_drawn() {
        let mut t = synthetic_trace();
        let f = TrackFigure::new(&t);
        assert_eq!(
            f.legend_labels(),
            RateLabels {
                estimate: "estimate (5 Hz)".into(),
                fix: "GPS fix (1 Hz)".into(),
            }
        );
        let zoom_from_start = f.zoom_caption();
        t.fix_rate_hz = Some(10.0);
        for s in &mut t.samples {
            s.t_s += 86_400.0;
        }
        let f = TrackFigure::new(&t);
        assert_eq!(f.legend_labels().fix, "GPS fix (10 Hz)");
        assert_eq!(f.zoom_caption(), zoom_from_start, "seconds from the start");
        assert!(
            zoom_from_start.starts_with("zoom: ") && zoom_from_start.contains("s from the start")
        );
        let texts = svg_texts(&svg(&f).unwrap());
        assert!(texts.iter().any(|l| l == "GPS fix (10 Hz)"), "{texts:?}");
        assert!(!texts.iter().any(|l| l.contains("864")), "{texts:?}");
        assert!(matches!(PLANNED_PASS_MARK, Mark::Dashed(_, _)));
    }

    #[test]
    fn png_of_its_size() {
        let t = synthetic_trace();
        let fig = TrackFigure::new(&t);
        assert_eq!(png_size(&png(&fig).unwrap()), Some(fig.size_px()));
    }

    #[test]
    fn every_fix_is_drawn_once_on_the_map_and_again_in_the_zoom() {
        let t = synthetic_trace();
        let fig = TrackFigure::new(&t);
        let zoom = fig.zoom();
        assert!(zoom.len() >= 35, "{zoom:?}");
        // The zoom lies in a row (the longest), not in the turn.
        assert!(t.samples[zoom.clone()].iter().all(|s| s.following_row));
        let (t0, t1) = (t.samples[zoom.start].t_s, t.samples[zoom.end - 1].t_s);
        let fixes = t.fixes();
        let in_zoom = fixes
            .iter()
            .filter(|(ft, _)| *ft >= t0 && *ft <= t1)
            .count();
        let doc = svg(&fig).unwrap();
        // Map dots (r = 2) and zoom dots (r = 5), one per fix.
        assert_eq!(doc.matches(r#"r="2""#).count(), fixes.len());
        assert_eq!(doc.matches(r#"r="5""#).count(), in_zoom);
        assert!(doc.contains("Track: synthetic"));
    }

    /// Caught: the zoom showed a grid line where the planned pass should be, and ticks
    /// like `4.980 … 5.020 m`.
    #[test]
    fn the_zoom_shows_the_pass_and_ticks_in_cm_from_it() {
        let t = synthetic_trace();
        let doc = svg(&TrackFigure::new(&t)).unwrap();
        // The pass in the zoom: a dashed black line of width 2 (the map's is width 1).
        assert!(doc.contains(r##"stroke="#000000" stroke-width="2""##));
        let texts = crate::render::svg_texts(&doc);
        assert!(
            texts
                .iter()
                .any(|l| l.starts_with("offset from the planned pass")),
            "{texts:?}"
        );
        let zero = texts.iter().any(|l| l == "0.0" || l == "-0.0");
        assert!(zero, "the pass itself is the 0 cm tick: {texts:?}");
        assert_eq!(
            clip([0.0, -5.0], [0.0, 5.0], (-1.0, 1.0), (-2.0, 2.0)),
            Some(([0.0, -2.0], [0.0, 2.0]))
        );
        assert_eq!(
            clip([5.0, -5.0], [5.0, 5.0], (-1.0, 1.0), (-2.0, 2.0)),
            None
        );
    }

    /// A run of one pass gets the row layout, whose panels hold a far-off estimate near
    /// the chart too; the row's offsets are positive to the right of travel.
    #[test]
    fn one_pass_gets_the_row_layout() {
        let mut t = synthetic_trace();
        t.samples.truncate(150);
        t.passes.truncate(1);
        assert_eq!(TrackFigure::new(&t).layout(), Layout::Row);
        assert_eq!(TrackFigure::new(&synthetic_trace()).layout(), Layout::Map);
        // Travel along +y: +x is to the right.
        assert_eq!(
            along_and_offset([0.0, 0.0], [0.0, 15.0], [0.04, 3.0]),
            (3.0, 0.04)
        );
        let texts = crate::render::svg_texts(&svg(&TrackFigure::new(&t)).unwrap());
        assert!(
            texts.iter().any(|l| l.starts_with("whole row")),
            "{texts:?}"
        );
        t.samples[100].est_xy_m = Some([1e9, -1e9]);
        t.samples[100].gps_xy_m = Some([-1e9, 1e9]);
        assert!(png(&TrackFigure::new(&t)).is_ok());
    }

    /// An estimate 1e9 m away lies outside the map's bounds (truth and passes): held near
    /// the chart instead of overflowing plotters' pixel arithmetic.
    #[test]
    fn an_estimate_far_off_the_track_is_held_near_the_map_not_a_panic() {
        let mut t = synthetic_trace();
        t.samples[300].est_xy_m = Some([1e9, -1e9]);
        t.samples[300].gps_xy_m = Some([-1e9, 1e9]);
        assert!(png(&TrackFigure::new(&t)).is_ok());
    }
}
