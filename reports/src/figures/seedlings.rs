//! One pass's seedlings as the paper's Fig. 6(b)–(c) shows them: each row's hills along
//! the pass against their offset from the tensed rope through the stretch's first and
//! last hill.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;

/// One pass's rows: per row its hills as `(distance along the pass, offset from the rope)`,
/// both in metres, row 0 (the unit's leftmost) first.
#[derive(Debug, Clone, PartialEq)]
pub struct SeedlingPass {
    /// Title.
    pub title: String,
    /// The rows.
    pub rows: Vec<Vec<[f64; 2]>>,
}

/// The figure of a [`SeedlingPass`].
pub struct SeedlingFigure<'a> {
    data: &'a SeedlingPass,
}

impl<'a> SeedlingFigure<'a> {
    /// The figure of `data`.
    pub fn new(data: &'a SeedlingPass) -> SeedlingFigure<'a> {
        SeedlingFigure { data }
    }
}

/// A colour per row (six rows; more repeat them).
const COLOURS: [RGBColor; 6] = [
    style::TRUTH,
    style::ESTIMATE,
    style::SECOND,
    style::GPS,
    style::COMMAND,
    style::REACHED,
];

/// The row labels of the legend.
const LABELS: [&str; 6] = [
    "row 0 (left)",
    "row 1",
    "row 2",
    "row 3",
    "row 4",
    "row 5 (right)",
];

impl Figure for SeedlingFigure<'_> {
    fn name(&self) -> &str {
        "seedlings"
    }

    fn size_px(&self) -> (u32, u32) {
        (1300, 560)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let entries: Vec<(&str, Mark)> = LABELS
            .iter()
            .zip(COLOURS)
            .take(self.data.rows.len())
            .map(|(&l, c)| (l, Mark::Dot(c)))
            .collect();
        let body = style::frame(root, name, &self.data.title, &entries)?;
        let points = || {
            self.data
                .rows
                .iter()
                .flatten()
                .filter(|p| p[0].is_finite() && p[1].is_finite())
        };
        let (x0, x1) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[0]), b.max(p[0]))
        });
        let (x0, x1) = if x0.is_finite() {
            (x0, x1.max(x0 + 1.0))
        } else {
            (0.0, 1.0)
        };
        let (mut c, xs, ys) = style::offset_chart(
            &body,
            name,
            (x0, x1),
            points(),
            (
                "distance along the pass (m)",
                "seedling offset from the rope (cm), + right of travel",
            ),
        )?;
        for (row, &colour) in self.data.rows.iter().zip(COLOURS.iter().cycle()) {
            c.draw_series(
                row.iter()
                    .filter(|p| p[0].is_finite() && p[1].is_finite())
                    .map(|p| {
                        Circle::new(
                            style::near(&xs, &ys, (p[0], p[1] * 100.0)),
                            2,
                            colour.filled(),
                        )
                    }),
            )
            .map_err(fail(name))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_a_pass_of_rows_and_refuses_values_off_any_scale() {
        let mut data = SeedlingPass {
            title: "pass 0".into(),
            rows: (0..6)
                .map(|r| {
                    (0..20)
                        .map(|i| [0.16 * f64::from(i), 0.01 * f64::from(r - 3)])
                        .collect()
                })
                .collect(),
        };
        let png = crate::render::png(&SeedlingFigure::new(&data)).unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        data.rows[0].push([1e300, 0.0]);
        assert!(crate::render::png(&SeedlingFigure::new(&data)).is_err());
    }
}
