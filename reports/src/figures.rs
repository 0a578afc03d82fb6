//! Figures as SVG: the simulated Table 1 beside the paper's, one panel per speed.
//!
//! SVG keeps text as text, so no font has to be found or embedded: the figures render the
//! same on a machine without fontconfig.

use crate::table::Table;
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
    fn label(self) -> &'static str {
        match self {
            Metric::Rms => "offset RMS (cm)",
            Metric::MaxMin => "max-min offset (cm)",
        }
    }
}

/// A figure that could not be drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("figure: {0}")]
pub struct FigureError(String);

fn err<E: std::fmt::Display>(e: E) -> FigureError {
    FigureError(e.to_string())
}

/// Simulated mean with its 95 % interval and the paper's value against L_T, one panel per
/// speed, as an SVG document.
pub fn table_svg(table: &Table, metric: Metric) -> Result<String, FigureError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1200, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let panels = root.split_evenly((1, table.speeds.len().max(1)));
        let value = |r: &crate::table::TableRow| match metric {
            Metric::Rms => (r.sim.rms, r.paper_rms_m),
            Metric::MaxMin => (r.sim.max_min, r.paper_max_min_m),
        };
        let top_cm = table
            .rows
            .iter()
            .map(|r| {
                let (s, p) = value(r);
                ((s.mean_m + s.ci95_m) * 100.0).max(p.unwrap_or(0.0) * 100.0)
            })
            .fold(1.0, f64::max)
            * 1.1;
        for (panel, speed) in panels.iter().zip(&table.speeds) {
            let rows: Vec<_> = table
                .rows
                .iter()
                .filter(|r| (r.sim.speed_mps - speed.speed_mps).abs() < 1e-9)
                .collect();
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("v = {} m/s", speed.speed_mps), ("sans-serif", 20))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(0.3f64..1.7f64, 0.0f64..top_cm)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("L_T (m)")
                .y_desc(metric.label())
                .draw()
                .map_err(err)?;
            let paper: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|r| value(r).1.map(|p| (r.sim.lt_m, p * 100.0)))
                .collect();
            chart
                .draw_series(LineSeries::new(paper.clone(), BLACK.stroke_width(2)))
                .map_err(err)?
                .label("paper")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                });
            chart
                .draw_series(paper.iter().map(|&p| Circle::new(p, 4, BLACK.filled())))
                .map_err(err)?;
            chart
                .draw_series(rows.iter().map(|r| {
                    let s = value(r).0;
                    ErrorBar::new_vertical(
                        r.sim.lt_m,
                        (s.mean_m - s.ci95_m) * 100.0,
                        s.mean_m * 100.0,
                        (s.mean_m + s.ci95_m) * 100.0,
                        RED.filled(),
                        8,
                    )
                }))
                .map_err(err)?
                .label("simulation, mean ± 95 % CI")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .border_style(BLACK)
                .background_style(WHITE.mix(0.8))
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::paper::table1;
    use crate::table::{build, SimCell, SimStat};

    #[test]
    fn draws_three_panels_with_both_series() {
        let paper = table1();
        let stat = |m: f64| SimStat {
            n: 4,
            mean_m: m,
            std_m: 0.01,
            ci95_m: 0.005,
        };
        let cells: Vec<SimCell> = paper
            .iter()
            .map(|p| SimCell {
                speed_mps: p.speed_mps,
                lt_m: p.lt_m,
                kp: p.kp,
                ki: p.ki,
                kd: p.kd,
                rms: stat(0.04),
                max_min: stat(0.2),
                true_rms: stat(0.01),
                true_max_min: stat(0.05),
            })
            .collect();
        let t = build(&cells, &paper);
        for metric in [Metric::Rms, Metric::MaxMin] {
            let svg = table_svg(&t, metric).unwrap();
            assert!(svg.starts_with("<svg"));
            for speed in ["v = 0.3 m/s", "v = 0.7 m/s", "v = 1.2 m/s"] {
                assert!(svg.contains(speed), "{speed}");
            }
            assert!(svg.contains("paper") && svg.contains("simulation"));
            assert!(svg.contains(metric.label()));
        }
    }
}
