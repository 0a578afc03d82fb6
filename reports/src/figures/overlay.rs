//! Offsets along one line from several sources, overlaid: a replayed receiver capture
//! beside a simulated run of the same line (`paddysim replay LOG --compare DIR`).

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One source's offsets: `(distance along the line, offset)`, both in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct OverlaySeries {
    /// Its name in the legend.
    pub label: String,
    /// The points, in order along the line.
    pub points_m: Vec<[f64; 2]>,
}

/// The whole figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Overlay {
    /// Title.
    pub title: String,
    /// The series, in legend order (at most four colours; more repeat them).
    pub series: Vec<OverlaySeries>,
}

/// The figure of an [`Overlay`].
pub struct OverlayFigure<'a> {
    data: &'a Overlay,
}

impl<'a> OverlayFigure<'a> {
    /// The figure of `data`.
    pub fn new(data: &'a Overlay) -> OverlayFigure<'a> {
        OverlayFigure { data }
    }
}

const COLOURS: [RGBColor; 4] = [style::GPS, style::TRUTH, style::SECOND, style::COMMAND];

impl Figure for OverlayFigure<'_> {
    fn name(&self) -> &str {
        "compare"
    }

    fn size_px(&self) -> (u32, u32) {
        (1300, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let entries: Vec<(&str, Mark)> = self
            .data
            .series
            .iter()
            .zip(COLOURS.iter().cycle())
            .map(|(s, &c)| (s.label.as_str(), Mark::Line(c, 2)))
            .collect();
        let body = style::frame(root, name, &self.data.title, &entries)?;
        let points = || {
            self.data
                .series
                .iter()
                .flat_map(|s| s.points_m.iter())
                .filter(|p| p[0].is_finite() && p[1].is_finite())
        };
        let (x0, x1) = points().fold((0.0_f64, 1.0_f64), |(a, b), p| (a.min(p[0]), b.max(p[0])));
        let (mut c, xs, ys) = style::offset_chart(
            &body,
            name,
            (x0, x1),
            points(),
            (
                "distance along the line (m)",
                "cross-track error (cm), + right",
            ),
        )?;
        for (s, &colour) in self.data.series.iter().zip(COLOURS.iter().cycle()) {
            c.draw_series(LineSeries::new(
                s.points_m
                    .iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                    .map(|p| style::near(&xs, &ys, (p[0], p[1] * 100.0))),
                colour.stroke_width(2),
            ))
            .map_err(fail(name))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_two_series_and_refuses_values_off_any_scale() {
        let mut data = Overlay {
            title: "replay against a run".into(),
            series: vec![
                OverlaySeries {
                    label: "capture".into(),
                    points_m: vec![[0.0, 0.02], [10.0, -0.03]],
                },
                OverlaySeries {
                    label: "simulated".into(),
                    points_m: vec![[0.0, 0.0], [10.0, 0.01], [f64::NAN, 1.0]],
                },
            ],
        };
        let png = crate::render::png(&OverlayFigure::new(&data)).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        data.series[0].points_m.push([1e300, 0.0]);
        assert!(crate::render::png(&OverlayFigure::new(&data)).is_err());
    }
}
