//! Configurations side by side: for each group (a speed), one point per configuration
//! with its 95 % confidence interval, one panel per metric. Used for the tuned gain
//! schedule against the paper's gains on held-out seeds.

use super::style::{self, fail, Mark};
use crate::render::{Figure, FigureError};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A mean and the half-width of its 95 % interval.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanCi {
    /// Mean.
    pub mean: f64,
    /// Half-width of the 95 % interval.
    pub ci95: f64,
    /// A count printed above the point, e.g. runs off the track (`off 2/16`).
    pub note: Option<String>,
}

/// One configuration: its values per group.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Its name in the legend.
    pub label: String,
    /// One value per group (`None`: not run).
    pub values: Vec<Option<MeanCi>>,
}

/// One metric.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The y axis, with its unit.
    pub y_label: String,
    /// The configurations, in legend order.
    pub series: Vec<Series>,
    /// An accepted range per group, `(low, high)`, drawn as a shaded bar behind the
    /// points (a validation's band); empty, or `None` in a group, where there is none.
    pub band: Vec<Option<(f64, f64)>>,
}

/// The whole figure.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Title.
    pub title: String,
    /// The x axis's description.
    pub x_label: String,
    /// The groups, left to right.
    pub groups: Vec<String>,
    /// The panels, left to right, all of one unit: they share one y range.
    pub panels: Vec<Panel>,
}

/// The figure of a [`Comparison`].
pub struct CompareFigure<'a> {
    data: &'a Comparison,
}

impl<'a> CompareFigure<'a> {
    /// The figure of `data`.
    pub fn new(data: &'a Comparison) -> CompareFigure<'a> {
        CompareFigure { data }
    }
}

const COLOURS: [RGBColor; 4] = [style::PAPER, style::GPS, style::TRUTH, style::SECOND];

/// The colour of a panel's accepted band.
const BAND: RGBColor = style::SECOND;

/// The legend's name of the band.
pub const BAND_LABEL: &str = "accepted band";

impl Figure for CompareFigure<'_> {
    fn name(&self) -> &str {
        "compare"
    }

    fn size_px(&self) -> (u32, u32) {
        (520 * self.data.panels.len().max(1) as u32, 480)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), FigureError> {
        let name = self.name();
        let d = self.data;
        let labels: Vec<String> = d
            .panels
            .first()
            .map(|p| p.series.iter().map(|s| s.label.clone()).collect())
            .unwrap_or_default();
        let mut entries: Vec<(&str, Mark)> = labels
            .iter()
            .enumerate()
            .map(|(i, l)| (l.as_str(), Mark::Line(COLOURS[i % COLOURS.len()], 2)))
            .collect();
        if d.panels.iter().any(|p| p.band.iter().any(Option::is_some)) {
            entries.push((BAND_LABEL, Mark::Band(BAND)));
        }
        let body = style::frame(root, name, &d.title, &entries)?;
        let n_groups = d.groups.len().max(1);
        let panels = body.split_evenly((1, d.panels.len().max(1)));
        // One y range for every panel: they show quantities of one unit side by side, and
        // different ranges made the smaller one look as large.
        let top = d
            .panels
            .iter()
            .flat_map(|p| p.series.iter().flat_map(|s| s.values.iter().flatten()))
            .map(|v| v.mean + v.ci95)
            .chain(
                d.panels
                    .iter()
                    .flat_map(|p| p.band.iter().flatten().map(|b| b.1)),
            )
            .filter(|v| v.is_finite())
            .fold(0.1, f64::max)
            * 1.2;
        for (area, panel) in panels.iter().zip(&d.panels) {
            let groups = d.groups.clone();
            let fmt = move |v: &f64| {
                let i = v.round();
                if (v - i).abs() < 1e-6 && i >= 0.0 {
                    groups.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            let mut c = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(44)
                .y_label_area_size(56)
                .build_cartesian_2d(
                    -0.5..(n_groups as f64 - 0.5),
                    style::axis(name, "y", (0.0, top))?,
                )
                .map_err(fail(name))?;
            style::mesh(
                c.configure_mesh()
                    .x_desc(d.x_label.as_str())
                    .y_desc(panel.y_label.as_str())
                    .x_labels(n_groups)
                    .x_label_formatter(&fmt)
                    .y_label_formatter(&|v| format!("{v:.1}"))
                    .disable_x_mesh(),
            )
            .draw()
            .map_err(fail(name))?;
            c.draw_series(panel.band.iter().enumerate().filter_map(|(g, b)| {
                let (lo, hi) = (*b)?;
                let g = g as f64;
                Some(Rectangle::new(
                    [(g - 0.4, lo), (g + 0.4, hi)],
                    BAND.mix(0.25).filled(),
                ))
            }))
            .map_err(fail(name))?;
            let k = panel.series.len().max(1) as f64;
            for (si, s) in panel.series.iter().enumerate() {
                let colour = COLOURS[si % COLOURS.len()];
                let shift = (si as f64 - (k - 1.0) / 2.0) * 0.18;
                c.draw_series(s.values.iter().enumerate().filter_map(|(g, v)| {
                    v.as_ref().map(|v| {
                        ErrorBar::new_vertical(
                            g as f64 + shift,
                            (v.mean - v.ci95).max(0.0),
                            v.mean,
                            v.mean + v.ci95,
                            colour.stroke_width(2),
                            10,
                        )
                    })
                }))
                .map_err(fail(name))?;
                c.draw_series(s.values.iter().enumerate().filter_map(|(g, v)| {
                    let v = v.as_ref()?;
                    Some(Text::new(
                        v.note.clone()?,
                        (g as f64 + shift, v.mean + v.ci95 + top * 0.03),
                        style::text(style::TICK_PX - 2)
                            .color(&colour)
                            .pos(Pos::new(HPos::Center, VPos::Bottom)),
                    ))
                }))
                .map_err(fail(name))?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::{png, png_size, svg};

    #[test]
    fn one_point_per_group_and_series() {
        let v = |m: f64| {
            Some(MeanCi {
                mean: m,
                ci95: 0.2,
                note: Some(format!("off {}/16", (m * 10.0) as u32 % 7)),
            })
        };
        let data = Comparison {
            title: "tuned against the paper".into(),
            x_label: "speed (m/s)".into(),
            groups: vec!["0.3".into(), "0.7".into(), "1.2".into()],
            panels: vec![
                Panel {
                    y_label: "XTE RMS (cm)".into(),
                    series: vec![
                        Series {
                            label: "paper".into(),
                            values: vec![v(4.5), v(4.6), v(9.0)],
                        },
                        Series {
                            label: "tuned".into(),
                            values: vec![v(4.0), v(4.1), None],
                        },
                    ],
                    band: Vec::new(),
                },
                Panel {
                    y_label: "true RMS (cm)".into(),
                    series: vec![
                        Series {
                            label: "paper".into(),
                            values: vec![v(1.4), v(1.5), v(7.0)],
                        },
                        Series {
                            label: "tuned".into(),
                            values: vec![v(1.0), v(1.1), v(2.0)],
                        },
                    ],
                    band: Vec::new(),
                },
            ],
        };
        let fig = CompareFigure::new(&data);
        assert_eq!(png_size(&png(&fig).unwrap()), Some((1040, 480)));
        let doc = svg(&fig).unwrap();
        // The verification's SVG names no font: its text is outlines.
        assert!(!doc.contains("<text") && !doc.contains("font-family"));
        // 11 values drawn, each an error bar with its mean as a dot of radius 5.
        assert_eq!(doc.matches(r#"r="5""#).count(), 11);
        // Each with its count: `off 3/16` for the paper's 4.5 cm.
        assert_eq!(doc.matches("off ").count(), 11);
        assert!(doc.contains("off 3/16"));
        // Both panels share one y range (to 11 cm): the true-RMS panel, whose values end
        // at 7.2 cm, has the 10 cm tick too.
        let texts = crate::render::svg_texts(&doc);
        assert_eq!(
            texts.iter().filter(|t| t.as_str() == "10.0").count(),
            2,
            "{texts:?}"
        );
    }
}
