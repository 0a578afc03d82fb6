//! Table 1 as a figure: a metric against L_T, one panel per speed, the simulated median
//! with its single-trial 90 % prediction interval and each seed's run, beside the paper's
//! single trials as points (a prediction interval, since each of the paper's cells is one
//! trial: the question is whether such a trial could come from the simulation).

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use crate::table::{SeedMetrics, SeedStat, Table, TableRow};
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
    fn of(self, row: &TableRow) -> (SeedStat, SeedStat, Option<f64>) {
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

    /// The top of the y axis, cm: every band, seed and paper point fits under it.
    fn top_cm(&self) -> f64 {
        self.table
            .rows
            .iter()
            .map(|r| {
                let (xte, truth, paper) = self.metric.of(r);
                let top = |s: SeedStat| s.p95_m.or(s.median_m).or(s.mean_m).unwrap_or(0.0);
                let seeds = r
                    .sim
                    .per_seed
                    .iter()
                    .filter_map(|p| self.metric.seed(p))
                    .fold(0.0, f64::max);
                top(xte)
                    .max(top(truth))
                    .max(paper.unwrap_or(0.0))
                    .max(seeds)
                    * 100.0
            })
            .filter(|v| v.is_finite())
            .fold(1.0, f64::max)
            * 1.1
    }
}

impl Metric {
    /// One seed's XTE value of this metric.
    fn seed(self, s: &SeedMetrics) -> Option<f64> {
        match self {
            Metric::Rms => s.rms_m,
            Metric::MaxMin => s.max_min_m,
        }
    }
}

/// The median line and the band of the single-trial 90 % prediction interval (the 5th to
/// 95th percentile over seeds) of one simulated quantity, in cm. Quantiles of values that
/// are never negative are never negative, so the band stays above zero where mean ± t·s/√n
/// did not (a bimodal cell at 1.2 m/s). A cell of one seed has no interval: the band
/// closes onto its value there.
fn band_and_line(rows: &[&TableRow], pick: impl Fn(&TableRow) -> SeedStat) -> BandLine {
    let mut line = Vec::new();
    let mut upper = Vec::new();
    let mut lower = Vec::new();
    for r in rows {
        let s = pick(r);
        let Some(mid) = s.median_m.or(s.mean_m).filter(|m| m.is_finite()) else {
            continue;
        };
        line.push((r.sim.lt_m, mid * 100.0));
        upper.push((r.sim.lt_m, s.p95_m.unwrap_or(mid) * 100.0));
        lower.push((r.sim.lt_m, s.p05_m.unwrap_or(mid) * 100.0));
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
                "Table 1: {} against the target distance (simulation: median and single-trial 90 % prediction interval over seeds)",
                self.metric.label()
            ),
            &[
                ("paper, single trials", Mark::Triangle(style::PAPER)),
                ("XTE median (GPS, the paper's metric)", Mark::Line(style::GPS, 3)),
                ("XTE 90 % PI", Mark::Band(style::GPS)),
                ("one seed", Mark::Ring(style::GPS)),
                ("true offset median", Mark::Line(style::TRUTH, 3)),
                ("true 90 % PI", Mark::Band(style::TRUTH)),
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
                .x_label_area_size(50)
                .y_label_area_size(56)
                .build_cartesian_2d(
                    style::axis(name, "L_T", (x0, x1))?,
                    style::axis(name, "metric", (0.0, top_cm))?,
                )
                .map_err(fail(name))?;
            style::mesh(
                chart
                    .configure_mesh()
                    .y_desc(self.metric.label())
                    .y_label_formatter(&|v| format!("{v:.0}")),
            )
            .draw()
            .map_err(fail(name))?;
            let (px, _) = panel.get_base_pixel();
            let (ax, _) = chart.plotting_area().get_base_pixel();
            let (aw, _) = chart.plotting_area().dim_in_pixel();
            let (_, ph) = panel.dim_in_pixel();
            style::subscripted(
                panel,
                name,
                (ax - px + aw as i32 / 2, ph as i32 - 14),
                ("L", "T", " (m)"),
            )?;
            let area = chart.plotting_area().strip_coord_spec();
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
                style::thick_polyline(&area, name, &style::to_area_px(&chart, &bl.line), 3, color)?;
            }
            // Each seed's XTE, spread a little along L_T so that equal values stay visible.
            let seeds: Vec<(f64, f64)> = rows
                .iter()
                .flat_map(|r| {
                    let n = r.sim.per_seed.len().max(1) as f64;
                    r.sim.per_seed.iter().enumerate().filter_map(move |(k, s)| {
                        let dx = 0.025 * ((k as f64 + 0.5) / n - 0.5);
                        Some((r.sim.lt_m + dx, self.metric.seed(s)? * 100.0))
                    })
                })
                .filter(|p| p.1.is_finite())
                .collect();
            chart
                .draw_series(
                    seeds
                        .iter()
                        .map(|&p| Circle::new(p, 2, style::GPS.mix(0.6).stroke_width(1))),
                )
                .map_err(fail(name))?;
            let paper: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| self.metric.of(r).2.map(|p| (r.sim.lt_m, p * 100.0)))
                .collect();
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
        let stat = |m: f64| SeedStat {
            n: 4,
            mean_m: Some(m),
            std_m: Some(0.01),
            ci95_m: Some(0.005),
            median_m: Some(m),
            p05_m: Some(m * 0.5),
            p95_m: Some(m * 1.5),
            ..SeedStat::default()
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
                per_seed: (1..=3)
                    .map(|seed| SeedMetrics {
                        seed,
                        rms_m: Some(0.01 * seed as f64),
                        max_min_m: Some(0.2),
                        true_rms_m: None,
                        true_max_min_m: None,
                    })
                    .collect(),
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
        // The table's SVG names no font: its text is outlines.
        assert!(!doc.contains("<text") && !doc.contains("font-family"));
        for speed in ["v = 0.3 m/s", "v = 0.7 m/s", "v = 1.2 m/s"] {
            assert!(doc.contains(speed), "{speed}");
        }
        assert!(doc.contains("offset RMS (cm)"));
        // One ring per seed's run (three seeds in every cell), none per anything else.
        let rings = doc
            .matches(r##"r="2" opacity="0.6" fill="none" stroke="#D62728""##)
            .count();
        assert_eq!(rings, 3 * t.rows.len(), "{rings}");
        // The paper's single trials are points: no line of the paper's colour joins them.
        assert!(!doc.contains(r##"stroke="#000000" stroke-width="2""##));
        assert!(doc.contains("90 % PI") && doc.contains("paper, single trials"));
    }

    /// Caught: the band was mean ± t·CI, below zero for a bimodal cell at 1.2 m/s; the
    /// prediction interval's band is quantiles of the seeds' values, never below zero.
    #[test]
    fn the_band_of_a_bimodal_cell_stays_above_zero() {
        let mut t = table();
        for r in &mut t.rows {
            r.sim.rms = SeedStat {
                n: 16,
                mean_m: Some(0.0868),
                ci95_m: Some(0.0897),
                median_m: Some(0.05),
                p05_m: Some(0.04),
                p95_m: Some(0.30),
                ..SeedStat::default()
            };
        }
        let rows: Vec<&TableRow> = t.rows.iter().collect();
        let bl = band_and_line(&rows, |r| r.sim.rms);
        assert!(bl.band.iter().all(|p| p.1 >= 4.0 - 1e-9), "{:?}", bl.band);
        assert!(bl.line.iter().all(|p| (p.1 - 5.0).abs() < 1e-9));
    }
}
