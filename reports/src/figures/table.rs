//! Table 1 as a figure: a metric against L_T, one panel per speed, the simulated mean with
//! its 95 % confidence band beside the paper's points.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use crate::table::{SimStat, Table, TableRow};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Which column of the table a figure shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// Offset RMS.
    Rms,
    /// Max−min offset.
    MaxMin,
}

impl Metric {
    /// The axis description.
    pub fn label(self) -> &'static str {
        match self {
            Metric::Rms => "offset RMS (cm)",
            Metric::MaxMin => "max-min offset (cm)",
        }
    }

    /// The file stem the commands use.
    pub fn stem(self) -> &'static str {
        match self {
            Metric::Rms => "table_rms",
            Metric::MaxMin => "table_max_min",
        }
    }

    /// The simulated XTE, simulated true offset and the paper's value of `row`.
    fn of(self, row: &TableRow) -> (SimStat, SimStat, Option<f64>) {
        match self {
            Metric::Rms => (row.sim.rms, row.sim.true_rms, row.paper_rms_m),
            Metric::MaxMin => (row.sim.max_min, row.sim.true_max_min, row.paper_max_min_m),
        }
    }
}

/// The figure of one metric of a table.
pub struct TableFigure<'a> {
    table: &'a Table,
    metric: Metric,
}

impl<'a> TableFigure<'a> {
    /// The figure of `metric` over `table`.
    pub fn new(table: &'a Table, metric: Metric) -> TableFigure<'a> {
        TableFigure { table, metric }
    }

    /// The top of the y axis, cm: every band and paper point fits under it.
    fn top_cm(&self) -> f64 {
        self.table
            .rows
            .iter()
            .map(|r| {
                let (xte, truth, paper) = self.metric.of(r);
                let top = |s: SimStat| s.mean_m.unwrap_or(0.0) + s.ci95_m.unwrap_or(0.0);
                top(xte).max(top(truth)).max(paper.unwrap_or(0.0)) * 100.0
            })
            .filter(|v| v.is_finite())
            .fold(1.0, f64::max)
            * 1.1
    }
}

/// The mean line and the band of mean ± CI95 of one simulated quantity, in cm.
fn band_and_line(rows: &[&TableRow], pick: impl Fn(&TableRow) -> SimStat) -> BandLine {
    let mut line = Vec::new();
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for r in rows {
        let s = pick(r);
        let Some(mean) = s.mean_m.filter(|m| m.is_finite()) else {
            continue;
        };
        // One seed has no interval: the band closes onto the mean there.
        let ci = s.ci95_m.unwrap_or(0.0);
        line.push((r.sim.lt_m, mean * 100.0));
        upper.push((r.sim.lt_m, (mean + ci) * 100.0));
        lower.push((r.sim.lt_m, (mean - ci).max(0.0) * 100.0));
    }
    lower.reverse();
    upper.extend(lower);
    BandLine { line, band: upper }
}

struct BandLine {
    line: Vec<(f64, f64)>,
    band: Vec<(f64, f64)>,
}

impl Figure for TableFigure<'_> {
    fn name(&self) -> &str {
        self.metric.stem()
    }

    fn size_px(&self) -> (u32, u32) {
        (1200, 460)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let body = style::frame(
            root,
            name,
            &format!(
                "Table 1: {} against target distance L_T (simulation: mean ± 95 % CI over seeds)",
                self.metric.label()
            ),
            &[
                ("paper (Zhang et al. 2013)", Mark::Line(style::PAPER, 2)),
                (
                    "simulated XTE (GPS, the paper's metric)",
                    Mark::Line(style::GPS, 2),
                ),
                ("95 % CI", Mark::Band(style::GPS)),
                ("simulated true offset", Mark::Line(style::TRUTH, 2)),
            ],
        )?;
        let top_cm = self.top_cm();
        let (lt_lo, lt_hi) = self
            .table
            .rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), r| {
                (lo.min(r.sim.lt_m), hi.max(r.sim.lt_m))
            });
        let (x0, x1) = style::padded(lt_lo, lt_hi, 0.08, 0.2);
        let panels = body.split_evenly((1, self.table.speeds.len().max(1)));
        for (panel, speed) in panels.iter().zip(&self.table.speeds) {
            let rows: Vec<&TableRow> = self
                .table
                .rows
                .iter()
                .filter(|r| (r.sim.speed_mps - speed.speed_mps).abs() < 1e-9)
                .collect();
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("v = {} m/s", speed.speed_mps),
                    style::text(style::CAPTION_PX),
                )
                .margin(10)
                .x_label_area_size(44)
                .y_label_area_size(56)
                .build_cartesian_2d(
                    style::axis(name, "L_T", (x0, x1))?,
                    style::axis(name, "metric", (0.0, top_cm))?,
                )
                .map_err(fail(name))?;
            style::mesh(
                chart
                    .configure_mesh()
                    .x_desc("L_T (m)")
                    .y_desc(self.metric.label())
                    .y_label_formatter(&|v| format!("{v:.0}")),
            )
            .draw()
            .map_err(fail(name))?;
            for (pick, color) in [(0usize, style::GPS), (1usize, style::TRUTH)] {
                let bl = band_and_line(&rows, |r| {
                    let (xte, truth, _) = self.metric.of(r);
                    if pick == 0 {
                        xte
                    } else {
                        truth
                    }
                });
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        bl.band,
                        color.mix(0.2).filled(),
                    )))
                    .map_err(fail(name))?;
                chart
                    .draw_series(LineSeries::new(bl.line.clone(), color.stroke_width(2)))
                    .map_err(fail(name))?;
                chart
                    .draw_series(bl.line.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(fail(name))?;
            }
            let paper: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| self.metric.of(r).2.map(|p| (r.sim.lt_m, p * 100.0)))
                .collect();
            chart
                .draw_series(LineSeries::new(paper.clone(), style::PAPER.stroke_width(2)))
                .map_err(fail(name))?;
            chart
                .draw_series(
                    paper
                        .iter()
                        .map(|&p| TriangleMarker::new(p, 6, style::PAPER.filled())),
                )
                .map_err(fail(name))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::table1;
    use crate::render::{png, png_size, svg};
    use crate::table::{build, SimCell};

    fn table() -> Table {
        let paper = table1();
        let stat = |m: f64| SimStat {
            n: 4,
            mean_m: Some(m),
            std_m: Some(0.01),
            ci95_m: Some(0.005),
            ..SimStat::default()
        };
        let cells: Vec<SimCell> = paper
            .iter()
            .map(|p| SimCell {
                speed_mps: p.speed_mps,
                lt_m: p.lt_m,
                kp: p.kp,
                ki: p.ki,
                kd: p.kd,
                // A value that can be found in the SVG: 100 × (lt + speed) / 1000 m.
                rms: stat((p.lt_m + p.speed_mps) / 10.0),
                max_min: stat(0.2),
                true_rms: stat(0.01),
                true_max_min: stat(0.05),
                off_track_share: None,
                off_track_m: 0.25,
                per_seed: Vec::new(),
            })
            .collect();
        build(&cells, &paper)
    }

    #[test]
    fn draws_a_png_of_its_size() {
        let t = table();
        for metric in [Metric::Rms, Metric::MaxMin] {
            let fig = TableFigure::new(&t, metric);
            let bytes = png(&fig).unwrap();
            assert_eq!(png_size(&bytes), Some(fig.size_px()));
        }
    }

    #[test]
    fn the_svg_holds_every_panel_and_one_point_per_cell() {
        let t = table();
        let doc = svg(&TableFigure::new(&t, Metric::Rms)).unwrap();
        assert!(doc.starts_with("<svg"));
        for speed in ["v = 0.3 m/s", "v = 0.7 m/s", "v = 1.2 m/s"] {
            assert!(doc.contains(speed), "{speed}");
        }
        assert!(doc.contains("offset RMS (cm)"));
        // Two simulated series with one dot per cell each (paper points are triangles).
        let dots = doc.matches("<circle").count();
        assert_eq!(dots, 2 * t.rows.len(), "{dots}");
    }
}
