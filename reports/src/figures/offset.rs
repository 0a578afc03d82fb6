//! Offset along the run: the true and the estimated offset against distance driven, with
//! the band beyond which the stationary steering angle takes over, and beneath it the
//! front-wheel angle commanded and reached. Turns are shaded and left out of the offsets.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use crate::trace::{RunTrace, Truth};
use plotters::coord::Shift;
use plotters::prelude::*;

/// The offset figure of a run.
pub struct OffsetFigure<'a> {
    trace: &'a RunTrace,
}

impl<'a> OffsetFigure<'a> {
    /// The figure of `trace`.
    pub fn new(trace: &'a RunTrace) -> OffsetFigure<'a> {
        OffsetFigure { trace }
    }

    /// The y range of the offset panel, cm: every row-following offset and the band.
    pub fn offset_range_cm(&self) -> (f64, f64) {
        let tr = self.trace;
        let peak = tr
            .row_stretches()
            .into_iter()
            .flat_map(|r| tr.samples[r].iter())
            .flat_map(|s| [Some(s.true_offset_m), s.est_offset_m])
            .flatten()
            .map(f64::abs)
            .filter(|v| v.is_finite())
            .fold(tr.stationary_band_m * 1.6, f64::max)
            * 100.0;
        (-peak * 1.1, peak * 1.1)
    }
}

/// The distance spans where the controller is not following a row, wide enough to be seen
/// (a row's last tick, when the run stops, is a span of no width: shading nothing, it
/// must not put "turn or acquisition" in the legend).
fn other_spans(tr: &RunTrace) -> Vec<(f64, f64)> {
    let d_max = tr.samples.last().map_or(1.0, |s| s.distance_m.max(1.0));
    let mut spans = all_other_spans(tr);
    spans.retain(|(a, b)| b - a >= d_max / MIN_SPAN_FRACTION);
    spans
}

/// A span narrower than the run's distance over this is under 2 px of the figure.
const MIN_SPAN_FRACTION: f64 = 600.0;

/// The distance spans where the controller is not following a row.
fn all_other_spans(tr: &RunTrace) -> Vec<(f64, f64)> {
    let d = |i: usize| tr.samples[i].distance_m;
    let mut spans = Vec::new();
    let mut at = 0;
    for r in tr.row_stretches() {
        if r.start > at {
            spans.push((d(at), d(r.start)));
        }
        at = r.end;
    }
    if at < tr.samples.len() {
        spans.push((d(at), d(tr.samples.len() - 1)));
    }
    spans
}

/// The legend: the band of stationary steering, and the shading of what is not row
/// following only where there is some.
fn legend_entries(truth: Truth, band_label: &str, other: bool) -> Vec<(&str, Mark)> {
    let mut entries = vec![
        (truth.offset_label(), Mark::Line(style::TRUTH, 2)),
        ("controller's offset", Mark::Line(style::ESTIMATE, 1)),
        (band_label, Mark::Band(style::SECOND)),
    ];
    if other {
        entries.push(("turn or acquisition", Mark::Band(style::PLAN)));
    }
    entries.push(("steering commanded", Mark::Line(style::COMMAND, 2)));
    entries.push(("steering reached", Mark::Line(style::REACHED, 1)));
    entries
}

impl Figure for OffsetFigure<'_> {
    fn name(&self) -> &str {
        "offset"
    }

    fn size_px(&self) -> (u32, u32) {
        (1300, 760)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let tr = self.trace;
        let band_label = format!(
            "within ±{:.0} cm the PID steers, beyond it a fixed angle",
            tr.stationary_band_m * 100.0
        );
        let spans = other_spans(tr);
        let entries = legend_entries(tr.truth, &band_label, !spans.is_empty());
        let body = style::frame(
            root,
            name,
            &format!("Offset and steering: {}", tr.title),
            &entries,
        )?;
        let (top, bottom) = body.split_vertically(body.dim_in_pixel().1 * 3 / 5);
        let d_max = tr.samples.last().map_or(1.0, |s| s.distance_m.max(1.0));
        let (y0, y1) = self.offset_range_cm();
        let mut c = ChartBuilder::on(&top)
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(64)
            .build_cartesian_2d(
                style::axis(name, "distance", (0.0, d_max))?,
                style::axis(name, "offset", (y0, y1))?,
            )
            .map_err(fail(name))?;
        style::mesh(
            c.configure_mesh()
                .y_desc("offset (cm), + right of the line")
                .y_label_formatter(&|v| format!("{v:.0}"))
                .x_label_formatter(&|v| format!("{v:.0}")),
        )
        .draw()
        .map_err(fail(name))?;
        let band_cm = tr.stationary_band_m * 100.0;
        c.draw_series(std::iter::once(Rectangle::new(
            [(0.0, -band_cm), (d_max, band_cm)],
            style::SECOND.mix(0.15).filled(),
        )))
        .map_err(fail(name))?;
        c.draw_series(
            spans
                .iter()
                .map(|&(a, b)| Rectangle::new([(a, y0), (b, y1)], style::PLAN.mix(0.2).filled())),
        )
        .map_err(fail(name))?;
        for r in tr.row_stretches() {
            let rows = &tr.samples[r];
            c.draw_series(LineSeries::new(
                rows.iter().map(|s| (s.distance_m, s.true_offset_m * 100.0)),
                style::TRUTH.stroke_width(2),
            ))
            .map_err(fail(name))?;
            c.draw_series(LineSeries::new(
                rows.iter()
                    .filter_map(|s| s.est_offset_m.map(|o| (s.distance_m, o * 100.0))),
                style::ESTIMATE.stroke_width(1),
            ))
            .map_err(fail(name))?;
        }

        let steer_peak = tr
            .samples
            .iter()
            .flat_map(|s| [s.steer_cmd_rad, s.steer_true_rad])
            .filter(|v| v.is_finite())
            .fold(2f64.to_radians(), |m, v| m.max(v.abs()))
            .to_degrees()
            * 1.1;
        let mut s = ChartBuilder::on(&bottom)
            .margin(12)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(
                0.0..d_max,
                style::axis(name, "front wheel", (-steer_peak, steer_peak))?,
            )
            .map_err(fail(name))?;
        // Decimals enough for the ticks' step (0.5° steps were rounded to whole degrees).
        // (plotters puts up to 10 labels on the axis: decimals for a step of span / 12.)
        let steer_decimals = style::decimals(steer_peak);
        style::mesh(
            s.configure_mesh()
                .x_desc("distance driven (m)")
                .y_desc("front wheel (°), + right")
                .y_label_formatter(&|v| format!("{v:.steer_decimals$}"))
                .x_label_formatter(&|v| format!("{v:.0}")),
        )
        .draw()
        .map_err(fail(name))?;
        s.draw_series(spans.iter().map(|&(a, b)| {
            Rectangle::new(
                [(a, -steer_peak), (b, steer_peak)],
                style::PLAN.mix(0.2).filled(),
            )
        }))
        .map_err(fail(name))?;
        s.draw_series(LineSeries::new(
            tr.samples
                .iter()
                .map(|p| (p.distance_m, p.steer_cmd_rad.to_degrees())),
            style::COMMAND.stroke_width(2),
        ))
        .map_err(fail(name))?;
        s.draw_series(LineSeries::new(
            tr.samples
                .iter()
                .map(|p| (p.distance_m, p.steer_true_rad.to_degrees())),
            style::REACHED.stroke_width(1),
        ))
        .map_err(fail(name))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{png, png_size, svg, svg_texts};
    use crate::trace::tests::synthetic_trace;

    #[test]
    fn a_capture_s_fixes_are_not_called_the_truth() {
        let mut t = synthetic_trace();
        let texts = svg_texts(&svg(&OffsetFigure::new(&t)).unwrap());
        assert!(texts.iter().any(|l| l == "true offset"), "{texts:?}");
        t.truth = Truth::Fixes;
        let texts = svg_texts(&svg(&OffsetFigure::new(&t)).unwrap());
        assert!(texts.iter().any(|l| l == "XTE of the fixes"), "{texts:?}");
        assert!(!texts.iter().any(|l| l.contains("true")), "{texts:?}");
        let texts = svg_texts(&svg(&crate::figures::track::TrackFigure::new(&t)).unwrap());
        assert!(
            texts.iter().any(|l| l.starts_with("receiver fixes")),
            "{texts:?}"
        );
        assert!(!texts.iter().any(|l| l == "ground truth"), "{texts:?}");
    }

    #[test]
    fn png_of_its_size() {
        let t = synthetic_trace();
        let fig = OffsetFigure::new(&t);
        assert_eq!(png_size(&png(&fig).unwrap()), Some(fig.size_px()));
    }

    #[test]
    fn the_range_holds_the_row_offsets_but_not_the_turn() {
        let t = synthetic_trace();
        let (lo, hi) = OffsetFigure::new(&t).offset_range_cm();
        // Row offsets peak at 4.5 cm (estimate 4 + 0.5); the turn's 1 m is left out; the
        // ±5 cm band is always in view (×1.6 headroom).
        assert!((8.0..9.0).contains(&hi), "{hi}");
        assert!((lo + hi).abs() < 1e-12);
        assert_eq!(other_spans(&t).len(), 1);
    }

    /// Caught: "turn or acquisition" in the legend of a row that has neither; steering
    /// ticks of 0.5° printed as whole degrees (`1, 0, 0, -0`).
    #[test]
    fn the_legend_lists_what_is_drawn_and_ticks_are_distinct() {
        let t = synthetic_trace();
        let mut row = t.clone();
        row.samples.retain(|s| s.following_row);
        // Steering within ±2.2°: ticks 0.5° apart.
        for (i, s) in row.samples.iter_mut().enumerate() {
            s.steer_cmd_rad = (2.0f64 * (i as f64 * 0.1).sin()).to_radians();
            s.steer_true_rad = s.steer_cmd_rad;
        }
        assert!(other_spans(&row).is_empty());
        let labels = |other| -> Vec<String> {
            legend_entries(Truth::Simulated, "band", other)
                .iter()
                .map(|(l, _)| l.to_string())
                .collect()
        };
        assert!(!labels(false).iter().any(|l| l.contains("turn")));
        assert!(labels(true).iter().any(|l| l.contains("turn")));
        let doc = crate::render::svg(&OffsetFigure::new(&row)).unwrap();
        let texts = crate::render::svg_texts(&doc);
        assert!(
            !texts.iter().any(|l| l.contains("turn or acquisition")),
            "{texts:?}"
        );
        assert!(texts.iter().any(|l| l.contains("right of the line")));
        let ticks: Vec<&String> = texts
            .iter()
            .filter(|l| l.parse::<f64>().is_ok() && l.contains('.'))
            .collect();
        let distinct: std::collections::BTreeSet<&&String> = ticks.iter().collect();
        assert!(
            !ticks.is_empty() && distinct.len() == ticks.len(),
            "{ticks:?}"
        );
    }

    /// Caught: `paddysim run paper-row-0.7`'s offset.png listed "turn or acquisition":
    /// the run's last tick, the row finished, is a span of no width that shades nothing.
    #[test]
    fn a_row_that_ends_has_no_turn_in_its_legend() {
        let mut row = synthetic_trace();
        row.samples.retain(|s| s.following_row);
        row.samples.truncate(100);
        let last = row.samples.len() - 1;
        row.samples[last].following_row = false;
        assert_eq!(
            all_other_spans(&row).len(),
            1,
            "the finished tick is a span"
        );
        assert!(other_spans(&row).is_empty());
        let texts =
            crate::render::svg_texts(&crate::render::svg(&OffsetFigure::new(&row)).unwrap());
        assert!(
            !texts.iter().any(|l| l.contains("turn or acquisition")),
            "{texts:?}"
        );
    }

    /// One offset of 1e306 m: the axis arithmetic overflowed and plotters looped for
    /// ever (`paddysim report` hung). Refused with the axis named, at once.
    #[test]
    fn an_offset_of_1e306_is_refused_not_drawn_for_ever() {
        let mut t = synthetic_trace();
        t.samples[20].true_offset_m = 1e306;
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(png(&OffsetFigure::new(&t)).map(|_| ()));
        });
        let drawn = rx
            .recv_timeout(std::time::Duration::from_secs(20))
            .expect("the figure returns");
        let e = drawn.unwrap_err();
        assert!(e.reason.contains("offset axis"), "{e}");
    }
}
